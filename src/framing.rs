//! Framing: a [`Scene`] read from its file turned into the renderer's inputs for one mesh. The camera comes from
//! the mesh's bounding sphere (a missing eye frames it for the image's aspect ratio, aimed by the scene's
//! azimuth, elevation, distance or view), and the default lights are placed relative to that camera so that the
//! default view of a lathe object shows its shape and a clear highlight.
//!
//! [`Scene::resolve`] frames the sphere of a bounding box; [`Scene::resolve_mesh`] the mesh's tighter
//! [`Mesh::enclosing_sphere`] (the box's sphere is up to √3 too large, which leaves a round object small in the
//! frame).

use glam::Vec3;

use crate::camera::{Camera, Projection};
use crate::mesh::Mesh;
use crate::raster::{RenderOptions, Shading};
#[cfg(doc)]
use crate::scene::{CameraSettings, DEFAULT_VIEW_DIRECTION};
use crate::scene::{ProjectionKind, Scene, ViewerKind};
use crate::shade::{Light, LightKind, Lighting, Viewer};

/// How much room a framed camera leaves around the bounding sphere: the sphere's radius is enlarged by this
/// factor before it is fitted to the narrower side of the view (and before near/far hug it).
pub const FRAMING_MARGIN: f32 = 1.1;
/// A defaulted near plane is never closer than this fraction of the far distance (keeps depth precision when the
/// eye is inside the bounding sphere).
pub const MIN_NEAR_RATIO: f32 = 1e-3;

/// The light rig used when a scene has no `[[light]]`: `(direction, intensity)` pairs, each direction toward the
/// light as `(right, up, back)` components of the camera's *level* frame (up is the camera's up vector, back is
/// the horizontal direction toward the eye, right completes it), so elevations are measured from the horizon
/// whatever the camera's pitch.
///
/// - A warm **key** light 40° to the left of the viewer and 18° up. Its half vector with the default view
///   ([`DEFAULT_VIEW_DIRECTION`], 26.6° up) points 24° above the horizon and 21° to the left, 19° off the view
///   direction, so the highlight lands well inside the silhouette of a rounded body, and also on surfaces whose normals are only
///   a little above the horizon: the side of a cone or a lampshade (16° up), which a key 35° up missed.
/// - A dim cool **fill** 60° to the right and 10° up.
/// - A **rim** light from straight behind, at the default view's elevation: the mirror image of the default
///   eye, so its half vector is vertical. It picks out lips, shoulders and flat tops (a cylinder's lid, a foot's
///   edge): every surface facing up catches it, as a lid catches a window behind it.
///
/// With it every object of the gallery (`profiles/*.txt`) shows a visible highlight under the default camera
/// (`tests/rig.rs` measures it: a peak specular contribution of at least 0.25 over at least 10 pixels at 200²).
/// Vertical walls (a cylinder's side, the bowl of a wine glass) cannot show one from a raised eye: their mirror
/// direction points below the horizon by the eye's elevation; the cylinder's highlight is its lid, the wine
/// glass's the edge of its foot and its rim.
pub const DEFAULT_LIGHT_RIG: [(Vec3, Vec3); 3] = [
    (Vec3::new(-0.611, 0.309, 0.729), Vec3::new(0.9, 0.86, 0.8)),
    (Vec3::new(0.853, 0.174, 0.492), Vec3::new(0.22, 0.25, 0.3)),
    (Vec3::new(0.0, 0.448, -0.894), Vec3::new(0.6, 0.6, 0.6)),
];

impl Scene {
    /// The width / height ratio of the scene's image.
    pub fn aspect(&self) -> f32 {
        self.image.width as f32 / self.image.height as f32
    }

    /// The renderer's inputs for a mesh with axis-aligned `bounds` (`(min, max)`, e.g. [`crate::Mesh::bounds`]):
    /// the camera for the scene's image aspect ([`Scene::camera`]), the lighting seen from it
    /// ([`Scene::lighting`]) and the image size and background (shading left at Phong; callers set it).
    pub fn resolve(&self, bounds: ([f32; 3], [f32; 3])) -> (Camera, Lighting, RenderOptions) {
        let camera = self.camera(bounds, self.aspect());
        let lighting = self.lighting(&camera);
        (camera, lighting, self.render_options())
    }

    /// [`Scene::resolve`] framing the tighter [`Mesh::enclosing_sphere`] of `mesh` instead of its bounding box's
    /// sphere (an empty mesh gets the unit sphere at the origin).
    pub fn resolve_mesh(&self, mesh: &Mesh) -> (Camera, Lighting, RenderOptions) {
        let (center, radius) = mesh.enclosing_sphere().unwrap_or((Vec3::ZERO, 1.0));
        let camera = self.camera_for_sphere(center, radius, self.aspect());
        let lighting = self.lighting(&camera);
        (camera, lighting, self.render_options())
    }

    /// Image size and background as [`RenderOptions`], with Phong shading.
    pub fn render_options(&self) -> RenderOptions {
        RenderOptions {
            width: self.image.width,
            height: self.image.height,
            background: self.image.background,
            shading: Shading::Phong,
            ..RenderOptions::default()
        }
    }

    /// The camera for a mesh with `bounds`, seen in an image of aspect `width / height`.
    ///
    /// Missing keys are derived from the bounding sphere (centre: the box's middle, radius: half its diagonal):
    /// the target is the centre; the eye lies along [`CameraSettings::eye_direction`] from the target
    /// ([`DEFAULT_VIEW_DIRECTION`] unless aimed by `azimuth`, `elevation` or `view`), `distance` × the radius
    /// away, or when `distance` is missing at the distance
    /// where the sphere, enlarged by [`FRAMING_MARGIN`], just fits the narrower of the two fields of view (so the
    /// whole sphere is in view whatever the aspect); an orthographic height fits the enlarged sphere the same way;
    /// near and far hug the enlarged sphere (near at least [`MIN_NEAR_RATIO`] × far). When `target` is given but
    /// not `eye`, the distance grows by the target's offset from the centre, which keeps most of the sphere in
    /// view but guarantees it only for the default target. An eye on the target is moved back along the default
    /// direction, and an `up` parallel to the view is replaced by −z, +y or +x (the first that is not), so the
    /// camera is always well defined. Degenerate spheres are made safe: a non-finite centre becomes the origin,
    /// and the radius is at least 10⁻⁵ × the centre's magnitude, or 1 when it would be zero or non-finite.
    pub fn camera(&self, bounds: ([f32; 3], [f32; 3]), aspect: f32) -> Camera {
        let (center, radius) = box_sphere(bounds);
        self.camera_for_sphere(center, radius, aspect)
    }

    /// [`Scene::camera`] for a bounding sphere given directly (e.g. [`Mesh::enclosing_sphere`]), made safe as
    /// described there.
    pub fn camera_for_sphere(&self, center: Vec3, radius: f32, aspect: f32) -> Camera {
        let (center, radius) = safe_sphere(center, radius);
        let aspect = if aspect.is_finite() && aspect > 0.0 {
            aspect
        } else {
            1.0
        };
        let c = &self.camera;
        let r = radius * FRAMING_MARGIN;
        let projection = match c.projection {
            ProjectionKind::Perspective => Projection::Perspective { fov_y_deg: c.fov },
            ProjectionKind::Orthographic => Projection::Orthographic {
                height: c.height.unwrap_or(2.0 * r * (1.0 / aspect).max(1.0)),
            },
        };
        let dir = c.eye_direction();
        let fit = match c.projection {
            ProjectionKind::Perspective => {
                let half_v = 0.5 * c.fov.to_radians();
                let half_h = (aspect * half_v.tan()).atan();
                r / half_v.min(half_h).sin()
            }
            ProjectionKind::Orthographic => 3.0 * r,
        };
        let target = c.target.unwrap_or(center);
        let reach = match c.distance {
            Some(k) if (k * radius).is_finite() => k * radius,
            _ => fit + (target - center).length(),
        };
        let mut eye = c.eye.unwrap_or_else(|| target + dir * reach);
        if !eye.is_finite() {
            eye = target + dir * fit;
        }
        let scale = eye.abs().max(target.abs()).max_element().max(radius);
        if (eye - target).length() <= 1e-6 * scale {
            eye = target + dir * fit;
        }
        let up = usable_up(c.up, target - eye);

        let dist = (eye - center).length();
        let far = match (c.far, c.near) {
            (Some(f), _) => f,
            (None, Some(n)) if dist + r <= n => 2.0 * n,
            (None, _) => dist + r,
        };
        let near = match c.near {
            Some(n) => n,
            None => {
                let n = (dist - r).max(far * MIN_NEAR_RATIO);
                if n < far { n } else { far * MIN_NEAR_RATIO }
            }
        };
        Camera {
            eye,
            target,
            up,
            projection,
            near,
            far,
        }
    }

    /// The lighting for this scene seen by `camera`: its material and ambient light, its lights (or the
    /// [`DEFAULT_LIGHT_RIG`] placed relative to `camera`, see [`default_lights`]) and the viewer:
    /// `Viewer::Distant(camera.toward_eye())` or `Viewer::Local(camera.eye)`.
    pub fn lighting(&self, camera: &Camera) -> Lighting {
        Lighting {
            material: self.material,
            ambient: self.ambient,
            lights: self
                .lights
                .clone()
                .unwrap_or_else(|| default_lights(camera)),
            viewer: match self.viewer {
                ViewerKind::Distant => Viewer::Distant(camera.toward_eye()),
                ViewerKind::Local => Viewer::Local(camera.eye),
            },
        }
    }
}

/// The [`DEFAULT_LIGHT_RIG`] as world-space directional lights for `camera`: each rig direction
/// `(right, up, back)` is taken in the camera's level frame (up = the camera's up vector, or the fallback of
/// [`Scene::camera`] when it is parallel to the view; right = up × toward-eye, normalised; back = right × up).
pub fn default_lights(camera: &Camera) -> Vec<Light> {
    let toward_eye = camera.toward_eye();
    let up = usable_up(camera.up, -toward_eye);
    let right = up.cross(toward_eye).normalize_or(Vec3::X);
    let back = right.cross(up);
    DEFAULT_LIGHT_RIG
        .iter()
        .map(|&(d, color)| Light {
            kind: LightKind::Directional {
                direction: (d.x * right + d.y * up + d.z * back).normalize_or(toward_eye),
            },
            color,
        })
        .collect()
}

/// `up` if it is usable with view direction `view` (not parallel, both non-zero), else the first of −z, +y, +x
/// that is.
fn usable_up(up: Vec3, view: Vec3) -> Vec3 {
    let f = view.normalize_or(Vec3::NEG_Z);
    [up.normalize_or_zero(), Vec3::NEG_Z, Vec3::Y, Vec3::X]
        .into_iter()
        .find(|u| f.cross(*u).length() > 1e-3)
        .unwrap_or(Vec3::X)
}

/// The sphere around the box `bounds` (centre: the box's middle, radius: half its diagonal).
pub fn box_sphere((lo, hi): ([f32; 3], [f32; 3])) -> (Vec3, f32) {
    let (lo, hi) = (Vec3::from(lo), Vec3::from(hi));
    (lo * 0.5 + hi * 0.5, (0.5 * (hi - lo)).length())
}

/// Makes a sphere safe for framing: a non-finite centre becomes the origin; the radius is at least
/// 10⁻⁵ × the centre's magnitude (f32 keeps the eye offset distinct from the centre), and 1 when it would be
/// zero or non-finite.
fn safe_sphere(center: Vec3, radius: f32) -> (Vec3, f32) {
    let center = if center.is_finite() {
        center
    } else {
        Vec3::ZERO
    };
    let radius = if radius.is_finite() {
        radius.max(1e-5 * center.abs().max_element())
    } else {
        0.0
    };
    (center, if radius > 0.0 { radius } else { 1.0 })
}
