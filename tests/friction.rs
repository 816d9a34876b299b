//! docs/model.md, "Checks" (friction): the Cundall-Strack tangential spring
//! with Coulomb's limit. A sphere pressed on the plate, or two spheres
//! pressed together, start sliding without spin: while they slide the
//! friction force is mu F_n (the sliding speed falls linearly, at the rate
//! Coulomb's law gives), and they end rolling with 5/7 of the initial
//! sliding speed, which the angular momentum about the contact point fixes
//! whatever the friction law; the energy ledger closes through it all. The
//! history-free law, under the default rate reading of gamma_t, hardly
//! slows them (practically frictionless, docs/model.md).

use shatter_host::simulation::Simulation;
use shatter_kernel::Serial;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Attraction, FieldParams, GroupMotion, Model, PlateParams, Tangential};
use shatter_suite::{RADIUS, elastic_model, sphere};

const MU: f64 = 0.5;
/// The load pressing the spheres into contact [N].
const LOAD: f64 = 0.01;
/// Initial sliding speed [m/s] on the plate ...
const V0: f64 = 1.0;
/// ... and between the pair, whose line of centres turns as they slide: the
/// centripetal force of that turn takes m v^2/(4R) from the normal force,
/// 0.3 % of `LOAD` at this speed.
const V0_PAIR: f64 = 0.5;
const DT: f64 = 1e-9;

/// The spring law without damping.
fn spring_model() -> Model {
    let mut m = elastic_model(DT);
    m.contact.friction = MU;
    m.contact.tangential = m.contact.spring();
    m
}

/// The Hertz overlap under `LOAD` for effective modulus `e_star` [Pa] and
/// effective radius `r_eff` [m].
fn overlap(e_star: f64, r_eff: f64) -> f64 {
    (LOAD / (4.0 / 3.0 * e_star * r_eff.sqrt())).powf(2.0 / 3.0)
}

struct Slide {
    /// Sliding speed of the contact point, sampled every step [m/s].
    slip: Vec<f64>,
    /// Speed of the sphere's centre (relative speed of the pair) [m/s].
    speed: Vec<f64>,
    /// Largest |energy total - initial| over the run [J].
    ledger_error: f64,
    /// Energy dissipated, every step [J].
    dissipated: Vec<f64>,
    /// Contact and plate elastic energy less its initial value, every step [J].
    elastic: Vec<f64>,
    /// Initial kinetic energy [J].
    kinetic0: f64,
}

fn record(mut sim: Simulation, steps: usize, slip: impl Fn(&Simulation) -> (f64, f64)) -> Slide {
    let start = sim.run(0, &Serial).unwrap().energy;
    let mut out = Slide {
        slip: Vec::new(),
        speed: Vec::new(),
        ledger_error: 0.0,
        dissipated: Vec::new(),
        elastic: Vec::new(),
        kinetic0: start.kinetic(),
    };
    for _ in 0..steps {
        let e = sim.step(&Serial).unwrap().energy;
        let (s, v) = slip(&sim);
        out.slip.push(s);
        out.speed.push(v);
        out.ledger_error = out.ledger_error.max((e.total() - start.total()).abs());
        out.dissipated.push(e.dissipated_contacts);
        let elastic = |e: &shatter_kernel::EnergyLedger| e.contact_elastic + e.plate_elastic;
        out.elastic.push(elastic(&e) - elastic(&start));
    }
    out
}

/// A sphere at rest on the plate under `LOAD`, sliding along x at `V0`.
fn on_plate(model: Model, steps: usize) -> Slide {
    let mut model = model;
    model.plate = Some(PlateParams::default());
    let e_star = model.plate_modulus(&model.plate.unwrap());
    let mut p = sphere(Vec3::new(0.0, 0.0, RADIUS - overlap(e_star, RADIUS)), RADIUS);
    p.velocity = Vec3::new(V0, 0.0, 0.0);
    p.group = 1;
    model.groups[1] = GroupMotion::loaded(Vec3::new(0.0, 0.0, -LOAD), Vec3::zeros());
    let sim = Simulation::new(model, &[p], &[]).unwrap();
    record(sim, steps, |s| {
        let ps = &s.state.particles;
        let (v, w) = (ps.velocity(0), ps.angular_velocity(0));
        (v.x - RADIUS * w.y, v.x)
    })
}

/// Two spheres pressed together along x under `LOAD`, sliding past each
/// other along y at `V0_PAIR`. The load is a central pull towards their
/// centre of mass (fixed loads along x would turn the pair back as its line
/// of centres turns, and change its angular momentum).
fn pair(model: Model, steps: usize) -> Slide {
    let mut model = model;
    let d = 2.0 * RADIUS - overlap(model.contact.pair_modulus(), RADIUS / 2.0);
    let mut a = sphere(Vec3::new(-0.5 * d, 0.0, 0.0), RADIUS);
    let mut b = sphere(Vec3::new(0.5 * d, 0.0, 0.0), RADIUS);
    a.velocity = Vec3::new(0.0, -0.5 * V0_PAIR, 0.0);
    b.velocity = Vec3::new(0.0, 0.5 * V0_PAIR, 0.0);
    model.field = FieldParams { center: Vec3::zeros(), attraction: Attraction::Constant(LOAD / a.mass), damping: 0.0 };
    let sim = Simulation::new(model, &[a, b], &[]).unwrap();
    record(sim, steps, |s| {
        let ps = &s.state.particles;
        let n = (ps.position(1) - ps.position(0)).normalize();
        let t = Vec3::new(-n.y, n.x, 0.0);
        let dv = (ps.velocity(1) - ps.velocity(0)).dot(&t);
        (dv - RADIUS * (ps.angular_velocity(0).z + ps.angular_velocity(1).z), dv)
    })
}

/// Least-squares slope of `y` against the step index, times 1/DT [1/s].
fn slope(y: &[f64]) -> f64 {
    let n = y.len() as f64;
    let mx = (n - 1.0) / 2.0;
    let my = y.iter().sum::<f64>() / n;
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (k, v) in y.iter().enumerate() {
        let dx = k as f64 - mx;
        sxy += dx * (v - my);
        sxx += dx * dx;
    }
    sxy / sxx / DT
}

/// The time the spring takes to reach Coulomb's limit from sliding speed
/// `v0` [m/s] [s]: mu LOAD/(k_t v0), k_t = ratio 2 E* sqrt(R_eff xi).
fn charge_time(e_star: f64, r_eff: f64, v0: f64) -> f64 {
    let k_t = spring_model().contact.mindlin_ratio() * 2.0 * e_star * (r_eff * overlap(e_star, r_eff)).sqrt();
    MU * LOAD / (k_t * v0)
}

/// The checks shared by both set-ups: `v0` is the initial sliding speed
/// [m/s], `decel` the sliding speed's rate of fall that Coulomb's law gives
/// [m/s^2], `t_roll` the time at which the contact would start rolling under
/// the full friction force from the start and `t_charge` the time its
/// spring takes to reach it [s] (the force ramps up over that time, so
/// rolling starts t_charge/2 later).
fn check(s: &Slide, what: &str, v0: f64, decel: f64, t_roll: f64, t_charge: f64) {
    let roll = (t_roll / DT) as usize;
    // Sliding: from once the spring has reached Coulomb's limit (within 4 %
    // of t_roll on the plate, 15 % for the pair) to well before rolling.
    let sliding = slope(&s.slip[roll / 4..roll * 8 / 10]);
    assert!((sliding / -decel - 1.0).abs() < 5e-3, "{what}: slip falls at {sliding:e} m/s^2, Coulomb {:e}", -decel);
    let stick = s.slip.iter().position(|v| *v <= 0.0).expect("the contact sticks");
    let (t_stick, expected) = (stick as f64 * DT, t_roll + 0.5 * t_charge);
    assert!((t_stick / expected - 1.0).abs() < 0.01, "{what}: sticks at {t_stick:e} s, expected {expected:e} s");
    // The angular momentum about the contact point makes the speed at which
    // the slip stops 5/7 of the initial one (the spring then rings about
    // rolling).
    let v_roll = s.speed[stick];
    assert!(
        (v_roll / (5.0 / 7.0 * v0) - 1.0).abs() < 2e-3,
        "{what}: rolls at {v_roll} m/s, 5/7 v0 = {}",
        5.0 / 7.0 * v0
    );
    // Energy: sliding dissipated 2/7 of the kinetic energy less what the
    // loaded spring holds; sticking dissipates nothing; the ledger closes to
    // a small part of the dissipation (the pair: within the 0.3 % the turn
    // of its line of centres takes from the normal force).
    let (lost, held) = (s.dissipated[stick], s.elastic[stick]);
    let sliding = 2.0 / 7.0 * s.kinetic0 - held;
    assert!(
        held > 0.0 && (lost / sliding - 1.0).abs() < 1e-2,
        "{what}: sliding dissipated {lost:e} J, {sliding:e} J expected"
    );
    let after = s.dissipated.last().unwrap() - lost;
    assert!(after.abs() < 0.02 * lost, "{what}: sticking dissipated {after:e} J of {lost:e} J");
    assert!(s.ledger_error < 2e-3 * lost, "{what}: ledger error {:e} J of {lost:e} J", s.ledger_error);
}

#[test]
fn a_sphere_sliding_on_the_plate_ends_rolling_at_five_sevenths() {
    let m = sphere(Vec3::zeros(), RADIUS).mass;
    let decel = MU * LOAD * 3.5 / m; // slip rate: (1/m + R^2/I) mu F_n
    let t_roll = V0 / decel;
    let s = on_plate(spring_model(), (3.0 * t_roll / DT) as usize);
    let model = spring_model();
    let t_charge = charge_time(model.plate_modulus(&PlateParams::default()), RADIUS, V0);
    check(&s, "plate", V0, decel, t_roll, t_charge);
    // The centre itself decelerates at mu F_n/m while sliding.
    let roll = (t_roll / DT) as usize;
    let centre = slope(&s.speed[roll / 4..roll * 8 / 10]);
    assert!((centre / (-MU * LOAD / m) - 1.0).abs() < 5e-3, "centre decelerates at {centre:e} m/s^2");
}

#[test]
fn two_spheres_sliding_past_each_other_end_rolling_at_five_sevenths() {
    let m = sphere(Vec3::zeros(), RADIUS).mass;
    let decel = 7.0 * MU * LOAD / m; // slip rate: 2 mu F_n (1/m + R^2/I)
    let t_roll = V0_PAIR / decel;
    let s = pair(spring_model(), (3.0 * t_roll / DT) as usize);
    let t_charge = charge_time(spring_model().contact.pair_modulus(), RADIUS / 2.0, V0_PAIR);
    check(&s, "pair", V0_PAIR, decel, t_roll, t_charge);
}

#[test]
fn the_spring_law_can_leave_the_plate_frictionless() {
    let mut model = spring_model();
    model.contact.damping = Model::default().contact.damping;
    model.contact.tangential = Tangential::Spring { stiffness_ratio: 0.9, bonded_pairs: false, plate: false };
    let s = on_plate(model, 2_000);
    let v = *s.speed.last().unwrap();
    assert!((v / V0 - 1.0).abs() < 1e-6, "the sphere slowed to {v} m/s on a frictionless plate");
}

#[test]
fn the_history_free_law_is_practically_frictionless_under_the_rate_reading() {
    let mut model = elastic_model(DT);
    model.contact.damping = Model::default().contact.damping;
    assert_eq!(model.contact.tangential, Tangential::Viscous);
    let s = on_plate(model, 2_000);
    let v = *s.speed.last().unwrap();
    assert!((v / V0 - 1.0).abs() < 1e-6, "the sphere slowed to {v} m/s");
}

#[test]
fn a_spring_law_without_a_history_arena_is_an_error_not_a_panic() {
    use shatter_kernel::sets::{BeamArena, BeamSet, ParticleArena, ParticleSet};
    use shatter_kernel::{Capacity, KernelError, State, Stepper};
    let model = spring_model();
    let mut ps = ParticleSet::new(ParticleArena::<shatter_host::storage::VecStorage>::allocate(2), DT).unwrap();
    ps.push(sphere(Vec3::zeros(), RADIUS)).unwrap();
    ps.push(sphere(Vec3::new(1.9 * RADIUS, 0.0, 0.0), RADIUS)).unwrap();
    let bs = BeamSet::new(BeamArena::allocate(0)).unwrap();
    let mut state = State::new(ps, bs);
    let mut stepper = Stepper::allocate(Capacity::for_sets(2, 0));
    let err = stepper.step(&model, &mut state, &Serial).map(|_| ()).unwrap_err();
    assert_eq!(err, KernelError::CapacityExceeded { what: "contact history", capacity: 0 });
    let mut bad = model;
    bad.contact.tangential = Tangential::Spring { stiffness_ratio: f64::NAN, bonded_pairs: false, plate: true };
    assert!(matches!(bad.validate(), Err(KernelError::BadParameter { .. })));
}

/// A jittered FCC block (3 x 3 x 3 cells, 108 particles, Weibull
/// thresholds) spinning onto the plate at 60 m/s and off again: contacts
/// load, slide, unload and end with loaded springs, beams break and new
/// faces rub. The ledger must close as tightly under the springs as under
/// the history-free law (the springs' energy that ends with a contact, or
/// that a falling k_t takes, is dissipation, not a loss).
#[test]
fn the_ledger_closes_through_a_rubbing_rebound() {
    use shatter_kernel::weibull::WeibullParams;
    use shatter_suite::{L0, fcc_block};
    let a = std::f64::consts::SQRT_2 * L0 * 1.03;
    let (mut ps, bs) = fcc_block([3, 3, 3], a, 1.0e-5, 1.2 * L0, Some(&WeibullParams::default()), 0xF1, 1.0e-6);
    for (i, p) in ps.iter_mut().enumerate() {
        let k = (i % 5) as f64 - 2.0;
        p.velocity = Vec3::new(8.0, 0.0, -60.0);
        p.angular_velocity = Vec3::new(0.0, 2.0e4 + 1.0e3 * k, 0.0);
    }
    let mut errors = Vec::new();
    for spring in [false, true] {
        let mut model = Model::default();
        // Eq. 5 as printed, so that the rebound breaks beams and new faces
        // rub (under the default Mohr-Coulomb bond the block holds).
        model.breaking.compression = shatter_kernel::params::CompressionRule::Unaffected;
        if spring {
            model.contact.tangential = model.contact.spring();
        }
        let mut sim = Simulation::new(model, &ps, &bs).unwrap();
        let e0 = sim.run(0, &Serial).unwrap().energy;
        let mut worst: f64 = 0.0;
        let mut left = 0;
        for step in 0..20_000 {
            let r = sim.step(&Serial).unwrap();
            worst = worst.max((r.energy.total() - e0.total()).abs() / e0.kinetic());
            if r.plate_contacts == 0 && step > 500 {
                left += 1;
                if left > 200 {
                    break;
                }
            }
        }
        let e = sim.state.energy;
        assert!(left > 200, "the block did not leave the plate");
        assert!(sim.state.beams.broken_count() > 0, "no beam broke");
        if spring {
            assert!(
                e.dissipated_contacts > 1e-3 * e0.kinetic(),
                "friction dissipated only {:e} J",
                e.dissipated_contacts
            );
        }
        errors.push(worst);
    }
    let (viscous, spring) = (errors[0], errors[1]);
    // Measured: 2.9e-5 with the springs, 2.5e-5 without (1.7e-3 when a
    // falling k_t's energy is not booked).
    assert!(spring < 2e-4 && viscous < 2e-4, "ledger error {spring:e} (springs) vs {viscous:e} (viscous)");
}
