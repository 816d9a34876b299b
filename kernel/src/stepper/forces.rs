//! Phases 3 to 5: beam forces with the breaking rule, contact forces, and
//! the marking of the beams that broke.

use crate::KernelError;
use crate::beam::{self, BeamAxes};
use crate::breaking;
use crate::contacts::{self, Body};
use crate::events::{BreakEvent, BreakMode};
use crate::exec::Executor;
use crate::math::Vec3;
use crate::params::{Model, Tangential};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::tasks::split;
use super::{Mode, Stepper};

impl<S: Storage> Stepper<S> {
    /// Phase 3; returns the number of beams that broke.
    pub(super) fn beam_forces<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
    ) -> usize {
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
        let s = &mut self.s;
        let mut fs = Splitter::new(&mut s.beam_force.as_mut()[..live]);
        let mut ts = Splitter::new(&mut s.beam_torque.as_mut()[..live]);
        let mut us = Splitter::new(&mut s.beam_energy.as_mut()[..live]);
        let mut ss = Splitter::new(&mut s.beam_break.as_mut()[..live]);
        let b = &mut state.beams.arena;
        let mut ls = Splitter::new(&mut b.energy.as_mut()[..live]);
        let mut tasks = split(live, exec.threads(), |r| Task {
            start: r.start,
            f: fs.take(r.len()),
            t: ts.take(r.len()),
            u: us.take(r.len()),
            state: ss.take(r.len()),
            last_u: ls.take(r.len()),
            breaks: 0,
        });
        let (bi, bj) = (b.i.as_ref(), b.j.as_ref());
        let (b_i, b_j, c_i, c_j) = (b.b_i.as_ref(), b.b_j.as_ref(), b.c_i.as_ref(), b.c_j.as_ref());
        let (eps_th, theta_th, broken) = (b.eps_th.as_ref(), b.theta_th.as_ref(), b.broken.as_ref());
        let constants = s.beam_constants.as_ref();
        let x = state.particles.arena.x[0].as_ref();
        let rot = s.rotation.as_ref();
        let breaking = model.breaking;
        let can_break = breaking.enabled && mode == Mode::Step;
        let record = mode != Mode::Probe;
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for o in 0..t.u.len() {
                let m = t.start + o;
                if broken[m] != 0 {
                    t.f[o] = Vec3::zeros();
                    t.t[o] = [Vec3::zeros(); 2];
                    t.u[o] = 0.0;
                    t.state[o] = 0;
                    continue;
                }
                let (i, j) = (bi[m] as usize, bj[m] as usize);
                let axes = BeamAxes { b_i: b_i[m], b_j: b_j[m], c_i: c_i[m], c_j: c_j[m] };
                let r = beam::respond_rotated(&x[i], &x[j], &rot[i], &rot[j], &axes, &constants[m]);
                t.u[o] = r.energy;
                let mode =
                    if can_break { breaking::check(&r.deformation, eps_th[m], theta_th[m], &breaking) } else { None };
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

    /// Phase 4. Under the Cundall-Strack law each task finds the springs
    /// of its contacts by one merge with the (canonically ordered) contact
    /// history, from a binary search for its first contact.
    pub(super) fn contact_forces<E: Executor>(
        &mut self,
        model: &Model,
        state: &State<S>,
        exec: &E,
        mode: Mode,
    ) -> Result<(), KernelError> {
        struct Task<'a> {
            start: usize,
            f: &'a mut [Vec3],
            t: &'a mut [[Vec3; 2]],
            u: &'a mut [f64],
            p: &'a mut [f64],
            s: &'a mut [Vec3],
            e: &'a mut [f64],
        }
        let nc = self.contacts;
        let spring = match model.contact.tangential {
            Tangential::Viscous => None,
            Tangential::Spring { stiffness_ratio, bonded_pairs, .. } => {
                let history = state.history.as_ref();
                if nc > 0 && history.is_none() {
                    return Err(KernelError::CapacityExceeded { what: "contact history", capacity: 0 });
                }
                history.map(|h| (h, stiffness_ratio, bonded_pairs))
            }
        };
        let s = &mut self.s;
        let mut fs = Splitter::new(&mut s.contact_force.as_mut()[..nc]);
        let mut ts = Splitter::new(&mut s.contact_torque.as_mut()[..nc]);
        let mut us = Splitter::new(&mut s.contact_energy.as_mut()[..nc]);
        let mut ps = Splitter::new(&mut s.contact_power.as_mut()[..nc]);
        let mut ss = Splitter::new(&mut s.contact_spring.as_mut()[..nc]);
        let mut es = Splitter::new(&mut s.contact_spring_energy.as_mut()[..nc]);
        let mut tasks = split(nc, exec.threads(), |r| Task {
            start: r.start,
            f: fs.take(r.len()),
            t: ts.take(r.len()),
            u: us.take(r.len()),
            p: ps.take(r.len()),
            s: ss.take(r.len()),
            e: es.take(r.len()),
        });
        let p = &state.particles.arena;
        let (x, r, m) = (p.x[0].as_ref(), p.radius.as_ref(), p.mass.as_ref());
        let (vel, omega) = (s.velocity.as_ref(), s.omega.as_ref());
        let (ci, cj, cxi0) = (s.contact_i.as_ref(), s.contact_j.as_ref(), s.contact_xi0.as_ref());
        let e_star = model.contact.pair_modulus();
        let mu = model.contact.friction;
        let damping = model.contact.damping;
        let body = |i: usize| Body { x: x[i], v: vel[i], omega: omega[i], r: r[i], m: m[i] };
        let Some((history, ratio, bonded_pairs)) = spring else {
            exec.run(&mut tasks, &|t: &mut Task<'_>| {
                for o in 0..t.f.len() {
                    let c = t.start + o;
                    let resp =
                        contacts::respond(&body(ci[c] as usize), &body(cj[c] as usize), cxi0[c], e_star, mu, &damping);
                    t.f[o] = resp.f_j;
                    t.t[o] = [resp.t_i, resp.t_j];
                    t.u[o] = resp.energy;
                    t.p[o] = resp.power;
                }
            });
            return Ok(());
        };
        let (advance, dt) = (if mode == Mode::Prime { 0.0 } else { model.dt }, model.dt);
        let ha = history.arena();
        let n_h = history.len();
        let (hi, hj, hs, he) =
            (&ha.i.as_ref()[..n_h], &ha.j.as_ref()[..n_h], &ha.spring.as_ref()[..n_h], &ha.energy.as_ref()[..n_h]);
        let (b_rows, b_inc) = (s.beam_rows.as_ref(), s.beam_incidence.as_ref());
        let beams = &state.beams.arena;
        let (bi, bj, broken, breaking) =
            (beams.i.as_ref(), beams.j.as_ref(), beams.broken.as_ref(), s.beam_break.as_ref());
        // Whether i and j are joined by a beam that is intact after this
        // step's breaks.
        let bonded = |i: usize, j: u32| {
            b_inc[b_rows[i] as usize..b_rows[i + 1] as usize].iter().any(|&e| {
                let k = (e >> 1) as usize;
                let other = if e & 1 == 0 { bj[k] } else { bi[k] };
                other == j && broken[k] == 0 && breaking[k] == 0
            })
        };
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            let mut h = match t.f.len() {
                0 => 0,
                _ => crate::sets::lower_bound(hi, hj, ci[t.start], cj[t.start]),
            };
            for o in 0..t.f.len() {
                let c = t.start + o;
                let (i, j) = (ci[c], cj[c]);
                while h < hi.len() && (hi[h], hj[h]) < (i, j) {
                    h += 1;
                }
                let (a, b) = (body(i as usize), body(j as usize));
                let (resp, new, u) = if !bonded_pairs && bonded(i as usize, j) {
                    (contacts::respond(&a, &b, cxi0[c], e_star, mu, &damping), Vec3::zeros(), 0.0)
                } else {
                    let found = h < hi.len() && (hi[h], hj[h]) == (i, j);
                    let (old, energy) = if found { (hs[h], he[h]) } else { (Vec3::zeros(), 0.0) };
                    contacts::respond_spring(&a, &b, cxi0[c], e_star, mu, ratio, &damping, &old, energy, advance, dt)
                };
                t.f[o] = resp.f_j;
                t.t[o] = [resp.t_i, resp.t_j];
                t.u[o] = resp.energy;
                t.p[o] = resp.power;
                t.s[o] = new;
                t.e[o] = u;
            }
        });
        Ok(())
    }

    /// After a step's contact phase under the Cundall-Strack law: the new
    /// springs replace the history (the contacts are in canonical order);
    /// returns the energy of the springs whose pairs no longer touch \[J\]
    /// (dissipated as the contact ends).
    pub(super) fn commit_springs(&mut self, model: &Model, state: &mut State<S>) -> Result<f64, KernelError> {
        if model.contact.tangential == Tangential::Viscous {
            return Ok(0.0);
        }
        let Some(history) = state.history.as_mut() else { return Ok(0.0) };
        let nc = self.contacts;
        let s = &self.s;
        let (i, j) = (&s.contact_i.as_ref()[..nc], &s.contact_j.as_ref()[..nc]);
        let lost = history.left_behind(i, j);
        history.replace(i, j, &s.contact_spring.as_ref()[..nc], &s.contact_spring_energy.as_ref()[..nc])?;
        Ok(lost)
    }

    /// Phase 5: (beams broken, energy released \[J\], events lost).
    pub(super) fn apply_breaks(&mut self, state: &mut State<S>) -> (usize, f64, usize) {
        let live = state.beams.live();
        let step = state.clock.step + 1;
        let dt = state.particles.dt();
        let time = state.clock.time + dt;
        let (mut broken, mut released, mut lost) = (0, 0.0, 0);
        for k in 0..live {
            let code = self.s.beam_break.as_ref()[k];
            if code == 0 {
                continue;
            }
            let mode = match code {
                1 => BreakMode::Stretch,
                2 => BreakMode::Bend,
                _ => BreakMode::Both,
            };
            let energy = self.s.beam_energy.as_ref()[k];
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
}
