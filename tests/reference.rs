//! The exact surfaces (`revolve::exact`) and the reference renderer (`revolve::reference`): hand-computed
//! pixels, intersection against brute-force ray marching, far and grazing rays, distances against closed forms
//! and brute force, normal angles at creases, and independence from the thread count.

use std::f64::consts::{PI, TAU};

use glam::{DVec2, DVec3, Vec3};
use revolve::exact::{ExactSurface, Hit};
use revolve::framing::default_lights;
use revolve::reference::{ReferenceImage, render_reference};
use revolve::{
    Camera, Light, LightKind, Lighting, Material, Projection, RenderOptions, Shading, Shape,
    Viewer, srgb8,
};

/// A small deterministic generator (Knuth's MMIX LCG, the top 53 bits as the fraction).
struct Lcg(u64);

impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }

    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }

    /// A uniformly distributed unit vector.
    fn unit(&mut self) -> DVec3 {
        let y = self.range(-1.0, 1.0);
        let phi = self.range(0.0, TAU);
        let s = (1.0 - y * y).sqrt();
        DVec3::new(s * phi.cos(), y, s * phi.sin())
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Hand-computed pixels.
// ---------------------------------------------------------------------------------------------------------------

/// `k_a·I_a` per channel: `k_a = (0.2, 0.1, 0.05)` under `I_a = 0.5`.
const KA_IA: [f64; 3] = [0.1, 0.05, 0.025];
/// `k_d` per channel.
const KD: [f64; 3] = [0.5, 0.6, 0.3];
/// `k_s` (grey), with `n_s = 2`.
const KS: f64 = 0.25;
/// The background, linear.
const BACKGROUND: [f32; 3] = [0.02, 0.03, 0.04];

/// One white directional light toward `L = 0.6·right + 0.8·back` (a unit vector: 0.36 + 0.64 = 1), a distant
/// viewer toward `V = back` (the camera's toward-eye direction), the material above, no emission.
fn hand_lighting(right: DVec3, back: DVec3) -> Lighting {
    Lighting {
        material: Material {
            emission: Vec3::ZERO,
            ambient: Vec3::new(0.2, 0.1, 0.05),
            diffuse: Vec3::new(KD[0] as f32, KD[1] as f32, KD[2] as f32),
            specular: Vec3::splat(KS as f32),
            shininess: 2.0,
        },
        ambient: Vec3::splat(0.5),
        lights: vec![Light {
            kind: LightKind::Directional {
                direction: (0.6 * right + 0.8 * back).as_vec3(),
            },
            color: Vec3::ONE,
        }],
        viewer: Viewer::Distant(back.as_vec3()),
    }
}

/// Blinn-Phong for [`hand_lighting`] at unit normal `n`, written out: with `n_r = N·right`, `n_b = N·back`,
/// `N·L = 0.6·n_r + 0.8·n_b`; `L + V = 0.6·right + 1.8·back` has length `√(0.36 + 3.24) = √3.6`, so
/// `N·H = (0.6·n_r + 1.8·n_b)/√3.6`; `I = k_a·I_a + [N·L > 0]·(k_d·N·L + k_s·(N·H)²)`. The largest possible value,
/// 0.05 + 0.6 + 0.25 = 0.9 (green), stays below the clamp.
fn blinn_phong(n: DVec3, right: DVec3, back: DVec3) -> [f64; 3] {
    let (nr, nb) = (n.dot(right), n.dot(back));
    let nl = 0.6 * nr + 0.8 * nb;
    if nl <= 0.0 {
        return KA_IA;
    }
    let nh = (0.6 * nr + 1.8 * nb) / 3.6f64.sqrt();
    std::array::from_fn(|c| KA_IA[c] + KD[c] * nl + KS * nh * nh)
}

/// An orthographic camera 5 units tall from `eye` toward `target`, near 1, far 20. For a 5×5 image the pixel
/// centres are 1 world unit apart: column `k` is at `k − 2` along the camera's right, row `j` at `2 − j` along
/// its up (NDC `2(k + ½)/5 − 1 = (2k − 4)/5` times the half width 2.5), and the near plane is 1 unit from the eye.
fn ortho(eye: DVec3, target: DVec3, up: DVec3) -> Camera {
    Camera {
        eye: eye.as_vec3(),
        target: target.as_vec3(),
        up: up.as_vec3(),
        projection: Projection::Orthographic { height: 5.0 },
        near: 1.0,
        far: 20.0,
    }
}

/// What one hand-computed pixel must be.
struct Case {
    what: &'static str,
    shape: Shape,
    camera: Camera,
    /// The camera's right and toward-eye directions (for the lighting).
    right: DVec3,
    back: DVec3,
    pixel: (u32, u32),
    /// The exact normal and depth (world units from the near plane), or `None` for background.
    hit: Option<(DVec3, f64)>,
    /// The expected linear colour, worked out by hand (rounded to 6 digits), for a hit.
    hand: [f64; 3],
}

/// Three pixels per shape whose rays are known in closed form, against values computed by hand.
///
/// "Front" cameras look down −z from `z = 10` (right = +x, back = +z; near plane `z = 9`, so depth = 9 − z);
/// the "top" camera looks down −y from `y = 10` with up = −z (right = +x, back = +y, and row `j` is at
/// `z = j − 2`; near plane `y = 9`, depth = 9 − y). The colours follow [`blinn_phong`]; `N·L`, `(N·H)²` are given
/// per case.
#[test]
fn hand_computed_pixels() {
    let s2 = 2f64.sqrt();
    let front = |cy: f64| {
        ortho(
            DVec3::new(0.0, cy, 10.0),
            DVec3::new(0.0, cy, 0.0),
            DVec3::Y,
        )
    };
    let top = ortho(DVec3::new(0.0, 10.0, 0.0), DVec3::ZERO, DVec3::NEG_Z);
    let (fr, fb) = (DVec3::X, DVec3::Z);
    let (tr, tb) = (DVec3::X, DVec3::Y);
    let miss = |what, shape, camera, right, back, pixel| Case {
        what,
        shape,
        camera,
        right,
        back,
        pixel,
        hit: None,
        hand: [0.0; 3],
    };
    let sphere = Shape::Sphere { radius: 2.0 };
    let ellipsoid = Shape::Ellipsoid { a: 2.0, b: 4.0 };
    let torus = Shape::Torus {
        major: 1.25,
        minor: 0.75,
    };
    let cylinder = Shape::Cylinder {
        radius: 1.5,
        height: 2.0,
    };
    let cone = Shape::Cone {
        radius: 2.0,
        height: 4.0,
    };
    // Torus at (x, z) = (1, 1): ρ = √2, ρ − R = √2 − 1.25 = 0.164214, y = √(0.75² − 0.164214²) = 0.731802.
    let (dr, ty) = {
        let dr = s2 - 1.25;
        (dr, (0.5625 - dr * dr).sqrt())
    };
    let cases = [
        // Sphere r = 2 from the front. Centre pixel: x = y = 0, hits (0, 0, 2), N = +z, depth 9 − 2 = 7;
        // N·L = 0.8, N·H = 1.8/√3.6 so (N·H)² = 0.9: r = 0.1 + 0.5·0.8 + 0.25·0.9 = 0.725, g = 0.05 + 0.48 +
        // 0.225 = 0.755, b = 0.025 + 0.24 + 0.225 = 0.49.
        Case {
            what: "sphere centre",
            shape: sphere,
            camera: front(0.0),
            right: fr,
            back: fb,
            pixel: (2, 2),
            hit: Some((DVec3::Z, 7.0)),
            hand: [0.725, 0.755, 0.49],
        },
        // Pixel (3, 1): x = y = 1, z = √(4 − 2) = √2, N = (1, 1, √2)/2, depth 9 − √2; N·L = 0.3 + 0.8·0.707107 =
        // 0.865685, (N·H)² = (0.3 + 1.8·0.707107)²/3.6 = 0.687132.
        Case {
            what: "sphere off-centre",
            shape: sphere,
            camera: front(0.0),
            right: fr,
            back: fb,
            pixel: (3, 1),
            hit: Some((DVec3::new(1.0, 1.0, s2) / 2.0, 9.0 - s2)),
            hand: [0.704626, 0.741194, 0.456489],
        },
        // Pixel (0, 0): x = −2, y = 2, ρ² = 8 > 4: the ray misses.
        miss("sphere corner", sphere, front(0.0), fr, fb, (0, 0)),
        // Ellipsoid x²/4 + z²/4 + y²/16 = 1 from the front. Centre: (0, 0, 2), N = +z, as the sphere's centre.
        Case {
            what: "ellipsoid centre",
            shape: ellipsoid,
            camera: front(0.0),
            right: fr,
            back: fb,
            pixel: (2, 2),
            hit: Some((DVec3::Z, 7.0)),
            hand: [0.725, 0.755, 0.49],
        },
        // Pixel (2, 1): x = 0, y = 1, z²/4 = 1 − 1/16 so z = √15/2 = 1.936492; the gradient (x/a², y/b², z/a²) =
        // (0, 1/16, √15/8) ∝ (0, 1, 2√15), N = (0, 1, 2√15)/√61; N·L = 0.8·2√15/√61 = 0.793416,
        // (N·H)² = 0.885246.
        Case {
            what: "ellipsoid above centre",
            shape: ellipsoid,
            camera: front(0.0),
            right: fr,
            back: fb,
            pixel: (2, 1),
            hit: Some((
                DVec3::new(0.0, 1.0, 2.0 * 15f64.sqrt()) / 61f64.sqrt(),
                9.0 - 15f64.sqrt() / 2.0,
            )),
            hand: [0.718019, 0.747361, 0.484336],
        },
        // Pixel (4, 0): x = 2, y = 2: x²/4 + y²/16 = 1.25 > 1, a miss.
        miss("ellipsoid corner", ellipsoid, front(0.0), fr, fb, (4, 0)),
        // Torus R = 1.25, r = 0.75 from the top. Centre pixel: the ray runs down the axis through the hole, to the
        // background.
        miss("torus hole", torus, top, tr, tb, (2, 2)),
        // Pixel (3, 2): x = 1, z = 0, ρ = 1, y = √(0.75² − 0.25²) = √0.5; N = (ρ − R, y)/r in the meridian =
        // (−1/3, 2√2/3, 0) (tilted toward the axis), depth 9 − √0.5; N·L = −0.2 + 0.8·0.942809 = 0.554247,
        // (N·H)² = (−0.2 + 1.8·0.942809)²/3.6 = 0.622549.
        Case {
            what: "torus inner slope",
            shape: torus,
            camera: top,
            right: tr,
            back: tb,
            pixel: (3, 2),
            hit: Some((
                DVec3::new(-1.0 / 3.0, 2.0 * s2 / 3.0, 0.0),
                9.0 - 0.5f64.sqrt(),
            )),
            hand: [0.532761, 0.538186, 0.346911],
        },
        // Pixel (3, 3): x = 1, z = 1 (row 3 is z = +1 under up = −z); N = ((ρ − R)·(1, 0, 1)/√2, y)/r =
        // (0.154822, 0.975736, 0.154822), depth 9 − 0.731802; N·L = 0.873482, (N·H)² = 0.949890.
        Case {
            what: "torus outer slope",
            shape: torus,
            camera: top,
            right: tr,
            back: tb,
            pixel: (3, 3),
            hit: Some((DVec3::new(dr / s2, ty, dr / s2) / 0.75, 9.0 - ty)),
            hand: [0.774214, 0.811562, 0.524517],
        },
        // Cylinder r = 1.5, h = 2. From the top, the centre pixel hits the top cap at (0, 2, 0): N = +y = back,
        // depth 9 − 2 = 7, the colour of the sphere's centre.
        Case {
            what: "cylinder top cap",
            shape: cylinder,
            camera: top,
            right: tr,
            back: tb,
            pixel: (2, 2),
            hit: Some((DVec3::Y, 7.0)),
            hand: [0.725, 0.755, 0.49],
        },
        // From the front at mid-height (rows at y = 3 − j), pixel (3, 2): x = 1, y = 1, z = √(2.25 − 1) = √1.25,
        // N = (1, 0, √1.25)/1.5, depth 9 − √1.25; N·L = 0.6·2/3 + 0.8·0.745356 = 0.996285, (N·H)² = 0.842587.
        Case {
            what: "cylinder side",
            shape: cylinder,
            camera: front(1.0),
            right: fr,
            back: fb,
            pixel: (3, 2),
            hit: Some((
                DVec3::new(1.0, 0.0, 1.25f64.sqrt()) / 1.5,
                9.0 - 1.25f64.sqrt(),
            )),
            hand: [0.808789, 0.858418, 0.534532],
        },
        // Pixel (0, 2): x = −2 beside the radius 1.5, a miss.
        miss("cylinder beside", cylinder, front(1.0), fr, fb, (0, 2)),
        // Cone r = 2, h = 4 from the front at y = 2 (rows at y = 4 − j). Pixel (2, 2): y = 2, the side's radius
        // there is 2·(1 − 2/4) = 1, so the hit is (0, 2, 1); the slope normal (h, r)/√(h² + r²) in the meridian
        // = (0, 2, 4)/√20, depth 8; N·L = 0.8·4/√20 = 0.715542, (N·H)² = (1.8·0.894427)²/3.6 = 0.72.
        Case {
            what: "cone side, front",
            shape: cone,
            camera: front(2.0),
            right: fr,
            back: fb,
            pixel: (2, 2),
            hit: Some((DVec3::new(0.0, 2.0, 4.0) / 20f64.sqrt(), 8.0)),
            hand: [0.637771, 0.659325, 0.419663],
        },
        // Pixel (3, 3): x = 1, y = 1, ρ = 1.5, z = √1.25; N = (4·(1, 0, √1.25)/1.5 + (0, 2, 0))/√20, depth
        // 9 − √1.25; N·L = 0.891104, (N·H)² = 0.674069.
        Case {
            what: "cone side, off-centre",
            shape: cone,
            camera: front(2.0),
            right: fr,
            back: fb,
            pixel: (3, 3),
            hit: Some((
                (4.0 * DVec3::new(1.0, 0.0, 1.25f64.sqrt()) / 1.5 + DVec3::new(0.0, 2.0, 0.0))
                    / 20f64.sqrt(),
                9.0 - 1.25f64.sqrt(),
            )),
            hand: [0.714069, 0.75318, 0.460849],
        },
        // Pixel (4, 1): x = 2, y = 3, where the cone's radius is 0.5: a miss.
        miss("cone beside the tip", cone, front(2.0), fr, fb, (4, 1)),
    ];
    let opts = RenderOptions {
        width: 5,
        height: 5,
        background: Vec3::from(BACKGROUND),
        shading: Shading::Phong,
        ..RenderOptions::default()
    };
    for case in &cases {
        let surface = ExactSurface::new(case.shape);
        let lighting = hand_lighting(case.right, case.back);
        let r = render_reference(&surface, &case.camera, &lighting, &opts);
        check_pixel(&r, case, &lighting);
    }

    // A perspective camera on the axis sees the sphere's centre pixel the same way: the ray is −z, the hit
    // (0, 0, 2); the near-plane point is (0, 0, 9), so the depth is again 7.
    let camera = Camera {
        eye: Vec3::new(0.0, 0.0, 10.0),
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y_deg: 30.0 },
        near: 1.0,
        far: 20.0,
    };
    let case = Case {
        what: "sphere centre, perspective",
        camera,
        ..cases.into_iter().next().unwrap()
    };
    let lighting = hand_lighting(case.right, case.back);
    let r = render_reference(
        &ExactSurface::new(case.shape),
        &case.camera,
        &lighting,
        &opts,
    );
    check_pixel(&r, &case, &lighting);

    // The near plane through the sphere's centre (eye at z = 2.5, near 2.5): the centre pixel's ray starts inside
    // the sphere and meets only its back face, which is culled: background, as the rasterizer's near clip and
    // back-face culling leave it.
    let camera = ortho(DVec3::new(0.0, 0.0, 2.5), DVec3::ZERO, DVec3::Y);
    let camera = Camera {
        near: 2.5,
        ..camera
    };
    let r = render_reference(
        &ExactSurface::new(Shape::Sphere { radius: 2.0 }),
        &camera,
        &hand_lighting(fr, fb),
        &opts,
    );
    assert!(
        !r.covered[12],
        "the back face behind a near-plane cut is culled"
    );
    assert_eq!(r.image.get(2, 2), BACKGROUND);
}

/// Checks one pixel of `r` against `case`: a hit's linear colour within 1e-5 of the hand value and of
/// [`blinn_phong`], its 8-bit sRGB level exactly, its depth within 1e-5 and `covered`; a miss is the background
/// exactly with infinite depth.
fn check_pixel(r: &ReferenceImage, case: &Case, lighting: &Lighting) {
    let (px, py) = case.pixel;
    let i = (py * r.image.width + px) as usize;
    let got = r.image.get(px, py);
    let what = case.what;
    match case.hit {
        Some((normal, depth)) => {
            assert!(r.covered[i], "{what}: not covered");
            assert!(
                (normal.length() - 1.0).abs() < 1e-12,
                "{what}: bad test normal"
            );
            let want = blinn_phong(normal, case.right, case.back);
            for c in 0..3 {
                assert!(
                    (want[c] - case.hand[c]).abs() < 1e-6,
                    "{what}: the hand value {:?} disagrees with the formula {want:?}",
                    case.hand
                );
                assert!(
                    (f64::from(got[c]) - want[c]).abs() < 1e-5,
                    "{what}: channel {c}: {got:?} vs {want:?}"
                );
                assert_eq!(
                    srgb8(got[c]),
                    srgb8(want[c] as f32),
                    "{what}: channel {c}: {got:?} vs {want:?}"
                );
            }
            assert!(
                (r.depth[i] - depth).abs() < 1e-5,
                "{what}: depth {} vs {depth}",
                r.depth[i]
            );
            // The shading goes through `Lighting::shade` with the exact normal.
            let shaded = lighting.shade(Vec3::ZERO, normal.as_vec3());
            for c in 0..3 {
                assert!(
                    (got[c] - shaded[c]).abs() < 1e-5,
                    "{what}: {got:?} vs {shaded}"
                );
            }
        }
        None => {
            assert!(!r.covered[i], "{what}: covered");
            assert_eq!(got, BACKGROUND, "{what}");
            assert_eq!(r.depth[i], f64::INFINITY, "{what}");
        }
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Intersection against brute force.
// ---------------------------------------------------------------------------------------------------------------

/// The shapes the randomised tests run on: every kind, a prolate and an oblate ellipsoid, a tall and a flat cone
/// (whose enclosing sphere is its base circle's).
fn test_shapes() -> Vec<Shape> {
    vec![
        Shape::Sphere { radius: 1.3 },
        Shape::Ellipsoid { a: 1.5, b: 0.6 },
        Shape::Ellipsoid { a: 0.5, b: 1.2 },
        Shape::Torus {
            major: 1.0,
            minor: 0.3,
        },
        Shape::Torus {
            major: 0.6,
            minor: 0.45,
        },
        Shape::Cylinder {
            radius: 0.5,
            height: 1.2,
        },
        Shape::Cone {
            radius: 0.6,
            height: 1.1,
        },
        Shape::Cone {
            radius: 1.5,
            height: 0.5,
        },
    ]
}

/// A signed implicit function of the solid, written independently of `revolve::exact`: negative inside, zero on
/// the surface, positive outside (a max of half-spaces for the cylinder and the cone, in the meridian plane).
fn implicit(shape: Shape, p: DVec3) -> f64 {
    let rho = p.x.hypot(p.z);
    match shape {
        Shape::Sphere { radius } => p.length() - radius,
        Shape::Ellipsoid { a, b } => (rho / a).powi(2) + (p.y / b).powi(2) - 1.0,
        Shape::Torus { major, minor } => (rho - major).hypot(p.y) - minor,
        Shape::Cylinder { radius, height } => (rho - radius).max(-p.y).max(p.y - height),
        Shape::Cone { radius, height } => {
            ((rho * height + radius * p.y - radius * height) / height.hypot(radius)).max(-p.y)
        }
    }
}

/// Checks what every hit must satisfy: on the surface to 1e-9 of the size, on the ray, a unit front-facing
/// normal equal to `normal_at` (and to a part's normal by `normal_angle`), `t` in range; nothing NaN.
fn check_hit(surface: &ExactSurface, origin: DVec3, dir: DVec3, t_max: f64, hit: &Hit, what: &str) {
    let size = surface.bounding_sphere().1;
    assert!(
        hit.t.is_finite() && hit.point.is_finite() && hit.normal.is_finite(),
        "{what}: {hit:?}"
    );
    assert!((0.0..=t_max).contains(&hit.t), "{what}: t = {}", hit.t);
    let d = surface.distance(hit.point);
    assert!(
        d < 1e-9 * size,
        "{what}: hit {hit:?} is {d:e} off the surface"
    );
    let on_ray = origin + hit.t * dir;
    let slack = 1e-9 * size + 1e-15 * (origin.length() + (hit.t * dir).length());
    assert!(
        on_ray.distance(hit.point) < slack,
        "{what}: {on_ray} vs {}",
        hit.point
    );
    assert!((hit.normal.length() - 1.0).abs() < 1e-12, "{what}: {hit:?}");
    assert!(hit.normal.dot(dir) < 0.0, "{what}: back face {hit:?}");
    let at = surface.normal_at(hit.point);
    assert!(
        // The chord between unit vectors is the angle to first order (glam's `angle_between` is an `acos`, NaN
        // where rounding puts the dot product above 1).
        at.distance(hit.normal) < 1e-9,
        "{what}: normal {} vs normal_at {at}",
        hit.normal
    );
    assert!(surface.normal_angle(hit.point, hit.normal) < 1e-9, "{what}");
}

/// The first front-facing crossing (outside → inside) of the ray over `[0, t_max]` by marching `steps` equal
/// steps of the signed implicit function, refined by bisection.
fn march(shape: Shape, origin: DVec3, dir: DVec3, t_max: f64, steps: usize) -> Option<f64> {
    let f = |t: f64| implicit(shape, origin + t * dir);
    let dt = t_max / steps as f64;
    let mut prev = f(0.0);
    for k in 1..=steps {
        let t = k as f64 * dt;
        let cur = f(t);
        if prev > 0.0 && cur <= 0.0 {
            let (mut a, mut b) = (t - dt, t);
            for _ in 0..80 {
                let m = 0.5 * (a + b);
                if f(m) > 0.0 {
                    a = m;
                } else {
                    b = m;
                }
            }
            return Some(0.5 * (a + b));
        }
        prev = cur;
    }
    None
}

/// A few hundred random rays per shape (from outside, and from inside the enclosing sphere so that back faces
/// must be skipped), with directions of random length: every hit passes [`check_hit`], and no front-facing root
/// is missed or invented: a march of the implicit function in steps of 5·10⁻⁴ of the size finds its first
/// outside-to-inside crossing at the hit's `t` (within 1e-6 of the size), and finds none where the ray misses.
/// A hit before the march's first crossing is allowed only as a chord thinner than a step that is a real entry
/// (outside just before, inside just after), and only rarely (at most 3 of 300 rays).
#[test]
fn intersect_agrees_with_brute_force() {
    let mut rng = Lcg(0x5eed_1234);
    for shape in test_shapes() {
        let surface = ExactSurface::new(shape);
        let (center, size) = surface.bounding_sphere();
        let (mut hits, mut misses, mut inside, mut thin) = (0, 0, 0, 0);
        for i in 0..300 {
            let origin = if i % 3 == 2 {
                // Inside the solid (rejection sampling in the enclosing ball).
                let mut p = center;
                for _ in 0..10_000 {
                    p = center + rng.unit() * size * rng.next().cbrt();
                    if implicit(shape, p) < 0.0 {
                        break;
                    }
                }
                p
            } else {
                center + rng.unit() * size * 3.0
            };
            let target = center
                + DVec3::new(
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                    rng.range(-1.0, 1.0),
                ) * size;
            let dir = (target - origin).normalize() * rng.range(0.25, 4.0);
            // Far enough to leave the enclosing sphere from any origin used.
            let t_max = 4.5 * size / dir.length();
            let what = format!("{shape:?} ray {i} from {origin} along {dir}");
            let hit = surface.intersect(origin, dir, 0.0, t_max);
            let steps = (4.5 / 5e-4) as usize;
            let marched = march(shape, origin, dir, t_max, steps);
            if implicit(shape, origin) < 0.0 {
                inside += 1;
            }
            // The hit's `t` and `t ± 1e-7·size` along the ray, for the thin-chord check.
            let tol = 1e-6 * size / dir.length();
            match (hit, marched) {
                (Some(hit), m) if m.is_none_or(|t| hit.t < t - tol) => {
                    // A chord thinner than the march's step (a ray clipping a sharp rim, e.g. the flat cone's 18°
                    // wedge): the march stepped over it. It must be a real entry: outside just before the hit,
                    // inside just after.
                    check_hit(&surface, origin, dir, t_max, &hit, &what);
                    let d = 0.1 * tol;
                    assert!(
                        implicit(shape, origin + (hit.t - d) * dir) > 0.0
                            && implicit(shape, origin + (hit.t + d) * dir) < 0.0,
                        "{what}: {hit:?} is no entry (march: {m:?})"
                    );
                    thin += 1;
                    hits += 1;
                }
                (Some(hit), Some(t)) => {
                    check_hit(&surface, origin, dir, t_max, &hit, &what);
                    assert!(
                        (hit.t - t).abs() < tol,
                        "{what}: t = {} but the march crosses at {t}",
                        hit.t
                    );
                    hits += 1;
                }
                (None, None) => misses += 1,
                (None, Some(t)) => panic!("{what}: missed the front face the march crosses at {t}"),
                (Some(_), None) => unreachable!("taken by the thin-chord arm"),
            }
        }
        assert!(
            hits > 60 && misses > 20 && inside >= 95 && thin <= 3,
            "{shape:?}: {hits} hits ({thin} thin chords), {misses} misses, {inside} rays from inside"
        );
    }
}

/// `t_min`/`t_max` bound the hit, the torus's hole lets a ray through to the far side's front face, and
/// degenerate rays give `None`.
#[test]
fn intersect_closed_forms_and_degenerate_rays() {
    let sphere = ExactSurface::new(Shape::Sphere { radius: 1.0 });
    let hit = sphere
        .intersect(
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(0.0, 0.0, -2.0),
            0.0,
            10.0,
        )
        .unwrap();
    // Along (0, 0, −2) from z = 5 the sphere is met at z = 1, t = 2.
    assert!((hit.t - 2.0).abs() < 1e-15, "{hit:?}");
    assert!(hit.point.distance(DVec3::Z) < 1e-15 && hit.normal.distance(DVec3::Z) < 1e-15);
    // The range ends before the sphere, or starts past its front (the back face at z = −1 does not count).
    assert!(
        sphere
            .intersect(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 0.0, 3.9)
            .is_none()
    );
    assert!(
        sphere
            .intersect(DVec3::new(0.0, 0.0, 5.0), DVec3::NEG_Z, 4.1, 100.0)
            .is_none()
    );
    let torus = ExactSurface::new(Shape::Torus {
        major: 1.25,
        minor: 0.75,
    });
    // From the middle of the hole along −z: the inner tube surface at z = −(R − r) = −0.5 faces the hole (normal
    // +z), a front face.
    let hit = torus
        .intersect(DVec3::ZERO, DVec3::NEG_Z, 0.0, 10.0)
        .unwrap();
    assert!((hit.t - 0.5).abs() < 1e-14, "{hit:?}");
    assert!(hit.normal.distance(DVec3::Z) < 1e-12, "{hit:?}");
    // From x = 3 along −x at y = 0: the outer surface at x = 2 (t = 1, a front face). With t_min = 1.5 (inside
    // the tube) the exit at x = 0.5 is a back face and skipped; the next front face is the hole's far side at
    // x = −0.5 (normal +x), t = 3.5.
    let o = DVec3::new(3.0, 0.0, 0.0);
    let first = torus.intersect(o, DVec3::NEG_X, 0.0, 10.0).unwrap();
    assert!((first.t - 1.0).abs() < 1e-14 && first.normal.distance(DVec3::X) < 1e-12);
    let next = torus.intersect(o, DVec3::NEG_X, 1.5, 10.0).unwrap();
    assert!((next.t - 3.5).abs() < 1e-14, "{next:?}");
    assert!(next.normal.distance(DVec3::X) < 1e-12, "{next:?}");
    // Down the axis: nothing.
    assert!(
        torus
            .intersect(DVec3::new(0.0, 5.0, 0.0), DVec3::NEG_Y, 0.0, 10.0)
            .is_none()
    );
    // The cylinder's top cap from above; the cone's apex region from above hits the side.
    let cyl = ExactSurface::new(Shape::Cylinder {
        radius: 0.5,
        height: 1.0,
    });
    let hit = cyl
        .intersect(DVec3::new(0.2, 3.0, 0.1), DVec3::NEG_Y, 0.0, 10.0)
        .unwrap();
    assert_eq!(hit.point, DVec3::new(0.2, 1.0, 0.1));
    assert_eq!(hit.normal, DVec3::Y);
    assert!((hit.t - 2.0).abs() < 1e-15);
    let cone = ExactSurface::new(Shape::Cone {
        radius: 1.0,
        height: 2.0,
    });
    // Straight down at ρ = 0.5: the side is at y = h(1 − ρ/r) = 1, with normal (h, r)/√5 at azimuth +x.
    let hit = cone
        .intersect(DVec3::new(0.5, 3.0, 0.0), DVec3::NEG_Y, 0.0, 10.0)
        .unwrap();
    assert!((hit.point.y - 1.0).abs() < 1e-15, "{hit:?}");
    assert!(
        hit.normal.distance(DVec3::new(2.0, 1.0, 0.0) / 5f64.sqrt()) < 1e-15,
        "{hit:?}"
    );
    // Degenerate rays and ranges.
    for (o, d) in [
        (DVec3::new(0.0, 0.0, 5.0), DVec3::ZERO),
        (DVec3::new(0.0, 0.0, 5.0), DVec3::new(f64::NAN, 0.0, -1.0)),
        (
            DVec3::new(0.0, 0.0, 5.0),
            DVec3::new(0.0, 0.0, f64::NEG_INFINITY),
        ),
        (DVec3::new(f64::INFINITY, 0.0, 5.0), DVec3::NEG_Z),
        (DVec3::new(f64::NAN, 0.0, 5.0), DVec3::NEG_Z),
    ] {
        for shape in test_shapes() {
            assert!(
                ExactSurface::new(shape)
                    .intersect(o, d, 0.0, 10.0)
                    .is_none()
            );
        }
    }
    let o = DVec3::new(0.0, 0.0, 5.0);
    assert!(sphere.intersect(o, DVec3::NEG_Z, 5.0, 1.0).is_none());
    assert!(sphere.intersect(o, DVec3::NEG_Z, f64::NAN, 10.0).is_none());
    // Tiny and huge direction vectors scale t, not the hit.
    for scale in [1e-200, 1e-8, 1e8, 1e200] {
        let hit = sphere
            .intersect(o, DVec3::NEG_Z * scale, 0.0, f64::INFINITY)
            .unwrap();
        assert!(
            (hit.t * scale - 4.0).abs() < 1e-14 * 4.0,
            "{scale}: {hit:?}"
        );
        assert!(hit.point.distance(DVec3::Z) < 1e-15);
    }
    // A shape without a surface is never hit.
    let bad = ExactSurface::new(Shape::Torus {
        major: 0.5,
        minor: 1.0,
    });
    assert!(bad.intersect(o, DVec3::NEG_Z, 0.0, 10.0).is_none());
    assert_eq!(bad.distance(DVec3::ZERO), f64::INFINITY);
}

// ---------------------------------------------------------------------------------------------------------------
// Grazing and far rays.
// ---------------------------------------------------------------------------------------------------------------

/// A random point of `shape`'s surface and its outward normal, from the profile's own parametrisation (SPEC §1:
/// the profile point `(ρ, y)` at angle θ is `(ρ cos θ, y, −ρ sin θ)`).
fn surface_point(shape: Shape, rng: &mut Lcg) -> (DVec3, DVec3) {
    let (m, n): (DVec2, DVec2) = match shape {
        Shape::Sphere { radius } => {
            let t = rng.range(-0.5 * PI, 0.5 * PI);
            let c = DVec2::new(t.cos(), t.sin());
            (radius * c, c)
        }
        Shape::Ellipsoid { a, b } => {
            let t = rng.range(-0.5 * PI, 0.5 * PI);
            (
                DVec2::new(a * t.cos(), b * t.sin()),
                DVec2::new(t.cos() / a, t.sin() / b).normalize(),
            )
        }
        Shape::Torus { major, minor } => {
            let t = rng.range(0.0, TAU);
            let c = DVec2::new(t.cos(), t.sin());
            (DVec2::new(major, 0.0) + minor * c, c)
        }
        Shape::Cylinder { radius, height } => {
            let v = rng.next();
            match (rng.next() * 3.0) as u32 {
                0 => (DVec2::new(radius * v, 0.0), DVec2::NEG_Y),
                1 => (DVec2::new(radius, height * v), DVec2::X),
                _ => (DVec2::new(radius * v, height), DVec2::Y),
            }
        }
        Shape::Cone { radius, height } => {
            let v = rng.next();
            if rng.next() < 0.5 {
                (DVec2::new(radius * v, 0.0), DVec2::NEG_Y)
            } else {
                (
                    DVec2::new(radius * (1.0 - v), height * v),
                    DVec2::new(height, radius).normalize(),
                )
            }
        }
    };
    let th = rng.range(0.0, TAU);
    let at = |v: DVec2| DVec3::new(v.x * th.cos(), v.y, -v.x * th.sin());
    (at(m), at(n).normalize())
}

/// Rays from 10⁶ sizes away aimed at random surface points: where the aimed point faces the ray, the ray hits at
/// or before it (the nearest front face), the hit lies on the surface to 1e-9 relative and passes
/// [`check_hit`]; aimed at a front-facing point seen without occlusion by a convex shape, the hit is that point.
#[test]
fn far_rays_hit_accurately() {
    let mut rng = Lcg(42);
    for shape in test_shapes() {
        let surface = ExactSurface::new(shape);
        let (center, size) = surface.bounding_sphere();
        let convex = !matches!(shape, Shape::Torus { .. });
        let mut tested = 0;
        for i in 0..200 {
            let (target, normal) = surface_point(shape, &mut rng);
            let eye = center + rng.unit() * 1e6 * size;
            let dir = target - eye;
            if normal.dot(dir.normalize()) > -1e-3 {
                continue; // aimed at a back face, or too grazing to say which part it meets first
            }
            tested += 1;
            let what = format!("{shape:?} far ray {i} at {target}");
            for (d, scale) in [(dir, 1.0), (dir.normalize(), dir.length())] {
                let hit = surface
                    .intersect(eye, d, 0.0, 2.0 * scale)
                    .unwrap_or_else(|| panic!("{what}: missed"));
                check_hit(&surface, eye, d, 2.0 * scale, &hit, &what);
                assert!(
                    hit.t <= scale * (1.0 + 1e-12),
                    "{what}: {hit:?} past the target"
                );
                if convex {
                    assert!(hit.point.distance(target) < 1e-6 * size, "{what}: {hit:?}");
                }
            }
        }
        assert!(tested > 40, "{shape:?}: only {tested} rays");
    }
}

/// Rays grazing the torus's tube (outside the outer equator, over the top, inside the hole's rim) at distances
/// ε = 10⁻² … 10⁻⁹ of the size inside the silhouette hit accurately, and the same distance outside miss; no NaN.
#[test]
fn torus_grazing_rays() {
    let (major, minor) = (1.0, 0.3);
    let surface = ExactSurface::new(Shape::Torus { major, minor });
    let size = major + minor;
    for k in 2..=9 {
        let eps = 10f64.powi(-k) * size;
        // (origin, direction) of a ray `offset` inside the silhouette edge, for three edges.
        let rays = |offset: f64| {
            [
                // Along −z beside the outer equator, x = R + r − offset.
                (DVec3::new(major + minor - offset, 0.0, 5.0), DVec3::NEG_Z),
                // Along −z over the top of the tube, y = r − offset.
                (DVec3::new(major, minor - offset, 5.0), DVec3::NEG_Z),
                // Down −y along the hole's rim, ρ = R − r + offset.
                (DVec3::new(major - minor + offset, 5.0, 0.0), DVec3::NEG_Y),
            ]
        };
        for (j, (o, d)) in rays(eps).into_iter().enumerate() {
            let what = format!("graze {j} at ε = {eps:e}");
            let hit = surface
                .intersect(o, d, 0.0, 100.0)
                .unwrap_or_else(|| panic!("{what}: missed"));
            check_hit(&surface, o, d, 100.0, &hit, &what);
        }
        for (j, (o, d)) in rays(-eps).into_iter().enumerate() {
            assert!(
                surface.intersect(o, d, 0.0, 100.0).is_none(),
                "graze {j} outside by {eps:e} hit"
            );
        }
    }
    // The same from 10⁶ away: a ray toward a point just inside the outer equator's silhouette.
    let mut rng = Lcg(7);
    for i in 0..100 {
        let th = rng.range(0.0, TAU);
        let side = DVec3::new(th.cos(), 0.0, -th.sin());
        let along = DVec3::new(th.sin(), 0.0, th.cos());
        let eps = 10f64.powi(-(2 + (i % 6))) * size;
        let target = side * (major + minor - eps);
        let eye = target + along * 1e6;
        let what = format!("far graze {i} at ε = {eps:e}");
        let hit = surface
            .intersect(eye, target - eye, 0.0, 2.0)
            .unwrap_or_else(|| panic!("{what}: missed"));
        check_hit(&surface, eye, target - eye, 2.0, &hit, &what);
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Distances and normal angles.
// ---------------------------------------------------------------------------------------------------------------

/// A random point around the shape: anywhere in a box twice the enclosing sphere, or near the surface.
fn random_point(surface: &ExactSurface, rng: &mut Lcg) -> DVec3 {
    let (center, size) = surface.bounding_sphere();
    if rng.next() < 0.5 {
        center
            + DVec3::new(
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
                rng.range(-2.0, 2.0),
            ) * size
    } else {
        let (p, n) = surface_point(surface.shape(), rng);
        p + n * rng.range(-0.05, 0.05) * size
    }
}

/// Sphere and torus distances equal their closed forms `| |p| − r |` and `| √((ρ − R)² + y²) − r |`.
#[test]
fn distance_matches_closed_forms() {
    let mut rng = Lcg(99);
    let sphere = ExactSurface::new(Shape::Sphere { radius: 1.7 });
    let torus = ExactSurface::new(Shape::Torus {
        major: 1.1,
        minor: 0.4,
    });
    for _ in 0..1000 {
        let p = random_point(&sphere, &mut rng);
        let want = (p.length() - 1.7).abs();
        assert!((sphere.distance(p) - want).abs() < 1e-14, "{p}");
        let p = random_point(&torus, &mut rng);
        let want = ((p.x.hypot(p.z) - 1.1).hypot(p.y) - 0.4).abs();
        assert!((torus.distance(p) - want).abs() < 1e-14, "{p}");
    }
    // The polylines: above the cylinder's top, beside its side, diagonally off a rim, on its axis inside.
    let cyl = ExactSurface::new(Shape::Cylinder {
        radius: 0.5,
        height: 1.0,
    });
    for (p, want) in [
        (DVec3::new(0.1, 1.3, 0.2), 0.3),
        (DVec3::new(0.0, 0.5, -0.9), 0.4),
        (DVec3::new(0.8, 1.4, 0.0), 0.5),
        (DVec3::new(0.0, 0.4, 0.0), 0.4),
    ] {
        assert!((cyl.distance(p) - want).abs() < 1e-15, "{p}");
    }
    // The cone r = 1, h = 2: the axis point at y = 1 is |ρ·h + r·y − r·h|/√(h² + r²) = |0 + 1 − 2|/√5 = 1/√5
    // from the side's line, its foot inside the segment, nearer than the base (1); above the apex the nearest
    // point is the apex itself (the line's foot is past the segment's end).
    let cone = ExactSurface::new(Shape::Cone {
        radius: 1.0,
        height: 2.0,
    });
    assert!((cone.distance(DVec3::new(0.0, 1.0, 0.0)) - 1.0 / 5f64.sqrt()).abs() < 1e-15);
    assert!((cone.distance(DVec3::new(0.0, 2.5, 0.0)) - 0.5).abs() < 1e-15);
}

/// The ellipse distance (Eberly's bisection) against a dense sampling of the curve (20 000 points, the best
/// refined by golden-section search on the curve's parameter), for an oblate and a prolate ellipsoid, at points
/// everywhere: far, near, inside (around the evolute, where the nearest point jumps), and on both axes.
#[test]
fn ellipse_distance_matches_brute_force() {
    let mut rng = Lcg(2024);
    for (a, b) in [(2.0, 0.7), (0.5, 1.5)] {
        let surface = ExactSurface::new(Shape::Ellipsoid { a, b });
        let size: f64 = f64::max(a, b);
        let curve = |t: f64| DVec2::new(a * t.cos(), b * t.sin());
        let brute = |q: DVec2| {
            let n = 20_000;
            let dt = TAU / n as f64;
            let (best, _) = (0..n)
                .map(|k| (k, curve(k as f64 * dt).distance(q)))
                .fold((0, f64::INFINITY), |x, y| if y.1 < x.1 { y } else { x });
            let (mut lo, mut hi) = ((best as f64 - 1.0) * dt, (best as f64 + 1.0) * dt);
            let g = 0.5 * (5f64.sqrt() - 1.0);
            for _ in 0..100 {
                let (m1, m2) = (hi - g * (hi - lo), lo + g * (hi - lo));
                if curve(m1).distance(q) < curve(m2).distance(q) {
                    hi = m2;
                } else {
                    lo = m1;
                }
            }
            curve(0.5 * (lo + hi)).distance(q)
        };
        let mut points: Vec<DVec2> = (0..400)
            .map(|i| {
                let s = if i % 2 == 0 { 3.0 } else { 1.1 };
                DVec2::new(rng.range(0.0, s), rng.range(-s, s)) * size
            })
            .collect();
        points.extend([
            DVec2::ZERO,
            DVec2::new(0.01, 0.0) * size,
            DVec2::new(0.0, 0.01) * size,
            DVec2::new(0.3 * size, 0.0),
            DVec2::new(0.0, 0.3 * size),
            DVec2::new(5.0 * size, 0.0),
            DVec2::new(0.0, -5.0 * size),
            DVec2::new(a, 0.0),
            DVec2::new(0.0, b),
        ]);
        for q in points {
            let th = rng.range(0.0, TAU);
            let p = DVec3::new(q.x * th.cos(), q.y, -q.x * th.sin());
            let got = surface.distance(p);
            let want = brute(q);
            assert!(
                (got - want).abs() < 1e-9 * size,
                "a = {a}, b = {b}, q = {q}: {got} vs brute force {want}"
            );
        }
    }
}

/// `normal_angle` at creases: at a cylinder rim both the side's and the cap's normal give 0 (and the other cap's
/// π/2); just inside the cap, or on the side below the rim, only the part there counts; at the cone's apex every
/// side normal gives 0; with the `_within` variant, an `f32`-rounded rim point still sees both parts.
#[test]
fn normal_angle_at_creases() {
    let (r, h) = (0.8, 1.5);
    let cyl = ExactSurface::new(Shape::Cylinder {
        radius: r,
        height: h,
    });
    let size = cyl.bounding_sphere().1;
    for k in 0..12 {
        let th = k as f64 * TAU / 12.0 + 0.1;
        let radial = DVec3::new(th.cos(), 0.0, -th.sin());
        let rim = |y: f64| DVec3::new(r * th.cos(), y, -r * th.sin());
        for (y, cap, other) in [(h, DVec3::Y, DVec3::NEG_Y), (0.0, DVec3::NEG_Y, DVec3::Y)] {
            let p = rim(y);
            assert!(cyl.normal_angle(p, radial) < 1e-12, "{p}: side");
            assert!(cyl.normal_angle(p, cap) < 1e-12, "{p}: cap");
            assert!((cyl.normal_angle(p, other) - 0.5 * PI).abs() < 1e-12, "{p}");
            // 10⁻⁶ of the size inside the cap, the side no longer passes near.
            let inside = p - radial * 1e-6 * size;
            assert!(cyl.normal_angle(inside, cap) < 1e-12);
            assert!((cyl.normal_angle(inside, radial) - 0.5 * PI).abs() < 1e-9);
            // 10⁻⁶ of the size down the side, the cap no longer does.
            let below = p - cap * 1e-6 * size;
            assert!(cyl.normal_angle(below, radial) < 1e-12);
            assert!((cyl.normal_angle(below, cap) - 0.5 * PI).abs() < 1e-9);
            // f32 rounding moves a rim vertex by ~1e-7 of the size: beyond 1e-9, within 1e-6.
            let p32 = p.as_vec3().as_dvec3();
            for n in [radial, cap] {
                assert!(cyl.normal_angle_within(p32, n, 1e-6 * size) < 1e-6, "{p32}");
            }
        }
    }
    let (r, h) = (0.6, 1.1);
    let cone = ExactSurface::new(Shape::Cone {
        radius: r,
        height: h,
    });
    let apex = DVec3::new(0.0, h, 0.0);
    let slope = h.hypot(r);
    for k in 0..12 {
        let th = k as f64 * TAU / 12.0;
        let side = DVec3::new(h * th.cos(), r, -h * th.sin()) / slope;
        assert!(cone.normal_angle(apex, side) < 1e-12, "apex, azimuth {th}");
        // Halfway down the side only the normal at the point's own azimuth is the side's.
        let mid = DVec3::new(0.5 * r * th.cos(), 0.5 * h, -0.5 * r * th.sin());
        assert!(cone.normal_angle(mid, side) < 1e-12);
        let turned = DVec3::new(h * (th + 0.5).cos(), r, -h * (th + 0.5).sin()) / slope;
        assert!(cone.normal_angle(mid, turned) > 0.1);
        // The base rim: both the side's and the base's normal.
        let rim = DVec3::new(r * th.cos(), 0.0, -r * th.sin());
        assert!(
            cone.normal_angle(rim, side) < 1e-12 && cone.normal_angle(rim, DVec3::NEG_Y) < 1e-12
        );
    }
    // Straight up at the apex is atan(h/r) from every side normal (whose angle to +y is acos(r/√(h²+r²))).
    assert!((cone.normal_angle(apex, DVec3::Y) - (r / slope).acos()).abs() < 1e-12);
    // A smooth shape: the angle to the exact normal, and π for a zero normal.
    let sphere = ExactSurface::new(Shape::Sphere { radius: 2.0 });
    let p = DVec3::new(1.0, 1.0, 2f64.sqrt());
    assert!(sphere.normal_angle(p, p / 2.0) < 1e-15);
    assert!((sphere.normal_angle(p, DVec3::new(-1.0, -1.0, -2f64.sqrt())) - PI).abs() < 1e-12);
    assert_eq!(sphere.normal_angle(p, DVec3::ZERO), PI);
}

// ---------------------------------------------------------------------------------------------------------------
// Threads.
// ---------------------------------------------------------------------------------------------------------------

/// The reference image of every shape (framed by its bounding sphere, a local viewer and the default light rig)
/// is bit-identical whether rendered on 1 or on 3 rayon threads; it covers some pixels and not others, with
/// finite depths exactly where covered and the background elsewhere.
#[test]
fn image_is_independent_of_thread_count() -> Result<(), rayon::ThreadPoolBuildError> {
    let opts = RenderOptions {
        width: 61,
        height: 47,
        background: Vec3::from(BACKGROUND),
        shading: Shading::Phong,
        ..RenderOptions::default()
    };
    for shape in test_shapes() {
        let surface = ExactSurface::new(shape);
        let (center, radius) = surface.bounding_sphere();
        let camera = Camera::framing(
            center.as_vec3(),
            radius as f32,
            Projection::Perspective {
                fov_y_deg: Camera::DEFAULT_FOV_Y_DEG,
            },
        );
        let lighting = Lighting {
            material: Material::default(),
            ambient: Vec3::splat(0.1),
            lights: default_lights(&camera),
            viewer: Viewer::Local(camera.eye),
        };
        let render = |n: usize| -> Result<ReferenceImage, rayon::ThreadPoolBuildError> {
            let pool = rayon::ThreadPoolBuilder::new().num_threads(n).build()?;
            Ok(pool.install(|| render_reference(&surface, &camera, &lighting, &opts)))
        };
        let (one, three) = (render(1)?, render(3)?);
        let bits = |r: &ReferenceImage| -> (Vec<u32>, Vec<u64>) {
            (
                r.image
                    .pixels
                    .iter()
                    .flatten()
                    .map(|c| c.to_bits())
                    .collect(),
                r.depth.iter().map(|d| d.to_bits()).collect(),
            )
        };
        assert_eq!(bits(&one), bits(&three), "{shape:?}");
        assert_eq!(one.covered, three.covered, "{shape:?}");
        let covered = one.covered.iter().filter(|&&c| c).count();
        assert!(
            covered > 100 && covered < one.covered.len() - 100,
            "{shape:?}: {covered} covered"
        );
        for (i, &c) in one.covered.iter().enumerate() {
            assert_eq!(one.depth[i].is_finite(), c, "{shape:?} pixel {i}");
            let px = one.image.pixels[i];
            assert!(px.iter().all(|v| v.is_finite()));
            if !c {
                assert_eq!(px, BACKGROUND);
            }
        }
    }
    Ok(())
}

/// A degenerate camera (eye on the target) and a zero-sized image neither panic nor produce NaN.
#[test]
fn degenerate_cameras_and_sizes() {
    let surface = ExactSurface::new(Shape::Sphere { radius: 1.0 });
    let lighting = hand_lighting(DVec3::X, DVec3::Z);
    let camera = Camera {
        eye: Vec3::ZERO,
        target: Vec3::ZERO,
        up: Vec3::Y,
        projection: Projection::Perspective { fov_y_deg: 35.0 },
        near: 0.1,
        far: 10.0,
    };
    let opts = RenderOptions {
        width: 9,
        height: 7,
        background: Vec3::new(f32::NAN, 0.5, f32::INFINITY),
        shading: Shading::Phong,
        ..RenderOptions::default()
    };
    let r = render_reference(&surface, &camera, &lighting, &opts);
    assert_eq!(r.image.pixels.len(), 63);
    assert!(r.image.pixels.iter().flatten().all(|v| v.is_finite()));
    let empty = render_reference(
        &surface,
        &camera,
        &lighting,
        &RenderOptions { width: 0, ..opts },
    );
    assert!(empty.image.pixels.is_empty() && empty.covered.is_empty() && empty.depth.is_empty());
}
