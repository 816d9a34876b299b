//! Nonlinear fits to `F(m)` and Weibull fits to `Q3(s)` (docs/model.md, "Analysis").
//!
//! - Eq. 7, `F(m) = A [(1 - beta) m^-tau exp(-m/m0) + beta exp(-m/m1)]`, by
//!   Levenberg-Marquardt on `ln F`. `F` here is a normalised density, so the
//!   form needs the overall amplitude `A`; internally the two terms carry
//!   independent positive amplitudes `A (1 - beta)` and `A beta`, which is the
//!   same family and better conditioned.
//! - Eq. 8, the Weibull form of the large-mass bump,
//!   `F(m) = A (k/m_c) (m/m_c)^(k-1) exp(-(m/m_c)^k)`, on the bins above a
//!   threshold mass, the same way.
//! - `Q3(s) = 1 - exp(-(s/s_c)^k_s)`: by linearisation,
//!   `ln(-ln(1 - Q3)) = k_s ln s - k_s ln s_c`, least squares on the points
//!   with `Q3` inside a range, and by maximising the mass-weighted likelihood
//!   `sum_f w_f ln f_W(s_f; s_c, k_s)`, profiled over `s_c`
//!   (`s_c^k = sum w s^k / sum w` at fixed `k`), Brent's method in `ln k`.
//!
//! levenberg-marquardt 0.15 is built on nalgebra 0.34 (`nalgebra_lm` here);
//! its vectors stay inside this file.

use argmin::core::{CostFunction, Error as ArgminError, Executor};
use argmin::solver::brent::BrentOpt;
use levenberg_marquardt::{LeastSquaresProblem, LevenbergMarquardt};
use nalgebra_lm::{DMatrix, DVector, Dyn, Owned};
use serde::{Deserialize, Serialize};
use statrs::distribution::{Continuous, ContinuousCDF, Weibull};

use super::distribution::{SizeDistribution, SizeSample};
use super::powerlaw::fit_line;

/// A model of `ln F(m)` with its gradient in the (internal) parameters.
trait LogModel {
    const PARAMS: usize;
    /// `ln F(m)`; writes `d ln F / d p` into `grad`.
    fn ln_value(&self, p: &[f64], m: f64, grad: &mut [f64]) -> f64;
}

/// `ln F` residuals of a [`LogModel`] at `(m, ln F_observed)` points.
struct LogResiduals<'a, M: LogModel> {
    model: &'a M,
    points: &'a [(f64, f64)],
    params: DVector<f64>,
}

impl<M: LogModel> LeastSquaresProblem<f64, Dyn, Dyn> for LogResiduals<'_, M> {
    type ResidualStorage = Owned<f64, Dyn>;
    type JacobianStorage = Owned<f64, Dyn, Dyn>;
    type ParameterStorage = Owned<f64, Dyn>;

    fn set_params(&mut self, x: &DVector<f64>) {
        self.params.copy_from(x);
    }

    fn params(&self) -> DVector<f64> {
        self.params.clone()
    }

    fn residuals(&self) -> Option<DVector<f64>> {
        let mut grad = vec![0.0; M::PARAMS];
        let p = self.params.as_slice();
        let r = DVector::from_iterator(
            self.points.len(),
            self.points.iter().map(|&(m, ln_f)| self.model.ln_value(p, m, &mut grad) - ln_f),
        );
        r.iter().all(|v| v.is_finite()).then_some(r)
    }

    fn jacobian(&self) -> Option<DMatrix<f64>> {
        let mut j = DMatrix::zeros(self.points.len(), M::PARAMS);
        let mut grad = vec![0.0; M::PARAMS];
        let p = self.params.as_slice();
        for (row, &(m, _)) in self.points.iter().enumerate() {
            self.model.ln_value(p, m, &mut grad);
            for (col, g) in grad.iter().enumerate() {
                j[(row, col)] = *g;
            }
        }
        j.iter().all(|v| v.is_finite()).then_some(j)
    }
}

/// The best Levenberg-Marquardt fit over several starts: parameters and the
/// rms residual of `ln F`.
fn fit_log_model<M: LogModel>(model: &M, points: &[(f64, f64)], starts: &[Vec<f64>]) -> Option<(Vec<f64>, f64)> {
    let mut best: Option<(Vec<f64>, f64)> = None;
    for start in starts {
        let problem = LogResiduals { model, points, params: DVector::from_column_slice(start) };
        let (solved, report) = LevenbergMarquardt::new().with_patience(200).minimize(problem);
        if !report.termination.was_successful() {
            continue;
        }
        let Some(r) = solved.residuals() else { continue };
        let rms = (r.norm_squared() / points.len() as f64).sqrt();
        if best.as_ref().is_none_or(|b| rms < b.1) {
            best = Some((solved.params.as_slice().to_vec(), rms));
        }
    }
    best
}

/// `ln(e^a + e^b)` and the share `e^a / (e^a + e^b)`.
fn log_add_exp(a: f64, b: f64) -> (f64, f64) {
    let top = a.max(b);
    let (ea, eb) = ((a - top).exp(), (b - top).exp());
    (top + (ea + eb).ln(), ea / (ea + eb))
}

/// Eq. 7 with internal parameters `[ln A(1-beta), tau, ln m0, ln A beta, ln m1]`.
struct TwoTermModel;

impl LogModel for TwoTermModel {
    const PARAMS: usize = 5;

    fn ln_value(&self, p: &[f64], m: f64, grad: &mut [f64]) -> f64 {
        let (m0, m1) = (p[2].exp(), p[4].exp());
        let ln_power = p[0] - p[1] * m.ln() - m / m0;
        let ln_exp = p[3] - m / m1;
        let (value, share) = log_add_exp(ln_power, ln_exp);
        let other = 1.0 - share;
        grad.copy_from_slice(&[share, -m.ln() * share, m / m0 * share, other, m / m1 * other]);
        value
    }
}

/// Eq. 7 fitted to `F(m)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TwoTermFit {
    /// `A` (dimensionless, as `F`).
    pub amplitude: f64,
    /// `tau`.
    pub tau: f64,
    /// Cut-off `m0` of the power law (mass fraction).
    pub m0: f64,
    /// Weight `beta` of the exponential term.
    pub beta: f64,
    /// Scale `m1` of the exponential term (mass fraction).
    pub m1: f64,
    /// Root mean square of the `ln F` residuals.
    pub rms_log_residual: f64,
    /// Bins used.
    pub bins: usize,
}

impl TwoTermFit {
    /// `F(m)` of the fitted form.
    pub fn density(&self, m: f64) -> f64 {
        self.amplitude
            * ((1.0 - self.beta) * m.powf(-self.tau) * (-m / self.m0).exp() + self.beta * (-m / self.m1).exp())
    }
}

/// Eq. 7 fitted to the points `(m, F)` (all `F > 0`); `tau_guess` starts
/// the search (e.g. the least-squares `tau`). `None` with fewer than 7
/// points or no converged start.
pub fn fit_two_term(points: &[(f64, f64)], tau_guess: f64) -> Option<TwoTermFit> {
    if points.len() < 7 {
        return None;
    }
    let logs: Vec<(f64, f64)> = points.iter().map(|&(m, f)| (m, f.ln())).collect();
    let (first, last) = (logs[0], logs[logs.len() - 1]);
    let mut starts = Vec::new();
    for m0 in [0.01, 0.1, 1.0] {
        for m1 in [0.03, 0.3] {
            let a1 = first.1 + tau_guess * first.0.ln();
            let a2 = last.1 + last.0 / m1 - 1.0;
            starts.push(vec![a1, tau_guess, f64::ln(m0), a2, f64::ln(m1)]);
        }
    }
    let (p, rms) = fit_log_model(&TwoTermModel, &logs, &starts)?;
    let (a_power, a_exp) = (p[0].exp(), p[3].exp());
    let fit = TwoTermFit {
        amplitude: a_power + a_exp,
        tau: p[1],
        m0: p[2].exp(),
        beta: a_exp / (a_power + a_exp),
        m1: p[4].exp(),
        rms_log_residual: rms,
        bins: points.len(),
    };
    [fit.amplitude, fit.tau, fit.m0, fit.beta, fit.m1].iter().all(|v| v.is_finite()).then_some(fit)
}

/// Eq. 8 with internal parameters `[ln A, ln k, ln m_c]`.
struct BumpModel;

impl LogModel for BumpModel {
    const PARAMS: usize = 3;

    fn ln_value(&self, p: &[f64], m: f64, grad: &mut [f64]) -> f64 {
        let k = p[1].exp();
        let ln_x = m.ln() - p[2];
        let xk = (k * ln_x).exp();
        grad.copy_from_slice(&[1.0, 1.0 + k * ln_x - k * xk * ln_x, -k + k * xk]);
        p[0] + p[1] - p[2] + (k - 1.0) * ln_x - xk
    }
}

/// Eq. 8 fitted to the large-mass bump of `F(m)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BumpFit {
    /// `A`: the fraction of all fragments the bump holds.
    pub amplitude: f64,
    /// Weibull shape `k`.
    pub shape: f64,
    /// Weibull scale `m_c` (mass fraction).
    pub scale: f64,
    /// Root mean square of the `ln F` residuals.
    pub rms_log_residual: f64,
    /// Bins used.
    pub bins: usize,
}

impl BumpFit {
    /// `F(m)` of the fitted form.
    pub fn density(&self, m: f64) -> f64 {
        let x = m / self.scale;
        self.amplitude * self.shape / self.scale * x.powf(self.shape - 1.0) * (-x.powf(self.shape)).exp()
    }
}

/// Eq. 8 fitted to the points `(m, F)` (all `F > 0`); `None` with fewer
/// than 4 points or no converged start.
pub fn fit_bump(points: &[(f64, f64)]) -> Option<BumpFit> {
    if points.len() < 4 {
        return None;
    }
    let logs: Vec<(f64, f64)> = points.iter().map(|&(m, f)| (m, f.ln())).collect();
    let peak = logs.iter().copied().max_by(|a, b| a.1.total_cmp(&b.1))?;
    let ln_mc = logs.iter().map(|p| p.0.ln()).sum::<f64>() / logs.len() as f64;
    let starts: Vec<Vec<f64>> = [0.7f64, 2.0, 5.0]
        .iter()
        .map(|&k| {
            let mut g = [0.0; 3];
            let shape_only = BumpModel.ln_value(&[0.0, k.ln(), ln_mc], peak.0, &mut g);
            vec![peak.1 - shape_only, k.ln(), ln_mc]
        })
        .collect();
    let (p, rms) = fit_log_model(&BumpModel, &logs, &starts)?;
    let fit = BumpFit {
        amplitude: p[0].exp(),
        shape: p[1].exp(),
        scale: p[2].exp(),
        rms_log_residual: rms,
        bins: points.len(),
    };
    [fit.amplitude, fit.shape, fit.scale].iter().all(|v| v.is_finite()).then_some(fit)
}

/// `Q3(s) = 1 - exp(-(s/s_c)^k_s)`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeWeibull {
    /// Scale `s_c` (normalised size).
    pub scale_s_c: f64,
    /// Shape `k_s`.
    pub shape_k_s: f64,
    /// Points (linearised) or fragments (likelihood) used.
    pub points: usize,
}

impl SizeWeibull {
    /// The fitted `Q3(s)`.
    pub fn q3(&self, s: f64) -> f64 {
        Weibull::new(self.shape_k_s, self.scale_s_c).map_or(f64::NAN, |w| w.cdf(s))
    }
}

/// The linearised fit on the mid-step points with `lo < Q3 < hi`; `None`
/// with fewer than 3 such points.
pub fn fit_q3_linearised(q3: &SizeDistribution, lo: f64, hi: f64) -> Option<SizeWeibull> {
    let points: Vec<(f64, f64)> = q3
        .size
        .iter()
        .zip(&q3.q3_midstep)
        .filter(|&(&s, &q)| s > 0.0 && q > lo && q < hi)
        .map(|(&s, &q)| (s.ln(), (-(1.0 - q).ln()).ln()))
        .collect();
    if points.len() < 3 {
        return None;
    }
    let line = fit_line(&points)?;
    let shape_k_s = line.slope;
    (shape_k_s > 0.0).then(|| SizeWeibull {
        scale_s_c: (-line.intercept / shape_k_s).exp(),
        shape_k_s,
        points: points.len(),
    })
}

/// Minus the mass-weighted Weibull log-likelihood, profiled over the scale.
struct ProfiledNegLogLikelihood<'a> {
    samples: &'a [SizeSample],
    total_weight: f64,
}

impl ProfiledNegLogLikelihood<'_> {
    /// The likelihood-maximising scale at shape `k`.
    fn scale(&self, k: f64) -> f64 {
        let moment: f64 = self.samples.iter().map(|s| s.weight * s.size.powf(k)).sum();
        (moment / self.total_weight).powf(k.recip())
    }
}

impl CostFunction for ProfiledNegLogLikelihood<'_> {
    type Param = f64;
    type Output = f64;

    fn cost(&self, ln_k: &f64) -> Result<f64, ArgminError> {
        let k = ln_k.exp();
        let w = Weibull::new(k, self.scale(k))?;
        Ok(-self.samples.iter().map(|s| s.weight * w.ln_pdf(s.size)).sum::<f64>())
    }
}

/// The mass-weighted maximum-likelihood fit; `None` with fewer than 3
/// samples of positive size and weight.
pub fn fit_q3_mle(samples: &[SizeSample]) -> Option<SizeWeibull> {
    let used: Vec<SizeSample> = samples.iter().copied().filter(|s| s.size > 0.0 && s.weight > 0.0).collect();
    if used.len() < 3 {
        return None;
    }
    let problem = ProfiledNegLogLikelihood { samples: &used, total_weight: used.iter().map(|s| s.weight).sum() };
    let solver = BrentOpt::new(0.05f64.ln(), 50f64.ln()).set_tolerance(1e-10, 1e-10);
    let result = Executor::new(problem, solver).configure(|s| s.max_iters(200)).run().ok()?;
    let shape_k_s = result.state().best_param?.exp();
    let problem = ProfiledNegLogLikelihood { samples: &used, total_weight: used.iter().map(|s| s.weight).sum() };
    Some(SizeWeibull { scale_s_c: problem.scale(shape_k_s), shape_k_s, points: used.len() })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The analytic gradients against central differences.
    fn check_gradient<M: LogModel>(model: &M, p: &[f64], m: f64) {
        let mut g = vec![0.0; M::PARAMS];
        let mut scratch = vec![0.0; M::PARAMS];
        model.ln_value(p, m, &mut g);
        for i in 0..M::PARAMS {
            let h = 1e-6;
            let (mut up, mut down) = (p.to_vec(), p.to_vec());
            up[i] += h;
            down[i] -= h;
            let numeric = (model.ln_value(&up, m, &mut scratch) - model.ln_value(&down, m, &mut scratch)) / (2.0 * h);
            assert!((numeric - g[i]).abs() < 1e-6 * (1.0 + numeric.abs()), "param {i}: {numeric} vs {}", g[i]);
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        for m in [1e-4, 0.01, 0.3] {
            check_gradient(&TwoTermModel, &[-8.0, 1.7, (0.05f64).ln(), 0.5, (0.2f64).ln()], m);
            check_gradient(&BumpModel, &[-1.0, (2.5f64).ln(), (0.3f64).ln()], m);
        }
    }
}
