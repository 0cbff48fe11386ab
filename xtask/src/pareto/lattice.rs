//! The lattice families: Taylor–Green decay against its analytic solution over
//! resolution × precision, and the scene's own lattice at multiples of its resolution
//! against the finest f64 lattice.
//!
//! Their machine-independent cost is the memory traffic of the streaming kernel: node
//! updates × [`VALUES_PER_NODE_UPDATE`] × bytes per value.

use std::time::Instant;

use anyhow::{Result, bail};
use lbm::{Lattice, LatticeConfig, Operator, Real, flows};
use particles::run::{RunOptions, simulate};
use shared::Scene;
use shared::scene::Precision;

use super::ParetoPoint;

/// Values moved per lattice node update by the default in-place kernel (18: nine read,
/// nine written back to the same cache lines, so no write-allocate reads;
/// `lbm::Lattice::BYTES_PER_NODE`).
pub const VALUES_PER_NODE_UPDATE: f64 = (Lattice::<f64>::BYTES_PER_NODE / 8) as f64;

/// What the lattice families' `cost_ops` counts.
const TRAFFIC: &str = "lattice memory traffic (bytes)";

/// The name and the bytes per population value of `precision`.
fn precision_name_bytes(precision: Precision) -> (&'static str, f64) {
    if precision == Precision::F32 { ("f32", 4.0) } else { ("f64", 8.0) }
}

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
        for precision in [Precision::F32, Precision::F64] {
            let t = Instant::now();
            let (error, steps) = match precision {
                Precision::F32 => taylor_green_error::<f32>(n)?,
                Precision::F64 => taylor_green_error::<f64>(n)?,
            };
            let secs = t.elapsed().as_secs_f64();
            let (precision, bytes) = precision_name_bytes(precision);
            let ops = (n * n) as f64 * steps as f64 * VALUES_PER_NODE_UPDATE * bytes;
            out.push(ParetoPoint::new(
                "lattice (Taylor-Green)",
                "nodes x precision",
                format!("{n} {precision}"),
                (secs, ops, TRAFFIC),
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
            let (name, bytes) = precision_name_bytes(precision);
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
            let p = ParetoPoint::new(
                "lattice (scene)",
                "nodes x precision",
                r.value.clone(),
                (r.secs, r.ops, TRAFFIC),
                err,
                name,
            );
            out.push(p.with_note(format!("{}; reference {ref_value}; {steps} particle steps", r.note)));
        }
    }
    Ok(out)
}
