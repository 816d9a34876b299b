//! Physics invariants of the beam law and the assembled step, as property
//! tests: action equals reaction, the pair's torque balance, zero force in
//! the reference state, and conservation of linear and angular momentum.

use proptest::prelude::*;
use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::beam::{self, BeamFrame, BeamStiffness};
use shatter_kernel::math::{self, Quat, Vec3};
use shatter_kernel::params::BeamParams;
use shatter_kernel::sets::BeamReference;
use shatter_suite::{L0, RADIUS, UNBREAKABLE, beam as beam_init, elastic_model, sphere};

fn unit_quat(a: [f64; 4]) -> Quat {
    let q = Quat::new(a[0], a[1], a[2], a[3]);
    q / q.norm()
}

fn vec3(a: [f64; 3]) -> Vec3 {
    Vec3::new(a[0], a[1], a[2])
}

fn quat_strategy() -> impl Strategy<Value = [f64; 4]> {
    prop::array::uniform4(-1.0f64..1.0).prop_filter("not tiny", |a| a.iter().map(|x| x * x).sum::<f64>() > 0.05)
}

proptest! {
    /// T_i + T_j + d x F_j = 0 for any configuration (the shear force comes
    /// from moment balance), at up to 0.2 rad bending and 20 % strain.
    #[test]
    fn pair_torque_balance_holds(
        qi0 in quat_strategy(), qj0 in quat_strategy(), dir in prop::array::uniform3(-1.0f64..1.0),
        dqi in prop::array::uniform3(-0.1f64..0.1), dqj in prop::array::uniform3(-0.1f64..0.1),
        dx in prop::array::uniform3(-1e-4f64..1e-4),
    ) {
        let d0 = vec3(dir);
        prop_assume!(d0.norm() > 0.1);
        let (qi0, qj0) = (unit_quat(qi0), unit_quat(qj0));
        let r = BeamReference::from_state(Vec3::zeros(), d0.normalize() * L0, qi0, qj0, RADIUS, RADIUS);
        let f = BeamFrame { l0: r.l0, b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j };
        let qi = unit_quat([1.0, dqi[0], dqi[1], dqi[2]]) * qi0;
        let qj = unit_quat([1.0, dqj[0], dqj[1], dqj[2]]) * qj0;
        let xj = d0.normalize() * L0 + vec3(dx);
        let resp = beam::respond(&Vec3::zeros(), &xj, &qi, &qj, &f, &BeamStiffness::from_params(&BeamParams::default()));
        let scale = resp.t_i.norm() + resp.t_j.norm() + resp.f_j.norm() * L0;
        let balance = resp.t_i + resp.t_j + xj.cross(&resp.f_j);
        prop_assert!(balance.norm() <= 1e-12 * scale, "imbalance {:e} of {:e}", balance.norm(), scale);
    }

    /// The beam's fast small-angle path agrees with the plain reference
    /// formulas of `math` (rotvec by atan2, Rodrigues' minimal rotation).
    #[test]
    fn end_angles_and_twist_match_the_reference_formulas(
        qi0 in quat_strategy(), qj0 in quat_strategy(), dir in prop::array::uniform3(-1.0f64..1.0),
        dqi in prop::array::uniform3(-0.3f64..0.3), dqj in prop::array::uniform3(-0.3f64..0.3),
    ) {
        let d0 = vec3(dir);
        prop_assume!(d0.norm() > 0.1);
        let (qi0, qj0) = (unit_quat(qi0), unit_quat(qj0));
        let xj = d0.normalize() * L0;
        let r = BeamReference::from_state(Vec3::zeros(), xj, qi0, qj0, RADIUS, RADIUS);
        let f = BeamFrame { l0: r.l0, b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j };
        let qi = unit_quat([1.0, dqi[0], dqi[1], dqi[2]]) * qi0;
        let qj = unit_quat([1.0, dqj[0], dqj[1], dqj[2]]) * qj0;
        let resp = beam::respond(&Vec3::zeros(), &xj, &qi, &qj, &f, &BeamStiffness::from_params(&BeamParams::default()));
        let n = xj.normalize();
        let (m_i, m_j) = (math::rotate(&qi, &f.b_i), math::rotate(&qj, &f.b_j));
        prop_assert!((resp.deformation.angle_i - math::rotvec(&n, &m_i).norm()).abs() < 1e-13);
        prop_assert!((resp.deformation.angle_j - math::rotvec(&n, &m_j).norm()).abs() < 1e-13);
        let u_i = math::rotate_minimal(&m_i.cross(&n), m_i.dot(&n), &math::rotate(&qi, &f.c_i));
        let u_j = math::rotate_minimal(&m_j.cross(&n), m_j.dot(&n), &math::rotate(&qj, &f.c_j));
        let twist = n.dot(&u_i.cross(&u_j)).atan2(u_i.dot(&u_j));
        prop_assert!((resp.deformation.twist - twist).abs() < 1e-12, "twist {} vs {}", resp.deformation.twist, twist);
    }

    /// Any rigid placement of the reference state is force-free.
    #[test]
    fn reference_state_is_force_free(qi in quat_strategy(), qj in quat_strategy(), dir in prop::array::uniform3(-1.0f64..1.0)) {
        let d = vec3(dir);
        prop_assume!(d.norm() > 0.1);
        let (qi, qj) = (unit_quat(qi), unit_quat(qj));
        let xj = d.normalize() * L0;
        let r = BeamReference::from_state(Vec3::zeros(), xj, qi, qj, RADIUS, RADIUS);
        let f = BeamFrame { l0: r.l0, b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j };
        let resp = beam::respond(&Vec3::zeros(), &xj, &qi, &qj, &f, &BeamStiffness::from_params(&BeamParams::default()));
        prop_assert!(resp.f_j.norm() < 1e-12 && resp.t_i.norm() < 1e-15 && resp.t_j.norm() < 1e-15);
        prop_assert!(resp.energy < 1e-25);
    }

    /// In a free, disturbed cluster the gathered forces sum to zero (action
    /// equals reaction through the per-particle gather) and so does the
    /// total moment of the beam forces and torques.
    #[test]
    fn gathered_forces_balance(seed in 0u64..1000, kicks in prop::collection::vec(prop::array::uniform3(-1e-5f64..1e-5), 8)) {
        let mut ps: Vec<_> = (0..8).map(|k| {
            let x = Vec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64) * (0.9 * L0);
            sphere(x, 0.4 * RADIUS)
        }).collect();
        let mut bs = Vec::new();
        for i in 0..8 {
            for j in i + 1..8 {
                bs.push(beam_init(&ps, i, j, UNBREAKABLE));
            }
        }
        let mut rng = shatter_kernel::weibull::BeamStream::new(seed, 0);
        for (p, k) in ps.iter_mut().zip(&kicks) {
            p.position += vec3(*k);
            p.orientation = shatter_suite::random_rotation(&mut rng);
        }
        // Keep the references of the undisturbed cluster: rotate nothing back.
        let sim = Simulation::new(elastic_model(1e-8), &ps, &bs);
        let mut sim = sim.unwrap();
        sim.run(0, &Serial).unwrap();
        let f = sim.stepper.forces();
        let t = sim.stepper.torques();
        let total: Vec3 = f.iter().sum();
        let moment: Vec3 = (0..8).map(|i| sim.state.particles.position(i).cross(&f[i]) + t[i]).sum();
        let scale: f64 = f.iter().map(|v| v.norm()).sum::<f64>();
        prop_assert!(scale > 0.0);
        prop_assert!(total.norm() < 1e-13 * scale, "net force {:e} of {:e}", total.norm(), scale);
        prop_assert!(moment.norm() < 1e-13 * scale * L0, "net moment {:e}", moment.norm());
    }
}
