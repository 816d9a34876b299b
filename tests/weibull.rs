//! docs/model.md, "Breaking": Weibull thresholds by inverse CDF, per beam from a seed.

use shatter_kernel::weibull::{self, WeibullParams};

/// Kolmogorov-Smirnov distance between samples and a CDF.
fn ks_distance(mut xs: Vec<f64>, cdf: impl Fn(f64) -> f64) -> f64 {
    xs.sort_by(f64::total_cmp);
    let n = xs.len() as f64;
    xs.iter().enumerate().fold(0.0, |d, (k, &x)| {
        let f = cdf(x);
        d.max((f - k as f64 / n).abs()).max(((k + 1) as f64 / n - f).abs())
    })
}

#[test]
fn thresholds_follow_the_weibull_cdf() {
    for shape in [0.3, 3.0] {
        let p = WeibullParams { shape, ..Default::default() };
        let draws: Vec<(f64, f64)> = (0..1_000_000u64).map(|b| weibull::thresholds_for(42, b, &p)).collect();
        let d_eps = ks_distance(draws.iter().map(|d| d.0).collect(), |x| weibull::cdf(x, p.eps_0, shape));
        let d_theta = ks_distance(draws.iter().map(|d| d.1).collect(), |x| weibull::cdf(x, p.theta_0, shape));
        assert!(d_eps < 2e-3 && d_theta < 2e-3, "k = {shape}: KS {d_eps:e}, {d_theta:e}");
        // And not against a wrong shape: the test can fail.
        let wrong = ks_distance(draws.iter().map(|d| d.0).collect(), |x| weibull::cdf(x, p.eps_0, shape * 1.05));
        assert!(wrong > 5e-3, "KS cannot tell k = {shape} from 1.05 k: {wrong:e}");
    }
}

#[test]
fn quantiles_match_model_md_for_k_0_3() {
    let p = WeibullParams { eps_0: weibull::TABLE_EPS_0, theta_0: weibull::TABLE_THETA_0, shape: 0.3 };
    let mut e: Vec<f64> = (0..200_000u64).map(|b| weibull::thresholds_for(1, b, &p).0).collect();
    e.sort_by(f64::total_cmp);
    let q = |f: f64| e[(f * e.len() as f64) as usize];
    // Median eps_0 (ln 2)^(1/k) = 5.9e-3; 33 % of beams below 1e-3.
    assert!((q(0.5) / 5.9e-3 - 1.0).abs() < 0.03, "median {}", q(0.5));
    let below = e.iter().filter(|&&x| x < 1e-3).count() as f64 / e.len() as f64;
    assert!((below - 0.33).abs() < 0.01, "fraction below 1e-3: {below}");
}

#[test]
fn a_seed_and_beam_always_get_the_same_thresholds() {
    let p = WeibullParams::default();
    assert_eq!(weibull::thresholds_for(7, 123, &p), weibull::thresholds_for(7, 123, &p));
    assert_ne!(weibull::thresholds_for(7, 123, &p), weibull::thresholds_for(8, 123, &p));
    assert_ne!(weibull::thresholds_for(7, 123, &p), weibull::thresholds_for(7, 124, &p));
}
