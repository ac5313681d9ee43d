//! Vertex stage: positions to homogeneous pixel coordinates, plus each vertex's outcode and snapped position.
//!
//! One matrix takes a world position to `(X·w, Y·w, z, w)`, where `(X, Y)` is the pixel-space position
//! (x right, y down, pixel centres at `+0.5`), `z` is glam's directx clip depth (`0 <= z <= w` inside) and `w`
//! the clip `w`. Working in pixel units from here on means the clipper's guard band and the snap to fixed point
//! need no further scaling.
//!
//! The stage's output types and the viewport are `projected.rs`'s; with AVX2 (the plan's width) the vertices go
//! eight at a time through `lanes/vertex8.rs`, bit for bit the scalar stage.

use glam::{Mat4, Vec4};
use rayon::prelude::*;

#[cfg(target_arch = "x86_64")]
use super::lanes::vertex8;
#[cfg(target_arch = "x86_64")]
use super::projected::Head;
use super::projected::{Projected, Vertices, viewport};
use super::width::Lanes;
use crate::camera::Camera;
use crate::mesh::Mesh;

/// Vertices below this count are transformed on the calling thread (rayon's overhead is not worth it).
const PARALLEL_MIN: usize = 4096;

/// Transforms every mesh position by the camera for a `width`×`height` image.
pub(crate) fn project_mesh(
    mesh: &Mesh,
    camera: &Camera,
    width: u32,
    height: u32,
    lanes: Lanes,
) -> Vertices {
    let aspect = width as f32 / height as f32;
    let m = viewport(width, height) * camera.view_projection(aspect);
    let (w, h) = (width as f32, height as f32);
    let one = |p: &[f32; 3]| Projected::new(m * Vec4::new(p[0], p[1], p[2], 1.0), w, h);
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2() {
        return project_batched(&mesh.positions, &m, (w, h));
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = lanes;
    let (head, (depth, pos)) = if mesh.positions.len() < PARALLEL_MIN {
        mesh.positions.iter().map(|p| one(p).parts()).unzip()
    } else {
        mesh.positions
            .par_iter()
            .with_min_len(1024)
            .map(|p| one(p).parts())
            .unzip()
    };
    Vertices { head, depth, pos }
}

/// [`project_mesh`] eight vertices at a time in AVX2 lanes ([`vertex8::project8`], bit for bit the scalar
/// stage), in parallel chunks, written straight into the three arrays.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
fn project_batched(positions: &[[f32; 3]], m: &Mat4, size: (f32, f32)) -> Vertices {
    use std::mem::MaybeUninit;
    /// Vertices per parallel job (a multiple of eight).
    const JOB: usize = 2048;
    let n = positions.len();
    let (mut head, mut depth, mut pos) = (
        Vec::<Head>::with_capacity(n),
        Vec::<f64>::with_capacity(n),
        Vec::<Vec4>::with_capacity(n),
    );
    /// One job's output chunks and input positions, as the zipped parallel iterators hand them over.
    type Job<'a> = (
        (
            (&'a mut [MaybeUninit<Head>], &'a mut [MaybeUninit<f64>]),
            &'a mut [MaybeUninit<Vec4>],
        ),
        &'a [[f32; 3]],
    );
    let job = |(((h, d), p), src): Job<'_>| {
        let (src8, rest) = src.as_chunks::<8>();
        let ((h8, h1), (d8, d1), (p8, p1)) = (
            h.as_chunks_mut::<8>(),
            d.as_chunks_mut::<8>(),
            p.as_chunks_mut::<8>(),
        );
        for ((s, h), (d, p)) in src8.iter().zip(h8).zip(d8.iter_mut().zip(p8)) {
            // SAFETY: `project_mesh` runs this only when `Lanes::avx2` (true only on a CPU with AVX2).
            unsafe { vertex8::project8(m, s, size, h, d, p) };
        }
        for (((s, h), d), p) in rest.iter().zip(h1).zip(d1).zip(p1) {
            let v = Projected::new(*m * Vec4::new(s[0], s[1], s[2], 1.0), size.0, size.1);
            h.write(v.head);
            d.write(v.depth);
            p.write(v.pos);
        }
    };
    {
        let (h, d, p) = (
            &mut head.spare_capacity_mut()[..n],
            &mut depth.spare_capacity_mut()[..n],
            &mut pos.spare_capacity_mut()[..n],
        );
        if n < PARALLEL_MIN {
            job((((h, d), p), positions));
        } else {
            h.par_chunks_mut(JOB)
                .zip(d.par_chunks_mut(JOB))
                .zip(p.par_chunks_mut(JOB))
                .zip(positions.par_chunks(JOB))
                .with_max_len(1)
                .for_each(job);
        }
    }
    // SAFETY: every job wrote every element of its chunk (eight at a time, then one at a time), and the
    // chunks cover `0..n` of each array.
    unsafe {
        head.set_len(n);
        depth.set_len(n);
        pos.set_len(n);
    }
    Vertices { head, depth, pos }
}

/// Screen-space triangles (pixel units) as vertices `(X, Y, 0.5, 1)`, three per triangle.
pub(crate) fn from_screen(triangles: &[[[f32; 2]; 3]], width: u32, height: u32) -> Vertices {
    let (w, h) = (width as f32, height as f32);
    let (head, (depth, pos)) = triangles
        .iter()
        .flatten()
        .map(|&[x, y]| Projected::new(Vec4::new(x, y, 0.5, 1.0), w, h).parts())
        .unzip();
    Vertices { head, depth, pos }
}
