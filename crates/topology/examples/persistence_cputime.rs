//! CPU seconds per persistence computation on the benchmark graphs (random geometric
//! graphs in a periodic box, mean degree 28), one thread. CPU time rather than wall time
//! so that numbers taken on a shared, loaded machine compare with the reference tools'
//! `time.process_time()`, which reads the same clock: the process's CPU-time clock,
//! `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)` (Linux), read around blocks of calls (a
//! thread's schedstat would move only at the scheduler's ticks).
//!
//! `cargo run --release -p topology --example persistence_cputime -- [N,N,...] [SEED]`

mod common;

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
    let sizes = common::sizes(args.get(1));
    let seed: u64 = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(7);
    println!("n,kind,edges,triangles,blocks,median_cpu_ms,min_cpu_ms");
    for &n in &sizes {
        for (kind, name) in common::KINDS {
            let g = common::graph(n, kind, seed);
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
