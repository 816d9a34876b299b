//! The arguments of `shatter impact` and the function that runs them.

use std::path::PathBuf;

use clap::ValueEnum;
use serde::{Deserialize, Serialize};

use super::observe::{NoObserver, Observer};
use super::output::{self, ImpactSummary};
use super::run::ImpactRun;
use super::{ImpactConfig, ImpactError, ImpactSpecimen, ImpactStop, StopRule, checkpoint, pictures};
use crate::material::MaterialFile;
use crate::parallel::Rayon;
use crate::specimen::{self, Shape, Specimen, SpecimenParams};
use crate::timing;
use crate::units;
use shatter_kernel::Executor;

/// The built-in specimens, [`SpecimenParams::small`] and
/// [`SpecimenParams::paper`]. The variants' doc comments are their `--help`
/// text, so they hold no links.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Preset {
    /// An 8 mm sphere from a 15 x 15 x 15 lattice (about 2,400 particles);
    /// generated once, then cached.
    #[default]
    Default,
    /// The paper's 16 mm sphere (about 22,000 particles); generated once,
    /// then cached.
    Paper,
}

impl Preset {
    /// Impact speed when none is given \[m/s\]. The paper's specimen: its
    /// central velocity, 120 m/s. The default 8 mm sphere: 200 m/s, a
    /// velocity that fragments it under the calibrated defaults
    /// (`docs/calibration.md`): in `shatter sweep --velocities 120:240:40`
    /// (seed 1) its largest fragment held 0.71, 0.56, 0.32 and 0.10 of the
    /// mass at 120, 160, 200 and 240 m/s. Smaller spheres need faster
    /// impacts to fragment (the paper's size effect).
    pub fn default_velocity(self) -> f64 {
        match self {
            Self::Default => 200.0,
            Self::Paper => DEFAULT_VELOCITY,
        }
    }

    /// The specimen parameters.
    pub fn params(self) -> SpecimenParams {
        match self {
            Self::Default => SpecimenParams::small(),
            Self::Paper => SpecimenParams::paper(),
        }
    }
}

/// Impact speed when none is given and the specimen is not a preset
/// \[m/s\]: the paper's central velocity.
pub const DEFAULT_VELOCITY: f64 = 120.0;

/// `shatter impact`: drop one specimen onto the rigid plate.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct ImpactArgs {
    /// A specimen file (`.shs`, from `shatter specimen`); default: the
    /// preset's specimen.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["preset", "diameter"])]
    pub specimen: Option<PathBuf>,
    /// The built-in specimen: `default` (8 mm, fast) or `paper` (16 mm).
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Diameter of a generated sphere, e.g. `12mm` (the lattice is scaled
    /// from the paper's 30 sites per 16 mm).
    #[arg(long, allow_hyphen_values = true, value_name = "LENGTH", value_parser = units::positive_length)]
    pub diameter: Option<f64>,
    /// Impact speed, e.g. `120m/s` (default: 200 m/s for the default 8 mm
    /// sphere, 120 m/s otherwise).
    #[arg(long, value_name = "SPEED", value_parser = units::speed, allow_hyphen_values = true)]
    pub velocity: Option<f64>,
    /// Seed of the generated specimen; with `--specimen`, the thresholds are
    /// redrawn with it.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// A material file (from `shatter calibrate --fit`): beam moduli, law
    /// and thresholds; default: the built-in calibrated material.
    #[arg(long, value_name = "FILE")]
    pub material: Option<PathBuf>,
    /// The strain term of the breaking rule.
    #[arg(long, value_enum, default_value_t = crate::calibration::Readings::default().breaking)]
    pub breaking_rule: crate::calibration::BreakingReading,
    /// The angle of the breaking rule: `end-bending` (the larger end angle
    /// from the chord), `curvature` (half the ends' relative rotation),
    /// `moment` (the larger end moment over the end stiffness) or
    /// `bending-and-twist`.
    #[arg(long, value_enum, default_value_t = crate::calibration::Readings::default().angle)]
    pub angle_rule: crate::calibration::AngleReading,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "impact")]
    pub out: PathBuf,
    /// How the run is set up, stopped and recorded.
    #[command(flatten)]
    pub run: RunArgs,
    /// Write a checkpoint to DIR/checkpoint every N steps (off by default).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    pub checkpoint_every: Option<u64>,
    /// Continue the killed run in DIR from its last checkpoint (its settings
    /// are those of the checkpoint; only `--threads`, `--checkpoint-every`
    /// and `--no-pictures` may change).
    #[arg(long, value_name = "DIR", conflicts_with_all = ["specimen", "preset", "diameter", "velocity", "seed", "material"])]
    pub resume: Option<PathBuf>,
    /// Worker threads (0: one per core).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
    /// Skip the pictures.
    #[arg(long)]
    pub no_pictures: bool,
    /// The live Rerun view (`--spawn`, `--connect`, `--save FILE.rrd`).
    #[cfg(feature = "viz")]
    #[command(flatten)]
    pub viz: super::viz::VizArgs,
}

/// The settings of a drop that `shatter impact` and `shatter sweep` share:
/// the start gap, the stopping rule and the energy series.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct RunArgs {
    /// Stop at this simulated time at the latest, e.g. `400us`.
    #[arg(long, allow_hyphen_values = true, value_name = "TIME", value_parser = units::time)]
    pub max_time: Option<f64>,
    /// What ends a run before the maximum time, once the specimen has left
    /// the plate: `settled` (the two largest fragment masses changed by less
    /// than --settle-tolerance and no fragment of --resolution particles
    /// appeared, for the quiet time), `quiet` (no beam broke for the quiet
    /// time) or `max-time`.
    #[arg(long, value_enum, default_value_t = StopRule::Settled)]
    pub stop_rule: StopRule,
    /// How long the outcome must stay settled (or no beam break, under
    /// `--stop-rule quiet`).
    #[arg(long, allow_hyphen_values = true, value_name = "TIME", value_parser = units::time, default_value = "50us")]
    pub quiet_time: f64,
    /// Largest relative change of each of the two largest fragment masses
    /// that counts as settled.
    #[arg(long, allow_hyphen_values = true, value_name = "FRACTION", default_value_t = ImpactStop::default().mass_tolerance)]
    pub settle_tolerance: f64,
    /// Smallest fragment (in particles) whose appearance unsettles the
    /// outcome.
    #[arg(long, allow_hyphen_values = true, value_name = "PARTICLES", default_value_t = ImpactStop::default().resolution_particles)]
    pub resolution: u64,
    /// Gap between the plate and the specimen's lowest point at the start.
    #[arg(long, allow_hyphen_values = true, value_name = "LENGTH", value_parser = units::length, default_value = "5um")]
    pub gap: f64,
    /// One row of `energy.csv` every N steps.
    #[arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = 100)]
    pub energy_every: u64,
}

impl RunArgs {
    /// clap's defaults, parsed like clap parses them, to the same bits.
    pub fn defaults() -> Self {
        Self {
            max_time: None,
            stop_rule: StopRule::Settled,
            quiet_time: units::time("50us").unwrap_or(50e-6),
            settle_tolerance: ImpactStop::default().mass_tolerance,
            resolution: ImpactStop::default().resolution_particles,
            gap: units::length("5um").unwrap_or(5e-6),
            energy_every: 100,
        }
    }

    /// `config` with these settings.
    pub fn apply(&self, config: ImpactConfig) -> ImpactConfig {
        ImpactConfig {
            gap_m: self.gap,
            stop: ImpactStop {
                rule: self.stop_rule,
                quiet_time_s: self.quiet_time,
                max_time_s: self.max_time.unwrap_or(config.stop.max_time_s),
                mass_tolerance: self.settle_tolerance,
                resolution_particles: self.resolution,
                ..config.stop
            },
            energy_every: self.energy_every,
            ..config
        }
    }
}

impl ImpactArgs {
    /// The arguments of a plain `shatter impact` (clap's defaults).
    pub fn defaults() -> Self {
        // Parsed like clap parses the defaults, to the same bits.
        Self {
            out: PathBuf::from("impact"),
            run: RunArgs::defaults(),
            breaking_rule: crate::calibration::Readings::default().breaking,
            angle_rule: crate::calibration::Readings::default().angle,
            ..Self::default()
        }
    }

    /// The impact settings these arguments ask for (the specimen aside).
    pub fn config(&self) -> ImpactConfig {
        let preset = self.specimen.is_none().then(|| self.preset.unwrap_or_default());
        self.run.apply(ImpactConfig {
            velocity_m_s: self.velocity.unwrap_or_else(|| {
                preset.filter(|_| self.diameter.is_none()).map_or(DEFAULT_VELOCITY, Preset::default_velocity)
            }),
            checkpoint_every: self.checkpoint_every,
            threads: self.threads,
            pictures: !self.no_pictures,
            out_dir: self.out.clone(),
            preset: if self.diameter.is_some() { None } else { preset },
            strain_rule: self.breaking_rule,
            angle_rule: self.angle_rule,
            ..ImpactConfig::default()
        })
    }

    /// The specimen: the file, or the preset generated (and cached).
    pub fn specimen(&self) -> Result<ImpactSpecimen, ImpactError> {
        let material = match &self.material {
            Some(path) => Some(MaterialFile::load(path).map_err(ImpactError::Config)?),
            None => None,
        };
        if let Some(path) = &self.specimen {
            let mut s = Specimen::load(path)?;
            if let Some(seed) = self.seed {
                let t = s.params.thresholds;
                s.redraw_thresholds(seed, t);
            }
            let mut imp = ImpactSpecimen::from_specimen(&s);
            if let Some(m) = material {
                m.apply_specimen(&mut imp, s.params.seed);
            }
            return Ok(imp);
        }
        let mut params = self.preset.unwrap_or_default().params();
        if let Some(d) = self.diameter {
            params = sphere_params(d);
        }
        if let Some(seed) = self.seed {
            params.seed = seed;
        }
        if let Some(m) = material {
            m.apply_params(&mut params);
        }
        Ok(ImpactSpecimen::from_specimen(&generate_cached(&params)?))
    }
}

/// Parameters of a generated sphere of diameter `d` \[m\]: the paper's
/// recipe with the lattice scaled to the diameter (30 sites per 16 mm).
pub fn sphere_params(d: f64) -> SpecimenParams {
    let paper = SpecimenParams::paper();
    let n = ((30.0 * d / 0.016).ceil() as u32).max(4);
    SpecimenParams { lattice: [n; 3], shape: Shape::Sphere { diameter: d }, ..paper }
}

/// The specimen of `params`, from the specimen cache when one can be named.
pub fn generate_cached(params: &SpecimenParams) -> Result<Specimen, ImpactError> {
    Ok(match specimen::cache::default_dir() {
        Some(dir) => specimen::cache::load_or_generate(params, &dir)?,
        None => specimen::generate(params)?,
    })
}

/// Runs `shatter impact` with `args`: the run, then its files in `--out`
/// (or the resumed run's folder). Outputs are written before any later
/// error (a failing picture) is returned, so a finished result is never
/// lost.
pub fn run(args: &ImpactArgs) -> Result<ImpactSummary, ImpactError> {
    let exec = Rayon::new(args.threads).map_err(|e| ImpactError::Threads(e.to_string()))?;
    // A viewer that cannot be reached fails before the run, not after.
    #[cfg(feature = "viz")]
    let stream = args.viz.open()?;
    let mut run = match &args.resume {
        Some(dir) => {
            let mut run = checkpoint::load(dir)?;
            // What does not change the physics may change on resume.
            if args.checkpoint_every.is_some() {
                run.config.checkpoint_every = args.checkpoint_every;
                run.config.validate()?;
            }
            run.config.pictures &= !args.no_pictures;
            output::prepare_dir(dir)?;
            run
        }
        None => {
            let config = args.config();
            config.validate()?;
            output::prepare_dir(&config.out_dir)?;
            let specimen = args.specimen()?;
            ImpactRun::new(config, &specimen, &exec)?
        }
    };
    run.config.threads = exec.threads();
    #[cfg(feature = "viz")]
    if let Some(stream) = stream {
        let mut observer = super::viz::RerunObserver::new(stream, &args.viz, &run)?;
        let summary = finish_observed(&mut run, &exec, &mut observer)?;
        return observer.into_result().map(|()| summary);
    }
    finish(&mut run, &exec)
}

/// Runs `run` to its end and writes its outputs into its folder (or, when
/// the kernel refuses a step, what it recorded up to then and
/// `failure.json`, see [`output::write_failure`]).
pub fn finish(run: &mut ImpactRun, exec: &Rayon) -> Result<ImpactSummary, ImpactError> {
    finish_observed(run, exec, &mut NoObserver)
}

/// [`finish`], with `observer` following the run.
pub fn finish_observed<E: Executor + Sync, O: Observer + Send + ?Sized>(
    run: &mut ImpactRun,
    exec: &E,
    observer: &mut O,
) -> Result<ImpactSummary, ImpactError> {
    let dir = run.config.out_dir.clone();
    let reason = match run.run_to_end_observed(exec, observer) {
        Ok(reason) => reason,
        Err(e) => {
            // Keep what was recorded up to the failure for a look; the
            // error is what the caller reports.
            let _ = output::write_failure(run, &e, &dir);
            return Err(e);
        }
    };
    run.phases.driver_lap();
    let phases = run.phases.ordered();
    let wall: f64 = phases.iter().map(|(_, s)| s).sum();
    eprintln!("wall time of the steps by phase ({wall:.1} s in this process)\n{}", timing::table(&phases, wall));
    let outcome = run.finish(Some(reason))?;
    output::write_all(run, &outcome, &dir)?;
    if run.config.pictures {
        pictures::write_pictures(run, &outcome, &dir)?;
    }
    Ok(outcome.summary)
}
