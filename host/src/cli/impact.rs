//! `shatter impact`: its flags, the run flags `shatter sweep` shares
//! ([`RunArgs`]), and the command, which turns them into an
//! [`ImpactRequest`] and runs it (or resumes a checkpoint).

use std::path::PathBuf;

use crate::defaults::num;
use crate::impact::frames::FrameSeries;
use crate::impact::{
    self, DEFAULT_ENERGY_EVERY, DropSettings, ImpactConfig, ImpactError, ImpactRequest, ImpactStop, ImpactSummary,
    ReadingChoice, StopRule,
};
use crate::material::MaterialFile;
use crate::parallel::Rayon;
use crate::specimen::preset::SpecimenChoice;
use crate::specimen::preset::{DEFAULT_PRESET_VELOCITY, DEFAULT_VELOCITY};
use crate::units;
use shatter_kernel::Executor;
use shatter_kernel::params::DEFAULT_DT_S;

/// `shatter impact`: drop one specimen onto the rigid plate.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct ImpactArgs {
    /// The specimen: a file, a preset or a sphere of a diameter.
    #[command(flatten)]
    pub choice: SpecimenChoice,
    /// Impact speed, e.g. `120m/s` (default: `DEFAULT_PRESET_VELOCITY` for
    /// the default 8 mm sphere, `DEFAULT_VELOCITY` otherwise).
    #[arg(long, value_name = "SPEED", value_parser = units::speed, allow_hyphen_values = true,
          help = format!("Impact speed, e.g. `120m/s` (default: {} m/s for the default 8 mm sphere, {} m/s otherwise)",
                         num(DEFAULT_PRESET_VELOCITY), num(DEFAULT_VELOCITY)))]
    pub velocity: Option<f64>,
    /// Seed of the generated specimen; with `--specimen`, the thresholds are
    /// redrawn with it.
    #[arg(long, allow_hyphen_values = true)]
    pub seed: Option<u64>,
    /// A material file (from `shatter calibrate --fit`): beam moduli, law,
    /// thresholds and the readings it names; default: the built-in
    /// calibrated material.
    #[arg(long, value_name = "FILE")]
    pub material: Option<PathBuf>,
    /// Output folder.
    #[arg(long, value_name = "DIR", default_value = "impact")]
    pub out: PathBuf,
    /// How the run is set up, stopped and recorded.
    #[command(flatten)]
    pub run: RunArgs,
    /// Write a checkpoint to DIR/checkpoint every N steps (off by default).
    #[arg(long, allow_hyphen_values = true, value_name = "N")]
    pub checkpoint_every: Option<u64>,
    /// Continue the killed run of output folder DIR from its last checkpoint
    /// (its settings are those of the checkpoint; only `--threads`,
    /// `--checkpoint-every` and `--no-pictures` may change, any other flag is
    /// refused).
    #[arg(long, value_name = "DIR", conflicts_with_all = RESUME_CONFLICTS)]
    pub resume: Option<PathBuf>,
    /// Replace a finished run in `--out` (refused without it), or start
    /// over a killed run there that left a checkpoint.
    #[arg(long)]
    pub overwrite: bool,
    /// Time step, e.g. `5ns`, or `auto`: the default `DEFAULT_DT_S` where it
    /// is stable for the specimen and material, else the largest stable
    /// step (docs/refusals.md); without the flag the default, refused where
    /// unstable.
    #[arg(long, value_name = "TIME|auto", value_parser = time_step, allow_hyphen_values = true,
          help = format!("Time step, e.g. `5ns`, or `auto`: the default {0} ns where it is stable for the specimen and \
                          material, else the largest stable step (docs/refusals.md); without the flag {0} ns, refused \
                          where unstable", num(DEFAULT_DT_S * 1e9)))]
    pub dt: Option<TimeStep>,
    /// Worker threads (0: one per core).
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    pub threads: usize,
    /// Skip the pictures.
    #[arg(long)]
    pub no_pictures: bool,
    /// Map the stress field at these times, e.g. `5us,10us,20us` (into
    /// DIR/stress: CSV and pictures), sample the cap's stress path up to
    /// the last, and record the break forensics (extra columns of
    /// `broken_beams.csv`, `forensics.csv`, `summary.json`'s `forensics`);
    /// docs/stress-field.md.
    #[arg(long, value_name = "TIMES", value_delimiter = ',', value_parser = units::time)]
    pub stress_at: Vec<f64>,
    /// Write a time series into OUT/frames every TIME of simulated time,
    /// e.g. `1us`: `frames.xyz` (extended XYZ, for OVITO) and a `.vtu` per
    /// frame with `frames.pvd` (for ParaView); see docs/report-and-frames.md.
    #[arg(long, value_name = "TIME", value_parser = units::positive_time, conflicts_with = "resume")]
    pub frames_every: Option<f64>,
    /// The live Rerun view (`--spawn`, `--connect`, `--save FILE.rrd`).
    #[cfg(feature = "viz")]
    #[command(flatten)]
    pub viz: crate::impact::viz::VizArgs,
}

/// The flags a resumed run cannot honour: its settings are the
/// checkpoint's.
const RESUME_CONFLICTS: [&str; 24] = [
    "specimen",
    "preset",
    "diameter",
    "velocity",
    "seed",
    "material",
    "breaking_rule",
    "angle_rule",
    "out",
    "overwrite",
    "dt",
    "max_time",
    "stop_rule",
    "quiet_time",
    "settle_tolerance",
    "resolution",
    "gap",
    "energy_every",
    "damping",
    "hertz_prefactor",
    "friction",
    "compression_rule",
    "bond_friction",
    "bonded_contact",
];

/// `--dt`: a time or `auto`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeStep {
    /// This step \[s\].
    Seconds(f64),
    /// The default where stable, else the largest stable step.
    Auto,
}

fn time_step(s: &str) -> Result<TimeStep, units::UnitError> {
    if s.trim() == "auto" { Ok(TimeStep::Auto) } else { units::time(s).map(TimeStep::Seconds) }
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
    // The text of DEFAULT_QUIET_TIME_S (checked by a test).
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
    // The text of DEFAULT_GAP_M (checked by a test).
    #[arg(long, allow_hyphen_values = true, value_name = "LENGTH", value_parser = units::length, default_value = "5um")]
    pub gap: f64,
    /// One row of `energy.csv` every N steps.
    #[arg(long, allow_hyphen_values = true, value_name = "N", default_value_t = DEFAULT_ENERGY_EVERY)]
    pub energy_every: u64,
    /// The readings of the run (flags `--breaking-rule` to
    /// `--bonded-contact`).
    #[command(flatten)]
    pub readings: ReadingChoice,
}

impl RunArgs {
    /// The drop these flags ask for ([`DropSettings`]); clap's defaults are
    /// [`DropSettings::default`], to the bit (a test checks it).
    pub fn settings(&self) -> DropSettings {
        DropSettings {
            max_time_s: self.max_time,
            stop_rule: self.stop_rule,
            quiet_time_s: self.quiet_time,
            settle_tolerance: self.settle_tolerance,
            resolution_particles: self.resolution,
            gap_m: self.gap,
            energy_every: self.energy_every,
            readings: self.readings,
        }
    }
}

impl ImpactArgs {
    /// The request these flags make (the `--material` file read).
    pub fn request(&self) -> Result<ImpactRequest, ImpactError> {
        let material = self.material.as_deref().map(MaterialFile::load).transpose().map_err(ImpactError::Config)?;
        Ok(ImpactRequest {
            drop: self.run.settings(),
            velocity_m_s: self.velocity,
            seed: self.seed,
            material,
            checkpoint_every: self.checkpoint_every,
            threads: self.threads,
            pictures: !self.no_pictures,
            out_dir: self.out.clone(),
            dt_s: match self.dt {
                Some(TimeStep::Seconds(dt)) => Some(dt),
                _ => None,
            },
            dt_auto: self.dt == Some(TimeStep::Auto),
            overwrite: self.overwrite,
            stress_at_s: self.stress_at.clone(),
            ..ImpactRequest::default()
        })
    }

    /// The impact settings these flags ask for (the specimen aside).
    pub fn config(&self) -> Result<ImpactConfig, ImpactError> {
        Ok(self.request()?.config(self.choice.preset()))
    }
}

/// Runs `shatter impact` with `args`: the run, then its files in `--out`
/// (or the resumed run's folder). Outputs are written before any later
/// error (a failing picture) is returned, so a finished result is never
/// lost.
pub fn run(args: &ImpactArgs) -> Result<ImpactSummary, ImpactError> {
    let threads = crate::parallel::capped_threads(args.threads, "--threads");
    let exec = Rayon::new(threads).map_err(|e| ImpactError::Threads(e.to_string()))?;
    let out = args.resume.as_ref().unwrap_or(&args.out);
    // A viewer that cannot be reached fails before the run, not after.
    #[cfg(feature = "viz")]
    let stream = args.viz.open()?;
    let mut run = match &args.resume {
        Some(dir) => impact::resume(dir, args.checkpoint_every, !args.no_pictures)?,
        None => args.request()?.start(&args.choice, &exec)?,
    };
    run.config.threads = exec.threads();
    let mut frames =
        args.frames_every.map(|every| FrameSeries::create(&run.config.out_dir, every, &run)).transpose()?;
    #[cfg(feature = "viz")]
    if let Some(stream) = stream {
        let mut observer = impact::viz::RerunObserver::new(stream, &args.viz, &run)?;
        let summary = impact::finish_into(&mut run, &exec, &mut (&mut observer, &mut frames), out)?;
        eprintln!("{}", impact::phase_table(&run));
        return observer.into_result().map(|()| summary);
    }
    let summary = impact::finish_into(&mut run, &exec, &mut frames, out)?;
    eprintln!("{}", impact::phase_table(&run));
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;
    use crate::impact::{DEFAULT_GAP_M, DEFAULT_QUIET_TIME_S};

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        run: RunArgs,
    }

    #[test]
    fn the_flags_defaults_are_the_impacts() {
        let parsed = Cmd::try_parse_from(["impact"]).expect("the defaults parse").run.settings();
        assert_eq!(parsed, DropSettings::default());
        assert_eq!(parsed.quiet_time_s.to_bits(), DEFAULT_QUIET_TIME_S.to_bits());
        assert_eq!(parsed.gap_m.to_bits(), DEFAULT_GAP_M.to_bits());
        assert_eq!(parsed.config(None), ImpactConfig::default());
    }

    /// The contact readings reach the run's kernel model from the flags
    /// (they were settable only for `calibrate`).
    #[test]
    fn the_contact_readings_reach_the_model() {
        use crate::material::{DampingReading, Material, Purpose, model};
        use shatter_kernel::params::HertzPrefactor;
        let run = Cmd::try_parse_from(["impact", "--damping", "ratio", "--hertz-prefactor", "literal"]).unwrap().run;
        let readings = run.settings().config(None).readings;
        assert_eq!((readings.damping, readings.hertz_prefactor), (DampingReading::Ratio, HertzPrefactor::Literal));
        let m = model(&Material::default(), Purpose::Impact { readings }, 1e-8);
        assert_eq!(m.contact.damping, DampingReading::Ratio.into());
        assert_eq!(m.contact.prefactor, HertzPrefactor::Literal);
        let plain = model(&Material::default(), Purpose::Impact { readings: ImpactConfig::default().readings }, 1e-8);
        assert_ne!(m.contact, plain.contact);
    }

    /// A material file's readings reach the run; a flag overrides the file.
    #[test]
    fn the_material_files_readings_reach_the_run_and_flags_override_them() {
        use crate::material::{DampingReading, Readings};
        use shatter_kernel::params::{AngleRule, StrainRule};
        #[derive(Parser)]
        struct Impact {
            #[command(flatten)]
            args: ImpactArgs,
        }
        let dir = std::env::temp_dir().join(format!("shatter-impact-readings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("squared.json");
        let named =
            Readings { breaking_rule: StrainRule::Squared, damping: DampingReading::Ratio, ..Readings::default() };
        MaterialFile::default().with_readings(&named).save(&path).unwrap();
        let file = path.to_str().unwrap();
        let parse = |extra: &[&str]| {
            let argv = ["impact", "--material", file].into_iter().chain(extra.iter().copied());
            Impact::try_parse_from(argv).unwrap().args.config().unwrap()
        };
        let r = parse(&[]).readings;
        assert_eq!(
            (r.breaking_rule, r.damping, r.angle_rule),
            (StrainRule::Squared, DampingReading::Ratio, AngleRule::EndBending)
        );
        let r = parse(&["--breaking-rule", "tension-only", "--damping", "rate"]).readings;
        assert_eq!((r.breaking_rule, r.damping), (StrainRule::TensionOnly, DampingReading::Rate));
        let plain = Impact::try_parse_from(["impact"]).unwrap().args.config().unwrap();
        assert_eq!(plain.readings, Readings::default());
        let e =
            Impact::try_parse_from(["impact", "--material", "/nonexistent/m.json"]).unwrap().args.config().unwrap_err();
        assert!(e.to_string().contains("cannot read material"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
