//! The pipeline stage, two-stage as in the study: trains the EGNN alone to convergence
//! (run `egnn`), then fine-tunes from it, on the same split and seed, the data-only
//! continuation of the EGNN (run `continued`, the control for the extra training) and the
//! full model (EGNN + refinement, physics and topological losses; run `pinn`) with the
//! same schedule. With `learning.lambda_topo = "auto"` the full model is fine-tuned at
//! every λ of `learning.lambda_grid` and the one of lowest validation data MSE is kept
//! (ties to the smaller λ); the curve goes to `pinn/lambda.csv`, and only the chosen
//! model is evaluated on the test split. Predicts every snapshot with the three runs and
//! writes the predictions, the metrics rows and Table 1.

use std::path::{Path, PathBuf};

use egnn::{Dataset, Split, SplitData};
use indicatif::{ProgressBar, ProgressStyle};
use shared::stage::table_path;
use shared::tables::{PairPredictionsTable, ParticlePredictionsTable, Table};

use crate::error::Result;
use crate::predict::{Outputs, predict_all};
use crate::train::{Domain, EpochReport, PinnConfig, TrainOptions, Trained, WarmStart, train};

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
/// Run label of the data-only continuation of the EGNN (the control).
pub const CONTROL: &str = "continued";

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

/// Trains `config` with a progress bar and its checkpoint under `dir/pinn/<label>`,
/// fine-tuning `warm` when given. With `stage_epochs`, the stage's epochs in all, the
/// first epoch's wall time gives the stage's [`Estimate`].
#[allow(clippy::too_many_arguments)]
pub fn train_labelled(
    data: &Dataset,
    split: &Split,
    domain: Domain,
    config: &PinnConfig,
    dir: &Path,
    label: &str,
    warm: Option<&Trained>,
    stage_epochs: Option<usize>,
) -> Result<Trained> {
    let options = TrainOptions {
        checkpoint_dir: Some(checkpoint_dir(dir, label)),
        trace_steps: false,
        warm_start: warm.map(WarmStart::of),
    };
    let bar = epoch_bar(label, config.epochs);
    let started = std::time::Instant::now();
    let mut first = stage_epochs;
    let mut tick = on_epoch(&bar);
    let mut estimate_error = None;
    let mut progress = |r: &EpochReport| {
        if let Some(epochs) = first.take() {
            let e = Estimate { per_epoch: started.elapsed().as_secs_f64(), epochs };
            if e.seconds() > ESTIMATE_PRINT_SECONDS {
                bar.suspend(|| eprintln!("{}", e.line()));
            }
            estimate_error = e.write(dir).err();
        }
        tick(r);
    };
    let trained = train(&data.snapshots, split, domain, config, &options, &mut progress)?;
    bar.finish_and_clear();
    if let Some(e) = estimate_error {
        return Err(e);
    }
    Ok(trained)
}

/// Estimates above this many seconds are printed before the work goes on.
pub const ESTIMATE_PRINT_SECONDS: f64 = 60.0;

/// The file under `<run>/pinn/` holding the stage's [`Estimate`] (JSON).
pub const ESTIMATE_FILE: &str = "estimate.json";

/// The learning stage's expected wall time: the first epoch's time (setup included) times
/// the stage's epochs (the EGNN's maximum, early stopping may end it sooner, plus every
/// fine-tuning run's), written to `<run>/pinn/estimate.json` for the pipeline's report.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Estimate {
    /// Seconds of the first epoch.
    pub per_epoch: f64,
    /// Epochs of the stage in all.
    pub epochs: usize,
}

impl Estimate {
    /// per_epoch × epochs.
    pub fn seconds(&self) -> f64 {
        self.per_epoch * self.epochs as f64
    }

    /// `pinn: about 3 min 40 s (0.50 s per epoch × 440 epochs); ...`.
    pub fn line(&self) -> String {
        format!(
            "pinn: about {} ({:.2} s per epoch × {} epochs, early stopping may end sooner); set learning.epochs or \
             learning.transfer_from to shorten",
            shared::cli::duration(self.seconds()),
            self.per_epoch,
            self.epochs
        )
    }

    fn write(&self, dir: &Path) -> Result<()> {
        let text = serde_json::to_string_pretty(self).map_err(|e| crate::Error::checkpoint(dir, e))?;
        Ok(shared::io::write_atomic(&dir.join(NAME).join(ESTIMATE_FILE), text.as_bytes())?)
    }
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

/// The refined models of one warm start: the full model fine-tuned at each λ to try,
/// and which one the validation split chose.
#[derive(Debug)]
pub struct Refined {
    /// The chosen model.
    pub chosen: Trained,
    /// (λ, best validation data loss) for every λ tried, in increasing λ.
    pub curve: Vec<(f64, f64)>,
}

/// The λ values a scene's full model is fine-tuned at: the fixed λ_topo, or the grid for
/// `"auto"`, in increasing order.
pub fn lambdas(scene: &shared::Scene) -> Vec<f64> {
    let mut v = match scene.learning.lambda_topo.fixed() {
        Some(l) => vec![l],
        None => scene.learning.lambda_grid.clone(),
    };
    v.sort_by(f64::total_cmp);
    v
}

/// The λ of lowest validation loss in `curve` (increasing λ; ties to the smaller λ).
pub fn choose(curve: &[(f64, f64)]) -> usize {
    let mut best = 0;
    for (k, &(_, v)) in curve.iter().enumerate() {
        if v < curve[best].1 {
            best = k;
        }
    }
    best
}

/// Fine-tunes the full model from `egnn` at every λ of [`lambdas`] (checkpoints in
/// `dir/pinn/<label>` for a fixed λ, `dir/pinn/<label>-lambda=<λ>` otherwise) and keeps the
/// one [`choose`] picks. Reads only the training and validation snapshots.
pub fn refine(
    scene: &shared::Scene,
    data: &Dataset,
    split: &Split,
    dir: &Path,
    label: &str,
    egnn: &Trained,
    config: &PinnConfig,
) -> Result<Refined> {
    let grid = lambdas(scene);
    let mut runs = Vec::with_capacity(grid.len());
    for &lambda in &grid {
        let mut c = config.clone();
        c.lambda_topo = lambda;
        let name = if grid.len() == 1 { label.to_string() } else { format!("{label}-lambda={lambda}") };
        runs.push(train_labelled(data, split, Domain::of(scene), &c, dir, &name, Some(egnn), None)?);
    }
    let curve: Vec<(f64, f64)> = grid.iter().zip(&runs).map(|(&l, t)| (l, t.state.best_validation_loss)).collect();
    let k = choose(&curve);
    let chosen = runs.swap_remove(k);
    if grid.len() > 1 {
        // The chosen checkpoint is also the run's `label` checkpoint (what `pinn predict`
        // and `pinn rollout` load).
        let from = checkpoint_dir(dir, &format!("{label}-lambda={}", grid[k]));
        let to = checkpoint_dir(dir, label);
        std::fs::create_dir_all(&to).map_err(|e| crate::Error::checkpoint(&to, e))?;
        for f in ["config.json", "scaling.json", "physics.json", "fourier.json", "split.json", "state.json", "best.bpk"]
        {
            shared::io::write_atomic(
                &to.join(f),
                &std::fs::read(from.join(f)).map_err(|e| crate::Error::checkpoint(from.join(f), e))?,
            )?;
        }
        let mut csv = String::from("lambda,validation_loss,chosen\n");
        for (j, (l, v)) in curve.iter().enumerate() {
            csv += &format!("{l},{v:e},{}\n", j == k);
        }
        shared::io::write_atomic(&dir.join(NAME).join("lambda.csv"), csv.as_bytes())?;
    }
    Ok(Refined { chosen, curve })
}

/// Reads `particles`, `pairs`, `edges`, trains the EGNN, its continuation and the full
/// model, writes the output tables and returns a one-line summary.
///
/// With `learning.transfer_from` set nothing is trained: the named checkpoint predicts
/// ([`crate::transfer::predict_run`]); a scene's EGNN must have been trained in its own
/// run directory first (`cargo xtask pipeline` does that).
pub fn run(scene: &shared::Scene, dir: &Path) -> std::result::Result<String, crate::Error> {
    if let Some(from) = &scene.learning.transfer_from {
        let model = crate::transfer::Source::resolve(from, dir)?.checkpoint();
        if !model.join("best.bpk").exists() {
            return Err(crate::Error::Transfer(format!(
                "learning.transfer_from = \"{from}\": no trained model in {} yet; `cargo xtask pipeline` trains it \
                 first, or run the pipeline on that scene",
                model.display()
            )));
        }
        return crate::transfer::predict_run(scene, dir, &model);
    }
    let data = SplitData::load(scene, dir)?;
    let split = data.split.clone();
    let domain = Domain::of(scene);
    let stage_epochs = scene.learning.epochs + scene.learning.finetune_epochs * (1 + lambdas(scene).len());
    let egnn_config = PinnConfig::egnn_only(scene);
    let egnn = train_labelled(&data.data, &split, domain, &egnn_config, dir, BASELINE, None, Some(stage_epochs))?;
    let control =
        train_labelled(&data.data, &split, domain, &PinnConfig::continuation(scene), dir, CONTROL, Some(&egnn), None)?;
    let config = PinnConfig::from_scene(scene).finetuned(scene);
    let refined = refine(scene, &data.data, &split, dir, FULL, &egnn, &config)?;
    let lines = outputs(scene, dir, &data, &[(&egnn, BASELINE, "egnn"), (&control, CONTROL, "continued")], &refined)?;
    record_scene(scene, dir)?;
    let t = &refined.chosen.state.timings;
    Ok(format!(
        "pinn: {} snapshots{} ({}/{}/{}), test {lines}; persistence {:.1}% of the full model's fine-tuning",
        data.data.snapshots.len(),
        if data.runs.len() > 1 { format!(" from {} simulations", data.runs.len()) } else { String::new() },
        split.train.len(),
        split.validation.len(),
        split.test.len(),
        100.0 * t.persistence / t.total().max(f64::MIN_POSITIVE)
    ))
}

/// Writes the scene into every checkpoint folder under `dir/pinn/`, so a checkpoint
/// copied elsewhere still names its cutoff and inputs ([`crate::transfer`]).
fn record_scene(scene: &shared::Scene, dir: &Path) -> Result<()> {
    let root = dir.join(NAME);
    let entries = std::fs::read_dir(&root).map_err(|e| crate::Error::checkpoint(&root, e))?;
    for entry in entries.flatten() {
        if entry.path().join("best.bpk").exists() {
            shared::io::write_atomic(&entry.path().join(crate::transfer::SCENE_FILE), scene.to_toml().as_bytes())?;
        }
    }
    Ok(())
}

/// Predicts every snapshot with the `others` (model, run label, condition) and the chosen
/// full model, writes the output tables and Table 1; returns the summaries.
fn outputs(
    scene: &shared::Scene,
    dir: &Path,
    data: &SplitData,
    others: &[(&Trained, &str, &str)],
    refined: &Refined,
) -> Result<String> {
    let snapshots = &data.data.snapshots;
    let mut out = Outputs::default();
    let mut lines = Vec::new();
    for (t, label, condition) in others {
        let mut part = Outputs::default();
        predict_all(t, snapshots, label, condition, 0.0, &mut part)?;
        lines.push(describe(label, t, &part));
        append_outputs(&mut out, part);
    }
    let full = &refined.chosen;
    let mut part = Outputs::default();
    predict_all(full, snapshots, FULL, "full", full.config.lambda_topo, &mut part)?;
    lines.insert(0, describe(FULL, full, &part));
    append_outputs(&mut out, part);
    let mut notes = vec![format!(
        "The refined models fine-tune the EGNN for {} epochs (one cosine cycle, topological form `{}`); \
         each keeps its weights of lowest validation data MSE, the warm start included.",
        full.config.epochs, full.config.topo_form
    )];
    if refined.curve.len() > 1 {
        let curve: Vec<String> = refined.curve.iter().map(|(l, v)| format!("λ {l}: {v:.6}")).collect();
        notes.push(format!(
            "λ_topo chosen on validation: {} (validation data loss {}).",
            full.config.lambda_topo,
            curve.join(", ")
        ));
    }
    if let Some(p) = &full.state.topo_prior {
        let split = &full.split;
        let truth = |idx: &[usize]| -> Result<f64> {
            let refs: Vec<&egnn::Snapshot> = idx.iter().map(|&i| &snapshots[i]).collect();
            p.truth_mean(&refs)
        };
        let beta = if p.form == shared::scene::LossForm::Prior {
            format!(", β* = ({}, {})", p.beta[0], p.beta[1])
        } else {
            String::new()
        };
        notes.push(format!(
            "The truth's L_topo ({} form, scale {:.4}{beta}): train {:.4}, validation {:.4}, test {:.4}.",
            p.form,
            p.scale,
            truth(&split.train)?,
            truth(&split.validation)?,
            truth(&split.test)?
        ));
    }
    write_table1(dir, &out, &notes)?;
    write_outputs(scene, data, out)?;
    Ok(lines.join("; "))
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
    let options =
        TrainOptions { checkpoint_dir: Some(checkpoint_dir(dir, FULL)), trace_steps: false, warm_start: None };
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
    let egnn_config = PinnConfig::egnn_only(scene);
    let domain = Domain::of(scene);
    let egnn = train_labelled(&data.data, &data.split, domain, &egnn_config, dir, BASELINE, None, None)?;
    let refined = Refined { chosen: online.trained, curve: Vec::new() };
    let lines = outputs(scene, dir, &data, &[(&egnn, BASELINE, "egnn")], &refined)?;
    let online_epochs = online.online_epochs;
    Ok(format!(
        "pinn (online: {} of {} epochs while simulating): test {lines}",
        online_epochs, refined.chosen.state.epochs_done
    ))
}

fn write_table1(dir: &Path, out: &Outputs, notes: &[String]) -> Result<()> {
    let mut text = crate::predict::markdown_table(&out.metrics);
    for n in notes {
        text += &format!("\n{n}\n");
    }
    Ok(shared::io::write_atomic(&dir.join(NAME).join("table1.md"), text.as_bytes())?)
}
