//! Modularity and Louvain community detection, following NetworkX's
//! `louvain_communities` step for step (Blondel et al. 2008): nodes visited in a seeded
//! random order, each moved to the neighbouring community of largest strictly positive
//! gain, passes repeated until no node moves; then communities are aggregated into
//! nodes (with self-loops carrying their internal weight) and the next level starts;
//! the algorithm stops when a level raises modularity by no more than `threshold`.
//!
//! NetworkX draws its order from Python's `random`; this uses ChaCha8 seeded with the
//! given seed, so partitions match NetworkX's in distribution, not draw for draw.

use rand::SeedableRng;
use rand::seq::SliceRandom;
use rand_chacha::ChaCha8Rng;

use crate::graph::Graph;

/// NetworkX `modularity(G, communities, weight, resolution)` for a partition given as
/// one label per node: Q = Σ_c [L_c/m − γ (d_c / 2m)²], with m the total edge weight,
/// L_c the weight inside community c and d_c its total (weighted) degree. With
/// `weighted = false` every edge counts 1. NaN when m = 0 (NetworkX divides by zero).
pub fn modularity(g: &Graph, labels: &[u32], weighted: bool, resolution: f64) -> f64 {
    let wt = |e: usize| if weighted { g.weights()[e] } else { 1.0 };
    let m: f64 = (0..g.edge_count()).map(wt).sum();
    if m <= 0.0 || labels.len() != g.node_count() {
        return f64::NAN;
    }
    let k = labels.iter().copied().max().map_or(0, |x| x as usize + 1);
    let mut inside = vec![0.0; k];
    let mut degree = vec![0.0; k];
    for (e, &(i, j)) in g.edges().iter().enumerate() {
        let (ci, cj) = (labels[i as usize] as usize, labels[j as usize] as usize);
        let w = wt(e);
        if ci == cj {
            inside[ci] += w;
        }
        degree[ci] += w;
        degree[cj] += w;
    }
    inside.iter().zip(&degree).map(|(&l, &d)| l / m - resolution * (d / (2.0 * m)).powi(2)).sum()
}

/// One level's graph: CSR arcs without self-loops, plus each node's self-loop weight.
#[derive(Debug, Clone)]
struct Level {
    offsets: Vec<usize>,
    targets: Vec<u32>,
    weights: Vec<f64>,
    self_loop: Vec<f64>,
}

impl Level {
    fn n(&self) -> usize {
        self.self_loop.len()
    }

    fn from_graph(g: &Graph, weighted: bool) -> Self {
        let n = g.node_count();
        let mut offsets = vec![0];
        let mut targets = Vec::with_capacity(2 * g.edge_count());
        let mut weights = Vec::with_capacity(2 * g.edge_count());
        for v in 0..n {
            targets.extend_from_slice(g.neighbours(v));
            weights.extend(g.neighbour_weights(v).map(|w| if weighted { w } else { 1.0 }));
            offsets.push(targets.len());
        }
        Self { offsets, targets, weights, self_loop: vec![0.0; n] }
    }

    /// Weighted degree, a self-loop counted twice (as NetworkX's `degree` does).
    fn degrees(&self) -> Vec<f64> {
        (0..self.n())
            .map(|v| self.weights[self.offsets[v]..self.offsets[v + 1]].iter().sum::<f64>() + 2.0 * self.self_loop[v])
            .collect()
    }

    /// The graph whose nodes are the communities `com` (labels 0..k).
    fn aggregate(&self, com: &[u32], k: usize) -> Self {
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); k];
        for (v, &c) in com.iter().enumerate() {
            members[c as usize].push(v as u32);
        }
        let mut acc = vec![0.0; k];
        let mut seen = vec![false; k];
        let mut touched = Vec::new();
        let mut offsets = vec![0];
        let mut targets = Vec::new();
        let mut weights = Vec::new();
        let mut self_loop = vec![0.0; k];
        for c in 0..k {
            let mut inner = 0.0;
            for &v in &members[c] {
                let v = v as usize;
                self_loop[c] += self.self_loop[v];
                for a in self.offsets[v]..self.offsets[v + 1] {
                    let cu = com[self.targets[a] as usize] as usize;
                    if cu == c {
                        inner += self.weights[a];
                    } else {
                        if !seen[cu] {
                            seen[cu] = true;
                            touched.push(cu);
                        }
                        acc[cu] += self.weights[a];
                    }
                }
            }
            // Each internal edge was met from both ends.
            self_loop[c] += inner / 2.0;
            for &cu in &touched {
                targets.push(cu as u32);
                weights.push(acc[cu]);
                acc[cu] = 0.0;
                seen[cu] = false;
            }
            touched.clear();
            offsets.push(targets.len());
        }
        Self { offsets, targets, weights, self_loop }
    }
}

/// NetworkX `_one_level`: local moves until none improves. Returns the node → community
/// map relabelled 0..k in order of first appearance by node, k, and whether any node moved.
fn one_level(level: &Level, m: f64, resolution: f64, rng: &mut ChaCha8Rng) -> (Vec<u32>, usize, bool) {
    let n = level.n();
    let degrees = level.degrees();
    let mut stot = degrees.clone();
    let mut com: Vec<u32> = (0..n as u32).collect();
    let mut order: Vec<u32> = (0..n as u32).collect();
    order.shuffle(rng);
    let mut acc = vec![0.0; n];
    let mut seen = vec![false; n];
    let mut touched: Vec<u32> = Vec::new();
    let two_m2 = 2.0 * m * m;
    let mut improvement = false;
    loop {
        let mut moves = 0usize;
        for &u in &order {
            let u = u as usize;
            // Weight from u to each neighbouring community, in order of first encounter.
            for a in level.offsets[u]..level.offsets[u + 1] {
                let c = com[level.targets[a] as usize];
                if !seen[c as usize] {
                    seen[c as usize] = true;
                    touched.push(c);
                }
                acc[c as usize] += level.weights[a];
            }
            let own = com[u] as usize;
            let degree = degrees[u];
            stot[own] -= degree;
            let remove_cost = -acc[own] / m + resolution * (stot[own] * degree) / two_m2;
            let mut best_gain = 0.0;
            let mut best = own;
            for &c in &touched {
                let c = c as usize;
                let gain = remove_cost + acc[c] / m - resolution * (stot[c] * degree) / two_m2;
                if gain > best_gain {
                    best_gain = gain;
                    best = c;
                }
            }
            stot[best] += degree;
            for &c in &touched {
                acc[c as usize] = 0.0;
                seen[c as usize] = false;
            }
            touched.clear();
            if best != own {
                com[u] = best as u32;
                moves += 1;
                improvement = true;
            }
        }
        if moves == 0 {
            break;
        }
    }
    let mut relabel = vec![u32::MAX; n];
    let mut k = 0u32;
    for c in com.iter_mut() {
        if relabel[*c as usize] == u32::MAX {
            relabel[*c as usize] = k;
            k += 1;
        }
        *c = relabel[*c as usize];
    }
    (com, k as usize, improvement)
}

/// NetworkX `louvain_communities(G, weight, resolution, threshold, seed)`: the final
/// partition as one label per node (labels 0..k in order of first appearance). With
/// `weighted = false` every edge counts 1. A graph of total weight 0 keeps singletons
/// (NetworkX returns singletons for an edgeless graph).
pub fn louvain(g: &Graph, weighted: bool, resolution: f64, threshold: f64, seed: u64) -> Vec<u32> {
    let n = g.node_count();
    let mut labels: Vec<u32> = (0..n as u32).collect();
    let mut level = Level::from_graph(g, weighted);
    let m: f64 = level.weights.iter().sum::<f64>() / 2.0;
    if m <= 0.0 {
        return labels;
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut q = modularity(g, &labels, weighted, resolution);
    let (mut com, mut k, _) = one_level(&level, m, resolution, &mut rng);
    loop {
        for l in labels.iter_mut() {
            *l = com[*l as usize];
        }
        let q_new = modularity(g, &labels, weighted, resolution);
        if q_new - q <= threshold {
            return labels;
        }
        q = q_new;
        level = level.aggregate(&com, k);
        let improved;
        (com, k, improved) = one_level(&level, m, resolution, &mut rng);
        if !improved {
            return labels;
        }
    }
}
