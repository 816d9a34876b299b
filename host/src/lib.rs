//! # shatter-host
//!
//! Everything around the kernel that needs an operating system: memory for
//! the kernel's arenas ([`storage`]), threads ([`parallel`]), and, in later
//! modules, specimen generation, impacts, sweeps and analysis.

pub mod delaunay;
pub mod parallel;
pub mod simulation;
pub mod storage;
