//! The integrator's explicit state: positions, angles and the step counter. The random
//! numbers are counter-based ([`crate::noise`]), so (state, seed) determines the future.

use graph::Periodic;
use rand_chacha::ChaCha8Rng;
use rand_chacha::rand_core::{Rng, SeedableRng};

use crate::error::{Error, Result};

/// Positions r_i ∈ [0, L)² and angles θ_i ∈ [−π, π) of N particles after `step` steps.
#[derive(Debug, Clone, PartialEq)]
pub struct ParticleState {
    /// Completed particle steps.
    pub step: u64,
    /// x_i.
    pub x: Vec<f64>,
    /// y_i.
    pub y: Vec<f64>,
    /// θ_i, orientation e_i = (cos θ_i, sin θ_i).
    pub theta: Vec<f64>,
}

impl ParticleState {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.x.len()
    }

    /// True for an empty state.
    pub fn is_empty(&self) -> bool {
        self.x.is_empty()
    }

    /// Random initial state at step 0: particles on randomly chosen cells of a square grid
    /// of cell side c ≥ d = `min_distance`, each jittered by at most (c − d)/2 per axis, so
    /// no two centres are closer than d (neighbouring cells are ≥ c apart before jitter);
    /// uniformly random angles. The grid has about 1.5 d per cell where the density allows,
    /// so occupied cells are a random subset and the start is not a crystal. Errors when N
    /// particles cannot be placed d apart this way.
    pub fn random(n: usize, space: &Periodic, min_distance: f64, seed: u64) -> Result<Self> {
        let side = space.side();
        let (m, cell) = grid(n, side, min_distance)?;
        let seed_bytes = blake3::derive_key("activeforce particles initial placement v1", &seed.to_le_bytes());
        let mut rng = ChaCha8Rng::from_seed(seed_bytes);
        let uniform = |rng: &mut ChaCha8Rng| (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        // Partial Fisher–Yates: the first n entries are a uniform random subset of cells.
        let mut cells: Vec<u32> = (0..(m * m) as u32).collect();
        for k in 0..n {
            let r = k + (rng.next_u64() % (cells.len() - k) as u64) as usize;
            cells.swap(k, r);
        }
        let jitter = 0.5 * (cell - min_distance);
        let mut state =
            Self { step: 0, x: Vec::with_capacity(n), y: Vec::with_capacity(n), theta: Vec::with_capacity(n) };
        for &c in &cells[..n] {
            let (cx, cy) = ((c as usize % m) as f64, (c as usize / m) as f64);
            let x = (cx + 0.5) * cell + jitter * (2.0 * uniform(&mut rng) - 1.0);
            let y = (cy + 0.5) * cell + jitter * (2.0 * uniform(&mut rng) - 1.0);
            let [x, y] = space.wrap([x, y]);
            state.x.push(x);
            state.y.push(y);
            state.theta.push(std::f64::consts::TAU * uniform(&mut rng) - std::f64::consts::PI);
        }
        Ok(state)
    }
}

/// An angle wrapped into [−π, π).
#[inline]
pub fn wrap_angle(theta: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    if (-PI..PI).contains(&theta) {
        return theta;
    }
    let w = (theta + PI).rem_euclid(TAU) - PI;
    if w >= PI { -PI } else { w }
}

/// The placement grid for `n` particles: `m` cells per side (m² ≥ n, numbered in u32) of
/// side `side / m ≥ min_distance`.
fn grid(n: usize, side: f64, min_distance: f64) -> Result<(usize, f64)> {
    // The largest grid whose cell numbers fit in u32.
    const MAX_CELLS_PER_SIDE: usize = 65_535;
    let by_count = (n as f64).sqrt().ceil().max(1.0) as usize;
    let by_spacing = if min_distance > 0.0 { (side / (1.5 * min_distance)).floor() as usize } else { by_count };
    let m = by_count.max(by_spacing.min(4 * by_count)).clamp(1, MAX_CELLS_PER_SIDE);
    let cell = side / m as f64;
    if cell < min_distance || m * m < n {
        return Err(Error::Placement { count: n, side, min_distance });
    }
    Ok((m, cell))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_grid_of_more_than_u32_cells_is_capped_not_wrapped() {
        // 4·10⁹ particles at density 1 asked for 74,625² cells, which wrapped around u32
        // and panicked with a remainder by zero.
        let (m, cell) = grid(4_000_000_000, 63245.5532, 0.565).unwrap();
        assert_eq!(m, 65_535);
        assert!(m * m >= 4_000_000_000 && cell >= 0.565);
        assert!(grid(u32::MAX as usize, 65_536.0, 0.5).is_err(), "65,535² cells hold fewer than u32::MAX");
    }

    #[test]
    fn placement_respects_the_minimum_distance() {
        let space = Periodic::new(10.0).unwrap();
        let s = ParticleState::random(100, &space, 0.45, 3).unwrap();
        let mut min = f64::INFINITY;
        for i in 0..100 {
            assert!(space.contains([s.x[i], s.y[i]]));
            assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&s.theta[i]));
            for j in 0..i {
                min = min.min(space.distance2([s.x[i], s.y[i]], [s.x[j], s.y[j]]).sqrt());
            }
        }
        assert!(min >= 0.45, "closest pair {min}");
        assert_eq!(s, ParticleState::random(100, &space, 0.45, 3).unwrap());
        assert!(matches!(ParticleState::random(500, &space, 0.5, 3), Err(Error::Placement { .. })));
    }

    #[test]
    fn angles_wrap_into_the_half_open_interval() {
        use std::f64::consts::PI;
        assert_eq!(wrap_angle(PI), -PI);
        assert_eq!(wrap_angle(0.5), 0.5);
        assert!((wrap_angle(3.0 * PI + 0.25) - (-PI + 0.25)).abs() < 1e-12);
        assert!((wrap_angle(-PI - 0.25) - (PI - 0.25)).abs() < 1e-12);
    }
}
