//! The time step. [`Stepper::step`] runs these phases, in this order, over
//! the [`State`]:
//!
//! 1. **predict** (per particle): Gear predictor for positions and
//!    quaternions; normalised orientations, velocities and angular velocities
//!    of the predicted state go to scratch.
//! 2. **detect** (O(N)): spatial-hash grid and the contact list.
//! 3. **beams** (per beam): the beam force law of [`crate::beam`] and the
//!    breaking rule of [`crate::breaking`] on the predicted state; a beam
//!    that breaks contributes nothing from this step on. Beside the beams'
//!    tasks, one serial job builds the contacts' incidence (each particle's
//!    contacts in contact order, a counting sort), which only phase 6 reads.
//! 4. **contacts** (per contact): Hertz forces of [`crate::contacts`]; under
//!    the Cundall-Strack law the new tangential springs then replace the
//!    state's contact history (serial, contact order). Where the contacts
//!    are the larger of the two force phases (a compaction has no beams),
//!    the contacts' incidence is built beside their tasks instead.
//! 5. **break** (serial, beam order): broken beams are marked, their energy
//!    booked as released and one [`BreakEvent`](crate::BreakEvent) each is
//!    reported.
//! 6. **gather and correct** (per particle): each particle sums its beam and
//!    contact forces in a fixed order, adds the plate and the field, and the
//!    Gear corrector advances it. Beside the particles' tasks, one serial job
//!    sums the beams' and contacts' energies and powers in index order for
//!    phase 7.
//! 7. **account** (serial): the particles' energy sums in index order, the
//!    clock, and the compaction of broken beams out of the force loop.
//!
//! The two serial jobs run in the parallel region of their phase
//! (`tasks::run_beside`) instead of alone with the other threads idle: on
//! the 8 mm sphere at 200 m/s they were about a tenth of a two-thread
//! step's instructions on its critical path (BENCHMARKS.md).
//!
//! The per-particle and per-item phases are split into tasks over disjoint
//! index ranges and run through the caller's [`Executor`]; since each task
//! writes only its own range and every sum is formed afterwards in index
//! order, the result does not depend on the executor or the number of
//! threads. [`Stepper::step_timed`] reports the end of each phase to a
//! [`PhaseClock`].

mod account;
mod clock;
mod detect;
mod forces;
mod gather;
mod integrate;
mod scratch;
mod tasks;

pub use clock::{NoClock, Phase, PhaseClock};
pub use scratch::{EndLoads, ParticleTerms, Saved, Scratch};

use crate::energy::EnergyLedger;
use crate::error::KernelError;
use crate::events::EventBuffer;
use crate::exec::Executor;
use crate::params::Model;
use crate::state::State;
use crate::storage::{Allocate, Storage};

/// Sizes of the stepper's scratch arenas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Most particles.
    pub particles: usize,
    /// Most beams.
    pub beams: usize,
    /// Most particle-particle contacts in one step.
    pub contacts: usize,
    /// Most pairs in the contact neighbour list.
    pub neighbours: usize,
    /// Most break events held between drains.
    pub events: usize,
    /// Buckets of the contact grid's hash table (rounded up to a power of
    /// two).
    pub grid_buckets: usize,
}

impl Capacity {
    /// Capacities for `particles` particles and `beams` beams: 8 contacts
    /// and 16 listed neighbours per particle, an event slot per beam, 2 grid
    /// buckets per particle.
    pub fn for_sets(particles: usize, beams: usize) -> Self {
        Self {
            particles,
            beams,
            contacts: 8 * particles + 64,
            neighbours: 16 * particles + 64,
            events: beams,
            grid_buckets: (2 * particles).max(64).next_power_of_two(),
        }
    }
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step counter after the step.
    pub step: u64,
    /// Simulated time after the step \[s\].
    pub time: f64,
    /// Beams broken in this step.
    pub broken: usize,
    /// Particle-particle contacts with a force.
    pub contacts: usize,
    /// Particles touching the plate.
    pub plate_contacts: usize,
    /// Total normal force on the plate \[N\].
    pub plate_force: f64,
    /// Break events that did not fit the event buffer (the beams broke all
    /// the same); always 0 when the buffer holds one slot per beam.
    pub events_lost: usize,
    /// The energy terms after the step.
    pub energy: EnergyLedger,
}

/// The stepper: phase order and scratch, no persistent state.
pub struct Stepper<S: Storage> {
    cap: Capacity,
    s: Scratch<S>,
    events: EventBuffer<S>,
    contacts: usize,
    beams_seen: Option<u64>,
    /// Entries of the neighbour list, and the skin it was built with \[m\]
    /// (`None`: to be rebuilt).
    neighbours: usize,
    skin: Option<f64>,
    /// The step counter when the list was built, and the skin it was built
    /// with, kept across forced rebuilds \[m\] (the adaptation of
    /// `detect::adapted_skin`; results do not depend on either).
    built_step: u64,
    skin_carry: f64,
    /// Neighbour lists built so far (a diagnostic).
    neighbour_builds: u64,
    /// The beam parameters `Scratch::beam_blocks` were formed with
    /// (`None`: to be rebuilt).
    constants_for: Option<crate::params::BeamParams>,
    /// The account's sums over beams and contacts, formed in the corrector's
    /// phase of the same step.
    force_sums: account::ForceSums,
}

impl<S: Allocate> Stepper<S> {
    /// A stepper with freshly allocated scratch for `cap`.
    pub fn allocate(mut cap: Capacity) -> Self {
        // Consistent by construction: no validation, so no failure path.
        cap.grid_buckets = cap.grid_buckets.max(1).next_power_of_two();
        Self::from_parts(cap, Scratch::allocate(&cap), EventBuffer::allocate(cap.events))
    }
}

/// What an evaluation of the forces is for.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Evaluate at the current state and derive the higher derivatives.
    Prime,
    /// Evaluate one predicted step ahead without changing the state.
    Probe,
    /// A full predictor-corrector step.
    Step,
}

impl<S: Storage> Stepper<S> {
    /// A stepper over caller-provided scratch and event buffer.
    pub fn new(scratch: Scratch<S>, events: EventBuffer<S>) -> Result<Self, KernelError> {
        let cap = scratch.capacity(events.capacity())?;
        Ok(Self::from_parts(cap, scratch, events))
    }

    fn from_parts(cap: Capacity, s: Scratch<S>, events: EventBuffer<S>) -> Self {
        Self {
            cap,
            s,
            events,
            contacts: 0,
            beams_seen: None,
            neighbours: 0,
            skin: None,
            built_step: 0,
            skin_carry: 0.0,
            neighbour_builds: 0,
            constants_for: None,
            force_sums: account::ForceSums::default(),
        }
    }

    /// The capacities this stepper serves.
    pub fn capacity(&self) -> Capacity {
        self.cap
    }

    /// Break events since the host last cleared them.
    pub fn events(&self) -> &EventBuffer<S> {
        &self.events
    }

    /// The event buffer, for the host to drain.
    pub fn events_mut(&mut self) -> &mut EventBuffer<S> {
        &mut self.events
    }

    /// Total force on each particle at the last force evaluation \[N\].
    pub fn forces(&self) -> &[crate::math::Vec3] {
        self.s.force.as_ref()
    }

    /// Total torque on each particle at the last force evaluation \[N m\].
    pub fn torques(&self) -> &[crate::math::Vec3] {
        self.s.torque.as_ref()
    }

    /// Neighbour lists this stepper has built (each rebuild of the Verlet
    /// list, priming included): how often detection paid for the grid.
    pub fn neighbour_builds(&self) -> u64 {
        self.neighbour_builds
    }

    /// Entries of the current neighbour list (candidate pairs filtered each
    /// step).
    pub fn neighbour_entries(&self) -> usize {
        self.neighbours
    }

    /// The skin the current neighbour list was built with \[m\] (`None`:
    /// it is rebuilt at the next step).
    pub fn neighbour_skin(&self) -> Option<f64> {
        self.skin
    }

    /// Contacts with a force at the last evaluation.
    pub fn contact_count(&self) -> usize {
        self.contacts
    }

    /// Derives the Gear derivatives from the current forces (done
    /// automatically by the first step after any outside change of the
    /// state) and fills the energy ledger.
    ///
    /// The textbook start (docs/model.md, "Integrator") takes r_2 from the forces and r_3..r_5 = 0; that
    /// start leaves an energy error of about (w dt)^2/6 in every mode that
    /// is loaded at the start (4e-4 for the axial beam mode at dt = 1e-8 s).
    /// Priming therefore also probes one step ahead and sets r_3 from the
    /// change of the force (r_3 += delta/3, delta the corrector difference
    /// of the probe step), which removes that error; the state itself is
    /// restored bit for bit.
    pub fn prime<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        self.prepare(model, state, exec)?;
        self.prime_prepared(model, state, exec)
    }

    /// Advances the state by one time step `model.dt`.
    pub fn step<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        self.step_timed(model, state, exec, &mut NoClock)
    }

    /// [`Self::step`], telling `clock` when each [`Phase`] ends (priming, when
    /// the step needs it, is booked to [`Phase::Prepare`]).
    pub fn step_timed<E: Executor, C: PhaseClock>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        clock: &mut C,
    ) -> Result<StepReport, KernelError> {
        self.prepare(model, state, exec)?;
        if !state.particles.primed {
            self.prime_prepared(model, state, exec)?;
        }
        clock.lap(Phase::Prepare);
        self.run(model, state, exec, Mode::Step, clock)
    }

    /// Checks capacities and parameters, adopts the model's dt, and rebuilds
    /// the beam tables when the beams changed.
    fn prepare<E: Executor>(&mut self, model: &Model, state: &mut State<S>, exec: &E) -> Result<(), KernelError> {
        model.validate()?;
        let n = state.particles.len();
        if n > self.cap.particles {
            return Err(KernelError::CapacityExceeded { what: "stepper particles", capacity: self.cap.particles });
        }
        if state.beams.len() > self.cap.beams {
            return Err(KernelError::CapacityExceeded { what: "stepper beams", capacity: self.cap.beams });
        }
        if state.particles.dt() != model.dt {
            state.particles.set_dt(model.dt)?;
        }
        if self.beams_seen != Some(state.beams.generation()) {
            self.rebuild_beam_tables(state)?;
            self.beams_seen = Some(state.beams.generation());
            self.skin = None;
        }
        // The stiffness scale ramps while a specimen is stiffened.
        if self.constants_for != Some(model.beam) {
            self.rebuild_beam_constants(model, state, exec);
        }
        Ok(())
    }

    fn run<E: Executor, C: PhaseClock>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
        clock: &mut C,
    ) -> Result<StepReport, KernelError> {
        if mode == Mode::Prime {
            self.skin = None;
        }
        let moved = self.predict(model, state, exec, mode);
        clock.lap(Phase::Predict);
        self.detect(model, state, exec, moved)?;
        clock.lap(Phase::Detect);
        let breaks = self.beam_forces(model, state, exec, mode);
        clock.lap(Phase::Beams);
        self.contact_forces(model, state, exec, mode)?;
        let springs_ended = if mode == Mode::Step { self.commit_springs(model, state)? } else { 0.0 };
        clock.lap(Phase::Contacts);
        let (broken, released, lost) = if breaks > 0 { self.apply_breaks(state) } else { (0, 0.0, 0) };
        clock.lap(Phase::Breaks);
        let bad = self.gather_correct(model, state, exec, mode);
        clock.lap(Phase::Correct);
        let mut report = self.account(model, state, mode, released, springs_ended);
        clock.lap(Phase::Account);
        report.broken = broken;
        report.events_lost = lost;
        if let Some(p) = bad {
            return Err(KernelError::NonFinite { particle: p, step: state.clock.step });
        }
        if mode == Mode::Prime {
            state.particles.primed = true;
        }
        Ok(report)
    }
}
