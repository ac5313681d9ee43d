//! Eight lanes: an AVX2 register on x86-64, the portable arrays elsewhere.
//!
//! This file is `unsafe` code: every method calls AVX intrinsics. They are sound because an [`F32x8`] is only
//! made inside a kernel that [`super::run`] entered through [`enter`] after checking the CPU has AVX2 (the type
//! is the crate's, and nothing else makes one); every method is `#[inline(always)]`, so it is compiled into
//! that kernel with the AVX2 instructions.

#![allow(unsafe_code)]

#[cfg(not(target_arch = "x86_64"))]
pub(crate) type F32x8 = super::portable::F32xN<8>;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx2::enter;

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;
    use std::mem::MaybeUninit;
    use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

    use super::super::{F32s, Kernel, Mask};

    /// Eight `f32` lanes in an AVX2 register. Made only inside a kernel entered at eight lanes (see the file's
    /// docs).
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct F32x8(__m256);

    /// A mask of eight lanes (all bits set or clear per lane).
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct M32x8(__m256);

    /// Eight `i32` lanes in an AVX2 register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct I32x8(__m256i);

    /// `kernel` at eight lanes, compiled for AVX2.
    #[target_feature(enable = "avx2")]
    pub(crate) fn enter<K: Kernel>(kernel: K) -> K::Output {
        kernel.run::<F32x8>()
    }

    impl Mask for M32x8 {
        #[inline(always)]
        fn bits(self) -> u32 {
            // SAFETY: made only where the CPU has AVX2 (see the file's docs), as every call below.
            unsafe { _mm256_movemask_ps(self.0) as u32 }
        }
    }

    impl BitAnd for M32x8 {
        type Output = M32x8;
        #[inline(always)]
        fn bitand(self, o: M32x8) -> M32x8 {
            M32x8(unsafe { _mm256_and_ps(self.0, o.0) })
        }
    }

    /// `f64` lanes: the two halves of eight.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct F64x8([__m256d; 2]);

    impl Mul for F64x8 {
        type Output = F64x8;
        #[inline(always)]
        fn mul(self, o: F64x8) -> F64x8 {
            let [a, b] = self.0;
            let [c, d] = o.0;
            unsafe { F64x8([_mm256_mul_pd(a, c), _mm256_mul_pd(b, d)]) }
        }
    }

    impl Div for F64x8 {
        type Output = F64x8;
        #[inline(always)]
        fn div(self, o: F64x8) -> F64x8 {
            let [a, b] = self.0;
            let [c, d] = o.0;
            unsafe { F64x8([_mm256_div_pd(a, c), _mm256_div_pd(b, d)]) }
        }
    }

    macro_rules! op {
        ($tr:ident, $f:ident, $i:ident) => {
            impl $tr for F32x8 {
                type Output = F32x8;
                #[inline(always)]
                fn $f(self, o: F32x8) -> F32x8 {
                    F32x8(unsafe { $i(self.0, o.0) })
                }
            }
        };
    }
    op!(Add, add, _mm256_add_ps);
    op!(Sub, sub, _mm256_sub_ps);
    op!(Mul, mul, _mm256_mul_ps);
    op!(Div, div, _mm256_div_ps);

    impl Neg for F32x8 {
        type Output = F32x8;
        #[inline(always)]
        fn neg(self) -> F32x8 {
            F32x8(unsafe { _mm256_xor_ps(self.0, _mm256_set1_ps(-0.0)) })
        }
    }

    /// The even 64-bit halves of `a` and `b`, interleaved (`unpacklo_pd` on `f32` pairs). A function, not a
    /// closure, so that it is always inlined into the AVX2 caller.
    #[inline(always)]
    fn unpack_lo64(a: __m256, b: __m256) -> __m256 {
        unsafe { _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(a), _mm256_castps_pd(b))) }
    }

    /// The odd 64-bit halves of `a` and `b`, interleaved (`unpackhi_pd` on `f32` pairs).
    #[inline(always)]
    fn unpack_hi64(a: __m256, b: __m256) -> __m256 {
        unsafe { _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(a), _mm256_castps_pd(b))) }
    }

    impl F32s for F32x8 {
        const LANES: usize = 8;
        type Mask = M32x8;
        type Array = [f32; 8];
        type F64 = F64x8;
        type I32 = I32x8;

        #[inline(always)]
        fn splat(v: f32) -> F32x8 {
            F32x8(unsafe { _mm256_set1_ps(v) })
        }
        #[inline(always)]
        fn from_array(a: [f32; 8]) -> F32x8 {
            F32x8(unsafe { _mm256_loadu_ps(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f32; 8] {
            let mut a = [0.0; 8];
            unsafe { _mm256_storeu_ps(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn from_slice(s: &[f32]) -> F32x8 {
            let s = &s[..8];
            F32x8(unsafe { _mm256_loadu_ps(s.as_ptr()) })
        }
        #[inline(always)]
        unsafe fn load_unchecked(buf: &[f32], at: usize) -> F32x8 {
            debug_assert!(at + 8 <= buf.len());
            // SAFETY: the caller's promise, `at + 8 <= buf.len()`; the load is unaligned.
            F32x8(unsafe { _mm256_loadu_ps(buf.as_ptr().add(at)) })
        }
        #[inline(always)]
        fn sqrt(self) -> F32x8 {
            F32x8(unsafe { _mm256_sqrt_ps(self.0) })
        }
        #[inline(always)]
        fn max(self, o: F32x8) -> F32x8 {
            F32x8(unsafe { _mm256_max_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn min(self, o: F32x8) -> F32x8 {
            F32x8(unsafe { _mm256_min_ps(self.0, o.0) })
        }
        #[inline(always)]
        fn gt(self, o: F32x8) -> M32x8 {
            M32x8(unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn lt(self, o: F32x8) -> M32x8 {
            M32x8(unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn not_le(self, o: F32x8) -> M32x8 {
            M32x8(unsafe { _mm256_cmp_ps::<_CMP_NLE_UQ>(self.0, o.0) })
        }
        #[inline(always)]
        fn is_finite(self) -> M32x8 {
            unsafe {
                let magnitude = _mm256_andnot_ps(_mm256_set1_ps(-0.0), self.0);
                M32x8(_mm256_cmp_ps::<_CMP_LT_OQ>(
                    magnitude,
                    _mm256_set1_ps(f32::INFINITY),
                ))
            }
        }
        #[inline(always)]
        fn keep(self, m: M32x8) -> F32x8 {
            F32x8(unsafe { _mm256_and_ps(self.0, m.0) })
        }
        #[inline(always)]
        fn select(m: M32x8, a: F32x8, b: F32x8) -> F32x8 {
            F32x8(unsafe { _mm256_blendv_ps(b.0, a.0, m.0) })
        }
        #[inline(always)]
        fn to_f64(self) -> F64x8 {
            unsafe {
                F64x8([
                    _mm256_cvtps_pd(_mm256_castps256_ps128(self.0)),
                    _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(self.0)),
                ])
            }
        }
        #[inline(always)]
        fn from_f64(v: F64x8) -> F32x8 {
            let [lo, hi] = v.0;
            F32x8(unsafe { _mm256_set_m128(_mm256_cvtpd_ps(hi), _mm256_cvtpd_ps(lo)) })
        }
        #[inline(always)]
        fn store_f64(v: F64x8, out: &mut [MaybeUninit<f64>]) {
            if out.len() < 8 {
                let mut a = [0.0; 8];
                let [lo, hi] = v.0;
                unsafe {
                    _mm256_storeu_pd(a.as_mut_ptr(), lo);
                    _mm256_storeu_pd(a.as_mut_ptr().add(4), hi);
                }
                for (d, v) in out.iter_mut().zip(a) {
                    d.write(v);
                }
                return;
            }
            let [lo, hi] = v.0;
            // `out` holds at least eight values (checked above).
            let p = out.as_mut_ptr().cast::<f64>();
            unsafe {
                _mm256_storeu_pd(p, lo);
                _mm256_storeu_pd(p.add(4), hi);
            }
        }
        #[inline(always)]
        fn to_i32(self) -> I32x8 {
            // `cvttps2dq`: out of range and NaN give `i32::MIN`, as `to_i32` is defined.
            I32x8(unsafe { _mm256_cvttps_epi32(self.0) })
        }
        #[inline(always)]
        fn from_i32(v: I32x8) -> F32x8 {
            F32x8(unsafe { _mm256_cvtepi32_ps(v.0) })
        }
        #[inline(always)]
        fn to_bits(self) -> I32x8 {
            I32x8(unsafe { _mm256_castps_si256(self.0) })
        }
        #[inline(always)]
        fn from_bits(v: I32x8) -> F32x8 {
            F32x8(unsafe { _mm256_castsi256_ps(v.0) })
        }

        /// Three loads and, per vector, two blends and a permute: the inverse of [`F32s::store_rgb`]'s
        /// shuffles (channel `k` of record `i` is value `3i + k` of the 24, so the first channel's lanes lie on
        /// 0, 3, 6 of the first third, 1, 4, 7 of the second and 2, 5 of the third).
        #[inline(always)]
        fn load_rows3(s: &[[f32; 3]]) -> [F32x8; 3] {
            let s = s[..8].as_flattened();
            unsafe {
                // `s` holds the 24 values (sliced above).
                let p = s.as_ptr();
                let t = [
                    _mm256_loadu_ps(p),
                    _mm256_loadu_ps(p.add(8)),
                    _mm256_loadu_ps(p.add(16)),
                ];
                // `blend_ps::<M>(a, c)` takes lane `i` from `c` where bit `i` of `M` is set.
                let x = _mm256_blend_ps::<0b0010_0100>(
                    _mm256_blend_ps::<0b1001_0010>(t[0], t[1]),
                    t[2],
                );
                let y = _mm256_blend_ps::<0b0100_1001>(
                    _mm256_blend_ps::<0b0010_0100>(t[0], t[1]),
                    t[2],
                );
                let z = _mm256_blend_ps::<0b1001_0010>(
                    _mm256_blend_ps::<0b0100_1001>(t[0], t[1]),
                    t[2],
                );
                [
                    F32x8(_mm256_permutevar8x32_ps(
                        x,
                        _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5),
                    )),
                    F32x8(_mm256_permutevar8x32_ps(
                        y,
                        _mm256_setr_epi32(1, 4, 7, 2, 5, 0, 3, 6),
                    )),
                    F32x8(_mm256_permutevar8x32_ps(
                        z,
                        _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7),
                    )),
                ]
            }
        }

        /// Two rounds of unpacks, then each 128-bit half stored as one record: rows `l` and `l + 4` come out
        /// of the same vector.
        #[inline(always)]
        fn store_rows4(v: [F32x8; 4], out: &mut [MaybeUninit<[f32; 4]>]) {
            if out.len() < 8 {
                let v = v.map(F32x8::to_array);
                for (i, row) in out.iter_mut().enumerate() {
                    row.write([v[0][i], v[1][i], v[2][i], v[3][i]]);
                }
                return;
            }
            unsafe {
                let (t0, t1) = (
                    _mm256_unpacklo_ps(v[0].0, v[1].0),
                    _mm256_unpacklo_ps(v[2].0, v[3].0),
                );
                let (t2, t3) = (
                    _mm256_unpackhi_ps(v[0].0, v[1].0),
                    _mm256_unpackhi_ps(v[2].0, v[3].0),
                );
                // Rows (0, 4), (1, 5), (2, 6), (3, 7) in the two halves.
                let rows = [
                    unpack_lo64(t0, t1),
                    unpack_hi64(t0, t1),
                    unpack_lo64(t2, t3),
                    unpack_hi64(t2, t3),
                ];
                // `out` holds at least eight records (checked above), 16 bytes each.
                let p = out.as_mut_ptr().cast::<f32>();
                for (l, r) in rows.into_iter().enumerate() {
                    _mm_storeu_ps(p.add(4 * l), _mm256_castps256_ps128(r));
                    _mm_storeu_ps(p.add(4 * (l + 4)), _mm256_extractf128_ps::<1>(r));
                }
            }
        }

        /// One permute per channel and two blends per 256-bit third of the 24 values, instead of eight
        /// scattered three-value stores. The interleaved thirds are `r0 g0 b0 r1 g1 b1 r2 g2 | b2 r3 g3 b3 r4 g4
        /// b4 r5 | g5 b5 r6 g6 b6 r7 g7 b7`: each channel's lanes land on distinct positions across the three
        /// (red on 0, 3, 6 of the first, 1, 4, 7 of the second and 2, 5 of the third), so one permute puts every
        /// red where some third needs it.
        #[inline(always)]
        fn store_rgb(rgb: [F32x8; 3], out: &mut [[f32; 3]]) {
            if out.len() < 8 {
                let (r, g, b) = (rgb[0].to_array(), rgb[1].to_array(), rgb[2].to_array());
                for (i, px) in out.iter_mut().enumerate() {
                    *px = [r[i], g[i], b[i]];
                }
                return;
            }
            let out = out[..8].as_flattened_mut();
            unsafe {
                let r =
                    _mm256_permutevar8x32_ps(rgb[0].0, _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
                let g =
                    _mm256_permutevar8x32_ps(rgb[1].0, _mm256_setr_epi32(5, 0, 3, 6, 1, 4, 7, 2));
                let b =
                    _mm256_permutevar8x32_ps(rgb[2].0, _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
                // `blend_ps::<M>(a, c)` takes lane `i` from `c` where bit `i` of `M` is set.
                let thirds = [
                    _mm256_blend_ps::<0b0010_0100>(_mm256_blend_ps::<0b1001_0010>(r, g), b),
                    _mm256_blend_ps::<0b0010_0100>(_mm256_blend_ps::<0b0100_1001>(r, b), g),
                    _mm256_blend_ps::<0b1001_0010>(_mm256_blend_ps::<0b0100_1001>(r, g), b),
                ];
                // `out` holds the 24 values (sliced above).
                for (k, t) in thirds.into_iter().enumerate() {
                    _mm256_storeu_ps(out.as_mut_ptr().add(8 * k), t);
                }
            }
        }
    }
}
