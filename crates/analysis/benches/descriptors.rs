//! Criterion benchmarks on periodic random geometric graphs at number density 1 and
//! mean degree 28 (radius √(28/π), the study's cutoff of about 3), single thread:
//! the whole analysis and each heavy part, N = 1,000 and 5,000 (20,000 with
//! `ANALYSIS_BENCH_LARGE=1`; it takes minutes).

use std::hint::black_box;

use analysis::{AnalysisConfig, Graph, analyse};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

/// SplitMix64.
struct Rng(u64);
impl Rng {
    fn unit(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// N uniform points in a periodic square of side √N, edges within radius √(28/π)
/// (cell list), weights uniform in (0, 1] standing in for force magnitudes.
pub fn random_geometric(n: usize, seed: u64) -> Graph {
    let side = (n as f64).sqrt();
    let r = (28.0 / std::f64::consts::PI).sqrt();
    let mut rng = Rng(seed);
    let pts: Vec<[f64; 2]> = (0..n).map(|_| [rng.unit() * side, rng.unit() * side]).collect();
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
    let w: Vec<f64> = edges.iter().map(|_| 1.0 - rng.unit()).collect();
    Graph::new(n, &edges, Some(&w)).expect("generated graph is simple")
}

fn bench(c: &mut Criterion) {
    // Single thread, as the comparison asks (one global pool for the process).
    let _ = rayon::ThreadPoolBuilder::new().num_threads(1).build_global();
    let mut sizes = vec![1_000usize, 5_000];
    if std::env::var_os("ANALYSIS_BENCH_LARGE").is_some() {
        sizes.push(20_000);
    }
    let mut group = c.benchmark_group("analysis");
    group.sample_size(10);
    for &n in &sizes {
        let g = random_geometric(n, 42);
        let cfg = AnalysisConfig::default();
        let comps = analysis::paths::components(&g, false);
        {
            group.bench_with_input(BenchmarkId::new("full", n), &g, |b, g| {
                b.iter(|| analyse(black_box(g), None, None, &cfg).unwrap())
            });
            group.bench_with_input(BenchmarkId::new("paths", n), &g, |b, g| {
                b.iter(|| analysis::paths::path_metrics(black_box(g), &comps))
            });
            group.bench_with_input(BenchmarkId::new("ricci", n), &g, |b, g| {
                b.iter(|| analysis::ricci::ollivier_ricci(black_box(g), 0.5).unwrap())
            });
            group.bench_with_input(BenchmarkId::new("clustering", n), &g, |b, g| {
                b.iter(|| analysis::clustering::clustering(black_box(g)))
            });
            group.bench_with_input(BenchmarkId::new("louvain_one_seed", n), &g, |b, g| {
                b.iter(|| analysis::community::louvain(black_box(g), true, 1.0, 1e-7, 1))
            });
            group.bench_with_input(BenchmarkId::new("algebraic_connectivity", n), &g, |b, g| {
                b.iter(|| analysis::spectral::fiedler_value(black_box(g), analysis::Solver::Auto).unwrap())
            });
            group.bench_with_input(BenchmarkId::new("spectral_gap", n), &g, |b, g| {
                b.iter(|| analysis::spectral::normalized_gap(black_box(g), false, analysis::Solver::Auto).unwrap())
            });
            group.bench_with_input(BenchmarkId::new("eigenvector_katz", n), &g, |b, g| {
                b.iter(|| {
                    let l = analysis::spectral::adjacency_max(black_box(g), analysis::Solver::Auto).unwrap();
                    (analysis::centrality::eigenvector(g), analysis::centrality::katz(g, l))
                })
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
