//! Break events: every beam that breaks becomes one record in a bounded
//! buffer that the host drains between steps.

use crate::math::Vec3;
use crate::storage::{Allocate, Storage};

/// Which term of Eq. 5 broke a beam.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum BreakMode {
    /// The strain term alone reached the threshold.
    Stretch = 1,
    /// The bending term alone reached the threshold.
    Bend = 2,
    /// Neither alone, or both: the combination broke it.
    Both = 3,
}

impl BreakMode {
    /// The mode's name: `stretch`, `bend` or `both`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Stretch => "stretch",
            Self::Bend => "bend",
            Self::Both => "both",
        }
    }
}

/// One broken beam.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BreakEvent {
    /// Stable beam id.
    pub beam: u32,
    /// The step in which it broke (the step counter after the step).
    pub step: u64,
    /// Simulated time at the end of that step \[s\].
    pub time: f64,
    /// Midpoint of the beam's ends when it broke \[m\].
    pub midpoint: Vec3,
    /// What broke it.
    pub mode: BreakMode,
    /// Elastic energy the beam held when it broke \[J\].
    pub energy: f64,
}

impl BreakEvent {
    const EMPTY: Self =
        Self { beam: 0, step: 0, time: 0.0, midpoint: Vec3::new(0.0, 0.0, 0.0), mode: BreakMode::Both, energy: 0.0 };
}

/// A bounded buffer of break events. When it is full, further events of a
/// step are counted in [`crate::StepReport::events_lost`] (the beams still
/// break); size it to the beams' count to never lose one.
pub struct EventBuffer<S: Storage> {
    buf: S::Buf<BreakEvent>,
    len: usize,
}

impl<S: Allocate> EventBuffer<S> {
    /// A buffer for `capacity` events.
    pub fn allocate(capacity: usize) -> Self {
        Self::new(S::filled(capacity, BreakEvent::EMPTY))
    }
}

impl<S: Storage> EventBuffer<S> {
    /// A buffer over `buf`.
    pub fn new(buf: S::Buf<BreakEvent>) -> Self {
        Self { buf, len: 0 }
    }

    /// Events since the last [`Self::clear`], in the order the beams broke.
    pub fn as_slice(&self) -> &[BreakEvent] {
        &self.buf.as_ref()[..self.len]
    }

    /// Empties the buffer (after the host has read it).
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Most events the buffer holds.
    pub fn capacity(&self) -> usize {
        self.buf.as_ref().len()
    }

    /// Number of events held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether it holds no events.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Appends `e`; false if full.
    pub(crate) fn push(&mut self, e: BreakEvent) -> bool {
        let buf = self.buf.as_mut();
        if self.len < buf.len() {
            buf[self.len] = e;
            self.len += 1;
            true
        } else {
            false
        }
    }
}
