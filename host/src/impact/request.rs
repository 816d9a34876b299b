//! What one run asks for, as plain values, and the one place where its
//! precedence is settled: a reading the request names, else the material
//! file's, else the default. `shatter impact` (`crate::cli::impact`), the
//! sweep's runs and the Python binding all build an [`ImpactRequest`] or a
//! [`DropSettings`] and ask them for the [`ImpactConfig`] and the
//! [`ImpactSpecimen`]; none of them repeats the rules.

use std::path::{Path, PathBuf};

use shatter_kernel::Executor;

use super::record::ImpactRun;
use super::{DEFAULT_ENERGY_EVERY, DEFAULT_GAP_M, ImpactConfig, ImpactError, ImpactSpecimen, ImpactStop, StopRule};
use super::{checkpoint, output, stability};
use crate::material::MaterialFile;
pub use crate::material::ReadingChoice;
use crate::specimen::Specimen;
use crate::specimen::preset::{Preset, SpecimenChoice, default_velocity, generate_cached};

/// How a drop is set up, stopped and recorded: what one impact and every
/// run of a sweep share. The defaults are the impact's own
/// ([`ImpactStop::default`], [`DEFAULT_GAP_M`], [`DEFAULT_ENERGY_EVERY`]).
#[derive(Clone, Debug, PartialEq)]
pub struct DropSettings {
    /// Latest end of the run \[s\] (`None`: [`ImpactStop::default`]'s).
    pub max_time_s: Option<f64>,
    /// What ends the run before the maximum time.
    pub stop_rule: StopRule,
    /// How long the outcome must stay settled \[s\].
    pub quiet_time_s: f64,
    /// Largest relative change of the two largest fragment masses that
    /// counts as settled \[-\].
    pub settle_tolerance: f64,
    /// Smallest fragment (in particles) whose appearance unsettles the
    /// outcome.
    pub resolution_particles: u64,
    /// Gap between the plate and the specimen's lowest point at the start
    /// \[m\].
    pub gap_m: f64,
    /// One row of the energy series every this many steps.
    pub energy_every: u64,
    /// The readings named for the run.
    pub readings: ReadingChoice,
}

impl Default for DropSettings {
    fn default() -> Self {
        let stop = ImpactStop::default();
        Self {
            max_time_s: None,
            stop_rule: stop.rule,
            quiet_time_s: stop.quiet_time_s,
            settle_tolerance: stop.mass_tolerance,
            resolution_particles: stop.resolution_particles,
            gap_m: DEFAULT_GAP_M,
            energy_every: DEFAULT_ENERGY_EVERY,
            readings: ReadingChoice::default(),
        }
    }
}

impl DropSettings {
    /// [`ImpactConfig::default`] with the readings of `material` and then
    /// these settings: each reading named here, else the material file's,
    /// else the default.
    pub fn config(&self, material: Option<&MaterialFile>) -> ImpactConfig {
        let base = ImpactConfig::default();
        ImpactConfig {
            gap_m: self.gap_m,
            stop: ImpactStop {
                rule: self.stop_rule,
                quiet_time_s: self.quiet_time_s,
                max_time_s: self.max_time_s.unwrap_or(base.stop.max_time_s),
                mass_tolerance: self.settle_tolerance,
                resolution_particles: self.resolution_particles,
                ..base.stop
            },
            energy_every: self.energy_every,
            readings: self.readings.over(material.map_or(base.readings, |m| m.readings)),
            ..base
        }
    }
}

/// One impact as plain values: what `shatter impact`'s flags and the
/// Python `Impact` ask for (the specimen aside).
#[derive(Clone, Debug, PartialEq)]
pub struct ImpactRequest {
    /// Set-up, stop rule, energy series and readings.
    pub drop: DropSettings,
    /// Impact speed \[m/s\] (`None`: [`default_velocity`] of the preset).
    pub velocity_m_s: Option<f64>,
    /// Seed of a generated specimen; for a given specimen, the seed its
    /// thresholds are redrawn with.
    pub seed: Option<u64>,
    /// The material (beam moduli, law, thresholds and the readings it
    /// names); `None`: the built-in calibrated material.
    pub material: Option<MaterialFile>,
    /// A checkpoint every this many steps (`None`: none).
    pub checkpoint_every: Option<u64>,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Whether to draw the pictures.
    pub pictures: bool,
    /// Whether to show a progress bar (on a terminal, never in CI).
    pub progress: bool,
    /// Where the outputs go.
    pub out_dir: PathBuf,
    /// Time step \[s\] (`None`: the kernel's default).
    pub dt_s: Option<f64>,
    /// Take the kernel's default step if it is stable for the specimen,
    /// else the largest stable one ([`stability::StepCheck`]), in place of
    /// `dt_s` (`--dt auto`).
    pub dt_auto: bool,
    /// Replace a finished run in `out_dir` (`--overwrite`; else it is
    /// refused), or start over a killed one that left a checkpoint.
    pub overwrite: bool,
    /// Times to map the stress field at \[s\] ([`ImpactConfig::stress_at_s`]).
    pub stress_at_s: Vec<f64>,
}

impl Default for ImpactRequest {
    /// A plain `shatter impact`: the defaults everywhere.
    fn default() -> Self {
        let c = ImpactConfig::default();
        Self {
            drop: DropSettings::default(),
            velocity_m_s: None,
            seed: None,
            material: None,
            checkpoint_every: None,
            threads: c.threads,
            pictures: c.pictures,
            progress: c.progress,
            out_dir: c.out_dir,
            dt_s: None,
            dt_auto: false,
            overwrite: false,
            stress_at_s: c.stress_at_s,
        }
    }
}

impl ImpactRequest {
    /// The run's settings for a specimen of `preset` (`None`: a specimen
    /// file or a sphere of a given diameter), which picks the default
    /// speed.
    pub fn config(&self, preset: Option<Preset>) -> ImpactConfig {
        let c = self.drop.config(self.material.as_ref());
        ImpactConfig {
            velocity_m_s: self.velocity_m_s.unwrap_or_else(|| default_velocity(preset)),
            checkpoint_every: self.checkpoint_every,
            threads: self.threads,
            pictures: self.pictures,
            progress: self.progress,
            out_dir: self.out_dir.clone(),
            preset,
            dt_s: self.dt_s.unwrap_or(c.dt_s),
            stress_at_s: self.stress_at_s.clone(),
            ..c
        }
    }

    /// The impact specimen made of `s`: the seed redraws its thresholds,
    /// then the material applies with the specimen's seed.
    pub fn specimen_from(&self, mut s: Specimen) -> ImpactSpecimen {
        if let Some(seed) = self.seed {
            let t = s.params.thresholds;
            s.redraw_thresholds(seed, t);
        }
        let mut imp = ImpactSpecimen::from_specimen(&s);
        if let Some(m) = &self.material {
            m.apply_specimen(&mut imp, s.params.seed);
        }
        imp
    }

    /// The specimen `choice` names: the file (as [`Self::specimen_from`]),
    /// or the recipe of [`SpecimenChoice::recipe`] with this seed and
    /// material, generated (and cached).
    pub fn specimen(&self, choice: &SpecimenChoice) -> Result<ImpactSpecimen, ImpactError> {
        if let Some(path) = &choice.specimen {
            return Ok(self.specimen_from(Specimen::load(path)?));
        }
        let mut params = choice.recipe();
        if let Some(seed) = self.seed {
            params.seed = seed;
        }
        if let Some(m) = &self.material {
            m.apply_params(&mut params);
        }
        check_recipe(choice, &params)?;
        Ok(ImpactSpecimen::from_specimen(&generate_cached(&params)?))
    }

    /// A new run of the specimen `choice` names, its settings checked and
    /// its staging folder ready ([`output::claim`]): the run's
    /// `config.out_dir` is that folder, which [`super::finish_into`] moves
    /// into place at [`Self::out_dir`].
    pub fn start<E: Executor>(&self, choice: &SpecimenChoice, exec: &E) -> Result<ImpactRun, ImpactError> {
        let mut config = self.config(choice.preset());
        config.validate()?;
        let staging = output::claim(&config.out_dir, self.overwrite)?;
        let started = (|| {
            let specimen = self.specimen(choice)?;
            if self.dt_auto {
                config.dt_s = self.stable_dt(&specimen, &config, exec)?;
            }
            config.out_dir = staging.clone();
            ImpactRun::new(config, &specimen, exec)
        })();
        if started.is_err() {
            let _ = std::fs::remove_dir_all(&staging);
        }
        started
    }

    /// The step of `--dt auto` for `specimen` under `config`: the kernel's
    /// default where it is stable, else the largest stable step rounded
    /// down to two digits \[s\].
    fn stable_dt<E: Executor>(
        &self,
        specimen: &ImpactSpecimen,
        config: &ImpactConfig,
        exec: &E,
    ) -> Result<f64, ImpactError> {
        let dt = shatter_kernel::params::DEFAULT_DT_S;
        let model = crate::material::model(
            &specimen.material,
            crate::material::Purpose::Impact { readings: config.readings },
            dt,
        );
        let check = stability::frequencies(specimen, &model, config.velocity_m_s, exec)?;
        Ok(if check.is_stable() { dt } else { stability::round_down(check.largest_stable_dt_s()) })
    }
}

/// The limits of a generated specimen, before it is generated: its memory
/// against the machine's ([`crate::limits::check_memory`]) and, when it is
/// not cached yet, the cache folder's writability.
pub fn check_recipe(choice: &SpecimenChoice, params: &crate::specimen::SpecimenParams) -> Result<(), ImpactError> {
    let flag = match (choice.diameter, choice.preset) {
        (Some(d), _) => format!("--diameter {}mm", d * 1e3),
        (None, Some(Preset::Paper)) => "--preset paper".to_string(),
        _ => "the default specimen".to_string(),
    };
    crate::limits::check_memory(params.sites() as u64, &flag).map_err(ImpactError::Config)?;
    if let Some(dir) = crate::specimen::cache::default_dir()
        && !crate::specimen::cache::path_for(params, &dir).is_file()
    {
        crate::limits::check_writable(&dir, "the specimen cache (SHATTER_CACHE_DIR)").map_err(ImpactError::Config)?;
    }
    Ok(())
}

/// The killed run of output folder `dir`, from the last checkpoint in its
/// staging folder ([`output::staging_dir`]); what does not change the
/// physics may change: the checkpoint interval (`None`: keep it) and the
/// pictures (`false` turns them off). The run's `config.out_dir` is the
/// staging folder, as [`ImpactRequest::start`]'s; a finished `dir` is
/// refused.
pub fn resume(dir: &Path, checkpoint_every: Option<u64>, pictures: bool) -> Result<ImpactRun, ImpactError> {
    let staging = output::staging_dir(dir)?;
    if !checkpoint::path_in(&staging).is_file() && output::folder_state(dir)? == output::FolderState::Finished {
        return Err(ImpactError::Config(format!(
            "--resume {}: the run there is finished ({}), there is nothing to resume; start a new run with --out \
             (and --overwrite to replace it)",
            dir.display(),
            output::SUMMARY_FILE
        )));
    }
    let mut run = checkpoint::load(&staging)?;
    if checkpoint_every.is_some() {
        run.config.checkpoint_every = checkpoint_every;
        run.config.validate()?;
    }
    run.config.pictures &= pictures;
    output::prepare_dir(&staging)?;
    Ok(run)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::material::{DampingReading, FrictionReading, Readings};
    use shatter_kernel::params::{AngleRule, StrainRule};

    #[test]
    fn the_default_request_is_the_default_config() {
        let c = ImpactRequest::default().config(Some(Preset::Default));
        assert_eq!(
            c,
            ImpactConfig {
                velocity_m_s: default_velocity(Some(Preset::Default)),
                preset: Some(Preset::Default),
                ..ImpactConfig::default()
            }
        );
        assert_eq!(DropSettings::default().config(None), ImpactConfig::default());
    }

    /// A named reading beats the material file's; an unnamed one is the
    /// file's, else the default.
    #[test]
    fn named_readings_beat_the_material_files() {
        let named =
            Readings { breaking_rule: StrainRule::Squared, damping: DampingReading::Ratio, ..Readings::default() };
        let file = MaterialFile::default().with_readings(&named);
        let r = DropSettings::default().config(Some(&file)).readings;
        assert_eq!(
            (r.breaking_rule, r.damping, r.angle_rule),
            (StrainRule::Squared, DampingReading::Ratio, AngleRule::EndBending)
        );
        let drop = DropSettings {
            readings: ReadingChoice {
                breaking_rule: Some(StrainRule::TensionOnly),
                friction: Some(FrictionReading::Spring),
                ..ReadingChoice::default()
            },
            ..DropSettings::default()
        };
        let r = drop.config(Some(&file)).readings;
        assert_eq!(
            (r.breaking_rule, r.damping, r.friction),
            (StrainRule::TensionOnly, DampingReading::Ratio, FrictionReading::Spring)
        );
        assert_eq!(DropSettings::default().config(None).readings, Readings::default());
    }
}
