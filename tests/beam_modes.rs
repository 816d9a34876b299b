//! The analytic single-beam cases of docs/model.md ("Beam"): l0 = 0.5 mm,
//! D_b = 0.5 mm, E_b = 6 GPa; the Euler-Bernoulli cases with Table 1 read
//! literally (G_b = E_b, i.e. nu_b = -0.5), the Timoshenko cases with the
//! default nu_b.

use shatter_kernel::beam::{self, BeamFrame, BeamStiffness};
use shatter_kernel::math::{Quat, Vec3, perpendicular};
use shatter_kernel::params::{BeamLaw, BeamMaterial, BeamParams};
use shatter_kernel::sets::BeamReference;
use shatter_kernel::weibull::BeamStream;
use shatter_suite::{L0, random_rotation};

/// Euler-Bernoulli with E_b = G_b = 6 GPa.
fn euler_bernoulli() -> BeamParams {
    let material = BeamMaterial { law: BeamLaw::EulerBernoulli, poisson_ratio: -0.5, ..BeamMaterial::default() };
    BeamParams { material, ..BeamParams::default() }
}

fn stiffness() -> BeamStiffness {
    BeamStiffness::from_params(&euler_bernoulli())
}

fn frame_along(n: Vec3) -> BeamFrame {
    let r = BeamReference::from_state(Vec3::zeros(), n * L0, Quat::identity(), Quat::identity(), 2.5e-4, 2.5e-4);
    BeamFrame { l0: r.l0, b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j }
}

fn rot(axis: Vec3, angle: f64) -> Quat {
    *nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle).quaternion()
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * b.abs().max(1e-300)
}

#[test]
fn axial_strain_pulls_j_back_with_ea_eps() {
    let f = frame_along(Vec3::x());
    let eps = 1e-3;
    let r = beam::respond(
        &Vec3::zeros(),
        &Vec3::new(L0 * (1.0 + eps), 0.0, 0.0),
        &Quat::identity(),
        &Quat::identity(),
        &f,
        &stiffness(),
    );
    assert!(close(r.f_j.norm(), 1.178, 1e-3), "|F| = {}", r.f_j.norm());
    assert!(r.f_j.x < 0.0, "tension must pull j toward i");
    assert!(r.f_j.y.abs() + r.f_j.z.abs() < 1e-12);
    assert!(r.t_i.norm() + r.t_j.norm() < 1e-15);
    assert!(close(r.deformation.strain, eps, 1e-12));
}

#[test]
fn rigid_rotation_by_170_degrees_gives_no_force() {
    let mut rng = BeamStream::new(7, 0);
    for _ in 0..50 {
        let n = random_rotation(&mut rng) * Quat::from_imag(Vec3::x());
        let dir = n.imag().normalize();
        let q_i = random_rotation(&mut rng);
        let q_j = random_rotation(&mut rng);
        let xi = Vec3::new(1e-4, -2e-4, 5e-5);
        let r0 = BeamReference::from_state(xi, xi + dir * L0, q_i, q_j, 2.5e-4, 2.5e-4);
        let f = BeamFrame { l0: r0.l0, b_i: r0.b_i, b_j: r0.b_j, c_i: r0.c_i, c_j: r0.c_j };
        // Rotate the whole pair rigidly by 170 degrees about a random axis and translate.
        let axis = random_rotation(&mut rng).imag().normalize();
        let g = rot(axis, 170f64.to_radians());
        let ug = nalgebra::UnitQuaternion::new_unchecked(g);
        // A shift of the order of the pair size: positions far from the origin
        // lose digits in x_j - x_i (eps_mach |x| / l0), not in the force law.
        let shift = Vec3::new(2e-4, -1e-4, 3e-4);
        let xi2 = ug * xi + shift;
        let xj2 = ug * (xi + dir * L0) + shift;
        let r = beam::respond(&xi2, &xj2, &(g * q_i), &(g * q_j), &f, &stiffness());
        let scale = 1.178; // EA * 1e-3 [N], a typical beam force
        assert!(r.f_j.norm() < 1e-12 * scale, "force {}", r.f_j.norm());
        assert!(r.t_i.norm() < 1e-12 * scale * L0 && r.t_j.norm() < 1e-12 * scale * L0);
    }
}

#[test]
fn pure_bending_gives_opposite_end_moments_and_no_shear() {
    let f = frame_along(Vec3::x());
    let th = 1e-3;
    let r = beam::respond(
        &Vec3::zeros(),
        &Vec3::new(L0, 0.0, 0.0),
        &rot(Vec3::z(), th),
        &rot(Vec3::z(), -th),
        &f,
        &stiffness(),
    );
    let ei = stiffness().ei;
    assert!(close(r.t_i.norm(), 2.0 * ei * th / L0, 1e-9), "{}", r.t_i.norm());
    assert!(close(r.t_i.norm(), 7.36e-5, 2e-3));
    assert!((r.t_i + r.t_j).norm() < 1e-18);
    assert!(r.f_j.norm() < 1e-15, "shear {}", r.f_j.norm());
}

#[test]
fn pure_torsion_gives_gj_psi_over_l0_and_no_force() {
    let f = frame_along(Vec3::x());
    let psi = 1e-3;
    let r = beam::respond(
        &Vec3::zeros(),
        &Vec3::new(L0, 0.0, 0.0),
        &Quat::identity(),
        &rot(Vec3::x(), psi),
        &f,
        &stiffness(),
    );
    assert!(close(r.deformation.twist, psi, 1e-9));
    assert!(close(r.t_j.norm(), stiffness().gj * psi / L0, 1e-9));
    assert!(close(r.t_j.norm(), 7.36e-5, 2e-3));
    assert!(r.t_j.x < 0.0, "restoring");
    assert!(r.f_j.norm() < 1e-15);
}

#[test]
fn sign_check_in_2d() {
    // Rotate i counter-clockwise by phi: restoring torque on i, j lifted.
    let f = frame_along(Vec3::x());
    let phi = 1e-4;
    let k = stiffness();
    let r = beam::respond(&Vec3::zeros(), &Vec3::new(L0, 0.0, 0.0), &rot(Vec3::z(), phi), &Quat::identity(), &f, &k);
    assert!(close(r.t_i.z, -4.0 * k.ei * phi / L0, 1e-9));
    assert!(close(r.f_j.y, 6.0 * k.ei * phi / (L0 * L0), 1e-9));
}

/// Cantilever: i clamped, j loaded by P perpendicular to the beam and free to
/// rotate. Solves the statics by Newton iteration on (delta, phi) with the
/// kernel's force law; returns delta \[m\], phi \[rad\] and the torque left
/// on the free end \[N m\].
fn cantilever(k: &BeamStiffness, p: f64) -> (f64, f64, f64) {
    let f = frame_along(Vec3::x());
    let residual = |d: f64, phi: f64| {
        let r = beam::respond(&Vec3::zeros(), &Vec3::new(L0, d, 0.0), &Quat::identity(), &rot(Vec3::z(), phi), &f, k);
        (r.f_j.y + p, r.t_j.z, r)
    };
    let (mut d, mut phi) = (0.0, 0.0);
    for _ in 0..20 {
        let (r1, r2, _) = residual(d, phi);
        let h = 1e-12;
        let (a1, a2, _) = residual(d + h, phi);
        let (b1, b2, _) = residual(d, phi + h * 1e3);
        let j = [[(a1 - r1) / h, (b1 - r1) / (h * 1e3)], [(a2 - r2) / h, (b2 - r2) / (h * 1e3)]];
        let det = j[0][0] * j[1][1] - j[0][1] * j[1][0];
        d -= (j[1][1] * r1 - j[0][1] * r2) / det;
        phi -= (-j[1][0] * r1 + j[0][0] * r2) / det;
    }
    let (_, _, r) = residual(d, phi);
    (d, phi, r.t_j.norm())
}

#[test]
fn cantilever_tip_deflection_and_rotation() {
    let (k, p) = (stiffness(), 0.01);
    let (d, phi, torque) = cantilever(&k, p);
    let ei = k.ei;
    assert!(close(d, p * L0.powi(3) / (3.0 * ei), 1e-4), "delta {d}");
    assert!(close(d, 2.264e-8, 1e-3));
    assert!(close(phi, p * L0 * L0 / (2.0 * ei), 1e-4), "phi {phi}");
    assert!(close(phi, 6.791e-5, 1e-3));
    assert!(torque < 1e-12 * p * L0, "torque on the free end");
    let _ = perpendicular(&Vec3::x());
}

/// The Timoshenko cantilever: tip deflection P l^3/(3 E I) + P l/(kappa G A),
/// tip rotation P l^2/(2 E I) as for Euler-Bernoulli (shear does not rotate
/// the section).
#[test]
fn timoshenko_cantilever_adds_the_shear_deflection() {
    for nu in [0.2, 0.0, -0.5] {
        let b = BeamParams {
            material: BeamMaterial { poisson_ratio: nu, ..BeamMaterial::default() },
            ..BeamParams::default()
        };
        let (k, p) = (BeamStiffness::from_params(&b), 0.01);
        let (d, phi, torque) = cantilever(&k, p);
        let bending = p * L0.powi(3) / (3.0 * k.ei);
        let shear = p * L0 / (b.shear_coefficient() * b.shear_modulus() * b.area());
        assert!(close(d, bending + shear, 1e-4), "nu_b {nu}: delta {d}, expected {}", bending + shear);
        assert!(shear > 0.2 * bending, "stubby beams: shear is no small correction");
        assert!(close(phi, p * L0 * L0 / (2.0 * k.ei), 1e-4), "nu_b {nu}: phi {phi}");
        assert!(torque < 1e-12 * p * L0);
    }
}

/// Pure bending carries no shear force, so both laws give 2 E I theta/l0.
#[test]
fn timoshenko_pure_bending_equals_euler_bernoulli() {
    let f = frame_along(Vec3::x());
    let th = 1e-3;
    let k = BeamStiffness::from_params(&BeamParams::default());
    let r = beam::respond(&Vec3::zeros(), &Vec3::new(L0, 0.0, 0.0), &rot(Vec3::z(), th), &rot(Vec3::z(), -th), &f, &k);
    assert!(close(r.t_i.norm(), 2.0 * k.ei * th / L0, 1e-9), "{}", r.t_i.norm());
    assert!(r.f_j.norm() < 1e-15);
}

/// Phi -> 0 (a slender beam) recovers Euler-Bernoulli, and the
/// Euler-Bernoulli law is the 4/2 moment law to rounding.
#[test]
fn timoshenko_tends_to_euler_bernoulli_as_phi_vanishes() {
    let mut rng = BeamStream::new(11, 0);
    let slender = BeamParams { diameter: L0 / 300.0, ..BeamParams::default() };
    let phi = slender.shear_flexibility() / (L0 * L0);
    assert!(phi < 1e-4 && phi > 0.0, "Phi {phi}");
    let (kt, ke) = (
        BeamStiffness::from_params(&slender),
        BeamStiffness::from_params(&BeamParams {
            material: BeamMaterial { law: BeamLaw::EulerBernoulli, ..slender.material },
            ..slender
        }),
    );
    for _ in 0..20 {
        let f = frame_along(Vec3::x());
        let small = |rng: &mut BeamStream| nalgebra::UnitQuaternion::from_scaled_axis(rng_vec(rng) * 2e-3);
        let (qi, qj) = (*small(&mut rng).quaternion(), *small(&mut rng).quaternion());
        let xj = Vec3::new(L0 * 1.001, 2e-6, -1e-6);
        let t = beam::respond(&Vec3::zeros(), &xj, &qi, &qj, &f, &kt);
        let e = beam::respond(&Vec3::zeros(), &xj, &qi, &qj, &f, &ke);
        let scale = e.f_j.norm() + (e.t_i.norm() + e.t_j.norm()) / L0;
        assert!((t.f_j - e.f_j).norm() + ((t.t_i - e.t_i).norm() + (t.t_j - e.t_j).norm()) / L0 < 2.0 * phi * scale);
        // The Euler-Bernoulli moments and energy, written out.
        let kb = ke.ei / f.l0;
        let tb_i = -kb * (4.0 * e.deformation.theta_i + 2.0 * e.deformation.theta_j);
        let tb_j = -kb * (2.0 * e.deformation.theta_i + 4.0 * e.deformation.theta_j);
        let tt = (ke.gj / f.l0) * e.deformation.twist * (xj / xj.norm());
        assert!((e.t_i - (tb_i + tt)).norm() <= 1e-14 * tb_i.norm().max(tt.norm()));
        assert!((e.t_j - (tb_j - tt)).norm() <= 1e-14 * tb_j.norm().max(tt.norm()));
        let bend = 2.0
            * kb
            * (e.deformation.theta_i.norm_squared()
                + e.deformation.theta_i.dot(&e.deformation.theta_j)
                + e.deformation.theta_j.norm_squared());
        let ka = ke.ea / f.l0;
        let stretch = xj.norm() - f.l0;
        let u = 0.5 * ka * stretch * stretch + bend + 0.5 * (ke.gj / f.l0) * e.deformation.twist * e.deformation.twist;
        assert!((e.energy - u).abs() <= 1e-14 * u);
    }
}

fn rng_vec(rng: &mut BeamStream) -> Vec3 {
    let mut c = || 2.0 * shatter_kernel::weibull::uniform(rng) - 1.0;
    Vec3::new(c(), c(), c())
}
