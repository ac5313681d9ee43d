//! Accuracy as a parameter: the segment count that meets a distance tolerance or a normal-error bound, instead
//! of a segment count guessed by the user (and, for a built-in `@shape`, the number of profile points).
//!
//! Both errors are measured against the *surface of revolution of the profile polyline* (the surface the mesh
//! approximates; for a profile file it is the only exact surface there is) and computed in `f64` from the
//! prepared profile alone, before any vertex is made.
//!
//! **Chord error.** Between two consecutive profile points `A`, `B` and two consecutive angles, the mesh has a
//! planar quad (an isosceles trapezoid: its corners are symmetric about the wedge's middle plane). Seen in the
//! meridian half-plane `(ρ, y)`, with `ρ` the distance from the axis, the quad covers the region between the
//! profile segment `AB` and the same segment pulled toward the axis by `cos β`, with `β = sweep / (2S)` half the
//! wedge angle: a ring edge's midpoint sits at `(A.x cos β, A.y)`, a radial sag of `A.x·(1 − cos β)`. The
//! distance from the segment is convex over the quad, so it is largest at a corner of that region. The distance
//! from the *polyline* is the smallest of the distances from its segments, and near a corner another segment
//! may be the nearer one: there the largest distance lies on the pulled edge (from `(A.x cos β, A.y)` to
//! `(B.x cos β, B.y)`, the quad's line in the wedge's middle plane) where two segments' lines are equally far
//! (inside a locally convex profile the distance is the smallest of the lines' distances, linear along that
//! edge, so its largest value is at an end of the edge or at such a crossing; outside one the distance is
//! convex, largest at a corner). The chord error is therefore the largest distance from the polyline, over
//! every strip, of the two ring-edge midpoints, the diagonal's midpoint `(√(m² cos² β + (Δx/2)² sin² β), ȳ)`
//! and the points of the pulled edge equally far from the lines of two of the segments `k − 1`, `k`, `k + 1`
//! and those nearest to the corners. Each point's distance is measured to the strip's own segment and to the
//! segments on each side for as long as the profile stays within reach of the point (see
//! `Outline::distance_near`): the nearest parts of the surface, unless the profile comes back within the
//! chord error of itself. For a profile whose widest strip runs parallel to the axis this is
//! `x_max·(1 − cos β)`, about `x_max·β²/2`: halving the error costs √2 times the segments.
//!
//! This is exact while the quads stay clear of the profile's medial axis. A quad pulled in past it (a few
//! segments around a thin part: a torus's tube of radius 0.3 at 4 segments is crossed through its centre) is
//! deepest inside, and the chord error then comes out low; such a mesh no longer resembles the surface.
//!
//! **Faceted normal error.** Each quad is planar, so its face normal is its segment's in-plane normal `n`
//! turned to the wedge's middle angle, and the surface's normal at the quad's sides is the same `n` turned by
//! `±β`: the angle between them is `acos(n_ρ²·cos β + n_y²)`, largest for the segment most nearly parallel to the
//! axis (`β` itself for a vertical one).
//!
//! Both are non-increasing in `S`, so the smallest `S` that meets a bound is found by bisection, and `S − 1`
//! misses it. [`Shape`]s also pick their point count: see [`shape_points_for_tolerance`] and
//! [`shape_points_for_normal_error`].

use glam::DVec2;
use rayon::prelude::*;

use crate::profile::Shape;
use crate::tangent::normal_of;

/// The largest segment count the search considers when it reports how many a bound would need (far beyond
/// what any mesh can hold: 2⁴⁰).
pub const SEARCH_LIMIT: u64 = 1 << 40;

/// The largest point count [`shape_points_for_tolerance`] and [`shape_points_for_normal_error`] consider: the
/// most a shape is sampled with, [`Shape::MAX_POINTS`].
pub const MAX_SHAPE_POINTS: usize = Shape::MAX_POINTS;

/// Strips shorter than this many profile points are measured on the calling thread.
const PARALLEL_MIN: usize = 4096;

/// The most segments [`Outline::distance_near`] walks on each side of a strip. Past it the distance found so
/// far is kept: an upper bound, so the chord error can only come out larger (more segments, never fewer).
const NEAR_WALK: usize = 16;

/// A profile polyline in the meridian half-plane, `x` the distance from the axis, as the mesh revolves it.
#[derive(Debug, Clone, Copy)]
pub struct Outline<'a> {
    /// The points, in order.
    pub points: &'a [DVec2],
    /// Whether the last point joins the first.
    pub closed: bool,
}

impl Outline<'_> {
    /// Number of segments (strips) of the outline.
    fn segment_count(&self) -> usize {
        let n = self.points.len();
        if n < 2 {
            0
        } else if self.closed {
            n
        } else {
            n - 1
        }
    }

    /// The `k`th segment, or `None` past an open outline's ends.
    fn segment(&self, k: isize) -> Option<(DVec2, DVec2)> {
        let n = self.points.len() as isize;
        let m = self.segment_count() as isize;
        if m == 0 {
            return None;
        }
        let k = if self.closed {
            k.rem_euclid(m)
        } else if (0..m).contains(&k) {
            k
        } else {
            return None;
        };
        Some((self.points[k as usize], self.points[((k + 1) % n) as usize]))
    }

    /// Distance from `p` to the outline near strip `k`: its own segment, then the segments on each side in
    /// turn, for as long as the outline stays within `|p − end| + best` of the strip's end it leaves from (the
    /// farthest from that end a segment nearer to `p` than the best distance so far can reach; the outline is
    /// taken not to come back once it has left), at most [`NEAR_WALK`] segments each way.
    ///
    /// Why more than the two neighbours: with few segments a ring-edge midpoint is pulled far toward the axis,
    /// past several short segments of the profile (a cone's ring at its rim, pulled in by half at 3 segments,
    /// lies on its base several segments away): measured against the neighbours only, its distance, and so the
    /// segment count, came out too large.
    ///
    /// Returns the distance and the (unreduced) index of the segment it was measured to.
    fn distance_near(&self, p: DVec2, k: isize) -> (f64, isize) {
        let Some((a, b)) = self.segment(k) else {
            return (f64::INFINITY, k);
        };
        let mut best = (segment_distance(p, a, b), k);
        let steps = NEAR_WALK.min(self.segment_count().saturating_sub(1)) as isize;
        for (dir, end) in [(-1, a), (1, b)] {
            let from_end = p.distance(end);
            for i in 1..=steps {
                let j = k + dir * i;
                let Some((s, e)) = self.segment(j) else {
                    break;
                };
                let d = segment_distance(p, s, e);
                if d < best.0 {
                    best = (d, j);
                }
                // The next segment starts at this one's far end: stop once that is out of reach.
                let far = if dir < 0 { s } else { e };
                if far.distance(end) > from_end + best.0 {
                    break;
                }
            }
        }
        best
    }

    /// The largest value of `strip(k)` over every strip.
    fn max_over_strips(&self, strip: impl Fn(isize) -> f64 + Sync) -> f64 {
        let m = self.segment_count();
        let f = |k: usize| strip(k as isize);
        if m < PARALLEL_MIN {
            (0..m).map(f).fold(0.0, f64::max)
        } else {
            (0..m).into_par_iter().map(f).reduce(|| 0.0, f64::max)
        }
    }
}

/// Distance from `p` to the segment `a`–`b`.
pub fn segment_distance(p: DVec2, a: DVec2, b: DVec2) -> f64 {
    let d = b - a;
    let len2 = d.length_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(d) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + t * d)).length()
}

/// Half the wedge angle, `β = sweep / (2S)`, in radians.
fn half_wedge(sweep_deg: f64, segments: u64) -> f64 {
    0.5 * sweep_deg.to_radians() / segments as f64
}

/// The chord error of revolving `outline` by `sweep_deg` degrees in `segments` segments: the mesh's largest
/// distance from the surface of revolution of the outline, in the profile's units (see the module docs for the
/// formula and where it is attained).
pub fn chord_error(outline: Outline<'_>, sweep_deg: f64, segments: u64) -> f64 {
    let beta = half_wedge(sweep_deg, segments);
    let (sin, cos) = beta.sin_cos();
    outline.max_over_strips(|k| {
        let Some((a, b)) = outline.segment(k) else {
            return 0.0;
        };
        let near = |p: DVec2| outline.distance_near(p, k);
        let m = 0.5 * (a.x + b.x);
        let half_dx = 0.5 * (b.x - a.x);
        let diagonal = DVec2::new(
            (m * m * cos * cos + half_dx * half_dx * sin * sin).sqrt(),
            0.5 * (a.y + b.y),
        );
        let ring_a = DVec2::new(a.x * cos, a.y);
        let ring_b = DVec2::new(b.x * cos, b.y);
        let mut worst = 0.0f64;
        // The segments whose lines can cross on the pulled edge: the strip's own, its neighbours, and the
        // nearest to each corner (no allocation: this runs for every strip at every count tried).
        let mut nearest = [k - 1, k, k + 1, 0, 0, 0];
        let mut count = 3;
        for p in [ring_a, ring_b, diagonal] {
            let (d, j) = near(p);
            worst = worst.max(d);
            if !nearest[..count].contains(&j) {
                nearest[count] = j;
                count += 1;
            }
        }
        let nearest = &nearest[..count];
        // Where the pulled edge `ring_a → ring_b` is equally far from the lines of two of those segments
        // (module docs). Without these, a strip whose neighbour is nearer at its deepest corner was measured at
        // its corners only: a cone's side strip at the rim, whose corner `(r cos β, 0)` lies on the base, came
        // out ~1% shallower than the mesh, so the mesh could exceed the tolerance.
        // A line's signed distance along the edge, `c + u·d` at `ring_a.lerp(ring_b, u)`.
        let along = |j: isize| {
            let (s, e) = outline.segment(j).filter(|(s, e)| s != e)?;
            let n = normal_of(e - s);
            Some((n.dot(ring_a - s), n.dot(ring_b - ring_a)))
        };
        let mut lines = [None; 6];
        for (line, &j) in lines.iter_mut().zip(nearest) {
            *line = along(j);
        }
        for (i, li) in lines[..count].iter().enumerate() {
            let Some((ci, di)) = *li else { continue };
            for &(cj, dj) in lines[i + 1..count].iter().flatten() {
                for sign in [1.0, -1.0] {
                    let u = (sign * cj - ci) / (di - sign * dj);
                    if u > 0.0 && u < 1.0 {
                        let p = ring_a.lerp(ring_b, u);
                        // No farther than the strip's own segment: only then worth the walk.
                        if segment_distance(p, a, b) > worst {
                            worst = worst.max(near(p).0);
                        }
                    }
                }
            }
        }
        worst
    })
}

/// The faceted normal error of revolving `outline` by `sweep_deg` in `segments` segments, in radians: the
/// largest angle between a triangle's face normal and the surface's normal at its corners (module docs).
pub fn faceted_normal_error(outline: Outline<'_>, sweep_deg: f64, segments: u64) -> f64 {
    let beta = half_wedge(sweep_deg, segments);
    let (sin_beta, cos_beta) = beta.sin_cos();
    let versine = 2.0 * (0.5 * beta).sin().powi(2); // 1 − cos β, without cancellation
    outline.max_over_strips(|k| {
        let Some((a, b)) = outline.segment(k) else {
            return 0.0;
        };
        if a.x == 0.0 && b.x == 0.0 {
            return 0.0; // along the axis: no surface
        }
        let n = normal_of(b - a);
        // The angle between `(n_ρ, n_y, 0)` and `(n_ρ cos β, n_y, n_ρ sin β)` as atan2(|cross|, dot):
        // `acos(n_ρ² cos β + n_y²)` loses half the digits for small angles (at 1e-4° it chose ~100
        // segments too many of 1.6 million, at 2e-5° 18 thousand of 9 million).
        let cross = n.x.abs() * (sin_beta * sin_beta + (n.y * versine).powi(2)).sqrt();
        cross.atan2(n.x * n.x * cos_beta + n.y * n.y)
    })
}

/// Why no segment count (or point count) meets a bound.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ToleranceError {
    /// The bound is not a positive finite number (or, for an angle, not below 90°).
    #[error("{name} {value} is out of range: expected {rule}")]
    BadBound {
        /// The flag or option.
        name: &'static str,
        /// Its value as given.
        value: String,
        /// What is allowed.
        rule: &'static str,
    },
    /// Meeting the bound needs more segments than a mesh may have.
    #[error(
        "{name} {value} needs {needed} segments, more than the {limit} a mesh may have: ask for a larger {name}"
    )]
    TooManySegments {
        /// The flag or option.
        name: &'static str,
        /// Its value as given.
        value: String,
        /// The segments it would need (or "more than 2^40").
        needed: String,
        /// The largest segment count allowed.
        limit: u64,
    },
    /// Meeting the bound needs more profile points than a shape is sampled with.
    #[error(
        "{name} {value} needs more than {limit} points on the shape's profile: ask for a larger {name}"
    )]
    TooManyPoints {
        /// The flag or option.
        name: &'static str,
        /// Its value as given.
        value: String,
        /// The largest point count considered.
        limit: usize,
    },
}

/// Checks that a tolerance is a positive finite number.
pub fn check_tolerance(name: &'static str, t: f64) -> Result<(), ToleranceError> {
    if t.is_finite() && t > 0.0 {
        Ok(())
    } else {
        Err(ToleranceError::BadBound {
            name,
            value: crate::echo::number(t),
            rule: "a positive distance in the profile's units",
        })
    }
}

/// Checks that a normal-error bound is an angle in degrees strictly between 0 and 90.
pub fn check_angle(name: &'static str, deg: f64) -> Result<(), ToleranceError> {
    if deg.is_finite() && deg > 0.0 && deg < 90.0 {
        Ok(())
    } else {
        Err(ToleranceError::BadBound {
            name,
            value: crate::echo::number(deg),
            rule: "an angle in degrees, 0 < angle < 90",
        })
    }
}

/// The smallest count in `lo..=hi` for which `meets` holds, given that it holds at `hi` and that it is
/// monotone (false then true): plain bisection, so `count − 1` fails whenever `count > lo`. `lo` itself is
/// tried last, not first: the coarsest counts are the costliest to measure (see [`Outline::distance_near`])
/// and are only reached when the answer is near them.
fn smallest_meeting(lo: u64, hi: u64, meets: impl Fn(u64) -> bool) -> u64 {
    // `bad` is a count known to fail, or `lo − 1`, below the range.
    let (mut bad, mut good) = (lo - 1, hi);
    while good - bad > 1 {
        let mid = bad + (good - bad) / 2;
        if meets(mid) {
            good = mid;
        } else {
            bad = mid;
        }
    }
    good
}

/// The smallest segment count, from 3 to `max_segments`, whose `error` is at most `bound`; refused with the
/// count it would need when that is more than `max_segments`.
fn segments_meeting(
    name: &'static str,
    value: f64,
    max_segments: u64,
    error: impl Fn(u64) -> f64,
    bound: f64,
) -> Result<u32, ToleranceError> {
    let meets = |s: u64| error(s) <= bound;
    if meets(max_segments) {
        let s = smallest_meeting(3, max_segments, meets);
        return Ok(u32::try_from(s).unwrap_or(u32::MAX));
    }
    let needed = if meets(SEARCH_LIMIT) {
        smallest_meeting(max_segments + 1, SEARCH_LIMIT, meets).to_string()
    } else {
        format!("more than {SEARCH_LIMIT}")
    };
    Err(ToleranceError::TooManySegments {
        name,
        value: crate::echo::number(value),
        needed,
        limit: max_segments,
    })
}

/// The smallest segment count (3 to `max_segments`) whose [`chord_error`] is at most `tolerance`.
pub fn segments_for_tolerance(
    outline: Outline<'_>,
    sweep_deg: f64,
    tolerance: f64,
    max_segments: u64,
) -> Result<u32, ToleranceError> {
    check_tolerance("tolerance", tolerance)?;
    segments_meeting(
        "tolerance",
        tolerance,
        max_segments,
        |s| chord_error(outline, sweep_deg, s),
        tolerance,
    )
}

/// The smallest segment count (3 to `max_segments`) whose [`faceted_normal_error`] is at most `max_deg`
/// degrees.
pub fn segments_for_normal_error(
    outline: Outline<'_>,
    sweep_deg: f64,
    max_deg: f64,
    max_segments: u64,
) -> Result<u32, ToleranceError> {
    check_angle("max normal error", max_deg)?;
    segments_meeting(
        "max normal error",
        max_deg,
        max_segments,
        |s| faceted_normal_error(outline, sweep_deg, s),
        max_deg.to_radians(),
    )
}

/// The largest distance of the polyline through `shape.profile(n)` from the exact curve, in the shape's units
/// (the *profile error*): each polyline segment is compared with the exact curve at seven points in between
/// (parameters `k/8` of the interval, so the middle, where a circle's chord sags most, is one of them), as the
/// distance of those curve points from the chord. Zero for a polyline shape (cylinder, cone).
pub fn shape_profile_error(shape: &Shape, n: usize) -> f64 {
    if shape.is_polyline() {
        return 0.0;
    }
    let profile = shape.profile(n);
    let pts = profile.points();
    // `Shape::profile` samples a round shape at `k / last`; a closed curve's last interval ends at 1 (= 0).
    let last = if profile.is_closed() {
        pts.len()
    } else {
        pts.len() - 1
    };
    (0..last)
        .map(|k| {
            let (a, b) = (pts[k], pts[(k + 1) % pts.len()]);
            (1..8)
                .map(|j| shape.point_at((k as f64 + j as f64 / 8.0) / last as f64))
                .map(|c| segment_distance(c, a, b))
                .fold(0.0, f64::max)
        })
        .fold(0.0, f64::max)
}

/// The largest angle, in radians, between a segment of the polyline through `shape.profile(n)` and the exact
/// curve's normal at the segment's two ends (the exact normal turns monotonically along each segment's arc, so
/// its ends are the extremes).
pub fn shape_normal_error(shape: &Shape, n: usize) -> f64 {
    let profile = shape.profile(n);
    let pts = profile.points();
    let Some(der) = profile.derivatives() else {
        return 0.0;
    };
    let count = if profile.is_closed() {
        pts.len()
    } else {
        pts.len() - 1
    };
    (0..count)
        .map(|k| {
            let k1 = (k + 1) % pts.len();
            let seg = normal_of(pts[k1] - pts[k]);
            // atan2(|cross|, dot), not acos(dot), which loses half the digits for small angles.
            let angle = |t: DVec2| {
                let n = normal_of(t);
                seg.perp_dot(n).abs().atan2(seg.dot(n))
            };
            angle(der[k][1]).max(angle(der[k1][0]))
        })
        .fold(0.0, f64::max)
}

/// The smallest point count, from 3 (4 for a torus) to [`MAX_SHAPE_POINTS`], whose [`shape_profile_error`] is
/// at most `tolerance`. A polyline shape (cylinder, cone) is exact at any count and gets `None`: keep the
/// count asked for.
pub fn shape_points_for_tolerance(
    shape: &Shape,
    tolerance: f64,
) -> Result<Option<usize>, ToleranceError> {
    check_tolerance("tolerance", tolerance)?;
    shape_points_meeting(shape, "tolerance", tolerance, |n| {
        shape_profile_error(shape, n) <= tolerance
    })
}

/// The smallest point count whose [`shape_normal_error`] is at most `max_deg` degrees; `None` for a polyline
/// shape, whose segments carry the exact normal.
pub fn shape_points_for_normal_error(
    shape: &Shape,
    max_deg: f64,
) -> Result<Option<usize>, ToleranceError> {
    check_angle("max normal error", max_deg)?;
    let bound = max_deg.to_radians();
    shape_points_meeting(shape, "max normal error", max_deg, |n| {
        shape_normal_error(shape, n) <= bound
    })
}

fn shape_points_meeting(
    shape: &Shape,
    name: &'static str,
    value: f64,
    meets: impl Fn(usize) -> bool,
) -> Result<Option<usize>, ToleranceError> {
    if shape.is_polyline() {
        return Ok(None);
    }
    let lo = if matches!(shape, Shape::Torus { .. }) {
        4
    } else {
        3
    };
    let meets = |n: u64| meets(n as usize);
    // Measuring `n` points costs `O(n)`: bracket the answer by doubling from `lo`, so the search costs a small
    // multiple of the answer's own measurement. (It used to measure MAX_SHAPE_POINTS, 16.7M points, first, for
    // every shape given a tolerance: `@sphere --tolerance 1e-3`, 51 points, took 44 s in a debug build.)
    let (mut lo, mut hi) = (lo as u64, lo as u64);
    while !meets(hi) {
        if hi == MAX_SHAPE_POINTS as u64 {
            return Err(ToleranceError::TooManyPoints {
                name,
                value: crate::echo::number(value),
                limit: MAX_SHAPE_POINTS,
            });
        }
        lo = hi + 1;
        hi = (2 * hi).min(MAX_SHAPE_POINTS as u64);
    }
    Ok(Some(smallest_meeting(lo, hi, meets) as usize))
}
