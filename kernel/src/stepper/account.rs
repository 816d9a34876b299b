//! Phase 7: energy sums in index order, the clock and compaction.

use crate::params::Model;
use crate::state::State;
use crate::storage::Storage;

use super::{Mode, StepReport, Stepper};

impl<S: Storage> Stepper<S> {
    /// Phase 7.
    /// `released`: the energy of the beams broken in this step; `ended`: of
    /// the friction springs of contacts that ended in it \[J\].
    pub(super) fn account(
        &mut self,
        model: &Model,
        state: &mut State<S>,
        mode: Mode,
        released: f64,
        ended: f64,
    ) -> StepReport {
        let n = state.particles.len();
        let mut e = state.energy;
        let mut sums = super::ParticleTerms::default();
        let mut plate_contacts = 0;
        for t in &self.s.terms.as_ref()[..n] {
            sums.kinetic_translational += t.kinetic_translational;
            sums.kinetic_rotational += t.kinetic_rotational;
            sums.plate_energy += t.plate_energy;
            sums.field_energy += t.field_energy;
            sums.plate_power += t.plate_power;
            sums.global_power += t.global_power;
            sums.boundary_power += t.boundary_power;
            sums.plate_force += t.plate_force;
            plate_contacts += (t.plate_force != 0.0) as usize;
        }
        // The beams' and contacts' sums came with the corrector
        // (`ForceSums`, over the same `live` beams and contacts).
        let ForceSums { beam_elastic: beam_u, contact_elastic: contact_u, contact_power: contact_p, contacts } =
            self.force_sums;
        e.kinetic_translational = sums.kinetic_translational;
        e.kinetic_rotational = sums.kinetic_rotational;
        e.beam_elastic = beam_u;
        e.contact_elastic = contact_u;
        e.plate_elastic = sums.plate_energy;
        e.field_potential = sums.field_energy;
        let p_diss = contact_p + sums.plate_power;
        let p_glob = sums.global_power;
        let p_bnd = sums.boundary_power;
        let dt = model.dt;
        if mode == Mode::Step {
            e.dissipated_contacts += 0.5 * dt * (e.last_dissipation_power + p_diss) + ended;
            e.dissipated_global += 0.5 * dt * (e.last_global_power + p_glob);
            e.boundary_work += 0.5 * dt * (e.last_boundary_power + p_bnd);
            e.released_breaking += released;
            state.clock.step += 1;
            state.clock.time += dt;
        }
        e.last_dissipation_power = p_diss;
        e.last_global_power = p_glob;
        e.last_boundary_power = p_bnd;
        state.energy = e;
        state.beams.compact(false);
        StepReport {
            step: state.clock.step,
            time: state.clock.time,
            broken: 0,
            contacts,
            plate_contacts,
            plate_force: sums.plate_force,
            events_lost: 0,
            energy: e,
        }
    }
}

/// The sums over the beams and contacts that the account reports: each in
/// index order, so the same bits whoever sums them. The corrector's phase
/// forms them beside its own tasks ([`super::tasks::run_beside`]): they read
/// only what the force phases wrote.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct ForceSums {
    /// The intact beams' elastic energy \[J\].
    pub beam_elastic: f64,
    /// The contacts' elastic energy \[J\].
    pub contact_elastic: f64,
    /// The contacts' dissipated power \[W\].
    pub contact_power: f64,
    /// The contacts with a positive energy.
    pub contacts: usize,
}

/// The job that forms [`ForceSums`]: the beams' energies and break codes of
/// this step (0: intact), the contacts' energies and powers.
pub(super) struct SumJob<'a> {
    pub beam_energy: &'a [f64],
    pub beam_break: &'a [u8],
    pub contact_energy: &'a [f64],
    pub contact_power: &'a [f64],
    pub sums: ForceSums,
}

impl SumJob<'_> {
    pub(super) fn sum(&mut self) {
        let mut beam_u = 0.0;
        for (u, st) in self.beam_energy.iter().zip(self.beam_break) {
            if *st == 0 {
                beam_u += u;
            }
        }
        let (mut contact_u, mut contact_p) = (0.0, 0.0);
        let mut contacts = 0;
        for (u, p) in self.contact_energy.iter().zip(self.contact_power) {
            contact_u += u;
            contact_p += p;
            contacts += (*u > 0.0) as usize;
        }
        self.sums = ForceSums { beam_elastic: beam_u, contact_elastic: contact_u, contact_power: contact_p, contacts };
    }
}
