//! The tangential springs of the particle-particle contacts under the
//! Cundall-Strack law ([`crate::params::Tangential::Spring`]): one entry per
//! touching pair (i < j) whose spring is not zero, in the canonical order of
//! the contact list (by i, then j), so a step finds each contact's spring by
//! a merge and writes the new ones back in one pass. A contact that ends
//! drops its entry: the next touch starts from an unloaded spring.

use crate::error::KernelError;
use crate::math::Vec3;
use crate::storage::{Allocate, Storage};

arena! {
    /// The buffers of a [`ContactHistory`], all of one length (the capacity).
    pub struct HistoryArena("contact history") {
        /// First particle of the pair.
        i: u32 = 0,
        /// Second particle of the pair (j > i).
        j: u32 = 0,
        /// The spring s, the tangential displacement of j's contact point
        /// relative to i's since the pair touched, in the tangent plane \[m\].
        spring: Vec3 = Vec3::zeros(),
        /// The spring's energy k_t |s|^2/2 after the last step \[J\].
        energy: f64 = 0.0,
    }
}

/// The first entry of the sorted pairs `(a[k], b[k])` not before (i, j).
pub(crate) fn lower_bound(a: &[u32], b: &[u32], i: u32, j: u32) -> usize {
    let (mut lo, mut hi) = (0, a.len());
    while lo < hi {
        let mid = (lo + hi) / 2;
        if (a[mid], b[mid]) < (i, j) {
            lo = mid + 1;
        } else {
            hi = mid;
        }
    }
    lo
}

/// The contacts' tangential springs, over a fixed-capacity arena.
pub struct ContactHistory<S: Storage> {
    pub(crate) arena: HistoryArena<S>,
    len: usize,
}

impl<S: Allocate> ContactHistory<S> {
    /// An empty history with room for `capacity` springs (at most the
    /// stepper's contacts: [`crate::Capacity::contacts`]).
    pub fn allocate(capacity: usize) -> Self {
        Self { arena: HistoryArena::allocate(capacity), len: 0 }
    }
}

impl<S: Storage> ContactHistory<S> {
    /// An empty history over `arena`.
    pub fn new(arena: HistoryArena<S>) -> Result<Self, KernelError> {
        arena.check()?;
        Ok(Self { arena, len: 0 })
    }

    /// Restores a history whose first `len` entries were saved (a
    /// checkpoint); the order and the pairs are checked.
    pub fn from_raw(arena: HistoryArena<S>, len: usize) -> Result<Self, KernelError> {
        let mut h = Self::new(arena)?;
        if len > h.capacity() {
            return Err(KernelError::CapacityExceeded { what: "contact history", capacity: h.capacity() });
        }
        let (i, j) = (h.arena.i.as_ref(), h.arena.j.as_ref());
        for k in 0..len {
            let sorted = k == 0 || (i[k - 1], j[k - 1]) < (i[k], j[k]);
            if i[k] >= j[k] || !sorted {
                return Err(KernelError::BadIndex { what: "contact history", index: k });
            }
        }
        h.len = len;
        Ok(h)
    }

    /// The arena (for checkpoints); entries `len..` are unused.
    pub fn arena(&self) -> &HistoryArena<S> {
        &self.arena
    }

    /// Springs held.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Whether no spring is held.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Capacity of the arena.
    pub fn capacity(&self) -> usize {
        self.arena.capacity()
    }

    /// The energy \[J\] of the springs of pairs that are not among the
    /// contacts `(i[c], j[c])` (canonical order): what ends with them.
    pub(crate) fn left_behind(&self, i: &[u32], j: &[u32]) -> f64 {
        let a = &self.arena;
        let (hi, hj, he) = (a.i.as_ref(), a.j.as_ref(), a.energy.as_ref());
        let (mut c, mut lost) = (0, 0.0);
        for k in 0..self.len {
            while c < i.len() && (i[c], j[c]) < (hi[k], hj[k]) {
                c += 1;
            }
            if !(c < i.len() && (i[c], j[c]) == (hi[k], hj[k])) {
                lost += he[k];
            }
        }
        lost
    }

    /// Replaces the springs by the non-zero ones of `springs` (with their
    /// `energies`), the springs of the contacts `(i[c], j[c])` in canonical
    /// order.
    pub(crate) fn replace(
        &mut self,
        i: &[u32],
        j: &[u32],
        springs: &[Vec3],
        energies: &[f64],
    ) -> Result<(), KernelError> {
        let cap = self.capacity();
        let a = &mut self.arena;
        let mut n = 0;
        for c in 0..springs.len() {
            if springs[c] == Vec3::zeros() {
                continue;
            }
            if n == cap {
                self.len = 0;
                return Err(KernelError::CapacityExceeded { what: "contact history", capacity: cap });
            }
            a.i.as_mut()[n] = i[c];
            a.j.as_mut()[n] = j[c];
            a.spring.as_mut()[n] = springs[c];
            a.energy.as_mut()[n] = energies[c];
            n += 1;
        }
        self.len = n;
        Ok(())
    }
}
