//! The two patterns every phase shares: splitting an index range into the
//! tasks an [`crate::Executor`] runs, and building a compressed per-particle
//! incidence table by a counting sort.

use core::ops::Range;

use crate::exec::{Executor, MAX_TASKS, chunking};

/// The fewest particles for which the phases prefetch what they read
/// scattered ([`crate::math::prefetch_at`]). A step moves about 5.3 KB per
/// particle; below some 6,000 particles that fits a 32 MiB L3 from one
/// step to the next, and the prefetches only cost their instructions: on
/// the 8 mm sphere (2,420 particles) they made the impact's correct phase
/// 25 % slower, on the paper sphere (21,111) 12 % faster (BENCHMARKS.md,
/// "Prefetching").
pub(crate) const PREFETCH_FROM: usize = 10_000;

/// The tasks of a phase over `0..n`: `make` is called once per task, in
/// order, with the task's index range (so it can take consecutive chunks of
/// its output buffers).
pub(crate) fn split<T>(n: usize, threads: usize, make: impl FnMut(Range<usize>) -> T) -> heapless::Vec<T, MAX_TASKS> {
    tasks_of(n, chunking(n, threads).1, make)
}

/// The tasks of `size` items (the last shorter) over `0..n`; `size` at least
/// `chunking`'s, so there are never more than [`MAX_TASKS`].
fn tasks_of<T>(n: usize, size: usize, mut make: impl FnMut(Range<usize>) -> T) -> heapless::Vec<T, MAX_TASKS> {
    let mut tasks = heapless::Vec::new();
    for t in 0..n.div_ceil(size) {
        // At most `chunking`'s count, which never exceeds MAX_TASKS, so the
        // push cannot fail.
        let _ = tasks.push(make(t * size..((t + 1) * size).min(n)));
    }
    tasks
}

/// [`split`] with every task but the last a multiple of four items long, so
/// that each task starts on a block of four (the beams' blocks,
/// [`crate::beam_lanes::BeamBlock`]). It makes at most as many tasks.
pub(crate) fn split_in_blocks<T>(
    n: usize,
    threads: usize,
    make: impl FnMut(Range<usize>) -> T,
) -> heapless::Vec<T, MAX_TASKS> {
    tasks_of(n, chunking(n, threads).1.next_multiple_of(4), make)
}

/// A phase's task or the one serial job that runs beside its tasks
/// ([`run_beside`]).
pub(crate) enum Beside<T, J> {
    /// One of the phase's tasks.
    Task(T),
    /// The serial job.
    Job(J),
}

/// Runs the phase's `tasks` through `f` and the serial `job` through `g` in
/// one parallel region, the job first in the list. Why: some work must stay
/// in one order (a counting sort, a sum in index order) and so runs on one
/// thread; where it needs nothing the phase writes, it runs while the other
/// threads do the phase's tasks, instead of after them with the others
/// idle. Each task and the job do what they would do alone, so the bits do
/// not depend on where or when each runs. The region holds references, so
/// no task is moved.
pub(crate) fn run_beside<E: Executor, T: Send, J: Send>(
    exec: &E,
    tasks: &mut [T],
    job: &mut J,
    f: &(impl Fn(&mut T) + Sync),
    g: &(impl Fn(&mut J) + Sync),
) {
    if tasks.len() > MAX_TASKS {
        // More than the region holds (no phase makes so many): one after
        // the other.
        exec.run(tasks, f);
        g(job);
        return;
    }
    let mut all: heapless::Vec<Beside<&mut T, &mut J>, { MAX_TASKS + 1 }> = heapless::Vec::new();
    // At most MAX_TASKS tasks and the job: no push can fail.
    let _ = all.push(Beside::Job(job));
    for t in tasks.iter_mut() {
        let _ = all.push(Beside::Task(t));
    }
    exec.run(&mut all, &|w: &mut Beside<&mut T, &mut J>| match w {
        Beside::Task(t) => f(t),
        Beside::Job(j) => g(j),
    });
}

/// Builds the table `start\[p\]..start\[p + 1\]` of `rows` rows over `items`
/// items, each of which lands in at most two rows: `rows_of(k)` names them,
/// and `put(slot, k, side)` stores item k's entry for its `side`-th row.
/// Entries keep item order within a row, so every sum over a row runs in a
/// fixed order.
#[inline(always)]
pub(crate) fn incidence(
    start: &mut [u32],
    items: usize,
    rows_of: impl Fn(usize) -> [Option<u32>; 2],
    mut put: impl FnMut(usize, usize, usize),
) {
    let rows = start.len() - 1;
    start.fill(0);
    for k in 0..items {
        for p in rows_of(k).into_iter().flatten() {
            start[p as usize + 1] += 1;
        }
    }
    for p in 0..rows {
        start[p + 1] += start[p];
    }
    // Fill with a cursor per row, then shift the cursors back to the starts.
    for k in 0..items {
        for (side, p) in rows_of(k).into_iter().enumerate() {
            if let Some(p) = p {
                let s = &mut start[p as usize];
                put(*s as usize, k, side);
                *s += 1;
            }
        }
    }
    for p in (0..rows).rev() {
        start[p + 1] = start[p];
    }
    start[0] = 0;
}

#[cfg(test)]
mod tests {
    use super::{run_beside, split, split_in_blocks};
    use crate::exec::{MAX_TASKS, TwoInTurn};

    #[test]
    fn the_job_beside_the_tasks_runs_once_and_every_task_once() {
        let mut tasks: heapless::Vec<(usize, usize), 64> = split(10_000, 2, |r| (r.start, 0));
        assert!(tasks.len() > 1);
        let mut job = (0u32, 0u64);
        let each = |t: &mut (usize, usize)| t.1 += t.0 + 1;
        run_beside(&TwoInTurn, &mut tasks, &mut job, &each, &|j: &mut (u32, u64)| {
            j.0 += 1;
            j.1 = (1..=100u64).sum();
        });
        assert_eq!(job, (1, 5050));
        for (t, start) in tasks.iter().zip(split(10_000, 2, |r| r.start)) {
            assert_eq!(*t, (start, start + 1));
        }
        // More tasks than the region holds: still each once, and the job.
        let mut many = [(7usize, 0usize); MAX_TASKS + 3];
        let mut job = (0u32, 0u64);
        run_beside(&TwoInTurn, &mut many, &mut job, &each, &|j: &mut (u32, u64)| j.0 += 1);
        assert_eq!(job.0, 1);
        assert!(many.iter().all(|t| *t == (7, 8)));
    }

    #[test]
    fn block_tasks_start_on_blocks_and_cover_the_range_once() {
        for n in [0, 1, 3, 4, 5, 255, 256, 1000, 16_327 * 8 + 5, 130_609] {
            for threads in [1, 2, 3, 8, 64] {
                let tasks = split_in_blocks(n, threads, |r| r);
                assert!(tasks.len() <= split(n, threads, |r| r).len(), "n {n}, threads {threads}");
                let mut next = 0;
                for r in &tasks {
                    assert_eq!(r.start, next, "n {n}, threads {threads}: contiguous");
                    assert_eq!(r.start % 4, 0, "n {n}, threads {threads}: {r:?} starts inside a block");
                    assert!(!r.is_empty());
                    next = r.end;
                }
                assert_eq!(next, n, "n {n}, threads {threads}: covered");
            }
        }
    }
}
