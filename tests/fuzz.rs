//! Fuzzing that keeps running: every parser of user input is fed arbitrary bytes (and, for the shape syntax,
//! arbitrary parameters) and must return a value or an error — never panic — and what it accepts must revolve
//! or render without panic too. `FUZZ_CASES=N` sets the cases per target (default 256, a few seconds in debug);
//! `FUZZ_CASES=2500000 cargo test --release --test fuzz` is the ten-million-input run recorded in
//! `benches/README.md`. Every failure found is frozen below as a named test.

use std::path::Path;

use proptest::prelude::*;
use proptest::test_runner::Config;
use revolve::{Profile, RevolveOptions, Scene, Shape, revolve};

fn config() -> Config {
    let cases = std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(256);
    Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    }
}

/// Bytes that are mostly the characters the formats use, so the parsers get past their first line.
fn format_bytes() -> impl Strategy<Value = Vec<u8>> {
    let alphabet = prop::sample::select(
        b"0123456789.,-+eE \t\n#xyzvfnt/[]=\"closed\xef\xbb\xbf\x00\x1b\xff".to_vec(),
    );
    prop::collection::vec(prop_oneof![4 => alphabet, 1 => any::<u8>()], 0..400)
}

/// A shape spec: a name (or junk) and key=value pairs with values from everyday to extreme.
fn shape_spec() -> impl Strategy<Value = String> {
    let name = prop::sample::select(vec![
        "sphere",
        "ellipsoid",
        "torus",
        "cylinder",
        "cone",
        "cube",
        "",
    ]);
    let key = prop::sample::select(vec!["r", "R", "a", "b", "h", "x", ""]);
    let value = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v}")),
        (-300i32..300).prop_map(|e| format!("1e{e}")),
        prop::sample::select(vec!["NaN", "inf", "-0", "0", "abc", ""]).prop_map(String::from),
    ];
    (name, prop::collection::vec((key, value), 0..4)).prop_map(|(n, kv)| {
        let params: Vec<String> = kv.iter().map(|(k, v)| format!("{k}={v}")).collect();
        if params.is_empty() {
            n.to_string()
        } else {
            format!("{n}:{}", params.join(","))
        }
    })
}

/// Whatever a parser accepted is revolved (coarsely) without panic.
fn revolve_it(p: &Profile) {
    let _ = revolve(p, &RevolveOptions::default().with_segments(5));
    let _ = revolve(
        p,
        &RevolveOptions::default()
            .with_segments(4)
            .with_sweep(90.0)
            .with_caps(true),
    );
}

proptest! {
    #![proptest_config(config())]

    /// The profile parser on arbitrary bytes (read as the CLI reads a file: UTF-8, or refused).
    #[test]
    fn fuzz_profile_text(bytes in format_bytes()) {
        if let Ok(text) = std::str::from_utf8(&bytes) {
            match Profile::parse(text) {
                Ok(p) => revolve_it(&p),
                Err(e) => prop_assert!(e.to_string().starts_with("<input>")),
            }
        }
    }

    /// Shape parameters: parse, sample, revolve.
    #[test]
    fn fuzz_shape_parameters(spec in shape_spec(), points in 3usize..40) {
        if let Ok(shape) = Shape::parse(&spec) {
            let p = shape.profile(points);
            revolve_it(&p);
        }
    }

    /// The scene parser on arbitrary text; an accepted scene frames a mesh without panic.
    #[test]
    fn fuzz_scene_text(bytes in format_bytes()) {
        let text = String::from_utf8_lossy(&bytes);
        if let Ok(scene) = Scene::parse(&text) {
            let mesh = revolve(&Shape::parse("sphere").unwrap().profile(9), &RevolveOptions::default().with_segments(8)).unwrap().0;
            let _ = scene.resolve_mesh(&mesh);
        }
    }

    /// OBJ import on arbitrary bytes: the line check, then tobj, then the mesh checks.
    #[test]
    fn fuzz_obj_import(bytes in format_bytes()) {
        let path = Path::new("fuzz.obj");
        if let Ok(text) = revolve::import::check_obj(&bytes, path) {
            let _ = revolve::import::read_obj_from(&mut text.as_bytes(), path);
        }
    }
}

/// Scene text in the TOML shapes the parser must take apart: keys it knows, values of every type.
fn scene_text() -> impl Strategy<Value = String> {
    let key = prop::sample::select(vec![
        "viewer",
        "ambient",
        "[image]\nwidth",
        "[image]\nbackground",
        "[camera]\neye",
        "[camera]\nnear",
        "[camera]\nfar",
        "[camera]\nfov",
        "[material]\nshininess",
        "[material]\ndiffuse",
        "[[light]]\ntype",
        "[[light]]\ndirection",
        "[[light]]\nposition",
        "[[light]]\nattenuation",
    ]);
    let value = prop_oneof![
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-40i32..40).prop_map(|e| format!("1e{e}")),
        prop::collection::vec(any::<f32>(), 0..5).prop_map(|v| format!("{v:?}")),
        prop::sample::select(vec![
            "\"local\"",
            "\"point\"",
            "\"directional\"",
            "true",
            "[]",
            "\"x\""
        ])
        .prop_map(String::from),
    ];
    prop::collection::vec((key, value), 0..6).prop_map(|kv| {
        kv.iter()
            .map(|(k, v)| format!("{k} = {v}\n"))
            .collect::<String>()
    })
}

proptest! {
    #![proptest_config(config())]

    /// Structured scenes: accepted ones render a tiny image without panic or NaN.
    #[test]
    fn fuzz_scene_values(text in scene_text()) {
        if let Ok(mut scene) = Scene::parse(&text) {
            scene.image.width = 16;
            scene.image.height = 16;
            let mesh = revolve(&Shape::parse("sphere").unwrap().profile(9), &RevolveOptions::default().with_segments(8)).unwrap().0;
            let (camera, lighting, opts) = scene.resolve_mesh(&mesh);
            let (image, _) = revolve::render(&mesh, &camera, &lighting, &opts);
            prop_assert!(image.pixels.iter().flatten().all(|c| c.is_finite()));
        }
    }
}
