//! The pipeline stage contract: train on a run directory, then predict every snapshot.

use std::path::{Path, PathBuf};

use shared::stage::table_path;

use crate::data::SplitData;
use crate::error::Result;
use crate::predict::{PredictionOutputs, predict_all, split_by_run};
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

/// Writes the output tables atomically (all or none) with stage provenance: `metrics`
/// and the run directory's predictions in `data.runs[0].dir`, and for a seed split each
/// held-out simulation's predictions in its own directory. The provenance records every
/// input table the split read.
pub fn write_outputs(scene: &shared::Scene, data: &SplitData, out: PredictionOutputs) -> Result<()> {
    let dir = &data.runs[0].dir;
    let inputs = shared::stage::learning_inputs(scene, dir, INPUTS)?;
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let prov = shared::stage::provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &refs)?;
    let mut staged = vec![shared::io::stage_table(&table_path(dir, OUTPUTS[2]), &out.metrics, &prov)?];
    for (run, (pairs, particles)) in data.runs.iter().zip(split_by_run(data, out.pairs, out.particles)) {
        staged.push(shared::io::stage_table(&table_path(&run.dir, OUTPUTS[0]), &pairs, &prov)?);
        staged.push(shared::io::stage_table(&table_path(&run.dir, OUTPUTS[1]), &particles, &prov)?);
    }
    shared::io::commit_all(staged)?;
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

/// Reads `particles`, `pairs`, `edges` from `dir` (and from the held-out simulations
/// of a seed split, [`SplitData::load`]), trains from scratch (checkpoint in
/// `dir/egnn/`), predicts every snapshot and writes the output tables.
pub fn run(scene: &shared::Scene, dir: &Path) -> std::result::Result<String, crate::Error> {
    let data = SplitData::load(scene, dir)?;
    let config = TrainingConfig::from_scene(scene);
    let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(dir)), resume: false };
    let trained = train(&data.data.snapshots, &data.split, &config, &options, &mut |_| {})?;
    let out = predict_all(&trained, &data.data.snapshots, RUN);
    let line = summary(&trained, &out, data.data.snapshots.len());
    write_outputs(scene, &data, out)?;
    Ok(line)
}
