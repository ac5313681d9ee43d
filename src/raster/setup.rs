//! Per-band setup: each band sets up its own binned triangles ([`Geometry::setup_band`]), in input order,
//! into coverage pieces handed one at a time to a [`PieceSink`] (the depth pass) and a [`ShadeRecord`] per
//! drawn triangle ([`Band`]).
//!
//! The common case — all three vertices inside every clip plane — is snapped by the vertex stage; its facing
//! is the sign of its exact snapped area, and its perspective planes and depth plane are those of the snapped
//! triangle (from its integer edge functions and the vertices' `1/w` and `z/w`). Before its planes are made
//! the sink is asked whether its piece is hidden ([`PieceSink::hidden`]). A triangle touching a clip plane is
//! clipped first (`clip.rs`) and its facing is the sign of its homogeneous determinant (valid across the eye
//! plane); its polygon is fanned into pieces, a piece whose snapped area disagrees with the facing (a sliver
//! folded by snapping) is dropped, and its planes ([`PerspectivePlanes`]) come from the *unclipped*
//! homogeneous vertices. With AVX2 a band's small triangles are set up eight at a time
//! (`lanes/setup8.rs`), bit for bit the same.

use glam::Vec4;

use super::batch::Batch;
#[cfg(target_arch = "x86_64")]
use super::batch::{BatchLane, LANES};
use super::bin::{Class, Cull, Geometry, classify};
use super::clip::{self, CLIP_MASK, MAX_POLY};
use super::coverage::{
    DepthPlane, Piece, PixelBox, SUBPIXEL_BITS, SmallPiece, StampSource, depth_floor, snap,
};
use super::interp::{AttrPlanes, Attributes, Homogeneous, PerspectivePlanes};
#[cfg(target_arch = "x86_64")]
use super::lanes::setup8;
use super::projected::Vertices;

/// What the resolve stage needs of one drawn triangle.
#[derive(Debug, Clone, Copy)]
pub(crate) struct ShadeRecord {
    /// Perspective-correct barycentrics over the image (read only by the tests' pixel-by-pixel references:
    /// every resolve reads the depth pass's planes or the record's colour).
    #[cfg(test)]
    pub planes: PerspectivePlanes,
    /// Mesh vertex indices, in the mesh's order (the order the planes refer to).
    pub verts: [u32; 3],
    /// Mesh triangle index.
    pub tri: u32,
    /// True when the triangle faces away from the viewer (only for two-sided drawing): normals are flipped.
    pub back: bool,
    /// The blended attributes, when the frame interpolates them ([`Geometry::attrs`]); zero otherwise (tests
    /// only, as `planes`).
    #[cfg(test)]
    pub attrs: AttrPlanes,
}

/// The shade records one band set up (a piece's `record` indexes `records`), reused band to band.
#[derive(Default)]
pub(crate) struct Band {
    /// One shade record per triangle with a piece drawn in the band.
    pub records: Vec<ShadeRecord>,
    /// Triangles whose first covered row lies in this band (each drawn triangle counts in exactly one band).
    pub drawn: usize,
}

impl Band {
    /// The record with id `id` (a piece's `record`).
    #[inline(always)]
    pub(crate) fn record(&self, id: u32) -> &ShadeRecord {
        &self.records[id as usize]
    }
}

/// The blended attribute planes a stamp source reads, as one value.
#[inline(always)]
fn attr_planes(src: &impl StampSource) -> AttrPlanes {
    let [a, b, c, d] = [0, 1, 2, 3].map(|k| src.attr(k));
    let (ox, oy) = src.attr_origin();
    AttrPlanes {
        n: Vec4::new(a.0, b.0, c.0, d.0),
        dx: Vec4::new(a.1, b.1, c.1, d.1),
        dy: Vec4::new(a.2, b.2, c.2, d.2),
        ox,
        oy,
    }
}

/// Where a band's pieces go as they are set up, one at a time in input order: the depth pass draws each
/// straight away, so a later piece can be tested against the depths drawn so far.
pub(crate) trait PieceSink {
    /// Whether the piece of an unclipped triangle with pixel box `b` can draw nothing: every pixel of `b` in
    /// the band already holds a depth at or below `z_floor`, a lower bound of the depth the piece has at every
    /// pixel it covers (see [`depth_floor`]). A hidden piece is never made, drawn or given a shade record (its
    /// triangle still counts as drawn). The default hides nothing.
    #[inline(always)]
    fn hidden(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        let _ = (b, z_floor);
        false
    }

    /// [`PieceSink::hidden`] of a box whose rows lie inside the band and are not empty (a batch's boxes
    /// clipped to it, [`Batch::rows`]), which a sink may then skip clipping.
    #[inline(always)]
    fn hidden_in_band(&mut self, b: &PixelBox, z_floor: f32) -> bool {
        self.hidden(b, z_floor)
    }

    /// Takes `piece`, which shows in the band, with its triangle's blended attributes when the frame
    /// interpolates them (the depth pass then writes them wherever the piece wins).
    fn draw(&mut self, piece: &Piece, attrs: Option<&AttrPlanes>);

    /// Whether setup may hand this sink small triangles set up eight at a time ([`PieceSink::draw_small`]):
    /// only the depth pass's stamp, which exists only on a CPU with AVX2, says yes.
    #[inline(always)]
    fn batched(&self) -> bool {
        false
    }

    /// Takes a small triangle set up in a batch (its record id included), with its blended attributes when
    /// `blend`, which is what [`PieceSink::draw`] would be given for it; the default makes that piece and
    /// draws it.
    #[inline(always)]
    fn draw_small<P: SmallPiece>(&mut self, small: &P, blend: bool) {
        self.draw(&small.piece(), blend.then(|| attr_planes(small)).as_ref());
    }
}

/// Keeps every piece, hiding none (coverage counting and tests).
impl PieceSink for Vec<Piece> {
    fn draw(&mut self, piece: &Piece, _: Option<&AttrPlanes>) {
        self.push(*piece);
    }
}

impl Geometry<'_> {
    /// Sets up every triangle binned under band `b` (rows `b·band_rows..`), in input order: its pieces go to
    /// `sink`, its shade record to `out`. A triangle spanning several bands is set up in each of them,
    /// identically.
    #[inline(always)]
    pub(crate) fn setup_band(&self, b: usize, out: &mut Band, sink: &mut impl PieceSink) {
        out.records.clear();
        out.drawn = 0;
        let r0 = (b as u64 * u64::from(self.band_rows)).min(u64::from(self.height)) as i32;
        let r1 = (i64::from(r0) + i64::from(self.band_rows)).min(i64::from(self.height)) as i32;
        #[cfg(target_arch = "x86_64")]
        if sink.batched() && self.avx2 {
            let n = self.verts.len();
            let blend = match &self.attrs {
                None => Some(setup8::Blend::None),
                // `vertex_normals` has one per vertex.
                Some(Attributes::Normals(ns)) => Some(setup8::Blend::Normals(&ns[..])),
                Some(Attributes::Colors { front, back }) => (front.len() >= n
                    && (back.len() >= n || (back.is_empty() && self.cull == Cull::Back)))
                    .then_some(setup8::Blend::Colors { front, back }),
            };
            if let Some(blend) = blend {
                self.setup_band8(b, (r0, r1), blend, out, sink);
                return;
            }
        }
        for c in &self.chunks {
            for &[t, i0, i1, i2] in c.band(b) {
                self.set_up_one(t, [i0, i1, i2], (r0, r1), out, sink);
            }
        }
    }

    /// Sets up triangle `t` (vertices `idx`) for rows `r0..r1` one by one ([`triangle`]), counting it as drawn
    /// in the band that holds its first row.
    #[inline(always)]
    fn set_up_one(
        &self,
        t: u32,
        idx: [u32; 3],
        (r0, r1): (i32, i32),
        out: &mut Band,
        sink: &mut impl PieceSink,
    ) {
        let first_row = triangle(
            &self.verts,
            self.attrs.as_ref(),
            self.records,
            t,
            idx,
            self.cull,
            (self.width, self.height),
            (r0, r1),
            out,
            sink,
        );
        if first_row.is_some_and(|y| (r0..r1).contains(&y)) {
            out.drawn += 1;
        }
    }

    /// [`Geometry::setup_band`] eight triangles at a time: the small ones set up in SIMD lanes
    /// ([`setup8::setup8_head`], [`setup8::setup8_tail`] of `lanes/setup8.rs`), the others one by one by
    /// [`triangle`], each in its place in the input order. Only for a sink that is [`PieceSink::batched`] on a CPU
    /// with AVX2, with `blend` the frame's attributes.
    ///
    /// The small triangles of a batch are tested for hiding before any of the batch is drawn, and the rest of
    /// their setup is skipped when every one is hidden. Testing early is sound: the depths a test reads only
    /// decrease as triangles are drawn, so a piece hidden now is hidden at its turn; one that only the later
    /// test would find hidden cannot win a pixel either, so drawing it changes nothing.
    #[cfg(target_arch = "x86_64")]
    #[inline(always)]
    #[allow(unsafe_code)]
    fn setup_band8(
        &self,
        b: usize,
        (r0, r1): (i32, i32),
        blend: setup8::Blend<'_>,
        out: &mut Band,
        sink: &mut impl PieceSink,
    ) {
        let mut batch = Batch::zeroed();
        let mut head = setup8::Head8::zeroed();
        for c in &self.chunks {
            for tris in c.band(b).chunks(LANES) {
                // SAFETY: the caller checked AVX2.
                let Some(mut small) = (unsafe {
                    setup8::setup8_head(
                        &self.verts,
                        tris,
                        self.cull == Cull::Back,
                        (self.width, self.height),
                        (r0, r1),
                        &mut batch,
                        &mut head,
                    )
                }) else {
                    continue;
                };
                // Hidden triangles come in runs (a wall behind a wall), so the tests stop at the first small
                // triangle that is not hidden: the rest of the batch is drawn untested (drawing a hidden piece
                // changes no pixel).
                let mut hidden = 0u32;
                let mut lanes = small;
                // First the union of their boxes under the least of their floors: one test for a batch of the
                // inside wall instead of eight (the depths behind it are far nearer than any floor).
                if small.count_ones() > 1 {
                    let [x0, x1, y0, y1] = batch.union;
                    if sink.hidden_in_band(&PixelBox { x0, x1, y0, y1 }, batch.union_floor) {
                        hidden = small;
                        lanes = 0;
                    }
                }
                while lanes != 0 {
                    let l = lanes.trailing_zeros() as usize;
                    lanes &= lanes - 1;
                    let [x0, x1, _, _] = batch.pixel_box(l);
                    let [y0, y1] = [batch.rows[0][l], batch.rows[1][l]];
                    if !sink.hidden_in_band(&PixelBox { x0, x1, y0, y1 }, batch.floor[l]) {
                        break;
                    }
                    hidden |= 1 << l;
                }
                if small & !hidden != 0 {
                    // SAFETY: AVX2, `head` from this batch, and the caller checked `blend`'s lengths. A lane
                    // whose planes overflow leaves the lanes for the scalar setup (unless it is hidden).
                    small = hidden | unsafe { setup8::setup8_tail(blend, &head, &mut batch) };
                }
                for (l, &[t, i0, i1, i2]) in tris.iter().enumerate() {
                    let idx = [i0, i1, i2];
                    if small & (1 << l) == 0 {
                        self.set_up_one(t, idx, (r0, r1), out, sink);
                        continue;
                    }
                    // What `triangle` does with an unclipped triangle, from the lanes' values.
                    let [_, _, y0, _] = batch.pixel_box(l);
                    if (r0..r1).contains(&y0) {
                        out.drawn += 1;
                    }
                    if hidden & (1 << l) != 0 {
                        continue;
                    }
                    let record = out.records.len() as u32;
                    let blends = !matches!(blend, setup8::Blend::None);
                    sink.draw_small(
                        &BatchLane {
                            batch: &batch,
                            l,
                            record,
                        },
                        blends,
                    );
                    if self.records {
                        out.records.push(ShadeRecord {
                            #[cfg(test)]
                            planes: PerspectivePlanes {
                                e: batch.perspective(l),
                                ox: batch.pixel_box(l)[0],
                                oy: y0,
                            },
                            verts: idx,
                            tri: t,
                            back: batch.back & (1 << l) != 0,
                            #[cfg(test)]
                            attrs: if blends {
                                batch.attr_planes(l)
                            } else {
                                AttrPlanes::default()
                            },
                        });
                    }
                }
            }
        }
    }
}

/// The perspective planes of an unclipped triangle from its snapped edge functions: `e_i = E_i / w_i`, where
/// `E_i`, the edge function opposite vertex `i`, is its screen-space barycentric up to a common factor (the
/// doubled area). Exact integer edges, one multiply per coefficient, no division; interpolation then agrees with
/// the snapped triangle that coverage draws (a vertex's own pixel gets its attributes).
#[inline(always)]
fn snapped_planes(piece: &Piece, reordered: bool, inv_w: [f32; 3]) -> Option<PerspectivePlanes> {
    let edges = piece.opposite_edges(reordered);
    let mut e = [[0.0f32; 3]; 3];
    for i in 0..3 {
        let iw = f64::from(inv_w[i]);
        e[i] = edges[i].map(|c| (c as f64 * iw) as f32);
    }
    e.iter()
        .flatten()
        .all(|v| v.is_finite())
        .then_some(PerspectivePlanes {
            e,
            ox: piece.x0,
            oy: piece.y0,
        })
}

/// The depth plane of an unclipped triangle: `z / w` is affine in screen space, so it is the plane through the
/// snapped vertices `s` (signed doubled area `area`, nonzero) at depths `depth`, relative to pixel `(ox, oy)`.
#[inline(always)]
fn snapped_depth(
    s: &[[i64; 2]; 3],
    area: i64,
    depth: [f64; 3],
    ox: i32,
    oy: i32,
) -> Option<DepthPlane> {
    let one = f64::from(1u32 << SUBPIXEL_BITS);
    let d = |i: usize, k: usize| (s[i][k] - s[0][k]) as f64;
    let (z1, z2) = (depth[1] - depth[0], depth[2] - depth[0]);
    let inv = 1.0 / area as f64;
    // The gradient per fixed-point unit solves [d1; d2]·g = [z1; z2]; times `one` per pixel.
    let gx = (z1 * d(2, 1) - z2 * d(1, 1)) * inv;
    let gy = (z2 * d(1, 0) - z1 * d(2, 0)) * inv;
    let centre = |p: i32| f64::from(p) * one + one / 2.0;
    let z0 = depth[0] + gx * (centre(ox) - s[0][0] as f64) + gy * (centre(oy) - s[0][1] as f64);
    let [z0, dzdx, dzdy] = [z0, gx * one, gy * one].map(|v| v as f32);
    (z0.is_finite() && dzdx.is_finite() && dzdy.is_finite()).then_some(DepthPlane {
        z0,
        dzdx,
        dzdy,
    })
}

/// Sets up one triangle: its pieces that touch rows `rows` (`r0..r1`) go to `sink`, and its record (id: its
/// index in `out.records`) to `out` unless its piece was hidden. Returns the first row of the triangle's
/// pixel box (over all its pieces, not only those in `rows`) when it drew anything or was hidden; hiding
/// depends on the band, so it is decided after everything that decides whether the triangle counts.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn triangle(
    verts: &Vertices,
    attrs: Option<&Attributes<'_>>,
    keep_record: bool,
    tri: u32,
    idx: [u32; 3],
    cull: Cull,
    (width, height): (u32, u32),
    (r0, r1): (i32, i32),
    out: &mut Band,
    sink: &mut impl PieceSink,
) -> Option<i32> {
    let records = &mut out.records;
    let (v, class) = classify(verts, idx, cull)?;
    let record = records.len() as u32;
    // The planes and blend go into the record only for the tests' references.
    #[cfg_attr(not(test), allow(unused_variables))]
    let (back, planes, first_row, blend) = match class {
        Class::Unclipped { s, area, back } => {
            // The box and depth plane first: the hidden test needs only them.
            let b = PixelBox::of(&s, width, height)?;
            let depth = v.map(|v| v.depth);
            let plane = snapped_depth(&s, area, depth, b.x0, b.y0)?;
            let first_row = b.y0;
            if sink.hidden(&b, depth_floor(&b, &plane, depth)) {
                return Some(first_row);
            }
            let mut piece = Piece::in_box(s, area, b, record);
            piece.depth = plane;
            // A triangle whose planes overflow `f32` (a vertex almost on the eye plane) counts as drawn but
            // draws nothing, whether or not it is hidden: the count does not depend on the band.
            let Some(planes) = snapped_planes(&piece, area < 0, v.map(|v| v.head.inv_w)) else {
                return Some(first_row);
            };
            let blend = attrs.map(|a| a.blend(idx, back, &planes));
            sink.draw(&piece, blend.as_ref());
            (back, planes, first_row, blend)
        }
        Class::Clipped { any } => {
            let h = v.map(|v| v.pos);
            let z = h.map(|v| v.z);
            let hom = Homogeneous::new(h)?;
            let back = hom.det > 0.0;
            if back && cull == Cull::Back {
                return None;
            }
            let poly = clip::clip_triangle(h, any & CLIP_MASK, width as f32, height as f32);
            if poly.len < 3 {
                return None;
            }
            let mut s = [[0i64; 2]; MAX_POLY];
            for (dst, v) in s.iter_mut().zip(&poly.v[..poly.len]) {
                *dst = [snap(v.x / v.w), snap(v.y / v.w)];
            }
            // Every piece counts for the triangle's box (so the planes' origin and the first row do not
            // depend on the band); only those touching `rows` are kept.
            let mut all = [None; MAX_POLY];
            for k in 1..poly.len - 1 {
                all[k] = Piece::new([s[0], s[k], s[k + 1]], back, width, height, record);
            }
            let all = all.into_iter().flatten();
            let origin = all
                .clone()
                .map(|p| (p.x0, p.y0))
                .reduce(|a, b| (a.0.min(b.0), a.1.min(b.1)));
            let (ox, oy) = origin?;
            let planes = hom.planes(ox, oy)?;
            // Every piece's depth plane first: one that is not finite drops the whole triangle.
            let mut kept = [None; MAX_POLY];
            for (k, mut piece) in all.enumerate() {
                piece.depth = hom.depth(z, piece.x0, piece.y0)?;
                if piece.y0 < r1 && piece.y1 > r0 {
                    kept[k] = Some(piece);
                }
            }
            let blend = attrs.map(|a| a.blend(idx, back, &planes));
            let mut any = false;
            for piece in kept.iter().flatten() {
                sink.draw(piece, blend.as_ref());
                any = true;
            }
            if !any {
                return None;
            }
            (back, planes, oy, blend)
        }
    };
    if !keep_record {
        return Some(first_row);
    }
    records.push(ShadeRecord {
        #[cfg(test)]
        planes,
        verts: idx,
        tri,
        back,
        #[cfg(test)]
        attrs: blend.unwrap_or_default(),
    });
    Some(first_row)
}
