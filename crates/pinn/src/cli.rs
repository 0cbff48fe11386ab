//! The `pinn` command: train the learning stage, predict again from its checkpoints, or
//! run the dynamics with a trained model in place of the pair law.

use std::path::Path;

use clap::{Parser, Subcommand, ValueEnum};
use egnn::SplitData;
use shared::Scene;
use shared::cli::SceneArgs;

use crate::predict::{Outputs, markdown_table, predict_all};
use crate::stage::{BASELINE, CONTROL, FULL, checkpoint_dir, write_outputs};

/// Train the EGNN and the stress-aware refinement; predict refined forces.
#[derive(Debug, Parser)]
#[command(name = "pinn", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// Which trained model drives a rollout.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Model {
    /// The full model (`<out>/pinn/pinn/`).
    Pinn,
    /// The EGNN baseline (`<out>/pinn/egnn/`).
    Egnn,
}

impl Model {
    /// The checkpoint label of the model.
    pub fn label(self) -> &'static str {
        match self {
            Model::Pinn => FULL,
            Model::Egnn => BASELINE,
        }
    }
}

/// The three modes.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train the EGNN to convergence, then fine-tune from it its data-only continuation and
    /// the full model (checkpoints in <out>/pinn/), then write predictions, metrics and
    /// <out>/pinn/table1.md.
    Train {
        /// Override the scene's `learning.epochs`.
        #[arg(long)]
        epochs: Option<usize>,
        /// Simulate the scene and train the full model on its snapshots as they are
        /// recorded (writes particles, pairs, fields and edges too).
        #[arg(long)]
        online: bool,
    },
    /// Load the checkpoints in <out>/pinn/ and write predictions and metrics again.
    Predict,
    /// Run the dynamics with a trained model in place of the pair law and compare MSD,
    /// orientation correlation and g(r) with a ground-truth rollout from the same start;
    /// writes <out>/pinn/rollout-<model>.csv.
    Rollout {
        /// Which trained model.
        #[arg(long, value_enum, default_value_t = Model::Pinn)]
        model: Model,
        /// Steps to run (default: the scene's `time.steps`).
        #[arg(long)]
        steps: Option<u64>,
        /// Keep a frame every this many steps.
        #[arg(long, default_value_t = 20)]
        every: u64,
    },
}

/// Runs the command; returns the text to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (mut scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    match args.command {
        Command::Train { epochs, online } => {
            if let Some(e) = epochs {
                scene.learning.epochs = e;
                scene.validate()?;
            }
            Ok(if online { crate::stage::run_online(&scene, &out)? } else { crate::stage::run(&scene, &out)? })
        }
        Command::Predict => predict_from_checkpoints(&scene, &out),
        Command::Rollout { model, steps, every } => rollout(&scene, &out, model, steps, every),
    }
}

/// Loads every checkpoint under `<out>/pinn/`, writes predictions and metrics again, and
/// returns Table 1.
pub fn predict_from_checkpoints(scene: &Scene, out: &Path) -> anyhow::Result<String> {
    let data = SplitData::load(scene, out)?;
    let mut outputs = Outputs::default();
    for (label, condition) in [(BASELINE, "egnn"), (CONTROL, "continued"), (FULL, "full")] {
        let dir = checkpoint_dir(out, label);
        if label == CONTROL && !dir.exists() {
            continue; // online runs train no continuation
        }
        let trained = crate::train::load(&dir)?;
        let lambda = trained.config.lambda_topo;
        let mut part = Outputs::default();
        predict_all(&trained, &data.data.snapshots, label, condition, lambda, &mut part)?;
        crate::stage::append_outputs(&mut outputs, part);
    }
    let table = markdown_table(&outputs.metrics);
    write_outputs(scene, &data, outputs)?;
    Ok(table)
}

/// Runs a learned-force rollout beside the ground truth, writes
/// `<out>/pinn/rollout-<model>.csv` and returns a one-line comparison.
pub fn rollout(scene: &Scene, out: &Path, model: Model, steps: Option<u64>, every: u64) -> anyhow::Result<String> {
    let label = model.label();
    let trained = crate::train::load(&checkpoint_dir(out, label))?;
    let mut learned = crate::rollout::LearnedForces::new(trained, label.to_string());
    let options = particles::rollout::RolloutOptions { steps, every: every.max(1), ..Default::default() };
    let c = crate::rollout::compare_rollouts(scene, &mut learned, &options)?;
    let path = out.join("pinn").join(format!("rollout-{label}.csv"));
    shared::io::write_atomic(&path, c.to_csv().as_bytes())?;
    let unstable = match &c.instability {
        Some(i) => format!("unstable at step {} ({}): {}", i.step, i.kind.name(), i.message),
        None => "stable throughout".to_string(),
    };
    Ok(match c.last() {
        Some(r) => format!(
            "rollout `{label}`: {} steps, {unstable}; at t = {:.3}: MSD {:.4} vs {:.4} (relative error {:+.3}), \
             ⟨e·e0⟩ {:.4} vs {:.4}, g(r) RMS difference {:.4}, position RMS {:.4}; {}",
            c.stable_steps,
            r.time,
            r.msd_model,
            r.msd_reference,
            r.msd_relative_error,
            r.orientation_model,
            r.orientation_reference,
            r.g_rms_difference,
            r.position_rms,
            path.display()
        ),
        None => format!("rollout `{label}`: no common frames; {unstable}"),
    })
}
