use crate::error::KernelError;
use crate::math::{Quat, Vec3, normalized};
use crate::storage::{Allocate, Storage};

arena! {
    /// The buffers of a [`ParticleSet`], all of one length (the capacity).
    ///
    /// `x\[k\]\[i\]` is particle i's scaled Nordsieck vector of position,
    /// dt^k/k! d^k x/dt^k \[m\]; `q\[k\]\[i\]` the same for its orientation quaternion
    /// (docs/model.md, "Integrator"). Both are kept in the scaling of the set's `dt`.
    pub struct ParticleArena("particles") {
        /// Scaled position derivatives r_0..r_5 \[m\].
        x: [Vec3; 6] = |_| Vec3::zeros(),
        /// Scaled quaternion derivatives q_0..q_5 \[-\].
        q: [Quat; 6] = |k| if k == 0 { Quat::identity() } else { Quat::new(0.0, 0.0, 0.0, 0.0) },
        /// Radius R \[m\].
        radius: f64 = 0.0,
        /// Mass m \[kg\].
        mass: f64 = 0.0,
        /// Moment of inertia I_p \[kg m^2\] (isotropic spheres).
        inertia: f64 = 0.0,
        /// Motion group (0 free, 1.. prescribed, see [`crate::params::GroupMotion`]).
        group: u8 = 0,
        /// Tangential spring of the contact with the plate \[m\] (the
        /// Cundall-Strack law of [`crate::params::Tangential`]; zero off the plate).
        plate_spring: Vec3 = Vec3::zeros(),
        /// That spring's energy after the last step \[J\].
        plate_spring_energy: f64 = 0.0,
    }
}

/// One particle to add to a set.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ParticleInit {
    /// Centre position \[m\].
    pub position: Vec3,
    /// Velocity \[m/s\].
    pub velocity: Vec3,
    /// Orientation (normalised on insertion).
    pub orientation: Quat,
    /// Angular velocity in the lab frame \[rad/s\].
    pub angular_velocity: Vec3,
    /// Radius \[m\].
    pub radius: f64,
    /// Mass \[kg\].
    pub mass: f64,
    /// Moment of inertia \[kg m^2\].
    pub inertia: f64,
    /// Motion group.
    pub group: u8,
}

impl ParticleInit {
    /// A resting solid sphere of radius `radius` \[m\] and density `density`
    /// \[kg/m^3\] at `position` \[m\]: m = 4/3 pi R^3 rho, I_p = 2/5 m R^2.
    pub fn sphere(position: Vec3, radius: f64, density: f64) -> Self {
        let mass = 4.0 / 3.0 * core::f64::consts::PI * radius * radius * radius * density;
        Self {
            position,
            velocity: Vec3::zeros(),
            orientation: Quat::identity(),
            angular_velocity: Vec3::zeros(),
            radius,
            mass,
            inertia: 0.4 * mass * radius * radius,
            group: 0,
        }
    }
}

/// The particles: positions, orientations and their Gear-6 derivatives,
/// radius, mass, inertia and motion group, over a fixed-capacity arena.
pub struct ParticleSet<S: Storage> {
    pub(crate) arena: ParticleArena<S>,
    len: usize,
    dt: f64,
    /// False after any outside change of the state: the next step first
    /// re-derives the higher Gear derivatives from the forces.
    pub(crate) primed: bool,
}

fn finite3(v: &Vec3) -> bool {
    v.x.is_finite() && v.y.is_finite() && v.z.is_finite()
}

impl<S: Storage> ParticleSet<S> {
    /// An empty set over `arena`, for time step `dt` \[s\].
    pub fn new(arena: ParticleArena<S>, dt: f64) -> Result<Self, KernelError> {
        arena.check()?;
        if !(dt.is_finite() && dt > 0.0) {
            return Err(KernelError::BadParameter { name: "dt", value: dt });
        }
        Ok(Self { arena, len: 0, dt, primed: false })
    }

    /// Restores a set from an arena whose first `len` entries hold a state in
    /// the scaling of `dt` (a checkpoint), `primed` as saved.
    pub fn from_raw(arena: ParticleArena<S>, len: usize, dt: f64, primed: bool) -> Result<Self, KernelError> {
        let cap = arena.check()?;
        if len > cap {
            return Err(KernelError::CapacityExceeded { what: "particles", capacity: cap });
        }
        let mut s = Self::new(arena, dt)?;
        s.len = len;
        s.primed = primed;
        Ok(s)
    }

    /// The arena (for checkpoints); entries `len..` are unused.
    pub fn arena(&self) -> &ParticleArena<S> {
        &self.arena
    }

    /// Whether the Gear derivatives are consistent with the forces (a step
    /// primes them when not).
    pub fn is_primed(&self) -> bool {
        self.primed
    }

    /// Number of particles.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Capacity of the arena.
    pub fn capacity(&self) -> usize {
        self.arena.capacity()
    }

    /// The time step the Nordsieck vectors are scaled with \[s\].
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Adds a particle; returns its index.
    pub fn push(&mut self, p: ParticleInit) -> Result<usize, KernelError> {
        let cap = self.capacity();
        if self.len == cap {
            return Err(KernelError::CapacityExceeded { what: "particles", capacity: cap });
        }
        let ok = finite3(&p.position) && finite3(&p.velocity) && finite3(&p.angular_velocity);
        if !ok {
            return Err(KernelError::BadParameter { name: "particle state", value: f64::NAN });
        }
        for (name, v) in [("particle.radius", p.radius), ("particle.mass", p.mass), ("particle.inertia", p.inertia)] {
            if !(v.is_finite() && v > 0.0) {
                return Err(KernelError::BadParameter { name, value: v });
            }
        }
        if p.group as usize >= crate::params::GROUPS {
            return Err(KernelError::BadParameter { name: "particle.group", value: p.group as f64 });
        }
        let i = self.len;
        self.len += 1;
        let a = &mut self.arena;
        a.radius.as_mut()[i] = p.radius;
        a.mass.as_mut()[i] = p.mass;
        a.inertia.as_mut()[i] = p.inertia;
        a.group.as_mut()[i] = p.group;
        a.plate_spring.as_mut()[i] = Vec3::zeros();
        a.plate_spring_energy.as_mut()[i] = 0.0;
        a.q[0].as_mut()[i] = normalized(&p.orientation);
        self.set_position(i, p.position);
        self.set_velocity(i, p.velocity);
        self.set_angular_velocity(i, p.angular_velocity);
        Ok(i)
    }

    /// Centre position \[m\].
    pub fn position(&self, i: usize) -> Vec3 {
        self.arena.x[0].as_ref()[i]
    }

    /// Velocity \[m/s\].
    pub fn velocity(&self, i: usize) -> Vec3 {
        self.arena.x[1].as_ref()[i] / self.dt
    }

    /// Unit orientation quaternion.
    pub fn orientation(&self, i: usize) -> Quat {
        normalized(&self.arena.q[0].as_ref()[i])
    }

    /// Angular velocity in the lab frame, omega = 2 vec(q_dot q*) \[rad/s\].
    pub fn angular_velocity(&self, i: usize) -> Vec3 {
        let q = self.orientation(i);
        let qd = self.arena.q[1].as_ref()[i] / self.dt;
        2.0 * (qd * q.conjugate()).imag()
    }

    /// Radius \[m\].
    pub fn radius(&self, i: usize) -> f64 {
        self.arena.radius.as_ref()[i]
    }

    /// Mass \[kg\].
    pub fn mass(&self, i: usize) -> f64 {
        self.arena.mass.as_ref()[i]
    }

    /// Moment of inertia \[kg m^2\].
    pub fn inertia(&self, i: usize) -> f64 {
        self.arena.inertia.as_ref()[i]
    }

    /// Motion group.
    pub fn group(&self, i: usize) -> u8 {
        self.arena.group.as_ref()[i]
    }

    /// All positions, `len` of them \[m\].
    pub fn positions(&self) -> &[Vec3] {
        &self.arena.x[0].as_ref()[..self.len]
    }

    /// All radii \[m\].
    pub fn radii(&self) -> &[f64] {
        &self.arena.radius.as_ref()[..self.len]
    }

    /// All masses \[kg\].
    pub fn masses(&self) -> &[f64] {
        &self.arena.mass.as_ref()[..self.len]
    }

    /// Moves particle i to `x` \[m\] (the next step re-primes).
    pub fn set_position(&mut self, i: usize, x: Vec3) {
        self.arena.x[0].as_mut()[i] = x;
        self.invalidate(i);
    }

    /// Sets particle i's velocity \[m/s\] (the next step re-primes).
    pub fn set_velocity(&mut self, i: usize, v: Vec3) {
        self.arena.x[1].as_mut()[i] = v * self.dt;
        self.invalidate(i);
    }

    /// Sets particle i's orientation (normalised).
    pub fn set_orientation(&mut self, i: usize, q: Quat) {
        let w = self.angular_velocity(i);
        self.arena.q[0].as_mut()[i] = normalized(&q);
        self.set_angular_velocity(i, w);
    }

    /// Sets particle i's lab-frame angular velocity \[rad/s\]:
    /// q_dot = 1/2 (0, omega) q.
    pub fn set_angular_velocity(&mut self, i: usize, w: Vec3) {
        let q = self.orientation(i);
        self.arena.q[1].as_mut()[i] = Quat::from_imag(w) * q * (0.5 * self.dt);
        self.invalidate(i);
    }

    /// Sets particle i's motion group.
    pub fn set_group(&mut self, i: usize, g: u8) -> Result<(), KernelError> {
        if g as usize >= crate::params::GROUPS {
            return Err(KernelError::BadParameter { name: "particle.group", value: g as f64 });
        }
        self.arena.group.as_mut()[i] = g;
        self.primed = false;
        Ok(())
    }

    /// Changes the time step to `dt` \[s\], rescaling the Nordsieck vectors.
    pub fn set_dt(&mut self, dt: f64) -> Result<(), KernelError> {
        if !(dt.is_finite() && dt > 0.0) {
            return Err(KernelError::BadParameter { name: "dt", value: dt });
        }
        let r = dt / self.dt;
        let mut f = 1.0;
        for k in 1..6 {
            f *= r;
            for v in &mut self.arena.x[k].as_mut()[..self.len] {
                *v *= f;
            }
            for v in &mut self.arena.q[k].as_mut()[..self.len] {
                *v *= f;
            }
        }
        self.dt = dt;
        Ok(())
    }

    /// Drops the higher derivatives of particle i (they no longer match).
    fn invalidate(&mut self, i: usize) {
        for k in 2..6 {
            self.arena.x[k].as_mut()[i] = Vec3::zeros();
            self.arena.q[k].as_mut()[i] = Quat::new(0.0, 0.0, 0.0, 0.0);
        }
        self.primed = false;
    }

    /// Total mass \[kg\].
    pub fn total_mass(&self) -> f64 {
        self.masses().iter().sum()
    }
}
