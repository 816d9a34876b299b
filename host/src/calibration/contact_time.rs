//! The specimen dropped on the plate (docs/model.md, "Calibration"): its contact time beside
//! Hertz's quasi-static sphere-on-plate formula.
//!
//! The specimen is placed as in `shatter impact` (centre of mass on the
//! z axis, lowest point a small gap above the plate z = 0), every particle
//! moves at the impact speed along -z, and the kernel runs until the
//! specimen has left the plate. The contact time is measured exactly as the
//! impact driver measures it ([`Termination`]): from the end of the first
//! step with a plate contact to the end of the first step without one
//! after it. A second measure is recorded beside it, because with breaking
//! on fragments can stay on the plate for long after the specimen has
//! rebounded: the force duration, from the first contact to the first step
//! after the force peak at which the plate force is below 1 % of its peak.
//! A run stops when the specimen has left the plate, or when the force has
//! stayed below that level for [`QUIET_S`].

use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::params::PlateParams;

use super::{CalibrationError, CalibrationReadings, Tick};
use crate::impact::termination::Termination;
use crate::simulation::Simulation;
use crate::specimen::ImpactSpecimen;

/// How long the plate force must stay below 1 % of its peak before a drop
/// whose fragments still touch the plate stops \[s\].
pub const QUIET_S: f64 = 20e-6;

/// Settings of a drop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DropConfig {
    /// Impact speed \[m/s\].
    pub speed_m_s: f64,
    /// Gap between the plate and the lowest particle at the start \[m\].
    pub gap_m: f64,
    /// Whether beams break.
    pub breaking: bool,
    /// Time step \[s\].
    pub dt_s: f64,
    /// Stop at this simulated time at the latest \[s\].
    pub max_time_s: f64,
}

impl DropConfig {
    /// The paper's check: 115 m/s, 5 µm gap, dt = 1e-8 s, at most 150 µs.
    pub fn paper(breaking: bool) -> Self {
        Self {
            speed_m_s: 115.0,
            gap_m: crate::impact::DEFAULT_GAP_M,
            breaking,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            max_time_s: 150e-6,
        }
    }
}

/// The result of a drop.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct DropResult {
    /// Impact speed \[m/s\].
    pub speed_m_s: f64,
    /// Whether beams could break.
    pub breaking: bool,
    /// Contact time by the impact driver's rule \[s\] (`None`: still touching
    /// at the end).
    pub contact_time_s: Option<f64>,
    /// Force duration: first contact to the first fall of the plate force
    /// below 1 % of its peak after the peak \[s\].
    pub force_duration_s: Option<f64>,
    /// Peak plate force \[N\].
    pub peak_force_n: f64,
    /// Beams broken.
    pub broken_beams: u64,
    /// Plate force, one value per step \[N\] (for plots).
    pub force_n: Vec<f64>,
}

/// Drops `specimen` on the default plate under `readings`.
pub fn run<E: Executor>(
    specimen: &ImpactSpecimen,
    readings: &CalibrationReadings,
    cfg: &DropConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<DropResult, CalibrationError> {
    if !(cfg.speed_m_s.is_finite() && cfg.speed_m_s > 0.0 && cfg.dt_s > 0.0 && cfg.max_time_s > 0.0) {
        return Err(CalibrationError::Config("drop: speed, time step and max time must be positive".into()));
    }
    let (mut particles, _) = specimen.placed(cfg.gap_m, cfg.speed_m_s);
    for p in &mut particles {
        p.group = 0;
    }
    let mut model = readings.model(specimen, cfg.dt_s, cfg.breaking);
    model.plate = Some(PlateParams::default());
    let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
    sim.run(0, exec)?;
    let total = (cfg.max_time_s / cfg.dt_s).ceil() as u64;
    let mut term = Termination::default();
    let mut force = Vec::new();
    for step in 1..=total {
        let r = sim.step(exec)?;
        sim.stepper.events_mut().clear();
        term.observe(r.time, r.plate_contacts, r.plate_force, r.broken);
        if !r.plate_force.is_finite() {
            return Err(CalibrationError::Config("drop: the plate force is not finite".into()));
        }
        force.push(r.plate_force);
        if step % 100 == 0 {
            tick(step, total);
        }
        let quiet = force_end(&force).is_some_and(|e| (force.len() - e) as f64 * cfg.dt_s >= QUIET_S);
        if term.contact_end_s.is_some() || quiet {
            break;
        }
    }
    let peak = force.iter().cloned().fold(0.0, f64::max);
    let first = force.iter().position(|&f| f > 0.0);
    let force_duration_s = match (first, force_end(&force)) {
        (Some(a), Some(b)) => Some((b - a) as f64 * cfg.dt_s),
        _ => None,
    };
    Ok(DropResult {
        speed_m_s: cfg.speed_m_s,
        breaking: cfg.breaking,
        contact_time_s: term.contact_time_s(),
        force_duration_s,
        peak_force_n: peak,
        broken_beams: term.broken,
        force_n: force,
    })
}

/// The first index after the peak of `force` at which it is below 1 % of
/// the peak.
fn force_end(force: &[f64]) -> Option<usize> {
    let (k_peak, peak) = force.iter().enumerate().fold((0, 0.0), |m, (k, &f)| if f > m.1 { (k, f) } else { m });
    if peak <= 0.0 {
        return None;
    }
    force[k_peak..].iter().position(|&f| f < 0.01 * peak).map(|k| k + k_peak)
}

/// Hertz's duration of an elastic sphere-on-plate impact \[s\] (docs/model.md,
/// "Checks"): t_c = 2.9433 xi_max/v with xi_max = (15 m v^2/(16 E*
/// sqrt(R)))^(2/5), for mass `mass` \[kg\], radius `radius` \[m\], speed `speed`
/// \[m/s\] and effective modulus `e_star` \[Pa\].
pub fn hertz_contact_time(mass: f64, radius: f64, speed: f64, e_star: f64) -> f64 {
    let xi_max = (15.0 * mass * speed * speed / (16.0 * e_star * radius.sqrt())).powf(0.4);
    2.9433 * xi_max / speed
}

/// The effective modulus of a sphere of Young's modulus `e` \[Pa\] and
/// Poisson's ratio `nu` \[-\] against the default plate \[Pa\]:
/// 1/E* = (1 - nu^2)/E + (1 - nu_w^2)/E_w.
pub fn sphere_plate_modulus(e: f64, nu: f64) -> f64 {
    let w = PlateParams::default();
    1.0 / ((1.0 - nu * nu) / e + (1.0 - w.poisson_ratio * w.poisson_ratio) / w.youngs_modulus)
}
