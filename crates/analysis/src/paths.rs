//! Connected components and everything that needs a breadth-first search from every
//! source: betweenness, closeness and the mean shortest-path length, fused into one
//! BFS per source (the O(N·E) part of the analysis).
//!
//! The BFS runs on plain arrays (distance, path count, dependency, a queue that is also
//! the order stack), reset only where it wrote. Sources are split into at most
//! [`BLOCKS`] fixed blocks that depend only on N; rayon runs the blocks in parallel and
//! their betweenness partial sums are added in block order, so the result is bitwise
//! the same for any thread count.
//!
//! ## Sampled sources
//!
//! One BFS per node costs O(N·E): hours per step at N = 10⁵ (E ≈ 1.4·10⁶). With a
//! source limit k < N ([`path_metrics_for`]; the pipeline's `topology.path_sources`)
//! only k sources are searched, drawn uniformly without replacement by
//! [`sample_sources`] (a seeded SplitMix64 stream, so the same seed gives the same
//! sources on any machine and thread count), and three outputs become estimates
//! ([`sampled_path_metrics`]):
//!
//! * betweenness: the pivot estimator of Brandes & Pich (2007, "Centrality estimation in
//!   large networks"), the dependencies δ_s(v) of the k sources extrapolated to all
//!   sources, with the source correction of NetworkX 3.6's
//!   `betweenness_centrality(G, k=k)`: a node that is itself a source (it has no
//!   dependency on itself) is scaled by 1/((k − 1)(N − 2)), any other node by
//!   1/(k(N − 2)); both are unbiased, and k = N gives the exact normalisation;
//! * closeness of a node u that is not a source: its mean hop distance to the sources in
//!   its component (Eppstein & Wang 2004, "Fast approximation of centrality"; unbiased,
//!   as those sources are a uniform sample of the component without u), so
//!   C(u) = r / ((N − 1) · mean); its reciprocal makes it consistent with a bias of
//!   order 1/k. A source's closeness is exact (its own BFS);
//! * mean shortest path: the mean over the sources in the largest component of their
//!   mean distance (unbiased for the mean over ordered pairs).
//!
//! Nodes of a component that holds no source (isolated pairs and small clusters, or by
//! chance a larger one) are searched themselves, so their closeness and, if it is the
//! largest component, the mean path are exact; a component of c nodes holds no source
//! with probability about e^(−ck/N), so the expected extra work is at most about
//! N²·d/(e·k) arc visits (d the mean degree), below the k sources' k·N·d whenever
//! k² ≥ N/e. Distance sums
//! are integers, and the betweenness partial sums of [`SAMPLED_BLOCKS`] fixed blocks of
//! sources are added in block order, so the estimates too are bitwise the same for any
//! thread count. With N ≤ k every node is a source and [`path_metrics`] runs: the exact
//! values, bit for bit.
//!
//! The sampled searches run on a copy of the graph renumbered in breadth-first order
//! ([`breadth_first_order`]), so that a search reads nearby memory: on the N = 10⁵
//! scene, whose particle ids are unrelated to position, a search from a random source
//! took 55 ms on the original numbering and 31 ms on the renumbered copy (dev build,
//! one thread; a numbering by recursive bisection did no better), and 21 ms with the
//! successor lists of the backward pass (`sampled_source`): k = 2000 sources take about
//! 42 s of one core per step there, against about 1.5 hours for all 10⁵.

use rayon::prelude::*;

use shared::rng::SplitMix64;

use crate::graph::Graph;

/// Number of fixed source blocks (an upper bound on useful parallelism, and on the
/// partial betweenness vectors held at once).
pub const BLOCKS: usize = 64;

/// Number of fixed source blocks with sampled sources: each holds a betweenness and a
/// distance-sum vector of N entries until the blocks are added (16 · 16 B · N, 26 MB at
/// N = 10⁵).
pub const SAMPLED_BLOCKS: usize = 16;

/// Mixed into the seed of [`sample_sources`] (ASCII "PATHSRCS"), so that the source
/// sample is a stream of its own, unrelated to the Louvain streams of the same seed.
pub const SOURCE_STREAM: u64 = 0x5041_5448_5352_4353;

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
    /// Sampled searches: the successors (one hop further) of each node in BFS order,
    /// and where each node's list ends.
    succ: Vec<u32>,
    succ_end: Vec<u32>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            dist: vec![u32::MAX; n],
            sigma: vec![0.0; n],
            delta: vec![0.0; n],
            order: Vec::with_capacity(n),
            succ: Vec::new(),
            succ_end: Vec::new(),
        }
    }
}

/// One source: BFS with path counts, then Brandes' dependency accumulation into `bc`.
/// Returns (reachable count excluding s, total distance).
fn single_source(g: &Graph, s: usize, sc: &mut Scratch, bc: &mut [f64]) -> (u64, u64) {
    let Scratch { dist, sigma, delta, order, .. } = sc;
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

/// [`single_source`] for the sampled searches, which also adds each reached node's
/// distance from s to `dist_sum`. The forward pass records each node's successors, so
/// the dependencies are accumulated over those arcs only, as
/// δ(v) = σ(v) Σ_{w successor of v} (1 + δ(w))/σ(w) (the same sum as Brandes' eq. 6,
/// factored; `delta` holds (1 + δ(w))/σ(w) once w is done): 21 instead of 35 ms per
/// search at N = 10⁵ (dev build), equal to [`single_source`] to round-off.
fn sampled_source(g: &Graph, s: usize, sc: &mut Scratch, bc: &mut [f64], dist_sum: &mut [u64]) -> (u64, u64) {
    let Scratch { dist, sigma, delta, order, succ, succ_end } = sc;
    order.clear();
    succ.clear();
    succ_end.clear();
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
            if dist[u as usize] == u32::MAX {
                dist[u as usize] = dv + 1;
                order.push(u);
            }
            if dist[u as usize] == dv + 1 {
                sigma[u as usize] += sv;
                succ.push(u);
            }
        }
        succ_end.push(succ.len() as u32);
    }
    for i in (0..order.len()).rev() {
        let v = order[i] as usize;
        let lo = if i == 0 { 0 } else { succ_end[i - 1] as usize };
        let sum: f64 = succ[lo..succ_end[i] as usize].iter().map(|&w| delta[w as usize]).sum();
        let dep = sigma[v] * sum;
        if i > 0 {
            bc[v] += dep;
        }
        delta[v] = (1.0 + dep) / sigma[v];
    }
    let reached = order.len() as u64 - 1;
    for &v in order.iter() {
        let v = v as usize;
        dist_sum[v] += dist[v] as u64;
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

/// A breadth-first numbering of the nodes (Cuthill–McKee without the degree sort):
/// each component from its smallest node, nodes numbered in the order they are
/// reached, neighbours in id order. Returns the new number of each node. Nodes a few
/// hops apart get nearby numbers, so a search on the renumbered graph reads nearby
/// memory.
pub fn breadth_first_order(g: &Graph) -> Vec<u32> {
    let n = g.node_count();
    let mut number = vec![u32::MAX; n];
    let mut queue = Vec::with_capacity(n);
    for s in 0..n {
        if number[s] != u32::MAX {
            continue;
        }
        number[s] = queue.len() as u32;
        queue.push(s as u32);
        let mut head = queue.len() - 1;
        while head < queue.len() {
            let v = queue[head] as usize;
            head += 1;
            for &u in g.neighbours(v) {
                if number[u as usize] == u32::MAX {
                    number[u as usize] = queue.len() as u32;
                    queue.push(u);
                }
            }
        }
    }
    number
}

/// The BFS sources for `n` nodes and a source limit `limit`: `None` when n ≤ limit
/// (every node is a source: the exact path metrics), otherwise `limit` distinct nodes
/// drawn uniformly without replacement, sorted ascending. The draw is a partial
/// Fisher–Yates shuffle of 0..n driven by [`SplitMix64`] seeded with
/// `seed ^` [`SOURCE_STREAM`] (Lemire's multiply-shift for each index), so it depends
/// only on (n, limit, seed).
///
/// ```
/// use analysis::paths::sample_sources;
/// assert_eq!(sample_sources(100, 100, 7), None);
/// let s = sample_sources(1000, 10, 7).unwrap();
/// assert_eq!(s, sample_sources(1000, 10, 7).unwrap());
/// assert!(s.len() == 10 && s.windows(2).all(|w| w[0] < w[1]) && s[9] < 1000);
/// ```
pub fn sample_sources(n: usize, limit: usize, seed: u64) -> Option<Vec<u32>> {
    if n <= limit {
        return None;
    }
    let mut rng = SplitMix64::new(seed ^ SOURCE_STREAM);
    let mut ids: Vec<u32> = (0..n as u32).collect();
    for i in 0..limit {
        let j = i + rng.below((n - i) as u64) as usize;
        ids.swap(i, j);
    }
    ids.truncate(limit);
    ids.sort_unstable();
    Some(ids)
}

/// The path metrics with at most `limit` BFS sources: exact ([`path_metrics`]) when
/// N ≤ `limit`, otherwise estimated from the sources of [`sample_sources`]`(N, limit,
/// seed)` ([`sampled_path_metrics`]). `limit` ≥ 2 (a single source leaves its own
/// betweenness undefined).
pub fn path_metrics_for(g: &Graph, comps: &Components, limit: usize, seed: u64) -> PathMetrics {
    match sample_sources(g.node_count(), limit, seed) {
        None => path_metrics(g, comps),
        Some(sources) => sampled_path_metrics(g, comps, &sources),
    }
}

/// Hop count and total hop distance from `s` to the nodes it reaches (plain BFS).
fn distance_total(g: &Graph, s: usize, sc: &mut Scratch) -> (u64, u64) {
    let Scratch { dist, order, .. } = sc;
    order.clear();
    dist[s] = 0;
    order.push(s as u32);
    let mut head = 0;
    let mut total = 0u64;
    while head < order.len() {
        let v = order[head] as usize;
        head += 1;
        let dv = dist[v];
        total += dv as u64;
        for &u in g.neighbours(v) {
            if dist[u as usize] == u32::MAX {
                dist[u as usize] = dv + 1;
                order.push(u);
            }
        }
    }
    for &v in order.iter() {
        dist[v as usize] = u32::MAX;
    }
    (order.len() as u64 - 1, total)
}

/// Estimates of betweenness, closeness and the mean path from the BFS of `sources`
/// (distinct node ids, at least two; see the module docs for the estimators). With
/// every node a source the betweenness and closeness are the exact ones (up to the
/// order of the floating-point sums); [`path_metrics_for`] calls [`path_metrics`]
/// instead.
///
/// # Panics
///
/// If fewer than two sources are given or a source is not a node.
pub fn sampled_path_metrics(g: &Graph, comps: &Components, sources: &[u32]) -> PathMetrics {
    let n = g.node_count();
    let k = sources.len();
    assert!(k >= 2, "sampled path metrics need at least two sources, got {k}");
    let mut is_source = vec![false; n];
    for &s in sources {
        is_source[s as usize] = true;
    }
    // The searches run on a renumbered copy (module docs): node v of `g` is node
    // perm[v] of `h`.
    let perm = breadth_first_order(g);
    let h = g.relabel(&perm).expect("a breadth-first order is a permutation of the nodes");
    let block = k.div_ceil(SAMPLED_BLOCKS);
    // Per block: betweenness and distance sums on `h`, (reached, total) per source.
    type Block = (Vec<f64>, Vec<u64>, Vec<(u64, u64)>);
    let parts: Vec<Block> = sources
        .par_chunks(block)
        .map(|chunk| {
            let mut sc = Scratch::new(n);
            let mut bc = vec![0.0; n];
            let mut dist_sum = vec![0u64; n];
            let own = chunk
                .iter()
                .map(|&s| sampled_source(&h, perm[s as usize] as usize, &mut sc, &mut bc, &mut dist_sum))
                .collect();
            (bc, dist_sum, own)
        })
        .collect();
    let mut bc_h = vec![0.0; n];
    let mut dist_sum_h = vec![0u64; n];
    let mut own = Vec::with_capacity(k);
    for (bc, ds, o) in parts {
        for (acc, x) in bc_h.iter_mut().zip(bc) {
            *acc += x;
        }
        for (acc, x) in dist_sum_h.iter_mut().zip(ds) {
            *acc += x;
        }
        own.extend(o);
    }
    let mut betweenness: Vec<f64> = perm.iter().map(|&p| bc_h[p as usize]).collect();
    let dist_sum: Vec<u64> = perm.iter().map(|&p| dist_sum_h[p as usize]).collect();
    // Sources per component; the nodes of a component without one are searched
    // themselves (exact closeness, and the exact mean path if it is the largest).
    let mut in_component = vec![0usize; comps.count()];
    for &s in sources {
        in_component[comps.label[s as usize] as usize] += 1;
    }
    let unsampled: Vec<u32> = (0..n as u32)
        .filter(|&v| {
            in_component[comps.label[v as usize] as usize] == 0 && comps.sizes[comps.label[v as usize] as usize] > 1
        })
        .collect();
    let completed: Vec<(u64, u64)> = unsampled
        .par_chunks(unsampled.len().div_ceil(SAMPLED_BLOCKS).max(1))
        .flat_map_iter(|chunk| {
            let mut sc = Scratch::new(n);
            chunk.iter().map(|&v| distance_total(&h, perm[v as usize] as usize, &mut sc)).collect::<Vec<_>>()
        })
        .collect();
    let mut exact: Vec<Option<(u64, u64)>> = vec![None; n];
    for (&s, &rt) in sources.iter().zip(&own) {
        exact[s as usize] = Some(rt);
    }
    for (&v, &rt) in unsampled.iter().zip(&completed) {
        exact[v as usize] = Some(rt);
    }
    let closeness: Vec<f64> = (0..n)
        .map(|v| {
            let c = comps.label[v] as usize;
            match exact[v] {
                // Searched itself: the formula of `path_metrics`.
                Some((r, total)) if total > 0 => (r as f64 / total as f64) * (r as f64 / (n - 1) as f64),
                Some(_) => 0.0,
                // Not a source, in a component with a source: mean distance to its sources.
                None if dist_sum[v] > 0 => {
                    let mean = dist_sum[v] as f64 / in_component[c] as f64;
                    (comps.sizes[c] - 1) as f64 / ((n - 1) as f64 * mean)
                }
                None => 0.0,
            }
        })
        .collect();
    if n > 2 {
        let (kf, nf) = (k as f64, n as f64);
        let scale_source = 1.0 / ((kf - 1.0) * (nf - 2.0));
        let scale_other = 1.0 / (kf * (nf - 2.0));
        for (b, &src) in betweenness.iter_mut().zip(&is_source) {
            *b *= if src { scale_source } else { scale_other };
        }
    }
    let nc = comps.largest_size();
    let largest = comps.largest().unwrap_or(0);
    // Largest component: its sources, or every node when it holds none.
    let rows: Vec<(u64, u64)> = if in_component[largest as usize] > 0 {
        sources.iter().zip(&own).filter(|(s, _)| comps.label[**s as usize] == largest).map(|(_, &rt)| rt).collect()
    } else {
        unsampled
            .iter()
            .zip(&completed)
            .filter(|(v, _)| comps.label[**v as usize] == largest)
            .map(|(_, &rt)| rt)
            .collect()
    };
    let avg_shortest_path = if nc > 1 {
        rows.iter().map(|&(_, t)| t).sum::<u64>() as f64 / (rows.len() as f64 * (nc - 1) as f64)
    } else {
        0.0
    };
    PathMetrics { betweenness, closeness, avg_shortest_path }
}
