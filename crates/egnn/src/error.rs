//! The one error type of the egnn crate.

use std::path::PathBuf;

/// Errors from loading data, training, checkpoints and writing predictions.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a table, or the scene, failed.
    #[error(transparent)]
    Shared(#[from] shared::Error),
    /// A checkpoint file could not be read or written.
    #[error("{path}: {message}")]
    Checkpoint {
        /// The file involved.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// The input tables are inconsistent (naming the table, step and row problem).
    #[error("table `{table}`, step {step}: {message}")]
    BadInput {
        /// The table involved.
        table: &'static str,
        /// The recorded step.
        step: u64,
        /// What is wrong.
        message: String,
    },
    /// There are too few snapshots (or seeds) for a train/validation/test split.
    #[error("split: {available} snapshot(s) available, need {needed} (learning.split_by = {split_by})")]
    Split {
        /// The split rule.
        split_by: &'static str,
        /// What the data offer.
        available: usize,
        /// The minimum.
        needed: usize,
    },
    /// The split rule cannot be applied to this run directory.
    #[error("learning.split_by = `{split_by}`: {message}")]
    Unsupported {
        /// The split rule.
        split_by: &'static str,
        /// Why.
        message: String,
    },
    /// A configuration value is out of range.
    #[error("config `{key}` = {value}: {limit}")]
    Config {
        /// The key.
        key: &'static str,
        /// The offending value.
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// The training loss became NaN or infinite.
    #[error("training diverged at epoch {epoch}, step {step}: loss = {loss}")]
    Diverged {
        /// Epoch (0-based).
        epoch: usize,
        /// Optimizer step since the start.
        step: usize,
        /// The non-finite loss.
        loss: f64,
    },
}

impl Error {
    /// A [`Error::Checkpoint`] for `path` (the pinn crate's checkpoints use it too).
    pub fn checkpoint(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        Self::Checkpoint { path: path.into(), message: message.to_string() }
    }

    /// A [`Error::Config`] for `key` (the pinn crate's configuration uses it too).
    pub fn config(key: &'static str, value: impl std::fmt::Display, limit: impl Into<String>) -> Self {
        Self::Config { key, value: value.to_string(), limit: limit.into() }
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
