//! # shatter-kernel
//!
//! The allocation-free heart of shatter: a 3D bonded-sphere Discrete Element
//! Method for brittle fragmentation after Wittel, Carmona, Kun & Herrmann
//! (Int. J. Fract. 2008). The model, its equations, units and the reading
//! chosen wherever the paper is open, is `docs/model.md`; the docs here cite
//! its sections by title.
//!
//! * `#!\[no_std\]`, no `alloc`: all state lives in *sets* over arenas that the
//!   caller preallocates ([`Storage`]); the [`Stepper`] owns only scratch.
//! * One force law per module: [`beam`] (co-rotational shear-flexible beam,
//!   "Beam"), [`breaking`] (Eq. 5, "Breaking"), [`weibull`] (thresholds,
//!   Eq. 6), [`hertz`] (Hertz contact with damping and Coulomb-capped
//!   friction, "Contacts"), [`plate`] (the rigid target, "Plate"), [`field`]
//!   (the central field and global damping used while preparing specimens,
//!   "Field"), [`gear`] (the 6-value Gear predictor-corrector with
//!   quaternions, "Integrator").
//! * Errors are values ([`KernelError`]): a full arena, a bad parameter or a
//!   non-finite state never panics.
//! * Parallel without std: the step runs in phases over index ranges through
//!   an [`Executor`] that the host supplies; every reduction runs in a fixed
//!   order, so results are bit-identical for any thread count.
//!
//! SI units throughout: metres, kilograms, seconds, newtons, pascals, joules.
#![no_std]
#![warn(missing_docs)]

pub mod beam;
pub mod beam_lanes;
pub mod breaking;
pub mod codec;
pub mod contact_lanes;
pub mod contacts;
pub mod energy;
pub mod error;
pub mod events;
pub mod exec;
pub mod field;
pub mod gear;
pub mod grid;
pub mod hertz;
mod lanes;
pub mod math;
pub mod params;
pub mod plate;
pub mod sets;
pub mod state;
pub mod stepper;
pub mod storage;
pub mod weibull;

pub use energy::EnergyLedger;
pub use error::KernelError;
pub use events::{BreakEvent, BreakMode, EventBuffer};
pub use exec::{Avx2, BeamPath, Executor, Serial};
pub use math::{Quat, Vec3};
pub use params::Model;
pub use sets::{BeamSet, ContactHistory, ParticleSet};
pub use state::State;
pub use stepper::{Capacity, NoClock, Phase, PhaseClock, StepReport, Stepper};
pub use storage::{Allocate, Borrowed, Storage};
