//! The whole persistent state of a run: the sets, the contacts' springs,
//! the clock and the energy ledger. A checkpoint is exactly this, in the encoding of [`State::encode`]
//! (the byte primitives are [`crate::codec`]'s).

use crate::codec::{Codec, DecodeError, Fnv1a, Sink, Source};
use crate::energy::EnergyLedger;
use crate::sets::{BeamArena, BeamSet, ContactHistory, HistoryArena, ParticleArena, ParticleSet};
use crate::storage::Storage;

/// Step counter and simulated time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    /// Steps taken.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
}

/// Particles, beams, contact springs, clock and energy ledger.
pub struct State<S: Storage> {
    /// The particles.
    pub particles: ParticleSet<S>,
    /// The beams.
    pub beams: BeamSet<S>,
    /// The tangential springs of the particle-particle contacts, which the
    /// Cundall-Strack law needs (`None`: no arena for them; a step under that
    /// law then fails with [`crate::KernelError::CapacityExceeded`] once a
    /// pair touches).
    pub history: Option<ContactHistory<S>>,
    /// Step counter and time.
    pub clock: Clock,
    /// Energy terms after the last step.
    pub energy: EnergyLedger,
}

impl<S: Storage> State<S> {
    /// A state at t = 0 without an arena for contact springs (enough for
    /// the history-free tangential law).
    pub fn new(particles: ParticleSet<S>, beams: BeamSet<S>) -> Self {
        Self { particles, beams, history: None, clock: Clock::default(), energy: EnergyLedger::default() }
    }

    /// A state at t = 0 with an (empty) arena for the contacts' springs.
    pub fn with_history(particles: ParticleSet<S>, beams: BeamSet<S>, history: ContactHistory<S>) -> Self {
        Self { history: Some(history), ..Self::new(particles, beams) }
    }

    /// A 64-bit FNV-1a hash of the complete dynamic state: all six Nordsieck
    /// vectors of positions \[m\] and quaternions, the beams' order (ids)
    /// and broken flags, the contacts' springs \[m\] where there are any
    /// (a history-free run hashes as before they existed), the step counter
    /// and the time \[s\]. Equal hashes
    /// mean bit-identical runs; the host, the C ABI and the WASM build all
    /// report this one.
    pub fn hash(&self) -> u64 {
        let mut h = Fnv1a::default();
        let p = self.particles.arena();
        let n = self.particles.len();
        for k in 0..6 {
            for v in &p.x[k].as_ref()[..n] {
                h.f64s(v.as_slice());
            }
            for q in &p.q[k].as_ref()[..n] {
                h.f64s(q.coords.as_slice());
            }
        }
        let b = self.beams.arena();
        let (ids, broken) = (b.id.as_ref(), b.broken.as_ref());
        for k in 0..self.beams.len() {
            h.bytes(&ids[k].to_le_bytes());
            h.bytes(&[broken[k]]);
        }
        for (i, s) in p.plate_spring.as_ref()[..n].iter().enumerate() {
            if *s != crate::math::Vec3::zeros() {
                h.bytes(&(i as u64).to_le_bytes());
                h.f64s(s.as_slice());
            }
        }
        if let Some(hist) = &self.history {
            let a = hist.arena();
            for k in 0..hist.len() {
                h.bytes(&a.i.as_ref()[k].to_le_bytes());
                h.bytes(&a.j.as_ref()[k].to_le_bytes());
                h.f64s(a.spring.as_ref()[k].as_slice());
            }
        }
        h.bytes(&self.clock.step.to_le_bytes());
        h.f64s(&[self.clock.time]);
        h.finish()
    }
}

impl Codec for Clock {
    const LAYOUT: u64 = crate::codec::layout("Clock step time", &[]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.step.encode(w);
        self.time.encode(w);
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        Ok(Self { step: Codec::decode(r)?, time: Codec::decode(r)? })
    }
}

/// The sizes of an encoded [`State`], encoded before its columns so that a
/// decoder can allocate the arenas first.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateHeader {
    /// Particles in the set.
    pub particles: usize,
    /// Capacity of the particle arena.
    pub particle_capacity: usize,
    /// Beams in the set, broken ones included.
    pub beams: usize,
    /// Beams in the force loop.
    pub live_beams: usize,
    /// Capacity of the beam arena.
    pub beam_capacity: usize,
    /// Springs in the contact history.
    pub springs: usize,
    /// Capacity of the contact history (`None`: the state has none).
    pub spring_capacity: Option<usize>,
    /// The time step the Nordsieck vectors are scaled with \[s\].
    pub dt: f64,
    /// Whether the Gear derivatives match the forces.
    pub primed: bool,
}

impl StateHeader {
    /// Reads a header; lengths above their capacities are refused.
    pub fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        let h = Self {
            particles: length(r)?,
            particle_capacity: length(r)?,
            beams: length(r)?,
            live_beams: length(r)?,
            beam_capacity: length(r)?,
            springs: length(r)?,
            spring_capacity: match u8::decode(r)? {
                0 => None,
                1 => Some(length(r)?),
                tag => return Err(DecodeError::BadTag { what: "contact history", tag }),
            },
            dt: Codec::decode(r)?,
            primed: Codec::decode(r)?,
        };
        if h.springs > h.spring_capacity.unwrap_or(0) {
            return Err(DecodeError::Inconsistent("more springs than the capacity"));
        }
        if h.particles > h.particle_capacity {
            return Err(DecodeError::Inconsistent("more particles than the capacity"));
        }
        if h.beams > h.beam_capacity || h.live_beams > h.beams {
            return Err(DecodeError::Inconsistent("more beams than the capacity"));
        }
        Ok(h)
    }

    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        for v in [self.particles, self.particle_capacity, self.beams, self.live_beams, self.beam_capacity, self.springs]
        {
            (v as u64).encode(w);
        }
        match self.spring_capacity {
            None => 0u8.encode(w),
            Some(c) => (1u8, c as u64).encode(w),
        }
        self.dt.encode(w);
        self.primed.encode(w);
    }
}

/// A `u64` length (saturated where `usize` is narrower).
fn length(r: &mut Source<'_>) -> Result<usize, DecodeError> {
    u64::decode(r).map(|v| usize::try_from(v).unwrap_or(usize::MAX))
}

impl<S: Storage> State<S> {
    /// The sizes [`State::decode`] needs.
    pub fn header(&self) -> StateHeader {
        let (p, b) = (&self.particles, &self.beams);
        StateHeader {
            particles: p.len(),
            particle_capacity: p.capacity(),
            beams: b.len(),
            live_beams: b.live(),
            beam_capacity: b.capacity(),
            springs: self.history.as_ref().map_or(0, ContactHistory::len),
            spring_capacity: self.history.as_ref().map(ContactHistory::capacity),
            dt: p.dt(),
            primed: p.is_primed(),
        }
    }

    /// Writes the header, the arenas' columns up to their lengths (the
    /// contact history's after the beams'), the clock and the ledger.
    pub fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        let h = self.header();
        h.encode(w);
        self.particles.arena().encode(h.particles, w);
        self.beams.arena().encode(h.beams, w);
        if let Some(hist) = &self.history {
            hist.arena().encode(h.springs, w);
        }
        self.clock.encode(w);
        self.energy.encode(w);
    }

    /// The state after `header` (read with [`StateHeader::decode`]), into
    /// arenas of the header's capacities (`history` where the header has a
    /// `spring_capacity`).
    pub fn decode(
        header: StateHeader,
        mut particles: ParticleArena<S>,
        mut beams: BeamArena<S>,
        history: Option<HistoryArena<S>>,
        r: &mut Source<'_>,
    ) -> Result<Self, DecodeError> {
        let h = header;
        particles.decode(h.particles, r)?;
        beams.decode(h.beams, r)?;
        let history = match (h.spring_capacity, history) {
            (None, _) => None,
            (Some(_), None) => return Err(DecodeError::Inconsistent("a contact history without an arena")),
            (Some(_), Some(mut a)) => {
                a.decode(h.springs, r)?;
                Some(ContactHistory::from_raw(a, h.springs).map_err(DecodeError::Kernel)?)
            }
        };
        let (i, j, id) = (beams.i.as_ref(), beams.j.as_ref(), beams.id.as_ref());
        let n = h.particles;
        if (0..h.beams).any(|k| i[k] as usize >= n || j[k] as usize >= n || id[k] as usize >= h.beams) {
            return Err(DecodeError::Inconsistent("a beam refers to a missing particle or id"));
        }
        let particles = ParticleSet::from_raw(particles, h.particles, h.dt, h.primed).map_err(DecodeError::Kernel)?;
        let beams = BeamSet::from_raw(beams, h.beams, h.live_beams).map_err(DecodeError::Kernel)?;
        let mut state = State::new(particles, beams);
        state.history = history;
        state.clock = Codec::decode(r)?;
        state.energy = Codec::decode(r)?;
        Ok(state)
    }
}
