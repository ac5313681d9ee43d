//! Homogeneous pixel space and a vertex in it: the viewport matrix into it ([`viewport`]), and what the vertex
//! stage makes of every vertex ([`Projected`], its outcode and snapped position; [`Vertices`], all of them
//! as a structure of arrays). The types the vertex stage, binning, setup and their lane kernels share.

use glam::{Mat4, Vec4};

use super::clip::{self, CLIP_MASK};
use super::coverage::snap;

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

/// What setup reads of every vertex first: its snapped position, `1 / w` and outcode, in 16 bytes.
///
/// `repr(C)` and apart from the rest of the vertex: binning reads only this, not whole vertices, and the
/// batched setup (`lanes/setup8.rs`) loads it as one vector per vertex and transposes eight of them into lanes.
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
    pub(crate) fn parts(self) -> (Head, (f64, Vec4)) {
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
