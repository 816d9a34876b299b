//! Empty on purpose: the crate has a build script only so that its
//! `[build-dependencies]` (Cargo.toml says why) take part in feature
//! resolution.

fn main() {}
