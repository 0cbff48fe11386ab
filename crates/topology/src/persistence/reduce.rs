//! Step 5: the H1 reduction of the columns left after clearing and the apparent pairs,
//! and the H1 bars.
//!
//! The reduction is in cohomology (Ripser's anti-transposed reduction; de Silva, Morozov
//! & Vejdemo-Johansson 2011), over the edges from the latest to the earliest, each
//! column being an edge's coboundary (the triangles containing it). A column whose first
//! cofacet is nobody's pivot is an *emergent pair* and needs no addition; otherwise
//! columns are added until its first key is an unowned pivot or it is empty (an essential
//! class). It comes in two forms with the same columns, order and additions:
//!
//! * [`Reduction`], over triangle keys, for the graphs given the walk: the working column
//!   is a `column::WorkColumn` (a radix heap past [`HEAP_SWITCH_LEN`] keys); an apparent
//!   edge's coboundary is enumerated from the adjacency rows (a branch-free merge of its
//!   ends' rows, or the AVX2 intersection) the first time it is added, then cached,
//!   sorted; the reduced columns of the other pivots are stored, sorted, instead of
//!   Ripser's reduction-matrix columns, so adding one is a copy. A pivot lookup reads one
//!   32-byte [`PivotSlot`] per latest edge; a hash map holds only further pivots with the
//!   same latest edge.
//! * [`DenseReduction`], over the ids of the triangles the rank-order pass kept (which
//!   follow the filtration order), reading the coboundaries that pass wrote out: the
//!   working column is a bit set of ids, an addition flips one bit per key of the added
//!   column, and the pivot, the lowest bit set, is found by a scan that only moves forward
//!   (every key added lies at or after the pivot it cancels); a second level, one bit per
//!   word a flip has touched, lets the scans skip the untouched words.
//!
//! The bars are made once the reduction is done, the data of each pivot's edges fetched a
//! few columns ahead.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use shared::rng::GOLDEN_GAMMA;

use super::column::{RadixHeap, WorkColumn, key, max_mid, sort_distinct};
use super::memory::{grow_advised, make_room, prefetch};
use super::rank_pass::Coboundaries;
use super::sort::RankedEdges;
use super::{Adjacency, Bar, Diagram, NONE, PersistenceOptions, Simplex, Stats};

/// A working column longer than this is finished with a radix heap rather than by merges
/// (a merge costs the working column's length, a heap addition about the added column's,
/// but pushes every key and sorts what is left at the end). Set by timing the benchmark
/// graphs: wherever columns grow long, 4,096 beat 256, 2,048, 16,384 and merges only, and
/// elsewhere it makes no difference.
pub(super) const HEAP_SWITCH_LEN: usize = 4096;

/// The flag of a stored column's index among the dense reduction's pivot owners (the
/// others are edge ranks, below 2^31 in the graphs of the rank-order pass).
pub(super) const STORED: u32 = 1 << 31;

/// Multiply-shift hasher for the pivot table (keys are already well-mixed triangle ids;
/// SipHash would dominate the lookups).
#[derive(Default)]
struct KeyHasher(u64);

impl Hasher for KeyHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(GOLDEN_GAMMA);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        self.0 ^= self.0 >> 32;
    }
}

type PivotMap = HashMap<u64, Column, BuildHasherDefault<KeyHasher>>;

/// A stored column: a range of a buffer of keys or ids.
#[derive(Debug, Clone, Copy)]
pub(super) struct Column {
    /// Offset of its first entry.
    start: u32,
    /// Number of entries.
    len: u32,
}

/// What the reduction needs to know about one rank, in one cache line: the edge's ends
/// (local labels, to enumerate its cofacets), the middle rank of its apparent pair, the
/// first stored column with a pivot whose latest edge is this one (its middle rank and
/// its range, so reading it costs no further miss; further ones, rare, are in the hash
/// map), and where the sorted coboundary of the apparent edge is cached once it has been
/// added (`cached.len == 0`: not yet).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
pub(super) struct PivotSlot {
    /// The edge's ends, local labels.
    ends: [u32; 2],
    /// The middle rank of the edge's apparent partner, [`NONE`] if it has none.
    pub(super) apparent: u32,
    /// The middle rank of the first stored pivot whose latest edge is this one, [`NONE`]
    /// if none.
    stored_mid: u32,
    /// That stored column's range of `Reduction::stored`.
    stored: Column,
    /// The apparent edge's cached coboundary, a range of `Reduction::cache`.
    cached: Column,
}

impl PivotSlot {
    /// The slot of the edge with these ends, nothing claimed yet.
    fn empty(ends: [u32; 2]) -> Self {
        let none = Column { start: 0, len: 0 };
        Self { ends, apparent: NONE, stored_mid: NONE, stored: none, cached: none }
    }
}

/// Who owns a pivot: an apparent pair's edge (coboundary computed on its first addition,
/// then cached) or a stored column.
#[derive(Debug, Clone, Copy)]
enum Owner {
    /// The apparent edge of this rank.
    Apparent(u32),
    /// A stored reduced column, by its range of `Reduction::stored`.
    Stored(Column),
}

/// The reduction over triangle keys, and the pivot slots both reductions read.
#[derive(Debug, Default)]
pub(super) struct Reduction {
    /// One pivot slot per rank.
    pub(super) slots: Vec<PivotSlot>,
    /// The reduced columns, latest edge first: each column's rank and its pivot (`None`:
    /// an essential class).
    pub(super) finished: Vec<(u32, Option<u64>)>,
    /// Stored pivots beyond the first of each latest edge (the first is in its slot).
    pivots: PivotMap,
    /// The stored reduced columns' keys, sorted, pivot first.
    stored: Vec<u64>,
    /// The cached coboundaries of apparent edges, sorted.
    cache: Vec<u64>,
    /// The working column.
    work: WorkColumn,
    /// The working column of a long reduction.
    heap: RadixHeap,
    /// An apparent coboundary enumerated for an addition, before it is cached.
    scratch: Vec<u64>,
    /// The 32-bit order keys of an enumerated coboundary (AVX2 path).
    order: Vec<u32>,
    /// Whether coboundaries are enumerated with AVX2.
    avx2: bool,
}

impl Reduction {
    /// One pivot slot per edge, nothing claimed yet.
    pub(super) fn empty_slots(&mut self, ends: &[[u32; 2]]) {
        make_room(&mut self.slots, ends.len());
        self.slots.extend(ends.iter().map(|&ends| PivotSlot::empty(ends)));
    }

    /// One pivot slot per edge, each with its apparent partner's middle rank.
    pub(super) fn slots_from_walk(&mut self, ends: &[[u32; 2]], partner: &[u32]) {
        make_room(&mut self.slots, ends.len());
        self.slots.extend(
            ends.iter().zip(partner).map(|(&ends, &apparent)| PivotSlot { apparent, ..PivotSlot::empty(ends) }),
        );
    }

    /// The column that owns pivot `t`, if any.
    fn owner(&self, t: u64) -> Option<Owner> {
        let (hi, mid) = ((t >> 32) as u32, t as u32);
        let slot = self.slots[hi as usize];
        if slot.apparent == mid {
            return Some(Owner::Apparent(hi));
        }
        if slot.stored_mid == mid {
            return Some(Owner::Stored(slot.stored));
        }
        if slot.stored_mid == NONE {
            return None;
        }
        self.pivots.get(&t).map(|&c| Owner::Stored(c))
    }

    /// Records that stored column `c` has pivot `t`.
    fn set_pivot(&mut self, t: u64, c: Column) {
        let (hi, mid) = ((t >> 32) as usize, t as u32);
        let slot = &mut self.slots[hi];
        if slot.stored_mid == NONE {
            slot.stored_mid = mid;
            slot.stored = c;
        } else {
            self.pivots.insert(t, c);
        }
    }

    /// The cohomology reduction of the columns left after clearing (`in_forest`) and
    /// apparent pairs, latest edge first, into `finished`. The working column is a
    /// [`WorkColumn`] of triangle keys, finished with the radix heap past
    /// `heap_switch_len` keys; coboundaries are enumerated with AVX2 if `simd`.
    pub(super) fn run(
        &mut self,
        rows: &Adjacency,
        in_forest: &[bool],
        heap_switch_len: usize,
        simd: bool,
        stats: &mut Stats,
    ) {
        self.pivots.clear();
        self.stored.clear();
        self.cache.clear();
        self.finished.clear();
        let mut work = std::mem::take(&mut self.work);
        let mut scratch = std::mem::take(&mut self.scratch);
        let mut heap = std::mem::take(&mut self.heap);
        self.avx2 = simd;
        let mut order = std::mem::take(&mut self.order);
        for r in (0..in_forest.len() as u32).rev() {
            if in_forest[r as usize] || self.slots[r as usize].apparent != NONE {
                continue;
            }
            let bulk = work.start();
            self.sorted_cofacets(rows, r, bulk, &mut order);
            let mut additions = 0u64;
            let pivot = loop {
                let Some(t) = work.first() else { break None };
                let Some(owner) = self.owner(t) else { break Some(t) };
                if work.len() > heap_switch_len {
                    let bulk = work.finish();
                    break self.reduce_with_heap(
                        rows,
                        bulk,
                        &mut heap,
                        &mut scratch,
                        &mut order,
                        &mut additions,
                        stats,
                    );
                }
                additions += 1;
                let slots = self.slots.as_ptr();
                let added = self.added_column(rows, owner, &mut scratch, &mut order, stats);
                // Start fetching the next pivot's slot while the merge runs. It is found by a
                // short walk over the heads of the column and the added one; the smaller of
                // their second keys, a guess, is right in only a quarter to two thirds of the
                // additions on the benchmark graphs.
                prefetch(slots.wrapping_add((work.next_pivot(added) >> 32) as usize));
                work.add(added);
            };
            let work_keys = work.finish();
            stats.count_column(additions, pivot.is_some());
            if let Some(t) = pivot {
                let start = self.stored.len() as u32;
                grow_advised(&mut self.stored, work_keys.len());
                self.stored.extend_from_slice(work_keys);
                self.set_pivot(t, Column { start, len: work_keys.len() as u32 });
            }
            self.finished.push((r, pivot));
        }
        self.work = work;
        self.scratch = scratch;
        self.heap = heap;
        self.order = order;
    }

    /// The keys of the column that owns a pivot: an apparent edge's coboundary
    /// (enumerated into `scratch` and sorted on its first addition, then cached; `order`
    /// is the enumeration's scratch) or a stored reduced column.
    fn added_column<'s>(
        &'s mut self,
        rows: &Adjacency,
        owner: Owner,
        scratch: &'s mut Vec<u64>,
        order: &mut Vec<u32>,
        stats: &mut Stats,
    ) -> &'s [u64] {
        let added = match owner {
            Owner::Apparent(hi) => {
                stats.apparent_additions += 1;
                let mut c = self.slots[hi as usize].cached;
                if c.len == 0 {
                    scratch.clear();
                    self.sorted_cofacets(rows, hi, scratch, order);
                    let from = self.cache.len();
                    if from + scratch.len() > u32::MAX as usize {
                        // Beyond what a slot can address: not cached.
                        stats.merged_entries += scratch.len() as u64;
                        return &scratch[..];
                    }
                    grow_advised(&mut self.cache, scratch.len());
                    self.cache.extend_from_slice(scratch);
                    c = Column { start: from as u32, len: scratch.len() as u32 };
                    self.slots[hi as usize].cached = c;
                    stats.cached_columns += 1;
                }
                &self.cache[c.start as usize..(c.start + c.len) as usize]
            }
            Owner::Stored(c) => &self.stored[c.start as usize..(c.start + c.len) as usize],
        };
        stats.merged_entries += added.len() as u64;
        added
    }

    /// Finishes the reduction of a long working column (sorted, in `work`, its pivot
    /// owned) with a radix heap: an addition then costs about its own length instead of
    /// the working column's. Leaves the reduced column in `work` and returns its pivot.
    #[expect(clippy::too_many_arguments, reason = "the reduction's buffers, taken out of `self` by its caller")]
    fn reduce_with_heap(
        &mut self,
        rows: &Adjacency,
        work: &mut Vec<u64>,
        heap: &mut RadixHeap,
        scratch: &mut Vec<u64>,
        order: &mut Vec<u32>,
        additions: &mut u64,
        stats: &mut Stats,
    ) -> Option<u64> {
        heap.reset(work[0]);
        for &t in work.iter() {
            heap.push(t);
        }
        loop {
            let Some(t) = heap.pop_odd() else {
                work.clear();
                return None;
            };
            let Some(owner) = self.owner(t) else {
                // The pivot and the rest of the heap, sorted with pairs cancelled, are the
                // reduced column.
                work.clear();
                work.push(t);
                heap.drain_mod2(work);
                return Some(t);
            };
            *additions += 1;
            // The added column starts with t, which cancels the one left by pop_odd.
            let slots = self.slots.as_ptr();
            let added = self.added_column(rows, owner, scratch, order, stats);
            // Often the next pivot: start fetching its slot.
            if let Some(&x) = added.get(1) {
                prefetch(slots.wrapping_add((x >> 32) as usize));
            }
            for &x in &added[1..] {
                heap.push(x);
            }
        }
    }

    /// The keys of the triangles containing edge `r`, sorted, appended to `out` (which
    /// holds none of them); `order` is scratch.
    fn sorted_cofacets(&self, rows: &Adjacency, r: u32, out: &mut Vec<u64>, order: &mut Vec<u32>) {
        let from = out.len();
        #[cfg(target_arch = "x86_64")]
        if self.avx2 && rows.bit_words == 0 {
            let [u, v] = self.slots[r as usize].ends;
            let row = |x: u32| rows.row_start[x as usize] as usize..rows.row_start[x as usize + 1] as usize;
            // SAFETY: `avx2` is set only where the processor has AVX2 and POPCNT.
            unsafe {
                super::avx2::cofacets(r, &rows.neighbour, &rows.arc_rank, row(u), row(v), out, order);
                super::avx2::sort_by_order(&mut out[from..], order);
            }
            return;
        }
        let _ = order;
        self.cofacets(rows, r, out);
        sort_distinct(&mut out[from..], |k| k);
    }

    /// Pushes the keys of the triangles containing edge `r`, from the bit rows or by a
    /// merge of its ends' rows.
    fn cofacets(&self, rows: &Adjacency, r: u32, out: &mut Vec<u64>) {
        let [u, v] = self.slots[r as usize].ends;
        let (u, v) = (u as usize, v as usize);
        let start = &rows.row_start;
        let (su, sv) = (start[u] as usize, start[v] as usize);
        let triangle = |ru: u32, rv: u32| {
            let (hi, mid) = max_mid(r, ru, rv);
            key(hi, mid)
        };
        if rows.bit_words > 0 {
            let (n, words) = (rows.nodes(), rows.bit_words);
            for w in 0..words {
                let mut common = rows.bit_rows[u * words + w] & rows.bit_rows[v * words + w];
                while common != 0 {
                    let x = w * 64 + common.trailing_zeros() as usize;
                    common &= common - 1;
                    out.push(triangle(rows.pair_rank[u * n + x], rows.pair_rank[v * n + x]));
                }
            }
            return;
        }
        let (mut a, ea) = (su, start[u + 1] as usize);
        let (mut b, eb) = (sv, start[v + 1] as usize);
        // Branch-free: a key is written at every step of the merge and kept where the
        // two rows meet.
        let base = out.len();
        out.resize(base + (ea - su).min(eb - sv) + 1, 0);
        let mut len = base;
        while a < ea && b < eb {
            let (x, y) = (rows.neighbour[a], rows.neighbour[b]);
            out[len] = triangle(rows.arc_rank[a], rows.arc_rank[b]);
            len += (x == y) as usize;
            a += (x <= y) as usize;
            b += (y <= x) as usize;
        }
        out.truncate(len);
    }
}

/// The reduction over the ids of the triangles kept by the rank-order pass.
#[derive(Debug, Default)]
pub(super) struct DenseReduction {
    /// The working column: one bit per kept triangle.
    col_bits: Vec<u64>,
    /// One bit per word of `col_bits` that may be nonzero.
    col_touched: Vec<u64>,
    /// The reduced columns' triangle ids, each column sorted, pivot first.
    stored_ids: Vec<u32>,
    /// The ranges of `stored_ids`, by stored column.
    columns: Vec<Column>,
}

impl DenseReduction {
    /// The cohomology reduction of graphs whose coboundaries the rank-order pass wrote
    /// out (`cob`): the same columns in the same order, the same additions, as
    /// [`Reduction::run`], but over the kept triangles' ids, into `finished`. Pivots are
    /// owned through `cob.owner`, an array by id.
    pub(super) fn run(
        &mut self,
        in_forest: &[bool],
        slots: &[PivotSlot],
        cob: &mut Coboundaries,
        finished: &mut Vec<(u32, Option<u64>)>,
        stats: &mut Stats,
    ) {
        finished.clear();
        self.columns.clear();
        let k = cob.tri_key.len();
        // The working column: a bit per id, and a bit per word of those that may be
        // nonzero (set when the word is flipped, cleared when it is found zero), so that
        // the scans skip the words no key has touched.
        let (mut bits, mut touched, mut r_ids) = (
            std::mem::take(&mut self.col_bits),
            std::mem::take(&mut self.col_touched),
            std::mem::take(&mut self.stored_ids),
        );
        bits.clear();
        bits.resize(k.div_ceil(64), 0);
        touched.clear();
        touched.resize(k.div_ceil(64 * 64), 0);
        r_ids.clear();
        let Coboundaries { ids: cob_ids, start: cob_start, end: cob_fill, tri_owner, tri_key, .. } = cob;
        let dense_cols = &mut self.columns;
        let list = |e: usize| &cob_ids[cob_start[e] as usize..cob_fill[e] as usize];
        let flip = |bits: &mut [u64], touched: &mut [u64], ids: &[u32]| {
            for &id in ids {
                bits[id as usize / 64] ^= 1 << (id % 64);
                touched[id as usize / 4096] |= 1 << (id / 64 % 64);
            }
        };
        for r in (0..in_forest.len()).rev() {
            if in_forest[r] || slots[r].apparent != NONE {
                continue;
            }
            let keys = list(r);
            let mut additions = 0u64;
            let mut pivot = None;
            if let Some(&first) = keys.first() {
                flip(&mut bits, &mut touched, keys);
                // Every bit set lies in a touched word at or after word `from`.
                let mut from = first as usize / 64;
                'column: loop {
                    // The lowest bit set: the first touched word found nonzero.
                    let mut s = from / 64;
                    let mut mask = u64::MAX << (from % 64);
                    let p = loop {
                        let Some(&t) = touched.get(s) else { break 'column };
                        let mut x = t & mask;
                        while x != 0 {
                            let w = s * 64 + x.trailing_zeros() as usize;
                            if bits[w] != 0 {
                                from = w;
                                break;
                            }
                            touched[s] &= !(1 << (w % 64));
                            x &= x - 1;
                        }
                        if x != 0 {
                            break from * 64 + bits[from].trailing_zeros() as usize;
                        }
                        (s, mask) = (s + 1, u64::MAX);
                    };
                    let owner = tri_owner[p];
                    if owner == NONE {
                        pivot = Some(p);
                        break;
                    }
                    additions += 1;
                    let added = if owner & STORED == 0 {
                        stats.apparent_additions += 1;
                        list(owner as usize)
                    } else {
                        let c = dense_cols[(owner & !STORED) as usize];
                        &r_ids[c.start as usize..(c.start + c.len) as usize]
                    };
                    stats.merged_entries += added.len() as u64;
                    flip(&mut bits, &mut touched, added);
                }
                if let Some(p) = pivot {
                    // The reduced column, read off (and cleared from) the touched words.
                    let start = r_ids.len() as u32;
                    for s in from / 64..touched.len() {
                        let mut t = std::mem::take(&mut touched[s]);
                        while t != 0 {
                            let w = s * 64 + t.trailing_zeros() as usize;
                            t &= t - 1;
                            let mut x = std::mem::take(&mut bits[w]);
                            while x != 0 {
                                r_ids.push((w * 64) as u32 + x.trailing_zeros());
                                x &= x - 1;
                            }
                        }
                    }
                    tri_owner[p] = STORED | dense_cols.len() as u32;
                    dense_cols.push(Column { start, len: r_ids.len() as u32 - start });
                }
            }
            stats.count_column(additions, pivot.is_some());
            finished.push((r as u32, pivot.map(|p| tri_key[p])));
        }
        (self.col_bits, self.col_touched, self.stored_ids) = (bits, touched, r_ids);
    }
}

/// The H1 bars of the reduced columns in `finished` (latest edge first, as reduced),
/// appended in rank order.
pub(super) fn h1_bars(finished: &[(u32, Option<u64>)], edges: &RankedEdges, d: &mut Diagram, opt: &PersistenceOptions) {
    let first_h1 = d.bars.len();
    // Each bar reads the weights, ids and ends of its pivot's edges, at random, so
    // these are fetched a few columns ahead.
    for (k, &(r, pivot)) in finished.iter().enumerate() {
        if let Some(&(_, Some(t))) = finished.get(k + 8) {
            let (hi, mid) = ((t >> 32) as usize, t as u32 as usize);
            prefetch(edges.weight.as_ptr().wrapping_add(hi));
            prefetch(edges.id.as_ptr().wrapping_add(hi));
            prefetch(edges.ends.as_ptr().wrapping_add(hi));
            prefetch(edges.ends.as_ptr().wrapping_add(mid));
        }
        let e = edges.id[r as usize];
        let birth = edges.weight[r as usize];
        match pivot {
            None => {
                d.stats.essential_h1 += 1;
                d.bars.push(Bar {
                    dim: 1,
                    birth,
                    death: 0.0,
                    essential: true,
                    creator: Simplex::Edge(e),
                    destroyer: None,
                    birth_edge: Some(e),
                    death_edge: None,
                });
            }
            Some(t) => {
                let hi = (t >> 32) as usize;
                let death = edges.weight[hi];
                if birth > death || opt.keep_zero_length {
                    d.bars.push(Bar {
                        dim: 1,
                        birth,
                        death,
                        essential: false,
                        creator: Simplex::Edge(e),
                        destroyer: Some(edges.triangle(t)),
                        birth_edge: Some(e),
                        death_edge: Some(edges.id[hi]),
                    });
                }
            }
        }
    }
    d.bars[first_h1..].reverse();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::generate::{WeightKind, random_geometric_graph};
    use crate::test_support::avx2_or_allowed_skip;

    #[test]
    fn the_avx2_enumeration_gives_the_scalar_coboundaries() {
        if !avx2_or_allowed_skip("the_avx2_enumeration_gives_the_scalar_coboundaries") {
            return;
        }
        // Mean degree 28, the benchmarks' (coboundaries of some 16 keys), and 90, whose
        // rows of about 90 neighbours and coboundaries beyond 64 keys take the long sort.
        for (n, degree, seed) in [(3000, 28.0, 5), (1500, 90.0, 6)] {
            let g = random_geometric_graph(n, degree, WeightKind::Uniform, seed);
            let mut ws = crate::persistence::Workspace::new();
            ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
            assert_eq!(ws.rows.bit_words, 0);
            let (mut scalar, mut simd, mut order) = (Vec::new(), Vec::new(), Vec::new());
            let mut longest = 0;
            let (reduction, rows) = (&mut ws.reduction, &ws.rows);
            for r in 0..ws.edges.len() as u32 {
                reduction.avx2 = false;
                scalar.clear();
                reduction.sorted_cofacets(rows, r, &mut scalar, &mut order);
                reduction.avx2 = true;
                // Appended after what the buffer holds already.
                simd.clear();
                simd.push(7);
                reduction.sorted_cofacets(rows, r, &mut simd, &mut order);
                assert_eq!(simd[0], 7);
                assert_eq!(&simd[1..], &scalar[..], "edge of rank {r}, n = {n}");
                longest = longest.max(scalar.len());
            }
            assert!(longest > if degree > 50.0 { 64 } else { 8 }, "longest coboundary {longest}");
        }
    }
}
