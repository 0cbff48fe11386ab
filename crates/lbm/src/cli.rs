//! The `lbm` command: a fluid-only scene → the `fields` table, or the stability sweep.

use anyhow::Context;
use clap::{Parser, Subcommand};
use shared::cli::{SceneArgs, progress};
use shared::scene::Flow;

/// D2Q9 lattice-Boltzmann fluid: fluid-only scenes and the stability map.
#[derive(Debug, Parser)]
#[command(name = "lbm", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// Override `fluid.flow`.
    #[arg(long, value_enum)]
    pub flow: Option<Flow>,
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// What to run besides the scene's fluid.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Sweep τ and Mach for every operator and flow; writes stability.csv and stability.png/svg.
    Stability {
        /// A small sweep (seconds) instead of the full one.
        #[arg(long)]
        quick: bool,
    },
}

/// Runs the command; returns the summary to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (mut scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    if let Some(Command::Stability { quick }) = args.command {
        let cfg = if quick { crate::stability::SweepConfig::quick() } else { crate::stability::SweepConfig::default() };
        let bar = progress("stability", cfg.runs() as u64);
        let rows = crate::stability::sweep_with_progress(&cfg, &|| bar.inc(1))?;
        bar.finish_and_clear();
        let written = crate::stability::write(&rows, &out)?;
        let mut text = crate::stability::summary(&rows);
        for p in written {
            text += &format!("\nwrote {}", p.display());
        }
        return Ok(text);
    }
    if let Some(flow) = args.flow {
        scene.fluid.as_mut().context("the scene has no [fluid] table")?.flow = flow;
        scene.validate()?;
    }
    let bar = progress("lbm", 0);
    let summary = crate::stage::run_with_progress(&scene, &out, &mut |done, total| {
        bar.set_length(total);
        bar.set_position(done);
    });
    bar.finish_and_clear();
    Ok(summary?)
}
