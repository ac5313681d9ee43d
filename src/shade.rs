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
//!
//! [`PreparedLighting`] is the same model with what does not depend on the surface point worked out once per
//! frame (the half vectors of directional lights under a distant viewer, the exponent's kind); the rasterizer's
//! [`crate::raster::render`] shades through it. It equals [`Lighting::shade`] up to float rounding.

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use glam::{DVec4, Vec3, Vec4};

#[cfg(target_arch = "x86_64")]
use crate::lanes;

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
            // `N·Ĥ` with the unit half vector `Ĥ = H / |H|` (what the prepared path stores per frame).
            let spec = if hl > HALF_VECTOR_EPSILON {
                specular_power(n.dot(h / hl), m.shininess)
            } else {
                0.0
            };
            c += a * light.color * (m.diffuse * nl + m.specular * spec);
        }
        c
    }
}

/// The material's part of [`PreparedLighting`] in eight AVX2 lanes, and the term every light adds.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
struct Material8 {
    /// `k_e + k_a·I_a`, per channel.
    base: [__m256; 3],
    exponent: Exponent,
}

/// A directional light under a distant viewer in eight AVX2 lanes: `L`, the unit half vector `Ĥ`, whether it
/// adds a highlight, and its colour times the material's diffuse and specular colours.
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Light8 {
    l: [__m256; 3],
    /// The unit half vector `Ĥ`.
    h: [__m256; 3],
    highlight: bool,
    /// `I·k_d`, per channel.
    diffuse: [__m256; 3],
    /// `I·k_s`, per channel.
    specular: [__m256; 3],
}

/// [`PreparedLighting`] with `N` directional lights under a distant viewer, its constants in eight AVX2 lanes
/// ([`PreparedLighting::lanes8`]).
#[cfg(target_arch = "x86_64")]
#[derive(Clone, Copy)]
pub(crate) struct Lanes8<const N: usize> {
    material: Material8,
    lights: [Light8; N],
}

#[cfg(target_arch = "x86_64")]
impl Material8 {
    /// Adds `light`'s term at unit normals `n` to `c`: the operations of [`PreparedLighting::term`], lane by
    /// lane. `Vec3::dot` is `(x·x') + (y·y') + (z·z')`, left to right; unlit lanes add +0, as `shade` skips the
    /// light there (`c + 0 == c`).
    #[target_feature(enable = "avx2")]
    #[inline]
    fn add_term(&self, c: &mut [__m256; 3], n: [__m256; 3], light: &Light8) {
        let dot = |v: &[__m256; 3]| {
            let xy = _mm256_add_ps(_mm256_mul_ps(n[0], v[0]), _mm256_mul_ps(n[1], v[1]));
            _mm256_add_ps(xy, _mm256_mul_ps(n[2], v[2]))
        };
        let nl = dot(&light.l);
        // `shade` skips a light only where `N·L <= 0`: "not less or equal" is true for NaN, as there.
        let lit = _mm256_cmp_ps::<_CMP_NLE_UQ>(nl, _mm256_setzero_ps());
        if _mm256_movemask_ps(lit) == 0 {
            return;
        }
        let spec = if light.highlight {
            self.exponent.power8(dot(&light.h))
        } else {
            _mm256_setzero_ps()
        };
        for (c, (d, s)) in c.iter_mut().zip(light.diffuse.iter().zip(&light.specular)) {
            let ds = _mm256_add_ps(_mm256_mul_ps(*d, nl), _mm256_mul_ps(*s, spec));
            *c = _mm256_add_ps(*c, _mm256_and_ps(ds, lit));
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl<const N: usize> Lanes8<N> {
    /// [`PreparedLighting::shade8`] of eight unit normals, bit for bit.
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn shade(&self, n: [__m256; 3]) -> [__m256; 3] {
        let mut c = self.material.base;
        for light in &self.lights {
            self.material.add_term(&mut c, n, light);
        }
        c
    }
}

/// The specular exponent as [`PreparedLighting`] evaluates it: decided once per frame.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Exponent {
    /// `n <= 0`: the highlight term is 1 (see [`specular_power`]).
    Zero,
    /// A positive integer up to [`Exponent::MAX_SMALL`] (the default 60 among them): binary powering in `f32`.
    Small(u32),
    /// A larger integer up to [`Exponent::MAX_INTEGER`]: binary powering in `f64`.
    Integer(u32),
    /// Anything else (fractions, huge values, NaN): `powf`.
    General(f32),
}

impl Exponent {
    /// Largest integer exponent powered in `f32`. Each of binary powering's products rounds once, and the
    /// rounding of a value squared `k` times is raised to the `2ᵏ`: the result is within a relative
    /// `(1 + 2⁻²⁴)ⁿ⁻¹ − 1 ≈ (n − 1) · 2⁻²⁴` of the exact power, at most 7.6e-6 here (about 1/500 of an 8-bit
    /// step at full strength), for half the instructions of `f64` (no conversions, half the vector width), a
    /// tenth of a vase frame's resolve.
    pub(crate) const MAX_SMALL: f32 = 128.0;

    /// Largest integer exponent taken by repeated squaring: at most 21 squarings per pixel, and the `f64`
    /// rounding error (about `n · 2⁻⁵³` relative) stays far below one `f32` ulp.
    const MAX_INTEGER: f32 = (1u32 << 20) as f32;

    fn new(n: f32) -> Exponent {
        if n <= 0.0 {
            Exponent::Zero
        } else if n.fract() == 0.0 && n <= Self::MAX_SMALL {
            Exponent::Small(n as u32)
        } else if n.fract() == 0.0 && n <= Self::MAX_INTEGER {
            Exponent::Integer(n as u32)
        } else {
            Exponent::General(n)
        }
    }

    /// [`specular_power`]`(c, n)`: within a relative `(n − 1) · 2⁻²⁴` of the exact power for a small integer
    /// (see [`Exponent::MAX_SMALL`]), otherwise the same value up to the last bit of `powf` (both are within an
    /// ulp of the exact power; the `f64` path is exact to ~1e-15 before the final rounding to `f32`).
    #[inline(always)]
    fn power(self, c: f32) -> f32 {
        let c = c.clamp(0.0, 1.0);
        match self {
            Exponent::Zero => 1.0,
            _ if c == 0.0 => 0.0,
            // Every wider path makes the same products in the same order.
            Exponent::Small(e) => binary_power(c, 1.0, e),
            Exponent::Integer(e) => binary_power(f64::from(c), 1.0, e) as f32,
            Exponent::General(n) => c.powf(n),
        }
    }

    /// [`Exponent::power`] of eight values at once in AVX2 lanes, lane for lane bit-identical to it: a small
    /// integer's `f32` products in eight lanes, a larger one's `f64` products on two halves of four lanes,
    /// anything else lane by lane.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn power8(self, c: __m256) -> __m256 {
        // `f32::clamp(0, 1)`: the bound first, as `max`/`min` return their second operand for a NaN (which stays
        // NaN, as in `power`) and for equal zeros (so −0 stays −0).
        let clamp = |c| _mm256_min_ps(_mm256_set1_ps(1.0), _mm256_max_ps(_mm256_setzero_ps(), c));
        let mut e = match self {
            Exponent::Integer(e) => e,
            Exponent::Small(mut e) => {
                // `power`'s `f32` loop from the lowest set bit of `e` (at least 1): `1 · b` is `b` exactly.
                let mut b = clamp(c);
                for _ in 0..e.trailing_zeros() {
                    b = _mm256_mul_ps(b, b);
                }
                let mut r = b;
                e >>= e.trailing_zeros() + 1;
                while e != 0 {
                    b = _mm256_mul_ps(b, b);
                    if e & 1 != 0 {
                        r = _mm256_mul_ps(r, b);
                    }
                    e >>= 1;
                }
                return r;
            }
            _ => return lanes::load8(&lanes::to_array8(c).map(|c| self.power(c))),
        };
        let c = clamp(c);
        let mut b = [
            _mm256_cvtps_pd(_mm256_castps256_ps128(c)),
            _mm256_cvtps_pd(_mm256_extractf128_ps::<1>(c)),
        ];
        // `power`'s loop, starting at the lowest set bit of `e` (at least 1 here): its product `1 · b` is `b`
        // exactly, so that multiplication is skipped.
        for _ in 0..e.trailing_zeros() {
            b = [_mm256_mul_pd(b[0], b[0]), _mm256_mul_pd(b[1], b[1])];
        }
        let mut r = b;
        e >>= e.trailing_zeros() + 1;
        while e != 0 {
            b = [_mm256_mul_pd(b[0], b[0]), _mm256_mul_pd(b[1], b[1])];
            if e & 1 != 0 {
                r = [_mm256_mul_pd(r[0], b[0]), _mm256_mul_pd(r[1], b[1])];
            }
            e >>= 1;
        }
        _mm256_set_m128(_mm256_cvtpd_ps(r[1]), _mm256_cvtpd_ps(r[0]))
    }

    /// [`Exponent::power8`] of sixteen values at once in AVX-512 lanes (two halves of eight `f64` lanes).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    #[inline]
    fn power16(self, c: __m512) -> __m512 {
        // As in `power8`.
        let clamp = |c| _mm512_min_ps(_mm512_set1_ps(1.0), _mm512_max_ps(_mm512_setzero_ps(), c));
        let mut e = match self {
            Exponent::Integer(e) => e,
            Exponent::Small(mut e) => {
                let mut b = clamp(c);
                let mut r = _mm512_set1_ps(1.0);
                loop {
                    if e & 1 != 0 {
                        r = _mm512_mul_ps(r, b);
                    }
                    e >>= 1;
                    if e == 0 {
                        break;
                    }
                    b = _mm512_mul_ps(b, b);
                }
                return r;
            }
            _ => return lanes::load16(&lanes::to_array16(c).map(|c| self.power(c))),
        };
        let c = clamp(c);
        let mut b = [
            _mm512_cvtps_pd(_mm512_castps512_ps256(c)),
            _mm512_cvtps_pd(_mm256_castpd_ps(_mm512_extractf64x4_pd::<1>(
                _mm512_castps_pd(c),
            ))),
        ];
        let mut r = [_mm512_set1_pd(1.0); 2];
        loop {
            if e & 1 != 0 {
                r = [_mm512_mul_pd(r[0], b[0]), _mm512_mul_pd(r[1], b[1])];
            }
            e >>= 1;
            if e == 0 {
                break;
            }
            b = [_mm512_mul_pd(b[0], b[0]), _mm512_mul_pd(b[1], b[1])];
        }
        // The two halves of eight `f32`, joined as two halves of four `f64`-sized lanes.
        let (lo, hi) = (_mm512_cvtpd_ps(r[0]), _mm512_cvtpd_ps(r[1]));
        let lo = _mm512_castpd256_pd512(_mm256_castps_pd(lo));
        _mm512_castpd_ps(_mm512_insertf64x4::<1>(lo, _mm256_castps_pd(hi)))
    }

    /// [`Exponent::power`] of four values at once, lane for lane bit-identical to it (the integer paths run
    /// the same products in four independent chains).
    #[inline(always)]
    fn power4(self, c: [f32; 4]) -> [f32; 4] {
        match self {
            // `power`'s loops in four lanes (`clamp` as there; 0 needs no special case: 0^e = 0 for e >= 1).
            Exponent::Small(e) => {
                let b = Vec4::from_array(c.map(|c| c.clamp(0.0, 1.0)));
                binary_power(b, Vec4::ONE, e).to_array()
            }
            Exponent::Integer(e) => {
                let b = DVec4::from_array(c.map(|c| f64::from(c.clamp(0.0, 1.0))));
                binary_power(b, DVec4::ONE, e).to_array().map(|r| r as f32)
            }
            _ => c.map(|c| self.power(c)),
        }
    }
}

/// `b^e` by binary powering from `one`: at each bit of `e` from the lowest, `r *= b` where the bit is set,
/// then `b *= b`. The one loop of every scalar and four-lane path (`f32`, `f64`, `Vec4`, `DVec4`), so they
/// make the same products in the same order; the wider lanes repeat it with intrinsics.
#[inline(always)]
fn binary_power<T: Copy + std::ops::Mul<Output = T>>(mut b: T, one: T, mut e: u32) -> T {
    let mut r = one;
    loop {
        if e & 1 != 0 {
            r = r * b;
        }
        e >>= 1;
        if e == 0 {
            return r;
        }
        b = b * b;
    }
}

/// One light of a [`PreparedLighting`].
#[derive(Debug, Clone, Copy, PartialEq)]
enum PreparedLight {
    /// Directional light with a distant viewer: `L`, and the unit half vector `Ĥ = H / |H|` of `H = L + V`
    /// with `|H|` (at most [`HALF_VECTOR_EPSILON`]: no highlight, and `Ĥ` is not used), fixed for the frame.
    DistantHalf {
        direction: Vec3,
        half: Vec3,
        half_len: f32,
        color: Vec3,
    },
    /// Directional light with a local viewer: `H` depends on the point.
    Directional { direction: Vec3, color: Vec3 },
    /// Point light.
    Point {
        position: Vec3,
        attenuation: [f32; 3],
        color: Vec3,
    },
}

impl PreparedLight {
    /// `(L, Ĥ, |H|, colour)` of a directional light under a distant viewer ([`PreparedLight::DistantHalf`]), the
    /// only kind the lane kernels light; `None` for any other.
    #[inline(always)]
    fn distant_half(&self) -> Option<(Vec3, Vec3, f32, Vec3)> {
        match *self {
            PreparedLight::DistantHalf {
                direction,
                half,
                half_len,
                color,
            } => Some((direction, half, half_len, color)),
            _ => None,
        }
    }
}

/// [`Lighting`] prepared for one frame: every term that does not depend on the surface point is computed
/// once (the half vector of each directional light under a distant viewer, whether the highlight is needed at
/// all, how to raise to the exponent), so per-point shading does only what that point needs (SPEC §6: "only
/// what the scene needs is computed").
///
/// [`PreparedLighting::shade`] performs the same float operations as [`Lighting::shade`] in the same order,
/// except two, each agreeing to rounding: a light's colour multiplies the material's diffuse and specular
/// colours before the sum (`(I·k_d)·(N·L) + (I·k_s)·s`, the products made once per frame), and an integer
/// exponent is raised by binary powering instead of `powf`: in `f32` up to 128 (the default 60 among them),
/// within a relative `(n − 1) · 2⁻²⁴` of the highlight term, and in `f64` above it, within an ulp or so.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedLighting {
    /// `k_e + k_a·I_a`.
    base: Vec3,
    diffuse: Vec3,
    specular: Vec3,
    /// `k_s` is zero: the highlight term is skipped (it would be multiplied by zero).
    no_specular: bool,
    exponent: Exponent,
    viewer: Viewer,
    lights: Vec<PreparedLight>,
    needs_position: bool,
    /// [`PreparedLighting::colours_always_finite`], decided once per frame.
    always_finite: bool,
    /// Every light is [`PreparedLight::DistantHalf`]: [`PreparedLighting::shade4`] runs in SIMD lanes.
    all_distant: bool,
}

impl PreparedLighting {
    /// Prepares `lighting` for shading many points.
    pub fn new(lighting: &Lighting) -> PreparedLighting {
        let m = &lighting.material;
        let lights = lighting
            .lights
            .iter()
            .map(|light| match (light.kind, lighting.viewer) {
                (LightKind::Directional { direction }, Viewer::Distant(v)) => {
                    let half = direction + v;
                    let half_len = half.length();
                    PreparedLight::DistantHalf {
                        direction,
                        half: half / half_len,
                        half_len,
                        color: light.color,
                    }
                }
                (LightKind::Directional { direction }, Viewer::Local(_)) => {
                    PreparedLight::Directional {
                        direction,
                        color: light.color,
                    }
                }
                (
                    LightKind::Point {
                        position,
                        attenuation,
                    },
                    _,
                ) => PreparedLight::Point {
                    position,
                    attenuation,
                    color: light.color,
                },
            })
            .collect::<Vec<_>>();
        let needs_position = matches!(lighting.viewer, Viewer::Local(_))
            || lights
                .iter()
                .any(|l| matches!(l, PreparedLight::Point { .. }));
        let mut prepared = PreparedLighting {
            base: m.emission + m.ambient * lighting.ambient,
            diffuse: m.diffuse,
            specular: m.specular,
            no_specular: m.specular == Vec3::ZERO,
            exponent: Exponent::new(m.shininess),
            viewer: lighting.viewer,
            all_distant: lights
                .iter()
                .all(|l| matches!(l, PreparedLight::DistantHalf { .. })),
            lights,
            needs_position,
            always_finite: false,
        };
        prepared.always_finite = prepared.finite_bound_holds();
        prepared
    }

    /// Whether [`PreparedLighting::shade`] depends on the point `p` (a point light or a local viewer).
    pub fn needs_position(&self) -> bool {
        self.needs_position
    }

    /// One light's `B·[(ac·k_d)·(N·L) + (ac·k_s)·(N·Ĥ)^n_s]`, with `ac` its attenuated colour (a directional
    /// light passes its colour, which is what `1.0 · I` is exactly), `hu` the unit half vector `H / |H|` and
    /// `hl` the length `|H|` that gates the highlight. Zero when `N·L <= 0`. The colour multiplies the
    /// material first (once per light and frame in the lanes), not the sum: three multiplications fewer per
    /// light and pixel, and the same value to rounding.
    #[inline(always)]
    fn term(&self, n: Vec3, l: Vec3, hu: Vec3, hl: f32, ac: Vec3) -> Vec3 {
        let nl = n.dot(l);
        if nl <= 0.0 {
            return Vec3::ZERO; // B_j = 0
        }
        let spec = if !self.no_specular && hl > HALF_VECTOR_EPSILON {
            self.exponent.power(n.dot(hu))
        } else {
            0.0
        };
        (ac * self.diffuse) * nl + (ac * self.specular) * spec
    }

    /// [`PreparedLighting::shade`] at four points at once in structure-of-arrays form (`p[0]` the four x,
    /// `p[1]` the y, `p[2]` the z; likewise `n` and the returned r, g, b), lane `i` bit-identical to `shade`
    /// of point `i`.
    ///
    /// With only directional lights and a distant viewer (the common scene) the four points run in SIMD
    /// lanes, the same float operations in the same order per lane; otherwise it shades them one by one.
    #[inline]
    pub fn shade4(&self, p: [Vec4; 3], n: [Vec4; 3]) -> [Vec4; 3] {
        if !self.all_distant {
            let (p, n) = (p.map(|v| v.to_array()), n.map(|v| v.to_array()));
            let c: [Vec3; 4] = std::array::from_fn(|i| {
                self.shade(
                    Vec3::new(p[0][i], p[1][i], p[2][i]),
                    Vec3::new(n[0][i], n[1][i], n[2][i]),
                )
            });
            return [0, 1, 2].map(|k| Vec4::from_array(c.map(|c| c[k])));
        }
        let [nx, ny, nz] = n;
        let (mut r, mut g, mut b) = (
            Vec4::splat(self.base.x),
            Vec4::splat(self.base.y),
            Vec4::splat(self.base.z),
        );
        for light in &self.lights {
            let Some((l, h, hl, color)) = light.distant_half() else {
                continue; // not reached: `all_distant`
            };
            // `Vec3::dot` is `(x·x') + (y·y') + (z·z')`, left to right.
            let nl = nx * l.x + ny * l.y + nz * l.z;
            // `shade` skips a light only where `N·L <= 0` (a NaN normal goes on, to a NaN colour).
            let lit = !nl.cmple(Vec4::ZERO);
            if !lit.any() {
                continue;
            }
            let spec = if !self.no_specular && hl > HALF_VECTOR_EPSILON {
                let c = nx * h.x + ny * h.y + nz * h.z;
                Vec4::from_array(self.exponent.power4(c.to_array()))
            } else {
                Vec4::ZERO
            };
            let (kd, ks) = (color * self.diffuse, color * self.specular);
            // Unlit lanes add nothing, as `shade` skips the light there (`c + 0 == c`).
            let term = |d: f32, s: f32| Vec4::select(lit, d * nl + s * spec, Vec4::ZERO);
            r += term(kd.x, ks.x);
            g += term(kd.y, ks.y);
            b += term(kd.z, ks.z);
        }
        [r, g, b]
    }

    /// Whether [`PreparedLighting::shade8`] can light this frame: only directional lights and a distant viewer
    /// (the common scene).
    pub(crate) fn lights_in_lanes(&self) -> bool {
        self.all_distant
    }

    /// [`PreparedLighting::shade4`] of eight unit normals at once in AVX2 lanes (`n[0]` the eight x, and so on;
    /// the point does not matter), for lighting that [`PreparedLighting::lights_in_lanes`]: lane `i`
    /// bit-identical to `shade` of normal `i`, the same float operations in the same order (no fused
    /// multiply-adds), a small integer exponent's `f32` powering in eight lanes and a larger one's `f64`
    /// powering in four-lane halves. Any number of lights;
    /// [`PreparedLighting::lanes8`] is the same with the constants broadcast once, for a fixed number.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn shade8(&self, n: [__m256; 3]) -> [__m256; 3] {
        let m = self.material8();
        let mut c = m.base;
        for light in &self.lights {
            if let Some(light) = self.light8(light) {
                m.add_term(&mut c, n, &light);
            }
        }
        c
    }

    /// The material's constants in eight lanes.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn material8(&self) -> Material8 {
        let lanes = |v: Vec3| [v.x, v.y, v.z].map(|c| _mm256_set1_ps(c));
        Material8 {
            base: lanes(self.base),
            exponent: self.exponent,
        }
    }

    /// A directional light under a distant viewer in eight lanes; `None` for any other light (which
    /// [`PreparedLighting::lights_in_lanes`] rules out).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn light8(&self, light: &PreparedLight) -> Option<Light8> {
        let (l, h, hl, color) = light.distant_half()?;
        let lanes = |v: Vec3| [v.x, v.y, v.z].map(|c| _mm256_set1_ps(c));
        Some(Light8 {
            l: lanes(l),
            h: lanes(h),
            highlight: !self.no_specular && hl > HALF_VECTOR_EPSILON,
            // What `term` multiplies first.
            diffuse: lanes(color * self.diffuse),
            specular: lanes(color * self.specular),
        })
    }

    /// How many lights the frame has.
    #[cfg(target_arch = "x86_64")]
    pub(crate) fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// Whether [`PreparedLighting::shade8`] (and [`Lanes8::shade`]) gives a finite colour for every unit or zero
    /// normal, so the resolve need not test: only directional lights under a distant viewer (no attenuation),
    /// each `L` and `Ĥ` finite (so `N·L` and `N·Ĥ` are at most 1 and rounding), and per channel `|base| +
    /// Σ |I_j|·(|k_d| + |k_s|)`, computed in `f64` with a margin for that rounding, below a quarter of
    /// `f32::MAX` (a NaN anywhere fails the comparison). Every scene with ordinary values qualifies. Decided
    /// once, when the lighting is prepared.
    pub(crate) fn colours_always_finite(&self) -> bool {
        self.always_finite
    }

    /// The test behind [`PreparedLighting::colours_always_finite`].
    fn finite_bound_holds(&self) -> bool {
        if !self.all_distant {
            return false;
        }
        let a = |v: Vec3| v.to_array().map(|c| f64::from(c).abs());
        let (base, kd, ks) = (a(self.base), a(self.diffuse), a(self.specular));
        (0..3).all(|k| {
            let mut bound = base[k];
            for light in &self.lights {
                let Some((l, h, _, color)) = light.distant_half() else {
                    return false;
                };
                if !(l.is_finite() && h.is_finite()) {
                    return false;
                }
                bound += a(color)[k] * (kd[k] + ks[k]) * 1.01;
            }
            bound < f64::from(f32::MAX) / 4.0
        })
    }

    /// This lighting's constants broadcast to eight lanes once, when it [lights in
    /// lanes](PreparedLighting::lights_in_lanes) and has exactly `N` lights: [`Lanes8::shade`] is then
    /// [`PreparedLighting::shade8`] bit for bit, with the loop over the lights unrolled and nothing reloaded
    /// per group of pixels (the general loop kept its sums and constants on the stack; this takes 15% fewer
    /// instructions in a vase frame's resolve).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn lanes8<const N: usize>(&self) -> Option<Lanes8<N>> {
        if !self.all_distant || self.lights.len() != N {
            return None;
        }
        let zero = [_mm256_setzero_ps(); 3];
        let mut lights = [Light8 {
            l: zero,
            h: zero,
            highlight: false,
            diffuse: zero,
            specular: zero,
        }; N];
        for (out, light) in lights.iter_mut().zip(&self.lights) {
            *out = self.light8(light)?;
        }
        Some(Lanes8 {
            material: self.material8(),
            lights,
        })
    }

    /// [`PreparedLighting::shade8`] of sixteen unit normals at once in AVX-512 lanes: the same operations line
    /// for line, the lit lanes kept in a mask register.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    #[inline]
    pub(crate) fn shade16(&self, n: [__m512; 3]) -> [__m512; 3] {
        let [nx, ny, nz] = n;
        // `Vec3::dot` is `(x·x') + (y·y') + (z·z')`, left to right.
        let dot = |v: Vec3| {
            let xy = _mm512_add_ps(
                _mm512_mul_ps(nx, _mm512_set1_ps(v.x)),
                _mm512_mul_ps(ny, _mm512_set1_ps(v.y)),
            );
            _mm512_add_ps(xy, _mm512_mul_ps(nz, _mm512_set1_ps(v.z)))
        };
        let mut c = [self.base.x, self.base.y, self.base.z].map(|b| _mm512_set1_ps(b));
        for light in &self.lights {
            let Some((l, h, hl, color)) = light.distant_half() else {
                continue; // not reached: `all_distant`
            };
            let nl = dot(l);
            // `shade` skips a light only where `N·L <= 0`: "not less or equal" is true for NaN, as there.
            let lit = _mm512_cmp_ps_mask::<_CMP_NLE_UQ>(nl, _mm512_setzero_ps());
            if lit == 0 {
                continue;
            }
            let spec = if !self.no_specular && hl > HALF_VECTOR_EPSILON {
                self.exponent.power16(dot(h))
            } else {
                _mm512_setzero_ps()
            };
            // What `term` multiplies first.
            let (kd, ks) = (color * self.diffuse, color * self.specular);
            for (c, (d, s)) in c.iter_mut().zip([(kd.x, ks.x), (kd.y, ks.y), (kd.z, ks.z)]) {
                let ds = _mm512_add_ps(
                    _mm512_mul_ps(_mm512_set1_ps(d), nl),
                    _mm512_mul_ps(_mm512_set1_ps(s), spec),
                );
                // Unlit lanes add +0, as `shade` skips the light there (`c + 0 == c`).
                *c = _mm512_add_ps(*c, _mm512_maskz_mov_ps(lit, ds));
            }
        }
        c
    }

    /// [`Lighting::shade`] at world point `p` with unit normal `n`, up to float rounding.
    #[inline]
    pub fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        let v = match self.viewer {
            Viewer::Distant(d) => d,
            Viewer::Local(eye) => (eye - p).normalize_or_zero(),
        };
        let mut c = self.base;
        for light in &self.lights {
            c += match *light {
                PreparedLight::DistantHalf {
                    direction,
                    half,
                    half_len,
                    color,
                } => self.term(n, direction, half, half_len, color),
                PreparedLight::Directional { direction, color } => {
                    let h = direction + v;
                    let hl = h.length();
                    self.term(n, direction, h / hl, hl, color)
                }
                PreparedLight::Point {
                    position,
                    attenuation: [a0, a1, a2],
                    color,
                } => {
                    let to = position - p;
                    let d = to.length();
                    let denom = a0 + a1 * d + a2 * d * d;
                    let a = if denom > 1.0 { 1.0 / denom } else { 1.0 };
                    let l = to.normalize_or_zero();
                    let h = l + v;
                    let hl = h.length();
                    self.term(n, l, h / hl, hl, a * color)
                }
            };
        }
        c
    }

    /// [`PreparedLighting::shade`] at eight surface points `p` with unit normals `n` in AVX2 lanes (`p[0]` the
    /// eight x, and so on), for every kind of light and viewer: point lights and a local viewer included, where
    /// [`PreparedLighting::shade8`] cannot go. Lane `i` is `shade(p_i, n_i)` bit for bit: the same float
    /// operations in the same order per lane (no fused multiply-adds), glam's `length` and `normalize_or_zero`
    /// replicated, and the per-point gates (`N·L <= 0`, `|H| > ε`) turned into lane masks.
    ///
    /// The Phong resolve of point-lit and local-viewer scenes lights through it (tested against `shade` below).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    pub(crate) fn shade8_at(&self, p: [__m256; 3], n: [__m256; 3]) -> [__m256; 3] {
        // `let v = match self.viewer { .. }`.
        let v = match self.viewer {
            Viewer::Distant(d) => splat8(d),
            Viewer::Local(eye) => {
                let to = sub8(splat8(eye), p);
                normalize_or_zero8(to, length8(to))
            }
        };
        // `let mut c = self.base`, then `c += ..` per light.
        let mut c = splat8(self.base);
        for light in &self.lights {
            match *light {
                PreparedLight::DistantHalf {
                    direction,
                    half,
                    half_len,
                    color,
                } => self.distant_half_term8(&mut c, n, direction, half, half_len, color),
                PreparedLight::Directional { direction, color } => {
                    self.directional_term8(&mut c, n, v, direction, color)
                }
                PreparedLight::Point {
                    position,
                    attenuation,
                    color,
                } => self.point_term8(&mut c, n, p, v, (position, attenuation), color),
            }
        }
        c
    }

    /// `c += term(n, direction, half, half_len, color)` in lanes: a directional light under a distant viewer,
    /// whose unit half vector, highlight gate and coloured reflectances are the same in every lane.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn distant_half_term8(
        &self,
        c: &mut [__m256; 3],
        n: [__m256; 3],
        direction: Vec3,
        half: Vec3,
        half_len: f32,
        color: Vec3,
    ) {
        let Some((nl, lit)) = facing8(n, splat8(direction)) else {
            add_nothing8(c);
            return;
        };
        // `term`'s `spec`, its gate decided once for every lane.
        let spec = if !self.no_specular && half_len > HALF_VECTOR_EPSILON {
            self.power8_of_dot(n, splat8(half))
        } else {
            _mm256_setzero_ps()
        };
        // `(ac * self.diffuse)` and `(ac * self.specular)` with `ac = color`, the same in every lane.
        let (kd, ks) = (color * self.diffuse, color * self.specular);
        add_term8(c, (nl, lit), spec, splat8(kd), splat8(ks));
    }

    /// `c += term(n, direction, h / hl, hl, color)` in lanes, with `h = direction + v` per point: a directional
    /// light under a local viewer.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn directional_term8(
        &self,
        c: &mut [__m256; 3],
        n: [__m256; 3],
        v: [__m256; 3],
        direction: Vec3,
        color: Vec3,
    ) {
        let l = splat8(direction);
        let Some((nl, lit)) = facing8(n, l) else {
            add_nothing8(c);
            return;
        };
        let spec = self.local_spec8(n, l, v, lit);
        // `ac = color` (not `1.0 * color`): the products are the same in every lane.
        let (kd, ks) = (color * self.diffuse, color * self.specular);
        add_term8(c, (nl, lit), spec, splat8(kd), splat8(ks));
    }

    /// `c += term(n, l, h / hl, hl, a * color)` in lanes for a point light at `position`: `to = position - p`,
    /// `d = to.length()`, `l = to.normalize_or_zero()`, the attenuation `a` of `d`, and `h = l + v`, all per
    /// point.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn point_term8(
        &self,
        c: &mut [__m256; 3],
        n: [__m256; 3],
        p: [__m256; 3],
        v: [__m256; 3],
        (position, attenuation): (Vec3, [f32; 3]),
        color: Vec3,
    ) {
        // `let to = position - p; let d = to.length();`
        let to = sub8(splat8(position), p);
        let d = length8(to);
        // `let l = to.normalize_or_zero();` (which takes `to.length()` again: the same `d`).
        let l = normalize_or_zero8(to, d);
        let Some((nl, lit)) = facing8(n, l) else {
            add_nothing8(c);
            return;
        };
        let a = attenuation8(d, attenuation);
        let spec = self.local_spec8(n, l, v, lit);
        // `a * color` (`f32 * Vec3`: `a` times each channel), then `(ac * self.diffuse)`, `(ac * self.specular)`.
        let ac = color
            .to_array()
            .map(|k| _mm256_mul_ps(a, _mm256_set1_ps(k)));
        let kd = mul8(ac, splat8(self.diffuse));
        let ks = mul8(ac, splat8(self.specular));
        add_term8(c, (nl, lit), spec, kd, ks);
    }

    /// `term`'s `spec` for a half vector that varies per point: `h = l + v; hl = h.length()`, then
    /// `self.exponent.power(n.dot(h / hl))` where `!self.no_specular && hl > HALF_VECTOR_EPSILON`, 0 elsewhere.
    /// Nothing is computed when no `lit` lane has a highlight (the other lanes' values are not added).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn local_spec8(&self, n: [__m256; 3], l: [__m256; 3], v: [__m256; 3], lit: __m256) -> __m256 {
        let zero = _mm256_setzero_ps();
        if self.no_specular {
            return zero;
        }
        let h = add8(l, v);
        let hl = length8(h);
        // `hl > HALF_VECTOR_EPSILON`, per lane ("greater, ordered": false for NaN, as `>` is).
        let highlight = _mm256_cmp_ps::<_CMP_GT_OQ>(hl, _mm256_set1_ps(HALF_VECTOR_EPSILON));
        if _mm256_movemask_ps(_mm256_and_ps(highlight, lit)) == 0 {
            return zero;
        }
        // `h / hl`: a division per axis, as glam's `Vec3 / f32` (not a product with `1 / hl`).
        let hu = h.map(|h| _mm256_div_ps(h, hl));
        // `spec = 0.0` where the gate is false.
        _mm256_and_ps(self.power8_of_dot(n, hu), highlight)
    }

    /// `self.exponent.power(n.dot(hu))` in lanes, through [`Exponent::power8`]. `power` returns +0 for either
    /// zero (its `c == 0.0` case), while `power8`'s integer products keep a −0 for an odd exponent: adding +0
    /// first turns −0 into +0 and leaves every other value as it is (a NaN keeps its bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    #[inline]
    fn power8_of_dot(&self, n: [__m256; 3], hu: [__m256; 3]) -> __m256 {
        let c = _mm256_add_ps(dot8(n, hu), _mm256_setzero_ps());
        self.exponent.power8(c)
    }
}

/// `v` in all eight lanes of each axis.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn splat8(v: Vec3) -> [__m256; 3] {
    v.to_array().map(|c| _mm256_set1_ps(c))
}

/// `a + b` for eight `Vec3`s (glam's `Vec3 + Vec3`: `a.x + b.x` per axis).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn add8(a: [__m256; 3], b: [__m256; 3]) -> [__m256; 3] {
    [0, 1, 2].map(|k| _mm256_add_ps(a[k], b[k]))
}

/// `a - b` for eight `Vec3`s (`a.x - b.x` per axis).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn sub8(a: [__m256; 3], b: [__m256; 3]) -> [__m256; 3] {
    [0, 1, 2].map(|k| _mm256_sub_ps(a[k], b[k]))
}

/// `a * b` for eight `Vec3`s, axis by axis (`a.x * b.x`).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn mul8(a: [__m256; 3], b: [__m256; 3]) -> [__m256; 3] {
    [0, 1, 2].map(|k| _mm256_mul_ps(a[k], b[k]))
}

/// glam's `Vec3::dot` in lanes: `(a.x * b.x) + (a.y * b.y) + (a.z * b.z)`, summed left to right.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn dot8(a: [__m256; 3], b: [__m256; 3]) -> __m256 {
    let xy = _mm256_add_ps(_mm256_mul_ps(a[0], b[0]), _mm256_mul_ps(a[1], b[1]));
    _mm256_add_ps(xy, _mm256_mul_ps(a[2], b[2]))
}

/// glam's `Vec3::length` in lanes: `sqrt(v.dot(v))`, the square root correctly rounded as `f32::sqrt` is.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn length8(v: [__m256; 3]) -> __m256 {
    _mm256_sqrt_ps(dot8(v, v))
}

/// glam's `Vec3::normalize_or_zero` in lanes, given `len = v.length()`: it takes `rcp = 1.0 / len` (its
/// `length_recip`) and returns `v * rcp` where `rcp.is_finite() && rcp > 0.0`, else `Vec3::ZERO`. So a zero
/// length (`rcp` infinite), an infinite one (`rcp` 0, e.g. a far point whose `x·x` overflows) and a NaN one
/// all give +0 in every axis.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn normalize_or_zero8(v: [__m256; 3], len: __m256) -> [__m256; 3] {
    let rcp = _mm256_div_ps(_mm256_set1_ps(1.0), len);
    // `0 < rcp < ∞`, both compares ordered (false for NaN).
    let ok = _mm256_and_ps(
        _mm256_cmp_ps::<_CMP_GT_OQ>(rcp, _mm256_setzero_ps()),
        _mm256_cmp_ps::<_CMP_LT_OQ>(rcp, _mm256_set1_ps(f32::INFINITY)),
    );
    v.map(|v| _mm256_and_ps(_mm256_mul_ps(v, rcp), ok))
}

/// A point light's attenuation at distances `d`: `denom = a0 + a1 * d + a2 * d * d`, which Rust reads as
/// `(a0 + (a1 * d)) + ((a2 * d) * d)`, then `if denom > 1.0 { 1.0 / denom } else { 1.0 }` (a NaN `denom`, as
/// from `0 · ∞`, gives 1: `>` is false for it).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn attenuation8(d: __m256, [a0, a1, a2]: [f32; 3]) -> __m256 {
    let [a0, a1, a2] = [a0, a1, a2].map(|a| _mm256_set1_ps(a));
    let denom = _mm256_add_ps(
        _mm256_add_ps(a0, _mm256_mul_ps(a1, d)),
        _mm256_mul_ps(_mm256_mul_ps(a2, d), d),
    );
    let one = _mm256_set1_ps(1.0);
    let far = _mm256_cmp_ps::<_CMP_GT_OQ>(denom, one);
    _mm256_blendv_ps(one, _mm256_div_ps(one, denom), far)
}

/// `term`'s `nl = n.dot(l)` and the lanes it lights, `None` where it lights none. `term` returns zero where
/// `nl <= 0.0`: the lit lanes are "not less or equal, unordered", true for a NaN `nl` (a NaN normal goes on,
/// to a NaN colour), as there.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn facing8(n: [__m256; 3], l: [__m256; 3]) -> Option<(__m256, __m256)> {
    let nl = dot8(n, l);
    let lit = _mm256_cmp_ps::<_CMP_NLE_UQ>(nl, _mm256_setzero_ps());
    (_mm256_movemask_ps(lit) != 0).then_some((nl, lit))
}

/// `c += Vec3::ZERO`, what `shade` adds for a light that lights no lane: `c + 0.0` is `c`, except that it turns
/// −0 into +0, so it is added rather than skipped.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn add_nothing8(c: &mut [__m256; 3]) {
    *c = c.map(|c| _mm256_add_ps(c, _mm256_setzero_ps()));
}

/// `c += term(..)` in lanes: `(ac * k_d) * nl + (ac * k_s) * spec` (`kd`, `ks` those products) where `lit`,
/// and +0 elsewhere, where `term` returns `Vec3::ZERO` (the mask's +0, added, gives `c + 0.0` bit for bit).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn add_term8(
    c: &mut [__m256; 3],
    (nl, lit): (__m256, __m256),
    spec: __m256,
    kd: [__m256; 3],
    ks: [__m256; 3],
) {
    for k in 0..3 {
        let ds = _mm256_add_ps(_mm256_mul_ps(kd[k], nl), _mm256_mul_ps(ks[k], spec));
        c[k] = _mm256_add_ps(c[k], _mm256_and_ps(ds, lit));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A small deterministic generator (xorshift64*), so the test needs no dependency and never flakes.
    struct Rng(u64);

    impl Rng {
        fn next(&mut self) -> f32 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let x = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
            (x >> 40) as f32 / (1u64 << 24) as f32
        }

        fn range(&mut self, lo: f32, hi: f32) -> f32 {
            lo + (hi - lo) * self.next()
        }

        fn unit(&mut self) -> Vec3 {
            loop {
                let v = Vec3::new(
                    self.range(-1.0, 1.0),
                    self.range(-1.0, 1.0),
                    self.range(-1.0, 1.0),
                );
                let l = v.length();
                if l > 0.1 && l <= 1.0 {
                    return v / l;
                }
            }
        }

        fn color(&mut self) -> Vec3 {
            Vec3::new(self.next(), self.next(), self.next())
        }
    }

    /// Relative agreement per channel (all terms are non-negative, so rounding is relative to the sum).
    fn close(a: Vec3, b: Vec3) -> bool {
        (a - b)
            .abs()
            .cmple(1e-5 * a.abs().max(b.abs()) + Vec3::splat(1e-30))
            .all()
    }

    /// Integer exponents against `powf` (within an ulp of the exact power): `f64` powering to the last bit,
    /// `f32` powering within its stated bound `(n − 1) · 2⁻²⁴` relative, for every small exponent.
    #[test]
    fn integer_exponent_matches_powf() {
        let mut rng = Rng(0x1234_5678_9abc_def1);
        let large = [129.0, 1000.0, 1e6, (1u32 << 20) as f32];
        for n in (1..=Exponent::MAX_SMALL as u32)
            .map(|n| n as f32)
            .chain(large)
        {
            let e = Exponent::new(n);
            let small = n <= Exponent::MAX_SMALL;
            if small {
                assert_eq!(e, Exponent::Small(n as u32));
            } else {
                assert_eq!(e, Exponent::Integer(n as u32));
            }
            // powf's own ulp, plus the f32 products' bound (with a margin for its second-order terms).
            let relative = if small {
                2f32.powi(-23) + (n - 1.0) * 2f32.powi(-24) * 1.01
            } else {
                2e-7
            };
            let mut worst = 0.0f32;
            for _ in 0..2000 {
                // Mostly near 1, where large exponents give values that are not 0.
                let c = 1.0 - rng.next().powi(3) * rng.next();
                let (want, got) = (specular_power(c, n), e.power(c));
                assert!(
                    (want - got).abs() <= relative * want + 1e-37,
                    "{c}^{n}: powf {want}, prepared {got}"
                );
                if want > 1e-30 {
                    worst = worst.max((want - got).abs() / want);
                }
                assert_eq!(e.power4([c; 4]), [got; 4], "{c}^{n} in four lanes");
            }
            // The bound is not loose by orders of magnitude: f32 powering does round.
            if small && n >= 32.0 {
                assert!(worst > 2f32.powi(-24), "{n}: worst relative error {worst}");
            }
            assert_eq!(e.power(0.0), 0.0);
            assert_eq!(e.power(-0.5), 0.0);
            assert_eq!(e.power(1.0), 1.0);
            assert_eq!(e.power(2.0), 1.0);
        }
        assert_eq!(Exponent::new(0.0), Exponent::Zero);
        assert_eq!(Exponent::new(-3.0), Exponent::Zero);
        assert_eq!(Exponent::new(0.5), Exponent::General(0.5));
        assert_eq!(Exponent::new(1e7), Exponent::General(1e7));
        assert!(matches!(Exponent::new(f32::NAN), Exponent::General(_)));
        assert_eq!(
            Exponent::new(f32::INFINITY),
            Exponent::General(f32::INFINITY)
        );
        assert_eq!(Exponent::Zero.power(0.0), 1.0);
    }

    /// [`PreparedLighting::shade8`] of eight normals, colour per lane.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn shade8_lanes(prepared: &PreparedLighting, n: [Vec3; 8]) -> [[f32; 3]; 8] {
        let axis = |k: usize| lanes::load8(&n.map(|n| n[k]));
        let c = prepared
            .shade8([axis(0), axis(1), axis(2)])
            .map(|v| lanes::to_array8(v));
        std::array::from_fn(|i| [c[0][i], c[1][i], c[2][i]])
    }

    /// [`Lanes8::shade`] of eight normals, colour per lane, for the lighting's number of lights (`None` beyond
    /// four, or when it does not light in lanes).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn lanes8_lanes(prepared: &PreparedLighting, n: [Vec3; 8]) -> Option<[[f32; 3]; 8]> {
        let axis = |k: usize| lanes::load8(&n.map(|n| n[k]));
        let n = [axis(0), axis(1), axis(2)];
        let c = match prepared.lights.len() {
            0 => prepared.lanes8::<0>()?.shade(n),
            1 => prepared.lanes8::<1>()?.shade(n),
            2 => prepared.lanes8::<2>()?.shade(n),
            3 => prepared.lanes8::<3>()?.shade(n),
            4 => prepared.lanes8::<4>()?.shade(n),
            _ => return None,
        }
        .map(|v| lanes::to_array8(v));
        Some(std::array::from_fn(|i| [c[0][i], c[1][i], c[2][i]]))
    }

    /// [`PreparedLighting::shade16`] of sixteen normals, colour per lane.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    fn shade16_lanes(prepared: &PreparedLighting, n: [Vec3; 16]) -> [[f32; 3]; 16] {
        let axis = |k: usize| lanes::load16(&n.map(|n| n[k]));
        let c = prepared
            .shade16([axis(0), axis(1), axis(2)])
            .map(|v| lanes::to_array16(v));
        std::array::from_fn(|i| [c[0][i], c[1][i], c[2][i]])
    }

    /// The resolve skips its finiteness test exactly when `colours_always_finite` promises every colour is
    /// finite: true for ordinary distant rigs and for colours near the bound (whose shading, at every unit
    /// normal, is then finite), false for a point light, a NaN direction or colours past the bound.
    #[test]
    fn always_finite_promise_holds() {
        let mut rng = Rng(0x51f1_5eed_0bad_cafe);
        let rig = |colors: &[Vec3], direction: Vec3| Lighting {
            material: Material {
                emission: Vec3::splat(0.01),
                ambient: Vec3::splat(0.1),
                diffuse: Vec3::splat(0.8),
                specular: Vec3::splat(0.5),
                shininess: 60.0,
            },
            ambient: Vec3::splat(0.2),
            lights: colors
                .iter()
                .map(|&color| Light {
                    kind: LightKind::Directional { direction },
                    color,
                })
                .collect(),
            viewer: Viewer::Distant(Vec3::Z),
        };
        // A quarter of `f32::MAX` over three lights of `k_d + k_s = 1.3` each, less a little: still promised.
        let near = Vec3::splat(f32::MAX / 4.0 / 3.0 / 1.3 / 1.02);
        for (colors, promised) in [
            (vec![Vec3::ONE, Vec3::splat(0.5), Vec3::splat(0.3)], true),
            (vec![near; 3], true),
            (vec![near * 1.1; 3], false),
            (vec![Vec3::splat(f32::MAX); 1], false),
        ] {
            let prepared =
                PreparedLighting::new(&rig(&colors, Vec3::new(0.3, 0.5, 0.8).normalize()));
            assert_eq!(prepared.colours_always_finite(), promised, "{colors:?}");
            if promised {
                for _ in 0..2000 {
                    let n = rng.unit();
                    let c = prepared.shade(Vec3::ZERO, n);
                    assert!(c.is_finite(), "{colors:?} at {n}: {c}");
                }
                assert!(prepared.shade(Vec3::ZERO, Vec3::ZERO).is_finite());
            }
        }
        let nan = PreparedLighting::new(&rig(&[Vec3::ONE], Vec3::NAN));
        assert!(!nan.colours_always_finite());
        let mut point = rig(&[Vec3::ONE], Vec3::Z);
        point.lights[0].kind = LightKind::Point {
            position: Vec3::Z,
            attenuation: [1.0, 0.0, 0.0],
        };
        assert!(!PreparedLighting::new(&point).colours_always_finite());
    }

    #[test]
    fn prepared_matches_general_path() {
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let mut checked = 0;
        let mut lit = 0;
        #[cfg(target_arch = "x86_64")]
        let mut rigs = 0;
        for scene in 0..400 {
            let shininess = [0.0, 1.0, 60.0, 1e6, 0.5, 37.25, 2.0][scene % 7];
            let specular = if scene % 5 == 4 {
                Vec3::ZERO
            } else {
                rng.color()
            };
            let material = Material {
                emission: rng.color() * 0.1,
                ambient: rng.color(),
                diffuse: rng.color(),
                specular,
                shininess,
            };
            let eye = Vec3::new(
                rng.range(-4.0, 4.0),
                rng.range(-4.0, 4.0),
                rng.range(3.0, 6.0),
            );
            let viewer = if scene % 2 == 0 {
                Viewer::Distant(rng.unit())
            } else {
                Viewer::Local(eye)
            };
            // One to three lights, and now and then none or four (the counts `Lanes8` is built for).
            let count = match scene % 17 {
                0 => 0,
                16 => 4,
                k => 1 + k % 3,
            };
            let lights = (0..count)
                .map(|j| {
                    let kind = if (scene / 2 + j) % 2 == 0 {
                        // Now and then exactly behind a distant viewer: H vanishes.
                        let direction = match viewer {
                            Viewer::Distant(v) if scene % 11 == 0 => -v,
                            _ => rng.unit(),
                        };
                        LightKind::Directional { direction }
                    } else {
                        LightKind::Point {
                            position: rng.unit() * rng.range(1.0, 5.0),
                            attenuation: [rng.range(0.0, 1.0), rng.range(0.0, 0.5), rng.next()],
                        }
                    };
                    Light {
                        kind,
                        color: rng.color() * 2.0,
                    }
                })
                .collect();
            let lighting = Lighting {
                material,
                ambient: rng.color() * 0.3,
                lights,
                viewer,
            };
            let prepared = PreparedLighting::new(&lighting);
            let local = matches!(viewer, Viewer::Local(_))
                || lighting
                    .lights
                    .iter()
                    .any(|l| matches!(l.kind, LightKind::Point { .. }));
            assert_eq!(prepared.needs_position(), local);
            for _ in 0..500 {
                let n = rng.unit();
                let p = Vec3::new(
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                    rng.range(-2.0, 2.0),
                );
                let (want, got) = (lighting.shade(p, n), prepared.shade(p, n));
                assert!(
                    close(want, got),
                    "scene {scene}: {lighting:?}\nat p {p}, n {n}: general {want}, prepared {got}"
                );
                if checked % 4 == 3 {
                    // The previous three samples and this one, four lanes at once: identical bits.
                    let ps = [p, p * 0.5, -p, p + Vec3::ONE];
                    let odd = if scene % 13 == 0 {
                        Vec3::NAN // a NaN normal must give what `shade` gives (NaN, or the base colour)
                    } else {
                        rng.unit()
                    };
                    let ns = [n, rng.unit(), -n, odd];
                    let soa = |v: [Vec3; 4]| [0, 1, 2].map(|k| Vec4::from_array(v.map(|v| v[k])));
                    let [r, g, b] = prepared.shade4(soa(ps), soa(ns)).map(|v| v.to_array());
                    for i in 0..4 {
                        assert_eq!(
                            [r[i], g[i], b[i]].map(f32::to_bits),
                            prepared.shade(ps[i], ns[i]).to_array().map(f32::to_bits),
                            "scene {scene} lane {i}"
                        );
                    }
                }
                #[cfg(target_arch = "x86_64")]
                if checked % 8 == 7
                    && prepared.lights_in_lanes()
                    && std::arch::is_x86_feature_detected!("avx2")
                {
                    // Eight lanes at once (the point does not matter here): identical bits, NaN, zero and
                    // negative-zero normals included.
                    let odd = if scene % 13 == 0 { Vec3::NAN } else { -n };
                    let ns = [
                        n,
                        rng.unit(),
                        odd,
                        Vec3::ZERO,
                        rng.unit(),
                        Vec3::new(0.0, -0.0, 0.0),
                        -n,
                        rng.unit(),
                    ];
                    // SAFETY: the CPU has AVX2 (checked above), the only requirement of `shade8_lanes` and
                    // `lanes8_lanes`.
                    #[allow(unsafe_code)]
                    let (got, rig) =
                        unsafe { (shade8_lanes(&prepared, ns), lanes8_lanes(&prepared, ns)) };
                    for (i, (got, n)) in got.iter().zip(ns).enumerate() {
                        assert_eq!(
                            got.map(f32::to_bits),
                            prepared.shade(Vec3::ZERO, n).to_array().map(f32::to_bits),
                            "scene {scene} lane {i} of eight"
                        );
                    }
                    // The constants broadcast once (up to four lights): the same bits again.
                    assert_eq!(rig.is_some(), prepared.lights.len() <= 4, "scene {scene}");
                    if let Some(rig) = rig {
                        assert_eq!(
                            rig.map(|c| c.map(f32::to_bits)),
                            got.map(|c| c.map(f32::to_bits))
                        );
                        rigs += 1;
                    }
                    if std::arch::is_x86_feature_detected!("avx512f") {
                        // Sixteen lanes: these eight normals, then eight more.
                        let more = [
                            rng.unit(),
                            -ns[1],
                            ns[4] * 3.0,
                            Vec3::X,
                            rng.unit(),
                            ns[7],
                            odd,
                            -ns[4],
                        ];
                        let ns: [Vec3; 16] =
                            std::array::from_fn(|i| if i < 8 { ns[i] } else { more[i - 8] });
                        // SAFETY: the CPU has AVX-512F (checked just above).
                        #[allow(unsafe_code)]
                        let got = unsafe { shade16_lanes(&prepared, ns) };
                        for (i, (got, n)) in got.iter().zip(ns).enumerate() {
                            assert_eq!(
                                got.map(f32::to_bits),
                                prepared.shade(Vec3::ZERO, n).to_array().map(f32::to_bits),
                                "scene {scene} lane {i} of sixteen"
                            );
                        }
                    }
                }
                if !local {
                    // Without anything local the point does not matter.
                    assert_eq!(prepared.shade(Vec3::ZERO, n), got);
                }
                checked += 1;
                lit += usize::from(
                    want != lighting.material.emission
                        + lighting.material.ambient * lighting.ambient,
                );
            }
        }
        assert_eq!(checked, 200_000);
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            assert!(rigs > 1000, "only {rigs} groups lit through `Lanes8`");
        }
        // Most samples must have been lit by some light, or the comparison proved little.
        assert!(lit > checked / 2, "only {lit} of {checked} samples lit");
    }

    /// [`PreparedLighting::shade8_at`] of eight points and normals, colour per lane.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn shade8_at_lanes(prepared: &PreparedLighting, p: [Vec3; 8], n: [Vec3; 8]) -> [[f32; 3]; 8] {
        let soa = |v: [Vec3; 8]| [0, 1, 2].map(|k| lanes::load8(&v.map(|v| v[k])));
        let c = prepared
            .shade8_at(soa(p), soa(n))
            .map(|v| lanes::to_array8(v));
        std::array::from_fn(|i| [c[0][i], c[1][i], c[2][i]])
    }

    /// A random scene for [`shade8_at_matches_shade`]: two in three with a local viewer, two lights in three
    /// point lights, and the values that take `shade`'s other branches: no specular, every kind of exponent,
    /// zero, huge and overflowing attenuation, a light exactly behind a distant viewer, and now and then
    /// negative-zero colour channels (a −0 base colour, −0 reflectances and light colours).
    fn point_lit_scene(rng: &mut Rng, scene: usize) -> Lighting {
        let shininess = [0.0, 1.0, 60.0, 7.0, 1e6, 129.0, 0.5, 37.25, 2.0, 1e7][scene % 10];
        let signed_zeros = scene % 7 == 3;
        let zero_x = |v: Vec3| if signed_zeros { v.with_x(-0.0) } else { v };
        let mut material = Material {
            emission: zero_x(rng.color() * 0.1),
            ambient: rng.color(),
            diffuse: rng.color(),
            specular: if scene % 5 == 4 {
                Vec3::ZERO
            } else {
                rng.color()
            },
            shininess,
        };
        let mut ambient = rng.color() * 0.3;
        if signed_zeros {
            // Base red `-0 + 0 · -0 = -0`; green diffuse and blue specular -0.
            (material.ambient.x, ambient.x) = (0.0, -0.0);
            material.diffuse.y = -0.0;
            material.specular.z = -0.0;
        }
        let viewer = if scene.is_multiple_of(3) {
            Viewer::Distant(rng.unit())
        } else {
            Viewer::Local(Vec3::new(
                rng.range(-4.0, 4.0),
                rng.range(-4.0, 4.0),
                rng.range(3.0, 6.0),
            ))
        };
        let count = [1, 2, 3, 4, 0, 2, 3, 1][scene % 8];
        let lights = (0..count)
            .map(|j| {
                let kind = if (scene + j) % 3 == 2 {
                    let direction = match viewer {
                        Viewer::Distant(v) if scene.is_multiple_of(11) => -v,
                        _ => rng.unit(),
                    };
                    LightKind::Directional { direction }
                } else {
                    let attenuation = match (scene / 3 + j) % 6 {
                        0 => [rng.range(0.0, 1.0), rng.range(0.0, 0.5), rng.next()],
                        1 => [0.0; 3],
                        2 => [1e30; 3],
                        3 => [0.0, 0.0, 1e38], // `a2·d·d` overflows past d ≈ 1.8: `a` is 0 there
                        4 => [1.0, 0.0, 0.0],  // `denom` exactly 1: not attenuated
                        _ => [0.25, 2.0, 0.0],
                    };
                    LightKind::Point {
                        position: rng.unit() * rng.range(0.5, 4.0),
                        attenuation,
                    }
                };
                Light {
                    kind,
                    color: zero_x(rng.color() * 2.0),
                }
            })
            .collect();
        Lighting {
            material,
            ambient,
            lights,
            viewer,
        }
    }

    /// [`PreparedLighting::shade8_at`] is [`PreparedLighting::shade`] bit for bit in every lane, for every
    /// kind of light and viewer, at ordinary points and at the ones that take `shade`'s edge branches: NaN,
    /// zero and negative-zero normals, negative-zero coordinates, a point on a point light (`d = 0`, `L = 0`),
    /// a point at the eye (`V = 0`), a point halfway between the eye and a light or on a directional light's
    /// line through the eye (`H` near 0), and points far away (at 1e20 `|L|` and `|V|` overflow to ∞, so
    /// `normalize_or_zero` gives 0) or at infinity (where `v · (1/|v|)` would be `∞ · 0`, NaN).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn shade8_at_matches_shade() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        let mut rng = Rng(0x0ddb_a11c_afe5_eed5);
        let (mut groups, mut point_groups, mut local_groups, mut both_groups) = (0, 0, 0, 0);
        let (mut lit, mut nan) = (0, 0);
        for scene in 0..1200 {
            let lighting = point_lit_scene(&mut rng, scene);
            let prepared = PreparedLighting::new(&lighting);
            let eye = match lighting.viewer {
                Viewer::Local(eye) => Some(eye),
                Viewer::Distant(_) => None,
            };
            let points: Vec<Vec3> = (lighting.lights.iter())
                .filter_map(|l| match l.kind {
                    LightKind::Point { position, .. } => Some(position),
                    LightKind::Directional { .. } => None,
                })
                .collect();
            let directions: Vec<Vec3> = (lighting.lights.iter())
                .filter_map(|l| match l.kind {
                    LightKind::Directional { direction } => Some(direction),
                    LightKind::Point { .. } => None,
                })
                .collect();
            for _ in 0..48 {
                let mut ps = [Vec3::ZERO; 8];
                let mut ns = [Vec3::ZERO; 8];
                for (p, n) in ps.iter_mut().zip(&mut ns) {
                    *p = Vec3::new(
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                        rng.range(-3.0, 3.0),
                    );
                    *n = rng.unit();
                    let pick =
                        |rng: &mut Rng, v: &[Vec3]| v[(rng.next() * v.len() as f32) as usize];
                    // Half the lanes ordinary, the others one edge case each.
                    match (rng.next() * 20.0) as usize {
                        0 => *n = Vec3::NAN,
                        1 => *n = Vec3::ZERO,
                        2 => *n = Vec3::new(-0.0, -0.0, -0.0),
                        3 => {
                            // A unit normal along an axis with two -0 components, at a point with -0 x.
                            *n = [Vec3::X, Vec3::NEG_Y, Vec3::Z][scene % 3]
                                .to_array()
                                .map(|c| if c == 0.0 { -0.0 } else { c })
                                .into();
                            p.x = -0.0;
                        }
                        4 | 5 if !points.is_empty() => *p = pick(&mut rng, &points),
                        6 | 7 if eye.is_some() => *p = eye.unwrap(),
                        8 => {
                            if let (Some(eye), false) = (eye, points.is_empty()) {
                                *p = (eye + pick(&mut rng, &points)) * 0.5;
                            }
                        }
                        9 => {
                            if let (Some(eye), false) = (eye, directions.is_empty()) {
                                *p = eye - pick(&mut rng, &directions) * 2.0;
                            }
                        }
                        10 => *p *= 1e6,
                        11 => *p *= 1e20,
                        12 => p.y = f32::INFINITY,
                        _ => {}
                    }
                }
                // SAFETY: the CPU has AVX2 (checked at the top), the only requirement of `shade8_at_lanes`.
                #[allow(unsafe_code)]
                let got = unsafe { shade8_at_lanes(&prepared, ps, ns) };
                for i in 0..8 {
                    let want = prepared.shade(ps[i], ns[i]);
                    assert_eq!(
                        got[i].map(f32::to_bits),
                        want.to_array().map(f32::to_bits),
                        "scene {scene}: {lighting:?}\nlane {i} at p {}, n {}: shade {want}, lanes {:?}",
                        ps[i],
                        ns[i],
                        got[i]
                    );
                    lit += usize::from(want != prepared.base);
                    nan += usize::from(want.is_nan());
                }
                groups += 1;
                point_groups += usize::from(!points.is_empty());
                local_groups += usize::from(eye.is_some());
                both_groups += usize::from(!points.is_empty() && eye.is_some());
            }
        }
        assert_eq!(groups, 1200 * 48);
        // The test proves something about the per-point paths only if they are most of it, and lit.
        assert!(
            point_groups > groups * 3 / 4,
            "{point_groups} of {groups} groups with a point light"
        );
        assert!(
            local_groups > groups / 2,
            "{local_groups} of {groups} groups with a local viewer"
        );
        assert!(
            both_groups > groups / 3,
            "{both_groups} of {groups} groups with both"
        );
        // About half the lanes: the edge cases and the shadowed half of the ordinary ones are unlit.
        assert!(
            lit > groups * 8 / 3,
            "only {lit} of {} lanes lit",
            groups * 8
        );
        assert!(nan > groups / 10, "only {nan} NaN colours");
    }

    /// The signed zeros `shade8_at` must keep: with a −0 base colour and −0 diffuse reflectance, a light that
    /// lights no lane still turns −0 into +0 (`c += Vec3::ZERO`), and a half vector with `N·Ĥ = −0` under an odd
    /// exponent gives `power`'s +0 (which `power8` alone would give as −0, and the sum would keep).
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn shade8_at_keeps_signed_zeros() {
        if !std::arch::is_x86_feature_detected!("avx2") {
            return;
        }
        // `Ĥ = (+0, 1, 0)` exactly: `v.x + l.x` is `0.6 + -0.6 = +0`, and `5 · 0.2` rounds to `0.6 · 5`'s `v`.
        let v = Vec3::new(0.6, 0.8, 0.0);
        let direction = Vec3::new(-0.6, 0.8, 0.0);
        assert_eq!(
            (Vec3::new(3.0, 4.0, 0.0))
                .normalize_or_zero()
                .to_array()
                .map(f32::to_bits),
            v.to_array().map(f32::to_bits)
        );
        let n = Vec3::new(-1.0, -0.0, -0.0);
        assert_eq!(n.dot(Vec3::Y).to_bits(), (-0.0f32).to_bits());
        // SAFETY: the CPU has AVX2 (checked at the top), the only requirement of `power8`.
        #[allow(unsafe_code)]
        let raw = unsafe { power8_lanes(Exponent::Small(1), -0.0) };
        assert_eq!(raw.to_bits(), (-0.0f32).to_bits(), "power8 keeps -0");
        assert_eq!(Exponent::Small(1).power(-0.0).to_bits(), 0);
        for viewer in [Viewer::Distant(v), Viewer::Local(Vec3::new(3.0, 4.0, 0.0))] {
            let lighting = Lighting {
                material: Material {
                    emission: Vec3::splat(-0.0),
                    ambient: Vec3::ZERO,
                    diffuse: Vec3::splat(-0.0),
                    specular: Vec3::splat(0.5),
                    shininess: 1.0,
                },
                ambient: Vec3::splat(-0.0),
                lights: vec![Light {
                    kind: LightKind::Directional { direction },
                    color: Vec3::ONE,
                }],
                viewer,
            };
            let prepared = PreparedLighting::new(&lighting);
            assert_eq!(prepared.base.x.to_bits(), (-0.0f32).to_bits());
            // Lit with `N·Ĥ = -0`, then facing away from the light.
            let ns = [n, n, Vec3::X, Vec3::X, n, Vec3::X, n, Vec3::X];
            // SAFETY: the CPU has AVX2 (checked at the top), the only requirement of `shade8_at_lanes`.
            #[allow(unsafe_code)]
            let got = unsafe { shade8_at_lanes(&prepared, [Vec3::ZERO; 8], ns) };
            for (i, (got, n)) in got.iter().zip(ns).enumerate() {
                let want = prepared.shade(Vec3::ZERO, n);
                // Both cases end at +0 (`-0 + +0`), where skipping either step would leave -0.
                assert_eq!(
                    want.to_array().map(f32::to_bits),
                    [0; 3],
                    "{viewer:?} lane {i}"
                );
                assert_eq!(got.map(f32::to_bits), [0; 3], "{viewer:?} lane {i}");
            }
        }
    }

    /// [`Exponent::power8`] of one value in every lane, lane 0's result.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    fn power8_lanes(e: Exponent, c: f32) -> f32 {
        lanes::to_array8(e.power8(_mm256_set1_ps(c)))[0]
    }
}
