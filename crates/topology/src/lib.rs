//! Exact persistent homology, coefficients mod 2, dimensions 0 and 1, of the flag complex
//! of a weighted graph in the superlevel filtration, and the topological loss of DESIGN §6
//! with its gradient.
//!
//! Vertices are present from p = 1, edge e enters at p = w_e ∈ [0, 1], a triangle at the
//! smallest weight of its edges. Bars have birth ≥ death; essential bars (one H0 bar per
//! component, H1 classes of the whole complex such as the two cycles of a periodic box)
//! die at 0. Each bar names the simplices that create and destroy it and the **edges whose
//! weights are its birth and death**, so a learning crate can gather its own tensors at
//! those edges (this crate has no machine-learning dependency).
//!
//! * [`persistence()`] / [`persistence_batch`] / [`Workspace`] — the diagram.
//! * [`topo_loss`] / [`topo_loss_batch`] — L_topo = L_0 + L_1 from raw weights, with
//!   dL/dw̃ (normalised) and dL/dw (raw) per edge and the per-bar terms.
//! * [`summarise`] — Betti curves, dominant H0 lifetime, H1 lifetimes, counts above ε.
//! * [`io`] — edge lists (CSV/Parquet) in, the shared `persistence` table out.
//! * [`stage`] — the pipeline stage (`pairs`, `edges` → `persistence`).
//! * [`generate`] — seeded random geometric graphs and triangular tori for tests/benches.
//!
//! # Design note: shortcuts used and left out
//!
//! Used (the route of Ripser, U. Bauer, J. Appl. Comput. Topol. 5, 2021, specialised to
//! dimension ≤ 2 of a flag complex given as a graph):
//!
//! * **Radix sort of the edges** (stable, 11-bit digits on the high 32 bits of the
//!   weight's bits only, digits on which all keys agree skipped: two or three passes,
//!   moving 8-byte items of those 32 bits and the edge id), then a sort of each run of
//!   equal high halves by the whole key and id (short runs for real weights), so equal
//!   weights stay in edge-id order. The adjacency rows come out sorted by neighbour from
//!   two scatters, no sort: the arcs by source, then each row's arcs reversed into their
//!   targets' rows in order of source.
//! * **Vertex labels in breadth-first order** for graphs of at least 4,096 nodes: the
//!   adjacency rows merged together then lie close in memory (the benchmark graphs number
//!   their nodes in random spatial order). Pairings depend only on edge ranks, and every
//!   bar names input ids, so the diagram is unchanged (a unit test runs both orders).
//! * **Bit rows for small graphs** (at most 256 nodes, the training loop's size): the
//!   adjacency also as bit rows and an n × n table of each arc's rank and row position, so common neighbours (the
//!   triangles of the pass below, the coboundaries enumerated in the reduction) come from
//!   a word-wise AND instead of a merge of two rows.
//! * **Union-find for H0** on the maximum spanning forest (Kruskal in weight order). The
//!   forest edges are *cleared*: their dimension-1 columns are known to be zero.
//! * **Triangles by marks** (graphs of more than 1,024 nodes): one pass enumerates each triangle once (u < v < x) from the rows: the upper neighbours of u are marked with
//!   their arc, and each marked upper neighbour of an upper neighbour v closes a triangle
//!   (one row read per arc instead of a merge of two).
//! * **Apparent pairs in that same pass**: every triangle proposes itself to its latest
//!   edge; an edge keeps the earliest proposer, which is then both its first cofacet and a
//!   triangle whose latest facet it is. These zero-length pairs are the vast majority of
//!   all H1 pairs and need no column at all. The proposals are kept per arc of the two
//!   rows being read (in cache) and moved to the edges once at the end.
//! * **Positive triangles left out of the columns** (graphs of at most 1,024 nodes,
//!   where the bit rows below fit in cache). A triangle that is the latest facet of a
//!   tetrahedron whose other three facets came earlier has a boundary that already
//!   bounds: it kills no H1 class, so it is never a pivot, and since a reduction only
//!   ever looks at a column's smallest key, its row can be dropped from every column
//!   without changing any pairing (the reduction does the same additions). A pass over
//!   the edges in rank order replaces the triangle pass: the *lower triangles* of edge
//!   h (those whose latest edge it is) are the common neighbours of its ends among the
//!   edges before h (bit rows AND-ed for at most 256 nodes, rank-ordered row prefixes
//!   marked and scanned above that); the first of them in filtration order is h's
//!   apparent partner, and a later one is positive when its apex is joined, by an edge
//!   before h, to the apex of an earlier one (a bit row per node holds the edges before
//!   h). The verdicts sit in a 64-bit mask per arc, read beside the arc's rank when a
//!   coboundary is enumerated. On the benchmark graphs this removes 69–80 % of the keys
//!   merged (N = 1,000 uniform: 545,361 → 155,003, with the same 13,068 additions).
//! * **Cohomology with emergent pairs and clearing** for the remaining columns, latest
//!   edge first: a column whose first cofacet is unclaimed is paired at once; otherwise it
//!   is reduced. The working column is a sorted vector and an addition one merge mod 2
//!   (galloping through the longer column when it is at least 8 times the other);
//!   past 256 keys (the essential and long-lived classes) the column moves to a radix heap
//!   (the keys pushed never fall below the last pivot, so a monotone queue suffices and
//!   cancellation is the parity of its lowest bucket). The coboundary of an apparent edge
//!   is enumerated from the adjacency rows the first time it is added and then cached,
//!   sorted (at N = 100,000 with uniform weights 685,000 apparent additions touch 421,000
//!   edges). The reduced columns of the other pivots (1.5 to 10 % of the edges on the
//!   benchmark graphs) are stored sorted, instead of Ripser's reduction-matrix columns, so
//!   adding one is a copy. A pivot lookup reads one 32-byte slot per latest edge (its
//!   apparent partner, its first stored pivot, the edge's ends and its cached coboundary,
//!   so enumerating that coboundary costs no further miss), a hash map only for further
//!   pivots with the same latest edge; during each merge the slot of the likely next
//!   pivot (the smaller of the two second keys) is prefetched.
//! * Batches of graphs run across threads with rayon, one workspace per thread; the
//!   results do not depend on the thread count (each graph is reduced sequentially).
//!
//! Left out, and why:
//!
//! * Dimension-2 columns: H2 is not needed, and H1 deaths come from the edge columns.
//! * A homology (twist) reduction: on flag complexes the cohomology route with apparent
//!   pairs leaves far fewer columns (Bauer 2021, §4).
//! * Positive-triangle pruning above 1,024 nodes: the test needs the edges among the
//!   lower apices of every edge, and with a bit row per node (n²/8 bytes) or a
//!   per-vertex matrix of the edges among its neighbours it cost more than the shorter
//!   columns saved for smooth weights (N = 2,000 smooth: 12 → 18 ms with the bit rows;
//!   N = 20,000: the per-vertex matrix pass took 250 ms against the triangle pass's 42).
//!   Uniform weights would gain (N = 2,000: 50 → 37 ms; N = 20,000 reduction 425 → 279
//!   ms with the slow pass), so a cheaper test is the next step for large graphs.
//! * Edge collapses or graph sparsification (Boissonnat–Pritam): they change which edges
//!   are paired, and the loss needs the actual birth and death edges.
//! * Approximate or truncated persistence: the crate is exact; ties are broken by a fixed
//!   total order (weight, then edge id), so identical input pairs identical edges.
//!
//! # Performance
//!
//! CPU milliseconds per diagram, one thread, random geometric graphs in a periodic box
//! at density 1 and mean degree 28 (seed 7; `generate::random_geometric_graph`), smooth
//! (distance + noise) and uniform weights. Ours: `cargo run --release -p topology
//! --example persistence_cputime` (release profile, opt-level 3; on-CPU time of the
//! thread, median of blocks; the table gives the median over the runs). giotto-ph 0.2.4
//! (`ripser_parallel`, `n_threads=1`, `collapse_edges=False`) and GUDHI 3.13 (simplex tree
//! built from Python, `expansion(2)`, `compute_persistence`): `benches/reference/compare.py
//! DIR --repeat 1` on the graph written by `--example export -- N KIND 7 DIR`
//! (`time.process_time()`), median of 3 runs (1 at N = 100,000). One script,
//! `benches/reference/back_to_back.sh` (summarised by `table.py` there), ran ours and the
//! references alternately (ours, giotto-ph + GUDHI on each kind, three times, then ours
//! again). Box: 2-core AMD EPYC (Zen 3) VM, which ran about 1.6× slower than earlier the
//! same day during this table (the old build's N = 120 smooth took 0.50 ms at the start
//! and 0.84 ms then), so every number is inflated, ours and the references alike, and
//! noisy (±15 % between repeats; on-CPU time here advanced in 4 ms steps, hence
//! round medians such as 16.000).
//!
//! | N | edges | triangles | smooth: ours | giotto-ph | GUDHI | ratio to the fastest | uniform: ours | giotto-ph | GUDHI | ratio to the fastest |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | 120 | 1,617 | 8,221 | 0.65 | 5.6 | 6.3 | 8.6× | 1.19 | 13.9 | 10.6 | 8.9× (GUDHI) |
//! | 1,000 | 13,861 | 75,942 | 5.4 | 24.1 | 69 | 4.5× | 13.6 | 187 | 111 | 8.2× (GUDHI) |
//! | 20,000 | 279,899 | 1,527,954 | 150 | 844 | 3,884 | 5.6× | 602 | 3,166 | 4,647 | 5.3× |
//! | 100,000 | 1,400,711 | 7,665,490 | 1,024 | 4,212 | 23,876 | 4.1× | 2,974 | 15,619 | 24,528 | 5.3× |
//!
//! **The 10× target is not met** (4.1–8.9× over the fastest reference). Every diagram
//! matched: GUDHI's exactly (largest difference 0 in every dimension, essential and
//! finite bars apart), giotto-ph's within its float32 rounding (at most 3e-8), and
//! `--example persistence_phases` (a hash of every bar's creator, destroyer, values and
//! edges, with and without the zero-length bars) gave the same hashes for N = 120, 1,000
//! and 20,000, both kinds, before and after the pruning (and for every tuning in the unit
//! test that forces each path).
//!
//! The pruning of positive triangles, the rank-order pass and the galloping merges,
//! against the build before them, both `persistence_cputime` binaries run alternately
//! three times in the same slow period (median of the three): N = 120 smooth 0.85 → 0.64
//! ms, uniform 2.29 → 1.14; N = 1,000 smooth 6.9 → 7.3 (wall-clock minima of
//! `persistence_phases`, alternated six times: 5.0–6.6 against 6.7–7.0, so about 6 %
//! slower; when the box was quiet 4.17–4.22 against 4.01–4.09), uniform 31.8 → 18.0; N =
//! 20,000 and 100,000 unchanged (0.97–1.01×: the pruning is off there). On the quiet box
//! (`persistence_phases`, sum of per-phase minima): N = 120 smooth 0.50 → 0.42 ms, uniform
//! 1.37 → 0.79; N = 1,000 uniform 17.0 → 10.2.

//! Where the time goes (`--example persistence_phases`, wall clock, minimum of 10, quiet
//! box): N = 120 smooth load 0.08 ms, H0 0.01, the rank-order pass 0.20, the reduction
//! 0.13 (uniform: pass 0.22, reduction 0.46–0.50); N = 1,000 smooth load 0.71, pass 2.0,
//! reduction 1.2 (uniform: 2.7 and 6.7); N = 20,000 smooth load 25, triangle pass 29,
//! reduction 42 (uniform reduction 275; there the merges and the heap take 39 % of the
//! samples, the heap's final sorts 16 %, coboundary enumeration 11 %, pivot lookups 7 %).
//! With the pruning the reduction at N = 1,000 uniform merges 155,003 keys instead of
//! 545,361, and the rank-order pass becomes the largest step for small graphs.
//!
//! Tried and left out (each timed against the committed build, alternately): finding each
//! edge's apparent partner by walking the rank-ordered rows of its ends until their first
//! common neighbour, instead of the triangle pass (11–16 steps per edge, no fewer than the
//! pass; N = 20,000 smooth 99 → 105–118 ms); computing the positive triangles of an edge
//! lazily when a coboundary first meets it (N = 20,000 smooth 111 → 198 ms); a mark array
//! instead of the row merge in the coboundary enumeration (N = 20,000 reduction 46–48 →
//! 53–54 ms); a heap switch at 32, 64 or 128 keys now that the columns are shorter (all
//! slower than 256 at N = 120, none faster at N = 1,000); galloping from a ratio of 4, 16 or 32 instead of
//! 8 (alike). From earlier sessions: a heap switch at 1,024 keys; heap-finished columns
//! stored unsorted; prefetching the next columns' rows; draining the heap by repeated
//! pops; a branch-free latest-edge select in the triangle pass; merges only, no heap (all
//! slower or no gain). Next steps, not done: a positive-triangle test cheap enough for
//! large graphs (the uniform case would gain most there), Ripser's representation of the
//! heap-finished columns (the added columns instead of the reduced one), and one scatter
//! fewer in the load step (the breadth-first labels and the rows each build their own
//! adjacency).
//!
//! # Crates
//!
//! The algorithm is written here rather than taken from a general persistence crate: the
//! shortcuts above work on the graph itself (adjacency rows, edge ranks), a generic
//! boundary-matrix reduction would have to store every triangle column (about 7.4 million
//! at N = 100,000, mean degree 28), and the loss needs the birth and death *edges*. rayon
//! batches graphs; arrow and parquet (through `shared`) read and write the tables.

#![warn(missing_docs)]

pub mod error;
pub mod generate;
pub mod io;
pub mod loss;
pub mod persistence;
pub mod stage;
pub mod summary;

pub use error::{Error, Result};
pub use loss::{
    LossConfig, LossTerm, LossWorkspace, Normalisation, TopoLoss, chain_normalisation, gradient_normalised,
    loss_of_diagram, normalise, topo_loss, topo_loss_batch,
};
pub use persistence::{
    Bar, Diagram, GraphRef, PersistenceOptions, Simplex, Stats, Workspace, persistence, persistence_batch,
};
pub use summary::{Summary, summarise};
