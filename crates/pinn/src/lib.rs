//! # pinn — stress-aware refinement of learned pair forces, with physics and topological
//! losses, fine-tuned from a converged EGNN
//!
//! The `pinn` stage refines the EGNN's per-particle forces with a small network that sees
//! the particle's orientation and the local fluid stress, trained with physics terms in
//! the loss in the manner of physics-informed neural networks (Raissi, Perdikaris &
//! Karniadakis, J. Comput. Phys. 378, 2019) and a topological term (model.md §5, §6, §8):
//!
//! ```text
//! F̃_i = Σ_j f̂_ij + propulsion_i + ΔF_i,     ΔF_i = MLP(Fourier(z_i))
//! L   = L_data + λ_phys (L_mom + L_anti + L_diss) + λ_topo L_topo
//! ```
//!
//! z_i is (x, y, θ, σxx, σxy) or θ and σ·e in the particle's frame (`refine_inputs`); the
//! Fourier map is [sin 2πBz, cos 2πBz] with a fixed Gaussian B (Tancik et al., NeurIPS
//! 2020). L_data is the EGNN's data loss on f̂ and F̃; L_mom, L_anti and L_diss are the
//! momentum balance, the antisymmetry f̂_ji = −f̂_ij and the dissipation hinge
//! max(0, −F̃_i·(v_i − u_i)) ([`loss`]); L_topo compares the persistence of the predicted
//! force network with its target in one of three forms (`topology.loss`): `paper`
//! (β* = (1, 0), per-snapshot min-max), `prior` (a fixed scale, β* fitted to the training
//! truth) or `match` (squared 2-Wasserstein distance to the true diagram).
//!
//! ## Training
//!
//! Two-stage, as in the study: the EGNN alone is trained to convergence
//! (`learning.epochs`, early stop after `learning.patience`); every refined model then
//! starts from its weights and scaling and fine-tunes for `learning.finetune_epochs` in
//! one cosine cycle with no early stop, so every arm takes the same optimizer steps, and
//! keeps its weights of lowest validation data MSE, the warm start included. The
//! data-only continuation of the EGNN under the same schedule is the control. With
//! `learning.lambda_topo = "auto"` every λ of `learning.lambda_grid` is fine-tuned from the
//! same warm start and the lowest validation loss wins (ties to the smaller λ); the test
//! split is read only to evaluate the chosen model.
//!
//! ## Inputs and outputs
//!
//! Reads `particles`, `pairs` and `edges` (through [`egnn::Dataset`]); writes
//! `pair_predictions`, `particle_predictions` and `metrics` rows for the runs `egnn`,
//! `continued` and `pinn`, `pinn/table1.md` and `pinn/lambda.csv` ([`stage`]).
//!
//! ## Module map
//!
//! * [`fourier`]: the refinement's inputs and the fixed Fourier map; [`batch`]: batches
//!   with those features and the physics scaling.
//! * [`model`]: the residual tanh MLP ([`model::Refinement`]) and the joint model
//!   ([`model::Joint`]: an [`egnn::Egnn`] plus an optional refinement, edge gates and a
//!   community head for the ablation).
//! * [`loss`]: the physics terms and the `paper` topological loss assembled in burn from
//!   the topology crate's pairing; [`topo`]: the `prior` and `match` forms.
//! * [`mod@train`]: configuration, the objective of a step, the epoch loop (AdamW, global
//!   clipping, SGDR with optimizer resets, Huber→MSE, early stopping, the warm start,
//!   divergence detection) and the checkpoint.
//! * [`predict`]: prediction tables, regression metrics and the topology metrics,
//!   including bottleneck and 1-Wasserstein distances to the true diagrams.
//! * [`online`]: training while the simulation records; [`rollout`]: the trained model
//!   as the simulator's force law; [`exact`]: f64 as exact decimal strings in JSON.
//! * [`transfer`]: a checkpoint applied to another run (any particle count), with the
//!   checks that the run provides the model's inputs; the burn-free EGNN pass.
//! * [`ablation`]: every ablation condition, fine-tuned from the seed's converged EGNN.
//! * [`stage`]: the three runs on one split and seed; [`cli`]: the `pinn` command.
//!
//! ## Invariants
//!
//! * Every loss term is at its floor at the ground truth (tests/two_stage.rs): the data
//!   and physics terms and the `match` form are zero with zero gradient there (L_diss
//!   uses the recorded noise-free drift `drift_x`, `drift_y`). L_mom and L_anti are
//!   identically zero for this architecture; they are reported and give no gradient.
//! * The `paper` loss through burn equals the topology crate's value and analytic
//!   gradient (a test). λ_topo = 0 builds no persistence diagram; without a `[fluid]` the
//!   refinement sees no stress; λ_phys = 0 computes no physics terms.
//! * Before the first step the refined model predicts exactly the EGNN's forces (the
//!   refinement's output layer starts at zero). Same seed ⇒ same weights, bit for bit.
//! * A non-finite loss, term or gradient norm stops training with an error naming the
//!   term; the best checkpoint so far is kept.
//!
//! burn on its flex CPU backend, as in the egnn crate (STACK.md); persistence and diagram
//! matching are the topology crate's exact algorithms, rebuilt in burn by gathering the
//! edge weights at each bar's endpoints; B is drawn with rand_chacha (ChaCha8).

#![warn(missing_docs)]

pub mod ablation;
pub mod batch;
pub mod cli;
pub mod error;
pub mod exact;
pub mod fourier;
pub mod loss;
pub mod model;
pub mod online;
pub mod predict;
pub mod rollout;
pub mod stage;
pub mod topo;
pub mod train;
pub mod transfer;

pub use error::{Error, Result};
pub use model::{Joint, JointConfig, RefinementConfig};
pub use train::{PinnConfig, Trained, train};
