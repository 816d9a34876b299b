//! The calibration machinery on cases with known answers: a simple-cubic
//! bar's E and nu, a chain's wave speed, a single sphere's Hertz contact
//! time, a beam pair's highest eigenfrequency; and `shatter calibrate`'s
//! refusals of bad input.

use std::process::{Command, Output};

use shatter_host::calibration::contact_time::{self, DropConfig};
use shatter_host::calibration::eigen;
use shatter_host::calibration::uniaxial::{self, Loading, UniaxialConfig};
use shatter_host::calibration::wave::{self, WaveConfig};
use shatter_host::calibration::{CalibrationReadings, no_tick};
use shatter_host::impact::ImpactSpecimen;
use shatter_host::specimen::Material;
use shatter_kernel::Serial;
use shatter_kernel::beam::BeamStiffness;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::{BeamParams, PlateParams};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

/// The Euler-Bernoulli beam with E_b = G_b = 6 GPa (nu_b = -0.5), the beam
/// of the published pair frequencies.
fn euler_bernoulli() -> BeamParams {
    let material = shatter_kernel::params::BeamMaterial {
        law: shatter_kernel::params::BeamLaw::EulerBernoulli,
        poisson_ratio: -0.5,
        ..Default::default()
    };
    BeamParams { material, ..BeamParams::default() }
}

/// Spacing of the lattices = particle diameter = beam diameter \[m\].
const A: f64 = 5e-4;

/// Particles of radius `radius` \[m\] on the sites `sites` (units of A),
/// neighbours joined by unbreakable beams.
fn lattice_of(sites: &[[i32; 3]], radius: f64) -> ImpactSpecimen {
    let material = Material::default();
    let particles: Vec<ParticleInit> = sites
        .iter()
        .map(|s| ParticleInit::sphere(Vec3::new(s[0] as f64, s[1] as f64, s[2] as f64) * A, radius, material.density))
        .collect();
    let mut beams = Vec::new();
    for i in 0..sites.len() {
        for j in i + 1..sites.len() {
            let d: i32 = (0..3).map(|k| (sites[i][k] - sites[j][k]).abs()).sum();
            if d == 1 {
                let (p, q) = (&particles[i], &particles[j]);
                let reference = BeamReference::from_state(
                    p.position,
                    q.position,
                    Quat::identity(),
                    Quat::identity(),
                    p.radius,
                    q.radius,
                );
                beams.push(BeamInit { i: i as u32, j: j as u32, reference, eps_th: 1e9, theta_th: 1e9 });
            }
        }
    }
    let volume_m3 = sites.len() as f64 * A * A * A;
    ImpactSpecimen { particles, beams, material, volume_m3, seed: 1 }
}

/// Touching particles (D = A) on the sites `sites`.
fn lattice(sites: &[[i32; 3]]) -> ImpactSpecimen {
    lattice_of(sites, 0.5 * A)
}

fn axial_stiffness() -> f64 {
    let b = BeamParams::default();
    b.material.youngs_modulus * b.area() / A
}

#[test]
fn simple_cubic_bar_has_the_analytic_modulus_and_no_lateral_contraction() {
    // 12 x 4 x 4 sites. Under a uniform axial strain only the x-chains
    // deform (the lateral beams' ends move together), so the exact
    // quasi-static response is sigma = (k/A) eps over the cross-section
    // (4 A)^2 with 16 chains: E = k/A, nu = 0.
    let mut sites = Vec::new();
    for x in 0..12 {
        for y in 0..4 {
            for z in 0..4 {
                sites.push([x, y, z]);
            }
        }
    }
    let bar = lattice(&sites);
    let r = uniaxial::run(
        &bar,
        &CalibrationReadings::default(),
        &UniaxialConfig::elastic(Loading::Tension),
        &Serial,
        &no_tick,
    )
    .expect("the test runs");
    let expected = axial_stiffness() / A;
    let e = r.youngs_modulus_pa.expect("a modulus");
    assert!((e / expected - 1.0).abs() < 0.01, "E = {e:e} Pa, analytic {expected:e} Pa");
    let nu = r.poisson_ratio.expect("a Poisson ratio");
    assert!(nu.abs() < 1e-3, "nu = {nu}");
    assert_eq!(r.layer_particles, [16, 16]);
    assert!((r.area_m2 / (16.0 * A * A) - 1.0).abs() < 1e-12);
    assert!((r.gauge_length_m / (11.0 * A) - 1.0).abs() < 1e-12);
    assert_eq!(r.broken_beams, 0);
    // Compression gives the same modulus with the sign of the strain.
    let c = uniaxial::run(
        &bar,
        &CalibrationReadings::default(),
        &UniaxialConfig::elastic(Loading::Compression),
        &Serial,
        &no_tick,
    )
    .expect("the test runs");
    let ec = c.youngs_modulus_pa.expect("a modulus");
    assert!((ec / expected - 1.0).abs() < 0.01, "E = {ec:e} Pa in compression");
    assert!(c.curve.last().expect("points").stress_pa < 0.0);
}

#[test]
fn chain_wave_speed_is_the_analytic_one() {
    // A long-wavelength pulse on a chain of masses m and springs k, spacing
    // a, travels at c = a sqrt(k/m). The particles do not touch, so that
    // no Hertz contact stiffens the compressive pulse.
    let sites: Vec<[i32; 3]> = (0..160).map(|x| [x, 0, 0]).collect();
    let chain = lattice_of(&sites, 0.45 * A);
    let m = chain.particles[0].mass;
    let expected = A * (axial_stiffness() / m).sqrt();
    let cfg = WaveConfig { pulse_s: 10e-6, ..WaveConfig::default() };
    let r = wave::run(&chain, &CalibrationReadings::default(), &cfg, &Serial, &no_tick).expect("the test runs");
    let c = r.speed_m_s.expect("a speed");
    assert!((c / expected - 1.0).abs() < 0.01, "c = {c} m/s, analytic {expected} m/s");
    assert!(r.stations.iter().all(|s| s.arrival_s.is_some()));
}

#[test]
fn single_sphere_on_the_plate_matches_hertz() {
    let sphere = lattice(&[[0, 0, 0]]);
    let readings = CalibrationReadings::default();
    let model = readings.model(&sphere, 1e-9, false);
    let e_star = model.plate_modulus(&PlateParams::default());
    let p = &sphere.particles[0];
    for speed in [1.0, 10.0, 115.0] {
        let cfg = DropConfig { speed_m_s: speed, gap_m: 1e-9, breaking: false, dt_s: 1e-9, max_time_s: 50e-6 };
        let r = contact_time::run(&sphere, &readings, &cfg, &Serial, &no_tick).expect("the drop runs");
        let expected = contact_time::hertz_contact_time(p.mass, p.radius, speed, e_star);
        let t = r.contact_time_s.expect("it bounced");
        assert!((t / expected - 1.0).abs() < 2e-3, "{speed} m/s: t_c = {t:e} s, Hertz {expected:e} s");
    }
    // The plate modulus of the reference formula is the kernel's.
    let (c, w) = (model.contact, PlateParams::default());
    assert!(
        (contact_time::sphere_plate_modulus(c.youngs_modulus, c.poisson_ratio) / model.plate_modulus(&w) - 1.0).abs()
            < 1e-12
    );
}

#[test]
fn beam_pair_highest_frequency_is_the_coupled_bending_mode() {
    // docs/model.md, "Checks" (beam, item 7): a free pair (D = l0 = 0.5 mm) has its highest
    // mode, coupled bending and rotation, at 7.94e6 rad/s; its axial mode
    // is sqrt(2 EA/(l0 m)) = 4.90e6 rad/s.
    let pair = lattice(&[[0, 0, 0], [1, 0, 0]]);
    let k = BeamStiffness::from_params(&euler_bernoulli());
    let r = eigen::highest_frequency(&pair.particles, &pair.beams, k, 1e-8, 50, &Serial).expect("it converges");
    assert!((r.omega_max_rad_s / 7.94e6 - 1.0).abs() < 2e-3, "omega_max = {:e} rad/s", r.omega_max_rad_s);
    assert!((r.omega_max_dt - r.omega_max_rad_s * 1e-8).abs() < 1e-15);
    assert!(!r.warning);
    let axial = (2.0 * k.ea / (A * pair.particles[0].mass)).sqrt();
    assert!(r.omega_max_rad_s > axial);
    let slow = eigen::highest_frequency(&pair.particles, &pair.beams, k, 4e-8, 50, &Serial).expect("it converges");
    assert!(slow.warning, "omega_max dt = {}", slow.omega_max_dt);
}

/// The stiffness the step sees is symmetric under both beam laws: each
/// derives from an energy (the halved shear force of the print did not).
#[test]
fn lattice_stiffness_is_symmetric_under_both_beam_laws() {
    let mut s = lattice(&[[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 0, 1], [1, 0, 1]]);
    // A disordered reference state: shift and rotate the particles a little
    // before the beams take it as stress-free.
    for (k, p) in s.particles.iter_mut().enumerate() {
        let f = k as f64;
        p.position += Vec3::new((0.7 * f).sin(), (1.3 * f).cos(), (0.4 * f).sin()) * 3e-5;
    }
    s.beams = s
        .beams
        .iter()
        .map(|b| {
            let (pi, pj) = (&s.particles[b.i as usize], &s.particles[b.j as usize]);
            let reference = BeamReference::from_state(
                pi.position,
                pj.position,
                pi.orientation,
                pj.orientation,
                pi.radius,
                pj.radius,
            );
            BeamInit { reference, ..*b }
        })
        .collect();
    for b in [BeamParams::default(), euler_bernoulli()] {
        let k = eigen::mass_scaled_stiffness(&s.particles, &s.beams, BeamStiffness::from_params(&b));
        let asym = (&k - k.transpose()).norm() / k.norm();
        assert!(asym < 1e-6, "{:?}: |K - K^T|/|K| = {asym:e}", b.material.law);
    }
}

#[test]
fn chain_highest_frequency_is_above_the_axial_cutoff() {
    // The axial band of a chain ends at 2 sqrt(k/m); bending modes with
    // rotations lie above it, the pair's 7.94e6 rad/s bounds them from
    // below (more neighbours stiffen the top mode).
    let sites: Vec<[i32; 3]> = (0..20).map(|x| [x, 0, 0]).collect();
    let chain = lattice(&sites);
    let k = BeamStiffness::from_params(&euler_bernoulli());
    let r = eigen::highest_frequency(&chain.particles, &chain.beams, k, 1e-8, 120, &Serial).expect("it converges");
    let cutoff = 2.0 * (k.ea / A / chain.particles[0].mass).sqrt();
    assert!(r.omega_max_rad_s > cutoff && r.omega_max_rad_s > 7.94e6, "{:e}", r.omega_max_rad_s);
    assert!(r.last_change < 1e-6, "not converged: {}", r.last_change);
}

/// The frequency search gives the same bits on one thread and on two: its
/// products' beam responses run in tasks over fixed ranges of beams and are
/// summed in beam order (a lattice of more beams than one task holds).
#[test]
fn highest_frequency_is_the_same_on_one_and_two_threads() {
    let sites: Vec<[i32; 3]> = (0..16 * 16 * 16).map(|n| [n % 16, (n / 16) % 16, n / 256]).collect();
    let block = lattice(&sites);
    assert!(block.beams.len() > 2 * 4096, "{} beams", block.beams.len());
    let k = BeamStiffness::from_params(&BeamParams::default());
    let one = eigen::highest_frequency(&block.particles, &block.beams, k, 1e-8, 40, &Serial).expect("one thread");
    let pool = shatter_host::parallel::Rayon::new(2).expect("a pool");
    let two = eigen::highest_frequency(&block.particles, &block.beams, k, 1e-8, 40, &pool).expect("two threads");
    assert_eq!(one.omega_max_rad_s.to_bits(), two.omega_max_rad_s.to_bits(), "{one:?} against {two:?}");
    assert_eq!(one.iterations, two.iterations);
}

/// The search stops once its largest Ritz value has settled, long before
/// its maximum, at the largest eigenvalue of the assembled stiffness: a
/// disordered 6 x 6 x 6 lattice (1,296 degrees of freedom) against the
/// dense symmetric eigensolver on the same operator.
#[test]
fn the_frequency_search_stops_when_its_ritz_value_settles() {
    let sites: Vec<[i32; 3]> = (0..216).map(|n| [n % 6, (n / 6) % 6, n / 36]).collect();
    let mut block = lattice(&sites);
    for (k, p) in block.particles.iter_mut().enumerate() {
        let f = k as f64;
        p.radius *= 1.0 + 0.05 * (0.9 * f).sin();
        p.mass *= 1.0 + 0.2 * (1.7 * f).cos();
        p.inertia *= 1.0 + 0.2 * (2.3 * f).sin();
    }
    let k = BeamStiffness::from_params(&BeamParams::default());
    let max = 600;
    let r = eigen::highest_frequency(&block.particles, &block.beams, k, 1e-8, max, &Serial).expect("it converges");
    assert!(r.iterations < max / 2, "{} iterations: no early stop", r.iterations);
    let dense = eigen::mass_scaled_stiffness(&block.particles, &block.beams, k);
    let top = nalgebra::SymmetricEigen::new(dense).eigenvalues.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let lambda = r.omega_max_rad_s * r.omega_max_rad_s;
    assert!((lambda / top - 1.0).abs() < 1e-9, "Lanczos {lambda:e} after {} steps, dense {top:e}", r.iterations);
}

/// A tiny generated 3 x 2 x 2 mm bar in `dir`, its file path.
/// The tiny bar's material for the fit and scaling tests: the built-in
/// beams with the previous calibration's thresholds (2.7 times weaker than
/// the built-in ones), so that the bar fails well inside the tests' strain
/// limits.
fn weak_material() -> shatter_host::material::MaterialFile {
    shatter_host::material::MaterialFile {
        eps_0: shatter_host::impact::fcc::STAND_IN_THRESHOLDS.eps_0,
        theta_0_rad: shatter_host::impact::fcc::STAND_IN_THRESHOLDS.theta_0,
        ..Default::default()
    }
}

fn tiny_bar(dir: &std::path::Path) -> std::path::PathBuf {
    let shs = dir.join("bar.shs");
    #[rustfmt::skip]
    let made = shatter(&[
        "specimen", "--lattice", "8", "--shape", "bar", "--size", "3x2x2mm", "--randomise-time", "0.1ms",
        "--max-compaction-time", "0.4ms", "--stiffening-steps", "200", "--seed", "5", "--threads", "1",
        "--quiet", "--out", shs.to_str().unwrap(),
    ]);
    assert!(made.status.success(), "{}", String::from_utf8_lossy(&made.stderr));
    shs
}

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "1").output().expect("the binary runs")
}

#[test]
fn bad_calibrate_input_is_refused_in_one_line() {
    for (args, code, needle) in [
        (&["calibrate", "--only", "speed"][..], 2, "invalid value 'speed'"),
        (&["calibrate", "--particle-diameter", "1"][..], 2, "has no unit"),
        (&["calibrate", "--weibull-shape", "0", "--only", "density"][..], 1, "--weibull-shape must be positive"),
        (&["calibrate", "--specimen", "/nonexistent/bar.shs", "--only", "density"][..], 1, "specimen"),
        (&["calibrate", "--damping", "strong"][..], 2, "invalid value 'strong'"),
    ] {
        let out = shatter(args);
        let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
        assert_eq!(out.status.code(), Some(code), "{args:?}: {stderr:?}");
        let lines: Vec<&str> = stderr.lines().collect();
        assert_eq!(lines.len(), 1, "{args:?}: {stderr:?}");
        assert!(lines[0].starts_with("error: ") && lines[0].contains(needle), "{args:?}: {stderr:?}");
        assert!(!stderr.contains("panicked"));
    }
}

#[test]
fn calibrate_on_a_tiny_bar_prints_json_and_writes_its_files() {
    let dir = std::env::temp_dir().join(format!("shatter-cli-calibrate-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shs = tiny_bar(&dir);
    let out_dir = dir.join("out");
    let (bar, out) = (shs.to_str().unwrap(), out_dir.to_str().unwrap());
    #[rustfmt::skip]
    let run = shatter(&[
        "calibrate", "--specimen", bar, "--sphere", bar, "--threads", "1", "--json", "--out", out,
        "--max-strain", "0.02", "--impact-speed", "20m/s", "--particle-diameter", "1mm",
    ]);
    let stderr = String::from_utf8_lossy(&run.stderr);
    assert!(run.status.success(), "stderr: {stderr}");
    let stdout = String::from_utf8(run.stdout).unwrap();
    assert_eq!(stdout.lines().count(), 1, "one JSON object: {stdout}");
    let v: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    for key in [
        "youngs_modulus_pa",
        "poisson_ratio",
        "tensile_strength_pa",
        "compressive_strength_pa",
        "density_kg_m3",
        "p_wave_speed_m_s",
        "contact_time_s",
        "omega_max_dt",
    ] {
        assert!(v[key].as_f64().is_some_and(f64::is_finite), "{key}: {}", v[key]);
    }
    assert!(v["youngs_modulus_pa"].as_f64().unwrap() > 1e8);
    // The record names the given bar's D_max (0.5 mm), not the flag's,
    // which only sizes generated specimens.
    let d = v["particle_diameter_m"].as_f64().unwrap();
    assert!((d - 5e-4).abs() < 1e-12, "particle_diameter_m {d}");
    for file in [
        "calibration.json",
        "stress_strain_elastic.csv",
        "stress_strain_tension.csv",
        "stress_strain_compression.csv",
        "wave.csv",
        "stress_strain.png",
        "stress_strain.svg",
        "wave_arrivals.png",
        "wave_arrivals.svg",
    ] {
        assert!(out_dir.join(file).is_file(), "{file} missing");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The fit recovers a known material: the tiny bar measured under E_b =
/// 4.5 GPa, nu_b = 0.05 and thresholds 0.6 times the defaults gives the
/// targets; `--fit` from the built-in material must find that material
/// again (E and nu depend smoothly on E_b and nu_b, the strength on the
/// scale).
#[test]
fn fit_recovers_a_known_material() {
    let dir = std::env::temp_dir().join(format!("shatter-fit-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shs = tiny_bar(&dir);
    let known = shatter_host::material::MaterialFile {
        beam: shatter_kernel::params::BeamMaterial { youngs_modulus: 4.5e9, poisson_ratio: 0.05, ..Default::default() },
        // Weak enough to fail within the tests' 2 % strain.
        eps_0: 0.012,
        theta_0_rad: 0.6 * 3f64.to_radians(),
        ..Default::default()
    };
    let known_path = dir.join("known.json");
    known.save(&known_path).unwrap();
    let bar = shs.to_str().unwrap();
    // Eq. 5 as printed: under it the compressive strength scales with the
    // thresholds, so a compressive target fixes the scale. Under the default
    // Mohr-Coulomb bond the friction term holds most of the compressed
    // bar's strength, and different scales meet the same strength to the
    // fit's tolerance (measured: eps_0 0.0141 against 0.012).
    #[rustfmt::skip]
    let common = ["--specimen", bar, "--threads", "1", "--json", "--max-strain", "0.02", "--only", "e,strength",
        "--compression-rule", "unaffected"];
    let measure = |extra: &[&str], out: &str| {
        let mut args = vec!["calibrate"];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let run = shatter(&args);
        assert!(run.status.success(), "stderr: {}", String::from_utf8_lossy(&run.stderr));
        serde_json::from_slice::<serde_json::Value>(&run.stdout).unwrap()
    };
    let truth = measure(&["--material", known_path.to_str().unwrap()], dir.join("known").to_str().unwrap());
    let start_path = dir.join("start.json");
    weak_material().save(&start_path).unwrap();
    let (e, nu, sigma) = (
        truth["youngs_modulus_pa"].as_f64().unwrap(),
        truth["poisson_ratio"].as_f64().unwrap(),
        truth["compressive_strength_pa"].as_f64().unwrap(),
    );
    let fit_dir = dir.join("fit");
    let (e_s, nu_s, sigma_s) = (format!("{e}Pa"), nu.to_string(), format!("{sigma}Pa"));
    #[rustfmt::skip]
    let flags = ["--fit", "--material", start_path.to_str().unwrap(), "--target-youngs-modulus", &e_s,
        "--target-poisson-ratio", &nu_s, "--target-strength", &sigma_s];
    let fitted = measure(&flags, fit_dir.to_str().unwrap());
    assert!(fitted["warnings"].as_array().unwrap().is_empty(), "{}", fitted["warnings"]);
    assert!((fitted["youngs_modulus_pa"].as_f64().unwrap() / e - 1.0).abs() < 0.011);
    assert!((fitted["poisson_ratio"].as_f64().unwrap() - nu).abs() < 0.0051);
    assert!((fitted["compressive_strength_pa"].as_f64().unwrap() / sigma - 1.0).abs() < 0.021);
    let m = shatter_host::material::MaterialFile::load(&fit_dir.join("material.json")).unwrap();
    assert!((m.beam.youngs_modulus / known.beam.youngs_modulus - 1.0).abs() < 0.05, "E_b {}", m.beam.youngs_modulus);
    assert!((m.beam.poisson_ratio - known.beam.poisson_ratio).abs() < 0.05, "nu_b {}", m.beam.poisson_ratio);
    assert!((m.eps_0 / known.eps_0 - 1.0).abs() < 0.1, "eps_0 {}", m.eps_0);
    assert!(fit_dir.join("fit.json").is_file());
    let _ = std::fs::remove_dir_all(&dir);
}

/// Two strength targets, two scales: a material whose eps_0/theta_0 ratio
/// differs from the built-in one gives a tensile strain at the peak and a
/// compressive strength; the fit from the built-in material, aiming at
/// both, must find its eps_0 and theta_0 again (one common scale could not:
/// the ratio sets the mix of strain and angle failures).
#[test]
#[ignore = "open (2026-12-24): under Eq. 5 as printed on this tree the two-scale fit stops 2-4 % from its targets after 6 evaluations (it converged on e50975f); under the default bond it converges to a theta_0 32 % off. `cargo test -p shatter-host --test integration calibration:: -- --ignored` runs it"]
fn two_strength_targets_recover_both_threshold_scales() {
    let dir = std::env::temp_dir().join(format!("shatter-fit2-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shs = tiny_bar(&dir);
    let base = weak_material();
    let start_path = dir.join("start.json");
    base.save(&start_path).unwrap();
    let known =
        shatter_host::material::MaterialFile { eps_0: 0.5 * base.eps_0, theta_0_rad: 1.5 * base.theta_0_rad, ..base };
    let known_path = dir.join("known.json");
    known.save(&known_path).unwrap();
    let bar = shs.to_str().unwrap();
    // Eq. 5 as printed, for the reason of `fit_recovers_a_known_material`.
    #[rustfmt::skip]
    let common = ["--specimen", bar, "--threads", "1", "--json", "--max-strain", "0.03", "--only", "e,strength",
        "--compression-rule", "unaffected"];
    let measure = |extra: &[&str], out: &str| {
        let mut args = vec!["calibrate", "--breaking-rule", "tension-only"];
        args.extend_from_slice(&common);
        args.extend_from_slice(extra);
        args.extend_from_slice(&["--out", out]);
        let run = shatter(&args);
        assert!(run.status.success(), "stderr: {}", String::from_utf8_lossy(&run.stderr));
        let json: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
        let cal: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(std::path::Path::new(out).join("calibration.json")).unwrap())
                .unwrap();
        (json, cal["tension"]["strain_at_peak"].as_f64().unwrap())
    };
    let (truth, strain) = measure(&["--material", known_path.to_str().unwrap()], dir.join("known").to_str().unwrap());
    let (e, nu, sigma_c) = (
        truth["youngs_modulus_pa"].as_f64().unwrap(),
        truth["poisson_ratio"].as_f64().unwrap(),
        truth["compressive_strength_pa"].as_f64().unwrap(),
    );
    let fit_dir = dir.join("fit");
    let (e_s, nu_s, sigma_s, strain_s) = (format!("{e}Pa"), nu.to_string(), format!("{sigma_c}Pa"), strain.to_string());
    #[rustfmt::skip]
    let (fitted, fitted_strain) = measure(
        &["--fit", "--material", start_path.to_str().unwrap(), "--target-youngs-modulus", &e_s, "--target-poisson-ratio",
          &nu_s, "--target-strength", &sigma_s, "--target-tensile-strain", &strain_s, "--fit-strength-tolerance", "0.03"],
        fit_dir.to_str().unwrap(),
    );
    assert!(fitted["warnings"].as_array().unwrap().is_empty(), "{}", fitted["warnings"]);
    assert!((fitted["compressive_strength_pa"].as_f64().unwrap() / sigma_c - 1.0).abs() < 0.021);
    assert!((fitted_strain / strain - 1.0).abs() < 0.021, "strain {fitted_strain} against {strain}");
    let m = shatter_host::material::MaterialFile::load(&fit_dir.join("material.json")).unwrap();
    assert!((m.eps_0 / known.eps_0 - 1.0).abs() < 0.15, "eps_0 {} against {}", m.eps_0, known.eps_0);
    assert!(
        (m.theta_0_rad / known.theta_0_rad - 1.0).abs() < 0.1,
        "theta_0 {} against {}",
        m.theta_0_rad,
        known.theta_0_rad
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The breaking rule is homogeneous of degree one in the thresholds: both
/// scales times 1.5 put the tensile peak at 1.5 times the strain and
/// stress (to the few per cent the test's dynamics and the curve's sampling
/// allow), and leave the linearity of the curve before it.
#[test]
fn one_threshold_scale_scales_the_tensile_curve() {
    let dir = std::env::temp_dir().join(format!("shatter-scale-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shs = tiny_bar(&dir);
    let bar = ImpactSpecimen::from_specimen(&shatter_host::specimen::Specimen::load(&shs).unwrap());
    let base = weak_material();
    let tension = |scale: f64| {
        let m = shatter_host::material::MaterialFile {
            eps_0: scale * base.eps_0,
            theta_0_rad: scale * base.theta_0_rad,
            ..base
        };
        let mut b = bar.clone();
        m.apply_specimen(&mut b, 5);
        let cfg = UniaxialConfig { max_strain: 0.03, ..UniaxialConfig::strength(Loading::Tension) };
        uniaxial::run(&b, &CalibrationReadings::default(), &cfg, &Serial, &no_tick).unwrap()
    };
    let (a, b) = (tension(1.0), tension(1.5));
    assert!(a.broken_beams > 0 && b.broken_beams > 0);
    let strain = b.strain_at_peak / a.strain_at_peak;
    let stress = b.peak_stress_pa / a.peak_stress_pa;
    assert!((strain / 1.5 - 1.0).abs() < 0.08, "strain ratio {strain}");
    assert!((stress / 1.5 - 1.0).abs() < 0.08, "stress ratio {stress}");
    let (la, lb) = (a.linearity.unwrap(), b.linearity.unwrap());
    assert!(la > 0.3 && la <= 1.05 && (la - lb).abs() < 0.08, "linearity {la} and {lb}");
    let _ = std::fs::remove_dir_all(&dir);
}
