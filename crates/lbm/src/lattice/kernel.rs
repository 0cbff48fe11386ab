//! The row kernels: gather, collide and store one lattice row, in a baseline copy and an
//! AVX2 + FMA copy chosen at run time.
//!
//! * [`row_kernel`]: the pull scheme, from a source lattice into a destination row.
//! * [`push_row`]: the in-place (AA) step on a canonical state.
//! * [`local_row`]: the in-place step on a swapped state.
//!
//! Each loop runs over struct-of-arrays rows so that the compiler vectorises it. The two
//! edge nodes of a row wrap; the interior runs on plain slices without index arithmetic.
//! The AVX2 copies are the same functions compiled with `#[target_feature]`; fused
//! multiply-adds appear only where the collisions call [`Real::mul_add`] (Rust never
//! contracts a·b + c by itself), so both copies give the same bits.

use crate::collision::{Bgk, Collide, Mrt, Trt};
use crate::d2q9::{CX, CY};
use crate::real::Real;

use super::guard::{RowBound, passes};
use super::layout::wrap;

/// The collision operator of a lattice, as a concrete type for the kernels.
#[derive(Debug, Clone, Copy)]
pub(super) enum Kernel<T> {
    Bgk(Bgk<T>),
    Trt(Trt<T>),
    Mrt(Mrt<T>),
}

/// A force per node for the kernel.
pub(super) trait ForceField<T>: Sync {
    /// True when the force is zero everywhere: the kernel then calls
    /// [`Collide::collide_unforced`], which has no force terms to compute.
    const NONE: bool = false;
    fn at(&self, y: usize, x: usize) -> (T, T);
}

/// No force at all: the kernel takes the collision's unforced path.
pub(super) struct NoForce;

impl<T: Real> ForceField<T> for NoForce {
    const NONE: bool = true;
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (T::ZERO, T::ZERO)
    }
}

/// The body force alone, the same at every node.
pub(super) struct Uniform<T>(pub(super) T, pub(super) T);

impl<T: Real> ForceField<T> for Uniform<T> {
    #[inline(always)]
    fn at(&self, _: usize, _: usize) -> (T, T) {
        (self.0, self.1)
    }
}

/// Point forces per node (index y·N + x) plus the body force.
pub(super) struct Planes<'a, T> {
    pub(super) fx: &'a [T],
    pub(super) fy: &'a [T],
    pub(super) n: usize,
    pub(super) bx: T,
    pub(super) by: T,
}

impl<T: Real> ForceField<T> for Planes<'_, T> {
    #[inline(always)]
    fn at(&self, y: usize, x: usize) -> (T, T) {
        let k = y * self.n + x;
        (self.fx[k] + self.bx, self.fy[k] + self.by)
    }
}

/// The force field of one step, chosen once per step: point forces when any are pending,
/// else nothing when the body force is zero, else the body force alone.
pub(super) enum StepForce<'a, T> {
    None,
    Uniform(Uniform<T>),
    Planes(Planes<'a, T>),
}

impl<'a, T: Real> StepForce<'a, T> {
    pub(super) fn new(forced: bool, fx: &'a [T], fy: &'a [T], n: usize, body: [f64; 2]) -> Self {
        let (bx, by) = (T::from_f64(body[0]), T::from_f64(body[1]));
        if forced {
            Self::Planes(Planes { fx, fy, n, bx, by })
        } else if body == [0.0; 2] {
            Self::None
        } else {
            Self::Uniform(Uniform(bx, by))
        }
    }
}

/// Evaluates `$body` with `$f` bound to the concrete [`ForceField`] of a [`StepForce`]
/// (one monomorphised copy of `$body` per kind of force).
macro_rules! with_force {
    ($force:expr, |$f:ident| $body:expr) => {
        match $force {
            $crate::lattice::kernel::StepForce::None => {
                let $f = &$crate::lattice::kernel::NoForce;
                $body
            }
            $crate::lattice::kernel::StepForce::Uniform($f) => $body,
            $crate::lattice::kernel::StepForce::Planes($f) => $body,
        }
    };
}
pub(super) use with_force;

/// Evaluates `$body` with `$op` bound to the concrete operator of a [`Kernel`] and `$f`
/// to the force field, as [`with_force`] does.
macro_rules! with_kernel {
    ($kernel:expr, $force:expr, |$op:ident, $f:ident| $body:expr) => {
        match $kernel {
            $crate::lattice::kernel::Kernel::Bgk($op) => $crate::lattice::kernel::with_force!($force, |$f| $body),
            $crate::lattice::kernel::Kernel::Trt($op) => $crate::lattice::kernel::with_force!($force, |$f| $body),
            $crate::lattice::kernel::Kernel::Mrt($op) => $crate::lattice::kernel::with_force!($force, |$f| $body),
        }
    };
}
pub(super) use with_kernel;

/// Whether this CPU runs the `*_avx2` copies of the row kernels (compiled with AVX2 and
/// FMA): the one place that decides, so every kernel takes the same path.
#[cfg(target_arch = "x86_64")]
pub(super) fn vector_path() -> bool {
    std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma")
}

/// Off x86-64 there are only the baseline copies.
#[cfg(not(target_arch = "x86_64"))]
pub(super) fn vector_path() -> bool {
    false
}

/// Defines `$name`, the `#[inline(always)]` row function `$base` compiled for AVX2 and
/// FMA (8 f32 / 4 f64 lanes instead of SSE2's 4 / 2, and [`Real::mul_add`] as one
/// instruction instead of a call to libm's `fma`); bit-identical to `$base`.
macro_rules! avx2_copy {
    ($name:ident = $base:ident[$($generics:tt)*]($($arg:ident: $ty:ty),* $(,)?) -> $ret:ty) => {
        #[doc = concat!("[`", stringify!($base), "`] compiled for AVX2 and FMA (bit-identical to it).")]
        #[cfg(target_arch = "x86_64")]
        #[target_feature(enable = "avx2,fma")]
        pub(super) fn $name<$($generics)*>($($arg: $ty),*) -> $ret {
            $base($($arg),*)
        }
    };
}
pub(super) use avx2_copy;

/// `$base(args)`, or its AVX2 copy `$avx2(args)` when `$vector` (the value of
/// [`vector_path`]) is true.
macro_rules! fastest {
    ($vector:expr, $base:ident | $avx2:ident($($arg:expr),* $(,)?)) => {{
        #[cfg(target_arch = "x86_64")]
        let out = if $vector {
            // SAFETY: `$vector` is `vector_path()`: this CPU runs AVX2 and FMA.
            unsafe { $avx2($($arg),*) }
        } else {
            $base($($arg),*)
        };
        #[cfg(not(target_arch = "x86_64"))]
        let out = {
            let _ = $vector;
            $base($($arg),*)
        };
        out
    }};
}
pub(super) use fastest;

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

/// One destination row of the pull scheme: gather, collide, write. Returns false if any
/// source node fails the guard.
#[inline(always)]
pub(super) fn row_kernel<T: Real, C: Collide<T>, F: ForceField<T>>(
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
        (d0[i], d1[i], d2[i], d3[i], d4[i], d5[i], d6[i], d7[i], d8[i]) =
            (g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]);
    }
    ok
}

/// Half of the AA pattern on a canonical state (slot (x, i) holds f*_i(x)): node x reads
/// f*_i(x − c_i) from slot (x − c_i, i), exactly the pull scheme's gather, collides, and
/// writes f*_i(x) to slot (x + c_i, ī) (ī the opposite of i). Slot (x − c_i, i) is
/// slot (x + c_ī, ī): every node reads and writes the same nine slots, and no other node
/// touches them, so the step is in place. `u[i]` is the row of slot direction i that
/// row y's nodes use: row y − c_iy. Returns the row's [`RowBound`] value.
#[inline(always)]
pub(super) fn push_row<T: Real, C: Collide<T>, F: ForceField<T>>(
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
        (a0[i], a3[i], a4[i], a1[i], a2[i], a7[i], a8[i], a5[i], a6[i]) =
            (g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]);
        bound.fold(&g);
    }
    bound.value()
}

/// The other half on a swapped state (slot (x, i) holds f*_ī(x + c_i), the population
/// that streams into x along ī): node x reads its own nine slots, slot ī giving f_i(x),
/// collides, and writes f*_i(x) to its own slot i, leaving a canonical state.
#[inline(always)]
pub(super) fn local_row<T: Real, C: Collide<T>, F: ForceField<T>>(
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
        (s0[x], s1[x], s2[x], s3[x], s4[x], s5[x], s6[x], s7[x], s8[x]) =
            (g[0], g[1], g[2], g[3], g[4], g[5], g[6], g[7], g[8]);
        bound.fold(&g);
    }
    bound.value()
}

avx2_copy!(row_kernel_avx2 = row_kernel[T: Real, C: Collide<T>, F: ForceField<T>](
    src: &[T], dst: &mut [T], n: usize, stride: usize, y: usize, op: &C, force: &F, lim: T,
) -> bool);
avx2_copy!(push_row_avx2 = push_row[T: Real, C: Collide<T>, F: ForceField<T>](
    u: [&mut [T]; 9], n: usize, y: usize, op: &C, force: &F,
) -> T::Bits);
avx2_copy!(local_row_avx2 = local_row[T: Real, C: Collide<T>, F: ForceField<T>](
    row: &mut [T], n: usize, stride: usize, y: usize, op: &C, force: &F,
) -> T::Bits);

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use super::super::layout::row_stride;
    use super::*;

    /// Whether the AVX2 copies can be compared here. On an x86-64 CPU without AVX2 and
    /// FMA this fails the test, unless `ACTIVEFORCE_ALLOW_NO_AVX2=1` allows the skip
    /// (then it says so on stderr): a SIMD test must not pass without checking anything.
    fn avx2_present_or_skip_allowed(test: &str) -> bool {
        if vector_path() {
            return true;
        }
        let why = "this CPU lacks AVX2 or FMA, so the AVX2 copies cannot be compared with the baseline";
        if std::env::var("ACTIVEFORCE_ALLOW_NO_AVX2").as_deref() == Ok("1") {
            eprintln!("{test}: skipped: {why} (ACTIVEFORCE_ALLOW_NO_AVX2=1)");
            return false;
        }
        panic!("{test}: {why}; set ACTIVEFORCE_ALLOW_NO_AVX2=1 to skip this test");
    }

    /// The AVX2 + FMA copy of the row kernels gives the very bits of the baseline copy
    /// (SSE2, `mul_add` through libm): every operator, both precisions, with and without
    /// force, on a row whose length is not a multiple of any vector width.
    #[test]
    fn vector_paths_match_the_baseline_bit_for_bit() {
        fn check<T: Real>() {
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
                    // SAFETY: AVX2 and FMA are present, checked by the caller.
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
        if !avx2_present_or_skip_allowed("vector_paths_match_the_baseline_bit_for_bit") {
            return;
        }
        check::<f32>();
        check::<f64>();
    }
}
