//! Wavefront OBJ writer.
//!
//! Output: a header comment, one object `o revolve`, then `v x y z` for every position, `vt u v'` for every
//! texture coordinate (only when the mesh has uvs), `vn x y z` for every normal, and one `f` line per
//! triangle, 1-based: `f a/a/a b/b/b c/c/c`, or `f a//a b//b c//c` without uvs (position, uv and normal share
//! one index because the mesh is single-indexed).
//!
//! OBJ's texture origin is bottom-left and glTF's (the mesh's) top-left, so `v' = 1 − v` (computed in f32;
//! [`crate::import::read_obj`] undoes it). Numbers use Rust's `Display` for f32: the shortest decimal that
//! parses back to the same f32, never an exponent, never NaN (the mesh is checked first).

use std::io::{BufWriter, Write};

use super::{ExportError, check_exportable};
use crate::Mesh;

/// Writes `mesh` as OBJ text to `w`.
///
/// Fails with [`ExportError::EmptyMesh`] or [`ExportError::InvalidMesh`] before writing anything, or with
/// the writer's I/O error. Normals are written as given (OBJ does not require unit length).
pub fn write_obj(mesh: &Mesh, w: &mut dyn Write) -> Result<(), ExportError> {
    check_exportable(mesh, false)?;
    let mut w = BufWriter::with_capacity(1 << 20, w);
    writeln!(w, "# revolve {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(
        w,
        "# {} vertices, {} triangles, normals{}",
        mesh.vertex_count(),
        mesh.triangle_count(),
        if mesh.has_uvs() {
            ", texture coordinates (v flipped: OBJ's origin is bottom-left)"
        } else {
            ""
        }
    )?;
    writeln!(w, "o revolve")?;
    for [x, y, z] in &mesh.positions {
        writeln!(w, "v {x} {y} {z}")?;
    }
    for [u, v] in &mesh.uvs {
        writeln!(w, "vt {u} {}", 1.0 - v)?;
    }
    for [x, y, z] in &mesh.normals {
        writeln!(w, "vn {x} {y} {z}")?;
    }
    // Face lines are most of the file: format the integers by hand (about 10× faster than `write!`).
    let uvs = mesh.has_uvs();
    let mut line = Vec::with_capacity(96);
    for tri in mesh.indices.chunks_exact(3) {
        line.clear();
        line.push(b'f');
        for &i in tri {
            let mut digits = [0u8; 20];
            let text = decimal(u64::from(i) + 1, &mut digits);
            line.push(b' ');
            line.extend_from_slice(text);
            line.extend_from_slice(if uvs { b"/" } else { b"//" });
            if uvs {
                line.extend_from_slice(text);
                line.push(b'/');
            }
            line.extend_from_slice(text);
        }
        line.push(b'\n');
        w.write_all(&line)?;
    }
    w.flush()?;
    Ok(())
}

/// Writes `v` in decimal into the end of `buf` and returns the digits.
fn decimal(mut v: u64, buf: &mut [u8; 20]) -> &[u8] {
    let mut at = buf.len();
    loop {
        at -= 1;
        buf[at] = b'0' + (v % 10) as u8;
        v /= 10;
        if v == 0 {
            return &buf[at..];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::decimal;

    #[test]
    fn decimal_matches_display() {
        for v in [
            0,
            1,
            9,
            10,
            99,
            100,
            65535,
            65536,
            u64::from(u32::MAX) + 1,
            u64::MAX,
        ] {
            assert_eq!(decimal(v, &mut [0; 20]), v.to_string().as_bytes());
        }
    }
}
