//! Where the arenas live: the kernel never allocates, it only borrows buffers
//! through a [`Storage`] family chosen by the caller.
//!
//! A host with an allocator implements [`Allocate`] for a `Vec`-backed family
//! (so its sets own their memory and can be checkpointed as plain data); a
//! `no_std` caller uses [`Borrowed`] over fixed arrays.

use core::marker::PhantomData;

/// A family of buffer types: `Buf<T>` is one contiguous, fixed-length array.
pub trait Storage {
    /// The buffer holding values of type `T`.
    type Buf<T: Copy + 'static>: AsRef<[T]> + AsMut<[T]>;
}

/// A storage family that can create buffers (implemented by hosts with an
/// allocator, never by the kernel).
pub trait Allocate: Storage {
    /// A buffer of `len` copies of `value`.
    fn filled<T: Copy + 'static>(len: usize, value: T) -> Self::Buf<T>;
}

/// Storage over caller-owned mutable slices, e.g. arrays on the stack or in
/// statics: the choice for `no_std` callers.
pub struct Borrowed<'a>(PhantomData<&'a mut ()>);

impl<'a> Storage for Borrowed<'a> {
    type Buf<T: Copy + 'static> = &'a mut [T];
}

/// Hands out consecutive sub-slices of one slice: used to split arrays into
/// per-task chunks without `unsafe`.
pub(crate) struct Splitter<'a, T> {
    rest: &'a mut [T],
}

impl<'a, T> Splitter<'a, T> {
    pub(crate) fn new(s: &'a mut [T]) -> Self {
        Self { rest: s }
    }

    /// The next `n` elements (fewer if the slice runs out).
    pub(crate) fn take(&mut self, n: usize) -> &'a mut [T] {
        let rest = core::mem::take(&mut self.rest);
        let n = n.min(rest.len());
        let (head, tail) = rest.split_at_mut(n);
        self.rest = tail;
        head
    }
}
