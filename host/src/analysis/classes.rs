//! The fragments of one realization sorted into the three classes that tell
//! the damage regime from fragmentation (docs/model.md, "Analysis"): single
//! particles (the crushed zone's debris: \[W08\]'s "unnatural strongly
//! fragmented cone of numerous single element fragments" is what a model
//! gets wrong when they carry much mass), the intermediate fragments of the
//! power-law range (from `power_law_min_particles` particles up to
//! `power_law_max_mass_fraction` of the mass), and the large fragments
//! above `large_fragment_mass_fraction` (a damaged but whole sphere has one,
//! a fragmented one a few wedges). Masses are fractions of the specimen
//! mass.

use serde::{Deserialize, Serialize};

use super::Fragment;

/// Where the mass of one realization lies, by fragment class.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct FragmentClasses {
    /// Mass in fragments of one particle over the specimen mass \[-\].
    pub single_particle_mass_fraction: f64,
    /// Fragments of one particle.
    pub single_particles: u64,
    /// Mass in fragments of at least `min_particles` particles and at most
    /// `max_mass_fraction` of the mass (the power-law range), over the
    /// specimen mass \[-\].
    pub intermediate_mass_fraction: f64,
    /// Fragments in the power-law range.
    pub intermediate_fragments: u64,
    /// Mass in fragments above `large_mass_fraction` of the specimen mass,
    /// over the specimen mass \[-\].
    pub large_mass_fraction: f64,
    /// Fragments above `large_mass_fraction` of the specimen mass.
    pub large_fragments: u64,
}

/// The class bounds.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ClassBounds {
    /// Smallest particle count of the intermediate class.
    pub min_particles: u64,
    /// Largest mass fraction of the intermediate class \[-\].
    pub max_mass_fraction: f64,
    /// Mass fraction above which a fragment is large \[-\].
    pub large_mass_fraction: f64,
}

/// The classes of `fragments` of a specimen of `total_mass_kg` \[kg\].
pub fn classify(fragments: &[Fragment], total_mass_kg: f64, bounds: ClassBounds) -> FragmentClasses {
    let mut c = FragmentClasses::default();
    for f in fragments {
        let m = f.mass_kg / total_mass_kg;
        if f.particle_count == 1 {
            c.single_particles += 1;
            c.single_particle_mass_fraction += m;
        }
        if f.particle_count >= bounds.min_particles && m <= bounds.max_mass_fraction {
            c.intermediate_fragments += 1;
            c.intermediate_mass_fraction += m;
        }
        if m > bounds.large_mass_fraction {
            c.large_fragments += 1;
            c.large_mass_fraction += m;
        }
    }
    c
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fragment(mass_kg: f64, particle_count: u64) -> Fragment {
        Fragment {
            mass_kg,
            particle_count,
            centre_of_mass_m: [0.0; 3],
            velocity_m_s: [0.0; 3],
            equivalent_diameter_m: 1e-3,
        }
    }

    #[test]
    fn each_fragment_lands_in_its_class() {
        // A whole sphere of 100 particles of 1 g minus its crushed cap: one
        // of 80 particles, a piece of 10, a pair and eight singles.
        let mut f = vec![fragment(80e-3, 80), fragment(10e-3, 10), fragment(2e-3, 2)];
        f.extend((0..8).map(|_| fragment(1e-3, 1)));
        let bounds = ClassBounds { min_particles: 5, max_mass_fraction: 1.0 / 40.0, large_mass_fraction: 0.05 };
        let c = classify(&f, 0.1, bounds);
        assert_eq!((c.single_particles, c.intermediate_fragments, c.large_fragments), (8, 0, 2));
        assert!((c.single_particle_mass_fraction - 0.08).abs() < 1e-12);
        assert!((c.large_mass_fraction - 0.9).abs() < 1e-12);
        // With the intermediate class up to 1/5, the piece of 10 joins it.
        let c = classify(&f, 0.1, ClassBounds { max_mass_fraction: 0.2, ..bounds });
        assert_eq!(c.intermediate_fragments, 1);
        assert!((c.intermediate_mass_fraction - 0.1).abs() < 1e-12);
    }
}
