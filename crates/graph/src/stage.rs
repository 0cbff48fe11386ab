//! The `graph` stage of the pipeline: `particles` → `edges`.
//!
//! The cutoff is the scene's `force.cutoff` (the graph's edges are exactly the
//! interacting pairs), the box `box.side`, the search `[graph] method`.

use std::path::Path;

use shared::io::{commit_all, read_table, stage_table};
use shared::stage::{provenance, table_path};
use shared::tables::ParticlesTable;

use crate::edges::{BuildReport, build_edges};
use crate::error::Result;
use crate::periodic::Periodic;

/// Binary and xtask name.
pub const NAME: &str = "graph";
/// Tables read from the run directory.
pub const INPUTS: &[&str] = &["particles"];
/// Tables written.
pub const OUTPUTS: &[&str] = &["edges"];

/// Reads `particles` from `dir`, builds every step's graph and writes `edges`
/// atomically with provenance. Returns a one-line summary.
pub fn run(scene: &shared::Scene, dir: &Path) -> Result<String> {
    let input = table_path(dir, INPUTS[0]);
    let particles: ParticlesTable = read_table(&input)?;
    let report = run_table(scene, &particles, &input, dir, |_, _| {})?;
    Ok(summary(&report))
}

/// Builds `edges` from an in-memory `particles` table read from `input` (named in
/// errors and recorded in the provenance) and writes it to `dir`. Nothing is written
/// when any step fails.
pub fn run_table(
    scene: &shared::Scene,
    particles: &ParticlesTable,
    input: &Path,
    dir: &Path,
    on_step: impl FnMut(usize, usize),
) -> Result<BuildReport> {
    let periodic = Periodic::new(scene.domain.side)?;
    let (edges, report) = build_edges(particles, periodic, scene.force.cutoff, scene.graph.method, input, on_step)?;
    let inputs: Vec<&Path> = if input.exists() { vec![input] } else { vec![] };
    let prov = provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &inputs)?;
    let staged = stage_table(&table_path(dir, OUTPUTS[0]), &edges, &prov)?;
    commit_all(vec![staged])?;
    Ok(report)
}

/// The one-line summary of a run.
pub fn summary(report: &BuildReport) -> String {
    let mut s = format!(
        "graph: {} steps, {} particles, {} edges (mean degree {:.2}), method {:?}",
        report.steps,
        report.particles,
        report.edges,
        report.mean_degree(),
        report.method
    );
    if report.wrapped > 0 {
        s.push_str(&format!("; {} coordinates outside the box were wrapped into it", report.wrapped));
    }
    s
}
