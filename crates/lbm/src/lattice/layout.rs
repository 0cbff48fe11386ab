//! Where each population is stored.
//!
//! Populations are stored shifted (g_i = f_i − w_i, see [`crate::collision`]) as
//! struct-of-arrays *per row*: row y holds nine runs of N values, one per direction,
//! index `(y·9 + i)·S + x`, with a row stride S ≥ N padded so that the nine runs do not
//! share L1 sets ([`row_stride`]; snapshots use S = N).
//!
//! The in-place scheme alternates between two layouts:
//!
//! * *Canonical*: slot (x, i) holds f*_i(x).
//! * *Swapped*: slot (x, i) holds f*_ī(x + c_i), the population that has already streamed
//!   into x along ī = −i.
//!
//! The two-lattice scheme is always canonical. Snapshots are always written canonical,
//! and a restore leaves the lattice canonical.

use super::Lattice;
use crate::d2q9::{CX, CY, OPP};
use crate::real::Real;

/// The buffers' row stride for N nodes of `bytes` each: the smallest S ≥ N for which the
/// nine slot rows of a lattice row, S values apart, start at least one cache line
/// (64 bytes) apart modulo 4 KiB. With S = N a power of two, the nine streams a kernel
/// reads and writes at once all map to the same L1 sets (8 ways for 9 streams), which
/// slows the kernel markedly at 2048². The padding is under 1 % of the memory at N ≥ 1024.
pub(crate) fn row_stride(n: usize, bytes: usize) -> usize {
    let apart = |s: usize| {
        (1..9).all(|k| {
            let r = (k * s * bytes) % 4096;
            r.min(4096 - r) >= 64
        })
    };
    (n..).find(|&s| apart(s)).expect("S·bytes ≡ 448 mod 4096 passes, and some S < N + 1024 has it")
}

/// Upstream index i − c, periodic; c ∈ {−1, 0, 1}.
#[inline(always)]
pub(super) fn wrap(i: usize, c: i32, n: usize) -> usize {
    (i + n).wrapping_sub(c as isize as usize) % n
}

impl<T: Real> Lattice<T> {
    /// The pre-collision populations f(n+1) − w that stream into node (ix, iy) from `buf`
    /// (stored in the current layout).
    pub(super) fn gathered(&self, buf: &[T], ix: usize, iy: usize) -> [T; 9] {
        let (n, s) = (self.cfg.n, self.stride);
        if self.swapped {
            std::array::from_fn(|q| buf[(iy * 9 + OPP[q]) * s + ix])
        } else {
            std::array::from_fn(|q| buf[(wrap(iy, CY[q], n) * 9 + q) * s + wrap(ix, CX[q], n)])
        }
    }

    /// Index in the buffer of the stored post-collision population f*_q(ix, iy).
    pub(super) fn slot(&self, ix: usize, iy: usize, q: usize) -> usize {
        let (n, s) = (self.cfg.n, self.stride);
        if self.swapped {
            // Swapped layout: f*_q(x) has streamed to x + c_q, into slot direction q̄.
            // (No `%`: the fields of every node go through here, and a division per
            // index would cost more than the lattice step itself.)
            let ahead = |i: usize, c: i32| match c {
                1 if i + 1 == n => 0,
                1 => i + 1,
                -1 if i == 0 => n - 1,
                -1 => i - 1,
                _ => i,
            };
            (ahead(iy, CY[q]) * 9 + OPP[q]) * s + ahead(ix, CX[q])
        } else {
            (iy * 9 + q) * s + ix
        }
    }

    /// The nine stored (post-collision) shifted populations g* = f* − w of node (ix, iy).
    pub fn node_populations(&self, ix: usize, iy: usize) -> [T; 9] {
        let buf = &self.bufs[self.cur];
        std::array::from_fn(|q| buf[self.slot(ix, iy, q)])
    }

    /// Overwrites one shifted population of the current state (tests of the guard).
    #[doc(hidden)]
    pub fn poke(&mut self, ix: usize, iy: usize, q: usize, g: T) {
        let k = self.slot(ix, iy, q);
        self.bufs[self.cur][k] = g;
        self.bound = None;
    }
}
