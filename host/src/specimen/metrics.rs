//! What a specimen is like: counts, solid fraction and density of the
//! shape, coordination, beam lengths, the fabric tensor of beam directions
//! and Steinhardt's bond-orientational order Q6.
//!
//! # Q6
//! Steinhardt, Nelson & Ronchetti (PRB 28, 784, 1983) with the beam
//! partners as the neighbours. Two forms:
//! - `q6` (reported as *the* Q6): the local order, averaged over particles:
//!   q_6m(i) = (1/N_i) sum_j Y_6m(r_ij), q6(i) = sqrt(4 pi/13 sum_m
//!   |q_6m(i)|^2). A perfect FCC crystal with its 12 nearest neighbours
//!   gives 0.5745, N random directions give about 1/sqrt(N) (0.27 for 14
//!   neighbours), and dense random packings lie near 0.3-0.4 with
//!   Delaunay neighbours.
//! - `q6_global`: the same with the sum over all beams of the specimen:
//!   0.5745 for a crystal of any size, and of order 1/sqrt(N_b) (nearly 0)
//!   for a random packing without orientational order at long range.

use nalgebra::Matrix3;
use serde::Serialize;
use shatter_kernel::math::Vec3;
use shatter_kernel::sets::{BeamInit, ParticleInit};

use super::{Shape, Specimen};

/// The core of [`Metrics::core_solid_fraction`] lies this many D_max
/// inside the surface \[-\].
pub const CORE_MARGIN: f64 = 2.0;

/// The measured properties of a specimen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Metrics {
    /// Number of particles.
    pub particles: usize,
    /// Number of beams.
    pub beams: usize,
    /// Particle volume over the shape's volume \[-\].
    pub solid_fraction: f64,
    /// Particle mass over the shape's volume \[kg/m^3\].
    pub density_kg_m3: f64,
    /// Bulk solid fraction away from the surface \[-\]: the volume of the
    /// particles whose centres lie in the core (the shape shrunk by
    /// [`CORE_MARGIN`] D_max on every side) over the core's volume, an
    /// unbiased estimate of the packing's density without the wall layer.
    pub core_solid_fraction: f64,
    /// 2 N_b/N_p \[-\].
    pub mean_coordination: f64,
    /// Mean rest length of the beams \[m\].
    pub mean_beam_length_m: f64,
    /// Eigenvalues of the fabric tensor (1/N_b) sum n n^T of the beam
    /// directions, ascending \[-\] (1/3 each when isotropic).
    pub fabric_eigenvalues: [f64; 3],
    /// Local Q6 averaged over particles (beam partners as neighbours) \[-\].
    pub q6: f64,
    /// Global Q6 over all beams \[-\].
    pub q6_global: f64,
    /// Total particle mass \[kg\].
    pub mass_kg: f64,
}

impl Metrics {
    /// The metrics of `specimen`.
    pub fn of(specimen: &Specimen) -> Self {
        let p = &specimen.params;
        Self::measure(&specimen.particles, &specimen.beams, &p.shape, CORE_MARGIN * p.d_max)
    }

    /// The metrics of `particles` joined by `beams`, for the volume of
    /// `shape` (centred on the origin) and a core `margin` \[m\] inside its
    /// surface.
    pub fn measure(particles: &[ParticleInit], beams: &[BeamInit], shape: &Shape, margin: f64) -> Self {
        let volume = shape.volume();
        let ball = |p: &ParticleInit| 4.0 / 3.0 * std::f64::consts::PI * p.radius.powi(3);
        let solid: f64 = particles.iter().map(ball).sum();
        let core = match *shape {
            Shape::Sphere { diameter } => Shape::Sphere { diameter: diameter - 2.0 * margin },
            Shape::Bar { size } => Shape::Bar { size: size.map(|l| l - 2.0 * margin) },
        };
        let in_core: f64 = particles.iter().filter(|p| super::trim::inside(&core, &p.position, 0.0)).map(ball).sum();
        let core_volume = match core {
            Shape::Sphere { diameter } if diameter > 0.0 => core.volume(),
            Shape::Bar { size } if size.iter().all(|&l| l > 0.0) => core.volume(),
            _ => 0.0,
        };
        let mass: f64 = particles.iter().map(|p| p.mass).sum();
        let directions: Vec<Vec3> = beams
            .iter()
            .map(|b| (particles[b.j as usize].position - particles[b.i as usize].position).normalize())
            .collect();
        let nb = beams.len().max(1) as f64;
        Self {
            particles: particles.len(),
            beams: beams.len(),
            solid_fraction: solid / volume,
            density_kg_m3: mass / volume,
            core_solid_fraction: if core_volume > 0.0 { in_core / core_volume } else { 0.0 },
            mean_coordination: 2.0 * beams.len() as f64 / particles.len().max(1) as f64,
            mean_beam_length_m: beams.iter().map(|b| b.reference.l0).sum::<f64>() / nb,
            fabric_eigenvalues: fabric_eigenvalues(&directions),
            q6: local_q(6, particles.len(), beams, &directions),
            q6_global: global_q(6, &directions),
            mass_kg: mass,
        }
    }
}

/// Eigenvalues (ascending) of (1/N) sum n n^T over unit vectors `n`.
pub fn fabric_eigenvalues(directions: &[Vec3]) -> [f64; 3] {
    if directions.is_empty() {
        return [0.0; 3];
    }
    let f = directions.iter().fold(Matrix3::zeros(), |s, n| s + n * n.transpose()) / directions.len() as f64;
    let mut e: [f64; 3] = f.symmetric_eigenvalues().into();
    e.sort_by(f64::total_cmp);
    e
}

/// The orthonormal associated Legendre functions of degree `l` at
/// cos(theta) = `x`: out\[m\] = sqrt((2l+1)/(4 pi) (l-m)!/(l+m)!) P_l^m(x)
/// for m = 0..=l, so that Y_lm = out\[m\] e^{i m phi}.
fn legendre(l: usize, x: f64, out: &mut [f64]) {
    let s = (1.0 - x * x).max(0.0).sqrt();
    let mut pmm = (0.25 / std::f64::consts::PI).sqrt();
    for (m, slot) in out.iter_mut().enumerate().take(l + 1) {
        if m > 0 {
            pmm *= -((2 * m + 1) as f64 / (2 * m) as f64).sqrt() * s;
        }
        if m == l {
            *slot = pmm;
            break;
        }
        // Upward in degree at fixed order: degrees m, m + 1, ..., l.
        let (mut previous, mut p) = (pmm, x * ((2 * m + 3) as f64).sqrt() * pmm);
        for k in m + 2..=l {
            let (kf, mf) = (k as f64, m as f64);
            let a = ((4.0 * kf * kf - 1.0) / (kf * kf - mf * mf)).sqrt();
            let b = (((kf - 1.0).powi(2) - mf * mf) / (4.0 * (kf - 1.0).powi(2) - 1.0)).sqrt();
            let next = a * (x * p - b * previous);
            previous = p;
            p = next;
        }
        *slot = p;
    }
}

/// Adds Y_lm(n) for m = 0..=l to `acc` (re, im).
fn add_harmonics(l: usize, n: &Vec3, acc: &mut [(f64, f64)], scratch: &mut [f64]) {
    legendre(l, n.z.clamp(-1.0, 1.0), scratch);
    let phi = n.y.atan2(n.x);
    for (m, a) in acc.iter_mut().enumerate().take(l + 1) {
        let (s, c) = (m as f64 * phi).sin_cos();
        a.0 += scratch[m] * c;
        a.1 += scratch[m] * s;
    }
}

/// sqrt(4 pi/(2l+1) sum_{m=-l..l} |q_lm|^2) from q_lm for m >= 0 (the
/// negative orders have the same moduli).
fn invariant(l: usize, q: &[(f64, f64)]) -> f64 {
    let mut sum = q[0].0 * q[0].0 + q[0].1 * q[0].1;
    for a in &q[1..=l] {
        sum += 2.0 * (a.0 * a.0 + a.1 * a.1);
    }
    (4.0 * std::f64::consts::PI / (2 * l + 1) as f64 * sum).sqrt()
}

/// Steinhardt's global Q_l over unit `directions` (each bond once; for even
/// l the sign of a direction does not matter).
pub fn global_q(l: usize, directions: &[Vec3]) -> f64 {
    if directions.is_empty() {
        return 0.0;
    }
    let mut acc = vec![(0.0, 0.0); l + 1];
    let mut scratch = vec![0.0; l + 1];
    for n in directions {
        add_harmonics(l, n, &mut acc, &mut scratch);
    }
    let inv = 1.0 / directions.len() as f64;
    let q: Vec<(f64, f64)> = acc.iter().map(|a| (a.0 * inv, a.1 * inv)).collect();
    invariant(l, &q)
}

/// Steinhardt's local q_l averaged over the particles that have beams;
/// `directions\[k\]` is the unit vector of beam k from i to j (even l: the
/// same harmonics serve both ends).
pub fn local_q(l: usize, particles: usize, beams: &[BeamInit], directions: &[Vec3]) -> f64 {
    let mut acc = vec![(0.0, 0.0); (l + 1) * particles];
    let mut count = vec![0u32; particles];
    let mut one = vec![(0.0, 0.0); l + 1];
    let mut scratch = vec![0.0; l + 1];
    for (b, n) in beams.iter().zip(directions) {
        one.iter_mut().for_each(|a| *a = (0.0, 0.0));
        add_harmonics(l, n, &mut one, &mut scratch);
        for p in [b.i as usize, b.j as usize] {
            count[p] += 1;
            for (a, y) in acc[p * (l + 1)..(p + 1) * (l + 1)].iter_mut().zip(&one) {
                a.0 += y.0;
                a.1 += y.1;
            }
        }
    }
    let (mut sum, mut with) = (0.0, 0usize);
    for p in 0..particles {
        if count[p] == 0 {
            continue;
        }
        let inv = 1.0 / count[p] as f64;
        let q: Vec<(f64, f64)> = acc[p * (l + 1)..(p + 1) * (l + 1)].iter().map(|a| (a.0 * inv, a.1 * inv)).collect();
        sum += invariant(l, &q);
        with += 1;
    }
    if with == 0 { 0.0 } else { sum / with as f64 }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The 12 nearest-neighbour directions of FCC.
    fn fcc() -> Vec<Vec3> {
        let mut v = Vec::new();
        for (a, b) in [(0, 1), (0, 2), (1, 2)] {
            for sa in [-1.0, 1.0] {
                for sb in [-1.0, 1.0] {
                    let mut d = Vec3::zeros();
                    d[a] = sa;
                    d[b] = sb;
                    v.push(d.normalize());
                }
            }
        }
        v
    }

    #[test]
    fn harmonics_are_normalised() {
        // sum_m |Y_lm|^2 = (2l+1)/(4 pi) for any direction: q_l = 1 for one bond.
        for l in [0, 1, 2, 4, 6, 8] {
            for n in [Vec3::new(0.3, -0.5, 0.8), Vec3::z(), -Vec3::z(), Vec3::x()] {
                let q = global_q(l, &[n.normalize()]);
                assert!((q - 1.0).abs() < 1e-12, "l {l}: {q}");
            }
        }
    }

    #[test]
    fn fcc_order_parameters() {
        // Steinhardt et al. 1983, Table I: Q4 = 0.19094, Q6 = 0.57452 for FCC.
        let d = fcc();
        assert!((global_q(4, &d) - 0.19094).abs() < 1e-5, "{}", global_q(4, &d));
        assert!((global_q(6, &d) - 0.57452).abs() < 1e-5, "{}", global_q(6, &d));
        // Simple cubic: Q4 = 0.76376, Q6 = 0.35355.
        let sc = [Vec3::x(), -Vec3::x(), Vec3::y(), -Vec3::y(), Vec3::z(), -Vec3::z()];
        assert!((global_q(4, &sc) - 0.76376).abs() < 1e-5);
        assert!((global_q(6, &sc) - 0.35355).abs() < 1e-5);
        // Rotating the crystal changes nothing.
        let r = nalgebra::Rotation3::from_euler_angles(0.3, -1.1, 2.0);
        let rotated: Vec<Vec3> = d.iter().map(|v| r * v).collect();
        assert!((global_q(6, &rotated) - 0.57452).abs() < 1e-5);
    }

    #[test]
    fn fabric_of_isotropic_and_aligned_sets() {
        let e = fabric_eigenvalues(&fcc());
        for v in e {
            assert!((v - 1.0 / 3.0).abs() < 1e-12);
        }
        assert_eq!(fabric_eigenvalues(&[Vec3::z(), -Vec3::z()]).map(|v| (v * 1e12).round() / 1e12), [0.0, 0.0, 1.0]);
    }
}
