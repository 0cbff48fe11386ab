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
//! ## Validation (tests/validation.rs; numbers from `cargo test -p lbm --test validation -- --nocapture`)
//!
//! Taylor–Green vortex, τ = 0.8, diffusive scaling from N = 32, u0 = 0.04, 128 steps
//! (grid ×2, u0 ÷2, steps ×4), started at the analytic pressure; relative L2 errors of u:
//!
//! | operator | precision | N = 32 | 64 | 128 | observed orders (u; σ) |
//! |---|---|---|---|---|---|
//! | BGK | f64 | 4.883e-3 | 1.196e-3 | 3.065e-4 | 2.03, 1.97; 2.02, 1.97 |
//! | BGK | f32 shifted | 4.883e-3 | 1.197e-3 | 3.065e-4 | 2.03, 1.97; 2.02, 1.97 |
//! | TRT Λ = 3/16 | f64 | 3.692e-3 | 8.910e-4 | 2.326e-4 | 2.05, 1.94; 2.02, 1.96 |
//! | TRT Λ = 3/16 | f32 shifted | 3.692e-3 | 8.911e-4 | 2.328e-4 | 2.05, 1.94; 2.02, 1.96 |
//! | MRT | f64 | 4.096e-3 | 1.009e-3 | 2.559e-4 | 2.02, 1.98; 2.01, 1.99 |
//! | MRT | f32 shifted | 4.096e-3 | 1.009e-3 | 2.575e-4 | 2.02, 1.97; 2.01, 1.98 |
//!
//! (the issue's reference for f64 BGK: 4.9e-3, 1.2e-3, 3.1e-4). In f32 the linear
//! equilibrium terms are computed by division, not by multiplication with the rounded
//! weights 1/9, 1/36 (see [`collision`]): with multiplication the f32 momentum grew by
//! 7e-9 per step and the f32 orders at N = 64 → 128 came out at 2.25–2.31, outside the
//! required 1.8–2.2. Also tested: mass and momentum conserved to 1e-11 (f64) without force,
//! Σρu growing by exactly N²F per step under a body force, zero net momentum under force
//! dipoles, the stress from non-equilibrium moments within 0.5 % of the finite-difference
//! stress, equilibrium moments exact, bit-identical results for 1 and 3 threads and after a
//! checkpoint restore.
//!
//! ## Stability map ([`stability`], `lbm stability --out DIR`)
//!
//! N = 64, 2000 steps, τ − ½ from 1e-5 to 0.5, initial lattice Mach 0.05–0.4, f64; the
//! lowest τ − ½ from which every larger τ survived (release build, 936 runs, 75 s):
//!
//! | flow | BGK | TRT | MRT |
//! |---|---|---|---|
//! | Taylor–Green | 1e-5 at every Mach | 3e-5 (Ma 0.05) … 1e-2 (Ma ≥ 0.2) | 1e-5 (Ma ≤ 0.15) … 2e-2 (Ma 0.4) |
//! | shear layer | 1e-3 (Ma 0.05), 3e-3 (0.1–0.25), 1e-2 (0.3–0.35), 2e-2 (0.4) | 1e-3 … 2e-2 | 1e-5 (Ma ≤ 0.1) … 5e-2 (Ma 0.4) |
//! | grid noise | 3e-3 (Ma 0.05), 1e-2 (0.1–0.3), 2e-2 (0.35–0.4) | 1e-2 … 5e-2 | 1e-5 at every Mach |
//!
//! BGK on grid noise fails below τ − ½ ≈ 0.04–0.09·u_max on this τ grid (the issue
//! measured 0.0375·u_max); TRT is less stable than BGK everywhere; MRT with the non-shear
//! rates at 1 survives grid noise at every τ and Mach swept, but is *less* stable than
//! BGK on the smooth flows at Mach ≥ 0.2. The guard stopped all 302 failing runs; no run
//! kept a non-finite state.
//!
//! ## Performance (bytes-per-node model and measurements)
//!
//! A step reads 9 populations and writes 9 (pull scheme, two lattices): with ordinary
//! stores the write-allocate read of each destination line adds 9 more, so the model is
//! 27 values per node, 108 B in f32 and 216 B in f64 ([`Lattice::BYTES_PER_NODE`]); an
//! in-place scheme (AA pattern) or streaming stores would need 18 values. Bound =
//! copy bandwidth / bytes per node. The kernel is auto-vectorised, with an AVX2 copy
//! selected at run time (same arithmetic, no FMA contraction, so results do not depend on
//! the CPU's vector width).
//!
//! Measured on the shared 2-core development machine while other jobs ran (load average
//! 6–8), one thread, `cargo run --release -p lbm --example cputime`: rates per second of the
//! thread's *CPU time*, bound from a 256 MiB memcpy measured the same way in the same run
//! (20.1 GB/s per CPU second, read + write; 186 MLUPS f32, 93 MLUPS f64):
//!
//! | operator | precision | N | MLUPS (CPU time) | fraction of bound |
//! |---|---|---|---|---|
//! | BGK | f32 | 128² | 169 | 91 % |
//! | BGK | f32 | 512² | 202 | 108 % (in cache) |
//! | BGK | f32 | 2048² | 149 | 80 % |
//! | BGK | f64 | 128² | 93 | 100 % |
//! | BGK | f64 | 512² | 83 | 89 % |
//! | BGK | f64 | 2048² | 70 | 76 % |
//! | TRT | f32 | 512² | 188 | 101 % |
//! | MRT | f32 | 512² | 245 | 132 % |
//!
//! The criterion benchmark (`cargo bench -p lbm --bench mlups`, wall clock, same load)
//! gave, one thread: f32 123 / 134 / 90 MLUPS and f64 47 / 49 / 40 MLUPS at 128² / 512² /
//! 2048², with its memcpy at 13.4 GB/s wall (73 % of that bound for f32 at 2048², 64 % for
//! f64). Two threads were no faster on the loaded machine (its two-thread memcpy was
//! *slower*, 8.6 GB/s), so no two-thread scaling is claimed here; rerun the benchmark on a
//! quiet machine. For comparison, the issue's one-core references: NumPy 13–20 MLUPS f32
//! (1024²), lbmpy 190–240 f32 and ~100 f64 (512²), plain C in-place 285 f32 (2048²).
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
//! serde (snapshots), plotters (the stability chart, with DejaVu Sans Mono embedded from
//! `assets/`, Bitstream Vera licence) and the shared crate. No numerics crate: the kernel
//! is plain loops over struct-of-arrays rows that the compiler vectorises.

#![warn(missing_docs)]

mod chart;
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
