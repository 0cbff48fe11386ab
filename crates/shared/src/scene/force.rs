//! `[force]`: the pair-force law of model.md §3.
//!
//! ```text
//! f_ij = [ f_wca(r) + A (a/r) s(r) (1 + β (c_i² + c_j² − 1) + χ e_i·e_j) ] n
//! f_wca(r) = 24ε/r [2(a/r)^12 − (a/r)^6]  for r < 2^(1/6) a, else 0
//! s(r) = (1 − (r/r_c)²)²
//! ```

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Parameters of the pair-force law. The force cutoff is also the graph cutoff, so the
/// interaction graph's edges are exactly the interacting pairs.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ForceConfig {
    /// Steric diameter a (length). Default 0.5: area fraction near 0.2 at density 1.
    pub diameter: f64,
    /// WCA energy ε (force · length). Default 1.
    pub epsilon: f64,
    /// Amplitude A of the orientation-dependent term (force). Default 1; A ≠ 0 makes
    /// every pair within the cutoff interact, as the study's edge definition requires.
    pub amplitude: f64,
    /// β: weight of the nematic term c_i² + c_j² − 1 (dimensionless). Default 0.5.
    pub beta: f64,
    /// χ: weight of the polar alignment term e_i·e_j (dimensionless). Default 0.3.
    pub chi: f64,
    /// Cutoff r_c of the force and of the graph (length). Default 3, as in the study.
    pub cutoff: f64,
}

impl Default for ForceConfig {
    fn default() -> Self {
        Self { diameter: 0.5, epsilon: 1.0, amplitude: 1.0, beta: 0.5, chi: 0.3, cutoff: 3.0 }
    }
}

impl ForceConfig {
    /// Checks positivity and that the cutoff lies beyond the WCA core.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [("force.diameter", self.diameter), ("force.cutoff", self.cutoff)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(key, v, "must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("force.epsilon", self.epsilon),
            ("force.amplitude", self.amplitude),
            ("force.beta", self.beta),
            ("force.chi", self.chi),
        ] {
            if !v.is_finite() {
                return Err(Error::invalid(key, v, "must be finite"));
            }
        }
        if self.epsilon < 0.0 {
            return Err(Error::invalid("force.epsilon", self.epsilon, "must be >= 0"));
        }
        let core = 2f64.powf(1.0 / 6.0) * self.diameter;
        if self.cutoff <= core {
            return Err(Error::invalid(
                "force.cutoff",
                self.cutoff,
                format!("must exceed the WCA core 2^(1/6)·diameter = {core:.6}"),
            ));
        }
        Ok(())
    }
}
