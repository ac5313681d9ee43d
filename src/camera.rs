//! The camera: a look-at view and a perspective or orthographic projection, as glam matrices.
//!
//! Clip space follows glam's right-handed `camera::rh::proj::directx` conventions with depth in [0, 1] (near → 0, far → 1), so
//! the rasterizer's near-plane clip is `z >= 0` in homogeneous coordinates, before the divide.

use glam::camera::rh::{proj, view};
use glam::{Mat4, Vec3};

/// How the camera projects.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Projection {
    /// Perspective with this vertical field of view, in degrees.
    Perspective {
        /// Vertical field of view in degrees (0 < fov < 180).
        fov_y_deg: f32,
    },
    /// Orthographic with this visible height, in world units.
    Orthographic {
        /// Height of the view volume in world units.
        height: f32,
    },
}

/// A look-at camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Camera {
    /// Eye position.
    pub eye: Vec3,
    /// Point looked at.
    pub target: Vec3,
    /// Approximate up direction (made orthogonal to the view direction).
    pub up: Vec3,
    /// Perspective or orthographic.
    pub projection: Projection,
    /// Near-plane distance (> 0).
    pub near: f32,
    /// Far-plane distance (> near).
    pub far: f32,
}

impl Camera {
    /// Default vertical field of view, degrees: a mild telephoto that keeps lathe objects undistorted.
    pub const DEFAULT_FOV_Y_DEG: f32 = 35.0;

    /// World → view matrix.
    pub fn view(&self) -> Mat4 {
        view::look_at_mat4(self.eye, self.target, self.up)
    }

    /// View → clip matrix for an image of aspect `width / height`.
    pub fn projection(&self, aspect: f32) -> Mat4 {
        match self.projection {
            Projection::Perspective { fov_y_deg } => {
                proj::directx::perspective(fov_y_deg.to_radians(), aspect, self.near, self.far)
            }
            Projection::Orthographic { height } => {
                let h = 0.5 * height;
                let w = h * aspect;
                proj::directx::orthographic(-w, w, -h, h, self.near, self.far)
            }
        }
    }

    /// World → clip matrix.
    pub fn view_projection(&self, aspect: f32) -> Mat4 {
        self.projection(aspect) * self.view()
    }

    /// Unit direction from the target toward the eye (the distant viewer's `V`).
    pub fn toward_eye(&self) -> Vec3 {
        (self.eye - self.target).normalize_or(Vec3::Z)
    }

    /// A camera that frames a bounding sphere (`center`, `radius`) from a slightly raised front-right
    /// viewpoint, with near and far planes hugging the sphere.
    pub fn framing(center: Vec3, radius: f32, projection: Projection) -> Camera {
        let radius = if radius.is_finite() && radius > 0.0 {
            radius
        } else {
            1.0
        };
        let dir = Vec3::new(0.45, 0.55, 1.0).normalize();
        let dist = match projection {
            Projection::Perspective { fov_y_deg } => {
                radius / (0.5 * fov_y_deg.to_radians()).sin() * 1.05
            }
            Projection::Orthographic { .. } => 3.0 * radius,
        };
        Camera {
            eye: center + dir * dist,
            target: center,
            up: Vec3::Y,
            projection,
            near: (dist - radius * 1.5).max(dist * 1e-3),
            far: dist + radius * 1.5,
        }
    }
}
