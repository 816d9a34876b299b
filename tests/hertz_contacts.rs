//! docs/model.md, "Checks" (contacts): Hertz collisions of two particles and of a particle with
//! the plate, elastic and viscoelastic.

use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Damping, Model, PlateParams};
use shatter_suite::{RADIUS, elastic_model, sphere};

struct Collision {
    duration: f64,
    restitution: f64,
    max_overlap: f64,
}

/// Two equal particles (R = 0.25 mm) approaching head-on with relative
/// speed `v` [m/s] along x, starting just apart.
fn head_on(v: f64, model: Model) -> Collision {
    let dt = model.dt;
    let gap = 1e-9;
    let mut a = sphere(Vec3::zeros(), RADIUS);
    let mut b = sphere(Vec3::new(2.0 * RADIUS + gap, 0.0, 0.0), RADIUS);
    a.velocity = Vec3::new(0.5 * v, 0.0, 0.0);
    b.velocity = Vec3::new(-0.5 * v, 0.0, 0.0);
    let mut sim = Simulation::new(model, &[a, b], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let (mut steps_in_contact, mut max_overlap, mut started) = (0u64, 0.0f64, false);
    for _ in 0..10_000_000 {
        let r = sim.step(&Serial).unwrap();
        let d = (sim.state.particles.position(1) - sim.state.particles.position(0)).norm();
        if r.contacts > 0 {
            started = true;
            steps_in_contact += 1;
            max_overlap = max_overlap.max(2.0 * RADIUS - d);
        } else if started {
            break;
        }
    }
    let rel = sim.state.particles.velocity(0) - sim.state.particles.velocity(1);
    Collision { duration: steps_in_contact as f64 * dt, restitution: -rel.x / v, max_overlap }
}

#[test]
fn elastic_collision_matches_hertz() {
    for (v, xi_max, t_c) in [(1.0, 1.944e-6, 5.72e-6), (10.0, 1.227e-5, 3.61e-6)] {
        let c = head_on(v, elastic_model(1e-9));
        assert!((c.duration / t_c - 1.0).abs() < 2e-3, "v = {v}: duration {:e} vs {t_c:e}", c.duration);
        assert!((c.max_overlap / xi_max - 1.0).abs() < 2e-3, "v = {v}: overlap {:e} vs {xi_max:e}", c.max_overlap);
        assert!((c.restitution - 1.0).abs() < 1e-6, "v = {v}: restitution {}", c.restitution);
    }
}

/// Müller & Pöschel (PRE 84, 2011) Padé approximation of the restitution
/// of viscoelastic spheres.
fn pade(v: f64, a: f64, e_star: f64, r_eff: f64, m_eff: f64) -> f64 {
    let k_h = 4.0 / 3.0 * e_star * r_eff.sqrt();
    let beta = 1.5 * a * (k_h / m_eff).powf(0.4);
    let s = beta.sqrt() * v.powf(0.1);
    (1.0 + 0.501086 * s) / (1.0 + 0.501086 * s + 1.15345 * s * s + 0.577977 * s.powi(3) + 0.532178 * s.powi(4))
}

#[test]
fn viscoelastic_restitution_matches_pade() {
    let a = 1e-7;
    let mut model = elastic_model(1e-9);
    model.contact.damping = Damping::Viscoelastic { a, gamma_t: 0.0 };
    let m = sphere(Vec3::zeros(), RADIUS).mass;
    for (v, expected) in [(0.1, 0.9410), (1.0, 0.9086), (10.0, 0.8604)] {
        let c = head_on(v, model);
        let p = pade(v, a, model.contact.pair_modulus(), RADIUS / 2.0, m / 2.0);
        assert!((p - expected).abs() < 1e-4, "Padé {p} vs docs/model.md {expected}");
        assert!((c.restitution - expected).abs() < 5e-4, "v = {v}: restitution {} vs {expected}", c.restitution);
    }
}

#[test]
fn particle_rebounds_elastically_from_the_plate() {
    let v = 140.0;
    let mut model = elastic_model(1e-10);
    model.plate = Some(PlateParams::default());
    let mut p = sphere(Vec3::new(0.0, 0.0, RADIUS + 1e-9), RADIUS);
    p.velocity = Vec3::new(0.0, 0.0, -v);
    let mut sim = Simulation::new(model, &[p], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let (mut steps, mut zmin, mut started) = (0u64, f64::INFINITY, false);
    loop {
        let r = sim.step(&Serial).unwrap();
        if r.plate_contacts > 0 {
            started = true;
            steps += 1;
            zmin = zmin.min(sim.state.particles.position(0).z);
        } else if started {
            break;
        }
    }
    let t_c = steps as f64 * 1e-10;
    let overlap = RADIUS - zmin;
    // Hertz on a plate: t_c = 2.9433 xi_max / v.
    let e_star = model.plate_modulus(&PlateParams::default());
    let xi_max = (15.0 * p.mass * v * v / (16.0 * e_star * RADIUS.sqrt())).powf(0.4);
    assert!((overlap / xi_max - 1.0).abs() < 1e-3, "overlap {overlap:e} vs {xi_max:e}");
    assert!((t_c / (2.9433 * xi_max / v) - 1.0).abs() < 2e-3, "contact time {t_c:e}");
    assert!((t_c / 1.9e-6 - 1.0).abs() < 0.03 && (overlap / 9.0e-5 - 1.0).abs() < 0.03, "docs/model.md: 1.9 us, 90 um");
    let vz = sim.state.particles.velocity(0).z;
    assert!((vz / v - 1.0).abs() < 1e-6, "rebound {vz} vs incidence {v}");
}

#[test]
fn friction_is_capped_by_coulomb() {
    // A sliding, non-spinning particle pressed on the plate by a load: with a
    // huge tangential damping the friction force saturates at mu F_n.
    let mut model = elastic_model(1e-9);
    model.plate = Some(PlateParams::default());
    model.contact.damping = Damping::Rate { gamma_n: 0.0, gamma_t: 1e12 };
    model.contact.friction = 0.5;
    let mut p = sphere(Vec3::new(0.0, 0.0, RADIUS - 1e-6), RADIUS);
    p.velocity = Vec3::new(1.0, 0.0, 0.0);
    let mut sim = Simulation::new(model, &[p], &[]).unwrap();
    sim.run(0, &Serial).unwrap();
    let f = sim.stepper.forces()[0];
    assert!(f.z > 0.0);
    assert!((f.x / (-0.5 * f.z) - 1.0).abs() < 1e-12, "friction {} vs mu F_n {}", f.x, 0.5 * f.z);
    let t = sim.stepper.torques()[0];
    assert!((t.y - (-RADIUS * f.x)).abs() < 1e-12 * t.y.abs(), "torque from the contact point");
}

/// The bits of a pair response, field by field.
fn pair_bits(r: &shatter_kernel::contacts::PairResponse) -> [u64; 11] {
    let v = |v: &Vec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    let (f, a, b) = (v(&r.f_j), v(&r.t_i), v(&r.t_j));
    [f[0], f[1], f[2], a[0], a[1], a[2], b[0], b[1], b[2], r.energy.to_bits(), r.power.to_bits()]
}

/// A contact of two particles of radii about `RADIUS` whose centres are
/// `gap` radii nearer than touching (negative: apart), along a random
/// direction, with random velocities and spins (all zero when `still`),
/// and an initial overlap `xi0` in radii.
#[allow(clippy::too_many_arguments)]
fn contact_input(
    dir: [f64; 3],
    radii: [f64; 2],
    masses: [f64; 2],
    gap: f64,
    xi0: f64,
    vel: [[f64; 3]; 2],
    spin: [[f64; 3]; 2],
    still: bool,
) -> shatter_kernel::contact_lanes::ContactInput {
    use shatter_kernel::contacts::Body;
    let v3 = |a: [f64; 3]| Vec3::new(a[0], a[1], a[2]);
    let (ra, rb) = (RADIUS * radii[0], RADIUS * radii[1]);
    let d = v3(dir);
    let n = if d.norm() > 1e-3 { d / d.norm() } else { Vec3::x() };
    let x0 = Vec3::new(1e-3, -2e-3, 5e-4);
    let moving = if still { 0.0 } else { 1.0 };
    let body = |x: Vec3, r: f64, m: f64, k: usize| Body {
        x,
        v: v3(vel[k]) * (10.0 * moving),
        omega: v3(spin[k]) * (1e4 * moving),
        r,
        m: 1e-7 * m,
    };
    let a = body(x0, ra, masses[0], 0);
    let b = body(x0 + n * (ra + rb - gap * RADIUS), rb, masses[1], 1);
    shatter_kernel::contact_lanes::ContactInput { a, b, xi0: xi0 * RADIUS }
}

fn contact_strategy() -> impl proptest::strategy::Strategy<Value = shatter_kernel::contact_lanes::ContactInput> {
    use proptest::prelude::*;
    let gap = prop_oneof![Just(0.0), 1e-9f64..1e-5, 1e-5f64..0.1, -0.1f64..0.0];
    let xi0 = prop_oneof![Just(0.0), Just(0.0), 0.0f64..0.05];
    (
        (prop::array::uniform3(-1.0f64..1.0), prop::array::uniform2(0.5f64..1.5), prop::array::uniform2(0.2f64..5.0)),
        (gap, xi0, prop::bool::weighted(0.2)),
        (
            prop::array::uniform2(prop::array::uniform3(-1.0f64..1.0)),
            prop::array::uniform2(prop::array::uniform3(-1.0f64..1.0)),
        ),
    )
        .prop_map(|((dir, radii, masses), (gap, xi0, still), (vel, spin))| {
            contact_input(dir, radii, masses, gap, xi0, vel, spin, still)
        })
}

fn damping_strategy() -> impl proptest::strategy::Strategy<Value = Damping> {
    use proptest::prelude::*;
    prop_oneof![
        (0.0f64..1e6, 0.0f64..1e6).prop_map(|(gamma_n, gamma_t)| Damping::Rate { gamma_n, gamma_t }),
        Just(Damping::Rate { gamma_n: 0.25, gamma_t: 0.05 }),
        (0.0f64..1.0, 0.0f64..1.0).prop_map(|(zeta_n, zeta_t)| Damping::Ratio { zeta_n, zeta_t }),
        (0.0f64..1e-6, 0.0f64..1e6).prop_map(|(a, gamma_t)| Damping::Viscoelastic { a, gamma_t }),
    ]
}

/// The lane paths of the history-free contact law.
fn contact_lane_paths() -> Vec<shatter_kernel::BeamPath> {
    let mut paths = vec![shatter_kernel::BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(shatter_kernel::BeamPath::Avx2));
    paths
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(2000))]

    /// The lanes give the scalar contact law's bits for every contact, on
    /// every lane path: overlapping and apart, bonded (an initial overlap)
    /// or not, sliding, sticking and at rest (no slip: the zero tangential
    /// force), under every damping reading.
    #[test]
    fn contact_lane_paths_give_the_scalar_bits(
        c in proptest::array::uniform4(contact_strategy()),
        damping in damping_strategy(),
        mu in proptest::prop_oneof![proptest::strategy::Just(1.0), 0.0f64..2.0],
    ) {
        use shatter_kernel::contact_lanes::{ContactLaw, respond_block};
        let law = ContactLaw { e_star: 3.6e10, mu, damping };
        let (scalar, _) = respond_block(shatter_kernel::BeamPath::Scalar, &c, &law);
        for path in contact_lane_paths() {
            let (r, _) = respond_block(path, &c, &law);
            for k in 0..4 {
                proptest::prop_assert_eq!(pair_bits(&r[k]), pair_bits(&scalar[k]), "{:?}, lane {}", path, k);
            }
        }
    }
}

/// The lanes take the contacts that overlap, at rest or moving, and leave
/// those apart to the scalar law (so the comparison above compares lane
/// results).
#[test]
fn contact_lanes_take_overlapping_pairs() {
    use shatter_kernel::contact_lanes::{ContactLaw, respond_block};
    let (v, w) = ([[0.3, -0.2, 0.5], [-0.1, 0.4, 0.2]], [[0.2, 0.1, -0.3], [0.5, -0.4, 0.1]]);
    let c = |gap: f64, xi0: f64, still: bool| {
        contact_input([0.3, 1.0, -0.2], [1.0, 0.8], [1.0, 2.0], gap, xi0, v, w, still)
    };
    let law = ContactLaw { e_star: 3.6e10, mu: 1.0, damping: Damping::Rate { gamma_n: 0.25, gamma_t: 0.05 } };
    let touching = [c(1e-3, 0.0, false), c(1e-3, 0.0, true), c(2e-2, 1e-2, false), c(1e-6, 0.0, false)];
    let mixed = [c(-1e-3, 0.0, false), c(1e-3, 0.0, false), c(1e-2, 2e-2, false), c(-1e-6, 0.0, true)];
    for path in contact_lane_paths() {
        assert_eq!(respond_block(path, &touching, &law).1, [true; 4], "{path:?}");
        assert_eq!(respond_block(path, &mixed, &law).1, [false, true, false, false], "{path:?}");
    }
    assert_eq!(respond_block(shatter_kernel::BeamPath::Scalar, &touching, &law).1, [false; 4]);
    // At rest the lanes' tangential force is the scalar law's zero.
    let (r, _) = respond_block(contact_lane_paths()[0], &touching, &law);
    assert_eq!(
        pair_bits(&r[1])[..],
        pair_bits(&respond_block(shatter_kernel::BeamPath::Scalar, &touching, &law).0[1])[..]
    );
    assert!(r[1].f_j.norm() > 0.0);
}

proptest::proptest! {
    #![proptest_config(proptest::prelude::ProptestConfig::with_cases(500))]

    /// The contact filter in lanes keeps the scalar filter's contacts in
    /// its order on every path: 24 particles scattered so that some of
    /// their 276 pairs touch and some do not, bonded pairs (an initial overlap, some larger
    /// than the overlap) among them, some centres coinciding, and buffers
    /// too short (the size needed reported).
    #[test]
    fn the_contact_filter_gives_the_scalar_contacts_on_every_path(
        x in proptest::collection::vec(proptest::array::uniform3(0.0f64..3.0), 24),
        r in proptest::collection::vec(0.5f64..1.0, 24),
        xi0 in proptest::collection::vec(proptest::prop_oneof![proptest::strategy::Just(0.0), 0.0f64..0.6], 276),
        same in 0usize..24,
        cap in proptest::prop_oneof![proptest::strategy::Just(276usize), 0usize..276],
    ) {
        use shatter_kernel::contacts::{self, ContactList, Neighbour};
        let mut x: Vec<Vec3> = x.iter().map(|a| Vec3::new(a[0], a[1], a[2])).collect();
        x[same] = x[0];
        let mut list = Vec::new();
        for i in 0..24u32 {
            for j in i + 1..24 {
                list.push(Neighbour { i, j, xi0: xi0[list.len()] });
            }
        }
        let run = |path: Option<shatter_kernel::BeamPath>| {
            let (mut ci, mut cj, mut cx) = (vec![0u32; cap], vec![0u32; cap], vec![0.0f64; cap]);
            let mut out = ContactList { i: &mut ci, j: &mut cj, xi0: &mut cx };
            let found = match path {
                None => contacts::filter(&x, &r, &list, &mut out),
                Some(p) => shatter_kernel::contact_lanes::filter(p, &x, &r, &list, &mut out),
            };
            let n = found.unwrap_or(0).min(cap);
            (found, ci[..n].to_vec(), cj[..n].to_vec(), cx[..n].iter().map(|v| v.to_bits()).collect::<Vec<_>>())
        };
        let scalar = run(None);
        let touching = scalar.0.unwrap_or_else(|n| n);
        proptest::prop_assert!(touching > 0 && touching < list.len());
        for path in [shatter_kernel::BeamPath::Scalar].into_iter().chain(contact_lane_paths()) {
            proptest::prop_assert_eq!(&run(Some(path)), &scalar, "{:?}", path);
        }
    }
}
