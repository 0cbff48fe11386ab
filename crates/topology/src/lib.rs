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
//! * **Radix sort of the edges** (stable, 11-bit digits on the weight's bits, digits on
//!   which all keys agree skipped), so equal weights stay in edge-id order.
//! * **Vertex labels in breadth-first order** for graphs of at least 4,096 nodes: the
//!   adjacency rows merged together then lie close in memory (the benchmark graphs number
//!   their nodes in random spatial order). Pairings depend only on edge ranks, and every
//!   bar names input ids, so the diagram is unchanged (a unit test runs both orders).
//! * **Bit rows for small graphs** (at most 256 nodes, the training loop's size): the
//!   adjacency also as bit rows and an n × n table of arcs, so common neighbours (the
//!   triangles of the pass below, the coboundaries recomputed in the reduction) come from
//!   a word-wise AND instead of a merge of two rows.
//! * **Union-find for H0** on the maximum spanning forest (Kruskal in weight order). The
//!   forest edges are *cleared*: their dimension-1 columns are known to be zero.
//! * **Triangles by merging sorted neighbour lists**: one pass enumerates each triangle
//!   once (u < v < x) from rows built by one scatter and a sort per row.
//! * **Apparent pairs in that same pass**: every triangle proposes itself to its latest
//!   edge; an edge keeps the earliest proposer, which is then both its first cofacet and a
//!   triangle whose latest facet it is. These zero-length pairs are the vast majority of
//!   all H1 pairs and need no column at all. The proposals are kept per arc of the two
//!   rows being merged (in cache) and moved to the edges once at the end.
//! * **Cohomology with emergent pairs and clearing** for the remaining columns, latest
//!   edge first: a column whose first cofacet is unclaimed is paired at once; otherwise it
//!   is reduced. The working column is a sorted vector and an addition one merge mod 2;
//!   past 256 keys (the essential and long-lived classes) the column moves to a radix heap
//!   (the keys pushed never fall below the last pivot, so a monotone queue suffices and
//!   cancellation is the parity of its lowest bucket). The coboundary of an apparent edge
//!   is recomputed from the adjacency rows whenever it is added (never stored). The
//!   reduced columns of the other pivots (1.5 to 10 % of the edges on the benchmark
//!   graphs) are stored sorted, instead of Ripser's reduction-matrix columns, so adding
//!   one is a copy. A pivot lookup reads one slot per latest edge (its apparent partner and
//!   its first stored pivot), a hash map only for further pivots with the same latest edge.
//! * Batches of graphs run across threads with rayon, one workspace per thread; the
//!   results do not depend on the thread count (each graph is reduced sequentially).
//!
//! Left out, and why:
//!
//! * Dimension-2 columns: H2 is not needed, and H1 deaths come from the edge columns.
//! * A homology (twist) reduction: on flag complexes the cohomology route with apparent
//!   pairs leaves far fewer columns (Bauer 2021, §4).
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
//! --example persistence_cputime` (release profile, opt-level 3; median of blocks, on-CPU
//! time of the thread); giotto-ph 0.2.4 (`ripser_parallel`, `n_threads=1`,
//! `collapse_edges=False`, best of 3, 1 at N = 100,000) and GUDHI 3.13:
//! `benches/reference/compare.py` (`time.process_time()`), run back to back with ours on
//! the same machine, a shared 2-core box with a load average of about 4 (other builds and
//! benchmarks running), so every number is inflated and noisy (±15 % between repeats).
//!
//! | N | edges | triangles | smooth: ours | giotto-ph | ratio | uniform: ours | giotto-ph | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | 120 | 1,617 | 8,221 | 0.51 | 3.2 (GUDHI 6.1) | 6.3× | 1.47 | 8.7 (GUDHI 4.9) | 5.9× (3.3× GUDHI) |
//! | 1,000 | 13,861 | 75,942 | 5.3 | 17 | 3.2× | 23 | 113 (GUDHI 55) | 5.0× (2.4× GUDHI) |
//! | 20,000 | 279,899 | 1,527,954 | 134 | 422 | 3.2× | 425 | 1,903 | 4.5× |
//! | 100,000 | 1,400,711 | 7,665,490 | 721 | 3,233 | 4.5× | 2,599 | 12,555 | 4.8× |
//!
//! Against the previous route in the same session (binaries built from both, run
//! alternately), the radix sort, breadth-first labels and per-arc proposals took
//! N = 100,000 smooth from 1.1–1.4 s to 0.75 s and uniform from 3.3–4.1 s to 2.8–3.3 s;
//! at N = 1,000 the change is within noise; at N = 120 the bit rows took smooth from
//! 0.68–0.77 to 0.50–0.52 ms and uniform from 1.66–1.76 to 1.41–1.53 ms (N = 120 row of the
//! table: the bit-row build, with the reference timed minutes earlier). The reference timings (fastest of
//! GUDHI, ripser, giotto-ph on the filer's machine: 1.6 / 3.7 ms at N = 120, 0.49 / 2.3 s at
//! 20,000, 3.9 / 16 s at 100,000) put us 2–6× ahead: **the 10× target is not met.** Where
//! the time goes (`--example persistence_phases`, wall clock, min of 3, same load): at
//! N = 100,000 smooth, load (sort, labels, rows) 0.23–0.46 s, the triangle pass
//! 0.13–0.21 s, the reduction 0.36–0.52 s; with uniform weights the reduction dominates
//! (2.3–3.6 of 2.7–4.1 s: 135,000 columns, 1.07 million additions, 42 million keys
//! merged); at N = 120 the reduction is 0.34 of 0.51 ms smooth (two thirds of its
//! additions go to the two essential torus classes) and 1.3 of 1.5 ms uniform. Next steps,
//! not done: a cache of the sorted coboundaries of apparent edges that are added often
//! (each is re-merged from the rows every time), a shorter route to the essential
//! classes (their columns are reduced to zero key by key), and fewer passes over the
//! edges in the load step.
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
