//! Four lanes: glam's `Vec4` (an SSE register on x86-64, four `f32` elsewhere), with `max` and `min` given x86's
//! operand choice on every target.

#![allow(unsafe_code)] // `load_unchecked`, and SSE's `max`, `min` and integer conversions

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::mem::MaybeUninit;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

use glam::{BVec4A, DVec4, Mat4, Vec4};

use super::{F32s, Mask};

/// Four `f32` lanes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct F32x4(pub(crate) Vec4);

/// Four `i32` lanes: an SSE2 register on x86-64, an array elsewhere.
#[derive(Debug, Clone, Copy)]
pub(crate) struct I32x4(
    #[cfg(target_arch = "x86_64")] __m128i,
    #[cfg(not(target_arch = "x86_64"))] [i32; 4],
);

/// A mask of four lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct M32x4(BVec4A);

impl Mask for M32x4 {
    #[inline(always)]
    fn bits(self) -> u32 {
        self.0.bitmask()
    }
}

impl BitAnd for M32x4 {
    type Output = M32x4;
    #[inline(always)]
    fn bitand(self, o: M32x4) -> M32x4 {
        M32x4(self.0 & o.0)
    }
}

macro_rules! op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl $tr for F32x4 {
            type Output = F32x4;
            #[inline(always)]
            fn $f(self, o: F32x4) -> F32x4 {
                F32x4(self.0 $op o.0)
            }
        }
    };
}
op!(Add, add, +);
op!(Sub, sub, -);
op!(Mul, mul, *);
op!(Div, div, /);

impl Neg for F32x4 {
    type Output = F32x4;
    #[inline(always)]
    fn neg(self) -> F32x4 {
        F32x4(-self.0)
    }
}

impl F32s for F32x4 {
    const LANES: usize = 4;
    type Mask = M32x4;
    type Array = [f32; 4];
    type F64 = DVec4;
    type I32 = I32x4;

    #[inline(always)]
    fn splat(v: f32) -> F32x4 {
        F32x4(Vec4::splat(v))
    }
    #[inline(always)]
    fn from_array(a: [f32; 4]) -> F32x4 {
        F32x4(Vec4::from_array(a))
    }
    #[inline(always)]
    fn to_array(self) -> [f32; 4] {
        self.0.to_array()
    }
    #[inline(always)]
    fn from_slice(s: &[f32]) -> F32x4 {
        F32x4(Vec4::from_slice(s))
    }
    #[inline(always)]
    unsafe fn load_unchecked(buf: &[f32], at: usize) -> F32x4 {
        debug_assert!(at + 4 <= buf.len());
        // SAFETY: the caller's promise, `at + 4 <= buf.len()`; the read is unaligned.
        F32x4(Vec4::from_array(unsafe {
            buf.as_ptr().add(at).cast::<[f32; 4]>().read_unaligned()
        }))
    }
    #[inline(always)]
    fn sqrt(self) -> F32x4 {
        F32x4(self.0.sqrt())
    }
    #[inline(always)]
    fn max(self, o: F32x4) -> F32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            // `maxps` is `a > b ? a : b`.
            // SAFETY: SSE is part of every x86-64 CPU.
            F32x4(unsafe { std::arch::x86_64::_mm_max_ps(self.0.into(), o.0.into()) }.into())
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            F32x4(Vec4::select(self.0.cmpgt(o.0), self.0, o.0))
        }
    }
    #[inline(always)]
    fn min(self, o: F32x4) -> F32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            // `minps` is `a < b ? a : b`.
            // SAFETY: SSE is part of every x86-64 CPU.
            F32x4(unsafe { std::arch::x86_64::_mm_min_ps(self.0.into(), o.0.into()) }.into())
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            F32x4(Vec4::select(self.0.cmplt(o.0), self.0, o.0))
        }
    }
    #[inline(always)]
    fn gt(self, o: F32x4) -> M32x4 {
        M32x4(self.0.cmpgt(o.0))
    }
    #[inline(always)]
    fn lt(self, o: F32x4) -> M32x4 {
        M32x4(self.0.cmplt(o.0))
    }
    #[inline(always)]
    fn not_le(self, o: F32x4) -> M32x4 {
        M32x4(!self.0.cmple(o.0))
    }
    #[inline(always)]
    fn is_finite(self) -> M32x4 {
        M32x4(self.0.abs().cmplt(Vec4::INFINITY))
    }
    #[inline(always)]
    fn keep(self, m: M32x4) -> F32x4 {
        F32x4(Vec4::select(m.0, self.0, Vec4::ZERO))
    }
    #[inline(always)]
    fn select(m: M32x4, a: F32x4, b: F32x4) -> F32x4 {
        F32x4(Vec4::select(m.0, a.0, b.0))
    }
    #[inline(always)]
    fn to_f64(self) -> DVec4 {
        self.0.as_dvec4()
    }
    #[inline(always)]
    fn from_f64(v: DVec4) -> F32x4 {
        F32x4(v.as_vec4())
    }
    #[inline(always)]
    fn store_f64(v: DVec4, out: &mut [MaybeUninit<f64>]) {
        for (d, v) in out.iter_mut().zip(v.to_array()) {
            d.write(v);
        }
    }
    #[inline(always)]
    fn to_i32(self) -> I32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            // `cvttps2dq`: out of range and NaN give `i32::MIN`, as `to_i32` is defined.
            // SAFETY: SSE2 is part of every x86-64 CPU, as in every method below.
            I32x4(unsafe { _mm_cvttps_epi32(self.0.into()) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            I32x4(self.0.to_array().map(super::one::trunc_i32))
        }
    }
    #[inline(always)]
    fn from_i32(v: I32x4) -> F32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            F32x4(unsafe { _mm_cvtepi32_ps(v.0) }.into())
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            F32x4(Vec4::from_array(v.0.map(|i| i as f32)))
        }
    }
    #[inline(always)]
    fn to_bits(self) -> I32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            I32x4(unsafe { _mm_castps_si128(self.0.into()) })
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            I32x4(self.0.to_array().map(|v| v.to_bits() as i32))
        }
    }
    #[inline(always)]
    fn from_bits(v: I32x4) -> F32x4 {
        #[cfg(target_arch = "x86_64")]
        {
            F32x4(unsafe { _mm_castsi128_ps(v.0) }.into())
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            F32x4(Vec4::from_array(v.0.map(|i| f32::from_bits(i as u32))))
        }
    }

    /// glam's 4×4 transpose (shuffles): the four vectors as a matrix's columns, each record a column of its
    /// transpose.
    #[inline(always)]
    fn store_rows4(v: [F32x4; 4], out: &mut [MaybeUninit<[f32; 4]>]) {
        let t = Mat4::from_cols(v[0].0, v[1].0, v[2].0, v[3].0).transpose();
        let rows = [t.x_axis, t.y_axis, t.z_axis, t.w_axis];
        for (row, t) in out.iter_mut().zip(rows) {
            row.write(t.to_array());
        }
    }
}
