//! The exact tests of eight triangles at once (x86-64 with AVX2), shared by the lane binning (`bin8.rs`) and
//! the lane setup (`setup8.rs`): `bin.rs`'s `classify` and the pixel box in lanes ([`classify8`]), on the
//! vertex indices [`fetch`] and [`checked_indices`] read and check. A lane is *simple* where the lanes decide
//! exactly: indices in range, every vertex valid and inside every clip plane, and extents below
//! [`MAX_EXTENT_X`] by [`MAX_EXTENT_Y`] fixed-point units (`setup8.rs`, *Why `i32` is exact*); elsewhere the
//! scalar path decides.
//!
//! The vertices are not gathered field by field (AVX2's gathers are slow on AMD's Zen cores): each vertex's
//! 16-byte head is loaded as one vector and eight of them transposed into lanes.
//!
//! This file is `unsafe` code: the AVX2 intrinsics, and loads from the vertex, normal and colour slices at
//! indices checked against their lengths first.

#![allow(unsafe_code)]
// `fetch` is also compiled elsewhere, unused.
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unused_imports))]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use crate::raster::batch::LANES;
use crate::raster::clip::{CLIP_MASK, INVALID};
use crate::raster::coverage::SUBPIXEL_BITS;
use crate::raster::projected::{Head, Vertices};

/// Largest x extent (exclusive, fixed point: 64 pixels) of a small triangle's vertices; see the module docs.
pub(crate) const MAX_EXTENT_X: i32 = 1 << 14;

/// Largest y extent (exclusive, fixed point: 256 pixels) of a small triangle's vertices.
pub(crate) const MAX_EXTENT_Y: i32 = 1 << 16;

/// The vertex indices `tri(l)` of lanes `l < n` (`n <= LANES`; `None` or not three values: invalid) per vertex,
/// per lane, with any at or past `vertices` (and those of a lane past `n`) replaced by 0, and the mask of lanes
/// whose indices are all in range (`classify`'s test).
#[inline(always)]
pub(crate) fn fetch<'i>(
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

/// The three vertices' indices `idx` of eight triangles as [`fetch`] returns them: any at or past `vertices`
/// replaced by 0, and the mask of lanes whose three are all in range.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn checked_indices(vertices: usize, idx: [__m256i; 3]) -> ([[u32; LANES]; 3], u32) {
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
pub(crate) struct Class8 {
    /// Snapped coordinates.
    pub(crate) xs: [__m256i; 3],
    pub(crate) ys: [__m256i; 3],
    /// The vertices' `1 / w`.
    pub(crate) inv_w: [__m256; 3],
    /// Edge vectors from vertex 0.
    pub(crate) d1x: __m256i,
    pub(crate) d1y: __m256i,
    pub(crate) d2x: __m256i,
    pub(crate) d2y: __m256i,
    /// Signed doubled area (exact where `simple`).
    pub(crate) area: __m256i,
    /// Area above zero: facing away.
    pub(crate) back: __m256i,
    /// Where the lanes decide exactly: the indices in range, every vertex valid and inside every clip plane,
    /// and the extents below [`MAX_EXTENT_X`] and [`MAX_EXTENT_Y`]. Elsewhere the scalar path must decide.
    pub(crate) simple: __m256i,
    /// Where `simple`: the triangle draws something (not wholly outside an image edge, nonzero area, not
    /// culled, a pixel centre in its box) — what `classify` and `PixelBox::of` accept.
    pub(crate) keep: __m256i,
    /// Pixel box.
    pub(crate) x0: __m256i,
    pub(crate) x1: __m256i,
    pub(crate) y0: __m256i,
    pub(crate) y1: __m256i,
}

/// The exact tests of `classify` and the pixel box of eight triangles with vertices `vi` (per vertex, per
/// lane; in range) of which the lanes `valid` have all their indices in range, in lanes.
///
/// # Safety
/// The CPU must have AVX2, and every `vi` must be below `verts.len()`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) unsafe fn classify8(
    verts: &Vertices,
    vi: &[[u32; LANES]; 3],
    valid: u32,
    cull_back: bool,
    width: u32,
    height: u32,
) -> Class8 {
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
        Class8 {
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
