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
//! * [`train`]: AdamW, global clipping, SGDR with optimizer resets, Huber→MSE switch,
//!   early stopping, divergence detection that names the term and keeps the best
//!   checkpoint, and per-part timings (EGNN, refinement, persistence, backward, optimizer).
//! * [`predict`]: prediction tables and the regression and topology-aware metrics.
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
