//! Per-phase timing without a clock in the kernel: the stepper reports the
//! end of each phase to a [`PhaseClock`] that the host supplies (the bench
//! reads its wall clock there). [`NoClock`] compiles to nothing.

/// The phases of a step, in the order they run (see [`super`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Phase {
    /// Checks, and the beam tables when the beams changed.
    Prepare,
    /// Gear predictor and the predicted velocities and orientations.
    Predict,
    /// Neighbour list (when stale), contact filter and contact incidence.
    Detect,
    /// Beam forces and the breaking rule.
    Beams,
    /// Hertz contact forces.
    Contacts,
    /// Marking the beams that broke, and their events.
    Breaks,
    /// Per-particle gather of forces and the Gear corrector.
    Correct,
    /// Energy sums, the clock and compaction.
    Account,
}

impl Phase {
    /// Every phase, in order.
    pub const ALL: [Phase; 8] = [
        Phase::Prepare,
        Phase::Predict,
        Phase::Detect,
        Phase::Beams,
        Phase::Contacts,
        Phase::Breaks,
        Phase::Correct,
        Phase::Account,
    ];

    /// The phase's name in lower case (`predict`, `beams`, ...).
    pub fn name(self) -> &'static str {
        match self {
            Phase::Prepare => "prepare",
            Phase::Predict => "predict",
            Phase::Detect => "detect",
            Phase::Beams => "beams",
            Phase::Contacts => "contacts",
            Phase::Breaks => "breaks",
            Phase::Correct => "correct",
            Phase::Account => "account",
        }
    }
}

/// Told when each phase of a step ends. The time since the previous call
/// (or since the step began, for the first phase) belongs to `phase`.
pub trait PhaseClock {
    /// Called right after `phase` finished.
    fn lap(&mut self, phase: Phase);
}

/// The clock that measures nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoClock;

impl PhaseClock for NoClock {
    #[inline(always)]
    fn lap(&mut self, _phase: Phase) {}
}
