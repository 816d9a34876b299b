//! Trim (docs/model.md, "Specimen", step 6): the specimen is cut from the reset cluster,
//! whose centre of mass is at the origin. A particle stays when it lies
//! wholly inside the shape (|x| <= D/2 - R_p for the sphere, |x_k| <=
//! L_k/2 - R_p on every axis for the bar); beams to removed particles go.
//! The cluster is larger than the specimen, so its distorted hull edges are
//! discarded.
//!
//! The kept particles are renumbered along a Morton (Z-order) curve of
//! their positions, so that particles near in space are near in memory and
//! the beams, sorted by (i, j), are visited near-sequentially by the force
//! loop. Every beam's reference is then formed for its new (i < j) order,
//! and its Weibull thresholds are drawn from its final id.

use shatter_kernel::math::Vec3;
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};
use shatter_kernel::weibull::{WeibullParams, thresholds_for};

use super::Shape;

/// Whether a particle at `x` \[m\] of radius `r` \[m\] lies inside `shape`
/// centred on the origin.
pub fn inside(shape: &Shape, x: &Vec3, r: f64) -> bool {
    match *shape {
        Shape::Sphere { diameter } => x.norm() <= 0.5 * diameter - r,
        Shape::Bar { size } => (0..3).all(|k| x[k].abs() <= 0.5 * size[k] - r),
    }
}

/// Interleaves the low 21 bits of three coordinates.
fn morton(c: [u64; 3]) -> u64 {
    fn spread(mut v: u64) -> u64 {
        v &= 0x1f_ffff;
        v = (v | v << 32) & 0x1f_0000_0000_ffff;
        v = (v | v << 16) & 0x1f_0000_ff00_00ff;
        v = (v | v << 8) & 0x100f_00f0_0f00_f00f;
        v = (v | v << 4) & 0x10c3_0c30_c30c_30c3;
        v = (v | v << 2) & 0x1249_2492_4924_9249;
        v
    }
    spread(c[0]) | spread(c[1]) << 1 | spread(c[2]) << 2
}

/// The particle order along the Morton curve (ties by index).
fn morton_order(particles: &[ParticleInit]) -> Vec<usize> {
    let (mut lo, mut hi) = (Vec3::repeat(f64::INFINITY), Vec3::repeat(f64::NEG_INFINITY));
    for p in particles {
        lo = lo.inf(&p.position);
        hi = hi.sup(&p.position);
    }
    let extent = (hi - lo).max();
    let scale = if extent > 0.0 { ((1u64 << 21) - 1) as f64 / extent } else { 0.0 };
    let key = |p: &ParticleInit| morton([0, 1, 2].map(|k| ((p.position[k] - lo[k]) * scale) as u64));
    let mut order: Vec<usize> = (0..particles.len()).collect();
    order.sort_by_key(|&i| (key(&particles[i]), i));
    order
}

/// The specimen cut from the reset cluster (centred on the origin):
/// particles inside `shape` in Morton order, the beams between them sorted
/// by (i, j) with i < j and their references formed in that order. The
/// thresholds are left as they were (see [`draw_thresholds`]).
pub fn trim(particles: &[ParticleInit], beams: &[BeamInit], shape: &Shape) -> (Vec<ParticleInit>, Vec<BeamInit>) {
    let kept: Vec<ParticleInit> = particles.iter().filter(|p| inside(shape, &p.position, p.radius)).copied().collect();
    let old_of_kept: Vec<usize> =
        (0..particles.len()).filter(|&i| inside(shape, &particles[i].position, particles[i].radius)).collect();
    let order = morton_order(&kept);
    let mut new_index = vec![u32::MAX; particles.len()];
    for (new, &k) in order.iter().enumerate() {
        new_index[old_of_kept[k]] = new as u32;
    }
    let out: Vec<ParticleInit> = order.iter().map(|&k| kept[k]).collect();
    let mut pairs: Vec<(u32, u32, BeamInit)> = beams
        .iter()
        .filter_map(|b| {
            let (a, c) = (new_index[b.i as usize], new_index[b.j as usize]);
            (a != u32::MAX && c != u32::MAX).then(|| (a.min(c), a.max(c), *b))
        })
        .collect();
    pairs.sort_unstable_by_key(|&(i, j, _)| (i, j));
    let beams = pairs
        .into_iter()
        .map(|(i, j, b)| {
            let (p, q) = (&out[i as usize], &out[j as usize]);
            let reference =
                BeamReference::from_state(p.position, q.position, p.orientation, q.orientation, p.radius, q.radius);
            BeamInit { i, j, reference, ..b }
        })
        .collect();
    (out, beams)
}

/// Gives beam k the thresholds `thresholds_for(seed, k, weibull)`: the
/// final position in the specimen is the stable id (the id a kernel
/// `BeamSet` assigns when the beams are pushed in order).
pub fn draw_thresholds(beams: &mut [BeamInit], seed: u64, weibull: &WeibullParams) {
    for (k, b) in beams.iter_mut().enumerate() {
        let (e, t) = thresholds_for(seed, k as u64, weibull);
        b.eps_th = e;
        b.theta_th = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn morton_interleaves_bits() {
        assert_eq!(morton([1, 0, 0]), 1);
        assert_eq!(morton([0, 1, 0]), 2);
        assert_eq!(morton([0, 0, 1]), 4);
        assert_eq!(morton([3, 0, 0]), 0b1001);
        assert_eq!(morton([(1 << 21) - 1; 3]), (1 << 63) - 1);
    }

    #[test]
    fn inside_keeps_whole_particles() {
        let s = Shape::Sphere { diameter: 0.016 };
        assert!(inside(&s, &Vec3::new(0.0075, 0.0, 0.0), 2.5e-4));
        assert!(!inside(&s, &Vec3::new(0.0078, 0.0, 0.0), 2.5e-4));
        let b = Shape::Bar { size: [0.016, 0.008, 0.008] };
        assert!(inside(&b, &Vec3::new(0.0075, 0.0035, -0.0035), 2.5e-4));
        assert!(!inside(&b, &Vec3::new(0.0, 0.0038, 0.0), 2.5e-4));
    }
}
