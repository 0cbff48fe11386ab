//! `cargo xtask pareto [--scene FILE] [--out DIR]`: speed against accuracy over the
//! fidelity knobs (DESIGN §10), and the map of where the particle integrator breaks.
//!
//! Every sweep produces [`ParetoPoint`]s `{family, knob, value, cost_seconds, cost_ops,
//! error, error_name}`; points of one (family, error_name) form one chart and one table,
//! and the Pareto front (no other point is both cheaper and more accurate) is marked for
//! each cost axis separately. Adding a knob family (EGNN width/depth, refinement size,
//! the topology term on/off or every k steps) means appending more points: nothing else
//! changes.
//!
//! Sweeps (small enough for a few minutes on two cores; the step counts are reduced from
//! the scene's and printed):
//!
//! * `lattice (Taylor-Green)`: resolution N ∈ {16, 32, 64, 128, 256} × precision f32/f64, BGK,
//!   τ = 0.8, diffusive scaling from (N = 32, u0 = 0.04, 128 steps): relative L2 error of u
//!   against the analytic decay. Machine-independent cost: node updates × bytes moved per
//!   node update (27 values: 9 loads, 9 stores, 9 write-allocates, as measured in the lbm
//!   crate docs) = bytes of memory traffic.
//! * `lattice (scene)`: the scene's lattice at ½, 1, 2, 4 × its nodes per side, f32 and
//!   f64, the scene's other settings, `--lattice-steps` particle steps: the change of the
//!   recorded stress σ(r_i) and of the recorded total forces F_i against the finest f64
//!   lattice (relative L2 over all recorded rows). Note that the runs share the initial
//!   state and the noise, but the trajectories drift apart, so the change mixes the
//!   discretisation error with chaotic divergence; it is the change a user would see.
//! * `particle time step`: dt ∈ scene dt × {4, 2, 1, ½, ¼, ⅛} against dt/16, without the fluid
//!   (the fluid's τ depends on its time step; the lattice families cover it) and without
//!   noise (the Brownian paths of different dt are different samples; without noise the
//!   difference is the integrator's alone), over `--horizon` time units: relative error of
//!   MSD at the horizon, and relative L2 of the pair forces f_ij at the horizon (pairs
//!   matched by (i, j)). Cost: pair evaluations.
//!
//! `neighbour_methods.csv`: the median time of one rebuild of each exact neighbour search
//! (cell list, k-d tree, all pairs) on the scene's initial state, to check that `auto`
//! (the cell list) is the cheapest at the scene's size and density.
//!
//! The stability map (`steric_map.csv`, `steric_map.{png,svg}`): time step against the
//! steric diameter, each run classified as survived, stopped by the run-time guard
//! (`TimeStepTooLarge`, with its step) or refused up front (`StericBound`), together with
//! the core's static bound 2γ_t/k* and the suggested step γ_t/(2k*).
//!
//! ## Measured on the paper scene
//!
//! `target-c/debug/xtask pareto --out /tmp/pareto_paper2` (dev profile, this 2-core
//! machine at load average 6–7, so wall times are upper bounds; 226 s in all, 166 s of it
//! the learned-model families at 20 epochs):
//!
//! * Taylor–Green, relative L2 of u at N = 16/32/64/128/256: 1.96e-2, 4.88e-3, 1.20e-3,
//!   3.06e-4, 7.41e-5 (order 2.0 throughout, no bend up to 256²); f32 and f64 agree to
//!   3–4 digits, so f32 (half the bytes) is the whole front on the byte axis; wall time
//!   18.2 s per precision at 256² (8192 steps).
//! * Scene lattice (2000 particle steps) at 20/40/80 nodes against 160² f64: stress change
//!   0.94/0.74/0.39, force change 0.67/0.61/0.48; f32 against f64 at 160²: 1.2e-7 and
//!   9.2e-8. The stress sampled at the nearest node of point-force dipoles is dominated by
//!   the grid-scale near field, so it changes with every refinement (no plateau up to
//!   160²): precision never matters here, resolution always does. τ = 0.512 at 20 nodes.
//! * Particle time step (no fluid, no noise, horizon 1): MSD error 8.0e-4, 3.0e-4, 1.5e-4,
//!   6.9e-5, 2.9e-5, 9.8e-6 and pair-force error 3.2e-2, 2.1e-3, 1.0e-3, 4.7e-4, 2.0e-4,
//!   6.7e-5 at dt = 4e-3 … 1.25e-4 (against 6.25e-5): first order below 2e-3; the pair
//!   forces bend up 15× from 2e-3 to 4e-3, where core collisions are no longer resolved.
//! * Steric map (1 time unit per run): the largest surviving dt is 5e-4, 1e-3, 2e-3, 2e-3,
//!   2e-3 at a = 0.3, 0.4, 0.5, 0.6, 0.7 (suggested 6.0e-4 … 2.6e-3); above it the run-time
//!   guard fires (e.g. a = 0.5, dt = 5e-3 at step 36) or the static bound refuses.
//! * Neighbour search per rebuild on the initial state (100 particles, 1411 pairs, 3 × 3
//!   cells): all pairs 13.2 µs, cell list 18.4 µs, k-d tree 77.5 µs.

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use lbm::{Lattice, LatticeConfig, Operator, Real, flows};
use particles::run::{RunOptions, simulate};
use particles::{Error as SimError, Simulation};
use serde::Serialize;
use shared::Scene;
use shared::scene::Precision;

/// Values moved per lattice node update by the default in-place kernel (18: nine read,
/// nine written; `lbm::Lattice::BYTES_PER_NODE`).
pub const VALUES_PER_NODE_UPDATE: f64 = (Lattice::<f64>::BYTES_PER_NODE / 8) as f64;

/// One point of a speed–accuracy chart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ParetoPoint {
    /// Knob family (one chart per family and error).
    pub family: String,
    /// The knob(s) varied, e.g. "nodes x precision".
    pub knob: String,
    /// The knob's value, e.g. "64 f32".
    pub value: String,
    /// Wall time on this machine (seconds).
    pub cost_seconds: f64,
    /// Machine-independent cost.
    pub cost_ops: f64,
    /// What `cost_ops` counts.
    pub cost_ops_name: String,
    /// The error (non-finite when the run failed).
    pub error: f64,
    /// What `error` measures.
    pub error_name: String,
    /// On the Pareto front of (cost_seconds, error) within its family and error.
    pub front_seconds: bool,
    /// On the Pareto front of (cost_ops, error).
    pub front_ops: bool,
    /// Anything a reader needs (e.g. why a run failed).
    pub note: String,
}

impl ParetoPoint {
    /// A point with the fronts not yet marked and no note.
    pub fn new(
        family: &str,
        knob: &str,
        value: impl Into<String>,
        cost: (f64, f64, &str),
        error: f64,
        error_name: &str,
    ) -> Self {
        Self {
            family: family.into(),
            knob: knob.into(),
            value: value.into(),
            cost_seconds: cost.0,
            cost_ops: cost.1,
            cost_ops_name: cost.2.into(),
            error,
            error_name: error_name.into(),
            front_seconds: false,
            front_ops: false,
            note: String::new(),
        }
    }
}

/// Errors within this relative difference count as equal when marking the front, so
/// that a point as accurate as another to 1 % at a lower cost dominates it (f32 against
/// f64 at the same resolution, whose errors agree to 3–4 digits on Taylor–Green).
pub const ERROR_TOLERANCE: f64 = 0.01;

/// Indices on the Pareto front of `(cost, error)`: points with finite cost and error that
/// no other point dominates. b dominates a when b costs no more and its error is no larger
/// (within [`ERROR_TOLERANCE`]), and b is cheaper or clearly (beyond the tolerance) more
/// accurate; among exact duplicates the first is kept.
pub fn front(points: &[(f64, f64)]) -> Vec<usize> {
    let ok = |p: &(f64, f64)| p.0.is_finite() && p.1.is_finite();
    let dominates = |b: (f64, f64), a: (f64, f64)| {
        let no_worse = b.1 <= a.1 * (1.0 + ERROR_TOLERANCE);
        let better = b.1 < a.1 * (1.0 - ERROR_TOLERANCE);
        b.0 <= a.0 && no_worse && (b.0 < a.0 || better)
    };
    (0..points.len())
        .filter(|&k| {
            let a = points[k];
            ok(&a)
                && !points.iter().enumerate().any(|(m, &b)| ok(&b) && m != k && (dominates(b, a) || (m < k && b == a)))
        })
        .collect()
}

/// Marks both fronts within every (family, error_name) group.
pub fn mark_fronts(points: &mut [ParetoPoint]) {
    for (family, error) in groups(points) {
        let idx: Vec<usize> =
            (0..points.len()).filter(|&k| points[k].family == family && points[k].error_name == error).collect();
        let secs: Vec<(f64, f64)> = idx.iter().map(|&k| (points[k].cost_seconds, points[k].error)).collect();
        let ops: Vec<(f64, f64)> = idx.iter().map(|&k| (points[k].cost_ops, points[k].error)).collect();
        for &k in &idx {
            points[k].front_seconds = false;
            points[k].front_ops = false;
        }
        for f in front(&secs) {
            points[idx[f]].front_seconds = true;
        }
        for f in front(&ops) {
            points[idx[f]].front_ops = true;
        }
    }
}

/// The (family, error_name) groups in first-seen order.
pub fn groups(points: &[ParetoPoint]) -> Vec<(String, String)> {
    let mut g: Vec<(String, String)> = Vec::new();
    for p in points {
        let key = (p.family.clone(), p.error_name.clone());
        if !g.contains(&key) {
            g.push(key);
        }
    }
    g
}

// ---------------------------------------------------------------------------------------
// Sweeps

/// Relative L2 error of u of a BGK Taylor–Green run at resolution `n` (diffusive scaling
/// from N = 32, u0 = 0.04, 128 steps; τ = 0.8), and the steps run.
pub fn taylor_green_error<T: Real>(n: usize) -> Result<(f64, u64)> {
    let scale = n as f64 / 32.0;
    let u0 = 0.04 / scale;
    let steps = (128.0 * scale * scale).round() as u64;
    let cfg = LatticeConfig::new(n, 0.8).with_operator(Operator::Bgk);
    let mut lat = Lattice::<T>::new(cfg)?;
    lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, u0, ix, iy));
    lat.run(steps)?;
    let d = flows::taylor_green_decay(n, 1, cfg.viscosity(), steps as f64);
    Ok((flows::taylor_green_error(&lat.fields(), n, 1, u0 * d), steps))
}

/// The Taylor–Green family.
pub fn sweep_taylor_green(sizes: &[usize]) -> Result<Vec<ParetoPoint>> {
    let mut out = Vec::new();
    for &n in sizes {
        for precision in ["f32", "f64"] {
            let t = Instant::now();
            let (error, steps) =
                if precision == "f32" { taylor_green_error::<f32>(n)? } else { taylor_green_error::<f64>(n)? };
            let secs = t.elapsed().as_secs_f64();
            let bytes = if precision == "f32" { 4.0 } else { 8.0 };
            let ops = (n * n) as f64 * steps as f64 * VALUES_PER_NODE_UPDATE * bytes;
            out.push(ParetoPoint::new(
                "lattice (Taylor-Green)",
                "nodes x precision",
                format!("{n} {precision}"),
                (secs, ops, "lattice memory traffic (bytes)"),
                error,
                "relative L2 error of u",
            ));
            eprintln!("  taylor-green N = {n:>3} {precision}: {steps} steps, error {error:.3e}, {secs:.2} s");
        }
    }
    Ok(out)
}

fn rel_l2(a: &[[f64; 2]], b: &[[f64; 2]]) -> f64 {
    let (mut e, mut n) = (0.0, 0.0);
    for (x, y) in a.iter().zip(b) {
        e += (x[0] - y[0]).powi(2) + (x[1] - y[1]).powi(2);
        n += y[0] * y[0] + y[1] * y[1];
    }
    if n > 0.0 { (e / n).sqrt() } else { (e).sqrt() }
}

/// The scene-lattice family: `factors` × the scene's nodes, f32 and f64, `steps` steps.
pub fn sweep_scene_lattice(scene: &Scene, factors: &[f64], steps: u64) -> Result<Vec<ParetoPoint>> {
    let Some(base) = scene.fluid.clone() else {
        eprintln!("  scene lattice: skipped (the scene has no [fluid])");
        return Ok(Vec::new());
    };
    let mut s = scene.clone();
    s.time.steps = steps;
    s.record.start = (steps / 6).max(1);
    s.record.every = (steps / 6).max(1);
    s.record.fields = false;
    s.noise.observation_noise = 0.0;
    struct Run {
        value: String,
        secs: f64,
        ops: f64,
        stress: Vec<[f64; 2]>,
        force: Vec<[f64; 2]>,
        note: String,
    }
    let mut runs = Vec::new();
    for &factor in factors {
        let nodes = ((base.nodes as f64 * factor).round() as usize).max(4);
        for precision in [Precision::F32, Precision::F64] {
            let mut fl = base.clone();
            fl.nodes = nodes;
            fl.precision = precision;
            s.fluid = Some(fl);
            let name = if precision == Precision::F32 { "f32" } else { "f64" };
            let bytes = if precision == Precision::F32 { 4.0 } else { 8.0 };
            let tau = s.lattice_units().map_or(f64::NAN, |u| u.tau);
            let t = Instant::now();
            let value = format!("{nodes} {name}");
            match simulate(&s, &RunOptions::default(), &mut |_, _| {}) {
                Ok(out) => {
                    let secs = t.elapsed().as_secs_f64();
                    let ops = out.lattice_nodes as f64 * out.lattice_steps as f64 * VALUES_PER_NODE_UPDATE * bytes;
                    let p = &out.tables.particles;
                    let stress = p.sxx.iter().zip(&p.sxy).map(|(a, b)| [*a, *b]).collect();
                    let force = p.f_x.iter().zip(&p.f_y).map(|(a, b)| [*a, *b]).collect();
                    eprintln!("  scene lattice {value}: tau {tau:.4}, {secs:.2} s");
                    runs.push(Run { value, secs, ops, stress, force, note: format!("tau = {tau:.4}") });
                }
                Err(e) => {
                    eprintln!("  scene lattice {value}: failed: {e}");
                    let secs = t.elapsed().as_secs_f64();
                    let note = format!("tau = {tau:.4}; failed: {e}");
                    runs.push(Run { value, secs, ops: f64::NAN, stress: Vec::new(), force: Vec::new(), note });
                }
            }
        }
    }
    let Some(reference) = runs.iter().rev().find(|r| r.value.ends_with("f64") && !r.stress.is_empty()) else {
        bail!("scene lattice sweep: every run failed (first: {})", runs.first().map_or("", |r| r.note.as_str()));
    };
    let (ref_value, ref_stress, ref_force) =
        (reference.value.clone(), reference.stress.clone(), reference.force.clone());
    let mut out = Vec::new();
    for r in &runs {
        if r.value == ref_value {
            continue;
        }
        let ok = !r.stress.is_empty();
        for (name, err) in [
            ("stress change vs the finest f64 lattice", if ok { rel_l2(&r.stress, &ref_stress) } else { f64::NAN }),
            ("force change vs the finest f64 lattice", if ok { rel_l2(&r.force, &ref_force) } else { f64::NAN }),
        ] {
            let mut p = ParetoPoint::new(
                "lattice (scene)",
                "nodes x precision",
                r.value.clone(),
                (r.secs, r.ops, "lattice memory traffic (bytes)"),
                err,
                name,
            );
            p.note = format!("{}; reference {ref_value}; {steps} particle steps", r.note);
            out.push(p);
        }
    }
    Ok(out)
}

/// State of a no-noise, no-fluid run at the horizon.
struct DtRun {
    msd: f64,
    pairs: HashMap<(u32, u32), [f64; 2]>,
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

/// The particle time-step family: `factors` × the scene's dt against dt × `reference`.
pub fn sweep_time_step(scene: &Scene, factors: &[f64], reference: f64, horizon: f64) -> Result<Vec<ParetoPoint>> {
    let dt0 = scene.time.dt;
    let r = dt_run(scene, dt0 * reference, horizon)
        .with_context(|| format!("reference run at dt = {}", dt0 * reference))?;
    eprintln!("  time step reference dt = {:.3e}: MSD {:.4e}, {:.2} s", dt0 * reference, r.msd, r.secs);
    let mut out = Vec::new();
    for &f in factors {
        let dt = dt0 * f;
        let value = format!("{dt:.3e}");
        let msd_name = "relative error of MSD at the horizon";
        let pair_name = "relative L2 error of pair forces at the horizon";
        let cost = "pair evaluations";
        match dt_run(scene, dt, horizon) {
            Ok(run) => {
                let msd_err = (run.msd - r.msd).abs() / r.msd;
                let (mut e, mut n) = (0.0, 0.0);
                for (key, fr) in &r.pairs {
                    let fa = run.pairs.get(key).copied().unwrap_or([0.0; 2]);
                    e += (fa[0] - fr[0]).powi(2) + (fa[1] - fr[1]).powi(2);
                    n += fr[0] * fr[0] + fr[1] * fr[1];
                }
                for (key, fa) in &run.pairs {
                    if !r.pairs.contains_key(key) {
                        e += fa[0] * fa[0] + fa[1] * fa[1];
                    }
                }
                let pair_err = (e / n).sqrt();
                eprintln!(
                    "  time step dt = {value}: MSD error {msd_err:.3e}, pair-force error {pair_err:.3e}, {:.2} s",
                    run.secs
                );
                for (name, err) in [(msd_name, msd_err), (pair_name, pair_err)] {
                    let mut p = ParetoPoint::new(
                        "particle time step",
                        "dt",
                        value.clone(),
                        (run.secs, run.pair_evaluations, cost),
                        err,
                        name,
                    );
                    p.note = format!("no fluid, no noise, horizon {horizon}, reference dt {:.3e}", dt0 * reference);
                    out.push(p);
                }
            }
            Err(e) => {
                eprintln!("  time step dt = {value}: failed: {e}");
                for name in [msd_name, pair_name] {
                    let mut p = ParetoPoint::new(
                        "particle time step",
                        "dt",
                        value.clone(),
                        (f64::NAN, f64::NAN, cost),
                        f64::NAN,
                        name,
                    );
                    p.note = format!("failed: {e}");
                    out.push(p);
                }
            }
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

/// One neighbour-search method timed on the scene's own initial state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchRow {
    /// `cells`, `kdtree` or `brute`.
    pub method: String,
    /// Median wall time of one rebuild (seconds) over the repeats.
    pub seconds: f64,
    /// Pairs found (equal for every method: they are exact).
    pub pairs: usize,
}

/// Times each exact neighbour-search method on the scene's initial positions (`repeats`
/// rebuilds each, median), to check which is cheapest at the scene's size and density.
pub fn time_neighbour_methods(scene: &Scene, repeats: usize) -> Result<Vec<SearchRow>> {
    use graph::{Method, NeighbourSearch, Periodic};
    let space = Periodic::new(scene.domain.side)?;
    let min_distance = scene.particles.init_min_distance * scene.force.diameter;
    let state = particles::ParticleState::random(scene.particles.count, &space, min_distance, scene.seed)?;
    let mut rows = Vec::new();
    for (name, method) in [("cells", Method::Cells), ("kdtree", Method::Kdtree), ("brute", Method::Brute)] {
        let mut search = NeighbourSearch::new(space, scene.force.cutoff, state.len(), method)?;
        let mut times = Vec::with_capacity(repeats);
        let mut pairs = 0;
        for _ in 0..repeats.max(1) {
            let t = Instant::now();
            pairs = search.rebuild(&state.x, &state.y)?.len();
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        rows.push(SearchRow { method: name.into(), seconds: times[times.len() / 2], pairs });
    }
    if rows.iter().any(|r| r.pairs != rows[0].pairs) {
        bail!("neighbour methods disagree on the pair count: {rows:?}");
    }
    Ok(rows)
}

// ---------------------------------------------------------------------------------------
// Output

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) { format!("\"{}\"", s.replace('"', "\"\"")) } else { s.to_string() }
}

/// CSV of points (header first).
pub fn points_csv(points: &[ParetoPoint]) -> String {
    let mut s = String::from(
        "family,knob,value,cost_seconds,cost_ops,cost_ops_name,error,error_name,front_seconds,front_ops,note\n",
    );
    for p in points {
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{}\n",
            csv_field(&p.family),
            csv_field(&p.knob),
            csv_field(&p.value),
            p.cost_seconds,
            p.cost_ops,
            csv_field(&p.cost_ops_name),
            p.error,
            csv_field(&p.error_name),
            p.front_seconds,
            p.front_ops,
            csv_field(&p.note)
        );
    }
    s
}

/// CSV of the steric map.
pub fn steric_csv(rows: &[StericRow]) -> String {
    let mut s = String::from("diameter,dt,outcome,step,steps,stable_dt,suggested_dt,message\n");
    for r in rows {
        s += &format!(
            "{},{},{},{},{},{},{},{}\n",
            r.diameter,
            r.dt,
            r.outcome,
            r.step,
            r.steps,
            r.stable_dt,
            r.suggested_dt,
            csv_field(&r.message)
        );
    }
    s
}

/// Writes `text` to `path` atomically (temporary file in the same folder, then rename).
pub fn write_atomic(path: &Path, text: &str) -> Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, text).with_context(|| format!("writing {}", tmp.display()))?;
    std::fs::rename(&tmp, path).with_context(|| format!("renaming {} to {}", tmp.display(), path.display()))?;
    Ok(())
}

/// A file-name slug.
pub fn slug(s: &str) -> String {
    let mut out = String::new();
    for c in s.chars() {
        if c.is_ascii_alphanumeric() {
            out.push(c.to_ascii_lowercase());
        } else if !out.ends_with('_') {
            out.push('_');
        }
    }
    out.trim_matches('_').to_string()
}

/// Writes one CSV and one chart (PNG + SVG) per (family, error) group, the combined
/// `pareto.csv`, and the steric map; returns the files written.
pub fn write_outputs(points: &[ParetoPoint], steric: &[StericRow], dir: &Path) -> Result<Vec<PathBuf>> {
    write_all(points, steric, &[], dir)
}

/// [`write_outputs`] plus `neighbour_methods.csv` when `search` is not empty.
pub fn write_all(
    points: &[ParetoPoint],
    steric: &[StericRow],
    search: &[SearchRow],
    dir: &Path,
) -> Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    let mut files = Vec::new();
    let all = dir.join("pareto.csv");
    write_atomic(&all, &points_csv(points))?;
    files.push(all);
    for (family, error) in groups(points) {
        let group: Vec<ParetoPoint> =
            points.iter().filter(|p| p.family == family && p.error_name == error).cloned().collect();
        let name = format!("pareto_{}__{}", slug(&family), slug(&error));
        let csv = dir.join(format!("{name}.csv"));
        write_atomic(&csv, &points_csv(&group))?;
        files.push(csv);
        files.extend(crate::pareto_chart::pareto_chart(&group, &family, &error, dir, &name)?);
    }
    if !steric.is_empty() {
        let csv = dir.join("steric_map.csv");
        write_atomic(&csv, &steric_csv(steric))?;
        files.push(csv);
        files.extend(crate::pareto_chart::steric_chart(steric, dir)?);
    }
    if !search.is_empty() {
        let csv = dir.join("neighbour_methods.csv");
        let mut text = String::from("method,seconds_per_rebuild,pairs\n");
        for r in search {
            text += &format!("{},{},{}\n", r.method, r.seconds, r.pairs);
        }
        write_atomic(&csv, &text)?;
        files.push(csv);
    }
    Ok(files)
}

/// The learned-model families: EGNN width × depth (EGNN alone), refinement width (EGNN +
/// refinement, no topological term) and the topological term (off, every 4th step, every
/// step; the full model), each trained for `epochs` epochs on the scene's simulated data
/// with the scene's seed and split. Error: 1 − R² of the per-particle forces on the test
/// split. Costs: training wall time, and parameters × directed training edges × epochs
/// (the multiply–adds of the weights scale with it).
pub fn sweep_learning(scene: &Scene, epochs: usize) -> Result<Vec<ParetoPoint>> {
    use pinn::train::{Domain, PinnConfig, TrainOptions, train};
    let dir = tempfile_dir("pareto-learning")?;
    particles::stage::run(scene, &dir)?;
    graph::stage::run(scene, &dir)?;
    let data = egnn::Dataset::load(&dir)?;
    let split = egnn::Split::from_scene(scene, data.snapshots.len())?;
    let edges: usize = split.train.iter().map(|&i| 2 * data.snapshots[i].pairs.len()).sum();
    let mut configs: Vec<(&str, &str, String, PinnConfig)> = Vec::new();
    for (w, l) in [(16, 2), (32, 2), (32, 3), (64, 3), (96, 3)] {
        let mut c = PinnConfig::egnn_only(scene);
        c.model.width = w;
        c.model.layers = l;
        configs.push(("EGNN width x depth", "width x layers", format!("{w} x {l}"), c));
    }
    for w in [16, 64, 128] {
        let mut c = PinnConfig::from_scene(scene);
        c.lambda_topo = 0.0;
        if let Some(r) = c.model.refinement.as_mut() {
            r.width = w;
        }
        configs.push(("refinement width", "hidden width", format!("{w}"), c));
    }
    // With `"auto"` the charts use the study's λ = 0.05.
    let on = scene.learning.lambda_topo.fixed().unwrap_or(0.05);
    for (label, lambda, every) in [("off", 0.0, 1), ("every 4th step", on, 4), ("every step", on, 1)] {
        let mut c = PinnConfig::from_scene(scene);
        c.lambda_topo = lambda;
        c.topo_every = every;
        configs.push(("topology term", "L_topo", label.to_string(), c));
    }
    let mut points = Vec::new();
    for (family, knob, value, mut c) in configs {
        c.epochs = epochs;
        c.patience = 0;
        let t = Instant::now();
        let trained = train(&data.snapshots, &split, Domain::of(scene), &c, &TrainOptions::default(), &mut |_| {});
        let seconds = t.elapsed().as_secs_f64();
        let point = match trained {
            Ok(trained) => {
                let mut out = pinn::predict::Outputs::default();
                pinn::predict::predict_all(&trained, &data.snapshots, "pareto", family, c.lambda_topo, &mut out)?;
                let test = out.test.as_ref();
                let r2 = test.and_then(|m| m.force.and_then(|f| f.r2)).unwrap_or(f64::NAN);
                let params = trained.parameters() as f64;
                let mut p = ParetoPoint::new(
                    family,
                    knob,
                    value.clone(),
                    (seconds, params * edges as f64 * epochs as f64, "parameters x directed training edges x epochs"),
                    1.0 - r2,
                    "1 - R2 (test forces)",
                );
                let topo = test.and_then(|m| m.topology);
                p.note = format!(
                    "pair R2 {:.4}; dominant H0 {:.3}; mean H1 {:.3}; {} diagrams",
                    test.and_then(|m| m.pair_r2).unwrap_or(f64::NAN),
                    topo.map_or(f64::NAN, |t| t.h0_dominant_lifetime),
                    topo.map_or(f64::NAN, |t| t.h1_mean_lifetime),
                    trained.state.timings.diagrams
                );
                p
            }
            Err(e) => {
                let mut p = ParetoPoint::new(
                    family,
                    knob,
                    value.clone(),
                    (seconds, f64::NAN, "parameters x directed training edges x epochs"),
                    f64::NAN,
                    "1 - R2 (test forces)",
                );
                p.note = e.to_string();
                p
            }
        };
        eprintln!("  {family} {value}: 1 - R2 = {:.4e}, {seconds:.1} s", point.error);
        points.push(point);
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(points)
}

fn tempfile_dir(name: &str) -> Result<PathBuf> {
    let d = std::env::temp_dir().join(format!("activeforce-{name}-{}", std::process::id()));
    std::fs::create_dir_all(&d).with_context(|| format!("creating {}", d.display()))?;
    Ok(d)
}

/// Sweep sizes.
#[derive(Debug, Clone)]
pub struct Settings {
    /// Taylor–Green resolutions.
    pub taylor_green: Vec<usize>,
    /// Multiples of the scene's nodes per side.
    pub lattice_factors: Vec<f64>,
    /// Particle steps of each scene-lattice run.
    pub lattice_steps: u64,
    /// Multiples of the scene's dt.
    pub dt_factors: Vec<f64>,
    /// The reference multiple.
    pub dt_reference: f64,
    /// Time-step horizon (time units).
    pub horizon: f64,
    /// Steric map: multiples of the scene's diameter.
    pub diameter_factors: Vec<f64>,
    /// Steric map: time steps.
    pub map_dts: Vec<f64>,
    /// Steric map: time units per run.
    pub map_horizon: f64,
    /// Epochs of each learned-model run (0 leaves the learning families out).
    pub learning_epochs: usize,
}

impl Default for Settings {
    fn default() -> Self {
        Self {
            taylor_green: vec![16, 32, 64, 128, 256],
            lattice_factors: vec![0.5, 1.0, 2.0, 4.0],
            lattice_steps: 2000,
            dt_factors: vec![4.0, 2.0, 1.0, 0.5, 0.25, 0.125],
            dt_reference: 1.0 / 16.0,
            horizon: 1.0,
            diameter_factors: vec![0.6, 0.8, 1.0, 1.2, 1.4],
            map_dts: vec![1e-4, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2],
            map_horizon: 1.0,
            learning_epochs: 20,
        }
    }
}

/// Every sweep of `scene` (points with fronts marked) and the steric map.
pub fn sweep(scene: &Scene, settings: &Settings) -> Result<(Vec<ParetoPoint>, Vec<StericRow>)> {
    let mut points = Vec::new();
    eprintln!("pareto: lattice resolution x precision (Taylor-Green)");
    points.extend(sweep_taylor_green(&settings.taylor_green)?);
    eprintln!("pareto: scene lattice ({} particle steps per run)", settings.lattice_steps);
    points.extend(sweep_scene_lattice(scene, &settings.lattice_factors, settings.lattice_steps)?);
    eprintln!("pareto: particle time step (horizon {} time units, no fluid, no noise)", settings.horizon);
    points.extend(sweep_time_step(scene, &settings.dt_factors, settings.dt_reference, settings.horizon)?);
    if settings.learning_epochs > 0 {
        eprintln!("pareto: learned models ({} epochs per run)", settings.learning_epochs);
        points.extend(sweep_learning(scene, settings.learning_epochs)?);
    }
    mark_fronts(&mut points);
    eprintln!("pareto: steric map ({} time units per run)", settings.map_horizon);
    let diameters: Vec<f64> = settings.diameter_factors.iter().map(|f| f * scene.force.diameter).collect();
    let steric = steric_map(scene, &diameters, &settings.map_dts, settings.map_horizon)?;
    Ok((points, steric))
}

/// `cargo xtask pareto`: sweeps the scene (default: the embedded paper scene) and writes
/// into `out` (default `out/<scene>/pareto`).
pub fn run(scene: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let scene = match scene {
        Some(p) => Scene::load(p)?,
        None => Scene::embedded_default(),
    };
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| PathBuf::from("out").join(&scene.name).join("pareto"));
    let t = Instant::now();
    let (points, steric) = sweep(&scene, &Settings::default())?;
    let search = time_neighbour_methods(&scene, 201)?;
    let files = write_all(&points, &steric, &search, &dir)?;
    for (family, error) in groups(&points) {
        let f: Vec<&ParetoPoint> =
            points.iter().filter(|p| p.family == family && p.error_name == error && p.front_ops).collect();
        let list: Vec<String> = f.iter().map(|p| format!("{} ({:.2e})", p.value, p.error)).collect();
        println!("{family} / {error}: front (ops) {}", list.join(", "));
    }
    let mut by_a: Vec<String> = Vec::new();
    for a in steric.iter().map(|r| r.diameter).fold(Vec::<f64>::new(), |mut v, a| {
        if !v.contains(&a) {
            v.push(a);
        }
        v
    }) {
        let ok = steric.iter().filter(|r| r.diameter == a && r.outcome == "survived").map(|r| r.dt).fold(0.0, f64::max);
        let suggested = steric.iter().find(|r| r.diameter == a).map_or(f64::NAN, |r| r.suggested_dt);
        by_a.push(format!("a = {a}: largest surviving dt {ok:.0e} (suggested {suggested:.1e})"));
    }
    println!("steric map: {}", by_a.join("; "));
    // Where the collision operators break, charted with the rest (the lbm crate's sweep
    // on a 32² lattice for 1000 steps; `lbm stability` runs the 64², 2000-step map).
    let cfg = lbm::stability::SweepConfig { n: 32, steps: 1000, ..Default::default() };
    eprintln!("pareto: collision-operator stability over tau and Mach ({} runs)", cfg.runs());
    let rows = lbm::stability::sweep(&cfg)?;
    let stability_files = lbm::stability::write(&rows, &dir)?;
    println!("stability map (32², 1000 steps):\n{}", lbm::stability::summary(&rows));
    let files = [files, stability_files].concat();
    let s: Vec<String> = search.iter().map(|r| format!("{} {:.1} us", r.method, 1e6 * r.seconds)).collect();
    println!("neighbour search per rebuild ({} pairs): {}", search.first().map_or(0, |r| r.pairs), s.join(", "));
    println!("wrote {} files into {} in {:.1} s", files.len(), dir.display(), t.elapsed().as_secs_f64());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn front_keeps_only_undominated_finite_points() {
        let pts = [(1.0, 5.0), (2.0, 3.0), (3.0, 3.0), (4.0, 1.0), (2.5, f64::NAN), (0.5, 9.0), (5.0, 1.0)];
        assert_eq!(front(&pts), vec![0, 1, 3, 5]);
        // Within 1 %: the cheaper point dominates the slightly more accurate one.
        assert_eq!(front(&[(1.0, 1.0), (2.0, 0.995), (3.0, 0.9)]), vec![0, 2]);
        assert_eq!(front(&[(1.0, 1.0), (1.0, 1.0)]), vec![0]);
        assert!(front(&[]).is_empty());
        assert_eq!(slug("lattice (Taylor-Green)"), "lattice_taylor_green");
    }

    #[test]
    fn fronts_are_marked_per_family_and_error() {
        let mut p = vec![
            ParetoPoint::new("a", "k", "1", (1.0, 10.0, "ops"), 1.0, "e"),
            ParetoPoint::new("a", "k", "2", (2.0, 5.0, "ops"), 2.0, "e"),
            ParetoPoint::new("b", "k", "1", (9.0, 9.0, "ops"), 9.0, "e"),
        ];
        mark_fronts(&mut p);
        assert!(p[0].front_seconds && !p[1].front_seconds && p[2].front_seconds);
        assert!(p[0].front_ops && p[1].front_ops, "{p:?}");
        assert_eq!(points_csv(&p).lines().count(), 4);
    }
}
