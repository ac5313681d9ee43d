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

use std::io::{BufWriter, Read, Write};

use gltf_json as json;
use json::accessor::{ComponentType, GenericComponentType, Type};
use json::buffer::Target;
use json::validation::{Checked, USize64};
use json::{Index, Root, Value};

use super::{ExportError, Exportable, check_exportable};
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
    let checked = check_exportable(mesh, true)?;
    let layout = Layout::of(mesh, &checked);
    let root = document(mesh, &layout, &checked, Some(bin_uri.to_owned()));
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
    let checked = check_exportable(mesh, true)?;
    let layout = Layout::of(mesh, &checked);
    let root = document(mesh, &layout, &checked, None);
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
    /// The layout for `mesh`, as [`check_exportable`] found it.
    fn of(mesh: &Mesh, checked: &Exportable) -> Layout {
        let vertices = mesh.positions.len() as u64;
        let normals = 12 * vertices;
        let after_normals = normals + 12 * vertices;
        let (uvs, after_uvs) = if mesh.has_uvs() {
            (Some(after_normals), after_normals + 8 * vertices)
        } else {
            (None, after_normals)
        };
        let indices = after_uvs.next_multiple_of(4);
        let index_type = index_component_type(checked.max_index);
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

/// The glTF document for `mesh` laid out as `layout` (with the bounds `checked` found); `uri` is `None` for GLB's embedded buffer.
fn document(mesh: &Mesh, layout: &Layout, checked: &Exportable, uri: Option<String>) -> Root {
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

    let (min, max) = checked.bounds;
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

/// Writes the buffer described by `layout` to `w`, followed by `pad` zero bytes.
///
/// The vertex attributes (and 32-bit indices) go out as the mesh's own memory, one `write_all` per block, when
/// the target is little-endian as glTF is; narrower indices, and every block on a big-endian target, are
/// converted through a small buffer. Nothing is copied whole.
fn write_buffer(
    mesh: &Mesh,
    layout: &Layout,
    w: &mut dyn Write,
    pad: u64,
) -> Result<(), ExportError> {
    write_f32s(w, mesh.positions.as_flattened())?;
    write_f32s(w, mesh.normals.as_flattened())?;
    write_f32s(w, mesh.uvs.as_flattened())?;
    let written = 24 * layout.vertices + 8 * mesh.uvs.len() as u64;
    write_zeros(w, layout.indices - written)?;
    match layout.index_type {
        ComponentType::U8 => write_converted(w, &mesh.indices, |i| [i as u8])?,
        ComponentType::U16 => write_converted(w, &mesh.indices, |i| (i as u16).to_le_bytes())?,
        _ => write_u32s(w, &mesh.indices)?,
    }
    write_zeros(w, pad)?;
    w.flush()?;
    Ok(())
}

/// Writes `v` as little-endian `f32`s.
fn write_f32s(w: &mut dyn Write, v: &[f32]) -> std::io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(memory_of(v))
    } else {
        write_converted(w, v, f32::to_le_bytes)
    }
}

/// Writes `v` as little-endian `u32`s.
fn write_u32s(w: &mut dyn Write, v: &[u32]) -> std::io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(memory_of(v))
    } else {
        write_converted(w, v, u32::to_le_bytes)
    }
}

/// Plain numbers whose every byte is initialised and which any byte pattern is a value of (for
/// [`memory_of`]).
trait Plain: Copy {}
impl Plain for f32 {}
impl Plain for u32 {}

/// The bytes of `v` as they lie in memory: on a little-endian target, their little-endian encoding.
#[allow(unsafe_code)]
fn memory_of<T: Plain>(v: &[T]) -> &[u8] {
    // SAFETY: `T` is `f32` or `u32` (the only `Plain` types), which have no padding, so every byte of `v`
    // is initialised; `u8` has alignment 1 and any value; the slice covers exactly `v`'s memory
    // (`size_of_val`), is read-only and borrows `v` for its lifetime.
    unsafe { std::slice::from_raw_parts(v.as_ptr().cast::<u8>(), std::mem::size_of_val(v)) }
}

/// Writes each value of `v` as `encode` spells it, through a 64 KiB buffer.
fn write_converted<T: Copy, const N: usize>(
    w: &mut dyn Write,
    v: &[T],
    encode: impl Fn(T) -> [u8; N],
) -> std::io::Result<()> {
    let mut buf = Vec::with_capacity(1 << 16);
    for block in v.chunks((1 << 16) / N) {
        buf.clear();
        buf.extend(block.iter().flat_map(|&x| encode(x)));
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Writes `n` zero bytes (padding: at most a few).
fn write_zeros(w: &mut dyn Write, n: u64) -> std::io::Result<()> {
    std::io::copy(&mut std::io::repeat(0).take(n), w).map(|_| ())
}
