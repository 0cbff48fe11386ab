//! CPU seconds per persistence computation on the benchmark graphs (random geometric
//! graphs in a periodic box, mean degree 28), one thread. CPU time rather than wall time
//! so that numbers taken on a shared, loaded machine compare with the reference tools'
//! `time.process_time()`, which reads the same clock as this: the process's CPU-time
//! clock, `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)` (Linux). The thread's
//! /proc/thread-self/schedstat, read before, is brought up to date only at the scheduler's
//! 4 ms ticks (and by such a clock read), so blocks of one call at N = 20,000 measured
//! whole ticks: medians of 43.999 and 41.999 ms smooth, 161.990 and 159.971 uniform.
//!
//! `cargo run --release -p topology --example persistence_cputime -- [N,N,...] [SEED]`

use topology::generate::{WeightKind, random_geometric_graph};
use topology::{PersistenceOptions, Workspace};

fn cpu_ns() -> u64 {
    let mut t = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `t` is a valid timespec for the call to fill.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "the process CPU-time clock: {}", std::io::Error::last_os_error());
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sizes: Vec<usize> = args
        .get(1)
        .map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![120, 1_000, 20_000, 100_000]);
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(7);
    println!("n,kind,edges,triangles,blocks,median_cpu_ms,min_cpu_ms");
    for &n in &sizes {
        for (kind, name) in [(WeightKind::Smooth, "smooth"), (WeightKind::Uniform, "uniform")] {
            let g = random_geometric_graph(n, 28.0, kind, seed);
            let mut ws = Workspace::new();
            let opts = PersistenceOptions::default();
            let d = ws.compute(g.as_ref(), &opts).expect("valid graph");
            // Blocks of `calls` computations of at least ~50 ms each, at least 5 blocks or
            // 2 s, the block size calibrated on the wall clock.
            let t = std::time::Instant::now();
            std::hint::black_box(ws.compute(g.as_ref(), &opts).expect("valid graph"));
            let once = t.elapsed().as_nanos().max(1) as u64;
            let calls = (50_000_000 / once).clamp(1, 100_000) as usize;
            let mut times = Vec::new();
            let budget = cpu_ns() + 2_000_000_000;
            while times.len() < 3 || (cpu_ns() < budget && times.len() < 5) {
                let t = cpu_ns();
                for _ in 0..calls {
                    std::hint::black_box(ws.compute(std::hint::black_box(g.as_ref()), &opts).expect("valid graph"));
                }
                times.push((cpu_ns() - t) as f64 * 1e-6 / calls as f64);
            }
            times.sort_by(f64::total_cmp);
            let median = times[times.len() / 2];
            println!(
                "{n},{name},{},{},{},{median:.4},{:.4}",
                g.w.len(),
                d.stats.triangles.map_or(String::new(), |t| t.to_string()),
                times.len(),
                times[0]
            );
        }
    }
}
