//! Four `f64` lanes: the arithmetic of the lane paths ([`crate::beam_lanes`]).
//!
//! Every operation is element-wise IEEE 754 arithmetic (add, subtract,
//! multiply, divide, square root, negate, compare), each rounded once, so a
//! lane computes exactly what the scalar code computes for the same inputs
//! in the same order; never a fused multiply-add (Rust does not contract
//! `a * b + c`). The types are plain arrays with `#[inline(always)]`
//! operations: the compiler keeps them in vector registers, two SSE2
//! registers on baseline x86_64, one AVX register inside a function compiled
//! with `#[target_feature(enable = "avx2")]`, two simd128 registers on
//! wasm32 where that feature is enabled. The square root is the one
//! operation written with `core::arch` intrinsics, because `f64::sqrt` is
//! not in `core`.

use core::ops::{Add, Div, Mul, Neg, Sub};

use crate::math::Vec3;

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
pub struct V3 {
    /// The x components.
    pub x: F4,
    /// The y components.
    pub y: F4,
    /// The z components.
    pub z: F4,
}

impl V3 {
    /// The lanes `v[0]`..`v[3]`.
    #[inline(always)]
    pub fn gather(v: [&Vec3; 4]) -> Self {
        Self {
            x: F4([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: F4([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: F4([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }

    /// The lanes of four consecutive vectors.
    #[inline(always)]
    pub fn load(v: &[Vec3; 4]) -> Self {
        Self::gather([&v[0], &v[1], &v[2], &v[3]])
    }

    /// Lane `k` as a vector.
    #[inline(always)]
    pub fn lane(&self, k: usize) -> Vec3 {
        Vec3::new(self.x.0[k], self.y.0[k], self.z.0[k])
    }

    /// `self * s` component by component (as nalgebra's `Vec3 * f64` and
    /// `f64 * Vec3`, which both form `component * s`).
    #[inline(always)]
    pub fn scale(self, s: F4) -> Self {
        Self { x: self.x * s, y: self.y * s, z: self.z * s }
    }

    /// The dot product in nalgebra's order, `(x x' + y y') + z z'`.
    #[inline(always)]
    pub fn dot(&self, o: &V3) -> F4 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }

    /// The squared norm in nalgebra's order, `0 + self.dot(self)`.
    #[inline(always)]
    pub fn norm_squared(&self) -> F4 {
        F4::splat(0.0) + self.dot(self)
    }

    /// The norm, `sqrt(norm_squared)` as nalgebra's `norm`.
    #[inline(always)]
    pub fn norm(&self) -> F4 {
        self.norm_squared().sqrt()
    }

    /// The cross product in nalgebra's order.
    #[inline(always)]
    pub fn cross(&self, b: &V3) -> Self {
        Self { x: self.y * b.z - self.z * b.y, y: self.z * b.x - self.x * b.z, z: self.x * b.y - self.y * b.x }
    }
}

impl Add for V3 {
    type Output = V3;
    #[inline(always)]
    fn add(self, o: V3) -> V3 {
        V3 { x: self.x + o.x, y: self.y + o.y, z: self.z + o.z }
    }
}

impl Sub for V3 {
    type Output = V3;
    #[inline(always)]
    fn sub(self, o: V3) -> V3 {
        V3 { x: self.x - o.x, y: self.y - o.y, z: self.z - o.z }
    }
}

impl Neg for V3 {
    type Output = V3;
    #[inline(always)]
    fn neg(self) -> V3 {
        V3 { x: -self.x, y: -self.y, z: -self.z }
    }
}
