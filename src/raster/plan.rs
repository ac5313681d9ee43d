//! The frame plan: every decision about what a frame simulates and which kernel runs, made once per frame
//! and read by every stage. Nothing downstream re-derives a choice from the data, and the CPU is asked what it
//! can do once per process ([`Lanes::cpu`]).
//!
//! Rules:
//! - **Effects** come from the scene: a term that cannot change a pixel is not simulated. A light of colour 0
//!   and a directional light that no vertex normal of a closed mesh faces (every `N·L <= −1e-3`, so no
//!   interpolated normal can face it either) are dropped before the frame; each added exactly `+0` to every
//!   pixel it reached, so dropping it changes no bit. A zero `k_s` skips the highlight, positions are
//!   interpolated only for a point light or a local viewer. Perspective correction is a factor `1/w` per
//!   vertex folded into each triangle's planes once; an orthographic camera's `w` is 1, so the same planes are
//!   exactly the affine ones and there is no divide to skip.
//! - **Kernels** come from the mode, the effects and the lane width: the widest the CPU has, or the one an
//!   override forces ([`LaneChoice`], the `REVOLVE_LANES` environment variable). Every width gives the same
//!   image bit for bit: the lane kernels make the scalar stages' float operations in the same order.
//! - [`FramePlan::everything`] plans the general path instead: every light, every term, positions interpolated,
//!   lit one point at a time through [`Lighting::shade`] — the reference the planned frames are tested against.
//!
//! The plan reads the shading mode and the lane choice, not the render options: [`FramePlan::for_shader`] and
//! [`FramePlan::everything`], which take them, are defined beside them in `mod.rs`.

use std::fmt;

use glam::Vec3;
use rayon::prelude::*;

use super::bin::Geometry;
use super::interp::vertex_normals;
use super::shader::SurfaceShader;
use super::shading::Shading;
use super::width::{LaneChoice, LaneSource, Lanes};
use crate::camera::{Camera, Projection};
use crate::mesh::Mesh;
use crate::shade::{LightKind, Lighting, Viewer};
use crate::wide::normalize;

/// What the depth pass keeps per pixel and setup makes per triangle: what the resolve reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interpolate {
    /// The visible triangle's id (faceted: one colour per triangle).
    FaceId,
    /// Colour planes: the lit vertex colours blended per pixel (Gouraud).
    ColorPlanes,
    /// Normal planes: the vertex normals blended per pixel (Phong without a surface point).
    NormalPlanes,
    /// Normal planes, and each pixel's surface point recovered from its depth (Phong with a surface point).
    NormalsAndPositions,
}

/// The resolve kernel: how covered pixels become colours.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Resolve {
    /// Faceted: each triangle lit once, its colour looked up per pixel.
    FacetedTable,
    /// Gouraud: colour planes divided per pixel.
    GouraudPlanes,
    /// Phong from normal planes: renormalised and lit per pixel.
    PhongNormals,
    /// Phong with a surface point: as `PhongNormals`, at each pixel's point recovered from its depth.
    PhongSurface,
}

/// One effect of the lighting model and whether the frame simulates it, with why.
#[derive(Debug, Clone, PartialEq)]
pub struct Effect {
    /// The effect (`specular`, `point lights`, …).
    pub name: &'static str,
    /// Whether the frame simulates it.
    pub on: bool,
    /// Why, in a few words (`k_s = 0`, `2 of 3 lights`).
    pub why: String,
}

/// Everything a frame decided before drawing: the effects simulated, what is interpolated, which kernels run
/// at which width. Built once per frame ([`super::plan_frame`] from a [`Lighting`], [`FramePlan::for_shader`] for
/// any shader); printed by `revolve render --explain`.
#[derive(Debug, Clone, PartialEq)]
pub struct FramePlan {
    /// The shading mode.
    pub mode: Shading,
    /// The lane width of the frame.
    pub lanes: Lanes,
    /// Where the width came from.
    pub lanes_source: LaneSource,
    /// What the depth pass keeps per pixel.
    pub interpolate: Interpolate,
    /// The resolve kernel.
    pub resolve: Resolve,
    /// The width the resolve runs at (the frame's, or narrower where the shader has no wider kernel).
    pub resolve_lanes: Lanes,
    /// Back faces culled (a closed mesh) or drawn two-sided with flipped normals (an open one).
    pub cull_back_faces: bool,
    /// The camera's projection is perspective (an orthographic one interpolates affinely, exactly).
    pub perspective: bool,
    /// The lighting effects, each on or off with why; empty for a shader other than [`Lighting`]'s.
    pub effects: Vec<Effect>,
    /// The lights dropped as unable to change a pixel (indices into [`Lighting::lights`]).
    pub dropped_lights: Vec<usize>,
    /// The general path: everything simulated, one point at a time ([`FramePlan::everything`]).
    pub general: bool,
}

/// How far past grazing (`N·L <= −this`) every vertex normal must face for a directional light to be dropped:
/// an interpolated normal is a positive blend of its triangle's vertex normals, renormalised, so its `N·L` is
/// negative too, by far more than `f32` rounding (about 1e-7) could move it.
pub const UNSEEN_LIGHT_MARGIN: f32 = 1e-3;

impl FramePlan {
    /// The plan for `mesh` seen by `camera` under `lighting` in mode `shading` at the width `choice` gives,
    /// once binning made `g` (which says which triangles are drawn): the effects the scene calls for and the
    /// kernels that simulate exactly those. [`FramePlan::lighting`] gives the lighting it planned (the dropped
    /// lights removed).
    pub(crate) fn with_geometry(
        mesh: &Mesh,
        camera: &Camera,
        lighting: &Lighting,
        shading: Shading,
        choice: LaneChoice,
        g: &Geometry,
    ) -> FramePlan {
        let dropped = dropped_lights(mesh, lighting, shading, g);
        let indices: Vec<usize> = dropped.iter().map(|d| d.0).collect();
        let planned = without(lighting, &indices);
        let prepared = crate::shade::PreparedLighting::new(&planned);
        let mut plan = FramePlan::planned(mesh, camera, &prepared, shading, choice);
        plan.effects = effects(lighting, &planned, &dropped, shading);
        plan.dropped_lights = indices;
        plan
    }

    /// [`FramePlan::for_shader`] for mode `shading` at the width `choice` gives.
    pub(crate) fn planned<S: SurfaceShader>(
        mesh: &Mesh,
        camera: &Camera,
        shader: &S,
        shading: Shading,
        choice: LaneChoice,
    ) -> FramePlan {
        let (lanes, lanes_source) = choice.resolve_or_cpu();
        let needs_position = shader.needs_position();
        let (interpolate, resolve) = match shading {
            Shading::Faceted => (Interpolate::FaceId, Resolve::FacetedTable),
            Shading::Gouraud => (Interpolate::ColorPlanes, Resolve::GouraudPlanes),
            Shading::Phong if needs_position => {
                (Interpolate::NormalsAndPositions, Resolve::PhongSurface)
            }
            Shading::Phong => (Interpolate::NormalPlanes, Resolve::PhongNormals),
        };
        // Every resolve is one kernel over the lane layer, run at the frame's width for any shader (one that
        // does not light in lanes is called lane by lane by `SurfaceShader::shade_lanes`'s default).
        let resolve_lanes = lanes;
        FramePlan {
            mode: shading,
            lanes,
            lanes_source,
            interpolate,
            resolve,
            resolve_lanes,
            cull_back_faces: mesh.closed,
            perspective: matches!(camera.projection, Projection::Perspective { .. }),
            effects: Vec::new(),
            dropped_lights: Vec::new(),
            general: false,
        }
    }

    /// [`FramePlan::everything`] for mode `shading`.
    pub(crate) fn general(mesh: &Mesh, camera: &Camera, shading: Shading) -> FramePlan {
        let (interpolate, resolve) = match shading {
            Shading::Faceted => (Interpolate::FaceId, Resolve::FacetedTable),
            Shading::Gouraud => (Interpolate::ColorPlanes, Resolve::GouraudPlanes),
            Shading::Phong => (Interpolate::NormalsAndPositions, Resolve::PhongSurface),
        };
        FramePlan {
            mode: shading,
            lanes: Lanes::Scalar,
            lanes_source: LaneSource::Forced,
            interpolate,
            resolve,
            resolve_lanes: Lanes::Scalar,
            cull_back_faces: mesh.closed,
            perspective: matches!(camera.projection, Projection::Perspective { .. }),
            effects: Vec::new(),
            dropped_lights: Vec::new(),
            general: true,
        }
    }

    /// The lighting this plan renders: `lighting` without the dropped lights.
    pub fn lighting(&self, lighting: &Lighting) -> Lighting {
        without(lighting, &self.dropped_lights)
    }
}

/// The lights of `lighting` that cannot change a pixel in `mode`, with why: colour 0, or, for a closed mesh
/// (lit on its outer side only), a directional light that no triangle binning kept in `g` can be lit by.
/// Exact per mode: faceted tests each kept face's unit normal as the face stage makes it, Gouraud each kept
/// vertex's unit normal as the vertex stage makes it (`N·L <= 0` gates the light off in both), and Phong each
/// kept vertex normal with [`UNSEEN_LIGHT_MARGIN`] (a pixel's normal is their renormalised blend).
fn dropped_lights(
    mesh: &Mesh,
    lighting: &Lighting,
    mode: Shading,
    g: &Geometry,
) -> Vec<(usize, &'static str)> {
    let mut out = Vec::new();
    let normals = vertex_normals(mesh);
    for (k, light) in lighting.lights.iter().enumerate() {
        if light.color == Vec3::ZERO {
            out.push((k, "colour 0"));
            continue;
        }
        let LightKind::Directional { direction: l } = light.kind else {
            continue;
        };
        if !mesh.closed {
            continue; // two-sided: a flipped normal may face any light
        }
        let unit = |m: [f32; 3]| Vec3::from(normalize::<f32>(m));
        let tri = |t: u32| {
            let i = 3 * t as usize;
            [0, 1, 2].map(|c| mesh.indices[i + c] as usize)
        };
        // Whether `N·L` passes `shade`'s gate `N·L <= floor` (a NaN does not: it is lit, as in `shade`).
        let gated = |nl: f32, floor: f32| nl <= floor;
        // Whether kept triangle `t` can be lit by the light.
        let lit = |t: u32| -> bool {
            let v = tri(t);
            match mode {
                Shading::Faceted => {
                    let [a, b, c] = v.map(|i| Vec3::from(mesh.positions[i]));
                    !gated((b - a).cross(c - a).normalize_or_zero().dot(l), 0.0)
                }
                Shading::Gouraud => v.iter().any(|&i| !gated(unit(normals[i]).dot(l), 0.0)),
                Shading::Phong => v
                    .iter()
                    .any(|&i| !gated(unit(normals[i]).dot(l), -UNSEEN_LIGHT_MARGIN)),
            }
        };
        if !g.kept_chunks().any(|kept| kept.iter().any(|k| lit(k.tri))) {
            out.push((k, "no drawn triangle faces it"));
        }
    }
    out
}

/// `lighting` without the lights whose indices are in `dropped`.
fn without(lighting: &Lighting, dropped: &[usize]) -> Lighting {
    let mut l = lighting.clone();
    let mut k = 0;
    l.lights.retain(|_| {
        k += 1;
        !dropped.contains(&(k - 1))
    });
    l
}

/// The effects table for `--explain`.
fn effects(
    scene: &Lighting,
    planned: &Lighting,
    dropped: &[(usize, &'static str)],
    mode: Shading,
) -> Vec<Effect> {
    let m = &scene.material;
    let e = |name, on, why: String| Effect { name, on, why };
    let points = planned
        .lights
        .iter()
        .filter(|l| matches!(l.kind, LightKind::Point { .. }))
        .count();
    let attenuating = planned
        .lights
        .iter()
        .filter(|l| match l.kind {
            // `min(1, 1/(a0 + a1·d + a2·d²))` is 1 everywhere when a1 = a2 = 0 and a0 <= 1.
            LightKind::Point {
                attenuation: [a0, a1, a2],
                ..
            } => !(a1 == 0.0 && a2 == 0.0 && a0 <= 1.0),
            LightKind::Directional { .. } => false,
        })
        .count();
    let local = matches!(scene.viewer, Viewer::Local(_));
    let n = planned.lights.len();
    let mut out = vec![
        e(
            "emission",
            m.emission != Vec3::ZERO,
            if m.emission != Vec3::ZERO {
                "k_e set".into()
            } else {
                "k_e = 0".into()
            },
        ),
        e(
            "ambient",
            m.ambient * scene.ambient != Vec3::ZERO,
            if scene.ambient == Vec3::ZERO {
                "I_a = 0".into()
            } else if m.ambient == Vec3::ZERO {
                "k_a = 0".into()
            } else {
                "k_a·I_a added once per pixel".into()
            },
        ),
        e(
            "lights",
            n > 0,
            format!(
                "{n} of {}{}",
                scene.lights.len(),
                dropped
                    .iter()
                    .map(|(k, why)| format!("; light {} dropped ({why})", k + 1))
                    .collect::<String>()
            ),
        ),
        e(
            "diffuse",
            n > 0 && m.diffuse != Vec3::ZERO,
            if m.diffuse == Vec3::ZERO {
                "k_d = 0".into()
            } else {
                format!("{n} light(s)")
            },
        ),
        e(
            "specular",
            n > 0 && m.specular != Vec3::ZERO,
            if m.specular == Vec3::ZERO {
                "k_s = 0".into()
            } else {
                format!(
                    "{n} light(s), n_s = {}",
                    crate::echo::number_f32(m.shininess)
                )
            },
        ),
        e(
            "point lights",
            points > 0,
            format!("{points} point, {} directional", n - points),
        ),
        e(
            "attenuation",
            attenuating > 0,
            if points == 0 {
                "no point lights".into()
            } else {
                format!("{attenuating} of {points} point light(s) dim with distance")
            },
        ),
        e(
            "local viewer",
            local,
            if local {
                "V per pixel".into()
            } else {
                "V fixed for the frame".into()
            },
        ),
    ];
    let positions = mode == Shading::Phong && (local || points > 0);
    out.push(e(
        "surface positions",
        positions,
        match (mode, local || points > 0) {
            (Shading::Phong, true) => "a point light or a local viewer".into(),
            (Shading::Phong, false) => "distant viewer, directional lights only".into(),
            _ => format!("{mode} lights vertices or faces"),
        },
    ));
    out
}

impl fmt::Display for FramePlan {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(
            f,
            "plan: {} shading, {}{}",
            self.mode,
            self.lanes,
            match self.lanes_source {
                LaneSource::Cpu => " (the CPU's widest)",
                LaneSource::Forced if self.general => " (the general path)",
                LaneSource::Forced => " (forced)",
                LaneSource::Environment => " (REVOLVE_LANES)",
            }
        )?;
        for e in &self.effects {
            writeln!(
                f,
                "  {:<18} {} ({})",
                format!("{}:", e.name),
                if e.on { "simulated" } else { "skipped" },
                e.why
            )?;
        }
        if self.general {
            writeln!(
                f,
                "  {:<18} every light and term, one point at a time",
                "effects:"
            )?;
        }
        writeln!(
            f,
            "  {:<18} {}",
            "interpolation:",
            if self.perspective {
                "perspective-correct (perspective camera)"
            } else {
                "affine, exactly (orthographic camera: w = 1 at every vertex)"
            }
        )?;
        writeln!(
            f,
            "  {:<18} only triangles that touch a clip plane",
            "clipping:"
        )?;
        writeln!(
            f,
            "  {:<18} {}",
            "faces:",
            if self.cull_back_faces {
                "back faces culled (closed mesh)"
            } else {
                "two-sided, normals turned toward the viewer (open mesh)"
            }
        )?;
        let avx2 = if self.lanes.avx2() {
            "8 lanes (AVX2)"
        } else {
            "scalar"
        };
        writeln!(f, "  {:<18} {avx2}", "vertex, setup:")?;
        writeln!(
            f,
            "  {:<18} {}",
            "depth:",
            if self.lanes.avx2() {
                "rows of 8 or 16 pixels (AVX2 stamp)"
            } else {
                "span by span"
            }
        )?;
        let kept = match self.interpolate {
            Interpolate::FaceId => "triangle id per pixel",
            Interpolate::ColorPlanes => "colour planes (vertex colours blended per pixel)",
            Interpolate::NormalPlanes => "normal planes (vertex normals blended per pixel)",
            Interpolate::NormalsAndPositions => {
                "normal planes (each pixel's point recovered from its depth)"
            }
        };
        writeln!(f, "  {:<18} {kept}", "depth keeps:")?;
        let resolve = match self.resolve {
            Resolve::FacetedTable => "faceted: each triangle lit once, looked up per pixel",
            Resolve::GouraudPlanes => "Gouraud from colour planes",
            Resolve::PhongNormals => "Phong from normal planes",
            Resolve::PhongSurface => "Phong with surface points",
        };
        write!(f, "  {:<18} {resolve}, {}", "resolve:", self.resolve_lanes)
    }
}
