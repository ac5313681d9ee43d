//! The depth pass of one band: every piece's covered pixels tested against an `f32` z-buffer (test *less*),
//! the winner's record id kept (or its blended attributes, a normal or colours, when the frame interpolates
//! [`AttrPlanes`]), and the band's columns noted: those of the boxes of the pieces drawn, which hold every
//! covered pixel (one range for the band: a range per row cost a seventh of the stamp's instructions).
//!
//! Setup hands the band's pieces over one at a time, in input order ([`DepthSink`]), so the winner of a tie
//! is the earlier piece. Before an unclipped triangle's piece is set up in full, setup asks whether it is
//! hidden: whether every pixel of its box in the band already holds a depth at or below a lower bound of the
//! piece's depth (its *floor*, see `setup.rs`). Such a piece cannot pass a single test, so it is dropped.
//!
//! A piece is drawn one of two ways, with the same result bit for bit:
//!
//! - **spans** (any CPU, any piece): [`Piece::for_each_span`] gives each row's run of covered pixels, whose
//!   depths are tested one by one;
//! - **the stamp** (x86-64 with AVX2, detected at run time; pieces whose box is at most
//!   [`STAMP`](super::coverage::STAMP) pixels wide, all but a few in a thousand on a finely revolved mesh):
//!   each row of the box is tested eight or sixteen pixels at once, branch-free. The three edge functions are
//!   `i32` lanes (exact: [`Piece::stamp_edges`] refuses a piece whose values could leave `i32`), the depths
//!   `f32` lanes made by the spans' float operations in the same order (`z = (z0 + dzdy·(y − y0)) +
//!   dzdx·(x − x0)`), so every depth, winner and column range equals the spans'; attributes likewise (the operations
//!   of [`AttrRow::at`](super::setup::AttrRow::at)). Lanes that are not covered or fail the test are written
//!   back unchanged: a stamp's row may run past the image's right edge into the row's padding columns (or, on
//!   the last row, into the buffers' padding of [`STAMP`](super::coverage::STAMP) values), which no other
//!   thread touches. The hidden test reads its box the same way.
//!
//! The `unsafe` code here (the rest of the crate's: the lane kernels of `setup8.rs` and `vertex8.rs`, the calls
//! into them, and those into the wide resolves): the call into the AVX2 pass after the run-time check, the AVX2
//! functions called from the sink only that pass makes, and the unaligned loads and stores of eight lanes, each
//! inside the z-buffer's rows bounds-checked once per piece (the other buffers have its length, asserted once
//! per band in `run_avx2`).

#![allow(unsafe_code)]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::batch::Batch;
use super::coverage::{DepthPlane, Piece, PixelBox, StampEdge};
use super::interp::AttrPlanes;
use super::setup::PieceSink;

/// The z-buffer, record ids and column range one band's depth pass writes.
pub(crate) struct DepthRows<'a> {
    /// Depths, a row every `pitch` values, followed by [`STAMP`](super::coverage::STAMP) values of padding.
    pub z: &'a mut [f32],
    /// Record ids, laid out as `z`; written only when `ids` (a frame whose resolve reads only the normals has
    /// no records to name).
    pub id: &'a mut [u32],
    /// Whether the pass writes record ids.
    pub ids: bool,
    /// The winning piece's blended attributes per pixel, one buffer per component laid out as `z`, written
    /// for pieces drawn with [`AttrPlanes`]: the first `components` (3 for normals, 4 for colours), the
    /// others empty.
    pub n: [&'a mut [f32]; 4],
    /// How many of `n` the pass writes.
    pub components: usize,
    /// The columns `lo..hi` every covered pixel of the band lies in (`lo >= hi`: none).
    pub columns: &'a mut (u32, u32),
    /// Rows in the band.
    pub rows: usize,
    /// Distance between rows: the image width and some padding columns (see `bands.rs`).
    pub pitch: usize,
    /// The band's first row.
    pub y0: i32,
}

/// True when this CPU can run the stamp (x86-64 with AVX2): what the tests compare against the span pass.
#[cfg(test)]
pub(crate) fn has_stamp() -> bool {
    super::width::Lanes::cpu().avx2()
}

/// The depth pass as a [`PieceSink`]: setup hands over the band's pieces one at a time, in input order, and
/// each is drawn straight away; an unclipped piece whose whole box is already nearer is hidden. `AVX2`: with
/// the stamp, which only [`with_sink`] makes, after the run-time check.
pub(crate) struct DepthSink<'a, const AVX2: bool> {
    rows: DepthRows<'a>,
}

/// A band's pass over the depth sink ([`with_sink`]): generic in the sink, so that the sink's drawing is
/// compiled into it.
pub(crate) trait SinkPass {
    /// What the pass returns.
    type Out;
    /// Runs the pass, handing pieces to `sink`.
    fn run<K: PieceSink>(self, sink: &mut K) -> Self::Out;
}

/// Runs `pass` with the depth sink over `rows`: the stamp's sink, and the whole pass compiled for AVX2, where
/// the plan says `stamp` and the CPU has AVX2; the spans' sink otherwise.
pub(crate) fn with_sink<P: SinkPass>(rows: DepthRows<'_>, pass: P, stamp: bool) -> P::Out {
    #[cfg(target_arch = "x86_64")]
    if stamp && super::width::Lanes::cpu().avx2() {
        // SAFETY: the CPU has AVX2 (checked just above), the only requirement of `run_avx2`.
        return unsafe { run_avx2(rows, pass) };
    }
    let _ = stamp;
    pass.run(&mut DepthSink::<false> { rows })
}

/// [`with_sink`] with the stamp's sink, compiled for AVX2 as a whole so the stamp is inlined into setup's loop.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn run_avx2<P: SinkPass>(rows: DepthRows<'_>, pass: P) -> P::Out {
    // What lets the stamp bounds-check the z-buffer alone: the buffers it writes share its length (and
    // nothing resizes them while the sink holds them), and it writes as many attribute buffers as there are
    // (its variants write 0, 3 or 4).
    let len = rows.z.len();
    assert!(
        rows.id.len() == len
            && matches!(rows.components, 0 | 3 | 4)
            && rows.n[..rows.components].iter().all(|n| n.len() == len),
        "depth buffers of unequal lengths or an attribute count the stamp has no variant for"
    );
    pass.run(&mut DepthSink::<true> { rows })
}

impl PieceSink for DepthSink<'_, false> {
    #[inline(always)]
    fn hidden(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        self.rows
            .band_rows(b.y0, b.y1)
            .is_some_and(|(ys, ye)| hidden(b, ys, ye, z_floor, &self.rows))
    }

    #[inline(always)]
    fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>) {
        if let Some((ys, ye)) = self.rows.band_rows(piece.y0, piece.y1) {
            draw_spans(piece, attrs, ys, ye, &mut self.rows);
        }
    }
}

#[cfg(target_arch = "x86_64")]
impl PieceSink for DepthSink<'_, true> {
    #[inline(always)]
    fn hidden(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        let Some((ys, ye)) = self.rows.band_rows(b.y0, b.y1) else {
            return false;
        };
        // SAFETY: a `DepthSink<true>` exists only inside `run_avx2`, called once the CPU is known to have AVX2.
        unsafe { hidden_avx2(b, ys, ye, z_floor, &self.rows) }
    }

    #[inline(always)]
    fn hidden_in_band(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        debug_assert!(self.rows.band_rows(b.y0, b.y1) == Some((b.y0, b.y1)));
        // SAFETY: as in `hidden`.
        unsafe { hidden_avx2(b, b.y0, b.y1, z_floor, &self.rows) }
    }

    #[inline(always)]
    fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>) {
        let Some((ys, ye)) = self.rows.band_rows(piece.y0, piece.y1) else {
            return;
        };
        // SAFETY: as in `hidden`.
        if !unsafe { stamp_avx2(piece, attrs, ys, ye, &mut self.rows) } {
            draw_spans(piece, attrs, ys, ye, &mut self.rows);
        }
    }

    #[inline(always)]
    fn batched(&self) -> bool {
        true
    }

    /// The stamp straight from the lanes' values: a small triangle's box fits a stamp and its edges are exact
    /// `i32` over the box (see `setup8.rs`), so there is nothing to check. The stamp reads the batch itself
    /// ([`LaneSource`]): copying the lane's planes into a piece and attribute planes first cost about fifty
    /// instructions a triangle.
    #[inline(always)]
    fn draw_small(&mut self, batch: &Batch, l: usize, record: u32, blend: bool) {
        // The rows in the band, clipped by the batched setup (never empty).
        let (ys, ye) = (batch.rows[0][l], batch.rows[1][l]);
        debug_assert!(self.rows.band_rows(batch.bx[2][l], batch.bx[3][l]) == Some((ys, ye)));
        let src = LaneSource { batch, l, record };
        // SAFETY: as in `hidden`.
        unsafe { stamp_piece(&src, blend, ys, ye, &mut self.rows) }
    }
}

impl DepthRows<'_> {
    /// The rows `ys..ye` of a box's rows `y0..y1` inside the band, or `None` when there are none.
    #[inline(always)]
    fn band_rows(&self, y0: i32, y1: i32) -> Option<(i32, i32)> {
        let end = self.y0 + self.rows as i32;
        let (ys, ye) = (y0.max(self.y0), y1.min(end));
        (ys < ye).then_some((ys, ye))
    }
}

/// Draws `pieces` in order into `t` with stamps where the CPU has them (the pass setup drives, minus hiding).
#[cfg(test)]
pub(crate) fn depth_pass(pieces: &[(Piece, Option<AttrPlanes>)], t: DepthRows<'_>) {
    struct Draw<'p>(&'p [(Piece, Option<AttrPlanes>)]);
    impl SinkPass for Draw<'_> {
        type Out = ();
        fn run<K: PieceSink>(self, sink: &mut K) {
            self.0.iter().for_each(|(p, n)| sink.draw(p, n.as_ref()));
        }
    }
    with_sink(t, Draw(pieces), super::width::Lanes::cpu().avx2());
}

/// [`with_sink`] with the spans' sink whatever the CPU (hiding tested without AVX2).
#[cfg(test)]
pub(crate) fn with_spans_sink<P: SinkPass>(rows: DepthRows<'_>, pass: P) -> P::Out {
    pass.run(&mut DepthSink::<false> { rows })
}

/// Draws `pieces` in order into `t` by spans alone (what the pass does on a CPU without the stamp).
#[cfg(test)]
pub(crate) fn spans_only(pieces: &[(Piece, Option<AttrPlanes>)], t: DepthRows<'_>) {
    let mut sink = DepthSink::<false> { rows: t };
    pieces.iter().for_each(|(p, n)| sink.draw(p, n.as_ref()));
}

/// Keeps every piece with its attribute planes, hiding none (tests of the depth pass).
#[cfg(test)]
impl PieceSink for Vec<(Piece, Option<AttrPlanes>)> {
    fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>) {
        self.push((*piece, attrs.copied()));
    }
}

/// Whether every pixel of box `p` in rows `ys..ye` holds a depth at or below `z_floor`.
#[inline(always)]
fn hidden(p: &PixelBox, ys: i32, ye: i32, z_floor: f32, t: &DepthRows<'_>) -> bool {
    (ys..ye).all(|y| {
        let at = (y - t.y0) as usize * t.pitch;
        t.z[at + p.x0 as usize..at + p.x1 as usize]
            .iter()
            .all(|&z| z <= z_floor)
    })
}

/// Draws `p` over rows `ys..ye` (inside both its box and the band) into `t`, row span by row span, with its
/// blended attributes where it wins when `attrs` is given.
#[inline(always)]
fn draw_spans(p: &Piece, attrs: Option<&AttrPlanes>, ys: i32, ye: i32, t: &mut DepthRows<'_>) {
    let (y0, pitch) = (t.y0, t.pitch);
    let d = p.depth;
    // The box's columns, covered or not, as the stamp notes them.
    let c = &mut *t.columns;
    *c = (c.0.min(p.x0 as u32), c.1.max(p.x1 as u32));
    p.for_each_span(ys, ye, |y, xs, xe| {
        let r = (y - y0) as usize;
        let row = r * pitch;
        let zr = d.z0 + d.dzdy * (y - p.y0) as f32;
        let range = row + xs as usize..row + xe as usize;
        let zs = &mut t.z[range.clone()];
        let ids = &mut t.id[range.clone()];
        let write_ids = t.ids;
        let mut k = (xs - p.x0) as f32;
        let nrow = attrs.map(|n| n.row(y));
        for (i, (zb, id)) in zs.iter_mut().zip(ids.iter_mut()).enumerate() {
            let z = zr + d.dzdx * k;
            if z < *zb {
                *zb = z;
                if write_ids {
                    *id = p.record;
                }
                if let Some(nrow) = &nrow {
                    let n = nrow.at(xs + i as i32).to_array();
                    for (buf, v) in t.n.iter_mut().zip(n).take(t.components) {
                        buf[range.start + i] = v;
                    }
                }
            }
            k += 1.0;
        }
    });
}

/// [`hidden`] with AVX2: each row of the box eight lanes at a time, lanes past the box counting as hidden.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn hidden_avx2(p: &PixelBox, ys: i32, ye: i32, z_floor: f32, t: &DepthRows<'_>) -> bool {
    let w = (p.x1 - p.x0) as usize;
    let chunks = w.div_ceil(8);
    let floor = _mm256_set1_ps(z_floor);
    let lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    let past = _mm256_castsi256_ps(_mm256_cmpgt_epi32(
        lane,
        _mm256_set1_epi32((w - 1 - 8 * (chunks - 1)) as i32),
    ));
    let (r0, rows) = ((ys - t.y0) as usize, (ye - ys) as usize);
    let first = r0 * t.pitch + p.x0 as usize;
    // A row's last chunk ends at most seven columns past the box, inside the row's padding.
    let zs = &t.z[first..first + (rows - 1) * t.pitch + 8 * chunks];
    let zp = zs.as_ptr();
    for k in 0..rows {
        let at = k * t.pitch;
        for c in 0..chunks {
            // SAFETY: `at + 8·c + 8 <= zs.len()`, so the lanes lie inside `zs`; unaligned loads are allowed.
            let z = unsafe { _mm256_loadu_ps(zp.add(at + 8 * c)) };
            let mut le = _mm256_cmp_ps::<_CMP_LE_OQ>(z, floor);
            if c == chunks - 1 {
                le = _mm256_or_ps(le, past);
            }
            if _mm256_movemask_ps(le) != 0xff {
                return false;
            }
        }
    }
    true
}

/// Draws piece `p` over rows `y_start..y_end` (inside both its box and the band) into `t` with a stamp of one
/// or two halves of eight lanes; false, with nothing drawn, when the piece does not fit one.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn stamp_avx2(
    p: &Piece,
    attrs: Option<&AttrPlanes>,
    y_start: i32,
    y_end: i32,
    t: &mut DepthRows<'_>,
) -> bool {
    let Some(edges) = p.stamp_edges(y_start, y_end) else {
        return false;
    };
    let none = AttrPlanes::default();
    let src = PieceSource {
        p,
        attrs: attrs.unwrap_or(&none),
        edges,
    };
    stamp_piece(&src, attrs.is_some(), y_start, y_end, t);
    true
}

/// What the stamp reads of a piece: its box, depth plane, record id, edges at its first column and row, and the
/// planes of its blended attributes. Two kinds: a piece set up by the scalar path ([`PieceSource`]) and a lane
/// of a batch ([`LaneSource`]), each read where it lies.
trait StampSource {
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

/// A piece of the scalar setup, its attribute planes (all zero when it has none) and its stamp edges.
struct PieceSource<'a> {
    p: &'a Piece,
    attrs: &'a AttrPlanes,
    edges: [StampEdge; 3],
}

impl StampSource for PieceSource<'_> {
    #[inline(always)]
    fn columns_row(&self) -> (i32, i32, i32) {
        (self.p.x0, self.p.x1, self.p.y0)
    }
    #[inline(always)]
    fn depth(&self) -> DepthPlane {
        self.p.depth
    }
    #[inline(always)]
    fn record(&self) -> u32 {
        self.p.record
    }
    #[inline(always)]
    fn edge(&self, i: usize) -> StampEdge {
        self.edges[i]
    }
    #[inline(always)]
    fn attr(&self, c: usize) -> (f32, f32, f32) {
        (self.attrs.n[c], self.attrs.dx[c], self.attrs.dy[c])
    }
    #[inline(always)]
    fn attr_origin(&self) -> (i32, i32) {
        (self.attrs.ox, self.attrs.oy)
    }
}

/// Lane `l` of a batch of small triangles, drawn from its first row in the band ([`Batch::rows`]); its
/// attribute planes' origin is its box's corner.
struct LaneSource<'a> {
    batch: &'a Batch,
    l: usize,
    record: u32,
}

impl StampSource for LaneSource<'_> {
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

/// Draws `src` over rows `y_start..y_end` (inside both its box and the band) into `t`, with one or two halves
/// of eight lanes, and its attribute planes when `attrs`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn stamp_piece<S: StampSource>(
    src: &S,
    attrs: bool,
    y_start: i32,
    y_end: i32,
    t: &mut DepthRows<'_>,
) {
    let k = if attrs { t.components } else { 0 };
    let (x0, x1, _) = src.columns_row();
    match (x1 - x0 <= 8, k) {
        (true, 0) => stamp_halves::<1, 0, S>(src, y_start, y_end, t),
        (false, 0) => stamp_halves::<2, 0, S>(src, y_start, y_end, t),
        (true, 3) => stamp_halves::<1, 3, S>(src, y_start, y_end, t),
        (false, 3) => stamp_halves::<2, 3, S>(src, y_start, y_end, t),
        (true, _) => stamp_halves::<1, 4, S>(src, y_start, y_end, t),
        (false, _) => stamp_halves::<2, 4, S>(src, y_start, y_end, t),
    }
}

/// [`stamp_piece`] with `H` halves: lane `i` of half `h` is pixel `x0 + 8h + i`; the first `K` components of
/// the attribute planes (none, the three of a normal or the four of a colour blend) are written where the
/// piece wins, each lane made with the operations of [`AttrPlanes::row`] and
/// [`AttrRow::at`](super::setup::AttrRow::at).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn stamp_halves<const H: usize, const K: usize, S: StampSource>(
    src: &S,
    y_start: i32,
    y_end: i32,
    t: &mut DepthRows<'_>,
) {
    let (px0, px1, py0) = src.columns_row();
    let edges = [src.edge(0), src.edge(1), src.edge(2)];
    let (ox, oy) = src.attr_origin();
    let planes: [(f32, f32, f32); 4] =
        std::array::from_fn(|c| if c < K { src.attr(c) } else { (0.0, 0.0, 0.0) });
    let lane: [__m256i; H] = std::array::from_fn(|h| {
        let o = 8 * h as i32;
        _mm256_setr_epi32(o, o + 1, o + 2, o + 3, o + 4, o + 5, o + 6, o + 7)
    });
    let mut e: [[__m256i; H]; 3] = edges.map(|e| {
        let (v, a) = (_mm256_set1_epi32(e.v), _mm256_set1_epi32(e.a));
        lane.map(|l| _mm256_add_epi32(v, _mm256_mullo_epi32(a, l)))
    });
    let b = edges.map(|e| _mm256_set1_epi32(e.b));
    // Lanes past the box (which may lie past the image's right edge) get a NaN depth step: their depth is NaN
    // in every row, which passes no test (`<` is false for NaN), so nothing is written there and the rows need
    // no mask of their own.
    let last = _mm256_set1_epi32(px1 - px0 - 1);
    let past = lane.map(|l| _mm256_castsi256_ps(_mm256_cmpgt_epi32(l, last)));
    let d = src.depth();
    let dzdx = _mm256_set1_ps(d.dzdx);
    let dz: [__m256; H] = std::array::from_fn(|h| {
        let dz = _mm256_mul_ps(dzdx, _mm256_cvtepi32_ps(lane[h]));
        _mm256_blendv_ps(dz, _mm256_set1_ps(f32::NAN), past[h])
    });
    let record = _mm256_castsi256_ps(_mm256_set1_epi32(src.record() as i32));
    // The piece's rows of the buffers, bounds-checked once: row `k` of the stamp starts at `k · pitch`.
    let (r0, rows) = ((y_start - t.y0) as usize, (y_end - y_start) as usize);
    let first = r0 * t.pitch + px0 as usize;
    let len = (rows - 1) * t.pitch + 8 * H;
    let zp = t.z[first..first + len].as_mut_ptr();
    // SAFETY: the ids and the first `K` attribute buffers (`K` is at most `t.components`) have the z-buffer's
    // length (`run_avx2` asserts it; only its sink reaches here), so `first..first + len`, just checked
    // against the z-buffer, lies inside each of them too. The other attribute buffers are never touched.
    let ip = unsafe { t.id.as_mut_ptr().add(first).cast::<f32>() };
    let mut np = [std::ptr::null_mut::<f32>(); 4];
    for (ptr, buf) in np.iter_mut().zip(t.n.iter_mut()).take(K) {
        // SAFETY: as for `ip`.
        *ptr = unsafe { buf.as_mut_ptr().add(first) };
    }
    // Lane values `dx·(x − ox)`.
    let ndx: [[__m256; H]; 4] = std::array::from_fn(|c| {
        let dx = _mm256_set1_ps(planes[c].1);
        lane.map(|l| {
            let k = _mm256_add_epi32(l, _mm256_set1_epi32(px0 - ox));
            _mm256_mul_ps(dx, _mm256_cvtepi32_ps(k))
        })
    });
    // `AttrPlanes::row` lane by lane: `n + dy·(y − oy)`; the depth row likewise, `z0 + dzdy·(y − y0)`, each
    // lane the scalar operations (the row offsets are small integers, exact in `f32` and stepped exactly).
    let (n0, ndy) = (
        planes.map(|p| _mm256_set1_ps(p.0)),
        planes.map(|p| _mm256_set1_ps(p.2)),
    );
    let (z0, dzdy) = (_mm256_set1_ps(d.z0), _mm256_set1_ps(d.dzdy));
    let one = _mm256_set1_ps(1.0);
    let write_ids = t.ids;
    let (x0, x1) = (px0 as u32, px1 as u32);
    let mut row_dy = _mm256_set1_ps((y_start - py0) as f32);
    let mut ky = _mm256_set1_ps((y_start - oy) as f32);
    // The box's columns, whether or not a row covers any of them: the resolve tests each pixel's depth inside
    // the band's columns anyway, and the exact covered columns cost a fifth of a row (masks, bit counts).
    let c = &mut *t.columns;
    *c = (c.0.min(x0), c.1.max(x1));
    for k in 0..rows {
        let zr = _mm256_add_ps(z0, _mm256_mul_ps(dzdy, row_dy));
        let nrow: [__m256; 4] = if K > 0 {
            std::array::from_fn(|c| _mm256_add_ps(n0[c], _mm256_mul_ps(ndy[c], ky)))
        } else {
            [_mm256_setzero_ps(); 4]
        };
        for h in 0..H {
            let z = _mm256_add_ps(zr, dz[h]);
            // Sign bit set: some edge is negative there.
            let outside = _mm256_or_si256(_mm256_or_si256(e[0][h], e[1][h]), e[2][h]);
            let at = k * t.pitch + 8 * h;
            // SAFETY: `at + 8 <= (rows − 1) · pitch + 8·H = len`, so the eight lanes lie inside the rows
            // `first..first + len` of every buffer written (see `ip`); unaligned access is allowed.
            unsafe {
                let zb = _mm256_loadu_ps(zp.add(at));
                // `andnot` keeps the less-than mask where `outside`'s sign is clear; `blendv` reads sign bits.
                let pass = _mm256_andnot_ps(
                    _mm256_castsi256_ps(outside),
                    _mm256_cmp_ps::<_CMP_LT_OQ>(z, zb),
                );
                store_blend(zp.add(at), zb, z, pass);
                if write_ids {
                    let ib = _mm256_loadu_ps(ip.add(at));
                    store_blend(ip.add(at), ib, record, pass);
                }
                // SAFETY: as above, for each of the first `K` attribute buffers.
                for c in 0..K {
                    let nb = _mm256_loadu_ps(np[c].add(at));
                    let n = _mm256_add_ps(nrow[c], ndx[c][h]);
                    store_blend(np[c].add(at), nb, n, pass);
                }
            }
        }
        for (e, b) in e.iter_mut().zip(&b) {
            for e in e.iter_mut() {
                *e = _mm256_add_epi32(*e, *b);
            }
        }
        row_dy = _mm256_add_ps(row_dy, one);
        ky = _mm256_add_ps(ky, one);
    }
}

/// Stores `blendv(old, new, mask)` at `p` as one plain eight-lane store.
///
/// Without the empty `asm!` between them, LLVM folds a blend of a value loaded from `p` and its store back to
/// `p` into a masked store (`vmaskmovps`). On AMD Zen 2 and 3 that instruction is microcoded and far slower
/// than a load, a blend and a store; measured on a Zen 3 here, it took most of the stamp's time. The asm emits
/// no instruction: it only hides the blend from the optimiser.
///
/// # Safety
/// `p..p + 8` must be valid for writes, and the CPU must have AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
unsafe fn store_blend(p: *mut f32, old: __m256, new: __m256, mask: __m256) {
    let mut v = _mm256_blendv_ps(old, new, mask);
    // SAFETY: the asm is empty: it reads and writes only `v`'s register.
    unsafe {
        std::arch::asm!("/* {0} */", inout(ymm_reg) v, options(pure, nomem, nostack, preserves_flags));
        _mm256_storeu_ps(p, v);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::raster::coverage::STAMP;

    /// The cleared depth (the bands' far value).
    const FAR: f32 = 1.0;

    /// The hidden test in lanes (eight columns at a time, boxes of one lane to several, such as a batch's union
    /// box) decides as the scalar test does, box by box: random boxes of 1 to 48 columns, from the
    /// band's first column to its last (lanes past the box reading the row padding), over a z-buffer whose
    /// depths lie at, just above and just below the floor.
    #[test]
    fn hidden_in_lanes_equals_the_scalar_test() {
        if !has_stamp() {
            return;
        }
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut next = move |n: u64| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            state % n
        };
        let (width, rows, pitch) = (100usize, 8usize, 100 + 32);
        let floor = 0.5f32;
        let (mut hidden_count, mut tests) = (0, 0);
        for round in 0..4000 {
            // Mostly at or below the floor, so that some boxes are hidden; now and then one pixel above it.
            let mut z = vec![FAR; pitch * rows + STAMP as usize];
            for y in 0..rows {
                for x in 0..width {
                    z[y * pitch + x] = match next(400) {
                        0 => f32::from_bits(floor.to_bits() + 1),
                        1 => FAR,
                        2 => floor,
                        _ => floor - next(1000) as f32 * 1e-4,
                    };
                }
            }
            // The padding past each row holds values the test must not read as inside the box.
            for y in 0..rows {
                z[y * pitch + width..(y + 1) * pitch].fill(FAR);
            }
            let (mut id, mut columns) = (vec![0u32; z.len()], (u32::MAX, 0));
            let t = DepthRows {
                z: &mut z,
                id: &mut id,
                ids: false,
                n: [&mut [], &mut [], &mut [], &mut []],
                components: 0,
                columns: &mut columns,
                rows,
                pitch,
                y0: 64,
            };
            for _ in 0..8 {
                let w = 1 + next(48) as i32;
                let x0 = next((width as i32 - w + 1) as u64) as i32;
                let y0 = 64 + next(rows as u64) as i32;
                let y1 = y0 + 1 + next((64 + rows as i32 - y0) as u64) as i32;
                let b = PixelBox {
                    x0,
                    x1: x0 + w,
                    y0,
                    y1,
                };
                let want = hidden(&b, y0, y1, floor, &t);
                // SAFETY: the CPU has AVX2 (`has_stamp`).
                #[allow(unsafe_code)]
                let got = unsafe { hidden_avx2(&b, y0, y1, floor, &t) };
                assert_eq!(got, want, "round {round}: box {b:?}");
                hidden_count += usize::from(want);
                tests += 1;
            }
        }
        // Both answers, for narrow and wide boxes alike.
        assert!(
            hidden_count * 10 > tests && hidden_count * 10 < tests * 9,
            "{hidden_count} of {tests} boxes hidden"
        );
    }
}
