//! Runs `tests/wasm.test.mjs` under Node against the WASM build, with the
//! host's hashes as the expected values: of the cube, and of the page's
//! impact (`viz/web/specimen.json` set up by `viz/web/impact.mjs`) against
//! the same impact set up by the host as `shatter impact` does. The
//! kernel's determinism across platforms. Opt-in, because the module must be built first and a
//! stale one would fail: `scripts/test` builds it and sets `SHATTER_WASM`
//! (the path of `shatter_capi.wasm`); without it this test only says so.

mod cube;

use std::path::Path;
use std::process::Command;

use shatter_host::impact::ImpactSpecimen;
use shatter_host::material::{self, Material, Purpose, Readings};
use shatter_host::simulation::{Simulation, state_hash};
use shatter_kernel::Serial;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};

/// Impact speed \[m/s\], plate gap \[m\], time step \[s\] and steps of the
/// specimen test (passed to Node; the same as `scripts/test-web`'s page
/// run, which compares its hash with the one printed here).
const SPEED: f64 = 150.0;
const GAP: f64 = 5e-6;
const DT: f64 = 1e-8;
const IMPACT_STEPS: u64 = 3000;

/// The page's specimen as the host's impact input: beams referenced to the
/// stored state (as the exporter guarantees).
fn page_specimen() -> ImpactSpecimen {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../viz/web/specimen.json");
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let v: serde_json::Value = serde_json::from_str(&text).expect("specimen.json is JSON");
    let f = |key: &str, field: &str| -> Vec<f64> {
        v[key][field].as_array().expect(field).iter().map(|x| x.as_f64().expect("a number")).collect()
    };
    let (x, q, r, m, inertia) = (
        f("particles", "position"),
        f("particles", "orientation"),
        f("particles", "radius"),
        f("particles", "mass"),
        f("particles", "inertia"),
    );
    let particles: Vec<ParticleInit> = (0..r.len())
        .map(|i| ParticleInit {
            position: Vec3::new(x[3 * i], x[3 * i + 1], x[3 * i + 2]),
            velocity: Vec3::zeros(),
            orientation: Quat::new(q[4 * i], q[4 * i + 1], q[4 * i + 2], q[4 * i + 3]),
            angular_velocity: Vec3::zeros(),
            radius: r[i],
            mass: m[i],
            inertia: inertia[i],
            group: 0,
        })
        .collect();
    let (bi, bj, eps, theta) = (f("beams", "i"), f("beams", "j"), f("beams", "eps_th"), f("beams", "theta_th"));
    let beams = (0..bi.len())
        .map(|k| {
            let (a, b) = (&particles[bi[k] as usize], &particles[bj[k] as usize]);
            let reference =
                BeamReference::from_state(a.position, b.position, a.orientation, b.orientation, a.radius, b.radius);
            BeamInit { i: bi[k] as u32, j: bj[k] as u32, reference, eps_th: eps[k], theta_th: theta[k] }
        })
        .collect();
    let material: Material = serde_json::from_value(v["material"].clone()).expect("material");
    ImpactSpecimen { particles, beams, material, volume_m3: 1.0, seed: 0 }
}

/// The host's hash of the page's impact after [`IMPACT_STEPS`] steps, set
/// up as `shatter impact` does (`ImpactRun::new`).
fn page_impact_hash() -> String {
    let s = page_specimen();
    let (placed, _) = s.placed(GAP, SPEED);
    let model = material::model(&s.material, Purpose::Impact { readings: Readings::default() }, DT);
    let mut sim = Simulation::new(model, &placed, &s.beams).expect("the specimen loads");
    sim.run(IMPACT_STEPS, &Serial).expect("the impact steps");
    assert!(sim.state.beams.broken_count() > 0, "the impact breaks beams");
    format!("{:016x}", state_hash(&sim.state))
}

#[test]
fn wasm_cube_matches_the_host_under_node() {
    let Some(wasm) = std::env::var_os("SHATTER_WASM") else {
        eprintln!("SKIP: SHATTER_WASM not set (scripts/test builds the module and sets it)");
        return;
    };
    assert!(Path::new(&wasm).exists(), "SHATTER_WASM={} does not exist", Path::new(&wasm).display());
    let host = cube::host_run(cube::STEPS);
    let expected = format!("{:016x}", state_hash(&host.state));
    let impact = page_impact_hash();
    let test = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/wasm.test.mjs");
    let out = Command::new("node")
        .arg("--test")
        .arg(&test)
        .env("SHATTER_WASM", &wasm)
        .env("SHATTER_EXPECTED_HASH", &expected)
        .env("SHATTER_STEPS", cube::STEPS.to_string())
        .env("SHATTER_IMPACT_HASH", &impact)
        .env("SHATTER_IMPACT", format!("{SPEED} {GAP} {DT} {IMPACT_STEPS}"))
        .output()
        .expect("run `node` (Node 20)");
    let text = format!("{}{}", String::from_utf8_lossy(&out.stdout), String::from_utf8_lossy(&out.stderr));
    println!("native hashes: cube {expected}, page impact {impact}\n{text}");
    assert!(out.status.success(), "node --test failed:\n{text}");
    for hash in [&expected, &impact] {
        assert!(text.contains(&format!("hash {hash}")), "the WASM runs did not report native hash {hash}:\n{text}");
    }
}
