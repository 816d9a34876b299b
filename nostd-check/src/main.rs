//! Proves that `shatter-kernel` needs neither `std` nor `alloc`: a `no_std`,
//! `no_main` binary without a global allocator that builds a small bonded
//! cube in a static bump arena, drops it onto the plate and runs real steps
//! (contact detection, beam forces, plate contacts, Gear-6 correction).
//!
//! Build and run it on its own, `cargo run -p nostd-check --profile nostd`,
//! so that no other package's features reach the kernel's graph. A use of
//! `std` there fails the build with E0152 (duplicate lang item
//! `panic_impl`), a use of `alloc` with "no global memory allocator found".
//! Exit status 0: the steps ran and the result is sane.
#![no_std]
#![no_main]

use core::cell::UnsafeCell;
use core::ffi::{c_char, c_int};
use core::fmt::{self, Write};
use core::mem::{MaybeUninit, align_of, size_of};
use core::sync::atomic::{AtomicUsize, Ordering};

use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::Model;
use shatter_kernel::sets::{BeamArena, BeamInit, BeamReference, BeamSet, ParticleArena, ParticleInit, ParticleSet};
use shatter_kernel::{Allocate, Capacity, KernelError, Serial, State, Stepper, Storage};

// The C runtime: the start-up code that calls `main`, and memcpy/memset.
#[link(name = "c")]
unsafe extern "C" {}

unsafe extern "C" {
    fn write(fd: c_int, buf: *const u8, count: usize) -> isize;
    fn abort() -> !;
}

/// Never called with `panic = "abort"`; satisfies the reference from the
/// precompiled `core`.
#[unsafe(no_mangle)]
pub extern "C" fn rust_eh_personality() {}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    let _ = writeln!(Fd(2), "nostd-check: {info}");
    // SAFETY: abort() takes no arguments and never returns.
    unsafe { abort() }
}

/// A file descriptor as a `fmt::Write` sink (1 = stdout, 2 = stderr).
struct Fd(c_int);

impl Write for Fd {
    fn write_str(&mut self, s: &str) -> fmt::Result {
        let mut rest = s.as_bytes();
        while !rest.is_empty() {
            // SAFETY: `rest` is a live, readable buffer of `rest.len()` bytes.
            let n = unsafe { write(self.0, rest.as_ptr(), rest.len()) };
            if n <= 0 {
                return Err(fmt::Error);
            }
            rest = &rest[n as usize..];
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------
// A bump arena over a static byte pool: the kernel's `Allocate` without a heap.

const POOL_BYTES: usize = 1 << 17;

#[repr(C, align(64))]
struct Pool(UnsafeCell<[MaybeUninit<u8>; POOL_BYTES]>);

// SAFETY: the pool is only reached through `Arena::filled`, which hands every
// byte out at most once (the bump offset only grows, atomically), so no two
// slices, on any threads, ever overlap.
unsafe impl Sync for Pool {}

static POOL: Pool = Pool(UnsafeCell::new([MaybeUninit::uninit(); POOL_BYTES]));
/// Bytes of the pool handed out so far (including alignment padding).
static USED: AtomicUsize = AtomicUsize::new(0);

/// The storage family of this binary: `'static` slices carved out of [`POOL`]
/// and never freed.
struct Arena;

impl Storage for Arena {
    type Buf<T: Copy + 'static> = &'static mut [T];
}

impl Allocate for Arena {
    fn filled<T: Copy + 'static>(len: usize, value: T) -> &'static mut [T] {
        let base = POOL.0.get().cast::<u8>();
        let bytes = len.checked_mul(size_of::<T>()).expect("arena request overflows usize");
        let mut start = 0;
        let claimed = USED.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |used| {
            // Pad so that the address (not just the offset) is aligned for T.
            let pad = (base as usize).wrapping_add(used).wrapping_neg() & (align_of::<T>() - 1);
            start = used.checked_add(pad)?;
            let end = start.checked_add(bytes)?;
            (end <= POOL_BYTES).then_some(end)
        });
        assert!(claimed.is_ok(), "arena exhausted: {bytes} bytes requested, {POOL_BYTES} in the pool");
        // SAFETY: `start..start + bytes` lies inside the pool (checked above),
        // its address is aligned for T, and the atomic bump gave it to this
        // call alone, so the slice is the only reference to it. Every element
        // is initialised before the slice is formed.
        unsafe {
            let ptr = base.add(start).cast::<T>();
            for k in 0..len {
                ptr.add(k).write(value);
            }
            core::slice::from_raw_parts_mut(ptr, len)
        }
    }
}

// ---------------------------------------------------------------------------
// The check.

/// Particle radius [m].
const RADIUS: f64 = 2.5e-4;
/// Cube edge = beam rest length [m]: neighbours just touch.
const EDGE: f64 = 5.0e-4;
/// Density [kg/m^3].
const DENSITY: f64 = 3000.0;
/// Gap between the lowest particles and the plate at t = 0 [m].
const GAP: f64 = 1.0e-6;
/// Impact speed [m/s].
const SPEED: f64 = 10.0;
/// Steps to run.
const STEPS: u64 = 100;

enum Failure {
    Kernel(KernelError),
    Check(&'static str),
}

impl From<KernelError> for Failure {
    fn from(e: KernelError) -> Self {
        Self::Kernel(e)
    }
}

impl fmt::Display for Failure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Kernel(e) => write!(f, "kernel error: {e}"),
            Self::Check(what) => write!(f, "check failed: {what}"),
        }
    }
}

fn ensure(ok: bool, what: &'static str) -> Result<(), Failure> {
    if ok { Ok(()) } else { Err(Failure::Check(what)) }
}

fn run() -> Result<(), Failure> {
    let model = Model::default(); // plate at z = 0, dt = 10 ns, breaking on

    // Eight spheres on the corners of a cube, falling onto the plate.
    let mut corners = [Vec3::zeros(); 8];
    for (k, c) in corners.iter_mut().enumerate() {
        let bit = |b: usize| ((k >> b) & 1) as f64 * EDGE;
        *c = Vec3::new(bit(0), bit(1), RADIUS + GAP + bit(2));
    }
    let mut particles = ParticleSet::new(ParticleArena::<Arena>::allocate(corners.len()), model.dt)?;
    for x in corners {
        let mut p = ParticleInit::sphere(x, RADIUS, DENSITY);
        p.velocity = Vec3::new(0.0, 0.0, -SPEED);
        particles.push(p)?;
    }

    // The twelve edges, as beams whose reference is the initial configuration.
    let mut beams = BeamSet::new(BeamArena::<Arena>::allocate(12))?;
    let q = Quat::identity();
    for i in 0..corners.len() {
        for b in 0..3 {
            let j = i | 1 << b;
            if j != i {
                let reference = BeamReference::from_state(corners[i], corners[j], q, q, RADIUS, RADIUS);
                beams.push(BeamInit { i: i as u32, j: j as u32, reference, eps_th: 1e300, theta_th: 1e300 })?;
            }
        }
    }
    ensure(beams.len() == 12, "a cube has 12 edges")?;

    let mut state = State::new(particles, beams);
    let mut stepper = Stepper::<Arena>::allocate(Capacity::for_sets(8, 12));
    let start = stepper.prime(&model, &mut state, &Serial)?;
    let e0 = start.energy.total();

    let mut plate_contacts = 0;
    let mut plate_force: f64 = 0.0;
    let mut last = start;
    for _ in 0..STEPS {
        last = stepper.step(&model, &mut state, &Serial)?;
        let e = last.energy;
        ensure(e.kinetic().is_finite() && e.stored().is_finite() && e.total().is_finite(), "finite energy")?;
        plate_contacts = plate_contacts.max(last.plate_contacts);
        plate_force = plate_force.max(last.plate_force);
        stepper.events_mut().clear();
    }

    let p = &state.particles;
    let (mut z_min, mut vz_mean) = (f64::INFINITY, 0.0);
    for i in 0..p.len() {
        z_min = z_min.min(p.position(i).z);
        vz_mean += p.velocity(i).z / p.len() as f64;
    }
    let e1 = last.energy.total();
    let drift = (e1 - e0).abs() / e0;
    let _ = writeln!(
        Fd(1),
        "nostd-check: {} steps, t = {:e} s, arena {} of {} bytes\n  \
         lowest centre z = {:e} m (start {:e} m), mean v_z = {:.4} m/s (start {:.1} m/s)\n  \
         plate contacts <= {}, peak plate force {:.4} N, particle contacts {}, beams broken {}\n  \
         energy: start {:e} J, end {:e} J, relative drift {:e}",
        state.clock.step,
        state.clock.time,
        USED.load(Ordering::Relaxed),
        POOL_BYTES,
        z_min,
        RADIUS + GAP,
        vz_mean,
        -SPEED,
        plate_contacts,
        plate_force,
        last.contacts,
        state.beams.broken_count(),
        e0,
        e1,
        drift,
    );

    ensure(state.clock.step == STEPS, "the clock counts the steps")?;
    ensure(z_min < RADIUS + GAP - 0.5 * SPEED * STEPS as f64 * model.dt, "the cube moved down")?;
    ensure(plate_contacts == 4 && plate_force > 0.0, "the four lowest particles hit the plate")?;
    ensure(vz_mean > -SPEED, "the plate slowed the cube")?;
    ensure(drift < 1e-3, "energy is conserved to 1e-3")?;
    Ok(())
}

/// The C entry point: 0 on success, 1 on any failure.
#[unsafe(no_mangle)]
pub extern "C" fn main(_argc: c_int, _argv: *const *const c_char) -> c_int {
    match run() {
        Ok(()) => {
            let _ = writeln!(Fd(1), "nostd-check: ok");
            0
        }
        Err(e) => {
            let _ = writeln!(Fd(2), "nostd-check: {e}");
            1
        }
    }
}
