//! `[box]`: the periodic simulation box.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The periodic square box `[0, side) × [0, side)` (particle length units).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BoxConfig {
    /// Side length L of the periodic square box. Default 10: with 100 particles this is
    /// the study's number density of 1 per unit area.
    pub side: f64,
}

impl Default for BoxConfig {
    fn default() -> Self {
        Self { side: 10.0 }
    }
}

impl BoxConfig {
    /// Checks `side > 0` and finite.
    pub fn validate(&self) -> Result<()> {
        if !(self.side.is_finite() && self.side > 0.0) {
            return Err(Error::invalid("box.side", self.side, "must be finite and > 0"));
        }
        Ok(())
    }
}
