//! The integrator: the predict phase, the corrector of one particle's
//! translation and rotation (called by the gather phase), and priming (the
//! start of the Gear vectors, with its probe one step ahead).

use crate::error::KernelError;
use crate::exec::Executor;
use crate::gear;
use crate::lanes::{Lane, Q4, V3, four};
use crate::math::{Quat, Vec3, flat_mut, normalized, rotate_inv};
use crate::params::{GroupMotion, Model};
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::clock::NoClock;
use super::tasks::split;
use super::{Mode, Saved, StepReport, Stepper};

pub(super) const QZERO: Quat = Quat::new(0.0, 0.0, 0.0, 0.0);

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
    prescribe_axes(x, x_pred, force, motion, mode, dt)
}

/// The prescribed axes of `motion` after the corrector: position back to
/// the predicted `x_pred` (the predictor moved it by exactly v dt), velocity
/// v dt, higher derivatives 0. Returns the power of the prescribed motion
/// under `force` \[W\].
#[inline(always)]
pub(super) fn prescribe_axes(
    x: &mut [Vec3; 6],
    x_pred: &Vec3,
    force: &Vec3,
    motion: &GroupMotion,
    mode: Mode,
    dt: f64,
) -> f64 {
    let mut p_bnd = 0.0;
    for (axis, &fixed) in motion.axes.iter().enumerate() {
        if fixed {
            let v = motion.velocity[axis];
            if mode != Mode::Prime {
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

/// The quaternion's second derivative scaled as r_2, dt^2/2 q'', for lab
/// torque `torque` \[N m\], moment of inertia `inertia` \[kg m^2\],
/// predicted unit orientation `qu` and r_1 `q1`:
/// q'' = 1/2 q (x) (-2 |q'|^2, R^T T / I).
#[inline(always)]
pub(super) fn rotation_r2(q1: &Quat, qu: &Quat, torque: &Vec3, inertia: f64, dt: f64) -> Quat {
    let qd = q1 * (1.0 / dt);
    let wdot_b = rotate_inv(qu, torque) / inertia;
    let qdd = qu * Quat::from_parts(-2.0 * qd.coords.norm_squared(), wdot_b) * 0.5;
    qdd * (0.5 * dt * dt)
}

/// [`rotation_r2`] of four particles, one per lane: the same operations
/// in the same order (nalgebra's: [`Q4`], [`V3`]), so each lane's bits.
#[inline(always)]
pub(super) fn rotation_r2_4<L: Lane>(q1: &Q4<L>, qu: &Q4<L>, torque: &V3<L>, inertia: L, dt: f64) -> Q4<L> {
    let qd = q1.scale(L::splat(1.0 / dt));
    // rotate_inv(qu, torque): v + w t + u x t, with u = -imag, t = 2 u x v.
    let u = -qu.imag();
    let t = u.cross(torque).scale(L::splat(2.0));
    let r = *torque + t.scale(qu.w()) + u.cross(&t);
    let wdot_b = V3 { x: r.x / inertia, y: r.y / inertia, z: r.z / inertia };
    let qdd = qu.mul(&Q4::from_parts(L::splat(-2.0) * qd.norm_squared(), wdot_b)).scale(L::splat(0.5));
    qdd.scale(L::splat(0.5 * dt * dt))
}

/// A corrected unit q_0 and q_1 with its component along q_0 removed (the
/// constraint |q| = 1 and its derivative).
#[inline(always)]
pub(super) fn renormalize(q0: &mut Quat, q1: &mut Quat) {
    *q0 = normalized(q0);
    let along = q0.coords.dot(&q1.coords);
    *q1 -= *q0 * along;
}

/// [`renormalize`] of four particles' `q0` and `q1`, one per lane, with
/// its operations in nalgebra's order ([`Q4::normalized`], [`Q4::dot`]).
#[inline(always)]
pub(super) fn renormalize4<L: Lane>(q0: &Q4<L>, q1: &Q4<L>) -> (Q4<L>, Q4<L>) {
    let q0 = q0.normalized();
    let along = q0.dot(q1);
    (q0, q1.sub(&q0.scale(along)))
}

/// The corrector of one particle's quaternion vector `q` for lab torque
/// `torque` \[N m\], moment of inertia `inertia` \[kg m^2\], predicted unit
/// orientation `qu` and lab angular velocity `omega` \[rad/s\]
/// ([`rotation_r2`]).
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
    let r2 = rotation_r2(&q[1], qu, torque, inertia, dt);
    match mode {
        Mode::Step => {
            gear::correct(q, r2 - q[2], c0);
            let [q0, q1, ..] = q;
            renormalize(q0, q1);
        }
        Mode::Probe => save.dq = r2 - q[2],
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
            q[2] = r2;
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
        let n = state.particles.len();
        let a = &mut state.particles.arena;
        let drift = if n > 0 { a.x[0].as_ref()[0] - self.s.x_ref.as_ref()[0] } else { Vec3::zeros() };
        let mut xs = a.x.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let mut qs = a.q.each_mut().map(|b| Splitter::new(&mut b.as_mut()[..n]));
        let group = &a.group.as_ref()[..n];
        let mut qn = Splitter::new(&mut self.s.orientation.as_mut()[..n]);
        let mut om = Splitter::new(&mut self.s.omega.as_mut()[..n]);
        let mut ve = Splitter::new(&mut self.s.velocity.as_mut()[..n]);
        let x_ref = &self.s.x_ref.as_ref()[..n];
        let mut tasks = split(n, exec.threads(), |r| PredictTask {
            x: xs.each_mut().map(|s| s.take(r.len())),
            q: qs.each_mut().map(|s| s.take(r.len())),
            group: &group[r.clone()],
            x_ref: &x_ref[r.clone()],
            qn: qn.take(r.len()),
            omega: om.take(r.len()),
            vel: ve.take(r.len()),
            moved: 0.0,
            low: Vec3::repeat(f64::INFINITY),
            high: Vec3::repeat(f64::NEG_INFINITY),
        });
        let c = PredictInputs { dt: model.dt, groups: &model.groups, drift, mode };
        match exec.beam_path() {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: an `Avx2` token exists only where the CPU has AVX2.
            crate::exec::BeamPath::Avx2(_) => {
                exec.run(&mut tasks, &|t: &mut PredictTask<'_>| unsafe { predict_task_avx2(t, &c) })
            }
            _ => exec.run(&mut tasks, &|t: &mut PredictTask<'_>| predict_task::<crate::lanes::F4>(t, &c)),
        }
        let moved = tasks.iter().fold(0.0f64, |m, t| m.max(t.moved));
        let low = tasks.iter().fold(Vec3::repeat(f64::INFINITY), |m, t| m.inf(&t.low));
        let high = tasks.iter().fold(Vec3::repeat(f64::NEG_INFINITY), |m, t| m.sup(&t.high));
        let half_spread = (high - low) * 0.5;
        if n == 0 { 0.0 } else { moved.min(half_spread.norm_squared()) }
    }
}

/// Particles a phase's loop takes in one block: the block's Gear vectors
/// (6 x 56 B per particle) stay in the L1 cache between the block's passes.
pub(super) const BLOCK: usize = 32;

/// One task of the predict phase: a particle range.
struct PredictTask<'a> {
    x: [&'a mut [Vec3]; 6],
    q: [&'a mut [Quat]; 6],
    group: &'a [u8],
    x_ref: &'a [Vec3],
    qn: &'a mut [Quat],
    omega: &'a mut [Vec3],
    vel: &'a mut [Vec3],
    moved: f64,
    low: Vec3,
    high: Vec3,
}

/// What every predict task reads.
struct PredictInputs<'a> {
    /// The time step \[s\].
    dt: f64,
    groups: &'a [GroupMotion],
    /// Particle 0's displacement since the list was built \[m\].
    drift: Vec3,
    mode: Mode,
}

/// [`predict_task`] compiled for AVX2 (the element-wise predictor in
/// 256-bit registers; the same operations, so the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
fn predict_task_avx2(t: &mut PredictTask<'_>, c: &PredictInputs<'_>) {
    predict_task::<crate::lanes::Y4>(t, c)
}

/// The predictor over a task's particles, block by block: the prescribed
/// motions, the Gear predictor element by element over the block's
/// components, then each particle's unit orientation, angular velocity,
/// velocity and displacement, four particles at a time in lanes `L` (the
/// scalar operations in nalgebra's orders, [`Q4`]; a block's remainder
/// one by one).
#[inline(always)]
fn predict_task<L: Lane>(t: &mut PredictTask<'_>, c: &PredictInputs<'_>) {
    let (dt, n) = (c.dt, t.qn.len());
    let inv_dt = L::splat(1.0 / dt);
    let drift = V3 { x: L::splat(c.drift.x), y: L::splat(c.drift.y), z: L::splat(c.drift.z) };
    let mut moved = L::splat(0.0);
    let (inf, sup) = (L::splat(f64::INFINITY), L::splat(f64::NEG_INFINITY));
    let (mut low, mut high) = (V3 { x: inf, y: inf, z: inf }, V3 { x: sup, y: sup, z: sup });
    let mut b = 0;
    while b < n {
        let e = (b + BLOCK).min(n);
        for k in b..e {
            let g = t.group[k] as usize;
            if g == 0 {
                continue;
            }
            let motion = &c.groups[g];
            for (axis, &fixed) in motion.axes.iter().enumerate() {
                if fixed {
                    t.x[1][k][axis] = motion.velocity[axis] * dt;
                    for r in &mut t.x[2..] {
                        r[k][axis] = 0.0;
                    }
                }
            }
            if motion.fix_rotation {
                for r in &mut t.q[1..] {
                    r[k] = QZERO;
                }
            }
        }
        if c.mode == Mode::Step {
            gear::predict_many(t.x.each_mut().map(|r| flat_mut(&mut r[b..e])));
            gear::predict_many(t.q.each_mut().map(|r| flat_mut(&mut r[b..e])));
        }
        // Four particles at a time in lanes, the block's remainder one by
        // one: the same operations (nalgebra's orders, [`Q4`]).
        let mut k = b;
        while k + 4 <= e {
            let qu = Q4::<L>::gather(four(t.q[0], k)).normalized();
            let qd = Q4::<L>::gather(four(t.q[1], k)).scale(inv_dt);
            t.qn[k..k + 4].copy_from_slice(&qu.lanes());
            t.omega[k..k + 4].copy_from_slice(&qd.mul(&qu.conjugate()).imag().scale(L::splat(2.0)).lanes());
            t.vel[k..k + 4].copy_from_slice(&V3::<L>::gather(four(t.x[1], k)).scale(inv_dt).lanes());
            let d = V3::<L>::gather(four(t.x[0], k)) - V3::gather(four(t.x_ref, k));
            moved = moved.max((d - drift).norm_squared());
            low = V3 { x: low.x.min(d.x), y: low.y.min(d.y), z: low.z.min(d.z) };
            high = V3 { x: high.x.max(d.x), y: high.y.max(d.y), z: high.z.max(d.z) };
            k += 4;
        }
        for k in k..e {
            let qu = normalized(&t.q[0][k]);
            let qd = t.q[1][k] * (1.0 / dt);
            t.qn[k] = qu;
            t.omega[k] = 2.0 * (qd * qu.conjugate()).imag();
            t.vel[k] = t.x[1][k] * (1.0 / dt);
            let d = t.x[0][k] - t.x_ref[k];
            t.moved = t.moved.max((d - c.drift).norm_squared());
            t.low = t.low.inf(&d);
            t.high = t.high.sup(&d);
        }
        b = e;
    }
    // The lanes' bounds into the task's: maxima and minima in any order
    // are the same values (a zero's sign aside, which the bound's squares
    // drop: `Stepper::predict`).
    let (moved, low, high) = (moved.to_array(), low.lanes(), high.lanes());
    for k in 0..4 {
        t.moved = t.moved.max(moved[k]);
        t.low = t.low.inf(&low[k]);
        t.high = t.high.sup(&high[k]);
    }
}

#[cfg(test)]
mod tests {
    use super::{renormalize, renormalize4, rotation_r2, rotation_r2_4};
    use crate::lanes::{Lane, Q4, V3, four, on_every_lane_type};
    use crate::math::{Quat, Vec3, normalized};

    /// Quaternions of many directions and sizes (unit ones and not, and a
    /// zero one), with zeros of both signs among their components.
    fn quaternions() -> [Quat; 16] {
        core::array::from_fn(|k| {
            let t = k as f64;
            let q = Quat::new(libm::cos(0.7 * t), libm::sin(1.3 * t) * 1e-3, -0.2 + 0.05 * t, libm::cos(2.9 * t));
            match k {
                0 => Quat::identity(),
                1 => Quat::new(-0.0, 0.0, -0.0, 1.0),
                2 => Quat::new(0.0, -0.0, 0.0, 0.0),
                _ if k % 3 == 0 => q * (1.0 + 1e-9 * t),
                _ => normalized(&q),
            }
        })
    }

    /// The lanes' quaternion product, squared norm, unit quaternion,
    /// conjugate, [`rotation_r2_4`] and [`renormalize4`] give, lane by lane,
    /// the bits of nalgebra's, `math::normalized`, [`rotation_r2`] and
    /// [`renormalize`].
    fn lanes_match<L: Lane>() {
        let q = quaternions();
        let torque: [Vec3; 16] = core::array::from_fn(|k| Vec3::new(1e-3 * k as f64, -2.5e-4, 7e-5 * (k as f64 - 7.5)));
        let dt = 1e-8;
        for b in (0..16).step_by(4) {
            let (a, c) = (Q4::<L>::gather(four(&q, b)), Q4::<L>::gather(four(&q, (b + 5) % 13)));
            let inertia = L::from_array([1.1e-13, 2.3e-13, 9.7e-14, 4.0e-13]);
            let tq = V3::<L>::gather([&torque[b], &torque[b + 1], &torque[b + 2], &torque[b + 3]]);
            let (product, n2, r2) =
                (a.mul(&c).lanes(), a.norm_squared().to_array(), rotation_r2_4(&c, &a, &tq, inertia, dt));
            let r2 = r2.lanes();
            for k in 0..4 {
                let (qa, qc) = (q[b + k], q[(b + 5) % 13 + k]);
                assert_eq!(product[k].coords.map(f64::to_bits), (qa * qc).coords.map(f64::to_bits), "product {k}");
                assert_eq!(n2[k].to_bits(), qa.coords.norm_squared().to_bits(), "norm {k}");
                let (unit, conj) = (a.normalized().lanes()[k], a.conjugate().lanes()[k]);
                assert_eq!(unit.coords.map(f64::to_bits), normalized(&qa).coords.map(f64::to_bits), "unit {k}");
                assert_eq!(conj.coords.map(f64::to_bits), qa.conjugate().coords.map(f64::to_bits), "conjugate {k}");
                let want = rotation_r2(&qc, &qa, &torque[b + k], inertia.to_array()[k], dt);
                assert_eq!(r2[k].coords.map(f64::to_bits), want.coords.map(f64::to_bits), "r2 {k}");
                let (l0, l1) = renormalize4(&a, &c);
                let (mut s0, mut s1) = (qa, qc);
                renormalize(&mut s0, &mut s1);
                assert_eq!(l0.lanes()[k].coords.map(f64::to_bits), s0.coords.map(f64::to_bits), "renormalized q0 {k}");
                assert_eq!(l1.lanes()[k].coords.map(f64::to_bits), s1.coords.map(f64::to_bits), "renormalized q1 {k}");
            }
        }
    }

    #[test]
    fn the_lanes_quaternions_give_the_scalar_bits() {
        on_every_lane_type!(lanes_match);
    }
}
