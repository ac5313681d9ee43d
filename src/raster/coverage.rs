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
//!
//! A piece also carries its depth plane ([`DepthPlane`]), with the floor the hidden test compares against
//! ([`depth_floor`]), and [`Piece::stamp_edges`] gives the exact `i32` edges of a piece narrow enough for the
//! depth stamp.

/// Fractional bits of the fixed-point sub-pixel grid vertices are snapped to (SPEC §7: 8 bits, 1/256 pixel).
pub const SUBPIXEL_BITS: u32 = 8;

/// One pixel in fixed point.
const ONE: i64 = 1 << SUBPIXEL_BITS;

/// Half a pixel in fixed point: the offset of a pixel centre.
const HALF: i64 = ONE / 2;

/// Largest pixel coordinate magnitude allowed into fixed point (the clipper keeps everything well inside it;
/// this clamp only stops rounding noise from ever reaching the `i64` limits).
pub(crate) const MAX_COORD: f32 = 1_048_576.0;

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
        // `|` and `&`, not `||` and `&&`: the short-circuit compiles to a branch on the edge's direction, which is
        // data and mispredicts.
        let top_left = (dy < 0) | ((dy == 0) & (dx > 0));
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

/// Relative margin of [`depth_floor`]: the depth pass evaluates `(z0 + dzdy·dy) + dzdx·dx` in `f32` from
/// coefficients rounded to `f32`, at most five roundings of relative size 2⁻²⁴ of values bounded by
/// `S = |z0| + |dzdx|·width + |dzdy|·height + 1` (the box's), so its error stays below `5·2⁻²⁴·S < 2⁻²¹·S`;
/// twice that also covers the floor's own rounding to `f32`.
pub(crate) const DEPTH_FLOOR_MARGIN: f64 = 1.0 / (1u64 << 20) as f64;

/// A lower bound of the depth the depth pass computes at any pixel a triangle with box `b` and depth plane `d`
/// (relative to the box's corner) covers: the exact depth plane through the snapped vertices is at least the
/// least vertex depth inside the triangle, less [`DEPTH_FLOOR_MARGIN`] for the `f32` evaluation of `d`.
#[inline(always)]
pub(crate) fn depth_floor(b: &PixelBox, d: &DepthPlane, depth: [f64; 3]) -> f32 {
    let (w, h) = (f64::from(b.x1 - b.x0), f64::from(b.y1 - b.y0));
    let size =
        f64::from(d.z0).abs() + f64::from(d.dzdx).abs() * w + f64::from(d.dzdy).abs() * h + 1.0;
    (depth[0].min(depth[1]).min(depth[2]) - size * DEPTH_FLOOR_MARGIN) as f32
}

/// What the stamp reads of a piece: its box, depth plane, record id, edges at its first column and row, and the
/// planes of its blended attributes. Two kinds: a piece set up by the scalar path (`stamp.rs`'s `PieceSource`)
/// and a lane of a batch ([`BatchLane`](super::batch::BatchLane)), each read where it lies.
pub(crate) trait StampSource {
    /// First column of the box, last column + 1 (at most [`STAMP`](super::coverage::STAMP) past it), and first
    /// row (the depth plane's origin row).
    fn columns_row(&self) -> (i32, i32, i32);
    /// Depth plane relative to `(x0, y0)`.
    fn depth(&self) -> DepthPlane;
    /// Record id written where the piece wins.
    fn record(&self) -> u32;
    /// Edge `i` at the first column of the stamp's first row, exact in `i32`.
    fn edge(&self, i: usize) -> StampEdge;
    /// Component `c` of the attribute planes: value at the origin pixel, change per pixel in x and in y.
    fn attr(&self, c: usize) -> (f32, f32, f32);
    /// The attribute planes' origin pixel.
    fn attr_origin(&self) -> (i32, i32);
}

/// A small triangle set up in a batch's lane, as setup hands it to a [`PieceSink`](super::setup::PieceSink):
/// what the stamp reads of it where it lies ([`StampSource`]), the rows of the band it is drawn over, and the
/// whole piece for a sink that draws it another way.
pub(crate) trait SmallPiece: StampSource {
    /// The piece, as the scalar setup would have made it.
    fn piece(&self) -> Piece;
    /// The rows of its box inside the band: first, last + 1 (never empty).
    fn rows(&self) -> (i32, i32);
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

/// A triangle's pixel bounding box inside the image: the columns `x0..x1` and rows `y0..y1` whose pixel
/// centres lie between its vertices' least and greatest coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct PixelBox {
    /// First column (inclusive).
    pub x0: i32,
    /// Last column + 1.
    pub x1: i32,
    /// First row (inclusive).
    pub y0: i32,
    /// Last row + 1.
    pub y1: i32,
}

impl PixelBox {
    /// The box of fixed-point triangle `p` in a `width`×`height` image, or `None` when it holds no pixel
    /// centre of the image.
    #[inline(always)]
    pub(crate) fn of(p: &[[i64; 2]; 3], width: u32, height: u32) -> Option<PixelBox> {
        let (x0, x1) = pixel_range(p.map(|v| v[0]), width);
        let (y0, y1) = pixel_range(p.map(|v| v[1]), height);
        (x0 < x1 && y0 < y1).then_some(PixelBox {
            x0: x0 as i32,
            x1: x1 as i32,
            y0: y0 as i32,
            y1: y1 as i32,
        })
    }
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
        p: [[i64; 2]; 3],
        positive: bool,
        width: u32,
        height: u32,
        record: u32,
    ) -> Option<Piece> {
        let a = area(&p);
        if a == 0 || (a > 0) != positive {
            return None;
        }
        Some(Piece::in_box(
            p,
            a,
            PixelBox::of(&p, width, height)?,
            record,
        ))
    }

    /// [`Piece::new`] for a triangle whose signed doubled area `a` (nonzero, of the wanted orientation) and
    /// box `b` are known.
    #[inline(always)]
    pub(crate) fn in_box(mut p: [[i64; 2]; 3], a: i64, b: PixelBox, record: u32) -> Piece {
        if a < 0 {
            p.swap(1, 2);
        }
        Piece {
            edges: [
                Edge::new(p[0], p[1]),
                Edge::new(p[1], p[2]),
                Edge::new(p[2], p[0]),
            ],
            x0: b.x0,
            x1: b.x1,
            y0: b.y0,
            y1: b.y1,
            depth: DepthPlane {
                z0: 0.0,
                dzdx: 0.0,
                dzdy: 0.0,
            },
            record,
        }
    }

    /// The edge function opposite each vertex of the triangle in the order it was given to [`Piece::new`]
    /// (`reordered`: its area was negative, so `new` swapped two vertices), as `[value at the centre of pixel
    /// (x0, y0), change per pixel in x, in y]`. Each is positive inside and, up to the top-left bias of one unit,
    /// the vertex's screen-space barycentric times the triangle's doubled fixed-point area.
    #[inline]
    pub(crate) fn opposite_edges(&self, reordered: bool) -> [[i64; 3]; 3] {
        // Edge k runs from vertex k to vertex k + 1 of the stored order, so it is opposite vertex k + 2.
        let order = if reordered { [1, 0, 2] } else { [1, 2, 0] };
        let edge = |k: usize| {
            let e = self.edges[k];
            [e.at(self.x0, self.y0), e.a(), e.b()]
        };
        [edge(order[0]), edge(order[1]), edge(order[2])]
    }

    /// Calls `f(y, x_begin, x_end)` for every row `y` in `rows ∩ box` with the half-open run of covered pixels.
    /// Rows without a covered pixel are skipped. A triangle's covered pixels in one row are contiguous.
    ///
    /// Each edge bounds the run on one side: an edge whose value grows with x (`a > 0`) gives the first covered
    /// column `−⌊v/a⌋`, one whose value falls (`a < 0`) the last, `⌊v/|a|⌋`, where `v` is the edge's value at
    /// the box's first column. Row to row `v` grows by `b`, so the quotient and remainder are stepped exactly
    /// (a DDA) instead of dividing per row; a horizontal edge (`a = 0`) just keeps or drops whole rows. Boxes at
    /// most [`NARROW`] pixels wide skip the walk and test their pixels directly ([`Piece::scan_narrow`]).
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
        if self.x1 - self.x0 <= NARROW {
            self.scan_narrow(y_start, y_end, f);
            return;
        }
        let width = i64::from(self.x1 - self.x0);
        // Written out rather than `self.edges.map(..)`, which the compiler leaves as a call.
        let walk = |e: Edge| Walk::new(e, e.at(self.x0, y_start));
        let mut walks = [
            walk(self.edges[0]),
            walk(self.edges[1]),
            walk(self.edges[2]),
        ];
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

/// Widest box (pixels) whose rows [`Piece::for_each_span`] tests pixel by pixel instead of walking the edges:
/// a row of a thin sliver (most pieces of a finely revolved mesh, a pixel or two per row) then costs a few
/// integer adds, with none of the edge walk's per-piece divisions.
const NARROW: i32 = 4;

impl Piece {
    /// [`Piece::for_each_span`] for a box at most [`NARROW`] pixels wide: every pixel of each row is tested
    /// with the exact edge functions (stepped by `a` along the row and `b` down the rows), and the row's run
    /// runs from its first to its last covered pixel (covered pixels of a row are contiguous).
    #[inline(always)]
    fn scan_narrow(&self, y_start: i32, y_end: i32, mut f: impl FnMut(i32, i32, i32)) {
        let w = self.x1 - self.x0;
        let a = self.edges.map(|e| e.a());
        let b = self.edges.map(|e| e.b());
        let mut row = self.edges.map(|e| e.at(self.x0, y_start));
        for y in y_start..y_end {
            let (mut lo, mut hi) = (w, 0);
            let mut v = row;
            for k in 0..w {
                if (v[0] | v[1] | v[2]) >= 0 {
                    lo = lo.min(k);
                    hi = k + 1;
                }
                for i in 0..3 {
                    v[i] += a[i];
                }
            }
            if hi > lo {
                f(y, self.x0 + lo, self.x0 + hi);
            }
            for i in 0..3 {
                row[i] += b[i];
            }
        }
    }
}

/// The widest box (pixels) the depth pass may test a whole row of at once with a stamp (two halves of eight
/// lanes).
pub(crate) const STAMP: i32 = 16;

/// One edge of a piece over a stamp, in exact `i32`: its value at the centre of the stamp's first pixel, and its
/// change per pixel in x (`a`) and per row (`b`).
#[derive(Debug, Clone, Copy)]
pub(crate) struct StampEdge {
    /// Value at the first lane of the first row.
    pub v: i32,
    /// Change per lane.
    pub a: i32,
    /// Change per row.
    pub b: i32,
}

impl Piece {
    /// The edges over the rectangle of [`STAMP`] pixels from the box's first column by rows `y_start..y_end`,
    /// or `None` when the box is wider than [`STAMP`] or an edge's value somewhere in that rectangle may not fit
    /// in `i32`. Edge functions are affine, so `|v| + (STAMP − 1)·|a| + (rows − 1)·|b|` bounds them over
    /// the whole rectangle; below `2³¹` every lane, every row and every step between them is exact in
    /// `i32`.
    #[inline(always)]
    pub(crate) fn stamp_edges(&self, y_start: i32, y_end: i32) -> Option<[StampEdge; 3]> {
        if self.x1 - self.x0 > STAMP {
            return None;
        }
        let rows = i64::from(y_end - y_start - 1);
        let mut out = [StampEdge { v: 0, a: 0, b: 0 }; 3];
        for (o, e) in out.iter_mut().zip(&self.edges) {
            let (v, a, b) = (e.at(self.x0, y_start), e.a(), e.b());
            let bound = v.abs() + i64::from(STAMP - 1) * a.abs() + rows * b.abs();
            if bound > i64::from(i32::MAX) {
                return None;
            }
            *o = StampEdge {
                v: v as i32,
                a: a as i32,
                b: b as i32,
            };
        }
        Some(out)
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
        // Floor division with one hardware divide each (`div_euclid` and `rem_euclid` would divide twice).
        let (q, r) = floor_div(v, m);
        // `b / m = dx / |dy|` (both carry the factor ONE), so the row step divides the small `i32` extents.
        let (dq, dr) = if e.dy == 0 {
            (b, 0)
        } else {
            let (q, r) = floor_div(i64::from(e.dx), i64::from(e.dy).abs());
            (q, r * ONE)
        };
        Walk {
            q,
            r,
            m,
            dq,
            dr,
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

/// `(⌊v / m⌋, v mod m)` with the remainder in `0..m`, for `m > 0`.
#[inline(always)]
fn floor_div(v: i64, m: i64) -> (i64, i64) {
    let (q, r) = (v / m, v % m);
    if r < 0 { (q - 1, r + m) } else { (q, r) }
}

/// The pixels `first..last + 1` (clamped to `0..limit`) whose centres lie between the smallest and largest
/// of three fixed-point coordinates: one axis of a triangle's pixel bounding box (empty when `first >= end`).
#[inline(always)]
pub(crate) fn pixel_range(c: [i64; 3], limit: u32) -> (i64, i64) {
    let (lo, hi) = (c[0].min(c[1]).min(c[2]), c[0].max(c[1]).max(c[2]));
    // Pixel x is inside when lo <= ONE·x + HALF <= hi.
    let first = (lo - HALF + ONE - 1) >> SUBPIXEL_BITS;
    let last = (hi - HALF) >> SUBPIXEL_BITS;
    (first.max(0), (last + 1).min(i64::from(limit)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Both row strategies of [`Piece::for_each_span`] — the pixel scan of narrow boxes and the edge walk of
    /// wider ones — give exactly the pixels whose centres pass the three edge tests, for random triangles of
    /// every width around [`NARROW`], both orientations, and bands that cut the box.
    #[test]
    fn spans_are_the_pixels_inside_all_three_edges() {
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = |n: i64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state % n as u64) as i64
        };
        let (mut narrow, mut wide, mut covered) = (0, 0, 0);
        for _ in 0..20_000 {
            // A box up to 3·NARROW pixels wide and 12 tall, at a sub-pixel offset, inside a 64×64 image.
            let w = 1 + next(3 * i64::from(NARROW) * ONE);
            let h = 1 + next(12 * ONE);
            let (ox, oy) = (next(40 * ONE), next(40 * ONE));
            let p = [0, 1, 2].map(|_| [ox + next(w), oy + next(h)]);
            let positive = area(&p) > 0;
            let Some(piece) = Piece::new(p, positive, 64, 64, 0) else {
                continue;
            };
            if piece.x1 - piece.x0 <= NARROW {
                narrow += 1;
            } else {
                wide += 1;
            }
            let (r0, r1) = (piece.y0 + next(3) as i32, piece.y1 - next(3) as i32);
            let mut got = Vec::new();
            piece.for_each_span(r0, r1, |y, xs, xe| got.extend((xs..xe).map(|x| (x, y))));
            let mut want = Vec::new();
            for y in piece.y0.max(r0)..piece.y1.min(r1) {
                for x in piece.x0..piece.x1 {
                    if piece.edges.iter().all(|e| e.at(x, y) >= 0) {
                        want.push((x, y));
                    }
                }
            }
            assert_eq!(got, want, "triangle {p:?}");
            covered += want.len();
        }
        assert!(narrow > 1000 && wide > 1000, "{narrow} narrow, {wide} wide");
        assert!(covered > 20_000, "only {covered} pixels covered");
    }
}
