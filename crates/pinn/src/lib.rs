//! # pinn — stress-aware refinement of learned pair forces, trained jointly with physics
//! and topological losses
//!
//! The `pinn` stage refines the EGNN's per-particle forces with a small network that sees
//! where each particle is, where it points and the local fluid stress, and trains both
//! networks end to end (DESIGN §5, §6, §8):
//!
//! ```text
//! F̃_i = Σ_j f̂_ij + propulsion_i + ΔF_i,     ΔF_i = MLP(Fourier(x, y, θ, σxx, σxy))
//! L   = L_data + λ_phys L_phys + λ_topo L_topo
//! ```
//!
//! * [`fourier`]: the normalised inputs and the fixed Gaussian Fourier map (integer
//!   frequencies for the periodic coordinates, so features respect the box).
//! * [`model`]: the residual tanh MLP ([`model::Refinement`]) and the joint model
//!   ([`model::Joint`]: an [`egnn::Egnn`] plus an optional refinement — the EGNN-alone
//!   baseline is the same type without one).
//! * [`loss`]: momentum balance and dissipation terms, and the topological loss assembled
//!   in burn from the topology crate's persistence pairing, so its gradient flows into the
//!   EGNN (equal to the topology crate's analytic gradient: a test).
//! * [`mod@train`]: AdamW, global clipping, SGDR with optimizer resets, Huber→MSE switch,
//!   early stopping, divergence detection that names the term and keeps the best
//!   checkpoint, and per-part timings (EGNN, refinement, persistence, backward, optimizer).
//! * [`predict`]: prediction tables and the regression and topology-aware metrics.
//! * [`online`]: training while the simulation records (one epoch per new snapshot, so
//!   runs stay reproducible), `pinn train --online`.
//! * [`rollout`]: the trained model as the simulator's force law, compared with a
//!   ground-truth rollout (MSD, orientation correlation, g(r)), `pinn rollout`.
//! * [`ablation`]: the configuration of every ablation condition and the trainer of
//!   `cargo xtask ablation`.
//! * [`stage`]: trains the EGNN-alone baseline and the full model on the same split from
//!   the same seed and writes `pair_predictions`, `particle_predictions`, `metrics`
//!   (run labels `egnn` and `pinn`). The CLI is `pinn train` / `pinn predict`.
//!
//! ## Which crates and why
//!
//! burn 0.22.1 on its flex CPU backend, as in the egnn crate (STACK.md): the only
//! maintained Rust deep-learning stack here that builds offline with autodiff and is
//! deterministic. Persistence is the topology crate's exact algorithm (no autodiff needed:
//! each bar's endpoints are edge weights, so the loss is rebuilt in burn by gathering
//! them). The Fourier matrix is drawn with rand_chacha (ChaCha8), the reviewed generator
//! the particles crate also uses.
//!
//! ## Model no more than the scene needs
//!
//! λ_topo = 0 builds no persistence diagram during training (counted in
//! [`train::Timings::diagrams`]; a test); without a `[fluid]` the refinement's inputs are
//! (x, y, θ) only; λ_phys = 0 computes no physics terms.

//! ## Accuracy (measured; the results are what they are)
//!
//! Paper scene (`data/scenes/paper.toml`: 100 particles, 60 recorded steps split by step
//! 36/12/12, width 64, 3 layers, 200 epochs, patience 40, λ_phys 0.1, λ_topo 0.05), test
//! split (held-out steps), from `cargo xtask pipeline` in a fresh clone at b540cb4 on
//! 2026-12-12 (`out/paper/pinn/table1.md`):
//!
//! | run | epochs (best) | per-particle R² | pair R² | RMSE | MAE | dominant H0 | mean H1 | H1 bars > ε |
//! |---|---|---|---|---|---|---|---|---|
//! | EGNN alone | 187 (146), early stop | 0.99656 | 0.99864 | 0.0462 | 0.0347 | 0.908 | 0.035 | 57.6 |
//! | full (EGNN + refinement + L_phys + L_topo) | 58 (17), early stop | 0.66184 | 0.69750 | 0.4584 | 0.2273 | 0.454 | 0.126 | 47.4 |
//!
//! The study reports R² 0.9951 for its full model; here the EGNN alone reaches 0.9966
//! and the full model misses the 0.995 target by far. Why, from the runs of
//! `cargo run -p pinn --example condition -- /tmp/paper-run data/scenes/paper.toml <condition> <λ> 60`
//! (60 epochs each, same seed and split; run before b540cb4 changed the order in which
//! initial weights are drawn, so individual values would now differ a little):
//!
//! | condition | R² | pair R² |
//! |---|---|---|
//! | EGNN alone | 0.9029 | 0.9251 |
//! | EGNN + refinement, λ_phys = 0.1, no L_topo | 0.8568 | 0.9043 |
//! | EGNN + refinement, λ_phys = 0, no L_topo | 0.8799 | 0.9306 |
//! | full, λ_topo = 0.05, 200 epochs (Table 1 then) | 0.6363 | 0.7026 |
//!
//! * The topological term dominates the loss: the ground-truth force networks have a
//!   mean L_topo of 65 per snapshot (the topology stage's summary), so λ_topo = 0.05 puts
//!   a weight of about 3 on it against a data loss of order 0.1–1. Training drives L_topo
//!   from 6.5 to 2.7 and reshapes the network as the prior asks (dominant H0 lifetime
//!   0.91 → 0.45, mean H1 lifetime 0.035 → 0.126 in Table 1), at the cost of the forces. The λ sweep
//!   of the ablation charts the trade-off.
//! * The dissipation hinge is biased on these data: the recorded velocities include the
//!   Brownian displacement, so the labels themselves have a hinge of 0.351 (training
//!   split, reported in `state.json` as `label_dissipation`); the term pulls the model
//!   away from the labels.
//! * The refinement, which sees absolute positions, fits training residuals that do not
//!   carry over to held-out steps (R² 0.880 against 0.903 without it at 60 epochs).
//!
//! ## Performance
//!
//! Same pipeline run (2 cores, shared with other builds: load average about 4, so upper
//! bounds): the `pinn` stage took 196.5 s, the EGNN baseline 143.3 s for 187 epochs
//! (0.77 s per epoch) and the full model 51.4 s for 58 epochs (0.89 s per epoch). Where
//! the full model's time went (`state.json` timings): backward pass 55.5%, EGNN forward
//! 28.4%, validation 8.0%, **persistence 2.8%** (2088 diagrams, 0.69 ms each, including
//! the normalisation and the loss's CPU part), refinement forward 2.2%, batches 1.8%,
//! AdamW 1.3%. (An earlier run, before the topology and EGNN-step speed-ups: 335.9 s for
//! the stage, persistence 3.1 ms per diagram, 5.5% of the full model's training.)

#![warn(missing_docs)]

pub mod ablation;
pub mod batch;
pub mod error;
pub mod exact;
pub mod fourier;
pub mod loss;
pub mod model;
pub mod online;
pub mod predict;
pub mod rollout;
pub mod stage;
pub mod train;

pub use error::{Error, Result};
pub use model::{Joint, JointConfig, RefinementConfig};
pub use train::{PinnConfig, Trained, train};
