//! # egnn — an E(2)-equivariant graph network for the pair forces of active particles
//!
//! The `egnn` stage learns the pairwise interaction forces f_ij of a recorded simulation
//! (tables `particles`, `pairs`, `edges`) with an E(2)-equivariant graph network (Satorras,
//! Hoogeboom and Welling, ICML 2021; DESIGN §5) and writes `pair_predictions`,
//! `particle_predictions` and the regression `metrics` of DESIGN §8 on the test split.
//!
//! ## Model ([`model`])
//!
//! Messages from invariants only, m_ij = φ_m(h_i, h_j, r², c_i, c_j, e_i·e_j) with
//! c_i = e_i·n, c_j = e_j·n, n = r_ij/|r_ij| (minimum image; 1/r² is added as a further
//! function of r²); node update h_i ← h_i + φ_h(h_i, Σ_j m_ij / k̄); pair output
//! f̂_ij = ½(φ_f(m_ij) + φ_f(m_ji)) n_ij, antisymmetric by construction; node output
//! F̂_i = Σ_j f̂_ij + φ_p(h_i) e_i (a learned propulsion along e_i). 3 layers by default,
//! width from the scene's `[learning]`. Units are the scene's (forces in its force unit);
//! outputs are scaled by the RMS training label so the network works with O(1) numbers.
//!
//! ## Training ([`train`], [`optim`])
//!
//! Loss on pair labels and per-particle labels (Huber for the first `huber_epochs`, then
//! MSE), AdamW with decoupled weight decay ([`adamw::AdamW`]: burn's AdamW formulas bit
//! for bit, in one pass over plain slices instead of burn's per-tensor machinery),
//! *global* gradient-norm clipping ([`optim::clip_global_norm`]; burn's own clips per
//! tensor), cosine annealing with warm
//! restarts ([`optim::CosineWarmRestarts`], a burn `LrScheduler`) with optional optimizer
//! resets at each restart, input/output scaling fitted on the training split only
//! ([`data::Scaling`]), early stopping on the validation loss, checkpoints every epoch
//! and exact resume. Same seed ⇒ same weights, bit for bit (burn-flex is deterministic;
//! epoch orders derive from (seed, epoch)).
//!
//! ## Which crate and why
//!
//! burn 0.22.1 with its pure-Rust `flex` CPU backend (STACK.md): builds offline, autodiff,
//! deterministic, and ReLU/gather/scatter-add at PyTorch speed on one thread; ReLU rather
//! than SiLU because flex's transcendental functions are scalar. Gathers are `select`,
//! scatter-adds are `select_assign(.., Add)` (a `scatter` with an expanded index was ten
//! times slower).
//!
//! ## Public API for the `pinn` crate
//!
//! * Data: [`Dataset::load`] / [`Dataset::from_tables`] → [`Snapshot`]s (per-particle
//!   state incl. velocities and stress, pairs in edge-table order, labels);
//!   [`Split::by_step`] / [`Split::from_scene`]; [`Scaling::fit`] on the training split;
//!   [`GraphBatch::new`] → tensors (receivers/senders `[E]` Int, features `[E, 5]`,
//!   unit vectors `[E, 2]`, orientations `[N, 2]`, labels, node and pair offsets per
//!   snapshot). Pair k of snapshot s is row `pair_offsets[s] + k` of every pair tensor and
//!   is edge id k of that step (the id in the `persistence` table).
//! * Model: [`EgnnConfig::init`] → [`Egnn`]; [`Egnn::forward`] → [`EgnnOutput`] with
//!   `pair_force [P, 2]`, `pair_magnitude [P, 1]` (gather ‖f̂_ij‖ per edge for the
//!   topological loss with `select` on it), `edge_force [E, 2]`, `interaction`,
//!   `propulsion`, `force [N, 2]` and the final node features `[N, W]`.
//! * Losses and training pieces: [`train::data_loss`] (MSE / 2×Huber on scaled residuals),
//!   [`train::egnn_loss`], [`TrainingConfig::optimizer`] ([`adamw::AdamW`]),
//!   [`TrainingConfig::scheduler`], [`optim::CosineWarmRestarts::restarted`] (reset the
//!   optimizer when it is true), [`optim::clip_global_norm`], [`train::shuffled`]
//!   (deterministic epoch order), [`train::Checkpoint`] (load a trained EGNN with
//!   [`train::Checkpoint::load_best`]), [`train::device`].
//! * Synthetic data: [`synthetic::snapshot`] (random labelled snapshots with the pair
//!   law of DESIGN §3, for tests and benches).
//! * Metrics: [`metrics::RegressionMetrics::compute`] on `[[f64; 2]]` slices (burn-free);
//!   [`predict::append_metrics_row`] writes one `metrics` row.
//!
//! ## Stage
//!
//! [`stage::run`] (NAME `egnn`): trains from scratch with the checkpoint in `<run>/egnn/`,
//! predicts every snapshot, writes the three tables atomically with provenance. The CLI
//! `egnn train [--resume] [--epochs N]` and `egnn predict` take `--scene` and `--out`.
//!
//! ## Accuracy (measured)
//!
//! Paper scene (`data/scenes/paper.toml`: 100 particles, 60 recorded steps, split by step
//! 36/12/12), trained with the scene's settings (width 64, 3 layers, 200 epochs, batch 4),
//! held-out test steps; data from `simulate` + `graph` on 2026-12-12, command
//! `cargo run -p egnn --example fit -- DIR data/scenes/paper.toml` (best epoch 148):
//!
//! | quantity | value |
//! |---|---|
//! | pair-force R² | 0.99858 |
//! | per-particle R² (EGNN alone: no fluid stress) | 0.99640 |
//! | per-particle RMSE / MAE / median AE | 0.0473 / 0.0339 / 0.0259 |
//! | MAPE (19 of 2400 components below the 1% floor left out) | 13.6 % |
//! | max error ‖·‖ / x / y | 0.423 / 0.298 / 0.341 |
//!
//! Equivariance of an untrained width-32 model on 40 random particles (tests/equivariance.rs):
//! rotations and reflections 1.0e-7 relative, periodic lattice symmetries, translations and
//! box-vector shifts 0 (bitwise), node permutations 2.0e-7; f̂_ji = −f̂_ij bitwise;
//! |Σ f̂| / Σ|f̂| = 2.4e-9.
//!
//! ## Performance
//!
//! One training step (forward, backward, global clipping, AdamW), one snapshot, width 64,
//! 3 layers, mean degree 27.5, release build, one thread (`RAYON_NUM_THREADS=1`), criterion
//! medians of `cargo bench -p egnn --bench step -- --warm-up-time 1 --measurement-time 3`
//! and the PyTorch 2.15 reference of the same model (`benches/reference/egnn_step.py`, one
//! thread) measured in the same session on this 2-core machine (other jobs running, so
//! ±30%):
//!
//! | N | directed edges | burn-flex step | PyTorch step | ratio |
//! |---|---|---|---|---|
//! | 100 | 2 718 | 11.8 ms | 12.1–14.7 ms | 0.8–1.0 |
//! | 1 000 | 27 586 | 126 ms (quiet rerun; 194 ms under load) | 98–105 ms | 1.2–1.3 |
//! | 10 000 | 274 870 | 2.07 s | 2.05 s | 1.0 |
//!
//! Where the time goes at N = 1 000 (`cargo run --release -p egnn --example profile`):
//! the forward pass costs 31 ms without autodiff but 72 ms on the autodiff device (graph
//! bookkeeping and saved activations), the backward 27 ms, the AdamW update about 27 ms
//! (burn's per-parameter dispatch over the 37 parameter tensors: the update itself is
//! 92 098 numbers); the global clip is under 1 ms. Elementary operations at the step's
//! shapes: [E, 64]×[64, 64] matmul 3.8 ms, ReLU 0.56 ms, gather 0.62 ms, scatter-add
//! 0.42 ms. Fusing the per-layer linears into fewer, wider parameter tensors is the next
//! lever for the optimizer share.

#![warn(missing_docs)]

pub mod adamw;
pub mod data;
pub mod error;
pub mod metrics;
pub mod model;
pub mod optim;
pub mod predict;
pub mod stage;
pub mod synthetic;
pub mod train;

pub use data::{Dataset, GraphBatch, Scaling, Snapshot, Split};
pub use error::{Error, Result};
pub use model::{Egnn, EgnnConfig, EgnnOutput};
pub use train::{TrainedModel, TrainingConfig};
