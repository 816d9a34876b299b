//! The quasi-static uniaxial test of docs/model.md, "Calibration": the particles within one
//! D_max of each end face (along x) form two boundary layers whose
//! x-velocity is prescribed (ramped linearly from zero to +-v over
//! [`UniaxialConfig::ramp_time_s`]); the lateral faces are free, there is no
//! plate.
//!
//! * strain eps = Delta L/L0, L0 the distance between the layers' centroids
//!   (the layers move rigidly along x, so this is the deformed length);
//! * stress sigma = (F_1 - F_2)/(2 A): the mean of the x-forces the rest of
//!   the bar exerts on the two layers (the reactions), over the actual
//!   cross-section A (the particles' bounding box in y and z, radii
//!   included); positive in tension;
//! * E: least-squares slope of sigma against eps for 0 < |eps| <= 1e-3;
//! * nu: at every sample, an affine least-squares fit u = G X + b of the
//!   displacements of the interior particles (more than one D_max from
//!   every face) gives the axial strain G_xx and the lateral strain
//!   (G_yy + G_zz)/2; nu is minus the least-squares slope of the lateral
//!   against the axial strain over the samples with |eps| <= 1e-3;
//! * strength: the peak of |sigma| with breaking on, the strain there, and
//!   the curve's linearity before it: the secant modulus at the peak over
//!   the initial modulus (the slope for |eps| <= 1e-3 of the same curve);
//!   1 for a curve linear to an abrupt failure, as the tensile test of
//!   \[C08\] (docs/model.md, "Calibration").
//!
//! The test is dynamic (no artificial damping): the stress carries the
//! oscillations of the bar about its quasi-static response; loading over
//! many wave transits keeps them small and the fits average them out.

use nalgebra::{Matrix4, Vector4};
use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::GroupMotion;

use super::{
    CalibrationError, CalibrationReadings, Tick, bounding_box, largest_diameter, linear_fit, strain_controlled_steps,
};
use crate::simulation::Simulation;
use crate::specimen::ImpactSpecimen;

/// Tension or compression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Loading {
    /// The layers move apart.
    Tension,
    /// The layers move together.
    Compression,
}

/// Settings of one uniaxial test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UniaxialConfig {
    /// Tension or compression.
    pub loading: Loading,
    /// Nominal strain rate after the ramp \[1/s\]; each layer moves at
    /// rate L0/2.
    pub strain_rate: f64,
    /// Duration of the linear velocity ramp \[s\].
    pub ramp_time_s: f64,
    /// Stop at this strain magnitude \[-\].
    pub max_strain: f64,
    /// Beams break (strength) or not (elastic constants).
    pub breaking: bool,
    /// Time step \[s\].
    pub dt_s: f64,
    /// One curve point every this many steps.
    pub sample_every: u64,
    /// With breaking: stop once |sigma| has fallen below this fraction of
    /// its peak after the peak \[-\] (the bar has failed).
    pub stop_fraction: f64,
}

impl UniaxialConfig {
    /// The elastic test: breaking off, 10/s after a 20 µs ramp, up to
    /// eps = 1.2e-3 (about 140 µs at the default dt, > 15 wave transits
    /// of the 16 mm bar).
    pub fn elastic(loading: Loading) -> Self {
        Self {
            loading,
            strain_rate: 10.0,
            ramp_time_s: 20e-6,
            max_strain: 1.2e-3,
            breaking: false,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            sample_every: 20,
            stop_fraction: 0.0,
        }
    }

    /// The strength test: breaking on, 62.5/s (+-0.5 m/s on a 16 mm bar,
    /// docs/model.md, "Calibration") after a 20 µs ramp, up to eps = 4 % or failure.
    pub fn strength(loading: Loading) -> Self {
        Self {
            strain_rate: 62.5,
            max_strain: 0.04,
            breaking: true,
            sample_every: 50,
            stop_fraction: 0.3,
            ..Self::elastic(loading)
        }
    }

    fn validate(&self) -> Result<(), CalibrationError> {
        for (name, v) in [
            ("strain rate", self.strain_rate),
            ("ramp time", self.ramp_time_s),
            ("max strain", self.max_strain),
            ("time step", self.dt_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(CalibrationError::Config(format!("uniaxial test: {name} must be positive, got {v}")));
            }
        }
        if self.sample_every == 0 {
            return Err(CalibrationError::Config("uniaxial test: sample interval must be at least 1 step".into()));
        }
        Ok(())
    }
}

/// One point of a stress-strain curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CurvePoint {
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Gauge strain Delta L/L0 \[-\] (negative in compression).
    pub strain: f64,
    /// Stress \[Pa\] (negative in compression).
    pub stress_pa: f64,
    /// Axial strain of the interior's affine fit \[-\].
    pub interior_axial_strain: f64,
    /// Lateral strain of the interior's affine fit \[-\].
    pub interior_lateral_strain: f64,
    /// Beams broken so far.
    pub broken_beams: u64,
    /// Energy balance error so far: (kinetic + stored + dissipated +
    /// released - boundary work) minus its initial value \[J\].
    pub energy_error_j: f64,
    /// Work done by the boundary layers so far \[J\].
    pub boundary_work_j: f64,
}

/// The result of one uniaxial test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct UniaxialResult {
    /// Tension or compression.
    pub loading: Loading,
    /// Whether beams could break.
    pub breaking: bool,
    /// Distance between the layers' centroids at the start \[m\].
    pub gauge_length_m: f64,
    /// Cross-section \[m^2\].
    pub area_m2: f64,
    /// Particles in the two layers and in the fitted interior.
    pub layer_particles: [usize; 2],
    /// Interior particles of the affine fit.
    pub interior_particles: usize,
    /// Young's modulus from the slope for |eps| <= 1e-3 \[Pa\].
    pub youngs_modulus_pa: Option<f64>,
    /// Poisson's ratio \[-\].
    pub poisson_ratio: Option<f64>,
    /// Peak |stress| \[Pa\].
    pub peak_stress_pa: f64,
    /// |strain| at the peak \[-\].
    pub strain_at_peak: f64,
    /// Secant modulus at the peak, peak |stress| over |strain| there \[Pa\].
    pub secant_modulus_at_peak_pa: f64,
    /// Linearity of the curve before the peak: the secant modulus at the
    /// peak over the initial modulus ([`Self::youngs_modulus_pa`], the slope
    /// for |eps| <= 1e-3 of this curve) \[-\]; 1 for a curve linear to the
    /// peak.
    pub linearity: Option<f64>,
    /// Fraction of the bar's beams broken when the peak was reached \[-\].
    pub broken_fraction_at_peak: f64,
    /// |strain| where |stress| first fell below half the peak after it
    /// \[-\] (`None`: it never did before the test ended). Close to
    /// [`Self::strain_at_peak`] for an abrupt, brittle failure.
    pub strain_at_half_peak_after: Option<f64>,
    /// Beams of the bar.
    pub beams: usize,
    /// Beams broken at the end.
    pub broken_beams: u64,
    /// The curve.
    pub curve: Vec<CurvePoint>,
}

impl UniaxialResult {
    /// Largest |energy error| over the boundary work at the same time
    /// (points with boundary work above 1 % of its final value) \[-\].
    pub fn relative_energy_error(&self) -> Option<f64> {
        let w_end = self.curve.last()?.boundary_work_j.abs();
        self.curve
            .iter()
            .filter(|p| p.boundary_work_j.abs() > 0.01 * w_end && w_end > 0.0)
            .map(|p| (p.energy_error_j / p.boundary_work_j).abs())
            .reduce(f64::max)
    }
}

/// The strain limit of the elastic fits \[-\].
pub const ELASTIC_STRAIN: f64 = 1e-3;

/// Runs one uniaxial test of `specimen` (long axis x) under `readings`.
pub fn run<E: Executor>(
    specimen: &ImpactSpecimen,
    readings: &CalibrationReadings,
    cfg: &UniaxialConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<UniaxialResult, CalibrationError> {
    cfg.validate()?;
    let (lo, hi) = bounding_box(specimen);
    let d = largest_diameter(specimen);
    let mut particles = specimen.particles.clone();
    let mut layers = [Vec::new(), Vec::new()];
    let mut interior = Vec::new();
    for (i, p) in particles.iter_mut().enumerate() {
        let x = p.position;
        p.group = if x.x - lo.x < d {
            layers[0].push(i);
            1
        } else if hi.x - x.x < d {
            layers[1].push(i);
            2
        } else {
            let inside = (0..3).all(|k| x[k] - lo[k] > d && hi[k] - x[k] > d);
            if inside {
                interior.push(i);
            }
            0
        };
    }
    if layers.iter().any(|l| l.is_empty()) || interior.len() < 4 {
        return Err(CalibrationError::Config(format!(
            "uniaxial test: the specimen ({:.2} x {:.2} x {:.2} mm) is too small for two boundary layers of one D_max \
             and an interior ({} and {} layer particles, {} interior)",
            (hi.x - lo.x) * 1e3,
            (hi.y - lo.y) * 1e3,
            (hi.z - lo.z) * 1e3,
            layers[0].len(),
            layers[1].len(),
            interior.len()
        )));
    }
    let centroid_x = |xs: &[Vec3], l: &[usize]| l.iter().map(|&i| xs[i].x).sum::<f64>() / l.len() as f64;
    let x0: Vec<Vec3> = particles.iter().map(|p| p.position).collect();
    let gauge = centroid_x(&x0, &layers[1]) - centroid_x(&x0, &layers[0]);
    let area = (hi.y - lo.y) * (hi.z - lo.z);
    let sign = match cfg.loading {
        Loading::Tension => 1.0,
        Loading::Compression => -1.0,
    };
    let v_end = 0.5 * cfg.strain_rate * gauge * sign;

    let mut model = readings.model(specimen, cfg.dt_s, cfg.breaking);
    let layer_motion =
        |v: f64| GroupMotion { velocity: Vec3::new(v, 0.0, 0.0), axes: [true, false, false], ..GroupMotion::FREE };
    model.groups[1] = layer_motion(0.0);
    model.groups[2] = layer_motion(0.0);
    let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
    let primed = sim.run(0, exec)?;
    let e0 = primed.energy.total();

    // Steps to the strain limit: ramp (half the strain rate on average), then constant.
    let total = strain_controlled_steps(cfg.max_strain, cfg.strain_rate, cfg.ramp_time_s, cfg.dt_s);
    let fit = AffineFit::new(&x0, &interior);
    let mut curve = Vec::new();
    let mut broken = 0u64;
    let (mut peak, mut peak_strain, mut broken_at_peak) = (0.0f64, 0.0f64, 0u64);
    for step in 1..=total {
        let t = sim.state.clock.time + cfg.dt_s;
        let v = v_end * (t / cfg.ramp_time_s).min(1.0);
        sim.model.groups[1].velocity.x = -v;
        sim.model.groups[2].velocity.x = v;
        let r = sim.step(exec)?;
        broken += r.broken as u64;
        sim.stepper.events_mut().clear();
        if step % cfg.sample_every != 0 && step != total {
            continue;
        }
        let xs = sim.state.particles.positions();
        let strain = (centroid_x(xs, &layers[1]) - centroid_x(xs, &layers[0])) / gauge - 1.0;
        let f = sim.stepper.forces();
        let fx = |l: &[usize]| l.iter().map(|&i| f[i].x).sum::<f64>();
        let stress = 0.5 * (fx(&layers[0]) - fx(&layers[1])) / area;
        let (axial, lateral) = fit.strains(xs);
        curve.push(CurvePoint {
            time_s: r.time,
            strain,
            stress_pa: stress,
            interior_axial_strain: axial,
            interior_lateral_strain: lateral,
            broken_beams: broken,
            energy_error_j: r.energy.total() - e0,
            boundary_work_j: r.energy.boundary_work,
        });
        tick(step, total);
        if stress.abs() > peak {
            peak = stress.abs();
            peak_strain = strain.abs();
            broken_at_peak = broken;
        }
        if !stress.is_finite() {
            return Err(CalibrationError::Config("uniaxial test: the stress is not finite".into()));
        }
        if cfg.breaking && strain.abs() > peak_strain && stress.abs() < cfg.stop_fraction * peak {
            break;
        }
    }
    let elastic = || curve.iter().filter(|p| p.strain.abs() > 0.0 && p.strain.abs() <= ELASTIC_STRAIN);
    let youngs = linear_fit(elastic().map(|p| (p.strain, p.stress_pa))).map(|(s, _)| s);
    let poisson = linear_fit(elastic().map(|p| (p.interior_axial_strain, p.interior_lateral_strain))).map(|(s, _)| -s);
    let secant = if peak_strain > 0.0 { peak / peak_strain } else { 0.0 };
    let half_after = curve
        .iter()
        .skip_while(|p| p.stress_pa.abs() < peak)
        .find(|p| p.stress_pa.abs() < 0.5 * peak)
        .map(|p| p.strain.abs());
    Ok(UniaxialResult {
        loading: cfg.loading,
        breaking: cfg.breaking,
        gauge_length_m: gauge,
        area_m2: area,
        layer_particles: [layers[0].len(), layers[1].len()],
        interior_particles: interior.len(),
        youngs_modulus_pa: youngs,
        poisson_ratio: poisson,
        peak_stress_pa: peak,
        strain_at_peak: peak_strain,
        secant_modulus_at_peak_pa: secant,
        linearity: youngs.filter(|&e| e > 0.0 && peak_strain > 0.0).map(|e| secant / e),
        broken_fraction_at_peak: broken_at_peak as f64 / specimen.beams.len().max(1) as f64,
        strain_at_half_peak_after: half_after,
        beams: specimen.beams.len(),
        broken_beams: broken,
        curve,
    })
}

/// The least-squares affine map u = G X + b of a set of particles'
/// displacements from their reference positions X.
struct AffineFit {
    indices: Vec<usize>,
    reference: Vec<Vec3>,
    /// Inverse of the normal matrix sum (X, 1)(X, 1)^T.
    inverse: Matrix4<f64>,
}

impl AffineFit {
    fn new(x0: &[Vec3], indices: &[usize]) -> Self {
        let mut m = Matrix4::zeros();
        for &i in indices {
            let h = Vector4::new(x0[i].x, x0[i].y, x0[i].z, 1.0);
            m += h * h.transpose();
        }
        let inverse = m.try_inverse().unwrap_or_else(Matrix4::zeros);
        Self { indices: indices.to_vec(), reference: indices.iter().map(|&i| x0[i]).collect(), inverse }
    }

    /// (G_xx, (G_yy + G_zz)/2) at positions `xs` \[-\].
    fn strains(&self, xs: &[Vec3]) -> (f64, f64) {
        let mut rhs = [Vector4::zeros(); 3];
        for (&i, x0) in self.indices.iter().zip(&self.reference) {
            let h = Vector4::new(x0.x, x0.y, x0.z, 1.0);
            let u = xs[i] - x0;
            for k in 0..3 {
                rhs[k] += h * u[k];
            }
        }
        let g: [Vector4<f64>; 3] = rhs.map(|r| self.inverse * r);
        (g[0][0], 0.5 * (g[1][1] + g[2][2]))
    }
}
