//! Helpers shared by the integration tests; each test crate compiles this module on its own and uses only part
//! of it, hence the `dead_code` allowance.
//!
//! - [`cli`]: the harness of the tests that run the built `revolve` binary (only with the `cli` feature).
//! - Here: the checks and meshes the library tests share.

#![allow(dead_code)]

#[cfg(feature = "cli")]
mod cli;
#[cfg(feature = "cli")]
#[allow(unused_imports)]
pub use cli::*;

/// The signed area of the polygon through `pts` (closed implicitly), positive when counter-clockwise.
pub fn signed_area(pts: &[glam::DVec2]) -> f64 {
    let o = pts[0];
    let mut a = 0.0;
    for i in 1..pts.len().saturating_sub(1) {
        a += (pts[i] - o).perp_dot(pts[i + 1] - o);
    }
    0.5 * a
}

/// Asserts that `mesh` passes every structural check ([`revolve::Mesh::problems`]) and has triangles, naming
/// `what` in the failure.
pub fn sound(mesh: &revolve::Mesh, what: &str) {
    let p = mesh.problems(1e-6);
    assert!(p.is_empty(), "{what}: {p:?}");
    assert!(mesh.triangle_count() > 0, "{what}: empty");
}

/// The gallery's profiles (`profiles/*.txt`), sorted by name.
pub fn gallery_profiles() -> Vec<std::path::PathBuf> {
    let dir = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("profiles");
    let mut v: Vec<std::path::PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    v.sort();
    v
}

/// A vertex's bits, with −0 read as +0: equal exactly when two stored f32 triples are the same point.
pub fn vertex_bits(p: [f32; 3]) -> [u32; 3] {
    p.map(|c| (c + 0.0).to_bits())
}

/// An image's pixels as bits, to compare two renders bit for bit.
pub fn image_bits(img: &revolve::Image) -> Vec<[u32; 3]> {
    img.pixels.iter().map(|p| p.map(f32::to_bits)).collect()
}

/// The width and height of a PNG, which must be 8-bit RGB (what `revolve` writes).
pub fn png_size(bytes: Vec<u8>) -> (u32, u32) {
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().expect("a valid PNG");
    let info = reader.info();
    assert_eq!(info.color_type, png::ColorType::Rgb);
    assert_eq!(info.bit_depth, png::BitDepth::Eight);
    (info.width, info.height)
}

/// A closed UV sphere of `radius` about the origin built by hand, independent of `revolve()`: one vertex per
/// pole, a shared seam (watertight), `segments` around and `rings` from pole to pole, CCW from outside.
pub fn uv_sphere(radius: f32, segments: u32, rings: u32) -> revolve::Mesh {
    let mut m = revolve::Mesh {
        closed: true,
        ..revolve::Mesh::default()
    };
    let push = |m: &mut revolve::Mesh, phi: f64, theta: f64| {
        let (x, y) = (phi.sin(), phi.cos());
        let n = [
            (x * theta.cos()) as f32,
            y as f32,
            (-x * theta.sin()) as f32,
        ];
        m.positions.push(n.map(|c| c * radius));
        m.normals.push(n);
    };
    push(&mut m, 0.0, 0.0);
    for i in 1..rings {
        for j in 0..segments {
            let phi = std::f64::consts::PI * f64::from(i) / f64::from(rings);
            let theta = std::f64::consts::TAU * f64::from(j) / f64::from(segments);
            push(&mut m, phi, theta);
        }
    }
    push(&mut m, std::f64::consts::PI, 0.0);
    let south = m.positions.len() as u32 - 1;
    let at = |i: u32, j: u32| 1 + (i - 1) * segments + j % segments;
    for j in 0..segments {
        m.indices.extend([0, at(1, j), at(1, j + 1)]);
        for i in 1..rings - 1 {
            let (a, b, c, d) = (at(i, j), at(i + 1, j), at(i, j + 1), at(i + 1, j + 1));
            m.indices.extend([a, b, c, c, b, d]);
        }
        m.indices
            .extend([at(rings - 1, j), south, at(rings - 1, j + 1)]);
    }
    m
}

/// Reads back a glTF document (`.glb` bytes, or `.gltf` JSON with `buffer(uri)` giving an external buffer's bytes)
/// with the `gltf` crate, independent of revolve's importer; the file must hold one mesh of one triangle-list
/// primitive. Returns it as a [`revolve::Mesh`] (`closed` when its material is not double-sided) and the document.
pub fn read_gltf_bytes(
    bytes: &[u8],
    buffer: impl Fn(&str) -> Vec<u8>,
) -> (revolve::Mesh, gltf::Document) {
    let g = gltf::Gltf::from_slice(bytes).expect("the gltf crate accepts the file");
    let buffers: Vec<Vec<u8>> = g
        .document
        .buffers()
        .map(|b| match b.source() {
            gltf::buffer::Source::Bin => g.blob.clone().expect("GLB binary chunk"),
            gltf::buffer::Source::Uri(uri) => buffer(uri),
        })
        .collect();
    let doc = g.document.clone();
    assert_eq!(doc.meshes().count(), 1);
    let gmesh = doc.meshes().next().unwrap();
    assert_eq!(gmesh.primitives().count(), 1);
    let prim = gmesh.primitives().next().unwrap();
    assert_eq!(prim.mode(), gltf::mesh::Mode::Triangles);
    let reader = prim.reader(|b| buffers.get(b.index()).map(Vec::as_slice));
    let positions: Vec<[f32; 3]> = reader.read_positions().expect("POSITION").collect();
    let normals: Vec<[f32; 3]> = reader.read_normals().expect("NORMAL").collect();
    let uvs: Vec<[f32; 2]> = reader
        .read_tex_coords(0)
        .map(|t| t.into_f32().collect())
        .unwrap_or_default();
    let indices: Vec<u32> = reader.read_indices().expect("indices").into_u32().collect();
    let mesh = revolve::Mesh {
        positions,
        normals,
        uvs,
        indices,
        closed: !prim.material().double_sided(),
    };
    (mesh, doc)
}

/// Reads back an OBJ file with `tobj` (one model, single index, triangulated), independent of revolve's importer:
/// positions, normals and texture coordinates as the file has them (`closed` is left false: OBJ does not say).
pub fn read_obj_file(path: &std::path::Path) -> revolve::Mesh {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj(path, &opts).expect("tobj reads the file");
    assert_eq!(models.len(), 1);
    let m = &models[0].mesh;
    let triples = |v: &[f32]| v.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect();
    revolve::Mesh {
        positions: triples(&m.positions),
        normals: triples(&m.normals),
        uvs: m.texcoords.chunks_exact(2).map(|c| [c[0], c[1]]).collect(),
        indices: m.indices.clone(),
        closed: false,
    }
}
