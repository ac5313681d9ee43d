//! Coverage: fixed-point vertices, integer edge functions with the top-left rule, and per-row spans.
//!
//! Vertices are snapped to `1/2^SUBPIXEL_BITS` of a pixel. A piece (a triangle, or one fan triangle of a clipped
//! polygon) is stored with its vertices ordered so that its area is positive in y-down pixel coordinates; its
//! three edge functions `E(x, y) = a·x + b·y + c`, evaluated at the centre of pixel `(x, y)`, are then positive
//! inside. A centre exactly on an edge belongs to the triangle only if the edge is a *top* edge (horizontal,
//! interior below) or a *left* edge (interior to its right, i.e. the edge runs upward): the bias `−1` on the
//! other edges turns `E > 0 || (E == 0 && top_left)` into `E >= 0`. A shared edge is top-left for exactly one
//! of its two triangles, so every centre on it is covered exactly once.
//!
//! All arithmetic is exact in `i64`: coordinates are below 2²⁷ (see [`super::GUARD_BAND`]), so the products in
//! `c` are below 2⁵⁶ and `a·x`, `b·y` below 2⁵².

/// Fractional bits of the fixed-point sub-pixel grid vertices are snapped to (SPEC §7: 8 bits, 1/256 pixel).
pub const SUBPIXEL_BITS: u32 = 8;

/// One pixel in fixed point.
const ONE: i64 = 1 << SUBPIXEL_BITS;

/// Half a pixel in fixed point: the offset of a pixel centre.
const HALF: i64 = ONE / 2;

/// Largest pixel coordinate magnitude allowed into fixed point (the clipper keeps everything well inside it;
/// this clamp only stops rounding noise from ever reaching the `i64` limits).
const MAX_COORD: f32 = 1_048_576.0;

/// A pixel coordinate snapped to fixed point (round half away from zero; NaN becomes 0).
#[inline]
pub(crate) fn snap(v: f32) -> i64 {
    // Exact in f64 (a scaled f32 has 24 significant bits), and cheaper than `round`, which baseline x86-64
    // can only do with a libm call.
    let r = f64::from(v.clamp(-MAX_COORD, MAX_COORD)) * ONE as f64;
    (r + 0.5f64.copysign(r)) as i64
}

/// An edge function `E(x, y) = a·x + b·y + c` at the centre of pixel `(x, y)`, bias included.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Edge {
    /// x extent of the edge in fixed point (|dx| < 2²⁸, so `i32`).
    dx: i32,
    /// y extent of the edge in fixed point.
    dy: i32,
    /// Value at the centre of pixel (0, 0).
    c: i64,
}

impl Edge {
    /// The edge from `p` to `q` (fixed point) of a positively oriented triangle.
    #[inline]
    fn new(p: [i64; 2], q: [i64; 2]) -> Edge {
        let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
        let top_left = dy < 0 || (dy == 0 && dx > 0);
        // E(P) = dx·(Py − py) − dy·(Px − px) with P = (ONE·x + HALF, ONE·y + HALF).
        let c = dx * (HALF - p[1]) - dy * (HALF - p[0]) - i64::from(!top_left);
        Edge {
            dx: dx as i32,
            dy: dy as i32,
            c,
        }
    }

    /// Change per pixel step in x.
    #[inline(always)]
    fn a(&self) -> i64 {
        -i64::from(self.dy) * ONE
    }

    /// Change per pixel step in y.
    #[inline(always)]
    fn b(&self) -> i64 {
        i64::from(self.dx) * ONE
    }

    /// Value at pixel `(x, y)`.
    #[inline(always)]
    fn at(&self, x: i32, y: i32) -> i64 {
        self.a() * i64::from(x) + self.b() * i64::from(y) + self.c
    }
}

/// The depth plane `z(x, y) = z0 + dzdx·(x − x0) + dzdy·(y − y0)` of a piece, relative to its box's corner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct DepthPlane {
    /// Depth at the centre of pixel `(x0, y0)`.
    pub z0: f32,
    /// Change per pixel in x.
    pub dzdx: f32,
    /// Change per pixel in y.
    pub dzdy: f32,
}

/// One triangle ready for coverage: edge functions, pixel bounding box, depth plane and its shade record.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Piece {
    /// The three edge functions, positive inside.
    pub edges: [Edge; 3],
    /// First pixel column of the bounding box (inclusive), inside the image.
    pub x0: i32,
    /// Last pixel column + 1.
    pub x1: i32,
    /// First pixel row (inclusive).
    pub y0: i32,
    /// Last pixel row + 1.
    pub y1: i32,
    /// Depth plane relative to `(x0, y0)`.
    pub depth: DepthPlane,
    /// Index of the shade record of the triangle this piece belongs to.
    pub record: u32,
}

/// The signed doubled area of fixed-point triangle `p` (positive when y-down clockwise on screen).
#[inline]
pub(crate) fn area(p: &[[i64; 2]; 3]) -> i64 {
    (p[1][0] - p[0][0]) * (p[2][1] - p[0][1]) - (p[1][1] - p[0][1]) * (p[2][0] - p[0][0])
}

impl Piece {
    /// Sets up fixed-point triangle `p` for a `width`×`height` image, or `None` when its area is zero, its
    /// orientation is not the wanted one (`area > 0` for `positive`, `< 0` otherwise), or its bounding box holds no
    /// pixel centre of the image. The depth plane is left flat at 0 for the caller to fill.
    pub(crate) fn new(
        mut p: [[i64; 2]; 3],
        positive: bool,
        width: u32,
        height: u32,
        record: u32,
    ) -> Option<Piece> {
        let a = area(&p);
        if a == 0 || (a > 0) != positive {
            return None;
        }
        if a < 0 {
            p.swap(1, 2);
        }
        let (lo_x, hi_x) = min_max(p[0][0], p[1][0], p[2][0]);
        let (lo_y, hi_y) = min_max(p[0][1], p[1][1], p[2][1]);
        // Pixel x is inside the box when lo <= ONE·x + HALF <= hi.
        let first = |lo: i64| (lo - HALF + ONE - 1) >> SUBPIXEL_BITS;
        let last = |hi: i64| (hi - HALF) >> SUBPIXEL_BITS;
        let x0 = first(lo_x).max(0);
        let x1 = (last(hi_x) + 1).min(i64::from(width));
        let y0 = first(lo_y).max(0);
        let y1 = (last(hi_y) + 1).min(i64::from(height));
        if x0 >= x1 || y0 >= y1 {
            return None;
        }
        Some(Piece {
            edges: [
                Edge::new(p[0], p[1]),
                Edge::new(p[1], p[2]),
                Edge::new(p[2], p[0]),
            ],
            x0: x0 as i32,
            x1: x1 as i32,
            y0: y0 as i32,
            y1: y1 as i32,
            depth: DepthPlane {
                z0: 0.0,
                dzdx: 0.0,
                dzdy: 0.0,
            },
            record,
        })
    }

    /// Calls `f(y, x_begin, x_end)` for every row `y` in `rows ∩ box` with the half-open run of covered pixels.
    /// Rows without a covered pixel are skipped. A triangle's covered pixels in one row are contiguous.
    ///
    /// Each edge bounds the run on one side: an edge whose value grows with x (`a > 0`) gives the first covered
    /// column `−⌊v/a⌋`, one whose value falls (`a < 0`) the last, `⌊v/|a|⌋`, where `v` is the edge's value at
    /// the box's first column. Row to row `v` grows by `b`, so the quotient and remainder are stepped exactly
    /// (a DDA) instead of dividing per row; a horizontal edge (`a = 0`) just keeps or drops whole rows. There is
    /// no per-pixel test.
    #[inline(always)]
    pub(crate) fn for_each_span(
        &self,
        row_begin: i32,
        row_end: i32,
        mut f: impl FnMut(i32, i32, i32),
    ) {
        let (y_start, y_end) = (self.y0.max(row_begin), self.y1.min(row_end));
        if y_start >= y_end {
            return;
        }
        let width = i64::from(self.x1 - self.x0);
        let mut walks = self.edges.map(|e| Walk::new(e, e.at(self.x0, y_start)));
        for y in y_start..y_end {
            let (mut lo, mut hi) = (0i64, width);
            for w in &walks {
                match w.side {
                    Side::Left => lo = lo.max(-w.q),
                    Side::Right => hi = hi.min(w.q + 1),
                    Side::Flat => {
                        if w.q < 0 {
                            hi = 0;
                        }
                    }
                }
            }
            if hi > lo {
                f(y, self.x0 + lo as i32, self.x0 + hi as i32);
            }
            for w in &mut walks {
                w.step();
            }
        }
    }
}

/// Which side of a row's run an edge bounds.
#[derive(Clone, Copy)]
enum Side {
    /// `a > 0`: the run starts at `−q`.
    Left,
    /// `a < 0`: the run ends after `q`.
    Right,
    /// `a = 0`: the row is in (`q >= 0`) or out.
    Flat,
}

/// Exact stepping of `q = ⌊v/m⌋`, `r = v mod m` as `v` grows by `b` per row (`m = |a|`, or 1 when `a = 0`).
#[derive(Clone, Copy)]
struct Walk {
    q: i64,
    r: i64,
    m: i64,
    dq: i64,
    dr: i64,
    side: Side,
}

impl Walk {
    #[inline(always)]
    fn new(e: Edge, v: i64) -> Walk {
        let (a, b) = (e.a(), e.b());
        let m = a.abs().max(1);
        let side = match a.signum() {
            1 => Side::Left,
            -1 => Side::Right,
            _ => Side::Flat,
        };
        Walk {
            q: v.div_euclid(m),
            r: v.rem_euclid(m),
            m,
            dq: b.div_euclid(m),
            dr: b.rem_euclid(m),
            side,
        }
    }

    #[inline(always)]
    fn step(&mut self) {
        // Branch-free: the carry is data-dependent and would mispredict.
        let r = self.r + self.dr;
        let carry = i64::from(r >= self.m);
        self.r = r - carry * self.m;
        self.q += self.dq + carry;
    }
}

#[inline]
fn min_max(a: i64, b: i64, c: i64) -> (i64, i64) {
    (a.min(b).min(c), a.max(b).max(c))
}
