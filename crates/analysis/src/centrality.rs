//! Eigenvector and Katz centrality through rustworkx-core (whose power iterations are
//! line-for-line NetworkX's), with Katz's α set from the spectral radius.

use std::convert::Infallible;

use rustworkx_core::centrality::{eigenvector_centrality, katz_centrality};
use rustworkx_core::petgraph::graph::{NodeIndex, UnGraph};

use crate::graph::Graph;

/// NetworkX's `max_iter` for eigenvector centrality.
pub const EIGENVECTOR_MAX_ITER: usize = 100;
/// Retry limit when NetworkX's 100 iterations are not enough.
pub const EIGENVECTOR_RETRY_ITER: usize = 10_000;
/// NetworkX's tolerance (per node) for both power iterations.
pub const TOL: f64 = 1e-6;
/// Katz's α as a fraction of 1/λ_max.
pub const KATZ_ALPHA_FRACTION: f64 = 0.9;

fn petgraph(g: &Graph) -> UnGraph<(), ()> {
    let mut pg = UnGraph::<(), ()>::with_capacity(g.node_count(), g.edge_count());
    for _ in 0..g.node_count() {
        pg.add_node(());
    }
    for &(i, j) in g.edges() {
        pg.add_edge(NodeIndex::new(i as usize), NodeIndex::new(j as usize), ());
    }
    pg
}

/// NetworkX `eigenvector_centrality(G)` (unweighted): power iteration on A + I from
/// the all-ones vector, L2-normalised each step, stopping when Σ|x − x_prev| < n·1e-6.
/// NetworkX raises after 100 iterations; here the iteration is retried up to 10,000
/// before giving NaN for every node (same fixed point, so converged values agree with
/// NetworkX's to its tolerance). An edgeless graph gives 1/√n everywhere, as in NetworkX.
pub fn eigenvector(g: &Graph) -> Vec<f64> {
    let n = g.node_count();
    if n == 0 {
        return vec![];
    }
    let pg = petgraph(g);
    let one = |_| Ok::<f64, Infallible>(1.0);
    for max_iter in [EIGENVECTOR_MAX_ITER, EIGENVECTOR_RETRY_ITER] {
        if let Ok(Some(x)) = eigenvector_centrality(&pg, one, Some(max_iter), Some(TOL)) {
            return x;
        }
    }
    vec![f64::NAN; n]
}

/// NetworkX `katz_centrality(G, alpha=0.9/λ_max, beta=1, normalized=True)`
/// (unweighted): iterate x ← αAx + β from x = 0 until Σ|x − x_prev| < n·1e-6 (at most
/// 1000 iterations, NetworkX's limit), then L2-normalise. α = 0.9/λ_max(A) keeps the
/// series convergent (NetworkX's default α = 0.1 diverges once λ_max > 10). Without
/// edges x = β, i.e. 1/√n. NaN for every node if it does not converge.
pub fn katz(g: &Graph, lambda_max: f64) -> Vec<f64> {
    let n = g.node_count();
    if n == 0 {
        return vec![];
    }
    let alpha = if lambda_max > 0.0 { KATZ_ALPHA_FRACTION / lambda_max } else { 0.0 };
    let pg = petgraph(g);
    let one = |_| Ok::<f64, Infallible>(1.0);
    match katz_centrality(&pg, one, Some(alpha), None, Some(1.0), None, Some(TOL)) {
        Ok(Some(x)) => x,
        _ => vec![f64::NAN; n],
    }
}
