//! Counter-based Gaussian noise: the random numbers of particle `i` at step `n` are a pure
//! function of (seed, purpose, n, i), so a run does not depend on the thread count or on
//! how the particles are split into chunks, and a checkpoint needs only the step number.
//!
//! Generator: ChaCha8 (rand_chacha, the rand project's reviewed stream cipher RNG). The
//! 256-bit key is BLAKE3's `derive_key` of the scene seed under a purpose string; the
//! ChaCha stream id is the step number; particle `i` reads the eight 32-bit words at
//! offset 8·i (four uniforms), turned into four standard normals by Box–Muller. A chunk
//! of consecutive particles seeks once and reads on, so a 256-byte ChaCha buffer serves
//! eight particles.

use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

/// Words of the stream used per particle per step.
const WORDS_PER_ITEM: u128 = 8;

/// A family of independent Gaussian streams derived from one seed and a purpose string.
#[derive(Debug, Clone)]
pub struct NoiseSource {
    key: [u8; 32],
}

impl NoiseSource {
    /// The source for `purpose` (e.g. `"dynamics"`, `"observation"`) under `seed`.
    pub fn new(seed: u64, purpose: &str) -> Self {
        let context = format!("activeforce particles {purpose} noise v1");
        Self { key: blake3::derive_key(&context, &seed.to_le_bytes()) }
    }

    /// Fills `out[k]` with the four standard normals of item `first + k` at step `step`.
    pub fn normals(&self, step: u64, first: usize, out: &mut [[f64; 4]]) {
        if out.is_empty() {
            return;
        }
        let mut rng = ChaCha8Rng::from_seed(self.key);
        rng.set_stream(step);
        rng.set_word_pos(first as u128 * WORDS_PER_ITEM);
        for z in out.iter_mut() {
            let (a, b) = box_muller(rng.next_u64(), rng.next_u64());
            let (c, d) = box_muller(rng.next_u64(), rng.next_u64());
            *z = [a, b, c, d];
        }
    }
}

/// Two independent standard normals from two uniform 64-bit words (Box–Muller). The
/// radius uses u ∈ (0, 1] so the logarithm is finite.
#[inline]
fn box_muller(w1: u64, w2: u64) -> (f64, f64) {
    const SCALE: f64 = 1.0 / (1u64 << 53) as f64;
    let u1 = ((w1 >> 11) + 1) as f64 * SCALE; // (0, 1]
    let u2 = (w2 >> 11) as f64 * SCALE; // [0, 1)
    let r = (-2.0 * u1.ln()).sqrt();
    let (s, c) = (std::f64::consts::TAU * u2).sin_cos();
    (r * c, r * s)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn chunking_does_not_change_the_numbers() {
        let src = NoiseSource::new(42, "dynamics");
        let mut whole = vec![[0.0; 4]; 37];
        src.normals(5, 0, &mut whole);
        let mut parts = vec![[0.0; 4]; 37];
        let (a, b) = parts.split_at_mut(13);
        src.normals(5, 0, a);
        src.normals(5, 13, b);
        assert_eq!(whole, parts);
        let mut other_step = vec![[0.0; 4]; 37];
        src.normals(6, 0, &mut other_step);
        assert_ne!(whole, other_step);
        let mut other_purpose = vec![[0.0; 4]; 37];
        NoiseSource::new(42, "observation").normals(5, 0, &mut other_purpose);
        assert_ne!(whole, other_purpose);
    }

    #[test]
    fn moments_are_standard_normal() {
        let src = NoiseSource::new(1, "dynamics");
        let mut z = vec![[0.0; 4]; 50_000];
        src.normals(0, 0, &mut z);
        let n = (z.len() * 4) as f64;
        let mean: f64 = z.iter().flatten().sum::<f64>() / n;
        let var: f64 = z.iter().flatten().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
        let kurt: f64 = z.iter().flatten().map(|v| (v - mean).powi(4)).sum::<f64>() / n / (var * var);
        // Standard errors: mean 1/√n ≈ 0.0022, variance √(2/n) ≈ 0.0032, kurtosis √(24/n) ≈ 0.011.
        assert!(mean.abs() < 0.011, "mean {mean}");
        assert!((var - 1.0).abs() < 0.016, "var {var}");
        assert!((kurt - 3.0).abs() < 0.055, "kurtosis {kurt}");
    }
}
