//! Training: losses, the training loop with AdamW, global gradient clipping, SGDR with
//! optional optimizer resets, early stopping, checkpoints and resume.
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

use std::path::{Path, PathBuf};

use burn::lr_scheduler::{LrScheduler, LrSchedulerRecord};
use burn::module::Module;
use burn::optim::GradientsParams;
use burn::prelude::*;
use serde::{Deserialize, Serialize};

use crate::adamw::AdamW;
use crate::data::{GraphBatch, Scaling, Snapshot, Split};
use crate::error::Error;
use crate::model::{Egnn, EgnnConfig};
use crate::optim::{CosineWarmRestarts, CosineWarmRestartsConfig, clip_global_norm};

/// Everything that defines a training run; saved as `config.json` next to the checkpoint.
#[derive(Config, Debug)]
pub struct TrainingConfig {
    /// Network sizes.
    pub model: EgnnConfig,
    /// Maximum number of epochs.
    #[config(default = 200)]
    pub epochs: usize,
    /// Snapshots per optimizer step.
    #[config(default = 4)]
    pub batch_size: usize,
    /// Peak learning rate η_max.
    #[config(default = 3e-3)]
    pub learning_rate: f64,
    /// η_min as a fraction of η_max.
    #[config(default = 0.01)]
    pub min_lr_fraction: f64,
    /// AdamW decoupled weight decay.
    #[config(default = 1e-4)]
    pub weight_decay: f64,
    /// AdamW ε (PyTorch's default 1e-8; burn's is 1e-5).
    #[config(default = 1e-8)]
    pub adam_epsilon: f64,
    /// Global gradient-norm threshold; 0 disables clipping.
    #[config(default = 1.0)]
    pub grad_clip: f64,
    /// First cosine cycle, in epochs.
    #[config(default = 50)]
    pub restart_period: usize,
    /// Cycle length multiplier.
    #[config(default = 2)]
    pub restart_mult: usize,
    /// Reset the AdamW moments at each warm restart.
    #[config(default = true)]
    pub reset_optimizer_at_restart: bool,
    /// Epochs with the Huber form of the loss before switching to MSE.
    #[config(default = 20)]
    pub huber_epochs: usize,
    /// Huber δ in units of the label scale.
    #[config(default = 1.0)]
    pub huber_delta: f64,
    /// Early-stopping patience in epochs on the validation loss (0 disables).
    #[config(default = 40)]
    pub patience: usize,
    /// Weight of the pair-force loss.
    #[config(default = 1.0)]
    pub pair_weight: f64,
    /// Weight of the per-particle force loss.
    #[config(default = 1.0)]
    pub force_weight: f64,
    /// Seed of the weights and of the epoch orders.
    #[config(default = 1)]
    pub seed: u64,
}

impl TrainingConfig {
    /// The configuration a scene's `[learning]` section and seed ask for.
    pub fn from_scene(scene: &shared::Scene) -> Self {
        let l = &scene.learning;
        TrainingConfig::new(EgnnConfig::new().with_width(l.width).with_layers(l.layers))
            .with_epochs(l.epochs)
            .with_learning_rate(l.learning_rate)
            .with_weight_decay(l.weight_decay)
            .with_grad_clip(l.grad_clip)
            .with_restart_period(l.restart_period)
            .with_huber_epochs(l.huber_epochs)
            .with_huber_delta(l.huber_delta)
            .with_patience(l.patience)
            .with_seed(scene.seed)
    }

    /// Checks the values.
    pub fn validate(&self) -> crate::Result<()> {
        for (key, v) in [
            ("model.width", self.model.width),
            ("model.layers", self.model.layers),
            ("epochs", self.epochs),
            ("batch_size", self.batch_size),
            ("restart_period", self.restart_period),
            ("restart_mult", self.restart_mult),
        ] {
            if v == 0 {
                return Err(Error::config(key, v, "must be >= 1"));
            }
        }
        for (key, v) in [
            ("learning_rate", self.learning_rate),
            ("huber_delta", self.huber_delta),
            ("adam_epsilon", self.adam_epsilon),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(key, v, "must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("weight_decay", self.weight_decay),
            ("grad_clip", self.grad_clip),
            ("pair_weight", self.pair_weight),
            ("force_weight", self.force_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(key, v, "must be finite and >= 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.min_lr_fraction) {
            return Err(Error::config("min_lr_fraction", self.min_lr_fraction, "must be in [0, 1]"));
        }
        Ok(())
    }

    /// The AdamW optimizer of this configuration ([`AdamW`]: burn's AdamW formulas, one
    /// pass over all parameters; no per-tensor clipping: see [`clip_global_norm`]).
    pub fn optimizer(&self) -> AdamW {
        AdamW::new(self.weight_decay as f32, self.adam_epsilon as f32)
    }

    /// The learning-rate schedule, with cycles of `restart_period` epochs of
    /// `steps_per_epoch` optimizer steps.
    pub fn scheduler(&self, steps_per_epoch: usize) -> crate::Result<CosineWarmRestarts> {
        CosineWarmRestartsConfig::new(self.learning_rate, self.restart_period * steps_per_epoch.max(1))
            .with_min_lr(self.learning_rate * self.min_lr_fraction)
            .with_mult(self.restart_mult)
            .init()
    }
}

/// The data loss ℓ((prediction − target)/scale) of the module docs: MSE when
/// `huber_delta` is `None`, else 2 × Huber with that δ. Returns a `[1]` tensor.
pub fn data_loss(prediction: Tensor<2>, target: Tensor<2>, scale: f64, huber_delta: Option<f64>) -> Tensor<1> {
    let r = (prediction - target).div_scalar(scale);
    match huber_delta {
        None => r.powi_scalar(2).mean(),
        Some(delta) => {
            let a = r.abs();
            let q = a.clone().clamp_max(delta);
            (q.clone().powi_scalar(2) + (a - q).mul_scalar(2.0 * delta)).mean()
        }
    }
}

/// The EGNN training loss of a batch (see the module docs); `huber` selects the Huber form.
pub fn egnn_loss(model: &Egnn, batch: &GraphBatch, config: &TrainingConfig, huber: bool) -> Tensor<1> {
    let out = model.forward(batch);
    let delta = huber.then_some(config.huber_delta);
    let device = batch.edge_features.device();
    let mut loss = Tensor::<1>::zeros([1], &device);
    if let Some(t) = &batch.pair_target
        && config.pair_weight > 0.0
        && batch.num_pairs() > 0
    {
        loss =
            loss + data_loss(out.pair_force, t.clone(), batch.scaling.pair_scale, delta).mul_scalar(config.pair_weight);
    }
    if let Some(t) = &batch.force_target
        && config.force_weight > 0.0
    {
        loss = loss + data_loss(out.force, t.clone(), batch.scaling.force_scale, delta).mul_scalar(config.force_weight);
    }
    loss
}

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

/// burn's device RNG is global to the process; [`seeded_init`] holds this lock between
/// seeding it and drawing the initial weights.
static DEVICE_RNG: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// Reads every float parameter once, which draws the lazily initialised ones.
struct Materialise;

impl burn::module::ModuleVisitor for Materialise {
    fn visit_float<const D: usize>(&mut self, param: &burn::module::Param<Tensor<D>>) {
        let _ = param.val();
    }
}

/// Seeds burn's process-global device RNG with `seed`, builds the model with `init` and
/// draws all its initial weights, while no other training in the process can seed or
/// draw from that RNG. burn initialises parameters lazily, on first use, so without the
/// explicit draw here the weights would be drawn during the first forward pass, outside
/// any lock, interleaved with other threads' draws. Concurrent trainings (test threads,
/// the EGNN baseline beside the refined model, ablation jobs) thus each see only their
/// own seed. Every model initialisation in this workspace goes through here, also those
/// whose weights a checkpoint then replaces (their draws would otherwise advance the RNG
/// between another thread's seeding and drawing).
pub fn seeded_init<M: Module>(device: &Device, seed: u64, init: impl FnOnce() -> M) -> M {
    let _guard = DEVICE_RNG.lock().unwrap_or_else(|e| e.into_inner());
    device.seed(seed);
    let model = init();
    model.visit(&mut Materialise);
    model
}

/// The CPU device used for training and inference (burn's pure-Rust flex backend).
///
/// The first call also applies [`keep_freed_memory`].
pub fn device() -> Device {
    keep_freed_memory();
    Device::flex()
}

/// Makes glibc's `malloc` keep freed blocks of up to 32 MiB for reuse instead of returning
/// them to the kernel (Linux with glibc only; elsewhere, and after the first call, it does
/// nothing).
///
/// Every new flex tensor buffer is a fresh allocation (a matmul output of `[E, 64]` is
/// 7 MB at N = 1 000), and by default glibc serves blocks that size with `mmap` or trims
/// them off the heap top once freed, so each training step faulted its activations in
/// again: about 10 000 page faults per step at N = 1 000, ~10% of the step on this VM.
/// `M_MMAP_THRESHOLD` = 32 MiB (glibc's maximum) serves them from the heap and
/// `M_TRIM_THRESHOLD` = 1 GiB keeps the freed heap mapped; the price is that the process
/// keeps up to that much freed memory for reuse rather than handing it back.
pub fn keep_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    {
        static ONCE: std::sync::Once = std::sync::Once::new();
        ONCE.call_once(|| {
            unsafe extern "C" {
                fn mallopt(param: i32, value: i32) -> i32;
            }
            const M_TRIM_THRESHOLD: i32 = -1;
            const M_MMAP_THRESHOLD: i32 = -3;
            // SAFETY: mallopt only changes glibc allocator parameters; both values are in
            // the documented ranges. A zero return (rejected value) leaves the defaults.
            unsafe {
                mallopt(M_MMAP_THRESHOLD, 32 << 20);
                mallopt(M_TRIM_THRESHOLD, 1 << 30);
            }
        });
    }
}

/// Options of [`train`] beyond the configuration.
#[derive(Debug, Clone, Default)]
pub struct TrainOptions {
    /// Where to write checkpoints (none: train in memory only).
    pub checkpoint_dir: Option<PathBuf>,
    /// Continue from the checkpoint in `checkpoint_dir` when there is one.
    pub resume: bool,
}

/// Pre-built batches of a list of snapshot indices, in chunks of `batch_size`.
fn batches(
    snapshots: &[Snapshot],
    order: &[usize],
    batch_size: usize,
    scaling: &Scaling,
    device: &Device,
) -> Vec<GraphBatch> {
    order
        .chunks(batch_size)
        .map(|chunk| {
            let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
            GraphBatch::new(&refs, scaling, device)
        })
        .collect()
}

/// Mean MSE-form loss over batches (no autodiff), weighted by batch node count.
pub fn evaluate_loss(model: &Egnn, batches: &[GraphBatch], config: &TrainingConfig) -> f64 {
    let (mut total, mut weight) = (0.0, 0.0);
    for b in batches {
        let l = egnn_loss(model, b, config, false).into_scalar::<f32>() as f64;
        let w = b.num_nodes() as f64;
        total += l * w;
        weight += w;
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}

/// A deterministic permutation of `items` drawn from (seed, epoch): Fisher–Yates with
/// SplitMix64.
pub fn shuffled(items: &[usize], seed: u64, epoch: usize) -> Vec<usize> {
    let mut state = seed ^ (epoch as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ 0xD1B5_4A32_D192_ED03;
    let mut next = move || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    };
    let mut v = items.to_vec();
    for i in (1..v.len()).rev() {
        let j = (next() % (i as u64 + 1)) as usize;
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
    let validation_batches = batches(
        snapshots,
        if split.validation.is_empty() { &split.train } else { &split.validation },
        config.batch_size,
        &scaling,
        &base,
    );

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
            let batch = GraphBatch::new(&refs, &scaling, &ad);
            let loss = egnn_loss(&model, &batch, config, huber);
            let value = loss.clone().into_scalar::<f32>() as f64;
            if !value.is_finite() {
                return Err(Error::Diverged { epoch, step: state.steps, loss: value });
            }
            let mut grads = GradientsParams::from_grads(loss.backward(), &model);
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
        let validation_loss = evaluate_loss(&valid, &validation_batches, config);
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

/// A checkpoint directory (see the module docs).
#[derive(Debug, Clone)]
pub struct Checkpoint {
    /// The checkpoint directory.
    pub dir: PathBuf,
    /// The newest complete epoch folder.
    pub epoch_dir: PathBuf,
}

fn ck_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::checkpoint(path, e)
}

fn write_atomic(path: &Path, bytes: &[u8]) -> crate::Result<()> {
    let tmp = path.with_extension("tmp");
    std::fs::write(&tmp, bytes).map_err(|e| ck_err(&tmp, e))?;
    std::fs::rename(&tmp, path).map_err(|e| ck_err(path, e))
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> crate::Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| ck_err(path, e))?;
    serde_json::from_str(&text).map_err(|e| ck_err(path, e))
}

fn to_json<T: Serialize>(value: &T) -> String {
    serde_json::to_string_pretty(value).expect("plain data serialises")
}

impl Checkpoint {
    /// The newest complete checkpoint in `dir`, if any.
    pub fn latest(dir: &Path) -> crate::Result<Option<Self>> {
        let pointer = dir.join("latest");
        if !pointer.exists() {
            return Ok(None);
        }
        let name = std::fs::read_to_string(&pointer).map_err(|e| ck_err(&pointer, e))?;
        let epoch_dir = dir.join(name.trim());
        if !epoch_dir.is_dir() {
            return Err(ck_err(&pointer, format!("points at missing folder {}", epoch_dir.display())));
        }
        Ok(Some(Self { dir: dir.to_path_buf(), epoch_dir }))
    }

    /// Clears `dir` of earlier checkpoints and writes the run's fixed files.
    fn start(dir: &Path, config: &TrainingConfig, scaling: &Scaling, split: &Split) -> crate::Result<()> {
        std::fs::create_dir_all(dir).map_err(|e| ck_err(dir, e))?;
        let pointer = dir.join("latest");
        if pointer.exists() {
            std::fs::remove_file(&pointer).map_err(|e| ck_err(&pointer, e))?;
        }
        remove_epoch_dirs(dir, None)?;
        write_atomic(&dir.join("config.json"), burn::config::config_to_json(config).as_bytes())?;
        write_atomic(&dir.join("scaling.json"), to_json(scaling).as_bytes())?;
        write_atomic(&dir.join("split.json"), to_json(split).as_bytes())
    }

    fn save(
        dir: &Path,
        model: &Egnn,
        best: &Egnn,
        optim: &AdamW,
        scheduler: &CosineWarmRestarts,
        state: &TrainingState,
    ) -> crate::Result<()> {
        let name = format!("epoch-{:06}", state.epochs_done);
        let ed = dir.join(&name);
        if ed.exists() {
            std::fs::remove_dir_all(&ed).map_err(|e| ck_err(&ed, e))?;
        }
        std::fs::create_dir_all(&ed).map_err(|e| ck_err(&ed, e))?;
        let p = ed.join("model.bpk");
        model.clone().save_file(&p).map_err(|e| ck_err(&p, e))?;
        let p = ed.join("best.bpk");
        best.clone().save_file(&p).map_err(|e| ck_err(&p, e))?;
        optim.save(&ed.join("optimizer.bin"))?;
        let p = ed.join("scheduler.bpk");
        scheduler.to_record().save(&p).map_err(|e| ck_err(&p, e))?;
        write_atomic(&ed.join("state.json"), to_json(state).as_bytes())?;
        write_atomic(&dir.join("latest"), name.as_bytes())?;
        remove_epoch_dirs(dir, Some(&name))
    }

    /// The saved training configuration.
    pub fn config(&self) -> crate::Result<TrainingConfig> {
        let p = self.dir.join("config.json");
        <TrainingConfig as burn::config::Config>::load(&p).map_err(|e| ck_err(&p, e))
    }

    /// The saved scaling.
    pub fn scaling(&self) -> crate::Result<Scaling> {
        read_json(&self.dir.join("scaling.json"))
    }

    /// The saved split.
    pub fn split(&self) -> crate::Result<Split> {
        read_json(&self.dir.join("split.json"))
    }

    /// The saved training state.
    pub fn state(&self) -> crate::Result<TrainingState> {
        read_json(&self.epoch_dir.join("state.json"))
    }

    fn check_config(&self, config: &TrainingConfig) -> crate::Result<()> {
        // Only the epoch budget may change between an interrupted run and its resumption.
        let saved = self.config()?.with_epochs(0);
        let (a, b) =
            (burn::config::config_to_json(&saved), burn::config::config_to_json(&config.clone().with_epochs(0)));
        if a != b {
            return Err(ck_err(
                &self.dir.join("config.json"),
                "the saved training configuration differs from this run's (other than `epochs`); \
                 train without resume to start over",
            ));
        }
        write_atomic(&self.dir.join("config.json"), burn::config::config_to_json(config).as_bytes())
    }

    /// Loads the best-validation model for inference on `device`.
    pub fn load_best(&self, device: &Device) -> crate::Result<TrainedModel> {
        let config = self.config()?;
        let p = self.epoch_dir.join("best.bpk");
        let model =
            seeded_init(device, 0, || config.model.init(device)).try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        Ok(TrainedModel { model, scaling: self.scaling()?, config, split: self.split()?, state: self.state()? })
    }

    fn load_training(
        &self,
        template: &Egnn,
        optim: AdamW,
        mut scheduler: CosineWarmRestarts,
        base: &Device,
    ) -> crate::Result<(Egnn, AdamW, CosineWarmRestarts, Egnn, TrainingState)> {
        let p = self.epoch_dir.join("model.bpk");
        let model = template.clone().try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        let optim = optim.load(&self.epoch_dir.join("optimizer.bin"))?;
        let p = self.epoch_dir.join("scheduler.bpk");
        scheduler.load_record(LrSchedulerRecord::load(&p).map_err(|e| ck_err(&p, e))?);
        let p = self.epoch_dir.join("best.bpk");
        let config = self.config()?;
        let best = seeded_init(base, 0, || config.model.init(base)).try_load_file(&p).map_err(|e| ck_err(&p, e))?;
        Ok((model, optim, scheduler, best, self.state()?))
    }
}

fn remove_epoch_dirs(dir: &Path, keep: Option<&str>) -> crate::Result<()> {
    let entries = std::fs::read_dir(dir).map_err(|e| ck_err(dir, e))?;
    for entry in entries.flatten() {
        let name = entry.file_name().to_string_lossy().to_string();
        if name.starts_with("epoch-") && Some(name.as_str()) != keep {
            std::fs::remove_dir_all(entry.path()).map_err(|e| ck_err(&entry.path(), e))?;
        }
    }
    Ok(())
}
