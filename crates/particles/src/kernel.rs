//! The pair-force law of model.md §3 as one small pure kernel.
//!
//! ```text
//! f_ij = [ f_wca(r) + A (a/r) s(r) (1 + β (c_i² + c_j² − 1) + χ e_i·e_j) ] n
//! f_wca(r) = 24ε/r [2(a/r)^12 − (a/r)^6]   for r < 2^(1/6) a, else 0
//! s(r) = (1 − (r/r_c)²)²,   n = r_ij / r,   c_i = e_i·n,   c_j = e_j·n
//! ```
//!
//! [`pair_force`] is the only place this law is written: the integrator moves particles
//! with it and the recorder writes it into the `pairs` table, so the labels are exactly
//! the forces that moved the particles.
//!
//! The kernel is *bitwise* antisymmetric: swapping (r_ij, e_i, e_j) for (−r_ij, e_j, e_i)
//! negates n and swaps c_i ↔ −c_j exactly, and floating-point addition and
//! multiplication are commutative, so the magnitude is computed from the same numbers
//! and `pair_force(−r, e_j, e_i) == −pair_force(r, e_i, e_j)` holds to the last bit
//! (a test). It is E(2)-equivariant to round-off: it uses only the invariants r, c_i,
//! c_j, e_i·e_j and the vector n.

use shared::scene::ForceConfig;

/// A 2D vector (x, y).
pub type Vec2 = [f64; 2];

/// Precomputed parameters of the pair law, built once from a [`ForceConfig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PairParams {
    /// The scene's `[force]` parameters: a, ε, A, β, χ, r_c.
    pub law: ForceConfig,
    cutoff2: f64,
    diameter2: f64,
    /// Squared WCA range (2^(1/6) a)² = 2^(1/3) a².
    wca_range2: f64,
}

impl PairParams {
    /// Parameters from the scene's `[force]` section.
    pub fn new(force: &ForceConfig) -> Self {
        let a = force.diameter;
        Self {
            law: *force,
            cutoff2: force.cutoff * force.cutoff,
            diameter2: a * a,
            wca_range2: 2f64.powf(1.0 / 3.0) * a * a,
        }
    }

    /// True when the law is identically zero (ε = 0 and A = 0): no neighbour search is needed.
    pub fn is_zero(&self) -> bool {
        self.law.epsilon == 0.0 && self.law.amplitude == 0.0
    }

    /// Squared cutoff r_c².
    pub fn cutoff2(&self) -> f64 {
        self.cutoff2
    }
}

/// The force on particle i from particle j, `r_ij = r_i − r_j` (minimum image), unit
/// orientations `e_i`, `e_j`. Zero for `|r_ij| ≥ r_c`. At `r_ij = 0` the result is not
/// finite; the integrator reports that as a too-large time step.
#[inline]
pub fn pair_force(r_ij: Vec2, e_i: Vec2, e_j: Vec2, p: &PairParams) -> Vec2 {
    let r2 = r_ij[0] * r_ij[0] + r_ij[1] * r_ij[1];
    if r2 >= p.cutoff2 {
        return [0.0, 0.0];
    }
    let inv_r = 1.0 / r2.sqrt();
    let n = [r_ij[0] * inv_r, r_ij[1] * inv_r];
    let c_i = e_i[0] * n[0] + e_i[1] * n[1];
    let c_j = e_j[0] * n[0] + e_j[1] * n[1];
    let e_ij = e_i[0] * e_j[0] + e_i[1] * e_j[1];
    let t = 1.0 - r2 / p.cutoff2;
    let s = t * t;
    let angular = 1.0 + p.law.beta * (c_i * c_i + c_j * c_j - 1.0) + p.law.chi * e_ij;
    let mut magnitude = p.law.amplitude * p.law.diameter * inv_r * s * angular;
    if r2 < p.wca_range2 {
        let ar2 = p.diameter2 / r2;
        let ar6 = ar2 * ar2 * ar2;
        magnitude += 24.0 * p.law.epsilon * inv_r * (2.0 * ar6 * ar6 - ar6);
    }
    [magnitude * n[0], magnitude * n[1]]
}

/// The WCA force magnitude f_wca(r) (positive = repulsive).
pub fn wca_force(r: f64, p: &PairParams) -> f64 {
    if r * r >= p.wca_range2 {
        return 0.0;
    }
    let ar6 = (p.law.diameter / r).powi(6);
    24.0 * p.law.epsilon / r * (2.0 * ar6 * ar6 - ar6)
}

/// Stiffness −d f_wca / dr of the WCA core at distance r (force / length).
pub fn wca_stiffness(r: f64, p: &PairParams) -> f64 {
    if r * r >= p.wca_range2 {
        return 0.0;
    }
    let ar6 = (p.law.diameter / r).powi(6);
    24.0 * p.law.epsilon / (r * r) * (26.0 * ar6 * ar6 - 7.0 * ar6)
}

/// The time-step bound of the steric core.
///
/// A particle pushed into a neighbour by `drive` (its propulsion γ_t v0 plus the largest
/// orientation-dependent push |A|(1 + |β| + |χ|)) settles where f_wca(r*) = drive. The
/// explicit Euler step is stable there only for dt < 2 γ_t / k*, k* = −f_wca'(r*); the
/// returned *suggested* step is a quarter of that bound, dt ≤ γ_t / (2 k*), which moves a
/// particle by a small fraction of the core's range per step. Returns `None` when the
/// law has no steric core (ε = 0).
pub fn steric_time_step(p: &PairParams, friction: f64, v0: f64) -> Option<StericBound> {
    if p.law.epsilon <= 0.0 {
        return None;
    }
    let drive = (friction * v0 + p.law.amplitude.abs() * (1.0 + p.law.beta.abs() + p.law.chi.abs()))
        .max(p.law.epsilon / p.law.diameter);
    // f_wca decreases monotonically from +∞ at r → 0 to 0 at 2^(1/6) a: bisect.
    let (mut lo, mut hi) = (0.5 * p.law.diameter, p.wca_range2.sqrt());
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if wca_force(mid, p) > drive {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let r_star = 0.5 * (lo + hi);
    let k = wca_stiffness(r_star, p);
    Some(StericBound { r_star, stiffness: k, stable_dt: 2.0 * friction / k, suggested_dt: 0.5 * friction / k })
}

/// The steric core's working point and time-step bounds (see [`steric_time_step`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StericBound {
    /// Distance r* where the core balances the drive.
    pub r_star: f64,
    /// Core stiffness k* there (force / length).
    pub stiffness: f64,
    /// Euler stability bound 2 γ_t / k* (time).
    pub stable_dt: f64,
    /// Suggested time step γ_t / (2 k*) (time).
    pub suggested_dt: f64,
}

/// Viscous traction κ σ·e for the traceless 2D stress (σ_yy = −σ_xx):
/// κ (σxx ex + σxy ey, σxy ex − σxx ey).
#[inline]
pub fn traction(kappa: f64, sxx: f64, sxy: f64, e: Vec2) -> Vec2 {
    [kappa * (sxx * e[0] + sxy * e[1]), kappa * (sxy * e[0] - sxx * e[1])]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> PairParams {
        PairParams::new(&ForceConfig::default())
    }

    #[test]
    fn wca_force_is_minus_the_potential_gradient() {
        let p = params();
        let u = |r: f64| {
            let ar6 = (p.law.diameter / r).powi(6);
            4.0 * p.law.epsilon * (ar6 * ar6 - ar6) + p.law.epsilon
        };
        for r in [0.45, 0.5, 0.53, 0.555] {
            let h = 1e-6;
            let fd = -(u(r + h) - u(r - h)) / (2.0 * h);
            assert!((wca_force(r, &p) - fd).abs() < 1e-5 * fd.abs().max(1.0), "r = {r}");
            let kd = -(wca_force(r + h, &p) - wca_force(r - h, &p)) / (2.0 * h);
            assert!((wca_stiffness(r, &p) - kd).abs() < 1e-4 * kd.abs().max(1.0), "r = {r}");
        }
        // The core ends where the potential has its minimum, 2^(1/6) a, with f = 0.
        let rm = 2f64.powf(1.0 / 6.0) * p.law.diameter;
        assert!(wca_force(rm * (1.0 - 1e-12), &p).abs() < 1e-9);
        assert_eq!(wca_force(rm * (1.0 + 1e-12), &p), 0.0);
    }

    #[test]
    fn hand_computed_value_beyond_the_core() {
        // r = 2 along x, e_i = x̂, e_j = ŷ: c_i = 1, c_j = 0, e_i·e_j = 0.
        let p = params();
        let f = pair_force([2.0, 0.0], [1.0, 0.0], [0.0, 1.0], &p);
        let s = (1.0f64 - 4.0 / 9.0).powi(2);
        let expected = 1.0 * (0.5 / 2.0) * s * (1.0 + 0.5 * (1.0 + 0.0 - 1.0) + 0.0);
        assert!((f[0] - expected).abs() < 1e-15, "{f:?} vs {expected}");
        assert_eq!(f[1], 0.0);
    }

    #[test]
    fn smooth_at_the_cutoff() {
        let p = params();
        let e = [0.6, 0.8];
        assert_eq!(pair_force([3.0, 0.0], e, e, &p), [0.0, 0.0]);
        let f = pair_force([3.0 - 1e-6, 0.0], e, e, &p);
        // s(r) = (1 − r²/r_c²)² vanishes quadratically: ~ (2e-6/3)² ≈ 4e-13.
        assert!(f[0].abs() < 1e-11 && f[0] != 0.0, "{f:?}");
    }

    #[test]
    fn traction_is_the_traceless_stress_times_e() {
        let (sxx, sxy) = (0.3, -0.7);
        let e = [0.28, 0.96];
        let t = traction(2.0, sxx, sxy, e);
        let full = [[sxx, sxy], [sxy, -sxx]];
        for a in 0..2 {
            let v = 2.0 * (full[a][0] * e[0] + full[a][1] * e[1]);
            assert!((t[a] - v).abs() < 1e-15);
        }
    }

    #[test]
    fn the_default_time_step_is_inside_the_steric_bound() {
        let p = params();
        let b = steric_time_step(&p, 1.0, 1.0).unwrap();
        assert!(wca_force(b.r_star, &p) > 2.7 && wca_force(b.r_star, &p) < 2.9, "{b:?}");
        assert!(1e-3 < b.suggested_dt && b.suggested_dt < b.stable_dt, "{b:?}");
    }
}
