//! Scene files: image size, camera, viewer, material and lights, read from TOML and turned into the
//! renderer's inputs.
//!
//! Every key is optional; a missing key takes the `DEFAULT_*` constant named in its docs, so an empty file is a
//! valid scene ([`Scene::default`]). `examples/scenes/default.toml` lists every key with its default.
//!
//! ```toml
//! viewer = "distant"            # or "local": V = normalize(eye − p) per point
//! ambient = [0.1, 0.1, 0.1]     # I_a, linear RGB
//!
//! [image]
//! width = 800                   # 1 ..= 16384
//! height = 800
//! background = [0.03, 0.03, 0.03]   # linear RGB
//! linear = false                # write linear instead of sRGB-encoded PNG values
//! samples = 1                   # samples per pixel: 1, 4, 9 or 16
//!
//! [camera]
//! # eye = [3.0, 2.0, 5.0]       # missing: aimed by the four keys below, at the bounding sphere
//! # azimuth = 24.2              # degrees around +y: 0 looks from +z, 90 from +x; -360 ..= 360
//! # elevation = 26.6            # degrees above the horizon, -89.9 ..= 89.9
//! # distance = 3.66             # eye to target in bounding-sphere radii, > 0; missing: fits the sphere in view
//! # view = "iso"                # or "front", "side", "top": preset angles (azimuth/elevation override them)
//! # target = [0.0, 1.0, 0.0]    # missing: the bounding sphere's centre
//! up = [0.0, 1.0, 0.0]
//! projection = "perspective"    # or "orthographic"
//! fov = 35.0                    # perspective only: vertical field of view, degrees, in (0, 180)
//! # height = 2.0                # orthographic only: visible height; missing: fits the bounding sphere
//! # near = 0.1                  # missing: hugs the bounding sphere
//! # far = 100.0
//!
//! [material]                    # k_e, k_a, k_d, k_s (linear RGB) and n_s >= 0
//! emission = [0.0, 0.0, 0.0]
//! ambient = [0.62, 0.42, 0.30]
//! diffuse = [0.62, 0.42, 0.30]
//! specular = [0.5, 0.5, 0.5]
//! shininess = 60.0
//!
//! [[light]]                     # no [[light]] at all: the default key/fill/rim rig; `light = []`: none
//! type = "directional"          # may be left out: inferred from `direction` / `position`
//! direction = [-0.3, 0.8, 0.5]  # toward the light, world space, normalised on load
//! color = [1.0, 1.0, 1.0]
//!
//! [[light]]
//! type = "point"
//! position = [2.0, 3.0, 2.0]
//! color = [1.0, 1.0, 1.0]
//! attenuation = [1.0, 0.0, 0.0] # A = min(1, 1/(a0 + a1·d + a2·d²)); each >= 0, not all zero
//! ```
//!
//! `eye` places the eye; `azimuth`, `elevation`, `distance` and `view` aim it instead, relative to the bounding
//! sphere, so the same file frames a 0.3 m vase and a 30 m tower alike ([`CameraSettings`]); giving both is an
//! error. [`Scene::aim`] and [`Scene::set_samples`] apply the same keys from the command line.
//!
//! Errors ([`SceneError`]) name the file, the line and column (converted from the TOML span's byte offset) and the
//! dotted key (`light[1].direction`), for syntax errors, unknown keys, wrong types and out-of-range values alike.
//!
//! This module is the file's schema: its keys, defaults, limits and validation. [`crate::framing`] turns a scene
//! into a [`Camera`], a [`Lighting`] and [`RenderOptions`] for a mesh ([`Scene::resolve`],
//! [`Scene::resolve_mesh`]).

use std::fmt;
use std::ops::Range;
use std::path::{Path, PathBuf};
use std::str::FromStr;

use glam::{DVec3, Vec3};
use serde::Deserialize;
use toml::Spanned;

use crate::camera::Camera;
use crate::location::Location;
use crate::raster::RenderOptions;
use crate::shade::{Light, LightKind, Material};
#[cfg(doc)]
use crate::shade::{Lighting, Viewer};

/// Default image width in pixels (the renderer's default too).
pub const DEFAULT_WIDTH: u32 = RenderOptions::DEFAULT_WIDTH;
/// Default image height in pixels.
pub const DEFAULT_HEIGHT: u32 = RenderOptions::DEFAULT_HEIGHT;
/// Largest image width or height (the crate's one image-size limit, [`crate::limits::MAX_IMAGE_SIZE`]).
pub use crate::limits::MAX_IMAGE_SIZE;
/// Default background, linear RGB: a dark blue-grey that keeps silhouettes and dark sides readable.
pub const DEFAULT_BACKGROUND: Vec3 = RenderOptions::DEFAULT_BACKGROUND;
/// Default output encoding: sRGB (false), not linear.
pub const DEFAULT_LINEAR: bool = false;
/// The sample counts per pixel `image.samples` accepts: a 1×1, 2×2, 3×3 or 4×4 grid.
pub const SAMPLE_COUNTS: [u32; 4] = crate::supersample::SAMPLES;
/// Default samples per pixel: one, at the pixel's centre.
pub const DEFAULT_SAMPLES: u32 = 1;

/// Default camera up direction.
pub const DEFAULT_UP: Vec3 = Vec3::Y;
/// Default vertical field of view in degrees ([`Camera::DEFAULT_FOV_Y_DEG`]).
pub const DEFAULT_FOV_DEG: f32 = Camera::DEFAULT_FOV_Y_DEG;
/// Default projection.
pub const DEFAULT_PROJECTION: ProjectionKind = ProjectionKind::Perspective;
/// Direction from the target toward a framed (default) eye, not normalised: slightly raised, front-right, the
/// viewpoint of [`Camera::framing`].
pub const DEFAULT_VIEW_DIRECTION: Vec3 = Vec3::new(0.45, 0.55, 1.0);
/// The azimuth of [`DEFAULT_VIEW_DIRECTION`] in degrees (`atan(0.45 / 1.0)`), what a scene that gives
/// `elevation` or `distance` but not `azimuth` (nor `view`) looks from.
pub const DEFAULT_AZIMUTH_DEG: f32 = 24.227_745;
/// The elevation of [`DEFAULT_VIEW_DIRECTION`] in degrees (`atan(0.55 / √(0.45² + 1))`), what a scene that
/// gives `azimuth` or `distance` but not `elevation` (nor `view`) looks from.
pub const DEFAULT_ELEVATION_DEG: f32 = 26.636_366;
/// The largest `camera.azimuth` magnitude, degrees: one turn either way.
pub const MAX_AZIMUTH_DEG: f32 = 360.0;
/// The largest `camera.elevation` magnitude, degrees: at ±90 the view would be parallel to the default up.
pub const MAX_ELEVATION_DEG: f32 = 89.9;
/// The largest `camera.distance`, in bounding-sphere radii (the object is then a few pixels across; farther
/// only loses depth precision).
pub const MAX_AIM_DISTANCE: f32 = 1e6;
/// The elevation of the `iso` view, degrees: `atan(1/√2)`, looking along a cube's diagonal.
pub const ISO_ELEVATION_DEG: f32 = 35.264_39;

/// Default viewer model.
pub const DEFAULT_VIEWER: ViewerKind = ViewerKind::Distant;
/// Default ambient intensity `I_a`, linear RGB: enough to keep the unlit side from going black.
pub const DEFAULT_AMBIENT_LIGHT: Vec3 = Vec3::splat(0.1);
/// Default emission `k_e`.
pub const DEFAULT_EMISSION: Vec3 = Vec3::ZERO;
/// The largest colour component a scene may give (material, light, ambient, background): HDR light intensities
/// stay far below it, and the largest sum of products the lighting forms (a light times a material colour,
/// summed over [`MAX_LIGHTS`] lights) stays finite in `f32`.
pub const MAX_COLOR: f32 = 1e6;

/// The most lights a scene may have: each light adds its work to every shaded pixel, so ten thousand lights
/// would turn a 20 ms render into minutes.
pub const MAX_LIGHTS: usize = 256;

/// The smallest `camera.near`: below it the f32 projection's terms underflow.
pub const MIN_NEAR: f32 = 1e-15;
/// The largest camera distance (`near`, and the mesh sizes [`crate::raster::check_scale`] accepts): beyond it
/// squared distances overflow f32.
pub const MAX_DISTANCE: f32 = 1e15;
/// The largest `far / near`: f32 depth in [0, 1] resolves about 1e-7 near 1, so past 1e9 every point beyond a
/// few near distances gets the same depth.
pub const MAX_FAR_NEAR_RATIO: f32 = 1e9;

/// Default light intensity `I_j` of a `[[light]]` without `color`.
pub const DEFAULT_LIGHT_COLOR: Vec3 = Vec3::ONE;
/// Default point-light attenuation `[a0, a1, a2]`: none.
pub const DEFAULT_ATTENUATION: [f32; 3] = [1.0, 0.0, 0.0];

/// How the camera projects, as written in a scene file (`projection = "perspective" | "orthographic"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ProjectionKind {
    /// Perspective with the scene's `fov`.
    Perspective,
    /// Orthographic with the scene's `height`.
    Orthographic,
}

/// Where the viewer is for the highlight's `V` (`viewer = "distant" | "local"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum ViewerKind {
    /// `V` is one direction, from the target toward the eye ([`Viewer::Distant`]).
    Distant,
    /// `V = normalize(eye − p)` per point ([`Viewer::Local`]).
    Local,
}

/// A named viewpoint, `camera.view = "front" | "side" | "top" | "iso"`: a preset azimuth and elevation
/// ([`View::angles`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum View {
    /// From the front, level: azimuth 0, elevation 0 (the eye on +z, looking toward −z).
    Front,
    /// From the right side, level: azimuth 90, elevation 0 (the eye on +x, looking toward −x).
    Side,
    /// From above: azimuth 0, elevation [`MAX_ELEVATION_DEG`] (89.9). With the default up (+y) the image's up is
    /// −z, so the front of the object (+z) is at the bottom, as in a plan drawing.
    Top,
    /// Isometric: azimuth 45, elevation [`ISO_ELEVATION_DEG`] (35.26), along the diagonal of a cube.
    Iso,
}

impl View {
    /// Every view, in the order their names are listed.
    pub const ALL: [View; 4] = [View::Front, View::Side, View::Top, View::Iso];

    /// The name in a scene file and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            View::Front => "front",
            View::Side => "side",
            View::Top => "top",
            View::Iso => "iso",
        }
    }

    /// `(azimuth, elevation)` in degrees.
    pub fn angles(self) -> (f32, f32) {
        match self {
            View::Front => (0.0, 0.0),
            View::Side => (90.0, 0.0),
            View::Top => (0.0, MAX_ELEVATION_DEG),
            View::Iso => (45.0, ISO_ELEVATION_DEG),
        }
    }
}

impl fmt::Display for View {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for View {
    type Err = crate::names::UnknownName;

    /// A view by name, case-insensitive (`front`, `side`, `top`, `iso`); the error lists the names.
    fn from_str(s: &str) -> Result<View, Self::Err> {
        crate::names::find(&View::ALL, View::name, s, "view", "front, side, top or iso")
    }
}

/// The unit direction from the target toward an eye at `azimuth_deg` around +y and `elevation_deg` above the
/// horizon: `(sin az · cos el, sin el, cos az · cos el)`. Azimuth 0 is on +z (looking toward −z), positive
/// azimuths turn toward +x (90: on +x, looking toward −x); positive elevations look down on the object.
pub fn view_direction(azimuth_deg: f32, elevation_deg: f32) -> Vec3 {
    let (az, el) = (
        f64::from(azimuth_deg).to_radians(),
        f64::from(elevation_deg).to_radians(),
    );
    DVec3::new(az.sin() * el.cos(), el.sin(), az.cos() * el.cos()).as_vec3()
}

/// Checks a `camera.azimuth` (or `--azimuth`) value.
fn check_azimuth(x: f32) -> Result<f32, String> {
    if (-MAX_AZIMUTH_DEG..=MAX_AZIMUTH_DEG).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "must be from -360 to 360 degrees (0 looks from +z, 90 from +x), got {}",
            crate::echo::number_f32(x)
        ))
    }
}

/// Checks a `camera.elevation` (or `--elevation`) value.
fn check_elevation(x: f32) -> Result<f32, String> {
    if (-MAX_ELEVATION_DEG..=MAX_ELEVATION_DEG).contains(&x) {
        Ok(x)
    } else {
        Err(format!(
            "must be from -89.9 to 89.9 degrees above the horizon (at ±90 the view is parallel to up), got {}",
            crate::echo::number_f32(x)
        ))
    }
}

/// Checks a `camera.distance` (or `--distance`) value.
fn check_distance(x: f32) -> Result<f32, String> {
    if x > 0.0 && x <= MAX_AIM_DISTANCE {
        Ok(x)
    } else {
        Err(format!(
            "must be > 0 and at most 1e6 bounding-sphere radii, got {}",
            crate::echo::number_f32(x)
        ))
    }
}

/// Checks an `image.width` or `image.height` (or `--width`, `--height`) value: 1 ..= [`MAX_IMAGE_SIZE`].
fn check_size(n: u32) -> Result<u32, String> {
    if (1..=MAX_IMAGE_SIZE).contains(&n) {
        Ok(n)
    } else {
        Err(format!("must be in 1..={MAX_IMAGE_SIZE} pixels, got {n}"))
    }
}

/// Checks an `image.samples` (or `--samples`) value.
fn check_samples(n: u32) -> Result<u32, String> {
    if SAMPLE_COUNTS.contains(&n) {
        Ok(n)
    } else {
        Err(format!(
            "must be 1, 4, 9 or 16 samples per pixel (a 1×1, 2×2, 3×3 or 4×4 grid), got {n}"
        ))
    }
}

/// A setting given outside a scene file (a command-line flag, [`Scene::aim`], [`Scene::set_samples`]) that is
/// out of range; shown as `KEY: MESSAGE` (`azimuth: must be from -360 to 360 degrees …, got 400`).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{key}: {message}")]
pub struct OverrideError {
    /// The setting, as the scene key without its table (`azimuth`, `elevation`, `distance`, `view`, `samples`).
    pub key: &'static str,
    /// What is wrong and what is allowed.
    pub message: String,
}

/// The `[image]` table.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ImageSettings {
    /// Width in pixels, 1 ..= [`MAX_IMAGE_SIZE`] (default [`DEFAULT_WIDTH`]).
    pub width: u32,
    /// Height in pixels, 1 ..= [`MAX_IMAGE_SIZE`] (default [`DEFAULT_HEIGHT`]).
    pub height: u32,
    /// Background colour, linear RGB (default [`DEFAULT_BACKGROUND`]).
    pub background: Vec3,
    /// Write linear values instead of sRGB-encoded ones to the PNG (default [`DEFAULT_LINEAR`]).
    pub linear: bool,
    /// Samples per pixel, one of [`SAMPLE_COUNTS`] (default [`DEFAULT_SAMPLES`]).
    pub samples: u32,
}

impl Default for ImageSettings {
    fn default() -> Self {
        ImageSettings {
            width: DEFAULT_WIDTH,
            height: DEFAULT_HEIGHT,
            background: DEFAULT_BACKGROUND,
            linear: DEFAULT_LINEAR,
            samples: DEFAULT_SAMPLES,
        }
    }
}

/// The `[camera]` table; `None` fields are derived from the mesh's bounds by [`Scene::camera`].
///
/// The eye is either placed (`eye`) or aimed (`azimuth`, `elevation`, `distance`, `view`), never both: with
/// no `eye` it sits at `target + view_direction(azimuth, elevation) · distance · radius`, `radius` being the
/// bounding sphere's. `view` supplies both angles; `azimuth` or `elevation` given with it replace that one
/// angle of the preset; a missing angle is the default view's ([`DEFAULT_AZIMUTH_DEG`],
/// [`DEFAULT_ELEVATION_DEG`]), a missing distance the one that fits the sphere in the view. With none of the
/// four keys the eye lies along [`DEFAULT_VIEW_DIRECTION`] exactly as before they existed.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CameraSettings {
    /// Eye position; `None` aims the camera at the target by the angles below (or frames the bounding sphere
    /// from [`DEFAULT_VIEW_DIRECTION`]).
    pub eye: Option<Vec3>,
    /// Degrees around +y, −360 ..= 360: 0 looks from +z toward the target, positive turns the eye toward +x
    /// (90 looks from +x). `None`: the preset's, or [`DEFAULT_AZIMUTH_DEG`].
    pub azimuth: Option<f32>,
    /// Degrees above the horizon, −89.9 ..= 89.9 (positive looks down on the object). `None`: the preset's, or
    /// [`DEFAULT_ELEVATION_DEG`].
    pub elevation: Option<f32>,
    /// Eye distance from the target in bounding-sphere radii, in (0, 1e6]. `None`: the distance that fits the
    /// sphere in the view ([`Scene::camera_for_sphere`]).
    pub distance: Option<f32>,
    /// A preset azimuth and elevation.
    pub view: Option<View>,
    /// Point looked at; `None` is the bounding sphere's centre.
    pub target: Option<Vec3>,
    /// Up direction, non-zero (default [`DEFAULT_UP`]).
    pub up: Vec3,
    /// Projection (default [`DEFAULT_PROJECTION`]).
    pub projection: ProjectionKind,
    /// Vertical field of view in degrees, in (0, 180), perspective only (default [`DEFAULT_FOV_DEG`]).
    pub fov: f32,
    /// Visible height in world units (> 0), orthographic only; `None` fits the bounding sphere.
    pub height: Option<f32>,
    /// Near-plane distance (> 0); `None` hugs the bounding sphere.
    pub near: Option<f32>,
    /// Far-plane distance (> near); `None` hugs the bounding sphere.
    pub far: Option<f32>,
}

impl Default for CameraSettings {
    fn default() -> Self {
        CameraSettings {
            eye: None,
            azimuth: None,
            elevation: None,
            distance: None,
            view: None,
            target: None,
            up: DEFAULT_UP,
            projection: DEFAULT_PROJECTION,
            fov: DEFAULT_FOV_DEG,
            height: None,
            near: None,
            far: None,
        }
    }
}

impl CameraSettings {
    /// Whether the eye is aimed by angles: any of `azimuth`, `elevation`, `distance` or `view` is set.
    pub fn is_aimed(&self) -> bool {
        self.azimuth.is_some()
            || self.elevation.is_some()
            || self.distance.is_some()
            || self.view.is_some()
    }

    /// The azimuth and elevation in degrees the eye is aimed from: the given angle, else the preset's, else the
    /// default view's.
    pub fn angles(&self) -> (f32, f32) {
        let (az, el) = self
            .view
            .map_or((DEFAULT_AZIMUTH_DEG, DEFAULT_ELEVATION_DEG), View::angles);
        (self.azimuth.unwrap_or(az), self.elevation.unwrap_or(el))
    }

    /// The unit direction from the target toward a derived (not given) eye: [`view_direction`] of
    /// [`CameraSettings::angles`] when an angle or view is set, else [`DEFAULT_VIEW_DIRECTION`] normalised (also
    /// when only `distance` is set, so that it moves the default eye along its own line).
    pub fn eye_direction(&self) -> Vec3 {
        if self.azimuth.is_some() || self.elevation.is_some() || self.view.is_some() {
            let (az, el) = self.angles();
            view_direction(az, el)
        } else {
            DEFAULT_VIEW_DIRECTION.normalize()
        }
    }
}

/// A validated scene: every number finite and in range, light directions normalised.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// Output image settings.
    pub image: ImageSettings,
    /// Camera settings.
    pub camera: CameraSettings,
    /// Distant or local viewer (default [`DEFAULT_VIEWER`]).
    pub viewer: ViewerKind,
    /// Ambient intensity `I_a`, linear RGB (default [`DEFAULT_AMBIENT_LIGHT`]).
    pub ambient: Vec3,
    /// Surface material (default [`Material::default`]).
    pub material: Material,
    /// The lights in world space; `None` (no `[[light]]` in the file) means the camera-relative
    /// [`DEFAULT_LIGHT_RIG`](crate::framing::DEFAULT_LIGHT_RIG), `Some(vec![])` (`light = []`) means no lights at all.
    pub lights: Option<Vec<Light>>,
}

impl Default for Scene {
    fn default() -> Self {
        Scene {
            image: ImageSettings::default(),
            camera: CameraSettings::default(),
            viewer: DEFAULT_VIEWER,
            ambient: DEFAULT_AMBIENT_LIGHT,
            material: Material::default(),
            lights: None,
        }
    }
}

/// Why a scene could not be read.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("{}: cannot read scene file: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error (in the message itself, so it is not a `source` that a report would print twice).
        error: std::io::Error,
    },
    /// Not valid TOML, or not this schema: a syntax error, an unknown key or a value of the wrong type.
    #[error("{at}: {}{message}", key.as_deref().map(|k| format!("{k}: ")).unwrap_or_default())]
    Syntax {
        /// Where toml reported the problem.
        at: Location,
        /// The dotted key at that place, when there is one (`camera.fov`, `light[1].color`).
        key: Option<String>,
        /// What is wrong (from the toml crate).
        message: String,
    },
    /// A value of the right type that is out of range or contradicts another key.
    #[error("{at}: {key}: {message}")]
    Invalid {
        /// Where the offending value is.
        at: Location,
        /// Its dotted key.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
}

impl SceneError {
    /// Where in the scene text the problem is (`None` for read errors).
    pub fn location(&self) -> Option<&Location> {
        match self {
            SceneError::Read { .. } => None,
            SceneError::Syntax { at, .. } | SceneError::Invalid { at, .. } => Some(at),
        }
    }

    /// The dotted key the problem is about, when known.
    pub fn key(&self) -> Option<&str> {
        match self {
            SceneError::Read { .. } => None,
            SceneError::Syntax { key, .. } => key.as_deref(),
            SceneError::Invalid { key, .. } => Some(key),
        }
    }

    /// The same error, attributed to `path`.
    pub fn with_file(mut self, path: &Path) -> SceneError {
        if let SceneError::Syntax { at, .. } | SceneError::Invalid { at, .. } = &mut self {
            at.source = Some(path.display().to_string());
        }
        self
    }
}

// ---------------------------------------------------------------------------------------------------------------
// The file as written: every field optional and spanned, so validation can point at it.

/// A three-number array as written: any length is read, so that a wrong one is named with its place (serde's
/// fixed-size arrays take the first three and ignore the rest).
type Arr3 = Spanned<Vec<f64>>;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawScene {
    viewer: Option<Spanned<ViewerKind>>,
    ambient: Option<Arr3>,
    image: Option<RawImage>,
    camera: Option<RawCamera>,
    material: Option<RawMaterial>,
    light: Option<Vec<Spanned<RawLight>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawImage {
    width: Option<Spanned<u32>>,
    height: Option<Spanned<u32>>,
    background: Option<Arr3>,
    linear: Option<bool>,
    samples: Option<Spanned<u32>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCamera {
    eye: Option<Arr3>,
    azimuth: Option<Spanned<f64>>,
    elevation: Option<Spanned<f64>>,
    distance: Option<Spanned<f64>>,
    view: Option<Spanned<View>>,
    target: Option<Arr3>,
    up: Option<Arr3>,
    fov: Option<Spanned<f64>>,
    projection: Option<Spanned<ProjectionKind>>,
    height: Option<Spanned<f64>>,
    near: Option<Spanned<f64>>,
    far: Option<Spanned<f64>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMaterial {
    emission: Option<Arr3>,
    ambient: Option<Arr3>,
    diffuse: Option<Arr3>,
    specular: Option<Arr3>,
    shininess: Option<Spanned<f64>>,
}

#[derive(Deserialize, Clone, Copy, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
enum RawLightType {
    Directional,
    Point,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLight {
    #[serde(rename = "type")]
    kind: Option<Spanned<RawLightType>>,
    direction: Option<Arr3>,
    position: Option<Arr3>,
    color: Option<Arr3>,
    attenuation: Option<Arr3>,
}

/// Validation helpers bound to the text, so every error can carry a line and column.
struct Checker<'a> {
    text: &'a str,
}

impl Checker<'_> {
    fn invalid(&self, span: Range<usize>, key: &str, message: impl Into<String>) -> SceneError {
        SceneError::Invalid {
            at: Location::of_offset(self.text, span.start),
            key: key.to_owned(),
            message: message.into(),
        }
    }

    /// An f64 from the file as a finite f32.
    fn scalar(&self, v: &Spanned<f64>, key: &str) -> Result<f32, SceneError> {
        let x = *v.get_ref() as f32;
        if x.is_finite() {
            Ok(x)
        } else {
            Err(self.invalid(
                v.span(),
                key,
                format!("must be a finite number (an f32), got {}", v.get_ref()),
            ))
        }
    }

    /// A finite f32 that `check` accepts; its message is the error's.
    fn checked(
        &self,
        v: &Spanned<f64>,
        key: &str,
        check: fn(f32) -> Result<f32, String>,
    ) -> Result<f32, SceneError> {
        let x = self.scalar(v, key)?;
        check(x).map_err(|message| self.invalid(v.span(), key, message))
    }

    fn positive(&self, v: &Spanned<f64>, key: &str) -> Result<f32, SceneError> {
        let x = self.scalar(v, key)?;
        if x > 0.0 {
            Ok(x)
        } else {
            Err(self.invalid(v.span(), key, format!("must be > 0, got {x}")))
        }
    }

    /// Exactly three numbers.
    fn three(&self, v: &Arr3, key: &str) -> Result<[f64; 3], SceneError> {
        <[f64; 3]>::try_from(v.get_ref().as_slice()).map_err(|_| {
            self.invalid(
                v.span(),
                key,
                format!("must be exactly three numbers, got {}", v.get_ref().len()),
            )
        })
    }

    fn vec3(&self, v: &Arr3, key: &str) -> Result<Vec3, SceneError> {
        let a = self.three(v, key)?.map(|x| x as f32);
        if a.iter().all(|x| x.is_finite()) {
            Ok(Vec3::from(a))
        } else {
            Err(self.invalid(
                v.span(),
                key,
                format!(
                    "must be three finite numbers (f32), got [{}]",
                    v.get_ref()
                        .iter()
                        .map(|&x| crate::echo::number(x))
                        .collect::<Vec<_>>()
                        .join(", ")
                ),
            ))
        }
    }

    fn color(&self, v: &Arr3, key: &str) -> Result<Vec3, SceneError> {
        let c = self.vec3(v, key)?;
        if c.min_element() < 0.0 {
            Err(self.invalid(
                v.span(),
                key,
                format!("colour components must be >= 0, got {:?}", c.to_array()),
            ))
        } else if c.max_element() > MAX_COLOR {
            Err(self.invalid(
                v.span(),
                key,
                format!(
                    "colour components must be at most {MAX_COLOR:e} (larger products of colours overflow f32), got {:?}",
                    c.to_array()
                ),
            ))
        } else {
            Ok(c)
        }
    }

    /// A non-zero direction, normalised in f64 so that tiny but non-zero vectors survive.
    fn direction(&self, v: &Arr3, key: &str) -> Result<Vec3, SceneError> {
        self.vec3(v, key)?;
        let d = DVec3::from(self.three(v, key)?);
        let len = d.length();
        if len > 0.0 && len.is_finite() {
            Ok((d / len).as_vec3().normalize_or(Vec3::Y))
        } else {
            Err(self.invalid(
                v.span(),
                key,
                "must be a non-zero direction (it is normalised), got [0, 0, 0]",
            ))
        }
    }

    fn size(&self, v: &Spanned<u32>, key: &str) -> Result<u32, SceneError> {
        check_size(*v.get_ref()).map_err(|message| self.invalid(v.span(), key, message))
    }
}

/// The dotted key path (`camera.fov`, `light[1].color`) of the innermost key or value containing byte `offset`.
fn key_at(text: &str, offset: usize) -> Option<String> {
    use toml::de::{DeTable, DeValue};

    fn contains(span: Range<usize>, offset: usize) -> bool {
        span.contains(&offset) || (span.is_empty() && span.start == offset)
    }

    fn in_table(table: &DeTable<'_>, prefix: &str, offset: usize) -> Option<String> {
        for (k, v) in table.iter() {
            let path = if prefix.is_empty() {
                k.get_ref().to_string()
            } else {
                format!("{prefix}.{}", k.get_ref())
            };
            match v.get_ref() {
                DeValue::Table(t) => {
                    if let Some(p) = in_table(t, &path, offset) {
                        return Some(p);
                    }
                }
                DeValue::Array(a) => {
                    for (i, e) in a.iter().enumerate() {
                        if let DeValue::Table(t) = e.get_ref() {
                            let elem = format!("{path}[{i}]");
                            if let Some(p) = in_table(t, &elem, offset) {
                                return Some(p);
                            }
                            if contains(e.span(), offset) {
                                return Some(elem);
                            }
                        }
                    }
                }
                _ => {}
            }
            if contains(k.span(), offset) || contains(v.span(), offset) {
                return Some(path);
            }
        }
        None
    }

    let doc = DeTable::parse(text).ok()?;
    in_table(doc.get_ref(), "", offset)
}

impl Scene {
    /// Parses and validates a scene from TOML text. Errors carry the line, column and key, but no file name
    /// (see [`Scene::load`]).
    pub fn parse(text: &str) -> Result<Scene, SceneError> {
        let raw: RawScene = toml::from_str(text).map_err(|e| {
            let offset = e.span().map_or(0, |s| s.start);
            SceneError::Syntax {
                at: Location::of_offset(text, offset),
                key: key_at(text, offset),
                message: e.message().to_owned(),
            }
        })?;
        Self::validate(raw, &Checker { text })
    }

    /// Reads and parses the scene file at `path`; every error names the file.
    pub fn load(path: &Path) -> Result<Scene, SceneError> {
        let text =
            crate::limits::read_text(path, crate::limits::MAX_SCENE_BYTES).map_err(|error| {
                SceneError::Read {
                    path: path.to_path_buf(),
                    error,
                }
            })?;
        Scene::parse(&text).map_err(|e| e.with_file(path))
    }

    fn validate(raw: RawScene, ck: &Checker<'_>) -> Result<Scene, SceneError> {
        let mut scene = Scene::default();
        if let Some(v) = raw.viewer {
            scene.viewer = v.into_inner();
        }
        if let Some(v) = &raw.ambient {
            scene.ambient = ck.color(v, "ambient")?;
        }

        if let Some(img) = raw.image {
            let s = &mut scene.image;
            if let Some(v) = &img.width {
                s.width = ck.size(v, "image.width")?;
            }
            if let Some(v) = &img.height {
                s.height = ck.size(v, "image.height")?;
            }
            if let Some(v) = &img.background {
                s.background = ck.color(v, "image.background")?;
            }
            if let Some(v) = img.linear {
                s.linear = v;
            }
            if let Some(v) = &img.samples {
                s.samples = check_samples(*v.get_ref())
                    .map_err(|m| ck.invalid(v.span(), "image.samples", m))?;
            }
        }

        if let Some(cam) = raw.camera {
            scene.camera = Self::validate_camera(&cam, ck)?;
        }

        if let Some(mat) = raw.material {
            let m = &mut scene.material;
            if let Some(v) = &mat.emission {
                m.emission = ck.color(v, "material.emission")?;
            }
            if let Some(v) = &mat.ambient {
                m.ambient = ck.color(v, "material.ambient")?;
            }
            if let Some(v) = &mat.diffuse {
                m.diffuse = ck.color(v, "material.diffuse")?;
            }
            if let Some(v) = &mat.specular {
                m.specular = ck.color(v, "material.specular")?;
            }
            if let Some(v) = &mat.shininess {
                let n = ck.scalar(v, "material.shininess")?;
                if n < 0.0 {
                    return Err(ck.invalid(
                        v.span(),
                        "material.shininess",
                        format!("must be >= 0, got {n}"),
                    ));
                }
                m.shininess = n;
            }
        }

        if let Some(lights) = raw.light {
            if lights.len() > MAX_LIGHTS {
                return Err(ck.invalid(
                    lights[MAX_LIGHTS].span(),
                    "light",
                    format!(
                        "{} lights, more than the {MAX_LIGHTS} a scene may have (each adds its work to every pixel)",
                        lights.len()
                    ),
                ));
            }
            let mut out = Vec::with_capacity(lights.len());
            for (i, l) in lights.iter().enumerate() {
                out.push(Self::validate_light(l, &format!("light[{i}]"), ck)?);
            }
            scene.lights = Some(out);
        }
        Ok(scene)
    }

    fn validate_camera(cam: &RawCamera, ck: &Checker<'_>) -> Result<CameraSettings, SceneError> {
        let mut c = CameraSettings::default();
        if let Some(v) = &cam.projection {
            c.projection = *v.get_ref();
        }
        let ortho = c.projection == ProjectionKind::Orthographic;
        if let Some(v) = &cam.eye {
            c.eye = Some(ck.vec3(v, "camera.eye")?);
        }
        if let Some(v) = &cam.target {
            c.target = Some(ck.vec3(v, "camera.target")?);
        }
        if let Some(v) = &cam.up {
            c.up = ck.direction(v, "camera.up")?;
        }
        if let Some(v) = &cam.azimuth {
            c.azimuth = Some(ck.checked(v, "camera.azimuth", check_azimuth)?);
        }
        if let Some(v) = &cam.elevation {
            c.elevation = Some(ck.checked(v, "camera.elevation", check_elevation)?);
        }
        if let Some(v) = &cam.distance {
            c.distance = Some(ck.checked(v, "camera.distance", check_distance)?);
        }
        if let Some(v) = &cam.view {
            c.view = Some(*v.get_ref());
        }
        if let Some(eye) = &cam.eye {
            // The first aiming key in the file is the one reported.
            let aims = [
                ("azimuth", cam.azimuth.as_ref().map(|v| v.span())),
                ("elevation", cam.elevation.as_ref().map(|v| v.span())),
                ("distance", cam.distance.as_ref().map(|v| v.span())),
                ("view", cam.view.as_ref().map(|v| v.span())),
            ];
            if let Some((name, span)) = aims
                .into_iter()
                .filter_map(|(n, s)| s.map(|s| (n, s)))
                .min_by_key(|(_, s)| s.start)
            {
                let eye_line = Location::of_offset(ck.text, eye.span().start).line;
                return Err(ck.invalid(
                    span,
                    &format!("camera.{name}"),
                    format!(
                        "cannot be combined with camera.eye (line {eye_line}): place the eye, or aim it with \
                         azimuth, elevation, distance and view, not both"
                    ),
                ));
            }
        }
        if let Some(up) = &cam.up
            && (c.azimuth.is_some() || c.elevation.is_some() || c.view.is_some())
            && c.eye_direction().cross(c.up).length() <= 1e-3
        {
            let (az, el) = c.angles();
            return Err(ck.invalid(
                up.span(),
                "camera.up",
                format!(
                    "is parallel to the view direction of azimuth {} and elevation {}",
                    crate::echo::number_f32(az),
                    crate::echo::number_f32(el)
                ),
            ));
        }
        if let Some(v) = &cam.fov {
            if ortho {
                return Err(ck.invalid(
                    v.span(),
                    "camera.fov",
                    "has no effect with projection = \"orthographic\" (use `height`)",
                ));
            }
            let fov = ck.scalar(v, "camera.fov")?;
            if !(fov > 0.0 && fov < 180.0) {
                return Err(ck.invalid(
                    v.span(),
                    "camera.fov",
                    format!("must be in (0, 180) degrees, got {fov}"),
                ));
            }
            c.fov = fov;
        }
        if let Some(v) = &cam.height {
            if !ortho {
                return Err(ck.invalid(
                    v.span(),
                    "camera.height",
                    "is only used with projection = \"orthographic\" (use `fov` for perspective)",
                ));
            }
            c.height = Some(ck.positive(v, "camera.height")?);
        }
        if let Some(v) = &cam.near {
            let near = ck.positive(v, "camera.near")?;
            if !(MIN_NEAR..=MAX_DISTANCE).contains(&near) {
                return Err(ck.invalid(
                    v.span(),
                    "camera.near",
                    format!(
                        "must be from {MIN_NEAR:e} to {MAX_DISTANCE:e} (the f32 projection's range), got {}",
                        crate::echo::number_f32(near)
                    ),
                ));
            }
            c.near = Some(near);
        }
        if let Some(v) = &cam.far {
            let far = ck.positive(v, "camera.far")?;
            if let Some(near) = c.near
                && far <= near
            {
                return Err(ck.invalid(
                    v.span(),
                    "camera.far",
                    format!("must be > near ({near}), got {far}"),
                ));
            }
            if let Some(near) = c.near
                && far > near * MAX_FAR_NEAR_RATIO
            {
                return Err(ck.invalid(
                    v.span(),
                    "camera.far",
                    format!(
                        "must be at most {MAX_FAR_NEAR_RATIO:e} × near ({near}): f32 depth cannot tell anything apart past that, got {far}"
                    ),
                ));
            }
            c.far = Some(far);
        }
        if let (Some(eye), Some(target)) = (c.eye, c.target) {
            let span = cam.target.as_ref().map_or(0..0, |t| t.span());
            let view = target - eye;
            if view.length()
                <= 1e-6
                    * eye
                        .abs()
                        .max(target.abs())
                        .max_element()
                        .max(f32::MIN_POSITIVE)
            {
                return Err(ck.invalid(span, "camera.target", "must differ from camera.eye"));
            }
            if view.normalize().cross(c.up).length() < 1e-6 {
                return Err(match &cam.up {
                    Some(up) => ck.invalid(up.span(), "camera.up", "is parallel to the view direction (target − eye)"),
                    None => ck.invalid(
                        span,
                        "camera.target",
                        "makes the view direction (target − eye) parallel to the default up [0, 1, 0]: set `up`",
                    ),
                });
            }
        }
        Ok(c)
    }

    fn validate_light(
        l: &Spanned<RawLight>,
        key: &str,
        ck: &Checker<'_>,
    ) -> Result<Light, SceneError> {
        let raw = l.get_ref();
        let kind = match (&raw.kind, &raw.direction, &raw.position) {
            (Some(k), _, _) => *k.get_ref(),
            (None, Some(_), None) => RawLightType::Directional,
            (None, None, Some(_)) => RawLightType::Point,
            (None, Some(_), Some(_)) => {
                return Err(ck.invalid(
                    l.span(),
                    key,
                    "has both `direction` and `position`: set `type`",
                ));
            }
            (None, None, None) => {
                return Err(ck.invalid(
                    l.span(),
                    key,
                    "needs `direction` (a directional light) or `position` (a point light)",
                ));
            }
        };
        let color = match &raw.color {
            Some(v) => ck.color(v, &format!("{key}.color"))?,
            None => DEFAULT_LIGHT_COLOR,
        };
        let kind = match kind {
            RawLightType::Directional => {
                for (name, v) in [
                    ("position", &raw.position),
                    ("attenuation", &raw.attenuation),
                ] {
                    if let Some(v) = v {
                        return Err(ck.invalid(
                            v.span(),
                            &format!("{key}.{name}"),
                            "is only for point lights",
                        ));
                    }
                }
                let Some(v) = &raw.direction else {
                    return Err(ck.invalid(
                        l.span(),
                        key,
                        "a directional light needs `direction` (toward the light)",
                    ));
                };
                LightKind::Directional {
                    direction: ck.direction(v, &format!("{key}.direction"))?,
                }
            }
            RawLightType::Point => {
                if let Some(v) = &raw.direction {
                    return Err(ck.invalid(
                        v.span(),
                        &format!("{key}.direction"),
                        "is only for directional lights",
                    ));
                }
                let Some(v) = &raw.position else {
                    return Err(ck.invalid(l.span(), key, "a point light needs `position`"));
                };
                let position = ck.vec3(v, &format!("{key}.position"))?;
                let attenuation = match &raw.attenuation {
                    Some(v) => {
                        let akey = format!("{key}.attenuation");
                        let a = ck.vec3(v, &akey)?.to_array();
                        if a.iter().any(|&x| x < 0.0) {
                            return Err(ck.invalid(
                                v.span(),
                                &akey,
                                format!("coefficients must be >= 0, got {a:?}"),
                            ));
                        }
                        if a.iter().all(|&x| x == 0.0) {
                            return Err(ck.invalid(
                                v.span(),
                                &akey,
                                "coefficients must not all be zero",
                            ));
                        }
                        a
                    }
                    None => DEFAULT_ATTENUATION,
                };
                LightKind::Point {
                    position,
                    attenuation,
                }
            }
        };
        Ok(Light { kind, color })
    }

    /// Overrides the camera's aim from outside the file (the command line's `--azimuth`, `--elevation`,
    /// `--distance` and `--view`), with the file's ranges. Each given value replaces the scene's; a given `view`
    /// also drops the scene's own `azimuth` and `elevation` (so `--view top` is the top view whatever the file
    /// said), and `azimuth` / `elevation` given with it replace that angle of the preset, as in a file. Any
    /// given value drops the scene's `eye`: the flags win over the file. With nothing given nothing changes. On
    /// error the scene is left as it was.
    pub fn aim(
        &mut self,
        azimuth: Option<f32>,
        elevation: Option<f32>,
        distance: Option<f32>,
        view: Option<View>,
    ) -> Result<(), OverrideError> {
        fn check(
            key: &'static str,
            v: Option<f32>,
            f: fn(f32) -> Result<f32, String>,
        ) -> Result<Option<f32>, OverrideError> {
            v.map(|x| {
                if x.is_finite() {
                    f(x)
                } else {
                    Err(format!(
                        "must be a finite number, got {}",
                        crate::echo::number_f32(x)
                    ))
                }
                .map_err(|message| OverrideError { key, message })
            })
            .transpose()
        }
        let azimuth = check("azimuth", azimuth, check_azimuth)?;
        let elevation = check("elevation", elevation, check_elevation)?;
        let distance = check("distance", distance, check_distance)?;
        if azimuth.is_none() && elevation.is_none() && distance.is_none() && view.is_none() {
            return Ok(());
        }
        let mut c = self.camera;
        c.eye = None;
        if view.is_some() {
            c.view = view;
            c.azimuth = None;
            c.elevation = None;
        }
        c.azimuth = azimuth.or(c.azimuth);
        c.elevation = elevation.or(c.elevation);
        c.distance = distance.or(c.distance);
        if (c.azimuth.is_some() || c.elevation.is_some() || c.view.is_some())
            && c.eye_direction().cross(c.up.normalize_or_zero()).length() <= 1e-3
        {
            let (az, el) = c.angles();
            let key = match (view, azimuth, elevation) {
                (_, _, Some(_)) => "elevation",
                (_, Some(_), None) => "azimuth",
                (Some(_), None, None) => "view",
                _ => "distance",
            };
            return Err(OverrideError {
                key,
                message: format!(
                    "gives the view direction of azimuth {} and elevation {}, parallel to the scene's camera.up",
                    crate::echo::number_f32(az),
                    crate::echo::number_f32(el)
                ),
            });
        }
        self.camera = c;
        Ok(())
    }

    /// Overrides `image.samples` from outside the file (a `--samples` flag), with the file's rule: one of
    /// [`SAMPLE_COUNTS`].
    pub fn set_samples(&mut self, samples: u32) -> Result<(), OverrideError> {
        self.image.samples = check_samples(samples).map_err(|message| OverrideError {
            key: "samples",
            message,
        })?;
        Ok(())
    }

    /// Overrides `image.width` and `image.height` from outside the file (`--width`, `--height` flags), with the
    /// file's rule: each 1 ..= [`MAX_IMAGE_SIZE`]. `None` keeps the file's value.
    pub fn set_size(
        &mut self,
        width: Option<u32>,
        height: Option<u32>,
    ) -> Result<(), OverrideError> {
        for (key, size, slot) in [
            ("width", width, &mut self.image.width),
            ("height", height, &mut self.image.height),
        ] {
            if let Some(n) = size {
                *slot = check_size(n).map_err(|message| OverrideError { key, message })?;
            }
        }
        Ok(())
    }
}
