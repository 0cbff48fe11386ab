//! Exact persistent homology (coefficients mod 2, dimensions 0 and 1) of the flag complex
//! of a weighted graph, the topological loss of model.md §6 with its gradient, and distances
//! between persistence diagrams.
//!
//! # What it computes
//!
//! The filtration is the clique (flag, Vietoris–Rips) complex of the graph read from the
//! largest weight down: vertices are present from p = 1, edge e enters at p = w_e ∈ [0, 1],
//! a triangle at the smallest weight of its edges. Bars have birth ≥ death; essential bars
//! (one H0 bar per component, and the H1 classes of the whole complex, such as the two
//! cycles of a periodic box) die at 0. Each bar names the simplices that create and
//! destroy it and the **edges whose weights are its birth and death**, so a learning crate
//! can gather its own tensors at those edges (this crate has no machine-learning
//! dependency). On top of the diagram:
//!
//! * L_topo = L_0 + L_1, L_k = Σ_{r ≤ βk*} (1 − l_r²) + Σ_{r > βk*} l_r² over the bar
//!   lengths l sorted decreasingly (β0* = 1, β1* = 0), of min-max normalised weights; its
//!   gradient puts dL/dl on a bar's birth edge and −dL/dl on its death edge, chained
//!   through the normalisation ([`loss`]).
//! * The "match" loss, W2² to a true diagram, with dL/dw ([`matching_loss`]); exact
//!   bottleneck and p-Wasserstein distances with GUDHI's conventions ([`distance`]).
//!
//! # Algorithm
//!
//! Ties are broken by a fixed total order (edges by weight, then edge id; a triangle right
//! after its latest edge, then by its second-latest), so the pairing of simplices, not
//! only the diagram, is unique. The route is Ripser's (U. Bauer, *Ripser: efficient
//! computation of Vietoris–Rips persistence barcodes*, J. Appl. Comput. Topol. 5, 2021)
//! specialised to dimension ≤ 2 of a graph's flag complex; the pairing is that of the
//! standard reduction (H. Edelsbrunner & J. Harer, *Computational Topology*, AMS 2010):
//!
//! 1. Sort the edges (a radix sort on a fixed-point key).
//! 2. H0 by Kruskal: union-find over the edges in rank order, the elder rule choosing
//!    the class that dies. The forest edges' columns are cleared (C. Chen & M. Kerber,
//!    *Persistent homology computation with a twist*, EuroCG 2011).
//! 3. Adjacency rows; large graphs relabel their vertices along the forest, for locality.
//! 4. Apparent pairs (an edge and the earliest triangle whose latest edge it is) need no
//!    column; a walk over the rows finds them. Small and mid-sized graphs with many
//!    columns take a pass in rank order instead, which also leaves out of every column
//!    the positive triangles it proves (never pivots) and writes the coboundaries out.
//! 5. The other edges' columns are reduced in cohomology (V. de Silva, D. Morozov &
//!    M. Vejdemo-Johansson, *Dualities in persistent (co)homology*, 2011), latest edge
//!    first, with emergent pairs; H1 deaths come from these edge columns, so no
//!    dimension-2 column is built. On x86-64 the walk and the coboundary enumeration have
//!    AVX2 forms, chosen at run time. No edge collapse or approximation: they would change
//!    which edges are paired. Measured figures: docs/performance.md.
//!
//! # Inputs and outputs
//!
//! A [`GraphRef`]: the node count and three edge columns i, j, w (edge id = row), weights
//! in [0, 1] for [`persistence()`], raw non-negative ones for the losses. A [`Diagram`]
//! lists its [`Bar`]s as finite H0 by death, essential H0 by creator, then H1 by birth;
//! zero-length bars only with [`PersistenceOptions::keep_zero_length`]. The pipeline's
//! `persistence` table ([`io`], [`stage`]) has one row per bar: run, step, dim, birth,
//! death, essential, birth_edge and death_edge (edge ids within the step; −1 for an H0
//! bar's birth edge and an essential bar's death edge).
//!
//! # Modules
//!
//! * [`persistence`](mod@persistence): [`persistence()`], [`persistence_batch`],
//!   [`Workspace`]; one file per step (sort, h0, adjacency, apparent, rank_pass, reduce,
//!   column, memory, avx2).
//! * [`loss`] and [`matching_loss`]: the losses and gradients; [`distance`]: diagram
//!   distances and the optimal matching; [`summary`]: Betti curves and lifetimes.
//! * [`io`]: edge lists (CSV/Parquet) in, the `persistence` table out; [`stage`]: the
//!   pipeline stage (`pairs`, `edges` → `persistence`); [`generate`]: seeded test graphs.
//! * [`cli`]: the `topology` command's arguments and body (the binary calls it).
//!
//! # Invariants
//!
//! * Deterministic: the same input pairs the same simplices and edges, whatever the code
//!   path (vertex order, column form, pass, AVX2 or scalar: a unit test forces each and
//!   compares the bars), and a reused [`Workspace`] gives what a fresh one gives.
//! * [`persistence_batch`] runs graphs across rayon threads, one workspace per thread,
//!   each graph sequentially: the result does not depend on the thread count.
//! * The diagrams equal those of a plain boundary-matrix reduction (`tests/`) and GUDHI's
//!   (`benches/reference/compare.py`).
//!
//! Written here rather than taken from a general persistence crate: the shortcuts work on
//! the graph itself and the loss needs the birth and death edges. rayon batches graphs;
//! arrow and parquet (through `shared`) carry the tables.

#![warn(missing_docs)]

pub mod cli;
pub mod distance;
pub mod error;
pub mod generate;
pub mod io;
pub mod loss;
pub mod matching_loss;
pub mod persistence;
pub mod stage;
pub mod summary;
#[cfg(test)]
mod test_support;

pub use distance::{Ground, Matching, bottleneck, optimal_matching, wasserstein};
pub use error::{Error, Result};
pub use loss::{
    LossConfig, LossTerm, LossWorkspace, Normalisation, TopoLoss, chain_normalisation, gradient_normalised,
    loss_of_diagram, normalise, topo_loss, topo_loss_batch,
};
pub use matching_loss::{MatchLoss, MatchTerm, match_gradient, match_loss};
pub use persistence::{
    Bar, Diagram, GraphRef, PersistenceOptions, Simplex, Stats, Workspace, persistence, persistence_batch,
};
pub use summary::{Summary, summarise};
