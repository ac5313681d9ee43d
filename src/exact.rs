//! The exact surfaces of the built-in [`Shape`]s, in `f64`: ray intersection, outward normals and distances
//! computed from each shape's closed-form definition, never from a mesh.
//!
//! This is the ground truth that meshes and the rasterizer are measured against: [`crate::reference`] casts one
//! ray per pixel at an [`ExactSurface`], and a mesh's vertex positions and normals can be compared with
//! [`ExactSurface::distance`] and [`ExactSurface::normal_angle`]. It shares nothing with [`crate::raster`].
//!
//! The shapes (full revolutions about +y, as [`Shape::profile`] samples them):
//!
//! - sphere of radius `r` about the origin: `x² + y² + z² = r²`;
//! - ellipsoid: `x²/a² + z²/a² + y²/b² = 1`;
//! - torus: `(√(x²+z²) − R)² + y² = r²` (major `R`, minor `r`);
//! - capped cylinder: the side `ρ = r` for `0 ≤ y ≤ h` and the discs `y = 0`, `y = h`;
//! - cone: the side `ρ = r(1 − y/h)` for `0 ≤ y ≤ h` (apex `(0, h, 0)`) and the base disc `y = 0`;
//!
//! where `ρ = √(x² + z²)` is the distance from the axis. Distances and normals are worked out in the meridian
//! half-plane `(ρ, y)`, where every shape's outline is a circle, an ellipse or a polyline of "parts" (the
//! smooth pieces between creases: a cylinder has three, a cone two, the round shapes one).
//!
//! A [`Shape`] whose parameters are not all finite and positive, or a torus with `minor >= major` (both of
//! which [`Shape::parse`] rejects), has no surface here: rays miss it and its distance is infinite.

use std::f64::consts::PI;

use glam::{DVec2, DVec3};

use crate::profile::Shape;

/// Relative distance (of the shape's size, the radius of [`ExactSurface::bounding_sphere`]) within which a
/// surface part counts as passing through a point, for [`ExactSurface::normal_angle`]. `f64` positions computed
/// on the surface (a ray hit, a parametrised point) lie within ~10⁻¹⁵ of it; 10⁻⁹ leaves room for a few thousand
/// rounding errors while still telling a rim point from a point 10⁻⁹ of the size inside a cap.
const NEAR_PART: f64 = 1e-9;

/// How much larger than [`ExactSurface::bounding_sphere`] the sphere is that rays are clipped to before the
/// shape itself is intersected. Large enough that the rounding of the entry point (about `ε·|origin|`) never
/// puts it inside the surface, small enough that the local origin is O(size) and the polynomials' coefficients
/// stay O(1).
const CLIP_MARGIN: f64 = 1.25;

/// A [`Shape`]'s exact surface, ready for ray queries: the shape plus its bounding sphere.
///
/// Why: the reference renderer and the mesh-accuracy measurements need the true surface, with every query
/// (intersection, normal, distance) exact to `f64` rounding, to tell a mesh's or the rasterizer's error from the
/// truth's.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExactSurface {
    shape: Shape,
    /// Whether the shape's parameters describe a surface (see the module docs).
    valid: bool,
    /// Centre of the enclosing sphere.
    center: DVec3,
    /// Radius of the enclosing sphere: the shape's size for relative tolerances.
    radius: f64,
}

/// A ray's hit on an [`ExactSurface`].
///
/// Why: the reference renderer needs the hit's distance (for its depth), its position (for local lights and
/// viewers) and the exact normal (for shading).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Hit {
    /// Ray parameter: the hit is `origin + t·dir` (in units of the `dir` passed to [`ExactSurface::intersect`]).
    pub t: f64,
    /// The hit point, computed from a local origin near the surface so that it lies on the surface to `f64`
    /// rounding of the shape's size (even when the ray starts very far away).
    pub point: DVec3,
    /// The outward unit normal of the surface part hit, at `point`.
    pub normal: DVec3,
}

/// One smooth part of a shape's meridian outline (in the half-plane `(ρ, y)`).
#[derive(Debug, Clone, Copy)]
enum Part {
    /// The circle of radius `r` about `c`, outward normal away from `c` (sphere: `c = 0`; torus: `c = (R, 0)`).
    Circle { c: DVec2, r: f64 },
    /// The ellipse `(ρ/a)² + (y/b)² = 1`.
    Ellipse { a: f64, b: f64 },
    /// The straight segment `p0 → p1` with its constant outward unit normal (to the right of `p0 → p1`).
    Segment { p0: DVec2, p1: DVec2, normal: DVec2 },
}

impl Part {
    /// Distance from meridian point `q` to the part, and the part's outward unit normal at the point of the part
    /// nearest to `q`.
    fn nearest(&self, q: DVec2) -> (f64, DVec2) {
        match *self {
            Part::Circle { c, r } => {
                let v = q - c;
                let l = v.x.hypot(v.y);
                // The circle's centre is equally near every point of it: any normal is the nearest one's.
                let n = if l > 0.0 { v / l } else { DVec2::Y };
                ((l - r).abs(), n)
            }
            Part::Ellipse { a, b } => {
                let m = ellipse_nearest(a, b, q);
                let d = q - m;
                let g = DVec2::new(m.x / (a * a), m.y / (b * b));
                (d.x.hypot(d.y), g.normalize_or(DVec2::Y))
            }
            Part::Segment { p0, p1, normal } => {
                let d = p1 - p0;
                let f = ((q - p0).dot(d) / d.dot(d)).clamp(0.0, 1.0);
                let m = p0 + f * d;
                let e = q - m;
                (e.x.hypot(e.y), normal)
            }
        }
    }
}

/// The point of the ellipse `(x/a)² + (y/b)² = 1` nearest to `q`.
///
/// Eberly's robust method ("Distance from a Point to an Ellipse, an Ellipsoid, or a Hyperellipsoid"): by symmetry
/// `q` is moved to the first quadrant and the axes ordered `e0 >= e1`; the nearest point is
/// `x = (e0²·y0/(t + e0²), e1²·y1/(t + e1²))` where `t` is the unique root, beyond `−e1²`, of
/// `F(t) = (e0·y0/(t + e0²))² + (e1·y1/(t + e1²))² − 1`, which is strictly decreasing there; the root is bracketed
/// and bisected to the last bit (no tolerance to tune, no Newton divergence near the evolute). Points on an axis
/// are the closed-form special cases.
fn ellipse_nearest(a: f64, b: f64, q: DVec2) -> DVec2 {
    let (y0, y1) = (q.x.abs(), q.y.abs());
    let m = if a >= b {
        ellipse_nearest_quadrant(a, b, y0, y1)
    } else {
        let m = ellipse_nearest_quadrant(b, a, y1, y0);
        DVec2::new(m.y, m.x)
    };
    DVec2::new(m.x.copysign(q.x), m.y.copysign(q.y))
}

/// [`ellipse_nearest`] for `e0 >= e1 > 0` and `y0, y1 >= 0` (Eberly's `DistancePointEllipse`).
fn ellipse_nearest_quadrant(e0: f64, e1: f64, y0: f64, y1: f64) -> DVec2 {
    if y1 > 0.0 {
        if y0 > 0.0 {
            let (z0, z1) = (y0 / e0, y1 / e1);
            let g = z0.hypot(z1) - 1.0;
            if g == 0.0 {
                return DVec2::new(y0, y1);
            }
            let r0 = (e0 / e1) * (e0 / e1);
            let s = ellipse_root(r0, z0, z1, g);
            DVec2::new(r0 * y0 / (s + r0), y1 / (s + 1.0))
        } else {
            DVec2::new(0.0, e1)
        }
    } else {
        // On the major axis: inside the evolute's cusp the nearest point is off the axis (two mirror images).
        let numer = e0 * y0;
        let denom = (e0 - e1) * (e0 + e1);
        if numer < denom {
            let x = numer / denom;
            DVec2::new(e0 * x, e1 * (1.0 - x * x).max(0.0).sqrt())
        } else {
            DVec2::new(e0, 0.0)
        }
    }
}

/// The root `s = t/e1²` of Eberly's `G(s) = (r0·z0/(s + r0))² + (z1/(s + 1))² − 1` (`r0 = (e0/e1)²`,
/// `z = y/e`), bracketed by `[z1 − 1, 0]` inside the ellipse (`g < 0`) and `[z1 − 1, |(r0·z0, z1)| − 1]`
/// outside, bisected until the midpoint equals an end (at most ~1100 steps in the worst exponent range, ~60
/// typically).
fn ellipse_root(r0: f64, z0: f64, z1: f64, g: f64) -> f64 {
    let n0 = r0 * z0;
    let mut s0 = z1 - 1.0;
    let mut s1 = if g < 0.0 { 0.0 } else { n0.hypot(z1) - 1.0 };
    let mut s = s0;
    for _ in 0..1100 {
        s = 0.5 * (s0 + s1);
        if s == s0 || s == s1 {
            break;
        }
        let (ratio0, ratio1) = (n0 / (s + r0), z1 / (s + 1.0));
        let g = ratio0.hypot(ratio1) - 1.0;
        if g > 0.0 {
            s0 = s;
        } else if g < 0.0 {
            s1 = s;
        } else {
            break;
        }
    }
    s
}

/// The point's meridian coordinates `(ρ, y)` and its azimuth `(x, z)/ρ` (`(1, 0)` on the axis).
fn meridian(p: DVec3) -> (DVec2, DVec2) {
    let rho = p.x.hypot(p.z);
    let az = if rho > 0.0 {
        DVec2::new(p.x / rho, p.z / rho)
    } else {
        DVec2::X
    };
    (DVec2::new(rho, p.y), az)
}

/// A meridian vector `(ρ, y)` turned to azimuth `az` in 3D.
fn at_azimuth(v: DVec2, az: DVec2) -> DVec3 {
    DVec3::new(v.x * az.x, v.y, v.x * az.y)
}

/// The angle between two unit vectors, accurate near 0 and π (`atan2(|a×b|, a·b)`, not `acos`).
fn angle_between(a: DVec3, b: DVec3) -> f64 {
    a.cross(b).length().atan2(a.dot(b))
}

/// The real roots of `a·s² + 2·hb·s + c = 0`, ascending, in `out`; returns how many (0, 1 or 2).
///
/// The numerically stable form: `q = −(hb + sign(hb)·√(hb² − a·c))`, roots `c/q` and `q/a`, so neither root is
/// a difference of nearly equal numbers; `a = 0` (a ray parallel to a cone's generator) leaves the linear root
/// `c/q = −c/(2·hb)`. A double root is reported once per formula (twice), which the callers' front-face test
/// sorts out; non-finite roots are dropped.
fn quadratic(a: f64, hb: f64, c: f64, out: &mut [f64; 2]) -> usize {
    let disc = hb * hb - a * c;
    if disc.is_nan() || disc < 0.0 {
        return 0;
    }
    let q = -(hb + disc.sqrt().copysign(hb));
    let mut n = 0;
    let mut push = |r: f64| {
        if r.is_finite() {
            out[n] = r;
            n += 1;
        }
    };
    if q != 0.0 {
        push(c / q);
        if a != 0.0 {
            push(q / a);
        }
    } else if a != 0.0 {
        // hb = 0 and disc = 0, so a·c = 0: c = 0 and the (double) root is 0.
        push(0.0);
    }
    if n == 2 && out[1] < out[0] {
        out.swap(0, 1);
    }
    n
}

/// `p(x)` for coefficients in ascending order (Horner).
fn poly_eval(p: &[f64], x: f64) -> f64 {
    p.iter().rev().fold(0.0, |acc, &c| acc * x + c)
}

/// `p(x)` and `p'(x)` together (Horner).
fn poly_eval_d(p: &[f64], x: f64) -> (f64, f64) {
    let mut f = 0.0;
    let mut d = 0.0;
    for &c in p.iter().rev() {
        d = d * x + f;
        f = f * x + c;
    }
    (f, d)
}

/// The real roots of the polynomial `p` (ascending coefficients, degree at most 4) in `[lo, hi]`, ascending, into
/// `out`; returns how many.
///
/// Isolation by derivatives: the roots of `p'` in `[lo, hi]` (found the same way, recursively) split the interval
/// into pieces on which `p` is monotone, so each piece holds at most one root, and it holds one exactly when `p`
/// changes sign across it; that root is found by [`bracketed_root`]. Degrees 1 and 2 are closed forms. A root
/// exactly at a critical point (a tangent ray's double root) is found as a zero end value.
fn real_roots(p: &[f64], lo: f64, hi: f64, out: &mut [f64; 4]) -> usize {
    let mut len = p.len().min(5);
    while len > 0 && p[len - 1] == 0.0 {
        len -= 1;
    }
    let p = &p[..len];
    let mut n = 0;
    let mut push = |out: &mut [f64; 4], r: f64| {
        if r >= lo && r <= hi && n < 4 && (n == 0 || r > out[n - 1]) {
            out[n] = r;
            n += 1;
        }
    };
    match len {
        0 | 1 => {}
        2 => push(out, -p[0] / p[1]),
        3 => {
            let mut r = [0.0; 2];
            let k = quadratic(p[2], 0.5 * p[1], p[0], &mut r);
            for &r in &r[..k] {
                push(out, r);
            }
        }
        _ => {
            let mut d = [0.0; 4];
            for i in 1..len {
                d[i - 1] = i as f64 * p[i];
            }
            let mut crit = [0.0; 4];
            let nc = real_roots(&d[..len - 1], lo, hi, &mut crit);
            let mut a = lo;
            let mut fa = poly_eval(p, a);
            for b in crit[..nc].iter().copied().chain([hi]) {
                let fb = poly_eval(p, b);
                if fa == 0.0 {
                    push(out, a);
                } else if fb != 0.0 && (fa < 0.0) != (fb < 0.0) {
                    push(out, bracketed_root(p, a, b, fa));
                }
                a = b;
                fa = fb;
            }
            if fa == 0.0 {
                push(out, hi);
            }
        }
    }
    n
}

/// The root of `p` in `[a, b]`, where `p` is monotone and `p(a) = fa` and `p(b)` have opposite signs:
/// Newton's method safeguarded by bisection (a Newton step is taken only when it stays inside the current
/// bracket and is less than half the previous step, so the bracket shrinks at least geometrically), until the
/// step no longer changes the estimate.
fn bracketed_root(p: &[f64], mut a: f64, mut b: f64, fa: f64) -> f64 {
    let neg_at_a = fa < 0.0;
    let mut x = 0.5 * (a + b);
    let mut last_step = b - a;
    for _ in 0..200 {
        let (f, df) = poly_eval_d(p, x);
        if f == 0.0 {
            return x;
        }
        if (f < 0.0) == neg_at_a {
            a = x;
        } else {
            b = x;
        }
        let newton = x - f / df;
        let next = if newton > a && newton < b && (newton - x).abs() < 0.5 * last_step {
            newton
        } else {
            0.5 * (a + b)
        };
        if next == x || next == a || next == b {
            return next;
        }
        last_step = (next - x).abs();
        x = next;
    }
    x
}

/// The nearest accepted hit in local ray coordinates while a shape's parts are intersected.
struct Nearest {
    /// Unit ray direction.
    u: DVec3,
    /// Largest local parameter accepted.
    span: f64,
    /// The best so far: local parameter, point, normal.
    best: Option<(f64, DVec3, DVec3)>,
}

impl Nearest {
    /// Offers a candidate: kept when it is in `[0, span]`, front-facing (`normal·u < 0`), finite and nearer than
    /// the best so far.
    fn offer(&mut self, s: f64, point: DVec3, normal: DVec3) {
        if s >= 0.0
            && s <= self.span
            && normal.dot(self.u) < 0.0
            && point.is_finite()
            && normal.is_finite()
            && self.best.is_none_or(|(b, _, _)| s < b)
        {
            self.best = Some((s, point, normal));
        }
    }
}

impl ExactSurface {
    /// The exact surface of `shape`. Never fails: a shape without a surface (see the module docs) gives one that
    /// every ray misses.
    pub fn new(shape: Shape) -> ExactSurface {
        let ok = |v: f64| v.is_finite() && v > 0.0;
        let (valid, center, radius) = match shape {
            Shape::Sphere { radius } => (ok(radius), DVec3::ZERO, radius),
            Shape::Ellipsoid { a, b } => (ok(a) && ok(b), DVec3::ZERO, a.max(b)),
            Shape::Torus { major, minor } => (
                ok(major) && ok(minor) && minor < major,
                DVec3::ZERO,
                major + minor,
            ),
            // The smallest enclosing sphere: centred at mid-height, through both rims.
            Shape::Cylinder { radius, height } => (
                ok(radius) && ok(height),
                DVec3::new(0.0, 0.5 * height, 0.0),
                radius.hypot(0.5 * height),
            ),
            // The smallest enclosing sphere of the base rim and the apex: centre (0, c, 0) equidistant from both,
            // r² + c² = (h − c)², so c = (h² − r²)/(2h); when that is below the base (r > h) the base rim's own
            // circle (c = 0, radius r) already contains the apex.
            Shape::Cone { radius, height } => {
                let c = ((height - radius) * (height + radius) / (2.0 * height)).max(0.0);
                (
                    ok(radius) && ok(height),
                    DVec3::new(0.0, c, 0.0),
                    radius.hypot(c),
                )
            }
        };
        let valid = valid && radius.is_finite() && center.is_finite();
        ExactSurface {
            shape,
            valid,
            center: if valid { center } else { DVec3::ZERO },
            radius: if valid { radius } else { 0.0 },
        }
    }

    /// The shape this surface was made from.
    pub fn shape(&self) -> Shape {
        self.shape
    }

    /// The smooth parts of the meridian outline, in profile order (for the cylinder: bottom disc, side, top
    /// disc; for the cone: base, side).
    fn parts(&self) -> ([Part; 3], usize) {
        let none = Part::Circle {
            c: DVec2::ZERO,
            r: 0.0,
        };
        match self.shape {
            Shape::Sphere { radius } => (
                [
                    Part::Circle {
                        c: DVec2::ZERO,
                        r: radius,
                    },
                    none,
                    none,
                ],
                1,
            ),
            Shape::Ellipsoid { a, b } => ([Part::Ellipse { a, b }, none, none], 1),
            Shape::Torus { major, minor } => (
                [
                    Part::Circle {
                        c: DVec2::new(major, 0.0),
                        r: minor,
                    },
                    none,
                    none,
                ],
                1,
            ),
            Shape::Cylinder { radius, height } => {
                let (b0, b1) = (DVec2::ZERO, DVec2::new(radius, 0.0));
                let (t1, t0) = (DVec2::new(radius, height), DVec2::new(0.0, height));
                (
                    [
                        Part::Segment {
                            p0: b0,
                            p1: b1,
                            normal: DVec2::NEG_Y,
                        },
                        Part::Segment {
                            p0: b1,
                            p1: t1,
                            normal: DVec2::X,
                        },
                        Part::Segment {
                            p0: t1,
                            p1: t0,
                            normal: DVec2::Y,
                        },
                    ],
                    3,
                )
            }
            Shape::Cone { radius, height } => {
                let (b0, b1, apex) = (
                    DVec2::ZERO,
                    DVec2::new(radius, 0.0),
                    DVec2::new(0.0, height),
                );
                (
                    [
                        Part::Segment {
                            p0: b0,
                            p1: b1,
                            normal: DVec2::NEG_Y,
                        },
                        // Travel (−r, h): its right-hand normal is (h, r).
                        Part::Segment {
                            p0: b1,
                            p1: apex,
                            normal: DVec2::new(height, radius) / height.hypot(radius),
                        },
                        none,
                    ],
                    2,
                )
            }
        }
    }

    /// Nearest FRONT-facing hit (`dot(normal, dir) < 0`) of the ray `origin + t·dir` with `t` in
    /// `[t_min, t_max]`: back faces are skipped exactly as the rasterizer's back-face culling of a closed solid
    /// skips them (so a ray starting inside the solid sees the far side only where it re-enters, e.g. the other
    /// side of a torus's hole).
    ///
    /// Method: the ray is normalised, clipped to a sphere 1.25 times the bounding sphere and
    /// re-originated at the clipped entry point, so that every coefficient below is O(size) however far the
    /// ray starts (an eye 10⁶ sizes away loses nothing to cancellation). Then, per part: closed-form stable
    /// quadratics for the sphere, the ellipsoid (y scaled by a/b to a sphere), the cylinder's side and the
    /// cone's side (the double cone's quadratic, keeping `0 ≤ y ≤ h`), plane-and-disc tests for the flat caps.
    /// The torus's quartic (in coordinates scaled by the size) has its real roots isolated recursively (the
    /// roots of its derivative split the range into monotone pieces, each holding at most one root, found by
    /// safeguarded Newton steps), and each is refined by Newton steps on the implicit function itself. The
    /// nearest front-facing candidate wins; its `t` is clamped to `[t_min, t_max]` against the last bit of
    /// rounding.
    ///
    /// A degenerate ray (`dir` zero or non-finite, `origin` non-finite, NaN bounds) or a shape without a surface
    /// returns `None`; nothing panics or produces NaN.
    pub fn intersect(&self, origin: DVec3, dir: DVec3, t_min: f64, t_max: f64) -> Option<Hit> {
        if !self.valid
            || !origin.is_finite()
            || !dir.is_finite()
            || t_min.is_nan()
            || t_max.is_nan()
            || t_min > t_max
        {
            return None;
        }
        // Unit direction without overflow or underflow: scale by the largest component first. Then
        // `|dir| = len1·scale` and the unit-speed parameter is `s = t·len1·scale`.
        let scale = dir.abs().max_element();
        if scale <= 0.0 {
            return None;
        }
        let d = dir / scale;
        let len1 = d.length();
        let u = d / len1;
        let s_min = t_min * len1 * scale;
        let s_max = t_max * len1 * scale;

        // Clip to the margin sphere: the chord's mid-point is at s = −b, the half chord √(rc² − |perp|²), with
        // `perp` the offset from the centre to the ray's closest point (no `b² − c` cancellation far away).
        let oc = origin - self.center;
        let rc = self.radius * CLIP_MARGIN;
        let b = oc.dot(u);
        let perp = oc - b * u;
        let h2 = rc * rc - perp.length_squared();
        if h2.is_nan() || h2 <= 0.0 {
            return None;
        }
        let h = h2.sqrt();
        let lo = (-b - h).max(s_min);
        let hi = (-b + h).min(s_max);
        if lo.is_nan() || hi.is_nan() || lo > hi {
            return None;
        }
        let entry = origin + lo * u;
        let mut near = Nearest {
            u,
            span: hi - lo,
            best: None,
        };
        self.intersect_local(entry, &mut near);
        let (s, point, normal) = near.best?;
        let t = (((lo + s) / len1) / scale).clamp(t_min, t_max);
        t.is_finite().then_some(Hit { t, point, normal })
    }

    /// Offers every candidate hit of the ray `o + s·near.u`, `s` in `[0, near.span]`, to `near` (`o` within
    /// [`CLIP_MARGIN`] times the size of the shape).
    fn intersect_local(&self, o: DVec3, near: &mut Nearest) {
        let u = near.u;
        let mut roots = [0.0; 2];
        match self.shape {
            Shape::Sphere { radius } => {
                let k = quadratic(u.dot(u), o.dot(u), o.dot(o) - radius * radius, &mut roots);
                for &s in &roots[..k] {
                    let p = o + s * u;
                    near.offer(s, p, p.normalize_or(DVec3::Y));
                }
            }
            Shape::Ellipsoid { a, b } => {
                // In (x/a, y/b, z/a) the ellipsoid is the unit sphere; the ray parameter is unchanged.
                let k3 = DVec3::new(1.0 / a, 1.0 / b, 1.0 / a);
                let (os, us) = (o * k3, u * k3);
                let k = quadratic(us.dot(us), os.dot(us), os.dot(os) - 1.0, &mut roots);
                for &s in &roots[..k] {
                    let p = o + s * u;
                    // The gradient of x²/a² + y²/b² + z²/a² − 1, halved.
                    let g = p * k3 * k3;
                    near.offer(s, p, g.normalize_or(DVec3::Y));
                }
            }
            Shape::Torus { major, minor } => self.intersect_torus(o, major, minor, near),
            Shape::Cylinder { radius, height } => {
                let k = quadratic(
                    u.x * u.x + u.z * u.z,
                    o.x * u.x + o.z * u.z,
                    o.x * o.x + o.z * o.z - radius * radius,
                    &mut roots,
                );
                for &s in &roots[..k] {
                    let p = o + s * u;
                    if (0.0..=height).contains(&p.y) {
                        let n = DVec3::new(p.x, 0.0, p.z).normalize_or(DVec3::X);
                        near.offer(s, p, n);
                    }
                }
                Self::disc(o, radius, 0.0, -1.0, near);
                Self::disc(o, radius, height, 1.0, near);
            }
            Shape::Cone { radius, height } => {
                // ρ² = k²·w² with k = r/h and w = h − y: the double cone, its lower nappe (w ≥ 0) is ours.
                let k2 = (radius / height) * (radius / height);
                let w0 = height - o.y;
                let k = quadratic(
                    u.x * u.x + u.z * u.z - k2 * u.y * u.y,
                    o.x * u.x + o.z * u.z + k2 * w0 * u.y,
                    o.x * o.x + o.z * o.z - k2 * w0 * w0,
                    &mut roots,
                );
                let slope = height.hypot(radius);
                for &s in &roots[..k] {
                    let p = o + s * u;
                    if (0.0..=height).contains(&p.y) {
                        let rho = p.x.hypot(p.z);
                        // At the apex itself the side's normal is taken at the azimuth facing the ray.
                        let az = if rho > 0.0 {
                            DVec2::new(p.x / rho, p.z / rho)
                        } else {
                            DVec2::new(-u.x, -u.z).normalize_or(DVec2::X)
                        };
                        let n = at_azimuth(DVec2::new(height, radius) / slope, az);
                        near.offer(s, p, n);
                    }
                }
                Self::disc(o, radius, 0.0, -1.0, near);
            }
        }
    }

    /// Offers the hit of the ray on the disc `y = y0`, `ρ ≤ radius`, whose normal is `(0, ny, 0)`.
    fn disc(o: DVec3, radius: f64, y0: f64, ny: f64, near: &mut Nearest) {
        let u = near.u;
        if u.y == 0.0 {
            return;
        }
        let s = (y0 - o.y) / u.y;
        let (x, z) = (o.x + s * u.x, o.z + s * u.z);
        if x.hypot(z) <= radius {
            near.offer(s, DVec3::new(x, y0, z), DVec3::new(0.0, ny, 0.0));
        }
    }

    /// The torus part of [`ExactSurface::intersect_local`].
    ///
    /// With `|p|² + R² − r²` written `e(s)` and `ρ²(s) = x² + z²`, the torus is `e² − 4R²ρ² = 0` (the product of
    /// `(ρ − R)² + y² − r²` and `(ρ + R)² + y² − r²`, the second positive for `r < R`). In coordinates divided by
    /// `L = R + r` (so every coefficient is O(1)) and with `|u| = 1`, `f = o·u`, `e = |o|² + R² − r²`,
    /// `g = ux² + uz²`, `m = ox·ux + oz·uz`, `c = ox² + oz²`:
    ///
    /// ```text
    /// s⁴ + 4f·s³ + (4f² + 2e − 4R²g)·s² + (4f·e − 8R²m)·s + (e² − 4R²c) = 0
    /// ```
    ///
    /// Each real root in range is refined by up to four Newton steps on `F = (ρ − R)² + y² − r²` evaluated
    /// directly (kept only while `|F|` decreases and `F'` keeps its sign), which removes the quartic's own
    /// rounding.
    fn intersect_torus(&self, o: DVec3, major: f64, minor: f64, near: &mut Nearest) {
        let u = near.u;
        let l = self.radius;
        let (os, rr, r) = (o / l, major / l, minor / l);
        let f = os.dot(u);
        let e = os.dot(os) + (rr - r) * (rr + r);
        let g = u.x * u.x + u.z * u.z;
        let m = os.x * u.x + os.z * u.z;
        let c = os.x * os.x + os.z * os.z;
        let r2 = rr * rr;
        let quartic = [
            e * e - 4.0 * r2 * c,
            4.0 * f * e - 8.0 * r2 * m,
            4.0 * f * f + 2.0 * e - 4.0 * r2 * g,
            4.0 * f,
            1.0,
        ];
        let mut roots = [0.0; 4];
        let k = real_roots(&quartic, 0.0, near.span / l, &mut roots);
        // F and its derivative along the ray at parameter s (unscaled coordinates).
        let implicit = |s: f64| {
            let p = o + s * u;
            let rho = p.x.hypot(p.z);
            let dr = rho - major;
            let f = dr * dr + p.y * p.y - minor * minor;
            let radial = if rho > 0.0 {
                DVec3::new(p.x / rho, 0.0, p.z / rho)
            } else {
                DVec3::ZERO
            };
            let grad = 2.0 * (dr * radial + DVec3::new(0.0, p.y, 0.0));
            (f, grad.dot(u), p, dr, radial)
        };
        for &root in &roots[..k] {
            let mut s = root * l;
            let (mut fs, mut df, mut p, mut dr, mut radial) = implicit(s);
            for _ in 0..4 {
                if fs == 0.0 || df == 0.0 {
                    break;
                }
                let next = s - fs / df;
                if !next.is_finite() {
                    break;
                }
                let (fn_, dfn, pn, drn, radn) = implicit(next);
                // Kept only while |F| decreases on the same monotone branch (F' of the same sign): near a tangent
                // ray's pair of close roots a step must not jump from the entering root to the exiting one.
                if fn_.abs() < fs.abs() && (dfn < 0.0) == (df < 0.0) {
                    (s, fs, df, p, dr, radial) = (next, fn_, dfn, pn, drn, radn);
                } else {
                    break;
                }
            }
            // The outward normal: from the tube's centre circle to the point, (dr·radial, y) normalised.
            let n = (dr * radial + DVec3::new(0.0, p.y, 0.0)).normalize_or(DVec3::Y);
            near.offer(s, p, n);
        }
    }

    /// Outward unit normal of the surface part nearest to `p`, at the point of that part nearest to `p` (for a
    /// point on the surface: the normal there; at a crease, the first of the parts meeting there in profile
    /// order). On the axis the azimuth is taken as +x (which matters only at a cone's apex). A shape without a
    /// surface, or a non-finite `p`, gives +y.
    pub fn normal_at(&self, p: DVec3) -> DVec3 {
        if !self.valid || !p.is_finite() {
            return DVec3::Y;
        }
        let (q, az) = meridian(p);
        let (parts, n) = self.parts();
        let mut best = (f64::INFINITY, DVec2::Y);
        for part in &parts[..n] {
            let (d, normal) = part.nearest(q);
            if d < best.0 {
                best = (d, normal);
            }
        }
        at_azimuth(best.1, az).normalize_or(DVec3::Y)
    }

    /// The smallest angle (radians) between unit `n` and the outward normal of any surface part passing within
    /// a relative 10⁻⁹ of the shape's size (the radius of [`ExactSurface::bounding_sphere`]) of `p`: at a
    /// cylinder rim both the side's and the cap's normal count, at the cone's apex every side normal counts
    /// (taking the one at `n`'s azimuth), so a mesh's split crease vertices are measured against their own part.
    ///
    /// Where no part passes that near, the nearest part's normal is used (as [`ExactSurface::normal_at`]).
    /// Note that `f32` mesh positions are off the surface by up to ~6·10⁻⁸ of the size, far more than 10⁻⁹: for
    /// them use [`ExactSurface::normal_angle_within`] with a tolerance of a few `f32` ulps.
    pub fn normal_angle(&self, p: DVec3, n: DVec3) -> f64 {
        self.normal_angle_within(p, n, NEAR_PART * self.radius)
    }

    /// [`ExactSurface::normal_angle`] with an absolute `tolerance` (world units) for "passing near `p`"
    /// instead of 10⁻⁹ of the size: e.g. `1e-6 * size` for positions that went through `f32`.
    ///
    /// Within `tolerance` of the axis every azimuth passes near `p`, so each part's normal is taken at `n`'s
    /// azimuth there. A zero or non-finite `n`, a non-finite `p` or a shape without a surface gives π.
    pub fn normal_angle_within(&self, p: DVec3, n: DVec3, tolerance: f64) -> f64 {
        let n = n.normalize_or_zero();
        if !self.valid || !p.is_finite() || n == DVec3::ZERO {
            return PI;
        }
        let (q, p_az) = meridian(p);
        let az = if q.x <= tolerance {
            DVec2::new(n.x, n.z).normalize_or(DVec2::X)
        } else {
            p_az
        };
        let (parts, count) = self.parts();
        let mut nearest = (f64::INFINITY, DVec2::Y);
        let mut best = f64::INFINITY;
        for part in &parts[..count] {
            let (d, normal) = part.nearest(q);
            if d <= tolerance {
                best = best.min(angle_between(n, at_azimuth(normal, az).normalize()));
            }
            if d < nearest.0 {
                nearest = (d, normal);
            }
        }
        if best.is_finite() {
            best
        } else {
            angle_between(n, at_azimuth(nearest.1, az).normalize())
        }
    }

    /// Unsigned distance from `p` to the surface, computed exactly in the meridian half-plane
    /// (`ρ = √(x² + z²)`, `y`), where the surface of revolution's distance is the outline's: the circle's
    /// `| |q − c| − r |` (sphere, torus), Eberly's bracketed bisection for the ellipse (its nearest point is
    /// exact to the last bits, inside and outside), the distance to the segments for the cylinder's and cone's
    /// polylines. `f64::INFINITY` for a shape without a surface, NaN for a non-finite `p`.
    pub fn distance(&self, p: DVec3) -> f64 {
        if !self.valid {
            return f64::INFINITY;
        }
        if !p.is_finite() {
            return f64::NAN;
        }
        let (q, _) = meridian(p);
        let (parts, n) = self.parts();
        parts[..n]
            .iter()
            .map(|part| part.nearest(q).0)
            .fold(f64::INFINITY, f64::min)
    }

    /// Centre and radius of a sphere enclosing the surface (the smallest one for every shape), for framing the
    /// camera the same way for every mesh of the shape (e.g. with [`crate::scene::Scene::camera_for_sphere`]).
    /// Its radius is also the shape's size for relative tolerances. `(0, 0)` for a shape without a surface.
    pub fn bounding_sphere(&self) -> (DVec3, f64) {
        (self.center, self.radius)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The root isolation finds all four roots of `(x − 0.1)(x − 0.2)(x − 0.7)(x − 1.3)` and only those in
    /// range, and a double root at a critical point.
    #[test]
    fn real_roots_isolates_each_root() {
        let want = [0.1, 0.2, 0.7, 1.3];
        // Expand the product into ascending coefficients.
        let mut p = vec![1.0];
        for &r in &want {
            let mut q = vec![0.0; p.len() + 1];
            for (i, &c) in p.iter().enumerate() {
                q[i + 1] += c;
                q[i] -= r * c;
            }
            p = q;
        }
        let mut out = [0.0; 4];
        let n = real_roots(&p, 0.0, 2.0, &mut out);
        assert_eq!(n, 4);
        for (got, want) in out.iter().zip(want) {
            assert!((got - want).abs() < 1e-14, "{got} vs {want}");
        }
        let n = real_roots(&p, 0.15, 1.0, &mut out);
        assert_eq!(n, 2);
        assert!((out[0] - 0.2).abs() < 1e-14 && (out[1] - 0.7).abs() < 1e-14);
        // (x − 0.5)²(x + 1)(x − 3) = x⁴ − 3x³ − 0.75x² + 2.5x − 0.75: a double root at 0.5 (a tangent ray), which
        // rounding may report or not, but nothing else in [0, 1].
        let dbl = [-0.75, 2.5, -0.75, -3.0, 1.0];
        let n = real_roots(&dbl, 0.0, 1.0, &mut out);
        assert!(n <= 2, "{n} {out:?}");
        for r in &out[..n] {
            assert!((r - 0.5).abs() < 1e-7, "{n} {out:?}");
        }
        // Near 0.5, p ≈ (x + 1)(x − 3)·(x − 0.5)² = −3.75·(x − 0.5)²: raised by 1e-6 it has two simple roots
        // 0.5 ± √(1e-6 / 3.75) ≈ 0.5 ± 5.16e-4.
        let split = [-0.75 + 1e-6, 2.5, -0.75, -3.0, 1.0];
        assert_eq!(real_roots(&split, 0.0, 1.0, &mut out), 2, "{out:?}");
        let half = (1e-6f64 / 3.75).sqrt();
        // (The neglected cubic term moves them by O(half²) ≈ 3e-7.) Each is a root to rounding.
        assert!((out[0] - (0.5 - half)).abs() < 1e-6 && (out[1] - (0.5 + half)).abs() < 1e-6);
        for r in &out[..2] {
            assert!(poly_eval(&split, *r).abs() < 1e-15, "{r}");
        }
    }

    /// The stable quadratic: no cancellation for tiny roots, the linear case, and no roots for a negative
    /// discriminant.
    #[test]
    fn quadratic_is_stable() {
        let mut r = [0.0; 2];
        // s² − 2·1e8·s + 1 = 0: roots ≈ 5e-9 and 2e8.
        assert_eq!(quadratic(1.0, -1e8, 1.0, &mut r), 2);
        assert!((r[0] - 5e-9).abs() < 1e-22 && (r[1] - 2e8).abs() < 1e-6);
        assert_eq!(quadratic(0.0, 1.0, -4.0, &mut r), 1);
        assert_eq!(r[0], 2.0);
        assert_eq!(quadratic(1.0, 0.0, 1.0, &mut r), 0);
    }

    /// Eberly's nearest point is on the ellipse, and the offset to it is along the normal there.
    #[test]
    fn ellipse_nearest_is_a_foot_point() {
        for &(a, b) in &[(2.0, 1.0), (1.0, 3.0), (1.0, 1.0)] {
            for &q in &[
                DVec2::new(0.3, 0.2),
                DVec2::new(-3.0, 0.5),
                DVec2::new(0.1, 0.0),
                DVec2::new(0.0, -0.1),
                DVec2::new(5.0, -7.0),
            ] {
                let m = ellipse_nearest(a, b, q);
                let on = (m.x / a).powi(2) + (m.y / b).powi(2) - 1.0;
                assert!(on.abs() < 1e-14, "{a} {b} {q}: {on}");
                let n = DVec2::new(m.x / (a * a), m.y / (b * b)).normalize();
                let d = q - m;
                assert!(
                    d.perp_dot(n).abs() < 1e-12,
                    "{a} {b} {q}: {d} not along {n}"
                );
            }
        }
    }
}
