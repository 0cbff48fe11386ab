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
//! * A stability guard: NaN, ρ ≤ 0, ρ = ∞ or lattice Mach |u|√3 above the limit stop the run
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
//! failures, none with a non-finite last state, 60 s at load ≈ 3; rerun after the padded
//! rows, the momentum form and FMA, on the AMD box: the same table and 302 failures, no
//! non-finite last state, 25 s):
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
//!
//! What the kernel does to get there:
//!
//! * Auto-vectorised loops over struct-of-arrays rows, with an AVX2 + FMA copy chosen at
//!   run time. Fused multiply-adds are written out ([`Real::mul_add`]; the baseline copy
//!   calls libm's `fma`), so the values are the same on either path (unit test
//!   `vector_paths_match_the_baseline_bit_for_bit`).
//! * Rows padded so that the nine slot rows a kernel streams through at once start a cache
//!   line apart modulo 4 KiB (`lattice::row_stride`; 2048 → 2064 values in f32, 2056 in
//!   f64). Without it, N a power of two put all nine streams in the same L1 sets (8 ways
//!   for 9 streams): unpadded, f32 at 2048² ran at 223 and 237 MLUPS per CPU second in two
//!   alternating runs, against 292–363 at 2032², 2040², 2056², 2064² and 2080².
//! * Second-order terms written in the momentum, ρ(c·u)² = (c·j)²/ρ, so that the division
//!   by ρ ends each population's dependency chain instead of starting it, and moment sums
//!   as pairwise trees (f32 at 512², in L3: 255 → 354 MLUPS per CPU second, one
//!   alternated pair).
//! * Without a force field, an unforced collision (`collide_unforced`, the same values as
//!   a zero force, tested) instead of force terms the compiler cannot drop (x + 0.0 is not
//!   x for −0.0, 0·x is not 0 for ∞).
//! * The guard's look-ahead bound as three running integer maxima per row over the bit
//!   patterns of |g*| (rest, axis, diagonal weights), scaled once per row; it costs about
//!   a fifth of an f64 step (AVX2 has no 64-bit integer max) and far less than the
//!   read-only check it lets the kernel skip (see [`lattice`]).
//!
//! **Criterion benchmark** (`cargo bench -p lbm --bench mlups -- --warm-up-time 1
//! --measurement-time 3`, then `python3 benches/reference/mlups_table.py
//! $CARGO_TARGET_DIR/criterion`; wall-clock medians, BGK, Taylor–Green start). Two runs
//! back to back on a 2-core AMD EPYC (Zen 3, 32 MiB L3), load average 1.1–1.5; the memcpy
//! of the same run, one thread: 28.7 and 26.8 GB/s (bound 399 / 372 MLUPS f32, 199 / 186
//! f64). MLUPS, run 1 / run 2:
//!
//! | precision | N | threads | in place | two lattices | in place / 18-value bound |
//! |---|---|---|---|---|---|
//! | f32 | 128² | 1 | 290 / 287 | 251 / 255 | 73 % / 77 % |
//! | f32 | 512² | 1 | 396 / 407 | 175 / 174 | 99 % / 110 % (in L3) |
//! | f32 | 2048² | 1 | 341 / 338 | 202 / 203 | **86 % / 91 %** |
//! | f64 | 128² | 1 | 169 / 171 | 166 / 167 | 85 % / 92 % |
//! | f64 | 512² | 1 | 163 / 171 | 86 / 95 | 82 % / 92 % |
//! | f64 | 2048² | 1 | 172 / 170 | 113 / 112 | **86 % / 91 %** |
//! | f32 | 128² | 2 | 292 / 284 | 245 / 260 | (one rayon task) |
//! | f32 | 512² | 2 | 751 / 833 | 308 / 432 | – |
//! | f32 | 2048² | 2 | 585 / 601 | 316 / 330 | – |
//! | f64 | 128² | 2 | 167 / 168 | 161 / 165 | (one rayon task) |
//! | f64 | 512² | 2 | 305 / 343 | 145 / 190 | – |
//! | f64 | 2048² | 2 | 318 / 260 | 187 / 159 | – |
//!
//! On this box the two-thread copy (each thread copying half with glibc's `memcpy`) ran at
//! 25.4–25.8 GB/s, slower than one thread, while the two-thread in-place step at 2048²
//! moved 585 × 72 B = 42 GB/s: the copy is no bound for two threads here, so no fraction
//! is given; the two-thread step is 1.7–1.8× the one-thread step in f32 at 2048².
//! Criterion's memcpy varied between 26.8 and 33.6 GB/s across runs on the same box;
//! against the highest (bound 465 / 232 MLUPS) the one-thread 2048² rates are 73 % (f32)
//! and 74 % (f64), which is why each fraction above uses its own run's copy.
//!
//! **Per CPU second** (`cargo run --release -p lbm --example cputime`: rates per second
//! of the thread's CPU time, so time slicing on a shared machine does not count; memcpy
//! 29.1 GB/s per CPU second at the start, 26.2 at the end; bound from the first), one run,
//! in place / two lattices, MLUPS:
//!
//! | operator | precision | 128² | 512² | 1024² | 2048² | 2048², in place / bound |
//! |---|---|---|---|---|---|---|
//! | BGK | f32 | 265 / 213 | 399 / 183 | 290 / 168 | 323 / 184 | 80 % |
//! | BGK | f64 | 160 / 148 | 157 / 96 | 149 / 96 | 157 / 109 | 78 % |
//! | TRT | f32 | – | 319 / 160 | – | 315 / 186 | 78 % |
//! | TRT | f64 | – | 128 / 92 | – | – | – |
//! | MRT | f32 | – | 310 / 155 | – | 299 / 194 | 74 % |
//! | MRT | f64 | – | 140 / 92 | – | – | – |
//!
//! (TRT and MRT have the momentum form but not the fused multiply-adds.) The same binary's
//! `--quick 512,2048` (BGK in place only), alternated with the previous binaries, gave
//! f32 2048² 318–360 and f64 166–167 (87–97 % of its copy bound); before the four changes
//! above, 196–220 and 89–108.
//!
//! [`Lattice::fields`], which the particle stage calls after every lattice step, reads each
//! row's nine populations from row slices and runs its rows in parallel (criterion group
//! `fields_f64`, 512² f64 in place after an odd step count, wall-clock medians). The
//! version that went node by node through the layout and the current one, alternated three
//! times at load average 1.8: one thread 10.7–11.1 ms against 5.0–7.0, two threads
//! 10.7–11.5 against 4.1–5.1 (1.8× and 2.4×, median against median); a step takes about
//! 1.7 ms on a quiet machine. Its seven output planes are allocated on every call.
//!
//! **References.** A vectorised NumPy solver (`benches/reference/numpy_lbm.py`, the
//! study's approach: whole-array equilibrium, `np.roll` streaming), alternated three times
//! with `cputime --quick 1024` on the same box: NumPy f32 17.0, 16.4, 15.9 and f64 6.7,
//! 6.9, 6.8 MLUPS per CPU second; ours 350, 320, 327 (f32) and 166, 155, 163 (f64): 20×
//! and 24×, median against median. The issue's one-core references on its machine:
//! lbmpy's generated C 190–240 MLUPS f32 and about 100 f64 at 512² (here 396–407 and
//! 163–171), a plain C in-place kernel 285 f32 at 2048² (here 338–341).
//!
//! Earlier measurements (a 2-core Xeon box, memcpy 19.5 GB/s per CPU second, before the
//! padding, the momentum form, FMA and the unforced path): BGK in place f32 190–215 and
//! f64 91–107 MLUPS per CPU second at 128²–2048² (77 % and 72 % of that box's bound at
//! 2048²). Tried and dropped: the inner loops in blocks of 64 nodes with software
//! prefetches 1 KiB ahead in each of the nine streams (f32 at 512² fell from 234–264 to
//! 163–172 MLUPS); a 64-bit max of the bound's bit patterns as two 32-bit maxima (the
//! compiler scalarised the f64 loop: 55 MLUPS).
//!
//! The in-place kernel is the default: faster at every size (f64 at 128², in L2, nearly a
//! tie) and a third of the memory; [`Streaming::TwoLattice`]
//! remains for [`Lattice::stress_neq`] and as the reference of tests/streaming.rs.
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
