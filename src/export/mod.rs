//! Mesh writers: glTF 2.0 (`.glb`, or `.gltf` with a `.bin` beside it) and Wavefront OBJ (SPEC §8).
//!
//! Every writer takes `&Mesh` and any [`Write`], so the same code serves files, memory buffers and tests;
//! [`save`] picks the format from the file extension and writes atomically.
//!
//! Rules shared by all formats:
//! - An **empty mesh** (no triangles) is refused with [`ExportError::EmptyMesh`] instead of writing a file: a
//!   glTF accessor of count 0 is invalid, and an OBJ without faces reads back as nothing.
//! - A mesh whose buffers disagree (normals or uvs not one per position, an index out of range, an index
//!   count that is not a multiple of 3, a NaN or infinite value) is refused with
//!   [`ExportError::InvalidMesh`] before anything is written, so no file ever holds NaN. glTF also requires
//!   unit normals (the Khronos validator rejects others): normals further than [`GLTF_NORMAL_TOLERANCE`] from
//!   length 1 are refused for glTF, written as given for OBJ.
//! - Values are written as the mesh's f32 bits: glTF stores them raw, OBJ prints the shortest decimal that
//!   parses back to the same f32.

pub mod gltf;
pub mod obj;

use std::fmt;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use rayon::prelude::*;

use crate::Mesh;
use crate::output::{TempFile, commit_pair, write_atomic};

/// How far from 1 a normal's length may be before the glTF writers refuse the mesh. The mesh's own
/// contract is 1e-6 (SPEC §4); the Khronos validator flags normals off by more than about 5e-4.
pub const GLTF_NORMAL_TOLERANCE: f64 = 1e-4;

/// An output file format, chosen by extension.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Format {
    /// Binary glTF 2.0: one self-contained `.glb` file.
    Glb,
    /// glTF 2.0 JSON (`.gltf`) with its binary buffer in a `.bin` file of the same stem beside it.
    Gltf,
    /// Wavefront OBJ (`.obj`): positions, normals, optional texture coordinates, triangles.
    Obj,
}

impl Format {
    /// Every format, in the order error messages list them.
    pub const ALL: [Format; 3] = [Format::Glb, Format::Gltf, Format::Obj];

    /// The format named by `path`'s extension (`glb`, `gltf` or `obj`, any letter case).
    ///
    /// A missing or unknown extension is an [`ExportError::UnsupportedExtension`] naming the path and the
    /// extensions that are understood.
    pub fn from_path(path: &Path) -> Result<Format, ExportError> {
        let ext = path.extension().and_then(|e| e.to_str()).unwrap_or("");
        Format::ALL
            .into_iter()
            .find(|f| ext.eq_ignore_ascii_case(f.extension()))
            .ok_or_else(|| ExportError::UnsupportedExtension {
                path: path.to_path_buf(),
            })
    }

    /// The canonical file extension, without the dot.
    pub fn extension(self) -> &'static str {
        match self {
            Format::Glb => "glb",
            Format::Gltf => "gltf",
            Format::Obj => "obj",
        }
    }
}

impl fmt::Display for Format {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Format::Glb => "glTF binary (.glb)",
            Format::Gltf => "glTF JSON (.gltf + .bin)",
            Format::Obj => "Wavefront OBJ (.obj)",
        })
    }
}

/// Why a mesh could not be exported.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ExportError {
    /// Creating, writing, syncing or renaming a file failed; `path` is the file concerned.
    #[error("cannot write {}: {error}", path.display())]
    Io {
        /// The file that could not be written (the final name, not the temporary one).
        path: PathBuf,
        /// What the operating system said.
        error: io::Error,
    },
    /// Writing to a caller-supplied writer failed (the writer functions do not know any path).
    #[error("write failed: {0}")]
    Write(#[from] io::Error),
    /// The output path's extension names no supported format.
    #[error(
        "cannot tell the output format of {}: expected the extension .glb, .gltf or .obj",
        path.display()
    )]
    UnsupportedExtension {
        /// The path as given.
        path: PathBuf,
    },
    /// The mesh has no triangles, and an empty file would be invalid (glTF) or useless (OBJ).
    #[error("the mesh has no triangles: nothing to export (an empty glTF accessor is invalid)")]
    EmptyMesh,
    /// The mesh's buffers are inconsistent or hold values the format cannot carry.
    #[error("the mesh cannot be exported: {0}")]
    InvalidMesh(String),
    /// A length does not fit the 32-bit fields of the GLB container.
    #[error("{what} would be {bytes} bytes, more than the 4 GiB limit of the GLB container")]
    TooLarge {
        /// What overflowed.
        what: &'static str,
        /// Its length in bytes.
        bytes: u64,
    },
    /// Serialising the glTF JSON failed.
    #[error("cannot serialise the glTF JSON: {0}")]
    Json(#[from] gltf_json::Error),
}

impl ExportError {
    /// Attaches `path` to a bare [`ExportError::Write`], leaving every other error as it is.
    fn at(self, path: &Path) -> ExportError {
        match self {
            ExportError::Write(error) => ExportError::Io {
                path: path.to_path_buf(),
                error,
            },
            other => other,
        }
    }
}

/// Writes `mesh` to `path` in the format its extension names (see [`Format::from_path`]).
///
/// The write is atomic (SPEC §8): data goes to a hidden temporary file in the same folder, which is synced
/// and renamed over `path` only once complete; on any error the temporary file is removed and an existing
/// `path` is left untouched.
///
/// For `.gltf` the buffer goes to the `.bin` file [`gltf_bin_path`] names, beside it. Both temporary files are
/// written and synced first, then renamed as a pair ([`crate::output::commit_pair`]): the `.bin`, then the
/// `.gltf`, under a lock on the folder, so two runs writing the same pair cannot leave one's `.gltf` beside the
/// other's `.bin`; if the `.gltf`'s rename fails, the old `.bin` is put back. A reader that opens the pair
/// between the two renames can still see the new `.bin` beside the old `.gltf`.
///
/// # Examples
///
/// ```
/// use revolve::{Profile, RevolveOptions, revolve};
///
/// let (mesh, _) = revolve(&Profile::parse("0 0\n1 0\n0 1\n")?, &RevolveOptions::default())?;
/// let path = std::env::temp_dir().join(format!("revolve-doc-{}.glb", std::process::id()));
/// revolve::export::save(&mesh, &path)?; // the format from the extension: .glb, .gltf (+ .bin) or .obj
/// assert_eq!(&std::fs::read(&path)?[..4], b"glTF");
/// std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn save(mesh: &Mesh, path: &Path) -> Result<(), ExportError> {
    match Format::from_path(path)? {
        Format::Glb => write_atomic(path, |w| gltf::write_glb(mesh, w)).map_err(|e| e.at(path)),
        Format::Obj => write_atomic(path, |w| obj::write_obj(mesh, w)).map_err(|e| e.at(path)),
        Format::Gltf => save_gltf_pair(mesh, path),
    }
}

/// The `.bin` file that [`save`] writes beside a `.gltf` file: same folder, the `.gltf`'s stem with every
/// character but ASCII letters, digits, `-`, `.` and `_` replaced by `_` (`my egg.gltf` → `my_egg.bin`). The
/// buffer's URI then needs no percent-encoding, which several readers (trimesh, assimp) do not decode.
pub fn gltf_bin_path(gltf_path: &Path) -> PathBuf {
    let stem = gltf_path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let safe: String = stem
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || matches!(c, '-' | '.' | '_') {
                c
            } else {
                '_'
            }
        })
        .collect();
    gltf_path.with_file_name(format!("{safe}.bin"))
}

/// Writes `path` (`.gltf`) and its `.bin` as described in [`save`].
fn save_gltf_pair(mesh: &Mesh, path: &Path) -> Result<(), ExportError> {
    let bin_path = gltf_bin_path(path);
    let bin_name = bin_path.file_name().unwrap_or_default();
    let bin_uri = percent_encode(bin_name.as_encoded_bytes());
    let io_at = |target: &Path| {
        let target = target.to_path_buf();
        move |error| ExportError::Io {
            path: target.clone(),
            error,
        }
    };
    let json_tmp = TempFile::create(path).map_err(io_at(path))?;
    let bin_tmp = TempFile::create(&bin_path).map_err(io_at(&bin_path))?;
    let mut json = TrackedFile::create(&json_tmp, path)?;
    let mut bin = TrackedFile::create(&bin_tmp, &bin_path)?;
    if let Err(e) = gltf::write_gltf(mesh, &mut json, &mut bin, &bin_uri) {
        // Name the file whose writer failed; a non-I/O error concerns neither.
        let failed = if bin.failed { &bin_path } else { path };
        return Err(e.at(failed));
    }
    json.finish()?;
    bin.finish()?;
    commit_pair(bin_tmp, json_tmp).map_err(|(path, error)| ExportError::Io { path, error })
}

/// A buffered temporary file that remembers whether a write to it failed, so an error from a writer that
/// feeds two files can name the right one.
struct TrackedFile {
    /// The buffered temporary file.
    inner: BufWriter<File>,
    /// The final name, for error messages.
    target: PathBuf,
    /// Set when a write or flush failed.
    failed: bool,
}

impl TrackedFile {
    /// A writer into the temporary file `tmp` that will become `target`.
    fn create(tmp: &TempFile, target: &Path) -> Result<TrackedFile, ExportError> {
        let file = File::options()
            .write(true)
            .open(tmp.path())
            .map_err(|error| ExportError::Io {
                path: target.to_path_buf(),
                error,
            })?;
        Ok(TrackedFile {
            inner: BufWriter::with_capacity(1 << 20, file),
            target: target.to_path_buf(),
            failed: false,
        })
    }

    /// Flushes and syncs the file to disk, and closes it.
    fn finish(self) -> Result<(), ExportError> {
        let target = self.target;
        let io = |error| ExportError::Io {
            path: target.clone(),
            error,
        };
        let file = self.inner.into_inner().map_err(|e| io(e.into_error()))?;
        file.sync_all().map_err(io)
    }
}

impl Write for TrackedFile {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let r = self.inner.write(buf);
        self.failed |= r.is_err();
        r
    }

    fn write_all(&mut self, buf: &[u8]) -> io::Result<()> {
        let r = self.inner.write_all(buf);
        self.failed |= r.is_err();
        r
    }

    fn flush(&mut self) -> io::Result<()> {
        let r = self.inner.flush();
        self.failed |= r.is_err();
        r
    }
}

/// Percent-encodes a file name for use as a relative URI (RFC 3986): unreserved characters stay, every
/// other byte becomes `%XX`.
fn percent_encode(bytes: &[u8]) -> String {
    let mut out = String::with_capacity(bytes.len());
    for &b in bytes {
        if b.is_ascii_alphanumeric() || matches!(b, b'-' | b'.' | b'_' | b'~') {
            out.push(char::from(b));
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
}

/// What [`check_exportable`] learnt about a mesh it accepted, for the writers that need it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Exportable {
    /// The largest index (less than the vertex count).
    pub max_index: u32,
    /// Axis-aligned bounds of the positions, bit for bit those of [`Mesh::bounds`].
    pub bounds: ([f32; 3], [f32; 3]),
}

/// Vertices per job of [`check_exportable`]'s parallel scan (and indices per job, times three).
const CHECK_CHUNK: usize = 1 << 15;

/// Checks that `mesh` can be written: at least one triangle, consistent buffer lengths, indices in range,
/// finite values, and (when `unit_normals`) normals of length 1 within [`GLTF_NORMAL_TOLERANCE`].
///
/// The buffers are scanned once, in parallel chunks (each chunk notes the first failure of each kind and its
/// bounds); a failure is reported as the sequential checks would: the first failing vertex of the first
/// failing kind, in the order position, normal, uv, unit length.
pub(crate) fn check_exportable(mesh: &Mesh, unit_normals: bool) -> Result<Exportable, ExportError> {
    let n = mesh.positions.len();
    let bad = |msg: String| Err(ExportError::InvalidMesh(msg));
    if !mesh.indices.len().is_multiple_of(3) {
        return bad(format!(
            "index count {} is not a multiple of 3",
            mesh.indices.len()
        ));
    }
    if mesh.indices.is_empty() {
        return Err(ExportError::EmptyMesh);
    }
    if mesh.normals.len() != n {
        return bad(format!("{} normals for {n} positions", mesh.normals.len()));
    }
    if !mesh.uvs.is_empty() && mesh.uvs.len() != n {
        return bad(format!("{} uvs for {n} positions", mesh.uvs.len()));
    }
    let max = mesh
        .indices
        .par_chunks(3 * CHECK_CHUNK)
        .map(|c| c.iter().copied().fold(0, u32::max))
        .reduce(|| 0, u32::max);
    if max as usize >= n {
        return bad(format!("index {max} out of range (vertex count {n})"));
    }
    let scan = (0..n.div_ceil(CHECK_CHUNK))
        .into_par_iter()
        .map(|c| {
            VertexScan::of(
                mesh,
                c * CHECK_CHUNK..n.min((c + 1) * CHECK_CHUNK),
                unit_normals,
            )
        })
        .reduce_with(VertexScan::then)
        .expect("a mesh with triangles has vertices");
    if let Some(i) = scan.position {
        return bad(format!(
            "vertex {i}: position {:?} is not finite",
            mesh.positions[i]
        ));
    }
    if let Some(i) = scan.normal {
        return bad(format!(
            "vertex {i}: normal {:?} is not finite",
            mesh.normals[i]
        ));
    }
    if let Some(i) = scan.uv {
        return bad(format!("vertex {i}: uv {:?} is not finite", mesh.uvs[i]));
    }
    if let Some(i) = scan.off_unit {
        return bad(format!(
            "vertex {i}: normal {:?} is not unit length (glTF requires unit normals)",
            mesh.normals[i]
        ));
    }
    Ok(Exportable {
        max_index: max,
        bounds: (scan.lo, scan.hi),
    })
}

/// One chunk's part of [`check_exportable`]: the first vertex failing each test, and the positions' bounds.
struct VertexScan {
    position: Option<usize>,
    normal: Option<usize>,
    uv: Option<usize>,
    off_unit: Option<usize>,
    lo: [f32; 3],
    hi: [f32; 3],
}

impl VertexScan {
    /// Scans the vertices `range` (not empty) of `mesh`.
    fn of(mesh: &Mesh, range: std::ops::Range<usize>, unit_normals: bool) -> VertexScan {
        let first = |v: &[[f32; 3]], test: &dyn Fn(&[f32; 3]) -> bool| {
            v.iter().position(test).map(|i| range.start + i)
        };
        let finite3 = |v: &[f32; 3]| v.iter().any(|c| !c.is_finite());
        let positions = &mesh.positions[range.clone()];
        let normals = &mesh.normals[range.clone()];
        let uvs = if mesh.uvs.is_empty() {
            &[][..]
        } else {
            &mesh.uvs[range.clone()]
        };
        let off = |m: &[f32; 3]| {
            let len = m.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>().sqrt();
            (len - 1.0).abs() > GLTF_NORMAL_TOLERANCE
        };
        // The same fold as `Mesh::bounds`; chunks are then combined in order with the same `min` and `max`, so
        // the result is bit for bit the sequential one (signed zeros included).
        let (mut lo, mut hi) = (positions[0], positions[0]);
        for p in positions {
            for k in 0..3 {
                lo[k] = lo[k].min(p[k]);
                hi[k] = hi[k].max(p[k]);
            }
        }
        VertexScan {
            position: first(positions, &finite3),
            normal: first(normals, &finite3),
            uv: uvs
                .iter()
                .position(|t| t.iter().any(|c| !c.is_finite()))
                .map(|i| range.start + i),
            off_unit: if unit_normals {
                first(normals, &off)
            } else {
                None
            },
            lo,
            hi,
        }
    }

    /// This chunk's scan followed by the next chunk's.
    fn then(self, next: VertexScan) -> VertexScan {
        let mut lo = self.lo;
        let mut hi = self.hi;
        for k in 0..3 {
            lo[k] = lo[k].min(next.lo[k]);
            hi[k] = hi[k].max(next.hi[k]);
        }
        VertexScan {
            position: self.position.or(next.position),
            normal: self.normal.or(next.normal),
            uv: self.uv.or(next.uv),
            off_unit: self.off_unit.or(next.off_unit),
            lo,
            hi,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_from_extension_ignores_case() {
        assert_eq!(
            Format::from_path(Path::new("a/b.GLB")).unwrap(),
            Format::Glb
        );
        assert_eq!(
            Format::from_path(Path::new("x.gltf")).unwrap(),
            Format::Gltf
        );
        assert_eq!(Format::from_path(Path::new("x.Obj")).unwrap(), Format::Obj);
        assert!(Format::from_path(Path::new("x")).is_err());
        assert!(Format::from_path(Path::new("x.stl")).is_err());
        assert!(
            Format::from_path(Path::new(".glb")).is_err(),
            "a hidden file named .glb has no extension"
        );
    }

    #[test]
    fn percent_encoding_keeps_unreserved_only() {
        assert_eq!(percent_encode(b"model-1_a.b~.bin"), "model-1_a.b~.bin");
        assert_eq!(
            percent_encode("my model#1%.bin".as_bytes()),
            "my%20model%231%25.bin"
        );
        assert_eq!(percent_encode("é.bin".as_bytes()), "%C3%A9.bin");
    }
}
