//! `[learning]`: the EGNN, the refinement network and their training.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// How recorded data are split into train, validation and test sets.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SplitBy {
    /// Consecutive blocks of recorded steps: the first `train` fraction, then
    /// validation, then test (no snapshot appears in two sets).
    Step,
    /// Independent simulations, one per set: the run's own (seed `seed`) for training,
    /// seed + 1 for validation (none when `validation_fraction` is 0) and seed + 2 for
    /// test, each in `<run>/seeds/<seed>` (`shared::stage::seed_runs`). The fractions
    /// do not apply.
    Seed,
}

/// λ_topo: a fixed weight, or `"auto"`: every value of `learning.lambda_grid` is trained
/// from the same warm start and the one with the lowest validation data MSE is kept
/// (ties to the smaller λ); the test split is evaluated once, for that λ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LambdaTopo {
    /// This weight (0: no persistence is computed in training).
    Fixed(f64),
    /// Chosen on the validation split from `learning.lambda_grid`.
    Auto,
}

impl LambdaTopo {
    /// The fixed value, `None` for `"auto"`.
    pub fn fixed(self) -> Option<f64> {
        match self {
            LambdaTopo::Fixed(v) => Some(v),
            LambdaTopo::Auto => None,
        }
    }
}

impl std::fmt::Display for LambdaTopo {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LambdaTopo::Fixed(v) => write!(f, "{v}"),
            LambdaTopo::Auto => f.write_str("auto"),
        }
    }
}

impl Serialize for LambdaTopo {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        match self {
            LambdaTopo::Fixed(v) => s.serialize_f64(*v),
            LambdaTopo::Auto => s.serialize_str("auto"),
        }
    }
}

impl<'de> Deserialize<'de> for LambdaTopo {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        struct V;
        impl serde::de::Visitor<'_> for V {
            type Value = LambdaTopo;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number >= 0 or \"auto\"")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<LambdaTopo, E> {
                Ok(LambdaTopo::Fixed(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<LambdaTopo, E> {
                Ok(LambdaTopo::Fixed(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<LambdaTopo, E> {
                Ok(LambdaTopo::Fixed(v as f64))
            }
            fn visit_str<E: serde::de::Error>(self, v: &str) -> std::result::Result<LambdaTopo, E> {
                if v == "auto" {
                    Ok(LambdaTopo::Auto)
                } else {
                    Err(E::invalid_value(serde::de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// The refinement network's inputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RefineInputs {
    /// The study's (x, y, θ, σxx, σxy), output in the lab frame.
    Paper,
    /// θ and σ·e in the particle's frame (e·σe, e⊥·σe), no absolute position; the
    /// output is taken in the particle's frame (along e and e⊥) and rotated back.
    Local,
}

/// Network sizes, optimiser and schedule.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LearningConfig {
    /// Hidden width of the EGNN. Default 64.
    pub width: usize,
    /// Number of EGNN message-passing layers. Default 3 (the study's).
    pub layers: usize,
    /// Number of Fourier frequencies of the refinement network. Default 64.
    pub fourier_features: usize,
    /// Standard deviation of the fixed Gaussian Fourier matrix B. Default 1.
    pub fourier_scale: f64,
    /// Hidden width of the refinement MLP. Default 64.
    pub pinn_width: usize,
    /// Maximum epochs (passes over the training snapshots) of the first stage, the EGNN
    /// trained alone to convergence. Default 200.
    pub epochs: usize,
    /// Peak learning rate of AdamW in the first stage. Default 3e-3.
    pub learning_rate: f64,
    /// AdamW weight decay. Default 1e-4.
    pub weight_decay: f64,
    /// Global gradient-norm clipping threshold; 0 disables clipping. Default 1.
    pub grad_clip: f64,
    /// Length of the first cosine cycle of the first stage in epochs (warm restarts,
    /// doubling). Default 50.
    pub restart_period: usize,
    /// Epoch at which the first stage's data loss switches from Huber to MSE (fine-tuning
    /// uses MSE throughout). Default 20.
    pub huber_epochs: usize,
    /// Huber transition δ, in units of the label standard deviation. Default 1.
    pub huber_delta: f64,
    /// Early-stopping patience of the first stage in epochs on the validation loss; 0
    /// disables (fine-tuning never stops early). Default 40.
    pub patience: usize,
    /// Weight λ_phys of the physics loss. Default 0.1.
    pub lambda_phys: f64,
    /// Weight λ_topo of the topological loss, or `"auto"` ([`LambdaTopo`]); 0 computes
    /// no persistence in training. Default `"auto"`.
    pub lambda_topo: LambdaTopo,
    /// The λ_topo values `"auto"` tries (0 included). Default [0, 0.01, 0.05, 0.1, 0.5].
    pub lambda_grid: Vec<f64>,
    /// Fine-tuning epochs of every refined model, started from the converged EGNN: one
    /// cosine cycle from `finetune_learning_rate` down, no early stop. Default 40.
    pub finetune_epochs: usize,
    /// Peak learning rate of the fine-tuning cycle. Default 1e-3.
    pub finetune_learning_rate: f64,
    /// Inputs of the refinement network ([`RefineInputs`]). Default `local`.
    pub refine_inputs: RefineInputs,
    /// Split rule. Default `step`.
    pub split_by: SplitBy,
    /// Fraction of snapshots for training (`split_by = "step"`). Default 0.6.
    pub train_fraction: f64,
    /// Fraction for validation; the rest is the test set. Default 0.2. With
    /// `split_by = "seed"`, 0 leaves out the validation simulation.
    pub validation_fraction: f64,
    /// Most directed edges one training step builds its graph over. A batch with more
    /// trains in spatial tiles: cells of the periodic box with a halo of `force.cutoff` ×
    /// `layers`, the loss taken on each tile's interior, the tiles' gradients summed into
    /// one optimizer step; peak memory follows this number, not N. Default 500000.
    pub max_edges_per_batch: usize,
    /// Use a trained model instead of training one: an embedded scene's name or a scene
    /// file (its run directory beside this one, `<out>/../<name>`, trained there first when
    /// it has no model yet) or a checkpoint directory (`<run>/pinn/<label>`). The learning
    /// stage then only predicts. Default none (train).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub transfer_from: Option<String>,
}

impl Default for LearningConfig {
    fn default() -> Self {
        Self {
            width: 64,
            layers: 3,
            fourier_features: 64,
            fourier_scale: 1.0,
            pinn_width: 64,
            epochs: 200,
            learning_rate: 3e-3,
            weight_decay: 1e-4,
            grad_clip: 1.0,
            restart_period: 50,
            huber_epochs: 20,
            huber_delta: 1.0,
            patience: 40,
            lambda_phys: 0.1,
            lambda_topo: LambdaTopo::Auto,
            lambda_grid: vec![0.0, 0.01, 0.05, 0.1, 0.5],
            finetune_epochs: 40,
            finetune_learning_rate: 1e-3,
            refine_inputs: RefineInputs::Local,
            split_by: SplitBy::Step,
            train_fraction: 0.6,
            validation_fraction: 0.2,
            max_edges_per_batch: 500_000,
            transfer_from: None,
        }
    }
}

impl LearningConfig {
    /// Checks sizes, rates and fractions.
    pub fn validate(&self) -> Result<()> {
        for (key, v) in [
            ("learning.width", self.width),
            ("learning.layers", self.layers),
            ("learning.fourier_features", self.fourier_features),
            ("learning.pinn_width", self.pinn_width),
            ("learning.epochs", self.epochs),
            ("learning.restart_period", self.restart_period),
            ("learning.finetune_epochs", self.finetune_epochs),
            ("learning.max_edges_per_batch", self.max_edges_per_batch),
        ] {
            if v == 0 {
                return Err(Error::invalid(key, v, "must be >= 1"));
            }
        }
        for (key, v) in [
            ("learning.learning_rate", self.learning_rate),
            ("learning.huber_delta", self.huber_delta),
            ("learning.finetune_learning_rate", self.finetune_learning_rate),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(key, v, "must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("learning.fourier_scale", self.fourier_scale),
            ("learning.weight_decay", self.weight_decay),
            ("learning.grad_clip", self.grad_clip),
            ("learning.lambda_phys", self.lambda_phys),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(key, v, "must be finite and >= 0"));
            }
        }
        if let LambdaTopo::Fixed(v) = self.lambda_topo
            && !(v.is_finite() && v >= 0.0)
        {
            return Err(Error::invalid("learning.lambda_topo", v, "must be finite and >= 0, or \"auto\""));
        }
        if let Some(t) = &self.transfer_from
            && t.trim().is_empty()
        {
            return Err(Error::invalid(
                "learning.transfer_from",
                "\"\"",
                "must name a scene or a checkpoint directory",
            ));
        }
        if self.lambda_grid.is_empty() {
            return Err(Error::invalid("learning.lambda_grid", "[]", "must hold at least one value"));
        }
        for (k, v) in self.lambda_grid.iter().enumerate() {
            if !(v.is_finite() && *v >= 0.0) {
                return Err(Error::invalid(format!("learning.lambda_grid[{k}]"), v, "must be finite and >= 0"));
            }
            if self.lambda_grid[..k].contains(v) {
                return Err(Error::invalid(format!("learning.lambda_grid[{k}]"), v, "repeats an earlier value"));
            }
        }
        if !(self.train_fraction > 0.0 && self.train_fraction < 1.0) {
            return Err(Error::invalid("learning.train_fraction", self.train_fraction, "must be in (0, 1)"));
        }
        if !(self.validation_fraction >= 0.0 && self.train_fraction + self.validation_fraction < 1.0) {
            return Err(Error::invalid(
                "learning.validation_fraction",
                self.validation_fraction,
                "must be >= 0 and leave a test set (train_fraction + validation_fraction < 1)",
            ));
        }
        Ok(())
    }
}
