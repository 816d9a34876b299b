//! `analyze` on a synthetic velocity sweep: grouping by velocity, largest
//! masses, the transition velocity, `analysis.json` and the plots.

use std::path::PathBuf;

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shatter_host::analysis::fragments::equivalent_diameter;
use shatter_host::analysis::plots::{PlotFormat, write_plots};
use shatter_host::analysis::{AnalysisConfig, AnalysisError, BrokenBeam, Fragment, Realization, analyze};

const PARTICLES: u64 = 5000;
const PARTICLE_KG: f64 = 1.9e-7;
const DENSITY: f64 = 1920.0;
const V_TH: f64 = 120.0;

fn fragment(particles: u64) -> Fragment {
    let mass_kg = particles as f64 * PARTICLE_KG;
    Fragment {
        mass_kg,
        particle_count: particles,
        centre_of_mass_m: [0.0; 3],
        velocity_m_s: [0.0; 3],
        equivalent_diameter_m: equivalent_diameter(mass_kg, DENSITY),
    }
}

/// A realization shaped like the damage-to-fragmentation transition at
/// `V_TH`: the largest piece holds `1 / (1 + exp((v - V_TH)/4 m/s))` of the
/// mass, the second `0.3 exp(-((v - V_TH)/8 m/s)^2)` at most, the rest is
/// power-law debris (`tau = 1.8`); broken beams at uniform azimuths.
fn realization(v: f64, rng: &mut Pcg64) -> Realization {
    let n = PARTICLES as f64;
    let largest = ((n / (1.0 + ((v - V_TH) / 4.0).exp())).round() as u64).max(1);
    let second = ((0.3 * n * (-((v - V_TH) / 8.0).powi(2)).exp()).round() as u64).min(PARTICLES - largest).min(largest);
    let mut counts = vec![largest];
    if second > 0 {
        counts.push(second);
    }
    let mut left = PARTICLES - largest - second;
    while left > 0 {
        // Discrete power law by rejection from the continuous one.
        let k = ((1.0 - rng.random::<f64>()).powf(-1.0 / 0.8).floor() as u64).clamp(1, left.min(second.max(1)));
        counts.push(k);
        left -= k;
    }
    let total_mass_kg = n * PARTICLE_KG;
    let broken_beams = (0..2000)
        .map(|i| {
            let phi = std::f64::consts::TAU * rng.random::<f64>();
            let p = [5e-3 * phi.cos(), 5e-3 * phi.sin(), 0.0];
            BrokenBeam { beam: i, time_s: 1e-5 * rng.random::<f64>(), midpoint_m: p, initial_midpoint_m: p }
        })
        .collect();
    Realization {
        velocity_m_s: v,
        seed: Some(rng.random()),
        particles: PARTICLES,
        total_mass_kg,
        specimen_diameter_m: equivalent_diameter(total_mass_kg, DENSITY),
        specimen_centre_m: [0.0; 3],
        fragments: counts.into_iter().map(fragment).collect(),
        broken_beams,
    }
}

fn sweep(velocities: &[f64], per_velocity: usize) -> Vec<Realization> {
    let mut rng = Pcg64::seed_from_u64(42);
    // Interleaved, as a parallel sweep would finish them.
    (0..per_velocity).flat_map(|_| velocities.to_vec()).map(|v| realization(v, &mut rng)).collect()
}

fn config() -> AnalysisConfig {
    let mut cfg = AnalysisConfig { bootstrap_resamples: 50, ..AnalysisConfig::default() };
    cfg.angular.times_s = vec![5e-6];
    cfg
}

#[test]
fn realizations_are_grouped_by_velocity_and_masses_sum_to_the_total() {
    let rs = sweep(&[130.0, 100.0, 115.0], 3);
    let a = analyze(&rs, &config()).unwrap();
    assert_eq!(a.realizations, 9);
    let v: Vec<f64> = a.largest_masses.iter().map(|p| p.velocity_m_s).collect();
    assert_eq!(v, vec![100.0, 115.0, 130.0]);
    assert!(a.largest_masses.iter().all(|p| p.realizations == 3));
    assert_eq!(a.velocities.iter().map(|g| g.realizations).collect::<Vec<_>>(), vec![3, 3, 3]);
    for r in &rs {
        let sum: f64 = r.fragments.iter().map(|f| f.mass_kg).sum();
        assert!((sum - r.total_mass_kg).abs() < 1e-12 * r.total_mass_kg);
    }
    // Slow: one piece keeps almost everything. Fast: it is gone.
    assert!(a.largest_masses[0].largest_mass_fraction.mean > 0.9);
    assert!(a.largest_masses[2].largest_mass_fraction.mean < 0.2);
    assert!(a.largest_masses[0].largest_mass_fraction.std_dev.is_some());
    // Per-realization rows keep the input order.
    assert_eq!(a.per_realization[0].velocity_m_s, 130.0);
    // The classes hold at most the whole mass, and their means are the
    // realizations' means.
    for r in &a.per_realization {
        let c = r.classes;
        assert!(c.single_particle_mass_fraction + c.intermediate_mass_fraction <= 1.0 + 1e-12, "{c:?}");
        assert!(c.large_mass_fraction >= r.moments.largest_mass_fraction * (c.large_fragments > 0) as u8 as f64);
    }
    let at = |v: f64| a.per_realization.iter().filter(move |r| r.velocity_m_s == v);
    let mean_singles = at(100.0).map(|r| r.classes.single_particle_mass_fraction).sum::<f64>() / 3.0;
    assert!((a.largest_masses[0].single_particle_mass_fraction.mean - mean_singles).abs() < 1e-12);
    let mean_large = at(130.0).map(|r| r.classes.large_fragments as f64).sum::<f64>() / 3.0;
    assert!((a.largest_masses[2].large_fragments.mean - mean_large).abs() < 1e-12);
    // g(theta) of all beams and of those broken by 5 us.
    let g = &a.velocities[0].angular;
    assert_eq!(g.len(), 2);
    assert_eq!(g[0].broken_beams, 6000);
    assert!(g[1].broken_beams > 2000 && g[1].broken_beams < 4000);
}

#[test]
fn the_transition_velocity_is_located_from_the_sweep() {
    let velocities: Vec<f64> = (0..9).map(|i| 100.0 + 5.0 * i as f64).collect();
    let a = analyze(&sweep(&velocities, 3), &config()).unwrap();
    let t = &a.transition;
    assert_eq!(t.estimator, "second_largest_peak");
    let vt = t.transition_velocity_m_s.unwrap();
    assert!((vt - V_TH).abs() < 2.0, "{t:?}");
    assert!((t.largest_half_crossing_velocity_m_s.unwrap() - V_TH).abs() < 2.5, "{t:?}");
    assert!((t.m2_over_m1_peak_velocity_m_s.unwrap() - V_TH).abs() < 5.0, "{t:?}");

    // A sweep that stays below the transition brackets no peak.
    let low = analyze(&sweep(&[100.0, 102.5, 105.0], 2), &config()).unwrap();
    assert_eq!(low.transition.transition_velocity_m_s, None);
    assert_eq!(low.transition.estimator, "none");
}

#[test]
fn analysis_serialises_to_json_with_unit_bearing_names() {
    let a = analyze(&sweep(&[110.0, 120.0, 130.0], 2), &config()).unwrap();
    let json = serde_json::to_value(&a).unwrap();
    let first = &json["velocities"][0];
    for key in ["tau_least_squares", "tau_mle", "tau_least_squares_ci95", "tau_mle_ci95", "bootstrap_over"] {
        assert!(first["power_law"].get(key).is_some(), "power_law.{key} missing");
    }
    assert!(json["largest_masses"][0]["largest_mass_fraction"]["mean"].is_f64());
    assert!(json["largest_masses"][0]["velocity_m_s"].is_f64());
    assert!(json["transition"].get("transition_velocity_m_s").is_some());
    assert!(first["mass_distribution"]["density"].is_array());
    assert!(first["size_distribution"]["q3"].is_array());
    assert!(first["angular"][0]["theta_deg"].is_array());
    // And back (serde_json's default float parsing may differ in the last bit).
    let text = serde_json::to_string(&a).unwrap();
    let back: shatter_host::analysis::Analysis = serde_json::from_str(&text).unwrap();
    assert_eq!(back.velocities.len(), a.velocities.len());
    for (b, x) in back.largest_masses.iter().zip(&a.largest_masses) {
        assert_eq!((b.velocity_m_s, b.realizations), (x.velocity_m_s, x.realizations));
        assert!((b.mean_fragment_mass_m2_m1.mean - x.mean_fragment_mass_m2_m1.mean).abs() < 1e-15);
    }
}

#[test]
fn bad_realizations_are_refused() {
    assert_eq!(analyze(&[], &config()), Err(AnalysisError::NoRealizations));
    let mut rng = Pcg64::seed_from_u64(1);
    let mut r = realization(120.0, &mut rng);
    r.velocity_m_s = f64::NAN;
    assert!(matches!(analyze(&[r.clone()], &config()), Err(AnalysisError::InvalidValue { .. })));
    r.velocity_m_s = 120.0;
    r.fragments.clear();
    assert_eq!(analyze(&[r], &config()), Err(AnalysisError::NoFragments { realization: 0 }));
}

#[test]
fn plots_are_written_as_png_and_svg() {
    let a = analyze(&sweep(&[110.0, 120.0, 130.0], 2), &config()).unwrap();
    let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("analysis_plots");
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let files = write_plots(&a, &dir, &[PlotFormat::Png, PlotFormat::Svg]).unwrap();
    // Three overview plots and three per velocity, in each format.
    assert_eq!(files.len(), 2 * (3 + 3 * 3));
    for f in &files {
        let bytes = std::fs::read(f).unwrap();
        assert!(bytes.len() > 1000, "{} has {} bytes", f.display(), bytes.len());
        match f.extension().and_then(|e| e.to_str()) {
            Some("png") => assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", f.display()),
            Some("svg") => {
                let text = String::from_utf8(bytes).unwrap();
                assert!(text.contains("<svg") && text.contains("</svg>"), "{}", f.display());
                assert!(text.contains("<text"), "{} has no text", f.display());
            }
            other => panic!("unexpected extension {other:?}"),
        }
    }
    assert!(dir.join("largest_masses.png").exists());
    assert!(dir.join("mass_distribution_v120p0.svg").exists());
    // A folder that does not exist is an error, not a panic.
    let missing = dir.join("no/such/folder");
    assert!(write_plots(&a, &missing, &[PlotFormat::Png]).is_err());
}
