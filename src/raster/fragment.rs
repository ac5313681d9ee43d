//! The shade stage: what colour a visible surface point gets, per mode (SPEC §6), set up once per frame.
//!
//! - **faceted**: the geometric face normal, lit once at the centroid: every triangle a band draws, four at a
//!   time ([`FrameShading::flat_colors`]), before the band is resolved.
//! - **Gouraud**: each vertex lit once per frame (the rasterizer lights only the vertices of triangles it draws);
//!   per pixel the three colours are weighted by the perspective-correct barycentrics (the rasterizer blends
//!   them as planes, `Σ e_i·C_i / Σ e_i`, in setup and the depth pass; [`FrameShading::color`] and the
//!   run-by-run resolve weight them one by one, equal to rounding).
//! - **Phong**: per pixel the vertex normals are weighted, renormalised and lit; the world position is
//!   interpolated too only when the shader says it needs one ([`SurfaceShader::needs_position`]).
//!
//! Open (two-sided) surfaces seen from behind use the flipped normal: faceted and Phong negate it, Gouraud uses
//! a second set of vertex colours lit with the negated normals.
//!
//! Nothing here knows about coverage or depth: the rasterizer calls it once per covered pixel after the depth
//! pass, through a [`Mode`] (a set-up per run of pixels showing one triangle, then a small per-pixel function),
//! and a ray caster can call [`FrameShading::color`] with its own hit points. The shader it lights with is a
//! [`SurfaceShader`] (`shader.rs`); vertex colours and the faceted table are each one kernel over the lane layer
//! (`crate::wide`), normals made unit by its one normalisation, so every width lights every vertex, face and
//! pixel with the same bits.

use std::borrow::Cow;
use std::sync::atomic::{AtomicBool, Ordering};

use glam::Vec3;
#[cfg(test)]
use glam::Vec3A;
use rayon::prelude::*;

use super::bin::{Facing, Geometry};
#[cfg(test)]
use super::interp::{AttrRow, RowPlanes};
use super::interp::{Unproject, vertex_normals};
use super::pixel::sanitize;
use super::plan::{FramePlan, Interpolate};
use super::setup::ShadeRecord;
use super::shader::{LaneJob, LaneShader, SurfaceShader};
use super::shading::Shading;
use super::width::Lanes;
use crate::mesh::Mesh;
use crate::wide::{self, F32s, Kernel, Mask, V3, normalize};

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
    /// Phong: the shader needs the surface point.
    position: bool,
    /// Phong with a surface point: how the resolve recovers each pixel's point from its depth.
    unproject: Unproject,
    /// The frame's lane width (the plan's): which kernels light vertices and faces.
    lanes: Lanes,
}

impl<'a, S: SurfaceShader> FrameShading<'a, S> {
    /// Sets up `mode` for `mesh` under `shader`: for Gouraud this lights every vertex (twice for an open mesh,
    /// once per side).
    pub fn new(mesh: &'a Mesh, shader: &'a S, mode: Shading) -> FrameShading<'a, S> {
        let mut s = Self::bare(mesh, shader, mode);
        if mode == Shading::Gouraud {
            s.front = s.vertex_colors(1.0, None);
            if !mesh.closed {
                s.back = s.vertex_colors(-1.0, None);
            }
        }
        s
    }

    /// [`FrameShading::new`] for the rasterizer, readying `g` (made from `mesh`) for it: Gouraud lights only the
    /// vertices of triangles that setup kept, on the side they are seen from (others get black, and are never
    /// read), and gives them to `g` as colour planes (the stage itself then holds no vertex colours); Phong
    /// without a surface point gives `g` normal planes ([`FrameShading::normal_planes`]). Either way `g` makes
    /// no shade records.
    #[cfg(test)]
    pub(crate) fn for_geometry(
        mesh: &'a Mesh,
        shader: &'a S,
        mode: Shading,
        g: &mut Geometry<'a>,
    ) -> FrameShading<'a, S> {
        let s = Self::bare(mesh, shader, mode);
        s.attach(g)
    }

    /// [`FrameShading::for_geometry`] as the frame `plan` says, at width `lanes` (the plan's, at most the
    /// CPU's): what setup blends into planes is the plan's [`Interpolate`], not a choice made here.
    pub(crate) fn for_plan(
        mesh: &'a Mesh,
        shader: &'a S,
        plan: &FramePlan,
        lanes: Lanes,
        unproject: Unproject,
        g: &mut Geometry<'a>,
    ) -> FrameShading<'a, S> {
        let mut s = Self::bare(mesh, shader, plan.mode);
        s.position = plan.interpolate == Interpolate::NormalsAndPositions;
        s.unproject = unproject;
        s.lanes = lanes;
        s.attach(g)
    }

    /// Gives `g` the planes this stage's mode and needs call for (see [`FrameShading::for_geometry`]).
    fn attach(self, g: &mut Geometry<'a>) -> FrameShading<'a, S> {
        let s = self;
        let (mesh, mode) = (s.mesh, s.mode);
        if s.normal_planes() {
            g.interpolate_normals(mesh, false);
        }
        if mode == Shading::Gouraud {
            // The vertices of the kept triangles, marked in parallel (binning's chunks; a flag set twice is
            // still set). A closed mesh's back colours are never made, so its back flags are not needed.
            let n = mesh.positions.len();
            let flags =
                |n: usize| -> Vec<AtomicBool> { (0..n).map(|_| AtomicBool::new(false)).collect() };
            let (front, back) = (flags(n), flags(if mesh.closed { 0 } else { n }));
            let tri = |t: u32| &mesh.indices[3 * t as usize..3 * t as usize + 3];
            let set = |flags: &[AtomicBool], t: u32| {
                for &v in tri(t) {
                    flags[v as usize].store(true, Ordering::Relaxed);
                }
            };
            g.kept_chunks().for_each(|kept| {
                for k in kept {
                    // A clipped triangle's facing is decided in setup: light its vertices both ways.
                    if k.facing != Facing::Back {
                        set(&front, k.tri);
                    }
                    if k.facing != Facing::Front && !mesh.closed {
                        set(&back, k.tri);
                    }
                }
            });
            let plain = |f: Vec<AtomicBool>| -> Vec<bool> {
                f.into_iter().map(AtomicBool::into_inner).collect()
            };
            let (front, back) = (plain(front), plain(back));
            let front = s.vertex_colors(1.0, Some(&front));
            let back = if mesh.closed {
                Vec::new()
            } else {
                s.vertex_colors(-1.0, Some(&back))
            };
            // The colours go to the geometry, whose colour planes are all the resolve reads.
            g.interpolate_colors(front, back, false);
        }
        s
    }

    /// The stage without Gouraud's vertex colours.
    fn bare(mesh: &'a Mesh, shader: &'a S, mode: Shading) -> FrameShading<'a, S> {
        FrameShading {
            mode,
            shader,
            mesh,
            normals: vertex_normals(mesh),
            front: Vec::new(),
            back: Vec::new(),
            position: shader.needs_position(),
            unproject: Unproject::ORIGIN,
            lanes: Lanes::cpu(),
        }
    }

    /// The mode this stage shades in.
    pub fn mode(&self) -> Shading {
        self.mode
    }

    /// Whether the frame needs each triangle's [`AttrPlanes`](super::interp::AttrPlanes) (Phong): then setup
    /// blends the vertex normals once per triangle ([`Geometry::interpolate_normals`]), the depth pass writes
    /// the winner's normal per pixel, and no pixel needs its weights (a surface point comes from the depth:
    /// [`FrameShading::unproject`]).
    pub(crate) fn normal_planes(&self) -> bool {
        self.mode == Shading::Phong
    }

    /// How the Phong resolve recovers a pixel's surface point from its depth (set by the plan; every point the
    /// origin otherwise).
    pub(crate) fn unproject(&self) -> &Unproject {
        &self.unproject
    }

    /// The shader this stage lights with.
    pub(crate) fn shader(&self) -> &'a S {
        self.shader
    }

    /// Every vertex lit with its normal times `sign`, or only those marked in `used` (the rest black): one
    /// kernel ([`VertexColors`]) at the frame's width, on chunks of vertices in parallel for a large mesh.
    pub(crate) fn vertex_colors(&self, sign: f32, used: Option<&[bool]>) -> Vec<Vec3> {
        let n = self.mesh.positions.len();
        let mut colors = vec![Vec3::ZERO; n];
        let width = self.lanes.wide();
        let chunk = |(c, out): (usize, &mut [Vec3])| {
            let at = c * VERTEX_CHUNK;
            let kernel = VertexColors {
                shader: self.shader,
                positions: &self.mesh.positions[at..at + out.len()],
                normals: &self.normals[at..at + out.len()],
                used: used.map(|u| &u[at..at + out.len()]),
                sign,
                out,
            };
            wide::run(width, kernel);
        };
        if n < PARALLEL_MIN {
            colors.chunks_mut(VERTEX_CHUNK).enumerate().for_each(chunk);
        } else {
            colors
                .par_chunks_mut(VERTEX_CHUNK)
                .enumerate()
                .for_each(chunk);
        }
        colors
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
    pub(crate) fn faceted(&self, verts: [u32; 3], back: bool) -> Vec3 {
        let (p, n) = self.face(verts, back);
        self.shader.shade(p, n)
    }

    /// The centroid and unit face normal (turned over when `back`) of the triangle `verts`: where and with
    /// what normal faceted shading lights it.
    #[inline(always)]
    fn face(&self, verts: [u32; 3], back: bool) -> (Vec3, Vec3) {
        let [a, b, c] = verts.map(|i| Vec3::from(self.mesh.positions[i as usize]));
        let n = (b - a).cross(c - a).normalize_or_zero();
        ((a + b + c) / 3.0, if back { -n } else { n })
    }

    /// The faceted colour of each record's triangle into `out` (by record id), made finite by [`sanitize`]
    /// (what the write stage does to every colour): one kernel ([`FlatColors`]) at the frame's width, each
    /// colour [`FrameShading::color`]'s faceted colour bit for bit.
    pub(crate) fn flat_colors(&self, records: &[ShadeRecord], out: &mut Vec<[f32; 3]>) {
        // Every colour is written below: only a longer table than the band's last is filled first.
        out.resize(records.len(), [0.0; 3]);
        let kernel = FlatColors {
            shader: self.shader,
            positions: &self.mesh.positions,
            records,
            out,
        };
        wide::run(self.lanes.wide(), kernel);
    }

    /// Gouraud: the vertex colours weighted by `l`.
    fn gouraud(&self, verts: [u32; 3], l: [f32; 3], back: bool) -> Vec3 {
        let colors = if back { &self.back } else { &self.front };
        let [a, b, c] = verts.map(|i| colors[i as usize]);
        a * l[0] + b * l[1] + c * l[2]
    }

    /// Phong: the vertex normals weighted by `l`, renormalised (turned over when `back`), lit.
    fn phong(&self, verts: [u32; 3], l: [f32; 3], back: bool) -> Vec3 {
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

#[cfg(test)]
/// One shading mode as the resolve pass runs it: a set-up per *run* (consecutive pixels of one row showing the
/// same triangle), then a colour per pixel of the run. Everything a run shares — the record, the triangle's
/// vertex data, the row's plane values — is fetched once.
pub(crate) trait Mode: Sync {
    /// What a run shares.
    type Run;
    /// Sets up the run of record `r` on row `y`.
    fn begin(&self, r: &ShadeRecord, y: i32) -> Self::Run;
    /// The colour at column `x` of the run.
    fn color(&self, run: &Self::Run, x: i32) -> Vec3;

    /// Writes the run's pixels `x0..x0 + out.len()` into `out`, each [`Mode::color`] made finite by
    /// [`sanitize`] (what the write stage does to every colour).
    #[inline(always)]
    fn write_run(&self, run: &Self::Run, x0: usize, out: &mut [[f32; 3]]) {
        for (i, o) in out.iter_mut().enumerate() {
            *o = sanitize(self.color(run, (x0 + i) as i32)).to_array();
        }
    }
}

#[cfg(test)]
/// Gouraud: vertex colours blended by the perspective-correct weights.
pub(crate) struct Gouraud<'s, 'a, S: SurfaceShader>(pub &'s FrameShading<'a, S>);

#[cfg(test)]
impl<S: SurfaceShader> Mode for Gouraud<'_, '_, S> {
    type Run = (RowPlanes, [Vec3A; 3]);

    #[inline(always)]
    fn begin(&self, r: &ShadeRecord, y: i32) -> Self::Run {
        let colors = if r.back { &self.0.back } else { &self.0.front };
        (
            r.planes.row(y),
            r.verts.map(|i| Vec3A::from(colors[i as usize])),
        )
    }

    #[inline(always)]
    fn color(&self, (planes, c): &Self::Run, x: i32) -> Vec3 {
        let l = planes.weights(x);
        Vec3::from(c[0] * l.x + c[1] * l.y + c[2] * l.z)
    }
}

/// Phong: with a surface point (the shader needs it), the normals (turned toward the viewer once per run) and
/// points blended by the perspective-correct weights per pixel; without one, the record's
/// [`AttrPlanes`](super::interp::AttrPlanes) evaluated per pixel, as the depth pass writes them.
#[cfg(test)]
pub(crate) struct Phong<'s, 'a, S: SurfaceShader>(pub &'s FrameShading<'a, S>);

/// What one Phong run shares: the weights' planes and the vertex normals and points (with a surface point), or
/// the blended normal's planes along the row (without).
#[cfg(test)]
pub(crate) enum PhongRun {
    /// The shader needs the point.
    Weighted {
        planes: RowPlanes,
        n: [Vec3A; 3],
        p: [Vec3A; 3],
    },
    /// Normals only.
    Normal(AttrRow),
}

#[cfg(test)]
impl<S: SurfaceShader> Mode for Phong<'_, '_, S> {
    type Run = PhongRun;

    #[inline(always)]
    fn begin(&self, r: &ShadeRecord, y: i32) -> PhongRun {
        let s = self.0;
        if !s.position {
            return PhongRun::Normal(r.attrs.row(y));
        }
        let sign = if r.back { -1.0 } else { 1.0 };
        PhongRun::Weighted {
            planes: r.planes.row(y),
            n: r.verts
                .map(|i| sign * Vec3A::from_array(s.normals[i as usize])),
            p: r.verts
                .map(|i| Vec3A::from_array(s.mesh.positions[i as usize])),
        }
    }

    #[inline(always)]
    fn color(&self, run: &PhongRun, x: i32) -> Vec3 {
        let (p, n) = self.surface(run, x);
        self.0
            .shader
            .shade(p, Vec3::from(normalize::<f32>(n.to_array())))
    }
}

#[cfg(test)]
impl<S: SurfaceShader> Phong<'_, '_, S> {
    /// The point (zero when the shader does not need it) and the blended normal, *not yet normalised*
    /// ([`normalize`] does that), at column `x` of the run.
    #[inline(always)]
    pub(crate) fn surface(&self, run: &PhongRun, x: i32) -> (Vec3, Vec3) {
        match run {
            PhongRun::Weighted { planes, n, p } => {
                let l = planes.weights(x);
                let normal = n[0] * l.x + n[1] * l.y + n[2] * l.z;
                let position = p[0] * l.x + p[1] * l.y + p[2] * l.z;
                (Vec3::from(position), Vec3::from(normal))
            }
            PhongRun::Normal(row) => (Vec3::ZERO, row.at(x).truncate()),
        }
    }
}

/// Vertices per chunk of [`FrameShading::vertex_colors`] (a multiple of every width): the unit of parallel
/// work, and of one entry into the lane kernel.
const VERTEX_CHUNK: usize = 1024;

/// Lanes `[x, y, z]` of the vectors `v[base + i]` (`len` of them), lane `i` of a short group repeating the last.
/// Loops, not closures: a closure is a function of its own, maybe compiled without the width's instructions.
#[inline(always)]
fn gather3<L: F32s>(v: &[[f32; 3]], base: usize, len: usize) -> V3<L> {
    let mut buf = [[0.0f32; 16]; 3];
    // An index loop: the zipped iterators clippy suggests cost Gouraud's vertex stage 2% of a frame's
    // instructions.
    #[allow(clippy::needless_range_loop)]
    for i in 0..L::LANES {
        let at = base + i.min(len - 1);
        for k in 0..3 {
            buf[k][i] = v[at][k];
        }
    }
    [
        L::from_slice(&buf[0]),
        L::from_slice(&buf[1]),
        L::from_slice(&buf[2]),
    ]
}

/// The first `L::LANES` values of three structure-of-arrays buffers, as lanes.
#[inline(always)]
fn soa<L: F32s>(v: &[[f32; 16]; 3]) -> V3<L> {
    [
        L::from_slice(&v[0]),
        L::from_slice(&v[1]),
        L::from_slice(&v[2]),
    ]
}

/// The kernel of [`FrameShading::vertex_colors`] on one chunk of vertices: a group of `L::LANES` vertices at
/// a time, the normals made unit ([`normalize`]) and times the sign (so a masked lane is `±0`, as `sign · 0`),
/// lit through the shader's lanes. A short last group repeats its last vertex; a group with no used
/// vertex is not lit.
struct VertexColors<'a, S> {
    shader: &'a S,
    positions: &'a [[f32; 3]],
    normals: &'a [[f32; 3]],
    used: Option<&'a [bool]>,
    sign: f32,
    out: &'a mut [Vec3],
}

impl<S: SurfaceShader> Kernel for VertexColors<'_, S> {
    type Output = ();

    /// Through the shader's lanes made ready once ([`SurfaceShader::with_lanes`]).
    #[inline(always)]
    fn run<L: F32s>(self) {
        let shader = self.shader;
        shader.with_lanes::<L, _>(self)
    }
}

impl<L: F32s, S: SurfaceShader> LaneJob<L> for VertexColors<'_, S> {
    type Output = ();

    #[inline(always)]
    fn with<K: LaneShader<L>>(self, lanes: &K) {
        let sign = L::splat(self.sign);
        for (g, out) in self.out.chunks_mut(L::LANES).enumerate() {
            let base = g * L::LANES;
            let used = self.used.map(|u| &u[base..base + out.len()]);
            if used.is_some_and(|u| !u.contains(&true)) {
                continue; // already black
            }
            let len = out.len();
            let p = gather3::<L>(self.positions, base, len);
            let m = normalize(gather3::<L>(self.normals, base, len));
            let c = lanes.shade(p, [sign * m[0], sign * m[1], sign * m[2]]);
            let c = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
            for (i, o) in out.iter_mut().enumerate() {
                if used.is_none_or(|u| u[i]) {
                    *o = Vec3::new(c[0].as_ref()[i], c[1].as_ref()[i], c[2].as_ref()[i]);
                }
            }
        }
    }
}

/// The kernel of [`FrameShading::flat_colors`]: a group of `L::LANES` records at a time, each face normal the
/// cross product of [`FrameShading::face`] made unit in lanes ([`normalize`], its operations) and negated where
/// seen from behind, lit at the centroid through [`SurfaceShader::shade_lanes`]. A short last group repeats its
/// last record.
struct FlatColors<'a, S> {
    shader: &'a S,
    positions: &'a [[f32; 3]],
    records: &'a [ShadeRecord],
    out: &'a mut [[f32; 3]],
}

impl<S: SurfaceShader> Kernel for FlatColors<'_, S> {
    type Output = ();

    /// Through [`SurfaceShader::shade_lanes`]: through a rig broadcast per band instead (`with_lanes`), it
    /// measured 2% more instructions a sphere frame.
    #[inline(always)]
    fn run<L: F32s>(self) {
        // The centroid only for a shader that needs the point (the zero point otherwise, as `shade` is then
        // the same at every point).
        let position = self.shader.needs_position();
        let all = u32::MAX >> (32 - L::LANES);
        // Per lane, in scalar: the corners' cross product and centroid, as `face` makes them, and whether seen
        // from behind (1), in structure-of-arrays buffers (made once: every lane is written per group; the
        // centroids stay zero for a shader that needs no point).
        let (mut cross, mut centroid) = ([[0.0f32; 16]; 3], [[0.0f32; 16]; 3]);
        let mut back = [0.0f32; 16];
        for (group, out) in self
            .records
            .chunks(L::LANES)
            .zip(self.out.chunks_mut(L::LANES))
        {
            let len = group.len().min(16);
            for (i, r) in group[..len].iter().enumerate() {
                let [a, b, c] = r.verts.map(|i| Vec3::from(self.positions[i as usize]));
                let n = (b - a).cross(c - a);
                (cross[0][i], cross[1][i], cross[2][i]) = (n.x, n.y, n.z);
                if position {
                    let p = (a + b + c) / 3.0;
                    (centroid[0][i], centroid[1][i], centroid[2][i]) = (p.x, p.y, p.z);
                }
                back[i] = f32::from(u8::from(r.back));
            }
            // A short last group repeats its last record.
            for i in len..L::LANES {
                for k in 0..3 {
                    (cross[k][i], centroid[k][i]) = (cross[k][len - 1], centroid[k][len - 1]);
                }
                back[i] = back[len - 1];
            }
            let back = L::from_slice(&back).gt(L::splat(0.0));
            let n = normalize(soa::<L>(&cross));
            let n = [
                L::select(back, -n[0], n[0]),
                L::select(back, -n[1], n[1]),
                L::select(back, -n[2], n[2]),
            ];
            let c = self.shader.shade_lanes(soa::<L>(&centroid), n);
            L::store_rgb(c, out);
            // Made finite only when a lane is not (`|r + g + b| < ∞` is false for an infinity or a NaN).
            if (c[0] + c[1] + c[2]).is_finite().bits() & all != all {
                for o in out.iter_mut() {
                    *o = sanitize(Vec3::from(*o)).to_array();
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::raster::coverage::Piece;
    use crate::raster::draw::render_bands;
    use crate::raster::setup::Band;
    use crate::raster::test_util::{
        closed_torus, distant_lighting, grazing_camera, local_lighting, test_kernel, two_sided,
    };
    use crate::raster::{bin, vertex};
    use crate::shade::PreparedLighting;

    /// Lighting vertices (Gouraud) and faces (faceted) four or eight at a time gives each exactly the colour
    /// `shade` gives it one by one: with the prepared lighting (eight lanes where distant) and the general one,
    /// distant and local, every vertex or every third one (a vertex count that is not a multiple of four), both
    /// sides, and every record of every band of a two-sided torus (back faces included).
    #[test]
    fn batched_vertex_and_face_colours_equal_shade() {
        let mesh = two_sided("torus", 13, 10);
        let n = mesh.positions.len();
        assert!(
            !n.is_multiple_of(4),
            "{n} vertices: pick a size with a short last group (of four, so of eight too)"
        );
        let camera = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
        let used: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
        let bits = |c: Vec3| c.to_array().map(f32::to_bits);
        let mut back_faces = 0;
        for lighting in [distant_lighting(&camera), local_lighting(&camera)] {
            let prepared = PreparedLighting::new(&lighting);
            let stages = (
                FrameShading::new(&mesh, &prepared, Shading::Gouraud),
                FrameShading::new(&mesh, &lighting, Shading::Gouraud),
            );
            for general in [false, true] {
                for sign in [1.0, -1.0] {
                    for mask in [None, Some(&used[..])] {
                        let got = if general {
                            stages.1.vertex_colors(sign, mask)
                        } else {
                            stages.0.vertex_colors(sign, mask)
                        };
                        assert_eq!(got.len(), n);
                        for (i, c) in got.iter().enumerate() {
                            let want = if mask.is_some_and(|u| !u[i]) {
                                Vec3::ZERO
                            } else {
                                let p = Vec3::from(mesh.positions[i]);
                                let m = sign * Vec3::from(mesh.normals[i]).normalize_or_zero();
                                if general {
                                    lighting.shade(p, m)
                                } else {
                                    prepared.shade(p, m)
                                }
                            };
                            assert_eq!(bits(*c), bits(want), "vertex {i}, sign {sign}");
                        }
                    }
                }
            }
            // Faces: every band's records, lit four at a time, against `faceted` one by one.
            let (w, h, rows) = (61u32, 53u32, 16u32);
            let verts = vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
            let g = bin::bin_frame(
                verts,
                &mesh.indices,
                bin::Cull::None,
                w,
                h,
                rows,
                crate::raster::Lanes::cpu(),
            );
            let stage = FrameShading::new(&mesh, &prepared, Shading::Faceted);
            let (mut band, mut out) = (Band::default(), Vec::new());
            for b in 0..h.div_ceil(rows) as usize {
                let mut pieces: Vec<Piece> = Vec::new();
                g.setup_band(b, &mut band, &mut pieces);
                stage.flat_colors(&band.records, &mut out);
                assert_eq!(out.len(), band.records.len());
                for (r, c) in band.records.iter().zip(&out) {
                    let want = sanitize(stage.faceted(r.verts, r.back));
                    assert_eq!(c.map(f32::to_bits), bits(want), "triangle {}", r.tri);
                    back_faces += usize::from(r.back);
                }
            }
        }
        assert!(back_faces > 20, "only {back_faces} back faces lit");
    }

    /// Gouraud lights only the vertices of kept triangles (marked in parallel, per side); the image is the one
    /// drawn from every vertex lit, on one thread and on three, for a closed mesh and an open two-sided one.
    #[test]
    fn gouraud_marked_vertices_give_the_all_lit_image() {
        let (closed, outside) = closed_torus();
        let open = two_sided("sphere", 17, 23);
        for (mesh, camera) in [
            (&closed, outside),
            (&open, outside),
            (&open, grazing_camera()),
        ] {
            let (w, h) = (61u32, 53u32);
            let cull = if mesh.closed {
                bin::Cull::Back
            } else {
                bin::Cull::None
            };
            let geometry = || {
                let verts = vertex::project_mesh(mesh, &camera, w, h, crate::raster::Lanes::cpu());
                bin::bin_frame(
                    verts,
                    &mesh.indices,
                    cull,
                    w,
                    h,
                    8,
                    crate::raster::Lanes::cpu(),
                )
            };
            let prepared = PreparedLighting::new(&distant_lighting(&camera));
            let draw = |g: &Geometry, shading: &FrameShading<'_, PreparedLighting>| {
                let mut px = vec![[f32::NAN; 3]; (w * h) as usize];
                let (k, l) = test_kernel(g, shading);
                let counts = render_bands(g, shading, k, l, w, Vec3::splat(0.1), false, &mut px);
                (px, counts)
            };
            let mut all = geometry();
            let lit = FrameShading::new(mesh, &prepared, Shading::Gouraud);
            let back = if mesh.closed {
                Vec::new()
            } else {
                lit.vertex_colors(-1.0, None)
            };
            all.interpolate_colors(lit.vertex_colors(1.0, None), back, false);
            let want = draw(&all, &lit);
            assert!(want.1.0 > 500, "only {} pixels drawn", want.1.0);
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let got = pool.install(|| {
                    let mut g = geometry();
                    let shading =
                        FrameShading::for_geometry(mesh, &prepared, Shading::Gouraud, &mut g);
                    draw(&g, &shading)
                });
                assert_eq!(got.1, want.1, "{threads} threads");
                let same = got
                    .0
                    .iter()
                    .zip(&want.0)
                    .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
                assert!(
                    same,
                    "{threads} threads: marked lighting differs from all lit"
                );
            }
        }
    }
}
