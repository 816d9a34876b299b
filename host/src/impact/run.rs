//! The impact driver: places the specimen above the plate, steps the
//! kernel, keeps what the outputs need (break events, energy series,
//! contact times) and finds the fragments at the end.

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use shatter_kernel::math::Vec3;
use shatter_kernel::{BreakEvent, EnergyLedger, Executor, StepReport};

use super::checkpoint::Checkpoints;
use super::observe::{NoObserver, Observer};
pub use super::termination::StopReason;
use super::termination::{Outcome, Termination};
use super::{ImpactConfig, ImpactError, ImpactSpecimen, output, pictures};
use crate::analysis::{self, FragmentInput, Fragmentation};
use crate::simulation::Simulation;
use crate::timing::{self, PhaseTimer};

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

impl EnergySample {
    fn of(r: &StepReport, broken_beams: u64) -> Self {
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

/// What a run knows about its specimen besides the kernel state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpecimenInfo {
    /// Seed of the specimen's thresholds.
    pub seed: u64,
    /// Volume of its shape \[m^3\].
    pub volume_m3: f64,
    /// Total mass \[kg\].
    pub mass_kg: f64,
    /// Centre of mass in the initial (placed) configuration \[m\]; the
    /// vertical axis through it is the specimen's axis.
    pub centre_m: [f64; 3],
}

impl SpecimenInfo {
    /// Diameter of the sphere of the specimen's volume \[m\].
    pub fn diameter_m(&self) -> f64 {
        (6.0 * self.volume_m3 / std::f64::consts::PI).cbrt()
    }
}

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
    started: Instant,
}

/// A finished impact: the fragments and the summary.
pub struct ImpactOutcome {
    /// The summary (`summary.json`).
    pub summary: output::ImpactSummary,
    /// The fragments and each particle's fragment.
    pub fragmentation: Fragmentation,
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
        let model = specimen.impact_model(&config);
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
        Self {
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
        self.events.extend_from_slice(buf.as_slice());
        buf.clear();
        self.events_lost += r.events_lost as u64;
        self.termination.observe(r.time, r.plate_contacts, r.plate_force, r.broken);
        if self.termination.wants_outcome(r.time, self.dt_s(), &self.config.stop) {
            let outcome = self.outcome()?;
            self.termination.observe_outcome(r.time, outcome, &self.config.stop);
        }
        if r.step.is_multiple_of(self.config.energy_every) {
            self.energy_series.push(EnergySample::of(&r, self.termination.broken));
        }
        Ok(r)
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

    /// Steps until the run is over, writing a checkpoint every
    /// [`ImpactConfig::checkpoint_every`] steps and showing progress.
    pub fn run_to_end<E: Executor + Sync>(&mut self, exec: &E) -> Result<StopReason, ImpactError> {
        self.run_to_end_observed(exec, &mut NoObserver)
    }

    /// [`Self::run_to_end`], with `observer` called before the first step,
    /// after every step and at the end; the checkpoints ([`Checkpoints`])
    /// are the observer called after it.
    pub fn run_to_end_observed<E: Executor + Sync, O: Observer + Send + ?Sized>(
        &mut self,
        exec: &E,
        observer: &mut O,
    ) -> Result<StopReason, ImpactError> {
        let mut checkpoints = Checkpoints::of(&self.config);
        let mut observers = (observer, &mut checkpoints);
        // The whole loop inside the executor's scope (a pool thread): the
        // serial phases and the driver then run next to the parallel ones.
        exec.scope(|| {
            let mut progress = Progress::new(&self.config, self.dt_s());
            observers.frame(self);
            let reason = loop {
                if let Some(reason) = self.stop_reason() {
                    break reason;
                }
                self.step(exec)?;
                observers.frame(self);
                if let Some(e) = observers.take_failure() {
                    return Err(e);
                }
                progress.update(self);
            };
            progress.finish();
            observers.finish(self);
            Ok(reason)
        })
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

    /// Ends the run: a last energy row, the fragments and the summary.
    pub fn finish(&mut self, reason: Option<StopReason>) -> Result<ImpactOutcome, ImpactError> {
        if let Some(r) = self.sim.last_report().copied()
            && self.energy_series.last().is_none_or(|s| s.step != r.step)
        {
            self.energy_series.push(EnergySample::of(&r, self.termination.broken));
        }
        let fragmentation = self.fragmentation()?;
        let summary = output::ImpactSummary::of(self, &fragmentation, reason);
        Ok(ImpactOutcome { summary, fragmentation })
    }

    /// The finished run as the analysis takes it.
    pub fn realization(&self, outcome: &ImpactOutcome) -> analysis::Realization {
        analysis::Realization {
            velocity_m_s: self.config.velocity_m_s,
            seed: Some(self.specimen.seed),
            particles: self.sim.state.particles.len() as u64,
            total_mass_kg: self.specimen.mass_kg,
            specimen_diameter_m: self.specimen.diameter_m(),
            specimen_centre_m: self.specimen.centre_m,
            fragments: outcome.fragmentation.fragments.clone(),
            broken_beams: self.broken_beams(),
        }
    }
}

/// Runs `run` to its end and writes its outputs into its folder (or, when
/// the kernel refuses a step, what it recorded up to then and
/// `failure.json`, see [`output::write_failure`]).
pub fn finish<E: Executor + Sync>(run: &mut ImpactRun, exec: &E) -> Result<output::ImpactSummary, ImpactError> {
    finish_observed(run, exec, &mut NoObserver)
}

/// [`finish`], with `observer` following the run.
pub fn finish_observed<E: Executor + Sync, O: Observer + Send + ?Sized>(
    run: &mut ImpactRun,
    exec: &E,
    observer: &mut O,
) -> Result<output::ImpactSummary, ImpactError> {
    let dir = run.config.out_dir.clone();
    let reason = match run.run_to_end_observed(exec, observer) {
        Ok(reason) => reason,
        Err(e) => {
            // Keep what was recorded up to the failure for a look; the
            // error is what the caller reports.
            let _ = output::write_failure(run, &e, &dir);
            return Err(e);
        }
    };
    run.phases.driver_lap();
    let phases = run.phases.ordered();
    let wall: f64 = phases.iter().map(|(_, s)| s).sum();
    eprintln!("wall time of the steps by phase ({wall:.1} s in this process)\n{}", timing::table(&phases, wall));
    let outcome = run.finish(Some(reason))?;
    output::write_all(run, &outcome, &dir)?;
    if run.config.pictures {
        pictures::write_pictures(run, &outcome, &dir)?;
    }
    Ok(outcome.summary)
}

/// The progress bar: simulated time, broken beams and fragments, on a
/// terminal only.
struct Progress {
    bar: ProgressBar,
    last: Instant,
}

impl Progress {
    fn new(config: &ImpactConfig, dt_s: f64) -> Self {
        let show = crate::progress::visible(config.progress);
        let total = (config.stop.max_time_s / dt_s).ceil() as u64;
        let bar = if show { ProgressBar::new(total) } else { ProgressBar::hidden() };
        if let Ok(style) = ProgressStyle::with_template("{bar:30} {msg} [{elapsed_precise}]") {
            bar.set_style(style);
        }
        Self { bar, last: Instant::now() - Duration::from_secs(1) }
    }

    fn update(&mut self, run: &ImpactRun) {
        if self.bar.is_hidden() || self.last.elapsed() < Duration::from_millis(500) {
            return;
        }
        self.last = Instant::now();
        // The stop rule's last fragment check, not a fresh one: finding the
        // fragments is serial work that would idle the other cores.
        let largest = match run.termination.reference {
            Some(o) => format!(", largest fragment {:.1} %", 100.0 * o.largest_kg / run.specimen.mass_kg),
            None => String::new(),
        };
        self.bar.set_position(run.sim.state.clock.step);
        self.bar.set_message(format!(
            "t = {:.1} us, {} broken beams{largest}",
            run.sim.state.clock.time * 1e6,
            run.termination.broken,
        ));
    }

    fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
