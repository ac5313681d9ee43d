//! What `--tolerance` and `--max-normal-error` promise, measured independently of the formulas that choose the
//! counts (`revolve::tolerance`): the chord error and the faceted normal error are measured on the real mesh
//! (its f32 positions read back in f64) with brute-force geometry written here, the profile error of a built-in
//! shape against closed forms and a dense sampling of the exact curve, and the binary's output against the exact
//! surface (`revolve::exact`). Every bound is checked from both sides: the chosen count meets it and one fewer
//! does not.

use std::f64::consts::{PI, TAU};
use std::fs;

use glam::{DVec2, DVec3};
use revolve::exact::ExactSurface;
use revolve::tolerance::{self, Outline};
use revolve::{Mesh, Profile, RevolveOptions, RevolveReport, Shape, revolve};

mod common;
use common::{Dir, number_before, read_obj_file};

/// The analytic shapes, by the names `Shape::parse` and the CLI's `@shape` take.
const SHAPES: [&str; 5] = ["sphere", "ellipsoid", "torus", "cylinder", "cone"];

/// Profile points of the shapes in the mesh measurements (a fixed count, so only the segments are chosen).
const POINTS: usize = 48;

/// The chord tolerances asked for, in the shapes' units (the shapes are about 1 in size).
const TOLERANCES: [f64; 5] = [1e-1, 1e-2, 1e-3, 1e-4, 1e-5];

/// The normal-error bounds asked for, in degrees.
const ANGLES_DEG: [f64; 5] = [20.0, 10.0, 5.0, 1.0, 0.5];

/// The largest rounding of a value to f32, relative to its magnitude: half an ulp, 2⁻²⁴.
const F32_STEP: f64 = 1.0 / 16_777_216.0;

// ---------------------------------------------------------------------------------------------------------
// Independent geometry: nothing here calls `revolve::tolerance`.

fn shape(name: &str) -> Shape {
    Shape::parse(name).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Vertex `i` of `mesh` in f64.
fn pos(mesh: &Mesh, i: u32) -> DVec3 {
    DVec3::from(mesh.positions[i as usize].map(f64::from))
}

/// Azimuth about +y in the crate's convention `R_y(θ)·(x, y, 0) = (x cos θ, y, −x sin θ)`.
fn azimuth(p: DVec3) -> f64 {
    (-p.z).atan2(p.x)
}

/// `R_y(θ)·v`, the rotation about +y that adds `θ` to the azimuth.
fn rotate_y(v: DVec3, theta: f64) -> DVec3 {
    let (s, c) = theta.sin_cos();
    DVec3::new(v.x * c + v.z * s, v.y, -v.x * s + v.z * c)
}

/// The point's place in the meridian half-plane: `(ρ, y)`, `ρ` the distance from the axis.
fn meridian(p: DVec3) -> DVec2 {
    DVec2::new(p.x.hypot(p.z), p.y)
}

/// Angle between two vectors, accurate for small angles too.
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// Distance from `q` to the segment `a`–`b`.
fn segment_distance(q: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((q - a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    q.distance(a + t * d)
}

/// A profile polyline in the meridian half-plane.
struct Polyline {
    points: Vec<DVec2>,
    closed: bool,
}

impl Polyline {
    fn of(profile: &Profile) -> Polyline {
        Polyline {
            points: profile.points().to_vec(),
            closed: profile.is_closed(),
        }
    }

    /// Distance from `q` to the polyline: brute force over every segment.
    fn distance(&self, q: DVec2) -> f64 {
        let n = self.points.len();
        let segments = if self.closed { n } else { n - 1 };
        (0..segments)
            .map(|k| segment_distance(q, self.points[k], self.points[(k + 1) % n]))
            .fold(f64::INFINITY, f64::min)
    }

    /// Distance of a mesh point from the surface of revolution of the polyline (the distance in the
    /// meridian half-plane is the distance in space, the surface being symmetric about the axis).
    fn surface_distance(&self, p: DVec3) -> f64 {
        self.distance(meridian(p))
    }
}

/// The triangles of the first wedge (centroid azimuth in `[0, 2π/S)`, the sweep starting at 0): by rotational
/// symmetry every wedge is the same up to f32 rounding, so measuring one keeps the debug-mode runtime low.
/// Checks that the wedges partition the mesh (each holds `1/S` of the triangles).
fn first_wedge(mesh: &Mesh, segments: u32) -> Vec<[DVec3; 3]> {
    let wedge = TAU / f64::from(segments);
    let tris: Vec<[DVec3; 3]> = (0..mesh.triangle_count())
        .map(|t| mesh.triangle(t).map(|i| pos(mesh, i)))
        .filter(|c| azimuth((c[0] + c[1] + c[2]) / 3.0).rem_euclid(TAU) < wedge)
        .collect();
    assert_eq!(
        tris.len() * segments as usize,
        mesh.triangle_count(),
        "the first of {segments} wedges holds 1/{segments} of the triangles"
    );
    tris
}

/// Largest coordinate magnitude of the mesh, the scale of its f32 rounding.
fn max_coord(mesh: &Mesh) -> f64 {
    mesh.positions
        .iter()
        .flatten()
        .fold(0.0f64, |m, &c| m.max(f64::from(c).abs()))
}

/// The segment where the triangle meets the plane through the axis at azimuth `phi` (the triangle's corners
/// on the axis lie in every such plane), or `None` if it does not cross it.
fn meridian_cut(tri: &[DVec3; 3], phi: f64) -> Option<(DVec3, DVec3)> {
    // The plane's normal: perpendicular to +y and to the direction (cos φ, 0, −sin φ) of azimuth φ.
    let w = DVec3::new(phi.sin(), 0.0, phi.cos());
    let s = tri.map(|p| p.dot(w));
    let mut hits: Vec<DVec3> = Vec::new();
    for i in 0..3 {
        let j = (i + 1) % 3;
        if s[i] == 0.0 {
            hits.push(tri[i]);
        } else if s[i] * s[j] < 0.0 {
            hits.push(tri[i].lerp(tri[j], s[i] / (s[i] - s[j])));
        }
    }
    let mut best: Option<(DVec3, DVec3)> = None;
    for a in &hits {
        for b in &hits {
            if best.is_none_or(|(p, q)| a.distance(*b) > p.distance(q)) {
                best = Some((*a, *b));
            }
        }
    }
    best.filter(|(a, b)| a != b)
}

/// The largest distance from the polyline's surface of revolution over points of the triangles: a numerical
/// maximisation independent of where the crate's formula looks. Each triangle is sampled at
/// - its three edge midpoints;
/// - a barycentric grid (spacing 1/6 of each edge);
/// - its cut by the meridian plane halfway between its corners' azimuths (the wedge's middle plane, where
///   the facet lies deepest inside the ring: a chord sags most at its middle), 33 points along it, and the
///   best of them refined by golden-section search between its neighbours.
///
/// Every point measured lies on the mesh, so the result never exceeds the mesh's true largest distance (up to
/// f32 rounding); the refinement makes it reach that maximum wherever it lies in a wedge's middle plane.
fn chord_measured(tris: &[[DVec3; 3]], line: &Polyline) -> f64 {
    let d = |p: DVec3| line.surface_distance(p);
    let mut worst = 0.0f64;
    for tri in tris {
        let [a, b, c] = *tri;
        for m in [(a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0] {
            worst = worst.max(d(m));
        }
        const GRID: usize = 6;
        for i in 0..=GRID {
            for j in 0..=GRID - i {
                let (u, v) = (i as f64 / GRID as f64, j as f64 / GRID as f64);
                worst = worst.max(d(a + u * (b - a) + v * (c - a)));
            }
        }
        let off_axis: Vec<f64> = tri
            .iter()
            .filter(|p| meridian(**p).x > 0.0)
            .map(|p| azimuth(*p))
            .collect();
        let lo = off_axis.iter().copied().fold(f64::INFINITY, f64::min);
        let hi = off_axis.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        let Some((p, q)) = meridian_cut(tri, 0.5 * (lo + hi)) else {
            continue;
        };
        let at = |t: f64| d(p.lerp(q, t));
        const ALONG: usize = 32;
        let samples: Vec<f64> = (0..=ALONG).map(|k| at(k as f64 / ALONG as f64)).collect();
        let (best, _) =
            samples
                .iter()
                .enumerate()
                .fold((0, f64::NEG_INFINITY), |(bk, bv), (k, &v)| {
                    if v > bv { (k, v) } else { (bk, bv) }
                });
        worst = worst.max(samples[best]);
        // Golden-section search for the largest value between the best sample's neighbours.
        let (mut x0, mut x1) = (
            best.saturating_sub(1) as f64 / ALONG as f64,
            (best + 1).min(ALONG) as f64 / ALONG as f64,
        );
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..40 {
            let (l, r) = (x1 - g * (x1 - x0), x0 + g * (x1 - x0));
            let (fl, fr) = (at(l), at(r));
            worst = worst.max(fl).max(fr);
            if fl > fr {
                x1 = r;
            } else {
                x0 = l;
            }
        }
    }
    worst
}

/// Per triangle: the largest angle between its face normal (the cross product of its f64 edges) and the
/// normal of the surface of revolution through the face at each of its corners off the axis, and the f32
/// slack of that angle. The surface's normal at a corner is the face normal turned about the axis to the
/// corner's azimuth: by the corner's azimuth minus the face normal's, taken modulo 180° (a face whose normal
/// points toward the axis, as on a torus's inner side, has its normal's azimuth half a turn from its corners').
/// Zero-area triangles are skipped.
///
/// The slack: each f32 coordinate is within `F32_STEP·max|coord|` of its f64 value, so each corner moves by
/// at most `δ = √3·F32_STEP·max|coord|`; moving one corner by `δ` turns the face normal by at most `δ/h`
/// (`h` the triangle's smallest altitude) and a corner's azimuth by `δ/ρ` (`ρ` its distance from the axis).
/// `4·(3δ/h + δ/ρ)` bounds the rounding of the measured angle with a margin of 4.
fn normal_angles(tris: &[[DVec3; 3]], scale: f64) -> Vec<(f64, f64)> {
    let delta = 3f64.sqrt() * F32_STEP * scale;
    tris.iter()
        .filter_map(|tri| {
            let [a, b, c] = *tri;
            let cross = (b - a).cross(c - a);
            let twice_area = cross.length();
            if twice_area == 0.0 {
                return None;
            }
            let f = cross / twice_area;
            let longest = (b - a).length().max((c - b).length()).max((a - c).length());
            let h = twice_area / longest;
            let face_azimuth = azimuth(f);
            let mut worst = (0.0f64, 0.0f64);
            for p in tri {
                let rho = meridian(*p).x;
                if rho == 0.0 {
                    continue; // on the axis: no azimuth
                }
                let turn = azimuth(*p) - face_azimuth;
                let turn = turn - PI * (turn / PI).round();
                let angle = angle_between(f, rotate_y(f, turn));
                if angle > worst.0 {
                    worst = (angle, 4.0 * (3.0 * delta / h + delta / rho));
                }
            }
            Some(worst)
        })
        .collect()
}

/// Revolves `profile` with `opts`; the profile must come through unmerged and unsnapped, so that the polyline
/// the measurements use is the one the mesh revolves.
fn revolved(profile: &Profile, opts: &RevolveOptions) -> (Mesh, RevolveReport) {
    let (mesh, report) = revolve(profile, opts).expect("revolve");
    assert_eq!((report.merged, report.snapped), (0, 0), "{report:?}");
    (mesh, report)
}

// ---------------------------------------------------------------------------------------------------------
// 1. Chord error.

#[test]
fn chord_error_measured_on_the_mesh_meets_the_tolerance_and_one_segment_fewer_does_not() {
    let mut failures = Vec::new();
    for name in SHAPES {
        let profile = shape(name).profile(POINTS);
        let line = Polyline::of(&profile);
        for t in TOLERANCES {
            let (mesh, report) = revolved(&profile, &RevolveOptions::default().with_tolerance(t));
            let s = report.segments;
            assert!(report.segments_chosen);
            // Slack: every measured point is a convex combination of f32 corners, each within √3 f32 steps of
            // the f64 position it rounds (F32_STEP·max|coord| per coordinate), and the distance to the surface
            // is 1-Lipschitz: 4 steps of the largest coordinate bound the rounding of the measurement.
            let slack = 4.0 * F32_STEP * max_coord(&mesh);
            let measured = chord_measured(&first_wedge(&mesh, s), &line);
            if measured > t + slack {
                failures.push(format!(
                    "{name} T={t:e}: {s} segments measure {measured:e} > T + {slack:e}"
                ));
            }
            if s > 3 {
                let opts = RevolveOptions::default().with_segments(s - 1);
                let (fewer, _) = revolved(&profile, &opts);
                let measured_fewer = chord_measured(&first_wedge(&fewer, s - 1), &line);
                if measured_fewer <= t - slack {
                    failures.push(format!(
                        "{name} T={t:e}: {} segments already measure {measured_fewer:e} <= T − {slack:e}",
                        s - 1
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_cylinders_chord_error_is_the_ring_sagitta() {
    // The widest strip runs parallel to the axis, at the full radius: the facet's middle is pulled in by
    // r·(1 − cos(π/S)). The reference is written as 2r·sin²(π/(2S)) (no cancellation); the formula subtracts
    // r·cos β from r, which loses about 1e-16 absolutely, under 1e-12 of the sagitta for S ≤ 64.
    let Shape::Cylinder { radius, .. } = shape("cylinder") else {
        unreachable!()
    };
    let profile = shape("cylinder").profile(POINTS);
    let outline = Outline {
        points: profile.points(),
        closed: false,
    };
    for s in [3u64, 4, 5, 7, 8, 16, 33, 64] {
        let expected = 2.0 * radius * (PI / (2.0 * s as f64)).sin().powi(2);
        let got = tolerance::chord_error(outline, 360.0, s);
        assert!(
            (got - expected).abs() <= 1e-12 * expected,
            "S={s}: chord error {got:e}, r(1 − cos(π/S)) = {expected:e}"
        );
    }
}

// ---------------------------------------------------------------------------------------------------------
// 2. Faceted normal error.

/// The largest of the per-triangle angles less their slack, and plus it.
fn normal_error_bounds(mesh: &Mesh, segments: u32) -> (f64, f64) {
    normal_angles(&first_wedge(mesh, segments), max_coord(mesh))
        .into_iter()
        .fold((0.0f64, 0.0f64), |(lo, hi), (a, slack)| {
            (lo.max(a - slack), hi.max(a + slack))
        })
}

#[test]
fn faceted_normal_error_measured_on_the_mesh_meets_the_bound_and_one_segment_fewer_does_not() {
    let mut failures = Vec::new();
    for name in SHAPES {
        let profile = shape(name).profile(POINTS);
        for deg in ANGLES_DEG {
            let bound = deg.to_radians();
            let opts = RevolveOptions::default().with_max_normal_error(deg);
            let (mesh, report) = revolved(&profile, &opts);
            let s = report.segments;
            // Every triangle within the bound, up to its own f32 slack (see `normal_angles`).
            let (lo, _) = normal_error_bounds(&mesh, s);
            if lo > bound {
                failures.push(format!(
                    "{name} {deg}°: {s} segments measure {}° (less the slack) > {deg}°",
                    lo.to_degrees()
                ));
            }
            if s > 3 {
                let (fewer, _) =
                    revolved(&profile, &RevolveOptions::default().with_segments(s - 1));
                // Some triangle beyond the bound, up to its slack (a bound met exactly by S − 1, as a
                // cylinder's 180°/S is, still counts: the search promises the smallest count, not a margin).
                let (_, hi) = normal_error_bounds(&fewer, s - 1);
                if hi <= bound {
                    failures.push(format!(
                        "{name} {deg}°: {} segments already measure {}° (plus the slack) <= {deg}°",
                        s - 1,
                        hi.to_degrees()
                    ));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_chord_error_is_the_meshs_largest_distance() {
    // The formula against the mesh, both ways, over coarse to fine segment counts: it must neither promise
    // less than the mesh's distance (the mesh would exceed a tolerance) nor more (the count would not be the
    // smallest). Slack as above. The torus starts at 5 segments: at 4 its quads are pulled in past the tube's
    // centre (1.3·(1 − cos 45°) > 0.3), where the formula is documented to come out low.
    let mut failures = Vec::new();
    for name in SHAPES {
        let profile = shape(name).profile(POINTS);
        let line = Polyline::of(&profile);
        let outline = Outline {
            points: profile.points(),
            closed: profile.is_closed(),
        };
        let from = if name == "torus" { 5 } else { 3 };
        for s in [3u32, 4, 5, 8, 15, 47, 149, 469]
            .into_iter()
            .filter(|&s| s >= from)
        {
            let (mesh, _) = revolved(&profile, &RevolveOptions::default().with_segments(s));
            let slack = 4.0 * F32_STEP * max_coord(&mesh);
            let measured = chord_measured(&first_wedge(&mesh, s), &line);
            let formula = tolerance::chord_error(outline, 360.0, u64::from(s));
            if (measured - formula).abs() > slack {
                failures.push(format!(
                    "{name} S={s}: chord_error {formula:e}, the mesh measures {measured:e} (slack {slack:e})"
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn a_cylinders_normal_error_is_half_the_wedge_down_to_tiny_bounds() {
    // Its side runs parallel to the axis: the face normal and the surface's normal at the quad's sides are the
    // side's normal turned by ±β = ±180°/S, so the error is exactly β (to rounding: 1e-12 relative) and a bound
    // D needs ⌈180/D⌉ segments, down to bounds near the 10000000-segment limit, where β ≈ 3e-7 rad (an
    // `acos(cos β)` keeps only half of the digits there). Bounds that divide 180° are avoided: met exactly, they
    // could go either way by a rounding.
    let profile = shape("cylinder").profile(POINTS);
    let outline = Outline {
        points: profile.points(),
        closed: false,
    };
    for s in [3u64, 8, 64, 1000, 1_000_000, 9_000_000] {
        let got = tolerance::faceted_normal_error(outline, 360.0, s);
        let expected = PI / s as f64;
        assert!(
            (got - expected).abs() <= 1e-12 * expected,
            "S={s}: {got} rad, expected {expected}"
        );
    }
    for deg in [25.0, 7.0, 0.35, 1.1e-4, 3.3e-5, 2.1e-5] {
        let got = tolerance::segments_for_normal_error(outline, 360.0, deg, 10_000_000).unwrap();
        assert_eq!(f64::from(got), (180.0 / deg).ceil(), "{deg}°");
    }
}

// ---------------------------------------------------------------------------------------------------------
// 3. The profile points of a built-in shape.

/// A sphere's profile error with `n` points: the sagitta `r·(1 − cos(π/(2(n − 1))))` of an interval of
/// `π/(n − 1)` (written `2r·sin²(·/2)`, free of cancellation).
fn sphere_sagitta(r: f64, n: usize) -> f64 {
    2.0 * r * (PI / (4.0 * (n - 1) as f64)).sin().powi(2)
}

/// A torus's profile error with `n` points around its tube of radius `r`: `r·(1 − cos(π/n))`.
fn torus_sagitta(r: f64, n: usize) -> f64 {
    2.0 * r * (PI / (2.0 * n as f64)).sin().powi(2)
}

/// The ellipse `(a cos t, b sin t)`, `t` from −π/2 to π/2, as `Shape::profile` samples it (uniform in `t`).
fn ellipse_point(a: f64, b: f64, t: f64) -> DVec2 {
    DVec2::new(a * t.cos(), b * t.sin())
}

/// The ellipse's outward normal at `t` (the gradient of `x²/a² + y²/b²`, scaled).
fn ellipse_normal(a: f64, b: f64, t: f64) -> DVec2 {
    DVec2::new(b * t.cos(), a * t.sin()).normalize()
}

/// Per-interval samples of the ellipse between the `n` profile points: `DENSE + 1` parameters per interval,
/// ends included.
const DENSE: usize = 200;

fn ellipse_interval(n: usize, k: usize, j: usize) -> f64 {
    -0.5 * PI + PI * (k as f64 + j as f64 / DENSE as f64) / (n - 1) as f64
}

/// The largest distance of the exact ellipse, sampled densely, from the polyline through `profile` (brute
/// force over every segment).
fn ellipse_profile_error_dense(a: f64, b: f64, profile: &Profile) -> f64 {
    let n = profile.points().len();
    let line = Polyline::of(profile);
    (0..n - 1)
        .flat_map(|k| (0..=DENSE).map(move |j| ellipse_interval(n, k, j)))
        .map(|t| line.distance(ellipse_point(a, b, t)))
        .fold(0.0, f64::max)
}

/// The largest angle between a segment of the polyline through `profile` and the exact ellipse's normal
/// along its interval (sampled densely, ends included).
fn ellipse_normal_error_dense(a: f64, b: f64, profile: &Profile) -> f64 {
    let pts = profile.points();
    let n = pts.len();
    (0..n - 1)
        .map(|k| {
            let d = pts[k + 1] - pts[k];
            // Outside is to the right of the direction of travel (south pole to north pole).
            let chord_normal = DVec2::new(d.y, -d.x).normalize();
            (0..=DENSE)
                .map(|j| {
                    let e = ellipse_normal(a, b, ellipse_interval(n, k, j));
                    chord_normal.perp_dot(e).abs().atan2(chord_normal.dot(e))
                })
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

#[test]
fn shape_profile_and_normal_errors_match_the_closed_forms() {
    let Shape::Sphere { radius } = shape("sphere") else {
        unreachable!()
    };
    let Shape::Torus { major, minor } = shape("torus") else {
        unreachable!()
    };
    // The middle of each chord is among the formula's samples, where a circle's chord sags most; the normal
    // error of a chord of a circle is half its angle. Both agree with the closed forms to 1e-12, plus, for the
    // angle, the rounding of the chord's direction: its ends are f64 points of magnitude up to `size`, each
    // within 2⁻⁵³·size of the circle, which turns a chord of length `c` by up to 2⁻⁵²·size/c (doubled).
    let f64_turn = |size: f64, chord: f64| 4.0 * f64::EPSILON * size / chord;
    for n in [3usize, 4, 5, 10, 48, 64, 1000, 12345] {
        let got = tolerance::shape_profile_error(&shape("sphere"), n);
        let expected = sphere_sagitta(radius, n);
        assert!(
            (got - expected).abs() <= 1e-12,
            "sphere n={n}: {got:e} vs {expected:e}"
        );
        let got = tolerance::shape_normal_error(&shape("sphere"), n);
        let half_angle = PI / (2.0 * (n - 1) as f64);
        let slack = 1e-12 + f64_turn(radius, 2.0 * radius * half_angle.sin());
        assert!(
            (got - half_angle).abs() <= slack,
            "sphere n={n}: {got} rad vs {half_angle}"
        );
    }
    for n in [4usize, 5, 10, 48, 64, 1000, 12345] {
        let got = tolerance::shape_profile_error(&shape("torus"), n);
        let expected = torus_sagitta(minor, n);
        assert!(
            (got - expected).abs() <= 1e-12,
            "torus n={n}: {got:e} vs {expected:e}"
        );
        let got = tolerance::shape_normal_error(&shape("torus"), n);
        let half_angle = PI / n as f64;
        let slack = 1e-12 + f64_turn(major + minor, 2.0 * minor * half_angle.sin());
        assert!(
            (got - half_angle).abs() <= slack,
            "torus n={n}: {got} rad vs {half_angle}"
        );
    }
}

#[test]
fn an_ellipsoids_profile_and_normal_errors_match_a_dense_sampling() {
    let sh = shape("ellipsoid");
    let Shape::Ellipsoid { a, b } = sh else {
        unreachable!()
    };
    for n in [3usize, 4, 5, 6, 8, 12, 16, 24, 32, 64, 128] {
        let profile = sh.profile(n);
        // Profile error: the formula looks at 7 points per interval (k/8), the dense sampling at 201 (every
        // 1/200, the formula's among them), measured from the whole polyline. Sampling alone would only promise
        // agreement to about 1% (a peak up to 1/20 of an interval from the nearest of the formula's samples
        // reads 1% low on a parabola-like sag), but the peak is exactly at the middle parameter: the ellipse
        // `(a cos t, b sin t)` is an affine image of the circle, affine maps keep tangents parallel to chords,
        // and the farthest point of an arc from its chord is where the tangent is parallel to the chord, the
        // middle of the interval for the circle, so for the ellipse too. Both include it: they agree to rounding.
        let formula = tolerance::shape_profile_error(&sh, n);
        let dense = ellipse_profile_error_dense(a, b, &profile);
        assert!(
            (formula - dense).abs() <= 1e-9 * dense,
            "ellipsoid n={n}: shape_profile_error {formula:e}, dense sampling {dense:e}"
        );
        // Normal error: the exact normal turns monotonically along an interval, so its extremes are the ends,
        // which both samplings include: they agree to rounding.
        let formula = tolerance::shape_normal_error(&sh, n);
        let dense = ellipse_normal_error_dense(a, b, &profile);
        assert!(
            (formula - dense).abs() <= 1e-9 * dense,
            "ellipsoid n={n}: shape_normal_error {formula} rad, dense sampling {dense} rad"
        );
    }
}

#[test]
fn a_shapes_point_count_is_the_smallest_that_meets_the_bound() {
    let sphere_r = match shape("sphere") {
        Shape::Sphere { radius } => radius,
        _ => unreachable!(),
    };
    let torus_r = match shape("torus") {
        Shape::Torus { minor, .. } => minor,
        _ => unreachable!(),
    };
    // The errors as functions of the point count: the closed forms for the sphere and the torus, the formula
    // (checked against a dense sampling above) for the ellipsoid.
    type ErrorOf = Box<dyn Fn(usize) -> f64>;
    let profile_error: [(&str, usize, ErrorOf); 3] = [
        ("sphere", 3, Box::new(move |n| sphere_sagitta(sphere_r, n))),
        ("torus", 4, Box::new(move |n| torus_sagitta(torus_r, n))),
        (
            "ellipsoid",
            3,
            Box::new(|n| tolerance::shape_profile_error(&shape("ellipsoid"), n)),
        ),
    ];
    for (name, lo, error) in &profile_error {
        for t in TOLERANCES {
            let n = tolerance::shape_points_for_tolerance(&shape(name), t)
                .unwrap()
                .unwrap_or_else(|| panic!("{name}: a round shape chooses its points"));
            assert!(
                error(n) <= t,
                "{name} T={t:e}: {n} points err {:e}",
                error(n)
            );
            assert!(
                n == *lo || error(n - 1) > t,
                "{name} T={t:e}: {} points already err {:e}",
                n - 1,
                error(n - 1)
            );
        }
    }
    let normal_error: [(&str, usize, ErrorOf); 3] = [
        ("sphere", 3, Box::new(|n| PI / (2.0 * (n - 1) as f64))),
        ("torus", 4, Box::new(|n| PI / n as f64)),
        (
            "ellipsoid",
            3,
            Box::new(|n| {
                let Shape::Ellipsoid { a, b } = shape("ellipsoid") else {
                    unreachable!()
                };
                ellipse_normal_error_dense(a, b, &shape("ellipsoid").profile(n))
            }),
        ),
    ];
    // Bounds that divide 90° (sphere) or 180° (torus) are met exactly by the closed form at some count: the
    // comparison allows rounding of 1e-9 of the bound either way.
    for (name, lo, error) in &normal_error {
        for deg in ANGLES_DEG {
            let bound = deg.to_radians();
            let n = tolerance::shape_points_for_normal_error(&shape(name), deg)
                .unwrap()
                .unwrap_or_else(|| panic!("{name}: a round shape chooses its points"));
            assert!(
                error(n) <= bound * (1.0 + 1e-9),
                "{name} {deg}°: {n} points err {}°",
                error(n).to_degrees()
            );
            assert!(
                n == *lo || error(n - 1) > bound * (1.0 - 1e-9),
                "{name} {deg}°: {} points already err {}°",
                n - 1,
                error(n - 1).to_degrees()
            );
        }
    }
    // A polyline shape is exact at any count: keep the count asked for.
    for name in ["cylinder", "cone"] {
        assert_eq!(
            tolerance::shape_points_for_tolerance(&shape(name), 1e-3),
            Ok(None)
        );
        assert_eq!(
            tolerance::shape_points_for_normal_error(&shape(name), 1.0),
            Ok(None)
        );
    }
}

// ---------------------------------------------------------------------------------------------------------
// 4, 5. Through the binary (the harness shared with `tests/cli.rs`, in `tests/util/mod.rs`: a fresh temporary
// directory per run).

/// `(N, M)` from a summary's "N segments and M profile points chosen".
fn chosen_counts(line: &str) -> (u32, usize) {
    let segments = number_before(line, " segments and ");
    let points = number_before(line, " profile points chosen");
    (segments as u32, points as usize)
}

#[test]
fn a_shape_meshed_to_a_tolerance_lies_within_it_of_the_exact_surface() {
    for name in ["sphere", "torus", "ellipsoid"] {
        let exact = ExactSurface::new(shape(name));
        for t in [1e-2, 1e-3, 1e-4] {
            let dir = Dir::new(name);
            let spec = format!("@{name}");
            let tol = t.to_string();
            let line = dir
                .run(&["mesh", &spec, "--tolerance", &tol, "-o", "out.obj"])
                .ok()
                .line()
                .to_string();
            let (segments, points) = chosen_counts(&line);
            // Half of T chose the points and half the segments (the CLI's documented split).
            let expected_points = tolerance::shape_points_for_tolerance(&shape(name), 0.5 * t)
                .unwrap()
                .unwrap();
            assert_eq!(points, expected_points, "{line}");
            let opts = RevolveOptions::default().with_tolerance(0.5 * t);
            let (_, report) = revolved(&shape(name).profile(points), &opts);
            assert_eq!(segments, report.segments, "{line}");
            let mesh = read_obj_file(&dir.path("out.obj"));
            // Every strip is two triangles per segment, but a strip ending at a pole (sphere, ellipsoid: two of
            // the `points − 1`) is one: the file holds what the summary says was chosen.
            let strips_of_two = if name == "torus" {
                2 * points
            } else {
                2 * (points - 1) - 2
            };
            assert_eq!(
                mesh.triangle_count(),
                segments as usize * strips_of_two,
                "{line}"
            );
            assert_eq!(
                number_before(&line, " triangles"),
                mesh.triangle_count() as u64
            );
            // Slack: the f32 rounding of the corners, as in the chord-error test.
            let slack = 4.0 * F32_STEP * max_coord(&mesh);
            let mut worst = 0.0f64;
            for tri in 0..mesh.triangle_count() {
                let [a, b, c] = mesh.triangle(tri).map(|i| pos(&mesh, i));
                for m in [(a + b) / 2.0, (b + c) / 2.0, (c + a) / 2.0] {
                    worst = worst.max(exact.distance(m));
                }
            }
            assert!(
                worst <= t + slack,
                "@{name} --tolerance {t}: an edge midpoint lies {worst:e} from the exact surface"
            );
            // And not needlessly finer: the profile's sag (up to T/2) and the ring's (up to T/2) add up at the
            // equator, less what the rounding up of both counts gives away (measured 0.94 T at worst, here).
            assert!(
                worst > 0.75 * t,
                "@{name} --tolerance {t}: at most {worst:e} from the exact surface"
            );
        }
    }
}

#[test]
fn bad_tolerances_fail_cleanly_naming_the_flag_and_leave_nothing() {
    // Out of range: exit 1, the flag and the value as given (shortest form: `revolve::echo::number`).
    let cases: [(&str, &str, &str); 7] = [
        ("--tolerance", "0", "--tolerance 0 "),
        ("--tolerance", "-1", "--tolerance -1 "),
        ("--tolerance", "NaN", "--tolerance NaN"),
        ("--tolerance", "inf", "--tolerance inf"),
        ("--max-normal-error", "0", "--max-normal-error 0 "),
        ("--max-normal-error", "90", "--max-normal-error 90 "),
        ("--max-normal-error", "-5", "--max-normal-error -5 "),
    ];
    for (flag, value, named) in cases {
        let dir = Dir::new("bad");
        dir.run(&["mesh", "@sphere", flag, value, "-o", "out.obj"])
            .fails(&[named, "out of range"]);
        assert!(
            dir.listing().is_empty(),
            "{flag} {value}: {:?}",
            dir.listing()
        );
    }

    // A tolerance and a segment count contradict each other: a usage error (clap's exit code 2).
    let dir = Dir::new("conflict");
    let run = dir.run(&[
        "mesh",
        "@sphere",
        "--tolerance",
        "1e-3",
        "--segments",
        "8",
        "-o",
        "out.obj",
    ]);
    assert_eq!(run.code, Some(2), "{}", run.stderr);
    assert!(run.stderr.contains("--tolerance") && run.stderr.contains("--segments"));
    assert!(dir.listing().is_empty());

    // More segments than a mesh may have, with the count it would need: the sphere's 64-point profile has a
    // strip parallel to the axis at ρ = cos(π/126), whose sag 2ρ·sin²(π/(2S)) ≤ 1e-14 needs
    // S ≈ π/(2·asin(√(1e-14/(2ρ)))) ≈ 2.22e7. The formula's f64 distances, differences of numbers of size 1,
    // resolve a sag of 1e-14 to about 1%: the count named must be within 1% of that.
    let dir = Dir::new("too-many-segments");
    let run = dir.run(&[
        "mesh",
        "@sphere",
        "--points",
        "64",
        "--tolerance",
        "1e-14",
        "-o",
        "out.obj",
    ]);
    run.fails(&["tolerance 1e-14", "segments", "10000000"]);
    let needed = number_before(&run.stderr, " segments, more than");
    let rho = (PI / 126.0).cos();
    let expected = PI / (2.0 * (1e-14 / (2.0 * rho)).sqrt().asin());
    assert!(
        (needed as f64 - expected).abs() <= 0.01 * expected,
        "needs {needed}, expected about {expected:.0}: {}",
        run.stderr
    );
    assert!(dir.listing().is_empty());

    // Points and segments both chosen, and together too many vertices. (1e-9, not smaller: half of it needs
    // about 49700 points and 99300 segments, 4.9e9 vertices, past 32-bit indices; each search costs O(points)
    // per step, and a far smaller tolerance takes minutes in a debug build.)
    let dir = Dir::new("too-fine");
    dir.run(&["mesh", "@sphere", "--tolerance", "1e-9", "-o", "out.obj"])
        .fails(&["--tolerance 1e-9", "choose a larger tolerance"]);
    assert!(dir.listing().is_empty());

    // An OBJ mesh is drawn as it is: a tolerance has nothing to choose.
    let dir = Dir::new("obj");
    dir.run(&[
        "mesh", "@sphere", "-s", "8", "--points", "8", "-o", "some.obj",
    ])
    .ok()
    .line();
    for flag in [["--tolerance", "1e-3"], ["--max-normal-error", "5"]] {
        dir.run(&["render", "some.obj", flag[0], flag[1], "-o", "x.png"])
            .fails(&["some.obj", flag[0]]);
        assert_eq!(dir.listing(), ["some.obj"]);
    }
}

#[test]
fn render_and_compare_name_the_segments_a_tolerance_chose() {
    let dir = Dir::new("render");
    let line = dir
        .run(&[
            "render",
            "@torus",
            "--tolerance",
            "1e-3",
            "--width",
            "64",
            "--height",
            "64",
            "-o",
            "x.png",
        ])
        .ok()
        .line()
        .to_string();
    let (segments, points) = chosen_counts(&line);
    // The same counts as the library chooses with half of the tolerance each.
    let expected_points = tolerance::shape_points_for_tolerance(&shape("torus"), 5e-4)
        .unwrap()
        .unwrap();
    assert_eq!(points, expected_points, "{line}");
    let opts = RevolveOptions::default().with_tolerance(5e-4);
    let (_, report) = revolved(&shape("torus").profile(points), &opts);
    assert_eq!(segments, report.segments, "{line}");
    assert!(fs::metadata(dir.path("x.png")).unwrap().len() > 0);

    let line = dir
        .run(&[
            "compare",
            "@torus",
            "--tolerance",
            "1e-3",
            "--panel",
            "64",
            "-o",
            "c.png",
        ])
        .ok()
        .line()
        .to_string();
    // One row, at the chosen count.
    assert!(
        line.contains(&format!("1 rows (segments [{segments}])")),
        "{line}"
    );
    assert!(fs::metadata(dir.path("c.png")).unwrap().len() > 0);
}

// ---------------------------------------------------------------------------------------------------------
// 6. Both bounds at once.

#[test]
fn both_bounds_use_the_larger_count() {
    for name in ["sphere", "cone"] {
        let profile = shape(name).profile(POINTS);
        let count = |opts: RevolveOptions| revolved(&profile, &opts).1.segments;
        // Each pair is chosen so that one bound asks for clearly more segments than the other, once each way.
        for (t, deg) in [(1e-2, 1.0), (1e-4, 20.0)] {
            let by_t = count(RevolveOptions::default().with_tolerance(t));
            let by_deg = count(RevolveOptions::default().with_max_normal_error(deg));
            assert_ne!(by_t, by_deg, "{name} T={t} {deg}°: pick bounds that differ");
            let both = count(
                RevolveOptions::default()
                    .with_tolerance(t)
                    .with_max_normal_error(deg),
            );
            assert_eq!(both, by_t.max(by_deg), "{name} T={t} {deg}°");
        }
        // The segment count given alongside is ignored.
        let by_t = count(RevolveOptions::default().with_tolerance(1e-3));
        assert_eq!(
            count(
                RevolveOptions::default()
                    .with_segments(7)
                    .with_tolerance(1e-3)
            ),
            by_t
        );
    }
}
