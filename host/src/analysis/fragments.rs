//! Fragments: connected components of particles over the intact beams
//! (docs/model.md, "Analysis"). Contacts do not join particles; a particle without intact
//! beams is a fragment of its own.

use serde::{Deserialize, Serialize};

use super::AnalysisError;

/// The end state of one run, as the fragment search needs it. Particle `i`
/// is `masses[i]`, `positions[i]`, `velocities[i]`.
#[derive(Clone, Copy, Debug)]
pub struct FragmentInput<'a> {
    /// Particle masses \[kg\].
    pub masses: &'a [f64],
    /// Particle positions \[m\].
    pub positions: &'a [[f64; 3]],
    /// Particle velocities \[m/s\].
    pub velocities: &'a [[f64; 3]],
    /// Particle index pairs of the beams that are still intact.
    pub intact_beams: &'a [(u32, u32)],
    /// `rho_eff = M_tot / V_specimen` \[kg/m^3\]: the density that gives the
    /// whole specimen its own diameter as equivalent diameter.
    pub effective_density_kg_m3: f64,
}

/// One fragment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Fragment {
    /// Sum of its particle masses \[kg\].
    pub mass_kg: f64,
    /// Number of particles.
    pub particle_count: u64,
    /// Centre of mass \[m\].
    pub centre_of_mass_m: [f64; 3],
    /// Velocity of the centre of mass \[m/s\].
    pub velocity_m_s: [f64; 3],
    /// Diameter of the sphere of density `rho_eff` with the fragment's mass
    /// \[m\].
    pub equivalent_diameter_m: f64,
}

/// The fragments of one state and which fragment each particle belongs to.
#[derive(Clone, Debug, PartialEq)]
pub struct Fragmentation {
    /// Fragments by decreasing mass; equal masses in the order of their
    /// lowest particle index.
    pub fragments: Vec<Fragment>,
    /// For each particle, the index of its fragment in `fragments`.
    pub particle_fragment: Vec<u32>,
}

/// The diameter of a sphere of `mass_kg` \[kg\] at `density_kg_m3`
/// \[kg/m^3\], in \[m\].
pub fn equivalent_diameter(mass_kg: f64, density_kg_m3: f64) -> f64 {
    (6.0 * mass_kg / (std::f64::consts::PI * density_kg_m3)).cbrt()
}

/// Union-find with path halving and union by size.
struct DisjointSets {
    parent: Vec<u32>,
    size: Vec<u32>,
}

impl DisjointSets {
    fn new(n: usize) -> Self {
        Self { parent: (0..n as u32).collect(), size: vec![1; n] }
    }

    fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let grand = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = grand;
            i = grand;
        }
        i
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra == rb {
            return;
        }
        let (big, small) = if self.size[ra as usize] >= self.size[rb as usize] { (ra, rb) } else { (rb, ra) };
        self.parent[small as usize] = big;
        self.size[big as usize] += self.size[small as usize];
    }
}

fn check_input(input: &FragmentInput<'_>) -> Result<(), AnalysisError> {
    let n = input.masses.len();
    for (what, found) in [("positions", input.positions.len()), ("velocities", input.velocities.len())] {
        if found != n {
            return Err(AnalysisError::LengthMismatch { what, expected: n, found });
        }
    }
    if n > u32::MAX as usize {
        return Err(AnalysisError::LengthMismatch { what: "masses", expected: u32::MAX as usize, found: n });
    }
    if let Some(&m) = input.masses.iter().find(|m| !(m.is_finite() && **m > 0.0)) {
        return Err(AnalysisError::InvalidValue { what: "particle mass [kg]", value: m });
    }
    let d = input.effective_density_kg_m3;
    if !(d.is_finite() && d > 0.0) {
        return Err(AnalysisError::InvalidValue { what: "effective density [kg/m^3]", value: d });
    }
    for (beam, &(i, j)) in input.intact_beams.iter().enumerate() {
        for particle in [i, j] {
            if particle as usize >= n {
                return Err(AnalysisError::BeamOutOfRange { beam, particle, particles: n });
            }
        }
    }
    Ok(())
}

/// The fragments of `input`: connected components over its intact beams.
///
/// Sums run in particle index order, so the result does not depend on the
/// beam order.
pub fn find_fragments(input: &FragmentInput<'_>) -> Result<Fragmentation, AnalysisError> {
    check_input(input)?;
    let n = input.masses.len();
    let mut sets = DisjointSets::new(n);
    for &(i, j) in input.intact_beams {
        sets.union(i, j);
    }

    // Components numbered by their lowest particle index.
    const NONE: u32 = u32::MAX;
    let mut component_of_root = vec![NONE; n];
    let mut component = Vec::with_capacity(n);
    let mut sums: Vec<(f64, u64, [f64; 3], [f64; 3])> = Vec::new();
    for (i, (&mi, (x, v))) in input.masses.iter().zip(input.positions.iter().zip(input.velocities)).enumerate() {
        let root = sets.find(i as u32) as usize;
        if component_of_root[root] == NONE {
            component_of_root[root] = sums.len() as u32;
            sums.push((0.0, 0, [0.0; 3], [0.0; 3]));
        }
        let c = component_of_root[root];
        component.push(c);
        let (m, count, mx, mv) = &mut sums[c as usize];
        *m += mi;
        *count += 1;
        for k in 0..3 {
            mx[k] += mi * x[k];
            mv[k] += mi * v[k];
        }
    }

    let mut order: Vec<usize> = (0..sums.len()).collect();
    // Stable: equal masses keep the order of their lowest particle index.
    order.sort_by(|&a, &b| sums[b].0.total_cmp(&sums[a].0));
    let mut rank = vec![0u32; sums.len()];
    for (r, &c) in order.iter().enumerate() {
        rank[c] = r as u32;
    }
    let fragments = order
        .iter()
        .map(|&c| {
            let (m, count, mx, mv) = sums[c];
            Fragment {
                mass_kg: m,
                particle_count: count,
                centre_of_mass_m: mx.map(|s| s / m),
                velocity_m_s: mv.map(|s| s / m),
                equivalent_diameter_m: equivalent_diameter(m, input.effective_density_kg_m3),
            }
        })
        .collect();
    let particle_fragment = component.iter().map(|&c| rank[c as usize]).collect();
    Ok(Fragmentation { fragments, particle_fragment })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn input<'a>(m: &'a [f64], x: &'a [[f64; 3]], v: &'a [[f64; 3]], b: &'a [(u32, u32)]) -> FragmentInput<'a> {
        FragmentInput { masses: m, positions: x, velocities: v, intact_beams: b, effective_density_kg_m3: 1000.0 }
    }

    #[test]
    fn union_find_joins_chains_in_any_order() {
        let mut s = DisjointSets::new(6);
        for (a, b) in [(4, 5), (0, 1), (3, 4), (1, 2)] {
            s.union(a, b);
        }
        assert_eq!(s.find(0), s.find(2));
        assert_eq!(s.find(3), s.find(5));
        assert_ne!(s.find(0), s.find(3));
    }

    #[test]
    fn centre_of_mass_and_velocity_are_mass_weighted() {
        let m = [1.0, 3.0];
        let x = [[0.0, 0.0, 0.0], [4.0, 0.0, 0.0]];
        let v = [[0.0, 0.0, 4.0], [0.0, 0.0, 0.0]];
        let f = find_fragments(&input(&m, &x, &v, &[(1, 0)])).unwrap();
        assert_eq!(f.fragments.len(), 1);
        assert_eq!(f.fragments[0].centre_of_mass_m, [3.0, 0.0, 0.0]);
        assert_eq!(f.fragments[0].velocity_m_s, [0.0, 0.0, 1.0]);
        let d = f.fragments[0].equivalent_diameter_m;
        assert!((std::f64::consts::PI / 6.0 * d.powi(3) * 1000.0 - 4.0).abs() < 1e-12);
    }

    #[test]
    fn bad_beam_index_is_an_error() {
        let m = [1.0];
        let x = [[0.0; 3]];
        let r = find_fragments(&input(&m, &x, &x, &[(0, 7)]));
        assert_eq!(r, Err(AnalysisError::BeamOutOfRange { beam: 0, particle: 7, particles: 1 }));
    }
}
