//! Property tests: random valid profiles (open random walks, solids with both ends on the axis, closed
//! star-shaped polygons) with random options never make `revolve` panic, and every mesh it returns passes
//! the SPEC §4 checks (`Mesh::problems`), has the counts and volume its construction implies, and
//! shares or duplicates its seam as documented; the profile parser never panics on arbitrary text and
//! every error it returns names a line that really holds the offending text.
//!
//! Failures proptest found are frozen at the end as named `#[test]`s: `bug_*` (ignored with "BUG:" while
//! the bug is open; `SKIP_KNOWN_BUGS` keeps the random properties off those inputs meanwhile), and the
//! random runs can be made longer with `PROPTEST_CASES=N`.

mod common;
use common::vertex_bits;

use std::collections::{HashMap, HashSet};
use std::f64::consts::{FRAC_PI_2, PI, TAU};

use glam::DVec2;
use proptest::prelude::*;
use proptest::test_runner::{Config, TestCaseError};
use revolve::{
    Estimator, Location, Mesh, Prepared, Profile, ProfileError, RevolveError, RevolveOptions,
    RevolveReport, revolve,
};

// ---------------------------------------------------------------------------------------------------------
// Generated profiles.

/// Which family a generated profile belongs to; each family has its own guarantees.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Family {
    /// An open polyline walking bottom-to-top-ish with `x >= 0` (reflected at the axis); may fold back on
    /// itself (180° cusps) and may touch the axis.
    Walk,
    /// A simple polygon star-shaped around a point on the axis, from one axis point to another: a solid.
    Solid,
    /// A closed simple polygon star-shaped around a centre off the axis (possibly touching it).
    Closed,
}

/// A generated profile: the points exactly as handed to [`Profile::new`].
#[derive(Debug, Clone)]
struct Case {
    family: Family,
    points: Vec<DVec2>,
    closed: bool,
}

/// Per-point random numbers: `(spacing, shape, perturbation selector, perturbation parameter)`, all in
/// [0, 1) except the selector in 0..100.
type PointDraw = (f64, f64, u8, f64);

/// Global random numbers of one profile.
#[derive(Debug, Clone, Copy)]
struct Globals {
    /// Size of the profile: 10^scale_exp.
    scale_exp: f64,
    /// Largest ratio between neighbouring spacings: 10^ratio_exp (up to 1e3).
    ratio_exp: f64,
    /// Family-specific: walk start radius, solid centre height, closed-profile gap to the axis.
    a: f64,
    /// Family-specific: start angle of a closed profile, whether a walk starts on the axis.
    b: f64,
    /// Reverse the point order (clockwise solids, top-to-bottom walks).
    reverse: bool,
    /// Let a walk fold back on itself (exact 180° cusps) at some points.
    folds: bool,
}

fn point_draws(min: usize) -> impl Strategy<Value = Vec<PointDraw>> {
    prop::collection::vec((0.0..1.0f64, 0.0..1.0f64, 0u8..100, 0.0..1.0f64), min..200)
}

fn globals() -> impl Strategy<Value = Globals> {
    (
        -4.0..4.0f64,
        0.0..=3.0f64,
        0.0..1.0f64,
        0.0..1.0f64,
        prop::bool::weighted(0.2),
        prop::bool::weighted(0.3),
    )
        .prop_map(|(scale_exp, ratio_exp, a, b, reverse, folds)| Globals {
            scale_exp,
            ratio_exp,
            a,
            b,
            reverse,
            folds,
        })
}

/// Spacing weights in [1/ratio, 1] from the draws' first numbers: neighbouring spacings differ by up to
/// the ratio.
fn weights(draws: &[PointDraw], g: &Globals) -> Vec<f64> {
    let ratio = 10f64.powf(g.ratio_exp);
    draws.iter().map(|d| ratio.powf(d.0 - 1.0)).collect()
}

fn build_walk(draws: &[PointDraw], g: &Globals) -> Vec<DVec2> {
    let scale = 10f64.powf(g.scale_exp);
    let w = weights(draws, g);
    let x0 = if g.b < 0.4 { 0.0 } else { 2.0 * g.a * scale };
    let mut p = DVec2::new(x0, 0.0);
    let mut pts = vec![p];
    for k in 1..draws.len() {
        // Direction up to 99° either side of +y: mostly upward, sometimes a little down.
        let alpha = (draws[k].1 - 0.5) * 1.1 * PI;
        p += scale * w[k] * DVec2::new(alpha.sin(), alpha.cos());
        if p.x < 0.0 {
            p.x = -p.x;
        }
        pts.push(p);
    }
    pts
}

fn build_solid(draws: &[PointDraw], g: &Globals) -> Vec<DVec2> {
    let scale = 10f64.powf(g.scale_exp);
    let w = weights(draws, g);
    let n = draws.len();
    let cy = (g.a - 0.5) * 10.0 * scale;
    let total: f64 = w[1..].iter().sum();
    let mut acc = 0.0;
    (0..n)
        .map(|k| {
            if k > 0 {
                acc += w[k];
            }
            let phi = -FRAC_PI_2 + PI * (acc / total);
            let r = scale * (0.3 + 0.7 * draws[k].1);
            // The ends lie exactly on the axis (cos(±π/2) is not exactly 0).
            let x = if k == 0 || k == n - 1 {
                0.0
            } else {
                (r * phi.cos()).max(0.0)
            };
            DVec2::new(x, cy + r * phi.sin())
        })
        .collect()
}

fn build_closed(draws: &[PointDraw], g: &Globals) -> Vec<DVec2> {
    let scale = 10f64.powf(g.scale_exp);
    let mut w = weights(draws, g);
    // No angular step may reach π, or the polygon is no longer star-shaped (and may cross itself): blend
    // the weights toward uniform until every step is below 0.45 of the turn.
    loop {
        let total: f64 = w.iter().sum();
        if w.iter().all(|&wk| wk <= 0.45 * total) {
            break;
        }
        let mean = total / w.len() as f64;
        w.iter_mut().for_each(|wk| *wk = 0.5 * (*wk + mean));
    }
    let total: f64 = w.iter().sum();
    // A gap of 0 lets the polygon touch the axis (horn-torus-like); otherwise up to 2 radii away.
    let gap = if g.a < 0.15 { 0.0 } else { 2.0 * g.a };
    let cx = scale * (1.0 + gap);
    let phi0 = TAU * g.b;
    let mut acc = 0.0;
    draws
        .iter()
        .zip(&w)
        .map(|(d, wk)| {
            let phi = phi0 + TAU * (acc / total);
            acc += wk;
            let r = scale * (0.3 + 0.7 * d.1);
            DVec2::new((cx + r * phi.cos()).max(0.0), r * phi.sin())
        })
        .collect()
}

/// Inserts exact duplicates, near-duplicates (along the next segment, 1e-15 … 1e-3 of the profile's
/// scale), collinear runs and (walks only) exact 180° fold-backs, as selected by each point's draw. Most
/// points get nothing, and the selector shrinks toward nothing.
fn perturb(
    pts: &[DVec2],
    draws: &[PointDraw],
    closed: bool,
    folds: bool,
    scale: f64,
) -> Vec<DVec2> {
    let n = pts.len();
    let mut out = Vec::with_capacity(2 * n);
    for i in 0..n {
        let p = pts[i];
        out.push(p);
        let next = if i + 1 < n {
            Some(pts[i + 1])
        } else if closed {
            Some(pts[0])
        } else {
            None
        };
        let (_, _, op, q) = draws[i];
        match (op, next) {
            (85..=87, _) => out.push(p),
            (88..=90, Some(nx)) => {
                let d = (scale * 10f64.powf(-15.0 + 12.0 * q)).min(0.5 * (nx - p).length());
                out.push(p + d * (nx - p).normalize_or_zero());
            }
            (91..=94, Some(nx)) => {
                let k = 1 + (q * 4.0) as usize;
                for j in 1..=k {
                    out.push(p.lerp(nx, j as f64 / (k + 1) as f64));
                }
            }
            (95..=97, _) if folds && i > 0 => out.push(p + q * (pts[i - 1] - p)),
            _ => {}
        }
    }
    out
}

fn case(family: Family) -> impl Strategy<Value = Case> {
    let min = match family {
        Family::Walk => 2,
        Family::Solid | Family::Closed => 3,
    };
    (point_draws(min), globals()).prop_map(move |(draws, g)| {
        let (base, closed) = match family {
            Family::Walk => (build_walk(&draws, &g), false),
            Family::Solid => (build_solid(&draws, &g), false),
            Family::Closed => (build_closed(&draws, &g), true),
        };
        let scale = 10f64.powf(g.scale_exp);
        let folds = family == Family::Walk && g.folds;
        let mut points = perturb(&base, &draws, closed, folds, scale);
        if g.reverse {
            points.reverse();
        }
        Case {
            family,
            points,
            closed,
        }
    })
}

fn options() -> impl Strategy<Value = RevolveOptions> {
    let sweep = prop_oneof![
        3 => Just(360.0),
        1 => Just(1.0),
        1 => Just(359.999),
        3 => 0.001..360.0f64,
    ];
    let crease = prop_oneof![
        Just(0.0),
        Just(30.0),
        Just(60.0),
        Just(180.0),
        0.0..=180.0f64,
    ];
    let estimator = prop_oneof![
        Just(Estimator::Forward),
        Just(Estimator::Central),
        Just(Estimator::Weighted),
    ];
    (
        3u32..=100,
        sweep,
        -720.0..720.0f64,
        any::<bool>(),
        any::<bool>(),
        estimator,
        crease,
        any::<bool>(),
    )
        .prop_map(
            |(segments, sweep_deg, start_deg, uvs, caps, estimator, crease_deg, flip)| {
                RevolveOptions {
                    segments,
                    sweep_deg,
                    start_deg,
                    estimator,
                    crease_deg,
                    uvs,
                    caps,
                    flip,
                    ..RevolveOptions::default()
                }
            },
        )
}

/// 64 cases per property by default (the file runs in seconds in debug); `PROPTEST_CASES=N` for more.
fn config() -> Config {
    let cases = std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64);
    Config {
        cases,
        // Inputs that hit a known bug are rejected (see SKIP_KNOWN_BUGS): a few percent of them.
        max_global_rejects: cases.max(256),
        max_shrink_iters: 2048,
        ..Config::default()
    }
}

// ---------------------------------------------------------------------------------------------------------
// The checks.

/// `∫∫ x dA` over the polygon `pts` (closed implicitly), signed like its area.
fn first_moment_x(pts: &[DVec2]) -> f64 {
    let n = pts.len();
    (0..n)
        .map(|i| {
            let (p, q) = (pts[i], pts[(i + 1) % n]);
            (p.x + q.x) * p.perp_dot(q)
        })
        .sum::<f64>()
        / 6.0
}

/// Directed edges used more than once after welding by position: a surface that is folded over itself
/// or wound inconsistently. Empty for a consistently oriented surface with or without boundary.
fn repeated_directed_edges(mesh: &Mesh) -> Vec<(u32, u32)> {
    let weld = mesh.weld_by_position();
    let mut seen = HashSet::new();
    let mut repeated = Vec::new();
    for t in 0..mesh.triangle_count() {
        let [a, b, c] = mesh.triangle(t).map(|i| weld[i as usize]);
        for e in [(a, b), (b, c), (c, a)] {
            if e.0 != e.1 && !seen.insert(e) {
                repeated.push(e);
            }
        }
    }
    repeated
}

/// Triangles with a corner whose normal is not on the outer side of the face.
fn wrong_side_triangles(mesh: &Mesh) -> Vec<usize> {
    (0..mesh.triangle_count())
        .filter(|&t| {
            let f = mesh.face_cross(t);
            mesh.triangle(t).iter().any(|&i| {
                let m = mesh.normals[i as usize].map(f64::from);
                f[0] * m[0] + f[1] * m[1] + f[2] * m[2] <= 0.0
            })
        })
        .collect()
}

/// Whether triangle `t` is thinner than 1e-5 of the mesh's largest coordinate (about 80 f32 steps): a
/// sliver whose face normal f32 rounding of its corners can turn around.
fn is_sub_f32_sliver(mesh: &Mesh, t: usize) -> bool {
    let [a, b, c] = mesh.triangle(t).map(|i| i as usize);
    let big = mesh
        .positions
        .iter()
        .flatten()
        .fold(0.0f64, |m, &c| m.max(f64::from(c).abs()));
    let f = mesh.face_cross(t);
    let twice_area = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
    let p = [a, b, c].map(|i| mesh.positions[i].map(f64::from));
    let longest = (0..3)
        .map(|k| {
            let (u, v) = (p[k], p[(k + 1) % 3]);
            ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2) + (u[2] - v[2]).powi(2)).sqrt()
        })
        .fold(0.0, f64::max);
    twice_area <= 1e-5 * big * longest
}

/// Whether two points of the profile that are not neighbours (nearly) coincide.
fn revisits(pts: &[DVec2], closed: bool) -> bool {
    let n = pts.len();
    let big = pts
        .iter()
        .map(|p| p.abs().max_element())
        .fold(0.0, f64::max);
    (0..n).any(|i| {
        (i + 2..n)
            .any(|j| !(closed && i == 0 && j == n - 1) && pts[i].distance(pts[j]) <= 1e-5 * big)
    })
}

fn on_axis(p: [f32; 3]) -> bool {
    p[0] == 0.0 && p[2] == 0.0
}

/// While the bugs frozen as ignored `bug_*` tests below are open, the random properties skip the inputs
/// that hit them (so that a red run means something new). Set to `false` once they are fixed.
const SKIP_KNOWN_BUGS: bool = false;

/// The region a solid or capped profile bounds, as `revolve` sees it: the prepared points (closed along
/// the axis for a solid), plus the cap centres on the axis when capped; `None` for an open surface.
fn region(prep: &Prepared, caps: bool) -> Option<Vec<DVec2>> {
    let capped = caps && !prep.solid;
    if !(prep.solid || capped) {
        return None;
    }
    let mut poly = prep.points.clone();
    if capped {
        if poly[0].x > 0.0 {
            poly.insert(0, DVec2::new(0.0, poly[0].y));
        }
        let last = poly[poly.len() - 1];
        if last.x > 0.0 {
            poly.push(DVec2::new(0.0, last.y));
        }
    }
    Some(poly)
}

/// Whether the closed polygon `poly` is simple: no two edges meet except neighbours at their shared
/// corner, and no corner folds back along its incoming edge.
fn is_simple(poly: &[DVec2]) -> bool {
    let n = poly.len();
    // Orientations within rounding of zero count as collinear: otherwise the sign noise of nearly
    // collinear, disjoint segments reads as a proper crossing.
    let orient = |a: DVec2, b: DVec2, c: DVec2| {
        let o = (b - a).perp_dot(c - a);
        if o.abs() <= 1e-12 * (b - a).length() * (c - a).length() {
            0.0
        } else {
            o
        }
    };
    let within = |a: DVec2, b: DVec2, p: DVec2| {
        p.x >= a.x.min(b.x) && p.x <= a.x.max(b.x) && p.y >= a.y.min(b.y) && p.y <= a.y.max(b.y)
    };
    let meet = |a: DVec2, b: DVec2, c: DVec2, d: DVec2| {
        let (d1, d2) = (orient(c, d, a), orient(c, d, b));
        let (d3, d4) = (orient(a, b, c), orient(a, b, d));
        (d1 * d2 < 0.0 && d3 * d4 < 0.0)
            || (d1 == 0.0 && within(c, d, a))
            || (d2 == 0.0 && within(c, d, b))
            || (d3 == 0.0 && within(a, b, c))
            || (d4 == 0.0 && within(a, b, d))
    };
    for i in 0..n {
        let (a, b, c) = (poly[i], poly[(i + 1) % n], poly[(i + 2) % n]);
        let (u, v) = (b - a, c - b);
        if u.dot(v) < 0.0 && u.perp_dot(v).abs() <= 1e-9 * u.length() * v.length() {
            return false;
        }
        for j in i + 2..n {
            if i == 0 && j == n - 1 {
                continue;
            }
            if meet(a, b, poly[j], poly[(j + 1) % n]) {
                return false;
            }
        }
    }
    true
}

/// Whether a partial sweep's cut-face region hits `bug_folded_cut_face_regions_are_not_detected`: it
/// folds back on itself exactly, or runs along the axis besides its closing edge.
fn folded_cut_face(poly: &[DVec2], opts: &RevolveOptions) -> bool {
    if opts.sweep_deg == 360.0 {
        return false;
    }
    let n = poly.len();
    (0..n).any(|i| {
        let (a, b, c) = (poly[(i + n - 1) % n], poly[i], poly[(i + 1) % n]);
        let (u, v) = (b - a, c - b);
        let fold = u.dot(v) < 0.0 && u.perp_dot(v).abs() <= 1e-9 * u.length() * v.length();
        let along_axis = i + 1 < n && b.x == 0.0 && c.x == 0.0;
        fold || along_axis
    })
}

fn full_sweep(opts: &RevolveOptions) -> bool {
    opts.sweep_deg == 360.0
}

/// Everything that must hold for `revolve(case, opts)`. Returns the failure as a proptest error.
fn check(case: &Case, opts: &RevolveOptions) -> Result<(), TestCaseError> {
    let profile = match Profile::new(case.points.clone(), case.closed) {
        Ok(p) => p,
        // Many exact duplicates can leave too few distinct points: a correct refusal.
        Err(ProfileError::TooFewPoints { .. }) => return Ok(()),
        Err(e) => return Err(TestCaseError::fail(format!("valid points refused: {e}"))),
    };
    let result = revolve(&profile, opts);
    let prep = match profile.prepare(opts.merge_tolerance, opts.flip) {
        Ok(prep) => prep,
        Err(e) => {
            prop_assert!(
                matches!(&result, Err(RevolveError::Profile(p)) if *p == e),
                "prepare fails with {}, revolve gives {:?}",
                e,
                result.as_ref().map(|(_, r)| r.to_string())
            );
            // Too few points after merging; or a closed polygon touching the axis that runs along it
            // twice once near-axis points are snapped.
            // A solid whose region has (next to) no area sweeps nothing: a correct refusal.
            let expected = matches!(
                e,
                ProfileError::TooFewPoints { .. } | ProfileError::NoArea { .. }
            ) || (case.family == Family::Closed
                && matches!(e, ProfileError::AlongAxisTwice { .. }));
            prop_assert!(
                expected,
                "a valid {:?} profile was refused: {}",
                case.family,
                e
            );
            return Ok(());
        }
    };
    let region = region(&prep, opts.caps);
    let simple = region.as_deref().is_none_or(is_simple);
    if let Some(poly) = &region {
        prop_assume!(
            !(SKIP_KNOWN_BUGS && folded_cut_face(poly, opts)),
            "known bug"
        );
    }
    // bug_caps_crossing_the_profile_are_accepted_with_a_full_sweep
    prop_assume!(
        !(SKIP_KNOWN_BUGS && !simple && opts.sweep_deg == 360.0),
        "known bug"
    );
    let (mesh, report) = match result {
        Ok(x) => x,
        // A region that crosses or touches itself has no cut face: a correct refusal.
        Err(RevolveError::CutFace { .. } | RevolveError::CapCrossesProfile { .. }) if !simple => {
            return Ok(());
        }
        // Features finer than f32 can store at these coordinates: a clear refusal is a correct answer.
        Err(RevolveError::BelowPrecision { .. }) => return Ok(()),
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "a valid {:?} profile was refused: {e}",
                case.family
            )));
        }
    };
    if !simple {
        // Only partial sweeps triangulate the region, and so test it for crossings; a full sweep of a
        // profile that crosses itself is taken as given (caps excepted, which are checked): its mesh is
        // still closed edge by edge, but its volume and facing mean nothing.
        prop_assert!(
            full_sweep(opts),
            "a self-crossing region was accepted: {}",
            report
        );
        let problems: Vec<String> = mesh
            .problems(1e-6)
            .into_iter()
            .filter(|p| !p.contains("volume") && !p.contains("outer side"))
            .collect();
        prop_assert!(problems.is_empty(), "{:?}: {:?}", report, problems);
        return Ok(());
    }
    check_mesh(case, opts, &prep, region.as_deref(), &mesh, &report)
}

fn check_mesh(
    case: &Case,
    opts: &RevolveOptions,
    prep: &Prepared,
    region: Option<&[DVec2]>,
    mesh: &Mesh,
    report: &RevolveReport,
) -> Result<(), TestCaseError> {
    let s = opts.segments as usize;
    let full = opts.sweep_deg == 360.0;
    prop_assert_eq!(report.vertices, mesh.vertex_count());
    prop_assert_eq!(report.triangles, mesh.triangle_count());
    prop_assert_eq!(report.closed, mesh.closed);

    // SPEC §4 via Mesh::problems; the vertex-normal-side check only where creases split sharp turns.
    let mut problems = mesh.problems(1e-6);
    let mut known_bug = false;
    let side = |p: &String| p.contains("is not on the outer side");
    if problems.iter().any(side) {
        // `problems` names only the first such triangle: classify all of them.
        let bad = wrong_side_triangles(mesh);
        // bug_features_below_f32_resolution_give_inverted_or_dropped_triangles
        let slivers = bad.iter().all(|&t| is_sub_f32_sliver(mesh, t));
        if SKIP_KNOWN_BUGS && slivers {
            known_bug = true;
        }
        if opts.crease_deg > 60.0 || known_bug {
            problems.retain(|p| !side(p));
        }
    }
    let hole = |p: &String| p.contains("has only one triangle") || p.contains("is used");
    if SKIP_KNOWN_BUGS
        && report.cut_faces
        && report.degenerate_dropped > 0
        && problems.iter().any(hole)
    {
        // bug_features_below_f32_resolution_give_inverted_or_dropped_triangles: a dropped cut-face
        // triangle leaves a hole.
        known_bug = true;
        problems.retain(|p| !hole(p));
    }
    // `problems` stops at the first bad triangle: look for zero-area ones everywhere.
    if let Some(t) = (0..mesh.triangle_count()).find(|&t| mesh.face_cross(t) == [0.0; 3]) {
        problems.push(format!("triangle {t} has zero area"));
    }
    prop_assert!(problems.is_empty(), "{:?}\nreport: {}", problems, report);
    prop_assume!(!known_bug, "known bug");

    // Positions that revisit an earlier point (a walk folding back onto itself) weld two sheets
    // together, so the orientation check below only applies without such revisits.
    let repeated = if revisits(&prep.points, prep.closed) {
        Vec::new()
    } else {
        repeated_directed_edges(mesh)
    };
    prop_assert!(
        repeated.is_empty(),
        "directed edges used twice after welding: {:?}",
        &repeated[..repeated.len().min(5)]
    );

    if opts.uvs {
        prop_assert_eq!(mesh.uvs.len(), mesh.vertex_count());
        for uv in &mesh.uvs {
            prop_assert!(
                uv.iter().all(|c| (0.0..=1.0).contains(c)),
                "uv {:?} outside [0, 1]",
                uv
            );
        }
    } else {
        prop_assert!(mesh.uvs.is_empty());
    }

    let capped = opts.caps && !prep.solid;
    prop_assert_eq!(mesh.closed, prep.solid || capped, "closed flag");
    if case.family != Family::Walk {
        prop_assert!(prep.solid && mesh.closed);
        prop_assert!(mesh.triangle_count() > 0);
    }

    // Full sweep with UVs: every vertex at u = 0 has a twin at u = 1 with the same position and normal
    // bits (caps have u = 0 elsewhere, so only without caps).
    if full && opts.uvs && !capped {
        let at_one: HashSet<([u32; 3], [u32; 3])> = (0..mesh.vertex_count())
            .filter(|&i| mesh.uvs[i][0] == 1.0)
            .map(|i| (vertex_bits(mesh.positions[i]), vertex_bits(mesh.normals[i])))
            .collect();
        for i in (0..mesh.vertex_count()).filter(|&i| mesh.uvs[i][0] == 0.0) {
            let key = (vertex_bits(mesh.positions[i]), vertex_bits(mesh.normals[i]));
            prop_assert!(
                at_one.contains(&key),
                "seam vertex {} at u = 0 has no bitwise twin at u = 1",
                i
            );
        }
    }

    // Full sweep without UVs, no caps: the seam is shared, so off the axis positions repeat only at
    // creases (two rings of S vertices with the same positions).
    if full && !opts.uvs && !capped {
        let mut count: HashMap<[u32; 3], usize> = HashMap::new();
        let mut off_axis = 0;
        for &p in mesh.positions.iter().filter(|p| !on_axis(**p)) {
            off_axis += 1;
            *count.entry(vertex_bits(p)).or_default() += 1;
        }
        let extra = off_axis - count.len();
        prop_assert_eq!(
            extra,
            report.creases * s,
            "repeated off-axis positions vs {} crease(s) × {} segments",
            report.creases,
            s
        );
    }

    // Volume of a solid: the mesh is the profile region revolved with chords for arcs, so its volume is
    // exactly S·sin(δ)·∫∫x dA with δ the angle of one segment (up to f32 rounding of the corners).
    if let Some(poly) = region {
        let delta = opts.sweep_deg.to_radians() / s as f64;
        let expected = s as f64 * delta.sin() * first_moment_x(poly).abs();
        let got = mesh.signed_volume();
        prop_assert!(
            (got - expected).abs() <= 1e-4 * expected,
            "volume {} but S·sin(δ)·∫∫x dA = {} (relative error {:e})",
            got,
            expected,
            (got - expected).abs() / expected
        );
    }
    Ok(())
}

proptest! {
    #![proptest_config(config())]

    /// Open walks: never a panic; an error only for too few points or a folded capped cut face.
    #[test]
    fn random_open_walks_revolve_into_sound_meshes(case in case(Family::Walk), opts in options()) {
        check(&case, &opts)?;
    }

    /// Solids (both ends on the axis, either orientation): always a sound closed mesh of the right volume.
    #[test]
    fn random_solids_revolve_into_closed_meshes(case in case(Family::Solid), opts in options()) {
        check(&case, &opts)?;
    }

    /// Closed star-shaped polygons (off the axis or touching it): always a sound closed mesh.
    #[test]
    fn random_closed_profiles_revolve_into_closed_meshes(case in case(Family::Closed), opts in options()) {
        check(&case, &opts)?;
    }
}

// ---------------------------------------------------------------------------------------------------------
// The parser.

/// Line-shaped noise: numbers of every spelling, NaN/inf, negatives, `closed`, comments, commas, tabs,
/// and junk, so that most lines are nearly valid.
fn noisy_line() -> impl Strategy<Value = String> {
    let token = prop_oneof![
        4 => (0.0..10.0f64).prop_map(|v| v.to_string()),
        1 => (-10.0..0.0f64).prop_map(|v| v.to_string()),
        1 => prop::sample::select(vec![
            "0", "-0", "+1", "1e400", "-1e400", "1e-400", "NaN", "nan", "inf", "-inf", "infinity",
            "0x10", "1_000", "1.", ".5", "1e", "e5", "١", "１", "closed", "CLOSED", "#", "#x", ",",
            ",,", "\t", " ", "", "\u{feff}", "\u{a0}", "1,2", "1,", ",1", "--1", "∞", "\r",
        ])
        .prop_map(str::to_string),
        1 => "[^\n]{0,6}",
    ];
    prop::collection::vec(token, 0..4).prop_map(|t| t.join(" "))
}

fn noisy_text() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => prop::collection::vec(noisy_line(), 0..12).prop_map(|l| l.join("\n")),
        1 => prop::collection::vec(any::<u8>(), 0..300)
            .prop_map(|b| String::from_utf8_lossy(&b).into_owned()),
        1 => ".{0,200}",
    ]
}

/// Checks one parse result against the text: errors about a line name a real line whose text holds the
/// offending token; the rest name the source; successes hold only finite points with `x >= 0`.
fn check_parse(text: &str) -> Result<(), TestCaseError> {
    // The parser drops a leading byte-order mark (an editor's, not part of the first line).
    let lines: Vec<&str> = text
        .strip_prefix('\u{feff}')
        .unwrap_or(text)
        .lines()
        .collect();
    let line_of = |at: &Location| -> Result<&str, TestCaseError> {
        prop_assert_eq!(at.source.as_deref(), Some("<input>"));
        prop_assert!(
            (1..=lines.len()).contains(&at.line),
            "line {} of {}",
            at.line,
            lines.len()
        );
        Ok(lines[at.line - 1])
    };
    match Profile::parse(text) {
        Ok(p) => {
            prop_assert!(p.points().iter().all(|q| q.is_finite() && q.x >= 0.0));
            let has_closed = lines.iter().any(|l| {
                l.split('#')
                    .next()
                    .unwrap()
                    .trim()
                    .eq_ignore_ascii_case("closed")
            });
            prop_assert_eq!(p.is_closed(), has_closed);
            // And a parsed profile revolves or fails cleanly.
            if let Ok((mesh, _)) = revolve(&p, &RevolveOptions::default().with_segments(8)) {
                let problems = mesh.problems(1e-6);
                prop_assert!(problems.is_empty(), "{:?}", problems);
            }
        }
        Err(e) => {
            let shown = e.to_string();
            prop_assert!(shown.starts_with("<input>"), "{}", shown);
            match &e {
                ProfileError::BadLine { at, text } => {
                    prop_assert_eq!(line_of(at)?.trim(), text.as_str());
                    let prefix = format!("<input>:{}:", at.line);
                    prop_assert!(shown.starts_with(&prefix), "{}", shown);
                }
                ProfileError::NotANumber { at, text } | ProfileError::NotFinite { at, text } => {
                    prop_assert!(line_of(at)?.contains(text.as_str()), "{}", shown);
                    let prefix = format!("<input>:{}:", at.line);
                    prop_assert!(shown.starts_with(&prefix), "{}", shown);
                }
                ProfileError::NegativeRadius { at, x } => {
                    prop_assert!(*x < 0.0);
                    let line = line_of(at)?;
                    prop_assert!(line.contains('-'), "{}", line);
                    let prefix = format!("<input>:{}:", at.line);
                    prop_assert!(shown.starts_with(&prefix), "{}", shown);
                }
                ProfileError::DuplicateClosed { at } => {
                    let body = line_of(at)?.split('#').next().unwrap().trim();
                    prop_assert!(body.eq_ignore_ascii_case("closed"));
                }
                ProfileError::Header { at, text } | ProfileError::DecimalComma { at, text } => {
                    let body = line_of(at)?.split('#').next().unwrap().trim();
                    prop_assert_eq!(body, text.as_str());
                }
                ProfileError::BeyondF32 { at, text } => {
                    prop_assert!(line_of(at)?.contains(text.as_str()), "{}", shown);
                    let v: f64 = text.parse().unwrap();
                    prop_assert!(v.abs() > f64::from(f32::MAX));
                }
                ProfileError::TooFewPoints { .. } => {}
                other => prop_assert!(false, "unexpected error from parse: {other:?}"),
            }
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(Config { cases: 4 * config().cases, ..config() })]

    /// The parser never panics, and its errors point at the line that holds the problem.
    #[test]
    fn parser_never_panics_and_errors_name_the_line(text in noisy_text()) {
        check_parse(&text)?;
    }

    /// Valid text written from random points parses back to exactly those points.
    #[test]
    fn written_points_parse_back_exactly(
        pts in prop::collection::vec((0.0..1e6f64, -1e6..1e6f64), 2..50),
        comma in any::<bool>(),
    ) {
        let sep = if comma { ", " } else { "\t" };
        let text: String = pts.iter().map(|(x, y)| format!("{x}{sep}{y}  # c\n")).collect();
        let p = Profile::parse(&text).unwrap();
        let want: Vec<DVec2> = pts.iter().map(|&(x, y)| DVec2::new(x, y)).collect();
        prop_assert_eq!(p.points(), &want[..]);
    }
}

// ---------------------------------------------------------------------------------------------------------
// Frozen cases: deterministic versions of what the properties exercise, plus failures proptest found.

fn run(points: &[(f64, f64)], closed: bool, family: Family, opts: RevolveOptions) {
    let case = Case {
        family,
        points: points.iter().map(|&(x, y)| DVec2::new(x, y)).collect(),
        closed,
    };
    if let Err(e) = check(&case, &opts) {
        panic!("{e}");
    }
}

#[test]
fn frozen_hexagon_solid_partial_sweep() {
    // A solid whose cut faces are non-trivial, swept 90° from 45°: volume = S·sin(δ)·∫∫x dA exactly.
    run(
        &[(0.0, 0.0), (1.0, 0.2), (1.2, 1.0), (0.5, 1.3), (0.0, 2.0)],
        false,
        Family::Solid,
        RevolveOptions::default()
            .with_segments(7)
            .with_sweep(90.0)
            .with_start(45.0),
    );
}

#[test]
fn frozen_cusp_walk_without_creases() {
    // A 180° fold with creases disabled: sound except for the documented normal-side limitation.
    run(
        &[(1.0, 0.0), (1.0, 1.0), (1.0, 0.5), (1.5, 2.0)],
        false,
        Family::Walk,
        RevolveOptions::default().with_crease(180.0),
    );
}

// ---------------------------------------------------------------------------------------------------------
// Bugs found by the properties (minimal inputs). Each must give a sound mesh or an error.

fn sound_or_error(text: &str, opts: RevolveOptions) {
    let profile = Profile::parse(text).expect("the text is a valid profile");
    match revolve(&profile, &opts) {
        Ok((mesh, report)) => {
            let problems = mesh.problems(1e-6);
            assert!(
                problems.is_empty(),
                "{text:?} with {opts:?}:\n{problems:?}\nreport: {report}"
            );
        }
        Err(e) => assert!(!e.to_string().is_empty()),
    }
}

#[test]
fn bug_features_below_f32_resolution_give_inverted_or_dropped_triangles() {
    let q = RevolveOptions::default().with_sweep(90.0);
    // Size ≈ 1.4, so the merge distance is 1.4e-7; at y = 100 one f32 step is 7.6e-6, so the two middle
    // points coincide in the file. Got: "edge 64-0 has only one triangle" (a hole), a cut-face normal on
    // the wrong side, and "dropped 1 triangle(s) of zero area in f32".
    sound_or_error("0 100\n1 100\n0.9999998 100.0000002\n0 101\n", q);
    sound_or_error("0 1000\n1 1000\n0.99997 1000.00003\n0 1001\n", q);
    // Found by proptest (random solid, S = 3, sweep 1°): points 3.4e-7 apart at y ≈ −4.4.
    sound_or_error(
        "0 -4.278837348679783\n0.504684408597344 -4.380541444858073\n\
         0.5046841556517297 -4.380541218936678\n0 -3.678837348679783\n",
        q.with_segments(3).with_sweep(1.0),
    );
    // Found by proptest (random closed profile, shrunk by hand): the second point is 2.3e-7 from the first
    // (30 f32 steps, 3e-6 of the size), almost on the segment to the third. Got: the cut-face triangle of
    // the first three points is inverted in f32 ("vertex 650 normal [0.0, 0.0, 1.0] is not on the outer
    // side of the face").
    sound_or_error(
        "closed\n0.07110317086446868 0.021310332056756358\n0.07110329010544374 0.021310528328059634\n\
         0.08221464511750166 0.03959988002495912\n0.06814960483480031 0.018635819498745185\n\
         0.053773514162818926 -0.016881825071855948\n0.09019937253654378 0.03208412843820432\n",
        q,
    );
    // Found by proptest (random solid, shrunk by hand): a region 2e-5 wide and 0.03 tall; the last three
    // points are collinear to 1e-10. Got: "vertex 23 normal [-0.9773826, 0.0, -0.21147877] is not on the
    // outer side of the face" (the start cut face at −102.2°).
    sound_or_error(
        "0 -0.10273270111727417\n1.9887839482259814e-5 -0.08535925638809316\n\
         1.9881417357808227e-5 -0.0853553673163843\n0 -0.07331569752155878\n",
        q.with_segments(3)
            .with_sweep(1.0)
            .with_start(-102.20902595995265),
    );
    // Not only cut faces (found by proptest, random solid, shrunk by hand; full sweep): the fourth point
    // is 2.9e-7 from the third (size 0.87, so the merge distance is 8.7e-8; one f32 step at y = −4.7 is
    // 4.8e-7). With creases at 60° the third point is smooth and its normal is the long segment's; the
    // tiny strip's f32 face points elsewhere. Got: "vertex 4 normal [0.9999936, 0.0035783732, 0.0] is
    // not on the outer side of the face" (S = 3; the same at S = 64).
    let tiny = "0 -5.3\n0.6731644741565895 -4.719858238815848\n0.6730843842857981 -4.697546165436564\n\
                0.6730846322019776 -4.697546021113023\n0 -4.7\n";
    for s in [3, 64] {
        sound_or_error(
            tiny,
            RevolveOptions::default().with_segments(s).with_crease(60.0),
        );
    }
}

#[test]
fn bug_folded_cut_face_regions_are_not_detected() {
    let q = RevolveOptions::default().with_sweep(90.0);
    // A solid whose side folds straight back down: got "edge 388-454 has only one triangle".
    sound_or_error("0 0\n1 0\n1 1\n1 0.5\n0 2\n", q);
    // An open profile folding back on itself, capped: got a hole.
    sound_or_error("1 0\n1 2\n1 1\n", q.with_caps(true));
    // The same fold on a slant: got a cut-face triangle whose normal is on the wrong side.
    sound_or_error("1 0\n1.3 3\n1.2 2\n", q.with_caps(true));
    // Found by proptest (random walk, S = 3, sweep 1°, caps).
    sound_or_error(
        "213.7666277392541 261.20986096817836\n215.7378445203117 347.0810514152608\n\
         215.12641697212266 320.4457204158139\n",
        q.with_segments(3).with_sweep(1.0).with_caps(true),
    );
    // A solid that starts along the axis (here: a point 1e-300 off it, snapped): got "edge 256-322 has
    // only one triangle".
    sound_or_error("0 0\n1e-300 0.5\n1 1\n0 2\n", q);
    sound_or_error("0 0\n0 0.5\n1 1\n0 2\n", q);
}

#[test]
fn bug_zero_area_solids_are_accepted() {
    let full = RevolveOptions::default();
    // Closed profiles whose points are collinear: got "closed mesh has signed volume 0".
    sound_or_error("closed\n1 0\n2 0\n3 0\n", full);
    sound_or_error("closed\n1 0\n1 1\n1 2\n", full);
    sound_or_error("closed\n1 0\n1 1\n1 2\n", full.with_sweep(90.0));
    // Both ends on the axis, out and straight back: got "directed edge 100->0 is used 2 times".
    sound_or_error("0 0\n1 0\n0 0\n", full);
    sound_or_error("0 0\n1 0\n0.5 0\n0 0\n", full);
    // Entirely on the axis: got Ok with 0 triangles, marked closed, volume 0.
    sound_or_error("0 0\n0 1\n0 2\n", full);
    // Found by proptest (random closed profile, S = 3, sweep 1°): a sliver thinner than f32 resolution.
    sound_or_error(
        "closed\n0.001380510038298856 0.00014435654839355997\n\
         0.0013183760626605003 0.00046222006534021447\n0.001318376109961716 0.0004622197536558487\n",
        full.with_segments(3).with_sweep(1.0),
    );
}

#[test]
fn bug_caps_crossing_the_profile_are_accepted_with_a_full_sweep() {
    // Each profile rises above its off-axis end and comes back down, so the end cap's disk crosses the
    // surface. Found by proptest (the third one, shrunk): got "closed mesh has signed volume
    // -0.004288998219452315 <= 0" with S = 3.
    for text in [
        "0 0\n1 0.3\n2 0.25\n",
        "1 0\n1 1\n2 0.5\n",
        "0 0\n0.9546960480914916 0.29758268726269754\n1.9537867629476953 0.25494768417696784\n",
    ] {
        let profile = Profile::parse(text).unwrap();
        let caps = RevolveOptions::default().with_caps(true).with_segments(3);
        assert!(
            matches!(
                revolve(&profile, &caps.with_sweep(90.0)),
                Err(RevolveError::CutFace { .. })
            ),
            "{text:?}: a partial sweep is refused"
        );
        let full = revolve(&profile, &caps);
        assert!(
            full.is_err(),
            "{text:?}: accepted with a full sweep: {}",
            full.map(|(m, r)| format!("{r}; volume {}", m.signed_volume()))
                .unwrap()
        );
    }
}
