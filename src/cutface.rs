//! Cut faces: the flat faces that close a partial sweep of a solid, triangulated in the profile's plane.
//!
//! Stages: [`simplify`] (only for outlines denser than a cut face can resolve in f32) → [`triangulate`]
//! (spade's constrained Delaunay triangulation, inside/outside by topology) → sliver flips → a coverage check.
//!
//! Rules:
//! - A cut face uses every point of the outline it is given, so it joins the body vertex for vertex and the
//!   mesh stays watertight. An outline is simplified only as a whole profile (the body loses the same points).
//! - Any triangulation of a polygon without inner points has at least two *ears* (three consecutive outline
//!   points). On a densely sampled smooth curve an ear is thinner than f32 can store: a 40 000-point half
//!   circle's middle point sags 7.7e-10 from its neighbours' chord, 1/150 of an f32 step. No triangulation
//!   of such an outline survives f32 rounding, so [`simplify`] first drops the points that lie within
//!   `d` of the chord through their kept neighbours; every ear then sags by about `d` or more.
//! - Simplification is linear: one pass that grows each chord while a *wedge* of directions from its
//!   anchor still passes within `d` of every point in between (Zhao and Saalfeld's sleeve fitting), so a
//!   10⁶-point outline reduces in milliseconds and the triangulation sees only the kept points.

use glam::DVec2;
use spade::{
    AngleLimit, ConstrainedDelaunayTriangulation, InsertionError, Point2, RefinementParameters,
    Triangulation,
};

use crate::profile::signed_area;

/// The bounding box of `pts`: (lower-left, upper-right).
pub(crate) fn bounds2(pts: &[DVec2]) -> (DVec2, DVec2) {
    pts.iter().fold(
        (DVec2::splat(f64::INFINITY), DVec2::splat(f64::NEG_INFINITY)),
        |(lo, hi), p| (lo.min(*p), hi.max(*p)),
    )
}

/// Triangulates a simple counter-clockwise polygon with spade's constrained Delaunay triangulation,
/// keeping only triangles inside it; each triangle is counter-clockwise, as indices into `poly`.
/// The error is the reason in plain words (the caller names the profile).
pub(crate) fn triangulate(poly: &[DVec2]) -> Result<Vec<[usize; 3]>, String> {
    let err = |why: String| why;
    let (lo, hi) = bounds2(poly);
    let size = (hi - lo).length();
    // spade rejects coordinates below ~1e-292 in magnitude unless exactly 0: flush values that are
    // negligible against the polygon's size (far below the merge tolerance, so no points collide).
    let flush = |c: f64| if c.abs() < size * 1e-15 { 0.0 } else { c };
    let verts: Vec<Point2<f64>> = poly
        .iter()
        .map(|p| Point2::new(flush(p.x), flush(p.y)))
        .collect();
    let n = verts.len();
    // A region that folds straight back on itself (a 180° cusp) has a zero-width spike no face can fill.
    for i in 0..n {
        let (a, b) = (poly[i] - poly[(i + n - 1) % n], poly[(i + 1) % n] - poly[i]);
        if a.perp_dot(b).abs() <= 1e-9 * a.length() * b.length() && a.dot(b) < 0.0 {
            return Err(err(format!(
                "the profile folds back on itself at ({}, {})",
                poly[i].x, poly[i].y
            )));
        }
    }
    let edges: Vec<[usize; 2]> = (0..n).map(|i| [i, (i + 1) % n]).collect();
    let mut conflicts = 0usize;
    let mut cdt =
        ConstrainedDelaunayTriangulation::<Point2<f64>>::try_bulk_load_cdt(verts, edges, |_| {
            conflicts += 1
        })
        .map_err(|e| {
            err(match e {
                InsertionError::TooSmall | InsertionError::TooLarge => {
                    "a coordinate is outside the range the triangulation handles".to_string()
                }
                InsertionError::NAN => "a coordinate is not a number".to_string(),
            })
        })?;
    if cdt.num_vertices() != n {
        return Err(err("the profile passes through the same point twice".into()));
    }
    if conflicts > 0 {
        return Err(err(format!(
            "the profile crosses itself ({conflicts} crossing segment(s))"
        )));
    }
    // Inside/outside by topology, not geometry: spade floods from the hull and toggles at constraint
    // edges. (A centroid test misjudges the slivers that near-collinear boundary points produce.) No
    // refinement is done: angle limit 0 and no extra vertices.
    let params = RefinementParameters::<f64>::new()
        .exclude_outer_faces(true)
        .keep_constraint_edges()
        .with_angle_limit(AngleLimit::from_deg(0.0))
        .with_max_additional_vertices(0);
    let result = cdt.refine(params);
    if cdt.num_vertices() != n {
        return Err(err("internal: the triangulation added vertices".into()));
    }
    let excluded: std::collections::HashSet<_> = result.excluded_faces.into_iter().collect();
    let mut tris = Vec::new();
    for face in cdt.inner_faces() {
        if excluded.contains(&face.fix()) {
            continue;
        }
        let idx = face.vertices().map(|v| v.index());
        let [a, b, c] = idx.map(|i| poly[i]);
        let area = (b - a).perp_dot(c - a);
        if area > 0.0 {
            tris.push(idx);
        } else if area < 0.0 {
            tris.push([idx[0], idx[2], idx[1]]);
        }
    }
    // Slivers are measured against what f32 can resolve at these coordinates, not only the region's size.
    let max_abs = poly
        .iter()
        .fold(0.0f64, |m, p| m.max(p.x.abs()).max(p.y.abs()));
    let height = (SLIVER_HEIGHT * size).max(SLIVER_F32_STEPS * f64::from(f32::EPSILON) * max_abs);
    // A sliver that cannot be flipped away is kept: the final check on the stored f32 corners refuses the
    // mesh only if rounding really turned it over.
    flip_slivers(poly, &mut tris, height);
    // The faces must tile the region exactly: a shortfall means the profile overlaps itself.
    let covered: f64 = tris
        .iter()
        .map(|t| 0.5 * (poly[t[1]] - poly[t[0]]).perp_dot(poly[t[2]] - poly[t[0]]))
        .sum();
    let area = signed_area(poly);
    if (covered - area).abs() > 1e-9 * area.abs() {
        return Err(err(format!(
            "the profile overlaps itself (faces cover {covered} of an area of {area})"
        )));
    }
    Ok(tris)
}

/// Relative height below which a cut-face triangle counts as a sliver: well above the f32 rounding of the
/// stored corners (≈ 6e-8 of the coordinates), so no sliver can change orientation or collapse in the file.
const SLIVER_HEIGHT: f64 = 1e-6;
/// The same floor in f32 steps of the largest coordinate, for regions far from the origin.
const SLIVER_F32_STEPS: f64 = 16.0;

/// Flips away slivers of the cut-face triangulation. Collinear points along a straight stretch of the
/// profile (a cylinder's side, a flat base) make the CDT emit near-zero-area triangles whose orientation
/// f32 rounding could reverse; each such triangle's longest edge is flipped with its neighbour across it
/// (a Lawson flip), which keeps every boundary edge and so the welded mesh closed. Bounded: at most a few
/// passes over the triangles.
fn flip_slivers(pts: &[DVec2], tris: &mut [[usize; 3]], height: f64) {
    use std::collections::HashMap;
    let area2 = |t: [usize; 3]| (pts[t[1]] - pts[t[0]]).perp_dot(pts[t[2]] - pts[t[0]]);
    let sliver = |t: [usize; 3]| {
        let longest = (0..3)
            .map(|k| (pts[t[(k + 1) % 3]] - pts[t[k]]).length())
            .fold(0.0, f64::max);
        area2(t) <= height * longest
    };
    let mut owner: HashMap<(usize, usize), usize> = HashMap::with_capacity(3 * tris.len());
    for (i, t) in tris.iter().enumerate() {
        for k in 0..3 {
            owner.insert((t[k], t[(k + 1) % 3]), i);
        }
    }
    for _pass in 0..8 {
        let mut changed = false;
        for i in 0..tris.len() {
            let t = tris[i];
            if !sliver(t) {
                continue;
            }
            // Rotate so that (a, b) is the longest edge and c the opposite corner.
            let k = (0..3)
                .max_by(|&p, &q| {
                    let lp = (pts[t[(p + 1) % 3]] - pts[t[p]]).length();
                    let lq = (pts[t[(q + 1) % 3]] - pts[t[q]]).length();
                    lp.total_cmp(&lq)
                })
                .unwrap();
            let (a, b, c) = (t[k], t[(k + 1) % 3], t[(k + 2) % 3]);
            let Some(&j) = owner.get(&(b, a)) else {
                continue;
            };
            let u = tris[j];
            let m = (0..3).find(|&m| u[m] != a && u[m] != b).unwrap();
            let d = u[m];
            let (t1, t2) = ([c, a, d], [c, d, b]);
            if area2(t1) <= 0.0 || area2(t2) <= 0.0 || (sliver(t1) && sliver(t2)) {
                continue;
            }
            for tri in [t, u] {
                for e in 0..3 {
                    owner.remove(&(tri[e], tri[(e + 1) % 3]));
                }
            }
            tris[i] = t1;
            tris[j] = t2;
            for (idx, tri) in [(i, t1), (j, t2)] {
                for e in 0..3 {
                    owner.insert((tri[e], tri[(e + 1) % 3]), idx);
                }
            }
            changed = true;
        }
        if !changed {
            break;
        }
    }
}

/// Points whose deviation from their kept neighbours' chord is below `d` are dropped: a keep mask over the
/// open chain `pts` (for a closed profile pass the chain with its first point repeated at the end), in
/// which every `fixed` point and both ends are kept.
///
/// Each kept chord `p[a] → p[b]` satisfies: every point between lies within `d` of the segment, and the
/// points' distances from `p[a]` never decrease (so the chain runs along the chord instead of doubling
/// back). Linear time: a chord grows one point at a time while the direction to its end stays inside the
/// wedge `θ_k ± asin(d / r_k)` of every point k it passes.
pub(crate) fn simplify(pts: &[DVec2], fixed: &[bool], d: f64) -> Vec<bool> {
    let m = pts.len();
    let mut keep = vec![false; m];
    if m == 0 {
        return keep;
    }
    keep[0] = true;
    keep[m - 1] = true;
    let mut a = 0;
    while a + 1 < m {
        let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut reference: Option<DVec2> = None;
        let mut r_prev = 0.0f64;
        let mut end = a + 1;
        let mut j = a + 1;
        while j < m {
            let v = pts[j] - pts[a];
            let r = v.length();
            // The direction to p[j] as an angle from the first direction seen beyond d (no wrap-around:
            // the wedge stays within asin(d / r) of that direction).
            let theta = match reference {
                Some(u) => u.perp_dot(v).atan2(u.dot(v)),
                None => 0.0,
            };
            let inside = r <= d || (theta >= lo && theta <= hi);
            if !inside || r < r_prev {
                break;
            }
            end = j;
            if fixed[j] {
                break;
            }
            if r > d {
                if reference.is_none() {
                    reference = Some(v / r);
                }
                let half = (d / r).asin();
                lo = lo.max(theta - half);
                hi = hi.min(theta + half);
            }
            r_prev = r;
            j += 1;
        }
        keep[end] = true;
        a = end;
    }
    keep
}

#[cfg(test)]
mod tests {
    use super::*;

    fn half_circle(n: usize) -> Vec<DVec2> {
        (0..n)
            .map(|i| {
                let t =
                    -std::f64::consts::FRAC_PI_2 + std::f64::consts::PI * i as f64 / (n - 1) as f64;
                DVec2::new(t.cos().max(0.0), t.sin())
            })
            .collect()
    }

    /// Distance from `p` to the segment `ab`.
    fn to_segment(p: DVec2, a: DVec2, b: DVec2) -> f64 {
        let ab = b - a;
        let t = ((p - a).dot(ab) / ab.length_squared()).clamp(0.0, 1.0);
        (a + ab * t - p).length()
    }

    #[test]
    fn simplify_keeps_every_dropped_point_within_d_of_its_chord() {
        for &(n, d) in &[(1000usize, 1e-4), (100_000, 1e-5), (100_000, 1e-3)] {
            let pts = half_circle(n);
            let keep = simplify(&pts, &vec![false; n], d);
            let kept: Vec<usize> = (0..n).filter(|&i| keep[i]).collect();
            assert!(keep[0] && keep[n - 1]);
            let mut worst = 0.0f64;
            for w in kept.windows(2) {
                for k in w[0]..=w[1] {
                    worst = worst.max(to_segment(pts[k], pts[w[0]], pts[w[1]]));
                }
            }
            assert!(worst <= d * (1.0 + 1e-9), "n {n} d {d}: {worst}");
            // A circle's chord of sagitta d spans 2·sqrt(2·d) rad: the pass keeps at most about twice the
            // optimum (each chord ends where the next point leaves the wedge, at least half the best chord).
            let optimal = (std::f64::consts::PI / (2.0 * (2.0 * d).sqrt())).ceil() as usize;
            assert!(
                kept.len() >= optimal && kept.len() <= 2 * optimal + 2,
                "n {n} d {d}: {} kept, optimum {optimal}",
                kept.len()
            );
        }
    }

    #[test]
    fn simplify_keeps_fixed_points_and_corners() {
        // An L: 1000 points up the y axis' parallel x = 1, then 1000 along y = 1 back to x = 0.
        let mut pts: Vec<DVec2> = (0..1000)
            .map(|i| DVec2::new(1.0, i as f64 / 999.0))
            .collect();
        pts.extend((1..1000).map(|i| DVec2::new(1.0 - i as f64 / 999.0, 1.0)));
        let mut fixed = vec![false; pts.len()];
        fixed[500] = true;
        let keep = simplify(&pts, &fixed, 1e-6);
        let kept: Vec<usize> = (0..pts.len()).filter(|&i| keep[i]).collect();
        assert_eq!(kept, vec![0, 500, 999, pts.len() - 1]);
    }

    #[test]
    fn simplify_never_lets_a_chord_double_back() {
        // A hairpin narrower than d: its tip must stay, or the chord would run back over the chain.
        let pts = vec![
            DVec2::new(0.0, 0.0),
            DVec2::new(1.0, 0.0),
            DVec2::new(2.0, 0.0),
            DVec2::new(1.0, 1e-9),
            DVec2::new(0.5, 1e-9),
        ];
        let keep = simplify(&pts, &[false; 5], 1e-6);
        assert!(keep[2], "{keep:?}");
    }

    #[test]
    fn a_dense_half_disc_triangulates_once_simplified() {
        let pts = half_circle(200_000);
        let step = f64::from(f32::EPSILON);
        let keep = simplify(&pts, &vec![false; pts.len()], 64.0 * step);
        let kept: Vec<DVec2> = (0..pts.len())
            .filter(|&i| keep[i])
            .map(|i| pts[i])
            .collect();
        let tris = triangulate(&kept).unwrap();
        assert_eq!(tris.len(), kept.len() - 2);
    }
}
