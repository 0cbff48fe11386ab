//! `[noise]`: thermal noise of the dynamics and measurement noise of the labels.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Diffusion constants and label noise.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NoiseConfig {
    /// Translational diffusion constant D_t (length² / time). Default 0.01.
    pub translational: f64,
    /// Rotational diffusion constant D_r (1 / time). Default 0.1 (persistence time 10).
    pub rotational: f64,
    /// Standard deviation of Gaussian noise added to the recorded force labels (force),
    /// modelling measured data; 0 records exact labels. Default 0.
    pub observation_noise: f64,
}

impl Default for NoiseConfig {
    fn default() -> Self {
        Self { translational: 0.01, rotational: 0.1, observation_noise: 0.0 }
    }
}

impl NoiseConfig {
    /// Checks that every value is finite and >= 0.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("noise.translational", self.translational),
            ("noise.rotational", self.rotational),
            ("noise.observation_noise", self.observation_noise),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(key, v, "must be finite and >= 0"));
            }
        }
        Ok(())
    }
}
