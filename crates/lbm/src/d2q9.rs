//! The D2Q9 velocity set and its second-order equilibrium.
//!
//! Directions are numbered 0 (rest), 1–4 (axes: +x, +y, −x, −y) and 5–8 (diagonals:
//! (+,+), (−,+), (−,−), (+,−)), the usual numbering of Krüger et al., *The Lattice
//! Boltzmann Method* (Springer 2017), §3.4. Weights w = 4/9, 1/9, 1/36; lattice sound
//! speed c_s² = 1/3.
//!
//! The equilibrium is the second-order Hermite truncation
//! f_i^eq = w_i ρ (1 + 3 c_i·u + 9/2 (c_i·u)² − 3/2 u²),
//! whose moments are exactly ρ, ρu and ρ(c_s² δ + uu) (a test below).

/// x components of the nine lattice velocities.
pub const CX: [i32; 9] = [0, 1, 0, -1, 0, 1, -1, -1, 1];
/// y components of the nine lattice velocities.
pub const CY: [i32; 9] = [0, 0, 1, 0, -1, 1, 1, -1, -1];
/// Lattice weights.
pub const W: [f64; 9] =
    [4.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 9.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0, 1.0 / 36.0];
/// Index of the opposite direction, c_opp(i) = −c_i.
pub const OPP: [usize; 9] = [0, 3, 4, 1, 2, 7, 8, 5, 6];
/// Lattice speed of sound squared.
pub const CS2: f64 = 1.0 / 3.0;

/// The second-order equilibrium populations (not shifted) at density `rho`, velocity `(ux, uy)`.
pub fn equilibrium(rho: f64, ux: f64, uy: f64) -> [f64; 9] {
    let u2 = ux * ux + uy * uy;
    std::array::from_fn(|i| {
        let cu = CX[i] as f64 * ux + CY[i] as f64 * uy;
        W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * u2)
    })
}

/// Zeroth, first and second moments of populations `f`: (ρ, ρu_x, ρu_y, Π_xx, Π_xy, Π_yy)
/// with Π = Σ f c c.
pub fn moments(f: &[f64; 9]) -> [f64; 6] {
    let mut m = [0.0; 6];
    for i in 0..9 {
        let (cx, cy) = (CX[i] as f64, CY[i] as f64);
        m[0] += f[i];
        m[1] += f[i] * cx;
        m[2] += f[i] * cy;
        m[3] += f[i] * cx * cx;
        m[4] += f[i] * cx * cy;
        m[5] += f[i] * cy * cy;
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Equilibrium moments are exact to round-off: ρ, ρu and ρ(c_s² δ + uu).
    #[test]
    fn equilibrium_moments_are_exact() {
        for &(rho, ux, uy) in &[(1.0, 0.0, 0.0), (1.1, 0.05, -0.03), (0.93, -0.2, 0.11), (2.0, 0.3, 0.3)] {
            let m = moments(&equilibrium(rho, ux, uy));
            let want = [rho, rho * ux, rho * uy, rho * (CS2 + ux * ux), rho * ux * uy, rho * (CS2 + uy * uy)];
            for k in 0..6 {
                assert!((m[k] - want[k]).abs() < 1e-15, "moment {k}: {} vs {}", m[k], want[k]);
            }
        }
    }

    #[test]
    fn velocity_set_is_symmetric() {
        let wsum: f64 = W.iter().sum();
        assert!((wsum - 1.0).abs() < 1e-15);
        for i in 0..9 {
            assert_eq!(CX[OPP[i]], -CX[i]);
            assert_eq!(CY[OPP[i]], -CY[i]);
        }
    }
}
