//! The resolve kernels: every covered pixel of a band shaded exactly once, the background elsewhere, by the
//! kernel the plan chose ([`Resolve`](super::plan::Resolve)) at its width:
//!
//! - faceted ([`resolve_faceted`]): each record's colour looked up in a table lit once per band;
//! - Gouraud ([`resolve_colors`]): the depth pass's colour planes divided;
//! - Phong from normal planes ([`resolve_normals`]): renormalised and lit;
//! - Phong with a surface point ([`resolve_surface`]): the same from the normal planes, each pixel's point
//!   recovered from its depth ([`Unproject`]);
//!
//! and, in the tests, `resolve`: pixel by pixel through a `Mode`, run by run, the reference.
//!
//! The last three are each one kernel over the lane layer (`crate::wide`), generic over the lane type and run at
//! the plan's width (one, four, eight or sixteen pixels at a time; the scalar plan is the kernel at width one)
//! through its trampoline, so every width gives the same colours bit for bit by construction; outside the band's
//! columns the background is written without a look at the z-buffer.

use glam::Vec3;

use super::band::{FAR, Scratch};
use super::fragment::FrameShading;
#[cfg(test)]
use super::fragment::{Mode, Phong};
use super::interp::{Unproject, UnprojectRow};
use super::pixel::{fill_pixels, sanitize};
use super::shader::{LaneJob, LaneShader, SurfaceShader};
use super::width::Lanes;
use crate::wide::{self, F32s, Kernel, Mask, V3, normalize, splat3};

/// Writes the background into a row's pixels outside `lo..hi`, unless the image already holds it there
/// ([`Scratch::prefilled`]).
#[inline(always)]
fn fill_outside(
    orow: &mut [[f32; 3]],
    lo: usize,
    hi: usize,
    background: [f32; 3],
    prefilled: bool,
) {
    if !prefilled {
        fill_pixels(&mut orow[..lo], background);
        fill_pixels(&mut orow[hi..], background);
    }
}

/// Writes a band: every covered pixel shaded once by `mode`, run by run, `background` elsewhere; returns the
/// covered count. A run is a maximal stretch of one row showing one record; rows are never split between bands,
/// so runs (and hence the output) do not depend on the banding. The pixel-by-pixel reference of the lane
/// resolves' tests.
#[cfg(test)]
pub(crate) fn resolve<M: Mode>(
    s: &Scratch,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    mode: &M,
) -> u64 {
    let mut count = 0;
    let (w, p) = (s.width, s.pitch);
    for (r, orow) in out.chunks_mut(w).enumerate() {
        let y = y0 + r as i32;
        let (zrow, irow) = (&s.z[r * p..r * p + w], &s.id[r * p..r * p + w]);
        for_each_run(
            zrow,
            irow,
            orow,
            background,
            s.columns,
            s.prefilled,
            |id, start, end, orow| {
                let run = mode.begin(s.band.record(id), y);
                mode.write_run(&run, start, &mut orow[start..end]);
                count += (end - start) as u64;
            },
        );
    }
    count
}

/// [`resolve`] for faceted shading: each covered pixel takes its record's colour from a table, with no runs to
/// find. Every record of the band is lit first, four at a time ([`FrameShading::flat_colors`]); the hidden test
/// has already dropped most triangles that would show nowhere. Lighting depends only on the triangle, so the
/// output does not depend on the banding.
pub(crate) fn resolve_faceted<S: SurfaceShader>(
    s: &mut Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shading: &FrameShading<'_, S>,
) -> u64 {
    let mut count = 0;
    let (w, p) = (s.width, s.pitch);
    let Scratch {
        z,
        id,
        columns,
        band,
        flat,
        prefilled,
        ..
    } = s;
    shading.flat_colors(&band.records, flat);
    for (r, orow) in out.chunks_mut(w).enumerate() {
        let (lo, hi) = match *columns {
            (lo, hi) if lo < hi => (lo as usize, hi as usize),
            _ => (0, 0),
        };
        fill_outside(orow, lo, hi, background, *prefilled);
        let (zrow, irow) = (&z[r * p + lo..r * p + hi], &id[r * p + lo..r * p + hi]);
        for ((o, &z), &id) in orow[lo..hi].iter_mut().zip(zrow).zip(irow) {
            let covered = z < FAR;
            count += u64::from(covered);
            *o = if covered {
                flat[id as usize]
            } else {
                background
            };
        }
    }
    count
}

/// Splits one row into runs: every pixel no triangle covers gets `background` in `orow`, and
/// `run(id, start, end, orow)` is called for every maximal stretch `start..end` of covered pixels showing
/// record `id`. Covered pixels lie in `columns` (`lo..hi`, the band's); outside them the row is filled
/// without a look at the z-buffer.
#[cfg(test)]
#[inline(always)]
fn for_each_run(
    zrow: &[f32],
    irow: &[u32],
    orow: &mut [[f32; 3]],
    background: [f32; 3],
    (lo, hi): (u32, u32),
    prefilled: bool,
    mut run: impl FnMut(u32, usize, usize, &mut [[f32; 3]]),
) {
    let (lo, hi) = if lo < hi {
        (lo as usize, hi as usize)
    } else {
        (0, 0)
    };
    fill_outside(orow, lo, hi, background, prefilled);
    let mut x = lo;
    while x < hi {
        if zrow[x] >= FAR {
            orow[x] = background;
            x += 1;
            continue;
        }
        let id = irow[x];
        let start = x;
        x += 1;
        while x < hi && zrow[x] < FAR && irow[x] == id {
            x += 1;
        }
        run(id, start, x, orow);
    }
}

/// The Phong resolve with a shader that needs the surface point: as [`resolve_normals`], a group of pixels at a
/// time from the depth pass's normals, each pixel's point recovered from its depth ([`Unproject`]: where its
/// ray meets the visible triangle's plane). One kernel at the plan's width, lighting through the shader's
/// [`SurfaceShader::with_lanes`].
pub(crate) fn resolve_surface<S: SurfaceShader>(
    s: &Scratch,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shader: &S,
    unproject: &Unproject,
    lanes: Lanes,
) -> u64 {
    wide::run(
        lanes.wide(),
        Surface {
            s,
            y0,
            background,
            out,
            shader,
            unproject,
        },
    )
}

/// The kernel of [`resolve_surface`].
struct Surface<'a, S> {
    s: &'a Scratch,
    y0: i32,
    background: [f32; 3],
    out: &'a mut [[f32; 3]],
    shader: &'a S,
    unproject: &'a Unproject,
}

impl<S: SurfaceShader> Kernel for Surface<'_, S> {
    type Output = u64;

    #[inline(always)]
    fn run<L: F32s>(self) -> u64 {
        let shader = self.shader;
        shader.with_lanes::<L, _>(self)
    }
}

impl<L: F32s, S: SurfaceShader> LaneJob<L> for Surface<'_, S> {
    type Output = u64;

    #[inline(always)]
    fn with<K: LaneShader<L>>(self, shader: &K) -> u64 {
        let finite = shader.always_finite();
        let lit = LitAt {
            shader,
            unproject: self.unproject,
            y0: self.y0,
        };
        resolve_groups::<L, _>(self.s, self.background, self.out, finite, lit)
    }
}

/// [`resolve`] for Phong when the frame interpolates normal planes (a shader that needs no surface point): the
/// depth pass left every covered pixel's blended normal in the scratch, so each row is lit a group of pixels at
/// a time straight from those buffers, with no runs and no records. `resolve` with [`Phong`] blends the same
/// planes pixel by pixel with the same float operations, so the colours are its colours, bit for bit when the
/// shader's lanes are exact.
///
/// One kernel at the plan's width (one, four, eight or sixteen lanes), lighting through the shader's
/// [`SurfaceShader::with_lanes`] (a [`PreparedLighting`](crate::shade::PreparedLighting) of up to four
/// directional lights under a distant viewer broadcasts them once per band).
pub(crate) fn resolve_normals<S: SurfaceShader>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shader: &S,
    lanes: Lanes,
) -> u64 {
    wide::run(
        lanes.wide(),
        Normals {
            s,
            background,
            out,
            shader,
        },
    )
}

/// The kernel of [`resolve_normals`].
struct Normals<'a, S> {
    s: &'a Scratch,
    background: [f32; 3],
    out: &'a mut [[f32; 3]],
    shader: &'a S,
}

impl<S: SurfaceShader> Kernel for Normals<'_, S> {
    type Output = u64;

    #[inline(always)]
    fn run<L: F32s>(self) -> u64 {
        let shader = self.shader;
        shader.with_lanes::<L, _>(self)
    }
}

impl<L: F32s, S: SurfaceShader> LaneJob<L> for Normals<'_, S> {
    type Output = u64;

    #[inline(always)]
    fn with<K: LaneShader<L>>(self, shader: &K) -> u64 {
        let finite = shader.always_finite();
        resolve_groups::<L, _>(self.s, self.background, self.out, finite, Lit(shader))
    }
}

/// What a group resolve computes per group of `L::LANES` pixels from the band's buffers: a trait with an
/// `#[inline(always)]` method rather than a closure, so that it is compiled inside the kernel's trampoline
/// (a closure is a function of its own, compiled without the width's instructions when not inlined).
trait GroupColor<L: F32s> {
    /// How many attribute buffers (`Scratch::n`) [`GroupColor::color`] reads, unchecked.
    const READS: usize;
    /// What every group of one row shares, made once per row ([`GroupColor::row`]).
    type Row;
    /// The constants of the band's row `r`.
    fn row(&self, r: usize) -> Self::Row;
    /// The colours of the group at `at` (pixel `x` of the row `row` was made for, and the `L::LANES − 1` after
    /// it), whose values lie inside the z-buffer and the first [`GroupColor::READS`] attribute buffers (which
    /// `resolve_groups` asserts).
    fn color(&self, row: &Self::Row, s: &Scratch, at: usize, x: usize) -> V3<L>;
}

/// Phong from normal planes: each group's blended normals made unit ([`normalize`]) and lit.
struct Lit<'a, K>(&'a K);

impl<L: F32s, K: LaneShader<L>> GroupColor<L> for Lit<'_, K> {
    const READS: usize = 3;
    type Row = ();

    #[inline(always)]
    fn row(&self, _: usize) {}

    #[inline(always)]
    fn color(&self, _: &(), s: &Scratch, at: usize, _: usize) -> V3<L> {
        // SAFETY: `at` comes from `resolve_groups`, which asserts the three normal buffers' lengths.
        #[allow(unsafe_code)]
        let n = unsafe {
            [
                L::load_unchecked(&s.n[0], at),
                L::load_unchecked(&s.n[1], at),
                L::load_unchecked(&s.n[2], at),
            ]
        };
        let zero = L::splat(0.0);
        self.0.shade([zero, zero, zero], normalize(n))
    }
}

/// Phong with a surface point: each group's blended normals made unit ([`normalize`]) and lit at the points its
/// depths give ([`Unproject`]).
struct LitAt<'a, K> {
    shader: &'a K,
    unproject: &'a Unproject,
    /// The band's first row.
    y0: i32,
}

impl<L: F32s, K: LaneShader<L>> GroupColor<L> for LitAt<'_, K> {
    const READS: usize = 3;
    type Row = UnprojectRow;

    #[inline(always)]
    fn row(&self, r: usize) -> UnprojectRow {
        self.unproject.row(self.y0 + r as i32)
    }

    #[inline(always)]
    fn color(&self, row: &UnprojectRow, s: &Scratch, at: usize, x: usize) -> V3<L> {
        // SAFETY: `at` comes from `resolve_groups`, which asserts the z-buffer's and the three normal buffers'
        // lengths.
        #[allow(unsafe_code)]
        let (n, z) = unsafe {
            (
                [
                    L::load_unchecked(&s.n[0], at),
                    L::load_unchecked(&s.n[1], at),
                    L::load_unchecked(&s.n[2], at),
                ],
                L::load_unchecked(&s.z, at),
            )
        };
        let p = row.at(x as i32, z);
        self.shader.shade(p, normalize(n))
    }
}

/// Gouraud from colour planes: each channel over the blend's fourth component, black where it is not positive.
struct Divided;

impl<L: F32s> GroupColor<L> for Divided {
    const READS: usize = 4;
    type Row = ();

    #[inline(always)]
    fn row(&self, _: usize) {}

    #[inline(always)]
    fn color(&self, _: &(), s: &Scratch, at: usize, _: usize) -> V3<L> {
        // SAFETY: `at` comes from `resolve_groups`, which asserts the four buffers' lengths.
        #[allow(unsafe_code)]
        let [r, g, b, w] = unsafe {
            [
                L::load_unchecked(&s.n[0], at),
                L::load_unchecked(&s.n[1], at),
                L::load_unchecked(&s.n[2], at),
                L::load_unchecked(&s.n[3], at),
            ]
        };
        let positive = w.gt(L::splat(0.0));
        [
            (r / w).keep(positive),
            (g / w).keep(positive),
            (b / w).keep(positive),
        ]
    }
}

/// Writes one group's pixels: lane `i` of `rgb` where bit `i` of `covered` is set, `background` elsewhere;
/// each colour made finite by [`sanitize`] unless `finite` says every lane already is.
#[inline(always)]
fn write_group(
    out: &mut [[f32; 3]],
    covered: u32,
    rgb: [&[f32]; 3],
    finite: bool,
    background: [f32; 3],
) {
    for (i, px) in out.iter_mut().enumerate() {
        *px = if covered & (1 << i) != 0 {
            let v = Vec3::new(rgb[0][i], rgb[1][i], rgb[2][i]);
            if finite { v } else { sanitize(v) }.to_array()
        } else {
            background
        };
    }
}

/// The row driver of [`resolve_normals`] and [`resolve_colors`] at lane type `L`: `background` outside the band's
/// columns, and inside them, per group of `L::LANES` pixels from the first column, the colours
/// [`GroupColor::color`] gives (asked only when one of them is covered); covered pixels get them (made finite by
/// [`sanitize`] unless every covered lane already is, which `finite` promises without a test:
/// [`LaneShader::always_finite`]), the others the background.
#[inline(always)]
fn resolve_groups<L: F32s, C: GroupColor<L>>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    finite: bool,
    color: C,
) -> u64 {
    let n = L::LANES;
    // What makes the unchecked loads sound: every group's lanes lie inside the band's rows of the buffers (`at +
    // LANES <= r·pitch + width + 16 <= (r + 1)·pitch`, the rows padded by at least sixteen), and the attribute
    // buffers `color` reads have the z-buffer's length.
    let rows = out.len().div_ceil(s.width.max(1));
    assert!(
        rows * s.pitch <= s.z.len()
            && s.pitch >= s.width + 16
            && s.n[..C::READS].iter().all(|n| n.len() == s.z.len()),
        "band buffers shorter than the band"
    );
    let far = L::splat(FAR);
    let all = u32::MAX >> (32 - n);
    let bg = splat3::<L>(background);
    let mut count = 0;
    let (w, p) = (s.width, s.pitch);
    for (r, orow) in out.chunks_mut(w).enumerate() {
        let (lo, hi) = match s.columns {
            (lo, hi) if lo < hi => (lo as usize, hi as usize),
            _ => (0, 0),
        };
        // The groups cover `lo..end`, whole groups up to the row's end: past `hi` no pixel is covered (its depth
        // is `FAR`), so a group writes the background there.
        let end = (lo + (hi - lo).div_ceil(n) * n).min(w);
        fill_outside(orow, lo, end, background, s.prefilled);
        let row = color.row(r);
        // Chunks, not `orow[x..end.min(x + n)]` per group: that slicing and its checks (a division by the
        // pixel's 12 bytes among them) would run for every group.
        for (g, o) in orow[lo..end].chunks_mut(n).enumerate() {
            let at = r * p + lo + g * n;
            // SAFETY: see the assertion above.
            #[allow(unsafe_code)]
            let cover = unsafe { L::load_unchecked(&s.z, at) }.lt(far);
            let covered = cover.bits();
            if covered == 0 {
                if !s.prefilled {
                    fill_pixels(o, background);
                }
                continue;
            }
            let c = color.color(&row, s, at, lo + g * n);
            // Every covered lane finite: `|r + g + b| < ∞` (false for NaN).
            let finite =
                finite || ((c[0] + c[1] + c[2]).is_finite().bits() | !covered) & all == all;
            count += u64::from(covered.count_ones());
            if finite && o.len() == n {
                // A whole group, branch-free: the background blended into the uncovered lanes, then
                // interleaved.
                let c = [
                    L::select(cover, c[0], bg[0]),
                    L::select(cover, c[1], bg[1]),
                    L::select(cover, c[2], bg[2]),
                ];
                L::store_rgb(c, o);
                continue;
            }
            let rgb = [c[0].to_array(), c[1].to_array(), c[2].to_array()];
            let rgb = [rgb[0].as_ref(), rgb[1].as_ref(), rgb[2].as_ref()];
            write_group(o, covered, rgb, finite, background);
        }
    }
    count
}

/// [`resolve`] for Gouraud when the frame interpolates colour planes: the depth pass left every covered
/// pixel's blend `(Σ e_i·C_i, Σ e_i)` in the scratch, and its colour is the first three components over the
/// fourth, the perspective-correct blend of the lit vertex colours (the same weights `λ_i = e_i / Σ e_j` that
/// [`resolve`] with [`Gouraud`] applies one by one, so the two agree to rounding). One kernel at the plan's
/// width: one division per channel in every lane, so every width gives the same bits. A divisor that is not
/// positive (a degenerate triangle's rounding; inside a triangle every `e_i >= 0` and not all are 0) gives
/// black.
pub(crate) fn resolve_colors(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    lanes: Lanes,
) -> u64 {
    wide::run(lanes.wide(), Colors { s, background, out })
}

/// The kernel of [`resolve_colors`].
struct Colors<'a> {
    s: &'a Scratch,
    background: [f32; 3],
    out: &'a mut [[f32; 3]],
}

impl Kernel for Colors<'_> {
    type Output = u64;

    #[inline(always)]
    fn run<L: F32s>(self) -> u64 {
        resolve_groups::<L, _>(self.s, self.background, self.out, false, Divided)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::camera::{Camera, Projection};
    use crate::mesh::Mesh;
    use crate::raster::draw::setup_and_depth;
    use crate::raster::fragment::Gouraud;
    use crate::raster::shading::Shading;
    use crate::raster::test_util::{distant_lighting, grazing_camera, local_lighting, two_sided};
    use crate::raster::{bin, vertex};
    use crate::shade::PreparedLighting;

    /// What [`both_ways`] found: the pixel-by-pixel reference's pixels, the render's, the covered count, and
    /// the largest distance between a covered pixel's recovered point and its blended point (zero when the
    /// shader needs no point).
    struct BothWays {
        reference: Vec<[f32; 3]>,
        render: Vec<[f32; 3]>,
        covered: u64,
        point_error: f64,
    }

    /// Every band resolved pixel by pixel ([`resolve`] with [`Phong`]: the weights blended run by run) and as
    /// the render resolves it from the depth pass's normals, at every width (which must agree bit for bit):
    /// [`resolve_normals`] when the shader needs no point, [`resolve_surface`] (points from the depths)
    /// otherwise.
    fn both_ways<S: SurfaceShader>(mesh: &Mesh, camera: &Camera, shader: &S) -> BothWays {
        let (w, h) = (97u32, 83u32); // not multiples of 4 or of the band height
        let verts = vertex::project_mesh(mesh, camera, w, h, crate::raster::Lanes::cpu());
        let mut g = bin::bin_frame(
            verts,
            &mesh.indices,
            bin::Cull::None,
            w,
            h,
            8,
            crate::raster::Lanes::cpu(),
        );
        let shading = FrameShading::new(mesh, shader, Shading::Phong);
        assert!(shading.normal_planes());
        // Records too: the reference blends with their weights.
        g.interpolate_normals(mesh, true);
        let unproject = Unproject::new(camera, w, h);
        let wu = w as usize;
        let band_len = wu * 8;
        let bg = [0.25, 0.5, 0.75];
        let (mut a, mut b) = (
            vec![[0.0; 3]; wu * h as usize],
            vec![[1.0; 3]; wu * h as usize],
        );
        let mut s = Scratch::new(wu, 8);
        let (mut covered, mut point_error) = (0, 0.0f64);
        for (band, (oa, ob)) in a
            .chunks_mut(band_len)
            .zip(b.chunks_mut(band_len))
            .enumerate()
        {
            s.clear(oa.len() / wu);
            let y0 = (band * 8) as i32;
            setup_and_depth(&mut s, &g, band, y0);
            let ca = resolve(&s, y0, bg, oa, &Phong(&shading));
            let resolve_at = |lanes: Lanes, out: &mut [[f32; 3]]| {
                if shader.needs_position() {
                    resolve_surface(&s, y0, bg, out, shader, &unproject, lanes)
                } else {
                    resolve_normals(&s, bg, out, shader, lanes)
                }
            };
            // Every width (the CPU's widest among them), each against the render's.
            let cb = resolve_at(Lanes::cpu(), ob);
            for lanes in Lanes::supported() {
                let mut px = vec![[2.0; 3]; ob.len()];
                assert_eq!(resolve_at(lanes, &mut px), ca, "{lanes}");
                for (i, (px, p)) in px.iter().zip(ob.iter()).enumerate() {
                    let (px, p) = (px.map(f32::to_bits), p.map(f32::to_bits));
                    assert_eq!(px, p, "{lanes}: band {band} pixel {i}");
                }
            }
            assert_eq!(ca, cb);
            covered += ca;
            if shader.needs_position() {
                point_error = point_error.max(worst_point(&s, &shading, &unproject, y0));
            }
        }
        BothWays {
            reference: a,
            render: b,
            covered,
            point_error,
        }
    }

    /// The largest distance, over the band's covered pixels, between the point [`Unproject`] recovers from the
    /// depth and the perspective-correct blend of the visible triangle's vertex positions.
    fn worst_point<S: SurfaceShader>(
        s: &Scratch,
        shading: &FrameShading<'_, S>,
        unproject: &Unproject,
        y0: i32,
    ) -> f64 {
        let mut worst = 0.0f64;
        for r in 0..s.rows {
            let row = unproject.row(y0 + r as i32);
            for x in 0..s.width {
                let at = r * s.pitch + x;
                if s.z[at] >= FAR {
                    continue;
                }
                let phong = Phong(shading);
                let run = phong.begin(s.band.record(s.id[at]), y0 + r as i32);
                let (blend, _) = phong.surface(&run, x as i32);
                let got = row.at::<f32>(x as i32, s.z[at]);
                let d = Vec3::from(got).as_dvec3() - blend.as_dvec3();
                worst = worst.max(d.length());
            }
        }
        worst
    }

    /// The sRGB 8-bit steps between two linear colours, channel by channel at most.
    fn steps(a: [f32; 3], b: [f32; 3]) -> u8 {
        let (a, b) = (a.map(crate::image::srgb8), b.map(crate::image::srgb8));
        (0..3).map(|k| a[k].abs_diff(b[k])).max().unwrap()
    }

    /// The Gouraud resolve from the depth pass's colour blends gives, four and eight lanes alike, exactly each
    /// covered pixel's blend (its triangle's colour planes evaluated there) over its fourth component, the
    /// background elsewhere; and it agrees to rounding with the weights `λ_i = e_i / Σ e_j` applied to the
    /// vertex colours one by one ([`resolve`] with [`Gouraud`]), front and back faces alike.
    #[test]
    fn resolved_gouraud_colors_equal_pixel_by_pixel() {
        let mesh = two_sided("sphere", 17, 23);
        let outside = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 40.0 });
        let (mut covered, mut back_faces, mut worst) = (0u64, 0usize, 0.0f32);
        // From inside the sphere only back faces show (and triangles are clipped).
        for camera in [outside, grazing_camera()] {
            let prepared = PreparedLighting::new(&distant_lighting(&camera));
            let shading = FrameShading::new(&mesh, &prepared, Shading::Gouraud);
            let (w, h, rows) = (97u32, 83u32, 8usize); // not multiples of 4, 8 or the band height
            let verts = vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
            let mut g = bin::bin_frame(
                verts,
                &mesh.indices,
                bin::Cull::None,
                w,
                h,
                rows as u32,
                crate::raster::Lanes::cpu(),
            );
            let (front, back) = (
                shading.vertex_colors(1.0, None),
                shading.vertex_colors(-1.0, None),
            );
            g.interpolate_colors(front, back, true);
            let wu = w as usize;
            let bg = [0.25, 0.5, 0.75];
            let mut s = Scratch::new(wu, rows);
            for band in 0..(h as usize).div_ceil(rows) {
                let n = rows.min(h as usize - rows * band);
                let y0 = (band * rows) as i32;
                s.clear(n);
                setup_and_depth(&mut s, &g, band, y0);
                let mut four = vec![[2.0; 3]; wu * n];
                let count = resolve_colors(&s, bg, &mut four, Lanes::Four);
                for lanes in Lanes::supported() {
                    let mut other = vec![[3.0; 3]; wu * n];
                    assert_eq!(resolve_colors(&s, bg, &mut other, lanes), count, "{lanes}");
                    for (i, (a, b)) in other.iter().zip(&four).enumerate() {
                        assert_eq!(
                            a.map(f32::to_bits),
                            b.map(f32::to_bits),
                            "band {band} pixel {i} at {lanes}"
                        );
                    }
                }
                let mut weighted = vec![[4.0; 3]; wu * n];
                assert_eq!(
                    resolve(&s, y0, bg, &mut weighted, &Gouraud(&shading)),
                    count
                );
                covered += count;
                for r in 0..n {
                    for x in 0..wu {
                        let (at, i) = (r * s.pitch + x, r * wu + x);
                        if s.z[at] >= FAR {
                            assert_eq!(four[i], bg, "band {band} pixel {i}");
                            continue;
                        }
                        let record = s.band.record(s.id[at]);
                        back_faces += usize::from(record.back);
                        let v = record.attrs.row(y0 + r as i32).at(x as i32);
                        let want = if v.w > 0.0 {
                            v.truncate() / v.w
                        } else {
                            Vec3::ZERO
                        };
                        let want = sanitize(want).to_array();
                        assert_eq!(
                            four[i].map(f32::to_bits),
                            want.map(f32::to_bits),
                            "band {band} pixel {i}"
                        );
                        for (a, b) in four[i].iter().zip(&weighted[i]) {
                            let d = (a - b).abs() / b.abs().max(1.0);
                            assert!(
                                d <= 1e-5,
                                "band {band} pixel {i}: {:?} against {:?}",
                                four[i],
                                weighted[i]
                            );
                            worst = worst.max(d);
                        }
                    }
                }
            }
        }
        assert!(covered > 4000, "only {covered} pixels covered");
        assert!(back_faces > 1000, "only {back_faces} back-face pixels");
        eprintln!("largest relative difference from the weighted blend: {worst:e}");
    }

    /// The render's Phong resolves equal the pixel-by-pixel one bit for bit: straight from the depth pass's
    /// normals (directional lights, distant viewer) and row-batched (a local viewer and a point light), with
    /// the prepared lighting and the general one.
    #[test]
    fn resolved_phong_equals_pixel_by_pixel() {
        let mesh = two_sided("sphere", 17, 23); // back faces too
        let camera = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 40.0 });
        let (distant, local) = (distant_lighting(&camera), local_lighting(&camera));
        for lighting in [&distant, &local] {
            let prepared = PreparedLighting::new(lighting);
            for got in [
                both_ways(&mesh, &camera, &prepared),
                both_ways(&mesh, &camera, lighting),
            ] {
                let covered = got.covered;
                assert!(covered > 2000, "only {covered} pixels covered");
                for (i, (pa, pb)) in got.reference.iter().zip(&got.render).enumerate() {
                    if lighting.viewer == distant.viewer {
                        assert_eq!(pa.map(f32::to_bits), pb.map(f32::to_bits), "pixel {i}");
                    } else {
                        assert!(steps(*pa, *pb) <= 1, "pixel {i}: {pa:?} against {pb:?}");
                    }
                }
            }
        }
    }

    /// Points recovered from the depth are the blended points to within the bound [`Unproject`] states: the
    /// vertex snap (the depth plane is the snapped triangle's: half a subpixel in x and y, times a pixel's size
    /// at depth `w`) plus the depth's rounding (`δz · w² / near`, with `δz` a few ulps), from outside a sphere
    /// and from just inside it at a grazing angle (a near plane 20 times closer than the nearest surface).
    #[test]
    fn unprojected_points_are_the_blend() {
        let mesh = two_sided("sphere", 17, 23);
        let outside = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 40.0 });
        for camera in [outside, grazing_camera()] {
            let lighting = local_lighting(&camera);
            let got = both_ways(&mesh, &camera, &lighting);
            // The farthest covered point is inside the sphere's far side: w < |eye| + 1.
            let w = f64::from(camera.eye.length()) + 1.0;
            let Projection::Perspective { fov_y_deg } = camera.projection else {
                unreachable!()
            };
            let pixel = 2.0 * w * (f64::from(fov_y_deg).to_radians() / 2.0).tan() / 83.0;
            let snap = 2f64.powi(-(crate::raster::SUBPIXEL_BITS as i32) - 1) * 2f64.sqrt() * pixel;
            let bound = snap + 8.0 * f64::from(f32::EPSILON) * w * w / f64::from(camera.near);
            assert!(got.covered > 2000);
            assert!(
                got.point_error <= bound,
                "{:?}: {} > {bound}",
                camera.eye,
                got.point_error
            );
            eprintln!("{:?}: {} (bound {bound})", camera.eye, got.point_error);
        }
    }
}
