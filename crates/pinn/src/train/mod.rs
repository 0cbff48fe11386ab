//! Joint training of the EGNN and the refinement, end to end:
//!
//! ```text
//! L = L_data + λ_phys L_phys + λ_topo L_topo
//! L_data = w_pair ℓ((f̂_ij − f_ij)/s_pair) + w_force ℓ((F̃_i − F_i)/s_force)
//! ```
//!
//! with ℓ the 2×Huber form for epochs < `huber_epochs` and the MSE form after
//! ([`egnn::train::data_loss`]), L_phys and L_topo from [`crate::loss`]. L_topo is computed
//! only when λ_topo > 0: a condition without the term builds no persistence diagram.
//! AdamW (decoupled weight decay, ε = 1e-8 as in PyTorch), *global* gradient-norm clipping
//! ([`egnn::optim::clip_global_norm`]), cosine annealing with warm restarts
//! ([`egnn::optim::CosineWarmRestarts`]) and, at each restart, a fresh AdamW: the moment
//! estimates restart from zero. Early stopping and model selection use the validation
//! data loss (MSE form, on F̃ and f̂).
//!
//! Tiling ([`egnn::tile`]): a batch whose graph has more directed edges than
//! `learning.max_edges_per_batch` ([`PinnConfig::tiling`]) takes its step in t × t spatial
//! tiles of the periodic box, each a cell plus a halo of `force.cutoff` × `learning.layers`
//! (the message passing's reach, so outputs inside the cell are exact; the refinement is
//! per particle). Each tile's L_data is taken on its interior (particles in the cell, pairs
//! whose first particle is) and divided by the untiled batch's element counts, so the
//! tiles' losses sum to the untiled L_data and their gradients, summed before one clipping
//! and optimizer step ([`data_gradients`]), equal the untiled gradients up to summation
//! order. Validation tiles such batches too (forward only). Only local terms tile: a batch
//! that needs tiles while λ_phys > 0, λ_topo > 0, edge gates or a structural penalty are
//! configured is refused with an error naming the key
//! ([`PinnConfig::whole_snapshot_term`]).
//!
//! Each step checks the loss, each term and the gradient norm: a non-finite value stops
//! training with [`Error::Diverged`], which names the term; the best weights so far stay
//! in the checkpoint directory.
//!
//! Checkpoint directory (usually `<run>/pinn/<label>`): `config.json`, `scaling.json`,
//! `physics.json`, `fourier.json` (B and the stress normalisation), `split.json`,
//! `best.bpk` (best validation weights, replaced atomically when they improve) and
//! `state.json` (history and timings, rewritten after every epoch).
//!
//! Same seed ⇒ same weights, bit for bit: burn-flex is deterministic, the epoch order is a
//! function of (seed, epoch), B is drawn from the seed, the persistence is exact and
//! thread-count independent, and weight initialisation holds a process-wide lock while
//! it seeds burn's device RNG (which is global to the process).
//!
//! This module holds the records and the entry points ([`train`], [`initial`], [`load`]);
//! the configuration ([`PinnConfig`]), the objective of one step (`objective`), the epoch
//! loop (`trainer`) and the checkpoint IO (`checkpoint`) have a file each.

mod checkpoint;
mod config;
mod objective;
mod trainer;

use std::path::PathBuf;

use burn::prelude::*;
use egnn::{Scaling, Snapshot, Split};
use serde::{Deserialize, Serialize};

pub use checkpoint::load;
pub use config::{PinnConfig, Structure};
pub use objective::{data_gradients, evaluate};
pub(crate) use trainer::Trainer;

use crate::batch::PhysicsScaling;
use crate::error::{Error, Result};
use crate::fourier::FourierMap;
use crate::model::Joint;
use crate::topo::TopoPrior;

/// Wall seconds spent in each part of training.
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Building batches (features, tensors).
    pub batches: f64,
    /// EGNN forward passes (autodiff device).
    pub egnn: f64,
    /// Refinement forward passes.
    pub refinement: f64,
    /// Persistence diagrams and the topological loss's CPU part.
    pub persistence: f64,
    /// Loss assembly and the backward pass (through both networks).
    pub backward: f64,
    /// Gradient clipping and the AdamW update.
    pub optimizer: f64,
    /// Validation passes.
    pub validation: f64,
    /// Persistence diagrams computed.
    pub diagrams: usize,
}

impl Timings {
    pub(super) fn add(&mut self, o: &Timings) {
        self.batches += o.batches;
        self.egnn += o.egnn;
        self.refinement += o.refinement;
        self.persistence += o.persistence;
        self.backward += o.backward;
        self.optimizer += o.optimizer;
        self.validation += o.validation;
        self.diagrams += o.diagrams;
    }

    /// Sum of the timed parts.
    pub fn total(&self) -> f64 {
        self.batches + self.egnn + self.refinement + self.persistence + self.backward + self.optimizer + self.validation
    }
}

/// What happened in one epoch (losses are means over its steps).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// Epoch (0-based).
    pub epoch: usize,
    /// `huber` or `mse`: the form of the data loss this epoch.
    pub loss_form: String,
    /// Total training loss.
    pub train_loss: f64,
    /// L_data.
    pub data: f64,
    /// L_mom (`None` when λ_phys = 0: not computed).
    pub momentum: Option<f64>,
    /// L_anti.
    pub antisymmetry: Option<f64>,
    /// L_diss (`None` when λ_phys = 0 or without velocities).
    pub dissipation: Option<f64>,
    /// L_topo, mean over the steps that computed it (`None` when none did: λ_topo = 0).
    pub topology: Option<f64>,
    /// The structural penalty (`None` without one).
    #[serde(default)]
    pub structure: Option<f64>,
    /// Validation data loss (MSE form).
    pub validation_loss: f64,
    /// Learning rate at the epoch's last step.
    pub learning_rate: f64,
    /// Mean global gradient norm before clipping.
    pub grad_norm: f64,
    /// Whether the optimizer was reset at a warm restart during the epoch.
    pub optimizer_reset: bool,
    /// Best validation loss so far and its epoch.
    pub best_validation_loss: f64,
    /// Epoch of the best validation loss.
    pub best_epoch: usize,
    /// Where this epoch's time went.
    pub timings: Timings,
}

/// One optimizer step, recorded when [`TrainOptions::trace_steps`] is set.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StepTrace {
    /// Epoch.
    pub epoch: usize,
    /// Optimizer step since the start.
    pub step: usize,
    /// Learning rate of the step.
    pub learning_rate: f64,
    /// A warm restart began at this step (and the optimizer was replaced).
    pub restarted: bool,
    /// State tensors the optimizer held right before its update (0: zero moments).
    pub optimizer_states: usize,
}

/// The training state saved as `state.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingState {
    /// Epochs completed.
    pub epochs_done: usize,
    /// Optimizer steps taken.
    pub steps: usize,
    /// Best validation loss.
    pub best_validation_loss: f64,
    /// Its epoch.
    pub best_epoch: usize,
    /// Whether training stopped early.
    pub stopped_early: bool,
    /// Total time per part.
    pub timings: Timings,
    /// Dissipation hinge of the labels on the training split (the floor of L_diss).
    pub label_dissipation: Option<f64>,
    /// Validation data loss of the warm start, before any step (fine-tuning runs).
    #[serde(default)]
    pub start_validation_loss: Option<f64>,
    /// Whether the selected weights are the warm start itself (no epoch improved on it).
    #[serde(default)]
    pub best_is_start: bool,
    /// The fixed scale and β* of the `prior` / `match` forms (when λ_topo > 0).
    #[serde(default)]
    pub topo_prior: Option<TopoPrior>,
    /// One report per completed epoch.
    pub history: Vec<EpochReport>,
}

/// Options beyond the configuration.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Where to write the checkpoint (none: in memory only).
    pub checkpoint_dir: Option<PathBuf>,
    /// Record every optimizer step in [`Trained::trace`].
    pub trace_steps: bool,
    /// The trained EGNN a fine-tuning run starts from: its weights and input scaling
    /// replace the seeded ones (the refinement's output layer starts at zero, so before
    /// the first step the model predicts exactly the EGNN's forces).
    pub warm_start: Option<WarmStart>,
}

/// A trained EGNN to fine-tune from (see [`TrainOptions::warm_start`]).
#[derive(Debug, Clone)]
pub struct WarmStart {
    /// The EGNN's weights.
    pub egnn: egnn::Egnn,
    /// The scaling it was trained with.
    pub scaling: Scaling,
    /// Its width and layers (checked against the run's).
    pub sizes: (usize, usize),
}

impl WarmStart {
    /// The EGNN part of a trained model.
    pub fn of(trained: &Trained) -> Self {
        Self {
            egnn: trained.model.egnn.clone(),
            scaling: trained.scaling.clone(),
            sizes: (trained.config.model.width, trained.config.model.layers),
        }
    }
}

/// A trained model ready to predict.
#[derive(Debug, Clone)]
pub struct Trained {
    /// Best validation weights, without autodiff.
    pub model: Joint,
    /// The configuration.
    pub config: PinnConfig,
    /// EGNN input/output scaling (training split).
    pub scaling: Scaling,
    /// Physics-loss scaling (training split).
    pub physics: PhysicsScaling,
    /// The Fourier map (`None` without a refinement).
    pub fourier: Option<FourierMap>,
    /// The split.
    pub split: Split,
    /// History, timings, early stop.
    pub state: TrainingState,
    /// Per-step trace (empty unless requested).
    pub trace: Vec<StepTrace>,
}

impl Trained {
    /// Number of trained parameters (all networks of the joint model).
    pub fn parameters(&self) -> usize {
        self.model.num_params()
    }
}

/// The CPU device (burn-flex).
pub fn device() -> Device {
    egnn::train::device()
}

/// Scene facts the trainer needs beyond the snapshots.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain {
    /// Box side L.
    pub side: f64,
    /// Whether the scene has a fluid (else the refinement sees no stress).
    pub fluid: bool,
}

impl Domain {
    /// The domain of a scene.
    pub fn of(scene: &shared::Scene) -> Self {
        Self { side: scene.domain.side, fluid: scene.fluid.is_some() }
    }
}

/// Trains on `snapshots[split.train]`, selecting and early-stopping on
/// `split.validation` (the training set when there is none). `progress` is called after
/// every epoch.
pub fn train(
    snapshots: &[Snapshot],
    split: &Split,
    domain: Domain,
    config: &PinnConfig,
    options: &TrainOptions,
    progress: &mut dyn FnMut(&EpochReport),
) -> Result<Trained> {
    for &i in split.train.iter().chain(&split.validation).chain(&split.test) {
        if i >= snapshots.len() {
            return Err(Error::config("split", i, format!("index beyond the {} snapshots", snapshots.len())));
        }
    }
    let train_refs: Vec<&Snapshot> = split.train.iter().map(|&i| &snapshots[i]).collect();
    let steps_per_epoch = split.train.len().div_ceil(config.batch_size.max(1));
    let mut trainer = Trainer::start(&train_refs, split, domain, config, options, steps_per_epoch)?;
    let validation_idx = if split.validation.is_empty() { &split.train } else { &split.validation };
    let validation = trainer.try_batches(snapshots, validation_idx)?;
    trainer.select_start(&validation)?;
    while trainer.running() {
        let report = trainer.epoch(snapshots, &split.train, &validation)?;
        progress(&report);
    }
    Ok(trainer.finish(split))
}

/// The model a run of [`train`] starts from, before its first optimizer step (the seeded
/// weights, or the warm start's EGNN with the refinement's zero output layer). Writes no
/// checkpoint.
pub fn initial(
    snapshots: &[Snapshot],
    split: &Split,
    domain: Domain,
    config: &PinnConfig,
    options: &TrainOptions,
) -> Result<Trained> {
    let train_refs: Vec<&Snapshot> = split.train.iter().map(|&i| &snapshots[i]).collect();
    let options = TrainOptions { checkpoint_dir: None, ..options.clone() };
    let trainer = Trainer::start(&train_refs, split, domain, config, &options, 1)?;
    Ok(trainer.finish(split))
}
