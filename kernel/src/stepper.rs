//! The time step. [`Stepper::step`] runs these phases, in this order, over
//! the [`State`]:
//!
//! 1. **predict** (per particle): Gear predictor for positions and
//!    quaternions; normalised orientations, velocities and angular velocities
//!    of the predicted state go to scratch.
//! 2. **detect** (serial, O(N)): spatial-hash grid and the contact list.
//! 3. **beams** (per beam): the beam force law of [`crate::beam`] and the
//!    breaking rule of [`crate::breaking`] on the predicted state; a beam
//!    that breaks contributes nothing from this step on.
//! 4. **contacts** (per contact): Hertz forces of [`crate::contacts`].
//! 5. **break** (serial, beam order): broken beams are marked, their energy
//!    booked as released and one [`BreakEvent`] each is reported.
//! 6. **gather and correct** (per particle): each particle sums its beam and
//!    contact forces in a fixed order, adds the plate and the field, and the
//!    Gear corrector advances it.
//! 7. **account** (serial): energy sums in index order, the clock, and the
//!    compaction of broken beams out of the force loop.
//!
//! Phases 1, 3, 4 and 6 are split into tasks over disjoint index ranges and
//! run through the caller's [`Executor`]; since each task writes only its own
//! range and every sum is formed afterwards in index order, the result does
//! not depend on the executor or the number of threads.

use crate::KernelError;
use crate::beam::{self, BeamFrame, BeamStiffness};
use crate::breaking;
use crate::contacts::{self, Body, ContactList, Neighbour, OverlapTable};
use crate::energy::EnergyLedger;
use crate::events::{BreakEvent, BreakMode, EventBuffer};
use crate::exec::{Executor, MAX_TASKS, chunking};
use crate::field;
use crate::gear;
use crate::grid::{self, Grid};
use crate::math::{Quat, Vec3, normalized, rotate_inv};
use crate::params::{GroupMotion, Model};
use crate::plate;
use crate::state::State;
use crate::storage::{Allocate, Splitter, Storage};

/// Sizes of the stepper's scratch arenas.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capacity {
    /// Most particles.
    pub particles: usize,
    /// Most beams.
    pub beams: usize,
    /// Most particle-particle contacts in one step.
    pub contacts: usize,
    /// Most pairs in the contact neighbour list.
    pub neighbours: usize,
    /// Most break events held between drains.
    pub events: usize,
    /// Buckets of the contact grid's hash table (rounded up to a power of
    /// two).
    pub grid_buckets: usize,
}

impl Capacity {
    /// Capacities for `particles` particles and `beams` beams: 8 contacts
    /// and 16 listed neighbours per particle, an event slot per beam, 2 grid
    /// buckets per particle.
    pub fn for_sets(particles: usize, beams: usize) -> Self {
        Self {
            particles,
            beams,
            contacts: 8 * particles + 64,
            neighbours: 16 * particles + 64,
            events: beams,
            grid_buckets: (2 * particles).max(64).next_power_of_two(),
        }
    }
}

/// The stepper's scratch: per-particle, per-beam and per-contact results of
/// the current step and the incidence tables that route them to particles.
/// Nothing in it outlives a step except caches rebuilt from the state.
pub struct Scratch<S: Storage> {
    /// Unit orientation of the predicted state.
    pub qn: S::Buf<Quat>,
    /// Lab angular velocity of the predicted state \[rad/s\].
    pub omega: S::Buf<Vec3>,
    /// Velocity of the predicted state \[m/s\].
    pub vel: S::Buf<Vec3>,
    /// Total force at the last evaluation \[N\].
    pub force: S::Buf<Vec3>,
    /// Total torque at the last evaluation \[N m\].
    pub torque: S::Buf<Vec3>,
    /// Per-particle energy and power terms: translational and rotational
    /// kinetic \[J\], plate and field energy \[J\], plate, global-damping and
    /// boundary power \[W\], plate normal force \[N\].
    pub terms: S::Buf<[f64; 8]>,
    /// Beam incidence: `binc_start\[p\]..binc_start\[p + 1\]` in `binc`.
    pub binc_start: S::Buf<u32>,
    /// Beam incidence entries: beam position * 2 + end (0 = i, 1 = j).
    pub binc: S::Buf<u32>,
    /// Contact incidence: `cinc_start\[p\]..cinc_start\[p + 1\]` in `cinc`.
    pub cinc_start: S::Buf<u32>,
    /// Contact incidence entries: contact * 2 + side.
    pub cinc: S::Buf<u32>,
    /// Bonded-overlap table start per particle.
    pub ov_start: S::Buf<u32>,
    /// Bonded-overlap partner.
    pub ov_partner: S::Buf<u32>,
    /// Bonded-overlap xi0 \[m\].
    pub ov_xi0: S::Buf<f64>,
    /// Force on j of each live beam \[N\].
    pub b_f: S::Buf<Vec3>,
    /// Torques on i and j of each live beam \[N m\].
    pub b_t: S::Buf<[Vec3; 2]>,
    /// Elastic energy of each live beam \[J\].
    pub b_u: S::Buf<f64>,
    /// 0, or the [`BreakMode`] of a beam that broke in this step.
    pub b_state: S::Buf<u8>,
    /// Contact pairs and initial overlap.
    pub c_i: S::Buf<u32>,
    /// Second particle of each contact.
    pub c_j: S::Buf<u32>,
    /// Initial overlap of each contact \[m\].
    pub c_xi0: S::Buf<f64>,
    /// Force on j of each contact \[N\].
    pub c_f: S::Buf<Vec3>,
    /// Torques on i and j of each contact \[N m\].
    pub c_t: S::Buf<[Vec3; 2]>,
    /// Energy \[J\] and dissipated power \[W\] of each contact.
    pub c_e: S::Buf<[f64; 2]>,
    /// Grid bucket of each particle.
    pub g_key: S::Buf<u32>,
    /// Grid bucket ends (buckets + 1 entries).
    pub g_start: S::Buf<u32>,
    /// Particles sorted by bucket.
    pub g_sorted: S::Buf<u32>,
    /// Grid cell of each particle.
    pub g_cell: S::Buf<[i64; 3]>,
    /// The contact neighbour list.
    pub nb: S::Buf<Neighbour>,
    /// Positions when the neighbour list was built \[m\].
    pub x_ref: S::Buf<Vec3>,
    /// State saved while priming probes one step ahead.
    pub save: S::Buf<Saved>,
}

/// What priming saves of a particle while it probes the forces one step
/// ahead (to start the Gear vector with the third derivative, not zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saved {
    /// r_0, r_1 of the position \[m\].
    pub x: [Vec3; 2],
    /// q_0..q_4 of the orientation \[-\].
    pub q: [Quat; 5],
    /// Force and torque at the primed state \[N\], \[N m\].
    pub load: [Vec3; 2],
    /// Corrector difference of the probe step for position \[m\] ...
    pub dx: Vec3,
    /// ... and for the quaternion \[-\].
    pub dq: Quat,
}

impl Saved {
    const ZERO: Self = Self {
        x: [Vec3::new(0.0, 0.0, 0.0); 2],
        q: [Quat::new(0.0, 0.0, 0.0, 0.0); 5],
        load: [Vec3::new(0.0, 0.0, 0.0); 2],
        dx: Vec3::new(0.0, 0.0, 0.0),
        dq: Quat::new(0.0, 0.0, 0.0, 0.0),
    };
}

const T_KE_T: usize = 0;
const T_KE_R: usize = 1;
const T_U_PLATE: usize = 2;
const T_U_FIELD: usize = 3;
const T_P_PLATE: usize = 4;
const T_P_GLOBAL: usize = 5;
const T_P_BOUNDARY: usize = 6;
const T_F_PLATE: usize = 7;

impl<S: Allocate> Scratch<S> {
    /// Scratch for `cap`.
    pub fn allocate(cap: &Capacity) -> Self {
        let (n, b, c) = (cap.particles, cap.beams, cap.contacts);
        let h = cap.grid_buckets.max(1).next_power_of_two();
        let z = Vec3::zeros();
        Self {
            qn: S::filled(n, Quat::identity()),
            omega: S::filled(n, z),
            vel: S::filled(n, z),
            force: S::filled(n, z),
            torque: S::filled(n, z),
            terms: S::filled(n, [0.0; 8]),
            binc_start: S::filled(n + 1, 0),
            binc: S::filled(2 * b, 0),
            cinc_start: S::filled(n + 1, 0),
            cinc: S::filled(2 * c, 0),
            ov_start: S::filled(n + 1, 0),
            ov_partner: S::filled(b, 0),
            ov_xi0: S::filled(b, 0.0),
            b_f: S::filled(b, z),
            b_t: S::filled(b, [z; 2]),
            b_u: S::filled(b, 0.0),
            b_state: S::filled(b, 0),
            c_i: S::filled(c, 0),
            c_j: S::filled(c, 0),
            c_xi0: S::filled(c, 0.0),
            c_f: S::filled(c, z),
            c_t: S::filled(c, [z; 2]),
            c_e: S::filled(c, [0.0; 2]),
            g_key: S::filled(n, 0),
            g_start: S::filled(h + 1, 0),
            g_sorted: S::filled(n, 0),
            g_cell: S::filled(n, [0; 3]),
            nb: S::filled(cap.neighbours, Neighbour::EMPTY),
            x_ref: S::filled(n, z),
            save: S::filled(n, Saved::ZERO),
        }
    }
}

impl<S: Storage> Scratch<S> {
    /// The capacity these buffers serve, or the first inconsistent length.
    fn capacity(&self, events: usize) -> Result<Capacity, KernelError> {
        use crate::sets::check_len;
        let n = self.qn.as_ref().len();
        let b = self.b_u.as_ref().len();
        let c = self.c_i.as_ref().len();
        let h = self.g_start.as_ref().len().saturating_sub(1);
        if !h.is_power_of_two() {
            return Err(KernelError::BadParameter { name: "grid buckets (power of two)", value: h as f64 });
        }
        for (what, expected, found) in [
            ("scratch.omega", n, self.omega.as_ref().len()),
            ("scratch.vel", n, self.vel.as_ref().len()),
            ("scratch.force", n, self.force.as_ref().len()),
            ("scratch.torque", n, self.torque.as_ref().len()),
            ("scratch.terms", n, self.terms.as_ref().len()),
            ("scratch.binc_start", n + 1, self.binc_start.as_ref().len()),
            ("scratch.binc", 2 * b, self.binc.as_ref().len()),
            ("scratch.cinc_start", n + 1, self.cinc_start.as_ref().len()),
            ("scratch.cinc", 2 * c, self.cinc.as_ref().len()),
            ("scratch.ov_start", n + 1, self.ov_start.as_ref().len()),
            ("scratch.ov_partner", b, self.ov_partner.as_ref().len()),
            ("scratch.ov_xi0", b, self.ov_xi0.as_ref().len()),
            ("scratch.b_f", b, self.b_f.as_ref().len()),
            ("scratch.b_t", b, self.b_t.as_ref().len()),
            ("scratch.b_state", b, self.b_state.as_ref().len()),
            ("scratch.c_j", c, self.c_j.as_ref().len()),
            ("scratch.c_xi0", c, self.c_xi0.as_ref().len()),
            ("scratch.c_f", c, self.c_f.as_ref().len()),
            ("scratch.c_t", c, self.c_t.as_ref().len()),
            ("scratch.c_e", c, self.c_e.as_ref().len()),
            ("scratch.g_key", n, self.g_key.as_ref().len()),
            ("scratch.g_sorted", n, self.g_sorted.as_ref().len()),
            ("scratch.save", n, self.save.as_ref().len()),
            ("scratch.g_cell", n, self.g_cell.as_ref().len()),
            ("scratch.x_ref", n, self.x_ref.as_ref().len()),
        ] {
            check_len(what, expected, found)?;
        }
        Ok(Capacity {
            particles: n,
            beams: b,
            contacts: c,
            neighbours: self.nb.as_ref().len(),
            events,
            grid_buckets: h,
        })
    }
}

/// What a step did.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepReport {
    /// The step counter after the step.
    pub step: u64,
    /// Simulated time after the step \[s\].
    pub time: f64,
    /// Beams broken in this step.
    pub broken: usize,
    /// Particle-particle contacts with a force.
    pub contacts: usize,
    /// Particles touching the plate.
    pub plate_contacts: usize,
    /// Total normal force on the plate \[N\].
    pub plate_force: f64,
    /// Break events that did not fit the event buffer (the beams broke all
    /// the same); always 0 when the buffer holds one slot per beam.
    pub events_lost: usize,
    /// The energy terms after the step.
    pub energy: EnergyLedger,
}

/// The stepper: phase order and scratch, no persistent state.
pub struct Stepper<S: Storage> {
    cap: Capacity,
    s: Scratch<S>,
    events: EventBuffer<S>,
    contacts: usize,
    beams_seen: Option<u64>,
    /// Entries of the neighbour list, and the skin it was built with \[m\]
    /// (`None`: to be rebuilt).
    neighbours: usize,
    skin: Option<f64>,
}

impl<S: Allocate> Stepper<S> {
    /// A stepper with freshly allocated scratch for `cap`.
    pub fn allocate(mut cap: Capacity) -> Self {
        // Consistent by construction: no validation, so no failure path.
        cap.grid_buckets = cap.grid_buckets.max(1).next_power_of_two();
        Self::from_parts(cap, Scratch::allocate(&cap), EventBuffer::allocate(cap.events))
    }
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// Evaluate at the current state and derive the higher derivatives.
    Prime,
    /// Evaluate one predicted step ahead without changing the state.
    Probe,
    /// A full predictor-corrector step.
    Step,
}

impl<S: Storage> Stepper<S> {
    /// A stepper over caller-provided scratch and event buffer.
    pub fn new(scratch: Scratch<S>, events: EventBuffer<S>) -> Result<Self, KernelError> {
        let cap = scratch.capacity(events.capacity())?;
        Ok(Self::from_parts(cap, scratch, events))
    }

    fn from_parts(cap: Capacity, s: Scratch<S>, events: EventBuffer<S>) -> Self {
        Self { cap, s, events, contacts: 0, beams_seen: None, neighbours: 0, skin: None }
    }

    /// The capacities this stepper serves.
    pub fn capacity(&self) -> Capacity {
        self.cap
    }

    /// Break events since the host last cleared them.
    pub fn events(&self) -> &EventBuffer<S> {
        &self.events
    }

    /// The event buffer, for the host to drain.
    pub fn events_mut(&mut self) -> &mut EventBuffer<S> {
        &mut self.events
    }

    /// Total force on each particle at the last force evaluation \[N\].
    pub fn forces(&self) -> &[Vec3] {
        self.s.force.as_ref()
    }

    /// Total torque on each particle at the last force evaluation \[N m\].
    pub fn torques(&self) -> &[Vec3] {
        self.s.torque.as_ref()
    }

    /// Contacts with a force at the last evaluation.
    pub fn contact_count(&self) -> usize {
        self.contacts
    }

    /// Derives the Gear derivatives from the current forces (done
    /// automatically by the first step after any outside change of the
    /// state) and fills the energy ledger.
    ///
    /// MODEL.md §6 starts with r_2 from the forces and r_3..r_5 = 0; that
    /// start leaves an energy error of about (w dt)^2/6 in every mode that
    /// is loaded at the start (4e-4 for the axial beam mode at dt = 1e-8 s).
    /// Priming therefore also probes one step ahead and sets r_3 from the
    /// change of the force (r_3 += delta/3, delta the corrector difference
    /// of the probe step), which removes that error; the state itself is
    /// restored bit for bit.
    pub fn prime<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        self.prepare(model, state)?;
        self.prime_prepared(model, state, exec)
    }

    fn prime_prepared<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        let report = self.run(model, state, exec, Mode::Prime)?;
        self.probe(model, state, exec)?;
        Ok(report)
    }

    /// The look-ahead of [`Self::prime`].
    fn probe<E: Executor>(&mut self, model: &Model, state: &mut State<S>, exec: &E) -> Result<(), KernelError> {
        let n = state.particles.len();
        {
            let a = &state.particles.arena;
            let s = &mut self.s;
            for (i, sv) in s.save.as_mut()[..n].iter_mut().enumerate() {
                sv.x = [a.x[0].as_ref()[i], a.x[1].as_ref()[i]];
                sv.q = core::array::from_fn(|d| a.q[d].as_ref()[i]);
                sv.load = [s.force.as_ref()[i], s.torque.as_ref()[i]];
            }
        }
        let contacts = self.contacts;
        let moved = self.predict(model, state, exec, Mode::Step);
        let detected = self.detect(model, state, moved);
        if detected.is_ok() {
            self.beam_forces(model, state, exec, Mode::Probe);
            self.contact_forces(model, state, exec);
            self.gather_correct(model, state, exec, Mode::Probe, exec.threads());
        }
        let a = &mut state.particles.arena;
        let s = &mut self.s;
        for (i, sv) in s.save.as_ref()[..n].iter().enumerate() {
            a.x[0].as_mut()[i] = sv.x[0];
            a.x[1].as_mut()[i] = sv.x[1];
            for d in 0..5 {
                a.q[d].as_mut()[i] = sv.q[d];
            }
            s.force.as_mut()[i] = sv.load[0];
            s.torque.as_mut()[i] = sv.load[1];
            if detected.is_ok() {
                a.x[3].as_mut()[i] += sv.dx * (1.0 / 3.0);
                a.q[3].as_mut()[i] += sv.dq * (1.0 / 3.0);
            }
        }
        self.contacts = contacts;
        detected
    }

    /// Advances the state by one time step `model.dt`.
    pub fn step<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        self.prepare(model, state)?;
        if !state.particles.primed {
            self.prime_prepared(model, state, exec)?;
        }
        self.run(model, state, exec, Mode::Step)
    }

    /// Checks capacities and parameters, adopts the model's dt, and rebuilds
    /// the beam tables when the beams changed.
    fn prepare(&mut self, model: &Model, state: &mut State<S>) -> Result<(), KernelError> {
        model.validate()?;
        let n = state.particles.len();
        if n > self.cap.particles {
            return Err(KernelError::CapacityExceeded { what: "stepper particles", capacity: self.cap.particles });
        }
        if state.beams.len() > self.cap.beams {
            return Err(KernelError::CapacityExceeded { what: "stepper beams", capacity: self.cap.beams });
        }
        if state.particles.dt() != model.dt {
            state.particles.set_dt(model.dt)?;
        }
        if self.beams_seen != Some(state.beams.generation()) {
            self.rebuild_beam_tables(state)?;
            self.beams_seen = Some(state.beams.generation());
            self.skin = None;
        }
        Ok(())
    }

    /// Beam incidence (live beams) and the bonded-overlap table (all beams).
    fn rebuild_beam_tables(&mut self, state: &State<S>) -> Result<(), KernelError> {
        let n = state.particles.len();
        let beams = &state.beams;
        let (bi, bj) = (beams.arena.i.as_ref(), beams.arena.j.as_ref());
        for k in 0..beams.len() {
            for p in [bi[k], bj[k]] {
                if p as usize >= n {
                    return Err(KernelError::BadIndex { what: "beam", index: p as usize });
                }
            }
        }
        let live = beams.live();
        let start = &mut self.s.binc_start.as_mut()[..n + 1];
        start.fill(0);
        for k in 0..live {
            start[bi[k] as usize + 1] += 1;
            start[bj[k] as usize + 1] += 1;
        }
        for p in 0..n {
            start[p + 1] += start[p];
        }
        let binc = self.s.binc.as_mut();
        // Fill with a cursor per particle, then restore the starts.
        for k in 0..live {
            for (end, p) in [(0u32, bi[k]), (1, bj[k])] {
                let s = &mut start[p as usize];
                binc[*s as usize] = (k as u32) << 1 | end;
                *s += 1;
            }
        }
        for p in (0..n).rev() {
            start[p + 1] = start[p];
        }
        start[0] = 0;

        let ov_start = &mut self.s.ov_start.as_mut()[..n + 1];
        let xi0 = beams.arena.xi0.as_ref();
        ov_start.fill(0);
        for k in 0..beams.len() {
            if xi0[k] > 0.0 {
                ov_start[bi[k].min(bj[k]) as usize + 1] += 1;
            }
        }
        for p in 0..n {
            ov_start[p + 1] += ov_start[p];
        }
        let (partner, ov_xi0) = (self.s.ov_partner.as_mut(), self.s.ov_xi0.as_mut());
        for k in 0..beams.len() {
            if xi0[k] > 0.0 {
                let (a, b) = (bi[k].min(bj[k]), bi[k].max(bj[k]));
                let s = &mut ov_start[a as usize];
                partner[*s as usize] = b;
                ov_xi0[*s as usize] = xi0[k];
                *s += 1;
            }
        }
        for p in (0..n).rev() {
            ov_start[p + 1] = ov_start[p];
        }
        ov_start[0] = 0;
        Ok(())
    }

    fn run<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
    ) -> Result<StepReport, KernelError> {
        let threads = exec.threads();
        if mode == Mode::Prime {
            self.skin = None;
        }
        let moved = self.predict(model, state, exec, mode);
        self.detect(model, state, moved)?;
        let breaks = self.beam_forces(model, state, exec, mode);
        self.contact_forces(model, state, exec);
        let (broken, released, lost) = if breaks > 0 { self.apply_breaks(state) } else { (0, 0.0, 0) };
        let bad = self.gather_correct(model, state, exec, mode, threads);
        let mut report = self.account(model, state, mode, released);
        report.broken = broken;
        report.events_lost = lost;
        if let Some(p) = bad {
            return Err(KernelError::NonFinite { particle: p, step: state.clock.step });
        }
        if mode == Mode::Prime {
            state.particles.primed = true;
        }
        Ok(report)
    }

    /// Phase 1; returns the largest squared displacement since the
    /// neighbour list was built \[m^2\].
    fn predict<E: Executor>(&mut self, model: &Model, state: &mut State<S>, exec: &E, mode: Mode) -> f64 {
        struct Task<'a> {
            x: [&'a mut [Vec3]; 6],
            q: [&'a mut [Quat]; 6],
            group: &'a [u8],
            x_ref: &'a [Vec3],
            qn: &'a mut [Quat],
            omega: &'a mut [Vec3],
            vel: &'a mut [Vec3],
            moved: f64,
        }
        let n = state.particles.len();
        let (count, size) = chunking(n, exec.threads());
        let a = &mut state.particles.arena;
        let mut xs = a.x.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut qs = a.q.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let group = &a.group.as_ref()[..n];
        let mut qn = Splitter::new(&mut self.s.qn.as_mut()[..n]);
        let mut om = Splitter::new(&mut self.s.omega.as_mut()[..n]);
        let mut ve = Splitter::new(&mut self.s.vel.as_mut()[..n]);
        let x_ref = &self.s.x_ref.as_ref()[..n];
        let mut tasks: heapless::Vec<Task<'_>, MAX_TASKS> = heapless::Vec::new();
        for t in 0..count {
            let r = t * size..((t + 1) * size).min(n);
            let _ = tasks.push(Task {
                x: xs.each_mut().map(|s| s.take(r.len())),
                q: qs.each_mut().map(|s| s.take(r.len())),
                group: &group[r.clone()],
                x_ref: &x_ref[r.clone()],
                qn: qn.take(r.len()),
                omega: om.take(r.len()),
                vel: ve.take(r.len()),
                moved: 0.0,
            });
        }
        let dt = model.dt;
        let groups = &model.groups;
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for k in 0..t.qn.len() {
                let g = t.group[k] as usize;
                let motion = if g == 0 { &GroupMotion::FREE } else { &groups[g] };
                let mut x: [Vec3; 6] = core::array::from_fn(|d| t.x[d][k]);
                let mut q: [Quat; 6] = core::array::from_fn(|d| t.q[d][k]);
                for (axis, &fixed) in motion.axes.iter().enumerate() {
                    if fixed {
                        x[1][axis] = motion.velocity[axis] * dt;
                        for r in &mut x[2..] {
                            r[axis] = 0.0;
                        }
                    }
                }
                if motion.fix_rotation {
                    for r in &mut q[1..] {
                        *r = Quat::new(0.0, 0.0, 0.0, 0.0);
                    }
                }
                if mode == Mode::Step {
                    gear::predict(&mut x);
                    gear::predict(&mut q);
                }
                let qu = normalized(&q[0]);
                let qd = q[1] * (1.0 / dt);
                t.qn[k] = qu;
                t.omega[k] = 2.0 * (qd * qu.conjugate()).imag();
                t.vel[k] = x[1] * (1.0 / dt);
                t.moved = t.moved.max((x[0] - t.x_ref[k]).norm_squared());
                for d in 0..6 {
                    t.x[d][k] = x[d];
                    t.q[d][k] = q[d];
                }
            }
        });
        tasks.iter().fold(0.0, |m, t| m.max(t.moved))
    }

    /// Phase 2: the neighbour list when it is stale, then the contacts.
    fn detect(&mut self, model: &Model, state: &State<S>, moved: f64) -> Result<(), KernelError> {
        let n = state.particles.len();
        let positions = &state.particles.arena.x[0].as_ref()[..n];
        let radii = &state.particles.arena.radius.as_ref()[..n];
        let s = &mut self.s;
        let stale = match self.skin {
            None => true,
            Some(skin) => 4.0 * moved > skin * skin,
        };
        if stale {
            let r_max = radii.iter().fold(0.0f64, |a, &r| a.max(r));
            let skin = model.skin * r_max;
            let inv_h = if r_max > 0.0 { 1.0 / (2.0 * r_max + skin) } else { 1.0 };
            grid::build(
                positions,
                inv_h,
                &mut s.g_key.as_mut()[..n],
                &mut s.g_cell.as_mut()[..n],
                s.g_start.as_mut(),
                &mut s.g_sorted.as_mut()[..n],
            );
            let g = Grid {
                inv_h,
                mask: (s.g_start.as_ref().len() - 2) as u64,
                start: s.g_start.as_ref(),
                sorted: &s.g_sorted.as_ref()[..n],
                cells: &s.g_cell.as_ref()[..n],
            };
            let table = OverlapTable {
                start: &s.ov_start.as_ref()[..n + 1],
                partner: s.ov_partner.as_ref(),
                xi0: s.ov_xi0.as_ref(),
            };
            self.neighbours = contacts::build_neighbours(positions, radii, skin, &g, &table, s.nb.as_mut())
                .map_err(|_| KernelError::CapacityExceeded { what: "neighbours", capacity: self.cap.neighbours })?;
            s.x_ref.as_mut()[..n].copy_from_slice(positions);
            self.skin = Some(skin);
        }
        let mut list = ContactList { i: s.c_i.as_mut(), j: s.c_j.as_mut(), xi0: s.c_xi0.as_mut() };
        let found = contacts::filter(positions, radii, &s.nb.as_ref()[..self.neighbours], &mut list)
            .map_err(|_| KernelError::CapacityExceeded { what: "contacts", capacity: self.cap.contacts })?;
        self.contacts = found;

        // Contact incidence, for the per-particle gather.
        let start = &mut s.cinc_start.as_mut()[..n + 1];
        start.fill(0);
        let (ci, cj) = (&s.c_i.as_ref()[..found], &s.c_j.as_ref()[..found]);
        for c in 0..found {
            start[ci[c] as usize + 1] += 1;
            start[cj[c] as usize + 1] += 1;
        }
        for p in 0..n {
            start[p + 1] += start[p];
        }
        let cinc = s.cinc.as_mut();
        for c in 0..found {
            for (side, p) in [(0u32, ci[c]), (1, cj[c])] {
                let st = &mut start[p as usize];
                cinc[*st as usize] = (c as u32) << 1 | side;
                *st += 1;
            }
        }
        for p in (0..n).rev() {
            start[p + 1] = start[p];
        }
        start[0] = 0;
        Ok(())
    }

    /// Phase 3; returns the number of beams that broke.
    fn beam_forces<E: Executor>(&mut self, model: &Model, state: &mut State<S>, exec: &E, mode: Mode) -> usize {
        struct Task<'a> {
            start: usize,
            f: &'a mut [Vec3],
            t: &'a mut [[Vec3; 2]],
            u: &'a mut [f64],
            state: &'a mut [u8],
            last_u: &'a mut [f64],
            breaks: usize,
        }
        let live = state.beams.live();
        let (count, size) = chunking(live, exec.threads());
        let s = &mut self.s;
        let mut fs = Splitter::new(&mut s.b_f.as_mut()[..live]);
        let mut ts = Splitter::new(&mut s.b_t.as_mut()[..live]);
        let mut us = Splitter::new(&mut s.b_u.as_mut()[..live]);
        let mut ss = Splitter::new(&mut s.b_state.as_mut()[..live]);
        let b = &mut state.beams.arena;
        let mut ls = Splitter::new(&mut b.energy.as_mut()[..live]);
        let mut tasks: heapless::Vec<Task<'_>, MAX_TASKS> = heapless::Vec::new();
        for t in 0..count {
            let len = size.min(live - t * size);
            let _ = tasks.push(Task {
                start: t * size,
                f: fs.take(len),
                t: ts.take(len),
                u: us.take(len),
                state: ss.take(len),
                last_u: ls.take(len),
                breaks: 0,
            });
        }
        let (bi, bj, l0) = (b.i.as_ref(), b.j.as_ref(), b.l0.as_ref());
        let (b_i, b_j, c_i, c_j) = (b.b_i.as_ref(), b.b_j.as_ref(), b.c_i.as_ref(), b.c_j.as_ref());
        let (eps_th, theta_th, broken) = (b.eps_th.as_ref(), b.theta_th.as_ref(), b.broken.as_ref());
        let x = state.particles.arena.x[0].as_ref();
        let qn = s.qn.as_ref();
        let k = BeamStiffness::from_params(&model.beam);
        let breaking = model.breaking;
        let can_break = breaking.enabled && mode == Mode::Step;
        let record = mode != Mode::Probe;
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for o in 0..t.f.len() {
                let m = t.start + o;
                if broken[m] != 0 {
                    t.f[o] = Vec3::zeros();
                    t.t[o] = [Vec3::zeros(); 2];
                    t.u[o] = 0.0;
                    t.state[o] = 0;
                    continue;
                }
                let (i, j) = (bi[m] as usize, bj[m] as usize);
                let frame = BeamFrame { l0: l0[m], b_i: b_i[m], b_j: b_j[m], c_i: c_i[m], c_j: c_j[m] };
                let r = beam::respond(&x[i], &x[j], &qn[i], &qn[j], &frame, &k);
                t.u[o] = r.energy;
                let mode =
                    if can_break { breaking::check(&r.deformation(), eps_th[m], theta_th[m], &breaking) } else { None };
                match mode {
                    None => {
                        t.f[o] = r.f_j;
                        t.t[o] = [r.t_i, r.t_j];
                        t.state[o] = 0;
                        if record {
                            t.last_u[o] = r.energy;
                        }
                    }
                    Some(bm) => {
                        t.f[o] = Vec3::zeros();
                        t.t[o] = [Vec3::zeros(); 2];
                        t.state[o] = bm as u8;
                        // The force acted at the last evaluation, not at this
                        // one: release the trapezoidal mean of the two energies.
                        t.u[o] = 0.5 * (t.last_u[o] + r.energy);
                        t.last_u[o] = 0.0;
                        t.breaks += 1;
                    }
                }
            }
        });
        tasks.iter().map(|t| t.breaks).sum()
    }

    /// Phase 4.
    fn contact_forces<E: Executor>(&mut self, model: &Model, state: &State<S>, exec: &E) {
        struct Task<'a> {
            start: usize,
            f: &'a mut [Vec3],
            t: &'a mut [[Vec3; 2]],
            e: &'a mut [[f64; 2]],
        }
        let nc = self.contacts;
        let (count, size) = chunking(nc, exec.threads());
        let s = &mut self.s;
        let mut fs = Splitter::new(&mut s.c_f.as_mut()[..nc]);
        let mut ts = Splitter::new(&mut s.c_t.as_mut()[..nc]);
        let mut es = Splitter::new(&mut s.c_e.as_mut()[..nc]);
        let mut tasks: heapless::Vec<Task<'_>, MAX_TASKS> = heapless::Vec::new();
        for t in 0..count {
            let len = size.min(nc - t * size);
            let _ = tasks.push(Task { start: t * size, f: fs.take(len), t: ts.take(len), e: es.take(len) });
        }
        let p = &state.particles.arena;
        let (x, r, m) = (p.x[0].as_ref(), p.radius.as_ref(), p.mass.as_ref());
        let (vel, omega) = (s.vel.as_ref(), s.omega.as_ref());
        let (ci, cj, cxi0) = (s.c_i.as_ref(), s.c_j.as_ref(), s.c_xi0.as_ref());
        let e_star = model.contact.pair_modulus();
        let mu = model.contact.friction;
        let damping = model.contact.damping;
        let body = |i: usize| Body { x: x[i], v: vel[i], omega: omega[i], r: r[i], m: m[i] };
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for o in 0..t.f.len() {
                let c = t.start + o;
                let resp =
                    contacts::respond(&body(ci[c] as usize), &body(cj[c] as usize), cxi0[c], e_star, mu, &damping);
                t.f[o] = resp.f_j;
                t.t[o] = [resp.t_i, resp.t_j];
                t.e[o] = [resp.energy, resp.power];
            }
        });
    }

    /// Phase 5: (beams broken, energy released \[J\], events lost).
    fn apply_breaks(&mut self, state: &mut State<S>) -> (usize, f64, usize) {
        let live = state.beams.live();
        let step = state.clock.step + 1;
        let dt = state.particles.dt();
        let time = state.clock.time + dt;
        let (mut broken, mut released, mut lost) = (0, 0.0, 0);
        for k in 0..live {
            let code = self.s.b_state.as_ref()[k];
            if code == 0 {
                continue;
            }
            let mode = match code {
                1 => BreakMode::Stretch,
                2 => BreakMode::Bend,
                _ => BreakMode::Both,
            };
            let energy = self.s.b_u.as_ref()[k];
            let (i, j) = state.beams.ends(k);
            let midpoint = (state.particles.position(i as usize) + state.particles.position(j as usize)) * 0.5;
            let beam = state.beams.id(k);
            state.beams.mark_broken(k);
            broken += 1;
            released += energy;
            if !self.events.push(BreakEvent { beam, step, time, midpoint, mode, energy }) {
                lost += 1;
            }
        }
        (broken, released, lost)
    }

    /// Phase 6; returns the first particle with a non-finite state.
    fn gather_correct<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
        threads: usize,
    ) -> Option<usize> {
        struct Task<'a> {
            start: usize,
            x: [&'a mut [Vec3]; 6],
            q: [&'a mut [Quat]; 6],
            force: &'a mut [Vec3],
            torque: &'a mut [Vec3],
            terms: &'a mut [[f64; 8]],
            save: &'a mut [Saved],
            bad: Option<usize>,
        }
        let n = state.particles.len();
        let (count, size) = chunking(n, threads);
        let Scratch {
            qn,
            omega,
            vel,
            force,
            torque,
            terms,
            binc_start,
            binc,
            cinc_start,
            cinc,
            b_f,
            b_t,
            c_f,
            c_t,
            save,
            ..
        } = &mut self.s;
        let a = &mut state.particles.arena;
        let (radius, mass, inertia, group) = (a.radius.as_ref(), a.mass.as_ref(), a.inertia.as_ref(), a.group.as_ref());
        let mut xs = a.x.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut qs = a.q.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut fs = Splitter::new(&mut force.as_mut()[..n]);
        let mut ts = Splitter::new(&mut torque.as_mut()[..n]);
        let mut es = Splitter::new(&mut terms.as_mut()[..n]);
        let mut ss = Splitter::new(&mut save.as_mut()[..n]);
        let mut tasks: heapless::Vec<Task<'_>, MAX_TASKS> = heapless::Vec::new();
        for t in 0..count {
            let len = size.min(n - t * size);
            let _ = tasks.push(Task {
                start: t * size,
                x: xs.each_mut().map(|s| s.take(len)),
                q: qs.each_mut().map(|s| s.take(len)),
                force: fs.take(len),
                torque: ts.take(len),
                terms: es.take(len),
                save: ss.take(len),
                bad: None,
            });
        }
        let (qn, omega, vel) = (qn.as_ref(), omega.as_ref(), vel.as_ref());
        let (binc_start, binc, b_f, b_t) = (binc_start.as_ref(), binc.as_ref(), b_f.as_ref(), b_t.as_ref());
        let (cinc_start, cinc, c_f, c_t) = (cinc_start.as_ref(), cinc.as_ref(), c_f.as_ref(), c_t.as_ref());
        let dt = model.dt;
        let c0 = model.gear_c0;
        let plate = model.plate.map(|p| (p.height, model.plate_modulus(&p)));
        let mu = model.contact.friction;
        let damping = model.contact.damping;
        let field_on = model.field.damping > 0.0 || model.field.attraction != crate::params::Attraction::None;
        let groups = &model.groups;
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for o in 0..t.force.len() {
                let i = t.start + o;
                // Gather in a fixed order: beams, then contacts, then plate and field.
                let mut f = Vec3::zeros();
                let mut tq = Vec3::zeros();
                for &e in &binc[binc_start[i] as usize..binc_start[i + 1] as usize] {
                    let (k, end) = ((e >> 1) as usize, (e & 1) as usize);
                    // The stored force acts on end j, its negative on end i: a
                    // multiply by +-1, since the end bit is unpredictable.
                    f += b_f[k] * (2.0 * end as f64 - 1.0);
                    tq += b_t[k][end];
                }
                for &e in &cinc[cinc_start[i] as usize..cinc_start[i + 1] as usize] {
                    let (c, side) = ((e >> 1) as usize, (e & 1) as usize);
                    f += c_f[c] * (2.0 * side as f64 - 1.0);
                    tq += c_t[c][side];
                }
                let x0 = t.x[0][o];
                let mut term = [0.0; 8];
                if let Some((z_w, e_star)) = plate
                    && let Some(p) =
                        plate::respond(&x0, &vel[i], &omega[i], radius[i], mass[i], z_w, e_star, mu, &damping)
                {
                    f += p.force;
                    tq += p.torque;
                    term[T_U_PLATE] = p.energy;
                    term[T_P_PLATE] = p.power;
                    term[T_F_PLATE] = p.force.z;
                }
                if field_on {
                    let r = field::respond(&model.field, &x0, &vel[i], &omega[i], mass[i], inertia[i]);
                    f += r.force;
                    tq += r.torque;
                    term[T_U_FIELD] = r.potential;
                    term[T_P_GLOBAL] = r.power;
                }
                let g = group[i] as usize;
                let motion = if g == 0 { &GroupMotion::FREE } else { &groups[g] };
                f += motion.force;
                tq += motion.torque;
                t.force[o] = f;
                t.torque[o] = tq;

                let m = mass[i];
                let ip = inertia[i];

                // Translation.
                let mut x: [Vec3; 6] = core::array::from_fn(|d| t.x[d][o]);
                let acc = f / m;
                match mode {
                    Mode::Step => {
                        let delta = acc * (0.5 * dt * dt) - x[2];
                        gear::correct(&mut x, delta, c0)
                    }
                    Mode::Probe => {
                        let mut delta = acc * (0.5 * dt * dt) - x[2];
                        for (axis, &fixed) in motion.axes.iter().enumerate() {
                            if fixed {
                                delta[axis] = 0.0;
                            }
                        }
                        t.save[o].dx = delta;
                    }
                    Mode::Prime => {
                        x[2] = acc * (0.5 * dt * dt);
                        x[3] = Vec3::zeros();
                        x[4] = Vec3::zeros();
                        x[5] = Vec3::zeros();
                    }
                }
                let mut p_bnd = 0.0;
                for (axis, &fixed) in motion.axes.iter().enumerate() {
                    if fixed {
                        let v = motion.velocity[axis];
                        if mode != Mode::Prime {
                            // The predictor moved it by exactly v dt; undo the correction.
                            x[0][axis] = t.x[0][o][axis];
                        }
                        x[1][axis] = v * dt;
                        for r in &mut x[2..] {
                            r[axis] = 0.0;
                        }
                        p_bnd -= f[axis] * v;
                    }
                }
                term[T_P_BOUNDARY] = p_bnd;

                // Rotation: q'' = 1/2 q (x) (-2 |q'|^2, R^T T / I).
                let mut q: [Quat; 6] = core::array::from_fn(|d| t.q[d][o]);
                t.save[o].dq = Quat::new(0.0, 0.0, 0.0, 0.0);
                if !motion.fix_rotation {
                    let qu = qn[i];
                    let qd = q[1] * (1.0 / dt);
                    let wdot_b = rotate_inv(&qu, &tq) / ip;
                    let qdd = qu * Quat::from_parts(-2.0 * qd.coords.norm_squared(), wdot_b) * 0.5;
                    match mode {
                        Mode::Step => {
                            let delta = qdd * (0.5 * dt * dt) - q[2];
                            gear::correct(&mut q, delta, c0);
                            q[0] = normalized(&q[0]);
                            let along = q[0].coords.dot(&q[1].coords);
                            q[1] -= q[0] * along;
                        }
                        Mode::Probe => t.save[o].dq = qdd * (0.5 * dt * dt) - q[2],
                        Mode::Prime => {
                            // Exact Taylor derivatives of a free rotation,
                            // r_k = dt^k/k! (omega/2)^k q, with r_2 from the torque.
                            let half_w = Quat::from_imag(omega[i] * (0.5 * dt));
                            q[0] = qu;
                            let mut p = qu;
                            let mut fact = 1.0;
                            for (d, r) in q.iter_mut().enumerate().skip(1) {
                                fact *= d as f64;
                                p = half_w * p;
                                *r = p * (1.0 / fact);
                            }
                            q[2] = qdd * (0.5 * dt * dt);
                        }
                    }
                }
                let v = x[1] * (1.0 / dt);
                let w = 2.0 * ((q[1] * (1.0 / dt)) * normalized(&q[0]).conjugate()).imag();
                term[T_KE_T] = 0.5 * m * v.norm_squared();
                term[T_KE_R] = 0.5 * ip * w.norm_squared();
                if t.bad.is_none()
                    && !(x[0].iter().all(|c| c.is_finite())
                        && v.iter().all(|c| c.is_finite())
                        && w.iter().all(|c| c.is_finite()))
                {
                    t.bad = Some(i);
                }
                t.terms[o] = term;
                if mode == Mode::Probe {
                    continue;
                }
                for d in 0..6 {
                    t.x[d][o] = x[d];
                    t.q[d][o] = q[d];
                }
            }
        });
        tasks.iter().filter_map(|t| t.bad).min()
    }

    /// Phase 7: energy sums in index order, the clock and compaction.
    fn account(&mut self, model: &Model, state: &mut State<S>, mode: Mode, released: f64) -> StepReport {
        let n = state.particles.len();
        let live = state.beams.live();
        let mut e = state.energy;
        let mut sums = [0.0; 8];
        let mut plate_contacts = 0;
        for t in &self.s.terms.as_ref()[..n] {
            for (s, v) in sums.iter_mut().zip(t) {
                *s += v;
            }
            plate_contacts += (t[T_F_PLATE] != 0.0) as usize;
        }
        let mut beam_u = 0.0;
        for (u, st) in self.s.b_u.as_ref()[..live].iter().zip(&self.s.b_state.as_ref()[..live]) {
            if *st == 0 {
                beam_u += u;
            }
        }
        let (mut contact_u, mut contact_p) = (0.0, 0.0);
        let mut contacts = 0;
        for ce in &self.s.c_e.as_ref()[..self.contacts] {
            contact_u += ce[0];
            contact_p += ce[1];
            contacts += (ce[0] > 0.0) as usize;
        }
        e.kinetic_translational = sums[T_KE_T];
        e.kinetic_rotational = sums[T_KE_R];
        e.beam_elastic = beam_u;
        e.contact_elastic = contact_u;
        e.plate_elastic = sums[T_U_PLATE];
        e.field_potential = sums[T_U_FIELD];
        let p_diss = contact_p + sums[T_P_PLATE];
        let p_glob = sums[T_P_GLOBAL];
        let p_bnd = sums[T_P_BOUNDARY];
        let dt = model.dt;
        if mode == Mode::Step {
            e.dissipated_contacts += 0.5 * dt * (e.last_dissipation_power + p_diss);
            e.dissipated_global += 0.5 * dt * (e.last_global_power + p_glob);
            e.boundary_work += 0.5 * dt * (e.last_boundary_power + p_bnd);
            e.released_breaking += released;
            state.clock.step += 1;
            state.clock.time += dt;
        }
        e.last_dissipation_power = p_diss;
        e.last_global_power = p_glob;
        e.last_boundary_power = p_bnd;
        state.energy = e;
        state.beams.compact(false);
        StepReport {
            step: state.clock.step,
            time: state.clock.time,
            broken: 0,
            contacts,
            plate_contacts,
            plate_force: sums[T_F_PLATE],
            events_lost: 0,
            energy: e,
        }
    }
}
