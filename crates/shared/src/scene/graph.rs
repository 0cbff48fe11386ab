//! `[graph]`: neighbour search for the per-step interaction graphs. The cutoff is
//! `force.cutoff`: the graph's edges are exactly the interacting pairs.

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Which neighbour search to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourMethod {
    /// Pick the faster method. The graph crate measured the cell list faster than the
    /// k-d tree at every size (10³–10⁶), mean degree (0.5–200) and in a clustered system,
    /// so `auto` is the cell list (see the graph crate's docs for the table).
    Auto,
    /// Cell list (cells of width ≥ the cutoff, half stencil).
    Cells,
    /// k-d tree (kiddo) with periodic images; the independent cross-check.
    Kdtree,
    /// O(N²) all pairs (for checks).
    Brute,
}

/// Graph construction settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GraphConfig {
    /// Neighbour search. Default `auto`.
    pub method: NeighbourMethod,
}

impl Default for GraphConfig {
    fn default() -> Self {
        Self { method: NeighbourMethod::Auto }
    }
}

impl GraphConfig {
    /// Nothing to check yet; kept so every section validates the same way.
    pub fn validate(&self) -> Result<()> {
        Ok(())
    }
}
