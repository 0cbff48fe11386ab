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

use std::path::{Path, PathBuf};
use std::time::Instant;

use burn::lr_scheduler::LrScheduler;
use burn::module::Module;
use burn::optim::{AdamWConfig, GradientsParams, ModuleOptimizer};
use burn::prelude::*;
use egnn::optim::{CosineWarmRestarts, CosineWarmRestartsConfig, clip_global_norm};
use egnn::train::{data_loss, shuffled};
use egnn::{Scaling, Snapshot, Split};
use serde::{Deserialize, Serialize};
use topology::LossConfig;

use crate::batch::{PhysicsScaling, PinnBatch};
use crate::error::{Error, Result};
use crate::fourier::FourierMap;
use crate::loss::{TopoStats, physics, topo_term};
use crate::model::{Joint, JointConfig, RefinementConfig};
use crate::topo::{TopoPrior, fixed_scale_term};
use shared::scene::LossForm;
use topology::Diagram;

/// A structural penalty on the predicted force network (ablation conditions (iii)–(v);
/// definitions in [`crate::loss::structure`]). The persistent-homology term is separate
/// (`lambda_topo`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum Structure {
    /// None.
    #[default]
    None,
    /// (iii) L1 on the edge weights, with this strength.
    L1 {
        /// Weight of the penalty in the loss.
        strength: f64,
    },
    /// (iv) hard-concrete L0 gates on the edges.
    L0 {
        /// Weight of the expected-L0 penalty.
        strength: f64,
    },
    /// (v) soft modularity (DMoN) with its collapse regulariser.
    Modularity {
        /// Weight of the penalty.
        strength: f64,
    },
}

impl Structure {
    /// The penalty's weight (0 for none).
    pub fn strength(&self) -> f64 {
        match *self {
            Structure::None => 0.0,
            Structure::L1 { strength } | Structure::L0 { strength } | Structure::Modularity { strength } => strength,
        }
    }
}

/// Everything that defines a training run (saved as `config.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PinnConfig {
    /// Network sizes.
    pub model: JointConfig,
    /// Maximum epochs.
    pub epochs: usize,
    /// Snapshots per optimizer step.
    pub batch_size: usize,
    /// Peak learning rate η_max.
    pub learning_rate: f64,
    /// η_min as a fraction of η_max.
    pub min_lr_fraction: f64,
    /// AdamW decoupled weight decay.
    pub weight_decay: f64,
    /// AdamW ε.
    pub adam_epsilon: f64,
    /// Global gradient-norm threshold; 0 disables clipping.
    pub grad_clip: f64,
    /// First cosine cycle in epochs.
    pub restart_period: usize,
    /// Cycle length multiplier.
    pub restart_mult: usize,
    /// A fresh optimizer (zero moments) at each warm restart.
    pub reset_optimizer_at_restart: bool,
    /// Epochs with the Huber form of the data loss.
    pub huber_epochs: usize,
    /// Huber δ in label-scale units.
    pub huber_delta: f64,
    /// Early-stopping patience in epochs (0 disables).
    pub patience: usize,
    /// Weight of the pair-force data term.
    pub pair_weight: f64,
    /// Weight of the per-particle data term.
    pub force_weight: f64,
    /// λ_phys.
    pub lambda_phys: f64,
    /// λ_topo (0: no persistence is computed).
    pub lambda_topo: f64,
    /// ε of the topological loss.
    pub topo_epsilon: f64,
    /// Seed of weights, B, gate noise and epoch orders.
    pub seed: u64,
    /// Structural penalty (ablation only).
    #[serde(default)]
    pub structure: Structure,
    /// Compute L_topo on every k-th optimizer step only (1: every step), the cheaper
    /// topology of the speed–accuracy charts.
    #[serde(default = "one")]
    pub topo_every: usize,
    /// Form of L_topo (`topology.loss`).
    #[serde(default = "paper_form")]
    pub topo_form: LossForm,
    /// Whether this run fine-tunes a trained EGNN ([`TrainOptions::warm_start`]): the
    /// warm start itself is then the first candidate of the model selection.
    #[serde(default)]
    pub finetune: bool,
}

fn paper_form() -> LossForm {
    LossForm::Paper
}

fn one() -> usize {
    1
}

impl PinnConfig {
    /// The full model of a scene: EGNN + refinement, λ_phys and λ_topo from `[learning]`
    /// (a fixed λ_topo; `"auto"` gives the first value of `learning.lambda_grid`, the
    /// caller sweeps the grid), trained from a random start with the EGNN's schedule.
    pub fn from_scene(scene: &shared::Scene) -> Self {
        let l = &scene.learning;
        Self {
            model: JointConfig {
                width: l.width,
                layers: l.layers,
                refinement: Some(RefinementConfig {
                    fourier_features: l.fourier_features,
                    fourier_scale: l.fourier_scale,
                    width: l.pinn_width,
                    layers: 2,
                    inputs: l.refine_inputs,
                }),
                gates: false,
                communities: false,
            },
            epochs: l.epochs,
            batch_size: 4,
            learning_rate: l.learning_rate,
            min_lr_fraction: 0.01,
            weight_decay: l.weight_decay,
            adam_epsilon: 1e-8,
            grad_clip: l.grad_clip,
            restart_period: l.restart_period,
            restart_mult: 2,
            reset_optimizer_at_restart: true,
            huber_epochs: l.huber_epochs,
            huber_delta: l.huber_delta,
            patience: l.patience,
            pair_weight: 1.0,
            force_weight: 1.0,
            lambda_phys: l.lambda_phys,
            lambda_topo: l.lambda_topo.fixed().unwrap_or(l.lambda_grid[0]),
            topo_epsilon: scene.topology.epsilon,
            seed: scene.seed,
            structure: Structure::None,
            topo_every: 1,
            topo_form: scene.topology.loss,
            finetune: false,
        }
    }

    /// The fine-tuning schedule of a scene applied to `self`: `learning.finetune_epochs`
    /// epochs in one cosine cycle from `learning.finetune_learning_rate`, the MSE form of
    /// the data loss throughout, no early stop (every arm takes the same number of
    /// optimizer steps), started from a trained EGNN.
    pub fn finetuned(mut self, scene: &shared::Scene) -> Self {
        let l = &scene.learning;
        self.epochs = l.finetune_epochs;
        self.restart_period = l.finetune_epochs;
        self.learning_rate = l.finetune_learning_rate;
        self.huber_epochs = 0;
        self.patience = 0;
        self.finetune = true;
        self
    }

    /// The data-only continuation of the EGNN under the fine-tuning schedule: the control
    /// for the extra training the refined models get.
    pub fn continuation(scene: &shared::Scene) -> Self {
        Self::egnn_only(scene).finetuned(scene)
    }

    /// The EGNN-alone baseline of the same scene: no refinement, data loss only; every
    /// other setting (seed, split, optimizer, schedule) as in [`Self::from_scene`].
    pub fn egnn_only(scene: &shared::Scene) -> Self {
        let mut c = Self::from_scene(scene);
        c.model.refinement = None;
        c.lambda_phys = 0.0;
        c.lambda_topo = 0.0;
        c
    }

    /// Checks the values; errors name the key and the limit.
    pub fn validate(&self) -> Result<()> {
        let mut sizes = vec![
            ("model.width", self.model.width),
            ("model.layers", self.model.layers),
            ("epochs", self.epochs),
            ("batch_size", self.batch_size),
            ("restart_period", self.restart_period),
            ("restart_mult", self.restart_mult),
            ("topo_every", self.topo_every),
        ];
        if let Some(r) = &self.model.refinement {
            sizes.push(("model.refinement.fourier_features", r.fourier_features));
            sizes.push(("model.refinement.width", r.width));
        }
        for (key, v) in sizes {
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
            ("lambda_phys", self.lambda_phys),
            ("lambda_topo", self.lambda_topo),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(key, v, "must be finite and >= 0"));
            }
        }
        if !(0.0..=1.0).contains(&self.min_lr_fraction) {
            return Err(Error::config("min_lr_fraction", self.min_lr_fraction, "must be in [0, 1]"));
        }
        let strength = self.structure.strength();
        if !(strength.is_finite() && strength >= 0.0) {
            return Err(Error::config("structure.strength", strength, "must be finite and >= 0"));
        }
        if self.model.gates != matches!(self.structure, Structure::L0 { .. }) {
            return Err(Error::config(
                "model.gates",
                self.model.gates,
                "gates go with structure = l0 and only with it",
            ));
        }
        if self.model.communities != matches!(self.structure, Structure::Modularity { .. }) {
            return Err(Error::config(
                "model.communities",
                self.model.communities,
                "the community head goes with structure = modularity and only with it",
            ));
        }
        if !(self.topo_epsilon.is_finite() && (0.0..1.0).contains(&self.topo_epsilon)) {
            return Err(Error::config("topo_epsilon", self.topo_epsilon, "must be in [0, 1)"));
        }
        Ok(())
    }

    fn optimizer(&self) -> ModuleOptimizer {
        AdamWConfig::new().with_weight_decay(self.weight_decay as f32).with_epsilon(self.adam_epsilon as f32).init()
    }

    fn scheduler(&self, steps_per_epoch: usize) -> Result<CosineWarmRestarts> {
        Ok(CosineWarmRestartsConfig::new(self.learning_rate, self.restart_period * steps_per_epoch.max(1))
            .with_min_lr(self.learning_rate * self.min_lr_fraction)
            .with_mult(self.restart_mult)
            .init()?)
    }
}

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
    fn add(&mut self, o: &Timings) {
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

struct StepLoss {
    total: Tensor<1>,
    data: Tensor<1>,
    physics: Option<[Tensor<1>; 3]>,
    topology: Option<(Tensor<1>, TopoStats)>,
    structure: Option<Tensor<1>>,
}

/// Logistic noise log u − log(1 − u) per pair for the hard-concrete gates, a pure
/// function of (seed, step) (ChaCha8), so runs are reproducible.
fn gate_noise(seed: u64, step: usize, pairs: usize, device: &Device) -> Tensor<2> {
    use rand_chacha::ChaCha8Rng;
    use rand_chacha::rand_core::{Rng, SeedableRng};
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6A7E_0000_0000_0000);
    rng.set_stream(step as u64);
    let v: Vec<f32> = (0..pairs)
        .map(|_| {
            let u = ((rng.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
            (u.ln() - (1.0 - u).ln()) as f32
        })
        .collect();
    Tensor::<2>::from_data(TensorData::new(v, [pairs, 1]), device)
}

fn batch_loss(
    model: &Joint,
    batch: &PinnBatch,
    refs: &[&Snapshot],
    config: &PinnConfig,
    scales: &PhysicsScaling,
    topo: (Option<&TopoPrior>, &[&Diagram]),
    huber: bool,
    step: usize,
    t: &mut Timings,
) -> Result<StepLoss> {
    let g = &batch.graph;
    let device = g.edge_features.device();
    let noise = model.gate.as_ref().map(|_| gate_noise(config.seed, step, g.num_pairs(), &device));
    let (out, egnn_seconds, refinement_seconds) = model.forward_timed(g, batch.features.as_ref(), noise.as_ref());
    t.egnn += egnn_seconds;
    t.refinement += refinement_seconds;

    let delta = huber.then_some(config.huber_delta);
    let mut data = Tensor::<1>::zeros([1], &device);
    if let Some(target) = &g.pair_target
        && config.pair_weight > 0.0
        && g.num_pairs() > 0
    {
        data = data
            + data_loss(out.egnn.pair_force.clone(), target.clone(), g.scaling.pair_scale, delta)
                .mul_scalar(config.pair_weight);
    }
    if let Some(target) = &g.force_target
        && config.force_weight > 0.0
    {
        data = data
            + data_loss(out.refined.clone(), target.clone(), g.scaling.force_scale, delta)
                .mul_scalar(config.force_weight);
    }
    // Non-finite predictions stop here: the caller reports the data term as the one that
    // diverged (persistence would reject the NaN weights with a less helpful message).
    if !scalar(&data).is_finite() {
        return Ok(StepLoss { total: data.clone(), data, physics: None, topology: None, structure: None });
    }
    let mut total = data.clone();
    let mut phys = None;
    if config.lambda_phys > 0.0 {
        let terms = physics(&out, batch, scales);
        total = total + terms.total().mul_scalar(config.lambda_phys);
        let diss = terms.dissipation.clone().unwrap_or_else(|| Tensor::<1>::full([1], f32::NAN, &device));
        phys = Some([terms.momentum, terms.antisymmetry, diss]);
    }
    let (prior, truths) = topo;
    let mut topo = None;
    if config.lambda_topo > 0.0 && step.is_multiple_of(config.topo_every.max(1)) {
        let t0 = Instant::now();
        let p = g.num_pairs();
        let w = out.egnn.pair_magnitude.clone().abs().reshape([p]);
        let (value, stats) = match prior {
            Some(prior) => fixed_scale_term(w, prior, refs, &g.pair_offsets, truths)?,
            None => {
                let nodes: Vec<usize> = refs.iter().map(|s| s.num_particles()).collect();
                let pairs: Vec<&[[u32; 2]]> = refs.iter().map(|s| s.pairs.as_slice()).collect();
                let cfg = LossConfig { epsilon: config.topo_epsilon, ..LossConfig::default() };
                topo_term(w, &nodes, &pairs, &g.pair_offsets, &cfg)?
            }
        };
        t.persistence += t0.elapsed().as_secs_f64();
        t.diagrams += stats.diagrams;
        total = total + value.clone().mul_scalar(config.lambda_topo);
        topo = Some((value, stats));
    }
    let structure = match config.structure {
        Structure::None => None,
        Structure::L1 { .. } => Some(crate::loss::structure::l1(&out, batch)),
        Structure::L0 { .. } => out.log_alpha.clone().map(crate::loss::structure::l0),
        Structure::Modularity { .. } => model.communities.as_ref().map(|head| {
            let c = head.assignments(out.egnn.node_features.clone());
            crate::loss::structure::modularity(&out, c, batch)
        }),
    };
    if let Some(v) = &structure {
        total = total + v.clone().mul_scalar(config.structure.strength());
    }
    Ok(StepLoss { total, data, physics: phys, topology: topo, structure })
}

fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

/// Validation data loss (MSE form), weighted by node count; no autodiff.
pub fn evaluate(model: &Joint, batches: &[(PinnBatch, Vec<usize>)], config: &PinnConfig) -> f64 {
    let (mut total, mut weight) = (0.0, 0.0);
    for (b, _) in batches {
        let out = model.forward(&b.graph, b.features.as_ref());
        let g = &b.graph;
        let mut l = 0.0;
        if let Some(t) = &g.pair_target
            && config.pair_weight > 0.0
            && g.num_pairs() > 0
        {
            l += config.pair_weight * scalar(&data_loss(out.egnn.pair_force, t.clone(), g.scaling.pair_scale, None));
        }
        if let Some(t) = &g.force_target
            && config.force_weight > 0.0
        {
            l += config.force_weight * scalar(&data_loss(out.refined, t.clone(), g.scaling.force_scale, None));
        }
        let w = g.num_nodes() as f64;
        total += l * w;
        weight += w;
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}

fn write_json<T: Serialize>(path: &Path, value: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(value).map_err(|e| Error::checkpoint(path, e))?;
    Ok(shared::io::write_atomic(path, text.as_bytes())?)
}

fn read_json<T: serde::de::DeserializeOwned>(path: &Path) -> Result<T> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::checkpoint(path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::checkpoint(path, e))
}

fn save_best(dir: &Path, model: &Joint) -> Result<()> {
    let tmp = dir.join("best-next.bpk");
    model.clone().save_file(&tmp).map_err(|e| Error::checkpoint(&tmp, e))?;
    let path = dir.join("best.bpk");
    std::fs::rename(&tmp, &path).map_err(|e| Error::checkpoint(&path, e))
}

/// One training run in progress: scaling, model, optimizer, schedule and history. The
/// offline [`train`] and the online [`crate::online::train_online`] drive it epoch by
/// epoch.
pub(crate) struct Session<'o> {
    config: PinnConfig,
    options: &'o TrainOptions,
    base: Device,
    ad: Device,
    pub(crate) scaling: Scaling,
    scales: PhysicsScaling,
    fourier: Option<FourierMap>,
    /// Always `Some` between steps (taken for the optimizer's by-value update).
    model: Option<Joint>,
    optim: ModuleOptimizer,
    scheduler: CosineWarmRestarts,
    pub(crate) state: TrainingState,
    best: Joint,
    best_saved: bool,
    trace: Vec<StepTrace>,
    /// True diagrams of the training snapshots (`match` form), by snapshot index.
    truths: std::collections::HashMap<usize, Diagram>,
}

impl<'o> Session<'o> {
    /// Fits the scalings on `train_refs`, initialises the model from the seed and writes
    /// the checkpoint's fixed files. `steps_per_epoch` sets the schedule's cycle length.
    pub(crate) fn start(
        train_refs: &[&Snapshot],
        split: &Split,
        domain: Domain,
        config: &PinnConfig,
        options: &'o TrainOptions,
        steps_per_epoch: usize,
    ) -> Result<Self> {
        config.validate()?;
        if train_refs.is_empty() {
            return Err(Error::MissingInput("the training split is empty".into()));
        }
        if train_refs.iter().any(|s| s.force.is_none() || s.pair_force.is_none()) {
            return Err(Error::MissingInput("training snapshots need pair and per-particle force labels".into()));
        }
        let base = device();
        let ad = base.clone().autodiff();
        let scaling = match &options.warm_start {
            Some(w) => w.scaling.clone(),
            None => Scaling::fit(train_refs.iter().copied()),
        };
        let scales = PhysicsScaling::fit(train_refs.iter().copied());
        let fourier = config.model.refinement.as_ref().map(|r| {
            FourierMap::fit_inputs(
                train_refs.iter().copied(),
                domain.side,
                domain.fluid,
                r.inputs,
                r.fourier_features,
                r.fourier_scale,
                config.seed,
            )
        });
        let features = fourier.as_ref().map_or(0, FourierMap::outputs);
        let mut model = egnn::train::seeded_init(&ad, config.seed, || config.model.init(features, &ad));
        if let Some(w) = &options.warm_start {
            if w.sizes != (config.model.width, config.model.layers) {
                return Err(Error::config(
                    "model.width, model.layers",
                    format!("{}, {}", config.model.width, config.model.layers),
                    format!("must match the warm-start EGNN's {}, {}", w.sizes.0, w.sizes.1),
                ));
            }
            model.egnn = w.egnn.clone().fork(&ad).train();
        }
        let topo_prior = if config.lambda_topo > 0.0 && config.topo_form != LossForm::Paper {
            Some(TopoPrior::fit(config.topo_form, train_refs, config.topo_epsilon)?)
        } else {
            None
        };
        let state = TrainingState {
            epochs_done: 0,
            steps: 0,
            best_validation_loss: f64::INFINITY,
            best_epoch: 0,
            stopped_early: false,
            timings: Timings::default(),
            label_dissipation: crate::loss::ground_truth_dissipation(train_refs, scaling.force_scale, &scales),
            start_validation_loss: None,
            best_is_start: false,
            topo_prior,
            history: Vec::new(),
        };
        if let Some(dir) = &options.checkpoint_dir {
            std::fs::create_dir_all(dir).map_err(|e| Error::checkpoint(dir, e))?;
            for stale in ["best.bpk", "state.json"] {
                let p = dir.join(stale);
                if p.exists() {
                    std::fs::remove_file(&p).map_err(|e| Error::checkpoint(&p, e))?;
                }
            }
            write_json(&dir.join("config.json"), config)?;
            write_json(&dir.join("scaling.json"), &scaling)?;
            write_json(&dir.join("physics.json"), &scales)?;
            write_json(&dir.join("fourier.json"), &fourier)?;
            write_json(&dir.join("split.json"), split)?;
        }
        Ok(Self {
            config: config.clone(),
            options,
            optim: config.optimizer(),
            scheduler: config.scheduler(steps_per_epoch)?,
            best: model.valid(),
            model: Some(model),
            base,
            ad,
            scaling,
            scales,
            fourier,
            state,
            best_saved: false,
            trace: Vec::new(),
            truths: std::collections::HashMap::new(),
        })
    }

    /// For a fine-tuning run: the warm start is the first candidate of the selection (its
    /// validation loss is recorded and its weights saved as `best.bpk`).
    pub(crate) fn select_start(&mut self, validation: &[(PinnBatch, Vec<usize>)]) -> Result<()> {
        if !self.config.finetune {
            return Ok(());
        }
        let valid = self.model().valid();
        let loss = evaluate(&valid, validation, &self.config);
        if !loss.is_finite() {
            return Err(self.diverged("validation", loss));
        }
        self.state.start_validation_loss = Some(loss);
        self.keep_best(valid, loss, 0, true)
    }

    /// Makes `valid` the selected weights (validation loss `loss`, from `epoch`, or the
    /// warm start) and saves them as `best.bpk`.
    fn keep_best(&mut self, valid: Joint, loss: f64, epoch: usize, is_start: bool) -> Result<()> {
        self.state.best_validation_loss = loss;
        self.state.best_epoch = epoch;
        self.state.best_is_start = is_start;
        self.best = valid;
        if let Some(dir) = &self.options.checkpoint_dir {
            save_best(dir, &self.best)?;
            self.best_saved = true;
        }
        Ok(())
    }

    fn model(&self) -> &Joint {
        self.model.as_ref().expect("the model is present between steps")
    }

    /// Forgets the best validation loss (the validation set changed, so old losses do not
    /// compare): the next epoch's model becomes the best, and patience restarts.
    pub(crate) fn reset_selection(&mut self) {
        self.state.best_validation_loss = f64::INFINITY;
        self.state.best_epoch = self.state.epochs_done;
    }

    /// True while epochs remain and early stopping has not fired.
    pub(crate) fn running(&self) -> bool {
        self.state.epochs_done < self.config.epochs && !self.state.stopped_early
    }

    /// Validation batches of `idx` (no autodiff).
    pub(crate) fn batches(&self, snapshots: &[Snapshot], idx: &[usize]) -> Vec<(PinnBatch, Vec<usize>)> {
        idx.chunks(self.config.batch_size)
            .map(|c| {
                let refs: Vec<&Snapshot> = c.iter().map(|&i| &snapshots[i]).collect();
                (PinnBatch::new(&refs, &self.scaling, self.fourier.as_ref(), &self.base), c.to_vec())
            })
            .collect()
    }

    fn diverged(&self, term: &'static str, value: f64) -> Error {
        Error::Diverged {
            epoch: self.state.epochs_done,
            step: self.state.steps,
            term,
            value,
            best_epoch: self.state.best_epoch,
            kept: if self.best_saved { self.options.checkpoint_dir.clone() } else { None },
        }
    }

    /// One epoch over `train` (indices into `snapshots`), then validation on
    /// `validation`, model selection, early stopping and `state.json`.
    pub(crate) fn epoch(
        &mut self,
        snapshots: &[Snapshot],
        train: &[usize],
        validation: &[(PinnBatch, Vec<usize>)],
    ) -> Result<EpochReport> {
        let config = self.config.clone();
        let epoch = self.state.epochs_done;
        let huber = epoch < config.huber_epochs;
        let mut t = Timings::default();
        let order = shuffled(train, config.seed, epoch);
        let steps = order.len().div_ceil(config.batch_size).max(1);
        let mut sums = [0.0f64; 7];
        let mut topo_steps = 0usize;
        let (mut norm_sum, mut lr, mut reset) = (0.0, 0.0, false);
        for chunk in order.chunks(config.batch_size) {
            let t0 = Instant::now();
            let refs: Vec<&Snapshot> = chunk.iter().map(|&i| &snapshots[i]).collect();
            let batch = PinnBatch::new(&refs, &self.scaling, self.fourier.as_ref(), &self.ad);
            t.batches += t0.elapsed().as_secs_f64();
            let prior = self.state.topo_prior.clone();
            if let Some(p) = prior.as_ref().filter(|p| p.form == LossForm::Match) {
                for &i in chunk {
                    if let std::collections::hash_map::Entry::Vacant(e) = self.truths.entry(i) {
                        e.insert(p.truth_diagram(&snapshots[i])?);
                    }
                }
            }
            let truths: Vec<&Diagram> = chunk.iter().filter_map(|i| self.truths.get(i)).collect();
            let loss = batch_loss(
                self.model(),
                &batch,
                &refs,
                &config,
                &self.scales,
                (prior.as_ref(), &truths),
                huber,
                self.state.steps,
                &mut t,
            )?;
            let t0 = Instant::now();
            let value = scalar(&loss.total);
            let data = scalar(&loss.data);
            let phys = loss.physics.as_ref().map(|p| [scalar(&p[0]), scalar(&p[1]), scalar(&p[2])]);
            let topo = loss.topology.as_ref().map(|(v, _)| scalar(v));
            let penalty = loss.structure.as_ref().map(scalar);
            for (term, v) in [("data", Some(data)), ("topology", topo), ("structure", penalty), ("loss", Some(value))] {
                if let Some(v) = v
                    && !v.is_finite()
                {
                    return Err(self.diverged(term, v));
                }
            }
            if let Some(p) = phys
                && !(p[0].is_finite() && p[1].is_finite())
            {
                return Err(self.diverged("physics", p[0] + p[1]));
            }
            let grads = loss.total.backward();
            let mut grads = GradientsParams::from_grads(grads, self.model());
            t.backward += t0.elapsed().as_secs_f64();
            let t0 = Instant::now();
            let norm = clip_global_norm(self.model(), &mut grads, config.grad_clip);
            if !norm.is_finite() {
                return Err(self.diverged("grad_norm", norm));
            }
            lr = self.scheduler.step();
            let restarted = self.scheduler.restarted();
            if restarted && config.reset_optimizer_at_restart {
                self.optim = config.optimizer();
                reset = true;
            }
            if self.options.trace_steps {
                self.trace.push(StepTrace {
                    epoch,
                    step: self.state.steps,
                    learning_rate: lr,
                    restarted,
                    optimizer_states: self.optim.to_record().len(),
                });
            }
            let model = self.model.take().expect("the model is present between steps");
            self.model = Some(self.optim.step(lr, model, grads));
            t.optimizer += t0.elapsed().as_secs_f64();
            sums[0] += value;
            sums[1] += data;
            if let Some(p) = phys {
                sums[2] += p[0];
                sums[3] += p[1];
                sums[4] += p[2];
            }
            if let Some(v) = topo {
                sums[5] += v;
                topo_steps += 1;
            }
            if let Some(v) = penalty {
                sums[6] += v;
            }
            norm_sum += norm;
            self.state.steps += 1;
        }
        let t0 = Instant::now();
        let valid = self.model().valid();
        let validation_loss = evaluate(&valid, validation, &config);
        t.validation += t0.elapsed().as_secs_f64();
        if !validation_loss.is_finite() {
            return Err(self.diverged("validation", validation_loss));
        }
        if validation_loss < self.state.best_validation_loss {
            self.keep_best(valid, validation_loss, epoch, false)?;
        } else if config.patience > 0 && epoch - self.state.best_epoch >= config.patience {
            self.state.stopped_early = true;
        }
        let k = steps as f64;
        let report = EpochReport {
            epoch,
            loss_form: if huber { "huber" } else { "mse" }.into(),
            train_loss: sums[0] / k,
            data: sums[1] / k,
            momentum: (config.lambda_phys > 0.0).then_some(sums[2] / k),
            antisymmetry: (config.lambda_phys > 0.0).then_some(sums[3] / k),
            dissipation: (config.lambda_phys > 0.0 && sums[4].is_finite()).then_some(sums[4] / k),
            topology: (topo_steps > 0).then(|| sums[5] / topo_steps as f64),
            structure: (config.structure != Structure::None).then_some(sums[6] / k),
            validation_loss,
            learning_rate: lr,
            grad_norm: norm_sum / k,
            optimizer_reset: reset,
            best_validation_loss: self.state.best_validation_loss,
            best_epoch: self.state.best_epoch,
            timings: t,
        };
        self.state.timings.add(&t);
        self.state.history.push(report.clone());
        self.state.epochs_done += 1;
        if let Some(dir) = &self.options.checkpoint_dir {
            write_json(&dir.join("state.json"), &self.state)?;
        }
        Ok(report)
    }

    /// The trained model (best validation weights).
    pub(crate) fn finish(self, split: &Split) -> Trained {
        Trained {
            model: self.best,
            config: self.config,
            scaling: self.scaling,
            physics: self.scales,
            fourier: self.fourier,
            split: split.clone(),
            state: self.state,
            trace: self.trace,
        }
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
    let mut session = Session::start(&train_refs, split, domain, config, options, steps_per_epoch)?;
    let validation_idx = if split.validation.is_empty() { &split.train } else { &split.validation };
    let validation = session.batches(snapshots, validation_idx);
    session.select_start(&validation)?;
    while session.running() {
        let report = session.epoch(snapshots, &split.train, &validation)?;
        progress(&report);
    }
    Ok(session.finish(split))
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
    let session = Session::start(&train_refs, split, domain, config, &options, 1)?;
    Ok(session.finish(split))
}

/// Loads a trained model from its checkpoint directory.
pub fn load(dir: &Path) -> Result<Trained> {
    let config: PinnConfig = read_json(&dir.join("config.json"))?;
    let scaling: Scaling = read_json(&dir.join("scaling.json"))?;
    let physics: PhysicsScaling = read_json(&dir.join("physics.json"))?;
    let fourier: Option<FourierMap> = read_json(&dir.join("fourier.json"))?;
    let split: Split = read_json(&dir.join("split.json"))?;
    let state: TrainingState = read_json(&dir.join("state.json"))?;
    let features = fourier.as_ref().map_or(0, FourierMap::outputs);
    let path = dir.join("best.bpk");
    let device = device();
    let model = egnn::train::seeded_init(&device, 0, || config.model.init(features, &device))
        .try_load_file(&path)
        .map_err(|e| Error::checkpoint(&path, e))?;
    Ok(Trained { model, config, scaling, physics, fourier, split, state, trace: Vec::new() })
}
