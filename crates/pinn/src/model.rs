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
//! EGNN predicts and the refinement grows only as far as the data ask. The refinement sees
//! absolute coordinates, so unlike the EGNN it is not equivariant: it models what the
//! pair law cannot (the traction κ σ(r_i)·e_i of the local fluid stress, DESIGN §3).
//!
//! tanh is evaluated by burn-flex one scalar at a time (STACK.md); at one row per particle
//! (not per edge) that costs little.

use burn::nn::{Initializer, Linear, LinearConfig};
use burn::prelude::*;
use burn::tensor::activation::tanh;
use egnn::{Egnn, EgnnConfig, EgnnOutput, GraphBatch};
use serde::{Deserialize, Serialize};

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
}

impl RefinementConfig {
    /// Builds the network for `inputs` features on `device`.
    pub fn init(&self, inputs: usize, device: &Device) -> Refinement {
        let w = self.width;
        Refinement {
            input: LinearConfig::new(inputs, w).init(device),
            hidden: (0..self.layers).map(|_| LinearConfig::new(w, w).init(device)).collect(),
            output: LinearConfig::new(w, 2).with_initializer(Initializer::Zeros).init(device),
        }
    }
}

/// The residual tanh MLP (see the module docs).
#[derive(Module, Debug)]
pub struct Refinement {
    input: Linear,
    hidden: Vec<Linear>,
    output: Linear,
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
}

/// EGNN plus (optionally) the refinement: the model every ablation condition trains.
#[derive(Module, Debug)]
pub struct Joint {
    /// The pair-force network.
    pub egnn: Egnn,
    /// The stress-aware correction (absent for the EGNN-only condition).
    pub refinement: Option<Refinement>,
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
}

impl JointConfig {
    /// Builds the model on `device`; `features` is the Fourier map's output count (unused
    /// without a refinement). Seed the device first for reproducible weights.
    pub fn init(&self, features: usize, device: &Device) -> Joint {
        Joint {
            egnn: EgnnConfig::new().with_width(self.width).with_layers(self.layers).init(device),
            refinement: self.refinement.as_ref().map(|r| r.init(features, device)),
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
}

impl Joint {
    /// The forward pass; `features` are the Fourier features `[N, 2m]` of the batch's
    /// particles (ignored without a refinement).
    pub fn forward(&self, batch: &GraphBatch, features: Option<&Tensor<2>>) -> JointOutput {
        let egnn = self.egnn.forward(batch);
        let correction = match (&self.refinement, features) {
            (Some(r), Some(f)) => Some(r.forward(f.clone()).mul_scalar(batch.scaling.force_scale)),
            _ => None,
        };
        let refined = match &correction {
            Some(c) => egnn.force.clone() + c.clone(),
            None => egnn.force.clone(),
        };
        JointOutput { egnn, correction, refined }
    }
}
