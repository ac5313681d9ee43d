//! Linear-light RGB images and their 8-bit sRGB PNG encoding (SPEC §5, §8).

use std::io::{self, Write};
use std::path::Path;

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

    /// 8-bit RGB bytes: each channel clamped to [0, 1] (NaN becomes 0), then sRGB-encoded unless `linear`.
    pub fn to_rgb8(&self, linear: bool) -> Vec<u8> {
        let mut out = Vec::with_capacity(self.pixels.len() * 3);
        for p in &self.pixels {
            for &c in p {
                let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
                let e = if linear { c } else { srgb_encode(c) };
                out.push((e * 255.0 + 0.5) as u8);
            }
        }
        out
    }

    /// Encodes the image as an 8-bit RGB PNG into `w` (sRGB unless `linear`).
    pub fn write_png(&self, w: &mut dyn Write, linear: bool) -> io::Result<()> {
        let mut enc = png::Encoder::new(w, self.width, self.height);
        enc.set_color(png::ColorType::Rgb);
        enc.set_depth(png::BitDepth::Eight);
        if !linear {
            enc.set_source_srgb(png::SrgbRenderingIntent::Perceptual);
        }
        let mut writer = enc.write_header().map_err(io::Error::other)?;
        writer
            .write_image_data(&self.to_rgb8(linear))
            .map_err(io::Error::other)?;
        writer.finish().map_err(io::Error::other)
    }

    /// Writes the PNG to `path` atomically (temporary file, then rename).
    pub fn save_png(&self, path: &Path, linear: bool) -> io::Result<()> {
        crate::output::write_atomic(path, |w| self.write_png(w, linear))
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
