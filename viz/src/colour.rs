//! How particles and broken beams are coloured.

/// What the particles' colour shows.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum Colouring {
    /// The fragment a particle belongs to; a piece that breaks off gets a
    /// new colour, the larger part keeps the old one.
    #[default]
    Fragment,
    /// Speed |v|, linear from 0 to the impact speed.
    Speed,
    /// Acceleration magnitude |a| (the shock wave), logarithmic over the
    /// four decades below the largest |a| seen so far.
    Acceleration,
}

/// The colours a recording uses (the host passes its own, so pictures and
/// viewer agree).
#[derive(Clone, Debug)]
pub struct Palette {
    /// Categorical colours for fragments, used in turn.
    pub categorical: Vec<[u8; 3]>,
    /// A sequential map of \[0, 1\] (speed, acceleration, time of failure).
    pub sequential: fn(f64) -> [u8; 3],
}

impl Palette {
    /// The categorical colour of label `k`.
    pub fn category(&self, k: u32) -> [u8; 3] {
        if self.categorical.is_empty() {
            return [160, 160, 160];
        }
        self.categorical[k as usize % self.categorical.len()]
    }
}

/// Fragment labels that stay put while the specimen breaks up: each
/// fragment keeps the label its particles had, except that when several
/// fragments come from one, only the heaviest keeps it and the others get
/// new labels. Fragment ranks (by decreasing mass) change as pieces break
/// off; these labels do not.
#[derive(Clone, Debug, Default)]
pub struct FragmentLabels {
    label: Vec<u32>,
    next: u32,
    taken: Vec<bool>,
    inherited: Vec<u32>,
}

impl FragmentLabels {
    /// Labels for `n` particles, all in one piece (label 0).
    pub fn new(n: usize) -> Self {
        Self { label: vec![0; n], next: 1, taken: Vec::new(), inherited: Vec::new() }
    }

    /// The current label of each particle.
    pub fn labels(&self) -> &[u32] {
        &self.label
    }

    /// Updates the labels from `fragment_of` (each particle's fragment
    /// rank, ranks by decreasing mass, `fragments` of them); returns whether
    /// any label changed.
    pub fn update(&mut self, fragment_of: &[u32], fragments: usize) -> bool {
        if fragment_of.len() != self.label.len() {
            *self = Self::new(fragment_of.len());
        }
        // A fragment inherits the label of its lowest-index particle (under
        // pure splitting all its particles share that label).
        self.inherited.clear();
        self.inherited.resize(fragments, u32::MAX);
        for (&f, &l) in fragment_of.iter().zip(&self.label) {
            if let Some(slot) = self.inherited.get_mut(f as usize)
                && *slot == u32::MAX
            {
                *slot = l;
            }
        }
        self.taken.clear();
        self.taken.resize(self.next as usize, false);
        for slot in &mut self.inherited {
            let l = *slot as usize;
            if l < self.taken.len() && !self.taken[l] {
                self.taken[l] = true;
            } else {
                *slot = self.next;
                self.next += 1;
            }
        }
        let mut changed = false;
        for (l, &f) in self.label.iter_mut().zip(fragment_of) {
            let new = self.inherited.get(f as usize).copied().unwrap_or(*l);
            changed |= new != *l;
            *l = new;
        }
        changed
    }
}

/// Position of `value` on a linear scale from 0 to `max`, in \[0, 1\].
pub(crate) fn linear(value: f64, max: f64) -> f64 {
    if max > 0.0 && value.is_finite() { (value / max).clamp(0.0, 1.0) } else { 0.0 }
}

/// Position of `value` on a logarithmic scale over `decades` below `max`,
/// in \[0, 1\] (0 for zero and anything below the range).
pub(crate) fn logarithmic(value: f64, max: f64, decades: f64) -> f64 {
    if !(max > 0.0 && value > 0.0 && value.is_finite()) {
        return 0.0;
    }
    (1.0 + (value / max).log10() / decades).clamp(0.0, 1.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_heavier_part_keeps_its_label_and_a_piece_that_breaks_off_gets_a_new_one() {
        let mut l = FragmentLabels::new(5);
        assert!(!l.update(&[0, 0, 0, 0, 0], 1));
        // Particles 0 and 1 break off; the rest (rank 0) keeps label 0.
        assert!(l.update(&[1, 1, 0, 0, 0], 2));
        assert_eq!(l.labels(), &[1, 1, 0, 0, 0]);
        // The big piece splits again; ranks reorder, labels stay.
        assert!(l.update(&[0, 0, 2, 1, 1], 3));
        assert_eq!(l.labels(), &[1, 1, 2, 0, 0]);
        assert!(!l.update(&[0, 0, 2, 1, 1], 3));
    }

    #[test]
    fn scales_clamp_to_the_unit_interval() {
        assert_eq!(linear(5.0, 10.0), 0.5);
        assert_eq!(linear(20.0, 10.0), 1.0);
        assert_eq!(linear(1.0, 0.0), 0.0);
        assert_eq!(logarithmic(1e6, 1e6, 4.0), 1.0);
        assert!((logarithmic(1e4, 1e6, 4.0) - 0.5).abs() < 1e-12);
        assert_eq!(logarithmic(1.0, 1e6, 4.0), 0.0);
        assert_eq!(logarithmic(0.0, 1e6, 4.0), 0.0);
    }
}
