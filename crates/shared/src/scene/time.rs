//! `[time]`: time stepping of the particle dynamics.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Time step and run length.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TimeConfig {
    /// Particle time step dt (time). Default 1e-3: the WCA core of the default law
    /// (ε = 1, a = 0.5) moves a particle by well under a percent of a per step.
    pub dt: f64,
    /// Number of particle steps to run. Default 4000.
    pub steps: u64,
    /// Largest displacement by forces in one step, in steric diameters (`force.diameter`),
    /// before the simulator stops with "time step too large for the steric core" instead
    /// of writing exploded coordinates. Default 0.1: a regular run of the default scene
    /// moves a particle by about v0·dt = 0.002 diameters per step, while an overlap deep
    /// in the WCA core (r < 0.9 a) pushes by more than half a diameter.
    pub max_displacement: f64,
}

impl Default for TimeConfig {
    fn default() -> Self {
        Self { dt: 1e-3, steps: 4000, max_displacement: 0.1 }
    }
}

impl TimeConfig {
    /// Checks `dt > 0`, `steps >= 1` and `max_displacement` in (0, 1].
    pub fn validate(&self) -> Result<()> {
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(Error::invalid("time.dt", self.dt, "must be finite and > 0"));
        }
        if self.steps == 0 {
            return Err(Error::invalid("time.steps", self.steps, "must be >= 1"));
        }
        if !(self.max_displacement.is_finite() && self.max_displacement > 0.0 && self.max_displacement <= 1.0) {
            return Err(Error::invalid(
                "time.max_displacement",
                self.max_displacement,
                "must be in (0, 1] steric diameters",
            ));
        }
        Ok(())
    }
}
