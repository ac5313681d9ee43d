//! Setup of eight triangles at once (x86-64 with AVX2): the common case of `setup.rs`'s per-triangle
//! setup — a small unclipped triangle — computed in SIMD lanes, with the same integer and float operations in
//! the same order, so every value is bit for bit the scalar setup's.
//!
//! A band's triangles are taken eight at a time, in input order, in two steps with the band's hidden test between
//! them. [`setup8_head`] computes what the test needs: the pixel box and its rows inside the band, the depth plane
//! and its floor, and the union of the small lanes' boxes in the band under the least of their floors (one test
//! that hides a whole batch of a wall behind a wall). [`setup8_tail`] computes the rest, skipped when every small
//! lane is hidden: the exact edge functions (and their values on each lane's first row in the band, where the stamp
//! starts), the perspective planes, and the blended normals or colours. Clipping to the band here, eight lanes at
//! once, spares each piece and each hidden test its own clipping. A lane is *small* when its triangle is valid,
//! inside every clip plane, not culled, its box holds a pixel centre and is at most [`STAMP`] pixels wide, its
//! vertices' extent is below [`MAX_EXTENT_X`](super::classify8::MAX_EXTENT_X) by
//! [`MAX_EXTENT_Y`](super::classify8::MAX_EXTENT_Y) fixed-point units, and its depth plane and perspective planes
//! are finite. Every other lane (an invalid or clipped triangle, a wide one, a plane that overflows) is set up by
//! the scalar path, in its place in the order, so the result does not depend on which path a triangle took.
//!
//! # Why `i32` is exact
//!
//! For a pixel centre `P` in the box (which lies inside the vertices' bounding box) the edge function from
//! vertex `p` to `q` is `E(P) = dx·(Py − py) − dy·(Px − px)` (less a bias of 0 or 1), with `|dx|, |Px − px| <=
//! W` and `|dy|, |Py − py| <= H`, the extents in fixed point. So `|E| <= 2·W·H + 1 < 2³¹` when `W < 2¹⁴` and
//! `H < 2¹⁶`; so is the doubled area. The lanes compute these with wrapping `i32` products: arithmetic modulo
//! 2³² gives the exact value of any result that fits. The stamp's edges over its rows and lanes past the box
//! may wrap, but those lanes are masked and those values never read.
//!
//! This file is `unsafe` code: the AVX2 intrinsics, and loads from the vertex, normal and colour slices at
//! indices checked against their lengths first.

#![allow(unsafe_code)]
// Elsewhere only `Blend` is compiled, unused.
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unused_imports))]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use glam::Vec3;

#[cfg(target_arch = "x86_64")]
use super::classify8::{Class8, checked_indices, classify8, fetch};
use crate::raster::batch::{Batch, LANES};
use crate::raster::bin::Binned;
use crate::raster::coverage::{DEPTH_FLOOR_MARGIN, STAMP, SUBPIXEL_BITS};
use crate::raster::projected::Vertices;

/// What [`setup8_head`] keeps for [`setup8_tail`]: the lanes' vertex indices and snapped values. Written through
/// a reference the band keeps: returned by value, it is copied by a `memcpy` call per batch.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Head8 {
    vi: [[u32; LANES]; 3],
    xs: [__m256i; 3],
    ys: [__m256i; 3],
    inv_w: [__m256; 3],
    area: __m256i,
    back: __m256i,
    x0: __m256i,
    y0: __m256i,
    /// All ones in the lanes that are small so far.
    ok: __m256i,
}

#[cfg(target_arch = "x86_64")]
impl Head8 {
    /// A head with every lane zero, for [`setup8_head`] to overwrite.
    pub(crate) fn zeroed() -> Head8 {
        // SAFETY: every field is integers or floats (in arrays or vector registers), for which all-zero bytes
        // are a valid value.
        #[allow(unsafe_code)]
        unsafe {
            std::mem::zeroed()
        }
    }
}

/// The first half of the setup of the binned triangles `tris` (at most [`LANES`]) into `out`, for the band of
/// rows `band.0..band.1` of a `width`×`height` image, culling back faces when `cull_back`: what the hidden
/// test needs, the pixel box and its rows in the band,
/// the depth plane and its floor (and the facing), and into `head` what [`setup8_tail`] needs to finish them.
/// Returns the mask of the lanes small so far, or `None` when there are no triangles.
///
/// The split lets a band test a batch's triangles for hiding before the rest of their setup, and skip that rest
/// when every one is hidden (a wall behind a wall, as the vase's inside wall behind its outside wall).
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
// Indexed loops: the lanes' arrays run in parallel (vertex, coefficient, component).
#[allow(clippy::needless_range_loop)]
pub(crate) unsafe fn setup8_head(
    verts: &Vertices,
    tris: &[Binned],
    cull_back: bool,
    (width, height): (u32, u32),
    band: (i32, i32),
    out: &mut Batch,
    head: &mut Head8,
) -> Option<u32> {
    let n = tris.len().min(LANES);
    if n == 0 || verts.is_empty() {
        return None;
    }
    // SAFETY (whole body): AVX2 is present (the caller's promise); `fetch` and `fetch_binned8` keep every
    // vertex index in range, and the stores go to `out`'s arrays of eight lanes.
    unsafe {
        let (vi, valid) = match <&[Binned; LANES]>::try_from(tris) {
            Ok(full) => fetch_binned8(verts.len(), full),
            Err(_) => fetch(verts.len(), n, |l| Some(&tris[l][1..])),
        };
        let c = classify8(verts, &vi, valid, cull_back, width, height);
        let Class8 {
            xs,
            ys,
            inv_w,
            area,
            back,
            x0,
            x1,
            y0,
            y1,
            d1x,
            d1y,
            d2x,
            d2y,
            ..
        } = c;
        let mut ok = _mm256_and_si256(c.simple, c.keep);
        ok = _mm256_and_si256(
            ok,
            _mm256_cmpgt_epi32(_mm256_set1_epi32(STAMP + 1), _mm256_sub_epi32(x1, x0)),
        );
        let depth = vi.map(|v| load_depth8(verts, &v));
        let one = 1i32 << SUBPIXEL_BITS;
        // The depth plane (`snapped_depth`), in two halves of four `f64` lanes.
        let fone = f64::from(one as u32);
        let lo = |v: __m256i| _mm256_cvtepi32_pd(_mm256_castsi256_si128(v));
        let hi = |v: __m256i| _mm256_cvtepi32_pd(_mm256_extracti128_si256::<1>(v));
        let halves = |v: __m256i| [lo(v), hi(v)];
        let [d1x, d1y, d2x, d2y, area_d, x0d, y0d, xs0, ys0, wd, hd] = [
            d1x,
            d1y,
            d2x,
            d2y,
            area,
            x0,
            y0,
            xs[0],
            ys[0],
            _mm256_sub_epi32(x1, x0),
            _mm256_sub_epi32(y1, y0),
        ]
        .map(halves);
        let mut z = [[_mm256_setzero_pd(); 2]; 3];
        let mut floor = [_mm256_setzero_pd(); 2];
        for h in 0..2 {
            let z1 = _mm256_sub_pd(depth[1][h], depth[0][h]);
            let z2 = _mm256_sub_pd(depth[2][h], depth[0][h]);
            let inv = _mm256_div_pd(_mm256_set1_pd(1.0), area_d[h]);
            let gx = _mm256_mul_pd(
                _mm256_sub_pd(_mm256_mul_pd(z1, d2y[h]), _mm256_mul_pd(z2, d1y[h])),
                inv,
            );
            let gy = _mm256_mul_pd(
                _mm256_sub_pd(_mm256_mul_pd(z2, d1x[h]), _mm256_mul_pd(z1, d2x[h])),
                inv,
            );
            let centre = |p: __m256d| {
                _mm256_add_pd(
                    _mm256_mul_pd(p, _mm256_set1_pd(fone)),
                    _mm256_set1_pd(fone / 2.0),
                )
            };
            let z0 = _mm256_add_pd(
                _mm256_add_pd(
                    depth[0][h],
                    _mm256_mul_pd(gx, _mm256_sub_pd(centre(x0d[h]), xs0[h])),
                ),
                _mm256_mul_pd(gy, _mm256_sub_pd(centre(y0d[h]), ys0[h])),
            );
            let fone_v = _mm256_set1_pd(fone);
            z[0][h] = z0;
            z[1][h] = _mm256_mul_pd(gx, fone_v);
            z[2][h] = _mm256_mul_pd(gy, fone_v);
            // Round to `f32` and back, as `depth_floor` reads the stored plane.
            let f = |v: __m256d| _mm256_cvtps_pd(_mm256_cvtpd_ps(v));
            let abs = |v: __m256d| _mm256_andnot_pd(_mm256_set1_pd(-0.0), v);
            let size = _mm256_add_pd(
                _mm256_add_pd(
                    _mm256_add_pd(abs(f(z0)), _mm256_mul_pd(abs(f(z[1][h])), wd[h])),
                    _mm256_mul_pd(abs(f(z[2][h])), hd[h]),
                ),
                _mm256_set1_pd(1.0),
            );
            let least = _mm256_min_pd(_mm256_min_pd(depth[0][h], depth[1][h]), depth[2][h]);
            floor[h] = _mm256_sub_pd(
                least,
                _mm256_mul_pd(size, _mm256_set1_pd(DEPTH_FLOOR_MARGIN)),
            );
        }
        let to_ps = |v: [__m256d; 2]| _mm256_set_m128(_mm256_cvtpd_ps(v[1]), _mm256_cvtpd_ps(v[0]));
        let finite = |v: __m256| {
            let e = _mm256_set1_epi32(0x7f80_0000);
            let bits = _mm256_and_si256(_mm256_castps_si256(v), e);
            _mm256_xor_si256(_mm256_cmpeq_epi32(bits, e), _mm256_set1_epi32(-1))
        };
        let zf = z.map(to_ps);
        for c in 0..3 {
            ok = _mm256_and_si256(ok, finite(zf[c]));
            _mm256_storeu_ps(out.depth[c].as_mut_ptr(), zf[c]);
        }
        _mm256_storeu_ps(out.floor.as_mut_ptr(), to_ps(floor));

        for (dst, v) in out.bx.iter_mut().zip([x0, x1, y0, y1]) {
            _mm256_storeu_si256(dst.as_mut_ptr().cast(), v);
        }
        // The rows in the band; a lane with none there (not binned to this band) is left to the scalar setup.
        let rs = _mm256_max_epi32(y0, _mm256_set1_epi32(band.0));
        let re = _mm256_min_epi32(y1, _mm256_set1_epi32(band.1));
        ok = _mm256_and_si256(ok, _mm256_cmpgt_epi32(re, rs));
        for (dst, v) in out.rows.iter_mut().zip([rs, re]) {
            _mm256_storeu_si256(dst.as_mut_ptr().cast(), v);
        }
        // The union box and least floor over the lanes `ok`: the others are blended to values that lose.
        let reduce = |v: __m256i, neutral: i32, min: bool| {
            let v = _mm256_blendv_epi8(_mm256_set1_epi32(neutral), v, ok);
            let pick = |a, b| {
                if min {
                    _mm256_min_epi32(a, b)
                } else {
                    _mm256_max_epi32(a, b)
                }
            };
            let v = pick(v, _mm256_permute2x128_si256::<1>(v, v));
            let v = pick(v, _mm256_shuffle_epi32::<0b0100_1110>(v));
            let v = pick(v, _mm256_shuffle_epi32::<0b1011_0001>(v));
            _mm256_cvtsi256_si32(v)
        };
        out.union = [
            reduce(x0, i32::MAX, true),
            reduce(x1, i32::MIN, false),
            reduce(rs, i32::MAX, true),
            reduce(re, i32::MIN, false),
        ];
        let f = _mm256_blendv_ps(
            _mm256_set1_ps(f32::INFINITY),
            _mm256_loadu_ps(out.floor.as_ptr()),
            _mm256_castsi256_ps(ok),
        );
        let f = _mm256_min_ps(f, _mm256_permute2f128_ps::<1>(f, f));
        let f = _mm256_min_ps(f, _mm256_shuffle_ps::<0b0100_1110>(f, f));
        let f = _mm256_min_ps(f, _mm256_shuffle_ps::<0b1011_0001>(f, f));
        out.union_floor = _mm256_cvtss_f32(f);
        out.back = _mm256_movemask_ps(_mm256_castsi256_ps(back)) as u32;
        *head = Head8 {
            vi,
            xs,
            ys,
            inv_w,
            area,
            back,
            x0,
            y0,
            ok,
        };
        Some(_mm256_movemask_ps(_mm256_castsi256_ps(ok)) as u32)
    }
}

/// The rest of the setup that [`setup8_head`] began into `out`: the exact edge functions, the perspective
/// planes and the attributes `blend` blended over each triangle. Returns the mask of the small lanes (those
/// of the head whose perspective planes are finite as well).
///
/// # Safety
/// The CPU must have AVX2; `head` must come from [`setup8_head`] with `out`; `blend`'s slices must have at
/// least as many entries as that call's `verts` (`back` may be empty when back faces are culled).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
// Indexed loops: the lanes' arrays run in parallel (vertex, coefficient, component).
#[allow(clippy::needless_range_loop)]
pub(crate) unsafe fn setup8_tail(blend: Blend<'_>, head: &Head8, out: &mut Batch) -> u32 {
    let Head8 {
        vi,
        xs,
        ys,
        inv_w,
        area,
        back,
        x0,
        y0,
        mut ok,
    } = *head;
    // SAFETY (whole body): AVX2 is present (the caller's promise); `head.vi` is in range, and the stores go to
    // `out`'s arrays of eight lanes.
    unsafe {
        let zero = _mm256_setzero_si256();
        let one = 1i32 << SUBPIXEL_BITS;
        let half = one / 2;
        // The edge opposite vertex i runs from vertex i + 1 to i + 2 when the area is positive (the order
        // `Piece::in_box` keeps), the other way when it is negative (`in_box` swaps two vertices). Its value at a
        // point is the same cross product from either end, so reversing only negates the direction vector.
        let cx = _mm256_add_epi32(
            _mm256_slli_epi32::<{ SUBPIXEL_BITS as i32 }>(x0),
            _mm256_set1_epi32(half),
        );
        let cy = _mm256_add_epi32(
            _mm256_slli_epi32::<{ SUBPIXEL_BITS as i32 }>(y0),
            _mm256_set1_epi32(half),
        );
        let edges: [[__m256i; 3]; 3] = std::array::from_fn(|i| {
            let (p, q) = ((i + 1) % 3, (i + 2) % 3);
            let dx = _mm256_sign_epi32(_mm256_sub_epi32(xs[q], xs[p]), area);
            let dy = _mm256_sign_epi32(_mm256_sub_epi32(ys[q], ys[p]), area);
            let raw = _mm256_sub_epi32(
                _mm256_mullo_epi32(dx, _mm256_sub_epi32(cy, ys[p])),
                _mm256_mullo_epi32(dy, _mm256_sub_epi32(cx, xs[p])),
            );
            // Top-left: `dy < 0 || (dy == 0 && dx > 0)`; the bias is 1 on every other edge.
            let top_left = _mm256_or_si256(
                _mm256_cmpgt_epi32(zero, dy),
                _mm256_and_si256(_mm256_cmpeq_epi32(dy, zero), _mm256_cmpgt_epi32(dx, zero)),
            );
            // `top_left` is −1 (true) or 0, so `raw − 1 − top_left` is `raw − !top_left`.
            let v = _mm256_add_epi32(
                _mm256_sub_epi32(raw, _mm256_set1_epi32(1)),
                _mm256_sub_epi32(zero, top_left),
            );
            let a = _mm256_mullo_epi32(_mm256_sub_epi32(zero, dy), _mm256_set1_epi32(one));
            let b = _mm256_mullo_epi32(dx, _mm256_set1_epi32(one));
            [v, a, b]
        });

        let lo = |v: __m256i| _mm256_cvtepi32_pd(_mm256_castsi256_si128(v));
        let hi = |v: __m256i| _mm256_cvtepi32_pd(_mm256_extracti128_si256::<1>(v));
        let halves = |v: __m256i| [lo(v), hi(v)];
        let to_ps = |v: [__m256d; 2]| _mm256_set_m128(_mm256_cvtpd_ps(v[1]), _mm256_cvtpd_ps(v[0]));
        let finite = |v: __m256| {
            let e = _mm256_set1_epi32(0x7f80_0000);
            let bits = _mm256_and_si256(_mm256_castps_si256(v), e);
            _mm256_xor_si256(_mm256_cmpeq_epi32(bits, e), _mm256_set1_epi32(-1))
        };

        // The perspective planes (`snapped_planes`): each edge coefficient over its vertex's `w`, in `f64`.
        let mut planes = [[_mm256_setzero_ps(); 3]; 3];
        for i in 0..3 {
            let iw = [
                _mm256_cvtps_pd(_mm256_castps256_ps128(inv_w[i])),
                _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(inv_w[i])),
            ];
            for k in 0..3 {
                let e = halves(edges[i][k]);
                let p = to_ps([_mm256_mul_pd(e[0], iw[0]), _mm256_mul_pd(e[1], iw[1])]);
                ok = _mm256_and_si256(ok, finite(p));
                planes[i][k] = p;
                _mm256_storeu_ps(out.planes[i][k].as_mut_ptr(), p);
            }
        }

        // The blended attributes (`AttrPlanes::new` of `Attributes::blend`): `Σ_i A_i·e_i`, in the scalar order
        // `(A₀e₀ + A₁e₁) + A₂e₂`, with `A_i` the normal turned over for a back face and a zero (the zero of
        // `extend(0.0)`, times the sign), or the colour lit on the face's side and a one.
        let attrs: Option<[[__m256; 4]; 3]> = match blend {
            Blend::None => None,
            Blend::Normals(ns) => {
                let sign = _mm256_blendv_ps(
                    _mm256_set1_ps(1.0),
                    _mm256_set1_ps(-1.0),
                    _mm256_castsi256_ps(back),
                );
                Some(std::array::from_fn(|i| {
                    let [x, y, z] = load_xyz8(ns.as_ptr().cast(), &vi[i]);
                    [
                        _mm256_mul_ps(sign, x),
                        _mm256_mul_ps(sign, y),
                        _mm256_mul_ps(sign, z),
                        _mm256_mul_ps(sign, _mm256_setzero_ps()),
                    ]
                }))
            }
            Blend::Colors { front, back: bk } => Some(std::array::from_fn(|i| {
                let mut c = load_xyz8(front.as_ptr().cast(), &vi[i]);
                if !bk.is_empty() {
                    let b = load_xyz8(bk.as_ptr().cast(), &vi[i]);
                    let m = _mm256_castsi256_ps(back);
                    c = [0, 1, 2].map(|k| _mm256_blendv_ps(c[k], b[k], m));
                }
                [c[0], c[1], c[2], _mm256_set1_ps(1.0)]
            })),
        };
        if let Some(nv) = attrs {
            for k in 0..3 {
                for c in 0..4 {
                    let v = _mm256_add_ps(
                        _mm256_add_ps(
                            _mm256_mul_ps(nv[0][c], planes[0][k]),
                            _mm256_mul_ps(nv[1][c], planes[1][k]),
                        ),
                        _mm256_mul_ps(nv[2][c], planes[2][k]),
                    );
                    _mm256_storeu_ps(out.normal[k][c].as_mut_ptr(), v);
                }
            }
        }

        for k in 0..3 {
            _mm256_storeu_si256(out.s[k][0].as_mut_ptr().cast(), xs[k]);
            _mm256_storeu_si256(out.s[k][1].as_mut_ptr().cast(), ys[k]);
            for c in 0..3 {
                _mm256_storeu_si256(out.edge[k][c].as_mut_ptr().cast(), edges[k][c]);
            }
            // Wrapping: the value at a row of the box is exact in `i32`, so arithmetic modulo 2³² gives it.
            let dy = _mm256_sub_epi32(_mm256_loadu_si256(out.rows[0].as_ptr().cast()), y0);
            let start = _mm256_add_epi32(edges[k][0], _mm256_mullo_epi32(edges[k][2], dy));
            _mm256_storeu_si256(out.edge_start[k].as_mut_ptr().cast(), start);
        }
        _mm256_storeu_si256(out.area.as_mut_ptr().cast(), area);
        _mm256_movemask_ps(_mm256_castsi256_ps(ok)) as u32
    }
}

/// The vertex attributes a batch blends over each triangle ([`AttrPlanes`](crate::raster::interp::AttrPlanes)), as
/// `setup::Attributes` holds them.
#[derive(Clone, Copy)]
pub(crate) enum Blend<'a> {
    /// None: the frame's resolve reads records (faceted; Phong with a surface point).
    None,
    /// The vertex normals, turned over for a face seen from behind.
    Normals(&'a [[f32; 3]]),
    /// The lit vertex colours of the front and of the back (empty when back faces are culled), and a one.
    Colors {
        /// Lit with the vertex normals.
        front: &'a [Vec3],
        /// Lit with the negated normals.
        back: &'a [Vec3],
    },
}

// A colour slice is read as three floats per entry.
const _: () = assert!(size_of::<Vec3>() == 12 && align_of::<Vec3>() == 4);

/// [`fetch`] of eight band-list entries `[triangle, i0, i1, i2]`: four loads, and a transpose in lanes.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn fetch_binned8(vertices: usize, tris: &[Binned; LANES]) -> ([[u32; LANES]; 3], u32) {
    // SAFETY: the loads read the 32 values of `tris`, the stores write the 3 × 8 of `vi`.
    unsafe {
        let p = tris.as_ptr().cast::<__m256i>();
        let [a, b, c, d] = [0, 1, 2, 3].map(|k| _mm256_loadu_si256(p.add(k)));
        // Vector k holds entries 2k and 2k + 1, one per 128-bit half. Within the halves, a 4×4 transpose of
        // entries (0, 2, 4, 6 | 1, 3, 5, 7) gives each vertex's indices in the lane order 0 2 4 6 | 1 3 5 7,
        // which one permute puts in entry order.
        let (ab_lo, ab_hi) = (_mm256_unpacklo_epi32(a, b), _mm256_unpackhi_epi32(a, b));
        let (cd_lo, cd_hi) = (_mm256_unpacklo_epi32(c, d), _mm256_unpackhi_epi32(c, d));
        let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
        let idx = [
            _mm256_unpackhi_epi64(ab_lo, cd_lo),
            _mm256_unpacklo_epi64(ab_hi, cd_hi),
            _mm256_unpackhi_epi64(ab_hi, cd_hi),
        ]
        .map(|v| _mm256_permutevar8x32_epi32(v, order));
        checked_indices(vertices, idx)
    }
}

/// The depths of vertices `vi` in two vectors of four lanes.
///
/// # Safety
/// The CPU must have AVX2, and every `vi` must be below `verts.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_depth8(verts: &Vertices, vi: &[u32; LANES]) -> [__m256d; 2] {
    let base = verts.depth.as_ptr();
    // SAFETY: each `vi` is in range.
    unsafe {
        let d = |l: usize| base.add(vi[l] as usize);
        let two = |l: usize| _mm_loadh_pd(_mm_load_sd(d(l)), d(l + 1));
        let four = |l: usize| _mm256_insertf128_pd::<1>(_mm256_castpd128_pd256(two(l)), two(l + 2));
        [four(0), four(4)]
    }
}

/// The three-float values (normals, colours) `base[vi]` as three vectors (x, y, z) of eight lanes.
///
/// # Safety
/// The CPU must have AVX2, and every `base[vi]` must be readable: three `f32` each.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_xyz8(base: *const [f32; 3], vi: &[u32; LANES]) -> [__m256; 3] {
    // SAFETY: each load reads inside one value's 12 bytes (the caller's promise).
    unsafe {
        let row = |l: usize| {
            let p = base.add(vi[l] as usize).cast::<f32>();
            let xy = _mm_castpd_ps(_mm_load_sd(p.cast::<f64>()));
            _mm_insert_ps::<0x20>(xy, _mm_load_ss(p.add(2)))
        };
        let pair = |l: usize| _mm256_insertf128_ps::<1>(_mm256_castps128_ps256(row(l)), row(l + 4));
        let (a0, a1, a2, a3) = (pair(0), pair(1), pair(2), pair(3));
        let (t0, t1) = (_mm256_unpacklo_ps(a0, a1), _mm256_unpacklo_ps(a2, a3));
        let t2 = _mm256_unpackhi_ps(a0, a1);
        let t3 = _mm256_unpackhi_ps(a2, a3);
        let lo = |a: __m256, b: __m256| {
            _mm256_castpd_ps(_mm256_unpacklo_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
        };
        let hi = |a: __m256, b: __m256| {
            _mm256_castpd_ps(_mm256_unpackhi_pd(_mm256_castps_pd(a), _mm256_castps_pd(b)))
        };
        [lo(t0, t1), hi(t0, t1), lo(t2, t3)]
    }
}

#[cfg(all(test, target_arch = "x86_64"))]
mod tests {
    use glam::Vec3;

    use crate::camera::{Camera, Projection};
    use crate::mesh::Mesh;
    use crate::raster::bin::{self, Cull};
    use crate::raster::coverage::{Piece, SmallPiece};
    use crate::raster::interp::AttrPlanes;
    use crate::raster::setup::{Band, PieceSink};
    use crate::raster::vertex;

    /// A sink that takes batches: it checks each small lane's edges against the scalar piece's and keeps the
    /// piece, so the batched setup's pieces can be compared with the scalar setup's.
    #[derive(Default)]
    struct Batched {
        pieces: Vec<(Piece, Option<AttrPlanes>)>,
        small: usize,
    }

    impl PieceSink for Batched {
        fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>) {
            self.pieces.push((*piece, attrs.copied()));
        }

        fn batched(&self) -> bool {
            true
        }

        fn draw_small<P: SmallPiece>(&mut self, small: &P, blend: bool) {
            let piece = small.piece();
            let attrs = blend.then(|| {
                let [a, b, c, d] = [0, 1, 2, 3].map(|k| small.attr(k));
                let (ox, oy) = small.attr_origin();
                AttrPlanes {
                    n: glam::Vec4::new(a.0, b.0, c.0, d.0),
                    dx: glam::Vec4::new(a.1, b.1, c.1, d.1),
                    dy: glam::Vec4::new(a.2, b.2, c.2, d.2),
                    ox,
                    oy,
                }
            });
            // The rows in the band lie in the box; the stamp's first row's edge values are the edges' at
            // that row, and its edges are the piece's.
            let b = (piece.x0, piece.x1, piece.y0, piece.y1);
            let (ys, ye) = small.rows();
            assert!(
                b.2 <= ys && ys < ye && ye <= b.3,
                "rows {ys}..{ye} outside {b:?}"
            );
            assert_eq!(small.columns_row(), (b.0, b.1, b.2));
            assert_eq!(small.depth(), piece.depth);
            assert_eq!(small.record(), piece.record);
            // The same three edges the scalar piece's stamp would use (in either order).
            let key = |e: crate::raster::coverage::StampEdge| (e.v, e.a, e.b);
            let mut got = [0, 1, 2].map(|i| key(small.edge(i)));
            let mut want = piece
                .stamp_edges(ys, ye)
                .expect("a small triangle fits a stamp")
                .map(key);
            got.sort_unstable();
            want.sort_unstable();
            assert_eq!(got, want, "stamp edges of {b:?} from row {ys}");
            self.small += 1;
            self.pieces.push((piece, attrs));
        }
    }

    /// Random triangles of every size from a thousandth of a pixel to wider than the image, in front of,
    /// across and behind the near plane, some degenerate, some with an index out of range, in both cull
    /// modes, blending nothing, normals or colours: the batched setup makes the same pieces (edges, boxes,
    /// depth planes, records, blended attributes), the same shade records and the same drawn counts as the
    /// scalar setup, bit for bit, whichever path each triangle takes; and the batched binning keeps the same
    /// triangles under the same bands.
    #[test]
    fn batched_setup_equals_the_scalar_setup() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rand = crate::raster::test_util::uniform(0x9e37_79b9_7f4a_7c15u64);
        let mut positions = Vec::new();
        let mut normals = Vec::new();
        let mut indices = Vec::new();
        for t in 0..20_000u32 {
            let c = [0, 1, 2].map(|_| (rand() * 3.0 - 1.5) as f32);
            let size = 10f64.powf(rand() * 3.5 - 3.2) as f32;
            for _ in 0..3 {
                positions.push(c.map(|v| v + size * (rand() as f32 - 0.5)));
                let n = Vec3::new(rand() as f32, rand() as f32, rand() as f32) - 0.5;
                normals.push(n.normalize_or_zero().to_array());
            }
            let k = 3 * t;
            let mut tri = [k, k + 1, k + 2];
            match t % 97 {
                0 => tri[1] = tri[0],         // degenerate
                1 => tri[2] = 3 * 20_000 + 5, // index out of range
                _ => {}
            }
            indices.extend(tri);
        }
        let mesh = Mesh {
            positions,
            normals,
            uvs: vec![],
            indices,
            closed: false,
        };
        // Close enough that some triangles cross the near plane and some lie behind the eye.
        let camera = Camera {
            near: 0.05,
            ..Camera::framing(Vec3::ZERO, 0.9, Projection::Perspective { fov_y_deg: 50.0 })
        };
        let (w, h) = (193u32, 157u32);
        let (mut small, mut total, mut binned) = (0, 0, 0);
        for cull in [Cull::Back, Cull::None] {
            for attrs in ["none", "normals", "colours"] {
                let make = || {
                    let verts =
                        vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
                    let mut g = bin::bin_frame(
                        verts,
                        &mesh.indices,
                        cull,
                        w,
                        h,
                        32,
                        crate::raster::Lanes::cpu(),
                    );
                    match attrs {
                        "normals" => g.interpolate_normals(&mesh, true),
                        "colours" => {
                            let colour = |k: usize, f: f32| {
                                Vec3::new(k as f32 * 1e-4, f, 1.0 - k as f32 * 3e-5)
                            };
                            let n = mesh.positions.len();
                            let front = (0..n).map(|k| colour(k, 0.25)).collect();
                            // As the render passes them: no back colours when back faces are culled.
                            let back = match cull {
                                Cull::Back => Vec::new(),
                                Cull::None => (0..n).map(|k| colour(k, 0.75)).collect(),
                            };
                            g.interpolate_colors(front, back, true);
                        }
                        _ => {}
                    }
                    g
                };
                let g = make();
                // Binning: the same triangles kept, with the same facing, under the same bands.
                let verts = vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
                let scalar = bin::bin_all(verts, &mesh.indices, cull, (w, h), 32, false);
                let kept =
                    |g: &bin::Geometry| g.kept().map(|k| (k.tri, k.facing)).collect::<Vec<_>>();
                assert_eq!(kept(&g), kept(&scalar), "cull {cull:?}");
                assert_eq!(g.band_lists(), scalar.band_lists(), "cull {cull:?}");
                binned += g.kept().count();
                for b in 0..h.div_ceil(32) as usize {
                    let (mut want_band, mut got_band) = (Band::default(), Band::default());
                    let mut want = Vec::<(Piece, Option<AttrPlanes>)>::new();
                    g.setup_band(b, &mut want_band, &mut want);
                    let mut got = Batched::default();
                    g.setup_band(b, &mut got_band, &mut got);
                    let what = format!("cull {cull:?}, attributes {attrs}, band {b}");
                    assert_eq!(got_band.drawn, want_band.drawn, "{what}");
                    assert_eq!(got.pieces.len(), want.len(), "{what}");
                    for (g, w) in got.pieces.iter().zip(&want) {
                        assert_eq!(format!("{g:?}"), format!("{w:?}"), "{what}");
                    }
                    assert_eq!(
                        format!("{:?}", got_band.records),
                        format!("{:?}", want_band.records),
                        "{what}"
                    );
                    small += got.small;
                    total += want.len();
                }
            }
        }
        // Both paths, mixed in every batch: about half the pieces are small.
        assert!(
            total > 20_000 && binned > 15_000,
            "only {total} pieces, {binned} binned"
        );
        assert!(
            small * 3 > total && (total - small) * 3 > total,
            "{small} of {total} pieces took the lanes"
        );
    }
}
