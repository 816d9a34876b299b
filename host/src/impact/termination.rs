//! When an impact is over (docs/model.md, "Run length").
//!
//! The contact: it starts with the first step that has a particle on the
//! plate; the specimen has *left* the plate (been released) at the first
//! step after the peak of the plate force at which either no particle
//! touches the plate or the force has fallen below [`RELEASE_FRACTION`] of
//! its peak. The second condition matters: debris of a few particles often
//! stays on the plate for the whole run, pressing on it with almost nothing.
//!
//! The rules, from the release on:
//! - **settled** (default): the two largest fragment masses have each
//!   changed by less than a relative tolerance, and no fragment of at least
//!   a resolution size (in particles) has appeared, for the quiet time. The
//!   fragments are found every [`ImpactStop::check_every_s`]. Undamped
//!   ringing inside the rebounding fragments keeps breaking a beam now and
//!   then, chipping off a particle or two; this rule ignores what does not
//!   change the outcome, and the summary counts those late breaks.
//! - **quiet**: no beam broke for the quiet time (strict; often never
//!   fires for that reason).
//! - **max time**: only the maximum time; it is the fallback of the others.

use serde::{Deserialize, Serialize};

use crate::analysis::AnalysisError;

/// The plate force below which, after its peak, the specimen counts as
/// released, as a fraction of the peak \[-\].
pub const RELEASE_FRACTION: f64 = 0.01;

/// Which rule ends a run (before the maximum time).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum StopRule {
    /// The fragment outcome settled for the quiet time (default).
    #[default]
    Settled,
    /// No beam broke for the quiet time.
    Quiet,
    /// Run to the maximum time.
    MaxTime,
}

/// How long the outcome must stay settled when no quiet time is given \[s\].
pub const DEFAULT_QUIET_TIME_S: f64 = 50e-6;

/// The stopping settings of an impact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ImpactStop {
    /// The rule.
    pub rule: StopRule,
    /// How long the outcome must stay settled (or no beam break) \[s\].
    pub quiet_time_s: f64,
    /// Stop at this simulated time at the latest \[s\].
    pub max_time_s: f64,
    /// Largest relative change of each of the two largest fragment masses
    /// that still counts as settled \[-\].
    pub mass_tolerance: f64,
    /// Smallest fragment, in particles, whose appearance unsettles the
    /// outcome.
    pub resolution_particles: u64,
    /// Simulated time between two fragment checks \[s\].
    pub check_every_s: f64,
}

impl Default for ImpactStop {
    fn default() -> Self {
        Self {
            rule: StopRule::Settled,
            quiet_time_s: DEFAULT_QUIET_TIME_S,
            max_time_s: 400e-6,
            mass_tolerance: 0.005,
            resolution_particles: 10,
            check_every_s: 1e-6,
        }
    }
}

impl ImpactStop {
    /// Checks every setting; the message names the one that is wrong.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in [
            ("quiet time", self.quiet_time_s),
            ("max time", self.max_time_s),
            ("fragment check interval", self.check_every_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be positive, got {v} s"));
            }
        }
        if !(self.mass_tolerance.is_finite() && self.mass_tolerance >= 0.0) {
            return Err(format!("settle tolerance must be finite and not negative, got {}", self.mass_tolerance));
        }
        if self.resolution_particles == 0 {
            return Err("fragment resolution must be at least 1 particle".into());
        }
        Ok(())
    }
}

/// Why a run stopped.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum StopReason {
    /// The fragment outcome settled for the quiet time after the release.
    Settled,
    /// No beam broke for the quiet time after the release.
    Quiet,
    /// The maximum simulated time was reached first.
    MaxTime,
}

impl StopReason {
    /// `settled`, `quiet` or `max_time`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Settled => "settled",
            Self::Quiet => "quiet",
            Self::MaxTime => "max_time",
        }
    }
}

/// What the settled rule compares: the two largest fragment masses and
/// the number of fragments of at least the resolution size.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// Largest fragment mass \[kg\].
    pub largest_kg: f64,
    /// Second-largest fragment mass \[kg\] (0 if there is one fragment).
    pub second_kg: f64,
    /// Fragments of at least the resolution size.
    pub resolved: u64,
}

impl Outcome {
    /// The outcome of particles of `masses` \[kg\] joined by the `intact`
    /// beams (particle index pairs), counting fragments of at least
    /// `resolution` particles: the same figures as the fragment search of
    /// [`crate::analysis::find_fragments`] (each fragment's mass summed in
    /// particle index order, so bit for bit the same), without what the
    /// settled rule does not read (centres, velocities, sorting, the
    /// particle-to-fragment map). A union-find over the beams, then one
    /// pass over the particles.
    pub fn of_beams(
        masses: &[f64],
        intact: impl IntoIterator<Item = (u32, u32)>,
        resolution: u64,
    ) -> Result<Self, AnalysisError> {
        let n = masses.len();
        if n > u32::MAX as usize {
            return Err(AnalysisError::LengthMismatch { what: "masses", expected: u32::MAX as usize, found: n });
        }
        if let Some(&m) = masses.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
            return Err(AnalysisError::InvalidValue { what: "particle mass [kg]", value: m });
        }
        // parent[i] == i: a root; size by particle count (union by size).
        let mut parent: Vec<u32> = (0..n as u32).collect();
        let mut count = vec![1u64; n];
        let find = |parent: &mut [u32], mut i: u32| {
            while parent[i as usize] != i {
                let grand = parent[parent[i as usize] as usize];
                parent[i as usize] = grand;
                i = grand;
            }
            i
        };
        for (beam, (i, j)) in intact.into_iter().enumerate() {
            for particle in [i, j] {
                if particle as usize >= n {
                    return Err(AnalysisError::BeamOutOfRange { beam, particle, particles: n });
                }
            }
            let (a, b) = (find(&mut parent, i), find(&mut parent, j));
            if a != b {
                let (big, small) = if count[a as usize] >= count[b as usize] { (a, b) } else { (b, a) };
                parent[small as usize] = big;
                count[big as usize] += count[small as usize];
            }
        }
        let mut mass = vec![0.0f64; n];
        for (i, &m) in masses.iter().enumerate() {
            let root = find(&mut parent, i as u32) as usize;
            mass[root] += m;
        }
        let mut outcome = Self::default();
        for (i, &m) in mass.iter().enumerate() {
            if parent[i] != i as u32 {
                continue;
            }
            if m > outcome.largest_kg {
                outcome.second_kg = outcome.largest_kg;
                outcome.largest_kg = m;
            } else if m > outcome.second_kg {
                outcome.second_kg = m;
            }
            outcome.resolved += (count[i] >= resolution) as u64;
        }
        Ok(outcome)
    }
}

// The checkpoint's encodings, from the field lists.
shatter_kernel::codec_struct!(Outcome { largest_kg, second_kg, resolved });
shatter_kernel::codec_struct!(Termination {
    contact_start_s,
    contact_end_s,
    released_s,
    peak_force_n,
    last_break_s,
    broken,
    reference,
    settled_since_s,
    broken_at_settle,
    last_check_s,
});

/// The contact and breaking history the stopping rules need; part of a
/// checkpoint.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Termination {
    /// End time of the first step with a plate contact \[s\].
    pub contact_start_s: Option<f64>,
    /// End time of the first step without plate contact after
    /// `contact_start_s` \[s\]: every particle has left the plate.
    pub contact_end_s: Option<f64>,
    /// End time of the step at which the specimen was released (see the
    /// module docs) \[s\].
    pub released_s: Option<f64>,
    /// Largest plate force so far \[N\].
    pub peak_force_n: f64,
    /// Time of the last beam break \[s\].
    pub last_break_s: Option<f64>,
    /// Beams broken so far.
    pub broken: u64,
    /// The outcome at the last time it changed (after the release).
    pub reference: Option<Outcome>,
    /// When the outcome last changed \[s\]: the settled rule's clock starts
    /// here.
    pub settled_since_s: Option<f64>,
    /// Beams broken up to `settled_since_s`.
    pub broken_at_settle: u64,
    /// Time of the last fragment check \[s\].
    pub last_check_s: Option<f64>,
}

impl Termination {
    /// Records a step that ended at `time` \[s\] with `plate_contacts`
    /// particles on the plate pressing with `plate_force` \[N\] and `broken`
    /// new broken beams.
    pub fn observe(&mut self, time: f64, plate_contacts: usize, plate_force: f64, broken: usize) {
        if broken > 0 {
            self.last_break_s = Some(time);
            self.broken += broken as u64;
        }
        match (self.contact_start_s, self.contact_end_s) {
            (None, _) if plate_contacts > 0 => self.contact_start_s = Some(time),
            (Some(_), None) if plate_contacts == 0 => self.contact_end_s = Some(time),
            _ => {}
        }
        if self.contact_start_s.is_some() && self.released_s.is_none() {
            if plate_force > self.peak_force_n {
                self.peak_force_n = plate_force;
            } else if plate_contacts == 0 || plate_force < RELEASE_FRACTION * self.peak_force_n {
                self.released_s = Some(time);
            }
        }
    }

    /// Whether the fragments should be checked at `time` \[s\] (released, and
    /// the check interval has passed); the caller then calls
    /// [`Self::observe_outcome`].
    pub fn wants_outcome(&self, time: f64, dt: f64, stop: &ImpactStop) -> bool {
        stop.rule == StopRule::Settled
            && self.released_s.is_some()
            && self.last_check_s.is_none_or(|t| time - t >= stop.check_every_s - 1e-3 * dt)
    }

    /// Records the fragment outcome found at `time` \[s\].
    pub fn observe_outcome(&mut self, time: f64, outcome: Outcome, stop: &ImpactStop) {
        self.last_check_s = Some(time);
        let changed = |a: f64, b: f64| (a - b).abs() > stop.mass_tolerance * b;
        let unsettled = self.reference.is_none_or(|r| {
            changed(outcome.largest_kg, r.largest_kg)
                || changed(outcome.second_kg, r.second_kg)
                || outcome.resolved > r.resolved
        });
        if unsettled {
            self.reference = Some(outcome);
            self.settled_since_s = Some(time);
            self.broken_at_settle = self.broken;
        }
    }

    /// Time from the first plate contact until every particle had left the
    /// plate \[s\], if they did.
    pub fn contact_time_s(&self) -> Option<f64> {
        Some(self.contact_end_s? - self.contact_start_s?)
    }

    /// Beams broken after the outcome settled (the settled rule's stop), or
    /// 0 under the other rules.
    pub fn breaks_after_settled(&self, reason: Option<StopReason>) -> u64 {
        match reason {
            Some(StopReason::Settled) => self.broken - self.broken_at_settle,
            _ => 0,
        }
    }

    /// Whether a run at `time` \[s\] with time step `dt` \[s\] is over.
    pub fn stop(&self, time: f64, dt: f64, stop: &ImpactStop) -> Option<StopReason> {
        // Times are sums of steps: compare with a fraction of a step to spare.
        let eps = 1e-3 * dt;
        if let Some(released) = self.released_s {
            match stop.rule {
                StopRule::Settled => {
                    if let Some(since) = self.settled_since_s
                        && time - since >= stop.quiet_time_s - eps
                    {
                        return Some(StopReason::Settled);
                    }
                }
                StopRule::Quiet => {
                    let since = released.max(self.last_break_s.unwrap_or(released));
                    if time - since >= stop.quiet_time_s - eps {
                        return Some(StopReason::Quiet);
                    }
                }
                StopRule::MaxTime => {}
            }
        }
        if time >= stop.max_time_s - eps {
            return Some(StopReason::MaxTime);
        }
        None
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stop(rule: StopRule, quiet: f64, max: f64) -> ImpactStop {
        ImpactStop { rule, quiet_time_s: quiet, max_time_s: max, check_every_s: 0.5, ..ImpactStop::default() }
    }

    #[test]
    fn contact_time_runs_from_first_touch_to_first_release() {
        let mut t = Termination::default();
        t.observe(1.0, 0, 0.0, 0);
        t.observe(2.0, 3, 10.0, 0);
        t.observe(3.0, 5, 20.0, 2);
        t.observe(4.0, 0, 0.0, 0);
        t.observe(5.0, 2, 1.0, 0);
        assert_eq!(t.contact_time_s(), Some(2.0));
        assert_eq!(t.released_s, Some(4.0));
        assert_eq!(t.broken, 2);
        assert_eq!(t.last_break_s, Some(3.0));
    }

    #[test]
    fn debris_on_the_plate_does_not_hold_the_release_back() {
        let mut t = Termination::default();
        t.observe(1.0, 10, 1000.0, 0);
        t.observe(2.0, 12, 500.0, 0);
        assert_eq!(t.released_s, None);
        // Three particles stay on the plate with 1 N between them.
        t.observe(3.0, 3, 1.0, 0);
        assert_eq!(t.released_s, Some(3.0));
        assert_eq!(t.contact_end_s, None);
    }

    #[test]
    fn quiet_time_counts_from_the_later_of_release_and_last_break() {
        let s = stop(StopRule::Quiet, 1.0, 100.0);
        let mut t = Termination::default();
        assert_eq!(t.stop(10.0, 0.1, &s), None);
        t.observe(1.0, 1, 5.0, 0);
        t.observe(2.0, 0, 0.0, 0);
        t.observe(2.5, 0, 0.0, 1);
        assert_eq!(t.stop(3.0, 0.1, &s), None);
        assert_eq!(t.stop(3.5, 0.1, &s), Some(StopReason::Quiet));
        assert_eq!(t.stop(100.0, 0.1, &stop(StopRule::Quiet, 1000.0, 100.0)), Some(StopReason::MaxTime));
    }

    #[test]
    fn settled_rule_ignores_chips_and_restarts_on_a_new_fragment() {
        let s = stop(StopRule::Settled, 2.0, 100.0);
        let mut t = Termination::default();
        t.observe(1.0, 4, 50.0, 0);
        t.observe(2.0, 0, 0.0, 0);
        assert!(t.wants_outcome(2.0, 0.1, &s));
        t.observe_outcome(2.0, Outcome { largest_kg: 1.0, second_kg: 0.5, resolved: 2 }, &s);
        assert!(!t.wants_outcome(2.2, 0.1, &s));
        // A chip: masses change by 0.1 %, a break, no new resolved fragment.
        t.observe(3.0, 0, 0.0, 1);
        t.observe_outcome(3.0, Outcome { largest_kg: 0.999, second_kg: 0.5, resolved: 2 }, &s);
        assert_eq!(t.stop(3.9, 0.1, &s), None);
        assert_eq!(t.stop(4.0, 0.1, &s), Some(StopReason::Settled));
        assert_eq!(t.breaks_after_settled(Some(StopReason::Settled)), 1);
        // A third resolved fragment restarts the clock.
        t.observe_outcome(3.5, Outcome { largest_kg: 0.9, second_kg: 0.5, resolved: 3 }, &s);
        assert_eq!(t.stop(5.0, 0.1, &s), None);
        assert_eq!(t.stop(5.5, 0.1, &s), Some(StopReason::Settled));
        assert_eq!(t.breaks_after_settled(Some(StopReason::Settled)), 0);
    }

    #[test]
    fn max_time_rule_ignores_the_outcome() {
        let s = stop(StopRule::MaxTime, 1.0, 10.0);
        let mut t = Termination::default();
        t.observe(1.0, 1, 5.0, 0);
        t.observe(2.0, 0, 0.0, 0);
        assert!(!t.wants_outcome(2.0, 0.1, &s));
        assert_eq!(t.stop(9.0, 0.1, &s), None);
        assert_eq!(t.stop(10.0, 0.1, &s), Some(StopReason::MaxTime));
    }
}
