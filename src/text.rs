//! Bitmap text for image labels, drawn with the public-domain 8×8 font of the `font8x8` crate.
//!
//! Only ASCII is drawn (the crate's `legacy::BASIC_LEGACY` table, available without its default features);
//! any other character is drawn as `?`. Each glyph is a square of [`GLYPH_SIZE`] × `scale` pixels, one glyph per
//! character with no extra spacing (the font has its own blank column). Everything is clipped to the image, so
//! text may start off-image or run past its edge.

use crate::image::Image;

/// Width and height of one glyph at scale 1, in pixels.
pub const GLYPH_SIZE: u32 = 8;

/// The 8 row bitmaps of `c` (bit `k` of row `r` is the pixel at column `k`, row `r`, from the top-left).
fn glyph(c: char) -> [u8; 8] {
    let i = if c.is_ascii() {
        c as usize
    } else {
        '?' as usize
    };
    font8x8::legacy::BASIC_LEGACY[i]
}

/// Width in pixels of `text` drawn at `scale` (characters × 8 × scale, saturating).
pub fn text_width(text: &str, scale: u32) -> u32 {
    let n = u32::try_from(text.chars().count()).unwrap_or(u32::MAX);
    n.saturating_mul(GLYPH_SIZE).saturating_mul(scale)
}

/// Draws `text` with its top-left corner at `(x, y)`, each font pixel a `scale` × `scale` block of `color`
/// (linear RGB), clipped to the image; background pixels are left alone. Returns the width drawn over, in pixels
/// ([`text_width`]). `scale` 0 draws nothing.
pub fn draw_text(img: &mut Image, x: i32, y: i32, scale: u32, text: &str, color: [f32; 3]) -> u32 {
    let s = i64::from(scale);
    let (w, h) = (i64::from(img.width), i64::from(img.height));
    for (k, c) in text.chars().enumerate() {
        let gx = i64::from(x) + k as i64 * 8 * s;
        if gx >= w {
            break;
        }
        for (row, bits) in glyph(c).iter().enumerate() {
            for col in 0..8 {
                if bits & (1 << col) == 0 {
                    continue;
                }
                let px = gx + col * s;
                let py = i64::from(y) + row as i64 * s;
                for yy in py.max(0)..(py + s).min(h) {
                    for xx in px.max(0)..(px + s).min(w) {
                        img.set(xx as u32, yy as u32, color);
                    }
                }
            }
        }
    }
    text_width(text, scale)
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [f32; 3] = [1.0; 3];

    fn lit(img: &Image) -> Vec<(u32, u32)> {
        let mut out = Vec::new();
        for y in 0..img.height {
            for x in 0..img.width {
                if img.get(x, y) == WHITE {
                    out.push((x, y));
                }
            }
        }
        out
    }

    #[test]
    fn glyph_l_is_drawn_upright_and_unmirrored() {
        // 'L' in font8x8: a vertical stem on the left and a foot along the bottom, extending right.
        let mut img = Image::filled(8, 8, [0.0; 3]);
        draw_text(&mut img, 0, 0, 1, "L", WHITE);
        let px = lit(&img);
        let stem_x = px.iter().map(|p| p.0).min().unwrap();
        let top_y = px.iter().map(|p| p.1).min().unwrap();
        let bottom_y = px.iter().map(|p| p.1).max().unwrap();
        // Top row: only the stem (left); bottom row: wider, reaching to the right.
        let top_row: Vec<u32> = px.iter().filter(|p| p.1 == top_y).map(|p| p.0).collect();
        let bottom_row: Vec<u32> = px.iter().filter(|p| p.1 == bottom_y).map(|p| p.0).collect();
        assert!(
            top_row.iter().max().unwrap() < &4,
            "top row {top_row:?} should be the left stem"
        );
        assert!(
            bottom_row.len() > top_row.len() + 2,
            "bottom row {bottom_row:?} should be the foot"
        );
        assert!(bottom_row.contains(&stem_x));
    }

    #[test]
    fn scale_two_doubles_every_pixel() {
        let mut one = Image::filled(16, 8, [0.0; 3]);
        let mut two = Image::filled(32, 16, [0.0; 3]);
        assert_eq!(draw_text(&mut one, 0, 0, 1, "A7", WHITE), 16);
        assert_eq!(draw_text(&mut two, 0, 0, 2, "A7", WHITE), 32);
        for y in 0..16 {
            for x in 0..32 {
                assert_eq!(two.get(x, y), one.get(x / 2, y / 2), "at ({x}, {y})");
            }
        }
        assert!(!lit(&one).is_empty());
    }

    #[test]
    fn space_draws_nothing_and_non_ascii_draws_question_mark() {
        let mut img = Image::filled(16, 8, [0.0; 3]);
        draw_text(&mut img, 0, 0, 1, "  ", WHITE);
        assert!(lit(&img).is_empty());
        let mut q = Image::filled(8, 8, [0.0; 3]);
        let mut e = Image::filled(8, 8, [0.0; 3]);
        draw_text(&mut q, 0, 0, 1, "?", WHITE);
        draw_text(&mut e, 0, 0, 1, "é", WHITE);
        assert_eq!(q, e);
        assert!(!lit(&q).is_empty());
    }

    #[test]
    fn text_is_clipped_not_panicking() {
        let mut img = Image::filled(10, 5, [0.0; 3]);
        draw_text(&mut img, -5, -3, 2, "Hello, world", WHITE);
        draw_text(&mut img, 8, 4, 3, "XYZ", WHITE);
        draw_text(&mut img, i32::MAX, i32::MIN, u32::MAX, "W", WHITE);
        draw_text(&mut img, 0, 0, 0, "W", WHITE);
        assert!(!lit(&img).is_empty());
    }
}
