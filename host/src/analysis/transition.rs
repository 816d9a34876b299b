//! The damage-to-fragmentation transition velocity `v_th`, located from a
//! velocity sweep (docs/model.md, "Analysis"): below it one piece keeps most of the mass
//! (`M_max / M_tot ~ 1`, `M_2nd` and `M_2 / M_1` small); at it the remaining
//! piece breaks up, so `M_2nd` and `M_2 / M_1` peak (as the susceptibility
//! does at a percolation threshold), and above it all fragments are small.
//!
//! Estimators, each on the means over realizations at each velocity:
//! - `second_largest_peak`: the velocity of the largest mean `M_2nd / M_tot`,
//!   refined by the vertex of the parabola through it and its two
//!   neighbours (clamped to their interval). The primary estimate: the
//!   peak is sharp and needs no threshold.
//! - `m2_over_m1_peak`: the same for `M_2 / M_1`.
//! - `largest_half_crossing`: where `M_max / M_tot` first falls below 1/2,
//!   linearly interpolated.
//!
//! A peak at the first or last velocity of the sweep is not bracketed and
//! gives `None`, as does a sweep that never crosses 1/2. The reported
//! transition velocity is the first available of the three, in that order,
//! and `estimator` names which.

use serde::{Deserialize, Serialize};

/// The transition velocity by each estimator \[m/s\].
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransitionEstimate {
    /// The estimate reported as `v_th` \[m/s\].
    pub transition_velocity_m_s: Option<f64>,
    /// Which estimator gave it: `second_largest_peak`, `m2_over_m1_peak` or
    /// `largest_half_crossing` (`none` if none could).
    pub estimator: String,
    /// Peak of the mean second-largest mass fraction \[m/s\].
    pub second_largest_peak_velocity_m_s: Option<f64>,
    /// Peak of the mean `M_2 / M_1` \[m/s\].
    pub m2_over_m1_peak_velocity_m_s: Option<f64>,
    /// First crossing of the mean largest mass fraction below 1/2 \[m/s\].
    pub largest_half_crossing_velocity_m_s: Option<f64>,
}

/// The velocity of the interior maximum of `y(v)` (velocities increasing),
/// refined by a parabola through the maximum and its neighbours.
pub fn peak_velocity(v: &[f64], y: &[f64]) -> Option<f64> {
    let n = v.len().min(y.len());
    if n < 3 {
        return None;
    }
    let i = (0..n).fold(0, |best, i| if y[i] > y[best] { i } else { best });
    if i == 0 || i == n - 1 {
        return None;
    }
    let (x0, x1, x2) = (v[i - 1], v[i], v[i + 1]);
    let (y0, y1, y2) = (y[i - 1], y[i], y[i + 1]);
    // Vertex of the interpolating parabola (divided differences).
    let d01 = (y1 - y0) / (x1 - x0);
    let d12 = (y2 - y1) / (x2 - x1);
    let curvature = (d12 - d01) / (x2 - x0);
    if curvature >= 0.0 {
        return Some(x1);
    }
    let vertex = 0.5 * (x0 + x1) - d01 / (2.0 * curvature);
    Some(vertex.clamp(x0, x2))
}

/// The first velocity where `y(v)` falls from `>= level` to `< level`,
/// linearly interpolated.
pub fn falling_crossing(v: &[f64], y: &[f64], level: f64) -> Option<f64> {
    (1..v.len().min(y.len())).find(|&i| y[i - 1] >= level && y[i] < level).map(|i| {
        let t = (y[i - 1] - level) / (y[i - 1] - y[i]);
        v[i - 1] + t * (v[i] - v[i - 1])
    })
}

/// The estimate from the per-velocity means (velocities increasing).
pub fn estimate_transition(v: &[f64], largest: &[f64], second: &[f64], m2_over_m1: &[f64]) -> TransitionEstimate {
    let second_peak = peak_velocity(v, second);
    let m2_peak = peak_velocity(v, m2_over_m1);
    let half = falling_crossing(v, largest, 0.5);
    let (transition_velocity_m_s, estimator) =
        [(second_peak, "second_largest_peak"), (m2_peak, "m2_over_m1_peak"), (half, "largest_half_crossing")]
            .into_iter()
            .find(|(x, _)| x.is_some())
            .unwrap_or((None, "none"));
    TransitionEstimate {
        transition_velocity_m_s,
        estimator: estimator.to_string(),
        second_largest_peak_velocity_m_s: second_peak,
        m2_over_m1_peak_velocity_m_s: m2_peak,
        largest_half_crossing_velocity_m_s: half,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parabola_vertex_is_exact_for_a_parabola() {
        let v = [100.0, 105.0, 110.0, 115.0, 120.0];
        let y: Vec<f64> = v.iter().map(|x| 1.0 - (x - 108.0f64).powi(2) / 400.0).collect();
        assert!((peak_velocity(&v, &y).unwrap() - 108.0).abs() < 1e-9);
        assert_eq!(peak_velocity(&v, &[5.0, 4.0, 3.0, 2.0, 1.0]), None);
    }

    #[test]
    fn crossing_interpolates() {
        let v = [100.0, 110.0, 120.0];
        assert_eq!(falling_crossing(&v, &[0.9, 0.7, 0.3], 0.5), Some(115.0));
        assert_eq!(falling_crossing(&v, &[0.9, 0.8, 0.7], 0.5), None);
    }
}
