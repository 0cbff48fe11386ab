//! The fluid-only stage: runs the `[fluid]` of a scene from its `flow` (Taylor–Green
//! vortex, shear wave, Kolmogorov flow, or rest) with no particles and writes `fields`.
//!
//! The lattice runs `time.steps / fluid.substeps` steps; lattice step s is particle step
//! s·substeps, and the fields are recorded at the particle steps that `[record]` selects
//! (when `record.fields` is true). If the stability guard stops the run, no `fields`
//! table is written; the last good state goes to `lbm-last-good.parquet` instead, and
//! the error is returned.

use std::path::Path;

use shared::Scene;
use shared::io::{commit_all, stage_table};
use shared::tables::FieldsTable;

use crate::error::{Error, Result};
use crate::fluid::{Fluid, append_fields};

/// Binary and xtask name.
pub const NAME: &str = "lbm";
/// Tables read from the run directory: none.
pub const INPUTS: &[&str] = &[];
/// Tables written.
pub const OUTPUTS: &[&str] = &["fields"];
/// File that receives the last good state when the run diverges.
pub const LAST_GOOD: &str = "lbm-last-good";

/// Runs the stage (see the module docs) and returns a one-line summary.
pub fn run(scene: &Scene, dir: &Path) -> Result<String> {
    run_with_progress(scene, dir, &mut |_, _| {})
}

/// [`run`] with a progress callback `(lattice steps done, total)`.
pub fn run_with_progress(scene: &Scene, dir: &Path, progress: &mut dyn FnMut(u64, u64)) -> Result<String> {
    let Some(cfg) = &scene.fluid else {
        return Err(Error::invalid("fluid", "absent", "a fluid-only run needs a [fluid] table"));
    };
    let mut fluid = Fluid::with_flow(cfg, scene.domain.side, scene.time.dt)?;
    let sub = cfg.substeps as u64;
    let steps = scene.time.steps / sub;
    let recorded: Vec<u64> =
        if scene.record.fields { scene.record.recorded_steps(scene.time.steps).collect() } else { Vec::new() };
    let mut table = FieldsTable::default();
    let record = |fluid: &Fluid, table: &mut FieldsTable| {
        let p = fluid.step_count() * sub;
        if recorded.binary_search(&p).is_ok() {
            append_fields(table, &fluid.fields(), p);
        }
    };
    record(&fluid, &mut table);
    let prov = shared::stage::provenance(NAME, env!("CARGO_PKG_VERSION"), scene, &[])?;
    for s in 0..steps {
        if let Err(e) = fluid.step() {
            let path = shared::stage::table_path(dir, LAST_GOOD);
            let last = fluid.fields_table(fluid.step_count() * sub);
            commit_all(vec![stage_table(&path, &last, &prov)?])?;
            return Err(e);
        }
        record(&fluid, &mut table);
        if s % 64 == 63 || s + 1 == steps {
            progress(s + 1, steps);
        }
    }
    let path = shared::stage::table_path(dir, "fields");
    commit_all(vec![stage_table(&path, &table, &prov)?])?;
    let fields = fluid.fields();
    let umax = fields.ux.iter().zip(&fields.uy).map(|(a, b)| (a * a + b * b).sqrt()).fold(0.0, f64::max);
    Ok(format!(
        "lbm: {:?} {n}x{n} {:?} {:?} tau={:.4}, {steps} lattice steps, {} snapshots, max|u|={umax:.4e} -> {}",
        cfg.flow,
        cfg.collision,
        cfg.precision,
        fluid.units().tau,
        table.step.iter().collect::<std::collections::BTreeSet<_>>().len(),
        path.display(),
        n = cfg.nodes,
    ))
}
