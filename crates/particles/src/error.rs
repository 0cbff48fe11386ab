//! The one error type of the particles crate. Every variant names what went wrong and
//! the value or limit involved, so it prints as one useful line.

use std::path::PathBuf;

/// Errors from building, stepping, checkpointing and recording a simulation.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The time step is too large for the steric core: a particle would move farther in
    /// one step than `time.max_displacement` allows (an overlap producing a huge force),
    /// or a force became non-finite. The simulation keeps the last good state.
    #[error(
        "time.dt = {dt} is too large for the steric core: at step {step} particle {particle} would move \
         {displacement:.3e} by forces alone (limit {limit:.3e} = time.max_displacement · force.diameter); \
         try time.dt = {suggested_dt:.1e} (with fluid.substeps raised to keep the lattice step)"
    )]
    TimeStepTooLarge {
        /// The step whose forces are too large (state before it is kept).
        step: u64,
        /// The particle with the largest force displacement.
        particle: usize,
        /// Its displacement |F| dt / γ_t (length; `inf`/`NaN` for a non-finite force).
        displacement: f64,
        /// The allowed displacement (length).
        limit: f64,
        /// The scene's dt.
        dt: f64,
        /// A time step that keeps the steric core resolved.
        suggested_dt: f64,
    },
    /// The scene's time step exceeds the explicit-Euler stability bound of the steric
    /// core before the run even starts.
    #[error(
        "time.dt = {dt} exceeds the steric core's stability bound {stable_dt:.3e} (core stiffness \
         {stiffness:.3e} at r = {r_star:.4}); try time.dt = {suggested_dt:.1e} (with fluid.substeps \
         raised to keep the lattice step)"
    )]
    StericBound {
        /// The scene's dt.
        dt: f64,
        /// 2 γ_t / k*.
        stable_dt: f64,
        /// k* = −f_wca'(r*).
        stiffness: f64,
        /// Working point r* of the core.
        r_star: f64,
        /// γ_t / (2 k*).
        suggested_dt: f64,
    },
    /// A pair-force model (see [`crate::model`]) failed or returned the wrong number of forces.
    #[error("pair-force model `{model}` at step {step}: {message}")]
    Model {
        /// The model's name.
        model: String,
        /// The step being evaluated.
        step: u64,
        /// What went wrong.
        message: String,
    },
    /// N particles cannot be placed `min_distance` apart in the box.
    #[error(
        "cannot place particles.count = {count} particles {min_distance} apart in a box of side {side} \
         (lower particles.init_min_distance or particles.count, or enlarge box.side)"
    )]
    Placement {
        /// Particle count.
        count: usize,
        /// Box side.
        side: f64,
        /// Required distance (length).
        min_distance: f64,
    },
    /// A checkpoint could not be read or does not belong to this scene.
    #[error("checkpoint {path}: {message}")]
    Checkpoint {
        /// The checkpoint file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The thread pool could not be built.
    #[error("thread pool: {0}")]
    ThreadPool(String),
    /// The scene or a table operation failed.
    #[error(transparent)]
    Shared(#[from] shared::Error),
    /// Geometry or neighbour search failed.
    #[error(transparent)]
    Graph(#[from] graph::Error),
    /// The lattice-Boltzmann solver failed (e.g. diverged).
    #[error(transparent)]
    Lbm(#[from] lbm::Error),
}

impl Error {
    pub(crate) fn checkpoint(path: impl Into<PathBuf>, message: impl Into<String>) -> Self {
        Error::Checkpoint { path: path.into(), message: message.into() }
    }
}

/// Result with the particles crate's [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
