//! `[record]`: which steps the simulator writes to its tables.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// Recording schedule: steps `start, start + every, ...` up to `time.steps`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RecordConfig {
    /// First recorded step (lets the initial placement relax first). Default 1000.
    pub start: u64,
    /// Steps between recordings. Default 50.
    pub every: u64,
    /// Write the `fields` table (the whole lattice at every recorded step). Default true.
    pub fields: bool,
}

impl Default for RecordConfig {
    fn default() -> Self {
        Self { start: 1000, every: 50, fields: true }
    }
}

impl RecordConfig {
    /// Checks `every >= 1`.
    pub fn validate(&self) -> Result<()> {
        if self.every == 0 {
            return Err(Error::invalid("record.every", self.every, "must be >= 1"));
        }
        Ok(())
    }

    /// The recorded steps of a run of `steps` steps (step numbers count completed steps,
    /// 0 being the initial state).
    pub fn recorded_steps(&self, steps: u64) -> impl Iterator<Item = u64> + use<> {
        let every = self.every.max(1);
        (self.start..=steps).step_by(every as usize)
    }
}
