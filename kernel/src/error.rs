//! The kernel's one error type: every failure of a set, a parameter check or
//! a step is a [`KernelError`] value, never a panic.

use core::fmt;

/// Everything that can go wrong in the kernel, as a value.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum KernelError {
    /// Two buffers of one set disagree in length (`what` names the set).
    ArenaMismatch {
        /// The set or buffer at fault.
        what: &'static str,
        /// The length the set expected.
        expected: usize,
        /// The length it got.
        found: usize,
    },
    /// A fixed-capacity arena is full.
    CapacityExceeded {
        /// Which arena (e.g. `"contacts"`).
        what: &'static str,
        /// Its capacity.
        capacity: usize,
    },
    /// A model parameter is out of its physical range.
    BadParameter {
        /// The parameter's name.
        name: &'static str,
        /// Its value.
        value: f64,
    },
    /// A particle or beam refers to a particle index that does not exist.
    BadIndex {
        /// What holds the index.
        what: &'static str,
        /// The index.
        index: usize,
    },
    /// The state became NaN or infinite at this particle.
    NonFinite {
        /// The first particle index with a non-finite position or velocity.
        particle: usize,
        /// The step at which it was detected.
        step: u64,
    },
}

impl fmt::Display for KernelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Self::ArenaMismatch { what, expected, found } => {
                write!(f, "arena `{what}` has length {found}, expected {expected}")
            }
            Self::CapacityExceeded { what, capacity } => {
                write!(f, "arena `{what}` is full (capacity {capacity})")
            }
            Self::BadParameter { name, value } => {
                write!(f, "parameter `{name}` = {value} is out of range")
            }
            Self::BadIndex { what, index } => write!(f, "{what} refers to missing particle {index}"),
            Self::NonFinite { particle, step } => {
                write!(f, "non-finite state at particle {particle} in step {step}")
            }
        }
    }
}

impl core::error::Error for KernelError {}
