//! The stepper's scratch: per-particle, per-beam and per-contact results of
//! the current step and the incidence tables that route them to particles.

use crate::beam_lanes::BeamBlock;
use crate::contacts::Neighbour;
use crate::error::KernelError;
use crate::math::{Quat, Vec3};
use crate::storage::{Allocate, Storage};

use super::Capacity;

/// Per-particle energy and power terms of one evaluation, summed over the
/// particles in index order by the account phase.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ParticleTerms {
    /// Translational kinetic energy \[J\].
    pub kinetic_translational: f64,
    /// Rotational kinetic energy \[J\].
    pub kinetic_rotational: f64,
    /// Elastic energy of the plate contact \[J\].
    pub plate_energy: f64,
    /// Potential energy in the central field \[J\].
    pub field_energy: f64,
    /// Power dissipated in the plate contact \[W\].
    pub plate_power: f64,
    /// Power of the global damping \[W\].
    pub global_power: f64,
    /// Power of the prescribed boundary motion \[W\].
    pub boundary_power: f64,
    /// Normal force on the plate \[N\] (0: not touching it).
    pub plate_force: f64,
}

impl ParticleTerms {
    const ZERO: Self = Self {
        kinetic_translational: 0.0,
        kinetic_rotational: 0.0,
        plate_energy: 0.0,
        field_energy: 0.0,
        plate_power: 0.0,
        global_power: 0.0,
        boundary_power: 0.0,
        plate_force: 0.0,
    };
}

/// The loads a beam puts on its two ends, or a contact on its two
/// particles: `[[force on i, torque on i], [force on j, torque on j]]`
/// \[N\], \[N m\]. An incidence table's entry for an end is where that
/// end's `[force, torque]` starts in the flattened array, in `f64`s, so a
/// particle's sum reads two vectors per entry and no sign.
pub type EndLoads = [[Vec3; 2]; 2];

/// The `f64`s of one end's load, a force and a torque.
pub(crate) const END_WORDS: usize = 6;

/// The incidence entry of end `end` (0: i, 1: j) of item `k` (a beam or a
/// contact): the offset of its load in the flattened [`EndLoads`], in
/// `f64`s. Why an offset and not `2 k + end`: the corrector's sum then
/// addresses a load with no arithmetic (x86's scaled index): one
/// instruction fewer per entry in the sum (its bounds check keeps one of
/// the multiply's two) and two in its prefetch. It fits a
/// `u32` for up to [`MAX_ITEMS`] items ([`Scratch::capacity`] checks).
#[inline(always)]
pub(crate) fn incidence_entry(k: usize, end: usize) -> u32 {
    ((2 * k + end) * END_WORDS) as u32
}

/// The item and end of an incidence entry ([`incidence_entry`]).
#[inline(always)]
pub(crate) fn incidence_item(e: u32) -> (usize, usize) {
    let w = e as usize / END_WORDS;
    (w >> 1, w & 1)
}

/// The most beams or contacts an incidence table can address
/// ([`incidence_entry`]): their ends' loads must start below 2^32 `f64`s.
pub const MAX_ITEMS: usize = u32::MAX as usize / (2 * END_WORDS);

/// The [`EndLoads`] of a force `f_j` \[N\] on j (its negative on i) and
/// torques `t_i`, `t_j` \[N m\]. The force on i is formed as `f_j * -1`, the
/// multiply the particle's sum applied before the loads were stored per
/// end: the same bits.
#[inline(always)]
pub(crate) fn end_loads(f_j: Vec3, t_i: Vec3, t_j: Vec3) -> EndLoads {
    [[f_j * -1.0, t_i], [f_j, t_j]]
}

/// What priming saves of a particle while it probes the forces one step
/// ahead (to start the Gear vector with the third derivative, not zero).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Saved {
    /// r_0, r_1 of the position \[m\].
    pub x: [Vec3; 2],
    /// q_0..q_4 of the orientation \[-\].
    pub q: [Quat; 5],
    /// Force and torque at the primed state \[N\], \[N m\].
    pub load: [Vec3; 2],
    /// Corrector difference of the probe step for position \[m\] ...
    pub dx: Vec3,
    /// ... and for the quaternion \[-\].
    pub dq: Quat,
}

impl Saved {
    const ZERO: Self = Self {
        x: [Vec3::new(0.0, 0.0, 0.0); 2],
        q: [Quat::new(0.0, 0.0, 0.0, 0.0); 5],
        load: [Vec3::new(0.0, 0.0, 0.0); 2],
        dx: Vec3::new(0.0, 0.0, 0.0),
        dq: Quat::new(0.0, 0.0, 0.0, 0.0),
    };
}

/// The stepper's scratch. Nothing in it outlives a step except caches
/// rebuilt from the state (beam tables, neighbour list).
pub struct Scratch<S: Storage> {
    /// Unit orientation of the predicted state.
    pub orientation: S::Buf<Quat>,
    /// Lab angular velocity of the predicted state \[rad/s\].
    pub omega: S::Buf<Vec3>,
    /// Velocity of the predicted state \[m/s\].
    pub velocity: S::Buf<Vec3>,
    /// Total force at the last evaluation \[N\].
    pub force: S::Buf<Vec3>,
    /// Total torque at the last evaluation \[N m\].
    pub torque: S::Buf<Vec3>,
    /// Per-particle energy and power terms of the last evaluation.
    pub terms: S::Buf<ParticleTerms>,
    /// Beam incidence: `beam_rows\[p\]..beam_rows\[p + 1\]` in `beam_incidence`.
    pub beam_rows: S::Buf<u32>,
    /// Beam incidence entries: beam position * 2 + end (0 = i, 1 = j).
    pub beam_incidence: S::Buf<u32>,
    /// The live beams' axes and law constants in blocks of four beams, in
    /// the live order (beam k in lane k % 4 of block k / 4).
    pub beam_blocks: S::Buf<BeamBlock>,
    /// Contact incidence: `contact_rows\[p\]..contact_rows\[p + 1\]` in
    /// `contact_incidence`.
    pub contact_rows: S::Buf<u32>,
    /// Contact incidence entries: contact * 2 + side (0 = i, 1 = j).
    pub contact_incidence: S::Buf<u32>,
    /// Bonded-overlap table: `overlap_rows\[i\]..overlap_rows\[i + 1\]` lists
    /// the bonded partners j > i with an initial overlap.
    pub overlap_rows: S::Buf<u32>,
    /// Bonded-overlap partner.
    pub overlap_partner: S::Buf<u32>,
    /// Bonded-overlap xi0 \[m\].
    pub overlap_xi0: S::Buf<f64>,
    /// The loads on the two ends of each live beam ([`EndLoads`]).
    pub beam_load: S::Buf<EndLoads>,
    /// Elastic energy of each live beam \[J\].
    pub beam_energy: S::Buf<f64>,
    /// 0, or the [`crate::BreakMode`] of a beam that broke in this step.
    pub beam_break: S::Buf<u8>,
    /// First particle of each contact.
    pub contact_i: S::Buf<u32>,
    /// Second particle of each contact.
    pub contact_j: S::Buf<u32>,
    /// Initial overlap of each contact \[m\].
    pub contact_xi0: S::Buf<f64>,
    /// The loads on the two sides of each contact ([`EndLoads`]).
    pub contact_load: S::Buf<EndLoads>,
    /// Elastic energy of each contact \[J\].
    pub contact_energy: S::Buf<f64>,
    /// Power dissipated in each contact \[W\].
    pub contact_power: S::Buf<f64>,
    /// Tangential spring of each contact after this evaluation (the
    /// Cundall-Strack law; zero under the history-free one) \[m\].
    pub contact_spring: S::Buf<Vec3>,
    /// That spring's energy \[J\].
    pub contact_spring_energy: S::Buf<f64>,
    /// Grid bucket of each particle.
    pub grid_bucket: S::Buf<u32>,
    /// Grid bucket ends (buckets + 1 entries).
    pub grid_start: S::Buf<u32>,
    /// Particles sorted by bucket.
    pub grid_sorted: S::Buf<u32>,
    /// Grid cell key of each particle ([`crate::grid::key`]).
    pub grid_cell: S::Buf<u64>,
    /// The contact neighbour list.
    pub neighbours: S::Buf<Neighbour>,
    /// The list's pairs as a build finds them, before they are sorted into
    /// `neighbours` ([`crate::contacts::pair_word`]; as long as it).
    pub list_pairs: S::Buf<u64>,
    /// The end of each particle's row in `neighbours`, while it is built.
    pub list_ends: S::Buf<u32>,
    /// Positions when the neighbour list was built \[m\].
    pub x_ref: S::Buf<Vec3>,
    /// State saved while priming probes one step ahead.
    pub save: S::Buf<Saved>,
}

impl<S: Allocate> Scratch<S> {
    /// Scratch for `cap`.
    pub fn allocate(cap: &Capacity) -> Self {
        let (n, b, c) = (cap.particles, cap.beams, cap.contacts);
        let h = cap.grid_buckets.max(1).next_power_of_two();
        let z = Vec3::zeros();
        Self {
            orientation: S::filled(n, Quat::identity()),
            omega: S::filled(n, z),
            velocity: S::filled(n, z),
            force: S::filled(n, z),
            torque: S::filled(n, z),
            terms: S::filled(n, ParticleTerms::ZERO),
            beam_rows: S::filled(n + 1, 0),
            beam_incidence: S::filled(2 * b, 0),
            beam_blocks: S::filled(b.div_ceil(4), BeamBlock::ZERO),
            contact_rows: S::filled(n + 1, 0),
            contact_incidence: S::filled(2 * c, 0),
            overlap_rows: S::filled(n + 1, 0),
            overlap_partner: S::filled(b, 0),
            overlap_xi0: S::filled(b, 0.0),
            beam_load: S::filled(b, [[z; 2]; 2]),
            beam_energy: S::filled(b, 0.0),
            beam_break: S::filled(b, 0),
            contact_i: S::filled(c, 0),
            contact_j: S::filled(c, 0),
            contact_xi0: S::filled(c, 0.0),
            contact_load: S::filled(c, [[z; 2]; 2]),
            contact_energy: S::filled(c, 0.0),
            contact_power: S::filled(c, 0.0),
            contact_spring: S::filled(c, z),
            contact_spring_energy: S::filled(c, 0.0),
            grid_bucket: S::filled(n, 0),
            grid_start: S::filled(h + 1, 0),
            grid_sorted: S::filled(n, 0),
            grid_cell: S::filled(n, 0),
            neighbours: S::filled(cap.neighbours, Neighbour::EMPTY),
            list_pairs: S::filled(cap.neighbours, 0),
            list_ends: S::filled(n, 0),
            x_ref: S::filled(n, z),
            save: S::filled(n, Saved::ZERO),
        }
    }
}

impl<S: Storage> Scratch<S> {
    /// The capacity these buffers serve, or the first inconsistent length.
    pub(super) fn capacity(&self, events: usize) -> Result<Capacity, KernelError> {
        use crate::sets::check_len;
        let n = self.orientation.as_ref().len();
        let b = self.beam_energy.as_ref().len();
        let c = self.contact_i.as_ref().len();
        let h = self.grid_start.as_ref().len().saturating_sub(1);
        if !h.is_power_of_two() {
            return Err(KernelError::BadParameter { name: "grid buckets (power of two)", value: h as f64 });
        }
        if b > MAX_ITEMS || c > MAX_ITEMS {
            return Err(KernelError::BadParameter {
                name: "beam or contact capacity (at most 357,913,941)",
                value: b.max(c) as f64,
            });
        }
        for (what, expected, found) in [
            ("scratch.omega", n, self.omega.as_ref().len()),
            ("scratch.velocity", n, self.velocity.as_ref().len()),
            ("scratch.force", n, self.force.as_ref().len()),
            ("scratch.torque", n, self.torque.as_ref().len()),
            ("scratch.terms", n, self.terms.as_ref().len()),
            ("scratch.beam_rows", n + 1, self.beam_rows.as_ref().len()),
            ("scratch.beam_incidence", 2 * b, self.beam_incidence.as_ref().len()),
            ("scratch.beam_blocks", b.div_ceil(4), self.beam_blocks.as_ref().len()),
            ("scratch.contact_rows", n + 1, self.contact_rows.as_ref().len()),
            ("scratch.contact_incidence", 2 * c, self.contact_incidence.as_ref().len()),
            ("scratch.overlap_rows", n + 1, self.overlap_rows.as_ref().len()),
            ("scratch.overlap_partner", b, self.overlap_partner.as_ref().len()),
            ("scratch.overlap_xi0", b, self.overlap_xi0.as_ref().len()),
            ("scratch.beam_load", b, self.beam_load.as_ref().len()),
            ("scratch.beam_break", b, self.beam_break.as_ref().len()),
            ("scratch.contact_j", c, self.contact_j.as_ref().len()),
            ("scratch.contact_xi0", c, self.contact_xi0.as_ref().len()),
            ("scratch.contact_load", c, self.contact_load.as_ref().len()),
            ("scratch.contact_energy", c, self.contact_energy.as_ref().len()),
            ("scratch.contact_power", c, self.contact_power.as_ref().len()),
            ("scratch.contact_spring", c, self.contact_spring.as_ref().len()),
            ("scratch.contact_spring_energy", c, self.contact_spring_energy.as_ref().len()),
            ("scratch.grid_bucket", n, self.grid_bucket.as_ref().len()),
            ("scratch.grid_sorted", n, self.grid_sorted.as_ref().len()),
            ("scratch.grid_cell", n, self.grid_cell.as_ref().len()),
            ("scratch.list_pairs", self.neighbours.as_ref().len(), self.list_pairs.as_ref().len()),
            ("scratch.list_ends", n, self.list_ends.as_ref().len()),
            ("scratch.x_ref", n, self.x_ref.as_ref().len()),
            ("scratch.save", n, self.save.as_ref().len()),
        ] {
            check_len(what, expected, found)?;
        }
        Ok(Capacity {
            particles: n,
            beams: b,
            contacts: c,
            neighbours: self.neighbours.as_ref().len(),
            events,
            grid_buckets: h,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::{END_WORDS, MAX_ITEMS, incidence_entry, incidence_item};

    /// An entry gives back its item and end, and is where that end's load
    /// starts in the flattened loads, up to the last item that fits.
    #[test]
    fn an_incidence_entry_is_its_ends_load_offset_and_gives_it_back() {
        for k in [0, 1, 2, 1000, MAX_ITEMS - 1] {
            for end in [0, 1] {
                let e = incidence_entry(k, end);
                assert_eq!(e as usize, (2 * k + end) * END_WORDS);
                assert_eq!(incidence_item(e), (k, end));
            }
        }
        assert!(((2 * MAX_ITEMS - 1) * END_WORDS) as u64 + END_WORDS as u64 <= 1 << 32);
        // The figure `Scratch::capacity`'s error names.
        assert_eq!(MAX_ITEMS, 357_913_941);
    }
}
