//! The estimators of docs/model.md, "Analysis", on synthetic samples with known answers:
//! power-law `tau` (least squares and discrete maximum likelihood, with
//! bootstrap intervals), Eq. 7 and Eq. 8 on `F(m)`, and both Weibull fits of
//! `Q3(s)`. Seeded generators; each case runs in well under a second.

use rand::{RngExt, SeedableRng};
use rand_pcg::Pcg64;
use shatter_host::analysis::fits::{fit_bump, fit_two_term};
use shatter_host::analysis::{
    AnalysisConfig, BootstrapOver, Fragment, MassBins, Realization, analyze, fragments::equivalent_diameter,
};

const PARTICLE_KG: f64 = 1.9e-7;
const DENSITY: f64 = 1920.0;

fn fragment(particles: u64, mass_kg: f64) -> Fragment {
    Fragment {
        mass_kg,
        particle_count: particles,
        centre_of_mass_m: [0.0; 3],
        velocity_m_s: [0.0; 3],
        equivalent_diameter_m: equivalent_diameter(mass_kg, DENSITY),
    }
}

/// A realization of `particles` equal particles whose fragments have the
/// given particle counts plus one fragment holding the remainder.
fn realization(velocity_m_s: f64, particles: u64, counts: &[u64]) -> Realization {
    let used: u64 = counts.iter().sum();
    assert!(used < particles);
    let mut fragments: Vec<Fragment> = counts.iter().map(|&k| fragment(k, k as f64 * PARTICLE_KG)).collect();
    fragments.push(fragment(particles - used, (particles - used) as f64 * PARTICLE_KG));
    let total_mass_kg = particles as f64 * PARTICLE_KG;
    Realization {
        velocity_m_s,
        seed: None,
        particles,
        total_mass_kg,
        specimen_diameter_m: equivalent_diameter(total_mass_kg, DENSITY),
        specimen_centre_m: [0.0; 3],
        fragments,
        broken_beams: Vec::new(),
    }
}

/// Samples of the discrete power law `P(k) ~ k^-tau` on `1..=k_max`, by
/// inverting the cumulative table.
struct DiscretePowerLaw {
    cdf: Vec<f64>,
}

impl DiscretePowerLaw {
    fn new(tau: f64, k_max: u64) -> Self {
        let mut cdf: Vec<f64> = Vec::with_capacity(k_max as usize);
        let mut sum = 0.0;
        for k in 1..=k_max {
            sum += (k as f64).powf(-tau);
            cdf.push(sum);
        }
        cdf.iter_mut().for_each(|c| *c /= sum);
        Self { cdf }
    }

    fn sample(&self, rng: &mut Pcg64) -> u64 {
        let u: f64 = rng.random();
        self.cdf.partition_point(|&c| c < u) as u64 + 1
    }
}

/// `realizations` specimens of `particles`, each broken into power-law
/// fragments (`tau`, up to a tenth of the particles, beyond the fit range's
/// 1/40) until half its particles are used; the rest stays one large piece.
fn power_law_sweep(tau: f64, particles: u64, realizations: usize, seed: u64) -> Vec<Realization> {
    let law = DiscretePowerLaw::new(tau, particles / 10);
    let mut rng = Pcg64::seed_from_u64(seed);
    (0..realizations)
        .map(|_| {
            let mut counts = Vec::new();
            let mut used = 0;
            while used < particles / 2 {
                let k = law.sample(&mut rng);
                used += k;
                counts.push(k);
            }
            realization(120.0, particles, &counts)
        })
        .collect()
}

fn within(value: f64, target: f64, relative: f64) -> bool {
    (value - target).abs() <= relative * target.abs()
}

#[test]
fn power_law_exponent_is_recovered_by_least_squares_and_maximum_likelihood() {
    let tau = 1.6;
    let sweep = power_law_sweep(tau, 20_000, 40, 7);
    let cfg = AnalysisConfig { bootstrap_resamples: 100, ..AnalysisConfig::default() };
    let a = analyze(&sweep, &cfg).unwrap();
    assert_eq!(a.velocities.len(), 1);
    let pl = &a.velocities[0].power_law;
    assert_eq!((pl.min_particles, pl.max_particles), (5, 500));
    let (ls, mle) = (pl.tau_least_squares.unwrap(), pl.tau_mle.unwrap());
    assert!(within(ls, tau, 0.03), "least squares tau = {ls}");
    assert!(within(mle, tau, 0.02), "maximum-likelihood tau = {mle}");
    assert!(pl.mle_fragments > 3000, "{} fragments in range", pl.mle_fragments);
    assert!(pl.least_squares_bins >= 10);

    // Bootstrap over realizations: the intervals hold their estimate and the
    // true value, and are narrow for 40 realizations.
    assert_eq!(pl.bootstrap_over, BootstrapOver::Realizations);
    for (est, ci) in [(ls, pl.tau_least_squares_ci95.unwrap()), (mle, pl.tau_mle_ci95.unwrap())] {
        assert!(ci[0] <= est && est <= ci[1], "{est} outside {ci:?}");
        assert!(ci[0] <= tau && tau <= ci[1], "true tau outside {ci:?}");
        assert!(ci[1] - ci[0] < 0.15, "{ci:?}");
    }
    // The same seed gives the same intervals.
    let again = analyze(&sweep, &cfg).unwrap();
    assert_eq!(again.velocities[0].power_law, *pl);
}

#[test]
fn a_steeper_power_law_is_told_apart() {
    // Guards against an estimator that returns its starting value.
    let sweep = power_law_sweep(2.2, 20_000, 20, 11);
    let cfg = AnalysisConfig { bootstrap_resamples: 0, ..AnalysisConfig::default() };
    let pl = analyze(&sweep, &cfg).unwrap().velocities.remove(0).power_law;
    assert!(within(pl.tau_mle.unwrap(), 2.2, 0.03), "{:?}", pl.tau_mle);
    assert!(within(pl.tau_least_squares.unwrap(), 2.2, 0.05), "{:?}", pl.tau_least_squares);
    assert!(pl.tau_least_squares_ci95.is_none());
}

#[test]
fn a_single_realization_bootstraps_over_fragments() {
    let sweep = power_law_sweep(1.6, 200_000, 1, 5);
    let cfg = AnalysisConfig { bootstrap_resamples: 100, ..AnalysisConfig::default() };
    let pl = analyze(&sweep, &cfg).unwrap().velocities.remove(0).power_law;
    assert_eq!(pl.bootstrap_over, BootstrapOver::Fragments);
    let ci = pl.tau_mle_ci95.unwrap();
    assert!(ci[0] < 1.6 && 1.6 < ci[1], "{ci:?}");
}

/// Multiplicative noise of relative size `sigma` (uniform).
fn noisy(value: f64, sigma: f64, rng: &mut Pcg64) -> f64 {
    value * (1.0 + sigma * (2.0 * rng.random::<f64>() - 1.0))
}

#[test]
fn eq7_fit_recovers_its_parameters() {
    let (amplitude, tau, m0, beta, m1) = (2e-3, 1.8, 0.05, 0.01, 0.2);
    let f = |m: f64| amplitude * ((1.0 - beta) * m.powf(-tau) * (-m / m0).exp() + beta * (-m / m1).exp());
    let bins = MassBins::new(1e-4, 8, 1.0);
    let mut rng = Pcg64::seed_from_u64(3);
    let points: Vec<(f64, f64)> = bins.centres.iter().map(|&m| (m, noisy(f(m), 0.01, &mut rng))).collect();
    let fit = fit_two_term(&points, 1.5).expect("fit converges");
    assert!(within(fit.tau, tau, 0.01), "{fit:?}");
    assert!(within(fit.m0, m0, 0.05), "{fit:?}");
    assert!(within(fit.beta, beta, 0.05), "{fit:?}");
    assert!(within(fit.m1, m1, 0.05), "{fit:?}");
    assert!(within(fit.amplitude, amplitude, 0.05), "{fit:?}");
    assert!(fit.rms_log_residual < 0.01);
}

#[test]
fn eq8_fit_recovers_the_bump() {
    let (amplitude, k, mc) = (0.02, 3.0, 0.4);
    let f = |m: f64| amplitude * k / mc * (m / mc).powf(k - 1.0) * (-(m / mc).powf(k)).exp();
    let bins = MassBins::new(1e-4, 10, 1.0);
    let mut rng = Pcg64::seed_from_u64(4);
    let points: Vec<(f64, f64)> = bins
        .centres
        .iter()
        .filter(|&&m| (0.025..=1.0).contains(&m))
        .map(|&m| (m, noisy(f(m), 0.01, &mut rng)))
        .collect();
    let fit = fit_bump(&points).expect("fit converges");
    assert!(within(fit.shape, k, 0.03), "{fit:?}");
    assert!(within(fit.scale, mc, 0.02), "{fit:?}");
    assert!(within(fit.amplitude, amplitude, 0.05), "{fit:?}");
}

/// Fragments whose mass-weighted size distribution is Weibull
/// (`s_c`, `k_s`): sizes drawn from the number density
/// `f_W(s) / s^3 ~ s^(k-4) exp(-(s/s_c)^k)` on `[s_min, 1]`, for `k = 3`
/// log-uniform proposals accepted with `exp(-(s/s_c)^3)`. The cut at
/// `s_min = 0.02` drops a mass fraction `(s_min/s_c)^3 = 3e-4`.
fn weibull_realization(s_c: f64, n: usize, seed: u64) -> Realization {
    let mut rng = Pcg64::seed_from_u64(seed);
    let diameter = 0.016;
    let s_min: f64 = 0.02;
    let mut fragments = Vec::with_capacity(n);
    while fragments.len() < n {
        let s = s_min * (1.0 / s_min).powf(rng.random::<f64>());
        if rng.random::<f64>() < (-(s / s_c).powi(3)).exp() {
            let d = s * diameter;
            let mass = DENSITY * std::f64::consts::PI / 6.0 * d.powi(3);
            fragments.push(Fragment { equivalent_diameter_m: d, ..fragment(1, mass) });
        }
    }
    let total_mass_kg = fragments.iter().map(|f| f.mass_kg).sum();
    Realization {
        velocity_m_s: 150.0,
        seed: Some(seed),
        particles: 1_000_000,
        total_mass_kg,
        specimen_diameter_m: diameter,
        specimen_centre_m: [0.0; 3],
        fragments,
        broken_beams: Vec::new(),
    }
}

#[test]
fn weibull_size_distribution_is_recovered_by_both_q3_fits() {
    let (s_c, k_s) = (0.3, 3.0);
    let sweep: Vec<Realization> = (0..2).map(|i| weibull_realization(s_c, 15_000, 100 + i)).collect();
    let cfg = AnalysisConfig { bootstrap_resamples: 0, ..AnalysisConfig::default() };
    let a = analyze(&sweep, &cfg).unwrap();
    let v = &a.velocities[0];
    let q = &v.size_distribution;
    assert!((q.q3.last().unwrap() - 1.0).abs() < 1e-12);
    assert!(q.q3.windows(2).all(|w| w[0] <= w[1]));
    for (name, fit) in [("linearised", v.size_weibull_linearised), ("mass-weighted MLE", v.size_weibull_mle)] {
        let fit = fit.unwrap();
        assert!(within(fit.scale_s_c, s_c, 0.02), "{name}: {fit:?}");
        assert!(within(fit.shape_k_s, k_s, 0.02), "{name}: {fit:?}");
    }
}

#[test]
fn a_different_weibull_shape_is_told_apart() {
    // Guards against a hard-wired k_s = 3: keep each fragment's mass but
    // report the size s' = sqrt(s). Then Q3(s') = 1 - exp(-(s'^2/s_c)^3),
    // a Weibull of shape 6 and scale sqrt(s_c).
    let mut sweep: Vec<Realization> = (0..2).map(|i| weibull_realization(0.3, 15_000, 200 + i)).collect();
    for r in &mut sweep {
        for f in &mut r.fragments {
            f.equivalent_diameter_m = (f.equivalent_diameter_m / r.specimen_diameter_m).sqrt() * r.specimen_diameter_m;
        }
    }
    let cfg = AnalysisConfig { bootstrap_resamples: 0, ..AnalysisConfig::default() };
    let v = analyze(&sweep, &cfg).unwrap().velocities.remove(0);
    for fit in [v.size_weibull_linearised.unwrap(), v.size_weibull_mle.unwrap()] {
        assert!(within(fit.shape_k_s, 6.0, 0.02), "{fit:?}");
        assert!(within(fit.scale_s_c, 0.3f64.sqrt(), 0.02), "{fit:?}");
    }
}
