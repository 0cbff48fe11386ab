//! # lbm — a D2Q9 lattice-Boltzmann fluid
//!
//! The solvent of activeforce (model.md §3): a two-dimensional, periodic, weakly
//! compressible Newtonian fluid on an N × N D2Q9 lattice, in `f32` or `f64` ([`Real`]).
//!
//! ## Model
//!
//! [`Lattice`] works in lattice units (dx = dt = 1, ρ0 = 1, c_s² = 1/3); [`Fluid`] works
//! in scene units and converts only through [`shared::scene::LatticeUnits`].
//!
//! * Populations f_i on the velocities c_i of [`d2q9`], stored shifted as g_i = f_i − w_i,
//!   so that f32 rounds relative to the perturbation rather than to w_i.
//! * Equilibrium f^eq = w ρ (1 + 3c·u + 9/2 (c·u)² − 3/2 u²).
//! * Collision ([`Operator`]): BGK at ω = 1/τ; TRT with ω⁺ = 1/τ and ω⁻ set by the magic
//!   parameter Λ (3/16 by default); MRT in the Lallemand–Luo basis with the shear moments
//!   at 1/τ and every other non-conserved moment at rate 1.
//! * Guo forcing: ρu = Σ f c + F/2 and the source (1 − ω/2) w [3(c − u)·F + 9(c·u)(c·F)],
//!   split by parity for TRT and taken to moment space for MRT.
//! * Streaming: periodic by index wrapping, fused with the collision in one pass; in place
//!   on one lattice (AA pattern, [`Streaming::InPlace`], the default, 18 values moved per
//!   node update) or pull over two lattices ([`Streaming::TwoLattice`], 27 values), which
//!   gives the same bits. Measured figures: docs/performance.md.
//! * Viscosity ν = (τ − ½)/3. Stress σ = ρν(∇u + ∇uᵀ) and vorticity ω = ∂x u_y − ∂y u_x
//!   by centred differences ([`Lattice::fields`]); as a cross-check, σ from the
//!   non-equilibrium moments, −(1 − ω/2)[Π^neq + ½(Fu + uF)] ([`Lattice::stress_neq`],
//!   two-lattice scheme).
//! * Stability guard: NaN, ρ ≤ 0, ρ = ∞ or a lattice Mach |u|√3 above the limit end the
//!   run with [`Error::Unstable`] naming the step and the node; the lattice keeps the last
//!   good state, decided before an in-place step writes.
//!
//! ## Inputs and outputs
//!
//! In: the scene's `[fluid]` (nodes, viscosity, operator, precision, Mach limit,
//! substeps, initial flow) and, from the particle stage, point forces per step. Out:
//!
//! | [`Fluid`] call (scene units) | gives |
//! |---|---|
//! | `new(&cfg, side, dt)` | a fluid at rest; τ = 3ν·(substeps·dt)/dx² + ½ |
//! | `add_force(x, y, fx, fy)`, `clear_forces` | a point force at the nearest node, for the next step |
//! | `step` | one lattice step; `Err(Error::Unstable)` keeps the last good state |
//! | `sample(x, y)`, `sample_bilinear`, `fields` | [`Sample`] / [`Fields`]: ρ, u_x, u_y, σ_xx, σ_xy, σ_yy, ω |
//! | `momentum`, `mass` | Σρu dx², Σρ dx² |
//! | `fields_table(step)` | the `fields` table: step, ix, iy, rho, ux, uy, sxx, sxy, syy |
//! | `Clone`, `snapshot` / `restore` | bit-exact checkpoint and resume ([`FluidSnapshot`] is serde) |
//!
//! ## Modules
//!
//! | module | contents |
//! |---|---|
//! | [`d2q9`], [`real`] | velocity set, weights, equilibrium; the precision trait |
//! | [`collision`] | BGK, TRT and MRT with Guo forcing on shifted populations |
//! | [`lattice`] | storage, row kernels (AVX2 + FMA copy chosen at run time), streaming, guard, fields, snapshots |
//! | [`fluid`] | [`Fluid`]: the lattice in scene units |
//! | [`flows`] | analytic flows (Taylor–Green, shear wave, Kolmogorov, shear layer, noise) |
//! | [`resolution`] | the coarsest lattice that meets `fluid.target_error` |
//! | [`stability`] | the stability sweep over operator, flow, τ and Mach, and its chart |
//! | [`stage`], [`error`] | the fluid-only stage (scene → `fields`); the error type |
//! | [`cli`] | the `lbm` command's arguments and body (the binary calls it) |
//!
//! ## Invariants (tested)
//!
//! * Without force, mass and momentum are conserved to rounding; under a body force F,
//!   Σρu grows by exactly N²F per step; force dipoles add no net momentum.
//! * In-place and two-lattice streaming, any thread count, the AVX2 and baseline kernels,
//!   and a run resumed from a snapshot all give the same bits.
//! * Taylor–Green errors fall at second order for every operator in f64 and shifted f32
//!   (tests/validation.rs prints them); σ from Π^neq is within 0.5 % of the centred one.
//! * No exported state is non-finite.
//!
//! ## References
//!
//! Krüger et al., *The Lattice Boltzmann Method* (Springer 2017): equilibrium, Guo forcing
//! (§6.3), stress from non-equilibrium moments (§3.5, §6.5), TRT (§10.7). Guo, Zheng &
//! Shi, PRE 65, 046308 (2002). Lallemand & Luo, PRE 61, 6546 (2000) for the MRT basis.
//! Ginzburg, Adv. Water Res. 28, 1171 (2005) and Ginzburg, Verhaeghe & d'Humières,
//! Commun. Comput. Phys. 3, 427 (2008) for TRT and Λ.
//!
//! Dependencies: rayon (rows in parallel), serde (snapshots), plotters (the stability
//! chart, font embedded from `assets/`), thiserror. No numerics crate: the kernel is plain
//! loops over struct-of-arrays rows that the compiler vectorises.

#![warn(missing_docs)]

mod chart;
pub mod cli;
pub mod collision;
pub mod d2q9;
pub mod error;
pub mod flows;
pub mod fluid;
pub mod lattice;
pub mod real;
pub mod resolution;
pub mod stability;
pub mod stage;

pub use collision::Operator;
pub use error::{Error, Instability, Result};
pub use fluid::{Fluid, FluidSnapshot};
pub use lattice::{Fields, Lattice, LatticeConfig, Sample, Snapshot, Streaming};
pub use real::Real;

/// A xorshift64 stream of uniform numbers in [−1, 1), for the unit tests' random states.
#[cfg(test)]
pub(crate) fn uniform_noise(mut seed: u64) -> impl FnMut() -> f64 {
    move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    }
}
