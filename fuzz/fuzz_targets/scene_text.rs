//! The scene (TOML) parser on arbitrary text (lossy UTF-8). An accepted scene frames a small sphere mesh
//! without panic (as `fuzz_scene_text` in `tests/fuzz.rs`).

#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use revolve::{Mesh, RevolveOptions, Scene, Shape, revolve};

/// The sphere every accepted scene is resolved against: 9 profile points, 8 segments, built once.
fn sphere() -> &'static Mesh {
    static MESH: OnceLock<Mesh> = OnceLock::new();
    MESH.get_or_init(|| {
        let profile = Shape::parse("sphere").expect("sphere parses").profile(9);
        revolve(&profile, &RevolveOptions::default().with_segments(8))
            .expect("the sphere revolves")
            .0
    })
}

fuzz_target!(|bytes: &[u8]| {
    let text = String::from_utf8_lossy(bytes);
    if let Ok(scene) = Scene::parse(&text) {
        let _ = scene.resolve_mesh(sphere());
    }
});
