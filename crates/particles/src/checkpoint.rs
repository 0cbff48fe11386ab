//! Checkpoints: everything needed to continue a run bit for bit — the particle state,
//! the lattice snapshot and the rows recorded so far. The noise is counter-based, so no
//! generator state is stored; the neighbour search and the evaluation buffers are
//! recomputed from the state.
//!
//! Format (little-endian, version 1): the magic `AFCKPT01`, the scene hash (the checkpoint
//! only resumes the scene that wrote it), the step and the three state vectors, the
//! lattice (precision tag, snapshot fields) or a 0 tag, then each table as its columns
//! in schema order (name, type tag, length, raw values). Written atomically through
//! [`shared::io::StagedFile`].

use std::io::Write;
use std::path::Path;
use std::sync::Arc;

use arrow::array::{Array, ArrayRef, Float64Array, UInt32Array, UInt64Array};
use arrow::datatypes::DataType;
use arrow::record_batch::RecordBatch;
use shared::Table;
use shared::io::StagedFile;

use crate::error::{Error, Result};
use crate::fluid::{decode_snapshot, encode_snapshot};
use crate::record::Tables;
use crate::state::ParticleState;
use lbm::fluid::FluidSnapshot;

const MAGIC: &[u8; 8] = b"AFCKPT01";

/// The contents of a checkpoint.
#[derive(Debug, Clone, PartialEq)]
pub struct Checkpoint {
    /// Hash of the scene that wrote it.
    pub scene_hash: String,
    /// The particle state (step included).
    pub state: ParticleState,
    /// The lattice, if the scene has a fluid.
    pub fluid: Option<FluidSnapshot>,
    /// Rows recorded up to (excluding) `state.step`.
    pub tables: Tables,
}

impl Checkpoint {
    /// Writes the checkpoint to `path` atomically.
    pub fn write(&self, path: &Path) -> Result<()> {
        let mut w = Vec::new();
        w.extend_from_slice(MAGIC);
        put_bytes(&mut w, self.scene_hash.as_bytes());
        put_u64(&mut w, self.state.step);
        for v in [&self.state.x, &self.state.y, &self.state.theta] {
            put_f64s(&mut w, v);
        }
        match &self.fluid {
            None => put_u64(&mut w, 0),
            Some(snap) => encode_snapshot(&mut w, snap),
        }
        put_table(&mut w, &self.tables.particles, path)?;
        put_table(&mut w, &self.tables.pairs, path)?;
        put_table(&mut w, &self.tables.fields, path)?;
        let (staged, mut file) = StagedFile::create(path)?;
        file.write_all(&w).map_err(|e| Error::Io { path: path.into(), source: e })?;
        file.sync_all().map_err(|e| Error::Io { path: path.into(), source: e })?;
        staged.commit()?;
        Ok(())
    }

    /// Reads a checkpoint written by [`Checkpoint::write`].
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::Io { path: path.into(), source: e })?;
        let mut r = Reader { buf: &bytes, path };
        if r.take(8)? != MAGIC {
            return Err(Error::checkpoint(path, "not an activeforce checkpoint (bad magic)"));
        }
        let scene_hash =
            String::from_utf8(r.bytes()?.to_vec()).map_err(|_| Error::checkpoint(path, "bad scene hash"))?;
        let step = r.u64()?;
        let state = ParticleState { step, x: r.f64s()?, y: r.f64s()?, theta: r.f64s()? };
        if state.y.len() != state.x.len() || state.theta.len() != state.x.len() {
            return Err(Error::checkpoint(path, "state vectors differ in length"));
        }
        let fluid = decode_snapshot(&mut r)?;
        let tables = Tables { particles: r.table()?, pairs: r.table()?, fields: r.table()? };
        if !r.buf.is_empty() {
            return Err(Error::checkpoint(path, format!("{} trailing bytes", r.buf.len())));
        }
        Ok(Self { scene_hash, state, fluid, tables })
    }
}

pub(crate) fn put_u64(w: &mut Vec<u8>, v: u64) {
    w.extend_from_slice(&v.to_le_bytes());
}

pub(crate) fn put_bytes(w: &mut Vec<u8>, b: &[u8]) {
    put_u64(w, b.len() as u64);
    w.extend_from_slice(b);
}

pub(crate) fn put_f64s(w: &mut Vec<u8>, v: &[f64]) {
    put_u64(w, v.len() as u64);
    w.reserve(8 * v.len());
    for x in v {
        w.extend_from_slice(&x.to_le_bytes());
    }
}

fn put_table<T: Table>(w: &mut Vec<u8>, table: &T, path: &Path) -> Result<()> {
    let batch = table.to_batch(path)?;
    put_u64(w, batch.num_columns() as u64);
    for (field, col) in batch.schema().fields().iter().zip(batch.columns()) {
        put_bytes(w, field.name().as_bytes());
        match col.data_type() {
            DataType::Float64 => {
                put_u64(w, 1);
                let a = col.as_any().downcast_ref::<Float64Array>().expect("type checked");
                // Nullable columns store NaN as null; keep NaN in the checkpoint.
                let v: Vec<f64> = (0..a.len()).map(|k| if a.is_null(k) { f64::NAN } else { a.value(k) }).collect();
                put_f64s(w, &v);
            }
            DataType::UInt32 => {
                put_u64(w, 2);
                let a = col.as_any().downcast_ref::<UInt32Array>().expect("type checked");
                put_u64(w, a.len() as u64);
                for v in a.values() {
                    w.extend_from_slice(&v.to_le_bytes());
                }
            }
            DataType::UInt64 => {
                put_u64(w, 3);
                let a = col.as_any().downcast_ref::<UInt64Array>().expect("type checked");
                put_u64(w, a.len() as u64);
                for v in a.values() {
                    w.extend_from_slice(&v.to_le_bytes());
                }
            }
            other => {
                return Err(Error::checkpoint(
                    path,
                    format!("column `{}` of type {other} cannot be stored", field.name()),
                ));
            }
        }
    }
    Ok(())
}

/// A cursor over checkpoint bytes; every read checks the remaining length.
pub(crate) struct Reader<'a> {
    pub(crate) buf: &'a [u8],
    pub(crate) path: &'a Path,
}

impl<'a> Reader<'a> {
    pub(crate) fn take(&mut self, n: usize) -> Result<&'a [u8]> {
        if self.buf.len() < n {
            return Err(Error::checkpoint(self.path, "truncated"));
        }
        let (head, tail) = self.buf.split_at(n);
        self.buf = tail;
        Ok(head)
    }

    pub(crate) fn u64(&mut self) -> Result<u64> {
        Ok(u64::from_le_bytes(self.take(8)?.try_into().expect("8 bytes")))
    }

    fn len(&mut self, width: usize) -> Result<usize> {
        let n = self.u64()? as usize;
        if n.checked_mul(width).is_none_or(|b| b > self.buf.len()) {
            return Err(Error::checkpoint(self.path, "truncated"));
        }
        Ok(n)
    }

    pub(crate) fn bytes(&mut self) -> Result<&'a [u8]> {
        let n = self.len(1)?;
        self.take(n)
    }

    pub(crate) fn f64s(&mut self) -> Result<Vec<f64>> {
        let n = self.len(8)?;
        Ok(self.take(8 * n)?.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().expect("8"))).collect())
    }

    fn table<T: Table>(&mut self) -> Result<T> {
        let schema = T::schema();
        let ncols = self.u64()? as usize;
        if ncols != schema.fields().len() {
            return Err(Error::checkpoint(self.path, format!("table `{}` has {ncols} columns", T::NAME)));
        }
        let mut columns: Vec<ArrayRef> = Vec::with_capacity(ncols);
        for field in schema.fields() {
            let name = self.bytes()?;
            if name != field.name().as_bytes() {
                return Err(Error::checkpoint(
                    self.path,
                    format!("table `{}`: expected column `{}`", T::NAME, field.name()),
                ));
            }
            let tag = self.u64()?;
            let array: ArrayRef = match (tag, field.data_type()) {
                (1, DataType::Float64) => {
                    let v = self.f64s()?;
                    if field.is_nullable() {
                        Arc::new(v.iter().map(|x| (!x.is_nan()).then_some(*x)).collect::<Float64Array>())
                    } else {
                        Arc::new(Float64Array::from(v))
                    }
                }
                (2, DataType::UInt32) => {
                    let n = self.len(4)?;
                    let v: Vec<u32> = self
                        .take(4 * n)?
                        .chunks_exact(4)
                        .map(|c| u32::from_le_bytes(c.try_into().expect("4")))
                        .collect();
                    Arc::new(UInt32Array::from(v))
                }
                (3, DataType::UInt64) => {
                    let n = self.len(8)?;
                    let v: Vec<u64> = self
                        .take(8 * n)?
                        .chunks_exact(8)
                        .map(|c| u64::from_le_bytes(c.try_into().expect("8")))
                        .collect();
                    Arc::new(UInt64Array::from(v))
                }
                _ => {
                    return Err(Error::checkpoint(
                        self.path,
                        format!("table `{}` column `{}`: bad type tag {tag}", T::NAME, field.name()),
                    ));
                }
            };
            columns.push(array);
        }
        let batch = RecordBatch::try_new(schema, columns)
            .map_err(|e| Error::checkpoint(self.path, format!("table `{}`: {e}", T::NAME)))?;
        Ok(T::from_batch(&batch, self.path)?)
    }
}
