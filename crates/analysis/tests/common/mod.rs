//! Graph generators shared by the tests.
#![allow(dead_code)]

use analysis::{Analysis, AnalysisConfig, Graph, analyse};
pub use shared::rng::SplitMix64;

pub fn complete(n: u32) -> Vec<(u32, u32)> {
    (0..n).flat_map(|i| (i + 1..n).map(move |j| (i, j))).collect()
}

pub fn cycle(n: u32) -> Vec<(u32, u32)> {
    (0..n).map(|i| (i, (i + 1) % n)).collect()
}

pub fn path(n: u32) -> Vec<(u32, u32)> {
    (0..n - 1).map(|i| (i, i + 1)).collect()
}

/// Centre 0, leaves 1..=k.
pub fn star(k: u32) -> Vec<(u32, u32)> {
    (1..=k).map(|l| (0, l)).collect()
}

/// K_m on 0..m and on m..2m, bridge (m − 1, m).
pub fn two_cliques(m: u32) -> Vec<(u32, u32)> {
    let mut e = complete(m);
    e.extend(complete(m).into_iter().map(|(i, j)| (i + m, j + m)));
    e.push((m - 1, m));
    e
}

/// a rows × b columns, node r·b + c.
pub fn grid(a: u32, b: u32) -> Vec<(u32, u32)> {
    let mut e = Vec::new();
    for r in 0..a {
        for c in 0..b {
            let v = r * b + c;
            if c + 1 < b {
                e.push((v, v + 1));
            }
            if r + 1 < a {
                e.push((v, v + b));
            }
        }
    }
    e
}

pub fn graph(n: usize, edges: &[(u32, u32)]) -> Graph {
    Graph::new(n, edges, None).unwrap()
}

pub fn run(g: &Graph) -> Analysis {
    analyse(g, None, None, &AnalysisConfig::default()).unwrap()
}

/// A ring (so connected) plus random chords, random positive weights.
pub fn ring_plus_chords(n: u32, chords: usize, seed: u64) -> Graph {
    let mut rng = SplitMix64::new(seed);
    let mut set = std::collections::BTreeSet::new();
    for (i, j) in cycle(n) {
        set.insert((i.min(j), i.max(j)));
    }
    while set.len() < n as usize + chords {
        let (i, j) = ((rng.next_u64() % n as u64) as u32, (rng.next_u64() % n as u64) as u32);
        if i != j {
            set.insert((i.min(j), i.max(j)));
        }
    }
    let edges: Vec<_> = set.into_iter().collect();
    let w: Vec<f64> = edges.iter().map(|_| 0.1 + rng.uniform()).collect();
    Graph::new(n as usize, &edges, Some(&w)).unwrap()
}

#[track_caller]
pub fn close(a: f64, b: f64, tol: f64) {
    assert!((a - b).abs() <= tol, "{a} vs {b} (tol {tol})");
}

#[track_caller]
pub fn all_close(a: &[f64], b: f64, tol: f64) {
    for (k, &x) in a.iter().enumerate() {
        assert!((x - b).abs() <= tol, "entry {k}: {x} vs {b} (tol {tol})");
    }
}
