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
    system_at(n, MEAN_DEGREE, seed)
}

/// Uniform positions in a box sized for mean degree `degree` = ρπr_c².
fn system_at(n: usize, degree: f64, seed: u64) -> (Periodic, Vec<f64>, Vec<f64>) {
    let density = degree / (std::f64::consts::PI * CUTOFF * CUTOFF);
    let side = (n as f64 / density).sqrt();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let xs = (0..n).map(|_| rng.random::<f64>() * side).collect();
    let ys = (0..n).map(|_| rng.random::<f64>() * side).collect();
    (Periodic::new(side).unwrap(), xs, ys)
}

/// CPU seconds (user + system) used by this process so far, from /proc/self/stat (10 ms
/// ticks). Under load from other processes, CPU time stays meaningful where wall time
/// does not; with one busy thread it is that thread's time.
fn cpu_seconds() -> f64 {
    std::fs::read_to_string("/proc/self/stat")
        .ok()
        .and_then(|s| {
            let rest = s.rsplit_once(')')?.1;
            let f: Vec<&str> = rest.split_whitespace().collect();
            Some((f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?) / 100.0)
        })
        .unwrap_or(0.0)
}

/// Resident set size from /proc/self/statm (0 where unavailable). Used for the k-d
/// tree, whose allocation kiddo does not report.
fn resident_bytes() -> usize {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1).and_then(|v| v.parse::<usize>().ok()))
        .map_or(0, |pages| pages * 4096)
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
                let rss_before = resident_bytes();
                let mut search = NeighbourSearch::new(periodic, CUTOFF, n, method).unwrap();
                pool.install(|| search.rebuild(&xs, &ys).unwrap());
                let rss_growth = resident_bytes().saturating_sub(rss_before);
                // CPU time per rebuild over at least ~1 s of CPU.
                let reps = (2_000_000 / n).max(2);
                let cpu0 = cpu_seconds();
                pool.install(|| {
                    for _ in 0..reps {
                        black_box(search.rebuild(&xs, &ys).unwrap().len());
                    }
                });
                eprintln!(
                    "cpu {name}/{threads}t N={n}: {:.3} ms CPU per rebuild (mean of {reps})",
                    (cpu_seconds() - cpu0) / reps as f64 * 1e3
                );
                let id = BenchmarkId::new(format!("{name}/{threads}t"), n);
                group.bench_function(id, |b| {
                    b.iter(|| pool.install(|| black_box(search.rebuild(black_box(&xs), black_box(&ys)).unwrap().len())))
                });
                let pair_bytes = search.pairs().allocated_bytes();
                eprintln!(
                    "memory {name}/{threads}t N={n}: structure {:.1} B/particle, pair buffers {:.1} B/particle, \
                     resident growth {:.1} B/particle ({} pairs)",
                    (search.allocated_bytes() - pair_bytes) as f64 / n as f64,
                    pair_bytes as f64 / n as f64,
                    rss_growth as f64 / n as f64,
                    search.pairs().len()
                );
            }
        }
    }
    group.finish();
}

/// The regimes behind the `auto` rule: one thread, N = 20,000, mean degree from sparse
/// to dense, and a clustered system (all particles in 1 % of the box area).
fn bench_regimes(c: &mut Criterion) {
    let mut group = c.benchmark_group("regime");
    group.sample_size(10);
    let n = 20_000;
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().unwrap();
    for degree in [0.5, 4.0, 28.0, 200.0] {
        let (periodic, xs, ys) = system_at(n, degree, 9);
        for (name, method) in [("cells", Method::Cells), ("kdtree", Method::Kdtree)] {
            let mut search = NeighbourSearch::new(periodic, CUTOFF, n, method).unwrap();
            group.bench_function(BenchmarkId::new(format!("{name}/degree"), degree), |b| {
                b.iter(|| pool.install(|| black_box(search.rebuild(black_box(&xs), black_box(&ys)).unwrap().len())))
            });
        }
    }
    // Clustered: uniform in a square of 10 % of the side (1 % of the area) of a box at
    // mean degree 0.28, so the local mean degree is about 28 and most cells are empty.
    let n = 5_000;
    let (periodic, mut xs, mut ys) = system_at(n, 0.28, 10);
    let side = periodic.side();
    for v in xs.iter_mut().chain(ys.iter_mut()) {
        *v = 0.45 * side + 0.1 * *v;
    }
    for (name, method) in [("cells", Method::Cells), ("kdtree", Method::Kdtree)] {
        let mut search = NeighbourSearch::new(periodic, CUTOFF, n, method).unwrap();
        group.bench_function(BenchmarkId::new(format!("{name}/clustered"), n), |b| {
            b.iter(|| pool.install(|| black_box(search.rebuild(black_box(&xs), black_box(&ys)).unwrap().len())))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_search, bench_regimes);
criterion_main!(benches);
