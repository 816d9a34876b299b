//! The record of one impact: places the specimen above the plate, steps
//! the kernel one step at a time and keeps what the outputs need (break
//! events, energy series, contact times). The writers ([`super::output`],
//! [`super::pictures`], [`super::checkpoint`]) read this record; the loop
//! that runs it to its end and calls them is [`super::driver`].

use std::time::Instant;

use shatter_kernel::math::Vec3;
use shatter_kernel::{BreakEvent, EnergyLedger, Executor, StepReport};

pub use super::termination::StopReason;
use super::termination::{Outcome, Termination};
use super::{ImpactConfig, ImpactError, ImpactSpecimen, stability};
use crate::analysis::{self, FragmentInput, Fragmentation};
use crate::material::{self, Purpose};
use crate::simulation::Simulation;
use crate::timing::PhaseTimer;

/// One row of the energy time series.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnergySample {
    /// Step counter.
    pub step: u64,
    /// Simulated time \[s\].
    pub time_s: f64,
    /// The energy terms \[J\].
    pub energy: EnergyLedger,
    /// Beams broken so far.
    pub broken_beams: u64,
    /// Particles touching the plate.
    pub plate_contacts: u64,
    /// Normal force on the plate \[N\].
    pub plate_force_n: f64,
}

// The checkpoint's encodings of the records, from their field lists.
shatter_kernel::codec_struct!(EnergySample { step, time_s, energy, broken_beams, plate_contacts, plate_force_n });
shatter_kernel::codec_struct!(SpecimenInfo { seed, volume_m3, mass_kg, centre_m });

impl EnergySample {
    pub(crate) fn of(r: &StepReport, broken_beams: u64) -> Self {
        Self {
            step: r.step,
            time_s: r.time,
            energy: r.energy,
            broken_beams,
            plate_contacts: r.plate_contacts as u64,
            plate_force_n: r.plate_force,
        }
    }
}

pub use super::specimen_info::SpecimenInfo;

/// One impact in progress: the simulation and everything the driver has
/// recorded. Its persistent part is exactly what a checkpoint holds.
pub struct ImpactRun {
    /// The settings.
    pub config: ImpactConfig,
    /// Model, kernel state and stepper.
    pub sim: Simulation,
    /// Particle positions at the start \[m\].
    pub initial_positions: Vec<Vec3>,
    /// The specimen.
    pub specimen: SpecimenInfo,
    /// Every break event so far, in order.
    pub events: Vec<BreakEvent>,
    /// Break events the kernel's buffer could not hold (0 by construction).
    pub events_lost: u64,
    /// The energy series so far.
    pub energy_series: Vec<EnergySample>,
    /// Contact times and breaking history.
    pub termination: Termination,
    /// Wall time of earlier processes (before a resume) \[s\].
    pub wall_before_s: f64,
    /// Wall time of each phase of the kernel's steps and of the driver in
    /// this process (not checkpointed).
    pub phases: PhaseTimer,
    /// The stress field and break forensics of `--stress-at`
    /// ([`super::forensics`]; `None` unless [`ImpactConfig::stress_at_s`]
    /// names times). A resumed run has them from the restart on.
    pub instruments: Option<super::forensics::Instruments>,
    pub(crate) started: Instant,
}

fn arr(v: &Vec3) -> [f64; 3] {
    [v.x, v.y, v.z]
}

impl ImpactRun {
    /// Places `specimen` above the plate with the impact velocity and
    /// primes the kernel (the energy series starts at t = 0).
    pub fn new<E: Executor>(config: ImpactConfig, specimen: &ImpactSpecimen, exec: &E) -> Result<Self, ImpactError> {
        config.validate()?;
        if specimen.particles.is_empty() {
            return Err(ImpactError::Config("the specimen has no particles".into()));
        }
        if !(specimen.volume_m3.is_finite() && specimen.volume_m3 > 0.0) {
            return Err(ImpactError::Config(format!(
                "specimen volume must be positive, got {} m^3",
                specimen.volume_m3
            )));
        }
        let mass: f64 = specimen.mass_kg();
        let (particles, centre) = specimen.placed(config.gap_m, config.velocity_m_s);
        let initial_positions = particles.iter().map(|p| p.position).collect();
        let model = material::model(&specimen.material, Purpose::Impact { readings: config.readings }, config.dt_s);
        // The guard every run passes before its first step.
        stability::check_speed(specimen, config.velocity_m_s)?;
        stability::check_step(specimen, &model, config.velocity_m_s, exec)?;
        let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
        let primed = sim.run(0, exec)?;
        let info =
            SpecimenInfo { seed: specimen.seed, volume_m3: specimen.volume_m3, mass_kg: mass, centre_m: arr(&centre) };
        let mut run = Self::assemble(config, sim, initial_positions, info);
        run.energy_series.push(EnergySample::of(&primed, 0));
        Ok(run)
    }

    /// A run from its parts (a new one, or a restored checkpoint).
    pub(crate) fn assemble(
        config: ImpactConfig,
        sim: Simulation,
        initial_positions: Vec<Vec3>,
        specimen: SpecimenInfo,
    ) -> Self {
        let instruments = (!config.stress_at_s.is_empty()).then(|| {
            let mut ins = super::forensics::Instruments::new(&sim, &initial_positions, &specimen, &config.stress_at_s);
            ins.skip_until(sim.state.clock.time);
            ins
        });
        Self {
            instruments,
            config,
            sim,
            initial_positions,
            specimen,
            events: Vec::new(),
            events_lost: 0,
            energy_series: Vec::new(),
            termination: Termination::default(),
            wall_before_s: 0.0,
            phases: PhaseTimer::default(),
            started: Instant::now(),
        }
    }

    /// One step: the kernel's break events are drained into
    /// [`Self::events`], the contact history and energy series updated.
    pub fn step<E: Executor>(&mut self, exec: &E) -> Result<StepReport, ImpactError> {
        self.phases.driver_lap();
        let r = self.sim.step_timed(exec, &mut self.phases)?;
        let buf = self.sim.stepper.events_mut();
        let before = self.events.len();
        self.events.extend_from_slice(buf.as_slice());
        buf.clear();
        self.events_lost += r.events_lost as u64;
        self.termination.observe(r.time, r.plate_contacts, r.plate_force, r.broken);
        if let Some(ins) = &mut self.instruments {
            ins.after_step(&self.sim, &self.events[before..], self.termination.contact_start_s);
        }
        if self.termination.wants_outcome(r.time, self.dt_s(), &self.config.stop) {
            let outcome = self.outcome()?;
            self.termination.observe_outcome(r.time, outcome, &self.config.stop);
        }
        if r.step.is_multiple_of(self.config.energy_every) {
            self.energy_series.push(EnergySample::of(&r, self.termination.broken));
            self.check_energy(&r)?;
        }
        Ok(r)
    }

    /// The energy ledger's drift since the first sample, refused past
    /// [`stability::DRIFT_BOUND`] of the impact energy.
    fn check_energy(&self, r: &StepReport) -> Result<(), ImpactError> {
        let start = self.energy_series.first().map_or(r.energy.total(), |s| s.energy.total());
        let v = self.config.velocity_m_s;
        stability::check_drift(r.energy.total(), start, 0.5 * self.specimen.mass_kg * v * v, r.time)
    }

    /// Whether the run is over, and why.
    pub fn stop_reason(&self) -> Option<StopReason> {
        self.termination.stop(self.sim.state.clock.time, self.dt_s(), &self.config.stop)
    }

    /// What the settled rule compares, from the current fragments.
    fn outcome(&self) -> Result<Outcome, ImpactError> {
        let beams = &self.sim.state.beams;
        let intact = (0..beams.live()).filter(|&k| !beams.is_broken(k)).map(|k| beams.ends(k));
        let masses = self.sim.state.particles.masses();
        Ok(Outcome::of_beams(masses, intact, self.config.stop.resolution_particles)?)
    }

    /// The time step \[s\]: the model's, the one the kernel steps with.
    pub fn dt_s(&self) -> f64 {
        self.sim.model.dt
    }

    /// Wall time of the run so far, over all processes \[s\].
    pub fn wall_seconds(&self) -> f64 {
        self.wall_before_s + self.started.elapsed().as_secs_f64()
    }

    /// The fragments of the current state.
    pub fn fragmentation(&self) -> Result<Fragmentation, ImpactError> {
        let ps = &self.sim.state.particles;
        let positions: Vec<[f64; 3]> = ps.positions().iter().map(arr).collect();
        let velocities: Vec<[f64; 3]> = (0..ps.len()).map(|i| arr(&ps.velocity(i))).collect();
        let beams = &self.sim.state.beams;
        let intact: Vec<(u32, u32)> =
            (0..beams.len()).filter(|&k| !beams.is_broken(k)).map(|k| beams.ends(k)).collect();
        let input = FragmentInput {
            masses: ps.masses(),
            positions: &positions,
            velocities: &velocities,
            intact_beams: &intact,
            effective_density_kg_m3: self.specimen.mass_kg / self.specimen.volume_m3,
        };
        Ok(analysis::find_fragments(&input)?)
    }

    /// The particle pair of every beam, indexed by beam id.
    pub fn beam_ends_by_id(&self) -> Vec<(u32, u32)> {
        let beams = &self.sim.state.beams;
        let mut ends = vec![(0, 0); beams.len()];
        for k in 0..beams.len() {
            ends[beams.id(k) as usize] = beams.ends(k);
        }
        ends
    }

    /// Midpoint of beam `ends` in the initial configuration \[m\].
    pub fn initial_midpoint(&self, ends: (u32, u32)) -> [f64; 3] {
        let (a, b) = (self.initial_positions[ends.0 as usize], self.initial_positions[ends.1 as usize]);
        arr(&((a + b) * 0.5))
    }

    /// Where the damage is (see [`analysis::damage`]).
    pub fn damage_profile(&self) -> analysis::damage::DamageProfile {
        let ends = self.beam_ends_by_id();
        let mids: Vec<[f64; 3]> = ends.iter().map(|&e| self.initial_midpoint(e)).collect();
        let breaks: Vec<analysis::damage::Break> = self
            .events
            .iter()
            .map(|e| analysis::damage::Break {
                time_s: e.time,
                initial_midpoint_m: mids[e.beam as usize],
                by_bending: e.mode == shatter_kernel::BreakMode::Bend,
            })
            .collect();
        let radii = self.sim.state.particles.radii();
        let bottom = self.initial_positions.iter().zip(radii).map(|(p, r)| p.z - r).fold(f64::INFINITY, f64::min);
        let c = self.specimen.centre_m;
        analysis::damage::profile(&mids, &breaks, bottom, [c[0], c[1]], self.specimen.diameter_m())
    }

    /// The broken beams in the analysis' form, in order of breaking.
    pub fn broken_beams(&self) -> Vec<analysis::BrokenBeam> {
        let ends = self.beam_ends_by_id();
        self.events
            .iter()
            .map(|e| analysis::BrokenBeam {
                beam: e.beam,
                time_s: e.time,
                midpoint_m: arr(&e.midpoint),
                initial_midpoint_m: self.initial_midpoint(ends[e.beam as usize]),
            })
            .collect()
    }

    /// Closes the record: a last energy row for the last step, if the
    /// series does not end on it.
    pub fn close(&mut self) {
        if let Some(r) = self.sim.last_report().copied()
            && self.energy_series.last().is_none_or(|s| s.step != r.step)
        {
            self.energy_series.push(EnergySample::of(&r, self.termination.broken));
        }
    }
}
