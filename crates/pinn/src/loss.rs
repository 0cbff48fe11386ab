//! The loss terms beyond the data loss: physics (momentum balance and dissipation) and the
//! topological loss of model.md §6 assembled in burn.
//!
//! # Physics, L_phys = L_mom + L_anti + L_diss
//!
//! ```text
//! L_mom  = mean_s ‖Σ_(i,j) f̂_ij‖² / s_pair²          (sum over both directions of every edge of snapshot s)
//! L_anti = mean_(i<j) ‖f̂_ij + f̂_ji‖² / s_pair²
//! L_diss = mean_i max(0, −F̃_i·(v_i − u_i)) / (s_force · s_v)
//! ```
//!
//! s_pair, s_force are the label scales of [`egnn::Scaling`], s_v the RMS relative
//! velocity of [`crate::batch::PhysicsScaling`]. v_i is the noise-free drift velocity the
//! simulation records (`drift_x`, `drift_y`: F_i/γ_t + u_i), not Δr/dt, whose Brownian part
//! (√(2D_t/dt) per component) would make the truth itself pay the hinge. With it
//! v_i − u_i = F_i/γ_t, so at the truth the power F_i·F_i/γ_t is never negative: the
//! term sits at its floor 0 with zero gradient (a test). Without recorded drift the term
//! is not computed.
//!
//! L_mom and L_anti are identically zero for this architecture: the EGNN builds
//! f̂_ji = −f̂_ij exactly (½(φ(m_ij) + φ(m_ji)) along n_ij), so every edge's two
//! directions cancel and so does every snapshot's sum. They are computed and reported
//! anyway (they are zero at the truth too), because they are what a pair model without
//! built-in antisymmetry would be held to; they give this one no gradient.
//!
//! # Topology
//!
//! Per snapshot the weights are w_ij = ‖f̂_ij‖ = |f̂ magnitude| of the EGNN. The topology
//! crate computes the diagram and the loss of their min-max normalisation on the CPU
//! ([`topology::topo_loss_batch`], one snapshot per rayon task). Each bar that carries a
//! gradient (length ≥ ε, not the essential H0 bar) is then rebuilt in burn from the
//! normalised weights at its birth and death edges,
//!
//! ```text
//! w̃ = (w − w[argmin]) / (w[argmax] − w[argmin]),   l = w̃[birth] − w̃[death]
//! ```
//!
//! (an H0 bar is born at 1, an essential H1 bar dies at 0), and enters as −l² (one of the
//! β*_k longest: term 1 − l²) or +l²; the constant remainder makes the burn value equal to
//! the topology crate's value. Autodiff then gives exactly the analytic gradient of
//! [`topology::loss`] including the chain rule through the normalisation, with the pairing
//! held fixed, and it flows into the EGNN. A snapshot whose weights are all equal gets the
//! topology crate's constant value and no gradient.

use std::time::Instant;

use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;
use burn::tensor::activation::relu;
use egnn::Snapshot;
use topology::{GraphRef, LossConfig};

use crate::batch::{PhysicsScaling, PinnBatch};
use crate::error::Result;
use crate::model::JointOutput;

/// The three physics terms of a batch, each a `[1]` tensor.
#[derive(Debug, Clone)]
pub struct PhysicsTerms {
    /// L_mom.
    pub momentum: Tensor<1>,
    /// L_anti.
    pub antisymmetry: Tensor<1>,
    /// L_diss (`None` when velocities are not recorded).
    pub dissipation: Option<Tensor<1>>,
}

impl PhysicsTerms {
    /// L_phys, the sum of the terms.
    pub fn total(&self) -> Tensor<1> {
        let s = self.momentum.clone() + self.antisymmetry.clone();
        match &self.dissipation {
            Some(d) => s + d.clone(),
            None => s,
        }
    }
}

/// The physics terms of one forward pass (see the module docs).
pub fn physics(out: &JointOutput, batch: &PinnBatch, scales: &PhysicsScaling) -> PhysicsTerms {
    physics_of(out.egnn.edge_force.clone(), out.refined.clone(), batch, scales)
}

/// The physics terms of directed-edge forces `edge_force` `[2P, 2]` (row k and P + k are
/// the two directions of pair k) and per-particle forces `refined` `[N, 2]`, in force
/// units.
pub fn physics_of(
    edge_force: Tensor<2>,
    refined: Tensor<2>,
    batch: &PinnBatch,
    scales: &PhysicsScaling,
) -> PhysicsTerms {
    let g = &batch.graph;
    let p = g.num_pairs();
    let device = g.edge_features.device();
    let pair_scale = g.scaling.pair_scale;
    let (momentum, antisymmetry) = if p == 0 {
        (Tensor::<1>::zeros([1], &device), Tensor::<1>::zeros([1], &device))
    } else {
        let net = Tensor::<2>::zeros([batch.snapshots, 2], &device).select_assign(
            0,
            batch.edge_snapshot.clone(),
            edge_force.clone(),
            IndexingUpdateOp::Add,
        );
        let momentum = net.div_scalar(pair_scale).powi_scalar(2).sum_dim(1).mean();
        let residual = edge_force.clone().slice(0..p) + edge_force.slice(p..2 * p);
        let antisymmetry = residual.div_scalar(pair_scale).powi_scalar(2).sum_dim(1).mean();
        (momentum, antisymmetry)
    };
    let dissipation = batch.relative_velocity.as_ref().map(|dv| {
        let power = (refined.clone() * dv.clone()).sum_dim(1);
        relu(power.neg()).div_scalar(g.scaling.force_scale * scales.relative_velocity).mean()
    });
    PhysicsTerms { momentum, antisymmetry, dissipation }
}

/// The dissipation hinge of the *labels*: mean max(0, −F_i·(v_i − u_i)) / (s_force s_v)
/// over `snapshots` (`None` without labels or recorded drift).
pub fn ground_truth_dissipation(snapshots: &[&Snapshot], force_scale: f64, scales: &PhysicsScaling) -> Option<f64> {
    let (mut sum, mut n) = (0.0, 0usize);
    for s in snapshots {
        let (f, v) = (s.force.as_ref()?, s.drift.as_ref()?);
        for i in 0..s.num_particles() {
            let u = s.fluid_velocity.as_ref().map_or([0.0, 0.0], |u| u[i]);
            let power = f[i][0] * (v[i][0] - u[0]) + f[i][1] * (v[i][1] - u[1]);
            sum += (-power).max(0.0);
            n += 1;
        }
    }
    (n > 0).then(|| sum / n as f64 / (force_scale * scales.relative_velocity))
}

/// The values of a `[P]` tensor on the CPU, in f64 (the weights persistence reads).
pub(crate) fn host_values(w: &Tensor<1>) -> Vec<f64> {
    let v: Vec<f32> = w.clone().into_data().convert::<f32>().try_to_vec::<f32>().expect("f32 data");
    v.into_iter().map(f64::from).collect()
}

/// What the persistence part of a batch cost and gave.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct TopoStats {
    /// Mean L_topo over the batch's snapshots.
    pub value: f64,
    /// Mean L_0.
    pub l0: f64,
    /// Mean L_1.
    pub l1: f64,
    /// Bars that carried a gradient.
    pub active_bars: usize,
    /// Wall seconds of the persistence computations (CPU, all snapshots).
    pub persistence_seconds: f64,
    /// Number of persistence diagrams computed.
    pub diagrams: usize,
}

/// The topological loss of a batch as a `[1]` tensor (mean over snapshots) from the raw
/// weights `w` `[P]` (non-negative; pair k of snapshot s is row `pair_offsets[s] + k`), the
/// snapshots' node counts and pairs (see the module docs).
pub fn topo_term(
    w: Tensor<1>,
    nodes: &[usize],
    pairs: &[&[[u32; 2]]],
    pair_offsets: &[usize],
    config: &LossConfig,
) -> Result<(Tensor<1>, TopoStats)> {
    let device = w.device();
    let total = *pair_offsets.last().unwrap_or(&0);
    let s_count = nodes.len();
    let raw = host_values(&w);
    let started = Instant::now();
    let ends: Vec<(Vec<u32>, Vec<u32>)> =
        pairs.iter().map(|ps| (ps.iter().map(|p| p[0]).collect(), ps.iter().map(|p| p[1]).collect())).collect();
    let graphs: Vec<GraphRef<'_>> = (0..s_count)
        .map(|s| GraphRef::new(nodes[s], &ends[s].0, &ends[s].1, &raw[pair_offsets[s]..pair_offsets[s + 1]]))
        .collect();
    let losses = topology::topo_loss_batch(&graphs, config)?;
    let persistence_seconds = started.elapsed().as_secs_f64();

    // Index P is the constant 1 (birth of an H0 bar), P + 1 the constant 0 (death of an
    // essential bar).
    let (one, zero) = (total as i64, total as i64 + 1);
    let mut amin = vec![0i64; total];
    let mut amax = vec![0i64; total];
    let mut flat = vec![0f32; total];
    let (mut births, mut deaths, mut signs) = (Vec::new(), Vec::new(), Vec::new());
    let mut constant = 0.0;
    let mut stats = TopoStats { diagrams: losses.len(), persistence_seconds, ..Default::default() };
    for (s, loss) in losses.iter().enumerate() {
        let p0 = pair_offsets[s];
        stats.value += loss.value;
        stats.l0 += loss.l0;
        stats.l1 += loss.l1;
        let norm = &loss.normalisation;
        let varies = norm.range() > 0.0;
        for k in p0..pair_offsets[s + 1] {
            amin[k] = p0 as i64 + norm.argmin.unwrap_or(0) as i64;
            amax[k] = p0 as i64 + norm.argmax.unwrap_or(0) as i64;
            // A constant snapshot keeps a unit denominator instead of 0 (its weights are
            // gathered by no term), so no NaN reaches the gradient.
            flat[k] = if varies { 0.0 } else { 1.0 };
        }
        let mut kept = 0.0;
        if varies {
            for t in loss.terms.iter().filter(|t| t.dl != 0.0) {
                births.push(t.birth_edge.map_or(one, |e| (p0 + e as usize) as i64));
                deaths.push(t.death_edge.map_or(zero, |e| (p0 + e as usize) as i64));
                let sign = if t.target { -1.0 } else { 1.0 };
                signs.push(sign as f32);
                kept += sign * t.length * t.length;
            }
        }
        constant += loss.value - kept;
    }
    stats.active_bars = signs.len();
    let scale = if s_count > 0 { 1.0 / s_count as f64 } else { 0.0 };
    stats.value *= scale;
    stats.l0 *= scale;
    stats.l1 *= scale;
    if signs.is_empty() {
        return Ok((Tensor::<1>::from_floats([(constant * scale) as f32], &device), stats));
    }
    let i1 = |v: Vec<i64>| {
        let n = v.len();
        Tensor::<1, Int>::from_data(TensorData::new(v, [n]), &device)
    };
    let a = w.clone().select(0, i1(amin));
    let b = w.clone().select(0, i1(amax));
    let range = b - a.clone() + Tensor::<1>::from_data(TensorData::new(flat, [total]), &device);
    let normalised = (w - a) / range;
    let extended = Tensor::cat(vec![normalised, Tensor::<1>::from_floats([1.0, 0.0], &device)], 0);
    let n_terms = signs.len();
    let l = extended.clone().select(0, i1(births)) - extended.select(0, i1(deaths));
    let signs = Tensor::<1>::from_data(TensorData::new(signs, [n_terms]), &device);
    let value = (l.powi_scalar(2) * signs).sum().add_scalar(constant).mul_scalar(scale);
    Ok((value, stats))
}

/// Structural penalties of the ablation (conditions (iii)–(v) of model.md §8).
///
/// ```text
/// L_L1  = mean_(i<j) ‖f̂_ij‖ / s_pair
/// L_L0  = mean_(i<j) σ(log α_ij − β log(−γ/ζ))                  (expected number of open gates)
/// L_mod = mean_s [ −Q_s + (√k / n_s) ‖Σ_i C_i‖ − 1 ]              (DMoN, with its collapse regulariser)
/// Q_s   = (1/2m) [ Σ_(i,j) w_ij C_i·C_j − ‖Σ_i d_i C_i‖² / 2m ],   d_i = Σ_j w_ij, 2m = Σ_i d_i
/// ```
///
/// with w_ij = ‖f̂_ij‖ (Q is invariant to the scale of w), C the soft assignments
/// ([`crate::model::CommunityHead`], k = [`crate::model::COMMUNITIES`]), the sum in Q over
/// both directions of every edge, and β, γ, ζ the hard-concrete constants of
/// [`crate::model`].
pub mod structure {
    use super::*;
    use crate::model::{GATE_BETA, GATE_GAMMA, GATE_ZETA};
    use burn::tensor::activation::sigmoid;

    /// L_L1 of a forward pass.
    pub fn l1(out: &JointOutput, batch: &PinnBatch) -> Tensor<1> {
        out.egnn.pair_magnitude.clone().abs().div_scalar(batch.graph.scaling.pair_scale).mean()
    }

    /// L_L0 from log α `[P, 1]`.
    pub fn l0(log_alpha: Tensor<2>) -> Tensor<1> {
        sigmoid(log_alpha.sub_scalar(GATE_BETA * (-GATE_GAMMA / GATE_ZETA).ln())).mean()
    }

    /// L_mod from the assignments C `[N, k]`.
    pub fn modularity(out: &JointOutput, c: Tensor<2>, batch: &PinnBatch) -> Tensor<1> {
        let g = &batch.graph;
        let p = g.num_pairs();
        let n = g.num_nodes();
        let s = batch.snapshots;
        let k = c.dims()[1];
        let device = c.device();
        let w = out.egnn.pair_magnitude.clone().abs(); // [P, 1]
        let recv = g.receivers.clone().slice(0..p);
        let send = g.senders.clone().slice(0..p);
        let pair_snapshot = batch.edge_snapshot.clone().slice(0..p);
        let ci = c.clone().select(0, recv.clone());
        let cj = c.clone().select(0, send.clone());
        let inner = (ci * cj).sum_dim(1) * w.clone(); // [P, 1]
        let edges = Tensor::<2>::zeros([s, 1], &device).select_assign(0, pair_snapshot, inner, IndexingUpdateOp::Add);
        let degree = Tensor::<2>::zeros([n, 1], &device)
            .select_assign(0, recv, w.clone(), IndexingUpdateOp::Add)
            .select_assign(0, send, w, IndexingUpdateOp::Add);
        let two_m = Tensor::<2>::zeros([s, 1], &device)
            .select_assign(0, batch.node_snapshot.clone(), degree.clone(), IndexingUpdateOp::Add)
            .clamp_min(1e-12);
        let dc = Tensor::<2>::zeros([s, k], &device).select_assign(
            0,
            batch.node_snapshot.clone(),
            c.clone() * degree,
            IndexingUpdateOp::Add,
        );
        let null = dc.powi_scalar(2).sum_dim(1) / two_m.clone();
        let q = (edges.mul_scalar(2.0) - null) / two_m;
        let sizes =
            Tensor::<2>::zeros([s, k], &device).select_assign(0, batch.node_snapshot.clone(), c, IndexingUpdateOp::Add);
        let counts: Vec<f32> = (0..s)
            .map(|t| ((k as f64).sqrt() / (g.node_offsets[t + 1] - g.node_offsets[t]).max(1) as f64) as f32)
            .collect();
        let counts = Tensor::<2>::from_data(TensorData::new(counts, [s, 1]), &device);
        let collapse = (sizes.powi_scalar(2).sum_dim(1).sqrt() * counts).sub_scalar(1.0);
        (collapse - q).mean()
    }
}
