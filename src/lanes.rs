//! Safe moves between `f32` slices or arrays and the AVX2 (eight-lane) and AVX-512 (sixteen-lane) registers,
//! for the kernels that light eight or sixteen pixels at once (`shade.rs`, `raster/bands.rs`).
//!
//! Every lane goes through a bounds-checked slice and glam's four-lane `Vec4` (an SSE register), so those
//! kernels need no `unsafe` pointer loads or stores; the few extra inserts and extracts cost next to nothing
//! beside the lighting. Each function carries its instruction set as a target feature: it can only be called
//! from code compiled for that set (which the run-time check before the kernel's call guarantees), where it is
//! inlined.

use std::arch::x86_64::*;

use glam::Vec4;

/// `v` in eight lanes (lane `i` is `v[i]`). An array, not a slice: a slice costs a length check per half.
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn load8(v: &[f32; 8]) -> __m256 {
    let (lo, hi) = (Vec4::from_slice(&v[..4]), Vec4::from_slice(&v[4..]));
    _mm256_set_m128(hi.into(), lo.into())
}

/// The eight lanes of `v` in order.
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn to_array8(v: __m256) -> [f32; 8] {
    let lo = Vec4::from(_mm256_castps256_ps128(v)).to_array();
    let hi = Vec4::from(_mm256_extractf128_ps::<1>(v)).to_array();
    std::array::from_fn(|i| if i < 4 { lo[i] } else { hi[i - 4] })
}

/// Writes eight pixels `out[0..8]` from their channels in lanes (`rgb[0]` the eight reds, `rgb[1]` the greens,
/// `rgb[2]` the blues): one permute per channel and two blends per 256-bit third of the 24 values, instead of
/// eight scattered three-value pixel stores. Panics if `out` is shorter.
///
/// The interleaved thirds are `r0 g0 b0 r1 g1 b1 r2 g2 | b2 r3 g3 b3 r4 g4 b4 r5 | g5 b5 r6 g6 b6 r7 g7 b7`.
/// Each channel's lanes land on distinct positions across the three (red on 0, 3, 6 of the first, 1, 4, 7 of
/// the second and 2, 5 of the third), so one permute puts every red where some third needs it.
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn store_rgb8(out: &mut [[f32; 3]], rgb: [__m256; 3]) {
    let out = out[..8].as_flattened_mut();
    let r = _mm256_permutevar8x32_ps(rgb[0], _mm256_setr_epi32(0, 3, 6, 1, 4, 7, 2, 5));
    let g = _mm256_permutevar8x32_ps(rgb[1], _mm256_setr_epi32(5, 0, 3, 6, 1, 4, 7, 2));
    let b = _mm256_permutevar8x32_ps(rgb[2], _mm256_setr_epi32(2, 5, 0, 3, 6, 1, 4, 7));
    // `blend_ps::<M>(a, c)` takes lane `i` from `c` where bit `i` of `M` is set.
    let thirds = [
        _mm256_blend_ps::<0b0010_0100>(_mm256_blend_ps::<0b1001_0010>(r, g), b),
        _mm256_blend_ps::<0b0010_0100>(_mm256_blend_ps::<0b0100_1001>(r, b), g),
        _mm256_blend_ps::<0b1001_0010>(_mm256_blend_ps::<0b0100_1001>(r, g), b),
    ];
    for (k, t) in thirds.into_iter().enumerate() {
        Vec4::from(_mm256_castps256_ps128(t)).write_to_slice(&mut out[8 * k..8 * k + 4]);
        Vec4::from(_mm256_extractf128_ps::<1>(t)).write_to_slice(&mut out[8 * k + 4..8 * k + 8]);
    }
}

/// `v[0..16]` in sixteen lanes (lane `i` is `v[i]`); panics if `v` is shorter.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn load16(v: &[f32]) -> __m512 {
    let q = |k: usize| -> __m128 { Vec4::from_slice(&v[4 * k..4 * k + 4]).into() };
    let r = _mm512_castps128_ps512(q(0));
    let r = _mm512_insertf32x4::<1>(r, q(1));
    let r = _mm512_insertf32x4::<2>(r, q(2));
    _mm512_insertf32x4::<3>(r, q(3))
}

/// The sixteen lanes of `v` in order.
#[target_feature(enable = "avx512f")]
#[inline]
pub(crate) fn to_array16(v: __m512) -> [f32; 16] {
    let q = [
        Vec4::from(_mm512_castps512_ps128(v)).to_array(),
        Vec4::from(_mm512_extractf32x4_ps::<1>(v)).to_array(),
        Vec4::from(_mm512_extractf32x4_ps::<2>(v)).to_array(),
        Vec4::from(_mm512_extractf32x4_ps::<3>(v)).to_array(),
    ];
    std::array::from_fn(|i| q[i / 4][i % 4])
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Loads and stores keep every lane in its place, in both widths (where the CPU has them).
    #[test]
    fn lanes_round_trip_in_order() {
        let v: Vec<f32> = (0..20).map(|i| i as f32 * 1.5 - 3.0).collect();
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            #[allow(unsafe_code)]
            let got = unsafe { round_trip8(&v[3..]) };
            assert_eq!(got, std::array::from_fn(|i| v[3 + i]));
        }
        if std::arch::is_x86_feature_detected!("avx512f") {
            // SAFETY: the CPU has AVX-512F, checked just above.
            #[allow(unsafe_code)]
            let got = unsafe { round_trip16(&v[2..]) };
            assert_eq!(got, std::array::from_fn(|i| v[2 + i]));
        }
    }

    /// The eight interleaved pixels are the lanes' channels, each in its place.
    #[test]
    fn rgb_lanes_interleave_in_order() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let c: [Vec<f32>; 3] =
            std::array::from_fn(|k| (0..8).map(|i| (10 * k + i) as f32).collect());
        let mut out = [[-1.0f32; 3]; 9];
        // SAFETY: the CPU has AVX2, checked just above.
        #[allow(unsafe_code)]
        unsafe {
            interleave8(&mut out, &c)
        };
        for (i, px) in out[..8].iter().enumerate() {
            assert_eq!(*px, [c[0][i], c[1][i], c[2][i]], "pixel {i}");
        }
        assert_eq!(out[8], [-1.0; 3], "the ninth pixel is not written");
    }

    #[target_feature(enable = "avx2")]
    fn interleave8(out: &mut [[f32; 3]], c: &[Vec<f32>; 3]) {
        store_rgb8(out, c.each_ref().map(|v| load8(v[..8].try_into().unwrap())));
    }

    #[target_feature(enable = "avx2")]
    fn round_trip8(v: &[f32]) -> [f32; 8] {
        to_array8(load8(v[..8].try_into().unwrap()))
    }

    #[target_feature(enable = "avx512f")]
    fn round_trip16(v: &[f32]) -> [f32; 16] {
        to_array16(load16(v))
    }
}
