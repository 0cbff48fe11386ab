//! Import of external trajectories into the `particles` table, so the graph, topology
//! and analysis stages work on a user's own data.
//!
//! Input: CSV (with a header) or Parquet, with at least the columns `step, id, x, y,
//! theta` (any numeric type; extra columns are ignored), plus the box side from the
//! command line or a scene. Positions outside `[0, L)` are wrapped into the box and
//! counted in the [`ImportReport`]. Everything the trajectory does not carry (velocities,
//! drift velocities, fluid, force labels) is written as null ("not known").

use std::collections::HashSet;
use std::fs::File;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, UInt64Array};
use arrow::compute::cast;
use arrow::datatypes::DataType;
use arrow::record_batch::RecordBatch;
use parquet::arrow::arrow_reader::ParquetRecordBatchReaderBuilder;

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
    let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
    let batches = if ext == "parquet" || ext == "pq" { read_parquet(path)? } else { read_csv(path)? };
    let mut table = ParticlesTable::default();
    let mut seen = HashSet::new();
    let mut wrapped = 0;
    for batch in &batches {
        let step = column_u64(batch, "step", path)?;
        let id = column_u64(batch, "id", path)?;
        let x = column_f64(batch, "x", path)?;
        let y = column_f64(batch, "y", path)?;
        let theta = column_f64(batch, "theta", path)?;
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
            push_row(&mut table, s, i, pos, th);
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

fn push_row(t: &mut ParticlesTable, step: u64, id: u32, pos: [f64; 2], theta: f64) {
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

fn bad(path: &Path, column: &str, problem: String) -> Error {
    Error::BadColumn { path: path.into(), table: "trajectory", column: column.into(), problem }
}

fn find(batch: &RecordBatch, name: &str, path: &Path) -> Result<ArrayRef> {
    let idx = batch.schema().index_of(name).map_err(|_| Error::MissingColumn {
        path: path.into(),
        table: "trajectory",
        column: name.into(),
    })?;
    Ok(batch.column(idx).clone())
}

fn column_u64(batch: &RecordBatch, name: &str, path: &Path) -> Result<UInt64Array> {
    let col = find(batch, name, path)?;
    if !col.data_type().is_integer() {
        return Err(bad(path, name, format!("has type {}, expected an integer", col.data_type())));
    }
    let casted = cast(&col, &DataType::UInt64).map_err(|e| bad(path, name, format!("{e} (negative values?)")))?;
    if casted.null_count() > 0 {
        return Err(bad(path, name, "holds empty or negative values".into()));
    }
    Ok(casted.as_any().downcast_ref::<UInt64Array>().expect("cast to UInt64").clone())
}

fn column_f64(batch: &RecordBatch, name: &str, path: &Path) -> Result<Float64Array> {
    let col = find(batch, name, path)?;
    if !(col.data_type().is_numeric()) {
        return Err(bad(path, name, format!("has type {}, expected a number", col.data_type())));
    }
    let casted = cast(&col, &DataType::Float64).map_err(|e| bad(path, name, e.to_string()))?;
    if casted.null_count() > 0 {
        return Err(bad(path, name, "holds empty values".into()));
    }
    Ok(casted.as_any().downcast_ref::<Float64Array>().expect("cast to Float64").clone())
}

fn read_parquet(path: &Path) -> Result<Vec<RecordBatch>> {
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let reader =
        ParquetRecordBatchReaderBuilder::try_new(file).and_then(|b| b.build()).map_err(|e| Error::format(path, e))?;
    reader.map(|b| b.map_err(|e| Error::format(path, e))).collect()
}

fn read_csv(path: &Path) -> Result<Vec<RecordBatch>> {
    use arrow::csv::ReaderBuilder;
    use arrow::csv::reader::Format;
    let format = Format::default().with_header(true);
    let mut file = File::open(path).map_err(|e| Error::io(path, e))?;
    let (schema, _) = format.infer_schema(&mut file, Some(1000)).map_err(|e| Error::format(path, e))?;
    let file = File::open(path).map_err(|e| Error::io(path, e))?;
    let reader =
        ReaderBuilder::new(Arc::new(schema)).with_format(format).build(file).map_err(|e| Error::format(path, e))?;
    reader.map(|b| b.map_err(|e| Error::format(path, e))).collect()
}
