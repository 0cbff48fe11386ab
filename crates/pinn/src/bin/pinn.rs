//! `pinn train` / `pinn predict`: the refinement stage's command line.

use std::path::PathBuf;

use anyhow::Result;
use clap::{Parser, Subcommand};
use egnn::Dataset;
use pinn::predict::{Outputs, markdown_table, predict_all};
use pinn::stage::{BASELINE, FULL, checkpoint_dir, write_outputs};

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
    /// Train the EGNN-alone baseline and the full model (checkpoints in <out>/pinn/), then
    /// write predictions, metrics and <out>/pinn/table1.md.
    Train {
        #[command(flatten)]
        common: Common,
        /// Override the scene's `learning.epochs`.
        #[arg(long)]
        epochs: Option<usize>,
    },
    /// Load the checkpoints in <out>/pinn/ and write predictions and metrics again.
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
        Command::Train { common, epochs } => {
            let mut scene = load_scene(&common.scene)?;
            if let Some(e) = epochs {
                scene.learning.epochs = e;
                scene.validate()?;
            }
            Ok(pinn::stage::run(&scene, &common.out)?)
        }
        Command::Predict { common } => {
            let scene = load_scene(&common.scene)?;
            let data = Dataset::load(&common.out)?;
            let mut out = Outputs::default();
            for (label, condition) in [(BASELINE, "egnn"), (FULL, "full")] {
                let trained = pinn::train::load(&checkpoint_dir(&common.out, label))?;
                let lambda = trained.config.lambda_topo;
                let mut part = Outputs::default();
                predict_all(&trained, &data.snapshots, label, condition, lambda, &mut part)?;
                pinn::stage::append_outputs(&mut out, part);
            }
            write_outputs(&scene, &common.out, &out)?;
            Ok(markdown_table(&out.metrics))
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
