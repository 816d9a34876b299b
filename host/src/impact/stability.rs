//! The stability guard of every impact (docs/refusals.md, "Time step and
//! energy"): two checks that no caller can leave out, because
//! [`super::ImpactRun::new`] and [`super::ImpactRun::step`] make them.
//!
//! * **Before the first step** ([`check_step`]): the highest natural
//!   frequency of the specimen under the run's material, the beams' from
//!   the Lanczos search that `shatter calibrate` reports as omega_max dt
//!   ([`crate::eigen::highest_frequency`], reused, not copied)
//!   and the stiffest contact's from Hertz's law at the impact speed
//!   ([`contact_frequency`]). A time step with omega_max dt above
//!   [`OMEGA_DT_MAX`] is refused with the figure and the largest stable
//!   step ([`StepCheck::largest_stable_dt_s`]), which `--dt auto` takes.
//! * **At every energy sample** ([`check_drift`]): the energy ledger's
//!   total (kinetic + stored + dissipated + released - boundary work) must
//!   stay within [`DRIFT_BOUND`] of the impact's kinetic energy of its
//!   value at the start. Past it the integration has gone wrong (an
//!   unstable step grows the total by orders of magnitude; a normal run
//!   drifts by 1e-4 of the impact energy) and the run stops with an error:
//!   no fragment statistics are written from a state that is not the
//!   model's.
//!
//! Also here, because it is a bound of the same material: the impact speed
//! must stay below an upper estimate of the specimen's p-wave speed
//! ([`p_wave_bound_m_s`]).

use shatter_kernel::beam::BeamStiffness;
use shatter_kernel::sets::ParticleInit;
use shatter_kernel::{Executor, Model};

use super::{ImpactError, ImpactSpecimen};
use crate::eigen;

/// Largest omega_max dt a run may start with \[-\]: the level at which
/// `shatter calibrate` warns (docs/model.md, "Time step"), safely below
/// the Gear-6 corrector's stability limit (~0.31).
pub const OMEGA_DT_MAX: f64 = eigen::OMEGA_DT_LIMIT;

/// Largest drift of the energy ledger's total from its start, as a
/// fraction of the impact's kinetic energy 1/2 M v^2 \[-\] (committed runs:
/// at most 2.7e-4 at their end).
pub const DRIFT_BOUND: f64 = 0.01;

/// Most Lanczos steps of the beams' frequency search (as `shatter calibrate`;
/// it stops earlier once the value has settled).
pub const LANCZOS_STEPS: usize = 120;

/// What the check before the first step found.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepCheck {
    /// Highest beam frequency of the specimen \[rad/s\] (0 without beams).
    pub beam_rad_s: f64,
    /// Highest contact frequency at the impact speed \[rad/s\].
    pub contact_rad_s: f64,
    /// The time step checked \[s\].
    pub dt_s: f64,
}

impl StepCheck {
    /// omega_max \[rad/s\]: the larger of the beams' and the contacts'.
    pub fn omega_max_rad_s(&self) -> f64 {
        self.beam_rad_s.max(self.contact_rad_s)
    }

    /// omega_max dt \[-\].
    pub fn omega_dt(&self) -> f64 {
        self.omega_max_rad_s() * self.dt_s
    }

    /// The largest step with omega_max dt = [`OMEGA_DT_MAX`] \[s\].
    pub fn largest_stable_dt_s(&self) -> f64 {
        OMEGA_DT_MAX / self.omega_max_rad_s()
    }

    /// Whether the step is stable.
    pub fn is_stable(&self) -> bool {
        self.omega_dt() <= OMEGA_DT_MAX
    }

    /// The refusal, naming the figure, the stable step and the flag.
    pub fn refusal(&self) -> String {
        format!(
            "time step {:e} s is unstable for this specimen and material: omega_max dt = {:.3} (beams {:.3e} rad/s, \
             contacts {:.3e} rad/s) exceeds {OMEGA_DT_MAX} (docs/model.md, \"Time step\"); the largest stable step is \
             {:.3e} s: pass --dt {:.1e}s or --dt auto",
            self.dt_s,
            self.omega_dt(),
            self.beam_rad_s,
            self.contact_rad_s,
            self.largest_stable_dt_s(),
            round_down(self.largest_stable_dt_s()),
        )
    }
}

/// `x` \[s\] rounded down to two significant digits (a step to type).
pub fn round_down(x: f64) -> f64 {
    let scale = 10f64.powi(x.log10().floor() as i32 - 1);
    (x / scale).floor() * scale
}

/// The frequencies of `specimen` under `model` (its `dt` the step checked)
/// at impact speed `speed_m_s` \[m/s\]. The beams' search runs on the
/// specimen at rest, as calibrate's does, its products on `exec`.
pub fn frequencies<E: Executor>(
    specimen: &ImpactSpecimen,
    model: &Model,
    speed_m_s: f64,
    exec: &E,
) -> Result<StepCheck, ImpactError> {
    let beam_rad_s = if specimen.particles.len() >= 2 && !specimen.beams.is_empty() {
        let k = BeamStiffness::from_params(&model.beam);
        eigen::highest_frequency(&specimen.particles, &specimen.beams, k, model.dt, LANCZOS_STEPS, exec)
            .map_err(|e| ImpactError::Config(format!("stability check: {e}")))?
            .omega_max_rad_s
    } else {
        0.0
    };
    let contact_rad_s = contact_frequency(&specimen.particles, model, speed_m_s);
    Ok(StepCheck { beam_rad_s, contact_rad_s, dt_s: model.dt })
}

/// Refuses a step with omega_max dt above [`OMEGA_DT_MAX`]
/// ([`StepCheck::refusal`]); returns what it found otherwise.
pub fn check_step<E: Executor>(
    specimen: &ImpactSpecimen,
    model: &Model,
    speed_m_s: f64,
    exec: &E,
) -> Result<StepCheck, ImpactError> {
    let c = frequencies(specimen, model, speed_m_s, exec)?;
    if !c.omega_max_rad_s().is_finite() {
        return Err(ImpactError::Config(format!(
            "stability check: the highest frequency is {} rad/s (a material modulus or a particle mass out of range)",
            c.omega_max_rad_s()
        )));
    }
    if c.is_stable() { Ok(c) } else { Err(ImpactError::Config(c.refusal())) }
}

/// The highest Hertz frequency sqrt(k_n/m_eff) \[rad/s\] of a particle
/// hitting the plate, or another particle, at `speed_m_s`: undamped, the
/// largest overlap xi_m solves (2/5) k_H xi_m^(5/2) = 1/2 m_eff v^2 with
/// k_H = (4/3) E* sqrt(R_eff), and there the stiffness is
/// k_n = (3/2) k_H sqrt(xi_m) (docs/model.md, "Contacts"). Pairs are
/// taken as two equal particles closing at `speed_m_s`.
pub fn contact_frequency(particles: &[ParticleInit], model: &Model, speed_m_s: f64) -> f64 {
    let v2 = speed_m_s * speed_m_s;
    let omega = |e_star: f64, r_eff: f64, m_eff: f64| {
        let k_h = 4.0 / 3.0 * e_star * r_eff.sqrt();
        let xi = (1.25 * m_eff * v2 / k_h).powf(0.4);
        (1.5 * k_h * xi.sqrt() / m_eff).sqrt()
    };
    let plate = model.plate.map(|p| model.plate_modulus(&p));
    let pair = model.contact.pair_modulus();
    particles
        .iter()
        .filter(|p| p.mass > 0.0 && p.radius > 0.0)
        .map(|p| {
            let w = omega(pair, 0.5 * p.radius, 0.5 * p.mass);
            plate.map_or(w, |e| w.max(omega(e, p.radius, p.mass)))
        })
        .fold(0.0, f64::max)
}

/// The drift of the ledger's `total` \[J\] from its value `start` \[J\] at
/// the first sample, as a fraction of the impact energy `impact_j` \[J\],
/// refused past [`DRIFT_BOUND`] (`at_s`: the time of the sample \[s\]).
pub fn check_drift(total: f64, start: f64, impact_j: f64, at_s: f64) -> Result<(), ImpactError> {
    let drift = (total - start).abs() / impact_j;
    if drift <= DRIFT_BOUND {
        return Ok(());
    }
    Err(ImpactError::Unstable(format!(
        "energy drift: at t = {:.2} us the energy total is {total:.4e} J against {start:.4e} J at the start, {:.3} % of \
         the impact energy {impact_j:.4e} J (bound {} %): the integration is unstable, no result was written; use a \
         smaller --dt (docs/refusals.md)",
        at_s * 1e6,
        100.0 * drift,
        100.0 * DRIFT_BOUND
    )))
}

/// An upper estimate of the p-wave speed of `specimen` \[m/s\]:
/// sqrt((M_b + M_p)/rho_eff), the p-wave moduli M = E (1 - nu)/((1 + nu)
/// (1 - 2 nu)) of the beam and the particle materials added (the beams
/// and the contacts carry the load side by side) over the specimen's
/// density rho_eff = M/V. 2282 m/s for the default material, against the
/// 2210 m/s that \[W08\] measures.
pub fn p_wave_bound_m_s(specimen: &ImpactSpecimen) -> f64 {
    let m = &specimen.material;
    let p_modulus = |e: f64, nu: f64| e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu));
    let rho = specimen.mass_kg() / specimen.volume_m3;
    ((p_modulus(m.beam.youngs_modulus, m.beam.poisson_ratio) + p_modulus(m.particle_modulus, m.particle_poisson)) / rho)
        .sqrt()
}

/// Refuses an impact speed at or above [`p_wave_bound_m_s`].
pub fn check_speed(specimen: &ImpactSpecimen, speed_m_s: f64) -> Result<(), ImpactError> {
    let bound = p_wave_bound_m_s(specimen);
    if speed_m_s < bound || !bound.is_finite() {
        return Ok(());
    }
    Err(ImpactError::Config(format!(
        "--velocity {speed_m_s} m/s is not below the specimen's p-wave speed (at most {bound:.0} m/s for this \
         material): the model has no shock physics (docs/refusals.md)"
    )))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drift_bound_is_a_fraction_of_the_impact_energy() {
        assert!(check_drift(1.0 + 0.009, 1.0, 1.0, 0.0).is_ok());
        assert!(check_drift(1.0 - 0.009, 1.0, 1.0, 0.0).is_ok());
        let e = check_drift(10.4, 0.53, 0.53, 2e-5).unwrap_err().to_string();
        assert!(e.contains("energy drift") && e.contains("--dt"), "{e}");
        assert!(check_drift(0.53 * 1.011, 0.53, 0.53, 0.0).is_err());
    }

    #[test]
    fn a_stable_step_is_rounded_down_to_two_digits() {
        assert!((round_down(3.456e-9) / 3.4e-9 - 1.0).abs() < 1e-12);
        assert!(round_down(9.99e-10) <= 9.99e-10 && round_down(9.99e-10) >= 9.8e-10);
    }

    /// The contact frequency grows with the impact speed as v^(1/5) and
    /// with the modulus as E^(2/5) (Hertz).
    #[test]
    fn the_contact_frequency_follows_hertz() {
        let p = ParticleInit::sphere(shatter_kernel::math::Vec3::zeros(), 2.5e-4, 3000.0);
        let model = Model { plate: Some(Default::default()), ..Model::default() };
        let w1 = contact_frequency(&[p], &model, 100.0);
        let w2 = contact_frequency(&[p], &model, 3200.0);
        assert!((w2 / w1 - 32f64.powf(0.2)).abs() < 1e-9, "{w1} {w2}");
    }
}
