//! Neighbour search, build + query, at mean degree 28 (density ρ = 28/(π r_c²), r_c = 3)
//! for N = 10³..10⁶, both methods, on rayon pools of one and two threads.
//!
//! `cargo bench -p graph --bench search -- --warm-up-time 1 --measurement-time 3`
//! Set `GRAPH_BENCH_MAX_N` (default 1000000) to skip larger sizes.

use std::hint::black_box;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use graph::{Method, NeighbourSearch, Periodic};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

const CUTOFF: f64 = 3.0;
const MEAN_DEGREE: f64 = 28.0;

/// Uniform positions in a box sized for the mean degree: ρπr_c² = 28.
fn system(n: usize, seed: u64) -> (Periodic, Vec<f64>, Vec<f64>) {
    let density = MEAN_DEGREE / (std::f64::consts::PI * CUTOFF * CUTOFF);
    let side = (n as f64 / density).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xs = (0..n).map(|_| rng.random::<f64>() * side).collect();
    let ys = (0..n).map(|_| rng.random::<f64>() * side).collect();
    (Periodic::new(side).unwrap(), xs, ys)
}

fn bench_search(c: &mut Criterion) {
    let max_n: usize = std::env::var("GRAPH_BENCH_MAX_N").ok().and_then(|v| v.parse().ok()).unwrap_or(1_000_000);
    let mut group = c.benchmark_group("search");
    group.sample_size(10);
    for n in [1_000usize, 10_000, 100_000, 1_000_000].into_iter().filter(|&n| n <= max_n) {
        let (periodic, xs, ys) = system(n, 7);
        group.throughput(Throughput::Elements(n as u64));
        for threads in [1usize, 2] {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
            for (name, method) in [("cells", Method::Cells), ("kdtree", Method::Kdtree)] {
                let mut search = NeighbourSearch::new(periodic, CUTOFF, n, method).unwrap();
                pool.install(|| search.rebuild(&xs, &ys).unwrap());
                let id = BenchmarkId::new(format!("{name}/{threads}t"), n);
                group.bench_function(id, |b| {
                    b.iter(|| pool.install(|| black_box(search.rebuild(black_box(&xs), black_box(&ys)).unwrap().len())))
                });
                eprintln!(
                    "memory {name} N={n}: {:.1} bytes/particle with pairs ({} pairs)",
                    search.allocated_bytes() as f64 / n as f64,
                    search.pairs().len()
                );
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench_search);
criterion_main!(benches);
