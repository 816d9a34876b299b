//! `shatter bench`: its flags, which make a [`BenchPlan`] for
//! [`crate::bench::run`].

use crate::bench::BenchPlan;
use crate::specimen::SpecimenChoice;
use crate::units;

/// The arguments of `shatter bench`.
#[derive(Clone, Debug, clap::Args)]
pub struct BenchArgs {
    /// The specimen, as `shatter impact` takes it.
    #[command(flatten)]
    pub choice: SpecimenChoice,
    /// Timed steps.
    #[arg(long, default_value_t = 200, value_parser = clap::value_parser!(u64).range(1..))]
    pub steps: u64,
    /// Threads (1 runs the plain serial executor's path on one pool thread).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u64).range(1..=1024))]
    pub threads: u64,
    /// Impact speed, e.g. `120m/s`.
    #[arg(long, value_name = "SPEED", value_parser = units::speed, default_value = "120m/s", allow_hyphen_values = true)]
    pub velocity: f64,
    /// Print the result as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Log every neighbour-list rebuild of the timed steps: the interval,
    /// the largest displacement since the last build (relative to particle
    /// 0's) and whether the particle that moved it is debris (a fragment of
    /// fewer than 10 particles); a table per 1,000 steps.
    #[arg(long)]
    pub rebuilds: bool,
    /// The neighbour-list skin, in units of the largest radius, instead of
    /// the model's (the results do not depend on it, only the cost).
    #[arg(long, value_name = "FACTOR", value_parser = skin_factor)]
    pub skin: Option<f64>,
}

fn skin_factor(s: &str) -> Result<f64, String> {
    match s.parse::<f64>() {
        Ok(v) if v.is_finite() && v >= 0.0 => Ok(v),
        _ => Err(format!("--skin must be a number >= 0, got {s}")),
    }
}

impl BenchArgs {
    /// The plan these flags ask for.
    pub fn plan(&self) -> BenchPlan {
        BenchPlan {
            choice: self.choice.clone(),
            steps: self.steps,
            threads: usize::try_from(self.threads).unwrap_or(1),
            velocity_m_s: self.velocity,
            rebuilds: self.rebuilds,
            skin: self.skin,
        }
    }
}
