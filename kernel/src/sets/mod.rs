//! The persistent state of a simulation, as sets over caller-provided arenas
//! (structure of arrays): [`ParticleSet`] and [`BeamSet`]. A checkpoint is
//! these sets plus the [`crate::State`]'s clock and energy ledger.

mod beams;
mod particles;

pub use beams::{BeamArena, BeamInit, BeamReference, BeamSet};
pub use particles::{ParticleArena, ParticleInit, ParticleSet};

use crate::KernelError;

/// Checks that a buffer has the arena's length.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), KernelError> {
    if expected == found { Ok(()) } else { Err(KernelError::ArenaMismatch { what, expected, found }) }
}
