//! Seeded test graphs: random geometric graphs in a periodic box and periodic triangular
//! lattices. Used by the tests and benchmarks (the pipeline's graphs come from the `graph`
//! crate); the seeded SplitMix64 stream of `shared::rng` keeps them reproducible.

/// The seeded stream the generators draw from (SplitMix64, from `shared::rng`).
pub use shared::rng::SplitMix64;

/// How edge weights depend on the geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightKind {
    /// w = (1 − r/r_c) + 0.1 u, u uniform in [0, 1): a smooth function of distance plus
    /// noise (like a short-range force magnitude).
    Smooth,
    /// w = u, uniform and independent of the geometry.
    Uniform,
}

/// A weighted graph with its node positions.
#[derive(Debug, Clone, PartialEq)]
pub struct GeometricGraph {
    /// Number of nodes.
    pub nodes: usize,
    /// Box side L.
    pub side: f64,
    /// Cutoff r_c.
    pub cutoff: f64,
    /// Node x positions.
    pub x: Vec<f64>,
    /// Node y positions.
    pub y: Vec<f64>,
    /// Lower end of each edge (edges sorted by (i, j)).
    pub i: Vec<u32>,
    /// Higher end.
    pub j: Vec<u32>,
    /// Weight, min-max normalised to [0, 1].
    pub w: Vec<f64>,
}

impl GeometricGraph {
    /// The graph as a [`crate::GraphRef`].
    pub fn as_ref(&self) -> crate::GraphRef<'_> {
        crate::GraphRef::new(self.nodes, &self.i, &self.j, &self.w)
    }
}

/// `nodes` uniform points in a periodic square at density 1 (side √nodes), joined when
/// their minimum-image distance is below r_c = √(mean_degree/π), so the expected degree
/// is `mean_degree` (for r_c < L/2). Weights of `kind`, min-max normalised.
pub fn random_geometric_graph(nodes: usize, mean_degree: f64, kind: WeightKind, seed: u64) -> GeometricGraph {
    let mut rng = SplitMix64::new(seed);
    let side = (nodes as f64).sqrt();
    let cutoff = (mean_degree / std::f64::consts::PI).sqrt();
    let x: Vec<f64> = (0..nodes).map(|_| rng.uniform() * side).collect();
    let y: Vec<f64> = (0..nodes).map(|_| rng.uniform() * side).collect();
    let min_image = |d: f64| d - side * (d / side).round();
    let mut pairs: Vec<(u32, u32, f64)> = Vec::new();
    let cells = (side / cutoff).floor() as usize;
    if cells < 3 {
        for a in 0..nodes {
            for b in a + 1..nodes {
                let (dx, dy) = (min_image(x[a] - x[b]), min_image(y[a] - y[b]));
                let r = (dx * dx + dy * dy).sqrt();
                if r < cutoff {
                    pairs.push((a as u32, b as u32, r));
                }
            }
        }
    } else {
        let cell_of = |p: f64| ((p / side * cells as f64) as usize).min(cells - 1);
        let mut members: Vec<Vec<u32>> = vec![Vec::new(); cells * cells];
        for k in 0..nodes {
            members[cell_of(y[k]) * cells + cell_of(x[k])].push(k as u32);
        }
        for a in 0..nodes {
            let (cx, cy) = (cell_of(x[a]), cell_of(y[a]));
            for oy in [cells - 1, 0, 1] {
                for ox in [cells - 1, 0, 1] {
                    let cell = ((cy + oy) % cells) * cells + (cx + ox) % cells;
                    for &b in &members[cell] {
                        if (b as usize) <= a {
                            continue;
                        }
                        let (dx, dy) = (min_image(x[a] - x[b as usize]), min_image(y[a] - y[b as usize]));
                        let r = (dx * dx + dy * dy).sqrt();
                        if r < cutoff {
                            pairs.push((a as u32, b, r));
                        }
                    }
                }
            }
        }
        pairs.sort_unstable_by_key(|&(a, b, _)| (a, b));
    }
    let raw: Vec<f64> = pairs
        .iter()
        .map(|&(_, _, r)| match kind {
            WeightKind::Smooth => (1.0 - r / cutoff) + 0.1 * rng.uniform(),
            WeightKind::Uniform => rng.uniform(),
        })
        .collect();
    let mut w = Vec::new();
    crate::loss::normalise(&raw, &mut w).expect("generated weights are finite and non-negative");
    GeometricGraph {
        nodes,
        side,
        cutoff,
        x,
        y,
        i: pairs.iter().map(|p| p.0).collect(),
        j: pairs.iter().map(|p| p.1).collect(),
        w,
    }
}

/// The periodic triangular lattice of `side × side` nodes (side ≥ 4, so that its flag
/// complex is a triangulated torus), each node joined to its six neighbours, with weights
/// uniform in [0, 1) from `seed` (or all 1 when `seed` is `None`).
pub fn triangular_torus(side: usize, seed: Option<u64>) -> (usize, Vec<u32>, Vec<u32>, Vec<f64>) {
    let id = |a: usize, b: usize| ((b % side) * side + a % side) as u32;
    let (mut i, mut j) = (Vec::new(), Vec::new());
    for b in 0..side {
        for a in 0..side {
            for (da, db) in [(1, 0), (0, 1), (1, 1)] {
                let (p, q) = (id(a, b), id(a + da, b + db));
                i.push(p.min(q));
                j.push(p.max(q));
            }
        }
    }
    let w = match seed {
        None => vec![1.0; i.len()],
        Some(s) => {
            let mut rng = SplitMix64::new(s);
            (0..i.len()).map(|_| rng.uniform()).collect()
        }
    };
    (side * side, i, j, w)
}
