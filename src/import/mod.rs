//! Reading meshes back in: Wavefront OBJ files through `tobj` (here), glTF 2.0 `.glb`/`.gltf` files through the
//! `gltf` crate ([`gltf`](mod@gltf)).
//!
//! The file is taken as given: triangle winding is not changed, polygons are fanned into triangles (tobj's
//! `triangulate`), points and lines are dropped, and every object/group/material part is concatenated into
//! one [`Mesh`]. What is filled in or converted:
//! - **Normals**: the file's normals when every vertex of a part has one (renormalised only when their
//!   length is off by more than 1e-6, so unit normals keep their bits); a vertex with no normal, or a zero
//!   one, gets per corner the area-weighted normal of those of its triangles within the crease angle of the
//!   corner's own face (the sum of their cross products, in f64; degenerate triangles add nothing), split into
//!   one vertex per distinct normal, so a cube keeps flat sides. A vertex used by no non-degenerate triangle
//!   gets `(0, 1, 0)`.
//! - **Texture coordinates**: kept only when every vertex has one, flipped back from OBJ's bottom-left
//!   origin to glTF's top-left (`v = 1 − v'`, in f32).
//! - [`Mesh::closed`]: set when the mesh is a closed, consistently wound 2-manifold once vertices are welded
//!   by position ([`Mesh::check_closed_manifold`]).
//!
//! Material libraries (`mtllib`) are not opened: only geometry is read.

use crate::location::Location;
use std::fs::File;
use std::io::{self, BufRead, BufReader, Read};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use crate::Mesh;

pub mod gltf;
pub use gltf::read_gltf;

/// Default crease angle for the normals an OBJ file lacks, degrees: the profile's default, so an imported cube
/// has flat sides and an imported sphere is smooth.
pub const DEFAULT_CREASE_DEG: f64 = crate::revolve::RevolveOptions::DEFAULT_CREASE_DEG;

/// The normal given to a vertex that no non-degenerate triangle touches: +y, the up axis.
pub const FALLBACK_NORMAL: [f32; 3] = [0.0, 1.0, 0.0];

/// How far from 1 a file normal's length may be before it is renormalised (the mesh contract, SPEC §4).
const UNIT_TOLERANCE: f64 = 1e-6;

/// Why a mesh file could not be read. Every variant names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ImportError {
    /// The file could not be opened.
    #[error("cannot open {}: {error}", path.display())]
    Open {
        /// The file.
        path: PathBuf,
        /// What the operating system said.
        error: io::Error,
    },
    /// tobj could not parse the file.
    #[error("cannot read OBJ file {}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// tobj's message.
        message: String,
    },
    /// A position, normal or texture coordinate is NaN or infinite.
    #[error("{}: {what} is not finite", path.display())]
    NonFinite {
        /// The file.
        path: PathBuf,
        /// Which value, e.g. `vertex 3 position [NaN, 0.0, 1.0]`.
        what: String,
    },
    /// The file holds no triangles.
    #[error("{}: the file holds no triangles", path.display())]
    Empty {
        /// The file.
        path: PathBuf,
    },
    /// A line that is wrong before any parser sees it: a face index out of range, or text that is not UTF-8.
    #[error("{at}: {message}")]
    Line {
        /// The file and the line.
        at: Location,
        /// What is wrong.
        message: String,
    },
    /// More vertices than 32-bit indices can address.
    #[error("{}: {count} vertices do not fit 32-bit indices", path.display())]
    TooLarge {
        /// The file.
        path: PathBuf,
        /// The vertex count reached.
        count: u64,
    },
}

/// Reads the OBJ file at `path` into one [`Mesh`] (see the module docs for what is converted).
///
/// The text is checked line by line first ([`check_obj`]): comments may hold any bytes, everything else must be
/// UTF-8, and every face index must name a vertex, texture coordinate or normal defined before it, so that no
/// malformed index reaches tobj (whose index arithmetic wraps in release builds and panics in debug ones).
pub fn read_obj(path: &Path) -> Result<Mesh, ImportError> {
    read_obj_with_crease(path, DEFAULT_CREASE_DEG)
}

/// [`read_obj`] with the crease angle (degrees) that splits computed normals where faces meet at a sharper
/// angle ([`DEFAULT_CREASE_DEG`] by default; 180 gives every vertex one smooth normal).
pub fn read_obj_with_crease(path: &Path, crease_deg: f64) -> Result<Mesh, ImportError> {
    let open = |error| ImportError::Open {
        path: path.to_path_buf(),
        error,
    };
    let file = File::open(path).map_err(open)?;
    // A device or a pipe has no length to check before reading, and `/dev/zero` never ends: only regular files,
    // and none larger than the cap.
    let meta = file.metadata().map_err(open)?;
    if !meta.is_file() || meta.len() > crate::limits::MAX_OBJ_BYTES {
        return Err(open(io::Error::new(
            io::ErrorKind::InvalidData,
            if meta.is_file() {
                format!(
                    "{} bytes, more than the {} GiB revolve reads from an OBJ file",
                    meta.len(),
                    crate::limits::MAX_OBJ_BYTES >> 30
                )
            } else {
                "not a regular file".to_string()
            },
        )));
    }
    let mut bytes = Vec::with_capacity(meta.len() as usize);
    BufReader::with_capacity(1 << 20, file)
        .read_to_end(&mut bytes)
        .map_err(open)?;
    let text = check_obj(&bytes, path)?;
    read_obj_text(&mut text.as_bytes(), path, crease_deg)
}

/// The OBJ text of `bytes` with every comment removed, after checking each line: non-comment text must be UTF-8,
/// `v`, `vt` and `vn` lines must hold 3, 1 and 3 numbers or more, and each index of an `f` line must be a non-zero
/// integer naming an element defined on an earlier line (`1 ..= count`, or `-count ..= -1` counting back). Errors
/// name the line.
pub fn check_obj(bytes: &[u8], path: &Path) -> Result<String, ImportError> {
    let bad = |line: usize, message: String| ImportError::Line {
        at: Location::line(path.display().to_string(), line),
        message,
    };
    let mut out = String::with_capacity(bytes.len());
    let mut counts = [0i64; 3]; // v, vt, vn
    for (i, raw) in bytes.split(|&b| b == b'\n').enumerate() {
        let line = i + 1;
        let body = match raw.iter().position(|&b| b == b'#') {
            Some(k) => &raw[..k],
            None => raw,
        };
        let body = std::str::from_utf8(body).map_err(|e| {
            bad(
                line,
                format!(
                    "not UTF-8 text (byte {} of the line); only comments may hold other bytes",
                    e.valid_up_to() + 1
                ),
            )
        })?;
        let mut words = body.split_whitespace();
        // A vertex, texture coordinate or normal line's numbers (tobj names no line in its errors).
        let numbers = |words: std::str::SplitWhitespace<'_>, what: &str| {
            let mut values = Vec::new();
            for w in words {
                match w.parse::<f32>() {
                    Ok(v) => values.push(v),
                    Err(_) => {
                        return Err(bad(
                            line,
                            format!(
                                "`{}` in a {what} line is not a number",
                                crate::echo::text(w)
                            ),
                        ));
                    }
                }
            }
            Ok(values)
        };
        let count_error = |what: &str, rule: &str, found: usize| {
            bad(
                line,
                format!("a {what} line needs {rule} numbers, found {found}"),
            )
        };
        // What tobj reads of the line; the text handed on (a one-number `vt u` gets its `v = 0`).
        let mut text = std::borrow::Cow::Borrowed(body);
        match words.next() {
            Some("v") => {
                let v = numbers(words, "vertex")?;
                match v.len() {
                    0..=2 => return Err(count_error("vertex", "3", v.len())),
                    3 | 6 => {}
                    4 if v[3] == 0.0 => {
                        return Err(bad(
                            line,
                            "a vertex's weight w (its fourth number) is 0: x/w, y/w and z/w are undefined"
                                .to_string(),
                        ));
                    }
                    4 => {}
                    n => {
                        return Err(count_error(
                            "vertex",
                            "3, 4 (x y z w) or 6 (x y z and a colour r g b)",
                            n,
                        ));
                    }
                }
                counts[0] += 1;
            }
            Some("vt") => {
                match numbers(words, "texture coordinate")?.len() {
                    0 => return Err(count_error("texture coordinate", "1 to 3", 0)),
                    1 => text = format!("{body} 0").into(),
                    2 | 3 => {}
                    n => return Err(count_error("texture coordinate", "1 to 3", n)),
                }
                counts[1] += 1;
            }
            Some("vn") => {
                let n = numbers(words, "normal")?.len();
                if n != 3 {
                    return Err(count_error("normal", "3", n));
                }
                counts[2] += 1;
            }
            Some(kind @ ("f" | "l")) => {
                let what_line = if kind == "f" { "face" } else { "line" };
                let mut corners = 0;
                for corner in words {
                    corners += 1;
                    if corner.split('/').count() > 3 {
                        return Err(bad(
                            line,
                            format!(
                                "`{}` has more than three parts (v, v/vt, v//vn or v/vt/vn)",
                                crate::echo::text(corner)
                            ),
                        ));
                    }
                    for (k, part) in corner.split('/').enumerate() {
                        if part.is_empty() {
                            continue; // `v//vn`
                        }
                        let what = ["vertex", "texture coordinate", "normal"][k];
                        let index: i64 = part.parse().map_err(|_| {
                            bad(
                                line,
                                format!("`{}` is not a {what} index", crate::echo::text(part)),
                            )
                        })?;
                        let n = counts[k];
                        if index == 0 || index > n || index < -n {
                            return Err(bad(
                                line,
                                format!(
                                    "{what} index {index} is out of range: {n} defined before this line (1 to {n}, or -1 to -{n} counting back)"
                                ),
                            ));
                        }
                    }
                }
                let need = if kind == "f" { 3 } else { 2 };
                if corners < need {
                    return Err(bad(
                        line,
                        format!("a {what_line} needs at least {need} corners, found {corners}"),
                    ));
                }
            }
            Some("usemtl") if body.split_whitespace().nth(1).is_none() => {
                return Err(bad(line, "`usemtl` names no material".to_string()));
            }
            _ => {}
        }
        out.push_str(&text);
        out.push('\n');
    }
    Ok(out)
}

/// Reads OBJ text from `reader`, checked line by line like a file ([`check_obj`]); `path` is only used to
/// name the source in errors.
pub fn read_obj_from(reader: &mut dyn BufRead, path: &Path) -> Result<Mesh, ImportError> {
    let mut bytes = Vec::new();
    reader
        .read_to_end(&mut bytes)
        .map_err(|e| ImportError::Parse {
            path: path.to_path_buf(),
            message: format!("read error: {e}"),
        })?;
    let text = check_obj(&bytes, path)?;
    read_obj_text(&mut text.as_bytes(), path, DEFAULT_CREASE_DEG)
}

fn read_obj_text(
    reader: &mut dyn BufRead,
    path: &Path,
    crease_deg: f64,
) -> Result<Mesh, ImportError> {
    // The update covers tobj's feature-gated fields (`merging`, `reordering`) should feature unification
    // ever turn them on.
    #[allow(clippy::needless_update)]
    let options = tobj::LoadOptions {
        single_index: true,
        triangulate: true,
        ignore_points: true,
        ignore_lines: true,
        ..Default::default()
    };
    let parse_error = |message: String| ImportError::Parse {
        path: path.to_path_buf(),
        message,
    };
    // Materials are never loaded: the loader refuses every library, which tobj records and carries on.
    let refuse_mtl = |_: &Path| Err(tobj::LoadError::OpenFileFailed);
    // tobj 4.0.5 overflows (and so panics in debug builds) on some malformed face indices such as
    // `f 1/-5/1` (a relative index before the first `vt`); turn that into an error rather than let a bad file abort the program.
    let loaded = catch_unwind(AssertUnwindSafe(|| {
        tobj::load_obj_buf(&mut &mut *reader, &options, refuse_mtl)
    }))
    .map_err(|_| parse_error("malformed face indices (the OBJ parser panicked)".to_owned()))?;
    let (models, _materials) = loaded.map_err(|e| parse_error(e.to_string()))?;
    assemble(models.iter().map(|m| &m.mesh), path, crease_deg)
}

/// Concatenates tobj's single-indexed meshes into one [`Mesh`], filling in normals and flipping uvs.
fn assemble<'a>(
    parts: impl Iterator<Item = &'a tobj::Mesh>,
    path: &Path,
    crease_deg: f64,
) -> Result<Mesh, ImportError> {
    let mut mesh = Mesh::default();
    let mut normals: Vec<Option<[f32; 3]>> = Vec::new();
    let mut uvs_everywhere = true;
    for part in parts {
        let offset = mesh.positions.len();
        let n = part.positions.len() / 3;
        if u32::try_from(offset + n).is_err() {
            return Err(ImportError::TooLarge {
                path: path.to_path_buf(),
                count: (offset + n) as u64,
            });
        }
        mesh.positions
            .extend(part.positions.chunks_exact(3).map(|p| [p[0], p[1], p[2]]));
        mesh.indices
            .extend(part.indices.iter().map(|&i| i + offset as u32));
        if part.normals.len() == 3 * n {
            normals.extend(
                part.normals
                    .chunks_exact(3)
                    .map(|m| unit_or_none([m[0], m[1], m[2]])),
            );
        } else {
            // Missing, or only some vertices have one (then tobj's list is not per vertex): recompute all.
            normals.extend(std::iter::repeat_n(None, n));
        }
        if part.texcoords.len() == 2 * n && uvs_everywhere {
            mesh.uvs
                .extend(part.texcoords.chunks_exact(2).map(|t| [t[0], 1.0 - t[1]]));
        } else if n > 0 {
            uvs_everywhere = false;
        }
    }
    // A file normal that is NaN/inf is reported, not silently replaced.
    for (i, m) in normals.iter().enumerate() {
        if let Some(m) = m
            && m.iter().any(|c| !c.is_finite())
        {
            return Err(ImportError::NonFinite {
                path: path.to_path_buf(),
                what: format!("vertex {i} normal {m:?}"),
            });
        }
    }
    finish(mesh, normals, uvs_everywhere, crease_deg, path)
}

/// The last step of every import: texture coordinates only when every vertex had one, at least one triangle,
/// finite positions and coordinates, the file's normals where every vertex has one, else the missing ones
/// computed and split at `crease_deg` ([`crease_normals`]); then whether the mesh is closed.
pub(crate) fn finish(
    mut mesh: Mesh,
    normals: Vec<Option<[f32; 3]>>,
    uvs_everywhere: bool,
    crease_deg: f64,
    path: &Path,
) -> Result<Mesh, ImportError> {
    if !uvs_everywhere {
        mesh.uvs.clear();
    }
    if mesh.indices.len() < 3 {
        return Err(ImportError::Empty {
            path: path.to_path_buf(),
        });
    }
    check_finite(&mesh.positions, "position", path)?;
    check_finite(&mesh.uvs, "uv", path)?;
    if normals.iter().all(Option::is_some) {
        mesh.normals = normals.into_iter().flatten().collect();
    } else {
        crease_normals(&mut mesh, &normals, crease_deg.to_radians());
    }
    mesh.closed = mesh.check_closed_manifold().is_ok();
    Ok(mesh)
}

/// Fills in the normals `given` lacks, splitting a vertex where its faces meet at a crease: each corner of a
/// triangle gets the area-weighted normal of those of the vertex's triangles whose face normal lies within
/// `crease` radians of its own, so a cube's corner has three normals (flat sides) and a finely tessellated
/// sphere one (smooth). Corners of one vertex that end with the same normal share one vertex; a vertex with a
/// normal in the file is kept as it is. The same rule as a profile's crease angle, applied to faces.
fn crease_normals(mesh: &mut Mesh, given: &[Option<[f32; 3]>], crease: f64) {
    let pos = |i: u32| mesh.positions[i as usize].map(f64::from);
    let tris = mesh.indices.len() / 3;
    // Face cross products (area-weighted normals) in f64; a degenerate face has none.
    let cross: Vec<Option<[f64; 3]>> = (0..tris)
        .map(|t| {
            let [a, b, c] = [0, 1, 2].map(|k| pos(mesh.indices[3 * t + k]));
            let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
            let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
            let x = [
                u[1] * v[2] - u[2] * v[1],
                u[2] * v[0] - u[0] * v[2],
                u[0] * v[1] - u[1] * v[0],
            ];
            let len = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
            (len > 0.0 && len.is_finite()).then_some(x)
        })
        .collect();
    let unit = |x: [f64; 3]| {
        let len = (x[0] * x[0] + x[1] * x[1] + x[2] * x[2]).sqrt();
        x.map(|c| c / len)
    };
    // The triangles around each vertex.
    let n = mesh.positions.len();
    let mut start = vec![0usize; n + 1];
    for &i in &mesh.indices {
        start[i as usize + 1] += 1;
    }
    for i in 0..n {
        start[i + 1] += start[i];
    }
    let mut fill = start.clone();
    let mut around = vec![0usize; mesh.indices.len()];
    for (c, &i) in mesh.indices.iter().enumerate() {
        around[fill[i as usize]] = c / 3;
        fill[i as usize] += 1;
    }
    let cos_crease = crease.cos();
    let mut positions = Vec::with_capacity(n);
    let mut uvs = Vec::with_capacity(if mesh.uvs.is_empty() { 0 } else { n });
    let mut normals = Vec::with_capacity(n);
    let mut first_copy: Vec<Option<u32>> = vec![None; n];
    let mut copies: std::collections::HashMap<(u32, [u32; 3]), u32> =
        std::collections::HashMap::new();
    let push = |v: usize,
                normal: [f32; 3],
                positions: &mut Vec<[f32; 3]>,
                normals: &mut Vec<[f32; 3]>,
                uvs: &mut Vec<[f32; 2]>| {
        let new = positions.len() as u32;
        positions.push(mesh.positions[v]);
        normals.push(normal);
        if !mesh.uvs.is_empty() {
            uvs.push(mesh.uvs[v]);
        }
        new
    };
    let mut indices = Vec::with_capacity(mesh.indices.len());
    for c in 0..mesh.indices.len() {
        let v = mesh.indices[c] as usize;
        if let Some(m) = given[v] {
            let id = *first_copy[v]
                .get_or_insert_with(|| push(v, m, &mut positions, &mut normals, &mut uvs));
            indices.push(id);
            continue;
        }
        let own = cross[c / 3].map(unit);
        let mut sum = [0.0f64; 3];
        for &f in &around[start[v]..start[v + 1]] {
            let Some(x) = cross[f] else { continue };
            let within = match own {
                Some(o) => {
                    let u = unit(x);
                    o[0] * u[0] + o[1] * u[1] + o[2] * u[2] >= cos_crease
                }
                None => true, // a degenerate corner takes the vertex's smooth normal
            };
            if within {
                for k in 0..3 {
                    sum[k] += x[k];
                }
            }
        }
        let len = (sum[0] * sum[0] + sum[1] * sum[1] + sum[2] * sum[2]).sqrt();
        let normal = if len > 0.0 && len.is_finite() {
            sum.map(|s| (s / len) as f32)
        } else {
            FALLBACK_NORMAL
        };
        let key = (v as u32, normal.map(f32::to_bits));
        let id = *copies
            .entry(key)
            .or_insert_with(|| push(v, normal, &mut positions, &mut normals, &mut uvs));
        indices.push(id);
    }
    mesh.positions = positions;
    mesh.normals = normals;
    mesh.uvs = uvs;
    mesh.indices = indices;
}

/// `m` itself when it is unit length within [`UNIT_TOLERANCE`], renormalised when it is finite and
/// non-zero, `None` when it is zero (so it is recomputed). Non-finite values pass through to be reported.
fn unit_or_none(m: [f32; 3]) -> Option<[f32; 3]> {
    if m.iter().any(|c| !c.is_finite()) {
        return Some(m);
    }
    let v = m.map(f64::from);
    let len = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if (len - 1.0).abs() <= UNIT_TOLERANCE {
        Some(m)
    } else if len > 0.0 && len.is_finite() {
        Some(v.map(|c| (c / len) as f32))
    } else {
        None
    }
}

/// Fails on the first non-finite component of `values`.
fn check_finite<const N: usize>(
    values: &[[f32; N]],
    what: &str,
    path: &Path,
) -> Result<(), ImportError> {
    match values.iter().position(|v| v.iter().any(|c| !c.is_finite())) {
        Some(i) => Err(ImportError::NonFinite {
            path: path.to_path_buf(),
            what: format!("vertex {i} {what} {:?}", values[i]),
        }),
        None => Ok(()),
    }
}

/// Area-weighted vertex normals: each vertex gets the normalised sum of the cross products (twice the
/// area times the unit normal) of the triangles that use it, computed in f64. Degenerate triangles add
/// nothing; a vertex with a zero sum gets [`FALLBACK_NORMAL`].
pub fn area_weighted_normals(positions: &[[f32; 3]], indices: &[u32]) -> Vec<[f32; 3]> {
    let mut sum = vec![[0.0f64; 3]; positions.len()];
    for tri in indices.chunks_exact(3) {
        let Some(corners) = tri
            .iter()
            .map(|&i| positions.get(i as usize).map(|p| p.map(f64::from)))
            .collect::<Option<Vec<_>>>()
        else {
            continue;
        };
        let [a, b, c] = [corners[0], corners[1], corners[2]];
        let u = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let v = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let cross = [
            u[1] * v[2] - u[2] * v[1],
            u[2] * v[0] - u[0] * v[2],
            u[0] * v[1] - u[1] * v[0],
        ];
        if cross.iter().any(|c| !c.is_finite()) || cross == [0.0; 3] {
            continue;
        }
        for &i in tri {
            let s = &mut sum[i as usize];
            for k in 0..3 {
                s[k] += cross[k];
            }
        }
    }
    sum.into_iter()
        .map(|s| {
            let len = (s[0] * s[0] + s[1] * s[1] + s[2] * s[2]).sqrt();
            if len > 0.0 && len.is_finite() {
                s.map(|c| (c / len) as f32)
            } else {
                FALLBACK_NORMAL
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<Mesh, ImportError> {
        read_obj_from(&mut text.as_bytes(), Path::new("test.obj"))
    }

    #[test]
    fn computes_area_weighted_normals_when_missing() {
        // One counter-clockwise triangle in z = 0: every corner gets +z.
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
        assert!(!m.closed);
        assert!(m.uvs.is_empty());
    }

    const CUBE: &str = "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\nv 1 0 1\nv 1 1 1\nv 0 1 1\n\
        f 1 4 3 2\nf 5 6 7 8\nf 1 2 6 5\nf 2 3 7 6\nf 3 4 8 7\nf 4 1 5 8\n";

    #[test]
    fn a_cube_without_normals_gets_flat_sides() {
        // Each of the 8 corners meets three faces at 90°, past the 30° crease: three vertices per corner, each
        // with its face's axis-aligned normal, and the mesh is still closed once welded by position.
        let m = parse(CUBE).unwrap();
        assert_eq!(m.vertex_count(), 24);
        for t in 0..m.triangle_count() {
            let f = m.face_cross(t);
            let len = (f[0] * f[0] + f[1] * f[1] + f[2] * f[2]).sqrt();
            for v in m.triangle(t) {
                let n = m.normals[v as usize].map(f64::from);
                let cos = (n[0] * f[0] + n[1] * f[1] + n[2] * f[2]) / len;
                assert!(
                    (cos - 1.0).abs() < 1e-12,
                    "corner normal {n:?} of face {f:?}"
                );
            }
        }
        assert!(m.closed);
        // With creases off (180°) every corner is one smooth vertex pointing out of the corner (the fanned
        // quads weight its three faces unequally, so within 20° of the diagonal rather than on it).
        let text = check_obj(CUBE.as_bytes(), Path::new("cube.obj")).unwrap();
        let smooth = read_obj_text(&mut text.as_bytes(), Path::new("cube.obj"), 180.0).unwrap();
        assert_eq!(smooth.vertex_count(), 8);
        for (p, n) in smooth.positions.iter().zip(&smooth.normals) {
            let out = p.map(|c| (c - 0.5) / 0.75f32.sqrt());
            let cos: f32 = (0..3).map(|k| out[k] * n[k]).sum();
            assert!(cos > 20f32.to_radians().cos(), "{p:?}: {n:?}");
        }
    }

    #[test]
    fn face_indices_are_checked_with_their_line_before_tobj() {
        let bad = |text: &str| {
            check_obj(text.as_bytes(), Path::new("m.obj"))
                .unwrap_err()
                .to_string()
        };
        let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
        let e = bad(&format!("{tri}f 1 2 -6148914691236517207\n"));
        assert!(
            e.starts_with("m.obj:4:") && e.contains("out of range"),
            "{e}"
        );
        assert!(bad(&format!("{tri}f 1 2 4\n")).contains("vertex index 4 is out of range"));
        assert!(bad(&format!("{tri}f 1 2 0\n")).contains("index 0"));
        assert!(bad(&format!("{tri}f 1/1 2/1 3/1\n")).contains("texture coordinate index 1"));
        assert!(bad(&format!("{tri}f 1//2 2//2 3//2\n")).contains("normal index 2"));
        assert!(bad(&format!("{tri}f 1 2 x\n")).contains("`x` is not a vertex index"));
        let e = bad("v 0 0 0\nv 1 x 0\n");
        assert!(
            e.starts_with("m.obj:2:") && e.contains("`x` in a vertex line"),
            "{e}"
        );
        assert!(bad("v 0 0\n").contains("needs 3 numbers, found 2"));
        assert!(bad("vn 0 1\n").contains("normal line needs 3"));
        // Everything else tobj would refuse without a line is named with it first.
        for (text, needle) in [
            ("v 0 0 0 0\n", "weight w"),
            ("v 0 0 0 1 1\n", "found 5"),
            ("v 0 0 0 1 1 1 1\n", "found 7"),
            (
                "vt\n",
                "texture coordinate line needs 1 to 3 numbers, found 0",
            ),
            ("vt 0 0 0 0\n", "found 4"),
            ("vn 0 0 1 0\n", "found 4"),
            (
                &format!("{tri}f 1/1/1/1 2 3\n") as &str,
                "more than three parts",
            ),
            (
                &format!("{tri}f\n") as &str,
                "a face needs at least 3 corners, found 0",
            ),
            (&format!("{tri}f 1 2\n") as &str, "found 2"),
            (
                &format!("{tri}l 9 1\n") as &str,
                "vertex index 9 is out of range",
            ),
            ("usemtl\n", "names no material"),
        ] {
            let e = bad(text);
            let line = text.lines().count();
            assert!(
                e.starts_with(&format!("m.obj:{line}:")) && e.contains(needle),
                "{text:?}: {e}"
            );
        }
        // A one-number texture coordinate is valid OBJ (v = 0): handed on with its 0, so tobj reads it.
        let m = parse(&format!("{tri}vt 0.25\nf 1/1 2/1 3/1\n")).unwrap();
        assert_eq!(m.uvs[0], [0.25, 1.0]);
        // Counting back from the last definition is fine, and comments may hold any bytes.
        let mut ok = format!("{tri}vn 0 0 1\nf -3//1 -2//-1 -1//1 # ").into_bytes();
        ok.extend_from_slice(b"caf\xe9\n");
        let text = check_obj(&ok, Path::new("m.obj")).unwrap();
        assert!(!text.contains('#'));
        // Outside a comment, bytes that are not UTF-8 are named with the line.
        let e = check_obj(b"v 0 0 0\nv 1 \xff 0\n", Path::new("m.obj"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("m.obj:2:") && e.contains("UTF-8"), "{e}");
    }

    #[test]
    fn quad_is_fanned_and_uvs_flipped() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 1 1\nvt 0 1\nf 1/1 2/2 3/3 4/4\n").unwrap();
        assert_eq!(m.triangle_count(), 2);
        assert_eq!(m.uvs[0], [0.0, 1.0]);
        assert_eq!(m.uvs[2], [1.0, 0.0]);
    }

    #[test]
    fn partial_uvs_are_dropped_and_partial_normals_recomputed() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0.5 0.5\nvn 0 0 2\nf 1/1/1 2//1 3\n").unwrap();
        assert!(m.uvs.is_empty());
        assert_eq!(m.normals, vec![[0.0, 0.0, 1.0]; 3]);
    }

    #[test]
    fn non_unit_file_normals_are_renormalised_and_zero_ones_recomputed() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 0\nvn 3 0 4\nf 1//1 2//2 3//2\n").unwrap();
        assert_eq!(
            m.normals[0],
            [0.0, 0.0, 1.0],
            "zero normal recomputed from the face"
        );
        assert_eq!(m.normals[1], [0.6, 0.0, 0.8]);
    }

    #[test]
    fn degenerate_triangles_add_nothing() {
        let n = area_weighted_normals(&[[0.0; 3], [1.0, 0.0, 0.0], [2.0, 0.0, 0.0]], &[0, 1, 2]);
        assert_eq!(n, vec![FALLBACK_NORMAL; 3]);
    }

    #[test]
    fn errors_name_the_file() {
        let e = parse("v 0 0 0\nf 1 2 3\n").unwrap_err();
        assert!(e.to_string().starts_with("test.obj:2:"), "{e}");
        assert!(
            matches!(e, ImportError::Line { ref at, .. } if at.line == 2),
            "{e:?}"
        );
        let e = parse("v 0 0 0\n").unwrap_err();
        assert!(matches!(e, ImportError::Empty { .. }), "{e:?}");
        let e = parse("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap_err();
        assert!(matches!(e, ImportError::NonFinite { .. }), "{e:?}");
        let e = read_obj(Path::new("/nonexistent/dir/x.obj")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/dir/x.obj"), "{e}");
    }

    #[test]
    fn far_negative_texcoord_index_is_an_error_not_a_panic() {
        // tobj computes `vt * 2 + 1` unchecked: a relative index before the first `vt` overflows. The line
        // check refuses it first, through the reader API too.
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/-5/1 2/1/1 3/1/1\n")
            .unwrap_err();
        assert!(
            matches!(e, ImportError::Line { ref at, .. } if at.line == 6),
            "{e:?}"
        );
    }
}
