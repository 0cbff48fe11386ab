//! The parameters of a lattice ([`LatticeConfig`]) and the streaming scheme ([`Streaming`]).

use crate::collision::Operator;
use crate::error::{Error, Result};

/// Parameters of a lattice, in lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeConfig {
    /// Nodes per side N (the box is N × N, periodic). At least 4.
    pub n: usize,
    /// Relaxation time τ > ½; ν = (τ − ½)/3.
    pub tau: f64,
    /// Collision operator.
    pub operator: Operator,
    /// Largest lattice Mach |u|·√3 the guard accepts, in (0, 1).
    pub max_mach: f64,
    /// Streaming scheme: in place (AA pattern, the default) or two lattices.
    pub streaming: Streaming,
}

/// How a step streams (see the `lattice` module docs). Both give bit-identical
/// populations, forces and guard verdicts; they differ in memory traffic and in what they
/// keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Streaming {
    /// One lattice, AA pattern: 18 values of memory traffic per node update. The
    /// pre-collision populations of the current time are not kept, so
    /// [`Lattice::stress_neq`](super::Lattice::stress_neq) returns `None`.
    #[default]
    InPlace,
    /// Pull scheme over two lattices (plus a third for the rollback): 27 values per node
    /// update with write-allocate. Kept as the reference of the in-place kernel and for
    /// [`Lattice::stress_neq`](super::Lattice::stress_neq).
    TwoLattice,
}

impl LatticeConfig {
    /// A BGK lattice of `n` nodes at relaxation time `tau`, Mach limit 0.3.
    pub fn new(n: usize, tau: f64) -> Self {
        Self { n, tau, operator: Operator::Bgk, max_mach: 0.3, streaming: Streaming::InPlace }
    }

    /// The same lattice with another streaming scheme.
    pub fn with_streaming(mut self, streaming: Streaming) -> Self {
        self.streaming = streaming;
        self
    }

    /// The same lattice with another operator.
    pub fn with_operator(mut self, operator: Operator) -> Self {
        self.operator = operator;
        self
    }

    /// Kinematic viscosity ν = (τ − ½)/3.
    pub fn viscosity(&self) -> f64 {
        (self.tau - 0.5) / 3.0
    }

    /// Checks ranges: N in 4..=65536, τ > ½ finite, Mach limit in (0, 1), Λ > 0.
    pub fn validate(&self) -> Result<()> {
        if !(4..=1 << 16).contains(&self.n) {
            return Err(Error::invalid("fluid.nodes", self.n, "must be in 4..=65536"));
        }
        if !(self.tau.is_finite() && self.tau > 0.5) {
            return Err(Error::invalid("tau", self.tau, "must be finite and > 1/2 (zero or negative viscosity)"));
        }
        if !(self.max_mach.is_finite() && self.max_mach > 0.0 && self.max_mach < 1.0) {
            return Err(Error::invalid("fluid.max_mach", self.max_mach, "must be in (0, 1)"));
        }
        if let Operator::Trt { magic } = self.operator
            && !(magic.is_finite() && magic > 0.0)
        {
            return Err(Error::invalid("fluid.magic", magic, "must be finite and > 0"));
        }
        Ok(())
    }
}
