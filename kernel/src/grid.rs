//! The contact-detection grid: a spatial hash of cubic cells (edge at least
//! the largest particle diameter plus the neighbour-list skin), built by a
//! counting sort in O(N) without allocation. Hashing the cell coordinates
//! into a fixed table keeps the grid bounded however far fragments fly; each
//! particle keeps its cell's coordinates, so members of a colliding cell are
//! skipped exactly and no candidate is visited twice.

use crate::math::Vec3;

/// Cell coordinates of a point for cell edge `h` \[m\]. Non-finite input maps
/// to a valid (if meaningless) cell: `as` saturates.
#[inline(always)]
pub fn cell_of(x: &Vec3, inv_h: f64) -> [i64; 3] {
    [libm::floor(x.x * inv_h) as i64, libm::floor(x.y * inv_h) as i64, libm::floor(x.z * inv_h) as i64]
}

/// The table bucket of a cell (`mask` = table size - 1, a power of two).
#[inline(always)]
pub fn bucket(c: [i64; 3], mask: u64) -> u32 {
    let h = (c[0] as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ (c[1] as u64).wrapping_mul(0xC2B2_AE3D_27D4_EB4F)
        ^ (c[2] as u64).wrapping_mul(0x1656_67B1_9E37_79F9);
    ((h ^ (h >> 29)) & mask) as u32
}

/// A built grid, borrowed from the stepper's scratch.
pub struct Grid<'a> {
    /// 1/h \[1/m\].
    pub inv_h: f64,
    /// Table size - 1.
    pub mask: u64,
    /// After [`build`]: `start\[b\]` is the end of bucket b (its begin is
    /// `start\[b - 1\]`, or 0 for b = 0).
    pub start: &'a [u32],
    /// Particle indices grouped by bucket, ascending within each bucket.
    pub sorted: &'a [u32],
    /// Cell coordinates of each particle.
    pub cells: &'a [[i64; 3]],
}

/// Sorts `positions` into the buckets of a table of `start.len() - 1` (a
/// power of two) buckets; `key` and `sorted` have one entry per particle.
/// `cells` receives each particle's cell coordinates.
pub fn build(
    positions: &[Vec3],
    inv_h: f64,
    key: &mut [u32],
    cells: &mut [[i64; 3]],
    start: &mut [u32],
    sorted: &mut [u32],
) {
    let mask = (start.len() - 1) as u64 - 1;
    start.fill(0);
    for ((k, c), x) in key.iter_mut().zip(cells.iter_mut()).zip(positions) {
        *c = cell_of(x, inv_h);
        *k = bucket(*c, mask);
        start[*k as usize + 1] += 1;
    }
    for b in 0..start.len() - 1 {
        start[b + 1] += start[b];
    }
    for (i, &k) in key.iter().enumerate() {
        let s = &mut start[k as usize];
        sorted[*s as usize] = i as u32;
        *s += 1;
    }
}

impl Grid<'_> {
    /// The particles in bucket `b`.
    #[inline(always)]
    pub fn bucket_members(&self, b: u32) -> &[u32] {
        let b = b as usize;
        let begin = if b == 0 { 0 } else { self.start[b - 1] as usize };
        &self.sorted[begin..self.start[b] as usize]
    }

    /// Calls `f(j)` for every particle j > `above` in the 27 cells around
    /// cell `c`, each once. A bucket's members are ascending, so each is
    /// read from its end down to the first j <= `above`: a list build,
    /// which wants every pair once (j > i), skips the other half without
    /// reading their cells.
    #[inline(always)]
    pub fn for_each_near_above(&self, c: [i64; 3], above: u32, mut f: impl FnMut(u32)) {
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let cell = [c[0].wrapping_add(dx), c[1].wrapping_add(dy), c[2].wrapping_add(dz)];
                    for &j in self.bucket_members(bucket(cell, self.mask)).iter().rev() {
                        if j <= above {
                            break;
                        }
                        if self.cells[j as usize] == cell {
                            f(j);
                        }
                    }
                }
            }
        }
    }
}
