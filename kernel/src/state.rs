//! The whole persistent state of a run: the sets, the clock and the energy
//! ledger. A checkpoint is exactly this, in the encoding of [`State::encode`]
//! (the byte primitives are [`crate::codec`]'s).

use crate::codec::{Codec, DecodeError, Fnv1a, Sink, Source};
use crate::energy::EnergyLedger;
use crate::sets::{BeamArena, BeamSet, ParticleArena, ParticleSet};
use crate::storage::Storage;

/// Step counter and simulated time.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Clock {
    /// Steps taken.
    pub step: u64,
    /// Simulated time \[s\].
    pub time: f64,
}

/// Particles, beams, clock and energy ledger.
pub struct State<S: Storage> {
    /// The particles.
    pub particles: ParticleSet<S>,
    /// The beams.
    pub beams: BeamSet<S>,
    /// Step counter and time.
    pub clock: Clock,
    /// Energy terms after the last step.
    pub energy: EnergyLedger,
}

impl<S: Storage> State<S> {
    /// A state at t = 0.
    pub fn new(particles: ParticleSet<S>, beams: BeamSet<S>) -> Self {
        Self { particles, beams, clock: Clock::default(), energy: EnergyLedger::default() }
    }

    /// A 64-bit FNV-1a hash of the complete dynamic state: all six Nordsieck
    /// vectors of positions \[m\] and quaternions, the beams' order (ids)
    /// and broken flags, the step counter and the time \[s\]. Equal hashes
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
        h.bytes(&self.clock.step.to_le_bytes());
        h.f64s(&[self.clock.time]);
        h.finish()
    }
}

impl Codec for Clock {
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
            dt: Codec::decode(r)?,
            primed: Codec::decode(r)?,
        };
        if h.particles > h.particle_capacity {
            return Err(DecodeError::Inconsistent("more particles than the capacity"));
        }
        if h.beams > h.beam_capacity || h.live_beams > h.beams {
            return Err(DecodeError::Inconsistent("more beams than the capacity"));
        }
        Ok(h)
    }

    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        for v in [self.particles, self.particle_capacity, self.beams, self.live_beams, self.beam_capacity] {
            (v as u64).encode(w);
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
            dt: p.dt(),
            primed: p.is_primed(),
        }
    }

    /// Writes the header, the arenas' columns up to their lengths, the clock
    /// and the ledger.
    pub fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        let h = self.header();
        h.encode(w);
        self.particles.arena().encode(h.particles, w);
        self.beams.arena().encode(h.beams, w);
        self.clock.encode(w);
        self.energy.encode(w);
    }

    /// The state after `header` (read with [`StateHeader::decode`]), into
    /// arenas of the header's capacities.
    pub fn decode(
        header: StateHeader,
        mut particles: ParticleArena<S>,
        mut beams: BeamArena<S>,
        r: &mut Source<'_>,
    ) -> Result<Self, DecodeError> {
        let h = header;
        particles.decode(h.particles, r)?;
        beams.decode(h.beams, r)?;
        let (i, j, id) = (beams.i.as_ref(), beams.j.as_ref(), beams.id.as_ref());
        let n = h.particles;
        if (0..h.beams).any(|k| i[k] as usize >= n || j[k] as usize >= n || id[k] as usize >= h.beams) {
            return Err(DecodeError::Inconsistent("a beam refers to a missing particle or id"));
        }
        let particles = ParticleSet::from_raw(particles, h.particles, h.dt, h.primed).map_err(DecodeError::Kernel)?;
        let beams = BeamSet::from_raw(beams, h.beams, h.live_beams).map_err(DecodeError::Kernel)?;
        let mut state = State::new(particles, beams);
        state.clock = Codec::decode(r)?;
        state.energy = Codec::decode(r)?;
        Ok(state)
    }
}
