//! Network descriptors of the force network over time (DESIGN §7): per step, on any
//! weighted graph, the graph-level descriptors, per-node centralities and per-edge
//! Ollivier–Ricci curvature, with NetworkX's documented conventions unless stated.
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
//! # Inputs and outputs
//!
//! [`Graph`]: nodes `0..n`, undirected simple edges, one weight ≥ 0 per edge (in the
//! pipeline ‖f_ij‖); optional edge lengths and per-node (θ, Σ_j f_ij). The [`stage`]
//! module reads `particles`, `pairs`, `edges` and writes `descriptors`, `node_metrics`,
//! `edge_metrics` (run `ground_truth`); the `analysis` binary adds a summary over steps
//! (mean, sample std, min, max of every descriptor).
//!
//! # Figures and the run report
//!
//! [`figures`] draws the study's figures (DESIGN §9) from a run directory's tables, PNG
//! and SVG, with plotters (pure Rust, no system libraries, one drawing routine for both
//! formats; the lbm crate's chart already uses it and its embedded font). [`report`]
//! writes `report.html` beside the tables: Tables 1–3, the figures, the scene, the
//! provenance of every table and the stage timings. A figure or table whose inputs are
//! absent is left out with the reason. `cargo xtask figures` and `cargo xtask report`
//! call them; `cargo xtask pipeline` ends by writing the report. Rendering every figure
//! of the paper scene (100 particles, 60 steps) and the report took 0.33 s of wall time
//! (`time target-a/debug/xtask report --run out/paper`, dev profile, loaded machine).
//!
//! # Conventions (each also on its function)
//!
//! | descriptor | convention |
//! |---|---|
//! | mean_degree, median_degree | 2E/N over all nodes; median = mean of the two middle values (`numpy.median`) |
//! | avg_clustering | `average_clustering(G)`: unweighted, zeros counted |
//! | avg_clustering_weighted | `average_clustering(G, weight)`: Onnela, ŵ = w / max w, zeros counted |
//! | assortativity | `degree_assortativity_coefficient(G)`, unweighted; NaN for regular graphs (as NetworkX) |
//! | spectral_gap(_weighted) | λ₂ of NetworkX's `normalized_laplacian_matrix` D^-½(D − A)D^-½, unit (or force) weights; 0 if disconnected |
//! | algebraic_connectivity | λ₂ of D − A, **unweighted** (NetworkX's default `weight="weight"` would use weights if stored); 0 if disconnected |
//! | modularity | Louvain as `louvain_communities(G, weight, resolution=1, threshold=1e-7, seed)`, then `modularity`; mean and sample std over 5 seeds (scene seed, +1, ...); also unweighted |
//! | force_alignment_variance | population variance of cos(θ_i − ∠Σ_j f_ij) over particles with nonzero net force |
//! | interaction_strength | Σ over undirected edges of ‖f_ij‖ |
//! | avg_edge_distance, distance_variance | over edges; population variance |
//! | triangles | distinct triangles, Σ `triangles(G)` / 3 |
//! | avg_shortest_path | `average_shortest_path_length` (hops) on the largest component (ties: the one with the smallest node id); `connected` reported beside it |
//! | components, largest_component | count (isolated nodes count) and largest size; sizes in [`Descriptors::component_sizes`] |
//! | rich_club | `rich_club_coefficient(G, normalized=False)[k]`, k = round(mean degree) half-to-even (Python's `round`); NaN if fewer than 2 nodes have degree > k |
//! | degree, clustering | `degree`, `clustering(G)` (unweighted) |
//! | closeness | `closeness_centrality(G)`: hops, `wf_improved=True` |
//! | betweenness | `betweenness_centrality(G)`: normalised (1/((n−1)(n−2))), endpoints excluded |
//! | eigenvector | `eigenvector_centrality(G)`: unweighted, L2; 100 iterations, then a retry up to 10,000 where NetworkX would raise |
//! | katz | `katz_centrality(G, alpha=0.9/λ_max, beta=1)`: unweighted, L2 (NetworkX's default α = 0.1 diverges once λ_max > 10) |
//! | ricci (per edge) | Ollivier–Ricci κ = 1 − W₁(μ_x, μ_y), α = 0.5, μ over neighbours ∝ ‖f‖, hop ground metric, exact W₁ (not in NetworkX) |
//!
//! Undefined values are NaN (null in the tables): each field of [`Descriptors`] says
//! when. Bad input (ids out of range, self-loops, repeated edges, NaN/negative weights,
//! arrays of the wrong length) is an [`Error`] naming the edge or node, never a panic.
//!
//! # Algorithms and crates
//!
//! * One array BFS per source gives betweenness (Brandes), closeness and the mean path
//!   length together ([`paths`]). rustworkx-core's betweenness agrees to 1e-12 (a
//!   property test) but runs its own BFS, uses a lock shared by threads (so its float
//!   sums depend on scheduling) and its closeness is a hash-map BFS about 6× slower;
//!   the fused BFS replaces three passes with one and is deterministic.
//! * Eigenvector and Katz centrality: rustworkx-core (power iterations identical to
//!   NetworkX's). λ_max for Katz, λ₂ of both Laplacians: faer 0.24, dense
//!   self-adjoint decomposition up to n = 200, above it faer's Krylov–Schur partial
//!   solver on shifted, deflated matrix-free operators ([`spectral`]); a test checks
//!   dense against sparse to 1e-8.
//! * Louvain written here after NetworkX's code ([`community`]); no maintained Rust
//!   crate implements it with NetworkX's rules.
//! * Ollivier–Ricci with an exact transportation simplex written here ([`transport`]):
//!   no maintained exact optimal-transport crate in f64 exists, and entropic (Sinkhorn)
//!   solvers are biased. Its optimality is certified by LP duality in a property test.
//! * The ablation statistics ([`stats`]: mean ± sd, paired t-test, paired Cohen's d)
//!   take the Student t distribution from statrs, a maintained crate whose regularised
//!   incomplete beta function gives scipy's `ttest_rel` p values to 1e-10 (tested);
//!   writing that special function here would be an unreviewed copy of the same thing.
//! * rayon over fixed blocks of sources, nodes, edges, seeds and steps, reduced in block
//!   order: results are bitwise identical for any thread count (tested).
//!
//! # Checked against NetworkX
//!
//! `TRIALS=4 NMAX=120 python benches/reference/networkx_check.py` (NetworkX 3.6.1, four
//! random weighted graphs, G(n, p) and geometric, n < 120): largest deviations 0 for
//! degrees, clustering (both), triangles, mean path, rich club, closeness; ≤ 5e-15 for
//! assortativity, both spectral gaps, algebraic connectivity, betweenness, eigenvector,
//! Katz. Louvain modularity (mean of 5 seeds, different RNGs) within 3.4e-3.
//!
//! # Performance
//!
//! Criterion (`cargo bench -p analysis --bench descriptors`), periodic random geometric
//! graphs at density 1 and mean degree 28 (N = 1,000: 14k edges), one rayon thread,
//! median of 10 samples. Measured on the shared 2-core machine under a load average of
//! about 15 (other builds running), in the dev profile with this crate at opt-level 3
//! (`cargo bench --profile dev`, `CARGO_PROFILE_DEV_PACKAGE_ANALYSIS_OPT_LEVEL=3`),
//! so these are upper bounds, not quiet-machine numbers:
//!
//! | part | N = 1,000 | N = 5,000 |
//! |---|---|---|
//! | full analysis (all descriptors, nodes, edges) | 9.2 s | 49.7 s |
//! | fused BFS: betweenness + closeness + mean path | 0.71 s | – |
//! | Ollivier–Ricci, every edge | 3.4 s | – |
//! | triangles + clustering (both) | 22 ms | – |
//! | Louvain, one seed, weighted | 5.7 ms | – |
//! | algebraic connectivity (sparse) | 262 ms | – |
//! | spectral gap (sparse) | 150 ms | – |
//! | λ_max + eigenvector + Katz | 240 ms | – |
//!
//! The issue's reference (its machine, full set, CPU seconds): NetworkX 13 s / 342 s,
//! python-igraph 0.3 s / 9.7 s at N = 1,000 / 5,000. Not yet re-measured quietly here;
//! N = 20,000 not yet measured.
#![warn(missing_docs)]

pub mod centrality;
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
