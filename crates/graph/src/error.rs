//! The one error type of the graph crate.

use std::path::PathBuf;

/// Errors from the geometry, the neighbour search and the graph stage.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The box side is not a finite positive number.
    #[error("box side {side}: must be finite and > 0")]
    BadSide {
        /// The offending side.
        side: f64,
    },
    /// The cutoff is not a finite positive number.
    #[error("cutoff {cutoff}: must be finite and > 0")]
    BadCutoff {
        /// The offending cutoff.
        cutoff: f64,
    },
    /// The cutoff reaches half the box side, where the minimum image is ambiguous (a pair
    /// could interact through two images at once).
    #[error("cutoff {cutoff} >= half the box side {half}: the minimum image is ambiguous")]
    CutoffTooLarge {
        /// The offending cutoff.
        cutoff: f64,
        /// Half the box side, the exclusive limit.
        half: f64,
    },
    /// A position is NaN or infinite.
    #[error("position {axis} of particle {index} is {value}, which is not finite")]
    NonFinitePosition {
        /// Index of the particle in the input slice.
        index: usize,
        /// `'x'` or `'y'`.
        axis: char,
        /// The offending value.
        value: f64,
    },
    /// The x and y slices differ in length.
    #[error("x has {x} values but y has {y}")]
    LengthMismatch {
        /// Length of the x slice.
        x: usize,
        /// Length of the y slice.
        y: usize,
    },
    /// More particles than a `u32` index can name.
    #[error("{count} particles exceed the limit of {limit} (indices are u32)")]
    TooManyParticles {
        /// Number of particles given.
        count: usize,
        /// The largest allowed count.
        limit: usize,
    },
    /// The k-d tree library refused to build its tree.
    #[error("k-d tree construction failed: {message}")]
    KdTree {
        /// The library's message.
        message: String,
    },
    /// A table is empty where rows are required.
    #[error("{path}: table `{table}` has no rows")]
    EmptyTable {
        /// The file read.
        path: PathBuf,
        /// The table kind.
        table: &'static str,
    },
    /// A particle id appears twice in one step.
    #[error("{path}: particle id {id} appears twice at step {step}")]
    DuplicateId {
        /// The file read.
        path: PathBuf,
        /// The step.
        step: u64,
        /// The repeated id.
        id: u32,
    },
    /// Reading or writing a table, or loading the scene, failed.
    #[error(transparent)]
    Shared(#[from] shared::Error),
}

/// Result with the graph crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
