//! Triangles and clustering coefficients, unweighted and Onnela-weighted.
//!
//! For each node v its neighbours are stamped (with the weight of the arc to v); every
//! neighbour u then scans its own neighbours w > u and finds the triangles {v, u, w} by
//! one array lookup: Σ_u deg(u)² work in all, parallel over nodes (each node's result
//! is computed alone, so the output does not depend on the thread count).

use rayon::prelude::*;

use crate::graph::Graph;

/// Per-node triangle counts and clustering.
#[derive(Debug, Clone, PartialEq)]
pub struct Clustering {
    /// Triangles through each node.
    pub triangles: Vec<u64>,
    /// Local clustering, NetworkX `clustering(G)` (unweighted):
    /// c(v) = 2T(v) / (k(k − 1)), 0 for k < 2.
    pub local: Vec<f64>,
    /// Onnela's weighted clustering, NetworkX `clustering(G, weight=...)`:
    /// c(v) = 2/(k(k − 1)) Σ_{triangles vuw} (ŵ_vu ŵ_uw ŵ_wv)^(1/3), ŵ = w / max(w)
    /// over all edges; 0 for k < 2. All NaN when every edge weight is 0 (ŵ undefined).
    pub local_weighted: Vec<f64>,
}

impl Clustering {
    /// Distinct triangles: Σ_v T(v) / 3 (NetworkX `sum(triangles(G).values()) / 3`).
    pub fn total_triangles(&self) -> u64 {
        self.triangles.iter().sum::<u64>() / 3
    }

    /// NetworkX `average_clustering(G)`: mean of the unweighted local clustering over
    /// all nodes, zeros counted; NaN for the empty graph.
    pub fn average(&self) -> f64 {
        mean(&self.local)
    }

    /// NetworkX `average_clustering(G, weight=...)` (Onnela), zeros counted; NaN for
    /// the empty graph or when every weight is 0.
    pub fn average_weighted(&self) -> f64 {
        mean(&self.local_weighted)
    }
}

fn mean(x: &[f64]) -> f64 {
    if x.is_empty() { f64::NAN } else { x.iter().sum::<f64>() / x.len() as f64 }
}

/// Triangles and clustering of every node.
pub fn clustering(g: &Graph) -> Clustering {
    let n = g.node_count();
    let max_w = g.weights().iter().copied().fold(0.0f64, f64::max);
    let scale = if g.edge_count() == 0 { 1.0 } else { max_w };
    let weights = g.weights();
    let block = n.div_ceil(crate::paths::BLOCKS).max(1);
    let per_block: Vec<Vec<(u64, f64, f64)>> = (0..n.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            // stamp[u] = v + 1 when u is a neighbour of the current v; wv[u] = ŵ(v, u).
            let mut stamp = vec![0u32; n];
            let mut wv = vec![0.0f64; n];
            let lo = b * block;
            let hi = (lo + block).min(n);
            let mut out = Vec::with_capacity(hi - lo);
            for v in lo..hi {
                let tag = v as u32 + 1;
                for (&u, &e) in g.neighbours(v).iter().zip(g.neighbour_edges(v)) {
                    stamp[u as usize] = tag;
                    wv[u as usize] = weights[e as usize] / scale;
                }
                let mut t = 0u64;
                let mut wt = 0.0f64;
                for &u in g.neighbours(v) {
                    let u = u as usize;
                    for (&w, &e) in g.neighbours(u).iter().zip(g.neighbour_edges(u)) {
                        let w = w as usize;
                        if w > u && stamp[w] == tag {
                            t += 1;
                            wt += (wv[u] * (weights[e as usize] / scale) * wv[w]).cbrt();
                        }
                    }
                }
                let k = g.degree(v) as f64;
                let denom = k * (k - 1.0);
                let (c, cw) = if g.degree(v) < 2 { (0.0, 0.0) } else { (2.0 * t as f64 / denom, 2.0 * wt / denom) };
                out.push((t, c, cw));
            }
            out
        })
        .collect();
    let mut triangles = Vec::with_capacity(n);
    let mut local = Vec::with_capacity(n);
    let mut local_weighted = Vec::with_capacity(n);
    for (t, c, cw) in per_block.into_iter().flatten() {
        triangles.push(t);
        local.push(c);
        local_weighted.push(if scale > 0.0 { cw } else { f64::NAN });
    }
    Clustering { triangles, local, local_weighted }
}
