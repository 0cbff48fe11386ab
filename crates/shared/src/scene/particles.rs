//! `[particles]`: the swimmers themselves.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Number, size and self-propulsion of the particles.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ParticlesConfig {
    /// Number of particles N. Default 100 (the study's snapshot size).
    pub count: usize,
    /// Self-propulsion speed v0 (length / time). Default 1.
    pub v0: f64,
    /// Translational friction γ_t (force · time / length). Default 1, so a force F moves a
    /// particle at F/γ_t.
    pub friction: f64,
    /// Minimum centre distance allowed in the random initial placement, in units of the
    /// steric diameter. Default 1.13, just beyond the WCA range 2^(1/6) ≈ 1.1225: the
    /// initial state has no steric force at all, so the first steps are as well resolved
    /// as the rest (at 0.9 diameters the core pushes with 277 ε/a, which moves a particle
    /// by half a diameter in one default step and trips `time.max_displacement`).
    pub init_min_distance: f64,
}

impl Default for ParticlesConfig {
    fn default() -> Self {
        Self { count: 100, v0: 1.0, friction: 1.0, init_min_distance: 1.13 }
    }
}

impl ParticlesConfig {
    /// Checks counts and positivity.
    pub fn validate(&self) -> Result<()> {
        if self.count == 0 || self.count > u32::MAX as usize {
            return Err(Error::invalid("particles.count", self.count, "must be in 1..=4294967295"));
        }
        if !(self.v0.is_finite() && self.v0 >= 0.0) {
            return Err(Error::invalid("particles.v0", self.v0, "must be finite and >= 0"));
        }
        if !(self.friction.is_finite() && self.friction > 0.0) {
            return Err(Error::invalid("particles.friction", self.friction, "must be finite and > 0"));
        }
        if !(self.init_min_distance.is_finite() && (0.0..=2.0).contains(&self.init_min_distance)) {
            return Err(Error::invalid(
                "particles.init_min_distance",
                self.init_min_distance,
                "must be in [0, 2] steric diameters",
            ));
        }
        Ok(())
    }
}
