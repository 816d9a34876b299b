//! Energy bookkeeping: what is kinetic, what is stored, and what has left
//! through damping, friction and breaking. In a closed system
//! kinetic + stored + dissipated + released - boundary_work stays constant
//! to integration accuracy.

/// One term of the [`EnergyLedger`]: its field name and unit.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Term {
    /// The field's name, e.g. `"beam_elastic"`.
    pub name: &'static str,
    /// `"J"` for an energy, `"W"` for a power.
    pub unit: &'static str,
}

impl Term {
    /// Whether the term is an energy \[J\] (not a power).
    pub fn is_energy(&self) -> bool {
        self.unit == "J"
    }
}

/// Declares the ledger's terms once: the struct, [`EnergyLedger::TERMS`],
/// [`EnergyLedger::values`] and [`EnergyLedger::from_values`] (so every
/// file, checkpoint and recording lists the same terms in one order).
macro_rules! ledger {
    ($( $(#[$meta:meta])* $field:ident [$unit:literal], )+) => {
        /// The energy terms of a system after a step \[J\] (and the powers of
        /// the last force evaluation \[W\] that the trapezoidal sums need).
        #[derive(Clone, Copy, Debug, Default, PartialEq)]
        pub struct EnergyLedger {
            $( $(#[$meta])* pub $field: f64, )+
        }

        /// The number of terms in the [`EnergyLedger`].
        pub const TERM_COUNT: usize = [$(stringify!($field),)+].len();

        impl EnergyLedger {
            /// Every term, in declaration order.
            pub const TERMS: [Term; TERM_COUNT] = [$(Term { name: stringify!($field), unit: $unit },)+];

            /// The terms' values, in the order of [`Self::TERMS`].
            pub fn values(&self) -> [f64; TERM_COUNT] {
                [$(self.$field,)+]
            }

            /// The ledger of `values` (in the order of [`Self::TERMS`]).
            pub fn from_values(values: [f64; TERM_COUNT]) -> Self {
                let [$($field,)+] = values;
                Self { $($field,)+ }
            }
        }
    };
}

ledger! {
    /// Translational kinetic energy sum 1/2 m v^2 \[J\].
    kinetic_translational ["J"],
    /// Rotational kinetic energy sum 1/2 I omega^2 \[J\].
    kinetic_rotational ["J"],
    /// Elastic energy of the intact beams \[J\].
    beam_elastic ["J"],
    /// Elastic (Hertz) energy of particle-particle contacts \[J\].
    contact_elastic ["J"],
    /// Elastic (Hertz) energy of particle-plate contacts \[J\].
    plate_elastic ["J"],
    /// Potential energy in the central field (preparation only) \[J\].
    field_potential ["J"],
    /// Work dissipated by contact damping and friction, accumulated \[J\].
    dissipated_contacts ["J"],
    /// Work dissipated by the global damping of the preparation field,
    /// accumulated \[J\].
    dissipated_global ["J"],
    /// Elastic energy carried away by broken beams, accumulated \[J\].
    released_breaking ["J"],
    /// Work done on the system by prescribed-velocity particles,
    /// accumulated \[J\].
    boundary_work ["J"],
    /// Dissipation power at the last force evaluation \[W\] (for the
    /// trapezoidal rule).
    last_dissipation_power ["W"],
    /// Global damping power at the last force evaluation \[W\].
    last_global_power ["W"],
    /// Boundary power at the last force evaluation \[W\].
    last_boundary_power ["W"],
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
