//! The refinement network and the joint model.
//!
//! ```text
//! h₀ = tanh(W₀ φ(z) + b₀)                       φ: the Fourier features of crate::fourier
//! h_k = h_{k−1} + tanh(W_k h_{k−1} + b_k)       k = 1..layers (residual, default 2)
//! ΔF_i = s_force · (W_out h_L + b_out)          W_out, b_out start at zero
//! F̃_i = Σ_j f̂_ij + propulsion_i + ΔF_i          (the EGNN gives the first two terms)
//! ```
//!
//! The output layer starts at zero, so an untrained joint model predicts exactly what its
//! EGNN predicts and the refinement grows only as far as the data ask. It models what the
//! pair law cannot: the traction κ σ(r_i)·e_i of the local fluid stress (model.md §3). With
//! `refine_inputs = "paper"` it sees absolute coordinates (x, y, θ, σxx, σxy) and answers
//! in the lab frame; with `"local"` it sees θ and σ·e in the particle's frame and answers
//! along (e_i, e_i⊥), rotated back: ΔF_i = o₀ e_i + o₁ e_i⊥.
//!
//! tanh is evaluated by burn-flex one scalar at a time (STACK.md); at one row per particle
//! (not per edge) that costs little.

use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::IndexingUpdateOp;
use burn::tensor::activation::{relu, sigmoid, softmax, tanh};
use egnn::{Egnn, EgnnConfig, EgnnOutput, GraphBatch};
use serde::{Deserialize, Serialize};
use shared::scene::RefineInputs;

/// Sizes of the refinement network.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RefinementConfig {
    /// Rows of the Fourier matrix B (the network sees twice as many features).
    pub fourier_features: usize,
    /// Standard deviation s of B's entries.
    pub fourier_scale: f64,
    /// Hidden width.
    pub width: usize,
    /// Residual tanh layers after the input layer (the study's 2).
    pub layers: usize,
    /// Which inputs it sees, and in which frame it answers.
    #[serde(default = "paper_inputs")]
    pub inputs: RefineInputs,
}

fn paper_inputs() -> RefineInputs {
    RefineInputs::Paper
}

impl RefinementConfig {
    /// Builds the network for `inputs` features on `device`.
    pub fn init(&self, inputs: usize, device: &Device) -> Refinement {
        let w = self.width;
        Refinement {
            input: LinearConfig::new(inputs, w).init(device),
            hidden: (0..self.layers).map(|_| LinearConfig::new(w, w).init(device)).collect(),
            output: LinearConfig::new(w, 2).with_initializer(Initializer::Zeros).init(device),
            local: self.inputs == RefineInputs::Local,
        }
    }
}

/// The residual tanh MLP (see the module docs).
#[derive(Module, Debug)]
pub struct Refinement {
    input: Linear,
    hidden: Vec<Linear>,
    output: Linear,
    /// Answers in the particle's frame (`refine_inputs = "local"`).
    local: bool,
}

impl Refinement {
    /// ΔF in units of the force scale.
    ///
    /// # Shapes
    /// features `[N, 2m]` → `[N, 2]`.
    pub fn forward(&self, features: Tensor<2>) -> Tensor<2> {
        let mut h = tanh(self.input.forward(features));
        for layer in &self.hidden {
            h = h.clone() + tanh(layer.forward(h));
        }
        self.output.forward(h)
    }

    /// ΔF in the lab frame, in units of the force scale: [`Self::forward`], rotated from
    /// the particle frame by the orientations `e` `[N, 2]` when the inputs are local.
    pub fn forward_lab(&self, features: Tensor<2>, e: &Tensor<2>) -> Tensor<2> {
        let o = self.forward(features);
        if !self.local {
            return o;
        }
        let n = o.dims()[0];
        let (o0, o1) = (o.clone().slice([0..n, 0..1]), o.slice([0..n, 1..2]));
        let (ex, ey) = (e.clone().slice([0..n, 0..1]), e.clone().slice([0..n, 1..2]));
        Tensor::cat(vec![o0.clone() * ex.clone() - o1.clone() * ey.clone(), o0 * ey + o1 * ex], 1)
    }
}

/// Hard-concrete gate constants (Louizos, Welling and Kingma, "Learning sparse neural
/// networks through L0 regularization", ICLR 2018): stretch interval (γ, ζ) = (−0.1, 1.1)
/// and temperature β = 2/3, the paper's values.
pub const GATE_GAMMA: f64 = -0.1;
/// Upper end ζ of the stretch interval.
pub const GATE_ZETA: f64 = 1.1;
/// Temperature β.
pub const GATE_BETA: f64 = 2.0 / 3.0;

/// Per-edge gate head of condition (iv): log α_ij from the EGNN's final node features
/// and the edge invariants, symmetric in i and j,
/// log α_ij = w · ReLU(W_h (h_i + h_j) + W_a (a_ij + a_ji)/2 + b) + b₀ (b₀ starts at 3, so
/// gates start almost open).
#[derive(Module, Debug)]
pub struct GateHead {
    nodes: Linear,
    attributes: Linear,
    out: Linear,
}

impl GateHead {
    fn new(width: usize, device: &Device) -> Self {
        let out = LinearConfig::new(width, 1).init(device);
        let bias = Some(burn::module::Param::from_tensor(Tensor::<1>::full([1], 3.0, device)));
        Self {
            nodes: LinearConfig::new(width, width).init(device),
            attributes: LinearConfig::new(egnn::data::EDGE_FEATURES, width).with_bias(false).init(device),
            out: Linear { bias, ..out },
        }
    }

    /// log α per pair `[P, 1]`.
    pub fn log_alpha(&self, h: Tensor<2>, batch: &GraphBatch) -> Tensor<2> {
        let p = batch.num_pairs();
        let hn = self.nodes.forward(h);
        let hi = hn.clone().select(0, batch.receivers.clone().slice(0..p));
        let hj = hn.select(0, batch.senders.clone().slice(0..p));
        let a = batch.edge_features.clone();
        let a = (a.clone().slice(0..p) + a.slice(p..2 * p)).mul_scalar(0.5);
        self.out.forward(relu(hi + hj + self.attributes.forward(a)))
    }
}

/// Soft community assignments of condition (v) (DMoN: Tsitsulin, Palowitch, Perozzi and
/// Müller, "Graph clustering with graph neural networks", JMLR 2023): C = softmax(W₂
/// ReLU(W₁ h_i)) over [`COMMUNITIES`] communities.
#[derive(Module, Debug)]
pub struct CommunityHead {
    hidden: Linear,
    out: Linear,
}

/// Number of soft communities of the modularity penalty.
pub const COMMUNITIES: usize = 4;

impl CommunityHead {
    fn new(width: usize, device: &Device) -> Self {
        Self {
            hidden: LinearConfig::new(width, width).init(device),
            out: LinearConfig::new(width, COMMUNITIES).init(device),
        }
    }

    /// Assignments `[N, k]` (rows sum to 1).
    pub fn assignments(&self, h: Tensor<2>) -> Tensor<2> {
        softmax(self.out.forward(relu(self.hidden.forward(h))), 1)
    }
}

/// EGNN plus (optionally) the refinement: the model every ablation condition trains.
#[derive(Module, Debug)]
pub struct Joint {
    /// The pair-force network.
    pub egnn: Egnn,
    /// The stress-aware correction (absent for the EGNN-only condition).
    pub refinement: Option<Refinement>,
    /// Edge gates (condition (iv) only).
    pub gate: Option<GateHead>,
    /// Soft communities (condition (v) only).
    pub communities: Option<CommunityHead>,
}

/// Sizes of the joint model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JointConfig {
    /// EGNN hidden width.
    pub width: usize,
    /// EGNN message-passing layers.
    pub layers: usize,
    /// The refinement, or `None` for the EGNN alone.
    pub refinement: Option<RefinementConfig>,
    /// Hard-concrete edge gates (condition (iv)).
    #[serde(default)]
    pub gates: bool,
    /// Soft community head (condition (v)).
    #[serde(default)]
    pub communities: bool,
}

impl JointConfig {
    /// Builds the model on `device`; `features` is the Fourier map's output count (unused
    /// without a refinement). Seed the device first for reproducible weights.
    pub fn init(&self, features: usize, device: &Device) -> Joint {
        Joint {
            egnn: EgnnConfig::new().with_width(self.width).with_layers(self.layers).init(device),
            refinement: self.refinement.as_ref().map(|r| r.init(features, device)),
            gate: self.gates.then(|| GateHead::new(self.width, device)),
            communities: self.communities.then(|| CommunityHead::new(self.width, device)),
        }
    }
}

/// One forward pass of the joint model, in force units.
#[derive(Debug, Clone)]
pub struct JointOutput {
    /// The EGNN's outputs (pair forces, Σ_j f̂_ij + propulsion, ...).
    pub egnn: EgnnOutput,
    /// ΔF per particle `[N, 2]` (`None` without a refinement).
    pub correction: Option<Tensor<2>>,
    /// F̃ = egnn.force + ΔF, `[N, 2]`.
    pub refined: Tensor<2>,
    /// log α per pair `[P, 1]` (gated models only).
    pub log_alpha: Option<Tensor<2>>,
}

impl Joint {
    /// Whether the EGNN alone predicts (no refinement, edge gates or communities), so the
    /// burn-free pass of `egnn::infer` gives its forces.
    pub fn egnn_only(&self) -> bool {
        self.refinement.is_none() && self.gate.is_none() && self.communities.is_none()
    }

    /// The forward pass; `features` are the Fourier features `[N, 2m]` of the batch's
    /// particles (ignored without a refinement). A gated model uses its deterministic
    /// gates z = clamp(σ(log α)(ζ − γ) + γ, 0, 1).
    pub fn forward(&self, batch: &GraphBatch, features: Option<&Tensor<2>>) -> JointOutput {
        self.forward_with(batch, features, None)
    }

    /// The forward pass with hard-concrete noise `log u − log(1 − u)` per pair `[P, 1]`
    /// for the gates during training (`None`: deterministic gates).
    pub fn forward_with(
        &self,
        batch: &GraphBatch,
        features: Option<&Tensor<2>>,
        gate_noise: Option<&Tensor<2>>,
    ) -> JointOutput {
        self.forward_timed(batch, features, gate_noise).0
    }

    /// [`Self::forward_with`], also returning the wall seconds of the EGNN part (gates
    /// included) and of the refinement.
    pub fn forward_timed(
        &self,
        batch: &GraphBatch,
        features: Option<&Tensor<2>>,
        gate_noise: Option<&Tensor<2>>,
    ) -> (JointOutput, f64, f64) {
        let started = std::time::Instant::now();
        let mut egnn = self.egnn.forward(batch);
        let mut log_alpha = None;
        if let Some(head) = &self.gate {
            let la = head.log_alpha(egnn.node_features.clone(), batch);
            let s = match gate_noise {
                Some(noise) => sigmoid((la.clone() + noise.clone()).div_scalar(GATE_BETA)),
                None => sigmoid(la.clone()),
            };
            let z = s.mul_scalar(GATE_ZETA - GATE_GAMMA).add_scalar(GATE_GAMMA).clamp(0.0, 1.0);
            let p = batch.num_pairs();
            let n = batch.num_nodes();
            egnn.pair_magnitude = egnn.pair_magnitude * z.clone();
            egnn.pair_force = egnn.pair_force * z.clone();
            egnn.edge_force = egnn.edge_force * Tensor::cat(vec![z.clone(), z], 0);
            let device = batch.edge_features.device();
            egnn.interaction = Tensor::<2>::zeros([n, 2], &device).select_assign(
                0,
                batch.receivers.clone(),
                egnn.edge_force.clone(),
                IndexingUpdateOp::Add,
            );
            egnn.force = egnn.interaction.clone() + egnn.propulsion.clone();
            debug_assert_eq!(la.dims()[0], p);
            log_alpha = Some(la);
        }
        let egnn_seconds = started.elapsed().as_secs_f64();
        let started = std::time::Instant::now();
        let correction = match (&self.refinement, features) {
            (Some(r), Some(f)) => {
                Some(r.forward_lab(f.clone(), &batch.orientation).mul_scalar(batch.scaling.force_scale))
            }
            _ => None,
        };
        let refined = match &correction {
            Some(c) => egnn.force.clone() + c.clone(),
            None => egnn.force.clone(),
        };
        (JointOutput { egnn, correction, refined, log_alpha }, egnn_seconds, started.elapsed().as_secs_f64())
    }
}
