//! Energy bookkeeping: what is kinetic, what is stored, and what has left
//! through damping, friction and breaking. In a closed system
//! kinetic + stored + dissipated + released - boundary_work stays constant
//! to integration accuracy.

/// The energy terms of a system after a step \[J\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EnergyLedger {
    /// Translational kinetic energy sum 1/2 m v^2 \[J\].
    pub kinetic_translational: f64,
    /// Rotational kinetic energy sum 1/2 I omega^2 \[J\].
    pub kinetic_rotational: f64,
    /// Elastic energy of the intact beams \[J\].
    pub beam_elastic: f64,
    /// Elastic (Hertz) energy of particle-particle contacts \[J\].
    pub contact_elastic: f64,
    /// Elastic (Hertz) energy of particle-plate contacts \[J\].
    pub plate_elastic: f64,
    /// Potential energy in the central field (preparation only) \[J\].
    pub field_potential: f64,
    /// Work dissipated by contact damping and friction, accumulated \[J\].
    pub dissipated_contacts: f64,
    /// Work dissipated by the global damping of the preparation field,
    /// accumulated \[J\].
    pub dissipated_global: f64,
    /// Elastic energy carried away by broken beams, accumulated \[J\].
    pub released_breaking: f64,
    /// Work done on the system by prescribed-velocity particles,
    /// accumulated \[J\].
    pub boundary_work: f64,
    /// Dissipation power at the last force evaluation \[W\] (for the
    /// trapezoidal rule).
    pub last_dissipation_power: f64,
    /// Global damping power at the last force evaluation \[W\].
    pub last_global_power: f64,
    /// Boundary power at the last force evaluation \[W\].
    pub last_boundary_power: f64,
}

impl EnergyLedger {
    /// Kinetic energy \[J\].
    pub fn kinetic(&self) -> f64 {
        self.kinetic_translational + self.kinetic_rotational
    }

    /// Stored (elastic and field) energy \[J\].
    pub fn stored(&self) -> f64 {
        self.beam_elastic + self.contact_elastic + self.plate_elastic + self.field_potential
    }

    /// Energy that has left the mechanical system \[J\].
    pub fn dissipated(&self) -> f64 {
        self.dissipated_contacts + self.dissipated_global
    }

    /// kinetic + stored + dissipated + released - boundary work \[J\]: constant
    /// to integration accuracy.
    pub fn total(&self) -> f64 {
        self.kinetic() + self.stored() + self.dissipated() + self.released_breaking - self.boundary_work
    }
}
