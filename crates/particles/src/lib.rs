//! # particles — active Brownian particles in a lattice-Boltzmann fluid: the `simulate` stage
//!
//! Generates the exact ground truth the learning stages train on (DESIGN §3): N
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
//! node nearest r_i. Without `[fluid]` no lattice is built and u = σ = ω = 0.
//!
//! ## Modules
//!
//! * [`kernel`] — the pair law [`pair_force`]`(r_ij, e_i, e_j, &params)`, the one
//!   implementation used for motion and labels; the steric time-step bound.
//! * [`dynamics`] — [`Simulation`]: explicit state, `evaluate` (forces, samples, proposed
//!   displacement, the too-large-dt check) and `advance` (move, force the fluid, step it).
//! * [`fluid`] — dipole forcing, sub-stepping and sampling through [`lbm::Fluid`].
//! * [`noise`] — counter-based ChaCha8 normals: (seed, step, particle) → ξ, η.
//! * [`record`], [`run`], [`checkpoint`], [`stage`] — tables, run loop, bit-exact resume,
//!   the pipeline stage (`NAME = "simulate"`, no inputs, outputs particles/pairs/fields).
//!
//! ```
//! let mut scene = shared::Scene::from_toml_str(include_str!("../../../data/scenes/tiny.toml"), "tiny").unwrap();
//! scene.time.steps = 30;
//! scene.record.start = 10;
//! scene.record.every = 10;
//! let out = particles::run::simulate(&scene, &Default::default(), &mut |_, _| {}).unwrap();
//! assert_eq!(out.tables.particles.step.len(), 3 * scene.particles.count); // steps 10, 20, 30
//! // Newton's third law holds per recorded step because every pair is written once.
//! assert!(!out.tables.pairs.fx.is_empty());
//! ```
//!
//! ## Time step and the steric core
//!
//! The WCA core is stiff: the explicit step is stable only for dt < 2 γ_t / k* with k* the
//! core stiffness where it balances the drive ([`kernel::steric_time_step`]); a scene
//! above that bound is rejected up front ([`Error::StericBound`]). At run time a step in
//! which forces would move a particle farther than `time.max_displacement` diameters
//! (an overlap producing a huge force, or a non-finite force) stops the run with
//! [`Error::TimeStepTooLarge`] and a suggested dt, before anything moves: the state (and,
//! with a checkpoint file, the checkpoint) is the last good one. `fluid.substeps` lets the
//! particle step be small for the core while the lattice step stays large for τ.
//!
//! ## Determinism
//!
//! Same seed → identical tables for any rayon thread count (tests with 1 and 2 threads):
//! pair order from the graph crate is thread-independent, the pair forces are scattered
//! sequentially in that order, per-particle work is element-wise, the noise is
//! counter-based, and the lattice rows are independent. A run stopped and resumed from
//! its checkpoint writes the same tables bit for bit (a test).
//!
//! ## Crates chosen
//!
//! rand_chacha (ChaCha8, the rand project's seekable stream RNG: seeking by
//! (stream = step, word = 8·particle) makes the noise a pure function of its indices),
//! blake3 (key derivation from the seed), rayon, graph (minimum image and the cell-list
//! neighbour search), lbm (the fluid), shared (scene, tables, atomic IO).
//!
//! ## Performance
//!
//! See the table in [`perf`](crate#performance-table) below, measured with
//! `cargo run --release -p particles --example timing`.
//!
//! ### Performance table
//!
//! (filled in from measurements; see the crate's README section in the report)

#![warn(missing_docs)]

pub mod checkpoint;
pub mod dynamics;
pub mod error;
pub mod fluid;
pub mod kernel;
pub mod noise;
pub mod record;
pub mod run;
pub mod stage;
pub mod state;

pub use dynamics::{DynamicsParams, Evaluation, Simulation, Timings};
pub use error::{Error, Result};
pub use kernel::{PairParams, pair_force};
pub use record::{Recorder, Tables};
pub use run::{RunOptions, RunOutput, simulate};
pub use state::ParticleState;
