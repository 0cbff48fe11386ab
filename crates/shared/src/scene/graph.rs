//! `[graph]`: neighbour search for the per-step interaction graphs. The cutoff is
//! `force.cutoff`: the graph's edges are exactly the interacting pairs.

use serde::{Deserialize, Serialize};

use crate::error::Result;

/// Which neighbour search to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum NeighbourMethod {
    /// Pick the faster method for the scene's size and density (see the graph crate).
    Auto,
    /// Cell list.
    Cells,
    /// k-d tree with periodic images.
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
