//! Phase 6: each particle gathers its beam and contact forces in a fixed
//! order, adds the plate, the field and its group's load, and the corrector
//! of [`super::integrate`] advances it: one particle at a time on the scalar
//! path and while priming, block by block in a step (the Gear corrector
//! element by element over a block's components, [`crate::gear::correct_many`];
//! each particle's quaternion arithmetic four particles at a time in lanes,
//! [`crate::lanes::Q4`], with the scalar code's operations and bits).

use crate::contacts::Body;
use crate::exec::{BeamPath, Executor};
use crate::field;
use crate::gear;
use crate::lanes::{F4, Lane, Q4, V3, four};
use crate::math::{self, Quat, Vec3, flat, flat_mut, normalized};
use crate::params::{Attraction, GroupMotion, Model, Tangential};
use crate::plate::{self, PlateSpring};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::account::{ForceSums, SumJob};
use super::integrate::{
    BLOCK, QZERO, correct_rotation, correct_translation, prescribe_axes, renormalize, renormalize4, rotation_r2,
    rotation_r2_4,
};
use super::scratch::END_WORDS;
use super::tasks::{PREFETCH_FROM, run_beside, split};
use super::{Mode, ParticleTerms, Saved, Scratch, Stepper};

impl<S: Storage> Stepper<S> {
    /// Phase 6; returns the first particle with a non-finite state.
    pub(super) fn gather_correct<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
    ) -> Option<usize> {
        let n = state.particles.len();
        let (live, found) = (state.beams.live(), self.contacts);
        let Scratch {
            beam_energy,
            beam_break,
            contact_energy,
            contact_power,
            orientation,
            omega,
            velocity,
            force,
            torque,
            terms,
            beam_rows,
            beam_incidence,
            beam_load,
            contact_rows,
            contact_incidence,
            contact_load,
            save,
            ..
        } = &mut self.s;
        let a = &mut state.particles.arena;
        let mut xs = a.x.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut qs = a.q.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut fs = Splitter::new(&mut force.as_mut()[..n]);
        let mut ts = Splitter::new(&mut torque.as_mut()[..n]);
        let mut es = Splitter::new(&mut terms.as_mut()[..n]);
        let mut ss = Splitter::new(&mut save.as_mut()[..n]);
        let mut ps = Splitter::new(&mut a.plate_spring.as_mut()[..n]);
        let mut pe = Splitter::new(&mut a.plate_spring_energy.as_mut()[..n]);
        let mut sums = SumJob {
            beam_energy: &beam_energy.as_ref()[..live],
            beam_break: &beam_break.as_ref()[..live],
            contact_energy: &contact_energy.as_ref()[..found],
            contact_power: &contact_power.as_ref()[..found],
            sums: ForceSums::default(),
        };
        let mut tasks = split(n, exec.threads(), |r| Task {
            start: r.start,
            x: xs.each_mut().map(|s| s.take(r.len())),
            q: qs.each_mut().map(|s| s.take(r.len())),
            force: fs.take(r.len()),
            torque: ts.take(r.len()),
            terms: es.take(r.len()),
            save: ss.take(r.len()),
            plate_spring: ps.take(r.len()),
            plate_spring_energy: pe.take(r.len()),
            bad: None,
        });
        let plate = model.plate.map(|p| (p.height, model.plate_modulus(&p)));
        let spring_ratio = match model.contact.tangential {
            Tangential::Spring { stiffness_ratio, plate: true, .. } => Some(stiffness_ratio),
            _ => None,
        };
        let advance = if mode == Mode::Prime { 0.0 } else { model.dt };
        let field_on = model.field.damping > 0.0 || model.field.attraction != Attraction::None;
        let c = Inputs {
            routed: Routed {
                b_rows: beam_rows.as_ref(),
                b_inc: beam_incidence.as_ref(),
                b_load: math::flat(beam_load.as_ref().as_flattened().as_flattened()),
                prefetch: n >= PREFETCH_FROM,
                c_rows: contact_rows.as_ref(),
                c_inc: contact_incidence.as_ref(),
                c_load: math::flat(contact_load.as_ref().as_flattened().as_flattened()),
            },
            surroundings: Surroundings { model, plate, spring_ratio, advance, mode, field_on },
            radius: a.radius.as_ref(),
            mass: a.mass.as_ref(),
            inertia: a.inertia.as_ref(),
            group: a.group.as_ref(),
            qn: orientation.as_ref(),
            omega: omega.as_ref(),
            vel: velocity.as_ref(),
            groups: &model.groups,
            dt: model.dt,
            c0: model.gear_c0,
            mode,
        };
        // The account's sums over beams and contacts beside the particles.
        let job = &|j: &mut SumJob<'_>| j.sum();
        match (mode, exec.beam_path()) {
            // The scalar path, priming and the probe: one particle at a time.
            (Mode::Prime | Mode::Probe, _) | (Mode::Step, BeamPath::Scalar) => {
                run_beside(exec, &mut tasks, &mut sums, &|t: &mut Task<'_>| particle_task(t, &c), job)
            }
            #[cfg(target_arch = "x86_64")]
            (Mode::Step, BeamPath::Avx2(_)) => {
                // SAFETY: an `Avx2` token exists only where the CPU has AVX2.
                run_beside(exec, &mut tasks, &mut sums, &|t: &mut Task<'_>| unsafe { step_task_avx2(t, &c) }, job)
            }
            (Mode::Step, _) => run_beside(exec, &mut tasks, &mut sums, &|t: &mut Task<'_>| step_task::<F4>(t, &c), job),
        }
        self.force_sums = sums.sums;
        tasks.iter().filter_map(|t| t.bad).min()
    }
}

/// One task of the phase: a particle range from `start`.
struct Task<'a> {
    start: usize,
    x: [&'a mut [Vec3]; 6],
    q: [&'a mut [Quat]; 6],
    force: &'a mut [Vec3],
    torque: &'a mut [Vec3],
    terms: &'a mut [ParticleTerms],
    save: &'a mut [Saved],
    plate_spring: &'a mut [Vec3],
    plate_spring_energy: &'a mut [f64],
    bad: Option<usize>,
}

/// What every task reads: the routed forces, the surroundings, the
/// particles' constants and their predicted motion.
struct Inputs<'a> {
    routed: Routed<'a>,
    surroundings: Surroundings<'a>,
    radius: &'a [f64],
    mass: &'a [f64],
    inertia: &'a [f64],
    group: &'a [u8],
    qn: &'a [Quat],
    omega: &'a [Vec3],
    vel: &'a [Vec3],
    groups: &'a [GroupMotion],
    /// The time step \[s\].
    dt: f64,
    c0: f64,
    mode: Mode,
}

impl Inputs<'_> {
    /// The task's particle `o`: its force \[N\] and torque \[N m\] (beams,
    /// contacts, surroundings, its group's load: stored in the task), its
    /// energy terms so far, and its group's motion.
    #[inline(always)]
    fn load<L: Lane>(&self, t: &mut Task<'_>, o: usize) -> (Vec3, Vec3, ParticleTerms, &GroupMotion) {
        let i = t.start + o;
        let (mut f, mut tq) = self.routed.sum::<L>(i);
        let body = Body { x: t.x[0][o], v: self.vel[i], omega: self.omega[i], r: self.radius[i], m: self.mass[i] };
        let spring = (&mut t.plate_spring[o], &mut t.plate_spring_energy[o]);
        let term = self.surroundings.add(&body, self.inertia[i], spring, &mut f, &mut tq);
        let g = self.group[i] as usize;
        let motion = if g == 0 { &GroupMotion::FREE } else { &self.groups[g] };
        f += motion.force;
        tq += motion.torque;
        t.force[o] = f;
        t.torque[o] = tq;
        (f, tq, term, motion)
    }

    /// The kinetic energies of the corrected particle `o` into its energy
    /// terms in the task (in place: the rest of them are stored already),
    /// and its index in `t.bad` if the first non-finite one.
    #[inline(always)]
    fn finish(&self, t: &mut Task<'_>, o: usize, [x0, x1]: [Vec3; 2], [q0, q1]: [Quat; 2]) {
        let i = t.start + o;
        let dt = self.dt;
        let v = x1 * (1.0 / dt);
        let w = 2.0 * ((q1 * (1.0 / dt)) * q0.conjugate()).imag();
        let term = &mut t.terms[o];
        term.kinetic_translational = 0.5 * self.mass[i] * v.norm_squared();
        term.kinetic_rotational = 0.5 * self.inertia[i] * w.norm_squared();
        if t.bad.is_none()
            && !(x0.iter().all(|c| c.is_finite()) && v.iter().all(|c| c.is_finite()) && w.iter().all(|c| c.is_finite()))
        {
            t.bad = Some(i);
        }
    }
}

impl Inputs<'_> {
    /// The free particles `o..o + 4` of the task after the Gear corrector:
    /// [`renormalize`] and [`Inputs::finish`] for four at once in lanes,
    /// with their operations in nalgebra's order ([`Q4`], [`V3`]), so each
    /// lane's bits; the first non-finite particle found in lane order, as
    /// one at a time.
    #[inline(always)]
    fn finish4<L: Lane>(&self, t: &mut Task<'_>, o: usize) {
        let i = t.start + o;
        let (q0, q1) = renormalize4(&Q4::<L>::gather(four(t.q[0], o)), &Q4::gather(four(t.q[1], o)));
        let (l0, l1) = (q0.lanes(), q1.lanes());
        t.q[0][o..o + 4].copy_from_slice(&l0);
        t.q[1][o..o + 4].copy_from_slice(&l1);
        // The energies: v = x_1 / dt, w = 2 ((q_1 / dt) q_0*)'s vector part.
        let inv_dt = L::splat(1.0 / self.dt);
        let v = V3::<L>::gather(four(t.x[1], o)).scale(inv_dt);
        let w = q1.scale(inv_dt).mul(&q0.conjugate()).imag().scale(L::splat(2.0));
        let m = L::from_array([self.mass[i], self.mass[i + 1], self.mass[i + 2], self.mass[i + 3]]);
        let inertia = L::from_array([self.inertia[i], self.inertia[i + 1], self.inertia[i + 2], self.inertia[i + 3]]);
        let half = L::splat(0.5);
        let kt = (half * m * v.norm_squared()).to_array();
        let kr = (half * inertia * w.norm_squared()).to_array();
        for k in 0..4 {
            let term = &mut t.terms[o + k];
            term.kinetic_translational = kt[k];
            term.kinetic_rotational = kr[k];
        }
        if t.bad.is_none() {
            let x0 = V3::<L>::gather(four(t.x[0], o));
            let all = finite(x0.x) & finite(x0.y) & finite(x0.z);
            let all = all & finite(v.x) & finite(v.y) & finite(v.z);
            let all = all & finite(w.x) & finite(w.y) & finite(w.z);
            if all != 0b1111 {
                t.bad = Some(i + (!all).trailing_zeros() as usize);
            }
        }
    }
}

/// The phase over a task's particles one at a time, in any mode: the
/// scalar path, priming and its probe.
#[inline(always)]
fn particle_task(t: &mut Task<'_>, c: &Inputs<'_>) {
    let (dt, mode) = (c.dt, c.mode);
    for o in 0..t.force.len() {
        let i = t.start + o;
        let (f, tq, mut term, motion) = c.load::<F4>(t, o);
        let m = c.mass[i];
        let x0 = t.x[0][o];
        let mut x: [Vec3; 6] = core::array::from_fn(|d| t.x[d][o]);
        term.boundary_power = correct_translation(&mut x, &x0, f / m, &f, motion, mode, dt, c.c0, &mut t.save[o]);
        let mut q: [Quat; 6] = core::array::from_fn(|d| t.q[d][o]);
        if mode == Mode::Probe {
            // Only priming's probe reads it (a fixed rotation leaves
            // it 0); a step does not touch the saved state.
            t.save[o].dq = Quat::new(0.0, 0.0, 0.0, 0.0);
        }
        if !motion.fix_rotation {
            correct_rotation(&mut q, &c.qn[i], &c.omega[i], &tq, c.inertia[i], mode, dt, c.c0, &mut t.save[o]);
        }
        // A corrected step left q_0 a unit quaternion (or, for a fixed
        // rotation, q_1 = 0): no second normalisation.
        let q0 = if mode == Mode::Step { q[0] } else { normalized(&q[0]) };
        t.terms[o] = term;
        c.finish(t, o, [x[0], x[1]], [q0, q[1]]);
        if mode == Mode::Probe {
            continue;
        }
        for d in 0..6 {
            t.x[d][o] = x[d];
            t.q[d][o] = q[d];
        }
    }
}

/// [`step_task`] compiled for AVX2 (the element-wise corrector in 256-bit
/// registers; the same operations, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn step_task_avx2(t: &mut Task<'_>, c: &Inputs<'_>) {
    step_task::<crate::lanes::Y4>(t, c)
}

/// A step over a task's particles, block by block, with the operations of
/// [`particle_task`] in another grouping: each particle's load and
/// translation's corrector difference; the rotations' differences four
/// particles at a time in lanes `L` ([`rotation_r2_4`]); the Gear corrector
/// element by element over the block's components; then each particle's
/// prescribed axes, unit quaternion and energies (four free particles at a
/// time in lanes, [`Inputs::finish4`]).
#[inline(always)]
fn step_task<L: Lane>(t: &mut Task<'_>, c: &Inputs<'_>) {
    let (dt, n) = (c.dt, t.force.len());
    let mut dx = [Vec3::zeros(); BLOCK];
    let mut dq = [QZERO; BLOCK];
    // The predicted positions the prescribed axes restore.
    let mut held_x = [Vec3::zeros(); BLOCK];
    let mut b = 0;
    while b < n {
        let e = (b + BLOCK).min(n);
        let mut fixed = [false; BLOCK];
        for o in b..e {
            let i = t.start + o;
            let (f, _, term, motion) = c.load::<L>(t, o);
            t.terms[o] = term;
            held_x[o - b] = t.x[0][o];
            dx[o - b] = (f / c.mass[i]) * (0.5 * dt * dt) - t.x[2][o];
            fixed[o - b] = motion.fix_rotation;
        }
        // The quaternions' differences, four particles at a time in lanes
        // (the torques just stored), the block's remainder one by one.
        let mut o = b;
        while o + 4 <= e {
            let i = t.start + o;
            let (q1, q2) = (Q4::<L>::gather(four(t.q[1], o)), Q4::gather(four(t.q[2], o)));
            let qu = Q4::gather(four(c.qn, i));
            let tq = V3::gather(four(t.torque, o));
            let inertia = L::from_array([c.inertia[i], c.inertia[i + 1], c.inertia[i + 2], c.inertia[i + 3]]);
            let d = rotation_r2_4(&q1, &qu, &tq, inertia, dt).sub(&q2).lanes();
            dq[o - b..o - b + 4].copy_from_slice(&d);
            o += 4;
        }
        for o in o..e {
            let i = t.start + o;
            dq[o - b] = rotation_r2(&t.q[1][o], &c.qn[i], &t.torque[o], c.inertia[i], dt) - t.q[2][o];
        }
        for (d, &fixed) in dq.iter_mut().zip(&fixed[..e - b]) {
            if fixed {
                // Not corrected: the predictor left q_1.. at +0 and q_0
                // without a negative zero (q_0 + (+0)), so adding 0 c_k
                // keeps every bit.
                *d = QZERO;
            }
        }
        let len = e - b;
        gear::correct_many(t.x.each_mut().map(|r| flat_mut(&mut r[b..e])), flat(&dx[..len]), c.c0);
        gear::correct_many(t.q.each_mut().map(|r| flat_mut(&mut r[b..e])), flat(&dq[..len]), c.c0);
        let mut o = b;
        while o < e {
            // Four free particles: their unit quaternions and energies in
            // lanes ([`Inputs::finish4`]).
            let i = t.start + o;
            if o + 4 <= e && c.group[i..i + 4] == [0; 4] {
                c.finish4::<L>(t, o);
                o += 4;
                continue;
            }
            let g = c.group[i] as usize;
            let motion = if g == 0 { &GroupMotion::FREE } else { &c.groups[g] };
            if g != 0 {
                let mut x: [Vec3; 6] = core::array::from_fn(|d| t.x[d][o]);
                t.terms[o].boundary_power = prescribe_axes(&mut x, &held_x[o - b], &t.force[o], motion, Mode::Step, dt);
                for (r, x) in t.x.iter_mut().zip(x) {
                    r[o] = x;
                }
            }
            if !motion.fix_rotation {
                let [q0, q1, ..] = &mut t.q;
                renormalize(&mut q0[o], &mut q1[o]);
            }
            let (x, q) = ([t.x[0][o], t.x[1][o]], [t.q[0][o], t.q[1][o]]);
            c.finish(t, o, x, q);
            o += 1;
        }
        b = e;
    }
}

/// The lanes of `a` that are finite, as bits ([`Lane::bits`]).
#[inline(always)]
fn finite<L: Lane>(a: L) -> u8 {
    L::bits(a.abs().lt(L::splat(f64::INFINITY)))
}

/// How many particles ahead of its sum the gather asks for a particle's
/// beam loads ([`math::prefetch_at`]).
const PREFETCH_AHEAD: usize = 4;

/// The beam and contact results of the step, routed to their particles.
struct Routed<'a> {
    b_rows: &'a [u32],
    b_inc: &'a [u32],
    /// The beams' [`super::EndLoads`] flattened to `f64`s: entry e of
    /// `b_inc` is the offset of an end's force \[N\] and torque \[N m\],
    /// six `f64`s from `b_load[e]` on (the sum adds them as a lane vector
    /// of four and a pair).
    b_load: &'a [f64],
    c_rows: &'a [u32],
    c_inc: &'a [u32],
    /// The contacts' loads, as `b_load`.
    c_load: &'a [f64],
    /// Whether to prefetch the loads ahead ([`PREFETCH_FROM`]).
    prefetch: bool,
}

impl<'a> Routed<'a> {
    /// Particle `i`'s beam forces and torques, then its contacts', in
    /// incidence order (the fixed order of the sum) \[N\], \[N m\].
    #[inline(always)]
    fn sum<L: Lane>(&self, i: usize) -> (Vec3, Vec3) {
        // The loads of the particle PREFETCH_AHEAD on, so that they have
        // arrived when its sum comes (`get`: past the last particle the
        // rows hold no list; an entry's address is not bounds-checked, as
        // a prefetch reads nothing and cannot fault).
        if self.prefetch {
            let ahead = i + PREFETCH_AHEAD;
            let entries = |rows: &[u32], inc: &'a [u32]| {
                let r = rows.get(ahead..ahead + 2).unwrap_or(&[0, 0]);
                inc.get(r[0] as usize..r[1] as usize).unwrap_or(&[])
            };
            for &e in entries(self.b_rows, self.b_inc) {
                math::prefetch_items_at(self.b_load, e as usize, END_WORDS);
            }
            for &e in entries(self.c_rows, self.c_inc) {
                math::prefetch_items_at(self.c_load, e as usize, END_WORDS);
            }
        }
        // Component by component in incidence order, as a sum of `Vec3`s
        // adds them (the same bits): the force and the torque's x as four
        // lanes, the torque's y and z as a pair.
        let (mut a, mut b) = (L::splat(0.0), [0.0; 2]);
        for &e in &self.b_inc[self.b_rows[i] as usize..self.b_rows[i + 1] as usize] {
            add_load(&mut a, &mut b, end_load(self.b_load, e));
        }
        for &e in &self.c_inc[self.c_rows[i] as usize..self.c_rows[i + 1] as usize] {
            add_load(&mut a, &mut b, end_load(self.c_load, e));
        }
        let a = a.to_array();
        (Vec3::new(a[0], a[1], a[2]), Vec3::new(a[3], b[0], b[1]))
    }
}

/// The end's load at incidence entry `e` of the flattened `loads`
/// ([`super::scratch::incidence_entry`]; indexed as an array is, the
/// entries being the kernel's own).
#[inline(always)]
fn end_load(loads: &[f64], e: u32) -> &[f64; END_WORDS] {
    let e = e as usize;
    // Exactly six words, so `first_chunk` is never `None`.
    let words = &loads[e..e + END_WORDS];
    words.first_chunk().unwrap_or(&[0.0; END_WORDS])
}

/// Adds a load `l` (a force \[N\] and a torque \[N m\]) to the sums `a`
/// (the force and the torque's x) and `b` (the torque's y and z).
#[inline(always)]
fn add_load<L: Lane>(a: &mut L, b: &mut [f64; 2], l: &[f64; 6]) {
    let [l0, l1, l2, l3, l4, l5] = *l;
    *a = *a + L::from_array([l0, l1, l2, l3]);
    *b = [b[0] + l4, b[1] + l5];
}

/// What acts on a particle besides its beams and contacts: the plate
/// (viscous or with its Cundall-Strack spring) and the central field.
struct Surroundings<'a> {
    model: &'a Model,
    /// The plate's height \[m\] and contact modulus \[Pa\], if there is one.
    plate: Option<(f64, f64)>,
    /// k_t/k_n of the plate's spring, under the spring law at the plate.
    spring_ratio: Option<f64>,
    /// How far the springs advance in this step \[s\] (0 when priming).
    advance: f64,
    mode: Mode,
    field_on: bool,
}

impl Surroundings<'_> {
    /// Adds the plate's and the field's force \[N\] and torque \[N m\] on
    /// `body` to `f` and `tq`, in that order, advances its plate spring
    /// (`spring`: the spring \[m\] and its energy \[J\]) in a step, and
    /// returns the particle's energy terms so far.
    #[inline(always)]
    fn add(
        &self,
        body: &Body,
        inertia: f64,
        spring: (&mut Vec3, &mut f64),
        f: &mut Vec3,
        tq: &mut Vec3,
    ) -> ParticleTerms {
        let model = self.model;
        let (mu, damping, dt) = (model.contact.friction, &model.contact.damping, model.dt);
        let mut term = ParticleTerms::default();
        let touch = match (self.plate, self.spring_ratio) {
            (None, _) => None,
            (Some((z_w, e_star)), None) => plate::respond(body, z_w, e_star, mu, damping),
            (Some((z_w, e_star)), Some(ratio)) => {
                let old = *spring.1;
                let sp = PlateSpring { spring: *spring.0, energy: old, ratio, advance: self.advance, dt };
                let r = plate::respond_spring(body, z_w, e_star, mu, damping, &sp);
                if r.is_none() && self.advance > 0.0 {
                    // Left the plate: its spring's energy ends with it.
                    term.plate_power = old / dt;
                }
                if self.mode == Mode::Step {
                    (*spring.0, *spring.1) = r.map_or((Vec3::zeros(), 0.0), |(_, s, u)| (s, u));
                }
                r.map(|(p, _, _)| p)
            }
        };
        if let Some(p) = touch {
            *f += p.force;
            *tq += p.torque;
            term.plate_energy = p.energy;
            term.plate_power = p.power;
            term.plate_force = p.force.z;
        }
        if self.field_on {
            let r = field::respond(&model.field, &body.x, &body.v, &body.omega, body.m, inertia);
            *f += r.force;
            *tq += r.torque;
            term.field_energy = r.potential;
            term.global_power = r.power;
        }
        term
    }
}
