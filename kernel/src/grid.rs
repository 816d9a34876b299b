//! The contact-detection grid: a spatial hash of cubic cells (edge at least
//! the largest particle diameter plus the neighbour-list skin), built by a
//! counting sort in O(N) without allocation. Hashing the cell coordinates
//! into a fixed table keeps the grid bounded however far fragments fly; each
//! particle keeps its cell's key, so members of a colliding bucket are
//! skipped exactly and no candidate is visited twice.
//!
//! A cell's key packs its three coordinates modulo 2^20 into one word, 21
//! bits apart (one compare and one hash instead of three; the spare bit
//! above each field takes the carry, so a neighbour's key is one addition
//! and one mask). Two cells 2^20 edges apart (some 500 m at the paper's
//! cell edge) share a key; that only adds candidates, which the distance
//! test of the list rejects, and never duplicates one: the cells of one
//! stencil differ by at most 2 per axis.

use crate::math::Vec3;

/// Bits of each coordinate in a cell key.
const FIELD: u32 = 20;
/// The mask of one field.
const FIELD_MASK: u64 = (1 << FIELD) - 1;
/// The distance between the fields of a key: one spare bit each.
const STRIDE: u32 = FIELD + 1;
/// The three fields of a key.
const KEY_MASK: u64 = FIELD_MASK | FIELD_MASK << STRIDE | FIELD_MASK << (2 * STRIDE);

/// Cell coordinates of a point for cell edge `h` \[m\]. Non-finite input maps
/// to a valid (if meaningless) cell: `as` saturates.
#[inline(always)]
pub fn cell_of(x: &Vec3, inv_h: f64) -> [i64; 3] {
    [libm::floor(x.x * inv_h) as i64, libm::floor(x.y * inv_h) as i64, libm::floor(x.z * inv_h) as i64]
}

/// The key of the cell with coordinates `c` (each modulo 2^20); of an
/// offset `d` (each -1, 0 or 1), what [`neighbour_key`] adds to reach the
/// cell `d` away.
#[inline(always)]
pub const fn key(c: [i64; 3]) -> u64 {
    (c[0] as u64 & FIELD_MASK) | (c[1] as u64 & FIELD_MASK) << STRIDE | (c[2] as u64 & FIELD_MASK) << (2 * STRIDE)
}

/// The key of the cell `d` away: `key(d)` added to a key, each field's
/// carry into its spare bit masked off.
#[inline(always)]
pub fn neighbour_key(key: u64, offset: u64) -> u64 {
    key.wrapping_add(offset) & KEY_MASK
}

/// The table bucket of a cell key (`mask` = table size - 1, a power of two):
/// a Fibonacci multiply, its high half folded onto the low bits so that every
/// bit of the key reaches the bucket.
#[inline(always)]
pub fn bucket(key: u64, mask: u64) -> u32 {
    let h = key.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    ((h ^ (h >> 32)) & mask) as u32
}

/// The 13 cells of the half stencil besides a cell's own: the offsets whose
/// first non-zero coordinate is positive. Of two neighbouring cells exactly
/// one lies in the other's half, so each pair of cells is visited once.
pub const HALF_STENCIL: [[i64; 3]; 13] = [
    [0, 0, 1],
    [0, 1, -1],
    [0, 1, 0],
    [0, 1, 1],
    [1, -1, -1],
    [1, -1, 0],
    [1, -1, 1],
    [1, 0, -1],
    [1, 0, 0],
    [1, 0, 1],
    [1, 1, -1],
    [1, 1, 0],
    [1, 1, 1],
];

/// [`HALF_STENCIL`] as [`neighbour_key`] offsets ([`key`]s of the offsets).
const HALF_STENCIL_OFFSETS: [u64; 13] = {
    let mut o = [0; 13];
    let mut k = 0;
    while k < 13 {
        o[k] = key(HALF_STENCIL[k]);
        k += 1;
    }
    o
};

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
    /// The cell key of each particle.
    pub cells: &'a [u64],
}

/// Sorts `positions` into the buckets of a table of `start.len() - 1` (a
/// power of two) buckets; `bucket_of` and `sorted` have one entry per
/// particle. `cells` receives each particle's cell key.
pub fn build(
    positions: &[Vec3],
    inv_h: f64,
    bucket_of: &mut [u32],
    cells: &mut [u64],
    start: &mut [u32],
    sorted: &mut [u32],
) {
    let mask = (start.len() - 1) as u64 - 1;
    start.fill(0);
    for ((b, c), x) in bucket_of.iter_mut().zip(cells.iter_mut()).zip(positions) {
        *c = key(cell_of(x, inv_h));
        *b = bucket(*c, mask);
        start[*b as usize + 1] += 1;
    }
    for b in 0..start.len() - 1 {
        start[b + 1] += start[b];
    }
    for (i, &b) in bucket_of.iter().enumerate() {
        let s = &mut start[b as usize];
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

    /// Calls `f(j)` for every particle j in the half stencil of particle
    /// `i` in cell `key`: the members j > i of its own cell and every member
    /// of the 13 cells of [`HALF_STENCIL`]. Over all particles, each pair of
    /// particles in neighbouring cells comes once (from the one whose half
    /// stencil holds the other's cell, or from the lower one in one cell),
    /// with 14 bucket lookups a particle instead of the full stencil's 27.
    /// Its own bucket's members are ascending, so it is read from its end
    /// down to the first j <= i.
    #[inline(always)]
    pub fn for_each_in_half_stencil(&self, key: u64, i: u32, mut f: impl FnMut(u32)) {
        for &j in self.bucket_members(bucket(key, self.mask)).iter().rev() {
            if j <= i {
                break;
            }
            if self.cells[j as usize] == key {
                f(j);
            }
        }
        for &d in &HALF_STENCIL_OFFSETS {
            let cell = neighbour_key(key, d);
            for &j in self.bucket_members(bucket(cell, self.mask)) {
                if self.cells[j as usize] == cell {
                    f(j);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{HALF_STENCIL, key, neighbour_key};

    #[test]
    fn the_half_stencil_holds_one_of_each_pair_of_opposite_offsets() {
        let mut seen = 0;
        for dx in -1..=1i64 {
            for dy in -1..=1i64 {
                for dz in -1..=1i64 {
                    let (d, minus) = ([dx, dy, dz], [-dx, -dy, -dz]);
                    let (has, has_minus) = (HALF_STENCIL.contains(&d), HALF_STENCIL.contains(&minus));
                    if d == [0, 0, 0] {
                        assert!(!has);
                    } else {
                        assert!(has != has_minus, "{d:?}: exactly one of it and its opposite");
                        seen += has as usize;
                    }
                }
            }
        }
        assert_eq!(seen, 13);
    }

    #[test]
    fn neighbour_keys_are_the_keys_of_the_neighbouring_cells() {
        // Around the origin (where the fields wrap), far out and at the
        // saturated ends of the coordinates.
        for c in [[0, 0, 0], [-1, 0, 5], [1_048_575, -1_048_576, 7], [i64::MAX, i64::MIN, -3], [524_287, 0, -524_288]] {
            for dx in -1..=1i64 {
                for dy in -1..=1i64 {
                    for dz in -1..=1i64 {
                        let n = [c[0].wrapping_add(dx), c[1].wrapping_add(dy), c[2].wrapping_add(dz)];
                        assert_eq!(neighbour_key(key(c), key([dx, dy, dz])), key(n), "{c:?} + {:?}", [dx, dy, dz]);
                    }
                }
            }
        }
        // Neighbouring cells have distinct keys.
        let k = key([3, -4, 5]);
        for d in HALF_STENCIL {
            assert_ne!(neighbour_key(k, key(d)), k);
            assert_ne!(neighbour_key(k, key(d)), neighbour_key(k, key([-d[0], -d[1], -d[2]])));
        }
    }
}
