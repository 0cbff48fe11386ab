//! Persistent homology mod 2, dimensions 0 and 1, of the flag complex of a weighted graph
//! in the superlevel filtration.
//!
//! # The filtration, as a total order
//!
//! Every vertex is present from p = 1; edge e enters at p = w_e ∈ [0, 1]; a triangle enters
//! at the smallest weight of its three edges. Ties are broken so that the filtration is a
//! fixed total order of simplices, and therefore the pairing of simplices (not only the
//! diagram) is unique:
//!
//! 1. the vertices, by id;
//! 2. the edges by weight, largest first, equal weights by edge id (the row in the input);
//!    call an edge's position in this order its *rank*;
//! 3. triangle {a, b, c} right after its latest edge, and triangles with the same latest
//!    edge by the rank of their second-latest edge (two edges fix a triangle, so the pair
//!    (r_max, r_mid) is both the triangle's identity and its sort key).
//!
//! # The route (steps named as in Ripser, Bauer 2021)
//!
//! 1. Sort the edges (step 2 above; a stable radix sort on the weight in 32-bit fixed
//!    point, on its top 24 bits for 65,536 to 524,287 edges, then each run of keys equal
//!    on the sorted bits by the whole weight, so ties keep id order).
//! 2. H0 by Kruskal: a union-find over the edges in rank order (on input ids), up to the
//!    edge that completes a spanning tree; an edge joining two components kills the
//!    younger one (the component whose oldest vertex has the larger id: the elder rule,
//!    exactly what the standard reduction pairs). These forest edges are *cleared*: their
//!    coboundary columns are zero in dimension 1 and are never built. Graphs of at least
//!    4,096 nodes then get internal vertex labels in depth-first preorder of this forest,
//!    so that the rows merged together lie close in memory (pairings depend only on edge
//!    ranks; every bar names input ids). Build the adjacency rows, sorted by neighbour,
//!    without a sort: the arcs scattered by source in rank order, then each row's arcs
//!    reversed into their targets' rows, which receive their neighbours in increasing
//!    order; duplicates show up as equal neighbours in a row.
//! 3. Every edge with a *lower triangle* (one whose latest edge it is) forms an *apparent
//!    pair* with the earliest of them (zero length: both enter at that edge's weight),
//!    its first cofacet and a triangle whose latest facet it is. For edge {p, q} of rank
//!    r that is the common neighbour x, both of whose arcs come before r, with the
//!    smallest max(rank px, rank qx): with q's arcs marked by rank, p's row is walked in
//!    rank order until the ranks pass r or the best maximum found, a few steps per edge;
//!    no triangle is listed. One pass, no reduction; its first eight steps have no
//!    branch on the data.
//!
//!    Graphs of at most 512 nodes, and those of at most 4,096 whose sampled edges show
//!    many columns to reduce (uniform weights on the benchmark graphs), take another pass
//!    instead, over the edges in rank
//!    order, which also finds *positive triangles*: the lower triangles of edge h (those
//!    whose latest edge it is, the first of them h's apparent partner) are the common
//!    neighbours of its ends in the graph of the earlier edges, and the j-th of them is
//!    the latest facet of a tetrahedron whose other facets are all earlier whenever its
//!    apex is joined by an earlier edge to an earlier one's (in graphs of at most 256
//!    nodes, more generally, whenever a path of earlier edges through the apices leads
//!    from its apex to an earlier one's). Such a triangle's boundary already bounds, so
//!    it kills no H1 class and is never a pivot: its row is left out of every column (a
//!    reduction only looks at a column's smallest key, which a triangle that never
//!    becomes a pivot never is), which changes no pairing and makes the columns three to
//!    five times shorter on the benchmark graphs. The same pass writes out the
//!    coboundary of every edge outside the forest, already sorted (each kept triangle is
//!    appended to its three edges' lists at its latest edge's step), so the reduction of
//!    these graphs enumerates and sorts no column.
//! 4. The other edges' coboundary columns are reduced in cohomology (Ripser's
//!    anti-transposed reduction), from the latest edge to the earliest. A column whose
//!    first cofacet is nobody's pivot is an *emergent pair* and needs no addition.
//!    Otherwise the working column is two sorted vectors of triangle keys, the bulk and
//!    the sum of the recent additions, and an addition is one merge into the recent ones
//!    that drops the keys present twice (galloping through the longer column when one is
//!    at least 8 times the other), the recent ones merged into the bulk once they are a
//!    quarter of its length; a working column longer than 4,096 keys is finished with a
//!    radix heap instead (an addition then costs the added column's length, not the
//!    working column's). In graphs without written-out coboundaries an apparent edge's
//!    coboundary is enumerated from the adjacency rows (a branch-free merge of its ends'
//!    rows, or on x86-64 processors with AVX2, detected at run time, an intersection of
//!    eight neighbours with eight per step) the first time it is added, then cached,
//!    sorted; the reduced columns of the other pivots (a few per cent of the edges) are
//!    kept, sorted, so adding one is a copy rather than a re-enumeration of a whole
//!    reduction-matrix column.
//!
//! The workspace keeps its buffers from one graph to the next. On Linux those of 4 MiB or
//! more are allocated afresh when they have to grow and advised to use transparent huge
//! pages before they are touched, since every step above reads or writes them at random.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};
use std::mem::MaybeUninit;

use crate::error::{Error, Result};

#[cfg(target_arch = "x86_64")]
mod avx2;

/// Entries past the last adjacency row (rows by neighbour and by rank), so that the AVX2
/// enumeration can load eight lanes from anywhere in a row (it asserts that the rows have
/// them) and the walk for the apparent pairs take its first steps past a row's end.
const ROW_PAD: usize = 8;

/// Buffers from this size on are advised to use transparent huge pages.
const HUGE_PAGE_MIN_BYTES: usize = 4 << 20;

/// "No value" in the per-rank arrays.
const NONE: u32 = u32::MAX;

/// The flag of a stored column's index in [`Workspace::reduce_h1_dense`]'s pivot owners
/// (the others are edge ranks, below 2^31 in the graphs of the rank-order pass).
const STORED: u32 = 1 << 31;

/// A working column longer than this is finished with a radix heap rather than by merges
/// (a merge costs the working column's length, a heap addition about the added column's,
/// but pushes every key and sorts what is left at the end). Set by timing the benchmark
/// graphs, the builds alternated (phase minima of the reduction): with galloping merges
/// 4,096 beats 256, the switch before, wherever columns grow long (N = 120 uniform 0.257
/// -> 0.227 and 0.247 -> 0.243 ms, N = 1,000 uniform 3.42 -> 2.47 and 3.32 -> 2.49, N =
/// 20,000 uniform 298 -> 238 and 322 -> 247, N = 100,000 uniform 1,750 -> 1,379 and
/// 1,683 -> 1,310, smooth 238 -> 226 and 221 -> 207) and is alike elsewhere (N = 120
/// smooth 0.038 -> 0.036 and 0.036 -> 0.038); at N = 20,000 uniform 2,048 (252, 271 ms),
/// 16,384 (250, 279) and merges only (251, 261) were slower than 4,096.
const HEAP_SWITCH_LEN: usize = 4096;

/// Below this many edges the edge sort makes two passes of 12-bit digits on the top 24
/// bits of its coarse key instead of three of 11 bits on all 32; the runs of equal top
/// bits left to the final sort stay short (6,394 of 279,899 edges in runs at N = 20,000
/// smooth, a temporary counter).
/// At N = 20,000 (280,000 edges), builds alternated four times: load 11.02 -> 10.73 ms
/// smooth, 11.07 -> 10.92 uniform.
const SORT_TOP_MAX: usize = 1 << 19;

/// Below this many edges each edge is written to its rank as it is checked (the ranks'
/// inverse is in cache) instead of being packed and then gathered into rank order. At N =
/// 1,000, builds alternated three times: load 0.364 -> 0.349 ms; at N = 100,000 (1.4
/// million edges) the scatter was slower (load 85.4 -> 109.9 ms, twice).
const SCATTER_MAX_EDGES: usize = 1 << 18;

/// The recent additions of a working column are merged into its bulk once they are more
/// than this fraction of it (see [`WorkColumn`]). Chosen by timing the reduction with the
/// list and without, in one process: 2 and 4 did best (N = 20,000 uniform 250 -> 225 and
/// 255 -> 225 ms), 8 and 16 less well (255 -> 235, 255 -> 247).
const RECENT_RATIO: usize = 4;

/// Steps of [`Workspace::apparent_pairs`]'s walk taken without a branch: where the
/// walks' lengths spread from 0 to about 15 (mean 6.0 at N = 20,000 smooth, 5.5 uniform),
/// 8 did best (builds alternated four times, N = 20,000 pass: smooth 9.26 ms without,
/// 9.05 with 6, 8.96 with 8, 9.30 with 12; uniform 9.13, 9.06, 8.54, 9.09). With AVX2
/// every step is in such a block, the eight taken in one vector step
/// (`avx2::apparent_walk`).
const WALK_STEPS: usize = 8;
const _: () = assert!(WALK_STEPS <= ROW_PAD);

/// A merge of a column at least this many times longer than the other finds the short
/// one's keys by galloping and copies the long one's runs between them.
const GALLOP_RATIO: usize = 8;

/// Graphs with at most this many nodes also get their adjacency as bit rows and a dense
/// node-pair table of each arc's rank (n² entries, 256 KiB at this
/// size), so that common neighbours are found by a word-wise AND instead of a merge of
/// two rows. Also the most a tuning may set: rows of at most four words, which
/// [`Workspace::rank_pass_bits`] takes as fixed-size arrays. (Popcount positions instead
/// of the table, with bit rows up to 1,024 nodes, were slower at N = 120 and at N =
/// 1,000: rank-order pass 2.0 -> 3.3 ms.)
const BITSET_MAX_NODES: usize = 256;

/// Graphs with at most this many nodes get [`Workspace::rank_pass`] (a bit row per node
/// for the edges seen so far: 2 MiB at this size), columns without their provably
/// positive triangles, and their coboundaries written out by the pass, if they have at
/// most [`PRUNE_ALWAYS_MAX_NODES`] nodes or if [`Workspace::column_share`] finds that at
/// least [`PRUNE_SHARE_MIN`] of the edges outside the forest will need a column; the
/// others get the walk of [`Workspace::apparent_pairs`] and columns enumerated from the
/// rows. The pass costs more than the walk, and more so as the bit rows outgrow the
/// caches; the shorter, ready-made columns repay it where many columns need reducing,
/// as with uniform weights (1 to 5 % of the sampled edges need a column with smooth
/// weights at N = 300 to 8,000, 14 to 18 % with uniform). Totals, minima, both builds
/// alternated three times: uniform N = 2,000 15.79 -> 12.19 ms, N = 4,000 30.13 ->
/// 29.51; at N = 8,000 the two paths were alike (61.6 and 61.9 ms), at 20,000 the pass
/// was slower (171.6 -> 208.5). With smooth weights the walk did better from about
/// 1,000 nodes: N = 1,000 1.875 -> 1.801 ms (six times), while uniform weights there
/// paid 4.354 -> 4.373 for the sampling.
const PRUNE_MAX_NODES: usize = 4096;

/// Graphs up to this size take the rank-order pass whatever their columns: with smooth
/// weights the walk was no faster at N = 300 (totals 0.546 -> 0.569 ms) and 500 (0.945
/// -> 0.955; minima, builds alternated twice), and much slower at 120 (0.188 -> 0.323),
/// where the bit-row pass runs.
const PRUNE_ALWAYS_MAX_NODES: usize = 512;

/// The share of columns from which a mid-sized graph takes the rank-order pass: between
/// the benchmark kinds' (at N = 1,000, 8 of 242 sampled edges with smooth weights, 42 of
/// 239 with uniform; counted over all edges, 2.4 % and 16.7 %).
const PRUNE_SHARE_MIN: f64 = 0.08;

/// Edges sampled by [`Workspace::column_share`] (about 25 µs at N = 1,000, where they
/// lie in the L2 cache).
const SHARE_SAMPLES: usize = 256;

/// Graphs with at least this many nodes get local labels in depth-first order of the
/// maximum spanning forest (smaller ones fit in cache whatever their order).
const RELABEL_MIN_NODES: usize = 4096;

/// A weighted graph, borrowed: node count and edges as three columns (edge id = row).
///
/// For [`persistence`] the weights must lie in [0, 1] (they are filtration values); the
/// loss takes raw non-negative weights and normalises them itself.
#[derive(Debug, Clone, Copy)]
pub struct GraphRef<'a> {
    /// Number of nodes; ids run over `0..nodes`.
    pub nodes: usize,
    /// First end of each edge.
    pub i: &'a [u32],
    /// Second end of each edge (either orientation is accepted).
    pub j: &'a [u32],
    /// Weight of each edge.
    pub w: &'a [f64],
}

impl<'a> GraphRef<'a> {
    /// Bundles the columns.
    pub fn new(nodes: usize, i: &'a [u32], j: &'a [u32], w: &'a [f64]) -> Self {
        Self { nodes, i, j, w }
    }

    /// Number of edges (the length of `w`).
    pub fn edges(&self) -> usize {
        self.w.len()
    }
}

/// A simplex of the flag complex, named by input ids.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Simplex {
    /// A vertex (node id).
    Vertex(u32),
    /// An edge (edge id: row in the input).
    Edge(u32),
    /// A triangle, by its three node ids in increasing order.
    Triangle([u32; 3]),
}

/// One persistence pair (a bar) of the superlevel filtration: birth ≥ death.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bar {
    /// Homology dimension, 0 or 1.
    pub dim: u32,
    /// Threshold p at which the class appears (1 for H0).
    pub birth: f64,
    /// Threshold p at which it dies; 0 for essential bars.
    pub death: f64,
    /// True for a class that never dies (one H0 bar per component, and H1 classes of the
    /// whole complex).
    pub essential: bool,
    /// The simplex that creates the class (a vertex for H0, an edge for H1).
    pub creator: Simplex,
    /// The simplex that kills it (an edge for H0, a triangle for H1); `None` if essential.
    pub destroyer: Option<Simplex>,
    /// The edge whose weight is `birth` (`None` for H0: born with the vertices at p = 1).
    pub birth_edge: Option<u32>,
    /// The edge whose weight is `death` (`None` for essential bars). For H1 it is the
    /// latest edge of the destroying triangle.
    pub death_edge: Option<u32>,
}

impl Bar {
    /// Length l = birth − death.
    pub fn length(&self) -> f64 {
        self.birth - self.death
    }
}

/// Counts from one computation, for reports and the design note.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Triangles of the flag complex, where the pass lists them: graphs that get the
    /// rank-order pass (by default those of at most 512 nodes, and of at most 4,096 whose
    /// sampled edges show many columns to reduce). `None` where each edge's apparent
    /// partner is found without listing the triangles ([`Workspace`]'s larger graphs).
    pub triangles: Option<u64>,
    /// Connected components (essential H0 bars).
    pub components: usize,
    /// Edges of the maximum spanning forest (cleared columns).
    pub forest_edges: usize,
    /// Apparent pairs (zero-length edge–triangle pairs, found before the reduction).
    pub apparent_pairs: usize,
    /// Columns whose unreduced pivot was free (no addition needed).
    pub emergent_pairs: usize,
    /// Columns that needed at least one addition.
    pub reduced_columns: usize,
    /// Column additions performed by those reductions.
    pub column_additions: u64,
    /// Essential H1 classes.
    pub essential_h1: usize,
    /// Triangles added by those additions: the added columns' lengths, summed (keys
    /// merged, or ids flipped in the graphs of the rank-order pass).
    pub merged_entries: u64,
    /// Additions of an apparent edge's coboundary.
    pub apparent_additions: u64,
    /// Apparent edges whose coboundary was computed (on its first addition) and cached;
    /// 0 for graphs whose coboundaries the rank-order pass writes out (see
    /// [`Stats::triangles`]).
    pub cached_columns: usize,
}

impl Stats {
    /// Counts one reduced column of either reduction: its additions, and whether it
    /// needed any (else, if it found a pivot, it is an emergent pair).
    fn count_column(&mut self, additions: u64, paired: bool) {
        self.column_additions += additions;
        if additions > 0 {
            self.reduced_columns += 1;
        } else if paired {
            self.emergent_pairs += 1;
        }
    }
}

/// The persistence diagram of one graph, dimensions 0 and 1.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Diagram {
    /// Node count of the graph.
    pub nodes: usize,
    /// Edge count of the graph.
    pub edges: usize,
    /// The bars: finite H0 in death order, essential H0 by creator, then H1 by birth
    /// (earliest-born first). Zero-length bars only with
    /// [`PersistenceOptions::keep_zero_length`]; the apparent pairs among them come first
    /// in H1.
    pub bars: Vec<Bar>,
    /// Counts from the computation.
    pub stats: Stats,
}

impl Diagram {
    /// The bars of dimension `dim`.
    pub fn dim(&self, dim: u32) -> impl Iterator<Item = &Bar> + '_ {
        self.bars.iter().filter(move |b| b.dim == dim)
    }
}

/// Options of the persistence computation.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct PersistenceOptions {
    /// Report bars with birth == death (apparent pairs and ties). Default false: they
    /// carry no homology and contribute nothing to the loss.
    pub keep_zero_length: bool,
}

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
            self.0 = (self.0.rotate_left(8) ^ b as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
        }
    }
    fn write_u64(&mut self, x: u64) {
        self.0 = (x ^ (x >> 29)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        self.0 ^= self.0 >> 32;
    }
}

type PivotMap = HashMap<u64, Column, BuildHasherDefault<KeyHasher>>;

/// A stored reduced column: a range of `r_data` (sorted triangle keys, pivot first).
#[derive(Debug, Clone, Copy)]
struct Column {
    start: u32,
    len: u32,
}

/// What the reduction needs to know about one rank, in one cache line: the edge's ends
/// (local labels, to enumerate its cofacets), the middle rank of its apparent pair, the
/// first stored column with a pivot whose latest edge is this one (its middle rank and
/// its range of `r_data`; further ones, rare, are in the hash map), and where the sorted
/// coboundary of the apparent edge is cached once it has been added (`cached.len == 0`:
/// not yet). The range in the slot, instead of an index into a list of ranges, saves a
/// dependent cache miss per stored column added (builds alternated four times, reduction:
/// N = 100,000 uniform 871.3 -> 820.9 ms, smooth 124.6 -> 122.8; N = 20,000 uniform
/// 144.0 -> 139.0, smooth 21.5 -> 21.1).
#[derive(Debug, Clone, Copy)]
#[repr(C, align(32))]
struct PivotSlot {
    ends: [u32; 2],
    apparent: u32,
    stored_mid: u32,
    stored: Column,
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
    Apparent(u32),
    Stored(Column),
}

/// Switch points between equivalent code paths (the constants above; tests move them to
/// check that every path gives the same diagram).
#[derive(Debug, Clone, Copy)]
struct Tuning {
    relabel_min_nodes: usize,
    heap_switch_len: usize,
    bitset_max_nodes: usize,
    prune_max_nodes: usize,
    prune_share_min: f64,
    /// Whether the AVX2 coboundary enumeration is used where the processor has it.
    simd: bool,
}

impl Default for Tuning {
    fn default() -> Self {
        Self {
            relabel_min_nodes: RELABEL_MIN_NODES,
            heap_switch_len: HEAP_SWITCH_LEN,
            bitset_max_nodes: BITSET_MAX_NODES,
            prune_max_nodes: PRUNE_MAX_NODES,
            prune_share_min: PRUNE_SHARE_MIN,
            simd: true,
        }
    }
}

/// Scratch buffers reused across graphs (no allocation per graph once warm).
#[derive(Default)]
pub struct Workspace {
    tuning: Tuning,
    sort: Vec<u64>,
    sort_tmp: Vec<u64>,
    counts: Vec<u32>,
    rank_edge: Vec<u32>,
    ends: Vec<[u32; 2]>,
    wr: Vec<f64>,
    label: Vec<u32>,
    vertex: Vec<u32>,
    lends: Vec<[u32; 2]>,
    start: Vec<u32>,
    fwd: Vec<u32>,
    words: usize,
    bits: Vec<u64>,
    rank_at: Vec<u32>,
    fill: Vec<u32>,
    packed: Vec<u64>,
    /// The forest's edges and arcs (input ids) and the depth-first stack of
    /// `forest_order`.
    tree: Vec<[u32; 2]>,
    tree_arcs: Vec<u64>,
    stack: Vec<u32>,
    nbr: Vec<u32>,
    arank: Vec<u32>,
    parent: Vec<u32>,
    forest: Vec<bool>,
    finished: Vec<(u32, Option<u64>)>,
    input: Vec<([u32; 2], f64)>,
    rank_of: Vec<u32>,
    by_rank_best: Vec<u32>,
    slots: Vec<PivotSlot>,
    cof: Vec<u64>,
    work: WorkColumn,
    heap: RadixHeap,
    pivots: PivotMap,
    r_data: Vec<u64>,
    cache: Vec<u64>,
    mark: Vec<u32>,
    low: Vec<(u32, u32, u32)>,
    row_bits: Vec<u64>,
    seen: Vec<[u32; 2]>,
    prefix_len: Vec<u32>,
    low_keys: Vec<u64>,
    cob: Vec<u32>,
    /// The triangles kept by the rank-order pass, by id (ids in filtration order): their
    /// keys, and who owns each as a pivot (`NONE`, an apparent edge's rank, or
    /// `STORED | column`).
    tri_key: Vec<u64>,
    tri_owner: Vec<u32>,
    /// The working column of the dense reduction, one bit per kept triangle, and one bit
    /// per word of it that may be nonzero.
    col_bits: Vec<u64>,
    col_touched: Vec<u64>,
    /// The reduced columns of the dense reduction, as triangle ids, and their ranges.
    r_ids: Vec<u32>,
    dense_cols: Vec<Column>,
    cob_start: Vec<u32>,
    cob_fill: Vec<u32>,
    cob_on: bool,
    /// The reduction enumerates coboundaries with AVX2 (see `avx2`).
    avx2: bool,
    /// The 32-bit order keys of an enumerated coboundary (AVX2 path).
    order: Vec<u32>,
    max_degree: usize,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace").field("edges", &self.rank_edge.len()).finish_non_exhaustive()
    }
}

/// The persistence diagram of `graph` (weights in [0, 1]). See the module docs for the
/// filtration order and the algorithm.
///
/// ```
/// use topology::{GraphRef, PersistenceOptions, persistence};
/// // A 4-cycle: one component, one essential H1 class born at the weakest edge.
/// let (i, j, w) = ([0, 1, 2, 3], [1, 2, 3, 0], [0.9, 0.8, 0.7, 0.6]);
/// let d = persistence(GraphRef::new(4, &i, &j, &w), &PersistenceOptions::default()).unwrap();
/// let h1: Vec<_> = d.dim(1).collect();
/// assert_eq!(h1.len(), 1);
/// assert!(h1[0].essential && h1[0].birth == 0.6 && h1[0].birth_edge == Some(3));
/// ```
pub fn persistence(graph: GraphRef<'_>, options: &PersistenceOptions) -> Result<Diagram> {
    Workspace::default().compute(graph, options)
}

/// Diagrams of many graphs in parallel (rayon, one workspace per thread); the result does
/// not depend on the thread count. An error names the position of the first failing graph.
pub fn persistence_batch(graphs: &[GraphRef<'_>], options: &PersistenceOptions) -> Result<Vec<Diagram>> {
    use rayon::prelude::*;
    let results: Vec<Result<Diagram>> =
        graphs.par_iter().map_init(Workspace::default, |ws, g| ws.compute(*g, options)).collect();
    results
        .into_iter()
        .enumerate()
        .map(|(index, r)| r.map_err(|e| Error::InBatch { index, error: Box::new(e) }))
        .collect()
}

impl Workspace {
    /// A fresh workspace.
    pub fn new() -> Self {
        Self::default()
    }

    /// Computes the diagram of `graph`, reusing this workspace's buffers.
    pub fn compute(&mut self, graph: GraphRef<'_>, options: &PersistenceOptions) -> Result<Diagram> {
        self.load(graph)?;
        let mut diagram = Diagram { nodes: graph.nodes, edges: graph.edges(), ..Default::default() };
        self.reduce_h0(&mut diagram, options);
        self.lay_out(graph.nodes)?;
        self.pairs_without_columns(&mut diagram, options);
        self.reduce(&mut diagram, options);
        Ok(diagram)
    }

    /// Like [`Workspace::compute`], also returning the seconds spent in each step: load
    /// (validate, sort, vertex order, adjacency), H0, triangles and apparent pairs, H1
    /// reduction. For benchmarks and the design note.
    pub fn compute_timed(&mut self, graph: GraphRef<'_>, options: &PersistenceOptions) -> Result<(Diagram, [f64; 4])> {
        let clock = std::time::Instant::now();
        self.load(graph)?;
        let t0 = clock.elapsed().as_secs_f64();
        let mut diagram = Diagram { nodes: graph.nodes, edges: graph.edges(), ..Default::default() };
        self.reduce_h0(&mut diagram, options);
        let t1 = clock.elapsed().as_secs_f64();
        self.lay_out(graph.nodes)?;
        let t2 = clock.elapsed().as_secs_f64();
        self.pairs_without_columns(&mut diagram, options);
        let t3 = clock.elapsed().as_secs_f64();
        self.reduce(&mut diagram, options);
        let t4 = clock.elapsed().as_secs_f64();
        Ok((diagram, [t0 + (t2 - t1), t1 - t0, t3 - t2, t4 - t3]))
    }

    /// Validates the graph and sorts the edges into ranks (ends and weights in rank order).
    fn load(&mut self, g: GraphRef<'_>) -> Result<()> {
        let m = g.w.len();
        if g.i.len() != m || g.j.len() != m {
            return Err(Error::LengthMismatch { i: g.i.len(), j: g.j.len(), w: m });
        }
        if g.nodes == 0 {
            return Err(Error::NoNodes);
        }
        // Ranks and node ids are u32 with u32::MAX reserved; triangle keys pack two ranks.
        let limit = (u32::MAX - 1) as usize;
        if g.nodes > limit {
            return Err(Error::TooLarge { what: "nodes", value: g.nodes, limit });
        }
        if m > limit / 2 {
            return Err(Error::TooLarge { what: "edges", value: m, limit: limit / 2 });
        }
        // Largest weight first: the key is the negated bit pattern (`+ 0.0` turns −0.0
        // into +0.0, so the pattern is monotone in the value); ties in id order. The coarse
        // key is the weight in 32-bit fixed point (negated): a float's high 32 bits keep
        // only 20 bits of mantissa, and at N = 100,000 (1.4 million edges in [0, 1]) they
        // left 200,000 runs of equal high halves to sort; the fixed-point key leaves a
        // few hundred. The weights are sorted before they are checked (any bit pattern
        // sorts), so that the check can write each edge straight to its rank.
        let fixed = |k: usize| !(fixed_point(g.w[k]));
        sort_ids(m, fixed, |k| !(g.w[k] + 0.0).to_bits(), &mut self.sort, &mut self.sort_tmp, &mut self.counts);
        // One edge checked: its ends (smaller id first) and weight.
        let check = |k: usize| -> Result<([u32; 2], f64)> {
            let (a, b) = (g.i[k], g.j[k]);
            for node in [a, b] {
                if node as usize >= g.nodes {
                    return Err(Error::NodeOutOfRange { edge: k, node: node as u64, nodes: g.nodes });
                }
            }
            if a == b {
                return Err(Error::SelfLoop { edge: k, node: a });
            }
            let w = g.w[k];
            if !w.is_finite() {
                return Err(Error::BadWeight { edge: k, value: w, limit: "is not finite" });
            }
            if !(0.0..=1.0).contains(&w) {
                return Err(Error::BadWeight { edge: k, value: w, limit: "is outside the filtration range [0, 1]" });
            }
            Ok(([a.min(b), a.max(b)], w + 0.0))
        };
        if m < SCATTER_MAX_EDGES {
            // Each edge written to its rank as it is checked, the ranks in cache.
            let rank_of = make_room(&mut self.rank_of, m);
            rank_of.resize(m, 0);
            let rank_of = &mut rank_of[..];
            for (s, &x) in self.sort.iter().enumerate() {
                rank_of[x as u32 as usize] = s as u32;
            }
            make_room(&mut self.rank_edge, m).resize(m, 0);
            make_room(&mut self.ends, m).resize(m, [0, 0]);
            make_room(&mut self.wr, m).resize(m, 0.0);
            let (rank_edge, ends, wr) = (&mut self.rank_edge[..], &mut self.ends[..], &mut self.wr[..]);
            for k in 0..m {
                let (e, w) = check(k)?;
                let r = rank_of[k] as usize;
                rank_edge[r] = k as u32;
                ends[r] = e;
                wr[r] = w;
            }
            return Ok(());
        }
        // Locals, not the fields: a push through `self` reloads the vector every step.
        let mut input = std::mem::take(&mut self.input);
        make_room(&mut input, m);
        for k in 0..m {
            match check(k) {
                Ok(x) => input.push(x),
                Err(e) => {
                    self.input = input;
                    return Err(e);
                }
            }
        }
        let (mut rank_edge, mut ends, mut wr) =
            (std::mem::take(&mut self.rank_edge), std::mem::take(&mut self.ends), std::mem::take(&mut self.wr));
        make_room(&mut rank_edge, m);
        make_room(&mut ends, m);
        make_room(&mut wr, m);
        // A gather in random order, from the edges packed while they were checked (one
        // cache line per edge instead of one per column: N = 100,000 load step 161 -> 139
        // ms, minima in one process), each fetched 16 edges ahead (211-248 -> 149-195 ms,
        // distances 8, 16 and 32 alike).
        for (s, &x) in self.sort.iter().enumerate() {
            if let Some(&y) = self.sort.get(s + 16) {
                prefetch(&input[y as u32 as usize]);
            }
            let k = x as u32 as usize;
            let (e, w) = input[k];
            rank_edge.push(k as u32);
            ends.push(e);
            wr.push(w);
        }
        (self.input, self.rank_edge, self.ends, self.wr) = (input, rank_edge, ends, wr);
        Ok(())
    }

    /// Orders the vertices for locality (after H0, whose forest the order follows) and
    /// builds the adjacency rows.
    fn lay_out(&mut self, n: usize) -> Result<()> {
        let relabel = n >= self.tuning.relabel_min_nodes;
        if relabel {
            self.forest_order(n);
        } else {
            self.identity_order(n);
        }
        if let Err(e) = self.build_rows(n) {
            if !relabel {
                return Err(e);
            }
            // Report the same duplicate as a scan in input order would.
            self.identity_order(n);
            self.build_rows(n)?;
            unreachable!("a duplicate edge is found in any vertex order");
        }
        Ok(())
    }

    /// Local vertex labels equal to the input ids.
    fn identity_order(&mut self, n: usize) {
        self.label.clear();
        self.label.extend(0..n as u32);
        self.vertex.clear();
        self.vertex.extend(0..n as u32);
        make_room(&mut self.lends, self.ends.len());
        self.lends.extend_from_slice(&self.ends);
    }

    /// Local labels in depth-first preorder of the maximum spanning forest (each tree from
    /// its smallest id), so that consecutive labels are joined by a forest edge and the
    /// adjacency rows merged together lie close in memory. Only the memory layout depends
    /// on it: every pairing is made on edge ranks, and bars name input ids.
    fn forest_order(&mut self, n: usize) {
        // The forest's arcs by input id (`reduce_h0` has listed its edges).
        scatter_arcs(&self.tree, n, &mut self.start, &mut self.fill, &mut self.tree_arcs);
        self.label.clear();
        self.label.resize(n, NONE);
        self.vertex.clear();
        let mut stack = std::mem::take(&mut self.stack);
        for s in 0..n {
            if self.label[s] != NONE {
                continue;
            }
            stack.push(s as u32);
            // In a forest every vertex is pushed once (a root here, any other by its
            // parent), so none is labelled twice.
            while let Some(v) = stack.pop() {
                let v = v as usize;
                self.label[v] = self.vertex.len() as u32;
                self.vertex.push(v as u32);
                for &p in &self.tree_arcs[self.start[v] as usize..self.start[v + 1] as usize] {
                    let x = (p >> 32) as u32;
                    if self.label[x as usize] == NONE {
                        stack.push(x);
                    }
                }
            }
        }
        self.stack = stack;
        make_room(&mut self.lends, self.ends.len());
        let label = &self.label;
        self.lends.extend(self.ends.iter().map(|&[a, b]| [label[a as usize], label[b as usize]]));
    }

    /// Adjacency rows in local labels, sorted by neighbour (ties, which are duplicates, by
    /// rank). Duplicates show up as equal neighbours in a row.
    fn build_rows(&mut self, n: usize) -> Result<()> {
        let m = self.lends.len();
        let arcs = 2 * m;
        scatter_arcs(&self.lends, n, &mut self.start, &mut self.fill, &mut self.packed);
        // Refilled with zeros although every entry is written below (the padding past the
        // rows is read, never used): the scatter into them is then faster, presumably as
        // the fill brings their lines into cache without reading them first (N = 20,000
        // load, builds alternated four times: 10.43 -> 10.01 ms smooth, 10.32 -> 10.10
        // uniform; N = 1,000 and 100,000 alike). Not refilling the other buffers written
        // in full before they are read (the sort's second buffer, the arcs by source, the
        // proposals by rank) made the load slower (N = 20,000 smooth 10.77 -> 11.73 ms, N =
        // 1,000 0.348 -> 0.381).
        for v in [&mut self.nbr, &mut self.arank] {
            make_room(v, arcs + ROW_PAD).resize(arcs + ROW_PAD, 0);
        }
        // The rows sorted by neighbour, by a second scatter: walking the rows in order of
        // their source v and writing each arc v -> x reversed into row x, every row
        // receives its neighbours in increasing order (and a duplicate's arcs in rank
        // order, as they lie in v's row).
        // `fwd[v]`, the first arc of row v to a larger label, is where row v is filled up
        // to when v's own arcs are reached, and a duplicate is an arc written right after
        // one from the same source: no pass of its own over the rows for either (builds
        // alternated: N = 20,000 load 11.12 -> 10.70 ms smooth, 10.89 -> 10.75 uniform; N
        // = 100,000 smooth 92.6 -> 88.4; the pass over the rows took 0.60 ms at N = 20,000
        // and 3.2 at 100,000).
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        let (fill, nbr, arank, start) = (&mut self.fill[..], &mut self.nbr[..], &mut self.arank[..], &self.start[..]);
        let mut fwd = std::mem::take(&mut self.fwd);
        fwd.clear();
        let mut duplicate = false;
        for v in 0..n {
            fwd.push(fill[v]);
            for &p in &self.packed[start[v] as usize..start[v + 1] as usize] {
                let x = (p >> 32) as usize;
                let slot = fill[x] as usize;
                fill[x] += 1;
                duplicate |= slot > start[x] as usize && nbr[slot - 1] == v as u32;
                nbr[slot] = v as u32;
                arank[slot] = p as u32;
            }
        }
        self.fwd = fwd;
        if duplicate {
            // The first duplicate in row order, as a scan of the rows finds it.
            let (start, nbr) = (&self.start, &self.nbr);
            let (v, a) = (0..n)
                .flat_map(|v| (start[v] as usize + 1..start[v + 1] as usize).map(move |a| (v, a)))
                .find(|&(_, a)| nbr[a] == nbr[a - 1])
                .expect("a flagged duplicate lies in a row");
            let (x, y) = (self.rank_edge[self.arank[a - 1] as usize], self.rank_edge[self.arank[a] as usize]);
            let (lo, hi) = (self.vertex[v], self.vertex[nbr[a] as usize]);
            return Err(Error::DuplicateEdge {
                edge: x.max(y) as usize,
                first: x.min(y) as usize,
                i: lo.min(hi),
                j: lo.max(hi),
            });
        }
        self.words = 0;
        self.bits.clear();
        self.rank_at.clear();
        self.max_degree = (0..n).map(|v| self.start[v + 1] - self.start[v]).max().unwrap_or(0) as usize;
        // (The bit-row pass packs a rank below 2^24 with an apex below 256 into a key:
        // always so at this size.)
        if n <= self.tuning.bitset_max_nodes.min(BITSET_MAX_NODES) && m < 1 << 24 {
            let words = n.div_ceil(64);
            self.words = words;
            self.bits.resize(n * words, 0);
            self.rank_at.resize(n * n, NONE);
            for u in 0..n {
                for a in self.start[u] as usize..self.start[u + 1] as usize {
                    let x = self.nbr[a] as usize;
                    self.bits[u * words + x / 64] |= 1 << (x % 64);
                    self.rank_at[u * n + x] = self.arank[a];
                }
            }
        }
        Ok(())
    }

    /// Kruskal on the edges in rank order, on input ids (before the vertex order, which
    /// follows the forest); marks the forest edges (cleared columns).
    fn reduce_h0(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let n = d.nodes;
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.forest.clear();
        self.forest.resize(self.ends.len(), false);
        let m = self.ends.len();
        // The forest's edges, for the vertex order (a scan of `forest` for them cost 0.27
        // ms at N = 20,000).
        let order = n >= self.tuning.relabel_min_nodes;
        // Room for every H0 bar at once, rather than by doubling as they come. It counts
        // in a process's first calls (builds alternated four times, minima of 2 calls per
        // process, H0: N = 100,000 smooth 7.64 -> 5.31 ms, uniform 5.10 -> 4.89; N =
        // 20,000 0.875 -> 0.815 and 0.927 -> 0.838), not once warm (minima of 5 calls: N
        // = 100,000 smooth 5.51 -> 5.50); why, I did not find (a count of page faults
        // found none in the second call at N = 100,000 smooth). Reserving the H1 bars
        // too, before the reduction pushes them, made no difference.
        d.bars.reserve(n);
        let mut tree = std::mem::take(&mut self.tree);
        tree.clear();
        let (parent, forest) = (&mut self.parent[..], &mut self.forest[..]);
        // Once the forest spans (n − 1 edges), no later edge joins two components.
        let mut joins = n - 1;
        for r in 0..m {
            if joins == 0 {
                break;
            }
            let [a, b] = self.ends[r];
            let (ra, rb) = (find(parent, a), find(parent, b));
            if ra == rb {
                continue;
            }
            // The root is the component's oldest vertex (smallest input id); the younger
            // dies.
            let (old, young) = if ra < rb { (ra, rb) } else { (rb, ra) };
            parent[young as usize] = old;
            forest[r] = true;
            if order {
                tree.push([a, b]);
            }
            joins -= 1;
            d.stats.forest_edges += 1;
            let w = self.wr[r];
            if w < 1.0 || opt.keep_zero_length {
                let e = self.rank_edge[r];
                d.bars.push(Bar {
                    dim: 0,
                    birth: 1.0,
                    death: w,
                    essential: false,
                    creator: Simplex::Vertex(young),
                    destroyer: Some(Simplex::Edge(e)),
                    birth_edge: None,
                    death_edge: Some(e),
                });
            }
        }
        self.tree = tree;
        for v in 0..n as u32 {
            if self.parent[v as usize] == v {
                d.stats.components += 1;
                d.bars.push(Bar {
                    dim: 0,
                    birth: 1.0,
                    death: 0.0,
                    essential: true,
                    creator: Simplex::Vertex(v),
                    destroyer: None,
                    birth_edge: None,
                    death_edge: None,
                });
            }
        }
    }

    /// Each edge's apparent partner, its lower triangle of smallest middle rank, found
    /// without listing the triangles. For edge {p, q} of rank r the partner's apex x
    /// minimises max(rank px, rank qx) over the common neighbours x whose two arcs both come
    /// before r. With q's arcs marked by rank, p's row is walked in rank order, and the walk
    /// stops at the first arc not before both r and the best maximum so far (every later apex
    /// has a larger one). Each edge is taken at its end of larger label q, whose row is
    /// marked once for all its edges to smaller labels (and unmarked after). At N = 20,000 a
    /// walk takes 6.0 steps on average with smooth weights and 5.5 with uniform (a temporary
    /// counter), where the triangle pass this replaces listed all 1.53 million triangles, 5.5
    /// per edge, each proposing itself to its latest edge, which kept the earliest (the walk
    /// still without its branch-free steps, builds alternated six times: pass 12.85 -> 8.80
    /// ms smooth, 12.89 -> 8.74 uniform; N = 100,000, three times: 73.2 -> 47.4 and 73.3 ->
    /// 47.5). Marks of u32 cleared after each row beat marks of u64 stamped with the row's
    /// node (N = 20,000 pass 9.46 -> 9.02 ms smooth, 9.27 -> 8.92 uniform). The first
    /// [`WALK_STEPS`] steps are taken without a branch (a step past the walk's end is masked
    /// out), so only the longer walks, about 24 % of them with smooth weights and 17 % with
    /// uniform, end in a mispredicted exit.
    fn apparent_pairs(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let (n, m) = (d.nodes, self.ends.len());
        make_room(&mut self.by_rank_best, m).resize(m, NONE);
        let mark = &mut self.mark;
        mark.clear();
        mark.resize(n, NONE);
        let mark = &mut mark[..];
        let (packed, start, nbr, arank, fwd) =
            (&self.packed[..], &self.start[..], &self.nbr[..], &self.arank[..], &self.fwd[..]);
        let by_rank_best = &mut self.by_rank_best[..];
        let apparent_pairs = 'walk: {
            #[cfg(target_arch = "x86_64")]
            if self.tuning.simd && simd_available() {
                // SAFETY: the processor has AVX2; every neighbour in `packed` (its padding
                // is zero) is a node label below n = mark.len().
                break 'walk unsafe { avx2::apparent_walk(packed, start, nbr, arank, fwd, mark, by_rank_best) };
            }
            let mut apparent_pairs = 0;
            for q in 0..n {
                let (sq, eq) = (start[q] as usize, start[q + 1] as usize);
                for &arc in &packed[sq..eq] {
                    mark[(arc >> 32) as usize] = arc as u32;
                }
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
                for &arc in &packed[sq..eq] {
                    mark[(arc >> 32) as usize] = NONE;
                }
            }
            apparent_pairs
        };
        d.stats.apparent_pairs = apparent_pairs;
        make_room(&mut self.slots, m);
        self.slots.extend(
            self.lends
                .iter()
                .zip(&self.by_rank_best)
                .map(|(&ends, &apparent)| PivotSlot { apparent, ..PivotSlot::empty(ends) }),
        );
        self.record_apparent(d, opt);
    }

    /// An estimate of the share of the edges outside the forest that will need a column
    /// (those with no lower triangle, so no apparent partner), from every
    /// (m / [`SHARE_SAMPLES`])-th edge in rank order: the prefix of q's row before the
    /// edge is marked, and the prefix of p's row looks for a marked neighbour. Leaves
    /// the marks cleared.
    fn column_share(&mut self) -> f64 {
        let (n, m) = (self.start.len() - 1, self.lends.len());
        let mark = &mut self.mark;
        mark.clear();
        mark.resize(n, NONE);
        let (packed, start) = (&self.packed[..], &self.start[..]);
        let (mut sampled, mut columns) = (0u32, 0u32);
        for r in (0..m).step_by((m / SHARE_SAMPLES).max(1)) {
            if self.forest[r] {
                continue;
            }
            let [p, q] = self.lends[r].map(|x| x as usize);
            let r = r as u32;
            let row_q = &packed[start[q] as usize..start[q + 1] as usize];
            let before = &row_q[..row_q.partition_point(|&arc| (arc as u32) < r)];
            for &arc in before {
                mark[(arc >> 32) as usize] = arc as u32;
            }
            let mut lower = false;
            for &arc in &packed[start[p] as usize..start[p + 1] as usize] {
                if arc as u32 >= r {
                    break;
                }
                lower |= mark[(arc >> 32) as usize] != NONE;
            }
            for &arc in before {
                mark[(arc >> 32) as usize] = NONE;
            }
            sampled += 1;
            columns += !lower as u32;
        }
        columns as f64 / sampled.max(1) as f64
    }

    /// The apparent pairs, and for small graphs, or mid-sized ones whose columns look
    /// many, the positive triangles (see [`PRUNE_MAX_NODES`]).
    fn pairs_without_columns(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        self.cob_on = false;
        let n = d.nodes;
        let t = self.tuning;
        if n <= t.prune_max_nodes
            && (self.words > 0 || n <= PRUNE_ALWAYS_MAX_NODES || self.column_share() >= t.prune_share_min)
        {
            self.rank_pass(d, opt);
        } else {
            self.apparent_pairs(d, opt);
        }
    }

    /// The apparent pairs, the positive triangles and the coboundaries, edge by edge in
    /// filtration order, for small graphs and mid-sized ones with many columns (instead of
    /// [`Workspace::apparent_pairs`]).
    ///
    /// The *lower triangles* of edge h = {p, q} are those whose latest edge it is: the
    /// common neighbours x of p and q in the graph of the edges before h, found by marking
    /// the prefix of p's row in rank order and scanning the prefix of q's. The one of
    /// smallest middle rank is h's apparent partner. Another, {p, q, x_j}, is the latest
    /// facet of the tetrahedron {p, q, x_i, x_j} whose three other facets come before it
    /// whenever an earlier apex x_i is joined to x_j by an edge before h (a bit row per
    /// node holds the edges before h); its boundary then bounds already, so it is positive
    /// (it creates a 2-cycle and kills no H1 class) and is never a pivot. Most apices are
    /// joined to the partner's, the earliest, which its bit row tells at once; only the
    /// others are tested against every earlier apex, and only the triangles kept are sorted
    /// (N = 1,000 smooth: pass 2.58–2.77 → 1.99–2.01 ms against sorting all of them first,
    /// the builds alternated three times; uniform 3.21–3.63 → 2.94–3.52). Every other lower
    /// triangle is numbered and its id appended to the coboundary lists of its three edges
    /// (those outside the forest, the only columns the reduction can build or add): the
    /// steps come in rank order, h's own triangles in filtration order, so the ids follow
    /// the filtration, and an earlier edge gets at most one id per step (the apex is fixed
    /// by the edge and h), so every list comes out sorted and the reduction
    /// ([`Workspace::reduce_h1_dense`]) reads its columns instead of enumerating and
    /// sorting them. Leaving the positive rows out changes no pairing: a reduction only
    /// ever looks at a column's smallest key, and a key that is nobody's pivot is never
    /// that key while the column is being reduced (it would otherwise become the column's
    /// pivot).
    fn rank_pass(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let (n, m) = (d.nodes, self.ends.len());
        let words = n.div_ceil(64);
        self.init_slots();
        self.row_bits.clear();
        self.row_bits.resize(n * words, 0);
        self.cob_on = true;
        debug_assert!(m < STORED as usize, "an edge rank must not carry the stored-column flag");
        self.tri_key.clear();
        self.tri_owner.clear();
        if self.words > 0 {
            match self.words {
                1 => self.rank_pass_bits::<1>(d, opt),
                2 => self.rank_pass_bits::<2>(d, opt),
                3 => self.rank_pass_bits::<3>(d, opt),
                _ => self.rank_pass_bits::<4>(d, opt),
            }
            return;
        }
        self.seen.clear();
        self.seen.resize(n, [NONE; 2]);
        let mut low = std::mem::take(&mut self.low);
        low.clear();
        low.resize(self.max_degree, (0, 0, 0));
        let mut prefix_len = std::mem::take(&mut self.prefix_len);
        prefix_len.clear();
        prefix_len.resize(n, 0);
        // The rows in rank order, each arc as `neighbour << 32 | rank`.
        let Self {
            packed: by_rank,
            seen,
            row_bits,
            slots,
            lends,
            forest,
            start,
            cob,
            cob_start,
            cob_fill,
            tri_key,
            tri_owner,
            ..
        } = self;
        // Room for each list: an edge has fewer common neighbours than either end has
        // neighbours.
        let degree = |v: u32| start[v as usize + 1] - start[v as usize];
        lay_out_lists(lends, forest, |p, q| degree(p).min(degree(q)) - 1, cob, cob_start, cob_fill);
        // Every kept triangle goes to its latest edge's list, so the lists' room bounds
        // their number.
        tri_key.reserve(cob.len());
        tri_owner.reserve(cob.len());
        // Slices, not the vectors: writes through a `&mut Vec` made every access reload
        // the buffer's address (N = 1,000 pass, builds alternated three times: smooth
        // 1.68-1.73 -> 1.56-1.63 ms, uniform 2.56-2.80 -> 2.40-2.50).
        let (seen, row_bits, slots, cob, cob_fill) =
            (&mut seen[..], &mut row_bits[..], &mut slots[..], &mut cob[..], &mut cob_fill[..]);
        let mut triangles = 0u64;
        for h in 0..m {
            let [p, q] = lends[h];
            let (p, q) = (p as usize, q as usize);
            let h32 = h as u32;
            // The rows of the edge three steps ahead, which lie at random: the first two
            // lines of both rank-ordered rows and the words of the bit rows set at the end
            // of its step (N = 1,000 pass, in one process: smooth 1.404 -> 1.362 ms,
            // uniform 2.210 -> 2.163; builds alternated: 1.374 -> 1.311, 2.161 -> 2.098).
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
                // no search for the arc p → q (N = 1,000 pass, in one process: smooth
                // 2.19 -> 1.81 and 2.12 -> 1.73 ms, uniform 3.01 -> 2.64 and 3.56 -> 3.10).
                let (sp, sq) = (start[p] as usize, start[q] as usize);
                for &arc in &by_rank[sp..sp + prefix_len[p] as usize] {
                    seen[(arc >> 32) as usize] = [h32, arc as u32];
                }
                let prefix_q = &by_rank[sq..sq + prefix_len[q] as usize];
                let low = &mut low[..prefix_q.len()];
                // The earliest lower triangle, h's apparent partner, is tracked in the
                // same loop (a loop of its own cost a mispredicted exit per edge: N = 1,000
                // pass, builds alternated, smooth 1.50 -> 1.38 ms, uniform 2.22 -> 2.18).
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
                    d.stats.apparent_pairs += 1;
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
        self.low = low;
        self.prefix_len = prefix_len;
        d.stats.triangles = Some(triangles);
        self.record_apparent(d, opt);
    }

    /// The rank-order pass of bit-row graphs that also writes every coboundary the
    /// reduction can need (those of the edges outside the forest), sorted and without the
    /// positive triangles it finds, so that the reduction enumerates and sorts none.
    ///
    /// The apices of the lower triangles of h = {p, q} are one AND of the bit rows of the
    /// edges before h; call G_h the graph of those edges on these apices. If apices x and
    /// y are joined in G_h, the tetrahedron {p, q, x, y} has three facets before h, so
    /// ∂{p,q,x} and ∂{p,q,y} differ by the boundary of earlier triangles; along a path of
    /// G_h these differences add up, so only the earliest lower triangle of each component
    /// of G_h can kill an H1 class and every other one is positive (a stronger test than
    /// one tetrahedron with an earlier apex, which the rank-order pass of larger graphs
    /// uses). Each component is flooded from its first apex in label order, a word-wise OR
    /// of the members' bit rows per step, and keeps its member of smallest key; only
    /// these few kept keys are sorted, the earliest being h's apparent partner. A kept
    /// triangle is appended to the lists of its three edges at its latest edge's step;
    /// the steps come in rank order and each adds at most one key to an earlier edge's
    /// list (the apex fixes the triangle), so every list comes out sorted. A list's
    /// length is the number of common neighbours of the edge's ends, one AND and
    /// popcount of their bit rows.
    fn rank_pass_bits<const W: usize>(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let (n, m) = (d.nodes, self.ends.len());
        debug_assert_eq!(self.words, W);
        let mut kept = std::mem::take(&mut self.low_keys);
        let Self {
            row_bits, bits, slots, lends, forest, rank_at, cob, cob_start, cob_fill, tri_key, tri_owner, ..
        } = self;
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
                    d.stats.apparent_pairs += 1;
                }
                // Ids in filtration order, as in `rank_pass`; the partner owned by h.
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
        self.low_keys = kept;
        d.stats.triangles = Some(triangles);
        self.record_apparent(d, opt);
    }

    /// One pivot slot per edge, nothing claimed yet.
    fn init_slots(&mut self) {
        make_room(&mut self.slots, self.lends.len());
        self.slots.extend(self.lends.iter().map(|&ends| PivotSlot::empty(ends)));
    }

    /// Reports the apparent pairs (in rank order) if asked; `d.stats.apparent_pairs`
    /// already holds their count, taken as the pass set them (a pass over every slot to
    /// count them cost 4.4 ms at N = 100,000).
    fn record_apparent(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        if !opt.keep_zero_length {
            return;
        }
        for r in 0..self.slots.len() {
            if self.slots[r].apparent != NONE {
                let e = self.rank_edge[r];
                let t = self.triangle(key(r as u32, self.slots[r].apparent));
                d.bars.push(Bar {
                    dim: 1,
                    birth: self.wr[r],
                    death: self.wr[r],
                    essential: false,
                    creator: Simplex::Edge(e),
                    destroyer: Some(t),
                    birth_edge: Some(e),
                    death_edge: Some(e),
                });
            }
        }
    }

    /// Pushes the keys of the triangles containing edge `r` (graphs whose coboundaries
    /// the rank-order pass did not write out).
    fn cofacets(&self, r: u32, out: &mut Vec<u64>) {
        let [u, v] = self.slots[r as usize].ends;
        let (u, v) = (u as usize, v as usize);
        let (su, sv) = (self.start[u] as usize, self.start[v] as usize);
        let triangle = |ru: u32, rv: u32| {
            let (hi, mid) = max_mid(r, ru, rv);
            key(hi, mid)
        };
        if self.words > 0 {
            let (n, words) = (self.start.len() - 1, self.words);
            for w in 0..words {
                let mut common = self.bits[u * words + w] & self.bits[v * words + w];
                while common != 0 {
                    let x = w * 64 + common.trailing_zeros() as usize;
                    common &= common - 1;
                    out.push(triangle(self.rank_at[u * n + x], self.rank_at[v * n + x]));
                }
            }
            return;
        }
        let (mut a, ea) = (su, self.start[u + 1] as usize);
        let (mut b, eb) = (sv, self.start[v + 1] as usize);
        // Branch-free: a key is written at every step of the merge and kept where the
        // two rows meet.
        let base = out.len();
        out.resize(base + (ea - su).min(eb - sv) + 1, 0);
        let mut len = base;
        while a < ea && b < eb {
            let (x, y) = (self.nbr[a], self.nbr[b]);
            out[len] = triangle(self.arank[a], self.arank[b]);
            len += (x == y) as usize;
            a += (x <= y) as usize;
            b += (y <= x) as usize;
        }
        out.truncate(len);
    }

    /// The keys of the triangles containing edge `r`, sorted, appended to `out` (which
    /// holds none of them); `order` is scratch.
    fn sorted_cofacets(&self, r: u32, out: &mut Vec<u64>, order: &mut Vec<u32>) {
        let from = out.len();
        #[cfg(target_arch = "x86_64")]
        if self.avx2 && self.words == 0 {
            let [u, v] = self.slots[r as usize].ends;
            let row = |x: u32| self.start[x as usize] as usize..self.start[x as usize + 1] as usize;
            // SAFETY: `avx2` is set only where the processor has AVX2 and POPCNT.
            unsafe {
                avx2::cofacets(r, &self.nbr, &self.arank, row(u), row(v), out, order);
                avx2::sort_by_order(&mut out[from..], order);
            }
            return;
        }
        let _ = order;
        self.cofacets(r, out);
        sort_distinct(&mut out[from..], |k| k);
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

    /// The H1 reduction: over the triangle ids of the rank-order pass where it ran, else
    /// over triangle keys.
    fn reduce(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        if self.cob_on {
            self.reduce_h1_dense(d, opt);
        } else {
            self.reduce_h1(d, opt);
        }
    }

    /// The cohomology reduction of graphs whose coboundaries the rank-order pass wrote
    /// out: the same columns in the same order, the same additions, as
    /// [`Workspace::reduce_h1`], but over the kept triangles' ids, which follow the
    /// filtration order. The working column is a bit set of the ids, so an addition flips
    /// one bit per key of the added column instead of merging the two, and the pivot is
    /// the lowest bit set, found by a scan that only moves forward (every key added lies
    /// at or after the pivot it cancels). Pivots are owned through an array by id.
    fn reduce_h1_dense(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        self.finished.clear();
        self.dense_cols.clear();
        let k = self.tri_key.len();
        // The working column: a bit per id, and a bit per word of those that may be
        // nonzero (set when the word is flipped, cleared when it is found zero), so that
        // the scans skip the words no key has touched.
        let (mut bits, mut touched, mut r_ids) = (
            std::mem::take(&mut self.col_bits),
            std::mem::take(&mut self.col_touched),
            std::mem::take(&mut self.r_ids),
        );
        bits.clear();
        bits.resize(k.div_ceil(64), 0);
        touched.clear();
        touched.resize(k.div_ceil(64 * 64), 0);
        r_ids.clear();
        let Self { forest, slots, cob, cob_start, cob_fill, tri_owner, tri_key, dense_cols, finished, .. } = self;
        let list = |e: usize| &cob[cob_start[e] as usize..cob_fill[e] as usize];
        let flip = |bits: &mut [u64], touched: &mut [u64], ids: &[u32]| {
            for &id in ids {
                bits[id as usize / 64] ^= 1 << (id % 64);
                touched[id as usize / 4096] |= 1 << (id / 64 % 64);
            }
        };
        for r in (0..forest.len()).rev() {
            if forest[r] || slots[r].apparent != NONE {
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
                        d.stats.apparent_additions += 1;
                        list(owner as usize)
                    } else {
                        let c = dense_cols[(owner & !STORED) as usize];
                        &r_ids[c.start as usize..(c.start + c.len) as usize]
                    };
                    d.stats.merged_entries += added.len() as u64;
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
            d.stats.count_column(additions, pivot.is_some());
            finished.push((r as u32, pivot.map(|p| tri_key[p])));
        }
        (self.col_bits, self.col_touched, self.r_ids) = (bits, touched, r_ids);
        self.h1_bars(d, opt);
    }

    /// The H1 bars of the reduced columns in `finished` (latest edge first, as reduced),
    /// appended in rank order.
    fn h1_bars(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let first_h1 = d.bars.len();
        // Each bar reads the weights, ids and ends of its pivot's edges, at random, so
        // these are fetched a few columns ahead.
        let finished = std::mem::take(&mut self.finished);
        for (k, &(r, pivot)) in finished.iter().enumerate() {
            if let Some(&(_, Some(t))) = finished.get(k + 8) {
                let (hi, mid) = ((t >> 32) as usize, t as u32 as usize);
                prefetch(self.wr.as_ptr().wrapping_add(hi));
                prefetch(self.rank_edge.as_ptr().wrapping_add(hi));
                prefetch(self.ends.as_ptr().wrapping_add(hi));
                prefetch(self.ends.as_ptr().wrapping_add(mid));
            }
            let e = self.rank_edge[r as usize];
            let birth = self.wr[r as usize];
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
                    let death = self.wr[hi];
                    if birth > death || opt.keep_zero_length {
                        d.bars.push(Bar {
                            dim: 1,
                            birth,
                            death,
                            essential: false,
                            creator: Simplex::Edge(e),
                            destroyer: Some(self.triangle(t)),
                            birth_edge: Some(e),
                            death_edge: Some(self.rank_edge[hi]),
                        });
                    }
                }
            }
        }
        d.bars[first_h1..].reverse();
        self.finished = finished;
    }

    /// The cohomology reduction of the columns left after clearing and apparent pairs, in
    /// the graphs given the walk, latest edge first. The working column is a [`WorkColumn`]
    /// of triangle keys; adding a column is one merge that drops the keys present in both
    /// (mod 2). The coboundary of an apparent edge is enumerated from the adjacency rows
    /// (and sorted) the first time it is added, then cached; the reduced columns of the few
    /// other pivots are kept, sorted.
    fn reduce_h1(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        self.pivots.clear();
        self.r_data.clear();
        self.cache.clear();
        self.finished.clear();
        let mut work = std::mem::take(&mut self.work);
        let mut scratch = std::mem::take(&mut self.cof);
        let mut heap = std::mem::take(&mut self.heap);
        self.avx2 = self.tuning.simd && simd_available();
        let mut order = std::mem::take(&mut self.order);
        for r in (0..self.ends.len() as u32).rev() {
            if self.forest[r as usize] || self.slots[r as usize].apparent != NONE {
                continue;
            }
            let bulk = work.start();
            self.sorted_cofacets(r, bulk, &mut order);
            let mut additions = 0u64;
            let pivot = loop {
                let Some(t) = work.first() else { break None };
                let Some(owner) = self.owner(t) else { break Some(t) };
                if work.len() > self.tuning.heap_switch_len {
                    let bulk = work.finish();
                    break self.reduce_with_heap(
                        bulk,
                        &mut heap,
                        &mut scratch,
                        &mut order,
                        &mut additions,
                        &mut d.stats,
                    );
                }
                additions += 1;
                let slots = self.slots.as_ptr();
                let added = self.added_column(owner, &mut scratch, &mut order, &mut d.stats);
                // Start fetching the next pivot's slot while the merge runs. It is found by a
                // short walk over the heads of the column and the added one; the smaller of
                // their second keys, a guess, is right in only a quarter of the additions
                // with smooth weights at N = 20,000 and 100,000 (in two thirds with uniform;
                // the walk against the guess, in one process: N = 100,000 smooth reduction
                // 212.8 -> 199.5 and 201.2 -> 187.7 ms, uniform 1,336 -> 1,283; N = 20,000
                // smooth 27.0 -> 27.6 and 32.2 -> 30.7, uniform 234 -> 229 and 196 -> 191).
                prefetch(slots.wrapping_add((work.next_pivot(added) >> 32) as usize));
                work.add(added);
            };
            let work_keys = work.finish();
            d.stats.count_column(additions, pivot.is_some());
            if let Some(t) = pivot {
                let start = self.r_data.len() as u32;
                grow_advised(&mut self.r_data, work_keys.len());
                self.r_data.extend_from_slice(work_keys);
                self.set_pivot(t, Column { start, len: work_keys.len() as u32 });
            }
            self.finished.push((r, pivot));
        }
        self.h1_bars(d, opt);
        self.work = work;
        self.cof = scratch;
        self.heap = heap;
        self.order = order;
    }

    /// The keys of the column that owns a pivot: an apparent edge's coboundary
    /// (enumerated into `scratch` and sorted on its first addition, then cached; `order`
    /// is the enumeration's scratch) or a stored reduced column.
    fn added_column<'s>(
        &'s mut self,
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
                    self.sorted_cofacets(hi, scratch, order);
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
            Owner::Stored(c) => &self.r_data[c.start as usize..(c.start + c.len) as usize],
        };
        stats.merged_entries += added.len() as u64;
        added
    }

    /// Finishes the reduction of a long working column (sorted, in `work`, its pivot
    /// owned) with a radix heap: an addition then costs about its own length instead of the
    /// working column's. Leaves the reduced column in `work` and
    /// returns its pivot.
    fn reduce_with_heap(
        &mut self,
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
            let added = self.added_column(owner, scratch, order, stats);
            // Often the next pivot: start fetching its slot.
            if let Some(&x) = added.get(1) {
                prefetch(slots.wrapping_add((x >> 32) as usize));
            }
            for &x in &added[1..] {
                heap.push(x);
            }
        }
    }

    /// The triangle with key `t`, by its node ids.
    fn triangle(&self, t: u64) -> Simplex {
        let [a, b] = self.ends[(t >> 32) as usize];
        let [c, e] = self.ends[(t as u32) as usize];
        let x = if c != a && c != b { c } else { e };
        let mut v = [a, b, x];
        v.sort_unstable();
        Simplex::Triangle(v)
    }
}

/// Sorts the ids `0..len` into `out` by `key(id)`, equal keys in id order, given a coarse
/// 32-bit key that never decreases as the key grows (`key(a) < key(b)` implies `coarse(a) <=
/// coarse(b)`). A least-significant-digit radix sort of items `coarse << 32 | id` (8 bytes
/// each; four 8-bit digits below 65,536 items, two 12-bit digits on the top 24 bits below
/// [`SORT_TOP_MAX`], three 11-bit digits above; digits on which all items agree are
/// skipped), then a sort of each run of items equal on the sorted bits by the whole key.
/// With a coarse key that resolves the values finely the runs are few and short, and the
/// sort costs two to four passes instead of the five or six of a full 64-bit radix sort.
fn sort_ids(
    len: usize,
    coarse: impl Fn(usize) -> u32,
    key: impl Fn(usize) -> u64,
    out: &mut Vec<u64>,
    tmp: &mut Vec<u64>,
    counts: &mut Vec<u32>,
) {
    // Digit width and count as constants, so that the counting loop is unrolled.
    if len < 1 << 16 {
        radix_ids::<8, 4>(len, coarse, key, out, tmp, counts);
    } else if len < SORT_TOP_MAX {
        radix_ids::<12, 2>(len, coarse, key, out, tmp, counts);
    } else {
        radix_ids::<11, 3>(len, coarse, key, out, tmp, counts);
    }
}

/// [`sort_ids`] with `PASSES` digits of `BITS` bits, the lowest `32 − BITS · PASSES`
/// bits of the coarse key (if any) left to the sort of the runs.
fn radix_ids<const BITS: usize, const PASSES: usize>(
    len: usize,
    coarse: impl Fn(usize) -> u32,
    key: impl Fn(usize) -> u64,
    out: &mut Vec<u64>,
    tmp: &mut Vec<u64>,
    counts: &mut Vec<u32>,
) {
    let buckets = 1usize << BITS;
    let low = 32usize.saturating_sub(BITS * PASSES);
    let digit = |x: u64, p: usize| ((x >> 32) >> (low + p * BITS)) as usize & (buckets - 1);
    counts.clear();
    counts.resize(buckets * PASSES, 0);
    // Slices in the loops: written through a `&mut Vec`, every step reloads its address.
    let counts = &mut counts[..];
    // The items and the counts of every digit in one pass.
    make_room(out, len).resize(len, 0);
    for (id, o) in out.iter_mut().enumerate() {
        let x = (coarse(id) as u64) << 32 | id as u64;
        *o = x;
        for p in 0..PASSES {
            counts[p * buckets + digit(x, p)] += 1;
        }
    }
    make_room(tmp, len).resize(len, 0);
    for p in 0..PASSES {
        let c = &mut counts[p * buckets..(p + 1) * buckets];
        if c.iter().any(|&x| x as usize == len) {
            continue;
        }
        let mut sum = 0;
        for x in c.iter_mut() {
            let k = *x;
            *x = sum;
            sum += k;
        }
        let to = &mut tmp[..];
        for &x in out.iter() {
            let d = digit(x, p);
            to[c[d] as usize] = x;
            c[d] += 1;
        }
        std::mem::swap(out, tmp);
    }
    // Runs of items equal on the sorted bits (in id order, the passes being stable): order
    // by the whole key, then id. Runs are rare, so the scan tests each neighbour pair and
    // only a pair found equal looks further.
    let sorted = |x: u64| x >> 32 >> low;
    let mut i = 1;
    while i < out.len() {
        if sorted(out[i]) != sorted(out[i - 1]) {
            i += 1;
            continue;
        }
        let (from, hi) = (i - 1, sorted(out[i]));
        let mut j = i + 1;
        while j < out.len() && sorted(out[j]) == hi {
            j += 1;
        }
        out[from..j].sort_unstable_by_key(|&x| (key(x as u32 as usize), x as u32));
        i = j + 1;
    }
}

/// Empties `v` and makes room for `len` items. A buffer that has to grow is allocated
/// afresh (its old items are not needed) and, if large, advised to use huge pages before
/// any of its pages is touched.
fn make_room<T>(v: &mut Vec<T>, len: usize) -> &mut Vec<T> {
    v.clear();
    if v.capacity() < len {
        *v = Vec::with_capacity(len);
        advise_huge_pages(v);
    }
    v
}

/// Makes room for `extra` more items in `v`, advising the grown buffer as in [`make_room`].
fn grow_advised<T>(v: &mut Vec<T>, extra: usize) {
    if v.capacity() - v.len() < extra {
        v.reserve(extra);
        advise_huge_pages(v);
    }
}

/// Asks the kernel to back the whole 2 MiB pages inside `v`'s buffer with transparent huge
/// pages, on Linux, for buffers of at least [`HUGE_PAGE_MIN_BYTES`] (elsewhere, or where
/// the kernel has them switched off, nothing changes). The large buffers are read and
/// written at random, and in 4 KiB pages they span far more pages than a TLB holds.
fn advise_huge_pages<T>(v: &Vec<T>) {
    #[cfg(target_os = "linux")]
    {
        const HUGE: usize = 2 << 20;
        let bytes = v.capacity() * std::mem::size_of::<T>();
        if bytes < HUGE_PAGE_MIN_BYTES {
            return;
        }
        let base = v.as_ptr().cast::<u8>();
        let skip = (base as usize).next_multiple_of(HUGE) - base as usize;
        let len = (bytes - skip.min(bytes)) / HUGE * HUGE;
        if len > 0 {
            // SAFETY: the range lies inside the buffer that `v` owns; MADV_HUGEPAGE only
            // sets the kernel's page-size policy for it and changes no byte and no mapping
            // the program can observe. The result is ignored: the advice is a hint.
            unsafe {
                libc::madvise(base.wrapping_add(skip).cast_mut().cast(), len, libc::MADV_HUGEPAGE);
            }
        }
    }
    #[cfg(not(target_os = "linux"))]
    let _ = v;
}

/// A weight in [0, 1] as 32-bit fixed point, rounded down (1 maps to the largest value):
/// never decreasing in the weight.
fn fixed_point(w: f64) -> u32 {
    // Through i64 (one conversion instruction on x86-64, against a longer sequence for
    // u64); the clamp gives what the u64 route gave for every input, NaN included (0).
    ((w * 4_294_967_296.0) as i64).clamp(0, u32::MAX as i64) as u32
}

/// Asks the processor to start loading the cache line at `p` (a hint: nothing is read,
/// and no address can fault; no effect off x86-64).
#[inline(always)]
fn prefetch<T>(p: *const T) {
    #[cfg(target_arch = "x86_64")]
    // SAFETY: a prefetch reads nothing and cannot fault, whatever the address; SSE is part
    // of the x86-64 baseline.
    unsafe {
        std::arch::x86_64::_mm_prefetch::<{ std::arch::x86_64::_MM_HINT_T0 }>(p.cast());
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = p;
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

/// Union-find root with path halving.
fn find(parent: &mut [u32], mut x: u32) -> u32 {
    while parent[x as usize] != x {
        let p = parent[x as usize];
        parent[x as usize] = parent[p as usize];
        x = parent[x as usize];
    }
    x
}

/// The largest and the middle of three distinct ranks.
#[inline]
fn max_mid(a: u32, b: u32, c: u32) -> (u32, u32) {
    let hi = a.max(b).max(c);
    let mid = a.min(b).max(a.max(b).min(c));
    (hi, mid)
}

/// Sorts items whose keys are distinct. Up to 32 of them (a coboundary of the benchmark
/// graphs has 16 keys on average) each is written at its rank, the count of keys below
/// its own: no comparison decides a jump, where an insertion sort mispredicts about once
/// an item. Fewer than two return at once (the bit-row pass sorts one kept triangle per
/// component of an edge's apices, most often just one; returning before the 32-item
/// buffer is filled made that pass 2-10 % faster at N = 120).
fn sort_distinct<T: Copy, K: Ord + Copy>(v: &mut [T], key: impl Fn(T) -> K) {
    const MAX: usize = 32;
    if v.len() > MAX {
        v.sort_unstable_by_key(|&t| key(t));
        return;
    }
    let &[first, _, ..] = &*v else { return };
    let mut out = [first; MAX];
    for &t in v.iter() {
        let k = key(t);
        let rank = v.iter().map(|&u| (key(u) < k) as usize).sum::<usize>();
        out[rank % MAX] = t;
    }
    v.copy_from_slice(&out[..v.len()]);
}

/// Whether [`avx2`] can run here.
fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return avx2::available();
    #[cfg(not(target_arch = "x86_64"))]
    false
}

/// Triangle key: latest edge rank in the high half, second-latest in the low half.
#[inline]
fn key(hi: u32, mid: u32) -> u64 {
    ((hi as u64) << 32) | mid as u64
}

/// The working column of a reduction as two sorted lists whose sum mod 2 is the column:
/// the bulk, and the sum of the columns added since the bulk was last rebuilt. An added
/// column (a few to a few dozen keys) is merged into the short list only, and that list
/// into the bulk once it holds more than 1/[`RECENT_RATIO`] of the bulk's length, so an
/// addition no longer costs a pass over the whole working column. Both lists are read
/// from a moving head: the column's first key is the smaller head, equal heads cancelling.
#[derive(Debug, Default)]
struct WorkColumn {
    bulk: Vec<u64>,
    head: usize,
    recent: Vec<u64>,
    recent_head: usize,
    spare: Vec<u64>,
}

impl WorkColumn {
    /// Empties the column and returns the bulk, to be filled with a sorted column.
    fn start(&mut self) -> &mut Vec<u64> {
        self.head = 0;
        self.recent.clear();
        self.recent_head = 0;
        self.bulk.clear();
        &mut self.bulk
    }

    /// Number of keys held (pairs not yet cancelled counted twice).
    fn len(&self) -> usize {
        self.bulk.len() - self.head + self.recent.len() - self.recent_head
    }

    /// The column's first key, cancelling equal heads.
    fn first(&mut self) -> Option<u64> {
        loop {
            match (self.bulk.get(self.head), self.recent.get(self.recent_head)) {
                (Some(&x), Some(&y)) if x == y => {
                    self.head += 1;
                    self.recent_head += 1;
                }
                (Some(&x), Some(&y)) => return Some(x.min(y)),
                (Some(&x), None) => return Some(x),
                (None, Some(&y)) => return Some(y),
                (None, None) => return None,
            }
        }
    }

    /// The first key of this column plus `added` (which starts with this column's first
    /// key), looking at most 8 keys deep: the next pivot, for a prefetch.
    fn next_pivot(&self, added: &[u64]) -> u64 {
        let (b, r) = (&self.bulk[self.head..], &self.recent[self.recent_head..]);
        let at = |v: &[u64], i: usize| v.get(i).copied().unwrap_or(u64::MAX);
        let (mut i, mut j, mut k) = (0, 0, 0);
        for _ in 0..8 {
            let (x, y, z) = (at(b, i), at(r, j), at(added, k));
            let m = x.min(y).min(z);
            let (ex, ey, ez) = (x == m, y == m, z == m);
            i += ex as usize;
            j += ey as usize;
            k += ez as usize;
            if (ex as usize + ey as usize + ez as usize) & 1 == 1 || m == u64::MAX {
                return m;
            }
        }
        at(b, i).min(at(r, j)).min(at(added, k))
    }

    /// Adds (mod 2) a sorted column that starts with this column's first key, which
    /// cancels.
    fn add(&mut self, added: &[u64]) {
        let t = added[0];
        if self.bulk.get(self.head) == Some(&t) {
            self.head += 1;
        } else {
            self.recent_head += 1;
        }
        merge_mod2(&self.recent[self.recent_head..], &added[1..], &mut self.spare);
        std::mem::swap(&mut self.recent, &mut self.spare);
        self.recent_head = 0;
        if self.recent.len() * RECENT_RATIO > self.bulk.len() - self.head {
            merge_mod2(&self.bulk[self.head..], &self.recent, &mut self.spare);
            std::mem::swap(&mut self.bulk, &mut self.spare);
            self.head = 0;
            self.recent.clear();
        }
    }

    /// The column as one sorted list, pairs cancelled.
    fn finish(&mut self) -> &mut Vec<u64> {
        if self.head > 0 || self.recent_head < self.recent.len() {
            merge_mod2(&self.bulk[self.head..], &self.recent[self.recent_head..], &mut self.spare);
            std::mem::swap(&mut self.bulk, &mut self.spare);
            self.head = 0;
            self.recent.clear();
            self.recent_head = 0;
        }
        &mut self.bulk
    }
}

/// A radix heap of triangle keys (Ahuja, Mehlhorn, Orlin & Tarjan 1990). It relies on the
/// keys being monotone, which the reduction guarantees: every key pushed is at least the
/// last pivot popped (an added column starts at that pivot). Bucket b holds the keys whose
/// highest bit differing from `last` is bit b − 1, so bucket 0 holds the copies of `last`
/// and the mod-2 cancellation is the parity of its length. A push is O(1); a pop moves the
/// keys of one bucket into lower ones.
#[derive(Debug, Default)]
struct RadixHeap {
    last: u64,
    buckets: Vec<Vec<u64>>,
}

impl RadixHeap {
    /// Empties the heap for keys of at least `floor`.
    fn reset(&mut self, floor: u64) {
        if self.buckets.is_empty() {
            self.buckets.resize_with(65, Vec::new);
        }
        for b in &mut self.buckets {
            b.clear();
        }
        self.last = floor;
    }

    #[inline]
    fn bucket(&self, x: u64) -> usize {
        (64 - (x ^ self.last).leading_zeros()) as usize
    }

    #[inline]
    fn push(&mut self, x: u64) {
        debug_assert!(x >= self.last, "radix heap keys must not decrease");
        let b = self.bucket(x);
        self.buckets[b].push(x);
    }

    /// Removes the smallest key that occurs an odd number of times, with all its copies
    /// and every smaller key (those occur an even number of times), and returns it.
    fn pop_odd(&mut self) -> Option<u64> {
        loop {
            if self.buckets[0].is_empty() {
                let i = (1..self.buckets.len()).find(|&i| !self.buckets[i].is_empty())?;
                let mut keys = std::mem::take(&mut self.buckets[i]);
                self.last = keys.iter().copied().min().expect("bucket is not empty");
                // All of them share `last`'s bits from b − 1 up: they land below i.
                for &x in &keys {
                    let b = self.bucket(x);
                    self.buckets[b].push(x);
                }
                keys.clear();
                self.buckets[i] = keys;
            }
            let copies = self.buckets[0].len();
            self.buckets[0].clear();
            if copies % 2 == 1 {
                return Some(self.last);
            }
        }
    }

    /// Appends every remaining key that occurs an odd number of times to `out`, sorted,
    /// and empties the heap.
    fn drain_mod2(&mut self, out: &mut Vec<u64>) {
        let from = out.len();
        for b in &mut self.buckets {
            out.append(b);
        }
        out[from..].sort_unstable();
        let mut k = from;
        let mut i = from;
        while i < out.len() {
            if i + 1 < out.len() && out[i] == out[i + 1] {
                i += 2;
            } else {
                out[k] = out[i];
                k += 1;
                i += 1;
            }
        }
        out.truncate(k);
    }
}

/// `out` = the sorted keys in exactly one of the sorted, duplicate-free `a` and `b` (their
/// sum mod 2). Branch-free: the smaller head is written every step, and kept unless the
/// heads were equal; from both ends at once while both inputs last.
fn merge_mod2(a: &[u64], b: &[u64], out: &mut Vec<u64>) {
    out.clear();
    let (long, short) = if a.len() >= b.len() { (a, b) } else { (b, a) };
    if long.len() >= GALLOP_RATIO * short.len() {
        // Each short key's place found by galloping, the runs between copied whole.
        let mut i = 0;
        for &y in short {
            let mut step = 1;
            while i + step < long.len() && long[i + step] < y {
                step *= 2;
            }
            let lo = i + step / 2;
            let hi = (i + step).min(long.len());
            let k = lo + long[lo..hi].partition_point(|&x| x < y);
            out.extend_from_slice(&long[i..k]);
            if k < long.len() && long[k] == y {
                i = k + 1;
            } else {
                out.push(y);
                i = k;
            }
        }
        out.extend_from_slice(&long[i..]);
        return;
    }
    // Into the buffer's spare capacity, not zero-filled first (builds alternated: reduction
    // at N = 1,000 uniform 1.899 -> 1.786 ms, smooth 0.185 -> 0.176; N = 20,000 uniform
    // 136.8 -> 132.9, smooth 20.28 -> 19.96; N = 100,000 uniform 822 -> 811).
    let total = a.len() + b.len();
    out.reserve(total);
    let kept = merge_both_ends(a, b, &mut out.spare_capacity_mut()[..total]);
    // SAFETY: `merge_both_ends` has written the first `kept` items.
    unsafe { out.set_len(kept) };
}

/// The merge of [`merge_mod2`] into `out` (of the inputs' total length, uninitialised);
/// returns the number of keys kept, at the front, all of them written. From both ends at
/// once: the smallest remaining key goes to the front, the largest to the back, two
/// independent chains of loads and compares instead of one (each step of a branch-free
/// merge waits for the previous one's compare). While both inputs have two keys left the
/// two ends cannot take the same key, and the output written at either end is at most
/// what was read there, so the ends cannot meet. On a slice: written through the `&mut
/// Vec`, every step reloaded the vector's address and length. The two-ended loop indexes
/// without bounds checks: the six checks of a step and the lengths they compare with,
/// spilled to the stack, were much of the loop (builds alternated: N = 20,000 reduction
/// uniform 142.1 -> 137.3 ms, smooth 21.0 -> 20.5; N = 100,000 uniform 866 -> 840; N =
/// 1,000 uniform 1.99 -> 1.92).
fn merge_both_ends(a: &[u64], b: &[u64], out: &mut [MaybeUninit<u64>]) -> usize {
    let total = out.len();
    let (mut i, mut j, mut k) = (0, 0, 0);
    let (mut ia, mut jb, mut kb) = (a.len(), b.len(), total);
    assert_eq!(out.len(), a.len() + b.len(), "the output holds both inputs");
    while i + 2 <= ia && j + 2 <= jb {
        // SAFETY: i + 2 <= ia <= a.len() and j + 2 <= jb <= b.len(), so i, ia − 1, j and
        // jb − 1 are in bounds. The front has written at most what it read (k <= i + j)
        // and so has the back (total − kb <= (a.len() − ia) + (b.len() − jb)); with total
        // = a.len() + b.len() (asserted), kb >= ia + jb > i + j >= k, so k and kb − 1 lie
        // in 0..total.
        let (x, y) = unsafe { (*a.get_unchecked(i), *b.get_unchecked(j)) };
        unsafe { *out.get_unchecked_mut(k) = MaybeUninit::new(x.min(y)) };
        k += (x != y) as usize;
        i += (x <= y) as usize;
        j += (y <= x) as usize;
        let (x, y) = unsafe { (*a.get_unchecked(ia - 1), *b.get_unchecked(jb - 1)) };
        unsafe { *out.get_unchecked_mut(kb - 1) = MaybeUninit::new(x.max(y)) };
        kb -= (x != y) as usize;
        ia -= (x >= y) as usize;
        jb -= (y >= x) as usize;
    }
    // The middle, then the back part moved down behind it.
    while i < ia && j < jb {
        let (x, y) = (a[i], b[j]);
        out[k] = MaybeUninit::new(x.min(y));
        k += (x != y) as usize;
        i += (x <= y) as usize;
        j += (y <= x) as usize;
    }
    for rest in [&a[i..ia], &b[j..jb]] {
        out[k..k + rest.len()].write_copy_of_slice(rest);
        k += rest.len();
    }
    out.copy_within(kb..total, k);
    k + total - kb
}

/// The arcs of the undirected edges `ends` (in rank order) on `n` vertices, by source:
/// `start` gets the row offsets (see [`row_starts`]) and `out[start[v]..start[v + 1]]` the
/// arcs out of v, each as `target << 32 | rank`, in rank order. `fill` is scratch.
fn scatter_arcs(ends: &[[u32; 2]], n: usize, start: &mut Vec<u32>, fill: &mut Vec<u32>, out: &mut Vec<u64>) {
    row_starts(start, ends, n);
    make_room(out, 2 * ends.len() + ROW_PAD).resize(2 * ends.len() + ROW_PAD, 0);
    fill.clear();
    fill.extend_from_slice(&start[..n]);
    // Slices: written through a `&mut Vec`, every step reloads its address.
    let (fill, out) = (&mut fill[..], &mut out[..]);
    for (r, &[a, b]) in ends.iter().enumerate() {
        for (src, tgt) in [(a, b), (b, a)] {
            let slot = fill[src as usize] as usize;
            fill[src as usize] += 1;
            out[slot] = (tgt as u64) << 32 | r as u64;
        }
    }
}

/// Compressed-row offsets of the undirected edges `ends` on `n` vertices: `start[v]..start[v + 1]`
/// holds the arcs out of `v`.
fn row_starts(start: &mut Vec<u32>, ends: &[[u32; 2]], n: usize) {
    start.clear();
    start.resize(n + 1, 0);
    for &[a, b] in ends {
        start[a as usize + 1] += 1;
        start[b as usize + 1] += 1;
    }
    for v in 0..n {
        start[v + 1] += start[v];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn make_room_empties_the_buffer_and_grows_it_for_any_size() {
        let mut v = vec![1u64, 2, 3];
        assert!(make_room(&mut v, 2).is_empty() && v.capacity() >= 3);
        // Large enough to be advised to use huge pages.
        let big = 2 * HUGE_PAGE_MIN_BYTES / 8;
        make_room(&mut v, big).resize(big, 7);
        assert!(v.capacity() >= big && v.iter().all(|&x| x == 7));
        grow_advised(&mut v, big);
        assert!(v.capacity() >= 2 * big && v.len() == big && v[big - 1] == 7);
        v.extend(std::iter::repeat_n(8, big));
        assert!(v[big - 1] == 7 && v[big] == 8 && v.len() == 2 * big);
    }

    #[test]
    fn max_mid_of_every_order() {
        for (a, b, c) in [(1, 2, 3), (1, 3, 2), (2, 1, 3), (2, 3, 1), (3, 1, 2), (3, 2, 1)] {
            assert_eq!(max_mid(a, b, c), (3, 2));
        }
    }

    #[test]
    fn sort_distinct_orders_every_length_on_both_sides_of_the_rank_sort() {
        let mut rng = crate::generate::SplitMix64::new(11);
        for len in 0..=70 {
            // Keys close together (at most one gap) and far apart.
            for bound in [len as u64 + 1, 1 << 40] {
                let mut keys: Vec<u64> = Vec::new();
                while keys.len() < len {
                    let k = rng.below(bound);
                    if !keys.contains(&k) {
                        keys.push(k);
                    }
                }
                let mut expected = keys.clone();
                expected.sort_unstable();
                sort_distinct(&mut keys, |k| k);
                assert_eq!(keys, expected, "{len} keys below {bound}");
                // Items carried along with their key.
                let mut items: Vec<(u64, usize)> = expected.iter().rev().map(|&k| (k, k as usize % 7)).collect();
                sort_distinct(&mut items, |t| t.0);
                assert!(items.iter().map(|t| t.0).eq(expected.iter().copied()));
                assert!(items.iter().all(|t| t.1 == t.0 as usize % 7));
            }
        }
    }

    #[test]
    fn merge_mod2_drops_common_keys() {
        let mut out = Vec::new();
        merge_mod2(&[1, 3, 4, 8], &[2, 3, 8, 9, 10], &mut out);
        assert_eq!(out, vec![1, 2, 4, 9, 10]);
        merge_mod2(&[], &[5], &mut out);
        assert_eq!(out, vec![5]);
        merge_mod2(&[5, 6], &[5, 6], &mut out);
        assert!(out.is_empty());
        // Long against short (the galloping path) and alike (the merge from both ends),
        // against a set's symmetric difference.
        let mut rng = crate::generate::SplitMix64::new(5);
        let mut sizes = vec![(500, 3), (3, 500), (200, 25), (64, 1), (1000, 0), (40, 40)];
        // Every pair of short lengths, and lengths on both sides of the galloping ratio,
        // from a small range (many common keys) and a large one (few).
        sizes.extend((0..12).flat_map(|x| (0..12).map(move |y| (x, y))));
        sizes.extend([(56, 7), (57, 7), (63, 8), (100, 13), (13, 100), (300, 290)]);
        for (la, lb) in sizes {
            for range in [2000, (la + lb).max(1) as u64] {
                let mut set = |len: usize| {
                    let mut v: Vec<u64> = (0..len).map(|_| rng.below(range)).collect();
                    v.sort_unstable();
                    v.dedup();
                    v
                };
                let (a, b) = (set(la), set(lb));
                let (sa, sb): (std::collections::BTreeSet<u64>, std::collections::BTreeSet<u64>) =
                    (a.iter().copied().collect(), b.iter().copied().collect());
                let expected: Vec<u64> = sa.symmetric_difference(&sb).copied().collect();
                merge_mod2(&a, &b, &mut out);
                assert_eq!(out, expected, "lengths {la}, {lb}, keys below {range}");
            }
        }
    }

    #[test]
    fn work_column_adds_mod_2_like_a_set() {
        // Columns of many lengths, each reduced by additions that start at its first key
        // (as in a reduction); the first key is checked against a set after every step and
        // the whole column at the end: short additions stay in the recent list, long ones
        // make it flush into the bulk, and keys common to both lists cancel at the heads
        // and in the final merge. The next-pivot hint is checked against the set too.
        let mut rng = crate::generate::SplitMix64::new(11);
        let mut w = WorkColumn::default();
        let mut hints = [0usize; 2];
        for (len, range) in [(0, 10), (1, 10), (5, 40), (60, 200), (300, 400), (2000, 100_000)] {
            let mut v: Vec<u64> = (0..len).map(|_| rng.below(range)).collect();
            v.sort_unstable();
            v.dedup();
            let mut set: std::collections::BTreeSet<u64> = v.iter().copied().collect();
            w.start().extend_from_slice(&v);
            for step in 0..200 {
                assert_eq!(w.first(), set.first().copied(), "length {len}, step {step}");
                let Some(t) = w.first() else { break };
                let extra = [0, 1, 3, 12, 80][step % 5];
                let mut added: Vec<u64> = (0..extra).map(|_| t + 1 + rng.below(range)).collect();
                added.push(t);
                added.sort_unstable();
                added.dedup();
                // The prefetch hint: never past the true next pivot, and that pivot
                // unless more than 7 pairs cancel before it.
                let hint = w.next_pivot(&added);
                w.add(&added);
                for &x in &added {
                    if !set.remove(&x) {
                        set.insert(x);
                    }
                }
                let next = set.first().copied().unwrap_or(u64::MAX);
                assert!(hint <= next, "length {len}, step {step}");
                hints[(hint == next) as usize] += 1;
            }
            let expected: Vec<u64> = set.into_iter().collect();
            assert_eq!(*w.finish(), expected, "length {len}");
        }
        // (Here 800 of 801 hints are exact.)
        assert!(hints[0] * 100 <= hints[0] + hints[1], "exact hints {} of {}", hints[1], hints[0] + hints[1]);
    }

    #[test]
    fn radix_heap_pops_odd_keys_in_order_and_drains_mod_2() {
        let mut h = RadixHeap::default();
        h.reset(3);
        for x in [5u64, 3, 3, 3, 7, 5, 1 << 40, 9, 9, 9] {
            h.push(x);
        }
        assert_eq!(h.pop_odd(), Some(3));
        assert_eq!(h.pop_odd(), Some(7));
        h.push(8);
        h.push(1 << 40);
        let mut out = vec![1];
        h.drain_mod2(&mut out);
        assert_eq!(out, vec![1, 8, 9]);
        assert_eq!(h.pop_odd(), None);
    }

    #[test]
    fn sort_ids_is_stable_and_sorts_by_key() {
        let mut rng = crate::generate::SplitMix64::new(3);
        // Lengths for every digit width: 8 bits, 12 bits (top 24), 11 bits.
        for len in [0, 1, 5, 300, 70_000, 600_000] {
            // Few distinct keys at every bit position; long runs of equal high halves with
            // random low halves; negated weight bits with the coarse key of `load`, for
            // weights with many ties and for weights closer than the fixed point resolves.
            for family in 0..4 {
                let mut key = || match family {
                    0 => rng.below(50) << (rng.below(4) * 16),
                    1 => (rng.below(8) << 32) | rng.below(1 << 32),
                    2 => !((rng.below(1000) as f64 / 999.0 + 0.0).to_bits()),
                    _ => !((0.5 + rng.below(1 << 12) as f64 * 2f64.powi(-40) + 0.0).to_bits()),
                };
                let keys: Vec<u64> = (0..len).map(|_| key()).collect();
                let coarse = |k: usize| match family {
                    0 | 1 => (keys[k] >> 32) as u32,
                    _ => !fixed_point(f64::from_bits(!keys[k])),
                };
                let mut expected: Vec<(u64, u32)> = keys.iter().enumerate().map(|(k, &x)| (x, k as u32)).collect();
                expected.sort_unstable();
                let mut ids = Vec::new();
                sort_ids(len, coarse, |k| keys[k], &mut ids, &mut Vec::new(), &mut Vec::new());
                let got: Vec<(u64, u32)> = ids.iter().map(|&x| (keys[x as u32 as usize], x as u32)).collect();
                assert_eq!(got, expected, "length {len}, family {family}");
            }
        }
    }

    fn geometric(
        n: usize,
        degree: f64,
        kind: crate::generate::WeightKind,
        seed: u64,
    ) -> crate::generate::GeometricGraph {
        crate::generate::random_geometric_graph(n, degree, kind, seed)
    }

    /// Triangles of a graph, by brute force over an edge set.
    fn triangle_count(g: &crate::generate::GeometricGraph) -> u64 {
        let mut nbrs = vec![std::collections::BTreeSet::new(); g.nodes];
        for (&i, &j) in g.i.iter().zip(&g.j) {
            nbrs[i as usize].insert(j);
            nbrs[j as usize].insert(i);
        }
        let mut count = 0;
        for (&i, &j) in g.i.iter().zip(&g.j) {
            count += nbrs[i as usize].intersection(&nbrs[j as usize]).count() as u64;
        }
        count / 3
    }

    #[test]
    fn the_sampled_column_share_is_near_the_counted_one_and_routes_the_benchmark_kinds() {
        use crate::generate::WeightKind;
        for (kind, takes_rank_pass) in [(WeightKind::Smooth, false), (WeightKind::Uniform, true)] {
            let g = geometric(1000, 28.0, kind, 7);
            // The walk for every graph: its stats count the columns that were needed.
            let mut ws =
                Workspace { tuning: Tuning { prune_max_nodes: 0, ..Tuning::default() }, ..Workspace::default() };
            let s = ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap().stats;
            let outside = (g.w.len() - s.forest_edges) as f64;
            let counted = (outside - s.apparent_pairs as f64) / outside;
            // The workspace still holds this graph's rows and forest.
            let sampled = ws.column_share();
            assert!((sampled - counted).abs() < 0.04, "{kind:?}: sampled {sampled}, counted {counted}");
            assert_eq!(sampled >= PRUNE_SHARE_MIN, takes_rank_pass, "{kind:?}: {sampled}");
            let d = Workspace::new().compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
            assert_eq!(d.stats.triangles.is_some(), takes_rank_pass);
        }
    }

    #[test]
    fn every_vertex_order_and_column_representation_gives_the_same_pairs() {
        use crate::generate::WeightKind;
        let keep = PersistenceOptions { keep_zero_length: true };
        // (relabel_min_nodes, heap_switch_len, bitset_max_nodes, prune_max_nodes); the
        // last path also without the AVX2 enumeration.
        let paths = [
            (usize::MAX, HEAP_SWITCH_LEN, 0, 0),
            (0, HEAP_SWITCH_LEN, 0, 0),
            (0, 0, 0, 0),
            (usize::MAX, usize::MAX, 0, 0),
            (0, 8, 0, 0),
            (usize::MAX, HEAP_SWITCH_LEN, usize::MAX, 0),
            (0, 0, usize::MAX, 0),
            (usize::MAX, HEAP_SWITCH_LEN, 0, usize::MAX),
            (0, 0, 0, usize::MAX),
            (usize::MAX, HEAP_SWITCH_LEN, usize::MAX, usize::MAX),
            (0, usize::MAX, usize::MAX, usize::MAX),
            (usize::MAX, HEAP_SWITCH_LEN, 0, 0),
        ];
        for (n, degree, kind, seed) in [
            (250, 28.0, WeightKind::Uniform, 1),
            (250, 28.0, WeightKind::Smooth, 2),
            (5000, 12.0, WeightKind::Uniform, 3),
        ] {
            let g = geometric(n, degree, kind, seed);
            let mut results = Vec::new();
            for (k, (relabel_min_nodes, heap_switch_len, bitset_max_nodes, prune_max_nodes)) in
                paths.into_iter().enumerate()
            {
                let simd = k + 1 < paths.len();
                // The rank-order pass wherever the size allows it, whatever the columns.
                let prune_share_min = if prune_max_nodes == usize::MAX { 0.0 } else { PRUNE_SHARE_MIN };
                let tuning = Tuning {
                    relabel_min_nodes,
                    heap_switch_len,
                    bitset_max_nodes,
                    prune_max_nodes,
                    prune_share_min,
                    simd,
                };
                let mut ws = Workspace { tuning, ..Workspace::default() };
                let d = ws.compute(g.as_ref(), &keep).unwrap();
                // The workspace, reused, gives the same again.
                assert_eq!(ws.compute(g.as_ref(), &keep).unwrap(), d);
                results.push(d);
            }
            let long = results[0].stats.column_additions;
            assert!(long > 0 && results.iter().all(|d| d.bars == results[0].bars), "n = {n} seed {seed}");
            // Pruning changes the columns, not the pairs: the same additions, fewer keys.
            let (full, pruned) = (results[0].stats, results[7].stats);
            assert_eq!(full.column_additions, pruned.column_additions);
            // Only the rank-order passes list the triangles, and count them right.
            let truth = triangle_count(&g);
            assert_eq!(
                (full.triangles, pruned.triangles, results[9].stats.triangles),
                (None, Some(truth), Some(truth))
            );
            assert!(pruned.merged_entries < full.merged_entries, "{full:?} {pruned:?}");
            // Coboundaries written out by the bit-row pass (n <= 256): the same additions.
            assert_eq!(results[9].stats.column_additions, full.column_additions);
        }
    }

    #[test]
    fn the_avx2_walk_finds_the_scalar_walks_apparent_partners() {
        if !simd_available() {
            eprintln!("no AVX2 on this processor: nothing to compare");
            return;
        }
        // Degree 6 makes rows shorter than a block of eight steps, degree 90 rows of about
        // 90 arcs, so walks past one block.
        for (n, degree, kind, seed) in [
            (3000, 6.0, crate::generate::WeightKind::Uniform, 4),
            (3000, 28.0, crate::generate::WeightKind::Uniform, 5),
            (3000, 28.0, crate::generate::WeightKind::Smooth, 7),
            (1500, 90.0, crate::generate::WeightKind::Uniform, 6),
        ] {
            let g = geometric(n, degree, kind, seed);
            let partners = |simd: bool| {
                let tuning = Tuning { prune_max_nodes: 0, simd, ..Tuning::default() };
                let mut ws = Workspace { tuning, ..Workspace::default() };
                let d = ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
                assert_eq!(d.stats.triangles, None, "the walk ran");
                (ws.by_rank_best, d.stats.apparent_pairs)
            };
            let (scalar, simd) = (partners(false), partners(true));
            assert!(scalar.1 > 0 && scalar.0.len() == g.i.len());
            assert_eq!(simd, scalar, "n = {n}, degree {degree}");
        }
    }

    #[test]
    fn the_avx2_enumeration_gives_the_scalar_coboundaries() {
        if !simd_available() {
            eprintln!("no AVX2 on this processor: nothing to compare");
            return;
        }
        // Mean degree 28, the benchmarks' (coboundaries of some 16 keys), and 90, whose
        // rows of about 90 neighbours and coboundaries beyond 64 keys take the long sort.
        for (n, degree, seed) in [(3000, 28.0, 5), (1500, 90.0, 6)] {
            let g = geometric(n, degree, crate::generate::WeightKind::Uniform, seed);
            let mut ws = Workspace::new();
            ws.compute(g.as_ref(), &PersistenceOptions::default()).unwrap();
            assert_eq!(ws.words, 0);
            let (mut scalar, mut simd, mut order) = (Vec::new(), Vec::new(), Vec::new());
            let mut longest = 0;
            for r in 0..ws.ends.len() as u32 {
                ws.avx2 = false;
                scalar.clear();
                ws.sorted_cofacets(r, &mut scalar, &mut order);
                ws.avx2 = true;
                // Appended after what the buffer holds already.
                simd.clear();
                simd.push(7);
                ws.sorted_cofacets(r, &mut simd, &mut order);
                assert_eq!(simd[0], 7);
                assert_eq!(&simd[1..], &scalar[..], "edge of rank {r}, n = {n}");
                longest = longest.max(scalar.len());
            }
            assert!(longest > if degree > 50.0 { 64 } else { 8 }, "longest coboundary {longest}");
        }
    }

    #[test]
    fn a_duplicate_is_reported_alike_in_every_vertex_order() {
        let g = geometric(5000, 8.0, crate::generate::WeightKind::Uniform, 4);
        let (mut i, mut j, mut w) = (g.i.clone(), g.j.clone(), g.w.clone());
        for k in [4000, 17, 9000] {
            i.push(g.j[k]);
            j.push(g.i[k]);
            w.push(0.5);
        }
        let graph = GraphRef::new(g.nodes, &i, &j, &w);
        let errors: Vec<String> = [0, usize::MAX]
            .into_iter()
            .map(|relabel_min_nodes| {
                let mut ws =
                    Workspace { tuning: Tuning { relabel_min_nodes, ..Tuning::default() }, ..Workspace::default() };
                ws.compute(graph, &PersistenceOptions::default()).unwrap_err().to_string()
            })
            .collect();
        assert_eq!(errors[0], errors[1]);
    }
}
