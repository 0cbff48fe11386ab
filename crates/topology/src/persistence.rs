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
//! 1. Sort the edges (step 2 above) and build sorted adjacency rows by two counting sorts;
//!    duplicates show up as equal neighbours in a row.
//! 2. H0 by Kruskal: a union-find over the edges in rank order; an edge joining two
//!    components kills the younger one (the component whose oldest vertex has the larger
//!    id: the elder rule, exactly what the standard reduction pairs). These forest edges are
//!    *cleared*: their coboundary columns are zero in dimension 1 and are never built.
//! 3. Triangles are enumerated once by merging sorted neighbour lists. Each triangle
//!    proposes itself to its latest edge; an edge that receives at least one proposal forms
//!    an *apparent pair* with the earliest proposer (zero length: both enter at that edge's
//!    weight). One pass, no reduction.
//! 4. The other edges' coboundary columns are reduced in cohomology (Ripser's
//!    anti-transposed reduction), from the latest edge to the earliest. A column whose
//!    first cofacet is nobody's pivot is an *emergent pair* and needs no addition.
//!    Otherwise the column is reduced with a binary heap of triangle keys. An apparent
//!    edge's coboundary is recomputed from the adjacency rows whenever it is added, never
//!    stored; the reduced columns of the other pivots (a few per cent of the edges) are
//!    kept, sorted, so adding one is a copy rather than a re-enumeration of a whole
//!    reduction-matrix column.

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

use crate::error::{Error, Result};

/// "No value" in the per-rank arrays.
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
    /// Triangles of the flag complex.
    pub triangles: u64,
    /// Connected components (essential H0 bars).
    pub components: usize,
    /// Edges of the maximum spanning forest (cleared columns).
    pub forest_edges: usize,
    /// Apparent pairs (zero-length edge–triangle pairs found in the triangle pass).
    pub apparent_pairs: usize,
    /// Columns whose unreduced pivot was free (no addition needed).
    pub emergent_pairs: usize,
    /// Columns that needed at least one addition.
    pub reduced_columns: usize,
    /// Column additions performed by those reductions.
    pub column_additions: u64,
    /// Essential H1 classes.
    pub essential_h1: usize,
    /// Triangle keys pushed by those additions.
    pub merged_entries: u64,
    /// Additions of an apparent edge's coboundary (recomputed from the rows).
    pub apparent_additions: u64,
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

type PivotMap = HashMap<u64, u32, BuildHasherDefault<KeyHasher>>;

/// A stored reduced column: a range of `r_data` (sorted triangle keys, pivot first).
#[derive(Debug, Clone, Copy)]
struct Column {
    start: u32,
    len: u32,
}

/// Who owns a pivot: an apparent pair's edge (coboundary recomputed) or a stored column.
#[derive(Debug, Clone, Copy)]
enum Owner {
    Apparent(u32),
    Stored(Column),
}

/// Scratch buffers reused across graphs (no allocation per graph once warm).
#[derive(Default)]
pub struct Workspace {
    sort: Vec<(u64, u32)>,
    rank_edge: Vec<u32>,
    ends: Vec<[u32; 2]>,
    wr: Vec<f64>,
    start: Vec<u32>,
    fill: Vec<u32>,
    tmp_src: Vec<u32>,
    tmp_rank: Vec<u32>,
    nbr: Vec<u32>,
    arank: Vec<u32>,
    parent: Vec<u32>,
    forest: Vec<bool>,
    apparent: Vec<u32>,
    cof: Vec<u64>,
    work: Vec<u64>,
    heap: BinaryHeap<Reverse<u64>>,
    pivots: PivotMap,
    cols: Vec<Column>,
    r_data: Vec<u64>,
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
        self.apparent_pairs(&mut diagram, options);
        self.reduce_h1(&mut diagram, options);
        Ok(diagram)
    }

    /// Like [`Workspace::compute`], also returning the seconds spent in each step: load
    /// (validate, sort, adjacency), H0, triangles and apparent pairs, H1 reduction. For
    /// benchmarks and the design note.
    pub fn compute_timed(&mut self, graph: GraphRef<'_>, options: &PersistenceOptions) -> Result<(Diagram, [f64; 4])> {
        let clock = std::time::Instant::now();
        self.load(graph)?;
        let t0 = clock.elapsed().as_secs_f64();
        let mut diagram = Diagram { nodes: graph.nodes, edges: graph.edges(), ..Default::default() };
        self.reduce_h0(&mut diagram, options);
        let t1 = clock.elapsed().as_secs_f64();
        self.apparent_pairs(&mut diagram, options);
        let t2 = clock.elapsed().as_secs_f64();
        self.reduce_h1(&mut diagram, options);
        let t3 = clock.elapsed().as_secs_f64();
        Ok((diagram, [t0, t1 - t0, t2 - t1, t3 - t2]))
    }

    /// Validates the graph, sorts the edges into ranks and builds the adjacency rows.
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
        self.sort.clear();
        for k in 0..m {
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
            // `+ 0.0` turns −0.0 into +0.0, so the bit pattern is monotone in the value.
            let bits = (w + 0.0).to_bits();
            self.sort.push((!bits, k as u32));
        }
        self.sort.sort_unstable();

        self.rank_edge.clear();
        self.ends.clear();
        self.wr.clear();
        for &(bits, k) in &self.sort {
            let (a, b) = (g.i[k as usize], g.j[k as usize]);
            self.rank_edge.push(k);
            self.ends.push([a.min(b), a.max(b)]);
            self.wr.push(f64::from_bits(!bits));
        }

        // Adjacency rows sorted by neighbour id, by two counting sorts: arcs bucketed by
        // target, then scattered by source in target order.
        let n = g.nodes;
        self.start.clear();
        self.start.resize(n + 1, 0);
        for &[a, b] in &self.ends {
            self.start[a as usize + 1] += 1;
            self.start[b as usize + 1] += 1;
        }
        for v in 0..n {
            self.start[v + 1] += self.start[v];
        }
        let arcs = 2 * m;
        self.tmp_src.resize(arcs, 0);
        self.tmp_rank.resize(arcs, 0);
        self.nbr.resize(arcs, 0);
        self.arank.resize(arcs, 0);
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        for (r, &[a, b]) in self.ends.iter().enumerate() {
            for (src, tgt) in [(a, b), (b, a)] {
                let slot = self.fill[tgt as usize] as usize;
                self.fill[tgt as usize] += 1;
                self.tmp_src[slot] = src;
                self.tmp_rank[slot] = r as u32;
            }
        }
        self.fill.clear();
        self.fill.extend_from_slice(&self.start[..n]);
        for tgt in 0..n {
            for slot in self.start[tgt] as usize..self.start[tgt + 1] as usize {
                let src = self.tmp_src[slot] as usize;
                let at = self.fill[src] as usize;
                self.fill[src] += 1;
                self.nbr[at] = tgt as u32;
                self.arank[at] = self.tmp_rank[slot];
            }
        }
        for v in 0..n {
            let (s, e) = (self.start[v] as usize, self.start[v + 1] as usize);
            for a in s + 1..e {
                if self.nbr[a] == self.nbr[a - 1] {
                    let (x, y) = (self.rank_edge[self.arank[a - 1] as usize], self.rank_edge[self.arank[a] as usize]);
                    let (lo, hi) = (v as u32, self.nbr[a]);
                    return Err(Error::DuplicateEdge {
                        edge: x.max(y) as usize,
                        first: x.min(y) as usize,
                        i: lo.min(hi),
                        j: lo.max(hi),
                    });
                }
            }
        }
        Ok(())
    }

    /// Kruskal on the edges in rank order; marks the forest edges (cleared columns).
    fn reduce_h0(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let n = d.nodes;
        self.parent.clear();
        self.parent.extend(0..n as u32);
        self.forest.clear();
        self.forest.resize(self.ends.len(), false);
        for r in 0..self.ends.len() {
            let [a, b] = self.ends[r];
            let (ra, rb) = (find(&mut self.parent, a), find(&mut self.parent, b));
            if ra == rb {
                continue;
            }
            // The root is the component's oldest vertex (smallest id); the younger dies.
            let (old, young) = (ra.min(rb), ra.max(rb));
            self.parent[young as usize] = old;
            self.forest[r] = true;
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

    /// Enumerates every triangle once (u < v < x, merging the rows of u and v above v);
    /// each proposes itself to its latest edge, which keeps the earliest proposer.
    fn apparent_pairs(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        let m = self.ends.len();
        self.apparent.clear();
        self.apparent.resize(m, NONE);
        let n = d.nodes;
        let mut triangles = 0u64;
        for u in 0..n {
            let (su, eu) = (self.start[u] as usize, self.start[u + 1] as usize);
            let row_u = &self.nbr[su..eu];
            let first = su + row_u.partition_point(|&x| x <= u as u32);
            for a in first..eu {
                let v = self.nbr[a] as usize;
                let r_uv = self.arank[a];
                let (sv, ev) = (self.start[v] as usize, self.start[v + 1] as usize);
                let mut b = sv + self.nbr[sv..ev].partition_point(|&x| x <= v as u32);
                let mut c = a + 1;
                while c < eu && b < ev {
                    let (x, y) = (self.nbr[c], self.nbr[b]);
                    if x < y {
                        c += 1;
                    } else if x > y {
                        b += 1;
                    } else {
                        triangles += 1;
                        let (hi, mid) = max_mid(r_uv, self.arank[c], self.arank[b]);
                        let slot = &mut self.apparent[hi as usize];
                        if mid < *slot {
                            *slot = mid;
                        }
                        c += 1;
                        b += 1;
                    }
                }
            }
        }
        d.stats.triangles = triangles;
        for r in 0..m {
            if self.apparent[r] != NONE {
                d.stats.apparent_pairs += 1;
                if opt.keep_zero_length {
                    let e = self.rank_edge[r];
                    let t = self.triangle(key(r as u32, self.apparent[r]));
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
    }

    /// Pushes the keys of every triangle containing edge `r` (merge of the full rows).
    fn cofacets(&self, r: u32, out: &mut Vec<u64>) {
        let [u, v] = self.ends[r as usize];
        let (mut a, ea) = (self.start[u as usize] as usize, self.start[u as usize + 1] as usize);
        let (mut b, eb) = (self.start[v as usize] as usize, self.start[v as usize + 1] as usize);
        while a < ea && b < eb {
            let (x, y) = (self.nbr[a], self.nbr[b]);
            if x < y {
                a += 1;
            } else if x > y {
                b += 1;
            } else {
                let (hi, mid) = max_mid(r, self.arank[a], self.arank[b]);
                out.push(key(hi, mid));
                a += 1;
                b += 1;
            }
        }
    }

    /// The column that owns pivot `t`, if any.
    fn owner(&self, t: u64) -> Option<Owner> {
        let (hi, mid) = ((t >> 32) as u32, t as u32);
        if self.apparent[hi as usize] == mid {
            return Some(Owner::Apparent(hi));
        }
        self.pivots.get(&t).map(|&c| Owner::Stored(self.cols[c as usize]))
    }

    /// The cohomology reduction of the columns left after clearing and apparent pairs,
    /// latest edge first. The working column is a binary heap of triangle keys (added
    /// columns are pushed, equal keys cancel when popped). The coboundary of an apparent
    /// edge is recomputed from the adjacency rows each time it is added; the reduced
    /// columns of the few other pivots are kept, sorted.
    fn reduce_h1(&mut self, d: &mut Diagram, opt: &PersistenceOptions) {
        self.pivots.clear();
        self.cols.clear();
        self.r_data.clear();
        let first_h1 = d.bars.len();
        let mut work = std::mem::take(&mut self.work);
        let mut heap = std::mem::take(&mut self.heap);
        let mut scratch = std::mem::take(&mut self.cof);
        for r in (0..self.ends.len() as u32).rev() {
            if self.forest[r as usize] || self.apparent[r as usize] != NONE {
                continue;
            }
            work.clear();
            self.cofacets(r, &mut work);
            let first = work.iter().min().copied();
            let mut additions = 0u64;
            let pivot = match first {
                None => None,
                Some(t) if self.owner(t).is_none() => Some(t),
                Some(_) => {
                    heap.clear();
                    heap.extend(work.iter().map(|&t| Reverse(t)));
                    loop {
                        let Some(t) = pop_pivot(&mut heap) else { break None };
                        let Some(owner) = self.owner(t) else {
                            // The rest of the heap, sorted with pairs cancelled, is the
                            // reduced column (its pivot first).
                            heap.push(Reverse(t));
                            let mut rest = std::mem::take(&mut heap).into_vec();
                            rest.sort_unstable();
                            work.clear();
                            cancel_pairs(rest.iter().map(|x| x.0), &mut work);
                            rest.clear();
                            heap = BinaryHeap::from(rest);
                            break Some(t);
                        };
                        additions += 1;
                        // Re-inserting t makes the added column's pivot cancel it.
                        heap.push(Reverse(t));
                        match owner {
                            Owner::Apparent(hi) => {
                                d.stats.apparent_additions += 1;
                                scratch.clear();
                                self.cofacets(hi, &mut scratch);
                                d.stats.merged_entries += scratch.len() as u64;
                                heap.extend(scratch.iter().map(|&t| Reverse(t)));
                            }
                            Owner::Stored(c) => {
                                let col = &self.r_data[c.start as usize..(c.start + c.len) as usize];
                                d.stats.merged_entries += col.len() as u64;
                                heap.extend(col.iter().map(|&t| Reverse(t)));
                            }
                        }
                    }
                }
            };
            d.stats.column_additions += additions;
            if additions > 0 {
                d.stats.reduced_columns += 1;
            } else if pivot.is_some() {
                d.stats.emergent_pairs += 1;
                work.sort_unstable();
            }
            if let Some(t) = pivot {
                let start = self.r_data.len() as u32;
                self.r_data.extend_from_slice(&work);
                self.pivots.insert(t, self.cols.len() as u32);
                self.cols.push(Column { start, len: work.len() as u32 });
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
        self.work = work;
        self.heap = heap;
        self.cof = scratch;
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

/// Triangle key: latest edge rank in the high half, second-latest in the low half.
#[inline]
fn key(hi: u32, mid: u32) -> u64 {
    ((hi as u64) << 32) | mid as u64
}

/// Pops the smallest key that occurs an odd number of times (mod-2 cancellation).
fn pop_pivot(heap: &mut BinaryHeap<Reverse<u64>>) -> Option<u64> {
    loop {
        let Reverse(t) = heap.pop()?;
        if heap.peek() == Some(&Reverse(t)) {
            heap.pop();
            continue;
        }
        return Some(t);
    }
}

/// Appends the entries of the sorted sequence `v` that occur an odd number of times.
fn cancel_pairs(v: impl Iterator<Item = u64>, out: &mut Vec<u64>) {
    for x in v {
        if out.last() == Some(&x) {
            out.pop();
        } else {
            out.push(x);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn max_mid_of_every_order() {
        for (a, b, c) in [(1, 2, 3), (1, 3, 2), (2, 1, 3), (2, 3, 1), (3, 1, 2), (3, 2, 1)] {
            assert_eq!(max_mid(a, b, c), (3, 2));
        }
    }

    #[test]
    fn cancel_pairs_keeps_odd_counts() {
        let mut out = Vec::new();
        cancel_pairs([1, 1, 2, 3, 3, 3, 4, 4].into_iter(), &mut out);
        assert_eq!(out, vec![2, 3]);
    }

    #[test]
    fn pop_pivot_cancels_mod_2() {
        let mut h: BinaryHeap<_> = [5u64, 3, 3, 3, 7, 5].into_iter().map(Reverse).collect();
        assert_eq!(pop_pivot(&mut h), Some(3));
        assert_eq!(pop_pivot(&mut h), Some(7));
        assert_eq!(pop_pivot(&mut h), None);
    }
}
