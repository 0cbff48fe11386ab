//! The benchmark graphs, shared by the criterion bench and the CPU-time example:
//! periodic random geometric graphs at number density 1 and mean degree 28.

use analysis::Graph;
use shared::rng::SplitMix64;

/// N uniform points in a periodic square of side √N, edges within radius √(28/π)
/// (cell list), weights uniform in (0, 1] standing in for force magnitudes.
pub fn random_geometric(n: usize, seed: u64) -> Graph {
    let side = (n as f64).sqrt();
    let r = (28.0 / std::f64::consts::PI).sqrt();
    let mut rng = SplitMix64::new(seed);
    let pts: Vec<[f64; 2]> = (0..n).map(|_| [rng.uniform() * side, rng.uniform() * side]).collect();
    let cells = ((side / r).floor() as usize).max(1);
    let h = side / cells as f64;
    let mut bucket = vec![Vec::new(); cells * cells];
    for (k, p) in pts.iter().enumerate() {
        let (cx, cy) = (((p[0] / h) as usize).min(cells - 1), ((p[1] / h) as usize).min(cells - 1));
        bucket[cy * cells + cx].push(k as u32);
    }
    let mut edges = Vec::new();
    let wrap = |d: f64| d - side * (d / side).round();
    for (k, p) in pts.iter().enumerate() {
        let (cx, cy) = (((p[0] / h) as usize).min(cells - 1), ((p[1] / h) as usize).min(cells - 1));
        let mut seen = std::collections::BTreeSet::new();
        for dy in [cells - 1, 0, 1] {
            for dx in [cells - 1, 0, 1] {
                let c = ((cy + dy) % cells) * cells + (cx + dx) % cells;
                if !seen.insert(c) {
                    continue;
                }
                for &j in &bucket[c] {
                    if (j as usize) > k {
                        let q = pts[j as usize];
                        let (ex, ey) = (wrap(p[0] - q[0]), wrap(p[1] - q[1]));
                        if ex * ex + ey * ey < r * r {
                            edges.push((k as u32, j));
                        }
                    }
                }
            }
        }
    }
    let w: Vec<f64> = edges.iter().map(|_| 1.0 - rng.uniform()).collect();
    Graph::new(n, &edges, Some(&w)).expect("generated graph is simple")
}
