//! Analyses one weighted edge list (`i,j,w` per line, nodes 0..n) and prints every
//! descriptor and node metric as `name value...` lines, for comparison with NetworkX
//! (benches/reference/networkx_check.py).
//!
//! Usage: `cargo run -p analysis --example edgelist -- FILE N`

use analysis::{AnalysisConfig, Graph, analyse};

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().collect();
    anyhow::ensure!(args.len() == 3, "usage: edgelist FILE N");
    let n: usize = args[2].parse()?;
    let mut edges = Vec::new();
    let mut w = Vec::new();
    for line in std::fs::read_to_string(&args[1])?.lines().filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = line.split(',').collect();
        anyhow::ensure!(f.len() == 3, "bad line `{line}`");
        edges.push((f[0].trim().parse()?, f[1].trim().parse()?));
        w.push(f[2].trim().parse()?);
    }
    let g = Graph::new(n, &edges, Some(&w))?;
    let a = analyse(&g, None, None, &AnalysisConfig::default())?;
    let d = &a.descriptors;
    for (k, v) in [
        ("mean_degree", d.mean_degree),
        ("median_degree", d.median_degree),
        ("avg_clustering", d.avg_clustering),
        ("avg_clustering_weighted", d.avg_clustering_weighted),
        ("assortativity", d.assortativity),
        ("spectral_gap", d.spectral_gap),
        ("spectral_gap_weighted", d.spectral_gap_weighted),
        ("algebraic_connectivity", d.algebraic_connectivity),
        ("modularity", d.modularity),
        ("modularity_unweighted", d.modularity_unweighted),
        ("triangles", d.triangles as f64),
        ("avg_shortest_path", d.avg_shortest_path),
        ("rich_club", d.rich_club),
    ] {
        println!("{k} {v:.17e}");
    }
    let fmt = |x: &[f64]| x.iter().map(|v| format!("{v:.17e}")).collect::<Vec<_>>().join(" ");
    println!("clustering {}", fmt(&a.nodes.clustering));
    println!("closeness {}", fmt(&a.nodes.closeness));
    println!("betweenness {}", fmt(&a.nodes.betweenness));
    println!("eigenvector {}", fmt(&a.nodes.eigenvector));
    println!("katz {}", fmt(&a.nodes.katz));
    Ok(())
}
