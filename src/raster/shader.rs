//! The plug-in point for lighting: [`SurfaceShader`], a colour for a surface point and its unit normal, at one
//! point or a group of lanes, and its implementations for the crate's [`Lighting`] and [`PreparedLighting`].
//!
//! A resolve lights a band's pixels a group of lanes at a time ([`F32s`], the width the frame plan chose):
//! it hands the shader a [`LaneJob`] through [`SurfaceShader::with_lanes`], which runs it with a
//! [`LaneShader`] ready for the band. By default that is [`SurfaceShader::shade_lanes`], which by default
//! calls `shade` lane by lane; a shader that lights in lanes overrides `shade_lanes`, and one with per-band
//! constants (as [`PreparedLighting`] broadcasts its lights) overrides `with_lanes` too.

use glam::Vec3;

use crate::shade::{LightKind, Lighting, PreparedLighting, Rig, Viewer};
use crate::wide::{F32s, V3};

/// Lighting as the rasterizer sees it: a colour for a world point and a unit normal facing the viewer.
///
/// [`Lighting`] implements it with the general Blinn-Phong path ([`Lighting::shade`]), [`PreparedLighting`]
/// with the same model set up per frame (what [`super::render`] uses); a shader specialised
/// to one scene implements it too and goes to [`super::render_with`].
pub trait SurfaceShader: Sync {
    /// Linear RGB at world point `p` with unit normal `n` (already turned toward the viewer).
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3;

    /// [`SurfaceShader::shade`] at `L::LANES` points at once, in structure-of-arrays form: `p[0]` holds the
    /// points' x, `p[1]` their y, `p[2]` their z (likewise `n` and the returned colour's r, g, b). Lane `i` must
    /// equal `shade` of point `i`. Every resolve lights through this at the frame's width (one, four, eight or
    /// sixteen lanes), so a shader written over [`F32s`] runs in SIMD lanes; the default calls `shade` lane by
    /// lane.
    #[inline(always)]
    fn shade_lanes<L: F32s>(&self, p: V3<L>, n: V3<L>) -> V3<L> {
        let p = [p[0].to_array(), p[1].to_array(), p[2].to_array()];
        let n = [n[0].to_array(), n[1].to_array(), n[2].to_array()];
        let [mut r, mut g, mut b] = p;
        for i in 0..L::LANES {
            let at =
                |v: &[L::Array; 3]| Vec3::new(v[0].as_ref()[i], v[1].as_ref()[i], v[2].as_ref()[i]);
            let c = self.shade(at(&p), at(&n));
            (r.as_mut()[i], g.as_mut()[i], b.as_mut()[i]) = (c.x, c.y, c.z);
        }
        [L::from_array(r), L::from_array(g), L::from_array(b)]
    }

    /// Runs `job` (a resolve's loop over a band's groups of lanes) with this shader ready for the band. The
    /// default hands it [`SurfaceShader::shade_lanes`]; [`PreparedLighting`] hands it its lights broadcast to
    /// lanes once per band.
    #[inline(always)]
    fn with_lanes<L: F32s, J: LaneJob<L>>(&self, job: J) -> J::Output
    where
        Self: Sized,
    {
        job.with(&ByLanes(self))
    }

    /// Whether [`SurfaceShader::shade`] depends on `p` (a point light or a local viewer). When false, Phong does
    /// not interpolate positions and passes `Vec3::ZERO`.
    fn needs_position(&self) -> bool {
        true
    }
}

/// A shader ready to light groups of `L::LANES` points (see [`SurfaceShader::with_lanes`]).
pub trait LaneShader<L: F32s> {
    /// [`SurfaceShader::shade_lanes`].
    fn shade(&self, p: V3<L>, n: V3<L>) -> V3<L>;

    /// Whether every colour is finite for unit or zero normals (so the resolve need not test): false unless the
    /// shader proves it.
    fn always_finite(&self) -> bool {
        false
    }
}

/// What a resolve does with a [`LaneShader`]: its loop over a band's groups of lanes.
pub trait LaneJob<L: F32s> {
    /// What the loop returns.
    type Output;
    /// The loop, lighting through `shader`.
    fn with<K: LaneShader<L>>(self, shader: &K) -> Self::Output;
}

/// A shader as a [`LaneShader`] through [`SurfaceShader::shade_lanes`].
struct ByLanes<'a, S>(&'a S);

impl<L: F32s, S: SurfaceShader> LaneShader<L> for ByLanes<'_, S> {
    #[inline(always)]
    fn shade(&self, p: V3<L>, n: V3<L>) -> V3<L> {
        self.0.shade_lanes(p, n)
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

/// The prepared lighting with its finiteness promise.
impl<L: F32s> LaneShader<L> for PreparedLighting {
    #[inline(always)]
    fn shade(&self, p: V3<L>, n: V3<L>) -> V3<L> {
        self.shade_lanes(p, n)
    }

    fn always_finite(&self) -> bool {
        self.colours_always_finite()
    }
}

/// The prepared lighting's lights broadcast once ([`PreparedLighting::rig`]).
impl<L: F32s, const N: usize> LaneShader<L> for Rig<L, N> {
    #[inline(always)]
    fn shade(&self, _: V3<L>, n: V3<L>) -> V3<L> {
        Rig::shade(self, n)
    }

    fn always_finite(&self) -> bool {
        self.colours_always_finite()
    }
}

impl SurfaceShader for PreparedLighting {
    #[inline(always)]
    fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        PreparedLighting::shade(self, p, n)
    }

    #[inline(always)]
    fn shade_lanes<L: F32s>(&self, p: V3<L>, n: V3<L>) -> V3<L> {
        PreparedLighting::shade_lanes(self, p, n)
    }

    /// Up to four directional lights under a distant viewer (the default rig has three) broadcast once per
    /// band (`PreparedLighting::rig`); anything else through its `shade_lanes`.
    #[inline(always)]
    fn with_lanes<L: F32s, J: LaneJob<L>>(&self, job: J) -> J::Output {
        if let Some(rig) = self.rig::<L, 1>() {
            return job.with(&rig);
        }
        if let Some(rig) = self.rig::<L, 2>() {
            return job.with(&rig);
        }
        if let Some(rig) = self.rig::<L, 3>() {
            return job.with(&rig);
        }
        if let Some(rig) = self.rig::<L, 4>() {
            return job.with(&rig);
        }
        job.with(self)
    }

    fn needs_position(&self) -> bool {
        PreparedLighting::needs_position(self)
    }
}
