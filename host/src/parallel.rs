//! Runs the kernel's phases on a rayon thread pool. The kernel splits each
//! phase into tasks over disjoint ranges and sums in a fixed order, so any
//! pool size gives the same bits.

use rayon::prelude::*;
use shatter_kernel::Executor;

/// An [`Executor`] over a dedicated rayon pool.
pub struct Rayon {
    pool: rayon::ThreadPool,
}

impl Rayon {
    /// A pool of `threads` threads (0: one per core).
    pub fn new(threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        Ok(Self { pool: rayon::ThreadPoolBuilder::new().num_threads(threads).build()? })
    }
}

impl Rayon {
    /// Runs `f` on one of the pool's threads: a loop of steps inside it
    /// keeps the serial phases on a worker, next to the parallel ones.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }
}

impl Executor for Rayon {
    fn threads(&self) -> usize {
        self.pool.current_num_threads()
    }

    fn scope<R: Send, F: FnOnce() -> R + Send>(&self, f: F) -> R {
        self.pool.install(f)
    }

    fn run<T: Send, F: Fn(&mut T) + Sync>(&self, tasks: &mut [T], f: &F) {
        // One task or one thread: run inline, so the data stays in this
        // core's caches between the parallel and the serial phases.
        if tasks.len() <= 1 || self.pool.current_num_threads() == 1 {
            tasks.iter_mut().for_each(f);
        } else if self.pool.current_thread_index().is_some() {
            tasks.par_iter_mut().for_each(f);
        } else {
            self.pool.install(|| tasks.par_iter_mut().for_each(f));
        }
    }
}
