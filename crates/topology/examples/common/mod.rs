//! The benchmark graphs of the timing examples: random geometric graphs in a periodic box
//! at density 1 and mean degree 28, with smooth and uniform weights.

use topology::generate::{GeometricGraph, WeightKind, random_geometric_graph};

/// The weight kinds, with their names on the command line and in the output.
pub const KINDS: [(WeightKind, &str); 2] = [(WeightKind::Smooth, "smooth"), (WeightKind::Uniform, "uniform")];

/// The node counts given as `N,N,...`, else the four benchmark sizes.
pub fn sizes(arg: Option<&String>) -> Vec<usize> {
    arg.map(|s| s.split(',').filter_map(|x| x.parse().ok()).collect())
        .unwrap_or_else(|| vec![120, 1_000, 20_000, 100_000])
}

/// The benchmark graph with `n` nodes.
pub fn graph(n: usize, kind: WeightKind, seed: u64) -> GeometricGraph {
    random_geometric_graph(n, 28.0, kind, seed)
}
