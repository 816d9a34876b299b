//! The kernel's [`Allocate`] over one caller-provided byte buffer.
//!
//! `Allocate::filled` has no receiver, so the region it carves from is a
//! process-wide cursor, set for the duration of one [`carve`] call under a
//! spin lock (creation is rare and short; the lock only serialises
//! creations on different threads). Building the sets through `allocate`
//! rather than assembling `Borrowed` slices field by field keeps this crate
//! independent of the layout of the kernel's arenas and scratch: whatever
//! buffers the kernel asks for, in whatever order, are measured and carved
//! by the same code.
//!
//! The slices are typed `'static` although they live only as long as the
//! caller's buffer: the C contract (the buffer outlives the handle and is
//! not moved) is what makes that sound.

use core::cell::UnsafeCell;
use core::mem::{align_of, size_of};
use core::sync::atomic::{AtomicBool, Ordering};

use shatter_kernel::{Allocate, Storage};

/// Alignment the caller's buffer must have \[bytes\]; no kernel buffer needs
/// more, so the padding measured for an aligned base is exact.
pub const ALIGN: usize = 64;

/// The storage family of the C ABI: slices of the caller's buffer.
pub enum Bump {}

impl Storage for Bump {
    type Buf<T: Copy + 'static> = &'static mut [T];
}

struct Region {
    /// Address of the next free byte's base (a fake aligned address while
    /// measuring).
    base: usize,
    /// Bytes available from `base`.
    len: usize,
    /// Bytes handed out (padding included).
    used: usize,
    /// Count only, hand out empty slices.
    measuring: bool,
    /// A request did not fit, overflowed or needed more than [`ALIGN`].
    failed: bool,
}

struct Global(UnsafeCell<Region>);

// SAFETY: the region is only touched by `filled` and `carve`, both while
// holding LOCK.
unsafe impl Sync for Global {}

static REGION: Global = Global(UnsafeCell::new(Region { base: 0, len: 0, used: 0, measuring: true, failed: false }));
static LOCK: AtomicBool = AtomicBool::new(false);
/// Set while `carve` holds LOCK: a `filled` call outside `carve` (a bug)
/// gets an empty slice instead of racing on the region.
static HELD: AtomicBool = AtomicBool::new(false);

struct Held;

impl Held {
    fn take() -> Self {
        while LOCK.compare_exchange_weak(false, true, Ordering::Acquire, Ordering::Relaxed).is_err() {
            core::hint::spin_loop();
        }
        HELD.store(true, Ordering::Relaxed);
        Held
    }
}

impl Drop for Held {
    fn drop(&mut self) {
        HELD.store(false, Ordering::Relaxed);
        LOCK.store(false, Ordering::Release);
    }
}

/// Where [`carve`] takes its buffers from.
#[derive(Clone, Copy)]
pub enum Target {
    /// Nowhere: count the bytes (from an [`ALIGN`]-aligned base).
    Measure,
    /// `len` bytes at `base` (aligned to [`ALIGN`]).
    Memory {
        /// Start address.
        base: *mut u8,
        /// Length \[bytes\].
        len: usize,
    },
}

/// Runs `build` with every `Bump::filled` call served from `target`; returns
/// its result and the bytes used, or `None` if a request did not fit.
pub fn carve<R>(target: Target, build: impl FnOnce() -> R) -> (R, Option<usize>) {
    let _held = Held::take();
    let (base, len, measuring) = match target {
        Target::Measure => (ALIGN, usize::MAX - ALIGN, true),
        Target::Memory { base, len } => (base as usize, len, false),
    };
    // SAFETY: LOCK is held (`_held`), so this is the only access.
    unsafe { *REGION.0.get() = Region { base, len, used: 0, measuring, failed: false } };
    let r = build();
    // SAFETY: as above.
    let region = unsafe { &mut *REGION.0.get() };
    let used = (!region.failed).then_some(region.used);
    region.len = 0;
    (r, used)
}

impl Allocate for Bump {
    fn filled<T: Copy + 'static>(len: usize, value: T) -> &'static mut [T] {
        if !HELD.load(Ordering::Relaxed) {
            return &mut [];
        }
        // SAFETY: HELD means `carve` holds LOCK on this thread (creation is
        // the only caller), so this is the only access to the region.
        let r = unsafe { &mut *REGION.0.get() };
        let align = align_of::<T>();
        let pad = r.base.wrapping_add(r.used).wrapping_neg() & (align - 1);
        let end = len.checked_mul(size_of::<T>()).and_then(|b| r.used.checked_add(pad)?.checked_add(b));
        let Some(end) = end.filter(|&e| e <= r.len && align <= ALIGN && !r.failed) else {
            r.failed = true;
            return &mut [];
        };
        let start = r.used + pad;
        r.used = end;
        if r.measuring {
            return &mut [];
        }
        // SAFETY: `start..end` lies inside the caller's buffer (checked
        // against `len` above), its address is aligned for T, and the bump
        // cursor gives every byte out once, so this slice aliases nothing.
        // Every element is written before the slice is formed.
        unsafe {
            let ptr = (r.base + start) as *mut T;
            for k in 0..len {
                ptr.add(k).write(value);
            }
            core::slice::from_raw_parts_mut(ptr, len)
        }
    }
}
