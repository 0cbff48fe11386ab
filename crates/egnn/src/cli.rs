//! The `egnn` command: train the EGNN stage on a run directory, or predict with its
//! checkpoint.

use anyhow::Context;
use clap::{Parser, Subcommand};
use shared::cli::{SceneArgs, progress};

use crate::data::SplitData;
use crate::stage::{RUN, checkpoint_dir, summary, write_outputs};
use crate::train::{Checkpoint, TrainOptions, TrainingConfig, device, train};

/// Train the E(2)-equivariant pair-force network and predict forces.
#[derive(Debug, Parser)]
#[command(name = "egnn", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The two modes.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Train (checkpoint in <out>/egnn/), then write predictions and test metrics.
    Train {
        /// Continue from the checkpoint in <out>/egnn/ if there is one.
        #[arg(long)]
        resume: bool,
        /// Override the scene's `learning.epochs`.
        #[arg(long)]
        epochs: Option<usize>,
    },
    /// Load the checkpoint in <out>/egnn/ and write predictions and test metrics.
    Predict,
}

/// Runs the command; returns the summary line to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    let data = SplitData::load(&scene, &out)?;
    let trained = match args.command {
        Command::Train { resume, epochs } => {
            let mut config = TrainingConfig::from_scene(&scene);
            config.epochs = epochs.unwrap_or(config.epochs);
            let bar = progress("egnn", config.epochs as u64);
            let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(&out)), resume };
            let trained = train(&data.data.snapshots, &data.split, &config, &options, &mut |r| {
                bar.set_position(r.epoch as u64 + 1);
                bar.set_message(format!(
                    "egnn train {:.4e} val {:.4e} lr {:.1e}",
                    r.train_loss, r.validation_loss, r.learning_rate
                ));
            })?;
            bar.finish_and_clear();
            trained
        }
        Command::Predict => {
            let dir = checkpoint_dir(&out);
            let ck = Checkpoint::latest(&dir)?.with_context(|| format!("no checkpoint in {}", dir.display()))?;
            ck.load_best(&device())?
        }
    };
    let predictions = crate::predict::predict_all(&trained, &data.data.snapshots, RUN);
    let line = summary(&trained, &predictions, data.data.snapshots.len());
    write_outputs(&scene, &data, predictions)?;
    Ok(line)
}
