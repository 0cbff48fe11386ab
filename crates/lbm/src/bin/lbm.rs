//! `lbm`: runs a fluid-only scene (Taylor–Green, shear wave, Kolmogorov) and writes the
//! `fields` table; `lbm stability` runs the stability sweep.

use std::path::PathBuf;

use anyhow::Context;
use clap::{Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(Parser)]
#[command(name = "lbm", about = "D2Q9 lattice-Boltzmann fluid: fluid-only scenes and the stability map")]
struct Cli {
    /// Scene file (default: the embedded paper scene).
    #[arg(long, global = true)]
    scene: Option<PathBuf>,
    /// Output directory.
    #[arg(long, default_value = "out", global = true)]
    out: PathBuf,
    /// Override `fluid.flow` (rest, taylor_green, shear_wave, kolmogorov).
    #[arg(long)]
    flow: Option<String>,
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Sweep τ and Mach for every operator and flow; writes stability.csv and stability.png/svg.
    Stability {
        /// A small sweep (seconds) instead of the full one.
        #[arg(long)]
        quick: bool,
    },
}

fn main() {
    if let Err(e) = run() {
        eprintln!("error: {}", format!("{e:#}").replace('\n', " "));
        std::process::exit(1);
    }
}

fn bar(len: u64) -> ProgressBar {
    let pb = ProgressBar::new(len);
    pb.set_style(ProgressStyle::with_template("{msg} [{bar:40}] {pos}/{len} {eta}").expect("valid template"));
    pb
}

fn run() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Some(Command::Stability { quick }) = cli.command {
        let cfg = if quick { lbm::stability::SweepConfig::quick() } else { lbm::stability::SweepConfig::default() };
        let pb = bar(cfg.runs() as u64);
        pb.set_message("stability");
        let rows = lbm::stability::sweep_with_progress(&cfg, &|| pb.inc(1))?;
        pb.finish_and_clear();
        let written = lbm::stability::write(&rows, &cli.out)?;
        println!("{}", lbm::stability::summary(&rows));
        for p in written {
            println!("wrote {}", p.display());
        }
        return Ok(());
    }
    let mut scene = match &cli.scene {
        Some(p) => shared::Scene::load(p)?,
        None => shared::Scene::embedded_default(),
    };
    if let Some(flow) = &cli.flow {
        let fluid = scene.fluid.as_mut().context("the scene has no [fluid] table")?;
        fluid.flow = serde_json::from_value(serde_json::Value::String(flow.clone()))
            .with_context(|| format!("--flow {flow}: expected rest, taylor_green, shear_wave or kolmogorov"))?;
        scene.validate()?;
    }
    let pb = bar(0);
    pb.set_message("lbm");
    let summary = lbm::stage::run_with_progress(&scene, &cli.out, &mut |done, total| {
        pb.set_length(total);
        pb.set_position(done);
    });
    pb.finish_and_clear();
    println!("{}", summary?);
    Ok(())
}
