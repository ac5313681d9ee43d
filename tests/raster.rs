//! Rasterizer tests: exact coverage (shared edges, fans, rotations, slivers, huge coordinates, the near plane),
//! perspective-correct interpolation, the three shading modes, determinism, and reference images.
//!
//! Reference images live in `tests/images/*.png` (8-bit sRGB). A render matches when every channel is within
//! [`IMAGE_CHANNEL_TOLERANCE`] of the reference and at most [`IMAGE_OUTLIER_FRACTION`] of the pixels exceed it.
//! `REVOLVE_BLESS=1 cargo test --test raster` rewrites them.

mod common;
use common::uv_sphere;

use std::path::{Path, PathBuf};

use glam::{DVec2, Vec3, Vec4};
use revolve::raster::{self, NO_TRIANGLE, PerspectivePlanes};
use revolve::{
    Camera, Image, Light, LightKind, Lighting, Material, Mesh, PreparedLighting, Profile,
    Projection, RenderOptions, RenderStats, RevolveOptions, Shading, Shape, SurfaceShader, Viewer,
    render, render_with, revolve,
};

/// Largest per-channel difference (8-bit sRGB) a reference-image pixel may have.
const IMAGE_CHANNEL_TOLERANCE: u8 = 2;
/// Fraction of pixels allowed to exceed [`IMAGE_CHANNEL_TOLERANCE`].
const IMAGE_OUTLIER_FRACTION: f64 = 0.001;

// ---------------------------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------------------------

/// A small deterministic generator (SplitMix64), so tests need no extra dependency.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in [lo, hi).
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The lead's revolved sphere: `segments` around, `points` along the profile, no UVs (watertight).
fn revolved_sphere(segments: u32, points: usize) -> Mesh {
    let profile = Shape::parse("sphere").unwrap().profile(points);
    let opts = RevolveOptions::default()
        .with_segments(segments)
        .with_uvs(false);
    revolve(&profile, &opts).unwrap().0
}

/// The gallery vase (a closed solid with an inner wall), revolved with `segments`.
fn vase(segments: u32) -> Mesh {
    let profile = revolve::Profile::load(Path::new("profiles/vase.txt")).unwrap();
    let opts = RevolveOptions::default()
        .with_segments(segments)
        .with_uvs(false);
    revolve(&profile, &opts).unwrap().0
}

/// An open bowl: the lower half of a unit sphere, rim at y = 0 (drawn two-sided).
fn bowl(segments: u32) -> Mesh {
    let pts: Vec<DVec2> = (0..=12)
        .map(|i| {
            let a =
                -std::f64::consts::FRAC_PI_2 + std::f64::consts::FRAC_PI_2 * f64::from(i) / 12.0;
            DVec2::new(a.cos().max(0.0), a.sin())
        })
        .collect();
    let profile = Profile::new(pts, false).unwrap();
    let opts = RevolveOptions::default()
        .with_segments(segments)
        .with_uvs(false);
    let mesh = revolve(&profile, &opts).unwrap().0;
    assert!(!mesh.closed, "the bowl must be an open surface");
    mesh
}

fn perspective() -> Projection {
    Projection::Perspective {
        fov_y_deg: Camera::DEFAULT_FOV_Y_DEG,
    }
}

fn framing(mesh: &Mesh) -> Camera {
    let (lo, hi) = mesh.bounds().unwrap();
    let (lo, hi) = (Vec3::from(lo), Vec3::from(hi));
    Camera::framing((lo + hi) / 2.0, (hi - lo).length() / 2.0, perspective())
}

fn lighting(camera: &Camera) -> Lighting {
    Lighting {
        material: Material::default(),
        ambient: Vec3::splat(0.15),
        lights: vec![Light {
            kind: LightKind::Directional {
                direction: Vec3::new(0.6, 0.8, 0.5).normalize(),
            },
            color: Vec3::ONE,
        }],
        viewer: Viewer::Distant(camera.toward_eye()),
    }
}

/// A lighting with a point light and a local viewer, so Phong interpolates positions too.
fn local_lighting(camera: &Camera) -> Lighting {
    Lighting {
        material: Material {
            shininess: 30.0,
            ..Material::default()
        },
        ambient: Vec3::splat(0.1),
        lights: vec![
            Light {
                kind: LightKind::Point {
                    position: Vec3::new(2.0, 3.0, 2.5),
                    attenuation: [1.0, 0.0, 0.02],
                },
                color: Vec3::new(1.0, 0.95, 0.9),
            },
            Light {
                kind: LightKind::Directional {
                    direction: Vec3::new(-0.7, 0.2, 0.4).normalize(),
                },
                color: Vec3::splat(0.3),
            },
        ],
        viewer: Viewer::Local(camera.eye),
    }
}

fn opts(width: u32, height: u32, shading: Shading) -> RenderOptions {
    RenderOptions {
        width,
        height,
        shading,
        ..RenderOptions::default()
    }
}

fn assert_finite(img: &Image, what: &str) {
    for (i, p) in img.pixels.iter().enumerate() {
        assert!(
            p.iter().all(|c| c.is_finite()),
            "{what}: pixel {i} is {p:?}"
        );
    }
}

/// `Some(true)` when `p` is inside polygon `poly` by at least `margin`, `Some(false)` when outside by at least
/// `margin`, `None` when closer than that to the boundary.
fn classify(poly: &[[f64; 2]], p: [f64; 2], margin: f64) -> Option<bool> {
    let mut inside = false;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len2 = dx * dx + dy * dy;
        let t = (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0);
        let (cx, cy) = (a[0] + t * dx - p[0], a[1] + t * dy - p[1]);
        if (cx * cx + cy * cy).sqrt() < margin {
            return None;
        }
        if (a[1] > p[1]) != (b[1] > p[1]) && p[0] < a[0] + (p[1] - a[1]) / dy * dx {
            inside = !inside;
        }
    }
    Some(inside)
}

/// Checks counts against the region `poly`: 1 inside, 0 outside, at most 1 near its boundary.
fn assert_covers_once(counts: &[u32], width: u32, poly: &[[f64; 2]], what: &str) {
    for (i, &c) in counts.iter().enumerate() {
        let (x, y) = (
            (i % width as usize) as f64 + 0.5,
            (i / width as usize) as f64 + 0.5,
        );
        match classify(poly, [x, y], 1e-3) {
            Some(true) => assert_eq!(c, 1, "{what}: pixel ({x}, {y}) inside covered {c} times"),
            Some(false) => assert_eq!(c, 0, "{what}: pixel ({x}, {y}) outside covered {c} times"),
            None => assert!(
                c <= 1,
                "{what}: pixel ({x}, {y}) on the boundary covered {c} times"
            ),
        }
    }
}

fn tri(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> [[f32; 2]; 3] {
    [a, b, c].map(|p| p.map(|v| v as f32))
}

// ---------------------------------------------------------------------------------------------------------------
// Coverage: exactly once
// ---------------------------------------------------------------------------------------------------------------

/// A fan around a vertex exactly on a pixel centre, with spokes along rows, columns and diagonals through pixel
/// centres: the shared-edge (top-left) rule must give every pixel exactly one triangle, the centre included.
#[test]
fn fan_around_a_pixel_centre_covers_each_pixel_once() {
    let c = [20.5, 20.5];
    let mut ring = Vec::new();
    for k in 0..16 {
        let a = std::f64::consts::TAU * f64::from(k) / 16.0;
        let r = if k % 2 == 0 { 12.0 } else { 13.7 };
        let mut p = [c[0] + r * a.cos(), c[1] + r * a.sin()];
        if k % 2 == 0 {
            // Even spokes: exactly horizontal, vertical or diagonal through pixel centres, ending on one.
            p = p.map(|v| (v - 0.5).round() + 0.5);
        }
        ring.push(p);
    }
    let tris: Vec<_> = (0..16)
        .map(|k| tri(c, ring[k], ring[(k + 1) % 16]))
        .collect();
    let counts = raster::coverage(41, 41, &tris);
    assert_eq!(
        counts[20 * 41 + 20],
        1,
        "the centre pixel, shared by all 16 triangles"
    );
    assert_covers_once(&counts, 41, &ring, "fan");
    // Both windings of the same fan cover the same pixels.
    let reversed: Vec<_> = tris.iter().map(|t| [t[0], t[2], t[1]]).collect();
    assert_eq!(raster::coverage(41, 41, &reversed), counts);
}

/// A jittered grid mesh (some vertices on pixel centres, diagonals alternating) inside a rectangle: every pixel
/// inside is covered once, every pixel outside never.
#[test]
fn jittered_grid_mesh_covers_each_pixel_once() {
    let (x0, x1, y0, y1) = (3.3, 60.7, 2.2, 45.9);
    let (nx, ny) = (12, 10);
    let mut rng = Rng(7);
    let mut v = vec![[0.0f64; 2]; (nx + 1) * (ny + 1)];
    for j in 0..=ny {
        for i in 0..=nx {
            let mut p = [
                x0 + (x1 - x0) * i as f64 / nx as f64,
                y0 + (y1 - y0) * j as f64 / ny as f64,
            ];
            if i > 0 && i < nx && j > 0 && j < ny {
                p[0] += rng.range(-0.4, 0.4) * (x1 - x0) / nx as f64;
                p[1] += rng.range(-0.4, 0.4) * (y1 - y0) / ny as f64;
                if (i + j) % 3 == 0 {
                    p = p.map(|c| (c - 0.5).round() + 0.5);
                }
            }
            v[j * (nx + 1) + i] = p;
        }
    }
    let mut tris = Vec::new();
    for j in 0..ny {
        for i in 0..nx {
            let a = v[j * (nx + 1) + i];
            let b = v[j * (nx + 1) + i + 1];
            let c = v[(j + 1) * (nx + 1) + i];
            let d = v[(j + 1) * (nx + 1) + i + 1];
            if (i + j) % 2 == 0 {
                tris.extend([tri(a, b, d), tri(a, d, c)]);
            } else {
                tris.extend([tri(a, b, c), tri(b, d, c)]);
            }
        }
    }
    let counts = raster::coverage(64, 48, &tris);
    assert_covers_once(
        &counts,
        64,
        &[[x0, y0], [x1, y0], [x1, y1], [x0, y1]],
        "grid",
    );
}

/// Closed meshes seen from outside: front faces cover every pixel of the silhouette exactly once, and the back
/// faces cover the very same pixels once more (no crack in either: a crack shows as 1 where 2 is due).
#[test]
fn closed_meshes_front_faces_cover_the_silhouette_once() {
    // (name, mesh, convex): a convex mesh has exactly one front face per covered pixel; the hollow vase has
    // its inner wall behind the outer one, but front and back counts must still agree pixel by pixel.
    let meshes = [
        ("hand-built uv sphere", uv_sphere(1.0, 40, 20), true),
        ("revolved sphere", revolved_sphere(48, 25), true),
        ("revolved vase", vase(64), false),
    ];
    for (name, mesh, convex) in meshes {
        assert!(mesh.closed, "{name} should be closed");
        let cams = [
            framing(&mesh),
            Camera {
                eye: framing(&mesh).eye * Vec3::new(-1.0, 0.3, 1.4),
                ..framing(&mesh)
            },
        ];
        for (k, cam) in cams.iter().enumerate() {
            let front = raster::mesh_coverage(&mesh, cam, 97, 83);
            let covered = front.iter().filter(|&&c| c > 0).count();
            assert!(
                covered > 500,
                "{name} view {k}: only {covered} pixels covered"
            );
            if convex {
                let twice = front.iter().filter(|&&c| c > 1).count();
                assert_eq!(
                    twice, 0,
                    "{name} view {k}: pixels covered twice by front faces"
                );
            }
            let both = raster::mesh_coverage(
                &Mesh {
                    closed: false,
                    ..mesh.clone()
                },
                cam,
                97,
                83,
            );
            for (i, (&f, &b)) in front.iter().zip(&both).enumerate() {
                assert_eq!(
                    b,
                    2 * f,
                    "{name} view {k}: pixel {i} front {f}, front+back {b}"
                );
            }
        }
    }
}

/// A quad that overfills the screen, rotated about the image centre from 0° to 90°: no hole along the diagonal,
/// no double coverage, at every angle (including the exact axis-aligned and 45° cases).
#[test]
fn rotated_fullscreen_quad_has_no_hole_or_overlap() {
    let (w, h) = (64u32, 48u32);
    let c = [f64::from(w) / 2.0, f64::from(h) / 2.0];
    let mut angles: Vec<f64> = (0..=90).map(f64::from).collect();
    angles.extend([0.5, 22.5, 44.999, 45.001, 89.99, 33.3333]);
    for deg in angles {
        let (s, co) = deg.to_radians().sin_cos();
        let r = 50.0;
        let p = [[-r, -r], [r, -r], [r, r], [-r, r]]
            .map(|[x, y]| [c[0] + co * x - s * y, c[1] + s * x + co * y]);
        let tris = [tri(p[0], p[1], p[2]), tri(p[0], p[2], p[3])];
        let counts = raster::coverage(w, h, &tris);
        if let Some(i) = counts.iter().position(|&n| n != 1) {
            panic!(
                "{deg}°: pixel ({}, {}) covered {} times",
                i as u32 % w,
                i as u32 / w,
                counts[i]
            );
        }
    }
}

/// Coverage of a triangle does not depend on which vertex comes first, on its winding, or (up to the same
/// shift) on a whole-pixel translation.
#[test]
fn coverage_ignores_vertex_order_winding_and_pixel_shifts() {
    let mut rng = Rng(11);
    let grid = |rng: &mut Rng| (rng.range(4.0, 40.0) * 64.0).round() / 64.0;
    for _ in 0..300 {
        let t = [0; 3].map(|_| [grid(&mut rng), grid(&mut rng)]);
        let base = raster::coverage(48, 48, &[tri(t[0], t[1], t[2])]);
        for order in [[1, 2, 0], [2, 0, 1], [0, 2, 1], [2, 1, 0], [1, 0, 2]] {
            let c = raster::coverage(48, 48, &[tri(t[order[0]], t[order[1]], t[order[2]])]);
            assert_eq!(c, base, "triangle {t:?} in order {order:?}");
        }
        for (dx, dy) in [(1i32, 0i32), (0, 1), (3, -2), (-4, 3)] {
            let moved = t.map(|p| [p[0] + f64::from(dx), p[1] + f64::from(dy)]);
            let c = raster::coverage(48, 48, &[tri(moved[0], moved[1], moved[2])]);
            for y in 0..48i32 {
                for x in 0..48i32 {
                    let (sx, sy) = (x - dx, y - dy);
                    let expect = if (0..48).contains(&sx) && (0..48).contains(&sy) {
                        base[(sy * 48 + sx) as usize]
                    } else {
                        0
                    };
                    assert_eq!(
                        c[(y * 48 + x) as usize],
                        expect,
                        "triangle {t:?} shifted by ({dx}, {dy})"
                    );
                }
            }
        }
    }
}

/// Slivers 0.01 px and 0.001 px wide between two fans: no panic, and the pixel centres along the sliver (which
/// lie exactly on its long edges) are still covered exactly once.
#[test]
fn slivers_keep_shared_edges_exact() {
    for width in [0.01, 0.001, 1e-6] {
        let n = 10;
        let p: Vec<[f64; 2]> = (0..=n)
            .map(|i| [4.5 + 5.0 * f64::from(i), 4.5 + 5.0 * f64::from(i)])
            .collect();
        let q: Vec<[f64; 2]> = p.iter().map(|v| [v[0] + width, v[1] - width]).collect();
        let (c1, c2) = ([2.0, 60.0], [60.0, 2.0]);
        let mut tris = Vec::new();
        for i in 0..n as usize {
            tris.push(tri(c1, p[i], p[i + 1]));
            tris.push(tri(p[i], q[i], p[i + 1]));
            tris.push(tri(p[i + 1], q[i], q[i + 1]));
            tris.push(tri(c2, q[i + 1], q[i]));
        }
        let counts = raster::coverage(64, 64, &tris);
        let boundary = [c1, p[0], q[0], c2, q[n as usize], p[n as usize]];
        assert_covers_once(&counts, 64, &boundary, &format!("sliver width {width}"));
        for k in 5..54 {
            assert_eq!(
                counts[k * 64 + k],
                1,
                "sliver width {width}: diagonal pixel {k} not covered once"
            );
        }
    }
}

/// Vertices far off-screen (±1e5 px: inside the guard band, straight to fixed point; ±1e7 and ±1e12 px: clipped
/// against the guard band first) still cover the screen exactly once, with no overflow.
#[test]
fn huge_coordinates_cover_exactly_once() {
    for r in [1e5, 3.3e6, 1e7, 1e12] {
        let p = [[-r, -r * 0.7], [r, -r], [r * 0.9, r], [-r, r * 1.1]];
        let tris = [tri(p[0], p[1], p[2]), tri(p[0], p[2], p[3])];
        let counts = raster::coverage(50, 40, &tris);
        assert!(counts.iter().all(|&c| c == 1), "corners at ±{r} px");
    }
    // A long thin diagonal band across the screen from far away: covered pixels are contiguous per row.
    let tris = [tri([-1e5, -1e5 + 3.0], [1e5, 1e5 + 3.0], [1e5, 1e5 - 3.0])];
    let counts = raster::coverage(50, 40, &tris);
    assert!(counts.contains(&1) && counts.iter().all(|&c| c <= 1));
}

/// Degenerate input covers nothing and never panics: zero area, NaN and infinite vertices, repeated points.
#[test]
fn degenerate_screen_triangles_cover_nothing() {
    let nan = f32::NAN;
    let tris = [
        [[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]],
        [[3.0, 3.0], [3.0, 3.0], [3.0, 3.0]],
        [[nan, 1.0], [20.0, 1.0], [1.0, 20.0]],
        [[f32::INFINITY, 1.0], [20.0, 1.0], [1.0, 20.0]],
        [[1.0, 1.0], [1.0 + 1e-4, 1.0], [1.0, 1.0 + 1e-4]],
    ];
    assert!(raster::coverage(32, 32, &tris).iter().all(|&c| c == 0));
    assert!(raster::coverage(0, 32, &tris).is_empty());
}

// ---------------------------------------------------------------------------------------------------------------
// Interpolation
// ---------------------------------------------------------------------------------------------------------------

/// Perspective-correct weights equal the textbook formula `u = Σ λ_i u_i / w_i ÷ Σ λ_i / w_i` (λ the screen-space
/// barycentrics) at every pixel centre inside, for w from 0.1 to 8.
#[test]
fn perspective_weights_match_screen_space_formula() {
    let (w, h) = (64u32, 48u32);
    let screen = [[5.3, 4.1], [58.2, 12.7], [20.9, 44.4]];
    let u = [0.0, 1.0, 0.25];
    for ws in [
        [1.0, 1.0, 1.0],
        [0.1, 1.0, 8.0],
        [8.0, 0.1, 1.0],
        [0.5, 2.0, 4.0],
        [3.0, 7.5, 0.2],
    ] {
        let clip = [0, 1, 2].map(|i| {
            let [sx, sy]: [f64; 2] = screen[i];
            let ndc = [2.0 * sx / f64::from(w) - 1.0, 1.0 - 2.0 * sy / f64::from(h)];
            let wi = ws[i];
            Vec4::new(
                (ndc[0] * wi) as f32,
                (ndc[1] * wi) as f32,
                (0.5 * wi) as f32,
                wi as f32,
            )
        });
        let planes = PerspectivePlanes::new(clip, w, h).expect("non-degenerate");
        let area = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
            (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        };
        let total = area(screen[0], screen[1], screen[2]);
        let mut checked = 0;
        for y in 0..h as i32 {
            for x in 0..w as i32 {
                let p = [f64::from(x) + 0.5, f64::from(y) + 0.5];
                let l = [
                    area(p, screen[1], screen[2]) / total,
                    area(screen[0], p, screen[2]) / total,
                    area(screen[0], screen[1], p) / total,
                ];
                if l.iter().any(|&v| v < 1e-3) {
                    continue;
                }
                let den: f64 = (0..3).map(|i| l[i] / ws[i]).sum();
                let expect: f64 = (0..3).map(|i| l[i] * u[i] / ws[i]).sum::<f64>() / den;
                let got = planes.weights(x, y);
                let value: f64 = (0..3).map(|i| f64::from(got[i]) * u[i]).sum();
                assert!(
                    (value - expect).abs() < 2e-4,
                    "w {ws:?} at ({x}, {y}): {value} vs {expect}"
                );
                assert!((got.iter().sum::<f32>() - 1.0).abs() < 1e-5);
                checked += 1;
            }
        }
        assert!(checked > 500);
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Clipping
// ---------------------------------------------------------------------------------------------------------------

/// A camera at eye height 1 looking at the horizon.
fn horizon_camera() -> Camera {
    Camera {
        eye: Vec3::new(0.0, 1.0, 0.0),
        target: Vec3::new(0.0, 1.0, -1.0),
        up: Vec3::Y,
        projection: perspective(),
        near: 0.1,
        far: 100.0,
    }
}

fn quad_mesh(p: [[f32; 3]; 4], closed: bool) -> Mesh {
    let a = Vec3::from(p[0]);
    let n = (Vec3::from(p[1]) - a)
        .cross(Vec3::from(p[2]) - a)
        .normalize()
        .to_array();
    Mesh {
        positions: p.to_vec(),
        normals: vec![n; 4],
        uvs: vec![],
        indices: vec![0, 1, 2, 0, 2, 3],
        closed,
    }
}

/// A floor reaching from behind the camera to far ahead: clipped at the near plane it shows only below the
/// horizon (a vertex behind the eye projected without clipping would land above it).
#[test]
fn floor_crossing_the_near_plane_is_drawn_only_in_front() {
    let floor = quad_mesh(
        [
            [-20.0, 0.0, 10.0],
            [20.0, 0.0, 10.0],
            [20.0, 0.0, -50.0],
            [-20.0, 0.0, -50.0],
        ],
        false,
    );
    let cam = horizon_camera();
    let (w, h) = (80u32, 60u32);
    let ids = raster::visibility(&floor, &cam, w, h);
    for y in 0..h / 2 {
        for x in 0..w {
            assert_eq!(
                ids[(y * w + x) as usize],
                NO_TRIANGLE,
                "pixel ({x}, {y}) above the horizon drawn"
            );
        }
    }
    for x in 0..w {
        assert_ne!(
            ids[((h - 1) * w + x) as usize],
            NO_TRIANGLE,
            "bottom row pixel {x} not drawn"
        );
    }
    for mode in Shading::ALL {
        let (img, stats) = render(&floor, &cam, &lighting(&cam), &opts(w, h, mode));
        assert_finite(&img, "floor");
        assert_eq!(stats.triangles_drawn, 2);
    }
}

/// The near and far planes clip by view depth: with near = 5 and far = 20 the floor shows exactly in the rows
/// whose line of sight meets it between those depths (rows nearer than the near plane and farther than the far
/// plane stay empty).
#[test]
fn near_and_far_planes_clip_the_floor_by_depth() {
    let floor = quad_mesh(
        [
            [-200.0, 0.0, 10.0],
            [200.0, 0.0, 10.0],
            [200.0, 0.0, -500.0],
            [-200.0, 0.0, -500.0],
        ],
        false,
    );
    let cam = Camera {
        near: 5.0,
        far: 20.0,
        ..horizon_camera()
    };
    let (w, h) = (40u32, 120u32);
    let ids = raster::visibility(&floor, &cam, w, h);
    let tan_half = (0.5 * Camera::DEFAULT_FOV_Y_DEG).to_radians().tan();
    let (mut drawn, mut empty) = (0, 0);
    for y in 0..h {
        // The view depth at which this row's centre line meets the floor (eye height 1).
        let down =
            (f64::from(y) + 0.5 - f64::from(h) / 2.0) / (f64::from(h) / 2.0) * f64::from(tan_half);
        let depth = if down > 0.0 {
            1.0 / down
        } else {
            f64::INFINITY
        };
        let row = &ids[(y * w) as usize..((y + 1) * w) as usize];
        if !(4.8..=21.0).contains(&depth) {
            assert!(
                row.iter().all(|&t| t == NO_TRIANGLE),
                "row {y} (depth {depth:.2}) drawn"
            );
            empty += 1;
        } else if (5.2..19.0).contains(&depth) {
            assert!(
                row.iter().all(|&t| t != NO_TRIANGLE),
                "row {y} (depth {depth:.2}) not drawn"
            );
            drawn += 1;
        }
    }
    assert!(
        drawn > 10 && empty > 10,
        "{drawn} drawn rows, {empty} empty rows"
    );
}

/// Top-left rule: a square whose corners are pixel centres owns its top row and left column of centres, not its
/// bottom row or right column.
#[test]
fn top_left_rule_owns_top_and_left_edges() {
    let (a, b) = (2.5, 6.5);
    let tris = [tri([a, a], [b, a], [b, b]), tri([a, a], [b, b], [a, b])];
    let counts = raster::coverage(10, 10, &tris);
    for y in 0..10 {
        for x in 0..10 {
            let want = u32::from((2..6).contains(&x) && (2..6).contains(&y));
            assert_eq!(counts[y * 10 + x], want, "pixel ({x}, {y})");
        }
    }
}

/// A triangle wholly behind the eye — whose naive projection would cover the middle of the screen — draws
/// nothing.
#[test]
fn triangle_behind_the_eye_draws_nothing() {
    let cam = horizon_camera();
    let m = Mesh {
        positions: vec![[-1.0, 0.0, 3.0], [1.0, 0.0, 3.0], [0.0, 2.0, 3.0]],
        normals: vec![[0.0, 0.0, 1.0]; 3],
        uvs: vec![],
        indices: vec![0, 1, 2],
        closed: false,
    };
    assert!(
        raster::visibility(&m, &cam, 40, 30)
            .iter()
            .all(|&t| t == NO_TRIANGLE)
    );
    let (img, stats) = render(&m, &cam, &lighting(&cam), &opts(40, 30, Shading::Phong));
    assert_eq!(
        stats,
        RenderStats {
            triangles: 1,
            triangles_drawn: 0,
            shaded_pixels: 0
        }
    );
    assert!(
        img.pixels
            .iter()
            .all(|&p| p == RenderOptions::DEFAULT_BACKGROUND.to_array())
    );
}

/// A quad much larger than the view right in front of the camera (vertices millions of pixels off-screen)
/// fills the image, lit, with no NaN.
#[test]
fn huge_quad_in_front_of_the_camera_fills_the_image() {
    let cam = horizon_camera();
    let q = quad_mesh(
        [
            [-3000.0, -3000.0, -2.0],
            [3000.0, -3000.0, -2.0],
            [3000.0, 3000.0, -2.0],
            [-3000.0, 3000.0, -2.0],
        ],
        false,
    );
    for mode in Shading::ALL {
        let (img, stats) = render(&q, &cam, &lighting(&cam), &opts(40, 30, mode));
        assert_finite(&img, "huge quad");
        assert_eq!(stats.shaded_pixels, 40 * 30, "{mode}");
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Shading
// ---------------------------------------------------------------------------------------------------------------

/// Faceted: every pixel of a triangle has exactly that triangle's colour (one lighting evaluation per
/// triangle, at its centroid, with the face normal).
#[test]
fn faceted_gives_one_colour_per_triangle() {
    let mesh = revolved_sphere(16, 9);
    let cam = framing(&mesh);
    let light = lighting(&cam);
    let (img, _) = render(&mesh, &cam, &light, &opts(96, 96, Shading::Faceted));
    let ids = raster::visibility(&mesh, &cam, 96, 96);
    let mut seen = std::collections::HashMap::new();
    for (i, &t) in ids.iter().enumerate() {
        if t == NO_TRIANGLE {
            continue;
        }
        let c = *seen.entry(t).or_insert(img.pixels[i]);
        assert_eq!(c, img.pixels[i], "triangle {t}: two colours");
    }
    assert!(seen.len() > 50);
    for (&t, &c) in &seen {
        let [a, b, d] = mesh
            .triangle(t as usize)
            .map(|i| Vec3::from(mesh.positions[i as usize]));
        let n = (b - a).cross(d - a).normalize();
        let expect = light.shade((a + b + d) / 3.0, n);
        assert!(
            (Vec3::from(c) - expect).abs().max_element() < 1e-5,
            "triangle {t}: {c:?} vs {expect}"
        );
    }
}

/// The perspective-correct weights the renderer interpolates with at the centre of pixel `(x, y)`, by the
/// textbook formula `λ_i / w_i ÷ Σ λ_j / w_j`, with `λ` the screen-space barycentrics of the triangle's
/// vertices *as snapped* to the 1/256-pixel grid (the triangle coverage draws). The projection repeats the
/// vertex stage's f32 operations (viewport · view-projection, then the divide) so the snapped positions agree
/// exactly.
fn snapped_weights(cam: &Camera, p: [Vec3; 3], w: u32, h: u32, x: i32, y: i32) -> [f64; 3] {
    let (hw, hh) = (0.5 * w as f32, 0.5 * h as f32);
    let viewport = glam::Mat4::from_cols(
        Vec4::new(hw, 0.0, 0.0, 0.0),
        Vec4::new(0.0, -hh, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0, 0.0),
        Vec4::new(hw, hh, 0.0, 1.0),
    );
    let m = viewport * cam.view_projection(w as f32 / h as f32);
    let snap = |v: f32| {
        let r = f64::from(v) * 256.0;
        (r + 0.5f64.copysign(r)).trunc() / 256.0
    };
    let q = p.map(|p| m * p.extend(1.0));
    let s = q.map(|q| [snap(q.x / q.w), snap(q.y / q.w)]);
    let area = |a: [f64; 2], b: [f64; 2], c: [f64; 2]| {
        (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
    };
    let c = [f64::from(x) + 0.5, f64::from(y) + 0.5];
    let lw = [
        area(c, s[1], s[2]) / f64::from(q[0].w),
        area(s[0], c, s[2]) / f64::from(q[1].w),
        area(s[0], s[1], c) / f64::from(q[2].w),
    ];
    let total: f64 = lw.iter().sum();
    lw.map(|v| v / total)
}

/// Gouraud: the colour at a pixel is the perspective-correct blend of the three vertex lightings (weights of the
/// snapped triangle, [`snapped_weights`], to 1e-4), so at a pixel whose centre is (nearly) a vertex it is that
/// vertex's `shade()`: off by at most the other weights times the colour differences along the triangle.
#[test]
fn gouraud_at_a_vertex_pixel_equals_the_vertex_lighting() {
    let mesh = revolved_sphere(24, 13);
    let (w, h) = (160u32, 160u32);
    let cam = framing(&mesh);
    let light = lighting(&cam);
    let (img, _) = render(&mesh, &cam, &light, &opts(w, h, Shading::Gouraud));
    let ids = raster::visibility(&mesh, &cam, w, h);
    let vertex_color =
        |v: usize| light.shade(Vec3::from(mesh.positions[v]), Vec3::from(mesh.normals[v]));
    let mut near_vertex = 0;
    let mut blended = 0;
    for (i, &t) in ids.iter().enumerate() {
        if t == NO_TRIANGLE {
            continue;
        }
        let vs = mesh.triangle(t as usize).map(|v| v as usize);
        let p = vs.map(|v| Vec3::from(mesh.positions[v]));
        let (x, y) = ((i % w as usize) as i32, (i / w as usize) as i32);
        let l = snapped_weights(&cam, p, w, h, x, y).map(|v| v as f32);
        let colors = vs.map(vertex_color);
        let blend: Vec3 = (0..3).map(|k| colors[k] * l[k]).sum();
        let got = Vec3::from(img.pixels[i]);
        assert!(
            (got - blend).abs().max_element() < 1e-4,
            "pixel {i}: {got} vs blend {blend}"
        );
        blended += 1;
        for k in 0..3 {
            if l[k] > 0.97 {
                let spread = (0..3)
                    .map(|j| (colors[j] - colors[k]).abs().max_element())
                    .fold(0.0, f32::max);
                let off = (got - colors[k]).abs().max_element();
                assert!(
                    off <= (1.0 - l[k]) * spread + 1e-5,
                    "pixel {i} at vertex {}: {got} vs {}",
                    vs[k],
                    colors[k]
                );
                near_vertex += 1;
            }
        }
    }
    assert!(
        blended > 3000 && near_vertex >= 5,
        "{blended} pixels, {near_vertex} next to a vertex"
    );
}

/// Phong with a point light and a local viewer interpolates positions: at each pixel the colour equals shade()
/// of the interpolated position and renormalised interpolated normal — checked against a pixel's own triangle.
#[test]
fn phong_lights_the_interpolated_normal_and_position() {
    let mesh = uv_sphere(1.0, 24, 12);
    let (w, h) = (64u32, 64u32);
    let cam = framing(&mesh);
    let light = local_lighting(&cam);
    let (img, _) = render(&mesh, &cam, &light, &opts(w, h, Shading::Phong));
    let ids = raster::visibility(&mesh, &cam, w, h);
    let stage = raster::FrameShading::new(&mesh, &light, Shading::Phong);
    let m = cam.view_projection(1.0);
    let mut checked = 0;
    for (i, &t) in ids.iter().enumerate() {
        if t == NO_TRIANGLE {
            continue;
        }
        let clip = mesh
            .triangle(t as usize)
            .map(|v| m * Vec3::from(mesh.positions[v as usize]).extend(1.0));
        let planes = PerspectivePlanes::new(clip, w, h).unwrap();
        let l = planes.weights((i % w as usize) as i32, (i / w as usize) as i32);
        let expect = stage.color(t as usize, l, false);
        // The same formula by hand.
        let vs = mesh.triangle(t as usize).map(|v| v as usize);
        let n = (0..3)
            .map(|k| Vec3::from(mesh.normals[vs[k]]) * l[k])
            .sum::<Vec3>()
            .normalize();
        let p = (0..3)
            .map(|k| Vec3::from(mesh.positions[vs[k]]) * l[k])
            .sum::<Vec3>();
        assert!((expect - light.shade(p, n)).abs().max_element() < 1e-4);
        assert!(
            (Vec3::from(img.pixels[i]) - expect).abs().max_element() < 1e-3,
            "pixel {i}"
        );
        checked += 1;
    }
    assert!(checked > 600, "only {checked} pixels");
}

/// Closed meshes cull back faces: every visible triangle faces the camera.
#[test]
fn closed_mesh_shows_only_faces_toward_the_camera() {
    let mesh = vase(32);
    let cam = framing(&mesh);
    let ids = raster::visibility(&mesh, &cam, 120, 120);
    let mut n = 0;
    for &t in ids.iter().filter(|&&t| t != NO_TRIANGLE) {
        let [a, b, c] = mesh
            .triangle(t as usize)
            .map(|i| Vec3::from(mesh.positions[i as usize]));
        assert!(
            (b - a).cross(c - a).dot(cam.eye - a) > 0.0,
            "back face {t} visible"
        );
        n += 1;
    }
    assert!(n > 1000);
}

/// Open surfaces are two-sided: a quad seen from behind is drawn, lit with the normal turned toward the viewer;
/// the same quad marked closed is culled.
#[test]
fn open_surface_back_side_is_lit_with_the_flipped_normal() {
    let cam = horizon_camera();
    // Facing away from the camera (normal −z, camera looks along −z from z = 0).
    let q = quad_mesh(
        [
            [-1.0, 0.0, -3.0],
            [-1.0, 2.0, -3.0],
            [1.0, 2.0, -3.0],
            [1.0, 0.0, -3.0],
        ],
        false,
    );
    assert!(q.normals[0][2] < 0.0);
    let light = Lighting {
        lights: vec![Light {
            kind: LightKind::Directional { direction: Vec3::Z },
            color: Vec3::ONE,
        }],
        ..lighting(&cam)
    };
    for mode in Shading::ALL {
        let (img, stats) = render(&q, &cam, &light, &opts(40, 30, mode));
        assert!(stats.shaded_pixels > 50, "{mode}");
        let c = Vec3::from(img.get(20, 20));
        let expect = light.shade(Vec3::new(0.0, 1.0, -3.0), Vec3::Z);
        assert!(
            (c - expect).abs().max_element() < 1e-4,
            "{mode}: {c} vs {expect} (lit from the front side)"
        );
        let (_, culled) = render(
            &Mesh {
                closed: true,
                ..q.clone()
            },
            &cam,
            &light,
            &opts(40, 30, mode),
        );
        assert_eq!(
            culled.shaded_pixels, 0,
            "{mode}: a back face of a closed mesh was drawn"
        );
    }
}

/// The stats count what was submitted, drawn and shaded; shaded pixels are exactly the visible ones.
#[test]
fn stats_count_triangles_and_shaded_pixels() {
    let mesh = revolved_sphere(24, 13);
    let cam = framing(&mesh);
    let (img, stats) = render(
        &mesh,
        &cam,
        &lighting(&cam),
        &opts(90, 70, Shading::Gouraud),
    );
    let ids = raster::visibility(&mesh, &cam, 90, 70);
    assert_eq!(stats.triangles, mesh.triangle_count());
    assert!(stats.triangles_drawn > 0 && stats.triangles_drawn < mesh.triangle_count());
    let visible = ids.iter().filter(|&&t| t != NO_TRIANGLE).count() as u64;
    assert_eq!(stats.shaded_pixels, visible);
    let bg = RenderOptions::DEFAULT_BACKGROUND.to_array();
    for (p, &t) in img.pixels.iter().zip(&ids) {
        if t == NO_TRIANGLE {
            assert_eq!(*p, bg);
        }
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Robustness
// ---------------------------------------------------------------------------------------------------------------

/// No render writes NaN or infinity: NaN and infinite vertices, zero and NaN normals, out-of-range indices,
/// degenerate triangles, extreme shininess, light behind the viewer, a camera inside the mesh.
#[test]
fn no_nan_in_any_render() {
    let mut bad = uv_sphere(1.0, 12, 6);
    bad.closed = false;
    bad.positions[5] = [f32::NAN, 0.0, 0.0];
    bad.positions[9] = [f32::INFINITY, 1.0, 0.0];
    bad.normals[14] = [0.0; 3];
    bad.normals[15] = [f32::NAN; 3];
    bad.indices.extend([0, 1, 9999, 3, 3, 3, 1, 2]); // out of range, repeated, and a partial triangle
    bad.positions.push([0.5, 0.5, 0.5]);
    let sphere = uv_sphere(1.0, 12, 6);
    let cam = framing(&sphere);
    let inside = Camera {
        eye: Vec3::new(0.1, 0.0, 0.2),
        target: Vec3::new(0.0, 0.0, -1.0),
        ..cam
    };
    let edge_on = Camera {
        eye: Vec3::new(0.0, 0.0, 5.0),
        target: Vec3::new(0.0, 0.0, 5.0),
        ..cam
    };
    let mut lights = vec![lighting(&cam), local_lighting(&cam)];
    let mut behind = lighting(&cam);
    behind.lights[0].kind = LightKind::Directional {
        direction: -cam.toward_eye(),
    };
    behind.material.shininess = 0.0;
    lights.push(behind);
    let mut sharp = local_lighting(&cam);
    sharp.material.shininess = 1e6;
    lights.push(sharp);
    for mesh in [
        &bad,
        &sphere,
        &Mesh {
            closed: false,
            ..sphere.clone()
        },
    ] {
        for cam in [&cam, &inside, &edge_on] {
            for light in &lights {
                for mode in Shading::ALL {
                    let (img, _) = render(mesh, cam, light, &opts(48, 40, mode));
                    assert_finite(&img, &format!("{mode}"));
                }
            }
        }
    }
    // Inside a closed mesh every face is a back face: the background.
    let (_, stats) = render(&sphere, &inside, &lights[0], &opts(48, 40, Shading::Phong));
    assert_eq!(stats.shaded_pixels, 0);
    // A NaN background is sanitised too.
    let o = RenderOptions {
        background: Vec3::NAN,
        ..opts(8, 8, Shading::Faceted)
    };
    assert!(o.validate().is_err());
    assert_finite(&render(&sphere, &cam, &lights[0], &o).0, "nan background");
}

/// Sizes: zero gives an empty image without panicking, `validate` explains out-of-range sizes.
#[test]
fn zero_and_oversized_images_are_handled() {
    let mesh = uv_sphere(1.0, 8, 4);
    let cam = framing(&mesh);
    let (img, stats) = render(&mesh, &cam, &lighting(&cam), &opts(0, 10, Shading::Phong));
    assert!(img.pixels.is_empty() && stats.shaded_pixels == 0);
    assert!(opts(0, 10, Shading::Phong).validate().is_err());
    assert!(
        opts(raster::MAX_DIMENSION + 1, 10, Shading::Phong)
            .validate()
            .is_err()
    );
    assert!(RenderOptions::default().validate().is_ok());
}

/// Shading names parse back (any case) and unknown names list the three choices.
#[test]
fn shading_names_round_trip() {
    for m in Shading::ALL {
        assert_eq!(m.name().parse::<Shading>(), Ok(m));
        assert_eq!(m.name().to_uppercase().parse::<Shading>(), Ok(m));
    }
    let err = "flat".parse::<Shading>().unwrap_err().to_string();
    assert!(
        err.contains("faceted") && err.contains("gouraud") && err.contains("phong"),
        "{err}"
    );
}

/// The image is bit-identical whatever the number of threads (bands are independent and ordered).
#[test]
fn render_is_identical_for_any_thread_count() {
    let mesh = vase(48);
    let cam = framing(&mesh);
    let light = local_lighting(&cam);
    for mode in Shading::ALL {
        let o = opts(128, 100, mode);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| render(&mesh, &cam, &light, &o))
        };
        let (one, s1) = run(1);
        for threads in [2, 3, 7] {
            let (many, s) = run(threads);
            assert_eq!(s, s1, "{mode} stats with {threads} threads");
            assert!(
                one.pixels == many.pixels,
                "{mode}: {threads} threads differ from 1"
            );
        }
    }
}

/// `render_into` a reused image gives exactly `render`'s image and stats: into an image of the right size
/// holding another frame, into one of another size, and again into itself (nothing from the previous frame
/// survives where the new one shows background).
#[test]
fn render_into_a_reused_image_equals_render() {
    let (vase, bowl) = (vase(40), bowl(40));
    let mut img = Image::filled(3, 2, [f32::NAN; 3]);
    for mode in Shading::ALL {
        // Each size in turn: the first render makes a new buffer, the next ones reuse it holding the previous
        // mesh's frame (the last one its own).
        for (w, h) in [(96, 80), (64, 90)] {
            for (what, mesh) in [
                ("vase", &vase),
                ("bowl", &bowl),
                ("vase again", &vase),
                ("vase once more", &vase),
            ] {
                let cam = framing(mesh);
                let light = lighting(&cam);
                let prepared = PreparedLighting::new(&light);
                let o = opts(w, h, mode);
                let (want, want_stats) = render(mesh, &cam, &light, &o);
                let stats = raster::render_into(&mut img, mesh, &cam, &prepared, &o);
                assert_eq!(stats, want_stats, "{mode} {what} {w}x{h}");
                assert!(
                    want_stats.shaded_pixels > 500,
                    "{mode} {what}: nothing drawn"
                );
                assert_eq!((img.width, img.height), (w, h));
                assert!(
                    img.pixels == want.pixels,
                    "{mode} {what} {w}x{h}: images differ"
                );
            }
        }
    }
}

/// A custom shader plugs in through `render_with` and sees normals facing the viewer.
#[test]
fn custom_shader_plugs_in() {
    struct Normals;
    impl SurfaceShader for Normals {
        fn shade(&self, _p: Vec3, n: Vec3) -> Vec3 {
            n * 0.5 + Vec3::splat(0.5)
        }
        fn needs_position(&self) -> bool {
            false
        }
    }
    let mesh = bowl(24);
    let cam = framing(&mesh);
    let (img, stats) = render_with(&mesh, &cam, &Normals, &opts(64, 64, Shading::Phong));
    assert!(stats.shaded_pixels > 500);
    let ids = raster::visibility(&mesh, &cam, 64, 64);
    for (i, &t) in ids.iter().enumerate() {
        if t == NO_TRIANGLE {
            continue;
        }
        let n = Vec3::from(img.pixels[i]) * 2.0 - Vec3::ONE;
        let [a, b, c] = mesh
            .triangle(t as usize)
            .map(|i| Vec3::from(mesh.positions[i as usize]));
        let f = (b - a).cross(c - a);
        let toward = if f.dot(cam.eye - a) > 0.0 { f } else { -f };
        // The shaded normal is on the viewer's side of the face: inside the bowl it was flipped.
        assert!(
            n.dot(toward) > 0.0,
            "pixel {i}: normal {n} is on the far side of face {t}"
        );
    }
}

// ---------------------------------------------------------------------------------------------------------------
// Reference images
// ---------------------------------------------------------------------------------------------------------------

fn reference_path(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/images")
        .join(format!("{name}.png"))
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let file = std::io::BufReader::new(std::fs::File::open(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (run with REVOLVE_BLESS=1 to create it)",
            path.display()
        )
    }));
    let mut reader = png::Decoder::new(file).read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size().unwrap()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

fn check_reference(name: &str, img: &Image) {
    let path = reference_path(name);
    if std::env::var_os("REVOLVE_BLESS").is_some_and(|v| v == "1") {
        img.save_png(&path, false).unwrap();
        return;
    }
    let (w, h, want) = read_png(&path);
    assert_eq!((w, h), (img.width, img.height), "{name}: size");
    let got = img.to_rgb8(false);
    let mut outliers = 0;
    for (i, (g, r)) in got.chunks(3).zip(want.chunks(3)).enumerate() {
        let d = g.iter().zip(r).map(|(a, b)| a.abs_diff(*b)).max().unwrap();
        if d > IMAGE_CHANNEL_TOLERANCE {
            outliers += 1;
            assert!(
                outliers as f64 <= IMAGE_OUTLIER_FRACTION * f64::from(w * h),
                "{name}: pixel ({}, {}) is {g:?}, reference {r:?} ({outliers} pixels off so far)",
                i as u32 % w,
                i as u32 / w
            );
        }
    }
}

/// Each shading mode of a coarse revolved sphere and of a two-sided open bowl matches its reference image.
#[test]
fn reference_images_match_for_each_mode() {
    let sphere = revolved_sphere(16, 9);
    let bowl = bowl(20);
    for (name, mesh) in [("sphere", &sphere), ("bowl", &bowl)] {
        // The sphere framed by its own radius (the bounding box's would leave it small).
        let mut cam = if name == "sphere" {
            Camera::framing(Vec3::ZERO, 1.0, perspective())
        } else {
            framing(mesh)
        };
        if name == "bowl" {
            // From higher up, so the inside (back faces, drawn two-sided) shows.
            cam.eye = cam.target
                + (cam.eye - cam.target).length() * Vec3::new(0.3, 0.8, 0.52).normalize();
        }
        let light = if name == "bowl" {
            local_lighting(&cam)
        } else {
            lighting(&cam)
        };
        for mode in Shading::ALL {
            // A fixed background, so the references do not depend on the default.
            let o = RenderOptions {
                background: Vec3::splat(0.03),
                ..opts(96, 96, mode)
            };
            let (img, _) = render(mesh, &cam, &light, &o);
            assert_finite(&img, name);
            check_reference(&format!("{name}_{}", mode.name()), &img);
        }
    }
}
