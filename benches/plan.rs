//! What the frame plan saves: the vase (256 segments) at 1024² in Phong under four scenes, each rendered as
//! planned (`render`: only the effects the scene calls for, the widest kernels) and through the general
//! path (`RenderOptions::general`: every light and term, positions interpolated, lit one point at a time by
//! `Lighting::shade`), in the same run.
//!
//! `cargo bench --bench plan`. Scenes: `diffuse` (the default rig's key light alone, no specular), `rig` (the
//! default three-light specular rig), `point_local` (`examples/scenes/point_local.toml`: an attenuated point
//! light and a faint directional one, seen by a local viewer), `ortho` (`examples/scenes/ortho.toml`: two
//! directional lights through an orthographic camera). Throughput is shaded pixels per second.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use revolve::{Camera, Lighting, RenderOptions, RevolveOptions, Scene, Shading, render, revolve};

/// The four scenes, each with its camera and lighting framed on `mesh` at 1024².
fn scenes(mesh: &revolve::Mesh) -> Vec<(&'static str, Camera, Lighting)> {
    let load = |name: &str| {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("examples/scenes")
            .join(name);
        let mut scene = Scene::load(&path).unwrap();
        (scene.image.width, scene.image.height) = (1024, 1024);
        let (camera, lighting, _) = scene.resolve_mesh(mesh);
        (camera, lighting)
    };
    let mut scene = Scene::default();
    (scene.image.width, scene.image.height) = (1024, 1024);
    let (camera, rig, _) = scene.resolve_mesh(mesh);
    let mut diffuse = rig.clone();
    diffuse.lights.truncate(1);
    diffuse.material.specular = Vec3::ZERO;
    let (pc, pl) = load("point_local.toml");
    let (oc, ol) = load("ortho.toml");
    vec![
        ("diffuse", camera, diffuse),
        ("rig", camera, rig),
        ("point_local", pc, pl),
        ("ortho", oc, ol),
    ]
}

fn bench_plan(c: &mut Criterion) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt");
    let mesh = revolve(
        &revolve::Profile::load(&path).unwrap(),
        &RevolveOptions::default().with_segments(256).with_uvs(false),
    )
    .unwrap()
    .0;
    let base = RenderOptions {
        width: 1024,
        height: 1024,
        ..RenderOptions::default()
    };
    for (name, camera, lighting) in scenes(&mesh) {
        let mut group = c.benchmark_group(format!("plan_1024/vase256/{name}"));
        group.sample_size(20);
        for general in [false, true] {
            let opts = RenderOptions {
                shading: Shading::Phong,
                general,
                ..base.clone()
            };
            let (_, stats) = render(&mesh, &camera, &lighting, &opts);
            group.throughput(Throughput::Elements(stats.shaded_pixels));
            let label = if general { "general" } else { "planned" };
            group.bench_function(label, |b| {
                b.iter(|| render(black_box(&mesh), &camera, &lighting, black_box(&opts)))
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench_plan);
criterion_main!(benches);
