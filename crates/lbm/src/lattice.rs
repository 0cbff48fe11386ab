//! The lattice in lattice units: storage, the fused collide-and-stream kernels, the
//! stability guard, and macroscopic fields.
//!
//! # Layout and what is stored
//!
//! Populations are stored shifted (g_i = f_i − w_i, see [`crate::collision`]) as
//! struct-of-arrays *per row*: row y holds nine runs of N values, one per direction,
//! index `(y·9 + i)·S + x`, with a row stride S ≥ N padded so that the nine runs do not
//! share L1 sets (`row_stride`: S = N unless some k·N·bytes, k = 1…8, lies within a
//! cache line of a multiple of 4 KiB; snapshots use S = N). Every step computes, for every node x,
//! f*(n+1)(x) = collide(f*_i(n)(x − c_i)): the nine post-collision populations of the
//! upstream nodes (periodic by index wrapping) are gathered, collided and stored.
//!
//! What a lattice holds after step n is the *post-collision* state f*(n). Collision
//! conserves ρ and adds F to Σ f c, so the moments of time n are read off the stored
//! populations at each node: ρ = Σ f*, and ρu = Σ f* c − F(n)/2 with F(n) the force
//! applied in step n (Guo's half-force, the other sign). Initial equilibria are fixed
//! points of every operator, so [`Lattice::set_equilibrium`] stores f*(0) = f^eq directly.
//!
//! # Two streaming schemes ([`Streaming`]), one arithmetic
//!
//! * **In place, AA pattern (default).** One lattice. The state alternates between two
//!   layouts. *Canonical*: slot (x, i) holds f*_i(x). *Swapped*: slot (x, i) holds
//!   f*_ī(x + c_i), the population that has already streamed into x along ī = −i. From
//!   a canonical state the step reads slot (x − c_i, i) (the pull gather) and writes
//!   f*_i(x) to slot (x + c_i, ī), which is the same slot as (x − c_ī, ī): each node
//!   reads and writes the same nine slots and no other node touches them, so the step is
//!   in place and needs no write-allocate traffic; the result is swapped. From a swapped
//!   state each node reads its own slots (slot ī gives f_i(x)) and writes f*_i(x) back to
//!   its own slot i: the result is canonical again. Both are 18 values of memory traffic
//!   per node update. Rows are split between rayon tasks; a canonical step hands each
//!   task the nine row slices its row's nodes own (rows y − 1, y, y + 1).
//! * **Two lattices, pull scheme.** Gather from the source lattice, write the destination
//!   (27 values per node with write-allocate). Kept as the reference of the in-place
//!   kernel and because it keeps the pre-collision populations of time n, which
//!   [`Lattice::stress_neq`] needs (it returns `None` in place).
//!
//! Both schemes gather the same values in the same order and run the same collision, so
//! populations, fields and guard verdicts are bit-identical (tests/streaming.rs), for any
//! thread count. Every accessor (node populations, fields, sampling, totals, snapshots,
//! [`Lattice::poke`]) reads through the layout, so a state after an odd number of
//! in-place steps is the same physical state as after an even number; snapshots are
//! always written canonical, and a restore leaves the lattice canonical.
//!
//! # Stability guard
//!
//! Every step checks every node's pre-collision moments of time n+1: ρ > 0 and
//! |u|² ≤ Ma_max²/3 (both false for NaN), computed in the kernel's precision exactly as
//! the collision computes them. If a node fails, the lattice keeps state n (whose moments
//! passed the same check one step earlier), and [`Error::Unstable`] names step n+1 and
//! the first failing node in row-major order. The first step after an initialisation or
//! a restore also checks the initial state itself (in f64).
//!
//! * Two lattices: the check runs inside the kernel; on failure the freshly written
//!   lattice is discarded. Three buffers rotate (state n − 1, state n, the one being
//!   written) so that the pre-collision populations of time n stay available for
//!   [`Lattice::stress_neq`]; the rotation costs no copying and no extra traffic.
//! * In place: the kernel overwrites state n, so the verdict must be known before it
//!   runs. Each in-place step also returns B = max |g*_i|/w_i of the state it wrote
//!   (NaN-propagating). Since every population the next step reads is one of those,
//!   B and a bound on the pending forces bound ρ from below and |u| from above at every
//!   node (`Lattice::bound_proves_pass`); when that proves the check passes, the step
//!   runs directly. Otherwise (a fast flow, a fresh or restored state, after
//!   [`Lattice::poke`]) an exact read-only pass runs the guard's test first (9 more
//!   values read per node), and the kernel runs only if every node passes. With the
//!   default Mach limit 0.3 and no force, the bound suffices while B < 0.26, that is for
//!   lattice speeds up to about 0.06 (B ≈ 3√2 |u| from the diagonal populations); the
//!   benchmarks' Taylor–Green vortex at u0 = 0.02 always takes the bound.

use rayon::prelude::*;

use crate::collision::{Bgk, Collide, Mrt, Operator, Trt, macroscopic};
use crate::d2q9::{CX, CY, OPP, W, equilibrium};
use crate::error::{Error, Instability, Result};
use crate::real::Real;

/// Parameters of a lattice, in lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LatticeConfig {
    /// Nodes per side N (the box is N × N, periodic). At least 4.
    pub n: usize,
    /// Relaxation time τ > ½; ν = (τ − ½)/3.
    pub tau: f64,
    /// Collision operator.
    pub operator: Operator,
    /// Largest lattice Mach |u|·√3 the guard accepts, in (0, 1).
    pub max_mach: f64,
    /// Streaming scheme: in place (AA pattern, the default) or two lattices.
    pub streaming: Streaming,
}

/// How a step streams (see the module docs). Both give bit-identical populations, forces
/// and guard verdicts; they differ in memory traffic and in what they keep.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Streaming {
    /// One lattice, AA pattern: 18 values of memory traffic per node update. The
    /// pre-collision populations of the current time are not kept, so
    /// [`Lattice::stress_neq`] returns `None`.
    #[default]
    InPlace,
    /// Pull scheme over two lattices (plus a third for the rollback): 27 values per node
    /// update with write-allocate. Kept as the reference of the in-place kernel and for
    /// [`Lattice::stress_neq`].
    TwoLattice,
}

impl LatticeConfig {
    /// A BGK lattice of `n` nodes at relaxation time `tau`, Mach limit 0.3.
    pub fn new(n: usize, tau: f64) -> Self {
        Self { n, tau, operator: Operator::Bgk, max_mach: 0.3, streaming: Streaming::InPlace }
    }

    /// The same lattice with another streaming scheme.
    pub fn with_streaming(mut self, streaming: Streaming) -> Self {
        self.streaming = streaming;
        self
    }

    /// The same lattice with another operator.
    pub fn with_operator(mut self, operator: Operator) -> Self {
        self.operator = operator;
        self
    }

    /// Kinematic viscosity ν = (τ − ½)/3.
    pub fn viscosity(&self) -> f64 {
        (self.tau - 0.5) / 3.0
    }

    /// Checks ranges: N in 4..=65536, τ > ½ finite, Mach limit in (0, 1), Λ > 0.
    pub fn validate(&self) -> Result<()> {
        if !(4..=1 << 16).contains(&self.n) {
            return Err(Error::invalid("fluid.nodes", self.n, "must be in 4..=65536"));
        }
        if !(self.tau.is_finite() && self.tau > 0.5) {
            return Err(Error::invalid("tau", self.tau, "must be finite and > 1/2 (zero or negative viscosity)"));
        }
        if !(self.max_mach.is_finite() && self.max_mach > 0.0 && self.max_mach < 1.0) {
            return Err(Error::invalid("fluid.max_mach", self.max_mach, "must be in (0, 1)"));
        }
        if let Operator::Trt { magic } = self.operator
            && !(magic.is_finite() && magic > 0.0)
        {
            return Err(Error::invalid("fluid.magic", magic, "must be finite and > 0"));
        }
        Ok(())
    }
}

#[derive(Debug, Clone, Copy)]
enum Kernel<T> {
    Bgk(Bgk<T>),
    Trt(Trt<T>),
    Mrt(Mrt<T>),
}

/// Macroscopic fields on every node, index `iy·N + ix`, in the units of whoever made
/// them (lattice units from [`Lattice::fields`], scene units from
/// [`crate::Fluid::fields`]).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Fields {
    /// Nodes per side.
    pub n: usize,
    /// Density ρ.
    pub rho: Vec<f64>,
    /// Velocity x (including the Guo half-force).
    pub ux: Vec<f64>,
    /// Velocity y.
    pub uy: Vec<f64>,
    /// Viscous stress σ_xx = 2ρν ∂_x u_x (centred differences).
    pub sxx: Vec<f64>,
    /// Viscous stress σ_xy = ρν (∂_x u_y + ∂_y u_x).
    pub sxy: Vec<f64>,
    /// Viscous stress σ_yy = 2ρν ∂_y u_y.
    pub syy: Vec<f64>,
    /// Vorticity ω = ∂_x u_y − ∂_y u_x.
    pub vorticity: Vec<f64>,
}

/// The fields at one point.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Sample {
    /// Density.
    pub rho: f64,
    /// Velocity x.
    pub ux: f64,
    /// Velocity y.
    pub uy: f64,
    /// Stress σ_xx.
    pub sxx: f64,
    /// Stress σ_xy.
    pub sxy: f64,
    /// Stress σ_yy.
    pub syy: f64,
    /// Vorticity.
    pub vorticity: f64,
}

impl Sample {
    fn scaled_sum(samples: &[(f64, Sample)]) -> Sample {
        let mut s = Sample::default();
        for (w, p) in samples {
            s.rho += w * p.rho;
            s.ux += w * p.ux;
            s.uy += w * p.uy;
            s.sxx += w * p.sxx;
            s.sxy += w * p.sxy;
            s.syy += w * p.syy;
            s.vorticity += w * p.vorticity;
        }
        s
    }
}

impl Fields {
    /// The fields at node (ix, iy).
    pub fn at(&self, ix: usize, iy: usize) -> Sample {
        let k = iy * self.n + ix;
        Sample {
            rho: self.rho[k],
            ux: self.ux[k],
            uy: self.uy[k],
            sxx: self.sxx[k],
            sxy: self.sxy[k],
            syy: self.syy[k],
            vorticity: self.vorticity[k],
        }
    }

    /// Bilinear interpolation at lattice coordinates (node ix sits at x = ix), periodic.
    pub fn bilinear(&self, x: f64, y: f64) -> Sample {
        bilinear(self.n, x, y, |ix, iy| self.at(ix, iy))
    }
}

/// Bilinear interpolation of `at` at lattice coordinates (x, y), periodic in N.
pub(crate) fn bilinear(n: usize, x: f64, y: f64, at: impl Fn(usize, usize) -> Sample) -> Sample {
    let nf = n as f64;
    let (x, y) = (x.rem_euclid(nf), y.rem_euclid(nf));
    let (x0, y0) = (x.floor(), y.floor());
    let (tx, ty) = (x - x0, y - y0);
    let (ix, iy) = ((x0 as usize) % n, (y0 as usize) % n);
    let (jx, jy) = ((ix + 1) % n, (iy + 1) % n);
    Sample::scaled_sum(&[
        ((1.0 - tx) * (1.0 - ty), at(ix, iy)),
        (tx * (1.0 - ty), at(jx, iy)),
        ((1.0 - tx) * ty, at(ix, jy)),
        (tx * ty, at(jx, jy)),
    ])
}

/// A copy of the current state of a lattice, for checkpoints: restoring it and stepping
/// reproduces the original run bit for bit.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot<T> {
    /// Nodes per side.
    pub n: usize,
    /// Completed steps.
    pub step: u64,
    /// Shifted populations g = f − w in the canonical layout without padding, index
    /// (iy·9 + i)·N + ix: slot (x, i) holds the post-collision f*_i(x) − w_i.
    pub populations: Vec<T>,
    /// Pending point forces x (lattice units), index iy·N + ix.
    pub force_x: Vec<T>,
    /// Pending point forces y.
    pub force_y: Vec<T>,
    /// Point forces applied in the last step x (they enter the velocity of this state).
    pub applied_x: Vec<T>,
    /// Point forces applied in the last step y.
    pub applied_y: Vec<T>,
    /// Uniform body force (lattice units).
    pub body_force: [f64; 2],
}

/// A D2Q9 lattice of populations in precision `T`, periodic, in lattice units.
///
/// ```
/// use lbm::{Lattice, LatticeConfig};
/// let mut lat = Lattice::<f64>::new(LatticeConfig::new(16, 0.8)).unwrap();
/// lat.set_equilibrium(|ix, _| (1.0, 0.01 * (ix as f64 * std::f64::consts::TAU / 16.0).sin(), 0.0));
/// lat.run(10).unwrap();
/// assert_eq!(lat.step(), 10);
/// ```
#[derive(Debug, Clone)]
pub struct Lattice<T: Real> {
    cfg: LatticeConfig,
    /// Values from one slot row to the next in the buffers ([`row_stride`]): slot row
    /// (y, i) is `buf[(y·9 + i)·stride..][..n]`, and the padding is never read.
    stride: usize,
    kernel: Kernel<T>,
    bufs: [Vec<T>; 3],
    cur: usize,
    prev: Option<usize>,
    step: u64,
    body: [f64; 2],
    force_x: Vec<T>,
    force_y: Vec<T>,
    forced: bool,
    applied_x: Vec<T>,
    applied_y: Vec<T>,
    applied: bool,
    /// The state has not been checked yet (after construction, an initialisation or a restore).
    fresh: bool,
    /// In-place scheme: the state is stored swapped (see the module docs), not canonical.
    swapped: bool,
    /// In-place scheme: max_i,x |g*_i(x)|/w_i of the current state, if known and finite.
    bound: Option<f64>,
    /// Upper bounds of |F_x|, |F_y| over the pending point forces.
    force_max: [f64; 2],
}

/// A force per node for the kernel.
trait ForceField<T>: Sync {
    /// True when the force is zero everywhere: the kernel then calls
    /// [`Collide::collide_unforced`], which has no force terms to compute.
    const NONE: bool = false;
    fn at(&self, y: usize, x: usize) -> (T, T);
}

/// The collision of the node at (x, y) under `force`.
#[inline(always)]
fn collide_at<T: Real, C: Collide<T>, F: ForceField<T>>(
    op: &C,
    force: &F,
    g: &mut [T; 9],
    y: usize,
    x: usize,
) -> (T, T) {
    if F::NONE {
        op.collide_unforced(g)
    } else {
        let (fx, fy) = force.at(y, x);
        op.collide(g, fx, fy)
    }
}

/// No force at all: the kernel takes the collision's unforced path.
struct NoForce;

impl<T: Real> ForceField<T> for NoForce {
    const NONE: bool = true;
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (T::ZERO, T::ZERO)
    }
}

struct Uniform<T>(T, T);

impl<T: Real> ForceField<T> for Uniform<T> {
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (self.0, self.1)
    }
}

struct Planes<'a, T> {
    fx: &'a [T],
    fy: &'a [T],
    n: usize,
    bx: T,
    by: T,
}

impl<T: Real> ForceField<T> for Planes<'_, T> {
    #[inline(always)]
    fn at(&self, y: usize, x: usize) -> (T, T) {
        let k = y * self.n + x;
        (self.fx[k] + self.bx, self.fy[k] + self.by)
    }
}

/// The buffers' row stride for N nodes of `bytes` each: the smallest S ≥ N for which the
/// nine slot rows of a lattice row, S values apart, start at least one cache line
/// (64 bytes) apart modulo 4 KiB. With S = N a power of two, the nine streams a kernel reads
/// and writes at once all map to the same L1 sets (8 ways for 9 streams): unpadded, the
/// in-place f32 step ran at 223 and 237 MLUPS per CPU second at 2048² against 292–363 at
/// 2032², 2040², 2056², 2064², 2080² (`cputime --quick`, a Zen 3 core, two runs; see the
/// crate docs). The padding is under 1 % of the memory at N ≥ 1024.
pub(crate) fn row_stride(n: usize, bytes: usize) -> usize {
    let apart = |s: usize| {
        (1..9).all(|k| {
            let r = (k * s * bytes) % 4096;
            r.min(4096 - r) >= 64
        })
    };
    (n..).find(|&s| apart(s)).expect("S·bytes ≡ 448 mod 4096 passes, and some S < N + 1024 has it")
}

/// The guard's verdict on one node's pre-collision moments: 0 < ρ < ∞ and |u|² within
/// the Mach limit (NaN fails every comparison). ρ = +∞ needs its own test: a +∞ rest
/// population with finite others gives ρ = +∞ > 0 and u = j/ρ = 0, and the step after
/// would be NaN.
#[inline(always)]
fn passes<T: Real>(rho: T, u2: T, lim: T) -> bool {
    // In f32, f64::MAX rounds to +∞, so this is ρ < +∞ in either precision.
    (rho > T::ZERO) & (rho < T::from_f64(f64::MAX)) & (u2 <= lim)
}

/// Whether this CPU runs the `*_avx2` copies of the row kernels (compiled with AVX2 and
/// FMA): the one place that decides, so every kernel takes the same path.
#[cfg(target_arch = "x86_64")]
fn vector_path() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

#[inline(always)]
fn wrap(i: usize, c: i32, n: usize) -> usize {
    // Upstream index i − c, periodic; c ∈ {−1, 0, 1}.
    (i + n).wrapping_sub(c as isize as usize) % n
}

/// One destination row: gather, collide, write. Returns false if any source node fails the guard.
#[inline(always)]
fn row_kernel<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    stride: usize,
    y: usize,
    op: &C,
    force: &F,
    lim: T,
) -> bool {
    let srows: [&[T]; 9] = std::array::from_fn(|q| {
        let ys = wrap(y, CY[q], n);
        &src[(ys * 9 + q) * stride..][..n]
    });
    let mut rows = dst.chunks_exact_mut(stride);
    let mut drows: [&mut [T]; 9] = std::array::from_fn(|_| rows.next().map(|r| &mut r[..n]).unwrap_or_default());
    let mut ok = true;
    for x in [0, n - 1] {
        let mut g: [T; 9] = std::array::from_fn(|q| srows[q][wrap(x, CX[q], n)]);
        let (rho, u2) = collide_at(op, force, &mut g, y, x);
        ok &= passes(rho, u2, lim);
        for q in 0..9 {
            drows[q][x] = g[q];
        }
    }
    let m = n - 2;
    let s: [&[T]; 9] = std::array::from_fn(|q| {
        let start = (1 - CX[q]) as usize;
        &srows[q][start..start + m]
    });
    let d: [&mut [T]; 9] = drows.each_mut().map(|r| &mut r[1..n - 1]);
    let [d0, d1, d2, d3, d4, d5, d6, d7, d8] = d;
    for i in 0..m {
        let mut g: [T; 9] = [s[0][i], s[1][i], s[2][i], s[3][i], s[4][i], s[5][i], s[6][i], s[7][i], s[8][i]];
        let (rho, u2) = collide_at(op, force, &mut g, y, i + 1);
        ok &= passes(rho, u2, lim);
        d0[i] = g[0];
        d1[i] = g[1];
        d2[i] = g[2];
        d3[i] = g[3];
        d4[i] = g[4];
        d5[i] = g[5];
        d6[i] = g[6];
        d7[i] = g[7];
        d8[i] = g[8];
    }
    ok
}

fn run_rows<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    stride: usize,
    op: &C,
    force: &F,
    lim: T,
) -> Vec<bool> {
    // About 16k nodes per rayon task: small lattices run on one thread without overhead.
    let min_rows = (16_384 / n).max(1);
    #[cfg(target_arch = "x86_64")]
    if vector_path() {
        return dst
            .par_chunks_mut(9 * stride)
            .enumerate()
            .with_min_len(min_rows)
            // SAFETY: the CPU supports AVX2 and FMA, checked just above.
            .map(|(y, row)| unsafe { row_kernel_avx2(src, row, n, stride, y, op, force, lim) })
            .collect();
    }
    dst.par_chunks_mut(9 * stride)
        .enumerate()
        .with_min_len(min_rows)
        .map(|(y, row)| row_kernel(src, row, n, stride, y, op, force, lim))
        .collect()
}

/// [`row_kernel`] compiled for AVX2 and FMA (8 f32 / 4 f64 lanes instead of SSE2's 4 / 2,
/// and [`Real::mul_add`] as one instruction instead of a call to libm's `fma`). The
/// collisions fuse only where they call `mul_add` (Rust never contracts a·b + c by
/// itself), so the results are bit-identical to the baseline path.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn row_kernel_avx2<T: Real, C: Collide<T>, F: ForceField<T>>(
    src: &[T],
    dst: &mut [T],
    n: usize,
    stride: usize,
    y: usize,
    op: &C,
    force: &F,
    lim: T,
) -> bool {
    row_kernel(src, dst, n, stride, y, op, force, lim)
}

// ---------------------------------------------------------------------------------------
// In-place streaming (AA pattern)

/// The guard's look-ahead quantity b = max_i |g*_i| / w_i over a row's post-collision
/// populations, kept as running maxima of |g*| per weight class (rest, axes, diagonals)
/// in [`Real::to_ordered_bits`] form (NaN is the largest pattern, so an integer max keeps
/// it) and scaled by 1/w once per row: rounding is monotone, so the max of the scaled
/// values is the scaled max.
#[derive(Clone, Copy, Default)]
struct RowBound<T: Real> {
    rest: T::Bits,
    axis: T::Bits,
    diag: T::Bits,
}

impl<T: Real> RowBound<T> {
    #[inline(always)]
    fn fold(&mut self, g: &[T; 9]) {
        let b = |i: usize| g[i].abs().to_ordered_bits();
        self.rest = self.rest.max(b(0));
        self.axis = self.axis.max(b(1).max(b(2)).max(b(3).max(b(4))));
        self.diag = self.diag.max(b(5).max(b(6)).max(b(7).max(b(8))));
    }

    /// b as ordered bits.
    #[inline(always)]
    fn value(&self) -> T::Bits {
        let scaled = |bits: T::Bits, inv_w: f64| (T::from_ordered_bits(bits) * T::from_f64(inv_w)).to_ordered_bits();
        scaled(self.rest, 2.25).max(scaled(self.axis, 9.0)).max(scaled(self.diag, 36.0))
    }
}

/// Half of the AA pattern on a canonical state (slot (x, i) holds f*_i(x)): node x reads
/// f*_i(x − c_i) from slot (x − c_i, i), exactly the pull scheme's gather, collides, and
/// writes f*_i(x) to slot (x + c_i, ī) (ī the opposite of i). Slot (x − c_i, i) is
/// slot (x + c_ī, ī): every node reads and writes the same nine slots, and no other node
/// touches them, so the step is in place. `u[i]` is the row of slot direction i that
/// row y's nodes use: row y − c_iy. Returns the row's [`RowBound`] value.
#[inline(always)]
fn push_row<T: Real, C: Collide<T>, F: ForceField<T>>(
    u: [&mut [T]; 9],
    n: usize,
    y: usize,
    op: &C,
    force: &F,
) -> T::Bits {
    let [u0, u1, u2, u3, u4, u5, u6, u7, u8] = u;
    let mut bound = RowBound::<T>::default();
    for x in [0, n - 1] {
        let (xm, xp) = ((x + n - 1) % n, (x + 1) % n);
        let mut g = [u0[x], u1[xm], u2[x], u3[xp], u4[x], u5[xm], u6[xp], u7[xp], u8[xm]];
        collide_at(op, force, &mut g, y, x);
        (u0[x], u3[xp], u4[x], u1[xm], u2[x], u7[xp], u8[xm], u5[xm], u6[xp]) =
            (g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]);
        bound.fold(&g);
    }
    // Interior nodes x = i + 1: directions with c_x = +1 sit at x − 1 (index i), c_x = −1
    // at x + 1, c_x = 0 at x; reads and writes of one node share the index.
    let m = n - 2;
    let (a0, a2, a4) = (&mut u0[1..n - 1], &mut u2[1..n - 1], &mut u4[1..n - 1]);
    let (a1, a5, a8) = (&mut u1[..m], &mut u5[..m], &mut u8[..m]);
    let (a3, a6, a7) = (&mut u3[2..n], &mut u6[2..n], &mut u7[2..n]);
    for i in 0..m {
        let mut g = [a0[i], a1[i], a2[i], a3[i], a4[i], a5[i], a6[i], a7[i], a8[i]];
        collide_at(op, force, &mut g, y, i + 1);
        a0[i] = g[0];
        a3[i] = g[1];
        a4[i] = g[2];
        a1[i] = g[3];
        a2[i] = g[4];
        a7[i] = g[5];
        a8[i] = g[6];
        a5[i] = g[7];
        a6[i] = g[8];
        bound.fold(&g);
    }
    bound.value()
}

/// The other half on a swapped state (slot (x, i) holds f*_ī(x + c_i), the population
/// that streams into x along ī): node x reads its own nine slots, slot ī giving f_i(x),
/// collides, and writes f*_i(x) to its own slot i, leaving a canonical state.
#[inline(always)]
fn local_row<T: Real, C: Collide<T>, F: ForceField<T>>(
    row: &mut [T],
    n: usize,
    stride: usize,
    y: usize,
    op: &C,
    force: &F,
) -> T::Bits {
    let mut rows = row.chunks_exact_mut(stride);
    let s: [&mut [T]; 9] = std::array::from_fn(|_| rows.next().unwrap_or_default());
    let [s0, s1, s2, s3, s4, s5, s6, s7, s8] = s.map(|r| &mut r[..n]);
    let mut bound = RowBound::<T>::default();
    for x in 0..n {
        let mut g = [s0[x], s3[x], s4[x], s1[x], s2[x], s7[x], s8[x], s5[x], s6[x]];
        collide_at(op, force, &mut g, y, x);
        s0[x] = g[0];
        s1[x] = g[1];
        s2[x] = g[2];
        s3[x] = g[3];
        s4[x] = g[4];
        s5[x] = g[5];
        s6[x] = g[6];
        s7[x] = g[7];
        s8[x] = g[8];
        bound.fold(&g);
    }
    bound.value()
}

/// [`push_row`] compiled for AVX2 and FMA (bit-identical to the baseline path; see
/// [`row_kernel_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn push_row_avx2<T: Real, C: Collide<T>, F: ForceField<T>>(
    u: [&mut [T]; 9],
    n: usize,
    y: usize,
    op: &C,
    force: &F,
) -> T::Bits {
    push_row(u, n, y, op, force)
}

/// [`local_row`] compiled for AVX2 and FMA (bit-identical to the baseline path; see
/// [`row_kernel_avx2`]).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn local_row_avx2<T: Real, C: Collide<T>, F: ForceField<T>>(
    row: &mut [T],
    n: usize,
    stride: usize,
    y: usize,
    op: &C,
    force: &F,
) -> T::Bits {
    local_row(row, n, stride, y, op, force)
}

/// One in-place step over the whole lattice `buf` (a push step on a canonical state, a
/// local step on a swapped one), rows in parallel. Returns the largest [`RowBound`] of
/// the new state as a value (NaN if any population is NaN; a max, so the same for any
/// split into tasks).
fn in_place_rows<T: Real, C: Collide<T>, F: ForceField<T>>(
    buf: &mut [T],
    swapped: bool,
    n: usize,
    stride: usize,
    op: &C,
    force: &F,
) -> T {
    let min_rows = (16_384 / n).max(1);
    #[cfg(target_arch = "x86_64")]
    let vector = vector_path();
    #[cfg(not(target_arch = "x86_64"))]
    let vector = false;
    let bound = if swapped {
        buf.par_chunks_mut(9 * stride)
            .enumerate()
            .with_min_len(min_rows)
            .map(|(y, row)| {
                #[cfg(target_arch = "x86_64")]
                if vector {
                    // SAFETY: the CPU supports AVX2 and FMA, checked above.
                    return unsafe { local_row_avx2(row, n, stride, y, op, force) };
                }
                let _ = vector;
                local_row(row, n, stride, y, op, force)
            })
            .max()
    } else {
        // Row y's nodes own slot directions with c_y = 0 of row y, c_y = +1 of row y − 1
        // and c_y = −1 of row y + 1: hand each task exactly those nine row slices.
        let mut slots: Vec<Option<&mut [T]>> = buf.chunks_exact_mut(stride).map(|r| Some(&mut r[..n])).collect();
        let units: Vec<[&mut [T]; 9]> = (0..n)
            .map(|y| std::array::from_fn(|q| slots[wrap(y, CY[q], n) * 9 + q].take().unwrap_or_default()))
            .collect();
        units
            .into_par_iter()
            .enumerate()
            .with_min_len(min_rows)
            .map(|(y, u)| {
                #[cfg(target_arch = "x86_64")]
                if vector {
                    // SAFETY: the CPU supports AVX2 and FMA, checked above.
                    return unsafe { push_row_avx2(u, n, y, op, force) };
                }
                let _ = vector;
                push_row(u, n, y, op, force)
            })
            .max()
    };
    T::from_ordered_bits(bound.unwrap_or_default())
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

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn check_row_avx2<T: Real, F: ForceField<T>>(
    srows: [&[T]; 9],
    shift: [i32; 9],
    n: usize,
    y: usize,
    force: &F,
    lim: T,
) -> bool {
    check_row(srows, shift, n, y, force, lim)
}

/// [`check_row`] for every row of an in-place lattice in either layout.
fn check_rows<T: Real, F: ForceField<T>>(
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
            #[cfg(target_arch = "x86_64")]
            if vector_path() {
                // SAFETY: the CPU supports AVX2 and FMA, checked just above.
                return unsafe { check_row_avx2(srows, shift, n, y, force, lim) };
            }
            check_row(srows, shift, n, y, force, lim)
        })
        .collect()
}

impl<T: Real> Lattice<T> {
    /// A lattice at rest (ρ = 1, u = 0 everywhere).
    pub fn new(cfg: LatticeConfig) -> Result<Self> {
        cfg.validate()?;
        let kernel = match cfg.operator {
            Operator::Bgk => Kernel::Bgk(Bgk::new(cfg.tau)),
            Operator::Trt { magic } => Kernel::Trt(Trt::new(cfg.tau, magic)),
            Operator::Mrt => Kernel::Mrt(Mrt::new(cfg.tau)),
        };
        let stride = row_stride(cfg.n, T::BYTES);
        let len = 9 * stride * cfg.n;
        let spare = || if cfg.streaming == Streaming::TwoLattice { vec![T::ZERO; len] } else { Vec::new() };
        Ok(Self {
            cfg,
            stride,
            kernel,
            bufs: [vec![T::ZERO; len], spare(), spare()],
            cur: 0,
            prev: None,
            step: 0,
            body: [0.0; 2],
            force_x: vec![T::ZERO; cfg.n * cfg.n],
            force_y: vec![T::ZERO; cfg.n * cfg.n],
            forced: false,
            applied_x: vec![T::ZERO; cfg.n * cfg.n],
            applied_y: vec![T::ZERO; cfg.n * cfg.n],
            applied: false,
            fresh: true,
            swapped: false,
            bound: None,
            force_max: [0.0; 2],
        })
    }

    /// The configuration.
    pub fn config(&self) -> &LatticeConfig {
        &self.cfg
    }

    /// Nodes per side.
    pub fn n(&self) -> usize {
        self.cfg.n
    }

    /// Completed steps since the last [`Lattice::set_equilibrium`] (or construction).
    pub fn step(&self) -> u64 {
        self.step
    }

    /// Sets every node to the equilibrium at `init(ix, iy) = (ρ, u_x, u_y)` and the step to 0.
    pub fn set_equilibrium(&mut self, init: impl Fn(usize, usize) -> (f64, f64, f64) + Sync) {
        let (n, stride) = (self.cfg.n, self.stride);
        let buf = &mut self.bufs[self.cur];
        buf.par_chunks_mut(9 * stride).enumerate().for_each(|(iy, row)| {
            for ix in 0..n {
                let (rho, ux, uy) = init(ix, iy);
                let f = equilibrium(rho, ux, uy);
                for q in 0..9 {
                    row[q * stride + ix] = T::from_f64(f[q] - W[q]);
                }
            }
        });
        self.prev = None;
        self.fresh = true;
        self.swapped = false;
        self.bound = None;
        self.step = 0;
        if self.applied {
            self.applied_x.fill(T::ZERO);
            self.applied_y.fill(T::ZERO);
            self.applied = false;
        }
    }

    /// Sets a uniform body force density (lattice units, per node per step), applied every step.
    pub fn set_body_force(&mut self, fx: f64, fy: f64) {
        self.body = [fx, fy];
    }

    /// The uniform body force.
    pub fn body_force(&self) -> [f64; 2] {
        self.body
    }

    /// Adds a force (lattice units) at node (ix, iy) for the next step only (indices wrap).
    pub fn add_node_force(&mut self, ix: usize, iy: usize, fx: f64, fy: f64) {
        let n = self.cfg.n;
        let k = (iy % n) * n + ix % n;
        self.force_x[k] += T::from_f64(fx);
        self.force_y[k] += T::from_f64(fy);
        self.forced = true;
        // The largest value a node ever held bounds the final ones.
        self.force_max[0] = self.force_max[0].max(self.force_x[k].to_f64().abs());
        self.force_max[1] = self.force_max[1].max(self.force_y[k].to_f64().abs());
    }

    /// Discards the pending point forces.
    pub fn clear_forces(&mut self) {
        if self.forced {
            self.force_x.fill(T::ZERO);
            self.force_y.fill(T::ZERO);
            self.forced = false;
        }
        self.force_max = [0.0; 2];
    }

    /// Total force (lattice units) that the next step applies: pending point forces plus body force.
    pub fn pending_force(&self) -> [f64; 2] {
        let nodes = (self.cfg.n * self.cfg.n) as f64;
        let sx: f64 = self.force_x.iter().map(|v| v.to_f64()).sum();
        let sy: f64 = self.force_y.iter().map(|v| v.to_f64()).sum();
        [sx + nodes * self.body[0], sy + nodes * self.body[1]]
    }

    /// The force density F(n) of the current state at node index k: the point force
    /// applied in the last step plus the body force.
    fn node_force(&self, k: usize) -> (f64, f64) {
        (self.applied_x[k].to_f64() + self.body[0], self.applied_y[k].to_f64() + self.body[1])
    }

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

    /// One fused collide-and-stream step with the stability guard. Pending point forces
    /// are applied and cleared. On [`Error::Unstable`] the lattice keeps its current
    /// (checked) state and step count; the pending forces are dropped.
    pub fn step_once(&mut self) -> Result<()> {
        if self.fresh {
            self.check()?;
        }
        match self.cfg.streaming {
            Streaming::InPlace => self.step_in_place(),
            Streaming::TwoLattice => self.step_two_lattice(),
        }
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
    fn bound_proves_pass(&self, lim: T) -> bool {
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

    /// One step of the AA pattern (see the module docs). The guard runs before anything is
    /// overwritten: proven by [`Self::bound_proves_pass`] when it can, else by an exact
    /// read-only pass ([`check_row`]) over the lattice.
    fn step_in_place(&mut self) -> Result<()> {
        let (n, stride) = (self.cfg.n, self.stride);
        let lim = T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0);
        let (bx, by) = (T::from_f64(self.body[0]), T::from_f64(self.body[1]));
        let swapped = self.swapped;
        if !self.bound_proves_pass(lim) {
            let buf = &self.bufs[self.cur];
            let ok = if self.forced {
                let planes = Planes { fx: &self.force_x, fy: &self.force_y, n, bx, by };
                check_rows(buf, swapped, n, stride, &planes, lim)
            } else if self.body == [0.0; 2] {
                check_rows(buf, swapped, n, stride, &NoForce, lim)
            } else {
                check_rows(buf, swapped, n, stride, &Uniform(bx, by), lim)
            };
            if let Some(iy) = ok.iter().position(|r| !r) {
                let (ix, kind) = self.locate_failure(iy);
                self.clear_forces();
                return Err(Error::Unstable { step: self.step + 1, ix, iy, kind });
            }
        }
        let buf = &mut self.bufs[self.cur];
        macro_rules! go {
            ($op:expr) => {
                if self.forced {
                    let planes = Planes { fx: &self.force_x, fy: &self.force_y, n, bx, by };
                    in_place_rows(buf, swapped, n, stride, $op, &planes)
                } else if self.body == [0.0; 2] {
                    in_place_rows(buf, swapped, n, stride, $op, &NoForce)
                } else {
                    in_place_rows(buf, swapped, n, stride, $op, &Uniform(bx, by))
                }
            };
        }
        let b = match &self.kernel {
            Kernel::Bgk(op) => go!(op),
            Kernel::Trt(op) => go!(op),
            Kernel::Mrt(op) => go!(op),
        }
        .to_f64();
        self.bound = b.is_finite().then_some(b);
        self.swapped = !swapped;
        self.finish_step();
        Ok(())
    }

    /// Bookkeeping after a successful step: the pending forces become the applied ones.
    fn finish_step(&mut self) {
        self.fresh = false;
        self.step += 1;
        if self.forced || self.applied {
            std::mem::swap(&mut self.force_x, &mut self.applied_x);
            std::mem::swap(&mut self.force_y, &mut self.applied_y);
            self.applied = self.forced;
            self.forced = true;
            self.clear_forces();
        }
    }

    /// The pull step over two lattices (the reference scheme).
    fn step_two_lattice(&mut self) -> Result<()> {
        let (n, stride) = (self.cfg.n, self.stride);
        let lim = T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0);
        let spare = (0..3).find(|&i| i != self.cur && Some(i) != self.prev).unwrap_or(0);
        let mut dst = std::mem::take(&mut self.bufs[spare]);
        let src = &self.bufs[self.cur];
        let (bx, by) = (T::from_f64(self.body[0]), T::from_f64(self.body[1]));
        macro_rules! go {
            ($op:expr) => {
                if self.forced {
                    let planes = Planes { fx: &self.force_x, fy: &self.force_y, n, bx, by };
                    run_rows(src, &mut dst, n, stride, $op, &planes, lim)
                } else if self.body == [0.0; 2] {
                    run_rows(src, &mut dst, n, stride, $op, &NoForce, lim)
                } else {
                    run_rows(src, &mut dst, n, stride, $op, &Uniform(bx, by), lim)
                }
            };
        }
        let ok = match &self.kernel {
            Kernel::Bgk(op) => go!(op),
            Kernel::Trt(op) => go!(op),
            Kernel::Mrt(op) => go!(op),
        };
        self.bufs[spare] = dst;
        if let Some(iy) = ok.iter().position(|r| !r) {
            let (ix, kind) = self.locate_failure(iy);
            self.clear_forces();
            return Err(Error::Unstable { step: self.step + 1, ix, iy, kind });
        }
        self.prev = Some(self.cur);
        self.cur = spare;
        self.finish_step();
        Ok(())
    }

    /// The pre-collision populations f(n+1) − w that stream into node (ix, iy) from `buf`
    /// (stored in the current layout).
    fn gathered(&self, buf: &[T], ix: usize, iy: usize) -> [T; 9] {
        let (n, s) = (self.cfg.n, self.stride);
        if self.swapped {
            std::array::from_fn(|q| buf[(iy * 9 + OPP[q]) * s + ix])
        } else {
            std::array::from_fn(|q| buf[(wrap(iy, CY[q], n) * 9 + q) * s + wrap(ix, CX[q], n)])
        }
    }

    /// Index in the buffer of the stored post-collision population f*_q(ix, iy).
    fn slot(&self, ix: usize, iy: usize, q: usize) -> usize {
        let (n, s) = (self.cfg.n, self.stride);
        if self.swapped {
            // Swapped layout: f*_q(x) has streamed to x + c_q, into slot direction q̄.
            // (No `%`: the fields of every node go through here, and a division per
            // index would cost more than the lattice step itself.)
            let ahead = |i: usize, c: i32| match c {
                1 if i + 1 == n => 0,
                1 => i + 1,
                -1 if i == 0 => n - 1,
                -1 => i - 1,
                _ => i,
            };
            (ahead(iy, CY[q]) * 9 + OPP[q]) * s + ahead(ix, CX[q])
        } else {
            (iy * 9 + q) * s + ix
        }
    }

    /// The post-collision populations in the canonical layout without padding, index
    /// (iy·9 + i)·N + ix.
    fn canonical(&self) -> Vec<T> {
        let buf = &self.bufs[self.cur];
        let n = self.cfg.n;
        if !self.swapped {
            return buf.chunks_exact(self.stride).flat_map(|row| &row[..n]).copied().collect();
        }
        let mut out = vec![T::ZERO; 9 * n * n];
        for iy in 0..n {
            for q in 0..9 {
                for ix in 0..n {
                    out[(iy * 9 + q) * n + ix] = buf[self.slot(ix, iy, q)];
                }
            }
        }
        out
    }

    /// Runs `steps` steps, stopping at the first failure.
    pub fn run(&mut self, steps: u64) -> Result<()> {
        for _ in 0..steps {
            self.step_once()?;
        }
        Ok(())
    }

    /// Repeats the guard's test in the kernel's precision on row `iy` to name the node.
    fn locate_failure(&self, iy: usize) -> (usize, Instability) {
        let n = self.cfg.n;
        let lim = T::from_f64(self.cfg.max_mach * self.cfg.max_mach / 3.0);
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

    /// The nine stored (post-collision) shifted populations g* = f* − w of node (ix, iy).
    pub fn node_populations(&self, ix: usize, iy: usize) -> [T; 9] {
        let buf = &self.bufs[self.cur];
        std::array::from_fn(|q| buf[self.slot(ix, iy, q)])
    }

    /// [`Lattice::node_velocity`] of every node of row iy, the same values, with the nine
    /// populations read from nine row slices instead of through [`Self::slot`] per value:
    /// slot direction i of the node at x sits at `x + shift[i]` (periodic) of slice i.
    fn row_velocity(&self, iy: usize, rho: &mut [f64], ux: &mut [f64], uy: &mut [f64]) {
        let (n, s) = (self.cfg.n, self.stride);
        let buf = &self.bufs[self.cur];
        let (rows, shift): ([usize; 9], [i32; 9]) = if self.swapped {
            // f*_q(x) has streamed to x + c_q, into slot direction q̄ of row y + c_qy.
            let ahead = |c: i32| (iy + n).wrapping_add(c as isize as usize) % n;
            (std::array::from_fn(|q| ahead(CY[q]) * 9 + OPP[q]), CX)
        } else {
            (std::array::from_fn(|q| iy * 9 + q), [0; 9])
        };
        let sl: [&[T]; 9] = std::array::from_fn(|q| &buf[rows[q] * s..][..n]);
        let at = |q: usize, ix: usize| sl[q][(ix + n).wrapping_add(shift[q] as isize as usize) % n];
        let node = |ix: usize, g: [T; 9]| self.velocity_of(g, iy * n + ix);
        for ix in [0, n - 1] {
            (rho[ix], ux[ix], uy[ix]) = node(ix, std::array::from_fn(|q| at(q, ix)));
        }
        // Interior nodes: no wrapping, x + shift stays in 0..n.
        let inner: [&[T]; 9] = std::array::from_fn(|q| &sl[q][(1 + shift[q]) as usize..][..n - 2]);
        for i in 0..n - 2 {
            (rho[i + 1], ux[i + 1], uy[i + 1]) = node(i + 1, std::array::from_fn(|q| inner[q][i]));
        }
    }

    /// (ρ, u_x, u_y) of the current state at node (ix, iy) in f64:
    /// u = (Σ f* c − F(n)/2)/ρ = (Σ f c + F(n)/2)/ρ.
    pub fn node_velocity(&self, ix: usize, iy: usize) -> (f64, f64, f64) {
        self.velocity_of(self.node_populations(ix, iy), iy * self.cfg.n + ix)
    }

    /// (ρ, u_x, u_y) in f64 from the stored populations `g` of node k = iy·N + ix and its
    /// applied force.
    #[inline(always)]
    fn velocity_of(&self, g: [T; 9], k: usize) -> (f64, f64, f64) {
        let g: [f64; 9] = std::array::from_fn(|q| g[q].to_f64());
        let (fx, fy) = self.node_force(k);
        let (_, rho, ux, uy) = macroscopic(&g, fx, fy, -0.5);
        (rho, ux, uy)
    }

    /// Density, velocity, stress (centred differences) and vorticity at one node,
    /// computed from that node and its four axis neighbours.
    pub fn sample_node(&self, ix: usize, iy: usize) -> Sample {
        let n = self.cfg.n;
        let (ix, iy) = (ix % n, iy % n);
        let (rho, ux, uy) = self.node_velocity(ix, iy);
        let (_, uxe, uye) = self.node_velocity((ix + 1) % n, iy);
        let (_, uxw, uyw) = self.node_velocity((ix + n - 1) % n, iy);
        let (_, uxn, uyn) = self.node_velocity(ix, (iy + 1) % n);
        let (_, uxs, uys) = self.node_velocity(ix, (iy + n - 1) % n);
        let grad = [0.5 * (uxe - uxw), 0.5 * (uye - uyw), 0.5 * (uxn - uxs), 0.5 * (uyn - uys)];
        stress_sample(rho, ux, uy, grad, self.cfg.viscosity())
    }

    /// Bilinear interpolation of [`Lattice::sample_node`] at lattice coordinates (x, y).
    pub fn sample_bilinear(&self, x: f64, y: f64) -> Sample {
        bilinear(self.cfg.n, x, y, |ix, iy| self.sample_node(ix, iy))
    }

    /// Every node's ρ, u, σ (centred differences) and ω, lattice units.
    pub fn fields(&self) -> Fields {
        let n = self.cfg.n;
        let nodes = n * n;
        let mut rho = vec![0.0; nodes];
        let mut ux = vec![0.0; nodes];
        let mut uy = vec![0.0; nodes];
        // Rows in parallel; every node's values are computed alone, so the result does not
        // depend on the thread count.
        let min_rows = (16_384 / n).max(1);
        rho.par_chunks_mut(n)
            .zip(ux.par_chunks_mut(n))
            .zip(uy.par_chunks_mut(n))
            .enumerate()
            .with_min_len(min_rows)
            .for_each(|(iy, ((r, x), y))| self.row_velocity(iy, r, x, y));
        let nu = self.cfg.viscosity();
        let mut f = Fields {
            n,
            sxx: vec![0.0; nodes],
            sxy: vec![0.0; nodes],
            syy: vec![0.0; nodes],
            vorticity: vec![0.0; nodes],
            ..Fields::default()
        };
        f.sxx
            .par_chunks_mut(n)
            .zip(f.sxy.par_chunks_mut(n))
            .zip(f.syy.par_chunks_mut(n))
            .zip(f.vorticity.par_chunks_mut(n))
            .enumerate()
            .with_min_len(min_rows)
            .for_each(|(iy, (((sxx, sxy), syy), vort))| {
                // Row offsets and the periodic neighbours without a division per node.
                let (row, north, south) = (iy * n, (iy + 1) % n * n, (iy + n - 1) % n * n);
                for ix in 0..n {
                    let k = row + ix;
                    let e = row + if ix + 1 == n { 0 } else { ix + 1 };
                    let w = row + if ix == 0 { n - 1 } else { ix - 1 };
                    let (no, so) = (north + ix, south + ix);
                    let grad = [
                        0.5 * (ux[e] - ux[w]),
                        0.5 * (uy[e] - uy[w]),
                        0.5 * (ux[no] - ux[so]),
                        0.5 * (uy[no] - uy[so]),
                    ];
                    let s = stress_sample(rho[k], ux[k], uy[k], grad, nu);
                    (sxx[ix], sxy[ix], syy[ix], vort[ix]) = (s.sxx, s.sxy, s.syy, s.vorticity);
                }
            });
        f.rho = rho;
        f.ux = ux;
        f.uy = uy;
        f
    }

    /// The viscous stress from the non-equilibrium second moment (cross-check of the
    /// finite-difference stress): σ = −(1 − ω_ν/2)[Π^neq + ½(Fu + uF)] for the deviatoric
    /// part, with the bulk relaxation rate for the trace (they coincide for BGK and TRT).
    /// Returns (σ_xx, σ_xy, σ_yy) per node, lattice units, computed from the
    /// pre-collision populations of the current time (streamed from the previous state);
    /// `None` before the first step after an initialisation or restore, and always with
    /// [`Streaming::InPlace`], which overwrites those populations (use
    /// [`Streaming::TwoLattice`] for this cross-check).
    pub fn stress_neq(&self) -> Option<(Vec<f64>, Vec<f64>, Vec<f64>)> {
        let prev = &self.bufs[self.prev?];
        let n = self.cfg.n;
        let tau = self.cfg.tau;
        let a = -(1.0 - 0.5 / tau);
        let b = -(tau - 0.5) * self.cfg.operator.bulk_rate(tau);
        let mut out = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
        for iy in 0..n {
            for ix in 0..n {
                let k = iy * n + ix;
                let g = self.gathered(prev, ix, iy);
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                let (fx, fy) = self.node_force(k);
                let feq = equilibrium(rho, ux, uy);
                let (mut pxx, mut pxy, mut pyy) = (0.0, 0.0, 0.0);
                for q in 0..9 {
                    let neq = g[q].to_f64() + W[q] - feq[q];
                    let (cx, cy) = (CX[q] as f64, CY[q] as f64);
                    pxx += cx * cx * neq;
                    pxy += cx * cy * neq;
                    pyy += cy * cy * neq;
                }
                pxx += fx * ux;
                pyy += fy * uy;
                pxy += 0.5 * (fx * uy + ux * fy);
                let dev = 0.5 * (pxx - pyy);
                let tr = 0.5 * (pxx + pyy);
                out.0[k] = a * dev + b * tr;
                out.1[k] = a * pxy;
                out.2[k] = -a * dev + b * tr;
            }
        }
        Some(out)
    }

    /// Total mass Σρ and momentum Σρu (f64, fixed summation order), with the Guo half-force.
    pub fn totals(&self) -> (f64, [f64; 2]) {
        let n = self.cfg.n;
        let (mut m, mut px, mut py) = (0.0, 0.0, 0.0);
        for iy in 0..n {
            for ix in 0..n {
                let (rho, ux, uy) = self.node_velocity(ix, iy);
                m += rho;
                px += rho * ux;
                py += rho * uy;
            }
        }
        (m, [px, py])
    }

    /// Number of negative populations f_i < 0 in the current state (a diagnostic: stable
    /// runs near τ = ½ can carry some; only the guard's conditions stop a run).
    pub fn negative_populations(&self) -> usize {
        let n = self.cfg.n;
        let buf = &self.bufs[self.cur];
        buf.chunks_exact(self.stride)
            .enumerate()
            .map(|(r, row)| row[..n].iter().filter(|g| g.to_f64() + W[r % 9] < 0.0).count())
            .sum()
    }

    /// Largest |u| over the lattice (f64), with the half-force.
    pub fn max_speed(&self) -> f64 {
        let n = self.cfg.n;
        let mut m: f64 = 0.0;
        for iy in 0..n {
            for ix in 0..n {
                let (_, ux, uy) = self.node_velocity(ix, iy);
                m = m.max((ux * ux + uy * uy).sqrt());
            }
        }
        m
    }

    /// A copy of the current state.
    pub fn snapshot(&self) -> Snapshot<T> {
        Snapshot {
            n: self.cfg.n,
            step: self.step,
            populations: self.canonical(),
            force_x: self.force_x.clone(),
            force_y: self.force_y.clone(),
            applied_x: self.applied_x.clone(),
            applied_y: self.applied_y.clone(),
            body_force: self.body,
        }
    }

    /// Restores a snapshot taken from a lattice of the same size.
    pub fn restore(&mut self, snap: &Snapshot<T>) -> Result<()> {
        let n = self.cfg.n;
        let planes = [&snap.force_x, &snap.force_y, &snap.applied_x, &snap.applied_y];
        if snap.n != n || snap.populations.len() != 9 * n * n || planes.iter().any(|p| p.len() != n * n) {
            return Err(Error::SnapshotMismatch {
                expected: format!("{n}x{n} {}", T::NAME),
                found: format!("{}x{} ({} values)", snap.n, snap.n, snap.populations.len()),
            });
        }
        let stride = self.stride;
        for (row, from) in self.bufs[self.cur].chunks_exact_mut(stride).zip(snap.populations.chunks_exact(n)) {
            row[..n].copy_from_slice(from);
        }
        self.force_x.copy_from_slice(&snap.force_x);
        self.force_y.copy_from_slice(&snap.force_y);
        self.forced = snap.force_x.iter().chain(&snap.force_y).any(|v| *v != T::ZERO);
        self.applied_x.copy_from_slice(&snap.applied_x);
        self.applied_y.copy_from_slice(&snap.applied_y);
        self.applied = snap.applied_x.iter().chain(&snap.applied_y).any(|v| *v != T::ZERO);
        self.body = snap.body_force;
        self.step = snap.step;
        self.prev = None;
        self.fresh = true;
        self.swapped = false;
        self.bound = None;
        let max = |p: &[T]| p.iter().fold(0.0f64, |m, v| m.max(v.to_f64().abs()));
        self.force_max = [max(&self.force_x), max(&self.force_y)];
        Ok(())
    }

    /// Overwrites one shifted population of the current state (tests of the guard).
    #[doc(hidden)]
    pub fn poke(&mut self, ix: usize, iy: usize, q: usize, g: T) {
        let k = self.slot(ix, iy, q);
        self.bufs[self.cur][k] = g;
        self.bound = None;
    }

    /// Bytes moved per node update by the in-place kernel's model: 9 loads and 9 stores
    /// to the same lines, so no write-allocate traffic (18 values).
    pub const BYTES_PER_NODE: usize = 18 * T::BYTES;

    /// Bytes per node update of the two-lattice kernel: 9 loads + 9 stores, plus the
    /// write-allocate read of the destination line with ordinary stores (27 values).
    pub const BYTES_PER_NODE_TWO_LATTICE: usize = 27 * T::BYTES;

    /// Bytes per node update of this lattice's streaming scheme.
    pub fn bytes_per_node(&self) -> usize {
        match self.cfg.streaming {
            Streaming::InPlace => Self::BYTES_PER_NODE,
            Streaming::TwoLattice => Self::BYTES_PER_NODE_TWO_LATTICE,
        }
    }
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

/// σ = ρν(∇u + ∇uᵀ) and ω = ∂x uy − ∂y ux from the gradient [∂x ux, ∂x uy, ∂y ux, ∂y uy].
fn stress_sample(rho: f64, ux: f64, uy: f64, grad: [f64; 4], nu: f64) -> Sample {
    let [dxux, dxuy, dyux, dyuy] = grad;
    let k = rho * nu;
    Sample { rho, ux, uy, sxx: 2.0 * k * dxux, sxy: k * (dxuy + dyux), syy: 2.0 * k * dyuy, vorticity: dxuy - dyux }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::flows;

    /// The AVX2 + FMA copy of the row kernels gives the very bits of the baseline copy
    /// (SSE2, `mul_add` through libm): every operator, both precisions, with and without
    /// force, on a row whose length is not a multiple of any vector width.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn vector_paths_match_the_baseline_bit_for_bit() {
        fn check<T: Real>() {
            if !vector_path() {
                return;
            }
            let n = 37;
            let stride = row_stride(n, T::BYTES);
            let mut rand = crate::uniform_noise(0x853c_49e6_748f_ea9bu64);
            let row: Vec<T> = (0..9 * stride).map(|k| T::from_f64(0.02 * rand() / (1 + k % 9) as f64)).collect();
            let fx: Vec<T> = (0..n * n).map(|_| T::from_f64(1e-3 * rand())).collect();
            let fy: Vec<T> = (0..n * n).map(|_| T::from_f64(1e-3 * rand())).collect();
            let planes = Planes { fx: &fx, fy: &fy, n, bx: T::from_f64(1e-4), by: T::ZERO };
            macro_rules! both {
                ($op:expr, $force:expr) => {{
                    let (mut a, mut b) = (row.clone(), row.clone());
                    let ba = local_row(&mut a, n, stride, 3, $op, $force);
                    // SAFETY: AVX2 and FMA are present, checked above.
                    let bb = unsafe { local_row_avx2(&mut b, n, stride, 3, $op, $force) };
                    let bits = |v: &[T]| v.iter().map(|x| x.to_f64().to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&a), bits(&b), "{} {}", T::NAME, stringify!($op));
                    assert_eq!(ba, bb);
                }};
            }
            let (bgk, trt, mrt) = (Bgk::<T>::new(0.57), Trt::<T>::new(0.57, 3.0 / 16.0), Mrt::<T>::new(0.57));
            both!(&bgk, &NoForce);
            both!(&bgk, &planes);
            both!(&trt, &NoForce);
            both!(&trt, &planes);
            both!(&mrt, &NoForce);
            both!(&mrt, &planes);
        }
        check::<f32>();
        check::<f64>();
    }

    /// The row-wise gather of [`Lattice::fields`] gives the values of the per-node
    /// accessor, in both layouts (even and odd step counts), with forces.
    #[test]
    fn fields_match_node_velocity() {
        let n = 11;
        for steps in [2, 3] {
            let mut lat = Lattice::<f32>::new(LatticeConfig::new(n, 0.7)).unwrap();
            lat.set_equilibrium(|ix, iy| flows::grid_noise(n, 0.05, 3, ix, iy));
            lat.set_body_force(1e-4, -2e-4);
            for _ in 0..steps {
                lat.add_node_force(3, 7, 1e-3, 2e-3);
                lat.step_once().unwrap();
            }
            let f = lat.fields();
            for iy in 0..n {
                for ix in 0..n {
                    let k = iy * n + ix;
                    assert_eq!((f.rho[k], f.ux[k], f.uy[k]), lat.node_velocity(ix, iy), "node ({ix}, {iy})");
                }
            }
        }
    }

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
