//! The accuracy study: what accuracy costs in time. Every built-in shape is revolved at a list of segment counts
//! with each tangent estimator, rendered in each shading mode under a few scenes, and compared with the exact
//! [`reference`](crate::reference) image of the same shape under the same camera and lights; each case's error
//! ([`crate::metrics`]) stands beside the time its mesh and its render took.
//!
//! Rules of the study:
//! - **One camera per shape**, framed on the exact surface's bounding sphere, so every mesh of a shape is seen
//!   exactly as its reference is (a mesh framed on its own bounds would move with the segment count).
//! - **Points follow segments** unless fixed: with `points = None` a round profile is sampled at the angular
//!   step of the segments (`S/2 + 1` points over a sphere's or ellipsoid's half circle, `S` around a torus's
//!   tube, `S/2 + 1` along the polyline shapes), so "segments" is the mesh's resolution in both directions.
//! - **Times are medians** of [`StudyOptions::repeats`] in-process runs, on rayon's thread pool as the CLI runs
//!   them: `mesh_ms` is [`revolve`] alone, `render_ms` is [`render`] alone (a new image each
//!   run, as `revolve render` draws it). Errors are measured once, outside the timed runs.
//! - Everything measured is deterministic except the times.

mod chart;
mod report;

use std::time::Instant;

use glam::Vec3;

use crate::camera::Camera;
use crate::exact::ExactSurface;
use crate::framing::default_lights;
use crate::image::Image;
use crate::metrics::{self, DEFAULT_SILHOUETTE_MARGIN, ImageError, NormalError};
use crate::names::UnknownName;
use crate::profile::{Shape, ShapeError};
use crate::raster::{RenderOptions, Shading, render};
use crate::reference::render_reference;
use crate::revolve::{RevolveError, RevolveOptions, revolve};
use crate::scene::Scene;
use crate::shade::{Light, LightKind, Lighting, Viewer};
use crate::tangent::Estimator;

pub use chart::{RMSE_FLOOR, error_vs_time_svg};
pub use report::{
    CSV_COLUMNS, HEATMAP_FULL_SCALE, heatmap_image, summary_markdown, write_csv, write_study,
};

/// The lighting of a study scene, placed relative to the shape's camera and bounding sphere.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum StudyScene {
    /// One key light (the default rig's key) on a tight highlight: `n_s` = [`SPECULAR_SHININESS`], distant
    /// viewer. The case where Gouraud's missed highlights show most.
    Specular,
    /// The CLI's default key, fill and rim rig and material, distant viewer.
    Rig,
    /// One point light at [`POINT_LIGHT_DISTANCE`] radii along the key's direction, attenuated, with a local
    /// viewer: `L` and `V` vary per pixel, so positions are interpolated too.
    Point,
}

/// The specular exponent of [`StudyScene::Specular`].
pub const SPECULAR_SHININESS: f32 = 200.0;
/// How far from the shape's centre [`StudyScene::Point`]'s light stands, in bounding-sphere radii.
pub const POINT_LIGHT_DISTANCE: f32 = 2.5;

impl StudyScene {
    /// Every scene, in the study's order.
    pub const ALL: [StudyScene; 3] = [StudyScene::Specular, StudyScene::Rig, StudyScene::Point];

    /// The scene's name on the command line and in the CSV.
    pub fn name(self) -> &'static str {
        match self {
            StudyScene::Specular => "specular",
            StudyScene::Rig => "rig",
            StudyScene::Point => "point",
        }
    }

    /// Parses a scene name (trimmed, case-insensitive); any other is an [`UnknownName`] naming it.
    pub fn parse(s: &str) -> Result<StudyScene, UnknownName> {
        crate::names::find(
            &StudyScene::ALL,
            StudyScene::name,
            s,
            "scene",
            "specular, rig or point",
        )
    }

    /// The scene's lighting for `camera`, with the shape's bounding sphere (`center`, `radius`).
    pub fn lighting(self, camera: &Camera, center: Vec3, radius: f32) -> Lighting {
        let mut lighting = Scene::default().lighting(camera);
        let key = default_lights(camera)[0];
        match self {
            StudyScene::Rig => {}
            StudyScene::Specular => {
                lighting.material.shininess = SPECULAR_SHININESS;
                lighting.lights = vec![key];
            }
            StudyScene::Point => {
                let LightKind::Directional { direction } = key.kind else {
                    unreachable!("the default rig is directional")
                };
                // A ≈ 1 at the near side of the shape, about a third at the far side.
                let r2 = (radius * radius).max(f32::MIN_POSITIVE);
                lighting.lights = vec![Light {
                    kind: LightKind::Point {
                        position: center + direction * (POINT_LIGHT_DISTANCE * radius),
                        attenuation: [0.2, 0.0, 0.2 / r2],
                    },
                    color: Vec3::splat(1.2),
                }];
                lighting.viewer = Viewer::Local(camera.eye);
            }
        }
        lighting
    }
}

/// The built-in shapes the study knows, by name, with their default parameters.
pub const SHAPE_NAMES: [&str; 5] = ["sphere", "ellipsoid", "torus", "cylinder", "cone"];

/// [`SHAPE_NAMES`] as [`shape_named`]'s error lists them.
const SHAPE_LIST: &str = "sphere, ellipsoid, torus, cylinder, cone";

/// Why [`StudyOptions::validate`] refused the options: the first value out of range, named by the
/// `revolve accuracy` flag that sets it.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyOptionsError {
    /// A list to sweep is empty.
    #[error("--{0} needs at least one value")]
    Empty(
        /// The list, by its flag's name (`shapes`, `scenes`, `modes`, `segments`, `estimators`).
        &'static str,
    ),
    /// A shape name that is not one of [`SHAPE_NAMES`] (from [`shape_named`]).
    #[error(transparent)]
    Shape(#[from] ShapeError),
    /// A segment count outside 3 ..= [`StudyOptions::MAX_SEGMENTS`].
    #[error("--segments {0} is out of range: expected 3 to {max}", max = StudyOptions::MAX_SEGMENTS)]
    Segments(u32),
    /// An image side outside 16 ..= [`StudyOptions::MAX_SIZE`].
    #[error("--size {0} is out of range: expected 16 to {max} pixels", max = StudyOptions::MAX_SIZE)]
    Size(u32),
    /// A repeat count outside 1 ..= [`StudyOptions::MAX_REPEATS`].
    #[error("--repeats {0} is out of range: expected 1 to {max}", max = StudyOptions::MAX_REPEATS)]
    Repeats(usize),
    /// A fixed profile point count outside 3 ..= 65536.
    #[error("--points {0} is out of range: expected 3 to 65536")]
    Points(usize),
}

/// Why [`run`] made no study.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StudyError {
    /// The options are out of range ([`StudyOptions::validate`]).
    #[error(transparent)]
    Options(#[from] StudyOptionsError),
    /// A shape's mesh could not be made (which the built-in shapes never give within the options' limits).
    #[error("{shape}: {error}")]
    Revolve {
        /// The shape's name, as the options give it.
        shape: String,
        /// Why (in the message itself, so it is not a `source` that a report would print twice).
        error: RevolveError,
    },
}

/// What to sweep. Every list is swept in full (a cross product); [`StudyOptions::default`] is the full study
/// and [`StudyOptions::quick`] a reduced one that runs in well under a minute on two cores.
#[derive(Debug, Clone, PartialEq)]
pub struct StudyOptions {
    /// Shapes, by name ([`SHAPE_NAMES`]). Default: sphere, torus, ellipsoid.
    pub shapes: Vec<String>,
    /// Scenes. Default: all three.
    pub scenes: Vec<StudyScene>,
    /// Shading modes. Default: faceted, Gouraud, Phong.
    pub modes: Vec<Shading>,
    /// Segment counts. Default [`StudyOptions::DEFAULT_SEGMENTS`].
    pub segments: Vec<u32>,
    /// Tangent estimators. Default: all four.
    pub estimators: Vec<Estimator>,
    /// Side of the square images in pixels. Default [`StudyOptions::DEFAULT_SIZE`].
    pub size: u32,
    /// Timed runs per measurement (the median is kept). Default [`StudyOptions::DEFAULT_REPEATS`].
    pub repeats: usize,
    /// Profile points, or `None` to follow the segments (module docs). Default `None`.
    pub points: Option<usize>,
    /// The coarse segment count whose error heat maps are written (with [`StudyOptions::charted_estimator`]). Default
    /// [`StudyOptions::DEFAULT_HEATMAP_SEGMENTS`]; when it is not among `segments`, the nearest one is used.
    pub heatmap_segments: u32,
}

impl StudyOptions {
    /// Default segment counts: powers of two from 4 to 1024.
    pub const DEFAULT_SEGMENTS: [u32; 9] = [4, 8, 16, 32, 64, 128, 256, 512, 1024];
    /// Default image side: large enough for a highlight to span many pixels, small enough to sweep fast.
    pub const DEFAULT_SIZE: u32 = 384;
    /// Default timed runs per measurement.
    pub const DEFAULT_REPEATS: usize = 5;
    /// Default heat-map segment count: coarse enough that Gouraud's lost highlight and faceted's facets show.
    pub const DEFAULT_HEATMAP_SEGMENTS: u32 = 16;
    /// The largest image side accepted.
    pub const MAX_SIZE: u32 = 4096;
    /// The largest segment count accepted (a 65536-segment sphere is already 2·10⁹ triangles' worth of work).
    pub const MAX_SEGMENTS: u32 = 65536;
    /// The largest repeat count accepted.
    pub const MAX_REPEATS: usize = 101;

    /// The reduced sweep of `revolve accuracy --quick`: the three default shapes and scenes, every mode, 4 to 64
    /// segments, the central (the lecture's) and analytic estimators, 160-pixel images, three runs each.
    pub fn quick() -> StudyOptions {
        StudyOptions {
            segments: vec![4, 8, 16, 32, 64],
            estimators: vec![Estimator::Central, Estimator::Analytic],
            size: 160,
            repeats: 3,
            ..StudyOptions::default()
        }
    }

    /// Checks every list and number, naming the first value out of range.
    pub fn validate(&self) -> Result<(), StudyOptionsError> {
        let empty = |name: &'static str, len: usize| {
            if len == 0 {
                Err(StudyOptionsError::Empty(name))
            } else {
                Ok(())
            }
        };
        empty("shapes", self.shapes.len())?;
        empty("scenes", self.scenes.len())?;
        empty("modes", self.modes.len())?;
        empty("segments", self.segments.len())?;
        empty("estimators", self.estimators.len())?;
        for s in &self.shapes {
            shape_named(s)?;
        }
        if let Some(&s) = self
            .segments
            .iter()
            .find(|&&s| !(3..=Self::MAX_SEGMENTS).contains(&s))
        {
            return Err(StudyOptionsError::Segments(s));
        }
        if !(16..=Self::MAX_SIZE).contains(&self.size) {
            return Err(StudyOptionsError::Size(self.size));
        }
        if !(1..=Self::MAX_REPEATS).contains(&self.repeats) {
            return Err(StudyOptionsError::Repeats(self.repeats));
        }
        if let Some(p) = self.points
            && !(3..=1 << 16).contains(&p)
        {
            return Err(StudyOptionsError::Points(p));
        }
        Ok(())
    }

    /// How many renders the study makes (its progress total).
    pub fn case_count(&self) -> usize {
        self.shapes.len()
            * self.scenes.len()
            * self.modes.len()
            * self.segments.len()
            * self.estimators.len()
    }

    /// The estimator the summary, the chart and the heat maps show: central (the lecture's, and the CLI's
    /// default) when it is swept, else the first one swept.
    pub fn charted_estimator(&self) -> Estimator {
        if self.estimators.contains(&Estimator::Central) {
            Estimator::Central
        } else {
            self.estimators.first().copied().unwrap_or_default()
        }
    }

    /// The segment count of the heat maps: `heatmap_segments`, or the swept count nearest to it.
    pub fn heatmap_count(&self) -> u32 {
        self.segments
            .iter()
            .copied()
            .min_by_key(|&s| (s.abs_diff(self.heatmap_segments), s))
            .unwrap_or(self.heatmap_segments)
    }

    /// The profile points for `shape` at `segments` (module docs).
    pub fn points_for(&self, shape: &Shape, segments: u32) -> usize {
        self.points.unwrap_or(match shape {
            Shape::Torus { .. } => (segments as usize).max(4),
            _ => (segments as usize / 2 + 1).max(3),
        })
    }
}

impl Default for StudyOptions {
    fn default() -> Self {
        StudyOptions {
            shapes: ["sphere", "torus", "ellipsoid"].map(String::from).to_vec(),
            scenes: StudyScene::ALL.to_vec(),
            modes: Shading::ALL.to_vec(),
            segments: Self::DEFAULT_SEGMENTS.to_vec(),
            estimators: Estimator::ALL.to_vec(),
            size: Self::DEFAULT_SIZE,
            repeats: Self::DEFAULT_REPEATS,
            points: None,
            heatmap_segments: Self::DEFAULT_HEATMAP_SEGMENTS,
        }
    }
}

/// The built-in shape called `name` (with or without a leading `@`), at its default parameters. A name that is
/// not one of [`SHAPE_NAMES`] is a [`ShapeError::Unknown`] naming it (trimmed, without the `@`).
pub fn shape_named(name: &str) -> Result<Shape, ShapeError> {
    let name = name.trim().trim_start_matches('@');
    if !SHAPE_NAMES.contains(&name) {
        return Err(ShapeError::Unknown(UnknownName {
            what: "shape",
            name: name.to_string(),
            expected: SHAPE_LIST,
        }));
    }
    Shape::parse(name)
}

/// One case of the study: a mesh of one shape, rendered in one mode under one scene, against the reference.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseResult {
    /// Shape name.
    pub shape: String,
    /// Scene.
    pub scene: StudyScene,
    /// Shading mode.
    pub mode: Shading,
    /// Tangent estimator.
    pub estimator: Estimator,
    /// Segments around the axis.
    pub segments: u32,
    /// Profile points sampled.
    pub points: usize,
    /// Triangles of the mesh.
    pub triangles: usize,
    /// Median time to generate the mesh, ms.
    pub mesh_ms: f64,
    /// Median time to render it, ms.
    pub render_ms: f64,
    /// The image error against the reference.
    pub image: ImageError,
    /// The mesh's vertex-normal error against the exact surface.
    pub normal: NormalError,
    /// The mesh's largest distance from the exact surface ([`metrics::surface_distance`]).
    pub chord_error: f64,
}

impl CaseResult {
    /// Mesh and render time together, ms: what a user waits for.
    pub fn total_ms(&self) -> f64 {
        self.mesh_ms + self.render_ms
    }
}

/// An error heat map's source: one mode's per-pixel error at the heat-map segment count.
#[derive(Debug, Clone, PartialEq)]
pub struct Heatmap {
    /// Shape name.
    pub shape: String,
    /// Scene.
    pub scene: StudyScene,
    /// Shading mode.
    pub mode: Shading,
    /// Segments of the mesh.
    pub segments: u32,
    /// Estimator of the mesh.
    pub estimator: Estimator,
    /// Image side in pixels.
    pub size: u32,
    /// The largest channel difference per pixel, in 8-bit steps ([`metrics::error_steps`]).
    pub steps: Vec<u8>,
    /// Which pixels exactly one of the two images covers.
    pub silhouette: Vec<bool>,
    /// Which pixels both cover.
    pub covered: Vec<bool>,
}

/// What a study measured.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// What was swept.
    pub options: StudyOptions,
    /// One row per case, in sweep order (shape, estimator, segments, scene, mode).
    pub rows: Vec<CaseResult>,
    /// One heat map per shape, scene and mode.
    pub heatmaps: Vec<Heatmap>,
    /// Threads rayon ran on.
    pub threads: usize,
}

/// The median of `repeats` timings of `f`, in ms, and the last result.
fn timed<T>(repeats: usize, mut f: impl FnMut() -> T) -> (f64, T) {
    let mut times = Vec::with_capacity(repeats);
    let mut last = None;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        let out = std::hint::black_box(f());
        times.push(start.elapsed().as_secs_f64() * 1e3);
        last = Some(out);
    }
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 {
        times[n / 2]
    } else {
        0.5 * (times[n / 2 - 1] + times[n / 2])
    };
    (median, last.expect("at least one run"))
}

/// Runs the study, calling `progress(done, total)` after every render. Fails only on options out of range or
/// a mesh that cannot be made (which the built-in shapes never give within the limits).
pub fn run(
    options: &StudyOptions,
    progress: &mut dyn FnMut(usize, usize),
) -> Result<Study, StudyError> {
    options.validate()?;
    let total = options.case_count();
    let mut done = 0;
    let mut rows = Vec::with_capacity(total);
    let mut heatmaps = Vec::new();
    let heat_segments = options.heatmap_count();
    let size = options.size;
    for name in &options.shapes {
        let shape = shape_named(name).map_err(StudyOptionsError::from)?;
        let surface = ExactSurface::new(shape);
        let (center, radius) = surface.bounding_sphere();
        let (center, radius) = (center.as_vec3(), radius as f32);
        let camera = Scene::default().camera_for_sphere(center, radius, 1.0);
        let background = RenderOptions::DEFAULT_BACKGROUND;
        let ropts = |shading| RenderOptions {
            width: size,
            height: size,
            background,
            shading,
            ..RenderOptions::default()
        };
        let scenes: Vec<(StudyScene, Lighting)> = options
            .scenes
            .iter()
            .map(|&s| (s, s.lighting(&camera, center, radius)))
            .collect();
        let references: Vec<_> = scenes
            .iter()
            .map(|(_, l)| render_reference(&surface, &camera, l, &ropts(Shading::Phong)))
            .collect();
        for &estimator in &options.estimators {
            for &segments in &options.segments {
                let points = options.points_for(&shape, segments);
                let profile = shape.profile(points);
                let ropt = RevolveOptions::default()
                    .with_segments(segments)
                    .with_estimator(estimator);
                let (mesh_ms, built) = timed(options.repeats, || revolve(&profile, &ropt));
                let (mesh, _) = built.map_err(|error| StudyError::Revolve {
                    shape: name.clone(),
                    error,
                })?;
                let normal = metrics::normal_error(&mesh, &surface);
                let chord_error = metrics::surface_distance(&mesh, &surface);
                let covered = metrics::mesh_coverage(&mesh, &camera, size, size);
                // The interior depends only on the geometry and the camera, the same for every scene.
                let interior = metrics::interior_mask(
                    &references[0],
                    &covered,
                    &camera,
                    DEFAULT_SILHOUETTE_MARGIN,
                );
                for ((scene, lighting), reference) in scenes.iter().zip(&references) {
                    for &mode in &options.modes {
                        let opts = ropts(mode);
                        let (render_ms, (image, _)) =
                            timed(options.repeats, || render(&mesh, &camera, lighting, &opts));
                        let error = metrics::image_error(reference, &image, &covered, &interior);
                        if segments == heat_segments && estimator == options.charted_estimator() {
                            heatmaps.push(heatmap(
                                name, *scene, mode, segments, estimator, size, reference, &image,
                                &covered,
                            ));
                        }
                        rows.push(CaseResult {
                            shape: name.trim_start_matches('@').to_string(),
                            scene: *scene,
                            mode,
                            estimator,
                            segments,
                            points,
                            triangles: mesh.triangle_count(),
                            mesh_ms,
                            render_ms,
                            image: error,
                            normal,
                            chord_error,
                        });
                        done += 1;
                        progress(done, total);
                    }
                }
            }
        }
    }
    Ok(Study {
        options: options.clone(),
        rows,
        heatmaps,
        threads: rayon::current_num_threads(),
    })
}

#[allow(clippy::too_many_arguments)]
fn heatmap(
    shape: &str,
    scene: StudyScene,
    mode: Shading,
    segments: u32,
    estimator: Estimator,
    size: u32,
    reference: &crate::reference::ReferenceImage,
    image: &Image,
    covered: &[bool],
) -> Heatmap {
    Heatmap {
        shape: shape.trim_start_matches('@').to_string(),
        scene,
        mode,
        segments,
        estimator,
        size,
        steps: metrics::error_steps(reference, image),
        silhouette: reference
            .covered
            .iter()
            .zip(covered)
            .map(|(a, b)| a != b)
            .collect(),
        covered: reference
            .covered
            .iter()
            .zip(covered)
            .map(|(a, b)| *a && *b)
            .collect(),
    }
}
