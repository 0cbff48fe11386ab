//! Import of external trajectories into the `particles` table, so the graph, topology
//! and analysis stages work on a user's own data.
//!
//! [`import_trajectory`] chooses the reader by the file's extension:
//!
//! | extension | format | box |
//! |---|---|---|
//! | `.gsd` | HOOMD-blue GSD, hoomd schema ([`gsd`]) | from the file |
//! | `.lammpstrj`, `.dump`, `.lammps` | LAMMPS text dump ([`lammps`]) | from the file |
//! | `.parquet`, `.pq` | Parquet with the columns `step, id, x, y, theta` | the scene's |
//! | anything else | CSV with a header and the same columns | the scene's |
//!
//! Conventions common to all formats:
//!
//! * Positions are wrapped into `[0, L)`, L the scene's `box.side`, and the wrapped ones
//!   counted in [`ImportReport::wrapped`]. A file that carries its box (GSD, LAMMPS) must
//!   have a square, untilted, periodic box whose side equals L to 1e-6 relative; else the
//!   import fails with both numbers, so that `box.side` (or `--box`) can be set to match.
//! * Each step appears once, and each particle id once per step.
//! * Whatever the file does not carry (velocities, drift, fluid, force terms) is null.
//!
//! GSD ([`gsd`]): positions are centred on the box (−L/2..L/2) and shifted by +L/2; the
//! particle id is its index in the frame; θ = 2·atan2(q_z, q_w) of the orientation
//! quaternion (w, x, y, z). A chunk absent from a frame takes frame 0's value (a
//! per-particle chunk only when the frame has frame 0's particle count), else the
//! schema's default (step 0, dimensions 3, box 1×1×1, orientation (1, 0, 0, 0)). Only 2D
//! frames are read: `configuration/dimensions` = 2 and z = 0 for every particle.
//!
//! LAMMPS ([`lammps`]): positions `x y`, `xu yu` (unwrapped) or `xs ys` / `xsu ysu`
//! (scaled) are shifted by −xlo, −ylo. LAMMPS ids start at 1: id n becomes id n − 1.
//! θ comes from a `theta` column, else from the dipole, atan2(mu_y, mu_x). Columns
//! `fx fy` become the `f_x, f_y` force labels; since a dump holds no pair forces, only
//! the per-particle losses can learn from them. A z column, when present, must be 0.
//!
//! Errors are one line naming the file, the frame (GSD frame index and step, or LAMMPS
//! line and timestep), the chunk or field, and the limit broken. The GSD reader treats
//! the file as untrusted: every count, offset and size is checked against the file's
//! length before it is used, and the rows it builds are bounded by the file's size.

pub mod gsd;
pub mod lammps;

use std::collections::HashSet;
use std::path::Path;

use crate::columns::{f64_column, read_batches, u64_column};
use crate::error::{Error, Result};
use crate::tables::ParticlesTable;

/// Columns a CSV or Parquet trajectory must have.
pub const TRAJECTORY_COLUMNS: [&str; 5] = ["step", "id", "x", "y", "theta"];

/// Relative tolerance between a file's box and the scene's side, and between a box's
/// x and y lengths.
pub const BOX_TOLERANCE: f64 = 1e-6;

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

/// Reads a trajectory into a `particles` table for a periodic box of side `side`,
/// choosing the format by extension (see the [module docs](self)).
pub fn import_trajectory(path: &Path, side: f64) -> Result<(ParticlesTable, ImportReport)> {
    if !(side.is_finite() && side > 0.0) {
        return Err(Error::invalid("box.side", side, "must be finite and > 0"));
    }
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    match ext.as_str() {
        "gsd" => {
            let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
            gsd::import_bytes(path, &bytes, side)
        }
        "lammpstrj" | "dump" | "lammps" => {
            let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
            lammps::import_reader(path, std::io::BufReader::new(file), side)
        }
        _ => import_columns(path, side),
    }
}

/// The CSV or Parquet reader (`read_batches` chooses between them).
fn import_columns(path: &Path, side: f64) -> Result<(ParticlesTable, ImportReport)> {
    let batches = read_batches(path)?;
    let mut poses = Poses::new(side);
    let mut seen = HashSet::new();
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
            let values = [("x", x.value(k)), ("y", y.value(k)), ("theta", theta.value(k))];
            for (col, v) in values {
                if !v.is_finite() {
                    return Err(bad(path, col, format!("value {v} at step {s}, id {i} is not finite")));
                }
            }
            poses.push(s, i, [x.value(k), y.value(k)], theta.value(k), None);
        }
    }
    poses.finish(path)
}

/// The rows a reader has collected: positions wrapped into `[0, side)`, the wrapped
/// ones counted, the steps seen so far remembered.
#[derive(Debug)]
pub(crate) struct Poses {
    side: f64,
    table: ParticlesTable,
    wrapped: usize,
    steps: HashSet<u64>,
}

impl Poses {
    pub(crate) fn new(side: f64) -> Self {
        Self { side, table: ParticlesTable::default(), wrapped: 0, steps: HashSet::new() }
    }

    /// Starts a frame at `step`; false when an earlier frame had the same step.
    pub(crate) fn start_step(&mut self, step: u64) -> bool {
        self.steps.insert(step)
    }

    /// Rows so far.
    pub(crate) fn rows(&self) -> usize {
        self.table.step.len()
    }

    /// Appends one particle (finite position and angle), with its force label if known.
    pub(crate) fn push(&mut self, step: u64, id: u32, pos: [f64; 2], theta: f64, force: Option<[f64; 2]>) {
        let mut wrapped = pos;
        for p in &mut wrapped {
            let w = p.rem_euclid(self.side);
            // rem_euclid can return `side` itself for tiny negative inputs.
            let w = if w >= self.side { 0.0 } else { w };
            if w != *p {
                self.wrapped += 1;
                *p = w;
            }
        }
        self.table.push_pose(step, id, wrapped, theta);
        if let (Some([fx, fy]), Some(lx), Some(ly)) = (force, self.table.f_x.last_mut(), self.table.f_y.last_mut()) {
            (*lx, *ly) = (fx, fy);
        }
    }

    /// The table and its report; an error when no row was read.
    pub(crate) fn finish(self, path: &Path) -> Result<(ParticlesTable, ImportReport)> {
        let table = self.table;
        if table.step.is_empty() {
            return Err(Error::BadTable {
                path: path.into(),
                table: "particles",
                message: "the trajectory has no rows".into(),
            });
        }
        let steps = table.step.iter().collect::<HashSet<_>>().len();
        let rows = table.step.len();
        Ok((table, ImportReport { rows, steps, wrapped: self.wrapped }))
    }
}

/// Whether `a` and `b` agree to [`BOX_TOLERANCE`] relative.
pub(crate) fn same_length(a: f64, b: f64) -> bool {
    (a - b).abs() <= BOX_TOLERANCE * a.abs().max(b.abs())
}

/// Checks a file's square box side `file` against the scene's `side`; the problem text
/// names both.
pub(crate) fn check_side(file: f64, side: f64) -> std::result::Result<(), String> {
    if same_length(file, side) {
        Ok(())
    } else {
        Err(format!(
            "the box side {file} differs from the scene's box.side {side} (tolerance {BOX_TOLERANCE:e} relative); \
             set box.side (or --box) to {file}"
        ))
    }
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
