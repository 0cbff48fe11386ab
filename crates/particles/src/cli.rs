//! The `simulate` command: scene → the `particles`, `pairs` and `fields` tables.

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use shared::cli::{SceneArgs, progress};

use crate::run::{RunOptions, simulate};
use crate::stage;

/// Simulate active Brownian particles (and the fluid) and write the ground-truth tables.
#[derive(Debug, Parser)]
#[command(name = "simulate", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// Rayon threads (default: all cores). The tables do not depend on it.
    #[arg(long)]
    pub threads: Option<usize>,
    /// Checkpoint file (written every --checkpoint-every steps, at --stop-after, and
    /// with the last good state when the time step is too large).
    #[arg(long)]
    pub checkpoint: Option<PathBuf>,
    /// Steps between checkpoints (0: none besides the above).
    #[arg(long, default_value_t = 0)]
    pub checkpoint_every: u64,
    /// Resume from --checkpoint if it exists.
    #[arg(long)]
    pub resume: bool,
    /// Stop after this many steps (writing the checkpoint, no tables), as if interrupted.
    #[arg(long)]
    pub stop_after: Option<u64>,
}

/// Runs the command; returns the summary to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    if let Some(n) = args.threads {
        rayon::ThreadPoolBuilder::new().num_threads(n).build_global().context("building the thread pool")?;
    }
    let options = RunOptions {
        checkpoint: args.checkpoint.clone(),
        checkpoint_every: args.checkpoint_every,
        resume: args.resume,
        stop_after: args.stop_after,
    };
    let bar = progress("simulate", scene.time.steps);
    let mut result = simulate(&scene, &options, &mut |done, _| {
        if done.is_multiple_of(16) {
            bar.set_position(done)
        }
    })?;
    bar.finish_and_clear();
    if let Some(step) = result.stopped_at {
        return Ok(format!("stopped after step {step}; checkpoint written, resume with --resume"));
    }
    stage::write_outputs(&scene, &out, &mut result)?;
    Ok(stage::summary(&scene, &result))
}
