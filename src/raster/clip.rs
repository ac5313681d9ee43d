//! Homogeneous clipping: outcodes and Sutherland–Hodgman against the clip planes, before the divide.
//!
//! Vertices are in homogeneous pixel coordinates `(x, y, z, w) = (X·w, Y·w, z, w)` (see the vertex stage).
//! The clip planes, each as a distance `d(v) >= 0` inside:
//!
//! | plane  | `d(v)`              | why |
//! |--------|---------------------|-----|
//! | near   | `z`                 | glam's directx depth: `z >= 0` is in front of the near plane, so `w >= near > 0` |
//! | far    | `w − z`             | keeps depth in `[0, 1]` (a geometric clip, not only a depth test) |
//! | w      | `w − W_MIN`         | guards the divide even for a degenerate camera (near ≤ 0) |
//! | guard  | `x + G·w`, `(W+G)·w − x`, same for y | bounds pixel coordinates to the guard band so fixed point never overflows |
//!
//! The guard band is [`GUARD_BAND`] pixels beyond each image edge, so almost nothing is ever clipped against it.
//! The four image edges themselves are used only to reject triangles wholly off-screen: the edge functions and
//! the bounding box do the rest. An intersection is always computed from the inside vertex toward the outside
//! one, so two triangles sharing a clipped edge get bit-identical new vertices and stay watertight.

use glam::Vec4;

/// How far beyond each image edge, in pixels, geometry is kept before being clipped (2¹⁸).
///
/// With [`super::MAX_DIMENSION`] this bounds every snapped coordinate below 2¹⁹ pixels (2²⁷ in fixed point),
/// so edge-function products stay below 2⁵⁶ in `i64`.
pub const GUARD_BAND: f32 = 262_144.0;

/// Smallest `w` allowed through, a guard for the divide.
pub(crate) const W_MIN: f32 = 1e-20;

/// Outside the near plane.
pub(crate) const NEAR: u16 = 1 << 0;
/// Outside the far plane.
pub(crate) const FAR: u16 = 1 << 1;
/// `w` below [`W_MIN`].
pub(crate) const WMIN: u16 = 1 << 2;
/// Outside the guard band (four bits: left, right, top, bottom).
pub(crate) const GUARD: u16 = 0b1111 << 3;
/// Outside the image (four bits: left, right, top, bottom); only for rejection.
pub(crate) const VIEW: u16 = 0b1111 << 7;
/// A non-finite vertex: every triangle using it is skipped.
pub(crate) const INVALID: u16 = 1 << 15;
/// The planes that are actually clipped against.
pub(crate) const CLIP_MASK: u16 = NEAR | FAR | WMIN | GUARD;

/// Number of clipping planes (near, far, w, four guard sides).
const CLIP_PLANES: usize = 7;

/// Most vertices a triangle can have after clipping against [`CLIP_PLANES`] planes.
pub(crate) const MAX_POLY: usize = 3 + CLIP_PLANES;

/// Distance of `v` to clip plane `k` (positive inside) for a `width`×`height` image.
#[inline]
fn distance(v: Vec4, k: usize, width: f32, height: f32) -> f32 {
    match k {
        0 => v.z,
        1 => v.w - v.z,
        2 => v.w - W_MIN,
        3 => v.x + GUARD_BAND * v.w,
        4 => (width + GUARD_BAND) * v.w - v.x,
        5 => v.y + GUARD_BAND * v.w,
        _ => (height + GUARD_BAND) * v.w - v.y,
    }
}

/// Outcode of `v`: one bit per plane it is outside of (NaN counts as outside), [`INVALID`] if not finite.
///
/// The eleven distances — the seven clip planes' ([`distance`]) and the four image edges' — are computed
/// three lanes-of-four at a time, each lane with the float operations of its scalar formula (`x + G·w` as
/// `x − (−G·w)`, exact), and "outside" is "not `>= 0`", so NaN is outside.
#[inline]
pub(crate) fn outcode(v: Vec4, width: f32, height: f32) -> u16 {
    if !v.is_finite() {
        return INVALID;
    }
    let (x, y, z, w) = (v.x, v.y, v.z, v.w);
    let gw = GUARD_BAND * w;
    // Near, far, w, guard left.
    let d1 = Vec4::new(z, w, w, x) - Vec4::new(0.0, z, W_MIN, -gw);
    // Guard right, guard top, guard bottom; image left.
    let d2 = Vec4::new(width + GUARD_BAND, 0.0, height + GUARD_BAND, 0.0) * w
        + Vec4::new(0.0, y, 0.0, x)
        - Vec4::new(x, -gw, y, 0.0);
    // Image right, top, bottom (the last lane is never outside).
    let d3 = Vec4::new(width * w, y, height * w, 0.0) - Vec4::new(x, 0.0, y, 0.0);
    let out = |d: Vec4| (!d.cmpge(Vec4::ZERO).bitmask() & 0xf) as u16;
    let (m1, m2, m3) = (out(d1), out(d2), out(d3));
    m1 | (m2 & 0b111) << 4
        | (m2 >> 3) << VIEW.trailing_zeros()
        | (m3 & 0b111) << (VIEW.trailing_zeros() + 1)
}

/// [`outcode`] plane by plane, as the table above reads: the reference the lane version is tested against.
#[cfg(test)]
fn outcode_by_plane(v: Vec4, width: f32, height: f32) -> u16 {
    if !v.is_finite() {
        return INVALID;
    }
    let mut code = 0;
    for k in 0..CLIP_PLANES {
        if outside(distance(v, k, width, height)) {
            code |= 1 << k;
        }
    }
    let view = [v.x, width * v.w - v.x, v.y, height * v.w - v.y];
    for (k, d) in view.into_iter().enumerate() {
        if outside(d) {
            code |= (1 << k) << VIEW.trailing_zeros();
        }
    }
    code
}

/// Whether a plane distance means outside; NaN counts as outside.
#[cfg(test)]
fn outside(d: f32) -> bool {
    d < 0.0 || d.is_nan()
}

/// A convex polygon of homogeneous vertices, at most [`MAX_POLY`] of them.
#[derive(Clone, Copy)]
pub(crate) struct Polygon {
    /// Vertices; only the first `len` are meaningful.
    pub v: [Vec4; MAX_POLY],
    /// Vertex count.
    pub len: usize,
}

impl Polygon {
    fn push(&mut self, p: Vec4) {
        if self.len < MAX_POLY {
            self.v[self.len] = p;
            self.len += 1;
        }
    }
}

/// Clips triangle `tri` against the planes whose bits are set in `mask` (Sutherland–Hodgman). The result may
/// have fewer than 3 vertices (nothing left).
pub(crate) fn clip_triangle(tri: [Vec4; 3], mask: u16, width: f32, height: f32) -> Polygon {
    let mut cur = Polygon {
        v: [Vec4::ZERO; MAX_POLY],
        len: 3,
    };
    cur.v[..3].copy_from_slice(&tri);
    for k in 0..CLIP_PLANES {
        if mask & (1 << k) == 0 {
            continue;
        }
        let mut next = Polygon {
            v: [Vec4::ZERO; MAX_POLY],
            len: 0,
        };
        for i in 0..cur.len {
            let a = cur.v[i];
            let b = cur.v[(i + 1) % cur.len];
            let da = distance(a, k, width, height);
            let db = distance(b, k, width, height);
            let (a_in, b_in) = (da >= 0.0, db >= 0.0);
            if a_in {
                next.push(a);
            }
            if a_in != b_in {
                next.push(if a_in {
                    intersect(a, da, b, db)
                } else {
                    intersect(b, db, a, da)
                });
            }
        }
        cur = next;
        if cur.len < 3 {
            cur.len = 0;
            break;
        }
    }
    cur
}

/// The point where segment `inside`→`outside` meets the plane, computed from the inside end (so that both
/// triangles sharing the edge compute the same bits).
#[inline]
fn intersect(inside: Vec4, d_in: f32, outside: Vec4, d_out: f32) -> Vec4 {
    let t = d_in / (d_in - d_out);
    inside + (outside - inside) * t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The lane outcode equals the plane-by-plane one for vertices on, just off and far off every plane,
    /// signed zeros, and non-finite values, in images of several sizes.
    #[test]
    fn lane_outcode_equals_plane_by_plane() {
        let (w, h) = (97.0f32, 61.0f32);
        let mut values = vec![
            0.0,
            -0.0,
            1e-20,
            -1e-20,
            1e-30,
            0.5,
            1.0,
            -1.0,
            3.0,
            w,
            h,
            w + 0.5,
            h - 0.5,
        ];
        values.extend([
            GUARD_BAND,
            -GUARD_BAND,
            (w + GUARD_BAND),
            1e6,
            -1e6,
            f32::MAX,
            f32::MIN_POSITIVE,
        ]);
        values.extend([f32::NAN, f32::INFINITY, f32::NEG_INFINITY]);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        for _ in 0..200 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            values.push(((state >> 11) as f64 / (1u64 << 53) as f64 * 400.0 - 150.0) as f32);
        }
        let mut outside = 0;
        for (size_w, size_h) in [(w, h), (1.0, 1.0), (4096.0, 3.0)] {
            for &x in &values {
                for &y in values.iter().step_by(3) {
                    for &wv in values.iter().step_by(5) {
                        for z in [0.0, -0.0, -1e-7, 0.3 * wv, wv, wv * 1.0001, f32::NAN] {
                            let v = Vec4::new(x, y, z, wv);
                            let (a, b) = (
                                outcode(v, size_w, size_h),
                                outcode_by_plane(v, size_w, size_h),
                            );
                            assert_eq!(a, b, "{v:?} in {size_w}x{size_h}");
                            outside += usize::from(a != 0 && a != INVALID);
                        }
                    }
                }
            }
        }
        assert!(
            outside > 10_000,
            "only {outside} vertices outside some plane"
        );
    }
}
