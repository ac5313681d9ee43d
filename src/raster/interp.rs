//! The plane equations a triangle is interpolated by: perspective-correct barycentrics ([`PerspectivePlanes`],
//! along a row [`RowPlanes`]), blends of vertex attributes ([`AttrPlanes`], along a row [`AttrRow`]) of the
//! attributes a frame interpolates ([`Attributes`]), and their homogeneous setup from the unclipped triangle
//! ([`Homogeneous`], which also gives a clipped triangle's depth planes).
//!
//! Every user evaluates a plane with the same float operations in the same order (`row`, then `at` or
//! `weights`), so the stamp, the spans and the pixel-by-pixel resolve agree bit for bit.

use std::borrow::Cow;

use glam::{DVec3, Vec3, Vec3A, Vec4};

use super::coverage::DepthPlane;
use super::projected::viewport;
use crate::camera::Camera;
use crate::mesh::Mesh;
use crate::wide::F32s;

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
    pub(crate) e: [[f32; 3]; 3],
    /// Origin pixel column.
    pub(crate) ox: i32,
    /// Origin pixel row.
    pub(crate) oy: i32,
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

/// Surface points recovered from the depth buffer: a covered pixel's point is where its ray meets the visible
/// triangle's plane, which is what the perspective-correct blend of the vertex positions gives, so Phong with a
/// surface point needs no weights per pixel, only the depth pass's depth (`z/w`, affine in pixel space).
///
/// For `M = viewport · view_projection` (clip to homogeneous pixel coordinates `(X·w, Y·w, z, w)`), the point at
/// pixel centre `(X, Y)` with depth `z` is `h.xyz / h.w` for `h = M⁻¹ · (X, Y, z, 1)`. `M⁻¹` is made in `f64` and
/// rounded to `f32`; per pixel the rows are evaluated in `f32`, `(r_k + a_k·X) + c_k·z` with `r_k = b_k·Y + d_k`
/// made once per row. The point lies on the triangle as drawn, whose depth plane is the snapped vertices':
/// it differs from the blend of the unsnapped vertices by the snap (at most half a subpixel in x and y, times a
/// pixel's size at depth `w`) and by rounding, mostly the depth's (an error `δz` in `z` moves the point along
/// the ray by about `δz · w² / near`); tested in `unprojected_points_are_the_blend`.
/// Coordinates are clamped to `±`[`Unproject::LIMIT`] (a NaN to `−LIMIT`), so a lighting term of the point
/// stays finite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Unproject {
    /// Row `k` of `M⁻¹`: `[a_k, b_k, c_k, d_k]`, the coefficients of `X`, `Y`, `z` and 1.
    m: [[f32; 4]; 4],
}

/// [`Unproject`] along one pixel row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct UnprojectRow {
    a: [f32; 4],
    c: [f32; 4],
    r: [f32; 4],
}

impl Unproject {
    /// Bound on a recovered coordinate's magnitude: squared distances from any point of the scene's range
    /// (`|v| < 10¹⁸`) stay below `f32::MAX`.
    pub(crate) const LIMIT: f32 = 1e18;

    /// Every point the origin: `h = (0, 0, 0, 1)`.
    pub(crate) const ORIGIN: Unproject = Unproject {
        m: [[0.0; 4], [0.0; 4], [0.0; 4], [0.0, 0.0, 0.0, 1.0]],
    };

    /// The inverse of `camera`'s projection onto a `width`×`height` image; [`Unproject::ORIGIN`] when it is not
    /// invertible to finite values (a degenerate camera, which projects nothing).
    pub(crate) fn new(camera: &Camera, width: u32, height: u32) -> Unproject {
        let aspect = width as f32 / height as f32;
        // The matrix the vertex stage projects with, inverted in f64.
        let m = (viewport(width, height) * camera.view_projection(aspect)).as_dmat4();
        let m = m
            .inverse()
            .transpose()
            .to_cols_array_2d()
            .map(|row| row.map(|v| v as f32));
        if m.iter().flatten().all(|v| v.is_finite()) {
            Unproject { m }
        } else {
            Unproject::ORIGIN
        }
    }

    /// The rows' constant parts on pixel row `y`.
    #[inline(always)]
    pub(crate) fn row(&self, y: i32) -> UnprojectRow {
        let yc = y as f32 + 0.5;
        let m = &self.m;
        UnprojectRow {
            a: [m[0][0], m[1][0], m[2][0], m[3][0]],
            c: [m[0][2], m[1][2], m[2][2], m[3][2]],
            r: [
                m[0][1] * yc + m[0][3],
                m[1][1] * yc + m[1][3],
                m[2][1] * yc + m[2][3],
                m[3][1] * yc + m[3][3],
            ],
        }
    }
}

impl UnprojectRow {
    /// The points at pixels `x, x + 1, …` (lanes) of the row with depths `z`.
    #[inline(always)]
    pub(crate) fn at<L: F32s>(&self, x: i32, z: L) -> [L; 3] {
        // `x + i + ½`, exact: pixel columns are far below 2²⁴.
        let xc = L::splat(x as f32 + 0.5) + L::from_slice(&IOTA);
        let inv = L::splat(1.0) / self.h(3, xc, z);
        [
            clamped(self.h(0, xc, z) * inv),
            clamped(self.h(1, xc, z) * inv),
            clamped(self.h(2, xc, z) * inv),
        ]
    }

    /// Homogeneous component `k`: `(r_k + a_k·X) + c_k·z`. A method, not a closure: a closure is a function of
    /// its own, which might be compiled without the width's instructions.
    #[inline(always)]
    fn h<L: F32s>(&self, k: usize, xc: L, z: L) -> L {
        (L::splat(self.r[k]) + L::splat(self.a[k]) * xc) + L::splat(self.c[k]) * z
    }
}

/// `v` clamped to `±`[`Unproject::LIMIT`]; x86's `max` gives its second operand for a NaN, so a NaN becomes
/// `−LIMIT`.
#[inline(always)]
fn clamped<L: F32s>(v: L) -> L {
    v.max(L::splat(-Unproject::LIMIT))
        .min(L::splat(Unproject::LIMIT))
}

/// `0, 1, …, 15`: the lane offsets of a group of pixels.
const IOTA: [f32; 16] = [
    0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0, 15.0,
];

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
pub(crate) struct Homogeneous {
    /// Cofactor rows `r_{i+1} × r_{i+2}`.
    cof: [DVec3; 3],
    /// `det M = r_0 · (r_1 × r_2)`: negative for a triangle facing the viewer.
    pub(crate) det: f64,
    /// `1 / det`.
    inv_det: f64,
}

impl Homogeneous {
    #[inline]
    pub(crate) fn new(h: [Vec4; 3]) -> Option<Homogeneous> {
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
    pub(crate) fn planes(&self, ox: i32, oy: i32) -> Option<PerspectivePlanes> {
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
    pub(crate) fn depth(&self, z: [f32; 3], ox: i32, oy: i32) -> Option<DepthPlane> {
        let zc = (0..3).fold(DVec3::ZERO, |acc, i| acc + self.cof[i] * f64::from(z[i]));
        let [z0, dzdx, dzdy] = Self::at(zc * self.inv_det, ox, oy).map(|v| v as f32);
        (z0.is_finite() && dzdx.is_finite() && dzdy.is_finite()).then_some(DepthPlane {
            z0,
            dzdx,
            dzdy,
        })
    }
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
    pub(crate) fn blend(
        &self,
        idx: [u32; 3],
        back: bool,
        planes: &PerspectivePlanes,
    ) -> AttrPlanes {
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
