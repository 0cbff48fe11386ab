//! # particles — active Brownian particles in a lattice-Boltzmann fluid: the `simulate` stage
//!
//! Generates the exact ground truth the learning stages train on (model.md §3): N
//! self-propelled particles in a periodic box, with the pair-force law, overdamped
//! Euler–Maruyama dynamics, and (if the scene has a `[fluid]`) two-way coupling to a D2Q9
//! fluid; every recorded step writes the state and every force term.
//!
//! ## Equations (particle units of the scene)
//!
//! ```text
//! f_ij = [ f_wca(r) + A (a/r) s(r) (1 + β (c_i² + c_j² − 1) + χ e_i·e_j) ] n       (kernel)
//! F_i  = Σ_j f_ij + γ_t v0 e_i + κ σ(r_i)·e_i                                      (label)
//! r_i ← wrap(r_i + dt (F_i/γ_t + u(r_i)) + √(2 D_t dt) ξ_i)                        (dynamics)
//! θ_i ← θ_i + dt ω(r_i)/2 + √(2 D_r dt) η_i
//! fluid force: +p e_i at the node nearest r_i + ℓ e_i, −p e_i at r_i − ℓ e_i       (fluid)
//! ```
//!
//! with σ·e = (σxx ex + σxy ey, σxy ex − σxx ey) (traceless 2D stress), u, σ, ω at the
//! node nearest r_i. Without `[fluid]` no lattice is built and u = σ = ω = 0. Neighbour
//! pairs within r_c come from the graph crate's cell list, with its minimum image.
//!
//! The WCA core is stiff: the explicit step is stable only for dt < 2 γ_t / k*, k* the core
//! stiffness where it balances the drive ([`kernel::steric_time_step`]); a scene above
//! that bound is refused ([`Error::StericBound`]). A step whose forces would move a
//! particle farther than `time.max_displacement` diameters ends the run before anything
//! moves, with [`Error::TimeStepTooLarge`] and a suggested dt. `fluid.substeps` keeps the
//! particle step small for the core while the lattice step stays large for τ. A lattice
//! Mach number above [`fluid::MACH_WARNING`] warns ([`RunOutput::warnings`]); the lattice
//! guard ends the run at `fluid.max_mach` ([`Error::Lbm`]).
//!
//! ## Inputs and outputs
//!
//! In: a [`shared::Scene`] and [`RunOptions`] (checkpoint, resume, `stop_after`). Out
//! ([`RunOutput`]): the `particles` table (state and every force term per particle and
//! recorded step), `pairs` (f_ij for every interacting pair i < j, written once) and
//! `fields` (the lattice), plus a bit-exact checkpoint. [`rollout::rollout`] instead keeps
//! unwrapped trajectories in memory, optionally with a [`PairForceModel`] (a trained
//! network) in place of the law: the model gets one step's [`StepInput`] (positions,
//! orientations, pairs i < j with r_ij, fluid samples) and writes f_ij per pair into
//! [`ModelOutput::pair_f`], optionally with a per-particle force ([`model`]). Noise, fluid
//! and the steric guard stay the ground truth's, so two rollouts differ only by their
//! forces; [`observables`] compares them (MSD, ⟨e(t)·e(0)⟩, g(r)).
//!
//! ## Modules
//!
//! * [`kernel`]: [`pair_force`], the one implementation of the law, used for motion and
//!   labels; the steric time-step bound; the traction κ σ·e.
//! * [`dynamics`]: [`Simulation`], with `evaluate` (forces, samples, the too-large-dt
//!   check) and `advance` (move, force the fluid, step it).
//! * [`fluid`]: dipole forcing, sub-stepping and sampling through [`lbm::Fluid`].
//! * [`noise`]: counter-based ChaCha8 normals, (seed, step, particle) → ξ, η.
//! * [`state`], [`record`], [`run`], [`checkpoint`], [`stage`]: the state, tables, run
//!   loop, bit-exact resume, and the pipeline stage (`simulate`: no inputs; particles,
//!   pairs, fields).
//! * [`model`], [`rollout`], [`observables`]: learned-force models ([`GroundTruth`] is the
//!   law behind the same interface), rollouts that end at the first unstable step, and
//!   their comparison with the ground truth.
//! * [`cli`]: the `simulate` command's arguments and body (the binary calls it).
//!
//! ## Invariants
//!
//! * Labels are exactly the forces that moved the particles; [`pair_force`] is bitwise
//!   antisymmetric, so Newton's third law holds per recorded step.
//! * Same seed → identical tables for any rayon thread count: the pair order is
//!   thread-independent, pair forces are scattered sequentially in that order, the noise
//!   is counter-based, and the lattice rows are independent.
//! * A run interrupted and resumed from its checkpoint writes the same tables bit for bit.
//!
//! ## References and crates
//!
//! Active Brownian particles: Bechinger et al., Rev. Mod. Phys. 88, 045006 (2016). WCA
//! core: Weeks, Chandler & Andersen, J. Chem. Phys. 54, 5237 (1971). Euler–Maruyama:
//! Kloeden & Platen, *Numerical Solution of SDEs* (Springer 1992). Crates: rand_chacha
//! (ChaCha8 seeked by (stream = step, word = 8·particle), so the noise is a pure function
//! of its indices), blake3 (key derivation from the seed), rayon, graph, lbm, shared.
//! Measured figures: docs/performance.md.

#![warn(missing_docs)]

pub mod checkpoint;
pub mod cli;
pub mod dynamics;
pub mod error;
pub mod fluid;
pub mod kernel;
pub mod model;
pub mod noise;
pub mod observables;
pub mod record;
pub mod rollout;
pub mod run;
pub mod stage;
pub mod state;

pub use dynamics::{DynamicsParams, Evaluation, Simulation, Timings};
pub use error::{Error, Result};
pub use kernel::{PairParams, pair_force};
pub use model::{GroundTruth, ModelOutput, PairForceModel, ParticleForce, StepInput};
pub use record::{Recorder, Tables};
pub use run::{RunOptions, RunOutput, simulate, simulate_with_model};
pub use state::ParticleState;
