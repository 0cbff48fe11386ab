//! `simulate`: scene → `particles`, `pairs`, `fields` tables (see the particles crate).

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};
use particles::run::{RunOptions, simulate};
use particles::stage;

/// Simulate active Brownian particles (and the fluid) and write the ground-truth tables.
#[derive(Debug, Parser)]
#[command(name = "simulate", version)]
struct Cli {
    /// Scene file (default: the embedded paper scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run directory for the tables.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Rayon threads (default: all cores). The tables do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Checkpoint file (written every --checkpoint-every steps, at --stop-after, and
    /// with the last good state when the time step is too large).
    #[arg(long)]
    checkpoint: Option<PathBuf>,
    /// Steps between checkpoints (0: none besides the above).
    #[arg(long, default_value_t = 0)]
    checkpoint_every: u64,
    /// Resume from --checkpoint if it exists.
    #[arg(long)]
    resume: bool,
    /// Stop after this many steps (writing the checkpoint, no tables), as if interrupted.
    #[arg(long)]
    stop_after: Option<u64>,
}

fn main() {
    if let Err(e) = run(Cli::parse()) {
        eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}

fn run(cli: Cli) -> anyhow::Result<()> {
    let scene = match &cli.scene {
        Some(p) => shared::Scene::load(p)?,
        None => shared::Scene::embedded_default(),
    };
    if let Some(n) = cli.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().context("building the thread pool")?;
    }
    let options = RunOptions {
        checkpoint: cli.checkpoint.clone(),
        checkpoint_every: cli.checkpoint_every,
        resume: cli.resume,
        stop_after: cli.stop_after,
    };
    let bar = ProgressBar::new(scene.time.steps);
    bar.set_style(ProgressStyle::with_template(
        "{bar:40} {pos}/{len} steps [{elapsed_precise} < {eta_precise}] {per_sec}",
    )?);
    let mut out = simulate(&scene, &options, &mut |done, _| {
        if done.is_multiple_of(16) {
            bar.set_position(done)
        }
    })?;
    bar.finish_and_clear();
    if let Some(step) = out.stopped_at {
        println!("stopped after step {step}; checkpoint written, resume with --resume");
        return Ok(());
    }
    stage::write_outputs(&scene, &cli.out, &mut out)?;
    println!("{}", stage::summary(&scene, &out));
    Ok(())
}
