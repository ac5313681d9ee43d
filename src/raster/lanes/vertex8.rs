//! The vertex stage eight vertices at a time (x86-64 with AVX2): the transform, the outcode, the divides and the
//! snap of `vertex.rs` (`projected.rs`'s `Projected::new`) in SIMD lanes, with the same float operations in the
//! same order, so every output is bit for bit the scalar stage's.
//!
//! Positions are loaded three floats at a time and transposed into lanes; the results are transposed back
//! and stored as whole [`Head`]s and positions.
//!
//! This file is `unsafe` code: the AVX2 intrinsics and the stores into the stage's output buffers, each
//! exactly eight elements long.

#![allow(unsafe_code)]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;
use std::mem::MaybeUninit;

use glam::{Mat4, Vec4};

#[cfg(target_arch = "x86_64")]
use crate::raster::clip::{CLIP_MASK, GUARD_BAND, INVALID, VIEW, W_MIN};
#[cfg(target_arch = "x86_64")]
use crate::raster::coverage::{MAX_COORD, SUBPIXEL_BITS};
use crate::raster::projected::Head;

/// Projects the eight positions `p` by `m` for a `width`×`height` image into `head`, `depth` and `pos` (eight
/// each), as `Projected::new(m * p.extend(1.0), width, height)` does one at a time.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
pub(crate) unsafe fn project8(
    m: &Mat4,
    p: &[[f32; 3]; 8],
    (width, height): (f32, f32),
    head: &mut [MaybeUninit<Head>; 8],
    depth: &mut [MaybeUninit<f64>; 8],
    pos: &mut [MaybeUninit<Vec4>; 8],
) {
    // SAFETY: AVX2 is present (the caller's promise); every load reads inside `p`, every store writes inside
    // the eight-element output arrays, whose element types are plain data (any bit pattern written whole).
    unsafe {
        let [x, y, z] = load_xyz8(p);
        let col = |c: Vec4| c.to_array().map(|v| _mm256_set1_ps(v));
        let (c0, c1, c2, c3) = (col(m.x_axis), col(m.y_axis), col(m.z_axis), col(m.w_axis));
        // glam's `Mat4 * Vec4`: `((x_axis·x + y_axis·y) + z_axis·z) + w_axis·w`, with `w = 1`.
        let row = |r: usize| {
            let s = _mm256_add_ps(_mm256_mul_ps(c0[r], x), _mm256_mul_ps(c1[r], y));
            _mm256_add_ps(
                _mm256_add_ps(s, _mm256_mul_ps(c2[r], z)),
                _mm256_mul_ps(c3[r], _mm256_set1_ps(1.0)),
            )
        };
        let (hx, hy, hz, hw) = (row(0), row(1), row(2), row(3));

        // `clip::outcode`: `!(d >= 0)` per plane, from the same differences.
        let zero = _mm256_setzero_ps();
        let out = |d: __m256| _mm256_castps_si256(_mm256_cmp_ps::<_CMP_NGE_UQ>(d, zero));
        let gw = _mm256_mul_ps(_mm256_set1_ps(GUARD_BAND), hw);
        let neg = |v: __m256| _mm256_xor_ps(v, _mm256_set1_ps(-0.0));
        let (wg, hg) = (width + GUARD_BAND, height + GUARD_BAND);
        let planes = [
            _mm256_sub_ps(hz, zero),
            _mm256_sub_ps(hw, hz),
            _mm256_sub_ps(hw, _mm256_set1_ps(W_MIN)),
            _mm256_sub_ps(hx, neg(gw)),
            _mm256_sub_ps(
                _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(wg), hw), zero),
                hx,
            ),
            _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(zero, hw), hy), neg(gw)),
            _mm256_sub_ps(
                _mm256_add_ps(_mm256_mul_ps(_mm256_set1_ps(hg), hw), zero),
                hy,
            ),
            _mm256_sub_ps(_mm256_add_ps(_mm256_mul_ps(zero, hw), hx), zero),
            _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(width), hw), hx),
            _mm256_sub_ps(hy, zero),
            _mm256_sub_ps(_mm256_mul_ps(_mm256_set1_ps(height), hw), hy),
        ];
        const _: () = assert!(VIEW.trailing_zeros() == 7);
        let mut code = _mm256_setzero_si256();
        for (bit, d) in planes.into_iter().enumerate() {
            code = _mm256_or_si256(code, _mm256_and_si256(out(d), _mm256_set1_epi32(1 << bit)));
        }
        // Non-finite: `INVALID` alone.
        let exp = _mm256_set1_epi32(0x7f80_0000);
        let finite = |v: __m256| {
            let e = _mm256_and_si256(_mm256_castps_si256(v), exp);
            _mm256_xor_si256(_mm256_cmpeq_epi32(e, exp), _mm256_set1_epi32(-1))
        };
        let valid = _mm256_and_si256(
            _mm256_and_si256(finite(hx), finite(hy)),
            _mm256_and_si256(finite(hz), finite(hw)),
        );
        code = _mm256_blendv_epi8(_mm256_set1_epi32(i32::from(INVALID)), code, valid);
        // Inside every clip plane (and valid): the divides and the snap; zeros elsewhere.
        let inside = _mm256_cmpeq_epi32(
            _mm256_and_si256(code, _mm256_set1_epi32(i32::from(CLIP_MASK | INVALID))),
            _mm256_setzero_si256(),
        );
        let snap = |v: __m256| {
            let c = _mm256_min_ps(
                _mm256_max_ps(v, _mm256_set1_ps(-MAX_COORD)),
                _mm256_set1_ps(MAX_COORD),
            );
            let one = f64::from(1u32 << SUBPIXEL_BITS);
            let half = |h: __m256d| {
                let r = _mm256_mul_pd(h, _mm256_set1_pd(one));
                let sign = _mm256_and_pd(r, _mm256_set1_pd(-0.0));
                let round = _mm256_or_pd(_mm256_set1_pd(0.5), sign);
                _mm256_cvttpd_epi32(_mm256_add_pd(r, round))
            };
            let lo = half(_mm256_cvtps_pd(_mm256_castps256_ps128(c)));
            let hi = half(_mm256_cvtps_pd(_mm256_extractf128_ps::<1>(c)));
            _mm256_set_m128i(hi, lo)
        };
        let fx = _mm256_and_si256(snap(_mm256_div_ps(hx, hw)), inside);
        let fy = _mm256_and_si256(snap(_mm256_div_ps(hy, hw)), inside);
        let inv_w = _mm256_and_si256(
            _mm256_castps_si256(_mm256_div_ps(_mm256_set1_ps(1.0), hw)),
            inside,
        );
        let d = |h: usize| {
            let (zh, wh) = if h == 0 {
                (_mm256_castps256_ps128(hz), _mm256_castps256_ps128(hw))
            } else {
                (
                    _mm256_extractf128_ps::<1>(hz),
                    _mm256_extractf128_ps::<1>(hw),
                )
            };
            _mm256_div_pd(_mm256_cvtps_pd(zh), _mm256_cvtps_pd(wh))
        };
        let inside_pd = |h: usize| {
            let m = if h == 0 {
                _mm256_castsi256_si128(inside)
            } else {
                _mm256_extracti128_si256::<1>(inside)
            };
            _mm256_castsi256_pd(_mm256_cvtepi32_epi64(m))
        };
        let dp = depth.as_mut_ptr().cast::<f64>();
        _mm256_storeu_pd(dp, _mm256_and_pd(d(0), inside_pd(0)));
        _mm256_storeu_pd(dp.add(4), _mm256_and_pd(d(1), inside_pd(1)));
        store_rows8(
            head.as_mut_ptr().cast::<f32>(),
            [
                _mm256_castsi256_ps(fx),
                _mm256_castsi256_ps(fy),
                _mm256_castsi256_ps(inv_w),
                _mm256_castsi256_ps(code),
            ],
        );
        store_rows8(pos.as_mut_ptr().cast::<f32>(), [hx, hy, hz, hw]);
    }
}

/// The positions `p` as three vectors (x, y, z) of eight lanes.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn load_xyz8(p: &[[f32; 3]; 8]) -> [__m256; 3] {
    // SAFETY: each load reads inside one position's 12 bytes.
    unsafe {
        let row = |l: usize| {
            let q = p[l].as_ptr();
            let xy = _mm_castpd_ps(_mm_load_sd(q.cast::<f64>()));
            _mm_insert_ps::<0x20>(xy, _mm_load_ss(q.add(2)))
        };
        let pair = |l: usize| _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(row(l)), row(l + 4));
        let (a0, a1, a2, a3) = (pair(0), pair(1), pair(2), pair(3));
        let (t0, t1) = (_mm256_unpacklo_ps(a0, a1), _mm256_unpacklo_ps(a2, a3));
        let (t2, t3) = (_mm256_unpackhi_ps(a0, a1), _mm256_unpackhi_ps(a2, a3));
        let lo = |a: __m256, b: __m256| {
            _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
        };
        let hi = |a: __m256, b: __m256| {
            _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
        };
        [lo(t0, t1), hi(t0, t1), lo(t2, t3)]
    }
}

/// Stores four vectors of eight lanes as eight rows of four floats at `dst` (row `l` is lane `l` of each):
/// the transpose that `setup8`'s loads undo.
///
/// # Safety
/// `dst..dst + 32` must be valid for writes, and the CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_rows8(dst: *mut f32, v: [__m256; 4]) {
    let (t0, t1) = (
        _mm256_unpacklo_ps(v[0], v[1]),
        _mm256_unpacklo_ps(v[2], v[3]),
    );
    let (t2, t3) = (
        _mm256_unpackhi_ps(v[0], v[1]),
        _mm256_unpackhi_ps(v[2], v[3]),
    );
    let lo = |a: __m256, b: __m256| {
        _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
    };
    let hi = |a: __m256, b: __m256| {
        _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
    };
    // Rows (0, 4), (1, 5), (2, 6), (3, 7) in the two halves.
    let rows = [lo(t0, t1), hi(t0, t1), lo(t2, t3), hi(t2, t3)];
    // SAFETY: rows `l` and `l + 4` are 16 bytes each at `4l` and `4(l + 4)` floats, inside the 32 floats.
    unsafe {
        for (l, r) in rows.into_iter().enumerate() {
            _mm_storeu_ps(dst.add(4 * l), _mm256_castps256_ps128(r));
            _mm_storeu_ps(dst.add(4 * (l + 4)), _mm256_extractf128_ps::<1>(r));
        }
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::raster::projected::{Projected, viewport};

    /// Random positions in front of, around and behind the eye, on and near every clip plane's scale, huge,
    /// tiny, infinite and NaN, through perspective and orthographic cameras: every head, depth and position
    /// the lanes make is the scalar stage's, bit for bit (up to the unspecified bits of a NaN).
    #[test]
    fn lanes_equal_the_scalar_vertex_stage() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let special = [
            f32::NAN,
            f32::INFINITY,
            -f32::INFINITY,
            0.0,
            -0.0,
            1e30,
            -1e30,
            1e-30,
        ];
        let (width, height) = (193u32, 157u32);
        let cameras = [
            Camera {
                near: 0.05,
                ..Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 50.0 })
            },
            Camera::framing(Vec3::ZERO, 1.0, Projection::Orthographic { height: 2.5 }),
        ];
        let (mut inside, mut clipped, mut invalid) = (0, 0, 0);
        for camera in &cameras {
            let m = viewport(width, height) * camera.view_projection(width as f32 / height as f32);
            for group in 0..4000 {
                let p: [[f32; 3]; 8] = std::array::from_fn(|_| {
                    std::array::from_fn(|_| {
                        let r = rand();
                        if group % 7 == 0 && r < 0.05 {
                            special[(rand() * special.len() as f64) as usize % special.len()]
                        } else {
                            let scale = 10f64.powf(rand() * 4.0 - 2.0);
                            ((rand() * 2.0 - 1.0) * scale) as f32
                        }
                    })
                });
                let mut head = [MaybeUninit::uninit(); 8];
                let mut depth = [MaybeUninit::uninit(); 8];
                let mut pos = [MaybeUninit::uninit(); 8];
                // SAFETY: AVX2 is present (checked above).
                unsafe {
                    project8(
                        &m,
                        &p,
                        (width as f32, height as f32),
                        &mut head,
                        &mut depth,
                        &mut pos,
                    )
                };
                for l in 0..8 {
                    let want = Projected::new(
                        m * Vec3::from_array(p[l]).extend(1.0),
                        width as f32,
                        height as f32,
                    );
                    // SAFETY: `project8` wrote all eight of each.
                    let (h, d, q) = unsafe {
                        (
                            head[l].assume_init(),
                            depth[l].assume_init(),
                            pos[l].assume_init(),
                        )
                    };
                    let what = format!("{:?}", p[l]);
                    assert_eq!(h.fixed, want.head.fixed, "{what}");
                    assert_eq!(h.inv_w.to_bits(), want.head.inv_w.to_bits(), "{what}");
                    assert_eq!(h.code, want.head.code, "{what}");
                    assert_eq!(h.pad, 0, "{what}");
                    assert_eq!(d.to_bits(), want.depth.to_bits(), "{what}");
                    // A NaN's sign and payload are not specified (the compiler may swap the operands of a
                    // product); such a vertex is `INVALID` and its position never read.
                    let bits = |v: Vec4| {
                        v.to_array()
                            .map(|c| if c.is_nan() { 0 } else { c.to_bits() })
                    };
                    assert_eq!(bits(q), bits(want.pos), "{what}");
                    assert_eq!(q.is_nan_mask(), want.pos.is_nan_mask(), "{what}");
                    match want.head.code {
                        c if c & crate::raster::clip::INVALID != 0 => invalid += 1,
                        c if c & crate::raster::clip::CLIP_MASK != 0 => clipped += 1,
                        _ => inside += 1,
                    }
                }
            }
        }
        assert!(
            inside > 5000 && clipped > 5000 && invalid > 100,
            "{inside} inside, {clipped} clipped, {invalid} invalid"
        );
    }
}
