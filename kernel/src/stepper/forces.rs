//! Phases 3 to 5: beam forces with the breaking rule, contact forces, and
//! the marking of the beams that broke.

use crate::beam::{self, BeamResponse};
use crate::beam_lanes::{self, BeamBlock, Lanes4};
use crate::breaking;
use crate::contact_lanes::{self, Body4};
use crate::contacts::{self, Body};
use crate::error::KernelError;
use crate::events::{BreakEvent, BreakMode};
use crate::exec::{BeamPath, Executor};
use crate::lanes::{F4, Lane, V3};
use crate::math::{self, Quat, Rotation, Vec3};
use crate::params::{BondedContact, BreakingParams, Damping, Model, Tangential};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::detect::ContactIncidence;
use super::scratch::{EndLoads, end_loads, incidence_item};
use super::tasks::{PREFETCH_FROM, run_beside, split, split_in_blocks};
use super::{Mode, Stepper};

/// How many beams ahead of its block the beam phase asks for the j ends'
/// positions and orientations ([`math::prefetch_at`]).
const BEAM_PREFETCH_AHEAD: usize = 16;

/// The loads of a beam that carries none.
const NO_LOAD: EndLoads = [[Vec3::new(0.0, 0.0, 0.0); 2]; 2];

/// One task of the beam phase: a range of beams and its outputs.
struct BeamTask<'a> {
    start: usize,
    load: &'a mut [EndLoads],
    u: &'a mut [f64],
    state: &'a mut [u8],
    last_u: &'a mut [f64],
    breaks: usize,
}

/// What every task of the beam phase reads.
struct BeamInputs<'a> {
    bi: &'a [u32],
    bj: &'a [u32],
    /// The axes and constants, four beams a block.
    blocks: &'a [BeamBlock],
    eps_th: &'a [f64],
    theta_th: &'a [f64],
    broken: &'a [u8],
    x: &'a [Vec3],
    /// The predicted unit orientations (the law forms their rotations).
    qn: &'a [Quat],
    breaking: BreakingParams,
    can_break: bool,
    record: bool,
    /// Whether to prefetch the j ends ([`PREFETCH_FROM`]).
    prefetch: bool,
}

/// One beam's outputs, in its task's arrays.
struct Out<'a> {
    load: &'a mut EndLoads,
    u: &'a mut f64,
    state: &'a mut u8,
    last_u: &'a mut f64,
}

impl Out<'_> {
    /// The outputs of a beam that is (already) broken.
    #[inline(always)]
    fn zero(self) {
        *self.load = NO_LOAD;
        *self.u = 0.0;
        *self.state = 0;
    }

    /// Beam `m` from its response `r`: the breaking rule and the outputs;
    /// a break counts in `breaks`.
    #[inline(always)]
    fn finish(self, m: usize, r: &BeamResponse, p: &BeamInputs<'_>, breaks: &mut usize) {
        *self.u = r.energy;
        let mode =
            if p.can_break { breaking::check(&r.deformation, p.eps_th[m], p.theta_th[m], &p.breaking) } else { None };
        match mode {
            None => {
                *self.load = end_loads(r.f_j, r.t_i, r.t_j);
                *self.state = 0;
                if p.record {
                    *self.last_u = r.energy;
                }
            }
            Some(bm) => {
                *self.load = NO_LOAD;
                *self.state = bm as u8;
                // The force acted at the last evaluation, not at this
                // one: release the trapezoidal mean of the two energies.
                *self.u = 0.5 * (*self.last_u + r.energy);
                *self.last_u = 0.0;
                *breaks += 1;
            }
        }
    }

    /// Beam `m` by the scalar law.
    #[inline(always)]
    fn scalar(self, m: usize, p: &BeamInputs<'_>, breaks: &mut usize) {
        if p.broken[m] != 0 {
            self.zero();
            return;
        }
        let (i, j) = (p.bi[m] as usize, p.bj[m] as usize);
        let block = &p.blocks[m / 4];
        let (axes, k) = (block.axes(m % 4), block.constants(m % 4));
        let (r_i, r_j) = (Rotation::from_unit(&p.qn[i]), Rotation::from_unit(&p.qn[j]));
        let r = beam::respond_rotated(&p.x[i], &p.x[j], &r_i, &r_j, &axes, &k);
        self.finish(m, &r, p, breaks);
    }
}

/// One block's outputs: four beams' [`Out`]s.
struct Out4<'a> {
    load: &'a mut [EndLoads; 4],
    u: &'a mut [f64; 4],
    state: &'a mut [u8; 4],
    last_u: &'a mut [f64; 4],
}

impl Out4<'_> {
    /// Lane `k`'s beam.
    #[inline(always)]
    fn lane(&mut self, k: usize) -> Out<'_> {
        Out { load: &mut self.load[k], u: &mut self.u[k], state: &mut self.state[k], last_u: &mut self.last_u[k] }
    }

    /// Beams `m..m + 4` in lanes `L` (their end particles `i`, `j`, the
    /// block's data `block`, their broken flags `broken` and thresholds
    /// `eps_th` \[-\], `theta_th` \[rad\]). A lane whose beam is intact,
    /// took the lanes' branches and does not break is stored straight from
    /// the lanes; a broken beam is zeroed, a breaking one goes through
    /// [`Out::finish`] (the scalar rule decides its mode), and a lane
    /// outside those branches is redone by the scalar law.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn block<L: Lane>(
        mut self,
        m: usize,
        (i, j): ([usize; 4], [usize; 4]),
        block: &BeamBlock,
        broken: &[u8; 4],
        (eps_th, theta_th): (&[f64; 4], &[f64; 4]),
        p: &BeamInputs<'_>,
        breaks: &mut usize,
    ) {
        // The small-angle branches first; a block with a lane outside them
        // again with atan's first range (beam_lanes::gathered's reasons).
        let l = beam_lanes::gathered::<L, false, _>(p.x, p.qn, i, j, block);
        let l = if L::bits(l.ok) == 0b1111 { l } else { beam_lanes::gathered::<L, true, _>(p.x, p.qn, i, j, block) };
        // Bit k for lane k; all four, 0b1111.
        const ALL: u8 = 0b1111;
        let keep = if p.can_break {
            beam_lanes::holds(&l, L::from_array(*eps_th), L::from_array(*theta_th), &p.breaking).map_or(0, L::bits)
        } else {
            ALL
        };
        if u32::from_ne_bytes(*broken) == 0 && L::bits(l.ok) & keep == ALL {
            end_loads4(self.load, &l.f_j, &l.t_i, &l.t_j);
            let energy = l.energy.to_array();
            *self.u = energy;
            *self.state = [0; 4];
            if p.record {
                *self.last_u = energy;
            }
            return;
        }
        self.by_lane(m, &l, broken, p, breaks);
    }

    /// [`Out4::block`]'s lanes one by one, from their lanes `l`: a block
    /// that breaks or leaves the lanes.
    #[inline(always)]
    fn by_lane<L: Lane>(&mut self, m: usize, l: &Lanes4<L>, broken: &[u8; 4], p: &BeamInputs<'_>, breaks: &mut usize) {
        let (ok, r) = (L::bools(l.ok), l.responses());
        for k in 0..4 {
            if broken[k] != 0 {
                self.lane(k).zero();
            } else if ok[k] {
                self.lane(k).finish(m + k, &r[k], p, breaks);
            } else {
                self.lane(k).scalar(m + k, p, breaks);
            }
        }
    }
}

impl BeamTask<'_> {
    /// Beams `o` of the task, for `o` in `range`, by the scalar law.
    #[inline(always)]
    fn scalar(&mut self, range: core::ops::Range<usize>, p: &BeamInputs<'_>) {
        for o in range {
            let out = Out {
                load: &mut self.load[o],
                u: &mut self.u[o],
                state: &mut self.state[o],
                last_u: &mut self.last_u[o],
            };
            out.scalar(self.start + o, p, &mut self.breaks);
        }
    }

    /// All beams of the task in blocks of four lanes `L`, the remainder
    /// by the scalar law. The inputs and outputs are cut to the task's
    /// whole blocks first and taken as arrays of four, one per block, so
    /// a block reads and writes them without a bounds check.
    #[inline(always)]
    fn run<L: Lane>(&mut self, p: &BeamInputs<'_>) {
        let (start, n) = (self.start, self.u.len());
        // Whole blocks from the task's start, if it starts on a block.
        let nb = if start % 4 == 0 { n / 4 } else { 0 };
        let (m0, m1) = (start, start + 4 * nb);
        let ins = (
            p.bi.get(m0..m1),
            p.bj.get(m0..m1),
            p.broken.get(m0..m1),
            p.eps_th.get(m0..m1),
            p.theta_th.get(m0..m1),
            p.blocks.get(m0 / 4..m0 / 4 + nb),
        );
        let (Some(bi), Some(bj), Some(broken), Some(eps_th), Some(theta_th), Some(blocks)) = ins else {
            self.scalar(0..n, p);
            return;
        };
        let ((bi, _), (bj, _), (broken, _)) = (bi.as_chunks::<4>(), bj.as_chunks::<4>(), broken.as_chunks::<4>());
        let ((eps_th, _), (theta_th, _)) = (eps_th.as_chunks::<4>(), theta_th.as_chunks::<4>());
        let (load, _) = self.load[..4 * nb].as_chunks_mut::<4>();
        let (u, _) = self.u[..4 * nb].as_chunks_mut::<4>();
        let (state, _) = self.state[..4 * nb].as_chunks_mut::<4>();
        let (last_u, _) = self.last_u[..4 * nb].as_chunks_mut::<4>();
        let (bi, bj, broken, eps_th, theta_th) = (&bi[..nb], &bj[..nb], &broken[..nb], &eps_th[..nb], &theta_th[..nb]);
        let (load, u, state, last_u) = (&mut load[..nb], &mut u[..nb], &mut state[..nb], &mut last_u[..nb]);
        for b in 0..nb {
            let m = m0 + 4 * b;
            // The j ends' particles BEAM_PREFETCH_AHEAD beams on (the i
            // ends come in order, the hardware's prefetcher finds them).
            if p.prefetch
                && let Some(ahead) = p.bj.get(m + BEAM_PREFETCH_AHEAD..m + BEAM_PREFETCH_AHEAD + 4)
            {
                for &j in ahead {
                    math::prefetch_at(p.x, j as usize);
                    math::prefetch_at(p.qn, j as usize);
                }
            }
            let mut out = Out4 { load: &mut load[b], u: &mut u[b], state: &mut state[b], last_u: &mut last_u[b] };
            if broken[b].iter().all(|&x| x != 0) {
                (0..4).for_each(|k| out.lane(k).zero());
                continue;
            }
            let ends = (bi[b].map(|i| i as usize), bj[b].map(|j| j as usize));
            out.block::<L>(m, ends, &blocks[b], &broken[b], (&eps_th[b], &theta_th[b]), p, &mut self.breaks);
        }
        self.scalar(4 * nb..n, p);
    }
}

/// The [`EndLoads`] of four beams or contacts from their lanes: force
/// `f_j` \[N\] on j (`f_j * -1` on i, as [`end_loads`] forms it) and
/// torques `t_i`, `t_j` \[N m\]. Each item's loads are 12 consecutive
/// `f64`s, so three transposes of four component rows ([`Lane::transpose`])
/// give them as three whole vectors an item, stored straight: on the paper
/// bench 3.4 % fewer instructions in the beam phase than the lanes taken
/// apart into vectors (BENCHMARKS.md). Only data moves, so the bits are
/// [`end_loads`]'.
#[inline(always)]
fn end_loads4<L: Lane>(load: &mut [EndLoads; 4], f_j: &V3<L>, t_i: &V3<L>, t_j: &V3<L>) {
    let f_i = f_j.scale(L::splat(-1.0));
    let out: &mut [f64] = math::flat_mut(load.as_flattened_mut().as_flattened_mut());
    let Some(out) = out.first_chunk_mut::<48>() else { return };
    let groups = [
        L::transpose([f_i.x, f_i.y, f_i.z, t_i.x]),
        L::transpose([t_i.y, t_i.z, f_j.x, f_j.y]),
        L::transpose([f_j.z, t_j.x, t_j.y, t_j.z]),
    ];
    for (g, rows) in groups.iter().enumerate() {
        for (k, v) in rows.iter().enumerate() {
            out[12 * k + 4 * g..12 * k + 4 * g + 4].copy_from_slice(&v.to_array());
        }
    }
}

/// The four entries of `a` from `m` on, if there are four.
#[inline(always)]
fn chunk<T>(a: &[T], m: usize) -> Option<&[T; 4]> {
    a.get(m..)?.first_chunk()
}

/// The four entries of `a` from `m` on, if there are four.
#[inline(always)]
fn chunk_mut<T>(a: &mut [T], m: usize) -> Option<&mut [T; 4]> {
    a.get_mut(m..)?.first_chunk_mut()
}

/// [`BeamTask::run`] by the scalar law.
fn beam_task_scalar(t: &mut BeamTask<'_>, p: &BeamInputs<'_>) {
    t.scalar(0..t.u.len(), p);
}

/// [`BeamTask::run`] in lanes, compiled for the target's baseline.
fn beam_task_lanes(t: &mut BeamTask<'_>, p: &BeamInputs<'_>) {
    t.run::<F4>(p);
}

/// [`BeamTask::run`] in lanes, compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn beam_task_avx2(t: &mut BeamTask<'_>, p: &BeamInputs<'_>) {
    t.run::<crate::lanes::Y4>(p);
}

/// What every task of the contact phase reads under the history-free law
/// with Hertz contacts between bonded pairs too (the default): the contact
/// list, the particles and the law.
struct ContactInputs<'a> {
    ci: &'a [u32],
    cj: &'a [u32],
    xi0: &'a [f64],
    x: &'a [Vec3],
    v: &'a [Vec3],
    omega: &'a [Vec3],
    r: &'a [f64],
    m: &'a [f64],
    e_star: f64,
    mu: f64,
    damping: Damping,
    /// Whether to prefetch the j sides ([`PREFETCH_FROM`]).
    prefetch: bool,
}

impl ContactInputs<'_> {
    /// Contact `c` by the scalar law.
    #[inline(always)]
    fn scalar(&self, c: usize) -> contacts::PairResponse {
        let body = |i: usize| Body { x: self.x[i], v: self.v[i], omega: self.omega[i], r: self.r[i], m: self.m[i] };
        contacts::respond(
            &body(self.ci[c] as usize),
            &body(self.cj[c] as usize),
            self.xi0[c],
            self.e_star,
            self.mu,
            &self.damping,
        )
    }
}

/// The contacts `start..start + load.len()` in blocks of four lanes `L`
/// ([`contact_lanes::respond4`]), the lanes it does not take and the
/// remainder by the scalar law: the loads, energies \[J\] and powers \[W\].
#[inline(always)]
fn contact_task<L: Lane>(start: usize, load: &mut [EndLoads], u: &mut [f64], p: &mut [f64], c: &ContactInputs<'_>) {
    let n = load.len();
    let mut o = 0;
    while o + 4 <= n {
        let k = start + o;
        // The j sides' particles BEAM_PREFETCH_AHEAD contacts on, as the
        // beam phase's.
        if c.prefetch
            && let Some(ahead) = c.cj.get(k + BEAM_PREFETCH_AHEAD..k + BEAM_PREFETCH_AHEAD + 4)
        {
            for &j in ahead {
                let j = j as usize;
                math::prefetch_at(c.x, j);
                math::prefetch_at(c.v, j);
                math::prefetch_at(c.omega, j);
            }
        }
        let (Some(ci), Some(cj), Some(xi0), Some(load), Some(u), Some(p)) =
            (chunk(c.ci, k), chunk(c.cj, k), chunk(c.xi0, k), chunk_mut(load, o), chunk_mut(u, o), chunk_mut(p, o))
        else {
            break;
        };
        let a = Body4::<L>::gather(c.x, c.v, c.omega, c.r, c.m, ci.map(|i| i as usize));
        let b = Body4::<L>::gather(c.x, c.v, c.omega, c.r, c.m, cj.map(|j| j as usize));
        let l = contact_lanes::respond4(&a, &b, L::from_array(*xi0), c.e_star, c.mu, &c.damping);
        if L::bits(l.ok) == 0b1111 {
            end_loads4(load, &l.f_j, &l.t_i, &l.t_j);
            *u = l.energy.to_array();
            *p = l.power.to_array();
        } else {
            let (ok, r) = (L::bools(l.ok), l.responses());
            for q in 0..4 {
                let r = if ok[q] { r[q] } else { c.scalar(k + q) };
                load[q] = end_loads(r.f_j, r.t_i, r.t_j);
                (u[q], p[q]) = (r.energy, r.power);
            }
        }
        o += 4;
    }
    for o in o..n {
        let r = c.scalar(start + o);
        load[o] = end_loads(r.f_j, r.t_i, r.t_j);
        (u[o], p[o]) = (r.energy, r.power);
    }
}

/// [`contact_task`] in lanes, compiled for the target's baseline.
fn contact_task_lanes(start: usize, load: &mut [EndLoads], u: &mut [f64], p: &mut [f64], c: &ContactInputs<'_>) {
    contact_task::<F4>(start, load, u, p, c);
}

/// [`contact_task`] in lanes, compiled for AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn contact_task_avx2(start: usize, load: &mut [EndLoads], u: &mut [f64], p: &mut [f64], c: &ContactInputs<'_>) {
    contact_task::<crate::lanes::Y4>(start, load, u, p, c);
}

/// How many contacts the incidence's placement counts as one beam's work.
/// A beam costs some three contacts' instructions (callgrind on the paper
/// bench, AVX2 path: 239 a beam, 73 a contact); two keeps the incidence
/// beside the beams wherever they number at least half the contacts, and
/// moves it only where the beams are few or none (a compaction's).
const CONTACTS_PER_BEAM: usize = 2;

/// Whether the contacts' incidence of a step with `live` beams and
/// `contacts` contacts runs beside the beams' tasks (the larger phase: an
/// impact's) rather than beside the contacts' (a compaction's, which has
/// no beams). Either way it is the same serial job, so the same bits.
fn incidence_beside_beams(live: usize, contacts: usize) -> bool {
    live.saturating_mul(CONTACTS_PER_BEAM) >= contacts
}

impl<S: Storage> Stepper<S> {
    /// Phase 3; returns the number of beams that broke. Runs on the
    /// executor's [`BeamPath`]; every path gives the same bits.
    pub(super) fn beam_forces<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
        mode: Mode,
    ) -> usize {
        let live = state.beams.live();
        let (n, found) = (state.particles.len(), self.contacts);
        let s = &mut self.s;
        let mut incidence = ContactIncidence {
            ci: &s.contact_i.as_ref()[..found],
            cj: &s.contact_j.as_ref()[..found],
            rows: &mut s.contact_rows.as_mut()[..n + 1],
            entries: s.contact_incidence.as_mut(),
        };
        let mut loads = Splitter::new(&mut s.beam_load.as_mut()[..live]);
        let mut us = Splitter::new(&mut s.beam_energy.as_mut()[..live]);
        let mut ss = Splitter::new(&mut s.beam_break.as_mut()[..live]);
        let b = &mut state.beams.arena;
        let mut ls = Splitter::new(&mut b.energy.as_mut()[..live]);
        // Tasks start on a block boundary, so each block is one load.
        let mut tasks = split_in_blocks(live, exec.threads(), |r| BeamTask {
            start: r.start,
            load: loads.take(r.len()),
            u: us.take(r.len()),
            state: ss.take(r.len()),
            last_u: ls.take(r.len()),
            breaks: 0,
        });
        let inputs = BeamInputs {
            bi: b.i.as_ref(),
            bj: b.j.as_ref(),
            blocks: s.beam_blocks.as_ref(),
            eps_th: b.eps_th.as_ref(),
            theta_th: b.theta_th.as_ref(),
            broken: b.broken.as_ref(),
            x: state.particles.arena.x[0].as_ref(),
            qn: s.orientation.as_ref(),
            breaking: model.breaking,
            can_break: model.breaking.enabled && mode == Mode::Step,
            record: mode != Mode::Probe,
            prefetch: state.particles.len() >= PREFETCH_FROM,
        };
        let p = &inputs;
        // The contacts' incidence beside the beams: nothing here reads it.
        // Where the contacts are the larger phase (a compaction has no
        // beams), it runs beside theirs instead.
        let job = &|j: &mut ContactIncidence<'_>| {
            if incidence_beside_beams(live, found) {
                j.build()
            }
        };
        match exec.beam_path() {
            BeamPath::Scalar => {
                run_beside(exec, &mut tasks, &mut incidence, &|t: &mut BeamTask<'_>| beam_task_scalar(t, p), job)
            }
            BeamPath::Lanes => {
                run_beside(exec, &mut tasks, &mut incidence, &|t: &mut BeamTask<'_>| beam_task_lanes(t, p), job)
            }
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the token says the CPU has AVX2 (its constructor's
            // contract).
            BeamPath::Avx2(_) => run_beside(
                exec,
                &mut tasks,
                &mut incidence,
                &|t: &mut BeamTask<'_>| unsafe { beam_task_avx2(t, p) },
                job,
            ),
            #[cfg(not(target_arch = "x86_64"))]
            BeamPath::Avx2(_) => {
                run_beside(exec, &mut tasks, &mut incidence, &|t: &mut BeamTask<'_>| beam_task_lanes(t, p), job)
            }
        }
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
            load: &'a mut [EndLoads],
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
        let n = state.particles.len();
        let beside = !incidence_beside_beams(state.beams.live(), nc);
        let s = &mut self.s;
        let mut incidence = ContactIncidence {
            ci: &s.contact_i.as_ref()[..nc],
            cj: &s.contact_j.as_ref()[..nc],
            rows: &mut s.contact_rows.as_mut()[..n + 1],
            entries: s.contact_incidence.as_mut(),
        };
        let job = &|j: &mut ContactIncidence<'_>| {
            if beside {
                j.build()
            }
        };
        let mut loads = Splitter::new(&mut s.contact_load.as_mut()[..nc]);
        let mut us = Splitter::new(&mut s.contact_energy.as_mut()[..nc]);
        let mut ps = Splitter::new(&mut s.contact_power.as_mut()[..nc]);
        let mut ss = Splitter::new(&mut s.contact_spring.as_mut()[..nc]);
        let mut es = Splitter::new(&mut s.contact_spring_energy.as_mut()[..nc]);
        let mut tasks = split(nc, exec.threads(), |r| Task {
            start: r.start,
            load: loads.take(r.len()),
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
        let undamped = Damping::Rate { gamma_n: 0.0, gamma_t: 0.0 };
        let bonded_law = model.contact.bonded;
        let body = |i: usize| Body { x: x[i], v: vel[i], omega: omega[i], r: r[i], m: m[i] };
        let (b_rows, b_inc) = (s.beam_rows.as_ref(), s.beam_incidence.as_ref());
        let beams = &state.beams.arena;
        let (bi, bj, broken, breaking) =
            (beams.i.as_ref(), beams.j.as_ref(), beams.broken.as_ref(), s.beam_break.as_ref());
        // Whether i and j are joined by a beam that is intact after this
        // step's breaks.
        let bonded = |i: usize, j: u32| {
            b_inc[b_rows[i] as usize..b_rows[i + 1] as usize].iter().any(|&e| {
                let (k, end) = incidence_item(e);
                let other = if end == 0 { bj[k] } else { bi[k] };
                other == j && broken[k] == 0 && breaking[k] == 0
            })
        };
        let Some((history, ratio, bonded_pairs)) = spring else {
            if bonded_law == BondedContact::Hertz && exec.beam_path() != BeamPath::Scalar {
                let prefetch = state.particles.len() >= PREFETCH_FROM;
                let c = ContactInputs { ci, cj, xi0: cxi0, x, v: vel, omega, r, m, e_star, mu, damping, prefetch };
                let c = &c;
                match exec.beam_path() {
                    #[cfg(target_arch = "x86_64")]
                    // SAFETY: the token says the CPU has AVX2 (its
                    // constructor's contract).
                    BeamPath::Avx2(_) => run_beside(
                        exec,
                        &mut tasks,
                        &mut incidence,
                        &|t: &mut Task<'_>| unsafe { contact_task_avx2(t.start, t.load, t.u, t.p, c) },
                        job,
                    ),
                    _ => run_beside(
                        exec,
                        &mut tasks,
                        &mut incidence,
                        &|t: &mut Task<'_>| contact_task_lanes(t.start, t.load, t.u, t.p, c),
                        job,
                    ),
                }
                return Ok(());
            }
            let each = &|t: &mut Task<'_>| {
                for o in 0..t.load.len() {
                    let c = t.start + o;
                    let (i, j) = (ci[c] as usize, cj[c]);
                    let law = match bonded_law {
                        BondedContact::Hertz => Some(&damping),
                        BondedContact::Undamped => Some(if bonded(i, j) { &undamped } else { &damping }),
                        BondedContact::Excluded => (!bonded(i, j)).then_some(&damping),
                    };
                    let Some(law) = law else {
                        t.load[o] = NO_LOAD;
                        (t.u[o], t.p[o]) = (0.0, 0.0);
                        continue;
                    };
                    let resp = contacts::respond(&body(i), &body(j as usize), cxi0[c], e_star, mu, law);
                    t.load[o] = end_loads(resp.f_j, resp.t_i, resp.t_j);
                    t.u[o] = resp.energy;
                    t.p[o] = resp.power;
                }
            };
            run_beside(exec, &mut tasks, &mut incidence, each, job);
            return Ok(());
        };
        let (advance, dt) = (if mode == Mode::Prime { 0.0 } else { model.dt }, model.dt);
        let ha = history.arena();
        let n_h = history.len();
        let (hi, hj, hs, he) =
            (&ha.i.as_ref()[..n_h], &ha.j.as_ref()[..n_h], &ha.spring.as_ref()[..n_h], &ha.energy.as_ref()[..n_h]);
        let each = &|t: &mut Task<'_>| {
            let mut h = match t.load.len() {
                0 => 0,
                _ => crate::sets::lower_bound(hi, hj, ci[t.start], cj[t.start]),
            };
            for o in 0..t.load.len() {
                let c = t.start + o;
                let (i, j) = (ci[c], cj[c]);
                while h < hi.len() && (hi[h], hj[h]) < (i, j) {
                    h += 1;
                }
                let (a, b) = (body(i as usize), body(j as usize));
                let joined = (!bonded_pairs || bonded_law != BondedContact::Hertz) && bonded(i as usize, j);
                let (resp, new, u) = if joined {
                    match bonded_law {
                        BondedContact::Excluded => {
                            t.load[o] = NO_LOAD;
                            (t.u[o], t.p[o], t.s[o], t.e[o]) = (0.0, 0.0, Vec3::zeros(), 0.0);
                            continue;
                        }
                        BondedContact::Undamped => {
                            (contacts::respond(&a, &b, cxi0[c], e_star, mu, &undamped), Vec3::zeros(), 0.0)
                        }
                        BondedContact::Hertz => {
                            (contacts::respond(&a, &b, cxi0[c], e_star, mu, &damping), Vec3::zeros(), 0.0)
                        }
                    }
                } else {
                    let found = h < hi.len() && (hi[h], hj[h]) == (i, j);
                    let (old, energy) = if found { (hs[h], he[h]) } else { (Vec3::zeros(), 0.0) };
                    contacts::respond_spring(&a, &b, cxi0[c], e_star, mu, ratio, &damping, &old, energy, advance, dt)
                };
                t.load[o] = end_loads(resp.f_j, resp.t_i, resp.t_j);
                t.u[o] = resp.energy;
                t.p[o] = resp.power;
                t.s[o] = new;
                t.e[o] = u;
            }
        };
        run_beside(exec, &mut tasks, &mut incidence, each, job);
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
