//! The comparison image: the lecture's point in one picture.
//!
//! Columns are the three shading modes (faceted, Gouraud, Phong), rows are meshes of the same object at
//! increasing segment counts, all seen by one camera under one set of lights. Read across a row: faceted looks
//! faceted; Gouraud hides the facets but misses or smears highlights that fall between vertices and shows Mach
//! bands along coarse edges; Phong interpolates the normal, so the highlight is round and in the right place even
//! on the coarse mesh. Read down a column to see how many segments each mode needs to look smooth.
//!
//! Each panel is labelled under its picture with its mode, segment count, triangle count and render time (the
//! least of a few frames after a warm-up, [`crate::sheet::timed`]; left out with [`CompareOptions::times`]
//! off), in the crate's 8×8 bitmap font: the layout is a [`crate::sheet::Layout`].

use glam::Vec3;

use crate::camera::Camera;
use crate::image::Image;
use crate::mesh::Mesh;
use crate::raster::{RenderOptions, RenderStats, Shading, render};
use crate::shade::Lighting;
use crate::sheet::{self, Layout};

/// Default panel size: each panel is this many pixels square.
pub const DEFAULT_PANEL_SIZE: u32 = 320;
/// Smallest accepted panel size: a label line of 8-pixel glyphs needs room, and a smaller picture shows no
/// shading to compare. [`CompareOptions::validate`] refuses smaller panels; [`compare`] clamps them.
pub const MIN_PANEL_SIZE: u32 = 16;
/// Largest accepted panel size. [`CompareOptions::validate`] refuses larger panels; [`compare`] clamps them.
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
pub const LABEL_COLOR: [f32; 3] = sheet::LABEL_COLOR;

/// Layout of the comparison image.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareOptions {
    /// Side of each square panel in pixels, [`MIN_PANEL_SIZE`] ..= [`MAX_PANEL_SIZE`] (default
    /// [`DEFAULT_PANEL_SIZE`]).
    pub panel: u32,
    /// Gap between panels in pixels, 0 ..= [`MAX_GUTTER`] (default [`DEFAULT_GUTTER`]).
    pub gutter: u32,
    /// Gutter colour, linear RGB (default [`DEFAULT_GUTTER_COLOR`]).
    pub gutter_color: Vec3,
    /// Draw the labels under the pictures (default true).
    pub label: bool,
    /// Label scale (1 = 8-pixel glyphs); `None` picks 1, or 2 from [`LABEL_SCALE_2_FROM`] pixels.
    pub label_scale: Option<u32>,
    /// Show each panel's render time in its label (default true); off, a panel is rendered once.
    pub times: bool,
    /// Samples per pixel, 1, 4, 9 or 16 ([`crate::supersample`]; default 1).
    pub samples: u32,
    /// Overlay each panel's visible triangle edges ([`crate::wireframe`]; default off).
    pub wireframe: bool,
}

/// The wireframe overlay's colour, linear RGB: black reads on every default material.
pub const WIREFRAME_COLOR: [f32; 3] = [0.0, 0.0, 0.0];

impl Default for CompareOptions {
    fn default() -> Self {
        CompareOptions {
            panel: DEFAULT_PANEL_SIZE,
            gutter: DEFAULT_GUTTER,
            gutter_color: DEFAULT_GUTTER_COLOR,
            label: true,
            label_scale: None,
            times: true,
            samples: 1,
            wireframe: false,
        }
    }
}

/// Why [`CompareOptions`] cannot make a comparison (or a sheet of panels) as given.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum CompareError {
    /// The panel size is outside [`MIN_PANEL_SIZE`] ..= [`MAX_PANEL_SIZE`].
    #[error("panel {0} is out of range: expected {MIN_PANEL_SIZE} to {MAX_PANEL_SIZE}")]
    Panel(u32),
    /// The whole image would have more pixels than the largest render
    /// ([`MAX_IMAGE_SIZE`](crate::limits::MAX_IMAGE_SIZE) squared).
    #[error(
        "a {width}x{height} image has more pixels than the largest render ({max}x{max})",
        max = crate::limits::MAX_IMAGE_SIZE
    )]
    TooLarge {
        /// The image's width.
        width: u32,
        /// The image's height.
        height: u32,
    },
}

/// Refuses a sheet of `width × height` pixels with more pixels than the largest render
/// ([`MAX_IMAGE_SIZE`](crate::limits::MAX_IMAGE_SIZE) squared): a larger one would not fit in memory on most
/// machines, and its allocation failing aborts the process.
pub fn check_image_size(width: u32, height: u32) -> Result<(), CompareError> {
    let max = u64::from(crate::limits::MAX_IMAGE_SIZE);
    if u64::from(width) * u64::from(height) > max * max {
        return Err(CompareError::TooLarge { width, height });
    }
    Ok(())
}

impl CompareOptions {
    /// Checks the panel size ([`MIN_PANEL_SIZE`] ..= [`MAX_PANEL_SIZE`]); [`compare`] itself clamps it, so
    /// callers that want a clear error call this first.
    pub fn validate(&self) -> Result<(), CompareError> {
        if !(MIN_PANEL_SIZE..=MAX_PANEL_SIZE).contains(&self.panel) {
            return Err(CompareError::Panel(self.panel));
        }
        Ok(())
    }

    /// The sheet layout of `cols` × `rows` panels with `lines` label lines each, panel size, gutter and label
    /// scale clamped.
    pub fn layout(&self, cols: usize, rows: usize, lines: u32) -> Layout {
        let panel = self.panel.clamp(MIN_PANEL_SIZE, MAX_PANEL_SIZE);
        let scale = self
            .label_scale
            .unwrap_or(if panel >= LABEL_SCALE_2_FROM { 2 } else { 1 })
            .clamp(1, 8);
        Layout {
            cols: u32::try_from(cols).unwrap_or(u32::MAX),
            rows: u32::try_from(rows).unwrap_or(u32::MAX),
            panel,
            gutter: self.gutter.min(MAX_GUTTER),
            lines: if self.label { lines } else { 0 },
            scale,
        }
    }

    /// The render options of a panel of `layout` in `shading` over `background`.
    pub fn panel_options(layout: &Layout, background: Vec3, shading: Shading) -> RenderOptions {
        RenderOptions {
            width: layout.panel,
            height: layout.panel,
            background,
            shading,
            ..RenderOptions::default()
        }
    }

    /// Renders one panel: timed ([`sheet::timed`]) when [`CompareOptions::times`] is on, else once.
    pub fn render_panel(
        &self,
        mesh: &Mesh,
        camera: &Camera,
        lighting: &Lighting,
        ropts: &RenderOptions,
    ) -> ((Image, RenderStats), Option<f64>) {
        // Supersampled at `samples` (a count it refuses renders once, plainly: callers validate it first).
        let draw = || {
            crate::supersample::render_supersampled(mesh, camera, lighting, ropts, self.samples)
                .unwrap_or_else(|_| render(mesh, camera, lighting, ropts))
        };
        let ((mut img, stats), ms) = if self.times {
            let (r, ms) = sheet::timed(draw);
            (r, Some(ms))
        } else {
            (draw(), None)
        };
        if self.wireframe {
            crate::wireframe::overlay_wireframe(&mut img, mesh, camera, WIREFRAME_COLOR);
        }
        ((img, stats), ms)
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
    /// The render time, milliseconds (the least of a few frames after a warm-up); `None` when not timed.
    pub millis: Option<f64>,
}

/// Renders every mesh of `rows` (`(segments, mesh)`, one row each, top to bottom) in the three modes of
/// [`Shading::ALL`] (left to right) and tiles the panels into one linear-RGB image ([`image_size`]).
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
/// across, one row of them per segment count, each with its label strip under it, the gutter between them. A
/// caller can refuse a layout too large to hold before anything is rendered.
pub fn image_size(rows: usize, opts: &CompareOptions) -> (u32, u32) {
    opts.layout(Shading::ALL.len(), rows, 2).size()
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
    opts.layout(Shading::ALL.len(), rows, 2)
        .canvas(opts.gutter_color)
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
    let layout = opts.layout(Shading::ALL.len(), row + 1, 2);
    let mut reports = Vec::with_capacity(Shading::ALL.len());
    for (c, &shading) in Shading::ALL.iter().enumerate() {
        let ropts = CompareOptions::panel_options(&layout, background, shading);
        let ((img, stats), millis) = opts.render_panel(mesh, camera, lighting, &ropts);
        let report = PanelReport {
            row,
            segments,
            shading,
            triangles: mesh.triangle_count(),
            stats,
            millis,
        };
        let (long, short) = label_lines(&report);
        let lines = vec![
            vec![long[0].clone(), short[0].clone()],
            vec![long[1].clone(), short[1].clone()],
        ];
        layout.place(out, c as u32, row as u32, &img, &lines);
        reports.push(report);
    }
    reports
}

/// The mode's name capitalised, as labels show it (`Phong`).
pub fn mode_title(shading: Shading) -> String {
    let name = shading.name();
    name.chars()
        .take(1)
        .flat_map(char::to_uppercase)
        .chain(name.chars().skip(1))
        .collect()
}

/// The two label lines of a panel: a long form, and a short one for panels too narrow for it.
pub fn label_lines(report: &PanelReport) -> ([String; 2], [String; 2]) {
    let mode = mode_title(report.shading);
    let time = |sep: &str| match report.millis {
        Some(ms) => format!("{sep}{ms:.1} ms"),
        None => String::new(),
    };
    let long = [
        format!("{mode}  {} segments", report.segments),
        format!("{} triangles{}", report.triangles, time("  ")),
    ];
    let short = [
        format!("{mode} S={}", report.segments),
        format!("{}t{}", report.triangles, time(" ").replace(" ms", "ms")),
    ];
    (long, short)
}

#[cfg(test)]
mod tests {
    //! Layout only: these tests do not depend on what the renderer draws inside a panel, only that it is
    //! deterministic.
    use super::*;
    use crate::camera::Projection;
    use crate::shade::{Light, LightKind, Material, Viewer};

    #[test]
    fn validate_refuses_the_panels_layout_would_clamp() {
        for (panel, ok) in [
            (MIN_PANEL_SIZE - 1, false),
            (MIN_PANEL_SIZE, true),
            (MAX_PANEL_SIZE, true),
            (MAX_PANEL_SIZE + 1, false),
        ] {
            let opts = CompareOptions {
                panel,
                ..CompareOptions::default()
            };
            assert_eq!(opts.validate().is_ok(), ok, "{panel}");
            assert_eq!(
                opts.layout(3, 1, 2).panel,
                panel.clamp(MIN_PANEL_SIZE, MAX_PANEL_SIZE)
            );
        }
        let max = crate::limits::MAX_IMAGE_SIZE;
        assert!(check_image_size(max, max).is_ok());
        let e = check_image_size(max, max + 1).unwrap_err().to_string();
        assert!(e.contains(&format!("{max}x{}", max + 1)), "{e}");
    }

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
        let strip = opts.layout(3, 2, 2).strip();
        assert_eq!(strip, 24);
        assert_eq!(
            (img.width, img.height),
            (3 * 40 + 2 * 3, 2 * (40 + strip) + 3)
        );
        assert_eq!(image_size(2, &opts), (img.width, img.height));
        // Gutter columns and the gutter row are the gutter colour, over their whole length.
        for y in 0..img.height {
            for x in [40, 42, 83, 85] {
                assert_eq!(img.get(x, y), [0.9, 0.0, 0.9], "gutter at ({x}, {y})");
            }
        }
        for x in 0..img.width {
            assert_eq!(
                img.get(x, 40 + strip + 1),
                [0.9, 0.0, 0.9],
                "gutter row at x {x}"
            );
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
        assert!(reports.iter().all(|r| r.triangles == 8
            && r.millis.is_some_and(|ms| ms.is_finite() && ms >= 0.0)));
        let untimed = CompareOptions {
            times: false,
            ..opts
        };
        let (_, reports) =
            compare_with_report(&[(8, &a)], &camera, &lighting, Vec3::ZERO, &untimed);
        assert!(reports.iter().all(|r| r.millis.is_none()));
    }

    #[test]
    fn panels_are_the_renders_of_each_mode_and_labels_never_cover_them() {
        let (camera, lighting) = setup();
        let mesh = octahedron();
        let bg = Vec3::new(0.1, 0.2, 0.3);
        for label in [false, true] {
            let opts = CompareOptions {
                panel: 32,
                gutter: 2,
                label,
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
                            "{shading:?} at ({x}, {y}), labels {label}"
                        );
                    }
                }
            }
            let text = img.pixels.iter().filter(|p| **p == LABEL_COLOR).count();
            assert_eq!(text > 0, label);
        }
    }

    #[test]
    fn label_text_and_short_form() {
        let report = PanelReport {
            row: 0,
            segments: 16,
            shading: Shading::Gouraud,
            triangles: 480,
            stats: RenderStats::default(),
            millis: Some(2.345),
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
        let untimed = PanelReport {
            millis: None,
            ..report
        };
        assert_eq!(label_lines(&untimed).0[1], "480 triangles");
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
        assert_eq!(image_size(1, &opts), (img.width, img.height));
        assert_eq!(img.width, 3 * MIN_PANEL_SIZE + 2 * MAX_GUTTER);
        // A million rows: the height saturates instead of wrapping.
        let largest = CompareOptions {
            panel: MAX_PANEL_SIZE,
            ..Default::default()
        };
        assert_eq!(image_size(1_000_000, &largest).1, u32::MAX);
        assert!(img.pixels.iter().flatten().all(|c| c.is_finite()));
    }
}
