//! # shatter-capi
//!
//! The kernel behind a C ABI (`include/shatter.h`), and the same entry points
//! as a WebAssembly module when built for `wasm32-unknown-unknown`.
//!
//! * No allocation: the caller asks for the byte size of a simulation
//!   ([`shatter_sim_size`]), provides one buffer aligned to
//!   [`shatter_sim_align`], and the handle and every arena are carved out of
//!   it (see [`bump`]).
//! * Every error is a [`ShatterStatus`]; [`shatter_status_message`] names it
//!   and [`shatter_sim_last_error`] gives the kernel's detail. Every pointer
//!   and length is checked; a panic (a bug) is caught at the boundary and
//!   reported as [`ShatterStatus::Internal`], never unwound into C.
//! * One thread per handle, [`Serial`] execution: results are bit-identical
//!   to the host's for the same input, natively and in WASM
//!   ([`shatter_sim_state_hash`] equals `shatter_host::simulation::state_hash`).
//!
//! The crate uses `std` only for `catch_unwind`; the kernel below it stays
//! `no_std`. SI units throughout.
#![warn(missing_docs)]

pub mod bump;

use core::ffi::c_char;
use core::fmt::Write;
use core::mem::{align_of, size_of};
use std::panic::{AssertUnwindSafe, catch_unwind};

use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::params::PlateParams;
use shatter_kernel::sets::{BeamArena, BeamInit, BeamReference, ParticleArena, ParticleInit};
use shatter_kernel::{
    BeamSet, Capacity, EnergyLedger, KernelError, Model, ParticleSet, Serial, State, StepReport, Stepper,
};

use bump::{ALIGN, Bump, Target};
/// The state hash of `shatter_host::simulation::state_hash`: the kernel's
/// [`State::hash`], so that a hash computed here (natively, from C or in
/// WASM) equals the host's for the same run.
pub fn state_hash<S: shatter_kernel::Storage>(state: &shatter_kernel::State<S>) -> u64 {
    state.hash()
}

/// The result of every entry point (`ShatterStatus` in the header).
#[repr(i32)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ShatterStatus {
    /// Success.
    Ok = 0,
    /// A required pointer was NULL.
    NullPointer = 1,
    /// The memory is not aligned to `shatter_sim_align()`.
    BadAlignment = 2,
    /// The memory is smaller than `shatter_sim_size()`, or an output array
    /// is too short.
    BufferTooSmall = 3,
    /// The handle is not a live simulation (never created, destroyed, or
    /// overwritten).
    BadHandle = 4,
    /// An argument is out of range (e.g. a group id above 255, sizes whose
    /// byte count overflows).
    BadArgument = 5,
    /// Kernel: an arena is full (more particles or beams than the capacity
    /// given at creation, or a scratch list overflowed).
    CapacityExceeded = 6,
    /// Kernel: a model or particle/beam parameter is out of its physical
    /// range.
    BadParameter = 7,
    /// Kernel: a beam refers to a particle that does not exist.
    BadIndex = 8,
    /// Kernel: the state became NaN or infinite.
    NonFinite = 9,
    /// Kernel: two buffers of one set disagree in length.
    ArenaMismatch = 10,
    /// A bug inside the library (a caught panic); the handle should be
    /// discarded.
    Internal = 11,
}

impl From<KernelError> for ShatterStatus {
    fn from(e: KernelError) -> Self {
        match e {
            KernelError::ArenaMismatch { .. } => Self::ArenaMismatch,
            KernelError::CapacityExceeded { .. } => Self::CapacityExceeded,
            KernelError::BadParameter { .. } => Self::BadParameter,
            KernelError::BadIndex { .. } => Self::BadIndex,
            KernelError::NonFinite { .. } => Self::NonFinite,
        }
    }
}

/// Messages by status code, NUL-terminated for C.
const MESSAGES: [&str; 12] = [
    "ok\0",
    "a required pointer is NULL\0",
    "memory is not aligned to shatter_sim_align()\0",
    "memory or output array too small\0",
    "not a live simulation handle\0",
    "argument out of range\0",
    "kernel: arena capacity exceeded\0",
    "kernel: parameter out of range\0",
    "kernel: beam refers to a missing particle\0",
    "kernel: non-finite state\0",
    "kernel: arena buffers disagree in length\0",
    "internal error (caught panic)\0",
];

/// A static, NUL-terminated English description of `status` (never NULL;
/// unknown codes get "unknown status").
#[unsafe(no_mangle)]
pub extern "C" fn shatter_status_message(status: i32) -> *const c_char {
    let m = usize::try_from(status).ok().and_then(|k| MESSAGES.get(k)).copied().unwrap_or("unknown status\0");
    m.as_ptr().cast()
}

/// The model's settable parameters (`ShatterModel` in the header); all
/// others keep the kernel's defaults ([`Model::default`]).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShatterModel {
    /// Time step \[s\].
    pub dt: f64,
    /// Beam Young's modulus E_b \[Pa\].
    pub beam_youngs_modulus: f64,
    /// Beam diameter D_b \[m\].
    pub beam_diameter: f64,
    /// Particle Young's modulus E_p (contacts) \[Pa\].
    pub contact_youngs_modulus: f64,
    /// Particle Poisson ratio nu_p (contacts) \[-\].
    pub contact_poisson_ratio: f64,
    /// Coulomb friction coefficient of contacts \[-\].
    pub contact_friction: f64,
    /// Height of the plate surface z_w \[m\] (the plate is z <= z_w).
    pub plate_height: f64,
    /// Plate Young's modulus E_w \[Pa\].
    pub plate_youngs_modulus: f64,
    /// Plate Poisson ratio nu_w \[-\].
    pub plate_poisson_ratio: f64,
    /// 1: the plate is there; 0: no plate.
    pub plate_enabled: u32,
    /// 1: beams break by the Weibull thresholds; 0: unbreakable.
    pub breaking_enabled: u32,
}

impl ShatterModel {
    fn of(m: &Model) -> Self {
        let plate = m.plate.unwrap_or_default();
        Self {
            dt: m.dt,
            beam_youngs_modulus: m.beam.material.youngs_modulus,
            beam_diameter: m.beam.diameter,
            contact_youngs_modulus: m.contact.youngs_modulus,
            contact_poisson_ratio: m.contact.poisson_ratio,
            contact_friction: m.contact.friction,
            plate_height: plate.height,
            plate_youngs_modulus: plate.youngs_modulus,
            plate_poisson_ratio: plate.poisson_ratio,
            plate_enabled: m.plate.is_some() as u32,
            breaking_enabled: m.breaking.enabled as u32,
        }
    }

    /// The kernel model: the defaults with these fields set, so that new
    /// kernel parameters keep their defaults here.
    fn model(&self) -> Result<Model, KernelError> {
        let mut m = Model { dt: self.dt, ..Model::default() };
        m.beam.material.youngs_modulus = self.beam_youngs_modulus;
        m.beam.diameter = self.beam_diameter;
        m.contact.youngs_modulus = self.contact_youngs_modulus;
        m.contact.poisson_ratio = self.contact_poisson_ratio;
        m.contact.friction = self.contact_friction;
        m.plate = (self.plate_enabled != 0).then_some(PlateParams {
            height: self.plate_height,
            youngs_modulus: self.plate_youngs_modulus,
            poisson_ratio: self.plate_poisson_ratio,
        });
        m.breaking.enabled = self.breaking_enabled != 0;
        m.validate()?;
        Ok(m)
    }
}

/// One particle to load (`ShatterParticle` in the header).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShatterParticle {
    /// Centre position \[m\].
    pub position: [f64; 3],
    /// Velocity \[m/s\].
    pub velocity: [f64; 3],
    /// Angular velocity in the lab frame \[rad/s\].
    pub angular_velocity: [f64; 3],
    /// Orientation quaternion (w, x, y, z), normalised on loading \[-\].
    pub orientation: [f64; 4],
    /// Radius \[m\].
    pub radius: f64,
    /// Mass \[kg\].
    pub mass: f64,
    /// Moment of inertia \[kg m^2\].
    pub inertia: f64,
    /// Motion group (0: free; the C ABI does not set other groups' motion).
    pub group: u32,
    /// Set to 0.
    pub reserved: u32,
}

/// One beam with its reference state (`ShatterBeam` in the header).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShatterBeam {
    /// First particle (index in loading order).
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Weibull strain threshold eps_th \[-\].
    pub eps_th: f64,
    /// Weibull bending-angle threshold theta_th \[rad\].
    pub theta_th: f64,
    /// Rest length l0 \[m\].
    pub rest_length: f64,
    /// Bond direction in i's body frame \[-\] (unit).
    pub b_i: [f64; 3],
    /// Bond direction in j's body frame \[-\] (unit).
    pub b_j: [f64; 3],
    /// Twist reference in i's body frame \[-\] (unit, normal to b_i).
    pub c_i: [f64; 3],
    /// Twist reference in j's body frame \[-\] (unit, normal to b_j).
    pub c_j: [f64; 3],
    /// Initial overlap xi0 = max(0, R_i + R_j - l0) \[m\].
    pub overlap: f64,
}

/// A beam whose reference is the current state of its two particles
/// (`ShatterBond` in the header): stress-free as loaded.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ShatterBond {
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Weibull strain threshold eps_th \[-\].
    pub eps_th: f64,
    /// Weibull bending-angle threshold theta_th \[rad\].
    pub theta_th: f64,
}

/// Where a simulation stands (`ShatterReport` in the header).
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShatterReport {
    /// Steps taken.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
    /// Particles loaded.
    pub particles: u64,
    /// Beams loaded (broken ones included).
    pub beams: u64,
    /// Beams broken so far.
    pub broken: u64,
    /// Beams broken by the last `shatter_sim_step` call.
    pub broken_last_call: u64,
    /// Particle-particle contacts with a force at the last step.
    pub contacts: u64,
    /// Particles touching the plate at the last step.
    pub plate_contacts: u64,
    /// Total normal force on the plate at the last step \[N\].
    pub plate_force: f64,
}

/// The energy ledger (`ShatterEnergy` in the header), all \[J\].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ShatterEnergy {
    /// Translational kinetic energy \[J\].
    pub kinetic_translational: f64,
    /// Rotational kinetic energy \[J\].
    pub kinetic_rotational: f64,
    /// Elastic energy of the intact beams \[J\].
    pub beam_elastic: f64,
    /// Hertz energy of particle-particle contacts \[J\].
    pub contact_elastic: f64,
    /// Hertz energy of particle-plate contacts \[J\].
    pub plate_elastic: f64,
    /// Potential energy in the central field \[J\].
    pub field_potential: f64,
    /// Dissipated by contact damping and friction, accumulated \[J\].
    pub dissipated_contacts: f64,
    /// Dissipated by global damping, accumulated \[J\].
    pub dissipated_global: f64,
    /// Elastic energy released by broken beams, accumulated \[J\].
    pub released_breaking: f64,
    /// Work done by prescribed-velocity particles, accumulated \[J\].
    pub boundary_work: f64,
    /// kinetic + stored + dissipated + released - boundary work \[J\]:
    /// constant to integration accuracy.
    pub total: f64,
}

impl From<&EnergyLedger> for ShatterEnergy {
    fn from(e: &EnergyLedger) -> Self {
        Self {
            kinetic_translational: e.kinetic_translational,
            kinetic_rotational: e.kinetic_rotational,
            beam_elastic: e.beam_elastic,
            contact_elastic: e.contact_elastic,
            plate_elastic: e.plate_elastic,
            field_potential: e.field_potential,
            dissipated_contacts: e.dissipated_contacts,
            dissipated_global: e.dissipated_global,
            released_breaking: e.released_breaking,
            boundary_work: e.boundary_work,
            total: e.total(),
        }
    }
}

/// Marks a live handle ("shatter1").
const MAGIC: u64 = u64::from_le_bytes(*b"shatter1");

/// A simulation: model, state and stepper over the caller's buffer
/// (`ShatterSim`, opaque in the header). `repr(C)` keeps the magic first,
/// where every entry point reads it before trusting the rest.
#[repr(C)]
pub struct ShatterSim {
    magic: u64,
    model: Model,
    state: State<Bump>,
    stepper: Stepper<Bump>,
    last: Option<StepReport>,
    broken_last_call: u64,
    error: Option<KernelError>,
}

/// The handle's bytes, rounded up so that the arenas after it start aligned.
const HANDLE_BYTES: usize = size_of::<ShatterSim>().div_ceil(ALIGN) * ALIGN;
const _: () = assert!(align_of::<ShatterSim>() <= ALIGN);

/// The sets and stepper for the given capacities, from `Bump` (measured or
/// carved: the same calls in the same order either way).
fn build(particles: usize, beams: usize, dt: f64) -> Result<(State<Bump>, Stepper<Bump>), KernelError> {
    let ps = ParticleSet::new(ParticleArena::<Bump>::allocate(particles), dt)?;
    let bs = BeamSet::new(BeamArena::<Bump>::allocate(beams))?;
    let stepper = Stepper::<Bump>::allocate(Capacity::for_sets(particles, beams));
    Ok((State::new(ps, bs), stepper))
}

/// Bytes of a simulation for the given capacities, handle included.
fn sim_bytes(particles: usize, beams: usize) -> Result<usize, ShatterStatus> {
    // Measuring with dt = 1 s: the arenas' sizes do not depend on it.
    let (built, used) = bump::carve(Target::Measure, || build(particles, beams, 1.0).map(drop));
    built?;
    used.and_then(|u| u.checked_add(HANDLE_BYTES)).ok_or(ShatterStatus::BadArgument)
}

/// Runs an entry point's body, turning a panic into `Internal`.
fn guard(body: impl FnOnce() -> Result<(), ShatterStatus>) -> ShatterStatus {
    match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => ShatterStatus::Ok,
        Ok(Err(s)) => s,
        Err(_) => ShatterStatus::Internal,
    }
}

/// Writes `value` to an out-pointer.
///
/// # Safety
/// `out` is NULL or valid for a write of `T`.
unsafe fn put<T>(out: *mut T, value: T) -> Result<(), ShatterStatus> {
    if out.is_null() {
        return Err(ShatterStatus::NullPointer);
    }
    // SAFETY: non-null, and valid for writes by the caller's contract.
    unsafe { out.write_unaligned(value) };
    Ok(())
}

/// The slice `ptr[..len]`, with NULL allowed only for `len` = 0.
///
/// # Safety
/// `ptr` is NULL or valid for reads of `len` values of `T`.
unsafe fn input<'a, T>(ptr: *const T, len: usize) -> Result<&'a [T], ShatterStatus> {
    if len == 0 {
        return Ok(&[]);
    }
    if ptr.is_null() {
        return Err(ShatterStatus::NullPointer);
    }
    if !(ptr as usize).is_multiple_of(align_of::<T>()) {
        return Err(ShatterStatus::BadAlignment);
    }
    // SAFETY: non-null and aligned (checked), readable by the contract.
    Ok(unsafe { core::slice::from_raw_parts(ptr, len) })
}

/// The mutable slice `ptr[..len]` (NULL only for `len` = 0).
///
/// # Safety
/// `ptr` is NULL or valid for writes of `len` values of `T`.
unsafe fn output<'a, T>(ptr: *mut T, len: usize) -> Result<&'a mut [T], ShatterStatus> {
    if len == 0 {
        return Ok(&mut []);
    }
    if ptr.is_null() {
        return Err(ShatterStatus::NullPointer);
    }
    if !(ptr as usize).is_multiple_of(align_of::<T>()) {
        return Err(ShatterStatus::BadAlignment);
    }
    // SAFETY: non-null and aligned (checked), writable by the contract.
    Ok(unsafe { core::slice::from_raw_parts_mut(ptr, len) })
}

/// The live simulation behind `sim`.
///
/// # Safety
/// `sim` is NULL or points to memory that held (or holds) a handle made by
/// [`shatter_sim_create`], with no other reference to it alive.
unsafe fn live<'a>(sim: *mut ShatterSim) -> Result<&'a mut ShatterSim, ShatterStatus> {
    if sim.is_null() {
        return Err(ShatterStatus::NullPointer);
    }
    if !(sim as usize).is_multiple_of(ALIGN) {
        return Err(ShatterStatus::BadHandle);
    }
    // SAFETY: aligned, non-null, and the first field of a handle; reading
    // the magic first tells a live handle from a destroyed one.
    if unsafe { sim.cast::<u64>().read() } != MAGIC {
        return Err(ShatterStatus::BadHandle);
    }
    // SAFETY: a live handle, exclusively ours for this call by the contract.
    Ok(unsafe { &mut *sim })
}

impl ShatterSim {
    /// Records a kernel error for `shatter_sim_last_error`.
    fn check<T>(&mut self, r: Result<T, KernelError>) -> Result<T, ShatterStatus> {
        r.map_err(|e| {
            self.error = Some(e);
            e.into()
        })
    }

    fn report(&self) -> ShatterReport {
        let (p, b) = (&self.state.particles, &self.state.beams);
        // Field by field, so that new fields of StepReport need nothing here.
        let (contacts, plate_contacts, plate_force) =
            self.last.map_or((0, 0, 0.0), |r| (r.contacts, r.plate_contacts, r.plate_force));
        ShatterReport {
            step: self.state.clock.step,
            time: self.state.clock.time,
            particles: p.len() as u64,
            beams: b.len() as u64,
            broken: b.broken_count() as u64,
            broken_last_call: self.broken_last_call,
            contacts: contacts as u64,
            plate_contacts: plate_contacts as u64,
            plate_force,
        }
    }

    /// Primes the integrator when the state needs it (as
    /// `shatter_host::Simulation::run` does).
    fn ensure_primed(&mut self) -> Result<(), ShatterStatus> {
        if !self.state.particles.is_primed() || self.last.is_none() {
            let r = self.stepper.prime(&self.model, &mut self.state, &Serial);
            self.last = Some(self.check(r)?);
        }
        Ok(())
    }
}

/// Fills `out` with the kernel's default model.
///
/// # Safety
/// `out` is NULL or valid for a write of a `ShatterModel`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_model_default(out: *mut ShatterModel) -> ShatterStatus {
    // SAFETY: forwarded contract.
    guard(|| unsafe { put(out, ShatterModel::of(&Model::default())) })
}

/// A solid sphere at rest: radius \[m\], density \[kg/m^3\], position \[m\]:
/// m = 4/3 pi R^3 rho, I = 2/5 m R^2, identity orientation, group 0.
///
/// # Safety
/// `out` is NULL or valid for a write of a `ShatterParticle`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_particle_sphere(
    x: f64,
    y: f64,
    z: f64,
    radius: f64,
    density: f64,
    out: *mut ShatterParticle,
) -> ShatterStatus {
    guard(|| {
        let p = ParticleInit::sphere(Vec3::new(x, y, z), radius, density);
        let q = p.orientation;
        let sphere = ShatterParticle {
            position: [x, y, z],
            velocity: [0.0; 3],
            angular_velocity: [0.0; 3],
            orientation: [q.w, q.i, q.j, q.k],
            radius,
            mass: p.mass,
            inertia: p.inertia,
            group: 0,
            reserved: 0,
        };
        // SAFETY: forwarded contract.
        unsafe { put(out, sphere) }
    })
}

/// The alignment the memory of a simulation must have \[bytes\].
#[unsafe(no_mangle)]
pub extern "C" fn shatter_sim_align() -> usize {
    ALIGN
}

/// Bytes of memory a simulation of up to `max_particles` particles and
/// `max_beams` beams needs (the handle and all arenas), into `*bytes`.
///
/// # Safety
/// `bytes` is NULL or valid for a write of a `size_t`.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_size(max_particles: u32, max_beams: u32, bytes: *mut usize) -> ShatterStatus {
    guard(|| {
        let n = sim_bytes(max_particles as usize, max_beams as usize)?;
        // SAFETY: forwarded contract.
        unsafe { put(bytes, n) }
    })
}

/// Creates a simulation in `memory` (`len` bytes, aligned to
/// `shatter_sim_align()`, at least `shatter_sim_size()`), with `model`
/// (NULL: the defaults), room for `max_particles` and `max_beams`, and no
/// particles yet; the handle is written to `*sim` (it points into
/// `memory`). Nothing is allocated: `memory` must stay valid and unmoved
/// until the handle is destroyed or no longer used. Creating again over
/// the same memory replaces the simulation.
///
/// # Safety
/// `memory` is NULL or valid for reads and writes of `len` bytes; `model`
/// is NULL or valid for a read of a `ShatterModel`; `sim` is NULL or valid
/// for a write of a pointer.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_create(
    memory: *mut u8,
    len: usize,
    max_particles: u32,
    max_beams: u32,
    model: *const ShatterModel,
    sim: *mut *mut ShatterSim,
) -> ShatterStatus {
    guard(|| {
        if memory.is_null() || sim.is_null() {
            return Err(ShatterStatus::NullPointer);
        }
        if !(memory as usize).is_multiple_of(ALIGN) {
            return Err(ShatterStatus::BadAlignment);
        }
        let model = if model.is_null() {
            Model::default()
        } else {
            // SAFETY: non-null, readable by the contract.
            unsafe { model.read_unaligned() }.model()?
        };
        let (np, nb) = (max_particles as usize, max_beams as usize);
        let need = sim_bytes(np, nb)?;
        if len < need {
            return Err(ShatterStatus::BufferTooSmall);
        }
        // SAFETY: HANDLE_BYTES < need <= len, inside `memory`.
        let arenas = unsafe { memory.add(HANDLE_BYTES) };
        let target = Target::Memory { base: arenas, len: len - HANDLE_BYTES };
        let (built, used) = bump::carve(target, || build(np, nb, model.dt));
        if used.is_none() {
            return Err(ShatterStatus::BufferTooSmall);
        }
        let (state, stepper) = built?;
        let handle = memory.cast::<ShatterSim>();
        let value = ShatterSim { magic: MAGIC, model, state, stepper, last: None, broken_last_call: 0, error: None };
        // SAFETY: `memory` is aligned to ALIGN >= align_of::<ShatterSim>()
        // and its first HANDLE_BYTES bytes are not used by the arenas.
        unsafe { handle.write(value) };
        // SAFETY: checked non-null; writable by the contract.
        unsafe { sim.write_unaligned(handle) };
        Ok(())
    })
}

/// Marks the handle dead: later calls with it return
/// `SHATTER_STATUS_BAD_HANDLE`; its memory may then be reused or freed.
///
/// # Safety
/// As for every handle argument: NULL or a pointer returned by
/// `shatter_sim_create` whose memory is still valid.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_destroy(sim: *mut ShatterSim) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // Nothing to free: the sets only borrow the caller's memory.
        s.magic = 0;
        Ok(())
    })
}

/// Replaces the model (e.g. to switch breaking or the plate); a new time
/// step rescales the integrator's state, and the next step re-primes.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `model` NULL or readable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_set_model(sim: *mut ShatterSim, model: *const ShatterModel) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        if model.is_null() {
            return Err(ShatterStatus::NullPointer);
        }
        // SAFETY: non-null, readable by the contract.
        let m = unsafe { model.read_unaligned() }.model();
        let m = s.check(m)?;
        let r = s.state.particles.set_dt(m.dt);
        s.check(r)?;
        s.model = m;
        s.last = None;
        Ok(())
    })
}

/// Fills `*out` with the simulation's model.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_model(sim: *mut ShatterSim, out: *mut ShatterModel) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { put(out, ShatterModel::of(&s.model)) }
    })
}

/// Appends `count` particles (index = loading order). Stops at the first
/// that the kernel refuses (those before it stay loaded).
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `particles` NULL (with `count` 0) or
/// readable for `count` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_add_particles(
    sim: *mut ShatterSim,
    particles: *const ShatterParticle,
    count: usize,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        for p in unsafe { input(particles, count) }? {
            let group = u8::try_from(p.group).map_err(|_| ShatterStatus::BadArgument)?;
            let [w, x, y, z] = p.orientation;
            let init = ParticleInit {
                position: Vec3::from(p.position),
                velocity: Vec3::from(p.velocity),
                orientation: Quat::new(w, x, y, z),
                angular_velocity: Vec3::from(p.angular_velocity),
                radius: p.radius,
                mass: p.mass,
                inertia: p.inertia,
                group,
            };
            let r = s.state.particles.push(init);
            s.check(r)?;
        }
        Ok(())
    })
}

/// Appends `count` beams with explicit reference states (ids = loading
/// order of all beams and bonds). Stops at the first the kernel refuses.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `beams` NULL (with `count` 0) or
/// readable for `count` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_add_beams(
    sim: *mut ShatterSim,
    beams: *const ShatterBeam,
    count: usize,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        for b in unsafe { input(beams, count) }? {
            let reference = BeamReference {
                l0: b.rest_length,
                b_i: Vec3::from(b.b_i),
                b_j: Vec3::from(b.b_j),
                c_i: Vec3::from(b.c_i),
                c_j: Vec3::from(b.c_j),
                xi0: b.overlap,
            };
            let r = s.state.beams.push(BeamInit { i: b.i, j: b.j, reference, eps_th: b.eps_th, theta_th: b.theta_th });
            s.check(r)?;
        }
        Ok(())
    })
}

/// Appends `count` beams whose reference state is the current state of
/// their particles (`BeamReference::from_state`: stress-free as loaded).
/// Both particles must be loaded already.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `bonds` NULL (with `count` 0) or
/// readable for `count` values.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_add_bonds(
    sim: *mut ShatterSim,
    bonds: *const ShatterBond,
    count: usize,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        for b in unsafe { input(bonds, count) }? {
            let n = s.state.particles.len();
            if let Some(&end) = [b.i, b.j].iter().find(|&&e| e as usize >= n) {
                return s.check(Err(KernelError::BadIndex { what: "bond", index: end as usize }));
            }
            let (i, j, p) = (b.i as usize, b.j as usize, &s.state.particles);
            let reference = BeamReference::from_state(
                p.position(i),
                p.position(j),
                p.orientation(i),
                p.orientation(j),
                p.radius(i),
                p.radius(j),
            );
            let r = s.state.beams.push(BeamInit { i: b.i, j: b.j, reference, eps_th: b.eps_th, theta_th: b.theta_th });
            s.check(r)?;
        }
        Ok(())
    })
}

/// Runs `steps` time steps (after priming the integrator if the state is
/// new or was changed; `steps` = 0 only primes), and fills `*report` if it
/// is not NULL. Break events are counted, not kept.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `report` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_step(
    sim: *mut ShatterSim,
    steps: u64,
    report: *mut ShatterReport,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        let before = s.state.beams.broken_count();
        let mut run = || -> Result<(), ShatterStatus> {
            s.ensure_primed()?;
            for _ in 0..steps {
                let r = s.stepper.step(&s.model, &mut s.state, &Serial);
                s.last = Some(s.check(r)?);
                s.stepper.events_mut().clear();
            }
            Ok(())
        };
        let result = run();
        s.broken_last_call = (s.state.beams.broken_count() - before) as u64;
        result?;
        if !report.is_null() {
            // SAFETY: non-null, writable by the contract.
            unsafe { put(report, s.report()) }?;
        }
        Ok(())
    })
}

/// Fills `*out` with the current counters.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_report(sim: *mut ShatterSim, out: *mut ShatterReport) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { put(out, s.report()) }
    })
}

/// Copies a per-particle vector into `out` as x, y, z triples.
///
/// # Safety
/// `out` NULL (with `len` 0) or writable for `len` doubles.
unsafe fn copy_vectors(
    s: &ShatterSim,
    out: *mut f64,
    len: usize,
    value: impl Fn(&ParticleSet<Bump>, usize) -> Vec3,
) -> Result<(), ShatterStatus> {
    let p = &s.state.particles;
    // SAFETY: forwarded contract.
    let out = unsafe { output(out, len) }?;
    if out.len() < 3 * p.len() {
        return Err(ShatterStatus::BufferTooSmall);
    }
    for (i, xyz) in out.chunks_exact_mut(3).take(p.len()).enumerate() {
        xyz.copy_from_slice(value(p, i).as_slice());
    }
    Ok(())
}

/// Writes the particles' centre positions \[m\] as x, y, z triples into
/// `out` (`len` doubles, at least 3 per particle).
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL (with `len` 0) or
/// writable for `len` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_positions(sim: *mut ShatterSim, out: *mut f64, len: usize) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { copy_vectors(s, out, len, |p, i| p.position(i)) }
    })
}

/// Writes the particles' velocities \[m/s\] as x, y, z triples into `out`
/// (`len` doubles, at least 3 per particle).
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL (with `len` 0) or
/// writable for `len` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_velocities(sim: *mut ShatterSim, out: *mut f64, len: usize) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { copy_vectors(s, out, len, |p, i| p.velocity(i)) }
    })
}

/// Sets a per-particle vector from x, y, z triples in `xyz` (`len`
/// doubles, 3 per particle: all particles at once).
///
/// # Safety
/// `xyz` NULL (with `len` 0) or readable for `len` doubles.
unsafe fn set_vectors(
    s: &mut ShatterSim,
    xyz: *const f64,
    len: usize,
    set: impl Fn(&mut ParticleSet<Bump>, usize, Vec3),
) -> Result<(), ShatterStatus> {
    let p = &mut s.state.particles;
    // SAFETY: forwarded contract.
    let xyz = unsafe { input(xyz, len) }?;
    if xyz.len() != 3 * p.len() {
        return Err(ShatterStatus::BadArgument);
    }
    if xyz.iter().any(|v| !v.is_finite()) {
        let e = KernelError::BadParameter { name: "particle state", value: f64::NAN };
        return s.check(Err(e));
    }
    for (i, v) in xyz.chunks_exact(3).enumerate() {
        set(p, i, Vec3::new(v[0], v[1], v[2]));
    }
    Ok(())
}

/// Moves every particle to the centre given as x, y, z triples in `xyz`
/// \[m\] (`len` = 3 per particle); the next step re-primes. With the
/// beams loaded first, e.g. to place a specimen whose references were
/// computed where it was made.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `xyz` NULL (with `len` 0) or
/// readable for `len` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_set_positions(sim: *mut ShatterSim, xyz: *const f64, len: usize) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { set_vectors(s, xyz, len, |p, i, x| p.set_position(i, x)) }
    })
}

/// Sets every particle's velocity from x, y, z triples in `xyz` \[m/s\]
/// (`len` = 3 per particle); the next step re-primes.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `xyz` NULL (with `len` 0) or
/// readable for `len` doubles.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_set_velocities(
    sim: *mut ShatterSim,
    xyz: *const f64,
    len: usize,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { set_vectors(s, xyz, len, |p, i, v| p.set_velocity(i, v)) }
    })
}

/// Writes one flag per beam, indexed by beam id (loading order): 1 broken,
/// 0 intact; `len` must be at least the number of beams.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL (with `len` 0) or
/// writable for `len` bytes.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_broken(sim: *mut ShatterSim, out: *mut u8, len: usize) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        let b = &s.state.beams;
        // SAFETY: forwarded contract.
        let out = unsafe { output(out, len) }?;
        if out.len() < b.len() {
            return Err(ShatterStatus::BufferTooSmall);
        }
        // Compaction moves broken beams; the id is what the caller knows.
        for k in 0..b.len() {
            out[b.id(k) as usize] = b.is_broken(k) as u8;
        }
        Ok(())
    })
}

/// Fills `*out` with the energy ledger after the last step (or priming).
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_energy(sim: *mut ShatterSim, out: *mut ShatterEnergy) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        let e = s.last.map(|r| r.energy).unwrap_or(s.state.energy);
        // SAFETY: forwarded contract.
        unsafe { put(out, ShatterEnergy::from(&e)) }
    })
}

/// Writes the 64-bit FNV-1a hash of the complete dynamic state to `*out`:
/// the same value as `shatter_host::simulation::state_hash`, so equal
/// hashes mean bit-identical runs across builds and platforms.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `out` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_state_hash(sim: *mut ShatterSim, out: *mut u64) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        unsafe { put(out, state_hash(&s.state)) }
    })
}

/// A `fmt::Write` into a fixed byte buffer that keeps room for a NUL and
/// counts what did not fit.
struct Cursor<'a> {
    buf: &'a mut [u8],
    len: usize,
    needed: usize,
}

impl Write for Cursor<'_> {
    fn write_str(&mut self, s: &str) -> core::fmt::Result {
        let room = self.buf.len().saturating_sub(1).saturating_sub(self.len);
        let n = s.len().min(room);
        self.buf[self.len..self.len + n].copy_from_slice(&s.as_bytes()[..n]);
        self.len += n;
        self.needed += s.len();
        Ok(())
    }
}

/// Writes the kernel's message for the last error of this handle (e.g.
/// "arena `particles` is full (capacity 8)"; empty if none) into `buf`,
/// NUL-terminated and truncated to `len` bytes; `*needed` (if not NULL)
/// gets the full length without the NUL.
///
/// # Safety
/// `sim` as for `shatter_sim_destroy`; `buf` NULL (with `len` 0) or
/// writable for `len` bytes; `needed` NULL or writable.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn shatter_sim_last_error(
    sim: *mut ShatterSim,
    buf: *mut c_char,
    len: usize,
    needed: *mut usize,
) -> ShatterStatus {
    guard(|| {
        // SAFETY: forwarded contract.
        let s = unsafe { live(sim) }?;
        // SAFETY: forwarded contract.
        let buf = unsafe { output(buf.cast::<u8>(), len) }?;
        let mut c = Cursor { buf, len: 0, needed: 0 };
        if let Some(e) = s.error {
            // Cursor::write_str never fails.
            let _ = write!(c, "{e}");
        }
        if let Some(nul) = c.buf.get_mut(c.len) {
            *nul = 0;
        }
        if !needed.is_null() {
            // SAFETY: non-null, writable by the contract.
            unsafe { put(needed, c.needed) }?;
        }
        Ok(())
    })
}
