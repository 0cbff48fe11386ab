//! CPU seconds per persistence computation on the benchmark graphs (random geometric
//! graphs in a periodic box, mean degree 28), one thread. CPU time rather than wall time
//! so that numbers taken on a shared, loaded machine compare with the reference tools'
//! `time.process_time()`. Reads this thread's on-CPU nanoseconds from
//! /proc/thread-self/schedstat (Linux).
//!
//! `cargo run --release -p topology --example persistence_cputime -- [N,N,...] [SEED]`

use topology::generate::{WeightKind, random_geometric_graph};
use topology::{PersistenceOptions, Workspace};

fn cpu_ns() -> u64 {
    let s = std::fs::read_to_string("/proc/thread-self/schedstat").expect("Linux schedstat");
    s.split_whitespace().next().and_then(|x| x.parse().ok()).expect("on-CPU nanoseconds")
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
            // Blocks of `calls` computations of at least ~50 ms each (schedstat is only
            // updated at scheduler events), at least 5 blocks or 2 s.
            // Calibrate the block size on the wall clock (schedstat may read 0 for one call).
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
