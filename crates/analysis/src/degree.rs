//! Degree statistics: mean, median, degree assortativity and the rich-club coefficient.

use crate::graph::Graph;

/// Mean degree 2E/N over all nodes (isolated ones included); NaN for N = 0.
pub fn mean_degree(g: &Graph) -> f64 {
    let n = g.node_count();
    if n == 0 { f64::NAN } else { 2.0 * g.edge_count() as f64 / n as f64 }
}

/// Median degree over all nodes, the mean of the two middle values for even N
/// (`numpy.median`); NaN for N = 0.
pub fn median_degree(g: &Graph) -> f64 {
    let mut d = g.degrees();
    let n = d.len();
    if n == 0 {
        return f64::NAN;
    }
    d.sort_unstable();
    if n % 2 == 1 { d[n / 2] as f64 } else { (d[n / 2 - 1] + d[n / 2]) as f64 / 2.0 }
}

/// NetworkX `degree_assortativity_coefficient(G)` (unweighted): the Pearson
/// correlation of the degrees at the two ends of every edge, each edge counted in both
/// directions. Computed from centred sums (NetworkX sums raw moments; the two agree to
/// rounding). NaN when it is undefined: no edges, or every edge end has the same degree
/// (a regular graph, where NetworkX also returns NaN).
pub fn assortativity(g: &Graph) -> f64 {
    let m = g.edge_count();
    if m == 0 {
        return f64::NAN;
    }
    let deg: Vec<f64> = g.degrees().into_iter().map(|k| k as f64).collect();
    let arcs = 2.0 * m as f64;
    let mu = g.edges().iter().map(|&(i, j)| deg[i as usize] + deg[j as usize]).sum::<f64>() / arcs;
    let mut cov = 0.0;
    let mut var = 0.0;
    for &(i, j) in g.edges() {
        let (a, b) = (deg[i as usize] - mu, deg[j as usize] - mu);
        cov += 2.0 * a * b;
        var += a * a + b * b;
    }
    if var == 0.0 { f64::NAN } else { cov / var }
}

/// Python's `round` (half to even), used for k = round(mean degree).
pub fn rich_club_k(g: &Graph) -> Option<usize> {
    let m = mean_degree(g);
    if m.is_nan() { None } else { Some(m.round_ties_even() as usize) }
}

/// NetworkX `rich_club_coefficient(G, normalized=False)[k]`: with N_k nodes of degree
/// greater than k and E_k edges among them, φ(k) = 2E_k / (N_k(N_k − 1)). NaN where
/// NetworkX has no entry: fewer than two nodes of degree > k. (NetworkX normalises by
/// default against randomised graphs; this is the unnormalised value.)
pub fn rich_club(g: &Graph, k: usize) -> f64 {
    let deg = g.degrees();
    let nk = deg.iter().filter(|&&d| d > k).count();
    if nk < 2 {
        return f64::NAN;
    }
    let ek = g.edges().iter().filter(|&&(i, j)| deg[i as usize] > k && deg[j as usize] > k).count();
    2.0 * ek as f64 / (nk as f64 * (nk - 1) as f64)
}
