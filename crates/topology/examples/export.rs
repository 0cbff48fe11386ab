//! Writes a benchmark graph and its diagram as CSV, for the reference comparison in
//! `benches/reference/compare.py`:
//! `cargo run --release -p topology --example export -- N smooth|uniform SEED DIR`.

use std::io::Write;
use std::time::Instant;

use topology::generate::{WeightKind, random_geometric_graph};
use topology::{PersistenceOptions, Workspace};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 5, "usage: export N smooth|uniform SEED DIR");
    let n: usize = args[1].parse()?;
    let kind = if args[2] == "smooth" { WeightKind::Smooth } else { WeightKind::Uniform };
    let seed: u64 = args[3].parse()?;
    let dir = std::path::Path::new(&args[4]);
    std::fs::create_dir_all(dir)?;
    let g = random_geometric_graph(n, 28.0, kind, seed);
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("graph.csv"))?);
    writeln!(f, "i,j,w,nodes")?;
    for k in 0..g.w.len() {
        writeln!(f, "{},{},{:e},{}", g.i[k], g.j[k], g.w[k], g.nodes)?;
    }
    let mut ws = Workspace::new();
    let t = Instant::now();
    let (d, phases) = ws.compute_timed(g.as_ref(), &PersistenceOptions::default())?;
    let secs = t.elapsed().as_secs_f64();
    let mut f = std::io::BufWriter::new(std::fs::File::create(dir.join("diagram.csv"))?);
    writeln!(f, "dim,birth,death,essential")?;
    for b in &d.bars {
        writeln!(f, "{},{:e},{:e},{}", b.dim, b.birth, b.death, b.essential as u8)?;
    }
    println!(
        "{{\"n\": {n}, \"edges\": {}, \"seconds\": {secs}, \"bars\": {}, \"phases\": {:?}, \"stats\": \"{:?}\"}}",
        g.w.len(),
        d.bars.len(),
        phases.to_array(),
        d.stats
    );
    Ok(())
}
