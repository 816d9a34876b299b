//! Whole kernel steps allocate nothing: a counting global allocator, armed
//! only on the test's own thread (libtest allocates on others), watches an
//! impact with contact detection, beam breaking and event reporting.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::hint::black_box;

use shatter_host::simulation::Simulation;
use shatter_kernel::params::Model;
use shatter_kernel::weibull::WeibullParams;
use shatter_kernel::{KernelError, Serial};
use shatter_suite::{RADIUS, fcc_block};

/// What the allocator saw on one thread while armed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
struct Counts {
    /// alloc, alloc_zeroed and realloc calls.
    allocs: u64,
    /// Bytes requested by them.
    bytes: u64,
    /// dealloc calls.
    frees: u64,
}

thread_local! {
    // Const-initialised and without destructors: reading them never allocates.
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNTS: Cell<Counts> = const { Cell::new(Counts { allocs: 0, bytes: 0, frees: 0 }) };
}

fn record(f: impl FnOnce(&mut Counts)) {
    let _ = ARMED.try_with(|armed| {
        if armed.get() {
            let _ = COUNTS.try_with(|c| {
                let mut v = c.get();
                f(&mut v);
                c.set(v);
            });
        }
    });
}

/// The system allocator, counting what the armed thread asks of it.
struct Counting;

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping
// touches only this thread's const-initialised cells.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(|c| {
            c.allocs += 1;
            c.bytes += layout.size() as u64;
        });
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc(layout) }
    }

    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(|c| {
            c.allocs += 1;
            c.bytes += layout.size() as u64;
        });
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.alloc_zeroed(layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(|c| {
            c.allocs += 1;
            c.bytes += new_size as u64;
        });
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.realloc(ptr, layout, new_size) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        record(|c| c.frees += 1);
        // SAFETY: forwarded with the caller's guarantees.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Disarms the counter when dropped (also on a panic in the armed section).
struct Armed;

impl Drop for Armed {
    fn drop(&mut self) {
        ARMED.with(|a| a.set(false));
    }
}

/// Runs `f` with the counter armed on this thread; returns its result and
/// what was allocated meanwhile.
fn counting<R>(f: impl FnOnce() -> R) -> (R, Counts) {
    COUNTS.with(|c| c.set(Counts::default()));
    let guard = Armed;
    ARMED.with(|a| a.set(true));
    let r = f();
    drop(guard);
    (r, COUNTS.with(Cell::get))
}

/// Impact speed [m/s].
const SPEED: f64 = 30.0;
/// Fewest steps to run.
const MIN_STEPS: u64 = 300;
/// Most steps to wait for breaks and contacts.
const MAX_STEPS: u64 = 20_000;
/// Breaks to wait for: enough that broken beams are compacted out of the
/// force loop (and the beam tables rebuilt) while the counter is armed.
const WANT_BROKEN: usize = 30;

/// What the armed steps saw (plain numbers: recording them allocates nothing).
#[derive(Debug, Default)]
struct Seen {
    steps: u64,
    broken: usize,
    events: usize,
    events_lost: usize,
    max_contacts: usize,
    max_plate_contacts: usize,
    bad_event: bool,
    compacted: bool,
    error: Option<KernelError>,
}

impl Seen {
    /// Whether to stop stepping.
    fn enough(&self) -> bool {
        self.steps >= MAX_STEPS || (self.steps >= MIN_STEPS && self.broken >= WANT_BROKEN && self.max_contacts > 0)
    }
}

#[test]
fn impact_steps_with_contacts_and_breaking_allocate_nothing() {
    // 2 x 2 x 2 fcc cells (32 particles) whose lowest point touches the plate
    // at z = 0, nearest neighbours 2 R apart and bonded, Weibull thresholds.
    let a = 2.0 * std::f64::consts::SQRT_2 * RADIUS;
    // The printed k = 0.3 (not the calibrated default k = 3): its weak beams
    // break within the first steps, which is what this test needs.
    let weibull = WeibullParams { shape: 0.3, ..WeibullParams::default() };
    let (mut ps, bs) = fcc_block([2, 2, 2], a, 0.02 * RADIUS, 2.2 * RADIUS, Some(&weibull), 7, 0.0);
    for p in &mut ps {
        p.velocity.z = -SPEED;
    }
    let model = Model::default();
    assert!(model.plate.is_some_and(|p| p.height == 0.0) && model.breaking.enabled);
    let mut sim = Simulation::new(model, &ps, &bs).expect("valid block");
    let beams = sim.state.beams.len();
    assert!(beams > 50, "the block is bonded ({beams} beams)");
    sim.stepper.prime(&sim.model, &mut sim.state, &Serial).expect("prime");

    let (seen, counts) = counting(|| {
        let mut seen = Seen::default();
        let generation = sim.state.beams.generation();
        while !seen.enough() {
            let report = match sim.step(&Serial) {
                Ok(r) => r,
                Err(e) => {
                    seen.error = Some(e);
                    break;
                }
            };
            seen.steps += 1;
            seen.broken += report.broken;
            seen.events_lost += report.events_lost;
            seen.max_contacts = seen.max_contacts.max(report.contacts);
            seen.max_plate_contacts = seen.max_plate_contacts.max(report.plate_contacts);
            // Drain the events as a host would.
            for e in sim.stepper.events().as_slice() {
                seen.events += 1;
                seen.bad_event |= e.step != report.step || e.beam as usize >= beams || !e.energy.is_finite();
            }
            sim.stepper.events_mut().clear();
        }
        seen.compacted = sim.state.beams.generation() != generation && sim.state.beams.live() < beams;
        seen
    });

    println!("{beams} beams, {} particles: {seen:?}\n{counts:?}", ps.len());
    assert_eq!(seen.error, None, "the steps ran");
    assert!(seen.broken >= WANT_BROKEN, "beams broke: {seen:?}");
    assert!(seen.max_contacts > 0, "particle-particle contacts existed: {seen:?}");
    assert!(seen.max_plate_contacts > 0, "the plate was hit: {seen:?}");
    assert_eq!(seen.events, seen.broken, "one event per broken beam");
    assert_eq!(seen.events_lost, 0);
    assert!(!seen.bad_event, "events match their steps and beams");
    assert!(seen.compacted, "broken beams left the force loop: {seen:?}");
    assert_eq!(sim.state.beams.broken_count(), seen.broken);
    assert_eq!(counts, Counts::default(), "{} steps allocated", seen.steps);
}

#[test]
fn the_counter_counts() {
    let ((), counts) = counting(|| {
        let v: Vec<u64> = black_box(Vec::with_capacity(16));
        drop(black_box(v));
    });
    assert_eq!(counts, Counts { allocs: 1, bytes: 128, frees: 1 });

    // Disarmed, nothing is counted.
    COUNTS.with(|c| c.set(Counts::default()));
    drop(black_box(Vec::<u64>::with_capacity(16)));
    assert_eq!(COUNTS.with(Cell::get), Counts::default());
}
