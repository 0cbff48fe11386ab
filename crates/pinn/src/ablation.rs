//! One run of the ablation study (DESIGN §8): the configuration of each condition, trained
//! on the simulated tables of a data directory and evaluated on the test split.
//!
//! | condition | model | loss |
//! |---|---|---|
//! | `full` | EGNN + refinement | L_data + λ_phys L_phys + λ L_topo (λ swept) |
//! | `egnn` (i) | EGNN alone | L_data |
//! | `refine` (ii) | EGNN + refinement | L_data + λ_phys L_phys |
//! | `l1` (iii) | EGNN + refinement | (ii) + s L_L1 |
//! | `l0` (iv) | EGNN + refinement + edge gates | (ii) + s L_L0 |
//! | `modularity` (v) | EGNN + refinement + community head | (ii) + s L_mod |
//!
//! Every condition uses the scene's sizes, optimizer and schedule with `ablation.epochs`
//! epochs, the run's seed (same initialisation of the shared parts, same split, same epoch
//! order across conditions: the seed drives them all) and the scene's split.

use std::path::Path;

use egnn::{Dataset, Split};
use shared::scene::{Condition, RunSpec};
use shared::tables::MetricsTable;

use crate::predict::{Outputs, predict_all};
use crate::train::{Domain, PinnConfig, Structure, TrainOptions, Trained, train};

/// The training configuration of `run` under `scene`.
pub fn config(scene: &shared::Scene, run: &RunSpec) -> PinnConfig {
    let mut c = match run.condition {
        Condition::Egnn => PinnConfig::egnn_only(scene),
        _ => PinnConfig::from_scene(scene),
    };
    c.epochs = scene.ablation.epochs;
    c.seed = run.seed;
    c.lambda_topo = 0.0;
    match run.condition {
        Condition::Full => c.lambda_topo = run.lambda,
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

/// Trains and evaluates one run; the checkpoint goes to `run_dir/checkpoint`.
pub fn train_one(scene: &shared::Scene, data: &Dataset, run: &RunSpec, run_dir: &Path) -> crate::Result<Trained> {
    let split = Split::from_scene(scene, data.snapshots.len())?;
    let options = TrainOptions { checkpoint_dir: Some(run_dir.join("checkpoint")), trace_steps: false };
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
    std::fs::write(run_dir.join("training.json"), state)?;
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
    let mut o = MetricsTable::default();
    o.run.push(t.run[r].clone());
    o.condition.push(t.condition[r].clone());
    o.seed.push(t.seed[r]);
    o.lambda.push(t.lambda[r]);
    o.split.push(t.split[r].clone());
    for (dst, src) in [
        (&mut o.mse, &t.mse),
        (&mut o.rmse, &t.rmse),
        (&mut o.mae, &t.mae),
        (&mut o.median_ae, &t.median_ae),
        (&mut o.mape, &t.mape),
        (&mut o.max_error, &t.max_error),
        (&mut o.max_error_x, &t.max_error_x),
        (&mut o.max_error_y, &t.max_error_y),
        (&mut o.r2, &t.r2),
        (&mut o.pair_r2, &t.pair_r2),
        (&mut o.h0_dominant_lifetime, &t.h0_dominant_lifetime),
        (&mut o.h1_mean_lifetime, &t.h1_mean_lifetime),
        (&mut o.h1_median_lifetime, &t.h1_median_lifetime),
        (&mut o.h1_bars_above_eps, &t.h1_bars_above_eps),
        (&mut o.spectral_gap, &t.spectral_gap),
        (&mut o.triangles, &t.triangles),
    ] {
        dst.push(src[r]);
    }
    o
}
