//! The workspace-level tests, one test binary: each file beside this one is
//! a module (`cargo test -p shatter-suite --test suite determinism::` runs
//! one file's tests). One binary instead of one per file: every test binary
//! links the kernel, the host and their dependencies, and compiling and
//! linking those copies was about half of the suite's build. `alloc_free.rs`
//! keeps its own binary: its counting global allocator must not watch the
//! other tests. A file added here or in `host/tests/` must be declared in
//! its package's root (`mod NAME;`), or it is never compiled: the test at
//! the end fails when one is missing.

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

/// Every test file of both packages is compiled: with `autotests = false` a
/// file without its `mod NAME;` line in the package's root would silently
/// never run.
#[test]
fn every_test_file_is_a_module_of_its_binary() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    for (dir, binary, own) in [("tests", "suite", "alloc_free"), ("host/tests", "integration", "readers")] {
        let declared = std::fs::read_to_string(root.join(dir).join(format!("{binary}.rs"))).unwrap();
        for entry in std::fs::read_dir(root.join(dir)).unwrap() {
            let path = entry.unwrap().path();
            let Some(stem) = path.extension().filter(|e| *e == "rs").and(path.file_stem()) else { continue };
            let stem = stem.to_string_lossy();
            if stem != binary && stem != own {
                assert!(
                    declared.contains(&format!("\nmod {stem};\n")),
                    "{dir}/{stem}.rs is not a module of {binary}.rs"
                );
            }
        }
    }
}
