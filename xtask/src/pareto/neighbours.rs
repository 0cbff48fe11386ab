//! `neighbour_methods.csv`: the median time of one rebuild of each exact neighbour search
//! (cell list, k-d tree, all pairs) on the scene's initial state, to check that `auto`
//! (the cell list) is the cheapest at the scene's size and density.

use std::time::Instant;

use anyhow::{Result, bail};
use serde::Serialize;
use shared::Scene;

/// One neighbour-search method timed on the scene's own initial state.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchRow {
    /// `cells`, `kdtree` or `brute`.
    pub method: String,
    /// Median wall time of one rebuild (seconds) over the repeats.
    pub seconds: f64,
    /// Pairs found (equal for every method: they are exact).
    pub pairs: usize,
}

/// Times each exact neighbour-search method on the scene's initial positions (`repeats`
/// rebuilds each, median), to check which is cheapest at the scene's size and density.
pub fn time_neighbour_methods(scene: &Scene, repeats: usize) -> Result<Vec<SearchRow>> {
    use graph::{Method, NeighbourSearch, Periodic};
    let space = Periodic::new(scene.domain.side)?;
    let min_distance = scene.particles.init_min_distance * scene.force.diameter;
    let state = particles::ParticleState::random(scene.particles.count, &space, min_distance, scene.seed)?;
    let mut rows = Vec::new();
    for (name, method) in [("cells", Method::Cells), ("kdtree", Method::Kdtree), ("brute", Method::Brute)] {
        let mut search = NeighbourSearch::new(space, scene.force.cutoff, state.len(), method)?;
        let mut times = Vec::with_capacity(repeats);
        let mut pairs = 0;
        for _ in 0..repeats.max(1) {
            let t = Instant::now();
            pairs = search.rebuild(&state.x, &state.y)?.len();
            times.push(t.elapsed().as_secs_f64());
        }
        times.sort_by(f64::total_cmp);
        rows.push(SearchRow { method: name.into(), seconds: times[times.len() / 2], pairs });
    }
    if rows.iter().any(|r| r.pairs != rows[0].pairs) {
        bail!("neighbour methods disagree on the pair count: {rows:?}");
    }
    Ok(rows)
}
