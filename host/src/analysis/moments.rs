//! Largest masses and moments of the fragment masses of one realization
//! (docs/model.md, "Analysis"): `M_max`, the second largest, and
//! `M_k = sum_i m_i^k - m_max^k` (largest fragment excluded).

use serde::{Deserialize, Serialize};

/// The largest masses and the first moments of one realization, in units of
/// the total mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassMoments {
    /// Number of fragments.
    pub fragments: u64,
    /// `M_max / M_tot`.
    pub largest_mass_fraction: f64,
    /// Second largest mass over `M_tot` (0 with a single fragment).
    pub second_largest_mass_fraction: f64,
    /// `M_1`: total mass fraction of all fragments but the largest.
    pub m1: f64,
    /// `M_2`: sum of the squared mass fractions of all but the largest.
    pub m2: f64,
    /// `M_2 / M_1`, the average fragment mass fraction with the largest
    /// excluded (0 when only one fragment exists).
    pub mean_fragment_mass_m2_m1: f64,
}

/// The index of the largest of `masses` (the first of equal maxima).
fn largest_index(masses: &[f64]) -> Option<usize> {
    let mut best: Option<usize> = None;
    for (i, &m) in masses.iter().enumerate() {
        if best.is_none_or(|b| m > masses[b]) {
            best = Some(i);
        }
    }
    best
}

/// `M_k = sum_i m_i^k - m_max^k`: the sum runs over all fragments except
/// one instance of the largest (rather than subtracting, which would lose
/// the small terms to round-off). Masses in any order and unit; 0 for no
/// fragments.
pub fn moment(masses: &[f64], k: f64) -> f64 {
    let Some(skip) = largest_index(masses) else { return 0.0 };
    masses.iter().enumerate().filter(|&(i, _)| i != skip).map(|(_, &m)| m.powf(k)).sum()
}

/// [`MassMoments`] of fragment masses `masses_kg` \[kg\] (any order) of a
/// specimen of `total_mass_kg` \[kg\].
pub fn mass_moments(masses_kg: &[f64], total_mass_kg: f64) -> MassMoments {
    let m: Vec<f64> = masses_kg.iter().map(|&x| x / total_mass_kg).collect();
    let top = largest_index(&m);
    let largest = top.map_or(0.0, |i| m[i]);
    let second = m.iter().enumerate().filter(|&(i, _)| Some(i) != top).map(|(_, &x)| x).fold(0.0, f64::max);
    let (m1, m2) = (moment(&m, 1.0), moment(&m, 2.0));
    MassMoments {
        fragments: m.len() as u64,
        largest_mass_fraction: largest,
        second_largest_mass_fraction: second,
        m1,
        m2,
        mean_fragment_mass_m2_m1: if m1 > 0.0 { m2 / m1 } else { 0.0 },
    }
}
