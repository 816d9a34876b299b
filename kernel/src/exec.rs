//! How the host runs a phase on several threads without the kernel knowing
//! about threads: the kernel splits each phase into independent tasks over
//! disjoint index ranges and hands them to an [`Executor`]. No task reads
//! what another writes, and every sum runs afterwards in a fixed order, so
//! the result is the same bits for any executor and thread count.

/// Runs independent tasks, possibly concurrently.
pub trait Executor {
    /// Number of threads the executor will use (a hint for task sizes).
    fn threads(&self) -> usize;

    /// Calls `f` once on every element of `tasks`, in any order, on any
    /// thread; returns when all are done.
    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F);

    /// Runs `f`, a loop of steps, where the executor's tasks run best (a
    /// thread pool: on one of its threads, so the serial phases share caches
    /// with the parallel ones and no phase pays a hand-over to the pool).
    /// The default runs it right here.
    fn scope<R: Send, F: FnOnce() -> R + Send>(&self, f: F) -> R {
        f()
    }

    /// The code the beam phase and the integrator run on ([`BeamPath`];
    /// every path gives the same bits). The default is [`BeamPath::Lanes`], the target's
    /// baseline vector code; a host that detects AVX2 at run time may say
    /// [`BeamPath::Avx2`].
    fn beam_path(&self) -> BeamPath {
        BeamPath::Lanes
    }
}

/// Which code evaluates the beam phase, the contact phase (under the
/// history-free friction law with Hertz contacts between bonded pairs) and
/// the integrator's element-wise loops (the Gear predictor and corrector
/// over blocks of particles). The kernel is `no_std` and cannot detect CPU
/// features, so the host chooses (through [`Executor::beam_path`]). Every
/// path gives bit for bit the same results (see [`crate::beam_lanes`],
/// [`crate::contact_lanes`] and [`crate::gear::correct_many`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BeamPath {
    /// One beam and one contact at a time, the scalar laws, and the
    /// corrector one particle at a time: the reference the other paths are
    /// tested against.
    Scalar,
    /// Blocks of four beams and of four contacts in lanes, compiled for the target's baseline
    /// (SSE2 on x86_64; simd128 on wasm32 where the build enables it).
    Lanes,
    /// Blocks of four beams and contacts in lanes compiled for AVX2 (one 256-bit
    /// register per four `f64`), and the integrator's loops compiled for
    /// AVX2, on x86_64; elsewhere the same as [`BeamPath::Lanes`]. Only
    /// code that knows the CPU has AVX2 can make the token.
    Avx2(Avx2),
}

/// A token saying that the CPU running the kernel supports AVX2; made only
/// by the `unsafe` [`Avx2::new_unchecked`], so safe code cannot select AVX2
/// code on a CPU without it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Avx2(());

impl Avx2 {
    /// The token.
    ///
    /// # Safety
    ///
    /// Every CPU that runs kernel code with this token must support AVX2
    /// (for instance, `std::is_x86_feature_detected!("avx2")` returned true
    /// on a machine whose cores are all alike).
    pub const unsafe fn new_unchecked() -> Self {
        Self(())
    }
}

/// The plain single-threaded executor.
#[derive(Clone, Copy, Debug, Default)]
pub struct Serial;

impl Executor for Serial {
    fn threads(&self) -> usize {
        1
    }

    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F) {
        for t in tasks {
            f(t);
        }
    }
}

/// Most tasks one phase is split into.
pub const MAX_TASKS: usize = 64;

/// Splits `n` items into task ranges: (number of tasks, items per task).
pub(crate) fn chunking(n: usize, threads: usize) -> (usize, usize) {
    if n == 0 {
        return (0, 1);
    }
    let want = (threads.max(1) * 4).min(MAX_TASKS).min(n.div_ceil(256)).max(1);
    let size = n.div_ceil(want);
    (n.div_ceil(size), size)
}

/// Two "threads" that run the tasks one after the other, the last first:
/// the kernel's unit tests' executor for a phase split as for two threads
/// and its tasks in another order than the serial one, deterministically.
#[cfg(test)]
pub(crate) struct TwoInTurn;

#[cfg(test)]
impl Executor for TwoInTurn {
    fn threads(&self) -> usize {
        2
    }
    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F) {
        for t in tasks.iter_mut().rev() {
            f(t);
        }
    }
}
