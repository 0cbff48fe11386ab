//! AdamW (Loshchilov and Hutter, "Decoupled Weight Decay Regularization", ICLR 2019) that
//! updates every parameter of a module in one pass over plain `f32` slices.
//!
//! The formulas, their order and their rounding are those of burn 0.22's
//! `AdamWConfig::init()` (non-AMSGrad, no cautious decay), so both produce the same weights
//! bit for bit; per parameter with gradient g at step t (t = 1 on its first update):
//!
//! ```text
//! m ← β₁ m + (1 − β₁) g          v ← β₂ v + (1 − β₂) g²          (m = (1 − β₁) g, v = (1 − β₂) g² at t = 1)
//! Δ = (m / (1 − β₁ᵗ)) / (√(v / (1 − β₂ᵗ)) + ε)
//! θ ← θ (1 − η λ) − η Δ
//! ```
//!
//! burn applies these as about fifteen tensor operations per parameter tensor through its
//! type-erased per-parameter optimizer (state lookups by id, device checks, a dynamic state
//! per tensor); on the 37 small tensors of the EGNN that overhead, not the arithmetic,
//! dominated the optimizer's time. Here each parameter's value and gradient are read once
//! into a `Vec<f32>`, updated in one loop, and written back as the new parameter.
//!
//! The state (moments and step count per parameter, in module visiting order) is saved in a
//! small little-endian binary file ([`AdamW::save`], [`AdamW::load`]), exactly.

use std::io::{Read, Write};
use std::path::Path;

use burn::module::{Module, ModuleMapper, Param};
use burn::optim::GradientsParams;
use burn::prelude::*;

use crate::error::Error;

const MAGIC: &[u8; 12] = b"egnn-adamw-1";

/// The moments of one parameter tensor.
#[derive(Debug, Clone, PartialEq)]
struct Moments {
    /// Updates applied so far (burn's `time`).
    time: u32,
    m: Vec<f32>,
    v: Vec<f32>,
}

/// AdamW with decoupled weight decay over a whole module (see the module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct AdamW {
    beta_1: f32,
    beta_2: f32,
    epsilon: f32,
    weight_decay: f32,
    /// One entry per float parameter in module visiting order; `None` until it first has a
    /// gradient.
    states: Vec<Option<Moments>>,
}

impl AdamW {
    /// β₁ = 0.9, β₂ = 0.999 and the given weight decay λ and ε.
    pub fn new(weight_decay: f32, epsilon: f32) -> Self {
        Self { beta_1: 0.9, beta_2: 0.999, epsilon, weight_decay, states: Vec::new() }
    }

    /// Zeroes the moments and step counts (a fresh optimizer with the same settings).
    pub fn reset(&mut self) {
        self.states.clear();
    }

    /// The number of optimizer steps applied to the first parameter (0 before any).
    pub fn steps(&self) -> u32 {
        self.states.iter().flatten().map(|s| s.time).next().unwrap_or(0)
    }

    /// Applies one update with learning rate `lr` to every parameter of `module` that has a
    /// gradient in `grads` and returns the updated module (parameters keep their ids and
    /// their `require_grad`).
    pub fn step<M: Module>(&mut self, lr: f64, module: M, mut grads: GradientsParams) -> M {
        let mut mapper = Updater { optim: self, grads: &mut grads, lr, index: 0 };
        module.map(&mut mapper)
    }

    /// Writes the state to `path` (settings are the training configuration's; not saved).
    pub fn save(&self, path: &Path) -> crate::Result<()> {
        let err = |e: std::io::Error| Error::checkpoint(path, e);
        let mut out = Vec::new();
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&(self.states.len() as u64).to_le_bytes());
        for s in &self.states {
            match s {
                None => out.extend_from_slice(&u32::MAX.to_le_bytes()),
                Some(s) => {
                    out.extend_from_slice(&s.time.to_le_bytes());
                    out.extend_from_slice(&(s.m.len() as u64).to_le_bytes());
                    for x in s.m.iter().chain(&s.v) {
                        out.extend_from_slice(&x.to_le_bytes());
                    }
                }
            }
        }
        let tmp = path.with_extension("tmp");
        let mut f = std::fs::File::create(&tmp).map_err(err)?;
        f.write_all(&out).map_err(err)?;
        drop(f);
        std::fs::rename(&tmp, path).map_err(err)
    }

    /// Replaces the state by the one saved in `path` (written by [`AdamW::save`]).
    pub fn load(mut self, path: &Path) -> crate::Result<Self> {
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|e| Error::checkpoint(path, e))?;
        let bad = || Error::checkpoint(path, "not an egnn AdamW state (truncated or foreign file)");
        let mut r = Reader { bytes: &bytes, at: 0 };
        if r.take(MAGIC.len()).ok_or_else(bad)? != MAGIC {
            return Err(bad());
        }
        let count = r.u64().ok_or_else(bad)? as usize;
        let mut states = Vec::with_capacity(count.min(1 << 16));
        for _ in 0..count {
            let time = r.u32().ok_or_else(bad)?;
            if time == u32::MAX {
                states.push(None);
                continue;
            }
            let len = r.u64().ok_or_else(bad)? as usize;
            let mut floats = |len: usize| -> Option<Vec<f32>> {
                let b = r.take(len.checked_mul(4)?)?;
                Some(b.chunks_exact(4).map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]])).collect())
            };
            let m = floats(len).ok_or_else(bad)?;
            let v = floats(len).ok_or_else(bad)?;
            states.push(Some(Moments { time, m, v }));
        }
        if r.at != bytes.len() {
            return Err(bad());
        }
        self.states = states;
        Ok(self)
    }

    /// One parameter's update in place; `state` is created on its first step.
    fn update(&self, lr: f64, theta: &mut [f32], g: &[f32], state: &mut Option<Moments>) {
        let (b1, b2) = (self.beta_1, self.beta_2);
        let (f1, f2) = (1.0 - b1, 1.0 - b2);
        let s = match state {
            Some(s) => {
                assert_eq!(s.m.len(), g.len(), "AdamW state does not match the parameter's size");
                for ((m, v), &g) in s.m.iter_mut().zip(s.v.iter_mut()).zip(g) {
                    *m = *m * b1 + g * f1;
                    *v = *v * b2 + (g * g) * f2;
                }
                s.time += 1;
                s
            }
            None => state.insert(Moments {
                time: 1,
                m: g.iter().map(|&g| g * f1).collect(),
                v: g.iter().map(|&g| (g * g) * f2).collect(),
            }),
        };
        let t = s.time as i32;
        let c1 = 1.0 - b1.powi(t);
        let c2 = 1.0 - b2.powi(t);
        let decay_rate = lr * self.weight_decay as f64;
        let keep = (1.0 - decay_rate) as f32;
        let lr32 = lr as f32;
        let eps = self.epsilon;
        for ((x, &m), &v) in theta.iter_mut().zip(&s.m).zip(&s.v) {
            let delta = (m / c1) / ((v / c2).sqrt() + eps);
            let decayed = if decay_rate == 0.0 { *x } else { *x * keep };
            *x = decayed - delta * lr32;
        }
    }
}

struct Reader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Option<&'a [u8]> {
        let end = self.at.checked_add(n)?;
        let b = self.bytes.get(self.at..end)?;
        self.at = end;
        Some(b)
    }

    fn u32(&mut self) -> Option<u32> {
        self.take(4).map(|b| u32::from_le_bytes(b.try_into().expect("4 bytes")))
    }

    fn u64(&mut self) -> Option<u64> {
        self.take(8).map(|b| u64::from_le_bytes(b.try_into().expect("8 bytes")))
    }
}

struct Updater<'a> {
    optim: &'a mut AdamW,
    grads: &'a mut GradientsParams,
    lr: f64,
    index: usize,
}

impl ModuleMapper for Updater<'_> {
    fn map_float<const D: usize>(&mut self, param: Param<Tensor<D>>) -> Param<Tensor<D>> {
        let i = self.index;
        self.index += 1;
        let (id, tensor, mapper) = param.consume();
        let Some(grad) = self.grads.remove::<D>(id) else {
            return Param::from_mapped_value(id, tensor, mapper);
        };
        if self.optim.states.len() <= i {
            self.optim.states.resize(i + 1, None);
        }
        let require_grad = tensor.is_require_grad();
        let checkpointing = tensor.gradient_checkpointing_strategy();
        let inner = tensor.inner();
        let device = inner.device();
        let shape = inner.shape();
        let mut theta = inner.into_data().try_into_vec::<f32>().expect("f32 parameters");
        let g = grad.into_data().try_into_vec::<f32>().expect("f32 gradients");
        let mut state = self.optim.states[i].take();
        self.optim.update(self.lr, &mut theta, &g, &mut state);
        self.optim.states[i] = state;
        let mut updated = Tensor::<D>::from_inner(Tensor::from_data(TensorData::new(theta, shape), &device));
        if let Some(strategy) = checkpointing {
            updated = updated.with_gradient_checkpointing_strategy(strategy);
        }
        if require_grad {
            updated = updated.require_grad();
        }
        Param::from_mapped_value(id, updated, mapper)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use burn::nn::{Linear, LinearConfig};
    use burn::optim::AdamWConfig;

    #[derive(Module, Debug)]
    struct Net {
        a: Linear,
        b: Linear,
    }

    fn grads(net: &Net, x: &Tensor<2>) -> GradientsParams {
        let y = net.b.forward(net.a.forward(x.clone()).abs());
        GradientsParams::from_grads(y.powi_scalar(2).mean().backward(), net)
    }

    fn values(net: &Net) -> Vec<f32> {
        let mut out = Vec::new();
        for l in [&net.a, &net.b] {
            out.extend(l.weight.val().into_data().try_into_vec::<f32>().unwrap());
            out.extend(l.bias.as_ref().unwrap().val().into_data().try_into_vec::<f32>().unwrap());
        }
        out
    }

    /// The update equals burn's AdamW bit for bit, over several steps with changing rates.
    #[test]
    fn equals_burn_adamw_bitwise_and_resumes_exactly() {
        let device = crate::train::device().autodiff();
        device.seed(3);
        let net = Net { a: LinearConfig::new(5, 7).init(&device), b: LinearConfig::new(7, 3).init(&device) };
        let x = Tensor::<2>::random([11, 5], burn::tensor::Distribution::Normal(0.0, 1.0), &device);
        let (wd, eps) = (1e-2f32, 1e-8f32);
        let mut reference = AdamWConfig::new().with_weight_decay(wd).with_epsilon(eps).init();
        let mut ours = AdamW::new(wd, eps);
        let (mut a, mut b) = (net.clone(), net);
        let dir = tempfile::tempdir().unwrap();
        for step in 0..6 {
            let lr = 1e-2 / (1.0 + step as f64);
            let ga = grads(&a, &x);
            let gb = grads(&b, &x);
            a = reference.step(lr, a, ga);
            b = ours.step(lr, b, gb);
            assert_eq!(values(&a), values(&b), "step {step}");
            assert!(b.a.weight.val().is_require_grad());
            if step == 2 {
                let p = dir.path().join("adamw.bin");
                ours.save(&p).unwrap();
                let loaded = AdamW::new(wd, eps).load(&p).unwrap();
                assert_eq!(loaded, ours);
                ours = loaded;
            }
        }
        assert_eq!(ours.steps(), 6);
        let p = dir.path().join("bad.bin");
        std::fs::write(&p, b"egnn-adamw-1\x01").unwrap();
        assert!(AdamW::new(wd, eps).load(&p).is_err());
    }

    /// On the EGNN itself (37 parameter tensors, global clipping in between), five steps
    /// with burn's AdamW and with this one give bitwise equal predictions.
    #[test]
    fn egnn_training_steps_equal_burn_adamw() {
        use crate::optim::clip_global_norm;
        use crate::train::{TrainingConfig, egnn_loss};
        use crate::{EgnnConfig, GraphBatch, Scaling};
        let scene = shared::Scene::default();
        let snap = crate::synthetic::snapshot(&scene, 0, 40, 8.0, 0.45, 5);
        let scaling = Scaling::fit([&snap]);
        let device = crate::train::device().autodiff();
        device.seed(4);
        let config = TrainingConfig::new(EgnnConfig::new().with_width(16).with_layers(2));
        let batch = GraphBatch::new(&[&snap], &scaling, &device);
        let model = config.model.init(&device);
        let mut reference = AdamWConfig::new()
            .with_weight_decay(config.weight_decay as f32)
            .with_epsilon(config.adam_epsilon as f32)
            .init();
        let mut ours = config.optimizer();
        let (mut a, mut b) = (model.clone(), model);
        for step in 0..5 {
            let lr = 3e-3 * (1.0 - 0.1 * step as f64);
            let mut ga = GradientsParams::from_grads(egnn_loss(&a, &batch, &config, false).backward(), &a);
            let mut gb = GradientsParams::from_grads(egnn_loss(&b, &batch, &config, false).backward(), &b);
            clip_global_norm(&a, &mut ga, 0.1);
            clip_global_norm(&b, &mut gb, 0.1);
            a = reference.step(lr, a, ga);
            b = ours.step(lr, b, gb);
        }
        let fa = a.valid().forward(&GraphBatch::new(&[&snap], &scaling, &crate::train::device())).force;
        let fb = b.valid().forward(&GraphBatch::new(&[&snap], &scaling, &crate::train::device())).force;
        assert_eq!(fa.into_data().try_to_vec::<f32>().unwrap(), fb.into_data().try_to_vec::<f32>().unwrap());
    }
}
