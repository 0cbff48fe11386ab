//! Periodic cell list: the box is cut into n × n square cells of width w = L/n ≥ r_c, so
//! every pair within the cutoff lies in the same or in adjacent cells (cyclically).
//!
//! Build: a counting sort of the particles by cell (O(N + n²), no comparison sort);
//! within a cell, particles keep ascending index order. Query: each cell c is paired
//! with itself and with each adjacent cell d > c (linear index `cy·n + cx`), so every
//! unordered pair of cells is visited once, also when n < 3 and several offsets wrap to
//! the same cell. For interior cells the four forward neighbours are two contiguous
//! runs of the sorted arrays (the rest of the own row's next cell, and three cells of
//! the row above), which the hot loop scans without indirection.
//!
//! The cell width carries a relative margin of 1e−8 over the cutoff so that rounding in
//! `floor(x·n/L)` can never put two particles closer than r_c two cells apart.
//!
//! Output order ("cell order"): cells in row-major order; within a cell, its particles
//! a in ascending index, each followed by the candidates of the visited cells in their
//! sorted order. Pairs are stored as (min, max) index with r_min − r_max. The order is a
//! fixed function of the positions, L, r_c and N, never of the thread count.

use std::ops::Range;

use rayon::prelude::*;

use crate::pairs::{Pair, PairList, Segment};
use crate::periodic::Periodic;

/// Relative margin of the cell width over the cutoff (see the module docs).
const WIDTH_MARGIN: f64 = 1e-8;

/// A periodic cell list over wrapped positions.
#[derive(Debug, Clone)]
pub(crate) struct CellList {
    periodic: Periodic,
    cutoff2: f64,
    max_cells_per_side: usize,
    /// Cells per side.
    n: usize,
    inv_width: f64,
    cell_of: Vec<u32>,
    /// `start[c]..start[c + 1]` are cell c's slots in the sorted arrays.
    start: Vec<u32>,
    cursor: Vec<u32>,
    spos: Vec<[f64; 2]>,
    sid: Vec<u32>,
}

impl CellList {
    /// A cell list for cutoff `cutoff` (already checked against the box), with room for
    /// `capacity` particles.
    pub(crate) fn new(periodic: Periodic, cutoff: f64, capacity: usize) -> Self {
        let max_cells_per_side = ((periodic.side() / (cutoff * (1.0 + WIDTH_MARGIN))).floor() as usize).max(1);
        Self {
            periodic,
            cutoff2: cutoff * cutoff,
            max_cells_per_side,
            n: 1,
            inv_width: 1.0 / periodic.side(),
            cell_of: Vec::with_capacity(capacity),
            start: Vec::new(),
            cursor: Vec::new(),
            spos: Vec::with_capacity(capacity),
            sid: Vec::with_capacity(capacity),
        }
    }

    /// Cells per side the list would use for `count` particles: as many as the cutoff
    /// allows, but no more than about 2N cells in all (a sparse system would otherwise
    /// spend its time on empty cells; larger cells stay correct).
    pub(crate) fn cells_per_side(&self, count: usize) -> usize {
        let by_count = ((2 * count.max(1)) as f64).sqrt().floor() as usize;
        self.max_cells_per_side.min(by_count.max(1))
    }

    /// Bytes allocated (capacity).
    pub(crate) fn allocated_bytes(&self) -> usize {
        self.cell_of.capacity() * 4
            + (self.start.capacity() + self.cursor.capacity()) * 4
            + self.spos.capacity() * 16
            + self.sid.capacity() * 4
    }

    /// Sorts the particles (wrapped positions `x`, `y`) into cells.
    pub(crate) fn build(&mut self, x: &[f64], y: &[f64]) {
        let count = x.len();
        let n = self.cells_per_side(count);
        self.n = n;
        self.inv_width = n as f64 / self.periodic.side();
        let cells = n * n;
        self.start.clear();
        self.start.resize(cells + 1, 0);
        self.cell_of.clear();
        let last = n - 1;
        for (&xi, &yi) in x.iter().zip(y) {
            let cx = ((xi * self.inv_width) as usize).min(last);
            let cy = ((yi * self.inv_width) as usize).min(last);
            let c = cy * n + cx;
            self.cell_of.push(c as u32);
            self.start[c + 1] += 1;
        }
        for c in 0..cells {
            self.start[c + 1] += self.start[c];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.start[..cells]);
        self.spos.clear();
        self.spos.resize(count, [0.0; 2]);
        self.sid.clear();
        self.sid.resize(count, 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let slot = &mut self.cursor[c as usize];
            let k = *slot as usize;
            *slot += 1;
            self.spos[k] = [x[i], y[i]];
            self.sid[k] = i as u32;
        }
    }

    /// Fills `out` with every pair closer than the cutoff, in cell order, using the
    /// current rayon pool when `parallel` (the result is the same either way).
    pub(crate) fn collect(&self, out: &mut PairList, parallel: bool) {
        let n = self.n;
        let chunks = if parallel { (rayon::current_num_threads() * 4).min(n) } else { 1 };
        let segments = out.reset(chunks);
        if chunks == 1 {
            self.scan_rows(0..n, &mut segments[0]);
        } else {
            segments.par_iter_mut().enumerate().for_each(|(k, seg)| {
                let rows = (k * n / chunks)..((k + 1) * n / chunks);
                self.scan_rows(rows, seg);
            });
        }
    }

    #[inline(always)]
    fn range(&self, c: usize) -> Range<usize> {
        self.start[c] as usize..self.start[c + 1] as usize
    }

    /// Scans the cells of rows `rows`, appending their pairs to `seg`.
    fn scan_rows(&self, rows: Range<usize>, seg: &mut Segment) {
        let n = self.n;
        for cy in rows {
            for cx in 0..n {
                let c = cy * n + cx;
                let own = self.range(c);
                if own.is_empty() {
                    continue;
                }
                // Interior: no neighbour wraps, so the cells with a larger index are exactly the
                // right neighbour and the row above. (Row 0's wrapped neighbours in row n − 1
                // have larger indices, so row 0 is not interior.)
                let interior = n >= 3 && cx >= 1 && cx + 1 < n && cy >= 1 && cy + 1 < n;
                if interior {
                    // Own cell after a, then cell c + 1: one run. Row above: cells
                    // c + n − 1 ..= c + n + 1, one run.
                    let run_end = self.start[c + 2] as usize;
                    let above = self.start[c + n - 1] as usize..self.start[c + n + 2] as usize;
                    let k = own.len();
                    seg.reserve(k * (run_end - own.start) + k * above.len());
                    if n >= 5 {
                        // Candidates are at most two cell widths (≤ 0.4 L) apart, so
                        // the minimum image is the plain difference: skip the test.
                        self.scan_interior::<false>(own, run_end, above, seg);
                    } else {
                        self.scan_interior::<true>(own, run_end, above, seg);
                    }
                } else {
                    let (nb, m) = self.forward_neighbours(cx, cy);
                    let k = own.len();
                    let mut bound = k * k;
                    for &d in &nb[..m] {
                        bound += k * self.range(d).len();
                    }
                    seg.reserve(bound);
                    for a in own.clone() {
                        let (pa, ia) = (self.spos[a], self.sid[a]);
                        for b in a + 1..own.end {
                            self.offer::<true>(seg, pa, ia, b);
                        }
                        for &d in &nb[..m] {
                            for b in self.range(d) {
                                self.offer::<true>(seg, pa, ia, b);
                            }
                        }
                    }
                }
            }
        }
    }

    /// The pairs of an interior cell `own`: with the rest of its own run up to
    /// `run_end` and with the run `above`.
    #[inline(always)]
    fn scan_interior<const WRAP: bool>(
        &self,
        own: Range<usize>,
        run_end: usize,
        above: Range<usize>,
        seg: &mut Segment,
    ) {
        for a in own {
            let (pa, ia) = (self.spos[a], self.sid[a]);
            for b in a + 1..run_end {
                self.offer::<WRAP>(seg, pa, ia, b);
            }
            for b in above.clone() {
                self.offer::<WRAP>(seg, pa, ia, b);
            }
        }
    }

    /// The distinct cells adjacent to (cx, cy), cyclically, with a larger linear index,
    /// in ascending order.
    fn forward_neighbours(&self, cx: usize, cy: usize) -> ([usize; 8], usize) {
        let n = self.n;
        let c = cy * n + cx;
        let mut nb = [0usize; 8];
        let mut m = 0;
        for oy in [n - 1, 0, 1] {
            for ox in [n - 1, 0, 1] {
                let d = ((cy + oy) % n) * n + (cx + ox) % n;
                if d > c && !nb[..m].contains(&d) {
                    nb[m] = d;
                    m += 1;
                }
            }
        }
        nb[..m].sort_unstable();
        (nb, m)
    }

    /// Tests particle at sorted slot `b` against (pa, ia) and keeps the pair if closer
    /// than the cutoff. The displacement is always computed as r_a − r_b and negated for
    /// the (min, max) orientation, which equals r_min − r_max bit for bit. `WRAP = false`
    /// only where the minimum image is known to be the plain difference (it would return
    /// the same bits).
    #[inline(always)]
    fn offer<const WRAP: bool>(&self, seg: &mut Segment, pa: [f64; 2], ia: u32, b: usize) {
        let pb = self.spos[b];
        let (mut dx, mut dy) = (pa[0] - pb[0], pa[1] - pb[1]);
        if WRAP {
            dx = self.periodic.min_image_near(dx);
            dy = self.periodic.min_image_near(dy);
        }
        let r2 = dx * dx + dy * dy;
        let ib = self.sid[b];
        let pair =
            if ia < ib { Pair { i: ia, j: ib, dx, dy, r2 } } else { Pair { i: ib, j: ia, dx: -dx, dy: -dy, r2 } };
        seg.offer(pair, r2 < self.cutoff2);
    }
}
