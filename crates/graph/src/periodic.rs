//! Minimum-image geometry of the periodic square box `[0, L) × [0, L)`: the one
//! implementation of displacement and wrapping used everywhere in the workspace.
//!
//! The space is two small functions, as in jax-md: [`Periodic::displacement`] (the
//! minimum-image r_a − r_b) and [`Periodic::shift`] (move, then wrap into the box).
//!
//! # Exactness
//!
//! For coordinates already in `[0, L)` the per-axis difference d = a − b lies in (−L, L)
//! and the image correction d ∓ L is exact in floating point (Sterbenz: L/2 ≤ |d| ≤ 2L),
//! so the result is never longer than L/2 per axis, and `displacement(a, b)` is exactly
//! `−displacement(b, a)` (IEEE subtraction is antisymmetric and the correction is
//! symmetric). At exactly |d| = L/2 the two images are equally near; d is kept as is.
//! Coordinates outside the box are first reduced by a whole number of box lengths.

use crate::error::{Error, Result};

/// The periodic square box of side L (particle length units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Periodic {
    side: f64,
    half: f64,
}

impl Periodic {
    /// A box of side `side`; errors unless it is finite and positive.
    pub fn new(side: f64) -> Result<Self> {
        if !(side.is_finite() && side > 0.0) {
            return Err(Error::BadSide { side });
        }
        Ok(Self { side, half: 0.5 * side })
    }

    /// The side length L.
    #[inline]
    pub fn side(&self) -> f64 {
        self.side
    }

    /// Checks that `cutoff` is finite, positive and below L/2, where every pair has a
    /// single nearest image.
    pub fn check_cutoff(&self, cutoff: f64) -> Result<()> {
        if !(cutoff.is_finite() && cutoff > 0.0) {
            return Err(Error::BadCutoff { cutoff });
        }
        if cutoff >= self.half {
            return Err(Error::CutoffTooLarge { cutoff, half: self.half });
        }
        Ok(())
    }

    /// Minimum image of one coordinate difference `d`: the representative of d modulo L
    /// in [−L/2, L/2]. Exact for |d| < L (see the module docs).
    #[inline(always)]
    pub fn min_image(&self, d: f64) -> f64 {
        let d = if d.abs() >= self.side { d - self.side * (d / self.side).round() } else { d };
        self.min_image_near(d)
    }

    /// [`Periodic::min_image`] for |d| < L (both coordinates in the box): one comparison
    /// per side, no rounding.
    #[inline(always)]
    pub(crate) fn min_image_near(&self, d: f64) -> f64 {
        if d > self.half {
            d - self.side
        } else if d < -self.half {
            d + self.side
        } else {
            d
        }
    }

    /// Minimum-image displacement r_a − r_b.
    #[inline(always)]
    pub fn displacement(&self, a: [f64; 2], b: [f64; 2]) -> [f64; 2] {
        [self.min_image(a[0] - b[0]), self.min_image(a[1] - b[1])]
    }

    /// Squared minimum-image distance |r_a − r_b|².
    #[inline(always)]
    pub fn distance2(&self, a: [f64; 2], b: [f64; 2]) -> f64 {
        let [dx, dy] = self.displacement(a, b);
        dx * dx + dy * dy
    }

    /// One coordinate wrapped into [0, L). Values already in the box are returned
    /// unchanged (bit for bit).
    #[inline(always)]
    pub fn wrap_coord(&self, x: f64) -> f64 {
        if (0.0..self.side).contains(&x) {
            return x;
        }
        let w = x.rem_euclid(self.side);
        // rem_euclid returns L itself for tiny negative inputs (−1e−17 + L rounds to L).
        if w >= self.side { 0.0 } else { w }
    }

    /// A position wrapped into [0, L)².
    #[inline(always)]
    pub fn wrap(&self, r: [f64; 2]) -> [f64; 2] {
        [self.wrap_coord(r[0]), self.wrap_coord(r[1])]
    }

    /// Moves `r` by `dr` and wraps the result into the box.
    #[inline(always)]
    pub fn shift(&self, r: [f64; 2], dr: [f64; 2]) -> [f64; 2] {
        self.wrap([r[0] + dr[0], r[1] + dr[1]])
    }

    /// True when `r` lies in [0, L)².
    #[inline(always)]
    pub fn contains(&self, r: [f64; 2]) -> bool {
        (0.0..self.side).contains(&r[0]) && (0.0..self.side).contains(&r[1])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimum_image_at_the_box_edge() {
        let p = Periodic::new(10.0).unwrap();
        assert_eq!(p.displacement([0.5, 9.5], [9.5, 0.5]), [1.0, -1.0]);
        assert_eq!(p.displacement([9.5, 0.5], [0.5, 9.5]), [-1.0, 1.0]);
        // Exactly half the box: kept as is, and antisymmetric.
        assert_eq!(p.displacement([5.0, 0.0], [0.0, 0.0]), [5.0, 0.0]);
        assert_eq!(p.displacement([0.0, 0.0], [5.0, 0.0]), [-5.0, 0.0]);
        // Far outside the box: reduced by whole box lengths.
        assert_eq!(p.displacement([31.0, -21.0], [0.0, 0.0]), [1.0, -1.0]);
    }

    #[test]
    fn wrap_keeps_inside_values_and_never_returns_the_side() {
        let p = Periodic::new(10.0).unwrap();
        assert_eq!(p.wrap([0.0, 9.999]), [0.0, 9.999]);
        assert_eq!(p.wrap([10.0, -0.5]), [0.0, 9.5]);
        assert_eq!(p.wrap_coord(-1e-17), 0.0);
        assert_eq!(p.shift([9.5, 0.25], [1.0, -0.5]), [0.5, 9.75]);
    }

    #[test]
    fn bad_side_and_cutoff_are_errors() {
        assert!(matches!(Periodic::new(0.0), Err(Error::BadSide { .. })));
        assert!(matches!(Periodic::new(f64::NAN), Err(Error::BadSide { .. })));
        let p = Periodic::new(10.0).unwrap();
        assert!(matches!(p.check_cutoff(5.0), Err(Error::CutoffTooLarge { .. })));
        assert!(matches!(p.check_cutoff(-1.0), Err(Error::BadCutoff { .. })));
        assert!(p.check_cutoff(4.999).is_ok());
    }
}
