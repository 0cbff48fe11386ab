//! Criterion benchmarks on periodic random geometric graphs at number density 1 and
//! mean degree 28 (radius √(28/π), the study's cutoff of about 3), single thread:
//! the whole analysis and each heavy part, N = 1,000 and 5,000 (20,000 with
//! `ANALYSIS_BENCH_LARGE=1`; it takes minutes).

use std::hint::black_box;

use analysis::{AnalysisConfig, analyse};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

#[path = "support/rgg.rs"]
mod rgg;
use rgg::random_geometric;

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
