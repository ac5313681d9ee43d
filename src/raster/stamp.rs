//! The depth stamp (x86-64 with AVX2): a piece at most [`STAMP`](super::coverage::STAMP) pixels wide drawn a
//! row of eight or sixteen pixels at a time, branch-free, and the hidden test eight pixels at a time, each the
//! depth pass's (`depth.rs`) result bit for bit. The depth pass calls these only from its AVX2 sink, after the
//! run-time check.
//!
//! This file is `unsafe` code: the unaligned loads and stores of eight lanes, each inside the z-buffer's rows
//! bounds-checked once per piece (the other buffers have its length, asserted once per band by the depth pass).

#![allow(unsafe_code)]

#[cfg(target_arch = "x86_64")]
use std::arch::x86_64::*;

use super::band::DepthRows;
use super::coverage::{DepthPlane, Piece, PixelBox, StampEdge, StampSource};
use super::interp::AttrPlanes;

/// [`hidden`](super::depth::hidden) with AVX2: each row of the box eight lanes at a time, lanes past the box counting as hidden.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn hidden_avx2(p: &PixelBox, ys: i32, ye: i32, z_floor: f32, t: &DepthRows<'_>) -> bool {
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
pub(crate) fn stamp_avx2(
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

/// Draws `src` over rows `y_start..y_end` (inside both its box and the band) into `t`, with one or two halves
/// of eight lanes, and its attribute planes when `attrs`.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
pub(crate) fn stamp_piece<S: StampSource>(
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
/// [`AttrRow::at`](super::interp::AttrRow::at).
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
    // the band's columns anyway, and the exact covered columns would take masks and bit counts every row.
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
/// than a load, a blend and a store. The asm emits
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
    use glam::Vec3;

    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::raster::band::Scratch;
    use crate::raster::coverage::STAMP;
    use crate::raster::depth::{self, has_stamp, hidden};
    use crate::raster::setup::Band;
    use crate::raster::test_util::{give_attributes, grazing_camera, two_sided};
    use crate::raster::{bin, vertex};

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

    /// The stamp's depth pass (where the CPU has one) equals the span-by-span pass bit for bit — depths, record
    /// ids, blended normals or colours, and columns — on meshes of small triangles in overlapping layers:
    /// seen from outside, from inside across the near plane, and cut by the image's right and bottom edges
    /// (stamp lanes past the image, the last row's padding).
    #[test]
    fn stamped_depth_pass_equals_the_span_pass() {
        let torus = two_sided("torus", 41, 97);
        let sphere = two_sided("sphere", 33, 71);
        let outside = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
        let grazing = grazing_camera();
        // Looking past the torus's centre so it runs off the right and bottom edges.
        let off_centre = Camera {
            eye: Vec3::new(0.0, 0.4, 2.2),
            target: Vec3::new(-0.6, 0.5, 0.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y_deg: 50.0 },
            near: 0.05,
            far: 10.0,
        };
        let (mut stamped, mut two_halves, mut pieces) = (0usize, 0usize, 0usize);
        for (what, mesh, camera, (w, h), colors) in [
            ("torus", &torus, &outside, (203u32, 157u32)),
            ("inside a sphere", &sphere, &grazing, (131, 97)),
            ("torus off the edges", &torus, &off_centre, (181, 123)),
        ]
        .into_iter()
        .flat_map(|scene| [(scene, false), (scene, true)])
        .map(|((what, mesh, camera, size), colors)| (what, mesh, camera, size, colors))
        {
            let verts = vertex::project_mesh(mesh, camera, w, h, crate::raster::Lanes::cpu());
            let mut g = bin::bin_frame(
                verts,
                &mesh.indices,
                bin::Cull::None,
                w,
                h,
                16,
                crate::raster::Lanes::cpu(),
            );
            give_attributes(&mut g, mesh, colors, true);
            let k = g.attr_components();
            let wu = w as usize;
            let mut covered = 0;
            for b in 0..(h as usize).div_ceil(16) {
                let rows = 16.min(h as usize - 16 * b);
                let y0 = (16 * b) as i32;
                let mut pieces_here = Vec::new();
                g.setup_band(b, &mut Band::default(), &mut pieces_here);
                // Half the pieces without normal planes: the stamp without normals too.
                for (p, n) in pieces_here.iter_mut().step_by(2) {
                    *n = None;
                    p.record |= 1 << 31; // marks them; ids are compared, not looked up
                }
                let mut spans = Scratch::new(wu, rows);
                depth::spans_only(&pieces_here, spans.depth_rows(y0, k, true).0);
                let mut st = Scratch::new(wu, rows);
                depth::depth_pass(&pieces_here, st.depth_rows(y0, k, true).0);
                pieces += pieces_here.len();
                for (p, _) in &pieces_here {
                    if p.stamp_edges(p.y0.max(y0), p.y1.min(y0 + rows as i32))
                        .is_some()
                    {
                        stamped += 1;
                        two_halves += usize::from(p.x1 - p.x0 > 8);
                    }
                }
                assert_eq!(st.columns, spans.columns, "{what}, band {b}");
                for (i, (za, zb)) in st.z.iter().zip(&spans.z).enumerate() {
                    assert_eq!(za.to_bits(), zb.to_bits(), "{what}, band {b}, pixel {i}");
                    if *zb < FAR {
                        assert_eq!(st.id[i], spans.id[i], "{what}, band {b}, pixel {i}");
                        let normal = |s: &Scratch| {
                            s.n.iter()
                                .filter(|n| !n.is_empty())
                                .map(|n| n[i].to_bits())
                                .collect::<Vec<_>>()
                        };
                        assert_eq!(normal(&st), normal(&spans), "{what}, band {b}, pixel {i}");
                        covered += 1;
                    }
                }
            }
            assert!(
                covered > 5000,
                "{what} ({colors}): only {covered} pixels covered"
            );
        }
        if depth::has_stamp() {
            assert!(
                stamped * 2 > pieces,
                "only {stamped} of {pieces} pieces stamped"
            );
            assert!(
                two_halves > 100,
                "only {two_halves} pieces stamped in two halves"
            );
        }
    }
}
