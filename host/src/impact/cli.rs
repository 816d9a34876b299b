//! The arguments of `shatter impact` and the function that runs them.

use std::path::PathBuf;

use super::output::{self, ImpactSummary};
use super::record::ImpactRun;
use super::{
    DEFAULT_ENERGY_EVERY, DEFAULT_GAP_M, ImpactConfig, ImpactError, ImpactSpecimen, ImpactStop, StopRule, checkpoint,
};
use crate::material::MaterialFile;
use crate::parallel::Rayon;
use crate::specimen::Specimen;
use crate::specimen::preset::{SpecimenChoice, generate_cached};
use crate::units;
use shatter_kernel::Executor;

/// `shatter impact`: drop one specimen onto the rigid plate.
#[derive(Clone, Debug, Default, PartialEq, clap::Args)]
pub struct ImpactArgs {
    /// The specimen: a file, a preset or a sphere of a diameter.
    #[command(flatten)]
    pub choice: SpecimenChoice,
    /// Impact speed, e.g. `120m/s` (default: 200 m/s for the default 8 mm
    /// sphere, 120 m/s otherwise).
    #[arg(long, value_name = "SPEED", value_parser = units::speed, allow_hyphen_values = true)]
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
    /// The strain term of the breaking rule: `tension-only` or `squared`
    /// (default: the material file's, else tension-only).
    #[arg(long, value_enum)]
    pub breaking_rule: Option<crate::material::BreakingReading>,
    /// The angle of the breaking rule: `end-bending` (the larger end angle
    /// from the chord), `curvature` (half the ends' relative rotation),
    /// `moment` (the larger end moment over the end stiffness) or
    /// `bending-and-twist` (default: the material file's, else end-bending).
    #[arg(long, value_enum)]
    pub angle_rule: Option<crate::material::AngleReading>,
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
    /// Reading of the contacts' gamma_n, gamma_t: `rate` (per unit reduced
    /// mass) or `ratio` (damping ratios) (docs/model.md, "Contacts";
    /// default: the material file's, else rate).
    #[arg(long, value_enum)]
    pub damping: Option<crate::material::DampingReading>,
    /// Hertz prefactor between particles: `standard` or `literal` (Eq. 1 as
    /// printed; default: the material file's, else standard).
    #[arg(long, value_enum)]
    pub hertz_prefactor: Option<crate::material::PrefactorReading>,
    /// Tangential law of the contacts: `viscous` (Haff-Werner, no history),
    /// `spring` (Cundall-Strack spring sliding at mu F_n, mu = 1, at the
    /// plate too) or `spring-particles` (the plate frictionless)
    /// (docs/model.md, "Contacts"; default: the material file's, else viscous).
    #[arg(long, value_enum)]
    pub friction: Option<crate::material::FrictionReading>,
}

impl RunArgs {
    /// clap's defaults: the impact's own ([`ImpactStop::default`],
    /// [`DEFAULT_GAP_M`], [`DEFAULT_ENERGY_EVERY`]), which clap's texts
    /// parse to, to the bit (a test checks it).
    pub fn defaults() -> Self {
        let stop = ImpactStop::default();
        Self {
            max_time: None,
            stop_rule: stop.rule,
            quiet_time: stop.quiet_time_s,
            settle_tolerance: stop.mass_tolerance,
            resolution: stop.resolution_particles,
            gap: DEFAULT_GAP_M,
            energy_every: DEFAULT_ENERGY_EVERY,
            damping: None,
            hertz_prefactor: None,
            friction: None,
        }
    }

    /// `config` with these settings (a contact reading that is not given
    /// stays `config`'s).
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
            damping: self.damping.unwrap_or(config.damping),
            prefactor: self.hertz_prefactor.unwrap_or(config.prefactor),
            friction: self.friction.unwrap_or(config.friction),
            ..config
        }
    }
}

impl ImpactArgs {
    /// The arguments of a plain `shatter impact` (clap's defaults).
    pub fn defaults() -> Self {
        // Parsed like clap parses the defaults, to the same bits.
        Self { out: PathBuf::from("impact"), run: RunArgs::defaults(), ..Self::default() }
    }

    /// The impact settings these arguments ask for (the specimen aside):
    /// each reading from its flag, else from the `--material` file, else
    /// the default.
    pub fn config(&self) -> Result<ImpactConfig, ImpactError> {
        let base = ImpactConfig::default().with_readings(&self.material_file()?.unwrap_or_default());
        let config = self.run.apply(ImpactConfig {
            velocity_m_s: self.velocity.unwrap_or_else(|| self.choice.default_velocity()),
            checkpoint_every: self.checkpoint_every,
            threads: self.threads,
            pictures: !self.no_pictures,
            out_dir: self.out.clone(),
            preset: self.choice.preset(),
            ..base
        });
        Ok(ImpactConfig {
            strain_rule: self.breaking_rule.unwrap_or(config.strain_rule),
            angle_rule: self.angle_rule.unwrap_or(config.angle_rule),
            ..config
        })
    }

    fn material_file(&self) -> Result<Option<MaterialFile>, ImpactError> {
        self.material.as_deref().map(MaterialFile::load).transpose().map_err(ImpactError::Config)
    }

    /// The specimen: the file, or the recipe of [`SpecimenChoice::recipe`]
    /// generated (and cached).
    pub fn specimen(&self) -> Result<ImpactSpecimen, ImpactError> {
        let material = self.material_file()?;
        if let Some(path) = &self.choice.specimen {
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
        let mut params = self.choice.recipe();
        if let Some(seed) = self.seed {
            params.seed = seed;
        }
        if let Some(m) = material {
            m.apply_params(&mut params);
        }
        Ok(ImpactSpecimen::from_specimen(&generate_cached(&params)?))
    }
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
            let config = args.config()?;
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
        let summary = super::finish_observed(&mut run, &exec, &mut observer)?;
        eprintln!("{}", super::phase_table(&run));
        return observer.into_result().map(|()| summary);
    }
    let summary = super::finish(&mut run, &exec)?;
    eprintln!("{}", super::phase_table(&run));
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::super::DEFAULT_QUIET_TIME_S;
    use super::*;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        run: RunArgs,
    }

    #[test]
    fn the_flags_defaults_are_the_impacts() {
        let parsed = Cmd::try_parse_from(["impact"]).expect("the defaults parse").run;
        assert_eq!(parsed, RunArgs::defaults());
        assert_eq!(parsed.quiet_time.to_bits(), DEFAULT_QUIET_TIME_S.to_bits());
        assert_eq!(parsed.gap.to_bits(), DEFAULT_GAP_M.to_bits());
        let config = parsed.apply(ImpactConfig::default());
        assert_eq!(config, ImpactConfig::default());
    }

    /// The contact readings reach the run's kernel model from the flags
    /// (they were settable only for `calibrate`).
    #[test]
    fn the_contact_readings_reach_the_model() {
        use crate::material::{DampingReading, Material, PrefactorReading, Purpose, model};
        let run = Cmd::try_parse_from(["impact", "--damping", "ratio", "--hertz-prefactor", "literal"]).unwrap().run;
        let config = run.apply(ImpactConfig::default());
        let readings = config.readings();
        assert_eq!((readings.damping, readings.prefactor), (DampingReading::Ratio, PrefactorReading::Literal));
        let m = model(&Material::default(), Purpose::Impact { readings }, 1e-8);
        assert_eq!(m.contact.damping, DampingReading::Ratio.into());
        assert_eq!(m.contact.prefactor, PrefactorReading::Literal.into());
        let plain = model(&Material::default(), Purpose::Impact { readings: ImpactConfig::default().readings() }, 1e-8);
        assert_ne!(m.contact, plain.contact);
    }

    /// A material file's readings reach the run; a flag overrides the file.
    #[test]
    fn the_material_files_readings_reach_the_run_and_flags_override_them() {
        use crate::material::{AngleReading, BreakingReading, DampingReading, Readings};
        #[derive(Parser)]
        struct Impact {
            #[command(flatten)]
            args: ImpactArgs,
        }
        let dir = std::env::temp_dir().join(format!("shatter-impact-readings-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("squared.json");
        let named =
            Readings { breaking: BreakingReading::Squared, damping: DampingReading::Ratio, ..Readings::default() };
        MaterialFile::default().with_readings(&named).save(&path).unwrap();
        let file = path.to_str().unwrap();
        let parse = |extra: &[&str]| {
            let argv = ["impact", "--material", file].into_iter().chain(extra.iter().copied());
            Impact::try_parse_from(argv).unwrap().args.config().unwrap()
        };
        let c = parse(&[]);
        assert_eq!(
            (c.strain_rule, c.damping, c.angle_rule),
            (BreakingReading::Squared, DampingReading::Ratio, AngleReading::EndBending)
        );
        let c = parse(&["--breaking-rule", "tension-only", "--damping", "rate"]);
        assert_eq!((c.strain_rule, c.damping), (BreakingReading::TensionOnly, DampingReading::Rate));
        let plain = Impact::try_parse_from(["impact"]).unwrap().args.config().unwrap();
        assert_eq!(plain.readings(), Readings::default());
        let e =
            Impact::try_parse_from(["impact", "--material", "/nonexistent/m.json"]).unwrap().args.config().unwrap_err();
        assert!(e.to_string().contains("cannot read material"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
