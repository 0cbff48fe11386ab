//! The training configuration: network sizes, AdamW, the SGDR schedule, the loss form,
//! early stopping and the seed, read from a scene's `[learning]` section, with its range
//! checks.

use burn::prelude::*;

use crate::adamw::AdamW;
use crate::error::Error;
use crate::model::EgnnConfig;
use crate::optim::{CosineWarmRestarts, CosineWarmRestartsConfig};
use crate::tile::Tiling;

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
    /// Spatial tiles for batches over `learning.max_edges_per_batch` directed edges
    /// ([`crate::tile`]); `None` (the default, and a configuration saved without it)
    /// never tiles.
    pub tiling: Option<Tiling>,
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
            .with_tiling(Some(Tiling::of(scene)))
    }

    /// Checks the values. Errors name the scene key that sets a value (`learning.width`,
    /// `learning.epochs`, ...) and the field for values no scene key sets (`batch_size`).
    pub fn validate(&self) -> crate::Result<()> {
        self.check(&ScheduleKeys::FROM_SCRATCH)
    }

    /// [`Self::validate`] with `keys` naming the epochs, the first cycle and the peak
    /// learning rate (a fine-tuning run takes them from other scene keys).
    pub fn check(&self, keys: &ScheduleKeys) -> crate::Result<()> {
        let mut sizes = vec![
            ("learning.width", self.model.width),
            ("learning.layers", self.model.layers),
            (keys.epochs, self.epochs),
            ("batch_size", self.batch_size),
            (keys.restart_period, self.restart_period),
            ("restart_mult", self.restart_mult),
        ];
        let mut positive = vec![
            (keys.learning_rate, self.learning_rate),
            ("learning.huber_delta", self.huber_delta),
            ("adam_epsilon", self.adam_epsilon),
        ];
        if let Some(t) = &self.tiling {
            sizes.push(("learning.max_edges_per_batch", t.max_edges_per_batch));
            positive.extend([("box.side", t.side), ("force.cutoff", t.cutoff)]);
        }
        Ranges {
            sizes: &sizes,
            positive: &positive,
            non_negative: &[
                ("learning.weight_decay", self.weight_decay),
                ("learning.grad_clip", self.grad_clip),
                ("pair_weight", self.pair_weight),
                ("force_weight", self.force_weight),
            ],
            fractions: &[("min_lr_fraction", self.min_lr_fraction)],
        }
        .check()
    }

    /// The AdamW optimizer of this configuration ([`AdamW`]: burn's AdamW formulas, one
    /// pass over all parameters; no per-tensor clipping: see [`crate::optim::clip_global_norm`]).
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

/// The scene keys that set a run's epochs, first cosine cycle and peak learning rate.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScheduleKeys {
    /// The key of `epochs`.
    pub epochs: &'static str,
    /// The key of `restart_period`.
    pub restart_period: &'static str,
    /// The key of `learning_rate`.
    pub learning_rate: &'static str,
}

impl ScheduleKeys {
    /// Training from a random start: `learning.epochs`, `learning.restart_period`,
    /// `learning.learning_rate`.
    pub const FROM_SCRATCH: Self = Self {
        epochs: "learning.epochs",
        restart_period: "learning.restart_period",
        learning_rate: "learning.learning_rate",
    };
    /// Fine-tuning (one cycle as long as the run): `learning.finetune_epochs` twice and
    /// `learning.finetune_learning_rate`.
    pub const FINETUNE: Self = Self {
        epochs: "learning.finetune_epochs",
        restart_period: "learning.finetune_epochs",
        learning_rate: "learning.finetune_learning_rate",
    };
}

/// Values of a training configuration grouped by the rule each obeys, each with the key
/// an error names.
#[derive(Debug, Clone, Copy)]
pub struct Ranges<'a> {
    /// Sizes and counts: at least 1.
    pub sizes: &'a [(&'static str, usize)],
    /// Rates and scales: finite and > 0.
    pub positive: &'a [(&'static str, f64)],
    /// Weights and thresholds: finite and ≥ 0.
    pub non_negative: &'a [(&'static str, f64)],
    /// Fractions: in [0, 1].
    pub fractions: &'a [(&'static str, f64)],
}

impl Ranges<'_> {
    /// The first value out of range, in the order sizes, positive, non-negative, fractions.
    pub fn check(&self) -> crate::Result<()> {
        for &(key, v) in self.sizes {
            if v == 0 {
                return Err(Error::config(key, v, "must be >= 1"));
            }
        }
        for &(key, v) in self.positive {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::config(key, v, "must be finite and > 0"));
            }
        }
        for &(key, v) in self.non_negative {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::config(key, v, "must be finite and >= 0"));
            }
        }
        for &(key, v) in self.fractions {
            if !(0.0..=1.0).contains(&v) {
                return Err(Error::config(key, v, "must be in [0, 1]"));
            }
        }
        Ok(())
    }
}
