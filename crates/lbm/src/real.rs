//! The floating-point type of the populations: `f32` or `f64`.
//!
//! A minimal trait rather than `num-traits`: the kernel needs only arithmetic, a few
//! constants and conversion to and from `f64`, and a local trait keeps the dependency
//! tree of a physics crate empty of numerics crates.

use std::fmt::Debug;
use std::ops::{Add, AddAssign, Div, Mul, Neg, Sub};

/// A float the lattice can store populations in.
pub trait Real:
    Copy
    + Send
    + Sync
    + Debug
    + Default
    + PartialOrd
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + AddAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// Name used in tables and benchmark ids (`f32`, `f64`).
    const NAME: &'static str;
    /// Bytes per value.
    const BYTES: usize;
    /// Rounds an `f64` to this type.
    fn from_f64(v: f64) -> Self;
    /// Widens to `f64`.
    fn to_f64(self) -> f64;
    /// Absolute value.
    fn abs(self) -> Self;
    /// self·a + b with one rounding (a fused multiply-add: one instruction where the
    /// CPU has FMA and the calling code is compiled for it, libm's `fma` otherwise; the
    /// value is the same either way).
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// A signed integer of the same width.
    type Bits: Copy + Ord + Send + Sync + Debug + Default;
    /// The bit pattern as that integer. For values with the sign bit clear (|v|, NaN
    /// included) it orders like the value, with NaN above +∞: an integer max then finds
    /// the largest |v| and keeps any NaN, and it vectorises where a float max would not.
    fn to_ordered_bits(self) -> Self::Bits;
    /// Inverse of [`Real::to_ordered_bits`].
    fn from_ordered_bits(bits: Self::Bits) -> Self;
}

impl Real for f32 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f32";
    const BYTES: usize = 4;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f32::abs(self)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f32::mul_add(self, a, b)
    }
    type Bits = i32;
    #[inline(always)]
    fn to_ordered_bits(self) -> i32 {
        self.to_bits() as i32
    }
    #[inline(always)]
    fn from_ordered_bits(bits: i32) -> Self {
        f32::from_bits(bits as u32)
    }
}

impl Real for f64 {
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const NAME: &'static str = "f64";
    const BYTES: usize = 8;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn mul_add(self, a: Self, b: Self) -> Self {
        f64::mul_add(self, a, b)
    }
    type Bits = i64;
    #[inline(always)]
    fn to_ordered_bits(self) -> i64 {
        self.to_bits() as i64
    }
    #[inline(always)]
    fn from_ordered_bits(bits: i64) -> Self {
        f64::from_bits(bits as u64)
    }
}
