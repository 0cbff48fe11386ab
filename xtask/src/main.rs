//! `cargo xtask <command>`: the project's automation, one module per command.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "xtask", version, about = "activeforce project automation")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run every stage in order on a scene (the embedded paper scene by default),
    /// skipping stages whose outputs are up to date.
    Pipeline {
        #[command(flatten)]
        common: shared::cli::SceneArgs,
        /// Rerun every stage even when its outputs are up to date.
        #[arg(long)]
        force: bool,
    },
    /// The ablation study (model.md §8): conditions × strengths × seeds, run locally or as a
    /// Slurm job array, aggregated into paired statistics.
    Ablation(xtask::ablation::AblationArgs),
    /// Draw the figures of a run (PNG and SVG) into DIR/figures/.
    Figures {
        /// Run directory. Default `out/paper`.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Step of Figures 2a and 2b. Default: the last recorded step.
        #[arg(long)]
        step: Option<u64>,
    },
    /// Draw the figures and write DIR/report.html (tables, figures, scene, provenance, timings).
    Report {
        /// Run directory. Default `out/paper`.
        #[arg(long)]
        run: Option<PathBuf>,
        /// Step of Figures 2a and 2b. Default: the last recorded step.
        #[arg(long)]
        step: Option<u64>,
    },
    /// Speed against accuracy: sweep the fidelity knobs, chart cost against error with the
    /// Pareto front, and map the particle time step against the steric core.
    Pareto {
        /// Scene file; default: the embedded `data/scenes/paper.toml`.
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Output folder. Default `out/<scene name>/pareto`.
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Write docs/performance.md from the criterion and reference-script results
    /// (`--run` measures first); `--check` names the sections older than their code.
    BenchReport {
        /// Run the criterion benchmarks first (release build).
        #[arg(long)]
        run: bool,
        /// With --run: criterion's quick mode.
        #[arg(long, requires = "run")]
        quick: bool,
        /// Only this crate's benchmarks (repeatable).
        #[arg(long = "crate", value_name = "CRATE")]
        crates: Vec<String>,
        /// Check docs/performance.md instead of writing it.
        #[arg(long, conflicts_with_all = ["run", "quick", "crates"])]
        check: bool,
    },
    /// fmt check, clippy with warnings denied, the tests, the docs, the codegen check.
    Ci,
    /// Run the libFuzzer targets of fuzz/ (needs cargo-fuzz) for a bounded time each.
    Fuzz {
        /// Seconds per target.
        #[arg(long, default_value_t = 60)]
        seconds: u64,
        /// Targets to run (default: all).
        targets: Vec<String>,
    },
    /// Render generated files (docs/schema.md) from the code.
    Codegen {
        /// Fail if a generated file is out of date instead of writing it.
        #[arg(long)]
        check: bool,
    },
}

fn main() -> ExitCode {
    shared::cli::main(|| run(Cli::parse()).map(|()| ""))
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Pipeline { common, force } => xtask::pipeline::run(&common, force),
        Command::Fuzz { seconds, targets } => xtask::fuzz::run(&targets, seconds).map(|_| ()),
        Command::Ablation(args) => xtask::ablation::run(&args),
        Command::Figures { run, step } => xtask::figures::run(run.as_deref(), step),
        Command::Report { run, step } => xtask::report::run(run.as_deref(), step),
        Command::Pareto { scene, out } => xtask::pareto::run(scene.as_deref(), out.as_deref()),
        Command::BenchReport { run, quick, crates, check } => {
            xtask::bench_report::run(&xtask::bench_report::Options { run, quick, crates, check })
        }
        Command::Ci => xtask::ci::run(),
        Command::Codegen { check } => xtask::codegen::run(check),
    }
}
