//! Watching a run as it goes: the driver calls an [`Observer`] after every
//! step (and once before the first), so that a live view can follow it
//! without the driver knowing about it. [`NoObserver`] does nothing and
//! compiles away.

use super::run::ImpactRun;

/// Something that follows an impact run. It cannot stop the run: a failure
/// is kept by the observer and reported once the outputs are written.
pub trait Observer {
    /// Called once before the first step and after every step; the
    /// observer decides which calls it acts on.
    fn frame(&mut self, run: &ImpactRun);

    /// Called once when the run is over.
    fn finish(&mut self, run: &ImpactRun);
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
