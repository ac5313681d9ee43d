//! A byte per `f32` through a table of buckets, eight values at a time: the 8-bit sRGB encode of
//! `Image::to_rgb8` (its table, `image::Srgb8Table`, is described there).
//!
//! The look-up is integer work on the float's bits, so the eight-lane path gives the scalar path's bytes by
//! construction: the same clamp, the same bucket, the same add and shift. On x86-64 with AVX2 eight buckets
//! are fetched with one gather (`vpgatherdd`), four gathers' bytes stored at once; elsewhere, or on a CPU
//! without AVX2, each value goes through [`Buckets::one`].
//!
//! This file is `unsafe` code: the AVX2 loop's loads, gather and target-feature call, each with its reason.

#![allow(unsafe_code)]

/// A table of buckets and its range: what both paths read. `table` holds, for bucket `i` (the clamped bits
/// `v` with `(v − low) >> shift == i`), `((level + 1) << shift) − offset`: the bucket's byte `level`, plus one
/// for the values whose bits within the bucket reach `offset` (`0 ..= 1 << shift`; `1 << shift` when none does).
#[derive(Clone, Copy)]
pub(crate) struct Buckets<'a> {
    /// One entry per bucket: at least `((one − low) >> shift) + 1` (checked by [`Buckets::new`]).
    table: &'a [u32],
    /// The bits of the least value with a bucket of its own; everything below shares bucket 0.
    low: u32,
    /// The bits of the greatest value; everything above shares its bucket.
    one: u32,
    /// Bits dropped from a value to name its bucket.
    shift: u32,
}

impl<'a> Buckets<'a> {
    /// The table for values `low ..= one` (as bits) in buckets of `1 << shift`; panics if `table` is too short
    /// for that range (so the gather stays in bounds) or an entry could pass 255.
    pub(crate) fn new(table: &'a [u32], low: u32, one: u32, shift: u32) -> Buckets<'a> {
        assert!(low <= one && shift < 24 && table.len() > ((one - low) >> shift) as usize);
        assert!(table.iter().all(|&e| e <= 256 << shift));
        Buckets {
            table,
            low,
            one,
            shift,
        }
    }

    /// The rule both paths follow, spelt out for one value: `bits` are the float's bits as `i32`; positive NaNs
    /// (above +∞) become 0, then the bits are clamped to `[low, one]` (negative floats, −0 and negative NaNs
    /// are negative as `i32`, so they clamp to `low`); the byte is `(entry + within) >> shift`, with `within`
    /// the bits inside the bucket: `level + 1` when `within ≥ offset`, else `level`, with no comparison.
    #[inline(always)]
    pub(crate) fn one(&self, c: f32) -> u8 {
        let bits = c.to_bits() as i32;
        let bits = if bits > f32::INFINITY.to_bits() as i32 {
            0
        } else {
            bits
        };
        let v = bits.clamp(self.low as i32, self.one as i32) as u32;
        let e = self.table[((v - self.low) >> self.shift) as usize];
        ((e + (v & ((1 << self.shift) - 1))) >> self.shift) as u8
    }

    /// `out[i]` is [`Buckets::one`] of `channels[i]`, for the shorter of the two lengths.
    pub(crate) fn encode(&self, channels: &[f32], out: &mut [u8]) {
        let n = channels.len().min(out.len());
        let (channels, out) = (&channels[..n], &mut out[..n]);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2, checked just above.
            unsafe { avx2::encode32(self, channels, out) };
            return;
        }
        for (o, &c) in out.iter_mut().zip(channels) {
            *o = self.one(c);
        }
    }
}

#[cfg(target_arch = "x86_64")]
mod avx2 {
    use std::arch::x86_64::*;

    use super::Buckets;

    /// Eight values' bytes (each `0 ..= 255`) in the low byte of each 32-bit lane, by [`Buckets::one`]'s steps.
    #[target_feature(enable = "avx2")]
    #[inline]
    fn eight(b: &Buckets<'_>, c: &[f32]) -> __m256i {
        let (inf, lo, hi) = (
            _mm256_set1_epi32(f32::INFINITY.to_bits() as i32),
            _mm256_set1_epi32(b.low as i32),
            _mm256_set1_epi32(b.one as i32),
        );
        let within = _mm256_set1_epi32((1 << b.shift) - 1);
        let count = _mm_cvtsi32_si128(b.shift as i32);
        debug_assert!(c.len() >= 8);
        // SAFETY: `c` holds at least eight `f32`s (32 bytes; the callers pass exact chunks); the load is
        // unaligned.
        let bits = unsafe { _mm256_loadu_si256(c.as_ptr().cast()) };
        // Positive NaNs (above +∞ as `i32`) to 0, then the clamp, as `Buckets::one` does.
        let bits = _mm256_andnot_si256(_mm256_cmpgt_epi32(bits, inf), bits);
        let v = _mm256_min_epi32(_mm256_max_epi32(bits, lo), hi);
        let bucket = _mm256_srl_epi32(_mm256_sub_epi32(v, lo), count);
        // SAFETY: every bucket index is at most `(one − low) >> shift`, below `table.len()` (asserted by
        // `Buckets::new`), so every one of the eight 4-byte reads is inside `table`.
        let e = unsafe { _mm256_i32gather_epi32::<4>(b.table.as_ptr().cast(), bucket) };
        _mm256_srl_epi32(_mm256_add_epi32(e, _mm256_and_si256(v, within)), count)
    }

    /// [`Buckets::encode`] 32 values at a time (four gathers, their bytes packed into one 32-byte store), then
    /// eight at a time, the rest one by one.
    #[target_feature(enable = "avx2")]
    pub(super) fn encode32(b: &Buckets<'_>, channels: &[f32], out: &mut [u8]) {
        // The packs interleave 128-bit halves: bytes come out as a0..3 b0..3 c0..3 d0..3 | a4..7 b4..7 c4..7
        // d4..7, and this permutation of 32-bit words puts them back in order.
        let order = _mm256_setr_epi32(0, 4, 1, 5, 2, 6, 3, 7);
        let wide = channels.chunks_exact(32);
        let rest = wide.remainder();
        let mut outs = out.chunks_exact_mut(32);
        for (c, o) in wide.zip(&mut outs) {
            let (a, bb) = (eight(b, &c[..8]), eight(b, &c[8..16]));
            let (cc, d) = (eight(b, &c[16..24]), eight(b, &c[24..]));
            let bytes = _mm256_packus_epi16(_mm256_packus_epi32(a, bb), _mm256_packus_epi32(cc, d));
            let bytes = _mm256_permutevar8x32_epi32(bytes, order);
            // SAFETY: `o` is 32 bytes; the store is unaligned.
            unsafe { _mm256_storeu_si256(o.as_mut_ptr().cast(), bytes) };
        }
        let out = outs.into_remainder();
        let eights = rest.chunks_exact(8);
        let tail = eights.remainder();
        let mut outs = out.chunks_exact_mut(8);
        for (c, o) in eights.zip(&mut outs) {
            let x = eight(b, c);
            let w = _mm256_packus_epi32(x, x);
            let bytes = _mm256_packus_epi16(w, w);
            let lo4 = _mm_cvtsi128_si32(_mm256_castsi256_si128(bytes)) as u32;
            let hi4 = _mm_cvtsi128_si32(_mm256_extracti128_si256::<1>(bytes)) as u32;
            o[..4].copy_from_slice(&lo4.to_le_bytes());
            o[4..].copy_from_slice(&hi4.to_le_bytes());
        }
        for (o, &c) in outs.into_remainder().iter_mut().zip(tail) {
            *o = b.one(c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A table with a boundary in most buckets, so both outcomes of the step and every clamp are taken.
    fn table() -> (Vec<u32>, u32, u32, u32) {
        let (low, one, shift) = (113u32 << 23, 127u32 << 23, 16u32);
        let len = ((one - low) >> shift) as usize + 1;
        let t = (0..len as u32)
            .map(|i| {
                let (level, offset) = (
                    i * 255 / len as u32,
                    i.wrapping_mul(2_654_435_761) % (1 << shift),
                );
                ((level + 1) << shift) - offset
            })
            .collect();
        (t, low, one, shift)
    }

    /// The lane paths give `Buckets::one`'s byte for every value tried: a stride through all 2³² bit patterns
    /// (NaNs of both signs, ±∞, ±0, subnormals, negatives, values past 1), at lengths that leave every
    /// remainder of 32 and of 8.
    #[test]
    fn lanes_equal_one_at_a_time() {
        let (t, low, one, shift) = table();
        let b = Buckets::new(&t, low, one, shift);
        let values: Vec<f32> = (0..=u32::MAX)
            .step_by(4099)
            .map(f32::from_bits)
            .chain([f32::NAN, -f32::NAN, f32::INFINITY, -0.0, 0.0, 1.0, 0.5])
            .collect();
        for len in [
            values.len(),
            values.len() - 1,
            values.len() - 7,
            values.len() - 13,
            3,
            41,
        ] {
            let mut out = vec![0u8; len];
            b.encode(&values[..len], &mut out);
            for (i, (&o, &c)) in out.iter().zip(&values).enumerate() {
                assert_eq!(o, b.one(c), "value {i}: {c:e}");
            }
        }
    }
}
