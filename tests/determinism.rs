//! Determinism (STYLE.md point 5): a seeded impact with breaking gives the
//! same bits every time it runs, whatever executor, thread count, task
//! order or beam path (scalar, lanes, AVX2 lanes) runs its phases.
//!
//! The specimen is a jittered FCC block of 6 x 6 x 6 cells (864 particles,
//! 4,356 beams with Weibull thresholds) hitting the plate at 150 m/s;
//! about 2,600 of them break in the 240 steps. State hashes are compared
//! every [`CHECK_EVERY`] steps so a failure names the first step that
//! differs. One test steps the block without its beams, as a specimen's
//! compaction steps its gas.

use shatter_host::parallel::Rayon;
use shatter_host::simulation::Simulation;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::{BondedContact, CompressionRule, Damping, GroupMotion};
use shatter_kernel::weibull::WeibullParams;
use shatter_kernel::{BeamPath, BreakEvent, Executor, Model, Serial};
use shatter_suite::{L0, fcc_block};

/// Steps of each run.
const STEPS: u64 = 240;
/// Steps between compared state hashes.
const CHECK_EVERY: u64 = 20;

/// The seeded impact under `model`: a block 1 µm above the plate falling
/// at 150 m/s.
fn impact_under(model: Model) -> Simulation {
    block_under(model, true)
}

/// [`impact_under`], with its beams or, like a compaction's gas, without.
fn block_under(model: Model, beams: bool) -> Simulation {
    let a = std::f64::consts::SQRT_2 * L0 * 1.03;
    let (mut ps, mut bs) = fcc_block([6, 6, 6], a, 1.0e-5, 1.2 * L0, Some(&WeibullParams::default()), 0xD5, 1.0e-6);
    if !beams {
        bs.clear();
    }
    for (i, p) in ps.iter_mut().enumerate() {
        // A little spin and sideways motion so that friction, rotation and
        // the tangential paths are not all zero.
        let k = (i % 7) as f64 - 3.0;
        p.velocity = Vec3::new(0.5 * k, -0.25 * k, -150.0);
        p.angular_velocity = Vec3::new(100.0 * k, 0.0, -50.0 * k);
    }
    Simulation::new(model, &ps, &bs).expect("valid specimen")
}

/// The default model under Eq. 5 as printed: the block's compressed beams
/// break, so the runs break enough beams in enough steps to exercise the
/// breaking paths (under the default Mohr-Coulomb bond too few break;
/// `bond_readings_give_identical_bits_on_every_path` runs the bond itself).
fn printed_model() -> Model {
    let mut m = Model::default();
    m.breaking.compression = CompressionRule::Unaffected;
    m
}

/// [`printed_model`] with the Cundall-Strack friction springs.
fn friction_model() -> Model {
    let mut m = printed_model();
    m.contact.tangential = m.contact.spring();
    m
}

/// A break event as raw bits, so that equality means bit equality.
#[derive(Debug, PartialEq, Eq)]
struct EventBits {
    beam: u32,
    step: u64,
    time: u64,
    midpoint: [u64; 3],
    mode: u8,
    energy: u64,
}

impl From<&BreakEvent> for EventBits {
    fn from(e: &BreakEvent) -> Self {
        Self {
            beam: e.beam,
            step: e.step,
            time: e.time.to_bits(),
            midpoint: [e.midpoint.x.to_bits(), e.midpoint.y.to_bits(), e.midpoint.z.to_bits()],
            mode: e.mode as u8,
            energy: e.energy.to_bits(),
        }
    }
}

/// What a run leaves behind.
struct Outcome {
    /// (step, state hash) every [`CHECK_EVERY`] steps and at the end.
    hashes: Vec<(u64, u64)>,
    events: Vec<EventBits>,
    broken: usize,
    max_plate_contacts: usize,
    max_contacts: usize,
    energy_bits: Vec<u64>,
}

fn run<E: Executor>(exec: &E) -> Outcome {
    run_under(exec, printed_model())
}

fn run_under<E: Executor>(exec: &E, model: Model) -> Outcome {
    run_grouped(exec, model, |_| 0)
}

/// [`run_under`] with particle i in motion group `group(i)`.
fn run_grouped<E: Executor>(exec: &E, model: Model, group: fn(usize) -> u8) -> Outcome {
    run_block(exec, impact_under(model), group)
}

/// The run of `sim` with particle i in motion group `group(i)`.
fn run_block<E: Executor>(exec: &E, mut sim: Simulation, group: fn(usize) -> u8) -> Outcome {
    for i in 0..sim.state.particles.len() {
        sim.state.particles.set_group(i, group(i)).expect("a valid group");
        if group(i) != 0 && i % 2 == 0 {
            // Signed zeros in a held orientation: the first predictor
            // turns them into +0 (q_0 + (+0)) on every path alike, which the
            // block corrector's "adding 0 c_k keeps every bit" relies on.
            sim.state.particles.set_orientation(i, Quat::new(1.0, -0.0, 0.0, -0.0));
        }
    }
    let mut out = Outcome {
        hashes: Vec::new(),
        events: Vec::new(),
        broken: 0,
        max_plate_contacts: 0,
        max_contacts: 0,
        energy_bits: Vec::new(),
    };
    sim.stepper.prime(&sim.model, &mut sim.state, exec).expect("priming");
    out.hashes.push((0, sim.state_hash()));
    for s in 1..=STEPS {
        let r = sim.step(exec).unwrap_or_else(|e| panic!("step {s}: {e:?}"));
        assert_eq!(r.events_lost, 0, "the event buffer holds one slot per beam");
        out.events.extend(sim.stepper.events().as_slice().iter().map(EventBits::from));
        sim.stepper.events_mut().clear();
        out.max_plate_contacts = out.max_plate_contacts.max(r.plate_contacts);
        out.max_contacts = out.max_contacts.max(r.contacts);
        if s % CHECK_EVERY == 0 || s == STEPS {
            out.hashes.push((s, sim.state_hash()));
        }
    }
    out.broken = sim.state.beams.broken_count();
    let e = sim.state.energy;
    out.energy_bits = e.values().iter().map(|v| v.to_bits()).collect();
    out
}

/// Panics, naming the first step whose state differs, unless `b` equals `a`.
fn assert_same(what: &str, a: &Outcome, b: &Outcome) {
    for (x, y) in a.hashes.iter().zip(&b.hashes) {
        assert_eq!(x.0, y.0);
        assert!(x.1 == y.1, "{what}: state hashes differ first at step {}: {:#018x} vs {:#018x}", x.0, x.1, y.1);
    }
    assert_eq!(a.hashes.len(), b.hashes.len(), "{what}: different numbers of checkpoints");
    assert_eq!(a.broken, b.broken, "{what}: broken beam counts differ");
    if let Some(k) = (0..a.events.len().min(b.events.len())).find(|&k| a.events[k] != b.events[k]) {
        panic!("{what}: break event {k} differs: {:?} vs {:?}", a.events[k], b.events[k]);
    }
    assert_eq!(a.events.len(), b.events.len(), "{what}: different numbers of break events");
    assert_eq!(a.energy_bits, b.energy_bits, "{what}: energy ledgers differ");
}

/// The run must exercise what it claims to: plate contact, breaking.
fn assert_eventful(o: &Outcome) {
    assert!(o.max_plate_contacts > 0, "the block never touched the plate");
    assert!(o.broken >= 50, "only {} beams broke: the test would not exercise breaking", o.broken);
    assert_eq!(o.events.len(), o.broken, "one event per broken beam");
    let steps: std::collections::BTreeSet<u64> = o.events.iter().map(|e| e.step).collect();
    assert!(steps.len() >= 10, "beams broke in only {} distinct steps", steps.len());
    println!(
        "{} beams broke in {} distinct steps; up to {} plate and {} particle contacts",
        o.broken,
        steps.len(),
        o.max_plate_contacts,
        o.max_contacts
    );
}

#[test]
fn repeated_runs_give_identical_hashes_and_break_events() {
    let a = run(&Serial);
    assert_eventful(&a);
    let b = run(&Serial);
    assert_same("second serial run", &a, &b);
}

/// Runs the tasks of every phase in reverse order and claims 5 threads (so
/// the kernel splits the phases differently from the other executors).
struct Reversed;

impl Executor for Reversed {
    fn threads(&self) -> usize {
        5
    }

    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F) {
        for t in tasks.iter_mut().rev() {
            f(t);
        }
    }
}

#[test]
fn serial_and_rayon_pools_of_1_2_3_threads_give_identical_bits() {
    let reference = run(&Serial);
    assert_eventful(&reference);
    for threads in [1, 2, 3] {
        let pool = Rayon::new(threads).expect("rayon pool");
        let o = run(&pool);
        assert_same(&format!("rayon with {threads} threads vs serial"), &reference, &o);
    }
    assert_same("reversed task order vs serial", &reference, &run(&Reversed));
}

#[test]
fn friction_springs_give_identical_bits_for_every_executor() {
    let reference = run_under(&Serial, friction_model());
    assert_eventful(&reference);
    assert_ne!(reference.hashes.last(), run(&Serial).hashes.last(), "the springs should change the run");
    for threads in [2, 3] {
        let pool = Rayon::new(threads).expect("rayon pool");
        assert_same(&format!("friction, rayon {threads} threads"), &reference, &run_under(&pool, friction_model()));
    }
    assert_same("friction, reversed task order", &reference, &run_under(&Reversed, friction_model()));
}

/// An executor on a chosen beam path.
struct OnPath<'a, E>(&'a E, BeamPath);

impl<E: Executor> Executor for OnPath<'_, E> {
    fn threads(&self) -> usize {
        self.0.threads()
    }

    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F) {
        self.0.run(tasks, f)
    }

    fn scope<R: Send, F: FnOnce() -> R + Send>(&self, f: F) -> R {
        self.0.scope(f)
    }

    fn beam_path(&self) -> BeamPath {
        self.1
    }
}

#[test]
fn every_beam_path_gives_identical_bits_for_every_executor() {
    let reference = run(&OnPath(&Serial, BeamPath::Scalar));
    assert_eventful(&reference);
    let mut paths = vec![BeamPath::Scalar, BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(BeamPath::Avx2));
    assert!(paths.contains(&Serial.beam_path()), "Serial's default path is among those tested");
    for &path in &paths {
        assert_same(&format!("serial on {path:?}"), &reference, &run(&OnPath(&Serial, path)));
        assert_same(&format!("reversed on {path:?}"), &reference, &run(&OnPath(&Reversed, path)));
        for threads in [1, 2] {
            let pool = Rayon::new(threads).expect("rayon pool").with_beam_path(path);
            assert_same(&format!("rayon with {threads} threads on {path:?}"), &reference, &run(&pool));
        }
    }
    let friction = run_under(&OnPath(&Serial, BeamPath::Scalar), friction_model());
    for &path in &paths[1..] {
        let pool = Rayon::new(2).expect("rayon pool").with_beam_path(path);
        assert_same(&format!("friction, rayon 2 threads on {path:?}"), &friction, &run_under(&pool, friction_model()));
    }
}

/// The bond readings: a compressed beam that holds, a Mohr-Coulomb angle
/// threshold, and bonded pairs without a contact (viscous law) or without
/// contact damping (under the spring law), so that the lanes' compression
/// terms and the contact phase's bonded test run on every path.
fn bond_models() -> [Model; 3] {
    let mut holds = Model::default();
    holds.breaking.compression = CompressionRule::Holds;
    holds.contact.bonded = BondedContact::Excluded;
    let mut friction = Model::default();
    friction.breaking.compression = CompressionRule::Friction { mu: 1.0 };
    let mut undamped = friction_model();
    undamped.breaking.compression = CompressionRule::Friction { mu: 0.5 };
    undamped.contact.bonded = BondedContact::Undamped;
    undamped.contact.damping = Damping::Ratio { zeta_n: 0.25, zeta_t: 0.05 };
    [holds, friction, undamped]
}

#[test]
fn bond_readings_give_identical_bits_on_every_path() {
    let mut paths = vec![BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(BeamPath::Avx2));
    let default = run(&OnPath(&Serial, BeamPath::Scalar));
    for (k, model) in bond_models().into_iter().enumerate() {
        let reference = run_under(&OnPath(&Serial, BeamPath::Scalar), model);
        // Compression no longer breaks the block's beams under these
        // readings: fewer break than by default, but some still do.
        assert!(reference.max_plate_contacts > 0 && reference.broken > 0, "bond model {k}: {} broke", reference.broken);
        // Each reading changes the run (so the comparison compares something
        // the reading drives).
        assert_ne!(reference.hashes, default.hashes, "bond model {k} changes the run");
        for &path in &paths {
            assert_same(
                &format!("bond model {k}, serial on {path:?}"),
                &reference,
                &run_under(&OnPath(&Serial, path), model),
            );
            let pool = Rayon::new(2).expect("rayon pool").with_beam_path(path);
            assert_same(&format!("bond model {k}, rayon 2 threads on {path:?}"), &reference, &run_under(&pool, model));
        }
    }
}

/// Every group motion the corrector knows (clamped, a prescribed axis
/// with a load on the others, a fixed rotation alone, a load and a torque),
/// so the block corrector's prescribed paths meet the scalar reference.
fn grouped_model() -> Model {
    let mut m = Model::default();
    m.groups[1] = GroupMotion::FIXED;
    m.groups[2] = GroupMotion {
        velocity: Vec3::new(0.0, 0.0, -150.0),
        axes: [false, false, true],
        force: Vec3::new(1e-4, -2e-4, 3e-4),
        ..GroupMotion::FREE
    };
    m.groups[3] = GroupMotion { fix_rotation: true, ..GroupMotion::FREE };
    m.groups[4] = GroupMotion::loaded(Vec3::new(0.0, 1e-4, 0.0), Vec3::new(1e-9, 0.0, -1e-9));
    m
}

#[test]
fn prescribed_motions_give_identical_bits_on_every_path() {
    let group = |i: usize| [0, 1, 0, 2, 0, 3, 4][i % 7];
    let reference = run_grouped(&OnPath(&Serial, BeamPath::Scalar), grouped_model(), group);
    assert_ne!(reference.hashes.last(), run(&Serial).hashes.last(), "the groups should change the run");
    let mut paths = vec![BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(BeamPath::Avx2));
    for &path in &paths {
        let what = format!("groups, serial on {path:?}");
        assert_same(&what, &reference, &run_grouped(&OnPath(&Serial, path), grouped_model(), group));
        let pool = Rayon::new(2).expect("rayon pool").with_beam_path(path);
        assert_same(
            &format!("groups, rayon 2 threads on {path:?}"),
            &reference,
            &run_grouped(&pool, grouped_model(), group),
        );
    }
}

/// The block without its beams: a step with contacts and no beams (a
/// compaction's) builds the contacts' incidence beside the contact phase's
/// tasks and forms no rotation matrices; the same bits on every executor
/// and path.
#[test]
fn a_block_without_beams_gives_identical_bits_on_every_path() {
    let loose = || block_under(printed_model(), false);
    let reference = run_block(&OnPath(&Serial, BeamPath::Scalar), loose(), |_| 0);
    assert!(reference.max_contacts >= 500, "only {} contacts: the contact phase would be idle", reference.max_contacts);
    assert_eq!(reference.broken, 0);
    let mut paths = vec![BeamPath::Scalar, BeamPath::Lanes];
    paths.extend(shatter_host::parallel::avx2().map(BeamPath::Avx2));
    for &path in &paths {
        assert_same(
            &format!("no beams, reversed on {path:?}"),
            &reference,
            &run_block(&OnPath(&Reversed, path), loose(), |_| 0),
        );
        for threads in [1, 2, 3] {
            let pool = Rayon::new(threads).expect("rayon pool").with_beam_path(path);
            assert_same(
                &format!("no beams, rayon {threads} threads on {path:?}"),
                &reference,
                &run_block(&pool, loose(), |_| 0),
            );
        }
    }
}
