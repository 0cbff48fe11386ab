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
//! # The steps (named as in Ripser, Bauer 2021), one module each
//!
//! 1. `sort`: validate the graph and sort the edges into ranks.
//! 2. `h0`: Kruskal's union-find over the edges in rank order gives the H0 bars and the
//!    maximum spanning forest, whose edges' dimension-1 columns are *cleared* (zero).
//! 3. `adjacency`: vertex labels (depth-first order of the forest for large graphs, for
//!    locality) and the adjacency rows, by rank and by neighbour.
//! 4. The pairs that need no column. `apparent`: each edge's *apparent pair*, the
//!    earliest triangle whose latest edge it is, found by a walk over the rows. Small and
//!    mid-sized graphs with many columns take `rank_pass` instead, which also leaves the
//!    *positive triangles* out of every column and writes the coboundaries out, sorted.
//! 5. `reduce`: the cohomology reduction of the remaining columns, latest edge first,
//!    with emergent pairs, then the H1 bars; the working column, the merges and the
//!    triangle keys are in `column`.
//!
//! `memory` holds the buffer helpers (huge pages, prefetch), `avx2` the vector forms of
//! the walk and of the coboundary enumeration (x86-64, detected at run time). The
//! workspace keeps every buffer from one graph to the next.

mod adjacency;
mod apparent;
#[cfg(target_arch = "x86_64")]
mod avx2;
mod column;
mod h0;
mod memory;
mod rank_pass;
mod reduce;
mod sort;
#[cfg(test)]
mod tests;

use std::time::Instant;

use crate::error::{Error, Result};
use adjacency::{Adjacency, BITSET_MAX_NODES, RELABEL_MIN_NODES};
use apparent::ApparentWalk;
use h0::Forest;
use rank_pass::{Coboundaries, PRUNE_ALWAYS_MAX_NODES, PRUNE_MAX_NODES, PRUNE_SHARE_MIN, RankPass};
use reduce::{DenseReduction, HEAP_SWITCH_LEN, Reduction};
use sort::{RankedEdges, SortScratch};

/// "No value" in the per-rank and per-vertex arrays.
const NONE: u32 = u32::MAX;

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
    #[inline]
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

/// Seconds spent in each step of one computation ([`Workspace::compute_timed`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Validating and sorting the edges, the vertex order and the adjacency rows.
    pub load: f64,
    /// H0 and the maximum spanning forest.
    pub h0: f64,
    /// The apparent pairs (the walk, or the rank-order pass with its positive triangles
    /// and coboundaries).
    pub pairs: f64,
    /// The H1 reduction and the H1 bars.
    pub reduction: f64,
}

impl PhaseTimes {
    /// The four times in the order load, H0, pairs, reduction.
    pub fn to_array(&self) -> [f64; 4] {
        [self.load, self.h0, self.pairs, self.reduction]
    }

    /// The whole computation.
    pub fn total(&self) -> f64 {
        self.to_array().iter().sum()
    }
}

/// A step of the computation, for [`PhaseTimes`].
#[derive(Debug, Clone, Copy)]
enum Phase {
    /// Validating and sorting the edges, or the vertex order and the rows.
    Load,
    /// H0 and the forest.
    H0,
    /// The apparent pairs.
    Pairs,
    /// The H1 reduction and bars.
    Reduction,
}

/// Switch points between equivalent code paths (the constants of the step modules; tests
/// move them to check that every path gives the same diagram).
#[derive(Debug, Clone, Copy)]
struct Tuning {
    /// Graphs with at least this many nodes get vertex labels in forest order.
    relabel_min_nodes: usize,
    /// A working column longer than this is finished with a radix heap.
    heap_switch_len: usize,
    /// Graphs with at most this many nodes (and at most [`BITSET_MAX_NODES`]) get bit rows.
    bitset_max_nodes: usize,
    /// Graphs with at most this many nodes may take the rank-order pass.
    prune_max_nodes: usize,
    /// The sampled share of columns from which a mid-sized graph takes the rank-order pass.
    prune_share_min: f64,
    /// Whether the AVX2 walk and coboundary enumeration are used where the processor has
    /// them.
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

/// Scratch buffers reused across graphs (no allocation per graph once warm), one struct
/// per step of the computation.
#[derive(Default)]
pub struct Workspace {
    /// The switch points between code paths.
    tuning: Tuning,
    /// Step 1's result: the edges in rank order.
    edges: RankedEdges,
    /// Step 1's scratch.
    sort: SortScratch,
    /// Step 2's result: the maximum spanning forest.
    forest: Forest,
    /// Step 3's result: vertex labels and adjacency rows.
    rows: Adjacency,
    /// Step 4 by the walk: the apparent partners.
    walk: ApparentWalk,
    /// Step 4 by the rank-order pass: its scratch.
    rank_pass: RankPass,
    /// Step 4 by the rank-order pass: the coboundaries it writes out, for step 5.
    cob: Coboundaries,
    /// Step 5: the pivot slots and the reduction over triangle keys.
    reduction: Reduction,
    /// Step 5 after the rank-order pass: the reduction over triangle ids.
    dense: DenseReduction,
}

impl std::fmt::Debug for Workspace {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Workspace").field("edges", &self.edges.id.len()).finish_non_exhaustive()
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
        self.run(graph, options, |_| {})
    }

    /// Like [`Workspace::compute`], also returning the seconds spent in each step. For
    /// benchmarks.
    pub fn compute_timed(
        &mut self,
        graph: GraphRef<'_>,
        options: &PersistenceOptions,
    ) -> Result<(Diagram, PhaseTimes)> {
        let mut times = PhaseTimes::default();
        let mut since = Instant::now();
        let diagram = self.run(graph, options, |phase| {
            let now = Instant::now();
            let seconds = (now - since).as_secs_f64();
            since = now;
            *match phase {
                Phase::Load => &mut times.load,
                Phase::H0 => &mut times.h0,
                Phase::Pairs => &mut times.pairs,
                Phase::Reduction => &mut times.reduction,
            } += seconds;
        })?;
        Ok((diagram, times))
    }

    /// The algorithm; `lap` is called at the end of each step.
    fn run(
        &mut self,
        graph: GraphRef<'_>,
        options: &PersistenceOptions,
        mut lap: impl FnMut(Phase),
    ) -> Result<Diagram> {
        let n = graph.nodes;
        let tuning = self.tuning;
        // 1. Check the graph; the edges in rank order.
        self.edges.load(graph, &mut self.sort)?;
        lap(Phase::Load);
        // 2. H0, and the forest whose edges' columns are cleared.
        let mut d = Diagram { nodes: n, edges: graph.edges(), ..Default::default() };
        let relabel = n >= tuning.relabel_min_nodes;
        self.forest.reduce_h0(&self.edges, relabel, &mut d, options);
        lap(Phase::H0);
        // 3. Vertex labels and adjacency rows.
        self.rows.lay_out(n, relabel, tuning.bitset_max_nodes, &self.edges, &self.forest.edges)?;
        lap(Phase::Load);
        // 4. The pairs that need no column.
        self.cob.written = false;
        if self.takes_rank_pass(n) {
            self.reduction.empty_slots(&self.rows.ends);
            let slots = &mut self.reduction.slots;
            self.rank_pass.run(&self.rows, &self.forest.in_forest, slots, &mut self.cob, &mut d.stats);
        } else {
            let (walk, rows) = (&mut self.walk, &self.rows);
            d.stats.apparent_pairs = walk.walk(rows, tuning.simd && simd_available());
            self.reduction.slots_from_walk(&rows.ends, &walk.partner);
        }
        apparent::apparent_bars(&self.reduction.slots, &self.edges, &mut d, options);
        lap(Phase::Pairs);
        // 5. The H1 reduction of the remaining columns.
        if self.cob.written {
            let (slots, finished) = (&self.reduction.slots, &mut self.reduction.finished);
            self.dense.run(&self.forest.in_forest, slots, &mut self.cob, finished, &mut d.stats);
        } else {
            let simd = tuning.simd && simd_available();
            let forest = &self.forest.in_forest;
            self.reduction.run(&self.rows, forest, tuning.heap_switch_len, simd, &mut d.stats);
        }
        reduce::h1_bars(&self.reduction.finished, &self.edges, &mut d, options);
        lap(Phase::Reduction);
        Ok(d)
    }

    /// Whether the graph takes the rank-order pass rather than the walk: small graphs
    /// always, mid-sized ones if a sample of their edges shows many columns to reduce (see
    /// [`PRUNE_MAX_NODES`]).
    fn takes_rank_pass(&mut self, n: usize) -> bool {
        let t = self.tuning;
        n <= t.prune_max_nodes
            && (self.rows.bit_words > 0
                || n <= PRUNE_ALWAYS_MAX_NODES
                || self.walk.column_share(&self.rows, &self.forest.in_forest) >= t.prune_share_min)
    }
}

/// Whether [`avx2`] can run here.
pub(crate) fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    return avx2::available();
    #[cfg(not(target_arch = "x86_64"))]
    false
}
