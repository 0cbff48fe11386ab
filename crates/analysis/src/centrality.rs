//! Eigenvector and Katz centrality: NetworkX's power iterations, written on the
//! compressed rows of [`Graph`].
//!
//! rustworkx-core implements the same iterations line for line, but on a petgraph
//! graph built for each call and with hash-map node weights; at N = 1,000 (mean degree
//! 28) λ_max + both centralities took 175 ms with it and 85 ms with the loops below (3–7
//! ms each; the rest was λ_max, by faer's solver then), which perform the same
//! arithmetic (only the order of each neighbour sum differs, at round-off). It stays
//! the cross-check in the tests (`centralities_match_rustworkx`).

use crate::graph::Graph;

/// Iteration limit here, where NetworkX's 100 iterations are not enough.
pub const EIGENVECTOR_MAX_ITER: usize = 10_000;
/// NetworkX's `max_iter` for Katz centrality.
pub const KATZ_MAX_ITER: usize = 1000;
/// NetworkX's tolerance (per node) for both power iterations.
pub const TOL: f64 = 1e-6;
/// Katz's α as a fraction of 1/λ_max.
pub const KATZ_ALPHA_FRACTION: f64 = 0.9;

/// y = A x (unweighted), as a sum over each node's sorted neighbours.
fn adjacency_times(g: &Graph, x: &[f64], y: &mut [f64]) {
    for (v, yv) in y.iter_mut().enumerate() {
        *yv = g.neighbours(v).iter().map(|&u| x[u as usize]).sum();
    }
}

fn l1_change(x: &[f64], last: &[f64]) -> f64 {
    x.iter().zip(last).map(|(a, b)| (a - b).abs()).sum()
}

fn l2_normalise(x: &mut [f64]) {
    let norm = x.iter().map(|v| v * v).sum::<f64>().sqrt();
    let norm = if norm == 0.0 { 1.0 } else { norm };
    x.iter_mut().for_each(|v| *v /= norm);
}

/// NetworkX `eigenvector_centrality(G)` (unweighted): power iteration on A + I from
/// the all-ones vector scaled to sum 1, L2-normalised each step, stopping when
/// Σ|x − x_prev| < n·1e-6. NetworkX raises after 100 iterations; here the iteration
/// goes on up to 10,000 before giving NaN for every node (same fixed point, so
/// converged values agree with NetworkX's to its tolerance). An edgeless graph gives
/// 1/√n everywhere, as in NetworkX.
pub fn eigenvector(g: &Graph) -> Vec<f64> {
    let n = g.node_count();
    if n == 0 {
        return vec![];
    }
    // NetworkX stops after 100 iterations; iterating on instead of restarting gives
    // the same sequence, so a graph that converges within 100 gets NetworkX's answer.
    let mut ax = vec![0.0; n];
    let mut x = vec![1.0 / n as f64; n];
    let mut last = vec![0.0; n];
    for _ in 0..EIGENVECTOR_MAX_ITER {
        last.copy_from_slice(&x);
        adjacency_times(g, &last, &mut ax);
        x.iter_mut().zip(&ax).for_each(|(xv, a)| *xv += a);
        l2_normalise(&mut x);
        if l1_change(&x, &last) < n as f64 * TOL {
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
    let mut x = vec![0.0; n];
    let mut last = vec![0.0; n];
    for _ in 0..KATZ_MAX_ITER {
        last.copy_from_slice(&x);
        adjacency_times(g, &last, &mut x);
        x.iter_mut().for_each(|v| *v = alpha * *v + 1.0);
        if l1_change(&x, &last) < n as f64 * TOL {
            // NetworkX multiplies by 1/‖x‖ here (and divides by ‖x‖ in eigenvector).
            let s = 1.0 / x.iter().map(|v| v * v).sum::<f64>().sqrt();
            x.iter_mut().for_each(|v| *v *= s);
            return x;
        }
    }
    vec![f64::NAN; n]
}
