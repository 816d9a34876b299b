//! The whole persistent state of a run: the sets, the clock and the energy
//! ledger. A checkpoint is exactly this.

use crate::energy::EnergyLedger;
use crate::sets::{BeamSet, ParticleSet};
use crate::storage::Storage;

/// Step counter and simulated time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    /// Steps taken.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
}

/// Particles, beams, clock and energy ledger.
pub struct State<S: Storage> {
    /// The particles.
    pub particles: ParticleSet<S>,
    /// The beams.
    pub beams: BeamSet<S>,
    /// Step counter and time.
    pub clock: Clock,
    /// Energy terms after the last step.
    pub energy: EnergyLedger,
}

impl<S: Storage> State<S> {
    /// A state at t = 0.
    pub fn new(particles: ParticleSet<S>, beams: BeamSet<S>) -> Self {
        Self { particles, beams, clock: Clock::default(), energy: EnergyLedger::default() }
    }
}
