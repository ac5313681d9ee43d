//! Renders the render benchmark's frame over and over and prints the frame times: a harness to run under a
//! profiler (`perf record`), where criterion's statistics get in the way.
//!
//! Run: `cargo run --release --example frames -- [vase|sphere|empty] [faceted|gouraud|phong] [FRAMES] [fresh]`
//! (defaults: vase, phong, 200; `fresh` renders each frame into a new image with `render`, as the
//! benchmark's per-mode figures do). `empty` is the vase's frame with every triangle removed: the cost of a frame
//! that draws nothing (vertex stage, bands, and writing the background into all 1024² pixels), the floor under
//! every other figure. The frame is the bench's: 1024×1024, 256 segments, the default scene's framing and light
//! rig, rendered with `raster::render_into` into one reused image. `RAYON_NUM_THREADS=1` gives a single-core
//! profile.

use revolve::raster;
use revolve::{
    PreparedLighting, Profile, RenderOptions, RevolveOptions, Scene, Shading, Shape, render,
    revolve,
};
use std::path::Path;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let which = args.first().map(String::as_str).unwrap_or("vase");
    let profile: Profile = match which {
        "sphere" => Shape::parse("sphere")?.profile(129),
        "vase" | "empty" => revolve::Profile::load(
            &Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt"),
        )?,
        other => {
            return Err(format!("unknown mesh {other:?}: expected vase, sphere or empty").into());
        }
    };
    let shading: Shading = args.get(1).map_or(Ok(Shading::Phong), |s| s.parse())?;
    let frames: usize = args.get(2).map_or(Ok(200), |s| {
        s.parse()
            .map_err(|e| format!("frame count {s:?} is not a whole number: {e}"))
    })?;
    let frames = frames.max(1);
    let fresh = match args.get(3).map(String::as_str) {
        None => false,
        Some("fresh") => true,
        Some(other) => return Err(format!("unknown option {other:?}: expected fresh").into()),
    };

    let opts = RevolveOptions::default().with_segments(256).with_uvs(false);
    let (mut mesh, _) = revolve(&profile, &opts)?;
    let mut scene = Scene::default();
    scene.image.width = 1024;
    scene.image.height = 1024;
    let (camera, lighting, base) = scene.resolve_mesh(&mesh);
    if which == "empty" {
        mesh.indices.clear(); // after framing, so the camera is the vase's
    }
    let opts = RenderOptions { shading, ..base };
    let prepared = PreparedLighting::new(&lighting);

    let (mut image, stats) = render(&mesh, &camera, &lighting, &opts);
    let mut ms: Vec<f64> = (0..frames)
        .map(|_| {
            let t = Instant::now();
            if fresh {
                // The old image freed first, as criterion drops each frame's before the next.
                image.pixels = Vec::new();
                image = render(&mesh, &camera, &lighting, &opts).0;
            } else {
                raster::render_into(&mut image, &mesh, &camera, &prepared, &opts);
            }
            t.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    ms.sort_by(f64::total_cmp);
    let median = ms[ms.len() / 2];
    println!(
        "{shading}: {} triangles, {} drawn, {} shaded px; {frames} frames: min {:.2} ms, median {median:.2} ms \
         ({:.1} M shaded px/s at the median)",
        stats.triangles,
        stats.triangles_drawn,
        stats.shaded_pixels,
        ms[0],
        stats.shaded_pixels as f64 / median / 1e3,
    );
    Ok(())
}
