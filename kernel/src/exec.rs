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
