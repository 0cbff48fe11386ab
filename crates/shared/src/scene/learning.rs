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
    /// Training epochs (passes over the training snapshots). Default 200.
    pub epochs: usize,
    /// Peak learning rate of AdamW. Default 3e-3.
    pub learning_rate: f64,
    /// AdamW weight decay. Default 1e-4.
    pub weight_decay: f64,
    /// Global gradient-norm clipping threshold; 0 disables clipping. Default 1.
    pub grad_clip: f64,
    /// Length of the first cosine cycle in epochs (warm restarts, doubling). Default 50.
    pub restart_period: usize,
    /// Epoch at which the data loss switches from Huber to MSE. Default 20.
    pub huber_epochs: usize,
    /// Huber transition δ, in units of the label standard deviation. Default 1.
    pub huber_delta: f64,
    /// Early-stopping patience in epochs on the validation loss; 0 disables. Default 40.
    pub patience: usize,
    /// Weight λ_phys of the physics loss. Default 0.1.
    pub lambda_phys: f64,
    /// Weight λ_topo of the topological loss; 0 computes no persistence in training.
    /// Default 0.05.
    pub lambda_topo: f64,
    /// Split rule. Default `step`.
    pub split_by: SplitBy,
    /// Fraction of snapshots for training (`split_by = "step"`). Default 0.6.
    pub train_fraction: f64,
    /// Fraction for validation; the rest is the test set. Default 0.2. With
    /// `split_by = "seed"`, 0 leaves out the validation simulation.
    pub validation_fraction: f64,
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
            lambda_topo: 0.05,
            split_by: SplitBy::Step,
            train_fraction: 0.6,
            validation_fraction: 0.2,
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
        ] {
            if v == 0 {
                return Err(Error::invalid(key, v, "must be >= 1"));
            }
        }
        for (key, v) in [("learning.learning_rate", self.learning_rate), ("learning.huber_delta", self.huber_delta)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::invalid(key, v, "must be finite and > 0"));
            }
        }
        for (key, v) in [
            ("learning.fourier_scale", self.fourier_scale),
            ("learning.weight_decay", self.weight_decay),
            ("learning.grad_clip", self.grad_clip),
            ("learning.lambda_phys", self.lambda_phys),
            ("learning.lambda_topo", self.lambda_topo),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::invalid(key, v, "must be finite and >= 0"));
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
