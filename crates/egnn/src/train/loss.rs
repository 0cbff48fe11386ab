//! The training loss of a batch (see the [`super`] module docs for the formula) and the
//! validation loss over a set of batches.

use burn::prelude::*;

use super::config::TrainingConfig;
use crate::data::GraphBatch;
use crate::model::Egnn;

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
