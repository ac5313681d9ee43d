//! The band driver: for every band, in parallel ([`par_bands`]), setup of the band's own triangles into the
//! depth pass, then the resolve kernel the plan chose, written into the image ([`render_bands`]); and the
//! depth pass alone ([`visibility_bands`]) and the coverage alone ([`count_bands`]) for the test entry points.
//! Within a band pieces are drawn in input order and every value is a function of the pixel and the
//! triangle only, so the image depends neither on the thread count nor on the band height.

use glam::Vec3;
use rayon::prelude::*;

use super::band::{FAR, Scratch, with_scratch};
use super::bin::Geometry;
use super::coverage::Piece;
use super::depth::{self, SinkPass};
use super::fragment::FrameShading;
use super::pixel::NO_TRIANGLE;
use super::plan::Resolve;
use super::resolve::{resolve_colors, resolve_faceted, resolve_normals, resolve_surface};
use super::schedule::par_bands;
use super::setup::{Band, PieceSink};
use super::shader::SurfaceShader;
use super::width::Lanes;

/// Setup and depth pass of band `b` starting at row `y0`: setup hands each piece to the depth pass
/// (`depth.rs`) as it is made, which draws it (the nearest piece's record per pixel, and the band's covered
/// columns) or finds it hidden.
pub(crate) fn setup_and_depth(s: &mut Scratch, g: &Geometry, b: usize, y0: i32) {
    let (rows, band) = s.depth_rows(y0, g.attr_components(), g.has_records());
    depth::with_sink(rows, BandSetup { g, b, band }, g.avx2());
}

/// The setup of band `b` into `band`, driving a depth sink ([`depth::with_sink`]).
pub(crate) struct BandSetup<'s, 'g, 'i> {
    pub(crate) g: &'s Geometry<'i>,
    pub(crate) b: usize,
    pub(crate) band: &'g mut Band,
}

impl SinkPass for BandSetup<'_, '_, '_> {
    type Out = ();
    #[inline(always)]
    fn run<K: PieceSink>(self, sink: &mut K) {
        self.g.setup_band(self.b, self.band, sink);
    }
}

/// Setup, depth and resolve for every band, writing every pixel of `pixels` (or, when `prefilled` says they
/// hold `background` already, every pixel inside the bands' columns); returns the number of shaded pixels and
/// of drawn triangles.
#[allow(clippy::too_many_arguments)]
pub(crate) fn render_bands<S: SurfaceShader>(
    g: &Geometry,
    shading: &FrameShading<'_, S>,
    kernel: Resolve,
    lanes: Lanes,
    width: u32,
    background: Vec3,
    prefilled: bool,
    pixels: &mut [[f32; 3]],
) -> (u64, usize) {
    let bg = background.to_array();
    let w = width as usize;
    let rows = g.band_rows as usize;
    par_bands(
        pixels,
        w * rows,
        |b| g.band_len(b),
        |b, out| {
            with_scratch(w, out.len() / w, |s| {
                let y0 = (b * rows) as i32;
                setup_and_depth(s, g, b, y0);
                s.prefilled = prefilled;
                // The plan's kernel at the plan's width: nothing here looks at the data to decide.
                let shaded = match kernel {
                    Resolve::FacetedTable => resolve_faceted(s, bg, out, shading),
                    Resolve::GouraudPlanes => resolve_colors(s, bg, out, lanes),
                    Resolve::PhongNormals => resolve_normals(s, bg, out, shading.shader(), lanes),
                    Resolve::PhongSurface => resolve_surface(
                        s,
                        y0,
                        bg,
                        out,
                        shading.shader(),
                        shading.unproject(),
                        lanes,
                    ),
                };
                (shaded, s.band.drawn)
            })
        },
    )
}

/// The mesh triangle visible per pixel (the depth pass alone), into `ids`.
pub(crate) fn visibility_bands(g: &Geometry, width: u32, ids: &mut [u32]) {
    let w = width as usize;
    let rows = g.band_rows as usize;
    ids.par_chunks_mut(w * rows)
        .enumerate()
        .for_each(|(b, out)| {
            with_scratch(w, out.len() / w, |s| {
                setup_and_depth(s, g, b, (b * rows) as i32);
                for (r, orow) in out.chunks_mut(w).enumerate() {
                    let at = r * s.pitch;
                    let (zrow, irow) = (&s.z[at..at + w], &s.id[at..at + w]);
                    for (o, (&z, &id)) in orow.iter_mut().zip(zrow.iter().zip(irow)) {
                        *o = if z < FAR {
                            s.band.record(id).tri
                        } else {
                            NO_TRIANGLE
                        };
                    }
                }
            })
        });
}

/// Adds one per piece covering each pixel into `counts` (no depth test).
pub(crate) fn count_bands(g: &Geometry, width: u32, counts: &mut [u32]) {
    let w = width as usize;
    let rows = g.band_rows as usize;
    counts
        .par_chunks_mut(w * rows)
        .enumerate()
        .for_each(|(b, out)| {
            let y0 = (b * rows) as i32;
            let y1 = y0 + (out.len() / w) as i32;
            let mut pieces: Vec<Piece> = Vec::new();
            g.setup_band(b, &mut Band::default(), &mut pieces);
            for p in &pieces {
                p.for_each_span(y0, y1, |y, xs, xe| {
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
    use crate::raster::shading::Shading;
    use crate::raster::test_util::{
        closed_torus, distant_lighting, grazing_camera, test_kernel, two_sided,
    };
    use crate::raster::{bin, vertex};
    use crate::shade::PreparedLighting;

    /// `mesh` through `camera` at 61×53 with bands of `rows` rows: pixels, shaded pixels, drawn triangles.
    fn render_rows(
        mesh: &Mesh,
        camera: &Camera,
        mode: Shading,
        rows: u32,
    ) -> (Vec<[f32; 3]>, (u64, usize)) {
        let (w, h) = (61u32, 53u32);
        let verts = vertex::project_mesh(mesh, camera, w, h, crate::raster::Lanes::cpu());
        let cull = if mesh.closed {
            bin::Cull::Back
        } else {
            bin::Cull::None
        };
        let mut g = bin::bin_frame(
            verts,
            &mesh.indices,
            cull,
            w,
            h,
            rows,
            crate::raster::Lanes::cpu(),
        );
        let prepared = PreparedLighting::new(&distant_lighting(camera));
        let shading = FrameShading::for_geometry(mesh, &prepared, mode, &mut g);
        let mut px = vec![[f32::NAN; 3]; (w * h) as usize];
        let (k, l) = test_kernel(&g, &shading);
        let counts = render_bands(&g, &shading, k, l, w, Vec3::splat(0.1), false, &mut px);
        (px, counts)
    }

    /// The image and the counts do not depend on the band height: each band sets up its own triangles, a
    /// triangle spanning several bands identically in each, a clipped one (listed under every band) too, and
    /// every drawn triangle is counted in exactly one band. One band of the whole height is the reference.
    #[test]
    fn output_does_not_depend_on_the_band_height() {
        let (closed, outside) = closed_torus();
        // An eye just inside a two-sided sphere, looking along its wall: triangles cross the near plane and
        // the guard band, so clipped polygons reach across many bands.
        let grazing = grazing_camera();
        let sphere = two_sided("sphere", 17, 23);
        // A floor wholly in front of the eye plane reaching from inside the near plane to beyond the far one:
        // clipped triangles binned by their projected vertices' rows, not under every band.
        let (near, far) = (-0.02, -8.0);
        let floor = Mesh {
            positions: vec![
                [-1.0, -0.3, near],
                [1.0, -0.3, near],
                [1.5, -0.3, far],
                [-1.5, -0.3, far],
            ],
            normals: vec![[0.0, 1.0, 0.0]; 4],
            uvs: vec![],
            indices: vec![0, 1, 2, 0, 2, 3],
            closed: false,
        };
        let ahead = Camera {
            eye: Vec3::ZERO,
            target: Vec3::new(0.0, -0.1, -1.0),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y_deg: 60.0 },
            near: 0.05,
            far: 6.0,
        };
        for (what, mesh, camera) in [
            ("closed torus", &closed, &outside),
            ("open torus", &two_sided("torus", 19, 29), &outside),
            ("inside a sphere", &sphere, &grazing),
            ("floor through the near and far planes", &floor, &ahead),
        ] {
            for mode in Shading::ALL {
                let (want, want_counts) = render_rows(mesh, camera, mode, 53);
                assert!(want_counts.0 > 500, "{what} {mode}: only {want_counts:?}");
                for rows in [1, 5, 8, 32] {
                    let (got, counts) = render_rows(mesh, camera, mode, rows);
                    assert_eq!(counts, want_counts, "{what} {mode}, {rows} rows");
                    for (i, (a, b)) in got.iter().zip(&want).enumerate() {
                        let (a, b) = (a.map(f32::to_bits), b.map(f32::to_bits));
                        assert_eq!(a, b, "{what} {mode}, {rows} rows, pixel {i}");
                    }
                }
            }
        }
    }
}
