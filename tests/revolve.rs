//! Revolution: structural guarantees of SPEC §2–4 on analytic shapes and hand-made profiles, across option
//! combinations, plus each special rule (poles, apexes, seams, creases, caps, cut faces) by name.

mod common;
use common::sound;

use glam::DVec2;
use revolve::{Estimator, Profile, RevolveOptions, Shape, revolve};

fn goblet() -> Profile {
    // Non-convex solid: foot, thin stem, cup with a wall, back down inside to the axis.
    Profile::parse(
        "0 0\n0.4 0\n0.4 0.05\n0.08 0.1\n0.06 0.5\n0.1 0.6\n0.45 0.8\n0.5 1.2\n0.45 1.2\n0.4 0.85\n0.1 0.68\n0 0.66\n",
    )
    .unwrap()
}

fn all_shapes() -> Vec<(String, Profile)> {
    let mut v: Vec<(String, Profile)> = [
        Shape::Sphere { radius: 1.0 },
        Shape::Ellipsoid { a: 1.0, b: 0.4 },
        Shape::Torus {
            major: 1.0,
            minor: 0.3,
        },
        Shape::Cylinder {
            radius: 0.5,
            height: 1.0,
        },
        Shape::Cone {
            radius: 0.5,
            height: 1.0,
        },
    ]
    .iter()
    .map(|s| (format!("{s:?}"), s.profile(24)))
    .collect();
    v.push(("goblet".into(), goblet()));
    v.push((
        "lampshade".into(),
        Profile::parse("0.5 0\n0.45 0.2\n0.3 0.5\n").unwrap(),
    ));
    v.push((
        "bowl".into(),
        Profile::parse("0 0\n0.3 0.02\n0.5 0.1\n0.6 0.3\n0.62 0.4\n").unwrap(),
    ));
    v
}

#[test]
fn every_shape_and_option_combination_is_sound() {
    for (name, prof) in all_shapes() {
        for segments in [3, 4, 17, 64] {
            for uvs in [true, false] {
                for caps in [false, true] {
                    for sweep in [360.0, 90.0, 1.0, 359.999] {
                        for est in [Estimator::Forward, Estimator::Central, Estimator::Weighted] {
                            let o = RevolveOptions::default()
                                .with_segments(segments)
                                .with_uvs(uvs)
                                .with_caps(caps)
                                .with_sweep(sweep)
                                .with_estimator(est);
                            let (mesh, rep) = revolve(&prof, &o).unwrap();
                            let what = format!(
                                "{name} S={segments} uvs={uvs} caps={caps} sweep={sweep} {est}"
                            );
                            sound(&mesh, &what);
                            assert_eq!(rep.degenerate_dropped, 0, "{what}");
                            assert_eq!(mesh.has_uvs(), uvs, "{what}");
                        }
                    }
                }
            }
        }
    }
}

#[test]
fn solids_are_closed_manifolds_with_positive_volume() {
    for (name, prof) in all_shapes() {
        for sweep in [360.0, 120.0] {
            let (mesh, rep) = revolve(&prof, &RevolveOptions::default().with_sweep(sweep)).unwrap();
            let expect_closed = !matches!(name.as_str(), "lampshade" | "bowl");
            assert_eq!(mesh.closed, expect_closed, "{name}");
            assert_eq!(rep.cut_faces, expect_closed && sweep < 360.0, "{name}");
            if mesh.closed {
                mesh.check_closed_manifold()
                    .unwrap_or_else(|e| panic!("{name} sweep {sweep}: {e}"));
                assert!(mesh.signed_volume() > 0.0);
            }
        }
    }
}

#[test]
fn sphere_volume_converges_to_four_thirds_pi() {
    let prof = Shape::Sphere { radius: 1.0 }.profile(200);
    let (mesh, _) = revolve(&prof, &RevolveOptions::default().with_segments(400)).unwrap();
    let exact = 4.0 / 3.0 * std::f64::consts::PI;
    assert!(
        (mesh.signed_volume() - exact).abs() / exact < 1e-3,
        "{}",
        mesh.signed_volume()
    );
}

#[test]
fn capped_lampshade_is_a_closed_solid() {
    let prof = Profile::parse("0.5 0\n0.45 0.2\n0.3 0.5\n").unwrap();
    for sweep in [360.0, 90.0] {
        let (mesh, rep) = revolve(
            &prof,
            &RevolveOptions::default().with_caps(true).with_sweep(sweep),
        )
        .unwrap();
        assert_eq!(rep.caps, 2);
        assert!(mesh.closed);
        mesh.check_closed_manifold().unwrap();
        assert!(mesh.signed_volume() > 0.0);
    }
}

#[test]
fn seam_columns_are_bitwise_identical() {
    let prof = Shape::Torus {
        major: 1.0,
        minor: 0.3,
    }
    .profile(16);
    for start in [0.0, 17.3, -200.0] {
        let s = 7;
        let (mesh, _) = revolve(
            &prof,
            &RevolveOptions::default().with_segments(s).with_start(start),
        )
        .unwrap();
        // Each ring column has s+1 vertices with UVs; the last copies the first.
        let ring = s as usize + 1;
        assert_eq!(mesh.vertex_count() % ring, 0);
        for r in 0..mesh.vertex_count() / ring {
            let (a, b) = (r * ring, r * ring + s as usize);
            assert_eq!(
                mesh.positions[a].map(f32::to_bits),
                mesh.positions[b].map(f32::to_bits)
            );
            assert_eq!(
                mesh.normals[a].map(f32::to_bits),
                mesh.normals[b].map(f32::to_bits)
            );
            assert_eq!(mesh.uvs[a][0], 0.0);
            assert_eq!(mesh.uvs[b][0], 1.0);
        }
    }
}

#[test]
fn without_uvs_a_full_sweep_shares_the_seam_and_is_watertight() {
    let prof = Shape::Sphere { radius: 1.0 }.profile(10);
    let (mesh, _) = revolve(
        &prof,
        &RevolveOptions::default().with_segments(12).with_uvs(false),
    )
    .unwrap();
    // 8 interior rings of 12 plus one vertex per smooth pole: no duplicates at all.
    assert_eq!(mesh.vertex_count(), 8 * 12 + 2);
    let weld = mesh.weld_by_position();
    assert!(
        weld.iter().enumerate().all(|(i, &w)| w as usize == i),
        "no two vertices share a position"
    );
    mesh.check_closed_manifold().unwrap();
}

#[test]
fn smooth_poles_are_one_fan_with_exact_axis_normals() {
    let prof = Shape::Sphere { radius: 2.0 }.profile(9);
    let s = 16;
    let (mesh, rep) = revolve(&prof, &RevolveOptions::default().with_segments(s)).unwrap();
    assert_eq!(rep.poles, 2);
    assert_eq!(rep.apexes, 0);
    // 7 interior rings: 2 triangles per segment per band between them, 1 per segment at each pole.
    assert_eq!(mesh.triangle_count(), (2 * 6 + 2) * s as usize);
    let poles: Vec<usize> = (0..mesh.vertex_count())
        .filter(|&i| mesh.positions[i][0] == 0.0 && mesh.positions[i][2] == 0.0)
        .collect();
    assert_eq!(
        poles.len(),
        2 * s as usize,
        "one pole vertex per wedge with UVs"
    );
    for i in poles {
        let n = mesh.normals[i];
        assert_eq!([n[0], n[2]], [0.0, 0.0]);
        assert_eq!(n[1].abs(), 1.0);
        assert_eq!(n[1].signum(), mesh.positions[i][1].signum());
    }
}

#[test]
fn cone_apex_gets_one_vertex_per_wedge_with_the_side_normal() {
    let (r, h) = (0.5, 1.0);
    let prof = Shape::Cone {
        radius: r,
        height: h,
    }
    .profile(12);
    let s = 8;
    let (mesh, rep) = revolve(
        &prof,
        &RevolveOptions::default()
            .with_segments(s)
            .with_estimator(Estimator::Analytic),
    )
    .unwrap();
    assert_eq!(rep.apexes, 1);
    assert_eq!(rep.poles, 1);
    assert_eq!(rep.creases, 1, "the base rim");
    let tip: Vec<usize> = (0..mesh.vertex_count())
        .filter(|&i| mesh.positions[i] == [0.0, h as f32, 0.0])
        .collect();
    assert_eq!(tip.len(), s as usize);
    // Exact side normal of the cone: in-plane (h, r)/|(h, r)|, rotated to the wedge's middle angle.
    let side = DVec2::new(h, r).normalize();
    for (j, &i) in tip.iter().enumerate() {
        let t = (j as f64 + 0.5) * std::f64::consts::TAU / s as f64;
        let want = [side.x * t.cos(), side.y, -side.x * t.sin()];
        for k in 0..3 {
            assert!(
                (f64::from(mesh.normals[i][k]) - want[k]).abs() < 1e-6,
                "wedge {j}: {:?} vs {want:?}",
                mesh.normals[i]
            );
        }
    }
    sound(&mesh, "cone");
}

#[test]
fn creases_split_sharp_rims_and_crease_180_never_splits() {
    let prof = Shape::Cylinder {
        radius: 0.5,
        height: 1.0,
    }
    .profile(20);
    let (_, rep) = revolve(&prof, &RevolveOptions::default()).unwrap();
    assert_eq!(rep.creases, 2);
    let (_, rep) = revolve(&prof, &RevolveOptions::default().with_crease(180.0)).unwrap();
    assert_eq!(rep.creases, 0);
    // A crease splits into two vertices with the flat normals of their own segments.
    let p = Profile::parse("0 0\n1 0\n1 1\n0 1\n").unwrap();
    let (mesh, _) = revolve(
        &p,
        &RevolveOptions::default().with_segments(4).with_uvs(false),
    )
    .unwrap();
    let at_rim: Vec<[f32; 3]> = (0..mesh.vertex_count())
        .filter(|&i| mesh.positions[i] == [1.0, 0.0, 0.0])
        .map(|i| mesh.normals[i])
        .collect();
    assert_eq!(at_rim.len(), 2);
    assert!(
        at_rim.contains(&[0.0, -1.0, 0.0]) && at_rim.contains(&[1.0, 0.0, 0.0]),
        "{at_rim:?}"
    );
}

#[test]
fn clockwise_solid_is_reversed_and_reported() {
    let p = Profile::parse("0 1\n1 0.5\n0 0\n").unwrap();
    let (mesh, rep) = revolve(&p, &RevolveOptions::default()).unwrap();
    assert!(rep.reversed);
    assert!(rep.to_string().contains("reversed"));
    assert!(mesh.signed_volume() > 0.0);
    sound(&mesh, "reversed");
}

#[test]
fn flip_reverses_open_profiles_and_is_ignored_for_solids() {
    let open = Profile::parse("1 0\n1 1\n").unwrap();
    let (a, _) = revolve(&open, &RevolveOptions::default().with_segments(4)).unwrap();
    let (b, rep) = revolve(
        &open,
        &RevolveOptions::default().with_segments(4).with_flip(true),
    )
    .unwrap();
    assert!(rep.flipped);
    // Unflipped normals point away from the axis, flipped toward it.
    assert!(a.normals[0][0] > 0.9 && b.normals[0][0] < -0.9);
    sound(&b, "flipped");
    let (_, rep) = revolve(
        &Shape::Sphere { radius: 1.0 }.profile(8),
        &RevolveOptions::default().with_flip(true),
    )
    .unwrap();
    assert!(rep.flip_ignored && !rep.flipped);
}

#[test]
fn goblet_cut_faces_triangulate_the_non_convex_region() {
    let (mesh, rep) = revolve(&goblet(), &RevolveOptions::default().with_sweep(90.0)).unwrap();
    assert!(rep.cut_faces);
    mesh.check_closed_manifold().unwrap();
    // The start cut face lies in the plane z = 0 (θ0 = 0): its area equals the polygon's, so no triangle
    // outside the non-convex region was kept and none is missing.
    let poly: Vec<DVec2> = goblet().points().to_vec();
    let area = common::signed_area(&poly);
    let flat: f64 = (0..mesh.triangle_count())
        .filter(|&t| {
            mesh.triangle(t).iter().all(|&i| {
                mesh.positions[i as usize][2] == 0.0 && mesh.normals[i as usize] == [0.0, 0.0, 1.0]
            })
        })
        .map(|t| 0.5 * mesh.face_cross(t)[2])
        .sum();
    assert!(
        (flat - area).abs() < 1e-6 * area,
        "cut area {flat} vs {area}"
    );
}

#[test]
fn analytic_needs_an_analytic_profile() {
    let e = revolve(
        &goblet(),
        &RevolveOptions::default().with_estimator(Estimator::Analytic),
    )
    .unwrap_err();
    assert!(e.to_string().contains("analytic"), "{e}");
}

#[test]
fn bad_options_are_errors_naming_the_value() {
    let p = goblet();
    for (o, word) in [
        (RevolveOptions::default().with_segments(2), "segments = 2"),
        (RevolveOptions::default().with_sweep(0.0), "sweep = 0"),
        (RevolveOptions::default().with_sweep(361.0), "sweep = 361"),
        (
            RevolveOptions::default().with_sweep(f64::NAN),
            "sweep = NaN",
        ),
        (RevolveOptions::default().with_crease(-1.0), "crease = -1"),
        (
            RevolveOptions::default().with_merge_tolerance(0.5),
            "merge tolerance = 0.5",
        ),
    ] {
        let e = revolve(&p, &o).unwrap_err().to_string();
        assert!(e.contains(word), "{e}");
    }
}

#[test]
fn uv_v_is_arc_length_fraction() {
    let p = Profile::parse("1 0\n1 1\n1 3\n").unwrap();
    let (mesh, _) = revolve(&p, &RevolveOptions::default().with_segments(3)).unwrap();
    let vs: Vec<f32> = (0..3).map(|r| mesh.uvs[r * 4][1]).collect();
    assert_eq!(vs, [0.0, 1.0 / 3.0, 1.0]);
}
