//! The per-band passes: setup of the band's own triangles, depth (deferred: depth, and the record id or the
//! blended attributes, a normal for Phong without a surface point or colours for Gouraud), then resolve (shade
//! each covered pixel once) and write. Bands run in parallel; within a band pieces are drawn in input order,
//! and every value is a function of the pixel and the triangle only, so the image depends neither on the
//! thread count nor on the band height.

use std::cell::RefCell;
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use glam::{Vec3, Vec4};
use rayon::prelude::*;

use super::bin::Geometry;
use super::coverage::{Piece, STAMP};
use super::depth::{self, DepthRows, SinkPass};
#[cfg(test)]
use super::fragment::Gouraud;
use super::fragment::{FrameShading, Mode, Phong};
use super::pixel::{NO_TRIANGLE, fill_pixels, sanitize};
use super::plan::Resolve;
use super::setup::{Band, PieceSink};
use super::shader::SurfaceShader;
#[cfg(test)]
use super::shading::Shading;
#[cfg(target_arch = "x86_64")]
use super::unit::unit_lanes8;
use super::unit::unit4;
use super::width::Lanes;
#[cfg(target_arch = "x86_64")]
use crate::{lanes, shade::PreparedLighting};

/// Padding columns after each row of the band buffers. Without them a 1024-pixel row is exactly 4 KiB, so the
/// same pixel of consecutive rows shares its address's low 12 bits, and x86 cores stall a load behind an
/// unrelated store to such an address ("4K aliasing"): a stamp stores a row and loads the next. With 32
/// columns (128 bytes) consecutive rows sit at different offsets (measured: 5% of a vase frame). The z, id and
/// normal buffers still start at the same offset in a page; moving them apart measured no gain.
const PITCH_PAD: usize = 32;

/// The far value the z-buffer is cleared to (glam's directx depth: far plane at 1).
const FAR: f32 = 1.0;

/// Per-band scratch: z-buffer, record ids and the band's columns (holding every covered pixel). A pixel is
/// covered exactly when its depth is below [`FAR`] (the test is *less*), so only the z-buffer is cleared, and
/// only within the columns the last band touched; ids are read only where the z-buffer was written, and
/// nothing outside the columns is read at all.
struct Scratch {
    z: Vec<f32>,
    id: Vec<u32>,
    /// Blended attributes per pixel (normals x, y, z, or colours r, g, b and their divisor, apart), laid out as
    /// `z`: empty unless the frame interpolates attribute planes, sized on first use. Read only where the
    /// z-buffer was written.
    n: [Vec<f32>; 4],
    /// The columns `lo..hi` every covered pixel of the band lies in (`lo >= hi`: none): the union of the
    /// boxes of the pieces drawn. One range for the whole band, not one per row: noting a row's took a
    /// seventh of the stamp's instructions, and the resolve tests every pixel's depth inside the range anyway.
    columns: (u32, u32),
    /// Rows in the band.
    rows: usize,
    width: usize,
    /// Distance between rows in the buffers: `width` + [`PITCH_PAD`].
    pitch: usize,
    /// Phong: one row's covered pixels, shaded four at a time once the row is walked.
    row: RowBuffer,
    /// The band's own pieces and shade records.
    band: Band,
    /// Faceted: each record's colour, by record id.
    flat: Vec<[f32; 3]>,
    /// The band's output already holds the background everywhere (a new image, filled in parallel), so the
    /// resolve writes only inside the band's columns.
    prefilled: bool,
}

impl Scratch {
    /// Scratch for bands of `rows` rows of `width` pixels.
    fn new(width: usize, rows: usize) -> Scratch {
        let pitch = width + PITCH_PAD;
        Scratch {
            z: vec![FAR; pitch * rows + STAMP as usize],
            id: vec![0; pitch * rows + STAMP as usize],
            n: [Vec::new(), Vec::new(), Vec::new(), Vec::new()],
            columns: (u32::MAX, 0),
            rows,
            width,
            pitch,
            row: RowBuffer::new(width),
            band: Band::default(),
            flat: Vec::new(),
            prefilled: false,
        }
    }

    /// Readies the scratch for a band of `rows` rows (at most the rows it was made for): the z-buffer back to
    /// [`FAR`] where the previous band wrote it, its columns empty.
    fn clear(&mut self, rows: usize) {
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
    fn depth_rows(&mut self, y0: i32, components: usize, ids: bool) -> (DepthRows<'_>, &mut Band) {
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
fn with_scratch<R>(width: usize, rows: usize, f: impl FnOnce(&mut Scratch) -> R) -> R {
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

/// Setup and depth pass of band `b` starting at row `y0`: setup hands each piece to the depth pass
/// (`depth.rs`) as it is made, which draws it (the nearest piece's record per pixel, and the band's covered
/// columns) or finds it hidden.
fn setup_and_depth(s: &mut Scratch, g: &Geometry, b: usize, y0: i32) {
    let (rows, band) = s.depth_rows(y0, g.attr_components(), g.has_records());
    depth::with_sink(rows, BandSetup { g, b, band }, g.avx2());
}

/// The setup of band `b` into `band`, driving a depth sink ([`depth::with_sink`]).
struct BandSetup<'s, 'g, 'i> {
    g: &'s Geometry<'i>,
    b: usize,
    band: &'g mut Band,
}

impl SinkPass for BandSetup<'_, '_, '_> {
    type Out = ();
    #[inline(always)]
    fn run<K: PieceSink>(self, sink: &mut K) {
        self.g.setup_band(self.b, self.band, sink);
    }
}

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
fn resolve<M: Mode>(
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
fn resolve_faceted<S: SurfaceShader>(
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

/// A row's covered pixels for Phong with a surface point, structure-of-arrays: columns, points and blended
/// normals (x, y, z apart; normalised four at a time just before lighting). Sized once for a whole row (plus
/// padding), so pixels are stored by index.
struct RowBuffer {
    len: usize,
    x: Vec<u32>,
    p: [Vec<f32>; 3],
    n: [Vec<f32>; 3],
}

impl RowBuffer {
    /// A buffer for rows of `width` pixels (room for an eight-wide group starting at the last pixel).
    fn new(width: usize) -> RowBuffer {
        let lanes = || vec![0.0; width + 8];
        RowBuffer {
            len: 0,
            x: vec![0; width + 8],
            p: [lanes(), lanes(), lanes()],
            n: [lanes(), lanes(), lanes()],
        }
    }

    #[inline(always)]
    fn push(&mut self, x: usize, p: Vec3, n: Vec3) {
        let i = self.len;
        self.x[i] = x as u32;
        for k in 0..3 {
            self.n[k][i] = n[k];
            self.p[k][i] = p[k];
        }
        self.len = i + 1;
    }

    /// Pads points and normals to a multiple of `lanes` (4 or 8) with copies of the last pixel (whose colours
    /// are dropped).
    fn pad(&mut self, lanes: usize) {
        let Some(last) = self.len.checked_sub(1) else {
            return;
        };
        for v in self.p.iter_mut().chain(&mut self.n) {
            let c = v[last];
            v[self.len..self.len.next_multiple_of(lanes)].fill(c);
        }
    }
}

/// [`resolve`] for Phong with a shader that needs the surface point: each row's runs are walked first,
/// collecting every covered pixel's surface point and normal, then the row is lit four pixels at a time
/// ([`SurfaceShader::shade4`], whose lanes equal `shade`; a row's last group is padded with copies of its last
/// pixel). The colours are those `resolve` with [`Phong`] gives, bit for bit when `shade4` is exact per lane.
fn resolve_phong<S: SurfaceShader>(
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
fn resolve_normals<S: SurfaceShader>(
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

/// The rows of a band for [`resolve_normals`], `N` pixels at a time: `background` outside the band's columns,
/// and inside them, for each group of `N` pixels from the first column, `group(at, out)` with `at` the group's
/// first index in the scratch buffers (whose `N` values lie inside them: rows are padded by [`PITCH_PAD`] and
/// the buffers by [`STAMP`], both at least 16) and `out` the group's pixels (lanes past the image's right
/// edge are not there), which writes them and returns how many it shaded.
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
        // pixel's 12 bytes among them) were a sixth of the resolve's instructions.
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

/// Lanes `buf[at..at + 8]`, unchecked but for a debug assertion (a bounds check per load was a twentieth of
/// the resolve's instructions).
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
fn resolve_colors(s: &Scratch, background: [f32; 3], out: &mut [[f32; 3]], lanes: Lanes) -> u64 {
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
                    Resolve::PhongSurface if lanes == Lanes::Scalar => {
                        resolve(s, y0, bg, out, &Phong(shading))
                    }
                    Resolve::PhongSurface => resolve_phong(s, y0, bg, out, &Phong(shading), lanes),
                };
                (shaded, s.band.drawn)
            })
        },
    )
}

/// Runs `f(b, band)` on every band `b` of `out` (consecutive runs of `band_len` items) in parallel and sums the
/// results, the bands taken heaviest first by `cost` (a longest-processing-time-first schedule).
///
/// Why not `par_chunks_mut`: rayon split the 32 bands of a 1024-row frame into two halves run in order, one
/// per thread, and a thread that finished its half early found nothing left to steal; the vase's halves
/// differ by a tenth, so one core idled for 0.23 ms of a 2.5 ms band phase (median over 300 frames). Here
/// every worker takes the next band from one shared queue, so the last bands to run are the lightest (the
/// empty ones above and below the object) and the threads finish within one of them. The sum does not depend
/// on the order, and each band's output depends only on the band, so the image is the same for any schedule.
fn par_bands<T: Send>(
    out: &mut [T],
    band_len: usize,
    cost: impl Fn(usize) -> usize,
    f: impl Fn(usize, &mut [T]) -> (u64, usize) + Sync,
) -> (u64, usize) {
    let slots: Vec<Mutex<Option<&mut [T]>>> = out
        .chunks_mut(band_len.max(1))
        .map(|band| Mutex::new(Some(band)))
        .collect();
    let mut order: Vec<(usize, usize)> = (0..slots.len()).map(|b| (cost(b), b)).collect();
    // Heaviest first; equal costs in band order (a stable sort on the cost alone).
    order.sort_by_key(|&(c, _)| std::cmp::Reverse(c));
    let next = AtomicUsize::new(0);
    let worker = |_| {
        let mut sum = (0u64, 0usize);
        loop {
            let k = next.fetch_add(1, Ordering::Relaxed);
            let Some(&(_, b)) = order.get(k) else {
                return sum;
            };
            // Each index is handed out once, so the band is still there and no other thread waits on its lock.
            let band = slots[b].lock().ok().and_then(|mut slot| slot.take());
            if let Some(band) = band {
                let (shaded, drawn) = f(b, band);
                sum = (sum.0 + shaded, sum.1 + drawn);
            }
        }
    };
    let threads = rayon::current_num_threads().min(slots.len());
    if threads <= 1 {
        return worker(0);
    }
    (0..threads)
        .into_par_iter()
        .with_max_len(1)
        .map(worker)
        .reduce(|| (0, 0), |a, b| (a.0 + b.0, a.1 + b.1))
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
    use crate::profile::Shape;
    use crate::raster::{bin, vertex};
    use crate::revolve::{RevolveOptions, revolve};
    use crate::shade::{Light, LightKind, Lighting, Material, PreparedLighting, Viewer};

    /// The kernel a test's geometry was readied for (what a plan would have chosen), at the CPU's width.
    fn test_kernel<S: SurfaceShader>(
        g: &Geometry,
        shading: &FrameShading<'_, S>,
    ) -> (Resolve, Lanes) {
        let kernel = match shading.mode() {
            Shading::Faceted => Resolve::FacetedTable,
            Shading::Gouraud => Resolve::GouraudPlanes,
            Shading::Phong if g.has_normals() => Resolve::PhongNormals,
            Shading::Phong => Resolve::PhongSurface,
        };
        (kernel, Lanes::cpu())
    }

    /// The band scheduler hands every band, with its own rows, to exactly one call, sums what they return, and
    /// on one thread takes them heaviest first (equal costs in band order); a last band may be short.
    #[test]
    fn par_bands_runs_every_band_once_heaviest_first() {
        for threads in [1, 2, 3, 5] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out: Vec<u32> = (0..70).collect();
            let cost = |b: usize| (b * 37) % 5;
            let seen = Mutex::new(Vec::new());
            let sum = pool.install(|| {
                par_bands(&mut out, 8, cost, |b, band| {
                    seen.lock().unwrap().push((b, band[0], band.len()));
                    band.iter_mut().for_each(|v| *v += 1000);
                    (band.len() as u64, b)
                })
            });
            assert_eq!(sum, (70, (0..9).sum()), "{threads} threads");
            assert!(out.iter().enumerate().all(|(i, &v)| v == i as u32 + 1000));
            let mut seen = seen.into_inner().unwrap();
            if threads == 1 {
                let order: Vec<usize> = seen.iter().map(|s| s.0).collect();
                let mut expected: Vec<usize> = (0..9).collect();
                expected.sort_by_key(|&b| std::cmp::Reverse(cost(b)));
                assert_eq!(order, expected);
            }
            seen.sort();
            let bands: Vec<(usize, u32, usize)> = (0..9)
                .map(|b| (b, 8 * b as u32, if b == 8 { 6 } else { 8 }))
                .collect();
            assert_eq!(seen, bands, "{threads} threads");
        }
    }

    /// An eye just inside a sphere of radius 1 about the origin, looking along its wall with a wide field of
    /// view: its triangles cross the near plane and the guard band.
    fn grazing_camera() -> Camera {
        Camera {
            eye: Vec3::new(0.0, 0.0, 0.97),
            target: Vec3::new(1.0, 0.1, 0.9),
            up: Vec3::Y,
            projection: Projection::Perspective { fov_y_deg: 90.0 },
            near: 0.05,
            far: 10.0,
        }
    }

    /// The revolved `shape` (`points` profile points, `segments` segments) drawn two-sided (not closed).
    fn two_sided(shape: &str, points: usize, segments: u32) -> Mesh {
        let profile = Shape::parse(shape).unwrap().profile(points);
        let mut mesh = revolve(&profile, &RevolveOptions::default().with_segments(segments))
            .unwrap()
            .0;
        mesh.closed = false;
        mesh
    }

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

    /// Gives `g` (made from `mesh`) attribute planes: the mesh's normals, or (`colors`) made-up vertex colours
    /// that differ per vertex and per side, as Gouraud's lit ones do.
    fn give_attributes<'a>(g: &mut bin::Geometry<'a>, mesh: &'a Mesh, colors: bool, records: bool) {
        if colors {
            let front: Vec<Vec3> = mesh
                .positions
                .iter()
                .map(|p| Vec3::from(*p).abs() + Vec3::new(0.1, 0.2, 0.3))
                .collect();
            let back = front
                .iter()
                .map(|c| Vec3::new(c.z, c.y, c.x) * 0.5)
                .collect();
            g.interpolate_colors(front, back, records);
        } else {
            g.interpolate_normals(mesh, records);
        }
    }

    fn light(kind: LightKind) -> Light {
        Light {
            kind,
            color: Vec3::new(1.0, 0.9, 0.8),
        }
    }

    /// Two directional lights and a distant viewer.
    fn distant_lighting(camera: &Camera) -> Lighting {
        Lighting {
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
        }
    }

    /// [`distant_lighting`] with a local viewer and a point light besides.
    fn local_lighting(camera: &Camera) -> Lighting {
        let mut local = distant_lighting(camera);
        local.viewer = Viewer::Local(camera.eye);
        local.lights.push(light(LightKind::Point {
            position: Vec3::new(2.0, 3.0, 2.5),
            attenuation: [1.0, 0.0, 0.02],
        }));
        local
    }

    /// Lighting vertices (Gouraud) and faces (faceted) four or eight at a time gives each exactly the colour
    /// `shade` gives it one by one: with the prepared lighting (eight lanes where distant) and the general one,
    /// distant and local, every vertex or every third one (a vertex count that is not a multiple of four), both
    /// sides, and every record of every band of a two-sided torus (back faces included).
    #[test]
    fn batched_vertex_and_face_colours_equal_shade() {
        let mesh = two_sided("torus", 13, 10);
        let n = mesh.positions.len();
        assert!(
            !n.is_multiple_of(4),
            "{n} vertices: pick a size with a short last group (of four, so of eight too)"
        );
        let camera = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
        let used: Vec<bool> = (0..n).map(|i| i % 3 == 0).collect();
        let bits = |c: Vec3| c.to_array().map(f32::to_bits);
        let mut back_faces = 0;
        for lighting in [distant_lighting(&camera), local_lighting(&camera)] {
            let prepared = PreparedLighting::new(&lighting);
            let stages = (
                FrameShading::new(&mesh, &prepared, Shading::Gouraud),
                FrameShading::new(&mesh, &lighting, Shading::Gouraud),
            );
            for general in [false, true] {
                for sign in [1.0, -1.0] {
                    for mask in [None, Some(&used[..])] {
                        let got = if general {
                            stages.1.vertex_colors(sign, mask)
                        } else {
                            stages.0.vertex_colors(sign, mask)
                        };
                        assert_eq!(got.len(), n);
                        for (i, c) in got.iter().enumerate() {
                            let want = if mask.is_some_and(|u| !u[i]) {
                                Vec3::ZERO
                            } else {
                                let p = Vec3::from(mesh.positions[i]);
                                let m = sign * Vec3::from(mesh.normals[i]).normalize_or_zero();
                                if general {
                                    lighting.shade(p, m)
                                } else {
                                    prepared.shade(p, m)
                                }
                            };
                            assert_eq!(bits(*c), bits(want), "vertex {i}, sign {sign}");
                        }
                    }
                }
            }
            // Faces: every band's records, lit four at a time, against `faceted` one by one.
            let (w, h, rows) = (61u32, 53u32, 16u32);
            let verts = vertex::project_mesh(&mesh, &camera, w, h, crate::raster::Lanes::cpu());
            let g = bin::bin_frame(
                verts,
                &mesh.indices,
                bin::Cull::None,
                w,
                h,
                rows,
                crate::raster::Lanes::cpu(),
            );
            let stage = FrameShading::new(&mesh, &prepared, Shading::Faceted);
            let (mut band, mut out) = (Band::default(), Vec::new());
            for b in 0..h.div_ceil(rows) as usize {
                let mut pieces: Vec<Piece> = Vec::new();
                g.setup_band(b, &mut band, &mut pieces);
                stage.flat_colors(&band.records, &mut out);
                assert_eq!(out.len(), band.records.len());
                for (r, c) in band.records.iter().zip(&out) {
                    let want = sanitize(stage.faceted(r.verts, r.back));
                    assert_eq!(c.map(f32::to_bits), bits(want), "triangle {}", r.tri);
                    back_faces += usize::from(r.back);
                }
            }
        }
        assert!(back_faces > 20, "only {back_faces} back faces lit");
    }

    /// A closed torus (back faces culled) and a camera that frames it from outside.
    fn closed_torus() -> (Mesh, Camera) {
        let mut torus = revolve(
            &Shape::parse("torus").unwrap().profile(19),
            &RevolveOptions::default().with_segments(29),
        )
        .unwrap()
        .0;
        torus.closed = true;
        let outside = Camera::framing(Vec3::ZERO, 1.3, Projection::Perspective { fov_y_deg: 40.0 });
        (torus, outside)
    }

    /// Gouraud lights only the vertices of kept triangles (marked in parallel, per side); the image is the one
    /// drawn from every vertex lit, on one thread and on three, for a closed mesh and an open two-sided one.
    #[test]
    fn gouraud_marked_vertices_give_the_all_lit_image() {
        let (closed, outside) = closed_torus();
        let open = two_sided("sphere", 17, 23);
        for (mesh, camera) in [
            (&closed, outside),
            (&open, outside),
            (&open, grazing_camera()),
        ] {
            let (w, h) = (61u32, 53u32);
            let cull = if mesh.closed {
                bin::Cull::Back
            } else {
                bin::Cull::None
            };
            let geometry = || {
                let verts = vertex::project_mesh(mesh, &camera, w, h, crate::raster::Lanes::cpu());
                bin::bin_frame(
                    verts,
                    &mesh.indices,
                    cull,
                    w,
                    h,
                    8,
                    crate::raster::Lanes::cpu(),
                )
            };
            let prepared = PreparedLighting::new(&distant_lighting(&camera));
            let draw = |g: &Geometry, shading: &FrameShading<'_, PreparedLighting>| {
                let mut px = vec![[f32::NAN; 3]; (w * h) as usize];
                let (k, l) = test_kernel(g, shading);
                let counts = render_bands(g, shading, k, l, w, Vec3::splat(0.1), false, &mut px);
                (px, counts)
            };
            let mut all = geometry();
            let lit = FrameShading::new(mesh, &prepared, Shading::Gouraud);
            let back = if mesh.closed {
                Vec::new()
            } else {
                lit.vertex_colors(-1.0, None)
            };
            all.interpolate_colors(lit.vertex_colors(1.0, None), back, false);
            let want = draw(&all, &lit);
            assert!(want.1.0 > 500, "only {} pixels drawn", want.1.0);
            for threads in [1, 3] {
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(threads)
                    .build()
                    .unwrap();
                let got = pool.install(|| {
                    let mut g = geometry();
                    let shading =
                        FrameShading::for_geometry(mesh, &prepared, Shading::Gouraud, &mut g);
                    draw(&g, &shading)
                });
                assert_eq!(got.1, want.1, "{threads} threads");
                let same = got
                    .0
                    .iter()
                    .zip(&want.0)
                    .all(|(a, b)| a.map(f32::to_bits) == b.map(f32::to_bits));
                assert!(
                    same,
                    "{threads} threads: marked lighting differs from all lit"
                );
            }
        }
    }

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
