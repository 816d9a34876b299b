//! `g(theta)` of broken-beam azimuths (docs/model.md, "Analysis"): no correlation gives
//! 1, meridional crack planes give peaks at the angles between them.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shatter_host::analysis::angular::angular_distribution;
use shatter_host::analysis::{AngularConfig, AngularZone, BrokenBeam, MidpointAt};

const CENTRE: [f64; 3] = [1e-3, -2e-3, 8e-3];

/// A broken beam at azimuth `phi` \[rad\], radius `r` \[m\] and height `z`
/// \[m\] about the centre, broken at `time_s`; the initial midpoint is the
/// same point 1 mm higher (the specimen fell since).
fn beam(phi: f64, r: f64, z: f64, time_s: f64) -> BrokenBeam {
    let p = [CENTRE[0] + r * phi.cos(), CENTRE[1] + r * phi.sin(), CENTRE[2] + z];
    BrokenBeam { beam: 0, time_s, midpoint_m: p, initial_midpoint_m: [p[0], p[1], p[2] + 1e-3] }
}

/// `n` beams at uniform random azimuths, radii and heights.
fn uniform(n: usize, rng: &mut Pcg64) -> Vec<BrokenBeam> {
    (0..n)
        .map(|_| {
            let phi = std::f64::consts::TAU * rng.random::<f64>();
            beam(phi, 8e-3 * rng.random::<f64>().sqrt(), 8e-3 * (2.0 * rng.random::<f64>() - 1.0), 1e-5)
        })
        .collect()
}

/// `n` beams on the four meridional half-planes at 0, 90, 180 and 270 deg
/// (two crossing vertical crack planes), spread by +-1.5 deg.
fn meridional(n: usize, rng: &mut Pcg64) -> Vec<BrokenBeam> {
    (0..n)
        .map(|i| {
            let plane = (i % 4) as f64 * std::f64::consts::FRAC_PI_2;
            let phi = plane + (3.0 * rng.random::<f64>() - 1.5).to_radians();
            beam(phi, 8e-3 * rng.random::<f64>(), 0.0, 2e-5)
        })
        .collect()
}

fn at(theta_deg: &[f64], g: &[f64], angle: f64) -> f64 {
    let i = theta_deg.iter().position(|&t| (t - angle).abs() < 1e-9).expect("angle on the grid");
    g[i]
}

#[test]
fn uniform_azimuths_give_g_equal_to_one() {
    let mut rng = Pcg64::seed_from_u64(1);
    let sets: Vec<Vec<BrokenBeam>> = (0..4).map(|_| uniform(5000, &mut rng)).collect();
    let cfg = AngularConfig::default();
    let g = angular_distribution(sets.iter().map(|s| (s.as_slice(), CENTRE)), &cfg, None);
    assert_eq!(g.broken_beams, 20_000);
    assert_eq!(g.theta_deg.len(), cfg.bins / 2 + 1);
    assert_eq!((g.theta_deg[0], *g.theta_deg.last().unwrap()), (0.0, 180.0));
    // The histogram bins hold ~42 beams each, but their counts sum to N, so
    // g - 1 is only the lag product of the relative bin fluctuations,
    // ~ 1 / (42 sqrt(120)) = 0.002 per realization, 0.001 for four. The
    // tolerance (10 sigma) still catches an off-by-self-pairs error at
    // theta = 0 (B / N = 0.024).
    let worst = g.g.iter().map(|v| (v - 1.0).abs()).fold(0.0, f64::max);
    assert!(worst < 0.012, "max |g - 1| = {worst}: {:?}", g.g);
    let mean = g.g.iter().sum::<f64>() / g.g.len() as f64;
    assert!((mean - 1.0).abs() < 0.004, "mean g = {mean}");
}

#[test]
fn four_meridional_half_planes_give_peaks_at_0_90_and_180_degrees() {
    let mut rng = Pcg64::seed_from_u64(2);
    let beams = meridional(4000, &mut rng);
    let cfg = AngularConfig { bins: 120, ..AngularConfig::default() };
    let g = angular_distribution([(beams.as_slice(), CENTRE)], &cfg, None);
    let (theta, g) = (&g.theta_deg, &g.g);
    for peak in [0.0, 90.0, 180.0] {
        assert!(at(theta, g, peak) > 5.0, "g({peak}) = {}", at(theta, g, peak));
    }
    for trough in [30.0, 45.0, 60.0, 120.0, 135.0, 150.0] {
        assert!(at(theta, g, trough) < 0.2, "g({trough}) = {}", at(theta, g, trough));
    }
}

#[test]
fn time_and_zone_select_beams() {
    let mut rng = Pcg64::seed_from_u64(3);
    // Uniform beams broken at 10 us and meridional ones at 20 us in the
    // mid-plane (z = 0, initially 1 mm above the centre).
    let mut beams = uniform(3000, &mut rng);
    beams.extend(meridional(3000, &mut rng));
    let cfg = AngularConfig::default();
    let early = angular_distribution([(beams.as_slice(), CENTRE)], &cfg, Some(1.5e-5));
    assert_eq!(early.broken_beams, 3000);
    assert!(at(&early.theta_deg, &early.g, 90.0) < 1.3);
    let all = angular_distribution([(beams.as_slice(), CENTRE)], &cfg, None);
    assert_eq!(all.broken_beams, 6000);
    assert!(at(&all.theta_deg, &all.g, 90.0) > 1.5);

    // The zone is tested on the initial midpoint: a slab 0.9-1.1 mm above the
    // centre holds the meridional beams and few of the uniform ones.
    let slab = AngularConfig { zone: AngularZone::Slab { z_min_m: 0.9e-3, z_max_m: 1.1e-3 }, ..cfg.clone() };
    let g = angular_distribution([(beams.as_slice(), CENTRE)], &slab, None);
    assert!((3000..3100).contains(&g.broken_beams), "{}", g.broken_beams);
    assert!(at(&g.theta_deg, &g.g, 90.0) > 3.0);
    let ring = AngularConfig { zone: AngularZone::Ring { r_min_m: 0.0, r_max_m: 1e-3 }, ..cfg.clone() };
    let g = angular_distribution([(beams.as_slice(), CENTRE)], &ring, None);
    assert!(g.broken_beams > 0 && g.broken_beams < 6000 / 5);

    // The initial midpoints have the same azimuths here.
    let initial = AngularConfig { midpoint: MidpointAt::Initial, ..cfg };
    assert_eq!(angular_distribution([(beams.as_slice(), CENTRE)], &initial, None).g, all.g);
}
