//! The accuracy study's promises: the rasterizer at 1024 segments agrees with the exact reference, the metrics
//! measure what they say (checked on images and meshes whose answer is known), and `revolve accuracy` writes its
//! files, refuses what it must and keeps what it must not touch.

use std::fs;
use std::path::PathBuf;
use std::process::Command;

use glam::{DVec3, Vec3};
use revolve::accuracy::{self, CSV_COLUMNS, StudyOptions, StudyScene};
use revolve::exact::ExactSurface;
use revolve::metrics::{self, interior_mask};
use revolve::reference::{ReferenceImage, render_reference};
use revolve::{
    Estimator, Image, RenderOptions, RevolveOptions, Scene, Shading, Shape, render, revolve,
};

/// A fresh temporary folder for one test.
fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("revolve-accuracy-{}-{name}", std::process::id()));
    let _ = fs::remove_dir_all(&dir);
    fs::create_dir_all(&dir).unwrap();
    dir
}

/// The agreement test: Phong at 1024 segments (points following the segments, analytic normals) matches
/// the reference within one 8-bit step on at least 99.9% of the interior pixels, for every built-in shape, under
/// the default rig and under the point light with a local viewer (where positions are interpolated too).
#[test]
fn phong_at_1024_segments_agrees_with_the_exact_reference() {
    let size = 192;
    let opts = StudyOptions {
        size,
        ..StudyOptions::default()
    };
    for name in accuracy::SHAPE_NAMES {
        let shape = Shape::parse(name).unwrap();
        let surface = ExactSurface::new(shape);
        let (center, radius) = surface.bounding_sphere();
        let camera = Scene::default().camera_for_sphere(center.as_vec3(), radius as f32, 1.0);
        let profile = shape.profile(opts.points_for(&shape, 1024));
        let ropt = RevolveOptions::default()
            .with_segments(1024)
            .with_estimator(Estimator::Analytic);
        let (mesh, _) = revolve(&profile, &ropt).unwrap();
        let covered = metrics::mesh_coverage(&mesh, &camera, size, size);
        for scene in [StudyScene::Rig, StudyScene::Point] {
            let lighting = scene.lighting(&camera, center.as_vec3(), radius as f32);
            let ro = RenderOptions {
                width: size,
                height: size,
                background: RenderOptions::DEFAULT_BACKGROUND,
                shading: Shading::Phong,
                ..RenderOptions::default()
            };
            let reference = render_reference(&surface, &camera, &lighting, &ro);
            let (image, _) = render(&mesh, &camera, &lighting, &ro);
            let interior = interior_mask(&reference, &covered, &camera, 2);
            let e = metrics::image_error(&reference, &image, &covered, &interior);
            // Most of the object is interior: the test compares the picture, not a rim.
            let covered_px = reference.covered.iter().filter(|&&c| c).count();
            assert!(
                e.pixels as f64 > 0.6 * covered_px as f64,
                "{name} {}: only {} of {covered_px} covered pixels are interior",
                scene.name(),
                e.pixels
            );
            assert!(
                e.within_one_step >= 0.999,
                "{name} {}: {:.5} of interior pixels within one step ({e:?})",
                scene.name(),
                e.within_one_step
            );
            // The outline is where the mesh's silhouette sits: within a pixel of the exact one, i.e. far fewer
            // disagreeing pixels than the outline is long (about 2π·R pixels).
            assert!(
                e.silhouette_px < size as usize,
                "{name}: {} silhouette pixels",
                e.silhouette_px
            );
        }
    }
}

/// A reference image from explicit pixels (one row), for metric tests.
fn reference_from(pixels: Vec<[f32; 3]>, covered: Vec<bool>, width: u32) -> ReferenceImage {
    let height = pixels.len() as u32 / width;
    ReferenceImage {
        depth: covered
            .iter()
            .map(|&c| if c { 1.0 } else { f64::INFINITY })
            .collect(),
        image: Image {
            width,
            height,
            pixels,
        },
        covered,
    }
}

/// The linear value whose 8-bit sRGB level is `k` (the middle of its bucket).
fn level(k: u8) -> f32 {
    revolve::srgb_decode(f32::from(k) / 255.0)
}

#[test]
fn image_error_counts_steps_exactly() {
    // 100 pixels: 90 equal, 9 off by 2 steps in the red channel, 1 off by 10 steps in green.
    let base = [level(100), level(120), level(140)];
    let reference = reference_from(vec![base; 100], vec![true; 100], 10);
    let mut render = reference.image.clone();
    for i in 0..9 {
        render.pixels[i][0] = level(102);
    }
    render.pixels[50][1] = level(130);
    let interior = vec![true; 100];
    let e = metrics::image_error(&reference, &render, &[true; 100], &interior);
    // 300 samples: 9 of 2 steps, 1 of 10: RMSE = √((9·4 + 100) / 300).
    assert!(
        (e.rmse - ((9.0 * 4.0 + 100.0) / 300.0f64).sqrt()).abs() < 1e-12,
        "{e:?}"
    );
    assert_eq!(e.max, 10.0);
    // 99% of 300 samples is 297: 290 zeros, then 9 twos reach it, so the 99th percentile is 2.
    assert_eq!(e.p99, 2.0);
    assert_eq!(e.pixels, 100);
    assert!((e.within_one_step - 0.90).abs() < 1e-12);
    assert_eq!(e.silhouette_px, 0);
    // Pixels outside the interior do not count.
    let mut only_first_row = vec![false; 100];
    only_first_row[..10].iter_mut().for_each(|b| *b = true);
    let e = metrics::image_error(&reference, &render, &[true; 100], &only_first_row);
    assert_eq!((e.pixels, e.max), (10, 2.0));
}

#[test]
fn silhouette_and_highlight_peak() {
    let mut pixels = vec![[0.1f32; 3]; 16];
    pixels[5] = [0.9, 0.8, 0.7]; // the peak
    let mut covered = vec![true; 16];
    covered[0] = false;
    let reference = reference_from(pixels, covered, 4);
    let mut mesh_covered = vec![true; 16];
    mesh_covered[15] = false;
    // Pixel 0 is covered by the mesh only, pixel 15 by the reference only.
    assert_eq!(
        metrics::silhouette_disagreement(&reference, &mesh_covered),
        2
    );
    assert_eq!(metrics::highlight_peak(&reference), Some(5));
    let mut render = reference.image.clone();
    render.pixels[5] = [level(200), level(200), level(200)];
    let e = metrics::image_error(&reference, &render, &mesh_covered, &[false; 16]);
    let want = [0.9f32, 0.8, 0.7]
        .map(|c| revolve::srgb8(c).abs_diff(200))
        .into_iter()
        .max()
        .unwrap();
    assert_eq!(e.highlight_error, f64::from(want));
    assert_eq!(e.pixels, 0);
    assert_eq!(e.rmse, 0.0);
}

#[test]
fn interior_keeps_the_margin_from_every_silhouette() {
    // A 41×41 disc of radius 15 seen by an orthographic camera; its outline and every pixel within two of it
    // are not interior, and neither is a depth jump inside it.
    let w = 41usize;
    let inside = |x: usize, y: usize| {
        let (dx, dy) = (x as f64 - 20.0, y as f64 - 20.0);
        dx * dx + dy * dy <= 15.0 * 15.0
    };
    let covered: Vec<bool> = (0..w * w).map(|i| inside(i % w, i / w)).collect();
    let mut reference = reference_from(vec![[0.5; 3]; w * w], covered.clone(), w as u32);
    // A depth step along column 20 (a silhouette inside the object): left half at depth 1, right half at 5.
    for (i, depth) in reference.depth.iter_mut().enumerate() {
        if covered[i] && i % w > 20 {
            *depth = 5.0;
        }
    }
    let camera = revolve::Camera {
        eye: Vec3::new(0.0, 0.0, 10.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: revolve::Projection::Orthographic { height: 41.0 },
        near: 1.0,
        far: 20.0,
    };
    // One world unit per pixel: a jump of 4 units is 4 footprints, under the 25 that count as a silhouette.
    let mask = interior_mask(&reference, &covered, &camera, 2);
    assert!(
        mask[20 * w + 20] && mask[20 * w + 21],
        "a small depth step is no silhouette"
    );
    // A jump of 100 units is.
    for (i, depth) in reference.depth.iter_mut().enumerate() {
        if covered[i] && i % w > 20 {
            *depth = 101.0;
        }
    }
    let mask = interior_mask(&reference, &covered, &camera, 2);
    // An outline pixel is covered with an uncovered 4-neighbour.
    let outline = |x: usize, y: usize| {
        inside(x, y)
            && (x == 0
                || y == 0
                || x + 1 == w
                || y + 1 == w
                || !inside(x - 1, y)
                || !inside(x + 1, y)
                || !inside(x, y - 1)
                || !inside(x, y + 1))
    };
    for y in 0..w {
        for x in 0..w {
            let i = y * w + x;
            // Chebyshev distance at most 2 from an outline pixel, or from the jump between columns 20 and 21.
            let near_outline = (y.saturating_sub(2)..=(y + 2).min(w - 1))
                .any(|yy| (x.saturating_sub(2)..=(x + 2).min(w - 1)).any(|xx| outline(xx, yy)));
            let near_jump = (18..=23).contains(&x);
            if !covered[i] || near_jump {
                assert!(!mask[i], "({x}, {y}) should not be interior");
            }
            if covered[i] && near_outline {
                assert!(!mask[i], "({x}, {y}) is near the outline");
            }
            if covered[i] && !near_outline && !near_jump {
                assert!(mask[i], "({x}, {y}) should be interior");
            }
        }
    }
}

#[test]
fn surface_distance_bounds_random_points_and_falls_as_the_square() {
    // The sphere's distance is | |p| − r |: sampling random points of the triangles never exceeds the metric,
    // comes within 10% of it, and doubling the resolution divides it by about 4 (a chord's sag is second order).
    let surface = ExactSurface::new(Shape::Sphere { radius: 1.0 });
    let mut previous = None;
    for segments in [16u32, 32, 64] {
        let profile = Shape::Sphere { radius: 1.0 }.profile(segments as usize / 2 + 1);
        let (mesh, _) =
            revolve(&profile, &RevolveOptions::default().with_segments(segments)).unwrap();
        let d = metrics::surface_distance(&mesh, &surface);
        let mut seed = 12345u64;
        let mut rand = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut sampled = 0.0f64;
        for t in 0..mesh.triangle_count() {
            let [a, b, c] = mesh
                .triangle(t)
                .map(|v| DVec3::from(mesh.positions[v as usize].map(f64::from)));
            for _ in 0..8 {
                let (u, v) = (rand(), rand());
                let (u, v) = if u + v > 1.0 {
                    (1.0 - u, 1.0 - v)
                } else {
                    (u, v)
                };
                let p = a + (b - a) * u + (c - a) * v;
                sampled = sampled.max((p.length() - 1.0).abs());
            }
        }
        assert!(
            sampled <= d * (1.0 + 1e-9),
            "{segments}: random {sampled} > metric {d}"
        );
        assert!(
            sampled > 0.9 * d,
            "{segments}: random {sampled} far below metric {d}"
        );
        if let Some(p) = previous {
            let ratio: f64 = p / d;
            assert!((3.5..4.5).contains(&ratio), "{segments}: ratio {ratio}");
        }
        previous = Some(d);
    }
}

#[test]
fn normal_error_ranks_the_estimators() {
    // Uniform angles on an ellipse: forward's normal is off by about half a step's turn (first order); central
    // is exact there (C(t+h) − C(t−h) = 2 sin h · C'(t) for the ellipse's cos/sin parametrisation), and so is
    // analytic; both stay at the f32 rounding of the stored normals.
    // is exact there (C(t+h) − C(t−h) = 2 sin h · C'(t) for the ellipse's cos/sin parametrisation), and so is
    // analytic; both stay at the f32 rounding of the stored normals.
    let shape = Shape::Ellipsoid { a: 1.0, b: 0.6 };
    let surface = ExactSurface::new(shape);
    let profile = shape.profile(33);
    let err = |e: Estimator| {
        let (mesh, _) = revolve(
            &profile,
            &RevolveOptions::default()
                .with_segments(24)
                .with_estimator(e),
        )
        .unwrap();
        metrics::normal_error(&mesh, &surface)
    };
    let (f, c, a) = (
        err(Estimator::Forward),
        err(Estimator::Central),
        err(Estimator::Analytic),
    );
    assert!(a.max_deg < 1e-3, "analytic {a:?}");
    assert!(c.max_deg < 1e-3, "central {c:?}");
    // About half a step's turn: the parameter step is π/32 and the ellipse turns faster than its parameter near
    // its poles (by up to a/b).
    assert!((1.0..8.0).contains(&f.max_deg), "forward {f:?}");
    assert!(f.mean_deg <= f.max_deg && f.mean_deg > 0.0);
}

/// A tiny study, run through the library: every case present, the error falling with the segments, the CSV's
/// columns, and the files.
#[test]
fn a_small_study_writes_every_file() {
    let opts = StudyOptions {
        shapes: vec!["sphere".into(), "torus".into()],
        scenes: vec![StudyScene::Specular, StudyScene::Point],
        modes: Shading::ALL.to_vec(),
        segments: vec![8, 32],
        estimators: vec![Estimator::Central, Estimator::Analytic],
        size: 48,
        repeats: 1,
        points: None,
        heatmap_segments: 10,
    };
    let mut calls = 0;
    let study = accuracy::run(&opts, &mut |done, total| {
        calls += 1;
        assert_eq!(done, calls);
        assert_eq!(total, 2 * 2 * 3 * 2 * 2);
    })
    .unwrap();
    assert_eq!(study.rows.len(), 48);
    assert_eq!(calls, 48);
    for r in &study.rows {
        assert!(r.image.rmse.is_finite() && r.mesh_ms >= 0.0 && r.render_ms > 0.0);
        if r.segments == 8 && r.mode == Shading::Phong {
            let fine = study
                .rows
                .iter()
                .find(|q| {
                    q.segments == 32
                        && q.shape == r.shape
                        && q.scene == r.scene
                        && q.mode == r.mode
                        && q.estimator == r.estimator
                })
                .unwrap();
            assert!(fine.image.rmse < r.image.rmse, "{} {:?}", r.shape, r.scene);
            assert!(fine.chord_error < r.chord_error / 8.0);
        }
    }
    // The heat maps are at the swept count nearest to 10 (8), with the charted (central) estimator.
    assert_eq!(study.heatmaps.len(), 2 * 2 * 3);
    assert!(
        study
            .heatmaps
            .iter()
            .all(|h| h.segments == 8 && h.estimator == Estimator::Central)
    );

    let dir = temp_dir("library");
    let out = dir.join("study");
    let files = accuracy::write_study(&study, &out, false).unwrap();
    assert_eq!(files.len(), 3 + 12);
    let csv = fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next().unwrap(), CSV_COLUMNS.join(","));
    let body: Vec<&str> = lines.collect();
    assert_eq!(body.len(), 48);
    assert!(
        body.iter()
            .all(|l| l.split(',').count() == CSV_COLUMNS.len())
    );
    let svg = fs::read_to_string(out.join("error_vs_time.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("gouraud") && svg.contains("phong"));
    let summary = fs::read_to_string(out.join("summary.md")).unwrap();
    assert!(summary.contains("median of 1 in-process runs"));
    assert!(out.join("heatmap-torus-point-gouraud.png").is_file());
    // No temporary file is left behind.
    assert!(
        fs::read_dir(&out).unwrap().all(|e| !e
            .unwrap()
            .file_name()
            .to_string_lossy()
            .starts_with('.'))
    );
    // A second write into the now non-empty folder is refused without --force, and leaves the files.
    assert!(accuracy::write_study(&study, &out, false).is_err());
    assert_eq!(fs::read_to_string(out.join("results.csv")).unwrap(), csv);
    accuracy::write_study(&study, &out, true).unwrap();
    let _ = fs::remove_dir_all(&dir);
}

fn revolve_bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_revolve"))
}

#[test]
fn cli_accuracy_writes_the_study_and_refuses_bad_input() {
    let dir = temp_dir("cli");
    let out = dir.join("acc");
    let small = [
        "--shapes",
        "sphere",
        "--scenes",
        "rig",
        "--segments",
        "4,8",
        "--estimators",
        "central",
        "--size",
        "32",
        "--repeats",
        "1",
    ];
    let run = |extra: &[&str]| {
        let o = revolve_bin()
            .arg("accuracy")
            .arg("-o")
            .arg(&out)
            .args(small)
            .args(extra)
            .output()
            .unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let (code, stdout, stderr) = run(&[]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stdout.contains("6 cases"), "{stdout}");
    // Not a terminal: no progress bar on stderr.
    assert!(stderr.is_empty(), "{stderr}");
    let csv = fs::read_to_string(out.join("results.csv")).unwrap();
    assert_eq!(csv.lines().next().unwrap(), CSV_COLUMNS.join(","));
    assert_eq!(csv.lines().count(), 1 + 6);
    // The folder is not empty now: refused, and the files stay as they were.
    fs::write(out.join("notes.txt"), "mine").unwrap();
    let (code, _, stderr) = run(&[]);
    assert_eq!(code, Some(1));
    assert!(
        stderr.contains("not empty") && stderr.contains("--force"),
        "{stderr}"
    );
    assert_eq!(fs::read_to_string(out.join("results.csv")).unwrap(), csv);
    // --force replaces the study's files and keeps the others.
    let (code, _, stderr) = run(&["--force"]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(fs::read_to_string(out.join("notes.txt")).unwrap(), "mine");
    // Values out of range name themselves.
    for (args, want, exit) in [
        (&["--shapes", "cube"][..], "cube", 1),
        (&["--size", "5"][..], "--size 5", 1),
        (&["--repeats", "0"][..], "--repeats 0", 1),
        (&["--segments", "2"][..], "--segments 2", 1),
        (&["--scenes", "disco"][..], "disco", 1),
        (&["--modes", "wireframe"][..], "wireframe", 2),
    ] {
        let o = revolve_bin()
            .arg("accuracy")
            .arg("-o")
            .arg(dir.join("other"))
            .args(args)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(exit), "{args:?}: {err}");
        assert!(err.contains(want), "{args:?}: {err}");
        assert!(!dir.join("other").exists(), "{args:?} left a folder");
    }
    let _ = fs::remove_dir_all(&dir);
}

/// Unknown scenes and shapes and options out of range are typed errors naming the value, with the messages
/// the CLI shows; `run` refuses them before any work.
#[test]
fn bad_names_and_options_are_typed_errors_naming_the_value() {
    use accuracy::{SHAPE_NAMES, StudyError, StudyOptionsError, shape_named};
    use revolve::{ShapeError, UnknownName};

    let e = StudyScene::parse("disco").unwrap_err();
    assert_eq!(
        e,
        UnknownName {
            what: "scene",
            name: "disco".into(),
            expected: "specular, rig or point",
        }
    );
    assert_eq!(
        e.to_string(),
        "unknown scene `disco`: expected specular, rig or point"
    );
    assert_eq!(StudyScene::parse(" Point "), Ok(StudyScene::Point));

    let e = shape_named(" @cube").unwrap_err();
    assert!(
        matches!(&e, ShapeError::Unknown(u) if u.what == "shape" && u.name == "cube"),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        "unknown shape `cube`: expected sphere, ellipsoid, torus, cylinder, cone"
    );
    assert!(e.to_string().ends_with(&SHAPE_NAMES.join(", ")), "{e}");
    for name in SHAPE_NAMES {
        assert!(shape_named(&format!("@{name}")).is_ok(), "{name}");
    }

    let quick = StudyOptions::quick;
    let cases = [
        (
            StudyOptions {
                shapes: vec![],
                ..quick()
            },
            StudyOptionsError::Empty("shapes"),
            "--shapes needs at least one value",
        ),
        (
            StudyOptions {
                estimators: vec![],
                ..quick()
            },
            StudyOptionsError::Empty("estimators"),
            "--estimators needs at least one value",
        ),
        (
            StudyOptions {
                segments: vec![4, 2],
                ..quick()
            },
            StudyOptionsError::Segments(2),
            "--segments 2 is out of range: expected 3 to 65536",
        ),
        (
            StudyOptions { size: 5, ..quick() },
            StudyOptionsError::Size(5),
            "--size 5 is out of range: expected 16 to 4096 pixels",
        ),
        (
            StudyOptions {
                repeats: 0,
                ..quick()
            },
            StudyOptionsError::Repeats(0),
            "--repeats 0 is out of range: expected 1 to 101",
        ),
        (
            StudyOptions {
                points: Some(2),
                ..quick()
            },
            StudyOptionsError::Points(2),
            "--points 2 is out of range: expected 3 to 65536",
        ),
    ];
    for (opts, want, message) in cases {
        let e = opts.validate().unwrap_err();
        assert_eq!(e, want);
        assert_eq!(e.to_string(), message);
        // `run` gives the same error, before any case is run.
        let mut calls = 0;
        let e = accuracy::run(&opts, &mut |_, _| calls += 1).unwrap_err();
        assert_eq!(e, StudyError::Options(want));
        assert_eq!(e.to_string(), message);
        assert_eq!(calls, 0);
    }
    let e = StudyOptions {
        shapes: vec!["sphere".into(), "blob".into()],
        ..quick()
    }
    .validate()
    .unwrap_err();
    assert!(
        matches!(&e, StudyOptionsError::Shape(ShapeError::Unknown(u)) if u.name == "blob"),
        "{e:?}"
    );
    assert!(e.to_string().starts_with("unknown shape `blob`"), "{e}");
}

/// The chart of a study built (or edited) by hand leaves out the cases it cannot draw (an infinite time or
/// error) and draws the rest, without a panic or an unbounded axis.
#[test]
fn the_chart_leaves_out_cases_with_infinite_values() {
    let opts = StudyOptions {
        shapes: vec!["sphere".into()],
        scenes: vec![StudyScene::Rig],
        segments: vec![4, 8],
        estimators: vec![Estimator::Central],
        size: 16,
        repeats: 1,
        ..StudyOptions::default()
    };
    let study = accuracy::run(&opts, &mut |_, _| {}).unwrap();
    let whole = accuracy::error_vs_time_svg(&study).unwrap();
    for v in [f64::INFINITY, f64::MAX, f64::NAN] {
        let mut s = study.clone();
        s.rows[0].mesh_ms = v;
        s.rows[1].image.rmse = v;
        let svg = accuracy::error_vs_time_svg(&s).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert!(svg.starts_with("<svg") && svg.contains("phong"), "{v}");
        if v.is_nan() {
            continue; // drawn on the floors
        }
        // Every case infinite: the panel is left empty.
        for r in &mut s.rows {
            r.render_ms = v;
        }
        let svg = accuracy::error_vs_time_svg(&s).unwrap_or_else(|e| panic!("{v}: {e}"));
        assert!(svg.starts_with("<svg") && svg.len() <= whole.len(), "{v}");
    }
}
