//! The beam network (docs/model.md, "Specimen", step 3): every edge of the
//! Delaunay tetrahedralisation of the particle centres becomes a beam, not only the
//! touching pairs. With a size ratio of 0.95 a weighted (power) diagram is
//! unnecessary. A cut-off drops edges longer than a given length (by default
//! 1.345 D_max, `SpecimenParams::beam_cutoff`).

use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

use super::Error;
use crate::delaunay::tetrahedralize;

/// Thresholds of a beam during preparation: it cannot break.
pub const UNBREAKABLE: f64 = 1e300;

/// The beams of a cluster.
#[derive(Clone, Debug, PartialEq)]
pub struct Network {
    /// Beams sorted by (i, j), i < j, reference state = the current
    /// geometry, unbreakable.
    pub beams: Vec<BeamInit>,
    /// Delaunay edges before the cut-off.
    pub edges: usize,
}

/// The Delaunay beams between `particles`, without those longer than
/// `max_length` \[m\] when given. Each beam's reference state is the current
/// configuration (`BeamReference::from_state`), so the network starts
/// stress-free.
pub fn beams(particles: &[ParticleInit], max_length: Option<f64>) -> Result<Network, Error> {
    let points: Vec<[f64; 3]> = particles.iter().map(|p| [p.position.x, p.position.y, p.position.z]).collect();
    let delaunay = tetrahedralize(&points).map_err(Error::Delaunay)?;
    let edges = delaunay.edges();
    let count = edges.len();
    let beams = edges
        .into_iter()
        .filter_map(|(i, j)| {
            let (a, b) = (&particles[i as usize], &particles[j as usize]);
            let reference =
                BeamReference::from_state(a.position, b.position, a.orientation, b.orientation, a.radius, b.radius);
            match max_length {
                Some(l) if reference.l0 > l => None,
                _ => Some(BeamInit { i, j, reference, eps_th: UNBREAKABLE, theta_th: UNBREAKABLE }),
            }
        })
        .collect();
    Ok(Network { beams, edges: count })
}

#[cfg(test)]
mod tests {
    use super::*;
    use shatter_kernel::math::Vec3;

    fn cube() -> Vec<ParticleInit> {
        let mut ps = Vec::new();
        for [x, y, z] in [[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.0, 1.0, 0.2], [0.1, 0.0, 1.0], [1.0, 1.0, 1.1]] {
            ps.push(ParticleInit::sphere(Vec3::new(x, y, z) * 5e-4, 2.5e-4, 3000.0));
        }
        ps
    }

    #[test]
    fn every_edge_is_a_sorted_unbreakable_stress_free_beam() {
        let ps = cube();
        let n = beams(&ps, None).unwrap();
        assert_eq!(n.edges, n.beams.len());
        assert!(n.beams.windows(2).all(|w| (w[0].i, w[0].j) < (w[1].i, w[1].j)));
        for b in &n.beams {
            assert!(b.i < b.j);
            let d = (ps[b.j as usize].position - ps[b.i as usize].position).norm();
            assert_eq!(b.reference.l0, d);
            assert_eq!(b.eps_th, UNBREAKABLE);
        }
    }

    #[test]
    fn the_cut_off_drops_long_edges() {
        let ps = cube();
        let all = beams(&ps, None).unwrap();
        let cut = beams(&ps, Some(6e-4)).unwrap();
        assert_eq!(cut.edges, all.edges);
        assert!(cut.beams.len() < all.beams.len());
        assert!(cut.beams.iter().all(|b| b.reference.l0 <= 6e-4));
    }
}
