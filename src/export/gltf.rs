//! glTF 2.0 writer: JSON built with `gltf-json`, binary data streamed straight from the [`Mesh`].
//!
//! Layout of the single buffer (every offset a multiple of 4, all little-endian):
//!
//! ```text
//! POSITION   f32×3 × n   bufferView 0, ARRAY_BUFFER          accessor 0, with min/max
//! NORMAL     f32×3 × n   bufferView 1, ARRAY_BUFFER          accessor 1
//! TEXCOORD_0 f32×2 × n   bufferView 2, ARRAY_BUFFER          accessor 2 (only when the mesh has uvs)
//! indices    u8/u16/u32  last bufferView, ELEMENT_ARRAY_BUFFER, last accessor
//! ```
//!
//! The index type is the smallest that holds the largest index *without* reaching the primitive-restart
//! value (255, 65535), which the Khronos validator rejects: u8 when the largest index is below 255, u16 when
//! below 65535, u32 otherwise. POSITION's `min`/`max` are the exact f32 values written (serialised as the f64
//! of each f32, so any reader recovers the same bits). One PBR material (light grey, non-metallic, rough;
//! double-sided when the mesh is not closed) is attached so that viewers shade it sensibly and readers
//! such as trimesh pick up the UVs. One mesh, one node, one scene; `asset.generator` is
//! `"revolve <version>"`.
//!
//! The written files pass the Khronos glTF-Validator with 0 errors and 0 warnings (see `.ci/validate.mjs`).

use std::io::{BufWriter, Write};

use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::buffer::Target;
use json::validation::{Checked, USize64};
use json::{Index, Root, Value};

use super::{ExportError, check_exportable};
use crate::Mesh;

/// GLB magic `glTF`.
const GLB_MAGIC: u32 = 0x4654_6C67;
/// GLB container version.
const GLB_VERSION: u32 = 2;
/// GLB chunk type `JSON`.
const CHUNK_JSON: u32 = 0x4E4F_534A;
/// GLB chunk type `BIN\0`.
const CHUNK_BIN: u32 = 0x004E_4942;

/// Writes `mesh` as a `.gltf` JSON document to `json` and its buffer to `bin`; the document refers to the
/// buffer by `bin_uri` (a relative URI, already percent-encoded).
///
/// Exactly `byteLength` bytes go to `bin`. Fails with [`ExportError::EmptyMesh`] or
/// [`ExportError::InvalidMesh`] (before writing anything) or with the writers' I/O errors.
pub fn write_gltf(
    mesh: &Mesh,
    json: &mut dyn Write,
    bin: &mut dyn Write,
    bin_uri: &str,
) -> Result<(), ExportError> {
    check_exportable(mesh, true)?;
    let layout = Layout::of(mesh);
    let root = document(mesh, &layout, Some(bin_uri.to_owned()));
    let mut w = BufWriter::with_capacity(1 << 16, json);
    root.to_writer_pretty(&mut w)?;
    w.write_all(b"\n")?;
    w.flush()?;
    drop(w);
    write_buffer(mesh, &layout, bin, 0)
}

/// Writes `mesh` as one binary glTF (`.glb`) to `w`: a 12-byte header, a JSON chunk padded with spaces and
/// a `BIN` chunk padded with zeros, little-endian; the buffer has no `uri`.
///
/// Fails with [`ExportError::TooLarge`] when the file would exceed the container's 32-bit length, besides
/// the errors of [`write_gltf`].
pub fn write_glb(mesh: &Mesh, w: &mut dyn Write) -> Result<(), ExportError> {
    check_exportable(mesh, true)?;
    let layout = Layout::of(mesh);
    let root = document(mesh, &layout, None);
    let mut json = root.to_vec()?;
    json.resize(json.len().next_multiple_of(4), b' ');
    let json_len = json.len() as u64;
    let bin_len = layout.byte_length.next_multiple_of(4);
    let total = 12 + 8 + json_len + 8 + bin_len;
    let u32_len =
        |what, bytes: u64| u32::try_from(bytes).map_err(|_| ExportError::TooLarge { what, bytes });
    let total32 = u32_len("the GLB file", total)?;
    let json_len32 = u32_len("the GLB JSON chunk", json_len)?;
    let bin_len32 = u32_len("the GLB BIN chunk", bin_len)?;

    let mut w = BufWriter::with_capacity(1 << 16, w);
    for word in [GLB_MAGIC, GLB_VERSION, total32, json_len32, CHUNK_JSON] {
        w.write_all(&word.to_le_bytes())?;
    }
    w.write_all(&json)?;
    for word in [bin_len32, CHUNK_BIN] {
        w.write_all(&word.to_le_bytes())?;
    }
    w.flush()?;
    let mut w = w.into_inner().map_err(|e| e.into_error())?;
    write_buffer(mesh, &layout, &mut w, bin_len - layout.byte_length)
}

/// Where each block lives in the buffer, and the index type.
struct Layout {
    /// Number of vertices.
    vertices: u64,
    /// Byte offset of the normals.
    normals: u64,
    /// Byte offset of the texture coordinates, when the mesh has them.
    uvs: Option<u64>,
    /// Byte offset of the indices (a multiple of 4).
    indices: u64,
    /// Component type of the indices.
    index_type: ComponentType,
    /// Bytes of index data.
    index_bytes: u64,
    /// Total bytes of the buffer (unpadded).
    byte_length: u64,
}

impl Layout {
    /// The layout for `mesh` (already checked by [`check_exportable`]).
    fn of(mesh: &Mesh) -> Layout {
        let vertices = mesh.positions.len() as u64;
        let normals = 12 * vertices;
        let after_normals = normals + 12 * vertices;
        let (uvs, after_uvs) = if mesh.has_uvs() {
            (Some(after_normals), after_normals + 8 * vertices)
        } else {
            (None, after_normals)
        };
        let indices = after_uvs.next_multiple_of(4);
        let index_type = index_component_type(mesh.indices.iter().copied().max().unwrap_or(0));
        let index_bytes = mesh.indices.len() as u64 * index_type.size() as u64;
        Layout {
            vertices,
            normals,
            uvs,
            indices,
            index_type,
            index_bytes,
            byte_length: indices + index_bytes,
        }
    }
}

/// The smallest index component type that can hold `max_index` without using the primitive-restart value
/// (all bits set), which glTF forbids in index data: u8 below 255, u16 below 65535, else u32.
pub fn index_component_type(max_index: u32) -> ComponentType {
    if max_index < 0xFF {
        ComponentType::U8
    } else if max_index < 0xFFFF {
        ComponentType::U16
    } else {
        ComponentType::U32
    }
}

/// The glTF document for `mesh` laid out as `layout`; `uri` is `None` for GLB's embedded buffer.
fn document(mesh: &Mesh, layout: &Layout, uri: Option<String>) -> Root {
    let mut root = Root {
        asset: json::Asset {
            generator: Some(format!("revolve {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let buffer = root.push(json::Buffer {
        byte_length: USize64(layout.byte_length),
        name: None,
        uri,
        extensions: None,
        extras: Default::default(),
    });
    let view = |root: &mut Root, offset: u64, length: u64, target: Target| {
        root.push(json::buffer::View {
            buffer,
            byte_length: USize64(length),
            byte_offset: Some(USize64(offset)),
            byte_stride: None,
            name: None,
            target: Some(Checked::Valid(target)),
            extensions: None,
            extras: Default::default(),
        })
    };
    let n = layout.vertices;
    let position_view = view(&mut root, 0, 12 * n, Target::ArrayBuffer);
    let normal_view = view(&mut root, layout.normals, 12 * n, Target::ArrayBuffer);
    let uv_view = layout
        .uvs
        .map(|offset| view(&mut root, offset, 8 * n, Target::ArrayBuffer));
    let index_view = view(
        &mut root,
        layout.indices,
        layout.index_bytes,
        Target::ElementArrayBuffer,
    );

    let (min, max) = mesh.bounds().unwrap_or_default();
    let exact = |v: [f32; 3]| Value::from(v.map(f64::from).to_vec());
    let positions = root.push(accessor(
        position_view,
        n,
        ComponentType::F32,
        Type::Vec3,
        Some((exact(min), exact(max))),
    ));
    let normals = root.push(accessor(
        normal_view,
        n,
        ComponentType::F32,
        Type::Vec3,
        None,
    ));
    let uvs = uv_view.map(|v| root.push(accessor(v, n, ComponentType::F32, Type::Vec2, None)));
    let index_count = mesh.indices.len() as u64;
    let indices = root.push(accessor(
        index_view,
        index_count,
        layout.index_type,
        Type::Scalar,
        None,
    ));

    let material = root.push(json::Material {
        name: Some("revolve default".to_owned()),
        double_sided: !mesh.closed,
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor([0.8, 0.8, 0.8, 1.0]),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.5),
            ..Default::default()
        },
        ..Default::default()
    });

    let mut attributes = std::collections::BTreeMap::new();
    attributes.insert(Checked::Valid(json::mesh::Semantic::Positions), positions);
    attributes.insert(Checked::Valid(json::mesh::Semantic::Normals), normals);
    if let Some(uvs) = uvs {
        attributes.insert(Checked::Valid(json::mesh::Semantic::TexCoords(0)), uvs);
    }
    let mesh_index = root.push(json::Mesh {
        extensions: None,
        extras: Default::default(),
        name: Some("revolve".to_owned()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            extensions: None,
            extras: Default::default(),
            indices: Some(indices),
            material: Some(material),
            mode: Checked::Valid(json::mesh::Mode::Triangles),
            targets: None,
        }],
        weights: None,
    });
    let node = root.push(json::Node {
        mesh: Some(mesh_index),
        name: Some("revolve".to_owned()),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        extensions: None,
        extras: Default::default(),
        name: None,
        nodes: vec![node],
    });
    root.scene = Some(scene);
    root
}

/// A tightly packed accessor at offset 0 of `view`.
fn accessor(
    view: Index<json::buffer::View>,
    count: u64,
    component: ComponentType,
    type_: Type,
    min_max: Option<(Value, Value)>,
) -> json::Accessor {
    let (min, max) = min_max.unzip();
    json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64(count),
        component_type: Checked::Valid(GenericComponentType(component)),
        extensions: None,
        extras: Default::default(),
        type_: Checked::Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
    }
}

/// Streams the buffer described by `layout` to `w`, followed by `pad` zero bytes.
fn write_buffer(
    mesh: &Mesh,
    layout: &Layout,
    w: &mut dyn Write,
    pad: u64,
) -> Result<(), ExportError> {
    let mut w = BufWriter::with_capacity(1 << 16, w);
    let mut written = 0u64;
    for p in &mesh.positions {
        for c in p {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    for m in &mesh.normals {
        for c in m {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    written += 24 * layout.vertices;
    for t in &mesh.uvs {
        for c in t {
            w.write_all(&c.to_le_bytes())?;
        }
    }
    written += 8 * mesh.uvs.len() as u64;
    for _ in written..layout.indices {
        w.write_all(&[0])?;
    }
    match layout.index_type {
        ComponentType::U8 => {
            let bytes: Vec<u8> = mesh.indices.iter().map(|&i| i as u8).collect();
            w.write_all(&bytes)?;
        }
        ComponentType::U16 => {
            for &i in &mesh.indices {
                w.write_all(&(i as u16).to_le_bytes())?;
            }
        }
        _ => {
            for &i in &mesh.indices {
                w.write_all(&i.to_le_bytes())?;
            }
        }
    }
    for _ in 0..pad {
        w.write_all(&[0])?;
    }
    w.flush()?;
    Ok(())
}
