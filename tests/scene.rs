//! Scene files: defaults, every key, errors that name file:line and key, the sample scenes, and resolve()'s framing.

mod common;
use common::uv_sphere;

use std::path::{Path, PathBuf};

use glam::{Mat4, Vec3, Vec4};
use revolve::framing::{self, DEFAULT_LIGHT_RIG, default_lights};
use revolve::scene::{self, ProjectionKind, ViewerKind};
use revolve::{
    Camera, LightKind, Location, Material, Mesh, Projection, Scene, SceneError, Shading, View,
    Viewer,
};

const UNIT_BOX: ([f32; 3], [f32; 3]) = ([-1.0, 0.0, -1.0], [1.0, 2.0, 1.0]);

fn scenes_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("examples/scenes")
}

fn parse_err(text: &str) -> SceneError {
    match Scene::parse(text) {
        Ok(s) => panic!("expected an error for {text:?}, got {s:?}"),
        Err(e) => e,
    }
}

/// Asserts the error is at `line`, about `key`, and that its message mentions `needle`.
fn check_err(text: &str, line: usize, key: &str, needle: &str) -> SceneError {
    let e = parse_err(text);
    let at = e.location().unwrap_or_else(|| panic!("no location in {e}"));
    assert_eq!(at.line, line, "line of {e:?} for {text:?}");
    assert_eq!(e.key(), Some(key), "key of {e}");
    let msg = e.to_string();
    assert!(msg.contains(needle), "{msg:?} should mention {needle:?}");
    assert!(
        msg.starts_with(&format!(
            "line {line}, column {}: {key}: ",
            at.column.unwrap()
        )),
        "format of {msg:?}"
    );
    e
}

fn directional(scene: &Scene, i: usize) -> Vec3 {
    match scene.lights.as_ref().unwrap()[i].kind {
        LightKind::Directional { direction } => direction,
        k => panic!("light {i} is {k:?}"),
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Parsing

#[test]
fn empty_text_is_the_default_scene() {
    let s = Scene::parse("").unwrap();
    assert_eq!(s, Scene::default());
    assert_eq!(
        (s.image.width, s.image.height),
        (scene::DEFAULT_WIDTH, scene::DEFAULT_HEIGHT)
    );
    assert_eq!(s.image.background, scene::DEFAULT_BACKGROUND);
    assert!(!s.image.linear);
    assert_eq!(s.camera.eye, None);
    assert_eq!(s.camera.target, None);
    assert_eq!(s.camera.up, Vec3::Y);
    assert_eq!(s.camera.projection, ProjectionKind::Perspective);
    assert_eq!(s.camera.fov, Camera::DEFAULT_FOV_Y_DEG);
    assert_eq!(
        (s.camera.height, s.camera.near, s.camera.far),
        (None, None, None)
    );
    assert_eq!(s.viewer, ViewerKind::Distant);
    assert_eq!(s.ambient, scene::DEFAULT_AMBIENT_LIGHT);
    assert_eq!(s.material, Material::default());
    assert_eq!(s.lights, None);
    // Comments and empty tables change nothing.
    assert_eq!(
        Scene::parse("# nothing\n[image]\n[camera]\n[material]\n").unwrap(),
        Scene::default()
    );
}

#[test]
fn every_key_is_read() {
    let text = r#"
viewer = "local"
ambient = [0.2, 0.3, 0.4]

[image]
width = 640
height = 480
background = [0.5, 0.25, 0.125]
linear = true

[camera]
eye = [1, 2, 3]
target = [0.0, 0.5, 0.0]
up = [0.0, 2.0, 0.0]
projection = "perspective"
fov = 50
near = 0.5
far = 20

[material]
emission = [0.01, 0.02, 0.03]
ambient = [0.1, 0.2, 0.3]
diffuse = [0.4, 0.5, 0.6]
specular = [0.7, 0.8, 0.9]
shininess = 250.0

[[light]]
type = "directional"
direction = [0.0, 0.0, 5.0]
color = [0.5, 0.6, 0.7]

[[light]]
type = "point"
position = [4.0, 5.0, 6.0]
color = [1.0, 0.9, 0.8]
attenuation = [0.5, 0.25, 0.125]

[[light]]
position = [-1.0, 0.0, 0.0]

[[light]]
direction = [3.0, 4.0, 0.0]
"#;
    let s = Scene::parse(text).unwrap();
    assert_eq!(s.viewer, ViewerKind::Local);
    assert_eq!(s.ambient, Vec3::new(0.2, 0.3, 0.4));
    assert_eq!(
        (s.image.width, s.image.height, s.image.linear),
        (640, 480, true)
    );
    assert_eq!(s.image.background, Vec3::new(0.5, 0.25, 0.125));
    assert_eq!(s.camera.eye, Some(Vec3::new(1.0, 2.0, 3.0)));
    assert_eq!(s.camera.target, Some(Vec3::new(0.0, 0.5, 0.0)));
    assert_eq!(s.camera.up, Vec3::Y, "up is normalised");
    assert_eq!(
        (s.camera.fov, s.camera.near, s.camera.far),
        (50.0, Some(0.5), Some(20.0))
    );
    let m = s.material;
    assert_eq!(m.emission, Vec3::new(0.01, 0.02, 0.03));
    assert_eq!(m.ambient, Vec3::new(0.1, 0.2, 0.3));
    assert_eq!(m.diffuse, Vec3::new(0.4, 0.5, 0.6));
    assert_eq!(m.specular, Vec3::new(0.7, 0.8, 0.9));
    assert_eq!(m.shininess, 250.0);
    let lights = s.lights.as_ref().unwrap();
    assert_eq!(lights.len(), 4);
    assert_eq!(directional(&s, 0), Vec3::Z, "direction is normalised");
    assert_eq!(lights[0].color, Vec3::new(0.5, 0.6, 0.7));
    assert_eq!(
        lights[1].kind,
        LightKind::Point {
            position: Vec3::new(4.0, 5.0, 6.0),
            attenuation: [0.5, 0.25, 0.125]
        }
    );
    assert_eq!(lights[1].color, Vec3::new(1.0, 0.9, 0.8));
    // Type inferred; colour and attenuation defaulted.
    assert_eq!(
        lights[2].kind,
        LightKind::Point {
            position: Vec3::NEG_X,
            attenuation: scene::DEFAULT_ATTENUATION
        }
    );
    assert_eq!(lights[2].color, scene::DEFAULT_LIGHT_COLOR);
    assert!((directional(&s, 3) - Vec3::new(0.6, 0.8, 0.0)).length() < 1e-6);

    let o = Scene::parse("[camera]\nprojection = \"orthographic\"\nheight = 4.5\n").unwrap();
    assert_eq!(
        (o.camera.projection, o.camera.height),
        (ProjectionKind::Orthographic, Some(4.5))
    );
    assert_eq!(Scene::parse("light = []").unwrap().lights, Some(vec![]));
    // Inline tables are the same TOML.
    let inline =
        Scene::parse("light = [{ direction = [0, 1, 0], color = [0.5, 0.5, 0.5] }]").unwrap();
    assert_eq!(directional(&inline, 0), Vec3::Y);
}

#[test]
fn tiny_but_nonzero_direction_is_normalised() {
    let s = Scene::parse("[[light]]\ndirection = [1e-30, 0, 0]\n").unwrap();
    assert_eq!(directional(&s, 0), Vec3::X);
    let s = Scene::parse("[[light]]\ndirection = [1e30, 1e30, 0]\n").unwrap();
    assert!((directional(&s, 0) - Vec3::new(1.0, 1.0, 0.0).normalize()).length() < 1e-6);
}

// ---------------------------------------------------------------------------------------------------------------
// Errors

#[test]
fn unknown_keys_are_rejected_with_their_line() {
    check_err(
        "[image]\nwidth = 10\ncolour = [1, 1, 1]\n",
        3,
        "image.colour",
        "unknown field `colour`",
    );
    check_err(
        "viewer = \"distant\"\nfov = 30\n",
        2,
        "fov",
        "unknown field `fov`",
    );
    check_err(
        "[camera]\n\n\nlook_at = [0, 0, 0]\n",
        4,
        "camera.look_at",
        "unknown field",
    );
    check_err(
        "[[light]]\ndirection = [0, 1, 0]\n[[light]]\nposition = [0, 1, 0]\nradius = 2\n",
        5,
        "light[1].radius",
        "unknown field `radius`",
    );
    check_err("[lights]\n", 1, "lights", "unknown field `lights`");
}

#[test]
fn wrong_types_name_key_and_line() {
    let e = check_err(
        "[camera]\nfov = \"wide\"\n",
        2,
        "camera.fov",
        "invalid type",
    );
    assert!(matches!(e, SceneError::Syntax { .. }));
    assert_eq!(e.location().unwrap().column, Some(7), "column of the value");
    check_err("[image]\nwidth = 800.5\n", 2, "image.width", "invalid type");
    check_err("[image]\nheight = -4\n", 2, "image.height", "invalid value");
    check_err("[image]\nlinear = 1\n", 2, "image.linear", "invalid type");
    check_err(
        "ambient = [0.1, 0.1]\n",
        1,
        "ambient",
        "exactly three numbers, got 2",
    );
    // Not three numbers: too many, or one that is no number, named with the key and line.
    check_err(
        "[image]\nbackground = [0.1, 0.2, 0.3, 0.4]\n",
        2,
        "image.background",
        "exactly three numbers, got 4",
    );
    check_err(
        "ambient = [0.1, 0.1, 0.1, \"junk\"]\n",
        1,
        "ambient",
        "invalid type",
    );
    // Colours large enough that their products overflow f32 are refused.
    check_err(
        "[material]\ndiffuse = [1e30, 1, 1]\n",
        2,
        "material.diffuse",
        "at most 1e6",
    );
    check_err(
        "[camera]\neye = [1, 2,\n  \"three\"]\n",
        3,
        "camera.eye",
        "invalid type",
    );
    check_err(
        "[camera]\nprojection = \"fisheye\"\n",
        2,
        "camera.projection",
        "unknown variant `fisheye`",
    );
    check_err("viewer = \"near\"\n", 1, "viewer", "unknown variant");
    check_err(
        "[[light]]\ntype = \"spot\"\nposition = [0, 0, 0]\n",
        2,
        "light[0].type",
        "unknown variant `spot`",
    );
    check_err(
        "[light]\ndirection = [0, 1, 0]\n",
        1,
        "light",
        "invalid type",
    );
    check_err("image = 3\n", 1, "image", "invalid type");
}

#[test]
fn toml_syntax_errors_have_a_line() {
    for (text, line) in [
        ("[camera\nfov = 3\n", 1),
        ("ambient = [0.1, 0.1, 0.1]\n\nx = = 2\n", 3),
        ("a = 1\na = 2\n", 2),
    ] {
        let e = parse_err(text);
        assert!(matches!(e, SceneError::Syntax { .. }), "{e:?}");
        assert_eq!(e.location().unwrap().line, line, "{e}");
    }
}

#[test]
fn out_of_range_values_name_key_and_line() {
    let e = check_err(
        "[material]\ndiffuse = [1, 1, 1]\nshininess = -1\n",
        3,
        "material.shininess",
        ">= 0",
    );
    assert!(matches!(e, SceneError::Invalid { .. }));
    check_err("[camera]\nfov = 0\n", 2, "camera.fov", "(0, 180)");
    check_err("[camera]\nfov = 180\n", 2, "camera.fov", "(0, 180)");
    check_err("[camera]\nfov = -20\n", 2, "camera.fov", "(0, 180)");
    check_err("[image]\nwidth = 0\n", 2, "image.width", "1..=16384");
    check_err("[image]\nheight = 16385\n", 2, "image.height", "1..=16384");
    check_err("[camera]\nnear = 0\n", 2, "camera.near", "> 0");
    check_err("[camera]\nnear = 2\nfar = 2\n", 3, "camera.far", "> near");
    check_err("[camera]\nfar = -1\n", 2, "camera.far", "> 0");
    check_err(
        "[camera]\nprojection = \"orthographic\"\nheight = 0\n",
        3,
        "camera.height",
        "> 0",
    );
    check_err("[camera]\nup = [0, 0, 0]\n", 2, "camera.up", "non-zero");
    check_err("ambient = [0.1, -0.1, 0.1]\n", 1, "ambient", ">= 0");
    check_err(
        "[image]\nbackground = [0, 0, -1]\n",
        2,
        "image.background",
        ">= 0",
    );
    check_err(
        "[material]\nspecular = [-0.5, 0, 0]\n",
        2,
        "material.specular",
        ">= 0",
    );
}

#[test]
fn non_finite_numbers_are_rejected() {
    check_err(
        "[material]\nshininess = nan\n",
        2,
        "material.shininess",
        "finite",
    );
    check_err("[camera]\nfov = inf\n", 2, "camera.fov", "finite");
    check_err("[camera]\nnear = 1e39\n", 2, "camera.near", "finite"); // finite in f64, not in f32
    check_err("ambient = [1e39, 0, 0]\n", 1, "ambient", "finite");
    check_err("[camera]\neye = [0, -inf, 0]\n", 2, "camera.eye", "finite");
    check_err(
        "[[light]]\nposition = [nan, 0, 0]\n",
        2,
        "light[0].position",
        "finite",
    );
}

#[test]
fn light_errors_name_the_light() {
    let two = "[[light]]\ndirection = [0, 1, 0]\n[[light]]\ntype = \"directional\"\ndirection = [0, 0, 0]\n";
    check_err(two, 5, "light[1].direction", "non-zero");
    check_err(
        "[[light]]\nposition = [0, 1, 0]\nattenuation = [1, -0.5, 0]\n",
        3,
        "light[0].attenuation",
        ">= 0",
    );
    check_err(
        "[[light]]\nposition = [0, 1, 0]\nattenuation = [0, 0, 0]\n",
        3,
        "light[0].attenuation",
        "not all be zero",
    );
    check_err(
        "[[light]]\ncolor = [1, 1, 1]\n",
        1,
        "light[0]",
        "needs `direction`",
    );
    check_err(
        "[[light]]\ndirection = [0, 1, 0]\nposition = [0, 1, 0]\n",
        1,
        "light[0]",
        "set `type`",
    );
    check_err(
        "[[light]]\ntype = \"directional\"\nposition = [0, 1, 0]\n",
        3,
        "light[0].position",
        "only for point lights",
    );
    check_err(
        "[[light]]\ntype = \"point\"\ndirection = [0, 1, 0]\n",
        3,
        "light[0].direction",
        "only for directional",
    );
    check_err(
        "[[light]]\ntype = \"point\"\n",
        1,
        "light[0]",
        "needs `position`",
    );
    check_err(
        "[[light]]\ndirection = [0, 1, 0]\ncolor = [1, -1, 1]\n",
        3,
        "light[0].color",
        ">= 0",
    );
    check_err(
        "[[light]]\ndirection = [1, 0, 0]\nattenuation = [1, 0, 0]\n",
        3,
        "light[0].attenuation",
        "only for point",
    );
}

#[test]
fn contradictory_camera_keys_are_rejected() {
    check_err(
        "[camera]\nprojection = \"orthographic\"\nfov = 30\n",
        3,
        "camera.fov",
        "orthographic",
    );
    check_err("[camera]\nheight = 3\n", 2, "camera.height", "orthographic");
    check_err(
        "[camera]\neye = [1, 2, 3]\ntarget = [1, 2, 3]\n",
        3,
        "camera.target",
        "differ",
    );
    check_err(
        "[camera]\neye = [0, 5, 0]\ntarget = [0, 0, 0]\n",
        3,
        "camera.target",
        "parallel",
    );
    check_err(
        "[camera]\neye = [0, 5, 0]\nup = [0, -2, 0]\ntarget = [0, 0, 0]\n",
        3,
        "camera.up",
        "parallel",
    );
}

#[test]
fn load_names_the_file_in_every_error() {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("scene_tests");
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, "# a comment\n[material]\nshininess = -3\n").unwrap();
    let e = Scene::load(&path).unwrap_err();
    let msg = e.to_string();
    assert_eq!(
        e.location().unwrap().source,
        Some(path.display().to_string())
    );
    assert!(
        msg.starts_with(&format!("{}:3:13: material.shininess: ", path.display())),
        "{msg}"
    );

    std::fs::write(&path, "[camera]\nzoom = 2\n").unwrap();
    let msg = Scene::load(&path).unwrap_err().to_string();
    assert!(
        msg.starts_with(&format!(
            "{}:2:1: camera.zoom: unknown field",
            path.display()
        )),
        "{msg}"
    );

    let missing = dir.join("does-not-exist.toml");
    let e = Scene::load(&missing).unwrap_err();
    assert!(matches!(e, SceneError::Read { .. }));
    assert!(e.to_string().contains("does-not-exist.toml"), "{e}");
    assert_eq!(e.location(), None);
}

#[test]
fn location_counts_lines_and_characters() {
    let text = "a = 1\n# é ü\nb = \"ö\" # x\n";
    assert_eq!(
        Location::of_offset(text, 0),
        Location {
            source: None,
            line: 1,
            column: Some(1)
        }
    );
    assert_eq!(
        Location::of_offset(text, 6),
        Location {
            source: None,
            line: 2,
            column: Some(1)
        }
    );
    let x = text.find('x').unwrap();
    assert_eq!(
        Location::of_offset(text, x),
        Location {
            source: None,
            line: 3,
            column: Some(11)
        }
    );
    // Past the end, or inside a multi-byte character: clamped, no panic.
    assert_eq!(Location::of_offset(text, 10_000).line, 4);
    let e_acute = text.find('é').unwrap();
    assert_eq!(
        Location::of_offset(text, e_acute + 1),
        Location {
            source: None,
            line: 2,
            column: Some(3)
        }
    );
}

// ---------------------------------------------------------------------------------------------------------------
// The sample scenes

#[test]
fn every_sample_scene_loads() {
    let mut n = 0;
    for entry in std::fs::read_dir(scenes_dir()).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let s = Scene::load(&path).unwrap_or_else(|e| panic!("{e}"));
            let (camera, lighting, _) = s.resolve(UNIT_BOX);
            assert!(
                camera.view_projection(s.aspect()).is_finite(),
                "{}",
                path.display()
            );
            assert!(!lighting.lights.is_empty(), "{}", path.display());
            n += 1;
        }
    }
    assert!(n >= 3, "expected at least 3 sample scenes, found {n}");
}

#[test]
fn default_sample_is_equivalent_to_no_scene() {
    let file = Scene::load(&scenes_dir().join("default.toml")).unwrap();
    let none = Scene::default();
    assert_eq!(file.image, none.image);
    assert_eq!(file.camera, none.camera);
    assert_eq!(
        (file.viewer, file.ambient, file.material),
        (none.viewer, none.ambient, none.material)
    );
    for bounds in [UNIT_BOX, ([2.0, -5.0, 1.0], [3.0, 5.0, 2.0])] {
        let (cf, lf, of) = file.resolve(bounds);
        let (cn, ln, on) = none.resolve(bounds);
        assert_eq!((cf, &of), (cn, &on));
        assert_eq!(lf.viewer, ln.viewer);
        assert_eq!(lf.lights.len(), ln.lights.len());
        for (a, b) in lf.lights.iter().zip(&ln.lights) {
            assert_eq!(a.color, b.color);
            let (
                LightKind::Directional { direction: da },
                LightKind::Directional { direction: db },
            ) = (a.kind, b.kind)
            else {
                panic!("default lights are directional");
            };
            assert!((da - db).length() < 1e-5, "{da} vs {db}");
        }
    }
}

#[test]
fn point_light_and_orthographic_samples_say_what_they_are() {
    let p = Scene::load(&scenes_dir().join("point_local.toml")).unwrap();
    assert_eq!(p.viewer, ViewerKind::Local);
    assert!(
        p.lights
            .as_ref()
            .unwrap()
            .iter()
            .any(|l| matches!(l.kind, LightKind::Point { .. }))
    );
    let (camera, lighting, _) = p.resolve(UNIT_BOX);
    assert_eq!(lighting.viewer, Viewer::Local(camera.eye));

    let o = Scene::load(&scenes_dir().join("ortho.toml")).unwrap();
    assert_eq!(o.camera.projection, ProjectionKind::Orthographic);
    let (camera, _, opts) = o.resolve(UNIT_BOX);
    assert!(matches!(camera.projection, Projection::Orthographic { .. }));
    assert_eq!((opts.width, opts.height), (1024, 768));
}

// ---------------------------------------------------------------------------------------------------------------
// resolve(): framing, viewer, lights

/// The six frustum planes `(a, b, c, d)` of a world → clip matrix, inside where `a x + b y + c z + d >= 0`
/// (clip z in [0, w]).
fn frustum_planes(m: Mat4) -> [Vec4; 6] {
    let (r0, r1, r2, r3) = (m.row(0), m.row(1), m.row(2), m.row(3));
    [r3 + r0, r3 - r0, r3 + r1, r3 - r1, r2, r3 - r2]
}

/// Checks that the bounding sphere of `bounds` and its 8 box corners are inside the view of `camera`.
fn assert_framed(camera: &Camera, aspect: f32, bounds: ([f32; 3], [f32; 3]), what: &str) {
    let (lo, hi) = (Vec3::from(bounds.0), Vec3::from(bounds.1));
    let vp = camera.view_projection(aspect);
    assert!(vp.is_finite(), "{what}: {vp}");
    for i in 0..8 {
        let p = Vec3::new(
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        );
        let clip = vp * p.extend(1.0);
        assert!(clip.w > 0.0, "{what}: corner {p} behind the eye");
        let ndc = clip.truncate() / clip.w;
        assert!(
            ndc.x.abs() <= 1.0 && ndc.y.abs() <= 1.0,
            "{what}: corner {p} at ndc {ndc}"
        );
        assert!(
            (0.0..=1.0).contains(&ndc.z),
            "{what}: corner {p} depth {}",
            ndc.z
        );
    }
    let center = 0.5 * (lo + hi);
    let radius = 0.5 * (hi - lo).length();
    for plane in frustum_planes(vp) {
        let n = plane.truncate();
        let dist = (n.dot(center) + plane.w) / n.length();
        assert!(
            dist >= radius * (1.0 - 1e-4),
            "{what}: sphere pokes out of plane {plane} by {}",
            radius - dist
        );
    }
}

#[test]
fn default_framing_holds_the_whole_bounding_sphere() {
    let boxes: [([f32; 3], [f32; 3]); 6] = [
        UNIT_BOX,
        ([-0.1, 0.0, -0.1], [0.1, 10.0, 0.1]), // tall and thin
        ([-5.0, -0.01, -5.0], [5.0, 0.01, 5.0]), // flat and wide
        ([999.0, 500.0, -2.0], [1001.0, 503.0, 1.0]), // far from the origin
        ([-1e-6, 0.0, -1e-6], [1e-6, 3e-6, 1e-6]), // tiny
        ([-2e5, -1e5, -2e5], [2e5, 3e5, 2e5]), // huge
    ];
    let mut checked = 0;
    for (w, h) in [
        (800, 800),
        (1920, 1080),
        (400, 1600),
        (4000, 1000),
        (1, 16384),
    ] {
        for projection in [
            "fov = 35",
            "fov = 10",
            "fov = 120",
            "fov = 179",
            "projection = \"orthographic\"",
        ] {
            let text = format!("[image]\nwidth = {w}\nheight = {h}\n[camera]\n{projection}\n");
            let scene = Scene::parse(&text).unwrap();
            for bounds in boxes {
                let (camera, _, opts) = scene.resolve(bounds);
                assert_eq!((opts.width, opts.height), (w, h));
                let what = format!("{w}x{h} {projection} {bounds:?}");
                assert!(
                    camera.near > 0.0 && camera.far > camera.near,
                    "{what}: {camera:?}"
                );
                assert_framed(&camera, w as f32 / h as f32, bounds, &what);
                checked += 1;
            }
        }
    }
    assert_eq!(checked, 5 * 5 * 6);
}

#[test]
fn resolve_mesh_frames_every_vertex_tighter_than_the_box_sphere() {
    let mut mesh = uv_sphere(1.5, 64, 32);
    for p in &mut mesh.positions {
        *p = (Vec3::from(*p) + Vec3::new(0.5, 2.0, -1.0)).to_array();
    }
    let (c, r) = mesh.enclosing_sphere().unwrap();
    assert!(
        (r - 1.5).abs() < 1e-3 && (c - Vec3::new(0.5, 2.0, -1.0)).length() < 1e-3,
        "{c} {r}"
    );
    assert!(Mesh::default().enclosing_sphere().is_none());
    for (w, h) in [(800, 800), (1600, 400), (300, 900)] {
        let scene = Scene::parse(&format!("[image]\nwidth = {w}\nheight = {h}\n")).unwrap();
        let (camera, _, _) = scene.resolve_mesh(&mesh);
        let aspect = w as f32 / h as f32;
        let vp = camera.view_projection(aspect);
        let mut extent = 0f32;
        for p in &mesh.positions {
            let clip = vp * Vec3::from(*p).extend(1.0);
            let ndc = clip.truncate() / clip.w;
            assert!(
                clip.w > 0.0
                    && ndc.x.abs() <= 1.0
                    && ndc.y.abs() <= 1.0
                    && (0.0..=1.0).contains(&ndc.z),
                "{p:?}"
            );
            extent = extent.max(ndc.x.abs().max(ndc.y.abs()));
        }
        // The sphere fills most of the narrow side (the box's sphere would leave it at about 1/√3 of that).
        assert!(extent > 0.8, "{w}x{h}: extent {extent}");
        let (box_camera, _, _) = scene.resolve(mesh.bounds().unwrap());
        assert!((box_camera.eye - c).length() > (camera.eye - c).length() * 1.5);
    }
}

#[test]
fn framing_fills_the_narrow_side_instead_of_shrinking_to_a_dot() {
    // The sphere should be framed tightly: at least half of the narrower image side.
    let scene = Scene::default();
    let camera = scene.camera(UNIT_BOX, 1.0);
    let center = Vec3::new(0.0, 1.0, 0.0);
    let radius = 3f32.sqrt();
    let vp = camera.view_projection(1.0);
    let right = camera
        .view()
        .inverse()
        .transform_vector3(Vec3::X)
        .normalize();
    let edge = vp * (center + right * radius).extend(1.0);
    let mid = vp * center.extend(1.0);
    let half_width_ndc = edge.x / edge.w - mid.x / mid.w;
    assert!(
        half_width_ndc > 0.5 && half_width_ndc < 1.0,
        "sphere spans {half_width_ndc} of the half-width"
    );
}

#[test]
fn degenerate_bounds_and_cameras_give_finite_usable_cameras() {
    let cases: [([f32; 3], [f32; 3]); 5] = [
        ([1.0, 2.0, 3.0], [1.0, 2.0, 3.0]), // a single point
        ([0.0; 3], [0.0; 3]),
        ([f32::NAN; 3], [f32::NAN; 3]),
        ([f32::NEG_INFINITY; 3], [f32::INFINITY; 3]),
        ([-3e38; 3], [3e38; 3]),
    ];
    let scenes = [
        Scene::default(),
        Scene::parse("[camera]\nprojection = \"orthographic\"\n").unwrap(),
        Scene::parse("[camera]\neye = [0.1, 0.2, 0.3]\n").unwrap(), // eye may coincide with the target
        Scene::parse("[camera]\nup = [0.45, 0.55, 1.0]\n").unwrap(), // up parallel to the default view
        Scene::parse("[camera]\nnear = 50\n").unwrap(), // near beyond the defaulted far
        Scene::parse("[camera]\nfar = 0.001\n").unwrap(), // far in front of the defaulted near
    ];
    for scene in &scenes {
        for bounds in cases.into_iter().chain([UNIT_BOX]) {
            let (camera, lighting, _) = scene.resolve(bounds);
            let what = format!("{:?} {bounds:?}", scene.camera);
            assert!(
                camera.view_projection(1.0).is_finite(),
                "{what}: {camera:?}"
            );
            assert!(
                camera.near > 0.0 && camera.far > camera.near,
                "{what}: {camera:?}"
            );
            assert!((camera.eye - camera.target).length() > 0.0, "{what}");
            for l in &lighting.lights {
                let LightKind::Directional { direction } = l.kind else {
                    panic!()
                };
                assert!(
                    direction.is_finite() && (direction.length() - 1.0).abs() < 1e-5,
                    "{what}"
                );
            }
            if let Viewer::Distant(v) = lighting.viewer {
                assert!((v.length() - 1.0).abs() < 1e-5, "{what}: {v}");
            }
        }
    }
    // The eye at the box centre (inside the mesh): near is still positive and the far plane covers the sphere.
    let inside =
        Scene::parse("[camera]\neye = [0.0, 1.0, 0.0]\ntarget = [0.0, 1.0, -1.0]\n").unwrap();
    let camera = inside.camera(UNIT_BOX, 1.0);
    assert!(camera.near > 0.0 && camera.far >= 3f32.sqrt(), "{camera:?}");
}

#[test]
fn user_camera_keys_are_used_as_given() {
    let s = Scene::parse(
        "[camera]\neye = [0, 1, 10]\ntarget = [0, 1, 0]\nfov = 20\nnear = 0.25\nfar = 40\n",
    )
    .unwrap();
    let c = s.camera(UNIT_BOX, 2.0);
    assert_eq!(
        (c.eye, c.target),
        (Vec3::new(0.0, 1.0, 10.0), Vec3::new(0.0, 1.0, 0.0))
    );
    assert_eq!((c.near, c.far), (0.25, 40.0));
    assert_eq!(c.projection, Projection::Perspective { fov_y_deg: 20.0 });
    // A given target with a default eye keeps the target and still sees the box.
    let t = Scene::parse("[camera]\ntarget = [0.5, 1.5, 0.0]\n").unwrap();
    let c = t.camera(UNIT_BOX, 1.0);
    assert_eq!(c.target, Vec3::new(0.5, 1.5, 0.0));
    assert_framed(&c, 1.0, UNIT_BOX, "given target");
    // Orthographic height as given.
    let o = Scene::parse("[camera]\nprojection = \"orthographic\"\nheight = 7\n").unwrap();
    assert_eq!(
        o.camera(UNIT_BOX, 1.0).projection,
        Projection::Orthographic { height: 7.0 }
    );
}

#[test]
fn viewer_comes_from_the_camera() {
    let (camera, lighting, opts) = Scene::default().resolve(UNIT_BOX);
    assert_eq!(lighting.viewer, Viewer::Distant(camera.toward_eye()));
    assert_eq!(opts.shading, Shading::Phong);
    assert_eq!(opts.background, scene::DEFAULT_BACKGROUND);
    let local = Scene::parse("viewer = \"local\"").unwrap();
    let (camera, lighting, _) = local.resolve(UNIT_BOX);
    assert_eq!(lighting.viewer, Viewer::Local(camera.eye));
}

#[test]
fn given_lights_are_used_in_world_space_and_empty_means_none() {
    let s = Scene::parse("[[light]]\ndirection = [0, 0, -1]\ncolor = [0.3, 0.3, 0.3]\n").unwrap();
    for eye in [Vec3::new(0.0, 0.0, 5.0), Vec3::new(5.0, 1.0, 0.0)] {
        let mut s = s.clone();
        s.camera.eye = Some(eye);
        let (_, lighting, _) = s.resolve(UNIT_BOX);
        assert_eq!(lighting.lights, s.lights.clone().unwrap());
    }
    let (_, none, _) = Scene::parse("light = []").unwrap().resolve(UNIT_BOX);
    assert!(none.lights.is_empty());
}

#[test]
fn default_lights_follow_the_camera_and_show_a_highlight() {
    let key_rig = DEFAULT_LIGHT_RIG[0].0.normalize();
    for eye in [
        None,
        Some(Vec3::new(-4.0, 1.5, -3.0)),
        Some(Vec3::new(6.0, -2.0, 0.5)),
    ] {
        let mut scene = Scene::default();
        scene.camera.eye = eye;
        let (camera, lighting, _) = scene.resolve(UNIT_BOX);
        assert_eq!(lighting.lights, default_lights(&camera));
        assert_eq!(lighting.lights.len(), DEFAULT_LIGHT_RIG.len());
        let v = camera.toward_eye();
        let LightKind::Directional { direction: key } = lighting.lights[0].kind else {
            panic!()
        };
        // The key keeps its place relative to the camera: its elevation above the horizon and its angle to the
        // level view direction are those of the rig, wherever the eye is.
        let level_v = (v - v.dot(Vec3::Y) * Vec3::Y).normalize();
        assert!(
            (key.y - key_rig.y).abs() < 1e-5,
            "eye {eye:?}: key elevation {key}"
        );
        let level_key = (key - key.y * Vec3::Y).normalize();
        let rig_level = Vec3::new(key_rig.x, 0.0, key_rig.z).normalize();
        assert!(
            (level_key.dot(level_v) - rig_level.z).abs() < 1e-5,
            "eye {eye:?}"
        );
        // Front-lit from above-left, and the highlight (N = H) faces the viewer well inside the silhouette.
        assert!(key.dot(v) > 0.3 && key.y > 0.3, "eye {eye:?}: key {key}");
        let right = camera.view().inverse().transform_vector3(Vec3::X);
        assert!(
            key.dot(right) < 0.0,
            "key light should be to the viewer's left"
        );
        let h = (key + v).normalize();
        // (On a sphere the highlight sits where N = H: under 40° from the view axis, well inside the silhouette at
        // 90°; from the default, raised eye under 20°.)
        let limit: f32 = if eye.is_none() { 20.0 } else { 40.0 };
        let angle = h.dot(v).clamp(-1.0, 1.0).acos().to_degrees();
        assert!(
            angle < limit,
            "eye {eye:?}: highlight at {angle}° from the view"
        );
        // The rim light comes from behind the object.
        let LightKind::Directional { direction: rim } = lighting.lights[2].kind else {
            panic!()
        };
        assert!(
            rim.dot(level_v) < -0.85 && rim.y > 0.4,
            "eye {eye:?}: rim {rim}"
        );
        if eye.is_none() {
            // From the default eye the rim's half vector is vertical: flat tops (a cylinder's lid) catch it.
            let h = (rim + v).normalize();
            assert!(h.y > 0.9999, "rim half vector {h}");
        }
    }
    // On a unit sphere seen by the default camera the brightest point is a highlight near white, not just
    // diffuse: shade the visible hemisphere and compare the peak to the diffuse-only peak.
    let (camera, lighting, _) = Scene::default().resolve(([-1.0; 3], [1.0; 3]));
    let mut no_spec = lighting.clone();
    no_spec.material.specular = Vec3::ZERO;
    let (mut peak, mut peak_diffuse) = (0f32, 0f32);
    for i in 0..4000 {
        let z = 1.0 - 2.0 * (i as f32 + 0.5) / 4000.0;
        let phi = i as f32 * 2.399_963;
        let r = (1.0 - z * z).sqrt();
        let n = Vec3::new(r * phi.cos(), r * phi.sin(), z);
        if n.dot(camera.toward_eye()) > 0.2 {
            peak = peak.max(lighting.shade(n, n).max_element());
            peak_diffuse = peak_diffuse.max(no_spec.shade(n, n).max_element());
        }
    }
    assert!(
        peak > peak_diffuse + 0.3,
        "highlight {peak} vs diffuse {peak_diffuse}"
    );
}

/// More lights than a scene may have is refused with the count and the limit, before any work.
#[test]
fn too_many_lights_are_refused() {
    let one = "[[light]]\ntype = \"directional\"\ndirection = [0, 1, 0]\n";
    let ok = one.repeat(revolve::scene::MAX_LIGHTS);
    assert_eq!(
        Scene::parse(&ok).unwrap().lights.unwrap().len(),
        revolve::scene::MAX_LIGHTS
    );
    let e = Scene::parse(&one.repeat(revolve::scene::MAX_LIGHTS + 1)).unwrap_err();
    let shown = e.to_string();
    assert!(
        shown.contains(&format!("{} lights", revolve::scene::MAX_LIGHTS + 1))
            && shown.contains(&revolve::scene::MAX_LIGHTS.to_string()),
        "{shown}"
    );
}

// ---------------------------------------------------------------------------------------------------------------
// Aiming the camera by angles, and samples per pixel

/// The unit direction from the target toward the eye of `scene` framing `UNIT_BOX`, and the eye's distance.
fn aimed(scene: &Scene) -> (Vec3, f32) {
    let camera = scene.camera(UNIT_BOX, scene.aspect());
    let d = camera.eye - camera.target;
    (d.normalize(), d.length())
}

fn close(a: Vec3, b: Vec3, what: &str) {
    assert!((a - b).length() < 1e-6, "{what}: {a} vs {b}");
}

#[test]
fn aim_keys_and_samples_are_read() {
    let s = Scene::parse(
        "[image]\nsamples = 9\n[camera]\nazimuth = -30\nelevation = 12.5\ndistance = 2.5\nview = \"side\"\n",
    )
    .unwrap();
    assert_eq!(s.image.samples, 9);
    let c = s.camera;
    assert_eq!(
        (c.azimuth, c.elevation, c.distance, c.view),
        (Some(-30.0), Some(12.5), Some(2.5), Some(View::Side))
    );
    assert!(c.is_aimed());
    assert!(!Scene::default().camera.is_aimed());
    assert_eq!(Scene::default().image.samples, scene::DEFAULT_SAMPLES);
    for n in scene::SAMPLE_COUNTS {
        let s = Scene::parse(&format!("[image]\nsamples = {n}\n")).unwrap();
        assert_eq!(s.image.samples, n);
    }
    for v in View::ALL {
        let s = Scene::parse(&format!("[camera]\nview = \"{v}\"\n")).unwrap();
        assert_eq!(s.camera.view, Some(v));
        assert_eq!(v.name().parse::<View>(), Ok(v));
    }
    // The ends of the ranges are accepted.
    for text in [
        "azimuth = 360",
        "azimuth = -360",
        "elevation = 89.9",
        "elevation = -89.9",
        "distance = 1e6",
        "distance = 1e-3",
    ] {
        Scene::parse(&format!("[camera]\n{text}\n")).unwrap_or_else(|e| panic!("{text}: {e}"));
    }
}

#[test]
fn aim_values_out_of_range_name_key_value_range_and_line() {
    for (text, key, needle) in [
        (
            "azimuth = 400",
            "camera.azimuth",
            "from -360 to 360 degrees",
        ),
        ("azimuth = -360.5", "camera.azimuth", "got -360.5"),
        (
            "elevation = 90",
            "camera.elevation",
            "from -89.9 to 89.9 degrees",
        ),
        ("elevation = -95", "camera.elevation", "got -95"),
        ("elevation = 89.95", "camera.elevation", "-89.9 to 89.9"),
        ("distance = 0", "camera.distance", "> 0 and at most 1e6"),
        ("distance = -2", "camera.distance", "got -2"),
        ("distance = 2e6", "camera.distance", "got 2000000"),
        ("azimuth = nan", "camera.azimuth", "finite"),
        ("distance = inf", "camera.distance", "finite"),
    ] {
        let e = check_err(&format!("[camera]\nfov = 35\n{text}\n"), 3, key, needle);
        assert!(matches!(e, SceneError::Invalid { .. }), "{e:?}");
    }
    check_err(
        "[camera]\n\nview = \"bottom\"\n",
        3,
        "camera.view",
        "unknown variant `bottom`, expected one of `front`, `side`, `top`, `iso`",
    );
    check_err(
        "[camera]\nazimuth = \"left\"\n",
        2,
        "camera.azimuth",
        "invalid type",
    );
    for n in [0, 2, 3, 5, 8, 25] {
        check_err(
            &format!("[image]\nwidth = 64\nsamples = {n}\n"),
            3,
            "image.samples",
            &format!(
                "must be 1, 4, 9 or 16 samples per pixel (a 1×1, 2×2, 3×3 or 4×4 grid), got {n}"
            ),
        );
    }
    check_err(
        "[image]\nsamples = -4\n",
        2,
        "image.samples",
        "invalid value",
    );
    check_err(
        "[image]\nsamples = 4.0\n",
        2,
        "image.samples",
        "invalid type",
    );
}

#[test]
fn eye_with_any_aim_key_is_refused_naming_both() {
    for (key, value) in [
        ("azimuth", "30"),
        ("elevation", "10"),
        ("distance", "3"),
        ("view", "\"top\""),
    ] {
        // Either order: the error is at the aiming key, and names the eye with its line.
        let text = format!("[camera]\neye = [1, 2, 3]\nfov = 30\n{key} = {value}\n");
        let e = check_err(
            &text,
            4,
            &format!("camera.{key}"),
            "cannot be combined with camera.eye (line 2)",
        );
        assert!(matches!(e, SceneError::Invalid { .. }));
        let text = format!("[camera]\n{key} = {value}\neye = [1, 2, 3]\n");
        check_err(&text, 2, &format!("camera.{key}"), "camera.eye (line 3)");
    }
    // With several, the first in the file is named.
    check_err(
        "[camera]\neye = [1, 2, 3]\ndistance = 3\nazimuth = 5\n",
        3,
        "camera.distance",
        "camera.eye",
    );
}

#[test]
fn up_parallel_to_the_aimed_view_is_refused() {
    check_err(
        "[camera]\nview = \"front\"\nup = [0, 0, 2]\n",
        3,
        "camera.up",
        "parallel to the view direction of azimuth 0 and elevation 0",
    );
    check_err(
        "[camera]\nup = [1, 0, 0]\nazimuth = -90\nelevation = 0\n",
        2,
        "camera.up",
        "parallel",
    );
    // A top view with up along −z is fine (and is what +y gives anyway).
    Scene::parse("[camera]\nview = \"top\"\nup = [0, 0, -1]\n").unwrap();
}

#[test]
fn presets_and_angles_give_the_documented_eye_direction() {
    let deg = |x: f32| x.to_radians();
    let top = deg(scene::MAX_ELEVATION_DEG);
    for (view, want) in [
        (View::Front, Vec3::Z),
        (View::Side, Vec3::X),
        (View::Top, Vec3::new(0.0, top.sin(), top.cos())),
        (View::Iso, Vec3::ONE.normalize()),
    ] {
        let s = Scene::parse(&format!("[camera]\nview = \"{view}\"\n")).unwrap();
        let (dir, _) = aimed(&s);
        close(dir, want, view.name());
        close(s.camera.eye_direction(), want, view.name());
    }
    // Azimuth turns the eye from +z toward +x; elevation raises it above the horizon.
    for (az, el) in [
        (30.0f32, 20.0f32),
        (-45.0, 10.0),
        (180.0, -30.0),
        (270.0, 60.0),
        (0.0, 89.9),
    ] {
        let s = Scene::parse(&format!("[camera]\nazimuth = {az}\nelevation = {el}\n")).unwrap();
        let want = Vec3::new(
            deg(az).sin() * deg(el).cos(),
            deg(el).sin(),
            deg(az).cos() * deg(el).cos(),
        );
        close(aimed(&s).0, want, &format!("az {az} el {el}"));
        close(scene::view_direction(az, el), want, "view_direction");
    }
    let (right, _) = aimed(&Scene::parse("[camera]\nazimuth = 90\nelevation = 0\n").unwrap());
    close(right, Vec3::X, "azimuth 90 looks from +x");
    // An angle with a preset replaces that angle only; a missing angle is the default view's.
    let s = Scene::parse("[camera]\nview = \"side\"\nelevation = 30\n").unwrap();
    close(aimed(&s).0, scene::view_direction(90.0, 30.0), "side at 30");
    let s = Scene::parse("[camera]\nelevation = 0\n").unwrap();
    close(
        aimed(&s).0,
        scene::view_direction(scene::DEFAULT_AZIMUTH_DEG, 0.0),
        "level default azimuth",
    );
    // The default angles are those of DEFAULT_VIEW_DIRECTION.
    close(
        scene::view_direction(scene::DEFAULT_AZIMUTH_DEG, scene::DEFAULT_ELEVATION_DEG),
        scene::DEFAULT_VIEW_DIRECTION.normalize(),
        "default angles",
    );
}

#[test]
fn distance_is_in_bounding_sphere_radii_and_defaults_to_the_fit() {
    let (center, radius) = (Vec3::new(0.5, 2.0, -1.0), 0.15);
    let default = Scene::default().camera_for_sphere(center, radius, 1.0);
    let fit = (default.eye - center).length();
    for text in [
        "distance = 2",
        "distance = 2\nazimuth = 60\nelevation = -20",
        "distance = 2\nview = \"iso\"",
        "distance = 2\nprojection = \"orthographic\"",
    ] {
        let s = Scene::parse(&format!("[camera]\n{text}\n")).unwrap();
        let c = s.camera_for_sphere(center, radius, 1.0);
        assert_eq!(c.target, center);
        let d = c.eye - center;
        assert!(
            (d.length() - 2.0 * radius).abs() < 1e-6,
            "{text}: eye at {} = {} radii",
            d.length(),
            d.length() / radius
        );
        close(d.normalize(), s.camera.eye_direction(), text);
        assert!(c.near > 0.0 && c.far > c.near, "{text}: {c:?}");
    }
    // Distance alone keeps the default direction; angles alone keep the fitted distance.
    let s = Scene::parse("[camera]\ndistance = 7\n").unwrap();
    let c = s.camera_for_sphere(center, radius, 1.0);
    close(
        (c.eye - center).normalize(),
        (default.eye - center).normalize(),
        "distance alone",
    );
    for text in ["azimuth = 100", "view = \"top\"", "elevation = -60"] {
        let s = Scene::parse(&format!("[camera]\n{text}\n")).unwrap();
        let c = s.camera_for_sphere(center, radius, 1.0);
        assert!(
            ((c.eye - center).length() - fit).abs() < 1e-5 * fit,
            "{text}"
        );
        assert!(
            (c.near - default.near).abs() < 1e-5 * default.near
                && (c.far - default.far).abs() < 1e-5 * default.far,
            "{text}: {c:?}"
        );
    }
    // With a target away from the centre, the distance is still counted from the target.
    let s = Scene::parse("[camera]\ntarget = [0, 5, 0]\ndistance = 3\n").unwrap();
    let c = s.camera_for_sphere(center, radius, 1.0);
    assert!(((c.eye - Vec3::new(0.0, 5.0, 0.0)).length() - 3.0 * radius).abs() < 1e-5);
    // 3.66 radii, as default.toml says, is the fit of a square image at fov 35.
    assert!((fit / radius - 3.66).abs() < 0.005, "{}", fit / radius);
}

#[test]
fn no_aim_key_frames_exactly_as_before() {
    // The eye of a scene without aiming keys is target + normalize(DEFAULT_VIEW_DIRECTION) · fit, to the bit.
    for (w, h) in [(800, 800), (1024, 768), (300, 900)] {
        let scene = Scene::parse(&format!("[image]\nwidth = {w}\nheight = {h}\n")).unwrap();
        for (center, radius) in [(Vec3::ZERO, 1.0f32), (Vec3::new(0.0, 0.15, 0.0), 0.17)] {
            let c = scene.camera_for_sphere(center, radius, scene.aspect());
            let r = radius * framing::FRAMING_MARGIN;
            let half_v = 0.5 * scene::DEFAULT_FOV_DEG.to_radians();
            let half_h = (scene.aspect() * half_v.tan()).atan();
            let fit = r / half_v.min(half_h).sin();
            let eye = center + scene::DEFAULT_VIEW_DIRECTION.normalize() * (fit + 0.0);
            assert_eq!(c.eye, eye, "{w}x{h}");
        }
    }
}

#[test]
fn framed_aims_hold_the_whole_bounding_sphere() {
    for aim in [
        "view = \"front\"",
        "view = \"side\"",
        "view = \"top\"",
        "view = \"iso\"",
        "azimuth = 200\nelevation = -70",
        "elevation = -89.9",
    ] {
        for (w, h) in [(800, 800), (1920, 1080), (400, 1600)] {
            for projection in ["fov = 35", "fov = 120", "projection = \"orthographic\""] {
                let text =
                    format!("[image]\nwidth = {w}\nheight = {h}\n[camera]\n{aim}\n{projection}\n");
                let scene = Scene::parse(&text).unwrap();
                for bounds in [UNIT_BOX, ([-0.1, 0.0, -0.1], [0.1, 10.0, 0.1])] {
                    let (camera, lighting, _) = scene.resolve(bounds);
                    assert_framed(&camera, w as f32 / h as f32, bounds, &text);
                    for l in &lighting.lights {
                        let LightKind::Directional { direction } = l.kind else {
                            panic!()
                        };
                        assert!((direction.length() - 1.0).abs() < 1e-5, "{text}");
                    }
                }
            }
        }
    }
    // From the top the image's up is −z: the front of the object is at the bottom.
    let s = Scene::parse("[camera]\nview = \"top\"\n").unwrap();
    let camera = s.camera(UNIT_BOX, 1.0);
    let screen_up = camera.view().inverse().transform_vector3(Vec3::Y);
    assert!(screen_up.dot(Vec3::NEG_Z) > 0.999, "{screen_up}");
}

#[test]
fn aim_from_flags_overrides_the_file() {
    let file =
        Scene::parse("[camera]\nazimuth = 10\nelevation = 5\ndistance = 3\ntarget = [0, 1, 0]\n")
            .unwrap();
    // One flag replaces one key.
    let mut s = file.clone();
    s.aim(Some(200.0), None, None, None).unwrap();
    assert_eq!(
        (s.camera.azimuth, s.camera.elevation, s.camera.distance),
        (Some(200.0), Some(5.0), Some(3.0))
    );
    assert_eq!(s.camera.target, Some(Vec3::Y));
    // A view flag drops the file's angles; angle flags with it refine it.
    let mut s = file.clone();
    s.aim(None, None, None, Some(View::Top)).unwrap();
    assert_eq!((s.camera.azimuth, s.camera.elevation), (None, None));
    let (az, el) = View::Top.angles();
    close(aimed(&s).0, scene::view_direction(az, el), "flag top");
    let mut s = file.clone();
    s.aim(None, Some(45.0), Some(2.0), Some(View::Side))
        .unwrap();
    close(aimed(&s).0, scene::view_direction(90.0, 45.0), "side at 45");
    assert_eq!(s.camera.distance, Some(2.0));
    // Flags win over the file's eye.
    let mut s = Scene::parse("[camera]\neye = [5, 5, 5]\n").unwrap();
    s.aim(None, None, None, Some(View::Front)).unwrap();
    assert_eq!(s.camera.eye, None);
    close(aimed(&s).0, Vec3::Z, "front over eye");
    // Nothing given changes nothing, the eye included.
    let mut s = Scene::parse("[camera]\neye = [5, 5, 5]\n").unwrap();
    let before = s.clone();
    s.aim(None, None, None, None).unwrap();
    assert_eq!(s, before);
    // Out of range: the same ranges as the file, the scene untouched.
    for (az, el, d, key, needle) in [
        (
            Some(400.0),
            None,
            None,
            "azimuth",
            "from -360 to 360 degrees",
        ),
        (
            None,
            Some(90.0),
            None,
            "elevation",
            "from -89.9 to 89.9 degrees",
        ),
        (None, None, Some(0.0), "distance", "> 0 and at most 1e6"),
        (None, None, Some(f32::NAN), "distance", "finite"),
        (Some(10.0), Some(-91.0), None, "elevation", "got -91"),
    ] {
        let mut s = file.clone();
        let e = s.aim(az, el, d, None).unwrap_err();
        assert_eq!(e.key, key);
        let shown = e.to_string();
        assert!(
            shown.starts_with(&format!("{key}: ")) && shown.contains(needle),
            "{shown}"
        );
        assert_eq!(s, file, "{shown}: the scene changed");
    }
    // A flag view parallel to the file's up.
    let mut s = Scene::parse("[camera]\nup = [0, 0, 1]\n").unwrap();
    let e = s.aim(None, None, None, Some(View::Front)).unwrap_err();
    assert_eq!(e.key, "view");
    assert!(
        e.to_string().contains("parallel to the scene's camera.up"),
        "{e}"
    );
}

#[test]
fn view_names_parse_and_unknown_ones_list_the_choices() {
    assert_eq!("front".parse::<View>(), Ok(View::Front));
    assert_eq!(" TOP ".parse::<View>(), Ok(View::Top));
    assert_eq!("Iso".parse::<View>(), Ok(View::Iso));
    let e = "bottom".parse::<View>().unwrap_err();
    assert_eq!(
        e.to_string(),
        "unknown view `bottom`: expected front, side, top or iso"
    );
    for v in View::ALL {
        assert_eq!(v.to_string().parse::<View>(), Ok(v));
    }
}

#[test]
fn samples_from_flags_are_checked() {
    let mut s = Scene::default();
    s.set_samples(16).unwrap();
    assert_eq!(s.image.samples, 16);
    let e = s.set_samples(5).unwrap_err();
    assert_eq!(e.key, "samples");
    assert_eq!(
        e.to_string(),
        "samples: must be 1, 4, 9 or 16 samples per pixel (a 1×1, 2×2, 3×3 or 4×4 grid), got 5"
    );
    assert_eq!(s.image.samples, 16);
}

/// The height in pixels the gallery vase takes in `scene`'s image, framed as `revolve render` frames it.
fn vase_height_px(scene: &Scene) -> f32 {
    let profile =
        revolve::Profile::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt"))
            .unwrap();
    let (mesh, _) = revolve::revolve(&profile, &revolve::RevolveOptions::default()).unwrap();
    let (camera, _, opts) = scene.resolve_mesh(&mesh);
    let vp = camera.view_projection(scene.aspect());
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for p in &mesh.positions {
        let clip = vp * Vec3::from(*p).extend(1.0);
        let y = clip.y / clip.w;
        lo = lo.min(y);
        hi = hi.max(y);
    }
    0.5 * (hi - lo) * opts.height as f32
}

#[test]
fn sample_scenes_draw_the_gallery_vase_at_a_sensible_size() {
    // The README's example (examples/scenes/aimed.toml) and the default scene: the 0.3 m vase fills most of the
    // image height.
    for name in ["aimed.toml", "default.toml"] {
        let s = Scene::load(&scenes_dir().join(name)).unwrap();
        let h = vase_height_px(&s);
        let frac = h / s.image.height as f32;
        assert!(
            (0.55..0.95).contains(&frac),
            "{name}: the vase is {h} px tall, {frac} of the image"
        );
    }
    let aimed = Scene::load(&scenes_dir().join("aimed.toml")).unwrap();
    assert!(aimed.camera.is_aimed() && aimed.camera.eye.is_none());
    // The README's old example placed the eye in absolute units: 0.3 m seen from 3.9 m is about 100 px tall.
    let old = Scene::parse(
        "[image]\nwidth = 1024\nheight = 768\n[camera]\neye = [2.0, 1.5, 3.0]\ntarget = [0.0, 0.5, 0.0]\nfov = 35\n",
    )
    .unwrap();
    let h = vase_height_px(&old);
    assert!(h < 150.0, "{h}");
}

/// The README's scene example is `examples/scenes/aimed.toml` (less its two header comment lines), so what a
/// user copies from the README is the file the tests above load and render.
#[test]
fn readme_scene_example_is_the_aimed_sample() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let file = std::fs::read_to_string(root.join("examples/scenes/aimed.toml")).unwrap();
    let body: String = file
        .lines()
        .skip_while(|l| l.starts_with('#'))
        .map(|l| format!("{l}\n"))
        .collect();
    let start = readme
        .find("**Scene files**")
        .expect("the README's scene section");
    let block = &readme[start..];
    let block = &block[block.find("```toml\n").unwrap() + 8..];
    let block = &block[..block.find("```").unwrap()];
    assert_eq!(block, body);
    revolve::Scene::parse(block).expect("the README's example loads");
}

#[test]
fn set_size_applies_the_files_range() {
    let mut scene = Scene::default();
    scene.set_size(Some(64), None).unwrap();
    assert_eq!(
        (scene.image.width, scene.image.height),
        (64, Scene::default().image.height)
    );
    let e = scene.set_size(None, Some(16385)).unwrap_err();
    assert_eq!(e.key, "height");
    assert!(e.message.contains("1..=16384"), "{}", e.message);
    assert!(scene.set_size(Some(0), None).is_err());
    assert_eq!(scene.image.width, 64, "a refused size changes nothing");
}
