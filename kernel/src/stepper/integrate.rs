//! The integrator: the predict phase, the corrector of one particle's
//! translation and rotation (called by the gather phase), and priming (the
//! start of the Gear vectors, with its probe one step ahead).

use crate::KernelError;
use crate::exec::Executor;
use crate::gear;
use crate::math::{Quat, Rotation, Vec3, normalized, rotate_inv};
use crate::params::{GroupMotion, Model};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::clock::NoClock;
use super::tasks::split;
use super::{Mode, Saved, StepReport, Stepper};

const QZERO: Quat = Quat::new(0.0, 0.0, 0.0, 0.0);

/// The corrector of one particle's position vector `x` for acceleration
/// `acc` \[m/s^2\]; `x_pred` is the predicted position. Returns the power of
/// the prescribed motion on the fixed axes \[W\].
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn correct_translation(
    x: &mut [Vec3; 6],
    x_pred: &Vec3,
    acc: Vec3,
    force: &Vec3,
    motion: &GroupMotion,
    mode: Mode,
    dt: f64,
    c0: f64,
    save: &mut Saved,
) -> f64 {
    match mode {
        Mode::Step => {
            let delta = acc * (0.5 * dt * dt) - x[2];
            gear::correct(x, delta, c0)
        }
        Mode::Probe => {
            let mut delta = acc * (0.5 * dt * dt) - x[2];
            for (axis, &fixed) in motion.axes.iter().enumerate() {
                if fixed {
                    delta[axis] = 0.0;
                }
            }
            save.dx = delta;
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
                x[0][axis] = x_pred[axis];
            }
            x[1][axis] = v * dt;
            for r in &mut x[2..] {
                r[axis] = 0.0;
            }
            p_bnd -= force[axis] * v;
        }
    }
    p_bnd
}

/// The corrector of one particle's quaternion vector `q` for lab torque
/// `torque` \[N m\], moment of inertia `inertia` \[kg m^2\], predicted unit
/// orientation `qu` and lab angular velocity `omega` \[rad/s\]:
/// q'' = 1/2 q (x) (-2 |q'|^2, R^T T / I).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn correct_rotation(
    q: &mut [Quat; 6],
    qu: &Quat,
    omega: &Vec3,
    torque: &Vec3,
    inertia: f64,
    mode: Mode,
    dt: f64,
    c0: f64,
    save: &mut Saved,
) {
    let qd = q[1] * (1.0 / dt);
    let wdot_b = rotate_inv(qu, torque) / inertia;
    let qdd = qu * Quat::from_parts(-2.0 * qd.coords.norm_squared(), wdot_b) * 0.5;
    match mode {
        Mode::Step => {
            let delta = qdd * (0.5 * dt * dt) - q[2];
            gear::correct(q, delta, c0);
            q[0] = normalized(&q[0]);
            let along = q[0].coords.dot(&q[1].coords);
            q[1] -= q[0] * along;
        }
        Mode::Probe => save.dq = qdd * (0.5 * dt * dt) - q[2],
        Mode::Prime => {
            // Exact Taylor derivatives of a free rotation,
            // r_k = dt^k/k! (omega/2)^k q, with r_2 from the torque.
            let half_w = Quat::from_imag(omega * (0.5 * dt));
            q[0] = *qu;
            let mut p = *qu;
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

impl<S: Storage> Stepper<S> {
    pub(super) fn prime_prepared<E: Executor>(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        exec: &E,
    ) -> Result<StepReport, KernelError> {
        let report = self.run(model, state, exec, Mode::Prime, &mut NoClock)?;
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
        let mut detected = self.detect(model, state, exec, moved);
        if detected.is_ok() {
            self.beam_forces(model, state, exec, Mode::Probe);
            detected = self.contact_forces(model, state, exec, Mode::Probe);
        }
        if detected.is_ok() {
            self.gather_correct(model, state, exec, Mode::Probe);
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

    /// Phase 1; returns a bound m on the displacements since the neighbour
    /// list was built \[m^2\]: no pair's distance has changed by more than
    /// 2 sqrt(m). Two bounds, the smaller taken: |d_i - u| + |d_j - u| with u
    /// particle 0's displacement (m = max |d - u|^2: a specimen in flight
    /// does not rebuild the list for its translation alone), and the
    /// diagonal of the box of all displacements (m = sum over the axes of
    /// (spread/2)^2: a sphere stopped at the plate from one side rebuilds
    /// half as often as with u alone). Minima and maxima reduce in any
    /// order, so the bound, and with it every rebuild, is the same for any
    /// thread count.
    pub(super) fn predict<E: Executor>(&mut self, model: &Model, state: &mut State<S>, exec: &E, mode: Mode) -> f64 {
        struct Task<'a> {
            x: [&'a mut [Vec3]; 6],
            q: [&'a mut [Quat]; 6],
            group: &'a [u8],
            x_ref: &'a [Vec3],
            qn: &'a mut [Quat],
            rot: &'a mut [Rotation],
            omega: &'a mut [Vec3],
            vel: &'a mut [Vec3],
            moved: f64,
            low: Vec3,
            high: Vec3,
        }
        let n = state.particles.len();
        let a = &mut state.particles.arena;
        let drift = if n > 0 { a.x[0].as_ref()[0] - self.s.x_ref.as_ref()[0] } else { Vec3::zeros() };
        let mut xs = a.x.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut qs = a.q.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let group = &a.group.as_ref()[..n];
        let mut qn = Splitter::new(&mut self.s.orientation.as_mut()[..n]);
        let mut rs = Splitter::new(&mut self.s.rotation.as_mut()[..n]);
        let mut om = Splitter::new(&mut self.s.omega.as_mut()[..n]);
        let mut ve = Splitter::new(&mut self.s.velocity.as_mut()[..n]);
        let x_ref = &self.s.x_ref.as_ref()[..n];
        let mut tasks = split(n, exec.threads(), |r| Task {
            x: xs.each_mut().map(|s| s.take(r.len())),
            q: qs.each_mut().map(|s| s.take(r.len())),
            group: &group[r.clone()],
            x_ref: &x_ref[r.clone()],
            qn: qn.take(r.len()),
            rot: rs.take(r.len()),
            omega: om.take(r.len()),
            vel: ve.take(r.len()),
            moved: 0.0,
            low: Vec3::repeat(f64::INFINITY),
            high: Vec3::repeat(f64::NEG_INFINITY),
        });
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
                        *r = QZERO;
                    }
                }
                if mode == Mode::Step {
                    gear::predict(&mut x);
                    gear::predict(&mut q);
                }
                let qu = normalized(&q[0]);
                let qd = q[1] * (1.0 / dt);
                t.qn[k] = qu;
                t.rot[k] = Rotation::from_unit(&qu);
                t.omega[k] = 2.0 * (qd * qu.conjugate()).imag();
                t.vel[k] = x[1] * (1.0 / dt);
                let d = x[0] - t.x_ref[k];
                t.moved = t.moved.max((d - drift).norm_squared());
                t.low = t.low.inf(&d);
                t.high = t.high.sup(&d);
                for d in 0..6 {
                    t.x[d][k] = x[d];
                    t.q[d][k] = q[d];
                }
            }
        });
        let moved = tasks.iter().fold(0.0f64, |m, t| m.max(t.moved));
        let low = tasks.iter().fold(Vec3::repeat(f64::INFINITY), |m, t| m.inf(&t.low));
        let high = tasks.iter().fold(Vec3::repeat(f64::NEG_INFINITY), |m, t| m.sup(&t.high));
        let half_spread = (high - low) * 0.5;
        if n == 0 { 0.0 } else { moved.min(half_spread.norm_squared()) }
    }
}
