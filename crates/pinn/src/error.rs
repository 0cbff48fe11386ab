//! The one error type of the pinn crate.

use std::path::PathBuf;

/// Errors from loading data, training, checkpoints and writing predictions.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading or writing a table, or the scene, failed.
    #[error(transparent)]
    Shared(#[from] shared::Error),
    /// The EGNN crate failed (data loading, the split), or a checkpoint file or a
    /// configuration value (its [`egnn::Error::Checkpoint`] and [`egnn::Error::Config`],
    /// which this crate's training shares).
    #[error(transparent)]
    Egnn(#[from] egnn::Error),
    /// Persistence of a predicted network failed.
    #[error("topological loss: {0}")]
    Topology(#[from] topology::Error),
    /// A descriptor of a predicted network failed.
    #[error("topology-aware metrics: {0}")]
    Analysis(#[from] analysis::Error),
    /// The inputs lack something the configuration needs.
    #[error("{0}")]
    MissingInput(String),
    /// A trained model cannot serve a run (another cutoff, stress without a fluid, ...).
    #[error("{0}")]
    Transfer(String),
    /// The training loss (or one of its terms) became NaN or infinite.
    #[error("training diverged at epoch {epoch}, step {step}: {term} = {value}; {}", kept_message(*best_epoch, kept))]
    Diverged {
        /// Epoch (0-based).
        epoch: usize,
        /// Optimizer step since the start.
        step: usize,
        /// Which quantity was not finite (`loss`, `data`, `physics`, `topology`, `grad_norm`,
        /// `validation`).
        term: &'static str,
        /// The non-finite value.
        value: f64,
        /// Epoch of the last good (best validation) weights.
        best_epoch: usize,
        /// Checkpoint directory holding them, if one was written.
        kept: Option<PathBuf>,
    },
}

fn kept_message(best_epoch: usize, kept: &Option<PathBuf>) -> String {
    match kept {
        Some(dir) => format!("the best checkpoint so far (epoch {best_epoch}) is kept in {}", dir.display()),
        None => {
            "no checkpoint had been written yet (lower learning.learning_rate or enable learning.grad_clip)".to_string()
        }
    }
}

impl Error {
    pub(crate) fn checkpoint(path: impl Into<PathBuf>, message: impl std::fmt::Display) -> Self {
        egnn::Error::checkpoint(path, message).into()
    }

    pub(crate) fn config(key: &'static str, value: impl std::fmt::Display, limit: impl Into<String>) -> Self {
        egnn::Error::config(key, value, limit).into()
    }
}

/// Result alias of this crate.
pub type Result<T> = std::result::Result<T, Error>;
