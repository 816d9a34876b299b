//! `Vec`-backed arenas for the kernel: sets that own their memory, so a
//! checkpoint is the sets' buffers written out.

use shatter_kernel::{Allocate, Storage};

/// The host's storage family: every kernel buffer is a `Vec`, allocated
/// once at its full capacity.
#[derive(Clone, Copy, Debug, Default)]
pub struct VecStorage;

impl Storage for VecStorage {
    type Buf<T: Copy + 'static> = Vec<T>;
}

impl Allocate for VecStorage {
    fn filled<T: Copy + 'static>(len: usize, value: T) -> Vec<T> {
        vec![value; len]
    }
}
