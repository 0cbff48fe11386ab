//! Step 4 of small and mid-sized graphs: the rank-order pass, which finds the apparent
//! pairs, leaves the positive triangles out of the columns and writes the coboundaries
//! out.
//!
//! The *lower triangles* of edge h = {p, q} are those whose latest edge it is: the common
//! neighbours x of p and q in the graph of the edges before h. The one of smallest middle
//! rank is h's apparent partner. Another, {p, q, x_j}, is the latest facet of the
//! tetrahedron {p, q, x_i, x_j} whose three other facets come before it whenever an
//! earlier apex x_i is joined to x_j by an edge before h; its boundary then bounds
//! already, so it is *positive* (it creates a 2-cycle and kills no H1 class) and is never
//! a pivot. A reduction only ever looks at a column's smallest key, and a key that is
//! nobody's pivot is never that key while the column is being reduced, so leaving the
//! positive rows out of every column changes no pairing (the reduction does the same
//! additions) and makes the columns three to five times shorter on the benchmark graphs.
//!
//! Every other lower triangle is numbered and its id appended to the coboundary lists of
//! its three edges outside the forest (the only columns the reduction builds or adds).
//! The steps come in rank order and h's own triangles in filtration order, so the ids
//! follow the filtration; an earlier edge gets at most one id per step (the apex is fixed
//! by that edge and h), so every list comes out sorted, and the reduction reads its
//! columns instead of enumerating and sorting them.
//!
//! Graphs with bit rows take a stronger form of the test ([`RankPass::run_bits`]), the
//! others mark and scan rank-ordered row prefixes ([`RankPass::run_rows`]). The pass costs
//! more than the walk of `apparent`, and more so as its bit rows outgrow the caches; the
//! shorter, ready-made columns repay it where many columns need reducing, hence the
//! thresholds below.

use super::adjacency::Adjacency;
use super::column::{key, sort_distinct};
use super::memory::prefetch;
use super::reduce::{PivotSlot, STORED};
use super::{NONE, Stats};

/// Graphs with at most this many nodes take the rank-order pass (a bit row per node for
/// the edges seen so far: 2 MiB at this size) if they have at most
/// [`PRUNE_ALWAYS_MAX_NODES`] nodes or if a sample of their edges shows at least
/// [`PRUNE_SHARE_MIN`] of those outside the forest needing a column; the others get the
/// walk. With uniform weights (14 to 18 % of the sampled edges need a column) the pass
/// wins up to about this size; with smooth weights (1 to 5 %) the walk does better from
/// about 1,000 nodes.
pub(super) const PRUNE_MAX_NODES: usize = 4096;

/// Graphs up to this size take the rank-order pass whatever their columns: there the walk
/// was no faster even with smooth weights.
pub(super) const PRUNE_ALWAYS_MAX_NODES: usize = 512;

/// The share of columns from which a mid-sized graph takes the rank-order pass: between
/// the benchmark kinds' (2.4 % of the edges with smooth weights, 16.7 % with uniform, at
/// N = 1,000).
pub(super) const PRUNE_SHARE_MIN: f64 = 0.08;

/// The coboundaries written out by the pass, for the reduction over triangle ids.
#[derive(Debug, Default)]
pub(super) struct Coboundaries {
    /// Whether the pass wrote them for the current graph.
    pub(super) written: bool,
    /// The lists, one per edge outside the forest: the ids of the kept triangles that
    /// contain it, sorted (each with room for more).
    pub(super) ids: Vec<u32>,
    /// Where the list of each rank starts in `ids`, and the total room last.
    pub(super) start: Vec<u32>,
    /// Where the list of each rank ends.
    pub(super) end: Vec<u32>,
    /// The key of each kept triangle, by id (ids in filtration order).
    pub(super) tri_key: Vec<u64>,
    /// Who owns each kept triangle as a pivot: [`NONE`], an apparent edge's rank, or
    /// `STORED | column`.
    pub(super) tri_owner: Vec<u32>,
}

/// What the pass reads (the rows, the forest) and writes (the apparent partners in the
/// pivot slots, the coboundaries, the counts) besides its scratch.
struct PassData<'a> {
    /// The adjacency rows, in rank order and as bit rows.
    rows: &'a Adjacency,
    /// Whether the edge of each rank is a forest edge (no list of its own).
    in_forest: &'a [bool],
    /// The pivot slots, whose apparent partners the pass sets.
    slots: &'a mut [PivotSlot],
    /// The coboundary lists and the kept triangles, written by the pass.
    cob: &'a mut Coboundaries,
    /// The counts of apparent pairs and triangles.
    stats: &'a mut Stats,
}

/// The pass's scratch.
#[derive(Debug, Default)]
pub(super) struct RankPass {
    /// A bit row per vertex of the edges before the current one.
    earlier: Vec<u64>,
    /// Per vertex x: the rank of the edge whose step marked x last, and the rank of the
    /// arc p → x that marked it.
    seen: Vec<[u32; 2]>,
    /// Per vertex: how many of its arcs, in rank order, come before the current edge.
    prefix_len: Vec<u32>,
    /// The current edge's lower triangles: middle rank, the other edge's rank, apex.
    lower: Vec<(u32, u32, u32)>,
    /// The bit-row pass's kept lower triangles of the current edge, one per component of
    /// its apices, as `mid << 32 | other << 8 | apex`.
    kept: Vec<u64>,
}

impl RankPass {
    /// The pass over every edge of `rows` in rank order: sets `slots[h].apparent`, counts
    /// the apparent pairs and the triangles in `stats`, and writes `cob`.
    pub(super) fn run(
        &mut self,
        rows: &Adjacency,
        in_forest: &[bool],
        slots: &mut [PivotSlot],
        cob: &mut Coboundaries,
        stats: &mut Stats,
    ) {
        let n = rows.nodes();
        let m = rows.ends.len();
        let words = n.div_ceil(64);
        self.earlier.clear();
        self.earlier.resize(n * words, 0);
        cob.written = true;
        debug_assert!(m < STORED as usize, "an edge rank must not carry the stored-column flag");
        cob.tri_key.clear();
        cob.tri_owner.clear();
        let io = PassData { rows, in_forest, slots, cob, stats };
        match rows.bit_words {
            0 => self.run_rows(io),
            1 => self.run_bits::<1>(io),
            2 => self.run_bits::<2>(io),
            3 => self.run_bits::<3>(io),
            _ => self.run_bits::<4>(io),
        }
    }

    /// The pass of graphs without bit rows. The lower triangles of h = {p, q} are found by
    /// marking the prefix of p's row in rank order and scanning the prefix of q's; a bit
    /// row per node holds the edges before h. Most apices are joined to the partner's,
    /// the earliest, which its bit row tells at once; only the others are tested against
    /// every earlier apex, and only the triangles kept are sorted.
    fn run_rows(&mut self, io: PassData<'_>) {
        let PassData { rows, in_forest, slots, cob, stats } = io;
        let n = rows.nodes();
        let m = rows.ends.len();
        let words = n.div_ceil(64);
        self.seen.clear();
        self.seen.resize(n, [NONE; 2]);
        let mut low = std::mem::take(&mut self.lower);
        low.clear();
        low.resize(rows.max_degree, (0, 0, 0));
        let mut prefix_len = std::mem::take(&mut self.prefix_len);
        prefix_len.clear();
        prefix_len.resize(n, 0);
        // The rows in rank order, each arc as `neighbour << 32 | rank`.
        let (by_rank, start, lends) = (&rows.by_rank, &rows.row_start, &rows.ends);
        let Coboundaries { ids: cob, start: cob_start, end: cob_fill, tri_key, tri_owner, .. } = cob;
        // Room for each list: an edge has fewer common neighbours than either end has
        // neighbours.
        let degree = |v: u32| start[v as usize + 1] - start[v as usize];
        lay_out_lists(lends, in_forest, |p, q| degree(p).min(degree(q)) - 1, cob, cob_start, cob_fill);
        // Every kept triangle goes to its latest edge's list, so the lists' room bounds
        // their number.
        tri_key.reserve(cob.len());
        tri_owner.reserve(cob.len());
        // Slices, not the vectors: writes through a `&mut Vec` made every access reload
        // the buffer's address.
        let (seen, row_bits, cob, cob_fill) =
            (&mut self.seen[..], &mut self.earlier[..], &mut cob[..], &mut cob_fill[..]);
        let forest = in_forest;
        let mut triangles = 0u64;
        for h in 0..m {
            let [p, q] = lends[h];
            let (p, q) = (p as usize, q as usize);
            let h32 = h as u32;
            // The rows of the edge three steps ahead, which lie at random: the first two
            // lines of both rank-ordered rows and the words of the bit rows set at the end
            // of its step.
            if let Some(&[p2, q2]) = lends.get(h + 3) {
                let (a, b) = (start[p2 as usize] as usize, start[q2 as usize] as usize);
                prefetch(row_bits.as_ptr().wrapping_add(p2 as usize * words + q2 as usize / 64));
                prefetch(row_bits.as_ptr().wrapping_add(q2 as usize * words + p2 as usize / 64));
                prefetch(by_rank.as_ptr().wrapping_add(a));
                prefetch(by_rank.as_ptr().wrapping_add(b));
                prefetch(by_rank.as_ptr().wrapping_add(a + 8));
                prefetch(by_rank.as_ptr().wrapping_add(b + 8));
            }
            if !forest[h] {
                // The prefix of p's row before h (its first `prefix_len[p]` arcs in rank
                // order), marked with the rank of each arc; then the prefix of q's row:
                // the neighbours marked are the lower apices (written every step, kept
                // when marked: no branch to mispredict). Counted loops over slices, with
                // no search for the arc p → q.
                let (sp, sq) = (start[p] as usize, start[q] as usize);
                for &arc in &by_rank[sp..sp + prefix_len[p] as usize] {
                    seen[(arc >> 32) as usize] = [h32, arc as u32];
                }
                let prefix_q = &by_rank[sq..sq + prefix_len[q] as usize];
                let low = &mut low[..prefix_q.len()];
                // The earliest lower triangle, h's apparent partner, is tracked in the
                // same loop (a loop of its own cost a mispredicted exit per edge).
                let (mut len, mut first, mut first_mid) = (0, 0, NONE);
                for &arc in prefix_q {
                    let (rank, x) = (arc as u32, (arc >> 32) as u32);
                    let [stamp, rank_p] = seen[x as usize];
                    let mid = rank.max(rank_p);
                    low[len] = (mid, rank.min(rank_p), x);
                    let earlier = stamp == h32 && mid < first_mid;
                    first = std::hint::select_unpredictable(earlier, len, first);
                    first_mid = std::hint::select_unpredictable(earlier, mid, first_mid);
                    len += (stamp == h32) as usize;
                }
                triangles += len as u64;
                if len > 0 {
                    let low = &mut low[..len];
                    // The partner to the front.
                    low.swap(0, first);
                    slots[h].apparent = low[0].0;
                    stats.apparent_pairs += 1;
                    // Kept: the partner and the triangles whose apex is joined to no
                    // earlier apex. Most apices are joined to the partner's (the earliest
                    // of all), which one bit row tells; only the others are tested against
                    // every apex before them. No sort but of the kept ones.
                    let x0 = low[0].2 as usize;
                    let row0 = &row_bits[x0 * words..(x0 + 1) * words];
                    let mut kept = 1;
                    for j in 1..len {
                        let (mid, _, xj) = low[j];
                        if row0[xj as usize / 64] >> (xj % 64) & 1 == 1 {
                            continue;
                        }
                        let row = &row_bits[xj as usize * words..(xj as usize + 1) * words];
                        let positive =
                            low[1..].iter().any(|&(m, _, xi)| m < mid && row[xi as usize / 64] >> (xi % 64) & 1 == 1);
                        if !positive {
                            low.swap(kept, j);
                            kept += 1;
                        }
                    }
                    let kept = &mut low[..kept];
                    kept[1..].sort_unstable_by_key(|t| t.0);
                    // The partner, owned by h, and the others get the next ids: h's
                    // triangles in filtration order, after those of every earlier edge.
                    for (j, &(mid, other, _)) in kept.iter().enumerate() {
                        let id = tri_key.len() as u32;
                        tri_key.push(key(h32, mid));
                        tri_owner.push(if j == 0 { h32 } else { NONE });
                        for e in [h, mid as usize, other as usize] {
                            if !forest[e] {
                                cob[cob_fill[e] as usize] = id;
                                cob_fill[e] += 1;
                            }
                        }
                    }
                }
            }
            row_bits[p * words + q / 64] |= 1 << (q % 64);
            row_bits[q * words + p / 64] |= 1 << (p % 64);
            prefix_len[p] += 1;
            prefix_len[q] += 1;
        }
        self.lower = low;
        self.prefix_len = prefix_len;
        stats.triangles = Some(triangles);
    }

    /// The pass of bit-row graphs, rows of `W` words.
    ///
    /// The apices of the lower triangles of h = {p, q} are one AND of the bit rows of the
    /// edges before h; call G_h the graph of those edges on these apices. If apices x and
    /// y are joined in G_h, the tetrahedron {p, q, x, y} has three facets before h, so
    /// ∂{p,q,x} and ∂{p,q,y} differ by the boundary of earlier triangles; along a path of
    /// G_h these differences add up, so only the earliest lower triangle of each component
    /// of G_h can kill an H1 class and every other one is positive (a stronger test than
    /// one tetrahedron with an earlier apex, which [`RankPass::run_rows`] uses). Each
    /// component is flooded from its first apex in label order, a word-wise OR of the
    /// members' bit rows per step, and keeps its member of smallest key; only these few
    /// kept keys are sorted, the earliest being h's apparent partner. A list's length is
    /// the number of common neighbours of the edge's ends, one AND and popcount of their
    /// bit rows.
    fn run_bits<const W: usize>(&mut self, io: PassData<'_>) {
        let PassData { rows, in_forest, slots, cob, stats } = io;
        let n = rows.nodes();
        let m = rows.ends.len();
        debug_assert_eq!(rows.bit_words, W);
        let mut kept = std::mem::take(&mut self.kept);
        let (row_bits, bits, lends, forest, rank_at) =
            (&mut self.earlier, &rows.bit_rows, &rows.ends, in_forest, &rows.pair_rank);
        let Coboundaries { ids: cob, start: cob_start, end: cob_fill, tri_key, tri_owner, .. } = cob;
        let common = |p: u32, q: u32| {
            let (rp, rq) = (words_at::<W>(bits, p as usize), words_at::<W>(bits, q as usize));
            (0..W).map(|w| (rp[w] & rq[w]).count_ones()).sum::<u32>()
        };
        lay_out_lists(lends, forest, common, cob, cob_start, cob_fill);
        tri_key.reserve(cob.len());
        tri_owner.reserve(cob.len());
        let mut triangles = 0u64;
        for h in 0..m {
            let [p, q] = lends[h];
            let (p, q) = (p as usize, q as usize);
            if !forest[h] {
                kept.clear();
                let (rp, rq) = (words_at::<W>(row_bits, p), words_at::<W>(row_bits, q));
                // The apices not yet in a flooded component.
                let mut rest = [0u64; W];
                for w in 0..W {
                    rest[w] = rp[w] & rq[w];
                    triangles += rest[w].count_ones() as u64;
                }
                let mut w0 = 0;
                loop {
                    while w0 < W && rest[w0] == 0 {
                        w0 += 1;
                    }
                    if w0 == W {
                        break;
                    }
                    let mut frontier = [0u64; W];
                    frontier[w0] = rest[w0] & rest[w0].wrapping_neg();
                    let mut component = frontier;
                    loop {
                        let mut grown = [0u64; W];
                        for w in 0..W {
                            let mut f = frontier[w];
                            while f != 0 {
                                let ry = words_at::<W>(row_bits, w * 64 + f.trailing_zeros() as usize);
                                f &= f - 1;
                                for v in 0..W {
                                    grown[v] |= ry[v];
                                }
                            }
                        }
                        let mut any = 0;
                        for w in 0..W {
                            grown[w] &= rest[w] & !component[w];
                            component[w] |= grown[w];
                            any |= grown[w];
                        }
                        if any == 0 {
                            break;
                        }
                        frontier = grown;
                    }
                    // The component's earliest triangle: middle rank, the other edge's
                    // rank and the apex, in one key.
                    let mut first = u64::MAX;
                    for w in 0..W {
                        rest[w] &= !component[w];
                        let mut c = component[w];
                        while c != 0 {
                            let x = w * 64 + c.trailing_zeros() as usize;
                            c &= c - 1;
                            let (a, b) = (rank_at[p * n + x], rank_at[q * n + x]);
                            first = first.min((a.max(b) as u64) << 32 | (a.min(b) as u64) << 8 | x as u64);
                        }
                    }
                    kept.push(first);
                }
                if !kept.is_empty() {
                    sort_distinct(&mut kept, |k| k);
                    slots[h].apparent = (kept[0] >> 32) as u32;
                    stats.apparent_pairs += 1;
                }
                // Ids in filtration order, as in `run_rows`; the partner owned by h.
                for (j, &t) in kept.iter().enumerate() {
                    let (mid, other) = ((t >> 32) as usize, (t as u32 >> 8) as usize);
                    let id = tri_key.len() as u32;
                    tri_key.push(key(h as u32, mid as u32));
                    tri_owner.push(if j == 0 { h as u32 } else { NONE });
                    for e in [h, mid, other] {
                        if !forest[e] {
                            cob[cob_fill[e] as usize] = id;
                            cob_fill[e] += 1;
                        }
                    }
                }
            }
            row_bits[p * W + q / 64] |= 1 << (q % 64);
            row_bits[q * W + p / 64] |= 1 << (p % 64);
        }
        self.kept = kept;
        stats.triangles = Some(triangles);
    }
}

/// Lays out one coboundary list per edge outside the forest, with room for `room(p, q)`
/// keys for the edge {p, q}: `starts` gets the offsets (and the total last), `fill` each
/// list's end (all empty), and `cob` grows to hold them (every key is written before it
/// is read, so it is never cleared).
#[inline(always)]
fn lay_out_lists(
    lends: &[[u32; 2]],
    forest: &[bool],
    room: impl Fn(u32, u32) -> u32,
    cob: &mut Vec<u32>,
    starts: &mut Vec<u32>,
    fill: &mut Vec<u32>,
) {
    starts.clear();
    let mut total = 0u32;
    for (&[p, q], &cleared) in lends.iter().zip(forest) {
        starts.push(total);
        if !cleared {
            total += room(p, q);
        }
    }
    starts.push(total);
    if cob.len() < total as usize {
        cob.resize(total as usize, 0);
    }
    fill.clear();
    fill.extend_from_slice(&starts[..lends.len()]);
}

/// Bit row `x` of rows of `W` words each, copied.
#[inline(always)]
fn words_at<const W: usize>(rows: &[u64], x: usize) -> [u64; W] {
    rows[x * W..(x + 1) * W].try_into().expect("a row of W words")
}
