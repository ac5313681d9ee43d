//! The comparison image: the lecture's point in one picture.
//!
//! Columns are the three shading modes (faceted, Gouraud, Phong), rows are meshes of the same object at
//! increasing segment counts, all seen by one camera under one set of lights. Read across a row: faceted looks
//! faceted; Gouraud hides the facets but misses or smears highlights that fall between vertices and shows Mach
//! bands along coarse edges; Phong interpolates the normal, so the highlight is round and in the right place even
//! on the coarse mesh. Read down a column to see how many segments each mode needs to look smooth.
//!
//! Each panel is labelled with its mode, segment count, triangle count and render time (wall clock around the
//! [`render`] call, so it includes setup), in the 8×8 bitmap font of [`crate::text`] over a dark backing strip.

use std::time::Instant;

use glam::Vec3;

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::Mesh;
use crate::raster::{RenderOptions, RenderStats, Shading, render};
use crate::shade::Lighting;
use crate::text::{GLYPH_SIZE, darken_rect, draw_text, text_width};

/// Default panel size: each panel is this many pixels square.
pub const DEFAULT_PANEL_SIZE: u32 = 320;
/// Largest accepted panel size; larger requests are clamped.
pub const MAX_PANEL_SIZE: u32 = 8192;
/// Default gap between panels, in pixels.
pub const DEFAULT_GUTTER: u32 = 4;
/// Largest accepted gutter; larger requests are clamped.
pub const MAX_GUTTER: u32 = 256;
/// Default gutter colour, linear RGB: a mid grey that separates panels on dark and light backgrounds alike.
pub const DEFAULT_GUTTER_COLOR: Vec3 = Vec3::splat(0.18);
/// Panels at least this large get labels at scale 2 (16-pixel glyphs); smaller ones at scale 1.
pub const LABEL_SCALE_2_FROM: u32 = 512;
/// Label text colour, linear RGB.
pub const LABEL_COLOR: [f32; 3] = [0.95, 0.95, 0.95];
/// How much of the picture's brightness the label's backing strip keeps.
pub const LABEL_BACKING_KEEP: f32 = 0.15;

/// Layout of the comparison image.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOptions {
    /// Side of each square panel in pixels, 1 ..= [`MAX_PANEL_SIZE`] (default [`DEFAULT_PANEL_SIZE`]).
    pub panel: u32,
    /// Gap between panels in pixels, 0 ..= [`MAX_GUTTER`] (default [`DEFAULT_GUTTER`]).
    pub gutter: u32,
    /// Gutter colour, linear RGB (default [`DEFAULT_GUTTER_COLOR`]).
    pub gutter_color: Vec3,
    /// Draw the labels (default true).
    pub label: bool,
    /// Label scale (1 = 8-pixel glyphs); `None` picks 1, or 2 from [`LABEL_SCALE_2_FROM`] pixels.
    pub label_scale: Option<u32>,
}

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            panel: DEFAULT_PANEL_SIZE,
            gutter: DEFAULT_GUTTER,
            gutter_color: DEFAULT_GUTTER_COLOR,
            label: true,
            label_scale: None,
        }
    }
}

/// What one panel showed, for printing a table next to the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PanelReport {
    /// Row (0-based, in the order given).
    pub row: usize,
    /// The row's segment count, as given.
    pub segments: u32,
    /// The column's shading mode.
    pub shading: Shading,
    /// Triangles in the row's mesh.
    pub triangles: usize,
    /// The renderer's own statistics.
    pub stats: RenderStats,
    /// Wall-clock time of the render call, milliseconds.
    pub millis: f64,
}

/// Renders every mesh of `rows` (`(segments, mesh)`, one row each, top to bottom) in the three modes of
/// [`Shading::ALL`] (left to right) and tiles the panels into one linear-RGB image of
/// `3·panel + 2·gutter` × `n·panel + (n−1)·gutter` pixels (height 0 when `rows` is empty).
///
/// All panels share `camera`, `lighting` and `background`; the camera should be set up for a square image
/// (e.g. `scene.camera(bounds, 1.0)`), since every panel is square.
pub fn compare(
    rows: &[(u32, &Mesh)],
    camera: &Camera,
    lighting: &Lighting,
    background: Vec3,
    opts: &CompareOptions,
) -> Image {
    compare_with_report(rows, camera, lighting, background, opts).0
}

/// The width and height of the comparison image [`compare`] makes of `rows` segment rows under `opts` (its
/// panel size and gutter clamped as [`compare`] clamps them; the height saturates at `u32::MAX`): three panels
/// across, one row of them per segment count, the gutter between them. A caller can refuse a layout too large
/// to hold before anything is rendered.
pub fn image_size(rows: usize, opts: &CompareOptions) -> (u32, u32) {
    let panel = opts.panel.clamp(1, MAX_PANEL_SIZE);
    let gutter = opts.gutter.min(MAX_GUTTER);
    let cols = Shading::ALL.len() as u32;
    let n = u32::try_from(rows).unwrap_or(u32::MAX);
    let width = cols * panel + (cols - 1) * gutter;
    let height = n
        .saturating_mul(panel)
        .saturating_add(n.saturating_sub(1).saturating_mul(gutter));
    (width, height)
}

/// [`compare`], also returning one [`PanelReport`] per panel (row-major, modes in [`Shading::ALL`] order).
pub fn compare_with_report(
    rows: &[(u32, &Mesh)],
    camera: &Camera,
    lighting: &Lighting,
    background: Vec3,
    opts: &CompareOptions,
) -> (Image, Vec<PanelReport>) {
    let mut out = canvas(rows.len(), opts);
    let mut reports = Vec::with_capacity(rows.len() * Shading::ALL.len());
    for (r, &(segments, mesh)) in rows.iter().enumerate() {
        reports.extend(draw_row(
            &mut out, r, segments, mesh, camera, lighting, background, opts,
        ));
    }
    (out, reports)
}

/// The empty comparison image for `rows` rows: [`image_size`], filled with the gutter colour. With
/// [`draw_row`] a caller can make one row's mesh at a time, so that only one mesh is held at once.
pub fn canvas(rows: usize, opts: &CompareOptions) -> Image {
    let (width, height) = image_size(rows, opts);
    Image::filled(width, height, opts.gutter_color.to_array())
}

/// Renders `mesh` in every mode into row `row` of `out` (a [`canvas`]), labelled with `segments`, and returns
/// the row's three [`PanelReport`]s.
#[allow(clippy::too_many_arguments)]
pub fn draw_row(
    out: &mut Image,
    row: usize,
    segments: u32,
    mesh: &Mesh,
    camera: &Camera,
    lighting: &Lighting,
    background: Vec3,
    opts: &CompareOptions,
) -> Vec<PanelReport> {
    let panel = opts.panel.clamp(1, MAX_PANEL_SIZE);
    let gutter = opts.gutter.min(MAX_GUTTER);
    let mut reports = Vec::with_capacity(Shading::ALL.len());
    for (c, &shading) in Shading::ALL.iter().enumerate() {
        let ropts = RenderOptions {
            width: panel,
            height: panel,
            background,
            shading,
            ..RenderOptions::default()
        };
        let start = Instant::now();
        let (mut img, stats) = render(mesh, camera, lighting, &ropts);
        let millis = start.elapsed().as_secs_f64() * 1e3;
        let report = PanelReport {
            row,
            segments,
            shading,
            triangles: mesh.triangle_count(),
            stats,
            millis,
        };
        if opts.label {
            let scale = opts
                .label_scale
                .unwrap_or(if panel >= LABEL_SCALE_2_FROM { 2 } else { 1 });
            draw_label(&mut img, &report, scale.clamp(1, 8));
        }
        let x = c as u32 * (panel + gutter);
        let y = (row as u32).saturating_mul(panel + gutter);
        out.blit(&img, x, y);
        reports.push(report);
    }
    reports
}

/// The two label lines of a panel: a long form, and a short one for panels too narrow for it.
pub fn label_lines(report: &PanelReport) -> ([String; 2], [String; 2]) {
    let name = report.shading.name();
    let mode: String = name
        .chars()
        .take(1)
        .flat_map(char::to_uppercase)
        .chain(name.chars().skip(1))
        .collect();
    let long = [
        format!("{mode}  {} segments", report.segments),
        format!("{} triangles  {:.1} ms", report.triangles, report.millis),
    ];
    let short = [
        format!("{mode} S={}", report.segments),
        format!("{}t {:.1}ms", report.triangles, report.millis),
    ];
    (long, short)
}

/// Draws the label in the panel's top-left corner over a full-width dark strip, choosing the short form when the
/// long one would not fit; text that still does not fit is clipped at the panel's edge.
fn draw_label(img: &mut Image, report: &PanelReport, scale: u32) {
    let (long, short) = label_lines(report);
    let pad = 3 * scale;
    let line_h = (GLYPH_SIZE + 2) * scale;
    let fits = long
        .iter()
        .all(|l| text_width(l, scale) + 2 * pad <= img.width);
    let lines = if fits { long } else { short };
    let strip_h = 2 * pad + lines.len() as u32 * line_h - 2 * scale;
    darken_rect(img, 0, 0, img.width, strip_h, LABEL_BACKING_KEEP);
    for (i, line) in lines.iter().enumerate() {
        let y = pad + i as u32 * line_h;
        draw_text(img, pad as i32, y as i32, scale, line, LABEL_COLOR);
    }
}

#[cfg(test)]
mod tests {
    //! Layout only: these tests do not depend on what the renderer draws inside a panel, only that it is
    //! deterministic.
    use super::*;
    use crate::camera::Projection;
    use crate::shade::{Light, LightKind, Material, Viewer};

    /// A unit octahedron with its vertex normals pointing outward.
    fn octahedron() -> Mesh {
        let p: Vec<[f32; 3]> = vec![
            [1.0, 0.0, 0.0],
            [-1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, -1.0, 0.0],
            [0.0, 0.0, 1.0],
            [0.0, 0.0, -1.0],
        ];
        let indices = vec![
            0, 2, 4, 4, 2, 1, 1, 2, 5, 5, 2, 0, 4, 3, 0, 1, 3, 4, 5, 3, 1, 0, 3, 5,
        ];
        Mesh {
            normals: p.clone(),
            positions: p,
            uvs: vec![],
            indices,
            closed: true,
        }
    }

    fn setup() -> (Camera, Lighting) {
        let camera = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 35.0 });
        let lighting = Lighting {
            material: Material::default(),
            ambient: Vec3::splat(0.1),
            lights: vec![Light {
                kind: LightKind::Directional {
                    direction: Vec3::ONE.normalize(),
                },
                color: Vec3::ONE,
            }],
            viewer: Viewer::Distant(camera.toward_eye()),
        };
        (camera, lighting)
    }

    #[test]
    fn grid_size_gutters_and_report_order() {
        let (camera, lighting) = setup();
        let (a, b) = (octahedron(), octahedron());
        let opts = CompareOptions {
            panel: 40,
            gutter: 3,
            gutter_color: Vec3::new(0.9, 0.0, 0.9),
            ..Default::default()
        };
        let (img, reports) =
            compare_with_report(&[(8, &a), (64, &b)], &camera, &lighting, Vec3::ZERO, &opts);
        assert_eq!((img.width, img.height), (3 * 40 + 2 * 3, 2 * 40 + 3));
        assert_eq!(image_size(2, &opts), (img.width, img.height));
        // Gutter columns and the gutter row are the gutter colour, over their whole length.
        for y in 0..img.height {
            for x in [40, 42, 83, 85] {
                assert_eq!(img.get(x, y), [0.9, 0.0, 0.9], "gutter at ({x}, {y})");
            }
        }
        for x in 0..img.width {
            assert_eq!(img.get(x, 41), [0.9, 0.0, 0.9], "gutter row at x {x}");
        }
        let got: Vec<(usize, u32, Shading)> = reports
            .iter()
            .map(|r| (r.row, r.segments, r.shading))
            .collect();
        let want: Vec<(usize, u32, Shading)> = [(0, 8), (1, 64)]
            .iter()
            .flat_map(|&(r, s)| Shading::ALL.map(|m| (r, s, m)))
            .collect();
        assert_eq!(got, want);
        assert!(
            reports
                .iter()
                .all(|r| r.triangles == 8 && r.millis.is_finite() && r.millis >= 0.0)
        );
    }

    #[test]
    fn panels_are_the_renders_of_each_mode() {
        let (camera, lighting) = setup();
        let mesh = octahedron();
        let bg = Vec3::new(0.1, 0.2, 0.3);
        let opts = CompareOptions {
            panel: 32,
            gutter: 2,
            label: false,
            ..Default::default()
        };
        let img = compare(&[(5, &mesh)], &camera, &lighting, bg, &opts);
        for (c, &shading) in Shading::ALL.iter().enumerate() {
            let ropts = RenderOptions {
                width: 32,
                height: 32,
                background: bg,
                shading,
                ..RenderOptions::default()
            };
            let (want, _) = render(&mesh, &camera, &lighting, &ropts);
            for y in 0..32 {
                for x in 0..32 {
                    assert_eq!(
                        img.get(c as u32 * 34 + x, y),
                        want.get(x, y),
                        "{shading:?} at ({x}, {y})"
                    );
                }
            }
        }
    }

    #[test]
    fn labels_touch_only_the_strip_and_draw_text() {
        let (camera, lighting) = setup();
        let mesh = octahedron();
        let bg = Vec3::splat(0.5);
        let plain = CompareOptions {
            panel: 200,
            label: false,
            ..Default::default()
        };
        let labelled = CompareOptions {
            label: true,
            ..plain.clone()
        };
        let a = compare(&[(12, &mesh)], &camera, &lighting, bg, &plain);
        let b = compare(&[(12, &mesh)], &camera, &lighting, bg, &labelled);
        let strip_h = 2 * 3 + 2 * (GLYPH_SIZE + 2) - 2;
        let mut text_pixels = 0;
        for y in 0..a.height {
            for x in 0..a.width {
                let (pa, pb) = (a.get(x, y), b.get(x, y));
                if y >= strip_h {
                    assert_eq!(pa, pb, "label leaked to ({x}, {y})");
                } else if pb == LABEL_COLOR {
                    text_pixels += 1;
                } else if x % (200 + DEFAULT_GUTTER) < 200 {
                    let want = pa.map(|c| c * LABEL_BACKING_KEEP);
                    assert_eq!(pb, want, "strip at ({x}, {y})");
                }
            }
        }
        assert!(text_pixels > 3 * 100, "only {text_pixels} text pixels");
    }

    #[test]
    fn label_text_and_short_form() {
        let report = PanelReport {
            row: 0,
            segments: 16,
            shading: Shading::Gouraud,
            triangles: 480,
            stats: RenderStats::default(),
            millis: 2.345,
        };
        let (long, short) = label_lines(&report);
        assert_eq!(
            long,
            [
                "Gouraud  16 segments".to_owned(),
                "480 triangles  2.3 ms".to_owned()
            ]
        );
        assert_eq!(short, ["Gouraud S=16".to_owned(), "480t 2.3ms".to_owned()]);
        // A panel too narrow for the long form gets the short one (its first line is 12 glyphs = 96 px).
        let mut narrow = Image::filled(110, 40, [0.0; 3]);
        draw_label(&mut narrow, &report, 1);
        let mut want = Image::filled(110, 40, [0.0; 3]);
        draw_text(&mut want, 3, 3, 1, &short[0], LABEL_COLOR);
        draw_text(&mut want, 3, 13, 1, &short[1], LABEL_COLOR);
        assert_eq!(narrow, want);
    }

    #[test]
    fn empty_rows_and_extreme_sizes_do_not_panic() {
        let (camera, lighting) = setup();
        let img = compare(
            &[],
            &camera,
            &lighting,
            Vec3::ZERO,
            &CompareOptions::default(),
        );
        assert_eq!(
            (img.width, img.height),
            (3 * DEFAULT_PANEL_SIZE + 2 * DEFAULT_GUTTER, 0)
        );
        assert_eq!(
            image_size(0, &CompareOptions::default()),
            (img.width, img.height)
        );
        let mesh = octahedron();
        let opts = CompareOptions {
            panel: 0,
            gutter: 10_000,
            label_scale: Some(50),
            ..Default::default()
        };
        let img = compare(&[(3, &mesh)], &camera, &lighting, Vec3::ZERO, &opts);
        assert_eq!((img.width, img.height), (3 + 2 * MAX_GUTTER, 1));
        assert_eq!(image_size(1, &opts), (img.width, img.height));
        // A million rows: the height saturates instead of wrapping.
        let largest = CompareOptions {
            panel: MAX_PANEL_SIZE,
            ..Default::default()
        };
        assert_eq!(image_size(1_000_000, &largest).1, u32::MAX);
        assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    }
}
