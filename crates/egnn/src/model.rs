//! The E(2)-equivariant graph network (Satorras, Hoogeboom and Welling, "E(n) Equivariant
//! Graph Neural Networks", ICML 2021), specialised to pair forces with fixed positions.
//!
//! Layer ℓ (h⁰_i is one learned vector shared by all particles: a particle alone has no
//! invariant feature), with a_ij the standardised invariants of the directed edge
//! (receiver i, sender j; see [`crate::data`]):
//!
//! ```text
//! m_ij = φ_m(h_i, h_j, a_ij) = ReLU(W₂ ReLU(W_r h_i + W_s h_j + W_a a_ij + b₁) + b₂)
//! h_i  ← h_i + φ_h(h_i, (1/k̄) Σ_j m_ij),   φ_h(x, y) = W₄ ReLU(W₃ [x, y] + b₃) + b₄
//! ```
//!
//! k̄ is the training split's mean degree (a fixed normaliser). W_r h_i and W_s h_j are
//! computed per node and gathered per edge, which equals a linear layer on the
//! concatenation [h_i, h_j, a_ij] at a fraction of the cost; in the first layer, where all
//! h⁰_i are equal, W_r h⁰ + W_s h⁰ is a single row added to every edge. The outputs, from the last
//! layer's messages:
//!
//! ```text
//! f̂_ij = s_pair · ½ (φ_f(m_ij) + φ_f(m_ji)) n_ij,     n_ij = r_ij / |r_ij|
//! F̂_i  = Σ_j f̂_ij + s_force · φ_p(h_i) e_i
//! ```
//!
//! with s_pair, s_force the output scales of [`crate::data::Scaling`]. Every learned
//! function sees invariants only and every vector output is a scalar times n_ij or e_i,
//! so the network is E(2)-equivariant; the symmetrised scalar times n_ij makes
//! f̂_ji = −f̂_ij exact (the reverse direction's unit vector is the negated forward one).
//!
//! ReLU rather than SiLU: burn-flex evaluates transcendental functions one scalar at a
//! time, which made a SiLU step about twice as slow (STACK.md).

use burn::module::Param;
use burn::nn::{Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::relu;
use burn::tensor::{Distribution, IndexingUpdateOp};

use crate::data::{EDGE_FEATURES, GraphBatch};

/// Network sizes.
#[derive(Config, Debug)]
pub struct EgnnConfig {
    /// Hidden width of h and m.
    #[config(default = 64)]
    pub width: usize,
    /// Number of message-passing layers.
    #[config(default = 3)]
    pub layers: usize,
}

impl EgnnConfig {
    /// Builds the network on `device` (seed the device first for reproducible weights).
    pub fn init(&self, device: &Device) -> Egnn {
        let w = self.width;
        let lin = |i: usize, o: usize, bias: bool| LinearConfig::new(i, o).with_bias(bias).init(device);
        let layers = (0..self.layers)
            .map(|_| EgnnLayer {
                receiver: lin(w, w, true),
                sender: lin(w, w, false),
                attributes: lin(EDGE_FEATURES, w, false),
                message: lin(w, w, true),
                node_self: lin(w, w, true),
                node_aggregate: lin(w, w, false),
                node_out: lin(w, w, true),
            })
            .collect();
        Egnn {
            embedding: Param::from_tensor(Tensor::random([1, w], Distribution::Normal(0.0, 1.0), device)),
            layers,
            force_hidden: lin(w, w, true),
            force_out: lin(w, 1, true),
            propulsion: lin(w, 1, true),
        }
    }
}

/// One message-passing layer (see the module docs).
#[derive(Module, Debug)]
pub struct EgnnLayer {
    pub(crate) receiver: Linear,
    pub(crate) sender: Linear,
    pub(crate) attributes: Linear,
    pub(crate) message: Linear,
    pub(crate) node_self: Linear,
    pub(crate) node_aggregate: Linear,
    pub(crate) node_out: Linear,
}

impl EgnnLayer {
    /// One layer: returns the updated node features and the messages.
    ///
    /// # Shapes
    /// h `[N, W]` → (h `[N, W]`, m `[E, W]`).
    fn forward(&self, h: Tensor<2>, batch: &GraphBatch, inv_degree: f64) -> (Tensor<2>, Tensor<2>) {
        let hr = self.receiver.forward(h.clone()).select(0, batch.receivers.clone());
        let hs = self.sender.forward(h.clone()).select(0, batch.senders.clone());
        let m = relu(hr + hs + self.attributes.forward(batch.edge_features.clone()));
        self.update(h, m, batch, inv_degree)
    }

    /// The first layer, where every particle has the same features h⁰ `[1, W]`: W_r h_i +
    /// W_s h_j + b₁ is one row for all edges, added by broadcasting instead of two gathers
    /// (and, in the backward pass, one column sum instead of two scatter-adds). Same
    /// values as [`Self::forward`] on h⁰ expanded to `[N, W]`.
    ///
    /// # Shapes
    /// h⁰ `[1, W]` → (h `[N, W]`, m `[E, W]`).
    fn forward_uniform(&self, h0: Tensor<2>, batch: &GraphBatch, inv_degree: f64) -> (Tensor<2>, Tensor<2>) {
        let node = self.receiver.forward(h0.clone()) + self.sender.forward(h0.clone());
        let m = relu(self.attributes.forward(batch.edge_features.clone()) + node);
        self.update(h0, m, batch, inv_degree)
    }

    /// The second message linear, the aggregation and the residual node update; `h` is
    /// `[N, W]`, or `[1, W]` when all particles share it (broadcast).
    fn update(&self, h: Tensor<2>, pre: Tensor<2>, batch: &GraphBatch, inv_degree: f64) -> (Tensor<2>, Tensor<2>) {
        let n = batch.num_nodes();
        let w = h.dims()[1];
        let m = relu(self.message.forward(pre));
        let agg = Tensor::<2>::zeros([n, w], &h.device()).select_assign(
            0,
            batch.receivers.clone(),
            m.clone(),
            IndexingUpdateOp::Add,
        );
        let agg = agg.mul_scalar(inv_degree);
        let u = relu(self.node_aggregate.forward(agg) + self.node_self.forward(h.clone()));
        (self.node_out.forward(u) + h, m)
    }
}

/// The EGNN (see the module docs).
#[derive(Module, Debug)]
pub struct Egnn {
    pub(crate) embedding: Param<Tensor<2>>,
    pub(crate) layers: Vec<EgnnLayer>,
    pub(crate) force_hidden: Linear,
    pub(crate) force_out: Linear,
    pub(crate) propulsion: Linear,
}

/// Outputs of one forward pass, in physical force units.
///
/// # Shapes
/// N nodes, P pairs, E = 2P directed edges of the batch.
#[derive(Debug, Clone)]
pub struct EgnnOutput {
    /// f̂_ij for the batch's pairs (force on i from j, i < j), `[P, 2]`: row k is pair k of
    /// the batch, i.e. edge id k − pair_offsets[s] of snapshot s.
    pub pair_force: Tensor<2>,
    /// The symmetrised scalar s_pair · ½(φ_f(m_ij) + φ_f(m_ji)), `[P, 1]` (f̂_ij = it · n_ij).
    pub pair_magnitude: Tensor<2>,
    /// The force on each directed edge's receiver from its sender, `[E, 2]`; rows P..2P
    /// are exactly minus rows 0..P.
    pub edge_force: Tensor<2>,
    /// Σ_j f̂_ij per particle, `[N, 2]`.
    pub interaction: Tensor<2>,
    /// The learned propulsion s_force · φ_p(h_i) e_i, `[N, 2]`.
    pub propulsion: Tensor<2>,
    /// F̂_i = interaction + propulsion, `[N, 2]`.
    pub force: Tensor<2>,
    /// Final node features h_i, `[N, W]` (for models stacked on top).
    pub node_features: Tensor<2>,
}

impl Egnn {
    /// Hidden width.
    pub fn width(&self) -> usize {
        self.embedding.val().dims()[1]
    }

    /// The forward pass on a batch.
    ///
    /// # Shapes
    /// See [`EgnnOutput`].
    pub fn forward(&self, batch: &GraphBatch) -> EgnnOutput {
        let n = batch.num_nodes();
        let p = batch.num_pairs();
        let w = self.width();
        let device = batch.edge_features.device();
        let inv_degree = 1.0 / batch.scaling.mean_degree;
        let h0 = self.embedding.val();
        let (mut h, mut m) = match self.layers.first() {
            Some(first) => first.forward_uniform(h0, batch, inv_degree),
            None => (h0.expand([n, w]), Tensor::<2>::zeros([2 * p, w], &device)),
        };
        for layer in self.layers.iter().skip(1) {
            (h, m) = layer.forward(h, batch, inv_degree);
        }
        let phi = self.force_out.forward(relu(self.force_hidden.forward(m)));
        let forward = phi.clone().slice(0..p);
        let backward = phi.slice(p..2 * p);
        let magnitude = (forward + backward).mul_scalar(0.5 * batch.scaling.pair_scale);
        let magnitude_dir = Tensor::cat(vec![magnitude.clone(), magnitude.clone()], 0);
        let edge_force = batch.edge_unit.clone() * magnitude_dir;
        let pair_force = edge_force.clone().slice(0..p);
        let interaction = Tensor::<2>::zeros([n, 2], &device).select_assign(
            0,
            batch.receivers.clone(),
            edge_force.clone(),
            IndexingUpdateOp::Add,
        );
        let propulsion =
            batch.orientation.clone() * self.propulsion.forward(h.clone()).mul_scalar(batch.scaling.force_scale);
        EgnnOutput {
            pair_force,
            pair_magnitude: magnitude,
            edge_force,
            force: interaction.clone() + propulsion.clone(),
            interaction,
            propulsion,
            node_features: h,
        }
    }
}
