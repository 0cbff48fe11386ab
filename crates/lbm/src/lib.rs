//! # lbm — a D2Q9 lattice-Boltzmann fluid
//!
//! The solvent of activeforce (DESIGN §3): a two-dimensional, periodic, weakly
//! compressible Newtonian fluid on an N × N D2Q9 lattice.
//!
//! ## What it computes
//!
//! * Populations f_i on nodes x with velocities c_i (`d2q9`), stored *shifted* as
//!   g_i = f_i − w_i in `f32` or `f64` (generic over [`Real`]).
//! * Collision ([`Operator`]): BGK toward the second-order equilibrium
//!   f^eq = w ρ (1 + 3c·u + 9/2 (c·u)² − 3/2 u²); TRT with magic parameter Λ (3/16 by
//!   default); MRT (Lallemand–Luo basis) with the shear moments at 1/τ and every other
//!   non-conserved moment at rate 1, the operator that stays stable closest to τ = ½.
//! * Guo forcing: ρu = Σ f c + F/2 and source (1 − ω/2) w [3(c − u)·F + 9(c·u)(c·F)].
//! * Streaming by index wrapping (periodic), fused with collision in one pass (pull
//!   scheme, two lattices plus a third for the rollback of the guard, see [`lattice`]).
//! * ν = (τ − ½)/3 in lattice units; the viscous stress σ = ρν(∇u + ∇uᵀ) by centred
//!   differences ([`Lattice::fields`]) and, as a cross-check, from the non-equilibrium
//!   moments ([`Lattice::stress_neq`]); vorticity ω = ∂x u_y − ∂y u_x.
//! * A stability guard: NaN, ρ ≤ 0 or lattice Mach |u|√3 above the limit stop the run
//!   with [`Error::Unstable`] naming the step and the node, after rolling back to the last
//!   good state, so nothing non-finite is ever exported.
//!
//! Units: [`Lattice`] works in lattice units (dx = dt = 1, ρ0 = 1). [`Fluid`] works in
//! scene units and converts only through [`shared::scene::LatticeUnits`].
//!
//! ## Coupling API for the particle stage ([`Fluid`])
//!
//! | call | meaning (scene units) |
//! |---|---|
//! | [`Fluid::new`]`(&cfg, side, dt)` | fluid at rest; τ = 3ν·(substeps·dt)/dx² + ½ |
//! | [`Fluid::add_force`]`(x, y, fx, fy)` | point force at the nearest node, accumulated for the next step |
//! | [`Fluid::clear_forces`] | drop the pending forces |
//! | [`Fluid::step`] | one lattice step with the pending forces, then clears them; `Err(Error::Unstable)` keeps the last good state |
//! | [`Fluid::sample`]`(x, y)` / [`Fluid::sample_bilinear`] | [`Sample`]: ρ, u, σ (xx, xy, yy), ω at the nearest node / interpolated |
//! | [`Fluid::fields`] | all nodes at once ([`Fields`]), for many samples per step |
//! | [`Fluid::momentum`], [`Fluid::mass`] | totals Σρu dx², Σρ dx² |
//! | [`Fluid::fields_table`]`(step)` | the lattice as a `shared::tables::FieldsTable` |
//! | `Clone`, [`Fluid::snapshot`] / [`Fluid::restore`] | bit-exact checkpoint and resume ([`FluidSnapshot`] is serde) |
//!
//! ```
//! use shared::scene::FluidConfig;
//! let cfg = FluidConfig { nodes: 16, ..FluidConfig::default() };
//! let mut fluid = lbm::Fluid::new(&cfg, 4.0, 1e-3).unwrap();
//! // A force dipole: zero net force, so the total momentum stays zero.
//! fluid.add_force(2.0, 2.25, 0.5, 0.0).unwrap();
//! fluid.add_force(2.0, 1.75, -0.5, 0.0).unwrap();
//! let checkpoint = fluid.clone();
//! fluid.step().unwrap();
//! let s = fluid.sample(2.0, 2.0).unwrap();
//! assert!(s.sxy.is_finite() && s.ux.is_finite());
//! assert!(fluid.momentum()[0].abs() < 1e-12);
//! let mut resumed = checkpoint;
//! resumed.step().unwrap();
//! assert_eq!(resumed.sample(2.0, 2.0).unwrap(), s);
//! let table = fluid.fields_table(1);
//! assert_eq!(table.rho.len(), 16 * 16);
//! ```
//!
//! ## References
//!
//! Krüger et al., *The Lattice Boltzmann Method* (Springer 2017): equilibrium, Guo forcing
//! (§6.3), stress from non-equilibrium moments (§3.5, §6.5), TRT (§10.7). Guo, Zheng &
//! Shi, PRE 65, 046308 (2002). Lallemand & Luo, PRE 61, 6546 (2000). Ginzburg, Adv. Water
//! Res. 28, 1171 (2005) for the TRT magic parameter.
//!
//! ## Dependencies
//!
//! rayon (rows in parallel, deterministic because rows are independent), thiserror,
//! serde (snapshots) and the shared crate. No numerics crate: the kernel is plain loops
//! over struct-of-arrays rows that the compiler vectorises.

#![warn(missing_docs)]

mod chart;
pub mod collision;
pub mod d2q9;
pub mod error;
pub mod flows;
pub mod fluid;
pub mod lattice;
pub mod real;
pub mod stability;
pub mod stage;

pub use collision::Operator;
pub use error::{Error, Instability, Result};
pub use fluid::{Fluid, FluidSnapshot};
pub use lattice::{Fields, Lattice, LatticeConfig, Sample, Snapshot};
pub use real::Real;
