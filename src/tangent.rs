//! Tangent estimators and in-plane normals (SPEC §3, the lecture's construction).
//!
//! For each profile point the estimator gives a tangent `T = (tx, ty)`; the in-plane normal is
//! `N_z = normalize(T_z × T) = normalize(ty, −tx)` with `T_z = (0, 0, −1)`, which points to the right of the
//! direction of travel: the outside.
//!
//! | estimator  | formula at an interior point `i`                                  | order of the normal's error |
//! |------------|-------------------------------------------------------------------|-----------------------------|
//! | `forward`  | `C[i+1] − C[i]`                                                   | 1 (h)                        |
//! | `central`  | `C[i+1] − C[i−1]` (the lecture's)                                 | 2 on uniform spacing, 1 otherwise |
//! | `weighted` | derivative of the parabola through the three points: `h−·u+ + h+·u−` | 2 on any spacing; exact on circles |
//! | `analytic` | the curve's exact derivative (profiles built from a [`crate::profile::Shape`]) | exact |
//!
//! `u±` are the unit chord directions and `h±` the chord lengths. Ends of open profiles and both sides of
//! a crease use one-sided tangents: the chord for `forward`/`central`, the one-sided three-point parabola
//! `(2h₁+h₂)·u₁ − h₁·u₂` for `weighted` (second order), the exact one-sided derivative for `analytic`.
//! A point is a **crease** where the profile turns by more than the crease angle; it gets two tangents.

use glam::DVec2;
use std::fmt;
use std::str::FromStr;

/// How tangents are estimated from the profile's points.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Estimator {
    /// Forward difference `C[i+1] − C[i]` (backward at the last point): first order.
    Forward,
    /// Central difference `C[i+1] − C[i−1]`, the lecture's: second order on uniform spacing only.
    #[default]
    Central,
    /// Three-point parabola through `C[i−1], C[i], C[i+1]` with chord-length spacing: second order on any
    /// spacing, exact on circles.
    Weighted,
    /// The profile's exact derivative; needs an analytic profile.
    Analytic,
}

impl Estimator {
    /// All estimators, in order of increasing accuracy.
    pub const ALL: [Estimator; 4] = [
        Estimator::Forward,
        Estimator::Central,
        Estimator::Weighted,
        Estimator::Analytic,
    ];

    /// The estimator's name as the CLI spells it.
    pub fn name(self) -> &'static str {
        match self {
            Estimator::Forward => "forward",
            Estimator::Central => "central",
            Estimator::Weighted => "weighted",
            Estimator::Analytic => "analytic",
        }
    }
}

impl fmt::Display for Estimator {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Estimator {
    type Err = crate::names::UnknownName;

    /// Parses `forward`, `central`, `weighted` or `analytic` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = Estimator::ALL;
        let expected = "forward, central, weighted or analytic";
        crate::names::find(&all, Estimator::name, s, "estimator", expected)
    }
}

/// The tangent(s) at one profile point.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum PointTangent {
    /// One tangent (not necessarily unit length).
    Smooth(DVec2),
    /// A crease: the one-sided tangents of the incoming and the outgoing segment.
    Crease {
        /// Tangent of the segment that arrives at the point.
        incoming: DVec2,
        /// Tangent of the segment that leaves it.
        outgoing: DVec2,
    },
}

/// In-plane unit normal from a tangent: `normalize(ty, −tx)` (SPEC §3). `T` must be non-zero and finite.
pub fn normal_of(t: DVec2) -> DVec2 {
    DVec2::new(t.y, -t.x).normalize()
}

/// The turning angle (radians, in [0, π]) between two directions.
pub fn turn_angle(a: DVec2, b: DVec2) -> f64 {
    a.perp_dot(b).atan2(a.dot(b)).abs()
}

/// How close to the crease angle a turn may be and still count as smooth, relative to the angle: a profile
/// sampled to turn by exactly the crease angle (a 12-point torus turns by 30° at every point) computes its turns
/// with rounding errors of about 1e-15, and without this margin some of its points would split and others not.
pub const CREASE_RELATIVE_TOLERANCE: f64 = 1e-9;

/// Whether a turn of `turn` radians is sharper than the `crease` angle: `turn > crease·(1 + 1e-9)`. A turn equal
/// to the crease angle within [`CREASE_RELATIVE_TOLERANCE`] is on the smooth side, the same for every point.
pub fn sharper_than(turn: f64, crease: f64) -> bool {
    turn > crease * (1.0 + CREASE_RELATIVE_TOLERANCE)
}

/// A turn this sharp is a corner whatever its neighbours do (a square's, a lip's pair of right angles).
pub const CORNER_DEG: f64 = 60.0;

/// How much sharper than the mean of its neighbours' turns a turn must be to count as a corner below
/// [`CORNER_DEG`]. A chamfer's turn beside a straight run and a turn like its own is 2× the mean; a smooth
/// curve sampled coarsely stays below 1.6× even where the sampling falls unevenly on a bend (turns of 13°,
/// 31°, 38°: 1.23×).
pub const CORNER_RATIO: f64 = 1.75;

/// Whether a turn sharper than the crease angle is a **corner** (split) rather than the coarse sampling of a
/// smooth curve (kept smooth): a turn sharper than [`CORNER_DEG`], or at least [`CORNER_RATIO`] times the
/// mean of its neighbours' turns (`neighbours`: that mean, the one interior neighbour's turn, or `None` when
/// neither neighbour is an interior point). Sampling a
/// smooth curve coarsely makes neighbouring turns alike; a corner stands next to a straighter run: a cylinder's
/// rim (90° beside 0°), a chamfer's two 53° turns (each beside a straight run). A smooth vase profile sampled
/// with 32 points turns by 30–40° at several neighbouring points, which stay smooth, so their normals follow the
/// curve instead of the chords.
pub fn is_corner(turn: f64, neighbours: Option<f64>) -> bool {
    turn > CORNER_DEG.to_radians() || neighbours.is_none_or(|s| turn >= CORNER_RATIO * s)
}

/// Computes the tangent at every point of a prepared profile: no two consecutive points coincide.
///
/// `derivatives` (per point `[incoming, outgoing]`) is used only by [`Estimator::Analytic`], which then
/// requires it. A point turns into a [`PointTangent::Crease`] when the profile turns there by more than
/// `crease` radians (chords, or the exact one-sided derivatives for `analytic`) and the turn is a corner
/// ([`is_corner`]); the ends of an open profile are never creases. Every returned tangent is finite and non-zero.
pub fn tangents(
    points: &[DVec2],
    closed: bool,
    derivatives: Option<&[[DVec2; 2]]>,
    estimator: Estimator,
    crease: f64,
) -> Vec<PointTangent> {
    let n = points.len();
    let chords = if closed { n } else { n - 1 };
    // Unit chord directions and lengths: chord k goes from point k to point k+1 (mod n).
    let mut u = Vec::with_capacity(chords);
    let mut h = Vec::with_capacity(chords);
    for k in 0..chords {
        let d = points[(k + 1) % n] - points[k];
        let l = d.length();
        h.push(l);
        u.push(d / l);
    }
    let analytic = match (estimator, derivatives) {
        (Estimator::Analytic, Some(d)) => Some(d),
        _ => None,
    };
    let has_in = |i: usize| closed || i > 0;
    let has_out = |i: usize| closed || i + 1 < n;
    let chord_in = |i: usize| (i + chords - 1) % chords; // chord arriving at point i
    let chord_out = |i: usize| i % chords; // chord leaving point i
    // The turn at every point (0 at an open profile's ends).
    let turn: Vec<f64> = (0..n)
        .map(|i| {
            if !(has_in(i) && has_out(i)) {
                return 0.0;
            }
            match analytic {
                Some(d) => turn_angle(d[i][0], d[i][1]),
                None => turn_angle(u[chord_in(i)], u[chord_out(i)]),
            }
        })
        .collect();
    // The turn of a neighbour that has one (an open profile's ends turn nowhere: they are no evidence).
    let neighbour = |i: usize, step: isize| -> Option<f64> {
        let j = i as isize + step;
        let j = if closed {
            j.rem_euclid(n as isize) as usize
        } else if (1..n as isize - 1).contains(&j) {
            j as usize
        } else {
            return None;
        };
        Some(turn[j])
    };
    let is_crease = |i: usize| -> bool {
        let neighbours = match (neighbour(i, -1), neighbour(i, 1)) {
            (Some(a), Some(b)) => Some(0.5 * (a + b)),
            (a, b) => a.or(b),
        };
        has_in(i) && has_out(i) && sharper_than(turn[i], crease) && is_corner(turn[i], neighbours)
    };
    let crease_at: Vec<bool> = (0..n).map(is_crease).collect();
    // Interior of a smooth run: has both neighbours and is no crease.
    let smooth_interior = |i: usize| has_in(i) && has_out(i) && !crease_at[i];

    // One-sided tangent along chord `c1` leaving the point, with `c2` the chord after it when that continues
    // the smooth run: the chord itself, or for `weighted` the three-point parabola `(2h₁+h₂)·u₁ − h₁·u₂`
    // (never zero: |2u₁ − u₂| >= 1). The incoming side is the mirror image: the same formula on the two
    // chords arriving at the point, which gives the tangent along the direction of travel directly.
    let one_sided = |c1: usize, c2: Option<usize>| -> DVec2 {
        if let (Estimator::Weighted, Some(c2)) = (estimator, c2) {
            let (h1, h2) = (h[c1], h[c2]);
            let t = (2.0 * h1 + h2) * u[c1] - h1 * u[c2];
            if t.length() > 0.0 {
                return t;
            }
        }
        u[c1]
    };
    let one_sided_out = |i: usize| -> DVec2 {
        if let Some(d) = analytic {
            return d[i][1];
        }
        let next = (i + 1) % n;
        one_sided(chord_out(i), smooth_interior(next).then(|| chord_out(next)))
    };
    let one_sided_in = |i: usize| -> DVec2 {
        if let Some(d) = analytic {
            return d[i][0];
        }
        let prev = (i + n - 1) % n;
        one_sided(chord_in(i), smooth_interior(prev).then(|| chord_in(prev)))
    };

    (0..n)
        .map(|i| {
            if crease_at[i] {
                return PointTangent::Crease {
                    incoming: one_sided_in(i),
                    outgoing: one_sided_out(i),
                };
            }
            if !has_in(i) {
                return PointTangent::Smooth(one_sided_out(i));
            }
            if !has_out(i) {
                return PointTangent::Smooth(one_sided_in(i));
            }
            let (ci, co) = (chord_in(i), chord_out(i));
            let t = match (estimator, analytic) {
                (_, Some(d)) => d[i][1],
                (Estimator::Forward, _) => u[co] * h[co],
                (Estimator::Central, _) => points[(i + 1) % n] - points[(i + n - 1) % n],
                (Estimator::Weighted, _) | (Estimator::Analytic, None) => {
                    h[ci] * u[co] + h[co] * u[ci]
                }
            };
            PointTangent::Smooth(robust(t, h[ci] + h[co], u[ci], u[co]))
        })
        .collect()
}

/// Falls back when an estimate is (nearly) zero relative to the chords around it (`scale` = their summed
/// length), as at a 180° cusp with creases disabled: first the sum of the unit chords, then the incoming
/// chord, so a tangent is always finite and non-zero.
fn robust(t: DVec2, scale: f64, u_in: DVec2, u_out: DVec2) -> DVec2 {
    let l = t.length();
    if l.is_finite() && l > 1e-12 * scale {
        return t;
    }
    let s = u_in + u_out;
    if s.length() > 1e-9 { s } else { u_in }
}
