//! MLUPS of the fused collide-and-stream step at 128², 512², 2048² in f32 and f64 with 1
//! and 2 threads, for the in-place (AA) and the two-lattice kernel, and a large memory copy
//! measured in the same run as the bandwidth bound; also [`lbm::Lattice::fields`] at 512²
//! f64 with 1 and 2 threads (group `fields_f64`).
//!
//! Read the results as: bound (MLUPS) = copy bandwidth / bytes per node, with
//! [`lbm::Lattice::BYTES_PER_NODE`] = 18 values for the in-place kernel (9 loads and 9
//! stores to the same lines) and [`lbm::Lattice::BYTES_PER_NODE_TWO_LATTICE`] = 27 values
//! (plus 9 write-allocate reads of the destination with ordinary stores). The copy's
//! throughput counts bytes read plus bytes written (2 × the buffer). One iteration is
//! two steps (both halves of the AA pattern). `benches/reference/mlups_table.py` turns
//! criterion's estimates into a Markdown table (measured figures: docs/performance.md).

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use lbm::{Lattice, LatticeConfig, Operator, Real, Streaming, flows};
use std::hint::black_box;

fn lattice<T: Real>(n: usize, streaming: Streaming) -> Lattice<T> {
    let cfg = LatticeConfig::new(n, 0.8).with_operator(Operator::Bgk).with_streaming(streaming);
    let mut lat = Lattice::<T>::new(cfg).expect("valid config");
    lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, 0.02, ix, iy));
    lat
}

fn pool(threads: usize) -> rayon::ThreadPool {
    rayon::ThreadPoolBuilder::new().num_threads(threads).build().expect("thread pool")
}

fn memcpy(c: &mut Criterion) {
    let mut g = c.benchmark_group("memcpy");
    let len = 256 << 20; // 256 MiB, far beyond any cache
    let src = vec![1u8; len];
    let mut dst = vec![0u8; len];
    g.throughput(Throughput::Bytes(2 * len as u64));
    g.sample_size(10);
    g.bench_function("256MiB", |b| {
        b.iter(|| {
            dst.copy_from_slice(black_box(&src));
            black_box(&mut dst);
        })
    });
    // Two threads, each copying one half: the bound for the two-thread steps.
    let p = pool(2);
    g.bench_function("256MiB_2t", |b| {
        p.install(|| {
            b.iter(|| {
                use rayon::prelude::*;
                dst.par_chunks_mut(len / 2).zip(black_box(&src).par_chunks(len / 2)).for_each(|(d, s)| {
                    d.copy_from_slice(s);
                    black_box(d);
                })
            })
        })
    });
    g.finish();
}

fn step<T: Real>(c: &mut Criterion) {
    let mut g = c.benchmark_group(format!("step_{}", T::NAME));
    for n in [128usize, 512, 2048] {
        g.throughput(Throughput::Elements(2 * (n * n) as u64));
        if n >= 2048 {
            g.sample_size(10);
        }
        for threads in [1usize, 2] {
            for (name, streaming) in [("aa", Streaming::InPlace), ("two", Streaming::TwoLattice)] {
                let mut lat = lattice::<T>(n, streaming);
                let p = pool(threads);
                g.bench_with_input(BenchmarkId::new(format!("{name}_{threads}t"), n), &n, |b, _| {
                    p.install(|| b.iter(|| lat.run(2).expect("stable")))
                });
            }
        }
    }
    g.finish();
}

/// [`Lattice::fields`] (ρ, u, stress, vorticity of every node), which the particle stage
/// calls after every lattice step: 512² f64 in place, after an odd step count (swapped
/// layout), 1 and 2 threads.
fn fields(c: &mut Criterion) {
    let mut g = c.benchmark_group("fields_f64");
    let n = 512;
    g.throughput(Throughput::Elements((n * n) as u64));
    let mut lat = lattice::<f64>(n, Streaming::InPlace);
    lat.run(1).expect("stable");
    for threads in [1usize, 2] {
        let p = pool(threads);
        g.bench_with_input(BenchmarkId::new(format!("{threads}t"), n), &n, |b, _| {
            p.install(|| b.iter(|| black_box(lat.fields())))
        });
    }
    g.finish();
}

criterion_group!(benches, memcpy, step::<f32>, step::<f64>, fields);
criterion_main!(benches);
