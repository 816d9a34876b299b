//! A sweep as a Slurm job array: an sbatch script over the tasks still to
//! do, each array index running `shatter sweep run-task DIR --index I`
//! (see [`super::task`] for why any number of them may share the folder),
//! and a job that runs `shatter analyze DIR` after the array.
//!
//! Everything goes to `DIR/slurm/`: `array-NNN.sh`, its task list
//! `array-NNN.tasks` (line k holds the plan index of array index k, so a
//! script keeps meaning the same runs whatever is submitted later),
//! `analyze-NNN.sh`, and the jobs' output in `logs/`.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

use super::plan::Plan;
use super::task::TaskState;

/// Where the scripts and job logs go, in the sweep folder.
pub const SLURM_DIR: &str = "slurm";

/// How the array is submitted.
#[derive(Clone, Debug, Default, PartialEq, Eq, clap::Args)]
pub struct SlurmArgs {
    /// CPU cores per array task (sbatch `--cpus-per-task`; each run uses
    /// them all; default 1: the cluster runs many runs at once).
    #[arg(long, allow_hyphen_values = true, value_name = "N", value_parser = clap::value_parser!(u32).range(1..))]
    pub cpus_per_task: Option<u32>,
    /// Wall-time limit per task in Slurm's format (sbatch `--time`, e.g.
    /// `2:00:00`, `1-00:00:00`); default: the partition's.
    #[arg(long, value_name = "TIME")]
    pub time: Option<String>,
    /// Partition (sbatch `--partition`); default: the cluster's.
    #[arg(long, value_name = "NAME")]
    pub partition: Option<String>,
    /// At most this many tasks at once (the `%M` of `--array=0-N%M`).
    #[arg(long, allow_hyphen_values = true, value_name = "M", value_parser = clap::value_parser!(u32).range(1..))]
    pub max_running: Option<u32>,
    /// Submit the scripts with `sbatch` (the array, then the analysis job
    /// depending on it); without it they are only written.
    #[arg(long)]
    pub submit: bool,
}

/// What [`prepare`] wrote and, with `--submit`, submitted.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Submission {
    /// Tasks in the plan.
    pub total: usize,
    /// Plan indices of the tasks in the array.
    pub tasks: Vec<usize>,
    /// The array script, when there is anything to do.
    pub script: Option<PathBuf>,
    /// The analysis script, unless analysis is off.
    pub analyze_script: Option<PathBuf>,
    /// The array's job id, when submitted.
    pub job: Option<String>,
    /// The analysis job's id, when submitted.
    pub analyze_job: Option<String>,
}

impl Submission {
    /// A short text report.
    pub fn table(&self) -> String {
        let mut s = format!("slurm: {} tasks in the plan, {} to do\n", self.total, self.tasks.len());
        match &self.script {
            None => s.push_str("nothing to do: every task is done or running\n"),
            Some(p) => s.push_str(&format!("wrote {}\n", p.display())),
        }
        if let Some(p) = &self.analyze_script {
            s.push_str(&format!("wrote {}\n", p.display()));
        }
        match (&self.job, &self.script) {
            (Some(j), _) => s.push_str(&format!("submitted job array {j} ({} tasks)\n", self.tasks.len())),
            (None, Some(p)) => s.push_str(&format!("submit it with: sbatch {}\n", p.display())),
            (None, None) => {}
        }
        if let Some(j) = &self.analyze_job {
            s.push_str(&format!("submitted analysis job {j} (after the array succeeds)\n"));
        }
        s
    }
}

/// Checks `args` before anything is written.
fn validate(args: &SlurmArgs, dir: &Path) -> Result<(), String> {
    if let Some(t) = &args.time
        && (t.is_empty() || !t.chars().all(|c| c.is_ascii_digit() || c == ':' || c == '-'))
    {
        return Err(format!("--time `{t}`: Slurm's format is [DAYS-]HOURS:MINUTES:SECONDS or MINUTES, e.g. 2:00:00"));
    }
    if let Some(p) = &args.partition
        && (p.is_empty() || !p.chars().all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.' | ',')))
    {
        return Err(format!("--partition `{p}`: not a partition name"));
    }
    // `#SBATCH` lines are not shell: no quoting; `%` is a Slurm pattern.
    let text = dir.to_string_lossy();
    if text.chars().any(|c| c.is_whitespace() || matches!(c, '%' | '\'' | '"' | '\\')) {
        return Err(format!(
            "{}: a sweep folder for Slurm must have a path without spaces, quotes, backslashes or %",
            dir.display()
        ));
    }
    Ok(())
}

/// Quotes `s` for the shell.
fn quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Writes the array and analysis scripts for the tasks of the sweep in
/// `dir` that are still to do (neither done nor running), and submits them
/// when asked. `analyze`: whether to write (and submit) the analysis job.
pub fn prepare(dir: &Path, plan: &Plan, args: &SlurmArgs, analyze: bool) -> Result<Submission, String> {
    let dir = std::path::absolute(dir).map_err(|e| format!("{}: {e}", dir.display()))?;
    validate(args, &dir)?;
    let tasks: Vec<usize> = plan
        .tasks
        .iter()
        .enumerate()
        .filter(|(_, k)| matches!(TaskState::of(&dir, k), TaskState::ToDo | TaskState::Failed(_)))
        .map(|(i, _)| i)
        .collect();
    let mut out = Submission { total: plan.tasks.len(), tasks, ..Default::default() };
    if out.tasks.is_empty() {
        return Ok(out);
    }
    let exe = std::env::current_exe().map_err(|e| format!("cannot find the shatter binary: {e}"))?;
    let exe = quote(&exe.to_string_lossy());
    let sdir = dir.join(SLURM_DIR);
    let logs = sdir.join("logs");
    std::fs::create_dir_all(&logs).map_err(|e| format!("{}: {e}", logs.display()))?;

    // A fresh number per submission: a queued array keeps reading its own
    // task list.
    let (n, mut list) = (1..10_000)
        .find_map(|n| {
            let path = sdir.join(format!("array-{n:03}.tasks"));
            std::fs::File::create_new(&path).ok().map(|f| (n, (f, path)))
        })
        .ok_or_else(|| format!("{}: no free array number", sdir.display()))?;
    let lines: String = out.tasks.iter().map(|i| format!("{i}\n")).collect();
    list.0.write_all(lines.as_bytes()).map_err(|e| format!("{}: {e}", list.1.display()))?;

    let d = dir.to_string_lossy();
    let mut head = String::new();
    if let Some(t) = &args.time {
        head.push_str(&format!("#SBATCH --time={t}\n"));
    }
    if let Some(p) = &args.partition {
        head.push_str(&format!("#SBATCH --partition={p}\n"));
    }
    let limit = args.max_running.map_or_else(String::new, |m| format!("%{m}"));
    let script = format!(
        "#!/bin/bash\n\
         # Written by `shatter sweep`: {count} tasks of the sweep in {d}, one per array\n\
         # index; line k+1 of {tasks} is the plan index of array index k.\n\
         #SBATCH --job-name=shatter-sweep\n\
         #SBATCH --array=0-{last}{limit}\n\
         #SBATCH --ntasks=1\n\
         #SBATCH --cpus-per-task={cpus}\n\
         {head}\
         #SBATCH --output={d}/{SLURM_DIR}/logs/%A_%a.out\n\
         #SBATCH --error={d}/{SLURM_DIR}/logs/%A_%a.err\n\
         set -eu\n\
         task=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" {qtasks})\n\
         [ -n \"$task\" ] || {{ echo \"no plan task for array index $SLURM_ARRAY_TASK_ID\" >&2; exit 1; }}\n\
         exec {exe} sweep run-task {qdir} --index \"$task\" --threads \"${{SLURM_CPUS_PER_TASK:-1}}\"\n",
        count = out.tasks.len(),
        tasks = list.1.display(),
        last = out.tasks.len() - 1,
        cpus = args.cpus_per_task.unwrap_or(1),
        qtasks = quote(&list.1.to_string_lossy()),
        qdir = quote(&d),
    );
    let path = sdir.join(format!("array-{n:03}.sh"));
    crate::files::write_atomic(&path, script.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
    out.script = Some(path.clone());
    if analyze {
        let text = format!(
            "#!/bin/bash\n\
             # Written by `shatter sweep`: the analysis of the sweep in {d}, submitted to\n\
             # run after array {n:03} succeeds.\n\
             #SBATCH --job-name=shatter-analyze\n\
             #SBATCH --ntasks=1\n\
             #SBATCH --cpus-per-task=1\n\
             {head}\
             #SBATCH --output={d}/{SLURM_DIR}/logs/analyze-%j.out\n\
             #SBATCH --error={d}/{SLURM_DIR}/logs/analyze-%j.err\n\
             exec {exe} analyze {qdir}\n",
            qdir = quote(&d),
        );
        let a = sdir.join(format!("analyze-{n:03}.sh"));
        crate::files::write_atomic(&a, text.as_bytes()).map_err(|e| format!("{}: {e}", a.display()))?;
        out.analyze_script = Some(a);
    }
    if args.submit {
        let job = sbatch(&[path.as_os_str()])?;
        if let Some(a) = &out.analyze_script {
            let dep = format!("--dependency=afterok:{job}");
            // A cancelled or failed task would leave the analysis pending
            // for ever; Slurm removes it instead.
            let analysis = sbatch(&[dep.as_ref(), "--kill-on-invalid-dep=yes".as_ref(), a.as_os_str()])
                .map_err(|e| format!("the array was submitted as job {job}, its analysis job was not: {e}"))?;
            out.analyze_job = Some(analysis);
        }
        out.job = Some(job);
    }
    Ok(out)
}

/// Runs `sbatch --parsable ARGS`; returns the job id.
fn sbatch(args: &[&std::ffi::OsStr]) -> Result<String, String> {
    let o = Command::new("sbatch").arg("--parsable").args(args).output().map_err(|e| {
        if e.kind() == std::io::ErrorKind::NotFound {
            "sbatch not found: --submit needs Slurm's sbatch on PATH (on a login node); the scripts are written".into()
        } else {
            format!("cannot run sbatch: {e}")
        }
    })?;
    let stdout = String::from_utf8_lossy(&o.stdout);
    if !o.status.success() {
        let stderr = String::from_utf8_lossy(&o.stderr);
        let line = stderr.lines().find(|l| !l.trim().is_empty()).unwrap_or("no message");
        return Err(format!("sbatch failed ({}): {line}", o.status));
    }
    // `--parsable` prints `JOBID` or `JOBID;CLUSTER`.
    let id = stdout.trim().split(';').next().unwrap_or("").to_owned();
    if id.is_empty() || !id.chars().all(|c| c.is_ascii_digit()) {
        return Err(format!("sbatch printed no job id (`{}`)", stdout.trim()));
    }
    Ok(id)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quoting_survives_quotes() {
        assert_eq!(quote("a'b"), r"'a'\''b'");
    }

    #[test]
    fn bad_flags_are_refused() {
        let dir = Path::new("/tmp/x");
        let bad = |a: SlurmArgs| validate(&a, dir).unwrap_err();
        assert!(bad(SlurmArgs { time: Some("2h".into()), ..Default::default() }).starts_with("--time"));
        assert!(bad(SlurmArgs { partition: Some("a b".into()), ..Default::default() }).starts_with("--partition"));
        assert!(validate(&SlurmArgs::default(), Path::new("/tmp/a b")).unwrap_err().contains("spaces"));
        let good = SlurmArgs { time: Some("1-02:00:00".into()), partition: Some("gpu_a".into()), ..Default::default() };
        assert!(validate(&good, dir).is_ok());
    }
}
