//! The failure envelope's tests (docs/envelope.md) on small specimens: the
//! triaxial test's confinement is the requested pressure when measured
//! back and adds to the elastic response, the weak bar peaks with its
//! breaks counted by term, and the Brazilian disc is the cylinder inside
//! the bar and splits.

use shatter_host::calibration::brazilian::{self, BrazilianConfig};
use shatter_host::calibration::triaxial::{self, TriaxialConfig};
use shatter_host::calibration::{CalibrationReadings, no_tick};
use shatter_host::impact::ImpactSpecimen;
use shatter_host::impact::fcc::fcc_block;
use shatter_host::material::CompressionReading;
use shatter_host::specimen::{Material, Shape};
use shatter_kernel::Serial;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

/// Spacing of the lattice = particle diameter = beam diameter \[m\].
const A: f64 = 5e-4;

/// A simple-cubic bar of `n` sites (x, y, z), neighbours joined by beams
/// with thresholds `eps_th` \[-\] and `theta_th` \[rad\].
fn cubic_bar(n: [i32; 3], eps_th: f64, theta_th: f64) -> ImpactSpecimen {
    let material = Material::default();
    let mut sites = Vec::new();
    for x in 0..n[0] {
        for y in 0..n[1] {
            for z in 0..n[2] {
                sites.push([x, y, z]);
            }
        }
    }
    let particles: Vec<ParticleInit> = sites
        .iter()
        .map(|s| ParticleInit::sphere(Vec3::new(s[0] as f64, s[1] as f64, s[2] as f64) * A, 0.5 * A, material.density))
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
                    p.radius,
                );
                beams.push(BeamInit { i: i as u32, j: j as u32, reference, eps_th, theta_th });
            }
        }
    }
    let volume_m3 = sites.len() as f64 * A * A * A;
    ImpactSpecimen { particles, beams, material, volume_m3, seed: 1 }
}

/// The confinement stage alone (no axial loading to speak of), elastic.
fn confined(p: f64) -> TriaxialConfig {
    TriaxialConfig { confinement_pa: p, breaking: false, max_strain: 1e-5, ..TriaxialConfig::strength(p) }
}

#[test]
fn the_confining_pressure_measured_back_is_the_requested_one() {
    // 10 x 5 x 5 sites: end layers of 25 particles, faces between them.
    // After the ramp and the hold the bar is in equilibrium under the
    // hydrostatic load: the lateral stress across the mid-planes and the
    // axial reaction of the free end layers are the requested pressure.
    let bar = cubic_bar([10, 5, 5], 1e9, 1e9);
    for p in [20e6, 100e6] {
        let r = triaxial::run(&bar, &CalibrationReadings::default(), &confined(p), &Serial, &no_tick)
            .expect("the test runs");
        assert_eq!(r.layer_particles, [25, 25]);
        assert!(r.face_particles.iter().all(|&n| n > 0), "{:?}", r.face_particles);
        for (name, s) in [("lateral", r.lateral_stress_confined_pa), ("axial", r.axial_stress_confined_pa)] {
            assert!((s / p - 1.0).abs() < 0.05, "{name} stress {s:e} Pa under {p:e} Pa");
        }
    }
    // Without confinement there is no confinement stage and no stress.
    let r =
        triaxial::run(&bar, &CalibrationReadings::default(), &confined(0.0), &Serial, &no_tick).expect("the test runs");
    assert!(r.curve.iter().all(|pt| pt.lateral_stress_pa.abs() < 1e3), "{:?}", r.curve.first());
}

/// The fcc stand-in bar `size` \[m\] with its weak thresholds
/// (`STAND_IN_THRESHOLDS`), so that it fails within a few per cent.
fn fcc_bar(size: [f64; 3]) -> ImpactSpecimen {
    fcc_block(&Shape::Bar { size }, 3)
}

#[test]
fn confinement_adds_to_the_elastic_response_and_the_weak_bar_peaks() {
    // Without breaking the lattice is linear but for its Hertz contacts:
    // the deviatoric curve sigma_1 - sigma_3 against the axial strain is
    // the unconfined one, and the lateral stress stays the requested one
    // while the bar is compressed. A confinement lost on the way (a face
    // unloaded at the switch to strain control, a servo that overshoots)
    // breaks both.
    let bar = fcc_bar([4e-3, 2e-3, 2e-3]);
    let elastic = |p: f64| TriaxialConfig {
        strain_rate: 500.0,
        max_strain: 0.01,
        breaking: false,
        ..TriaxialConfig::strength(p)
    };
    // Eq. 5 as printed: the weak bar must peak within the test's 4 % strain,
    // which under the default Mohr-Coulomb bond (a compressed bar stronger
    // by the bond's friction) it does not.
    let mut printed = CalibrationReadings::default();
    printed.readings.compression_rule = CompressionReading::Unaffected;
    let run = |cfg: &TriaxialConfig| triaxial::run(&bar, &printed, cfg, &Serial, &no_tick).expect("the test runs");
    let (free, held) = (run(&elastic(0.0)), run(&elastic(25e6)));
    let at_end = |r: &triaxial::TriaxialResult| *r.curve.last().expect("points");
    let (f, h) = (at_end(&free), at_end(&held));
    assert!((f.axial_strain - h.axial_strain).abs() < 1e-4, "{f:?} {h:?}");
    let (dev_free, dev_held) = (f.axial_stress_pa, h.axial_stress_pa - 25e6);
    assert!(
        dev_free > 3e7 && (dev_held / dev_free - 1.0).abs() < 0.03,
        "deviator {dev_held:e} Pa confined, {dev_free:e} Pa free"
    );
    assert!(
        held.curve.iter().filter(|p| p.axial_strain > 0.0).all(|p| (p.lateral_stress_pa / 25e6 - 1.0).abs() < 0.05)
    );
    // With breaking, the weak bar peaks before the strain limit and every
    // broken beam is counted under one term.
    let r = run(&TriaxialConfig { strain_rate: 500.0, max_strain: 0.04, ..TriaxialConfig::strength(25e6) });
    assert!(
        r.strain_at_peak > 0.0 && r.strain_at_peak < r.final_strain && r.final_stress_pa < 0.95 * r.peak_stress_pa,
        "{r:?}"
    );
    assert!(r.softened && r.broken_to_peak.total() > 0);
    let total = r.curve.last().expect("points").broken.total();
    assert_eq!(r.broken_at_end.total(), total);
    assert!(r.broken_in_confinement.total() + r.broken_to_peak.total() <= total);
}

#[test]
fn the_brazilian_disc_is_the_cylinder_inside_the_bar_and_splits() {
    let bar = cubic_bar([12, 12, 3], 0.01, 0.02);
    let (disc, d, t) = brazilian::disc(&bar);
    assert!((d - 12.0 * A).abs() < 1e-12 && (t - 3.0 * A).abs() < 1e-12, "D {d}, t {t}");
    let centre = Vec3::new(5.5, 5.5, 0.0) * A;
    assert!(disc.particles.iter().all(|p| (p.position - centre).xy().norm() <= 0.5 * d - p.radius + 1e-15));
    assert!(disc.particles.len() < bar.particles.len() && !disc.beams.is_empty());
    assert!(disc.beams.iter().all(|b| b.i < b.j && (b.j as usize) < disc.particles.len()));
    // The fcc disc splits: the load falls after its peak.
    let bar = fcc_bar([5e-3, 5e-3, 1.5e-3]);
    let cfg = BrazilianConfig { strain_rate: 500.0, ..BrazilianConfig::default() };
    let r = brazilian::run(&bar, &CalibrationReadings::default(), &cfg, &Serial, &no_tick).expect("the test runs");
    assert!(r.peak_load_n > 0.0 && r.broken_at_end.total() > 0, "{r:?}");
    let last = r.curve.last().expect("points");
    assert!(
        last.load_n < 0.5 * r.peak_load_n,
        "the disc did not split: {} N after a {} N peak",
        last.load_n,
        r.peak_load_n
    );
    assert!(
        (r.tensile_strength_pa - brazilian::tensile_strength(r.peak_load_n, r.diameter_m, r.thickness_m)).abs() < 1e-6
    );
}
