//! Helpers shared by the raster unit tests: meshes, cameras and lighting, attribute planes for a binned
//! frame, and the resolve kernel a plan would choose.

use glam::Vec3;

use super::bin::Geometry;
use super::fragment::FrameShading;
use super::plan::Resolve;
use super::shader::SurfaceShader;
use super::shading::Shading;
use super::width::Lanes;
use crate::camera::{Camera, Projection};
use crate::mesh::Mesh;
use crate::profile::Shape;
use crate::revolve::{RevolveOptions, revolve};
use crate::shade::{Light, LightKind, Lighting, Material, Viewer};

/// The kernel a test's geometry was readied for (what a plan would have chosen), at the CPU's width.
pub(crate) fn test_kernel<S: SurfaceShader>(
    g: &Geometry,
    shading: &FrameShading<'_, S>,
) -> (Resolve, Lanes) {
    let kernel = match shading.mode() {
        Shading::Faceted => Resolve::FacetedTable,
        Shading::Gouraud => Resolve::GouraudPlanes,
        Shading::Phong if g.has_normals() => Resolve::PhongNormals,
        Shading::Phong => Resolve::PhongSurface,
    };
    (kernel, Lanes::cpu())
}

/// An eye just inside a sphere of radius 1 about the origin, looking along its wall with a wide field of
/// view: its triangles cross the near plane and the guard band.
pub(crate) fn grazing_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 0.0, 0.97),
        target: Vec3::new(1.0, 0.1, 0.9),
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y_deg: 90.0 },
        near: 0.05,
        far: 10.0,
    }
}

/// The revolved `shape` (`points` profile points, `segments` segments) drawn two-sided (not closed).
pub(crate) fn two_sided(shape: &str, points: usize, segments: u32) -> Mesh {
    let profile = Shape::parse(shape).unwrap().profile(points);
    let mut mesh = revolve(&profile, &RevolveOptions::default().with_segments(segments))
        .unwrap()
        .0;
    mesh.closed = false;
    mesh
}

/// A closed torus (back faces culled) and a camera that frames it from outside.
pub(crate) fn closed_torus() -> (Mesh, Camera) {
    let mut torus = revolve(
        &Shape::parse("torus").unwrap().profile(19),
        &RevolveOptions::default().with_segments(29),
    )
    .unwrap()
    .0;
    torus.closed = true;
    let outside = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
    (torus, outside)
}

/// Gives `g` (made from `mesh`) attribute planes: the mesh's normals, or (`colors`) made-up vertex colours
/// that differ per vertex and per side, as Gouraud's lit ones do.
pub(crate) fn give_attributes<'a>(
    g: &mut Geometry<'a>,
    mesh: &'a Mesh,
    colors: bool,
    records: bool,
) {
    if colors {
        let front: Vec<Vec3> = mesh
            .positions
            .iter()
            .map(|p| Vec3::from(*p).abs() + Vec3::new(0.1, 0.2, 0.3))
            .collect();
        let back = front
            .iter()
            .map(|c| Vec3::new(c.z, c.y, c.x) * 0.5)
            .collect();
        g.interpolate_colors(front, back, records);
    } else {
        g.interpolate_normals(mesh, records);
    }
}

pub(crate) fn light(kind: LightKind) -> Light {
    Light {
        kind,
        color: Vec3::new(1.0, 0.9, 0.8),
    }
}

/// Two directional lights and a distant viewer.
pub(crate) fn distant_lighting(camera: &Camera) -> Lighting {
    Lighting {
        material: Material::default(),
        ambient: Vec3::splat(0.1),
        lights: vec![
            light(LightKind::Directional {
                direction: Vec3::new(0.6, 0.8, 0.5).normalize(),
            }),
            light(LightKind::Directional {
                direction: Vec3::new(-0.7, 0.1, 0.7).normalize(),
            }),
        ],
        viewer: Viewer::Distant(camera.toward_eye()),
    }
}

/// [`distant_lighting`] with a local viewer and a point light besides.
pub(crate) fn local_lighting(camera: &Camera) -> Lighting {
    let mut local = distant_lighting(camera);
    local.viewer = Viewer::Local(camera.eye);
    local.lights.push(light(LightKind::Point {
        position: Vec3::new(2.0, 3.0, 2.5),
        attenuation: [1.0, 0.0, 0.02],
    }));
    local
}

/// A xorshift generator of uniform values in `[0, 1)` from `seed`: the tests' reproducible random inputs.
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> f64 {
    let mut state = seed;
    move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64
    }
}
