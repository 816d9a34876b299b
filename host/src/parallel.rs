//! Runs the kernel's phases on a rayon thread pool. The kernel splits each
//! phase into tasks over disjoint ranges and sums in a fixed order, so any
//! pool size gives the same bits.
//!
//! The pool also chooses the kernel's beam path ([`BeamPath`]): AVX2 where
//! the CPU has it, the baseline lanes otherwise. The environment variable
//! `SHATTER_BEAM_PATH` (`scalar`, `lanes` or `avx2`) overrides the choice
//! for tests and benchmarks; every path gives the same bits.

use rayon::prelude::*;
use shatter_kernel::{Avx2, BeamPath, Executor};

/// An [`Executor`] over a dedicated rayon pool.
pub struct Rayon {
    pool: rayon::ThreadPool,
    beam_path: BeamPath,
}

impl Rayon {
    /// A pool of `threads` threads (0: one per core), on the beam path of
    /// [`beam_path_from_env`].
    pub fn new(threads: usize) -> Result<Self, rayon::ThreadPoolBuildError> {
        Ok(Self {
            pool: rayon::ThreadPoolBuilder::new().num_threads(threads).build()?,
            beam_path: beam_path_from_env(),
        })
    }

    /// The same pool on beam path `path`.
    pub fn with_beam_path(mut self, path: BeamPath) -> Self {
        self.beam_path = path;
        self
    }

    /// Runs `f` on one of the pool's threads: a loop of steps inside it
    /// keeps the serial phases on a worker, next to the parallel ones.
    pub fn install<R: Send>(&self, f: impl FnOnce() -> R + Send) -> R {
        self.pool.install(f)
    }
}

/// `threads` (0: one per core) capped at the cores of this machine, with a
/// warning naming `flag` when it asked for more: a pool of more threads
/// than cores only slows the run (the results do not depend on it).
pub fn capped_threads(threads: usize, flag: &str) -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    if threads > cores {
        eprintln!("warning: {flag} {threads} is more than the {cores} cores of this machine; using {cores}");
        cores
    } else {
        threads
    }
}

/// The AVX2 token where this CPU supports AVX2.
pub fn avx2() -> Option<Avx2> {
    #[cfg(target_arch = "x86_64")]
    if std::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU reports AVX2 (and all cores of a machine share
        // one instruction set).
        return Some(unsafe { Avx2::new_unchecked() });
    }
    None
}

/// The fastest beam path of this CPU: [`BeamPath::Avx2`] where it has
/// AVX2, [`BeamPath::Lanes`] otherwise.
pub fn detected_beam_path() -> BeamPath {
    avx2().map_or(BeamPath::Lanes, BeamPath::Avx2)
}

/// The beam path `SHATTER_BEAM_PATH` names (`scalar`, `lanes`, `avx2`; an
/// `avx2` the CPU lacks, an unknown name or none: [`detected_beam_path`]).
pub fn beam_path_from_env() -> BeamPath {
    match std::env::var("SHATTER_BEAM_PATH").as_deref() {
        Ok("scalar") => BeamPath::Scalar,
        Ok("lanes") => BeamPath::Lanes,
        _ => detected_beam_path(),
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

    fn beam_path(&self) -> BeamPath {
        self.beam_path
    }
}
