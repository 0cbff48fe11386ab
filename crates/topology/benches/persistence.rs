//! Persistence of random geometric graphs in a periodic box at mean degree 28 (density 1),
//! smooth (distance + noise) and uniform random weights, single thread.
//!
//! `cargo bench -p topology --bench persistence` (sizes via TOPOLOGY_BENCH_SIZES, e.g.
//! `120,1000`; default all four: 120, 1000, 20000, 100000).

use criterion::{BenchmarkId, Criterion, SamplingMode, criterion_group, criterion_main};
use std::hint::black_box;
use std::time::Duration;
use topology::generate::{WeightKind, random_geometric_graph};
use topology::{LossConfig, LossWorkspace, PersistenceOptions, Workspace};

fn sizes() -> Vec<usize> {
    std::env::var("TOPOLOGY_BENCH_SIZES")
        .ok()
        .map(|s| s.split(',').filter_map(|x| x.trim().parse().ok()).collect())
        .unwrap_or_else(|| vec![120, 1_000, 20_000, 100_000])
}

fn bench(c: &mut Criterion) {
    let mut group = c.benchmark_group("persistence");
    for n in sizes() {
        if n >= 20_000 {
            group.sample_size(10).sampling_mode(SamplingMode::Flat).measurement_time(Duration::from_secs(8));
        } else {
            group.sample_size(50).sampling_mode(SamplingMode::Auto).measurement_time(Duration::from_secs(3));
        }
        for (kind, name) in [(WeightKind::Smooth, "smooth"), (WeightKind::Uniform, "uniform")] {
            let g = random_geometric_graph(n, 28.0, kind, 7);
            let mut ws = Workspace::new();
            let opts = PersistenceOptions::default();
            let d = ws.compute(g.as_ref(), &opts).expect("valid graph");
            eprintln!("N = {n} {name}: {} edges, {:?}", g.w.len(), d.stats);
            group.bench_with_input(BenchmarkId::new(name, n), &g, |b, g| {
                b.iter(|| black_box(ws.compute(black_box(g.as_ref()), &opts).expect("valid graph")))
            });
            if n <= 1_000 {
                let mut lws = LossWorkspace::default();
                let cfg = LossConfig::default();
                group.bench_with_input(BenchmarkId::new(format!("loss_{name}"), n), &g, |b, g| {
                    b.iter(|| black_box(lws.loss(black_box(g.as_ref()), &cfg).expect("valid graph")))
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
