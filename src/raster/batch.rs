//! A batch: eight small triangles set up at once in SIMD lanes ([`Batch`], a structure of arrays), as the lane
//! setup (`lanes/setup8.rs`) writes it and the band's setup, its piece sink and the depth stamp read it, lane
//! by lane.
#![cfg_attr(not(target_arch = "x86_64"), allow(dead_code))]

#[cfg(test)]
use glam::Vec4;

use super::coverage::{DepthPlane, Piece, PixelBox, SmallPiece, StampEdge, StampSource};
#[cfg(test)]
use super::interp::AttrPlanes;

/// Lanes of one batch.
pub(crate) const LANES: usize = 8;

/// What the lanes computed for eight triangles, one array entry per lane (structure of arrays). Entries of a
/// lane that is not small are unspecified.
#[derive(Clone, Copy)]
#[repr(C, align(32))]
pub(crate) struct Batch {
    /// Snapped vertex coordinates (fixed point): `x` then `y` per vertex.
    pub s: [[[i32; LANES]; 2]; 3],
    /// Signed doubled area of the snapped triangle.
    pub area: [i32; LANES],
    /// Pixel box: first column, last column + 1, first row, last row + 1.
    pub bx: [[i32; LANES]; 4],
    /// The box's rows inside the band (first, last + 1; never empty for a small lane): the rows the hidden
    /// test reads and the stamp draws, clipped once per batch here rather than once per piece.
    pub rows: [[i32; LANES]; 2],
    /// The edge opposite each vertex (in the mesh's order), positive inside, bias included: value at the centre
    /// of pixel `(x0, y0)`, change per pixel in x, change per row.
    pub edge: [[[i32; LANES]; 3]; 3],
    /// Each edge's value at the box's first column on row `rows[0]` (the stamp's first row), exact in `i32`
    /// as every value over the box is.
    pub edge_start: [[i32; LANES]; 3],
    /// Depth plane relative to `(x0, y0)`: value, change in x, change in y.
    pub depth: [[f32; LANES]; 3],
    /// The depth floor of the hidden test.
    pub floor: [f32; LANES],
    /// The union of the pixel boxes of the lanes small after [`setup8_head`](super::lanes::setup8::setup8_head) (as `bx`), and the least of their
    /// floors: when that box is hidden under that floor, so is every one of them.
    pub union: [i32; 4],
    /// See [`Batch::union`].
    pub union_floor: f32,
    /// Perspective planes `e_i = E_i / w_i` per vertex: value at `(x0, y0)`, change in x, change in y.
    pub planes: [[[f32; LANES]; 3]; 3],
    /// Blended attributes per component (a normal and a zero, or a colour and a one): value at `(x0, y0)`,
    /// change in x, change in y.
    pub normal: [[[f32; LANES]; 4]; 3],
    /// Bit `l`: lane `l` faces away from the viewer.
    pub back: u32,
}

impl Batch {
    /// A batch with every entry zero.
    pub(crate) fn zeroed() -> Batch {
        Batch {
            s: [[[0; LANES]; 2]; 3],
            area: [0; LANES],
            bx: [[0; LANES]; 4],
            rows: [[0; LANES]; 2],
            edge: [[[0; LANES]; 3]; 3],
            edge_start: [[0; LANES]; 3],
            depth: [[0.0; LANES]; 3],
            floor: [0.0; LANES],
            union: [0; 4],
            union_floor: 0.0,
            planes: [[[0.0; LANES]; 3]; 3],
            normal: [[[0.0; LANES]; 4]; 3],
            back: 0,
        }
    }

    /// The pixel box of lane `l`: `[x0, x1, y0, y1]`. (Element by element: `self.bx.map(|v| v[l])` copies
    /// every lane of each array to the stack first.)
    #[inline(always)]
    pub(crate) fn pixel_box(&self, l: usize) -> [i32; 4] {
        [self.bx[0][l], self.bx[1][l], self.bx[2][l], self.bx[3][l]]
    }

    /// Plane `k` (value, change in x, change in y) of lane `l`'s blended attributes, four components.
    #[cfg(test)]
    #[inline(always)]
    pub(crate) fn normal_plane(&self, k: usize, l: usize) -> Vec4 {
        let n = &self.normal[k];
        Vec4::new(n[0][l], n[1][l], n[2][l], n[3][l])
    }

    /// Lane `l`'s blended attribute planes, with its box's corner as their origin (for the tests' records).
    #[cfg(test)]
    #[inline(always)]
    pub(crate) fn attr_planes(&self, l: usize) -> AttrPlanes {
        AttrPlanes {
            n: self.normal_plane(0, l),
            dx: self.normal_plane(1, l),
            dy: self.normal_plane(2, l),
            ox: self.bx[0][l],
            oy: self.bx[2][l],
        }
    }

    /// Lane `l`'s perspective planes, per vertex `[value, change in x, change in y]` (for the tests' records).
    #[cfg(test)]
    #[inline(always)]
    pub(crate) fn perspective(&self, l: usize) -> [[f32; 3]; 3] {
        let p = &self.planes;
        [
            [p[0][0][l], p[0][1][l], p[0][2][l]],
            [p[1][0][l], p[1][1][l], p[1][2][l]],
            [p[2][0][l], p[2][1][l], p[2][2][l]],
        ]
    }

    /// The depth plane of lane `l`.
    #[inline(always)]
    pub(crate) fn depth_plane(&self, l: usize) -> DepthPlane {
        DepthPlane {
            z0: self.depth[0][l],
            dzdx: self.depth[1][l],
            dzdy: self.depth[2][l],
        }
    }
}

/// Lane `l` of a batch of small triangles, drawn from its first row in the band ([`Batch::rows`]); its
/// attribute planes' origin is its box's corner.
pub(crate) struct BatchLane<'a> {
    pub(crate) batch: &'a Batch,
    pub(crate) l: usize,
    pub(crate) record: u32,
}

impl StampSource for BatchLane<'_> {
    #[inline(always)]
    fn columns_row(&self) -> (i32, i32, i32) {
        let b = &self.batch.bx;
        (b[0][self.l], b[1][self.l], b[2][self.l])
    }
    #[inline(always)]
    fn depth(&self) -> DepthPlane {
        self.batch.depth_plane(self.l)
    }
    #[inline(always)]
    fn record(&self) -> u32 {
        self.record
    }
    #[inline(always)]
    fn edge(&self, i: usize) -> StampEdge {
        let [_, a, b] = &self.batch.edge[i];
        let l = self.l;
        StampEdge {
            v: self.batch.edge_start[i][l],
            a: a[l],
            b: b[l],
        }
    }
    #[inline(always)]
    fn attr(&self, c: usize) -> (f32, f32, f32) {
        let n = &self.batch.normal;
        (n[0][c][self.l], n[1][c][self.l], n[2][c][self.l])
    }
    #[inline(always)]
    fn attr_origin(&self) -> (i32, i32) {
        let b = &self.batch.bx;
        (b[0][self.l], b[2][self.l])
    }
}

impl SmallPiece for BatchLane<'_> {
    #[inline(always)]
    fn piece(&self) -> Piece {
        let (b, l) = (self.batch, self.l);
        let s = [0, 1, 2].map(|k| [i64::from(b.s[k][0][l]), i64::from(b.s[k][1][l])]);
        let [x0, x1, y0, y1] = b.pixel_box(l);
        let mut piece = Piece::in_box(
            s,
            i64::from(b.area[l]),
            PixelBox { x0, x1, y0, y1 },
            self.record,
        );
        piece.depth = b.depth_plane(l);
        piece
    }
    #[inline(always)]
    fn rows(&self) -> (i32, i32) {
        (self.batch.rows[0][self.l], self.batch.rows[1][self.l])
    }
}
