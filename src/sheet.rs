//! Sheets: grids of square picture panels, each with its label in a strip *under* the picture (never over
//! it), separated by gutters. The comparison image, the term sheet and the parameter sweep are all sheets;
//! this file only lays them out, labels them and times their renders honestly.
//!
//! Rules:
//! - A panel is `panel × panel` pixels; under it a strip of `lines` text lines (none when labels are off).
//!   Columns and rows are separated by `gutter` pixels of the gutter colour.
//! - A label line that does not fit the panel's width is cut with `…`-less truncation at the last whole
//!   character; the caller gives a short form first when it has one.
//! - Render times are the minimum of [`TIMED_RUNS`] runs after one warm-up run, so the first panel (which pays
//!   for page faults and thread start-up) does not look slowest.

use std::time::Instant;

use glam::Vec3;

use crate::image::Image;
use crate::text::{GLYPH_SIZE, draw_text, text_width};

/// Label text colour, linear RGB.
pub const LABEL_COLOR: [f32; 3] = [0.95, 0.95, 0.95];
/// The label strip's colour, linear RGB: darker than the gutter so labels read as the panel's own.
pub const STRIP_COLOR: [f32; 3] = [0.012, 0.012, 0.012];
/// Timed runs per panel after the warm-up; the label shows their minimum.
pub const TIMED_RUNS: usize = 3;

/// The layout of a sheet: its grid, panel size, gutter and label strip.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Layout {
    /// Panels across.
    pub cols: u32,
    /// Panels down.
    pub rows: u32,
    /// Side of each square picture, pixels.
    pub panel: u32,
    /// Gap between panels, pixels.
    pub gutter: u32,
    /// Label lines under each picture (0: no strip).
    pub lines: u32,
    /// Label scale (1 = 8-pixel glyphs).
    pub scale: u32,
}

impl Layout {
    /// Height of the label strip under each picture, pixels.
    pub fn strip(&self) -> u32 {
        if self.lines == 0 {
            0
        } else {
            let pad = 3 * self.scale;
            2 * pad + self.lines * (GLYPH_SIZE + 2) * self.scale - 2 * self.scale
        }
    }

    /// Width and height of the whole sheet (saturating).
    pub fn size(&self) -> (u32, u32) {
        let span = |n: u32, cell: u32| {
            n.saturating_mul(cell)
                .saturating_add(n.saturating_sub(1).saturating_mul(self.gutter))
        };
        (
            span(self.cols, self.panel),
            span(self.rows, self.panel.saturating_add(self.strip())),
        )
    }

    /// The top-left corner of panel `(col, row)`'s picture.
    pub fn origin(&self, col: u32, row: u32) -> (u32, u32) {
        (
            col.saturating_mul(self.panel + self.gutter),
            row.saturating_mul(self.panel + self.strip() + self.gutter),
        )
    }

    /// The empty sheet, filled with `gutter` colour.
    pub fn canvas(&self, gutter: Vec3) -> Image {
        let (w, h) = self.size();
        Image::filled(w, h, gutter.to_array())
    }

    /// Puts `picture` (a `panel`-square image) at `(col, row)` and writes `lines` in the strip under it: each
    /// line the first of its candidates (long form first) that fits the panel's width, cut if none does.
    pub fn place(
        &self,
        out: &mut Image,
        col: u32,
        row: u32,
        picture: &Image,
        lines: &[Vec<String>],
    ) {
        let (x, y) = self.origin(col, row);
        out.blit(picture, x, y);
        let strip = self.strip();
        if strip == 0 {
            return;
        }
        let strip_img = Image::filled(self.panel, strip, STRIP_COLOR);
        out.blit(&strip_img, x, y + self.panel);
        let pad = 3 * self.scale;
        let line_h = (GLYPH_SIZE + 2) * self.scale;
        let room = self.panel.saturating_sub(2 * pad);
        for (i, forms) in lines.iter().take(self.lines as usize).enumerate() {
            let text = fit(forms, room, self.scale);
            let ty = y + self.panel + pad + i as u32 * line_h;
            // Drawn into a strip-sized image first, so nothing spills into the next panel.
            let mut line = Image::filled(room.max(1), line_h.min(strip), STRIP_COLOR);
            draw_text(&mut line, 0, 0, self.scale, &text, LABEL_COLOR);
            out.blit(&line, x + pad, ty);
        }
    }
}

/// The first of `forms` whose width fits `room`, or the last cut to fit.
fn fit(forms: &[String], room: u32, scale: u32) -> String {
    if let Some(f) = forms.iter().find(|f| text_width(f, scale) <= room) {
        return f.clone();
    }
    let last = forms.last().cloned().unwrap_or_default();
    let per = (GLYPH_SIZE * scale).max(1);
    last.chars().take((room / per) as usize).collect()
}

/// Runs `f` once to warm up, then [`TIMED_RUNS`] times, and returns the last result with the least time in
/// milliseconds: what a panel's label shows.
pub fn timed<R>(mut f: impl FnMut() -> R) -> (R, f64) {
    let mut out = f();
    let mut best = f64::INFINITY;
    for _ in 0..TIMED_RUNS {
        let start = Instant::now();
        out = f();
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
    }
    (out, best)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout() -> Layout {
        Layout {
            cols: 3,
            rows: 2,
            panel: 40,
            gutter: 3,
            lines: 2,
            scale: 1,
        }
    }

    #[test]
    fn size_counts_strips_and_gutters() {
        let l = layout();
        // Strip: 3 px pad, two 10-px lines less the last line's 2 px of spacing, 3 px pad = 24.
        assert_eq!(l.strip(), 24);
        assert_eq!(l.size(), (3 * 40 + 2 * 3, 2 * (40 + 24) + 3));
        assert_eq!(l.origin(2, 1), (2 * 43, 64 + 3));
        let bare = Layout { lines: 0, ..l };
        assert_eq!(bare.size(), (126, 83));
    }

    #[test]
    fn labels_sit_under_the_picture_never_over_it() {
        let l = layout();
        let mut out = l.canvas(Vec3::splat(0.5));
        let picture = Image::filled(40, 40, [0.25, 0.5, 0.75]);
        let lines = vec![
            vec!["A very long label that cannot fit".into(), "Short".into()],
            vec!["x".into()],
        ];
        l.place(&mut out, 1, 0, &picture, &lines);
        let (x0, y0) = l.origin(1, 0);
        for y in 0..40 {
            for x in 0..40 {
                assert_eq!(
                    out.get(x0 + x, y0 + y),
                    [0.25, 0.5, 0.75],
                    "picture pixel ({x}, {y})"
                );
            }
        }
        // Some text was drawn in the strip, and nothing outside the panel's column.
        let lit = (0..l.strip())
            .flat_map(|y| (0..40).map(move |x| (x, y)))
            .filter(|&(x, y)| out.get(x0 + x, y0 + 40 + y) == LABEL_COLOR)
            .count();
        assert!(lit > 20, "{lit}");
        for y in 0..out.height {
            assert_eq!(out.get(x0 + 41, y), [0.5; 3], "gutter at row {y}");
        }
        assert_eq!(fit(&lines[0], 40, 1), "Short");
        assert_eq!(fit(&lines[0], 34, 1), "Shor");
        assert_eq!(fit(&["abcdefgh".to_string()], 24, 1), "abc");
    }

    #[test]
    fn timed_takes_the_least_of_the_runs_after_a_warm_up() {
        let mut calls = 0;
        let (last, ms) = timed(|| {
            calls += 1;
            if calls == 1 {
                std::thread::sleep(std::time::Duration::from_millis(30));
            }
            calls
        });
        assert_eq!(calls, 1 + TIMED_RUNS);
        assert_eq!(last, 1 + TIMED_RUNS);
        assert!(ms < 30.0, "the warm-up's 30 ms must not count: {ms}");
    }
}
