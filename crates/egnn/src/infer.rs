//! Inference outside burn: the trained EGNN's forward pass (see [`crate::model`]) in plain
//! f32 on the CPU, for prediction and learned-force rollouts at any particle count.
//!
//! Training needs burn's autodiff; inference does not, and at 10⁵ particles (2.8·10⁶
//! directed edges) burn's forward pass would hold several `[E, W]` tensors at once. Here
//! the directed edges are grouped by receiver (a CSR built once per snapshot) and each
//! receiver's messages are computed block by block, summed into its aggregate at once
//! and dropped, so memory is O(N·W + E) and no `[E, W]` array exists:
//!
//! ```text
//! per layer:  A_r = h W_r + b₁,  A_s = h W_s                       (per node, GEMM)
//!             m_ij = ReLU(ReLU(A_r[i] + A_s[j] + a_ij W_a) W₂ + b₂)   (per edge block, GEMM)
//!             agg_i = (1/k̄) Σ_j m_ij   in the receiver's CSR order
//!             h_i ← h_i + ReLU(agg_i W₄' + h_i W₃' + b₃) W_out + b₄   (per node, GEMM)
//! last layer: φ_ij = ReLU(m_ij W_fh + b_fh) w_fo + b_fo, then f̂_ij and F̂_i as in burn
//! ```
//!
//! GEMMs are `matrixmultiply::sgemm` (already in the dependency tree through nalgebra;
//! runtime-detected AVX2/FMA/AVX-512 kernels), called per block; rayon runs blocks of
//! receivers in parallel. Every output is written by one task in a fixed order (blocks
//! are fixed node ranges, not thread-dependent), so results are the same bit for bit for
//! any thread count. All buffers live in [`Inference`] and are reused: after the first
//! snapshot of a given size, a forward pass allocates nothing.
//!
//! The results equal [`crate::Egnn::forward`] up to f32 summation order
//! (`tests/infer.rs` checks 1e-4 relative).

use std::sync::Mutex;

use burn::nn::Linear;
use burn::prelude::*;
use rayon::prelude::*;

use crate::data::{EDGE_FEATURES, Scaling, Snapshot, edge_invariants};
use crate::model::Egnn;
use crate::predict::SnapshotPrediction;

/// Receivers per parallel block of the edge pass.
const NODE_BLOCK: usize = 64;
/// Directed edges per GEMM call.
const EDGE_BLOCK: usize = 128;
/// Rows per parallel block of the node passes.
const ROW_BLOCK: usize = 256;

/// y = x W + b, W `[inputs, outputs]` row-major (burn's layout); b zeros without a bias.
#[derive(Debug, Clone)]
struct Dense {
    w: Vec<f32>,
    b: Vec<f32>,
    inputs: usize,
    outputs: usize,
}

impl Dense {
    fn of(l: &Linear) -> Self {
        let w = l.weight.val();
        let [inputs, outputs] = w.dims();
        let values = |t: TensorData| t.try_to_vec::<f32>().expect("burn-flex weights are f32");
        let b = l.bias.as_ref().map_or_else(|| vec![0.0; outputs], |b| values(b.val().to_data()));
        Self { w: values(w.to_data()), b, inputs, outputs }
    }

    /// c `[m, outputs]` = a `[m, inputs]` W, plus b when `bias`, plus c when `accumulate`.
    fn apply(&self, m: usize, a: &[f32], c: &mut [f32], bias: bool, accumulate: bool) {
        let (k, n) = (self.inputs, self.outputs);
        debug_assert!(a.len() >= m * k && c.len() >= m * n);
        for row in c[..m * n].chunks_exact_mut(n) {
            match (accumulate, bias) {
                (false, true) => row.copy_from_slice(&self.b),
                (false, false) => row.fill(0.0),
                (true, true) => row.iter_mut().zip(&self.b).for_each(|(c, b)| *c += b),
                (true, false) => {}
            }
        }
        if m == 0 {
            return;
        }
        // SAFETY: a holds m×k, w k×n and c m×n f32 in row-major order (checked above and
        // by construction); the three do not overlap (c is a distinct &mut).
        unsafe {
            matrixmultiply::sgemm(
                m,
                k,
                n,
                1.0,
                a.as_ptr(),
                k as isize,
                1,
                self.w.as_ptr(),
                n as isize,
                1,
                1.0,
                c.as_mut_ptr(),
                n as isize,
                1,
            );
        }
    }
}

#[derive(Debug, Clone)]
struct Layer {
    receiver: Dense,
    sender: Dense,
    attributes: Dense,
    message: Dense,
    node_self: Dense,
    node_aggregate: Dense,
    node_out: Dense,
}

/// Per-thread scratch rows.
#[derive(Debug, Default)]
struct Scratch {
    a: Vec<f32>,
    b: Vec<f32>,
    c: Vec<f32>,
}

impl Scratch {
    fn ensure(&mut self, len: usize) {
        for v in [&mut self.a, &mut self.b, &mut self.c] {
            if v.len() < len {
                v.resize(len, 0.0);
            }
        }
    }
}

/// A raw pointer that rayon tasks may share to write disjoint elements.
#[derive(Debug, Clone, Copy)]
struct Shared(*mut f32);
// SAFETY: used only to write elements that exactly one task owns (see each use).
unsafe impl Send for Shared {}
// SAFETY: as above.
unsafe impl Sync for Shared {}

/// The EGNN's weights as plain arrays with reusable buffers for its forward pass.
#[derive(Debug)]
pub struct Inference {
    width: usize,
    embedding: Vec<f32>,
    layers: Vec<Layer>,
    force_hidden: Dense,
    force_out: Dense,
    propulsion: Dense,
    scaling: Scaling,
    // Per-snapshot buffers.
    n: usize,
    p: usize,
    features: Vec<f32>,
    unit: Vec<[f32; 2]>,
    senders: Vec<u32>,
    offsets: Vec<u32>,
    order: Vec<u32>,
    cursor: Vec<u32>,
    orientation: Vec<[f32; 2]>,
    h: Vec<f32>,
    h_next: Vec<f32>,
    ar: Vec<f32>,
    asend: Vec<f32>,
    agg: Vec<f32>,
    phi: Vec<f32>,
    prop: Vec<f32>,
    scratch: Vec<Mutex<Scratch>>,
    /// f̂_ij per pair of the last snapshot (force on i from j).
    pub pair_force: Vec<[f64; 2]>,
    /// Σ_j f̂_ij per particle.
    pub interaction: Vec<[f64; 2]>,
    /// The learned propulsion s_force φ_p(h_i) e_i per particle.
    pub propulsion_force: Vec<[f64; 2]>,
    /// F̂_i = interaction + propulsion.
    pub force: Vec<[f64; 2]>,
}

impl Inference {
    /// Copies the weights of `model` (trained with `scaling`; at least one layer).
    pub fn new(model: &Egnn, scaling: &Scaling) -> Self {
        assert!(!model.layers.is_empty(), "an EGNN has at least one message-passing layer");
        let layers = model
            .layers
            .iter()
            .map(|l| Layer {
                receiver: Dense::of(&l.receiver),
                sender: Dense::of(&l.sender),
                attributes: Dense::of(&l.attributes),
                message: Dense::of(&l.message),
                node_self: Dense::of(&l.node_self),
                node_aggregate: Dense::of(&l.node_aggregate),
                node_out: Dense::of(&l.node_out),
            })
            .collect();
        let embedding = model.embedding.val().to_data().try_to_vec::<f32>().expect("burn-flex weights are f32");
        Self {
            width: embedding.len(),
            embedding,
            layers,
            force_hidden: Dense::of(&model.force_hidden),
            force_out: Dense::of(&model.force_out),
            propulsion: Dense::of(&model.propulsion),
            scaling: scaling.clone(),
            n: 0,
            p: 0,
            features: Vec::new(),
            unit: Vec::new(),
            senders: Vec::new(),
            offsets: Vec::new(),
            order: Vec::new(),
            cursor: Vec::new(),
            orientation: Vec::new(),
            h: Vec::new(),
            h_next: Vec::new(),
            ar: Vec::new(),
            asend: Vec::new(),
            agg: Vec::new(),
            phi: Vec::new(),
            prop: Vec::new(),
            scratch: Vec::new(),
            pair_force: Vec::new(),
            interaction: Vec::new(),
            propulsion_force: Vec::new(),
            force: Vec::new(),
        }
    }

    /// Message-passing layers.
    pub fn layers(&self) -> usize {
        self.layers.len()
    }

    /// The scaling the model was trained with.
    pub fn scaling(&self) -> &Scaling {
        &self.scaling
    }

    /// Every weight as (name, shape, row-major values): `embedding` `[W]`, then per layer
    /// ℓ `layers.ℓ.<linear>.weight` `[in, out]` (x W, burn's layout) and `.bias` `[out]`
    /// for receiver, sender, attributes, message, node_self, node_aggregate, node_out,
    /// then `force_hidden`, `force_out`, `propulsion`. Linears without a bias have zeros.
    pub fn weights(&self) -> Vec<(String, Vec<usize>, Vec<f32>)> {
        let mut out = vec![("embedding".to_string(), vec![self.width], self.embedding.clone())];
        let mut push = |name: String, d: &Dense| {
            out.push((format!("{name}.weight"), vec![d.inputs, d.outputs], d.w.clone()));
            out.push((format!("{name}.bias"), vec![d.outputs], d.b.clone()));
        };
        for (l, layer) in self.layers.iter().enumerate() {
            for (name, d) in [
                ("receiver", &layer.receiver),
                ("sender", &layer.sender),
                ("attributes", &layer.attributes),
                ("message", &layer.message),
                ("node_self", &layer.node_self),
                ("node_aggregate", &layer.node_aggregate),
                ("node_out", &layer.node_out),
            ] {
                push(format!("layers.{l}.{name}"), d);
            }
        }
        push("force_hidden".into(), &self.force_hidden);
        push("force_out".into(), &self.force_out);
        push("propulsion".into(), &self.propulsion);
        out
    }

    /// The forward pass on one snapshot; the outputs are in the public fields.
    pub fn run(&mut self, snapshot: &Snapshot) {
        let pairs = &snapshot.pairs;
        let r_ij = &snapshot.r_ij;
        self.run_with(&snapshot.theta, pairs.len(), |k| (pairs[k], r_ij[k]));
    }

    /// The forward pass on one snapshot, as the egnn crate's prediction type.
    pub fn predict(&mut self, snapshot: &Snapshot) -> SnapshotPrediction {
        self.run(snapshot);
        SnapshotPrediction {
            step: snapshot.step,
            pair_force: self.pair_force.clone(),
            force: self.force.clone(),
            interaction: self.interaction.clone(),
        }
    }

    /// The forward pass on `theta.len()` particles and `p` pairs, pair k being
    /// `pair(k)` = ((i, j), r_i − r_j) with i ≠ j < N and r_ij ≠ 0 (minimum image).
    pub fn run_with(&mut self, theta: &[f64], p: usize, pair: impl Fn(usize) -> ([u32; 2], [f64; 2]) + Sync) {
        self.prepare(theta, p, &pair);
        let last = self.layers.len().saturating_sub(1);
        let inv_degree = (1.0 / self.scaling.mean_degree) as f32;
        for l in 0..self.layers.len() {
            self.node_inputs(l);
            self.edges(l, l == last, inv_degree);
            self.node_update(l);
        }
        self.outputs();
    }

    /// Edge features, unit vectors, orientations and the receiver CSR.
    fn prepare(&mut self, theta: &[f64], p: usize, pair: &(impl Fn(usize) -> ([u32; 2], [f64; 2]) + Sync)) {
        let n = theta.len();
        let (w, e) = (self.width, 2 * p);
        self.n = n;
        self.p = p;
        let grow = |v: &mut Vec<f32>, len: usize| {
            v.clear();
            v.resize(len, 0.0);
        };
        grow(&mut self.features, e * EDGE_FEATURES);
        self.unit.resize(p, [0.0; 2]);
        self.senders.resize(e, 0);
        let scaling = &self.scaling;
        let (front, back) = self.features.split_at_mut(p * EDGE_FEATURES);
        let (s_front, s_back) = self.senders.split_at_mut(p);
        front
            .par_chunks_mut(EDGE_FEATURES)
            .zip(back.par_chunks_mut(EDGE_FEATURES))
            .zip(self.unit.par_iter_mut())
            .zip(s_front.par_iter_mut().zip(s_back.par_iter_mut()))
            .enumerate()
            .for_each(|(k, (((ff, fb), u), (sf, sb)))| {
                let ([i, j], d) = pair(k);
                let (fwd, nv) = edge_invariants(theta, i as usize, j as usize, d);
                let (bwd, _) = edge_invariants(theta, j as usize, i as usize, [-d[0], -d[1]]);
                for c in 0..EDGE_FEATURES {
                    ff[c] = ((fwd[c] - scaling.feature_mean[c]) / scaling.feature_std[c]) as f32;
                    fb[c] = ((bwd[c] - scaling.feature_mean[c]) / scaling.feature_std[c]) as f32;
                }
                *u = [nv[0] as f32, nv[1] as f32];
                *sf = j;
                *sb = i;
            });
        // Receiver CSR by counting sort over directed ids 0..E (stable: each receiver's
        // edges in increasing id order).
        self.offsets.clear();
        self.offsets.resize(n + 1, 0);
        for k in 0..p {
            let ([i, j], _) = pair(k);
            self.offsets[i as usize + 1] += 1;
            self.offsets[j as usize + 1] += 1;
        }
        for v in 0..n {
            self.offsets[v + 1] += self.offsets[v];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.offsets[..n]);
        self.order.resize(e, 0);
        for k in 0..p {
            let ([i, j], _) = pair(k);
            let slot = &mut self.cursor[i as usize];
            self.order[*slot as usize] = k as u32;
            *slot += 1;
            let slot = &mut self.cursor[j as usize];
            self.order[*slot as usize] = (p + k) as u32;
            *slot += 1;
        }
        self.orientation.clear();
        self.orientation.extend(theta.iter().map(|t| {
            let (s, c) = t.sin_cos();
            [c as f32, s as f32]
        }));
        for v in [&mut self.h_next, &mut self.ar, &mut self.asend, &mut self.agg] {
            grow(v, n * w);
        }
        self.h.clear();
        for _ in 0..n {
            self.h.extend_from_slice(&self.embedding);
        }
        grow(&mut self.phi, e);
        grow(&mut self.prop, n);
        let threads = rayon::current_num_threads().max(1);
        while self.scratch.len() < threads {
            self.scratch.push(Mutex::new(Scratch::default()));
        }
        let rows = EDGE_BLOCK.max(ROW_BLOCK) * w.max(EDGE_FEATURES);
        for s in &self.scratch {
            s.lock().expect("scratch lock").ensure(rows);
        }
    }

    fn scratch(&self) -> std::sync::MutexGuard<'_, Scratch> {
        let t = rayon::current_thread_index().unwrap_or(0) % self.scratch.len();
        self.scratch[t].lock().expect("scratch lock")
    }

    /// A_r = h W_r + b₁ and A_s = h W_s.
    fn node_inputs(&mut self, l: usize) {
        let w = self.width;
        let layer = &self.layers[l];
        let h = &self.h;
        self.ar.par_chunks_mut(ROW_BLOCK * w).zip(self.asend.par_chunks_mut(ROW_BLOCK * w)).enumerate().for_each(
            |(b, (ar, asend))| {
                let rows = ar.len() / w;
                let x = &h[b * ROW_BLOCK * w..(b * ROW_BLOCK + rows) * w];
                layer.receiver.apply(rows, x, ar, true, false);
                layer.sender.apply(rows, x, asend, false, false);
            },
        );
    }

    /// Messages and aggregates of layer `l`; on the last layer also φ per directed edge.
    fn edges(&mut self, l: usize, last: bool, inv_degree: f32) {
        let w = self.width;
        let mut agg = std::mem::take(&mut self.agg);
        let mut phi_buf = std::mem::take(&mut self.phi);
        let phi = Shared(phi_buf.as_mut_ptr());
        let this = &*self;
        let layer = &this.layers[l];
        agg.par_chunks_mut(NODE_BLOCK * w).enumerate().for_each(|(b, agg)| {
            let phi = phi;
            let mut guard = this.scratch();
            let Scratch { a: pre, b: msg, c: hid } = &mut *guard;
            agg.fill(0.0);
            let v0 = b * NODE_BLOCK;
            let v1 = v0 + agg.len() / w;
            let (e0, e1) = (this.offsets[v0] as usize, this.offsets[v1] as usize);
            let mut receiver = v0;
            let mut feats = [0f32; EDGE_BLOCK * EDGE_FEATURES];
            let mut receivers = [0usize; EDGE_BLOCK];
            let mut start = e0;
            while start < e1 {
                let end = (start + EDGE_BLOCK).min(e1);
                let m = end - start;
                for (row, pos) in (start..end).enumerate() {
                    while this.offsets[receiver + 1] as usize <= pos {
                        receiver += 1;
                    }
                    receivers[row] = receiver;
                    let e = this.order[pos] as usize;
                    feats[row * EDGE_FEATURES..(row + 1) * EDGE_FEATURES]
                        .copy_from_slice(&this.features[e * EDGE_FEATURES..(e + 1) * EDGE_FEATURES]);
                }
                layer.attributes.apply(m, &feats[..m * EDGE_FEATURES], pre, false, false);
                for (row, pos) in (start..end).enumerate() {
                    let (r, s) = (receivers[row], this.senders[this.order[pos] as usize] as usize);
                    let out = &mut pre[row * w..(row + 1) * w];
                    let (ar, asend) = (&this.ar[r * w..(r + 1) * w], &this.asend[s * w..(s + 1) * w]);
                    for c in 0..w {
                        out[c] = (out[c] + ar[c] + asend[c]).max(0.0);
                    }
                }
                layer.message.apply(m, pre, msg, true, false);
                msg[..m * w].iter_mut().for_each(|x| *x = x.max(0.0));
                for row in 0..m {
                    let r = receivers[row] - v0;
                    let dst = &mut agg[r * w..(r + 1) * w];
                    dst.iter_mut().zip(&msg[row * w..(row + 1) * w]).for_each(|(d, m)| *d += m);
                }
                if last {
                    this.force_hidden.apply(m, msg, hid, true, false);
                    for (row, pos) in (start..end).enumerate() {
                        let x = &hid[row * w..(row + 1) * w];
                        let mut v = this.force_out.b[0];
                        for c in 0..w {
                            v += x[c].max(0.0) * this.force_out.w[c];
                        }
                        let e = this.order[pos] as usize;
                        // SAFETY: directed edge e has one receiver, in this block only, so
                        // no other task writes phi[e]; phi holds 2P elements and e < 2P.
                        unsafe { *phi.0.add(e) = v };
                    }
                }
                start = end;
            }
            agg.iter_mut().for_each(|x| *x *= inv_degree);
        });
        self.agg = agg;
        self.phi = phi_buf;
    }

    /// h ← h + φ_h(h, agg).
    fn node_update(&mut self, l: usize) {
        let w = self.width;
        let mut next = std::mem::take(&mut self.h_next);
        let this = &*self;
        let layer = &this.layers[l];
        next.par_chunks_mut(ROW_BLOCK * w).enumerate().for_each(|(b, out)| {
            let rows = out.len() / w;
            let range = b * ROW_BLOCK * w..(b * ROW_BLOCK + rows) * w;
            let mut guard = this.scratch();
            let u = &mut guard.a;
            layer.node_aggregate.apply(rows, &this.agg[range.clone()], u, false, false);
            layer.node_self.apply(rows, &this.h[range.clone()], u, true, true);
            u[..rows * w].iter_mut().for_each(|x| *x = x.max(0.0));
            layer.node_out.apply(rows, u, out, true, false);
            out.iter_mut().zip(&this.h[range]).for_each(|(o, h)| *o += h);
        });
        self.h_next = std::mem::replace(&mut self.h, next);
    }

    /// Pair forces, interactions, propulsion and totals (f32 arithmetic as in burn, stored
    /// as f64).
    fn outputs(&mut self) {
        let (n, p, w) = (self.n, self.p, self.width);
        let h = &self.h;
        self.prop.par_chunks_mut(ROW_BLOCK).enumerate().for_each(|(b, out)| {
            let rows = out.len();
            self.propulsion.apply(rows, &h[b * ROW_BLOCK * w..(b * ROW_BLOCK + rows) * w], out, true, false);
        });
        let half = (0.5 * self.scaling.pair_scale) as f32;
        let (phi, unit) = (&self.phi, &self.unit);
        self.pair_force.resize(p, [0.0; 2]);
        self.pair_force.par_iter_mut().enumerate().for_each(|(k, f)| {
            let mag = (phi[k] + phi[p + k]) * half;
            *f = [(unit[k][0] * mag) as f64, (unit[k][1] * mag) as f64];
        });
        let fs = self.scaling.force_scale as f32;
        let (offsets, order) = (&self.offsets, &self.order);
        let (prop, orientation, pair_force) = (&self.prop, &self.orientation, &self.pair_force);
        self.interaction.resize(n, [0.0; 2]);
        self.propulsion_force.resize(n, [0.0; 2]);
        self.force.resize(n, [0.0; 2]);
        self.interaction
            .par_iter_mut()
            .zip(self.propulsion_force.par_iter_mut())
            .zip(self.force.par_iter_mut())
            .enumerate()
            .for_each(|(v, ((inter, pr), total))| {
                let mut s = [0f32; 2];
                for &e in &order[offsets[v] as usize..offsets[v + 1] as usize] {
                    let e = e as usize;
                    let (k, sign) = if e < p { (e, 1.0f32) } else { (e - p, -1.0) };
                    s[0] += sign * pair_force[k][0] as f32;
                    s[1] += sign * pair_force[k][1] as f32;
                }
                let a = prop[v] * fs;
                let q = [orientation[v][0] * a, orientation[v][1] * a];
                *inter = [s[0] as f64, s[1] as f64];
                *pr = [q[0] as f64, q[1] as f64];
                *total = [(s[0] + q[0]) as f64, (s[1] + q[1]) as f64];
            });
    }
}
