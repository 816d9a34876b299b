use crate::error::KernelError;
use crate::math::{self, Quat, Vec3, perpendicular, rotate_inv};
use crate::storage::{Allocate, Storage};

arena! {
    /// The buffers of a [`BeamSet`], all of one length (the capacity).
    pub struct BeamArena("beams") {
        /// First particle of each beam.
        i: u32 = 0,
        /// Second particle of each beam.
        j: u32 = 0,
        /// Stable beam id (its index at creation), kept through compaction.
        id: u32 = 0,
        /// Rest length l0 \[m\].
        l0: f64 = 0.0,
        /// Bond direction in i's body frame, b_i = R_i^T n0 \[-\].
        b_i: Vec3 = Vec3::zeros(),
        /// Bond direction in j's body frame, b_j = R_j^T n0 \[-\].
        b_j: Vec3 = Vec3::zeros(),
        /// Twist reference in i's body frame, c_i = R_i^T t0 \[-\].
        c_i: Vec3 = Vec3::zeros(),
        /// Twist reference in j's body frame, c_j = R_j^T t0 \[-\].
        c_j: Vec3 = Vec3::zeros(),
        /// Weibull strain threshold eps_th \[-\].
        eps_th: f64 = 0.0,
        /// Weibull bending-angle threshold theta_th \[rad\].
        theta_th: f64 = 0.0,
        /// Initial overlap xi0 = max(0, R_i + R_j - l0) \[m\] (docs/model.md, "Contacts").
        xi0: f64 = 0.0,
        /// 1 once broken.
        broken: u8 = 0,
        /// Elastic energy at the last force evaluation \[J\]: a breaking beam
        /// releases the mean of this and its energy at breaking, the amount
        /// consistent with the integrator's work over the step.
        energy: f64 = 0.0,
    }
}

/// The reference (stress-free) state of a beam (docs/model.md, "Beam" and "Contacts").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamReference {
    /// Rest length \[m\].
    pub l0: f64,
    /// Bond direction in i's body frame \[-\].
    pub b_i: Vec3,
    /// Bond direction in j's body frame \[-\].
    pub b_j: Vec3,
    /// Twist reference in i's body frame \[-\].
    pub c_i: Vec3,
    /// Twist reference in j's body frame \[-\].
    pub c_j: Vec3,
    /// Initial overlap \[m\].
    pub xi0: f64,
}

impl BeamReference {
    /// The reference state that makes the current configuration stress-free:
    /// l0 = |x_j - x_i|, n0 = (x_j - x_i)/l0 and a perpendicular t0 stored in
    /// each particle's body frame, xi0 = max(0, r_i + r_j - l0).
    /// Positions \[m\], unit orientations, radii \[m\].
    pub fn from_state(x_i: Vec3, x_j: Vec3, q_i: Quat, q_j: Quat, r_i: f64, r_j: f64) -> Self {
        let d = x_j - x_i;
        let l0 = math::norm(&d);
        let n0 = d / l0;
        let t0 = perpendicular(&n0);
        Self {
            l0,
            b_i: rotate_inv(&q_i, &n0),
            b_j: rotate_inv(&q_j, &n0),
            c_i: rotate_inv(&q_i, &t0),
            c_j: rotate_inv(&q_j, &t0),
            xi0: (r_i + r_j - l0).max(0.0),
        }
    }
}

/// One beam to add to a set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BeamInit {
    /// First particle.
    pub i: u32,
    /// Second particle.
    pub j: u32,
    /// Reference state.
    pub reference: BeamReference,
    /// Strain threshold \[-\].
    pub eps_th: f64,
    /// Bending-angle threshold \[rad\].
    pub theta_th: f64,
}

/// The beams: particle pairs, reference states and thresholds, over a
/// fixed-capacity arena.
///
/// Beams `0..live()` take part in the force loop (a few may be broken and
/// wait for compaction); beams `live()..len()` are broken and out of it.
/// Compaction keeps the live beams in their order, so beams pushed sorted by
/// particle index stay sorted, which keeps the force loop's memory access
/// near-sequential.
pub struct BeamSet<S: Storage> {
    pub(crate) arena: BeamArena<S>,
    len: usize,
    live: usize,
    pub(crate) pending: usize,
    broken_total: usize,
    /// Bumped whenever the order or number of beams changes: the stepper
    /// rebuilds its beam incidence lists when it sees a new value.
    generation: u64,
}

impl<S: Storage> BeamSet<S> {
    /// An empty set over `arena`.
    pub fn new(arena: BeamArena<S>) -> Result<Self, KernelError> {
        arena.check()?;
        Ok(Self { arena, len: 0, live: 0, pending: 0, broken_total: 0, generation: 0 })
    }

    /// Restores a set whose first `len` entries hold beams (a checkpoint),
    /// of which the first `live` are in the force loop.
    pub fn from_raw(arena: BeamArena<S>, len: usize, live: usize) -> Result<Self, KernelError> {
        let cap = arena.check()?;
        if len > cap || live > len {
            return Err(KernelError::CapacityExceeded { what: "beams", capacity: cap });
        }
        let broken = arena.broken.as_ref();
        let pending = broken[..live].iter().filter(|&&b| b != 0).count();
        let broken_total = pending + broken[live..len].iter().filter(|&&b| b != 0).count();
        if broken_total != pending + (len - live) {
            return Err(KernelError::BadParameter { name: "beams.broken (graveyard)", value: 0.0 });
        }
        Ok(Self { arena, len, live, pending, broken_total, generation: 1 })
    }

    /// The arena (for checkpoints); entries `len..` are unused.
    pub fn arena(&self) -> &BeamArena<S> {
        &self.arena
    }

    /// Number of beams, broken ones included.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set holds no beams.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Beams in the force loop (intact ones plus those pending compaction).
    pub fn live(&self) -> usize {
        self.live
    }

    /// Number of broken beams.
    pub fn broken_count(&self) -> usize {
        self.broken_total
    }

    /// Number of intact beams.
    pub fn intact_count(&self) -> usize {
        self.len - self.broken_total
    }

    /// Capacity of the arena.
    pub fn capacity(&self) -> usize {
        self.arena.capacity()
    }

    /// Changes whenever the order or number of beams changes.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Adds an intact beam; returns its id. Particle indices are checked by
    /// the stepper against the particle set.
    pub fn push(&mut self, b: BeamInit) -> Result<u32, KernelError> {
        let cap = self.capacity();
        if self.len == cap || cap > u32::MAX as usize {
            return Err(KernelError::CapacityExceeded { what: "beams", capacity: cap });
        }
        if b.i == b.j {
            return Err(KernelError::BadIndex { what: "beam with both ends on particle", index: b.i as usize });
        }
        let r = &b.reference;
        for (name, v) in [("beam.l0", r.l0), ("beam.eps_th", b.eps_th), ("beam.theta_th", b.theta_th)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KernelError::BadParameter { name, value: v });
            }
        }
        if !(r.xi0.is_finite() && r.xi0 >= 0.0) {
            return Err(KernelError::BadParameter { name: "beam.xi0", value: r.xi0 });
        }
        for (name, v) in [("beam.b_i", r.b_i), ("beam.b_j", r.b_j), ("beam.c_i", r.c_i), ("beam.c_j", r.c_j)] {
            let n = math::norm(&v);
            if !(n.is_finite() && (n - 1.0).abs() < 1e-6) {
                return Err(KernelError::BadParameter { name, value: n });
            }
        }
        // New beams join the live range: move the graveyard's first entry out.
        let k = self.len;
        if self.live < self.len {
            self.arena.swap(self.live, k);
        }
        let k = self.live;
        let id = self.len as u32;
        let a = &mut self.arena;
        a.i.as_mut()[k] = b.i;
        a.j.as_mut()[k] = b.j;
        a.id.as_mut()[k] = id;
        a.l0.as_mut()[k] = r.l0;
        a.b_i.as_mut()[k] = r.b_i;
        a.b_j.as_mut()[k] = r.b_j;
        a.c_i.as_mut()[k] = r.c_i;
        a.c_j.as_mut()[k] = r.c_j;
        a.eps_th.as_mut()[k] = b.eps_th;
        a.theta_th.as_mut()[k] = b.theta_th;
        a.xi0.as_mut()[k] = r.xi0;
        a.broken.as_mut()[k] = 0;
        a.energy.as_mut()[k] = 0.0;
        self.len += 1;
        self.live += 1;
        self.generation += 1;
        Ok(id)
    }

    /// Particle pair of the beam at position `k`.
    pub fn ends(&self, k: usize) -> (u32, u32) {
        (self.arena.i.as_ref()[k], self.arena.j.as_ref()[k])
    }

    /// Stable id of the beam at position `k`.
    pub fn id(&self, k: usize) -> u32 {
        self.arena.id.as_ref()[k]
    }

    /// Whether the beam at position `k` is broken.
    pub fn is_broken(&self, k: usize) -> bool {
        self.arena.broken.as_ref()[k] != 0
    }

    /// Rest length of the beam at position `k` \[m\].
    pub fn rest_length(&self, k: usize) -> f64 {
        self.arena.l0.as_ref()[k]
    }

    /// Thresholds (eps_th \[-\], theta_th \[rad\]) of the beam at position `k`.
    pub fn thresholds(&self, k: usize) -> (f64, f64) {
        (self.arena.eps_th.as_ref()[k], self.arena.theta_th.as_ref()[k])
    }

    /// Sets the thresholds of the beam at position `k`.
    pub fn set_thresholds(&mut self, k: usize, eps_th: f64, theta_th: f64) -> Result<(), KernelError> {
        for (name, v) in [("beam.eps_th", eps_th), ("beam.theta_th", theta_th)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KernelError::BadParameter { name, value: v });
            }
        }
        self.arena.eps_th.as_mut()[k] = eps_th;
        self.arena.theta_th.as_mut()[k] = theta_th;
        Ok(())
    }

    /// Breaks the beam at position `k` from outside the step (e.g. when a
    /// specimen is trimmed); it leaves the force loop at the next compaction.
    pub fn break_beam(&mut self, k: usize) {
        if k < self.live && self.arena.broken.as_ref()[k] == 0 {
            self.arena.broken.as_mut()[k] = 1;
            self.pending += 1;
            self.broken_total += 1;
        }
    }

    /// Records beam `k` as broken in the step (it is in the live range).
    pub(crate) fn mark_broken(&mut self, k: usize) {
        self.break_beam(k);
    }

    /// Moves broken beams out of the live range, keeping the order of the
    /// others. Runs when enough beams wait for it (amortised O(1) per break)
    /// or when `force` is set.
    pub fn compact(&mut self, force: bool) {
        if self.pending == 0 || !(force || self.pending * 64 >= self.live + 1024) {
            return;
        }
        let mut w = 0;
        for k in 0..self.live {
            if self.arena.broken.as_ref()[k] == 0 {
                if k != w {
                    self.arena.swap(k, w);
                }
                w += 1;
            }
        }
        self.live = w;
        self.pending = 0;
        self.generation += 1;
    }
}
