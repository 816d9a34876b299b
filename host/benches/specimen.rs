//! Wall time of the paper-size specimen generation (docs/model.md, "Specimen") per phase,
//! and the specimen's figures beside the paper's (budget: 5 minutes).
//!
//! `cargo bench -p shatter-host --bench specimen`
//!
//! Environment: `SHATTER_SPECIMEN_LATTICE` (default 30, the paper's
//! 30 x 30 x 30), `SHATTER_SPECIMEN_SEED` (default 1),
//! `SHATTER_SPECIMEN_THREADS` (default 2). Prints one line per phase, the
//! metrics, the beam count a 1.36 D_max cut-off would leave, and one JSON
//! line (starting with `{"bench":"specimen"`); exits with status 1 when the
//! generation took longer than the budget.

use std::time::{Duration, Instant};

use shatter_host::parallel::Rayon;
use shatter_host::specimen::{self, NoProgress, SpecimenParams};

/// The time a paper-size generation may take.
const BUDGET: Duration = Duration::from_secs(300);
/// The paper's counts (\[W08\] Table 1).
const PAPER_PARTICLES: f64 = 22_013.0;
const PAPER_BEAMS: f64 = 135_948.0;
/// The beam cut-off of docs/model.md, "Specimen", in units of D_max.
const CUT_OFF: f64 = 1.36;

fn env<T: std::str::FromStr>(key: &str, default: T) -> T {
    std::env::var(key).ok().and_then(|v| v.parse().ok()).unwrap_or(default)
}

fn main() {
    let n: u32 = env("SHATTER_SPECIMEN_LATTICE", 30);
    let threads: usize = env("SHATTER_SPECIMEN_THREADS", 2);
    let params = SpecimenParams { lattice: [n; 3], seed: env("SHATTER_SPECIMEN_SEED", 1), ..SpecimenParams::paper() };
    let exec = Rayon::new(threads).expect("thread pool");
    let start = Instant::now();
    let s = specimen::generate_with(&params, &exec, &mut NoProgress).unwrap_or_else(|e| panic!("generation: {e}"));
    let wall = start.elapsed();
    let r = s.report.as_ref().expect("generated");
    let m = s.metrics();
    for t in &r.phases {
        println!(
            "{:<12} {:>8.2} s  {:>7} steps  {:.3e} s simulated  {:.3} ms/step",
            t.phase.name(),
            t.seconds,
            t.steps,
            t.simulated_seconds,
            if t.steps > 0 { 1e3 * t.seconds / t.steps as f64 } else { 0.0 }
        );
    }
    let cut = s.beams.iter().filter(|b| b.reference.l0 <= CUT_OFF * params.d_max).count();
    println!("generation   {:>8.2} s ({threads} threads), budget {} s", r.generation_seconds, BUDGET.as_secs());
    println!(
        "lattice {n}^3 = {} -> cluster radius {:.3} mm, {} Delaunay edges",
        params.sites(),
        r.cluster_radius * 1e3,
        r.delaunay_edges
    );
    println!(
        "particles {} ({:+.1} % vs 22,013), beams {} ({:+.1} % vs 135,948); with a {CUT_OFF} D_max cut-off {cut} ({:+.1} %)",
        m.particles,
        100.0 * (m.particles as f64 / PAPER_PARTICLES - 1.0),
        m.beams,
        100.0 * (m.beams as f64 / PAPER_BEAMS - 1.0),
        100.0 * (cut as f64 / PAPER_BEAMS - 1.0)
    );
    println!(
        "solid fraction {:.4} (core {:.4}), density {:.1} kg/m^3, coordination {:.3}, mean beam {:.4} mm",
        m.solid_fraction,
        m.core_solid_fraction,
        m.density_kg_m3,
        m.mean_coordination,
        m.mean_beam_length_m * 1e3
    );
    println!(
        "fabric {:.4} {:.4} {:.4}, Q6 local {:.4}, global {:.4}",
        m.fabric_eigenvalues[0], m.fabric_eigenvalues[1], m.fabric_eigenvalues[2], m.q6, m.q6_global
    );
    println!(
        "compaction: dt {:.3e} s, KE ratio {:.2e} (converged {}); stiffening KE ratio {:.2e} (converged {})",
        r.contact_dt, r.compaction_ke_ratio, r.compaction_converged, r.stiffening_ke_ratio, r.stiffening_converged
    );
    let json = serde_json::json!({
        "bench": "specimen",
        "lattice": n,
        "threads": threads,
        "metrics": m,
        "report": r,
        "beams_with_cut_off": cut,
        "wall_seconds": wall.as_secs_f64(),
    });
    println!("{json}");
    let over = wall > BUDGET && n >= 30;
    println!("budget {} s: {}", BUDGET.as_secs(), if over { "EXCEEDED" } else { "met" });
    if over {
        std::process::exit(1);
    }
}
