//! Blinn-Phong (SPEC §5) term by term against hand-computed values, and its degenerate cases.

use glam::Vec3;
use revolve::{HALF_VECTOR_EPSILON, Light, LightKind, Lighting, Material, Viewer, specular_power};

const TOL: f32 = 1e-6;

fn black() -> Material {
    Material {
        emission: Vec3::ZERO,
        ambient: Vec3::ZERO,
        diffuse: Vec3::ZERO,
        specular: Vec3::ZERO,
        shininess: 1.0,
    }
}

fn dir(direction: Vec3, color: Vec3) -> Light {
    Light {
        kind: LightKind::Directional {
            direction: direction.normalize(),
        },
        color,
    }
}

fn point(position: Vec3, attenuation: [f32; 3], color: Vec3) -> Light {
    Light {
        kind: LightKind::Point {
            position,
            attenuation,
        },
        color,
    }
}

fn lighting(material: Material, lights: Vec<Light>, viewer: Viewer) -> Lighting {
    Lighting {
        material,
        ambient: Vec3::ZERO,
        lights,
        viewer,
    }
}

fn close(got: Vec3, want: Vec3, tol: f32) {
    assert!(got.is_finite(), "got non-finite {got}");
    assert!(
        (got - want).abs().max_element() <= tol,
        "got {got}, want {want}"
    );
}

/// The unit vector in the xy-plane at `deg` degrees from +y toward +x.
fn from_y(deg: f32) -> Vec3 {
    let t = deg.to_radians();
    Vec3::new(t.sin(), t.cos(), 0.0)
}

#[test]
fn emission_only_is_independent_of_lights_normal_and_viewer() {
    let mut m = black();
    m.emission = Vec3::new(0.1, 0.2, 0.3);
    let l = lighting(
        m,
        vec![
            dir(Vec3::Y, Vec3::ONE),
            point(Vec3::ONE, [1.0, 0.0, 0.0], Vec3::ONE),
        ],
        Viewer::Distant(Vec3::Y),
    );
    for n in [Vec3::Y, Vec3::NEG_Y, Vec3::X, from_y(33.0)] {
        close(l.shade(Vec3::ZERO, n), m.emission, 0.0);
    }
}

#[test]
fn ambient_only_is_k_a_times_i_a_per_channel() {
    let mut m = black();
    m.ambient = Vec3::new(0.5, 0.25, 1.0);
    let l = Lighting {
        material: m,
        ambient: Vec3::new(0.2, 0.4, 0.1),
        lights: vec![],
        viewer: Viewer::Distant(Vec3::Z),
    };
    close(
        l.shade(Vec3::new(3.0, -1.0, 2.0), Vec3::Z),
        Vec3::new(0.1, 0.1, 0.1),
        TOL,
    );
}

#[test]
fn diffuse_follows_cosine_of_incidence() {
    let mut m = black();
    m.diffuse = Vec3::new(0.8, 0.4, 0.2);
    // (angle between N and L in degrees, cos) computed by hand.
    for (deg, cos) in [
        (0.0, 1.0),
        (60.0, 0.5),
        (45.0, std::f32::consts::FRAC_1_SQRT_2),
        (90.0, 0.0),
        (120.0, 0.0),
    ] {
        let l = lighting(
            m,
            vec![dir(from_y(deg), Vec3::ONE)],
            Viewer::Distant(Vec3::Y),
        );
        close(l.shade(Vec3::ZERO, Vec3::Y), m.diffuse * cos, TOL);
    }
    // Intensity scales per channel.
    let l = lighting(
        m,
        vec![dir(from_y(60.0), Vec3::new(1.0, 0.5, 0.0))],
        Viewer::Distant(Vec3::Y),
    );
    close(l.shade(Vec3::ZERO, Vec3::Y), Vec3::new(0.4, 0.1, 0.0), TOL);
}

#[test]
fn light_behind_surface_gives_only_emission_and_ambient_even_when_n_dot_h_is_positive() {
    let m = Material {
        emission: Vec3::new(0.05, 0.0, 0.0),
        ambient: Vec3::splat(0.5),
        diffuse: Vec3::ONE,
        specular: Vec3::ONE,
        shininess: 1.0,
    };
    let n = Vec3::Y;
    let light = from_y(95.0); // 5° below the tangent plane: N·L < 0
    let v = from_y(-10.0);
    let h = (light + v).normalize();
    assert!(
        n.dot(light) < 0.0 && n.dot(h) > 0.5,
        "the set-up must have N·L < 0 < N·H"
    );
    let base = m.emission + m.ambient * 0.2;
    for lights in [
        vec![dir(light, Vec3::ONE)],
        vec![dir(from_y(90.0), Vec3::ONE)],
    ] {
        let l = Lighting {
            material: m,
            ambient: Vec3::splat(0.2),
            lights,
            viewer: Viewer::Distant(v),
        };
        close(l.shade(Vec3::ZERO, n), base, TOL);
    }
}

#[test]
fn blinn_highlight_uses_the_half_vector() {
    // N = +y, L 60° off N, V = N: L + V = (√3/2, 3/2, 0), |L + V| = √3, H = (1/2, √3/2, 0), N·H = cos 30° = √3/2.
    // With n_s = 2: (√3/2)² = 3/4. k_d = 0.4 gives 0.4·cos 60° = 0.2, k_s = 0.6 gives 0.6·0.75 = 0.45.
    let m = Material {
        diffuse: Vec3::splat(0.4),
        specular: Vec3::splat(0.6),
        shininess: 2.0,
        ..black()
    };
    let l = lighting(
        m,
        vec![dir(from_y(60.0), Vec3::ONE)],
        Viewer::Distant(Vec3::Y),
    );
    close(l.shade(Vec3::ZERO, Vec3::Y), Vec3::splat(0.65), TOL);

    // Specular only, n_s = 10: 0.6 · cos(30°)^10 = 0.6 · 0.75^5.
    let m = Material {
        specular: Vec3::splat(0.6),
        shininess: 10.0,
        ..black()
    };
    let l = lighting(
        m,
        vec![dir(from_y(60.0), Vec3::ONE)],
        Viewer::Distant(Vec3::Y),
    );
    close(
        l.shade(Vec3::ZERO, Vec3::Y),
        Vec3::splat(0.6 * 0.75f32.powi(5)),
        TOL,
    );
}

#[test]
fn light_exactly_behind_viewer_is_finite_with_no_highlight() {
    // L = −V: L + V = 0, so H is undefined; SPEC §5 says the highlight is 0. N·L > 0 keeps the light on.
    let m = Material {
        diffuse: Vec3::splat(0.3),
        specular: Vec3::ONE,
        shininess: 1.0,
        ..black()
    };
    let l = lighting(
        m,
        vec![dir(Vec3::Y, Vec3::ONE)],
        Viewer::Distant(Vec3::NEG_Y),
    );
    close(l.shade(Vec3::ZERO, Vec3::Y), Vec3::splat(0.3), TOL);

    // Nearly opposite: |L + V| around the threshold. Always finite and within k_d + k_s.
    for eps in [1e-9f32, 1e-7, HALF_VECTOR_EPSILON, 1e-5, 1e-3] {
        let v = Vec3::new(eps, -1.0, 0.0).normalize();
        let l = lighting(m, vec![dir(Vec3::Y, Vec3::ONE)], Viewer::Distant(v));
        let c = l.shade(Vec3::ZERO, Vec3::Y);
        assert!(
            c.is_finite() && c.min_element() >= 0.3 - TOL && c.max_element() <= 1.3 + TOL,
            "eps {eps}: {c}"
        );
    }
}

#[test]
fn shininess_zero_one_and_a_million() {
    let setup = |ns: f32, light_deg: f32| {
        let m = Material {
            specular: Vec3::ONE,
            shininess: ns,
            ..black()
        };
        lighting(
            m,
            vec![dir(from_y(light_deg), Vec3::ONE)],
            Viewer::Distant(Vec3::Y),
        )
        .shade(Vec3::ZERO, Vec3::Y)
    };
    // n_s = 0: max(N·H, 0)^0 = 1 wherever the light is in front, whatever the angle.
    for deg in [0.0, 30.0, 89.0] {
        close(setup(0.0, deg), Vec3::ONE, TOL);
    }
    // n_s = 1: the highlight is N·H = cos(angle/2), H halfway between L and V = N.
    for deg in [0.0f32, 60.0, 89.0] {
        close(
            setup(1.0, deg),
            Vec3::splat((deg / 2.0).to_radians().cos()),
            1e-5,
        );
    }
    // n_s = 1e6: full strength where N = H exactly, nothing measurable 0.01 rad away (cos^1e6 ≈ e^-50).
    close(setup(1e6, 0.0), Vec3::ONE, 0.0);
    for deg in [2.0 * 0.01f32.to_degrees(), 1.0, 30.0, 89.0] {
        let c = setup(1e6, deg);
        assert!(
            c.is_finite() && c.max_element() < 1e-6,
            "n_s 1e6 at {deg}°: {c}"
        );
    }
    assert_eq!(specular_power(0.0, 0.0), 1.0);
    assert_eq!(specular_power(-0.5, 3.0), 0.0);
    assert_eq!(specular_power(1.0, 1e6), 1.0);
    assert_eq!(specular_power(0.5, 1e6), 0.0);
    assert_eq!(specular_power(0.5, f32::MAX), 0.0);
}

#[test]
fn point_light_attenuation_is_clamped_inverse_quadratic() {
    let mut m = black();
    m.diffuse = Vec3::ONE;
    // Light straight above the point along N, so N·L = 1 and the result is A · I.
    // (d, [a0, a1, a2], A) by hand: 1/(1 + 0.5·2 + 0.25·4) = 1/3; 1/(0 + 0 + 16) = 1/16;
    // 1/(0.2 + 0.4·0.5) = 1/0.4 → clamped to 1; a0 = 1 only → 1; 1/(0.5 + 0.5·1) = 1 exactly.
    let cases = [
        (2.0, [1.0, 0.5, 0.25], 1.0 / 3.0),
        (4.0, [0.0, 0.0, 1.0], 1.0 / 16.0),
        (0.5, [0.2, 0.4, 0.0], 1.0),
        (10.0, [1.0, 0.0, 0.0], 1.0),
        (1.0, [0.5, 0.5, 0.0], 1.0),
        (3.0, [0.0, 1.0, 0.0], 1.0 / 3.0),
    ];
    let p = Vec3::new(1.0, 2.0, 3.0);
    for (d, att, a) in cases {
        let l = lighting(
            m,
            vec![point(p + Vec3::Y * d, att, Vec3::splat(0.9))],
            Viewer::Distant(Vec3::Y),
        );
        close(l.shade(p, Vec3::Y), Vec3::splat(0.9 * a), 1e-6);
    }
    // Off-axis: L = normalize(p_light − p), so the diffuse cosine enters too: light at (d sin 60°, d cos 60°).
    let d = 2.0;
    let l = lighting(
        m,
        vec![point(p + from_y(60.0) * d, [0.0, 0.0, 1.0], Vec3::ONE)],
        Viewer::Distant(Vec3::Y),
    );
    close(l.shade(p, Vec3::Y), Vec3::splat(0.5 / 4.0), 1e-6);
}

#[test]
fn local_viewer_changes_the_highlight_by_the_hand_computed_amount() {
    // N = L = +z at p = (1, 0, 0). Distant V = +z: H = N, highlight = k_s. Local eye at (0, 0, 1):
    // V = normalize(−1, 0, 1), H = normalize(L + V) at 22.5° from +z, so with n_s = 1 the highlight is cos 22.5°.
    let m = Material {
        specular: Vec3::ONE,
        shininess: 1.0,
        ..black()
    };
    let p = Vec3::X;
    let distant = lighting(m, vec![dir(Vec3::Z, Vec3::ONE)], Viewer::Distant(Vec3::Z));
    let local = lighting(m, vec![dir(Vec3::Z, Vec3::ONE)], Viewer::Local(Vec3::Z));
    close(distant.shade(p, Vec3::Z), Vec3::ONE, TOL);
    close(
        local.shade(p, Vec3::Z),
        Vec3::splat(22.5f32.to_radians().cos()),
        1e-6,
    );
    // At the point right under the eye they agree.
    close(
        local.shade(Vec3::ZERO, Vec3::Z),
        distant.shade(Vec3::ZERO, Vec3::Z),
        TOL,
    );
}

#[test]
fn lights_add_up() {
    let m = Material {
        emission: Vec3::splat(0.01),
        ambient: Vec3::splat(0.5),
        diffuse: Vec3::new(0.6, 0.5, 0.4),
        specular: Vec3::splat(0.3),
        shininess: 20.0,
    };
    let lights = vec![
        dir(Vec3::new(0.3, 1.0, 0.2), Vec3::new(0.7, 0.6, 0.5)),
        dir(Vec3::new(-1.0, 0.5, 0.5), Vec3::splat(0.3)),
        point(Vec3::new(0.5, 2.0, 1.0), [1.0, 0.2, 0.1], Vec3::ONE),
        dir(Vec3::NEG_Y, Vec3::ONE), // behind: adds nothing
    ];
    let viewer = Viewer::Local(Vec3::new(0.0, 1.0, 4.0));
    let (p, n) = (
        Vec3::new(0.1, 0.2, 0.3),
        Vec3::new(0.2, 1.0, 0.4).normalize(),
    );
    let ambient = Vec3::splat(0.1);
    let all = Lighting {
        material: m,
        ambient,
        lights: lights.clone(),
        viewer,
    }
    .shade(p, n);
    let base = Lighting {
        material: m,
        ambient,
        lights: vec![],
        viewer,
    }
    .shade(p, n);
    let mut sum = base;
    for light in lights {
        sum += Lighting {
            material: m,
            ambient,
            lights: vec![light],
            viewer,
        }
        .shade(p, n)
            - base;
    }
    close(all, sum, 1e-6);
    assert!(all.max_element() > base.max_element() + 0.1);

    // By hand: two lights along N of intensity 0.25 and 0.75 give k_d · 1.
    let m = Material {
        diffuse: Vec3::splat(0.8),
        ..black()
    };
    let l = lighting(
        m,
        vec![
            dir(Vec3::Y, Vec3::splat(0.25)),
            dir(Vec3::Y, Vec3::splat(0.75)),
        ],
        Viewer::Distant(Vec3::Y),
    );
    close(l.shade(Vec3::ZERO, Vec3::Y), Vec3::splat(0.8), TOL);
}

/// Documented behaviour of the degenerate inputs: a zero normal lights nothing (every N·L is 0, so every B_j is
/// 0) and leaves emission + ambient; a point light exactly at the shaded point has no direction (L = 0) and adds
/// nothing; a local viewer exactly at the point has V = 0, so H = L and the highlight is max(N·L, 0)^n_s.
#[test]
fn degenerate_normal_light_and_viewer_positions_stay_finite() {
    let m = Material {
        emission: Vec3::splat(0.02),
        ambient: Vec3::splat(0.5),
        diffuse: Vec3::splat(0.5),
        specular: Vec3::splat(0.5),
        shininess: 8.0,
    };
    let ambient = Vec3::splat(0.2);
    let base = m.emission + m.ambient * ambient;
    let p = Vec3::new(1.0, 1.0, 1.0);
    let lights = vec![
        dir(Vec3::Y, Vec3::ONE),
        point(p + Vec3::Y, [1.0, 0.0, 0.0], Vec3::ONE),
    ];

    let l = Lighting {
        material: m,
        ambient,
        lights: lights.clone(),
        viewer: Viewer::Distant(Vec3::Y),
    };
    close(l.shade(p, Vec3::ZERO), base, TOL);

    let at_point = Lighting {
        material: m,
        ambient,
        lights: vec![point(p, [1.0, 0.0, 0.0], Vec3::ONE)],
        viewer: Viewer::Local(Vec3::Z * 5.0),
    };
    close(at_point.shade(p, Vec3::Y), base, TOL);

    // Viewer at the point, light along N: H = L = N, highlight full.
    let eye_at_p = Lighting {
        material: m,
        ambient,
        lights: vec![dir(Vec3::Y, Vec3::ONE)],
        viewer: Viewer::Local(p),
    };
    close(
        eye_at_p.shade(p, Vec3::Y),
        base + m.diffuse + m.specular,
        TOL,
    );
    // Viewer at the point, light 60° off N: highlight (cos 60°)^8.
    let eye_at_p = Lighting {
        material: m,
        ambient,
        lights: vec![dir(from_y(60.0), Vec3::ONE)],
        viewer: Viewer::Local(p),
    };
    close(
        eye_at_p.shade(p, Vec3::Y),
        base + m.diffuse * 0.5 + m.specular * 0.5f32.powi(8),
        TOL,
    );
}

#[test]
fn sweep_of_directions_and_exponents_is_finite_and_bounded() {
    // Upper bound: k_e + k_a I_a + Σ I_j (k_d + k_s), since A_j, cosines and powers are all in [0, 1].
    let m = Material::default();
    let lights = vec![
        dir(Vec3::new(1.0, 2.0, 3.0), Vec3::ONE),
        point(Vec3::new(0.0, 0.5, 0.0), [0.0, 0.0, 1.0], Vec3::ONE),
        point(Vec3::new(2.0, 0.0, 0.0), [1.0, 0.0, 0.0], Vec3::splat(0.5)),
    ];
    let bound = m.emission + m.ambient * 0.1 + (m.diffuse + m.specular) * 2.5;
    let mut k = 0u32;
    for ns in [0.0, 1e-3, 1.0, 60.0, 1e4, 1e6, f32::MAX] {
        for viewer in [
            Viewer::Distant(Vec3::Z),
            Viewer::Local(Vec3::new(0.0, 0.0, 3.0)),
            Viewer::Local(Vec3::ZERO),
        ] {
            let l = Lighting {
                material: Material { shininess: ns, ..m },
                ambient: Vec3::splat(0.1),
                lights: lights.clone(),
                viewer,
            };
            for i in 0..200 {
                // Deterministic spread of normals over the sphere (golden-angle spiral) and points near the lights.
                let z = 1.0 - 2.0 * (i as f32 + 0.5) / 200.0;
                let phi = i as f32 * 2.399_963;
                let r = (1.0 - z * z).sqrt();
                let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
                let p = [Vec3::ZERO, Vec3::new(0.0, 0.5, 0.0), n * 0.5][i % 3];
                let c = l.shade(p, n);
                assert!(
                    c.is_finite() && c.min_element() >= 0.0,
                    "ns {ns}, n {n}, p {p}: {c}"
                );
                assert!(
                    c.cmple(bound + TOL).all(),
                    "ns {ns}, n {n}, p {p}: {c} above {bound}"
                );
                k += 1;
            }
        }
    }
    assert_eq!(k, 7 * 3 * 200);
}
