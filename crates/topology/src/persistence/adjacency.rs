//! Step 3: local vertex labels and the adjacency rows.
//!
//! Graphs of at least [`RELABEL_MIN_NODES`] nodes get labels in depth-first preorder of
//! the maximum spanning forest (each tree from its smallest id), so that consecutive
//! labels are joined by a forest edge and the rows merged together lie close in memory;
//! smaller graphs fit in cache whatever their order and keep their input ids. Only the
//! memory layout depends on the labels: every pairing is made on edge ranks, and bars
//! name input ids.
//!
//! The rows come in two orders, neither needing a sort. By rank: the arcs scattered by
//! source in rank order. By neighbour: each row's arcs, taken in order of their source,
//! reversed into their targets' rows, which so receive their neighbours in increasing
//! order; that pass also gives each row's first arc to a larger label and shows a
//! duplicate edge as an arc written right after one from the same source. Graphs of at
//! most [`BITSET_MAX_NODES`] nodes also get bit rows and an n × n table of arc ranks, so
//! that common neighbours come from a word-wise AND instead of a merge of two rows.

use super::NONE;
use super::memory::make_room;
use super::sort::RankedEdges;
use crate::error::{Error, Result};

/// Entries past the last adjacency row (rows by neighbour and by rank), so that the AVX2
/// enumeration can load eight lanes from anywhere in a row (it asserts that the rows have
/// them) and the walk for the apparent pairs take its first steps past a row's end.
pub(super) const ROW_PAD: usize = 8;

/// Graphs with at most this many nodes also get their adjacency as bit rows and a dense
/// node-pair table of each arc's rank (n² entries, 256 KiB at this size). Also the most a
/// tuning may set: rows of at most four words, which the bit-row pass takes as fixed-size
/// arrays.
pub(super) const BITSET_MAX_NODES: usize = 256;

/// Graphs with at least this many nodes get local labels in depth-first order of the
/// maximum spanning forest (smaller ones fit in cache whatever their order).
pub(super) const RELABEL_MIN_NODES: usize = 4096;

/// The adjacency of the graph in local labels: built by this step, read by the later ones.
#[derive(Debug, Default)]
pub(super) struct Adjacency {
    /// Local label of each vertex, by input id.
    label: Vec<u32>,
    /// Input id of each local label.
    vertex: Vec<u32>,
    /// Ends of the edge of each rank, in local labels.
    pub(super) ends: Vec<[u32; 2]>,
    /// Row offsets (n + 1): the arcs out of label v are at `row_start[v]..row_start[v + 1]`
    /// of `by_rank`, `neighbour` and `arc_rank`.
    pub(super) row_start: Vec<u32>,
    /// The rows in rank order, each arc as `target << 32 | rank`, then [`ROW_PAD`] zeros.
    pub(super) by_rank: Vec<u64>,
    /// The rows sorted by neighbour: each arc's target (ties, which are duplicates, in
    /// rank order), then [`ROW_PAD`] entries.
    pub(super) neighbour: Vec<u32>,
    /// The rank of each arc of `neighbour`, then [`ROW_PAD`] entries.
    pub(super) arc_rank: Vec<u32>,
    /// The first arc of each row of `neighbour` to a larger label.
    pub(super) first_up: Vec<u32>,
    /// The most arcs in one row.
    pub(super) max_degree: usize,
    /// Words per bit row; 0 for graphs without bit rows.
    pub(super) bit_words: usize,
    /// The bit rows (graphs of at most [`BITSET_MAX_NODES`] nodes): bit x of row u is set
    /// where u and x are joined.
    pub(super) bit_rows: Vec<u64>,
    /// The rank of the edge {u, x} at `u * n + x` ([`NONE`] where there is none), for the
    /// graphs with bit rows.
    pub(super) pair_rank: Vec<u32>,
    /// The scatters' next free slot of each row.
    fill: Vec<u32>,
    /// The forest's arcs by source (input ids), for the depth-first order.
    forest_arcs: Vec<u64>,
    /// The depth-first search's stack.
    stack: Vec<u32>,
}

impl Adjacency {
    /// Number of vertices.
    pub(super) fn nodes(&self) -> usize {
        self.row_start.len() - 1
    }

    /// Orders the vertices (after H0: in depth-first order of its forest `forest_edges`
    /// if `relabel`) and builds the adjacency rows of `edges`, bit rows too for graphs of
    /// at most `bitset_max_nodes` nodes (and [`BITSET_MAX_NODES`]).
    pub(super) fn lay_out(
        &mut self,
        n: usize,
        relabel: bool,
        bitset_max_nodes: usize,
        edges: &RankedEdges,
        forest_edges: &[[u32; 2]],
    ) -> Result<()> {
        if relabel {
            self.forest_order(n, edges, forest_edges);
        } else {
            self.identity_order(n, edges);
        }
        if let Err(e) = self.build_rows(n, bitset_max_nodes, edges) {
            if !relabel {
                return Err(e);
            }
            // Report the same duplicate as a scan in input order would.
            self.identity_order(n, edges);
            self.build_rows(n, bitset_max_nodes, edges)?;
            unreachable!("a duplicate edge is found in any vertex order");
        }
        Ok(())
    }

    /// Local vertex labels equal to the input ids.
    fn identity_order(&mut self, n: usize, edges: &RankedEdges) {
        self.label.clear();
        self.label.extend(0..n as u32);
        self.vertex.clear();
        self.vertex.extend(0..n as u32);
        make_room(&mut self.ends, edges.len());
        self.ends.extend_from_slice(&edges.ends);
    }

    /// Local labels in depth-first preorder of the maximum spanning forest (each tree from
    /// its smallest id), so that consecutive labels are joined by a forest edge.
    fn forest_order(&mut self, n: usize, edges: &RankedEdges, forest_edges: &[[u32; 2]]) {
        scatter_arcs(forest_edges, n, &mut self.row_start, &mut self.fill, &mut self.forest_arcs);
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
                for &p in &self.forest_arcs[self.row_start[v] as usize..self.row_start[v + 1] as usize] {
                    let x = (p >> 32) as u32;
                    if self.label[x as usize] == NONE {
                        stack.push(x);
                    }
                }
            }
        }
        self.stack = stack;
        make_room(&mut self.ends, edges.len());
        let label = &self.label;
        self.ends.extend(edges.ends.iter().map(|&[a, b]| [label[a as usize], label[b as usize]]));
    }

    /// Adjacency rows in local labels, sorted by neighbour (ties, which are duplicates, by
    /// rank); an error names the first duplicate edge in row order.
    fn build_rows(&mut self, n: usize, bitset_max_nodes: usize, edges: &RankedEdges) -> Result<()> {
        let m = self.ends.len();
        let arcs = 2 * m;
        scatter_arcs(&self.ends, n, &mut self.row_start, &mut self.fill, &mut self.by_rank);
        // Refilled with zeros although every entry is written below (the padding past the
        // rows is read, never used): the scatter into them is then faster, presumably as
        // the fill brings their lines into cache without reading them first.
        for v in [&mut self.neighbour, &mut self.arc_rank] {
            make_room(v, arcs + ROW_PAD).resize(arcs + ROW_PAD, 0);
        }
        // The rows sorted by neighbour, by a second scatter: walking the rows in order of
        // their source v and writing each arc v -> x reversed into row x, every row
        // receives its neighbours in increasing order (and a duplicate's arcs in rank
        // order, as they lie in v's row). `first_up[v]`, the first arc of row v to a
        // larger label, is where row v is filled up to when v's own arcs are reached, and
        // a duplicate is an arc written right after one from the same source: no pass of
        // its own over the rows for either.
        self.fill.clear();
        self.fill.extend_from_slice(&self.row_start[..n]);
        let (fill, nbr, arank, start) =
            (&mut self.fill[..], &mut self.neighbour[..], &mut self.arc_rank[..], &self.row_start[..]);
        let mut fwd = std::mem::take(&mut self.first_up);
        fwd.clear();
        let mut duplicate = false;
        for v in 0..n {
            fwd.push(fill[v]);
            for &p in &self.by_rank[start[v] as usize..start[v + 1] as usize] {
                let x = (p >> 32) as usize;
                let slot = fill[x] as usize;
                fill[x] += 1;
                duplicate |= slot > start[x] as usize && nbr[slot - 1] == v as u32;
                nbr[slot] = v as u32;
                arank[slot] = p as u32;
            }
        }
        self.first_up = fwd;
        if duplicate {
            // The first duplicate in row order, as a scan of the rows finds it.
            let (start, nbr) = (&self.row_start, &self.neighbour);
            let (v, a) = (0..n)
                .flat_map(|v| (start[v] as usize + 1..start[v + 1] as usize).map(move |a| (v, a)))
                .find(|&(_, a)| nbr[a] == nbr[a - 1])
                .expect("a flagged duplicate lies in a row");
            let (x, y) = (edges.id[self.arc_rank[a - 1] as usize], edges.id[self.arc_rank[a] as usize]);
            let (lo, hi) = (self.vertex[v], self.vertex[nbr[a] as usize]);
            return Err(Error::DuplicateEdge {
                edge: x.max(y) as usize,
                first: x.min(y) as usize,
                i: lo.min(hi),
                j: lo.max(hi),
            });
        }
        self.bit_words = 0;
        self.bit_rows.clear();
        self.pair_rank.clear();
        self.max_degree = (0..n).map(|v| self.row_start[v + 1] - self.row_start[v]).max().unwrap_or(0) as usize;
        // (The bit-row pass packs a rank below 2^24 with an apex below 256 into a key:
        // always so at this size.)
        if n <= bitset_max_nodes.min(BITSET_MAX_NODES) && m < 1 << 24 {
            let words = n.div_ceil(64);
            self.bit_words = words;
            self.bit_rows.resize(n * words, 0);
            self.pair_rank.resize(n * n, NONE);
            for u in 0..n {
                for a in self.row_start[u] as usize..self.row_start[u + 1] as usize {
                    let x = self.neighbour[a] as usize;
                    self.bit_rows[u * words + x / 64] |= 1 << (x % 64);
                    self.pair_rank[u * n + x] = self.arc_rank[a];
                }
            }
        }
        Ok(())
    }
}

/// The arcs of the undirected edges `ends` (in rank order) on `n` vertices, by source:
/// `start` gets the row offsets (see [`row_starts`]) and `out[start[v]..start[v + 1]]` the
/// arcs out of v, each as `target << 32 | rank`, in rank order, then [`ROW_PAD`] zeros.
/// `fill` is scratch.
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

/// Compressed-row offsets of the undirected edges `ends` on `n` vertices:
/// `start[v]..start[v + 1]` holds the arcs out of `v`.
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
