//! `[topology]`: persistent homology of the force networks, and the shortest-path
//! budget of the network analysis.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The form of the topological loss in training (model.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum LossForm {
    /// The study's formula: β* = (1, 0), per-snapshot min-max normalisation, summed over
    /// bars. The ground truth is far from its minimum; kept for the record.
    Paper,
    /// Per-bar means per dimension, weights divided by a fixed training-split scale (no
    /// gradient through it), β* estimated from the training-split truth.
    Prior,
    /// The squared 2-Wasserstein distance between each snapshot's predicted diagram and
    /// its true one: zero, with zero gradient, at the truth.
    Match,
}

impl LossForm {
    /// Every form, in report order.
    pub const ALL: [LossForm; 3] = [LossForm::Paper, LossForm::Prior, LossForm::Match];

    /// The name used in scenes and reports.
    pub fn name(self) -> &'static str {
        match self {
            LossForm::Paper => "paper",
            LossForm::Prior => "prior",
            LossForm::Match => "match",
        }
    }
}

impl std::fmt::Display for LossForm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Persistence settings shared by the loss and the analysis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TopologyConfig {
    /// Bars shorter than ε count as zero length. Default 1e-4.
    pub epsilon: f64,
    /// Compute persistence diagrams of the predicted networks for the analysis and the
    /// report. Default true.
    pub analyse: bool,
    /// Keep zero-length bars in the `persistence` table. Default false.
    pub keep_zero_length: bool,
    /// Form of the topological loss in training ([`LossForm`]). Default `match`.
    pub loss: LossForm,
    /// Most breadth-first-search sources of the analysis stage's shortest-path outputs
    /// (mean shortest path, closeness, betweenness), which cost one BFS per source. A
    /// network of N ≤ `path_sources` nodes uses every node (exact); a larger one
    /// `path_sources` nodes drawn uniformly without replacement with the scene's seed,
    /// and those three outputs are estimates (Brandes & Pich 2007; see the `analysis`
    /// crate's `paths` module). At least 2. Default 2000.
    pub path_sources: usize,
}

impl Default for TopologyConfig {
    fn default() -> Self {
        Self {
            epsilon: 1e-4,
            analyse: true,
            keep_zero_length: false,
            loss: LossForm::Match,
            path_sources: Self::DEFAULT_PATH_SOURCES,
        }
    }
}

impl TopologyConfig {
    /// Default of [`TopologyConfig::path_sources`].
    pub const DEFAULT_PATH_SOURCES: usize = 2000;

    /// Checks `0 <= epsilon < 1` and `path_sources >= 2`.
    pub fn validate(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && (0.0..1.0).contains(&self.epsilon)) {
            return Err(Error::invalid("topology.epsilon", self.epsilon, "must be in [0, 1)"));
        }
        if self.path_sources < 2 {
            return Err(Error::invalid(
                "topology.path_sources",
                self.path_sources,
                "must be >= 2 (one source leaves its own betweenness undefined)",
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn path_sources_defaults_to_2000_and_needs_two() {
        let t = TopologyConfig::default();
        assert_eq!(t.path_sources, TopologyConfig::DEFAULT_PATH_SOURCES);
        assert_eq!(t.path_sources, 2000);
        assert!(TopologyConfig { path_sources: 2, ..t.clone() }.validate().is_ok());
        let err = TopologyConfig { path_sources: 1, ..t }.validate().unwrap_err();
        assert!(err.to_string().contains("topology.path_sources"), "{err}");
        let err = crate::Scene::from_toml_str("[topology]\npath_sources = 0\n", "scene.toml").unwrap_err();
        assert!(err.to_string().contains("path_sources"), "{err}");
    }
}
