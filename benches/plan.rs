//! What the frame plan saves: the vase (256 segments) at 1024² in Phong under four scenes, each rendered as
//! planned (`raster::render`: only the effects the scene calls for, the widest kernels) and through the general
//! path (`RenderOptions::general`: every light and term, positions interpolated, lit one point at a time by
//! `Lighting::shade`), in the same run.
//!
//! `cargo bench --bench plan`. Scenes: `diffuse` (one directional light, no specular), `rig` (the default
//! three-light specular rig), `point_local` (the rig plus an attenuated point light, seen by a local viewer),
//! `ortho` (the rig through an orthographic camera). Throughput is shaded pixels per second.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use revolve::camera::{Camera, Projection};
use revolve::raster::{self, RenderOptions, Shading};
use revolve::revolve::{RevolveOptions, revolve};
use revolve::scene::Scene;
use revolve::shade::{Light, LightKind, Lighting, Viewer};

fn scenes(camera: &Camera, rig: &Lighting) -> Vec<(&'static str, Camera, Lighting)> {
    let mut diffuse = rig.clone();
    diffuse.lights.truncate(1);
    diffuse.material.specular = Vec3::ZERO;
    let mut local = rig.clone();
    local.viewer = Viewer::Local(camera.eye);
    local.lights.push(Light {
        kind: LightKind::Point {
            position: camera.eye + Vec3::new(0.3, 0.4, 0.0),
            attenuation: [1.0, 0.05, 0.01],
        },
        color: Vec3::splat(0.6),
    });
    let ortho = Camera {
        projection: Projection::Orthographic {
            height: 2.0 * (camera.eye - camera.target).length() * 0.45,
        },
        ..*camera
    };
    vec![
        ("diffuse", *camera, diffuse),
        ("rig", *camera, rig.clone()),
        ("point_local", *camera, local),
        ("ortho", ortho, rig.clone()),
    ]
}

fn bench_plan(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt");
    let mesh = revolve(
        &revolve::profile::load(&path).unwrap(),
        &RevolveOptions::default().with_segments(256).with_uvs(false),
    )
    .unwrap()
    .0;
    let mut scene = Scene::default();
    scene.image.width = 1024;
    scene.image.height = 1024;
    let (camera, rig, base) = scene.resolve_mesh(&mesh);
    for (name, camera, lighting) in scenes(&camera, &rig) {
        let mut group = c.benchmark_group(format!("plan_1024/vase256/{name}"));
        group.sample_size(20);
        for general in [false, true] {
            let opts = RenderOptions {
                shading: Shading::Phong,
                general,
                ..base.clone()
            };
            let (_, stats) = raster::render(&mesh, &camera, &lighting, &opts);
            group.throughput(Throughput::Elements(stats.shaded_pixels));
            let label = if general { "general" } else { "planned" };
            group.bench_function(label, |b| {
                b.iter(|| raster::render(black_box(&mesh), &camera, &lighting, black_box(&opts)))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_plan);
criterion_main!(benches);
