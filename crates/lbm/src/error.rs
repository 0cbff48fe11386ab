//! The one error type of the lbm crate.

/// What the stability guard found at a node.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Instability {
    /// ρ or u is not a number (or infinite).
    NotFinite,
    /// Density ρ ≤ 0 (lattice units, ρ0 = 1).
    NegativeDensity {
        /// The density found.
        rho: f64,
    },
    /// Lattice Mach number |u_lb|·√3 above the configured limit.
    Mach {
        /// The Mach number found.
        mach: f64,
        /// The limit (`fluid.max_mach`).
        limit: f64,
    },
}

impl std::fmt::Display for Instability {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Instability::NotFinite => write!(f, "density or velocity is not finite"),
            Instability::NegativeDensity { rho } => write!(f, "density {rho:.6e} <= 0"),
            Instability::Mach { mach, limit } => write!(f, "lattice Mach {mach:.4} above the limit {limit}"),
        }
    }
}

/// Errors of the lattice-Boltzmann solver.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter is outside its allowed range.
    #[error("lbm: `{key}` = {value}: {limit}")]
    Invalid {
        /// The parameter (scene key where there is one, e.g. `fluid.viscosity`).
        key: String,
        /// The offending value.
        value: String,
        /// The limit it breaks.
        limit: String,
    },
    /// The stability guard stopped the run. The lattice was rolled back to the last good
    /// state (`step − 1`), so nothing non-finite is ever exported.
    #[error("lbm: diverged at lattice step {step}, node (ix={ix}, iy={iy}): {kind}; kept the state of step {}", step.saturating_sub(1))]
    Unstable {
        /// The lattice step whose state failed the check.
        step: u64,
        /// Node column.
        ix: usize,
        /// Node row.
        iy: usize,
        /// What was found.
        kind: Instability,
    },
    /// A point given to the coupling API is not finite.
    #[error("lbm: point ({x}, {y}) is not finite")]
    NonFinitePoint {
        /// x (scene units).
        x: f64,
        /// y (scene units).
        y: f64,
    },
    /// A snapshot does not fit the lattice it is restored into.
    #[error("lbm: snapshot of {found} does not fit a lattice of {expected}")]
    SnapshotMismatch {
        /// The lattice (size, precision).
        expected: String,
        /// The snapshot.
        found: String,
    },
    /// Reading the scene or writing a table failed.
    #[error(transparent)]
    Shared(#[from] shared::Error),
    /// Writing a CSV file or a chart failed.
    #[error("lbm: {path}: {message}")]
    Output {
        /// The file.
        path: std::path::PathBuf,
        /// What went wrong.
        message: String,
    },
}

impl Error {
    pub(crate) fn invalid(key: impl Into<String>, value: impl ToString, limit: impl Into<String>) -> Self {
        Error::Invalid { key: key.into(), value: value.to_string(), limit: limit.into() }
    }
}

/// Result with the lbm [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
