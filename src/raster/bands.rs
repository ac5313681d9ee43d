//! Binning and the per-band passes: depth (deferred: depth + record id), then resolve (shade each covered pixel
//! once) and write. Bands run in parallel; within a band pieces are drawn in input order, and every value is a
//! function of the pixel and the triangle only, so the image does not depend on the thread count.

use glam::Vec3;
use rayon::prelude::*;

use super::coverage::Piece;
use super::fragment::{FrameShading, SurfaceShader};
use super::setup::{Geometry, ShadeRecord};
use super::{NO_TRIANGLE, Shading, sanitize};

/// Record id of a pixel no piece covers.
const EMPTY: u32 = u32::MAX;

/// The far value the z-buffer is cleared to (glam's directx depth: far plane at 1).
const FAR: f32 = 1.0;

/// Piece indices per band of `rows` rows, in input order (compressed rows: band `b` owns
/// `items[start[b]..start[b + 1]]`).
pub(crate) struct Bins {
    rows: u32,
    start: Vec<u32>,
    items: Vec<u32>,
}

impl Bins {
    /// Bins `pieces` of an image `height` rows tall into bands of `rows` rows.
    pub(crate) fn new(pieces: &[Piece], height: u32, rows: u32) -> Bins {
        let rows = rows.max(1);
        let bands = height.div_ceil(rows) as usize;
        let span = |p: &Piece| (p.y0 as u32 / rows) as usize..=((p.y1 as u32 - 1) / rows) as usize;
        let mut start = vec![0u32; bands + 1];
        for p in pieces {
            for b in span(p) {
                start[b + 1] += 1;
            }
        }
        for b in 0..bands {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut items = vec![0u32; start[bands] as usize];
        for (i, p) in pieces.iter().enumerate() {
            for b in span(p) {
                items[fill[b] as usize] = i as u32;
                fill[b] += 1;
            }
        }
        Bins { rows, start, items }
    }

    fn band(&self, b: usize) -> &[u32] {
        &self.items[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

/// Per-band scratch: z-buffer and record ids.
struct Scratch {
    z: Vec<f32>,
    id: Vec<u32>,
}

impl Scratch {
    fn new(len: usize) -> Scratch {
        Scratch {
            z: vec![FAR; len],
            id: vec![EMPTY; len],
        }
    }

    fn clear(&mut self, len: usize) {
        self.z.clear();
        self.z.resize(len, FAR);
        self.id.clear();
        self.id.resize(len, EMPTY);
    }
}

/// Depth pass of one band starting at row `y0`: the nearest piece's record per pixel.
fn depth_pass(pieces: &[Piece], items: &[u32], y0: i32, width: usize, s: &mut Scratch) {
    let y1 = y0 + (s.z.len() / width) as i32;
    for &i in items {
        let p = &pieces[i as usize];
        let d = p.depth;
        p.for_each_span(y0, y1, |y, xs, xe| {
            let row = (y - y0) as usize * width;
            let zr = d.z0 + d.dzdy * (y - p.y0) as f32;
            let range = row + xs as usize..row + xe as usize;
            let zs = &mut s.z[range.clone()];
            let ids = &mut s.id[range];
            let mut k = (xs - p.x0) as f32;
            for (zb, id) in zs.iter_mut().zip(ids.iter_mut()) {
                let z = zr + d.dzdx * k;
                // Selects rather than a branch, so the loop vectorises.
                let nearer = z < *zb;
                *zb = if nearer { z } else { *zb };
                *id = if nearer { p.record } else { *id };
                k += 1.0;
            }
        });
    }
}

/// Writes a band: `f(record, x, y)` for every covered pixel, `background` elsewhere; returns the covered count.
#[inline(always)]
fn resolve<F: Fn(&ShadeRecord, i32, i32) -> Vec3>(
    ids: &[u32],
    records: &[ShadeRecord],
    width: usize,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    f: F,
) -> u64 {
    let mut count = 0;
    for (r, (orow, irow)) in out.chunks_mut(width).zip(ids.chunks(width)).enumerate() {
        let y = y0 + r as i32;
        for (x, (o, &id)) in orow.iter_mut().zip(irow).enumerate() {
            if id != EMPTY {
                *o = sanitize(f(&records[id as usize], x as i32, y)).to_array();
                count += 1;
            } else {
                *o = background;
            }
        }
    }
    count
}

/// Depth and resolve for every band, writing every pixel of `pixels`; returns the number of shaded pixels.
pub(crate) fn render_bands<S: SurfaceShader>(
    g: &Geometry,
    bins: &Bins,
    shading: &FrameShading<'_, S>,
    width: u32,
    background: Vec3,
    pixels: &mut [[f32; 3]],
) -> u64 {
    let bg = background.to_array();
    let w = width as usize;
    let band_len = w * bins.rows as usize;
    let records = &g.records[..];
    pixels
        .par_chunks_mut(band_len)
        .enumerate()
        .map_init(
            || Scratch::new(band_len),
            |s, (b, out)| {
                s.clear(out.len());
                let y0 = (b * bins.rows as usize) as i32;
                depth_pass(&g.pieces, bins.band(b), y0, w, s);
                match shading.mode() {
                    Shading::Faceted => {
                        resolve(&s.id, records, w, y0, bg, out, |r, _, _| Vec3::from(r.flat))
                    }
                    Shading::Gouraud => resolve(&s.id, records, w, y0, bg, out, |r, x, y| {
                        shading.gouraud(r.verts, r.planes.weights(x, y), r.back)
                    }),
                    Shading::Phong => resolve(&s.id, records, w, y0, bg, out, |r, x, y| {
                        shading.phong(r.verts, r.planes.weights(x, y), r.back)
                    }),
                }
            },
        )
        .sum()
}

/// The mesh triangle visible per pixel (the depth pass alone), into `ids`.
pub(crate) fn visibility_bands(g: &Geometry, bins: &Bins, width: u32, ids: &mut [u32]) {
    let w = width as usize;
    let band_len = w * bins.rows as usize;
    ids.par_chunks_mut(band_len).enumerate().for_each_init(
        || Scratch::new(band_len),
        |s, (b, out)| {
            s.clear(out.len());
            let y0 = (b * bins.rows as usize) as i32;
            depth_pass(&g.pieces, bins.band(b), y0, w, s);
            for (o, &id) in out.iter_mut().zip(&s.id) {
                *o = if id == EMPTY {
                    NO_TRIANGLE
                } else {
                    g.records[id as usize].tri
                };
            }
        },
    );
}

/// Adds one per piece covering each pixel into `counts` (no depth test).
pub(crate) fn count_bands(pieces: &[Piece], bins: &Bins, width: u32, counts: &mut [u32]) {
    let w = width as usize;
    let band_len = w * bins.rows as usize;
    counts
        .par_chunks_mut(band_len)
        .enumerate()
        .for_each(|(b, out)| {
            let y0 = (b * bins.rows as usize) as i32;
            let y1 = y0 + (out.len() / w) as i32;
            for &i in bins.band(b) {
                pieces[i as usize].for_each_span(y0, y1, |y, xs, xe| {
                    let row = (y - y0) as usize * w;
                    for c in &mut out[row + xs as usize..row + xe as usize] {
                        *c += 1;
                    }
                });
            }
        });
}
