//! Import of external trajectories into the `particles` table, so the graph, topology
//! and analysis stages work on a user's own data.
//!
//! Input: CSV (with a header) or Parquet, with at least the columns `step, id, x, y,
//! theta` (any numeric type; extra columns are ignored), plus the box side from the
//! command line or a scene. Positions outside `[0, L)` are wrapped into the box and
//! counted in the [`ImportReport`]. Everything the trajectory does not carry (velocities,
//! drift velocities, fluid, force labels) is written as null ("not known").

use std::collections::HashSet;
use std::path::Path;

use crate::columns::{f64_column, read_batches, u64_column};
use crate::error::{Error, Result};
use crate::tables::ParticlesTable;

/// Columns a trajectory must have.
pub const TRAJECTORY_COLUMNS: [&str; 5] = ["step", "id", "x", "y", "theta"];

/// What an import did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ImportReport {
    /// Rows read.
    pub rows: usize,
    /// Distinct steps.
    pub steps: usize,
    /// Positions that lay outside `[0, L)` and were wrapped into the box.
    pub wrapped: usize,
}

/// Reads a CSV or Parquet trajectory (chosen by extension: `.parquet`/`.pq` or anything
/// else as CSV) into a `particles` table for a periodic box of side `side`.
pub fn import_trajectory(path: &Path, side: f64) -> Result<(ParticlesTable, ImportReport)> {
    if !(side.is_finite() && side > 0.0) {
        return Err(Error::invalid("box.side", side, "must be finite and > 0"));
    }
    let batches = read_batches(path)?;
    let mut table = ParticlesTable::default();
    let mut seen = HashSet::new();
    let mut wrapped = 0;
    for batch in &batches {
        let step = required(u64_column(batch, "step"), "step", path)?;
        let id = required(u64_column(batch, "id"), "id", path)?;
        let x = required(f64_column(batch, "x"), "x", path)?;
        let y = required(f64_column(batch, "y"), "y", path)?;
        let theta = required(f64_column(batch, "theta"), "theta", path)?;
        for k in 0..batch.num_rows() {
            let (s, i) = (step.value(k), id.value(k));
            let i = u32::try_from(i).map_err(|_| bad(path, "id", format!("value {i} exceeds {}", u32::MAX)))?;
            if !seen.insert((s, i)) {
                return Err(bad(path, "id", format!("particle {i} appears twice at step {s}")));
            }
            let mut pos = [x.value(k), y.value(k)];
            for (col, p) in ["x", "y"].iter().zip(pos.iter_mut()) {
                if !p.is_finite() {
                    return Err(bad(path, col, format!("value {p} at step {s}, id {i} is not finite")));
                }
                let w = p.rem_euclid(side);
                // rem_euclid can return `side` itself for tiny negative inputs.
                let w = if w >= side { 0.0 } else { w };
                if w != *p {
                    wrapped += 1;
                    *p = w;
                }
            }
            let th = theta.value(k);
            if !th.is_finite() {
                return Err(bad(path, "theta", format!("value {th} at step {s}, id {i} is not finite")));
            }
            table.push_pose(s, i, pos, th);
        }
    }
    if table.step.is_empty() {
        return Err(Error::BadTable {
            path: path.into(),
            table: "particles",
            message: "the trajectory has no rows".into(),
        });
    }
    let steps = table.step.iter().collect::<HashSet<_>>().len();
    let rows = table.step.len();
    Ok((table, ImportReport { rows, steps, wrapped }))
}

impl ParticlesTable {
    /// Appends one particle's pose (step, id, position, orientation), with every column
    /// the pose does not determine (velocities, fluid, forces) null.
    pub fn push_pose(&mut self, step: u64, id: u32, pos: [f64; 2], theta: f64) {
        let t = self;
        t.step.push(step);
        t.id.push(id);
        t.x.push(pos[0]);
        t.y.push(pos[1]);
        t.theta.push(theta);
        for col in [
            &mut t.vx,
            &mut t.vy,
            &mut t.drift_x,
            &mut t.drift_y,
            &mut t.ux,
            &mut t.uy,
            &mut t.sxx,
            &mut t.sxy,
            &mut t.f_int_x,
            &mut t.f_int_y,
            &mut t.f_prop_x,
            &mut t.f_prop_y,
            &mut t.f_hyd_x,
            &mut t.f_hyd_y,
            &mut t.f_x,
            &mut t.f_y,
        ] {
            col.push(f64::NAN);
        }
    }
}

fn bad(path: &Path, column: &str, problem: String) -> Error {
    Error::BadColumn { path: path.into(), table: "trajectory", column: column.into(), problem }
}

fn required<T>(column: std::result::Result<Option<T>, String>, name: &str, path: &Path) -> Result<T> {
    column.map_err(|problem| bad(path, name, problem))?.ok_or_else(|| Error::MissingColumn {
        path: path.into(),
        table: "trajectory",
        column: name.into(),
    })
}
