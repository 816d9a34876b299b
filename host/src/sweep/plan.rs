//! What a sweep runs: the velocities, the realizations and their seeds,
//! the folder name of each run, and the manifest (`sweep.json`) that ties
//! a sweep folder to one set of settings.

use std::collections::HashSet;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::impact::ImpactStop;
use crate::material::readings::lift_nested_bond;
use crate::material::{MaterialFile, Readings};
use crate::specimen::Preset;
use crate::specimen::SpecimenParams;
use crate::units;

/// Runs are told apart by velocity to this resolution \[m/s\]; velocities
/// closer than this are one velocity.
pub const VELOCITY_RESOLUTION: f64 = 1e-6;

/// The velocities of `--velocities` \[m/s\]: `START:STOP:STEP` (STOP
/// included when it lies on the grid, to [`VELOCITY_RESOLUTION`]), or a
/// comma-separated list; every number may carry a unit (`100m/s`, `0.1km/s`;
/// bare numbers are m/s). They come back ascending, without repeats.
pub fn parse_velocities(text: &str) -> Result<Vec<f64>, String> {
    let speed = |s: &str| -> Result<f64, String> {
        let s = s.trim();
        // Bare numbers are m/s, as in `100:150:5`.
        let v = match s.parse::<f64>() {
            Ok(v) => v,
            Err(_) => units::speed(s).map_err(|e| format!("--velocities: {e}"))?,
        };
        if !v.is_finite() {
            return Err(format!("--velocities: a velocity must be finite, got `{s}`"));
        }
        if v > 0.0 { Ok(v) } else { Err(format!("--velocities: a velocity must be positive, got {v} m/s")) }
    };
    let vs = if text.contains(':') {
        let parts: Vec<&str> = text.split(':').collect();
        let [start, stop, step] = parts[..] else {
            return Err(format!("--velocities `{text}`: a range is START:STOP:STEP, e.g. 100:150:5"));
        };
        let (start, stop) = (speed(start)?, speed(stop)?);
        let step = speed(step).map_err(|_| {
            format!("--velocities `{text}`: the STEP (`{}`) must be a positive, finite speed", step.trim())
        })?;
        if stop < start {
            return Err(format!("--velocities `{text}`: STOP ({stop} m/s) is below START ({start} m/s)"));
        }
        let n = ((stop - start) / step + VELOCITY_RESOLUTION / step).floor() as u64;
        if n > 100_000 {
            return Err(format!("--velocities `{text}`: {n} velocities is too many"));
        }
        // From the index, not by accumulation: 100:150:5 gives 150 exactly.
        (0..=n).map(|k| start + k as f64 * step).collect::<Vec<_>>()
    } else {
        text.split(',').map(speed).collect::<Result<Vec<_>, _>>()?
    };
    velocity_list(vs)
}

/// The velocities of a sweep from numbers \[m/s\] (the Python package's
/// list): each finite and positive, sorted, repeats (closer than
/// [`VELOCITY_RESOLUTION`]) dropped, at least one.
pub fn velocity_list(mut vs: Vec<f64>) -> Result<Vec<f64>, String> {
    if let Some(v) = vs.iter().find(|v| !(v.is_finite() && **v > 0.0)) {
        return Err(format!("--velocities: a velocity must be finite and positive, got {v} m/s"));
    }
    vs.sort_by(f64::total_cmp);
    vs.dedup_by(|a, b| (*a - *b).abs() < VELOCITY_RESOLUTION);
    if vs.is_empty() {
        return Err("--velocities: no velocity given".into());
    }
    Ok(vs)
}

/// One run of a sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunKey {
    /// Impact speed \[m/s\].
    pub velocity_m_s: f64,
    /// Realization index, from 0.
    pub realization: u32,
}

impl RunKey {
    /// The run's folder name, e.g. `v0120.000-r0003`: fixed width, so the
    /// folders sort by velocity, then realization.
    pub fn name(&self) -> String {
        format!("v{:08.3}-r{:04}", self.velocity_m_s, self.realization)
    }
}

/// Where the realizations' specimens come from.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum SpecimenSource {
    /// Generated afresh for each realization by the recipe of `params`
    /// (docs/model.md, "Specimen"), with the realization's seed in place of
    /// `params.seed`: every realization has its own packing, lattice and
    /// thresholds.
    Generated {
        /// The recipe (its `seed` is not used).
        params: Box<SpecimenParams>,
    },
    /// One specimen file; each realization redraws the thresholds with its
    /// seed (same packing, own thresholds).
    File {
        /// FNV-1a hash of its bytes: the same content resumes the sweep
        /// wherever the file lies, a changed file is refused.
        content_hash: u64,
    },
}

/// The settings a sweep folder is bound to (`sweep.json`). A sweep may be
/// resumed or extended (more velocities or realizations) only with the same
/// manifest: everything here decides the result of a run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Manifest {
    /// Manifest format version.
    pub format: u32,
    /// The specimens.
    pub specimen: SpecimenSource,
    /// Seed of realization 0; realization r uses `first_seed + r`.
    pub first_seed: u64,
    /// Gap between plate and specimen at the start \[m\].
    pub gap_m: f64,
    /// The stopping rule, its quiet time and the maximum time.
    pub stop: ImpactStop,
    /// Time step \[s\].
    pub dt_s: f64,
    /// Energy series interval \[steps\].
    pub energy_every: u64,
    /// The material given with `--material` (for a generated specimen it is
    /// also in the recipe).
    #[serde(default)]
    pub material: Option<MaterialFile>,
    /// The readings of every run (older manifests: their contact readings,
    /// nested or not, and the material file's breaking rule, else the
    /// defaults; [`Manifest::upgrade`]).
    #[serde(flatten)]
    pub readings: Readings,
}

/// The manifest format written by this version.
pub const MANIFEST_FORMAT: u32 = 2;

impl Manifest {
    /// A manifest of before the readings were one struct, as this version
    /// reads it: the bond readings out of their `bond` object, and the
    /// breaking rule and angle (then the material file's, not the
    /// manifest's) from its material.
    pub fn upgrade(value: &mut serde_json::Value) {
        lift_nested_bond(value);
        let Some(object) = value.as_object_mut() else { return };
        let material = object.get("material").and_then(|m| m.as_object()).cloned().unwrap_or_default();
        for key in ["breaking_rule", "angle_rule"] {
            if let (false, Some(v)) = (object.contains_key(key), material.get(key)) {
                object.insert(key.to_owned(), v.clone());
            }
        }
    }

    /// The seed of realization `r`.
    pub fn seed(&self, r: u32) -> u64 {
        self.first_seed.wrapping_add(r as u64)
    }
}

/// Binds `dir` to `manifest`: writes `sweep.json` in a new sweep folder, or
/// checks that an existing one holds the same settings.
pub fn bind(dir: &Path, manifest: &Manifest) -> Result<(), String> {
    match read_json::<Manifest>(dir, super::MANIFEST_FILE, "sweep manifest", Some(Manifest::upgrade))? {
        Some(old) if &old != manifest => Err(format!(
            "{} holds a sweep with other settings ({}); use another --out or the same settings",
            dir.display(),
            difference(&old, manifest)
        )),
        Some(_) => Ok(()),
        None => write_json(dir, super::MANIFEST_FILE, manifest),
    }
}

/// Reads `dir/file`, a `what` of this version (or of an older one that
/// `upgrade` turns into this version's); `None` when it is not there.
fn read_json<T: serde::de::DeserializeOwned>(
    dir: &Path,
    file: &str,
    what: &str,
    upgrade: Option<fn(&mut serde_json::Value)>,
) -> Result<Option<T>, String> {
    let path = dir.join(file);
    let parse = |text: &str| match upgrade {
        None => serde_json::from_str(text),
        Some(upgrade) => serde_json::from_str(text).and_then(|mut v| {
            upgrade(&mut v);
            serde_json::from_value(v)
        }),
    };
    match std::fs::read_to_string(&path) {
        Ok(text) => {
            parse(&text).map(Some).map_err(|e| format!("{}: not a {what} of this version ({e})", path.display()))
        }
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(format!("{}: {e}", path.display())),
    }
}

/// Writes `value` to `dir/file` (pretty JSON, through a rename).
fn write_json<T: Serialize>(dir: &Path, file: &str, value: &T) -> Result<(), String> {
    let mut bytes = serde_json::to_vec_pretty(value).map_err(|e| format!("{file}: {e}"))?;
    bytes.push(b'\n');
    let path = dir.join(file);
    crate::files::write_atomic(&path, &bytes).map_err(|e| format!("{}: {e}", path.display()))
}

/// The tasks of a sweep folder (`plan.json`) and what a task needs besides
/// the manifest to run by itself (`shatter sweep run-task DIR --index I`).
/// Task `i` is `tasks[i]`: a sweep that is extended appends its new runs,
/// so an index names the same run for the life of the folder (a Slurm
/// array written earlier stays valid).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Plan {
    /// Plan format version.
    pub format: u32,
    /// Every run asked for so far, in the order first asked.
    pub tasks: Vec<RunKey>,
    /// The specimen file of a [`SpecimenSource::File`] sweep, absolute (a
    /// task may run in another working directory, on another machine
    /// sharing the file system); checked against the manifest's hash.
    pub specimen_file: Option<PathBuf>,
    /// The preset each run's summary names (none for `--diameter` or
    /// `--specimen`).
    pub preset: Option<Preset>,
    /// Whether each run draws its pictures.
    pub pictures: bool,
}

/// The plan format written by this version.
pub const PLAN_FORMAT: u32 = 1;

impl Plan {
    /// Reads `DIR/plan.json`.
    pub fn load(dir: &Path) -> Result<Plan, String> {
        read_json(dir, super::PLAN_FILE, "sweep plan", None)?.ok_or_else(|| {
            format!(
                "{} has no {} (not a sweep folder, or one from before plans: the same `shatter sweep` command \
                 with --slurm writes it)",
                dir.display(),
                super::PLAN_FILE
            )
        })
    }

    /// Merges `self.tasks` into the plan of `dir` (appending the runs it
    /// does not hold yet, by folder name) with `self`'s settings, and
    /// writes it; returns the merged plan.
    pub fn merge_into(mut self, dir: &Path) -> Result<Plan, String> {
        let keys = std::mem::take(&mut self.tasks);
        if let Some(old) = read_json::<Plan>(dir, super::PLAN_FILE, "sweep plan", None)? {
            self.tasks = old.tasks;
        }
        self.append_new(keys);
        write_json(dir, super::PLAN_FILE, &self)?;
        Ok(self)
    }

    /// Appends the runs of `keys` that the plan does not hold yet (by
    /// folder name), in order; returns how many it appended. Linear in the
    /// runs: the names held are looked up in a hash set (a scan of the
    /// tasks for each key took 6 s for 4,001 velocities).
    pub fn append_new(&mut self, keys: impl IntoIterator<Item = RunKey>) -> usize {
        let mut held: HashSet<String> = self.tasks.iter().map(RunKey::name).collect();
        let before = self.tasks.len();
        for k in keys {
            if held.insert(k.name()) {
                self.tasks.push(k);
            }
        }
        self.tasks.len() - before
    }

    /// Task `index`, or a one-line error.
    pub fn task(&self, index: usize) -> Result<RunKey, String> {
        self.tasks.get(index).copied().ok_or_else(|| {
            format!(
                "task {index}: no such task (the plan has {} tasks, 0 to {})",
                self.tasks.len(),
                self.tasks.len().saturating_sub(1)
            )
        })
    }
}

/// Reads the manifest of the sweep folder `dir`.
pub fn load_manifest(dir: &Path) -> Result<Manifest, String> {
    read_json(dir, super::MANIFEST_FILE, "sweep manifest", Some(Manifest::upgrade))?
        .ok_or_else(|| format!("{} is not a sweep folder (no {})", dir.display(), super::MANIFEST_FILE))
}

/// The first setting in which `a` and `b` differ, for the error message.
fn difference(a: &Manifest, b: &Manifest) -> &'static str {
    if a.format != b.format {
        "manifest format"
    } else if a.specimen != b.specimen {
        "specimen"
    } else if a.first_seed != b.first_seed {
        "seed"
    } else if a.gap_m != b.gap_m {
        "gap"
    } else if a.stop != b.stop {
        "stopping rule"
    } else if a.material != b.material {
        "material"
    } else if a.readings != b.readings {
        "readings"
    } else if a.dt_s != b.dt_s {
        "time step"
    } else {
        "energy interval"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_include_their_end_and_lists_sort() {
        let v = parse_velocities("100:150:5").unwrap();
        assert_eq!(v.len(), 11);
        assert_eq!((v[0], v[10]), (100.0, 150.0));
        assert_eq!(parse_velocities("100m/s:0.11km/s:5m/s").unwrap(), vec![100.0, 105.0, 110.0]);
        assert_eq!(parse_velocities("130,110,120,110").unwrap(), vec![110.0, 120.0, 130.0]);
        assert_eq!(parse_velocities("100:102:5").unwrap(), vec![100.0]);
        assert_eq!(parse_velocities("0.1:0.3:0.1").unwrap().len(), 3);
    }

    #[test]
    fn bad_velocities_are_refused_with_a_reason() {
        for bad in ["", "100:150", "150:100:5", "100:150:0", "-5", "abc", "100:150:5:1", "nan"] {
            let e = parse_velocities(bad).unwrap_err();
            assert!(e.starts_with("--velocities") && !e.contains('\n'), "{bad}: {e}");
        }
    }

    /// `100:150:0` named the velocity, not the step, as wrong.
    #[test]
    fn a_zero_step_is_named_as_the_step() {
        for bad in ["100:150:0", "100:150:-5", "100:150:nan"] {
            let e = parse_velocities(bad).unwrap_err();
            assert!(e.contains("STEP"), "{bad}: {e}");
        }
    }

    /// 10,000 velocities, 3 realizations, merged into a plan that already
    /// holds half of them: every new run appended once, none twice, and
    /// the names built a number of times linear in the runs (a quadratic
    /// scan built ~n^2/2 of them).
    #[test]
    fn the_plan_merges_ten_thousand_velocities_in_linear_time() {
        let velocities = parse_velocities("100:10099:1").unwrap();
        assert_eq!(velocities.len(), 10_000);
        let keys = |vs: &[f64]| -> Vec<RunKey> {
            vs.iter().flat_map(|&v| (0..3).map(move |r| RunKey { velocity_m_s: v, realization: r })).collect()
        };
        let mut plan = Plan {
            format: PLAN_FORMAT,
            tasks: keys(&velocities[..5_000]),
            specimen_file: None,
            preset: None,
            pictures: false,
        };
        let started = std::time::Instant::now();
        let appended = plan.append_new(keys(&velocities));
        let elapsed = started.elapsed();
        assert_eq!(appended, 15_000);
        assert_eq!(plan.tasks.len(), 30_000);
        let names: HashSet<String> = plan.tasks.iter().map(RunKey::name).collect();
        assert_eq!(names.len(), 30_000, "a run appended twice");
        assert_eq!(plan.tasks[15_000], RunKey { velocity_m_s: velocities[5_000], realization: 0 });
        // Generous (the quadratic scan took minutes here): a bound that
        // does not flake under load.
        assert!(elapsed.as_secs_f64() < 10.0, "{elapsed:?}");
        eprintln!("15,000 new runs of 30,000 merged into a plan of 15,000 in {elapsed:?}");
    }

    #[test]
    fn names_sort_by_velocity_then_realization() {
        let keys = [(95.0, 3), (100.0, 0), (100.0, 12), (1000.5, 1)];
        let names: Vec<String> = keys.iter().map(|&(v, r)| RunKey { velocity_m_s: v, realization: r }.name()).collect();
        let mut sorted = names.clone();
        sorted.sort();
        assert_eq!(names, sorted);
        assert_eq!(names[1], "v0100.000-r0000");
    }
}
