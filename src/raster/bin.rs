//! Binning: the cheap, exact decisions for every triangle, and the binned frame the bands set up from.
//!
//! [`bin_frame`] tests every triangle on the vertex stage's exact values ([`classify`]: an out-of-range index,
//! a non-finite vertex, wholly outside one clip plane, zero snapped area, a culled back face; then a pixel box
//! with no pixel centre) and lists each survivor ([`Kept`]) under every band of rows its box touches; a
//! triangle touching a clip plane is listed under the bands its projected vertices span (every band when it
//! reaches behind the eye). The result is a [`Geometry`]: the vertices, the band lists and the attributes
//! every drawn triangle will blend ([`Attributes`]), which each band then sets up (`setup.rs`).
//!
//! Binning is split into chunks of consecutive triangles that run in parallel; every band list, and so every
//! band's pieces and records, keeps the input order, so the result does not depend on the number of threads.
//! With AVX2 the tests run on eight triangles at once (`lanes/bin8.rs`), the same decisions.

use glam::Vec3;
use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
use super::batch::LANES;
use super::clip::{CLIP_MASK, INVALID};
use super::coverage::{area, pixel_range};
use super::interp::{Attributes, vertex_normals};
#[cfg(target_arch = "x86_64")]
use super::lanes::bin8;
use super::projected::{Projected, Vertices};
use super::width::Lanes;
use crate::mesh::Mesh;

/// Which faces setup drops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cull {
    /// Draw both sides (open surfaces).
    None,
    /// Drop faces turned away from the viewer (closed solids).
    Back,
}

/// Triangles per parallel binning chunk.
const CHUNK: usize = 1 << 12;

/// Which way a binned triangle faces, as far as binning can tell.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Facing {
    /// Toward the viewer (known from the snapped area of an unclipped triangle).
    Front,
    /// Away from the viewer (only kept when drawing two-sided).
    Back,
    /// Not decided yet: the triangle touches a clip plane and its facing is found in setup.
    Unknown,
}

/// One triangle that survived binning: its index and facing (what Gouraud's choice of vertices to light needs),
/// and the bands its box touches.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Kept {
    /// Mesh triangle index.
    pub tri: u32,
    /// Its facing.
    pub facing: Facing,
    /// First band of its box.
    b0: u32,
    /// Last band of its box (inclusive).
    b1: u32,
}

/// Lists `k` as kept and counts it under each of its bands (`count[b + 1]` for band `b`: the counting sort's
/// first pass, done as the triangle is kept rather than in a second loop over the kept list).
#[inline(always)]
fn keep(kept: &mut Vec<Kept>, count: &mut [u32], k: Kept) {
    // Most triangles lie in one band. `b0..b1 + 1`, not `b0..=b1`: an inclusive range's iterator tests an
    // extra flag every step. `b1` is below the band count, so `b1 + 1` cannot overflow.
    if k.b0 == k.b1 {
        count[k.b0 as usize + 1] += 1;
    } else {
        for b in k.b0..k.b1 + 1 {
            count[b as usize + 1] += 1;
        }
    }
    kept.push(k);
}

/// The binned triangles of one run of [`CHUNK`] consecutive triangles.
pub(crate) struct BinChunk {
    /// Every triangle of the chunk that may draw something, in input order.
    kept: Vec<Kept>,
    /// The triangles per band, in input order (compressed rows: band `b` owns
    /// `band_items[band_start[b]..band_start[b + 1]]`), each as [`Binned`].
    band_start: Vec<u32>,
    band_items: Vec<Binned>,
}

/// A binned triangle as a band reads it: its index and its three vertex indices. The vertex indices are
/// copied here so that a band reads its triangles' indices in order, not scattered through the mesh's index
/// buffer (scattered loads, which miss the cache).
pub(crate) type Binned = [u32; 4];

impl BinChunk {
    /// The triangles of this chunk listed under band `b`, in input order.
    #[inline(always)]
    pub(crate) fn band(&self, b: usize) -> &[Binned] {
        match self.band_start.get(b..b + 2) {
            Some(&[s, e]) => &self.band_items[s as usize..e as usize],
            _ => &[],
        }
    }
}

/// A frame's geometry after the vertex stage and binning: every band sets up its own triangles from it
/// ([`Geometry::setup_band`]), so pieces and shade records are made where they are used and never travel
/// through memory between stages.
pub(crate) struct Geometry<'a> {
    pub(crate) verts: Vertices,
    pub(crate) cull: Cull,
    pub(crate) width: u32,
    pub(crate) height: u32,
    /// Rows per band the triangles are binned by.
    pub band_rows: u32,
    pub(crate) chunks: Vec<BinChunk>,
    /// The vertex attributes every drawn triangle blends into [`AttrPlanes`](super::interp::AttrPlanes) (Phong without a surface point:
    /// normals; Gouraud: colours), set by [`Geometry::interpolate_normals`] or
    /// [`Geometry::interpolate_colors`].
    pub(crate) attrs: Option<Attributes<'a>>,
    /// Whether drawn triangles get shade records (and the depth pass writes record ids): always, unless the
    /// frame was told the resolve reads only the blended attributes.
    pub(crate) records: bool,
    /// The plan's width allows the AVX2 kernels (and the CPU has them): bands set up eight small triangles at
    /// a time and the depth pass stamps.
    pub(crate) avx2: bool,
}

impl<'a> Geometry<'a> {
    /// Gives every drawn triangle [`AttrPlanes`](super::interp::AttrPlanes) blending `mesh`'s vertex normals (the mesh the geometry was
    /// made from), so the depth pass can write each pixel's normal. Without `records` no shade record is made
    /// and no record id written: the resolve from normals reads neither (only the pixel-by-pixel reference
    /// resolve, in tests, does).
    pub(crate) fn interpolate_normals(&mut self, mesh: &'a Mesh, records: bool) {
        self.attrs = Some(Attributes::Normals(vertex_normals(mesh)));
        self.records = records;
    }

    /// Gives every drawn triangle [`AttrPlanes`](super::interp::AttrPlanes) blending the lit vertex colours `front` (and `back`, for
    /// faces seen from behind; one per vertex of the mesh the geometry was made from) with a one, so the
    /// depth pass can write each pixel's blend and the resolve divide it. `records` as in
    /// [`Geometry::interpolate_normals`].
    pub(crate) fn interpolate_colors(&mut self, front: Vec<Vec3>, back: Vec<Vec3>, records: bool) {
        self.attrs = Some(Attributes::Colors { front, back });
        self.records = records;
    }

    /// Whether drawn triangles get shade records and the depth pass writes record ids.
    pub(crate) fn has_records(&self) -> bool {
        self.records
    }

    /// Whether triangles get [`AttrPlanes`] of normals ([`Geometry::interpolate_normals`]).
    #[cfg(test)]
    pub(crate) fn has_normals(&self) -> bool {
        matches!(self.attrs, Some(Attributes::Normals(_)))
    }

    /// How many triangles are binned under band `b`: the scheduler's estimate of the band's cost.
    pub(crate) fn band_len(&self, b: usize) -> usize {
        self.chunks.iter().map(|c| c.band(b).len()).sum()
    }

    /// How many components the depth pass writes per pixel: those of the attributes, 0 without.
    pub(crate) fn attr_components(&self) -> usize {
        self.attrs.as_ref().map_or(0, Attributes::components)
    }

    /// Whether bands set up eight small triangles at a time and the depth pass stamps (the plan's width).
    pub(crate) fn avx2(&self) -> bool {
        self.avx2
    }

    /// Every band's list of triangles, in band order (tests of binning).
    #[cfg(test)]
    pub(crate) fn band_lists(&self) -> Vec<Vec<u32>> {
        let bands = self.height.div_ceil(self.band_rows) as usize;
        (0..bands)
            .map(|b| {
                self.chunks
                    .iter()
                    .flat_map(|c| c.band(b))
                    .map(|item| item[0])
                    .collect()
            })
            .collect()
    }

    /// Every triangle that survived binning, in input order.
    #[cfg(test)]
    pub(crate) fn kept(&self) -> impl Iterator<Item = &Kept> {
        self.chunks.iter().flat_map(|c| &c.kept)
    }

    /// The triangles that survived binning, one slice per binning chunk, in parallel.
    pub(crate) fn kept_chunks(&self) -> impl ParallelIterator<Item = &[Kept]> {
        self.chunks.par_iter().with_max_len(1).map(|c| &c.kept[..])
    }
}

/// Bins every triangle `indices[3t..3t+3]` over `verts` for a `width`×`height` image into bands of
/// `band_rows` rows. Triangles with an out-of-range index, a non-finite vertex, wholly outside one clip plane,
/// with zero snapped area, culled, or with no pixel centre in their box are dropped here; so are a trailing
/// partial triangle and triangles beyond the 2³² − 1st (ids are `u32`). An unclipped triangle is listed under
/// the bands its pixel box touches; one touching a clip plane (rare: it crosses the near or far plane or the
/// guard band) under the bands its projected vertices span when it lies in front of the eye, under every band
/// when it reaches behind the eye, and each band's setup clips it.
pub(crate) fn bin_frame<'a>(
    verts: Vertices,
    indices: &'a [u32],
    cull: Cull,
    width: u32,
    height: u32,
    band_rows: u32,
    lanes: Lanes,
) -> Geometry<'a> {
    bin_all(
        verts,
        indices,
        cull,
        (width, height),
        band_rows,
        lanes.avx2(),
    )
}

/// [`bin_frame`], binning (and later setting up) eight triangles at a time where `allow_batch` (the plan's lanes
/// say AVX2, which [`Lanes::avx2`] grants only on a CPU that has it; tests pass `false` to compare).
pub(crate) fn bin_all<'a>(
    verts: Vertices,
    indices: &'a [u32],
    cull: Cull,
    (width, height): (u32, u32),
    band_rows: u32,
    allow_batch: bool,
) -> Geometry<'a> {
    let band_rows = band_rows.max(1);
    let bands = height.div_ceil(band_rows) as usize;
    let triangles = (indices.len() / 3).min(u32::MAX as usize);
    // Eight triangles at a time in SIMD lanes where the CPU has AVX2 (`lanes/bin8.rs`): the same decisions.
    #[cfg(target_arch = "x86_64")]
    let batched = allow_batch
        && Lanes::cpu().avx2()
        && !verts.is_empty()
        && height > 0
        && band_rows.is_power_of_two();
    #[cfg(not(target_arch = "x86_64"))]
    let batched = {
        let _ = allow_batch;
        false
    };
    let chunk = |c: usize| {
        let range = c * CHUNK..((c + 1) * CHUNK).min(triangles);
        let mut kept = Vec::with_capacity(range.len());
        // A counting sort of the kept triangles by band, so every band's list is in input order: the counts
        // are taken as triangles are kept.
        let mut start = vec![0u32; bands + 1];
        let (triples, _) = indices[3 * range.start..3 * range.end].as_chunks::<3>();
        if batched {
            // Only x86-64 batches (`batched` is false elsewhere).
            #[cfg(target_arch = "x86_64")]
            bin_chunk8(
                &verts,
                indices,
                range.clone(),
                cull,
                (width, height),
                band_rows,
                &mut kept,
                &mut start,
            );
        } else {
            for (t, &idx) in range.zip(triples) {
                if let Some((facing, b0, b1)) = bin(&verts, idx, cull, width, height, band_rows) {
                    let tri = t as u32;
                    keep(
                        &mut kept,
                        &mut start,
                        Kept {
                            tri,
                            facing,
                            b0,
                            b1,
                        },
                    );
                }
            }
        }
        for b in 0..bands {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        // Uninitialised, not zeroed: every slot is written below, so zeroing would be a `memset` for nothing.
        let n_items = start[bands] as usize;
        let mut items: Vec<Binned> = Vec::with_capacity(n_items);
        let slots = &mut items.spare_capacity_mut()[..n_items];
        for &Kept { tri, b0, b1, .. } in &kept {
            let t = tri as usize;
            // One bounds check for the three indices, not one each.
            let &[i0, i1, i2]: &[u32; 3] = indices[3 * t..3 * t + 3].try_into().unwrap();
            let item = [tri, i0, i1, i2];
            if b0 == b1 {
                let f = &mut fill[b0 as usize];
                slots[*f as usize].write(item);
                *f += 1;
                continue;
            }
            for b in b0..b1 + 1 {
                slots[fill[b as usize] as usize].write(item);
                fill[b as usize] += 1;
            }
        }
        // SAFETY: slots `0..n_items` are all initialised. Band `b`'s triangles went to `start[b]..`, one slot
        // each, and there are exactly `start[b + 1] − start[b]` of them (the counts above), so the bands'
        // ranges tile `0..n_items` and every slot was written once.
        #[allow(unsafe_code)]
        unsafe {
            items.set_len(n_items);
        }
        BinChunk {
            kept,
            band_start: start,
            band_items: items,
        }
    };
    let n_chunks = triangles.div_ceil(CHUNK);
    let chunks: Vec<BinChunk> = if n_chunks <= 1 || bands == 0 {
        (0..n_chunks).map(chunk).collect()
    } else {
        (0..n_chunks)
            .into_par_iter()
            .with_max_len(1)
            .map(chunk)
            .collect()
    };
    Geometry {
        verts,
        cull,
        width,
        height,
        band_rows,
        chunks,
        attrs: None,
        records: true,
        avx2: allow_batch && Lanes::cpu().avx2(),
    }
}

/// Binning of the triangles `range` with [`bin8::bin8`], eight at a time: where the lanes cannot decide a
/// triangle exactly (an invalid, clipped or large one) [`bin`] does, in its place in the order.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code, clippy::too_many_arguments)]
fn bin_chunk8(
    verts: &Vertices,
    indices: &[u32],
    range: std::ops::Range<usize>,
    cull: Cull,
    (width, height): (u32, u32),
    band_rows: u32,
    kept: &mut Vec<Kept>,
    count: &mut [u32],
) {
    let shift = band_rows.trailing_zeros();
    let mut t0 = range.start;
    while t0 < range.end {
        let n = (range.end - t0).min(LANES);
        // SAFETY: `setup` checked AVX2 and a nonempty `verts`.
        let bins = unsafe {
            bin8::bin8(
                verts,
                indices,
                t0 as u32,
                n,
                cull == Cull::Back,
                width,
                height,
                shift,
            )
        };
        // Lane `l`'s triangle, where the lanes decided and kept it.
        let lane = |l: usize| Kept {
            tri: (t0 + l) as u32,
            facing: if bins.back & (1 << l) != 0 {
                Facing::Back
            } else {
                Facing::Front
            },
            b0: bins.b0[l],
            b1: bins.b1[l],
        };
        let all = (1u32 << n) - 1;
        if bins.simple & all == all {
            // The lanes decided every triangle (nearly always): visit only the kept ones.
            let mut lanes = bins.keep & all;
            while lanes != 0 {
                let l = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                keep(kept, count, lane(l));
            }
            t0 += n;
            continue;
        }
        for l in 0..n {
            let t = t0 + l;
            let bit = 1u32 << l;
            if bins.simple & bit != 0 {
                if bins.keep & bit != 0 {
                    keep(kept, count, lane(l));
                }
                continue;
            }
            let idx = [indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]];
            if let Some((facing, b0, b1)) = bin(verts, idx, cull, width, height, band_rows) {
                keep(
                    kept,
                    count,
                    Kept {
                        tri: t as u32,
                        facing,
                        b0,
                        b1,
                    },
                );
            }
        }
        t0 += n;
    }
}

/// What the exact tests on the vertex stage's values decide about a triangle; binning and setup both start
/// with [`classify`], so binning drops nothing that setup would draw.
pub(crate) enum Class {
    /// Inside every clip plane: the snapped vertices, their signed doubled area (nonzero) and the facing.
    Unclipped {
        s: [[i64; 2]; 3],
        area: i64,
        back: bool,
    },
    /// Touching a clip plane (outcodes `any`): clipped in setup, where its facing is decided.
    Clipped { any: u16 },
}

/// The triangle with vertex indices `idx`, its vertices and its [`Class`]; `None` when it cannot draw anything
/// (an out-of-range index, a non-finite vertex, wholly outside one clip plane, zero snapped area, or a culled
/// back face).
#[inline(always)]
pub(crate) fn classify(
    verts: &Vertices,
    idx: [u32; 3],
    cull: Cull,
) -> Option<([Projected; 3], Class)> {
    // One test of the largest index rather than three short-circuit ones, and `|` rather than `||` below: this
    // runs for every triangle in binning and again in setup.
    if idx[0].max(idx[1]).max(idx[2]) as usize >= verts.len() {
        return None;
    }
    let v = idx.map(|i| verts.get(i as usize));
    let any = v[0].head.code | v[1].head.code | v[2].head.code;
    if (any & INVALID != 0) | (v[0].head.code & v[1].head.code & v[2].head.code != 0) {
        return None;
    }
    if any & CLIP_MASK != 0 {
        return Some((v, Class::Clipped { any }));
    }
    // Wholly inside: snapped by the vertex stage; decide the facing on the exact snapped area.
    let s = v.map(|v| v.head.fixed.map(i64::from));
    let area = area(&s);
    let back = area > 0;
    if area == 0 || (back && cull == Cull::Back) {
        return None;
    }
    Some((v, Class::Unclipped { s, area, back }))
}

/// The binning test of one triangle: `None` when it cannot draw anything, else its facing and the first and
/// last band (inclusive) it may cover.
#[inline]
fn bin(
    verts: &Vertices,
    idx: [u32; 3],
    cull: Cull,
    width: u32,
    height: u32,
    band_rows: u32,
) -> Option<(Facing, u32, u32)> {
    if height == 0 {
        return None;
    }
    let (v, class) = classify(verts, idx, cull)?;
    let Class::Unclipped { s, back, .. } = class else {
        let last = (height - 1) / band_rows;
        // In front of the eye plane (every w > 0) the clipped polygon, a part of the triangle, projects inside
        // the projected vertices' y range; a pixel of margin covers the rounding of the divides. Otherwise
        // (a vertex at or behind the eye) its projection is unbounded: every band.
        let w = v.map(|v| v.pos.w);
        if !(w[0] > 0.0 && w[1] > 0.0 && w[2] > 0.0) {
            return Some((Facing::Unknown, 0, last));
        }
        let y = v.map(|v| v.pos.y / v.pos.w);
        let (lo, hi) = (y[0].min(y[1]).min(y[2]), y[0].max(y[1]).max(y[2]));
        // `as` saturates (NaN to 0), so extreme values clamp to the image's bands.
        let band = |y: f32| ((y / band_rows as f32).floor().max(0.0) as u32).min(last);
        if hi < -1.0 || lo > height as f32 + 1.0 {
            return None; // wholly above or below the image
        }
        return Some((Facing::Unknown, band(lo - 1.0), band(hi + 1.0)));
    };
    let (x0, x1) = pixel_range(s.map(|v| v[0]), width);
    let (y0, y1) = pixel_range(s.map(|v| v[1]), height);
    if x0 >= x1 || y0 >= y1 {
        return None;
    }
    let facing = if back { Facing::Back } else { Facing::Front };
    // `0 <= y0 < y1 <= height < 2³²`: `u32` division, a shift for the usual power-of-two band height (a
    // division per triangle is slow; the test is the same for every triangle, so it predicts).
    let band = |y: u32| {
        if band_rows.is_power_of_two() {
            y >> band_rows.trailing_zeros()
        } else {
            y / band_rows
        }
    };
    Some((facing, band(y0 as u32), band((y1 - 1) as u32)))
}
