//! Four `f64` lanes: the arithmetic of the lane paths ([`crate::beam_lanes`]).
//!
//! Every operation is element-wise IEEE 754 arithmetic (add, subtract,
//! multiply, divide, square root, negate, compare), each rounded once, so a
//! lane computes exactly what the scalar code computes for the same inputs
//! in the same order; never a fused multiply-add (Rust does not contract
//! `a * b + c`, and no fused intrinsic is used). The operations that are
//! not arithmetic (`abs`, `neg_where`, `max`, `min`, `select`, `transpose`,
//! the comparisons) are defined bit for bit by the plain-array type [`A4`],
//! and every other type reproduces them exactly, NaNs and signed zeros
//! included.
//!
//! The lane code is generic over [`Lane`]. The types, and why each exists:
//!
//! - [`F4`], the target's baseline lane type, the one of
//!   [`crate::exec::BeamPath::Lanes`] (used by `Serial`, the C ABI and
//!   the WASM module): an alias of one of the three below.
//! - `S4` on x86_64: two SSE2 registers (`__m128d`) through `core::arch`
//!   intrinsics. SSE2 is part of the x86_64 baseline, so no
//!   `target_feature` attribute is needed. Left to the autovectoriser, the
//!   plain arrays kept little of the long lane code in vector registers
//!   (682 instructions per beam against the scalar law's 740; BENCHMARKS.md,
//!   session 8).
//! - `W4` on wasm32 built with `simd128` (`.cargo/config.toml`): two
//!   `v128` (`f64x2`) values through `core::arch::wasm32` intrinsics, for
//!   the same reason; the web page runs this code.
//! - [`A4`], plain arrays with `#[inline(always)]` operations: the portable
//!   fallback and the baseline elsewhere (thumbv7em, other architectures,
//!   wasm32 without `simd128`); on the other targets only the unit tests
//!   use it, as the reference of the others' bits.
//! - `Y4` on x86_64: one AVX register per four lanes, used only inside
//!   functions compiled with `#[target_feature(enable = "avx2")]`
//!   ([`crate::exec::BeamPath::Avx2`]).

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::math::{Quat, Vec3};

/// Four `f64` lanes and their element-wise IEEE 754 operations.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self> + Neg<Output = Self>
{
    /// Four lane conditions.
    type Mask: Copy;
    /// The same value in every lane.
    fn splat(v: f64) -> Self;
    /// The lanes `a[0]`..`a[3]`.
    fn from_array(a: [f64; 4]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; 4];
    /// Lane-wise `self < o` (false where either is NaN).
    fn lt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self > o` (false where either is NaN).
    fn gt(self, o: Self) -> Self::Mask;
    /// Lane-wise `self <= o` (false where either is NaN).
    fn le(self, o: Self) -> Self::Mask;
    /// Lane-wise `a && b`.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise `a || b`.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The conditions as booleans.
    fn bools(m: Self::Mask) -> [bool; 4];
    /// The conditions as the low four bits (bit k: lane k). Why: a test
    /// of all four lanes is one comparison of this against `0b1111`,
    /// where the booleans take a few instructions a lane.
    #[inline(always)]
    fn bits(m: Self::Mask) -> u8 {
        let b = Self::bools(m);
        b[0] as u8 | (b[1] as u8) << 1 | (b[2] as u8) << 2 | (b[3] as u8) << 3
    }
    /// Lane-wise absolute value (the sign bit cleared, as `f64::abs`).
    fn abs(self) -> Self;
    /// `-self` (the sign bit flipped) in the lanes where `m` holds, `self`
    /// elsewhere.
    fn neg_where(self, m: Self::Mask) -> Self;
    /// Lane-wise correctly rounded square root.
    fn sqrt(self) -> Self;
    /// Lane-wise `f64::max`: the larger, or the one that is not NaN. Where
    /// `f64::max` leaves the choice open, every type takes the same: of two
    /// equal values (two zeros of either sign) `o`, of two NaNs `self`
    /// (`m = if self > o { self } else { o }`, then `self` where `m` is NaN).
    fn max(self, o: Self) -> Self;
    /// Lane-wise `f64::min`: the smaller, or the one that is not NaN; where
    /// `f64::min` leaves the choice open, as [`Lane::max`]: of two equal
    /// values `o`, of two NaNs `self`.
    fn min(self, o: Self) -> Self;
    /// `a` in the lanes where `m` holds, `b` elsewhere (bit for bit).
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// The 4 x 4 transpose of `rows`: lane k of row i becomes lane i of
    /// row k. Only data moves, so no bit changes; why: four beams' loads
    /// leave the lanes as four records of consecutive `f64`s, which a
    /// transpose in registers writes with whole-vector stores.
    #[inline(always)]
    fn transpose(rows: [Self; 4]) -> [Self; 4] {
        let a = [rows[0].to_array(), rows[1].to_array(), rows[2].to_array(), rows[3].to_array()];
        let col = |k: usize| Self::from_array([a[0][k], a[1][k], a[2][k], a[3][k]]);
        [col(0), col(1), col(2), col(3)]
    }
    /// The lanes whose bit is set in `keep` (bit k: lane k), in lane
    /// order, written to the front of `out`; the slots after them get
    /// lanes of `self` in no defined order. Only data moves, so no bit
    /// changes; why: the contact filter packs its hits at its cursor with
    /// one permutation and one store instead of a store per lane.
    #[inline(always)]
    fn compress_into(self, keep: u8, out: &mut [f64; 4]) {
        compress_by_stores(self.to_array(), keep, out);
    }
    /// [`Lane::compress_into`] for four `u32`s (the filter's particle
    /// indices).
    #[inline(always)]
    fn compress_u32_into(a: [u32; 4], keep: u8, out: &mut [u32; 4]) {
        compress_by_stores(a, keep, out);
    }
}

/// [`Lane::compress_into`] one store a lane: each lane written at the
/// cursor, which only a kept lane advances.
#[inline(always)]
fn compress_by_stores<T: Copy>(a: [T; 4], keep: u8, out: &mut [T; 4]) {
    let mut o = 0;
    for (k, &v) in a.iter().enumerate() {
        out[o & 3] = v;
        o += (keep >> k & 1) as usize;
    }
}

/// The target's baseline lane type, that of
/// [`crate::exec::BeamPath::Lanes`]: SSE2 registers on x86_64.
#[cfg(target_arch = "x86_64")]
pub(crate) type F4 = S4;

/// The target's baseline lane type, that of
/// [`crate::exec::BeamPath::Lanes`]: simd128 registers on wasm32.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub(crate) type F4 = W4;

/// The target's baseline lane type, that of
/// [`crate::exec::BeamPath::Lanes`]: plain arrays on this target.
#[cfg(not(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128"))))]
pub(crate) type F4 = A4;

/// Four `f64` lanes in plain arrays, for the compiler to vectorise as it
/// can: the portable lane type and the reference of the others' bits.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128")), allow(dead_code))]
pub struct A4(pub [f64; 4]);

/// Four lane conditions of [`A4`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128")), allow(dead_code))]
pub struct M4(pub [bool; 4]);

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for A4 {
            type Output = A4;
            #[inline(always)]
            fn $f(self, o: A4) -> A4 {
                let (a, b) = (self.0, o.0);
                A4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for A4 {
    type Output = A4;
    #[inline(always)]
    fn neg(self) -> A4 {
        A4(self.0.map(|a| -a))
    }
}

impl Lane for A4 {
    type Mask = M4;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        A4([v; 4])
    }
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        A4(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M4 {
        let (a, b) = (self.0, o.0);
        M4([a[0] < b[0], a[1] < b[1], a[2] < b[2], a[3] < b[3]])
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M4 {
        o.lt(self)
    }
    #[inline(always)]
    fn le(self, o: Self) -> M4 {
        let (a, b) = (self.0, o.0);
        M4([a[0] <= b[0], a[1] <= b[1], a[2] <= b[2], a[3] <= b[3]])
    }
    #[inline(always)]
    fn and(a: M4, b: M4) -> M4 {
        let (a, b) = (a.0, b.0);
        M4([a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]])
    }
    #[inline(always)]
    fn or(a: M4, b: M4) -> M4 {
        let (a, b) = (a.0, b.0);
        M4([a[0] | b[0], a[1] | b[1], a[2] | b[2], a[3] | b[3]])
    }
    #[inline(always)]
    fn bools(m: M4) -> [bool; 4] {
        m.0
    }
    #[inline(always)]
    fn abs(self) -> Self {
        A4(self.0.map(f64::abs))
    }
    #[inline(always)]
    fn neg_where(self, m: M4) -> Self {
        let (a, m) = (self.0, m.0);
        A4(core::array::from_fn(|k| if m[k] { -a[k] } else { a[k] }))
    }
    /// IEEE 754 `squareRoot` (libm's, correctly rounded as `f64::sqrt`).
    #[inline(always)]
    fn sqrt(self) -> Self {
        A4(self.0.map(libm::sqrt))
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let m = |x: f64, y: f64| {
            let m = if x > y { x } else { y };
            if m.is_nan() { x } else { m }
        };
        let (a, b) = (self.0, o.0);
        A4([m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2]), m(a[3], b[3])])
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        let m = |x: f64, y: f64| {
            let m = if x < y { x } else { y };
            if m.is_nan() { x } else { m }
        };
        let (a, b) = (self.0, o.0);
        A4([m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2]), m(a[3], b[3])])
    }
    #[inline(always)]
    fn select(m: M4, a: Self, b: Self) -> Self {
        A4(core::array::from_fn(|k| if m.0[k] { a.0[k] } else { b.0[k] }))
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use sse::S4;

/// Four lanes in two SSE2 registers.
#[cfg(target_arch = "x86_64")]
mod sse {
    use core::arch::x86_64::*;
    use core::ops::{Add, Div, Mul, Neg, Sub};

    use super::Lane;

    /// Four `f64` lanes in two 128-bit SSE2 registers (lanes 0, 1 and 2,
    /// 3). SSE2 is part of the x86_64 baseline: its intrinsics run on
    /// every x86_64 CPU.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct S4([__m128d; 2]);

    impl S4 {
        /// `f` on both halves.
        #[inline(always)]
        fn map(self, o: S4, f: impl Fn(__m128d, __m128d) -> __m128d) -> S4 {
            S4([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
        }
    }

    /// Both halves of a mask.
    #[inline(always)]
    fn both(a: [__m128d; 2], b: [__m128d; 2], f: impl Fn(__m128d, __m128d) -> __m128d) -> [__m128d; 2] {
        [f(a[0], b[0]), f(a[1], b[1])]
    }

    // SAFETY (every `unsafe` block below that only calls SSE2 intrinsics
    // on registers): every x86_64 CPU has SSE2. The blocks that take
    // pointers say why they are valid.

    /// `a` where `m` is all ones, `b` where it is zero (bit by bit).
    #[inline(always)]
    fn select(m: __m128d, a: __m128d, b: __m128d) -> __m128d {
        unsafe { _mm_or_pd(_mm_and_pd(m, a), _mm_andnot_pd(m, b)) }
    }

    macro_rules! s4_op {
        ($trait:ident, $f:ident, $intr:ident) => {
            impl $trait for S4 {
                type Output = S4;
                #[inline(always)]
                fn $f(self, o: S4) -> S4 {
                    self.map(o, |a, b| unsafe { $intr(a, b) })
                }
            }
        };
    }

    s4_op!(Add, add, _mm_add_pd);
    s4_op!(Sub, sub, _mm_sub_pd);
    s4_op!(Mul, mul, _mm_mul_pd);
    s4_op!(Div, div, _mm_div_pd);

    impl Neg for S4 {
        type Output = S4;
        #[inline(always)]
        fn neg(self) -> S4 {
            // The sign bit flipped, as scalar negation.
            self.map(S4::splat(-0.0), |a, s| unsafe { _mm_xor_pd(a, s) })
        }
    }

    impl Lane for S4 {
        type Mask = [__m128d; 2];
        #[inline(always)]
        fn splat(v: f64) -> Self {
            let v = unsafe { _mm_set1_pd(v) };
            S4([v, v])
        }
        #[inline(always)]
        fn from_array(a: [f64; 4]) -> Self {
            // SAFETY: both pointers address two `f64` inside `a`; the
            // loads take unaligned addresses.
            unsafe { S4([_mm_loadu_pd(a.as_ptr()), _mm_loadu_pd(a.as_ptr().add(2))]) }
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            // SAFETY: both pointers address two `f64` inside `a`; the
            // stores take unaligned addresses.
            unsafe {
                _mm_storeu_pd(a.as_mut_ptr(), self.0[0]);
                _mm_storeu_pd(a.as_mut_ptr().add(2), self.0[1]);
            }
            a
        }
        #[inline(always)]
        fn lt(self, o: Self) -> [__m128d; 2] {
            // cmpltpd: false where either is NaN, as `<`.
            both(self.0, o.0, |a, b| unsafe { _mm_cmplt_pd(a, b) })
        }
        #[inline(always)]
        fn gt(self, o: Self) -> [__m128d; 2] {
            both(self.0, o.0, |a, b| unsafe { _mm_cmpgt_pd(a, b) })
        }
        #[inline(always)]
        fn le(self, o: Self) -> [__m128d; 2] {
            // cmplepd: false where either is NaN, as `<=`.
            both(self.0, o.0, |a, b| unsafe { _mm_cmple_pd(a, b) })
        }
        #[inline(always)]
        fn and(a: [__m128d; 2], b: [__m128d; 2]) -> [__m128d; 2] {
            both(a, b, |a, b| unsafe { _mm_and_pd(a, b) })
        }
        #[inline(always)]
        fn or(a: [__m128d; 2], b: [__m128d; 2]) -> [__m128d; 2] {
            both(a, b, |a, b| unsafe { _mm_or_pd(a, b) })
        }
        #[inline(always)]
        fn bools(m: [__m128d; 2]) -> [bool; 4] {
            let (lo, hi) = unsafe { (_mm_movemask_pd(m[0]), _mm_movemask_pd(m[1])) };
            [lo & 1 != 0, lo & 2 != 0, hi & 1 != 0, hi & 2 != 0]
        }
        #[inline(always)]
        fn bits(m: [__m128d; 2]) -> u8 {
            let (lo, hi) = unsafe { (_mm_movemask_pd(m[0]), _mm_movemask_pd(m[1])) };
            (lo | hi << 2) as u8
        }
        #[inline(always)]
        fn abs(self) -> Self {
            self.map(S4::splat(-0.0), |a, s| unsafe { _mm_andnot_pd(s, a) })
        }
        #[inline(always)]
        fn neg_where(self, m: [__m128d; 2]) -> Self {
            unsafe {
                let s = _mm_set1_pd(-0.0);
                S4([_mm_xor_pd(self.0[0], _mm_and_pd(m[0], s)), _mm_xor_pd(self.0[1], _mm_and_pd(m[1], s))])
            }
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            S4(unsafe { [_mm_sqrt_pd(self.0[0]), _mm_sqrt_pd(self.0[1])] })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            self.map(o, |x, y| {
                let m = select(unsafe { _mm_cmpgt_pd(x, y) }, x, y);
                select(unsafe { _mm_cmpunord_pd(m, m) }, x, m)
            })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            self.map(o, |x, y| {
                let m = select(unsafe { _mm_cmplt_pd(x, y) }, x, y);
                select(unsafe { _mm_cmpunord_pd(m, m) }, x, m)
            })
        }
        #[inline(always)]
        fn select(m: [__m128d; 2], a: Self, b: Self) -> Self {
            S4([select(m[0], a.0[0], b.0[0]), select(m[1], a.0[1], b.0[1])])
        }
    }
}

#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
pub(crate) use wasm::W4;

/// Four lanes in two simd128 values.
#[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
mod wasm {
    use core::arch::wasm32::*;
    use core::ops::{Add, Div, Mul, Neg, Sub};

    use super::Lane;

    /// Four `f64` lanes in two 128-bit WebAssembly values (`f64x2`: lanes
    /// 0, 1 and 2, 3). The module is built with `simd128`, so its
    /// instructions are valid wherever the module loads.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct W4([v128; 2]);

    impl W4 {
        /// `f` on both halves.
        #[inline(always)]
        fn map(self, o: W4, f: impl Fn(v128, v128) -> v128) -> W4 {
            W4([f(self.0[0], o.0[0]), f(self.0[1], o.0[1])])
        }
    }

    macro_rules! w4_op {
        ($trait:ident, $f:ident, $intr:ident) => {
            impl $trait for W4 {
                type Output = W4;
                #[inline(always)]
                fn $f(self, o: W4) -> W4 {
                    self.map(o, |a, b| $intr(a, b))
                }
            }
        };
    }

    w4_op!(Add, add, f64x2_add);
    w4_op!(Sub, sub, f64x2_sub);
    w4_op!(Mul, mul, f64x2_mul);
    w4_op!(Div, div, f64x2_div);

    impl Neg for W4 {
        type Output = W4;
        #[inline(always)]
        fn neg(self) -> W4 {
            // f64x2.neg flips the sign bit, as scalar negation.
            W4([f64x2_neg(self.0[0]), f64x2_neg(self.0[1])])
        }
    }

    impl Lane for W4 {
        type Mask = [v128; 2];
        #[inline(always)]
        fn splat(v: f64) -> Self {
            let v = f64x2_splat(v);
            W4([v, v])
        }
        #[inline(always)]
        fn from_array(a: [f64; 4]) -> Self {
            W4([f64x2(a[0], a[1]), f64x2(a[2], a[3])])
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let [lo, hi] = self.0;
            [
                f64x2_extract_lane::<0>(lo),
                f64x2_extract_lane::<1>(lo),
                f64x2_extract_lane::<0>(hi),
                f64x2_extract_lane::<1>(hi),
            ]
        }
        #[inline(always)]
        fn lt(self, o: Self) -> [v128; 2] {
            // f64x2.lt: false where either is NaN, as `<`.
            [f64x2_lt(self.0[0], o.0[0]), f64x2_lt(self.0[1], o.0[1])]
        }
        #[inline(always)]
        fn gt(self, o: Self) -> [v128; 2] {
            [f64x2_gt(self.0[0], o.0[0]), f64x2_gt(self.0[1], o.0[1])]
        }
        #[inline(always)]
        fn le(self, o: Self) -> [v128; 2] {
            [f64x2_le(self.0[0], o.0[0]), f64x2_le(self.0[1], o.0[1])]
        }
        #[inline(always)]
        fn and(a: [v128; 2], b: [v128; 2]) -> [v128; 2] {
            [v128_and(a[0], b[0]), v128_and(a[1], b[1])]
        }
        #[inline(always)]
        fn or(a: [v128; 2], b: [v128; 2]) -> [v128; 2] {
            [v128_or(a[0], b[0]), v128_or(a[1], b[1])]
        }
        #[inline(always)]
        fn bools(m: [v128; 2]) -> [bool; 4] {
            let (lo, hi) = (i64x2_bitmask(m[0]), i64x2_bitmask(m[1]));
            [lo & 1 != 0, lo & 2 != 0, hi & 1 != 0, hi & 2 != 0]
        }
        #[inline(always)]
        fn abs(self) -> Self {
            // f64x2.abs clears the sign bit, as `f64::abs`.
            W4([f64x2_abs(self.0[0]), f64x2_abs(self.0[1])])
        }
        #[inline(always)]
        fn neg_where(self, m: [v128; 2]) -> Self {
            let s = f64x2_splat(-0.0);
            W4([v128_xor(self.0[0], v128_and(m[0], s)), v128_xor(self.0[1], v128_and(m[1], s))])
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            W4([f64x2_sqrt(self.0[0]), f64x2_sqrt(self.0[1])])
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            // Not f64x2.max/pmax (NaN and signed-zero rules of their own):
            // a select on the ordered compare, then `self` where that is
            // NaN (v128_bitselect takes its first operand where the mask
            // is set).
            self.map(o, |x, y| {
                let m = v128_bitselect(x, y, f64x2_gt(x, y));
                v128_bitselect(x, m, f64x2_ne(m, m))
            })
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            self.map(o, |x, y| {
                let m = v128_bitselect(x, y, f64x2_lt(x, y));
                v128_bitselect(x, m, f64x2_ne(m, m))
            })
        }
        #[inline(always)]
        fn select(m: [v128; 2], a: Self, b: Self) -> Self {
            W4([v128_bitselect(a.0[0], b.0[0], m[0]), v128_bitselect(a.0[1], b.0[1], m[1])])
        }
    }
}

/// Four 3-vectors, one per lane, by components.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct V3<L> {
    /// The x components.
    pub x: L,
    /// The y components.
    pub y: L,
    /// The z components.
    pub z: L,
}

impl<L: Lane> V3<L> {
    /// The lanes `v[0]`..`v[3]`.
    #[inline(always)]
    pub fn gather(v: [&Vec3; 4]) -> Self {
        Self {
            x: L::from_array([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: L::from_array([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: L::from_array([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    /// The four lanes as vectors.
    #[inline(always)]
    pub fn lanes(&self) -> [Vec3; 4] {
        let (x, y, z) = (self.x.to_array(), self.y.to_array(), self.z.to_array());
        core::array::from_fn(|k| Vec3::new(x[k], y[k], z[k]))
    }

    /// `self * s` component by component (as nalgebra's `Vec3 * f64` and
    /// `f64 * Vec3`, which both form `component * s`).
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }

    /// The dot product in nalgebra's order, `(x x' + y y') + z z'`.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> L {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The squared norm in nalgebra's order, `0 + self.dot(self)`.
    #[inline(always)]
    pub fn norm_squared(&self) -> L {
        L::splat(0.0) + self.dot(self)
    }

    /// The norm, `sqrt(norm_squared)` as nalgebra's `norm`.
    #[inline(always)]
    pub fn norm(&self) -> L {
        self.norm_squared().sqrt()
    }

    /// The cross product in nalgebra's order.
    #[inline(always)]
    pub fn cross(&self, b: &Self) -> Self {
        Self { x: self.y * b.z - self.z * b.y, y: self.z * b.x - self.x * b.z, z: self.x * b.y - self.y * b.x }
    }

    /// `a` in the lanes where `m` holds, `b` elsewhere (bit for bit).
    #[inline(always)]
    pub fn select(m: L::Mask, a: Self, b: Self) -> Self {
        Self { x: L::select(m, a.x, b.x), y: L::select(m, a.y, b.y), z: L::select(m, a.z, b.z) }
    }
}

impl<L: Lane> Add for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl<L: Lane> Sub for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl<L: Lane> Neg for V3<L> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}

/// Four quaternions, one per lane, by components (nalgebra's `coords`
/// order: i, j, k, w). Their operations are nalgebra's, operation for
/// operation, so that each lane has the bits of the scalar `Quat` code.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Q4<L> {
    /// The i, j, k and w components.
    pub c: [L; 4],
}

impl<L: Lane> Q4<L> {
    /// The lanes `q[0]`..`q[3]`: four vector loads and a transpose.
    #[inline(always)]
    pub fn gather(q: [&Quat; 4]) -> Self {
        Self { c: L::transpose([Self::row(q[0]), Self::row(q[1]), Self::row(q[2]), Self::row(q[3])]) }
    }

    /// One quaternion's components as lanes (one vector load).
    #[inline(always)]
    fn row(q: &Quat) -> L {
        L::from_array([q.i, q.j, q.k, q.w])
    }

    /// The quaternion of lane values `r` (i, j, k, w).
    #[inline(always)]
    fn quat(r: L) -> Quat {
        let [i, j, k, w] = r.to_array();
        Quat::new(w, i, j, k)
    }

    /// The four lanes as quaternions (a transpose).
    #[inline(always)]
    pub fn lanes(&self) -> [Quat; 4] {
        let [r0, r1, r2, r3] = L::transpose(self.c);
        [Self::quat(r0), Self::quat(r1), Self::quat(r2), Self::quat(r3)]
    }

    /// From a scalar (real) part `w` and a vector part `v`, as
    /// `Quat::from_parts`.
    #[inline(always)]
    pub fn from_parts(w: L, v: V3<L>) -> Self {
        Self { c: [v.x, v.y, v.z, w] }
    }

    /// The vector part.
    #[inline(always)]
    pub fn imag(&self) -> V3<L> {
        V3 { x: self.c[0], y: self.c[1], z: self.c[2] }
    }

    /// The scalar part.
    #[inline(always)]
    pub fn w(&self) -> L {
        self.c[3]
    }

    /// Each component times `s` (`Quat * f64`).
    #[inline(always)]
    pub fn scale(self, s: L) -> Self {
        let [i, j, k, w] = self.c;
        Self { c: [i * s, j * s, k * s, w * s] }
    }

    /// The dot product of the components in nalgebra's order for four,
    /// `(i i' + k k') + (j j' + w w')`.
    #[inline(always)]
    pub fn dot(&self, o: &Self) -> L {
        let ([ai, aj, ak, aw], [bi, bj, bk, bw]) = (self.c, o.c);
        (ai * bi + ak * bk) + (aj * bj + aw * bw)
    }

    /// The squared norm in nalgebra's order, `0 + self.dot(self)`.
    #[inline(always)]
    pub fn norm_squared(&self) -> L {
        L::splat(0.0) + self.dot(self)
    }

    /// The Hamilton product `self * o` in nalgebra's order.
    #[inline(always)]
    pub fn mul(&self, o: &Self) -> Self {
        let [ai, aj, ak, aw] = self.c;
        let [bi, bj, bk, bw] = o.c;
        Self {
            c: [
                aw * bi + ai * bw + aj * bk - ak * bj,
                aw * bj - ai * bk + aj * bw + ak * bi,
                aw * bk + ai * bj - aj * bi + ak * bw,
                aw * bw - ai * bi - aj * bj - ak * bk,
            ],
        }
    }

    /// Each lane divided by its norm, the identity where the squared norm
    /// is not positive: `math::normalized`, `q (1 / sqrt(|q|^2))`.
    #[inline(always)]
    pub fn normalized(&self) -> Self {
        let n2 = self.norm_squared();
        let [si, sj, sk, sw] = self.scale(L::splat(1.0) / n2.sqrt()).c;
        let (positive, zero) = (n2.gt(L::splat(0.0)), L::splat(0.0));
        Self {
            c: [
                L::select(positive, si, zero),
                L::select(positive, sj, zero),
                L::select(positive, sk, zero),
                L::select(positive, sw, L::splat(1.0)),
            ],
        }
    }

    /// The conjugate, the vector part negated (`Quat::conjugate`).
    #[inline(always)]
    pub fn conjugate(&self) -> Self {
        let [i, j, k, w] = self.c;
        Self { c: [-i, -j, -k, w] }
    }

    /// Component by component `self - o`.
    #[inline(always)]
    pub fn sub(&self, o: &Self) -> Self {
        let ([ai, aj, ak, aw], [bi, bj, bk, bw]) = (self.c, o.c);
        Self { c: [ai - bi, aj - bj, ak - bk, aw - bw] }
    }
}

/// The four items of `s` from `k`, to gather into lanes (panics past the
/// end, as indexing does).
#[inline(always)]
pub(crate) fn four<T>(s: &[T], k: usize) -> [&T; 4] {
    let s = &s[k..k + 4];
    [&s[0], &s[1], &s[2], &s[3]]
}

/// Runs the generic test function `$f::<L>()` for every lane type: the
/// plain arrays, the baseline type and, where the CPU has it, AVX2 (inside
/// a function compiled for it).
#[cfg(test)]
macro_rules! on_every_lane_type {
    ($f:ident) => {{
        $f::<crate::lanes::A4>();
        $f::<crate::lanes::F4>();
        #[cfg(target_arch = "x86_64")]
        {
            extern crate std;
            #[target_feature(enable = "avx2")]
            fn avx2() {
                $f::<crate::lanes::Y4>();
            }
            if std::is_x86_feature_detected!("avx2") {
                // SAFETY: the CPU has AVX2 (just detected).
                unsafe { avx2() }
            }
        }
    }};
}
#[cfg(test)]
pub(crate) use on_every_lane_type;

#[cfg(target_arch = "x86_64")]
pub(crate) use avx::Y4;

/// Four lanes in one AVX register.
#[cfg(target_arch = "x86_64")]
mod avx {
    use core::arch::x86_64::*;
    use core::ops::{Add, Div, Mul, Neg, Sub};

    use super::Lane;

    /// Four `f64` lanes in one 256-bit register. Its operations are AVX
    /// instructions: the type is crate-private, and the kernel uses it only
    /// inside functions compiled with `#[target_feature(enable = "avx2")]`
    /// that run only where the CPU has AVX2 (an [`crate::exec::Avx2`] token
    /// exists), into which its `#[inline(always)]` operations are inlined.
    #[derive(Clone, Copy, Debug)]
    pub(crate) struct Y4(__m256d);

    /// The lanes [`Lane::compress_into`] keeps for each `keep`, first the
    /// kept ones in order, then lane 0 in the slots after them.
    const fn compress_lanes() -> [[u32; 4]; 16] {
        let mut t = [[0; 4]; 16];
        let mut keep = 0;
        while keep < 16 {
            let (mut k, mut o) = (0, 0);
            while k < 4 {
                if keep >> k & 1 != 0 {
                    t[keep][o] = k as u32;
                    o += 1;
                }
                k += 1;
            }
            keep += 1;
        }
        t
    }

    /// [`compress_lanes`] as `vpermilps` controls (one `u32` a lane).
    const COMPRESS_U32: [[u32; 4]; 16] = compress_lanes();

    /// [`compress_lanes`] as `vpermps` controls: an `f64` lane is two
    /// 32-bit halves.
    const COMPRESS_F64: [[u32; 8]; 16] = {
        let mut t = [[0; 8]; 16];
        let mut keep = 0;
        while keep < 16 {
            let mut o = 0;
            while o < 4 {
                t[keep][2 * o] = 2 * COMPRESS_U32[keep][o];
                t[keep][2 * o + 1] = 2 * COMPRESS_U32[keep][o] + 1;
                o += 1;
            }
            keep += 1;
        }
        t
    };

    macro_rules! y4_op {
        ($trait:ident, $f:ident, $intr:ident) => {
            impl $trait for Y4 {
                type Output = Y4;
                #[inline(always)]
                fn $f(self, o: Y4) -> Y4 {
                    // SAFETY: see the type (AVX2 code on AVX2 CPUs only).
                    Y4(unsafe { $intr(self.0, o.0) })
                }
            }
        };
    }

    y4_op!(Add, add, _mm256_add_pd);
    y4_op!(Sub, sub, _mm256_sub_pd);
    y4_op!(Mul, mul, _mm256_mul_pd);
    y4_op!(Div, div, _mm256_div_pd);

    impl Neg for Y4 {
        type Output = Y4;
        #[inline(always)]
        fn neg(self) -> Y4 {
            // The sign bit flipped, as scalar negation.
            // SAFETY: see the type.
            Y4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
        }
    }

    // SAFETY (every block below): see the type.
    impl Lane for Y4 {
        type Mask = __m256d;
        #[inline(always)]
        fn splat(v: f64) -> Self {
            Y4(unsafe { _mm256_set1_pd(v) })
        }
        #[inline(always)]
        fn from_array(a: [f64; 4]) -> Self {
            Y4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
        }
        #[inline(always)]
        fn to_array(self) -> [f64; 4] {
            let mut a = [0.0; 4];
            unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }
        #[inline(always)]
        fn lt(self, o: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn gt(self, o: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn le(self, o: Self) -> __m256d {
            unsafe { _mm256_cmp_pd::<_CMP_LE_OQ>(self.0, o.0) }
        }
        #[inline(always)]
        fn and(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn or(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_or_pd(a, b) }
        }
        #[inline(always)]
        fn bools(m: __m256d) -> [bool; 4] {
            let b = unsafe { _mm256_movemask_pd(m) };
            [b & 1 != 0, b & 2 != 0, b & 4 != 0, b & 8 != 0]
        }
        #[inline(always)]
        fn bits(m: __m256d) -> u8 {
            unsafe { _mm256_movemask_pd(m) as u8 }
        }
        #[inline(always)]
        fn abs(self) -> Self {
            Y4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
        }
        #[inline(always)]
        fn neg_where(self, m: __m256d) -> Self {
            Y4(unsafe { _mm256_xor_pd(self.0, _mm256_and_pd(m, _mm256_set1_pd(-0.0))) })
        }
        #[inline(always)]
        fn sqrt(self) -> Self {
            Y4(unsafe { _mm256_sqrt_pd(self.0) })
        }
        #[inline(always)]
        fn max(self, o: Self) -> Self {
            unsafe {
                let m = _mm256_blendv_pd(o.0, self.0, _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0));
                Y4(_mm256_blendv_pd(m, self.0, _mm256_cmp_pd::<_CMP_UNORD_Q>(m, m)))
            }
        }
        #[inline(always)]
        fn min(self, o: Self) -> Self {
            unsafe {
                let m = _mm256_blendv_pd(o.0, self.0, _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0));
                Y4(_mm256_blendv_pd(m, self.0, _mm256_cmp_pd::<_CMP_UNORD_Q>(m, m)))
            }
        }
        #[inline(always)]
        fn select(m: __m256d, a: Self, b: Self) -> Self {
            Y4(unsafe { _mm256_blendv_pd(b.0, a.0, m) })
        }
        #[inline(always)]
        fn transpose(rows: [Self; 4]) -> [Self; 4] {
            let [Y4(r0), Y4(r1), Y4(r2), Y4(r3)] = rows;
            unsafe {
                // Pairs within each 128-bit half, then the halves.
                let (t0, t1) = (_mm256_unpacklo_pd(r0, r1), _mm256_unpackhi_pd(r0, r1));
                let (t2, t3) = (_mm256_unpacklo_pd(r2, r3), _mm256_unpackhi_pd(r2, r3));
                [
                    Y4(_mm256_permute2f128_pd::<0x20>(t0, t2)),
                    Y4(_mm256_permute2f128_pd::<0x20>(t1, t3)),
                    Y4(_mm256_permute2f128_pd::<0x31>(t0, t2)),
                    Y4(_mm256_permute2f128_pd::<0x31>(t1, t3)),
                ]
            }
        }
        #[inline(always)]
        fn compress_into(self, keep: u8, out: &mut [f64; 4]) {
            let control = &COMPRESS_F64[(keep & 15) as usize];
            unsafe {
                let c = _mm256_loadu_si256(control.as_ptr().cast());
                let packed = _mm256_permutevar8x32_ps(_mm256_castpd_ps(self.0), c);
                _mm256_storeu_ps(out.as_mut_ptr().cast(), packed);
            }
        }
        #[inline(always)]
        fn compress_u32_into(a: [u32; 4], keep: u8, out: &mut [u32; 4]) {
            let control = &COMPRESS_U32[(keep & 15) as usize];
            unsafe {
                let v = _mm_castsi128_ps(_mm_set_epi32(a[3] as i32, a[2] as i32, a[1] as i32, a[0] as i32));
                let c = _mm_loadu_si128(control.as_ptr().cast());
                _mm_storeu_ps(out.as_mut_ptr().cast(), _mm_permutevar_ps(v, c));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{A4, F4, Lane};

    /// Signed zeros, NaNs (with payloads and signs), infinities,
    /// subnormals and ordinary values.
    const V: [f64; 15] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        3.0,
        -1e300,
        1e-300,
        5e-324,
        f64::MIN_POSITIVE,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NAN,
        -f64::NAN,
        f64::from_bits(0x7ff8_dead_beef_0001),
    ];

    fn bits(a: [f64; 4]) -> [u64; 4] {
        a.map(f64::to_bits)
    }

    /// The bits of an arithmetic result, every NaN as one: Rust (and LLVM,
    /// which may swap the operands of a commutative operation) leaves the
    /// payload and sign of a NaN produced by arithmetic open.
    fn value_bits(a: [f64; 4]) -> [u64; 4] {
        a.map(|v| if v.is_nan() { f64::NAN.to_bits() } else { v.to_bits() })
    }

    /// Every operation of `L` against [`A4`]'s, bit for bit (arithmetic
    /// NaNs as one NaN), on every ordered pair of [`V`] (four pairs per
    /// block).
    #[inline(always)]
    fn same_bits_as_arrays<L: Lane>() {
        let pairs: [(f64, f64); V.len() * V.len()] = core::array::from_fn(|k| (V[k / V.len()], V[k % V.len()]));
        for block in pairs.chunks_exact(4).chain([&pairs[pairs.len() - 4..]]) {
            let x: [f64; 4] = core::array::from_fn(|k| block[k].0);
            let y: [f64; 4] = core::array::from_fn(|k| block[k].1);
            let (a, b, l, m) = (A4(x), A4(y), L::from_array(x), L::from_array(y));
            assert_eq!(bits(l.to_array()), bits(x));
            assert_eq!(bits(L::splat(x[1]).to_array()), bits(A4::splat(x[1]).0));
            assert_eq!(value_bits((l + m).to_array()), value_bits((a + b).0), "{x:?} + {y:?}");
            assert_eq!(value_bits((l - m).to_array()), value_bits((a - b).0), "{x:?} - {y:?}");
            assert_eq!(value_bits((l * m).to_array()), value_bits((a * b).0), "{x:?} * {y:?}");
            assert_eq!(value_bits((l / m).to_array()), value_bits((a / b).0), "{x:?} / {y:?}");
            assert_eq!(bits((-l).to_array()), bits((-a).0), "-{x:?}");
            assert_eq!(bits(l.abs().to_array()), bits(a.abs().0), "abs {x:?}");
            assert_eq!(value_bits(l.sqrt().to_array()), value_bits(a.sqrt().0), "sqrt {x:?}");
            assert_eq!(bits(l.max(m).to_array()), bits(a.max(b).0), "max {x:?} {y:?}");
            assert_eq!(bits(l.min(m).to_array()), bits(a.min(b).0), "min {x:?} {y:?}");
            assert_eq!(bits(L::select(l.lt(m), l, m).to_array()), bits(A4::select(a.lt(b), a, b).0));
            assert_eq!(bits(L::select(l.gt(m), m, l).to_array()), bits(A4::select(a.gt(b), b, a).0));
            assert_eq!(L::bools(l.lt(m)), A4::bools(a.lt(b)), "{x:?} < {y:?}");
            assert_eq!(L::bools(l.gt(m)), A4::bools(a.gt(b)), "{x:?} > {y:?}");
            assert_eq!(L::bools(l.le(m)), A4::bools(a.le(b)), "{x:?} <= {y:?}");
            for mask in [l.lt(m), l.gt(m), l.le(m)] {
                let b = L::bools(mask);
                assert_eq!(L::bits(mask), (0..4).map(|k| (b[k] as u8) << k).sum::<u8>(), "{x:?}, {y:?}");
            }
            let (lm, am) = (L::and(l.lt(L::splat(1.0)), l.gt(m)), A4::and(a.lt(A4::splat(1.0)), a.gt(b)));
            assert_eq!(L::bools(lm), A4::bools(am));
            let (lo, ao) = (L::or(l.lt(L::splat(1.0)), l.gt(m)), A4::or(a.lt(A4::splat(1.0)), a.gt(b)));
            assert_eq!(L::bools(lo), A4::bools(ao));
            assert_eq!(bits(l.neg_where(l.lt(m)).to_array()), bits(a.neg_where(a.lt(b)).0));
            assert_eq!(bits(m.neg_where(lm).to_array()), bits(b.neg_where(am).0));
            let rows = [l, m, l * m, L::splat(x[2])];
            let want = A4::transpose([a, b, a * b, A4::splat(x[2])]);
            for (r, w) in L::transpose(rows).iter().zip(want) {
                assert_eq!(value_bits(r.to_array()), value_bits(w.0), "transpose of {x:?}, {y:?}");
            }
        }
    }

    /// Every mask on every lane type: the kept lanes at the front of the
    /// output in lane order, their bits unchanged (NaN payloads, signed
    /// zeros, indices with the top bit set).
    fn compress_keeps_the_marked_lanes_in_order<L: Lane>() {
        let values = [f64::from_bits(0x7ff8_dead_beef_0001), -0.0, 5e-324, -1e300];
        let indices = [u32::MAX, 0, 0x8000_0001, 7];
        for keep in 0..16u8 {
            let (mut f, mut u) = ([f64::NAN; 4], [1u32; 4]);
            L::from_array(values).compress_into(keep, &mut f);
            L::compress_u32_into(indices, keep, &mut u);
            let kept: [usize; 4] = core::array::from_fn(|o| (0..4).filter(|&k| keep >> k & 1 != 0).nth(o).unwrap_or(9));
            for (o, &k) in kept.iter().enumerate().take(keep.count_ones() as usize) {
                assert_eq!(f[o].to_bits(), values[k].to_bits(), "keep {keep:04b}, slot {o}");
                assert_eq!(u[o], indices[k], "keep {keep:04b}, slot {o}");
            }
        }
    }

    #[test]
    fn every_lane_type_compresses_as_the_arrays_do() {
        crate::lanes::on_every_lane_type!(compress_keeps_the_marked_lanes_in_order);
    }

    #[test]
    fn the_transpose_moves_lane_k_of_row_i_to_lane_i_of_row_k() {
        let rows: [A4; 4] = core::array::from_fn(|i| A4(core::array::from_fn(|k| (10 * i + k) as f64)));
        let t = A4::transpose(rows);
        for (k, row) in t.iter().enumerate() {
            assert_eq!(row.0, core::array::from_fn(|i| (10 * i + k) as f64));
        }
        assert_eq!(A4::transpose(t).map(|r| r.0), rows.map(|r| r.0));
    }

    #[test]
    fn arrays_follow_the_scalar_operations() {
        for &x in &V {
            for &y in &V {
                let (a, b) = (A4::splat(x), A4::splat(y));
                let v = |f: f64| value_bits([f; 4])[0];
                assert_eq!(v((a + b).0[2]), v(x + y));
                assert_eq!(v((a / b).0[2]), v(x / y));
                assert_eq!(v(a.sqrt().0[1]), v(x.sqrt()));
                assert_eq!(a.abs().0[3].to_bits(), x.abs().to_bits());
                assert_eq!(A4::bools(a.lt(b))[0], x < y);
                assert_eq!(A4::bools(a.gt(b))[0], x > y);
                assert_eq!(A4::bools(a.le(b))[0], x <= y);
                let m = a.max(b).0[0];
                // f64::max where it is determinate; where it is not (two
                // zeros, two NaNs), the documented choice.
                let (zeros, nans) = (x == 0.0 && y == 0.0, x.is_nan() && y.is_nan());
                let expected = if zeros {
                    y
                } else if nans {
                    x
                } else {
                    x.max(y)
                };
                assert_eq!(m.to_bits(), expected.to_bits(), "max {x} {y}");
                let m = a.min(b).0[0];
                let expected = if zeros {
                    y
                } else if nans {
                    x
                } else {
                    x.min(y)
                };
                assert_eq!(m.to_bits(), expected.to_bits(), "min {x} {y}");
                assert_eq!(A4::select(a.lt(b), a, b).0[1].to_bits(), if x < y { x } else { y }.to_bits());
            }
        }
    }

    #[test]
    fn the_baseline_lanes_give_the_arrays_bits() {
        same_bits_as_arrays::<F4>();
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn the_avx_lanes_give_the_arrays_bits() {
        extern crate std;
        #[target_feature(enable = "avx2")]
        fn avx2() {
            same_bits_as_arrays::<super::Y4>();
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (just detected).
            unsafe { avx2() }
        }
    }
}
