//! What the write stage does to a pixel: every colour made finite ([`sanitize`]), the background fill
//! ([`fill_pixels`]), and the value [`visibility`](super::visibility) writes where no triangle shows.

/// Pixel value of [`visibility`](super::visibility) where no triangle is visible.
pub const NO_TRIANGLE: u32 = u32::MAX;

/// NaN → 0, ±inf → ±`f32::MAX`, per channel: what the write stage does to every colour ([`crate::image`]'s rule,
/// shared with the reference renderer).
pub(crate) use crate::image::sanitize;

/// Sets every pixel of `out` to `c`, eight pixels (96 bytes, written as 16- or 32-byte stores) at a time:
/// `slice::fill` and a copy of `[c; 4]` both store a 12-byte pixel as two scalar writes, and the background fill
/// of a large image is a visible part of a frame.
#[inline]
pub(crate) fn fill_pixels(out: &mut [[f32; 3]], c: [f32; 3]) {
    let mut pattern = [0.0f32; 24];
    for (k, v) in pattern.iter_mut().enumerate() {
        *v = c[k % 3];
    }
    // Opaque to the optimiser, which would otherwise see three repeated values and store them one by one again.
    let pattern = std::hint::black_box(pattern);
    let (groups, rest) = out.as_chunks_mut::<8>();
    for g in groups {
        g.as_flattened_mut().copy_from_slice(&pattern);
    }
    rest.fill(c);
}
