//! The one binary encoding of the kernel's persistent data: the [`State`]
//! (both arenas, the clock, the energy ledger) and the [`Model`], for
//! checkpoints and for any runtime that links the kernel.
//!
//! Fixed-width little-endian fields (`f64` as its IEEE bits, so a decoded
//! state continues bit-identically), lengths as `u64`, enums as one tag
//! byte. The field lists are not repeated here: each arena declares its
//! columns once (`sets`), and the encoders and decoders of the arenas, the
//! ledger and the parameter structs are generated from those declarations
//! (a field missing from a decoder does not compile).
//!
//! No allocation: encoding writes into a [`Sink`] (a host's `Vec<u8>`, or
//! [`SliceSink`] over a caller's buffer, sized first with [`Count`]);
//! decoding reads a [`Source`] into arenas that the caller allocates after
//! reading the [`StateHeader`], which carries the capacities. The byte
//! primitives and the codecs of the parameters are here; the [`State`]'s
//! own encoding stands beside it (`state.rs`), as each arena's beside its
//! columns (`sets`).
//!
//! [`State`]: crate::State
//! [`StateHeader`]: crate::state::StateHeader
//! [`Model`]: crate::Model

use core::fmt;

use crate::energy::EnergyLedger;
use crate::error::KernelError;
use crate::events::{BreakEvent, BreakMode};
use crate::math::{Quat, Vec3};

/// Where encoded bytes go.
pub trait Sink {
    /// Appends `bytes`.
    fn put(&mut self, bytes: &[u8]);
}

/// The 64-bit FNV-1a hash of the bytes put into it: the one hash of the
/// project (the state hash, [`crate::State::hash`]; the host's file
/// checksums and specimen cache keys).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fnv1a(u64);

impl Default for Fnv1a {
    fn default() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
}

impl Fnv1a {
    /// Adds `bytes`.
    pub fn bytes(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 ^= u64::from(b);
            self.0 = self.0.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }

    /// Adds each value's IEEE-754 bits, little-endian.
    pub fn f64s(&mut self, values: &[f64]) {
        for v in values {
            self.bytes(&v.to_bits().to_le_bytes());
        }
    }

    /// The hash so far.
    pub fn finish(&self) -> u64 {
        self.0
    }
}

impl Sink for Fnv1a {
    fn put(&mut self, bytes: &[u8]) {
        self.bytes(bytes);
    }
}

/// A sink that only counts: the size of an encoding, to allocate for it.
#[derive(Clone, Copy, Debug, Default)]
pub struct Count(pub usize);

impl Sink for Count {
    fn put(&mut self, bytes: &[u8]) {
        self.0 += bytes.len();
    }
}

/// A sink over a caller's buffer; bytes beyond its end are dropped and
/// flagged.
#[derive(Debug)]
pub struct SliceSink<'a> {
    buf: &'a mut [u8],
    written: usize,
    overflow: bool,
}

impl<'a> SliceSink<'a> {
    /// A sink writing into `buf` from its start.
    pub fn new(buf: &'a mut [u8]) -> Self {
        Self { buf, written: 0, overflow: false }
    }

    /// Bytes written, or an error if the buffer was too small.
    pub fn finish(self) -> Result<usize, KernelError> {
        if self.overflow {
            Err(KernelError::CapacityExceeded { what: "encoding buffer", capacity: self.buf.len() })
        } else {
            Ok(self.written)
        }
    }
}

impl Sink for SliceSink<'_> {
    fn put(&mut self, bytes: &[u8]) {
        match self.buf.get_mut(self.written..self.written + bytes.len()) {
            Some(dst) => {
                dst.copy_from_slice(bytes);
                self.written += bytes.len();
            }
            None => self.overflow = true,
        }
    }
}

/// Why bytes do not decode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DecodeError {
    /// The bytes end inside a field.
    Truncated,
    /// An enum tag that no variant has.
    BadTag {
        /// The enum.
        what: &'static str,
        /// The tag read.
        tag: u8,
    },
    /// The decoded values contradict each other (a length above its
    /// capacity, a beam of a missing particle).
    Inconsistent(&'static str),
    /// The decoded sets are refused by the kernel.
    Kernel(KernelError),
}

impl fmt::Display for DecodeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::Truncated => f.write_str("truncated data"),
            Self::BadTag { what, tag } => write!(f, "unknown {what} tag {tag}"),
            Self::Inconsistent(what) => write!(f, "inconsistent data: {what}"),
            Self::Kernel(e) => write!(f, "{e}"),
        }
    }
}

/// Reads encoded bytes front to back.
#[derive(Clone, Debug)]
pub struct Source<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> Source<'a> {
    /// A source over `bytes`, from its start.
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, at: 0 }
    }

    /// Bytes read so far.
    pub fn position(&self) -> usize {
        self.at
    }

    /// Bytes left.
    pub fn remaining(&self) -> usize {
        self.bytes.len() - self.at
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], DecodeError> {
        let end = self.at.checked_add(n).filter(|&e| e <= self.bytes.len()).ok_or(DecodeError::Truncated)?;
        let s = &self.bytes[self.at..end];
        self.at = end;
        Ok(s)
    }

    fn array<const N: usize>(&mut self) -> Result<[u8; N], DecodeError> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
}

/// A value with a fixed binary encoding.
pub trait Codec: Sized {
    /// A fingerprint of the encoding's layout: the type's field names and
    /// tags and its fields' own fingerprints, so that a file written by a
    /// build whose parameter structs had other fields is refused by name
    /// (a checkpoint stores its [`Model`](crate::Model)'s) instead of decoding shifted
    /// bytes. Computed at compile time ([`layout`]).
    const LAYOUT: u64;
    /// Writes the value.
    fn encode<W: Sink + ?Sized>(&self, w: &mut W);
    /// Reads a value.
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError>;
}

/// The FNV-1a hash of `name` and then of the little-endian `parts`: a
/// [`Codec::LAYOUT`] from a type's spelling and its fields' layouts.
pub const fn layout(name: &str, parts: &[u64]) -> u64 {
    const fn step(h: u64, byte: u8) -> u64 {
        (h ^ byte as u64).wrapping_mul(0x0000_0100_0000_01b3)
    }
    let mut h = 0xcbf2_9ce4_8422_2325;
    let bytes = name.as_bytes();
    let mut i = 0;
    while i < bytes.len() {
        h = step(h, bytes[i]);
        i += 1;
    }
    let mut k = 0;
    while k < parts.len() {
        let le = parts[k].to_le_bytes();
        let mut j = 0;
        while j < 8 {
            h = step(h, le[j]);
            j += 1;
        }
        k += 1;
    }
    h
}

macro_rules! codec_le {
    ($($t:ty),*) => {$(
        impl Codec for $t {
            const LAYOUT: u64 = layout(stringify!($t), &[]);
            fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
                w.put(&self.to_le_bytes());
            }
            fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
                Ok(<$t>::from_le_bytes(r.array()?))
            }
        }
    )*};
}
codec_le!(u8, u32, u64, f64);

impl Codec for bool {
    const LAYOUT: u64 = layout("bool", &[]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        (*self as u8).encode(w);
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        Ok(u8::decode(r)? != 0)
    }
}

impl Codec for Vec3 {
    const LAYOUT: u64 = layout("Vec3 x y z", &[]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.iter().for_each(|v| v.encode(w));
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        Ok(Vec3::new(f64::decode(r)?, f64::decode(r)?, f64::decode(r)?))
    }
}

/// In nalgebra's storage order: i, j, k, w.
impl Codec for Quat {
    const LAYOUT: u64 = layout("Quat i j k w", &[]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.coords.iter().for_each(|v| v.encode(w));
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        let (i, j, k, w) = (f64::decode(r)?, f64::decode(r)?, f64::decode(r)?, f64::decode(r)?);
        Ok(Quat::new(w, i, j, k))
    }
}

impl<T: Codec + Copy + Default, const N: usize> Codec for [T; N] {
    const LAYOUT: u64 = layout("array", &[T::LAYOUT, N as u64]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.iter().for_each(|v| v.encode(w));
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        let mut a = [T::default(); N];
        for v in &mut a {
            *v = T::decode(r)?;
        }
        Ok(a)
    }
}

/// A presence flag, then the value (the default when absent), so the
/// encoding has one length.
impl<T: Codec + Copy + Default> Codec for Option<T> {
    const LAYOUT: u64 = layout("option", &[T::LAYOUT]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.is_some().encode(w);
        self.unwrap_or_default().encode(w);
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        let some = bool::decode(r)?;
        let v = T::decode(r)?;
        Ok(some.then_some(v))
    }
}

/// The codec of a plain struct from its field names, in declaration
/// order (the decoder's struct literal fails to compile if one is left
/// out). Exported, so that a host declares its own records once too:
/// `shatter_kernel::codec_struct!(MyRecord { a, b });`. Its
/// [`Codec::LAYOUT`] knows the names only; `coded_struct!` also folds in
/// the fields' types.
#[macro_export]
macro_rules! codec_struct {
    ($t:ty { $($f:ident),+ $(,)? }) => {
        $crate::codec_struct!(@impl $t { $($f),+ } $crate::codec::layout(stringify!($t $($f)+), &[]));
    };
    (@impl $t:ty { $($f:ident),+ } $layout:expr) => {
        impl $crate::codec::Codec for $t {
            const LAYOUT: u64 = $layout;
            fn encode<W: $crate::codec::Sink + ?Sized>(&self, w: &mut W) {
                $($crate::codec::Codec::encode(&self.$f, w);)+
            }
            fn decode(r: &mut $crate::codec::Source<'_>) -> Result<Self, $crate::codec::DecodeError> {
                Ok(Self { $($f: $crate::codec::Codec::decode(r)?,)+ })
            }
        }
    };
}

/// A parameter struct and its codec from one declaration: the struct as
/// written (attributes, doc comments, `pub` fields), then
/// [`codec_struct!`] over the same fields in the same order, with a
/// [`Codec::LAYOUT`] of the field names and types. A field added to the
/// struct is in its encoding and its fingerprint without another list to
/// keep (`params.rs`).
macro_rules! coded_struct {
    (
        $(#[$meta:meta])*
        pub struct $name:ident {
            $($(#[$field_meta:meta])* pub $f:ident: $t:ty,)+
        }
    ) => {
        $(#[$meta])*
        pub struct $name {
            $($(#[$field_meta])* pub $f: $t,)+
        }
        $crate::codec_struct!(@impl $name { $($f),+ }
            $crate::codec::layout(stringify!($name $($f)+), &[$(<$t as $crate::codec::Codec>::LAYOUT),+]));
    };
}
pub(crate) use coded_struct;

/// The codec of a field-less enum: one tag byte per variant.
macro_rules! codec_tags {
    ($t:ident $what:literal { $($v:ident = $tag:literal),+ $(,)? }) => {
        impl $crate::codec::Codec for $t {
            const LAYOUT: u64 = $crate::codec::layout(stringify!($t $($v $tag)+), &[]);
            fn encode<W: $crate::codec::Sink + ?Sized>(&self, w: &mut W) {
                let tag: u8 = match self { $($t::$v => $tag,)+ };
                $crate::codec::Codec::encode(&tag, w);
            }
            fn decode(r: &mut $crate::codec::Source<'_>) -> Result<Self, $crate::codec::DecodeError> {
                match <u8 as $crate::codec::Codec>::decode(r)? {
                    $($tag => Ok($t::$v),)+
                    tag => Err($crate::codec::DecodeError::BadTag { what: $what, tag }),
                }
            }
        }
    };
}
pub(crate) use codec_tags;

codec_tags!(BreakMode "break mode" { Stretch = 1, Bend = 2, Both = 3 });
codec_struct!(BreakEvent { beam, step, time, midpoint, mode, energy });

macro_rules! codec_tuple {
    ($($n:ident),+) => {
        impl<$($n: Codec),+> Codec for ($($n,)+) {
            const LAYOUT: u64 = layout("tuple", &[$($n::LAYOUT),+]);
            #[allow(non_snake_case)]
            fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
                let ($($n,)+) = self;
                $($n.encode(w);)+
            }
            fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
                Ok(($($n::decode(r)?,)+))
            }
        }
    };
}
codec_tuple!(A, B);
codec_tuple!(A, B, C);

impl Codec for EnergyLedger {
    const LAYOUT: u64 = layout("EnergyLedger", &[<[f64; crate::energy::TERM_COUNT]>::LAYOUT]);
    fn encode<W: Sink + ?Sized>(&self, w: &mut W) {
        self.values().encode(w);
    }
    fn decode(r: &mut Source<'_>) -> Result<Self, DecodeError> {
        Ok(Self::from_values(Codec::decode(r)?))
    }
}
