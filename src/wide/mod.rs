//! The lane layer: `f32` lanes of every width the kernels run at, with exactly the operations they use, so that
//! each kernel (normalisation, the specular power, Blinn-Phong, the resolves) is written once, generic over
//! [`F32s`], and runs one, four, eight or sixteen pixels at a time.
//!
//! | width | type          | x86-64                    | any other target        |
//! |-------|---------------|---------------------------|-------------------------|
//! | 1     | `f32`         | scalar                    | scalar                  |
//! | 4     | [`F32x4`]     | glam's `Vec4` (SSE2)      | glam's `Vec4`           |
//! | 8     | [`F32x8`]     | AVX2 (`x8.rs`)            | arrays (`portable.rs`)  |
//! | 16    | [`F32x16`]    | AVX-512F (`x16.rs`)       | arrays (`portable.rs`)  |
//!
//! # Rules
//!
//! - **One IEEE operation per method, the same at every width.** `+ − × ÷` and `sqrt` are correctly rounded at
//!   every width, no width fuses a multiply-add, and the few operations IEEE leaves open are defined here and
//!   implemented alike: [`F32s::max`] and [`F32s::min`] are x86's (`a > b ? a : b`, so a NaN or an equal zero
//!   gives the *second* operand), a failed [`F32s::keep`] lane is `+0`, and [`F32s::to_i32`] of a NaN or of a
//!   value outside the `i32` range is `i32::MIN` (x86's truncating conversion). So a kernel gives the same bits
//!   at every width, by construction.
//! - **Entered through a trampoline.** A kernel is a [`Kernel`]; [`run`] calls it at a [`Width`] through one
//!   `#[target_feature]` function per width (after checking the CPU once more), so everything the kernel inlines
//!   is compiled for that instruction set. Every method and every generic kernel is `#[inline(always)]` for that
//!   reason: a call left out of line would be compiled without the wide instructions.
//! - **The crate's intrinsics and their `unsafe` live here**, and only here among the lighting code: the AVX2
//!   and AVX-512 methods (`x8.rs`, `x16.rs`, each sound because a value of those types is only ever made inside
//!   a kernel [`run`] entered at that width, see `x8.rs`) and the unchecked loads
//!   ([`F32s::load_unchecked`], each with its `# Safety`). The other `unsafe` of the crate is listed in
//!   `src/raster/mod.rs`.

mod bucket8;
mod one;
mod portable;
mod vec3;
mod x16;
mod x4;
mod x8;

use std::mem::MaybeUninit;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

pub(crate) use bucket8::Buckets;
#[cfg(test)]
pub(crate) use portable::F32xN;
pub(crate) use vec3::{
    V3, add3, dot, length, mul3, normalize, normalize_with_length, splat3, sub3,
};
pub(crate) use x4::F32x4;

/// A width a kernel runs at: how many `f32` lanes its values hold.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Width {
    /// One value at a time (`f32`): the scalar path, the same kernel at width 1.
    One,
    /// Four lanes (`F32x4`).
    Four,
    /// Eight lanes (`F32x8`): AVX2 on x86-64.
    Eight,
    /// Sixteen lanes (`F32x16`): AVX-512F on x86-64.
    Sixteen,
}

/// A computation written once for every width: [`run`] calls `run::<L>` with the lane type of the width asked
/// for, compiled for that width's instruction set. The method must be `#[inline(always)]` (as must everything it
/// calls on lanes), so that its body is compiled inside the trampoline.
pub(crate) trait Kernel {
    /// What the kernel returns.
    type Output;
    /// The kernel at lane type `L`.
    fn run<L: F32s>(self) -> Self::Output;
}

/// Runs `kernel` at `width`: the trampoline of that width. A width the CPU lacks runs at the widest narrower one
/// it has (the frame plan never asks for one; this keeps the wide types sound whatever the caller passes).
#[inline]
pub(crate) fn run<K: Kernel>(width: Width, kernel: K) -> K::Output {
    match width {
        Width::One => kernel.run::<f32>(),
        Width::Four => kernel.run::<F32x4>(),
        Width::Eight | Width::Sixteen => wide(width, kernel),
    }
}

/// [`run`] at eight or sixteen lanes, where the CPU has them.
#[cfg(target_arch = "x86_64")]
#[allow(unsafe_code)]
fn wide<K: Kernel>(width: Width, kernel: K) -> K::Output {
    if width == Width::Sixteen && std::arch::is_x86_feature_detected!("avx512f") {
        // SAFETY: the CPU has AVX-512F, checked just above.
        return unsafe { x16::enter(kernel) };
    }
    if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has AVX2, checked just above.
        return unsafe { x8::enter(kernel) };
    }
    kernel.run::<F32x4>()
}

/// [`run`] at eight or sixteen lanes: the portable arrays.
#[cfg(not(target_arch = "x86_64"))]
fn wide<K: Kernel>(width: Width, kernel: K) -> K::Output {
    match width {
        Width::Sixteen => kernel.run::<x16::F32x16>(),
        _ => kernel.run::<x8::F32x8>(),
    }
}

/// `f32` lanes: `LANES` values that every operation treats lane by lane with the one IEEE operation the method
/// names (see the module's rules). `+`, `−`, `×`, `÷` and negation (a sign flip) are the operators.
pub trait F32s:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// How many lanes.
    const LANES: usize;
    /// A mask of lanes, made by the comparisons.
    type Mask: Mask;
    /// The lanes as an array (`[f32; LANES]`).
    type Array: Copy + AsRef<[f32]> + AsMut<[f32]>;
    /// The lanes widened to `f64` (for the specular power's large integer exponents and the vertex depths).
    type F64: Copy + Mul<Output = Self::F64> + Div<Output = Self::F64>;
    /// `i32` lanes: what [`F32s::to_i32`] and [`F32s::to_bits`] make, for the vertex stage's fixed point.
    type I32: Copy;

    /// `v` in every lane.
    fn splat(v: f32) -> Self;
    /// Lane `i` is `a[i]`.
    fn from_array(a: Self::Array) -> Self;
    /// The lanes in order.
    fn to_array(self) -> Self::Array;
    /// Lane `i` is `s[i]`; panics if `s` is shorter than `LANES`.
    fn from_slice(s: &[f32]) -> Self;
    /// Lane `i` is `buf[at + i]`, with no bounds check (a debug assertion only): for loops whose bounds are
    /// asserted once, outside (a check per load costs a twentieth of a resolve).
    ///
    /// # Safety
    /// `at + LANES <= buf.len()`.
    #[allow(unsafe_code)]
    unsafe fn load_unchecked(buf: &[f32], at: usize) -> Self;

    /// The correctly rounded square root.
    fn sqrt(self) -> Self;
    /// `self > o ? self : o` (x86's `max`: a NaN in either, or two zeros, give `o`).
    fn max(self, o: Self) -> Self;
    /// `self < o ? self : o` (x86's `min`: a NaN in either, or two zeros, give `o`).
    fn min(self, o: Self) -> Self;
    /// `self > o`, ordered (false for a NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// `self < o`, ordered (false for a NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// `!(self <= o)`: true where `self > o` or either is NaN.
    fn not_le(self, o: Self) -> Self::Mask;
    /// `|self| < ∞` (false for an infinity or a NaN).
    fn is_finite(self) -> Self::Mask;
    /// `self` in the lanes of `m`, `+0` in the others.
    fn keep(self, m: Self::Mask) -> Self;
    /// `a` in the lanes of `m`, `b` in the others.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;

    /// Each lane exactly as an `f64`.
    fn to_f64(self) -> Self::F64;
    /// Each `f64` lane rounded to the nearest `f32` (what `as f32` does).
    fn from_f64(v: Self::F64) -> Self;
    /// Writes `out[i]` = `f64` lane `i` for the first `min(LANES, out.len())` lanes.
    fn store_f64(v: Self::F64, out: &mut [MaybeUninit<f64>]);

    /// Each lane truncated toward zero to an `i32`, and `i32::MIN` for a NaN or a lane outside the `i32` range
    /// (x86's `cvttps2dq`, not Rust's saturating `as i32`).
    fn to_i32(self) -> Self::I32;
    /// Each `i32` lane rounded to the nearest `f32`, ties to even (what `as f32` does).
    fn from_i32(v: Self::I32) -> Self;
    /// Each lane's bits as an `i32` (a bit cast, what `to_bits` does).
    fn to_bits(self) -> Self::I32;
    /// Each `i32` lane's bits as an `f32` (a bit cast, what `from_bits` does).
    fn from_bits(v: Self::I32) -> Self;

    /// `f` of each lane, one at a time (for what has no lane form: `powf`).
    #[inline(always)]
    fn map(self, f: impl Fn(f32) -> f32) -> Self {
        let mut a = self.to_array();
        for v in a.as_mut() {
            *v = f(*v);
        }
        Self::from_array(a)
    }

    /// Writes `out[i] = [r[i], g[i], b[i]]` for the first `min(LANES, out.len())` pixels: the lanes of three
    /// channels transposed into interleaved pixels.
    #[inline(always)]
    fn store_rgb([r, g, b]: [Self; 3], out: &mut [[f32; 3]]) {
        let (r, g, b) = (r.to_array(), g.to_array(), b.to_array());
        let (r, g, b) = (r.as_ref(), g.as_ref(), b.as_ref());
        for (i, px) in out.iter_mut().take(Self::LANES).enumerate() {
            *px = [r[i], g[i], b[i]];
        }
    }

    /// Lane `i` of the `k`th vector is `s[i][k]`: the first `LANES` records of three values transposed into
    /// lanes (the inverse of [`F32s::store_rgb`]); panics if `s` is shorter than `LANES`.
    #[inline(always)]
    fn load_rows3(s: &[[f32; 3]]) -> [Self; 3] {
        let mut a = [Self::splat(0.0).to_array(); 3];
        for (i, p) in s[..Self::LANES].iter().enumerate() {
            for k in 0..3 {
                a[k].as_mut()[i] = p[k];
            }
        }
        a.map(Self::from_array)
    }

    /// Writes `out[i] = [v[0][i], v[1][i], v[2][i], v[3][i]]` for the first `min(LANES, out.len())` lanes: four
    /// vectors of lanes transposed into records of four values.
    #[inline(always)]
    fn store_rows4(v: [Self; 4], out: &mut [MaybeUninit<[f32; 4]>]) {
        let v = v.map(Self::to_array);
        for (i, row) in out.iter_mut().take(Self::LANES).enumerate() {
            row.write([
                v[0].as_ref()[i],
                v[1].as_ref()[i],
                v[2].as_ref()[i],
                v[3].as_ref()[i],
            ]);
        }
    }
}

/// A lane mask made by a comparison of [`F32s`].
pub trait Mask: Copy + BitAnd<Output = Self> {
    /// Bit `i` set where lane `i` is.
    fn bits(self) -> u32;
    /// Whether any lane is set.
    #[inline(always)]
    fn any(self) -> bool {
        self.bits() != 0
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use portable::F32xN;

    /// A kernel touching every operation, run at every width the CPU has: each lane equals the scalar kernel
    /// (width 1) of that lane, bit for bit, NaNs, infinities and signed zeros included; and the portable arrays
    /// equal the intrinsics.
    struct Every<'a>(&'a [f32], &'a [f32]);

    impl Kernel for Every<'_> {
        type Output = (usize, Vec<u32>);
        #[inline(always)]
        fn run<L: F32s>(self) -> (usize, Vec<u32>) {
            (L::LANES, every::<L>(self.0, self.1))
        }
    }

    #[inline(always)]
    fn every<L: F32s>(a: &[f32], b: &[f32]) -> Vec<u32> {
        let mut out = Vec::new();
        for (a, b) in a.chunks_exact(L::LANES).zip(b.chunks_exact(L::LANES)) {
            let (x, y) = (L::from_slice(a), L::from_slice(b));
            // SAFETY: `a` holds `LANES` values.
            #[allow(unsafe_code)]
            let x2 = unsafe { L::load_unchecked(a, 0) };
            let f64s = L::from_f64(x.to_f64() * y.to_f64());
            let vals = [
                x + y,
                x - y,
                x * y,
                x / y,
                -x,
                x.sqrt(),
                x.max(y),
                x.min(y),
                x.keep(x.gt(y)),
                x.keep(x.lt(y) & y.is_finite()),
                L::select(x.not_le(y), x, y),
                f64s,
                x2.map(|v| v * 0.5),
                L::splat(a[0]),
            ];
            let masks = [x.gt(y), x.lt(y), x.not_le(y), x.is_finite()];
            for v in vals {
                out.extend(v.to_array().as_ref().iter().map(|v| v.to_bits()));
            }
            for m in masks {
                out.push(m.bits());
            }
            let mut rgb = vec![[0.0; 3]; L::LANES];
            L::store_rgb([x, y, x * y], &mut rgb);
            out.extend(rgb.iter().flatten().map(|v| v.to_bits()));
        }
        out
    }

    fn values() -> (Vec<f32>, Vec<f32>) {
        let special = [
            0.0,
            -0.0,
            1.0,
            -1.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MIN_POSITIVE,
            1e-40,
            3.5,
            f32::MAX,
            -2.25,
        ];
        let mut a = Vec::new();
        let mut b = Vec::new();
        for (i, &x) in special.iter().enumerate() {
            for (j, &y) in special.iter().enumerate() {
                a.push(x * (1.0 + i as f32 / 64.0));
                b.push(y * (1.0 + j as f32 / 32.0));
            }
        }
        // A multiple of 16 lanes.
        while a.len() % 16 != 0 {
            a.push(0.75);
            b.push(-0.0);
        }
        (a, b)
    }

    /// Every width gives the scalar bits, lane by lane; the masks' bits are the scalar ones, packed.
    #[test]
    fn every_width_gives_the_scalar_bits() {
        let (a, b) = values();
        let (_, one) = Every(&a, &b).run::<f32>();
        let regroup = |lanes: usize, v: &[u32]| -> Vec<u32> {
            // Per chunk of `lanes` scalar results: 14 values, 4 masks, 3 channels per lane.
            let per = 14 + 4 + 3;
            let mut out = Vec::new();
            for c in 0..a.len() / lanes {
                let chunk = &v[c * per * lanes..(c + 1) * per * lanes];
                let mut wide = vec![0u32; per * lanes];
                for i in 0..lanes {
                    let s = &chunk[i * per..(i + 1) * per];
                    for k in 0..14 {
                        wide[k * lanes + i] = s[k];
                    }
                    for k in 0..4 {
                        wide[14 * lanes + k] |= s[14 + k] << i;
                    }
                    for k in 0..3 {
                        wide[14 * lanes + 4 + 3 * i + k] = s[18 + k];
                    }
                }
                wide.truncate(14 * lanes + 4 + 3 * lanes);
                out.extend(wide);
            }
            out
        };
        // The scalar `splat(a[0])` of a lane is its own value, not the chunk's first: compare all but it.
        let check = |(lanes, got): (usize, Vec<u32>), name: &str| {
            let want = regroup(lanes, &one);
            let per = 14 * lanes + 4 + 3 * lanes;
            for (c, (g, w)) in got.chunks(per).zip(want.chunks(per)).enumerate() {
                assert_eq!(g[..13 * lanes], w[..13 * lanes], "{name}, chunk {c}");
                assert_eq!(g[14 * lanes..], w[14 * lanes..], "{name}, chunk {c}");
            }
        };
        check(Every(&a, &b).run::<F32x4>(), "4 lanes");
        check(Every(&a, &b).run::<F32xN<8>>(), "8 portable lanes");
        check(Every(&a, &b).run::<F32xN<16>>(), "16 portable lanes");
        // At the widest the CPU has up to eight, and sixteen.
        check(run(Width::Eight, Every(&a, &b)), "8 lanes");
        check(run(Width::Sixteen, Every(&a, &b)), "16 lanes");
    }
}

#[cfg(test)]
mod conversion_tests {
    use std::mem::MaybeUninit;

    use super::*;
    use portable::F32xN;

    /// What [`Ops`] records of one lane: every new operation's result, as bits.
    const PER_LANE: usize = 14;

    /// A kernel over the conversions, bit casts, the `f64` divide and store, and the record loads and
    /// stores: per lane (element `j` of the inputs), every result as bits, so that every width's records can be
    /// compared with the scalar kernel's one by one.
    struct Ops<'a>(&'a [f32], &'a [f32]);

    impl Kernel for Ops<'_> {
        type Output = Vec<[u64; PER_LANE]>;
        #[inline(always)]
        fn run<L: F32s>(self) -> Vec<[u64; PER_LANE]> {
            let (a, b) = (self.0, self.1);
            let triples: Vec<[f32; 3]> = a.iter().zip(b).map(|(&x, &y)| [x, y, -x]).collect();
            let mut out = Vec::new();
            for c in 0..a.len() / L::LANES {
                let at = c * L::LANES;
                let (x, y) = (L::from_slice(&a[at..]), L::from_slice(&b[at..]));
                let bits = |v: L| {
                    v.to_array()
                        .as_ref()
                        .iter()
                        .map(|v| u64::from(v.to_bits()))
                        .collect::<Vec<_>>()
                };
                let ti = bits(L::from_bits(x.to_i32()));
                let fi = bits(L::from_i32(x.to_bits()));
                let round_trip = bits(L::from_bits(x.to_bits()));
                let trunc = bits(L::from_i32(x.to_i32()));
                let mut q = vec![MaybeUninit::uninit(); L::LANES];
                L::store_f64(x.to_f64() / y.to_f64(), &mut q);
                let [r0, r1, r2] = L::load_rows3(&triples[at..at + L::LANES]);
                let mut rows = vec![MaybeUninit::uninit(); L::LANES];
                L::store_rows4([r2, r1, r0, L::from_bits(x.to_i32())], &mut rows);
                // A short destination: only its records (values) are written.
                let short = L::LANES - 1;
                let mut rows_short = vec![MaybeUninit::uninit(); short];
                L::store_rows4([r0, r1, r2, y], &mut rows_short);
                let mut q_short = vec![MaybeUninit::uninit(); short];
                L::store_f64(y.to_f64(), &mut q_short);
                for i in 0..L::LANES {
                    // SAFETY: the stores above wrote their first `LANES` (or `short`) elements.
                    #[allow(unsafe_code)]
                    let (q, row) = unsafe { (q[i].assume_init(), rows[i].assume_init()) };
                    #[allow(unsafe_code)]
                    let (row_short, q_short) = if i < short {
                        unsafe { (rows_short[i].assume_init(), q_short[i].assume_init()) }
                    } else {
                        (
                            [a[at + i], b[at + i], -a[at + i], b[at + i]],
                            f64::from(b[at + i]),
                        )
                    };
                    let row = row.map(|v| u64::from(v.to_bits()));
                    let row_short = row_short.map(|v| u64::from(v.to_bits()));
                    out.push([
                        ti[i],
                        fi[i],
                        round_trip[i],
                        trunc[i],
                        q.to_bits(),
                        row[0],
                        row[1],
                        row[2],
                        row[3],
                        row_short[0],
                        row_short[1],
                        row_short[2],
                        row_short[3],
                        q_short.to_bits(),
                    ]);
                }
            }
            out
        }
    }

    /// Edge values of the conversions: signed zeros, infinities, NaN, halfway fractions, the ends of the `i32`
    /// range and just past them, and bit patterns that are awkward integers (`2²⁴ + 1`, `i32::MAX`, ...).
    fn values() -> Vec<f32> {
        let mut v = vec![
            0.0,
            -0.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            -f32::NAN,
            0.5,
            -0.5,
            1.5,
            -1.5,
            2.5,
            -2.5,
            0.499_999_97,
            -0.499_999_97,
            8_388_609.0,
            -8_388_609.0,
            16_777_217.0,
            2_147_483_520.0,
            -2_147_483_520.0,
            2_147_483_648.0,
            -2_147_483_648.0,
            -2_147_483_904.0,
            f32::MAX,
            f32::MIN,
            f32::MIN_POSITIVE,
            1e-40,
            -1e-40,
            3.0,
            -7.75,
        ];
        for i in [
            16_777_217,
            16_777_219,
            -16_777_217,
            -16_777_219,
            33_554_435,
            i32::MAX,
            i32::MIN,
            i32::MIN + 1,
            0x7fff_ffc0,
            -0x7fff_ffc0,
            1,
            -1,
        ] {
            v.push(f32::from_bits(i as u32));
        }
        v
    }

    /// Every pair of edge values (`a` against `b`), padded to a multiple of sixteen lanes.
    fn pairs() -> (Vec<f32>, Vec<f32>) {
        let v = values();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for &x in &v {
            for &y in &v {
                a.push(x);
                b.push(y);
            }
        }
        while a.len() % 16 != 0 {
            a.push(0.25);
            b.push(-0.0);
        }
        (a, b)
    }

    /// The scalar operations are what their docs say: x86's truncation (`i32::MIN` out of range), `as f32`'s
    /// rounding (ties to even), bit casts.
    #[test]
    fn scalar_conversions_are_defined() {
        let t = <f32 as F32s>::to_i32;
        assert_eq!(t(2.5), 2);
        assert_eq!(t(-2.5), -2);
        assert_eq!(t(-0.0), 0);
        assert_eq!(t(0.499_999_97), 0);
        assert_eq!(t(2_147_483_520.0), 2_147_483_520);
        assert_eq!(t(-2_147_483_648.0), i32::MIN);
        for v in [
            2_147_483_648.0,
            -2_147_483_904.0,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
            f32::MAX,
        ] {
            assert_eq!(t(v), i32::MIN, "{v}");
        }
        // x86's instruction (on x86-64) and the portable definition agree.
        for v in values() {
            assert_eq!(t(v), one::trunc_i32(v), "{v}");
        }
        let f = <f32 as F32s>::from_i32;
        assert_eq!(f(16_777_217), 16_777_216.0);
        assert_eq!(f(16_777_219), 16_777_220.0);
        assert_eq!(f(-16_777_217), -16_777_216.0);
        assert_eq!(f(i32::MAX), 2_147_483_648.0);
        assert_eq!(f(i32::MIN), -2_147_483_648.0);
        assert_eq!(<f32 as F32s>::to_bits(-0.0), i32::MIN);
        assert_eq!(
            <f32 as F32s>::from_bits(0x3f80_0000).to_bits(),
            1f32.to_bits()
        );
    }

    /// Every width's conversions, bit casts, `f64` divides and record loads and stores give the scalar
    /// bits, lane by lane.
    #[test]
    fn conversions_give_the_scalar_bits_at_every_width() {
        let (a, b) = pairs();
        let one = Ops(&a, &b).run::<f32>();
        assert_eq!(one.len(), a.len());
        let check = |got: Vec<[u64; PER_LANE]>, name: &str| {
            assert_eq!(got.len(), one.len(), "{name}");
            for (j, (g, w)) in got.iter().zip(&one).enumerate() {
                assert_eq!(g, w, "{name}: {:?} against {:?}", a[j], b[j]);
            }
        };
        check(Ops(&a, &b).run::<F32x4>(), "4 lanes");
        check(Ops(&a, &b).run::<F32xN<8>>(), "8 portable lanes");
        check(Ops(&a, &b).run::<F32xN<16>>(), "16 portable lanes");
        check(run(Width::Eight, Ops(&a, &b)), "8 lanes");
        check(run(Width::Sixteen, Ops(&a, &b)), "16 lanes");
    }
}
