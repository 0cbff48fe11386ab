//! The training objective of one step, L = L_data + λ_phys L_phys + λ_topo L_topo + s L_struct
//! (see the [`super`] module docs), assembled from the data loss and the terms of
//! [`crate::loss`] and [`crate::topo`], the data objective of a batch in spatial tiles
//! ([`data_gradients`]), and the validation data loss.

use std::time::Instant;

use burn::optim::{GradientsAccumulator, GradientsParams};
use burn::prelude::*;
use egnn::tile::Layout;
use egnn::train::{force_term, pair_term};
use egnn::{GraphBatch, Scaling, Snapshot};
use topology::{Diagram, LossConfig};

use super::Timings;
use super::config::{PinnConfig, Structure};
use crate::batch::{PhysicsScaling, PinnBatch};
use crate::error::Result;
use crate::fourier::FourierMap;
use crate::loss::{TopoStats, physics, topo_term};
use crate::model::{Joint, JointOutput};
use crate::topo::{TopoPrior, fixed_scale_term};

/// The loss of one step and its terms (`[1]` tensors on the autodiff device); a term is
/// `None` where the configuration leaves it out.
pub(super) struct StepLoss {
    /// L.
    pub(super) total: Tensor<1>,
    /// L_data.
    pub(super) data: Tensor<1>,
    /// L_mom, L_anti, L_diss (NaN without recorded drift).
    pub(super) physics: Option<[Tensor<1>; 3]>,
    /// L_topo and its bar counts.
    pub(super) topology: Option<(Tensor<1>, TopoStats)>,
    /// The structural penalty.
    pub(super) structure: Option<Tensor<1>>,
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

/// The loss of optimizer step `step` on `batch` (the snapshots `refs`), with the Huber
/// form of the data loss when `huber`; adds the forward and persistence times to `t`.
pub(super) fn batch_loss(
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

    let data = data_term(&out, g, config, huber.then_some(config.huber_delta));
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

/// L_data = w_pair ℓ(pair) + w_force ℓ(refined force) of a forward pass on `g` (on a tile:
/// its interior's share of the untiled batch's L_data).
fn data_term(out: &JointOutput, g: &GraphBatch, config: &PinnConfig, delta: Option<f64>) -> Tensor<1> {
    let mut data = Tensor::<1>::zeros([1], &g.edge_features.device());
    if let Some(target) = &g.pair_target
        && config.pair_weight > 0.0
        && let Some(term) = pair_term(g, out.egnn.pair_force.clone(), target.clone(), delta)
    {
        data = data + term.mul_scalar(config.pair_weight);
    }
    if let Some(target) = &g.force_target
        && config.force_weight > 0.0
        && let Some(term) = force_term(g, out.refined.clone(), target.clone(), delta)
    {
        data = data + term.mul_scalar(config.force_weight);
    }
    data
}

/// L_data of the batch `refs` (Huber form when `huber`) and its gradients with respect to
/// `model`'s parameters, as an optimizer step takes them for a batch in tiles: without
/// `layout` one graph of the whole batch; with it each tile of the layout in turn
/// ([`PinnBatch::tile`]), its interior's share of L_data backpropagated and the gradients
/// summed, which equals the untiled value and gradients up to summation order. The terms
/// that need whole snapshots ([`PinnConfig::whole_snapshot_term`]) are not part of it, and
/// gates are deterministic. The tiles of a model that is the EGNN alone take egnn's
/// burn-free backward pass ([`egnn::backprop`]). Adds the batch, forward and backward
/// times to `t`.
pub fn data_gradients(
    model: &Joint,
    refs: &[&Snapshot],
    layout: Option<&Layout>,
    scaling: &Scaling,
    fourier: Option<&FourierMap>,
    config: &PinnConfig,
    huber: bool,
    device: &Device,
    t: &mut Timings,
) -> (f64, GradientsParams) {
    let delta = huber.then_some(config.huber_delta);
    let step = |batch: &PinnBatch, t: &mut Timings| {
        let (out, egnn_seconds, refinement_seconds) = model.forward_timed(&batch.graph, batch.features.as_ref(), None);
        t.egnn += egnn_seconds;
        t.refinement += refinement_seconds;
        let t0 = Instant::now();
        let loss = data_term(&out, &batch.graph, config, delta);
        let value = scalar(&loss);
        let grads = GradientsParams::from_grads(loss.backward(), model);
        t.backward += t0.elapsed().as_secs_f64();
        (value, grads)
    };
    let Some(layout) = layout else {
        let t0 = Instant::now();
        let batch = PinnBatch::new(refs, scaling, fourier, device);
        t.batches += t0.elapsed().as_secs_f64();
        return step(&batch, t);
    };
    let whole = egnn::tile::batch_sizes(refs);
    if model.egnn_only() {
        // The EGNN alone: its burn-free backward pass (egnn::backprop) on each tile.
        let spec = egnn::backprop::LossSpec::of(refs, config.pair_weight, config.force_weight, delta);
        let t0 = Instant::now();
        let out = egnn::backprop::tiled_gradients(&model.egnn, scaling, layout, refs, &spec);
        t.backward += t0.elapsed().as_secs_f64();
        return out;
    }
    let (mut value, mut sum) = (0.0, GradientsAccumulator::new());
    let mut tiles = layout.batch_tiles(refs);
    loop {
        let t0 = Instant::now();
        let Some(tiles) = tiles.next() else { break };
        let batch = PinnBatch::tile(&tiles, whole, scaling, fourier, device);
        t.batches += t0.elapsed().as_secs_f64();
        let (v, grads) = step(&batch, t);
        value += v;
        sum.accumulate(model, grads);
    }
    (value, sum.grads())
}

pub(super) fn scalar(t: &Tensor<1>) -> f64 {
    t.clone().into_scalar::<f32>() as f64
}

/// Validation data loss (MSE form), weighted by node count; no autodiff. A tile counts
/// with the untiled batch's node count and weighs its interior nodes, so the tiles of a
/// batch together count as that batch.
pub fn evaluate(model: &Joint, batches: &[(PinnBatch, Vec<usize>)], config: &PinnConfig) -> f64 {
    let (mut total, mut weight) = (0.0, 0.0);
    for (b, _) in batches {
        let out = model.forward(&b.graph, b.features.as_ref());
        let g = &b.graph;
        let mut l = 0.0;
        if let Some(t) = &g.pair_target
            && config.pair_weight > 0.0
            && let Some(term) = pair_term(g, out.egnn.pair_force, t.clone(), None)
        {
            l += config.pair_weight * scalar(&term);
        }
        if let Some(t) = &g.force_target
            && config.force_weight > 0.0
            && let Some(term) = force_term(g, out.refined, t.clone(), None)
        {
            l += config.force_weight * scalar(&term);
        }
        let (w, share) = match &g.interior {
            None => (g.num_nodes() as f64, g.num_nodes() as f64),
            Some(i) => (i.batch_nodes as f64, i.num_nodes as f64),
        };
        total += l * w;
        weight += share;
    }
    if weight > 0.0 { total / weight } else { f64::NAN }
}
