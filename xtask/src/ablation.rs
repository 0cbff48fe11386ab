//! `cargo xtask ablation`: the conditions × strengths × seeds study of DESIGN §8, run
//! locally or as a Slurm job array, with paired statistics of the full model against
//! every other condition.
//!
//! # Layout of the output folder (`--out`, default `out/<scene>/ablation`)
//!
//! ```text
//! manifest.csv        row,condition,lambda,seed,dir: one row per run
//! scene.toml          the resolved scene the runs use
//! data/               particles, pairs, fields, edges (the simulate and graph stages)
//! condition=full/lambda=0.05/seed=20261212/
//!     metrics.parquet the run's `metrics` table, provenance in the footer
//!     run.json        row, condition, λ, seed, status, seconds, start time
//!     error.txt       only when the run failed: the error
//! metrics.parquet     every finished run's rows concatenated (what the figures read)
//! statistics.csv      mean ± sd per condition/λ/metric, paired test against the full model
//! report.md           the same as tables, the missing and failed runs, the wall time
//! ```
//!
//! `--emit-slurm DIR` writes `manifest.csv` and `scene.toml` into DIR, which is then the
//! output folder of the jobs, with `data.sbatch` (`--prepare`: the data tables),
//! `array.sbatch` (`#SBATCH --array=0-(R-1)`, task K runs `--run-row K`),
//! `aggregate.sbatch` (`--aggregate DIR`), `submit.sh` chaining them with
//! `--dependency=afterok:<data>` and `--dependency=afterany:<array>`, and `logs/`.
//!
//! # The manifest
//!
//! [`plan`] expands the scene ([`shared::scene::AblationConfig::runs`]): the full model
//! at every `ablation.lambdas` value, EGNN only, EGNN + refinement, and the L1, L0 and
//! modularity penalties at each of their strengths, every one with the seeds
//! `scene.seed + k`, `k < seeds`. The local runner and the Slurm array execute the same
//! manifest: row K of `manifest.csv` is array task K.
//!
//! # Finished runs are not redone
//!
//! A run is skipped when its `metrics.parquet` carries the provenance [`run_provenance`]
//! expects: stage `ablation`, a hash of the scene (with the sweep lists of
//! `[ablation]` left out, so adding a strength does not redo the others) together with
//! the run's condition, λ and seed, and the hashes of the data tables. The trainer's
//! code is not part of it: after changing the training code, use a fresh `--out`.
//!
//! The data tables are simulated with `[learning]` and `[ablation]` at their defaults
//! ([`data_scene`]), since neither section changes the simulation or the graph, so
//! editing the sweep or the training settings does not re-simulate.
//!
//! # Plugging in the trainer
//!
//! [`trainer`] returns the [`Trainer`] the command uses; until one exists the command
//! stops with "no trainer" after writing the manifest. Any function with the signature
//! of [`Trainer::train`] is a trainer, so plugging one in is one line there.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, bail, ensure};
use serde::{Deserialize, Serialize};
use shared::Scene;
use shared::Table;
use shared::io::{read_provenance, read_table, write_table};
use shared::provenance::{Provenance, file_hash, hash_json};
use shared::scene::{AblationConfig, Condition, RunSpec};
use shared::stage::table_path;
use shared::tables::MetricsTable;

use crate::pipeline::StageOutcome;

/// Name of the manifest file in the output folder.
pub const MANIFEST: &str = "manifest.csv";
/// Header of the manifest.
pub const MANIFEST_HEADER: &str = "row,condition,lambda,seed,dir";
/// Folder of the simulated tables inside the output folder.
pub const DATA_DIR: &str = "data";
/// Stage name recorded in each run's provenance.
pub const STAGE: &str = "ablation";
/// Stage name of the concatenated `metrics.parquet`.
pub const AGGREGATE_STAGE: &str = "ablation-aggregate";
/// Name of the statistics table.
pub const STATISTICS: &str = "statistics.csv";
/// Name of the report.
pub const REPORT: &str = "report.md";

/// Regression metrics summarised in the report (columns of the `metrics` table).
pub const REGRESSION_METRICS: &[&str] = &["mse", "rmse", "mae", "median_ae", "mape", "max_error", "r2", "pair_r2"];
/// Topology-aware metrics summarised in the report.
pub const TOPOLOGY_METRICS: &[&str] = &[
    "h0_dominant_lifetime",
    "h1_mean_lifetime",
    "h1_median_lifetime",
    "h1_bars_above_eps",
    "spectral_gap",
    "triangles",
    "bottleneck_h0",
    "bottleneck_h1",
    "wasserstein_h0",
    "wasserstein_h1",
];

/// Trains one ablation run.
///
/// `scene` is the resolved scene (the trainer takes its sizes, optimiser and
/// fine-tuning schedule from `[learning]`); `data_dir` holds
/// the `particles`, `pairs`, `fields` and `edges` tables; `run` says the condition, the
/// strength (λ_topo for the full model) and the seed; `run_dir` exists and is the
/// run's own folder for anything else it wants to keep (checkpoints, predictions).
///
/// It returns the run's `metrics` table: exactly one row with `split = "test"`
/// (other splits may follow), `condition`, `lambda` and `seed` equal to the run's
/// (an empty `run` label is filled with the run's directory). The runner writes it to
/// `run_dir/metrics.parquet` with the run's provenance, so a trainer never deals with
/// provenance or with skipping finished runs.
pub trait Trainer: Sync {
    /// Trains and evaluates one run.
    fn train(&self, scene: &Scene, data_dir: &Path, run: &RunSpec, run_dir: &Path) -> Result<MetricsTable>;
}

impl<F> Trainer for F
where
    F: Fn(&Scene, &Path, &RunSpec, &Path) -> Result<MetricsTable> + Sync,
{
    fn train(&self, scene: &Scene, data_dir: &Path, run: &RunSpec, run_dir: &Path) -> Result<MetricsTable> {
        self(scene, data_dir, run, run_dir)
    }
}

/// The trainer of `cargo xtask ablation`: the pinn crate's joint training with each
/// condition's configuration ([`pinn::ablation`]).
pub fn trainer() -> Option<&'static dyn Trainer> {
    Some(&pinn::ablation::train_run)
}

/// `cargo xtask ablation` options.
#[derive(Debug, Clone, Default, clap::Args)]
pub struct AblationArgs {
    /// Scene file; default: the embedded `data/scenes/paper.toml`.
    #[arg(long, conflicts_with_all = ["run_row", "aggregate", "prepare"])]
    pub scene: Option<PathBuf>,
    /// Seeds per condition (overrides `ablation.seeds`).
    #[arg(long, conflicts_with_all = ["run_row", "aggregate", "prepare"])]
    pub seeds: Option<usize>,
    /// Runs trained at the same time by the local runner.
    #[arg(long, default_value_t = 1)]
    pub jobs: usize,
    /// Output folder; default `out/<scene name>/ablation`.
    #[arg(long, conflicts_with_all = ["emit_slurm", "run_row", "aggregate", "prepare"])]
    pub out: Option<PathBuf>,
    /// Write the manifest, the scene and Slurm scripts into DIR (the jobs then write
    /// their runs there too) instead of running anything.
    #[arg(long, value_name = "DIR", conflicts_with_all = ["run_row", "aggregate", "prepare"])]
    pub emit_slurm: Option<PathBuf>,
    /// Run only row K of `--manifest` (a Slurm array task); the data must be prepared.
    #[arg(long, value_name = "K", requires = "manifest", conflicts_with_all = ["aggregate", "prepare"])]
    pub run_row: Option<usize>,
    /// Manifest file; its folder is the output folder and holds `scene.toml`.
    #[arg(long, value_name = "FILE")]
    pub manifest: Option<PathBuf>,
    /// Only simulate the data tables for `--manifest` (the Slurm job before the array).
    #[arg(long, requires = "manifest", conflicts_with = "aggregate")]
    pub prepare: bool,
    /// Only aggregate the runs in DIR (an output folder) into metrics, statistics, report.
    #[arg(long, value_name = "DIR")]
    pub aggregate: Option<PathBuf>,
}

/// The runs of `scene`, with `seeds` overriding `ablation.seeds`. A fixed
/// `learning.lambda_topo` must be among `ablation.lambdas` (the full model there is the
/// reference of the paired tests); with `"auto"` the reference is, per seed, the full
/// model at the λ of lowest validation data loss.
pub fn plan(scene: &Scene, seeds: Option<usize>) -> Result<Vec<RunSpec>> {
    ensure!(
        scene.learning.split_by == shared::scene::SplitBy::Step,
        "learning.split_by = \"seed\": the ablation trains every run on one simulated data set split by \
         step (its seeds are training seeds); set learning.split_by = \"step\""
    );
    if let Some(reference) = scene.learning.lambda_topo.fixed()
        && !scene.ablation.lambdas.contains(&reference)
    {
        bail!(
            "learning.lambda_topo = {reference} is not in ablation.lambdas {:?}: the full model at it is the \
             reference of the paired tests",
            scene.ablation.lambdas
        );
    }
    Ok(scene.ablation.runs(scene.seed, seeds.unwrap_or(scene.ablation.seeds), scene.topology.loss)?)
}

fn write_atomic(path: &Path, text: &str) -> Result<()> {
    Ok(shared::io::write_atomic(path, text.as_bytes())?)
}

/// The manifest as CSV text.
pub fn manifest_csv(runs: &[RunSpec]) -> String {
    let mut s = format!("{MANIFEST_HEADER}\n");
    for r in runs {
        let _ = writeln!(s, "{},{},{},{},{}", r.row, r.condition, r.lambda, r.seed, r.dir());
    }
    s
}

/// Writes `scene.toml` and `manifest.csv` into `dir`.
pub fn write_plan(dir: &Path, scene: &Scene, runs: &[RunSpec]) -> Result<()> {
    std::fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_atomic(&dir.join("scene.toml"), &scene.to_toml())?;
    write_atomic(&dir.join(MANIFEST), &manifest_csv(runs))
}

/// Reads a manifest, checking the header, that rows are numbered 0, 1, … in order,
/// and that each `dir` is the one its condition, λ and seed give.
pub fn read_manifest(path: &Path) -> Result<Vec<RunSpec>> {
    let text = std::fs::read_to_string(path).with_context(|| format!("reading manifest {}", path.display()))?;
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default();
    ensure!(header == MANIFEST_HEADER, "{}: line 1 is `{header}`, expected `{MANIFEST_HEADER}`", path.display());
    let mut runs = Vec::new();
    for (k, line) in lines.enumerate() {
        let at = || format!("{}: line {}", path.display(), k + 2);
        let fields: Vec<&str> = line.split(',').collect();
        ensure!(fields.len() == 5, "{}: {} fields, expected 5 ({MANIFEST_HEADER})", at(), fields.len());
        let row: usize = fields[0].parse().with_context(|| format!("{}: column `row` = `{}`", at(), fields[0]))?;
        ensure!(row == runs.len(), "{}: column `row` = {row}, expected {} (rows in order from 0)", at(), runs.len());
        let condition = Condition::from_name(fields[1]).with_context(|| {
            let names: Vec<&str> = Condition::ALL.iter().map(|c| c.name()).collect();
            format!("{}: column `condition` = `{}` is not one of {names:?}", at(), fields[1])
        })?;
        let lambda: f64 = fields[2].parse().with_context(|| format!("{}: column `lambda` = `{}`", at(), fields[2]))?;
        ensure!(lambda.is_finite() && lambda >= 0.0, "{}: column `lambda` = {lambda} must be finite and >= 0", at());
        let seed: u64 = fields[3].parse().with_context(|| format!("{}: column `seed` = `{}`", at(), fields[3]))?;
        let run = RunSpec { row, condition, lambda, seed };
        ensure!(fields[4] == run.dir(), "{}: column `dir` = `{}`, expected `{}`", at(), fields[4], run.dir());
        runs.push(run);
    }
    Ok(runs)
}

/// The scene the data tables are simulated with: `[learning]` and `[ablation]` at
/// their defaults (neither changes the simulate or graph stages).
pub fn data_scene(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.learning = Default::default();
    s.ablation = AblationConfig::default();
    s
}

/// The stages that produce the training data, in order (`simulate`, `graph`).
pub fn data_stages() -> Vec<crate::pipeline::Stage> {
    crate::pipeline::stages()
        .into_iter()
        .filter(|s| s.name == particles::stage::NAME || s.name == graph::stage::NAME)
        .collect()
}

fn stage_paths(dir: &Path, tables: &[&str]) -> Vec<PathBuf> {
    tables.iter().map(|t| table_path(dir, t)).collect()
}

fn stage_is_current(stage: &crate::pipeline::Stage, scene: &Scene, dir: &Path) -> bool {
    let inputs = stage_paths(dir, stage.inputs);
    let outputs = stage_paths(dir, stage.outputs);
    let inputs: Vec<&Path> = inputs.iter().map(PathBuf::as_path).collect();
    let outputs: Vec<&Path> = outputs.iter().map(PathBuf::as_path).collect();
    shared::stage::is_up_to_date(stage.name, scene, &inputs, &outputs)
}

/// True when every data table in `data_dir` is up to date with `scene`.
pub fn data_is_current(scene: &Scene, data_dir: &Path) -> bool {
    let scene = data_scene(scene);
    data_stages().iter().all(|s| stage_is_current(s, &scene, data_dir))
}

/// Runs the data stages into `data_dir`, skipping those that are up to date.
pub fn prepare_data(scene: &Scene, data_dir: &Path) -> Result<Vec<StageOutcome>> {
    let scene = data_scene(scene);
    std::fs::create_dir_all(data_dir).with_context(|| format!("creating {}", data_dir.display()))?;
    let mut outcomes = Vec::new();
    for stage in data_stages() {
        if stage_is_current(&stage, &scene, data_dir) {
            eprintln!("{:<10} skipped (outputs up to date)", stage.name);
            outcomes.push(StageOutcome {
                stage: stage.name.into(),
                status: "skipped".into(),
                seconds: 0.0,
                summary: "outputs up to date".into(),
            });
            continue;
        }
        let started = Instant::now();
        let summary = (stage.run)(&scene, data_dir).with_context(|| format!("stage `{}`", stage.name))?;
        let seconds = started.elapsed().as_secs_f64();
        eprintln!("{:<10} {seconds:>8.2} s  {summary}", stage.name);
        outcomes.push(StageOutcome { stage: stage.name.into(), status: "ran".into(), seconds, summary });
    }
    Ok(outcomes)
}

/// Hashes of the data tables present in `data_dir` (file name → hash); an error when
/// there are none.
pub fn data_inputs(data_dir: &Path) -> Result<BTreeMap<String, String>> {
    let mut inputs = BTreeMap::new();
    for stage in data_stages() {
        for table in stage.outputs {
            let path = table_path(data_dir, table);
            if path.exists() {
                inputs.insert(format!("{table}.parquet"), file_hash(&path)?);
            }
        }
    }
    ensure!(!inputs.is_empty(), "no data tables in {}: prepare the data first (`--prepare`)", data_dir.display());
    Ok(inputs)
}

/// What identifies a run's result besides its data.
#[derive(Serialize)]
struct RunKey<'a> {
    scene: String,
    condition: &'a str,
    lambda: f64,
    seed: u64,
}

/// The provenance of a run's `metrics.parquet`, given the hashes of the data tables.
pub fn run_provenance(scene: &Scene, inputs: &BTreeMap<String, String>, run: &RunSpec) -> Provenance {
    // The sweep lists only say which runs exist, not how one is trained.
    let mut s = scene.clone();
    s.ablation = AblationConfig::default();
    let key = RunKey { scene: s.hash(), condition: run.condition.name(), lambda: run.lambda, seed: run.seed };
    let mut prov = Provenance::new(STAGE, env!("CARGO_PKG_VERSION"), &hash_json(&key), run.seed);
    prov.inputs = inputs.clone();
    prov
}

fn provenance_matches(found: &Provenance, expected: &Provenance) -> bool {
    found.stage == expected.stage
        && found.scene_hash == expected.scene_hash
        && found.seed == expected.seed
        && found.inputs == expected.inputs
}

/// Checks a run's metrics table: exactly one `test` row, every row of this run.
pub fn check_metrics(table: &MetricsTable, run: &RunSpec) -> Result<()> {
    table.checked_len().map_err(|e| anyhow::anyhow!("metrics table: {e}"))?;
    let tests = table.split.iter().filter(|s| *s == "test").count();
    ensure!(tests == 1, "metrics table has {tests} rows with split `test`, expected 1");
    for k in 0..table.len() {
        ensure!(
            table.condition[k] == run.condition.name() && table.lambda[k] == run.lambda && table.seed[k] == run.seed,
            "metrics row {k} is for condition `{}`, lambda {}, seed {}; the run is {}",
            table.condition[k],
            table.lambda[k],
            table.seed[k],
            run.dir()
        );
    }
    Ok(())
}

/// `run.json`: what happened to a run the last time it was attempted.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct RunRecord {
    /// Manifest row.
    pub row: usize,
    /// Condition name.
    pub condition: String,
    /// λ or penalty strength.
    pub lambda: f64,
    /// Training seed.
    pub seed: u64,
    /// `ok` or `failed`.
    pub status: String,
    /// Wall time of the attempt in seconds.
    pub seconds: f64,
    /// Start of the attempt, seconds since the Unix epoch.
    pub started_unix: f64,
}

/// What the runner did with one row.
#[derive(Debug, Clone, PartialEq)]
pub enum RunStatus {
    /// Trained now.
    Ran,
    /// Already finished with matching provenance.
    Skipped,
    /// Failed; the message is also in `error.txt`.
    Failed(String),
}

/// One row's outcome.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// The run.
    pub run: RunSpec,
    /// What happened.
    pub status: RunStatus,
    /// Seconds spent (0 when skipped).
    pub seconds: f64,
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic with a non-string payload".into()
    }
}

fn unix_now() -> f64 {
    SystemTime::now().duration_since(UNIX_EPOCH).map_or(0.0, |d| d.as_secs_f64())
}

/// Runs one row in `out` unless it is finished: trains, checks and writes the
/// metrics, or records the failure in `error.txt`. Never returns an error for a
/// failed run (that is [`RunStatus::Failed`]); errors only when `run.json` or
/// `error.txt` cannot be written.
pub fn run_one(
    trainer: &dyn Trainer,
    scene: &Scene,
    out: &Path,
    inputs: &BTreeMap<String, String>,
    run: &RunSpec,
) -> Result<RunOutcome> {
    let run_dir = out.join(run.dir());
    let metrics_path = table_path(&run_dir, "metrics");
    let expected = run_provenance(scene, inputs, run);
    if let Ok(Some(found)) = read_provenance(&metrics_path)
        && provenance_matches(&found, &expected)
    {
        return Ok(RunOutcome { run: run.clone(), status: RunStatus::Skipped, seconds: 0.0 });
    }
    std::fs::create_dir_all(&run_dir).with_context(|| format!("creating {}", run_dir.display()))?;
    let error_path = run_dir.join("error.txt");
    // A stale result must not sit beside a new failure.
    for stale in [&metrics_path, &error_path] {
        if stale.exists() {
            std::fs::remove_file(stale).with_context(|| format!("removing {}", stale.display()))?;
        }
    }
    let started_unix = unix_now();
    let started = Instant::now();
    let data_dir = out.join(DATA_DIR);
    let result =
        std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| trainer.train(scene, &data_dir, run, &run_dir)));
    let result: Result<()> = match result {
        Err(payload) => Err(anyhow::anyhow!("the trainer panicked: {}", panic_message(payload.as_ref()))),
        Ok(Err(e)) => Err(e),
        Ok(Ok(mut table)) => (|| {
            let label = run.dir();
            for r in &mut table.run {
                if r.is_empty() {
                    *r = label.clone();
                }
            }
            check_metrics(&table, run)?;
            write_table(&metrics_path, &table, &expected)?;
            Ok(())
        })(),
    };
    let seconds = started.elapsed().as_secs_f64();
    let status = match &result {
        Ok(()) => RunStatus::Ran,
        Err(e) => {
            let message = format!("{e:#}").replace('\n', " ");
            write_atomic(&error_path, &format!("{message}\n"))?;
            RunStatus::Failed(message)
        }
    };
    let record = RunRecord {
        row: run.row,
        condition: run.condition.name().into(),
        lambda: run.lambda,
        seed: run.seed,
        status: if status == RunStatus::Ran { "ok" } else { "failed" }.into(),
        seconds,
        started_unix,
    };
    write_atomic(&run_dir.join("run.json"), &serde_json::to_string_pretty(&record)?)?;
    Ok(RunOutcome { run: run.clone(), status, seconds })
}

/// Runs `runs` in `out` (data already prepared), `jobs` at a time, with a progress
/// bar and one line per finished run on stderr.
pub fn run_rows(
    trainer: &dyn Trainer,
    scene: &Scene,
    out: &Path,
    runs: &[RunSpec],
    jobs: usize,
) -> Result<Vec<RunOutcome>> {
    ensure!(jobs >= 1, "--jobs = {jobs}: must be >= 1");
    let inputs = data_inputs(&out.join(DATA_DIR))?;
    let bar = indicatif::ProgressBar::new(runs.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} runs  {msg}")
            .expect("a valid template")
            .progress_chars("=> "),
    );
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let results: Mutex<Vec<Option<Result<RunOutcome>>>> = Mutex::new((0..runs.len()).map(|_| None).collect());
    std::thread::scope(|s| {
        for _ in 0..jobs.min(runs.len()) {
            s.spawn(|| {
                loop {
                    let k = next.fetch_add(1, Ordering::Relaxed);
                    if k >= runs.len() {
                        break;
                    }
                    let outcome = run_one(trainer, scene, out, &inputs, &runs[k]);
                    let n = done.fetch_add(1, Ordering::Relaxed) + 1;
                    let line = match &outcome {
                        Ok(o) => match &o.status {
                            RunStatus::Ran => format!("ran     {} ({:.1} s)", o.run.dir(), o.seconds),
                            RunStatus::Skipped => format!("skipped {} (finished)", o.run.dir()),
                            RunStatus::Failed(m) => format!("FAILED  {} ({:.1} s): {m}", o.run.dir(), o.seconds),
                        },
                        Err(e) => format!("ERROR   {}: {e:#}", runs[k].dir()),
                    };
                    bar.suspend(|| eprintln!("[{n}/{}] {line}", runs.len()));
                    bar.inc(1);
                    bar.set_message(runs[k].dir());
                    results.lock().expect("no worker panics while holding the lock")[k] = Some(outcome);
                }
            });
        }
    });
    bar.finish_and_clear();
    results
        .into_inner()
        .expect("workers finished")
        .into_iter()
        .map(|r| r.expect("every row was taken by a worker"))
        .collect()
}

/// The state of one manifest row as the aggregation finds it.
#[derive(Debug, Clone, PartialEq)]
pub enum Found {
    /// Finished, provenance matching, metrics valid.
    Ok,
    /// `error.txt` exists: the message.
    Failed(String),
    /// `metrics.parquet` exists but is stale, unreadable or invalid: why.
    Invalid(String),
    /// Nothing there.
    Missing,
}

/// What [`aggregate`] found and wrote.
#[derive(Debug, Clone)]
pub struct Aggregate {
    /// Each manifest row and its state, in manifest order.
    pub rows: Vec<(RunSpec, Found)>,
    /// The statistics, one entry per condition/λ/metric.
    pub statistics: Vec<Statistic>,
    /// The report text.
    pub report: String,
}

/// Summary of one metric for one condition/λ over seeds, and its paired comparison
/// with the reference (the full model at `learning.lambda_topo`).
#[derive(Debug, Clone)]
pub struct Statistic {
    /// Condition.
    pub condition: Condition,
    /// λ or strength.
    pub lambda: f64,
    /// Metric (column of the `metrics` table).
    pub metric: &'static str,
    /// `regression` or `topology`.
    pub set: &'static str,
    /// Mean ± sd over the seeds with a value (None: no value).
    pub summary: Option<analysis::stats::MeanSd>,
    /// Paired test reference − this, over seeds where both have a value (None for the
    /// reference itself, or with fewer than two pairs).
    pub test: Option<analysis::stats::PairedTest>,
    /// Number of seeds where both have a value.
    pub pairs: usize,
}

/// The value of `metric` in row `k` (NaN when null).
pub fn metric_value(t: &MetricsTable, metric: &str, k: usize) -> Option<f64> {
    let col = match metric {
        "mse" => &t.mse,
        "rmse" => &t.rmse,
        "mae" => &t.mae,
        "median_ae" => &t.median_ae,
        "mape" => &t.mape,
        "max_error" => &t.max_error,
        "max_error_x" => &t.max_error_x,
        "max_error_y" => &t.max_error_y,
        "r2" => &t.r2,
        "pair_r2" => &t.pair_r2,
        "h0_dominant_lifetime" => &t.h0_dominant_lifetime,
        "h1_mean_lifetime" => &t.h1_mean_lifetime,
        "h1_median_lifetime" => &t.h1_median_lifetime,
        "h1_bars_above_eps" => &t.h1_bars_above_eps,
        "spectral_gap" => &t.spectral_gap,
        "triangles" => &t.triangles,
        "bottleneck_h0" => &t.bottleneck_h0,
        "bottleneck_h1" => &t.bottleneck_h1,
        "wasserstein_h0" => &t.wasserstein_h0,
        "wasserstein_h1" => &t.wasserstein_h1,
        "validation_loss" => &t.validation_loss,
        _ => return None,
    };
    col.get(k).copied()
}

fn inspect(
    scene: &Scene,
    out: &Path,
    inputs: Option<&BTreeMap<String, String>>,
    run: &RunSpec,
) -> (Found, Option<MetricsTable>) {
    let run_dir = out.join(run.dir());
    let metrics_path = table_path(&run_dir, "metrics");
    let error_path = run_dir.join("error.txt");
    if metrics_path.exists() {
        let check = || -> Result<MetricsTable> {
            let found = read_provenance(&metrics_path)?.context("no provenance in the footer")?;
            let inputs = inputs.context("the data tables are missing, so the provenance cannot be checked")?;
            ensure!(
                provenance_matches(&found, &run_provenance(scene, inputs, run)),
                "stale: its provenance does not match the scene, the run and the data"
            );
            let table: MetricsTable = read_table(&metrics_path)?;
            check_metrics(&table, run)?;
            Ok(table)
        };
        return match check() {
            Ok(t) => (Found::Ok, Some(t)),
            Err(e) => (Found::Invalid(format!("{e:#}").replace('\n', " ")), None),
        };
    }
    if error_path.exists() {
        let text = std::fs::read_to_string(&error_path).unwrap_or_else(|e| format!("(error.txt unreadable: {e})"));
        return (Found::Failed(text.lines().next().unwrap_or("").trim().to_string()), None);
    }
    (Found::Missing, None)
}

/// Significant-figure formatting for the report.
fn sig(x: f64) -> String {
    if x.is_nan() {
        "NaN".into()
    } else if x.is_infinite() {
        if x > 0.0 { "inf".into() } else { "-inf".into() }
    } else if x == 0.0 {
        "0".into()
    } else if (1e-3..1e5).contains(&x.abs()) {
        let digits = (3 - x.abs().log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.3e}")
    }
}

fn csv_num(x: Option<f64>) -> String {
    x.map_or(String::new(), |v| format!("{v}"))
}

/// The statistics table as CSV.
pub fn statistics_csv(stats: &[Statistic]) -> String {
    let mut s = String::from("condition,lambda,set,metric,n,mean,sd,n_pairs,mean_diff,sd_diff,t,df,p,d_z\n");
    for st in stats {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            st.condition,
            st.lambda,
            st.set,
            st.metric,
            st.summary.map_or(0, |m| m.n),
            csv_num(st.summary.map(|m| m.mean)),
            csv_num(st.summary.map(|m| m.sd)),
            st.pairs,
            csv_num(st.test.map(|t| t.mean_diff)),
            csv_num(st.test.map(|t| t.sd_diff)),
            csv_num(st.test.map(|t| t.t)),
            csv_num(st.test.map(|t| t.df)),
            csv_num(st.test.map(|t| t.p)),
            csv_num(st.test.map(|t| t.d_z)),
        );
    }
    s
}

/// Timing of the study, for the report.
#[derive(Debug, Clone, Copy, Default)]
pub struct Timing {
    /// Wall time of the invocation that ran the runs (local runner), seconds.
    pub wall_seconds: Option<f64>,
    /// Concurrent runs of that invocation.
    pub jobs: Option<usize>,
}

/// Reads every row's result in `out` (with `manifest.csv` and `scene.toml`), writes
/// `metrics.parquet` (all finished runs' rows), `statistics.csv` and `report.md`.
/// Missing, failed and invalid runs are listed in the report and left out of the
/// statistics; paired tests use the seeds both conditions finished.
pub fn aggregate(out: &Path, timing: Timing) -> Result<Aggregate> {
    let runs = read_manifest(&out.join(MANIFEST))?;
    let scene = Scene::load(out.join("scene.toml"))?;
    let inputs = data_inputs(&out.join(DATA_DIR)).ok();
    // NaN stands for "chosen per seed on validation" (`lambda_topo = "auto"`).
    let reference_lambda = scene.learning.lambda_topo.fixed().unwrap_or(f64::NAN);

    let mut rows = Vec::new();
    let mut all = MetricsTable::default();
    let mut agg_prov = Provenance::new(AGGREGATE_STAGE, env!("CARGO_PKG_VERSION"), &scene.hash(), scene.seed);
    // (condition, λ bits) → seed → test row values.
    let mut values: BTreeMap<(Condition, u64), BTreeMap<u64, MetricsTable>> = BTreeMap::new();
    let mut groups: Vec<(Condition, f64)> = Vec::new();
    for run in &runs {
        if !groups.iter().any(|g| g.0 == run.condition && g.1 == run.lambda) {
            groups.push((run.condition, run.lambda));
        }
        let (found, table) = inspect(&scene, out, inputs.as_ref(), run);
        if let Some(table) = table {
            let path = table_path(&out.join(run.dir()), "metrics");
            agg_prov.inputs.insert(format!("{}/metrics.parquet", run.dir()), file_hash(&path)?);
            let mut test = MetricsTable::default();
            let k = table.split.iter().position(|s| s == "test").expect("checked: one test row");
            test.append(slice_row(&table, k));
            values.entry((run.condition, run.lambda.to_bits())).or_default().insert(run.seed, test);
            all.append(table);
        }
        rows.push((run.clone(), found));
    }

    let mut chosen = BTreeMap::new();
    if reference_lambda.is_nan() {
        let mut lambdas: Vec<f64> = groups.iter().filter(|g| g.0 == Condition::Full).map(|g| g.1).collect();
        lambdas.sort_by(f64::total_cmp);
        let mut picked: BTreeMap<u64, (f64, MetricsTable)> = BTreeMap::new();
        for &l in &lambdas {
            for (seed, t) in values.get(&(Condition::Full, l.to_bits())).into_iter().flatten() {
                let v = metric_value(t, "validation_loss", 0).unwrap_or(f64::NAN);
                // Increasing λ, strict improvement: ties go to the smaller λ.
                let better = picked
                    .get(seed)
                    .is_none_or(|(_, best)| v < metric_value(best, "validation_loss", 0).unwrap_or(f64::NAN));
                if v.is_finite() && better {
                    picked.insert(*seed, (l, t.clone()));
                }
            }
        }
        chosen = picked.iter().map(|(s, (l, _))| (*s, *l)).collect();
        values.insert(
            (Condition::Full, reference_lambda.to_bits()),
            picked.into_iter().map(|(s, (_, t))| (s, t)).collect(),
        );
        groups.insert(0, (Condition::Full, reference_lambda));
    }
    let is_reference = |c: Condition, l: f64| c == Condition::Full && l.to_bits() == reference_lambda.to_bits();
    let reference = values.get(&(Condition::Full, reference_lambda.to_bits())).cloned().unwrap_or_default();
    let mut statistics = Vec::new();
    let sets = [("regression", REGRESSION_METRICS), ("topology", TOPOLOGY_METRICS)];
    for &(condition, lambda) in &groups {
        let is_reference = is_reference(condition, lambda);
        let by_seed = values.get(&(condition, lambda.to_bits())).cloned().unwrap_or_default();
        for (set, metrics) in sets {
            for &metric in metrics {
                let value = |t: &MetricsTable| metric_value(t, metric, 0).filter(|v| v.is_finite());
                let xs: Vec<f64> = by_seed.values().filter_map(value).collect();
                let summary = analysis::stats::mean_sd(&xs)?;
                let (mut a, mut b) = (Vec::new(), Vec::new());
                if !is_reference {
                    for (seed, t) in &by_seed {
                        if let (Some(r), Some(v)) = (reference.get(seed).and_then(value), value(t)) {
                            a.push(r);
                            b.push(v);
                        }
                    }
                }
                let test = analysis::stats::paired_t_test(&a, &b)?;
                statistics.push(Statistic { condition, lambda, metric, set, summary, test, pairs: a.len() });
            }
        }
    }

    table_write(out, &all, &agg_prov)?;
    write_atomic(&out.join(STATISTICS), &statistics_csv(&statistics))?;
    let verdicts = form_verdicts(&scene, &values, &groups)?;
    let convergence = convergence(out, &rows);
    let extra = Extra { chosen: &chosen, verdicts: &verdicts, convergence: &convergence };
    let report = render_report(&scene, &rows, &groups, &statistics, reference_lambda, &extra, timing, out);
    write_atomic(&out.join(REPORT), &report)?;
    Ok(Aggregate { rows, statistics, report })
}

fn table_write(out: &Path, all: &MetricsTable, prov: &Provenance) -> Result<()> {
    Ok(write_table(&table_path(out, "metrics"), all, prov)?)
}

fn slice_row(t: &MetricsTable, k: usize) -> MetricsTable {
    t.row(k)
}

fn run_records(out: &Path, runs: &[(RunSpec, Found)]) -> Vec<RunRecord> {
    runs.iter()
        .filter_map(|(r, _)| std::fs::read_to_string(out.join(r.dir()).join("run.json")).ok())
        .filter_map(|t| serde_json::from_str(&t).ok())
        .collect()
}

/// Report sections beyond the statistics.
struct Extra<'a> {
    /// Seed → λ chosen on validation (`"auto"`).
    chosen: &'a BTreeMap<u64, f64>,
    /// The per-form verdict section.
    verdicts: &'a str,
    /// The convergence section.
    convergence: &'a str,
}

/// Whether each run converged: its cosine cycle completed (`epochs_done` = its epochs) or
/// it stopped by patience after its best epoch, read from `training.json` and
/// `checkpoint/config.json`.
fn convergence(out: &Path, rows: &[(RunSpec, Found)]) -> String {
    let (mut done, mut not, mut unknown) = (0usize, Vec::new(), 0usize);
    let mut start = 0usize;
    for (r, f) in rows {
        if *f != Found::Ok {
            continue;
        }
        let dir = out.join(r.dir());
        let read =
            |p: PathBuf| -> Option<serde_json::Value> { serde_json::from_str(&std::fs::read_to_string(p).ok()?).ok() };
        let (Some(state), Some(config)) = (read(dir.join("training.json")), read(dir.join("checkpoint/config.json")))
        else {
            unknown += 1;
            continue;
        };
        let n = |v: &serde_json::Value, k: &str| v.get(k).and_then(serde_json::Value::as_u64);
        let epochs_done = n(&state, "epochs_done");
        let epochs = n(&config, "epochs");
        let early = state.get("stopped_early").and_then(serde_json::Value::as_bool) == Some(true);
        let best = n(&state, "best_epoch");
        if state.get("best_is_start").and_then(serde_json::Value::as_bool) == Some(true) {
            start += 1;
        }
        let ok = epochs_done.is_some() && (epochs_done == epochs || (early && best < epochs_done));
        if ok {
            done += 1;
        } else {
            not.push(r.dir());
        }
    }
    let mut s = String::from(
        "## Convergence

",
    );
    let _ = writeln!(
        s,
        "Every arm fine-tunes its seed's converged EGNN for the same number of optimizer steps. {done} finished runs \
         completed their cycle (or stopped by patience after their best epoch); {} did not{}; {unknown} have no \
         training record. {start} kept the warm start itself (no epoch improved its validation loss).\n",
        not.len(),
        if not.is_empty() { String::new() } else { format!(": {}", not.join(", ")) },
    );
    s
}

/// For each topological form: at each non-zero λ, the paired difference against the
/// refinement without a structural term (`refine`) in R² and in the diagram distances,
/// and what that says.
fn form_verdicts(
    scene: &Scene,
    values: &BTreeMap<(Condition, u64), BTreeMap<u64, MetricsTable>>,
    groups: &[(Condition, f64)],
) -> Result<String> {
    let mut s = String::from("## Did the topological term help?\n\n");
    let _ = writeln!(
        s,
        "Each form at each λ against `refine` (the same fine-tuning without L_topo), paired over seeds: mean \
         difference form − refine, `p`, `d_z`. Forces: R² (higher is better). Diagrams: the 1-Wasserstein \
         distances to the true network's diagram, H0 and H1 (lower is closer). A difference counts at p < 0.05.\n"
    );
    let Some(base) = values.get(&(Condition::Refine, 0f64.to_bits())) else {
        let _ = writeln!(s, "No finished `refine` runs: nothing to compare with.\n");
        return Ok(s);
    };
    let _ = writeln!(
        s,
        "| form | λ | ΔR² (p, d_z) | ΔW1 H0 (p, d_z) | ΔW1 H1 (p, d_z) | verdict |\n|---|---|---|---|---|---|"
    );
    for &(c, l) in groups {
        let form = match c {
            Condition::Full if l.is_finite() && l > 0.0 => scene.topology.loss,
            Condition::Paper | Condition::Prior | Condition::Match => c.form().expect("a form condition"),
            _ => continue,
        };
        let Some(by_seed) = values.get(&(c, l.to_bits())) else { continue };
        let mut cells = Vec::new();
        let mut signs = Vec::new();
        for (metric, higher_better) in [("r2", true), ("wasserstein_h0", false), ("wasserstein_h1", false)] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            for (seed, t) in by_seed {
                let v = metric_value(t, metric, 0).filter(|v| v.is_finite());
                let r = base.get(seed).and_then(|t| metric_value(t, metric, 0)).filter(|v| v.is_finite());
                if let (Some(v), Some(r)) = (v, r) {
                    a.push(v);
                    b.push(r);
                }
            }
            match analysis::stats::paired_t_test(&a, &b)? {
                Some(t) => {
                    cells.push(format!("{} ({}, {})", sig(t.mean_diff), sig(t.p), sig(t.d_z)));
                    let better = if higher_better { t.mean_diff > 0.0 } else { t.mean_diff < 0.0 };
                    signs.push(if t.p < 0.05 { Some(better) } else { None });
                }
                None => {
                    cells.push("–".into());
                    signs.push(None);
                }
            }
        }
        let word = |x: Option<bool>, what: &str| match x {
            Some(true) => format!("{what} better"),
            Some(false) => format!("{what} worse"),
            None => format!("{what}: no significant change"),
        };
        let verdict = format!(
            "{}; {}; {}",
            word(signs[0], "forces"),
            word(signs[1], "H0 diagrams"),
            word(signs[2], "H1 diagrams")
        );
        let _ = writeln!(s, "| {form} | {l} | {} | {} | {} | {verdict} |", cells[0], cells[1], cells[2]);
    }
    let _ = writeln!(s);
    Ok(s)
}

fn render_report(
    scene: &Scene,
    rows: &[(RunSpec, Found)],
    groups: &[(Condition, f64)],
    statistics: &[Statistic],
    reference_lambda: f64,
    extra: &Extra<'_>,
    timing: Timing,
    out: &Path,
) -> String {
    let mut s = String::new();
    let seeds: BTreeSet<u64> = rows.iter().map(|(r, _)| r.seed).collect();
    let ok = rows.iter().filter(|(_, f)| *f == Found::Ok).count();
    let _ = writeln!(s, "# Ablation of scene `{}`\n", scene.name);
    let _ = writeln!(
        s,
        "{} runs in the manifest ({} conditions/strengths × {} seeds: {}); {ok} finished, {} not.\n",
        rows.len(),
        groups.len(),
        seeds.len(),
        seeds.iter().map(u64::to_string).collect::<Vec<_>>().join(", "),
        rows.len() - ok
    );
    let _ = writeln!(s, "## Wall time\n");
    match (timing.wall_seconds, timing.jobs) {
        (Some(w), Some(j)) => {
            let _ = writeln!(s, "- This invocation (local runner, {j} job(s) at a time): {w:.1} s.");
        }
        (Some(w), None) => {
            let _ = writeln!(s, "- This invocation: {w:.1} s.");
        }
        _ => {}
    }
    let records = run_records(out, rows);
    if records.is_empty() && timing.wall_seconds.is_none() {
        let _ = writeln!(s, "- Not recorded: no run has a `run.json` yet.");
    }
    if !records.is_empty() {
        let total: f64 = records.iter().map(|r| r.seconds).sum();
        let first = records.iter().map(|r| r.started_unix).fold(f64::INFINITY, f64::min);
        let last = records.iter().map(|r| r.started_unix + r.seconds).fold(f64::NEG_INFINITY, f64::max);
        let _ = writeln!(
            s,
            "- Training time summed over the {} runs with a `run.json` (last attempt each): {total:.1} s; from the \
             first start to the last end: {:.1} s.",
            records.len(),
            last - first
        );
    }
    let _ = writeln!(s);

    let not_ok: Vec<&(RunSpec, Found)> = rows.iter().filter(|(_, f)| *f != Found::Ok).collect();
    let _ = writeln!(s, "## Runs missing or failed\n");
    if not_ok.is_empty() {
        let _ = writeln!(s, "None: every run of the manifest finished.\n");
    } else {
        let _ = writeln!(s, "Left out of the statistics below.\n\n| row | run | state | detail |\n|---|---|---|---|");
        for (r, f) in not_ok {
            let (state, detail) = match f {
                Found::Failed(m) => ("failed", m.as_str()),
                Found::Invalid(m) => ("invalid", m.as_str()),
                Found::Missing => ("missing", "no metrics.parquet, no error.txt"),
                Found::Ok => unreachable!(),
            };
            let _ = writeln!(s, "| {} | `{}` | {state} | {} |", r.row, r.dir(), detail.replace('|', "\\|"));
        }
        let _ = writeln!(s);
    }

    let _ = writeln!(s, "{}", extra.convergence);
    if !extra.chosen.is_empty() {
        let picks: Vec<String> = extra.chosen.iter().map(|(s, l)| format!("seed {s}: λ {l}")).collect();
        let _ = writeln!(
            s,
            "## λ_topo chosen on validation\n\n`learning.lambda_topo = \"auto\"`: per seed, the full model at the \
             λ of lowest validation data loss (ties to the smaller λ) is the reference `full λ_topo=auto`: {}.\n",
            picks.join(", ")
        );
    }
    let _ = writeln!(s, "{}", extra.verdicts);
    let label = |c: Condition, l: f64| match c {
        Condition::Egnn => "egnn (data-only continuation)".to_string(),
        Condition::Refine => c.name().to_string(),
        Condition::Full if l.is_nan() => format!("full ({}) λ_topo=auto", scene.topology.loss),
        Condition::Full => format!("full ({}) λ_topo={l}", scene.topology.loss),
        Condition::Paper | Condition::Prior | Condition::Match => format!("{c} λ_topo={l}"),
        _ => format!("{c} strength={l}"),
    };
    let find = |c: Condition, l: f64, m: &str| {
        statistics
            .iter()
            .find(|st| st.condition == c && st.lambda.to_bits() == l.to_bits() && st.metric == m)
            .expect("every cell computed")
    };
    for (set, metrics) in
        [("Regression (test split)", REGRESSION_METRICS), ("Topology-aware (test split)", TOPOLOGY_METRICS)]
    {
        let _ = writeln!(s, "## {set}: mean ± sd over seeds (n)\n");
        let _ = writeln!(s, "| condition | {} |", metrics.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(metrics.len()));
        for &(c, l) in groups {
            let cells: Vec<String> = metrics
                .iter()
                .map(|m| match find(c, l, m).summary {
                    None => "–".into(),
                    Some(ms) if ms.n == 1 => format!("{} (1)", sig(ms.mean)),
                    Some(ms) => format!("{} ± {} ({})", sig(ms.mean), sig(ms.sd), ms.n),
                })
                .collect();
            let _ = writeln!(s, "| {} | {} |", label(c, l), cells.join(" | "));
        }
        let _ = writeln!(s);
    }

    let _ = writeln!(s, "## Paired tests: {} against each condition\n", label(Condition::Full, reference_lambda));
    let _ = writeln!(
        s,
        "Two-sided paired t-test over the seeds both finished (differences full − other, so a negative d_z on an \
         error metric means the full model's error is lower); each cell is `p / d_z (pairs)`, `–` with fewer than \
         two pairs. `statistics.csv` has t, df and the mean difference as well.\n"
    );
    for (set, metrics) in [("Regression", REGRESSION_METRICS), ("Topology-aware", TOPOLOGY_METRICS)] {
        let _ = writeln!(s, "### {set}\n");
        let _ = writeln!(s, "| against | {} |", metrics.join(" | "));
        let _ = writeln!(s, "|---|{}", "---|".repeat(metrics.len()));
        for &(c, l) in groups {
            if c == Condition::Full && l.to_bits() == reference_lambda.to_bits() {
                continue;
            }
            let cells: Vec<String> = metrics
                .iter()
                .map(|m| {
                    let st = find(c, l, m);
                    match st.test {
                        None => "–".into(),
                        Some(t) => format!("{} / {} ({})", sig(t.p), sig(t.d_z), t.n),
                    }
                })
                .collect();
            let _ = writeln!(s, "| {} | {} |", label(c, l), cells.join(" | "));
        }
        let _ = writeln!(s);
    }
    s
}

/// The Slurm files of [`emit_slurm`]: (file name, text).
pub fn slurm_files(dir: &Path, runs: usize, bin: &Path) -> Vec<(&'static str, String)> {
    let dir = dir.display();
    let bin = bin.display();
    let common = format!(
        "#SBATCH --output={dir}/logs/%x-%A_%a.out\n\
         #SBATCH --cpus-per-task=2\n\
         set -euo pipefail\n\
         export RAYON_NUM_THREADS=\"${{SLURM_CPUS_PER_TASK:-2}}\"\n\
         BIN=\"${{ACTIVEFORCE_XTASK:-{bin}}}\"\n"
    );
    let data = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-data\n{common}\
         exec \"$BIN\" ablation --prepare --manifest {dir}/{MANIFEST}\n"
    );
    let array = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-run\n#SBATCH --array=0-{last}\n{common}\
         exec \"$BIN\" ablation --run-row \"$SLURM_ARRAY_TASK_ID\" --manifest {dir}/{MANIFEST}\n",
        last = runs - 1
    );
    let aggregate = format!(
        "#!/bin/bash\n#SBATCH --job-name=ablation-aggregate\n{common}\
         exec \"$BIN\" ablation --aggregate {dir}\n"
    );
    let submit = format!(
        "#!/bin/bash\n\
         # Submits the data job, the {runs}-task array after it, and the aggregation after the array\n\
         # (afterany: it runs even when some tasks fail, and lists them). Arguments go to every\n\
         # sbatch call, e.g. ./submit.sh --partition=cpu --account=myproject --time=02:00:00\n\
         set -euo pipefail\n\
         cd {dir}\n\
         data=$(sbatch --parsable \"$@\" data.sbatch); data=${{data%%;*}}\n\
         array=$(sbatch --parsable \"$@\" --dependency=afterok:$data array.sbatch); array=${{array%%;*}}\n\
         aggregate=$(sbatch --parsable \"$@\" --dependency=afterany:$array aggregate.sbatch); aggregate=${{aggregate%%;*}}\n\
         echo \"data job $data, array job $array ({runs} tasks), aggregation job $aggregate\"\n"
    );
    vec![("data.sbatch", data), ("array.sbatch", array), ("aggregate.sbatch", aggregate), ("submit.sh", submit)]
}

/// Writes the manifest, the scene and the Slurm scripts into `dir`, which becomes the
/// output folder of the jobs. `bin` is the xtask binary the jobs run.
pub fn emit_slurm(dir: &Path, scene: &Scene, runs: &[RunSpec], bin: &Path) -> Result<()> {
    ensure!(!runs.is_empty(), "the manifest has no runs");
    write_plan(dir, scene, runs)?;
    std::fs::create_dir_all(dir.join("logs")).with_context(|| format!("creating {}/logs", dir.display()))?;
    let dir = std::fs::canonicalize(dir).with_context(|| format!("resolving {}", dir.display()))?;
    for (name, text) in slurm_files(&dir, runs.len(), bin) {
        let path = dir.join(name);
        write_atomic(&path, &text)?;
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o755))
                .with_context(|| format!("making {} executable", path.display()))?;
        }
    }
    Ok(())
}

fn manifest_dir(manifest: &Path) -> PathBuf {
    match manifest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    }
}

fn no_trainer() -> anyhow::Error {
    anyhow::anyhow!(
        "no trainer: the ablation needs the pinn trainer, which is not plugged in yet (xtask::ablation::trainer \
         returns None)"
    )
}

/// The command.
pub fn run(args: &AblationArgs) -> Result<()> {
    if let Some(dir) = &args.aggregate {
        let agg = aggregate(dir, Timing::default())?;
        let ok = agg.rows.iter().filter(|(_, f)| *f == Found::Ok).count();
        eprintln!("ablation: aggregated {ok} of {} runs; report in {}", agg.rows.len(), dir.join(REPORT).display());
        return Ok(());
    }
    if let Some(manifest) = &args.manifest {
        let out = manifest_dir(manifest);
        let runs = read_manifest(manifest)?;
        let scene = Scene::load(out.join("scene.toml"))?;
        if args.prepare {
            let started = Instant::now();
            prepare_data(&scene, &out.join(DATA_DIR))?;
            eprintln!("ablation: data in {} ({:.1} s)", out.join(DATA_DIR).display(), started.elapsed().as_secs_f64());
            return Ok(());
        }
        let k = args.run_row.context("--manifest needs --run-row K or --prepare")?;
        let run =
            runs.get(k).with_context(|| format!("--run-row {k}: {} has rows 0..{}", manifest.display(), runs.len()))?;
        ensure!(
            data_is_current(&scene, &out.join(DATA_DIR)),
            "the data in {} is missing or not up to date with {}: run `xtask ablation --prepare --manifest {}` first",
            out.join(DATA_DIR).display(),
            out.join("scene.toml").display(),
            manifest.display()
        );
        let trainer = trainer().ok_or_else(no_trainer)?;
        let inputs = data_inputs(&out.join(DATA_DIR))?;
        let outcome = run_one(trainer, &scene, &out, &inputs, run)?;
        match outcome.status {
            RunStatus::Skipped => eprintln!("ablation: row {k} ({}) is finished, skipped", run.dir()),
            RunStatus::Ran => eprintln!("ablation: row {k} ({}) ran in {:.1} s", run.dir(), outcome.seconds),
            RunStatus::Failed(m) => bail!("row {k} ({}) failed: {m}", run.dir()),
        }
        return Ok(());
    }

    let scene = match &args.scene {
        Some(p) => Scene::load(p)?,
        None => Scene::embedded_default(),
    };
    let runs = plan(&scene, args.seeds)?;
    if let Some(dir) = &args.emit_slurm {
        let bin = crate::workspace_root().join("target/release/xtask");
        emit_slurm(dir, &scene, &runs, &bin)?;
        eprintln!(
            "ablation: {} runs; manifest, scene and Slurm scripts in {} (submit with {}/submit.sh after \
             `cargo build --release -p xtask`)",
            runs.len(),
            dir.display(),
            dir.display()
        );
        return Ok(());
    }

    let out = args.out.clone().unwrap_or_else(|| PathBuf::from("out").join(&scene.name).join("ablation"));
    let Some(trainer) = trainer() else {
        write_plan(&out, &scene, &runs)?;
        return Err(no_trainer());
    };
    let local = run_local(trainer, &scene, args.seeds, &out, args.jobs)?;
    let count = |f: fn(&RunStatus) -> bool| local.outcomes.iter().filter(|o| f(&o.status)).count();
    let ran = count(|s| *s == RunStatus::Ran);
    let skipped = count(|s| *s == RunStatus::Skipped);
    let failed = count(|s| matches!(s, RunStatus::Failed(_)));
    eprintln!(
        "ablation: {} runs: {ran} ran, {skipped} skipped, {failed} failed; wall time {:.1} s; report in {}",
        runs.len(),
        local.wall_seconds,
        out.join(REPORT).display()
    );
    ensure!(failed == 0, "{failed} of {} runs failed (listed in {})", runs.len(), out.join(REPORT).display());
    Ok(())
}

/// What [`run_local`] did.
#[derive(Debug, Clone)]
pub struct LocalRun {
    /// Each manifest row's outcome, in order.
    pub outcomes: Vec<RunOutcome>,
    /// The aggregation written afterwards.
    pub aggregate: Aggregate,
    /// Wall time of data preparation plus all runs, seconds.
    pub wall_seconds: f64,
}

/// The local ablation: writes the plan of `scene` into `out`, prepares the data, runs
/// every row `jobs` at a time (finished runs skipped, failures recorded) and
/// aggregates. Failed runs are not an error here; they are in the outcomes and the
/// report.
pub fn run_local(
    trainer: &dyn Trainer,
    scene: &Scene,
    seeds: Option<usize>,
    out: &Path,
    jobs: usize,
) -> Result<LocalRun> {
    let runs = plan(scene, seeds)?;
    write_plan(out, scene, &runs)?;
    let started = Instant::now();
    prepare_data(scene, &out.join(DATA_DIR))?;
    let outcomes = run_rows(trainer, scene, out, &runs, jobs)?;
    let wall_seconds = started.elapsed().as_secs_f64();
    let aggregate = aggregate(out, Timing { wall_seconds: Some(wall_seconds), jobs: Some(jobs) })?;
    Ok(LocalRun { outcomes, aggregate, wall_seconds })
}
