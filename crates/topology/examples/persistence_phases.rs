//! Seconds per step of the persistence computation (load, H0, pairs, H1 reduction) on
//! the benchmark graphs, one thread, minimum over repeats of the wall clock, with the
//! counts of the computation and a hash of every bar (creator, destroyer, values, edges),
//! so that a faster route can be checked to give the very same diagrams.
//!
//! `cargo run --release -p topology --example persistence_phases -- [N,N,...] [REPEATS] [SEED] [KINDS]`
//! (KINDS: `smooth`, `uniform` or `smooth,uniform`, the default).

mod common;

use std::hash::{Hash, Hasher};

use topology::{Diagram, PersistenceOptions, Workspace};

/// SipHash (fixed keys) of every field of every bar, in order.
fn bars_hash(d: &Diagram) -> u64 {
    let mut h = std::collections::hash_map::DefaultHasher::new();
    for b in &d.bars {
        (b.dim, b.birth.to_bits(), b.death.to_bits(), b.essential).hash(&mut h);
        (b.creator, b.destroyer, b.birth_edge, b.death_edge).hash(&mut h);
    }
    h.finish()
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let sizes = common::sizes(args.get(1));
    let repeats: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(5);
    let seed: u64 = args.get(3).and_then(|s| s.parse().ok()).unwrap_or(7);
    let kinds = args.get(4).map_or("smooth,uniform", String::as_str);
    for &n in &sizes {
        for (kind, name) in common::KINDS {
            if !kinds.split(',').any(|k| k == name) {
                continue;
            }
            let g = common::graph(n, kind, seed);
            let mut ws = Workspace::new();
            let opts = PersistenceOptions::default();
            let mut best = [f64::INFINITY; 4];
            let mut last = None;
            for _ in 0..repeats {
                let (d, t) = ws.compute_timed(g.as_ref(), &opts).expect("valid graph");
                for (b, x) in best.iter_mut().zip(t.to_array()) {
                    *b = b.min(x);
                }
                last = Some(d);
            }
            let ms = best.map(|x| x * 1e3);
            let d = last.expect("at least one repeat");
            let keep = ws.compute(g.as_ref(), &PersistenceOptions { keep_zero_length: true }).expect("valid graph");
            println!(
                "N = {n} {name}: load {:.3} ms, H0 {:.3}, triangles {:.3}, H1 {:.3}, total {:.3}\n  {} bars, hash {:016x}; with zero-length {} bars, hash {:016x}\n  {:?}",
                ms[0],
                ms[1],
                ms[2],
                ms[3],
                ms.iter().sum::<f64>(),
                d.bars.len(),
                bars_hash(&d),
                keep.bars.len(),
                bars_hash(&keep),
                d.stats
            );
        }
    }
}
