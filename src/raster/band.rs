//! A band's buffers: the z-buffer, record ids and blended attributes the depth pass writes and the resolve
//! reads ([`Scratch`]), seen by the depth pass as [`DepthRows`]; and each thread's scratch kept from frame to
//! frame ([`with_scratch`]).
//!
//! Rows are padded ([`PITCH_PAD`]) and the buffers followed by [`STAMP`] values, so that a stamp's or a lane
//! group's last lanes stay inside them. A pixel is covered exactly when its depth is below [`FAR`]; only the
//! z-buffer is cleared, and only within the columns the last band touched.

use std::cell::RefCell;

use super::coverage::STAMP;
use super::setup::Band;

/// Padding columns after each row of the band buffers. Without them a 1024-pixel row is exactly 4 KiB, so the
/// same pixel of consecutive rows shares its address's low 12 bits, and x86 cores stall a load behind an
/// unrelated store to such an address ("4K aliasing"): a stamp stores a row and loads the next. With 32
/// columns (128 bytes) consecutive rows sit at different offsets.
pub(crate) const PITCH_PAD: usize = 32;

/// The far value the z-buffer is cleared to (glam's directx depth: far plane at 1).
pub(crate) const FAR: f32 = 1.0;

/// Per-band scratch: z-buffer, record ids and the band's columns (holding every covered pixel). A pixel is
/// covered exactly when its depth is below [`FAR`] (the test is *less*), so only the z-buffer is cleared, and
/// only within the columns the last band touched; ids are read only where the z-buffer was written, and
/// nothing outside the columns is read at all.
pub(crate) struct Scratch {
    pub(crate) z: Vec<f32>,
    pub(crate) id: Vec<u32>,
    /// Blended attributes per pixel (normals x, y, z, or colours r, g, b and their divisor, apart), laid out as
    /// `z`: empty unless the frame interpolates attribute planes, sized on first use. Read only where the
    /// z-buffer was written.
    pub(crate) n: [Vec<f32>; 4],
    /// The columns `lo..hi` every covered pixel of the band lies in (`lo >= hi`: none): the union of the
    /// boxes of the pieces drawn. One range for the whole band, not one per row: a row's would be noted by every
    /// row of every stamp, and the resolve tests every pixel's depth inside the range anyway.
    pub(crate) columns: (u32, u32),
    /// Rows in the band.
    pub(crate) rows: usize,
    pub(crate) width: usize,
    /// Distance between rows in the buffers: `width` + [`PITCH_PAD`].
    pub(crate) pitch: usize,
    /// The band's own pieces and shade records.
    pub(crate) band: Band,
    /// Faceted: each record's colour, by record id.
    pub(crate) flat: Vec<[f32; 3]>,
    /// The band's output already holds the background everywhere (a new image, filled in parallel), so the
    /// resolve writes only inside the band's columns.
    pub(crate) prefilled: bool,
}

impl Scratch {
    /// Scratch for bands of `rows` rows of `width` pixels.
    pub(crate) fn new(width: usize, rows: usize) -> Scratch {
        let pitch = width + PITCH_PAD;
        Scratch {
            z: vec![FAR; pitch * rows + STAMP as usize],
            id: vec![0; pitch * rows + STAMP as usize],
            n: [Vec::new(), Vec::new(), Vec::new(), Vec::new()],
            columns: (u32::MAX, 0),
            rows,
            width,
            pitch,
            band: Band::default(),
            flat: Vec::new(),
            prefilled: false,
        }
    }

    /// Readies the scratch for a band of `rows` rows (at most the rows it was made for): the z-buffer back to
    /// [`FAR`] where the previous band wrote it, its columns empty.
    pub(crate) fn clear(&mut self, rows: usize) {
        let w = self.pitch;
        let (lo, hi) = self.columns;
        if lo < hi {
            for r in 0..self.rows {
                self.z[r * w + lo as usize..r * w + hi as usize].fill(FAR);
            }
        }
        self.columns = (u32::MAX, 0);
        // A band's row count only differs for the image's last band; rows added back are at `FAR` already.
        self.z.resize(w * rows + STAMP as usize, FAR);
        self.id.resize(w * rows + STAMP as usize, 0);
        for n in self.n.iter_mut().filter(|n| !n.is_empty()) {
            n.resize(w * rows + STAMP as usize, 0.0);
        }
        self.rows = rows;
    }

    /// The buffers the depth pass of the band starting at row `y0` writes (the first `components` attribute
    /// buffers too, record ids only when `ids`), and the band's records.
    pub(crate) fn depth_rows(
        &mut self,
        y0: i32,
        components: usize,
        ids: bool,
    ) -> (DepthRows<'_>, &mut Band) {
        let len = self.z.len();
        for buf in self.n.iter_mut().take(components) {
            if buf.len() != len {
                *buf = vec![0.0; len];
            }
        }
        let mut n = self.n.each_mut().map(|buf| &mut buf[..]);
        for unused in &mut n[components..] {
            *unused = &mut [];
        }
        let rows = DepthRows {
            z: &mut self.z,
            id: &mut self.id,
            ids,
            n,
            components,
            columns: &mut self.columns,
            rows: self.rows,
            pitch: self.pitch,
            y0,
        };
        (rows, &mut self.band)
    }
}

thread_local! {
    /// Each thread's band scratch, kept from frame to frame: a frame then allocates (and page-faults) none of
    /// its z-buffer, id and attribute buffers, pieces or records. Holds about `8 · (width + PITCH_PAD) ·
    /// BAND_ROWS` bytes (24 once a frame has blended colours) plus the largest band's records per thread.
    static SCRATCH: RefCell<Option<Scratch>> = const { RefCell::new(None) };
}

/// Runs `f` on this thread's [`Scratch`] for bands of `rows` rows of `width` pixels, cleared for a band of
/// `rows` rows (a fresh scratch if the thread's is in use, which only a re-entrant call could cause).
pub(crate) fn with_scratch<R>(width: usize, rows: usize, f: impl FnOnce(&mut Scratch) -> R) -> R {
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut slot) => {
            let s = match &mut *slot {
                Some(s) if s.width == width => s,
                other => other.insert(Scratch::new(width, rows)),
            };
            s.clear(rows);
            f(s)
        }
        Err(_) => f(&mut Scratch::new(width, rows)),
    })
}

/// The z-buffer, record ids and column range one band's depth pass writes.
pub(crate) struct DepthRows<'a> {
    /// Depths, a row every `pitch` values, followed by [`STAMP`] values of padding.
    pub z: &'a mut [f32],
    /// Record ids, laid out as `z`; written only when `ids` (a frame whose resolve reads only the normals has
    /// no records to name).
    pub id: &'a mut [u32],
    /// Whether the pass writes record ids.
    pub ids: bool,
    /// The winning piece's blended attributes per pixel, one buffer per component laid out as `z`, written
    /// for pieces drawn with [`AttrPlanes`](super::interp::AttrPlanes): the first `components` (3 for normals, 4 for colours), the
    /// others empty.
    pub n: [&'a mut [f32]; 4],
    /// How many of `n` the pass writes.
    pub components: usize,
    /// The columns `lo..hi` every covered pixel of the band lies in (`lo >= hi`: none).
    pub columns: &'a mut (u32, u32),
    /// Rows in the band.
    pub rows: usize,
    /// Distance between rows: the image width and some padding columns ([`PITCH_PAD`]).
    pub pitch: usize,
    /// The band's first row.
    pub y0: i32,
}

impl DepthRows<'_> {
    /// The rows `ys..ye` of a box's rows `y0..y1` inside the band, or `None` when there are none.
    #[inline(always)]
    pub(crate) fn band_rows(&self, y0: i32, y1: i32) -> Option<(i32, i32)> {
        let end = self.y0 + self.rows as i32;
        let (ys, ye) = (y0.max(self.y0), y1.min(end));
        (ys < ye).then_some((ys, ye))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::Vec3;

    use crate::camera::{Camera, Projection};
    use crate::raster::draw::setup_and_depth;
    use crate::raster::test_util::two_sided;
    use crate::raster::{bin, vertex};

    /// The depth pass of every band, in a scrambled order through one reused [`Scratch`] (the short last band
    /// first, so the buffers shrink and grow back), equals the pass with a fresh scratch per band: the partial
    /// clearing (only within the last band's columns) leaves nothing behind, and every covered pixel lies
    /// inside its band's columns.
    #[test]
    fn reused_scratch_equals_fresh_scratch() {
        let mesh = two_sided("torus", 19, 29); // overlapping layers in the depth test
        let camera = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
        let (w, h, rows) = (61u32, 53u32, 8usize); // a last band of 5 rows
        let verts = vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
        let g = bin::bin_frame(
            verts,
            &mesh.indices,
            bin::Cull::None,
            w,
            h,
            rows as u32,
            crate::raster::Lanes::cpu(),
        );
        let wu = w as usize;
        let bands = (h as usize).div_ceil(rows);
        let band_rows = |b: usize| rows.min(h as usize - b * rows);
        let fresh: Vec<(Vec<f32>, Vec<u32>)> = (0..bands)
            .map(|b| {
                let mut s = Scratch::new(wu, band_rows(b));
                setup_and_depth(&mut s, &g, b, (b * rows) as i32);
                (s.z, s.id)
            })
            .collect();
        let covered: usize = fresh
            .iter()
            .map(|(z, _)| z.iter().filter(|&&z| z < FAR).count())
            .sum();
        assert!(covered > 1000, "only {covered} pixels covered");
        let mut s = Scratch::new(wu, rows);
        let order = [bands - 1, 0, 3, 1, bands - 1, 2, 5, 4, 6, 0];
        for b in order {
            s.clear(band_rows(b));
            setup_and_depth(&mut s, &g, b, (b * rows) as i32);
            let (z, id) = &fresh[b];
            assert_eq!(s.z.len(), z.len(), "band {b}");
            for (i, (&za, &zb)) in s.z.iter().zip(z).enumerate() {
                assert_eq!(za.to_bits(), zb.to_bits(), "band {b} pixel {i}");
                if zb < FAR {
                    assert_eq!(s.id[i], id[i], "band {b} pixel {i}");
                    let (lo, hi) = s.columns;
                    let x = (i % s.pitch) as u32;
                    assert!(lo <= x && x < hi, "band {b} pixel {i} outside {lo}..{hi}");
                }
            }
        }
    }
}
