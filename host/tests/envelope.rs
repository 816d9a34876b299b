//! The failure envelope's tests (docs/envelope.md) on small specimens: the
//! triaxial test's confinement is the requested pressure when measured
//! back, confinement raises the peak, and the Brazilian disc splits with
//! a tensile strength of the bar's order.

use shatter_host::calibration::brazilian::{self, BrazilianConfig};
use shatter_host::calibration::triaxial::{self, TriaxialConfig};
use shatter_host::calibration::{Readings, no_tick};
use shatter_host::impact::ImpactSpecimen;
use shatter_host::specimen::Material;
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
        let r = triaxial::run(&bar, &Readings::default(), &confined(p), &Serial, &no_tick).expect("the test runs");
        assert_eq!(r.layer_particles, [25, 25]);
        assert!(r.face_particles.iter().all(|&n| n > 0), "{:?}", r.face_particles);
        for (name, s) in [("lateral", r.lateral_stress_confined_pa), ("axial", r.axial_stress_confined_pa)] {
            assert!((s / p - 1.0).abs() < 0.05, "{name} stress {s:e} Pa under {p:e} Pa");
        }
    }
    // Without confinement there is no confinement stage and no stress.
    let r = triaxial::run(&bar, &Readings::default(), &confined(0.0), &Serial, &no_tick).expect("the test runs");
    assert!(r.curve.iter().all(|pt| pt.lateral_stress_pa.abs() < 1e3), "{:?}", r.curve.first());
}

#[test]
fn confinement_raises_the_peak() {
    // A breakable simple-cubic bar: unconfined, its column chains buckle
    // and bend their beams to failure; the lateral pressure holds them,
    // so the peak axial stress rises with it.
    let bar = cubic_bar([10, 5, 5], 0.01, 0.02);
    let test = |p: f64| TriaxialConfig { strain_rate: 500.0, max_strain: 0.05, ..TriaxialConfig::strength(p) };
    let peak = |p: f64| {
        let r = triaxial::run(&bar, &Readings::default(), &test(p), &Serial, &no_tick).expect("the test runs");
        assert!(r.broken_at_end.total() > 0, "nothing broke at {p:e} Pa");
        r.peak_stress_pa
    };
    let (free, held) = (peak(0.0), peak(50e6));
    assert!(held > free + 20e6, "peak {held:e} Pa at 50 MPa, {free:e} Pa unconfined");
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
    let cfg =
        BrazilianConfig { strain_rate: 500.0, arc_half_angle_rad: 20f64.to_radians(), ..BrazilianConfig::default() };
    let r = brazilian::run(&bar, &Readings::default(), &cfg, &Serial, &no_tick).expect("the test runs");
    assert!(r.peak_load_n > 0.0 && r.broken_at_end.total() > 0, "{r:?}");
    let last = r.curve.last().expect("points");
    assert!(
        last.load_n < 0.5 * r.peak_load_n,
        "the disc did not split: {} N after a {} N peak",
        last.load_n,
        r.peak_load_n
    );
    assert!((r.tensile_strength_pa - brazilian::tensile_strength(r.peak_load_n, d, t)).abs() < 1e-6);
}
