//! Linear-light RGB images and their 8-bit sRGB PNG encoding (SPEC §5, §8).

use std::io::{self, Write};

use glam::Vec3;
use rayon::prelude::*;
use std::path::Path;

use crate::wide::Buckets;

/// Channels per job of [`Image::to_rgb8`] (64 KiB of output, 256 KiB of input): a 1024² image is 48 jobs.
const ENCODE_CHUNK: usize = 1 << 16;

/// A linear RGB image, row-major from the top-left, one `[r, g, b]` per pixel.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: u32,
    /// Height in pixels.
    pub height: u32,
    /// `width * height` linear RGB pixels, row 0 at the top.
    pub pixels: Vec<[f32; 3]>,
}

impl Image {
    /// An image filled with one linear colour.
    pub fn filled(width: u32, height: u32, color: [f32; 3]) -> Image {
        Image {
            width,
            height,
            pixels: vec![color; width as usize * height as usize],
        }
    }

    /// The pixel at column `x`, row `y`.
    pub fn get(&self, x: u32, y: u32) -> [f32; 3] {
        self.pixels[y as usize * self.width as usize + x as usize]
    }

    /// Sets the pixel at column `x`, row `y`.
    pub fn set(&mut self, x: u32, y: u32, c: [f32; 3]) {
        let w = self.width as usize;
        self.pixels[y as usize * w + x as usize] = c;
    }

    /// Copies `src` into this image with its top-left corner at `(x, y)`, clipped to the bounds.
    pub fn blit(&mut self, src: &Image, x: u32, y: u32) {
        for sy in 0..src.height {
            let dy = y + sy;
            if dy >= self.height {
                break;
            }
            for sx in 0..src.width {
                let dx = x + sx;
                if dx >= self.width {
                    break;
                }
                self.set(dx, dy, src.get(sx, sy));
            }
        }
    }

    /// 8-bit RGB bytes: each channel clamped to [0, 1] (NaN becomes 0), then sRGB-encoded ([`srgb8`]) unless
    /// `linear` (then `round(255·c)`).
    ///
    /// Bands of rows are encoded in parallel (rayon), each channel by one look-up without branches
    /// (a table indexed by the float's high bits); the bytes are those of [`srgb8`] channel by channel.
    pub fn to_rgb8(&self, linear: bool) -> Vec<u8> {
        let channels = self.pixels.as_flattened();
        let mut out = vec![0u8; channels.len()];
        let jobs = out
            .par_chunks_mut(ENCODE_CHUNK)
            .zip(channels.par_chunks(ENCODE_CHUNK));
        if linear {
            jobs.for_each(|(out, channels)| {
                for (o, &c) in out.iter_mut().zip(channels) {
                    let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
                    *o = (c * 255.0 + 0.5) as u8;
                }
            });
        } else {
            let table = Srgb8Table::get();
            jobs.for_each(|(out, channels)| table.encode_all(channels, out));
        }
        out
    }

    /// Encodes the image as an 8-bit RGB PNG into `w` (sRGB unless `linear`), deflated at
    /// [`PngCompression::DEFAULT`] (fast).
    pub fn write_png(&self, w: &mut dyn Write, linear: bool) -> io::Result<()> {
        self.write_png_with(w, linear, PngCompression::DEFAULT)
    }

    /// [`Image::write_png`] at the given deflate level.
    pub fn write_png_with(
        &self,
        w: &mut dyn Write,
        linear: bool,
        compression: PngCompression,
    ) -> io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        enc.set_compression(match compression {
            PngCompression::Fast => png::Compression::Fast,
            PngCompression::Balanced => png::Compression::Balanced,
            PngCompression::High => png::Compression::High,
        });
        if !linear {
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        let mut writer = enc.write_header().map_err(io::Error::other)?;
        writer
            .write_image_data(&self.to_rgb8(linear))
            .map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    }

    /// Writes the PNG to `path` atomically (temporary file, then rename), deflated at
    /// [`PngCompression::DEFAULT`].
    pub fn save_png(&self, path: &Path, linear: bool) -> io::Result<()> {
        self.save_png_with(path, linear, PngCompression::DEFAULT)
    }

    /// [`Image::save_png`] at the given deflate level.
    pub fn save_png_with(
        &self,
        path: &Path,
        linear: bool,
        compression: PngCompression,
    ) -> io::Result<()> {
        crate::output::write_atomic(path, |w| self.write_png_with(w, linear, compression))
    }
}

/// How hard a PNG is deflated (the `png` crate's levels): encoding time against file size, never the pixels. On
/// the gallery vase rendered at 800×800 (`revolve render profiles/vase.txt`), the three levels make files of 141,
/// 98 and 95 KB, and the whole command takes about 28, 70 and 145 ms (ten runs of each, taking turns).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PngCompression {
    /// The `png` crate's fast deflate: a few milliseconds where the other levels take tens. The default: a render
    /// is written far more often than it is archived.
    Fast,
    /// Its balanced level.
    Balanced,
    /// Its high level: the smallest files, the slowest.
    High,
}

impl PngCompression {
    /// The level [`Image::write_png`] and [`Image::save_png`] use.
    pub const DEFAULT: PngCompression = PngCompression::Fast;
    /// Every level, fastest first.
    pub const ALL: [PngCompression; 3] = [
        PngCompression::Fast,
        PngCompression::Balanced,
        PngCompression::High,
    ];

    /// The lower-case name used on the command line.
    pub fn name(self) -> &'static str {
        match self {
            PngCompression::Fast => "fast",
            PngCompression::Balanced => "balanced",
            PngCompression::High => "high",
        }
    }
}

impl Default for PngCompression {
    fn default() -> Self {
        Self::DEFAULT
    }
}

impl std::fmt::Display for PngCompression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for PngCompression {
    type Err = crate::names::UnknownName;

    /// Parses `fast`, `balanced` or `high` (case-insensitive).
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let all = PngCompression::ALL;
        crate::names::find(
            &all,
            PngCompression::name,
            s,
            "PNG compression",
            "fast, balanced or high",
        )
    }
}

/// The sRGB transfer function (IEC 61966-2-1) from linear `c` in [0, 1].
pub fn srgb_encode(c: f32) -> f32 {
    if c <= 0.003_130_8 {
        12.92 * c
    } else {
        1.055 * c.powf(1.0 / 2.4) - 0.055
    }
}

/// Inverse of [`srgb_encode`]: sRGB-encoded `e` in [0, 1] to linear.
pub fn srgb_decode(e: f32) -> f32 {
    if e <= 0.040_45 {
        e / 12.92
    } else {
        ((e + 0.055) / 1.055).powf(2.4)
    }
}

/// The 8-bit sRGB level nearest to linear `c` (SPEC §8): `round(255 · srgb_encode(c))` in exact arithmetic,
/// after clamping to [0, 1] (NaN gives 0).
///
/// Exact means the level boundaries are the linear values `srgb_decode((k − ½) / 255)` computed in `f64`, so
/// the result never depends on the rounding of an `f32` power; it is a table look-up, about fifty times faster
/// than evaluating the transfer function per channel.
pub fn srgb8(c: f32) -> u8 {
    Srgb8Table::get().encode(c)
}

/// The look-up behind [`srgb8`]: `bound[k]` is the least `f32` at or above the boundary between levels `k − 1`
/// and `k` (`bound[0] = 0`), and `level[i]` the level of the least `f32` whose bits shifted right by
/// [`Srgb8Table::SHIFT`] are `i`. A channel's level is its bucket's level, stepped up past any boundary inside
/// the bucket (at most one: a bucket spans 2⁻⁷ in relative size, adjacent boundaries are at least 0.9% apart).
///
/// `fast` holds the same for [`Srgb8Table::encode_fast`], one `u32` per bucket from [`Srgb8Table::LOW`] (every
/// `f32` below it is level 0) up to 1.0: `((level + 1) << 16) − offset`, with `level` the bucket's and `offset`
/// the position within the bucket (its low 16 bits) of the boundary it holds, or 2¹⁶ (never reached) when it
/// holds none ([`Buckets`]).
struct Srgb8Table {
    bound: [f32; 256],
    level: Vec<u8>,
    fast: Box<[u32; Srgb8Table::FAST_LEN]>,
}

impl Srgb8Table {
    /// Bits dropped from an `f32` to name its bucket: 16 leaves the exponent and seven mantissa bits.
    const SHIFT: u32 = 16;
    /// Buckets of `fast`, from [`Srgb8Table::LOW`] to 1.0 inclusive: a fixed length, so that the clamped index
    /// of `encode_fast` needs no bounds check.
    const FAST_LEN: usize = ((Self::ONE - Self::LOW) >> Self::SHIFT) as usize + 1;

    fn get() -> &'static Srgb8Table {
        static TABLE: std::sync::OnceLock<Srgb8Table> = std::sync::OnceLock::new();
        TABLE.get_or_init(Srgb8Table::new)
    }

    fn new() -> Srgb8Table {
        let decode = |e: f64| {
            if e <= 0.040_45 {
                e / 12.92
            } else {
                ((e + 0.055) / 1.055).powf(2.4)
            }
        };
        let mut bound = [0.0f32; 256];
        for (k, b) in bound.iter_mut().enumerate().skip(1) {
            let t = decode((k as f64 - 0.5) / 255.0);
            let f = t as f32;
            *b = if f64::from(f) < t { f.next_up() } else { f };
        }
        let buckets = (1.0f32.to_bits() >> Self::SHIFT) as usize + 1;
        let mut level = Vec::with_capacity(buckets);
        let mut k = 0usize;
        for i in 0..buckets {
            let least = f32::from_bits((i as u32) << Self::SHIFT);
            while k < 255 && least >= bound[k + 1] {
                k += 1;
            }
            level.push(k as u8);
        }
        let fast = (Self::LOW >> Self::SHIFT..=Self::ONE >> Self::SHIFT)
            .map(|i| {
                let start = i << Self::SHIFT;
                let k = level[i as usize];
                let next = bound
                    .get(usize::from(k) + 1)
                    .map_or(u32::MAX, |b| b.to_bits());
                let offset = next.saturating_sub(start).min(1 << Self::SHIFT);
                // At most one boundary per bucket: the one after `next` lies beyond it.
                let after = bound
                    .get(usize::from(k) + 2)
                    .map_or(u32::MAX, |b| b.to_bits());
                assert!(
                    after - start >= 1 << Self::SHIFT,
                    "two sRGB boundaries in bucket {i}"
                );
                // `((level + 1) << SHIFT) − offset`: adding the bits within the bucket and shifting gives
                // `level + 1` exactly from `offset` on (`wide::Buckets`).
                ((u32::from(k) + 1) << Self::SHIFT) - offset
            })
            .collect::<Vec<u32>>()
            .into_boxed_slice()
            .try_into()
            .expect("FAST_LEN buckets from LOW to 1.0");
        Srgb8Table { bound, level, fast }
    }

    /// The bits of the least bucket of `fast`: 2⁻¹⁴, below the first boundary (about 1.5e-4).
    const LOW: u32 = 113 << 23;
    /// The bits of 1.0.
    const ONE: u32 = 127 << 23;

    /// [`Srgb8Table::encode`] without branches, from `fast`: the channel's bits clamped to the table's range
    /// as integers (the bits of non-negative `f32`s are in the order of their values; negatives, −0 and
    /// negative NaNs are negative as `i32`, and positive NaNs above +∞ are mapped to 0 first), then one
    /// look-up and one comparison.
    #[cfg(test)]
    #[inline]
    fn encode_fast(&self, c: f32) -> u8 {
        self.buckets().one(c)
    }

    /// `fast` as the lane layer reads it.
    fn buckets(&self) -> Buckets<'_> {
        Buckets::new(&self.fast[..], Self::LOW, Self::ONE, Self::SHIFT)
    }

    /// [`Srgb8Table::encode_fast`] of every channel into `out`, eight at a time where the CPU has AVX2 (one
    /// gather of eight buckets: the same integer steps, so the same bytes).
    fn encode_all(&self, channels: &[f32], out: &mut [u8]) {
        self.buckets().encode(channels, out);
    }

    #[inline]
    fn encode(&self, c: f32) -> u8 {
        // NaN, −0 and negatives (whose bits would name no bucket) are level 0.
        if c.is_nan() || c <= 0.0 {
            return 0;
        }
        if c >= 1.0 {
            return 255;
        }
        let mut k = self.level[(c.to_bits() >> Self::SHIFT) as usize] as usize;
        while k < 255 && c >= self.bound[k + 1] {
            k += 1;
        }
        k as u8
    }
}

/// A colour as every renderer writes it into an [`Image`]: NaN → 0, ±inf → ±`f32::MAX`, per channel, so that no
/// NaN or infinity reaches a file (the 8-bit encoding then clamps to [0, 1]).
#[inline(always)]
pub fn sanitize(c: Vec3) -> Vec3 {
    // Fast path: a finite sum means every channel is finite (an infinity or NaN makes the sum inf or NaN).
    if (c.x + c.y + c.z).is_finite() {
        return c;
    }
    let f = |v: f32| {
        if v.is_nan() {
            0.0
        } else {
            v.clamp(-f32::MAX, f32::MAX)
        }
    };
    Vec3::new(f(c.x), f(c.y), f(c.z))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `255 · srgb_encode(c)` in `f64`, the value [`srgb8`] rounds.
    fn exact(c: f64) -> f64 {
        let e = if c <= 0.003_130_8 {
            12.92 * c
        } else {
            1.055 * c.powf(1.0 / 2.4) - 0.055
        };
        255.0 * e
    }

    /// Every level's boundary is where the level changes: the boundary itself encodes to the level, the float
    /// just below it to the level below, and the exact encoding of both lies on the right side of `k − ½`.
    #[test]
    fn srgb8_changes_level_exactly_at_each_boundary() {
        let t = Srgb8Table::get();
        for k in 1..=255usize {
            let b = t.bound[k];
            assert_eq!(srgb8(b), k as u8, "boundary {k} at {b:e}");
            let below = b.next_down();
            assert_eq!(srgb8(below), (k - 1) as u8, "just below boundary {k}");
            assert!(exact(f64::from(b)) >= k as f64 - 0.5 - 1e-9);
            assert!(exact(f64::from(below)) < k as f64 - 0.5 + 1e-9);
        }
    }

    /// Across a sweep of values (evenly spaced, and geometrically down to the subnormals), the level is the
    /// exact encoding rounded to nearest, within the `f64` evaluation's error at a tie; and it agrees with the
    /// `f32` formula `(srgb_encode(c)·255 + ½)` to one level, which it replaced.
    #[test]
    fn srgb8_rounds_the_exact_encoding() {
        let mut values: Vec<f32> = (0..=200_000).map(|i| i as f32 / 200_000.0).collect();
        let mut c = 1.0f32;
        while c > 1e-40 {
            values.push(c);
            c *= 0.93;
        }
        for c in values {
            let got = srgb8(c);
            let e = exact(f64::from(c));
            assert!(
                (f64::from(got) - e).abs() <= 0.5 + 1e-9,
                "{c:e}: {got} for {e}"
            );
            let old = (srgb_encode(c) * 255.0 + 0.5) as u8;
            assert!(got.abs_diff(old) <= 1, "{c:e}: {got} against {old}");
        }
    }

    #[test]
    fn srgb8_clamps_and_maps_nan_to_zero() {
        for (c, want) in [
            (f32::NAN, 0),
            (-0.0, 0),
            (0.0, 0),
            (-1.0, 0),
            (f32::NEG_INFINITY, 0),
            (1.0, 255),
            (1.5, 255),
            (f32::INFINITY, 255),
            (f32::MIN_POSITIVE / 4.0, 0),
            (0.5, 188),
            (0.18, 118),
        ] {
            assert_eq!(srgb8(c), want, "{c}");
        }
    }

    /// The image's bytes are the channels' levels in order, linear or sRGB.
    #[test]
    fn to_rgb8_encodes_each_channel_in_order() {
        let img = Image {
            width: 2,
            height: 1,
            pixels: vec![[0.0, 0.5, 1.0], [f32::NAN, 0.18, 2.0]],
        };
        assert_eq!(img.to_rgb8(false), vec![0, 188, 255, 0, 118, 255]);
        assert_eq!(img.to_rgb8(true), vec![0, 128, 255, 0, 46, 255]);
    }

    /// A small xorshift generator, for test values.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> u32 {
            self.0 ^= self.0 << 13;
            self.0 ^= self.0 >> 7;
            self.0 ^= self.0 << 17;
            (self.0 >> 32) as u32
        }
    }

    /// Values that exercise every path of the encodings: NaNs of both signs and several payloads, ±∞, ±0,
    /// ±subnormals, negatives, values above 1, ±`f32::MAX`, 1 and its neighbours, every level's boundary and
    /// the floats around it, every bucket's first and last float (from below the fast table's range up to
    /// 1), and random bit patterns and random values in [0, 1] and [−0.5, 1.5].
    fn edge_and_random_values() -> Vec<f32> {
        let t = Srgb8Table::get();
        let mut v: Vec<f32> = [
            0x7FC0_0000u32,
            0x7FC0_0001,
            0x7F80_0001,
            0x7FFF_FFFF,
            0xFFC0_0000,
            0xFF80_0001,
            0xFFFF_FFFF,
            0x7F80_0000,
            0xFF80_0000,
            0,
            0x8000_0000,
            1,
            2,
            0x007F_FFFF,
            0x0080_0000,
            0x8000_0001,
            0x807F_FFFF,
            0x7F7F_FFFF,
            0xFF7F_FFFF,
            Srgb8Table::LOW,
            Srgb8Table::LOW - 1,
            Srgb8Table::ONE,
        ]
        .into_iter()
        .map(f32::from_bits)
        .collect();
        v.extend([
            1.0f32.next_down(),
            1.0f32.next_up(),
            1.5,
            2.0,
            255.0,
            -1.0,
            -0.5,
            -1e-30,
            1e-40,
        ]);
        for &b in &t.bound {
            let mut x = b;
            for _ in 0..8 {
                x = x.next_down();
            }
            for _ in 0..17 {
                v.push(x);
                x = x.next_up();
            }
        }
        for i in (Srgb8Table::LOW >> Srgb8Table::SHIFT) - 4..=Srgb8Table::ONE >> Srgb8Table::SHIFT {
            let start = i << Srgb8Table::SHIFT;
            for bits in [start, start + 1, start + (1 << Srgb8Table::SHIFT) - 1] {
                v.push(f32::from_bits(bits));
            }
        }
        let mut rng = Rng(0x9E37_79B9_7F4A_7C15);
        for _ in 0..400_000 {
            v.push(f32::from_bits(rng.next()));
            v.push(rng.next() as f32 / u32::MAX as f32);
            v.push(rng.next() as f32 / u32::MAX as f32 * 2.0 - 0.5);
        }
        v
    }

    /// The branch-free look-up is the table's reference encoding ([`srgb8`]) for every value tried.
    #[test]
    fn encode_fast_equals_the_reference_encoding() {
        let t = Srgb8Table::get();
        let values = edge_and_random_values();
        assert!(values.len() > 1_200_000);
        for c in values {
            assert_eq!(
                t.encode_fast(c),
                t.encode(c),
                "{c:e} (bits {:#010x})",
                c.to_bits()
            );
        }
    }

    /// `to_rgb8`, in parallel bands, gives the bytes of the encoding it replaced (one channel at a time through
    /// [`srgb8`], or `round(255·c)` for linear) on an image whose size is no multiple of the bands'.
    #[test]
    fn to_rgb8_equals_the_sequential_encoding() {
        let values = edge_and_random_values();
        let (width, height) = (1031u32, 401u32);
        let pixels: Vec<[f32; 3]> = (0..(width * height) as usize)
            .map(|i| [0, 1, 2].map(|k| values[(3 * i + k) % values.len()]))
            .collect();
        let img = Image {
            width,
            height,
            pixels,
        };
        let channels = img.pixels.as_flattened();
        let srgb: Vec<u8> = channels.iter().map(|&c| srgb8(c)).collect();
        let linear: Vec<u8> = channels
            .iter()
            .map(|&c| {
                let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
                (c * 255.0 + 0.5) as u8
            })
            .collect();
        assert!(srgb.len() > 2 * ENCODE_CHUNK && !srgb.len().is_multiple_of(ENCODE_CHUNK));
        assert!(img.to_rgb8(false) == srgb, "sRGB");
        assert!(img.to_rgb8(true) == linear, "linear");
    }

    /// Every deflate level decodes to the same 8-bit pixels (sRGB and linear), and the slower levels make a
    /// smooth gradient image smaller than the fast one; names parse back, case-insensitively.
    #[test]
    fn every_png_compression_decodes_to_the_same_pixels() {
        let (w, h) = (97u32, 61u32);
        let pixels = (0..w * h)
            .map(|i| {
                let (x, y) = ((i % w) as f32 / w as f32, (i / w) as f32 / h as f32);
                [x, y, (x * y).sqrt()]
            })
            .collect();
        let img = Image {
            width: w,
            height: h,
            pixels,
        };
        for linear in [false, true] {
            let mut sizes = Vec::new();
            for c in PngCompression::ALL {
                let mut bytes = Vec::new();
                img.write_png_with(&mut bytes, linear, c).unwrap();
                let mut reader = png::Decoder::new(std::io::Cursor::new(&bytes[..]))
                    .read_info()
                    .unwrap();
                let mut buf = vec![0; reader.output_buffer_size().unwrap()];
                let info = reader.next_frame(&mut buf).unwrap();
                assert_eq!((info.width, info.height), (w, h));
                assert_eq!(&buf[..info.buffer_size()], &img.to_rgb8(linear)[..], "{c}");
                sizes.push(bytes.len());
            }
            assert!(sizes[1] < sizes[0] && sizes[2] <= sizes[1], "{sizes:?}");
            let mut default = Vec::new();
            img.write_png(&mut default, linear).unwrap();
            assert_eq!(default.len(), sizes[0], "the default is the fast level");
        }
        for c in PngCompression::ALL {
            assert_eq!(c.name().to_uppercase().parse::<PngCompression>(), Ok(c));
        }
        assert!(
            "best"
                .parse::<PngCompression>()
                .unwrap_err()
                .to_string()
                .contains("`best`")
        );
    }
}
