//! Where the damage of an impact is: the measures that tell a crushed
//! contact zone from cracks that start inside the specimen
//! (docs/results.md).
//!
//! Heights are those of the beams' midpoints in the initial (placed)
//! configuration above the specimen's lowest point, radii their distances
//! from the vertical axis through the centre of mass, both in units of the
//! specimen diameter D. The first breaks are the earliest
//! [`FIRST_BREAKS_FRACTION`] of all breaks of the run, in the order they
//! happened.

use serde::{Deserialize, Serialize};

/// The share of all breaks that counts as the first ones \[-\].
pub const FIRST_BREAKS_FRACTION: f64 = 0.05;

/// Layers of equal height from the bottom to the top of the specimen.
pub const LAYERS: usize = 5;

/// One broken beam, as the damage profile reads it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Break {
    /// Time of failure \[s\].
    pub time_s: f64,
    /// Midpoint in the initial configuration \[m\].
    pub initial_midpoint_m: [f64; 3],
    /// Whether the bending term alone exceeded its threshold.
    pub by_bending: bool,
}

/// The damage profile of one run.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct DamageProfile {
    /// Breaks counted as the first ones.
    pub first_breaks: u64,
    /// Time of the last of the first breaks \[s\].
    pub first_breaks_until_s: Option<f64>,
    /// Median height of the first breaks over D \[-\].
    pub first_breaks_median_height: Option<f64>,
    /// Median radius of the first breaks over D \[-\].
    pub first_breaks_median_radius: Option<f64>,
    /// Share of the first breaks that the bending term alone caused \[-\].
    pub first_breaks_bending_share: Option<f64>,
    /// Fraction of the beams still intact at the end, per fifth of the
    /// height from the bottom \[-\].
    pub kept_fraction_by_layer: Vec<f64>,
    /// Share of all breaks per fifth of the height that the bending term
    /// alone caused \[-\].
    pub bending_share_by_layer: Vec<f64>,
}

fn median(mut v: Vec<f64>) -> Option<f64> {
    if v.is_empty() {
        return None;
    }
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 { v[n / 2] } else { 0.5 * (v[n / 2 - 1] + v[n / 2]) })
}

/// The profile of a run: the initial midpoints of all its beams
/// `beam_midpoints_m` \[m\], its breaks in order of time, the lowest point
/// of the specimen `bottom_z_m` \[m\], the axis through `axis_m` \[m\] and
/// the diameter `diameter_m` \[m\].
pub fn profile(
    beam_midpoints_m: &[[f64; 3]],
    breaks: &[Break],
    bottom_z_m: f64,
    axis_m: [f64; 2],
    diameter_m: f64,
) -> DamageProfile {
    let height = |p: &[f64; 3]| (p[2] - bottom_z_m) / diameter_m;
    let radius = |p: &[f64; 3]| (p[0] - axis_m[0]).hypot(p[1] - axis_m[1]) / diameter_m;
    let layer = |p: &[f64; 3]| ((height(p) * LAYERS as f64).floor().max(0.0) as usize).min(LAYERS - 1);
    let n_first = ((FIRST_BREAKS_FRACTION * breaks.len() as f64).ceil() as usize).min(breaks.len());
    let first = &breaks[..n_first];
    let mut total = [0u64; LAYERS];
    for m in beam_midpoints_m {
        total[layer(m)] += 1;
    }
    let (mut broken, mut bent) = ([0u64; LAYERS], [0u64; LAYERS]);
    for b in breaks {
        let l = layer(&b.initial_midpoint_m);
        broken[l] += 1;
        bent[l] += b.by_bending as u64;
    }
    let ratio = |a: u64, b: u64| if b == 0 { 0.0 } else { a as f64 / b as f64 };
    DamageProfile {
        first_breaks: n_first as u64,
        first_breaks_until_s: first.last().map(|b| b.time_s),
        first_breaks_median_height: median(first.iter().map(|b| height(&b.initial_midpoint_m)).collect()),
        first_breaks_median_radius: median(first.iter().map(|b| radius(&b.initial_midpoint_m)).collect()),
        first_breaks_bending_share: (n_first > 0)
            .then(|| ratio(first.iter().filter(|b| b.by_bending).count() as u64, n_first as u64)),
        kept_fraction_by_layer: (0..LAYERS).map(|l| 1.0 - ratio(broken[l], total[l])).collect(),
        bending_share_by_layer: (0..LAYERS).map(|l| ratio(bent[l], broken[l])).collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn profile_of_a_hand_made_column() {
        // Ten beams up a 1 m column, two per fifth; the three lowest break,
        // the first of them by bending.
        let mids: Vec<[f64; 3]> = (0..10).map(|k| [0.0, 0.0, 0.05 + 0.1 * k as f64]).collect();
        let breaks: Vec<Break> = (0..3)
            .map(|k| Break { time_s: k as f64, initial_midpoint_m: [0.3, 0.4, mids[k][2]], by_bending: k == 0 })
            .collect();
        let p = profile(&mids, &breaks, 0.0, [0.0, 0.0], 1.0);
        assert_eq!(p.first_breaks, 1);
        assert_eq!(p.first_breaks_median_height, Some(0.05));
        assert!((p.first_breaks_median_radius.unwrap() - 0.5).abs() < 1e-15);
        assert_eq!(p.first_breaks_bending_share, Some(1.0));
        assert_eq!(p.kept_fraction_by_layer, vec![0.0, 0.5, 1.0, 1.0, 1.0]);
        assert_eq!(p.bending_share_by_layer[0], 0.5);
        assert_eq!(median(vec![3.0, 1.0, 2.0, 10.0]), Some(2.5));
    }
}
