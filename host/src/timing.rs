//! Wall-clock time per phase of the kernel's step, through the kernel's
//! [`PhaseClock`], plus the time the driver spends between steps.

use std::collections::BTreeMap;
use std::time::Instant;

use shatter_kernel::{Phase, PhaseClock};

/// Accumulated wall time of each [`Phase`] and of the driver \[s\].
#[derive(Clone, Debug)]
pub struct PhaseTimer {
    last: Instant,
    phases: [f64; Phase::ALL.len()],
    driver: f64,
}

impl Default for PhaseTimer {
    fn default() -> Self {
        Self { last: Instant::now(), phases: [0.0; Phase::ALL.len()], driver: 0.0 }
    }
}

impl PhaseTimer {
    fn elapsed(&mut self) -> f64 {
        let now = Instant::now();
        let s = now.duration_since(self.last).as_secs_f64();
        self.last = now;
        s
    }

    /// Books the time since the last phase ended to the driver: call it
    /// right before each step.
    pub fn driver_lap(&mut self) {
        self.driver += self.elapsed();
    }

    /// Starts the clock afresh (the time before is booked to nothing).
    pub fn restart(&mut self) {
        self.last = Instant::now();
    }

    /// Seconds per phase name, plus `driver`.
    pub fn seconds(&self) -> BTreeMap<&'static str, f64> {
        let mut m: BTreeMap<&'static str, f64> =
            Phase::ALL.iter().map(|p| (p.name(), self.phases[*p as usize])).collect();
        m.insert("driver", self.driver);
        m
    }

    /// The phases and the driver, in step order, with their seconds.
    pub fn ordered(&self) -> Vec<(&'static str, f64)> {
        let mut v: Vec<_> = Phase::ALL.iter().map(|p| (p.name(), self.phases[*p as usize])).collect();
        v.push(("driver", self.driver));
        v
    }
}

/// One line per phase: its seconds and its share of `total` \[s\].
pub fn table(phases: &[(&'static str, f64)], total: f64) -> String {
    phases
        .iter()
        .map(|(name, secs)| {
            format!("  {name:<10} {secs:>9.3} s {:>6.1} %\n", 100.0 * secs / total.max(f64::MIN_POSITIVE))
        })
        .collect()
}

impl PhaseClock for PhaseTimer {
    fn lap(&mut self, phase: Phase) {
        let s = self.elapsed();
        self.phases[phase as usize] += s;
    }
}
