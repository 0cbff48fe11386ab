//! `[topology]`: persistent homology of the force networks.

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
}

impl Default for TopologyConfig {
    fn default() -> Self {
        Self { epsilon: 1e-4, analyse: true, keep_zero_length: false, loss: LossForm::Match }
    }
}

impl TopologyConfig {
    /// Checks `0 <= epsilon < 1`.
    pub fn validate(&self) -> Result<()> {
        if !(self.epsilon.is_finite() && (0.0..1.0).contains(&self.epsilon)) {
            return Err(Error::invalid("topology.epsilon", self.epsilon, "must be in [0, 1)"));
        }
        Ok(())
    }
}
