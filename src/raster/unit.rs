//! Unit vectors at every lane width, each width the same operations in the same order so that every lane is
//! bit for bit the one-at-a-time value: [`unit()`] and [`unit4`] (a blended normal), [`normalize_or_zero4`]
//! (glam's `normalize_or_zero`), and their eight-lane AVX2 forms.

use glam::{Vec3, Vec3A, Vec4};

/// `v` normalised, or zero when its length is zero (opposite normals cancelling) or not finite: what
/// `normalize_or_zero` does, without moving the float to an integer register for the finiteness test.
#[inline(always)]
pub(crate) fn unit(v: Vec3A) -> Vec3 {
    let d = v.length_squared();
    // NaN fails both comparisons.
    if d > f32::MIN_POSITIVE && d < f32::INFINITY {
        Vec3::from(v * (1.0 / d.sqrt()))
    } else {
        Vec3::ZERO
    }
}

/// [`unit()`] of four vectors in structure-of-arrays form (`[x, y, z]` lanes), lane for lane bit-identical to
/// it: the same `(x·x + y·y) + z·z`, square root, reciprocal and products.
#[inline(always)]
pub(crate) fn unit4([x, y, z]: [Vec4; 3]) -> [Vec4; 3] {
    let d = x * x + y * y + z * z;
    let ok = d.cmpgt(Vec4::splat(f32::MIN_POSITIVE)) & d.cmplt(Vec4::splat(f32::INFINITY));
    let s = Vec4::ONE / d.sqrt();
    [x, y, z].map(|c| Vec4::select(ok, c * s, Vec4::ZERO))
}

/// [`unit4`] of eight vectors in AVX2 lanes, lane for lane its operations.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn unit_lanes8(n: [std::arch::x86_64::__m256; 3]) -> [std::arch::x86_64::__m256; 3] {
    use std::arch::x86_64::*;
    let d = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(n[0], n[0]), _mm256_mul_ps(n[1], n[1])),
        _mm256_mul_ps(n[2], n[2]),
    );
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_GT_OQ>(d, _mm256_set1_ps(f32::MIN_POSITIVE)),
        _mm256_cmp_ps::<_CMP_LT_OQ>(d, _mm256_set1_ps(f32::INFINITY)),
    );
    let scale = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(d));
    n.map(|c| _mm256_and_ps(_mm256_mul_ps(c, scale), ok))
}

/// glam's `Vec3::normalize_or_zero` of four vectors in structure-of-arrays form, lane for lane bit-identical to
/// it: `(x·x + y·y) + z·z`, its square root, the reciprocal, kept where that is finite and positive: four
/// square roots and divisions in one instruction each.
#[inline(always)]
pub(crate) fn normalize_or_zero4([x, y, z]: [Vec4; 3]) -> [Vec4; 3] {
    let rcp = Vec4::ONE / (x * x + y * y + z * z).sqrt();
    // NaN fails both comparisons.
    let ok = rcp.cmplt(Vec4::splat(f32::INFINITY)) & rcp.cmpgt(Vec4::ZERO);
    [x, y, z].map(|c| Vec4::select(ok, c * rcp, Vec4::ZERO))
}

/// [`normalize_or_zero4`] of eight vectors in AVX2 lanes, the same operations (so glam's `normalize_or_zero`
/// lane for lane, bit for bit).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn normalize_or_zero8(
    [x, y, z]: [std::arch::x86_64::__m256; 3],
) -> [std::arch::x86_64::__m256; 3] {
    use std::arch::x86_64::*;
    let d = _mm256_add_ps(
        _mm256_add_ps(_mm256_mul_ps(x, x), _mm256_mul_ps(y, y)),
        _mm256_mul_ps(z, z),
    );
    let rcp = _mm256_div_ps(_mm256_set1_ps(1.0), _mm256_sqrt_ps(d));
    // NaN fails both comparisons; a failed lane is +0, as `Vec4::select(ok, c·rcp, 0)`.
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
        _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()),
    );
    [x, y, z].map(|c| _mm256_and_ps(_mm256_mul_ps(c, rcp), ok))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `normalize_or_zero4` is glam's `normalize_or_zero` lane for lane, bit for bit: ordinary vectors over sixty
    /// decades of length, and the edge cases (zero, subnormal squares, a reciprocal near overflow, squares that
    /// overflow, infinite and NaN components, negative zeros).
    #[test]
    fn normalize_or_zero4_equals_glam_lane_by_lane() {
        let mut vs = vec![
            Vec3::ZERO,
            Vec3::new(1e-25, 0.0, 0.0),
            Vec3::new(1e-20, 2e-21, 0.0),
            Vec3::new(1e-23, 1e-23, 1e-23),
            Vec3::new(f32::MIN_POSITIVE, 0.0, 0.0),
            Vec3::new(3e19, 1.0, 0.0),
            Vec3::new(2e38, 2e38, 0.0),
            Vec3::new(f32::INFINITY, 0.0, 1.0),
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::new(-0.0, -0.0, -1.0),
        ];
        for k in 0..400 {
            let t = k as f32;
            let v = Vec3::new((0.37 * t).sin(), (1.91 * t).cos(), 0.5 * (0.73 * t).sin());
            vs.push(v * 10f32.powi(k % 60 - 30));
        }
        for chunk in vs.chunks(4) {
            let at = |i: usize| chunk[i.min(chunk.len() - 1)];
            let soa = [0, 1, 2].map(|k| Vec4::from_array([0, 1, 2, 3].map(|i| at(i)[k])));
            let got = normalize_or_zero4(soa).map(|v| v.to_array());
            for (k, lanes) in got.iter().enumerate() {
                for (i, v) in lanes.iter().enumerate() {
                    let want = at(i).normalize_or_zero()[k];
                    assert_eq!(v.to_bits(), want.to_bits(), "{:?}", at(i));
                }
            }
        }
    }
}
