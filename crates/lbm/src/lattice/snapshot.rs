//! Bit-exact checkpoints: [`Snapshot`] holds the state in the canonical layout without
//! padding, so a restore followed by steps reproduces the original run bit for bit.

use super::Lattice;
use crate::error::{Error, Result};
use crate::real::Real;

/// A copy of the current state of a lattice, for checkpoints: restoring it and stepping
/// reproduces the original run bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot<T> {
    /// Nodes per side.
    pub n: usize,
    /// Completed steps.
    pub step: u64,
    /// Shifted populations g = f − w in the canonical layout without padding, index
    /// (iy·9 + i)·N + ix: slot (x, i) holds the post-collision f*_i(x) − w_i.
    pub populations: Vec<T>,
    /// Pending point forces x (lattice units), index iy·N + ix.
    pub force_x: Vec<T>,
    /// Pending point forces y.
    pub force_y: Vec<T>,
    /// Point forces applied in the last step x (they enter the velocity of this state).
    pub applied_x: Vec<T>,
    /// Point forces applied in the last step y.
    pub applied_y: Vec<T>,
    /// Uniform body force (lattice units).
    pub body_force: [f64; 2],
}

impl<T: Real> Lattice<T> {
    /// A copy of the current state.
    pub fn snapshot(&self) -> Snapshot<T> {
        Snapshot {
            n: self.cfg.n,
            step: self.step,
            populations: self.canonical(),
            force_x: self.force_x.clone(),
            force_y: self.force_y.clone(),
            applied_x: self.applied_x.clone(),
            applied_y: self.applied_y.clone(),
            body_force: self.body,
        }
    }

    /// Restores a snapshot taken from a lattice of the same size.
    pub fn restore(&mut self, snap: &Snapshot<T>) -> Result<()> {
        let n = self.cfg.n;
        let planes = [&snap.force_x, &snap.force_y, &snap.applied_x, &snap.applied_y];
        if snap.n != n || snap.populations.len() != 9 * n * n || planes.iter().any(|p| p.len() != n * n) {
            return Err(Error::SnapshotMismatch {
                expected: format!("{n}x{n} {}", T::NAME),
                found: format!("{}x{} ({} values)", snap.n, snap.n, snap.populations.len()),
            });
        }
        let stride = self.stride;
        for (row, from) in self.bufs[self.cur].chunks_exact_mut(stride).zip(snap.populations.chunks_exact(n)) {
            row[..n].copy_from_slice(from);
        }
        self.force_x.copy_from_slice(&snap.force_x);
        self.force_y.copy_from_slice(&snap.force_y);
        self.forced = snap.force_x.iter().chain(&snap.force_y).any(|v| *v != T::ZERO);
        self.applied_x.copy_from_slice(&snap.applied_x);
        self.applied_y.copy_from_slice(&snap.applied_y);
        self.applied = snap.applied_x.iter().chain(&snap.applied_y).any(|v| *v != T::ZERO);
        self.body = snap.body_force;
        self.step = snap.step;
        self.prev = None;
        self.fresh = true;
        self.swapped = false;
        self.bound = None;
        let max = |p: &[T]| p.iter().fold(0.0f64, |m, v| m.max(v.to_f64().abs()));
        self.force_max = [max(&self.force_x), max(&self.force_y)];
        Ok(())
    }

    /// The post-collision populations in the canonical layout without padding, index
    /// (iy·9 + i)·N + ix.
    fn canonical(&self) -> Vec<T> {
        let buf = &self.bufs[self.cur];
        let n = self.cfg.n;
        if !self.swapped {
            return buf.chunks_exact(self.stride).flat_map(|row| &row[..n]).copied().collect();
        }
        let mut out = vec![T::ZERO; 9 * n * n];
        for iy in 0..n {
            for q in 0..9 {
                for ix in 0..n {
                    out[(iy * 9 + q) * n + ix] = buf[self.slot(ix, iy, q)];
                }
            }
        }
        out
    }
}
