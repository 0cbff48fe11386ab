//! The summary over steps of each descriptor (mean, standard deviation, min, max), as
//! the study's text reports them.

use shared::tables::DescriptorsTable;

/// One descriptor's statistics over steps, undefined (null) steps left out.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Descriptor (column) name.
    pub name: &'static str,
    /// Steps with a defined value.
    pub count: usize,
    /// Mean over those steps (NaN if none).
    pub mean: f64,
    /// Sample standard deviation (n − 1; 0 for one step, NaN for none).
    pub std: f64,
    /// Smallest value.
    pub min: f64,
    /// Largest value.
    pub max: f64,
}

/// Statistics of every descriptor column.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Summary {
    /// Number of steps.
    pub steps: usize,
    /// One row per descriptor, in table order.
    pub rows: Vec<SummaryRow>,
}

fn row(name: &'static str, values: impl Iterator<Item = f64>) -> SummaryRow {
    let v: Vec<f64> = values.filter(|x| !x.is_nan()).collect();
    let count = v.len();
    if count == 0 {
        return SummaryRow { name, count, mean: f64::NAN, std: f64::NAN, min: f64::NAN, max: f64::NAN };
    }
    let mean = v.iter().sum::<f64>() / count as f64;
    let std =
        if count > 1 { (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (count - 1) as f64).sqrt() } else { 0.0 };
    let min = v.iter().copied().fold(f64::INFINITY, f64::min);
    let max = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    SummaryRow { name, count, mean, std, min, max }
}

/// Summarises a descriptors table (all runs together; filter rows first for one run).
pub fn summarize(t: &DescriptorsTable) -> Summary {
    let f = |name: &'static str, col: &[f64]| row(name, col.iter().copied());
    let u = |name: &'static str, col: &[u64]| row(name, col.iter().map(|&x| x as f64));
    let rows = vec![
        u("nodes", &t.nodes),
        u("edges", &t.edges),
        f("mean_degree", &t.mean_degree),
        f("median_degree", &t.median_degree),
        f("avg_clustering", &t.avg_clustering),
        f("avg_clustering_weighted", &t.avg_clustering_weighted),
        f("assortativity", &t.assortativity),
        f("spectral_gap", &t.spectral_gap),
        f("spectral_gap_weighted", &t.spectral_gap_weighted),
        f("algebraic_connectivity", &t.algebraic_connectivity),
        f("modularity", &t.modularity),
        f("modularity_std", &t.modularity_std),
        f("modularity_unweighted", &t.modularity_unweighted),
        f("modularity_unweighted_std", &t.modularity_unweighted_std),
        f("force_alignment_variance", &t.force_alignment_variance),
        f("interaction_strength", &t.interaction_strength),
        f("avg_edge_distance", &t.avg_edge_distance),
        f("distance_variance", &t.distance_variance),
        f("triangles", &t.triangles),
        f("avg_shortest_path", &t.avg_shortest_path),
        row("connected", t.connected.iter().map(|&c| if c { 1.0 } else { 0.0 })),
        u("components", &t.components),
        u("largest_component", &t.largest_component),
        f("rich_club", &t.rich_club),
    ];
    Summary { steps: t.step.len(), rows }
}

impl Summary {
    /// A fixed-width text table.
    pub fn to_text(&self) -> String {
        let mut s =
            format!("{:<26} {:>5} {:>14} {:>14} {:>14} {:>14}\n", "descriptor", "n", "mean", "std", "min", "max");
        for r in &self.rows {
            s += &format!(
                "{:<26} {:>5} {:>14.6} {:>14.6} {:>14.6} {:>14.6}\n",
                r.name, r.count, r.mean, r.std, r.min, r.max
            );
        }
        s
    }

    /// One line: steps, and the mean ± std of a few headline descriptors.
    pub fn one_line(&self) -> String {
        let pick = |name: &str| self.rows.iter().find(|r| r.name == name);
        let mut parts = vec![format!("analysed {} steps", self.steps)];
        for name in ["mean_degree", "avg_clustering", "spectral_gap", "modularity", "triangles"] {
            if let Some(r) = pick(name) {
                parts.push(format!("{name} {:.4} ± {:.4}", r.mean, r.std));
            }
        }
        parts.join(", ")
    }
}
