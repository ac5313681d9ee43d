//! Setup of eight triangles at once (x86-64 with AVX2): the common case of [`super::setup`]'s per-triangle
//! setup — a small unclipped triangle — computed in SIMD lanes, with the same integer and float operations in
//! the same order, so every value is bit for bit the scalar setup's.
//!
//! A band's triangles are taken eight at a time, in input order, in two steps with the band's hidden test
//! between them. [`setup8_head`] computes what the test needs: the pixel box and its rows inside the band, the
//! depth plane and its floor, and the union of the small lanes' boxes in the band under the least of their
//! floors (one test that hides a whole batch of a wall behind a wall). [`setup8_tail`] computes the rest,
//! skipped when every small lane is hidden: the exact edge functions (and their values on each lane's first row
//! in the band, where the stamp starts), the perspective planes, and the blended normals or colours. Clipping
//! to the band here, eight lanes at once, spares each piece and each hidden test its own clipping. A lane is *small* when
//! its triangle is valid, inside every clip plane, not culled, its box holds a pixel centre and is at most
//! [`STAMP`] pixels wide, its vertices' extent is below [`MAX_EXTENT_X`] by [`MAX_EXTENT_Y`] fixed-point
//! units, and its depth plane and perspective planes are finite. Every other lane
//! (an invalid or clipped triangle, a wide one, a plane that overflows) is set up by the scalar path, in its
//! place in the order, so the result does not depend on which path a triangle took.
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
//! The vertices are not gathered field by field (AVX2's gathers are slow on AMD's Zen cores: the first version
//! of this file gathered, ran 29% fewer instructions a frame and was no faster): each vertex's 16-byte head
//! is loaded as one vector and eight of them transposed into lanes.
//!
//! This file is `unsafe` code: the AVX2 intrinsics, and loads from the vertex, normal and colour slices at
//! indices checked against their lengths first.

#![allow(unsafe_code)]
// Elsewhere only `Batch` is used (by the default `PieceSink::draw_small`).
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unused_imports))]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::clip::{CLIP_MASK, INVALID};
use super::coverage::{DepthPlane, STAMP, SUBPIXEL_BITS};
use super::projected::{Head, Vertices};
use super::setup::{AttrPlanes, Binned};
use glam::{Vec3, Vec4};

/// Lanes of one batch.
pub(crate) const LANES: usize = 8;

/// Largest x extent (exclusive, fixed point: 64 pixels) of a small triangle's vertices; see the module docs.
pub(crate) const MAX_EXTENT_X: i32 = 1 << 14;

/// Largest y extent (exclusive, fixed point: 256 pixels) of a small triangle's vertices.
pub(crate) const MAX_EXTENT_Y: i32 = 1 << 16;

/// What the lanes computed for eight triangles, one array entry per lane (structure of arrays). Entries of a
/// lane that is not small are unspecified.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
pub(crate) struct Batch {
    /// Snapped vertex coordinates (fixed point): `x` then `y` per vertex.
    pub s: [[[i32; LANES]; 2]; 3],
    /// Signed doubled area of the snapped triangle.
    pub area: [i32; LANES],
    /// Pixel box: first column, last column + 1, first row, last row + 1.
    pub bx: [[i32; LANES]; 4],
    /// The box's rows inside the band (first, last + 1; never empty for a small lane): the rows the hidden
    /// test reads and the stamp draws, clipped once per batch here rather than once per piece.
    pub rows: [[i32; LANES]; 2],
    /// The edge opposite each vertex (in the mesh's order), positive inside, bias included: value at the centre
    /// of pixel `(x0, y0)`, change per pixel in x, change per row.
    pub edge: [[[i32; LANES]; 3]; 3],
    /// Each edge's value at the box's first column on row `rows[0]` (the stamp's first row), exact in `i32`
    /// as every value over the box is.
    pub edge_start: [[i32; LANES]; 3],
    /// Depth plane relative to `(x0, y0)`: value, change in x, change in y.
    pub depth: [[f32; LANES]; 3],
    /// The depth floor of the hidden test.
    pub floor: [f32; LANES],
    /// The union of the pixel boxes of the lanes small after [`setup8_head`] (as `bx`), and the least of their
    /// floors: when that box is hidden under that floor, so is every one of them.
    pub union: [i32; 4],
    /// See [`Batch::union`].
    pub union_floor: f32,
    /// Perspective planes `e_i = E_i / w_i` per vertex: value at `(x0, y0)`, change in x, change in y.
    pub planes: [[[f32; LANES]; 3]; 3],
    /// Blended attributes per component (a normal and a zero, or a colour and a one): value at `(x0, y0)`,
    /// change in x, change in y.
    pub normal: [[[f32; LANES]; 4]; 3],
    /// Bit `l`: lane `l` faces away from the viewer.
    pub back: u32,
}

impl Batch {
    /// A batch with every entry zero.
    pub(crate) fn zeroed() -> Batch {
        Batch {
            s: [[[0; LANES]; 2]; 3],
            area: [0; LANES],
            bx: [[0; LANES]; 4],
            rows: [[0; LANES]; 2],
            edge: [[[0; LANES]; 3]; 3],
            edge_start: [[0; LANES]; 3],
            depth: [[0.0; LANES]; 3],
            floor: [0.0; LANES],
            union: [0; 4],
            union_floor: 0.0,
            planes: [[[0.0; LANES]; 3]; 3],
            normal: [[[0.0; LANES]; 4]; 3],
            back: 0,
        }
    }

    /// The pixel box of lane `l`: `[x0, x1, y0, y1]`. (Element by element: `self.bx.map(|v| v[l])` copies
    /// every lane of each array to the stack first.)
    #[inline(always)]
    pub(crate) fn pixel_box(&self, l: usize) -> [i32; 4] {
        [self.bx[0][l], self.bx[1][l], self.bx[2][l], self.bx[3][l]]
    }

    /// Plane `k` (value, change in x, change in y) of lane `l`'s blended attributes, four components.
    #[inline(always)]
    pub(crate) fn normal_plane(&self, k: usize, l: usize) -> Vec4 {
        let n = &self.normal[k];
        Vec4::new(n[0][l], n[1][l], n[2][l], n[3][l])
    }

    /// Lane `l`'s blended attribute planes, with its box's corner as their origin.
    #[inline(always)]
    pub(crate) fn attr_planes(&self, l: usize) -> AttrPlanes {
        AttrPlanes {
            n: self.normal_plane(0, l),
            dx: self.normal_plane(1, l),
            dy: self.normal_plane(2, l),
            ox: self.bx[0][l],
            oy: self.bx[2][l],
        }
    }

    /// Lane `l`'s perspective planes, per vertex `[value, change in x, change in y]`.
    #[inline(always)]
    pub(crate) fn perspective(&self, l: usize) -> [[f32; 3]; 3] {
        let p = &self.planes;
        [
            [p[0][0][l], p[0][1][l], p[0][2][l]],
            [p[1][0][l], p[1][1][l], p[1][2][l]],
            [p[2][0][l], p[2][1][l], p[2][2][l]],
        ]
    }

    /// The depth plane of lane `l`.
    #[inline(always)]
    pub(crate) fn depth_plane(&self, l: usize) -> DepthPlane {
        DepthPlane {
            z0: self.depth[0][l],
            dzdx: self.depth[1][l],
            dzdy: self.depth[2][l],
        }
    }
}

/// What [`setup8_head`] keeps for [`setup8_tail`]: the lanes' vertex indices and snapped values. Written through
/// a reference the band keeps: returned by value, it was copied by a `memcpy` call per batch (1% of a frame's
/// instructions).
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
/// when every one is hidden: on the vase, 44% of the batches (the inside wall behind the outside wall).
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
        let Lanes {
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
                _mm256_mul_pd(size, _mm256_set1_pd(super::setup::DEPTH_FLOOR_MARGIN)),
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

/// The vertex attributes a batch blends over each triangle ([`super::setup::AttrPlanes`]), as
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

/// Binning's decisions for eight consecutive triangles ([`bin8`]).
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Bins {
    /// Bit `l`: the lanes decided lane `l` exactly (else the scalar `bin` must).
    pub simple: u32,
    /// Bit `l`, where simple: the triangle may draw something and is binned.
    pub keep: u32,
    /// Bit `l`: the triangle faces away from the viewer.
    pub back: u32,
    /// First band of the triangle's box.
    pub b0: [u32; LANES],
    /// Last band of the triangle's box (inclusive).
    pub b1: [u32; LANES],
}

/// The binning test (`setup.rs`'s `bin`) of triangles `t0..t0 + n` (`n <= LANES`, every one below
/// `indices.len() / 3`) in lanes, for bands of `1 << band_shift` rows.
///
/// # Safety
/// The CPU must have AVX2, and `verts` must not be empty.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn bin8(
    verts: &Vertices,
    indices: &[u32],
    t0: u32,
    n: usize,
    cull_back: bool,
    width: u32,
    height: u32,
    band_shift: u32,
) -> Bins {
    let n = n.min(LANES);
    let t = t0 as usize;
    let run = indices
        .get(3 * t..3 * t + 3 * LANES)
        .and_then(|r| <&[u32; 3 * LANES]>::try_from(r).ok());
    let (vi, valid) = match run {
        // SAFETY: AVX2 is present (the caller's promise).
        Some(run) if n == LANES => unsafe { fetch_run8(verts.len(), run) },
        _ => fetch(verts.len(), n, |l| {
            indices.get(3 * (t + l)..3 * (t + l) + 3)
        }),
    };
    // SAFETY: AVX2 is present (the caller's promise); `fetch` keeps every vertex index in range; the stores go
    // to eight-lane arrays.
    unsafe {
        let c = classify8(verts, &vi, valid, cull_back, width, height);
        let shift = _mm_cvtsi32_si128(band_shift as i32);
        let mut out = Bins {
            simple: _mm256_movemask_ps(_mm256_castsi256_ps(c.simple)) as u32,
            keep: _mm256_movemask_ps(_mm256_castsi256_ps(c.keep)) as u32,
            back: _mm256_movemask_ps(_mm256_castsi256_ps(c.back)) as u32,
            ..Bins::default()
        };
        let b0 = _mm256_srl_epi32(c.y0, shift);
        let b1 = _mm256_srl_epi32(_mm256_sub_epi32(c.y1, _mm256_set1_epi32(1)), shift);
        _mm256_storeu_si256(out.b0.as_mut_ptr().cast(), b0);
        _mm256_storeu_si256(out.b1.as_mut_ptr().cast(), b1);
        out
    }
}

/// The vertex indices `tri(l)` of lanes `l < n` (`n <= LANES`; `None` or not three values: invalid) per vertex,
/// per lane, with any at or past `vertices` (and those of a lane past `n`) replaced by 0, and the mask of lanes
/// whose indices are all in range (`classify`'s test).
#[inline(always)]
fn fetch<'i>(
    vertices: usize,
    n: usize,
    tri: impl Fn(usize) -> Option<&'i [u32]>,
) -> ([[u32; LANES]; 3], u32) {
    let mut vi = [[0u32; LANES]; 3];
    let mut valid = 0u32;
    for l in 0..n {
        let Some(&[a, b, c]) = tri(l) else {
            continue;
        };
        let mut ok = true;
        for (v, i) in vi.iter_mut().zip([a, b, c]) {
            let in_range = (i as usize) < vertices;
            ok &= in_range;
            v[l] = if in_range { i } else { 0 };
        }
        valid |= u32::from(ok) << l;
    }
    (vi, valid)
}

/// [`fetch`] of eight consecutive triangles, whose 24 indices `run` are loaded as three vectors and
/// deinterleaved in lanes.
///
/// # Safety
/// The CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn fetch_run8(vertices: usize, run: &[u32; 24]) -> ([[u32; LANES]; 3], u32) {
    // SAFETY: the loads read `run`'s 24 values, the stores write the 3 × 8 of `vi`.
    unsafe {
        let p = run.as_ptr().cast::<__m256i>();
        let (v0, v1, v2) = (
            _mm256_loadu_si256(p),
            _mm256_loadu_si256(p.add(1)),
            _mm256_loadu_si256(p.add(2)),
        );
        // Vertex k of triangle l sits at 3l + k: lane (3l + k) mod 8 of vector (3l + k) / 8. Two blends gather
        // each vertex's eight values (in a rotated order) and one permute puts them in triangle order.
        let pick = |m1: i32, m2: i32, order: [i32; 8]| {
            let b = match (m1, m2) {
                (0x92, 0x24) => _mm256_blend_epi32::<0x24>(_mm256_blend_epi32::<0x92>(v0, v1), v2),
                (0x24, 0x49) => _mm256_blend_epi32::<0x49>(_mm256_blend_epi32::<0x24>(v0, v1), v2),
                _ => _mm256_blend_epi32::<0x92>(_mm256_blend_epi32::<0x49>(v0, v1), v2),
            };
            _mm256_permutevar8x32_epi32(b, _mm256_loadu_si256(order.as_ptr().cast()))
        };
        let idx = [
            pick(0x92, 0x24, [0, 3, 6, 1, 4, 7, 2, 5]),
            pick(0x24, 0x49, [1, 4, 7, 2, 5, 0, 3, 6]),
            pick(0x49, 0x92, [2, 5, 0, 3, 6, 1, 4, 7]),
        ];
        checked_indices(vertices, idx)
    }
}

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

/// The three vertices' indices `idx` of eight triangles as [`fetch`] returns them: any at or past `vertices`
/// replaced by 0, and the mask of lanes whose three are all in range.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn checked_indices(vertices: usize, idx: [__m256i; 3]) -> ([[u32; LANES]; 3], u32) {
    // `i < vertices` unsigned: `min(i, vertices − 1) == i` (`vertices` is at least 1 here).
    let last = _mm256_set1_epi32(vertices.saturating_sub(1).min(u32::MAX as usize) as u32 as i32);
    let mut vi = [[0u32; LANES]; 3];
    let mut all = _mm256_set1_epi32(-1);
    for (k, &i) in idx.iter().enumerate() {
        let ok = _mm256_cmpeq_epi32(_mm256_min_epu32(i, last), i);
        all = _mm256_and_si256(all, ok);
        // SAFETY: the store writes the eight values of `vi[k]`.
        unsafe { _mm256_storeu_si256(vi[k].as_mut_ptr().cast(), _mm256_and_si256(i, ok)) };
    }
    (vi, _mm256_movemask_ps(_mm256_castsi256_ps(all)) as u32)
}

/// What [`classify8`] finds for eight triangles, in lanes (masks are all ones or zero per lane).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Lanes {
    /// Snapped coordinates.
    xs: [__m256i; 3],
    ys: [__m256i; 3],
    /// The vertices' `1 / w`.
    inv_w: [__m256; 3],
    /// Edge vectors from vertex 0.
    d1x: __m256i,
    d1y: __m256i,
    d2x: __m256i,
    d2y: __m256i,
    /// Signed doubled area (exact where `simple`).
    area: __m256i,
    /// Area above zero: facing away.
    back: __m256i,
    /// Where the lanes decide exactly: the indices in range, every vertex valid and inside every clip plane,
    /// and the extents below [`MAX_EXTENT_X`] and [`MAX_EXTENT_Y`]. Elsewhere the scalar path must decide.
    simple: __m256i,
    /// Where `simple`: the triangle draws something (not wholly outside an image edge, nonzero area, not
    /// culled, a pixel centre in its box) — what `classify` and `PixelBox::of` accept.
    keep: __m256i,
    /// Pixel box.
    x0: __m256i,
    x1: __m256i,
    y0: __m256i,
    y1: __m256i,
}

/// The exact tests of `classify` and the pixel box of eight triangles with vertices `vi` (per vertex, per
/// lane; in range) of which the lanes `valid` have all their indices in range, in lanes.
///
/// # Safety
/// The CPU must have AVX2, and every `vi` must be below `verts.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn classify8(
    verts: &Vertices,
    vi: &[[u32; LANES]; 3],
    valid: u32,
    cull_back: bool,
    width: u32,
    height: u32,
) -> Lanes {
    // SAFETY: `vi` is in range (the caller's promise).
    unsafe {
        let [v0, v1, v2] = vi.map(|v| load_head8(verts, &v));
        let xs = [v0[0], v1[0], v2[0]];
        let ys = [v0[1], v1[1], v2[1]];
        let inv_w = [v0[2], v1[2], v2[2]].map(|v| _mm256_castsi256_ps(v));
        let codes = [v0[3], v1[3], v2[3]];
        let bits = _mm256_setr_epi32(1, 2, 4, 8, 16, 32, 64, 128);
        let in_range = _mm256_cmpeq_epi32(
            _mm256_and_si256(_mm256_set1_epi32(valid as i32), bits),
            bits,
        );

        // Valid and inside every clip plane (else the scalar path clips or drops it); not wholly outside one
        // image edge (else nothing is drawn).
        let any = _mm256_or_si256(_mm256_or_si256(codes[0], codes[1]), codes[2]);
        let all = _mm256_and_si256(_mm256_and_si256(codes[0], codes[1]), codes[2]);
        let zero = _mm256_setzero_si256();
        let bad = _mm256_set1_epi32(i32::from(INVALID | CLIP_MASK));
        let mut simple = _mm256_and_si256(
            in_range,
            _mm256_cmpeq_epi32(_mm256_and_si256(any, bad), zero),
        );
        let mut keep = _mm256_cmpeq_epi32(all, zero);

        // Extents, then the area (exact in `i32` below the extent limits).
        let min3 = |v: &[__m256i; 3]| _mm256_min_epi32(_mm256_min_epi32(v[0], v[1]), v[2]);
        let max3 = |v: &[__m256i; 3]| _mm256_max_epi32(_mm256_max_epi32(v[0], v[1]), v[2]);
        let (lox, hix, loy, hiy) = (min3(&xs), max3(&xs), min3(&ys), max3(&ys));
        simple = _mm256_and_si256(
            simple,
            _mm256_cmpgt_epi32(_mm256_set1_epi32(MAX_EXTENT_X), _mm256_sub_epi32(hix, lox)),
        );
        simple = _mm256_and_si256(
            simple,
            _mm256_cmpgt_epi32(_mm256_set1_epi32(MAX_EXTENT_Y), _mm256_sub_epi32(hiy, loy)),
        );
        let (d1x, d1y) = (
            _mm256_sub_epi32(xs[1], xs[0]),
            _mm256_sub_epi32(ys[1], ys[0]),
        );
        let (d2x, d2y) = (
            _mm256_sub_epi32(xs[2], xs[0]),
            _mm256_sub_epi32(ys[2], ys[0]),
        );
        let area = _mm256_sub_epi32(_mm256_mullo_epi32(d1x, d2y), _mm256_mullo_epi32(d1y, d2x));
        let back = _mm256_cmpgt_epi32(area, zero);
        keep = _mm256_andnot_si256(_mm256_cmpeq_epi32(area, zero), keep);
        if cull_back {
            keep = _mm256_andnot_si256(back, keep);
        }

        // The pixel box (`pixel_range`): centres `ONE·x + HALF` inside `[lo, hi]`, clamped to the image.
        let one = 1i32 << SUBPIXEL_BITS;
        let half = one / 2;
        let range = |lo: __m256i, hi: __m256i, limit: u32| {
            let first = _mm256_srai_epi32::<{ SUBPIXEL_BITS as i32 }>(_mm256_add_epi32(
                lo,
                _mm256_set1_epi32(one - 1 - half),
            ));
            let last = _mm256_srai_epi32::<{ SUBPIXEL_BITS as i32 }>(_mm256_sub_epi32(
                hi,
                _mm256_set1_epi32(half),
            ));
            (
                _mm256_max_epi32(first, zero),
                _mm256_min_epi32(
                    _mm256_add_epi32(last, _mm256_set1_epi32(1)),
                    _mm256_set1_epi32(limit as i32),
                ),
            )
        };
        let (x0, x1) = range(lox, hix, width);
        let (y0, y1) = range(loy, hiy, height);
        keep = _mm256_and_si256(keep, _mm256_cmpgt_epi32(x1, x0));
        keep = _mm256_and_si256(keep, _mm256_cmpgt_epi32(y1, y0));
        Lanes {
            xs,
            ys,
            inv_w,
            d1x,
            d1y,
            d2x,
            d2y,
            area,
            back,
            simple,
            keep,
            x0,
            x1,
            y0,
            y1,
        }
    }
}

/// The heads of vertices `vi` (snapped x and y, `1 / w` and the outcode with its zero padding, see
/// [`Head`]) as four vectors of eight lanes: one load per vertex, then a transpose.
///
/// # Safety
/// The CPU must have AVX2, and every `vi` must be below `verts.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn load_head8(verts: &Vertices, vi: &[u32; LANES]) -> [__m256i; 4] {
    const _: () = assert!(
        std::mem::offset_of!(Head, fixed) == 0
            && std::mem::offset_of!(Head, inv_w) == 8
            && std::mem::offset_of!(Head, code) == 12
            && std::mem::offset_of!(Head, pad) == 14
            && size_of::<Head>() == 16
    );
    let base = verts.head.as_ptr();
    // SAFETY: each `vi` is in range, and a head's 16 bytes are all initialised fields.
    unsafe {
        let row = |l: usize| _mm_loadu_si128(base.add(vi[l] as usize).cast());
        let pair =
            |l: usize| _mm256_inserti128_si256::<1>(_mm256_castsi128_si256(row(l)), row(l + 4));
        let (a0, a1, a2, a3) = (pair(0), pair(1), pair(2), pair(3));
        // Per 128-bit half: a 4×4 transpose of 32-bit values.
        let (t0, t1) = (_mm256_unpacklo_epi32(a0, a1), _mm256_unpacklo_epi32(a2, a3));
        let (t2, t3) = (_mm256_unpackhi_epi32(a0, a1), _mm256_unpackhi_epi32(a2, a3));
        [
            _mm256_unpacklo_epi64(t0, t1),
            _mm256_unpackhi_epi64(t0, t1),
            _mm256_unpacklo_epi64(t2, t3),
            _mm256_unpackhi_epi64(t2, t3),
        ]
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

    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::mesh::Mesh;
    use crate::raster::coverage::Piece;
    use crate::raster::setup::{self, AttrPlanes, Band, Cull, PieceSink};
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

        fn draw_small(&mut self, batch: &Batch, l: usize, record: u32, blend: bool) {
            let attrs = blend.then(|| batch.attr_planes(l));
            let attrs = attrs.as_ref();
            let s = [0, 1, 2].map(|k| [i64::from(batch.s[k][0][l]), i64::from(batch.s[k][1][l])]);
            let b = crate::raster::coverage::PixelBox {
                x0: batch.bx[0][l],
                x1: batch.bx[1][l],
                y0: batch.bx[2][l],
                y1: batch.bx[3][l],
            };
            // The batch's union box holds the lane's box in the band, under a floor at most the lane's; the
            // stamp's first row's edge values are the edges' at that row.
            let [ux0, ux1, uy0, uy1] = batch.union;
            let [ys, ye] = [batch.rows[0][l], batch.rows[1][l]];
            assert!(
                b.y0 <= ys && ys < ye && ye <= b.y1,
                "rows {ys}..{ye} outside {b:?}"
            );
            assert!(
                ux0 <= b.x0 && b.x1 <= ux1 && uy0 <= ys && ye <= uy1,
                "union {:?} misses {b:?}",
                batch.union
            );
            for i in 0..3 {
                let [v, _, db] = batch.edge[i].map(|c| i64::from(c[l]));
                let start = i64::from(batch.edge_start[i][l]);
                assert_eq!(start, v + db * i64::from(ys - b.y0), "edge {i} at row {ys}");
            }
            assert!(batch.union_floor <= batch.floor[l]);
            let area = i64::from(batch.area[l]);
            let mut piece = Piece::in_box(s, area, b, record);
            piece.depth = batch.depth_plane(l);
            let want = piece.opposite_edges(area < 0);
            for (i, want) in want.iter().enumerate() {
                let got = batch.edge[i].map(|c| i64::from(c[l]));
                assert_eq!(&got, want, "edge opposite vertex {i} of {s:?}");
            }
            self.small += 1;
            self.pieces.push((piece, attrs.copied()));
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
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut rand = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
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
                    let mut g = setup::setup(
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
                let scalar = setup::bin_all(verts, &mesh.indices, cull, (w, h), 32, false);
                let kept =
                    |g: &setup::Geometry| g.kept().map(|k| (k.tri, k.facing)).collect::<Vec<_>>();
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
