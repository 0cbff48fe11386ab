//! The `pinn` command: train the learning stage, predict again from its checkpoints, or
//! run the dynamics with a trained model in place of the pair law.

use std::path::{Path, PathBuf};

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

/// Which trained model drives a rollout: one of the run's own, or a checkpoint directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum ModelChoice {
    /// `pinn` or `egnn`: the run's own checkpoint.
    Own(Model),
    /// A checkpoint directory (`<run>/pinn/<label>` of another run).
    Dir(PathBuf),
}

impl std::str::FromStr for ModelChoice {
    type Err = std::convert::Infallible;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Ok(match Model::from_str(s, true) {
            Ok(m) => ModelChoice::Own(m),
            Err(_) => ModelChoice::Dir(PathBuf::from(s)),
        })
    }
}

/// Which of a run's own trained models.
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
    /// Load the checkpoints in <out>/pinn/ and write predictions and metrics again; with
    /// --model, apply that checkpoint (trained on another run, any particle count) to
    /// <out>'s snapshots instead.
    Predict {
        /// A checkpoint directory, e.g. out/paper/pinn/egnn. The run must provide its
        /// inputs: the same force.cutoff, and a fluid if the model reads the stress.
        #[arg(long)]
        model: Option<PathBuf>,
    },
    /// Run the dynamics with a trained model in place of the pair law and compare MSD,
    /// orientation correlation and g(r) with a ground-truth rollout from the same start;
    /// writes <out>/pinn/rollout-<model>.csv.
    Rollout {
        /// `pinn` or `egnn` (the run's own checkpoints), or a checkpoint directory of
        /// another run (e.g. out/paper/pinn/egnn).
        #[arg(long, default_value = "pinn")]
        model: ModelChoice,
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
        Command::Predict { model: None } => predict_from_checkpoints(&scene, &out),
        Command::Predict { model: Some(dir) } => Ok(crate::transfer::predict_run(&scene, &out, &dir)?),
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
pub fn rollout(
    scene: &Scene,
    out: &Path,
    model: ModelChoice,
    steps: Option<u64>,
    every: u64,
) -> anyhow::Result<String> {
    let (trained, label) = match model {
        ModelChoice::Own(m) => (crate::train::load(&checkpoint_dir(out, m.label()))?, m.label().to_string()),
        ModelChoice::Dir(dir) => {
            let model = crate::transfer::Model::load(&dir)?;
            crate::transfer::check(&model, scene)?;
            let label = model.label();
            (model.trained, label)
        }
    };
    let mut learned = crate::rollout::LearnedForces::new(trained, label.clone());
    let options = particles::rollout::RolloutOptions { steps, every: every.max(1), ..Default::default() };
    let rc = crate::rollout::compare_rollouts(scene, &mut learned, &options)?;
    let c = &rc.comparison;
    let dir = out.join("pinn");
    std::fs::create_dir_all(&dir).map_err(|e| anyhow::anyhow!("{}: {e}", dir.display()))?;
    let path = dir.join(format!("rollout-{label}.csv"));
    shared::io::write_atomic(&path, c.to_csv().as_bytes())?;
    let unstable = match &c.instability {
        Some(i) => format!("unstable at step {} ({}): {}", i.step, i.kind.name(), i.message),
        None => "stable throughout".to_string(),
    };
    Ok(match c.last() {
        Some(r) => format!(
            "rollout `{label}`: {} steps, {unstable}; at t = {:.3}: MSD {:.4} vs {:.4} (relative error {:+.3}), \
             ⟨e·e0⟩ {:.4} vs {:.4}, g(r) RMS difference {:.4}, position RMS {:.4}; \
             {:.2} steps/s learned vs {:.2} ground truth ({} particles); {}",
            c.stable_steps,
            r.time,
            r.msd_model,
            r.msd_reference,
            r.msd_relative_error,
            r.orientation_model,
            r.orientation_reference,
            r.g_rms_difference,
            r.position_rms,
            rc.model_steps_per_second,
            rc.reference_steps_per_second,
            scene.particles.count,
            path.display()
        ),
        None => format!("rollout `{label}`: no common frames; {unstable}"),
    })
}
