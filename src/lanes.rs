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

/// `v[0..8]` in eight lanes (lane `i` is `v[i]`); panics if `v` is shorter.
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn load8(v: &[f32]) -> __m256 {
    let (lo, hi) = (Vec4::from_slice(&v[..4]), Vec4::from_slice(&v[4..8]));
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

    #[target_feature(enable = "avx2")]
    fn round_trip8(v: &[f32]) -> [f32; 8] {
        to_array8(load8(v))
    }

    #[target_feature(enable = "avx512f")]
    fn round_trip16(v: &[f32]) -> [f32; 16] {
        to_array16(load16(v))
    }
}
