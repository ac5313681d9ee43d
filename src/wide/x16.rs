//! Sixteen lanes: an AVX-512F register on x86-64, the portable arrays elsewhere.
//!
//! This file is `unsafe` code: every method calls AVX-512F intrinsics. They are sound because an [`F32x16`] is
//! only made inside a kernel that [`super::run`] entered through [`enter`] after checking the CPU has AVX-512F;
//! every method is `#[inline(always)]`, so it is compiled into that kernel with the AVX-512 instructions.

#![allow(unsafe_code)]

#[cfg(not(target_arch = "x86_64"))]
pub(crate) type F32x16 = super::portable::F32xN<16>;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx512::enter;

#[cfg(target_arch = "x86_64")]
mod avx512 {
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;
    use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

    use super::super::{F32s, Kernel, Mask};

    /// Sixteen `f32` lanes in an AVX-512 register. Made only inside a kernel entered at sixteen lanes (see the
    /// file's docs).
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct F32x16(__m512);

    /// A mask of sixteen lanes, in a mask register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct M32x16(__mmask16);

    /// Sixteen `i32` lanes in an AVX-512 register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct I32x16(__m512i);

    /// `kernel` at sixteen lanes, compiled for AVX-512F.
    #[target_feature(enable = "avx512f")]
    pub(crate) fn enter<K: Kernel>(kernel: K) -> K::Output {
        kernel.run::<F32x16>()
    }

    impl Mask for M32x16 {
        #[inline(always)]
        fn bits(self) -> u32 {
            u32::from(self.0)
        }
    }

    impl BitAnd for M32x16 {
        type Output = M32x16;
        #[inline(always)]
        fn bitand(self, o: M32x16) -> M32x16 {
            M32x16(self.0 & o.0)
        }
    }

    /// `f64` lanes: the two halves of sixteen.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct F64x16([__m512d; 2]);

    impl Mul for F64x16 {
        type Output = F64x16;
        #[inline(always)]
        fn mul(self, o: F64x16) -> F64x16 {
            let [a, b] = self.0;
            let [c, d] = o.0;
            // SAFETY: made only where the CPU has AVX-512F (see the file's docs), as every call below.
            unsafe { F64x16([_mm512_mul_pd(a, c), _mm512_mul_pd(b, d)]) }
        }
    }

    impl Div for F64x16 {
        type Output = F64x16;
        #[inline(always)]
        fn div(self, o: F64x16) -> F64x16 {
            let [a, b] = self.0;
            let [c, d] = o.0;
            unsafe { F64x16([_mm512_div_pd(a, c), _mm512_div_pd(b, d)]) }
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $i:ident) => {
            impl $tr for F32x16 {
                type Output = F32x16;
                #[inline(always)]
                fn $f(self, o: F32x16) -> F32x16 {
                    F32x16(unsafe { $i(self.0, o.0) })
                }
            }
        };
    }
    op!(Add, add, _mm512_add_ps);
    op!(Sub, sub, _mm512_sub_ps);
    op!(Mul, mul, _mm512_mul_ps);
    op!(Div, div, _mm512_div_ps);

    impl Neg for F32x16 {
        type Output = F32x16;
        #[inline(always)]
        fn neg(self) -> F32x16 {
            // The sign bit flipped in the integer domain (`xor_ps` would need AVX-512DQ).
            unsafe {
                let sign = _mm512_set1_epi32(i32::MIN);
                F32x16(_mm512_castsi512_ps(_mm512_xor_si512(
                    _mm512_castps_si512(self.0),
                    sign,
                )))
            }
        }
    }

    impl F32s for F32x16 {
        const LANES: usize = 16;
        type Mask = M32x16;
        type Array = [f32; 16];
        type F64 = F64x16;
        type I32 = I32x16;

        #[inline(always)]
        fn splat(v: f32) -> F32x16 {
            F32x16(unsafe { _mm512_set1_ps(v) })
        }
        #[inline(always)]
        fn from_array(a: [f32; 16]) -> F32x16 {
            F32x16(unsafe { _mm512_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f32; 16] {
            let mut a = [0.0; 16];
            unsafe { _mm512_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_slice(s: &[f32]) -> F32x16 {
            let s = &s[..16];
            F32x16(unsafe { _mm512_loadu_ps(s.as_ptr()) })
        }
        #[inline(always)]
        unsafe fn load_unchecked(buf: &[f32], at: usize) -> F32x16 {
            debug_assert!(at + 16 <= buf.len());
            // SAFETY: the caller's promise, `at + 16 <= buf.len()`; the load is unaligned.
            F32x16(unsafe { _mm512_loadu_ps(buf.as_ptr().add(at)) })
        }
        #[inline(always)]
        fn sqrt(self) -> F32x16 {
            F32x16(unsafe { _mm512_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn max(self, o: F32x16) -> F32x16 {
            F32x16(unsafe { _mm512_max_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn min(self, o: F32x16) -> F32x16 {
            F32x16(unsafe { _mm512_min_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn gt(self, o: F32x16) -> M32x16 {
            M32x16(unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn lt(self, o: F32x16) -> M32x16 {
            M32x16(unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn not_le(self, o: F32x16) -> M32x16 {
            M32x16(unsafe { _mm512_cmp_ps_mask::<_CMP_NLE_UQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn is_finite(self) -> M32x16 {
            let inf = unsafe { _mm512_set1_ps(f32::INFINITY) };
            M32x16(unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(_mm512_abs_ps(self.0), inf) })
        }
        #[inline(always)]
        fn keep(self, m: M32x16) -> F32x16 {
            F32x16(unsafe { _mm512_maskz_mov_ps(m.0, self.0) })
        }
        #[inline(always)]
        fn select(m: M32x16, a: F32x16, b: F32x16) -> F32x16 {
            F32x16(unsafe { _mm512_mask_blend_ps(m.0, b.0, a.0) })
        }
        #[inline(always)]
        fn to_f64(self) -> F64x16 {
            unsafe {
                let hi = _mm512_extractf64x4_pd::<1>(_mm512_castps_pd(self.0));
                F64x16([
                    _mm512_cvtps_pd(_mm512_castps512_ps256(self.0)),
                    _mm512_cvtps_pd(_mm256_castpd_ps(hi)),
                ])
            }
        }
        #[inline(always)]
        fn from_f64(v: F64x16) -> F32x16 {
            let [lo, hi] = v.0;
            unsafe {
                // The two halves of eight `f32`, joined as two halves of four `f64`-sized lanes.
                let (lo, hi) = (_mm512_cvtpd_ps(lo), _mm512_cvtpd_ps(hi));
                let lo = _mm512_castpd256_pd512(_mm256_castps_pd(lo));
                F32x16(_mm512_castpd_ps(_mm512_insertf64x4::<1>(
                    lo,
                    _mm256_castps_pd(hi),
                )))
            }
        }
        #[inline(always)]
        fn store_f64(v: F64x16, out: &mut [MaybeUninit<f64>]) {
            let [lo, hi] = v.0;
            let mut a = [0.0; 16];
            unsafe {
                _mm512_storeu_pd(a.as_mut_ptr(), lo);
                _mm512_storeu_pd(a.as_mut_ptr().add(8), hi);
            }
            for (d, v) in out.iter_mut().zip(a) {
                d.write(v);
            }
        }
        #[inline(always)]
        fn to_i32(self) -> I32x16 {
            // `cvttps2dq`: out of range and NaN give `i32::MIN`, as `to_i32` is defined.
            I32x16(unsafe { _mm512_cvttps_epi32(self.0) })
        }
        #[inline(always)]
        fn from_i32(v: I32x16) -> F32x16 {
            F32x16(unsafe { _mm512_cvtepi32_ps(v.0) })
        }
        #[inline(always)]
        fn to_bits(self) -> I32x16 {
            I32x16(unsafe { _mm512_castps_si512(self.0) })
        }
        #[inline(always)]
        fn from_bits(v: I32x16) -> F32x16 {
            F32x16(unsafe { _mm512_castsi512_ps(v.0) })
        }
    }
}
