//! `shatter specimen`: its arguments, the generation with progress bars,
//! the files it writes and the summary it prints.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};

use clap::{Args, ValueEnum};
use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget};
use serde::Serialize;

use crate::defaults::num;
use crate::parallel::Rayon;
use crate::specimen::{
    DEFAULT_BEAM_CUTOFF, DEFAULT_SPACING, GenerationReport, Metrics, Phase, Preset, Progress, Shape, Specimen,
    SpecimenParams, shape_name,
};
use crate::units;

/// The paper's specimen (\[W08\] Table 1): particle and beam counts.
const PAPER_PARTICLES: usize = 22_013;
const PAPER_BEAMS: usize = 135_948;

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum ShapeKind {
    /// A sphere of `--diameter`.
    Sphere,
    /// A box of `--size` (long axis x).
    Bar,
}

/// `shatter specimen`: generate a specimen by the paper's recipe.
#[derive(Clone, Debug, PartialEq, Args)]
pub struct SpecimenArgs {
    /// Starting point for all other flags.
    #[arg(long, value_enum, default_value_t = Preset::Paper)]
    preset: Preset,
    /// Shape cut from the cluster.
    #[arg(long, value_enum)]
    shape: Option<ShapeKind>,
    /// Sphere diameter, e.g. `16mm` (shape sphere).
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true, value_parser = units::positive_length)]
    diameter: Option<f64>,
    /// Bar size `LxWxH`, e.g. `16x8x8mm` (shape bar).
    #[arg(long, value_name = "SIZE", allow_hyphen_values = true, value_parser = units::size3)]
    size: Option<[f64; 3]>,
    /// Lattice sites, `N` or `NxNxN` (default: the preset's for its own
    /// shape, else scaled to the shape, 30 sites per 16 mm at D_max 0.5 mm).
    #[arg(long, allow_hyphen_values = true, value_name = "N", value_parser = units::lattice)]
    lattice: Option<[u32; 3]>,
    /// Larger particle diameter D_max, e.g. `0.5mm`.
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true, value_parser = units::positive_length)]
    d_max: Option<f64>,
    /// Beam diameter D_b, e.g. `0.35mm` (default: D_max times the preset's
    /// D_b/D_max, 1 for Table 1).
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true, value_parser = units::positive_length)]
    beam_diameter: Option<f64>,
    /// Lattice spacing, e.g. `0.6mm` (default: `DEFAULT_SPACING` D_max).
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true, value_parser = units::positive_length,
          help = format!("Lattice spacing, e.g. `0.6mm` (default {} D_max)", num(DEFAULT_SPACING)))]
    spacing: Option<f64>,
    /// Speed of the random initial velocities, e.g. `1m/s`.
    #[arg(long, value_name = "SPEED", allow_hyphen_values = true, value_parser = units::non_negative_speed)]
    initial_speed: Option<f64>,
    /// Randomisation time with contacts only, e.g. `0.5ms`.
    #[arg(long, value_name = "TIME", allow_hyphen_values = true, value_parser = units::non_negative_time)]
    randomise_time: Option<f64>,
    /// Longest compaction (simulated time), e.g. `4ms`: it stops earlier
    /// when the kinetic energy has fallen to 1e-8 of its peak; a lattice
    /// whose infall takes longer gets 1.5 infall times.
    #[arg(long, value_name = "TIME", allow_hyphen_values = true, value_parser = units::positive_time)]
    max_compaction_time: Option<f64>,
    /// Steps of the stiffening ramp (the settle after it takes at most as
    /// many more).
    #[arg(long, allow_hyphen_values = true, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    stiffening_steps: Option<u64>,
    /// Longest Delaunay edge kept as a beam: a number in units of D_max
    /// (e.g. `1.36`), a length (e.g. `0.68mm`), or `all` for every edge;
    /// default `DEFAULT_BEAM_CUTOFF`.
    #[arg(long, value_name = "LENGTH", allow_hyphen_values = true, value_parser = beam_length,
          help = format!("Longest Delaunay edge kept as a beam: a number in units of D_max (e.g. `1.36`), a length \
                          (e.g. `0.68mm`), or `all` for every edge; default {}: a mean coordination 2 N_b/N_p of \
                          12.37, the paper's 12.35 (6.19 beams per particle)", num(DEFAULT_BEAM_CUTOFF)))]
    max_beam_length: Option<BeamLength>,
    /// Seed of sizes, velocities and thresholds.
    #[arg(long, allow_hyphen_values = true, default_value_t = 1)]
    seed: u64,
    /// A material file (from `shatter calibrate --fit`): the beams' moduli
    /// and law and the threshold distributions stored with the specimen.
    #[arg(long, value_name = "FILE")]
    material: Option<PathBuf>,
    /// Threads (0: one per core); the result does not depend on it.
    #[arg(long, allow_hyphen_values = true, default_value_t = 0)]
    threads: usize,
    /// Write the specimen to this file (extension `.shs`).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Export particles and beams for ParaView (`.vtp` or `.vtk`).
    #[arg(long, value_name = "FILE")]
    vtk: Option<PathBuf>,
    /// Export particles and beams as JSON for the browser page
    /// (`viz/web/`, format `shatter-specimen-json-1`).
    #[arg(long, value_name = "FILE")]
    export_json: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    json: bool,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
}

/// `--max-beam-length`: relative to D_max, absolute \[m\], or no cut-off.
#[derive(Clone, Copy, Debug, PartialEq)]
enum BeamLength {
    Relative(f64),
    Absolute(f64),
    All,
}

fn beam_length(text: &str) -> Result<BeamLength, String> {
    if text.trim() == "all" {
        return Ok(BeamLength::All);
    }
    if let Ok(v) = text.trim().parse::<f64>() {
        return if v.is_finite() && v > 0.0 {
            Ok(BeamLength::Relative(v))
        } else {
            Err(format!("beam length must be positive, got `{text}`"))
        };
    }
    units::positive_length(text).map(BeamLength::Absolute).map_err(|e| e.to_string())
}

impl SpecimenArgs {
    /// The generation parameters these flags ask for.
    pub fn params(&self) -> Result<SpecimenParams, String> {
        let mut p = self.preset.params();
        p.seed = self.seed;
        if let Some(n) = self.lattice {
            p.lattice = n;
        }
        if let Some(d) = self.d_max {
            // The beam diameter follows D_max (Table 1: D_b = D = 0.5 mm), so
            // that a finer specimen keeps the material: a beam is as thick,
            // relative to its particles, at every resolution (the rule of the
            // calibration bars too). `--beam-diameter` sets it instead.
            p.material.beam_diameter *= d / p.d_max;
            p.d_max = d;
            if self.spacing.is_none() {
                p.spacing = DEFAULT_SPACING * d;
            }
        }
        if let Some(b) = self.beam_diameter {
            p.material.beam_diameter = b;
        }
        if let Some(a) = self.spacing {
            p.spacing = a;
        }
        if let Some(v) = self.initial_speed {
            p.initial_speed = v;
        }
        if let Some(t) = self.randomise_time {
            p.randomise.time = t;
        }
        if let Some(t) = self.max_compaction_time {
            p.compaction.max_time = t;
        }
        if let Some(n) = self.stiffening_steps {
            p.stiffening.ramp_steps = n;
            p.stiffening.max_settle_steps = n;
        }
        match self.max_beam_length {
            Some(BeamLength::Relative(f)) => p.beam_cutoff = Some(f),
            Some(BeamLength::Absolute(m)) => p.beam_cutoff = Some(m / p.d_max),
            Some(BeamLength::All) => p.beam_cutoff = None,
            None => {}
        }
        let kind = self.shape.unwrap_or(match p.shape {
            Shape::Sphere { .. } => ShapeKind::Sphere,
            Shape::Bar { .. } => ShapeKind::Bar,
        });
        p.shape = match kind {
            ShapeKind::Sphere => {
                if self.size.is_some() {
                    return Err("--size applies to --shape bar; a sphere takes --diameter".into());
                }
                let default = match p.shape {
                    Shape::Sphere { diameter } => diameter,
                    Shape::Bar { .. } => 0.016,
                };
                Shape::Sphere { diameter: self.diameter.unwrap_or(default) }
            }
            ShapeKind::Bar => {
                if self.diameter.is_some() {
                    return Err("--diameter applies to --shape sphere; a bar takes --size".into());
                }
                let default = match p.shape {
                    Shape::Bar { size } => size,
                    Shape::Sphere { .. } => [0.016, 0.008, 0.008],
                };
                Shape::Bar { size: self.size.unwrap_or(default) }
            }
        };
        // The cluster follows the shape (the one rule of `impact --diameter`
        // too); the preset's own shape and D_max keep the preset's lattice.
        let preset = self.preset.params();
        if self.lattice.is_none() && (p.shape != preset.shape || p.d_max != preset.d_max) {
            p.lattice = crate::specimen::preset::lattice_for(&p.shape, p.d_max);
        }
        p.validate().map_err(|e| e.to_string())?;
        if let Some(path) = &self.material {
            crate::material::MaterialFile::load(path)?.apply_params(&mut p);
        }
        Ok(p)
    }
}

/// The `--json` summary.
#[derive(Serialize)]
struct Summary<'a> {
    #[serde(flatten)]
    metrics: Metrics,
    seed: u64,
    generation_seconds: f64,
    params: &'a SpecimenParams,
    report: &'a GenerationReport,
    paper: PaperComparison,
}

/// The paper's figures beside ours.
#[derive(Serialize)]
struct PaperComparison {
    particles: usize,
    beams: usize,
    particles_deviation: f64,
    beams_deviation: f64,
}

/// Whether progress should be drawn: stdout is a terminal too (the
/// summary goes there) and [`crate::progress::visible`].
fn interactive() -> bool {
    crate::progress::visible(std::io::stdout().is_terminal())
}

/// Progress bars for the phases, one line each (hidden when not
/// interactive).
struct Bars {
    multi: MultiProgress,
    bar: Option<ProgressBar>,
}

impl Bars {
    fn new(visible: bool) -> Self {
        let target = if visible { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() };
        Self { multi: MultiProgress::with_draw_target(target), bar: None }
    }
}

impl Progress for Bars {
    fn start(&mut self, phase: Phase, total: u64) {
        let bar = crate::progress::phase_bar(self.multi.add(ProgressBar::new(total)), phase.name());
        self.bar = Some(bar);
    }
    fn advance(&mut self, done: u64) {
        if let Some(b) = &self.bar {
            b.set_position(done);
        }
    }
    fn finish(&mut self, _: Phase, _: f64) {
        if let Some(b) = self.bar.take() {
            b.finish();
        }
    }
}

/// Runs `shatter specimen` with `args`: generates the specimen, writes
/// the files asked for and prints the summary (`--json`: one object).
pub fn run(args: &SpecimenArgs) -> Result<(), String> {
    let params = args.params()?;
    if let Some(out) = &args.out
        && out.extension().and_then(|e| e.to_str()) != Some(crate::specimen::file::EXTENSION)
    {
        return Err(format!("--out `{}` must end in .{}", out.display(), crate::specimen::file::EXTENSION));
    }
    if let Some(v) = &args.vtk
        && !matches!(v.extension().and_then(|e| e.to_str()), Some("vtp" | "vtk"))
    {
        return Err(format!("--vtk `{}` must end in .vtp or .vtk", v.display()));
    }
    // Generation takes minutes: an output that cannot be written is refused
    // before it, not after.
    for (flag, path) in [("--out", &args.out), ("--vtk", &args.vtk), ("--export-json", &args.export_json)] {
        if let Some(p) = path {
            writable_folder_of(p).map_err(|e| format!("{flag} `{}`: {e}", p.display()))?;
        }
    }
    let exec = Rayon::new(args.threads).map_err(|e| format!("cannot start {} threads: {e}", args.threads))?;
    let mut bars = Bars::new(!args.quiet && interactive());
    let s = crate::specimen::generate_with(&params, &exec, &mut bars).map_err(|e| e.to_string())?;
    if let Some(out) = &args.out {
        s.save(out).map_err(|e| e.to_string())?;
    }
    if let Some(v) = &args.vtk {
        crate::specimen::vtk::export(&s, v).map_err(|e| e.to_string())?;
    }
    if let Some(j) = &args.export_json {
        let text = crate::specimen::web::to_json(&s)?;
        crate::files::write_atomic(j, text.as_bytes()).map_err(|e| format!("cannot write {}: {e}", j.display()))?;
    }
    print_summary(&s, args.json);
    Ok(())
}

/// Whether a file can be created beside `path`: its folder exists, is a
/// folder, and takes a new file (a probe, removed at once; permissions
/// alone do not tell, e.g. for root or on a read-only mount).
fn writable_folder_of(path: &Path) -> Result<(), String> {
    let folder = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !folder.is_dir() {
        return Err(format!("the folder {} does not exist or is not a folder", folder.display()));
    }
    let probe = folder.join(format!(".shatter-probe-{}", std::process::id()));
    std::fs::File::create(&probe).map_err(|e| format!("cannot write into {}: {e}", folder.display()))?;
    let _ = std::fs::remove_file(&probe);
    Ok(())
}

fn deviation(ours: usize, paper: usize) -> f64 {
    ours as f64 / paper as f64 - 1.0
}

fn print_summary(s: &Specimen, json: bool) {
    let m = s.metrics();
    let report = s.report.as_ref().expect("generated here");
    let paper = PaperComparison {
        particles: PAPER_PARTICLES,
        beams: PAPER_BEAMS,
        particles_deviation: deviation(m.particles, PAPER_PARTICLES),
        beams_deviation: deviation(m.beams, PAPER_BEAMS),
    };
    if json {
        let summary = Summary {
            metrics: m,
            seed: s.params.seed,
            generation_seconds: report.generation_seconds,
            params: &s.params,
            report,
            paper,
        };
        println!("{}", serde_json::to_string(&summary).expect("summary serialises"));
        return;
    }
    let p = &s.params;
    println!("specimen: {} (seed {})", shape_name(&p.shape), p.seed);
    println!(
        "  lattice {}x{}x{} -> cluster of {} particles, radius {:.3} mm",
        p.lattice[0],
        p.lattice[1],
        p.lattice[2],
        report.cluster_particles,
        report.cluster_radius * 1e3
    );
    println!(
        "  D_max {:.3} mm, beam diameter {:.3} mm (D_b/D_max {:.3})",
        p.d_max * 1e3,
        p.material.beam_diameter * 1e3,
        p.material.beam_diameter / p.d_max
    );
    println!(
        "  particles          {:>10}   (paper {PAPER_PARTICLES}: {:+.1} %)",
        m.particles,
        100.0 * paper.particles_deviation
    );
    println!("  beams              {:>10}   (paper {PAPER_BEAMS}: {:+.1} %)", m.beams, 100.0 * paper.beams_deviation);
    println!(
        "  solid fraction     {:>10.4}   (paper 0.65; core {:.4}, {} D_max inside the surface)",
        m.solid_fraction,
        m.core_solid_fraction,
        crate::specimen::metrics::CORE_MARGIN
    );
    println!("  density            {:>10.1}   kg/m^3 (paper 1920)", m.density_kg_m3);
    println!("  mean coordination  {:>10.3}   (paper 12.35)", m.mean_coordination);
    println!("  mean beam length   {:>10.4}   mm", m.mean_beam_length_m * 1e3);
    println!(
        "  fabric eigenvalues {:.4} {:.4} {:.4}   (isotropic 1/3)",
        m.fabric_eigenvalues[0], m.fabric_eigenvalues[1], m.fabric_eigenvalues[2]
    );
    println!("  Q6 local / global  {:.4} / {:.4}   (FCC 0.5745)", m.q6, m.q6_global);
    let converged = |c: bool| if c { "" } else { " (cap reached)" };
    println!(
        "  compaction: dt {:.3e} s, KE ratio {:.1e}{}; stiffening KE ratio {:.1e}{}",
        report.contact_dt,
        report.compaction_ke_ratio,
        converged(report.compaction_converged),
        report.stiffening_ke_ratio,
        converged(report.stiffening_converged)
    );
    for t in &report.phases {
        let lists = if t.steps > 0 { format!("   {:>6} neighbour lists", t.neighbour_builds) } else { String::new() };
        println!(
            "  {:<12} {:>8.2} s   {:>7} steps   {:.3e} s simulated{lists}",
            t.phase.name(),
            t.seconds,
            t.steps,
            t.simulated_seconds
        );
    }
    println!("  generation   {:>8.2} s", report.generation_seconds);
    if p.beam_cutoff.is_none() && paper.beams_deviation > 0.10 && matches!(p.shape, Shape::Sphere { .. }) {
        println!(
            "  note: the plain Delaunay graph gives {:+.1} % more beams than the paper; \
             the default `--max-beam-length 1.345` (in units of D_max) drops the longest edges",
            100.0 * paper.beams_deviation
        );
    }
}

#[cfg(test)]
mod tests {
    use clap::Parser;

    use super::*;

    #[derive(Parser)]
    struct Cmd {
        #[command(flatten)]
        args: SpecimenArgs,
    }

    fn params(args: &[&str]) -> SpecimenParams {
        Cmd::try_parse_from(std::iter::once("specimen").chain(args.iter().copied()))
            .expect("the flags parse")
            .args
            .params()
            .expect("valid")
    }

    #[test]
    fn the_cluster_follows_the_shape() {
        assert_eq!(params(&[]), SpecimenParams::paper());
        assert_eq!(params(&["--diameter", "16mm"]), SpecimenParams::paper());
        assert_eq!(params(&["--preset", "default"]), SpecimenParams::small());
        assert_eq!(params(&["--diameter", "8mm"]), SpecimenParams::small());
        assert_eq!(params(&["--diameter", "4mm"]), crate::specimen::preset::sphere_params(0.004));
        assert_eq!(params(&["--diameter", "4mm", "--lattice", "9"]).lattice, [9; 3]);
        assert_eq!(params(&["--shape", "bar"]).lattice, [37; 3]);
        assert_eq!(params(&["--d-max", "1mm"]).lattice, [15; 3]);
    }

    /// `--d-max 0.35mm` kept the beam diameter at 0.5 mm: beams thicker than
    /// their particles, a lattice about twice as stiff, another material.
    #[test]
    fn the_beam_diameter_follows_d_max() {
        let paper = SpecimenParams::paper();
        assert_eq!(params(&["--d-max", "0.5mm"]).material, paper.material);
        let fine = params(&["--d-max", "0.35mm"]);
        assert!((fine.material.beam_diameter / fine.d_max - paper.material.beam_diameter / paper.d_max).abs() < 1e-12);
        assert_eq!(params(&["--d-max", "0.35mm", "--beam-diameter", "0.5mm"]).material.beam_diameter, 0.5e-3);
    }
}
