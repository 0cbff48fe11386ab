//! Collision operators on shifted populations g_i = f_i − w_i, with Guo forcing.
//!
//! All three operators share the macroscopic moments ρ = 1 + Σ g_i,
//! ρu = Σ g_i c_i + F/2 (Guo, Zheng & Shi, Phys. Rev. E 65, 046308, 2002) and the
//! second-order equilibrium. Storing g instead of f keeps the stored numbers of the order
//! of u and δρ, so f32 rounding is relative to the perturbation rather than to w_i
//! (unshifted f32 floors the Taylor–Green error near 3e-4).
//!
//! * [`Operator::Bgk`]: g' = g − ω (g − g^eq) + (1 − ω/2) S, ω = 1/τ.
//! * [`Operator::Trt`]: the symmetric and antisymmetric parts relax with ω⁺ = 1/τ and ω⁻
//!   chosen so that Λ = (1/ω⁺ − ½)(1/ω⁻ − ½) is the magic parameter (Ginzburg 2008);
//!   the forcing splits the same way.
//! * [`Operator::Mrt`]: the Lallemand–Luo moment basis (Phys. Rev. E 61, 6546, 2000);
//!   the two shear moments relax with 1/τ and every other non-conserved moment with 1
//!   (energy, energy², heat fluxes), forcing as in Guo & Zheng's MRT form
//!   m' = m − S(m − m^eq) + (I − S/2) M S_F.
//!
//! The Guo source is S_i = w_i [3 (c_i − u)·F + 9 (c_i·u)(c_i·F)].

use crate::d2q9::{CX, CY, W};
use crate::real::Real;

/// Which collision operator the lattice uses.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Operator {
    /// Single relaxation time ω = 1/τ.
    Bgk,
    /// Two relaxation times with magic parameter Λ (3/16 is the usual choice).
    Trt {
        /// Λ = (τ⁺ − ½)(τ⁻ − ½).
        magic: f64,
    },
    /// Multiple relaxation times: shear at 1/τ, all other non-conserved moments at 1.
    Mrt,
}

impl Operator {
    /// Short lowercase name (`bgk`, `trt`, `mrt`).
    pub fn name(&self) -> &'static str {
        match self {
            Operator::Bgk => "bgk",
            Operator::Trt { .. } => "trt",
            Operator::Mrt => "mrt",
        }
    }

    /// The relaxation rate of the bulk (trace) part of the second moment at relaxation time τ.
    pub fn bulk_rate(&self, tau: f64) -> f64 {
        match self {
            Operator::Mrt => 1.0,
            _ => 1.0 / tau,
        }
    }
}

/// One cell's collision: relaxes the shifted populations `g` in place under force
/// density `(fx, fy)` (lattice units) and returns (ρ, u²) of the pre-collision state
/// for the stability guard.
pub(crate) trait Collide<T: Real>: Sync {
    fn collide(&self, g: &mut [T; 9], fx: T, fy: T) -> (T, T);

    /// [`Collide::collide`] with zero force, without the force terms. The compiler cannot
    /// drop them itself (x + 0.0 is not x for x = −0.0, and 0.0·x is not 0 for x = ∞ or
    /// NaN), so an operator may write this path out; it must return the same values
    /// (equal as floats: only the sign of a zero may differ) in the same order of
    /// operations otherwise. The default calls `collide` with a zero force.
    #[inline(always)]
    fn collide_unforced(&self, g: &mut [T; 9]) -> (T, T) {
        self.collide(g, T::ZERO, T::ZERO)
    }
}

/// Density deviation δρ = Σ g, density, and physical velocity of shifted populations,
/// u = (Σ g c + half·F)/ρ.
#[inline(always)]
pub(crate) fn macroscopic<T: Real>(g: &[T; 9], fx: T, fy: T, half: T) -> (T, T, T, T) {
    let (d, rho, jx, jy) = moments(g, fx, fy, half);
    let inv = T::ONE / rho;
    (d, rho, jx * inv, jy * inv)
}

/// The linear equilibrium terms 3 w_i c_i·(ρu): (ρu)·c/3 on the axes, /12 on the
/// diagonals. They are computed by (correctly rounded) division rather than by
/// multiplication with rounded weights: in f32, 1/9 and 1/36 are both rounded up by
/// 7.5e-9, so Σ w c c exceeds 1/3 by that much and the equilibrium's momentum would
/// exceed ρu by the same factor at every node and step, a systematic growth of u
/// (2e-5 over 2000 steps) that bends the f32 Taylor–Green convergence order. Division
/// rounds each value to nearest, so the momentum error no longer accumulates one way.
#[inline(always)]
fn linear_terms<T: Real>(jx: T, jy: T) -> [T; 9] {
    let (three, twelve) = (T::from_f64(3.0), T::from_f64(12.0));
    let (ax, ay) = (jx / three, jy / three);
    let (dp, dm) = ((jx + jy) / twelve, (jy - jx) / twelve);
    [T::ZERO, ax, ay, -ax, -ay, dp, dm, -dp, -dm]
}

/// δρ, ρ and the momentum ρu = Σ g c + half·F. The equilibria below use ρu directly in
/// their linear terms, never ρ·(ρu/ρ): in f32, ρ = 1 + δρ carries a rounding error of
/// up to 6e-8 that would otherwise enter every step through the largest term, w ρ 3c·u.
#[inline(always)]
fn moments<T: Real>(g: &[T; 9], fx: T, fy: T, half: T) -> (T, T, T, T) {
    let (d, jx, jy) = sums(g);
    (d, T::ONE + d, jx + half * fx, jy + half * fy)
}

/// δρ = Σ g and Σ g c, the sums every moment starts from.
#[inline(always)]
fn sums<T: Real>(g: &[T; 9]) -> (T, T, T) {
    let d = ((g[0] + g[1]) + (g[2] + g[3])) + ((g[4] + g[5]) + (g[6] + g[7])) + g[8];
    let jx = ((g[1] - g[3]) + (g[5] - g[6])) + (g[8] - g[7]);
    let jy = ((g[2] - g[4]) + (g[5] + g[6])) - (g[7] + g[8]);
    (d, jx, jy)
}

/// |u|² for the stability guard, u = j/ρ as [`macroscopic`] computes it, so that every
/// kernel's verdict is the same as the guard's pre-check (only the two-lattice kernel
/// uses it; elsewhere it is dead code).
#[inline(always)]
fn speed2<T: Real>(jx: T, jy: T, inv: T) -> T {
    let (ux, uy) = (jx * inv, jy * inv);
    ux * ux + uy * uy
}

/// The moments of an unforced node, computed as `moments` and the operators compute them
/// with F = 0 (jx + ½·0 is jx as a value): δρ, ρ, j = Σ g c, 1/ρ and j².
#[derive(Clone, Copy)]
struct Unforced<T> {
    d: T,
    rho: T,
    jx: T,
    jy: T,
    inv: T,
    jj: T,
}

#[inline(always)]
fn unforced<T: Real>(g: &[T; 9]) -> Unforced<T> {
    let (d, jx, jy) = sums(g);
    let rho = T::ONE + d;
    Unforced { d, rho, jx, jy, inv: T::ONE / rho, jj: jx.mul_add(jx, jy * jy) }
}

/// BGK parameters in the kernel's precision.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Bgk<T> {
    omega: T,
    force_factor: T,
}

impl<T: Real> Bgk<T> {
    pub(crate) fn new(tau: f64) -> Self {
        let omega = 1.0 / tau;
        Self { omega: T::from_f64(omega), force_factor: T::from_f64(1.0 - 0.5 * omega) }
    }
}

impl<T: Real> Collide<T> for Bgk<T> {
    /// The second-order terms are written in the momentum j = ρu rather than in u:
    /// ρ(4.5 (c·u)² − 1.5 u²) = (4.5 (c·j)² − 1.5 j²)/ρ, and the source's
    /// 9 (c·u)(c·F) − 3 u·F likewise, so that everything but one product per population
    /// is computed while 1/ρ is still being divided. The division is the longest latency of
    /// a node; with it at the end of the chain the out-of-order core overlaps more nodes.
    /// Products that are added at once are fused ([`Real::mul_add`]): g − ω X is one
    /// operation, as are g − w δρ, (4.5 c·j) c·j − 1.5 j² and X − (w q)/ρ.
    #[inline(always)]
    fn collide(&self, g: &mut [T; 9], fx: T, fy: T) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let (d, rho, jx, jy) = moments(g, fx, fy, c(0.5));
        let inv = T::ONE / rho;
        let jj = jx.mul_add(jx, jy * jy);
        let jf = jx * fx + jy * fy;
        let lin = linear_terms(jx, jy);
        let (om, ff) = (-self.omega, self.force_factor);
        let w0 = c(W[0]);
        let jj15 = c(1.5) * jj;
        let s0 = -(ff * w0 * c(3.0) * jf);
        let x0 = (w0 * jj15).mul_add(inv, (-w0).mul_add(d, g[0]));
        g[0] = om.mul_add(x0, g[0]) + s0 * inv;
        // Pairs (i, opposite): the even parts of equilibrium and source are shared,
        // the odd parts change sign.
        for (i, j) in [(1usize, 3usize), (2, 4), (5, 7), (6, 8)] {
            let w = c(W[i]);
            let (cx, cy) = (c(CX[i] as f64), c(CY[i] as f64));
            let cj = cx * jx + cy * jy;
            let cf = cx * fx + cy * fy;
            let pn = -w * (c(4.5) * cj).mul_add(cj, -jj15);
            let s_even = ff * w * (c(9.0) * cj * cf - c(3.0) * jf);
            let s_odd = ff * w * c(3.0) * cf;
            let xi = pn.mul_add(inv, (-w).mul_add(d, g[i]) - lin[i]);
            let xj = pn.mul_add(inv, (-w).mul_add(d, g[j]) + lin[i]);
            g[i] = om.mul_add(xi, g[i]) + (s_even * inv + s_odd);
            g[j] = om.mul_add(xj, g[j]) + (s_even * inv - s_odd);
        }
        (rho, speed2(jx, jy, inv))
    }

    /// `collide(g, 0, 0)` term by term: jx + ½·0 → jx, c·j with c_i ∈ {0, ±1} written
    /// out (0·j_y + j_x → j_x, −j_x + j_y → j_y − j_x, both exact), and the source terms,
    /// all ±0, dropped.
    #[inline(always)]
    fn collide_unforced(&self, g: &mut [T; 9]) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let Unforced { d, rho, jx, jy, inv, jj } = unforced(g);
        let lin = linear_terms(jx, jy);
        let om = -self.omega;
        let w0 = c(W[0]);
        let jj15 = c(1.5) * jj;
        let x0 = (w0 * jj15).mul_add(inv, (-w0).mul_add(d, g[0]));
        g[0] = om.mul_add(x0, g[0]);
        // c_i·j of directions 1, 2, 5, 6 (their opposites 3, 4, 7, 8 share the even part).
        let cj = [jx, jy, jx + jy, jy - jx];
        for (k, (i, j)) in [(1usize, 3usize), (2, 4), (5, 7), (6, 8)].into_iter().enumerate() {
            let w = c(W[i]);
            let pn = -w * (c(4.5) * cj[k]).mul_add(cj[k], -jj15);
            let xi = pn.mul_add(inv, (-w).mul_add(d, g[i]) - lin[i]);
            let xj = pn.mul_add(inv, (-w).mul_add(d, g[j]) + lin[i]);
            g[i] = om.mul_add(xi, g[i]);
            g[j] = om.mul_add(xj, g[j]);
        }
        (rho, speed2(jx, jy, inv))
    }
}

/// TRT parameters.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Trt<T> {
    omega_plus: T,
    omega_minus: T,
    factor_plus: T,
    factor_minus: T,
}

impl<T: Real> Trt<T> {
    pub(crate) fn new(tau: f64, magic: f64) -> Self {
        let omega_plus = 1.0 / tau;
        let omega_minus = 1.0 / (0.5 + magic / (tau - 0.5));
        Self {
            omega_plus: T::from_f64(omega_plus),
            omega_minus: T::from_f64(omega_minus),
            factor_plus: T::from_f64(1.0 - 0.5 * omega_plus),
            factor_minus: T::from_f64(1.0 - 0.5 * omega_minus),
        }
    }
}

impl<T: Real> Collide<T> for Trt<T> {
    #[inline(always)]
    fn collide(&self, g: &mut [T; 9], fx: T, fy: T) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let half = c(0.5);
        let (d, rho, jx, jy) = moments(g, fx, fy, half);
        let inv = T::ONE / rho;
        let jj = jx.mul_add(jx, jy * jy);
        let jf = jx * fx + jy * fy;
        let lin = linear_terms(jx, jy);
        let (op, om) = (self.omega_plus, self.omega_minus);
        let (fp, fm) = (self.factor_plus, self.factor_minus);
        let w0 = c(W[0]);
        let p0 = -(w0 * (c(1.5) * jj));
        let s0 = -(fp * w0 * c(3.0) * jf);
        g[0] = g[0] - op * ((g[0] - w0 * d) - p0 * inv) + s0 * inv;
        for (i, j) in [(1usize, 3usize), (2, 4), (5, 7), (6, 8)] {
            let w = c(W[i]);
            let (cx, cy) = (c(CX[i] as f64), c(CY[i] as f64));
            let cj = cx * jx + cy * jy;
            let cf = cx * fx + cy * fy;
            let (wd, p) = (w * d, w * (c(4.5) * cj * cj - c(1.5) * jj));
            let gp = half * (g[i] + g[j]);
            let gm = half * (g[i] - g[j]);
            let even = -op * ((gp - wd) - p * inv) + fp * w * (c(9.0) * cj * cf - c(3.0) * jf) * inv;
            let odd = -om * (gm - lin[i]) + fm * w * c(3.0) * cf;
            g[i] = g[i] + even + odd;
            g[j] = g[j] + even - odd;
        }
        (rho, speed2(jx, jy, inv))
    }

    /// `collide(g, 0, 0)` without the force terms (as [`Bgk`]'s).
    #[inline(always)]
    fn collide_unforced(&self, g: &mut [T; 9]) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let half = c(0.5);
        let Unforced { d, rho, jx, jy, inv, jj } = unforced(g);
        let lin = linear_terms(jx, jy);
        let (op, om) = (self.omega_plus, self.omega_minus);
        let w0 = c(W[0]);
        let p0 = -(w0 * (c(1.5) * jj));
        g[0] = g[0] - op * ((g[0] - w0 * d) - p0 * inv);
        let cj = [jx, jy, jx + jy, jy - jx];
        for (k, (i, j)) in [(1usize, 3usize), (2, 4), (5, 7), (6, 8)].into_iter().enumerate() {
            let w = c(W[i]);
            let (wd, p) = (w * d, w * (c(4.5) * cj[k] * cj[k] - c(1.5) * jj));
            let gp = half * (g[i] + g[j]);
            let gm = half * (g[i] - g[j]);
            let even = -op * ((gp - wd) - p * inv);
            let odd = -om * (gm - lin[i]);
            g[i] = g[i] + even + odd;
            g[j] = g[j] + even - odd;
        }
        (rho, speed2(jx, jy, inv))
    }
}

/// MRT parameters: shear rate 1/τ, other non-conserved rates 1.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Mrt<T> {
    s_nu: T,
    factor_nu: T,
}

impl<T: Real> Mrt<T> {
    pub(crate) fn new(tau: f64) -> Self {
        let s = 1.0 / tau;
        Self { s_nu: T::from_f64(s), factor_nu: T::from_f64(1.0 - 0.5 * s) }
    }
}

impl<T: Real> Collide<T> for Mrt<T> {
    #[inline(always)]
    fn collide(&self, g: &mut [T; 9], fx: T, fy: T) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let half = c(0.5);
        let (d, rho, rux, ruy) = moments(g, fx, fy, half);
        let inv = T::ONE / rho;
        // Quadratic terms in the momentum, ρ u u = (ρu)(ρu)/ρ, as in [`Bgk`].
        let jj = rux.mul_add(rux, ruy * ruy);
        let jf = rux * fx + ruy * fy;
        let (_, jx, jy) = sums(g);
        // Moments of g that are not relaxed to equilibrium at rate 1.
        let pxx = g[1] - g[2] + g[3] - g[4];
        let pxy = g[5] - g[6] + g[7] - g[8];
        // Rate-1 moments: m' = m_eq + ½ F_m.
        let e = c(-2.0) * d + c(3.0) * jj * inv + c(3.0) * jf * inv;
        let eps = d - c(3.0) * jj * inv - c(3.0) * jf * inv;
        let qx = -rux - half * fx;
        let qy = -ruy - half * fy;
        // Conserved momentum gains the full force.
        let jx = jx + fx;
        let jy = jy + fy;
        // Shear moments at rate s_ν.
        let sxx = (rux * rux - ruy * ruy) * inv;
        let fxx = self.factor_nu * c(2.0) * (rux * fx - ruy * fy) * inv;
        let pxx = pxx - self.s_nu * (pxx - sxx) + fxx;
        let fxy = self.factor_nu * (rux * fy + ruy * fx) * inv;
        let pxy = pxy - self.s_nu * (pxy - rux * ruy * inv) + fxy;
        mrt_populations(g, [d, e, eps, jx, jy, qx, qy, pxx, pxy]);
        (rho, speed2(rux, ruy, inv))
    }

    /// `collide(g, 0, 0)` without the force terms (as [`Bgk`]'s).
    #[inline(always)]
    fn collide_unforced(&self, g: &mut [T; 9]) -> (T, T) {
        let c = |v: f64| T::from_f64(v);
        let Unforced { d, rho, jx, jy, inv, jj } = unforced(g);
        let pxx = g[1] - g[2] + g[3] - g[4];
        let pxy = g[5] - g[6] + g[7] - g[8];
        let e = c(-2.0) * d + c(3.0) * jj * inv;
        let eps = d - c(3.0) * jj * inv;
        let pxx = pxx - self.s_nu * (pxx - (jx * jx - jy * jy) * inv);
        let pxy = pxy - self.s_nu * (pxy - jx * jy * inv);
        mrt_populations(g, [d, e, eps, jx, jy, -jx, -jy, pxx, pxy]);
        (rho, speed2(jx, jy, inv))
    }
}

/// Back to populations from the post-collision moments m = (δρ, e, ε, j_x, j_y, q_x, q_y,
/// p_xx, p_xy) with M⁻¹ = Mᵀ D⁻¹, D = diag(9, 36, 36, 6, 12, 6, 12, 4, 4). Mass and
/// momentum by correctly rounded division (see `linear_terms`).
#[inline(always)]
fn mrt_populations<T: Real>(g: &mut [T; 9], m: [T; 9]) {
    let c = |v: f64| T::from_f64(v);
    let [d, e, eps, jx, jy, qx, qy, pxx, pxy] = m;
    let a = d / c(9.0);
    let b = e * c(1.0 / 36.0);
    let h = eps * c(1.0 / 36.0);
    let jx6 = jx / c(6.0);
    let jy6 = jy / c(6.0);
    let qx12 = qx * c(1.0 / 12.0);
    let qy12 = qy * c(1.0 / 12.0);
    let pxx4 = pxx * c(0.25);
    let pxy4 = pxy * c(0.25);
    let axis = a - b - c(2.0) * h;
    let diag = a + c(2.0) * b + h;
    g[0] = a - c(4.0) * b + c(4.0) * h;
    g[1] = axis + jx6 - c(2.0) * qx12 + pxx4;
    g[2] = axis + jy6 - c(2.0) * qy12 - pxx4;
    g[3] = axis - jx6 + c(2.0) * qx12 + pxx4;
    g[4] = axis - jy6 + c(2.0) * qy12 - pxx4;
    g[5] = diag + jx6 + qx12 + jy6 + qy12 + pxy4;
    g[6] = diag - jx6 - qx12 + jy6 + qy12 - pxy4;
    g[7] = diag - jx6 - qx12 - jy6 - qy12 + pxy4;
    g[8] = diag + jx6 + qx12 - jy6 - qy12 - pxy4;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::d2q9::{equilibrium, moments};

    fn shifted(f: [f64; 9]) -> [f64; 9] {
        std::array::from_fn(|i| f[i] - W[i])
    }

    fn guo_source(ux: f64, uy: f64, fx: f64, fy: f64) -> [f64; 9] {
        std::array::from_fn(|i| {
            let (cx, cy) = (CX[i] as f64, CY[i] as f64);
            let cu = cx * ux + cy * uy;
            W[i] * (3.0 * ((cx - ux) * fx + (cy - uy) * fy) + 9.0 * cu * (cx * fx + cy * fy))
        })
    }

    /// The equilibrium is a fixed point of every operator without force.
    #[test]
    fn equilibrium_is_a_fixed_point() {
        let feq = equilibrium(1.05, 0.04, -0.07);
        let ops: [Box<dyn Collide<f64>>; 3] =
            [Box::new(Bgk::new(0.7)), Box::new(Trt::new(0.7, 3.0 / 16.0)), Box::new(Mrt::new(0.7))];
        for op in &ops {
            let mut g = shifted(feq);
            op.collide(&mut g, 0.0, 0.0);
            for i in 0..9 {
                assert!((g[i] + W[i] - feq[i]).abs() < 1e-16, "dir {i}");
            }
        }
    }

    /// With τ = 1 and Λ = 1/4 (ω⁻ = 1), all three operators are identical: a check of
    /// the TRT split, the MRT basis, its inverse and its forcing moments against BGK.
    #[test]
    fn operators_agree_at_tau_one() {
        let mut g0 = shifted(equilibrium(0.98, 0.03, 0.05));
        for (i, v) in g0.iter_mut().enumerate() {
            *v += 1e-3 * ((i * 7 % 5) as f64 - 2.0);
        }
        let (fx, fy) = (2e-4, -1e-4);
        let mut a = g0;
        let mut b = g0;
        let mut c = g0;
        Bgk::new(1.0).collide(&mut a, fx, fy);
        Trt::new(1.0, 0.25).collide(&mut b, fx, fy);
        Mrt::new(1.0).collide(&mut c, fx, fy);
        for i in 0..9 {
            assert!((a[i] - b[i]).abs() < 1e-16, "trt dir {i}");
            assert!((a[i] - c[i]).abs() < 1e-16, "mrt dir {i}: {} vs {}", a[i], c[i]);
        }
    }

    /// Collision conserves mass and changes momentum by exactly F, for every operator.
    #[test]
    fn collision_conserves_mass_and_adds_force() {
        let mut g0 = shifted(equilibrium(1.02, -0.05, 0.02));
        for (i, v) in g0.iter_mut().enumerate() {
            *v += 2e-3 * ((i * 3 % 4) as f64 - 1.5);
        }
        let (fx, fy) = (3e-4, 5e-4);
        let ops: [Box<dyn Collide<f64>>; 3] =
            [Box::new(Bgk::new(0.55)), Box::new(Trt::new(0.55, 3.0 / 16.0)), Box::new(Mrt::new(0.55))];
        let before = moments(&std::array::from_fn(|i| g0[i] + W[i]));
        for op in &ops {
            let mut g = g0;
            op.collide(&mut g, fx, fy);
            let after = moments(&std::array::from_fn(|i| g[i] + W[i]));
            assert!((after[0] - before[0]).abs() < 1e-15);
            assert!((after[1] - before[1] - fx).abs() < 1e-15);
            assert!((after[2] - before[2] - fy).abs() < 1e-15);
        }
    }

    /// The unforced paths give the values of `collide` with zero force (f32 and f64, random
    /// states around equilibrium, every operator; == treats ±0 as equal).
    #[test]
    fn unforced_paths_equal_zero_force() {
        fn check<T: Real>() {
            let mut rand = crate::uniform_noise(0x9e37_79b9_7f4a_7c15u64);
            let ops: [Box<dyn Collide<T>>; 3] =
                [Box::new(Bgk::new(0.61)), Box::new(Trt::new(0.61, 3.0 / 16.0)), Box::new(Mrt::new(0.61))];
            for trial in 0..2000 {
                let feq = equilibrium(1.0 + 0.1 * rand(), 0.1 * rand(), 0.1 * rand());
                let amp = [0.0, 1e-6, 1e-3, 3e-2][trial % 4];
                let g0: [T; 9] = std::array::from_fn(|i| T::from_f64(feq[i] - W[i] + amp * rand()));
                for op in &ops {
                    let (mut a, mut b) = (g0, g0);
                    let ra = op.collide(&mut a, T::ZERO, T::ZERO);
                    let rb = op.collide_unforced(&mut b);
                    assert!(ra == rb && a == b, "trial {trial}: {a:?} vs {b:?}");
                }
            }
        }
        check::<f64>();
        check::<f32>();
    }

    /// The Guo source's moments are 0, F and (uF + Fu): the basis of the momentum test.
    #[test]
    fn guo_source_moments() {
        let (ux, uy, fx, fy) = (0.03, -0.02, 1e-3, 2e-3);
        let m = moments(&guo_source(ux, uy, fx, fy));
        let want = [0.0, fx, fy, 2.0 * ux * fx, ux * fy + uy * fx, 2.0 * uy * fy];
        for k in 0..6 {
            assert!((m[k] - want[k]).abs() < 1e-17, "moment {k}");
        }
    }
}
