//! `egnn train` / `egnn predict`: the EGNN stage's command line.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::{Parser, Subcommand};
use egnn::data::SplitData;
use egnn::stage::{RUN, checkpoint_dir, summary, write_outputs};
use egnn::train::{Checkpoint, TrainOptions, TrainingConfig, device, train};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(name = "egnn", about = "Train the E(2)-equivariant pair-force network and predict forces")]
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
    #[arg(long, default_value = "out")]
    out: PathBuf,
}

#[derive(Subcommand)]
enum Command {
    /// Train (checkpoint in <out>/egnn/), then write predictions and test metrics.
    Train {
        #[command(flatten)]
        common: Common,
        /// Continue from the checkpoint in <out>/egnn/ if there is one.
        #[arg(long)]
        resume: bool,
        /// Override the scene's `learning.epochs`.
        #[arg(long)]
        epochs: Option<usize>,
    },
    /// Load the checkpoint in <out>/egnn/ and write predictions and test metrics.
    Predict {
        #[command(flatten)]
        common: Common,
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
        Command::Train { common, resume, epochs } => {
            let scene = load_scene(&common.scene)?;
            let data = SplitData::load(&scene, &common.out)?;
            let mut config = TrainingConfig::from_scene(&scene);
            if let Some(e) = epochs {
                config.epochs = e;
            }
            let bar = ProgressBar::new(config.epochs as u64);
            bar.set_style(ProgressStyle::with_template("{bar:40} {pos}/{len} epochs {msg} [{elapsed}<{eta}]")?);
            let options = TrainOptions { checkpoint_dir: Some(checkpoint_dir(&common.out)), resume };
            let trained = train(&data.data.snapshots, &data.split, &config, &options, &mut |r| {
                bar.set_position(r.epoch as u64 + 1);
                bar.set_message(format!(
                    "train {:.4e} val {:.4e} lr {:.1e}",
                    r.train_loss, r.validation_loss, r.learning_rate
                ));
            })?;
            bar.finish_and_clear();
            let out = egnn::predict::predict_all(&trained, &data.data.snapshots, RUN);
            let line = summary(&trained, &out, data.data.snapshots.len());
            write_outputs(&scene, &data, out)?;
            Ok(line)
        }
        Command::Predict { common } => {
            let scene = load_scene(&common.scene)?;
            let data = SplitData::load(&scene, &common.out)?;
            let dir = checkpoint_dir(&common.out);
            let ck = Checkpoint::latest(&dir)?.with_context(|| format!("no checkpoint in {}", dir.display()))?;
            let trained = ck.load_best(&device())?;
            let out = egnn::predict::predict_all(&trained, &data.data.snapshots, RUN);
            let line = summary(&trained, &out, data.data.snapshots.len());
            write_outputs(&scene, &data, out)?;
            Ok(line)
        }
    }
}

fn main() {
    match run() {
        Ok(line) => println!("{line}"),
        Err(e) => {
            eprintln!("error: {}", e.to_string().replace('\n', " "));
            std::process::exit(1);
        }
    }
}
