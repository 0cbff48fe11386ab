//! `graph`: per-step interaction graphs, `particles` (or an imported trajectory) → `edges`.

use std::path::PathBuf;

use anyhow::{Context, Result};
use clap::Parser;
use graph::{Method, stage};
use indicatif::{ProgressBar, ProgressStyle};
use shared::Scene;
use shared::io::read_table;
use shared::stage::table_path;
use shared::tables::ParticlesTable;

/// Builds the `edges` table (pairs i < j within the cutoff, per step).
#[derive(Parser, Debug)]
#[command(name = "graph", version, about)]
struct Args {
    /// Scene file (default: the embedded paper scene).
    #[arg(long)]
    scene: Option<PathBuf>,
    /// Run directory: reads `particles.parquet` (unless --particles or --trajectory), writes `edges.parquet`.
    #[arg(long, default_value = "out")]
    out: PathBuf,
    /// A `particles` table to read instead of `<out>/particles.parquet`.
    #[arg(long, conflicts_with = "trajectory")]
    particles: Option<PathBuf>,
    /// An external trajectory (CSV or Parquet with step, id, x, y, theta) to import.
    #[arg(long)]
    trajectory: Option<PathBuf>,
    /// Cutoff r_c (overrides the scene's force.cutoff).
    #[arg(long)]
    cutoff: Option<f64>,
    /// Box side L (overrides the scene's box.side).
    #[arg(long = "box")]
    side: Option<f64>,
    /// Neighbour search: auto, cells, kdtree or brute (overrides [graph] method).
    #[arg(long, value_parser = ["auto", "cells", "kdtree", "brute"])]
    method: Option<String>,
}

fn main() {
    if let Err(e) = run(Args::parse()) {
        // One line: each cause once (a shared::Error already prints its source).
        let mut line = String::new();
        for cause in e.chain().map(|c| c.to_string()) {
            if !line.contains(&cause) {
                line += if line.is_empty() { "" } else { ": " };
                line += &cause;
            }
        }
        eprintln!("error: {}", line.replace('\n', " "));
        std::process::exit(1);
    }
}

fn run(args: Args) -> Result<()> {
    let mut scene = match &args.scene {
        Some(path) => Scene::load(path)?,
        None => Scene::embedded_default(),
    };
    scene.domain.side = args.side.unwrap_or(scene.domain.side);
    scene.force.cutoff = args.cutoff.unwrap_or(scene.force.cutoff);
    if let Some(m) = &args.method {
        scene.graph.method = match m.as_str() {
            "cells" => Method::Cells,
            "kdtree" => Method::Kdtree,
            "brute" => Method::Brute,
            _ => Method::Auto,
        };
    }
    scene.validate().context("scene with the command-line overrides")?;
    let (particles, input) = if let Some(path) = &args.trajectory {
        let (table, report) = shared::import::import_trajectory(path, scene.domain.side)?;
        if report.wrapped > 0 {
            eprintln!(
                "note: {} coordinates of {} lay outside the box and were wrapped",
                report.wrapped,
                path.display()
            );
        }
        (table, path.clone())
    } else {
        let path = args.particles.clone().unwrap_or_else(|| table_path(&args.out, stage::INPUTS[0]));
        (read_table::<ParticlesTable>(&path)?, path)
    };
    let bar = ProgressBar::new(0).with_style(ProgressStyle::with_template("{bar:40} {pos}/{len} steps {eta}")?);
    let report = stage::run_table(&scene, &particles, &input, &args.out, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    println!("{}", stage::summary(&report));
    Ok(())
}
