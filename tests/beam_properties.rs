//! Physics invariants of the beam law and the assembled step, as property
//! tests: action equals reaction, the pair's torque balance, zero force in
//! the reference state, and conservation of linear and angular momentum;
//! and the lane paths of the beam law (`beam_lanes`) give the scalar law's
//! bits on every path.

use proptest::prelude::*;
use shatter_host::simulation::Simulation;
use shatter_kernel::beam::{self, BeamAxes, BeamConstants, BeamFrame, BeamResponse, BeamStiffness};
use shatter_kernel::beam_lanes::{self, BeamInput};
use shatter_kernel::math::{self, Quat, Rotation, Vec3};
use shatter_kernel::params::BeamParams;
use shatter_kernel::sets::BeamReference;
use shatter_kernel::{BeamPath, Serial};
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

/// Every f64 of a response, as bits (so that equality is bit equality,
/// signed zeros included), every NaN as one canonical NaN: neither IEEE 754
/// nor Rust fixes a NaN's sign and payload (the compiler may swap the
/// operands of a commutative operation, and x86 returns the first one's
/// NaN), so two compilations of the same scalar law may differ there; a
/// NaN in the state is an error the step reports in any case.
fn response_bits(r: &BeamResponse) -> Vec<u64> {
    let d = &r.deformation;
    let mut v = vec![r.energy, d.strain, d.angle_i, d.angle_j, d.twist, d.coupling];
    for w in [r.f_j, r.t_i, r.t_j, d.theta_i, d.theta_j] {
        v.extend([w.x, w.y, w.z]);
    }
    v.into_iter().map(|x| if x.is_nan() { f64::NAN.to_bits() } else { x.to_bits() }).collect()
}

/// The lane paths this machine can run.
fn lane_paths() -> Vec<BeamPath> {
    let mut paths = vec![BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(BeamPath::Avx2));
    paths
}

/// One random beam: a rest state at random orientations, then end
/// rotations of size `bend` \[rad\] (up to beyond pi: the atan2 branch and
/// antiparallel ends), a relative stretch `stretch` (-1: both ends at one
/// point, the degenerate chord) and a random twist reference.
#[allow(clippy::too_many_arguments)]
fn random_beam(
    qi0: [f64; 4],
    qj0: [f64; 4],
    dir: [f64; 3],
    dqi: [f64; 3],
    dqj: [f64; 3],
    bend: f64,
    stretch: f64,
    shear: [f64; 3],
) -> BeamInput {
    let d0 = vec3(dir);
    let d0 = if d0.norm() > 0.1 { d0.normalize() } else { Vec3::x() };
    let (qi0, qj0) = (unit_quat(qi0), unit_quat(qj0));
    let r = BeamReference::from_state(Vec3::zeros(), d0 * L0, qi0, qj0, RADIUS, RADIUS);
    let k = BeamStiffness::from_params(&BeamParams::default());
    let rot = |dq: [f64; 3], q0: Quat| {
        let v = vec3(dq) * bend;
        let h = 0.5 * v.norm();
        let s = if h > 0.0 { h.sin() / v.norm() } else { 0.5 };
        Rotation::from_unit(&(Quat::new(h.cos(), s * v.x, s * v.y, s * v.z) * q0))
    };
    BeamInput {
        x_i: Vec3::new(1e-3, -2e-3, 3e-3),
        x_j: Vec3::new(1e-3, -2e-3, 3e-3) + d0 * (L0 * (1.0 + stretch)) + vec3(shear) * (L0 * bend),
        r_i: rot(dqi, qi0),
        r_j: rot(dqj, qj0),
        axes: BeamAxes { b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j },
        constants: BeamConstants::new(r.l0, &k),
    }
}

fn beam_strategy() -> impl Strategy<Value = BeamInput> {
    let bend = prop_oneof![Just(0.0), 1e-9f64..1e-6, 1e-6f64..1e-3, 1e-3f64..0.05, 0.05f64..4.0];
    let stretch = prop_oneof![Just(0.0), -1e-3f64..1e-3, -0.5f64..0.5, Just(-1.0), -1.0f64..-0.999_999];
    (
        (quat_strategy(), quat_strategy(), prop::array::uniform3(-1.0f64..1.0)),
        (prop::array::uniform3(-1.0f64..1.0), prop::array::uniform3(-1.0f64..1.0), prop::array::uniform3(-1.0f64..1.0)),
        bend,
        stretch,
    )
        .prop_map(|((qi0, qj0, dir), (dqi, dqj, shear), bend, stretch)| {
            random_beam(qi0, qj0, dir, dqi, dqj, bend, stretch, shear)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    /// The lanes give the scalar law's bits for every beam they take, on
    /// every lane path, for small and large rotations, strains up to a
    /// vanishing chord, and mixed blocks (the lanes outside the
    /// small-angle branches come from the scalar law).
    #[test]
    fn lane_paths_give_the_scalar_bits(b in prop::array::uniform4(beam_strategy())) {
        let scalar: Vec<_> = b
            .iter()
            .map(|b| response_bits(&beam::respond_rotated(&b.x_i, &b.x_j, &b.r_i, &b.r_j, &b.axes, &b.constants)))
            .collect();
        for path in [BeamPath::Scalar].into_iter().chain(lane_paths()) {
            let (r, _) = beam_lanes::respond_block(path, &b);
            for k in 0..4 {
                prop_assert_eq!(&response_bits(&r[k]), &scalar[k], "{:?}, lane {}", path, k);
            }
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    /// The loads of a block of beams (`loads_blocked`, the start-up
    /// check's form: positions and orientations by particle, axes and
    /// constants in a `BeamBlock`) are the scalar law's bits on every
    /// path, and an end past the particles is refused, not indexed.
    #[test]
    fn blocked_loads_give_the_scalar_bits(b in prop::array::uniform4(beam_strategy())) {
        let x: Vec<Vec3> = b.iter().flat_map(|b| [b.x_i, b.x_j]).collect();
        let r: Vec<Rotation> = b.iter().flat_map(|b| [b.r_i, b.r_j]).collect();
        let mut block = beam_lanes::BeamBlock::ZERO;
        for (k, b) in b.iter().enumerate() {
            block.set_axes(k, &b.axes);
            block.set_constants(k, &b.constants);
        }
        let (i, j) = ([0, 2, 4, 6], [1, 3, 5, 7]);
        for path in [BeamPath::Scalar].into_iter().chain(lane_paths()) {
            let loads = beam_lanes::loads_blocked(path, &x, &r, i, j, &block);
            prop_assert!(loads.is_some());
            let loads = loads.unwrap_or_default();
            for (k, b) in b.iter().enumerate() {
                let s = beam::respond_rotated(&b.x_i, &b.x_j, &b.r_i, &b.r_j, &b.axes, &b.constants);
                // Any NaN as one (its sign and payload depend on operand
                // order, as in `response_bits`).
                let bits = |v: &[Vec3]| {
                    v.iter()
                        .flat_map(|v| v.iter().map(|c| if c.is_nan() { f64::NAN.to_bits() } else { c.to_bits() }))
                        .collect::<Vec<_>>()
                };
                prop_assert_eq!(bits(&loads[k]), bits(&[s.f_j, s.t_i, s.t_j]), "{:?}, lane {}", path, k);
            }
            prop_assert!(beam_lanes::loads_blocked(path, &x, &r, i, [1, 3, 5, 8], &block).is_none());
        }
    }
}

/// The lanes take the beams of ordinary deformations and those bent or
/// twisted past the small-angle branches up to atan's first range (so the
/// comparison above compares lane results on both), and leave larger
/// angles to the scalar law.
#[test]
fn lanes_take_small_angles_and_leave_large_ones() {
    let beam = |bend: f64, s: f64| {
        random_beam(
            [0.3, -0.2, 0.9, 0.1],
            [-0.5, 0.4, 0.1, 0.7],
            [0.2, 1.0, -0.4],
            [0.3, -0.8, 0.5],
            [-0.6, 0.2, 0.9],
            bend,
            s,
            [0.1, 0.2, -0.3],
        )
    };
    let small = [beam(1e-3, 1e-3), beam(2e-4, -5e-4), beam(0.0, 0.0), beam(5e-3, 0.01)];
    let medium = [beam(0.05, 0.0), beam(0.1, 1e-3), beam(0.2, 0.0), beam(0.3, -1e-3)];
    let large = [beam(1.0, 0.0), beam(3.0, 0.0), beam(1e-3, -1.0), beam(1e-3, 0.0)];
    for b in &medium {
        // Past the small-angle branch (s/c >= 0.03) at an end or in the
        // twist, inside atan's first range (tan 23.6 degrees = 0.4375).
        let d = beam::respond_rotated(&b.x_i, &b.x_j, &b.r_i, &b.r_j, &b.axes, &b.constants).deformation;
        let largest = d.angle_i.max(d.angle_j).max(d.twist.abs());
        assert!(largest.tan() > 0.031 && largest.tan() < 0.43, "{d:?}");
    }
    for path in lane_paths() {
        assert_eq!(beam_lanes::respond_block(path, &small).1, [true; 4], "{path:?}");
        assert_eq!(beam_lanes::respond_block(path, &medium).1, [true; 4], "{path:?}");
        assert_eq!(beam_lanes::respond_block(path, &large).1, [false, false, false, true], "{path:?}");
    }
    assert_eq!(beam_lanes::respond_block(BeamPath::Scalar, &small).1, [false; 4]);
}
