//! The particle integrator's time step: its error against a much finer step without the
//! fluid and without noise ([`sweep_time_step`]), and the map of where it breaks against
//! the steric diameter ([`steric_map`]).

use std::collections::BTreeMap;
use std::time::Instant;

use anyhow::{Context, Result, bail};
use particles::{Error as SimError, Simulation};
use serde::Serialize;
use shared::Scene;

use super::ParetoPoint;

/// State of a no-noise, no-fluid run at the horizon.
struct DtRun {
    msd: f64,
    /// Pair forces by (i, j), ordered so the error sums in the same order every run.
    pairs: BTreeMap<(u32, u32), [f64; 2]>,
    secs: f64,
    pair_evaluations: f64,
}

fn dt_run(scene: &Scene, dt: f64, horizon: f64) -> std::result::Result<DtRun, SimError> {
    let mut s = scene.clone();
    s.fluid = None;
    s.noise.translational = 0.0;
    s.noise.rotational = 0.0;
    s.time.dt = dt;
    let steps = (horizon / dt).round() as u64;
    s.time.steps = steps;
    s.record.start = steps;
    s.record.every = 1;
    let t = Instant::now();
    let mut sim = Simulation::new(&s)?;
    let (x0, y0) = (sim.state.x.clone(), sim.state.y.clone());
    let (mut xu, mut yu) = (x0.clone(), y0.clone());
    let mut evaluations = 0u64;
    for _ in 0..steps {
        sim.evaluate()?;
        evaluations += sim.pairs().len() as u64;
        for i in 0..xu.len() {
            xu[i] += sim.eval.dr[0][i];
            yu[i] += sim.eval.dr[1][i];
        }
        sim.advance()?;
    }
    sim.evaluate()?;
    evaluations += sim.pairs().len() as u64;
    let n = xu.len() as f64;
    let msd = (0..xu.len()).map(|i| (xu[i] - x0[i]).powi(2) + (yu[i] - y0[i]).powi(2)).sum::<f64>() / n;
    let pairs = sim.pairs().iter().zip(&sim.eval.pair_f).map(|(p, f)| ((p.i, p.j), *f)).collect();
    Ok(DtRun { msd, pairs, secs: t.elapsed().as_secs_f64(), pair_evaluations: evaluations as f64 })
}

/// Relative L2 difference of the pair forces of `run` from those of `reference`, pairs
/// matched by (i, j); a pair present in only one of them counts with its whole force.
fn pair_force_error(run: &DtRun, reference: &DtRun) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for (key, fr) in &reference.pairs {
        let fa = run.pairs.get(key).copied().unwrap_or([0.0; 2]);
        e += (fa[0] - fr[0]).powi(2) + (fa[1] - fr[1]).powi(2);
        n += fr[0] * fr[0] + fr[1] * fr[1];
    }
    for (key, fa) in &run.pairs {
        if !reference.pairs.contains_key(key) {
            e += fa[0] * fa[0] + fa[1] * fa[1];
        }
    }
    (e / n).sqrt()
}

/// The particle time-step family: `factors` × the scene's dt against dt × `reference`.
pub fn sweep_time_step(scene: &Scene, factors: &[f64], reference: f64, horizon: f64) -> Result<Vec<ParetoPoint>> {
    let dt0 = scene.time.dt;
    let r = dt_run(scene, dt0 * reference, horizon)
        .with_context(|| format!("reference run at dt = {}", dt0 * reference))?;
    eprintln!("  time step reference dt = {:.3e}: MSD {:.4e}, {:.2} s", dt0 * reference, r.msd, r.secs);
    let names = ["relative error of MSD at the horizon", "relative L2 error of pair forces at the horizon"];
    let mut out = Vec::new();
    for &f in factors {
        let dt = dt0 * f;
        let value = format!("{dt:.3e}");
        let (secs, evaluations, errors, note) = match dt_run(scene, dt, horizon) {
            Ok(run) => {
                let msd_err = (run.msd - r.msd).abs() / r.msd;
                let pair_err = pair_force_error(&run, &r);
                eprintln!(
                    "  time step dt = {value}: MSD error {msd_err:.3e}, pair-force error {pair_err:.3e}, {:.2} s",
                    run.secs
                );
                let note = format!("no fluid, no noise, horizon {horizon}, reference dt {:.3e}", dt0 * reference);
                (run.secs, run.pair_evaluations, [msd_err, pair_err], note)
            }
            Err(e) => {
                eprintln!("  time step dt = {value}: failed: {e}");
                (f64::NAN, f64::NAN, [f64::NAN; 2], format!("failed: {e}"))
            }
        };
        for (name, err) in names.into_iter().zip(errors) {
            let cost = (secs, evaluations, "pair evaluations");
            out.push(ParetoPoint::new("particle time step", "dt", value.clone(), cost, err, name).with_note(&note));
        }
    }
    Ok(out)
}

/// One run of the steric stability map.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StericRow {
    /// Steric diameter a.
    pub diameter: f64,
    /// Time step.
    pub dt: f64,
    /// `survived`, `guard` or `refused`.
    pub outcome: String,
    /// The step at which the guard fired (or the last step for a survivor).
    pub step: u64,
    /// Steps asked for.
    pub steps: u64,
    /// The core's Euler bound 2γ_t/k* for this diameter.
    pub stable_dt: f64,
    /// The suggested step γ_t/(2k*).
    pub suggested_dt: f64,
    /// The error message (empty for survivors).
    pub message: String,
}

/// Runs `scene` without fluid for `horizon` time units at every (diameter, dt).
pub fn steric_map(scene: &Scene, diameters: &[f64], dts: &[f64], horizon: f64) -> Result<Vec<StericRow>> {
    let mut rows = Vec::new();
    for &a in diameters {
        for &dt in dts {
            let mut s = scene.clone();
            s.fluid = None;
            s.force.diameter = a;
            s.time.dt = dt;
            let steps = (horizon / dt).round().max(1.0) as u64;
            s.time.steps = steps;
            s.record.start = steps;
            s.record.every = 1;
            let params = particles::DynamicsParams::new(&s);
            let bound = params.steric_bound();
            let (stable_dt, suggested_dt) =
                bound.map_or((f64::INFINITY, f64::INFINITY), |b| (b.stable_dt, b.suggested_dt));
            let mut row = StericRow {
                diameter: a,
                dt,
                outcome: "survived".into(),
                step: steps,
                steps,
                stable_dt,
                suggested_dt,
                message: String::new(),
            };
            let result = Simulation::new(&s).and_then(|mut sim| {
                for _ in 0..steps {
                    sim.step()?;
                }
                Ok(sim)
            });
            match result {
                Ok(sim) => {
                    let finite = sim.state.x.iter().chain(&sim.state.y).all(|v| v.is_finite());
                    if !finite {
                        bail!("steric map a = {a}, dt = {dt}: non-finite positions without a guard error");
                    }
                }
                Err(e @ SimError::TimeStepTooLarge { step, .. }) => {
                    row.outcome = "guard".into();
                    row.step = step;
                    row.message = e.to_string();
                }
                Err(e @ SimError::StericBound { .. }) => {
                    row.outcome = "refused".into();
                    row.step = 0;
                    row.message = e.to_string();
                }
                Err(e) => return Err(e).with_context(|| format!("steric map a = {a}, dt = {dt}")),
            }
            rows.push(row);
        }
    }
    Ok(rows)
}
