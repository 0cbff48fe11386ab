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
//!   [`Split::by_step`] / [`Split::from_scene`], or [`SplitData::load`] for the scene's
//!   split over its simulations (one for `split_by = "step"`, one per set for `"seed"`);
//!   [`Scaling::fit`] on the training split;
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
//! With `learning.split_by = "seed"` the run directory's simulation is the training set
//! and the simulations of seeds seed + 1 and seed + 2 in `<run>/seeds/<seed>/` are the
//! validation and test sets ([`SplitData::load`]; `cargo xtask pipeline` simulates them);
//! each directory gets the predictions of its own snapshots, `metrics` stays in `<run>`.
//!
//! ## Accuracy (measured)
//!
//! Paper scene (`data/scenes/paper.toml`: 100 particles, 60 recorded steps, split by step
//! 36/12/12), trained with the scene's settings (width 64, 3 layers, 200 epochs, batch 4),
//! held-out test steps: the EGNN baseline of `cargo xtask pipeline` in a fresh clone at
//! b540cb4 on 2026-12-12 (`out/paper/pinn/table1.md`, 187 epochs, best 146; the same
//! training as `cargo run -p egnn --example fit -- DIR data/scenes/paper.toml`):
//!
//! | quantity | value |
//! |---|---|
//! | pair-force R² | 0.99864 |
//! | per-particle R² (EGNN alone: no fluid stress) | 0.99656 |
//! | per-particle RMSE / MAE / median AE | 0.0462 / 0.0347 / 0.0279 |
//! | MAPE (components below the 1% floor left out) | 13.5 % |
//! | max error ‖·‖ / x / y | 0.373 / 0.294 / 0.290 |
//!
//! Equivariance of an untrained width-32 model on 40 random particles (tests/equivariance.rs):
//! rotations and reflections 1.0e-7 relative, periodic lattice symmetries, translations and
//! box-vector shifts 0 (bitwise), node permutations 2.0e-7; f̂_ji = −f̂_ij bitwise;
//! |Σ f̂| / Σ|f̂| = 2.4e-9.
//!
//! ## Performance
//!
//! One training step (forward, backward, global clipping, AdamW), one snapshot, width 64,
//! 3 layers, mean degree 27.5, release build (the `bench` profile, i.e. `release` with
//! line tables), one thread (`RAYON_NUM_THREADS=1`), against the PyTorch 2.15 reference of
//! the same model (`benches/reference/egnn_step.py`, one thread, its own random graph of
//! the same density) on this 2-core VM, 2026-12-12 16:00 UTC, with other agents' builds
//! running (load average 2.5–5). Single runs of either side varied by up to 2× under that
//! load, so the main figure is `benches/reference/alternate.py`, which alternates rounds of
//! PyTorch steps and burn steps (`examples/profile N K`) in one session and reports the
//! ratio of the medians over all steps:
//!
//! | N | directed edges (burn / torch) | burn-flex step | PyTorch step | ratio | rounds × steps |
//! |---|---|---|---|---|---|
//! | 100 | 2 718 / 2 706 | 11.8 ms | 21.7 ms | 0.54 | 8 × 30 |
//! | 1 000 | 27 586 / 27 906 | 162 ms | 184 ms | 0.88 (every round 0.84–0.94) | 8 × 8 |
//! | 10 000 | 274 870 / 279 430 | 1.88 s | 2.20 s | 0.86 | 3 × 3 |
//!
//! Criterion medians (`cargo bench -p egnn --bench step -- --warm-up-time 1
//! --measurement-time 3 'train_step/(100|1000)$'`), each run followed by `egnn_step.py
//! 100 1000`, three times: N = 1 000 burn 121 / 137 / 136 ms vs PyTorch 187 / 149 / 146 ms;
//! N = 100 burn 10.0 / 9.1 / 16.6 ms vs 26.6 / 22.9 / 15.6 ms. Before the three changes
//! below, the same alternation gave 1.13–1.22 at N = 1 000 (load 5).
//!
//! What changed the ratio, found with `perf record --call-graph dwarf` on `examples/profile
//! 1000 15`:
//!
//! * Page faults. Every new flex buffer is a fresh allocation (zeroed, then copied once to
//!   align it), and glibc served the 7 MB `[E, 64]` buffers from `mmap` or trimmed them
//!   off the heap after each step: ~10 000 page faults per step. [`train::device`] now
//!   sets glibc's mmap and trim thresholds ([`train::keep_freed_memory`]): 205k → 31k
//!   faults over 20 steps, ratio 1.13–1.22 → 1.05.
//! * The first layer, where all h⁰_i are equal, adds W_r h⁰ + W_s h⁰ as one broadcast row
//!   instead of two gathers (and two scatter-adds in the backward); the `[E, W]` zeros that
//!   seeded m are gone: 1.05 → 1.01 on the same loaded box (0.88 in the table above was a
//!   later, less loaded session).
//! * [`adamw::AdamW`] updates all parameters in one pass: the optimizer call takes 0.45 ms
//!   vs 0.79 ms for burn's AdamW. The earlier estimate of ~27 ms for burn's optimizer was
//!   a difference of noisy totals, not a measurement; the optimizer was never the problem.
//!
//! Where the time goes now (perf, N = 1 000): matmuls 56% (forward 20%, backward 36%; the
//! 12 `[E, 64]`-sized products of the message and force-head linears, about 4 ms each,
//! plus ~12% of the step in flex's zero-then-copy allocation of their outputs), ReLU and
//! adds ~15%, gathers and scatter-adds ~10% (gathers of ≥ 4 MB run on a rayon worker).
//! The rest of PyTorch's time goes into the same matmuls (MKL, 38% of its step) and into
//! slower index and ReLU-backward kernels. The profile's "forward (autodiff)" figure
//! (≈ 2× the plain forward) overstates the forward: a forward on the autodiff device
//! without a backward keeps faulting in new memory (25k page faults per call vs ~1k per
//! full step). `cargo run --release -p egnn --example profile` also prints elementary
//! operations at the step's shapes (quieter moment, load 2.4): `[E, 64]×[64, 64]` linear
//! 5.6 ms, ReLU 0.61 ms, add 0.57 ms, gather 0.44 ms, scatter-add 0.50 ms, weight-gradient
//! matmul 3.9 ms. Remaining levers are inside burn-flex (zeroed + copied allocations,
//! AVX2-only gemm kernels), not in this crate.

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

pub use data::{Dataset, GraphBatch, RunSlice, Scaling, Snapshot, Split, SplitData};
pub use error::{Error, Result};
pub use model::{Egnn, EgnnConfig, EgnnOutput};
pub use train::{TrainedModel, TrainingConfig};
