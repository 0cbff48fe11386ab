//! Analytic flows on an N × N periodic lattice, in lattice units (ρ0 = 1).
//!
//! Used to initialise fluid-only runs, the validation tests and the stability sweep.
//! k = 2π m / N for m periods per box side.

use std::f64::consts::TAU;

use shared::rng::{GOLDEN_GAMMA, mix64, unit_f64};

/// Taylor–Green vortex u = U(−cos kx sin ky, sin kx cos ky) at the analytic pressure
/// ρ = 1 − ¾U²(cos 2kx + cos 2ky) (c_s² = 1/3), at node (ix, iy). Returns (ρ, u_x, u_y).
pub fn taylor_green(n: usize, modes: usize, u0: f64, ix: usize, iy: usize) -> (f64, f64, f64) {
    let k = TAU * modes as f64 / n as f64;
    let (x, y) = (k * ix as f64, k * iy as f64);
    let rho = 1.0 - 0.75 * u0 * u0 * ((2.0 * x).cos() + (2.0 * y).cos());
    (rho, -u0 * x.cos() * y.sin(), u0 * x.sin() * y.cos())
}

/// Decay factor of the Taylor–Green velocity after `t` steps: exp(−2νk²t).
pub fn taylor_green_decay(n: usize, modes: usize, nu: f64, t: f64) -> f64 {
    let k = TAU * modes as f64 / n as f64;
    (-2.0 * nu * k * k * t).exp()
}

/// Relative L2 error of the velocity in `fields` (an N × N lattice) against the
/// Taylor–Green vortex of `modes` periods and current amplitude `amplitude` (U times the
/// decay factor).
pub fn taylor_green_error(fields: &crate::Fields, n: usize, modes: usize, amplitude: f64) -> f64 {
    let (mut e, mut norm) = (0.0, 0.0);
    for iy in 0..n {
        for ix in 0..n {
            let (_, ux, uy) = taylor_green(n, modes, amplitude, ix, iy);
            let s = fields.at(ix, iy);
            e += (s.ux - ux).powi(2) + (s.uy - uy).powi(2);
            norm += ux * ux + uy * uy;
        }
    }
    (e / norm).sqrt()
}

/// Shear wave u_x = U sin(ky), ρ = 1.
pub fn shear_wave(n: usize, modes: usize, u0: f64, _ix: usize, iy: usize) -> (f64, f64, f64) {
    let k = TAU * modes as f64 / n as f64;
    (1.0, u0 * (k * iy as f64).sin(), 0.0)
}

/// Kolmogorov body force density f_x = ν k² U sin(ky) whose steady response is u_x = U sin(ky).
pub fn kolmogorov_force(n: usize, modes: usize, u0: f64, nu: f64, iy: usize) -> f64 {
    let k = TAU * modes as f64 / n as f64;
    nu * k * k * u0 * (k * iy as f64).sin()
}

/// Doubly periodic shear layer (Minion & Brown 1997): u_x = U tanh(80(y/N − ¼)) for
/// y ≤ N/2, U tanh(80(¾ − y/N)) above, with a 5 % transverse perturbation
/// u_y = 0.05 U sin(2π(x/N + ¼)). ρ = 1.
pub fn double_shear_layer(n: usize, u0: f64, ix: usize, iy: usize) -> (f64, f64, f64) {
    let (x, y) = (ix as f64 / n as f64, iy as f64 / n as f64);
    let ux = if y <= 0.5 { u0 * (80.0 * (y - 0.25)).tanh() } else { u0 * (80.0 * (0.75 - y)).tanh() };
    (1.0, ux, 0.05 * u0 * (TAU * (x + 0.25)).sin())
}

/// Grid-scale noise: each velocity component independently uniform in [−U, U], from a
/// counter-based hash of (seed, node), so the field does not depend on evaluation order.
pub fn grid_noise(n: usize, u0: f64, seed: u64, ix: usize, iy: usize) -> (f64, f64, f64) {
    let k = (iy * n + ix) as u64;
    let a = unit_f64(splitmix(seed ^ splitmix(2 * k)));
    let b = unit_f64(splitmix(seed ^ splitmix(2 * k + 1)));
    (1.0, u0 * (2.0 * a - 1.0), u0 * (2.0 * b - 1.0))
}

/// The first SplitMix64 output of state `z`: one golden-ratio increment, then the mix.
fn splitmix(z: u64) -> u64 {
    mix64(z.wrapping_add(GOLDEN_GAMMA))
}
