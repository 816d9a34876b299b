//! Every reader of outside bytes against random bytes, truncations at every
//! length of a small valid file, and single-byte mutations: it never
//! panics, never makes an allocation out of proportion to its input (a
//! length field of 2^60 is an error, not an allocation), and refuses bad
//! input with a one-line error.
//!
//! The binary files end in a checksum, which refuses almost every mutation
//! at once; so each binary case is also tried with the checksum recomputed,
//! which takes the bytes through the whole parser.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use proptest::prelude::*;
use shatter_host::analysis::folder::REALIZATION_FILE;
use shatter_host::analysis::{BrokenBeam, Fragment, Realization};
use shatter_host::cli::analyze::{AnalyzeArgs, run as analyze};
use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactStop, checkpoint, fcc_sphere};
use shatter_host::material::MaterialFile;
use shatter_host::parallel::Rayon;
use shatter_host::specimen::file::{self as specimen_file, fnv1a64};
use shatter_host::specimen::{Specimen, SpecimenParams};
use shatter_host::sweep::plan::{Plan, load_manifest};

thread_local! {
    /// The largest single allocation of this thread since [`check`] reset
    /// it \[bytes\] (per thread: the tests run in parallel).
    static PEAK: Cell<usize> = const { Cell::new(0) };
}

fn record(size: usize) {
    // `try_with`: the allocator also runs while thread-locals are torn down.
    let _ = PEAK.try_with(|p| p.set(p.get().max(size)));
}

struct Counting;

// SAFETY: forwards to the system allocator; only records sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: the caller's layout, passed on unchanged.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: `ptr` came from `alloc` above with this layout.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: as `alloc` and `dealloc`.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static ALLOC: Counting = Counting;

/// Allocations a reader may make per input byte, plus a fixed allowance:
/// a checkpoint holds capacities (arenas and scratch larger than its
/// contents), which its reader bounds at 8 entries per input byte; the
/// valid 18 kB checkpoint allocates 1.3 MB at most.
const BYTES_PER_INPUT_BYTE: usize = 256;
const FIXED_ALLOWANCE: usize = 1 << 20;

/// Runs `read` on `input` and checks the outcome: no panic (a panic fails
/// the test), no allocation out of proportion, and an error of one line.
fn check<T>(what: &str, input: &[u8], read: impl FnOnce(&[u8]) -> Result<T, String>) -> bool {
    PEAK.with(|p| p.set(0));
    let result = read(input);
    let peak = PEAK.with(Cell::get);
    assert!(
        peak <= FIXED_ALLOWANCE + BYTES_PER_INPUT_BYTE * input.len(),
        "{what}: an allocation of {peak} bytes for {} input bytes",
        input.len()
    );
    match result {
        Ok(_) => true,
        Err(e) => {
            assert!(!e.is_empty() && !e.contains('\n'), "{what}: the error is not one line: {e:?}");
            false
        }
    }
}

/// `bytes` with its trailing FNV-1a 64 checksum recomputed (both binary
/// formats end in one).
fn rehashed(bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    if b.len() >= 8 {
        let n = b.len() - 8;
        let h = fnv1a64(&b[..n]);
        b[n..].copy_from_slice(&h.to_le_bytes());
    }
    b
}

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("readers").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).expect("scratch folder");
    d
}

// ---------------------------------------------------------------- specimens

/// A small valid specimen: the 2 mm fcc stand-in.
fn specimen_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let s = fcc_sphere(2e-3, 7);
        let specimen =
            Specimen { params: SpecimenParams::small(), particles: s.particles, beams: s.beams, report: None };
        specimen_file::to_bytes(&specimen)
    })
}

fn read_specimen(b: &[u8]) -> Result<Specimen, String> {
    specimen_file::from_bytes(b).map_err(|e| e.to_string())
}

// -------------------------------------------------------------- checkpoints

/// A small valid checkpoint: the 2 mm fcc sphere after a few steps.
fn checkpoint_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let s = fcc_sphere(2e-3, 7);
        let exec = Rayon::new(1).expect("thread pool");
        let out = scratch("checkpoint-source");
        let config = ImpactConfig {
            velocity_m_s: 120.0,
            gap_m: 0.0,
            stop: ImpactStop { quiet_time_s: 20e-6, max_time_s: 150e-6, ..ImpactStop::default() },
            pictures: false,
            progress: false,
            out_dir: out.clone(),
            ..Default::default()
        };
        let mut run = ImpactRun::new(config, &s, &exec).expect("the run starts");
        for _ in 0..20 {
            run.step(&exec).expect("step");
        }
        checkpoint::save(&run, &out.join(checkpoint::DIR)).expect("save");
        std::fs::read(checkpoint::path_in(&out)).expect("read back")
    })
}

fn read_checkpoint(b: &[u8]) -> Result<ImpactRun, String> {
    checkpoint::from_bytes(b)
}

// --------------------------------------------------------- the JSON readers

/// `sweep.json` and `plan.json` of a sweep folder, as `shatter sweep
/// --slurm` writes them (it runs nothing).
fn sweep_files() -> &'static (Vec<u8>, Vec<u8>) {
    static B: OnceLock<(Vec<u8>, Vec<u8>)> = OnceLock::new();
    B.get_or_init(|| {
        let dir = scratch("sweep-source");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_shatter"))
            .args(["sweep", "--velocities", "100,110", "--realizations", "2", "--slurm", "--out"])
            .arg(&dir)
            .env("CI", "true")
            .output()
            .expect("the binary runs");
        assert!(out.status.success(), "sweep --slurm: {}", String::from_utf8_lossy(&out.stderr));
        let read = |f: &str| std::fs::read(dir.join(f)).expect("sweep file");
        (read("sweep.json"), read("plan.json"))
    })
}

/// A folder holding `file` with `bytes`, one per reader and thread (the
/// tests run in parallel).
fn folder_with(name: &str, file: &str, bytes: &[u8]) -> PathBuf {
    let thread = format!("{:?}", std::thread::current().id()).replace(|c: char| !c.is_ascii_alphanumeric(), "");
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("readers").join(format!("{name}-{thread}"));
    std::fs::create_dir_all(&d).expect("folder");
    std::fs::write(d.join(file), bytes).expect("write");
    d
}

fn read_manifest(b: &[u8]) -> Result<(), String> {
    load_manifest(&folder_with("manifest", "sweep.json", b)).map(|_| ())
}

fn read_plan(b: &[u8]) -> Result<(), String> {
    let plan = Plan::load(&folder_with("plan", "plan.json", b))?;
    plan.task(0).map(|_| ())
}

fn realization_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| {
        let fragment = |mass_kg: f64, particle_count: u64, x: f64| Fragment {
            mass_kg,
            particle_count,
            centre_of_mass_m: [x, 0.0, 1e-3],
            velocity_m_s: [1.0, 0.0, 2.0],
            equivalent_diameter_m: 1e-3 * (mass_kg / 1e-6).cbrt(),
        };
        let beam = |beam: u32, a: f64| BrokenBeam {
            beam,
            time_s: 1e-6 * beam as f64,
            midpoint_m: [a.cos() * 1e-3, a.sin() * 1e-3, 0.0],
            initial_midpoint_m: [a.cos() * 1e-3, a.sin() * 1e-3, 0.0],
        };
        let r = Realization {
            velocity_m_s: 120.0,
            seed: Some(3),
            particles: 10,
            total_mass_kg: 1e-5,
            specimen_diameter_m: 3e-3,
            specimen_centre_m: [0.0, 0.0, 1.5e-3],
            fragments: vec![fragment(6e-6, 6, 0.0), fragment(3e-6, 3, 1e-3), fragment(1e-6, 1, -1e-3)],
            broken_beams: (0..6).map(|k| beam(k, k as f64)).collect(),
        };
        serde_json::to_vec_pretty(&r).expect("serialises")
    })
}

fn read_realization(b: &[u8]) -> Result<(), String> {
    let dir = folder_with("realization", REALIZATION_FILE, b);
    let args = AnalyzeArgs { dir: dir.clone(), config: None, out: Some(dir.join("out")), no_plots: true };
    analyze(&args).map(|_| ())
}

fn material_bytes() -> &'static [u8] {
    static B: OnceLock<Vec<u8>> = OnceLock::new();
    B.get_or_init(|| serde_json::to_vec_pretty(&MaterialFile::default()).expect("serialises"))
}

fn read_material(b: &[u8]) -> Result<(), String> {
    let dir = folder_with("material", "material.json", b);
    MaterialFile::load(&dir.join("material.json")).map(|_| ())
}

// -------------------------------------------------------------------- tests

type Reader = fn(&[u8]) -> Result<(), String>;

fn readers() -> Vec<(&'static str, &'static [u8], Reader, bool)> {
    let (manifest, plan) = sweep_files();
    vec![
        ("specimen file", specimen_bytes(), |b| read_specimen(b).map(|_| ()), true),
        ("checkpoint", checkpoint_bytes(), |b| read_checkpoint(b).map(|_| ()), true),
        ("sweep.json", manifest, read_manifest, false),
        ("plan.json", plan, read_plan, false),
        ("realization.json", realization_bytes(), read_realization, false),
        ("material file", material_bytes(), read_material, false),
    ]
}

#[test]
fn the_checks_can_fail() {
    let huge =
        std::panic::catch_unwind(|| check("huge", b"12", |_| Ok::<_, String>(Vec::<u8>::with_capacity(64 << 20))));
    assert!(huge.is_err(), "a 64 MB allocation for 2 bytes passed");
    let two_lines = std::panic::catch_unwind(|| check("two lines", b"", |_| Err::<(), _>("a\nb".to_string())));
    assert!(two_lines.is_err(), "a two-line error passed");
}

#[test]
fn the_valid_files_are_read() {
    for (what, bytes, read, _) in readers() {
        assert!(check(what, bytes, read), "{what}: the valid file is refused");
    }
}

#[test]
fn every_truncation_is_refused() {
    for (what, bytes, read, binary) in readers() {
        for n in 0..bytes.len() {
            let cut = &bytes[..n];
            // A JSON file cut after its last brace is still the whole file.
            let whole = cut.iter().all(u8::is_ascii_whitespace) || bytes[n..].iter().all(u8::is_ascii_whitespace);
            assert!(!check(what, cut, read) || whole, "{what}: the file cut to {n} bytes is accepted");
            if binary {
                check(what, &rehashed(cut), read);
            }
        }
    }
}

#[test]
fn a_huge_count_anywhere_is_an_error_not_an_allocation() {
    for (what, bytes, read, binary) in readers() {
        if !binary {
            continue;
        }
        for at in 0..bytes.len().saturating_sub(16) {
            let mut b = bytes.to_vec();
            b[at..at + 8].copy_from_slice(&(1u64 << 60).to_le_bytes());
            check(what, &rehashed(&b), read);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    #[test]
    fn random_bytes_are_refused(bytes in proptest::collection::vec(any::<u8>(), 0..2048)) {
        for (what, valid, read, binary) in readers() {
            prop_assert!(!check(what, &bytes, read) || bytes == valid);
            if binary {
                // The right magic and version, then noise.
                let mut b = valid[..12].to_vec();
                b.extend_from_slice(&bytes);
                check(what, &rehashed(&b), read);
            }
        }
    }

    #[test]
    fn single_byte_mutations_never_panic(at in any::<prop::sample::Index>(), value in any::<u8>()) {
        for (what, valid, read, binary) in readers() {
            let mut b = valid.to_vec();
            let k = at.index(b.len());
            b[k] = value;
            let accepted = check(what, &b, read);
            if binary {
                prop_assert!(!accepted || b == valid, "{}: a mutated file passed its checksum", what);
                check(what, &rehashed(&b), read);
            }
        }
    }
}
