//! What streaming to Rerun costs: the default impact (the 8 mm preset)
//! stepped a fixed number of steps from its first plate contact, plain and
//! with `--save FILE.rrd` at the default interval, alternately, in one
//! process. Prints both wall times and the overhead; BENCHMARKS.md has the
//! figures.
//!
//! `cargo bench -p shatter-host --features viz --bench viz_overhead [-- STEPS [REPEATS]]`

use std::time::Instant;

use clap::Parser;
use shatter_host::impact::observe::{NoObserver, Observer};
use shatter_host::impact::viz::{RerunObserver, VizArgs};
use shatter_host::impact::{ImpactError, ImpactRequest, ImpactRun, ImpactSpecimen};
use shatter_host::parallel::Rayon;
use shatter_host::specimen::{Preset, SpecimenChoice};
use shatter_kernel::Executor;

#[derive(Parser)]
struct Cli {
    #[command(flatten)]
    viz: VizArgs,
}

/// A run placed and stepped to its first plate contact.
fn start(specimen: &ImpactSpecimen, exec: &Rayon) -> Result<ImpactRun, ImpactError> {
    let mut config = ImpactRequest { pictures: false, ..ImpactRequest::default() }.config(Some(Preset::Default));
    config.progress = false;
    let mut run = ImpactRun::new(config, specimen, exec)?;
    while run.termination.contact_start_s.is_none() {
        run.step(exec)?;
    }
    Ok(run)
}

/// An observer that times the calls it passes on.
struct Timed<'a> {
    inner: &'a mut dyn Observer,
    seconds: f64,
}

impl Observer for Timed<'_> {
    fn frame(&mut self, run: &ImpactRun) {
        let t0 = Instant::now();
        self.inner.frame(run);
        self.seconds += t0.elapsed().as_secs_f64();
    }

    fn finish(&mut self, run: &ImpactRun) {
        let t0 = Instant::now();
        self.inner.finish(run);
        self.seconds += t0.elapsed().as_secs_f64();
    }
}

/// Wall time of `steps` steps with `observer` following \[s\].
fn timed(run: &mut ImpactRun, steps: u64, exec: &Rayon, observer: &mut dyn Observer) -> Result<f64, ImpactError> {
    let t0 = Instant::now();
    observer.frame(run);
    for _ in 0..steps {
        run.step(exec)?;
        observer.frame(run);
    }
    observer.finish(run);
    Ok(t0.elapsed().as_secs_f64())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<u64> = std::env::args().skip(1).filter_map(|a| a.parse().ok()).collect();
    let steps = args.first().copied().unwrap_or(3000);
    let repeats = args.get(1).copied().unwrap_or(2);
    let exec = Rayon::new(0)?;
    let specimen = ImpactRequest::default().specimen(&SpecimenChoice::default())?;
    let file = std::env::temp_dir().join(format!("shatter-viz-overhead-{}.rrd", std::process::id()));
    let viz = Cli::try_parse_from(["bench", "--save", file.to_str().ok_or("temp path is not UTF-8")?])?.viz;
    let (mut plain, mut streamed, mut in_observer, mut frames) = (f64::INFINITY, f64::INFINITY, 0.0, 0);
    for _ in 0..repeats {
        let mut run = start(&specimen, &exec)?;
        plain = plain.min(timed(&mut run, steps, &exec, &mut NoObserver)?);

        let mut run = start(&specimen, &exec)?;
        let stream = viz.open()?.ok_or("no recording")?;
        let mut observer = RerunObserver::new(stream, &viz, &run)?;
        let mut t = Timed { inner: &mut observer, seconds: 0.0 };
        let wall = timed(&mut run, steps, &exec, &mut t)?;
        if wall < streamed {
            (streamed, in_observer) = (wall, t.seconds);
        }
        frames = observer.frames();
        observer.into_result()?;
    }
    let size = std::fs::metadata(&file).map(|m| m.len()).unwrap_or(0);
    let _ = std::fs::remove_file(&file);
    println!(
        "{} particles, {steps} steps ({:.1} us simulated) from first contact, {} threads, best of {repeats}",
        specimen.particles.len(),
        steps as f64 * ImpactRequest::default().config(None).dt_s * 1e6,
        exec.threads()
    );
    println!("plain            {plain:.3} s");
    println!("--save (1 us)    {streamed:.3} s  ({frames} frames, {:.1} MB)", size as f64 / 1e6);
    println!("  in the observer {in_observer:.3} s (fragments, logging calls, final flush)");
    println!("overhead         {:.1} %", 100.0 * (streamed / plain - 1.0));
    Ok(())
}
