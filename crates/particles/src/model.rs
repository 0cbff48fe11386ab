//! Pluggable pair-force models: run the simulator with a trained network in place of the
//! ground-truth law (the study's set-up: the interaction network inside the dynamics).
//!
//! A [`PairForceModel`] is called **once per step with every neighbour pair of that
//! step**, so a network evaluates one batch per step, not one call per pair. It receives a
//! [`StepInput`] (positions, angles, orientations, the pairs i < j with their minimum-image
//! r_ij = r_i − r_j, the box side, and the fluid samples at each particle) and fills a
//! [`ModelOutput`]: f_ij per pair (the force on i; on j the simulator applies −f_ij, so
//! Newton's third law holds by construction), and optionally a per-particle force.
//!
//! What the per-particle force means is the model's [`PairForceModel::particle_force`]:
//!
//! | [`ParticleForce`] | F_i used by the dynamics | recorded `f_prop` | recorded `f_hyd` |
//! |---|---|---|---|
//! | `Analytic` (default) | Σ_j f_ij + γ_t v0 e_i + κ σ(r_i)·e_i | γ_t v0 e_i | κ σ·e_i |
//! | `AddToAnalytic` | Σ_j f_ij + γ_t v0 e_i + κ σ·e_i + g_i | γ_t v0 e_i + g_i | κ σ·e_i |
//! | `ReplaceAnalytic` | Σ_j f_ij + g_i | g_i | 0 |
//!
//! with g_i = `particle_f[i]`. A learned propulsion head plus a stress-aware correction
//! (EGNN + refinement) is `ReplaceAnalytic`; a pair network alone is `Analytic`.
//!
//! Everything after the forces is the ground-truth integrator: the same noise (counter-based,
//! keyed by the scene's seed, so a learned rollout and a ground-truth rollout from the same
//! scene see the same ξ, η), the same fluid coupling, and the same steric guard: a model
//! whose forces would move a particle farther than `time.max_displacement` diameters in one
//! step, or that returns a non-finite force, stops the run with
//! [`crate::Error::TimeStepTooLarge`] before anything moves.
//!
//! ## Implementing it with a network (e.g. burn)
//!
//! ```text
//! impl PairForceModel for Egnn {
//!     fn name(&self) -> String { "egnn width 64".into() }
//!     fn particle_force(&self) -> ParticleForce { ParticleForce::ReplaceAnalytic }
//!     fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
//!         // one tensor per column, length input.pairs.len(): i, j, dx, dy (and e_i, e_j
//!         // gathered from input.ex / input.ey); one forward pass; then
//!         for (k, f) in out.pair_f.iter_mut().enumerate() { *f = [fx[k], fy[k]]; }
//!         // and, for ReplaceAnalytic, out.particle_f[0][i], out.particle_f[1][i].
//!         Ok(())
//!     }
//! }
//! ```
//!
//! `out.pair_f` arrives with length `input.pairs.len()` and `out.particle_f` with length N
//! (both zero-filled); the model writes values, it must not resize them (a length change is
//! an error naming the model). The method takes `&mut self` so a model may keep buffers or
//! a device between steps; no `Send`/`Sync` bound is imposed because the simulator calls it
//! on its own thread (a burn module need not be `Sync`). Errors are boxed and reported as
//! [`crate::Error::Model`] with the model's name and the step.
//!
//! [`GroundTruth`] implements the trait with the kernel of [`crate::kernel`]; running it
//! through [`crate::run::simulate_with_model`] gives the same tables, bit for bit, as
//! [`crate::run::simulate`] (a test), which pins down the calling convention.

use graph::Pair;

use crate::kernel::{PairParams, pair_force};

/// The error a model returns.
pub type ModelError = Box<dyn std::error::Error + Send + Sync>;

/// What a model's per-particle output means (see the table in the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum ParticleForce {
    /// No per-particle output: the analytic propulsion γ_t v0 e_i and traction κ σ·e_i.
    #[default]
    Analytic,
    /// The per-particle output is added to the analytic propulsion and traction.
    AddToAnalytic,
    /// The per-particle output replaces the analytic propulsion and traction.
    ReplaceAnalytic,
}

/// One step's state, as a model sees it. All per-particle slices have length N.
#[derive(Debug, Clone, Copy)]
pub struct StepInput<'a> {
    /// Completed steps of the state.
    pub step: u64,
    /// Box side L (periodic in x and y).
    pub side: f64,
    /// x_i ∈ [0, L).
    pub x: &'a [f64],
    /// y_i ∈ [0, L).
    pub y: &'a [f64],
    /// θ_i ∈ [−π, π).
    pub theta: &'a [f64],
    /// cos θ_i.
    pub ex: &'a [f64],
    /// sin θ_i.
    pub ey: &'a [f64],
    /// Neighbour pairs i < j within `force.cutoff`, with the minimum-image r_ij = r_i − r_j
    /// as (dx, dy) and r² (the graph crate's order; thread-count independent).
    pub pairs: &'a [Pair],
    /// Fluid stress (σxx, σxy) at the node nearest r_i (zero without a fluid).
    pub sigma: [&'a [f64]; 2],
    /// Fluid velocity at the node nearest r_i (zero without a fluid).
    pub u: [&'a [f64]; 2],
    /// Vorticity at the node nearest r_i (zero without a fluid).
    pub omega: &'a [f64],
}

/// Where a model writes its forces; lengths are set by the simulator.
#[derive(Debug, Clone, Default)]
pub struct ModelOutput {
    /// f_ij for `input.pairs[k]`: the force on i (on j it is −f_ij).
    pub pair_f: Vec<[f64; 2]>,
    /// Per-particle force g_i (x, y), read unless [`ParticleForce::Analytic`].
    pub particle_f: [Vec<f64>; 2],
}

impl ModelOutput {
    pub(crate) fn reset(&mut self, pairs: usize, particles: usize) {
        self.pair_f.clear();
        self.pair_f.resize(pairs, [0.0; 2]);
        for v in &mut self.particle_f {
            v.clear();
            v.resize(particles, 0.0);
        }
    }
}

/// A pair-force law evaluated once per step for all pairs (see the module docs).
pub trait PairForceModel {
    /// A short name for messages and reports.
    fn name(&self) -> String;

    /// What `particle_f` means. Default [`ParticleForce::Analytic`] (not read).
    fn particle_force(&self) -> ParticleForce {
        ParticleForce::Analytic
    }

    /// Fills `out.pair_f` (one f_ij per pair of `input.pairs`, in order) and, unless
    /// `particle_force()` is `Analytic`, `out.particle_f`.
    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError>;
}

/// The ground-truth law of model.md §3 ([`pair_force`]) as a model: the default.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundTruth {
    /// The law's parameters.
    pub params: PairParams,
}

impl GroundTruth {
    /// The law of the scene's `[force]` section.
    pub fn new(scene: &shared::Scene) -> Self {
        Self { params: PairParams::new(&scene.force) }
    }
}

impl PairForceModel for GroundTruth {
    fn name(&self) -> String {
        "ground truth".to_string()
    }

    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
        let (ex, ey) = (input.ex, input.ey);
        for (f, pair) in out.pair_f.iter_mut().zip(input.pairs) {
            let (i, j) = (pair.i as usize, pair.j as usize);
            *f = pair_force([pair.dx, pair.dy], [ex[i], ey[i]], [ex[j], ey[j]], &self.params);
        }
        Ok(())
    }
}

/// A model wrapped so that every force it returns is multiplied by `factor` (pair and
/// per-particle). For tests and sensitivity checks: `Scaled { inner: GroundTruth, factor:
/// 1.05 }` is a ground truth with a 5 % amplitude error.
#[derive(Debug, Clone)]
pub struct Scaled<M> {
    /// The model.
    pub inner: M,
    /// The factor.
    pub factor: f64,
}

impl<M: PairForceModel> PairForceModel for Scaled<M> {
    fn name(&self) -> String {
        format!("{} × {}", self.inner.name(), self.factor)
    }

    fn particle_force(&self) -> ParticleForce {
        self.inner.particle_force()
    }

    fn evaluate(&mut self, input: &StepInput<'_>, out: &mut ModelOutput) -> Result<(), ModelError> {
        self.inner.evaluate(input, out)?;
        for f in &mut out.pair_f {
            f[0] *= self.factor;
            f[1] *= self.factor;
        }
        for v in &mut out.particle_f {
            v.iter_mut().for_each(|g| *g *= self.factor);
        }
        Ok(())
    }
}
