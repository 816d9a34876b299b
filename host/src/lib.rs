//! # shatter-host
//!
//! Everything around the kernel that needs an operating system: memory for
//! the kernel's arenas ([`storage`]), threads ([`parallel`]), specimens made
//! by the paper's recipe ([`specimen`]), physical quantities on the command
//! line ([`units`]), and impacts, sweeps and analysis.

pub mod analysis;
pub mod bench;
pub mod calibration;
pub mod cli;
pub mod defaults;
pub mod delaunay;
pub mod eigen;
pub mod files;
pub mod impact;
pub mod limits;
pub mod material;
pub mod parallel;
pub mod progress;
pub mod report;
pub mod simulation;
pub mod specimen;
pub mod storage;
pub mod sweep;
pub mod timing;
pub mod units;
