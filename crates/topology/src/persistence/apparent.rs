//! Step 4 of the larger graphs: the apparent pairs, by a walk over the adjacency rows.
//!
//! An edge with a *lower triangle* (one whose latest edge it is) pairs at zero length with
//! the earliest of them, which is both its first cofacet and a triangle whose latest facet
//! it is (an *apparent pair*, Bauer 2021); these are most of the H1 pairs and need no
//! column. For edge {p, q} of rank r the partner's apex x minimises max(rank px, rank qx)
//! over the common neighbours x whose two arcs both come before r. With q's arcs marked by
//! rank, p's row is walked in rank order until its ranks reach r or the best maximum so
//! far (every later apex has a larger one): a few steps per edge, no triangle listed. Each
//! edge is taken at its end of larger label q, whose row is marked once for all its edges
//! to smaller labels and unmarked after. The first [`WALK_STEPS`] steps are taken without
//! a branch (a step past the walk's end is masked out), so that only the longer walks end
//! in a mispredicted exit; with AVX2 every step is in such a block (`avx2::apparent_walk`).

use super::memory::make_room;
use super::reduce::PivotSlot;
use super::sort::RankedEdges;
use super::{Adjacency, Bar, Diagram, NONE, PersistenceOptions, Simplex};
use super::{adjacency::ROW_PAD, column::key};

/// Steps of the walk taken without a branch: the walks' lengths spread from 0 to about
/// 15 on the benchmark graphs (mean about 6), and 8 did best among 6, 8 and 12.
pub(super) const WALK_STEPS: usize = 8;
const _: () = assert!(WALK_STEPS <= ROW_PAD);

/// Edges sampled by [`ApparentWalk::column_share`].
const SHARE_SAMPLES: usize = 256;

/// The walk's result and scratch.
#[derive(Debug, Default)]
pub(super) struct ApparentWalk {
    /// The middle rank of each rank's apparent partner (its lower triangle of smallest
    /// middle rank), [`NONE`] for an edge without a lower triangle.
    pub(super) partner: Vec<u32>,
    /// Per vertex label: the rank of its arc to the vertex whose row is marked, [`NONE`]
    /// when unmarked.
    mark: Vec<u32>,
}

impl ApparentWalk {
    /// Each edge's apparent partner into `partner`, found by the walk (with AVX2 if
    /// `simd`); returns the number of apparent pairs.
    pub(super) fn walk(&mut self, rows: &Adjacency, simd: bool) -> usize {
        let (n, m) = (rows.nodes(), rows.ends.len());
        make_room(&mut self.partner, m).resize(m, NONE);
        let mark = &mut self.mark;
        mark.clear();
        mark.resize(n, NONE);
        let mark = &mut mark[..];
        let (packed, start, nbr, arank, fwd) =
            (&rows.by_rank[..], &rows.row_start[..], &rows.neighbour[..], &rows.arc_rank[..], &rows.first_up[..]);
        let by_rank_best = &mut self.partner[..];
        #[cfg(target_arch = "x86_64")]
        if simd {
            // SAFETY: the caller has checked that the processor has AVX2; every neighbour
            // in `packed` (its padding is zero) is a node label below n = mark.len().
            return unsafe { super::avx2::apparent_walk(packed, start, nbr, arank, fwd, mark, by_rank_best) };
        }
        let _ = simd;
        let mut apparent_pairs = 0;
        for q in 0..n {
            let (sq, eq) = (start[q] as usize, start[q + 1] as usize);
            mark_arcs(mark, &packed[sq..eq]);
            for a in sq..fwd[q] as usize {
                let (p, r) = (nbr[a] as usize, arank[a]);
                let (row, len) = (start[p] as usize, (start[p + 1] - start[p]) as usize);
                let mut best = NONE;
                // The steps past the row's end (into the next rows or the padding) are
                // masked out.
                for k in 0..WALK_STEPS {
                    let arc = packed[row + k];
                    let (rp, rq) = (arc as u32, mark[(arc >> 32) as usize]);
                    let apex = rp < r && rq < r && k < len;
                    best = best.min(std::hint::select_unpredictable(apex, rp.max(rq), NONE));
                }
                if len <= WALK_STEPS || packed[row + WALK_STEPS - 1] as u32 >= r.min(best) {
                    by_rank_best[r as usize] = best;
                    apparent_pairs += (best != NONE) as usize;
                    continue;
                }
                let mut below = r.min(best);
                for &arc in &packed[row + WALK_STEPS..row + len] {
                    let rp = arc as u32;
                    if rp >= below {
                        break;
                    }
                    let rq = mark[(arc >> 32) as usize];
                    let apex = rq < r;
                    best = std::hint::select_unpredictable(apex, best.min(rp.max(rq)), best);
                    below = below.min(best);
                }
                by_rank_best[r as usize] = best;
                apparent_pairs += (best != NONE) as usize;
            }
            clear_marks(mark, &packed[sq..eq]);
        }
        apparent_pairs
    }

    /// An estimate of the share of the edges outside the forest that will need a column
    /// (those with no lower triangle, so no apparent partner), from every
    /// (m / [`SHARE_SAMPLES`])-th edge in rank order: the prefix of q's row before the
    /// edge is marked, and the prefix of p's row looks for a marked neighbour. Leaves
    /// the marks cleared.
    pub(super) fn column_share(&mut self, rows: &Adjacency, in_forest: &[bool]) -> f64 {
        let (n, m) = (rows.nodes(), rows.ends.len());
        let mark = &mut self.mark;
        mark.clear();
        mark.resize(n, NONE);
        let (packed, start) = (&rows.by_rank[..], &rows.row_start[..]);
        let (mut sampled, mut columns) = (0u32, 0u32);
        for r in (0..m).step_by((m / SHARE_SAMPLES).max(1)) {
            if in_forest[r] {
                continue;
            }
            let [p, q] = rows.ends[r].map(|x| x as usize);
            let r = r as u32;
            let row_q = &packed[start[q] as usize..start[q + 1] as usize];
            let before = &row_q[..row_q.partition_point(|&arc| (arc as u32) < r)];
            mark_arcs(mark, before);
            let mut lower = false;
            for &arc in &packed[start[p] as usize..start[p + 1] as usize] {
                if arc as u32 >= r {
                    break;
                }
                lower |= mark[(arc >> 32) as usize] != NONE;
            }
            clear_marks(mark, before);
            sampled += 1;
            columns += !lower as u32;
        }
        columns as f64 / sampled.max(1) as f64
    }
}

/// Marks the target of each arc (`target << 32 | rank`) with the arc's rank.
#[inline(always)]
pub(super) fn mark_arcs(mark: &mut [u32], arcs: &[u64]) {
    for &arc in arcs {
        mark[(arc >> 32) as usize] = arc as u32;
    }
}

/// Clears the marks that [`mark_arcs`] set for these arcs.
#[inline(always)]
pub(super) fn clear_marks(mark: &mut [u32], arcs: &[u64]) {
    for &arc in arcs {
        mark[(arc >> 32) as usize] = NONE;
    }
}

/// Reports the apparent pairs (in rank order) if asked; `d.stats.apparent_pairs` already
/// holds their count, taken as the pass set them.
pub(super) fn apparent_bars(slots: &[PivotSlot], edges: &RankedEdges, d: &mut Diagram, opt: &PersistenceOptions) {
    if !opt.keep_zero_length {
        return;
    }
    for (r, slot) in slots.iter().enumerate() {
        if slot.apparent != NONE {
            let e = edges.id[r];
            let t = edges.triangle(key(r as u32, slot.apparent));
            d.bars.push(Bar {
                dim: 1,
                birth: edges.weight[r],
                death: edges.weight[r],
                essential: false,
                creator: Simplex::Edge(e),
                destroyer: Some(t),
                birth_edge: Some(e),
                death_edge: Some(e),
            });
        }
    }
}
