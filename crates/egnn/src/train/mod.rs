//! Training: losses, the training loop with AdamW, global gradient clipping, SGDR with
//! optional optimizer resets, early stopping, checkpoints and resume.
//!
//! This module holds the loop ([`train`]) and its records; the configuration
//! ([`TrainingConfig`]), the loss ([`egnn_loss`]), the device and seeded initialisation
//! ([`device`], [`seeded_init`]) and the checkpoint IO ([`Checkpoint`]) have a file each.
//!
//! Loss (labels and predictions in force units, divided by the training split's RMS label
//! component s so both terms are O(1)):
//!
//! ```text
//! L = w_pair · ℓ((f̂_ij − f_ij)/s_pair) + w_force · ℓ((F̂_i − F_i)/s_force)
//! ℓ(r) = mean r²                         (MSE; from epoch `huber_epochs` on)
//! ℓ(r) = mean [q² + 2δ(|r| − q)], q = min(|r|, δ)   (2 × Huber, equal to MSE for |r| ≤ δ)
//! ```
//!
//! The validation loss is always the MSE form, so it is comparable across the switch.
//! Each epoch visits the training snapshots in an order drawn from (seed, epoch) alone, so
//! a resumed run replays exactly the run that was interrupted.
//!
//! Tiling ([`crate::tile`]): a batch whose graph has more directed edges than
//! `learning.max_edges_per_batch` ([`TrainingConfig::tiling`]) is trained in t × t spatial
//! tiles of the periodic box, each a cell plus a halo of `force.cutoff` × `learning.layers`
//! (the reach of the message passing, so outputs inside the cell are exact). Each tile's
//! loss is taken on its interior (particles in the cell, pairs whose first particle is)
//! and divided by the untiled batch's element counts ([`interior_data_loss`]); the tiles'
//! losses sum to the untiled loss, and their gradients, summed over the tiles before one
//! clipping and optimizer step ([`step_gradients`]), equal the untiled gradients up to
//! summation order. Tiles take the burn-free backward pass ([`crate::backprop`]), which
//! recomputes each block of messages instead of keeping every `[E, W]` activation, so a
//! 10⁵-particle snapshot trains at no more than the per-edge cost of the study's batches
//! (docs/performance.md); a batch within the limit keeps burn's autodiff. Validation needs
//! no gradient: a validation batch over the limit is evaluated whole by the burn-free
//! pass ([`native_loss`], memory O(N·W + E)). A batch within the limit is one graph.
//!
//! Checkpoint directory layout (`dir` is usually `<run>/egnn`):
//!
//! ```text
//! dir/config.json          TrainingConfig (burn Config JSON)
//! dir/scaling.json         Scaling fitted on the training split
//! dir/split.json           the snapshot indices of each set
//! dir/latest               name of the newest complete epoch folder (renamed atomically)
//! dir/epoch-NNNNNN/        model.bpk (last weights), best.bpk (best validation weights),
//!                          optimizer.bin (AdamW moments), scheduler.bpk, state.json
//! ```
//!
//! An epoch folder is complete before `latest` points at it, so an interrupted write never
//! leaves a checkpoint that half-loads.

mod checkpoint;
mod config;
mod device;
mod loss;

use std::path::PathBuf;

use burn::lr_scheduler::LrScheduler;
use burn::optim::GradientsParams;
use burn::prelude::*;
use serde::{Deserialize, Serialize};
use shared::rng::{GOLDEN_GAMMA, SplitMix64};

pub use checkpoint::Checkpoint;
pub use config::{Ranges, ScheduleKeys, TrainingConfig};
pub use device::{device, keep_freed_memory, seeded_init};
pub use loss::{data_loss, egnn_loss, evaluate_loss, force_term, interior_data_loss, pair_term};

use crate::data::{GraphBatch, Scaling, Snapshot, Split};
use crate::error::Error;
use crate::model::Egnn;
use crate::optim::clip_global_norm;
use crate::tile;

/// What happened in one epoch.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct EpochReport {
    /// Epoch (0-based).
    pub epoch: usize,
    /// Mean training loss over the epoch's steps (Huber or MSE form).
    #[serde(with = "crate::data::exact")]
    pub train_loss: f64,
    /// Validation loss (MSE form); the training MSE when there is no validation set.
    #[serde(with = "crate::data::exact")]
    pub validation_loss: f64,
    /// Learning rate at the epoch's last step.
    #[serde(with = "crate::data::exact")]
    pub learning_rate: f64,
    /// Mean global gradient norm before clipping.
    #[serde(with = "crate::data::exact")]
    pub grad_norm: f64,
    /// Whether the optimizer was reset at a warm restart during the epoch.
    pub optimizer_reset: bool,
    /// Best validation loss so far.
    #[serde(with = "crate::data::exact")]
    pub best_validation_loss: f64,
    /// Epoch of the best validation loss.
    pub best_epoch: usize,
}

/// The resumable training state (`state.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrainingState {
    /// Epochs completed.
    pub epochs_done: usize,
    /// Optimizer steps taken.
    pub steps: usize,
    /// Best validation loss.
    #[serde(with = "crate::data::exact")]
    pub best_validation_loss: f64,
    /// Its epoch.
    pub best_epoch: usize,
    /// Whether training stopped early.
    pub stopped_early: bool,
    /// One report per completed epoch.
    pub history: Vec<EpochReport>,
}

/// A trained model ready to predict.
#[derive(Debug, Clone)]
pub struct TrainedModel {
    /// The best-validation weights, without autodiff.
    pub model: Egnn,
    /// The scaling fitted on the training split.
    pub scaling: Scaling,
    /// The configuration it was trained with.
    pub config: TrainingConfig,
    /// The split it was trained on.
    pub split: Split,
    /// Training state at the end (history, best epoch, early stop).
    pub state: TrainingState,
}

/// Options of [`train`] beyond the configuration.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Where to write checkpoints (none: train in memory only).
    pub checkpoint_dir: Option<PathBuf>,
    /// Continue from the checkpoint in `checkpoint_dir` when there is one.
    pub resume: bool,
}

/// The validation set: pre-built batches of the chunks (of `config.batch_size`
/// snapshots) within the edge limit, and the chunks over it, which the burn-free pass
/// evaluates whole ([`native_loss`]): validation needs no gradient, so no tiles.
struct Validation {
    batches: Vec<GraphBatch>,
    large: Vec<Vec<usize>>,
}

impl Validation {
    fn new(
        snapshots: &[Snapshot],
        order: &[usize],
        config: &TrainingConfig,
        scaling: &Scaling,
        device: &Device,
    ) -> crate::Result<Self> {
        let (mut batches, mut large) = (Vec::new(), Vec::new());
        for chunk in order.chunks(config.batch_size) {
            let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
            match tile::plan(&refs, config.tiling.as_ref(), config.model.layers)? {
                None => batches.push(GraphBatch::new(&refs, scaling, device)),
                Some(_) => large.push(chunk.to_vec()),
            }
        }
        Ok(Self { batches, large })
    }

    /// [`evaluate_loss`] over every chunk, each weighted by its node count.
    fn loss(&self, model: &Egnn, snapshots: &[Snapshot], scaling: &Scaling, config: &TrainingConfig) -> f64 {
        let nodes = |b: &GraphBatch| b.num_nodes() as f64;
        let (mut total, mut weight) = (0.0, 0.0);
        if !self.batches.is_empty() {
            let w: f64 = self.batches.iter().map(nodes).sum();
            total += evaluate_loss(model, &self.batches, config) * w;
            weight += w;
        }
        if !self.large.is_empty() {
            let mut inference = crate::infer::Inference::new(model, scaling);
            for chunk in &self.large {
                let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
                let w: f64 = refs.iter().map(|s| s.num_particles() as f64).sum();
                total += native_loss(&mut inference, &refs, config) * w;
                weight += w;
            }
        }
        if weight > 0.0 { total / weight } else { f64::NAN }
    }
}

/// The MSE form of [`egnn_loss`] on `snapshots` taken as one batch, from the burn-free
/// pass ([`crate::infer`]): equal to burn's up to f32 rounding, in memory O(N·W + E).
pub fn native_loss(inference: &mut crate::infer::Inference, snapshots: &[&Snapshot], config: &TrainingConfig) -> f64 {
    let spec = crate::backprop::LossSpec::of(snapshots, config.pair_weight, config.force_weight, None);
    let (s_pair, s_force) = (inference.scaling().pair_scale, inference.scaling().force_scale);
    let (mut pair, mut force) = (0.0, 0.0);
    for s in snapshots {
        inference.run(s);
        let squares = |pred: &[[f64; 2]], target: &[[f64; 2]], scale: f64| -> f64 {
            pred.iter()
                .zip(target)
                .map(|(p, t)| ((p[0] - t[0]) / scale).powi(2) + ((p[1] - t[1]) / scale).powi(2))
                .sum()
        };
        if let (true, Some(t)) = (spec.pair_weight > 0.0, &s.pair_force) {
            pair += squares(&inference.pair_force, t, s_pair);
        }
        if let (true, Some(t)) = (spec.force_weight > 0.0, &s.force) {
            force += squares(&inference.force, t, s_force);
        }
    }
    let (n, p) = spec.whole;
    let mut loss = 0.0;
    if spec.pair_weight > 0.0 && p > 0 {
        loss += spec.pair_weight * pair / (2 * p) as f64;
    }
    if spec.force_weight > 0.0 && n > 0 {
        loss += spec.force_weight * force / (2 * n) as f64;
    }
    loss
}

/// The loss of one optimizer step on the snapshots `refs` ([`egnn_loss`]) and its
/// gradients. A batch within `config.tiling`'s edge limit (or without tiling) is one graph;
/// a larger one is the layout of [`tile::plan`]: each tile's interior loss in turn, its
/// gradients accumulated, so that the sum equals the untiled loss and gradients up to
/// summation order. The value is the loss (tiled: the sum of the tiles').
pub fn step_gradients(
    model: &Egnn,
    refs: &[&Snapshot],
    scaling: &Scaling,
    config: &TrainingConfig,
    huber: bool,
    device: &Device,
) -> crate::Result<(f64, GradientsParams)> {
    match tile::plan(refs, config.tiling.as_ref(), config.model.layers)? {
        None => {
            let batch = GraphBatch::new(refs, scaling, device);
            let loss = egnn_loss(model, &batch, config, huber);
            let value = loss.clone().into_scalar::<f32>() as f64;
            Ok((value, GradientsParams::from_grads(loss.backward(), model)))
        }
        Some(layout) => {
            Ok(crate::backprop::tiled_gradients(model, scaling, &layout, refs, &loss_spec(refs, config, huber)))
        }
    }
}

/// The terms of [`egnn_loss`] on the batch `refs` for [`crate::backprop`]
/// ([`crate::backprop::LossSpec::of`] with `config`'s weights).
pub fn loss_spec(refs: &[&Snapshot], config: &TrainingConfig, huber: bool) -> crate::backprop::LossSpec {
    crate::backprop::LossSpec::of(refs, config.pair_weight, config.force_weight, huber.then_some(config.huber_delta))
}

/// A deterministic permutation of `items` drawn from (seed, epoch): Fisher–Yates with
/// SplitMix64.
pub fn shuffled(items: &[usize], seed: u64, epoch: usize) -> Vec<usize> {
    let mut rng = SplitMix64::new(seed ^ (epoch as u64).wrapping_mul(GOLDEN_GAMMA) ^ 0xD1B5_4A32_D192_ED03);
    let mut v = items.to_vec();
    for i in (1..v.len()).rev() {
        let j = (rng.next_u64() % (i as u64 + 1)) as usize;
        v.swap(i, j);
    }
    v
}

/// Trains an EGNN on `snapshots[split.train]`, early-stopping on `split.validation`.
/// `progress` is called after every epoch (the CLI drives a progress bar with it).
pub fn train(
    snapshots: &[Snapshot],
    split: &Split,
    config: &TrainingConfig,
    options: &TrainOptions,
    progress: &mut dyn FnMut(&EpochReport),
) -> crate::Result<TrainedModel> {
    config.validate()?;
    if split.train.is_empty() {
        return Err(Error::Split { split_by: "step", available: 0, needed: 1 });
    }
    for &i in split.train.iter().chain(&split.validation).chain(&split.test) {
        if i >= snapshots.len() {
            return Err(Error::config("split", i, format!("index beyond the {} snapshots", snapshots.len())));
        }
    }
    let base = device();
    let ad = base.clone().autodiff();
    let scaling = Scaling::fit(split.train.iter().map(|&i| &snapshots[i]));
    let steps_per_epoch = split.train.len().div_ceil(config.batch_size);
    let validation = Validation::new(
        snapshots,
        if split.validation.is_empty() { &split.train } else { &split.validation },
        config,
        &scaling,
        &base,
    )?;

    let mut model = seeded_init(&ad, config.seed, || config.model.init(&ad));
    let mut optim = config.optimizer();
    let mut scheduler = config.scheduler(steps_per_epoch)?;
    let mut state = TrainingState {
        epochs_done: 0,
        steps: 0,
        best_validation_loss: f64::INFINITY,
        best_epoch: 0,
        stopped_early: false,
        history: Vec::new(),
    };
    let mut best = model.valid();

    if let Some(dir) = &options.checkpoint_dir {
        match (options.resume, Checkpoint::latest(dir)?) {
            (true, Some(ck)) => {
                ck.check_config(config)?;
                let loaded = ck.load_training(&model, optim, scheduler.clone(), &base)?;
                model = loaded.0;
                optim = loaded.1;
                scheduler = loaded.2;
                best = loaded.3;
                state = loaded.4;
            }
            _ => Checkpoint::start(dir, config, &scaling, split)?,
        }
    }

    while state.epochs_done < config.epochs && !state.stopped_early {
        let epoch = state.epochs_done;
        let huber = epoch < config.huber_epochs;
        let order = shuffled(&split.train, config.seed, epoch);
        let (mut loss_sum, mut norm_sum, mut lr, mut reset) = (0.0, 0.0, 0.0, false);
        for chunk in order.chunks(config.batch_size) {
            let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
            let (value, mut grads) = step_gradients(&model, &refs, &scaling, config, huber, &ad)?;
            if !value.is_finite() {
                return Err(Error::Diverged { epoch, step: state.steps, loss: value });
            }
            norm_sum += clip_global_norm(&model, &mut grads, config.grad_clip);
            lr = scheduler.step();
            if scheduler.restarted() && config.reset_optimizer_at_restart {
                optim = config.optimizer();
                reset = true;
            }
            model = optim.step(lr, model, grads);
            loss_sum += value;
            state.steps += 1;
        }
        let valid = model.valid();
        let validation_loss = validation.loss(&valid, snapshots, &scaling, config);
        if !validation_loss.is_finite() {
            return Err(Error::Diverged { epoch, step: state.steps, loss: validation_loss });
        }
        if validation_loss < state.best_validation_loss {
            state.best_validation_loss = validation_loss;
            state.best_epoch = epoch;
            best = valid;
        } else if config.patience > 0 && epoch - state.best_epoch >= config.patience {
            state.stopped_early = true;
        }
        let report = EpochReport {
            epoch,
            train_loss: loss_sum / steps_per_epoch as f64,
            validation_loss,
            learning_rate: lr,
            grad_norm: norm_sum / steps_per_epoch as f64,
            optimizer_reset: reset,
            best_validation_loss: state.best_validation_loss,
            best_epoch: state.best_epoch,
        };
        state.history.push(report.clone());
        state.epochs_done += 1;
        if let Some(dir) = &options.checkpoint_dir {
            Checkpoint::save(dir, &model, &best, &optim, &scheduler, &state)?;
        }
        progress(&report);
    }
    Ok(TrainedModel { model: best, scaling, config: config.clone(), split: split.clone(), state })
}
