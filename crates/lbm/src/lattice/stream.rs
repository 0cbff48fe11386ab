//! One lattice step in either streaming scheme ([`Streaming`]), rows in parallel.
//!
//! * **In place, AA pattern (default).** One lattice, whose state alternates between the
//!   canonical and the swapped layout (see `layout`). From a canonical state the step
//!   reads slot (x − c_i, i) (the pull gather) and writes f*_i(x) to slot (x + c_i, ī),
//!   which is the same slot as (x − c_ī, ī): each node reads and writes the same nine
//!   slots and no other node touches them, so the step is in place and needs no
//!   write-allocate traffic; the result is swapped. From a swapped state each node reads
//!   its own slots (slot ī gives f_i(x)) and writes f*_i(x) back to its own slot i: the
//!   result is canonical again. Both are 18 values of memory traffic per node update.
//!   Rows are split between rayon tasks; a canonical step hands each task the nine row
//!   slices its row's nodes own (rows y − 1, y, y + 1).
//! * **Two lattices, pull scheme.** Gather from the source lattice, write the destination
//!   (27 values per node with write-allocate). Kept as the reference of the in-place
//!   kernel and because it keeps the pre-collision populations of time n, which
//!   [`Lattice::stress_neq`] needs (it returns `None` in place).
//!
//! Rayon tasks take at least about 16k nodes, so small lattices run on one thread
//! without scheduling overhead. Rows are independent, so results do not depend on the
//! thread count.

use rayon::prelude::*;

use super::kernel::{
    ForceField, StepForce, fastest, local_row, push_row, row_kernel, vector_path, with_force, with_kernel,
};
#[cfg(target_arch = "x86_64")]
use super::kernel::{local_row_avx2, push_row_avx2, row_kernel_avx2};
use super::layout::wrap;
use super::{Lattice, Streaming};
use crate::collision::Collide;
use crate::d2q9::CY;
use crate::error::Result;
use crate::real::Real;

/// The least number of rows per rayon task: about 16k nodes.
fn min_rows(n: usize) -> usize {
    (16_384 / n).max(1)
}

/// One pull step from `src` into `dst`, rows in parallel; one guard verdict per row.
fn run_rows<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    stride: usize,
    op: &C,
    force: &F,
    lim: T,
) -> Vec<bool> {
    let vector = vector_path();
    dst.par_chunks_mut(9 * stride)
        .enumerate()
        .with_min_len(min_rows(n))
        .map(|(y, row)| fastest!(vector, row_kernel | row_kernel_avx2(src, row, n, stride, y, op, force, lim)))
        .collect()
}

/// One in-place step over the whole lattice `buf` (a push step on a canonical state, a
/// local step on a swapped one), rows in parallel. Returns the largest row bound of
/// the new state as a value (NaN if any population is NaN; a max, so the same for any
/// split into tasks).
fn in_place_rows<T: Real, C: Collide<T>, F: ForceField<T>>(
    buf: &mut [T],
    swapped: bool,
    n: usize,
    stride: usize,
    op: &C,
    force: &F,
) -> T {
    let vector = vector_path();
    let bound = if swapped {
        buf.par_chunks_mut(9 * stride)
            .enumerate()
            .with_min_len(min_rows(n))
            .map(|(y, row)| fastest!(vector, local_row | local_row_avx2(row, n, stride, y, op, force)))
            .max()
    } else {
        // Row y's nodes own slot directions with c_y = 0 of row y, c_y = +1 of row y − 1
        // and c_y = −1 of row y + 1: hand each task exactly those nine row slices.
        let mut slots: Vec<Option<&mut [T]>> = buf.chunks_exact_mut(stride).map(|r| Some(&mut r[..n])).collect();
        let units: Vec<[&mut [T]; 9]> = (0..n)
            .map(|y| std::array::from_fn(|q| slots[wrap(y, CY[q], n) * 9 + q].take().unwrap_or_default()))
            .collect();
        units
            .into_par_iter()
            .enumerate()
            .with_min_len(min_rows(n))
            .map(|(y, u)| fastest!(vector, push_row | push_row_avx2(u, n, y, op, force)))
            .max()
    };
    T::from_ordered_bits(bound.unwrap_or_default())
}

impl<T: Real> Lattice<T> {
    /// One fused collide-and-stream step with the stability guard. Pending point forces
    /// are applied and cleared. On [`Error::Unstable`](crate::Error::Unstable) the lattice
    /// keeps its current (checked) state and step count; the pending forces are dropped.
    pub fn step_once(&mut self) -> Result<()> {
        if self.fresh {
            self.check()?;
        }
        match self.cfg.streaming {
            Streaming::InPlace => self.step_in_place(),
            Streaming::TwoLattice => self.step_two_lattice(),
        }
    }

    /// Runs `steps` steps, ending at the first failure.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step_once()?;
        }
        Ok(())
    }

    /// One step of the AA pattern. The guard runs before anything is overwritten: proven
    /// by [`Self::bound_proves_pass`] when it can, else by an exact read-only pass over
    /// the lattice.
    fn step_in_place(&mut self) -> Result<()> {
        let (n, stride) = (self.cfg.n, self.stride);
        let lim = self.speed2_limit();
        let swapped = self.swapped;
        if !self.bound_proves_pass(lim) {
            let buf = &self.bufs[self.cur];
            let force = StepForce::new(self.forced, &self.force_x, &self.force_y, n, self.body);
            let ok = with_force!(&force, |f| super::guard::check_rows(buf, swapped, n, stride, f, lim));
            if let Some(iy) = ok.iter().position(|r| !r) {
                return Err(self.unstable(iy));
            }
        }
        let buf = &mut self.bufs[self.cur];
        let force = StepForce::new(self.forced, &self.force_x, &self.force_y, n, self.body);
        let b = with_kernel!(&self.kernel, &force, |op, f| in_place_rows(buf, swapped, n, stride, op, f)).to_f64();
        self.bound = b.is_finite().then_some(b);
        self.swapped = !swapped;
        self.finish_step();
        Ok(())
    }

    /// The pull step over two lattices (the reference scheme).
    fn step_two_lattice(&mut self) -> Result<()> {
        let (n, stride) = (self.cfg.n, self.stride);
        let lim = self.speed2_limit();
        let spare = (0..3).find(|&i| i != self.cur && Some(i) != self.prev).unwrap_or(0);
        let mut dst = std::mem::take(&mut self.bufs[spare]);
        let src = &self.bufs[self.cur];
        let force = StepForce::new(self.forced, &self.force_x, &self.force_y, n, self.body);
        let ok = with_kernel!(&self.kernel, &force, |op, f| run_rows(src, &mut dst, n, stride, op, f, lim));
        self.bufs[spare] = dst;
        if let Some(iy) = ok.iter().position(|r| !r) {
            return Err(self.unstable(iy));
        }
        self.prev = Some(self.cur);
        self.cur = spare;
        self.finish_step();
        Ok(())
    }

    /// Bookkeeping after a successful step: the pending forces become the applied ones.
    fn finish_step(&mut self) {
        self.fresh = false;
        self.step += 1;
        if self.forced || self.applied {
            std::mem::swap(&mut self.force_x, &mut self.applied_x);
            std::mem::swap(&mut self.force_y, &mut self.applied_y);
            self.applied = self.forced;
            self.forced = true;
            self.clear_forces();
        }
    }
}
