//! Reading meshes back in: Wavefront OBJ files through `tobj`.
//!
//! The file is taken as given: triangle winding is not changed, polygons are fanned into triangles (tobj's
//! `triangulate`), points and lines are dropped, and every object/group/material part is concatenated into
//! one [`Mesh`]. What is filled in or converted:
//! - **Normals**: the file's normals when every vertex of a part has one (renormalised only when their
//!   length is off by more than 1e-6, so unit normals keep their bits); a vertex with no normal, or a zero
//!   one, gets the area-weighted normal of its triangles (the sum of their cross products, in f64;
//!   degenerate triangles add nothing). A vertex used by no non-degenerate triangle gets `(0, 1, 0)`.
//! - **Texture coordinates**: kept only when every vertex has one, flipped back from OBJ's bottom-left
//!   origin to glTF's top-left (`v = 1 − v'`, in f32).
//! - [`Mesh::closed`]: set when the mesh is a closed, consistently wound 2-manifold once vertices are welded
//!   by position ([`Mesh::check_closed_manifold`]).
//!
//! Material libraries (`mtllib`) are not opened: only geometry is read.

use std::fs::File;
use std::io::{self, BufRead, BufReader};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};

use crate::Mesh;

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
pub fn read_obj(path: &Path) -> Result<Mesh, ImportError> {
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
    read_obj_from(&mut BufReader::with_capacity(1 << 20, file), path)
}

/// Reads OBJ text from `reader`; `path` is only used to name the source in errors.
pub fn read_obj_from(reader: &mut dyn BufRead, path: &Path) -> Result<Mesh, ImportError> {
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
    assemble(models.iter().map(|m| &m.mesh), path)
}

/// Concatenates tobj's single-indexed meshes into one [`Mesh`], filling in normals and flipping uvs.
fn assemble<'a>(
    parts: impl Iterator<Item = &'a tobj::Mesh>,
    path: &Path,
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
    mesh.normals = if normals.iter().all(Option::is_some) {
        normals.into_iter().flatten().collect()
    } else {
        let computed = area_weighted_normals(&mesh.positions, &mesh.indices);
        normals
            .into_iter()
            .zip(computed)
            .map(|(given, c)| given.unwrap_or(c))
            .collect()
    };
    mesh.closed = mesh.check_closed_manifold().is_ok();
    Ok(mesh)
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
        assert!(e.to_string().contains("test.obj"), "{e}");
        assert!(matches!(e, ImportError::Parse { .. }), "{e:?}");
        let e = parse("v 0 0 0\n").unwrap_err();
        assert!(matches!(e, ImportError::Empty { .. }), "{e:?}");
        let e = parse("v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap_err();
        assert!(matches!(e, ImportError::NonFinite { .. }), "{e:?}");
        let e = read_obj(Path::new("/nonexistent/dir/x.obj")).unwrap_err();
        assert!(e.to_string().contains("/nonexistent/dir/x.obj"), "{e}");
    }

    #[test]
    fn far_negative_texcoord_index_is_an_error_not_a_panic() {
        // tobj computes `vt * 2 + 1` unchecked: a relative index before the first `vt` overflows.
        let e = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\nf 1/-5/1 2/1/1 3/1/1\n")
            .unwrap_err();
        assert!(matches!(e, ImportError::Parse { .. }), "{e:?}");
    }
}
