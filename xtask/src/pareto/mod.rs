//! `cargo xtask pareto [--scene FILE] [--out DIR]`: speed against accuracy over the
//! fidelity knobs (model.md §10), and the map of where the particle integrator breaks.
//!
//! Every sweep produces [`ParetoPoint`]s `{family, knob, value, cost_seconds, cost_ops,
//! error, error_name}`; points of one (family, error_name) form one chart and one table,
//! and the Pareto front (no other point is both cheaper and more accurate) is marked for
//! each cost axis separately. Adding a knob family (EGNN width/depth, refinement size,
//! the topology term on/off or every k steps) means appending more points: nothing else
//! changes.
//!
//! Sweeps (the step counts are reduced from the scene's and printed):
//!
//! * `lattice (Taylor-Green)`: resolution N ∈ {16, 32, 64, 128, 256} × precision f32/f64, BGK,
//!   τ = 0.8, diffusive scaling from (N = 32, u0 = 0.04, 128 steps): relative L2 error of u
//!   against the analytic decay. Machine-independent cost: node updates × values moved per
//!   node update ([`VALUES_PER_NODE_UPDATE`] = 18: the in-place kernel's 9 loads and 9
//!   stores to the same cache lines, `lbm::Lattice::BYTES_PER_NODE`) × bytes per value =
//!   bytes of memory traffic.
//! * `lattice (scene)`: the scene's lattice at ½, 1, 2, 4 × its nodes per side, f32 and
//!   f64, the scene's other settings, [`Settings::lattice_steps`] particle steps: the change of the
//!   recorded stress σ(r_i) and of the recorded total forces F_i against the finest f64
//!   lattice (relative L2 over all recorded rows). Note that the runs share the initial
//!   state and the noise, but the trajectories drift apart, so the change mixes the
//!   discretisation error with chaotic divergence; it is the change a user would see.
//! * `particle time step`: dt ∈ scene dt × {4, 2, 1, ½, ¼, ⅛} against dt/16, without the fluid
//!   (the fluid's τ depends on its time step; the lattice families cover it) and without
//!   noise (the Brownian paths of different dt are different samples; without noise the
//!   difference is the integrator's alone), over [`Settings::horizon`] time units: relative error of
//!   MSD at the horizon, and relative L2 of the pair forces f_ij at the horizon (pairs
//!   matched by (i, j)). Cost: pair evaluations.
//! * the learned-model families ([`sweep_learning`]): 1 − R² of the test forces against
//!   training time and against parameters × training edges × epochs.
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
//! # Modules
//!
//! * `plan`: the sweep sizes ([`Settings`]) and their order ([`sweep`]).
//! * `lattice`, `time_step`, `learning`, `neighbours`: the measurements.
//! * `frontier`: the points, their groups and their Pareto fronts.
//! * `output` and [`chart`]: the CSV files and the charts.
//!
//! Measured figures: docs/performance.md.

pub mod chart;
mod frontier;
mod lattice;
mod learning;
mod neighbours;
mod output;
mod plan;
mod time_step;

use std::path::Path;
use std::time::Instant;

use anyhow::Result;
use shared::Scene;

pub use frontier::{ERROR_TOLERANCE, ParetoPoint, front, groups, mark_fronts};
pub use lattice::{VALUES_PER_NODE_UPDATE, sweep_scene_lattice, sweep_taylor_green, taylor_green_error};
pub use learning::sweep_learning;
pub use neighbours::{SearchRow, time_neighbour_methods};
pub use output::{points_csv, slug, steric_csv, write_all, write_outputs};
pub use plan::{Settings, sweep};
pub use time_step::{StericRow, steric_map, sweep_time_step};

/// `cargo xtask pareto`: sweeps the scene (default: the embedded paper scene) and writes
/// into `out` (default `out/<scene>/pareto`).
pub fn run(scene: Option<&Path>, out: Option<&Path>) -> Result<()> {
    let scene = Scene::load_or_default(scene)?;
    let dir = out.map(Path::to_path_buf).unwrap_or_else(|| shared::cli::default_out(&scene).join("pareto"));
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
