//! Export round trips: glTF/GLB read back with the `gltf` crate, OBJ with `tobj` and `revolve::import`,
//! atomic-write behaviour of `export::save`, and the index-type choice around the primitive-restart values.
//!
//! Set `REVOLVE_SAMPLE_DIR=DIR` to keep the sample files of `write_validator_samples` in `DIR`, for
//! `.ci/validate.mjs` and `.ci/trimesh_check.py`.

mod common;
use common::read_gltf_bytes;

use std::fs;
use std::io::{self, Write};
use std::path::{Path, PathBuf};

use gltf::accessor::{DataType, Dimensions};
use gltf::buffer::Target;
use gltf::mesh::Semantic;
use revolve::export::{self, ExportError, Format};
use revolve::import;
use revolve::{Mesh, Profile, RevolveOptions, Shape, revolve};

// ---------------------------------------------------------------------------------------------------------
// Meshes built by hand.

/// A regular tetrahedron with shared corners: closed, CCW from outside, normals = corner directions.
fn tetrahedron() -> Mesh {
    let positions = vec![
        [1.0, 1.0, 1.0],
        [1.0, -1.0, -1.0],
        [-1.0, 1.0, -1.0],
        [-1.0, -1.0, 1.0],
    ];
    let s = 1.0 / 3.0f64.sqrt();
    let normals = positions
        .iter()
        .map(|p: &[f32; 3]| p.map(|c| (f64::from(c) * s) as f32))
        .collect();
    Mesh {
        positions,
        normals,
        uvs: vec![],
        indices: vec![0, 1, 2, 0, 3, 1, 0, 2, 3, 1, 3, 2],
        closed: true,
    }
}

/// A unit quad in z = 0 as two triangles, with uvs that are not exactly representable (0.1, 0.7, …), so
/// the OBJ flip is exercised on real bits.
fn quad_with_uvs() -> Mesh {
    Mesh {
        positions: vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1.0, 1.0, 0.0],
            [0.0, 1.0, 0.0],
        ],
        normals: vec![[0.0, 0.0, 1.0]; 4],
        uvs: vec![[0.1, 0.9], [0.7, 0.9], [0.7, 0.3], [0.1, 0.3]],
        indices: vec![0, 1, 2, 0, 2, 3],
        closed: false,
    }
}

/// A zig-zag triangle strip of `n` vertices in z = 0 (largest index `n − 1`), CCW seen from +z, with
/// irregular coordinates so bitwise comparisons mean something.
fn strip(n: u32, uvs: bool) -> Mesh {
    let positions: Vec<[f32; 3]> = (0..n)
        .map(|i| {
            [
                (i / 2) as f32 * 0.37 - 1.0e3,
                (i % 2) as f32 * 1.3 + 0.1,
                -0.0,
            ]
        })
        .collect();
    let mut indices = Vec::new();
    for i in 0..n.saturating_sub(2) {
        if i % 2 == 0 {
            indices.extend([i, i + 2, i + 1]);
        } else {
            indices.extend([i, i + 1, i + 2]);
        }
    }
    let uvs = if uvs {
        (0..n)
            .map(|i| [(i / 2) as f32 / (n / 2) as f32, (i % 2) as f32 * 0.9 + 0.05])
            .collect()
    } else {
        vec![]
    };
    Mesh {
        normals: vec![[0.0, 0.0, 1.0]; n as usize],
        positions,
        uvs,
        indices,
        closed: false,
    }
}

/// Real revolved meshes: closed solids, open surfaces, partial sweeps with cut faces, caps, with and
/// without uvs, and the minimum segment count.
fn revolved() -> Vec<(String, Mesh)> {
    let goblet = Profile::parse(
        "0 0\n0.4 0\n0.4 0.05\n0.08 0.1\n0.06 0.5\n0.1 0.6\n0.45 0.8\n0.5 1.2\n0.45 1.2\n0.4 0.85\n0.1 0.68\n0 0.66\n",
    )
    .unwrap();
    let lampshade = Profile::parse("0.5 0\n0.45 0.2\n0.3 0.5\n").unwrap();
    let profiles = [
        ("sphere", Shape::Sphere { radius: 1.0 }.profile(24)),
        (
            "torus",
            Shape::Torus {
                major: 1.0,
                minor: 0.3,
            }
            .profile(16),
        ),
        (
            "cylinder",
            Shape::Cylinder {
                radius: 0.5,
                height: 1.0,
            }
            .profile(8),
        ),
        (
            "cone",
            Shape::Cone {
                radius: 0.5,
                height: 1.0,
            }
            .profile(6),
        ),
        ("goblet", goblet),
        ("lampshade", lampshade),
    ];
    let d = RevolveOptions::default();
    let options = [
        ("uv", d),
        ("nouv", d.with_uvs(false)),
        (
            "sweep270caps",
            d.with_sweep(270.0).with_caps(true).with_segments(12),
        ),
        ("s3", d.with_segments(3).with_uvs(false)),
    ];
    let mut out = Vec::new();
    for (pname, profile) in &profiles {
        for (oname, opts) in &options {
            let (mesh, _) =
                revolve(profile, opts).unwrap_or_else(|e| panic!("{pname} {oname}: {e}"));
            out.push((format!("{pname}_{oname}"), mesh));
        }
    }
    out
}

#[test]
fn hand_built_meshes_are_sound() {
    for (name, m) in [
        ("tetrahedron", tetrahedron()),
        ("quad", quad_with_uvs()),
        ("strip", strip(300, true)),
    ] {
        assert_eq!(m.problems(1e-6), Vec::<String>::new(), "{name}");
    }
}

// ---------------------------------------------------------------------------------------------------------
// Helpers.

/// A scratch folder removed on drop.
struct TempDir(PathBuf);

impl TempDir {
    fn new(name: &str) -> TempDir {
        let dir =
            std::env::temp_dir().join(format!("revolve-export-{}-{name}", std::process::id()));
        let _ = fs::remove_dir_all(&dir);
        fs::create_dir_all(&dir).unwrap();
        TempDir(dir)
    }

    fn path(&self, file: &str) -> PathBuf {
        self.0.join(file)
    }

    /// The names in the folder, sorted.
    fn listing(&self) -> Vec<String> {
        let mut names: Vec<String> = fs::read_dir(&self.0)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = fs::remove_dir_all(&self.0);
    }
}

fn bits3(v: &[[f32; 3]]) -> Vec<[u32; 3]> {
    v.iter().map(|p| p.map(f32::to_bits)).collect()
}

fn bits2(v: &[[f32; 2]]) -> Vec<[u32; 2]> {
    v.iter().map(|p| p.map(f32::to_bits)).collect()
}

/// What a glTF reader sees: the mesh, the index component type, POSITION min/max, and the document.
struct GltfBack {
    mesh: Mesh,
    index_type: DataType,
    min: [f32; 3],
    max: [f32; 3],
    doc: gltf::Document,
}

/// Parses (and so validates, as far as the `gltf` crate does) a document, reading its one buffer from
/// the GLB blob or from `bin`.
fn read_gltf(bytes: &[u8], bin: Option<&[u8]>) -> GltfBack {
    let (mesh, doc) = read_gltf_bytes(bytes, |_| bin.expect("buffer data").to_vec());
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    let pos = prim.get(&Semantic::Positions).unwrap();
    assert_eq!(pos.data_type(), DataType::F32);
    assert_eq!(pos.dimensions(), Dimensions::Vec3);
    let vec3 = |v: gltf::json::Value| -> [f32; 3] {
        let a = v.as_array().expect("min/max is an array");
        assert_eq!(a.len(), 3);
        let f: Vec<f64> = a.iter().map(|x| x.as_f64().unwrap()).collect();
        [f[0] as f32, f[1] as f32, f[2] as f32]
    };
    let min = vec3(pos.min().expect("POSITION min"));
    let max = vec3(pos.max().expect("POSITION max"));
    // serde_json (without `float_roundtrip`) may parse a decimal 1 ulp off in f64, so check the JSON text
    // itself with Rust's correctly rounded parser: each number must be exactly an f32 (strict readers such
    // as the Khronos validator compare min/max to the data as doubles).
    let text = json_text(bytes);
    for key in ["\"min\"", "\"max\""] {
        let at = text.find(key).expect("min/max in the JSON") + key.len();
        let list = &text[at..];
        let list = &list[list.find('[').unwrap() + 1..list.find(']').unwrap()];
        let values: Vec<f64> = list.split(',').map(|x| x.trim().parse().unwrap()).collect();
        assert_eq!(values.len(), 3, "{key}: {list}");
        for x in values {
            assert_eq!(
                f64::from(x as f32),
                x,
                "{key} value {x} is not exactly an f32"
            );
        }
    }
    let index_type = prim.indices().unwrap().data_type();
    GltfBack {
        mesh,
        index_type,
        min,
        max,
        doc,
    }
}

/// Exports `mesh` as GLB into memory and reads it back.
fn glb_round_trip(mesh: &Mesh) -> (Vec<u8>, GltfBack) {
    let mut bytes = Vec::new();
    export::gltf::write_glb(mesh, &mut bytes).unwrap();
    let back = read_gltf(&bytes, None);
    (bytes, back)
}

/// Checks that `back` is `mesh`, bit for bit, with the right min/max and document structure.
fn assert_same_gltf(mesh: &Mesh, back: &GltfBack) {
    assert_eq!(back.mesh.positions.len(), mesh.positions.len());
    assert_eq!(
        bits3(&back.mesh.positions),
        bits3(&mesh.positions),
        "positions"
    );
    assert_eq!(bits3(&back.mesh.normals), bits3(&mesh.normals), "normals");
    assert_eq!(bits2(&back.mesh.uvs), bits2(&mesh.uvs), "uvs");
    assert_eq!(back.mesh.indices, mesh.indices, "indices");
    assert_eq!(
        back.mesh.closed, mesh.closed,
        "double-sidedness follows `closed`"
    );
    let (lo, hi) = mesh.bounds().unwrap();
    assert_eq!(back.min.map(f32::to_bits), lo.map(f32::to_bits), "min");
    assert_eq!(back.max.map(f32::to_bits), hi.map(f32::to_bits), "max");

    let doc = &back.doc;
    let generator = doc.as_json().asset.generator.clone().unwrap();
    assert_eq!(generator, format!("revolve {}", env!("CARGO_PKG_VERSION")));
    assert_eq!(doc.buffers().count(), 1);
    assert_eq!(doc.materials().count(), 1);
    assert!(doc.default_scene().is_some());
    assert_eq!(doc.nodes().count(), 1);
    let prim = doc.meshes().next().unwrap().primitives().next().unwrap();
    assert!(
        prim.material().index().is_some(),
        "the primitive has the material"
    );
    assert_eq!(prim.get(&Semantic::TexCoords(0)).is_some(), mesh.has_uvs());
    for view in doc.views() {
        assert_eq!(
            view.offset() % 4,
            0,
            "buffer view offsets are 4-byte aligned"
        );
        let indices = prim.indices().unwrap().view().unwrap().index() == view.index();
        let want = if indices {
            Target::ElementArrayBuffer
        } else {
            Target::ArrayBuffer
        };
        assert_eq!(view.target(), Some(want));
    }
    let n = mesh.positions.len();
    for (sem, acc) in prim.attributes() {
        assert_eq!(acc.count(), n, "{sem:?} count");
    }
}

/// The JSON text of a `.gltf` file or of a GLB's JSON chunk.
fn json_text(bytes: &[u8]) -> &str {
    let json = if bytes.starts_with(b"glTF") {
        &bytes[20..20 + u32_at(bytes, 12) as usize]
    } else {
        bytes
    };
    std::str::from_utf8(json).unwrap()
}

fn u32_at(bytes: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
}

// ---------------------------------------------------------------------------------------------------------
// glTF / GLB.

#[test]
fn glb_round_trip_tetrahedron() {
    let mesh = tetrahedron();
    let (_, back) = glb_round_trip(&mesh);
    assert_same_gltf(&mesh, &back);
    assert_eq!(back.index_type, DataType::U8);
    assert!(matches!(
        back.doc.buffers().next().unwrap().source(),
        gltf::buffer::Source::Bin
    ));
}

#[test]
fn glb_round_trip_quad_with_uvs_keeps_gltf_uv_convention() {
    let mesh = quad_with_uvs();
    let (_, back) = glb_round_trip(&mesh);
    assert_same_gltf(&mesh, &back);
    assert!(
        back.doc.materials().next().unwrap().double_sided(),
        "an open surface is double-sided"
    );
}

#[test]
fn glb_container_layout() {
    for mesh in [tetrahedron(), quad_with_uvs(), strip(7, false)] {
        let (bytes, _) = glb_round_trip(&mesh);
        assert_eq!(&bytes[0..4], b"glTF");
        assert_eq!(u32_at(&bytes, 4), 2, "version");
        assert_eq!(u32_at(&bytes, 8) as usize, bytes.len(), "total length");
        let json_len = u32_at(&bytes, 12) as usize;
        assert_eq!(&bytes[16..20], b"JSON");
        assert_eq!(json_len % 4, 0);
        let json = &bytes[20..20 + json_len];
        let text = std::str::from_utf8(json).unwrap();
        assert!(
            text.trim_end().ends_with('}'),
            "JSON padded with spaces only"
        );
        assert!(json[text.trim_end().len()..].iter().all(|&b| b == b' '));
        assert!(!text.contains("\"uri\""), "a GLB buffer has no uri");
        let bin_at = 20 + json_len;
        let bin_len = u32_at(&bytes, bin_at) as usize;
        assert_eq!(&bytes[bin_at + 4..bin_at + 8], b"BIN\0");
        assert_eq!(bin_len % 4, 0);
        assert_eq!(
            bin_at + 8 + bin_len,
            bytes.len(),
            "nothing after the BIN chunk"
        );
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(json).unwrap();
        let declared = root.buffers[0].byte_length.0 as usize;
        assert!(
            declared <= bin_len && bin_len - declared < 4,
            "BIN chunk is the buffer plus < 4 bytes"
        );
        assert!(
            bytes[bin_at + 8 + declared..].iter().all(|&b| b == 0),
            "BIN padded with zeros"
        );
    }
}

#[test]
fn odd_index_byte_count_is_padded() {
    // 5 triangles of u8 indices = 15 bytes: the BIN chunk needs one zero byte of padding.
    let mesh = strip(7, false);
    assert_eq!(mesh.indices.len(), 15);
    let (bytes, back) = glb_round_trip(&mesh);
    assert_eq!(back.index_type, DataType::U8);
    assert_eq!(bytes.len() % 4, 0);
    assert_same_gltf(&mesh, &back);
}

/// Index component type for a strip whose largest index is `n − 1`.
fn index_type_for(n: u32) -> DataType {
    let mesh = strip(n, false);
    let (_, back) = glb_round_trip(&mesh);
    assert_same_gltf(&mesh, &back);
    back.index_type
}

#[test]
fn index_type_u8_below_the_restart_value_255() {
    assert_eq!(index_type_for(255), DataType::U8, "largest index 254");
    assert_eq!(
        index_type_for(256),
        DataType::U16,
        "largest index 255 is u8's restart value"
    );
}

#[test]
fn index_type_u16_for_300_vertices() {
    assert_eq!(index_type_for(300), DataType::U16);
}

#[test]
fn index_type_u16_below_the_restart_value_65535() {
    assert_eq!(index_type_for(65535), DataType::U16, "largest index 65534");
    assert_eq!(
        index_type_for(65536),
        DataType::U32,
        "largest index 65535 is u16's restart value"
    );
}

#[test]
fn index_type_u32_beyond_65535_vertices_with_uvs() {
    let mesh = strip(70_000, true);
    let (_, back) = glb_round_trip(&mesh);
    assert_eq!(back.index_type, DataType::U32);
    assert_same_gltf(&mesh, &back);
}

#[test]
fn index_type_follows_the_largest_index_not_the_vertex_count() {
    // 300 vertices, but triangles only use the first 3: u8 suffices.
    let mut mesh = strip(300, false);
    mesh.indices.truncate(3);
    let (_, back) = glb_round_trip(&mesh);
    assert_eq!(back.index_type, DataType::U8);
    assert_eq!(back.mesh.positions.len(), 300);
    assert_eq!(
        export::gltf::index_component_type(254),
        gltf::json::accessor::ComponentType::U8
    );
    assert_eq!(
        export::gltf::index_component_type(u32::MAX),
        gltf::json::accessor::ComponentType::U32
    );
}

#[test]
fn gltf_with_separate_bin_round_trips_through_files() {
    let dir = TempDir::new("gltf-pair");
    for (name, mesh) in [
        ("tetra.gltf", tetrahedron()),
        ("quad.GLTF", quad_with_uvs()),
        ("big.gltf", strip(70_000, true)),
    ] {
        let path = dir.path(name);
        export::save(&mesh, &path).unwrap();
        let bin_path = export::gltf_bin_path(&path);
        let json = fs::read(&path).unwrap();
        let bin = fs::read(&bin_path).unwrap();
        let root: gltf::json::Root = gltf::json::deserialize::from_slice(&json).unwrap();
        let uri = root.buffers[0].uri.clone().unwrap();
        assert_eq!(uri, bin_path.file_name().unwrap().to_str().unwrap());
        assert_eq!(
            root.buffers[0].byte_length.0 as usize,
            bin.len(),
            ".bin is exactly the buffer"
        );
        let back = read_gltf(&json, Some(&bin));
        assert_same_gltf(&mesh, &back);
    }
    let mut names = dir.listing();
    names.sort();
    assert_eq!(
        names,
        [
            "big.bin",
            "big.gltf",
            "quad.GLTF",
            "quad.bin",
            "tetra.bin",
            "tetra.gltf"
        ]
    );
}

#[test]
fn gltf_bin_name_is_uri_safe() {
    // trimesh and assimp do not decode a percent-encoded buffer URI: the .bin's name needs none.
    let dir = TempDir::new("gltf-uri");
    let path = dir.path("my model #1.gltf");
    export::save(&tetrahedron(), &path).unwrap();
    let root: gltf::json::Root =
        gltf::json::deserialize::from_slice(&fs::read(&path).unwrap()).unwrap();
    assert_eq!(root.buffers[0].uri.as_deref(), Some("my_model__1.bin"));
    assert!(dir.path("my_model__1.bin").is_file());
    assert_eq!(export::gltf_bin_path(&path), dir.path("my_model__1.bin"));
}

#[test]
fn glb_file_equals_the_in_memory_bytes() {
    let dir = TempDir::new("glb-file");
    let mesh = quad_with_uvs();
    let path = dir.path("q.glb");
    export::save(&mesh, &path).unwrap();
    let mut bytes = Vec::new();
    export::gltf::write_glb(&mesh, &mut bytes).unwrap();
    assert_eq!(fs::read(&path).unwrap(), bytes);
    assert_eq!(dir.listing(), ["q.glb"]);
}

// ---------------------------------------------------------------------------------------------------------
// OBJ.

fn tobj_load(text: &[u8]) -> tobj::Mesh {
    let opts = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ..Default::default()
    };
    let (models, _) = tobj::load_obj_buf(&mut &text[..], &opts, |_| {
        Err(tobj::LoadError::OpenFileFailed)
    })
    .unwrap();
    assert_eq!(models.len(), 1, "one object");
    models.into_iter().next().unwrap().mesh
}

/// Compares a re-read mesh to the original corner by corner (readers may renumber vertices); a read uv
/// must equal `uv_written` of the original one, bit for bit (pass no uvs to skip them).
fn assert_same_corners(
    orig: &Mesh,
    positions: &[[f32; 3]],
    normals: &[[f32; 3]],
    uvs: &[[f32; 2]],
    indices: &[u32],
    uv_written: impl Fn([f32; 2]) -> [f32; 2],
) {
    assert_eq!(indices.len(), orig.indices.len(), "triangle count");
    for (k, (&i, &j)) in orig.indices.iter().zip(indices).enumerate() {
        let (i, j) = (i as usize, j as usize);
        assert_eq!(
            positions[j].map(f32::to_bits),
            orig.positions[i].map(f32::to_bits),
            "corner {k} position"
        );
        assert_eq!(
            normals[j].map(f32::to_bits),
            orig.normals[i].map(f32::to_bits),
            "corner {k} normal"
        );
        if !uvs.is_empty() {
            assert_eq!(
                uvs[j].map(f32::to_bits),
                uv_written(orig.uvs[i]).map(f32::to_bits),
                "corner {k} uv"
            );
        }
    }
}

#[test]
fn obj_round_trip_with_tobj() {
    for mesh in [
        tetrahedron(),
        quad_with_uvs(),
        strip(300, true),
        strip(1000, false),
    ] {
        let mut text = Vec::new();
        export::obj::write_obj(&mesh, &mut text).unwrap();
        let s = String::from_utf8(text.clone()).unwrap();
        assert!(s.starts_with("# revolve "), "header comment");
        assert!(!s.to_lowercase().contains("nan") && !s.contains("inf"));
        let back = tobj_load(&text);
        let n = back.positions.len() / 3;
        assert_eq!(
            n,
            mesh.vertex_count(),
            "vertex count (every vertex is used)"
        );
        assert_eq!(back.normals.len(), 3 * n);
        assert_eq!(back.texcoords.len(), if mesh.has_uvs() { 2 * n } else { 0 });
        let p: Vec<[f32; 3]> = back
            .positions
            .chunks(3)
            .map(|c| [c[0], c[1], c[2]])
            .collect();
        let m: Vec<[f32; 3]> = back.normals.chunks(3).map(|c| [c[0], c[1], c[2]]).collect();
        let t: Vec<[f32; 2]> = back.texcoords.chunks(2).map(|c| [c[0], c[1]]).collect();
        // The file holds 1 − v, computed in f32.
        assert_same_corners(&mesh, &p, &m, &t, &back.indices, |o| [o[0], 1.0 - o[1]]);
    }
}

#[test]
fn obj_face_syntax() {
    let mut with = Vec::new();
    export::obj::write_obj(&quad_with_uvs(), &mut with).unwrap();
    let with = String::from_utf8(with).unwrap();
    assert!(with.contains("\nf 1/1/1 2/2/2 3/3/3\n"), "{with}");
    assert_eq!(with.lines().filter(|l| l.starts_with("vt ")).count(), 4);
    let first_vt = format!("\nvt {} {}\n", 0.1f32, 1.0f32 - 0.9f32);
    assert_eq!(
        first_vt, "\nvt 0.1 0.100000024\n",
        "shortest round-trip decimals of the f32 values"
    );
    assert!(with.contains(&first_vt), "{with}");
    let mut without = Vec::new();
    export::obj::write_obj(&tetrahedron(), &mut without).unwrap();
    let without = String::from_utf8(without).unwrap();
    assert!(without.contains("\nf 1//1 2//2 3//3\n"), "{without}");
    assert!(!without.contains("\nvt "));
}

#[test]
fn import_read_obj_round_trip() {
    let dir = TempDir::new("import");
    for (name, mesh) in [
        ("tetra.obj", tetrahedron()),
        ("quad.obj", quad_with_uvs()),
        ("strip.OBJ", strip(301, true)),
    ] {
        let path = dir.path(name);
        export::save(&mesh, &path).unwrap();
        let back = import::read_obj(&path).unwrap();
        assert_eq!(back.vertex_count(), mesh.vertex_count());
        assert_eq!(
            back.closed, mesh.closed,
            "{name}: closedness recomputed from topology"
        );
        assert_eq!(back.problems(1e-6), Vec::<String>::new(), "{name}");
        assert_same_corners(
            &mesh,
            &back.positions,
            &back.normals,
            &[],
            &back.indices,
            |uv| uv,
        );
        for (k, (&i, &j)) in mesh.indices.iter().zip(&back.indices).enumerate() {
            if mesh.has_uvs() {
                let (a, b) = (mesh.uvs[i as usize], back.uvs[j as usize]);
                assert_eq!(a[0].to_bits(), b[0].to_bits(), "corner {k} u");
                assert!(
                    (a[1] - b[1]).abs() <= f32::EPSILON,
                    "corner {k} v: {} vs {}",
                    a[1],
                    b[1]
                );
            }
        }
    }
}

#[test]
fn import_computes_normals_for_obj_without_them() {
    let dir = TempDir::new("import-normals");
    let path = dir.path("bare.obj");
    // The tetrahedron's faces, no `vn`: smooth area-weighted normals of a regular tetrahedron point at the
    // corners.
    let t = tetrahedron();
    let mut text = String::new();
    for p in &t.positions {
        text += &format!("v {} {} {}\n", p[0], p[1], p[2]);
    }
    for f in t.indices.chunks(3) {
        text += &format!("f {} {} {}\n", f[0] + 1, f[1] + 1, f[2] + 1);
    }
    fs::write(&path, text).unwrap();
    // With creases off, one smooth vertex per corner, pointing at it.
    let back = import::read_obj_with_crease(&path, 180.0).unwrap();
    assert!(back.closed);
    assert_eq!(back.problems(1e-6), Vec::<String>::new());
    for (n, want) in back.normals.iter().zip(&t.normals) {
        for k in 0..3 {
            assert!((n[k] - want[k]).abs() < 1e-6, "{n:?} vs {want:?}");
        }
    }
    // At the default 30° crease the faces (which meet at about 109°) are flat: a vertex per corner of each
    // face, carrying its face's normal, and the mesh still closed once welded by position.
    let flat = import::read_obj(&path).unwrap();
    assert_eq!(flat.vertex_count(), 12);
    assert!(flat.closed);
    assert_eq!(flat.problems(1e-6), Vec::<String>::new());
    for t in 0..flat.triangle_count() {
        let f = flat.face_cross(t);
        let len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
        for v in flat.triangle(t) {
            let n = flat.normals[v as usize].map(f64::from);
            assert!(((n[0] * f[0] + n[1] * f[1] + n[2] * f[2]) / len - 1.0).abs() < 1e-6);
        }
    }
}

// ---------------------------------------------------------------------------------------------------------
// Revolved meshes.

#[test]
fn revolved_meshes_round_trip_through_glb_and_gltf() {
    for (name, mesh) in revolved() {
        assert_eq!(mesh.problems(1e-6), Vec::<String>::new(), "{name}");
        let (_, back) = glb_round_trip(&mesh);
        assert_same_gltf(&mesh, &back);
        let mut json = Vec::new();
        let mut bin = Vec::new();
        export::gltf::write_gltf(&mesh, &mut json, &mut bin, "m.bin").unwrap();
        assert_same_gltf(&mesh, &read_gltf(&json, Some(&bin)));
    }
}

#[test]
fn revolved_meshes_round_trip_through_obj() {
    let dir = TempDir::new("revolved-obj");
    for (name, mesh) in revolved() {
        let path = dir.path(&format!("{name}.obj"));
        export::save(&mesh, &path).unwrap();
        let text = fs::read(&path).unwrap();
        let t = tobj_load(&text);
        assert_eq!(
            t.positions.len() / 3,
            mesh.vertex_count(),
            "{name}: tobj vertex count"
        );
        assert_eq!(
            t.indices.len(),
            mesh.indices.len(),
            "{name}: tobj index count"
        );
        let back = import::read_obj(&path).unwrap();
        assert_eq!(back.vertex_count(), mesh.vertex_count(), "{name}");
        assert_eq!(back.has_uvs(), mesh.has_uvs(), "{name}");
        assert_eq!(
            back.closed, mesh.closed,
            "{name}: closedness survives the round trip"
        );
        assert_same_corners(
            &mesh,
            &back.positions,
            &back.normals,
            &[],
            &back.indices,
            |uv| uv,
        );
        for (&i, &j) in mesh.indices.iter().zip(&back.indices) {
            if mesh.has_uvs() {
                let (a, b) = (mesh.uvs[i as usize], back.uvs[j as usize]);
                assert_eq!(a[0].to_bits(), b[0].to_bits(), "{name}: u");
                assert!(
                    (a[1] - b[1]).abs() <= f32::EPSILON,
                    "{name}: v {} vs {}",
                    a[1],
                    b[1]
                );
            }
        }
    }
}

#[test]
fn fine_revolved_sphere_needs_u32_indices() {
    let opts = RevolveOptions::default().with_segments(400);
    let (mesh, _) = revolve(&Shape::Sphere { radius: 2.5 }.profile(200), &opts).unwrap();
    assert!(mesh.vertex_count() > 65_536, "{}", mesh.vertex_count());
    let (_, back) = glb_round_trip(&mesh);
    assert_eq!(back.index_type, DataType::U32);
    assert_same_gltf(&mesh, &back);
}

// ---------------------------------------------------------------------------------------------------------
// Errors and atomic writes.

#[test]
fn unknown_extension_error_names_the_path_and_the_formats() {
    let dir = TempDir::new("ext");
    for name in ["mesh.stl", "mesh", "mesh.glb.tmp"] {
        let path = dir.path(name);
        let err = export::save(&tetrahedron(), &path).unwrap_err();
        assert!(
            matches!(err, ExportError::UnsupportedExtension { .. }),
            "{err:?}"
        );
        let msg = err.to_string();
        assert!(msg.contains(&path.display().to_string()), "{msg}");
        for ext in [".glb", ".gltf", ".obj"] {
            assert!(msg.contains(ext), "{msg}");
        }
    }
    assert!(dir.listing().is_empty());
    assert_eq!(Format::from_path(Path::new("A.GlB")).unwrap(), Format::Glb);
}

#[test]
fn empty_mesh_is_refused_and_writes_nothing() {
    let dir = TempDir::new("empty");
    for name in ["e.glb", "e.gltf", "e.obj"] {
        let err = export::save(&Mesh::default(), &dir.path(name)).unwrap_err();
        assert!(matches!(err, ExportError::EmptyMesh), "{name}: {err:?}");
    }
    // Vertices but no triangles is just as empty.
    let mut m = tetrahedron();
    m.indices.clear();
    assert!(matches!(
        export::gltf::write_glb(&m, &mut Vec::new()),
        Err(ExportError::EmptyMesh)
    ));
    assert!(dir.listing().is_empty(), "{:?}", dir.listing());
}

#[test]
fn inconsistent_meshes_are_refused_before_writing() {
    let cases: Vec<(&str, Mesh)> = vec![
        (
            "normals count",
            Mesh {
                normals: vec![[0.0, 0.0, 1.0]],
                ..tetrahedron()
            },
        ),
        (
            "uvs count",
            Mesh {
                uvs: vec![[0.0; 2]; 3],
                ..quad_with_uvs()
            },
        ),
        (
            "index range",
            Mesh {
                indices: vec![0, 1, 9],
                ..tetrahedron()
            },
        ),
        (
            "index count",
            Mesh {
                indices: vec![0, 1, 2, 3],
                ..tetrahedron()
            },
        ),
        ("NaN position", {
            let mut m = tetrahedron();
            m.positions[2][1] = f32::NAN;
            m
        }),
        ("inf normal", {
            let mut m = tetrahedron();
            m.normals[0][0] = f32::INFINITY;
            m
        }),
        ("NaN uv", {
            let mut m = quad_with_uvs();
            m.uvs[1][0] = f32::NAN;
            m
        }),
    ];
    for (what, mesh) in &cases {
        for format in Format::ALL {
            let mut out = Vec::new();
            let r = match format {
                Format::Glb => export::gltf::write_glb(mesh, &mut out),
                Format::Gltf => export::gltf::write_gltf(mesh, &mut out, &mut Vec::new(), "x.bin"),
                Format::Obj => export::obj::write_obj(mesh, &mut out),
            };
            assert!(
                matches!(r, Err(ExportError::InvalidMesh(_))),
                "{what} as {format}: {r:?}"
            );
            assert!(out.is_empty(), "{what} as {format}: nothing written");
        }
    }
    // glTF requires unit normals; OBJ takes them as given.
    let mut long = tetrahedron();
    long.normals[1] = [0.0, 2.0, 0.0];
    let err = export::gltf::write_glb(&long, &mut Vec::new()).unwrap_err();
    assert!(err.to_string().contains("unit"), "{err}");
    export::obj::write_obj(&long, &mut Vec::new()).unwrap();
}

/// A writer that accepts `left` bytes, then fails.
struct FailAfter {
    left: usize,
}

impl Write for FailAfter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        if self.left == 0 {
            return Err(io::Error::other("disk full (simulated)"));
        }
        let n = buf.len().min(self.left);
        self.left -= n;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn failing_writer_gives_an_error_not_a_panic() {
    let mesh = strip(70_000, true);
    for left in [0, 10, 100, 5000, 1 << 20] {
        let err = export::gltf::write_glb(&mesh, &mut FailAfter { left }).unwrap_err();
        assert!(matches!(err, ExportError::Write(_)), "{err:?}");
        assert!(err.to_string().contains("disk full"), "{err}");
        let err = export::obj::write_obj(&mesh, &mut FailAfter { left }).unwrap_err();
        assert!(matches!(err, ExportError::Write(_)), "{err:?}");
        let err =
            export::gltf::write_gltf(&mesh, &mut Vec::new(), &mut FailAfter { left }, "b.bin")
                .unwrap_err();
        assert!(matches!(err, ExportError::Write(_)), "{err:?}");
    }
}

#[test]
fn failed_save_leaves_no_file_and_no_temp() {
    let dir = TempDir::new("fail-new");
    let bad = Mesh {
        indices: vec![0, 1, 7],
        ..tetrahedron()
    };
    for name in ["a.glb", "a.gltf", "a.obj"] {
        assert!(export::save(&bad, &dir.path(name)).is_err());
    }
    assert!(dir.listing().is_empty(), "{:?}", dir.listing());
}

#[test]
fn existing_output_is_replaced_only_on_success() {
    let dir = TempDir::new("replace");
    for name in ["a.glb", "a.gltf", "a.obj"] {
        let path = dir.path(name);
        export::save(&tetrahedron(), &path).unwrap();
        let before = fs::read(&path).unwrap();
        let bin_before = fs::read(export::gltf_bin_path(&path)).ok();

        let bad = Mesh {
            normals: vec![],
            ..quad_with_uvs()
        };
        assert!(export::save(&bad, &path).is_err());
        assert_eq!(
            fs::read(&path).unwrap(),
            before,
            "{name}: untouched after a failed save"
        );
        assert_eq!(
            fs::read(export::gltf_bin_path(&path)).ok(),
            bin_before,
            "{name}: .bin untouched"
        );

        export::save(&quad_with_uvs(), &path).unwrap();
        assert_ne!(
            fs::read(&path).unwrap(),
            before,
            "{name}: replaced after a successful save"
        );
    }
    assert_eq!(dir.listing(), ["a.bin", "a.glb", "a.gltf", "a.obj"]);
}

#[test]
fn gltf_pair_failing_bin_rename_leaves_neither_file_nor_temps() {
    let dir = TempDir::new("pair-fail");
    // A folder where the .bin should go: its temporary file cannot be renamed over it.
    fs::create_dir(dir.path("m.bin")).unwrap();
    let path = dir.path("m.gltf");
    let err = export::save(&quad_with_uvs(), &path).unwrap_err();
    match &err {
        ExportError::Io { path: p, .. } => assert_eq!(p, &dir.path("m.bin"), "{err}"),
        other => panic!("expected an I/O error, got {other:?}"),
    }
    assert!(err.to_string().contains("m.bin"), "{err}");
    assert_eq!(dir.listing(), ["m.bin"], "no .gltf and no temporary files");
}

#[test]
fn missing_folder_error_names_the_path() {
    let dir = TempDir::new("missing");
    for name in ["a.glb", "a.gltf", "a.obj"] {
        let path = dir.path("no/such/folder").join(name);
        let err = export::save(&tetrahedron(), &path).unwrap_err();
        assert!(matches!(err, ExportError::Io { .. }), "{err:?}");
        assert!(err.to_string().contains("no/such/folder"), "{err}");
    }
}

// ---------------------------------------------------------------------------------------------------------
// Sample files for the external validators (.ci/validate.mjs, .ci/trimesh_check.py).

#[test]
fn write_validator_samples() {
    let keep = std::env::var_os("REVOLVE_SAMPLE_DIR").map(PathBuf::from);
    let tmp = TempDir::new("samples");
    let dir = keep.clone().unwrap_or_else(|| tmp.0.clone());
    fs::create_dir_all(&dir).unwrap();
    let samples: Vec<(String, Mesh)> = vec![
        ("tetrahedron".into(), tetrahedron()),
        ("quad_uv".into(), quad_with_uvs()),
        ("strip255_u8".into(), strip(255, false)),
        ("strip256_u16".into(), strip(256, false)),
        ("strip300_u16_uv".into(), strip(300, true)),
        ("strip65535_u16".into(), strip(65535, false)),
        ("strip65536_u32".into(), strip(65536, false)),
        ("strip70000_u32_uv".into(), strip(70_000, true)),
    ];
    let mut samples = samples;
    samples.extend(
        revolved()
            .into_iter()
            .filter(|(n, _)| n.ends_with("_uv") || n.contains("sweep") || n.ends_with("_s3")),
    );
    let fine = RevolveOptions::default().with_segments(400);
    samples.push((
        "sphere_fine_u32".into(),
        revolve(&Shape::Sphere { radius: 2.5 }.profile(200), &fine)
            .unwrap()
            .0,
    ));
    let mut written = Vec::new();
    for (name, mesh) in &samples {
        for ext in ["glb", "gltf", "obj"] {
            let path = dir.join(format!("{name}.{ext}"));
            export::save(mesh, &path).unwrap();
            written.push(path);
        }
    }
    // A name with a space, in a subfolder: its .bin is `with_space.bin`, a URI every reader takes as it is.
    fs::create_dir_all(dir.join("uri")).unwrap();
    let spaced = dir.join("uri").join("with space.gltf");
    export::save(&quad_with_uvs(), &spaced).unwrap();
    written.push(spaced);
    for p in &written {
        assert!(fs::metadata(p).unwrap().len() > 0, "{}", p.display());
    }
    if let Some(d) = keep {
        eprintln!("wrote {} sample files to {}", written.len(), d.display());
    }
}

/// `render` reads glTF: every revolved mesh written as `.glb` and as `.gltf` (its `.bin` beside it, under a name
/// with a space) reads back through `import::read_gltf` to the same positions, normals, texture coordinates,
/// indices and closedness, bit for bit.
#[test]
fn gltf_files_read_back_by_import_equal_the_mesh() {
    let dir = TempDir::new("gltf-import");
    for (name, mesh) in revolved() {
        for file in ["m.glb", "my mesh.gltf"] {
            let path = dir.path(file);
            export::save(&mesh, &path).unwrap();
            let back = import::read_gltf(&path, 30.0).unwrap();
            assert_eq!(back.positions, mesh.positions, "{name} {file}");
            assert_eq!(back.normals, mesh.normals, "{name} {file}");
            assert_eq!(back.uvs, mesh.uvs, "{name} {file}");
            assert_eq!(back.indices, mesh.indices, "{name} {file}");
            assert_eq!(back.closed, mesh.closed, "{name} {file}");
        }
    }
}

/// glTF input that is not self-contained or does not hold what it says is refused, naming the file.
#[test]
fn gltf_input_errors_name_the_file() {
    let dir = TempDir::new("gltf-import-errors");
    let path = dir.path("q.gltf");
    export::save(&quad_with_uvs(), &path).unwrap();
    let text = fs::read_to_string(&path).unwrap();
    let with_uri = |uri: &str| text.replace("\"q.bin\"", &format!("\"{uri}\""));
    for (uri, want) in [
        ("data:application/octet-stream;base64,AAAA", "data: URI"),
        ("../q.bin", "not a file beside"),
        ("/etc/passwd", "not a file beside"),
        ("missing.bin", "missing.bin"),
    ] {
        let p = dir.path("bad.gltf");
        fs::write(&p, with_uri(uri)).unwrap();
        let e = import::read_gltf(&p, 30.0).unwrap_err().to_string();
        assert!(e.contains(want), "{uri}: {e}");
    }
    // A buffer shorter than it declares.
    let bin = fs::read(dir.path("q.bin")).unwrap();
    fs::write(dir.path("short.bin"), &bin[..bin.len() / 2]).unwrap();
    fs::write(dir.path("short.gltf"), with_uri("short.bin")).unwrap();
    let e = import::read_gltf(&dir.path("short.gltf"), 30.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("short.gltf") && e.contains("less than"), "{e}");
    // Not glTF at all.
    fs::write(dir.path("junk.glb"), b"glTF\x02\0\0\0junk").unwrap();
    let e = import::read_gltf(&dir.path("junk.glb"), 30.0)
        .unwrap_err()
        .to_string();
    assert!(e.contains("junk.glb"), "{e}");
}

// ---------------------------------------------------------------------------------------------------------
// OBJ of every gallery profile, read back exactly.

/// Every gallery profile (`profiles/*.txt`) with the option sets CI writes (default, `--no-uvs`, `--sweep 90
/// --caps`), and a sphere large enough for many formatting windows.
fn gallery_meshes() -> Vec<(String, Mesh)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("profiles");
    let mut paths: Vec<PathBuf> = fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "txt"))
        .collect();
    paths.sort();
    assert!(paths.len() >= 11, "the gallery is there");
    let sets = [
        ("default", RevolveOptions::default()),
        ("nouv", RevolveOptions::default().with_uvs(false)),
        (
            "sweep90caps",
            RevolveOptions::default().with_sweep(90.0).with_caps(true),
        ),
    ];
    let mut out = Vec::new();
    for path in &paths {
        let profile = revolve::Profile::load(path).unwrap();
        let stem = path.file_stem().unwrap().to_string_lossy();
        for (set, opts) in &sets {
            out.push((format!("{stem}_{set}"), revolve(&profile, opts).unwrap().0));
        }
    }
    let big = Shape::Sphere { radius: 1.0 }.profile(1500);
    out.push((
        "sphere1500x64".to_owned(),
        revolve(&big, &RevolveOptions::default()).unwrap().0,
    ));
    out
}

/// The OBJ text the writer made before it used `zmij` and threads: `Display` for every number.
fn obj_with_display(mesh: &Mesh) -> String {
    let mut s = String::new();
    for [x, y, z] in &mesh.positions {
        s += &format!("v {x} {y} {z}\n");
    }
    for [u, v] in &mesh.uvs {
        s += &format!("vt {u} {}\n", 1.0 - v);
    }
    for [x, y, z] in &mesh.normals {
        s += &format!("vn {x} {y} {z}\n");
    }
    for t in mesh.indices.chunks(3) {
        let [a, b, c] = [t[0] + 1, t[1] + 1, t[2] + 1];
        s += &if mesh.has_uvs() {
            format!("f {a}/{a}/{a} {b}/{b}/{b} {c}/{c}/{c}\n")
        } else {
            format!("f {a}//{a} {b}//{b} {c}//{c}\n")
        };
    }
    s
}

/// tobj reads every gallery OBJ back to exactly the mesh: the same vertex count, and, through tobj's renumbering
/// (it numbers vertices in the order the faces first use them, a one-to-one map checked here), the same f32
/// positions, normals and uvs (`1 − v`, as written) bit for bit and the same triangles. The text differs from
/// the `Display` spelling only in numbers that parse to the same f32, spelt with an exponent.
#[test]
fn gallery_obj_reads_back_with_tobj_to_the_exact_mesh() {
    let mut respelled = 0usize;
    for (name, mesh) in gallery_meshes() {
        let mut text = Vec::new();
        export::obj::write_obj(&mesh, &mut text).unwrap();
        let t = tobj_load(&text);
        let n = mesh.vertex_count();
        assert_eq!(t.positions.len(), 3 * n, "{name}: vertex count");
        assert_eq!(t.normals.len(), 3 * n, "{name}: normal count");
        assert_eq!(t.texcoords.len(), 2 * mesh.uvs.len(), "{name}: uv count");
        assert_eq!(t.indices.len(), mesh.indices.len(), "{name}: index count");
        // tobj's number for each of the mesh's vertices, the same at every corner, and no two alike.
        let mut map = vec![u32::MAX; n];
        for (&i, &j) in mesh.indices.iter().zip(&t.indices) {
            let m = &mut map[i as usize];
            assert!(
                *m == u32::MAX || *m == j,
                "{name}: vertex {i} read as {m} and {j}"
            );
            *m = j;
        }
        let mut seen = vec![false; n];
        for (i, &j) in map.iter().enumerate() {
            assert!(j != u32::MAX, "{name}: vertex {i} is used by no triangle");
            assert!(
                !std::mem::replace(&mut seen[j as usize], true),
                "{name}: {j} twice"
            );
        }
        let bits = |v: &[f32]| v.iter().map(|c| c.to_bits()).collect::<Vec<_>>();
        for (i, &j) in map.iter().enumerate() {
            let j = j as usize;
            assert_eq!(
                bits(&t.positions[3 * j..3 * j + 3]),
                bits(&mesh.positions[i]),
                "{name}: position {i}"
            );
            assert_eq!(
                bits(&t.normals[3 * j..3 * j + 3]),
                bits(&mesh.normals[i]),
                "{name}: normal {i}"
            );
            if let Some(&[u, v]) = mesh.uvs.get(i) {
                assert_eq!(
                    bits(&t.texcoords[2 * j..2 * j + 2]),
                    bits(&[u, 1.0 - v]),
                    "{name}: uv {i}"
                );
            }
        }

        let text = String::from_utf8(text).unwrap();
        let body: Vec<&str> = text.lines().skip_while(|l| !l.starts_with("v ")).collect();
        let old = obj_with_display(&mesh);
        let old: Vec<&str> = old.lines().collect();
        assert_eq!(body.len(), old.len(), "{name}: line count");
        for (new, old) in body.iter().zip(&old) {
            if new == old {
                continue;
            }
            for (a, b) in new.split(' ').zip(old.split(' ')) {
                if a != b {
                    let (x, y) = (a.parse::<f32>().unwrap(), b.parse::<f32>().unwrap());
                    assert_eq!(x.to_bits(), y.to_bits(), "{name}: {new:?} against {old:?}");
                    assert!(
                        a.contains('e') && !b.contains('e'),
                        "{name}: {a} against {b}"
                    );
                    respelled += 1;
                }
            }
            assert_eq!(new.split(' ').count(), old.split(' ').count(), "{name}");
        }
    }
    eprintln!("numbers spelled with an exponent: {respelled}");
}

/// The OBJ text is the same whoever writes it: the calling thread with the pool formatting ahead, or a thread of
/// a pool of one or three (which formats and writes in turn); and a failing writer stops the run either way.
#[test]
fn obj_text_is_the_same_from_any_thread() {
    let mesh = revolve(
        &Shape::Sphere { radius: 1.0 }.profile(1200),
        &RevolveOptions::default(),
    )
    .unwrap()
    .0;
    let text = |m: &Mesh| {
        let mut t = Vec::new();
        export::obj::write_obj(m, &mut t).unwrap();
        t
    };
    let here = text(&mesh);
    assert!(
        mesh.triangle_count() > 100_000 && here.len() > 8 << 20,
        "more jobs than a window holds"
    );
    for threads in [1, 3] {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        assert!(pool.install(|| text(&mesh)) == here, "{threads} threads");
        for left in [0, 5000, 3 << 20] {
            let err = pool
                .install(|| export::obj::write_obj(&mesh, &mut FailAfter { left }))
                .unwrap_err();
            assert!(err.to_string().contains("disk full"), "{err}");
        }
    }
}
