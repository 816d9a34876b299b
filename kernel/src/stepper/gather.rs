//! Phase 6: each particle gathers its beam and contact forces in a fixed
//! order, adds the plate, the field and its group's load, and the corrector
//! of [`super::integrate`] advances it.

use crate::contacts::Body;
use crate::exec::Executor;
use crate::field;
use crate::math::{Quat, Vec3, normalized};
use crate::params::{Attraction, GroupMotion, Model, Tangential};
use crate::plate::{self, PlateSpring};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::integrate::{correct_rotation, correct_translation};
use super::tasks::split;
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
        let n = state.particles.len();
        let Scratch {
            orientation,
            omega,
            velocity,
            force,
            torque,
            terms,
            beam_rows,
            beam_incidence,
            beam_force,
            beam_torque,
            contact_rows,
            contact_incidence,
            contact_force,
            contact_torque,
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
        let mut ps = Splitter::new(&mut a.plate_spring.as_mut()[..n]);
        let mut pe = Splitter::new(&mut a.plate_spring_energy.as_mut()[..n]);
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
        let (qn, omega, vel) = (orientation.as_ref(), omega.as_ref(), velocity.as_ref());
        let (b_rows, b_inc, b_f, b_t) =
            (beam_rows.as_ref(), beam_incidence.as_ref(), beam_force.as_ref(), beam_torque.as_ref());
        let (c_rows, c_inc, c_f, c_t) =
            (contact_rows.as_ref(), contact_incidence.as_ref(), contact_force.as_ref(), contact_torque.as_ref());
        let dt = model.dt;
        let c0 = model.gear_c0;
        let plate = model.plate.map(|p| (p.height, model.plate_modulus(&p)));
        let spring_ratio = match model.contact.tangential {
            Tangential::Spring { stiffness_ratio, plate: true, .. } => Some(stiffness_ratio),
            _ => None,
        };
        let advance = if mode == Mode::Prime { 0.0 } else { dt };
        let field_on = model.field.damping > 0.0 || model.field.attraction != Attraction::None;
        let groups = &model.groups;
        let routed = Routed { b_rows, b_inc, b_f, b_t, c_rows, c_inc, c_f, c_t };
        let surroundings = Surroundings { model, plate, spring_ratio, advance, mode, field_on };
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for o in 0..t.force.len() {
                let i = t.start + o;
                let (mut f, mut tq) = routed.sum(i);
                let x0 = t.x[0][o];
                let body = Body { x: x0, v: vel[i], omega: omega[i], r: radius[i], m: mass[i] };
                let spring = (&mut t.plate_spring[o], &mut t.plate_spring_energy[o]);
                let mut term = surroundings.add(&body, inertia[i], spring, &mut f, &mut tq);
                let g = group[i] as usize;
                let motion = if g == 0 { &GroupMotion::FREE } else { &groups[g] };
                f += motion.force;
                tq += motion.torque;
                t.force[o] = f;
                t.torque[o] = tq;

                let m = mass[i];
                let ip = inertia[i];
                let mut x: [Vec3; 6] = core::array::from_fn(|d| t.x[d][o]);
                term.boundary_power = correct_translation(&mut x, &x0, f / m, &f, motion, mode, dt, c0, &mut t.save[o]);
                let mut q: [Quat; 6] = core::array::from_fn(|d| t.q[d][o]);
                if mode == Mode::Probe {
                    // Only priming's probe reads it (a fixed rotation leaves
                    // it 0); a step does not touch the saved state.
                    t.save[o].dq = Quat::new(0.0, 0.0, 0.0, 0.0);
                }
                if !motion.fix_rotation {
                    correct_rotation(&mut q, &qn[i], &omega[i], &tq, ip, mode, dt, c0, &mut t.save[o]);
                }
                let v = x[1] * (1.0 / dt);
                // A corrected step left q_0 a unit quaternion (or, for a fixed
                // rotation, q_1 = 0): no second normalisation.
                let q0 = if mode == Mode::Step { q[0] } else { normalized(&q[0]) };
                let w = 2.0 * ((q[1] * (1.0 / dt)) * q0.conjugate()).imag();
                term.kinetic_translational = 0.5 * m * v.norm_squared();
                term.kinetic_rotational = 0.5 * ip * w.norm_squared();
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
}

/// The beam and contact results of the step, routed to their particles.
struct Routed<'a> {
    b_rows: &'a [u32],
    b_inc: &'a [u32],
    b_f: &'a [Vec3],
    b_t: &'a [[Vec3; 2]],
    c_rows: &'a [u32],
    c_inc: &'a [u32],
    c_f: &'a [Vec3],
    c_t: &'a [[Vec3; 2]],
}

impl Routed<'_> {
    /// Particle `i`'s beam forces and torques, then its contacts', in
    /// incidence order (the fixed order of the sum) \[N\], \[N m\].
    #[inline(always)]
    fn sum(&self, i: usize) -> (Vec3, Vec3) {
        let mut f = Vec3::zeros();
        let mut tq = Vec3::zeros();
        for &e in &self.b_inc[self.b_rows[i] as usize..self.b_rows[i + 1] as usize] {
            let (k, end) = ((e >> 1) as usize, (e & 1) as usize);
            // The stored force acts on end j, its negative on end i: a
            // multiply by +-1, since the end bit is unpredictable.
            f += self.b_f[k] * (2.0 * end as f64 - 1.0);
            tq += self.b_t[k][end];
        }
        for &e in &self.c_inc[self.c_rows[i] as usize..self.c_rows[i + 1] as usize] {
            let (c, side) = ((e >> 1) as usize, (e & 1) as usize);
            f += self.c_f[c] * (2.0 * side as f64 - 1.0);
            tq += self.c_t[c][side];
        }
        (f, tq)
    }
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
