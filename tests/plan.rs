//! The frame plan (`raster::plan`): a test matrix of scenes — specular, point light, attenuation, local viewer,
//! orthographic camera, open (two-sided) mesh, each on and off — in every mode. The planned frame equals the
//! general path that simulates every effect one point at a time (within one 8-bit step, the bound
//! `PreparedLighting` keeps to `Lighting::shade`), and every lane width this CPU runs gives the same image
//! bit for bit. Lights that cannot change a pixel are dropped, and dropping them changes no bit.

mod common;
use common::image_bits;

use glam::Vec3;
use revolve::raster::{self, FramePlan, Interpolate, LaneChoice, Lanes, Resolve};
use revolve::{
    Camera, Light, LightKind, Lighting, Mesh, Profile, Projection, RenderOptions, RevolveOptions,
    Scene, Shading, Shape, Viewer, render, render_with, revolve,
};

/// A closed vase-like solid and an open bowl (a surface seen from both sides).
fn meshes() -> Vec<(&'static str, Mesh)> {
    let closed = revolve(
        &Shape::parse("torus").unwrap().profile(24),
        &RevolveOptions::default().with_segments(40),
    )
    .unwrap()
    .0;
    let bowl = Profile::new(
        (0..16)
            .map(|i| {
                let t = i as f64 / 15.0 * 1.4;
                glam::DVec2::new(t.sin() + 0.05, -t.cos())
            })
            .collect(),
        false,
    )
    .unwrap();
    let open = revolve(&bowl, &RevolveOptions::default().with_segments(32))
        .unwrap()
        .0;
    assert!(closed.closed && !open.closed);
    vec![("closed torus", closed), ("open bowl", open)]
}

/// The scene variations: each turns one effect on (or off) against the default rig.
fn scenes(camera: &Camera) -> Vec<(&'static str, Lighting)> {
    let rig = Scene::default().lighting(camera);
    let mut out = vec![("default rig", rig.clone())];
    let mut matte = rig.clone();
    matte.material.specular = Vec3::ZERO;
    out.push(("no specular", matte));
    let point = |attenuation| Light {
        kind: LightKind::Point {
            position: camera.eye + Vec3::new(1.0, 2.0, 0.5),
            attenuation,
        },
        color: Vec3::splat(0.9),
    };
    let mut pl = rig.clone();
    pl.lights.push(point([1.0, 0.0, 0.0]));
    out.push(("point light", pl));
    let mut att = rig.clone();
    att.lights.push(point([0.2, 0.3, 0.1]));
    out.push(("attenuated point light", att));
    let mut local = rig.clone();
    local.viewer = Viewer::Local(camera.eye);
    out.push(("local viewer", local));
    let mut dark = rig.clone();
    dark.lights.push(Light {
        kind: LightKind::Directional { direction: Vec3::Y },
        color: Vec3::ZERO,
    });
    out.push(("a light of colour 0", dark));
    out
}

fn cameras(mesh: &Mesh) -> Vec<(&'static str, Camera)> {
    let scene = Scene::default();
    let (persp, _, _) = scene.resolve_mesh(mesh);
    let ortho = Camera {
        projection: Projection::Orthographic { height: 3.5 },
        ..persp
    };
    vec![("perspective", persp), ("orthographic", ortho)]
}

fn opts(shading: Shading, lanes: LaneChoice, general: bool) -> RenderOptions {
    RenderOptions {
        width: 72,
        height: 64,
        shading,
        lanes,
        general,
        ..RenderOptions::default()
    }
}

#[test]
fn every_lane_width_gives_the_same_image_bit_for_bit() {
    let widths = Lanes::supported();
    assert!(widths.contains(&Lanes::Scalar) && widths.contains(&Lanes::Four));
    let mut frames = 0;
    for (mesh_name, mesh) in meshes() {
        for (cam_name, camera) in cameras(&mesh) {
            for (scene_name, lighting) in scenes(&camera) {
                for mode in Shading::ALL {
                    let what = format!("{mesh_name}, {cam_name}, {scene_name}, {mode}");
                    let widest = render(
                        &mesh,
                        &camera,
                        &lighting,
                        &opts(mode, LaneChoice::Force(Lanes::cpu()), false),
                    );
                    assert!(widest.1.shaded_pixels > 300, "{what}: {:?}", widest.1);
                    for &w in &widths {
                        let got = render(
                            &mesh,
                            &camera,
                            &lighting,
                            &opts(mode, LaneChoice::Force(w), false),
                        );
                        assert_eq!(got.1, widest.1, "{what} at {w}");
                        assert!(
                            image_bits(&got.0) == image_bits(&widest.0),
                            "{what}: {w} differs from {}",
                            Lanes::cpu()
                        );
                        frames += 1;
                    }
                }
            }
        }
    }
    assert!(frames >= 2 * 2 * 6 * 3 * 2);
}

#[test]
fn the_planned_frame_equals_the_general_path_within_one_8_bit_step() {
    for (mesh_name, mesh) in meshes() {
        for (cam_name, camera) in cameras(&mesh) {
            for (scene_name, lighting) in scenes(&camera) {
                for mode in Shading::ALL {
                    let what = format!("{mesh_name}, {cam_name}, {scene_name}, {mode}");
                    let planned = render(
                        &mesh,
                        &camera,
                        &lighting,
                        &opts(mode, LaneChoice::Auto, false),
                    );
                    let general = render(
                        &mesh,
                        &camera,
                        &lighting,
                        &opts(mode, LaneChoice::Auto, true),
                    );
                    assert_eq!(planned.1, general.1, "{what}");
                    let (a, b) = (planned.0.to_rgb8(false), general.0.to_rgb8(false));
                    let worst = a.iter().zip(&b).map(|(x, y)| x.abs_diff(*y)).max().unwrap();
                    assert!(worst <= 1, "{what}: {worst} steps apart");
                }
            }
        }
    }
}

#[test]
fn the_plan_skips_what_the_scene_does_not_call_for() {
    let (_, mesh) = meshes().remove(0);
    let (_, camera) = cameras(&mesh).remove(0);
    let plan = |lighting: &Lighting, mode| {
        raster::plan_frame(
            &mesh,
            &camera,
            lighting,
            &opts(mode, LaneChoice::Auto, false),
        )
    };
    let scenes = scenes(&camera);
    let find = |name: &str| &scenes.iter().find(|s| s.0 == name).unwrap().1;
    let effect = |p: &FramePlan, name: &str| {
        p.effects
            .iter()
            .find(|e| e.name == name)
            .unwrap_or_else(|| panic!("no effect {name} in\n{p}"))
            .clone()
    };

    let rig = plan(find("default rig"), Shading::Phong);
    assert_eq!(rig.interpolate, Interpolate::NormalPlanes, "{rig}");
    assert_eq!(rig.resolve, Resolve::PhongNormals);
    assert!(!effect(&rig, "surface positions").on);
    assert!(effect(&rig, "specular").on);
    let text = rig.to_string();
    assert!(
        text.contains("resolve:") && text.contains("Phong from normal planes"),
        "{text}"
    );
    assert!(
        text.contains("distant viewer, directional lights only"),
        "{text}"
    );

    let matte = plan(find("no specular"), Shading::Phong);
    let spec = effect(&matte, "specular");
    assert!(!spec.on && spec.why == "k_s = 0", "{matte}");
    assert!(
        matte
            .to_string()
            .contains("specular:          skipped (k_s = 0)"),
        "{matte}"
    );

    for name in ["point light", "local viewer"] {
        let p = plan(find(name), Shading::Phong);
        assert_eq!(
            p.interpolate,
            Interpolate::NormalsAndPositions,
            "{name}: {p}"
        );
        assert_eq!(p.resolve, Resolve::PhongSurface);
        assert!(effect(&p, "surface positions").on);
        // Gouraud and faceted never interpolate positions.
        let g = plan(find(name), Shading::Gouraud);
        assert_eq!(g.interpolate, Interpolate::ColorPlanes);
        assert!(!effect(&g, "surface positions").on);
    }
    assert!(
        effect(
            &plan(find("attenuated point light"), Shading::Phong),
            "attenuation"
        )
        .on
    );
    // a0 = 1, a1 = a2 = 0 never dims.
    assert!(!effect(&plan(find("point light"), Shading::Phong), "attenuation").on);

    let dark = plan(find("a light of colour 0"), Shading::Phong);
    assert_eq!(dark.dropped_lights, vec![3], "{dark}");
    assert!(
        dark.to_string().contains("light 4 dropped (colour 0)"),
        "{dark}"
    );

    let (_, ortho) = cameras(&mesh).remove(1);
    let o = raster::plan_frame(
        &mesh,
        &ortho,
        find("default rig"),
        &opts(Shading::Phong, LaneChoice::Auto, false),
    );
    assert!(
        !o.perspective && o.to_string().contains("affine, exactly"),
        "{o}"
    );
}

#[test]
fn a_light_no_drawn_triangle_faces_is_dropped_without_changing_a_bit() {
    // A light from straight behind a closed sphere seen through an orthographic camera: every drawn (front)
    // face faces the viewer, so none faces the light, and faceted drops it. Gouraud and Phong keep it if a
    // vertex normal on the silhouette ring leans past it; either way the image is the one with it lit.
    let sphere = revolve(
        &Shape::parse("sphere").unwrap().profile(33),
        &RevolveOptions::default().with_segments(64),
    )
    .unwrap()
    .0;
    let (_, camera) = cameras(&sphere).remove(1); // orthographic: every drawn face has N·V > 0
    let rig = Scene::default().lighting(&camera);
    let to_viewer = (camera.eye - camera.target).normalize();
    let mut behind = rig.clone();
    behind.lights.push(Light {
        kind: LightKind::Directional {
            direction: -to_viewer,
        },
        color: Vec3::new(0.7, 0.2, 0.9),
    });
    for mode in Shading::ALL {
        let o = opts(mode, LaneChoice::Auto, false);
        let plan = raster::plan_frame(&sphere, &camera, &behind, &o);
        if mode == Shading::Faceted {
            // Only the face normals count: the front faces of an orthographic view all face away from it.
            assert_eq!(
                plan.dropped_lights,
                vec![rig.lights.len()],
                "{mode}: {plan}"
            );
        }
        // The light kept: `render_with` of the whole prepared lighting (a shader's plan drops nothing).
        let dropped = render(&sphere, &camera, &behind, &o).0;
        let kept = render_with(
            &sphere,
            &camera,
            &revolve::PreparedLighting::new(&behind),
            &o,
        )
        .0;
        assert!(
            image_bits(&dropped) == image_bits(&kept),
            "{mode}: dropping {:?} changed pixels",
            plan.dropped_lights
        );
    }
}

#[test]
fn a_width_the_cpu_lacks_is_an_error_not_a_crash() {
    for w in Lanes::ALL {
        let o = opts(Shading::Phong, LaneChoice::Force(w), false);
        let ok = w <= Lanes::cpu();
        assert_eq!(o.validate().is_ok(), ok, "{w}");
        if !ok {
            let e = o.validate().unwrap_err().to_string();
            assert!(e.contains("which this CPU lacks"), "{e}");
        }
    }
    assert!("17".parse::<LaneChoice>().is_err());
    assert_eq!(
        "Scalar".parse::<LaneChoice>(),
        Ok(LaneChoice::Force(Lanes::Scalar))
    );
    assert_eq!(" auto ".parse::<LaneChoice>(), Ok(LaneChoice::Auto));
}

#[test]
fn explain_prints_the_plan_and_revolve_lanes_is_checked() {
    let dir = std::env::temp_dir().join(format!("revolve-plan-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("v.png");
    let run = |env: Option<&str>, extra: &[&str]| {
        let mut c = std::process::Command::new(env!("CARGO_BIN_EXE_revolve"));
        c.args(["render", "@sphere", "--width", "64", "--height", "64", "-o"])
            .arg(&out)
            .args(extra);
        match env {
            Some(v) => c.env("REVOLVE_LANES", v),
            None => c.env_remove("REVOLVE_LANES"),
        };
        c.output().unwrap()
    };
    let o = run(None, &["--explain", "--shading", "gouraud"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{o:?}");
    assert!(text.starts_with("plan: gouraud shading"), "{text}");
    assert!(
        text.contains("resolve:           Gouraud from colour planes"),
        "{text}"
    );
    let o = run(Some("scalar"), &["--explain"]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("scalar (REVOLVE_LANES)"));
    let o = run(Some("wide"), &[]);
    assert_eq!(o.status.code(), Some(1));
    assert!(
        String::from_utf8_lossy(&o.stderr).contains("unknown lane width \"wide\" in REVOLVE_LANES"),
        "{o:?}"
    );
    if Lanes::cpu() < Lanes::Sixteen {
        let o = run(Some("16"), &[]);
        assert_eq!(o.status.code(), Some(1));
        assert!(
            String::from_utf8_lossy(&o.stderr).contains("need AVX-512"),
            "{o:?}"
        );
    }
    std::fs::remove_dir_all(&dir).unwrap();
}
