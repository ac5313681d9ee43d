//! Render benchmark: a 256-segment sphere-like closed mesh at 1024×1024 in each shading mode.
//!
//! Criterion reports the time per frame and, as its throughput, shaded pixels per second
//! (`RenderStats::shaded_pixels` / time): `cargo bench --bench render`. The mesh is a hand-built UV sphere until the
//! lead's `revolve` lands; then it becomes the revolved vase.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use revolve::Mesh;
use revolve::camera::{Camera, Projection};
use revolve::raster::{self, RenderOptions, Shading};
use revolve::shade::{Light, LightKind, Lighting, Material, Viewer};

/// A closed UV sphere (poles as single vertices, shared seam), CCW from outside.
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

fn bench_render(c: &mut Criterion) {
    let mesh = uv_sphere(1.0, 256, 128);
    let camera = Camera::framing(
        Vec3::ZERO,
        1.0,
        Projection::Perspective {
            fov_y_deg: Camera::DEFAULT_FOV_Y_DEG,
        },
    );
    let lighting = Lighting {
        material: Material::default(),
        ambient: Vec3::splat(0.15),
        lights: vec![Light {
            kind: LightKind::Directional {
                direction: Vec3::new(0.6, 0.8, 0.5).normalize(),
            },
            color: Vec3::ONE,
        }],
        viewer: Viewer::Distant(camera.toward_eye()),
    };
    let mut group = c.benchmark_group("render_1024_sphere256");
    for mode in Shading::ALL {
        let opts = RenderOptions {
            width: 1024,
            height: 1024,
            shading: mode,
            ..Default::default()
        };
        let (_, stats) = raster::render(&mesh, &camera, &lighting, &opts);
        eprintln!("{mode}: {stats:?}");
        group.throughput(Throughput::Elements(stats.shaded_pixels));
        group.bench_function(mode.name(), |b| {
            b.iter(|| raster::render(black_box(&mesh), &camera, &lighting, black_box(&opts)))
        });
    }
    group.finish();
}

criterion_group!(benches, bench_render);
criterion_main!(benches);
