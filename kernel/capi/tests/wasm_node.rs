//! Runs `tests/wasm.test.mjs` under Node against the WASM build, with the
//! host's hash of the cube as the expected value: the kernel's determinism
//! across platforms. Opt-in, because the module must be built first and a
//! stale one would fail: `scripts/test` builds it and sets `SHATTER_WASM`
//! (the path of `shatter_capi.wasm`); without it this test only says so.

mod cube;

use std::path::Path;
use std::process::Command;

#[test]
fn wasm_cube_matches_the_host_under_node() {
    let Some(wasm) = std::env::var_os("SHATTER_WASM") else {
        eprintln!("SKIP: SHATTER_WASM not set (scripts/test builds the module and sets it)");
        return;
    };
    assert!(Path::new(&wasm).exists(), "SHATTER_WASM={} does not exist", Path::new(&wasm).display());
    let host = cube::host_run(cube::STEPS);
    let expected = format!("{:016x}", shatter_host::simulation::state_hash(&host.state));
    let test = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wasm.test.mjs");
    let out = Command::new("node")
        .arg("--test")
        .arg(&test)
        .env("SHATTER_WASM", &wasm)
        .env("SHATTER_EXPECTED_HASH", &expected)
        .env("SHATTER_STEPS", cube::STEPS.to_string())
        .output()
        .expect("run `node` (Node 20)");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("native hash {expected}\n{text}");
    assert!(out.status.success(), "node --test failed:\n{text}");
    assert!(text.contains(&format!("hash {expected}")), "the WASM run did not report the native hash:\n{text}");
}
