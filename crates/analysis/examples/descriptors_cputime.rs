//! CPU milliseconds of the full analysis and of each heavy part on the benchmark graphs
//! (periodic random geometric graphs, mean degree 28; `benches/support/rgg.rs`), one
//! rayon thread. CPU time rather than wall time, so that numbers taken on a shared,
//! loaded machine compare with the reference tools' `time.process_time()`
//! (`benches/reference/igraph_timing.py`). Sums the on-CPU nanoseconds of every thread
//! of the process from /proc/self/task/*/schedstat (Linux). Each part runs at least
//! once and until it has used 2 s of CPU (at most 5 runs; fast parts in blocks of
//! 100 ms); the median is printed.
//!
//! `cargo run --profile dev -p analysis --example descriptors_cputime -- [N,N,...] [DIR]`
//! (with `CARGO_PROFILE_DEV_PACKAGE_ANALYSIS_OPT_LEVEL=3`, as the criterion numbers).
//! With DIR, each graph is also written to `DIR/rgg_N.csv` (`i,j,w` per line), so that
//! `igraph_timing.py --edges DIR` times the references on the very same graphs: how
//! many power iterations eigenvector centrality needs, for one, depends on the draw.
//! A third argument times only the parts whose name starts with it (e.g. `eigenvector`;
//! `-` as DIR writes no graphs).

use std::hint::black_box;

use analysis::{AnalysisConfig, Solver, analyse, centrality, clustering, community, paths, ricci, spectral};

#[path = "../benches/support/rgg.rs"]
mod rgg;

/// One timed part of the analysis.
type Part<'a> = Box<dyn Fn() + 'a>;

fn cpu_ns() -> u64 {
    let mut total = 0;
    for task in std::fs::read_dir("/proc/self/task").expect("Linux /proc") {
        let path = task.expect("task entry").path().join("schedstat");
        if let Ok(s) = std::fs::read_to_string(path) {
            total += s.split_whitespace().next().and_then(|x| x.parse::<u64>().ok()).unwrap_or(0);
        }
    }
    total
}

fn median_ms(mut f: impl FnMut()) -> f64 {
    // The scheduler accounts CPU time in ticks of a few ms: repeat fast parts in blocks
    // of at least 100 ms (calibrated on the wall clock).
    let t = std::time::Instant::now();
    f();
    let block = (0.1 / t.elapsed().as_secs_f64().max(1e-6)).ceil().clamp(1.0, 10_000.0) as usize;
    let mut times = Vec::new();
    let budget = cpu_ns() + 2_000_000_000;
    while times.is_empty() || (cpu_ns() < budget && times.len() < 5) {
        let t0 = cpu_ns();
        for _ in 0..block {
            f();
        }
        times.push((cpu_ns() - t0) as f64 / 1e6 / block as f64);
    }
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn main() {
    rayon::ThreadPoolBuilder::new().num_threads(1).build_global().expect("one global rayon pool");
    let sizes: Vec<usize> = std::env::args()
        .nth(1)
        .map(|s| s.split(',').map(|x| x.parse().expect("N")).collect())
        .unwrap_or(vec![1_000, 5_000]);
    let dir = std::env::args().nth(2).filter(|d| d != "-").map(std::path::PathBuf::from);
    let only = std::env::args().nth(3).unwrap_or_default();
    println!("n,edges,part,median_cpu_ms");
    for n in sizes {
        let g = rgg::random_geometric(n, 42);
        if let Some(dir) = &dir {
            let mut csv = String::new();
            for (&(i, j), w) in g.edges().iter().zip(g.weights()) {
                csv.push_str(&format!("{i},{j},{w:e}\n"));
            }
            std::fs::create_dir_all(dir).expect("edge list directory");
            std::fs::write(dir.join(format!("rgg_{n}.csv")), csv).expect("edge list written");
        }
        let comps = paths::components(&g, false);
        let cfg = AnalysisConfig::default();
        let lambda = spectral::adjacency_max(&g, Solver::Auto).expect("λ_max");
        let parts: Vec<(&str, Part)> = vec![
            ("full", Box::new(|| drop(black_box(analyse(&g, None, None, &cfg).expect("analysis"))))),
            ("betweenness+closeness+avg_shortest_path", Box::new(|| drop(black_box(paths::path_metrics(&g, &comps))))),
            ("ollivier_ricci", Box::new(|| drop(black_box(ricci::ollivier_ricci(&g, 0.5).expect("ricci"))))),
            ("clustering+triangles", Box::new(|| drop(black_box(clustering::clustering(&g))))),
            ("louvain_one_seed", Box::new(|| drop(black_box(community::louvain(&g, true, 1.0, 1e-7, 1))))),
            ("algebraic_connectivity", Box::new(|| drop(black_box(spectral::fiedler_value(&g, Solver::Auto))))),
            ("spectral_gap", Box::new(|| drop(black_box(spectral::normalized_gap(&g, false, Solver::Auto))))),
            ("spectral_gap_weighted", Box::new(|| drop(black_box(spectral::normalized_gap(&g, true, Solver::Auto))))),
            ("lambda_max", Box::new(|| drop(black_box(spectral::adjacency_max(&g, Solver::Auto))))),
            ("eigenvector", Box::new(|| drop(black_box(centrality::eigenvector(&g))))),
            ("katz", Box::new(|| drop(black_box(centrality::katz(&g, lambda))))),
        ];
        for (name, f) in parts.into_iter().filter(|(name, _)| name.starts_with(&only)) {
            println!("{n},{},{name},{:.2}", g.edge_count(), median_ms(f));
        }
    }
}
