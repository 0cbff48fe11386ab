//! The `simulate` timing table: steps per second and the share of each component for
//! the paper scene (100 particles), 10⁴ and 10⁵ particles at the same density, with and
//! without fluid (dx = a/2 = 0.25, as in the paper scene), on 1 and 2 rayon threads;
//! memory per particle and per lattice node from the resident set size.
//!
//! `cargo run --release -p particles --example timing [-- --quick]`

use std::time::Instant;

use particles::Simulation;
use shared::Scene;

fn scene(count: usize, fluid: bool) -> Scene {
    let mut s = Scene::embedded_default();
    s.particles.count = count;
    s.domain.side = 10.0 * (count as f64 / 100.0).sqrt();
    match &mut s.fluid {
        Some(f) if fluid => f.nodes = (s.domain.side / 0.25).round() as usize,
        _ => s.fluid = None,
    }
    s.validate().unwrap();
    s
}

fn rss_bytes() -> usize {
    let statm = std::fs::read_to_string("/proc/self/statm").unwrap_or_default();
    statm.split_whitespace().nth(1).and_then(|v| v.parse::<usize>().ok()).unwrap_or(0) * 4096
}

fn main() {
    let quick = std::env::args().any(|a| a == "--quick");
    println!("| particles | fluid (nodes, substeps) | threads | steps/s | forces | neighbours | fluid | integrate |");
    println!("|---|---|---|---|---|---|---|---|");
    let mut memory = Vec::new();
    for count in [100usize, 10_000, 100_000] {
        for fluid in [false, true] {
            let scene = scene(count, fluid);
            let before = rss_bytes();
            let mut sim = Simulation::new(&scene).unwrap();
            for _ in 0..3 {
                sim.step().unwrap();
            }
            memory.push((count, fluid, rss_bytes().saturating_sub(before), sim.fluid.as_ref().map(|f| f.nodes())));
            for threads in [1usize, 2] {
                let pool = rayon::ThreadPoolBuilder::new().num_threads(threads).build().unwrap();
                let budget = if quick { 0.5 } else { 3.0 };
                let (steps, secs, t) = pool.install(|| {
                    sim.timings = Default::default();
                    let start = Instant::now();
                    let mut steps = 0u64;
                    // At least one full lattice step cycle.
                    while start.elapsed().as_secs_f64() < budget || steps < 10 {
                        sim.step().unwrap();
                        steps += 1;
                    }
                    (steps, start.elapsed().as_secs_f64(), sim.timings)
                });
                let total = t.total().as_secs_f64();
                let share = |d: std::time::Duration| format!("{:.0}%", 100.0 * d.as_secs_f64() / total);
                let fl = match &sim.fluid {
                    Some(f) => format!("{}², {}", f.nodes(), scene.fluid.as_ref().unwrap().substeps),
                    None => "none".into(),
                };
                println!(
                    "| {count} | {fl} | {threads} | {:.1} | {} | {} | {} | {} |",
                    steps as f64 / secs,
                    share(t.forces),
                    share(t.neighbours),
                    share(t.fluid),
                    share(t.integrate)
                );
            }
        }
    }
    println!();
    for (count, _fluid, bytes, nodes) in memory {
        match nodes {
            None => println!(
                "memory, {count} particles, no fluid: {bytes} B resident ({:.0} B/particle)",
                bytes as f64 / count as f64
            ),
            Some(n) => println!("memory, {count} particles + {n}² nodes: {bytes} B resident"),
        }
    }
    println!(
        "buffers by construction: {} B/particle (state + evaluation, pairs excluded), lattice f64 {} B/node",
        Simulation::bytes_per_particle(),
        3 * 9 * 8 + 4 * 8 + 7 * 8
    );
}
