//! The `analysis` command: descriptors, node centralities and edge curvature per step of
//! a run directory, then a summary over steps.

use clap::Parser;
use shared::cli::{SceneArgs, progress};

use crate::{AnalysisConfig, Solver, stage};

/// Reads particles, pairs and edges from the run directory and writes descriptors,
/// node_metrics and edge_metrics (run label `ground_truth`).
#[derive(Debug, Parser)]
#[command(name = "analysis", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// Louvain seeds per weighting.
    #[arg(long, default_value_t = 5)]
    pub louvain_seeds: usize,
    /// Skip the per-edge Ollivier–Ricci curvature.
    #[arg(long)]
    pub no_ricci: bool,
    /// Eigen-solver for the spectral descriptors.
    #[arg(long, value_enum, default_value_t = Solver::Auto)]
    pub solver: Solver,
}

/// Runs the command; returns the summary to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    let cfg = AnalysisConfig {
        louvain_seeds: args.louvain_seeds,
        edge_metrics: !args.no_ricci,
        solver: args.solver,
        ..stage::config(&scene)
    };
    let bar = progress("analysis", 0);
    let summary = stage::run_with(&scene, &out, &cfg, &|n| bar.set_length(n as u64), &|| bar.inc(1))?;
    bar.finish_and_clear();
    Ok(format!("{}\n{}", summary.one_line(), summary.to_text().trim_end()))
}
