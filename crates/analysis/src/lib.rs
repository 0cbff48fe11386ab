//! # analysis — network descriptors of the force network over time
//!
//! Per recorded step, on any weighted graph (model.md §7): the graph-level descriptors,
//! per-node centralities and per-edge Ollivier–Ricci curvature, with NetworkX's
//! documented conventions unless stated; and the study's figures and run report.
//!
//! ```
//! use analysis::{AnalysisConfig, Graph, analyse};
//! // A 4-cycle with one chord, weights = force magnitudes.
//! let g = Graph::new(4, &[(0, 1), (1, 2), (2, 3), (3, 0), (0, 2)], Some(&[1.0, 2.0, 1.0, 2.0, 0.5])).unwrap();
//! let a = analyse(&g, None, None, &AnalysisConfig::default()).unwrap();
//! assert_eq!(a.descriptors.triangles, 2);
//! assert!(a.descriptors.connected);
//! ```
//!
//! ## Inputs and outputs
//!
//! [`Graph`]: nodes `0..n`, undirected simple edges, one weight ≥ 0 per edge (in the
//! pipeline ‖f_ij‖); optional edge lengths and per-node (θ, Σ_j f_ij). [`stage`] reads
//! `particles`, `pairs`, `edges` and writes `descriptors`, `node_metrics` and
//! `edge_metrics` (run `ground_truth`); [`summary`] gives mean, sample std, min and max
//! over steps. [`figures`] draws the figures of model.md §9 (PNG and SVG, plotters) and
//! [`report`] writes `report.html` (Tables 1–3, figures, scene, provenance); a figure or
//! table whose inputs are absent is left out with the reason.
//!
//! ## Descriptors
//!
//! | descriptor | definition (each function states its convention in full) |
//! |---|---|
//! | degree | k_i; mean 2E/N, median as `numpy.median` |
//! | clustering | C_i = 2T_i / (k_i(k_i − 1)) (Watts & Strogatz 1998); weighted after Onnela et al. 2005 with ŵ = w / max w; averages count zeros |
//! | assortativity | Pearson correlation of the degrees at the two ends of an edge (Newman 2002); NaN for regular graphs |
//! | spectral gap | λ₂ of D^-½(D − A)D^-½ (Chung 1997), unit and force weights; 0 if disconnected |
//! | algebraic connectivity | λ₂ of D − A, unweighted (Fiedler 1973); 0 if disconnected |
//! | modularity | Q (Newman & Girvan 2004) of Louvain communities (Blondel et al. 2008), resolution 1, threshold 1e-7; mean and sample std over 5 seeds; weighted and unweighted |
//! | force alignment variance | population variance of cos(θ_i − ∠Σ_j f_ij) over particles with nonzero net force |
//! | interaction strength | Σ over undirected edges of ‖f_ij‖ |
//! | edge distance | mean and population variance of the edge lengths |
//! | triangles | distinct triangles |
//! | shortest path | mean hop distance on the largest component (ties: smallest node id); estimated above [`AnalysisConfig::path_sources`] nodes (below) |
//! | rich club | φ(k) = 2E_k / (N_k(N_k − 1)) over the N_k nodes of degree > k (Zhou & Mondragón 2004), k = round(mean degree) half to even, unnormalised |
//! | closeness | (n_r − 1)/Σ_v d(u, v) · (n_r − 1)/(N − 1), hops (Wasserman & Faust 1994); estimated from sampled sources (Eppstein & Wang 2004) above [`AnalysisConfig::path_sources`] nodes |
//! | betweenness | Brandes 2001, normalised by 1/((N − 1)(N − 2)), endpoints excluded; above [`AnalysisConfig::path_sources`] nodes the pivot estimator (Brandes & Pich 2007) of NetworkX's `betweenness_centrality(G, k)` |
//! | eigenvector, Katz | power iterations, unweighted, L2 (Bonacich 1987; Katz 1953 with α = 0.9/λ_max, β = 1) |
//! | Ollivier–Ricci | κ_xy = 1 − W₁(μ_x, μ_y) per edge (Ollivier 2009; Lin, Lu & Yau 2011), α = 0.5, μ ∝ ‖f‖ over the neighbours, hop ground metric, exact W₁ |
//!
//! The three shortest-path outputs cost one breadth-first search per source, O(N·E):
//! hours per step at N = 10⁵. Graphs of at most [`AnalysisConfig::path_sources`] nodes
//! (no limit by default; the pipeline takes `topology.path_sources`, 2000) use every
//! node as a source and are exact; larger ones a seeded uniform sample of that many
//! sources ([`paths`]). Every other output is exact at any size.
//!
//! Undefined values are NaN (null in the tables); bad input (ids out of range,
//! self-loops, repeated edges, NaN or negative weights, wrong lengths) is an [`Error`]
//! naming the edge or node, never a panic.
//!
//! ## Module map
//!
//! * [`graph`]: compressed rows; [`degree`], [`clustering`] (triangles too).
//! * [`paths`]: one BFS per source gives betweenness, closeness and the mean path (one
//!   deterministic pass where rustworkx-core makes three, with thread-order float sums),
//!   from every node or from sampled sources.
//! * [`centrality`]: the eigenvector and Katz iterations on rows sliced by degree.
//! * [`spectral`]: dense (faer) up to n = 200, above it Lanczos with full
//!   reorthogonalisation and thick restarts: matrix-free for λ_max, shift-and-invert on
//!   a sparse Cholesky factor for λ₂.
//! * [`community`]: Louvain after NetworkX's code (no maintained Rust crate follows its
//!   rules); [`ricci`] with [`transport`], an exact primal–dual transport solver for the
//!   hop costs 1, 2 and 3 (no maintained exact f64 crate exists; Sinkhorn is biased).
//! * [`descriptors`]: [`analyse`] puts them together; [`stats`]: mean ± sd, the paired
//!   t-test (Student t from statrs) and paired Cohen's d of the ablation.
//! * [`figures`], [`report`], [`stage`], [`summary`], [`error`]; [`cli`]: the `analysis`
//!   command.
//!
//! ## Invariants
//!
//! * Results are bitwise identical for any thread count: rayon works on fixed blocks
//!   reduced in block order (a test).
//! * NetworkX 3.6.1 agrees (`benches/reference/networkx_check.py`): exactly for degrees,
//!   clustering, triangles, mean path, rich club and closeness, to 5e-15 for the spectral
//!   values and centralities; Louvain modularity to 3.4e-3 (another RNG).
//! * Dense and sparse eigensolvers agree to 1e-8, rustworkx-core's betweenness,
//!   eigenvector and Katz to 1e-12, and LP duality certifies every transport optimum
//!   (property tests).
//!
//! Measured figures: docs/performance.md.
#![warn(missing_docs)]

pub mod centrality;
pub mod cli;
pub mod clustering;
pub mod community;
pub mod degree;
pub mod descriptors;
pub mod error;
pub mod figures;
pub mod graph;
pub mod paths;
pub mod report;
pub mod ricci;
pub mod spectral;
pub mod stage;
pub mod stats;
pub mod summary;
pub mod transport;

pub use descriptors::{Analysis, AnalysisConfig, Descriptors, NodeData, NodeMetrics, analyse};
pub use error::{Error, Result};
pub use graph::Graph;
pub use spectral::Solver;
