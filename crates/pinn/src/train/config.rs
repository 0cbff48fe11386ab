//! The joint model's training configuration: network sizes, the optimizer and schedule,
//! the loss weights and forms, the structural penalty of the ablation, and its range
//! checks. [`PinnConfig::from_scene`] reads a scene's `[learning]` and `[topology]`;
//! [`PinnConfig::finetuned`] applies the fine-tuning schedule.

use burn::optim::{AdamWConfig, ModuleOptimizer};
use egnn::EgnnConfig;
use egnn::optim::CosineWarmRestarts;
use egnn::tile::Tiling;
use egnn::train::{Ranges, ScheduleKeys, TrainingConfig};
use serde::{Deserialize, Serialize};
use shared::scene::LossForm;

use crate::error::{Error, Result};
use crate::model::{JointConfig, RefinementConfig};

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
    /// Whether this run fine-tunes a trained EGNN ([`super::TrainOptions::warm_start`]): the
    /// warm start itself is then the first candidate of the model selection.
    #[serde(default)]
    pub finetune: bool,
    /// Spatial tiles for batches over `learning.max_edges_per_batch` directed edges
    /// ([`egnn::tile`]; local terms only: see the [`super`] module docs). `None` (a
    /// configuration saved without it) never tiles.
    #[serde(default)]
    pub tiling: Option<Tiling>,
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
            tiling: Some(Tiling::of(scene)),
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

    /// Checks the values. Errors name the scene key that sets a value
    /// (`learning.width`, `learning.finetune_epochs` for a fine-tuning run, ...) and the
    /// field for values no scene key sets (`batch_size`, `structure.strength`).
    pub fn validate(&self) -> Result<()> {
        let keys = if self.finetune { ScheduleKeys::FINETUNE } else { ScheduleKeys::FROM_SCRATCH };
        self.egnn_training().check(&keys)?;
        let mut sizes = vec![("topo_every", self.topo_every)];
        if let Some(r) = &self.model.refinement {
            sizes.push(("learning.fourier_features", r.fourier_features));
            sizes.push(("learning.pinn_width", r.width));
        }
        Ranges {
            sizes: &sizes,
            positive: &[],
            non_negative: &[("learning.lambda_phys", self.lambda_phys), ("learning.lambda_topo", self.lambda_topo)],
            fractions: &[],
        }
        .check()?;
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
            return Err(Error::config("topology.epsilon", self.topo_epsilon, "must be in [0, 1)"));
        }
        Ok(())
    }

    /// The first configured term that needs whole snapshots (the key that sets it and its
    /// value), so cannot be taken in spatial tiles: λ_phys (momentum balance per
    /// snapshot), λ_topo (persistence of the whole graph), the edge gates (their noise is
    /// drawn per pair of the whole batch) or a structural penalty (a function of the whole
    /// graph).
    pub fn whole_snapshot_term(&self) -> Option<(&'static str, String)> {
        if self.lambda_phys > 0.0 {
            Some(("learning.lambda_phys", self.lambda_phys.to_string()))
        } else if self.lambda_topo > 0.0 {
            Some(("learning.lambda_topo", self.lambda_topo.to_string()))
        } else if self.model.gates {
            Some(("model.gates", "true".into()))
        } else if self.structure.strength() > 0.0 {
            Some(("structure.strength", self.structure.strength().to_string()))
        } else {
            None
        }
    }

    pub(super) fn optimizer(&self) -> ModuleOptimizer {
        AdamWConfig::new().with_weight_decay(self.weight_decay as f32).with_epsilon(self.adam_epsilon as f32).init()
    }

    pub(super) fn scheduler(&self, steps_per_epoch: usize) -> Result<CosineWarmRestarts> {
        Ok(self.egnn_training().scheduler(steps_per_epoch)?)
    }

    /// The settings this run shares with an EGNN training run, as the egnn crate's
    /// configuration (whose checks and schedule apply to them unchanged).
    fn egnn_training(&self) -> TrainingConfig {
        TrainingConfig {
            model: EgnnConfig::new().with_width(self.model.width).with_layers(self.model.layers),
            epochs: self.epochs,
            batch_size: self.batch_size,
            learning_rate: self.learning_rate,
            min_lr_fraction: self.min_lr_fraction,
            weight_decay: self.weight_decay,
            adam_epsilon: self.adam_epsilon,
            grad_clip: self.grad_clip,
            restart_period: self.restart_period,
            restart_mult: self.restart_mult,
            reset_optimizer_at_restart: self.reset_optimizer_at_restart,
            huber_epochs: self.huber_epochs,
            huber_delta: self.huber_delta,
            patience: self.patience,
            pair_weight: self.pair_weight,
            force_weight: self.force_weight,
            seed: self.seed,
            tiling: self.tiling,
        }
    }
}
