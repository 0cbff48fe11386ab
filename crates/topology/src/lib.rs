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
//!   weight's bits only, digits on which all keys agree skipped: two or three passes),
//!   then a stable sort of each run of equal high halves (short for real weights), so
//!   equal weights stay in edge-id order.
//! * **Vertex labels in breadth-first order** for graphs of at least 4,096 nodes: the
//!   adjacency rows merged together then lie close in memory (the benchmark graphs number
//!   their nodes in random spatial order). Pairings depend only on edge ranks, and every
//!   bar names input ids, so the diagram is unchanged (a unit test runs both orders).
//! * **Bit rows for small graphs** (at most 256 nodes, the training loop's size): the
//!   adjacency also as bit rows and an n × n table of arcs, so common neighbours (the
//!   triangles of the pass below, the coboundaries enumerated in the reduction) come from
//!   a word-wise AND instead of a merge of two rows.
//! * **Union-find for H0** on the maximum spanning forest (Kruskal in weight order). The
//!   forest edges are *cleared*: their dimension-1 columns are known to be zero.
//! * **Triangles by marks** (graphs of more than 1,024 nodes): one pass enumerates each triangle once (u < v < x) from rows
//!   built by one scatter and a sort per row: the upper neighbours of u are marked with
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
//!   coboundary is enumerated. On the benchmark graphs this removes 70–80 % of the keys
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
//! again) on a shared 2-core box with a load average of 4 to 5 from other builds and
//! benchmarks, so every number is inflated and noisy (±15 % between repeats).
//!
//! | N | edges | triangles | smooth: ours | giotto-ph | GUDHI | ratio to the fastest | uniform: ours | giotto-ph | GUDHI | ratio to the fastest |
//! |---|---|---|---|---|---|---|---|---|---|---|
//! | 120 | 1,617 | 8,221 | 0.56 | 4.6 | 6.6 | 8.1× | 1.73 | 11.8 | 7.3 | 4.2× (GUDHI) |
//! | 1,000 | 13,861 | 75,942 | 5.3 | 19.4 | 47 | 3.7× | 20.3 | 148 | 71 | 3.5× (GUDHI) |
//! | 20,000 | 279,899 | 1,527,954 | 111 | 451 | 2,175 | 4.0× | 393 | 1,974 | 2,659 | 5.0× |
//! | 100,000 | 1,400,711 | 7,665,490 | 649 | 3,925 | 17,630 | 6.0× | 2,553 | 13,618 | 21,474 | 5.3× |
//!
//! **The 10× target is not met** (3.5–8.1× over the fastest reference). Every diagram
//! matched: GUDHI's exactly (largest difference 0 in every dimension, essential and
//! finite bars apart), giotto-ph's within its float32 rounding (at most 3e-8), and
//! `--example persistence_phases` (a hash of every bar's creator, destroyer, values and
//! edges, with and without the zero-length bars) gave the same 16 hashes before and after
//! this session's changes.
//!
//! This session's changes (the coboundary cache, the 32-byte slots with the edge's ends,
//! the next-pivot prefetch, the high-half radix sort, the marked triangle pass), against
//! the previous build, both `persistence_cputime` binaries run alternately three times
//! (median of the three): N = 120 smooth 0.61 → 0.52 ms, uniform 1.50 → 1.45; N = 1,000
//! 4.85 → 4.00, 19.9 → 18.0; N = 20,000 135 → 112, 494 → 425; N = 100,000 876 → 722,
//! 2,898 → 2,559 ms, i.e. 1.03–1.21× (the earlier table's numbers were taken on a less
//! loaded box and are lower than this session's previous-build runs).
//!
//! Where the time goes (`--example persistence_phases`, wall clock, min of 3, same load):
//! at N = 100,000 smooth, load (sort, labels, rows) 0.25 s, the triangle pass 0.17 s,
//! the reduction 0.35 s of 0.78; with uniform weights the reduction dominates (2.2 of 2.6
//! s: 212,580 columns, 134,827 of them reduced with 1.07 million additions; 18,700 go to
//! the radix heap and account for 461,000 of the additions, 23 million pushed keys and a
//! final sort of 24 million keys; at N = 100,000 smooth 181,000 of the 203,000 apparent
//! additions are the first of their edge, so the cache helps the uniform case only). A
//! sampling profile (`perf record`) of the uniform case: the merges and the heap 36 %, the
//! pivot-slot lookups 13 % (cache misses), cofacet enumeration 13 %, sorts 11 % (mostly
//! the heap's final sort), the triangle pass 6.5 %. At N = 120 smooth two thirds of the
//! additions (354 of 524) go to the two essential torus columns.
//!
//! Tried and left out (each timed against the committed build, alternately, on this
//! box): a larger heap switch (1,024 keys: slower at N = 20,000 uniform); leaving
//! heap-finished columns unsorted until first added (two thirds of them are added later;
//! N = 120 uniform 1.33 → 1.29 ms, N = 20,000 uniform 407 → 423 ms: no gain beyond the
//! noise); prefetching the adjacency rows of the next columns' ends (N = 20,000 uniform
//! 380–400 → 425–430 ms, N = 100,000 unchanged). Next steps, not done: fewer heap
//! columns, or cheaper ones (their stored reduced columns average 630 keys and make the
//! columns they are added to long; storing them as the list of added columns, as Ripser
//! does, would trade the final sort for re-enumeration), a shorter route to the
//! essential classes, and one scatter fewer in the load step (the breadth-first labels
//! and the rows each build their own adjacency).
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
