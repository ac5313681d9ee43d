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
//!
//! The prepared lighting is one kernel, `PreparedLighting::shade_lanes`, generic over the lane type of
//! `crate::wide` (with the specular power, `Exponent::power`, and the normalisation it uses, `wide::normalize`):
//! the scalar [`PreparedLighting::shade`] is that kernel at width 1, and four, eight and sixteen pixels at once
//! are the same kernel at those widths, so every width gives the same bits by construction.

use glam::{Vec3, Vec4};

use crate::wide::{
    F32s, F32x4, Mask, V3, add3, dot, length, mul3, normalize, normalize_with_length, splat3, sub3,
};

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
    // `Exponent::General` powers with `powf` (0 for a zero `c`); `n <= 0` is 1.
    let e = if n <= 0.0 {
        Exponent::Zero
    } else {
        Exponent::General(n)
    };
    e.power(c)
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

    /// The specular power `max(c, 0)^n` in lanes, the one kernel of every width and of [`specular_power`]:
    /// `c + 0` (a −0 made +0, so that a zero powers to +0 at any exponent) clamped to `[0, 1]` as `f32::clamp`
    /// does (a NaN stays NaN), then 1 for `n <= 0`, binary powering in `f32` for a small integer (within a
    /// relative `(n − 1) · 2⁻²⁴` of the exact power, see [`Exponent::MAX_SMALL`]), in `f64` for a larger one
    /// (exact to ~1e-15 before the rounding to `f32`), and `powf` lane by lane otherwise (`0` for a zero `c`,
    /// whatever `n` is).
    #[inline(always)]
    fn power<L: F32s>(self, c: L) -> L {
        // `max`/`min` return their second operand for a NaN, which stays NaN.
        let c = L::splat(1.0).min(L::splat(0.0).max(c + L::splat(0.0)));
        match self {
            Exponent::Zero => L::splat(1.0),
            Exponent::Small(e) => binary_power(c, e),
            Exponent::Integer(e) => L::from_f64(binary_power(c.to_f64(), e)),
            Exponent::General(n) => c.map(|c| if c == 0.0 { 0.0 } else { c.powf(n) }),
        }
    }
}

/// `b^e` for `e >= 1` by binary powering: squarings up to the lowest set bit of `e` (where the product `1 · b`
/// is `b` exactly), then at each higher bit `b *= b`, and `r *= b` where the bit is set. The one loop of every
/// width, `f32` and `f64`.
#[inline(always)]
fn binary_power<T: Copy + std::ops::Mul<Output = T>>(mut b: T, mut e: u32) -> T {
    debug_assert!(e >= 1);
    for _ in 0..e.trailing_zeros() {
        b = b * b;
    }
    let mut r = b;
    e >>= e.trailing_zeros() + 1;
    while e != 0 {
        b = b * b;
        if e & 1 != 0 {
            r = r * b;
        }
        e >>= 1;
    }
    r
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
    /// Every light is [`PreparedLight::DistantHalf`]: the point does not matter, and [`PreparedLighting::rig`] can
    /// broadcast the lights.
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

    /// [`PreparedLighting::shade`] at four points at once in structure-of-arrays form (`p[0]` the four x,
    /// `p[1]` the y, `p[2]` the z; likewise `n` and the returned r, g, b): `PreparedLighting::shade_lanes` at
    /// four lanes, lane `i` bit-identical to `shade` of point `i` for every kind of light and viewer.
    #[inline]
    pub fn shade4(&self, p: [Vec4; 3], n: [Vec4; 3]) -> [Vec4; 3] {
        self.shade_lanes(p.map(F32x4), n.map(F32x4)).map(|v| v.0)
    }

    /// [`PreparedLighting::shade`] at world points `p` with unit normals `n`, `L::LANES` at a time: the one
    /// Blinn-Phong kernel of the prepared lighting, at every width (the scalar `shade` is this at width 1).
    /// Every kind of light and viewer; lane `i` is `shade(p_i, n_i)` bit for bit, as every width makes the same
    /// float operations in the same order: glam's `length` and `normalize_or_zero`, the per-point gates (`N·L
    /// <= 0`, `|H| > ε`) as lane masks, an unlit lane adding `+0` (which is what `c += Vec3::ZERO` does).
    #[inline(always)]
    pub(crate) fn shade_lanes<L: F32s>(&self, p: V3<L>, n: V3<L>) -> V3<L> {
        let v = match self.viewer {
            Viewer::Distant(d) => splat3(d.to_array()),
            Viewer::Local(eye) => normalize(sub3(splat3(eye.to_array()), p)),
        };
        let mut c = splat3(self.base.to_array());
        for light in &self.lights {
            match *light {
                PreparedLight::DistantHalf { .. } => {
                    if let Some(light) = self.lane_light::<L>(light) {
                        add_distant(self.exponent, &mut c, n, &light);
                    }
                }
                PreparedLight::Directional { direction, color } => {
                    let l = splat3(direction.to_array());
                    let Some((nl, lit)) = facing(n, l) else {
                        add_nothing(&mut c);
                        continue;
                    };
                    let spec = self.local_spec(n, l, v, lit);
                    // `ac = color` (not `1.0 * color`): the products are the same in every lane.
                    let (kd, ks) = (color * self.diffuse, color * self.specular);
                    add_term(
                        &mut c,
                        (nl, lit),
                        spec,
                        splat3(kd.to_array()),
                        splat3(ks.to_array()),
                    );
                }
                PreparedLight::Point {
                    position,
                    attenuation,
                    color,
                } => {
                    // `to = position − p`, `d = |to|`, `L = to / d` (glam's `normalize_or_zero` takes the same
                    // length again).
                    let to = sub3(splat3(position.to_array()), p);
                    let d = length(to);
                    let l = normalize_with_length(to, d);
                    let Some((nl, lit)) = facing(n, l) else {
                        add_nothing(&mut c);
                        continue;
                    };
                    let a = attenuation_at(d, attenuation);
                    let spec = self.local_spec(n, l, v, lit);
                    // `a · color` (each channel), then times `k_d` and `k_s`.
                    let ac = [
                        a * L::splat(color.x),
                        a * L::splat(color.y),
                        a * L::splat(color.z),
                    ];
                    let kd = mul3(ac, splat3(self.diffuse.to_array()));
                    let ks = mul3(ac, splat3(self.specular.to_array()));
                    add_term(&mut c, (nl, lit), spec, kd, ks);
                }
            }
        }
        c
    }

    /// A directional light under a distant viewer in lanes (its constants broadcast); `None` for any other
    /// light.
    #[inline(always)]
    fn lane_light<L: F32s>(&self, light: &PreparedLight) -> Option<LaneLight<L>> {
        let (l, h, hl, color) = light.distant_half()?;
        Some(LaneLight {
            l: splat3(l.to_array()),
            h: splat3(h.to_array()),
            highlight: !self.no_specular && hl > HALF_VECTOR_EPSILON,
            // `ac · k_d` and `ac · k_s` with `ac = color`, made once.
            kd: splat3((color * self.diffuse).to_array()),
            ks: splat3((color * self.specular).to_array()),
        })
    }

    /// The lighting's constants broadcast to lanes once, when every light is directional under a distant viewer
    /// (the point does not matter) and there are exactly `N`: [`Rig::shade`] is then
    /// [`PreparedLighting::shade_lanes`] bit for bit (the same [`add_distant`] per light), with the loop over
    /// the lights unrolled and nothing reloaded per group of pixels (15% fewer instructions in a vase frame's
    /// resolve than the loop over the lights).
    #[inline(always)]
    pub(crate) fn rig<L: F32s, const N: usize>(&self) -> Option<Rig<L, N>> {
        if !self.all_distant || self.lights.len() != N {
            return None;
        }
        // No closures (`array::map`): each is a function of its own, maybe compiled without the width's
        // instructions.
        let zero = splat3([0.0; 3]);
        let unlit = LaneLight {
            l: zero,
            h: zero,
            highlight: false,
            kd: zero,
            ks: zero,
        };
        let mut lights = [unlit; N];
        for (out, light) in lights.iter_mut().zip(&self.lights) {
            *out = self.lane_light::<L>(light)?;
        }
        Some(Rig {
            base: splat3(self.base.to_array()),
            exponent: self.exponent,
            lights,
            finite: self.always_finite,
        })
    }

    /// `term`'s `spec` for a half vector that varies per point: `h = l + v; hl = |h|`, then the power of
    /// `n · (h / hl)` where `!no_specular && hl > HALF_VECTOR_EPSILON`, 0 elsewhere. Nothing is computed when no
    /// `lit` lane has a highlight (the other lanes' values are not added).
    #[inline(always)]
    fn local_spec<L: F32s>(&self, n: V3<L>, l: V3<L>, v: V3<L>, lit: L::Mask) -> L {
        let zero = L::splat(0.0);
        if self.no_specular {
            return zero;
        }
        let h = add3(l, v);
        let hl = length(h);
        // `hl > HALF_VECTOR_EPSILON`, ordered: false for NaN, as `>` is.
        let highlight = hl.gt(L::splat(HALF_VECTOR_EPSILON));
        if !(highlight & lit).any() {
            return zero;
        }
        // `h / hl`: a division per axis, as glam's `Vec3 / f32` (not a product with `1 / hl`).
        let hu = [h[0] / hl, h[1] / hl, h[2] / hl];
        self.exponent.power(dot(n, hu)).keep(highlight)
    }

    /// Whether [`PreparedLighting::shade_lanes`] (and [`Rig::shade`]) gives a finite colour for every unit or zero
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

    /// [`Lighting::shade`] at world point `p` with unit normal `n`, up to float rounding:
    /// `PreparedLighting::shade_lanes` at width 1.
    #[inline]
    pub fn shade(&self, p: Vec3, n: Vec3) -> Vec3 {
        Vec3::from(self.shade_lanes::<f32>(p.to_array(), n.to_array()))
    }
}

/// A directional light under a distant viewer in lanes: `L`, the unit half vector `Ĥ`, whether it adds a
/// highlight, and its colour times the material's diffuse and specular colours.
#[derive(Clone, Copy)]
pub(crate) struct LaneLight<L> {
    l: V3<L>,
    h: V3<L>,
    highlight: bool,
    /// `I·k_d`, per channel.
    kd: V3<L>,
    /// `I·k_s`, per channel.
    ks: V3<L>,
}

/// [`PreparedLighting`] with `N` directional lights under a distant viewer, its constants in lanes
/// ([`PreparedLighting::rig`]).
#[derive(Clone, Copy)]
pub(crate) struct Rig<L, const N: usize> {
    /// `k_e + k_a·I_a`, per channel.
    base: V3<L>,
    exponent: Exponent,
    lights: [LaneLight<L>; N],
    /// [`PreparedLighting::colours_always_finite`].
    finite: bool,
}

impl<L: F32s, const N: usize> Rig<L, N> {
    /// [`PreparedLighting::shade_lanes`] of unit normals `n` (the point does not matter), bit for bit.
    #[inline(always)]
    pub(crate) fn shade(&self, n: V3<L>) -> V3<L> {
        let mut c = self.base;
        for light in &self.lights {
            add_distant(self.exponent, &mut c, n, light);
        }
        c
    }

    /// [`PreparedLighting::colours_always_finite`] of the lighting it was made from.
    pub(crate) fn colours_always_finite(&self) -> bool {
        self.finite
    }
}

/// `c += term(n, L, Ĥ, |H|, colour)` in lanes for a directional light under a distant viewer, whose half vector,
/// highlight gate and coloured reflectances are the same in every lane.
#[inline(always)]
fn add_distant<L: F32s>(exponent: Exponent, c: &mut V3<L>, n: V3<L>, light: &LaneLight<L>) {
    let Some((nl, lit)) = facing(n, light.l) else {
        add_nothing(c);
        return;
    };
    let spec = if light.highlight {
        exponent.power(dot(n, light.h))
    } else {
        L::splat(0.0)
    };
    add_term(c, (nl, lit), spec, light.kd, light.ks);
}

/// A point light's attenuation at distances `d`: `denom = a0 + a1 * d + a2 * d * d`, which Rust reads as
/// `(a0 + (a1 * d)) + ((a2 * d) * d)`, then `if denom > 1.0 { 1.0 / denom } else { 1.0 }` (a NaN `denom`, as
/// from `0 · ∞`, gives 1: `>` is false for it).
#[inline(always)]
fn attenuation_at<L: F32s>(d: L, [a0, a1, a2]: [f32; 3]) -> L {
    let denom = L::splat(a0) + L::splat(a1) * d + L::splat(a2) * d * d;
    let one = L::splat(1.0);
    L::select(denom.gt(one), one / denom, one)
}

/// `term`'s `nl = n · l` and the lanes it lights, `None` where it lights none. `term` returns zero where
/// `nl <= 0.0`: the lit lanes are "not less or equal", true for a NaN `nl` (a NaN normal goes on, to a NaN
/// colour), as there.
#[inline(always)]
fn facing<L: F32s>(n: V3<L>, l: V3<L>) -> Option<(L, L::Mask)> {
    let nl = dot(n, l);
    let lit = nl.not_le(L::splat(0.0));
    lit.any().then_some((nl, lit))
}

/// `c += Vec3::ZERO`, what `shade` adds for a light that lights no lane: `c + 0.0` is `c`, except that it turns
/// −0 into +0, so it is added rather than skipped.
#[inline(always)]
fn add_nothing<L: F32s>(c: &mut V3<L>) {
    *c = [
        c[0] + L::splat(0.0),
        c[1] + L::splat(0.0),
        c[2] + L::splat(0.0),
    ];
}

/// `c += term(..)` in lanes: `(ac · k_d) · nl + (ac · k_s) · spec` (`kd`, `ks` those products) where `lit`, and
/// +0 elsewhere, where `term` returns `Vec3::ZERO`.
#[inline(always)]
fn add_term<L: F32s>(c: &mut V3<L>, (nl, lit): (L, L::Mask), spec: L, kd: V3<L>, ks: V3<L>) {
    for k in 0..3 {
        c[k] = c[k] + (kd[k] * nl + ks[k] * spec).keep(lit);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wide::{self, Kernel, Width};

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
                for w in [Width::Four, Width::Eight, Width::Sixteen] {
                    assert_eq!(
                        power_at(e, c, w).to_bits(),
                        got.to_bits(),
                        "{c}^{n} at {w:?}"
                    );
                }
                assert!(
                    (want - got).abs() <= relative * want + 1e-37,
                    "{c}^{n}: powf {want}, prepared {got}"
                );
                if want > 1e-30 {
                    worst = worst.max((want - got).abs() / want);
                }
            }
            // The bound is not loose by orders of magnitude: f32 powering does round.
            if small && n >= 32.0 {
                assert!(worst > 2f32.powi(-24), "{n}: worst relative error {worst}");
            }
            assert_eq!(e.power(0.0f32), 0.0);
            assert_eq!(e.power(-0.5f32), 0.0);
            assert_eq!(e.power(1.0f32), 1.0);
            assert_eq!(e.power(2.0f32), 1.0);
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
        assert_eq!(Exponent::Zero.power(0.0f32), 1.0);
    }

    /// [`PreparedLighting::shade_lanes`] at `width` of the points `p` with normals `n`, colour per point (a
    /// short last group padded with its last point).
    fn shade_at(
        prepared: &PreparedLighting,
        p: &[Vec3],
        n: &[Vec3],
        width: Width,
    ) -> Vec<[f32; 3]> {
        wide::run(
            width,
            ShadeAt {
                prepared,
                p,
                n,
                rig: false,
            },
        )
        .expect("no rig asked for")
    }

    /// [`Rig::shade`] at `width` of the normals `n`, when the lighting has a rig of up to four lights.
    fn rig_at(prepared: &PreparedLighting, n: &[Vec3], width: Width) -> Option<Vec<[f32; 3]>> {
        let p = vec![Vec3::ZERO; n.len()];
        wide::run(
            width,
            ShadeAt {
                prepared,
                p: &p,
                n,
                rig: true,
            },
        )
    }

    struct ShadeAt<'a> {
        prepared: &'a PreparedLighting,
        p: &'a [Vec3],
        n: &'a [Vec3],
        rig: bool,
    }

    impl Kernel for ShadeAt<'_> {
        type Output = Option<Vec<[f32; 3]>>;
        #[inline(always)]
        fn run<L: F32s>(self) -> Option<Vec<[f32; 3]>> {
            let len = self.p.len();
            let mut out = vec![[0.0; 3]; len.next_multiple_of(L::LANES)];
            for (g, o) in out.chunks_mut(L::LANES).enumerate() {
                let soa = |v: &[Vec3]| {
                    [0, 1, 2].map(|k| {
                        let mut a = [0.0; 16];
                        for (i, a) in a.iter_mut().enumerate().take(L::LANES) {
                            *a = v[(g * L::LANES + i).min(len - 1)][k];
                        }
                        L::from_slice(&a)
                    })
                };
                let (p, n) = (soa(self.p), soa(self.n));
                let c = if self.rig {
                    let l = self.prepared;
                    match l.lights.len() {
                        0 => l.rig::<L, 0>()?.shade(n),
                        1 => l.rig::<L, 1>()?.shade(n),
                        2 => l.rig::<L, 2>()?.shade(n),
                        3 => l.rig::<L, 3>()?.shade(n),
                        4 => l.rig::<L, 4>()?.shade(n),
                        _ => return None,
                    }
                } else {
                    self.prepared.shade_lanes(p, n)
                };
                L::store_rgb(c, o);
            }
            out.truncate(len);
            Some(out)
        }
    }

    /// [`Exponent::power`] at `width` of `c` in every lane, lane 0's result (every lane checked equal).
    fn power_at(e: Exponent, c: f32, width: Width) -> f32 {
        struct Power(Exponent, f32);
        impl Kernel for Power {
            type Output = f32;
            #[inline(always)]
            fn run<L: F32s>(self) -> f32 {
                let r = self.0.power(L::splat(self.1)).to_array();
                let r = r.as_ref();
                assert!(r.iter().all(|v| v.to_bits() == r[0].to_bits()));
                r[0]
            }
        }
        wide::run(width, Power(e, c))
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
            // One to three lights, and now and then none or four (the counts a `Rig` is built for).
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
                if checked % 8 == 7 && prepared.all_distant {
                    // Eight and sixteen lanes at once (the point does not matter here): identical bits, NaN,
                    // zero and negative-zero normals included.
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
                        rng.unit(),
                        -n * 3.0,
                        Vec3::X,
                        odd,
                        rng.unit(),
                        Vec3::new(-0.0, 1.0, -0.0),
                        rng.unit(),
                        -n,
                    ];
                    let want: Vec<[u32; 3]> = (ns.iter())
                        .map(|&n| prepared.shade(Vec3::ZERO, n).to_array().map(f32::to_bits))
                        .collect();
                    let bits = |c: Vec<[f32; 3]>| -> Vec<[u32; 3]> {
                        c.iter().map(|c| c.map(f32::to_bits)).collect()
                    };
                    for w in [Width::Eight, Width::Sixteen] {
                        let got = shade_at(&prepared, &[Vec3::ZERO; 16], &ns, w);
                        assert_eq!(bits(got), want, "scene {scene} at {w:?}");
                        // The constants broadcast once (up to four lights): the same bits again.
                        let rig = rig_at(&prepared, &ns, w);
                        assert_eq!(rig.is_some(), prepared.lights.len() <= 4, "scene {scene}");
                        if let Some(rig) = rig {
                            assert_eq!(bits(rig), want, "scene {scene}: rig at {w:?}");
                            rigs += 1;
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
        assert!(rigs > 1000, "only {rigs} groups lit through a rig");
        // Most samples must have been lit by some light, or the comparison proved little.
        assert!(lit > checked / 2, "only {lit} of {checked} samples lit");
    }

    /// A random scene for [`shade_lanes_matches_shade`]: two in three with a local viewer, two lights in three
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

    /// [`PreparedLighting::shade_lanes`] at four, eight and sixteen lanes is [`PreparedLighting::shade`] (the
    /// kernel at width 1) bit for bit in every lane, for every
    /// kind of light and viewer, at ordinary points and at the ones that take `shade`'s edge branches: NaN,
    /// zero and negative-zero normals, negative-zero coordinates, a point on a point light (`d = 0`, `L = 0`),
    /// a point at the eye (`V = 0`), a point halfway between the eye and a light or on a directional light's
    /// line through the eye (`H` near 0), and points far away (at 1e20 `|L|` and `|V|` overflow to ∞, so
    /// `normalize_or_zero` gives 0) or at infinity (where `v · (1/|v|)` would be `∞ · 0`, NaN).
    #[test]
    fn shade_lanes_matches_shade() {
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
                // Eight lanes, and the same points at sixteen and four.
                let got = shade_at(&prepared, &ps, &ns, Width::Eight);
                for w in [Width::Four, Width::Sixteen] {
                    let other = shade_at(&prepared, &ps, &ns, w);
                    assert_eq!(
                        other
                            .iter()
                            .map(|c| c.map(f32::to_bits))
                            .collect::<Vec<_>>(),
                        got.iter().map(|c| c.map(f32::to_bits)).collect::<Vec<_>>(),
                        "scene {scene} at {w:?}"
                    );
                }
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

    /// The signed zeros the lanes must keep: with a −0 base colour and −0 diffuse reflectance, a light that
    /// lights no lane still turns −0 into +0 (`c += Vec3::ZERO`), and a half vector with `N·Ĥ = −0` under an odd
    /// exponent gives +0 (an odd power of −0 would be −0, and the sum would keep it).
    #[test]
    fn shade_lanes_keeps_signed_zeros() {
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
        // `power` makes −0 +0 before powering, at every width (an odd power of −0 would be −0).
        for w in [Width::One, Width::Four, Width::Eight, Width::Sixteen] {
            assert_eq!(power_at(Exponent::Small(1), -0.0, w).to_bits(), 0, "{w:?}");
        }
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
            let got = shade_at(&prepared, &[Vec3::ZERO; 8], &ns, Width::Eight);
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
}
