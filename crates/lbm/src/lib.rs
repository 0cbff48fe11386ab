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
//! * Streaming by index wrapping (periodic), fused with collision in one pass. Default:
//!   in place on one lattice (AA pattern, [`Streaming::InPlace`]); the two-lattice pull
//!   scheme ([`Streaming::TwoLattice`]) is kept as its bit-identical reference and for
//!   [`Lattice::stress_neq`] (see [`lattice`]).
//! * ν = (τ − ½)/3 in lattice units; the viscous stress σ = ρν(∇u + ∇uᵀ) by centred
//!   differences ([`Lattice::fields`]) and, as a cross-check, from the non-equilibrium
//!   moments ([`Lattice::stress_neq`], two-lattice scheme only); vorticity ω = ∂x u_y − ∂y u_x.
//! * A stability guard: NaN, ρ ≤ 0 or lattice Mach |u|√3 above the limit stop the run
//!   with [`Error::Unstable`] naming the step and the node, keeping the last good state,
//!   so nothing non-finite is ever exported (in place: decided before the step writes,
//!   by a look-ahead bound or an exact read-only check).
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
//! lowest τ − ½ from which every larger τ survived (release build, 936 runs, 75 s; rerun
//! with the in-place kernel, `lbm --out DIR stability`: the same table, the same 302
//! failures, none with a non-finite last state, 60 s at load ≈ 3):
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
//! The in-place kernel (AA pattern) reads 9 populations of a node and writes 9 back to
//! the same cache lines, so no write-allocate traffic: 18 values per node update, 72 B in
//! f32 and 144 B in f64 ([`Lattice::BYTES_PER_NODE`]). The two-lattice pull kernel adds
//! the write-allocate read of each destination line: 27 values
//! ([`Lattice::BYTES_PER_NODE_TWO_LATTICE`]). Bound = copy bandwidth / bytes per node.
//! The kernels are auto-vectorised, with an AVX2 copy selected at run time (same
//! arithmetic, no FMA contraction, so results do not depend on the CPU's vector width).
//! The in-place kernel also returns the guard's look-ahead bound (an integer max over
//! the bit patterns of |g*|/w: 9 absolute values, 9 maxima and 3 products per node); steps it cannot
//! prove safe pay one extra read-only pass (see [`lattice`]).
//!
//! Measured on the shared 2-core development machine (Xeon; lscpu reports a 480 MiB L3,
//! which the in-place f64 lattice at 2048², 302 MB, would fit in and the 256 MiB copy's
//! 512 MiB would not) while other agents compiled and benchmarked (load average 2.9–3.5),
//! one thread, `cargo run --release -p lbm --example cputime`, run three times: medians of the rates
//! per second of the thread's *CPU time* (Taylor–Green, u0 = 0.02, τ = 0.8, two steps per
//! call). Bound from the median of the six 256 MiB memcpy measurements of those runs, taken
//! the same way (19.5 GB/s per CPU second, read + write; single values 17.4–21.1): 270
//! MLUPS f32 and 135 MLUPS f64 for 18 values per node.
//!
//! | operator | precision | N | in place | two lattices | ratio | in place / 18-value bound |
//! |---|---|---|---|---|---|---|
//! | BGK | f32 | 128² | 190 | 157 | 1.21 | 70 % |
//! | BGK | f32 | 512² | 213 | 165 | 1.29 | 79 % |
//! | BGK | f32 | 1024² | 215 | 127 | 1.69 | 80 % |
//! | BGK | f32 | 2048² | 209 | 131 | 1.60 | 77 % |
//! | BGK | f64 | 128² | 99 | 79 | 1.25 | 73 % |
//! | BGK | f64 | 512² | 107 | 61 | 1.75 | 79 % |
//! | BGK | f64 | 1024² | 91 | 59 | 1.54 | 67 % |
//! | BGK | f64 | 2048² | 97 | 68 | 1.43 | 72 % |
//! | TRT | f32 | 512² | 220 | 158 | 1.39 | 81 % |
//! | TRT | f32 | 2048² | 234 | 128 | 1.83 | 87 % |
//! | TRT | f64 | 512² | 95 | 79 | 1.20 | 70 % |
//! | MRT | f32 | 512² | 255 | 201 | 1.27 | 94 % |
//! | MRT | f32 | 2048² | 197 | 138 | 1.43 | 73 % |
//! | MRT | f64 | 512² | 105 | 85 | 1.24 | 78 % |
//!
//! The three runs spread by up to ±10 % (two-lattice TRT and MRT f64 at 512² by ±20 %):
//! the other agents' jobs share the caches and the memory bus, which CPU time does not
//! factor out, so read a difference of a few per cent as noise. The in-place kernel was
//! faster in every row of those three runs. A fourth run of the same binary when the load
//! had dropped to 1.1–1.4 (memcpy 19.5 and 19.9 GB/s, bound 270 / 135 MLUPS) gave, in
//! place against two lattices: BGK f32 189/172, 223/186, 250/154, 212/132 at 128², 512²,
//! 1024², 2048² (2048²: 79 % of the bound); BGK f64 109/93, 110/85, 98/65, 103/69
//! (2048²: 76 %); TRT f32 2048² 251/144 (93 %); MRT f32 2048² 274/153 (101 %: the
//! in-place f32 lattice at 2048², 151 MB, fits in the reported L3, so the copy of
//! 512 MiB is not a strict bound for it); and one tie, MRT f64 512² 121/122. The same
//! run timed [`Lattice::fields`] at 512² f64: 3.7 ms after an even
//! and 4.0 ms after an odd number of in-place steps (swapped layout), 3.6 / 3.8 ms with
//! two lattices, i.e. more than one step (about 2.4 ms). Against the issue's one-core
//! references: lbmpy 190–240 MLUPS f32 and ~100 f64 at 512² (here 213 and 107), NumPy 13–20 f32 at 1024²
//! (here 215, 11–17×), a plain C in-place kernel 285 f32 at 2048² (here 209). Short of
//! the target of 80 % of the bound at 2048²: f32 77 %, f64 72 %.
//!
//! **Second machine, unforced path.** On a 2-core AMD EPYC (Zen 3, 32 MiB L3; the box
//! of a later session) the copy runs at 25–29 GB/s per CPU second, so the 18-value bound
//! is 350–400 MLUPS f32 and 175–200 f64, and the kernel is compute-bound: at 128² (in L2)
//! it ran no faster than at 2048². Without a force field the kernel now calls an unforced
//! collision ([`collision`]'s `collide_unforced`, same values as a zero force, tested)
//! instead of computing force terms that the compiler cannot remove (x + 0.0 is not x for
//! −0.0, 0·x is not 0 for ∞), and the guard's bound keeps three running maxima per row
//! instead of scaling each node's. Old and new `cputime` binaries run alternately twice,
//! quiet machine (load average 1.0–1.5), in place, MLUPS per CPU second (new / old):
//!
//! | operator | precision | 128² | 512² | 1024² | 2048² | 2048², fraction of the bound |
//! |---|---|---|---|---|---|---|
//! | BGK | f32 | 182, 188 / 140, 141 | 247, 264 / 199, 196 | 203, 207 / 169, 171 | 221, 221 / 175, 166 | 57–63 % / 42–46 % |
//! | BGK | f64 | 111, 114 / 86, 86 | 99, 105 / 83, 83 | 101, 99 / 82, 82 | 110, 109 / 85, 79 | 57–62 % / 40–45 % |
//! | TRT | f32 | – | 262, 247 / 204, 149 | – | 218, 203 / 183, 177 | 56–57 % / 44–49 % |
//! | MRT | f32 | – | 270, 264 / 253, 243 | – | 237, 226 / 216, 214 | 61–64 % / 53–57 % |
//!
//! BGK is 1.2–1.4× faster at every size; at 2048² it reaches 57–63 % of this machine's
//! bound in f32 and f64 on one thread, short of the 80 % target.
//!
//! The criterion benchmark on the same box, quiet (load average 1.3–1.7), then
//! `mlups_table.py` (wall-clock medians; memcpy 33.5 GB/s with one thread and 33.3 GB/s
//! with two: a second core adds no copy bandwidth here):
//!
//! | precision | N | threads | in place | two lattices | ratio | in place / 18-value bound |
//! |---|---|---|---|---|---|---|
//! | f32 | 128² | 1 / 2 | 198 / 197 | 193 / 194 | 1.02 / 1.02 | 42 % / 42 % |
//! | f32 | 512² | 1 / 2 | 268 / 522 | 165 / 409 | 1.63 / 1.28 | 58 % / 113 % (in L3) |
//! | f32 | 2048² | 1 / 2 | 218 / 427 | 105 / 207 | 2.07 / 2.06 | 47 % / **92 %** |
//! | f64 | 128² | 1 / 2 | 122 / 121 | 121 / 121 | 1.01 / 1.00 | 52 % / 52 % |
//! | f64 | 512² | 1 / 2 | 104 / 200 | 74 / 135 | 1.41 / 1.48 | 45 % / 86 % |
//! | f64 | 2048² | 1 / 2 | 108 / 202 | 57 / 112 | 1.90 / 1.80 | 47 % / **87 %** |
//!
//! (128² is one rayon task, so two threads do not help there.) Two threads reach 92 % (f32)
//! and 87 % (f64) of the copy bound at 2048²; one Zen 3 core cannot keep the memory bus
//! busy with this kernel's arithmetic. Against a vectorised NumPy solver on the same box
//! (`benches/reference/numpy_lbm.py`, the study's approach: whole-array equilibrium,
//! `np.roll` streaming, f32), alternating three times at 1024²: NumPy 16.3, 18.9, 19.8
//! MLUPS per CPU second, `cputime --quick 1024` 218, 215, 206 (11.4×, median against
//! median); at 2048² NumPy 12.8 against 206–221. Tried and dropped: the inner loops in
//! blocks of 64 nodes with software prefetches 1 KiB ahead in each of the nine streams
//! (f32 at 512² fell from 234–264 to 163–172 MLUPS).
//!
//! The criterion benchmark (`cargo bench -p lbm --bench mlups -- --warm-up-time 1
//! --measurement-time 3`, then `python3 benches/reference/mlups_table.py
//! $CARGO_TARGET_DIR/criterion`) measures *wall-clock* medians, one run at load average
//! 3.5–4.4, so it is the less reliable of the two: memcpy 18.4 GB/s with one thread,
//! 12.4 GB/s with two (slower: the other jobs compete for the bus).
//!
//! | precision | N | threads | in place | two lattices | ratio |
//! |---|---|---|---|---|---|
//! | f32 | 128² | 1 / 2 | 189 / 184 | 134 / 128 | 1.41 / 1.44 |
//! | f32 | 512² | 1 / 2 | 181 / 127 | 122 / 97 | 1.49 / 1.31 |
//! | f32 | 2048² | 1 / 2 | 125 / 125 | 81 / 81 | 1.53 / 1.53 |
//! | f64 | 128² | 1 / 2 | 56 / 74 | 62 / 61 | 0.90 / 1.21 |
//! | f64 | 512² | 1 / 2 | 77 / 74 | 57 / 53 | 1.36 / 1.39 |
//! | f64 | 2048² | 1 / 2 | 65 / 59 | 47 / 42 | 1.38 / 1.41 |
//!
//! The one row where the in-place kernel's median is slower (f64, 128², one thread) has
//! criterion's slope estimate the other way round (489 µs against 536 µs per two steps;
//! the in-place median's 95 % interval is 460–636 µs) and is within this run's noise; the
//! CPU-time runs above had the in-place kernel ahead at 128² f64 in all three (97–104
//! against 76–79). Two threads were no faster than one on the
//! loaded machine, so no two-thread scaling is claimed; rerun both tools on a quiet
//! machine. The in-place kernel is the default because it was faster everywhere else and
//! uses a third of the memory; [`Streaming::TwoLattice`] remains for
//! [`Lattice::stress_neq`] and as the reference of tests/streaming.rs.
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
