//! Vertex stage: positions to homogeneous pixel coordinates, plus each vertex's outcode and snapped position.
//!
//! One matrix takes a world position to `(X·w, Y·w, z, w)`, where `(X, Y)` is the pixel-space position
//! (x right, y down, pixel centres at `+0.5`), `z` is glam's directx clip depth (`0 <= z <= w` inside) and `w`
//! the clip `w`. Working in pixel units from here on means the clipper's guard band and the snap to fixed point
//! need no further scaling.

use glam::{Mat4, Vec4};
use rayon::prelude::*;

use super::clip::{self, CLIP_MASK};
use super::coverage::snap;
#[cfg(target_arch = "x86_64")]
use super::vertex8;
use super::width::Lanes;
use crate::camera::Camera;
use crate::mesh::Mesh;

/// What setup reads of every vertex first: its snapped position, `1 / w` and outcode, in 16 bytes.
///
/// `repr(C)` and apart from the rest of the vertex: binning reads only this (1 MB for the vase's 65 k vertices,
/// not the 3 MB of whole vertices), and the batched setup (`setup8.rs`) loads it as one vector per vertex and
/// transposes eight of them into lanes.
#[derive(Debug, Clone, Copy, Default)]
#[repr(C)]
pub(crate) struct Head {
    /// Pixel position snapped to fixed point when the vertex is inside every clip plane (else 0). Below 2²⁸
    /// in magnitude, so `i32` holds it.
    pub fixed: [i32; 2],
    /// `1 / w` when the vertex is inside every clip plane (else 0): what perspective-correct interpolation
    /// divides the screen-space barycentrics by.
    pub inv_w: f32,
    /// Clip-plane outcode; [`clip::INVALID`] marks a non-finite vertex.
    pub code: u16,
    /// Zero: completes the 16 bytes, which are read as one vector.
    pub pad: u16,
}

/// One vertex after the vertex stage, as the scalar setup reads it (assembled from [`Vertices`]' arrays).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Projected {
    /// Snapped position, `1 / w` and outcode.
    pub head: Head,
    /// Depth `z / w` (in `[0, 1]`) when the vertex is inside every clip plane (else 0), divided in f64 so the
    /// depth planes of the triangles around it are as exact as the f32 inputs allow.
    pub depth: f64,
    /// `(X·w, Y·w, z, w)`.
    pub pos: Vec4,
}

impl Projected {
    /// Outcode and snap of homogeneous pixel-space vertex `pos` for a `width`×`height` image.
    #[inline]
    pub(crate) fn new(pos: Vec4, width: f32, height: f32) -> Projected {
        let code = clip::outcode(pos, width, height);
        let (depth, fixed, inv_w) = if code & CLIP_MASK == 0 && code & clip::INVALID == 0 {
            (
                f64::from(pos.z) / f64::from(pos.w),
                [snap(pos.x / pos.w) as i32, snap(pos.y / pos.w) as i32],
                1.0 / pos.w,
            )
        } else {
            (0.0, [0, 0], 0.0)
        };
        Projected {
            head: Head {
                fixed,
                inv_w,
                code,
                pad: 0,
            },
            depth,
            pos,
        }
    }

    /// The vertex as three parts, one per array of [`Vertices`].
    #[inline(always)]
    fn parts(self) -> (Head, (f64, Vec4)) {
        (self.head, (self.depth, self.pos))
    }
}

/// Vertices after the vertex stage, one entry per input vertex in each array (structure of arrays: setup
/// reads the heads of every triangle, the depths of most, the homogeneous positions only of clipped ones).
pub(crate) struct Vertices {
    /// Snapped positions, `1 / w` and outcodes.
    pub head: Vec<Head>,
    /// Depths `z / w`.
    pub depth: Vec<f64>,
    /// Homogeneous pixel-space positions.
    pub pos: Vec<Vec4>,
}

impl Vertices {
    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.head.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.head.is_empty()
    }

    /// Vertex `i` (below [`Vertices::len`]).
    #[inline(always)]
    pub fn get(&self, i: usize) -> Projected {
        Projected {
            head: self.head[i],
            depth: self.depth[i],
            pos: self.pos[i],
        }
    }
}

/// Vertices below this count are transformed on the calling thread (rayon's overhead is not worth it).
const PARALLEL_MIN: usize = 4096;

/// Clip space (x, y, z, w) to homogeneous pixel space: `X·w = (x + w)·W/2`, `Y·w = (w − y)·H/2`.
pub(crate) fn viewport(width: u32, height: u32) -> Mat4 {
    let (hw, hh) = (0.5 * width as f32, 0.5 * height as f32);
    Mat4::from_cols(
        Vec4::new(hw, 0.0, 0.0, 0.0),
        Vec4::new(0.0, -hh, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0, 0.0),
        Vec4::new(hw, hh, 0.0, 1.0),
    )
}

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
