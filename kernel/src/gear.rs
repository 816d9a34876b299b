//! The 6-value Gear predictor-corrector (Gear 1971; Allen & Tildesley 1987,
//! App. E), docs/model.md, "Integrator", on scaled Nordsieck vectors r_k = dt^k/k! d^k x/dt^k.
//! Translation and the four quaternion components use the same scheme
//! (Rapaport's second-order quaternion form).

use core::ops::{Add, Mul};

/// Corrector coefficients c_1..c_5 of the second-order 6-value scheme; c_0
/// is a parameter ([`crate::Model::gear_c0`], 3/16 by default: docs/model.md, "Integrator").
pub const CORRECTOR: [f64; 6] = [3.0 / 16.0, 251.0 / 360.0, 1.0, 11.0 / 18.0, 1.0 / 6.0, 1.0 / 60.0];

/// A value the scheme can integrate.
pub trait Nordsieck: Copy + Add<Output = Self> + Mul<f64, Output = Self> {}
impl<T: Copy + Add<Output = T> + Mul<f64, Output = T>> Nordsieck for T {}

/// The predictor: the Taylor series r_k <- sum_{j>=k} C(j, k) r_j.
#[inline(always)]
pub fn predict<T: Nordsieck>(r: &mut [T; 6]) {
    let [r0, r1, r2, r3, r4, r5] = *r;
    r[0] = r0 + r1 + r2 + r3 + r4 + r5;
    r[1] = r1 + r2 * 2.0 + r3 * 3.0 + r4 * 4.0 + r5 * 5.0;
    r[2] = r2 + r3 * 3.0 + r4 * 6.0 + r5 * 10.0;
    r[3] = r3 + r4 * 4.0 + r5 * 10.0;
    r[4] = r4 + r5 * 5.0;
}

/// The corrector: with delta = dt^2/2 a_new - r_2^p, r_k <- r_k^p + c_k delta.
#[inline(always)]
pub fn correct<T: Nordsieck>(r: &mut [T; 6], delta: T, c0: f64) {
    r[0] = r[0] + delta * c0;
    for k in 1..6 {
        r[k] = r[k] + delta * CORRECTOR[k];
    }
}

/// [`predict`] over many values at once: `r[k]` holds the k-th scaled
/// derivative of every value, component by component (a particle range's
/// positions or quaternions seen as `f64`s: [`crate::math::flat_mut`]).
/// Each element goes through exactly [`predict`]'s operations, so the
/// result is the same bits; the loop over elements is what the compiler
/// turns into vector instructions.
#[inline(always)]
pub fn predict_many(r: [&mut [f64]; 6]) {
    let [r0, r1, r2, r3, r4, r5] = r;
    let n = r0.len();
    let (r1, r2, r3, r4, r5) = (&mut r1[..n], &mut r2[..n], &mut r3[..n], &mut r4[..n], &mut r5[..n]);
    for j in 0..n {
        let mut a = [r0[j], r1[j], r2[j], r3[j], r4[j], r5[j]];
        predict(&mut a);
        (r0[j], r1[j], r2[j], r3[j], r4[j]) = (a[0], a[1], a[2], a[3], a[4]);
    }
}

/// [`correct`] over many values at once, with `delta[j]` the corrector
/// difference of element j (layout and bits as in [`predict_many`]).
#[inline(always)]
pub fn correct_many(r: [&mut [f64]; 6], delta: &[f64], c0: f64) {
    let [r0, r1, r2, r3, r4, r5] = r;
    let n = r0.len();
    let (r1, r2, r3, r4, r5, delta) =
        (&mut r1[..n], &mut r2[..n], &mut r3[..n], &mut r4[..n], &mut r5[..n], &delta[..n]);
    for j in 0..n {
        let mut a = [r0[j], r1[j], r2[j], r3[j], r4[j], r5[j]];
        correct(&mut a, delta[j], c0);
        (r0[j], r1[j], r2[j], r3[j], r4[j], r5[j]) = (a[0], a[1], a[2], a[3], a[4], a[5]);
    }
}
