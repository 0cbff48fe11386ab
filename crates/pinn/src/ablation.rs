//! One run of the ablation study (model.md §8): the configuration of each condition,
//! fine-tuned from the seed's converged EGNN on the simulated tables of a data directory
//! and evaluated on the test split.
//!
//! | condition | model | loss |
//! |---|---|---|
//! | `full` | EGNN + refinement | L_data + λ_phys L_phys + λ L_topo (scene's form, λ swept) |
//! | `paper`, `prior`, `match` | EGNN + refinement | the same with that form of L_topo |
//! | `egnn` (i) | EGNN alone | L_data: the data-only continuation, the control |
//! | `refine` (ii) | EGNN + refinement | L_data + λ_phys L_phys |
//! | `l1` (iii) | EGNN + refinement | (ii) + s L_L1 |
//! | `l0` (iv) | EGNN + refinement + edge gates | (ii) + s L_L0 |
//! | `modularity` (v) | EGNN + refinement + community head | (ii) + s L_mod |
//!
//! Two-stage, as in the study: per seed the EGNN alone is trained to convergence once
//! (`learning.epochs`, patience `learning.patience`) into `<out>/base/seed=<s>/`, and
//! every arm of that seed fine-tunes it with the same schedule
//! ([`PinnConfig::finetuned`]: one cosine cycle of `learning.finetune_epochs` epochs, no
//! early stop, so every arm takes the same number of optimizer steps) and keeps its
//! weights of lowest validation data MSE, the warm start included. The first run of a
//! seed to need the base trains it while holding an exclusive lock on
//! `base/seed=<s>.lock`; runs started beside it (local jobs, Slurm tasks) wait for it
//! and then load it.

use std::path::{Path, PathBuf};

use egnn::{Dataset, Split};
use shared::scene::{Condition, RunSpec};
use shared::tables::MetricsTable;

use crate::predict::{Outputs, predict_all};
use crate::train::{Domain, PinnConfig, Structure, TrainOptions, Trained, WarmStart, train};

/// The fine-tuning configuration of `run` under `scene`.
pub fn config(scene: &shared::Scene, run: &RunSpec) -> PinnConfig {
    let mut c = match run.condition {
        Condition::Egnn => PinnConfig::egnn_only(scene),
        _ => PinnConfig::from_scene(scene),
    }
    .finetuned(scene);
    c.seed = run.seed;
    c.lambda_topo = 0.0;
    match run.condition {
        Condition::Full => c.lambda_topo = run.lambda,
        Condition::Paper | Condition::Prior | Condition::Match => {
            c.lambda_topo = run.lambda;
            c.topo_form = run.condition.form().expect("a form condition");
        }
        Condition::Egnn | Condition::Refine => {}
        Condition::L1 => c.structure = Structure::L1 { strength: run.lambda },
        Condition::L0 => {
            c.structure = Structure::L0 { strength: run.lambda };
            c.model.gates = true;
        }
        Condition::Modularity => {
            c.structure = Structure::Modularity { strength: run.lambda };
            c.model.communities = true;
        }
    }
    c
}

/// The base EGNN's configuration for `seed`: the EGNN alone, trained to convergence.
pub fn base_config(scene: &shared::Scene, seed: u64) -> PinnConfig {
    let mut c = PinnConfig::egnn_only(scene);
    c.seed = seed;
    c
}

/// The folder of the seed's base EGNN for a run folder `<out>/condition=…/lambda=…/seed=…`.
pub fn base_dir(run_dir: &Path, seed: u64) -> PathBuf {
    let out = run_dir.ancestors().nth(3).unwrap_or(Path::new("."));
    out.join("base").join(format!("seed={seed}"))
}

/// A fingerprint of the training data and the base configuration: a base whose
/// `fingerprint.json` differs is retrained.
fn fingerprint(data: &Dataset, split: &Split, config: &PinnConfig) -> String {
    let steps: Vec<u64> = data.snapshots.iter().map(|s| s.step).collect();
    let sum: f64 = data.snapshots.iter().flat_map(|s| s.force.iter().flatten()).map(|f| f[0] + 2.0 * f[1]).sum();
    serde_json::json!({ "config": config, "split": split, "steps": steps, "label_sum": sum.to_bits() }).to_string()
}

/// The converged EGNN of `seed`, trained on first use (see the module docs).
pub fn base(scene: &shared::Scene, data: &Dataset, split: &Split, seed: u64, run_dir: &Path) -> crate::Result<Trained> {
    let dir = base_dir(run_dir, seed);
    let parent = dir.parent().expect("base/seed=… has a parent");
    std::fs::create_dir_all(parent).map_err(|e| crate::Error::checkpoint(parent, e))?;
    let lock_path = dir.with_extension("lock");
    let lock = std::fs::OpenOptions::new()
        .create(true)
        .truncate(false)
        .write(true)
        .open(&lock_path)
        .map_err(|e| crate::Error::checkpoint(&lock_path, e))?;
    lock.lock().map_err(|e| crate::Error::checkpoint(&lock_path, e))?;
    let config = base_config(scene, seed);
    let print = fingerprint(data, split, &config);
    let marker = dir.join("fingerprint.json");
    if std::fs::read_to_string(&marker).ok().as_deref() == Some(print.as_str())
        && let Ok(t) = crate::train::load(&dir)
    {
        return Ok(t);
    }
    let options = TrainOptions { checkpoint_dir: Some(dir.clone()), trace_steps: false, warm_start: None };
    let trained = train(&data.snapshots, split, Domain::of(scene), &config, &options, &mut |_| {})?;
    shared::io::write_atomic(&marker, print.as_bytes())?;
    Ok(trained)
}

/// Fine-tunes and evaluates one run from its seed's base; the checkpoint goes to
/// `run_dir/checkpoint`.
pub fn train_one(scene: &shared::Scene, data: &Dataset, run: &RunSpec, run_dir: &Path) -> crate::Result<Trained> {
    let split = Split::from_scene(scene, data.snapshots.len())?;
    let egnn = base(scene, data, &split, run.seed, run_dir)?;
    let options = TrainOptions {
        checkpoint_dir: Some(run_dir.join("checkpoint")),
        trace_steps: false,
        warm_start: Some(WarmStart::of(&egnn)),
    };
    train(&data.snapshots, &split, Domain::of(scene), &config(scene, run), &options, &mut |_| {})
}

/// The `xtask ablation` trainer: loads `data_dir`, trains `run` and returns its `metrics`
/// rows (validation and test; `run` label left empty for the runner to fill).
pub fn train_run(
    scene: &shared::Scene,
    data_dir: &Path,
    run: &RunSpec,
    run_dir: &Path,
) -> anyhow::Result<MetricsTable> {
    let data = Dataset::load(data_dir)?;
    let trained = train_one(scene, &data, run, run_dir)?;
    let mut out = Outputs::default();
    predict_all(&trained, &data.snapshots, "", run.condition.name(), run.lambda, &mut out)?;
    let state = serde_json::to_string_pretty(&trained.state)?;
    shared::io::write_atomic(&run_dir.join("training.json"), state.as_bytes())?;
    // Test rows first (the runner wants one test row).
    let mut table = MetricsTable::default();
    use shared::tables::Table;
    for split in ["test", "validation"] {
        for r in 0..out.metrics.run.len() {
            if out.metrics.split[r] == split {
                table.append(row(&out.metrics, r));
            }
        }
    }
    Ok(table)
}

fn row(t: &MetricsTable, r: usize) -> MetricsTable {
    use shared::tables::Table;
    t.row(r)
}
