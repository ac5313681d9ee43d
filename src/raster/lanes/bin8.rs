//! Binning eight triangles at once (x86-64 with AVX2): `bin.rs`'s test of eight consecutive triangles in
//! lanes ([`bin8`]), the same decisions. A lane the lanes cannot decide exactly (an invalid, clipped or
//! large triangle) is left to the scalar test, in its place in the order.
//!
//! This file is `unsafe` code: the AVX2 intrinsics, and loads from the vertex, normal and colour slices at
//! indices checked against their lengths first.

#![allow(unsafe_code)]
// Elsewhere only `Bins` is compiled, unused.
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code, unused_imports))]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::classify8::fetch;
#[cfg(target_arch = "x86_64")]
use super::classify8::{checked_indices, classify8};
use crate::raster::batch::LANES;
use crate::raster::projected::Vertices;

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

/// The binning test (`bin.rs`'s `bin`) of triangles `t0..t0 + n` (`n <= LANES`, every one below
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
