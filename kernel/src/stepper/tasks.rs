//! The two patterns every phase shares: splitting an index range into the
//! tasks an [`crate::Executor`] runs, and building a compressed per-particle
//! incidence table by a counting sort.

use core::ops::Range;

use crate::exec::{MAX_TASKS, chunking};

/// The fewest particles for which the phases prefetch what they read
/// scattered ([`crate::math::prefetch`]). A step moves about 5.3 KB per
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
    use super::{split, split_in_blocks};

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
