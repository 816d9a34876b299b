//! The state hash of `shatter_host::simulation::state_hash`, over any
//! storage: the same bytes in the same order, so that a hash computed here
//! (natively, from C or in WASM) equals the host's for the same run.

use shatter_kernel::{State, Storage};

/// A 64-bit FNV-1a hash of the complete dynamic state: all six Nordsieck
/// vectors of positions \[m\] and quaternions, the beams' order (ids) and
/// broken flags, the step counter and the time \[s\]. Equal hashes mean
/// bit-identical runs.
pub fn state_hash<S: Storage>(state: &State<S>) -> u64 {
    let mut h = Fnv::default();
    let p = state.particles.arena();
    let n = state.particles.len();
    for k in 0..6 {
        for v in &p.x[k].as_ref()[..n] {
            h.f64s(v.as_slice());
        }
        for q in &p.q[k].as_ref()[..n] {
            h.f64s(q.coords.as_slice());
        }
    }
    let b = state.beams.arena();
    let (ids, broken) = (b.id.as_ref(), b.broken.as_ref());
    for k in 0..state.beams.len() {
        h.bytes(&ids[k].to_le_bytes());
        h.bytes(&[broken[k]]);
    }
    h.bytes(&state.clock.step.to_le_bytes());
    h.f64s(&[state.clock.time]);
    h.0
}

struct Fnv(u64);

impl Default for Fnv {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv {
    fn bytes(&mut self, b: &[u8]) {
        for &x in b {
            self.0 ^= x as u64;
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    fn f64s(&mut self, v: &[f64]) {
        for x in v {
            self.bytes(&x.to_bits().to_le_bytes());
        }
    }
}
