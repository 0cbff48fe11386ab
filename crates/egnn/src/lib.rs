//! # egnn — an E(2)-equivariant graph network for the pair forces of active particles
//!
//! The `egnn` stage learns the pairwise interaction forces f_ij of a recorded simulation
//! (tables `particles`, `pairs`, `edges`) with an E(n)-equivariant graph network (Satorras,
//! Hoogeboom & Welling, "E(n) Equivariant Graph Neural Networks", ICML 2021; model.md §5),
//! and writes `pair_predictions`, `particle_predictions` and the regression `metrics` of
//! model.md §8 on the test split.
//!
//! ## Model ([`model`])
//!
//! Positions stay fixed; every learned function sees invariants only. With n_ij =
//! r_ij/|r_ij| (minimum image), c_i = e_i·n_ij, c_j = e_j·n_ij and a_ij the standardised
//! (r², 1/r², c_i, c_j, e_i·e_j):
//!
//! ```text
//! m_ij = φ_m(h_i, h_j, a_ij),   h_i ← h_i + φ_h(h_i, (1/k̄) Σ_j m_ij)
//! f̂_ij = s_pair · ½ (φ_f(m_ij) + φ_f(m_ji)) n_ij            (f̂_ji = −f̂_ij exactly)
//! F̂_i  = Σ_j f̂_ij + s_force · φ_p(h_i) e_i                   (learned propulsion along e_i)
//! ```
//!
//! k̄ is the training split's mean degree; s_pair, s_force the training split's RMS label
//! components ([`data::Scaling`]), so the network works with O(1) numbers. 3 layers by
//! default and the width of the scene's `[learning]`; ReLU MLPs.
//!
//! ## Training ([`train`])
//!
//! L = w_pair ℓ((f̂ − f)/s_pair) + w_force ℓ((F̂ − F)/s_force), ℓ the 2×Huber form for the
//! first `huber_epochs` and MSE after; AdamW (Loshchilov & Hutter, ICLR 2019;
//! [`adamw::AdamW`]: burn's formulas in one pass over all parameters), *global*
//! gradient-norm clipping ([`optim::clip_global_norm`]), cosine annealing with warm
//! restarts (SGDR, Loshchilov & Hutter, ICLR 2017; [`optim::CosineWarmRestarts`]) with
//! optional optimizer resets, early stopping on the validation loss, a checkpoint every
//! epoch and exact resume.
//!
//! ## Inputs and outputs (the API the `pinn` crate builds on)
//!
//! * [`data`]: [`Dataset::load`] / [`Dataset::from_tables`] → [`Snapshot`]s (per-particle
//!   state incl. velocities and stress, pairs in edge-table order, labels);
//!   [`Split::by_step`] / [`Split::from_scene`], or [`SplitData::load`] for the scene's
//!   split over its simulations; [`Scaling::fit`]; [`GraphBatch::new`] → tensors
//!   (receivers/senders `[E]`, features `[E, 5]`, unit vectors `[E, 2]`, orientations
//!   `[N, 2]`, labels, node and pair offsets). Pair k of snapshot s is row
//!   `pair_offsets[s] + k` of every pair tensor and edge id k of that step (the id in the
//!   `persistence` table).
//! * [`model`]: [`EgnnConfig::init`] → [`Egnn`]; [`Egnn::forward`] → [`EgnnOutput`]
//!   (`pair_force [P, 2]`, `pair_magnitude [P, 1]`, `edge_force [E, 2]`, `interaction`,
//!   `propulsion`, `force [N, 2]`, node features `[N, W]`).
//! * [`train`]: [`TrainingConfig`], [`train::train`], [`train::data_loss`],
//!   [`train::egnn_loss`], [`train::shuffled`], [`train::seeded_init`], [`train::device`],
//!   [`train::Checkpoint`]; [`adamw`], [`optim`]: optimizer, schedule; [`tile`]: spatial tiles.
//! * [`predict`]: predictions and their tables; [`metrics::RegressionMetrics`] (burn-free).
//! * [`infer`]: the trained network's forward pass without burn (f32 GEMMs, rayon), for
//!   prediction and rollouts at any particle count; [`backprop`]: its reverse pass, the
//!   loss gradients of a tile without burn's autodiff.
//! * [`synthetic`]: random labelled snapshots with the pair law of model.md §3.
//! * [`stage::run`] (NAME `egnn`): trains with the checkpoint in `<run>/egnn/`, predicts
//!   every snapshot and writes the three tables atomically with provenance. With
//!   `learning.split_by = "seed"` the simulations of seeds seed + 1 and seed + 2 in
//!   `<run>/seeds/<seed>/` are the validation and test sets; each directory gets the
//!   predictions of its own snapshots, `metrics` stays in `<run>`.
//! * [`cli`]: the `egnn` command's arguments and body (the binary calls it).
//!
//! ## Invariants
//!
//! * Equivariance (tests/equivariance.rs): rotations and reflections to float rounding,
//!   translations, box-vector shifts and periodic lattice symmetries bitwise, node
//!   permutations to rounding; f̂_ji = −f̂_ij bitwise.
//! * Same seed ⇒ same weights, bit for bit: burn-flex is deterministic, epoch orders
//!   derive from (seed, epoch) alone, and weights are drawn under a lock on burn's
//!   process-global RNG ([`train::seeded_init`]). A resumed run equals the uninterrupted
//!   one; an epoch folder is complete before the checkpoint's `latest` points at it.
//!
//! ## Crate choice
//!
//! burn 0.22.1 with its pure-Rust `flex` CPU backend (STACK.md): builds offline, has
//! autodiff and is deterministic. ReLU rather than SiLU because flex evaluates
//! transcendental functions one scalar at a time; gathers are `select`, scatter-adds
//! `select_assign(.., Add)` (a `scatter` with an expanded index is far slower).
//! [`train::device`] makes glibc keep freed memory, since flex allocates every tensor
//! afresh. Measured figures: docs/performance.md.

#![warn(missing_docs)]

pub mod adamw;
pub mod backprop;
pub mod cli;
pub mod data;
pub mod error;
pub mod infer;
pub mod metrics;
pub mod model;
pub mod optim;
pub mod predict;
pub mod stage;
pub mod synthetic;
pub mod tile;
pub mod train;

pub use data::{Dataset, GraphBatch, RunSlice, Scaling, Snapshot, Split, SplitData};
pub use error::{Error, Result};
pub use model::{Egnn, EgnnConfig, EgnnOutput};
pub use train::{TrainedModel, TrainingConfig};
