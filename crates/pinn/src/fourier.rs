//! The refinement network's input map: per particle z, normalised, then random Fourier
//! features [sin 2πBz, cos 2πBz] with a fixed Gaussian B (Tancik et al., "Fourier features
//! let networks learn high frequency functions", NeurIPS 2020). With `refine_inputs =
//! "paper"`, z = (x, y, θ, σxx, σxy); with `"local"`, z = (θ, e·σe, e⊥·σe), the stress
//! seen along the particle's axis e = (cos θ, sin θ) and across it, e⊥ = (−sin θ, cos θ):
//! e·σe = σxx cos 2θ + σxy sin 2θ, e⊥·σe = σxy cos 2θ − σxx sin 2θ (σ traceless).
//!
//! | coordinate | normalised value ẑ | frequencies (column of B) |
//! |---|---|---|
//! | x, y (paper) | x/L, y/L in [0, 1) | integers round(s·g): every feature is periodic in the box |
//! | θ | θ/2π | integers round(s·g): periodic in the angle |
//! | stress pair | (σ − mean)/sd over the training split | real s·g |
//!
//! with g standard normal and s = `fourier_scale`. Because the periodic coordinates use
//! integer frequencies, a particle at x and one at x + L get the same features, as they
//! must in a periodic box. Without a fluid the stress coordinates are left out (the
//! scene models no stress, so the network sees none).
//!
//! B is drawn once from the training seed (ChaCha8, Box–Muller) and saved with the
//! checkpoint; the features are computed on the CPU in f64 and handed to burn as inputs,
//! because they depend on data only (and burn-flex evaluates sin/cos one scalar at a time).

use std::f64::consts::TAU;

use egnn::Snapshot;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};
use shared::scene::RefineInputs;

/// The fixed Fourier map of one trained model (saved as `fourier.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FourierMap {
    /// Box side L.
    #[serde(with = "crate::exact::scalar")]
    pub side: f64,
    /// Whether the stress coordinates are inputs (false without a fluid).
    pub stress: bool,
    /// Which coordinates (the study's, or the particle-frame ones).
    #[serde(default = "paper_inputs")]
    pub inputs: RefineInputs,
    /// Training-split mean of (σxx, σxy).
    #[serde(with = "crate::exact::pair")]
    pub stress_mean: [f64; 2],
    /// Training-split standard deviation of (σxx, σxy) (1 where it is zero).
    #[serde(with = "crate::exact::pair")]
    pub stress_std: [f64; 2],
    /// B as rows of `dims()` frequencies, one row per Fourier feature.
    #[serde(with = "crate::exact::rows")]
    pub frequencies: Vec<Vec<f64>>,
}

fn paper_inputs() -> RefineInputs {
    RefineInputs::Paper
}

/// The stress pair the map normalises: (σxx, σxy) or (e·σe, e⊥·σe).
fn stress_pair(inputs: RefineInputs, sigma: [f64; 2], theta: f64) -> [f64; 2] {
    match inputs {
        RefineInputs::Paper => sigma,
        RefineInputs::Local => {
            let (s2, c2) = (2.0 * theta).sin_cos();
            [sigma[0] * c2 + sigma[1] * s2, sigma[1] * c2 - sigma[0] * s2]
        }
    }
}

impl FourierMap {
    /// Draws B (`features` rows, scale `scale`) from `seed` and fits the stress
    /// normalisation on `train`. `stress` says whether the scene has a fluid.
    pub fn fit<'a>(
        train: impl IntoIterator<Item = &'a Snapshot>,
        side: f64,
        stress: bool,
        features: usize,
        scale: f64,
        seed: u64,
    ) -> Self {
        Self::fit_inputs(train, side, stress, RefineInputs::Paper, features, scale, seed)
    }

    /// [`Self::fit`] for the given inputs.
    pub fn fit_inputs<'a>(
        train: impl IntoIterator<Item = &'a Snapshot>,
        side: f64,
        stress: bool,
        inputs: RefineInputs,
        features: usize,
        scale: f64,
        seed: u64,
    ) -> Self {
        let (mut sum, mut sq, mut n) = ([0.0f64; 2], [0.0f64; 2], 0usize);
        if stress {
            for s in train {
                for (i, sigma) in s.stress.iter().flatten().enumerate() {
                    let v = stress_pair(inputs, *sigma, s.theta[i]);
                    for c in 0..2 {
                        sum[c] += v[c];
                        sq[c] += v[c] * v[c];
                    }
                    n += 1;
                }
            }
        }
        let mut mean = [0.0; 2];
        let mut std = [1.0; 2];
        if n > 0 {
            for c in 0..2 {
                mean[c] = sum[c] / n as f64;
                let var = (sq[c] / n as f64 - mean[c] * mean[c]).max(0.0);
                std[c] = if var > 0.0 { var.sqrt() } else { 1.0 };
            }
        }
        let periodic = Self::periodic_dims(inputs);
        let dims = periodic + if stress { 2 } else { 0 };
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5EED_F0E1_7E57_0001);
        let mut normal = move || {
            // Box–Muller on two uniforms in (0, 1].
            let u1 = ((rng.next_u64() >> 11) as f64 + 1.0) / (1u64 << 53) as f64;
            let u2 = (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
            (-2.0 * u1.ln()).sqrt() * (TAU * u2).cos()
        };
        let frequencies = (0..features)
            .map(|_| {
                (0..dims)
                    .map(|d| {
                        let g = scale * normal();
                        if d < periodic { g.round() } else { g }
                    })
                    .collect()
            })
            .collect();
        Self { side, stress, inputs, stress_mean: mean, stress_std: std, frequencies }
    }

    /// Periodic coordinates first: x, y, θ (paper) or θ (local).
    fn periodic_dims(inputs: RefineInputs) -> usize {
        match inputs {
            RefineInputs::Paper => 3,
            RefineInputs::Local => 1,
        }
    }

    /// Number of input coordinates (the periodic ones, plus 2 with stress).
    pub fn dims(&self) -> usize {
        Self::periodic_dims(self.inputs) + if self.stress { 2 } else { 0 }
    }

    /// Number of output features, 2 × rows of B.
    pub fn outputs(&self) -> usize {
        2 * self.frequencies.len()
    }

    /// The normalised coordinates ẑ of particle `i` of `s` (stress taken as 0 when the
    /// snapshot has none).
    pub fn coordinates(&self, s: &Snapshot, i: usize) -> [f64; 5] {
        let p = s.positions[i];
        let sigma = stress_pair(self.inputs, s.stress.as_ref().map_or([0.0, 0.0], |v| v[i]), s.theta[i]);
        let a = (sigma[0] - self.stress_mean[0]) / self.stress_std[0];
        let b = (sigma[1] - self.stress_mean[1]) / self.stress_std[1];
        match self.inputs {
            RefineInputs::Paper => [p[0] / self.side, p[1] / self.side, s.theta[i] / TAU, a, b],
            RefineInputs::Local => [s.theta[i] / TAU, a, b, 0.0, 0.0],
        }
    }

    /// Appends the features of every particle of `s` to `out` (row-major, `outputs()`
    /// per particle: all sines, then all cosines).
    pub fn features_into(&self, s: &Snapshot, out: &mut Vec<f32>) {
        let m = self.frequencies.len();
        let dims = self.dims();
        for i in 0..s.num_particles() {
            let z = self.coordinates(s, i);
            let start = out.len();
            out.resize(start + 2 * m, 0.0);
            for (r, b) in self.frequencies.iter().enumerate() {
                let phase: f64 = TAU * (0..dims).map(|d| b[d] * z[d]).sum::<f64>();
                let (sn, cs) = phase.sin_cos();
                out[start + r] = sn as f32;
                out[start + m + r] = cs as f32;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn snapshot(x: f64, theta: f64) -> Snapshot {
        let mut s = Snapshot::from_positions(0, &[[x, 1.0]], &[theta], 10.0, 3.0);
        s.stress = Some(vec![[0.3, -0.2]]);
        s
    }

    #[test]
    fn features_are_periodic_in_the_box_and_the_angle() {
        let s = snapshot(0.5, 0.3);
        let map = FourierMap::fit([&s], 10.0, true, 32, 3.0, 9);
        let (mut a, mut b) = (Vec::new(), Vec::new());
        map.features_into(&snapshot(0.5, 0.3), &mut a);
        map.features_into(&snapshot(10.5, 0.3 + TAU), &mut b);
        assert_eq!(a.len(), 64);
        for (u, v) in a.iter().zip(&b) {
            assert!((u - v).abs() < 1e-5, "{u} vs {v}");
        }
        // Periodic coordinates get integer frequencies, the stress real ones.
        assert!(map.frequencies.iter().all(|f| f[..3].iter().all(|v| v.fract() == 0.0)));
        assert!(map.frequencies.iter().any(|f| f[3].fract() != 0.0));
    }

    #[test]
    fn without_fluid_the_stress_is_not_an_input() {
        let s = snapshot(0.5, 0.3);
        let map = FourierMap::fit([&s], 10.0, false, 8, 1.0, 1);
        assert_eq!(map.dims(), 3);
        assert!(map.frequencies.iter().all(|f| f.len() == 3));
        let (mut a, mut b) = (Vec::new(), Vec::new());
        map.features_into(&s, &mut a);
        let mut t = s.clone();
        t.stress = Some(vec![[5.0, 7.0]]);
        map.features_into(&t, &mut b);
        assert_eq!(a, b);
    }

    #[test]
    fn same_seed_same_map() {
        let s = snapshot(0.5, 0.3);
        assert_eq!(FourierMap::fit([&s], 10.0, true, 16, 1.0, 4), FourierMap::fit([&s], 10.0, true, 16, 1.0, 4));
        assert_ne!(FourierMap::fit([&s], 10.0, true, 16, 1.0, 4), FourierMap::fit([&s], 10.0, true, 16, 1.0, 5));
    }
}
