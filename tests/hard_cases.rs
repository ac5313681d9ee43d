//! SPEC §9 hard cases for the geometry: each one named after its cause. Expected: finite output, unit
//! normals, a sound mesh, or a clear error — never a panic, NaN or silent garbage.

mod common;
use common::sound;

use glam::DVec2;
use revolve::{Estimator, Mesh, Profile, RevolveOptions, revolve};

fn all_estimators(prof: &Profile, base: RevolveOptions, what: &str) -> Vec<Mesh> {
    [Estimator::Forward, Estimator::Central, Estimator::Weighted]
        .into_iter()
        .flat_map(|e| [true, false].map(|uvs| (e, uvs)))
        .map(|(e, uvs)| {
            let (m, _) = revolve(prof, &base.with_estimator(e).with_uvs(uvs))
                .unwrap_or_else(|err| panic!("{what} {e}: {err}"));
            sound(&m, &format!("{what} {e} uvs={uvs}"));
            m
        })
        .collect()
}

#[test]
fn point_1e_300_from_the_axis_is_a_pole() {
    let p = Profile::parse("1e-300 -1\n0.7 -0.7\n1 0\n0.7 0.7\n1e-300 1\n").unwrap();
    let (m, rep) = revolve(&p, &RevolveOptions::default()).unwrap();
    assert_eq!(rep.snapped, 2);
    assert_eq!(rep.poles, 2);
    assert!(m.closed);
    m.check_closed_manifold().unwrap();
    all_estimators(
        &p,
        RevolveOptions::default().with_sweep(90.0),
        "1e-300 partial",
    );
}

#[test]
fn exact_and_near_duplicate_consecutive_points_are_merged() {
    let p = Profile::parse("0 0\n0 0\n1 0\n1 1e-12\n1 0.5\n1 0.5\n1 1\n0 1\n0 1\n").unwrap();
    let (_, rep) = revolve(&p, &RevolveOptions::default()).unwrap();
    assert_eq!(rep.merged, 4);
    all_estimators(&p, RevolveOptions::default(), "duplicates");
}

#[test]
fn three_collinear_points() {
    for text in [
        "1 0\n1 1\n1 2\n",
        "0 0\n1 0\n2 0\n2 1\n0 1\n",
        "0 0\n0.5 0.5\n1 1\n",
    ] {
        let p = Profile::parse(text).unwrap();
        all_estimators(&p, RevolveOptions::default(), text);
        all_estimators(
            &p,
            RevolveOptions::default().with_sweep(45.0).with_caps(true),
            text,
        );
    }
}

#[test]
fn three_points_only() {
    for text in [
        "0 0\n1 0.5\n0 1\n",
        "1 0\n2 1\n1 2\n",
        "closed\n1 0\n2 0\n1.5 1\n",
    ] {
        let p = Profile::parse(text).unwrap();
        for s in [3, 4, 64] {
            all_estimators(&p, RevolveOptions::default().with_segments(s), text);
        }
    }
}

#[test]
fn cusp_of_180_degrees_splits_into_opposite_normals() {
    // The profile goes up the wall, folds back down on itself at (1, 1) and out again.
    let p = Profile::parse("0 0\n1 0\n1 1\n1 0.5\n2 0.5\n2 2\n0 2\n").unwrap();
    let (m, rep) = revolve(&p, &RevolveOptions::default()).unwrap();
    assert!(rep.creases >= 1);
    assert!(
        m.positions
            .iter()
            .chain(&m.normals)
            .flatten()
            .all(|c| c.is_finite())
    );
    // With creases disabled the estimate at the fold falls back to a finite unit normal.
    let (m, _) = revolve(&p, &RevolveOptions::default().with_crease(180.0)).unwrap();
    assert!(
        m.problems(1e-6)
            .iter()
            .all(|e| !e.contains("length") && !e.contains("finite"))
    );
}

#[test]
fn closed_profile_touching_the_axis_pinches_without_zero_area_triangles() {
    // A circle of radius 1 centred at x = 1 touches the axis at its leftmost point.
    let n = 40;
    let pts: Vec<DVec2> = (0..n)
        .map(|k| {
            let t = std::f64::consts::TAU * k as f64 / n as f64;
            DVec2::new(if k == n / 2 { 0.0 } else { 1.0 + t.cos() }, t.sin())
        })
        .collect();
    let p = Profile::new(pts, true).unwrap();
    let (m, rep) = revolve(&p, &RevolveOptions::default()).unwrap();
    assert_eq!(rep.apexes, 1);
    sound(&m, "horn torus");
    all_estimators(
        &p,
        RevolveOptions::default().with_sweep(200.0),
        "horn torus partial",
    );
}

#[test]
fn coordinates_from_1e_minus_8_to_1e8_in_one_profile() {
    let p = Profile::parse("0 0\n1e-8 1e-8\n1e8 1\n1e8 1e8\n1e-8 1e8\n0 1.00000001e8\n").unwrap();
    for o in [
        RevolveOptions::default(),
        RevolveOptions::default().with_sweep(30.0),
    ] {
        let (m, rep) = revolve(&p, &o).unwrap();
        assert!(
            rep.merged + rep.snapped > 0,
            "the tiny points are below the tolerance of a 1e8 profile"
        );
        sound(&m, "1e-8..1e8");
    }
}

#[test]
fn a_million_points() {
    let n = 1_000_000;
    let pts: Vec<DVec2> = (0..n)
        .map(|k| {
            let t = k as f64 / (n - 1) as f64;
            DVec2::new(
                if k == 0 || k == n - 1 {
                    0.0
                } else {
                    (std::f64::consts::PI * t).sin()
                },
                t,
            )
        })
        .collect();
    let p = Profile::new(pts, false).unwrap();
    let (m, rep) = revolve(
        &p,
        &RevolveOptions::default().with_segments(3).with_uvs(false),
    )
    .unwrap();
    assert_eq!(rep.merged, 0);
    assert!(m.closed);
    assert!(
        m.positions
            .iter()
            .chain(&m.normals)
            .flatten()
            .all(|c| c.is_finite())
    );
    assert_eq!(m.triangle_count(), 2 * 3 * (n - 3) + 2 * 3);
}

#[test]
fn spacing_ratio_of_a_million_between_neighbours() {
    let p = Profile::parse("0 0\n1 0\n1 1e-6\n1 1\n1.000001 1.000001\n0.5 2\n0 2\n").unwrap();
    all_estimators(&p, RevolveOptions::default(), "ratio 1e6");
    // With creases disabled a vertex at the sharp rim cannot face both of its faces (that is what
    // splitting is for), but everything stays finite and unit length.
    for e in [Estimator::Forward, Estimator::Central, Estimator::Weighted] {
        let o = RevolveOptions::default()
            .with_crease(180.0)
            .with_sweep(10.0)
            .with_estimator(e);
        let (m, _) = revolve(&p, &o).unwrap();
        let bad: Vec<String> = m
            .problems(1e-6)
            .into_iter()
            .filter(|e| !e.contains("outer side"))
            .collect();
        assert!(bad.is_empty(), "{e}: {bad:?}");
    }
}

#[test]
fn three_and_a_hundred_thousand_segments() {
    let p = Profile::parse("0 0\n1 0.2\n1 1\n0 1.2\n").unwrap();
    let (m, _) = revolve(&p, &RevolveOptions::default().with_segments(3)).unwrap();
    sound(&m, "S=3");
    let (m, rep) = revolve(&p, &RevolveOptions::default().with_segments(100_000)).unwrap();
    sound(&m, "S=1e5");
    assert_eq!(rep.degenerate_dropped, 0);
}

#[test]
fn sweeps_of_1_and_359_999_degrees() {
    for sweep in [1.0, 359.999, 1e-3] {
        for p in [
            Profile::parse("0 0\n1 0.2\n1 1\n0 1.2\n").unwrap(),
            Profile::parse("closed\n2 0\n3 0\n2.5 1\n").unwrap(),
        ] {
            let (m, rep) = revolve(&p, &RevolveOptions::default().with_sweep(sweep)).unwrap();
            assert!(rep.cut_faces);
            sound(&m, &format!("sweep {sweep}"));
            m.check_closed_manifold().unwrap();
        }
    }
}

#[test]
fn tiny_sweep_with_huge_segment_count_drops_only_f32_degenerate_triangles() {
    // 1e5 segments over 0.001° at 45° puts neighbouring ring vertices closer than f32 can tell apart.
    let p = Profile::parse("1 0\n1 1\n").unwrap();
    let o = RevolveOptions::default()
        .with_segments(100_000)
        .with_sweep(1e-3)
        .with_start(45.0);
    let (m, rep) = revolve(&p, &o).unwrap();
    assert!(rep.degenerate_dropped > 0);
    assert!(m.problems(1e-6).iter().all(|e| !e.contains("zero area")));
}

#[test]
fn profile_entirely_on_the_axis_is_an_error_or_empty_not_a_panic() {
    let p = Profile::parse("0 0\n0 1\n").unwrap();
    match revolve(&p, &RevolveOptions::default()) {
        Ok((m, _)) => assert_eq!(m.triangle_count(), 0),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

/// A profile sampled to turn by exactly the crease angle at every point decides the same way at every point:
/// rounding of the computed turn (about 1e-15) must not split some points and not others.
#[test]
fn turn_equal_to_the_crease_angle_decides_alike_at_every_point() {
    // A 12-point torus turns by 30° at every point: it split 7 of its 12 points at the default 30°. Now none
    // splits, at 30° (the turn equals the crease angle) or below it (every turn is alike: a smooth curve's
    // sampling, not a corner). (`analytic` measures the exact curve's turn, zero on a torus.)
    let torus = revolve::Shape::parse("torus").unwrap().profile(12);
    for estimator in [Estimator::Forward, Estimator::Central, Estimator::Weighted] {
        let opts = RevolveOptions::default()
            .with_segments(12)
            .with_estimator(estimator);
        assert_eq!(
            revolve(&torus, &opts).unwrap().1.creases,
            0,
            "{estimator:?} at 30°"
        );
        let below = opts.with_crease(29.999);
        assert_eq!(
            revolve(&torus, &below).unwrap().1.creases,
            0,
            "{estimator:?} at 29.999°"
        );
    }
    // Regular polygons with N sides turn by exactly 360°/N, past the 60° that makes any turn a corner: at a
    // crease angle of 360°/N none splits, just below it every corner does.
    for n in [3usize, 4, 5] {
        let pts: Vec<DVec2> = (0..n)
            .map(|k| {
                let t = std::f64::consts::TAU * k as f64 / n as f64;
                DVec2::new(2.0 + t.cos(), t.sin())
            })
            .collect();
        let prof = Profile::new(pts, true).unwrap();
        let step = 360.0 / n as f64;
        let opts = RevolveOptions::default().with_segments(8).with_crease(step);
        assert_eq!(
            revolve(&prof, &opts).unwrap().1.creases,
            0,
            "{n}-gon at {step}°"
        );
        let split = opts.with_crease(step * (1.0 - 1e-6));
        assert_eq!(
            revolve(&prof, &split).unwrap().1.creases,
            n,
            "{n}-gon just below"
        );
    }
    // Four corners of exactly 45°, each beside a straight run, in mirror-image pairs: all split or none.
    let h = std::f64::consts::FRAC_1_SQRT_2;
    let prof = Profile::new(
        vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(2.0 + h, h),
            DVec2::new(2.0 + h, h + 0.5),
            DVec2::new(2.0 + h, h + 1.0),
            DVec2::new(2.0, 2.0 * h + 1.0),
            DVec2::new(1.0, 2.0 * h + 1.0),
            DVec2::new(0.0, 2.0 * h + 1.0),
        ],
        false,
    )
    .unwrap();
    let opts = RevolveOptions::default().with_segments(8).with_crease(45.0);
    let at = revolve(&prof, &opts).unwrap().1.creases;
    let below = revolve(&prof, &opts.with_crease(44.999)).unwrap().1.creases;
    assert_eq!(
        (at, below),
        (0, 4),
        "45° corners at a 45° and a 44.999° crease angle"
    );
}

/// An end segment that meets the axis at exactly the crease angle from a right angle is a smooth pole at both
/// ends of a symmetric profile (or an apex at both), never one of each.
#[test]
fn pole_at_exactly_the_crease_angle_decides_alike_at_both_ends() {
    for crease in [10.0f64, 30.0, 45.0, 60.0] {
        let h = crease.to_radians().tan();
        let prof = Profile::new(
            vec![
                DVec2::new(0.0, 0.0),
                DVec2::new(1.0, h),
                DVec2::new(1.0, h + 1.0),
                DVec2::new(0.0, 2.0 * h + 1.0),
            ],
            false,
        )
        .unwrap();
        let opts = RevolveOptions::default()
            .with_segments(16)
            .with_crease(crease);
        let (mesh, at) = revolve(&prof, &opts).unwrap();
        sound(&mesh, "pole at the crease angle");
        assert_eq!((at.poles, at.apexes), (2, 0), "crease {crease}°");
        let (_, below) = revolve(&prof, &opts.with_crease(crease * (1.0 - 1e-6))).unwrap();
        assert_eq!((below.poles, below.apexes), (0, 2), "just below {crease}°");
    }
}

/// The crease rule tells a corner from the coarse sampling of a smooth curve: a sphere or ellipse sampled with a
/// few points turns by more than 30° at every point, alike, and stays smooth (its central-difference normals are
/// then exact on the circle); a cylinder's or cone's rim, a chamfer's two turns and a square's right angles stand
/// next to straighter runs, or past 60°, and split.
#[test]
fn coarse_smooth_curves_stay_smooth_and_corners_split() {
    use revolve::Shape;
    let creases = |p: &Profile| {
        revolve(p, &RevolveOptions::default().with_segments(16))
            .unwrap()
            .1
            .creases
    };
    // Coarse round shapes: 45° turns (sphere, 5 points), 36° (7-point half circle has 30°: use 6 points).
    for (spec, n) in [("sphere", 5), ("sphere", 6), ("ellipsoid:a=1,b=0.8", 7)] {
        let p = Shape::parse(spec).unwrap().profile(n);
        assert_eq!(creases(&p), 0, "{spec} with {n} points");
    }
    // Smooth, so the normals follow the circle: central differences are exact on it.
    let surface = revolve::exact::ExactSurface::new(Shape::Sphere { radius: 1.0 });
    let coarse = Shape::Sphere { radius: 1.0 }.profile(5);
    let (mesh, _) = revolve(&coarse, &RevolveOptions::default().with_segments(16)).unwrap();
    let e = revolve::metrics::normal_error(&mesh, &surface);
    assert!(e.max_deg < 1e-3, "{e:?}");
    // Corners split: the cylinder's two rims, the cone's base rim.
    let cyl = Shape::parse("cylinder").unwrap().profile(16);
    assert_eq!(creases(&cyl), 2);
    let cone = Shape::parse("cone").unwrap().profile(16);
    assert_eq!(creases(&cone), 1);
    // A chamfer: two 45° turns, each beside a straight run (the top rim's 90° splits too).
    let chamfer = Profile::parse("0 0\n0.5 0\n0.9 0\n1 0.1\n1 0.5\n1 1\n0 1\n").unwrap();
    assert_eq!(creases(&chamfer), 3);
    // A square ring: four 90° turns side by side, past 60°.
    let square = Profile::parse("1 0\n2 0\n2 1\n1 1\nclosed\n").unwrap();
    assert_eq!(creases(&square), 4);
    // The gallery keeps every corner it had: the goblet's 15 and the candlestick's 11.
    for (name, want) in [("goblet.txt", 15), ("candlestick.txt", 11), ("pawn.txt", 9)] {
        let path = format!("{}/profiles/{name}", env!("CARGO_MANIFEST_DIR"));
        let p = revolve::Profile::load(std::path::Path::new(&path)).unwrap();
        assert_eq!(creases(&p), want, "{name}");
    }
}

/// The start cut face's outline (its normal is exactly +z at θ = 0; the end face's, at 180°, has an x of
/// `-sin π`), which is the kept profile.
fn start_face_outline(m: &Mesh) -> Vec<DVec2> {
    let mut pts: Vec<DVec2> = m
        .positions
        .iter()
        .zip(&m.normals)
        .filter(|(p, n)| p[2] == 0.0 && **n == [0.0, 0.0, 1.0] && p[0] >= 0.0)
        .map(|(p, _)| DVec2::new(f64::from(p[0]), f64::from(p[1])))
        .collect();
    pts.dedup();
    pts
}

fn to_polyline(p: DVec2, line: &[DVec2]) -> f64 {
    line.windows(2)
        .map(|w| {
            let ab = w[1] - w[0];
            let t = ((p - w[0]).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
            (w[0] + ab * t - p).length()
        })
        .fold(f64::INFINITY, f64::min)
}

#[test]
fn dense_partial_sweeps_are_simplified_to_what_f32_cut_faces_resolve() {
    // A 10⁶-point half circle: no triangulation of it survives f32 (its ears sag 1e-12), so the profile is
    // simplified; every dropped point lies within the reported distance of the kept outline, the mesh is a
    // sound closed solid, and the kept points' normals are the dense profile's (exact to rounding).
    let shape = revolve::Shape::parse("sphere").unwrap();
    let n = 1_000_000;
    let prof = shape.profile(n);
    for uvs in [true, false] {
        let opts = RevolveOptions::default()
            .with_segments(8)
            .with_sweep(180.0)
            .with_uvs(uvs);
        let (m, rep) = revolve(&prof, &opts).unwrap();
        sound(&m, "dense sphere");
        assert!(m.closed);
        assert!(rep.simplified > n - 2000, "{rep}");
        let d = rep.simplify_distance;
        assert!(
            d > 0.0 && d <= 64.0 * 4f64.powi(3) * f64::from(f32::EPSILON),
            "{d}"
        );
        let kept = start_face_outline(&m);
        assert_eq!(kept.len(), n - rep.simplified, "{rep}");
        // f32 storage adds at most an f32 step to the distance.
        let slack = d + 2.0 * f64::from(f32::EPSILON);
        for p in prof.points().iter().step_by(97) {
            let e = to_polyline(*p, &kept);
            assert!(e <= slack, "{p}: {e} from the kept outline, bound {slack}");
        }
        // Sphere normals are the positions: the kept rings' normals stay exact.
        for (p, nrm) in m.positions.iter().zip(&m.normals) {
            if nrm[2] == 1.0 || nrm[2] == -1.0 || p[1].abs() == 1.0 {
                continue;
            }
            let dot: f64 = (0..3).map(|k| f64::from(p[k]) * f64::from(nrm[k])).sum();
            assert!(dot > 1.0 - 1e-6, "{p:?} {nrm:?}");
        }
    }
}

#[test]
fn dense_closed_and_creased_profiles_keep_their_corners_when_simplified() {
    // A closed profile (a torus' tube) and a creased one (a cylinder: rims at the corners) simplify to
    // what f32 resolves and keep every crease.
    for (spec, caps) in [("torus", false), ("cylinder", false), ("cone", false)] {
        let shape = revolve::Shape::parse(spec).unwrap();
        let coarse = revolve(
            &shape.profile(64),
            &RevolveOptions::default().with_sweep(270.0).with_caps(caps),
        )
        .unwrap()
        .1;
        let (m, rep) = revolve(
            &shape.profile(200_000),
            &RevolveOptions::default().with_sweep(270.0).with_caps(caps),
        )
        .unwrap_or_else(|e| panic!("{spec}: {e}"));
        sound(&m, spec);
        assert!(m.closed, "{spec}");
        assert!(rep.simplified > 0, "{spec}: {rep}");
        assert_eq!(rep.creases, coarse.creases, "{spec}: {rep} vs {coarse}");
        assert_eq!(
            rep.poles + rep.apexes,
            coarse.poles + coarse.apexes,
            "{spec}"
        );
    }
}

#[test]
fn outlines_that_f32_resolves_are_not_simplified() {
    // 4 000 points of a unit half circle: the plain triangulation survives f32, so nothing is dropped.
    let prof = revolve::Shape::parse("sphere").unwrap().profile(4000);
    let (m, rep) = revolve(
        &prof,
        &RevolveOptions::default().with_segments(8).with_sweep(180.0),
    )
    .unwrap();
    assert_eq!(rep.simplified, 0);
    assert_eq!(start_face_outline(&m).len(), 4000);
}

/// The smooth normals three.js's `LatheGeometry` gives a profile: the sum of the two neighbouring segments'
/// unnormalised normals (length-weighted) inside, the one segment's normal at each end.
fn three_js_normals(pts: &[DVec2]) -> Vec<DVec2> {
    let seg = |i: usize| {
        let d = pts[i + 1] - pts[i];
        DVec2::new(d.y, -d.x)
    };
    let n = pts.len();
    (0..n)
        .map(|j| match j {
            0 => seg(0),
            _ if j == n - 1 => seg(n - 2),
            _ => seg(j - 1) + seg(j),
        })
        .map(|v| v.normalize())
        .collect()
}

#[test]
fn a_coarse_vase_that_turns_past_30_degrees_stays_smooth_like_three_js() {
    // A baluster vase wall r(y) = 0.25 + 0.12 sin(2πy / 0.5), y in [0, 1.2], sampled at 32 points: where it
    // bends most it turns by up to 39° per point (7 points past the 30° crease angle), yet it is smooth. The
    // exact outward normal is (1, −r'(y)) normalised. The default crease rule must split none of it, and its
    // normals must be at least as close to the exact ones as three.js's smooth lathe normals.
    let k = 2.0 * std::f64::consts::PI / 0.5;
    let r = |y: f64| 0.25 + 0.12 * (k * y).sin();
    let dr = |y: f64| 0.12 * k * (k * y).cos();
    let n = 32;
    let pts: Vec<DVec2> = (0..n)
        .map(|i| {
            let y = 1.2 * i as f64 / (n - 1) as f64;
            DVec2::new(r(y), y)
        })
        .collect();
    let turns = (1..n - 1)
        .filter(|&i| {
            let (a, b) = (pts[i] - pts[i - 1], pts[i + 1] - pts[i]);
            a.angle_to(b).abs().to_degrees() > 30.0
        })
        .count();
    assert!(
        turns >= 4,
        "the profile should turn past 30° at several points: {turns}"
    );
    let exact: Vec<DVec2> = pts
        .iter()
        .map(|p| DVec2::new(1.0, -dr(p.y)).normalize())
        .collect();
    let angle = |a: DVec2, b: DVec2| a.angle_to(b).abs().to_degrees();
    let three = three_js_normals(&pts);
    let three_worst = (0..n)
        .map(|i| angle(three[i], exact[i]))
        .fold(0.0, f64::max);

    let prof = Profile::new(pts.clone(), false).unwrap();
    let (m, rep) = revolve(&prof, &RevolveOptions::default().with_segments(8)).unwrap();
    assert_eq!(rep.creases, 0, "{rep}");
    // The θ = 0 column: vertices with z = 0 and x > 0, normals (nx, ny).
    let mut worst = 0.0f64;
    for (p, nrm) in m.positions.iter().zip(&m.normals) {
        if p[2] != 0.0 || p[0] <= 0.0 {
            continue;
        }
        let i = pts
            .iter()
            .position(|q| (q.y as f32) == p[1])
            .expect("a profile point");
        let ours = DVec2::new(f64::from(nrm[0]), f64::from(nrm[1]));
        worst = worst.max(angle(ours, exact[i]));
    }
    eprintln!("ours {worst:.2}° from the exact normals, three.js {three_worst:.2}°");
    assert!(
        worst <= three_worst + 1e-3,
        "ours {worst:.2}° from the exact normals, three.js {three_worst:.2}°"
    );
}
