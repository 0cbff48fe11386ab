//! The one error type of the topology crate. Every variant names the edge, node, value or
//! column involved and the limit it breaks, so a one-line message says what to fix.

use std::path::PathBuf;

/// Errors from validating graphs, computing persistence and the loss, and reading or
/// writing edge lists and tables.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The graph has no vertices: persistence and the loss are undefined.
    #[error("the graph has no nodes (node count 0)")]
    NoNodes,
    /// The edge columns have different lengths.
    #[error("edge columns differ in length: i has {i}, j has {j}, w has {w}")]
    LengthMismatch {
        /// Length of `i`.
        i: usize,
        /// Length of `j`.
        j: usize,
        /// Length of `w`.
        w: usize,
    },
    /// More edges or nodes than the 32-bit indices of the reduction can address.
    #[error("{what} = {value} exceeds the limit {limit}")]
    TooLarge {
        /// What is counted.
        what: &'static str,
        /// The count.
        value: usize,
        /// The largest allowed.
        limit: usize,
    },
    /// An edge names a node outside `0..nodes`.
    #[error("edge {edge}: node {node} is outside 0..{nodes}")]
    NodeOutOfRange {
        /// Edge id (row in the edge list).
        edge: usize,
        /// The offending node id.
        node: u64,
        /// The node count.
        nodes: usize,
    },
    /// An edge joins a node to itself.
    #[error("edge {edge}: self-loop at node {node}")]
    SelfLoop {
        /// Edge id.
        edge: usize,
        /// The node.
        node: u32,
    },
    /// The same unordered pair appears twice.
    #[error("edge {edge}: duplicate of edge {first} (nodes {i}, {j})")]
    DuplicateEdge {
        /// The later edge id.
        edge: usize,
        /// The earlier edge id with the same end points.
        first: usize,
        /// Lower end.
        i: u32,
        /// Higher end.
        j: u32,
    },
    /// A weight is NaN, infinite, negative, or (for a filtration) above 1.
    #[error("edge {edge}: weight {value} {limit}")]
    BadWeight {
        /// Edge id.
        edge: usize,
        /// The weight.
        value: f64,
        /// The limit it breaks.
        limit: &'static str,
    },
    /// A configuration value is out of range.
    #[error("`{key}` = {value}: {limit}")]
    Config {
        /// The option or scene key.
        key: String,
        /// The value given.
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// An error in one graph of a batch, by its position in the batch.
    #[error("graph {index} of the batch: {error}")]
    InBatch {
        /// Position in the batch.
        index: usize,
        /// The error (not a `source`: its message is already part of this one).
        error: Box<Error>,
    },
    /// An error in the graph of one step.
    #[error("step {step}: {error}")]
    AtStep {
        /// The step (or the graph's index in the batch).
        step: u64,
        /// The error (not a `source`: its message is already part of this one).
        error: Box<Error>,
    },
    /// An edge-list file lacks a column or holds values of the wrong kind.
    #[error("{path}: column `{column}`: {problem}")]
    Input {
        /// The file read.
        path: PathBuf,
        /// The column.
        column: String,
        /// What is wrong.
        problem: String,
    },
    /// Reading or writing a table through the shared crate failed.
    #[error(transparent)]
    Table(#[from] shared::Error),
}

impl Error {
    /// Wraps `self` with the step it happened at.
    pub fn at_step(self, step: u64) -> Self {
        match self {
            e @ Error::AtStep { .. } => e,
            e => Error::AtStep { step, error: Box::new(e) },
        }
    }
}

/// Result with this crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
