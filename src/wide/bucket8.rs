//! A byte per `f32` through a table of buckets, eight values at a time: the 8-bit sRGB encode of
//! `Image::to_rgb8` (its table, `image::Srgb8Table`, is described there).
//!
//! The look-up is integer work on the float's bits, so the eight-lane path gives the scalar path's bytes by
//! construction: the same clamp, the same bucket, the same one comparison. On x86-64 with AVX2 the eight
//! buckets are fetched with one gather (`vpgatherdd`); elsewhere, or on a CPU without AVX2, each value goes
//! through [`encode_one`].
//!
//! This file is `unsafe` code: the AVX2 loop's loads, gather and target-feature call, each with its reason.

#![allow(unsafe_code)]

/// The rule both paths follow, spelt out for one value: `bits` are the float's bits as `i32`; positive NaNs
/// (above +∞) become 0, then the bits are clamped to `[low, one]` (negative floats, −0 and negative NaNs are
/// negative as `i32`, so they clamp to `low`); the bucket `(v − low) >> shift` holds `level | offset << 8`,
/// and the byte is `level`, plus one when the bits within the bucket reach `offset`.
#[inline(always)]
pub(crate) fn encode_one(table: &[u32], low: u32, one: u32, shift: u32, c: f32) -> u8 {
    let bits = c.to_bits() as i32;
    let bits = if bits > f32::INFINITY.to_bits() as i32 {
        0
    } else {
        bits
    };
    let v = bits.clamp(low as i32, one as i32) as u32;
    let e = table[((v - low) >> shift) as usize];
    (e as u8) + u8::from(v & ((1 << shift) - 1) >= e >> 8)
}

/// `out[i]` is [`encode_one`] of `channels[i]`, for the shorter of the two lengths. `table` must hold a bucket
/// for every clamped value: at least `((one − low) >> shift) + 1` entries (checked, so the gather stays in
/// bounds).
pub(crate) fn encode(
    table: &[u32],
    low: u32,
    one: u32,
    shift: u32,
    channels: &[f32],
    out: &mut [u8],
) {
    assert!(low <= one && table.len() > ((one - low) >> shift) as usize);
    let n = channels.len().min(out.len());
    let (channels, out) = (&channels[..n], &mut out[..n]);
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        unsafe { avx2::encode8(table, low, one, shift, channels, out) };
        return;
    }
    for (o, &c) in out.iter_mut().zip(channels) {
        *o = encode_one(table, low, one, shift, c);
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::encode_one;

    /// [`super::encode`] eight values at a time, the rest one by one. The caller checked the table's length.
    #[target_feature(enable = "avx2")]
    pub(super) fn encode8(
        table: &[u32],
        low: u32,
        one: u32,
        shift: u32,
        channels: &[f32],
        out: &mut [u8],
    ) {
        let (inf, lo, hi) = (
            _mm256_set1_epi32(f32::INFINITY.to_bits() as i32),
            _mm256_set1_epi32(low as i32),
            _mm256_set1_epi32(one as i32),
        );
        let (within, level, one_up) = (
            _mm256_set1_epi32((1 << shift) - 1),
            _mm256_set1_epi32(0xff),
            _mm256_set1_epi32(1),
        );
        let count = _mm_cvtsi32_si128(shift as i32);
        let eight = channels.chunks_exact(8);
        let rest = eight.remainder();
        let mut outs = out.chunks_exact_mut(8);
        for (c, o) in eight.zip(&mut outs) {
            // SAFETY: `c` is eight `f32`s, 32 bytes; the load is unaligned.
            let bits = unsafe { _mm256_loadu_si256(c.as_ptr().cast()) };
            // Positive NaNs (above +∞ as `i32`) to 0, then the clamp, as `encode_one` does.
            let bits = _mm256_andnot_si256(_mm256_cmpgt_epi32(bits, inf), bits);
            let v = _mm256_min_epi32(_mm256_max_epi32(bits, lo), hi);
            let bucket = _mm256_srl_epi32(_mm256_sub_epi32(v, lo), count);
            // SAFETY: every bucket index is at most `(one − low) >> shift`, below `table.len()` (the caller's
            // assertion), so every one of the eight 4-byte reads is inside `table`.
            let e = unsafe { _mm256_i32gather_epi32::<4>(table.as_ptr().cast(), bucket) };
            // `level + 1` where the bits within the bucket reach the offset, else `level`: the comparison is
            // −1 exactly where `offset > within` (both below 2³¹, so the signed comparison is the unsigned one).
            let short = _mm256_cmpgt_epi32(_mm256_srli_epi32::<8>(e), _mm256_and_si256(v, within));
            let byte =
                _mm256_add_epi32(_mm256_add_epi32(_mm256_and_si256(e, level), one_up), short);
            // Eight values 0 ..= 255 to eight bytes: the packs keep each 128-bit half's four in its low dword.
            let w = _mm256_packus_epi32(byte, byte);
            let b = _mm256_packus_epi16(w, w);
            let lo4 = _mm_cvtsi128_si32(_mm256_castsi256_si128(b)) as u32;
            let hi4 = _mm_cvtsi128_si32(_mm256_extracti128_si256::<1>(b)) as u32;
            o[..4].copy_from_slice(&lo4.to_le_bytes());
            o[4..].copy_from_slice(&hi4.to_le_bytes());
        }
        for (o, &c) in outs.into_remainder().iter_mut().zip(rest) {
            *o = encode_one(table, low, one, shift, c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table with a boundary in most buckets, so both outcomes of the comparison and every clamp are taken.
    fn table() -> (Vec<u32>, u32, u32, u32) {
        let (low, one, shift) = (113u32 << 23, 127u32 << 23, 16u32);
        let len = ((one - low) >> shift) as usize + 1;
        let t = (0..len as u32)
            .map(|i| ((i.wrapping_mul(2_654_435_761) % (1 << shift)) << 8) | (i * 255 / len as u32))
            .collect();
        (t, low, one, shift)
    }

    /// The eight-lane path gives `encode_one`'s byte for every value tried: a stride through all 2³² bit
    /// patterns (NaNs of both signs, ±∞, ±0, subnormals, negatives, values past 1), at lengths that leave every
    /// remainder.
    #[test]
    fn eight_lanes_equal_one_at_a_time() {
        let (t, low, one, shift) = table();
        let values: Vec<f32> = (0..=u32::MAX)
            .step_by(4099)
            .map(f32::from_bits)
            .chain([f32::NAN, -f32::NAN, f32::INFINITY, -0.0, 0.0, 1.0, 0.5])
            .collect();
        for len in [values.len(), values.len() - 1, values.len() - 7, 3] {
            let mut out = vec![0u8; len];
            encode(&t, low, one, shift, &values[..len], &mut out);
            for (i, (&o, &c)) in out.iter().zip(&values).enumerate() {
                assert_eq!(o, encode_one(&t, low, one, shift, c), "value {i}: {c:e}");
            }
        }
    }
}
