//! The pipeline stage contract: train on a run directory, then predict every snapshot.

use std::path::{Path, PathBuf};

use shared::stage::table_path;

use crate::data::{Dataset, Split};
use crate::error::Result;
use crate::predict::{PredictionOutputs, predict_all};
use crate::train::{TrainOptions, TrainedModel, TrainingConfig, train};

/// Stage and binary name.
pub const NAME: &str = "egnn";
/// Tables read from the run directory.
pub const INPUTS: &[&str] = &["particles", "pairs", "edges"];
/// Tables written.
pub const OUTPUTS: &[&str] = &["pair_predictions", "particle_predictions", "metrics"];
/// Run label written in the output tables.
pub const RUN: &str = "egnn";

/// The checkpoint folder of a run directory.
pub fn checkpoint_dir(dir: &Path) -> PathBuf {
    dir.join(NAME)
}

/// Writes the three output tables atomically (all or none) with stage provenance.
pub fn write_outputs(scene: &shared::Scene, dir: &Path, out: &PredictionOutputs) -> Result<()> {
    let inputs: Vec<PathBuf> = INPUTS.iter().map(|t| table_path(dir, t)).collect();
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let prov = shared::stage::provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &refs)?;
    let staged = vec![
        shared::io::stage_table(&table_path(dir, OUTPUTS[0]), &out.pairs, &prov)?,
        shared::io::stage_table(&table_path(dir, OUTPUTS[1]), &out.particles, &prov)?,
        shared::io::stage_table(&table_path(dir, OUTPUTS[2]), &out.metrics, &prov)?,
    ];
    for s in staged {
        s.commit()?;
    }
    Ok(())
}

/// One-line summary of a trained model and its test metrics.
pub fn summary(trained: &TrainedModel, out: &PredictionOutputs, snapshots: usize) -> String {
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    format!(
        "egnn: {snapshots} snapshots ({} train / {} validation / {} test), {} epochs (best {}{}), \
         test pair R² {}, particle R² {}, particle RMSE {}",
        trained.split.train.len(),
        trained.split.validation.len(),
        trained.split.test.len(),
        trained.state.epochs_done,
        trained.state.best_epoch,
        if trained.state.stopped_early { ", stopped early" } else { "" },
        f(out.test_pair_r2),
        f(out.test.and_then(|m| m.r2)),
        f(out.test.map(|m| m.rmse)),
    )
}

/// Reads `particles`, `pairs`, `edges` from `dir`, trains from scratch (checkpoint in
/// `dir/egnn/`), predicts every snapshot and writes the output tables.
pub fn run(scene: &shared::Scene, dir: &Path) -> std::result::Result<String, crate::Error> {
    let data = Dataset::load(dir)?;
    let split = Split::from_scene(scene, data.snapshots.len())?;
    let config = TrainingConfig::from_scene(scene);
    let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(dir)), resume: false };
    let trained = train(&data.snapshots, &split, &config, &options, &mut |_| {})?;
    let out = predict_all(&trained, &data.snapshots, RUN);
    write_outputs(scene, dir, &out)?;
    Ok(summary(&trained, &out, data.snapshots.len()))
}
