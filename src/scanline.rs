//! Scanline plots: the intensity along one image row and its derivative, to show the lecture's Mach bands.
//!
//! Gouraud shading interpolates colours linearly across each triangle, so along a row the intensity is
//! piecewise linear: continuous, but its slope jumps at every triangle edge the row crosses. The eye exaggerates
//! such slope changes into light and dark stripes (Mach bands). Phong shading lights every pixel from an
//! interpolated normal, so the slope changes far less at the edges. A plot of the row's intensity shows the
//! difference faintly; a plot of its derivative (a forward difference) shows Gouraud's staircase plainly.
//!
//! The values are what a viewer of the PNG sees: the 8-bit channel levels ([`Image::to_rgb8`]), combined into
//! one luma with the Rec. 709 weights ([`LUMA_WEIGHTS`]).

use plotters::prelude::*;

use crate::image::{Image, srgb_encode};
use crate::plot::PlotError;

/// Rec. 709 luma weights for red, green and blue (ITU-R BT.709): the intensity of a pixel is
/// `0.2126 R + 0.7152 G + 0.0722 B`. Applied to the 8-bit levels (sRGB-encoded unless linear output), they
/// give luma `Y′` in 0 ..= 255; applied to linear values, relative luminance.
pub const LUMA_WEIGHTS: [f64; 3] = [0.2126, 0.7152, 0.0722];

/// Size of the whole SVG (two stacked charts), pixels.
const SIZE: (u32, u32) = (800, 640);

/// The 8-bit intensity along row `row` of `img`, one value per column, left to right: the Rec. 709 luma
/// ([`LUMA_WEIGHTS`]) of the 8-bit levels the PNG would hold (sRGB-encoded, or `round(255·c)` when `linear`,
/// as [`Image::to_rgb8`] gives them), so 0 ..= 255. A row outside the image gives an empty vector.
pub fn scanline(img: &Image, row: u32, linear: bool) -> Vec<f64> {
    if row >= img.height {
        return Vec::new();
    }
    let w = img.width as usize;
    let start = row as usize * w;
    let line = Image {
        width: img.width,
        height: 1,
        pixels: img.pixels[start..start + w].to_vec(),
    };
    line.to_rgb8(linear)
        .chunks_exact(3)
        .map(|c| luma([f64::from(c[0]), f64::from(c[1]), f64::from(c[2])]))
        .collect()
}

/// [`scanline`] before the rounding to 8-bit levels: the luma of `255 · srgb_encode(c)` (or `255 · c` when
/// `linear`), each channel clamped to [0, 1] and NaN taken as 0, as [`Image::to_rgb8`] does. Its derivative shows
/// the slopes without the ±1 flicker the rounding adds to every pixel (which, at a few hundred pixels across, is
/// as large as Gouraud's slope changes at the triangle edges). Empty for a row outside the image.
pub fn scanline_unrounded(img: &Image, row: u32, linear: bool) -> Vec<f64> {
    if row >= img.height {
        return Vec::new();
    }
    let w = img.width as usize;
    let start = row as usize * w;
    img.pixels[start..start + w]
        .iter()
        .map(|p| {
            luma(p.map(|c| {
                let c = if c.is_nan() { 0.0 } else { c.clamp(0.0, 1.0) };
                255.0 * f64::from(if linear { c } else { srgb_encode(c) })
            }))
        })
        .collect()
}

/// The discrete forward difference `d[i] = v[i + 1] − v[i]`: one value fewer than `v` (empty for fewer than two
/// values). A NaN in `v` makes the two differences that touch it NaN.
pub fn derivative(v: &[f64]) -> Vec<f64> {
    v.windows(2).map(|p| p[1] - p[0]).collect()
}

/// The row through the brightest pixel of `img` (largest linear luminance, [`LUMA_WEIGHTS`] on the linear
/// values; the topmost and then leftmost on a tie; NaN pixels ignored): on a lit object, the row through its
/// highlight, where Gouraud's Mach bands are strongest, so a sensible default for [`scanline`]. Row 0 for an
/// empty image or one with no finite pixel.
pub fn highlight_row(img: &Image) -> u32 {
    let w = img.width.max(1) as usize;
    let mut best: Option<(f64, usize)> = None;
    for (i, p) in img.pixels.iter().enumerate() {
        let y = luma(p.map(f64::from));
        if y.is_finite() && best.is_none_or(|(b, _)| y > b) {
            best = Some((y, i));
        }
    }
    best.map_or(0, |(_, i)| (i / w) as u32)
}

fn luma(c: [f64; 3]) -> f64 {
    LUMA_WEIGHTS[0] * c[0] + LUMA_WEIGHTS[1] * c[1] + LUMA_WEIGHTS[2] * c[2]
}

/// The colour of a curve: the accuracy study's colour when the name is a shading mode (faceted blue, Gouraud
/// red, Phong green, as in `error_vs_time.svg`), else the next of a fixed palette.
fn curve_color(name: &str, index: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(0x94, 0x67, 0xbd),
        RGBColor(0xff, 0x7f, 0x0e),
        RGBColor(0x8c, 0x56, 0x4b),
        RGBColor(0xe3, 0x77, 0xc2),
        RGBColor(0x17, 0xbe, 0xcf),
        RGBColor(0x7f, 0x7f, 0x7f),
    ];
    match name.trim().to_ascii_lowercase().as_str() {
        "faceted" => RGBColor(0x1f, 0x77, 0xb4),
        "gouraud" => RGBColor(0xd6, 0x27, 0x28),
        "phong" => RGBColor(0x2c, 0xa0, 0x2c),
        _ => PALETTE[index % PALETTE.len()],
    }
}

/// The stretches of consecutive finite values of `v` as `(x, value)` points (`x` the index): a NaN or infinity
/// breaks the line instead of reaching the SVG as a coordinate. Values are clamped to ±[`MAX_DRAWN`].
fn finite_runs(v: &[f64]) -> Vec<Vec<(f64, f64)>> {
    let mut runs = Vec::new();
    let mut run = Vec::new();
    for (i, &y) in v.iter().enumerate() {
        if y.is_finite() {
            run.push((i as f64, y.clamp(-MAX_DRAWN, MAX_DRAWN)));
        } else if !run.is_empty() {
            runs.push(std::mem::take(&mut run));
        }
    }
    if !run.is_empty() {
        runs.push(run);
    }
    runs
}

/// The half-range of the derivative chart: 1.5 × the 98th percentile of the finite `|d|` (at least 1), so the
/// few huge steps where the row crosses the silhouette (object against background) do not flatten the slopes
/// inside the object, which are what the chart is for; larger values are drawn clipped at the range. At most
/// [`MAX_DRAWN`].
fn slope_limit(derivatives: &[Vec<f64>]) -> f64 {
    let mut mags: Vec<f64> = derivatives
        .iter()
        .flatten()
        .filter(|d| d.is_finite())
        .map(|d| d.abs())
        .collect();
    if mags.is_empty() {
        return 1.0;
    }
    mags.sort_by(f64::total_cmp);
    let p98 = mags[(mags.len() - 1) * 98 / 100];
    (1.5 * p98).clamp(1.0, MAX_DRAWN)
}

/// The largest magnitude drawn, and the largest half-range of the derivative chart: far beyond any 8-bit level
/// or step between two (at most 255), so it changes nothing for a [`scanline`], and small enough that the
/// pixel coordinates of curves built by hand with huge values stay within plotters' `i32` (beyond it, its
/// coordinate mapping overflows).
const MAX_DRAWN: f64 = 1e6;

/// The SVG text of a scanline plot of `row`: two stacked charts sharing the x axis (pixel column), the
/// intensity of each named curve (from [`scanline`], 0 ..= 255) above and its [`derivative`] below, one colour
/// per curve with a legend in each. The derivative's axis spans the slopes inside the object (see
/// `slope_limit`): the silhouette's steps are clipped, and the caption says so. Non-finite values (and the
/// differences that touch them) leave gaps; empty curves draw only their legend entry. The caller writes the text (atomically, e.g. with
/// [`crate::output::write_atomic`]). The only error is the plotting backend's ([`PlotError`]).
pub fn plot_svg(curves: &[(&str, Vec<f64>)], row: u32, title: &str) -> Result<String, PlotError> {
    let derivatives: Vec<Vec<f64>> = curves.iter().map(|(_, v)| derivative(v)).collect();
    let columns = curves.iter().map(|(_, v)| v.len()).max().unwrap_or(0);
    let x_max = (columns.max(2) - 1) as f64;
    let slope = slope_limit(&derivatives);
    let clipped = derivatives
        .iter()
        .flatten()
        .any(|d| d.is_finite() && d.abs() > slope);
    let derivatives: Vec<Vec<f64>> = derivatives
        .into_iter()
        .map(|d| {
            d.into_iter()
                .map(|x| {
                    if x.is_finite() {
                        x.clamp(-slope, slope)
                    } else {
                        f64::NAN
                    }
                })
                .collect()
        })
        .collect();
    let slope_caption = if clipped {
        format!("its derivative (forward difference; steps beyond ±{slope:.1} clipped)")
    } else {
        "its derivative (forward difference)".to_string()
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, SIZE).into_drawing_area();
        root.fill(&WHITE)?;
        let body = root.titled(&format!("{title} (row {row})"), ("sans-serif", 18))?;
        let panels = body.split_evenly((2, 1));
        let charts = [
            (
                &panels[0],
                curves.iter().map(|(_, v)| v.as_slice()).collect::<Vec<_>>(),
                (-5.0, 260.0),
                "8-bit luma",
                "intensity along the row",
            ),
            (
                &panels[1],
                derivatives.iter().map(Vec::as_slice).collect(),
                (-slope * 1.05, slope * 1.05),
                "luma step per pixel",
                slope_caption.as_str(),
            ),
        ];
        for (area, values, (y0, y1), y_desc, caption) in charts {
            let mut chart = ChartBuilder::on(area)
                .caption(caption, ("sans-serif", 14))
                .margin(10)
                .x_label_area_size(34)
                .y_label_area_size(50)
                .build_cartesian_2d(0.0..x_max, y0..y1)?;
            chart
                .configure_mesh()
                .x_labels(10)
                .y_labels(8)
                .x_desc("x, pixel column")
                .y_desc(y_desc)
                .label_style(("sans-serif", 11))
                .draw()?;
            for (i, ((name, _), v)) in curves.iter().zip(values).enumerate() {
                let color = curve_color(name, i);
                let mut runs = finite_runs(v);
                if runs.is_empty() {
                    runs.push(Vec::new());
                }
                for (k, run) in runs.into_iter().enumerate() {
                    let series = chart.draw_series(LineSeries::new(run, color.stroke_width(2)))?;
                    if k == 0 {
                        series.label(*name).legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                        });
                    }
                }
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .label_font(("sans-serif", 11))
                .draw()?;
        }
        root.present()?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn derivative_is_the_forward_difference() {
        assert_eq!(derivative(&[1.0, 4.0, 2.0, 2.0]), vec![3.0, -2.0, 0.0]);
        assert!(derivative(&[]).is_empty());
        assert!(derivative(&[7.0]).is_empty());
        let d = derivative(&[0.0, f64::NAN, 1.0, 3.0]);
        assert!(d[0].is_nan() && d[1].is_nan());
        assert_eq!(d[2], 2.0);
    }

    /// Grey levels give their own 8-bit value; a pure primary gives its Rec. 709 weight × 255; the sRGB and
    /// linear encodings differ as `to_rgb8` says; a row outside the image is empty.
    #[test]
    fn scanline_is_the_luma_of_the_8bit_levels() {
        let img = Image {
            width: 4,
            height: 2,
            pixels: vec![
                [0.0; 3],
                [1.0; 3],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [0.5; 3],
                [0.18; 3],
                [0.0, 0.0, 1.0],
                [f32::NAN; 3],
            ],
        };
        let top = scanline(&img, 0, false);
        assert_eq!(top.len(), 4);
        assert!((top[0] - 0.0).abs() < 1e-9 && (top[1] - 255.0).abs() < 1e-9);
        assert!((top[2] - 0.2126 * 255.0).abs() < 1e-9);
        assert!((top[3] - 0.7152 * 255.0).abs() < 1e-9);
        let bottom = scanline(&img, 1, false);
        assert!((bottom[0] - 188.0).abs() < 1e-9, "{bottom:?}");
        assert!((bottom[1] - 118.0).abs() < 1e-9);
        assert!((bottom[2] - 0.0722 * 255.0).abs() < 1e-9);
        assert_eq!(bottom[3], 0.0, "NaN encodes as level 0");
        let linear = scanline(&img, 1, true);
        assert!((linear[0] - 128.0).abs() < 1e-9 && (linear[1] - 46.0).abs() < 1e-9);
        assert!(scanline(&img, 2, false).is_empty());
        // Unrounded: within half a level of the rounded values, and not all whole numbers.
        let exact = scanline_unrounded(&img, 1, false);
        for (e, r) in exact.iter().zip(&bottom) {
            assert!((e - r).abs() <= 0.5 + 1e-9, "{e} against {r}");
        }
        assert!(exact.iter().any(|e| e.fract() != 0.0));
        assert!((scanline_unrounded(&img, 1, true)[0] - 127.5).abs() < 1e-9);
        assert_eq!(scanline_unrounded(&img, 1, false)[3], 0.0, "NaN is 0");
        assert!(scanline_unrounded(&img, 2, false).is_empty());
    }

    #[test]
    fn highlight_row_finds_the_brightest_pixel() {
        let mut img = Image::filled(5, 7, [0.1; 3]);
        img.set(3, 4, [0.9, 0.9, 0.9]);
        img.set(1, 2, [f32::NAN; 3]);
        assert_eq!(highlight_row(&img), 4);
        // Green weighs more than red: a dimmer green pixel outshines a red one.
        img.set(0, 5, [0.0, 2.0, 0.0]);
        img.set(0, 6, [3.0, 0.0, 0.0]);
        assert_eq!(highlight_row(&img), 5);
        assert_eq!(highlight_row(&Image::filled(0, 0, [0.0; 3])), 0);
        assert_eq!(highlight_row(&Image::filled(3, 3, [f32::NAN; 3])), 0);
        assert_eq!(
            highlight_row(&Image::filled(3, 3, [0.5; 3])),
            0,
            "tie: topmost"
        );
    }
}
