//! Gradients outside burn: the EGNN training loss ([`crate::train::egnn_loss`]) and its
//! gradient with respect to every weight, by hand-written reverse-mode differentiation of
//! the burn-free forward pass ([`crate::infer`]), for graphs over
//! `learning.max_edges_per_batch` (the tiles of [`crate::tile`]).
//!
//! burn's autodiff keeps every `[E, W]` activation of the step and streams each through
//! memory several times, which makes a step on a 4·10⁵-edge tile about 1.5× slower per
//! edge than on the study's 10⁴-edge batches. Here the forward pass keeps only the
//! per-node arrays of each layer (h, the aggregate, the node update's hidden layer;
//! [`crate::infer::Tape`]); the backward pass recomputes each block of messages from
//! them, so memory is O(N·W·layers + E·W) and the block's activations stay in cache.
//! With a_ij, A_r = h W_r + b₁ and A_s = h W_s as in [`crate::infer`], layer ℓ backwards
//! from ∂L/∂h' (ĝ denotes ∂L/∂g):
//!
//! ```text
//! node:  û = ĥ' W_outᵀ,  t̂ = û ⊙ [u > 0],  âgg = t̂ W₄'ᵀ,  ĥ = ĥ' + t̂ W₃'ᵀ
//! edge:  m̂_ij = âgg_i / k̄ (+ the head's on the last layer),  ẑ₂ = m̂ ⊙ [m > 0],
//!        m̂₁ = ẑ₂ W₂ᵀ,  ẑ₁ = m̂₁ ⊙ [m₁ > 0],  Â_r[i] += ẑ₁_ij,  Â_s[j] += ẑ₁_ij
//! node:  ĥ += Â_r W_rᵀ + Â_s W_sᵀ
//! ```
//!
//! with every weight's gradient the matching xᵀ ŷ product. Â_s[j] is gathered over j's
//! own CSR row through each edge's reverse (every pair holds both directions), so each
//! output is written by one task. Weight gradients are summed per fixed block of nodes and
//! the blocks added in order: the result is the same bit for bit for any thread count,
//! and equals burn's gradients up to f32 summation order (`tests/backprop.rs`).

use burn::module::ParamId;
use burn::optim::GradientsParams;
use burn::prelude::*;
use rayon::prelude::*;

use crate::data::{EDGE_FEATURES, Scaling, Snapshot};
use crate::infer::{Dense, Inference, Shared, Tape};
use crate::model::Egnn;
use crate::tile::Layout;

/// Receivers per parallel block of the edge pass.
const NODE_BLOCK: usize = 64;
/// Directed edges per GEMM call.
const EDGE_BLOCK: usize = 512;
/// Rows per parallel block of the node passes.
const ROW_BLOCK: usize = 256;

/// c `[m, n]` (+)= a `[m, k]` b `[k, n]`, a and b given by (row, column) strides, c dense.
#[allow(clippy::too_many_arguments)]
fn gemm(
    (m, k, n): (usize, usize, usize),
    a: &[f32],
    (rsa, csa): (usize, usize),
    b: &[f32],
    (rsb, csb): (usize, usize),
    c: &mut [f32],
    accumulate: bool,
) {
    if m == 0 || n == 0 {
        return;
    }
    assert!(c.len() >= m * n);
    if k == 0 {
        if !accumulate {
            c[..m * n].fill(0.0);
        }
        return;
    }
    assert!(a.len() > (m - 1) * rsa + (k - 1) * csa && b.len() > (k - 1) * rsb + (n - 1) * csb);
    // SAFETY: the asserts bound every element sgemm reads of a and b and writes of c; c is
    // a distinct &mut, so it overlaps neither input.
    unsafe {
        matrixmultiply::sgemm(
            m,
            k,
            n,
            1.0,
            a.as_ptr(),
            rsa as isize,
            csa as isize,
            b.as_ptr(),
            rsb as isize,
            csb as isize,
            if accumulate { 1.0 } else { 0.0 },
            c.as_mut_ptr(),
            n as isize,
            1,
        );
    }
}

/// c `[m, inputs]` (+)= ŷ `[m, outputs]` Wᵀ: the gradient through x W.
fn through(d: &Dense, m: usize, dy: &[f32], c: &mut [f32], accumulate: bool) {
    gemm((m, d.outputs, d.inputs), dy, (d.outputs, 1), &d.w, (1, d.outputs), c, accumulate);
}

/// ŵ `[inputs, outputs]` += xᵀ ŷ over m rows.
fn weight_grad(d: &Dense, m: usize, x: &[f32], dy: &[f32], dw: &mut [f32]) {
    gemm((d.inputs, m, d.outputs), x, (1, d.inputs), dy, (d.outputs, 1), dw, true);
}

/// b̂ += column sums of ŷ `[rows, b̂.len()]`.
fn column_sums(dy: &[f32], db: &mut [f32]) {
    for row in dy.chunks_exact(db.len()) {
        db.iter_mut().zip(row).for_each(|(d, y)| *d += y);
    }
}

/// Adds per-block partial sums into `into`, block after block (a fixed order).
fn add_blocks(into: &mut [&mut Vec<f32>], blocks: &[Vec<Vec<f32>>]) {
    for block in blocks {
        for (dst, src) in into.iter_mut().zip(block) {
            dst.iter_mut().zip(src).for_each(|(d, s)| *d += s);
        }
    }
}

/// Gradient of one linear layer: weight `[inputs, outputs]` and bias `[outputs]`.
#[derive(Debug, Clone)]
struct DenseGrad {
    w: Vec<f32>,
    b: Vec<f32>,
}

impl DenseGrad {
    fn zeros(d: &Dense) -> Self {
        Self { w: vec![0.0; d.w.len()], b: vec![0.0; d.b.len()] }
    }

    fn clear(&mut self) {
        self.w.fill(0.0);
        self.b.fill(0.0);
    }

    fn register(&self, grads: &mut GradientsParams, l: &burn::nn::Linear, device: &Device) {
        let [i, o] = l.weight.val().dims();
        grads.register::<2>(l.weight.id, Tensor::from_data(TensorData::new(self.w.clone(), [i, o]), device));
        if let Some(b) = &l.bias {
            grads.register::<1>(b.id, Tensor::from_data(TensorData::new(self.b.clone(), [o]), device));
        }
    }
}

#[derive(Debug, Clone)]
struct LayerGrad {
    receiver: DenseGrad,
    sender: DenseGrad,
    attributes: DenseGrad,
    message: DenseGrad,
    node_self: DenseGrad,
    node_aggregate: DenseGrad,
    node_out: DenseGrad,
}

/// What the loss takes (see [`crate::train::egnn_loss`]): the term weights (0 when a term
/// is off or a snapshot of the batch lacks its labels), the Huber δ (None: MSE) and the
/// untiled batch's particle and pair counts N, P, which divide the terms.
#[derive(Debug, Clone, Copy)]
pub struct LossSpec {
    /// Weight of the pair term ℓ((f̂ − f)/s_pair), mean over the batch's 2P components.
    pub pair_weight: f64,
    /// Weight of the per-particle term ℓ((F̂ − F)/s_force), mean over 2N components.
    pub force_weight: f64,
    /// Huber δ of the scaled residual, or `None` for the squared error.
    pub huber_delta: Option<f64>,
    /// (N, P) of the whole batch.
    pub whole: (usize, usize),
}

impl LossSpec {
    /// The loss of the batch `refs` with these term weights and Huber δ: a term counts when
    /// its weight is positive and every snapshot has its labels (as in
    /// [`crate::GraphBatch::new`]), and `whole` is the batch's (N, P).
    pub fn of(refs: &[&Snapshot], pair_weight: f64, force_weight: f64, huber_delta: Option<f64>) -> Self {
        let all_pairs = refs.iter().all(|s| s.pair_force.is_some());
        let all_forces = refs.iter().all(|s| s.force.is_some());
        Self {
            pair_weight: if all_pairs { pair_weight } else { 0.0 },
            force_weight: if all_forces { force_weight } else { 0.0 },
            huber_delta,
            whole: crate::tile::batch_sizes(refs),
        }
    }
}

/// The loss of the batch `refs` under `spec` and its gradients with respect to `model`'s
/// parameters, taken tile by tile in `layout` ([`crate::tile`]): each tile's interior share
/// through [`Backprop::accumulate`], summed, so both equal the untiled ones up to
/// summation order.
pub fn tiled_gradients(
    model: &Egnn,
    scaling: &Scaling,
    layout: &Layout,
    refs: &[&Snapshot],
    spec: &LossSpec,
) -> (f64, GradientsParams) {
    let mut backprop = Backprop::new(model, scaling);
    let mut value = 0.0;
    for tiles in layout.batch_tiles(refs) {
        for t in &tiles {
            value += backprop.accumulate(&t.snapshot, Some((&t.interior_nodes, &t.interior_pairs)), spec);
        }
    }
    (value, backprop.gradients(model))
}

/// ℓ(r) and ℓ'(r): r² (MSE) or q² + 2δ(|r| − q), q = min(|r|, δ).
fn elementwise(r: f64, delta: Option<f64>) -> (f64, f64) {
    match delta {
        Some(d) if r.abs() > d => (d * d + 2.0 * d * (r.abs() - d), 2.0 * d * r.signum()),
        _ => (r * r, 2.0 * r),
    }
}

/// The EGNN's weights, a recording forward pass and the summed gradients of the losses
/// [`Self::accumulate`] took since the last [`Self::clear`].
#[derive(Debug)]
pub struct Backprop {
    fwd: Inference,
    embedding: Vec<f32>,
    layers: Vec<LayerGrad>,
    force_hidden: DenseGrad,
    force_out: DenseGrad,
    propulsion: DenseGrad,
    /// ẑ₁ per CSR position, `[E, W]`.
    dz1: Vec<f32>,
    /// CSR position of each position's reverse edge.
    reverse: Vec<u32>,
    /// ∂L/∂φ per CSR position.
    dphi: Vec<f32>,
    /// ∂L/∂F per node (new order).
    dforce: Vec<[f32; 2]>,
    dh: Vec<f32>,
    dh_in: Vec<f32>,
    dagg: Vec<f32>,
    dar: Vec<f32>,
    das: Vec<f32>,
}

impl Backprop {
    /// Copies the weights of `model` (trained with `scaling`), gradients zero.
    pub fn new(model: &Egnn, scaling: &Scaling) -> Self {
        let mut fwd = Inference::new(model, scaling);
        fwd.tape = Some(Tape::default());
        let layers = fwd
            .layers
            .iter()
            .map(|l| LayerGrad {
                receiver: DenseGrad::zeros(&l.receiver),
                sender: DenseGrad::zeros(&l.sender),
                attributes: DenseGrad::zeros(&l.attributes),
                message: DenseGrad::zeros(&l.message),
                node_self: DenseGrad::zeros(&l.node_self),
                node_aggregate: DenseGrad::zeros(&l.node_aggregate),
                node_out: DenseGrad::zeros(&l.node_out),
            })
            .collect();
        Self {
            embedding: vec![0.0; fwd.width],
            layers,
            force_hidden: DenseGrad::zeros(&fwd.force_hidden),
            force_out: DenseGrad::zeros(&fwd.force_out),
            propulsion: DenseGrad::zeros(&fwd.propulsion),
            fwd,
            dz1: Vec::new(),
            reverse: Vec::new(),
            dphi: Vec::new(),
            dforce: Vec::new(),
            dh: Vec::new(),
            dh_in: Vec::new(),
            dagg: Vec::new(),
            dar: Vec::new(),
            das: Vec::new(),
        }
    }

    /// Zeroes the summed gradients.
    pub fn clear(&mut self) {
        self.embedding.fill(0.0);
        for l in &mut self.layers {
            for d in [
                &mut l.receiver,
                &mut l.sender,
                &mut l.attributes,
                &mut l.message,
                &mut l.node_self,
                &mut l.node_aggregate,
                &mut l.node_out,
            ] {
                d.clear();
            }
        }
        for d in [&mut self.force_hidden, &mut self.force_out, &mut self.propulsion] {
            d.clear();
        }
    }

    /// The loss of `snapshot` under `spec`, taken on the particles and pairs `interior`
    /// marks (all when `None`), with its gradient added to the sums. A tile's loss is its
    /// share of the untiled batch's (`spec.whole` divides it), so the tiles' losses and
    /// gradients add up to the batch's.
    pub fn accumulate(&mut self, snapshot: &Snapshot, interior: Option<(&[bool], &[bool])>, spec: &LossSpec) -> f64 {
        self.fwd.run(snapshot);
        let loss = self.output_gradients(snapshot, interior, spec);
        self.propulsion_backward();
        self.prepare_reverse();
        for l in (0..self.fwd.layers.len()).rev() {
            self.layer_backward(l);
        }
        let w = self.fwd.width;
        for row in self.dh.chunks_exact(w) {
            self.embedding.iter_mut().zip(row).for_each(|(e, d)| *e += d);
        }
        loss
    }

    /// The summed gradients as burn's, keyed by the parameters of `model` (the model the
    /// weights were copied from).
    pub fn gradients(&self, model: &Egnn) -> GradientsParams {
        let device = crate::train::device();
        let mut grads = GradientsParams::new();
        let w = self.embedding.len();
        let id: ParamId = model.embedding.id;
        grads.register::<2>(id, Tensor::from_data(TensorData::new(self.embedding.clone(), [1, w]), &device));
        for (g, l) in self.layers.iter().zip(&model.layers) {
            g.receiver.register(&mut grads, &l.receiver, &device);
            g.sender.register(&mut grads, &l.sender, &device);
            g.attributes.register(&mut grads, &l.attributes, &device);
            g.message.register(&mut grads, &l.message, &device);
            g.node_self.register(&mut grads, &l.node_self, &device);
            g.node_aggregate.register(&mut grads, &l.node_aggregate, &device);
            g.node_out.register(&mut grads, &l.node_out, &device);
        }
        self.force_hidden.register(&mut grads, &model.force_hidden, &device);
        self.force_out.register(&mut grads, &model.force_out, &device);
        self.propulsion.register(&mut grads, &model.propulsion, &device);
        grads
    }

    /// The loss, ∂L/∂φ per CSR position and ∂L/∂F per node.
    fn output_gradients(&mut self, s: &Snapshot, interior: Option<(&[bool], &[bool])>, spec: &LossSpec) -> f64 {
        let f = &self.fwd;
        let (n, p) = (f.n, f.p);
        let (s_pair, s_force) = (f.scaling.pair_scale, f.scaling.force_scale);
        let mut loss = 0.0;
        // ∂L/∂F per input id first.
        let mut dforce_in = vec![[0f32; 2]; n];
        if let (Some(target), true) = (&s.force, spec.force_weight > 0.0) {
            let c = spec.force_weight / (2 * spec.whole.0) as f64;
            for i in 0..n {
                if interior.is_some_and(|(nodes, _)| !nodes[i]) {
                    continue;
                }
                for k in 0..2 {
                    let r = (f.force[i][k] - target[i][k] as f32 as f64) / s_force;
                    let (l, dl) = elementwise(r, spec.huber_delta);
                    loss += c * l;
                    dforce_in[i][k] = (c * dl / s_force) as f32;
                }
            }
        }
        let pair_c = (spec.pair_weight > 0.0 && s.pair_force.is_some())
            .then(|| spec.pair_weight / (2 * spec.whole.1.max(1)) as f64);
        self.dphi.clear();
        self.dphi.resize(2 * p, 0.0);
        let half = 0.5 * s_pair as f32;
        for k in 0..p {
            let [i, j] = s.pairs[k];
            let (i, j) = (i as usize, j as usize);
            let mut d = [dforce_in[i][0] - dforce_in[j][0], dforce_in[i][1] - dforce_in[j][1]];
            if let (Some(c), Some(target)) = (pair_c, &s.pair_force)
                && interior.is_none_or(|(_, pairs)| pairs[k])
            {
                for a in 0..2 {
                    let r = (f.pair_force[k][a] - target[k][a] as f32 as f64) / s_pair;
                    let (l, dl) = elementwise(r, spec.huber_delta);
                    loss += c * l;
                    d[a] += (c * dl / s_pair) as f32;
                }
            }
            let v = half * (d[0] * f.unit[k][0] + d[1] * f.unit[k][1]);
            self.dphi[f.position[k] as usize] = v;
            self.dphi[f.position[p + k] as usize] = v;
        }
        self.dforce.clear();
        self.dforce.extend(f.perm.iter().map(|&old| dforce_in[old as usize]));
        loss
    }

    /// ∂L/∂h of the last layer's output from the propulsion s_force φ_p(h_i) e_i.
    fn propulsion_backward(&mut self) {
        let f = &self.fwd;
        let (n, w) = (f.n, f.width);
        let fs = f.scaling.force_scale as f32;
        self.dh.clear();
        self.dh.resize(n * w, 0.0);
        let g = &mut self.propulsion;
        for v in 0..n {
            let e = f.orientation[v];
            let dp = fs * (self.dforce[v][0] * e[0] + self.dforce[v][1] * e[1]);
            let h = &f.h[v * w..(v + 1) * w];
            let dh = &mut self.dh[v * w..(v + 1) * w];
            for c in 0..w {
                g.w[c] += h[c] * dp;
                dh[c] = dp * f.propulsion.w[c];
            }
            g.b[0] += dp;
        }
    }

    /// The CSR position of every position's reverse edge (pair k's two directions are
    /// directed edges k and P + k).
    fn prepare_reverse(&mut self) {
        let f = &self.fwd;
        let p = f.p as u32;
        self.reverse.clear();
        self.reverse.extend(f.order.iter().map(|&e| f.position[(if e < p { e + p } else { e - p }) as usize]));
    }

    /// Back through layer `l`: `self.dh` holds ∂L/∂ of the layer's output on entry and ∂L/∂
    /// of its input on return.
    fn layer_backward(&mut self, l: usize) {
        let (n, w) = (self.fwd.n, self.fwd.width);
        let e = 2 * self.fwd.p;
        let mut tape = self.fwd.tape.take().expect("a recording pass");
        // Â_r and Â_s are sums, so they start at zero; ĥ, âgg and ẑ₁ are written whole
        // (every node row, every CSR position) before they are read.
        for v in [&mut self.dar, &mut self.das] {
            v.clear();
            v.resize(n * w, 0.0);
        }
        for (v, len) in [(&mut self.dh_in, n * w), (&mut self.dagg, n * w), (&mut self.dz1, e * w)] {
            v.resize(len, 0.0);
        }
        // Node update: ĥ' → ĥ (residual and h W₃'), âgg.
        {
            let layer = &self.fwd.layers[l];
            let (h, agg, u, dh) = (&tape.h[l], &tape.agg[l], &tape.u[l], &self.dh);
            let blocks: Vec<Vec<Vec<f32>>> = self
                .dh_in
                .par_chunks_mut(ROW_BLOCK * w)
                .zip(self.dagg.par_chunks_mut(ROW_BLOCK * w))
                .enumerate()
                .map(|(b, (dh_in, dagg))| {
                    let rows = dh_in.len() / w;
                    let range = b * ROW_BLOCK * w..b * ROW_BLOCK * w + rows * w;
                    let dhb = &dh[range.clone()];
                    let mut out = DenseGrad::zeros(&layer.node_out);
                    let mut agg_w = vec![0.0; layer.node_aggregate.w.len()];
                    let mut own = DenseGrad::zeros(&layer.node_self);
                    let mut dt = vec![0.0; rows * w];
                    through(&layer.node_out, rows, dhb, &mut dt, false);
                    weight_grad(&layer.node_out, rows, &u[range.clone()], dhb, &mut out.w);
                    column_sums(dhb, &mut out.b);
                    dt.iter_mut().zip(&u[range.clone()]).for_each(|(d, u)| {
                        if *u <= 0.0 {
                            *d = 0.0;
                        }
                    });
                    through(&layer.node_aggregate, rows, &dt, dagg, false);
                    weight_grad(&layer.node_aggregate, rows, &agg[range.clone()], &dt, &mut agg_w);
                    dh_in.copy_from_slice(dhb);
                    through(&layer.node_self, rows, &dt, dh_in, true);
                    weight_grad(&layer.node_self, rows, &h[range], &dt, &mut own.w);
                    column_sums(&dt, &mut own.b);
                    vec![out.w, out.b, agg_w, own.w, own.b]
                })
                .collect();
            let g = &mut self.layers[l];
            add_blocks(
                &mut [
                    &mut g.node_out.w,
                    &mut g.node_out.b,
                    &mut g.node_aggregate.w,
                    &mut g.node_self.w,
                    &mut g.node_self.b,
                ],
                &blocks,
            );
        }
        // A_r, A_s of this layer's input, as the forward pass had them.
        std::mem::swap(&mut self.fwd.h, &mut tape.h[l]);
        self.fwd.node_inputs(l);
        std::mem::swap(&mut self.fwd.h, &mut tape.h[l]);
        let last = l + 1 == self.fwd.layers.len();
        self.edges_backward(l, last);
        // Â_s[j] = Σ over j's row of ẑ₁ at the reverse positions.
        {
            let f = &self.fwd;
            let (dz1, reverse) = (&self.dz1, &self.reverse);
            self.das.par_chunks_mut(ROW_BLOCK * w).enumerate().for_each(|(b, das)| {
                for (r, row) in das.chunks_exact_mut(w).enumerate() {
                    let v = b * ROW_BLOCK + r;
                    for &q in &reverse[f.offsets[v] as usize..f.offsets[v + 1] as usize] {
                        let src = &dz1[q as usize * w..(q as usize + 1) * w];
                        row.iter_mut().zip(src).for_each(|(d, s)| *d += s);
                    }
                }
            });
        }
        // ĥ += Â_r W_rᵀ + Â_s W_sᵀ.
        {
            let layer = &self.fwd.layers[l];
            let (h, dar, das) = (&tape.h[l], &self.dar, &self.das);
            let blocks: Vec<Vec<Vec<f32>>> = self
                .dh_in
                .par_chunks_mut(ROW_BLOCK * w)
                .enumerate()
                .map(|(b, dh_in)| {
                    let rows = dh_in.len() / w;
                    let range = b * ROW_BLOCK * w..b * ROW_BLOCK * w + rows * w;
                    let mut recv = DenseGrad::zeros(&layer.receiver);
                    let mut send_w = vec![0.0; layer.sender.w.len()];
                    through(&layer.receiver, rows, &dar[range.clone()], dh_in, true);
                    through(&layer.sender, rows, &das[range.clone()], dh_in, true);
                    weight_grad(&layer.receiver, rows, &h[range.clone()], &dar[range.clone()], &mut recv.w);
                    column_sums(&dar[range.clone()], &mut recv.b);
                    weight_grad(&layer.sender, rows, &h[range.clone()], &das[range], &mut send_w);
                    vec![recv.w, recv.b, send_w]
                })
                .collect();
            let g = &mut self.layers[l];
            add_blocks(&mut [&mut g.receiver.w, &mut g.receiver.b, &mut g.sender.w], &blocks);
        }
        std::mem::swap(&mut self.dh, &mut self.dh_in);
        self.fwd.tape = Some(tape);
    }

    /// The edge pass of layer `l` backwards (and the force head's on the last layer): per
    /// block of receivers, the messages recomputed, ẑ₁ written per CSR position, Â_r summed
    /// and the block's weight gradients returned; blocks added in order.
    fn edges_backward(&mut self, l: usize, last: bool) {
        let f = &self.fwd;
        let w = f.width;
        let inv_degree = (1.0 / f.scaling.mean_degree) as f32;
        let layer = &f.layers[l];
        let (dagg, dphi) = (&self.dagg, &self.dphi);
        let dz1_out = Shared(self.dz1.as_mut_ptr());
        let blocks: Vec<Vec<Vec<f32>>> = self
            .dar
            .par_chunks_mut(NODE_BLOCK * w)
            .enumerate()
            .map(|(b, dar)| {
                let dz1_out = dz1_out;
                let mut message = DenseGrad::zeros(&layer.message);
                let mut attributes = vec![0.0; layer.attributes.w.len()];
                let mut hidden = DenseGrad::zeros(&f.force_hidden);
                let mut out = DenseGrad::zeros(&f.force_out);
                let size = EDGE_BLOCK * w;
                let (mut m1, mut msg, mut dm, mut hid) =
                    (vec![0.0; size], vec![0.0; size], vec![0.0; size], vec![0.0; size]);
                let v0 = b * NODE_BLOCK;
                let v1 = v0 + dar.len() / w;
                let (e0, e1) = (f.offsets[v0] as usize, f.offsets[v1] as usize);
                let mut receiver = v0;
                let mut receivers = [0usize; EDGE_BLOCK];
                let mut start = e0;
                while start < e1 {
                    let end = (start + EDGE_BLOCK).min(e1);
                    let m = end - start;
                    // The forward pass of these messages, the same code as crate::infer's.
                    f.messages(layer, (start, end), &mut receiver, &mut receivers, &mut m1, &mut msg);
                    let feats = &f.features[start * EDGE_FEATURES..end * EDGE_FEATURES];
                    for row in 0..m {
                        let r = receivers[row];
                        let src = &dagg[r * w..(r + 1) * w];
                        dm[row * w..(row + 1) * w].iter_mut().zip(src).for_each(|(d, s)| *d = s * inv_degree);
                    }
                    if last {
                        // φ = ReLU(m W_fh + b_fh) w_fo + b_fo backwards; `hid` becomes ŷ.
                        f.force_hidden.apply(m, &msg, &mut hid, true, false);
                        for (row, pos) in (start..end).enumerate() {
                            let d = dphi[pos];
                            out.b[0] += d;
                            let y = &mut hid[row * w..(row + 1) * w];
                            for c in 0..w {
                                let g = y[c].max(0.0);
                                out.w[c] += d * g;
                                y[c] = if g > 0.0 { d * f.force_out.w[c] } else { 0.0 };
                            }
                        }
                        weight_grad(&f.force_hidden, m, &msg, &hid, &mut hidden.w);
                        column_sums(&hid[..m * w], &mut hidden.b);
                        through(&f.force_hidden, m, &hid, &mut dm, true);
                    }
                    // ẑ₂ in dm, then m̂₁ → ẑ₁ in hid.
                    dm[..m * w].iter_mut().zip(&msg[..m * w]).for_each(|(d, x)| {
                        if *x <= 0.0 {
                            *d = 0.0;
                        }
                    });
                    weight_grad(&layer.message, m, &m1, &dm, &mut message.w);
                    column_sums(&dm[..m * w], &mut message.b);
                    through(&layer.message, m, &dm, &mut hid, false);
                    hid[..m * w].iter_mut().zip(&m1[..m * w]).for_each(|(d, x)| {
                        if *x <= 0.0 {
                            *d = 0.0;
                        }
                    });
                    weight_grad(&layer.attributes, m, feats, &hid, &mut attributes);
                    for row in 0..m {
                        let r = receivers[row] - v0;
                        let src = &hid[row * w..(row + 1) * w];
                        dar[r * w..(r + 1) * w].iter_mut().zip(src).for_each(|(d, s)| *d += s);
                    }
                    // SAFETY: CSR positions start..end lie in this block's range
                    // offsets[v0]..offsets[v1], which no other task writes; dz1 holds E × W.
                    unsafe {
                        std::ptr::copy_nonoverlapping(hid.as_ptr(), dz1_out.0.add(start * w), m * w);
                    }
                    start = end;
                }
                let mut v = vec![message.w, message.b, attributes];
                if last {
                    v.extend([hidden.w, hidden.b, out.w, out.b]);
                }
                v
            })
            .collect();
        let g = &mut self.layers[l];
        let mut into = vec![&mut g.message.w, &mut g.message.b, &mut g.attributes.w];
        if last {
            into.extend([
                &mut self.force_hidden.w,
                &mut self.force_hidden.b,
                &mut self.force_out.w,
                &mut self.force_out.b,
            ]);
        }
        add_blocks(&mut into, &blocks);
    }
}
