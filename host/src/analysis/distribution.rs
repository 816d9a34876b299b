//! The fragment mass distribution `F(m)` on logarithmic bins and the
//! mass-weighted cumulative size distribution `Q3(s)` (docs/model.md, "Analysis").
//!
//! Masses here are mass fractions `m = m_f / M_tot`. The bin edges are
//! `m_p 10^(b/n)` with `m_p` the mean particle mass fraction and `n` bins per
//! decade, each moved down to the nearest half-integer particle count
//! (`(k + 1/2) m_p`), duplicates dropped, starting at `m_p / 2`. So at the
//! low end, where a decade holds fewer than `n` integer counts, every bin
//! holds whole particle counts (the first bin exactly the single particles),
//! and higher up the bins are logarithmic to within half a particle.

use serde::{Deserialize, Serialize};

/// Logarithmic bins over mass fractions.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassBins {
    /// Mean particle mass over `M_tot`: the unit of the low-end edges.
    pub particle_mass_fraction: f64,
    /// Bin edges, increasing (one more than bins).
    pub edges: Vec<f64>,
    /// Representative mass fraction of each bin: the particle count times
    /// `m_p` for a bin that holds a single count, else the geometric mean of
    /// its edges (exact for the slope of a power law).
    pub centres: Vec<f64>,
}

impl MassBins {
    /// Bins from `m_p / 2` up to at least `max_mass_fraction`, with
    /// `bins_per_decade` bins per decade (edges snapped to half-integer
    /// particle counts, see the module documentation).
    pub fn new(particle_mass_fraction: f64, bins_per_decade: usize, max_mass_fraction: f64) -> Self {
        let n = bins_per_decade.max(1) as f64;
        let top = max_mass_fraction.max(1.0) / particle_mass_fraction;
        let mut edges_counts = vec![0.5];
        let mut b = 1.0;
        while *edges_counts.last().expect("non-empty") <= top {
            let edge = 10f64.powf(b / n).floor() + 0.5;
            if edge > *edges_counts.last().expect("non-empty") {
                edges_counts.push(edge);
            }
            b += 1.0;
        }
        let centres = edges_counts
            .windows(2)
            .map(|w| if w[1] - w[0] == 1.0 { w[0] + 0.5 } else { (w[0] * w[1]).sqrt() } * particle_mass_fraction)
            .collect();
        let edges = edges_counts.iter().map(|e| e * particle_mass_fraction).collect();
        Self { particle_mass_fraction, edges, centres }
    }

    /// Number of bins.
    pub fn len(&self) -> usize {
        self.centres.len()
    }

    /// Whether there are no bins.
    pub fn is_empty(&self) -> bool {
        self.centres.is_empty()
    }

    /// Width of bin `b` in mass fraction.
    pub fn width(&self, b: usize) -> f64 {
        self.edges[b + 1] - self.edges[b]
    }

    /// The bin holding mass fraction `m` (`edges[b] <= m < edges[b + 1]`);
    /// values outside the edges go to the first or last bin.
    pub fn bin_of(&self, m: f64) -> usize {
        let above = self.edges.partition_point(|&e| e <= m);
        above.clamp(1, self.len()) - 1
    }

    /// Fragment counts per bin of the mass fractions `masses`.
    pub fn histogram(&self, masses: impl IntoIterator<Item = f64>) -> Vec<u64> {
        let mut counts = vec![0u64; self.len()];
        for m in masses {
            counts[self.bin_of(m)] += 1;
        }
        counts
    }
}

/// `F(m)`: the fraction of fragments per unit mass fraction, pooled over
/// realizations, `F_b = n_b / (N Δm_b)`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MassDistribution {
    /// The bins.
    pub bins: MassBins,
    /// Fragments in each bin, all realizations together.
    pub fragments_per_bin: Vec<u64>,
    /// Fragments of all realizations.
    pub fragments: u64,
    /// `F_b`, a probability density over the mass fraction (dimensionless).
    pub density: Vec<f64>,
}

impl MassDistribution {
    /// `F(m)` from pooled bin counts.
    pub fn from_counts(bins: MassBins, fragments_per_bin: Vec<u64>) -> Self {
        let fragments: u64 = fragments_per_bin.iter().sum();
        let density = fragments_per_bin
            .iter()
            .enumerate()
            .map(|(b, &n)| if fragments == 0 { 0.0 } else { n as f64 / (fragments as f64 * bins.width(b)) })
            .collect();
        Self { bins, fragments_per_bin, fragments, density }
    }

    /// `(centre, F)` of the non-empty bins whose centre lies in `[lo, hi]`.
    pub fn points_in(&self, lo: f64, hi: f64) -> Vec<(f64, f64)> {
        self.bins
            .centres
            .iter()
            .zip(&self.density)
            .filter(|&(&m, &f)| f > 0.0 && (lo..=hi).contains(&m))
            .map(|(&m, &f)| (m, f))
            .collect()
    }
}

/// One fragment as `Q3` sees it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SizeSample {
    /// `s_f`: equivalent diameter over the specimen diameter.
    pub size: f64,
    /// Mass weight: the fragment's mass fraction divided by the number of
    /// realizations pooled, so that all weights sum to 1.
    pub weight: f64,
}

/// `Q3(s)`: the mass fraction in fragments of normalised size `<= s`,
/// pooled over realizations with equal weight each.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SizeDistribution {
    /// Distinct normalised sizes `s`, increasing.
    pub size: Vec<f64>,
    /// `Q3` at each size (right-continuous: including fragments of that
    /// size).
    pub q3: Vec<f64>,
    /// `Q3` halfway up the step at each size (Hazen plotting position),
    /// the points the linearised Weibull fit uses.
    pub q3_midstep: Vec<f64>,
}

impl SizeDistribution {
    /// `Q3` of `samples` (any order).
    pub fn new(samples: &[SizeSample]) -> Self {
        let mut sorted = samples.to_vec();
        sorted.sort_by(|a, b| a.size.total_cmp(&b.size));
        let total: f64 = sorted.iter().map(|s| s.weight).sum();
        let (mut size, mut q3, mut q3_midstep) = (Vec::new(), Vec::new(), Vec::new());
        let mut below = 0.0;
        let mut i = 0;
        while i < sorted.len() {
            let s = sorted[i].size;
            let mut step = 0.0;
            while i < sorted.len() && sorted[i].size == s {
                step += sorted[i].weight;
                i += 1;
            }
            size.push(s);
            q3_midstep.push((below + 0.5 * step) / total);
            below += step;
            q3.push(below / total);
        }
        Self { size, q3, q3_midstep }
    }

    /// At most about `max_points` of the points (0: all): the first, the
    /// last, and each where `Q3` passes a new multiple of `1 / max_points`.
    /// For storing and plotting; fit the full distribution.
    pub fn thinned(&self, max_points: usize) -> Self {
        if max_points == 0 || self.size.len() <= max_points {
            return self.clone();
        }
        let level = |q: f64| (q * max_points as f64).floor();
        let last = self.size.len() - 1;
        let mut keep = vec![0];
        for i in 1..=last {
            if i == last || level(self.q3[i]) > level(self.q3[*keep.last().expect("non-empty")]) {
                keep.push(i);
            }
        }
        let pick = |v: &[f64]| keep.iter().map(|&i| v[i]).collect();
        Self { size: pick(&self.size), q3: pick(&self.q3), q3_midstep: pick(&self.q3_midstep) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn low_end_bins_hold_whole_particle_counts() {
        let bins = MassBins::new(1e-3, 10, 1.0);
        let counts: Vec<f64> = bins.edges.iter().map(|e| e / 1e-3).collect();
        assert_eq!(&counts[..4], &[0.5, 1.5, 2.5, 3.5]);
        for e in &counts {
            assert!((e - 0.5 - (e - 0.5).round()).abs() < 1e-9, "edge {e} is not a half-integer count");
        }
        assert!(*bins.edges.last().unwrap() >= 1.0);
        assert_eq!(bins.centres[0], 1e-3);
        assert_eq!(bins.bin_of(1e-3), 0);
        assert_eq!(bins.bin_of(2e-3), 1);
    }

    #[test]
    fn density_integrates_to_one() {
        let bins = MassBins::new(1e-4, 8, 1.0);
        let masses = (1..2000).map(|k| k as f64 * 1e-4 * 0.97);
        let d = MassDistribution::from_counts(bins.clone(), bins.histogram(masses));
        let integral: f64 = d.density.iter().enumerate().map(|(b, f)| f * d.bins.width(b)).sum();
        assert!((integral - 1.0).abs() < 1e-12);
        assert_eq!(d.fragments, 1999);
    }

    #[test]
    fn q3_steps_group_equal_sizes() {
        let s = |size, weight| SizeSample { size, weight };
        let q = SizeDistribution::new(&[s(0.5, 0.5), s(0.1, 0.25), s(0.1, 0.25)]);
        assert_eq!(q.size, vec![0.1, 0.5]);
        assert_eq!(q.q3, vec![0.5, 1.0]);
        assert_eq!(q.q3_midstep, vec![0.25, 0.75]);
    }

    #[test]
    fn thinning_keeps_the_ends_and_the_big_steps() {
        let mut samples: Vec<SizeSample> =
            (1..=1000).map(|i| SizeSample { size: i as f64 * 1e-4, weight: 1e-4 }).collect();
        samples.push(SizeSample { size: 0.5, weight: 0.9 });
        let q = SizeDistribution::new(&samples);
        let t = q.thinned(20);
        assert!(t.size.len() <= 22, "{} points", t.size.len());
        assert_eq!((t.size[0], *t.size.last().unwrap()), (q.size[0], 0.5));
        assert_eq!(*t.q3.last().unwrap(), 1.0);
        assert!(t.q3.windows(2).all(|w| w[0] <= w[1]));
        assert_eq!(q.thinned(0), q);
    }
}
