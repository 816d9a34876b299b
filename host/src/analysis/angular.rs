//! `g(theta)`: the angular pair distribution of broken-beam azimuths about
//! the vertical axis through the specimen centre (docs/model.md, "Analysis").
//!
//! The azimuths `phi = atan2(y, x)` are binned into `B` equal bins over the
//! full circle; the ordered pairs of distinct beams at bin lag `d` are the
//! circular autocorrelation `C(d) = sum_i h_i h_(i+d mod B)` (minus the
//! self-pairs at `d = 0`). Folding `d` and `B - d` together gives
//! `|phi_a - phi_b|` on `[0, 180 deg]`. For independent uniform azimuths
//! each lag holds `N (N - 1) / B` ordered pairs in expectation, exactly, so
//! `g = C / (N (N - 1) / B)` (per folded lag) is 1 without correlation.
//! Bins are few (hundreds), so the direct `O(B^2)` correlation is cheap;
//! no FFT.

use serde::{Deserialize, Serialize};

use super::BrokenBeam;

/// Which beams enter `g(theta)`: a zone of the specimen in its initial
/// configuration, tested on the initial beam midpoint relative to the
/// initial specimen centre (a material zone, unaffected by the specimen's
/// motion during the impact).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "kind")]
pub enum AngularZone {
    /// All broken beams.
    All,
    /// Beams whose midpoint height above the specimen centre lies in
    /// `[z_min_m, z_max_m]` \[m\].
    Slab {
        /// Lower bound \[m\].
        z_min_m: f64,
        /// Upper bound \[m\].
        z_max_m: f64,
    },
    /// Beams whose midpoint distance from the vertical axis lies in
    /// `[r_min_m, r_max_m]` \[m\].
    Ring {
        /// Inner radius \[m\].
        r_min_m: f64,
        /// Outer radius \[m\].
        r_max_m: f64,
    },
}

/// Which midpoint of a broken beam gives its azimuth.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MidpointAt {
    /// The midpoint at the time of breaking (docs/model.md, "Analysis").
    Breaking,
    /// The midpoint in the initial configuration.
    Initial,
}

/// Settings of `g(theta)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AngularConfig {
    /// Azimuth bins over the full circle (even, at least 4); `g` has
    /// `bins / 2 + 1` points from 0 to 180 deg.
    pub bins: usize,
    /// `g(theta)` of the beams broken up to each of these times \[s\]; one
    /// more of all broken beams is always computed.
    pub times_s: Vec<f64>,
    /// Which beams count.
    pub zone: AngularZone,
    /// Which midpoint gives the azimuth.
    pub midpoint: MidpointAt,
}

impl Default for AngularConfig {
    fn default() -> Self {
        Self { bins: 120, times_s: Vec::new(), zone: AngularZone::All, midpoint: MidpointAt::Breaking }
    }
}

/// `g(theta)` of one set of beams, pooled over realizations.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct AngularDistribution {
    /// Beams broken up to this time \[s\]; `None`: all broken beams.
    pub broken_before_s: Option<f64>,
    /// Broken beams that entered, all realizations together.
    pub broken_beams: u64,
    /// Pair angle of each point \[deg\], `0..=180`.
    pub theta_deg: Vec<f64>,
    /// `g(theta)` (1 without correlation; 0 where no pairs are expected).
    pub g: Vec<f64>,
}

/// Histogram of azimuths \[rad\] (any range) into `bins` bins over the circle.
pub fn azimuth_histogram(azimuths_rad: impl IntoIterator<Item = f64>, bins: usize) -> Vec<u64> {
    let mut h = vec![0u64; bins];
    let tau = std::f64::consts::TAU;
    for phi in azimuths_rad {
        let b = (phi.rem_euclid(tau) / tau * bins as f64) as usize;
        h[b.min(bins - 1)] += 1;
    }
    h
}

/// Observed and expected ordered pairs per folded lag `0..=B/2` of one
/// histogram.
pub fn folded_pair_counts(hist: &[u64]) -> (Vec<f64>, Vec<f64>) {
    let b = hist.len();
    let n: f64 = hist.iter().sum::<u64>() as f64;
    let lag = |d: usize| -> f64 { (0..b).map(|i| hist[i] as f64 * hist[(i + d) % b] as f64).sum() };
    let per_lag = n * (n - 1.0).max(0.0) / b as f64;
    let (mut observed, mut expected) = (Vec::new(), Vec::new());
    for d in 0..=b / 2 {
        let (c, multiplicity) = match d {
            0 => (lag(0) - n, 1.0),
            d if 2 * d == b => (lag(d), 1.0),
            d => (lag(d) + lag(b - d), 2.0),
        };
        observed.push(c);
        expected.push(per_lag * multiplicity);
    }
    (observed, expected)
}

/// `g` from summed observed and expected pair counts.
pub fn pair_distribution(observed: &[f64], expected: &[f64]) -> Vec<f64> {
    observed.iter().zip(expected).map(|(o, e)| if *e > 0.0 { o / e } else { 0.0 }).collect()
}

/// The azimuths \[rad\] of the beams of one realization inside the zone that
/// broke no later than `before_s` \[s\] (all if `None`), about the vertical
/// axis through the initial specimen centre `centre_m` \[m\] (the impact is
/// vertical, so the axis stays put). Beams on the axis have no azimuth and
/// are left out.
pub fn beam_azimuths(beams: &[BrokenBeam], centre_m: [f64; 3], cfg: &AngularConfig, before_s: Option<f64>) -> Vec<f64> {
    beams
        .iter()
        .filter(|b| before_s.is_none_or(|t| b.time_s <= t))
        .filter_map(|b| {
            let q = b.initial_midpoint_m;
            let inside = match cfg.zone {
                AngularZone::All => true,
                AngularZone::Slab { z_min_m, z_max_m } => (z_min_m..=z_max_m).contains(&(q[2] - centre_m[2])),
                AngularZone::Ring { r_min_m, r_max_m } => {
                    (r_min_m..=r_max_m).contains(&(q[0] - centre_m[0]).hypot(q[1] - centre_m[1]))
                }
            };
            let p = match cfg.midpoint {
                MidpointAt::Breaking => b.midpoint_m,
                MidpointAt::Initial => q,
            };
            let (x, y) = (p[0] - centre_m[0], p[1] - centre_m[1]);
            (inside && x.hypot(y) > 0.0).then(|| y.atan2(x))
        })
        .collect()
}

/// `g(theta)` pooled over realizations, each given as `(beams, centre)`.
pub fn angular_distribution<'a>(
    realizations: impl IntoIterator<Item = (&'a [BrokenBeam], [f64; 3])>,
    cfg: &AngularConfig,
    before_s: Option<f64>,
) -> AngularDistribution {
    let bins = cfg.bins.max(4) & !1;
    let mut observed = vec![0.0; bins / 2 + 1];
    let mut expected = vec![0.0; bins / 2 + 1];
    let mut broken_beams = 0;
    for (beams, centre) in realizations {
        let phi = beam_azimuths(beams, centre, cfg, before_s);
        broken_beams += phi.len() as u64;
        let (o, e) = folded_pair_counts(&azimuth_histogram(phi, bins));
        observed.iter_mut().zip(o).for_each(|(a, b)| *a += b);
        expected.iter_mut().zip(e).for_each(|(a, b)| *a += b);
    }
    AngularDistribution {
        broken_before_s: before_s,
        broken_beams,
        theta_deg: (0..=bins / 2).map(|d| d as f64 * 360.0 / bins as f64).collect(),
        g: pair_distribution(&observed, &expected),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pair_counts_match_brute_force() {
        let hist = [3u64, 0, 1, 4, 2, 0];
        let (observed, _) = folded_pair_counts(&hist);
        let mut brute = vec![0.0; 4];
        let bins: Vec<usize> = hist.iter().enumerate().flat_map(|(i, &n)| std::iter::repeat_n(i, n as usize)).collect();
        for (a, &ba) in bins.iter().enumerate() {
            for (c, &bc) in bins.iter().enumerate() {
                if a != c {
                    let d = (ba + 6 - bc) % 6;
                    brute[d.min(6 - d)] += 1.0;
                }
            }
        }
        assert_eq!(observed, brute);
    }

    #[test]
    fn azimuths_fall_in_their_bins() {
        let h = azimuth_histogram([0.0, -0.01, std::f64::consts::PI + 0.01], 4);
        assert_eq!(h, vec![1, 0, 1, 1]);
    }
}
