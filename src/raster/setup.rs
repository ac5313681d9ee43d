//! Triangle setup: reject, cull, clip, snap, and build the coverage pieces and the shade record of each triangle.
//!
//! The common case — all three vertices inside every clip plane — is snapped directly and its facing is the sign
//! of its snapped area. A triangle touching a clip plane is clipped first and its facing is the sign of its
//! homogeneous determinant (valid across the eye plane); its polygon is fanned into pieces. Either way the
//! triangle's perspective planes ([`PerspectivePlanes`]) come from the *unclipped* homogeneous vertices, and a
//! piece whose snapped area disagrees with the facing (a sliver folded by snapping) is dropped.
//!
//! Work is split into chunks of consecutive triangles that run in parallel; records and pieces keep the input
//! order, so the result does not depend on the number of threads.

use glam::{DVec3, Vec3A, Vec4};
use rayon::prelude::*;

use super::clip::{self, CLIP_MASK, INVALID, MAX_POLY};
use super::coverage::{DepthPlane, Piece, area, snap};
use super::vertex::{self, Vertices};

/// Which faces setup drops.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Cull {
    /// Draw both sides (open surfaces).
    None,
    /// Drop faces turned away from the viewer (closed solids).
    Back,
}

/// log₂ of the triangles per parallel setup chunk.
const CHUNK_BITS: u32 = 12;
/// Triangles per parallel setup chunk (2¹²: with `u32` record ids that allows 2²⁰ chunks, every `u32` triangle).
const CHUNK: usize = 1 << CHUNK_BITS;

/// Perspective-correct barycentric weights of one triangle over the image.
///
/// For homogeneous pixel-space vertices `r_i = (X_i·w_i, Y_i·w_i, w_i)` the functions
/// `e_i(X, Y) = λ_i / w` — the barycentrics divided by `w` — are affine in pixel coordinates:
/// `e = M⁻ᵀ·(X, Y, 1)` with `M` the matrix of rows `r_i`. They are stored (scaled by an arbitrary positive
/// factor, which the renormalisation removes) relative to an origin pixel for precision, and renormalised per
/// pixel: `λ_i = e_i / Σ e_j`. This is valid for any triangle whose visible part has `w > 0`, clipped or not.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PerspectivePlanes {
    /// Per vertex `[e at origin, ∂e/∂x, ∂e/∂y]`.
    e: [[f32; 3]; 3],
    /// Origin pixel column.
    ox: i32,
    /// Origin pixel row.
    oy: i32,
}

impl PerspectivePlanes {
    /// The planes of a triangle given by glam's directx clip-space vertices (`camera.view_projection(aspect) ·
    /// p`) for a `width`×`height` image, with origin pixel (0, 0); `None` when the triangle is edge-on to the
    /// eye (zero homogeneous determinant) or not finite.
    pub fn new(clip: [Vec4; 3], width: u32, height: u32) -> Option<PerspectivePlanes> {
        let m = vertex::viewport(width, height);
        Homogeneous::new(clip.map(|v| m * v))?.planes(0, 0)
    }

    /// Perspective-correct weights `λ` (summing to 1) at the centre of pixel `(x, y)`. Negative `λ/w` (a pixel
    /// centre a rounding error outside the unsnapped triangle) are clamped to 0 before renormalising, so the
    /// weights are always finite, in `[0, 1]`.
    #[inline]
    pub fn weights(&self, x: i32, y: i32) -> [f32; 3] {
        self.row(y).weights(x).to_array()
    }

    /// The planes restricted to row `y`: what a run of pixels of this triangle along the row shares.
    #[inline(always)]
    pub(crate) fn row(&self, y: i32) -> RowPlanes {
        let dy = (y - self.oy) as f32;
        RowPlanes {
            e: Vec3A::from_array(self.e.map(|[c, _, b]| c + b * dy)),
            a: Vec3A::from_array(self.e.map(|[_, a, _]| a)),
            ox: self.ox,
        }
    }
}

/// [`PerspectivePlanes`] along one row: `e_i(x) = e_i + a_i·(x − ox)`, the three `i` in SIMD lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RowPlanes {
    e: Vec3A,
    a: Vec3A,
    ox: i32,
}

impl RowPlanes {
    /// `λ_i / w` up to a common positive factor, clamped at 0 (NaN too), at the centre of pixel `x`.
    #[inline(always)]
    pub(crate) fn raw(&self, x: i32) -> Vec3A {
        (self.e + self.a * (x - self.ox) as f32).max(Vec3A::ZERO)
    }

    /// [`RowPlanes::raw`] at the four pixels `x..x + 4`, structure-of-arrays (`[λ_0/w, λ_1/w, λ_2/w]`, lane
    /// `i` for pixel `x + i`): the same float operations per lane, so lane `i` equals `raw(x + i)` bit for bit.
    #[inline(always)]
    pub(crate) fn raw4(&self, x: i32) -> [Vec4; 3] {
        let k = x - self.ox;
        let k = Vec4::new(k as f32, (k + 1) as f32, (k + 2) as f32, (k + 3) as f32);
        let (e, a) = (self.e.to_array(), self.a.to_array());
        [0, 1, 2].map(|i| (Vec4::splat(e[i]) + Vec4::splat(a[i]) * k).max(Vec4::ZERO))
    }

    /// The renormalised weights `λ` at the centre of pixel `x` (see [`PerspectivePlanes::weights`]).
    #[inline(always)]
    pub(crate) fn weights(&self, x: i32) -> Vec3A {
        let e = self.raw(x);
        let s = e.element_sum();
        if s > 0.0 {
            e * (1.0 / s)
        } else {
            Vec3A::splat(1.0 / 3.0)
        }
    }
}

/// The homogeneous setup of a triangle in f64: `e_i(X, Y) = cof_i · (X, Y, 1) / det`.
struct Homogeneous {
    /// Cofactor rows `r_{i+1} × r_{i+2}`.
    cof: [DVec3; 3],
    /// `det M = r_0 · (r_1 × r_2)`: negative for a triangle facing the viewer.
    det: f64,
    /// `1 / det`.
    inv_det: f64,
}

impl Homogeneous {
    #[inline]
    fn new(h: [Vec4; 3]) -> Option<Homogeneous> {
        let r = h.map(|v| DVec3::new(f64::from(v.x), f64::from(v.y), f64::from(v.w)));
        let cof = [r[1].cross(r[2]), r[2].cross(r[0]), r[0].cross(r[1])];
        let det = r[0].dot(cof[0]);
        let inv_det = 1.0 / det;
        (det != 0.0 && inv_det.is_finite()).then_some(Homogeneous { cof, det, inv_det })
    }

    /// `[value at the centre of pixel (ox, oy), ∂/∂x, ∂/∂y]` of the affine function `c · (X, Y, 1)`.
    #[inline]
    fn at(c: DVec3, ox: i32, oy: i32) -> [f64; 3] {
        let (x, y) = (f64::from(ox) + 0.5, f64::from(oy) + 0.5);
        [c.x * x + c.y * y + c.z, c.x, c.y]
    }

    /// The planes `e_i` relative to pixel `(ox, oy)`, scaled by a positive factor that brings the largest
    /// coefficient to 1 (the renormalisation in [`PerspectivePlanes::weights`] removes it).
    #[inline]
    fn planes(&self, ox: i32, oy: i32) -> Option<PerspectivePlanes> {
        let p = self.cof.map(|c| Self::at(c, ox, oy));
        // `if` rather than `f64::max`, whose NaN handling costs instructions: everything here is finite.
        let max = p
            .iter()
            .flatten()
            .fold(0.0f64, |m, v| if v.abs() > m { v.abs() } else { m });
        let scale = 1.0f64.copysign(self.det) / max;
        if !(max > 0.0 && scale.is_finite()) {
            return None;
        }
        let e = p.map(|row| row.map(|v| (v * scale) as f32));
        Some(PerspectivePlanes { e, ox, oy })
    }

    /// Depth `z(X, Y) = Σ e_i z_i` (clip z; affine in pixel space) relative to pixel `(ox, oy)`.
    #[inline]
    fn depth(&self, z: [f32; 3], ox: i32, oy: i32) -> Option<DepthPlane> {
        let zc = (0..3).fold(DVec3::ZERO, |acc, i| acc + self.cof[i] * f64::from(z[i]));
        let [z0, dzdx, dzdy] = Self::at(zc * self.inv_det, ox, oy).map(|v| v as f32);
        (z0.is_finite() && dzdx.is_finite() && dzdy.is_finite()).then_some(DepthPlane {
            z0,
            dzdx,
            dzdy,
        })
    }
}

/// What the resolve stage needs of one drawn triangle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadeRecord {
    /// Perspective-correct barycentrics over the image.
    pub planes: PerspectivePlanes,
    /// Mesh vertex indices, in the mesh's order (the order the planes refer to).
    pub verts: [u32; 3],
    /// Mesh triangle index.
    pub tri: u32,
    /// True when the triangle faces away from the viewer (only for two-sided drawing): normals are flipped.
    pub back: bool,
    /// The faceted colour (filled by the shade stage when the mode is faceted).
    pub flat: [f32; 3],
}

/// The pieces and records of one run of [`CHUNK`] consecutive triangles.
pub(crate) struct Chunk {
    /// Coverage pieces; several per triangle only when it was clipped.
    pub pieces: Vec<Piece>,
    /// One shade record per drawn triangle.
    pub records: Vec<ShadeRecord>,
    /// The chunk's pieces binned per band, in order (compressed rows: band `b` owns
    /// `band_items[band_start[b]..band_start[b + 1]]`, indices into `pieces`). Binning here, inside the
    /// parallel setup, leaves no serial pass between setup and the bands.
    band_start: Vec<u32>,
    band_items: Vec<u32>,
}

impl Chunk {
    /// Lists every piece under each band of `rows` rows it touches (a counting sort, so in input order).
    fn bin(&mut self, rows: u32, bands: usize) {
        let span = |p: &Piece| (p.y0 as u32 / rows) as usize..=((p.y1 as u32 - 1) / rows) as usize;
        let mut start = vec![0u32; bands + 1];
        for p in &self.pieces {
            for b in span(p) {
                start[b + 1] += 1;
            }
        }
        for b in 0..bands {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut items = vec![0; start[bands] as usize];
        for (i, p) in self.pieces.iter().enumerate() {
            for b in span(p) {
                items[fill[b] as usize] = i as u32;
                fill[b] += 1;
            }
        }
        self.band_start = start;
        self.band_items = items;
    }

    /// Calls `f` on every piece touching band `b`, in input order.
    #[inline(always)]
    fn for_each_in_band(&self, b: usize, f: &mut impl FnMut(&Piece)) {
        let items = match self.band_start.get(b..b + 2) {
            Some(&[s, e]) => &self.band_items[s as usize..e as usize],
            _ => &[],
        };
        for &i in items {
            f(&self.pieces[i as usize]);
        }
    }
}

/// Everything setup produced, in input order, kept in its chunks (no concatenation copy).
///
/// A record id is `chunk << CHUNK_BITS | index` (a chunk has at most [`CHUNK`] records).
pub(crate) struct Geometry {
    /// Per chunk of triangles, in order.
    pub chunks: Vec<Chunk>,
    /// Triangles that produced at least one piece.
    pub drawn: usize,
    /// Rows per band the pieces are binned by.
    pub band_rows: u32,
}

impl Geometry {
    /// The record with id `id`.
    #[inline(always)]
    pub(crate) fn record(&self, id: u32) -> &ShadeRecord {
        &self.chunks[(id >> CHUNK_BITS) as usize].records[(id & (CHUNK as u32 - 1)) as usize]
    }

    /// Calls `f` on every piece touching band `b` (rows `b·band_rows..`), in input order. (Nested loops rather
    /// than a flattening iterator, whose `next` the compiler does not inline.)
    #[inline(always)]
    pub(crate) fn for_each_in_band(&self, b: usize, mut f: impl FnMut(&Piece)) {
        for c in &self.chunks {
            c.for_each_in_band(b, &mut f);
        }
    }
}

/// Sets up every triangle `indices[3t..3t+3]` over `verts` for a `width`×`height` image and bins the pieces
/// into bands of `band_rows` rows. Out-of-range indices and a trailing partial triangle are skipped; so are
/// triangles beyond the 2³² − 1st (ids are `u32`).
pub(crate) fn setup(
    verts: &Vertices,
    indices: &[u32],
    cull: Cull,
    width: u32,
    height: u32,
    band_rows: u32,
) -> Geometry {
    let band_rows = band_rows.max(1);
    let bands = height.div_ceil(band_rows) as usize;
    let triangles = (indices.len() / 3).min(u32::MAX as usize);
    let chunk = |c: usize| {
        let range = c * CHUNK..((c + 1) * CHUNK).min(triangles);
        // Most triangles give one piece at most; reserving that avoids regrowing (and copying) the vectors.
        let mut out = Chunk {
            pieces: Vec::with_capacity(range.len()),
            records: Vec::with_capacity(range.len()),
            band_start: Vec::new(),
            band_items: Vec::new(),
        };
        let base = (c << CHUNK_BITS) as u32;
        for t in range {
            let idx = [indices[3 * t], indices[3 * t + 1], indices[3 * t + 2]];
            triangle(verts, t as u32, idx, cull, width, height, base, &mut out);
        }
        out
    };
    let n_chunks = triangles.div_ceil(CHUNK);
    let chunks: Vec<Chunk> = if n_chunks <= 1 {
        (0..n_chunks).map(chunk).collect()
    } else {
        (0..n_chunks).into_par_iter().map(chunk).collect()
    };
    let mut chunks = chunks;
    chunks.par_iter_mut().for_each(|c| c.bin(band_rows, bands));
    let drawn = chunks.iter().map(|c| c.records.len()).sum();
    Geometry {
        chunks,
        drawn,
        band_rows,
    }
}

/// Sets up one triangle, appending its pieces and its record (id `base | index`) to `out`.
#[allow(clippy::too_many_arguments)]
#[inline]
fn triangle(
    verts: &Vertices,
    tri: u32,
    idx: [u32; 3],
    cull: Cull,
    width: u32,
    height: u32,
    base: u32,
    out: &mut Chunk,
) {
    let Chunk {
        pieces, records, ..
    } = out;
    let n = verts.len();
    if idx.iter().any(|&i| i as usize >= n) {
        return;
    }
    let v = idx.map(|i| verts.v[i as usize]);
    let code = v.map(|v| v.code);
    let any = code[0] | code[1] | code[2];
    if any & INVALID != 0 || code[0] & code[1] & code[2] != 0 {
        return; // a non-finite vertex, or wholly outside one plane
    }
    let h = v.map(|v| v.pos);
    let z = h.map(|v| v.z);
    let record = base | records.len() as u32;
    let back;
    let planes;
    if any & CLIP_MASK == 0 {
        // Wholly inside: snapped by the vertex stage; decide the facing on the exact snapped area.
        let s = v.map(|v| v.fixed.map(i64::from));
        let a = area(&s);
        back = a > 0;
        if a == 0 || (back && cull == Cull::Back) {
            return;
        }
        let Some(mut piece) = Piece::new(s, back, width, height, record) else {
            return;
        };
        let Some(hom) = Homogeneous::new(h) else {
            return;
        };
        if (hom.det > 0.0) != back {
            return; // snapping folded a sliver over
        }
        let (Some(p), Some(d)) = (
            hom.planes(piece.x0, piece.y0),
            hom.depth(z, piece.x0, piece.y0),
        ) else {
            return;
        };
        planes = p;
        piece.depth = d;
        pieces.push(piece);
    } else {
        let Some(hom) = Homogeneous::new(h) else {
            return;
        };
        back = hom.det > 0.0;
        if back && cull == Cull::Back {
            return;
        }
        let poly = clip::clip_triangle(h, any & CLIP_MASK, width as f32, height as f32);
        if poly.len < 3 {
            return;
        }
        let mut s = [[0i64; 2]; MAX_POLY];
        for (dst, v) in s.iter_mut().zip(&poly.v[..poly.len]) {
            *dst = [snap(v.x / v.w), snap(v.y / v.w)];
        }
        let first = pieces.len();
        for k in 1..poly.len - 1 {
            if let Some(piece) = Piece::new([s[0], s[k], s[k + 1]], back, width, height, record) {
                pieces.push(piece);
            }
        }
        let mine = &mut pieces[first..];
        let origin = mine
            .iter()
            .map(|p| (p.x0, p.y0))
            .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1)));
        let Some((ox, oy)) = origin else { return };
        let Some(p) = hom.planes(ox, oy) else {
            pieces.truncate(first);
            return;
        };
        for piece in mine.iter_mut() {
            match hom.depth(z, piece.x0, piece.y0) {
                Some(d) => piece.depth = d,
                None => {
                    pieces.truncate(first);
                    return;
                }
            }
        }
        planes = p;
    }
    records.push(ShadeRecord {
        planes,
        verts: idx,
        tri,
        back,
        flat: [0.0; 3],
    });
}
