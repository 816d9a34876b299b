//! Every call from the binding into `shatter-host`, in this one file: the
//! Python classes (`lib.rs`) see only the plain Rust types and functions
//! below, so that when the host's drivers change shape (one `run(config)`
//! per command) only this file is re-pointed.
//!
//! Nothing here is a second implementation: a specimen is made by the
//! host's generator and cache, an impact is the host's [`ImpactRun`] of an
//! [`ImpactRequest`] (the CLI's own), its files are the host's writers, a
//! sweep is `shatter sweep`'s [`sweep::run`] of a [`SweepRequest`]'s plan,
//! a fit `shatter calibrate`'s [`calibration::run`] of a
//! [`CalibrationPlan`] and an analysis `shatter analyze`'s
//! [`analysis::folder::run`]. Errors come back as
//! [`Failure`]s carrying the host's one-line message and the kind of Python
//! exception it becomes.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

use clap::ValueEnum;
use shatter_host::calibration::fit::{Targets, Tolerances};
use shatter_host::calibration::{CalibrationPlan, CalibrationReadings, FitPlan, Measurement};
use shatter_host::impact::checkpoint::Checkpoints;
use shatter_host::impact::frames::Frame;
use shatter_host::impact::observe::Observer;
use shatter_host::impact::output::{self, energy_terms};
use shatter_host::impact::{
    DropSettings, ImpactError, ImpactOutcome, ImpactRequest, ImpactRun, ReadingChoice, StopReason, StopRule,
    checkpoint, pictures,
};
use shatter_host::material::MaterialFile;
use shatter_host::parallel::Rayon;
use shatter_host::specimen::preset::generate_cached;
use shatter_host::specimen::{self, Preset, Specimen, SpecimenChoice};
use shatter_host::sweep::{self, SweepRequest};
use shatter_host::{analysis, calibration};
use shatter_kernel::{EnergyLedger, Executor};

/// Which Python exception a failure becomes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A bad argument or a malformed input file: `ValueError`.
    Value,
    /// A file or folder that is not there: `FileNotFoundError`.
    NotFound,
    /// Another error of the operating system: `OSError`.
    Os,
    /// The simulation or an analysis failed: `RuntimeError`.
    Runtime,
}

/// A failed call: the host's one-line message and its kind.
#[derive(Clone, Debug, PartialEq)]
pub struct Failure {
    /// Which exception.
    pub kind: Kind,
    /// The message, one line (as the CLI prints it after `error: `).
    pub message: String,
}

/// The result of a driver call.
pub type Result<T> = std::result::Result<T, Failure>;

fn fail(kind: Kind, message: impl Into<String>) -> Failure {
    Failure { kind, message: message.into().replace('\n', " ") }
}

fn value(message: impl Into<String>) -> Failure {
    fail(Kind::Value, message)
}

fn io_kind(e: &std::io::Error) -> Kind {
    if e.kind() == std::io::ErrorKind::NotFound { Kind::NotFound } else { Kind::Os }
}

fn specimen_failure(e: specimen::Error) -> Failure {
    let message = e.to_string();
    specimen_failure_ref(&e, message)
}

fn impact_failure(e: ImpactError) -> Failure {
    let kind = match &e {
        ImpactError::Config(_) => Kind::Value,
        ImpactError::Io { error, .. } => io_kind(error),
        ImpactError::Specimen(s) => return specimen_failure_ref(s, e.to_string()),
        _ => Kind::Runtime,
    };
    fail(kind, e.to_string())
}

fn specimen_failure_ref(s: &specimen::Error, message: String) -> Failure {
    let kind = match s {
        // An empty specimen: the recipe's size (a diameter too small for
        // its lattice), a bad argument.
        specimen::Error::Parameter(_) | specimen::Error::Format(_) | specimen::Error::Empty(_) => Kind::Value,
        specimen::Error::Io(io) => io_kind(io),
        _ => Kind::Runtime,
    };
    fail(kind, message)
}

/// A message about `path` (a string error of the host): `FileNotFoundError`
/// when the path is not there, else `kind`.
fn about_path(path: &Path, kind: Kind, message: String) -> Failure {
    fail(if path.exists() { kind } else { Kind::NotFound }, message)
}

/// A CLI value name (`max-time`, `max_time`) as the CLI's enum, or the
/// CLI's message naming the keyword and the possible values.
fn parse_enum<T: ValueEnum>(keyword: &str, text: &str) -> Result<T> {
    let names: Vec<String> =
        T::value_variants().iter().filter_map(|v| v.to_possible_value()).map(|p| p.get_name().to_string()).collect();
    T::from_str(&text.replace('_', "-"), true)
        .map_err(|_| value(format!("invalid value '{text}' for {keyword} [possible values: {}]", names.join(", "))))
}

/// [`parse_enum`] of an optional keyword (none stays none).
fn parse_opt<T: ValueEnum>(keyword: &str, text: &Option<String>) -> Result<Option<T>> {
    text.as_deref().map(|t| parse_enum(keyword, t)).transpose()
}

// ---------------------------------------------------------------- specimens

/// A specimen and how it was chosen (the CLI's `--preset/--diameter`), for
/// the impact's default velocity and its summary.
#[derive(Clone, Debug)]
pub struct SpecimenData {
    /// The host's specimen.
    pub specimen: Specimen,
    /// The preset it was generated from (`None`: a sphere of a diameter or
    /// a file).
    pub preset: Option<Preset>,
    /// The diameter it was generated at, if a sphere of a diameter \[m\].
    pub diameter_m: Option<f64>,
}

/// `shatter specimen`/`impact --preset P --diameter D --seed S
/// --material M`: the specimen of that recipe, from the specimen cache when
/// `cache` (as the CLI), else generated here.
pub fn generate_specimen(
    preset: Option<&str>,
    diameter_m: Option<f64>,
    seed: Option<u64>,
    material: Option<&MaterialFile>,
    cache: bool,
) -> Result<SpecimenData> {
    if let Some(d) = diameter_m
        && !(d.is_finite() && d > 0.0)
    {
        return Err(value(format!("diameter must be a positive length, got {d} m")));
    }
    let preset = preset.map(|p| parse_enum::<Preset>("preset", p)).transpose()?;
    let choice = SpecimenChoice { specimen: None, preset, diameter: diameter_m };
    let mut params = choice.recipe();
    if let Some(seed) = seed {
        params.seed = seed;
    }
    if let Some(m) = material {
        m.apply_params(&mut params);
    }
    let specimen = if cache { generate_cached(&params) } else { specimen::generate(&params) };
    Ok(SpecimenData { specimen: specimen.map_err(specimen_failure)?, preset: choice.preset(), diameter_m })
}

/// Reads a `.shs` file.
pub fn load_specimen(path: &Path) -> Result<SpecimenData> {
    let specimen = Specimen::load(path).map_err(|e| match e {
        specimen::Error::Io(io) => fail(io_kind(&io), format!("cannot read specimen {}: {io}", path.display())),
        e => value(format!("{}: {e}", path.display())),
    })?;
    Ok(SpecimenData { specimen, preset: None, diameter_m: None })
}

/// Writes a `.shs` file.
pub fn save_specimen(s: &Specimen, path: &Path) -> Result<()> {
    s.save(path).map_err(|e| match e {
        specimen::Error::Io(io) => fail(io_kind(&io), format!("cannot write specimen {}: {io}", path.display())),
        e => specimen_failure(e),
    })
}

/// Writes the specimen for ParaView: `.vtp` (XML poly data) or `.vtk`
/// (legacy), by the extension of `path`.
pub fn specimen_to_vtk(s: &Specimen, path: &Path) -> Result<()> {
    specimen::vtk::export(s, path).map_err(specimen_failure)
}

/// The generation parameters as JSON.
pub fn specimen_params_json(s: &Specimen) -> String {
    serde_json::to_string(&s.params).unwrap_or_default()
}

/// Particle columns: positions \[m\] (n x 3, row-major), radii \[m\], masses
/// \[kg\].
pub fn specimen_particles(s: &Specimen) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let pos = s.particles.iter().flat_map(|p| [p.position.x, p.position.y, p.position.z]).collect();
    (pos, s.particles.iter().map(|p| p.radius).collect(), s.particles.iter().map(|p| p.mass).collect())
}

/// Beam columns: particle pairs (m x 2, row-major), strain thresholds \[-\],
/// angle thresholds \[rad\].
pub fn specimen_beams(s: &Specimen) -> (Vec<u32>, Vec<f64>, Vec<f64>) {
    let ends = s.beams.iter().flat_map(|b| [b.i, b.j]).collect();
    (ends, s.beams.iter().map(|b| b.eps_th).collect(), s.beams.iter().map(|b| b.theta_th).collect())
}

// ---------------------------------------------------------------- materials

/// The built-in calibrated material.
pub fn default_material() -> MaterialFile {
    MaterialFile::default()
}

/// The built-in material with `keys` set (a material file's keys);
/// checked as a material file is ([`MaterialFile::with_keys`]).
pub fn material_from(keys: &serde_json::Map<String, serde_json::Value>) -> Result<MaterialFile> {
    MaterialFile::default().with_keys(keys).map_err(value)
}

/// Reads and checks a material file.
pub fn load_material(path: &Path) -> Result<MaterialFile> {
    MaterialFile::load(path).map_err(|e| about_path(path, Kind::Value, e))
}

/// Writes a material file.
pub fn save_material(m: &MaterialFile, path: &Path) -> Result<()> {
    m.save(path).map_err(|e| fail(Kind::Os, e))
}

/// The material as JSON (the file's content).
pub fn material_json(m: &MaterialFile) -> String {
    serde_json::to_string(m).unwrap_or_default()
}

/// `Material(key=value, ...)` over every key of the material file but its
/// format, sorted by key.
pub fn material_repr(m: &MaterialFile) -> String {
    let keys = match serde_json::to_value(m) {
        Ok(serde_json::Value::Object(keys)) => keys,
        _ => return "Material(?)".into(),
    };
    let fields: Vec<String> = keys.iter().filter(|(k, _)| *k != "format").map(|(k, v)| format!("{k}={v}")).collect();
    format!("Material({})", fields.join(", "))
}

/// What `Material.fit` passes on to `shatter calibrate --fit`.
#[derive(Clone, Debug)]
pub struct FitRequest {
    /// Starting material (`--material`; none: the built-in one).
    pub start: Option<MaterialFile>,
    /// Target Young's modulus \[Pa\].
    pub youngs_modulus_pa: f64,
    /// Target Poisson ratio \[-\].
    pub poisson_ratio: f64,
    /// Target compressive strength \[Pa\].
    pub compressive_strength_pa: Option<f64>,
    /// Target tensile strength \[Pa\] (`--target-tensile-strength`).
    pub tensile_strength_pa: Option<f64>,
    /// Target strain at the tensile peak \[-\] (`--target-tensile-strain`).
    pub tensile_strain: Option<f64>,
    /// Absolute tolerance on the Poisson ratio.
    pub poisson_tolerance: Option<f64>,
    /// Seed of the bar and its thresholds.
    pub seed: u64,
    /// D_max of the generated bar \[m\].
    pub particle_diameter_m: Option<f64>,
    /// A bar to test instead of the generated one (`--specimen`).
    pub specimen: Option<PathBuf>,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// The output folder (`material.json`, `fit.json`, the measurements).
    pub out: PathBuf,
    /// Whether to show progress.
    pub progress: bool,
}

/// `shatter calibrate --fit --only density` with the request's settings (a
/// [`CalibrationPlan`] from its default, as the CLI's flags make it): the
/// fit, then the (cheap) density with the fitted material. Returns the
/// fitted material and `fit.json`'s content.
pub fn fit_material(r: &FitRequest) -> Result<(MaterialFile, String)> {
    if let Some(p) = &r.specimen
        && !p.exists()
    {
        return Err(fail(Kind::NotFound, format!("cannot read specimen {}: no such file", p.display())));
    }
    let d = CalibrationPlan::default();
    // The start's readings where it names them, as `--material` gives them.
    let readings = r.start.map_or(d.readings, |m| CalibrationReadings { readings: m.readings, ..d.readings });
    let plan = CalibrationPlan {
        bar: r.specimen.clone(),
        seed: r.seed,
        particle_diameter_m: r.particle_diameter_m.unwrap_or(d.particle_diameter_m),
        measurements: vec![Measurement::Density],
        out_dir: r.out.clone(),
        threads: r.threads,
        progress: r.progress,
        readings,
        material: r.start,
        targets: Targets::with_strengths(
            r.youngs_modulus_pa,
            r.poisson_ratio,
            r.compressive_strength_pa,
            r.tensile_strength_pa,
            r.tensile_strain,
        ),
        fit: Some(FitPlan {
            tolerances: Tolerances {
                poisson_ratio: r.poisson_tolerance.unwrap_or(Tolerances::default().poisson_ratio),
                ..Tolerances::default()
            },
        }),
        ..d
    };
    let to_error = |e: calibration::CalibrationError| match e {
        calibration::CalibrationError::Config(m) => value(m),
        e => fail(Kind::Runtime, e.to_string()),
    };
    plan.validate().map_err(to_error)?;
    calibration::run(&plan).map_err(to_error)?;
    let material = load_material(&r.out.join("material.json"))?;
    let fit = std::fs::read_to_string(r.out.join("fit.json")).map_err(|e| fail(io_kind(&e), e.to_string()))?;
    Ok((material, fit))
}

// ---------------------------------------------------------------- impacts

/// The keyword arguments of `Impact`, as the CLI's flags of `shatter
/// impact` (SI units).
#[derive(Clone, Debug)]
pub struct ImpactOptions {
    /// `--velocity` \[m/s\] (none: the CLI's default for the specimen).
    pub velocity_m_s: Option<f64>,
    /// `--seed`: redraw the thresholds with this seed.
    pub seed: Option<u64>,
    /// `--material`.
    pub material: Option<MaterialFile>,
    /// `--threads` (0: one per core).
    pub threads: usize,
    /// `--stop-rule`.
    pub stop_rule: String,
    /// `--max-time` \[s\] (none: 400 µs).
    pub max_time_s: Option<f64>,
    /// `--quiet-time` \[s\] (none: 50 µs).
    pub quiet_time_s: Option<f64>,
    /// `--settle-tolerance` \[-\].
    pub settle_tolerance: Option<f64>,
    /// `--resolution` \[particles\].
    pub resolution: Option<u64>,
    /// `--gap` \[m\] (none: 5 µm).
    pub gap_m: Option<f64>,
    /// `--energy-every` \[steps\].
    pub energy_every: Option<u64>,
    /// The time step \[s\] (none: the kernel's default).
    pub dt_s: Option<f64>,
    /// The readings named (`--breaking-rule`, ..., `--bonded-contact`),
    /// each under its key of [`shatter_host::material::Readings`] with its
    /// file value ([`ReadingChoice::from_keys`]); one left out: the
    /// material's, else the default.
    pub readings: serde_json::Map<String, serde_json::Value>,
    /// `--checkpoint-every` \[steps\], into `out/checkpoint/`.
    pub checkpoint_every: Option<u64>,
    /// `--out` (where checkpoints go; `save` takes its own folder).
    pub out: Option<PathBuf>,
    /// Pictures in `save` (`--no-pictures` when false).
    pub pictures: bool,
    /// Progress bar on a terminal.
    pub progress: bool,
}

/// One impact in progress: the host's [`ImpactRun`], its thread pool, and
/// the finished outcome once asked for.
pub struct ImpactDriver {
    run: ImpactRun,
    exec: Rayon,
    outcome: Option<Finished>,
}

struct Finished {
    step: u64,
    outcome: ImpactOutcome,
    reason: Option<StopReason>,
    /// Whether finishing added an energy row (the last step's), which
    /// goes again when the run steps on.
    added_row: bool,
}

/// What the waiting thread and a run share: the flag that stops the run
/// (Ctrl-C, a callback's False) and the step it has reached (for a
/// progress display).
#[derive(Debug, Default)]
pub struct Watch {
    /// Set to stop the run after its current step.
    pub stop: AtomicBool,
    /// The run's step counter (a sweep's: runs done).
    pub step: AtomicU64,
}

impl Watch {
    /// Whether the run was asked to stop.
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}

/// What an observer hands over ([`Observer::take_failure`]) to end a run
/// because its watch was stopped.
pub fn interrupted() -> ImpactError {
    ImpactError::Config(INTERRUPTED.into())
}

const INTERRUPTED: &str = "interrupted";

/// One column of a result table.
pub enum Column {
    /// Floating point values.
    F64(Vec<f64>),
    /// Counts and ids.
    U64(Vec<u64>),
    /// Names.
    Str(Vec<String>),
}

/// A result table: named columns of one length, in the CSV file's order.
pub type Table = Vec<(String, Column)>;

fn threads_pool(threads: usize) -> Result<Rayon> {
    Rayon::new(threads).map_err(|e| fail(Kind::Runtime, format!("cannot start the thread pool: {e}")))
}

/// The drop settings of `o` (what `shatter impact` and `shatter sweep`
/// share: [`DropSettings`]), each the default where not given.
fn drop_settings(o: &ImpactOptions) -> Result<DropSettings> {
    let d = DropSettings::default();
    Ok(DropSettings {
        max_time_s: o.max_time_s,
        stop_rule: parse_enum::<StopRule>("stop_rule", &o.stop_rule)?,
        quiet_time_s: o.quiet_time_s.unwrap_or(d.quiet_time_s),
        settle_tolerance: o.settle_tolerance.unwrap_or(d.settle_tolerance),
        resolution_particles: o.resolution.unwrap_or(d.resolution_particles),
        gap_m: o.gap_m.unwrap_or(d.gap_m),
        energy_every: o.energy_every.unwrap_or(d.energy_every),
        readings: ReadingChoice::from_keys(&o.readings).map_err(value)?,
    })
}

impl ImpactDriver {
    /// `shatter impact` on `specimen` with `o`: the host's
    /// [`ImpactRequest`] (its readings' precedence, its specimen rules: a
    /// seed redraws the thresholds, a material applies to the beams) and
    /// its run.
    pub fn new(specimen: &SpecimenData, o: &ImpactOptions) -> Result<Self> {
        let base = ImpactRequest::default();
        let request = ImpactRequest {
            drop: drop_settings(o)?,
            velocity_m_s: o.velocity_m_s,
            seed: o.seed,
            material: o.material,
            checkpoint_every: o.checkpoint_every,
            threads: o.threads,
            pictures: o.pictures,
            progress: o.progress,
            out_dir: o.out.clone().unwrap_or(base.out_dir),
            dt_s: o.dt_s,
            ..base
        };
        // A loaded specimen is not a preset's (the CLI's `--specimen`); a
        // sphere of a diameter neither.
        let preset = if specimen.diameter_m.is_some() { None } else { specimen.preset };
        let config = request.config(preset);
        config.validate().map_err(impact_failure)?;
        if o.checkpoint_every.is_some() {
            output::prepare_dir(&config.out_dir).map_err(impact_failure)?;
        }
        let imp = request.specimen_from(specimen.specimen.clone());
        let exec = threads_pool(o.threads)?;
        let mut run = ImpactRun::new(config, &imp, &exec).map_err(impact_failure)?;
        run.config.threads = exec.threads();
        Ok(Self { run, exec, outcome: None })
    }

    /// `shatter impact --resume DIR`: the run of the checkpoint in `dir`.
    pub fn resume(dir: &Path, threads: usize) -> Result<Self> {
        let path = checkpoint::path_in(dir);
        let mut run = checkpoint::load(dir).map_err(|e| about_path(&path, Kind::Value, e.to_string()))?;
        let exec = threads_pool(threads)?;
        run.config.threads = exec.threads();
        Ok(Self { run, exec, outcome: None })
    }

    fn reopen(&mut self) {
        if let Some(f) = self.outcome.take()
            && f.added_row
            && f.step == self.run.sim.state.clock.step
        {
            self.run.energy_series.pop();
        }
    }

    /// Runs to the stop rule ([`ImpactRun::run_to_end_observed`], the
    /// CLI's loop with its checkpoints and progress bar), `observer`
    /// called after every step; stops after the step at which the watch's
    /// flag is seen set (the observer hands over [`interrupted`]) and
    /// returns `None` then.
    pub fn run_to_end<O: Observer + Send>(&mut self, watch: &Watch, observer: &mut O) -> Result<Option<StopReason>> {
        self.reopen();
        match self.run.run_to_end_observed(&self.exec, observer) {
            Ok(reason) => Ok(Some(reason)),
            Err(ImpactError::Config(m)) if m == INTERRUPTED && watch.stopped() => Ok(None),
            Err(e) => Err(impact_failure(e)),
        }
    }

    /// Up to `n` steps ([`ImpactRun::step`]), fewer when the stop rule
    /// fires or the watch's flag is set, writing the checkpoints of
    /// `checkpoint_every` as `run_to_end` does and calling `observer` after
    /// every step; returns the steps taken.
    pub fn step<O: Observer + Send>(&mut self, n: u64, watch: &Watch, observer: &mut O) -> Result<u64> {
        self.reopen();
        let (run, exec) = (&mut self.run, &self.exec);
        let mut checkpoints = Checkpoints::of(&run.config);
        let mut observers = (observer, &mut checkpoints);
        exec.scope(|| {
            observers.frame(run);
            let mut taken = 0;
            while taken < n && run.stop_reason().is_none() && !watch.stopped() {
                run.step(exec).map_err(impact_failure)?;
                taken += 1;
                observers.frame(run);
                if let Some(e) = observers.take_failure()
                    && !(watch.stopped() && matches!(&e, ImpactError::Config(m) if m == INTERRUPTED))
                {
                    return Err(impact_failure(e));
                }
            }
            Ok(taken)
        })
    }

    /// The run (its state and record), for the readers of [`particles`]
    /// and the other views.
    pub fn run(&self) -> &ImpactRun {
        &self.run
    }

    /// The run's state now as a VTK unstructured grid (`.vtu`: the
    /// particles with velocity, radius, fragment and broken beams, the
    /// intact beams as lines), the frame `--frames-every` writes.
    pub fn write_vtu(&self, path: &Path) -> Result<()> {
        if path.extension().and_then(|e| e.to_str()) != Some("vtu") {
            return Err(value(format!("path: an impact state is written as .vtu, got {}", path.display())));
        }
        let frame = Frame::of(&self.run).map_err(impact_failure)?;
        let mut bytes = Vec::new();
        frame.vtk().write_xml(&mut bytes).map_err(|e| fail(Kind::Os, e.to_string()))?;
        std::fs::write(path, bytes).map_err(|e| fail(io_kind(&e), format!("cannot write {}: {e}", path.display())))
    }

    fn finished(&mut self) -> Result<&Finished> {
        let step = self.run.sim.state.clock.step;
        if self.outcome.as_ref().is_none_or(|f| f.step != step) {
            self.reopen();
            let reason = self.run.stop_reason();
            let rows = self.run.energy_series.len();
            let outcome = self.run.finish(reason).map_err(impact_failure)?;
            let added_row = self.run.energy_series.len() > rows;
            self.outcome = Some(Finished { step, outcome, reason, added_row });
        }
        Ok(self.outcome.as_ref().expect("set above"))
    }

    /// `summary.json`'s content for the current state.
    pub fn summary_json(&mut self) -> Result<String> {
        let f = self.finished()?;
        serde_json::to_string(&f.outcome.summary).map_err(|e| fail(Kind::Runtime, e.to_string()))
    }

    /// `realization.json`'s content for the current state: the run as the
    /// analysis takes it (its fragments and broken beams).
    pub fn realization_json(&mut self) -> Result<String> {
        self.finished()?;
        let f = self.outcome.as_ref().expect("finished above");
        serde_json::to_string(&f.outcome.realization(&self.run)).map_err(|e| fail(Kind::Runtime, e.to_string()))
    }

    /// Writes the files of `shatter impact` into `dir`: `summary.json`,
    /// `fragments.csv`, `broken_beams.csv`, `energy.csv`,
    /// `realization.json` and (unless `--no-pictures`) the pictures.
    pub fn save(&mut self, dir: &Path, pictures_too: Option<bool>) -> Result<Vec<PathBuf>> {
        let with_pictures = pictures_too.unwrap_or(self.run.config.pictures);
        output::prepare_dir(dir).map_err(impact_failure)?;
        self.finished()?;
        let f = self.outcome.as_ref().expect("finished above");
        let mut files = output::write_all(&self.run, &f.outcome, dir).map_err(impact_failure)?;
        if with_pictures {
            files.extend(pictures::write_pictures(&self.run, &f.outcome, dir).map_err(impact_failure)?);
        }
        let _ = f.reason;
        Ok(files)
    }

    /// The fragments (`fragments.csv`'s columns) and each particle's
    /// fragment.
    pub fn fragments(&mut self) -> Result<(Table, Vec<u32>)> {
        let f = &self.finished()?.outcome.fragmentation;
        let g = &f.fragments;
        let col = |k: fn(&analysis::Fragment) -> f64| Column::F64(g.iter().map(k).collect());
        let table = vec![
            ("id".to_string(), Column::U64((0..g.len() as u64).collect())),
            ("mass_kg".into(), col(|x| x.mass_kg)),
            ("particles".into(), Column::U64(g.iter().map(|x| x.particle_count).collect())),
            ("com_x_m".into(), col(|x| x.centre_of_mass_m[0])),
            ("com_y_m".into(), col(|x| x.centre_of_mass_m[1])),
            ("com_z_m".into(), col(|x| x.centre_of_mass_m[2])),
            ("vx_m_s".into(), col(|x| x.velocity_m_s[0])),
            ("vy_m_s".into(), col(|x| x.velocity_m_s[1])),
            ("vz_m_s".into(), col(|x| x.velocity_m_s[2])),
            ("equivalent_diameter_m".into(), col(|x| x.equivalent_diameter_m)),
        ];
        Ok((table, f.particle_fragment.clone()))
    }

    /// The broken beams (`broken_beams.csv`'s columns), in order of
    /// breaking.
    pub fn broken_beams(&self) -> Table {
        let ev = &self.run.events;
        let ends = self.run.beam_ends_by_id();
        let mids: Vec<[f64; 3]> = ev.iter().map(|e| self.run.initial_midpoint(ends[e.beam as usize])).collect();
        let f = |k: &dyn Fn(usize) -> f64| Column::F64((0..ev.len()).map(k).collect());
        vec![
            ("beam".into(), Column::U64(ev.iter().map(|e| e.beam as u64).collect())),
            ("step".into(), Column::U64(ev.iter().map(|e| e.step).collect())),
            ("time_s".into(), f(&|i| ev[i].time)),
            ("mid_x_m".into(), f(&|i| ev[i].midpoint.x)),
            ("mid_y_m".into(), f(&|i| ev[i].midpoint.y)),
            ("mid_z_m".into(), f(&|i| ev[i].midpoint.z)),
            ("initial_mid_x_m".into(), f(&|i| mids[i][0])),
            ("initial_mid_y_m".into(), f(&|i| mids[i][1])),
            ("initial_mid_z_m".into(), f(&|i| mids[i][2])),
            ("mode".into(), Column::Str(ev.iter().map(|e| e.mode.name().to_string()).collect())),
            ("energy_j".into(), f(&|i| ev[i].energy)),
        ]
    }

    /// The energy series (`energy.csv`'s columns).
    pub fn energy_series(&self) -> Table {
        let rows = &self.run.energy_series;
        let mut t: Table = vec![
            ("step".into(), Column::U64(rows.iter().map(|r| r.step).collect())),
            ("time_s".into(), Column::F64(rows.iter().map(|r| r.time_s).collect())),
        ];
        let names: Vec<&str> = energy_terms(&EnergyLedger::default()).map(|(n, _)| n).collect();
        for (k, name) in names.iter().enumerate() {
            let v = rows.iter().map(|r| energy_terms(&r.energy).nth(k).map_or(f64::NAN, |(_, x)| x)).collect();
            t.push((format!("{name}_j"), Column::F64(v)));
        }
        t.push(("total_j".into(), Column::F64(rows.iter().map(|r| r.energy.total()).collect())));
        t.push(("broken_beams".into(), Column::U64(rows.iter().map(|r| r.broken_beams).collect())));
        t.push(("plate_contacts".into(), Column::U64(rows.iter().map(|r| r.plate_contacts).collect())));
        t.push(("plate_force_n".into(), Column::F64(rows.iter().map(|r| r.plate_force_n).collect())));
        t
    }
}

// ---------------------------------------------------------------- views of a run

/// The steps to the maximum time (a progress bar's expected length), if
/// the run was asked to show progress, and whether the host's own bar
/// shows (stderr a terminal, `CI` not set).
pub fn progress(run: &ImpactRun) -> Option<(u64, bool)> {
    let c = &run.config;
    let total = (c.stop.max_time_s / run.dt_s()).ceil() as u64;
    c.progress.then(|| (total, shatter_host::progress::visible(true)))
}

/// Why the run is over, if it is.
pub fn stop_reason(run: &ImpactRun) -> Option<&'static str> {
    run.stop_reason().map(StopReason::name)
}

/// FNV-1a hash of the complete kernel state (the host's
/// `Simulation::state_hash`): equal hashes mean bit-identical runs.
pub fn state_hash(run: &ImpactRun) -> u64 {
    run.sim.state_hash()
}

/// Steps taken and simulated time \[s\].
pub fn clock(run: &ImpactRun) -> (u64, f64) {
    (run.sim.state.clock.step, run.sim.state.clock.time)
}

/// Time step \[s\], impact speed \[m/s\] and worker threads.
pub fn run_settings(run: &ImpactRun) -> (f64, f64, usize) {
    (run.dt_s(), run.config.velocity_m_s, run.config.threads)
}

/// The configuration as JSON (the checkpoint's record of it).
pub fn config_json(run: &ImpactRun) -> String {
    serde_json::to_string(&run.config).unwrap_or_default()
}

/// Positions \[m\] and velocities \[m/s\] (n x 3, row-major), radii \[m\]
/// and masses \[kg\] of the current state.
pub fn particles(run: &ImpactRun) -> (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>) {
    let ps = &run.sim.state.particles;
    let pos = ps.positions().iter().flat_map(|p| [p.x, p.y, p.z]).collect();
    let vel = (0..ps.len()).flat_map(|i| {
        let v = ps.velocity(i);
        [v.x, v.y, v.z]
    });
    (pos, vel.collect(), ps.radii().to_vec(), ps.masses().to_vec())
}

/// Each beam's broken flag and particle pair, by beam id (the specimen's
/// beam order).
pub fn beams(run: &ImpactRun) -> (Vec<bool>, Vec<u32>) {
    let beams = &run.sim.state.beams;
    let mut broken = vec![false; beams.len()];
    for k in 0..beams.len() {
        broken[beams.id(k) as usize] = beams.is_broken(k);
    }
    let ends = run.beam_ends_by_id().into_iter().flat_map(|(i, j)| [i, j]).collect();
    (broken, ends)
}

/// Beams broken so far.
pub fn broken_count(run: &ImpactRun) -> u64 {
    let beams = &run.sim.state.beams;
    (0..beams.len()).filter(|&k| beams.is_broken(k)).count() as u64
}

/// The energy ledger now: each energy term as `NAME_j` and `total_j` \[J\].
pub fn energy(run: &ImpactRun) -> Vec<(String, f64)> {
    let e = &run.sim.state.energy;
    let mut v: Vec<(String, f64)> = energy_terms(e).map(|(n, x)| (format!("{n}_j"), x)).collect();
    v.push(("total_j".into(), e.total()));
    v
}

// ---------------------------------------------------------------- sweeps

/// The arguments of `shatter sweep` (SI units).
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// `--velocities`: the CLI's text or the numbers.
    pub velocities: Velocities,
    /// `--realizations`.
    pub realizations: u32,
    /// `--seed` of realization 0.
    pub seed: u64,
    /// `--out`.
    pub out: PathBuf,
    /// `--specimen FILE`.
    pub specimen: Option<PathBuf>,
    /// `--preset`.
    pub preset: Option<String>,
    /// `--diameter` \[m\].
    pub diameter_m: Option<f64>,
    /// `--material` (recorded in the folder's `sweep.json`).
    pub material: Option<MaterialFile>,
    /// The run settings (the stop, gap, energy, threads, pictures and
    /// progress fields are read).
    pub run: ImpactOptions,
}

/// The velocities of a sweep, as Python gives them.
#[derive(Clone, Debug, PartialEq)]
pub enum Velocities {
    /// The CLI's text (`100:140:10` or `100,120`; bare numbers m/s).
    Text(String),
    /// The velocities \[m/s\].
    Numbers(Vec<f64>),
}

/// What a sweep did (the CLI's report, summed over its batches).
#[derive(Clone, Debug, Default)]
pub struct SweepOutcome {
    /// Runs asked for.
    pub total: usize,
    /// Runs found finished and not redone.
    pub skipped: usize,
    /// Runs finished now.
    pub finished: Vec<String>,
    /// Runs that failed, with the reason.
    pub failed: Vec<(String, String)>,
    /// Specimens generated now (into the specimen cache, then copied into
    /// the sweep's folder; the sweep's own, [`sweep::SweepReport`]).
    pub specimens_generated: usize,
    /// Specimens taken from the specimen cache (the CLI's and
    /// `Specimen.generate`'s).
    pub specimens_from_cache: usize,
    /// Wall time \[s\].
    pub wall_seconds: f64,
    /// Whether `stop` ended it between batches.
    pub interrupted: bool,
}

/// The runs a sweep asks for (velocities x realizations; 0 when the
/// velocities do not parse, which [`run_sweep`] reports).
pub fn sweep_size(o: &SweepOptions) -> usize {
    let n = match &o.velocities {
        Velocities::Text(text) => sweep::parse_velocities(text).map_or(0, |v| v.len()),
        Velocities::Numbers(numbers) => numbers.len(),
    };
    n * o.realizations as usize
}

/// `shatter sweep` with `o`, in batches of velocities (each batch all
/// realizations, at least as many runs as threads, so the cores stay
/// busy), each batch the CLI's [`sweep::run`] into the same folder (a
/// sweep resumes by design). `stop` is looked at between batches: the runs
/// in flight finish, the folder stays a resumable sweep.
pub fn run_sweep(o: &SweepOptions, watch: &Watch) -> Result<SweepOutcome> {
    let velocities = match &o.velocities {
        Velocities::Text(text) => sweep::parse_velocities(text),
        Velocities::Numbers(numbers) => sweep::velocity_list(numbers.clone()),
    }
    .map_err(value)?;
    if o.realizations == 0 {
        return Err(value("--realizations must be at least 1"));
    }
    let preset = parse_opt::<Preset>("preset", &o.preset)?;
    if let Some(p) = &o.specimen
        && !p.exists()
    {
        return Err(fail(Kind::NotFound, format!("cannot read {}: No such file or directory", p.display())));
    }
    let r = &o.run;
    let drop = drop_settings(r)?;
    let threads = if r.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { r.threads };
    let per_batch = threads.div_ceil(o.realizations as usize).max(1);
    let start = std::time::Instant::now();
    let mut out = SweepOutcome::default();
    let request = |velocities: &[f64]| SweepRequest {
        velocities: velocities.to_vec(),
        realizations: o.realizations,
        seed: o.seed,
        out: o.out.clone(),
        choice: SpecimenChoice { specimen: o.specimen.clone(), preset, diameter: o.diameter_m },
        material: o.material,
        drop: drop.clone(),
        threads: r.threads,
        pictures: r.pictures,
        analyze: false,
        progress: r.progress,
    };
    let to_failure = |e: String| about_path(&o.out, Kind::Value, e);
    for batch in velocities.chunks(per_batch) {
        if watch.stopped() {
            out.interrupted = true;
            break;
        }
        let rep = request(batch).plan().and_then(|p| sweep::run(&p)).map_err(to_failure)?;
        out.total += rep.total;
        out.skipped += rep.skipped;
        out.finished.extend(rep.finished);
        out.failed.extend(rep.failed);
        out.specimens_generated += rep.specimens_generated;
        out.specimens_from_cache += rep.specimens_from_cache;
        watch.step.store((out.skipped + out.finished.len() + out.failed.len()) as u64, Ordering::Relaxed);
    }
    out.wall_seconds = start.elapsed().as_secs_f64();
    Ok(out)
}

/// The settings of an analysis: `config`'s JSON text (the keys of
/// `analysis.json`'s `config`, missing keys their defaults) or the
/// defaults.
fn analysis_config(config: Option<&str>) -> Result<analysis::AnalysisConfig> {
    config.map_or_else(
        || Ok(analysis::AnalysisConfig::default()),
        |text| serde_json::from_str(text).map_err(|e| value(format!("config: {e}"))),
    )
}

/// [`analysis::analyze`] of realizations given as `realization.json`'s
/// content (an impact's result in memory, or read from its folder), with
/// the settings `config` (JSON text); `analysis.json`'s content. Nothing
/// is written.
pub fn analyze_realizations(realizations: &[String], config: Option<&str>) -> Result<String> {
    let config = analysis_config(config)?;
    let rs = realizations
        .iter()
        .enumerate()
        .map(|(i, text)| {
            serde_json::from_str(text).map_err(|e| value(format!("results[{i}]: not a realization ({e})")))
        })
        .collect::<Result<Vec<analysis::Realization>>>()?;
    let a = analysis::analyze(&rs, &config).map_err(|e| value(format!("analysis failed: {e}")))?;
    serde_json::to_string(&a).map_err(|e| fail(Kind::Runtime, e.to_string()))
}

/// Run folders, each with its `realization.json` content.
pub type RunFiles = Vec<(PathBuf, String)>;

/// The realizations of the runs under `dir` (one run's folder or a sweep's),
/// as the CLI's `shatter analyze` reads them (its skips as warnings):
/// each run's folder and its `realization.json` content.
pub fn read_runs(dir: &Path) -> Result<(RunFiles, Vec<String>)> {
    if !dir.is_dir() {
        return Err(fail(Kind::NotFound, format!("{}: no such folder", dir.display())));
    }
    let (realizations, warnings) = analysis::folder::read_runs(dir).map_err(value)?;
    let paths = analysis::folder::find_runs(dir).map_err(value)?;
    // `read_runs` skips some; pair each kept realization with its folder.
    let mut out = Vec::new();
    let mut kept = realizations.into_iter().peekable();
    for path in paths {
        let Some(next) = kept.peek() else { break };
        let text = std::fs::read_to_string(&path).map_err(|e| fail(io_kind(&e), format!("{}: {e}", path.display())))?;
        let r: analysis::Realization =
            serde_json::from_str(&text).map_err(|e| value(format!("{}: {e}", path.display())))?;
        if &r == next && !path.parent().is_some_and(|p| p.join(output::FAILURE_FILE).is_file()) {
            kept.next();
            out.push((path.parent().unwrap_or(dir).to_path_buf(), text));
        }
    }
    Ok((out, warnings))
}

/// The host's named defaults that Python's signatures and help show
/// (JSON): the drop's settings, the default velocities and the fit's
/// targets.
pub fn defaults_json() -> String {
    let d = DropSettings::default();
    let stop = shatter_host::impact::ImpactStop::default();
    let config = shatter_host::impact::ImpactConfig::default();
    serde_json::json!({
        "velocity_m_s": shatter_host::specimen::preset::DEFAULT_VELOCITY,
        "default_preset_velocity_m_s": shatter_host::specimen::preset::DEFAULT_PRESET_VELOCITY,
        "stop_rule": d.stop_rule.to_possible_value().map(|p| p.get_name().to_string()),
        "max_time_s": stop.max_time_s,
        "quiet_time_s": d.quiet_time_s,
        "settle_tolerance": d.settle_tolerance,
        "resolution_particles": d.resolution_particles,
        "gap_m": d.gap_m,
        "energy_every": d.energy_every,
        "dt_s": config.dt_s,
        "youngs_modulus_pa": shatter_host::calibration::paper::YOUNGS_MODULUS_PA,
        "poisson_ratio": shatter_host::calibration::paper::POISSON_RATIO,
        "analysis": analysis::AnalysisConfig::default(),
        "readings": shatter_host::material::Readings::default(),
    })
    .to_string()
}

/// `shatter analyze DIR [--config FILE] [--no-plots]`: `analysis.json`'s
/// content (also written, with the plots, into `dir`).
pub fn analyze(dir: &Path, config: Option<&Path>, plots: bool) -> Result<String> {
    if !dir.exists() {
        return Err(fail(Kind::NotFound, format!("{}: no such folder", dir.display())));
    }
    if let Some(c) = config
        && !c.exists()
    {
        return Err(fail(Kind::NotFound, format!("{}: no such file", c.display())));
    }
    let config = config.map_or_else(|| Ok(analysis::AnalysisConfig::default()), analysis::AnalysisConfig::load);
    let plan = analysis::folder::FolderPlan {
        dir: dir.to_path_buf(),
        config: config.map_err(|e| fail(Kind::Value, e))?,
        out: None,
        plots,
    };
    let (a, _) = analysis::folder::run(&plan).map_err(|e| fail(Kind::Value, e))?;
    serde_json::to_string(&a).map_err(|e| fail(Kind::Runtime, e.to_string()))
}
