//! `analysis`: network descriptors, node centralities and edge curvature per step of a
//! run directory, then a summary over steps.

use std::path::PathBuf;
use std::process::ExitCode;

use analysis::stage;
use analysis::{AnalysisConfig, Solver};
use clap::Parser;
use indicatif::{ProgressBar, ProgressStyle};

/// Reads particles, pairs and edges from the run directory and writes descriptors,
/// node_metrics and edge_metrics (run label `ground_truth`).
#[derive(Debug, Parser)]
#[command(name = "analysis", version, about)]
struct Args {
    /// Scene file (default: the embedded paper scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run directory.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// Louvain seeds per weighting.
    #[arg(long, default_value_t = 5)]
    louvain_seeds: usize,
    /// Skip the per-edge Ollivier–Ricci curvature.
    #[arg(long)]
    no_ricci: bool,
    /// Eigen-solver: auto, dense or sparse.
    #[arg(long, default_value = "auto")]
    solver: String,
}

fn main() -> ExitCode {
    match run(Args::parse()) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
            ExitCode::FAILURE
        }
    }
}

fn run(args: Args) -> anyhow::Result<()> {
    let scene = match &args.scene {
        Some(p) => shared::Scene::load(p)?,
        None => shared::Scene::embedded_default(),
    };
    let solver = match args.solver.as_str() {
        "auto" => Solver::Auto,
        "dense" => Solver::Dense,
        "sparse" => Solver::Sparse,
        other => anyhow::bail!("--solver {other}: expected auto, dense or sparse"),
    };
    let cfg = AnalysisConfig {
        seed: scene.seed,
        louvain_seeds: args.louvain_seeds,
        edge_metrics: !args.no_ricci,
        solver,
        ..AnalysisConfig::default()
    };
    let bar = ProgressBar::hidden();
    bar.set_style(ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} steps ({eta})")?);
    bar.set_message("analysis");
    let summary = stage::run_with(
        &scene,
        &args.out,
        &cfg,
        &|n| {
            bar.set_length(n as u64);
            bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        },
        &|| bar.inc(1),
    )?;
    bar.finish_and_clear();
    println!("{}", summary.one_line());
    print!("{}", summary.to_text());
    Ok(())
}
