//! The one error type of the analysis crate. Every variant names the value at fault and
//! the limit it breaks, so a one-line message tells the user what to fix.

use std::path::PathBuf;

/// Errors from building a graph, analysing it, or reading and writing tables.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// An edge names a node id outside `0..nodes`.
    #[error("edge {edge} ({i}, {j}): node id {id} out of range 0..{nodes}")]
    NodeOutOfRange {
        /// Row of the edge in the input list.
        edge: usize,
        /// First endpoint as given.
        i: u64,
        /// Second endpoint as given.
        j: u64,
        /// The offending id.
        id: u64,
        /// Number of nodes.
        nodes: usize,
    },
    /// An edge joins a node to itself (the descriptors are defined for simple graphs).
    #[error("edge {edge}: self-loop at node {node}")]
    SelfLoop {
        /// Row of the edge in the input list.
        edge: usize,
        /// The node.
        node: u32,
    },
    /// The same undirected edge is listed twice.
    #[error("edge {edge} ({i}, {j}) repeats edge {first}")]
    DuplicateEdge {
        /// Row of the repeat.
        edge: usize,
        /// Row of the first occurrence.
        first: usize,
        /// Lower endpoint.
        i: u32,
        /// Higher endpoint.
        j: u32,
    },
    /// A weight (or distance) is NaN, infinite or negative.
    #[error("edge {edge} ({i}, {j}): {what} = {value} must be finite and >= 0")]
    BadWeight {
        /// Row of the edge.
        edge: usize,
        /// Lower endpoint.
        i: u32,
        /// Higher endpoint.
        j: u32,
        /// `weight` or `distance`.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// A per-edge or per-node array has the wrong length.
    #[error("{what} has {got} entries, expected {expected}")]
    Length {
        /// Which array.
        what: &'static str,
        /// Its length.
        got: usize,
        /// The length required.
        expected: usize,
    },
    /// A sample value given to a statistic is NaN or infinite.
    #[error("{what}[{index}] = {value} is not finite")]
    NonFiniteSample {
        /// Which sample (`a`, `b`, `x`).
        what: &'static str,
        /// Its position.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// An orientation or net-force value is NaN or infinite.
    #[error("node {node}: {what} = {value} is not finite")]
    BadNodeValue {
        /// The node.
        node: usize,
        /// `theta`, `force_x` or `force_y`.
        what: &'static str,
        /// The offending value.
        value: f64,
    },
    /// The number of nodes does not fit the `u32` ids of the tables.
    #[error("{nodes} nodes exceed the u32 id range")]
    TooManyNodes {
        /// Requested number of nodes.
        nodes: usize,
    },
    /// An analysis setting is out of range.
    #[error("analysis setting `{key}` = {value}: {limit}")]
    Config {
        /// The setting.
        key: &'static str,
        /// Its value, as written.
        value: String,
        /// The limit it breaks.
        limit: &'static str,
    },
    /// An edge of the `edges` table has no row in the `pairs` table, so it has no force.
    #[error("{path}: step {step}, edge ({i}, {j}) has no row in the pairs table (no force magnitude)")]
    MissingPairForce {
        /// The pairs file.
        path: PathBuf,
        /// Step.
        step: u64,
        /// Lower index.
        i: u32,
        /// Higher index.
        j: u32,
    },
    /// A table row references a particle that the `particles` table does not have.
    #[error("{path}: step {step}: particle id {id} not in the particles table ({nodes} particles at that step)")]
    UnknownParticle {
        /// The file with the reference.
        path: PathBuf,
        /// Step.
        step: u64,
        /// The particle id.
        id: u32,
        /// Particles at that step.
        nodes: usize,
    },
    /// The `particles` table of a step does not have ids exactly `0..N`.
    #[error("{path}: step {step}: particle ids are not exactly 0..{nodes} (found id {id})")]
    ParticleIds {
        /// The particles file.
        path: PathBuf,
        /// Step.
        step: u64,
        /// The offending id.
        id: u32,
        /// Particles at that step.
        nodes: usize,
    },
    /// The sparse eigen-solver did not reach its tolerance.
    #[error("{what}: the Lanczos eigen-solver did not converge on a graph of {nodes} nodes within {restarts} restarts")]
    EigenNotConverged {
        /// The quantity being computed.
        what: &'static str,
        /// Graph size.
        nodes: usize,
        /// Restart limit.
        restarts: usize,
    },
    /// The sparse Cholesky factorisation of a shifted Laplacian failed (it is positive
    /// definite in exact arithmetic).
    #[error("{what}: sparse Cholesky factorisation of the shifted {nodes}×{nodes} Laplacian failed")]
    Factorization {
        /// The quantity being computed.
        what: &'static str,
        /// Matrix size.
        nodes: usize,
    },
    /// The dense eigen-decomposition failed.
    #[error("{what}: dense eigen-decomposition of a {nodes}×{nodes} matrix failed")]
    DenseEigen {
        /// The quantity being computed.
        what: &'static str,
        /// Matrix size.
        nodes: usize,
    },
    /// The exact transport solver exceeded its phase limit (it never should: the hop
    /// metric needs at most three phases).
    #[error("Ollivier–Ricci curvature of edge ({i}, {j}): exact transport exceeded {phases} phases")]
    TransportPhases {
        /// Lower endpoint.
        i: u32,
        /// Higher endpoint.
        j: u32,
        /// The phase limit.
        phases: usize,
    },
    /// A figure or report could not be written (or its run directory read).
    #[error("{path}: {message}")]
    Output {
        /// The file or folder.
        path: PathBuf,
        /// What went wrong.
        message: String,
    },
    /// A table read or write failed (the shared crate names the file and column).
    #[error(transparent)]
    Table(#[from] shared::Error),
}

/// Result with the analysis crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
