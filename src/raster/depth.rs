//! The depth pass of one band: every piece's covered pixels tested against an `f32` z-buffer (test *less*), the
//! winner's record id kept (or its blended attributes, a normal or colours, when the frame interpolates
//! [`AttrPlanes`]), and the band's columns noted: those of the boxes of the pieces drawn, which hold every covered
//! pixel (one range for the band, not one per row: see [`Scratch::columns`](super::band::Scratch::columns)).
//!
//! Setup hands the band's pieces over one at a time, in input order ([`DepthSink`]), so the winner of a tie
//! is the earlier piece. Before an unclipped triangle's piece is set up in full, setup asks whether it is hidden:
//! whether every pixel of its box in the band already holds a depth at or below a lower bound of the piece's depth
//! (its *floor*, [`depth_floor`](super::coverage::depth_floor)). Such a piece cannot pass a single test, so it is
//! dropped.
//!
//! A piece is drawn one of two ways, with the same result bit for bit:
//!
//! - **spans** (any CPU, any piece): [`Piece::for_each_span`] gives each row's run of covered pixels, whose
//!   depths are tested one by one;
//! - **the stamp** (x86-64 with AVX2, detected at run time; pieces whose box is at most
//!   [`STAMP`](super::coverage::STAMP) pixels wide, nearly every piece of a finely revolved mesh):
//!   each row of the box is tested eight or sixteen pixels at once, branch-free. The three edge functions are
//!   `i32` lanes (exact: [`Piece::stamp_edges`] refuses a piece whose values could leave `i32`), the depths
//!   `f32` lanes made by the spans' float operations in the same order (`z = (z0 + dzdy·(y − y0)) +
//!   dzdx·(x − x0)`), so every depth, winner and column range equals the spans'; attributes likewise (the operations
//!   of [`AttrRow::at`](super::interp::AttrRow::at)). Lanes that are not covered or fail the test are written
//!   back unchanged: a stamp's row may run past the image's right edge into the row's padding columns (or, on
//!   the last row, into the buffers' padding of [`STAMP`](super::coverage::STAMP) values), which no other
//!   thread touches. The hidden test reads its box the same way.
//!
//! The stamp itself is `stamp.rs`. The `unsafe` code here (the crate's list is in `mod.rs`): the call into the
//! AVX2 pass after the run-time check, and the calls from the sink only that pass makes into the stamp's AVX2
//! functions, whose unaligned loads and stores stay inside the z-buffer's rows bounds-checked once per piece
//! (the other buffers have its length, asserted once per band in `run_avx2`).

#![allow(unsafe_code)]

use super::band::DepthRows;
#[cfg(target_arch = "x86_64")]
use super::coverage::{Piece, PixelBox, SmallPiece};
use super::interp::AttrPlanes;
use super::setup::PieceSink;
#[cfg(target_arch = "x86_64")]
use super::stamp::{hidden_avx2, stamp_avx2, stamp_piece};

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
    /// `i32` over the box (see `lanes/setup8.rs`), so there is nothing to check. The stamp reads the batch itself
    /// ([`BatchLane`](super::batch::BatchLane)) rather than a copy of the lane's planes in a piece and attribute
    /// planes.
    #[inline(always)]
    fn draw_small<P: SmallPiece>(&mut self, small: &P, blend: bool) {
        // The rows in the band, clipped by the batched setup (never empty).
        let (ys, ye) = small.rows();
        // SAFETY: as in `hidden`.
        unsafe { stamp_piece(small, blend, ys, ye, &mut self.rows) }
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
pub(crate) fn hidden(p: &PixelBox, ys: i32, ye: i32, z_floor: f32, t: &DepthRows<'_>) -> bool {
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

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use crate::camera::{Camera, Projection};
    use crate::mesh::Mesh;
    use crate::raster::band::{FAR, Scratch};
    use crate::raster::draw::{BandSetup, setup_and_depth};
    use crate::raster::setup::Band;
    use crate::raster::test_util::give_attributes;
    use crate::raster::{bin, depth, vertex};
    use crate::revolve::{RevolveOptions, revolve};

    /// Hiding a piece whose box is already nearer everywhere changes nothing: per pixel the same depth, the
    /// same triangle and the same columns as drawing every piece, with the stamps' test (where the CPU
    /// has it) and with the scalar one, and as the render draws (no records, no record ids) the same depths
    /// and blended normals or colours. The vase, drawn outside wall first, hides most of its inside wall.
    #[test]
    fn hiding_pieces_changes_no_pixel() {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("profiles/vase.txt");
        let profile = crate::profile::load(&path).unwrap();
        let (vase, _) = revolve(&profile, &RevolveOptions::default().with_segments(64)).unwrap();
        let camera = Camera::framing(
            Vec3::new(0.0, 0.15, 0.0),
            0.17,
            Projection::Perspective { fov_y_deg: 40.0 },
        );
        // Two-sided too: back faces drawn as well, some before the faces in front of them.
        let mut open = vase.clone();
        open.closed = false;
        // Two parallel grids facing the eye, the far one drawn first, `gap` apart in depth, flat or tilted: every
        // near piece is in front of depths already drawn, by a gap from clearly resolved down to a few f32
        // steps of depth, so a floor that is not a true lower bound would hide visible pieces.
        let layers = |gap: f32, tilt: f32| {
            let n = 24;
            let grid = |dz: f32| {
                (0..=n).flat_map(move |j| {
                    (0..=n).map(move |i| {
                        let (x, y) = (
                            -0.12 + 0.24 * i as f32 / n as f32,
                            0.03 + 0.24 * j as f32 / n as f32,
                        );
                        [x, y, tilt * x - dz]
                    })
                })
            };
            let positions: Vec<[f32; 3]> = grid(gap).chain(grid(0.0)).collect();
            let quads = |base: u32| {
                (0..n).flat_map(move |j| {
                    (0..n).flat_map(move |i| {
                        let k = base + j * (n + 1) + i;
                        [k, k + 1, k + n + 2, k, k + n + 2, k + n + 1]
                    })
                })
            };
            Mesh {
                normals: vec![[0.0, 0.0, 1.0]; positions.len()],
                indices: quads(0).chain(quads((n + 1) * (n + 1))).collect(),
                positions,
                uvs: vec![],
                closed: false,
            }
        };
        let grids = [
            (1e-2, 0.0),
            (1e-5, 0.0),
            (3e-7, 0.0),
            (1e-3, 0.7),
            (1e-6, 0.7),
        ]
        .map(|(g, t)| layers(g, t));
        // Straight at the grids: a flat grid's depth is the same at every pixel, so only the gap tells the
        // layers apart.
        let ahead = Camera {
            eye: Vec3::new(0.0, 0.15, 0.5),
            target: Vec3::new(0.0, 0.15, 0.0),
            ..camera
        };
        let scenes = [
            ("vase", &vase, bin::Cull::Back, &camera),
            ("two-sided vase", &open, bin::Cull::None, &camera),
            ("grids 1e-2 apart", &grids[0], bin::Cull::None, &ahead),
            ("grids 1e-5 apart", &grids[1], bin::Cull::None, &ahead),
            ("grids 3e-7 apart", &grids[2], bin::Cull::None, &ahead),
            (
                "tilted grids 1e-3 apart",
                &grids[3],
                bin::Cull::None,
                &ahead,
            ),
            (
                "tilted grids 1e-6 apart",
                &grids[4],
                bin::Cull::None,
                &ahead,
            ),
        ];
        for ((what, mesh, cull, camera), colors) in scenes
            .into_iter()
            .flat_map(|scene| [(scene, false), (scene, true)])
        {
            let (mut all_records, mut kept_records) = (0usize, 0usize);
            let (w, h, rows) = (173u32, 211u32, 16usize);
            let verts = vertex::project_mesh(mesh, camera, w, h, crate::raster::Lanes::cpu());
            let mut g = bin::bin_frame(
                verts,
                &mesh.indices,
                cull,
                w,
                h,
                rows as u32,
                crate::raster::Lanes::cpu(),
            );
            give_attributes(&mut g, mesh, colors, true);
            // As the render sets it up: normals or colours, and neither records nor record ids.
            let verts = vertex::project_mesh(mesh, camera, w, h, crate::raster::Lanes::cpu());
            let mut bare = bin::bin_frame(
                verts,
                &mesh.indices,
                cull,
                w,
                h,
                rows as u32,
                crate::raster::Lanes::cpu(),
            );
            give_attributes(&mut bare, mesh, colors, false);
            let k = g.attr_components();
            let wu = w as usize;
            let mut covered = 0;
            for b in 0..(h as usize).div_ceil(rows) {
                let n = rows.min(h as usize - rows * b);
                let y0 = (rows * b) as i32;
                // Every piece drawn, none hidden.
                let mut pieces = Vec::new();
                let mut every = Band::default();
                g.setup_band(b, &mut every, &mut pieces);
                let mut want = Scratch::new(wu, n);
                depth::spans_only(&pieces, want.depth_rows(y0, k, true).0);
                for scalar in [false, true] {
                    let mut got = Scratch::new(wu, n);
                    if scalar {
                        let (rows, band) = got.depth_rows(y0, k, true);
                        depth::with_spans_sink(rows, BandSetup { g: &g, b, band });
                    } else {
                        setup_and_depth(&mut got, &g, b, y0);
                    }
                    assert_eq!(got.band.drawn, every.drawn, "{what}, band {b}");
                    assert_eq!(got.columns, want.columns, "{what}, band {b}");
                    for (i, (za, zb)) in got.z.iter().zip(&want.z).enumerate() {
                        assert_eq!(za.to_bits(), zb.to_bits(), "{what}, band {b}, pixel {i}");
                        if *zb < FAR {
                            let (ta, tb) =
                                (got.band.record(got.id[i]).tri, every.record(want.id[i]).tri);
                            assert_eq!(ta, tb, "{what}, band {b}, pixel {i}");
                            let normal = |s: &Scratch| {
                                s.n.iter()
                                    .filter(|n| !n.is_empty())
                                    .map(|n| n[i].to_bits())
                                    .collect::<Vec<_>>()
                            };
                            assert_eq!(normal(&got), normal(&want), "{what}, band {b}, pixel {i}");
                            covered += usize::from(!scalar);
                        }
                    }
                    all_records += every.records.len();
                    kept_records += got.band.records.len();
                }
                let mut got = Scratch::new(wu, n);
                setup_and_depth(&mut got, &bare, b, y0);
                assert!(
                    got.band.records.is_empty(),
                    "{what}, band {b}: records made"
                );
                assert_eq!(got.band.drawn, every.drawn, "{what}, band {b}");
                assert_eq!(got.columns, want.columns, "{what}, band {b}");
                for (i, (za, zb)) in got.z.iter().zip(&want.z).enumerate() {
                    assert_eq!(za.to_bits(), zb.to_bits(), "{what}, band {b}, pixel {i}");
                    let normal = |s: &Scratch| {
                        s.n.iter()
                            .filter(|n| !n.is_empty())
                            .map(|n| n[i].to_bits())
                            .collect::<Vec<_>>()
                    };
                    if *zb < FAR {
                        assert_eq!(normal(&got), normal(&want), "{what}, band {b}, pixel {i}");
                    }
                }
            }
            assert!(covered > 10_000, "{what}: only {covered} pixels covered");
            // A third or more of the vase's records are never made: their triangles were hidden in every band
            // they touch.
            if what.contains("vase") {
                let ratio = kept_records as f64 / all_records as f64;
                assert!(
                    ratio < 2.0 / 3.0,
                    "{what}: {kept_records} of {all_records} records kept"
                );
            }
        }
    }
}
