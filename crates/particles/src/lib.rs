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
//! * [`model`] — [`PairForceModel`]: a trained network in place of the ground-truth law,
//!   called once per step with every pair (batched); [`GroundTruth`] is the default law
//!   behind the same interface. [`run::simulate_with_model`] records the model's forces.
//! * [`rollout`], [`observables`] — rollouts with unwrapped trajectories that stop at the
//!   first unstable step (non-finite force, steric guard, force threshold, fluid), MSD(t),
//!   ⟨e(t)·e(0)⟩, periodic g(r), and the comparison of a model rollout with the ground truth.
//!
//! ## Learned-force rollouts
//!
//! A model implements [`PairForceModel::evaluate`]: given one step's [`StepInput`]
//! (positions, angles, orientations, the pairs i < j with minimum-image r_ij = r_i − r_j,
//! the box, the fluid samples) it writes f_ij per pair into [`ModelOutput::pair_f`] (the
//! force on i; the simulator applies −f_ij to j) and, if its
//! [`PairForceModel::particle_force`] says so, a per-particle force that is added to or
//! replaces the analytic propulsion and traction (table in [`model`]). Noise, fluid and
//! the steric guard stay the ground truth's, so two rollouts of one scene differ only by
//! their forces:
//!
//! ```
//! use particles::observables::{CompareOptions, compare};
//! use particles::rollout::{RolloutOptions, rollout};
//! let scene = shared::Scene::from_toml_str(include_str!("../../../data/scenes/tiny.toml"), "tiny").unwrap();
//! let options = RolloutOptions { steps: Some(100), every: 20, ..Default::default() };
//! let truth = rollout(&scene, None, &options).unwrap();
//! let mut model = particles::model::Scaled { inner: particles::GroundTruth::new(&scene), factor: 1.1 };
//! let learned = rollout(&scene, Some(&mut model), &options).unwrap();
//! let c = compare(&truth, &learned, &CompareOptions::for_side(scene.domain.side)).unwrap();
//! assert!(learned.instability.is_none() && c.rows.len() == 6 && c.last().unwrap().position_rms > 0.0);
//! ```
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
//! How much drift is "a lot": `cargo run -p particles --example rollout_drift` (paper
//! scene, 4000 steps, frames every 50; dev profile) scales the ground-truth pair forces by
//! 1.01 and 1.05 and compares with the ground truth from the same start and noise. At
//! t = 1 / 2 / 4: RMS position difference 0.005 / 0.027 / 0.153 (×1.01) and 0.026 / 0.119 /
//! 0.436 (×1.05); relative MSD error −0.06 % / −0.08 % / −0.60 % and −0.20 % / −0.69 % /
//! −1.9 %; ⟨e(t)·e(0)⟩ within 4e-3; g(r) RMS difference (5-frame windows) 0.047 and 0.077
//! at t = 4, 0.004 and 0.011 over the whole run. Both stay stable for all 4000 steps. A
//! learned model with a few per cent force error should drift no faster than these.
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
//! A scene whose fluid is refused (τ ≤ ½: `fluid.viscosity` too small for the lattice
//! step) fails in [`Simulation::new`] with the lbm crate's message naming `tau` and the
//! limit; a flow whose lattice Mach number |u_lb|·√3 exceeds [`fluid::MACH_WARNING`] = 0.1
//! warns once (`tracing::warn!` and [`RunOutput::warnings`], printed by the stage summary)
//! and goes on; the lattice guard stops it at `fluid.max_mach` ([`Error::Lbm`], with the
//! step and the node). Tests: `tests/failure_modes.rs`.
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
//! ## Output size
//!
//! The paper scene (`data/scenes/paper.toml`: 100 particles, 4000 steps, 60 recorded
//! steps, 40² lattice), `cargo run -p particles --bin simulate -- --scene
//! data/scenes/paper.toml --out /tmp/paper_out` (dev profile): particles 6 000 rows
//! (0.75 MB), pairs 82 351 rows (1.24 MB), fields 96 000 rows (3.93 MB); component times
//! forces 18 %, neighbours 12 %, fluid 59 % (one lattice step per particle step at
//! `fluid.substeps = 1`), integrate 5 %, io 5 %.
//!
//! ## Performance
//!
//! `cargo run --release -p particles --example timing -- --quick` (0.5 s per row) on the
//! shared 2-core build machine at load average ≈ 7.5, so the second thread found no free
//! core and the 1- vs 2-thread columns measure nothing about scaling. Density 1, r_c = 3
//! (≈ 14 pairs per particle), fluid at dx = 0.25 with the paper scene's
//! `fluid.substeps = 1`:
//!
//! | particles | lattice | threads | steps/s | forces | neighbours | fluid | integrate |
//! |---|---|---|---|---|---|---|---|
//! | 100 | none | 1 / 2 | 12 269 / 12 024 | 26 % | 53 % | 1 % | 21 % |
//! | 100 | 40² | 1 / 2 | 5 277 / 5 256 | 11 % | 25 % | 55 % | 9 % |
//! | 10⁴ | none | 1 / 2 | 113 / 112 | 30 % | 48 % | 0 % | 22 % |
//! | 10⁴ | 400² | 1 / 2 | 28.6 / 28.6 | 13 % | 12 % | 63 % | 11 % |
//! | 10⁵ | none | 1 / 2 | 7.5 / 7.4 | 47 % | 36 % | 1 % | 16 % |
//! | 10⁵ | 1265² | 1 / 2 | 2.8 / 2.6 | 16 % | 12 % | 66 % | 6 % |
//!
//! (shares of the 1-thread run). Memory (resident-set growth, same command): 1.53 kB
//! per particle at 10⁵ particles (the pair list, ~14 × 40 B, dominates; 200 B of state
//! and evaluation buffers), and 358–367 B per lattice node in f64 (304 B of populations,
//! force planes and sampled fields, plus the transient field arrays). Raising
//! `fluid.substeps` divides the fluid share accordingly. Per-step criterion benches:
//! `benches/simulate.rs`.

#![warn(missing_docs)]

pub mod checkpoint;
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
