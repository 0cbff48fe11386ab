//! The training loss of a batch (see the [`super`] module docs for the formula) and the
//! validation loss over a set of batches. On a tile of a larger batch ([`crate::tile`])
//! each term is taken on the tile's interior rows and divided by the untiled batch's
//! element count, so the tiles' losses sum to the untiled loss.

use burn::prelude::*;

use super::config::TrainingConfig;
use crate::data::GraphBatch;
use crate::model::Egnn;

/// ℓ per element of the scaled residual r: r² (MSE) or q² + 2δ(|r| − q), q = min(|r|, δ).
fn elementwise(r: Tensor<2>, huber_delta: Option<f64>) -> Tensor<2> {
    match huber_delta {
        None => r.powi_scalar(2),
        Some(delta) => {
            let a = r.abs();
            let q = a.clone().clamp_max(delta);
            q.clone().powi_scalar(2) + (a - q).mul_scalar(2.0 * delta)
        }
    }
}

/// The data loss ℓ((prediction − target)/scale) of the module docs: MSE when
/// `huber_delta` is `None`, else 2 × Huber with that δ. Returns a `[1]` tensor.
pub fn data_loss(prediction: Tensor<2>, target: Tensor<2>, scale: f64, huber_delta: Option<f64>) -> Tensor<1> {
    elementwise((prediction - target).div_scalar(scale), huber_delta).mean()
}

/// [`data_loss`] on the rows `rows` only, summed and divided by `count` rows (times the
/// columns) instead of the rows taken: a tile's share of the data loss of an untiled batch
/// of `count` rows. Returns a `[1]` tensor.
pub fn interior_data_loss(
    prediction: Tensor<2>,
    target: Tensor<2>,
    scale: f64,
    huber_delta: Option<f64>,
    rows: Tensor<1, Int>,
    count: usize,
) -> Tensor<1> {
    let columns = prediction.dims()[1];
    let r = (prediction.select(0, rows.clone()) - target.select(0, rows)).div_scalar(scale);
    elementwise(r, huber_delta).sum().div_scalar((count * columns) as f64)
}

/// The pair term ℓ((f̂ − f)/s_pair) of `batch` for the predicted pair forces `prediction`
/// `[P, 2]` and the labels `target`: [`data_loss`] on a whole batch, [`interior_data_loss`]
/// on a tile; `None` when there is no pair to take it on.
pub fn pair_term(
    batch: &GraphBatch,
    prediction: Tensor<2>,
    target: Tensor<2>,
    huber_delta: Option<f64>,
) -> Option<Tensor<1>> {
    let scale = batch.scaling.pair_scale;
    match &batch.interior {
        None => (batch.num_pairs() > 0).then(|| data_loss(prediction, target, scale, huber_delta)),
        Some(i) => (i.num_pairs > 0)
            .then(|| interior_data_loss(prediction, target, scale, huber_delta, i.pairs.clone(), i.batch_pairs)),
    }
}

/// The per-particle term ℓ((F̂ − F)/s_force) of `batch` for the predicted forces
/// `prediction` `[N, 2]`, as [`pair_term`]; `None` when there is no node to take it on.
pub fn force_term(
    batch: &GraphBatch,
    prediction: Tensor<2>,
    target: Tensor<2>,
    huber_delta: Option<f64>,
) -> Option<Tensor<1>> {
    let scale = batch.scaling.force_scale;
    match &batch.interior {
        None => Some(data_loss(prediction, target, scale, huber_delta)),
        Some(i) => (i.num_nodes > 0)
            .then(|| interior_data_loss(prediction, target, scale, huber_delta, i.nodes.clone(), i.batch_nodes)),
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
        && let Some(term) = pair_term(batch, out.pair_force, t.clone(), delta)
    {
        loss = loss + term.mul_scalar(config.pair_weight);
    }
    if let Some(t) = &batch.force_target
        && config.force_weight > 0.0
        && let Some(term) = force_term(batch, out.force, t.clone(), delta)
    {
        loss = loss + term.mul_scalar(config.force_weight);
    }
    loss
}

/// Mean MSE-form loss over batches (no autodiff), weighted by batch node count. A tile
/// counts with the untiled batch's node count and weighs its interior nodes, so the tiles
/// of a batch together count as that batch.
pub fn evaluate_loss(model: &Egnn, batches: &[GraphBatch], config: &TrainingConfig) -> f64 {
    let (mut total, mut weight) = (0.0, 0.0);
    for b in batches {
        let l = egnn_loss(model, b, config, false).into_scalar::<f32>() as f64;
        let (w, share) = match &b.interior {
            None => (b.num_nodes() as f64, b.num_nodes() as f64),
            Some(i) => (i.batch_nodes as f64, i.num_nodes as f64),
        };
        total += l * w;
        weight += share;
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}
