//! The stability guard: no step may leave a state with a non-finite, non-positive or
//! too fast node.
//!
//! Every step checks every node's pre-collision moments of time n+1: ρ > 0 and
//! |u|² ≤ Ma_max²/3 (both false for NaN), computed in the kernel's precision exactly as
//! the collision computes them. If a node fails, the lattice keeps state n (whose moments
//! passed the same check one step earlier), and [`Error::Unstable`] names step n+1 and
//! the first failing node in row-major order. The first step after an initialisation or
//! a restore also checks the initial state itself (in f64, [`Lattice::check`]).
//!
//! * Two lattices: the check runs inside the kernel; on failure the freshly written
//!   lattice is discarded. Three buffers rotate (state n − 1, state n, the one being
//!   written) so that the pre-collision populations of time n stay available for
//!   [`Lattice::stress_neq`]; the rotation costs no copying and no extra traffic.
//! * In place: the kernel overwrites state n, so the verdict must be known before it
//!   runs. Each in-place step also returns B = max |g*_i|/w_i of the state it wrote
//!   (NaN-propagating, [`RowBound`]). Since every population the next step reads is one
//!   of those, B and a bound on the pending forces bound ρ from below and |u| from above
//!   at every node ([`Lattice::bound_proves_pass`]); when that proves the check passes,
//!   the step runs directly. Otherwise (a fast flow, a fresh or restored state, after
//!   [`Lattice::poke`]) an exact read-only pass ([`check_rows`]) runs the guard's test
//!   first (9 more values read per node), and the kernel runs only if every node passes.
//!   With the default Mach limit 0.3 and no force, the bound suffices while B < 0.26,
//!   that is for lattice speeds up to about 0.06 (B ≈ 3√2 |u| from the diagonal
//!   populations).
//!
//! The bound is kept as three running integer maxima per row over the bit patterns of
//! |g*| (rest, axis, diagonal weights), scaled once per row, because that is far cheaper
//! than the read-only check it lets the kernel skip.

use rayon::prelude::*;

use super::Lattice;
use super::kernel::{ForceField, avx2_copy, fastest, vector_path};
use super::layout::wrap;
use crate::collision::macroscopic;
use crate::d2q9::{CX, CY, OPP};
use crate::error::{Error, Instability, Result};
use crate::real::Real;

/// The guard's verdict on one node's pre-collision moments: 0 < ρ < ∞ and |u|² within
/// the Mach limit (NaN fails every comparison). ρ = +∞ needs its own test: a +∞ rest
/// population with finite others gives ρ = +∞ > 0 and u = j/ρ = 0, and the step after
/// would be NaN.
#[inline(always)]
pub(super) fn passes<T: Real>(rho: T, u2: T, lim: T) -> bool {
    // In f32, f64::MAX rounds to +∞, so this is ρ < +∞ in either precision.
    (rho > T::ZERO) & (rho < T::from_f64(f64::MAX)) & (u2 <= lim)
}

/// The guard's verdict on one node's density and u²; `None` when it passes.
fn classify(rho: f64, u2: f64, max_mach: f64) -> Option<Instability> {
    if !(rho.is_finite() && u2.is_finite()) {
        Some(Instability::NotFinite)
    } else if rho <= 0.0 {
        Some(Instability::NegativeDensity { rho })
    } else if u2 > max_mach * max_mach / 3.0 {
        Some(Instability::Mach { mach: (3.0 * u2).sqrt(), limit: max_mach })
    } else {
        None
    }
}

/// The guard's look-ahead quantity b = max_i |g*_i| / w_i over a row's post-collision
/// populations, kept as running maxima of |g*| per weight class (rest, axes, diagonals)
/// in [`Real::to_ordered_bits`] form (NaN is the largest pattern, so an integer max keeps
/// it) and scaled by 1/w once per row: rounding is monotone, so the max of the scaled
/// values is the scaled max.
#[derive(Clone, Copy, Default)]
pub(super) struct RowBound<T: Real> {
    rest: T::Bits,
    axis: T::Bits,
    diag: T::Bits,
}

impl<T: Real> RowBound<T> {
    #[inline(always)]
    pub(super) fn fold(&mut self, g: &[T; 9]) {
        let b = |i: usize| g[i].abs().to_ordered_bits();
        self.rest = self.rest.max(b(0));
        self.axis = self.axis.max(b(1).max(b(2)).max(b(3).max(b(4))));
        self.diag = self.diag.max(b(5).max(b(6)).max(b(7).max(b(8))));
    }

    /// b as ordered bits.
    #[inline(always)]
    pub(super) fn value(&self) -> T::Bits {
        let scaled = |bits: T::Bits, inv_w: f64| (T::from_ordered_bits(bits) * T::from_f64(inv_w)).to_ordered_bits();
        scaled(self.rest, 2.25).max(scaled(self.axis, 9.0)).max(scaled(self.diag, 36.0))
    }
}

/// The guard's exact test of the step that `buf` is about to take, without writing: row y
/// passes when every node's pre-collision ρ > 0 and |u|² ≤ `lim`, computed in `T` from
/// the same populations and forces, in the same order, as the kernel's collision.
/// `srows[i]` is the row the populations of direction i come from, read at x − `shift[i]`.
#[inline(always)]
fn check_row<T: Real, F: ForceField<T>>(
    srows: [&[T]; 9],
    shift: [i32; 9],
    n: usize,
    y: usize,
    force: &F,
    lim: T,
) -> bool {
    let half = T::from_f64(0.5);
    let pass = |g: &[T; 9], x: usize| {
        let (fx, fy) = force.at(y, x);
        let (_, rho, ux, uy) = macroscopic(g, fx, fy, half);
        passes(rho, ux * ux + uy * uy, lim)
    };
    let mut ok = true;
    for x in [0, n - 1] {
        let g: [T; 9] = std::array::from_fn(|q| srows[q][wrap(x, shift[q], n)]);
        ok &= pass(&g, x);
    }
    let m = n - 2;
    let s: [&[T]; 9] = std::array::from_fn(|q| &srows[q][(1 - shift[q]) as usize..][..m]);
    for i in 0..m {
        let g = [s[0][i], s[1][i], s[2][i], s[3][i], s[4][i], s[5][i], s[6][i], s[7][i], s[8][i]];
        ok &= pass(&g, i + 1);
    }
    ok
}

avx2_copy!(check_row_avx2 = check_row[T: Real, F: ForceField<T>](
    srows: [&[T]; 9], shift: [i32; 9], n: usize, y: usize, force: &F, lim: T,
) -> bool);

/// [`check_row`] for every row of an in-place lattice in either layout.
pub(super) fn check_rows<T: Real, F: ForceField<T>>(
    buf: &[T],
    swapped: bool,
    n: usize,
    stride: usize,
    force: &F,
    lim: T,
) -> Vec<bool> {
    let min_rows = (16_384 / n).max(1);
    (0..n)
        .into_par_iter()
        .with_min_len(min_rows)
        .map(|y| {
            let (srows, shift): ([&[T]; 9], [i32; 9]) = if swapped {
                (std::array::from_fn(|q| &buf[(y * 9 + OPP[q]) * stride..][..n]), [0; 9])
            } else {
                (std::array::from_fn(|q| &buf[(wrap(y, CY[q], n) * 9 + q) * stride..][..n]), CX)
            };
            fastest!(vector_path(), check_row | check_row_avx2(srows, shift, n, y, force, lim))
        })
        .collect()
}

impl<T: Real> Lattice<T> {
    /// Checks the moments of the current state (the guard's test, in f64): used before
    /// the first step after an initialisation or restore.
    pub fn check(&self) -> Result<()> {
        let n = self.cfg.n;
        for iy in 0..n {
            for ix in 0..n {
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                if let Some(kind) = classify(rho, ux * ux + uy * uy, self.cfg.max_mach) {
                    return Err(Error::Unstable { step: self.step, ix, iy, kind });
                }
            }
        }
        Ok(())
    }

    /// The guard's limit on |u|² in the kernel's precision: Ma_max²/3.
    pub(super) fn speed2_limit(&self) -> T {
        T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0)
    }

    /// True when the look-ahead bound proves that every node passes the guard in the
    /// coming step, so that the in-place kernel may overwrite the state.
    ///
    /// Every pre-collision population of the coming step is a post-collision population
    /// of the current state, so |g_i| ≤ w_i B with B = max |g*_i|/w_i (`bound`). Then
    /// δρ = Σ g_i ≥ −B (Σ w_i = 1), |Σ g_i c_ix| ≤ B (2/9 + 4/36) = B/3, likewise for y,
    /// and |u|² ≤ [(B/3 + F_x/2)² + (B/3 + F_y/2)²]/ρ² with F bounded by the pending
    /// forces plus the body force. Each factor carries a 1 % margin, far above the
    /// rounding of the kernel's ten-odd operations in `T` (relative 1e-6 in f32).
    pub(super) fn bound_proves_pass(&self, lim: T) -> bool {
        let Some(b) = self.bound else { return false };
        let pending = if self.forced { self.force_max } else { [0.0; 2] };
        let fx = pending[0] + self.body[0].abs();
        let fy = pending[1] + self.body[1].abs();
        let rho = 1.0 - 1.01 * b;
        if !(rho > 0.05 && fx.is_finite() && fy.is_finite()) {
            return false;
        }
        let jx = 1.01 * (b / 3.0 + 0.5 * fx);
        let jy = 1.01 * (b / 3.0 + 0.5 * fy);
        1.01 * (jx * jx + jy * jy) <= lim.to_f64() * rho * rho
    }

    /// The error of a step that failed the guard on row `iy`; drops the pending forces.
    pub(super) fn unstable(&mut self, iy: usize) -> Error {
        let (ix, kind) = self.locate_failure(iy);
        self.clear_forces();
        Error::Unstable { step: self.step + 1, ix, iy, kind }
    }

    /// Repeats the guard's test in the kernel's precision on row `iy` to name the node.
    fn locate_failure(&self, iy: usize) -> (usize, Instability) {
        let n = self.cfg.n;
        let lim = self.speed2_limit();
        for ix in 0..n {
            let g = self.gathered(&self.bufs[self.cur], ix, iy);
            let k = iy * n + ix;
            let fx = self.force_x[k] + T::from_f64(self.body[0]);
            let fy = self.force_y[k] + T::from_f64(self.body[1]);
            let (_, rho, ux, uy) = macroscopic(&g, fx, fy, T::from_f64(0.5));
            let u2 = ux * ux + uy * uy;
            if !passes(rho, u2, lim) {
                let (rho, u2) = (rho.to_f64(), u2.to_f64());
                let max = self.cfg.max_mach;
                // A node at the threshold in T may pass in f64: it is still a Mach failure.
                let kind = classify(rho, u2, max).unwrap_or(Instability::Mach { mach: (3.0 * u2).sqrt(), limit: max });
                return (ix, kind);
            }
        }
        (0, Instability::NotFinite)
    }
}

#[cfg(test)]
mod tests {
    use super::super::LatticeConfig;
    use super::super::kernel::Planes;
    use super::*;
    use crate::flows;

    /// 1/w_i as the kernel multiplies by it.
    const INV_W: [f64; 9] = [2.25, 9.0, 9.0, 9.0, 9.0, 36.0, 36.0, 36.0, 36.0];

    /// Whenever the look-ahead bound says the coming step passes, the exact check agrees:
    /// random in-place states of growing amplitude, both layouts, with and without forces,
    /// in f32 and f64, up to and beyond the point where the bound gives up.
    fn bound_is_sound<T: Real>() {
        let n = 6;
        let mut rand = crate::uniform_noise(0x2545_f491_4f6c_dd1du64);
        let (mut proven, mut refuted) = (0, 0);
        for trial in 0..3000 {
            let amp = 0.6 * (trial % 100) as f64 / 100.0;
            let mut cfg = LatticeConfig::new(n, 0.7);
            cfg.max_mach = 0.05 + 0.9 * (trial % 7) as f64 / 7.0;
            let mut lat = Lattice::<T>::new(cfg).unwrap();
            // Populations chosen so that |g|/w reaches `amp` at some nodes.
            for v in lat.bufs[0].iter_mut() {
                *v = T::from_f64(amp * rand() / 9.0);
            }
            let max = lat.bufs[0]
                .chunks_exact(lat.stride)
                .enumerate()
                .fold(0.0f64, |m, (r, row)| row[..n].iter().fold(m, |m, v| m.max(v.to_f64().abs() * INV_W[r % 9])));
            lat.bound = Some(max);
            lat.swapped = trial % 2 == 1;
            if trial % 3 == 0 {
                lat.set_body_force(0.02 * rand(), 0.02 * rand());
            }
            if trial % 5 == 0 {
                lat.add_node_force(1, 2, 0.05 * rand(), 0.05 * rand());
            }
            let lim = T::from_f64(cfg.max_mach * cfg.max_mach / 3.0);
            let (bx, by) = (T::from_f64(lat.body[0]), T::from_f64(lat.body[1]));
            let planes = Planes { fx: &lat.force_x, fy: &lat.force_y, n, bx, by };
            let exact = check_rows(&lat.bufs[0], lat.swapped, n, lat.stride, &planes, lim).iter().all(|&r| r);
            if lat.bound_proves_pass(lim) {
                assert!(exact, "trial {trial}: the bound passed a failing state");
                proven += 1;
            } else if !exact {
                refuted += 1;
            }
        }
        assert!(proven > 300 && refuted > 300, "{proven} proven, {refuted} failing");
    }

    #[test]
    fn look_ahead_bound_is_sound() {
        bound_is_sound::<f64>();
        bound_is_sound::<f32>();
    }

    /// The bound of a state written by the kernel is what the test above assumes:
    /// max |g*|/w over the lattice.
    #[test]
    fn kernel_reports_the_bound_of_its_output() {
        for streaming_steps in [1, 2] {
            let n = 9;
            let mut lat = Lattice::<f64>::new(LatticeConfig::new(n, 0.7)).unwrap();
            lat.set_equilibrium(|ix, iy| flows::grid_noise(n, 0.05, 3, ix, iy));
            lat.run(streaming_steps).unwrap();
            let want = lat.bufs[0]
                .chunks_exact(lat.stride)
                .enumerate()
                .fold(0.0f64, |m, (r, row)| row[..n].iter().fold(m, |m, v| m.max(v.abs() * INV_W[r % 9])));
            assert_eq!(lat.bound, Some(want));
            lat.poke(2, 3, 5, f64::NAN);
            assert_eq!(lat.bound, None);
        }
    }
}
