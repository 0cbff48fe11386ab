//! The `graph` command: `particles` (or an imported trajectory) → the `edges` table.

use std::path::PathBuf;

use anyhow::Context;
use clap::Parser;
use shared::cli::{SceneArgs, progress};
use shared::io::read_table;
use shared::scene::NeighbourMethod;
use shared::stage::table_path;
use shared::tables::ParticlesTable;

use crate::stage;

/// Builds the `edges` table (pairs i < j within the cutoff, per step).
#[derive(Debug, Parser)]
#[command(name = "graph", version, about)]
pub struct Args {
    /// `--scene` and `--out`.
    #[command(flatten)]
    pub common: SceneArgs,
    /// A `particles` table to read instead of `<out>/particles.parquet`.
    #[arg(long, conflicts_with = "trajectory")]
    pub particles: Option<PathBuf>,
    /// An external trajectory to import: HOOMD-blue `.gsd`, a LAMMPS text dump
    /// (`.lammpstrj`, `.dump`, `.lammps`), or CSV / Parquet with step, id, x, y, theta.
    /// A GSD or LAMMPS box must equal the box side (`--box` or the scene's).
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// Cutoff r_c (overrides the scene's force.cutoff).
    #[arg(long)]
    pub cutoff: Option<f64>,
    /// Box side L (overrides the scene's box.side).
    #[arg(long = "box")]
    pub side: Option<f64>,
    /// Neighbour search (overrides [graph] method).
    #[arg(long, value_enum)]
    pub method: Option<NeighbourMethod>,
}

/// Runs the command; returns the summary to print.
pub fn run(args: Args) -> anyhow::Result<String> {
    let (mut scene, out) = args.common.resolve()?;
    let _lock = shared::lock::RunLock::acquire(&out)?;
    scene.domain.side = args.side.unwrap_or(scene.domain.side);
    scene.force.cutoff = args.cutoff.unwrap_or(scene.force.cutoff);
    scene.graph.method = args.method.unwrap_or(scene.graph.method);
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
        let path = args.particles.clone().unwrap_or_else(|| table_path(&out, stage::INPUTS[0]));
        (read_table::<ParticlesTable>(&path)?, path)
    };
    let bar = progress("graph", 0);
    let report = stage::run_table(&scene, &particles, &input, &out, |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    Ok(stage::summary(&report))
}
