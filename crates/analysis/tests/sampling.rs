//! Sampled shortest-path sources (`AnalysisConfig::path_sources`): the exact values,
//! bit for bit, whenever every node is a source; estimates within their standard errors
//! on a random geometric graph; components without a source handled exactly; the same
//! numbers for any thread count.

mod common;
#[path = "../benches/support/rgg.rs"]
mod rgg;

use analysis::paths::{PathMetrics, components, path_metrics, path_metrics_for, sample_sources, sampled_path_metrics};
use analysis::{Analysis, AnalysisConfig, Graph, analyse};
use common::*;

fn with_sources(g: &Graph, path_sources: usize) -> Analysis {
    analyse(g, None, None, &AnalysisConfig { path_sources, seed: 11, ..AnalysisConfig::default() }).unwrap()
}

fn bits(x: &[f64]) -> Vec<u64> {
    x.iter().map(|v| v.to_bits()).collect()
}

#[track_caller]
fn same_bits(a: &Analysis, b: &Analysis) {
    assert_eq!(format!("{:?}", a.descriptors), format!("{:?}", b.descriptors));
    assert_eq!(a.descriptors.avg_shortest_path.to_bits(), b.descriptors.avg_shortest_path.to_bits());
    let (x, y) = (&a.nodes, &b.nodes);
    assert_eq!(bits(&x.betweenness), bits(&y.betweenness), "betweenness");
    assert_eq!(bits(&x.closeness), bits(&y.closeness), "closeness");
    assert_eq!(bits(&x.clustering), bits(&y.clustering), "clustering");
    assert_eq!(bits(&x.eigenvector), bits(&y.eigenvector), "eigenvector");
    assert_eq!(bits(&x.katz), bits(&y.katz), "katz");
    assert_eq!(bits(&a.ricci), bits(&b.ricci), "ricci");
}

/// An RGG component, 12 triangles, a path of 8 nodes and 5 isolated nodes.
fn pieces() -> Graph {
    let core = rgg::random_geometric(300, 8);
    let mut edges = core.edges().to_vec();
    let mut next = 300u32;
    for _ in 0..12 {
        edges.extend(complete(3).into_iter().map(|(i, j)| (i + next, j + next)));
        next += 3;
    }
    edges.extend(path(8).into_iter().map(|(i, j)| (i + next, j + next)));
    next += 8;
    Graph::new(next as usize + 5, &edges, None).unwrap()
}

#[test]
fn every_node_a_source_gives_the_exact_results_bit_for_bit() {
    for g in [ring_plus_chords(300, 1500, 9), rgg::random_geometric(600, 4), pieces()] {
        let n = g.node_count();
        let exact = analyse(&g, None, None, &AnalysisConfig { seed: 11, ..AnalysisConfig::default() }).unwrap();
        for limit in [n, n + 1, 10 * n] {
            same_bits(&with_sources(&g, limit), &exact);
        }
        let comps = components(&g, false);
        assert_eq!(path_metrics_for(&g, &comps, n, 3), path_metrics(&g, &comps));
        // The estimators with every node drawn: the exact normalisation (betweenness to
        // round-off, the sums being taken on the renumbered copy), closeness and the mean
        // path from the same integer sums, so bit for bit.
        let all: Vec<u32> = (0..n as u32).collect();
        let s = sampled_path_metrics(&g, &comps, &all);
        let e = path_metrics(&g, &comps);
        assert_eq!(bits(&s.closeness), bits(&e.closeness));
        assert_eq!(s.avg_shortest_path.to_bits(), e.avg_shortest_path.to_bits());
        for (v, (a, b)) in s.betweenness.iter().zip(&e.betweenness).enumerate() {
            assert!((a - b).abs() <= 1e-12 * b.abs() + 1e-300, "node {v}: {a} vs {b}");
        }
    }
}

/// Exact population statistics of one graph from a BFS (and Brandes' dependencies) per
/// source, written out plainly here: per source its mean distance; per node the mean
/// and population variance of d(s, v) and of δ_s(v) over the sources s ≠ v.
struct Population {
    source_mean: Vec<f64>,
    dist_mean: Vec<f64>,
    dist_var: Vec<f64>,
    dep_mean: Vec<f64>,
    dep_var: Vec<f64>,
}

fn population(g: &Graph) -> Population {
    let n = g.node_count();
    let (mut d1, mut d2, mut b1, mut b2) = (vec![0.0; n], vec![0.0; n], vec![0.0; n], vec![0.0; n]);
    let mut source_mean = vec![0.0; n];
    for s in 0..n {
        let mut dist = vec![u32::MAX; n];
        let mut sigma = vec![0.0f64; n];
        let mut delta = vec![0.0f64; n];
        let mut order = vec![s as u32];
        dist[s] = 0;
        sigma[s] = 1.0;
        let mut head = 0;
        while head < order.len() {
            let v = order[head] as usize;
            head += 1;
            for &u in g.neighbours(v) {
                let u = u as usize;
                if dist[u] == u32::MAX {
                    dist[u] = dist[v] + 1;
                    order.push(u as u32);
                }
                if dist[u] == dist[v] + 1 {
                    sigma[u] += sigma[v];
                }
            }
        }
        assert_eq!(order.len(), n, "the test graph is connected");
        for &w in order.iter().rev() {
            let w = w as usize;
            for &v in g.neighbours(w) {
                let v = v as usize;
                if dist[v] + 1 == dist[w] {
                    delta[v] += sigma[v] / sigma[w] * (1.0 + delta[w]);
                }
            }
        }
        source_mean[s] = dist.iter().map(|&d| d as f64).sum::<f64>() / (n - 1) as f64;
        for v in (0..n).filter(|&v| v != s) {
            let d = dist[v] as f64;
            d1[v] += d;
            d2[v] += d * d;
            b1[v] += delta[v];
            b2[v] += delta[v] * delta[v];
        }
    }
    let m = (n - 1) as f64;
    let mean_var = |s1: &[f64], s2: &[f64]| -> (Vec<f64>, Vec<f64>) {
        s1.iter().zip(s2).map(|(a, b)| (a / m, (b / m - (a / m).powi(2)).max(0.0))).unzip()
    };
    let (dist_mean, dist_var) = mean_var(&d1, &d2);
    let (dep_mean, dep_var) = mean_var(&b1, &b2);
    Population { source_mean, dist_mean, dist_var, dep_mean, dep_var }
}

/// Standard error of the mean of `k` draws without replacement from a population of
/// `size` values with population variance `var`.
fn standard_error(var: f64, size: usize, k: usize) -> f64 {
    (var / k as f64 * (size - k) as f64 / (size - 1) as f64).sqrt()
}

/// Root mean square and largest magnitude of the z-scores.
fn summary(z: &[f64]) -> (f64, f64) {
    let rms = (z.iter().map(|x| x * x).sum::<f64>() / z.len() as f64).sqrt();
    (rms, z.iter().fold(0.0f64, |m, x| m.max(x.abs())))
}

/// Each estimate against its own standard error, computed from the exact population
/// of distances and dependencies (sampling without replacement: the finite-population
/// factor). Every estimator here is a mean of the sampled values (closeness through the
/// mean distance it inverts), so over the nodes the z-scores have mean square about 1;
/// they share one sample, so the bounds leave room for that correlation: a mean square
/// between 0.5² and 1.5², no |z| above 6 (the dependencies δ_s(v) are skewed: a few
/// sources next to v carry most of it), and the mean path within 4 standard errors.
#[test]
fn sampled_estimates_are_within_their_standard_errors() {
    let g = rgg::random_geometric(2000, 21);
    let n = g.node_count();
    let k = 200;
    let comps = components(&g, false);
    assert_eq!(comps.count(), 1);
    let pop = population(&g);
    let exact = path_metrics(&g, &comps);
    let sources = sample_sources(n, k, 5).unwrap();
    let est: PathMetrics = sampled_path_metrics(&g, &comps, &sources);
    let mut is_source = vec![false; n];
    sources.iter().for_each(|&s| is_source[s as usize] = true);

    // Mean path: the mean over the sources of their mean distance.
    let l = pop.source_mean.iter().sum::<f64>() / n as f64;
    close(l, exact.avg_shortest_path, 1e-12 * l);
    let var = pop.source_mean.iter().map(|m| (m - l).powi(2)).sum::<f64>() / n as f64;
    let z = (est.avg_shortest_path - l) / standard_error(var, n, k);
    println!("mean path {} (exact {l}), z = {z:.2}", est.avg_shortest_path);
    assert!(z.abs() < 4.0, "mean path z = {z}");

    // Closeness: exact for the sources; otherwise 1 / (mean distance to the k sources).
    let mut zc = Vec::new();
    for v in 0..n {
        if is_source[v] {
            assert_eq!(est.closeness[v].to_bits(), exact.closeness[v].to_bits(), "source {v}");
            continue;
        }
        let mean = 1.0 / est.closeness[v];
        zc.push((mean - pop.dist_mean[v]) / standard_error(pop.dist_var[v], n - 1, k));
    }
    let (rms, max) = summary(&zc);
    println!("closeness: {} nodes, rms z = {rms:.3}, max |z| = {max:.2}", zc.len());
    assert!((0.5..1.5).contains(&rms) && max < 6.0, "closeness z: rms {rms}, max {max}");

    // Betweenness: the mean dependency over the other sources, divided by n − 2.
    let mut zb = Vec::new();
    let (mut dot, mut ee, mut xx) = (0.0, 0.0, 0.0);
    for v in 0..n {
        let b = pop.dep_mean[v] / (n - 2) as f64;
        close(b, exact.betweenness[v], 1e-9 * b + 1e-300);
        let draws = if is_source[v] { k - 1 } else { k };
        let se = standard_error(pop.dep_var[v], n - 1, draws) / (n - 2) as f64;
        if se > 0.0 {
            zb.push((est.betweenness[v] - b) / se);
        }
        dot += est.betweenness[v] * b;
        ee += est.betweenness[v] * est.betweenness[v];
        xx += b * b;
    }
    let (rms, max) = summary(&zb);
    let cosine = dot / (ee * xx).sqrt();
    println!("betweenness: {} nodes, rms z = {rms:.3}, max |z| = {max:.2}, cosine to exact {cosine:.4}", zb.len());
    assert!((0.5..1.5).contains(&rms) && max < 6.0, "betweenness z: rms {rms}, max {max}");
    assert!(cosine > 0.9, "cosine {cosine}");
}

#[test]
fn components_without_a_source_are_exact() {
    let g = pieces();
    let n = g.node_count();
    let comps = components(&g, false);
    let exact = path_metrics(&g, &comps);
    // Sources only in the random geometric component (nodes 0..300).
    let sources: Vec<u32> = (0..300).step_by(7).collect();
    let est = sampled_path_metrics(&g, &comps, &sources);
    for v in 300..n {
        assert_eq!(est.closeness[v].to_bits(), exact.closeness[v].to_bits(), "node {v}");
    }
    assert!(est.closeness[n - 5..].iter().all(|&c| c == 0.0), "isolated nodes");
    // The largest component without a source: its mean path is exact.
    let mut edges = path(30);
    edges.extend(complete(5).into_iter().map(|(i, j)| (i + 30, j + 30)));
    let g = graph(35, &edges);
    let comps = components(&g, false);
    let est = sampled_path_metrics(&g, &comps, &[31, 33]);
    let exact = path_metrics(&g, &comps);
    assert_eq!(est.avg_shortest_path.to_bits(), exact.avg_shortest_path.to_bits());
    assert_eq!(bits(&est.closeness), bits(&exact.closeness));
}

#[test]
fn sampled_results_do_not_depend_on_the_thread_count() {
    let g = rgg::random_geometric(1200, 17);
    let run = |threads| {
        rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap().install(|| with_sources(&g, 150))
    };
    let one = run(1);
    same_bits(&one, &run(2));
    same_bits(&one, &run(3));
    // And they are estimates, not the exact values.
    let exact = with_sources(&g, usize::MAX);
    assert_ne!(one.descriptors.avg_shortest_path, exact.descriptors.avg_shortest_path);
    close(
        one.descriptors.avg_shortest_path,
        exact.descriptors.avg_shortest_path,
        0.02 * exact.descriptors.avg_shortest_path,
    );
}

#[test]
fn sources_are_a_uniform_sample_without_replacement() {
    assert_eq!(sample_sources(10, 10, 1), None);
    assert_eq!(sample_sources(10, 50, 1), None);
    let (n, k, seeds) = (50usize, 10usize, 4000u64);
    let mut count = vec![0u32; n];
    for seed in 0..seeds {
        let s = sample_sources(n, k, seed).unwrap();
        assert_eq!(s, sample_sources(n, k, seed).unwrap());
        assert!(s.len() == k && s.windows(2).all(|w| w[0] < w[1]) && (s[k - 1] as usize) < n);
        s.iter().for_each(|&v| count[v as usize] += 1);
    }
    // Each node is drawn with probability k/n: 800 ± 25.3 (binomial sd) per node; five
    // standard deviations over 50 nodes.
    let (mean, sd) = (seeds as f64 * k as f64 / n as f64, (seeds as f64 * 0.2 * 0.8).sqrt());
    for (v, &c) in count.iter().enumerate() {
        assert!((c as f64 - mean).abs() < 5.0 * sd, "node {v} drawn {c} times (expected {mean})");
    }
    assert_ne!(sample_sources(n, k, 1), sample_sources(n, k, 2));
}
