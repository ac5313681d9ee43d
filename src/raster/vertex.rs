//! Vertex stage: positions to homogeneous pixel coordinates, plus each vertex's outcode and snapped position.
//!
//! One matrix takes a world position to `(X·w, Y·w, z, w)`, where `(X, Y)` is the pixel-space position
//! (x right, y down, pixel centres at `+0.5`), `z` is glam's directx clip depth (`0 <= z <= w` inside) and `w`
//! the clip `w`. Working in pixel units from here on means the clipper's guard band and the snap to fixed point
//! need no further scaling.
//!
//! The stage is one kernel ([`Project`]) over the lane layer (`crate::wide`), generic over the lane type and run at
//! the plan's width: one, four, eight or sixteen vertices at a time, the scalar stage being the same kernel at
//! width one (and every width's last few vertices too). Each output is made with the float operations of
//! `projected.rs`'s `Projected::new` (glam's `Mat4 * Vec4`, `clip::outcode`, `coverage::snap`) in the same
//! order, so every width gives the same bits, by construction; the test checks every width against that scalar
//! stage. The stage's output types and the viewport are `projected.rs`'s.

use std::mem::{MaybeUninit, offset_of, size_of};

use glam::{Mat4, Vec4};
use rayon::prelude::*;

use super::clip::{GUARD_BAND, INVALID, VIEW, W_MIN};
use super::coverage::{MAX_COORD, SUBPIXEL_BITS};
use super::projected::{Head, Projected, Vertices, viewport};
use super::width::Lanes;
use crate::camera::Camera;
use crate::mesh::Mesh;
use crate::wide::{self, F32s, Kernel};

/// Vertices below this count are transformed on the calling thread (rayon's overhead is not worth it).
const PARALLEL_MIN: usize = 4096;

/// Vertices per parallel job.
const JOB: usize = 2048;

/// Transforms every mesh position by the camera for a `width`×`height` image, at the width of `lanes`.
pub(crate) fn project_mesh(
    mesh: &Mesh,
    camera: &Camera,
    width: u32,
    height: u32,
    lanes: Lanes,
) -> Vertices {
    let aspect = width as f32 / height as f32;
    let m = viewport(width, height) * camera.view_projection(aspect);
    let width_lanes = lanes.wide();
    project(
        &mesh.positions,
        &m,
        (width as f32, height as f32),
        |k: Project<'_>| wide::run(width_lanes, k),
    )
}

/// The last four bytes of a [`Head`] (its outcode, then a zero `pad`) as one 32-bit word in memory order, for an
/// outcode below `2¹⁶`: what the kernel stores as the head's fourth `f32`.
const fn code_word(code: u16) -> u32 {
    let [c0, c1] = code.to_ne_bytes();
    u32::from_ne_bytes([c0, c1, 0, 0])
}

// A head is four 32-bit words, `fixed`, `inv_w` and `(code, pad)`, and a position four `f32`s: what the kernel's
// records of four `f32` lanes are stored into.
const _: () = assert!(size_of::<Head>() == 16 && align_of::<Head>() <= 16);
const _: () = assert!(offset_of!(Head, fixed) == 0 && offset_of!(Head, inv_w) == 8);
const _: () = assert!(offset_of!(Head, code) == 12 && offset_of!(Head, pad) == 14);
const _: () = assert!(size_of::<Vec4>() == 16 && align_of::<Vec4>() >= align_of::<[f32; 4]>());

/// Projects `positions` by `m` for a `size` (width, height) image into fresh [`Vertices`], in parallel jobs
/// above [`PARALLEL_MIN`] vertices, each job's [`Project`] kernel run by `run` (the trampoline at the plan's
/// width; the tests pass each lane type), written straight into the three arrays.
#[allow(unsafe_code)]
fn project(
    positions: &[[f32; 3]],
    m: &Mat4,
    size: (f32, f32),
    run: impl Fn(Project<'_>) + Sync,
) -> Vertices {
    let n = positions.len();
    let (mut head, mut depth, mut pos) = (
        Vec::<Head>::with_capacity(n),
        Vec::<f64>::with_capacity(n),
        Vec::<Vec4>::with_capacity(n),
    );
    {
        let (h, p) = (
            &mut head.spare_capacity_mut()[..n],
            &mut pos.spare_capacity_mut()[..n],
        );
        // SAFETY: a `Head` and a `Vec4` are each 16 bytes of plain 32-bit values (asserted above), aligned at
        // least as `[f32; 4]`, so their uninitialised slots are slots of four `f32` each; the kernel writes whole
        // records, so every `Head` gets its `fixed`, `inv_w`, `code` and `pad` (see `code_word`).
        let (h, p) = unsafe {
            (
                std::slice::from_raw_parts_mut(h.as_mut_ptr().cast::<MaybeUninit<[f32; 4]>>(), n),
                std::slice::from_raw_parts_mut(p.as_mut_ptr().cast::<MaybeUninit<[f32; 4]>>(), n),
            )
        };
        let d = &mut depth.spare_capacity_mut()[..n];
        if n < PARALLEL_MIN {
            run(Project::new(m, size, positions, h, d, p));
        } else {
            h.par_chunks_mut(JOB)
                .zip(d.par_chunks_mut(JOB))
                .zip(p.par_chunks_mut(JOB))
                .zip(positions.par_chunks(JOB))
                .with_max_len(1)
                .for_each(|(((h, d), p), src)| run(Project::new(m, size, src, h, d, p)));
        }
    }
    // SAFETY: every job's kernel wrote every element of its chunk (a group of lanes at a time, then one at a
    // time), and the chunks cover `0..n` of each array.
    unsafe {
        head.set_len(n);
        depth.set_len(n);
        pos.set_len(n);
    }
    Vertices { head, depth, pos }
}

/// The vertex stage's kernel: `src` projected by `m` for a `size` image into `head`, `depth` and `pos` (as
/// many of each), a group of `L::LANES` vertices at a time, the last `len % LANES` one at a time.
struct Project<'a> {
    /// The world-to-homogeneous-pixel matrix.
    m: &'a Mat4,
    /// The image's width and height.
    size: (f32, f32),
    /// The positions.
    src: &'a [[f32; 3]],
    /// The heads, as records of four 32-bit values.
    head: &'a mut [MaybeUninit<[f32; 4]>],
    /// The depths.
    depth: &'a mut [MaybeUninit<f64>],
    /// The positions, as records of four `f32`.
    pos: &'a mut [MaybeUninit<[f32; 4]>],
}

impl<'a> Project<'a> {
    /// The kernel over `src`; every output slice as long as `src`.
    fn new(
        m: &'a Mat4,
        size: (f32, f32),
        src: &'a [[f32; 3]],
        head: &'a mut [MaybeUninit<[f32; 4]>],
        depth: &'a mut [MaybeUninit<f64>],
        pos: &'a mut [MaybeUninit<[f32; 4]>],
    ) -> Project<'a> {
        let n = src.len();
        assert!(head.len() == n && depth.len() == n && pos.len() == n);
        Project {
            m,
            size,
            src,
            head,
            depth,
            pos,
        }
    }
}

impl Kernel for Project<'_> {
    type Output = ();

    #[inline(always)]
    fn run<L: F32s>(self) {
        let n = L::LANES;
        let stage = Stage::<L>::new(self.m, self.size);
        let mut src = self.src.chunks_exact(n);
        let mut head = self.head.chunks_exact_mut(n);
        let mut depth = self.depth.chunks_exact_mut(n);
        let mut pos = self.pos.chunks_exact_mut(n);
        for (((s, h), d), p) in (&mut src).zip(&mut head).zip(&mut depth).zip(&mut pos) {
            stage.group(s, h, d, p);
        }
        // The rest one at a time: the same kernel at width one.
        let one = Stage::<f32>::new(self.m, self.size);
        let (s, h) = (src.remainder(), head.into_remainder());
        let (d, p) = (depth.into_remainder(), pos.into_remainder());
        for i in 0..s.len() {
            one.group(
                &s[i..i + 1],
                &mut h[i..i + 1],
                &mut d[i..i + 1],
                &mut p[i..i + 1],
            );
        }
    }
}

/// The constants of [`Project`] at lane type `L`, splatted once per kernel run.
struct Stage<L: F32s> {
    /// The matrix's columns (`x_axis` to `w_axis`), each component in every lane.
    cols: [[L; 4]; 4],
    /// Width and height.
    size: (L, L),
    /// `width + GUARD_BAND` and `height + GUARD_BAND`.
    guard_size: (L, L),
}

impl<L: F32s> Stage<L> {
    /// The constants for `m` and a `width`×`height` image.
    #[inline(always)]
    fn new(m: &Mat4, (width, height): (f32, f32)) -> Stage<L> {
        Stage {
            cols: [
                splat4(m.x_axis),
                splat4(m.y_axis),
                splat4(m.z_axis),
                splat4(m.w_axis),
            ],
            size: (L::splat(width), L::splat(height)),
            guard_size: (L::splat(width + GUARD_BAND), L::splat(height + GUARD_BAND)),
        }
    }

    /// The `L::LANES` positions `src` into as many heads, depths and positions: `Projected::new(m *
    /// p.extend(1.0), width, height)` lane by lane.
    #[inline(always)]
    fn group(
        &self,
        src: &[[f32; 3]],
        head: &mut [MaybeUninit<[f32; 4]>],
        depth: &mut [MaybeUninit<f64>],
        pos: &mut [MaybeUninit<[f32; 4]>],
    ) {
        let [hx, hy, hz, hw] = transform(&self.cols, L::load_rows3(src));
        let code = outcode(hx, hy, hz, hw, self.size, self.guard_size);
        // Inside every clip plane (and finite): the divides and the snap; zeros elsewhere.
        let inside = code.inside;
        let fx = L::from_bits(snap(hx / hw).keep(inside).to_i32());
        let fy = L::from_bits(snap(hy / hw).keep(inside).to_i32());
        let one = L::splat(1.0);
        let inv_w = (one / hw).keep(inside);
        // `f64(z) / f64(w)`; `0 / 1 = +0` outside.
        let d = hz.keep(inside).to_f64() / L::select(inside, hw, one).to_f64();
        L::store_f64(d, depth);
        L::store_rows4([fx, fy, inv_w, code.word], head);
        L::store_rows4([hx, hy, hz, hw], pos);
    }
}

/// `c`'s components, each in every lane.
#[inline(always)]
fn splat4<L: F32s>(c: Vec4) -> [L; 4] {
    [L::splat(c.x), L::splat(c.y), L::splat(c.z), L::splat(c.w)]
}

/// glam's `Mat4 * Vec4` (SSE2, and NEON alike) of `(x, y, z, 1)` lane by lane, the matrix given by its columns:
/// `((x_axis·x + y_axis·y) + z_axis·z) + w_axis·1`, component by component, no fused multiply-add.
#[inline(always)]
fn transform<L: F32s>(cols: &[[L; 4]; 4], [x, y, z]: [L; 3]) -> [L; 4] {
    let [c0, c1, c2, c3] = cols;
    let one = L::splat(1.0);
    [
        ((c0[0] * x + c1[0] * y) + c2[0] * z) + c3[0] * one,
        ((c0[1] * x + c1[1] * y) + c2[1] * z) + c3[1] * one,
        ((c0[2] * x + c1[2] * y) + c2[2] * z) + c3[2] * one,
        ((c0[3] * x + c1[3] * y) + c2[3] * z) + c3[3] * one,
    ]
}

/// A group's outcodes, as [`Head`] words, and the lanes inside every clip plane.
struct Code<L: F32s> {
    /// `code_word(clip::outcode(..))` of each lane, as the bits of an `f32` lane.
    word: L,
    /// The lanes whose outcode has no `CLIP_MASK` or `INVALID` bit.
    inside: L::Mask,
}

/// `clip::outcode` of each lane: `INVALID` alone for a non-finite lane, else a bit per plane where `!(d >= 0)`,
/// each distance `d` made with that function's float operations (its `Vec4` lanes, one plane at a time). The
/// bits are summed as `f32` powers of two (exact, in any order) and converted to the word.
#[inline(always)]
fn outcode<L: F32s>(hx: L, hy: L, hz: L, hw: L, (w, h): (L, L), (wg, hg): (L, L)) -> Code<L> {
    let zero = L::splat(0.0);
    let gw = L::splat(GUARD_BAND) * hw;
    // Bit `k` of the code is plane `k`'s `!(d >= 0)`, that is `!(0 <= d)`: outside, or NaN.
    let planes = [
        // Near, far, w, guard left (`d1`).
        hz - zero,
        hw - hz,
        hw - L::splat(W_MIN),
        hx - -gw,
        // Guard right, top, bottom, image left (`d2`: `size·w + v − u`).
        (wg * hw + zero) - hx,
        (zero * hw + hy) - -gw,
        (hg * hw + zero) - hy,
        (zero * hw + hx) - zero,
        // Image right, top, bottom (`d3`).
        w * hw - hx,
        hy - zero,
        h * hw - hy,
    ];
    const _: () = assert!(VIEW.trailing_zeros() == 7 && INVALID == 1 << 15);
    let mut clip = zero;
    let mut view = zero;
    for (bit, &d) in planes.iter().enumerate() {
        let b = L::splat(code_word(1 << bit) as f32).keep(zero.not_le(d));
        if bit < 7 {
            clip = clip + b;
        } else {
            view = view + b;
        }
    }
    let valid = hx.is_finite() & hy.is_finite() & hz.is_finite() & hw.is_finite();
    let word = L::select(
        valid,
        L::from_bits((clip + view).to_i32()),
        L::splat(f32::from_bits(code_word(INVALID))),
    );
    Code {
        word,
        inside: clip.lt(L::splat(1.0)) & valid,
    }
}

/// `coverage::snap(v)` of each lane as an `f32` (an integer of magnitude at most `2²⁸`), for lanes whose `v` is
/// not NaN: `r = clamp(v)·2⁸`, rounded half away from zero.
///
/// `snap` rounds `r` in `f64`, as `trunc(r ± 0.5)` (exact there). Here, in `f32`: `r` is exact (a power-of-two
/// scale of a value below `2²⁰`), and so are its truncation `t`, `frac = r − t` (`|frac| < 1`) and `2·frac`,
/// whose truncation is `1` where `frac >= ½`, `−1` where `frac <= −½` and `0` elsewhere; `t ± 1` is exact
/// whenever `frac` is not zero (then `|r| < 2²³`). So `t + trunc(2·frac)` is the same integer.
#[inline(always)]
fn snap<L: F32s>(v: L) -> L {
    // `clamp`'s result for every `v` but NaN (x86's `max` then `min`).
    let c = v.max(L::splat(-MAX_COORD)).min(L::splat(MAX_COORD));
    let r = c * L::splat((1u32 << SUBPIXEL_BITS) as f32);
    let t = L::from_i32(r.to_i32());
    let frac = r - t;
    t + L::from_i32((frac + frac).to_i32())
}

/// Screen-space triangles (pixel units) as vertices `(X, Y, 0.5, 1)`, three per triangle.
pub(crate) fn from_screen(triangles: &[[[f32; 2]; 3]], width: u32, height: u32) -> Vertices {
    let (w, h) = (width as f32, height as f32);
    let (head, (depth, pos)) = triangles
        .iter()
        .flatten()
        .map(|&[x, y]| Projected::new(Vec4::new(x, y, 0.5, 1.0), w, h).parts())
        .unzip();
    Vertices { head, depth, pos }
}

#[cfg(test)]
mod tests {
    use glam::Vec3;

    use super::*;
    use crate::camera::Projection;
    use crate::raster::clip::CLIP_MASK;
    use crate::wide::{F32x4, F32xN, Width};

    /// How many vertices a check saw inside, clipped and invalid.
    #[derive(Debug, Default, Clone, Copy)]
    struct Seen {
        inside: usize,
        clipped: usize,
        invalid: usize,
    }

    /// The scalar stage as it was written before the kernel: glam's `Mat4 * Vec4`, then `Projected::new`
    /// (`clip::outcode`, the divides, `coverage::snap`), one vertex at a time.
    fn reference(m: &Mat4, p: [f32; 3], (width, height): (f32, f32)) -> Projected {
        Projected::new(*m * Vec4::new(p[0], p[1], p[2], 1.0), width, height)
    }

    /// Every head, depth and position of `got` is the reference's, bit for bit (up to the unspecified bits of
    /// a NaN).
    fn check(
        got: &Vertices,
        positions: &[[f32; 3]],
        m: &Mat4,
        size: (f32, f32),
        name: &str,
    ) -> Seen {
        assert_eq!(got.len(), positions.len(), "{name}");
        let mut seen = Seen::default();
        for (i, &p) in positions.iter().enumerate() {
            let want = reference(m, p, size);
            let v = got.get(i);
            let what = format!("{name}, vertex {i}: {p:?}");
            assert_eq!(v.head.fixed, want.head.fixed, "{what}");
            assert_eq!(v.head.inv_w.to_bits(), want.head.inv_w.to_bits(), "{what}");
            assert_eq!(v.head.code, want.head.code, "{what}");
            assert_eq!(v.head.pad, 0, "{what}");
            assert_eq!(v.depth.to_bits(), want.depth.to_bits(), "{what}");
            // A NaN's sign and payload are not specified (the compiler may swap the operands of a product, or
            // drop a product by one); such a vertex is `INVALID` and its position never read.
            let bits = |v: Vec4| {
                v.to_array()
                    .map(|c| if c.is_nan() { 0 } else { c.to_bits() })
            };
            assert_eq!(bits(v.pos), bits(want.pos), "{what}");
            assert_eq!(v.pos.is_nan_mask(), want.pos.is_nan_mask(), "{what}");
            match want.head.code {
                c if c & INVALID != 0 => seen.invalid += 1,
                c if c & CLIP_MASK != 0 => seen.clipped += 1,
                _ => seen.inside += 1,
            }
        }
        seen
    }

    /// The stage over `positions` at every lane type (the scalar kernel, four lanes, the portable eight and
    /// sixteen, and the widest eight and sixteen this CPU runs), each checked against the reference; above
    /// `PARALLEL_MIN` vertices in parallel jobs. Returns what the scalar check saw.
    fn every_width(positions: &[[f32; 3]], m: &Mat4, size: (f32, f32)) -> Seen {
        let seen = check(
            &project(positions, m, size, |k| k.run::<f32>()),
            positions,
            m,
            size,
            "scalar",
        );
        check(
            &project(positions, m, size, |k| k.run::<F32x4>()),
            positions,
            m,
            size,
            "4 lanes",
        );
        let portable8 = project(positions, m, size, |k| k.run::<F32xN<8>>());
        check(&portable8, positions, m, size, "8 portable lanes");
        let portable16 = project(positions, m, size, |k| k.run::<F32xN<16>>());
        check(&portable16, positions, m, size, "16 portable lanes");
        let eight = project(positions, m, size, |k| wide::run(Width::Eight, k));
        check(&eight, positions, m, size, "8 lanes");
        let sixteen = project(positions, m, size, |k| wide::run(Width::Sixteen, k));
        check(&sixteen, positions, m, size, "16 lanes");
        seen
    }

    /// Random positions in front of, around and behind the eye, on and near every clip plane's scale, huge,
    /// tiny, infinite and NaN, through perspective and orthographic cameras: every width's heads, depths and
    /// positions are the reference's, in parallel jobs and on the calling thread, groups and the vertices left
    /// over.
    #[test]
    fn every_width_equals_the_scalar_stage() {
        let mut rand = crate::raster::test_util::uniform(0x2545_f491_4f6c_dd1du64);
        let special = [
            f32::NAN,
            f32::INFINITY,
            -f32::INFINITY,
            0.0,
            -0.0,
            1e30,
            -1e30,
            1e-30,
        ];
        let (width, height) = (193u32, 157u32);
        let size = (width as f32, height as f32);
        let cameras = [
            Camera {
                near: 0.05,
                ..Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 50.0 })
            },
            Camera::framing(Vec3::ZERO, 1.0, Projection::Orthographic { height: 2.5 }),
        ];
        let mut seen = Seen::default();
        for camera in &cameras {
            let m = viewport(width, height) * camera.view_projection(size.0 / size.1);
            // 4000 groups of eight, and thirteen more: parallel jobs and a remainder.
            let positions: Vec<[f32; 3]> = (0..4000 * 8 + 13)
                .map(|i| {
                    std::array::from_fn(|_| {
                        let r = rand();
                        if (i / 8) % 7 == 0 && r < 0.05 {
                            special[(rand() * special.len() as f64) as usize % special.len()]
                        } else {
                            let scale = 10f64.powf(rand() * 4.0 - 2.0);
                            ((rand() * 2.0 - 1.0) * scale) as f32
                        }
                    })
                })
                .collect();
            let s = every_width(&positions, &m, size);
            // On the calling thread, with a remainder at every width.
            every_width(&positions[..1000 + 7], &m, size);
            seen.inside += s.inside;
            seen.clipped += s.clipped;
            seen.invalid += s.invalid;
        }
        assert!(
            seen.inside > 5000 && seen.clipped > 5000 && seen.invalid > 100,
            "{seen:?}"
        );
    }

    /// Positions exactly on and one step either side of every plane (near `z = 0` and `−0`, far `z = w`, `w =
    /// W_MIN`, the guard band and image edges), snaps exactly halfway between two steps of the grid, `w` of
    /// zero, below zero (behind the eye), tiny and huge, infinities and NaN: through matrices that pass them
    /// straight through (`w = 1`, and `w = z`), every width gives the reference's bits.
    #[test]
    fn every_width_equals_the_scalar_stage_on_the_planes() {
        let (width, height) = (193u32, 157u32);
        let size = (width as f32, height as f32);
        let around = |v: f32| [v.next_down(), v, v.next_up()];
        let step = 1.0 / 256.0;
        let mut xy = vec![
            0.0,
            -0.0,
            0.5 * step,
            -0.5 * step,
            1.5 * step,
            -2.5 * step,
            100.0 + 0.5 * step,
            -100.0 - 0.5 * step,
            16_384.0 + 0.5 * step,
            -16_384.0 - 0.5 * step,
            MAX_COORD,
            -MAX_COORD * 2.0,
            1e30,
            -1e30,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for edge in [
            size.0,
            size.1,
            -GUARD_BAND,
            size.0 + GUARD_BAND,
            size.1 + GUARD_BAND,
        ] {
            xy.extend(around(edge));
        }
        let mut z = vec![-1.0, 0.5, 2.0, 1e-30, -1e-30, 1e30, f32::INFINITY, f32::NAN];
        z.extend(around(0.0));
        z.push(-0.0);
        z.extend(around(1.0));
        z.extend(around(W_MIN));
        let mut positions = Vec::new();
        for &x in &xy {
            for &y in &xy {
                for &z in &z {
                    positions.push([x, y, z]);
                }
            }
        }
        // `(x, y, z, 1)`, and `(x, y, z, z)`.
        let w_is_z = Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(0.0, 0.0, 1.0, 1.0), Vec4::ZERO);
        for m in [Mat4::IDENTITY, w_is_z] {
            let seen = every_width(&positions, &m, size);
            assert!(
                seen.inside > 100 && seen.clipped > 1000 && seen.invalid > 1000,
                "{seen:?}"
            );
        }
    }

    /// A revolved mesh through `project_mesh` at every width this CPU runs: the reference's vertices.
    #[test]
    fn project_mesh_at_every_width_equals_the_scalar_stage() {
        let profile = crate::Shape::parse("sphere").unwrap().profile(33);
        let (mesh, _) = crate::revolve(&profile, &crate::RevolveOptions::default()).unwrap();
        let camera = Camera::framing(Vec3::ZERO, 1.0, Projection::Perspective { fov_y_deg: 50.0 });
        let (width, height) = (301u32, 203u32);
        let m = viewport(width, height) * camera.view_projection(width as f32 / height as f32);
        for lanes in Lanes::supported() {
            let got = project_mesh(&mesh, &camera, width, height, lanes);
            let size = (width as f32, height as f32);
            let seen = check(&got, &mesh.positions, &m, size, lanes.name());
            assert!(seen.inside > 1000, "{seen:?}");
        }
    }
}
