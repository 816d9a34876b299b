//! The persistent state of a simulation, as sets over caller-provided arenas
//! (structure of arrays): [`ParticleSet`], [`BeamSet`] and the tangential
//! springs of the contacts, [`ContactHistory`]. A checkpoint is
//! these sets plus the [`crate::State`]'s clock and energy ledger.

use crate::codec::{Codec, DecodeError, Sink, Source};
use crate::error::KernelError;

/// Writes the entries of one column.
pub(crate) fn encode_column<T: Codec, W: Sink + ?Sized>(src: &[T], w: &mut W) {
    src.iter().for_each(|v| v.encode(w));
}

/// Reads `n` entries into the front of one column.
pub(crate) fn decode_column<T: Codec>(dst: &mut [T], n: usize, r: &mut Source<'_>) -> Result<(), DecodeError> {
    let dst = dst.get_mut(..n).ok_or(DecodeError::Inconsistent("an arena smaller than the data"))?;
    for v in dst {
        *v = T::decode(r)?;
    }
    Ok(())
}

/// One column's code, by its kind: a buffer `T` or an array of `K` buffers
/// (`[T; K]`, the Gear derivatives).
macro_rules! column {
    (@ty $S:ident, [$t:ty; $k:literal]) => { [$S::Buf<$t>; $k] };
    (@ty $S:ident, $t:ty) => { $S::Buf<$t> };
    (@alloc $S:ident, $cap:ident, [$t:ty; $k:literal], $init:expr) => {
        core::array::from_fn(|k| $S::filled($cap, ($init)(k)))
    };
    (@alloc $S:ident, $cap:ident, $t:ty, $init:expr) => { $S::filled($cap, $init) };
    (@check $c:expr, [$t:ty; $k:literal], $n:expr, $what:expr) => {
        $c.iter().try_for_each(|b| $crate::sets::check_len($what, $n, b.as_ref().len()))
    };
    (@check $c:expr, $t:ty, $n:expr, $what:expr) => { $crate::sets::check_len($what, $n, $c.as_ref().len()) };
    (@swap $c:expr, [$t:ty; $k:literal], $a:expr, $b:expr) => { $c.iter_mut().for_each(|b| b.as_mut().swap($a, $b)) };
    (@swap $c:expr, $t:ty, $a:expr, $b:expr) => { $c.as_mut().swap($a, $b) };
    (@encode $c:expr, [$t:ty; $k:literal], $n:expr, $w:expr) => {
        $c.iter().for_each(|b| $crate::sets::encode_column(&b.as_ref()[..$n], $w))
    };
    (@encode $c:expr, $t:ty, $n:expr, $w:expr) => { $crate::sets::encode_column(&$c.as_ref()[..$n], $w) };
    (@decode $c:expr, [$t:ty; $k:literal], $n:expr, $r:expr) => {
        $c.iter_mut().try_for_each(|b| $crate::sets::decode_column(b.as_mut(), $n, $r))
    };
    (@decode $c:expr, $t:ty, $n:expr, $r:expr) => { $crate::sets::decode_column($c.as_mut(), $n, $r) };
    (@len $c:expr, [$t:ty; $k:literal]) => { $c[0].as_ref().len() };
    (@len $c:expr, $t:ty) => { $c.as_ref().len() };
}

/// Declares an arena once: the struct of its columns (each `name: kind =
/// initial value`, an array kind taking `|k| value`), and from the same
/// list `allocate`, the capacity (the first column's length) and the
/// length check, `swap` and the codec (columns in declaration order, each up
/// to the set's length).
macro_rules! arena {
    (
        $(#[$meta:meta])*
        pub struct $name:ident($label:literal) {
            $( $(#[$fmeta:meta])* $field:ident : $kind:tt = $init:expr ),+ $(,)?
        }
    ) => {
        $(#[$meta])*
        pub struct $name<S: Storage> {
            $( $(#[$fmeta])* pub $field: column!(@ty S, $kind), )+
        }

        impl<S: Allocate> $name<S> {
            /// Buffers for `capacity` entries.
            #[allow(clippy::redundant_closure_call)]
            pub fn allocate(capacity: usize) -> Self {
                Self { $( $field: column!(@alloc S, capacity, $kind, $init), )+ }
            }
        }

        impl<S: Storage> $name<S> {
            /// Entries of the first column: the arena's capacity.
            fn capacity(&self) -> usize {
                [$( column!(@len self.$field, $kind) ),+][0]
            }

            /// Checks that every column has `n` entries.
            fn check_columns(&self, n: usize) -> Result<(), KernelError> {
                $( column!(@check self.$field, $kind, n, concat!($label, ".", stringify!($field)))?; )+
                Ok(())
            }

            /// Checks that every column has the capacity's entries; returns it.
            fn check(&self) -> Result<usize, KernelError> {
                let n = self.capacity();
                self.check_columns(n)?;
                Ok(n)
            }

            /// Swaps entries `a` and `b` in every column.
            #[allow(dead_code)]
            fn swap(&mut self, a: usize, b: usize) {
                $( column!(@swap self.$field, $kind, a, b); )+
            }

            /// Writes the first `n` entries (at most the capacity) of every column.
            pub(crate) fn encode<W: $crate::codec::Sink + ?Sized>(&self, n: usize, w: &mut W) {
                $( column!(@encode self.$field, $kind, n, w); )+
            }

            /// Reads the first `n` entries of every column.
            pub(crate) fn decode(
                &mut self,
                n: usize,
                r: &mut $crate::codec::Source<'_>,
            ) -> Result<(), $crate::codec::DecodeError> {
                $( column!(@decode self.$field, $kind, n, r)?; )+
                Ok(())
            }
        }
    };
}

/// Checks that a buffer has the arena's length.
pub(crate) fn check_len(what: &'static str, expected: usize, found: usize) -> Result<(), KernelError> {
    if expected == found { Ok(()) } else { Err(KernelError::ArenaMismatch { what, expected, found }) }
}

mod beams;
mod history;
mod particles;

pub use beams::{BeamArena, BeamInit, BeamReference, BeamSet};
pub(crate) use history::lower_bound;
pub use history::{ContactHistory, HistoryArena};
pub use particles::{ParticleArena, ParticleInit, ParticleSet};
