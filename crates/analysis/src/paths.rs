//! Connected components and everything that needs a breadth-first search from every
//! source: betweenness, closeness and the mean shortest-path length, fused into one
//! BFS per source (the O(N·E) part of the analysis).
//!
//! The BFS runs on plain arrays (distance, path count, dependency, a queue that is also
//! the order stack), reset only where it wrote. Sources are split into at most
//! [`BLOCKS`] fixed blocks that depend only on N; rayon runs the blocks in parallel and
//! their betweenness partial sums are added in block order, so the result is bitwise
//! the same for any thread count.

use rayon::prelude::*;

use crate::graph::Graph;

/// Number of fixed source blocks (an upper bound on useful parallelism, and on the
/// partial betweenness vectors held at once).
pub const BLOCKS: usize = 64;

/// Connected components, labelled in order of their smallest node id.
#[derive(Debug, Clone, PartialEq)]
pub struct Components {
    /// Component label of each node (0 is the component of node 0).
    pub label: Vec<u32>,
    /// Size of each component, indexed by label.
    pub sizes: Vec<usize>,
}

impl Components {
    /// Number of components (0 for the empty graph; an isolated node is one).
    pub fn count(&self) -> usize {
        self.sizes.len()
    }

    /// Label of the largest component; ties go to the lowest label (the component
    /// holding the smallest node id). `None` for the empty graph.
    pub fn largest(&self) -> Option<u32> {
        let mut best: Option<(usize, u32)> = None;
        for (c, &s) in self.sizes.iter().enumerate() {
            if best.is_none_or(|(bs, _)| s > bs) {
                best = Some((s, c as u32));
            }
        }
        best.map(|(_, c)| c)
    }

    /// Size of the largest component (0 for the empty graph).
    pub fn largest_size(&self) -> usize {
        self.sizes.iter().copied().max().unwrap_or(0)
    }
}

/// Connected components by BFS, optionally keeping only edges with positive weight
/// (the weighted spectral gap treats a zero-weight edge as absent).
pub fn components(g: &Graph, positive_weight_only: bool) -> Components {
    let n = g.node_count();
    let mut label = vec![u32::MAX; n];
    let mut sizes = Vec::new();
    let mut queue = Vec::with_capacity(n);
    let w = g.weights();
    for s in 0..n {
        if label[s] != u32::MAX {
            continue;
        }
        let c = sizes.len() as u32;
        label[s] = c;
        queue.clear();
        queue.push(s as u32);
        let mut head = 0;
        while head < queue.len() {
            let v = queue[head] as usize;
            head += 1;
            for (&u, &e) in g.neighbours(v).iter().zip(g.neighbour_edges(v)) {
                if positive_weight_only && w[e as usize] <= 0.0 {
                    continue;
                }
                if label[u as usize] == u32::MAX {
                    label[u as usize] = c;
                    queue.push(u);
                }
            }
        }
        sizes.push(queue.len());
    }
    Components { label, sizes }
}

/// Results of the all-sources BFS.
#[derive(Debug, Clone, PartialEq)]
pub struct PathMetrics {
    /// Betweenness per node, NetworkX `betweenness_centrality(G)` defaults: shortest
    /// hop paths, endpoints excluded, normalised by 1/((n−1)(n−2)) for n > 2 (which for
    /// an undirected graph, summing over ordered pairs, is 2/((n−1)(n−2)) per unordered
    /// pair: the centre of a star scores 1); no scaling for n ≤ 2 (all zeros).
    pub betweenness: Vec<f64>,
    /// Closeness per node, NetworkX `closeness_centrality(G, wf_improved=True)`: with
    /// r nodes reachable from u (u excluded) at total hop distance S,
    /// C(u) = (r/S)·(r/(n−1)); 0 when S = 0 (isolated node) or n = 1.
    pub closeness: Vec<f64>,
    /// Mean hop distance over ordered pairs of distinct nodes of the largest component
    /// (NetworkX `average_shortest_path_length` on that component): Σd / (n_c(n_c − 1)),
    /// 0 for a one-node component, NaN for the empty graph.
    pub avg_shortest_path: f64,
}

struct Scratch {
    dist: Vec<u32>,
    sigma: Vec<f64>,
    delta: Vec<f64>,
    order: Vec<u32>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self { dist: vec![u32::MAX; n], sigma: vec![0.0; n], delta: vec![0.0; n], order: Vec::with_capacity(n) }
    }
}

/// One source: BFS with path counts, then Brandes' dependency accumulation into `bc`.
/// Returns (reachable count excluding s, total distance).
fn single_source(g: &Graph, s: usize, sc: &mut Scratch, bc: &mut [f64]) -> (u64, u64) {
    let Scratch { dist, sigma, delta, order } = sc;
    order.clear();
    dist[s] = 0;
    sigma[s] = 1.0;
    order.push(s as u32);
    let mut head = 0;
    let mut total = 0u64;
    while head < order.len() {
        let v = order[head] as usize;
        head += 1;
        let dv = dist[v];
        let sv = sigma[v];
        total += dv as u64;
        for &u in g.neighbours(v) {
            let u = u as usize;
            if dist[u] == u32::MAX {
                dist[u] = dv + 1;
                order.push(u as u32);
            }
            if dist[u] == dv + 1 {
                sigma[u] += sv;
            }
        }
    }
    // Dependencies in order of non-increasing distance (Brandes 2001, eq. 6):
    // δ(v) = Σ_{w: v is a predecessor of w} σ(v)/σ(w) (1 + δ(w)).
    for &w in order.iter().rev() {
        let w = w as usize;
        let dw = dist[w];
        if dw == 0 {
            continue;
        }
        let coeff = (1.0 + delta[w]) / sigma[w];
        for &v in g.neighbours(w) {
            let v = v as usize;
            if dist[v] + 1 == dw {
                delta[v] += sigma[v] * coeff;
            }
        }
        bc[w] += delta[w];
    }
    let reached = order.len() as u64 - 1;
    for &v in order.iter() {
        let v = v as usize;
        dist[v] = u32::MAX;
        sigma[v] = 0.0;
        delta[v] = 0.0;
    }
    (reached, total)
}

/// Betweenness, closeness and the largest component's mean path length, from one BFS
/// per source, in parallel over fixed source blocks (deterministic; see module docs).
pub fn path_metrics(g: &Graph, comps: &Components) -> PathMetrics {
    let n = g.node_count();
    if n == 0 {
        return PathMetrics { betweenness: vec![], closeness: vec![], avg_shortest_path: f64::NAN };
    }
    let block = n.div_ceil(BLOCKS);
    let largest = comps.largest().unwrap_or(0);
    let parts: Vec<(Vec<f64>, Vec<f64>, u64)> = (0..n.div_ceil(block))
        .into_par_iter()
        .map(|b| {
            let mut sc = Scratch::new(n);
            let mut bc = vec![0.0; n];
            let lo = b * block;
            let hi = (lo + block).min(n);
            let mut close = Vec::with_capacity(hi - lo);
            let mut lcc_total = 0u64;
            for s in lo..hi {
                let (r, total) = single_source(g, s, &mut sc, &mut bc);
                close.push(if total > 0 && n > 1 {
                    (r as f64 / total as f64) * (r as f64 / (n - 1) as f64)
                } else {
                    0.0
                });
                if comps.label[s] == largest {
                    lcc_total += total;
                }
            }
            (bc, close, lcc_total)
        })
        .collect();
    let mut betweenness = vec![0.0; n];
    let mut closeness = Vec::with_capacity(n);
    let mut lcc_total = 0u64;
    for (bc, close, t) in parts {
        for (acc, x) in betweenness.iter_mut().zip(bc) {
            *acc += x;
        }
        closeness.extend(close);
        lcc_total += t;
    }
    if n > 2 {
        let scale = 1.0 / ((n - 1) as f64 * (n - 2) as f64);
        betweenness.iter_mut().for_each(|b| *b *= scale);
    }
    let nc = comps.largest_size();
    let avg_shortest_path = if nc > 1 { lcc_total as f64 / (nc as f64 * (nc - 1) as f64) } else { 0.0 };
    PathMetrics { betweenness, closeness, avg_shortest_path }
}
