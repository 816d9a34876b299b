//! Fragments as connected components over intact beams, and the mass
//! moments, on constructed cases with known answers (docs/model.md, "Analysis").

use shatter_host::analysis::moments::{mass_moments, moment};
use shatter_host::analysis::{AnalysisError, FragmentInput, find_fragments};

/// A cubic `n x n x n` lattice of particles (spacing `a` \[m\], offset by
/// `origin`) with beams between lattice neighbours; particle indices start
/// at `first`.
fn lattice(n: u32, a: f64, origin: [f64; 3], first: u32) -> (Vec<[f64; 3]>, Vec<(u32, u32)>) {
    let index = |i: u32, j: u32, k: u32| first + (i * n + j) * n + k;
    let mut x = Vec::new();
    let mut beams = Vec::new();
    for i in 0..n {
        for j in 0..n {
            for k in 0..n {
                x.push([origin[0] + a * i as f64, origin[1] + a * j as f64, origin[2] + a * k as f64]);
                if i + 1 < n {
                    beams.push((index(i, j, k), index(i + 1, j, k)));
                }
                if j + 1 < n {
                    beams.push((index(i, j, k), index(i, j + 1, k)));
                }
                if k + 1 < n {
                    beams.push((index(i, j, k), index(i, j, k + 1)));
                }
            }
        }
    }
    (x, beams)
}

struct TwoClusters {
    masses: Vec<f64>,
    positions: Vec<[f64; 3]>,
    velocities: Vec<[f64; 3]>,
    beams: Vec<(u32, u32)>,
    /// The one beam joining them (last in `beams`).
    bridge: (u32, u32),
}

/// Two 3x3x3 clusters 1 cm apart, one moving up and one down, with
/// bidisperse masses, joined by a single beam between facing corners.
fn two_clusters() -> TwoClusters {
    let (mut positions, mut beams) = lattice(3, 5e-4, [0.0; 3], 0);
    let (x2, b2) = lattice(3, 5e-4, [1e-2, 0.0, 0.0], 27);
    positions.extend(x2);
    beams.extend(b2);
    let masses: Vec<f64> = (0..54).map(|i| if i % 2 == 0 { 1.963e-7 } else { 1.683e-7 }).collect();
    let velocities: Vec<[f64; 3]> = (0..54).map(|i| if i < 27 { [0.0, 0.0, 1.0] } else { [0.0, 0.0, -2.0] }).collect();
    // Corner (2,0,0) of the first cluster, index 18, to corner (0,0,0) of the second, 27.
    let bridge = (18, 27);
    beams.push(bridge);
    TwoClusters { masses, positions, velocities, beams, bridge }
}

fn input<'a>(c: &'a TwoClusters, beams: &'a [(u32, u32)]) -> FragmentInput<'a> {
    FragmentInput {
        masses: &c.masses,
        positions: &c.positions,
        velocities: &c.velocities,
        intact_beams: beams,
        effective_density_kg_m3: 1920.0,
    }
}

#[test]
fn two_clusters_joined_by_one_beam_are_one_fragment_and_two_after_it_breaks() {
    let c = two_clusters();
    let joined = find_fragments(&input(&c, &c.beams)).unwrap();
    assert_eq!(joined.fragments.len(), 1);
    assert_eq!(joined.fragments[0].particle_count, 54);
    assert!(joined.particle_fragment.iter().all(|&f| f == 0));

    let broken: Vec<(u32, u32)> = c.beams.iter().copied().filter(|&b| b != c.bridge).collect();
    let split = find_fragments(&input(&c, &broken)).unwrap();
    assert_eq!(split.fragments.len(), 2);
    for f in &split.fragments {
        assert_eq!(f.particle_count, 27);
    }
    // Each cluster's particles share one label, different from the other's.
    let (a, b) = (split.particle_fragment[0], split.particle_fragment[27]);
    assert_ne!(a, b);
    assert!(split.particle_fragment[..27].iter().all(|&f| f == a));
    assert!(split.particle_fragment[27..].iter().all(|&f| f == b));
    // Largest first: 14 heavy particles in the first cluster, 13 in the second.
    let first = &split.fragments[a as usize];
    assert!(split.fragments[0].mass_kg >= split.fragments[1].mass_kg);
    assert!((first.velocity_m_s[2] - 1.0).abs() < 1e-12);
    assert!((split.fragments[b as usize].velocity_m_s[2] + 2.0).abs() < 1e-12);
    assert!((split.fragments[b as usize].centre_of_mass_m[0] - (1e-2 + 5e-4)).abs() < 2e-5);
}

#[test]
fn fragment_masses_sum_to_the_total() {
    let c = two_clusters();
    let total: f64 = c.masses.iter().sum();
    // Break every third beam: many fragments, among them isolated particles.
    let some: Vec<(u32, u32)> =
        c.beams.iter().copied().enumerate().filter(|(i, _)| i % 3 != 0).map(|(_, b)| b).collect();
    for beams in [&c.beams[..], &some[..], &[][..]] {
        let f = find_fragments(&input(&c, beams)).unwrap();
        let sum: f64 = f.fragments.iter().map(|f| f.mass_kg).sum();
        assert!((sum - total).abs() <= 1e-12 * total, "{sum} vs {total}");
        let count: u64 = f.fragments.iter().map(|f| f.particle_count).sum();
        assert_eq!(count, 54);
    }
}

#[test]
fn isolated_particles_are_fragments() {
    let c = two_clusters();
    let f = find_fragments(&input(&c, &[])).unwrap();
    assert_eq!(f.fragments.len(), 54);
    assert!(f.fragments.iter().all(|f| f.particle_count == 1));
    // Sorted by decreasing mass.
    assert!(f.fragments.windows(2).all(|w| w[0].mass_kg >= w[1].mass_kg));
}

#[test]
fn the_result_does_not_depend_on_beam_order() {
    let c = two_clusters();
    let some: Vec<(u32, u32)> =
        c.beams.iter().copied().enumerate().filter(|(i, _)| i % 4 != 1).map(|(_, b)| b).collect();
    let mut reversed: Vec<(u32, u32)> = some.iter().rev().map(|&(i, j)| (j, i)).collect();
    reversed.rotate_left(7);
    assert_eq!(find_fragments(&input(&c, &some)).unwrap(), find_fragments(&input(&c, &reversed)).unwrap());
}

#[test]
fn mismatched_lengths_and_bad_masses_are_errors() {
    let c = two_clusters();
    let mut bad = input(&c, &c.beams);
    bad.velocities = &c.velocities[..10];
    assert_eq!(
        find_fragments(&bad),
        Err(AnalysisError::LengthMismatch { what: "velocities", expected: 54, found: 10 })
    );
    let mut masses = c.masses.clone();
    masses[3] = f64::NAN;
    let mut bad = input(&c, &c.beams);
    bad.masses = &masses;
    assert!(matches!(find_fragments(&bad), Err(AnalysisError::InvalidValue { .. })));
}

#[test]
fn moments_by_hand() {
    // Mass fractions 0.5, 0.2, 0.2, 0.1 (in kg of a 10 kg specimen).
    let masses = [2.0, 5.0, 1.0, 2.0];
    let m = mass_moments(&masses, 10.0);
    assert_eq!(m.fragments, 4);
    assert_eq!(m.largest_mass_fraction, 0.5);
    assert_eq!(m.second_largest_mass_fraction, 0.2);
    // M_1 = 0.2 + 0.1 + 0.2 = 0.5; M_2 = 0.04 + 0.01 + 0.04 = 0.09.
    assert!((m.m1 - 0.5).abs() < 1e-15);
    assert!((m.m2 - 0.09).abs() < 1e-15);
    assert!((m.mean_fragment_mass_m2_m1 - 0.18).abs() < 1e-15);
    // M_0 counts the fragments but the largest; M_3 = 0.008 + 0.001 + 0.008.
    let fractions = [0.2, 0.5, 0.1, 0.2];
    assert_eq!(moment(&fractions, 0.0), 3.0);
    assert!((moment(&fractions, 3.0) - 0.017).abs() < 1e-15);
}

#[test]
fn moments_of_tied_and_single_fragments() {
    // Two equal largest: only one is excluded, the other is the second.
    let m = mass_moments(&[4.0, 4.0, 2.0], 10.0);
    assert_eq!((m.largest_mass_fraction, m.second_largest_mass_fraction), (0.4, 0.4));
    assert!((m.m1 - 0.6).abs() < 1e-15);
    assert!((m.m2 - 0.2).abs() < 1e-15);
    // One fragment: nothing is left once the largest is excluded.
    let one = mass_moments(&[10.0], 10.0);
    assert_eq!((one.largest_mass_fraction, one.second_largest_mass_fraction, one.m1), (1.0, 0.0, 0.0));
    assert_eq!(one.mean_fragment_mass_m2_m1, 0.0);
}
