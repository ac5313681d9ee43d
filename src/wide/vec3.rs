//! Vectors of lanes, `[x, y, z]` (structure of arrays): glam's `Vec3` operations made of the lane operations in
//! glam's order, so that every lane is glam's value at every width, and the one normalisation of the crate.
//!
//! # The zero rule
//!
//! [`normalize`] is glam's `Vec3::normalize_or_zero`, for every unit vector the lighting and the resolves make
//! (blended pixel normals, vertex and face normals, `L` and `V`): `r = 1 / sqrt((x·x + y·y) + z·z)`, then `v·r`
//! where `0 < r < ∞`, and `+0` in every axis elsewhere — a zero length, a length whose square overflows (`r =
//! 0`), a NaN anywhere. A square that is subnormal still normalises (its `r` is finite).

use super::F32s;

/// Three axes (or three colour channels) of lanes.
pub(crate) type V3<L> = [L; 3];

/// `v` in every lane of each axis.
#[inline(always)]
pub(crate) fn splat3<L: F32s>(v: [f32; 3]) -> V3<L> {
    [L::splat(v[0]), L::splat(v[1]), L::splat(v[2])]
}

/// `a + b`, axis by axis.
#[inline(always)]
pub(crate) fn add3<L: F32s>(a: V3<L>, b: V3<L>) -> V3<L> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

/// `a − b`, axis by axis.
#[inline(always)]
pub(crate) fn sub3<L: F32s>(a: V3<L>, b: V3<L>) -> V3<L> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// `a · b`, axis by axis.
#[inline(always)]
pub(crate) fn mul3<L: F32s>(a: V3<L>, b: V3<L>) -> V3<L> {
    [a[0] * b[0], a[1] * b[1], a[2] * b[2]]
}

/// glam's `Vec3::dot`: `(a.x·b.x + a.y·b.y) + a.z·b.z`, left to right.
#[inline(always)]
pub(crate) fn dot<L: F32s>(a: V3<L>, b: V3<L>) -> L {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// glam's `Vec3::length`: `sqrt(v · v)`, correctly rounded.
#[inline(always)]
pub(crate) fn length<L: F32s>(v: V3<L>) -> L {
    dot(v, v).sqrt()
}

/// `v` made unit by the zero rule (see the file's docs): glam's `normalize_or_zero`.
#[inline(always)]
pub(crate) fn normalize<L: F32s>(v: V3<L>) -> V3<L> {
    normalize_with_length(v, length(v))
}

/// [`normalize`] given `len = length(v)` (for a caller that needs the length too, as a point light does).
#[inline(always)]
pub(crate) fn normalize_with_length<L: F32s>(v: V3<L>, len: L) -> V3<L> {
    let r = L::splat(1.0) / len;
    // `0 < r < ∞`, both ordered: false for a NaN.
    let ok = r.gt(L::splat(0.0)) & r.lt(L::splat(f32::INFINITY));
    [
        (v[0] * r).keep(ok),
        (v[1] * r).keep(ok),
        (v[2] * r).keep(ok),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    /// [`normalize`] at width 1 is glam's `normalize_or_zero` bit for bit (so is every width: the same
    /// operations), over sixty decades of length and at the edges: zero, subnormal squares, a reciprocal near
    /// overflow, squares that overflow, infinite and NaN components, negative zeros.
    #[test]
    fn normalize_equals_glam() {
        let mut vs = vec![
            Vec3::ZERO,
            Vec3::new(1e-25, 0.0, 0.0),
            Vec3::new(1e-20, 2e-21, 0.0),
            Vec3::new(1e-23, 1e-23, 1e-23),
            Vec3::new(f32::MIN_POSITIVE, 0.0, 0.0),
            Vec3::new(3e19, 1.0, 0.0),
            Vec3::new(2e38, 2e38, 0.0),
            Vec3::new(f32::INFINITY, 0.0, 1.0),
            Vec3::new(f32::NAN, 1.0, 0.0),
            Vec3::new(-0.0, -0.0, -1.0),
        ];
        for k in 0..400 {
            let t = k as f32;
            let v = Vec3::new((0.37 * t).sin(), (1.91 * t).cos(), 0.5 * (0.73 * t).sin());
            vs.push(v * 10f32.powi(k % 60 - 30));
        }
        for v in vs {
            let got = normalize::<f32>(v.to_array());
            let want = v.normalize_or_zero().to_array();
            assert_eq!(got.map(f32::to_bits), want.map(f32::to_bits), "{v:?}");
            assert_eq!(length::<f32>(v.to_array()).to_bits(), v.length().to_bits());
        }
    }
}
