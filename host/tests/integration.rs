//! The host's integration tests, one test binary: each file beside this one
//! is a module (`cargo test -p shatter-host --test integration envelope::`
//! runs one file's tests). One binary instead of one per file: every test
//! binary links the host and its dependencies, and compiling and linking
//! those copies was about half of the suite's build. `readers.rs` keeps its
//! own binary: its counting global allocator must not watch the other
//! tests. A file added here must be declared below (`mod NAME;`), or it is
//! never compiled: `tests/suite.rs` fails when one is missing.

mod analysis_angular;
mod analysis_fits;
mod analysis_fragments;
mod analysis_pipeline;
mod bad_input;
mod calibration;
mod cli_analyze;
mod cli_bench;
mod cli_help;
mod cli_specimen;
mod cli_sweep;
mod committed_files;
mod doc_defaults;
mod envelope;
mod faults;
mod frames_series;
mod impact_cli;
mod impact_failure;
mod impact_run;
mod issue_19_neighbour_skin;
mod issue_19_settled_outcome;
mod issue_32_result_folders;
mod issue_32_stability_guard;
mod report_page;
mod stress_forensics;
mod unwritable_out;
