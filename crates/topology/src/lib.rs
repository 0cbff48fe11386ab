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
//! * [`persistence`] / [`persistence_batch`] / [`Workspace`] — the diagram.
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
//! * **Union-find for H0** on the maximum spanning forest (Kruskal in weight order). The
//!   forest edges are *cleared*: their dimension-1 columns are known to be zero.
//! * **Triangles by merging sorted neighbour lists**: one pass enumerates each triangle
//!   once (u < v < x) from rows built by two counting sorts.
//! * **Apparent pairs in that same pass**: every triangle proposes itself to its latest
//!   edge; an edge keeps the earliest proposer, which is then both its first cofacet and a
//!   triangle whose latest facet it is. These zero-length pairs are the vast majority of
//!   all H1 pairs and need no column at all.
//! * **Cohomology with emergent pairs and clearing** for the remaining columns, latest
//!   edge first: a column whose first cofacet is unclaimed is paired at once; otherwise a
//!   heap reduction runs. The coboundary of an apparent edge is recomputed from the
//!   adjacency rows whenever it is added (never stored). The reduced columns of the
//!   other pivots (1.5 to 10 % of the edges on the benchmark graphs) are stored sorted,
//!   instead of Ripser's reduction-matrix columns, so adding one is a copy.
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
//! --example persistence_cputime` (median of blocks, on-CPU time of the thread); giotto-ph 0.2.4
//! (`ripser_parallel`, `n_threads=1`, `collapse_edges=False`) and GUDHI 3.13:
//! `benches/reference/compare.py` (`time.process_time()`), same machine and session. The
//! machine was a shared 2-core box under a load average of about 15 while this was
//! measured, which inflates wall times about fivefold (criterion's wall-clock medians in
//! `benches/persistence.rs` were 3.9 ms at N = 120 smooth against 0.72 ms of CPU time),
//! so CPU time is reported; it too is likely inflated by the contention.
//!
//! | N | edges | triangles | smooth: ours | giotto-ph | ratio | uniform: ours | giotto-ph | ratio |
//! |---|---|---|---|---|---|---|---|---|
//! | 120 | 1,617 | 8,221 | 0.72 | 3.1 | 4.3× | 1.9 | 9.2 (GUDHI 4.9) | 2.5× |
//! | 1,000 | 13,861 | 75,942 | 4.0 | 18 | 4.5× | 22 | 116 | 5.3× |
//! | 20,000 | 279,899 | 1,527,954 | 130 | 394 | 3.0× | 465 | 1,876 | 4.0× |
//! | 100,000 | 1,400,711 | 7,665,490 | 1,047 | 2,974 | 2.8× | 2,933 | 11,857 | 4.0× |
//!
//! The reference timings (fastest of GUDHI, ripser, giotto-ph: 1.6 / 3.7 ms at
//! N = 120, 0.49 / 2.3 s at 20,000, 3.9 / 16 s at 100,000) put us 2–5.5× ahead: **the 10×
//! target is not met.** Where the time goes (release, `compute_timed`): at N = 100,000
//! smooth, sorting and adjacency 0.8 s, the triangle pass 1.7 s, the reduction 1.0 s (wall,
//! under load); with uniform weights the reduction dominates (7.3 of 9.8 s: 135,000
//! columns, 1.07 million additions). Next steps, not done: relabel vertices in a
//! locality-preserving order for the triangle pass, a radix sort of the edges, and
//! shorter reductions for the essential and long-lived classes.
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
