//! Weibull breaking thresholds (Eq. 6; docs/model.md, "Breaking"), drawn by inverse CDF:
//! x_th = x_0 (-ln(1 - U))^(1/k), U uniform in [0, 1).
//!
//! Thresholds are drawn per beam from a counter-based stream
//! ([`BeamStream`], seeded by the run's seed and the beam id), so a given
//! seed and beam always get the same thresholds, whatever the order in
//! which beams are created.

use rand_core::{Infallible, TryRng};

/// Shape and scales of the threshold distributions.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "serde", derive(serde::Serialize, serde::Deserialize))]
pub struct WeibullParams {
    /// Strain scale eps_0 \[-\].
    pub eps_0: f64,
    /// Bending-angle scale theta_0 \[rad\].
    pub theta_0: f64,
    /// Shape k \[-\] (docs/model.md, "Breaking": default 3, the reading that reproduces the paper's
    /// strength, `docs/calibration.md`; 0.3 as printed).
    pub shape: f64,
}

/// Table 1's strain scale eps_0 \[-\].
pub const TABLE_EPS_0: f64 = 0.02;
/// Table 1's angle scale theta_0 = 3 deg \[rad\].
pub const TABLE_THETA_0: f64 = 0.05235987755982989;

impl Default for WeibullParams {
    /// k = 3 and the scales that `shatter calibrate --fit
    /// --target-tensile-strain 0.019` found on the 16 x 8 x 8 mm bar at
    /// D_max = 0.5 mm (seed 1): the tensile test of \[C08\] (Fig. 2, linear
    /// to an abrupt failure at eps = 0.019), with the printed ratio
    /// eps_0/theta_0 = 0.02/3 deg; 2.034 times Table 1's scales
    /// (docs/calibration.md). The values are the fit's `material.json`, to
    /// the bit.
    fn default() -> Self {
        Self { eps_0: 0.04068934837136895, theta_0: 0.10654494111115685, shape: 3.0 }
    }
}

/// The inverse Weibull CDF at `u` in [0, 1): scale (-ln(1 - u))^(1/shape).
pub fn inverse_cdf(u: f64, scale: f64, shape: f64) -> f64 {
    scale * libm::pow(-libm::log1p(-u), 1.0 / shape)
}

/// The Weibull CDF 1 - exp(-(x/scale)^shape).
pub fn cdf(x: f64, scale: f64, shape: f64) -> f64 {
    if x <= 0.0 { 0.0 } else { -libm::expm1(-libm::pow(x / scale, shape)) }
}

/// A uniform double in [0, 1) from 53 random bits.
pub fn uniform<R: rand_core::Rng>(rng: &mut R) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// Draws (eps_th \[-\], theta_th \[rad\]) from `rng`. A draw of exactly zero is
/// moved to the smallest positive threshold so every beam can hold a
/// reference state.
pub fn draw<R: rand_core::Rng>(rng: &mut R, p: &WeibullParams) -> (f64, f64) {
    let e = inverse_cdf(uniform(rng), p.eps_0, p.shape).max(f64::MIN_POSITIVE);
    let t = inverse_cdf(uniform(rng), p.theta_0, p.shape).max(f64::MIN_POSITIVE);
    (e, t)
}

/// The thresholds of beam `beam_id` under `seed`.
pub fn thresholds_for(seed: u64, beam_id: u64, p: &WeibullParams) -> (f64, f64) {
    draw(&mut BeamStream::new(seed, beam_id), p)
}

/// SplitMix64 (Steele, Lea & Flood 2014) keyed by (seed, stream): a small
/// counter-based generator whose streams are independent for practical
/// purposes; it implements `rand_core`'s traits.
#[derive(Clone, Debug)]
pub struct BeamStream {
    state: u64,
}

impl BeamStream {
    /// Stream `stream` of `seed`.
    pub fn new(seed: u64, stream: u64) -> Self {
        let mut s = Self { state: seed ^ 0x9E37_79B9_7F4A_7C15 };
        let k = s.mix().wrapping_add(stream.wrapping_mul(0xD1B5_4A32_D192_ED03));
        Self { state: k }
    }

    fn mix(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

impl TryRng for BeamStream {
    type Error = Infallible;

    fn try_next_u32(&mut self) -> Result<u32, Infallible> {
        Ok((self.mix() >> 32) as u32)
    }

    fn try_next_u64(&mut self) -> Result<u64, Infallible> {
        Ok(self.mix())
    }

    fn try_fill_bytes(&mut self, dst: &mut [u8]) -> Result<(), Infallible> {
        for chunk in dst.chunks_mut(8) {
            let b = self.mix().to_le_bytes();
            chunk.copy_from_slice(&b[..chunk.len()]);
        }
        Ok(())
    }
}
