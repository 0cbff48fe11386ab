//! The training objective of one step, L = L_data + λ_phys L_phys + λ_topo L_topo + s L_struct
//! (see the [`super`] module docs), assembled from the data loss and the terms of
//! [`crate::loss`] and [`crate::topo`], and the validation data loss.

use std::time::Instant;

use burn::prelude::*;
use egnn::Snapshot;
use egnn::train::data_loss;
use topology::{Diagram, LossConfig};

use super::Timings;
use super::config::{PinnConfig, Structure};
use crate::batch::{PhysicsScaling, PinnBatch};
use crate::error::Result;
use crate::loss::{TopoStats, physics, topo_term};
use crate::model::Joint;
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

pub(super) fn scalar(t: &Tensor<1>) -> f64 {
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
