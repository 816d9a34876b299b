//! The C ABI against the host: the cube of `tests/cube/mod.rs` stepped
//! through the ABI (from Rust, and from C compiled with the system `cc`
//! against `include/shatter.h` and the staticlib) ends in the same state
//! hash as `shatter_host::simulation::state_hash`; the header declares
//! exactly the exported functions, with the Rust structs' layout.

mod cube;

use std::mem::{offset_of, size_of};
use std::path::{Path, PathBuf};
use std::process::Command;

use shatter_capi::*;

/// Memory aligned as `shatter_sim_align()` asks.
#[repr(C, align(64))]
#[derive(Clone, Copy)]
struct Block([u8; 64]);

fn ok(s: ShatterStatus) {
    assert_eq!(s, ShatterStatus::Ok);
}

/// The cube through the C ABI, called from Rust.
fn abi_hash(steps: u64) -> (u64, ShatterReport) {
    let ps = cube::particles();
    let bonds = cube::bonds();
    let (np, nb) = (ps.len() as u32, bonds.len() as u32);
    // SAFETY: every pointer below is to a live local of the right type and
    // length; `memory` outlives the handle.
    unsafe {
        let mut bytes = 0;
        ok(shatter_sim_size(np, nb, &mut bytes));
        let mut memory = vec![Block([0; 64]); bytes.div_ceil(64)];
        let mut sim = std::ptr::null_mut();
        ok(shatter_sim_create(memory.as_mut_ptr().cast(), bytes, np, nb, std::ptr::null(), &mut sim));
        let mut particles = Vec::new();
        for p in &ps {
            let mut c = std::mem::zeroed();
            ok(shatter_particle_sphere(p.position.x, p.position.y, p.position.z, cube::RADIUS, cube::DENSITY, &mut c));
            c.velocity[2] = -cube::SPEED;
            particles.push(c);
        }
        ok(shatter_sim_add_particles(sim, particles.as_ptr(), particles.len()));
        let bonds: Vec<ShatterBond> =
            bonds.iter().map(|&(i, j, eps_th, theta_th)| ShatterBond { i, j, eps_th, theta_th }).collect();
        ok(shatter_sim_add_bonds(sim, bonds.as_ptr(), bonds.len()));
        let mut report = ShatterReport::default();
        ok(shatter_sim_step(sim, steps, &mut report));
        let mut hash = 0;
        ok(shatter_sim_state_hash(sim, &mut hash));
        ok(shatter_sim_destroy(sim));
        (hash, report)
    }
}

#[test]
fn abi_from_rust_matches_the_host() {
    let host = cube::host_run(cube::STEPS);
    let (hash, report) = abi_hash(cube::STEPS);
    assert_eq!(hash, shatter_host::simulation::state_hash(&host.state));
    assert_eq!(report.broken as usize, host.state.beams.broken_count());
    assert!(report.broken > 0, "the cube must break some beams");
}

/// The staticlib of this very build: cargo leaves it in `deps/`, next to
/// the test executable (the copy one folder up is from the last plain
/// `cargo build` and may be stale).
fn staticlib() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.with_file_name("libshatter_capi.a")
}

fn compile_cube() -> PathBuf {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let lib = staticlib();
    assert!(lib.exists(), "{} missing: cargo builds it with the lib", lib.display());
    let exe = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("shatter-cube");
    // -ffp-contract=off: no fused multiply-adds in the C side's own
    // arithmetic (the lattice and thresholds), as in Rust.
    let out = Command::new("cc")
        .args(["-std=c11", "-O1", "-Wall", "-Wextra", "-Werror", "-pedantic", "-ffp-contract=off", "-I"])
        .arg(here.join("include"))
        .arg(here.join("tests/cube.c"))
        .arg(&lib)
        .args(["-lm", "-lpthread", "-ldl", "-o"])
        .arg(&exe)
        .output()
        .expect("run the system C compiler `cc`");
    assert!(out.status.success(), "cc failed:\n{}", String::from_utf8_lossy(&out.stderr));
    exe
}

/// Size and field offsets of the ABI structs, keyed as cube.c prints them.
fn rust_layout() -> Vec<(String, usize)> {
    macro_rules! size {
        ($t:ty) => {
            (format!("size {}", stringify!($t)), size_of::<$t>())
        };
    }
    macro_rules! offset {
        ($t:ty, $f:ident) => {
            (format!("offset {}.{}", stringify!($t), stringify!($f)), offset_of!($t, $f))
        };
    }
    vec![
        size!(ShatterModel),
        offset!(ShatterModel, dt),
        offset!(ShatterModel, contact_friction),
        offset!(ShatterModel, plate_poisson_ratio),
        offset!(ShatterModel, plate_enabled),
        offset!(ShatterModel, breaking_enabled),
        size!(ShatterParticle),
        offset!(ShatterParticle, velocity),
        offset!(ShatterParticle, orientation),
        offset!(ShatterParticle, radius),
        offset!(ShatterParticle, inertia),
        offset!(ShatterParticle, group),
        size!(ShatterBeam),
        offset!(ShatterBeam, j),
        offset!(ShatterBeam, eps_th),
        offset!(ShatterBeam, rest_length),
        offset!(ShatterBeam, c_j),
        offset!(ShatterBeam, overlap),
        size!(ShatterBond),
        offset!(ShatterBond, eps_th),
        offset!(ShatterBond, theta_th),
        size!(ShatterReport),
        offset!(ShatterReport, time),
        offset!(ShatterReport, broken_last_call),
        offset!(ShatterReport, plate_force),
        size!(ShatterEnergy),
        offset!(ShatterEnergy, released_breaking),
        offset!(ShatterEnergy, total),
    ]
}

#[test]
fn c_program_matches_the_host() {
    if Command::new("cc").arg("--version").output().is_err() {
        eprintln!("SKIP: no system C compiler `cc`; the C side of the ABI test did not run");
        return;
    }
    let exe = compile_cube();
    let out = Command::new(&exe).arg(cube::STEPS.to_string()).output().expect("run the C cube");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success(), "cube.c failed:\n{stdout}\n{}", String::from_utf8_lossy(&out.stderr));

    let layout: Vec<(String, usize)> = stdout
        .lines()
        .filter(|l| l.starts_with("size ") || l.starts_with("offset "))
        .map(|l| {
            let (key, n) = l.rsplit_once(' ').expect("`key value`");
            (key.to_string(), n.parse().expect("a byte count"))
        })
        .collect();
    assert_eq!(layout, rust_layout(), "shatter.h and the Rust structs disagree");

    let hash = stdout.lines().find_map(|l| l.strip_prefix("hash ")).expect("cube.c prints `hash HEX`");
    let host = cube::host_run(cube::STEPS);
    let expected = format!("{:016x}", shatter_host::simulation::state_hash(&host.state));
    assert_eq!(hash, expected, "C and the host disagree:\n{stdout}");
}

/// `text` without its `/* ... */` comments.
fn strip_comments(text: &str) -> String {
    let mut out = String::new();
    let mut rest = text;
    while let Some(start) = rest.find("/*") {
        out.push_str(&rest[..start]);
        rest = rest[start..].find("*/").map_or("", |end| &rest[start + end + 2..]);
    }
    out + rest
}

/// `shatter_*` names followed by `(` in `text`, each after a `marker`.
fn names(text: &str, marker: &str) -> Vec<String> {
    let mut out: Vec<String> = text
        .split(marker)
        .skip(1)
        .filter_map(|rest| {
            let rest = rest.trim_start();
            let end = rest.find('(')?;
            let name = rest[..end].trim().trim_start_matches('*');
            name.starts_with("shatter_").then(|| name.to_string())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn header_declares_exactly_the_exports() {
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let header = std::fs::read_to_string(here.join("include/shatter.h")).expect("read the header");
    let source = std::fs::read_to_string(here.join("src/lib.rs")).expect("read src/lib.rs");
    let exported = names(&source, "extern \"C\" fn ");
    let declared = names(&strip_comments(&header), " ");
    assert!(exported.len() >= 20, "found only {exported:?}");
    assert_eq!(declared, exported, "include/shatter.h out of step with src/lib.rs");
}
