//! The power-law exponent `tau` of `F(m) ~ m^-tau` (docs/model.md, "Analysis"): least
//! squares of `ln F` against `ln m` over the binned distribution, and the
//! discrete power-law maximum likelihood of Clauset, Shalizi & Newman (SIAM
//! Review 51, 661, 2009) over fragment particle counts `k` in
//! `[k_min, k_max]`, with `P(k) = k^-tau / sum_{j=k_min}^{k_max} j^-tau`
//! (truncated above, since the range ends at `M_tot / 40`). Confidence
//! intervals by a seeded percentile bootstrap.

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::brent::BrentOpt;
use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use serde::{Deserialize, Serialize};
use statrs::statistics::{Data, OrderStatistics};

use super::distribution::{MassBins, MassDistribution};

/// A straight line fitted by ordinary least squares.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Line {
    pub slope: f64,
    pub intercept: f64,
    /// Standard error of the slope (0 for two points).
    pub slope_std_error: f64,
}

/// Ordinary least squares `y = a + b x`; `None` for fewer than two distinct
/// `x`.
pub(crate) fn fit_line(points: &[(f64, f64)]) -> Option<Line> {
    let n = points.len() as f64;
    if points.len() < 2 {
        return None;
    }
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    let slope_std_error = if points.len() > 2 {
        let rss: f64 = points.iter().map(|p| (p.1 - intercept - slope * p.0).powi(2)).sum();
        (rss / (n - 2.0) / sxx).sqrt()
    } else {
        0.0
    };
    Some(Line { slope, intercept, slope_std_error })
}

/// `F = A m^-tau` fitted by least squares on `ln F`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LeastSquaresPowerLaw {
    /// `tau`.
    pub tau: f64,
    /// Standard error of `tau` from the regression.
    pub tau_std_error: f64,
    /// `A` (dimensionless, as `F`).
    pub amplitude: f64,
    /// Bins used (non-empty, centre inside the range).
    pub bins: usize,
}

/// Least-squares `tau` over the non-empty bins of `dist` whose centre lies
/// in `[lo, hi]` (mass fractions); `None` with fewer than 3 such bins.
pub fn least_squares_tau(dist: &MassDistribution, lo: f64, hi: f64) -> Option<LeastSquaresPowerLaw> {
    let points: Vec<(f64, f64)> = dist.points_in(lo, hi).iter().map(|&(m, f)| (m.ln(), f.ln())).collect();
    if points.len() < 3 {
        return None;
    }
    let line = fit_line(&points)?;
    Some(LeastSquaresPowerLaw {
        tau: -line.slope,
        tau_std_error: line.slope_std_error,
        amplitude: line.intercept.exp(),
        bins: points.len(),
    })
}

/// Sufficient statistics of fragment particle counts inside `[k_min, k_max]`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CountStats {
    /// Fragments in range.
    pub n: u64,
    /// `sum ln k` over them.
    pub sum_ln_k: f64,
}

impl CountStats {
    /// The statistics of the `counts` inside `[k_min, k_max]`.
    pub fn new(counts: impl IntoIterator<Item = u64>, k_min: u64, k_max: u64) -> Self {
        let mut s = Self::default();
        for k in counts.into_iter().filter(|k| (k_min..=k_max).contains(k)) {
            s.n += 1;
            s.sum_ln_k += (k as f64).ln();
        }
        s
    }

    /// Adds `other`'s fragments.
    pub fn add(&mut self, other: &Self) {
        self.n += other.n;
        self.sum_ln_k += other.sum_ln_k;
    }
}

/// The discrete maximum-likelihood estimate.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MlePowerLaw {
    /// `tau`.
    pub tau: f64,
    /// `1 / sqrt(Fisher information)`.
    pub tau_std_error: f64,
    /// Fragments used.
    pub fragments: u64,
}

/// Minus the log-likelihood of the truncated discrete power law.
struct DiscreteNegLogLikelihood<'a> {
    stats: CountStats,
    /// `ln k` for `k = k_min..=k_max`.
    ln_k: &'a [f64],
}

impl DiscreteNegLogLikelihood<'_> {
    /// `(ln Z, <ln k>, <ln^2 k>)` under exponent `tau`.
    fn log_partition(&self, tau: f64) -> (f64, f64, f64) {
        let top = self.ln_k.iter().map(|&l| -tau * l).fold(f64::NEG_INFINITY, f64::max);
        let (mut z, mut z1, mut z2) = (0.0, 0.0, 0.0);
        for &l in self.ln_k {
            let w = (-tau * l - top).exp();
            z += w;
            z1 += w * l;
            z2 += w * l * l;
        }
        (top + z.ln(), z1 / z, z2 / z)
    }
}

impl CostFunction for DiscreteNegLogLikelihood<'_> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, tau: &f64) -> Result<f64, ArgminError> {
        Ok(*tau * self.stats.sum_ln_k + self.stats.n as f64 * self.log_partition(*tau).0)
    }
}

/// Search interval of the maximum-likelihood `tau`.
const TAU_BRACKET: (f64, f64) = (-2.0, 8.0);

/// The `ln k` table for `k_min..=k_max`.
pub fn ln_counts(k_min: u64, k_max: u64) -> Vec<f64> {
    (k_min..=k_max).map(|k| (k as f64).ln()).collect()
}

/// Discrete maximum-likelihood `tau` from the statistics of the fragments in
/// range, `ln_k` from [`ln_counts`]; `None` for fewer than 2 fragments or a
/// range of fewer than 2 counts.
pub fn mle_tau(stats: CountStats, ln_k: &[f64]) -> Option<MlePowerLaw> {
    if stats.n < 2 || ln_k.len() < 2 {
        return None;
    }
    let problem = DiscreteNegLogLikelihood { stats, ln_k };
    let solver = BrentOpt::new(TAU_BRACKET.0, TAU_BRACKET.1).set_tolerance(1e-10, 1e-10);
    let result = Executor::new(problem, solver).configure(|s| s.max_iters(200)).run().ok()?;
    let tau = result.state().best_param?;
    let problem = DiscreteNegLogLikelihood { stats, ln_k };
    let (_, mean, mean_sq) = problem.log_partition(tau);
    let info = stats.n as f64 * (mean_sq - mean * mean);
    Some(MlePowerLaw {
        tau,
        tau_std_error: if info > 0.0 { info.sqrt().recip() } else { f64::INFINITY },
        fragments: stats.n,
    })
}

/// One resampling unit of the bootstrap: a realization, or a single fragment
/// when there is only one realization.
#[derive(Clone, Debug, PartialEq)]
pub struct BootstrapUnit {
    /// Its non-zero fragment counts per bin of the common [`MassBins`], as
    /// `(bin, fragments)` (sparse: a fragment unit has one entry).
    pub fragments_per_bin: Vec<(usize, u64)>,
    /// Its fragments inside the maximum-likelihood range.
    pub stats: CountStats,
}

/// What a bootstrap resamples.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BootstrapOver {
    /// Whole realizations (two or more at this velocity).
    Realizations,
    /// Fragments of the only realization.
    Fragments,
}

/// Percentile bootstrap intervals of both estimates.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BootstrapIntervals {
    /// 95 % interval of the least-squares `tau`, if enough resamples gave a fit.
    pub tau_least_squares_ci95: Option<[f64; 2]>,
    /// 95 % interval of the maximum-likelihood `tau`.
    pub tau_mle_ci95: Option<[f64; 2]>,
}

fn percentile_interval(mut values: Vec<f64>, resamples: usize) -> Option<[f64; 2]> {
    values.retain(|v| v.is_finite());
    // Demand most resamples to succeed, else the interval hides failures.
    if values.len() < 20 || values.len() * 10 < resamples * 9 {
        return None;
    }
    let mut data = Data::new(values);
    Some([data.quantile(0.025), data.quantile(0.975)])
}

/// Percentile bootstrap: `resamples` draws of `units.len()` units with
/// replacement from a [`Pcg64`] seeded with `seed`, refitting both
/// estimates on each.
pub fn bootstrap(
    units: &[BootstrapUnit],
    bins: &MassBins,
    mass_range: (f64, f64),
    ln_k: &[f64],
    resamples: usize,
    seed: u64,
) -> BootstrapIntervals {
    let none = BootstrapIntervals { tau_least_squares_ci95: None, tau_mle_ci95: None };
    if units.len() < 2 || resamples == 0 {
        return none;
    }
    let mut rng = Pcg64::seed_from_u64(seed);
    let (mut ls, mut mle) = (Vec::with_capacity(resamples), Vec::with_capacity(resamples));
    let mut counts = vec![0u64; bins.len()];
    for _ in 0..resamples {
        counts.iter_mut().for_each(|c| *c = 0);
        let mut stats = CountStats::default();
        for _ in 0..units.len() {
            let u = &units[rng.random_range(0..units.len())];
            u.fragments_per_bin.iter().for_each(|&(b, n)| counts[b] += n);
            stats.add(&u.stats);
        }
        let dist = MassDistribution::from_counts(bins.clone(), counts.clone());
        ls.push(least_squares_tau(&dist, mass_range.0, mass_range.1).map_or(f64::NAN, |f| f.tau));
        mle.push(mle_tau(stats, ln_k).map_or(f64::NAN, |f| f.tau));
    }
    BootstrapIntervals {
        tau_least_squares_ci95: percentile_interval(ls, resamples),
        tau_mle_ci95: percentile_interval(mle, resamples),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_through_exact_points() {
        let l = fit_line(&[(0.0, 1.0), (1.0, 3.0), (2.0, 5.0)]).unwrap();
        assert!((l.slope - 2.0).abs() < 1e-12 && (l.intercept - 1.0).abs() < 1e-12);
        assert!(l.slope_std_error < 1e-12);
        assert!(fit_line(&[(1.0, 1.0), (1.0, 2.0)]).is_none());
    }

    #[test]
    fn mle_of_exact_expected_statistics_is_tau() {
        // Feed the expected sufficient statistic of tau = 2.2: the MLE must
        // return exactly that tau (the likelihood equation is <ln k> = mean).
        let ln_k = ln_counts(3, 400);
        let p = DiscreteNegLogLikelihood { stats: CountStats::default(), ln_k: &ln_k };
        let (_, mean, _) = p.log_partition(2.2);
        let stats = CountStats { n: 1000, sum_ln_k: 1000.0 * mean };
        let fit = mle_tau(stats, &ln_k).unwrap();
        assert!((fit.tau - 2.2).abs() < 1e-7, "{fit:?}");
    }
}
