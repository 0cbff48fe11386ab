//! Summaries of a diagram: Betti curves and the topology metrics of model.md §8.

use serde::Serialize;

use crate::persistence::Diagram;

/// Betti curves and lifetimes of one diagram.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Summary {
    /// Thresholds p_k = k / grid, k = 0..=grid.
    pub thresholds: Vec<f64>,
    /// β0(p): bars of dimension 0 alive at p (death < p ≤ birth; essential: p ≤ birth).
    pub betti0: Vec<u32>,
    /// β1(p).
    pub betti1: Vec<u32>,
    /// Connected components (essential H0 bars).
    pub components: usize,
    /// Essential H1 classes (loops never filled, e.g. the two cycles of a periodic box).
    pub essential_h1: usize,
    /// Dominant H0 lifetime: the longest finite H0 bar (the essential bar always has
    /// length 1); `None` if there is none.
    pub dominant_h0: Option<f64>,
    /// Every H1 lifetime (essential bars: their birth), longest first.
    pub h1_lifetimes: Vec<f64>,
    /// Mean H1 lifetime (`None` without H1 bars).
    pub h1_mean: Option<f64>,
    /// Median H1 lifetime (mean of the two middle values for an even count).
    pub h1_median: Option<f64>,
    /// H0 bars with length ≥ ε (the essential ones included).
    pub h0_above_epsilon: usize,
    /// H1 bars with length ≥ ε.
    pub h1_above_epsilon: usize,
}

/// Summarises `diagram` on a grid of `grid + 1` thresholds (grid ≥ 1).
pub fn summarise(diagram: &Diagram, epsilon: f64, grid: usize) -> Summary {
    let grid = grid.max(1);
    let thresholds: Vec<f64> = (0..=grid).map(|k| k as f64 / grid as f64).collect();
    let mut betti = [vec![0u32; grid + 1], vec![0u32; grid + 1]];
    for bar in &diagram.bars {
        let curve = &mut betti[bar.dim as usize];
        for (k, &p) in thresholds.iter().enumerate() {
            if p <= bar.birth && (bar.essential || bar.death < p) {
                curve[k] += 1;
            }
        }
    }
    let dominant_h0 = diagram.dim(0).filter(|b| !b.essential).map(|b| b.length()).reduce(f64::max);
    let mut h1: Vec<f64> = diagram.dim(1).map(|b| b.length()).collect();
    h1.sort_by(|a, b| b.total_cmp(a));
    let h1_mean = (!h1.is_empty()).then(|| h1.iter().sum::<f64>() / h1.len() as f64);
    let h1_median = (!h1.is_empty()).then(|| {
        let n = h1.len();
        if n % 2 == 1 { h1[n / 2] } else { 0.5 * (h1[n / 2 - 1] + h1[n / 2]) }
    });
    let [betti0, betti1] = betti;
    Summary {
        thresholds,
        betti0,
        betti1,
        components: diagram.dim(0).filter(|b| b.essential).count(),
        essential_h1: diagram.dim(1).filter(|b| b.essential).count(),
        dominant_h0,
        h1_mean,
        h1_median,
        h0_above_epsilon: diagram.dim(0).filter(|b| b.length() >= epsilon).count(),
        h1_above_epsilon: h1.iter().filter(|&&l| l >= epsilon).count(),
        h1_lifetimes: h1,
    }
}
