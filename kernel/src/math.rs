//! Small geometric helpers shared by the force laws: rotation vectors between
//! unit vectors and the minimal rotation that takes one onto another (docs/model.md, "Beam").

/// A lab- or body-frame vector (m, m/s, N, N m, … as documented at each use).
pub type Vec3 = nalgebra::Vector3<f64>;
/// A quaternion (Hamilton convention, `w + xi + yj + zk`); unit ones are
/// orientations with lab vector = R(q) body vector.
pub type Quat = nalgebra::Quaternion<f64>;

/// The rotation matrix R(q) of a unit quaternion, by columns: formed once
/// per beam end (in the beam lanes, `beam_lanes::Rot4::from_unit`, four at a
/// time with these operations), it rotates the end's two body axes in 9
/// multiplies each where [`rotate`] needs 18.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rotation {
    /// The lab images of the body axes e_x, e_y, e_z.
    pub cols: [Vec3; 3],
}

impl Rotation {
    /// The identity.
    pub const IDENTITY: Self =
        Self { cols: [Vec3::new(1.0, 0.0, 0.0), Vec3::new(0.0, 1.0, 0.0), Vec3::new(0.0, 0.0, 1.0)] };

    /// R(q) of the unit quaternion `q`.
    #[inline(always)]
    pub fn from_unit(q: &Quat) -> Self {
        let (w, x, y, z) = (q.w, q.i, q.j, q.k);
        let (x2, y2, z2) = (x + x, y + y, z + z);
        let (xx, yy, zz) = (x * x2, y * y2, z * z2);
        let (xy, xz, yz) = (x * y2, x * z2, y * z2);
        let (wx, wy, wz) = (w * x2, w * y2, w * z2);
        Self {
            cols: [
                Vec3::new(1.0 - (yy + zz), xy + wz, xz - wy),
                Vec3::new(xy - wz, 1.0 - (xx + zz), yz + wx),
                Vec3::new(xz + wy, yz - wx, 1.0 - (xx + yy)),
            ],
        }
    }

    /// R v: a body vector in the lab frame.
    #[inline(always)]
    pub fn apply(&self, v: &Vec3) -> Vec3 {
        self.cols[0] * v.x + self.cols[1] * v.y + self.cols[2] * v.z
    }
}

/// Rotates `v` by the unit quaternion `q` (lab = R(q) body).
#[inline(always)]
pub fn rotate(q: &Quat, v: &Vec3) -> Vec3 {
    // v + 2 w (u x v) + 2 u x (u x v), u = vector part: 2 cross products.
    let u = q.imag();
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(&t)
}

/// Rotates `v` by the inverse of the unit quaternion `q` (body = R(q)^T lab).
#[inline(always)]
pub fn rotate_inv(q: &Quat, v: &Vec3) -> Vec3 {
    let u = -q.imag();
    let t = 2.0 * u.cross(v);
    v + q.w * t + u.cross(&t)
}

/// The angle atan2(s, c) for s >= 0, with a short series where s/c is small
/// (the common case of beam angles ~1e-3 rad), exact to rounding.
#[inline(always)]
pub fn angle_from_sin_cos(s: f64, c: f64) -> f64 {
    if c > 0.0 && s < 0.03 * c {
        // atan(t), t = s/c < 0.03: the first omitted term is below 5e-17 t.
        let t = s / c;
        let t2 = t * t;
        t * (1.0 - t2 * (1.0 / 3.0 - t2 * (1.0 / 5.0 - t2 * (1.0 / 7.0 - t2 * (1.0 / 9.0)))))
    } else {
        libm::atan2(s, c)
    }
}

/// The signed angle atan2(s, c) for any sign of s, with the series of
/// [`angle_from_sin_cos`] where |s|/c is small.
#[inline(always)]
pub fn signed_angle(s: f64, c: f64) -> f64 {
    let a = angle_from_sin_cos(s.abs(), c);
    if s < 0.0 { -a } else { a }
}

/// The rotation vector (axis times angle, rad) of the minimal rotation taking
/// the unit vector `a` onto the unit vector `b`; zero if they are parallel.
#[inline(always)]
pub fn rotvec(a: &Vec3, b: &Vec3) -> Vec3 {
    let w = a.cross(b);
    let s = norm(&w);
    if s < 1e-14 {
        return Vec3::zeros();
    }
    let angle = angle_from_sin_cos(s, a.dot(b));
    w * (angle / s)
}

/// Applies the minimal rotation taking unit `a` onto unit `b` to `v`, given
/// `w = a x b` and `c = a . b` (Rodrigues' formula without trigonometry).
/// Returns `v` unchanged when `a` and `b` are antiparallel (undefined).
#[inline(always)]
pub fn rotate_minimal(w: &Vec3, c: f64, v: &Vec3) -> Vec3 {
    let one_plus_c = 1.0 + c;
    if one_plus_c < 1e-12 {
        return *v;
    }
    let wv = w.cross(v);
    v + wv + w.cross(&wv) / one_plus_c
}

/// A unit vector perpendicular to the unit vector `n`, chosen
/// deterministically (crossed with the axis along which `n` is smallest).
pub fn perpendicular(n: &Vec3) -> Vec3 {
    let a = n.abs();
    let e = if a.x <= a.y && a.x <= a.z {
        Vec3::x()
    } else if a.y <= a.z {
        Vec3::y()
    } else {
        Vec3::z()
    };
    let t = n.cross(&e);
    t / norm(&t)
}

/// A value made of `f64` components only, laid out as `[f64; N]`.
///
/// # Safety
///
/// The type must have the size and alignment of `[f64; COMPONENTS]` and be
/// `COMPONENTS` `f64`s in a row (nalgebra's `Vector3` and `Quaternion` are
/// `repr(C)` over `repr(transparent)` arrays).
pub unsafe trait Components: Copy {
    /// Number of `f64` components.
    const COMPONENTS: usize;
}

// SAFETY: `Vector3<f64>` is `repr(C)` over `ArrayStorage<f64, 3, 1>`, a
// `repr(transparent)` `[[f64; 3]; 1]`; the assertion checks the size.
unsafe impl Components for Vec3 {
    const COMPONENTS: usize = 3;
}
// SAFETY: `Quaternion<f64>` is `repr(C)` over its `Vector4<f64>` coords.
unsafe impl Components for Quat {
    const COMPONENTS: usize = 4;
}

/// The components of `v` as one slice of `f64`s (element by element, each
/// element's components in order): the element-wise loops of
/// [`crate::gear::predict_many`] and [`crate::gear::correct_many`] run over it.
#[inline(always)]
pub fn flat_mut<T: Components>(v: &mut [T]) -> &mut [f64] {
    const { assert!(size_of::<T>() == T::COMPONENTS * size_of::<f64>() && align_of::<T>() == align_of::<f64>()) };
    // SAFETY: `T` is `COMPONENTS` contiguous `f64`s with `f64`'s alignment
    // (the `Components` contract, checked above for size and alignment),
    // so the slice covers exactly `v`'s memory, borrowed mutably once.
    unsafe { core::slice::from_raw_parts_mut(v.as_mut_ptr().cast::<f64>(), v.len() * T::COMPONENTS) }
}

/// [`flat_mut`] for reading.
#[inline(always)]
pub fn flat<T: Components>(v: &[T]) -> &[f64] {
    const { assert!(size_of::<T>() == T::COMPONENTS * size_of::<f64>() && align_of::<T>() == align_of::<f64>()) };
    // SAFETY: as in `flat_mut`, shared.
    unsafe { core::slice::from_raw_parts(v.as_ptr().cast::<f64>(), v.len() * T::COMPONENTS) }
}

/// The correctly rounded square root (IEEE 754, as `f64::sqrt`, which
/// `core` lacks).
///
/// Why not `libm::sqrt`: on x86 it is an inline-assembly `sqrtsd`, the
/// legacy SSE encoding, which the compiler can neither schedule across nor
/// re-encode inside the kernel's AVX2 functions. In the predictor's
/// quaternion normalisation the instructions right after it took 70 % of
/// the phase's samples (BENCHMARKS.md, "Square roots"; which property of
/// the assembly costs the time was not isolated). The SSE2 intrinsic is the
/// same operation, so the same bits, and the compiler emits `vsqrtsd` where
/// AVX is enabled.
#[inline(always)]
pub fn sqrt(x: f64) -> f64 {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_mm_cvtsd_f64, _mm_set_sd, _mm_sqrt_sd};
        // SAFETY: SSE2 is part of the x86_64 baseline; registers only.
        unsafe {
            let v = _mm_set_sd(x);
            _mm_cvtsd_f64(_mm_sqrt_sd(v, v))
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        libm::sqrt(x)
    }
}

/// |v| as nalgebra's `norm` forms it, the square root of `norm_squared`,
/// through [`sqrt`].
#[inline(always)]
pub fn norm(v: &Vec3) -> f64 {
    sqrt(v.norm_squared())
}

/// `q` divided by its norm (identity for a zero quaternion).
#[inline(always)]
pub fn normalized(q: &Quat) -> Quat {
    let n2 = q.coords.norm_squared();
    if n2 > 0.0 { *q * (1.0 / sqrt(n2)) } else { Quat::identity() }
}

/// A hint that `items[k]` will be read soon: on x86_64 a `prefetcht0` of
/// its first cache line (and of the line of its last byte, when it spans
/// two), elsewhere nothing. It changes no value, only when the line
/// arrives: the force gather reads the beams' loads in particle order,
/// scattered over 12.5 MB for the paper sphere, and each miss past L2 stalls
/// the particle's sum (BENCHMARKS.md, "Prefetching").
///
/// There is no bounds check: the address is formed by wrapping pointer
/// arithmetic and only prefetched, never read, so an index past the end
/// asks for a line that is not used (a prefetch cannot fault). Why: in the
/// gather's prefetch loop a bounds check was two of each entry's eleven
/// instructions.
#[inline(always)]
pub fn prefetch_at<T>(items: &[T], k: usize) {
    prefetch_items_at(items, k, 1);
}

/// [`prefetch_at`] for the `n` items from `k` on (`n` at least 1): the
/// lines of their first and of their last byte.
#[inline(always)]
pub fn prefetch_items_at<T>(items: &[T], k: usize, n: usize) {
    #[cfg(target_arch = "x86_64")]
    {
        use core::arch::x86_64::{_MM_HINT_T0, _mm_prefetch};
        let first = items.as_ptr().wrapping_add(k) as *const i8;
        let last = first.wrapping_add((n * core::mem::size_of::<T>()).saturating_sub(1));
        // SAFETY: SSE is part of the x86_64 baseline; a prefetch reads
        // nothing architecturally and cannot fault, whatever the address.
        unsafe {
            _mm_prefetch::<_MM_HINT_T0>(first);
            _mm_prefetch::<_MM_HINT_T0>(last);
        }
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = (items, k, n);
}

#[cfg(test)]
mod tests {
    use super::{Vec3, norm, prefetch_at, sqrt};

    /// A prefetch past the end of its slice (or of an empty one) neither
    /// panics nor faults: an indexed or bounds-checked address would panic
    /// here, which is what the step's prefetch loops must not do.
    #[test]
    fn a_prefetch_past_the_end_reads_nothing() {
        let v = [1.5f64, -2.0, 3.25];
        for k in [0, 2, 3, 1 << 20, usize::MAX / 16] {
            prefetch_at(&v, k);
        }
        prefetch_at::<Vec3>(&[], 7);
        assert_eq!(v, [1.5, -2.0, 3.25]);
    }

    /// Zeros of both signs, subnormals, the extremes, infinities, negative
    /// numbers and NaNs, and ordinary values.
    const V: [f64; 16] = [
        0.0,
        -0.0,
        5e-324,
        2.2e-308,
        f64::MIN_POSITIVE,
        1e-300,
        0.25,
        1.0,
        2.0,
        1.0 + f64::EPSILON,
        1e300,
        f64::MAX,
        f64::INFINITY,
        -1.0,
        f64::NEG_INFINITY,
        f64::NAN,
    ];

    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn sqrt_gives_the_correctly_rounded_root_of_libm() {
        let mut x = 0.5f64;
        let values = V.iter().copied().chain(core::iter::from_fn(|| {
            x = x * 1.37 + 0.011;
            (x < 1e12).then_some(x)
        }));
        for v in values {
            assert!(same(sqrt(v), libm::sqrt(v)), "sqrt({v:e}): {} against libm's {}", sqrt(v), libm::sqrt(v));
        }
    }

    #[cfg(target_arch = "x86_64")]
    #[test]
    fn sqrt_in_avx2_code_gives_the_same_bits() {
        extern crate std;
        #[target_feature(enable = "avx2")]
        fn roots(v: &[f64; 16]) -> [f64; 16] {
            v.map(sqrt)
        }
        if std::is_x86_feature_detected!("avx2") {
            // SAFETY: the CPU has AVX2 (just detected).
            let r = unsafe { roots(&V) };
            for (v, r) in V.iter().zip(r) {
                assert!(same(r, libm::sqrt(*v)), "sqrt({v:e}) under AVX2: {r}");
            }
        }
    }

    #[test]
    fn norm_is_nalgebras_norm_bit_for_bit() {
        for v in [Vec3::new(3.0, 4.0, 12.0), Vec3::new(1e-200, -2e-200, 0.0), Vec3::new(0.1, 0.2, 0.3), Vec3::zeros()] {
            assert_eq!(norm(&v).to_bits(), v.norm().to_bits(), "{v:?}");
        }
    }
}
