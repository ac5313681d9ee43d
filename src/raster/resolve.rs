//! The resolve kernels: every covered pixel of a band shaded exactly once, the background elsewhere, by the
//! kernel the plan chose ([`Resolve`](super::plan::Resolve)) at its width:
//!
//! - faceted ([`resolve_faceted`]): each record's colour looked up in a table lit once per band;
//! - Gouraud ([`resolve_colors`]): the depth pass's colour planes divided, one, four or eight pixels at a time;
//! - Phong from normal planes ([`resolve_normals`]): renormalised and lit one, four, eight or sixteen at a time;
//! - Phong with a surface point ([`resolve_phong`]): each row's points and normals collected run by run, then
//!   lit four or eight at a time; [`resolve`] pixel by pixel through a [`Mode`] (the scalar reference).
//!
//! Every width makes the same float operations in the same order, so every width gives the same colours bit
//! for bit; outside the band's columns the background is written without a look at the z-buffer.

use glam::{Vec3, Vec4};

#[cfg(target_arch = "x86_64")]
use super::band::RowBuffer;
use super::band::{FAR, Scratch};
use super::fragment::{FrameShading, Mode, Phong};
use super::pixel::{fill_pixels, sanitize};
use super::shader::SurfaceShader;
#[cfg(target_arch = "x86_64")]
use super::unit::unit_lanes8;
use super::unit::unit4;
use super::width::Lanes;
#[cfg(target_arch = "x86_64")]
use crate::{lanes, shade::PreparedLighting};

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
/// so runs (and hence the output) do not depend on the banding.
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

/// [`resolve`] for Phong with a shader that needs the surface point: each row's runs are walked first,
/// collecting every covered pixel's surface point and normal, then the row is lit four pixels at a time
/// ([`SurfaceShader::shade4`], whose lanes equal `shade`; a row's last group is padded with copies of its last
/// pixel). The colours are those `resolve` with [`Phong`] gives, bit for bit when `shade4` is exact per lane.
pub(crate) fn resolve_phong<S: SurfaceShader>(
    s: &mut Scratch,
    y0: i32,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    mode: &Phong<'_, '_, S>,
    lanes: Lanes,
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    let eight = mode.shader().as_prepared().filter(|_| lanes.avx2());
    #[cfg(not(target_arch = "x86_64"))]
    let _ = lanes;
    let mut count = 0;
    let (w, p) = (s.width, s.pitch);
    let Scratch {
        z,
        id,
        columns,
        row,
        band,
        prefilled,
        ..
    } = s;
    for (r, orow) in out.chunks_mut(w).enumerate() {
        let y = y0 + r as i32;
        let (zrow, irow) = (&z[r * p..r * p + w], &id[r * p..r * p + w]);
        row.len = 0;
        for_each_run(
            zrow,
            irow,
            orow,
            background,
            *columns,
            *prefilled,
            |id, start, end, _| {
                let run = mode.begin(band.record(id), y);
                for px in start..end {
                    let (p, n) = mode.surface(&run, px as i32);
                    row.push(px, p, n);
                }
            },
        );
        let len = row.len;
        count += len as u64;
        #[cfg(target_arch = "x86_64")]
        if let Some(lighting) = eight {
            row.pad(8);
            // SAFETY: `Lanes::avx2` holds only on a CPU with AVX2, the only requirement of `light_row8`.
            #[allow(unsafe_code)]
            unsafe {
                light_row8(row, lighting, orow)
            };
            continue;
        }
        row.pad(4);
        for (g, xs) in row.x[..len].chunks(4).enumerate() {
            let at = |v: &Vec<f32>| Vec4::from_slice(&v[4 * g..4 * g + 4]);
            let c = mode
                .shader()
                .shade4(row.p.each_ref().map(at), unit4(row.n.each_ref().map(at)));
            // Fast path: a finite sum in every lane means every channel is finite (what `sanitize` tests).
            let finite = (c[0] + c[1] + c[2]).is_finite_mask().all();
            let [r, gr, b] = c.map(|v| v.to_array());
            for (i, &px) in xs.iter().enumerate() {
                let v = Vec3::new(r[i], gr[i], b[i]);
                orow[px as usize] = if finite { v } else { sanitize(v) }.to_array();
            }
        }
    }
    count
}

/// One collected row of [`resolve_phong`] lit eight pixels at a time in AVX2 lanes through
/// [`PreparedLighting::shade8_at`] (any lights, any viewer; lane for lane `shade`), the normals made unit with
/// [`unit4`]'s operations: the colours the four-lane path gives, bit for bit. `row` is padded to a multiple of
/// eight.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn light_row8(row: &RowBuffer, lighting: &PreparedLighting, orow: &mut [[f32; 3]]) {
    let len = row.len;
    for (g, xs) in row.x[..len].chunks(8).enumerate() {
        let at = |v: &[f32]| -> [f32; 8] { std::array::from_fn(|i| v[8 * g + i]) };
        let p = row.p.each_ref().map(|v| lanes::load8(&at(v)));
        let n = unit_lanes8(row.n.each_ref().map(|v| lanes::load8(&at(v))));
        let c = lighting.shade8_at(p, n).map(|v| lanes::to_array8(v));
        for (i, &px) in xs.iter().enumerate() {
            let v = Vec3::new(c[0][i], c[1][i], c[2][i]);
            orow[px as usize] = sanitize(v).to_array();
        }
    }
}

/// [`resolve`] for Phong when the frame interpolates normal planes (a shader that needs no surface point): the
/// depth pass left every covered pixel's blended normal in the scratch, so each row is lit a group of pixels at
/// a time straight from those buffers, with no runs and no records. `resolve` with [`Phong`] blends the same
/// planes pixel by pixel with the same float operations, so the colours are its colours, bit for bit when the
/// shader's lanes are exact.
///
/// A [`PreparedLighting`] of directional lights under a distant viewer is lit sixteen pixels at a time in
/// AVX-512 lanes or eight in AVX2 lanes where the CPU has them ([`PreparedLighting::shade16`], `shade8`);
/// anything else four at a time through [`SurfaceShader::shade4`].
pub(crate) fn resolve_normals<S: SurfaceShader>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shader: &S,
    lanes: Lanes,
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if let Some(lighting) = shader.as_prepared().filter(|l| l.lights_in_lanes()) {
        if lanes.avx512() {
            // SAFETY: `Lanes::avx512` holds only on a CPU with AVX-512F, the only requirement of
            // `resolve_normals16`.
            #[allow(unsafe_code)]
            return unsafe { resolve_normals16(s, background, out, lighting) };
        }
        if lanes.avx2() {
            // SAFETY: `Lanes::avx2` holds only on a CPU with AVX2, the only requirement of `resolve_normals8`.
            #[allow(unsafe_code)]
            return unsafe { resolve_normals8(s, background, out, lighting) };
        }
    }
    if lanes == Lanes::Scalar {
        return resolve_normals1(s, background, out, shader);
    }
    resolve_normals4(s, background, out, shader)
}

/// [`resolve_normals`] one pixel at a time through [`SurfaceShader::shade`], each normal made unit with
/// [`unit4`]'s operations: the scalar reference the lane kernels equal.
fn resolve_normals1<S: SurfaceShader>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shader: &S,
) -> u64 {
    for_each_group::<1>(s, background, out, |at, o| {
        if s.z[at] >= FAR {
            o[0] = background;
            return 0;
        }
        let n = unit4([0, 1, 2].map(|c| Vec4::splat(s.n[c][at]))).map(|v| v.x);
        o[0] = sanitize(shader.shade(Vec3::ZERO, Vec3::from(n))).to_array();
        1
    })
}

/// The rows of a band for [`resolve_normals`], `N` pixels at a time: `background` outside the band's columns, and
/// inside them, for each group of `N` pixels from the first column, `group(at, out)` with `at` the group's first
/// index in the scratch buffers (whose `N` values lie inside them: rows are padded by
/// [`PITCH_PAD`](super::band::PITCH_PAD) and the buffers by [`STAMP`](super::coverage::STAMP), both at least 16)
/// and `out` the group's pixels (lanes past the image's right edge are not there), which writes them and returns
/// how many it shaded.
#[inline(always)]
fn for_each_group<const N: usize>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    mut group: impl FnMut(usize, &mut [[f32; 3]]) -> u64,
) -> u64 {
    let mut count = 0;
    let (w, p) = (s.width, s.pitch);
    for (r, orow) in out.chunks_mut(w).enumerate() {
        let (lo, hi) = match s.columns {
            (lo, hi) if lo < hi => (lo as usize, hi as usize),
            _ => (0, 0),
        };
        // The groups cover `lo..end`, whole groups up to the row's end: past `hi` no pixel is covered (its depth
        // is `FAR`), so a group writes the background there.
        let end = (lo + (hi - lo).div_ceil(N) * N).min(w);
        fill_outside(orow, lo, end, background, s.prefilled);
        // Chunks, not `orow[x..end.min(x + N)]` per group: that slicing and its checks (a division by the
        // pixel's 12 bytes among them) would run for every group.
        for (g, o) in orow[lo..end].chunks_mut(N).enumerate() {
            count += group(r * p + lo + g * N, o);
        }
    }
    count
}

/// Writes one group's pixels: lane `i` of `rgb` where bit `i` of `covered` is set, `background` elsewhere;
/// each colour made finite by [`sanitize`] unless `finite` says every lane already is. Returns the shaded count.
#[inline(always)]
fn write_group<const N: usize>(
    out: &mut [[f32; 3]],
    covered: u32,
    rgb: [[f32; N]; 3],
    finite: bool,
    background: [f32; 3],
) -> u64 {
    let mut count = 0;
    for (i, px) in out.iter_mut().enumerate() {
        *px = if covered & (1 << i) != 0 {
            count += 1;
            let v = Vec3::new(rgb[0][i], rgb[1][i], rgb[2][i]);
            if finite { v } else { sanitize(v) }.to_array()
        } else {
            background
        };
    }
    count
}

/// [`resolve_normals`] four pixels at a time through [`SurfaceShader::shade4`] of [`unit4`] normals.
fn resolve_normals4<S: SurfaceShader>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    shader: &S,
) -> u64 {
    resolve4(s, background, out, |at| {
        let n: [Vec4; 3] = std::array::from_fn(|c| Vec4::from_slice(&s.n[c][at..]));
        shader.shade4([Vec4::ZERO; 3], unit4(n))
    })
}

/// The four-lane row driver of [`resolve_normals4`] and [`resolve_colors4`], as [`resolve8`] is of the eight-lane
/// ones: `color(at)` gives the four pixels' channels from `at` (called only when one of them is covered).
#[inline(always)]
fn resolve4(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    color: impl Fn(usize) -> [Vec4; 3],
) -> u64 {
    let far = Vec4::splat(FAR);
    for_each_group::<4>(s, background, out, |at, o| {
        let covered = Vec4::from_slice(&s.z[at..]).cmplt(far).bitmask();
        if covered == 0 {
            if !s.prefilled {
                fill_pixels(o, background);
            }
            return 0;
        }
        let c = color(at);
        // Fast path: a finite sum in every covered lane means every channel there is finite (what `sanitize`
        // tests).
        let finite = ((c[0] + c[1] + c[2]).is_finite_mask().bitmask() | !covered) & 0xf == 0xf;
        write_group(o, covered, c.map(|v| v.to_array()), finite, background)
    })
}

/// [`resolve_normals`] eight pixels at a time in AVX2 lanes ([`PreparedLighting::shade8`]), for lighting that
/// [`PreparedLighting::lights_in_lanes`]: the normalisation is [`unit4`]'s operations, so every colour equals
/// [`resolve_normals4`]'s bit for bit. Up to four lights (the default rig has three) go through
/// [`PreparedLighting::lanes8`], the same operations with the constants broadcast once per band.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn resolve_normals8(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    lighting: &PreparedLighting,
) -> u64 {
    let fixed = match lighting.light_count() {
        1 => resolve_lanes8::<1>(s, background, out, lighting),
        2 => resolve_lanes8::<2>(s, background, out, lighting),
        3 => resolve_lanes8::<3>(s, background, out, lighting),
        4 => resolve_lanes8::<4>(s, background, out, lighting),
        _ => None,
    };
    fixed.unwrap_or_else(|| {
        let finite = lighting.colours_always_finite();
        resolve8(s, background, out, (finite, 3), |at| {
            // SAFETY: `at` comes from `resolve8` (see `load8_at`).
            #[allow(unsafe_code)]
            lighting.shade8(unsafe { unit8(s, at) })
        })
    })
}

/// [`resolve_normals8`] through [`PreparedLighting::lanes8`] with `N` lights; `None` when the lighting has
/// another number of lights.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn resolve_lanes8<const N: usize>(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    lighting: &PreparedLighting,
) -> Option<u64> {
    let rig = lighting.lanes8::<N>()?;
    let finite = lighting.colours_always_finite();
    Some(resolve8(s, background, out, (finite, 3), |at| {
        // SAFETY: `at` comes from `resolve8` (see `load8_at`).
        #[allow(unsafe_code)]
        rig.shade(unsafe { unit8(s, at) })
    }))
}

/// The eight blended normals from `at` in the band's buffers, made unit as [`unit4`] makes them: `(x·x + y·y) +
/// z·z`, kept where it is normal and finite, then `1 / sqrt` and products.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(unsafe_code)]
unsafe fn unit8(s: &Scratch, at: usize) -> [std::arch::x86_64::__m256; 3] {
    use std::arch::x86_64::*;
    // SAFETY: the caller's promise, as `load8_at`'s.
    let n: [__m256; 3] = std::array::from_fn(|c| unsafe { load8_at(&s.n[c], at) });
    unit_lanes8(n)
}

/// Lanes `buf[at..at + 8]`, unchecked but for a debug assertion (a bounds check per load would run for every
/// group).
///
/// # Safety
/// `at + 8 <= buf.len()`: true of every group [`resolve8`] hands out, in the z-buffer and in the attribute
/// buffers it is told its colours read (it asserts their lengths once per band).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
#[allow(unsafe_code)]
unsafe fn load8_at(buf: &[f32], at: usize) -> std::arch::x86_64::__m256 {
    debug_assert!(at + 8 <= buf.len());
    // SAFETY: the caller's promise; unaligned loads are allowed.
    unsafe { std::arch::x86_64::_mm256_loadu_ps(buf.as_ptr().add(at)) }
}

/// The eight-lane row driver of [`resolve_normals8`] and [`resolve_colors8`]: per group of eight pixels from
/// `at`, `color(at)` gives their channels in lanes (called only when one of them is covered); covered pixels
/// get them (made finite by [`sanitize`] unless every covered lane already is, which `finite` promises
/// without a test: [`PreparedLighting::colours_always_finite`]), the others the background. `color` reads
/// the first `reads` attribute buffers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
#[inline]
fn resolve8(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    (finite, reads): (bool, usize),
    color: impl Fn(usize) -> [std::arch::x86_64::__m256; 3],
) -> u64 {
    use std::arch::x86_64::*;
    // What makes `load8_at`'s unchecked loads sound: every group's eight values lie inside the band's rows of
    // the z-buffer (`for_each_group`: `at + 8 <= (r + 1)·pitch`, as rows are padded by more than seven), and
    // the `reads` attribute buffers `color` reads have its length.
    let rows = out.len().div_ceil(s.width.max(1));
    assert!(
        rows * s.pitch <= s.z.len() && s.n[..reads].iter().all(|n| n.len() == s.z.len()),
        "band buffers shorter than the band"
    );
    let far = _mm256_set1_ps(FAR);
    let always_finite = finite;
    for_each_group::<8>(s, background, out, |at, o| {
        // SAFETY: see the assertion above.
        #[allow(unsafe_code)]
        let cover = _mm256_cmp_ps::<_CMP_LT_OQ>(unsafe { load8_at(&s.z, at) }, far);
        let covered = _mm256_movemask_ps(cover) as u32;
        if covered == 0 {
            if !s.prefilled {
                fill_pixels(o, background);
            }
            return 0;
        }
        let c = color(at);
        // Every covered lane finite: `|r + g + b| < ∞` (false for NaN), as in `resolve_normals4`.
        let finite = always_finite || {
            let sum = _mm256_add_ps(_mm256_add_ps(c[0], c[1]), c[2]);
            let magnitude = _mm256_andnot_ps(_mm256_set1_ps(-0.0), sum);
            let below = _mm256_cmp_ps::<_CMP_LT_OQ>(magnitude, _mm256_set1_ps(f32::INFINITY));
            (_mm256_movemask_ps(below) as u32 | !covered) & 0xff == 0xff
        };
        if finite && o.len() == 8 {
            // A whole group, branch-free: the background blended into the uncovered lanes, then interleaved.
            let c = [0, 1, 2].map(|k| _mm256_blendv_ps(_mm256_set1_ps(background[k]), c[k], cover));
            lanes::store_rgb8(o, c);
            return u64::from(covered.count_ones());
        }
        let rgb = c.map(|v| lanes::to_array8(v));
        write_group(o, covered, rgb, finite, background)
    })
}

/// [`resolve_normals8`] sixteen pixels at a time in AVX-512 lanes ([`PreparedLighting::shade16`]), line for
/// line the same operations with masks in mask registers.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f")]
fn resolve_normals16(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    lighting: &PreparedLighting,
) -> u64 {
    use std::arch::x86_64::*;
    let far = _mm512_set1_ps(FAR);
    for_each_group::<16>(s, background, out, |at, o| {
        let covered = _mm512_cmp_ps_mask::<_CMP_LT_OQ>(lanes::load16(&s.z[at..]), far);
        if covered == 0 {
            if !s.prefilled {
                fill_pixels(o, background);
            }
            return 0;
        }
        let n: [__m512; 3] = std::array::from_fn(|c| lanes::load16(&s.n[c][at..]));
        let d = _mm512_add_ps(
            _mm512_add_ps(_mm512_mul_ps(n[0], n[0]), _mm512_mul_ps(n[1], n[1])),
            _mm512_mul_ps(n[2], n[2]),
        );
        let ok = _mm512_cmp_ps_mask::<_CMP_GT_OQ>(d, _mm512_set1_ps(f32::MIN_POSITIVE))
            & _mm512_cmp_ps_mask::<_CMP_LT_OQ>(d, _mm512_set1_ps(f32::INFINITY));
        let scale = _mm512_div_ps(_mm512_set1_ps(1.0), _mm512_sqrt_ps(d));
        let c = lighting.shade16(n.map(|c| _mm512_maskz_mul_ps(ok, c, scale)));
        let sum = _mm512_add_ps(_mm512_add_ps(c[0], c[1]), c[2]);
        let below =
            _mm512_cmp_ps_mask::<_CMP_LT_OQ>(_mm512_abs_ps(sum), _mm512_set1_ps(f32::INFINITY));
        let rgb = c.map(|v| lanes::to_array16(v));
        write_group(o, u32::from(covered), rgb, below == 0xffff, background)
    })
}

/// [`resolve`] for Gouraud when the frame interpolates colour planes: the depth pass left every covered
/// pixel's blend `(Σ e_i·C_i, Σ e_i)` in the scratch, and its colour is the first three components over the
/// fourth, the perspective-correct blend of the lit vertex colours (the same weights `λ_i = e_i / Σ e_j` that
/// [`resolve`] with [`Gouraud`] applies one by one, so the two agree to rounding). Eight pixels at a time in
/// AVX2 lanes where the CPU has them, four otherwise: one division per channel in every lane, so both widths
/// give the same bits. A divisor that is not positive (a degenerate triangle's rounding; inside a triangle
/// every `e_i >= 0` and not all are 0) gives black.
pub(crate) fn resolve_colors(
    s: &Scratch,
    background: [f32; 3],
    out: &mut [[f32; 3]],
    lanes: Lanes,
) -> u64 {
    #[cfg(target_arch = "x86_64")]
    if lanes.avx2() {
        // SAFETY: `Lanes::avx2` holds only on a CPU with AVX2, the only requirement of `resolve_colors8`.
        #[allow(unsafe_code)]
        return unsafe { resolve_colors8(s, background, out) };
    }
    if lanes == Lanes::Scalar {
        return resolve_colors1(s, background, out);
    }
    resolve_colors4(s, background, out)
}

/// [`resolve_colors`] one pixel at a time, the operations of [`resolve_colors4`] in one lane.
fn resolve_colors1(s: &Scratch, background: [f32; 3], out: &mut [[f32; 3]]) -> u64 {
    for_each_group::<1>(s, background, out, |at, o| {
        if s.z[at] >= FAR {
            o[0] = background;
            return 0;
        }
        let w = s.n[3][at];
        let c = [0, 1, 2].map(|k| if w > 0.0 { s.n[k][at] / w } else { 0.0 });
        o[0] = sanitize(Vec3::from(c)).to_array();
        1
    })
}

/// [`resolve_colors`] four pixels at a time.
fn resolve_colors4(s: &Scratch, background: [f32; 3], out: &mut [[f32; 3]]) -> u64 {
    resolve4(s, background, out, |at| {
        let [r, g, b, w]: [Vec4; 4] = std::array::from_fn(|c| Vec4::from_slice(&s.n[c][at..]));
        let positive = w.cmpgt(Vec4::ZERO);
        [r, g, b].map(|v| Vec4::select(positive, v / w, Vec4::ZERO))
    })
}

/// [`resolve_colors`] eight pixels at a time in AVX2 lanes, the operations of [`resolve_colors4`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn resolve_colors8(s: &Scratch, background: [f32; 3], out: &mut [[f32; 3]]) -> u64 {
    use std::arch::x86_64::*;
    resolve8(s, background, out, (false, 4), |at| {
        // SAFETY: `at` comes from `resolve8` (see `load8_at`).
        #[allow(unsafe_code)]
        let [r, g, b, w]: [__m256; 4] = std::array::from_fn(|c| unsafe { load8_at(&s.n[c], at) });
        let positive = _mm256_cmp_ps::<_CMP_GT_OQ>(w, _mm256_setzero_ps());
        [r, g, b].map(|v| _mm256_and_ps(_mm256_div_ps(v, w), positive))
    })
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
    use crate::raster::{bin, depth, vertex};
    use crate::shade::PreparedLighting;

    /// Every band resolved pixel by pixel ([`resolve`] with [`Phong`]) and as the render resolves it: from the
    /// depth pass's normals ([`resolve_normals`]) when the shader needs no point and lights four at once,
    /// row-batched ([`resolve_phong`]) otherwise.
    fn both_ways<S: SurfaceShader>(
        mesh: &Mesh,
        camera: &Camera,
        shader: &S,
    ) -> (Vec<[f32; 3]>, Vec<[f32; 3]>, u64) {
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
        if shading.normal_planes() {
            g.interpolate_normals(mesh, true);
        }
        let wu = w as usize;
        let band_len = wu * 8;
        let bg = [0.25, 0.5, 0.75];
        let (mut a, mut b) = (
            vec![[0.0; 3]; wu * h as usize],
            vec![[1.0; 3]; wu * h as usize],
        );
        let mut s = Scratch::new(wu, 8);
        let mut covered = 0;
        for (band, (oa, ob)) in a
            .chunks_mut(band_len)
            .zip(b.chunks_mut(band_len))
            .enumerate()
        {
            s.clear(oa.len() / wu);
            let y0 = (band * 8) as i32;
            setup_and_depth(&mut s, &g, band, y0);
            let ca = resolve(&s, y0, bg, oa, &Phong(&shading));
            let cb = if g.has_normals() {
                // Every width the CPU has, besides the one the render takes.
                let mut widths = vec![vec![[2.0; 3]; ob.len()]];
                assert_eq!(resolve_normals4(&s, bg, &mut widths[0], shader), ca);
                #[cfg(target_arch = "x86_64")]
                if let Some(lighting) = shader.as_prepared().filter(|l| l.lights_in_lanes())
                    && depth::has_stamp()
                {
                    let mut eight = vec![[3.0; 3]; ob.len()];
                    // SAFETY: the CPU has AVX2 (`has_stamp` checks it).
                    #[allow(unsafe_code)]
                    let c = unsafe { resolve_normals8(&s, bg, &mut eight, lighting) };
                    assert_eq!(c, ca);
                    widths.push(eight);
                }
                let c = resolve_normals(&s, bg, ob, shader, Lanes::cpu());
                for other in &widths {
                    for (i, (px, p)) in other.iter().zip(ob.iter()).enumerate() {
                        let (px, p) = (px.map(f32::to_bits), p.map(f32::to_bits));
                        assert_eq!(px, p, "band {band} pixel {i}");
                    }
                }
                c
            } else {
                resolve_phong(&mut s, y0, bg, ob, &Phong(&shading), Lanes::cpu())
            };
            assert_eq!(ca, cb);
            covered += ca;
        }
        (a, b, covered)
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
                let count = resolve_colors4(&s, bg, &mut four);
                #[cfg(target_arch = "x86_64")]
                if depth::has_stamp() {
                    let mut eight = vec![[3.0; 3]; wu * n];
                    // SAFETY: the CPU has AVX2 (`has_stamp` checks it).
                    #[allow(unsafe_code)]
                    let c = unsafe { resolve_colors8(&s, bg, &mut eight) };
                    assert_eq!(c, count);
                    for (i, (a, b)) in eight.iter().zip(&four).enumerate() {
                        assert_eq!(
                            a.map(f32::to_bits),
                            b.map(f32::to_bits),
                            "band {band} pixel {i}"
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
