//! The plug-in point for lighting: [`SurfaceShader`], a colour for a surface point and its unit normal, and
//! its implementations for the crate's [`Lighting`] and [`PreparedLighting`].

use glam::{Vec3, Vec4};

use crate::shade::{LightKind, Lighting, PreparedLighting, Viewer};

/// Lighting as the rasterizer sees it: a colour for a world point and a unit normal facing the viewer.
///
/// [`Lighting`] implements it with the general Blinn-Phong path ([`Lighting::shade`]), [`PreparedLighting`]
/// with the same model set up per frame (what [`super::render`] uses); a shader specialised
/// to one scene implements it too and goes to [`super::render_with`].
pub trait SurfaceShader: Sync {
    /// Linear RGB at world point `p` with unit normal `n` (already turned toward the viewer).
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3;

    /// [`SurfaceShader::shade`] at four points at once, in structure-of-arrays form: `p[0]` holds the four
    /// points' x, `p[1]` their y, `p[2]` their z (likewise `n` and the returned colour's r, g, b). Lane `i`
    /// must equal `shade` of point `i`. Phong without a surface point, Gouraud's vertices and faceted's faces are
    /// lit four at a time through this (and Phong with a point when [`SurfaceShader::batched`]), so a shader can
    /// work in SIMD lanes.
    #[inline]
    fn shade4(&self, p: [Vec4; 3], n: [Vec4; 3]) -> [Vec4; 3] {
        let (p, n) = (p.map(|v| v.to_array()), n.map(|v| v.to_array()));
        let c: [Vec3; 4] = std::array::from_fn(|i| {
            self.shade(
                Vec3::new(p[0][i], p[1][i], p[2][i]),
                Vec3::new(n[0][i], n[1][i], n[2][i]),
            )
        });
        [0, 1, 2].map(|k| Vec4::from_array(c.map(|c| c[k])))
    }

    /// Whether Phong *with a surface point* should light a row four pixels at a time through
    /// [`SurfaceShader::shade4`] (worth it when `shade4` really runs in SIMD lanes) rather than pixel by pixel
    /// through `shade`. The colours are the same either way; the default is pixel by pixel.
    fn batched(&self) -> bool {
        false
    }

    /// This shader as a [`PreparedLighting`], if it is one. The Phong resolve then lights sixteen pixels at once
    /// in AVX-512 lanes or eight in AVX2 lanes where the CPU has them (lane for lane equal to `shade`); any
    /// other shader is lit four at a time through [`SurfaceShader::shade4`].
    fn as_prepared(&self) -> Option<&PreparedLighting> {
        None
    }

    /// Whether [`SurfaceShader::shade`] depends on `p` (a point light or a local viewer). When false, Phong does
    /// not interpolate positions and passes `Vec3::ZERO`.
    fn needs_position(&self) -> bool {
        true
    }
}

impl SurfaceShader for Lighting {
    #[inline]
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        Lighting::shade(self, p, n)
    }

    fn needs_position(&self) -> bool {
        matches!(self.viewer, Viewer::Local(_))
            || self
                .lights
                .iter()
                .any(|l| matches!(l.kind, LightKind::Point { .. }))
    }
}

impl SurfaceShader for PreparedLighting {
    #[inline(always)]
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        PreparedLighting::shade(self, p, n)
    }

    #[inline(always)]
    fn shade4(&self, p: [Vec4; 3], n: [Vec4; 3]) -> [Vec4; 3] {
        PreparedLighting::shade4(self, p, n)
    }

    fn batched(&self) -> bool {
        true
    }

    fn as_prepared(&self) -> Option<&PreparedLighting> {
        Some(self)
    }

    fn needs_position(&self) -> bool {
        PreparedLighting::needs_position(self)
    }
}
