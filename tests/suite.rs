//! The workspace-level tests, one test binary: each file beside this one is
//! a module (`cargo test -p shatter-suite --test suite determinism::` runs
//! one file's tests). One binary instead of one per file: every test binary
//! links the kernel, the host and their dependencies, and the suite's build
//! spent most of its time compiling and linking those copies.
//! `alloc_free.rs` keeps its own binary: its counting global allocator must
//! not watch the other tests.

mod beam_modes;
mod beam_properties;
mod breaking;
mod codec;
mod delaunay;
mod determinism;
mod doc_tables;
mod energy;
mod friction;
mod gear_integrator;
mod hertz_contacts;
mod kernel_errors;
mod reference;
mod specimen_file;
mod specimen_generation;
mod specimen_metrics;
mod specimen_units;
mod weibull;
