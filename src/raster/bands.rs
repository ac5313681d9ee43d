//! Binning and the per-band passes: depth (deferred: depth + record id), then resolve (shade each covered pixel
//! once) and write. Bands run in parallel; within a band pieces are drawn in input order, and every value is a
//! function of the pixel and the triangle only, so the image does not depend on the thread count.

use glam::{Vec3, Vec4};
use rayon::prelude::*;

use super::coverage::Piece;
use super::fragment::{Faceted, FrameShading, Gouraud, Mode, Phong, SurfaceShader, unit4};
use super::setup::{Geometry, PieceKey};
use super::{NO_TRIANGLE, Shading, sanitize};

/// The far value the z-buffer is cleared to (glam's directx depth: far plane at 1).
const FAR: f32 = 1.0;

/// Piece keys per band of `rows` rows, in input order (compressed rows: band `b` owns
/// `items[start[b]..start[b + 1]]`).
pub(crate) struct Bins {
    rows: u32,
    start: Vec<u32>,
    items: Vec<PieceKey>,
}

impl Bins {
    /// Bins the pieces of `g` (an image `height` rows tall) into bands of `rows` rows.
    pub(crate) fn new(g: &Geometry, height: u32, rows: u32) -> Bins {
        let rows = rows.max(1);
        let bands = height.div_ceil(rows) as usize;
        let span = |p: &Piece| (p.y0 as u32 / rows) as usize..=((p.y1 as u32 - 1) / rows) as usize;
        let mut start = vec![0u32; bands + 1];
        for chunk in &g.chunks {
            for p in &chunk.pieces {
                for b in span(p) {
                    start[b + 1] += 1;
                }
            }
        }
        for b in 0..bands {
            start[b + 1] += start[b];
        }
        let mut fill = start.clone();
        let mut items = vec![0; start[bands] as usize];
        for (c, chunk) in g.chunks.iter().enumerate() {
            for (i, p) in chunk.pieces.iter().enumerate() {
                for b in span(p) {
                    items[fill[b] as usize] = ((c as u64) << 32) | i as u64;
                    fill[b] += 1;
                }
            }
        }
        Bins { rows, start, items }
    }

    fn band(&self, b: usize) -> &[PieceKey] {
        &self.items[self.start[b] as usize..self.start[b + 1] as usize]
    }
}

/// Per-band scratch: z-buffer and record ids. A pixel is covered exactly when its depth is below [`FAR`]
/// (the test is *less*), so only the z-buffer is cleared; ids are read only where it was written.
struct Scratch {
    z: Vec<f32>,
    id: Vec<u32>,
    /// Phong: one row's covered pixels, shaded four at a time once the row is walked.
    row: RowBuffer,
}

impl Scratch {
    fn new(len: usize) -> Scratch {
        Scratch {
            z: vec![FAR; len],
            id: vec![0; len],
            row: RowBuffer::default(),
        }
    }

    fn clear(&mut self, len: usize) {
        self.z.clear();
        self.z.resize(len, FAR);
        self.id.resize(len, 0);
    }
}

/// Depth pass of one band starting at row `y0`: the nearest piece's record per pixel.
fn depth_pass(g: &Geometry, items: &[PieceKey], y0: i32, width: usize, s: &mut Scratch) {
    let y1 = y0 + (s.z.len() / width) as i32;
    for &key in items {
        let p = g.piece(key);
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
                if z < *zb {
                    *zb = z;
                    *id = p.record;
                }
                k += 1.0;
            }
        });
    }
}

/// Writes a band: every covered pixel shaded once by `mode`, run by run, `background` elsewhere; returns the
/// covered count. A run is a maximal stretch of one row showing one record; rows are never split between bands,
/// so runs (and hence the output) do not depend on the banding.
fn resolve<M: Mode>(
    s: &Scratch,
    g: &Geometry,
    width: usize,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    mode: &M,
) -> u64 {
    let mut count = 0;
    let rows = out
        .chunks_mut(width)
        .zip(s.z.chunks(width).zip(s.id.chunks(width)));
    for (r, (orow, (zrow, irow))) in rows.enumerate() {
        let y = y0 + r as i32;
        for_each_run(zrow, irow, orow, background, |id, start, end, orow| {
            let run = mode.begin(g.record(id), y);
            for (px, o) in orow[start..end].iter_mut().enumerate() {
                *o = sanitize(mode.color(&run, (start + px) as i32)).to_array();
            }
            count += (end - start) as u64;
        });
    }
    count
}

/// Splits one row into runs: every pixel no triangle covers gets `background` in `orow`, and
/// `run(id, start, end, orow)` is called for every maximal stretch `start..end` of covered pixels showing
/// record `id`.
#[inline(always)]
fn for_each_run(
    zrow: &[f32],
    irow: &[u32],
    orow: &mut [[f32; 3]],
    background: [f32; 3],
    mut run: impl FnMut(u32, usize, usize, &mut [[f32; 3]]),
) {
    let width = zrow.len();
    let mut x = 0;
    while x < width {
        if zrow[x] >= FAR {
            orow[x] = background;
            x += 1;
            continue;
        }
        let id = irow[x];
        let start = x;
        x += 1;
        while x < width && zrow[x] < FAR && irow[x] == id {
            x += 1;
        }
        run(id, start, x, orow);
    }
}

/// A row's covered pixels for Phong, structure-of-arrays: columns, points and blended normals (x, y, z apart;
/// normalised four at a time just before lighting).
#[derive(Default)]
struct RowBuffer {
    x: Vec<u32>,
    p: [Vec<f32>; 3],
    n: [Vec<f32>; 3],
}

impl RowBuffer {
    fn clear(&mut self) {
        self.x.clear();
        self.p.iter_mut().chain(&mut self.n).for_each(Vec::clear);
    }

    #[inline(always)]
    fn push(&mut self, x: usize, p: Vec3, n: Vec3) {
        self.x.push(x as u32);
        for k in 0..3 {
            self.p[k].push(p[k]);
            self.n[k].push(n[k]);
        }
    }

    /// Pads points and normals to a multiple of 4 with copies of the last pixel (whose colours are dropped).
    fn pad(&mut self) {
        for v in self.p.iter_mut().chain(&mut self.n) {
            if let Some(&last) = v.last() {
                v.resize(v.len().next_multiple_of(4), last);
            }
        }
    }
}

/// [`resolve`] for Phong: each row's runs are walked first, collecting every covered pixel's surface point
/// and normal, then the row is lit four pixels at a time ([`SurfaceShader::shade4`], whose lanes equal
/// `shade`; a row's last group is padded with copies of its last pixel). The colours are those `resolve`
/// with [`Phong`] gives, bit for bit when `shade4` is exact per lane.
fn resolve_phong<S: SurfaceShader>(
    s: &mut Scratch,
    g: &Geometry,
    width: usize,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    mode: &Phong<'_, '_, S>,
) -> u64 {
    let mut count = 0;
    let Scratch { z, id, row } = s;
    let rows = out
        .chunks_mut(width)
        .zip(z.chunks(width).zip(id.chunks(width)));
    for (r, (orow, (zrow, irow))) in rows.enumerate() {
        let y = y0 + r as i32;
        row.clear();
        for_each_run(zrow, irow, orow, background, |id, start, end, _| {
            let run = mode.begin(g.record(id), y);
            for px in start..end {
                let (p, n) = mode.surface(&run, px as i32);
                row.push(px, p, n);
            }
        });
        count += row.x.len() as u64;
        row.pad();
        for (g, xs) in row.x.chunks(4).enumerate() {
            let at = |v: &Vec<f32>| Vec4::from_slice(&v[4 * g..4 * g + 4]);
            let [r, gr, b] = mode
                .shader()
                .shade4(row.p.each_ref().map(at), unit4(row.n.each_ref().map(at)))
                .map(|v| v.to_array());
            for (i, &px) in xs.iter().enumerate() {
                orow[px as usize] = sanitize(Vec3::new(r[i], gr[i], b[i])).to_array();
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
    pixels
        .par_chunks_mut(band_len)
        .enumerate()
        .map_init(
            || Scratch::new(band_len),
            |s, (b, out)| {
                s.clear(out.len());
                let y0 = (b * bins.rows as usize) as i32;
                depth_pass(g, bins.band(b), y0, w, s);
                match shading.mode() {
                    Shading::Faceted => resolve(s, g, w, y0, bg, out, &Faceted),
                    Shading::Gouraud => resolve(s, g, w, y0, bg, out, &Gouraud(shading)),
                    Shading::Phong if shading.shader().batched() => {
                        resolve_phong(s, g, w, y0, bg, out, &Phong(shading))
                    }
                    Shading::Phong => resolve(s, g, w, y0, bg, out, &Phong(shading)),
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
            depth_pass(g, bins.band(b), y0, w, s);
            for (o, (&z, &id)) in out.iter_mut().zip(s.z.iter().zip(&s.id)) {
                *o = if z < FAR {
                    g.record(id).tri
                } else {
                    NO_TRIANGLE
                };
            }
        },
    );
}

/// Adds one per piece covering each pixel into `counts` (no depth test).
pub(crate) fn count_bands(g: &Geometry, bins: &Bins, width: u32, counts: &mut [u32]) {
    let w = width as usize;
    let band_len = w * bins.rows as usize;
    counts
        .par_chunks_mut(band_len)
        .enumerate()
        .for_each(|(b, out)| {
            let y0 = (b * bins.rows as usize) as i32;
            let y1 = y0 + (out.len() / w) as i32;
            for &key in bins.band(b) {
                g.piece(key).for_each_span(y0, y1, |y, xs, xe| {
                    let row = (y - y0) as usize * w;
                    for c in &mut out[row + xs as usize..row + xe as usize] {
                        *c += 1;
                    }
                });
            }
        });
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::mesh::Mesh;
    use crate::profile::Shape;
    use crate::raster::{setup, vertex};
    use crate::revolve::{RevolveOptions, revolve};
    use crate::shade::{Light, LightKind, Lighting, Material, PreparedLighting, Viewer};

    /// Every band resolved pixel by pixel ([`resolve`] with [`Phong`]) and row-batched ([`resolve_phong`]).
    fn both_ways<S: SurfaceShader>(
        mesh: &Mesh,
        camera: &Camera,
        shader: &S,
    ) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, u64) {
        let (w, h) = (97u32, 83u32); // not multiples of 4 or of the band height
        let verts = vertex::project_mesh(mesh, camera, w, h);
        let g = setup::setup(&verts, &mesh.indices, setup::Cull::None, w, h);
        let bins = Bins::new(&g, h, 8);
        let shading = FrameShading::new(mesh, shader, Shading::Phong);
        let wu = w as usize;
        let band_len = wu * 8;
        let bg = [0.25, 0.5, 0.75];
        let (mut a, mut b) = (
            vec![[0.0; 3]; wu * h as usize],
            vec![[1.0; 3]; wu * h as usize],
        );
        let mut s = Scratch::new(band_len);
        let mut covered = 0;
        for (band, (oa, ob)) in a
            .chunks_mut(band_len)
            .zip(b.chunks_mut(band_len))
            .enumerate()
        {
            s.clear(oa.len());
            let y0 = (band * 8) as i32;
            depth_pass(&g, bins.band(band), y0, wu, &mut s);
            let ca = resolve(&s, &g, wu, y0, bg, oa, &Phong(&shading));
            let cb = resolve_phong(&mut s, &g, wu, y0, bg, ob, &Phong(&shading));
            assert_eq!(ca, cb);
            covered += ca;
        }
        (a, b, covered)
    }

    #[test]
    fn row_batched_phong_equals_pixel_by_pixel() {
        let profile = Shape::parse("sphere").unwrap().profile(17);
        let mut mesh = revolve(&profile, &RevolveOptions::default().with_segments(23))
            .unwrap()
            .0;
        mesh.closed = false; // two-sided: back faces too
        let camera = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 40.0 });
        let light = |kind| Light {
            kind,
            color: Vec3::new(1.0, 0.9, 0.8),
        };
        let distant = Lighting {
            material: Material::default(),
            ambient: Vec3::splat(0.1),
            lights: vec![
                light(LightKind::Directional {
                    direction: Vec3::new(0.6, 0.8, 0.5).normalize(),
                }),
                light(LightKind::Directional {
                    direction: Vec3::new(-0.7, 0.1, 0.7).normalize(),
                }),
            ],
            viewer: Viewer::Distant(camera.toward_eye()),
        };
        let mut local = distant.clone();
        local.viewer = Viewer::Local(camera.eye);
        local.lights.push(light(LightKind::Point {
            position: Vec3::new(2.0, 3.0, 2.5),
            attenuation: [1.0, 0.0, 0.02],
        }));
        for lighting in [&distant, &local] {
            let prepared = PreparedLighting::new(lighting);
            for (a, b, covered) in [
                both_ways(&mesh, &camera, &prepared),
                both_ways(&mesh, &camera, lighting),
            ] {
                assert!(covered > 2000, "only {covered} pixels covered");
                for (i, (pa, pb)) in a.iter().zip(&b).enumerate() {
                    assert_eq!(pa.map(f32::to_bits), pb.map(f32::to_bits), "pixel {i}");
                }
            }
        }
    }
}
