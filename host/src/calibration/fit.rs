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
//! 2. **The thresholds to the strength targets**, on the tension and/or
//!    compression test (breaking on, k fixed). The breaking rule is
//!    homogeneous of degree one in (strain, angle) over (eps_th, theta_th),
//!    and in the small-strain regime the beams' strains and angles grow in
//!    proportion to the applied strain: scaling eps_0 and theta_0 by one
//!    factor c scales every failure strain, and the stress at failure, by c
//!    (rate effects aside). What the ratio eps_0/theta_0 changes is the
//!    mix of strain and angle failures, and so the shape of the curves
//!    (their linearity, the ratio of compressive to tensile strength).
//!    * one target (the compressive strength, the tensile strength or the
//!      tensile strain at the peak): one scale on both, each step
//!      c <- c target/measured (a fixed-point step on a proportional
//!      response);
//!    * two targets: two scales, written as a common scale c and the ratio
//!      r = eps_0/theta_0. In logarithms, y_i = ln(measured_i/target_i) =
//!      ln c + f_i(ln r), so one probe of r gives the slopes g_i = df_i/d ln r
//!      and a Newton step solves both; each further evaluation updates g
//!      by a secant. Where g_1 = g_2 the two targets respond alike to the
//!      ratio and cannot both be met: the fit says so.
//!
//! Why not a general optimiser (argmin is a dependency): each evaluation is
//! a whole simulated test of minutes; a bracketing root finder spends two
//! evaluations on its bracket before it starts, and a three-parameter
//! least-squares search ignores the exact proportionalities above, which
//! make these iterations converge in two to four evaluations per stage.
//! Fragmentation outcomes never enter: only E, nu and sigma_c.

use serde::{Deserialize, Serialize};
use shatter_kernel::Executor;
use shatter_kernel::params::BeamMaterial;

use super::paper;
use super::uniaxial::{self, Loading, UniaxialConfig};
use super::{CalibrationError, CalibrationReadings, Tick};
use crate::material::MaterialFile;
use crate::specimen::ImpactSpecimen;

/// The macroscopic properties the fit aims at (default: \[W08\] Table 1).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Targets {
    /// Young's modulus \[Pa\].
    pub youngs_modulus_pa: f64,
    /// Poisson's ratio \[-\].
    pub poisson_ratio: f64,
    /// Uniaxial compressive strength \[Pa\] (a strength-stage target).
    pub compressive_strength_pa: Option<f64>,
    /// Uniaxial tensile strength \[Pa\] (a strength-stage target).
    pub tensile_strength_pa: Option<f64>,
    /// Strain at the peak of the tensile curve \[-\] (a strength-stage target).
    pub tensile_strain_at_peak: Option<f64>,
}

impl Default for Targets {
    /// Table 1's E and nu; the strength stage aims at the tensile test of
    /// \[C08\] (failure at [`paper::TENSILE_FAILURE_STRAIN`]), with one scale on both thresholds
    /// (docs/calibration.md, "Chosen defaults and why"): the
    /// fit that gave the built-in thresholds.
    fn default() -> Self {
        Self {
            youngs_modulus_pa: paper::YOUNGS_MODULUS_PA,
            poisson_ratio: paper::POISSON_RATIO,
            compressive_strength_pa: None,
            tensile_strength_pa: None,
            tensile_strain_at_peak: Some(paper::TENSILE_FAILURE_STRAIN),
        }
    }
}

impl Targets {
    /// Targets E \[Pa\] and nu \[-\] with the strength-stage targets given
    /// (compressive strength \[Pa\], tensile strength \[Pa\], strain at the
    /// tensile peak \[-\]); where none of the three is given, the built-in
    /// ones ([`Targets::default`]'s).
    pub fn with_strengths(
        youngs_modulus_pa: f64,
        poisson_ratio: f64,
        compressive_strength_pa: Option<f64>,
        tensile_strength_pa: Option<f64>,
        tensile_strain_at_peak: Option<f64>,
    ) -> Self {
        let given = [compressive_strength_pa, tensile_strength_pa, tensile_strain_at_peak];
        let strengths = if given.iter().all(Option::is_none) {
            Self::default()
        } else {
            Self { compressive_strength_pa, tensile_strength_pa, tensile_strain_at_peak, ..Self::default() }
        };
        Self { youngs_modulus_pa, poisson_ratio, ..strengths }
    }
}

/// A quantity of the strength stage.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum StrengthQuantity {
    /// The peak |stress| of the compression test \[Pa\].
    CompressiveStrength,
    /// The peak stress of the tension test \[Pa\].
    TensileStrength,
    /// The strain at the peak of the tension test \[-\].
    TensileStrainAtPeak,
}

impl StrengthQuantity {
    fn name(self) -> &'static str {
        match self {
            Self::CompressiveStrength => "compressive strength",
            Self::TensileStrength => "tensile strength",
            Self::TensileStrainAtPeak => "tensile strain at the peak",
        }
    }
}

impl Targets {
    /// The strength stage's targets, in a fixed order.
    pub fn strength(&self) -> Vec<(StrengthQuantity, f64)> {
        [
            (StrengthQuantity::CompressiveStrength, self.compressive_strength_pa),
            (StrengthQuantity::TensileStrength, self.tensile_strength_pa),
            (StrengthQuantity::TensileStrainAtPeak, self.tensile_strain_at_peak),
        ]
        .into_iter()
        .filter_map(|(q, v)| v.map(|v| (q, v)))
        .collect()
    }

    /// Checks the targets; the message names the one out of range.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.youngs_modulus_pa.is_finite() && self.youngs_modulus_pa > 0.0) {
            return Err(format!("fit target Young's modulus must be positive, got {} Pa", self.youngs_modulus_pa));
        }
        if !(self.poisson_ratio > -1.0 && self.poisson_ratio < 0.5) {
            return Err(format!("fit target Poisson's ratio must be in (-1, 0.5), got {}", self.poisson_ratio));
        }
        let strength = self.strength();
        if strength.len() > 2 {
            return Err("the fit takes at most two strength targets (two threshold scales): got three".into());
        }
        for (q, v) in strength {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("fit target {} must be positive, got {v}", q.name()));
            }
        }
        Ok(())
    }
}

/// How close is close enough, and how long to try.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Tolerances {
    /// Relative tolerance on E \[-\].
    pub youngs_modulus: f64,
    /// Absolute tolerance on nu \[-\].
    pub poisson_ratio: f64,
    /// Relative tolerance on each strength target \[-\].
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
    /// The beam material tried (E_b \[Pa\], nu_b, the law), under the
    /// material file's keys.
    #[serde(flatten)]
    pub beam: BeamMaterial,
    /// eps_0 tried over the starting one \[-\].
    pub eps_0_scale: f64,
    /// theta_0 tried over the starting one \[-\].
    pub theta_0_scale: f64,
    /// Measured E \[Pa\] (elastic stage).
    pub youngs_modulus_pa: Option<f64>,
    /// Measured nu \[-\] (elastic stage).
    pub poisson_ratio: Option<f64>,
    /// Measured compressive strength \[Pa\] (strength stage).
    pub compressive_strength_pa: Option<f64>,
    /// Measured tensile strength \[Pa\] (strength stage).
    pub tensile_strength_pa: Option<f64>,
    /// Measured strain at the tensile peak \[-\] (strength stage).
    pub tensile_strain_at_peak: Option<f64>,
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

impl Evaluation {
    /// An evaluation of material `m` (scales relative to `start`), nothing
    /// measured yet.
    fn of(m: &MaterialFile, start: &MaterialFile) -> Self {
        Self {
            stage: "",
            beam: m.beam,
            eps_0_scale: m.eps_0 / start.eps_0,
            theta_0_scale: m.theta_0_rad / start.theta_0_rad,
            youngs_modulus_pa: None,
            poisson_ratio: None,
            compressive_strength_pa: None,
            tensile_strength_pa: None,
            tensile_strain_at_peak: None,
            wall_s: 0.0,
        }
    }
}

/// The specimen `bar` with material `m` (thresholds redrawn under `seed`).
fn with_material(bar: &ImpactSpecimen, m: &MaterialFile, seed: u64) -> ImpactSpecimen {
    let mut s = bar.clone();
    m.apply_specimen(&mut s, seed);
    s
}

/// The strength tests of the fit: tension and compression at the strength
/// test's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrengthTests {
    /// The tension test (breaking on).
    pub tension: UniaxialConfig,
    /// The compression test (breaking on).
    pub compression: UniaxialConfig,
}

impl StrengthTests {
    /// The strength tests of `shatter calibrate` at `rate` \[1/s\] to
    /// `max_strain`, time step `dt` \[s\].
    pub fn new(rate: f64, max_strain: f64, dt: f64) -> Self {
        let at =
            |loading| UniaxialConfig { strain_rate: rate, max_strain, dt_s: dt, ..UniaxialConfig::strength(loading) };
        Self { tension: at(Loading::Tension), compression: at(Loading::Compression) }
    }
}

/// Fits `start`'s E_b, nu_b and threshold scales to `targets` on `bar`
/// (thresholds drawn under `seed`), with the tests `elastic` and
/// `strength`.
#[allow(clippy::too_many_arguments)]
pub fn fit<E: Executor>(
    bar: &ImpactSpecimen,
    seed: u64,
    readings: &CalibrationReadings,
    start: MaterialFile,
    targets: Targets,
    tol: Tolerances,
    elastic: &UniaxialConfig,
    strength: &StrengthTests,
    exec: &E,
    tick: Tick<'_>,
) -> Result<FitResult, CalibrationError> {
    targets.validate().map_err(CalibrationError::Config)?;
    let readings = CalibrationReadings { weibull_shape: start.weibull_shape, ..*readings };
    let mut evaluations = Vec::new();
    let (m, elastic_ok) =
        fit_elastic(bar, seed, &readings, start, &targets, &tol, elastic, exec, tick, &mut evaluations)?;
    let (m, strength_ok) = fit_strength(
        bar,
        seed,
        &readings,
        m,
        (start.eps_0, start.theta_0_rad),
        &targets,
        &tol,
        strength,
        exec,
        tick,
        &mut evaluations,
    )?;
    Ok(FitResult { material: m, targets, evaluations, converged: elastic_ok && strength_ok })
}

/// Stage 1: E_b and nu_b to E and nu.
#[allow(clippy::too_many_arguments)]
fn fit_elastic<E: Executor>(
    bar: &ImpactSpecimen,
    seed: u64,
    readings: &CalibrationReadings,
    start: MaterialFile,
    targets: &Targets,
    tol: &Tolerances,
    elastic: &UniaxialConfig,
    exec: &E,
    tick: Tick<'_>,
    evaluations: &mut Vec<Evaluation>,
) -> Result<(MaterialFile, bool), CalibrationError> {
    let mut m = start;
    let mut last: Option<(f64, f64)> = None; // (nu_b, nu - target)
    for _ in 0..tol.max_evaluations {
        let t0 = std::time::Instant::now();
        let r = uniaxial::run(&with_material(bar, &m, seed), readings, elastic, exec, tick)?;
        let (e, nu) = match (r.youngs_modulus_pa, r.poisson_ratio) {
            (Some(e), Some(nu)) if e > 0.0 => (e, nu),
            _ => return Err(CalibrationError::Config("fit: the elastic test gave no E or nu".into())),
        };
        evaluations.push(Evaluation {
            stage: "elastic",
            youngs_modulus_pa: Some(e),
            poisson_ratio: Some(nu),
            wall_s: t0.elapsed().as_secs_f64(),
            ..Evaluation::of(&m, &start)
        });
        let miss = nu - targets.poisson_ratio;
        let e_ok = (e / targets.youngs_modulus_pa - 1.0).abs() <= tol.youngs_modulus;
        if e_ok && miss.abs() <= tol.poisson_ratio {
            return Ok((m, true));
        }
        m.beam.youngs_modulus *= targets.youngs_modulus_pa / e;
        let next = match last {
            Some((nb, prev)) if (miss - prev).abs() > 1e-12 => {
                m.beam.poisson_ratio - miss * (m.beam.poisson_ratio - nb) / (miss - prev)
            }
            // nu rises with nu_b (a softer shear): probe in that direction.
            _ => m.beam.poisson_ratio - miss.signum() * 0.1,
        };
        last = Some((m.beam.poisson_ratio, miss));
        // Inside nu_b's physical range; at its edge only E_b still moves.
        m.beam.poisson_ratio = next.clamp(-0.9, 0.499);
    }
    Ok((m, false))
}

/// The strength-stage quantities of `m`, in the order of `wanted`, with
/// the evaluation that records them.
#[allow(clippy::too_many_arguments)]
fn measure_strength<E: Executor>(
    bar: &ImpactSpecimen,
    seed: u64,
    readings: &CalibrationReadings,
    m: &MaterialFile,
    start: &MaterialFile,
    wanted: &[(StrengthQuantity, f64)],
    tests: &StrengthTests,
    exec: &E,
    tick: Tick<'_>,
) -> Result<(Vec<f64>, Evaluation), CalibrationError> {
    let t0 = std::time::Instant::now();
    let specimen = with_material(bar, m, seed);
    let mut ev = Evaluation { stage: "strength", ..Evaluation::of(m, start) };
    if wanted.iter().any(|(q, _)| *q != StrengthQuantity::CompressiveStrength) {
        let r = uniaxial::run(&specimen, readings, &tests.tension, exec, tick)?;
        ev.tensile_strength_pa = Some(r.peak_stress_pa);
        ev.tensile_strain_at_peak = Some(r.strain_at_peak);
    }
    if wanted.iter().any(|(q, _)| *q == StrengthQuantity::CompressiveStrength) {
        let r = uniaxial::run(&specimen, readings, &tests.compression, exec, tick)?;
        ev.compressive_strength_pa = Some(r.peak_stress_pa);
    }
    ev.wall_s = t0.elapsed().as_secs_f64();
    let mut values = Vec::with_capacity(wanted.len());
    for (q, _) in wanted {
        let v = match q {
            StrengthQuantity::CompressiveStrength => ev.compressive_strength_pa,
            StrengthQuantity::TensileStrength => ev.tensile_strength_pa,
            StrengthQuantity::TensileStrainAtPeak => ev.tensile_strain_at_peak,
        };
        match v {
            Some(v) if v.is_finite() && v > 0.0 => values.push(v),
            _ => return Err(CalibrationError::Config(format!("fit: the strength tests gave no {}", q.name()))),
        }
    }
    Ok((values, ev))
}

/// Stage 2: eps_0 and theta_0 to the strength targets (one common scale
/// for one target, a scale and the ratio eps_0/theta_0 for two).
#[allow(clippy::too_many_arguments)]
fn fit_strength<E: Executor>(
    bar: &ImpactSpecimen,
    seed: u64,
    readings: &CalibrationReadings,
    mut m: MaterialFile,
    origin: (f64, f64),
    targets: &Targets,
    tol: &Tolerances,
    tests: &StrengthTests,
    exec: &E,
    tick: Tick<'_>,
    evaluations: &mut Vec<Evaluation>,
) -> Result<(MaterialFile, bool), CalibrationError> {
    let wanted = targets.strength();
    if wanted.is_empty() {
        return Ok((m, true));
    }
    let start = MaterialFile { eps_0: origin.0, theta_0_rad: origin.1, ..m };
    // ln c (common scale) and ln r (eps_0/theta_0) relative to the start.
    let (mut ln_c, mut ln_r) = (0.0f64, 0.0f64);
    let set = |m: &mut MaterialFile, ln_c: f64, ln_r: f64| {
        m.eps_0 = origin.0 * (ln_c + 0.5 * ln_r).exp();
        m.theta_0_rad = origin.1 * (ln_c - 0.5 * ln_r).exp();
    };
    let mut previous: Option<(f64, f64, Vec<f64>)> = None; // (ln_c, ln_r, y)
    let mut slopes: Option<Vec<f64>> = None; // g_i = d y_i / d ln r
    for _ in 0..tol.max_evaluations {
        set(&mut m, ln_c, ln_r);
        let (values, ev) = measure_strength(bar, seed, readings, &m, &start, &wanted, tests, exec, tick)?;
        evaluations.push(ev);
        let y: Vec<f64> = values.iter().zip(&wanted).map(|(v, (_, t))| (v / t).ln()).collect();
        if values.iter().zip(&wanted).all(|(v, (_, t))| (v / t - 1.0).abs() <= tol.strength) {
            return Ok((m, true));
        }
        if wanted.len() == 1 {
            ln_c -= y[0];
            continue;
        }
        if let Some((pc, pr, py)) = &previous {
            let dr = ln_r - pr;
            if dr.abs() > 1e-12 {
                slopes = Some((0..2).map(|i| (y[i] - py[i] - (ln_c - pc)) / dr).collect());
            }
        }
        previous = Some((ln_c, ln_r, y.clone()));
        match &slopes {
            None => {
                // Probe the ratio, with the common scale's correction.
                ln_c -= 0.5 * (y[0] + y[1]);
                ln_r += 0.5f64.ln();
            }
            Some(g) => {
                let dg = g[0] - g[1];
                if dg.abs() < 0.05 {
                    return Err(CalibrationError::Config(format!(
                        "fit: the {} and the {} respond alike to eps_0/theta_0 (slopes {:.3} and {:.3}): two scales \
                         cannot meet both; give one of them",
                        wanted[0].0.name(),
                        wanted[1].0.name(),
                        g[0],
                        g[1]
                    )));
                }
                let dr = (-(y[0] - y[1]) / dg).clamp(-1.1, 1.1);
                ln_c += -y[0] - g[0] * dr;
                ln_r += dr;
            }
        }
    }
    Ok((m, false))
}
