//! End-to-end tests of the `revolve` binary, run in a fresh temporary directory per test (the harness in
//! `tests/util/mod.rs`, shared with `tests/robustness.rs` and `tests/tolerance.rs`, as ripgrep's
//! `tests/util.rs` is): the summary line against the files it writes (read back with the `gltf` crate and
//! `tobj`), the effect of every `revolve mesh` flag, the help text and its defaults, and failures — each exit
//! code 1 (clap's 2 for a value it cannot parse), never a panic, with a message naming the file:line or the
//! value, and no output or temporary file left behind, an existing output untouched and the input never
//! replaced.

use revolve::{Estimator, Mesh, RevolveOptions};
use std::collections::{HashMap, HashSet};
use std::fs;
use std::path::Path;

mod common;
use common::{Dir, Run, gallery, png_size, read_gltf_bytes, read_obj_file, sound, vertex_bits};

// ---------------------------------------------------------------------------------------------------------
// Helpers: outputs read back and measured (the harness itself and the readers are in `tests/common/`).

/// A mesh read back from a written file, with what the file says about sidedness.
struct Back {
    mesh: Mesh,
    /// glTF material `doubleSided` (open surfaces); `None` for OBJ.
    double_sided: Option<bool>,
}

/// Reads a `.glb`, or a `.gltf` with its external buffer, with the `gltf` crate.
fn read_gltf(path: &Path) -> Back {
    let bytes = fs::read(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    let (mesh, _) = read_gltf_bytes(&bytes, |uri| {
        fs::read(path.with_file_name(uri)).expect("the .bin beside the .gltf")
    });
    Back {
        double_sided: Some(!mesh.closed),
        mesh,
    }
}

/// Reads an `.obj` with the `tobj` crate.
fn read_obj(path: &Path) -> Back {
    Back {
        mesh: read_obj_file(path),
        double_sided: None,
    }
}

/// Runs `revolve mesh PROFILE -o out.glb ARGS` in a fresh directory and reads the result back.
fn glb(profile: &str, args: &[&str]) -> (Run, Back) {
    let dir = Dir::new("glb");
    let mut all = vec!["mesh", profile, "-o", "out.glb"];
    all.extend_from_slice(args);
    let run = dir.run(&all);
    run.ok();
    let back = read_gltf(&dir.path("out.glb"));
    let (v, t) = run.counts();
    assert_eq!(back.mesh.vertex_count(), v, "summary vs file vertices");
    assert_eq!(back.mesh.triangle_count(), t, "summary vs file triangles");
    (run, back)
}

/// Angle θ of a vertex about +y with `(x, z) = r·(cos θ, −sin θ)`, in degrees.
fn theta_deg(p: [f32; 3]) -> f64 {
    (-f64::from(p[2])).atan2(f64::from(p[0])).to_degrees()
}

fn radius(p: [f32; 3]) -> f64 {
    f64::from(p[0]).hypot(f64::from(p[2]))
}

// ---------------------------------------------------------------------------------------------------------
// Writing meshes.

#[test]
fn mesh_glb_summary_matches_the_file() {
    let dir = Dir::new("vase-glb");
    let vase = gallery("vase.txt");
    let run = dir.run(&["mesh", &vase, "-o", "out.glb"]);
    run.ok();
    assert!(
        run.stdout.starts_with(&format!("{vase} -> out.glb: ")),
        "{}",
        run.stdout
    );
    assert!(run.stdout.contains("closed solid"), "{}", run.stdout);
    let (v, t) = run.counts();
    let back = read_gltf(&dir.path("out.glb"));
    assert_eq!(
        (back.mesh.vertex_count(), back.mesh.triangle_count()),
        (v, t)
    );
    assert!(back.mesh.has_uvs());
    assert_eq!(back.double_sided, Some(false), "a solid is single-sided");
    sound(&back.mesh, "back");
    assert_eq!(dir.listing(), ["out.glb"], "nothing else written");
}

#[test]
fn mesh_gltf_writes_the_json_and_its_bin() {
    let dir = Dir::new("vase-gltf");
    let run = dir.run(&["mesh", &gallery("vase.txt"), "-o", "out.gltf"]);
    run.ok();
    let (v, t) = run.counts();
    assert_eq!(dir.listing(), ["out.bin", "out.gltf"]);
    let json = String::from_utf8(dir.read("out.gltf")).expect("JSON text");
    assert!(json.contains("\"uri\": \"out.bin\""), "{json}");
    let back = read_gltf(&dir.path("out.gltf"));
    assert_eq!(
        (back.mesh.vertex_count(), back.mesh.triangle_count()),
        (v, t)
    );
    sound(&back.mesh, "back");
}

#[test]
fn mesh_obj_reads_back_with_tobj() {
    let dir = Dir::new("vase-obj");
    let run = dir.run(&["mesh", &gallery("vase.txt"), "-o", "out.obj"]);
    run.ok();
    let (v, t) = run.counts();
    assert_eq!(dir.listing(), ["out.obj"]);
    let back = read_obj(&dir.path("out.obj"));
    assert_eq!(
        (back.mesh.vertex_count(), back.mesh.triangle_count()),
        (v, t)
    );
    assert_eq!(back.mesh.uvs.len(), v, "vt per vertex");
    // The same mesh as the GLB, corner for corner (tobj may renumber the vertices).
    let (_, g) = glb(&gallery("vase.txt"), &[]);
    assert_eq!(back.mesh.indices.len(), g.mesh.indices.len());
    for (k, (&i, &j)) in back.mesh.indices.iter().zip(&g.mesh.indices).enumerate() {
        let (i, j) = (i as usize, j as usize);
        assert!(
            back.mesh.positions[i] == g.mesh.positions[j]
                && back.mesh.normals[i] == g.mesh.normals[j],
            "corner {k} differs between the OBJ and the GLB"
        );
    }
}

#[test]
fn quiet_prints_nothing_and_still_writes() {
    for flag in ["-q", "--quiet"] {
        let dir = Dir::new("quiet");
        let run = dir.run(&["mesh", &gallery("cone.txt"), "-o", "out.glb", flag]);
        run.ok();
        assert_eq!(run.stdout, "", "{flag}");
        let back = read_gltf(&dir.path("out.glb"));
        assert!(back.mesh.triangle_count() > 0);
    }
}

// ---------------------------------------------------------------------------------------------------------
// Every flag changes the output as documented.

#[test]
fn segments_set_the_number_of_angles() {
    for (flag, s) in [("--segments", 8usize), ("-s", 13)] {
        let (_, back) = glb("@cylinder", &[flag, &s.to_string(), "--no-uvs"]);
        let angles: HashSet<i64> = back
            .mesh
            .positions
            .iter()
            .filter(|&&p| radius(p) > 1e-6)
            .map(|&p| (theta_deg(p).rem_euclid(360.0) * 1e3).round() as i64 % 360_000)
            .collect();
        assert_eq!(angles.len(), s, "{flag} {s}: distinct ring angles");
    }
    let (_, a) = glb("@cylinder", &["-s", "8"]);
    let (_, b) = glb("@cylinder", &["-s", "16"]);
    assert_eq!(
        2 * a.mesh.triangle_count(),
        b.mesh.triangle_count(),
        "twice the segments, twice the triangles"
    );
}

#[test]
fn sweep_and_start_bound_the_angles_and_add_cut_faces() {
    let within = |back: &Back, lo: f64, hi: f64| {
        for &p in back.mesh.positions.iter().filter(|&&p| radius(p) > 1e-6) {
            let t = theta_deg(p);
            // Compare on the circle: distance of t into [lo, hi] modulo 360.
            let inside = (0..3).any(|k| {
                let t = t + 360.0 * (k as f64 - 1.0);
                t >= lo - 1e-3 && t <= hi + 1e-3
            });
            assert!(inside, "θ = {t}° outside [{lo}°, {hi}°] at {p:?}");
        }
    };
    let (full_run, full) = glb("@sphere", &[]);
    assert!(!full_run.stdout.contains("cut faces"));
    assert!(full.mesh.positions.iter().any(|p| p[0] < -0.5));

    // 65 points put one ring on the equator (radius 1).
    let (run, quarter) = glb("@sphere", &["--sweep", "90", "--points", "65"]);
    assert!(run.stdout.contains("2 cut faces"), "{}", run.stdout);
    within(&quarter, 0.0, 90.0);
    assert_eq!(
        quarter.double_sided,
        Some(false),
        "a swept solid is still closed"
    );
    sound(&quarter.mesh, "quarter");
    let max_x = quarter
        .mesh
        .positions
        .iter()
        .map(|p| p[0])
        .fold(f32::MIN, f32::max);
    let min_z = quarter
        .mesh
        .positions
        .iter()
        .map(|p| p[2])
        .fold(f32::MAX, f32::min);
    assert!(
        (max_x - 1.0).abs() < 1e-6 && (min_z + 1.0).abs() < 1e-6,
        "{max_x} {min_z}"
    );

    let (_, turned) = glb("@sphere", &["--sweep", "90", "--start", "90"]);
    within(&turned, 90.0, 180.0);
    let (_, back) = glb("@sphere", &["--sweep", "45", "--start", "-90"]);
    within(&back, -90.0, -45.0);
    sound(&back.mesh, "back");
}

#[test]
fn estimators_change_the_normals_as_documented() {
    // On the unit sphere the exact normal is the position itself.
    let error = |back: &Back| -> f64 {
        back.mesh
            .positions
            .iter()
            .zip(&back.mesh.normals)
            .map(|(p, n)| {
                let r = radius(*p).hypot(f64::from(p[1]));
                (0..3)
                    .map(|k| (f64::from(n[k]) - f64::from(p[k]) / r).abs())
                    .fold(0.0, f64::max)
            })
            .fold(0.0, f64::max)
    };
    let pts = ["--points", "17", "-s", "12"];
    let (_, analytic) = glb("@sphere", &[&pts[..], &["-e", "analytic"]].concat());
    let (_, weighted) = glb(
        "@sphere",
        &[&pts[..], &["--estimator", "weighted"]].concat(),
    );
    let (_, forward) = glb("@sphere", &[&pts[..], &["--estimator", "forward"]].concat());
    assert!(error(&analytic) < 1e-5, "analytic: {}", error(&analytic));
    assert!(
        error(&weighted) < 1e-5,
        "weighted is exact on a circle: {}",
        error(&weighted)
    );
    assert!(
        error(&forward) > 1e-2,
        "forward is first order: {}",
        error(&forward)
    );
    assert_eq!(analytic.mesh.positions, forward.mesh.positions);

    // On a file profile: same positions, different normals.
    let (_, central) = glb(&gallery("egg.txt"), &["-e", "central"]);
    let (_, fwd) = glb(&gallery("egg.txt"), &["-e", "forward"]);
    assert_eq!(central.mesh.positions, fwd.mesh.positions);
    assert_ne!(central.mesh.normals, fwd.mesh.normals);
    sound(&fwd.mesh, "fwd");
}

#[test]
fn crease_splits_sharp_rims_unless_180() {
    // The can has two 90° rims: split by default (two vertex rings each, S + 1 vertices per ring with
    // UVs), never with --crease 180.
    let (split_run, split) = glb(&gallery("cylinder.txt"), &[]);
    assert!(
        split_run.stdout.contains("split 2 crease(s)"),
        "{}",
        split_run.stdout
    );
    let (smooth_run, smooth) = glb(&gallery("cylinder.txt"), &["--crease", "180"]);
    assert!(
        !smooth_run.stdout.contains("crease"),
        "{}",
        smooth_run.stdout
    );
    let s = RevolveOptions::DEFAULT_SEGMENTS as usize;
    assert_eq!(
        split.mesh.vertex_count() - smooth.mesh.vertex_count(),
        2 * (s + 1)
    );
    // Split rims carry the exact flat normals: some normal is exactly +y away from the axis.
    let flat_top = |m: &Mesh| {
        m.positions
            .iter()
            .zip(&m.normals)
            .any(|(p, n)| radius(*p) > 0.03 && *n == [0.0, 1.0, 0.0])
    };
    assert!(flat_top(&split.mesh));
    assert!(!flat_top(&smooth.mesh));
    sound(&split.mesh, "split");
}

#[test]
fn no_uvs_drops_texcoords_and_shares_the_seam() {
    let (_, with) = glb(&gallery("vase.txt"), &[]);
    let (run, without) = glb(&gallery("vase.txt"), &["--no-uvs"]);
    assert!(with.mesh.has_uvs());
    assert!(
        with.mesh
            .uvs
            .iter()
            .flatten()
            .all(|c| (0.0..=1.0).contains(c))
    );
    assert!(!without.mesh.has_uvs(), "no TEXCOORD_0");
    assert!(without.mesh.vertex_count() < with.mesh.vertex_count());
    let distinct = |m: &Mesh| {
        m.positions
            .iter()
            .map(|&p| vertex_bits(p))
            .collect::<HashSet<_>>()
    };
    assert_eq!(
        distinct(&with.mesh),
        distinct(&without.mesh),
        "same surface"
    );
    // Off the axis, positions repeat only at the creases (two rings of S vertices each).
    let off_axis: Vec<[u32; 3]> = without
        .mesh
        .positions
        .iter()
        .filter(|p| !(p[0] == 0.0 && p[2] == 0.0))
        .map(|&p| vertex_bits(p))
        .collect();
    let unique: HashSet<_> = off_axis.iter().collect();
    assert!(run.stdout.contains("split 2 crease(s)"), "{}", run.stdout);
    let s = RevolveOptions::DEFAULT_SEGMENTS as usize;
    assert_eq!(off_axis.len() - unique.len(), 2 * s);
    sound(&without.mesh, "without");

    // OBJ: no vt lines, faces `f a//a`.
    let dir = Dir::new("no-uvs-obj");
    dir.run(&["mesh", &gallery("cone.txt"), "-o", "c.obj", "--no-uvs"])
        .ok();
    let text = String::from_utf8(dir.read("c.obj")).unwrap();
    assert!(!text.lines().any(|l| l.starts_with("vt ")));
    assert!(
        text.lines()
            .any(|l| l.starts_with("f ") && l.contains("//"))
    );
}

#[test]
fn caps_close_an_open_profile() {
    let (open_run, open) = glb(&gallery("lampshade.txt"), &[]);
    assert!(
        open_run.stdout.contains("open surface"),
        "{}",
        open_run.stdout
    );
    assert_eq!(open.double_sided, Some(true), "open surfaces are two-sided");
    let (run, capped) = glb(&gallery("lampshade.txt"), &["--caps"]);
    assert!(run.stdout.contains("2 cap(s)"), "{}", run.stdout);
    assert!(run.stdout.contains("closed solid"), "{}", run.stdout);
    assert_eq!(capped.double_sided, Some(false));
    sound(&capped.mesh, "capped");
    assert!(capped.mesh.signed_volume() > 0.0);
    let (lo, hi) = capped.mesh.bounds().unwrap();
    let has = |y: f32, n: [f32; 3]| {
        capped
            .mesh
            .positions
            .iter()
            .zip(&capped.mesh.normals)
            .any(|(p, m)| p[1] == y && *m == n && radius(*p) == 0.0)
    };
    assert!(has(lo[1], [0.0, -1.0, 0.0]), "bottom cap centre");
    assert!(has(hi[1], [0.0, 1.0, 0.0]), "top cap centre");
}

#[test]
fn flip_turns_an_open_surface_inside_out_and_is_ignored_for_solids() {
    // Same points, normals reversed: compare the multisets of (position, normal).
    let key = |p: [f32; 3], n: [f32; 3]| {
        (
            vertex_bits(p),
            n.map(|c| (f64::from(c) * 1e5).round() as i64),
        )
    };
    let multiset = |m: &Mesh, sign: f32| {
        let mut c: HashMap<_, usize> = HashMap::new();
        for (p, n) in m.positions.iter().zip(&m.normals) {
            *c.entry(key(*p, n.map(|x| sign * x))).or_default() += 1;
        }
        c
    };
    let (_, bowl) = glb(&gallery("bowl.txt"), &["--no-uvs"]);
    let (run, flipped) = glb(&gallery("bowl.txt"), &["--no-uvs", "--flip"]);
    assert!(run.stdout.contains("flipped"), "{}", run.stdout);
    assert_eq!(multiset(&bowl.mesh, 1.0), multiset(&flipped.mesh, -1.0));
    sound(&flipped.mesh, "flipped");

    let dir = Dir::new("flip-solid");
    dir.run(&["mesh", &gallery("vase.txt"), "-o", "a.glb"]).ok();
    let run = dir.run(&["mesh", &gallery("vase.txt"), "-o", "b.glb", "--flip"]);
    run.ok();
    assert!(run.stdout.contains("--flip ignored"), "{}", run.stdout);
    assert!(
        dir.read("a.glb") == dir.read("b.glb"),
        "a solid is not flipped"
    );
}

#[test]
fn merge_tolerance_merges_near_duplicates() {
    let dir = Dir::new("merge");
    // Size ≈ 1.41; the third point is 1.4e-5 from the second, 1e-5 of the size.
    dir.write("p.txt", "0 0\n1 0\n1 0.5\n1.00001 0.50001\n1 1\n0 1\n");
    let kept = dir.run(&["mesh", "p.txt", "-o", "a.glb"]);
    kept.ok();
    assert!(!kept.stdout.contains("merged"), "{}", kept.stdout);
    let merged = dir.run(&["mesh", "p.txt", "-o", "b.glb", "--merge-tolerance", "1e-4"]);
    merged.ok();
    assert!(
        merged.stdout.contains("merged 1 near-duplicate point(s)"),
        "{}",
        merged.stdout
    );
    assert!(merged.counts().0 < kept.counts().0);
    // 0 merges exact duplicates only.
    dir.write("d.txt", "0 0\n1 0\n1 0\n1 1\n0 1\n");
    let exact = dir.run(&["mesh", "d.txt", "-o", "c.glb", "--merge-tolerance", "0"]);
    exact.ok();
    assert!(exact.stdout.contains("merged 1"), "{}", exact.stdout);
}

#[test]
fn points_sample_the_built_in_shapes() {
    // Without UVs a sphere of n points is two single-vertex poles and n − 2 rings of S vertices. Below 8 points
    // it turns by more than the 30° crease angle at every point, alike: the coarse sampling of a smooth curve,
    // not corners, so nothing splits either (`tangent::is_corner`).
    for (n, crease) in [
        (8usize, "30"),
        (10, "30"),
        (33, "30"),
        (5, "30"),
        (6, "30"),
        (5, "180"),
    ] {
        let (run, back) = glb(
            "@sphere",
            &[
                "--points",
                &n.to_string(),
                "-s",
                "8",
                "--no-uvs",
                "--crease",
                crease,
            ],
        );
        assert!(!run.stdout.contains("crease"), "{}", run.stdout);
        assert_eq!(back.mesh.vertex_count(), (n - 2) * 8 + 2, "--points {n}");
        sound(&back.mesh, "back");
    }
    // A corner does split: the cylinder's two rims.
    let (run, _) = glb("@cylinder", &["--points", "16"]);
    assert!(run.stdout.contains("split 2 crease(s)"), "{}", run.stdout);
    // Shape parameters: every vertex of @torus:R=1,r=0.25 lies on that torus.
    // 64 samples of the closed circle, every 5.625°, include the inner and outer equators.
    let (run, torus) = glb("@torus:R=1,r=0.25", &["--points", "64"]);
    assert!(run.stdout.starts_with("@torus:R=1,r=0.25 -> out.glb"));
    assert!(run.stdout.contains("closed solid"), "{}", run.stdout);
    for &p in &torus.mesh.positions {
        let d = (radius(p) - 1.0).hypot(f64::from(p[1]));
        assert!((d - 0.25).abs() < 1e-6, "{p:?} is {d} from the tube centre");
    }
    let r: Vec<f64> = torus.mesh.positions.iter().map(|&p| radius(p)).collect();
    let (lo, hi) = r
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(
        (lo - 0.75).abs() < 1e-6 && (hi - 1.25).abs() < 1e-6,
        "{lo} {hi}"
    );
    sound(&torus.mesh, "torus");
}

// ---------------------------------------------------------------------------------------------------------
// Help.

#[test]
fn top_level_help_lists_the_command_and_flags() {
    let dir = Dir::new("help");
    let run = dir.run(&["--help"]);
    run.ok();
    for needle in ["mesh", "-h, --help", "-V, --version", "Usage: revolve"] {
        assert!(run.stdout.contains(needle), "{needle}: {}", run.stdout);
    }
    let version = dir.run(&["--version"]);
    version.ok();
    assert_eq!(
        version.stdout.trim(),
        format!("revolve {}", env!("CARGO_PKG_VERSION"))
    );
    // No command is a usage error, not a crash.
    let none = dir.run(&[]);
    assert_eq!(none.code, Some(2), "{}", none.stderr);
    assert!(none.stderr.contains("Usage"), "{}", none.stderr);
}

#[test]
fn mesh_help_lists_every_flag_with_its_default() {
    let dir = Dir::new("mesh-help");
    let run = dir.run(&["mesh", "--help"]);
    run.ok();
    // Split the options section into one block per flag (a block starts at a line beginning with `-`).
    let text = &run.stdout[run.stdout.find("Options:").expect("an Options section")..];
    let mut blocks: Vec<String> = Vec::new();
    for line in text.lines().skip(1) {
        if line.trim_start().starts_with('-') {
            blocks.push(line.to_string());
        } else if let Some(b) = blocks.last_mut() {
            b.push(' ');
            b.push_str(line.trim());
        }
    }
    let block = |flag: &str| -> &str {
        blocks
            .iter()
            .find(|b| b.split([',', ' ']).any(|w| w == flag))
            .unwrap_or_else(|| panic!("{flag} is not listed:\n{}", run.stdout))
    };
    let defaults: [(&str, String); 7] = [
        ("--segments", RevolveOptions::DEFAULT_SEGMENTS.to_string()),
        ("--sweep", RevolveOptions::DEFAULT_SWEEP_DEG.to_string()),
        ("--start", RevolveOptions::DEFAULT_START_DEG.to_string()),
        ("--estimator", Estimator::default().to_string()),
        ("--crease", RevolveOptions::DEFAULT_CREASE_DEG.to_string()),
        (
            "--merge-tolerance",
            RevolveOptions::DEFAULT_MERGE_TOLERANCE.to_string(),
        ),
        ("--points", "64".to_string()),
    ];
    for (flag, default) in &defaults {
        let b = block(flag);
        assert!(
            b.contains(&format!("[default: {default}]")),
            "{flag} should show [default: {default}]: {b}"
        );
    }
    // Switches (no value, so no default) and the required output.
    for flag in [
        "--no-uvs",
        "--caps",
        "--flip",
        "--quiet",
        "--output",
        "--help",
        "--tolerance",
        "--max-normal-error",
    ] {
        block(flag);
    }
    for short in ["-s", "-e", "-o", "-q", "-h"] {
        block(short);
    }
    assert!(run.stdout.contains("<PROFILE>"));
    // The defaults shown are the defaults used: an explicit run with them gives the same file.
    dir.run(&["mesh", "@cone", "-o", "a.glb"]).ok();
    let mut args = vec!["mesh", "@cone", "-o", "b.glb"];
    for (flag, default) in &defaults {
        args.push(flag);
        args.push(default);
    }
    dir.run(&args).ok();
    assert!(
        dir.read("a.glb") == dir.read("b.glb"),
        "explicit defaults give another file"
    );
}

// ---------------------------------------------------------------------------------------------------------
// Failures: a clean error naming the problem, and nothing left behind.

/// One bad invocation: fixture files to create, the arguments, the exit code (1, or clap's 2 for a value it
/// cannot parse) and what stderr must name.
struct Bad {
    files: &'static [(&'static str, &'static [u8])],
    args: &'static [&'static str],
    code: i32,
    names: &'static [&'static str],
}

const VASE: &str = "@VASE";

fn bad_cases() -> Vec<Bad> {
    let b = |files, args, names| Bad {
        files,
        args,
        code: 1,
        names,
    };
    let usage = |args, names| Bad {
        files: &[],
        args,
        code: 2,
        names,
    };
    vec![
        b(
            &[("bad.txt", b"0 0\n1 abc\n0 1\n")],
            &["bad.txt"],
            &["bad.txt:2", "`abc` is not a number"],
        ),
        b(
            &[("nan.txt", b"0 0\nNaN 1\n0 2\n")],
            &["nan.txt"],
            &["nan.txt:2", "NaN"],
        ),
        b(
            &[("inf.txt", b"# header\n0 0\n1 inf\n")],
            &["inf.txt"],
            &["inf.txt:3", "inf"],
        ),
        b(
            &[("neg.txt", b"0 0\n-1 1\n0 2\n")],
            &["neg.txt"],
            &["neg.txt:2", "x = -1 is negative"],
        ),
        b(
            &[("three.txt", b"0 0\n1 2 3\n")],
            &["three.txt"],
            &["three.txt:2", "1 2 3"],
        ),
        b(
            &[("twice.txt", b"closed\n1 0\nclosed\n2 0\n1 1\n")],
            &["twice.txt"],
            &["twice.txt:3", "closed"],
        ),
        b(
            &[("few.txt", b"0 0\n")],
            &["few.txt"],
            &["few.txt", "at least 2"],
        ),
        b(
            &[("few3.txt", b"closed\n1 0\n2 0\n1 0\n")],
            &["few3.txt"],
            &["few3.txt", "at least 3"],
        ),
        b(
            &[("empty.txt", b"")],
            &["empty.txt"],
            &["empty.txt", "found 0"],
        ),
        b(
            &[("binary.txt", b"\xff\xfe\x00 1 2\n")],
            &["binary.txt"],
            &["binary.txt", "cannot read"],
        ),
        b(&[], &["missing.txt"], &["missing.txt", "cannot read"]),
        b(&[], &[VASE, "-o", "out.stl"], &["out.stl", ".glb"]),
        b(&[], &[VASE, "-o", "out"], &["out", ".glb"]),
        b(&[], &[VASE, "--segments", "2"], &["segments = 2"]),
        b(&[], &[VASE, "-s", "0"], &["segments = 0"]),
        usage(&[VASE, "--segments", "abc"], &["abc", "--segments"]),
        b(&[], &[VASE, "--sweep", "0"], &["sweep = 0"]),
        b(&[], &[VASE, "--sweep", "400"], &["sweep = 400"]),
        b(&[], &[VASE, "--sweep", "nan"], &["sweep = NaN"]),
        b(&[], &[VASE, "--crease", "200"], &["crease = 200"]),
        b(&[], &[VASE, "--start", "inf"], &["start = inf"]),
        usage(&[VASE, "--estimator", "foo"], &["foo", "forward"]),
        b(
            &[],
            &[VASE, "--estimator", "analytic"],
            &["analytic", "vase.txt"],
        ),
        b(
            &[],
            &[VASE, "--merge-tolerance", "1"],
            &["merge tolerance = 1"],
        ),
        b(&[], &["@blob"], &["unknown shape `blob`"]),
        b(&[], &["@torus:R=1,r=2"], &["r < R"]),
        b(&[], &["@sphere:r=-1"], &["r=-1", "positive"]),
        b(&[], &["@sphere:r=abc"], &["abc"]),
        b(&[], &["@sphere:q=1"], &["`q`"]),
        b(&[], &["@sphere", "--points", "2"], &["--points 2"]),
        b(&[], &[VASE, "-o", "nodir/out.glb"], &["nodir/out.glb"]),
    ]
}

#[test]
fn bad_input_fails_cleanly_and_leaves_nothing() {
    let vase = gallery("vase.txt");
    for case in bad_cases() {
        for out in ["out.glb", "out.gltf"] {
            let dir = Dir::new("bad");
            for (name, bytes) in case.files {
                dir.write(name, bytes);
            }
            let before = dir.listing();
            let mut args = vec!["mesh".to_string()];
            let mut has_output = false;
            for &a in case.args {
                has_output |= a == "-o";
                args.push(if a == VASE {
                    vase.clone()
                } else {
                    a.to_string()
                });
            }
            if !has_output {
                args.extend(["-o".to_string(), out.to_string()]);
            }
            let args: Vec<&str> = args.iter().map(String::as_str).collect();
            dir.run(&args).fails_with(case.code, case.names);
            assert_eq!(dir.listing(), before, "revolve {args:?} left files behind");
        }
    }
}

#[test]
fn output_onto_the_input_is_refused_and_the_input_untouched() {
    let dir = Dir::new("same");
    let profile = fs::read(gallery("cone.txt")).unwrap();
    dir.write("prof.obj", &profile);
    let absolute = dir.path("prof.obj").display().to_string();
    for out in ["prof.obj", "./prof.obj", absolute.as_str()] {
        dir.run(&["mesh", "prof.obj", "-o", out])
            .fails(&["would replace the input"]);
        assert!(
            dir.read("prof.obj") == profile,
            "-o {out}: the input changed"
        );
        assert_eq!(dir.listing(), ["prof.obj"]);
    }
    #[cfg(unix)]
    {
        std::os::unix::fs::symlink("prof.obj", dir.path("link.obj")).unwrap();
        dir.run(&["mesh", "prof.obj", "-o", "link.obj"])
            .fails(&["would replace the input"]);
        assert!(dir.read("prof.obj") == profile, "the input changed");
    }
}

#[test]
fn gltf_buffer_onto_the_input_is_refused() {
    // Got: exit 0, and prof.bin replaced by the glTF buffer.
    let dir = Dir::new("same-bin");
    let profile = fs::read(gallery("cone.txt")).unwrap();
    dir.write("prof.bin", &profile);
    let run = dir.run(&["mesh", "prof.bin", "-o", "prof.gltf"]);
    assert!(
        dir.read("prof.bin") == profile,
        "the input profile was replaced"
    );
    run.fails(&["prof.bin"]);
}

#[test]
fn a_failed_run_leaves_an_existing_output_unchanged() {
    let dir = Dir::new("keep");
    dir.write("bad.txt", "0 0\n1 x\n");
    dir.write("out.glb", "previous glb");
    dir.write("out.gltf", "previous gltf");
    dir.write("out.bin", "previous bin");
    dir.write("out.obj", "previous obj");
    let before = dir.listing();
    for out in ["out.glb", "out.gltf", "out.obj"] {
        dir.run(&["mesh", "bad.txt", "-o", out])
            .fails(&["bad.txt:2"]);
        dir.run(&["mesh", &gallery("cone.txt"), "-o", out, "--sweep", "0"])
            .fails(&["sweep = 0"]);
        dir.run(&["mesh", "@blob", "-o", out]).fails(&["blob"]);
    }
    assert_eq!(dir.listing(), before);
    assert_eq!(dir.read("out.glb"), b"previous glb");
    assert_eq!(dir.read("out.gltf"), b"previous gltf");
    assert_eq!(dir.read("out.bin"), b"previous bin");
    assert_eq!(dir.read("out.obj"), b"previous obj");
    // A successful run replaces them.
    for out in ["out.glb", "out.gltf"] {
        dir.run(&["mesh", &gallery("cone.txt"), "-o", out]).ok();
        sound(&read_gltf(&dir.path(out)).mesh, out);
    }
    dir.run(&["mesh", &gallery("cone.txt"), "-o", "out.obj"])
        .ok();
    assert!(read_obj(&dir.path("out.obj")).mesh.triangle_count() > 0);
    assert_eq!(dir.listing(), before);
}

#[test]
fn output_into_a_missing_directory_or_onto_a_directory_is_a_clear_error() {
    let dir = Dir::new("dirs");
    dir.run(&["mesh", &gallery("cone.txt"), "-o", "no/such/dir/out.glb"])
        .fails(&["no/such/dir/out.glb", "No such file"]);
    assert_eq!(dir.listing(), Vec::<String>::new(), "no folder created");
    // Onto an existing directory: the temporary file is written, the rename fails, and the temporary
    // file must be removed.
    for out in ["d.glb", "d.obj"] {
        fs::create_dir(dir.path(out)).unwrap();
        dir.run(&["mesh", &gallery("cone.txt"), "-o", out])
            .fails(&[out]);
        assert!(
            !dir.listing().iter().any(|n| n.starts_with(".rv-")),
            "temporary file left: {:?}",
            dir.listing()
        );
        assert_eq!(fs::read_dir(dir.path(out)).unwrap().count(), 0);
    }
    // .gltf onto a directory: the .bin is renamed first (documented), but no temporary file remains.
    fs::create_dir(dir.path("g.gltf")).unwrap();
    dir.run(&["mesh", &gallery("cone.txt"), "-o", "g.gltf"])
        .fails(&["g.gltf"]);
    assert!(
        !dir.listing().iter().any(|n| n.starts_with(".rv-")),
        "temporary file left: {:?}",
        dir.listing()
    );
}

#[test]
fn a_profile_that_sweeps_nothing_is_an_error() {
    let dir = Dir::new("axis");
    dir.write("axis.txt", "0 0\n0 1\n");
    dir.run(&["mesh", "axis.txt", "-o", "out.glb"])
        .fails(&["encloses no area"]);
    assert_eq!(dir.listing(), ["axis.txt"]);
}

#[test]
fn a_profile_that_sweeps_nothing_names_the_file() {
    // Got: "error: the mesh has no triangles: nothing to export (an empty glTF accessor is invalid)".
    let dir = Dir::new("axis-name");
    dir.write("axis.txt", "0 0\n0 1\n");
    dir.run(&["mesh", "axis.txt", "-o", "out.glb"])
        .fails(&["axis.txt"]);
}

#[test]
fn negative_option_values_are_reported_as_values() {
    // Got: "error: unexpected argument '-9' found" (--start accepts negative values, the others do not).
    let dir = Dir::new("negative");
    dir.run(&[
        "mesh",
        &gallery("cone.txt"),
        "-o",
        "out.glb",
        "--sweep",
        "-90",
    ])
    .fails(&["-90"]);
    dir.run(&[
        "mesh",
        &gallery("cone.txt"),
        "-o",
        "out.glb",
        "--crease",
        "-1",
    ])
    .fails(&["crease"]);
}

/// Width and height of a PNG file's header, and whether it decodes as 8-bit RGB.
/// The layout `compare` draws for `cols` × `rows` panels of side `panel` with its default two label lines.
fn compare_layout(panel: u32, cols: usize, rows: usize) -> revolve::sheet::Layout {
    revolve::CompareOptions {
        panel,
        ..Default::default()
    }
    .layout(cols, rows, 2)
}

#[test]
fn render_writes_a_png_of_the_requested_size_in_each_mode() {
    let dir = Dir::new("render");
    for mode in ["faceted", "gouraud", "phong"] {
        let out = format!("{mode}.png");
        let run = dir.run(&[
            "render",
            &gallery("vase.txt"),
            "--shading",
            mode,
            "--width",
            "120",
            "--height",
            "90",
            "-s",
            "16",
            "-o",
            &out,
        ]);
        run.ok();
        assert!(
            run.stdout.contains(&format!("120x90 {mode}")),
            "{}",
            run.stdout
        );
        assert_eq!(png_size(dir.read(&out)), (120, 90));
    }
}

#[test]
fn render_takes_an_obj_mesh_and_a_scene_file() {
    let dir = Dir::new("render-obj");
    dir.run(&["mesh", &gallery("pawn.txt"), "-s", "12", "-o", "pawn.obj"])
        .ok();
    dir.write(
        "scene.toml",
        "[image]\nwidth = 64\nheight = 48\n[material]\nshininess = 0\n",
    );
    dir.run(&[
        "render",
        "pawn.obj",
        "--scene",
        "scene.toml",
        "-o",
        "p.png",
        "-q",
    ])
    .ok();
    assert_eq!(png_size(dir.read("p.png")), (64, 48));
}

#[test]
fn render_errors_name_the_scene_line_or_the_value_and_leave_nothing() {
    let dir = Dir::new("render-bad");
    dir.write(
        "bad.toml",
        "[image]\nwidth = 64\n[material]\nshininess = -3\n",
    );
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--scene",
        "bad.toml",
        "-o",
        "x.png",
    ])
    .fails(&["bad.toml:4", "shininess"]);
    dir.write("typo.toml", "[camera]\nfvo = 30\n");
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--scene",
        "typo.toml",
        "-o",
        "x.png",
    ])
    .fails(&["typo.toml:2", "fvo"]);
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--shading",
        "flat",
        "-o",
        "x.png",
    ])
    .fails_with(2, &["flat"]);
    dir.run(&["render", &gallery("vase.txt"), "-o", "x.jpg"])
        .fails(&["x.jpg", ".png"]);
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--width",
        "0",
        "-o",
        "x.png",
    ])
    .fails(&["--width: ", "got 0", "1..=16384"]);
    // Past the scene file's limit: refused before anything is allocated (a 65536² image's allocation failing
    // aborted the process).
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--height",
        "65536",
        "-o",
        "x.png",
    ])
    .fails(&["--height: ", "got 65536", "1..=16384"]);
    dir.run(&["render", "missing.obj", "-o", "x.png"])
        .fails(&["missing.obj"]);
    assert_eq!(dir.listing(), ["bad.toml", "typo.toml"]);
}

#[test]
fn compare_lays_out_three_modes_by_the_segment_rows() {
    let dir = Dir::new("compare");
    let run = dir.run(&[
        "compare",
        &gallery("sphere.txt"),
        "--segments",
        "4,8",
        "--panel",
        "100",
        "-o",
        "cmp.png",
    ]);
    run.ok();
    // Three panels across and two down, with the default 4-pixel gutters between them and a two-line label
    // strip under each picture (24 pixels at label scale 1).
    assert_eq!(compare_layout(100, 3, 2).strip(), 24);
    assert_eq!(
        png_size(dir.read("cmp.png")),
        (3 * 100 + 2 * 4, 2 * (100 + 24) + 4)
    );
    assert_eq!(
        png_size(dir.read("cmp.png")),
        compare_layout(100, 3, 2).size()
    );
    dir.run(&[
        "compare",
        &gallery("sphere.txt"),
        "--segments",
        "2,8",
        "-o",
        "c.png",
    ])
    .fails(&["segments = 2"]);
    dir.run(&[
        "compare",
        &gallery("sphere.txt"),
        "--panel",
        "5",
        "-o",
        "c.png",
    ])
    .fails(&["--panel 5", "16 to 8192"]);
    // More pixels than the largest render: refused up front, with the size it would have had.
    dir.run(&[
        "compare",
        &gallery("sphere.txt"),
        "--panel",
        "8192",
        "--segments",
        "4,8,16",
        "-o",
        "c.png",
    ])
    .fails(&["--panel 8192", "3 segment counts", "24584x24728"]);
    assert_eq!(dir.listing(), ["cmp.png"]);
}

/// A mesh larger than the machine's memory is refused before anything is allocated, naming the input and the
/// size (the allocation failing used to abort the process), and leaves no file.
#[test]
fn a_mesh_larger_than_memory_is_a_clear_error() {
    // The vase at ten million segments: 2.56 G vertices and 5.04 G triangles, 133 GiB. Only where the OS tells
    // the machine's memory (Linux), and only where memory and swap together are less than that: elsewhere the
    // mesh could be generated.
    let Ok(info) = fs::read_to_string("/proc/meminfo") else {
        eprintln!("skipped: no /proc/meminfo");
        return;
    };
    let kib = |key: &str| -> u64 {
        info.lines()
            .find(|l| l.starts_with(key))
            .and_then(|l| {
                l[key.len()..]
                    .trim()
                    .trim_end_matches("kB")
                    .trim()
                    .parse()
                    .ok()
            })
            .unwrap_or(0)
    };
    if (kib("MemTotal:") + kib("SwapTotal:")) * 1024 >= 140 << 30 {
        eprintln!("skipped: this machine could hold the mesh");
        return;
    }
    let dir = Dir::new("too-large");
    // (.obj: a .glb this large is refused earlier, for its container's 4 GiB.)
    for cmd in ["mesh", "render"] {
        let out = if cmd == "mesh" { "x.obj" } else { "x.png" };
        dir.run(&[
            cmd,
            &gallery("vase.txt"),
            "--segments",
            "10000000",
            "-o",
            out,
        ])
        .fails(&["vase.txt", "2560000254 vertices", "GiB", "more memory"]);
    }
    assert!(dir.listing().is_empty(), "{:?}", dir.listing());
}

/// `--png-compression` trades time for size only: the same decoded pixels at every level, a smaller file at the
/// slower levels, and an unknown level refused by name.
#[test]
fn png_compression_changes_the_file_size_not_the_pixels() {
    let dir = Dir::new("png-compression");
    let decode = |bytes: Vec<u8>| {
        let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
            .read_info()
            .expect("a valid PNG");
        let mut buf = vec![0; reader.output_buffer_size().expect("a buffer size")];
        let info = reader.next_frame(&mut buf).expect("a frame");
        buf.truncate(info.buffer_size());
        buf
    };
    let mut files = Vec::new();
    for level in ["fast", "balanced", "high"] {
        let out = format!("{level}.png");
        dir.run(&[
            "render",
            &gallery("vase.txt"),
            "--width",
            "200",
            "--height",
            "160",
            "--png-compression",
            level,
            "-q",
            "-o",
            &out,
        ])
        .ok();
        files.push(dir.read(&out));
    }
    let sizes: Vec<usize> = files.iter().map(Vec::len).collect();
    assert!(sizes[1] < sizes[0] && sizes[2] <= sizes[1], "{sizes:?}");
    let pixels: Vec<Vec<u8>> = files.into_iter().map(decode).collect();
    assert!(pixels.iter().all(|p| *p == pixels[0]));
    dir.run(&[
        "compare",
        &gallery("vase.txt"),
        "--segments",
        "8",
        "--panel",
        "64",
        "--png-compression",
        "high",
        "-q",
        "-o",
        "cmp.png",
    ])
    .ok();
    assert_eq!(png_size(dir.read("cmp.png")), (3 * 64 + 2 * 4, 64 + 24));
    dir.run(&[
        "render",
        &gallery("vase.txt"),
        "--png-compression",
        "best",
        "-o",
        "x.png",
    ])
    .fails_with(2, &["best", "fast, balanced or high"]);
    assert!(!dir.path("x.png").exists());
}

/// `render` takes a glTF mesh (as Blender or three.js writes one, or `revolve mesh` itself): the vase written as
/// `.glb` and as `.gltf` renders to exactly the PNG its profile renders to; a mesh file is refused by `compare`,
/// and the revolution flags are refused with it.
#[test]
fn render_takes_a_gltf_mesh() {
    let dir = Dir::new("render-gltf");
    let vase = gallery("vase.txt");
    dir.run(&["mesh", &vase, "-o", "v.glb"]).ok();
    dir.run(&["mesh", &vase, "-o", "v w.gltf"]).ok();
    dir.run(&[
        "render", &vase, "-o", "p.png", "--width", "200", "--height", "200",
    ])
    .ok();
    for input in ["v.glb", "v w.gltf"] {
        dir.run(&[
            "render", input, "-o", "m.png", "--width", "200", "--height", "200",
        ])
        .ok();
        assert!(
            dir.read("m.png") == dir.read("p.png"),
            "{input} renders otherwise"
        );
    }
    dir.run(&["compare", "v.glb", "-o", "c.png"])
        .fails(&["v.glb", "no mesh file"]);
    dir.run(&["render", "v.glb", "--sweep", "90", "-o", "x.png"])
        .fails(&["--sweep", "drawn as it is"]);
}

/// The decoded 8-bit RGB pixels of a PNG file.
fn png_pixels(bytes: Vec<u8>) -> Vec<u8> {
    let mut reader = png::Decoder::new(std::io::Cursor::new(bytes))
        .read_info()
        .expect("a valid PNG");
    let mut buf = vec![0; reader.output_buffer_size().expect("a buffer size")];
    let info = reader.next_frame(&mut buf).expect("a frame");
    buf.truncate(info.buffer_size());
    buf
}

/// `--azimuth`, `--elevation`, `--distance` and `--view` aim the camera from the command line as the scene's
/// `[camera]` keys do (the same image either way), a preset equals its angles, a changed angle changes the
/// image, and a value out of range or an unknown view is refused naming the flag.
#[test]
fn camera_flags_aim_like_the_scene_keys() {
    let dir = Dir::new("camera-flags");
    let small = ["--width", "96", "--height", "96", "-q"];
    let render = |name: &str, extra: &[&str]| {
        let mut args = vec!["render", &*gallery("vase.txt").leak(), "-o", name];
        args.extend_from_slice(&small);
        args.extend_from_slice(extra);
        dir.run(&args).ok();
        png_pixels(dir.read(name))
    };
    let side = render("side.png", &["--view", "side"]);
    let angles = render("angles.png", &["--azimuth", "90", "--elevation", "0"]);
    assert_eq!(side, angles, "--view side is azimuth 90, elevation 0");
    let default = render("default.png", &[]);
    assert_ne!(
        side, default,
        "an aimed camera sees the vase from elsewhere"
    );
    dir.write(
        "aim.toml",
        "[camera]\nazimuth = -30\nelevation = 10\ndistance = 5\n",
    );
    let from_file = render("file.png", &["--scene", "aim.toml"]);
    let from_flags = render(
        "flags.png",
        &["--azimuth", "-30", "--elevation", "10", "--distance", "5"],
    );
    assert_eq!(from_file, from_flags, "flags and scene keys aim alike");
    // Farther away the vase covers fewer pixels of the same background.
    let bg = |p: &[u8]| p.chunks(3).filter(|c| *c == &p[..3]).count();
    let far = render(
        "far.png",
        &["--azimuth", "-30", "--elevation", "10", "--distance", "10"],
    );
    assert!(
        bg(&far) > bg(&from_flags),
        "distance 10 draws a smaller vase than 5"
    );
    // A value out of range is a refusal (exit 1); an unknown view a usage error (exit 2, as clap gives).
    for (flag, value, code, needle) in [
        ("--azimuth", "400", 1, "--azimuth: must be from -360"),
        ("--elevation", "90", 1, "--elevation: must be from -89.9"),
        ("--distance", "0", 1, "--distance: must be > 0"),
        ("--view", "diagonal", 2, "expected front, side, top or iso"),
    ] {
        dir.run(&["render", &gallery("vase.txt"), "-o", "bad.png", flag, value])
            .fails_with(code, &[needle]);
    }
    assert!(!dir.path("bad.png").exists());
}

/// `[image] samples` in a scene and `--samples` give the same anti-aliased image, which differs from one sample;
/// a count that is not a square grid is refused naming the flag or the key.
#[test]
fn samples_come_from_the_scene_or_the_flag() {
    let dir = Dir::new("samples-key");
    dir.write("aa.toml", "[image]\nwidth = 80\nheight = 80\nsamples = 4\n");
    dir.write("one.toml", "[image]\nwidth = 80\nheight = 80\n");
    let run = |name: &str, extra: &[&str]| {
        let mut args = vec!["render", &*gallery("pawn.txt").leak(), "-q", "-o", name];
        args.extend_from_slice(extra);
        dir.run(&args).ok();
        png_pixels(dir.read(name))
    };
    let key = run("key.png", &["--scene", "aa.toml"]);
    let flag = run("flag.png", &["--scene", "one.toml", "--samples", "4"]);
    let one = run("one.png", &["--scene", "one.toml"]);
    assert_eq!(key, flag);
    assert_ne!(key, one, "four samples smooth the silhouette");
    dir.run(&[
        "render",
        &gallery("pawn.txt"),
        "-o",
        "x.png",
        "--samples",
        "3",
    ])
    .fails(&["--samples: must be 1, 4, 9 or 16"]);
    dir.write("bad.toml", "[image]\nsamples = 5\n");
    dir.run(&[
        "render",
        &gallery("pawn.txt"),
        "-o",
        "x.png",
        "--scene",
        "bad.toml",
    ])
    .fails(&["bad.toml", "image.samples"]);
}
