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
//! | eigenvector | `eigenvector_centrality(G)`: unweighted, L2; where NetworkX raises after 100 iterations the same iteration goes on, up to 10,000 |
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
//!   the fused BFS replaces three passes with one and is deterministic. (A branch-free
//!   variant of both passes was tried and was no faster.)
//! * Eigenvector and Katz centrality: NetworkX's power iterations written on the
//!   compressed rows ([`centrality`]). rustworkx-core has the same iterations line for
//!   line, but builds a petgraph graph per call: at N = 1,000 the criterion part
//!   λ_max + eigenvector + Katz went from 175 to 85 ms (λ_max still by faer then), the
//!   two iterations here taking 3–7 ms each; rustworkx stays the reference in a property
//!   test (agreement to 1e-12). The products y = A x run on the rows in slices of 8 of
//!   similar degree, summed side by side (sliced ELLPACK), which halved the eigenvector
//!   time at N = 5,000 with the same per-row sums.
//! * λ₂ of both Laplacians and λ_max for Katz's α: faer 0.24's dense self-adjoint
//!   decomposition up to n = 200; above it a Lanczos iteration written here
//!   ([`spectral`]: full reorthogonalisation, thick restarts keeping the top third of
//!   the Ritz vectors of a 96-vector basis) on shifted, deflated matrix-free operators. faer's
//!   Krylov–Schur solver gave the same values at 5–10 times the cost (64–116 ms per
//!   eigenvalue at N = 1,000 against 3–16 ms). Tests check dense against sparse to 1e-8
//!   (the values agree to about 1e-13), with forced restarts too.
//! * Louvain written here after NetworkX's code ([`community`]); no maintained Rust
//!   crate implements it with NetworkX's rules.
//! * Ollivier–Ricci with an exact transport solver written here ([`transport`]): no
//!   maintained exact optimal-transport crate in f64 exists, and entropic (Sinkhorn)
//!   solvers are biased. The hop metric makes every cost 1, 2 or 3, so the primal-dual
//!   (successive shortest path) method needs two max flows and one shortest-path search
//!   per edge; its optimality is certified by LP duality in property tests. It replaced
//!   a transportation simplex (about 17 pivots per edge) at a fifth of the time.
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
//! CPU milliseconds, one rayon thread, on periodic random geometric graphs at density 1
//! and mean degree 28 (`benches/support/rgg.rs`; N = 1,000 / 5,000 / 20,000 have 14.0k
//! / 70.1k / 280k edges): `examples/descriptors_cputime.rs` (median of up to 5 runs,
//! fast parts in 100 ms blocks), dev profile with this crate at opt-level 3
//! (`CARGO_PROFILE_DEV_PACKAGE_ANALYSIS_OPT_LEVEL=3 cargo run --profile dev -p analysis
//! --example descriptors_cputime -- 1000,5000 DIR`; the criterion bench `descriptors`
//! covers the same parts at 1,000 and 5,000). python-igraph 1.0 ran right after on the
//! very same graphs (`OMP_NUM_THREADS=1 benches/reference/igraph_timing.py 1000 5000
//! --edges DIR`); at N = 20,000 on a NumPy draw of the same kind (one session, igraph
//! after ours). The machine was shared with two other agents' builds (load average
//! 4–6), so every number is inflated, ours and the references' alike:
//!
//! | part | N = 1,000 | igraph | N = 5,000 | igraph | N = 20,000 | igraph |
//! |---|---|---|---|---|---|---|
//! | **full analysis** (every descriptor, node and edge metric) | **590** | – | **9,677** | – | **189,640** | – |
//! | fused BFS: betweenness + closeness + mean path | 238 | 265 (173 + 44 + 48) | 6,504 | 9,813 | 135,949 | 263,655 |
//! | Ollivier–Ricci, every edge (exact W₁) | 268 | – | 1,775 | – | 6,439 | – |
//! | triangles + clustering (unweighted and Onnela) | 5.8 | 19 (1.2 + 3.7 + 14.2) | 33 | 151 | 234 | 508 |
//! | Louvain, one seed, weighted | 1.6 | 6.6 | 11 | 77 | 109 | 449 |
//! | algebraic connectivity ² | 13.3–19.0 (was 10.5–11.5) | – | 209–231 (was 296–318) | – | 1,778–2,116 (was 7,017) | – |
//! | spectral gap, unweighted / weighted ² | 10.5–13.6 / 14.7–21.3 (was 8.9–16.6 / 9.8–20.5) | 151 (dense spectrum) | 176–233 / 188–208 (was 240–251 / 270–296) | 22,032 (dense) | 1,515–2,108 / 2,069–3,005 (was 3,799 / 5,360) | – |
//! | λ_max (for Katz) | 3.5 | – | 34 | – | 133 | – |
//! | eigenvector centrality | 1.07 ¹ | 4.3 ¹ | 26.0 ¹ | 33.5 ¹ | 40 | 165 |
//! | Katz centrality | 2.6 | – | 12 | – | 51 | – |
//!
//! ² Remeasured after the thick restart: the binaries before and after it alternated
//! (`descriptors_cputime -- 1000,5000,20000 - algebraic`, then `spectral_gap`), two
//! rounds, load average 3–4; ranges over the rounds ("was": the explicit restart from
//! one Ritz vector with up to 240 vectors; at N = 20,000 one run of it, same session).
//! Values at N = 1,000 against the dense decomposition: 0.89855778075038018 vs
//! …76187, 3.0795855410394424e-2 vs …96634e-2, 2.9630879598091298e-2 vs …92422e-2,
//! 33.226036695646727 vs …47281 (≤ 4.3e-13 relative).
//!
//! ¹ Remeasured after the sliced products (see [`centrality`]); the rest of the table is
//! from before them. Five rounds alternating `descriptors_cputime -- 1000,5000 DIR
//! eigenvector` and `igraph_timing.py 1000 5000 --edges DIR --only eigenvector --repeat
//! 15` on the same graphs, load average 2–3; medians over the rounds (N = 5,000: ours
//! 25.3–34.6 ms, igraph 31.7–45.9 ms, ratio 0.66–0.81 in every round). Before them, on
//! the same graph: 56–60 ms.
//!
//! NetworkX 3.6.1 on the full set less Ollivier–Ricci (which it lacks; `--networkx`),
//! same session, NumPy-drawn graphs: 18.8 s at N = 1,000 and 451 s at 5,000, so the
//! whole analysis here, curvature included, is 32× and 47× faster (58× and 57× on the
//! same set without it). The issue's reference machine gave NetworkX about 7,900 s at
//! N = 20,000, 42× the time above.
//!
//! Against the targets (every part at least igraph's speed, the whole set 30× NetworkX's):
//! met everywhere; closest is eigenvector centrality at N = 5,000 (0.77 of igraph's
//! time, median of five rounds), which keeps NetworkX's power iteration on A + I so as to
//! reproduce NetworkX's values: on that graph it needs 473 products (98 at 1,000, 57 at
//! 20,000), where igraph calls ARPACK. The three Laplacian eigenvalues at N = 20,000 took
//! 16 s with explicit restarts from one Ritz vector and 5.4–7.2 s with thick restarts;
//! at N = 1,000 the thick restart is up to 1.3× slower (a 96-vector basis restarts where
//! 240 vectors converged at once), a few milliseconds.
//!
//! **Second machine.** On a quiet 2-core AMD EPYC (Zen 3; a later session), same
//! commands and graphs (N = 1,000: 13,983 edges; 5,000: 70,143), CPU ms:
//!
//! | part | N = 1,000 | igraph | N = 5,000 | igraph |
//! |---|---|---|---|---|
//! | full analysis | 539, 550, 571 (three runs) | – | 8,271 ³ | – |
//! | fused BFS: betweenness + closeness + mean path | 224 | 297 (196 + 51 + 50) | 6,071 | 9,281 |
//! | Ollivier–Ricci | 243–247 (was 266–269 ³) | – | 1,272–1,302 (was 1,410–1,478 ³) | – |
//! | triangles + clustering | 9.0 | 23 (1.1 + 3.9 + 18.0) | 42 | 131 |
//! | Louvain, one seed | 3.2 | 7.0 | 15 | 49 |
//! | algebraic connectivity / spectral gaps | 28 / 15 / 22 | 158 (dense) | 248 / 216 / 240 | 12,266 (dense) |
//! | eigenvector centrality | 1.35 | 5.2 | 30.7, 32.0, 32.0 | 38.1, 36.1, 35.8 |
//!
//! (igraph: median of 5 calls; eigenvector at 5,000: three alternating rounds of
//! `--only eigenvector --repeat 15`.) NetworkX on the same N = 1,000 graph, three runs
//! alternating with ours: 16.31, 15.86, 16.11 s, i.e. 29× the whole analysis here with
//! the curvature included (median against median) and 53× on the set NetworkX computes
//! (the full analysis less the curvature part). ³ Before the source-mask hop distances
//! of [`ricci`] (old and new binaries alternated three times).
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
