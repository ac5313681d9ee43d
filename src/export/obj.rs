//! Wavefront OBJ writer.
//!
//! Output: a header comment, one object `o revolve`, then `v x y z` for every position, `vt u v'` for every
//! texture coordinate (only when the mesh has uvs), `vn x y z` for every normal, and one `f` line per
//! triangle, 1-based: `f a/a/a b/b/b c/c/c`, or `f a//a b//b c//c` without uvs (position, uv and normal share
//! one index because the mesh is single-indexed).
//!
//! OBJ's texture origin is bottom-left and glTF's (the mesh's) top-left, so `v' = 1 − v` (computed in f32;
//! [`crate::import::read_obj`] undoes it). Numbers are the shortest decimal that parses back to the same f32
//! (`zmij`, a Schubfach/yy formatter, the digits `ryu` prints), never NaN (the mesh is checked first): in fixed
//! notation from 10⁻⁵ up to 10¹³ (`0.25`, `-1.5`, `1` and `0` without a fraction, as Rust's `Display` writes
//! them), outside that range with an exponent (`6.123234e-17`, `1.5e+20`), which `Display` would spell out in
//! full (`0.00000000000000006123234`).
//!
//! The text is formatted in chunks of lines on rayon's threads while the calling thread writes the chunks
//! before them, in order, so the file is the same whatever the thread count.

use std::io::{self, Write};
use std::ops::Range;

use rayon::prelude::*;

use super::{ExportError, check_exportable};
use crate::Mesh;

/// Lines per formatting job: about 1 MB of text for vertex lines, 2 MB for face lines.
const CHUNK_LINES: usize = 1 << 15;

/// Writes `mesh` as OBJ text to `w`.
///
/// Fails with [`ExportError::EmptyMesh`] or [`ExportError::InvalidMesh`] before writing anything, or with
/// the writer's I/O error. Normals are written as given (OBJ does not require unit length).
pub fn write_obj(mesh: &Mesh, w: &mut dyn Write) -> Result<(), ExportError> {
    check_exportable(mesh, false)?;
    let mut head = Vec::new();
    writeln!(head, "# revolve {}", env!("CARGO_PKG_VERSION"))?;
    writeln!(
        head,
        "# {} vertices, {} triangles, normals{}",
        mesh.vertex_count(),
        mesh.triangle_count(),
        if mesh.has_uvs() {
            ", texture coordinates (v flipped: OBJ's origin is bottom-left)"
        } else {
            ""
        }
    )?;
    writeln!(head, "o revolve")?;
    w.write_all(&head)?;
    let mut jobs = Vec::new();
    let mut section = |kind: Section, lines: usize| {
        for start in (0..lines).step_by(CHUNK_LINES) {
            jobs.push((kind, start..lines.min(start + CHUNK_LINES)));
        }
    };
    section(Section::Positions, mesh.positions.len());
    section(Section::Uvs, mesh.uvs.len());
    section(Section::Normals, mesh.normals.len());
    section(Section::Faces, mesh.triangle_count());
    write_in_order(w, &jobs, |(kind, lines), out| {
        format_lines(mesh, *kind, lines.clone(), out)
    })?;
    w.flush()?;
    Ok(())
}

/// The kinds of line, in file order.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Section {
    /// `v x y z`.
    Positions,
    /// `vt u v'`.
    Uvs,
    /// `vn x y z`.
    Normals,
    /// `f …`.
    Faces,
}

/// Appends the lines `lines` of section `kind` to `out`.
fn format_lines(mesh: &Mesh, kind: Section, lines: Range<usize>, out: &mut Vec<u8>) {
    let mut num = zmij::Buffer::new();
    let mut f = |out: &mut Vec<u8>, x: f32| {
        let s = num.format_finite(x).as_bytes();
        // zmij writes integral values as `1.0`; `Display` (and this writer before it) as `1`.
        out.extend_from_slice(s.strip_suffix(b".0").unwrap_or(s));
    };
    match kind {
        Section::Positions | Section::Normals => {
            let (tag, v) = if kind == Section::Positions {
                (&b"v "[..], &mesh.positions[lines])
            } else {
                (&b"vn "[..], &mesh.normals[lines])
            };
            out.reserve(v.len() * (tag.len() + 3 * 16));
            for &[x, y, z] in v {
                out.extend_from_slice(tag);
                f(out, x);
                out.push(b' ');
                f(out, y);
                out.push(b' ');
                f(out, z);
                out.push(b'\n');
            }
        }
        Section::Uvs => {
            let v = &mesh.uvs[lines];
            out.reserve(v.len() * (3 + 2 * 16));
            for &[u, v] in v {
                out.extend_from_slice(b"vt ");
                f(out, u);
                out.push(b' ');
                f(out, 1.0 - v);
                out.push(b'\n');
            }
        }
        Section::Faces => {
            let uvs = mesh.has_uvs();
            let tris = &mesh.indices[3 * lines.start..3 * lines.end];
            out.reserve(lines.len() * (2 + 3 * (3 * 10 + 3)));
            for tri in tris.chunks_exact(3) {
                out.push(b'f');
                for &i in tri {
                    let mut digits = [0u8; 20];
                    let text = decimal(u64::from(i) + 1, &mut digits);
                    out.push(b' ');
                    out.extend_from_slice(text);
                    out.extend_from_slice(if uvs { b"/" } else { b"//" });
                    if uvs {
                        out.extend_from_slice(text);
                        out.push(b'/');
                    }
                    out.extend_from_slice(text);
                }
                out.push(b'\n');
            }
        }
    }
}

/// Jobs formatted per window: enough to keep every thread busy while the window before is written.
fn window_len() -> usize {
    4 * rayon::current_num_threads().max(1)
}

/// Writes the text of every job to `w`, in order: `format` appends a job's text to an empty buffer.
///
/// The jobs go in windows of [`window_len`]: a window is formatted in parallel on rayon's threads while the
/// calling thread writes the window before it, and its buffers are then reused two windows on. Called from
/// inside rayon's pool (where waiting for other jobs could hold up the only thread), each window is formatted
/// and then written in turn. A write error stops the run once the window being formatted is done.
fn write_in_order<J: Sync>(
    w: &mut dyn Write,
    jobs: &[J],
    format: impl Fn(&J, &mut Vec<u8>) + Sync,
) -> io::Result<()> {
    let window = window_len();
    let fill = |k: usize, mut bufs: Vec<Vec<u8>>| {
        let jobs = &jobs[(k * window).min(jobs.len())..((k + 1) * window).min(jobs.len())];
        bufs.resize_with(jobs.len().max(bufs.len()), Vec::new);
        bufs.truncate(jobs.len());
        bufs.par_iter_mut().zip(jobs).for_each(|(buf, job)| {
            buf.clear();
            format(job, buf);
        });
        bufs
    };
    let write_all =
        |w: &mut dyn Write, bufs: &[Vec<u8>]| bufs.iter().try_for_each(|b| w.write_all(b));
    let windows = jobs.len().div_ceil(window);
    if rayon::current_thread_index().is_some() {
        let mut bufs = Vec::new();
        for k in 0..windows {
            bufs = fill(k, bufs);
            write_all(w, &bufs)?;
        }
        return Ok(());
    }
    let fill = &fill;
    rayon::in_place_scope(|scope| {
        let mut current = fill(0, Vec::new());
        let mut spare = Vec::new();
        for k in 1..=windows {
            // The next window is formatted on the pool while this thread writes the current one.
            let (tx, rx) = std::sync::mpsc::sync_channel(1);
            if k < windows {
                let bufs = std::mem::take(&mut spare);
                scope.spawn(move |_| {
                    let _ = tx.send(fill(k, bufs));
                });
            }
            let written = write_all(w, &current);
            if k == windows {
                return written;
            }
            // A formatting job that panicked drops its sender: stop here, and the scope re-raises the panic.
            let Ok(next) = rx.recv() else {
                return written;
            };
            written?;
            spare = std::mem::replace(&mut current, next);
        }
        Ok(())
    })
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
    use super::*;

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
