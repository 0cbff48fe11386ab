//! MLUPS per second of *CPU time* of the running thread (from /proc/thread-self/schedstat),
//! one thread, so that a loaded shared machine (time slicing) does not distort the
//! kernel's own rate. A large memcpy is measured the same way, before and after the
//! kernels, as the bandwidth bound. The in-place (AA) and two-lattice kernels alternate
//! size by size so that both see the same load. Linux only.
//! Run: `cargo run --release -p lbm --example cputime`; `-- --quick 512,2048` times only
//! the in-place BGK kernel at the given sizes (f32 and f64), for A/B runs of two builds.

use lbm::{Lattice, LatticeConfig, Operator, Real, Streaming, flows};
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

/// Copy bandwidth (bytes read + written per CPU second, and per wall second).
fn memcpy() -> (f64, f64) {
    let len = 256 << 20;
    let src = vec![1u8; len];
    let mut dst = vec![0u8; len];
    let (cpu, wall) = measure(2.0, || {
        dst.copy_from_slice(black_box(&src));
        // Keep the copy: dst is otherwise dead and the copy would be optimised away.
        black_box(&mut dst);
    });
    (2.0 * len as f64 / cpu, 2.0 * len as f64 / wall)
}

fn step<T: Real>(op: Operator, n: usize, streaming: Streaming, bw: f64) {
    let cfg = LatticeConfig::new(n, 0.8).with_operator(op).with_streaming(streaming);
    let mut lat = Lattice::<T>::new(cfg).expect("valid");
    lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, 0.02, ix, iy));
    // An even number of steps per call: the in-place kernel's two halves alternate.
    let (cpu, wall) = measure(2.0, || lat.run(2).expect("stable"));
    let mlups = 2.0 * (n * n) as f64 / cpu * 1e-6;
    let own = bw / lat.bytes_per_node() as f64 * 1e-6;
    let target = bw / Lattice::<T>::BYTES_PER_NODE as f64 * 1e-6;
    let scheme = match streaming {
        Streaming::InPlace => "in place",
        Streaming::TwoLattice => "two lattices",
    };
    println!(
        "| {} | {} | {n}² | {scheme} | {mlups:.0} | {:.0} | {own:.0} | {:.0}% | {:.0}% |",
        op.name(),
        T::NAME,
        2.0 * (n * n) as f64 / wall * 1e-6,
        100.0 * mlups / own,
        100.0 * mlups / target
    );
}

fn main() {
    let pool = rayon::ThreadPoolBuilder::new().num_threads(1).build().expect("pool");
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("--quick") {
        let sizes: Vec<usize> = args
            .get(1)
            .map(|s| s.split(',').map(|v| v.parse().expect("sizes: comma-separated integers")).collect())
            .unwrap_or_else(|| vec![512, 2048]);
        pool.install(|| {
            let (bw, _) = memcpy();
            println!("memcpy 256 MiB: {:.1} GB/s per CPU second", bw * 1e-9);
            for &n in &sizes {
                step::<f32>(Operator::Bgk, n, Streaming::InPlace, bw);
                step::<f64>(Operator::Bgk, n, Streaming::InPlace, bw);
            }
        });
        return;
    }
    pool.install(|| {
        let (bw, wall) = memcpy();
        println!("memcpy 256 MiB: {:.1} GB/s per CPU second ({:.1} GB/s wall), read + write", bw * 1e-9, wall * 1e-9);
        println!(
            "| operator | precision | N | scheme | MLUPS (CPU time) | MLUPS (wall) | bound of its scheme | fraction | fraction of the 18-value bound |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        let both = |op: Operator, n: usize, f64_too: bool| {
            for s in [Streaming::InPlace, Streaming::TwoLattice] {
                step::<f32>(op, n, s, bw);
            }
            if f64_too {
                for s in [Streaming::InPlace, Streaming::TwoLattice] {
                    step::<f64>(op, n, s, bw);
                }
            }
        };
        for n in [128, 512, 1024, 2048] {
            both(Operator::Bgk, n, true);
        }
        for op in [Operator::Trt { magic: 3.0 / 16.0 }, Operator::Mrt] {
            both(op, 512, true);
            both(op, 2048, false);
        }
        // Reading the fields goes through the layout: after an odd number of in-place
        // steps the state is swapped. The particle stage reads them after every step.
        for streaming in [Streaming::InPlace, Streaming::TwoLattice] {
            let n = 512;
            let cfg = LatticeConfig::new(n, 0.8).with_streaming(streaming);
            let mut lat = Lattice::<f64>::new(cfg).expect("valid");
            lat.set_equilibrium(|ix, iy| flows::taylor_green(n, 1, 0.02, ix, iy));
            for parity in ["even", "odd"] {
                let (cpu, _) = measure(1.0, || {
                    black_box(lat.fields());
                });
                println!("fields() 512² f64, {streaming:?}, after an {parity} step count: {:.1} ms CPU", cpu * 1e3);
                lat.step_once().expect("stable");
            }
        }
        let (bw2, wall2) = memcpy();
        println!(
            "memcpy again at the end: {:.1} GB/s per CPU second ({:.1} GB/s wall)",
            bw2 * 1e-9,
            wall2 * 1e-9
        );
    });
}
