//! The analysis of a folder: reads the runs in it (a single run written
//! by `shatter impact`, or a folder of such runs, one per subfolder), runs
//! [`analyze`] over them and writes `analysis.json` and the plots of
//! [`plots::write_plots`] next to them ([`run`]; `shatter analyze` is
//! `crate::cli::analyze`).

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use super::plots::{self, PlotFormat};
use super::{Analysis, AnalysisConfig, Realization, analyze};

/// The file each run leaves for the analysis.
pub const REALIZATION_FILE: &str = "realization.json";

/// The file a failed run leaves (`crate::impact::output::FAILURE_FILE`).
const FAILURE_FILE: &str = "failure.json";

/// Runs closer in velocity than this, of one seed, are one run \[m/s\]
/// (the sweep's resolution, `crate::sweep::plan::VELOCITY_RESOLUTION`).
const SAME_VELOCITY_M_S: f64 = 1e-6;

/// What [`run`] analyses and where it writes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FolderPlan {
    /// A run folder or a folder of run folders.
    pub dir: PathBuf,
    /// The analysis settings.
    pub config: AnalysisConfig,
    /// Where `analysis.json` and the plots go (`None`: `dir`).
    pub out: Option<PathBuf>,
    /// Whether to draw the plots.
    pub plots: bool,
}

/// The realization files under `dir`: its own, or those of its subfolders
/// in name order.
pub fn find_runs(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let own = dir.join(REALIZATION_FILE);
    if own.is_file() {
        return Ok(vec![own]);
    }
    let entries = std::fs::read_dir(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    let mut runs: Vec<PathBuf> =
        entries.filter_map(|e| e.ok()).map(|e| e.path().join(REALIZATION_FILE)).filter(|p| p.is_file()).collect();
    runs.sort();
    if runs.is_empty() {
        return Err(format!("{}: no run found (no {REALIZATION_FILE} in it or its subfolders)", dir.display()));
    }
    Ok(runs)
}

/// The realizations of the runs under `dir` ([`find_runs`]), each run
/// once: a run folder holding a `failure.json` (a failed rerun of an older
/// version beside an old run's files) is skipped, and a run seen twice (the
/// same velocity, to 1e-6 m/s, the same seed and the same fragments: a run
/// folder copied inside a sweep) is counted once. Runs of one velocity and
/// seed with other results (other specimens or materials) are all kept.
/// Each skip is a warning, returned beside the realizations.
pub fn read_runs(dir: &Path) -> Result<(Vec<Realization>, Vec<String>), String> {
    let mut realizations: Vec<Realization> = Vec::new();
    let mut seen: HashMap<(u64, i64), Vec<(usize, PathBuf)>> = HashMap::new();
    let mut warnings = Vec::new();
    for path in find_runs(dir)? {
        let folder = path.parent().unwrap_or(dir);
        if folder.join(FAILURE_FILE).is_file() {
            warnings.push(format!("{}: skipped, it holds a failure.json (a failed run)", folder.display()));
            continue;
        }
        let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        let r: Realization = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))?;
        if let Some(seed) = r.seed {
            let key = (seed, (r.velocity_m_s / SAME_VELOCITY_M_S).round() as i64);
            let twins = seen.entry(key).or_default();
            if let Some((_, first)) = twins.iter().find(|(k, _)| realizations[*k] == r) {
                warnings.push(format!(
                    "{}: skipped, the same run (velocity {} m/s, seed {seed}, the same fragments) as {}",
                    path.display(),
                    r.velocity_m_s,
                    first.display()
                ));
                continue;
            }
            twins.push((realizations.len(), path));
        }
        realizations.push(r);
    }
    Ok((realizations, warnings))
}

/// Analyses the runs of `plan.dir` ([`read_runs`], its warnings on
/// stderr): returns the analysis and the files written.
pub fn run(plan: &FolderPlan) -> Result<(Analysis, Vec<PathBuf>), String> {
    let cfg = &plan.config;
    let (realizations, warnings) = read_runs(&plan.dir)?;
    for w in warnings {
        eprintln!("warning: {w}");
    }
    let analysis = analyze(&realizations, cfg).map_err(|e| format!("analysis failed: {e}"))?;
    let out = plan.out.clone().unwrap_or_else(|| plan.dir.clone());
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let json = serde_json::to_string_pretty(&analysis).map_err(|e| format!("analysis.json: {e}"))?;
    let target = out.join("analysis.json");
    crate::files::write_atomic(&target, json.as_bytes()).map_err(|e| format!("{}: {e}", target.display()))?;
    let mut files = vec![target];
    if plan.plots {
        files.extend(
            plots::write_plots(&analysis, &out, &[PlotFormat::Png, PlotFormat::Svg])
                .map_err(|e| format!("plots: {e}"))?,
        );
        let run_dirs: Vec<PathBuf> =
            find_runs(&plan.dir)?.iter().map(|r| r.parent().unwrap_or(&plan.dir).to_path_buf()).collect();
        let montage = super::montage::write_montage(&run_dirs, &out);
        files.extend(montage.map_err(|e| format!("crack-pattern montage: {e}"))?);
    }
    Ok((analysis, files))
}

/// A short table of an analysis: a row per velocity (means over its
/// realizations), then a row per realization.
pub fn table(a: &Analysis) -> String {
    let mut s = String::new();
    let large = format!("> {}%", a.config.large_fragment_mass_fraction * 100.0);
    let _ = writeln!(s, "runs               {}", a.realizations);
    let _ = writeln!(
        s,
        "velocity [m/s]  runs  fragments  M_max/M   M_2nd/M   M2/M1      tau_LS  tau_MLE  singles/M  {large:>6}"
    );
    for (l, v) in a.largest_masses.iter().zip(&a.velocities) {
        let tau = |t: Option<f64>| t.map_or("-".to_string(), |t| format!("{t:.3}"));
        let _ = writeln!(
            s,
            "{:>14.2} {:>5} {:>10.1} {:>9.4} {:>9.4} {:>10.3e} {:>7} {:>8} {:>10.4} {:>6.2}",
            l.velocity_m_s,
            l.realizations,
            l.fragments.mean,
            l.largest_mass_fraction.mean,
            l.second_largest_mass_fraction.mean,
            l.mean_fragment_mass_m2_m1.mean,
            tau(v.power_law.tau_least_squares),
            tau(v.power_law.tau_mle),
            l.single_particle_mass_fraction.mean,
            l.large_fragments.mean,
        );
    }
    let vth = a.transition.transition_velocity_m_s.map_or("not found".to_string(), |v| format!("{v:.2} m/s"));
    let _ = writeln!(s, "transition         {vth} ({})", a.transition.estimator);
    if a.per_realization.len() > a.largest_masses.len() {
        let _ = writeln!(s, "velocity [m/s]  seed  fragments  M_max/M   M_2nd/M   singles/M  {large:>6}");
        for r in &a.per_realization {
            let seed = r.seed.map_or("-".to_string(), |x| x.to_string());
            let _ = writeln!(
                s,
                "{:>14.2} {:>5} {:>10} {:>9.4} {:>9.4} {:>10.4} {:>6}",
                r.velocity_m_s,
                seed,
                r.moments.fragments,
                r.moments.largest_mass_fraction,
                r.moments.second_largest_mass_fraction,
                r.classes.single_particle_mass_fraction,
                r.classes.large_fragments,
            );
        }
    }
    s
}
