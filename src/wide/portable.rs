//! `N` lanes as arrays, for any target: the eight- and sixteen-lane types where x86-64's AVX2 and AVX-512 are
//! not there, and (in the tests) the reference the intrinsics are checked against. Each method is its scalar
//! operation lane by lane, so it is every width's operation by definition.

#![allow(unsafe_code)] // `load_unchecked` only
// On x86-64 only the tests use the arrays.
#![cfg_attr(target_arch = "x86_64", allow(dead_code))]

use std::mem::MaybeUninit;
use std::ops::{Add, BitAnd, Div, Mul, Neg, Sub};

use super::one::trunc_i32;
use super::{F32s, Mask};

/// `N` `f32` lanes in an array.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct F32xN<const N: usize>(pub(crate) [f32; N]);

/// A mask of `N` lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct M32xN<const N: usize>([bool; N]);

/// `N` `f64` lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct F64xN<const N: usize>([f64; N]);

/// `N` `i32` lanes.
#[derive(Debug, Clone, Copy)]
pub(crate) struct I32xN<const N: usize>([i32; N]);

impl<const N: usize> Mask for M32xN<N> {
    #[inline(always)]
    fn bits(self) -> u32 {
        (0..N).fold(0, |b, i| b | u32::from(self.0[i]) << i)
    }
}

impl<const N: usize> BitAnd for M32xN<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        M32xN(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl<const N: usize> Mul for F64xN<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        F64xN(std::array::from_fn(|i| self.0[i] * o.0[i]))
    }
}

impl<const N: usize> Div for F64xN<N> {
    type Output = Self;
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        F64xN(std::array::from_fn(|i| self.0[i] / o.0[i]))
    }
}

macro_rules! op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for F32xN<N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                F32xN(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}
op!(Add, add, +);
op!(Sub, sub, -);
op!(Mul, mul, *);
op!(Div, div, /);

impl<const N: usize> Neg for F32xN<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        F32xN(self.0.map(|v| -v))
    }
}

impl<const N: usize> F32xN<N> {
    /// Lane `i` is `f(self[i], o[i])`.
    #[inline(always)]
    fn zip<T>(self, o: Self, f: impl Fn(f32, f32) -> T) -> [T; N] {
        std::array::from_fn(|i| f(self.0[i], o.0[i]))
    }
}

impl<const N: usize> F32s for F32xN<N> {
    const LANES: usize = N;
    type Mask = M32xN<N>;
    type Array = [f32; N];
    type F64 = F64xN<N>;
    type I32 = I32xN<N>;

    #[inline(always)]
    fn splat(v: f32) -> Self {
        F32xN([v; N])
    }
    #[inline(always)]
    fn from_array(a: [f32; N]) -> Self {
        F32xN(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f32; N] {
        self.0
    }
    #[inline(always)]
    fn from_slice(s: &[f32]) -> Self {
        F32xN(s[..N].try_into().expect("N values"))
    }
    #[inline(always)]
    unsafe fn load_unchecked(buf: &[f32], at: usize) -> Self {
        debug_assert!(at + N <= buf.len());
        // SAFETY: the caller's promise, `at + N <= buf.len()`; the read is unaligned.
        F32xN(unsafe { buf.as_ptr().add(at).cast::<[f32; N]>().read_unaligned() })
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F32xN(self.0.map(f32::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        F32xN(self.zip(o, |a, b| if a > b { a } else { b }))
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        F32xN(self.zip(o, |a, b| if a < b { a } else { b }))
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M32xN<N> {
        M32xN(self.zip(o, |a, b| a > b))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M32xN<N> {
        M32xN(self.zip(o, |a, b| a < b))
    }
    #[inline(always)]
    fn not_le(self, o: Self) -> M32xN<N> {
        M32xN(self.zip(o, |a, b| a.partial_cmp(&b).is_none_or(|c| c.is_gt())))
    }
    #[inline(always)]
    fn is_finite(self) -> M32xN<N> {
        M32xN(self.0.map(|v| v.abs() < f32::INFINITY))
    }
    #[inline(always)]
    fn keep(self, m: M32xN<N>) -> Self {
        F32xN(std::array::from_fn(
            |i| if m.0[i] { self.0[i] } else { 0.0 },
        ))
    }
    #[inline(always)]
    fn select(m: M32xN<N>, a: Self, b: Self) -> Self {
        F32xN(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    fn to_f64(self) -> F64xN<N> {
        F64xN(self.0.map(f64::from))
    }
    #[inline(always)]
    fn from_f64(v: F64xN<N>) -> Self {
        F32xN(v.0.map(|v| v as f32))
    }
    #[inline(always)]
    fn store_f64(v: F64xN<N>, out: &mut [MaybeUninit<f64>]) {
        for (d, v) in out.iter_mut().zip(v.0) {
            d.write(v);
        }
    }
    #[inline(always)]
    fn to_i32(self) -> I32xN<N> {
        I32xN(self.0.map(trunc_i32))
    }
    #[inline(always)]
    fn from_i32(v: I32xN<N>) -> Self {
        F32xN(v.0.map(|i| i as f32))
    }
    #[inline(always)]
    fn to_bits(self) -> I32xN<N> {
        I32xN(self.0.map(|v| v.to_bits() as i32))
    }
    #[inline(always)]
    fn from_bits(v: I32xN<N>) -> Self {
        F32xN(v.0.map(|i| f32::from_bits(i as u32)))
    }
}
