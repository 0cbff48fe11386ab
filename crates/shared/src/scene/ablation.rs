//! `[ablation]`: the conditions × seeds × λ study of DESIGN §8.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Seeds and sweeps of the ablation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AblationConfig {
    /// Number of training seeds per condition. Default 5.
    pub seeds: usize,
    /// λ_topo values swept for the full model. Default [0, 0.01, 0.05, 0.1, 0.5].
    pub lambdas: Vec<f64>,
    /// Training epochs per ablation run (a smaller budget than `learning.epochs`).
    /// Default 60.
    pub epochs: usize,
}

impl Default for AblationConfig {
    fn default() -> Self {
        Self { seeds: 5, lambdas: vec![0.0, 0.01, 0.05, 0.1, 0.5], epochs: 60 }
    }
}

impl AblationConfig {
    /// Checks seeds and λ values.
    pub fn validate(&self) -> Result<()> {
        if self.seeds == 0 {
            return Err(Error::invalid("ablation.seeds", self.seeds, "must be >= 1"));
        }
        if self.epochs == 0 {
            return Err(Error::invalid("ablation.epochs", self.epochs, "must be >= 1"));
        }
        for (k, l) in self.lambdas.iter().enumerate() {
            if !(l.is_finite() && *l >= 0.0) {
                return Err(Error::invalid(format!("ablation.lambdas[{k}]"), l, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}
