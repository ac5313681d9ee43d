//! The default light rig puts a visible highlight on every gallery object.
//!
//! Each profile in `profiles/` is revolved with the default options, framed by the default scene
//! (`Scene::default().resolve_mesh`, as `revolve render` frames it) at [`SIZE`]², and rendered with Phong shading
//! twice: as is, and with the material's specular colour set to zero. The *highlight* of a pixel is what the
//! specular term adds to what the PNG can show: the largest channel of `min(lit, 1) − min(matte, 1)`, in linear
//! light (the framebuffer clamps at 1 when it encodes, so specular light poured onto a saturated channel is not
//! visible). An object has a **visible highlight** when at least [`MIN_PIXELS`] pixels have a highlight of at
//! least [`HIGHLIGHT_MIN`].
//!
//! Why 0.25: the default material has `k_s` = 0.5, so a light of intensity 1 adds at most 0.5; the key light
//! (0.9) peaks at 0.45, and 0.25 asks for `(N·H)^60 ≥ 0.55` from it, some visible normal within 8° of its half
//! vector. That is the brightest thing on the object: +0.25 linear on a mid-tone diffuse is some 50 8-bit
//! sRGB steps. The fill (at most 0.15) cannot pass alone. Why 10 pixels: a single bright pixel is a glint on a
//! rim of sub-pixel radius, not a highlight one sees; 10 pixels at 200² is a spot about 3.5 pixels across (14 at
//! the CLI's 800²). Before the rig was changed the cylinder (peak 0.020) and the lampshade (0.123) had none, and
//! the wine glass's only highlight was 5 pixels of glint on its rim.

mod common;
use common::gallery_profiles;

use std::path::Path;

use glam::Vec3;
use revolve::{RevolveOptions, Scene, Shading, render, revolve};

/// Image side, pixels.
const SIZE: u32 = 200;
/// Smallest highlight (linear, 0 ..= 1) that counts as visible; see the module docs.
const HIGHLIGHT_MIN: f32 = 0.25;
/// Fewest pixels at [`HIGHLIGHT_MIN`] or more that make a visible highlight; see the module docs.
const MIN_PIXELS: usize = 10;

/// The peak highlight of the profile at `path` under `scene`'s default framing and lights, and the number of
/// pixels whose highlight is at least [`HIGHLIGHT_MIN`].
fn peak_highlight(path: &Path, scene: &Scene) -> (f32, usize) {
    let profile = revolve::Profile::load(path).unwrap();
    let (mesh, _) = revolve(&profile, &RevolveOptions::default()).unwrap();
    let (camera, lighting, opts) = scene.resolve_mesh(&mesh);
    assert_eq!(
        (opts.width, opts.height, opts.shading),
        (SIZE, SIZE, Shading::Phong)
    );
    let (lit, _) = render(&mesh, &camera, &lighting, &opts);
    let mut matte = lighting.clone();
    matte.material.specular = Vec3::ZERO;
    let (flat, _) = render(&mesh, &camera, &matte, &opts);
    let mut peak = 0f32;
    let mut count = 0;
    for (a, b) in lit.pixels.iter().zip(&flat.pixels) {
        let h = (Vec3::from(*a).min(Vec3::ONE) - Vec3::from(*b).min(Vec3::ONE)).max_element();
        peak = peak.max(h);
        count += usize::from(h >= HIGHLIGHT_MIN);
    }
    (peak, count)
}

#[test]
fn every_gallery_object_has_a_visible_highlight() {
    let mut scene = Scene::default();
    scene.image.width = SIZE;
    scene.image.height = SIZE;
    let mut failed = Vec::new();
    let paths = gallery_profiles();
    assert!(
        paths.len() >= 18,
        "the gallery has {} profiles",
        paths.len()
    );
    for path in &paths {
        let name = path.file_stem().unwrap().to_string_lossy().into_owned();
        let (peak, count) = peak_highlight(path, &scene);
        println!("{name:12} peak highlight {peak:.3} ({count} px >= {HIGHLIGHT_MIN})");
        if count < MIN_PIXELS {
            failed.push(format!("{name} (peak {peak:.3}, {count} px)"));
        }
    }
    assert!(
        failed.is_empty(),
        "no visible highlight (fewer than {MIN_PIXELS} pixels at {HIGHLIGHT_MIN} or more) on: {}",
        failed.join(", ")
    );
}
