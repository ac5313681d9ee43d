//! The study's chart, `error_vs_time.svg`: one log-log panel per shape and scene, one curve per shading mode,
//! RMSE against total time (mesh + render), each point one segment count. Drawn with `plotters`' SVG backend.

use plotters::prelude::*;

use super::{CaseResult, Study};
use crate::plot::PlotError;
use crate::raster::Shading;

/// Panel size in the SVG, pixels.
const PANEL: (u32, u32) = (420, 320);
/// The smallest RMSE drawn: a case with no error at all is drawn on this floor (a log axis has no zero).
pub const RMSE_FLOOR: f64 = 0.01;

/// The largest time (ms) or RMSE drawn: a case beyond it (an infinite one, say, in a [`Study`] built by hand) is
/// left out, so the axes' ranges stay finite.
const MAX_DRAWN: f64 = 1e300;

/// A case's point on the chart, `(total ms, RMSE)`, on the floors (a NaN on its floor), or `None` beyond
/// [`MAX_DRAWN`].
fn point(r: &CaseResult) -> Option<(f64, f64)> {
    let (x, y) = (r.total_ms().max(1e-3), r.image.rmse.max(RMSE_FLOOR));
    (x <= MAX_DRAWN && y <= MAX_DRAWN).then_some((x, y))
}

fn mode_color(mode: Shading) -> RGBColor {
    match mode {
        Shading::Faceted => RGBColor(0x1f, 0x77, 0xb4),
        Shading::Gouraud => RGBColor(0xd6, 0x27, 0x28),
        Shading::Phong => RGBColor(0x2c, 0xa0, 0x2c),
    }
}

/// The SVG text of the chart, for the study's [`super::StudyOptions::charted_estimator`]. The only error is the
/// plotting backend's ([`PlotError`]). Cases with an infinite time or error (which [`super::run`] never gives)
/// are left out.
pub fn error_vs_time_svg(study: &Study) -> Result<String, PlotError> {
    let o = &study.options;
    let est = o.charted_estimator();
    let combos: Vec<(String, super::StudyScene)> = o
        .shapes
        .iter()
        .flat_map(|s| {
            o.scenes
                .iter()
                .map(move |&k| (s.trim_start_matches('@').to_string(), k))
        })
        .collect();
    let cols = o.scenes.len().max(1);
    let rows = combos.len().div_ceil(cols).max(1);
    let mut svg = String::new();
    {
        let size = (PANEL.0 * cols as u32, PANEL.1 * rows as u32);
        let root = SVGBackend::with_string(&mut svg, size).into_drawing_area();
        root.fill(&WHITE)?;
        let panels = root.split_evenly((rows, cols));
        for ((shape, scene), area) in combos.iter().zip(panels.iter()) {
            let cases: Vec<&CaseResult> = study
                .rows
                .iter()
                .filter(|r| &r.shape == shape && r.scene == *scene && r.estimator == est)
                .filter(|r| point(r).is_some())
                .collect();
            if cases.is_empty() {
                continue;
            }
            let (mut x0, mut x1) = (f64::INFINITY, 0.0f64);
            let (mut y0, mut y1) = (f64::INFINITY, 0.0f64);
            for (x, y) in cases.iter().filter_map(|r| point(r)) {
                (x0, x1) = (x0.min(x), x1.max(x));
                (y0, y1) = (y0.min(y), y1.max(y));
            }
            let mut chart = ChartBuilder::on(area)
                .caption(
                    format!("{shape}, {} scene ({} estimator)", scene.name(), est.name()),
                    ("sans-serif", 15),
                )
                .margin(8)
                .x_label_area_size(32)
                .y_label_area_size(44)
                .build_cartesian_2d(
                    (x0 / 1.3..x1 * 1.3).log_scale(),
                    (y0 / 1.5..y1 * 1.5).log_scale(),
                )?;
            chart
                .configure_mesh()
                .x_labels(6)
                .y_labels(6)
                .x_desc("mesh + render time, ms")
                .y_desc("RMSE, 8-bit steps")
                .label_style(("sans-serif", 11))
                .draw()?;
            for &mode in &o.modes {
                let mut line: Vec<&CaseResult> =
                    cases.iter().copied().filter(|r| r.mode == mode).collect();
                line.sort_by_key(|r| r.segments);
                let pts: Vec<(f64, f64)> = line.iter().filter_map(|r| point(r)).collect();
                let color = mode_color(mode);
                chart
                    .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))?
                    .label(mode.name())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
                    });
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
                // The segment count beside every other point, so the curve can be read as "S segments cost t ms".
                chart.draw_series(line.iter().zip(&pts).step_by(2).map(|(r, &p)| {
                    Text::new(
                        format!("{}", r.segments),
                        p,
                        ("sans-serif", 10).into_font().color(&color),
                    )
                }))?;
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
