//! Watching a run as it goes: the driver calls an [`Observer`] after every
//! step (and once before the first), so that a live view or the
//! checkpoints ([`super::checkpoint::Checkpoints`]) can follow it without
//! the driver knowing about them. [`NoObserver`] does nothing and compiles
//! away; a pair of observers is one, called in order.

use super::ImpactError;
use super::record::ImpactRun;

/// Something that follows an impact run. Only a failure it hands over in
/// [`Self::take_failure`] stops the run; a live view keeps its failures
/// and reports them once the outputs are written.
pub trait Observer {
    /// Called once before the first step and after every step; the
    /// observer decides which calls it acts on.
    fn frame(&mut self, run: &ImpactRun);

    /// Called once when the run is over.
    fn finish(&mut self, run: &ImpactRun);

    /// Asked after every step: a failure that ends the run at once (the
    /// driver then writes what it recorded and `failure.json`). None by
    /// default.
    fn take_failure(&mut self) -> Option<ImpactError> {
        None
    }
}

/// The observer that does nothing.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoObserver;

impl Observer for NoObserver {
    #[inline(always)]
    fn frame(&mut self, _: &ImpactRun) {}

    #[inline(always)]
    fn finish(&mut self, _: &ImpactRun) {}
}

/// Two observers, `.0` called before `.1`.
impl<A: Observer + ?Sized, B: Observer + ?Sized> Observer for (&mut A, &mut B) {
    fn frame(&mut self, run: &ImpactRun) {
        self.0.frame(run);
        self.1.frame(run);
    }

    fn finish(&mut self, run: &ImpactRun) {
        self.0.finish(run);
        self.1.finish(run);
    }

    fn take_failure(&mut self) -> Option<ImpactError> {
        self.0.take_failure().or_else(|| self.1.take_failure())
    }
}

/// An observer that may be absent (an option of the command line that was
/// not given): `None` does nothing.
impl<A: Observer> Observer for Option<A> {
    fn frame(&mut self, run: &ImpactRun) {
        if let Some(a) = self {
            a.frame(run);
        }
    }

    fn finish(&mut self, run: &ImpactRun) {
        if let Some(a) = self {
            a.finish(run);
        }
    }

    fn take_failure(&mut self) -> Option<ImpactError> {
        self.as_mut().and_then(Observer::take_failure)
    }
}
