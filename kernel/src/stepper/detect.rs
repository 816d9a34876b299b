//! Phase 2 (contact detection), the contacts' incidence that phase 3 or 4
//! builds beside its tasks, and the beam tables that the stepper rebuilds
//! whenever the beams change (their constants again whenever the beam
//! parameters change).

use crate::beam::{BeamAxes, BeamConstants, BeamStiffness};
use crate::beam_lanes::BeamBlock;
use crate::contact_lanes;
use crate::contacts::{self, Candidates, ContactList, Neighbour, OverlapTable};
use crate::error::KernelError;
use crate::exec::{BeamPath, Executor, MAX_TASKS};
use crate::grid::{self, Grid};
use crate::math::{self, Vec3};
use crate::params::Model;
use crate::state::State;
use crate::storage::{Splitter, Storage};

use super::Stepper;
use super::scratch::incidence_entry;
use super::tasks::{incidence, split};

impl<S: Storage> Stepper<S> {
    /// Beam incidence (live beams) and the bonded-overlap table (all beams).
    pub(super) fn rebuild_beam_tables(&mut self, state: &State<S>) -> Result<(), KernelError> {
        let n = state.particles.len();
        let beams = &state.beams;
        let (bi, bj) = (beams.arena.i.as_ref(), beams.arena.j.as_ref());
        for k in 0..beams.len() {
            for p in [bi[k], bj[k]] {
                if p as usize >= n {
                    return Err(KernelError::BadIndex { what: "beam", index: p as usize });
                }
            }
        }
        let s = &mut self.s;
        let entries = s.beam_incidence.as_mut();
        incidence(
            &mut s.beam_rows.as_mut()[..n + 1],
            beams.live(),
            |k| [Some(bi[k]), Some(bj[k])],
            |slot, k, end| entries[slot] = incidence_entry(k, end),
        );
        // The axes of the live beams into their blocks, zeros past the
        // last; the constants follow at the next step.
        let (b_i, b_j, c_i, c_j) =
            (beams.arena.b_i.as_ref(), beams.arena.b_j.as_ref(), beams.arena.c_i.as_ref(), beams.arena.c_j.as_ref());
        let live = beams.live();
        for (q, block) in s.beam_blocks.as_mut()[..live.div_ceil(4)].iter_mut().enumerate() {
            *block = BeamBlock::ZERO;
            for lane in 0..4 {
                let m = 4 * q + lane;
                if m < live {
                    block.set_axes(lane, &BeamAxes { b_i: b_i[m], b_j: b_j[m], c_i: c_i[m], c_j: c_j[m] });
                }
            }
        }
        self.constants_for = None;
        let xi0 = beams.arena.xi0.as_ref();
        let (partner, ov_xi0) = (s.overlap_partner.as_mut(), s.overlap_xi0.as_mut());
        incidence(
            &mut s.overlap_rows.as_mut()[..n + 1],
            beams.len(),
            |k| [(xi0[k] > 0.0).then_some(bi[k].min(bj[k])), None],
            |slot, k, _| {
                partner[slot] = bi[k].max(bj[k]);
                ov_xi0[slot] = xi0[k];
            },
        );
        Ok(())
    }

    /// The constants of the live beams' law into their blocks (the axes
    /// are [`Stepper::rebuild_beam_tables`]'): again whenever the beam
    /// parameters change (the stiffening ramps them every step, over its
    /// hundreds of thousands of beams, hence the tasks). Each block is
    /// formed alone, so the bits do not depend on the split.
    pub(super) fn rebuild_beam_constants<E: Executor>(&mut self, model: &Model, state: &State<S>, exec: &E) {
        struct Task<'a> {
            blocks: &'a mut [BeamBlock],
            l0: &'a [f64],
        }
        let k = BeamStiffness::from_params(&model.beam);
        let live = state.beams.live();
        let l0 = &state.beams.arena.l0.as_ref()[..live];
        let nb = live.div_ceil(4);
        let mut blocks = Splitter::new(&mut self.s.beam_blocks.as_mut()[..nb]);
        let mut tasks = split(nb, exec.threads(), |r| Task {
            blocks: blocks.take(r.len()),
            l0: &l0[4 * r.start..(4 * r.end).min(live)],
        });
        exec.run(&mut tasks, &|t: &mut Task<'_>| {
            for (block, l0) in t.blocks.iter_mut().zip(t.l0.chunks(4)) {
                match l0.first_chunk() {
                    Some(&four) => block.set_constants_of(four, &k),
                    None => {
                        for (lane, &l) in l0.iter().enumerate() {
                            block.set_constants(lane, &BeamConstants::new(l, &k));
                        }
                    }
                }
            }
        });
        self.constants_for = Some(model.beam);
    }

    /// Phase 2: the neighbour list when it is stale, then the contacts (their
    /// incidence is built in phase 3, [`ContactIncidence`]).
    pub(super) fn detect<E: Executor>(
        &mut self,
        model: &Model,
        state: &State<S>,
        exec: &E,
        moved: f64,
    ) -> Result<(), KernelError> {
        let n = state.particles.len();
        let positions = &state.particles.arena.x[0].as_ref()[..n];
        let radii = &state.particles.arena.radius.as_ref()[..n];
        let stale = match self.skin {
            None => true,
            Some(skin) => 4.0 * moved > skin * skin,
        };
        if stale {
            let r_max = radii.iter().fold(0.0f64, |a, &r| a.max(r));
            let base = model.skin * r_max;
            let step = state.clock.step;
            let wanted = match self.skin {
                Some(old) => adapted_skin(old, base, r_max, n, self.neighbours, step.saturating_sub(self.built_step)),
                None => self.skin_carry.clamp(base, (MAX_SKIN * r_max).max(base)),
            };
            let built = match self.build_list(exec, positions, radii, r_max, wanted) {
                Err(_) if wanted > base => self.build_list(exec, positions, radii, r_max, base).map(|k| (k, base)),
                other => other.map(|k| (k, wanted)),
            };
            let (entries, skin) = built
                .map_err(|_| KernelError::CapacityExceeded { what: "neighbours", capacity: self.cap.neighbours })?;
            self.neighbours = entries;
            self.neighbour_builds += 1;
            self.s.x_ref.as_mut()[..n].copy_from_slice(positions);
            self.skin = Some(skin);
            self.skin_carry = skin;
            self.built_step = step;
        }
        let s = &mut self.s;
        let found = filter(
            exec,
            exec.beam_path(),
            positions,
            radii,
            &s.neighbours.as_ref()[..self.neighbours],
            ContactList { i: s.contact_i.as_mut(), j: s.contact_j.as_mut(), xi0: s.contact_xi0.as_mut() },
        )
        .map_err(|_| KernelError::CapacityExceeded { what: "contacts", capacity: self.cap.contacts })?;
        self.contacts = found;
        Ok(())
    }
}

/// The contacts' incidence table (`contact_rows`, `contact_incidence`: each
/// particle's contacts, in contact order) by one serial counting sort. Only
/// the corrector reads it, so it runs beside the tasks of the larger force
/// phase ([`super::tasks::run_beside`]; the beams' in an impact, the
/// contacts' in a compaction) rather than in detect after its filter.
pub(super) struct ContactIncidence<'a> {
    /// The contacts' first and second particles.
    pub ci: &'a [u32],
    pub cj: &'a [u32],
    /// The table's `n + 1` row starts.
    pub rows: &'a mut [u32],
    /// Its entries ([`incidence_entry`] of the contact and side).
    pub entries: &'a mut [u32],
}

impl ContactIncidence<'_> {
    pub(super) fn build(&mut self) {
        let (ci, cj, entries) = (self.ci, self.cj, &mut *self.entries);
        incidence(
            self.rows,
            ci.len().min(cj.len()),
            |c| [Some(ci[c]), Some(cj[c])],
            |slot, c, side| entries[slot] = incidence_entry(c, side),
        );
    }
}

/// The largest skin the adaptation of [`adapted_skin`] chooses, in units of
/// the largest radius.
const MAX_SKIN: f64 = 2.0;

/// The cost of building the neighbour list, per particle, in units of the
/// per-step cost of filtering one list entry. Measured first (callgrind,
/// issue 19, the default impact's first 200 steps on the plate) as 62
/// instructions per entry and step and 3,700-4,200 per particle and build;
/// with the half stencil and the AVX2 filter the ratio is 47 (the default
/// bench at 200 m/s, 1,000 steps from the first contact: 2,249 instructions
/// per particle and build, 48 per entry and step), but 47 made that
/// bench's detect phase dearer (2,395 M against 2,313 M instructions over
/// 3,000 steps; the same bits), so 60 stays: the sum of the two costs is
/// flat about its least, and the adaptation only approaches it.
const BUILD_PER_ENTRY: f64 = 60.0;

/// The skin for the next neighbour list \[m\], from the skin `old` of the
/// list that just expired after `interval` steps with `entries` entries
/// over `particles` particles. The list costs a build every `interval`
/// steps and a filter of its entries every step; a wider skin makes the
/// first rarer (the interval grows with the skin) and the second dearer
/// (the entries grow with it), and their sum is least about where the two
/// are equal: the skin moves towards that balance by the square root of
/// their ratio, at most a factor 2 per build, and stays between `base`
/// (the model's skin) and [`MAX_SKIN`] radii. Fragments flying apart
/// (interval of a few steps, few entries) widen it; a dense specimen keeps
/// the model's. The contacts do not depend on the skin (the list is a
/// superset of them in canonical order), so neither do the results.
fn adapted_skin(old: f64, base: f64, r_max: f64, particles: usize, entries: usize, interval: u64) -> f64 {
    let high = (MAX_SKIN * r_max).max(base);
    if old <= 0.0 {
        return base;
    }
    let build = BUILD_PER_ENTRY * particles as f64 / interval.max(1) as f64;
    let filter = entries.max(1) as f64;
    let factor = math::sqrt(build / filter).clamp(0.5, 2.0);
    (old * factor).clamp(base, high)
}

impl<S: Storage> Stepper<S> {
    /// The grid and the neighbour list for `skin` \[m\]; the list's length,
    /// or `Err(needed)` when it does not fit.
    fn build_list<E: Executor>(
        &mut self,
        exec: &E,
        positions: &[Vec3],
        radii: &[f64],
        r_max: f64,
        skin: f64,
    ) -> Result<usize, usize> {
        let n = positions.len();
        let s = &mut self.s;
        let inv_h = if r_max > 0.0 { 1.0 / (2.0 * r_max + skin) } else { 1.0 };
        grid::build(
            positions,
            inv_h,
            &mut s.grid_bucket.as_mut()[..n],
            &mut s.grid_cell.as_mut()[..n],
            s.grid_start.as_mut(),
            &mut s.grid_sorted.as_mut()[..n],
        );
        let g = Grid {
            inv_h,
            mask: (s.grid_start.as_ref().len() - 2) as u64,
            start: s.grid_start.as_ref(),
            sorted: &s.grid_sorted.as_ref()[..n],
            cells: &s.grid_cell.as_ref()[..n],
        };
        let table = OverlapTable {
            start: &s.overlap_rows.as_ref()[..n + 1],
            partner: s.overlap_partner.as_ref(),
            xi0: s.overlap_xi0.as_ref(),
        };
        let candidates = Candidates { positions, radii, skin, grid: &g, bonded: &table };
        build_neighbours(
            exec,
            &candidates,
            s.list_pairs.as_mut(),
            &mut s.list_ends.as_mut()[..n],
            s.neighbours.as_mut(),
        )
    }
}

/// The neighbour list in three passes. First the pairs
/// ([`Candidates::pairs`], each particle's half stencil) over particle
/// ranges, each task into its own share of `words`; when a share
/// overflows, the serial pass runs instead (it reports the size needed if
/// the whole buffer is short); on one thread it runs from the start. Then
/// one serial counting sort of the pairs by their first particle into
/// `out` ([`contacts::scatter`]; `ends` gets the rows' ends). Last, each
/// row sorted and its overlaps filled ([`Candidates::finish_rows`]) over
/// row ranges. The list is the same, in the same canonical order, whatever
/// the tasks: a pair is found once whichever task finds it, and the rows
/// are sorted.
fn build_neighbours<E: Executor>(
    exec: &E,
    c: &Candidates<'_>,
    words: &mut [u64],
    ends: &mut [u32],
    out: &mut [Neighbour],
) -> Result<usize, usize> {
    let n = c.positions.len();
    let ranges = split(n, exec.threads(), |r| r);
    let mut spans: heapless::Vec<(usize, usize), MAX_TASKS> = heapless::Vec::new();
    if ranges.len() <= 1 || exec.threads() <= 1 {
        let _ = spans.push((0, c.pairs(0..n, words)?));
    } else {
        let share = words.len() / ranges.len();
        struct Part<'a> {
            rows: core::ops::Range<usize>,
            out: &'a mut [u64],
            found: Result<usize, usize>,
        }
        let mut shares = Splitter::new(&mut *words);
        let mut parts: heapless::Vec<Part<'_>, MAX_TASKS> = heapless::Vec::new();
        for r in &ranges {
            let _ = parts.push(Part { rows: r.clone(), out: shares.take(share), found: Ok(0) });
        }
        exec.run(&mut parts, &|t: &mut Part<'_>| t.found = c.pairs(t.rows.clone(), t.out));
        for (t, part) in parts.iter().enumerate() {
            if let Ok(k) = part.found {
                let _ = spans.push((t * share, k));
            }
        }
        if spans.len() < parts.len() {
            drop(parts);
            spans.clear();
            let _ = spans.push((0, c.pairs(0..n, words)?));
        }
    }
    let total: usize = spans.iter().map(|s| s.1).sum();
    if total > out.len() {
        return Err(total);
    }
    contacts::scatter(words, &spans, ends, out);
    let ends = &*ends;
    let mut rest = Splitter::new(&mut out[..total]);
    let mut rows = split(n, exec.threads(), |r| {
        let begin = if r.start == 0 { 0 } else { ends[r.start - 1] as usize };
        let len = ends[r.end - 1] as usize - begin;
        (r, rest.take(len))
    });
    exec.run(&mut rows, &|t: &mut (core::ops::Range<usize>, &mut [Neighbour])| {
        c.finish_rows(t.0.clone(), ends, t.1);
    });
    Ok(total)
}

/// [`crate::contacts::filter`] over ranges of the list in one parallel pass: each
/// task writes the contacts of its range into its own share of the contact
/// buffers, then the shares are moved together in task order, so the list
/// comes out in the neighbour list's order whatever the tasks (as the list
/// build does). When a share overflows, the serial filter runs instead (it
/// reports the size needed if the whole buffer is short); on one thread it
/// runs from the start. Each entry is read once (issue 29: the two passes of
/// before stored a mark per entry and read the list again to copy the hits).
fn filter<E: Executor>(
    exec: &E,
    path: BeamPath,
    positions: &[Vec3],
    radii: &[f64],
    list: &[Neighbour],
    mut out: ContactList<'_>,
) -> Result<usize, usize> {
    let ranges = split(list.len(), exec.threads(), |r| r);
    if ranges.len() <= 1 || exec.threads() <= 1 {
        return contact_lanes::filter(path, positions, radii, list, &mut out);
    }
    let share = out.i.len() / ranges.len();
    struct Part<'a> {
        range: core::ops::Range<usize>,
        out: ContactList<'a>,
        found: Result<usize, usize>,
    }
    let mut counts: heapless::Vec<Result<usize, usize>, MAX_TASKS> = heapless::Vec::new();
    {
        let (mut is, mut js, mut xs) =
            (Splitter::new(&mut *out.i), Splitter::new(&mut *out.j), Splitter::new(&mut *out.xi0));
        let mut parts: heapless::Vec<Part<'_>, MAX_TASKS> = heapless::Vec::new();
        for r in &ranges {
            let out = ContactList { i: is.take(share), j: js.take(share), xi0: xs.take(share) };
            let _ = parts.push(Part { range: r.clone(), out, found: Ok(0) });
        }
        exec.run(&mut parts, &|t: &mut Part<'_>| {
            t.found = contact_lanes::filter(path, positions, radii, &list[t.range.clone()], &mut t.out);
        });
        for t in &parts {
            let _ = counts.push(t.found);
        }
    }
    if counts.iter().any(Result::is_err) {
        return contact_lanes::filter(path, positions, radii, list, &mut out);
    }
    let mut total = 0;
    for (t, c) in counts.iter().enumerate() {
        let (from, c) = (t * share, c.unwrap_or(0));
        out.i.copy_within(from..from + c, total);
        out.j.copy_within(from..from + c, total);
        out.xi0.copy_within(from..from + c, total);
        total += c;
    }
    Ok(total)
}

#[cfg(test)]
mod tests {
    use super::{MAX_SKIN, adapted_skin, build_neighbours, filter};
    use crate::contacts::{self, Candidates, ContactList, Neighbour, OverlapTable};
    use crate::exec::{BeamPath, Executor, Serial, TwoInTurn};
    use crate::grid::{self, Grid};
    use crate::math::Vec3;

    const N: usize = 400;

    /// 400 particles of radii 0.4-0.5 m: most in a jittered cubic cluster
    /// (spacing 0.95 m: many close pairs, some in contact), some scattered
    /// far out and some 15 * 2^20 m from the cluster, a multiple of 2^20
    /// cells for the cell edges of the test's skins (1, 1.25 and 1.5 m),
    /// where the cell keys alias the cluster's; every third pair (i, i + 1)
    /// is bonded with an initial overlap.
    fn particles() -> Particles {
        let mut seed = 0x2545_F491_4F6C_DD1Du64;
        let mut next = move || {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            (seed >> 11) as f64 / (1u64 << 53) as f64
        };
        let alias = 15.0 * (1u64 << 20) as f64;
        let mut x = [Vec3::zeros(); N];
        let mut r = [0.0; N];
        for k in 0..N {
            let site = Vec3::new((k % 7) as f64, (k / 7 % 7) as f64, (k / 49) as f64) * 0.95;
            let jitter = Vec3::new(next(), next(), next()) * 0.3;
            x[k] = match k % 10 {
                3 => Vec3::new(next(), next(), next()) * 2000.0 - Vec3::repeat(1000.0),
                7 => site + jitter + Vec3::new(alias, 0.0, -alias),
                _ => site + jitter,
            };
            r[k] = 0.4 + 0.1 * next();
        }
        let (mut start, mut partner, mut xi0) = ([0u32; N + 1], [0u32; N], [0.0; N]);
        let mut m = 0;
        for i in 0..N {
            if i % 3 == 0 && i + 1 < N {
                (partner[m], xi0[m]) = ((i + 1) as u32, 1e-3 * (i + 1) as f64);
                m += 1;
            }
            start[i + 1] = m as u32;
        }
        Particles { x, r, start, partner, xi0 }
    }

    /// [`particles`]: positions \[m\], radii \[m\] and the bonded-overlap
    /// table's arrays.
    struct Particles {
        x: [Vec3; N],
        r: [f64; N],
        start: [u32; N + 1],
        partner: [u32; N],
        xi0: [f64; N],
    }

    impl Particles {
        fn table(&self) -> OverlapTable<'_> {
            OverlapTable { start: &self.start, partner: &self.partner, xi0: &self.xi0 }
        }
    }

    /// The list by every pair, as the build must give it.
    fn brute(x: &[Vec3], r: &[f64], skin: f64, table: &OverlapTable<'_>) -> ([Neighbour; 16 * N], usize) {
        let mut out = [Neighbour::EMPTY; 16 * N];
        let mut n = 0;
        for i in 0..x.len() {
            for j in i + 1..x.len() {
                let reach = r[i] + r[j] + skin;
                if (x[j] - x[i]).norm_squared() < reach * reach {
                    out[n] = Neighbour { i: i as u32, j: j as u32, xi0: table.get(i, j as u32) };
                    n += 1;
                }
            }
        }
        (out, n)
    }

    fn build<E: Executor>(
        exec: &E,
        buckets: usize,
        skin: f64,
        cap: usize,
    ) -> (Result<usize, usize>, [Neighbour; 16 * N]) {
        let p = particles();
        let (x, r, table) = (&p.x, &p.r, p.table());
        let inv_h = 1.0 / (2.0 * 0.5 + skin);
        let (mut bucket, mut cells, mut sorted) = ([0u32; N], [0u64; N], [0u32; N]);
        let mut table_start = [0u32; 1025];
        let table_start = &mut table_start[..buckets + 1];
        grid::build(x, inv_h, &mut bucket, &mut cells, table_start, &mut sorted);
        let g = Grid { inv_h, mask: (buckets - 1) as u64, start: table_start, sorted: &sorted, cells: &cells };
        let c = Candidates { positions: x, radii: r, skin, grid: &g, bonded: &table };
        let (mut words, mut ends, mut out) = ([0u64; 16 * N], [0u32; N], [Neighbour::EMPTY; 16 * N]);
        let found = build_neighbours(exec, &c, &mut words[..cap], &mut ends, &mut out[..cap]);
        (found, out)
    }

    #[test]
    fn the_list_is_every_close_pair_in_canonical_order() {
        let p = particles();
        let (x, r, table) = (&p.x, &p.r, p.table());
        for skin in [0.0, 0.25, 0.5] {
            // The far copies do alias: particle 7's key is the key of its
            // place 15 * 2^20 m back, in the cluster.
            let inv_h = 1.0 / (1.0 + skin);
            let far = x[7] - Vec3::new(15.0 * (1u64 << 20) as f64, 0.0, -15.0 * (1u64 << 20) as f64);
            assert_eq!(grid::key(grid::cell_of(&x[7], inv_h)), grid::key(grid::cell_of(&far, inv_h)), "skin {skin}");
            let (want, count) = brute(x, r, skin, &table);
            assert!(count > 150, "skin {skin}: {count} pairs");
            assert!(want[..count].iter().any(|c| c.xi0 > 0.0));
            // 1,024 buckets, and 4 (every bucket shared by many cells).
            for buckets in [1024, 4] {
                let cases = [build(&Serial, buckets, skin, 16 * N), build(&TwoInTurn, buckets, skin, 16 * N)];
                for (k, (found, list)) in cases.iter().enumerate() {
                    assert_eq!(*found, Ok(count), "skin {skin}, {buckets} buckets, executor {k}");
                    assert_eq!(list[..count], want[..count], "skin {skin}, {buckets} buckets, executor {k}");
                }
                // A share too short for its task's pairs: the serial pass
                // gives the same list; too short for all: the size needed.
                let (found, list) = build(&TwoInTurn, buckets, skin, count + count / 4);
                assert_eq!(found, Ok(count));
                assert_eq!(list[..count], want[..count]);
                assert_eq!(build(&TwoInTurn, buckets, skin, count - 1).0, Err(count));
                assert_eq!(build(&Serial, buckets, skin, count - 1).0, Err(count));
            }
        }
    }

    /// 1,025 particles on a line (radius 0.6 m), the gaps alternately 1 m
    /// (touching) and 2 m up to particle 512, then 2 m: 1,024 listed pairs,
    /// every other one of the first 512 a contact (256), so the first two
    /// of the list's four tasks find 128 each and the last two none.
    fn line() -> ([Vec3; 1025], [f64; 1025], [Neighbour; 1024]) {
        let mut x = [Vec3::zeros(); 1025];
        for k in 1..1025 {
            x[k] = x[k - 1] + Vec3::new(if k <= 512 && k % 2 == 1 { 1.0 } else { 2.0 }, 0.0, 0.0);
        }
        let list = core::array::from_fn(|k| Neighbour { i: k as u32, j: k as u32 + 1, xi0: 0.0 });
        (x, [0.6; 1025], list)
    }

    fn run(cap: usize, parallel: bool) -> (Result<usize, usize>, [u32; 1024], [u32; 1024]) {
        let (x, r, list) = line();
        let (mut i, mut j, mut xi0) = ([0u32; 1024], [0u32; 1024], [0.0; 1024]);
        let mut out = ContactList { i: &mut i[..cap], j: &mut j[..cap], xi0: &mut xi0[..cap] };
        let found = if parallel {
            filter(&TwoInTurn, BeamPath::Lanes, &x, &r, &list, out)
        } else {
            contacts::filter(&x, &r, &list, &mut out)
        };
        (found, i, j)
    }

    #[test]
    fn the_parallel_filter_gives_the_serial_contacts_in_their_order() {
        // 1,024 slots: the shares (256 each) hold every task's contacts and
        // the second task's move down to follow the first's. 400: the first
        // tasks' shares (100) overflow, so the serial filter runs. 200: too
        // few for the 256 contacts, reported as needed.
        for cap in [1024, 400] {
            let (serial, parallel) = (run(cap, false), run(cap, true));
            assert_eq!(serial.0, Ok(256), "capacity {cap}");
            assert_eq!(parallel.0, serial.0, "capacity {cap}");
            assert_eq!(parallel.1[..256], serial.1[..256], "capacity {cap}: first particles");
            assert_eq!(parallel.2[..256], serial.2[..256], "capacity {cap}: second particles");
        }
        assert_eq!(run(200, true).0, Err(256));
    }

    #[test]
    fn skin_widens_when_builds_dominate_and_returns_to_the_base() {
        let (base, r_max) = (0.05, 0.25);
        // Debris: a build every 4 steps over 2,420 particles, 1,500 entries.
        let wide = adapted_skin(base, base, r_max, 2420, 1500, 4);
        assert_eq!(wide, 2.0 * base, "at most a factor 2 per build");
        let mut s = base;
        for _ in 0..20 {
            s = adapted_skin(s, base, r_max, 2420, 1500, 4);
        }
        assert_eq!(s, MAX_SKIN * r_max, "capped at MAX_SKIN radii");
        // A dense specimen: long intervals, many entries: back to the base.
        let mut s = MAX_SKIN * r_max;
        for _ in 0..20 {
            s = adapted_skin(s, base, r_max, 21_000, 100_000, 30);
        }
        assert_eq!(s, base);
        // Balanced costs keep the skin.
        assert_eq!(adapted_skin(0.1, base, r_max, 1000, 60_000, 1), 0.1);
        // No skin in the model: none adapted.
        assert_eq!(adapted_skin(0.0, 0.0, r_max, 1000, 10, 1), 0.0);
    }
}
