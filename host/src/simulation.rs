//! A kernel state with its stepper and model, owned by the host: the unit
//! that impacts, calibration and benchmarks drive.

use shatter_kernel::sets::{BeamArena, BeamInit, ContactHistory, ParticleArena, ParticleInit};
use shatter_kernel::{
    BeamSet, Capacity, Executor, KernelError, Model, ParticleSet, PhaseClock, State, StepReport, Stepper,
};

use crate::storage::VecStorage;

/// Model, state and stepper of one run.
pub struct Simulation {
    /// The parameters.
    pub model: Model,
    /// Particles, beams, clock and energy ledger.
    pub state: State<VecStorage>,
    /// Phase order and scratch.
    pub stepper: Stepper<VecStorage>,
    last: Option<StepReport>,
}

impl Simulation {
    /// A simulation of `particles` joined by `beams`, with default
    /// capacities ([`Capacity::for_sets`]).
    pub fn new(model: Model, particles: &[ParticleInit], beams: &[BeamInit]) -> Result<Self, KernelError> {
        Self::with_capacity(model, particles, beams, Capacity::for_sets(particles.len(), beams.len()))
    }

    /// A simulation with explicit capacities.
    pub fn with_capacity(
        model: Model,
        particles: &[ParticleInit],
        beams: &[BeamInit],
        cap: Capacity,
    ) -> Result<Self, KernelError> {
        model.validate()?;
        let mut ps = ParticleSet::new(ParticleArena::<VecStorage>::allocate(particles.len()), model.dt)?;
        for p in particles {
            ps.push(*p)?;
        }
        let mut bs = BeamSet::new(BeamArena::<VecStorage>::allocate(beams.len()))?;
        for b in beams {
            bs.push(*b)?;
        }
        // Room for a spring per contact, whichever tangential law the model
        // has now or is given later.
        let state = State::with_history(ps, bs, ContactHistory::allocate(cap.contacts));
        Ok(Self { model, state, stepper: Stepper::allocate(cap), last: None })
    }

    /// One step.
    pub fn step<E: Executor>(&mut self, exec: &E) -> Result<StepReport, KernelError> {
        let r = self.stepper.step(&self.model, &mut self.state, exec)?;
        self.last = Some(r);
        Ok(r)
    }

    /// One step, telling `clock` when each phase of the kernel's step ends.
    pub fn step_timed<E: Executor, C: PhaseClock>(
        &mut self,
        exec: &E,
        clock: &mut C,
    ) -> Result<StepReport, KernelError> {
        let r = self.stepper.step_timed(&self.model, &mut self.state, exec, clock)?;
        self.last = Some(r);
        Ok(r)
    }

    /// The report of the last step or priming, if any.
    pub fn last_report(&self) -> Option<&StepReport> {
        self.last.as_ref()
    }

    /// `n` more steps (priming first if the state needs it), discarding
    /// break events; the last report (the priming report if `n` = 0 and the
    /// state needed priming, else that of the last step taken).
    pub fn run<E: Executor>(&mut self, n: u64, exec: &E) -> Result<StepReport, KernelError> {
        if !self.state.particles.is_primed() || self.last.is_none() {
            self.last = Some(self.stepper.prime(&self.model, &mut self.state, exec)?);
        }
        for _ in 0..n {
            self.step(exec)?;
            self.stepper.events_mut().clear();
        }
        Ok(self.last.expect("primed above"))
    }

    /// A 64-bit FNV-1a hash of the complete dynamic state (all Nordsieck
    /// vectors, beam order and broken flags, clock): equal hashes mean
    /// bit-identical runs.
    pub fn state_hash(&self) -> u64 {
        state_hash(&self.state)
    }
}

/// See [`Simulation::state_hash`]: the kernel's [`State::hash`].
pub fn state_hash(state: &State<VecStorage>) -> u64 {
    state.hash()
}
