//! Mesh generation speed: revolving a 100 000-point profile by 64 segments (≈ 6.5 M vertices with normals
//! and UVs) against the floor set by memory: filling a fresh allocation of the same number of output bytes
//! with a non-zero value. Also the cost of each tangent estimator on the same profile.

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use glam::DVec2;
use revolve::{Estimator, Profile, RevolveOptions, revolve};

/// A vase-like solid with `n` points: wavy side from the base to the rim, both ends on the axis.
fn big_profile(n: usize) -> Profile {
    let mut pts = Vec::with_capacity(n);
    pts.push(DVec2::new(0.0, 0.0));
    for k in 1..n - 1 {
        let t = k as f64 / (n - 1) as f64;
        let y = t;
        let x = 0.3 + 0.1 * (6.0 * t).sin() + 0.05 * (40.0 * t).sin();
        pts.push(DVec2::new(x, y));
    }
    pts.push(DVec2::new(0.0, 1.0));
    Profile::new(pts, false).unwrap()
}

fn output_bytes(m: &revolve::Mesh) -> usize {
    m.positions.len() * 12 + m.normals.len() * 12 + m.uvs.len() * 8 + m.indices.len() * 4
}

fn bench(c: &mut Criterion) {
    let prof = big_profile(100_000);
    let opts = RevolveOptions::default().with_segments(64);
    let (mesh, _) = revolve(&prof, &opts).unwrap();
    let bytes = output_bytes(&mesh);
    eprintln!(
        "100k x 64: {} vertices, {} triangles, {:.1} MB of output",
        mesh.vertex_count(),
        mesh.triangle_count(),
        bytes as f64 / 1e6
    );
    drop(mesh);

    let mut g = c.benchmark_group("generation");
    g.sample_size(10);
    g.bench_function("revolve_100k_points_64_segments", |b| {
        b.iter(|| black_box(revolve(black_box(&prof), &opts).unwrap()))
    });
    g.bench_function("fill_same_bytes", |b| {
        b.iter(|| black_box(vec![1u8; black_box(bytes)]))
    });
    g.finish();

    let mut g = c.benchmark_group("estimator");
    g.sample_size(10);
    for est in [Estimator::Forward, Estimator::Central, Estimator::Weighted] {
        let o = opts.with_estimator(est).with_segments(8);
        g.bench_function(est.name(), |b| {
            b.iter(|| black_box(revolve(black_box(&prof), &o).unwrap()))
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
