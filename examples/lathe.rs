//! Builds a profile in code, revolves it, and writes it as GLB and OBJ — the library without the CLI.
//!
//! Run: `cargo run --release --example lathe -- OUT_DIR` (default: the current folder).

use std::path::PathBuf;

use glam::DVec2;
use revolve::export;
use revolve::{Estimator, Profile, RevolveOptions, Shape, revolve};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));

    // A vase as a function r(y), closed at the bottom on the axis (an open top, so it is a surface).
    let n = 120;
    let mut pts = vec![DVec2::new(0.0, 0.0)];
    for k in 0..n {
        let y = k as f64 / (n - 1) as f64 * 0.3;
        let r = 0.06 + 0.04 * (y / 0.3 * std::f64::consts::PI * 1.5).sin() + 0.02 * (y / 0.3);
        pts.push(DVec2::new(r, y));
    }
    let vase = Profile::new(pts, false)?;
    let opts = RevolveOptions::default()
        .with_segments(96)
        .with_estimator(Estimator::Weighted);
    let (mesh, report) = revolve(&vase, &opts)?;
    println!("vase: {report}");
    export::save(&mesh, &dir.join("lathe_vase.glb"))?;
    export::save(&mesh, &dir.join("lathe_vase.obj"))?;

    // An analytic torus with exact normals, a quarter cut away (the cut faces are triangulated).
    let torus = Shape::Torus {
        major: 1.0,
        minor: 0.35,
    }
    .profile(48);
    let opts = RevolveOptions::default()
        .with_estimator(Estimator::Analytic)
        .with_sweep(270.0);
    let (mesh, report) = revolve(&torus, &opts)?;
    println!("torus: {report}");
    export::save(&mesh, &dir.join("lathe_torus.glb"))?;
    Ok(())
}
