//! The pipeline stage: trains the EGNN-alone baseline and the full model (EGNN +
//! refinement, physics and topological losses) on the same split from the same seed,
//! predicts every snapshot with both and writes the predictions and the metrics rows of
//! Table 1.

use std::path::{Path, PathBuf};

use egnn::{Dataset, Split, SplitData};
use indicatif::{ProgressBar, ProgressStyle};
use shared::stage::table_path;
use shared::tables::{PairPredictionsTable, ParticlePredictionsTable, Table};

use crate::error::Result;
use crate::predict::{Outputs, predict_all};
use crate::train::{Domain, EpochReport, PinnConfig, TrainOptions, Trained, train};

/// Stage and binary name.
pub const NAME: &str = "pinn";
/// Tables read from the run directory.
pub const INPUTS: &[&str] = &["particles", "pairs", "edges"];
/// Tables written.
pub const OUTPUTS: &[&str] = &["pair_predictions", "particle_predictions", "metrics"];
/// Run label of the EGNN-alone baseline in the output tables.
pub const BASELINE: &str = "egnn";
/// Run label of the full model.
pub const FULL: &str = "pinn";

/// The checkpoint folder of run `label` in a run directory.
pub fn checkpoint_dir(dir: &Path, label: &str) -> PathBuf {
    dir.join(NAME).join(label)
}

/// A progress bar over `epochs` (hidden when stderr is not a terminal).
pub fn epoch_bar(label: &str, epochs: usize) -> ProgressBar {
    let bar = ProgressBar::new(epochs as u64);
    bar.set_style(
        ProgressStyle::with_template("{prefix:>6} {bar:30} {pos}/{len} epochs {msg} [{elapsed}<{eta}]")
            .expect("valid template"),
    );
    bar.set_prefix(label.to_string());
    bar
}

/// The per-epoch callback that drives `bar`.
pub fn on_epoch(bar: &ProgressBar) -> impl FnMut(&EpochReport) + '_ {
    move |r: &EpochReport| {
        bar.set_message(format!("val {:.4} (best {:.4})", r.validation_loss, r.best_validation_loss));
        bar.inc(1);
    }
}

/// Trains `config` with a progress bar and its checkpoint under `dir/pinn/<label>`.
pub fn train_labelled(
    data: &Dataset,
    split: &Split,
    domain: Domain,
    config: &PinnConfig,
    dir: &Path,
    label: &str,
) -> Result<Trained> {
    let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(dir, label)), trace_steps: false };
    let bar = epoch_bar(label, config.epochs);
    let trained = train(&data.snapshots, split, domain, config, &options, &mut on_epoch(&bar))?;
    bar.finish_and_clear();
    Ok(trained)
}

/// Writes the output tables atomically (all or none) with provenance: `metrics` and
/// the run directory's predictions in `data.runs[0].dir`, each held-out simulation's
/// predictions (seed split) in its own directory. `out`'s prediction rows are blocks of
/// [`SplitData`] snapshot order, one block per model run label, as [`predict_all`]
/// appends them. The provenance records every input table the split read.
pub fn write_outputs(scene: &shared::Scene, data: &SplitData, out: Outputs) -> Result<()> {
    let dir = &data.runs[0].dir;
    let inputs = shared::stage::learning_inputs(scene, dir, INPUTS)?;
    let refs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let prov = shared::stage::provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &refs)?;
    let per_run = split_labels_by_run(data, out.pairs, out.particles);
    let mut staged = vec![shared::io::stage_table(&table_path(dir, OUTPUTS[2]), &out.metrics, &prov)?];
    for (run, (pairs, particles)) in data.runs.iter().zip(per_run) {
        staged.push(shared::io::stage_table(&table_path(&run.dir, OUTPUTS[0]), &pairs, &prov)?);
        staged.push(shared::io::stage_table(&table_path(&run.dir, OUTPUTS[1]), &particles, &prov)?);
    }
    shared::io::commit_all(staged)?;
    Ok(())
}

/// [`egnn::predict::split_by_run`] for tables holding several labels' predictions one
/// after the other (each label over every snapshot of `data`).
fn split_labels_by_run(
    data: &SplitData,
    mut pairs: PairPredictionsTable,
    mut particles: ParticlePredictionsTable,
) -> Vec<(PairPredictionsTable, ParticlePredictionsTable)> {
    let pair_rows: usize = data.data.snapshots.iter().map(|s| s.pairs.len()).sum();
    let particle_rows: usize = data.data.snapshots.iter().map(|s| s.num_particles()).sum();
    let mut per_run = vec![(PairPredictionsTable::default(), ParticlePredictionsTable::default()); data.runs.len()];
    assert!(particle_rows > 0 || particles.is_empty(), "prediction rows without snapshots");
    while !particles.is_empty() {
        let (rest_pairs, rest_particles) = (pairs.split_off(pair_rows), particles.split_off(particle_rows));
        for (acc, (p, q)) in per_run.iter_mut().zip(egnn::predict::split_by_run(data, pairs, particles)) {
            acc.0.append(p);
            acc.1.append(q);
        }
        (pairs, particles) = (rest_pairs, rest_particles);
    }
    assert!(pairs.is_empty(), "pair prediction rows past the last label's block");
    per_run
}

fn describe(label: &str, t: &Trained, out: &Outputs) -> String {
    let f = |v: Option<f64>| v.map_or("n/a".to_string(), |x| format!("{x:.4}"));
    let test = out.test.as_ref();
    format!(
        "{label}: R² {} (pair {}), {} epochs (best {}), {:.1} s",
        f(test.and_then(|m| m.force.and_then(|f| f.r2))),
        f(test.and_then(|m| m.pair_r2)),
        t.state.epochs_done,
        t.state.best_epoch,
        t.state.timings.total()
    )
}

/// Reads `particles`, `pairs`, `edges`, trains both models, writes the output tables and
/// returns a one-line summary.
pub fn run(scene: &shared::Scene, dir: &Path) -> std::result::Result<String, crate::Error> {
    let data = SplitData::load(scene, dir)?;
    let split = data.split.clone();
    let full = train_labelled(&data.data, &split, Domain::of(scene), &PinnConfig::from_scene(scene), dir, FULL)?;
    let lines = baseline_and_outputs(scene, dir, &data, &full)?;
    let t = &full.state.timings;
    Ok(format!(
        "pinn: {} snapshots{} ({}/{}/{}), test {lines}; persistence {:.1}% of the full model's training",
        data.data.snapshots.len(),
        if data.runs.len() > 1 { format!(" from {} simulations", data.runs.len()) } else { String::new() },
        split.train.len(),
        split.validation.len(),
        split.test.len(),
        100.0 * t.persistence / t.total().max(f64::MIN_POSITIVE)
    ))
}

/// Trains the EGNN-alone baseline on the split of the trained full model, predicts every
/// snapshot with both, writes the output tables and Table 1; returns both summaries.
fn baseline_and_outputs(scene: &shared::Scene, dir: &Path, data: &SplitData, full: &Trained) -> Result<String> {
    let mut out = Outputs::default();
    let config = PinnConfig::egnn_only(scene);
    let baseline = train_labelled(&data.data, &full.split, Domain::of(scene), &config, dir, BASELINE)?;
    let snapshots = &data.data.snapshots;
    predict_all(&baseline, snapshots, BASELINE, "egnn", 0.0, &mut out)?;
    let baseline_line = describe(BASELINE, &baseline, &out);
    let mut full_out = Outputs::default();
    predict_all(full, snapshots, FULL, "full", full.config.lambda_topo, &mut full_out)?;
    let full_line = describe(FULL, full, &full_out);
    append_outputs(&mut out, full_out);
    write_table1(dir, &out)?;
    write_outputs(scene, data, out)?;
    Ok(format!("{full_line}; {baseline_line}"))
}

/// Appends the rows of `other` to `out` (keeps `out.test`).
pub fn append_outputs(out: &mut Outputs, other: Outputs) {
    let Outputs { pairs, particles, metrics, .. } = other;
    out.pairs.append(pairs);
    out.particles.append(particles);
    out.metrics.append(metrics);
}

/// The online variant of [`run`]: simulates the scene while training the full model on
/// the snapshots as they are recorded ([`crate::online`]), writes the simulated tables
/// (as `simulate` would) and the `edges` table (as `graph` would), then trains the
/// EGNN-alone baseline offline on the same snapshots and writes both runs' outputs.
pub fn run_online(scene: &shared::Scene, dir: &Path) -> std::result::Result<String, crate::Error> {
    std::fs::create_dir_all(dir).map_err(|e| crate::Error::checkpoint(dir, e))?;
    let full_config = PinnConfig::from_scene(scene);
    let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(dir, FULL)), trace_steps: false };
    let bar = epoch_bar(FULL, full_config.epochs);
    let online = crate::online::train_online(scene, &full_config, &options, &mut on_epoch(&bar))?;
    bar.finish_and_clear();
    let prov = shared::stage::provenance("simulate", env!("CARGO_PKG_VERSION"), scene, &[])?;
    let t = &online.tables;
    shared::io::commit_all(vec![
        shared::io::stage_table(&table_path(dir, "particles"), &t.particles, &prov)?,
        shared::io::stage_table(&table_path(dir, "pairs"), &t.pairs, &prov)?,
        shared::io::stage_table(&table_path(dir, "fields"), &t.fields, &prov)?,
    ])?;
    graph::stage::run_table(scene, &t.particles, &table_path(dir, "particles"), dir, |_, _| {})
        .map_err(|e| crate::Error::MissingInput(format!("graph: {e}")))?;
    let count = online.snapshots.len();
    let data = SplitData {
        data: Dataset { snapshots: online.snapshots, unmatched_pairs: (0, 0.0) },
        split: online.trained.split.clone(),
        runs: vec![egnn::RunSlice { dir: dir.to_path_buf(), set: "all", snapshots: 0..count }],
    };
    let lines = baseline_and_outputs(scene, dir, &data, &online.trained)?;
    Ok(format!(
        "pinn (online: {} of {} epochs while simulating): test {lines}",
        online.online_epochs, online.trained.state.epochs_done
    ))
}

fn write_table1(dir: &Path, out: &Outputs) -> Result<()> {
    let md = dir.join(NAME).join("table1.md");
    let tmp = md.with_extension("tmp");
    std::fs::write(&tmp, crate::predict::markdown_table(&out.metrics))
        .and_then(|_| std::fs::rename(&tmp, &md))
        .map_err(|e| crate::Error::checkpoint(&md, e))
}
