//! The arguments of `shatter sweep` and the function that runs them.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use shatter_kernel::{Executor, Serial};

use super::plan::{self, Manifest, RunKey, SpecimenSource};
use super::{FAILED_DIR, PARTIAL_DIR, SPECIMEN_DIR};
use crate::analysis::cli::AnalyzeArgs;
use crate::impact::cli::{DEFAULT_VELOCITY, Preset, RunArgs, finish_observed, sphere_params};
use crate::impact::observe::NoObserver;
use crate::impact::{ImpactConfig, ImpactRun, ImpactSpecimen, output};
use crate::parallel::Rayon;
use crate::specimen::{self, NoProgress, Specimen, SpecimenParams};
use crate::units;

/// `shatter sweep`: every (velocity, realization) pair, in parallel.
#[derive(Clone, Debug, PartialEq, clap::Args)]
pub struct SweepArgs {
    /// Impact speeds: `START:STOP:STEP` (STOP included) or a list, e.g.
    /// `100:150:5`, `100,120,140`, `100m/s:150m/s:10m/s`.
    #[arg(long, value_name = "SPEEDS", allow_hyphen_values = true)]
    pub velocities: String,
    /// Realizations per velocity; realization r has its own specimen and
    /// thresholds, drawn with seed `--seed + r`, the same at every velocity.
    #[arg(long, value_name = "N", default_value_t = 1)]
    pub realizations: u32,
    /// Seed of realization 0.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// The sweep folder: one subfolder per finished run, `sweep.json`,
    /// the specimens, and the analysis.
    #[arg(long, value_name = "DIR", default_value = "sweep")]
    pub out: PathBuf,
    /// One specimen file for all realizations (each redraws the thresholds
    /// with its seed); default: a specimen generated per realization.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["preset", "diameter"])]
    pub specimen: Option<PathBuf>,
    /// The built-in specimen recipe: `default` (8 mm) or `paper` (16 mm).
    #[arg(long, value_enum)]
    pub preset: Option<Preset>,
    /// Diameter of the generated spheres, e.g. `12mm`.
    #[arg(long, value_name = "LENGTH", value_parser = units::positive_length)]
    pub diameter: Option<f64>,
    /// How each run is set up, stopped and recorded.
    #[command(flatten)]
    pub run: RunArgs,
    /// Worker threads for the whole sweep (0: one per core). Runs go in
    /// parallel, one thread each while there are more runs than threads.
    #[arg(long, default_value_t = 0)]
    pub threads: usize,
    /// Draw each run's pictures (off by default: a sweep's many runs are
    /// read through `shatter analyze`).
    #[arg(long)]
    pub pictures: bool,
    /// Do not run `shatter analyze` on the folder at the end.
    #[arg(long)]
    pub no_analyze: bool,
    /// No progress bar.
    #[arg(long)]
    pub quiet: bool,
    /// The Rerun options (`--spawn`, `--connect`, `--save FILE.rrd`) for
    /// one run of the sweep, chosen by `--viz-run`.
    #[cfg(feature = "viz")]
    #[command(flatten)]
    pub viz: crate::impact::viz::VizArgs,
    /// With a Rerun option: the run to stream, by its folder name (e.g.
    /// `v0120.000-r0003`); default: the first run still to do.
    #[cfg(feature = "viz")]
    #[arg(long, value_name = "NAME")]
    pub viz_run: Option<String>,
}

/// What a sweep did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SweepReport {
    /// Runs the sweep asks for.
    pub total: usize,
    /// Runs found finished and not redone.
    pub skipped: usize,
    /// Runs finished now, with their folder names.
    pub finished: Vec<String>,
    /// Runs that failed, with the one-line reason.
    pub failed: Vec<(String, String)>,
    /// Specimens generated now.
    pub specimens_generated: usize,
    /// The analysis table, if the analysis ran.
    pub analysis: Option<String>,
    /// Wall time \[s\].
    pub wall_seconds: f64,
}

impl SweepReport {
    /// A short text report.
    pub fn table(&self) -> String {
        let mut s = format!(
            "sweep: {} runs: {} finished now, {} already done, {} failed ({} specimens generated) in {:.1} s\n",
            self.total,
            self.finished.len(),
            self.skipped,
            self.failed.len(),
            self.specimens_generated,
            self.wall_seconds
        );
        for (name, e) in &self.failed {
            s.push_str(&format!("  failed {name}: {e}\n"));
        }
        if let Some(a) = &self.analysis {
            s.push_str(a);
        }
        s
    }
}

impl SweepArgs {
    /// The manifest these arguments bind the folder to.
    pub fn manifest(&self) -> Result<Manifest, String> {
        let specimen = match &self.specimen {
            Some(path) => {
                let bytes = std::fs::read(path).map_err(|e| format!("cannot read {}: {e}", path.display()))?;
                SpecimenSource::File { content_hash: plan::fnv1a(&bytes) }
            }
            None => SpecimenSource::Generated { params: Box::new(self.recipe()) },
        };
        let c = self.run.apply(ImpactConfig::default());
        let m = Manifest {
            format: plan::MANIFEST_FORMAT,
            specimen,
            first_seed: self.seed,
            gap_m: c.gap_m,
            stop: c.stop,
            dt_s: c.dt_s,
            energy_every: c.energy_every,
        };
        // The same checks as a single impact, before any time is spent.
        self.config(&m, DEFAULT_VELOCITY, PathBuf::new(), 1).validate().map_err(|e| e.to_string())?;
        Ok(m)
    }

    /// The generation recipe (seed 0: each realization sets its own).
    fn recipe(&self) -> SpecimenParams {
        let params = match self.diameter {
            Some(d) => sphere_params(d),
            None => self.preset.unwrap_or_default().params(),
        };
        SpecimenParams { seed: 0, ..params }
    }

    fn config(&self, m: &Manifest, velocity: f64, out_dir: PathBuf, threads: usize) -> ImpactConfig {
        ImpactConfig {
            velocity_m_s: velocity,
            gap_m: m.gap_m,
            stop: m.stop,
            dt_s: m.dt_s,
            energy_every: m.energy_every,
            checkpoint_every: None,
            threads,
            pictures: self.pictures,
            progress: false,
            out_dir,
            preset: (self.specimen.is_none() && self.diameter.is_none()).then(|| self.preset.unwrap_or_default()),
        }
    }
}

/// The folder of finished run `key`.
pub fn run_dir(dir: &Path, key: &RunKey) -> PathBuf {
    dir.join(key.name())
}

/// Whether run `key` has finished: its folder holds a summary (the last
/// file a run writes, and the folder appears only by a rename once the run
/// is complete).
pub fn is_finished(dir: &Path, key: &RunKey) -> bool {
    run_dir(dir, key).join("summary.json").is_file()
}

/// The specimen file of realization `r`.
fn specimen_path(dir: &Path, r: u32) -> PathBuf {
    dir.join(SPECIMEN_DIR).join(format!("r{r:04}.{}", specimen::file::EXTENSION))
}

/// Runs `shatter sweep` with `args`.
pub fn run(args: &SweepArgs) -> Result<SweepReport, String> {
    let start = Instant::now();
    let velocities = plan::parse_velocities(&args.velocities)?;
    if args.realizations == 0 {
        return Err("--realizations must be at least 1".into());
    }
    let manifest = args.manifest()?;
    let dir = &args.out;
    output::prepare_dir(dir).map_err(|e| e.to_string())?;
    plan::bind(dir, &manifest)?;
    // Runs killed in flight left only partial folders: start them afresh.
    let partial = dir.join(PARTIAL_DIR);
    if partial.exists() {
        std::fs::remove_dir_all(&partial).map_err(|e| format!("{}: {e}", partial.display()))?;
    }
    for sub in [&partial, &dir.join(SPECIMEN_DIR)] {
        std::fs::create_dir_all(sub).map_err(|e| format!("{}: {e}", sub.display()))?;
    }

    let keys: Vec<RunKey> = velocities
        .iter()
        .flat_map(|&v| (0..args.realizations).map(move |r| RunKey { velocity_m_s: v, realization: r }))
        .collect();
    let pending: Vec<RunKey> = keys.iter().copied().filter(|k| !is_finished(dir, k)).collect();
    let mut report = SweepReport { total: keys.len(), skipped: keys.len() - pending.len(), ..Default::default() };

    let threads =
        if args.threads == 0 { std::thread::available_parallelism().map_or(1, |n| n.get()) } else { args.threads };
    // A one-off file specimen is read once; generated ones are made (in
    // parallel, one thread each) before the runs that need them.
    let file_specimen = match &args.specimen {
        Some(path) => Some(Specimen::load(path).map_err(|e| e.to_string())?),
        None => None,
    };
    let mut needed: Vec<u32> = pending.iter().map(|k| k.realization).collect();
    needed.sort_unstable();
    needed.dedup();
    let missing: Vec<u32> = match &manifest.specimen {
        SpecimenSource::Generated { .. } => {
            needed.iter().copied().filter(|&r| Specimen::load(&specimen_path(dir, r)).is_err()).collect()
        }
        SpecimenSource::File { .. } => Vec::new(),
    };

    let bar = progress_bar(!args.quiet, (missing.len() + pending.len()) as u64);
    let jobs = threads.min(pending.len().max(missing.len())).max(1);
    let pool = Rayon::new(jobs).map_err(|e| format!("cannot start {jobs} threads: {e}"))?;
    let generated = pool.install(|| {
        missing
            .par_iter()
            .with_max_len(1)
            .map(|&r| {
                let out = generate(&manifest, dir, r);
                bar.inc(1);
                out
            })
            .collect::<Vec<_>>()
    });
    for result in generated {
        result?;
        report.specimens_generated += 1;
    }

    #[cfg(feature = "viz")]
    let streamed = Mutex::new(open_stream(args, &pending)?);
    #[cfg(not(feature = "viz"))]
    let streamed = Mutex::new(None::<(String, ())>);
    // Threads left over when there are fewer runs than threads go to the
    // runs themselves; the results do not depend on it.
    let per_run = (threads / pending.len().max(1)).max(1);
    let failed = Mutex::new(Vec::new());
    let finished = Mutex::new(Vec::new());
    pool.install(|| {
        pending.par_iter().with_max_len(1).for_each(|key| {
            let name = key.name();
            let stream = {
                let mut s = streamed.lock().expect("no panics while held");
                if s.as_ref().is_some_and(|(n, _)| *n == name) { s.take().map(|(_, st)| st) } else { None }
            };
            match run_one(args, &manifest, dir, key, file_specimen.as_ref(), per_run, stream) {
                Ok(()) => finished.lock().expect("no panics while held").push(name),
                Err(e) => failed.lock().expect("no panics while held").push((name, e)),
            }
            bar.inc(1);
        })
    });
    bar.finish_and_clear();
    // Only when empty: nothing is in flight any more.
    let _ = std::fs::remove_dir(&partial);
    report.finished = finished.into_inner().unwrap_or_default();
    report.finished.sort();
    report.failed = failed.into_inner().unwrap_or_default();
    report.failed.sort();
    if !args.no_analyze && report.skipped + report.finished.len() > 0 {
        let a = AnalyzeArgs { dir: dir.clone(), config: None, out: None, no_plots: false };
        let (analysis, _) = crate::analysis::cli::run(&a).map_err(|e| format!("analysis: {e}"))?;
        report.analysis = Some(crate::analysis::cli::table(&analysis));
    }
    report.wall_seconds = start.elapsed().as_secs_f64();
    Ok(report)
}

fn progress_bar(wanted: bool, total: u64) -> ProgressBar {
    let show = wanted && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none();
    let bar = if show { ProgressBar::new(total) } else { ProgressBar::hidden() };
    if let Ok(style) =
        ProgressStyle::with_template("{bar:30} {pos}/{len} specimens and runs [{elapsed_precise}, eta {eta}]")
    {
        bar.set_style(style);
    }
    bar
}

/// Generates realization `r`'s specimen into the sweep's specimen folder
/// (written to a temporary name, then renamed).
fn generate(m: &Manifest, dir: &Path, r: u32) -> Result<(), String> {
    let SpecimenSource::Generated { params } = &m.specimen else {
        return Ok(());
    };
    let params = SpecimenParams { seed: m.seed(r), ..**params };
    let s = specimen::generate_with(&params, &Serial, &mut NoProgress)
        .map_err(|e| format!("specimen of realization {r}: {e}"))?;
    let path = specimen_path(dir, r);
    let tmp = dir.join(PARTIAL_DIR).join(format!("specimen-r{r:04}.tmp"));
    s.save(&tmp).map_err(|e| e.to_string())?;
    std::fs::rename(&tmp, &path).map_err(|e| format!("{}: {e}", path.display()))
}

/// Runs one impact in a partial folder and renames it into place when all
/// its files are written.
fn run_one(
    args: &SweepArgs,
    m: &Manifest,
    dir: &Path,
    key: &RunKey,
    file_specimen: Option<&Specimen>,
    threads: usize,
    stream: Option<Stream>,
) -> Result<(), String> {
    let seed = m.seed(key.realization);
    let specimen = match file_specimen {
        Some(s) => {
            let mut s = s.clone();
            let t = s.params.thresholds;
            s.redraw_thresholds(seed, t);
            ImpactSpecimen::from_specimen(&s)
        }
        None => ImpactSpecimen::from_specimen(
            &Specimen::load(&specimen_path(dir, key.realization)).map_err(|e| e.to_string())?,
        ),
    };
    let partial = dir.join(PARTIAL_DIR).join(key.name());
    output::prepare_dir(&partial).map_err(|e| e.to_string())?;
    let config = args.config(m, key.velocity_m_s, partial.clone(), threads);
    let result = if threads > 1 {
        let exec = Rayon::new(threads).map_err(|e| format!("cannot start {threads} threads: {e}"))?;
        impact(config, &specimen, &exec, args, stream)
    } else {
        impact(config, &specimen, &Serial, args, stream)
    };
    if let Err(e) = result {
        // What a failed run recorded goes to `.failed/<name>/` (replaced
        // when it fails again); the run itself stays to do.
        let failed = dir.join(FAILED_DIR).join(key.name());
        let _ = std::fs::remove_dir_all(&failed);
        let _ = std::fs::create_dir_all(dir.join(FAILED_DIR));
        let _ = std::fs::rename(&partial, &failed);
        return Err(e);
    }
    let target = run_dir(dir, key);
    std::fs::rename(&partial, &target).map_err(|e| format!("{}: {e}", target.display()))
}

/// An open Rerun recording for one run.
#[cfg(feature = "viz")]
type Stream = (shatter_viz::rerun::RecordingStream, shatter_viz::rerun::clap::ServeGuard);
#[cfg(not(feature = "viz"))]
type Stream = ();

/// The recording of `--viz-run` (or of the first run to do) when a Rerun
/// option is given, opened before any run starts.
#[cfg(feature = "viz")]
fn open_stream(args: &SweepArgs, pending: &[RunKey]) -> Result<Option<(String, Stream)>, String> {
    let Some(stream) = args.viz.open().map_err(|e| e.to_string())? else {
        return Ok(None);
    };
    let name = match &args.viz_run {
        Some(n) if pending.iter().any(|k| k.name() == *n) => n.clone(),
        Some(n) => return Err(format!("--viz-run {n}: no such run left to do in this sweep")),
        None => match pending.first() {
            Some(k) => k.name(),
            None => return Ok(None),
        },
    };
    Ok(Some((name, stream)))
}

fn impact<E: Executor + Sync>(
    config: ImpactConfig,
    s: &ImpactSpecimen,
    exec: &E,
    args: &SweepArgs,
    stream: Option<Stream>,
) -> Result<(), String> {
    let mut run = ImpactRun::new(config, s, exec).map_err(|e| e.to_string())?;
    #[cfg(feature = "viz")]
    if let Some(stream) = stream {
        let mut observer =
            crate::impact::viz::RerunObserver::new(stream, &args.viz, &run).map_err(|e| e.to_string())?;
        finish_observed(&mut run, exec, &mut observer).map_err(|e| e.to_string())?;
        return observer.into_result().map_err(|e| e.to_string());
    }
    let _ = (args, stream);
    finish_observed(&mut run, exec, &mut NoObserver).map(|_| ()).map_err(|e| e.to_string())
}
