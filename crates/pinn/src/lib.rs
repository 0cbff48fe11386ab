//! # pinn — stress-aware refinement of learned pair forces, with physics and topological
//! losses, fine-tuned from a converged EGNN
//!
//! The `pinn` stage refines the EGNN's per-particle forces with a small network that sees
//! the particle's orientation and the local fluid stress (DESIGN §5, §6, §8):
//!
//! ```text
//! F̃_i = Σ_j f̂_ij + propulsion_i + ΔF_i,     ΔF_i = MLP(Fourier(z_i))
//! L   = L_data + λ_phys L_phys + λ_topo L_topo
//! ```
//!
//! Training is two-stage, as in the study: the EGNN alone is trained to convergence
//! (`learning.epochs`, early stop after `learning.patience`), then every refined model
//! starts from its weights and scaling and fine-tunes for `learning.finetune_epochs`
//! epochs in one cosine cycle, with no early stop, so every arm takes the same optimizer
//! steps. The refinement's output layer starts at zero, so before the first step the
//! refined model predicts exactly the EGNN's forces (a test); each run keeps its weights
//! of lowest validation data MSE, the warm start included. The data-only continuation of
//! the EGNN under the same schedule is the control for the extra training. With
//! `learning.lambda_topo = "auto"` each λ of `learning.lambda_grid` is fine-tuned from the
//! same warm start and the lowest validation loss wins (ties to the smaller λ); the test
//! split is read only to evaluate the chosen model (a test poisons it).
//!
//! Every loss term is checked at the ground truth (tests/two_stage.rs): the data terms,
//! the physics terms and the `match` form are zero with zero gradient there. The
//! dissipation hinge uses the recorded noise-free drift velocity (`drift_x`, `drift_y`),
//! with which the truth never has negative power. The momentum and antisymmetry residuals
//! are identically zero for this architecture (f̂_ji = −f̂_ij by construction): they are
//! reported and give no gradient. Of the topological forms (`topology.loss`), `paper`
//! (the study's: β* = (1, 0), per-snapshot min-max, summed) is far from its floor at the
//! truth and is kept for the record; `prior` (per-bar means, a fixed scale, β* fitted to
//! the training truth) is near its floor but not stationary; `match` (squared
//! 2-Wasserstein to the true diagram) is exact at the truth.
//!
//! * [`fourier`]: the refinement's inputs (`refine_inputs`: the study's (x, y, θ, σxx, σxy),
//!   or θ and σ·e in the particle's frame) and the fixed Gaussian Fourier map.
//! * [`model`]: the residual tanh MLP ([`model::Refinement`]) and the joint model
//!   ([`model::Joint`]: an [`egnn::Egnn`] plus an optional refinement).
//! * [`loss`]: momentum balance, dissipation, and the `paper` topological loss assembled in
//!   burn from the topology crate's pairing (equal to its analytic gradient: a test).
//! * [`topo`]: the `prior` and `match` forms on a fixed training-split scale.
//! * [`mod@train`]: AdamW, global clipping, SGDR with optimizer resets, Huber→MSE switch,
//!   early stopping, the warm start, divergence detection that names the term and keeps
//!   the best checkpoint, and per-part timings.
//! * [`predict`]: prediction tables, the regression metrics, and the topology metrics
//!   including the bottleneck and 1-Wasserstein distances to the true diagrams.
//! * [`online`]: training while the simulation records, `pinn train --online`.
//! * [`rollout`]: the trained model as the simulator's force law, `pinn rollout`.
//! * [`ablation`]: every ablation condition, fine-tuned from the seed's converged EGNN.
//! * [`stage`]: the EGNN (run `egnn`), its continuation (`continued`) and the full model
//!   (`pinn`) on one split and seed; `pinn/table1.md` and `pinn/lambda.csv`.
//!
//! ## Which crates and why
//!
//! burn 0.22.1 on its flex CPU backend, as in the egnn crate (STACK.md): the only
//! maintained Rust deep-learning stack here that builds offline with autodiff and is
//! deterministic. Persistence and diagram matching are the topology crate's exact
//! algorithms (no autodiff needed: each bar's endpoints are edge weights, so the losses
//! are rebuilt in burn by gathering them). The Fourier matrix is drawn with rand_chacha
//! (ChaCha8), the reviewed generator the particles crate also uses.
//!
//! ## Model no more than the scene needs
//!
//! λ_topo = 0 builds no persistence diagram during training (counted in
//! [`train::Timings::diagrams`]; a test); without a `[fluid]` the refinement sees no
//! stress; λ_phys = 0 computes no physics terms; without recorded drift there is no
//! dissipation term.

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
pub mod topo;
pub mod train;

pub use error::{Error, Result};
pub use model::{Joint, JointConfig, RefinementConfig};
pub use train::{PinnConfig, Trained, train};
