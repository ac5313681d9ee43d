//! Binning and triangle setup: reject, cull, clip, snap, and build the coverage pieces and the shade record of
//! each triangle.
//!
//! Binning ([`setup`]) makes the cheap decisions for every triangle and lists the survivors per band; a band then
//! sets up its own triangles ([`Geometry::setup_band`]) just before drawing them.
//!
//! The common case — all three vertices inside every clip plane — is snapped by the vertex stage; its facing
//! is the sign of its exact snapped area, and its perspective planes and depth plane are those of the snapped
//! triangle (from its integer edge functions and the vertices' `1/w` and `z/w`). A triangle touching a clip
//! plane is clipped first and its facing is the sign of its homogeneous determinant (valid across the eye
//! plane); its polygon is fanned into pieces, a piece whose snapped area disagrees with the facing (a sliver
//! folded by snapping) is dropped, and its planes ([`PerspectivePlanes`]) come from the *unclipped*
//! homogeneous vertices.
//!
//! Binning is split into chunks of consecutive triangles that run in parallel; every band list, and so every
//! band's pieces and records, keeps the input order, so the result does not depend on the number of threads.

use std::borrow::Cow;

use glam::{DVec3, Vec3, Vec3A, Vec4};
use rayon::prelude::*;

use super::clip::{self, CLIP_MASK, INVALID, MAX_POLY};
use super::coverage::{DepthPlane, Piece, PixelBox, SUBPIXEL_BITS, area, pixel_range, snap};
use super::projected::{Projected, Vertices, viewport};
use super::setup8;
use super::setup8::Batch;
#[cfg(target_arch = "x86_64")]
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
        let m = viewport(width, height);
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

/// A blend `Σ_i e_i·A_i` of four-component vertex attributes `A_i` over a triangle (the `e_i = λ_i / w` of its
/// [`PerspectivePlanes`]): affine in pixel space, so each component is a plane, relative to the perspective
/// planes' origin pixel. Two uses ([`Attributes`]):
///
/// - **Phong** without a surface point: `A_i = (N_i, 0)`, the vertex normals (turned over for a back face).
///   Only the blend's direction matters: the common factor `Σ e_j` that would make it the perspective-correct
///   blend is positive, and the renormalisation removes it.
/// - **Gouraud**: `A_i = (C_i, 1)`, the lit vertex colours and a one, whose blend is that factor `Σ e_j`: the
///   perspective-correct colour is the first three components over the fourth.
///
/// The depth pass writes the winner's blend per pixel and the resolve uses it as it is. Every user evaluates
/// it with the same float operations — [`AttrPlanes::row`], then [`AttrRow::at`] — so the stamp, the spans
/// and the pixel-by-pixel resolve agree bit for bit.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct AttrPlanes {
    /// Per component (SIMD lanes), the value at the centre of the origin pixel.
    pub n: Vec4,
    /// Per component, the change per pixel in x.
    pub dx: Vec4,
    /// Per component, the change per pixel in y.
    pub dy: Vec4,
    /// Origin pixel column.
    pub ox: i32,
    /// Origin pixel row.
    pub oy: i32,
}

impl AttrPlanes {
    /// The blend of `attrs` (one per vertex, in the planes' vertex order) over `p`.
    #[inline(always)]
    pub(crate) fn new(p: &PerspectivePlanes, attrs: [Vec4; 3]) -> AttrPlanes {
        let blend = |c: usize| attrs[0] * p.e[0][c] + attrs[1] * p.e[1][c] + attrs[2] * p.e[2][c];
        AttrPlanes {
            n: blend(0),
            dx: blend(1),
            dy: blend(2),
            ox: p.ox,
            oy: p.oy,
        }
    }

    /// The planes along row `y`: `n + dy·(y − oy)` per component.
    #[inline(always)]
    pub(crate) fn row(&self, y: i32) -> AttrRow {
        AttrRow {
            n: self.n + self.dy * (y - self.oy) as f32,
            dx: self.dx,
            ox: self.ox,
        }
    }
}

/// [`AttrPlanes`] along one row. Its vectors are SIMD lanes (`Vec4`), stored and loaded whole: components
/// written apart and read back as one vector would stall the load on every run (a failed store forward).
#[derive(Debug, Clone, Copy)]
pub(crate) struct AttrRow {
    /// Per component, the value at column `ox`.
    pub n: Vec4,
    /// Per component, the change per pixel.
    pub dx: Vec4,
    /// Origin pixel column.
    pub ox: i32,
}

impl AttrRow {
    /// The blend (for a normal: not normalised) at the centre of pixel `x`: `n + dx·(x − ox)` per component.
    #[inline(always)]
    pub(crate) fn at(&self, x: i32) -> Vec4 {
        self.n + self.dx * (x - self.ox) as f32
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
    /// The blended attributes, when the frame interpolates them ([`Geometry::attrs`]); zero otherwise.
    pub attrs: AttrPlanes,
}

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
    // extra flag every step (measured: a sixth of the count's time). `b1` is below the band count, so `b1 + 1`
    // cannot overflow.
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
struct BinChunk {
    /// Every triangle of the chunk that may draw something, in input order.
    kept: Vec<Kept>,
    /// The triangles per band, in input order (compressed rows: band `b` owns
    /// `band_items[band_start[b]..band_start[b + 1]]`), each as [`Binned`].
    band_start: Vec<u32>,
    band_items: Vec<Binned>,
}

/// A binned triangle as a band reads it: its index and its three vertex indices. The vertex indices are
/// copied here so that a band reads its triangles' indices in order, not scattered through the mesh's index
/// buffer (those scattered loads missed the cache: a sixth of the batched setup's time).
pub(crate) type Binned = [u32; 4];

impl BinChunk {
    /// The triangles of this chunk listed under band `b`, in input order.
    #[inline(always)]
    fn band(&self, b: usize) -> &[Binned] {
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
    verts: Vertices,
    cull: Cull,
    width: u32,
    height: u32,
    /// Rows per band the triangles are binned by.
    pub band_rows: u32,
    chunks: Vec<BinChunk>,
    /// The vertex attributes every drawn triangle blends into [`AttrPlanes`] (Phong without a surface point:
    /// normals; Gouraud: colours), set by [`Geometry::interpolate_normals`] or
    /// [`Geometry::interpolate_colors`].
    attrs: Option<Attributes<'a>>,
    /// Whether drawn triangles get shade records (and the depth pass writes record ids): always, unless the
    /// frame was told the resolve reads only the blended attributes.
    records: bool,
    /// The plan's width allows the AVX2 kernels (and the CPU has them): bands set up eight small triangles at
    /// a time and the depth pass stamps.
    avx2: bool,
}

/// The per-vertex attributes a frame blends over each drawn triangle ([`AttrPlanes`]).
pub(crate) enum Attributes<'a> {
    /// Phong without a surface point: the vertex normals, turned over for a back face; three components.
    Normals(Cow<'a, [[f32; 3]]>),
    /// Gouraud: the vertex colours lit on the front and on the back (empty for a closed mesh, whose back faces
    /// are culled), and a constant one whose blend divides them; four components.
    Colors {
        /// Lit with the vertex normals.
        front: Vec<Vec3>,
        /// Lit with the negated normals.
        back: Vec<Vec3>,
    },
}

impl Attributes<'_> {
    /// How many components the blend has (and the depth pass writes per pixel).
    pub(crate) fn components(&self) -> usize {
        match self {
            Attributes::Normals(_) => 3,
            Attributes::Colors { .. } => 4,
        }
    }

    /// The [`AttrPlanes`] of the triangle with vertices `idx` (in range: `classify` checked them against the
    /// positions, which the attributes match) over `planes`, seen from the back when `back`.
    #[inline(always)]
    fn blend(&self, idx: [u32; 3], back: bool, planes: &PerspectivePlanes) -> AttrPlanes {
        let attrs = match self {
            Attributes::Normals(ns) => {
                let sign = if back { -1.0 } else { 1.0 };
                idx.map(|i| sign * Vec3::from_array(ns[i as usize]).extend(0.0))
            }
            Attributes::Colors { front, back: bk } => {
                let colors = if back { bk } else { front };
                idx.map(|i| {
                    colors
                        .get(i as usize)
                        .copied()
                        .unwrap_or(Vec3::ZERO)
                        .extend(1.0)
                })
            }
        };
        AttrPlanes::new(planes, attrs)
    }
}

/// The shade records one band set up (a piece's `record` indexes `records`), reused band to band.
#[derive(Default)]
pub(crate) struct Band {
    /// One shade record per triangle with a piece drawn in the band.
    pub records: Vec<ShadeRecord>,
    /// Triangles whose first covered row lies in this band (each drawn triangle counts in exactly one band).
    pub drawn: usize,
}

impl Band {
    /// The record with id `id` (a piece's `record`).
    #[inline(always)]
    pub(crate) fn record(&self, id: u32) -> &ShadeRecord {
        &self.records[id as usize]
    }
}

/// Where a band's pieces go as they are set up, one at a time in input order: the depth pass draws each
/// straight away, so a later piece can be tested against the depths drawn so far.
pub(crate) trait PieceSink {
    /// Whether the piece of an unclipped triangle with pixel box `b` can draw nothing: every pixel of `b` in
    /// the band already holds a depth at or below `z_floor`, a lower bound of the depth the piece has at every
    /// pixel it covers (see [`depth_floor`]). A hidden piece is never made, drawn or given a shade record (its
    /// triangle still counts as drawn). The default hides nothing.
    #[inline(always)]
    fn hidden(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        let _ = (b, z_floor);
        false
    }

    /// [`PieceSink::hidden`] of a box whose rows lie inside the band and are not empty (a batch's boxes
    /// clipped to it, [`Batch::rows`]), which a sink may then skip clipping.
    #[inline(always)]
    fn hidden_in_band(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        self.hidden(b, z_floor)
    }

    /// Takes `piece`, which shows in the band, with its triangle's blended attributes when the frame
    /// interpolates them (the depth pass then writes them wherever the piece wins).
    fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>);

    /// Whether setup may hand this sink small triangles set up eight at a time ([`PieceSink::draw_small`]):
    /// only the depth pass's stamp, which exists only on a CPU with AVX2, says yes.
    #[inline(always)]
    fn batched(&self) -> bool {
        false
    }

    /// Takes the piece of the small triangle in lane `l` of `batch` (record id `record`), with its blended
    /// attributes when `blend` ([`Batch::attr_planes`]), which is what [`PieceSink::draw`] would be given for
    /// it; the default makes that piece and draws it.
    #[inline(always)]
    fn draw_small(&mut self, batch: &Batch, l: usize, record: u32, blend: bool) {
        let s = [0, 1, 2].map(|k| [i64::from(batch.s[k][0][l]), i64::from(batch.s[k][1][l])]);
        let b = PixelBox {
            x0: batch.bx[0][l],
            x1: batch.bx[1][l],
            y0: batch.bx[2][l],
            y1: batch.bx[3][l],
        };
        let mut piece = Piece::in_box(s, i64::from(batch.area[l]), b, record);
        piece.depth = batch.depth_plane(l);
        self.draw(&piece, blend.then(|| batch.attr_planes(l)).as_ref());
    }
}

/// Keeps every piece, hiding none (coverage counting and tests).
impl PieceSink for Vec<Piece> {
    fn draw(&mut self, piece: &Piece, _: Option<&AttrPlanes>) {
        self.push(*piece);
    }
}

/// `mesh`'s vertex normals, one per position: padded with zeros when it has fewer normals than positions (a
/// zero normal lights as the ambient term alone).
pub(crate) fn vertex_normals(mesh: &Mesh) -> Cow<'_, [[f32; 3]]> {
    let n = mesh.positions.len();
    if mesh.normals.len() >= n {
        Cow::Borrowed(&mesh.normals[..n])
    } else {
        let mut v = mesh.normals.clone();
        v.resize(n, [0.0; 3]);
        Cow::Owned(v)
    }
}

impl<'a> Geometry<'a> {
    /// Gives every drawn triangle [`AttrPlanes`] blending `mesh`'s vertex normals (the mesh the geometry was
    /// made from), so the depth pass can write each pixel's normal. Without `records` no shade record is made
    /// and no record id written: the resolve from normals reads neither (only the pixel-by-pixel reference
    /// resolve, in tests, does).
    pub(crate) fn interpolate_normals(&mut self, mesh: &'a Mesh, records: bool) {
        self.attrs = Some(Attributes::Normals(vertex_normals(mesh)));
        self.records = records;
    }

    /// Gives every drawn triangle [`AttrPlanes`] blending the lit vertex colours `front` (and `back`, for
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

    /// Sets up every triangle binned under band `b` (rows `b·band_rows..`), in input order: its pieces go to
    /// `sink`, its shade record to `out`. A triangle spanning several bands is set up in each of them,
    /// identically.
    #[inline(always)]
    pub(crate) fn setup_band(&self, b: usize, out: &mut Band, sink: &mut impl PieceSink) {
        out.records.clear();
        out.drawn = 0;
        let r0 = (b as u64 * u64::from(self.band_rows)).min(u64::from(self.height)) as i32;
        let r1 = (i64::from(r0) + i64::from(self.band_rows)).min(i64::from(self.height)) as i32;
        #[cfg(target_arch = "x86_64")]
        if sink.batched() && self.avx2 {
            let n = self.verts.len();
            let blend = match &self.attrs {
                None => Some(setup8::Blend::None),
                // `vertex_normals` has one per vertex.
                Some(Attributes::Normals(ns)) => Some(setup8::Blend::Normals(&ns[..])),
                Some(Attributes::Colors { front, back }) => (front.len() >= n
                    && (back.len() >= n || (back.is_empty() && self.cull == Cull::Back)))
                    .then_some(setup8::Blend::Colors { front, back }),
            };
            if let Some(blend) = blend {
                self.setup_band8(b, (r0, r1), blend, out, sink);
                return;
            }
        }
        for c in &self.chunks {
            for &[t, i0, i1, i2] in c.band(b) {
                self.set_up_one(t, [i0, i1, i2], (r0, r1), out, sink);
            }
        }
    }

    /// Sets up triangle `t` (vertices `idx`) for rows `r0..r1` one by one ([`triangle`]), counting it as drawn
    /// in the band that holds its first row.
    #[inline(always)]
    fn set_up_one(
        &self,
        t: u32,
        idx: [u32; 3],
        (r0, r1): (i32, i32),
        out: &mut Band,
        sink: &mut impl PieceSink,
    ) {
        let first_row = triangle(
            &self.verts,
            self.attrs.as_ref(),
            self.records,
            t,
            idx,
            self.cull,
            (self.width, self.height),
            (r0, r1),
            out,
            sink,
        );
        if first_row.is_some_and(|y| (r0..r1).contains(&y)) {
            out.drawn += 1;
        }
    }

    /// [`Geometry::setup_band`] eight triangles at a time: the small ones set up in SIMD lanes
    /// ([`setup8::setup8_head`], [`setup8::setup8_tail`]), the others one by one by [`triangle`], each in its
    /// place in the input order. Only for a sink that is [`PieceSink::batched`] on a CPU with AVX2, with
    /// `blend` the frame's attributes.
    ///
    /// The small triangles of a batch are tested for hiding before any of the batch is drawn, and the rest of
    /// their setup is skipped when every one is hidden. Testing early is sound: the depths a test reads only
    /// decrease as triangles are drawn, so a piece hidden now is hidden at its turn; one that only the later
    /// test would find hidden cannot win a pixel either, so drawing it changes nothing.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    #[allow(unsafe_code)]
    fn setup_band8(
        &self,
        b: usize,
        (r0, r1): (i32, i32),
        blend: setup8::Blend<'_>,
        out: &mut Band,
        sink: &mut impl PieceSink,
    ) {
        let mut batch = Batch::zeroed();
        let mut head = setup8::Head8::zeroed();
        for c in &self.chunks {
            for tris in c.band(b).chunks(setup8::LANES) {
                // SAFETY: the caller checked AVX2.
                let Some(mut small) = (unsafe {
                    setup8::setup8_head(
                        &self.verts,
                        tris,
                        self.cull == Cull::Back,
                        (self.width, self.height),
                        (r0, r1),
                        &mut batch,
                        &mut head,
                    )
                }) else {
                    continue;
                };
                // Hidden triangles come in runs (a wall behind a wall), so the tests stop at the first small
                // triangle that is not hidden: the rest of the batch is drawn untested. Drawing a hidden piece
                // changes no pixel; testing every lane of a visible batch cost more than it saved.
                let mut hidden = 0u32;
                let mut lanes = small;
                // First the union of their boxes under the least of their floors: one test for a batch of the
                // inside wall instead of eight (the depths behind it are far nearer than any floor).
                if small.count_ones() > 1 {
                    let [x0, x1, y0, y1] = batch.union;
                    if sink.hidden_in_band(&PixelBox { x0, x1, y0, y1 }, batch.union_floor) {
                        hidden = small;
                        lanes = 0;
                    }
                }
                while lanes != 0 {
                    let l = lanes.trailing_zeros() as usize;
                    lanes &= lanes - 1;
                    let [x0, x1, _, _] = batch.pixel_box(l);
                    let [y0, y1] = [batch.rows[0][l], batch.rows[1][l]];
                    if !sink.hidden_in_band(&PixelBox { x0, x1, y0, y1 }, batch.floor[l]) {
                        break;
                    }
                    hidden |= 1 << l;
                }
                if small & !hidden != 0 {
                    // SAFETY: AVX2, `head` from this batch, and the caller checked `blend`'s lengths. A lane
                    // whose planes overflow leaves the lanes for the scalar setup (unless it is hidden).
                    small = hidden | unsafe { setup8::setup8_tail(blend, &head, &mut batch) };
                }
                for (l, &[t, i0, i1, i2]) in tris.iter().enumerate() {
                    let idx = [i0, i1, i2];
                    if small & (1 << l) == 0 {
                        self.set_up_one(t, idx, (r0, r1), out, sink);
                        continue;
                    }
                    // What `triangle` does with an unclipped triangle, from the lanes' values.
                    let [x0, _, y0, _] = batch.pixel_box(l);
                    if (r0..r1).contains(&y0) {
                        out.drawn += 1;
                    }
                    if hidden & (1 << l) != 0 {
                        continue;
                    }
                    let record = out.records.len() as u32;
                    let blends = !matches!(blend, setup8::Blend::None);
                    sink.draw_small(&batch, l, record, blends);
                    if self.records {
                        let attrs = blends.then(|| batch.attr_planes(l));
                        let planes = PerspectivePlanes {
                            e: batch.perspective(l),
                            ox: x0,
                            oy: y0,
                        };
                        out.records.push(ShadeRecord {
                            planes,
                            verts: idx,
                            tri: t,
                            back: batch.back & (1 << l) != 0,
                            attrs: attrs.unwrap_or_default(),
                        });
                    }
                }
            }
        }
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
pub(crate) fn setup<'a>(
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

/// [`setup`], binning (and later setting up) eight triangles at a time where `allow_batch` (the plan's lanes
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
    // Eight triangles at a time in SIMD lanes where the CPU has AVX2 (`setup8.rs`): the same decisions.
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
        // Uninitialised, not zeroed: every slot is written below (zeroing was a `memset` of a megabyte a frame,
        // 2% of a vase frame's instructions).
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

/// Binning of the triangles `range` with [`setup8::bin8`], eight at a time: where the lanes cannot decide a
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
        let n = (range.end - t0).min(setup8::LANES);
        // SAFETY: `setup` checked AVX2 and a nonempty `verts`.
        let bins = unsafe {
            setup8::bin8(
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
enum Class {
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
fn classify(verts: &Vertices, idx: [u32; 3], cull: Cull) -> Option<([Projected; 3], Class)> {
    // One test of the largest index rather than three short-circuit ones, and `|` rather than `||` below: this
    // runs for every triangle in binning and again in setup (measured with cachegrind: 1% of a vase frame's
    // instructions).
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
    // `0 <= y0 < y1 <= height < 2³²`: `u32` division, a shift for the usual power-of-two band height (the
    // divisions were a sixth of binning's time; the test is the same for every triangle, so it predicts).
    let band = |y: u32| {
        if band_rows.is_power_of_two() {
            y >> band_rows.trailing_zeros()
        } else {
            y / band_rows
        }
    };
    Some((facing, band(y0 as u32), band((y1 - 1) as u32)))
}

/// The perspective planes of an unclipped triangle from its snapped edge functions: `e_i = E_i / w_i`, where
/// `E_i`, the edge function opposite vertex `i`, is its screen-space barycentric up to a common factor (the
/// doubled area). Exact integer edges, one multiply per coefficient, no division; interpolation then agrees with
/// the snapped triangle that coverage draws (a vertex's own pixel gets its attributes).
#[inline(always)]
fn snapped_planes(piece: &Piece, reordered: bool, inv_w: [f32; 3]) -> Option<PerspectivePlanes> {
    let edges = piece.opposite_edges(reordered);
    let mut e = [[0.0f32; 3]; 3];
    for i in 0..3 {
        let iw = f64::from(inv_w[i]);
        e[i] = edges[i].map(|c| (c as f64 * iw) as f32);
    }
    e.iter()
        .flatten()
        .all(|v| v.is_finite())
        .then_some(PerspectivePlanes {
            e,
            ox: piece.x0,
            oy: piece.y0,
        })
}

/// The depth plane of an unclipped triangle: `z / w` is affine in screen space, so it is the plane through the
/// snapped vertices `s` (signed doubled area `area`, nonzero) at depths `depth`, relative to pixel `(ox, oy)`.
#[inline(always)]
fn snapped_depth(
    s: &[[i64; 2]; 3],
    area: i64,
    depth: [f64; 3],
    ox: i32,
    oy: i32,
) -> Option<DepthPlane> {
    let one = f64::from(1u32 << SUBPIXEL_BITS);
    let d = |i: usize, k: usize| (s[i][k] - s[0][k]) as f64;
    let (z1, z2) = (depth[1] - depth[0], depth[2] - depth[0]);
    let inv = 1.0 / area as f64;
    // The gradient per fixed-point unit solves [d1; d2]·g = [z1; z2]; times `one` per pixel.
    let gx = (z1 * d(2, 1) - z2 * d(1, 1)) * inv;
    let gy = (z2 * d(1, 0) - z1 * d(2, 0)) * inv;
    let centre = |p: i32| f64::from(p) * one + one / 2.0;
    let z0 = depth[0] + gx * (centre(ox) - s[0][0] as f64) + gy * (centre(oy) - s[0][1] as f64);
    let [z0, dzdx, dzdy] = [z0, gx * one, gy * one].map(|v| v as f32);
    (z0.is_finite() && dzdx.is_finite() && dzdy.is_finite()).then_some(DepthPlane {
        z0,
        dzdx,
        dzdy,
    })
}

/// Relative margin of [`depth_floor`]: the depth pass evaluates `(z0 + dzdy·dy) + dzdx·dx` in `f32` from
/// coefficients rounded to `f32`, at most five roundings of relative size 2⁻²⁴ of values bounded by
/// `S = |z0| + |dzdx|·width + |dzdy|·height + 1` (the box's), so its error stays below `5·2⁻²⁴·S < 2⁻²¹·S`;
/// twice that also covers the floor's own rounding to `f32`.
pub(crate) const DEPTH_FLOOR_MARGIN: f64 = 1.0 / (1u64 << 20) as f64;

/// A lower bound of the depth the depth pass computes at any pixel a triangle with box `b` and depth plane `d`
/// (relative to the box's corner) covers: the exact depth plane through the snapped vertices is at least the
/// least vertex depth inside the triangle, less [`DEPTH_FLOOR_MARGIN`] for the `f32` evaluation of `d`.
#[inline(always)]
fn depth_floor(b: &PixelBox, d: &DepthPlane, depth: [f64; 3]) -> f32 {
    let (w, h) = (f64::from(b.x1 - b.x0), f64::from(b.y1 - b.y0));
    let size =
        f64::from(d.z0).abs() + f64::from(d.dzdx).abs() * w + f64::from(d.dzdy).abs() * h + 1.0;
    (depth[0].min(depth[1]).min(depth[2]) - size * DEPTH_FLOOR_MARGIN) as f32
}

/// Sets up one triangle: its pieces that touch rows `rows` (`r0..r1`) go to `sink`, and its record (id: its
/// index in `out.records`) to `out` unless its piece was hidden. Returns the first row of the triangle's
/// pixel box (over all its pieces, not only those in `rows`) when it drew anything or was hidden; hiding
/// depends on the band, so it is decided after everything that decides whether the triangle counts.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn triangle(
    verts: &Vertices,
    attrs: Option<&Attributes<'_>>,
    keep_record: bool,
    tri: u32,
    idx: [u32; 3],
    cull: Cull,
    (width, height): (u32, u32),
    (r0, r1): (i32, i32),
    out: &mut Band,
    sink: &mut impl PieceSink,
) -> Option<i32> {
    let records = &mut out.records;
    let (v, class) = classify(verts, idx, cull)?;
    let record = records.len() as u32;
    let (back, planes, first_row, blend) = match class {
        Class::Unclipped { s, area, back } => {
            // The box and depth plane first: the hidden test needs only them.
            let b = PixelBox::of(&s, width, height)?;
            let depth = v.map(|v| v.depth);
            let plane = snapped_depth(&s, area, depth, b.x0, b.y0)?;
            let first_row = b.y0;
            if sink.hidden(&b, depth_floor(&b, &plane, depth)) {
                return Some(first_row);
            }
            let mut piece = Piece::in_box(s, area, b, record);
            piece.depth = plane;
            // A triangle whose planes overflow `f32` (a vertex almost on the eye plane) counts as drawn but
            // draws nothing, whether or not it is hidden: the count does not depend on the band.
            let Some(planes) = snapped_planes(&piece, area < 0, v.map(|v| v.head.inv_w)) else {
                return Some(first_row);
            };
            let blend = attrs.map(|a| a.blend(idx, back, &planes));
            sink.draw(&piece, blend.as_ref());
            (back, planes, first_row, blend)
        }
        Class::Clipped { any } => {
            let h = v.map(|v| v.pos);
            let z = h.map(|v| v.z);
            let hom = Homogeneous::new(h)?;
            let back = hom.det > 0.0;
            if back && cull == Cull::Back {
                return None;
            }
            let poly = clip::clip_triangle(h, any & CLIP_MASK, width as f32, height as f32);
            if poly.len < 3 {
                return None;
            }
            let mut s = [[0i64; 2]; MAX_POLY];
            for (dst, v) in s.iter_mut().zip(&poly.v[..poly.len]) {
                *dst = [snap(v.x / v.w), snap(v.y / v.w)];
            }
            // Every piece counts for the triangle's box (so the planes' origin and the first row do not
            // depend on the band); only those touching `rows` are kept.
            let mut all = [None; MAX_POLY];
            for k in 1..poly.len - 1 {
                all[k] = Piece::new([s[0], s[k], s[k + 1]], back, width, height, record);
            }
            let all = all.into_iter().flatten();
            let origin = all
                .clone()
                .map(|p| (p.x0, p.y0))
                .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1)));
            let (ox, oy) = origin?;
            let planes = hom.planes(ox, oy)?;
            // Every piece's depth plane first: one that is not finite drops the whole triangle.
            let mut kept = [None; MAX_POLY];
            for (k, mut piece) in all.enumerate() {
                piece.depth = hom.depth(z, piece.x0, piece.y0)?;
                if piece.y0 < r1 && piece.y1 > r0 {
                    kept[k] = Some(piece);
                }
            }
            let blend = attrs.map(|a| a.blend(idx, back, &planes));
            let mut any = false;
            for piece in kept.iter().flatten() {
                sink.draw(piece, blend.as_ref());
                any = true;
            }
            if !any {
                return None;
            }
            (back, planes, oy, blend)
        }
    };
    if !keep_record {
        return Some(first_row);
    }
    records.push(ShadeRecord {
        planes,
        verts: idx,
        tri,
        back,
        attrs: blend.unwrap_or_default(),
    });
    Some(first_row)
}
