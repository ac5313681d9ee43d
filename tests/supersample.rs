//! Supersampling: one sample is the plain render bit for bit, edges take coverage-weighted values mixed in
//! linear light, and flat regions keep their colour.

mod common;
use common::image_bits;

use glam::Vec3;
use revolve::raster::{self, NO_TRIANGLE};
use revolve::supersample::{SupersampleError, render_supersampled};
use revolve::{
    Camera, Lighting, Mesh, RenderOptions, RevolveOptions, Scene, Shading, Shape, render, revolve,
};

const W: u32 = 96;
const H: u32 = 72;

/// `@sphere` (32 segments) framed by the default scene in a `W × H` image (not square, so the aspect is tested).
fn sphere() -> (Mesh, Camera, Lighting, RenderOptions) {
    let p = Shape::parse("sphere").unwrap().profile(17);
    let (mesh, _) = revolve(&p, &RevolveOptions::default().with_segments(32)).unwrap();
    let mut scene = Scene::default();
    (scene.image.width, scene.image.height) = (W, H);
    let (camera, lighting, opts) = scene.resolve_mesh(&mesh);
    (mesh, camera, lighting, opts)
}

/// One sample per pixel is `render` itself: the same bits and the same stats, in every mode.
#[test]
fn one_sample_is_exactly_the_plain_render() {
    let (mesh, camera, lighting, mut opts) = sphere();
    for mode in Shading::ALL {
        opts.shading = mode;
        let (plain, plain_stats) = render(&mesh, &camera, &lighting, &opts);
        let (img, stats) = render_supersampled(&mesh, &camera, &lighting, &opts, 1).unwrap();
        assert_eq!((img.width, img.height), (W, H));
        assert_eq!(image_bits(&img), image_bits(&plain), "{mode}");
        assert_eq!(stats, plain_stats, "{mode}");
    }
}

/// Unlit (no lights, ambient only), the sphere is one flat colour on the background, so a one-sample render
/// holds only those two colours. With `k²` samples every pixel is `background + f · (object − background)` with
/// `f` a multiple of `1/k²` (the share of its samples on the object: an average in linear light), the silhouette
/// pixels take the values strictly between, and the covered area is kept.
#[test]
fn silhouette_pixels_take_coverage_weighted_values() {
    let (mesh, camera, mut lighting, mut opts) = sphere();
    lighting.lights.clear();
    (lighting.ambient, lighting.material.ambient) = (Vec3::ONE, Vec3::new(0.8, 0.5, 0.2));
    opts.background = Vec3::new(0.05, 0.1, 0.3);
    opts.shading = Shading::Faceted;
    let (obj, bg) = ([0.8f32, 0.5, 0.2], opts.background.to_array());
    let share = |p: [f32; 3]| -> f64 {
        // The fraction f along background → object, from the channel that changes most (red).
        f64::from((p[0] - bg[0]) / (obj[0] - bg[0]))
    };
    let (one, _) = render_supersampled(&mesh, &camera, &lighting, &opts, 1).unwrap();
    assert!(one.pixels.iter().all(|&p| p == obj || p == bg));
    let area_one = one.pixels.iter().filter(|&&p| p == obj).count() as f64;
    assert!(area_one > 1000.0, "the sphere covers {area_one} pixels");
    for samples in [4u32, 9, 16] {
        let n = f64::from(samples);
        let (img, stats) = render_supersampled(&mesh, &camera, &lighting, &opts, samples).unwrap();
        assert_eq!((img.width, img.height), (W, H));
        assert!(
            stats.shaded_pixels as f64 > area_one * n * 0.9,
            "stats count samples"
        );
        let mut between = 0;
        let mut area = 0.0;
        for &p in &img.pixels {
            let f = share(p);
            let steps = f * n;
            assert!(
                (steps - steps.round()).abs() < 1e-3 && (-1e-6..=1.0 + 1e-6).contains(&f),
                "{samples} samples: {p:?} is {steps} of {n} samples"
            );
            for c in 0..3 {
                let want = bg[c] + f as f32 * (obj[c] - bg[c]);
                assert!((p[c] - want).abs() < 1e-5, "{p:?}: channel {c} off the mix");
            }
            if steps.round() > 0.0 && steps.round() < n {
                between += 1;
            }
            area += f;
        }
        println!(
            "{samples} samples: {between} pixels between background and object; area {area:.1} against \
             {area_one} at one sample"
        );
        // The outline of the sphere (about 65 pixels across) is about 200 pixels long: most of it is partly covered.
        assert!(
            between > 100,
            "{samples} samples: only {between} mixed pixels"
        );
        assert!(
            (area - area_one).abs() < 0.02 * area_one,
            "area {area} against {area_one}"
        );
    }
}

/// In faceted shading a triangle has one colour, so a pixel whose samples all land on the triangle the one-sample
/// render shows there keeps that colour at 4 and 9 samples (to float rounding: 1e-5 relative), and so does the
/// background away from the object.
#[test]
fn flat_regions_keep_their_colour() {
    let (mesh, camera, lighting, mut opts) = sphere();
    opts.shading = Shading::Faceted;
    let (one, _) = render_supersampled(&mesh, &camera, &lighting, &opts, 1).unwrap();
    let ids = raster::visibility(&mesh, &camera, W, H);
    for (samples, k) in [(4u32, 2u32), (9, 3)] {
        let (img, _) = render_supersampled(&mesh, &camera, &lighting, &opts, samples).unwrap();
        let fine = raster::visibility(&mesh, &camera, W * k, H * k);
        let (mut same, mut object) = (0, 0);
        for y in 0..H {
            for x in 0..W {
                let id = ids[(y * W + x) as usize];
                let uniform = (0..k).all(|j| {
                    (0..k).all(|i| fine[((y * k + j) * W * k + x * k + i) as usize] == id)
                });
                if !uniform {
                    continue;
                }
                same += 1;
                object += usize::from(id != NO_TRIANGLE);
                let (a, b) = (img.get(x, y), one.get(x, y));
                for c in 0..3 {
                    assert!(
                        (a[c] - b[c]).abs() <= 1e-5 * b[c].abs().max(1e-3),
                        "{samples} samples, ({x}, {y}), triangle {id}: {a:?} against {b:?}"
                    );
                }
            }
        }
        assert!(
            same > (W * H / 2) as usize && object > 500,
            "{same} pixels compared, {object} on the object"
        );
    }
}

/// Other sample counts are refused with the allowed ones named, and so is a frame whose enlarged side would
/// pass `MAX_DIMENSION` (which `render` would clamp, giving a wrongly scaled image).
#[test]
fn bad_sample_counts_and_oversized_frames_are_refused() {
    let (mesh, camera, lighting, opts) = sphere();
    let err = render_supersampled(&mesh, &camera, &lighting, &opts, 5).unwrap_err();
    assert_eq!(err, SupersampleError::Samples(5));
    assert_eq!(
        err.to_string(),
        "5 samples per pixel is not supported: expected 1, 4, 9 or 16"
    );
    let tall = RenderOptions {
        height: raster::MAX_DIMENSION / 3 + 1,
        ..opts.clone()
    };
    let err = render_supersampled(&mesh, &camera, &lighting, &tall, 9).unwrap_err();
    let h = raster::MAX_DIMENSION / 3 + 1;
    assert!(
        matches!(err, SupersampleError::TooLarge { height, samples: 9, render_height, .. }
            if height == h && render_height == 3 * u64::from(h)),
        "{err:?}"
    );
    let err = err.to_string();
    assert!(
        err.contains(&format!(
            "a {W}x{h} image at 9 samples per pixel renders at"
        )) && err.contains("65536"),
        "{err}"
    );
    // At the limit itself it is fine (1-pixel-wide, so the test stays small).
    let edge = RenderOptions {
        width: 1,
        height: raster::MAX_DIMENSION / 4,
        ..opts
    };
    let (img, _) = render_supersampled(&mesh, &camera, &lighting, &edge, 16).unwrap();
    assert_eq!((img.width, img.height), (1, raster::MAX_DIMENSION / 4));
}
