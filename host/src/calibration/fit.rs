//! Calibration as the paper did it: the micro-parameters fitted to the
//! macroscopic targets (`shatter calibrate --fit`, docs/calibration.md).
//!
//! Three parameters meet three targets, in two stages:
//!
//! 1. **E_b and nu_b to E and nu**, on the elastic test (breaking off).
//!    Every beam stiffness is proportional to E_b at a fixed nu_b, and the
//!    contacts carry nothing at these strains, so E is proportional to E_b
//!    and nu depends on nu_b alone (nu_b sets G_b/E_b and so the
//!    transverse-to-axial stiffness ratio of the lattice). Each step sets
//!    E_b to E_b E_target/E and takes a secant step in nu_b on nu - nu_target
//!    (the first step a fixed probe), until both meet their tolerances.
//! 2. **One scale s on eps_0 and theta_0 to the compressive strength**, on
//!    the compression test (breaking on, k fixed): the failure strains
//!    scale with the thresholds and the stress at failure with them, so
//!    each step sets s to s sigma_target/sigma_c (a fixed-point step on a
//!    nearly proportional response), until within tolerance.
//!
//! Why not a general optimiser (argmin is a dependency): each evaluation is
//! a whole simulated test of minutes; a bracketing root finder spends two
//! evaluations on its bracket before it starts, and a three-parameter
//! least-squares search ignores the exact proportionalities above, which
//! make these iterations converge in two to four evaluations per stage.
//! Fragmentation outcomes never enter: only E, nu and sigma_c.

use serde::{Deserialize, Serialize};
use shatter_kernel::Executor;

use super::uniaxial::{self, Loading, UniaxialConfig};
use super::{CalibrationError, Readings, Tick};
use crate::material::MaterialFile;
use crate::specimen::ImpactSpecimen;

/// The macroscopic properties the fit aims at (default: \[W08\] Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// Young's modulus \[Pa\].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio \[-\].
    pub poisson_ratio: f64,
    /// Uniaxial compressive strength \[Pa\].
    pub compressive_strength_pa: f64,
}

impl Default for Targets {
    fn default() -> Self {
        Self { youngs_modulus_pa: 7.4e9, poisson_ratio: 0.2, compressive_strength_pa: 1.1e8 }
    }
}

/// How close is close enough, and how long to try.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Relative tolerance on E \[-\].
    pub youngs_modulus: f64,
    /// Absolute tolerance on nu \[-\].
    pub poisson_ratio: f64,
    /// Relative tolerance on the compressive strength \[-\].
    pub strength: f64,
    /// Most evaluations per stage.
    pub max_evaluations: usize,
}

impl Default for Tolerances {
    /// E within 1 %, the strength within 2 %, nu within 0.02: nu is a weak
    /// function of nu_b (on the paper's bar 0.183 at nu_b = 0.2 and 0.191 at
    /// nu_b = 0.499, docs/calibration.md), so a tighter band would drive nu_b
    /// to the edge of its physical range for a few thousandths of nu.
    fn default() -> Self {
        Self { youngs_modulus: 0.01, poisson_ratio: 0.02, strength: 0.02, max_evaluations: 6 }
    }
}

/// One evaluation of the fit.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Evaluation {
    /// `elastic` or `strength`.
    pub stage: &'static str,
    /// E_b tried \[Pa\].
    pub beam_modulus_pa: f64,
    /// nu_b tried \[-\].
    pub beam_poisson: f64,
    /// Threshold scale s tried (eps_0 and theta_0 over the starting ones) \[-\].
    pub threshold_scale: f64,
    /// Measured E \[Pa\] (elastic stage).
    pub youngs_modulus_pa: Option<f64>,
    /// Measured nu \[-\] (elastic stage).
    pub poisson_ratio: Option<f64>,
    /// Measured compressive strength \[Pa\] (strength stage).
    pub compressive_strength_pa: Option<f64>,
    /// Wall time of the evaluation \[s\].
    pub wall_s: f64,
}

/// The fit's outcome.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FitResult {
    /// The fitted material.
    pub material: MaterialFile,
    /// The targets.
    pub targets: Targets,
    /// Every evaluation, in order.
    pub evaluations: Vec<Evaluation>,
    /// Whether both stages met their tolerances.
    pub converged: bool,
}

/// The specimen `bar` with material `m` (thresholds redrawn under `seed`).
fn with_material(bar: &ImpactSpecimen, m: &MaterialFile, seed: u64) -> ImpactSpecimen {
    let mut s = bar.clone();
    m.apply_specimen(&mut s, seed);
    s
}

/// Fits `start`'s E_b, nu_b and threshold scale to `targets` on `bar`
/// (thresholds drawn under `seed`), with the tests `elastic` and
/// `compression`.
#[allow(clippy::too_many_arguments)]
pub fn fit<E: Executor>(
    bar: &ImpactSpecimen,
    seed: u64,
    readings: &Readings,
    start: MaterialFile,
    targets: Targets,
    tol: Tolerances,
    elastic: &UniaxialConfig,
    compression: &UniaxialConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<FitResult, CalibrationError> {
    if !(targets.youngs_modulus_pa > 0.0
        && targets.compressive_strength_pa > 0.0
        && targets.poisson_ratio > -1.0
        && targets.poisson_ratio < 0.5)
    {
        return Err(CalibrationError::Config(format!("fit targets out of range: {targets:?}")));
    }
    let readings = Readings { weibull_shape: start.weibull_shape, ..*readings };
    let mut m = start;
    let mut evaluations = Vec::new();
    let (eps0, theta0) = (start.eps_0, start.theta_0_rad);

    // Stage 1: E_b and nu_b.
    let mut last: Option<(f64, f64)> = None; // (nu_b, nu - target)
    let mut elastic_ok = false;
    for _ in 0..tol.max_evaluations {
        let t0 = std::time::Instant::now();
        let r = uniaxial::run(&with_material(bar, &m, seed), &readings, elastic, exec, tick)?;
        let (e, nu) = match (r.youngs_modulus_pa, r.poisson_ratio) {
            (Some(e), Some(nu)) if e > 0.0 => (e, nu),
            _ => return Err(CalibrationError::Config("fit: the elastic test gave no E or nu".into())),
        };
        evaluations.push(Evaluation {
            stage: "elastic",
            beam_modulus_pa: m.beam_modulus_pa,
            beam_poisson: m.beam_poisson,
            threshold_scale: m.eps_0 / eps0,
            youngs_modulus_pa: Some(e),
            poisson_ratio: Some(nu),
            compressive_strength_pa: None,
            wall_s: t0.elapsed().as_secs_f64(),
        });
        let miss = nu - targets.poisson_ratio;
        let e_ok = (e / targets.youngs_modulus_pa - 1.0).abs() <= tol.youngs_modulus;
        if e_ok && miss.abs() <= tol.poisson_ratio {
            elastic_ok = true;
            break;
        }
        m.beam_modulus_pa *= targets.youngs_modulus_pa / e;
        let next = match last {
            Some((nb, prev)) if (miss - prev).abs() > 1e-12 => {
                m.beam_poisson - miss * (m.beam_poisson - nb) / (miss - prev)
            }
            // nu rises with nu_b (a softer shear): probe in that direction.
            _ => m.beam_poisson - miss.signum() * 0.1,
        };
        last = Some((m.beam_poisson, miss));
        // Inside nu_b's physical range; at its edge only E_b still moves.
        m.beam_poisson = next.clamp(-0.9, 0.499);
    }

    // Stage 2: the threshold scale.
    let mut strength_ok = false;
    for _ in 0..tol.max_evaluations {
        let t0 = std::time::Instant::now();
        let r = uniaxial::run(&with_material(bar, &m, seed), &readings, compression, exec, tick)?;
        let sigma = r.peak_stress_pa;
        evaluations.push(Evaluation {
            stage: "strength",
            beam_modulus_pa: m.beam_modulus_pa,
            beam_poisson: m.beam_poisson,
            threshold_scale: m.eps_0 / eps0,
            youngs_modulus_pa: None,
            poisson_ratio: None,
            compressive_strength_pa: Some(sigma),
            wall_s: t0.elapsed().as_secs_f64(),
        });
        if sigma.is_nan() || sigma <= 0.0 {
            return Err(CalibrationError::Config("fit: the compression test gave no strength".into()));
        }
        if (sigma / targets.compressive_strength_pa - 1.0).abs() <= tol.strength {
            strength_ok = true;
            break;
        }
        let scale = m.eps_0 / eps0 * targets.compressive_strength_pa / sigma;
        m.eps_0 = eps0 * scale;
        m.theta_0_rad = theta0 * scale;
    }
    Ok(FitResult { material: m, targets, evaluations, converged: elastic_ok && strength_ok })
}

/// The compression test of the fit: the strength test of `shatter
/// calibrate` at `rate` \[1/s\] to `max_strain`, time step `dt` \[s\].
pub fn compression_test(rate: f64, max_strain: f64, dt: f64) -> UniaxialConfig {
    UniaxialConfig { strain_rate: rate, max_strain, dt_s: dt, ..UniaxialConfig::strength(Loading::Compression) }
}
