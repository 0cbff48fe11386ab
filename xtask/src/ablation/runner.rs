//! Running the manifest: [`run_one`] trains one row with a [`Trainer`] unless its result
//! is already there, [`run_rows`] runs many `jobs` at a time, and [`run_local`] is the
//! whole local study (plan, data, runs, aggregation).
//!
//! A run is skipped when its `metrics.parquet` carries the provenance [`run_provenance`]
//! expects: stage `ablation`, a hash of the scene (with the sweep lists of `[ablation]`
//! left out, so adding a strength does not redo the others) together with the run's
//! condition, λ and seed, and the hashes of the data tables. The trainer's code is not
//! part of it: after changing the training code, use a fresh `--out`.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use anyhow::{Context, Result, ensure};
use serde::{Deserialize, Serialize};
use shared::io::{read_provenance, write_table};
use shared::provenance::{Provenance, hash_json};
use shared::scene::{AblationConfig, RunSpec};
use shared::stage::table_path;
use shared::tables::MetricsTable;
use shared::{Scene, Table};

use super::{
    Aggregate, DATA_DIR, ERROR_FILE, RUN_RECORD, STAGE, Timing, aggregate, data_inputs, plan, prepare_data, write_plan,
};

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

pub(super) fn provenance_matches(found: &Provenance, expected: &Provenance) -> bool {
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
    let error_path = run_dir.join(ERROR_FILE);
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
            shared::io::write_atomic(&error_path, format!("{message}\n").as_bytes())?;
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
    shared::io::write_atomic(&run_dir.join(RUN_RECORD), serde_json::to_string_pretty(&record)?.as_bytes())?;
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
