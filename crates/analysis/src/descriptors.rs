//! One step's analysis: every descriptor of model.md §7, the per-node centralities and
//! the per-edge curvature, each with the convention written on its field.
//!
//! Exact for every graph of at most [`AnalysisConfig::path_sources`] nodes (the
//! library's default has no limit). Above it, the three shortest-path outputs (mean
//! shortest path, closeness, betweenness) are estimated from that many BFS sources
//! drawn with the seed ([`crate::paths`], after Brandes & Pich 2007 and Eppstein & Wang
//! 2004); every other output is exact at any size.

use rayon::prelude::*;

use crate::centrality;
use crate::clustering::clustering;
use crate::community::{louvain, modularity};
use crate::degree;
use crate::error::{Error, Result};
use crate::graph::Graph;
use crate::paths::{components, path_metrics_for};
use crate::ricci::ollivier_ricci;
use crate::spectral::{self, Solver};

/// Analysis settings. Every default is the issue's convention.
#[derive(Debug, Clone, PartialEq)]
pub struct AnalysisConfig {
    /// Louvain runs per weighting (seeds `seed`, `seed + 1`, ...). Default 5.
    pub louvain_seeds: usize,
    /// First Louvain seed. Default 1 (the stage uses the scene's seed).
    pub seed: u64,
    /// Louvain resolution γ. Default 1 (NetworkX's default).
    pub resolution: f64,
    /// Louvain stopping threshold on the modularity gain per level. Default 1e-7
    /// (NetworkX's default).
    pub threshold: f64,
    /// Ollivier–Ricci idleness α. Default 0.5.
    pub ricci_alpha: f64,
    /// Eigen-solver choice. Default [`Solver::Auto`].
    pub solver: Solver,
    /// Compute per-node centralities. Default true.
    pub node_metrics: bool,
    /// Compute per-edge curvature. Default true.
    pub edge_metrics: bool,
    /// Most BFS sources of the shortest-path outputs: a graph of at most this many nodes
    /// uses every node (exact); a larger one this many, drawn uniformly without
    /// replacement with `seed` ([`crate::paths::sample_sources`]), and the mean shortest
    /// path, closeness and betweenness are estimates. At least 2. Default
    /// [`usize::MAX`] (always exact); the stage takes the scene's
    /// `topology.path_sources`.
    pub path_sources: usize,
}

impl Default for AnalysisConfig {
    fn default() -> Self {
        Self {
            louvain_seeds: 5,
            seed: 1,
            resolution: 1.0,
            threshold: 1e-7,
            ricci_alpha: 0.5,
            solver: Solver::Auto,
            node_metrics: true,
            edge_metrics: true,
            path_sources: usize::MAX,
        }
    }
}

impl AnalysisConfig {
    /// Checks the ranges: at least one Louvain seed, γ > 0, threshold ≥ 0, α ∈ [0, 1),
    /// at least two path sources.
    pub fn validate(&self) -> Result<()> {
        if self.louvain_seeds == 0 {
            return Err(Error::Config { key: "louvain_seeds", value: "0".into(), limit: "must be >= 1" });
        }
        if self.path_sources < 2 {
            return Err(Error::Config {
                key: "path_sources",
                value: self.path_sources.to_string(),
                limit: "must be >= 2",
            });
        }
        if !(self.resolution > 0.0 && self.resolution.is_finite()) {
            return Err(Error::Config {
                key: "resolution",
                value: self.resolution.to_string(),
                limit: "must be finite and > 0",
            });
        }
        if !(self.threshold >= 0.0 && self.threshold.is_finite()) {
            return Err(Error::Config {
                key: "threshold",
                value: self.threshold.to_string(),
                limit: "must be finite and >= 0",
            });
        }
        if !(0.0..1.0).contains(&self.ricci_alpha) {
            return Err(Error::Config {
                key: "ricci_alpha",
                value: self.ricci_alpha.to_string(),
                limit: "must be in [0, 1)",
            });
        }
        Ok(())
    }
}

/// Optional per-node data: orientation angle θ and net pair force Σ_j f_ij.
#[derive(Debug, Clone, Copy)]
pub struct NodeData<'a> {
    /// θ_i in radians.
    pub theta: &'a [f64],
    /// Σ_j f_ij per node, (x, y).
    pub force: &'a [[f64; 2]],
}

/// The per-step descriptors. NaN means undefined for this graph; each field says when.
#[derive(Debug, Clone, PartialEq)]
pub struct Descriptors {
    /// Number of nodes N.
    pub nodes: usize,
    /// Number of undirected edges E.
    pub edges: usize,
    /// 2E/N over all nodes; NaN for N = 0.
    pub mean_degree: f64,
    /// Median degree (mean of the two middle values for even N); NaN for N = 0.
    pub median_degree: f64,
    /// NetworkX `average_clustering(G)`: unweighted, zeros counted; NaN for N = 0.
    pub avg_clustering: f64,
    /// NetworkX `average_clustering(G, weight=...)` (Onnela, ŵ = w/max w); NaN for
    /// N = 0 or when every weight is 0.
    pub avg_clustering_weighted: f64,
    /// NetworkX `degree_assortativity_coefficient(G)`; NaN without edges or for a
    /// regular graph (zero degree variance).
    pub assortativity: f64,
    /// λ₂ of the unweighted normalised Laplacian I − D^-½AD^-½; 0 if disconnected
    /// (λ = 0 has multiplicity = number of components); NaN for N < 2.
    pub spectral_gap: f64,
    /// The same with force-magnitude weights; 0 if the positive-weight edges leave the
    /// graph disconnected; NaN for N < 2.
    pub spectral_gap_weighted: f64,
    /// λ₂ of D − A (unweighted); 0 if disconnected (NetworkX `algebraic_connectivity`);
    /// NaN for N < 2 (NetworkX raises).
    pub algebraic_connectivity: f64,
    /// Mean over seeds of the modularity of the weighted Louvain partition; NaN when the
    /// total weight is 0.
    pub modularity: f64,
    /// Sample standard deviation (n − 1) of that modularity over seeds; 0 for one seed.
    pub modularity_std: f64,
    /// Mean over seeds of the unweighted Louvain modularity; NaN without edges.
    pub modularity_unweighted: f64,
    /// Sample standard deviation of the unweighted modularity over seeds.
    pub modularity_unweighted_std: f64,
    /// Population variance over particles of cos(θ_i − ∠Σ_j f_ij) (0.5 for random
    /// alignment); particles with zero net force are left out; NaN without node data
    /// or when no particle has a net force.
    pub force_alignment_variance: f64,
    /// Σ over undirected edges of the weight (‖f_ij‖ in the pipeline).
    pub interaction_strength: f64,
    /// Mean edge length; NaN without distances or edges.
    pub avg_edge_distance: f64,
    /// Population variance of edge length; NaN without distances or edges.
    pub distance_variance: f64,
    /// Distinct triangles.
    pub triangles: u64,
    /// Mean hop distance over ordered pairs in the largest component (ties: the
    /// component with the smallest node id); 0 for a one-node component; NaN for N = 0.
    /// Estimated when N > [`AnalysisConfig::path_sources`] (mean over the sampled
    /// sources in that component).
    pub avg_shortest_path: f64,
    /// Whether the graph is connected (false for N = 0, true for N = 1).
    pub connected: bool,
    /// Number of connected components (isolated nodes count).
    pub components: usize,
    /// Component sizes, largest first.
    pub component_sizes: Vec<usize>,
    /// Size of the largest component.
    pub largest_component: usize,
    /// k = round(mean degree), half to even (Python's `round`).
    pub rich_club_k: Option<usize>,
    /// Unnormalised rich-club coefficient φ(k) (NetworkX
    /// `rich_club_coefficient(G, normalized=False)[k]`); NaN when fewer than two nodes
    /// have degree > k (NetworkX has no entry), e.g. for every regular graph.
    pub rich_club: f64,
}

/// Per-node metrics, indexed by node id.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct NodeMetrics {
    /// Degree.
    pub degree: Vec<usize>,
    /// NetworkX `clustering(G)`, unweighted.
    pub clustering: Vec<f64>,
    /// NetworkX `closeness_centrality(G)` (hops, wf_improved = True); when N >
    /// [`AnalysisConfig::path_sources`], estimated from the mean distance to the
    /// sampled sources (exact for the sources themselves).
    pub closeness: Vec<f64>,
    /// NetworkX `betweenness_centrality(G)` (normalised, endpoints excluded); when N >
    /// [`AnalysisConfig::path_sources`], NetworkX's `betweenness_centrality(G, k)`
    /// estimator (Brandes & Pich 2007) on the sampled sources.
    pub betweenness: Vec<f64>,
    /// NetworkX `eigenvector_centrality(G)` (unweighted, L2-normalised).
    pub eigenvector: Vec<f64>,
    /// NetworkX `katz_centrality(G, alpha=0.9/λ_max, beta=1)` (unweighted, L2).
    pub katz: Vec<f64>,
}

/// Everything computed for one graph.
#[derive(Debug, Clone, PartialEq)]
pub struct Analysis {
    /// Graph-level descriptors.
    pub descriptors: Descriptors,
    /// Per-node metrics (empty vectors when disabled).
    pub nodes: NodeMetrics,
    /// Ollivier–Ricci curvature per edge, aligned with [`Graph::edges`] (empty when
    /// disabled).
    pub ricci: Vec<f64>,
}

fn mean_std(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let std = if x.len() > 1 { (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt() } else { 0.0 };
    (mean, std)
}

fn population_mean_var(x: &[f64]) -> (f64, f64) {
    if x.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    (mean, x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n)
}

/// The weighted and unweighted Louvain modularity, mean and sample std over
/// `cfg.louvain_seeds` seeds (runs in parallel, collected in seed order).
pub fn louvain_modularity(g: &Graph, cfg: &AnalysisConfig) -> [(f64, f64); 2] {
    let unweighted = g.unweighted();
    let runs: Vec<(f64, f64)> = (0..cfg.louvain_seeds as u64)
        .into_par_iter()
        .map(|k| {
            let s = cfg.seed.wrapping_add(k);
            let qw = modularity(g, &louvain(g, true, cfg.resolution, cfg.threshold, s), true, cfg.resolution);
            let qu = modularity(
                &unweighted,
                &louvain(&unweighted, false, cfg.resolution, cfg.threshold, s),
                false,
                cfg.resolution,
            );
            (qw, qu)
        })
        .collect();
    let qw: Vec<f64> = runs.iter().map(|r| r.0).collect();
    let qu: Vec<f64> = runs.iter().map(|r| r.1).collect();
    [mean_std(&qw), mean_std(&qu)]
}

/// Analyses one graph. `dist` (one per edge, finite, ≥ 0) gives the edge lengths;
/// `nodes` the orientations and net forces for the alignment descriptor.
///
/// ```
/// let g = analysis::Graph::new(3, &[(0, 1), (1, 2), (0, 2)], None).unwrap();
/// let a = analysis::analyse(&g, None, None, &Default::default()).unwrap();
/// assert_eq!(a.descriptors.triangles, 1);
/// assert!((a.ricci[0] - 0.75).abs() < 1e-12);
/// ```
pub fn analyse(g: &Graph, dist: Option<&[f64]>, nodes: Option<NodeData<'_>>, cfg: &AnalysisConfig) -> Result<Analysis> {
    cfg.validate()?;
    let n = g.node_count();
    let m = g.edge_count();
    if let Some(d) = dist {
        if d.len() != m {
            return Err(Error::Length { what: "distances", got: d.len(), expected: m });
        }
        for (e, &value) in d.iter().enumerate() {
            if !value.is_finite() || value < 0.0 {
                let (i, j) = g.edges()[e];
                return Err(Error::BadWeight { edge: e, i, j, what: "distance", value });
            }
        }
    }
    if let Some(nd) = nodes {
        if nd.theta.len() != n {
            return Err(Error::Length { what: "theta", got: nd.theta.len(), expected: n });
        }
        if nd.force.len() != n {
            return Err(Error::Length { what: "net forces", got: nd.force.len(), expected: n });
        }
        for v in 0..n {
            for (what, value) in [("theta", nd.theta[v]), ("force_x", nd.force[v][0]), ("force_y", nd.force[v][1])] {
                if !value.is_finite() {
                    return Err(Error::BadNodeValue { node: v, what, value });
                }
            }
        }
    }

    let comps = components(g, false);
    let connected = comps.count() == 1;
    let clust = clustering(g);
    let paths = path_metrics_for(g, &comps, cfg.path_sources, cfg.seed);

    let spectral_gap = if n < 2 {
        f64::NAN
    } else if !connected {
        0.0
    } else {
        spectral::normalized_gap(g, false, cfg.solver)?
    };
    let spectral_gap_weighted = if n < 2 {
        f64::NAN
    } else if components(g, true).count() != 1 {
        0.0
    } else {
        spectral::normalized_gap(g, true, cfg.solver)?
    };
    let algebraic_connectivity = if n < 2 {
        f64::NAN
    } else if !connected {
        0.0
    } else {
        spectral::fiedler_value(g, cfg.solver)?
    };
    let [(modularity, modularity_std), (modularity_unweighted, modularity_unweighted_std)] = louvain_modularity(g, cfg);

    let force_alignment_variance = match nodes {
        None => f64::NAN,
        Some(nd) => {
            let c: Vec<f64> = (0..n)
                .filter(|&v| nd.force[v] != [0.0, 0.0])
                .map(|v| (nd.theta[v] - nd.force[v][1].atan2(nd.force[v][0])).cos())
                .collect();
            population_mean_var(&c).1
        }
    };
    let (avg_edge_distance, distance_variance) = dist.map_or((f64::NAN, f64::NAN), population_mean_var);
    let mut component_sizes = comps.sizes.clone();
    component_sizes.sort_unstable_by(|a, b| b.cmp(a));
    let rich_club_k = degree::rich_club_k(g);

    let descriptors = Descriptors {
        nodes: n,
        edges: m,
        mean_degree: degree::mean_degree(g),
        median_degree: degree::median_degree(g),
        avg_clustering: clust.average(),
        avg_clustering_weighted: clust.average_weighted(),
        assortativity: degree::assortativity(g),
        spectral_gap,
        spectral_gap_weighted,
        algebraic_connectivity,
        modularity,
        modularity_std,
        modularity_unweighted,
        modularity_unweighted_std,
        force_alignment_variance,
        interaction_strength: g.weights().iter().sum(),
        avg_edge_distance,
        distance_variance,
        triangles: clust.total_triangles(),
        avg_shortest_path: paths.avg_shortest_path,
        connected,
        components: comps.count(),
        component_sizes,
        largest_component: comps.largest_size(),
        rich_club_k,
        rich_club: rich_club_k.map_or(f64::NAN, |k| degree::rich_club(g, k)),
    };

    let node_metrics = if cfg.node_metrics {
        let lambda_max = spectral::adjacency_max(g, cfg.solver)?;
        NodeMetrics {
            degree: g.degrees(),
            clustering: clust.local,
            closeness: paths.closeness,
            betweenness: paths.betweenness,
            eigenvector: centrality::eigenvector(g),
            katz: centrality::katz(g, lambda_max),
        }
    } else {
        NodeMetrics::default()
    };
    let ricci = if cfg.edge_metrics { ollivier_ricci(g, cfg.ricci_alpha)? } else { vec![] };
    Ok(Analysis { descriptors, nodes: node_metrics, ricci })
}
