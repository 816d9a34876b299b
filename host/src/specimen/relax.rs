//! Stiffening (docs/model.md, "Specimen", step 4): the beams, created stress-free on the
//! compacted geometry, are ramped in from a small stiffness scale to 1 while
//! the central field is ramped out, with global damping; then the cluster
//! settles at full stiffness without field until it is at rest. Breaking is
//! off and the beams are unbreakable throughout.
//!
//! The ramp is geometric in the stiffness scale s (equal steps in ln s),
//! with the field at (1 - u) of its strength at ramp fraction u. The beam
//! network's frequencies scale with sqrt(s), so the time step follows
//! dt = min(dt_contact, dt_full/sqrt(s)) and the damping gamma_full sqrt(s)
//! (never below the compaction's): the same resolution and damping ratio
//! of the network's modes at every stage of the ramp.
//!
//! Defaults: 1,200 ramp steps from s = 1e-3; dt_full = 1e-8 s, the paper's
//! step (docs/model.md, "Time step"); gamma_full = 1e6 1/s, about 0.6 of critical damping
//! for the lowest (breathing) mode of the paper's cluster, omega ~ pi c_p/R
//! ~ 8e5 rad/s, and far below the stiffest modes (2e7 rad/s), whose
//! gamma dt = 0.01 the integrator takes easily; the settle runs until the
//! kinetic energy is 1e-6 of its peak during stiffening, at most 2,000
//! steps (960 at paper size).

use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Attraction, FieldParams};
use shatter_kernel::sets::{BeamInit, ParticleInit};
use shatter_kernel::{Capacity, Executor, KernelError};

use super::packing::particles_of;
use super::{Error, Phase, Progress, SpecimenParams, StepCost};
use crate::simulation::Simulation;

/// Steps between progress updates and convergence checks.
const REPORT_EVERY: u64 = 64;

/// The relaxed cluster.
#[derive(Clone, Debug, PartialEq)]
pub struct Relaxed {
    /// Particles after relaxation (with their small residual velocities).
    pub particles: Vec<ParticleInit>,
    /// Steps taken (ramp and settle).
    pub steps: u64,
    /// Simulated time \[s\].
    pub simulated_time: f64,
    /// Whether the settle reached its kinetic-energy target.
    pub converged: bool,
    /// Final kinetic energy over its peak during stiffening \[-\].
    pub ke_ratio: f64,
}

fn kernel(error: KernelError) -> Error {
    Error::Kernel { phase: Phase::Stiffen, error }
}

/// Ramps `beams` in on the compacted `particles` and lets the cluster
/// settle; see the module docs. The steps' phases and neighbour-list builds
/// are booked to `cost`.
pub fn stiffen<E: Executor>(
    params: &SpecimenParams,
    particles: Vec<ParticleInit>,
    beams: &[BeamInit],
    exec: &E,
    progress: &mut dyn Progress,
    cost: &mut StepCost,
) -> Result<Relaxed, Error> {
    let s = &params.stiffening;
    let c = &params.compaction;
    let dt_contact = params.contact_time_step();
    let mut model = crate::material::model(&params.material, crate::material::Purpose::Preparation, dt_contact);
    model.beam.material = s.beam();
    model.field = FieldParams { center: Vec3::zeros(), attraction: c.field.attraction(1.0), damping: c.damping };
    model.beam.stiffness_scale = s.initial_scale;
    let cap = Capacity::for_sets(particles.len(), beams.len());
    let mut sim = Simulation::with_capacity(model, &particles, beams, cap).map_err(kernel)?;
    drop(particles);
    progress.start(Phase::Stiffen, s.ramp_steps + s.max_settle_steps);

    let stage = |sim: &mut Simulation, scale: f64, field: f64| {
        let m = &mut sim.model;
        m.beam.stiffness_scale = scale;
        m.field.attraction = if field > 0.0 { c.field.attraction(field) } else { Attraction::None };
        m.field.damping = (s.damping * scale.sqrt()).max(c.damping);
        m.dt = dt_contact.min(s.dt / scale.sqrt());
    };
    let mut peak = sim.run(0, exec).map_err(kernel)?.energy.kinetic();
    let mut ke = peak;
    let ln_s0 = s.initial_scale.ln();
    for k in 0..s.ramp_steps {
        let u = (k + 1) as f64 / s.ramp_steps as f64;
        stage(&mut sim, (ln_s0 * (1.0 - u)).exp(), 1.0 - u);
        ke = cost.step(&mut sim, exec).map_err(kernel)?.energy.kinetic();
        peak = peak.max(ke);
        if (k + 1) % REPORT_EVERY == 0 {
            progress.advance(k + 1);
        }
    }
    stage(&mut sim, 1.0, 0.0);
    sim.model.field.damping = s.damping;
    let mut settled = 0;
    let mut converged = peak == 0.0 || ke <= s.kinetic_energy_ratio * peak;
    while !converged && settled < s.max_settle_steps {
        let n = REPORT_EVERY.min(s.max_settle_steps - settled);
        for _ in 0..n {
            ke = cost.step(&mut sim, exec).map_err(kernel)?.energy.kinetic();
            peak = peak.max(ke);
        }
        settled += n;
        progress.advance(s.ramp_steps + settled);
        converged = ke <= s.kinetic_energy_ratio * peak;
    }
    progress.advance(s.ramp_steps + s.max_settle_steps);
    cost.neighbour_builds = sim.stepper.neighbour_builds();
    Ok(Relaxed {
        particles: particles_of(&sim),
        steps: sim.state.clock.step,
        simulated_time: sim.state.clock.time,
        converged,
        ke_ratio: if peak > 0.0 { ke / peak } else { 0.0 },
    })
}
