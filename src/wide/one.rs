//! Width 1: a plain `f32` is one lane, so the scalar path is every kernel at width 1, not a second copy. Each
//! method is the IEEE operation it names (`max` and `min` written out with x86's choice of operand).

#![allow(unsafe_code)] // `load_unchecked`, and x86's `cvttss2si`

use std::mem::MaybeUninit;

use super::{F32s, Mask};

/// `v` truncated toward zero to an `i32`, `i32::MIN` for a NaN or a value outside the `i32` range: x86's
/// `cvttss2si`, the definition of [`F32s::to_i32`] at every width.
#[inline(always)]
pub(super) fn trunc_i32(v: f32) -> i32 {
    // `-2³¹` is an `f32`; every `f32` below `2³¹` truncates into the range.
    if (-2_147_483_648.0..2_147_483_648.0).contains(&v) {
        v as i32
    } else {
        i32::MIN
    }
}

impl Mask for bool {
    #[inline(always)]
    fn bits(self) -> u32 {
        u32::from(self)
    }
}

impl F32s for f32 {
    const LANES: usize = 1;
    type Mask = bool;
    type Array = [f32; 1];
    type F64 = f64;
    type I32 = i32;

    #[inline(always)]
    fn splat(v: f32) -> f32 {
        v
    }
    #[inline(always)]
    fn from_array(a: [f32; 1]) -> f32 {
        a[0]
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 1] {
        [self]
    }
    #[inline(always)]
    fn from_slice(s: &[f32]) -> f32 {
        s[0]
    }
    #[inline(always)]
    unsafe fn load_unchecked(buf: &[f32], at: usize) -> f32 {
        debug_assert!(at < buf.len());
        // SAFETY: the caller's promise, `at + 1 <= buf.len()`.
        unsafe { *buf.get_unchecked(at) }
    }
    #[inline(always)]
    fn sqrt(self) -> f32 {
        f32::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: f32) -> f32 {
        if self > o { self } else { o }
    }
    #[inline(always)]
    fn min(self, o: f32) -> f32 {
        if self < o { self } else { o }
    }
    #[inline(always)]
    fn gt(self, o: f32) -> bool {
        self > o
    }
    #[inline(always)]
    fn lt(self, o: f32) -> bool {
        self < o
    }
    #[inline(always)]
    fn not_le(self, o: f32) -> bool {
        // Greater, or unordered (a NaN).
        self.partial_cmp(&o).is_none_or(|c| c.is_gt())
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        self.abs() < f32::INFINITY
    }
    #[inline(always)]
    fn keep(self, m: bool) -> f32 {
        if m { self } else { 0.0 }
    }
    #[inline(always)]
    fn select(m: bool, a: f32, b: f32) -> f32 {
        if m { a } else { b }
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        f64::from(self)
    }
    #[inline(always)]
    fn from_f64(v: f64) -> f32 {
        v as f32
    }
    #[inline(always)]
    fn store_f64(v: f64, out: &mut [MaybeUninit<f64>]) {
        if let Some(d) = out.first_mut() {
            d.write(v);
        }
    }
    #[inline(always)]
    fn to_i32(self) -> i32 {
        #[cfg(target_arch = "x86_64")]
        {
            // `cvttss2si` itself: `trunc_i32` without its range test.
            // SAFETY: SSE is part of every x86-64 CPU.
            unsafe { std::arch::x86_64::_mm_cvtt_ss2si(std::arch::x86_64::_mm_set_ss(self)) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            trunc_i32(self)
        }
    }
    #[inline(always)]
    fn from_i32(v: i32) -> f32 {
        v as f32
    }
    #[inline(always)]
    fn to_bits(self) -> i32 {
        f32::to_bits(self) as i32
    }
    #[inline(always)]
    fn from_bits(v: i32) -> f32 {
        f32::from_bits(v as u32)
    }
}
