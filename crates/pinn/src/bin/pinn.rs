//! `pinn train` / `pinn predict`: the refinement stage's command line.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use egnn::SplitData;
use pinn::predict::{Outputs, markdown_table, predict_all};
use pinn::stage::{BASELINE, CONTROL, FULL, checkpoint_dir, write_outputs};

#[derive(Parser)]
#[command(name = "pinn", about = "Train the EGNN and the stress-aware refinement jointly; predict refined forces")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(clap::Args)]
struct Common {
    /// Scene file (default: the embedded paper scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run directory holding particles, pairs and edges.
    #[arg(long, default_value = "out/paper")]
    out: PathBuf,
}

#[derive(Subcommand)]
enum Command {
    /// Train the EGNN to convergence, then fine-tune from it its data-only continuation and
    /// the full model (checkpoints in <out>/pinn/), then write predictions, metrics and
    /// <out>/pinn/table1.md.
    Train {
        #[command(flatten)]
        common: Common,
        /// Override the scene's `learning.epochs`.
        #[arg(long)]
        epochs: Option<usize>,
        /// Simulate the scene and train the full model on its snapshots as they are
        /// recorded (writes particles, pairs, fields and edges too).
        #[arg(long)]
        online: bool,
    },
    /// Load the checkpoints in <out>/pinn/ and write predictions and metrics again.
    Predict {
        #[command(flatten)]
        common: Common,
    },
    /// Run the dynamics with a trained model in place of the pair law and compare MSD,
    /// orientation correlation and g(r) with a ground-truth rollout from the same start;
    /// writes <out>/pinn/rollout-<model>.csv.
    Rollout {
        #[command(flatten)]
        common: Common,
        /// Which trained model: `pinn` (the full model) or `egnn` (the baseline).
        #[arg(long, default_value = "pinn")]
        model: String,
        /// Steps to run (default: the scene's `time.steps`).
        #[arg(long)]
        steps: Option<u64>,
        /// Keep a frame every this many steps.
        #[arg(long, default_value_t = 20)]
        every: u64,
    },
}

fn load_scene(path: &Option<PathBuf>) -> Result<shared::Scene> {
    Ok(match path {
        Some(p) => shared::Scene::load(p)?,
        None => shared::Scene::embedded_default(),
    })
}

fn run() -> Result<String> {
    match Cli::parse().command {
        Command::Train { common, epochs, online } => {
            let mut scene = load_scene(&common.scene)?;
            if let Some(e) = epochs {
                scene.learning.epochs = e;
                scene.validate()?;
            }
            Ok(if online {
                pinn::stage::run_online(&scene, &common.out)?
            } else {
                pinn::stage::run(&scene, &common.out)?
            })
        }
        Command::Predict { common } => {
            let scene = load_scene(&common.scene)?;
            let data = SplitData::load(&scene, &common.out)?;
            let mut out = Outputs::default();
            for (label, condition) in [(BASELINE, "egnn"), (CONTROL, "continued"), (FULL, "full")] {
                let dir = checkpoint_dir(&common.out, label);
                if label == CONTROL && !dir.exists() {
                    continue; // online runs train no continuation
                }
                let trained = pinn::train::load(&dir)?;
                let lambda = trained.config.lambda_topo;
                let mut part = Outputs::default();
                predict_all(&trained, &data.data.snapshots, label, condition, lambda, &mut part)?;
                pinn::stage::append_outputs(&mut out, part);
            }
            let table = markdown_table(&out.metrics);
            write_outputs(&scene, &data, out)?;
            Ok(table)
        }
        Command::Rollout { common, model, steps, every } => {
            anyhow::ensure!(
                model == BASELINE || model == FULL,
                "--model must be `{BASELINE}` or `{FULL}`, not `{model}`"
            );
            let scene = load_scene(&common.scene)?;
            let trained = pinn::train::load(&checkpoint_dir(&common.out, &model))?;
            let mut learned = pinn::rollout::LearnedForces::new(trained, model.clone());
            let options = particles::rollout::RolloutOptions { steps, every: every.max(1), ..Default::default() };
            let c = pinn::rollout::compare_rollouts(&scene, &mut learned, &options)?;
            let path = common.out.join("pinn").join(format!("rollout-{model}.csv"));
            std::fs::write(&path, c.to_csv())?;
            let last = c.last().copied();
            let unstable = match &c.instability {
                Some(i) => format!("unstable at step {} ({}): {}", i.step, i.kind.name(), i.message),
                None => "stable throughout".to_string(),
            };
            Ok(match last {
                Some(r) => format!(
                    "rollout `{model}`: {} steps, {unstable}; at t = {:.3}: MSD {:.4} vs {:.4} (relative error {:+.3}), \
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
                None => format!("rollout `{model}`: no common frames; {unstable}"),
            })
        }
    }
}

fn main() {
    match run() {
        Ok(text) => println!("{text}"),
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            std::process::exit(1);
        }
    }
}
