//! When an impact is over: contact times with the plate and the stopping
//! rule "no beam broken for the quiet time after the specimen has left the
//! plate, or the maximum time".

use serde::{Deserialize, Serialize};

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// No beam broke for the quiet time after the specimen left the plate.
    Quiet,
    /// The maximum simulated time was reached first.
    MaxTime,
}

impl StopReason {
    /// `quiet` or `max_time`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Quiet => "quiet",
            Self::MaxTime => "max_time",
        }
    }
}

/// The contact and breaking history the stopping rule needs; part of a
/// checkpoint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Termination {
    /// End time of the first step with a plate contact \[s\].
    pub contact_start_s: Option<f64>,
    /// End time of the first step without plate contact after
    /// `contact_start_s` \[s\]: the specimen has left the plate.
    pub contact_end_s: Option<f64>,
    /// Time of the last beam break \[s\].
    pub last_break_s: Option<f64>,
    /// Beams broken so far.
    pub broken: u64,
}

impl Termination {
    /// Records a step that ended at `time` \[s\] with `plate_contacts`
    /// particles on the plate and `broken` new broken beams.
    pub fn observe(&mut self, time: f64, plate_contacts: usize, broken: usize) {
        if broken > 0 {
            self.last_break_s = Some(time);
            self.broken += broken as u64;
        }
        match (self.contact_start_s, self.contact_end_s) {
            (None, _) if plate_contacts > 0 => self.contact_start_s = Some(time),
            (Some(_), None) if plate_contacts == 0 => self.contact_end_s = Some(time),
            _ => {}
        }
    }

    /// Time from the first plate contact until the specimen left the plate
    /// \[s\], once it has.
    pub fn contact_time_s(&self) -> Option<f64> {
        Some(self.contact_end_s? - self.contact_start_s?)
    }

    /// Whether a run at `time` \[s\] with time step `dt` \[s\] is over.
    pub fn stop(&self, time: f64, dt: f64, quiet_time: f64, max_time: f64) -> Option<StopReason> {
        // Times are sums of steps: compare with a fraction of a step to spare.
        let eps = 1e-3 * dt;
        if let Some(left) = self.contact_end_s {
            let since = left.max(self.last_break_s.unwrap_or(left));
            if time - since >= quiet_time - eps {
                return Some(StopReason::Quiet);
            }
        }
        if time >= max_time - eps {
            return Some(StopReason::MaxTime);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn contact_time_runs_from_first_touch_to_first_release() {
        let mut t = Termination::default();
        t.observe(1.0, 0, 0);
        t.observe(2.0, 3, 0);
        t.observe(3.0, 5, 2);
        t.observe(4.0, 0, 0);
        t.observe(5.0, 2, 0);
        assert_eq!(t.contact_time_s(), Some(2.0));
        assert_eq!(t.broken, 2);
        assert_eq!(t.last_break_s, Some(3.0));
    }

    #[test]
    fn quiet_time_counts_from_the_later_of_release_and_last_break() {
        let mut t = Termination::default();
        assert_eq!(t.stop(10.0, 0.1, 1.0, 100.0), None);
        t.observe(1.0, 1, 0);
        t.observe(2.0, 0, 0);
        t.observe(2.5, 0, 1);
        assert_eq!(t.stop(3.0, 0.1, 1.0, 100.0), None);
        assert_eq!(t.stop(3.5, 0.1, 1.0, 100.0), Some(StopReason::Quiet));
        assert_eq!(t.stop(100.0, 0.1, 1000.0, 100.0), Some(StopReason::MaxTime));
    }
}
