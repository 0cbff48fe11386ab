//! The learned-model families: EGNN width × depth, refinement width, and how often the
//! topological term is evaluated, each trained briefly on the scene's simulated data.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::{Context, Result};
use shared::Scene;

use super::ParetoPoint;

/// What the learning families' `cost_ops` counts.
const COST: &str = "parameters x directed training edges x epochs";
/// What the learning families' error measures.
const ERROR: &str = "1 - R2 (test forces)";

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
        let (ops, error, note) = match trained {
            Ok(trained) => {
                let mut out = pinn::predict::Outputs::default();
                pinn::predict::predict_all(&trained, &data.snapshots, "pareto", family, c.lambda_topo, &mut out)?;
                let test = out.test.as_ref();
                let r2 = test.and_then(|m| m.force.and_then(|f| f.r2)).unwrap_or(f64::NAN);
                let params = trained.parameters() as f64;
                let topo = test.and_then(|m| m.topology);
                let note = format!(
                    "pair R2 {:.4}; dominant H0 {:.3}; mean H1 {:.3}; {} diagrams",
                    test.and_then(|m| m.pair_r2).unwrap_or(f64::NAN),
                    topo.map_or(f64::NAN, |t| t.h0_dominant_lifetime),
                    topo.map_or(f64::NAN, |t| t.h1_mean_lifetime),
                    trained.state.timings.diagrams
                );
                (params * edges as f64 * epochs as f64, 1.0 - r2, note)
            }
            Err(e) => (f64::NAN, f64::NAN, e.to_string()),
        };
        let point = ParetoPoint::new(family, knob, value.clone(), (seconds, ops, COST), error, ERROR).with_note(note);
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
