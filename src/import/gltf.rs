//! Reading glTF 2.0 meshes (`.glb`, or `.gltf` with its buffers in files beside it) through the `gltf` crate, so
//! that a mesh from Blender, three.js or `revolve mesh` itself renders directly.
//!
//! What is read: every triangle primitive (mode `TRIANGLES`; points, lines, strips and fans are skipped) of every
//! mesh the default scene (or else the first) places, each transformed by its node's world matrix (normals by the
//! inverse transpose), concatenated into one [`Mesh`]. Positions, normals and `TEXCOORD_0` are kept; normals a
//! primitive lacks are computed as for OBJ (split at the crease angle, see [`super`]). Buffers are the
//! GLB's `BIN` chunk or relative file URIs (percent-decoded) beside the file; `data:` URIs and absolute or
//! parent-folder paths are refused. Textures and materials are ignored.

use std::path::{Path, PathBuf};

use glam::{Mat3, Mat4, Vec3};
use gltf::buffer::Source;
use gltf::mesh::Mode;

use super::{ImportError, finish};
use crate::Mesh;
use crate::limits::{MAX_OBJ_BYTES, read_bytes};

fn parse_error(path: &Path, message: impl Into<String>) -> ImportError {
    ImportError::Parse {
        path: path.to_path_buf(),
        message: message.into(),
    }
}

/// Percent-decodes a relative URI's path (`my%20egg.bin` → `my egg.bin`).
fn percent_decode(uri: &str) -> Option<String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// The file a buffer URI names, beside `path`: only plain relative names inside its folder.
fn buffer_file(path: &Path, uri: &str) -> Result<PathBuf, ImportError> {
    if uri.starts_with("data:") {
        return Err(parse_error(
            path,
            "a buffer embedded as a data: URI is not supported (write the mesh as .glb)",
        ));
    }
    let name = percent_decode(uri).ok_or_else(|| {
        parse_error(
            path,
            format!("buffer URI `{}` is not valid", crate::echo::text(uri)),
        )
    })?;
    let rel = Path::new(&name);
    if name.contains("://")
        || rel.is_absolute()
        || rel
            .components()
            .any(|c| matches!(c, std::path::Component::ParentDir))
    {
        return Err(parse_error(
            path,
            format!(
                "buffer URI `{}` is not a file beside the .gltf",
                crate::echo::text(uri)
            ),
        ));
    }
    Ok(path.parent().unwrap_or(Path::new(".")).join(rel))
}

/// Reads the `.glb` or `.gltf` file at `path` into one [`Mesh`] (see the module docs), with normals it lacks
/// split at `crease_deg`.
pub fn read_gltf(path: &Path, crease_deg: f64) -> Result<Mesh, ImportError> {
    let open = |error| ImportError::Open {
        path: path.to_path_buf(),
        error,
    };
    let bytes = read_bytes(path, MAX_OBJ_BYTES).map_err(open)?;
    let file = gltf::Gltf::from_slice(&bytes).map_err(|e| parse_error(path, e.to_string()))?;
    let mut buffers: Vec<Vec<u8>> = Vec::new();
    for buffer in file.buffers() {
        let data = match buffer.source() {
            Source::Bin => file.blob.clone().ok_or_else(|| {
                parse_error(
                    path,
                    "a buffer refers to a BIN chunk the file does not have",
                )
            })?,
            Source::Uri(uri) => {
                let bin = buffer_file(path, uri)?;
                read_bytes(&bin, MAX_OBJ_BYTES)
                    .map_err(|error| ImportError::Open { path: bin, error })?
            }
        };
        if data.len() < buffer.length() {
            return Err(parse_error(
                path,
                format!(
                    "buffer {} has {} bytes, less than the {} it declares",
                    buffer.index(),
                    data.len(),
                    buffer.length()
                ),
            ));
        }
        buffers.push(data);
    }
    let scene = file
        .default_scene()
        .or_else(|| file.scenes().next())
        .ok_or_else(|| parse_error(path, "the file has no scene"))?;
    let mut mesh = Mesh::default();
    let mut normals: Vec<Option<[f32; 3]>> = Vec::new();
    let mut uvs_everywhere = true;
    let mut stack: Vec<(gltf::Node, Mat4)> = scene.nodes().map(|n| (n, Mat4::IDENTITY)).collect();
    let mut visited = 0usize;
    while let Some((node, parent)) = stack.pop() {
        visited += 1;
        if visited > file.nodes().len() * 4 + 16 {
            return Err(parse_error(path, "the node hierarchy has a cycle"));
        }
        let world = parent * Mat4::from_cols_array_2d(&node.transform().matrix());
        stack.extend(node.children().map(|c| (c, world)));
        let Some(m) = node.mesh() else { continue };
        let normal_matrix = Mat3::from_mat4(world).inverse().transpose();
        for primitive in m.primitives().filter(|p| p.mode() == Mode::Triangles) {
            let reader = primitive.reader(|b| buffers.get(b.index()).map(|d| &d[..]));
            let Some(positions) = reader.read_positions() else {
                continue;
            };
            let offset = mesh.positions.len();
            mesh.positions
                .extend(positions.map(|p| world.transform_point3(Vec3::from(p)).to_array()));
            let n = mesh.positions.len() - offset;
            if u32::try_from(mesh.positions.len()).is_err() {
                return Err(ImportError::TooLarge {
                    path: path.to_path_buf(),
                    count: mesh.positions.len() as u64,
                });
            }
            let indices: Vec<u32> = match reader.read_indices() {
                Some(i) => i.into_u32().collect(),
                None => (0..n as u32).collect(),
            };
            if let Some(&bad) = indices.iter().find(|&&i| i as usize >= n) {
                return Err(parse_error(
                    path,
                    format!("an index {bad} is out of range: the primitive has {n} vertices"),
                ));
            }
            let whole = indices.len() - indices.len() % 3;
            mesh.indices
                .extend(indices[..whole].iter().map(|&i| i + offset as u32));
            match reader.read_normals() {
                // Unit normals keep their bits (an identity transform changes nothing), as OBJ's do.
                Some(ns) => normals.extend(ns.map(|v| {
                    let t = normal_matrix * Vec3::from(v);
                    let t = if (f64::from(t.length()) - 1.0).abs() <= 1e-6 {
                        t
                    } else {
                        t.normalize_or_zero()
                    };
                    (t != Vec3::ZERO && t.is_finite()).then_some(t.to_array())
                })),
                None => normals.extend(std::iter::repeat_n(None, n)),
            }
            normals.resize(mesh.positions.len(), None);
            match reader.read_tex_coords(0) {
                Some(t) if uvs_everywhere => {
                    mesh.uvs.extend(t.into_f32());
                    if mesh.uvs.len() != mesh.positions.len() {
                        uvs_everywhere = false;
                    }
                }
                _ => uvs_everywhere = false,
            }
        }
    }
    finish(mesh, normals, uvs_everywhere, crease_deg, path)
}
