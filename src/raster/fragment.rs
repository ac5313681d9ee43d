//! The shade stage: what colour a visible surface point gets, per mode (SPEC §6), set up once per frame.
//!
//! - **faceted**: the geometric face normal, lit once at the centroid ([`FrameShading::fill_flat_colors`]).
//! - **Gouraud**: every vertex lit once per frame ([`FrameShading::new`]); per pixel the three colours are
//!   weighted by the perspective-correct barycentrics.
//! - **Phong**: per pixel the vertex normals are weighted, renormalised and lit; the world position is
//!   interpolated too only when the shader says it needs one ([`SurfaceShader::needs_position`]).
//!
//! Open (two-sided) surfaces seen from behind use the flipped normal: faceted and Phong negate it, Gouraud uses
//! a second set of vertex colours lit with the negated normals.
//!
//! Nothing here knows about coverage or depth: the rasterizer calls it once per covered pixel after the depth
//! pass, and a ray caster can call [`FrameShading::color`] with its own hit points.

use std::borrow::Cow;

use glam::Vec3;
use rayon::prelude::*;

use super::Shading;
use super::setup::ShadeRecord;
use crate::mesh::Mesh;
use crate::shade::{LightKind, Lighting, Viewer};

/// Lighting as the rasterizer sees it: a colour for a world point and a unit normal facing the viewer.
///
/// [`Lighting`] implements it with the general Blinn-Phong path ([`Lighting::shade`]); a shader specialised
/// to one scene implements it too and goes to [`super::render_with`].
pub trait SurfaceShader: Sync {
    /// Linear RGB at world point `p` with unit normal `n` (already turned toward the viewer).
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3;

    /// Whether [`SurfaceShader::shade`] depends on `p` (a point light or a local viewer). When false, Phong does
    /// not interpolate positions and passes `Vec3::ZERO`.
    fn needs_position(&self) -> bool {
        true
    }
}

impl SurfaceShader for Lighting {
    #[inline]
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        Lighting::shade(self, p, n)
    }

    fn needs_position(&self) -> bool {
        matches!(self.viewer, Viewer::Local(_))
            || self
                .lights
                .iter()
                .any(|l| matches!(l.kind, LightKind::Point { .. }))
    }
}

/// Vertex counts below this are lit on the calling thread.
const PARALLEL_MIN: usize = 2048;

/// The per-frame shade stage of one mesh under one shader in one mode.
pub struct FrameShading<'a, S: SurfaceShader> {
    mode: Shading,
    shader: &'a S,
    mesh: &'a Mesh,
    /// Vertex normals, padded with zeros if the mesh has fewer normals than positions.
    normals: Cow<'a, [[f32; 3]]>,
    /// Gouraud: vertex colours with the vertex normals.
    front: Vec<Vec3>,
    /// Gouraud on an open mesh: vertex colours with the negated normals.
    back: Vec<Vec3>,
    /// Phong: interpolate positions.
    position: bool,
}

impl<'a, S: SurfaceShader> FrameShading<'a, S> {
    /// Sets up `mode` for `mesh` under `shader`: for Gouraud this lights every vertex (twice for an open mesh,
    /// once per side).
    pub fn new(mesh: &'a Mesh, shader: &'a S, mode: Shading) -> FrameShading<'a, S> {
        let n = mesh.positions.len();
        let normals: Cow<'a, [[f32; 3]]> = if mesh.normals.len() >= n {
            Cow::Borrowed(&mesh.normals[..n])
        } else {
            let mut v = mesh.normals.clone();
            v.resize(n, [0.0; 3]);
            Cow::Owned(v)
        };
        let mut s = FrameShading {
            mode,
            shader,
            mesh,
            normals,
            front: Vec::new(),
            back: Vec::new(),
            position: shader.needs_position(),
        };
        if mode == Shading::Gouraud {
            s.front = s.vertex_colors(1.0);
            if !mesh.closed {
                s.back = s.vertex_colors(-1.0);
            }
        }
        s
    }

    /// The mode this stage shades in.
    pub fn mode(&self) -> Shading {
        self.mode
    }

    fn vertex_colors(&self, sign: f32) -> Vec<Vec3> {
        let one = |(p, m): (&[f32; 3], &[f32; 3])| {
            self.shader
                .shade(Vec3::from(*p), sign * Vec3::from(*m).normalize_or_zero())
        };
        if self.mesh.positions.len() < PARALLEL_MIN {
            self.mesh
                .positions
                .iter()
                .zip(self.normals.iter())
                .map(one)
                .collect()
        } else {
            let pairs = self.mesh.positions.par_iter().zip(self.normals.par_iter());
            pairs.with_min_len(512).map(one).collect()
        }
    }

    /// The colour of mesh triangle `tri` at the point with barycentric weights `lambda` (summing to 1), seen
    /// from its back when `back` (two-sided drawing). What the rasterizer writes for a pixel whose visible point
    /// this is; zero for an out-of-range triangle.
    pub fn color(&self, tri: usize, lambda: [f32; 3], back: bool) -> Vec3 {
        let Some(idx) = self.mesh.indices.get(3 * tri..3 * tri + 3) else {
            return Vec3::ZERO;
        };
        let verts = [idx[0], idx[1], idx[2]];
        if verts
            .iter()
            .any(|&i| i as usize >= self.mesh.positions.len())
        {
            return Vec3::ZERO;
        }
        match self.mode {
            Shading::Faceted => self.faceted(verts, back),
            Shading::Gouraud if back && self.back.is_empty() => {
                // A closed mesh culls its back faces, so their colours were never set up.
                let [a, b, c] = verts.map(|i| {
                    let (p, m) = (self.mesh.positions[i as usize], self.normals[i as usize]);
                    self.shader
                        .shade(Vec3::from(p), -Vec3::from(m).normalize_or_zero())
                });
                a * lambda[0] + b * lambda[1] + c * lambda[2]
            }
            Shading::Gouraud => self.gouraud(verts, lambda, back),
            Shading::Phong => self.phong(verts, lambda, back),
        }
    }

    /// Faceted colour of the triangle `verts`: the face normal (turned over when `back`) lit at the centroid.
    fn faceted(&self, verts: [u32; 3], back: bool) -> Vec3 {
        let [a, b, c] = verts.map(|i| Vec3::from(self.mesh.positions[i as usize]));
        let n = (b - a).cross(c - a).normalize_or_zero();
        self.shader
            .shade((a + b + c) / 3.0, if back { -n } else { n })
    }

    /// Fills every record's faceted colour (faceted mode only; otherwise nothing to do).
    pub(crate) fn fill_flat_colors(&self, records: &mut [ShadeRecord]) {
        if self.mode != Shading::Faceted {
            return;
        }
        records.par_iter_mut().with_min_len(256).for_each(|r| {
            r.flat = self.faceted(r.verts, r.back).to_array();
        });
    }

    /// Gouraud: the vertex colours weighted by `l`.
    #[inline(always)]
    pub(crate) fn gouraud(&self, verts: [u32; 3], l: [f32; 3], back: bool) -> Vec3 {
        let colors = if back { &self.back } else { &self.front };
        let [a, b, c] = verts.map(|i| colors[i as usize]);
        a * l[0] + b * l[1] + c * l[2]
    }

    /// Phong: the vertex normals weighted by `l`, renormalised (turned over when `back`), lit.
    #[inline(always)]
    pub(crate) fn phong(&self, verts: [u32; 3], l: [f32; 3], back: bool) -> Vec3 {
        let [na, nb, nc] = verts.map(|i| Vec3::from(self.normals[i as usize]));
        let n = (na * l[0] + nb * l[1] + nc * l[2]).normalize_or_zero();
        let n = if back { -n } else { n };
        let p = if self.position {
            let [pa, pb, pc] = verts.map(|i| Vec3::from(self.mesh.positions[i as usize]));
            pa * l[0] + pb * l[1] + pc * l[2]
        } else {
            Vec3::ZERO
        };
        self.shader.shade(p, n)
    }
}
