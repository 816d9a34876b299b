//! Four `f64` lanes: the arithmetic of the lane paths ([`crate::beam_lanes`]).
//!
//! Every operation is element-wise IEEE 754 arithmetic (add, subtract,
//! multiply, divide, square root, negate, compare), each rounded once, so a
//! lane computes exactly what the scalar code computes for the same inputs
//! in the same order; never a fused multiply-add (Rust does not contract
//! `a * b + c`, and no fused intrinsic is used).
//!
//! The lane code is generic over [`Lane`], with two implementations:
//! [`F4`], plain arrays with `#[inline(always)]` operations that the
//! compiler vectorises for the target's baseline (SSE2 on x86_64, simd128
//! on wasm32 where enabled), and, on x86_64, `Y4`, one AVX register per
//! four lanes through `core::arch` intrinsics, used only inside functions
//! compiled with `#[target_feature(enable = "avx2")]` (the autovectoriser
//! alone does not reliably keep long lane code in 256-bit registers).

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::math::Vec3;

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
    /// Lane-wise `a && b`.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// The conditions as booleans.
    fn bools(m: Self::Mask) -> [bool; 4];
    /// Lane-wise absolute value (the sign bit cleared, as `f64::abs`).
    fn abs(self) -> Self;
    /// `-self` in the lanes where `m` holds, `self` elsewhere.
    fn neg_where(self, m: Self::Mask) -> Self;
    /// Lane-wise correctly rounded square root.
    fn sqrt(self) -> Self;
    /// Lane-wise `f64::max`: the larger, or the one that is not NaN (of two
    /// zeros either).
    fn max(self, o: Self) -> Self;
}

/// Four `f64` lanes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct F4(pub [f64; 4]);

/// Four lane conditions.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct M4(pub [bool; 4]);

macro_rules! lane_op {
    ($trait:ident, $f:ident, $op:tt) => {
        impl $trait for F4 {
            type Output = F4;
            #[inline(always)]
            fn $f(self, o: F4) -> F4 {
                let (a, b) = (self.0, o.0);
                F4([a[0] $op b[0], a[1] $op b[1], a[2] $op b[2], a[3] $op b[3]])
            }
        }
    };
}

lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl Neg for F4 {
    type Output = F4;
    #[inline(always)]
    fn neg(self) -> F4 {
        let a = self.0;
        F4([-a[0], -a[1], -a[2], -a[3]])
    }
}

impl F4 {
    /// The same value in every lane.
    #[inline(always)]
    pub fn splat(v: f64) -> Self {
        Self([v; 4])
    }

    /// Lane-wise `self < o` (false where either is NaN).
    #[inline(always)]
    pub fn lt(self, o: F4) -> M4 {
        let (a, b) = (self.0, o.0);
        M4([a[0] < b[0], a[1] < b[1], a[2] < b[2], a[3] < b[3]])
    }

    /// Lane-wise `self > o` (false where either is NaN).
    #[inline(always)]
    pub fn gt(self, o: F4) -> M4 {
        o.lt(self)
    }

    /// Lane-wise absolute value (the sign bit cleared, as `f64::abs`).
    #[inline(always)]
    pub fn abs(self) -> Self {
        let a = self.0;
        F4([a[0].abs(), a[1].abs(), a[2].abs(), a[3].abs()])
    }

    /// `-self` in the lanes where `m` holds, `self` elsewhere.
    #[inline(always)]
    pub fn neg_where(self, m: M4) -> Self {
        let (a, m) = (self.0, m.0);
        F4([
            if m[0] { -a[0] } else { a[0] },
            if m[1] { -a[1] } else { a[1] },
            if m[2] { -a[2] } else { a[2] },
            if m[3] { -a[3] } else { a[3] },
        ])
    }

    /// Lane-wise correctly rounded square root (IEEE 754 `squareRoot`, as
    /// `f64::sqrt` and `libm::sqrt`).
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            use core::arch::x86_64::{__m128d, _mm_sqrt_pd};
            // SAFETY: [f64; 4] and [__m128d; 2] have the same size, and
            // every bit pattern is valid for both; SSE2 is part of the
            // x86_64 baseline, so the intrinsic is always available.
            unsafe {
                let [lo, hi] = core::mem::transmute::<[f64; 4], [__m128d; 2]>(self.0);
                Self(core::mem::transmute::<[__m128d; 2], [f64; 4]>([_mm_sqrt_pd(lo), _mm_sqrt_pd(hi)]))
            }
        }
        #[cfg(all(target_arch = "wasm32", target_feature = "simd128"))]
        {
            use core::arch::wasm32::{f64x2, f64x2_extract_lane, f64x2_sqrt};
            let a = self.0;
            let (lo, hi) = (f64x2_sqrt(f64x2(a[0], a[1])), f64x2_sqrt(f64x2(a[2], a[3])));
            Self([
                f64x2_extract_lane::<0>(lo),
                f64x2_extract_lane::<1>(lo),
                f64x2_extract_lane::<0>(hi),
                f64x2_extract_lane::<1>(hi),
            ])
        }
        #[cfg(not(any(target_arch = "x86_64", all(target_arch = "wasm32", target_feature = "simd128"))))]
        {
            let a = self.0;
            Self([libm::sqrt(a[0]), libm::sqrt(a[1]), libm::sqrt(a[2]), libm::sqrt(a[3])])
        }
    }
}

impl Lane for F4 {
    type Mask = M4;
    #[inline(always)]
    fn splat(v: f64) -> Self {
        F4::splat(v)
    }
    #[inline(always)]
    fn from_array(a: [f64; 4]) -> Self {
        F4(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        self.0
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M4 {
        F4::lt(self, o)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M4 {
        F4::gt(self, o)
    }
    #[inline(always)]
    fn and(a: M4, b: M4) -> M4 {
        a.and(b)
    }
    #[inline(always)]
    fn bools(m: M4) -> [bool; 4] {
        m.0
    }
    #[inline(always)]
    fn abs(self) -> Self {
        F4::abs(self)
    }
    #[inline(always)]
    fn neg_where(self, m: M4) -> Self {
        F4::neg_where(self, m)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        F4::sqrt(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        let m = |x: f64, y: f64| {
            let m = if x > y { x } else { y };
            if m.is_nan() { x } else { m }
        };
        let (a, b) = (self.0, o.0);
        F4([m(a[0], b[0]), m(a[1], b[1]), m(a[2], b[2]), m(a[3], b[3])])
    }
}

impl M4 {
    /// Lane-wise `self && o`.
    #[inline(always)]
    pub fn and(self, o: M4) -> Self {
        let (a, b) = (self.0, o.0);
        M4([a[0] & b[0], a[1] & b[1], a[2] & b[2], a[3] & b[3]])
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

    /// The lanes of four consecutive vectors.
    #[inline(always)]
    pub fn load(v: &[Vec3; 4]) -> Self {
        Self::gather([&v[0], &v[1], &v[2], &v[3]])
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
        fn and(a: __m256d, b: __m256d) -> __m256d {
            unsafe { _mm256_and_pd(a, b) }
        }
        #[inline(always)]
        fn bools(m: __m256d) -> [bool; 4] {
            let b = unsafe { _mm256_movemask_pd(m) };
            [b & 1 != 0, b & 2 != 0, b & 4 != 0, b & 8 != 0]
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
    }
}
