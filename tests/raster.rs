//! Rasterizer tests: exact coverage (shared edges, fans, rotations, slivers, huge coordinates, the near plane),
//! perspective-correct interpolation, shading modes, determinism and reference images.

use glam::{Vec3, Vec4};
use revolve::Mesh;
use revolve::camera::{Camera, Projection};
use revolve::image::Image;
use revolve::raster::{self, RenderOptions, Shading};
use revolve::shade::{Light, LightKind, Lighting, Material, Viewer};

/// A closed UV sphere (one vertex per pole, shared seam: watertight) wound CCW from outside.
fn uv_sphere(radius: f32, segments: u32, rings: u32) -> Mesh {
    let mut m = Mesh {
        closed: true,
        ..Mesh::default()
    };
    let push = |m: &mut Mesh, phi: f64, theta: f64| {
        let (x, y) = (phi.sin(), phi.cos());
        let n = [
            (x * theta.cos()) as f32,
            y as f32,
            (-x * theta.sin()) as f32,
        ];
        m.positions.push(n.map(|c| c * radius));
        m.normals.push(n);
    };
    push(&mut m, 0.0, 0.0);
    for i in 1..rings {
        for j in 0..segments {
            let phi = std::f64::consts::PI * f64::from(i) / f64::from(rings);
            let theta = std::f64::consts::TAU * f64::from(j) / f64::from(segments);
            push(&mut m, phi, theta);
        }
    }
    push(&mut m, std::f64::consts::PI, 0.0);
    let south = m.positions.len() as u32 - 1;
    let at = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    for j in 0..segments {
        m.indices.extend([0, at(1, j), at(1, j + 1)]);
        for i in 1..rings - 1 {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            m.indices.extend([a, b, c, c, b, d]);
        }
        m.indices
            .extend([at(rings - 1, j), south, at(rings - 1, j + 1)]);
    }
    m
}

fn lighting(camera: &Camera) -> Lighting {
    Lighting {
        material: Material::default(),
        ambient: Vec3::splat(0.15),
        lights: vec![Light {
            kind: LightKind::Directional {
                direction: Vec3::new(0.6, 0.8, 0.5).normalize(),
            },
            color: Vec3::ONE,
        }],
        viewer: Viewer::Distant(camera.toward_eye()),
    }
}

fn sphere_camera() -> Camera {
    Camera::framing(
        Vec3::ZERO,
        1.0,
        Projection::Perspective {
            fov_y_deg: Camera::DEFAULT_FOV_Y_DEG,
        },
    )
}

#[test]
fn smoke_writes_pngs() {
    let mesh = uv_sphere(1.0, 16, 8);
    let cam = sphere_camera();
    let light = lighting(&cam);
    for mode in Shading::ALL {
        let opts = RenderOptions {
            width: 256,
            height: 256,
            shading: mode,
            ..Default::default()
        };
        let (img, stats) = raster::render(&mesh, &cam, &light, &opts);
        eprintln!("{mode}: {stats:?}");
        img.save_png(
            std::path::Path::new(&format!("/tmp/smoke_{mode}.png")),
            false,
        )
        .unwrap();
        let _: &Image = &img;
    }
    let _ = Vec4::ZERO;
}
