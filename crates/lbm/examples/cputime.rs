//! MLUPS per second of *CPU time* of the running thread (from /proc/thread-self/schedstat),
//! one thread, so that a loaded shared machine (time slicing) does not distort the
//! kernel's own rate. A large memcpy is measured the same way as the bandwidth bound.
//! Linux only. Run: `cargo run --release -p lbm --example cputime`.

use lbm::{Lattice, LatticeConfig, Operator, Real, flows};
use std::hint::black_box;
use std::time::Instant;

fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("Linux schedstat");
    s.split_whitespace().next().and_then(|v| v.parse().ok()).expect("run time in ns")
}

/// Runs `f` repeatedly for at least `min_cpu_s` of CPU time; returns (CPU s, wall s) per call.
fn measure(min_cpu_s: f64, mut f: impl FnMut()) -> (f64, f64) {
    f();
    let (c0, w0) = (cpu_ns(), Instant::now());
    let mut calls = 0u64;
    while (cpu_ns() - c0) as f64 * 1e-9 < min_cpu_s {
        f();
        calls += 1;
    }
    (((cpu_ns() - c0) as f64 * 1e-9) / calls as f64, w0.elapsed().as_secs_f64() / calls as f64)
}

fn step<T: Real>(op: Operator, n: usize, bw: f64) {
    let mut lat = Lattice::<T>::new(LatticeConfig::new(n, 0.8).with_operator(op)).expect("valid");
    lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, 0.02, ix, iy));
    let (cpu, wall) = measure(2.0, || lat.step_once().expect("stable"));
    let mlups = (n * n) as f64 / cpu * 1e-6;
    let bound = bw / (27 * T::BYTES) as f64 * 1e-6;
    println!(
        "| {} | {} | {n}² | {mlups:.0} | {:.0} | {bound:.0} | {:.0}% |",
        op.name(),
        T::NAME,
        (n * n) as f64 / wall * 1e-6,
        100.0 * mlups / bound
    );
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    pool.install(|| {
        let len = 256 << 20;
        let src = vec![1u8; len];
        let mut dst = vec![0u8; len];
        let (cpu, wall) = measure(2.0, || dst.copy_from_slice(black_box(&src)));
        let bw = 2.0 * len as f64 / cpu;
        println!(
            "memcpy 256 MiB: {:.1} GB/s per CPU second ({:.1} GB/s wall), read + write",
            bw * 1e-9,
            2.0 * len as f64 / wall * 1e-9
        );
        println!("| operator | precision | N | MLUPS (CPU time) | MLUPS (wall) | bound 27 values/node | fraction |");
        println!("|---|---|---|---|---|---|---|");
        for n in [128, 512, 2048] {
            step::<f32>(Operator::Bgk, n, bw);
            step::<f64>(Operator::Bgk, n, bw);
        }
        for op in [Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt] {
            step::<f32>(op, 512, bw);
        }
    });
}
