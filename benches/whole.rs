//! Whole runs: what a user waits for between `revolve mesh` starting and the file being in place, for the
//! 100 000-point sphere revolved by 64 segments (≈ 6.5 M vertices with normals and UVs, a 362 MB GLB).
//!
//! `cargo bench --bench whole`. Group `whole_run`, each iteration from the profile to a synced, renamed file:
//! - `generate`: `revolve` alone (the mesh is built and dropped);
//! - `glb`, `gltf`, `obj`: `revolve`, then `export::save` (the call `revolve mesh -o FILE` makes: a temporary file
//!   beside the target, written, synced with `fsync`, renamed over it; `.gltf` writes its `.bin` beside it);
//! - `floor_write`: the floor under the GLB: a fresh allocation of the GLB's byte count filled with a non-zero
//!   byte (its page faults are most of the time), written to a file in the same folder with one `write_all`;
//! - `floor_write_sync`: the same, synced with `fsync` before it is closed, as `export::save` syncs.
//!
//! Group `encode`: the writers alone on the generated mesh, into `io::sink()` (no file, no generation), with the
//! output's bytes as criterion's throughput: `obj_text` is the OBJ formatting speed, `glb_bytes` the GLB's.
//!
//! Files go to `$REVOLVE_BENCH_DIR` when set, else to cargo's `CARGO_TARGET_TMPDIR` (inside the target folder:
//! a real file system, not tmpfs, when the target folder is on one). The runs take seconds each: ten samples of
//! one iteration per function.

use std::fs::{self, File};
use std::hint::black_box;
use std::io::{self, Write};
use std::path::PathBuf;
use std::time::Duration;

use criterion::{Criterion, SamplingMode, Throughput, criterion_group, criterion_main};
use revolve::export;
use revolve::{RevolveOptions, Shape, revolve};

/// A byte counter standing in for a file.
struct Count(u64);

impl Write for Count {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.0 += buf.len() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

fn bench(c: &mut Criterion) {
    let profile = Shape::parse("sphere").unwrap().profile(100_000);
    let opts = RevolveOptions::default().with_segments(64);
    let dir = std::env::var_os("REVOLVE_BENCH_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("whole-run"));
    fs::create_dir_all(&dir).unwrap();

    let (mesh, _) = revolve(&profile, &opts).unwrap();
    let mut glb = Count(0);
    export::gltf::write_glb(&mesh, &mut glb).unwrap();
    let mut obj = Count(0);
    export::obj::write_obj(&mesh, &mut obj).unwrap();
    let glb_bytes = glb.0 as usize;
    eprintln!(
        "sphere 100 000 x 64: {} vertices, {} triangles; GLB {:.1} MB, OBJ {:.1} MB; files in {}",
        mesh.vertex_count(),
        mesh.triangle_count(),
        glb.0 as f64 / 1e6,
        obj.0 as f64 / 1e6,
        dir.display()
    );

    let mut g = c.benchmark_group("encode");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(20));
    g.throughput(Throughput::Bytes(obj.0));
    g.bench_function("obj_text", |b| {
        b.iter(|| export::obj::write_obj(black_box(&mesh), &mut io::sink()).unwrap())
    });
    g.throughput(Throughput::Bytes(glb.0));
    g.bench_function("glb_bytes", |b| {
        b.iter(|| export::gltf::write_glb(black_box(&mesh), &mut io::sink()).unwrap())
    });
    g.finish();
    drop(mesh);

    let mut g = c.benchmark_group("whole_run");
    g.sample_size(10);
    g.sampling_mode(SamplingMode::Flat);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(15));
    g.bench_function("generate", |b| {
        b.iter(|| drop(black_box(revolve(black_box(&profile), &opts).unwrap())))
    });
    for ext in ["glb", "gltf", "obj"] {
        let path = dir.join(format!("sphere.{ext}"));
        if ext == "obj" {
            g.measurement_time(Duration::from_secs(60));
        }
        g.bench_function(ext, |b| {
            b.iter(|| {
                let (mesh, _) = revolve(black_box(&profile), &opts).unwrap();
                export::save(&mesh, &path).unwrap();
            })
        });
    }
    g.measurement_time(Duration::from_secs(15));
    let floor = dir.join("floor.bin");
    for sync in [false, true] {
        let name = if sync {
            "floor_write_sync"
        } else {
            "floor_write"
        };
        g.bench_function(name, |b| {
            b.iter(|| {
                let bytes = vec![1u8; black_box(glb_bytes)];
                let mut f = File::create(&floor).unwrap();
                f.write_all(&bytes).unwrap();
                if sync {
                    f.sync_all().unwrap();
                }
            })
        });
    }
    g.finish();
    for name in [
        "sphere.glb",
        "sphere.gltf",
        "sphere.bin",
        "sphere.obj",
        "floor.bin",
    ] {
        let _ = fs::remove_file(dir.join(name));
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
