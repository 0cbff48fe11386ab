//! `[topology]`: persistent homology of the force networks.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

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
}

impl Default for TopologyConfig {
    fn default() -> Self {
        Self { epsilon: 1e-4, analyse: true, keep_zero_length: false }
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
