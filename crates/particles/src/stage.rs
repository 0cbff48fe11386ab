//! The `simulate` stage of the pipeline (see `shared::stage`): scene → `particles`,
//! `pairs`, `fields`. The three outputs are always written; `fields` has no rows when
//! the scene has no `[fluid]` or sets `record.fields = false`.

use std::path::Path;
use std::time::Instant;

use shared::Scene;
use shared::io::{commit_all, stage_table};
use shared::stage::{provenance, table_path};
use shared::tables::Table;

use crate::error::Result;
use crate::run::{RunOptions, RunOutput, simulate};

/// Binary and xtask name.
pub const NAME: &str = "simulate";
/// Tables read: none (the scene is the only input).
pub const INPUTS: &[&str] = &[];
/// Tables written.
pub const OUTPUTS: &[&str] = &["particles", "pairs", "fields"];

/// Simulates `scene` and writes its tables into `dir`. Returns a one-line summary.
pub fn run(scene: &Scene, dir: &Path) -> Result<String> {
    let mut out = simulate(scene, &RunOptions::default(), &mut |_, _| {})?;
    write_outputs(scene, dir, &mut out)?;
    Ok(summary(scene, &out))
}

/// Writes the three tables of a completed run atomically (all staged, then renamed) with
/// provenance; the time spent is added to `out.timings.io`.
pub fn write_outputs(scene: &Scene, dir: &Path, out: &mut RunOutput) -> Result<()> {
    let t = Instant::now();
    let prov = provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &[])?;
    let staged = vec![
        stage_table(&table_path(dir, OUTPUTS[0]), &out.tables.particles, &prov)?,
        stage_table(&table_path(dir, OUTPUTS[1]), &out.tables.pairs, &prov)?,
        stage_table(&table_path(dir, OUTPUTS[2]), &out.tables.fields, &prov)?,
    ];
    commit_all(staged)?;
    out.timings.io += t.elapsed();
    Ok(())
}

/// One line: what ran, the table sizes and where the time went.
pub fn summary(scene: &Scene, out: &RunOutput) -> String {
    let fluid = if out.lattice_nodes > 0 {
        format!("{} lattice nodes, {} lattice steps", out.lattice_nodes, out.lattice_steps)
    } else {
        "no fluid".to_string()
    };
    let mut line = format!(
        "simulate `{}`: {} particles, {} steps ({fluid}); rows: particles {}, pairs {}, fields {}; {}",
        scene.name,
        scene.particles.count,
        out.steps_run,
        out.tables.particles.len(),
        out.tables.pairs.len(),
        out.tables.fields.len(),
        out.timings.summary()
    );
    for w in &out.warnings {
        line += &format!("; warning: {w}");
    }
    line
}
