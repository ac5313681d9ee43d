//! The wireframe overlay: painted pixels lie on the visible projected edges, every visible edge is drawn, hidden
//! edges and the background are left alone.

use glam::{Vec3, Vec4};
use revolve::raster::{self, NO_TRIANGLE};
use revolve::wireframe::{edge_pixels, overlay_wireframe};
use revolve::{Camera, Image, Mesh, Scene, Shading, render};

const W: u32 = 160;
const H: u32 = 120;
const INK: [f32; 3] = [1.0, 0.0, 1.0];

/// A closed octahedron with vertices at ±1 on each axis, CCW seen from outside, normals along the positions;
/// turned so that its +z vertex points 25° away from the default view direction (0.45, 0.55, 1): four faces
/// seen, none edge-on (that direction lies in the planes of two faces of the unturned one), and the hidden
/// edges project apart from the visible ones.
fn octahedron() -> Mesh {
    let view = Vec3::new(0.45, 0.55, 1.0).normalize();
    let turn = glam::Quat::from_rotation_arc(Vec3::Z, view)
        * glam::Quat::from_rotation_x(25f32.to_radians())
        * glam::Quat::from_rotation_z(10f32.to_radians());
    let positions: Vec<[f32; 3]> = [
        [1.0, 0.0, 0.0],
        [-1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, -1.0, 0.0],
        [0.0, 0.0, 1.0],
        [0.0, 0.0, -1.0],
    ]
    .map(|p| (turn * Vec3::from(p)).to_array())
    .to_vec();
    let mut indices = Vec::new();
    for (sx, sy, sz) in [
        (0, 2, 4),
        (1, 2, 4),
        (0, 3, 4),
        (1, 3, 4),
        (0, 2, 5),
        (1, 2, 5),
        (0, 3, 5),
        (1, 3, 5),
    ] {
        // (X, Y, Z) is CCW from outside in the all-positive octant; each negative axis mirrors the winding.
        let negatives = [sx, sy, sz].iter().filter(|&&v| v % 2 == 1).count();
        if negatives % 2 == 0 {
            indices.extend([sx, sy, sz]);
        } else {
            indices.extend([sx, sz, sy]);
        }
    }
    Mesh {
        normals: positions.clone(),
        positions,
        uvs: Vec::new(),
        indices,
        closed: true,
    }
}

/// One large open triangle, drawn two-sided.
fn big_triangle() -> Mesh {
    Mesh {
        positions: vec![[-1.0, -0.8, 0.0], [1.2, -0.5, 0.2], [-0.1, 1.0, -0.1]],
        normals: vec![[0.0, 0.0, 1.0]; 3],
        uvs: Vec::new(),
        indices: vec![0, 1, 2],
        closed: false,
    }
}

/// The render (faceted) of `mesh` framed by the default scene at `W × H`, before and after the overlay, with
/// the camera and the visibility ids.
fn overlaid(mesh: &Mesh) -> (Image, Image, Camera, Vec<u32>) {
    let mut scene = Scene::default();
    (scene.image.width, scene.image.height) = (W, H);
    let (camera, lighting, mut opts) = scene.resolve_mesh(mesh);
    opts.shading = Shading::Faceted;
    let (before, _) = render(mesh, &camera, &lighting, &opts);
    let mut after = before.clone();
    overlay_wireframe(&mut after, mesh, &camera, INK);
    let ids = raster::visibility(mesh, &camera, W, H);
    (before, after, camera, ids)
}

/// Pixel coordinates (x right, y down; pixel centres at `+0.5`) of a world point, as the rasterizer maps them.
fn project(camera: &Camera, p: [f32; 3]) -> [f32; 2] {
    let c = camera.view_projection(W as f32 / H as f32) * Vec4::from((Vec3::from(p), 1.0));
    [
        (c.x / c.w + 1.0) * 0.5 * W as f32,
        (1.0 - c.y / c.w) * 0.5 * H as f32,
    ]
}

/// A projected edge: its two ends in pixel coordinates.
type Segment = [[f32; 2]; 2];

fn distance_to_segment(p: [f32; 2], a: [f32; 2], b: [f32; 2]) -> f32 {
    let (d, q) = ([b[0] - a[0], b[1] - a[1]], [p[0] - a[0], p[1] - a[1]]);
    let t = ((q[0] * d[0] + q[1] * d[1]) / (d[0] * d[0] + d[1] * d[1]).max(1e-12)).clamp(0.0, 1.0);
    ((q[0] - t * d[0]).powi(2) + (q[1] - t * d[1]).powi(2)).sqrt()
}

/// The projected edges of the triangles that show at some pixel (for a convex mesh, wholly visible ones), and
/// those of the others.
fn edges(mesh: &Mesh, camera: &Camera, ids: &[u32]) -> (Vec<Segment>, Vec<Segment>) {
    let (mut seen, mut hidden) = (Vec::new(), Vec::new());
    for t in 0..mesh.triangle_count() {
        let v = mesh
            .triangle(t)
            .map(|i| project(camera, mesh.positions[i as usize]));
        let list = if ids.contains(&(t as u32)) {
            &mut seen
        } else {
            &mut hidden
        };
        list.extend([[v[0], v[1]], [v[1], v[2]], [v[2], v[0]]]);
    }
    (seen, hidden)
}

fn painted(before: &Image, after: &Image) -> Vec<bool> {
    before
        .pixels
        .iter()
        .zip(&after.pixels)
        .map(|(b, a)| {
            if a != b {
                assert_eq!(*a, INK, "a changed pixel has the overlay's colour");
            }
            a != b
        })
        .collect()
}

fn neighbours(i: usize) -> impl Iterator<Item = usize> {
    let (x, y, w) = (i % W as usize, i / W as usize, W as usize);
    [
        (x > 0).then(|| i - 1),
        (x + 1 < w).then(|| i + 1),
        (y > 0).then(|| i - w),
        (y + 1 < H as usize).then(|| i + w),
    ]
    .into_iter()
    .flatten()
}

/// On the octahedron: every painted pixel shows a triangle, has a 4-neighbour showing a different one (or the
/// background), and lies within a pixel of a visible projected edge; every visible edge is drawn along its
/// length; points of the hidden edges away from the visible ones stay unpainted; the background is untouched.
#[test]
fn octahedron_edges_are_painted_where_they_project() {
    let mesh = octahedron();
    let (before, after, camera, ids) = overlaid(&mesh);
    let paint = painted(&before, &after);
    assert_eq!(
        paint,
        edge_pixels(&ids, W),
        "the overlay paints edge_pixels"
    );
    let (seen, hidden) = edges(&mesh, &camera, &ids);
    let count = paint.iter().filter(|&&p| p).count();
    let length: f32 = seen
        .iter()
        .map(|[a, b]| (b[0] - a[0]).abs().max((b[1] - a[1]).abs()))
        .sum::<f32>()
        / 2.0; // each visible edge is listed by both of its (visible) triangles, or is the silhouette
    println!(
        "{count} pixels painted; {} visible triangles, {} hidden",
        seen.len() / 3,
        hidden.len() / 3
    );
    assert!(seen.len() / 3 >= 4 && !hidden.is_empty());
    assert!(
        count as f32 > 0.5 * length,
        "{count} painted for edges {length} pixels long"
    );
    for (i, &p) in paint.iter().enumerate() {
        if ids[i] == NO_TRIANGLE {
            assert_eq!(
                before.pixels[i], after.pixels[i],
                "background pixel {i} changed"
            );
            continue;
        }
        if !p {
            continue;
        }
        assert!(
            neighbours(i).any(|j| ids[j] != ids[i]),
            "pixel {i} is inside one triangle"
        );
        let c = [(i % W as usize) as f32 + 0.5, (i / W as usize) as f32 + 0.5];
        let d = seen
            .iter()
            .map(|&[a, b]| distance_to_segment(c, a, b))
            .fold(f32::INFINITY, f32::min);
        assert!(d <= 1.01, "pixel {i} is {d} pixels from every visible edge");
    }
    let near_paint = |q: [f32; 2], r: f32| {
        paint.iter().enumerate().any(|(i, &p)| {
            let c = [(i % W as usize) as f32 + 0.5, (i / W as usize) as f32 + 0.5];
            p && (c[0] - q[0]).hypot(c[1] - q[1]) <= r
        })
    };
    for &[a, b] in &seen {
        for k in 1..10 {
            let t = k as f32 / 10.0;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            assert!(
                near_paint(q, 1.5),
                "visible edge {a:?}-{b:?} is not drawn at {q:?}"
            );
        }
    }
    let mut tested = 0;
    for &[a, b] in &hidden {
        for k in 1..10 {
            let t = k as f32 / 10.0;
            let q = [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])];
            let clear = seen
                .iter()
                .map(|&[s, e]| distance_to_segment(q, s, e))
                .fold(f32::INFINITY, f32::min);
            if clear > 3.0 {
                tested += 1;
                assert!(
                    !near_paint(q, 1.5),
                    "hidden edge {a:?}-{b:?} is drawn at {q:?}"
                );
            }
        }
    }
    println!("{tested} points of hidden edges checked unpainted");
    assert!(
        tested > 5,
        "only {tested} points of hidden edges lie away from the visible ones"
    );
}

/// A single triangle has no inner edge: exactly its outline is painted, the triangle's pixels that have a
/// background 4-neighbour, and nothing inside or outside it.
#[test]
fn one_triangle_is_painted_only_on_its_outline() {
    let mesh = big_triangle();
    let (before, after, camera, ids) = overlaid(&mesh);
    let paint = painted(&before, &after);
    let outline: Vec<bool> = (0..ids.len())
        .map(|i| ids[i] == 0 && neighbours(i).any(|j| ids[j] == NO_TRIANGLE))
        .collect();
    let inside = ids.iter().filter(|&&id| id == 0).count();
    let count = paint.iter().filter(|&&p| p).count();
    assert!(inside > 1000, "the triangle covers {inside} pixels");
    assert!(
        ids.iter().enumerate().all(|(i, &id)| {
            let (x, y) = (i % W as usize, i / W as usize);
            id == NO_TRIANGLE
                || (1..W as usize - 1).contains(&x) && (1..H as usize - 1).contains(&y)
        }),
        "the triangle stays inside the image, so every side has a background neighbour"
    );
    assert_eq!(paint, outline);
    let (seen, _) = edges(&mesh, &camera, &ids);
    let perimeter: f32 = seen
        .iter()
        .map(|[a, b]| (b[0] - a[0]).hypot(b[1] - a[1]))
        .sum();
    println!(
        "{count} outline pixels for a perimeter of {perimeter:.1} pixels; {inside} pixels inside"
    );
    assert!(
        (0.7 * perimeter..1.5 * perimeter).contains(&(count as f32)),
        "{count} painted for a perimeter of {perimeter}"
    );
}

/// An empty mesh paints nothing, and neither does an image of a size the rasterizer would clamp.
#[test]
fn nothing_to_draw_paints_nothing() {
    let camera = Scene::default().resolve_mesh(&octahedron()).0;
    let mut img = Image::filled(W, H, [0.2; 3]);
    overlay_wireframe(&mut img, &Mesh::default(), &camera, INK);
    assert!(img.pixels.iter().all(|&p| p == [0.2; 3]));
    let mut empty = Image::filled(0, 0, [0.0; 3]);
    overlay_wireframe(&mut empty, &octahedron(), &camera, INK);
    assert!(empty.pixels.is_empty());
}
