//! `shatter bench`: the deterministic step-count benchmark on a real
//! impact. The run starts like `shatter impact` (the specimen a gap above
//! the plate, all particles at the impact velocity), steps untimed until the
//! first plate contact, then times exactly `--steps` steps on `--threads`
//! threads. The state hash after them is the same for every thread count
//! and every run.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;
use shatter_kernel::Executor;

use crate::impact::{ImpactArgs, ImpactError, ImpactRun};
use crate::parallel::Rayon;
use crate::specimen::SpecimenChoice;
use crate::timing::{self, PhaseTimer};
use crate::units;

/// Most untimed steps to wait for the first plate contact.
const MAX_APPROACH_STEPS: u64 = 1_000_000;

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
}

/// What `shatter bench` measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Timed steps per wall second \[1/s\].
    pub steps_per_second: f64,
    /// Particles times steps per wall second \[1/s\].
    pub particle_steps_per_second: f64,
    /// Intact beams at the start of the timing times steps per wall second
    /// \[1/s\].
    pub beam_steps_per_second: f64,
    /// Threads used.
    pub threads: usize,
    /// Particles.
    pub particles: usize,
    /// Intact beams when the timing started.
    pub beams: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps \[s\].
    pub seconds: f64,
    /// Untimed steps before the first plate contact.
    pub approach_steps: u64,
    /// Beams broken during the timed steps.
    pub broken_beams: usize,
    /// Neighbour lists built during the timed steps.
    pub neighbour_builds: u64,
    /// FNV-1a hash of the final state, hexadecimal.
    pub state_hash: String,
    /// Wall time of each phase of the step over the timed steps, and of the
    /// driver between steps (`driver`) \[s\].
    pub phase_seconds: BTreeMap<&'static str, f64>,
    #[serde(skip)]
    phases: Vec<(&'static str, f64)>,
}

impl BenchResult {
    /// A short human-readable table.
    pub fn table(&self) -> String {
        format!(
            "particles          {}\nbeams              {}\nthreads            {}\nsteps              {} (after {} to first contact)\n\
             wall time          {:.3} s\nsteps/s            {:.2}\nparticle-steps/s   {:.4e}\nbeam-steps/s       {:.4e}\n\
             broken beams       {}\nneighbour lists    {}\nstate hash         {}\n",
            self.particles,
            self.beams,
            self.threads,
            self.steps,
            self.approach_steps,
            self.seconds,
            self.steps_per_second,
            self.particle_steps_per_second,
            self.beam_steps_per_second,
            self.broken_beams,
            self.neighbour_builds,
            self.state_hash
        ) + "phases\n"
            + &timing::table(&self.phases, self.seconds)
    }
}

/// Runs the benchmark.
pub fn run(args: &BenchArgs) -> Result<BenchResult, ImpactError> {
    if !(args.velocity.is_finite() && args.velocity > 0.0) {
        return Err(ImpactError::Config(format!("--velocity must be positive, got {} m/s", args.velocity)));
    }
    let threads = usize::try_from(args.threads).unwrap_or(1);
    let exec = Rayon::new(threads).map_err(|e| ImpactError::Threads(e.to_string()))?;
    let impact = ImpactArgs {
        choice: args.choice.clone(),
        velocity: Some(args.velocity),
        no_pictures: true,
        ..ImpactArgs::defaults()
    };
    let mut config = impact.config();
    config.threads = threads;
    config.validate()?;
    let specimen = impact.specimen()?;
    let mut run = ImpactRun::new(config, &specimen, &exec)?;
    // The whole measurement on a pool thread keeps serial and parallel
    // phases on the same cores.
    exec.install(|| {
        let mut approach = 0;
        while run.sim.step(&exec)?.plate_contacts == 0 {
            run.sim.stepper.events_mut().clear();
            approach += 1;
            if approach == MAX_APPROACH_STEPS {
                return Err(ImpactError::Config("the specimen never reached the plate".into()));
            }
        }
        run.sim.stepper.events_mut().clear();
        let beams = run.sim.state.beams.intact_count();
        let broken_before = run.sim.state.beams.broken_count();
        let builds_before = run.sim.stepper.neighbour_builds();
        let mut timer = PhaseTimer::default();
        let t0 = Instant::now();
        timer.restart();
        for _ in 0..args.steps {
            timer.driver_lap();
            run.sim.step_timed(&exec, &mut timer)?;
            run.sim.stepper.events_mut().clear();
        }
        timer.driver_lap();
        let seconds = t0.elapsed().as_secs_f64().max(f64::MIN_POSITIVE);
        let particles = run.sim.state.particles.len();
        let sps = args.steps as f64 / seconds;
        Ok(BenchResult {
            steps_per_second: sps,
            particle_steps_per_second: sps * particles as f64,
            beam_steps_per_second: sps * beams as f64,
            threads: exec.threads(),
            particles,
            beams,
            steps: args.steps,
            seconds,
            approach_steps: approach + 1,
            broken_beams: run.sim.state.beams.broken_count() - broken_before,
            neighbour_builds: run.sim.stepper.neighbour_builds() - builds_before,
            state_hash: format!("{:#018x}", run.sim.state_hash()),
            phase_seconds: timer.seconds(),
            phases: timer.ordered(),
        })
    })
}
