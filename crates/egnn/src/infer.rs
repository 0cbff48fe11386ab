//! Inference outside burn: the trained EGNN's forward pass (see [`crate::model`]) in plain
//! f32 on the CPU, for prediction and learned-force rollouts at any particle count.
//!
//! Training needs burn's autodiff; inference does not, and at 10⁵ particles (2.8·10⁶
//! directed edges) burn's forward pass would hold several `[E, W]` tensors at once. Here
//! the directed edges are grouped by receiver (a CSR built once per snapshot, nodes
//! numbered breadth-first so that neighbours sit close in memory) and each receiver's
//! messages are computed block by block, summed into its aggregate at once and dropped,
//! so memory is O(N·W + E) and no `[E, W]` array exists:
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
pub(crate) struct Dense {
    pub(crate) w: Vec<f32>,
    pub(crate) b: Vec<f32>,
    pub(crate) inputs: usize,
    pub(crate) outputs: usize,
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
    pub(crate) fn apply(&self, m: usize, a: &[f32], c: &mut [f32], bias: bool, accumulate: bool) {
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
pub(crate) struct Layer {
    pub(crate) receiver: Dense,
    pub(crate) sender: Dense,
    pub(crate) attributes: Dense,
    pub(crate) message: Dense,
    pub(crate) node_self: Dense,
    pub(crate) node_aggregate: Dense,
    pub(crate) node_out: Dense,
}

/// The per-layer node arrays a recording forward pass keeps for [`crate::backprop`]
/// (`[N, W]` each, new node order): the layer's input h, its aggregate (1/k̄) Σ_j m_ij and
/// the node update's hidden ReLU(agg W₄' + h W₃' + b₃).
#[derive(Debug, Default)]
pub(crate) struct Tape {
    pub(crate) h: Vec<Vec<f32>>,
    pub(crate) agg: Vec<Vec<f32>>,
    pub(crate) u: Vec<Vec<f32>>,
}

/// Per-thread scratch rows.
#[derive(Debug, Default)]
pub(crate) struct Scratch {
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
pub(crate) struct Shared(pub(crate) *mut f32);
// SAFETY: used only to write elements that exactly one task owns (see each use).
unsafe impl Send for Shared {}
// SAFETY: as above.
unsafe impl Sync for Shared {}

/// The EGNN's weights as plain arrays with reusable buffers for its forward pass.
#[derive(Debug)]
pub struct Inference {
    pub(crate) width: usize,
    pub(crate) embedding: Vec<f32>,
    pub(crate) layers: Vec<Layer>,
    pub(crate) force_hidden: Dense,
    pub(crate) force_out: Dense,
    pub(crate) propulsion: Dense,
    pub(crate) scaling: Scaling,
    // Per-snapshot buffers.
    pub(crate) n: usize,
    pub(crate) p: usize,
    /// Edge features in CSR order (position `pos` is directed edge `order[pos]`).
    pub(crate) features: Vec<f32>,
    pub(crate) unit: Vec<[f32; 2]>,
    /// Sender (new id) of each CSR position.
    pub(crate) senders: Vec<u32>,
    /// Receiver CSR over the new ids: `offsets[v]..offsets[v + 1]`.
    pub(crate) offsets: Vec<u32>,
    /// Directed edge id at each CSR position.
    pub(crate) order: Vec<u32>,
    /// CSR position of each directed edge.
    pub(crate) position: Vec<u32>,
    /// The same CSR over the input ids, and its fill cursor.
    pub(crate) offsets_in: Vec<u32>,
    pub(crate) order_in: Vec<u32>,
    pub(crate) cursor: Vec<u32>,
    /// New id → input id (breadth-first order), and its inverse.
    pub(crate) perm: Vec<u32>,
    pub(crate) rank: Vec<u32>,
    /// Per-node outputs in the new order before they are put back in input order.
    pub(crate) node_out: Vec<[[f32; 2]; 2]>,
    pub(crate) orientation: Vec<[f32; 2]>,
    pub(crate) h: Vec<f32>,
    pub(crate) h_next: Vec<f32>,
    pub(crate) ar: Vec<f32>,
    pub(crate) asend: Vec<f32>,
    pub(crate) agg: Vec<f32>,
    pub(crate) phi: Vec<f32>,
    pub(crate) prop: Vec<f32>,
    pub(crate) scratch: Vec<Mutex<Scratch>>,
    /// The node update's hidden layer of the current layer, `[N, W]`.
    pub(crate) u: Vec<f32>,
    /// Kept by a recording pass ([`Self::record`]), else `None`.
    pub(crate) tape: Option<Tape>,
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
            position: Vec::new(),
            offsets_in: Vec::new(),
            order_in: Vec::new(),
            cursor: Vec::new(),
            perm: Vec::new(),
            rank: Vec::new(),
            node_out: Vec::new(),
            orientation: Vec::new(),
            h: Vec::new(),
            h_next: Vec::new(),
            ar: Vec::new(),
            asend: Vec::new(),
            agg: Vec::new(),
            phi: Vec::new(),
            prop: Vec::new(),
            scratch: Vec::new(),
            u: Vec::new(),
            tape: None,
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
        let layers = self.layers.len();
        if let Some(tape) = &mut self.tape {
            for v in [&mut tape.h, &mut tape.agg, &mut tape.u] {
                v.resize_with(layers, Vec::new);
            }
        }
        for l in 0..layers {
            if let Some(tape) = &mut self.tape {
                tape.h[l].clone_from(&self.h);
            }
            self.node_inputs(l);
            self.edges(l, l == last, inv_degree);
            self.node_update(l);
            if let Some(tape) = &mut self.tape {
                tape.agg[l].clone_from(&self.agg);
                tape.u[l].clone_from(&self.u);
            }
        }
        self.outputs();
    }

    /// The receiver CSR in breadth-first node order, edge features and senders in CSR
    /// order, unit vectors, orientations and the first layer's input.
    ///
    /// Input ids are usually unrelated to position, so gathering A_s[j] by input id would
    /// touch rows all over the `[N, W]` arrays once they outgrow the caches. Numbering the
    /// nodes in breadth-first order over the graph puts a node's neighbours within one
    /// front of it (of the order of √N nodes in two dimensions), and storing the edge
    /// data in CSR order makes every per-edge read sequential.
    fn prepare(&mut self, theta: &[f64], p: usize, pair: &(impl Fn(usize) -> ([u32; 2], [f64; 2]) + Sync)) {
        let n = theta.len();
        let (w, e) = (self.width, 2 * p);
        self.n = n;
        self.p = p;
        let endpoints = |edge: usize| {
            let ([i, j], _) = pair(edge % p.max(1));
            if edge < p { (i as usize, j as usize) } else { (j as usize, i as usize) }
        };
        // CSR over the input ids, by counting sort over directed ids 0..E (stable).
        self.offsets_in.clear();
        self.offsets_in.resize(n + 1, 0);
        for k in 0..p {
            let ([i, j], _) = pair(k);
            self.offsets_in[i as usize + 1] += 1;
            self.offsets_in[j as usize + 1] += 1;
        }
        for v in 0..n {
            self.offsets_in[v + 1] += self.offsets_in[v];
        }
        self.cursor.clear();
        self.cursor.extend_from_slice(&self.offsets_in[..n]);
        self.order_in.resize(e, 0);
        for edge in 0..e {
            let slot = &mut self.cursor[endpoints(edge).0];
            self.order_in[*slot as usize] = edge as u32;
            *slot += 1;
        }
        // Breadth-first numbering, component by component from the lowest unvisited id.
        self.rank.clear();
        self.rank.resize(n, u32::MAX);
        self.perm.clear();
        let mut head = 0;
        for start in 0..n {
            if self.rank[start] != u32::MAX {
                continue;
            }
            self.rank[start] = self.perm.len() as u32;
            self.perm.push(start as u32);
            while head < self.perm.len() {
                let v = self.perm[head] as usize;
                head += 1;
                for &edge in &self.order_in[self.offsets_in[v] as usize..self.offsets_in[v + 1] as usize] {
                    let s = endpoints(edge as usize).1;
                    if self.rank[s] == u32::MAX {
                        self.rank[s] = self.perm.len() as u32;
                        self.perm.push(s as u32);
                    }
                }
            }
        }
        // The CSR over the new ids: node v's edges are those of input node perm[v].
        self.offsets.clear();
        self.offsets.push(0);
        self.order.clear();
        for v in 0..n {
            let old = self.perm[v] as usize;
            self.order
                .extend_from_slice(&self.order_in[self.offsets_in[old] as usize..self.offsets_in[old + 1] as usize]);
            self.offsets.push(self.order.len() as u32);
        }
        self.position.resize(e, 0);
        for (pos, &edge) in self.order.iter().enumerate() {
            self.position[edge as usize] = pos as u32;
        }
        let grow = |v: &mut Vec<f32>, len: usize| {
            v.clear();
            v.resize(len, 0.0);
        };
        grow(&mut self.features, e * EDGE_FEATURES);
        self.senders.resize(e, 0);
        let (scaling, order, rank) = (&self.scaling, &self.order, &self.rank);
        self.features.par_chunks_mut(EDGE_FEATURES).zip(self.senders.par_iter_mut()).enumerate().for_each(
            |(pos, (f, sender))| {
                let edge = order[pos] as usize;
                let (_, d) = pair(edge % p);
                let (r, s) = endpoints(edge);
                let d = if edge < p { d } else { [-d[0], -d[1]] };
                let (inv, _) = edge_invariants(theta, r, s, d);
                for c in 0..EDGE_FEATURES {
                    f[c] = ((inv[c] - scaling.feature_mean[c]) / scaling.feature_std[c]) as f32;
                }
                *sender = rank[s];
            },
        );
        self.unit.resize(p, [0.0; 2]);
        self.unit.par_iter_mut().enumerate().for_each(|(k, u)| {
            let ([i, j], d) = pair(k);
            let (_, nv) = edge_invariants(theta, i as usize, j as usize, d);
            *u = [nv[0] as f32, nv[1] as f32];
        });
        self.orientation.clear();
        self.orientation.extend(self.perm.iter().map(|&old| {
            let (s, c) = theta[old as usize].sin_cos();
            [c as f32, s as f32]
        }));
        for v in [&mut self.h_next, &mut self.ar, &mut self.asend, &mut self.agg, &mut self.u] {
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

    pub(crate) fn scratch(&self) -> std::sync::MutexGuard<'_, Scratch> {
        let t = rayon::current_thread_index().unwrap_or(0) % self.scratch.len();
        self.scratch[t].lock().expect("scratch lock")
    }

    /// A_r = h W_r + b₁ and A_s = h W_s.
    pub(crate) fn node_inputs(&mut self, l: usize) {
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

    /// The messages of CSR positions `start..end` under `layer`: their receivers in
    /// `receivers` (found from node `receiver` on, which advances), m₁ = ReLU(a_ij W_a +
    /// A_r[i] + A_s[j]) in `pre` and m = ReLU(m₁ W₂ + b₂) in `msg`, rows in CSR order.
    /// A_r and A_s are those of [`Self::node_inputs`].
    pub(crate) fn messages(
        &self,
        layer: &Layer,
        (start, end): (usize, usize),
        receiver: &mut usize,
        receivers: &mut [usize],
        pre: &mut [f32],
        msg: &mut [f32],
    ) {
        let (w, m) = (self.width, end - start);
        for (row, pos) in (start..end).enumerate() {
            while self.offsets[*receiver + 1] as usize <= pos {
                *receiver += 1;
            }
            receivers[row] = *receiver;
        }
        let feats = &self.features[start * EDGE_FEATURES..end * EDGE_FEATURES];
        layer.attributes.apply(m, feats, pre, false, false);
        for (row, pos) in (start..end).enumerate() {
            let (r, s) = (receivers[row], self.senders[pos] as usize);
            let out = &mut pre[row * w..(row + 1) * w];
            let (ar, asend) = (&self.ar[r * w..(r + 1) * w], &self.asend[s * w..(s + 1) * w]);
            for c in 0..w {
                out[c] = (out[c] + ar[c] + asend[c]).max(0.0);
            }
        }
        layer.message.apply(m, pre, msg, true, false);
        msg[..m * w].iter_mut().for_each(|x| *x = x.max(0.0));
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
            let mut receivers = [0usize; EDGE_BLOCK];
            let mut start = e0;
            while start < e1 {
                let end = (start + EDGE_BLOCK).min(e1);
                let m = end - start;
                this.messages(layer, (start, end), &mut receiver, &mut receivers, pre, msg);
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
                        // SAFETY: CSR position pos lies in this block's range
                        // offsets[v0]..offsets[v1], which no other task touches; phi holds
                        // 2P elements and pos < 2P.
                        unsafe { *phi.0.add(pos) = v };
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
        let mut hidden = std::mem::take(&mut self.u);
        let this = &*self;
        let layer = &this.layers[l];
        next.par_chunks_mut(ROW_BLOCK * w).zip(hidden.par_chunks_mut(ROW_BLOCK * w)).enumerate().for_each(
            |(b, (out, u))| {
                let rows = out.len() / w;
                let range = b * ROW_BLOCK * w..(b * ROW_BLOCK + rows) * w;
                layer.node_aggregate.apply(rows, &this.agg[range.clone()], u, false, false);
                layer.node_self.apply(rows, &this.h[range.clone()], u, true, true);
                u.iter_mut().for_each(|x| *x = x.max(0.0));
                layer.node_out.apply(rows, u, out, true, false);
                out.iter_mut().zip(&this.h[range]).for_each(|(o, h)| *o += h);
            },
        );
        self.u = hidden;
        self.h_next = std::mem::replace(&mut self.h, next);
    }

    /// Pair forces, interactions, propulsion and totals (f32 arithmetic as in burn, stored
    /// as f64, per particle in input order).
    fn outputs(&mut self) {
        let (n, p, w) = (self.n, self.p, self.width);
        let h = &self.h;
        self.prop.par_chunks_mut(ROW_BLOCK).enumerate().for_each(|(b, out)| {
            let rows = out.len();
            self.propulsion.apply(rows, &h[b * ROW_BLOCK * w..(b * ROW_BLOCK + rows) * w], out, true, false);
        });
        let half = (0.5 * self.scaling.pair_scale) as f32;
        let (phi, unit, position) = (&self.phi, &self.unit, &self.position);
        self.pair_force.resize(p, [0.0; 2]);
        self.pair_force.par_iter_mut().enumerate().for_each(|(k, f)| {
            let mag = (phi[position[k] as usize] + phi[position[p + k] as usize]) * half;
            *f = [(unit[k][0] * mag) as f64, (unit[k][1] * mag) as f64];
        });
        let fs = self.scaling.force_scale as f32;
        let (offsets, order) = (&self.offsets, &self.order);
        let (prop, orientation, pair_force) = (&self.prop, &self.orientation, &self.pair_force);
        self.node_out.resize(n, [[0.0; 2]; 2]);
        self.node_out.par_iter_mut().enumerate().for_each(|(v, out)| {
            let mut s = [0f32; 2];
            for &e in &order[offsets[v] as usize..offsets[v + 1] as usize] {
                let e = e as usize;
                let (k, sign) = if e < p { (e, 1.0f32) } else { (e - p, -1.0) };
                s[0] += sign * pair_force[k][0] as f32;
                s[1] += sign * pair_force[k][1] as f32;
            }
            let a = prop[v] * fs;
            *out = [s, [orientation[v][0] * a, orientation[v][1] * a]];
        });
        self.interaction.resize(n, [0.0; 2]);
        self.propulsion_force.resize(n, [0.0; 2]);
        self.force.resize(n, [0.0; 2]);
        for (v, &[s, q]) in self.node_out.iter().enumerate() {
            let old = self.perm[v] as usize;
            self.interaction[old] = [s[0] as f64, s[1] as f64];
            self.propulsion_force[old] = [q[0] as f64, q[1] as f64];
            self.force[old] = [(s[0] + q[0]) as f64, (s[1] + q[1]) as f64];
        }
    }
}
