//! Render benchmark: revolved meshes of 256 segments at 1024×1024 in each shading mode.
//!
//! `cargo bench --bench render`. Criterion reports the time per frame and, as its throughput, shaded pixels per
//! second (`RenderStats::shaded_pixels` / time, printed as `Melem/s`): a shaded pixel is a covered pixel of the
//! final image, each lit exactly once (the background is not counted). Each mesh is rendered exactly as
//! `revolve render PROFILE --width 1024 --height 1024 --segments 256` renders it: the default scene's framing
//! (the mesh's enclosing sphere) and light rig (key, fill and rim, all directional; distant viewer). Two
//! meshes: the revolved unit sphere (256 segments × 128 profile steps) and the gallery vase
//! (`profiles/vase.txt`). The three modes go through `render`, which lights with `PreparedLighting`
//! (the scene's per-frame constants computed once; Phong rows lit four pixels at a time in SIMD lanes).
//! `phong_distant` renders Phong through `render_with` and a scalar shader specialised to the scene
//! (directional lights, distant viewer), lit pixel by pixel: the cost of the plain per-pixel path with cheap
//! lighting. `phong_into` is Phong through `render_into` with the image reused from frame to frame (no
//! allocation or zeroing of the 12 MB frame per call): the steady-state frame time of an animation.
//! `render_1024/floor/background_only_into` renders the vase's frame with its triangles removed: what a frame
//! costs before any triangle (its throughput counts all 1024² image pixels).

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::Vec3;
use revolve::raster;
use revolve::{
    HALF_VECTOR_EPSILON, LightKind, Lighting, Mesh, PreparedLighting, RenderOptions,
    RevolveOptions, Scene, Shading, Shape, SurfaceShader, Viewer, render, render_with, revolve,
    specular_power,
};

/// Blinn-Phong for directional lights and a distant viewer, with every per-light constant (half vector,
/// light colour times reflectances) computed once per frame: the same result as [`Lighting::shade`] up to
/// rounding.
struct DistantBlinnPhong {
    base: Vec3,
    /// Per light: direction `L`, unit half vector `H` (zero when `L + V` vanishes), `I·k_d`, `I·k_s`.
    lights: Vec<[Vec3; 4]>,
    shininess: f32,
}

impl DistantBlinnPhong {
    /// `None` unless every light is directional and the viewer is distant.
    fn new(l: &Lighting) -> Option<DistantBlinnPhong> {
        let Viewer::Distant(v) = l.viewer else {
            return None;
        };
        let m = &l.material;
        let lights = l
            .lights
            .iter()
            .map(|light| match light.kind {
                LightKind::Directional { direction } => {
                    let h = direction + v;
                    let h = if h.length() > HALF_VECTOR_EPSILON {
                        h.normalize()
                    } else {
                        Vec3::ZERO
                    };
                    Some([
                        direction,
                        h,
                        light.color * m.diffuse,
                        light.color * m.specular,
                    ])
                }
                LightKind::Point { .. } => None,
            })
            .collect::<Option<Vec<_>>>()?;
        Some(DistantBlinnPhong {
            base: m.emission + m.ambient * l.ambient,
            lights,
            shininess: m.shininess,
        })
    }
}

impl SurfaceShader for DistantBlinnPhong {
    #[inline]
    fn shade(&self, _p: Vec3, n: Vec3) -> Vec3 {
        let mut c = self.base;
        for [l, h, kd, ks] in &self.lights {
            let nl = n.dot(*l);
            if nl > 0.0 {
                c += *kd * nl + *ks * specular_power(n.dot(*h), self.shininess);
            }
        }
        c
    }

    fn needs_position(&self) -> bool {
        false
    }
}

fn sphere() -> Mesh {
    let profile = Shape::parse("sphere").unwrap().profile(129);
    revolve(
        &profile,
        &RevolveOptions::default().with_segments(256).with_uvs(false),
    )
    .unwrap()
    .0
}

fn vase() -> Mesh {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt");
    let profile = revolve::Profile::load(&path).unwrap();
    revolve(
        &profile,
        &RevolveOptions::default().with_segments(256).with_uvs(false),
    )
    .unwrap()
    .0
}

fn bench_render(c: &mut Criterion) {
    let mut scene = Scene::default();
    scene.image.width = 1024;
    scene.image.height = 1024;
    for (name, mesh) in [("sphere256", sphere()), ("vase256", vase())] {
        let (camera, lighting, base) = scene.resolve_mesh(&mesh);
        let distant = DistantBlinnPhong::new(&lighting).unwrap();
        let mut group = c.benchmark_group(format!("render_1024/{name}"));
        group.sample_size(30);
        for mode in Shading::ALL {
            let opts = RenderOptions {
                shading: mode,
                ..base.clone()
            };
            let (_, stats) = render(&mesh, &camera, &lighting, &opts);
            eprintln!("{name} {mode}: {stats:?}");
            group.throughput(Throughput::Elements(stats.shaded_pixels));
            group.bench_function(mode.name(), |b| {
                b.iter(|| render(black_box(&mesh), &camera, &lighting, black_box(&opts)))
            });
        }
        let opts = RenderOptions {
            shading: Shading::Phong,
            ..base.clone()
        };
        let (_, stats) = render_with(&mesh, &camera, &distant, &opts);
        group.throughput(Throughput::Elements(stats.shaded_pixels));
        group.bench_function("phong_distant", |b| {
            b.iter(|| render_with(black_box(&mesh), &camera, &distant, black_box(&opts)))
        });
        // Steady-state frames: Phong through `render_into`, the image reused from frame to frame.
        let prepared = PreparedLighting::new(&lighting);
        let (mut image, _) = render(&mesh, &camera, &lighting, &opts);
        group.bench_function("phong_into", |b| {
            b.iter(|| raster::render_into(&mut image, black_box(&mesh), &camera, &prepared, &opts))
        });
        group.finish();
    }
    // The floor under every figure above: the vase's frame with no triangle, through `render_into` (vertex
    // stage, bands, and the background written into all 1024² pixels). Its throughput counts the image's
    // pixels, not shaded ones (there are none).
    let mut empty = vase();
    let (camera, lighting, base) = scene.resolve_mesh(&empty);
    empty.indices.clear();
    let prepared = PreparedLighting::new(&lighting);
    let (mut image, _) = render(&empty, &camera, &lighting, &base);
    let mut group = c.benchmark_group("render_1024/floor");
    group.sample_size(30);
    group.throughput(Throughput::Elements(1024 * 1024));
    group.bench_function("background_only_into", |b| {
        b.iter(|| raster::render_into(&mut image, black_box(&empty), &camera, &prepared, &base))
    });
    group.finish();
}

/// Render + encode: the vase's Phong frame at 1024² (as `render_1024/vase256/phong`), then its 8-bit sRGB bytes
/// (`Image::to_rgb8`), what `revolve render` hands to the PNG deflater; and the encode alone on that frame.
fn bench_render_encode(c: &mut Criterion) {
    let mut scene = Scene::default();
    scene.image.width = 1024;
    scene.image.height = 1024;
    let mesh = vase();
    let (camera, lighting, base) = scene.resolve_mesh(&mesh);
    let opts = RenderOptions {
        shading: Shading::Phong,
        ..base
    };
    let mut group = c.benchmark_group("render_encode_1024/vase256");
    group.sample_size(30);
    group.throughput(Throughput::Elements(1024 * 1024));
    group.bench_function("phong_to_rgb8", |b| {
        b.iter(|| {
            let (image, _) = render(black_box(&mesh), &camera, &lighting, black_box(&opts));
            image.to_rgb8(false)
        })
    });
    let (image, _) = render(&mesh, &camera, &lighting, &opts);
    group.bench_function("to_rgb8", |b| b.iter(|| black_box(&image).to_rgb8(false)));
    group.finish();
}

criterion_group!(benches, bench_render, bench_render_encode);
criterion_main!(benches);
