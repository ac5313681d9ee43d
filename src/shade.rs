//! Lighting: the course's full Blinn-Phong model (SPEC §5), evaluated in linear RGB.
//!
//! ```text
//! I = k_e + k_a·I_a + Σ_j A_j · I_j · B_j · [ k_d·max(N·L_j, 0) + k_s·max(N·H_j, 0)^n_s ]
//! ```
//!
//! `L_j` points from the surface to light j, `V` from the surface to the viewer, `H_j = normalize(L_j + V)`.
//! `B_j` gates the whole light off when `N·L_j <= 0` (no highlight from a light behind the surface), `A_j`
//! is point-light attenuation `min(1, 1/(a0 + a1·d + a2·d²))`. Where `L_j + V` is (near) zero the highlight
//! is 0. The rasterizer calls [`Lighting::shade`] once per triangle (faceted), per vertex (Gouraud) or per
//! pixel (Phong); the result is *not* clamped here — the framebuffer clamps when it encodes.

use glam::Vec3;

/// Surface reflectance, all colours linear RGB in [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Material {
    /// Emission `k_e`.
    pub emission: Vec3,
    /// Ambient reflectance `k_a`.
    pub ambient: Vec3,
    /// Diffuse reflectance `k_d`.
    pub diffuse: Vec3,
    /// Specular reflectance `k_s`.
    pub specular: Vec3,
    /// Specular exponent `n_s` (0 … 10⁶ and more are all safe).
    pub shininess: f32,
}

impl Material {
    /// Default diffuse colour: a warm clay.
    pub const DEFAULT_DIFFUSE: Vec3 = Vec3::new(0.62, 0.42, 0.30);
    /// Default specular colour: a neutral, fairly strong highlight so that mode differences show.
    pub const DEFAULT_SPECULAR: Vec3 = Vec3::splat(0.5);
    /// Default ambient reflectance (equal to the diffuse colour, as is usual).
    pub const DEFAULT_AMBIENT: Vec3 = Self::DEFAULT_DIFFUSE;
    /// Default specular exponent: a highlight small enough that coarse Gouraud meshes visibly miss it.
    pub const DEFAULT_SHININESS: f32 = 60.0;
}

impl Default for Material {
    fn default() -> Self {
        Material {
            emission: Vec3::ZERO,
            ambient: Self::DEFAULT_AMBIENT,
            diffuse: Self::DEFAULT_DIFFUSE,
            specular: Self::DEFAULT_SPECULAR,
            shininess: Self::DEFAULT_SHININESS,
        }
    }
}

/// Where a light is.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    /// A distant light; `direction` is the unit vector *toward* the light (the same at every point).
    Directional {
        /// Unit direction from the surface toward the light.
        direction: Vec3,
    },
    /// A local light at `position`, attenuated by `min(1, 1/(a0 + a1·d + a2·d²))`.
    Point {
        /// World-space position.
        position: Vec3,
        /// Attenuation coefficients `[a0, a1, a2]`.
        attenuation: [f32; 3],
    },
}

/// One light source with its linear RGB intensity `I_j`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Light {
    /// Directional or point.
    pub kind: LightKind,
    /// Intensity `I_j`, linear RGB.
    pub color: Vec3,
}

/// Where the viewer is, for the highlight's `V`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Viewer {
    /// A viewer at infinity: `V` is this one unit direction (toward the camera) everywhere.
    Distant(Vec3),
    /// A viewer at this eye position: `V = normalize(eye − p)` per point.
    Local(Vec3),
}

/// Everything per frame that lighting needs: material, ambient light, lights and the viewer.
#[derive(Debug, Clone, PartialEq)]
pub struct Lighting {
    /// The surface's material.
    pub material: Material,
    /// Ambient intensity `I_a`, linear RGB.
    pub ambient: Vec3,
    /// The lights `j`.
    pub lights: Vec<Light>,
    /// Distant or local viewer.
    pub viewer: Viewer,
}

/// Below this length `L + V` is treated as zero and the highlight dropped (SPEC §5: light exactly behind the
/// viewer). Relative to `|L| = |V| = 1`, so it is a pure number.
pub const HALF_VECTOR_EPSILON: f32 = 1e-6;

/// `max(c, 0)^n` that is finite and in [0, 1] for every `n >= 0`: `0^0` is taken as 1 (the limit of a
/// light at grazing incidence with exponent 0 is full strength), and huge `n` underflows cleanly to 0.
pub fn specular_power(c: f32, n: f32) -> f32 {
    let c = c.clamp(0.0, 1.0);
    if n <= 0.0 {
        1.0
    } else if c == 0.0 {
        0.0
    } else {
        c.powf(n)
    }
}

impl Lighting {
    /// Blinn-Phong at world point `p` with unit normal `n` (the general path: every term, every light).
    pub fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        let m = &self.material;
        let v = match self.viewer {
            Viewer::Distant(d) => d,
            Viewer::Local(eye) => (eye - p).normalize_or_zero(),
        };
        let mut c = m.emission + m.ambient * self.ambient;
        for light in &self.lights {
            let (l, a) = match light.kind {
                LightKind::Directional { direction } => (direction, 1.0),
                LightKind::Point {
                    position,
                    attenuation: [a0, a1, a2],
                } => {
                    let to = position - p;
                    let d = to.length();
                    let denom = a0 + a1 * d + a2 * d * d;
                    let a = if denom > 1.0 { 1.0 / denom } else { 1.0 };
                    (to.normalize_or_zero(), a)
                }
            };
            let nl = n.dot(l);
            if nl <= 0.0 {
                continue; // B_j = 0
            }
            let h = l + v;
            let hl = h.length();
            let spec = if hl > HALF_VECTOR_EPSILON {
                specular_power(n.dot(h) / hl, m.shininess)
            } else {
                0.0
            };
            c += a * light.color * (m.diffuse * nl + m.specular * spec);
        }
        c
    }
}
