//! Reference-data regression test in the manner of LAMMPS's force-style
//! tests (STYLE.md point 7): a tiny fixed specimen, and a stored reference
//! of its per-particle forces and torques and its energy ledger after
//! priming (step 0) and after 10 steps, plus the positions and orientations
//! after 10 steps, in `tests/data/reference_lattice.txt`.
//!
//! The specimen is an FCC block of 2 x 2 x 2 cells (32 particles, 108
//! unbreakable beams) whose lattice is slightly too dense (so bonded pairs
//! start with an initial overlap xi0), then deformed affinely after its beams
//! took their reference state (so beams carry force and some bonded pairs
//! overlap beyond xi0: particle contacts), given velocities and spins (so
//! damping, friction and rotation enter), and pushed 1.5 µm into the plate.
//!
//! Values are stored as the shortest decimal that parses back to the same
//! f64 (exact), one labelled value per line, so a reviewer reads the diff.
//! A value passes when |got - ref| <= 1e-12 max(|ref|, s), s the largest
//! magnitude of its vector group (e.g. all step-0 forces), so that a small
//! component formed by cancellation of large terms may move by the roundoff of
//! those terms (a reordered but equivalent formula moved them by up to 5e-14 s),
//! while any change of the physics shows. Scalar terms of the ledger use the
//! plain relative bound (a stored 0 must stay exactly 0).
//!
//! After an intended change of the physics, regenerate and review the diff:
//! `UPDATE_REFERENCE=1 cargo test -p shatter-suite --test suite reference::`.

use std::collections::BTreeMap;
use std::path::PathBuf;

use shatter_host::simulation::Simulation;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::{EnergyLedger, Model, Serial, StepReport};
use shatter_suite::{L0, fcc_block};

/// Relative tolerance.
const REL: f64 = 1e-12;
/// Steps between the two snapshots.
const STEPS: u64 = 10;
/// The reference file, relative to the workspace root.
const FILE: &str = "tests/data/reference_lattice.txt";

/// One labelled value.
#[derive(Clone, Debug, PartialEq)]
struct Record {
    label: String,
    value: f64,
    /// Written as an integer.
    count: bool,
}

/// The specimen (see the module docs). Uses only +, -, *, / so that it is
/// built the same on every platform.
fn specimen() -> Simulation {
    let a = std::f64::consts::SQRT_2 * L0 * 0.99;
    let (mut ps, bs) = fcc_block([2, 2, 2], a, 2.0e-6, 1.2 * L0, None, 17, 0.0);
    let n = ps.len() as f64;
    let c = ps.iter().fold(Vec3::zeros(), |s, p| s + p.position) / n;
    // Compression of about 0.6 % with some shear.
    let f = nalgebra::Matrix3::new(0.994, 0.002, 0.0, 0.0, 0.996, 0.001, 0.0015, 0.0, 0.992);
    for p in &mut ps {
        p.position = c + f * (p.position - c);
    }
    let zmin = ps.iter().map(|p| p.position.z - p.radius).fold(f64::INFINITY, f64::min);
    for (i, p) in ps.iter_mut().enumerate() {
        p.position.z += -1.5e-6 - zmin;
        let k = |m: usize, off: f64| (i % m) as f64 - off;
        p.orientation = Quat::new(1.0, 2e-3 * k(3, 1.0), 1e-3 * k(5, 2.0), 1.5e-3 * k(4, 1.5));
        p.velocity = Vec3::new(0.3 * k(3, 1.0), -0.2 * k(4, 1.5), -3.0);
        p.angular_velocity = Vec3::new(200.0 * k(5, 2.0), -150.0 * k(3, 1.0), 100.0 * k(2, 0.5));
    }
    Simulation::new(Model::default(), &ps, &bs).expect("valid specimen")
}

fn push(out: &mut Vec<Record>, label: String, value: f64) {
    out.push(Record { label, value, count: false });
}

fn push_count(out: &mut Vec<Record>, label: String, value: usize) {
    out.push(Record { label, value: value as f64, count: true });
}

fn push_vectors(out: &mut Vec<Record>, prefix: &str, what: &str, vs: &[Vec3]) {
    for (i, v) in vs.iter().enumerate() {
        for (axis, x) in ["x", "y", "z"].iter().zip(v.iter()) {
            push(out, format!("{prefix}.{what}[{i}].{axis}"), *x);
        }
    }
}

fn push_ledger(out: &mut Vec<Record>, prefix: &str, e: &EnergyLedger) {
    for (term, v) in EnergyLedger::TERMS.iter().zip(e.values()) {
        let name = term.name;
        push(out, format!("{prefix}.energy.{name}"), v);
    }
}

fn push_snapshot(out: &mut Vec<Record>, prefix: &str, sim: &Simulation, r: &StepReport) {
    push_count(out, format!("{prefix}.contacts"), r.contacts);
    push_count(out, format!("{prefix}.plate_contacts"), r.plate_contacts);
    push(out, format!("{prefix}.plate_force"), r.plate_force);
    push_ledger(out, prefix, &r.energy);
    let n = sim.state.particles.len();
    push_vectors(out, prefix, "force", &sim.stepper.forces()[..n]);
    push_vectors(out, prefix, "torque", &sim.stepper.torques()[..n]);
}

/// Runs the specimen and records everything the reference holds.
fn compute() -> Vec<Record> {
    let mut sim = specimen();
    let mut out = Vec::new();
    push_count(&mut out, "specimen.particles".into(), sim.state.particles.len());
    push_count(&mut out, "specimen.beams".into(), sim.state.beams.len());
    let r0 = sim.stepper.prime(&sim.model, &mut sim.state, &Serial).expect("priming");
    push_snapshot(&mut out, "step0", &sim, &r0);
    let mut r = r0;
    for _ in 0..STEPS {
        r = sim.step(&Serial).expect("step");
    }
    let p = &sim.state.particles;
    push_count(&mut out, format!("step{STEPS}.broken_beams"), sim.state.beams.broken_count());
    push_snapshot(&mut out, &format!("step{STEPS}"), &sim, &r);
    push_vectors(&mut out, &format!("step{STEPS}"), "position", p.positions());
    for i in 0..p.len() {
        let q = p.orientation(i);
        for (c, v) in ["w", "i", "j", "k"].iter().zip([q.w, q.i, q.j, q.k]) {
            push(&mut out, format!("step{STEPS}.orientation[{i}].{c}"), v);
        }
    }
    out
}

fn render(records: &[Record]) -> String {
    let mut s = String::new();
    s.push_str("# Reference data of tests/reference.rs: forces [N], torques [N m] and energy\n");
    s.push_str("# ledger [J, W] of a deformed, spinning 2x2x2-cell FCC block pressed into the\n");
    s.push_str("# plate, after priming (step0) and after 10 steps (step10, forces of the last\n");
    s.push_str("# evaluation), with positions [m] and orientations after 10 steps.\n");
    s.push_str("# Values are exact (shortest round-trip decimal of the f64).\n");
    s.push_str("# Regenerate after an intended change, then review the diff:\n");
    s.push_str("#   UPDATE_REFERENCE=1 cargo test -p shatter-suite --test suite reference::\n");
    for r in records {
        if r.count {
            s.push_str(&format!("{} = {}\n", r.label, r.value as u64));
        } else {
            s.push_str(&format!("{} = {:e}\n", r.label, r.value));
        }
    }
    s
}

fn parse(text: &str) -> Result<Vec<Record>, String> {
    let mut out = Vec::new();
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let (label, value) = line
            .split_once(" = ")
            .ok_or_else(|| format!("line {}: expected `label = value`, found {line:?}", n + 1))?;
        let value: f64 =
            value.trim().parse().map_err(|e| format!("line {}: bad value {value:?} of {label}: {e}", n + 1))?;
        out.push(Record { label: label.to_string(), value, count: false });
    }
    Ok(out)
}

/// The group whose largest magnitude sets a value's absolute floor: the
/// label up to its index (`step0.force[3].x` -> `step0.force`); scalars
/// form their own group.
fn group(label: &str) -> &str {
    label.split_once('[').map_or(label, |(g, _)| g)
}

/// Compares `got` with `reference`; the error names every field that
/// differs (the first 20 of them) with both values.
fn compare(got: &[Record], reference: &[Record]) -> Result<(), String> {
    for (k, (g, r)) in got.iter().zip(reference).enumerate() {
        if g.label != r.label {
            return Err(format!(
                "entry {k}: computed field `{}` where the reference has `{}` (the specimen or the recorded \
                 fields changed)",
                g.label, r.label
            ));
        }
    }
    if got.len() != reference.len() {
        let (more, which) = if got.len() > reference.len() { (got, "computed") } else { (reference, "reference") };
        let first = &more[got.len().min(reference.len())].label;
        return Err(format!(
            "{} computed fields but {} in the reference; the {which} side has extra fields from `{first}` on",
            got.len(),
            reference.len()
        ));
    }
    let mut scale: BTreeMap<&str, f64> = BTreeMap::new();
    for r in reference {
        let s = scale.entry(group(&r.label)).or_insert(0.0);
        *s = s.max(r.value.abs());
    }
    let mut bad = Vec::new();
    for (g, r) in got.iter().zip(reference) {
        let floor = if g.label.contains('[') { scale[group(&r.label)] } else { 0.0 };
        let tol = REL * r.value.abs().max(floor);
        let same = g.value.to_bits() == r.value.to_bits() || (g.value - r.value).abs() <= tol;
        if !same {
            bad.push(format!(
                "  {}: computed {:e}, reference {:e} (|diff| {:.3e} > tolerance {:.3e})",
                g.label,
                g.value,
                r.value,
                (g.value - r.value).abs(),
                tol
            ));
        }
    }
    if bad.is_empty() {
        return Ok(());
    }
    let count = bad.len();
    bad.truncate(20);
    Err(format!("{count} of {} fields differ from the reference:\n{}", reference.len(), bad.join("\n")))
}

fn path() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(FILE)
}

#[test]
fn lattice_matches_stored_reference() {
    let got = compute();
    let path = path();
    if std::env::var("UPDATE_REFERENCE").is_ok_and(|v| v == "1") {
        std::fs::create_dir_all(path.parent().expect("tests/data")).expect("create tests/data");
        std::fs::write(&path, render(&got)).expect("write the reference");
        println!("UPDATE_REFERENCE=1: wrote {} ({} values); review the diff", path.display(), got.len());
        return;
    }
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        panic!("cannot read {}: {e}; create it with UPDATE_REFERENCE=1 cargo test -p shatter-suite --test suite reference::", path.display())
    });
    let reference = parse(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    if let Err(e) = compare(&got, &reference) {
        panic!(
            "{} no longer matches the simulation.\n{e}\nIf the change is intended, regenerate with \
             UPDATE_REFERENCE=1 cargo test -p shatter-suite --test suite reference:: and review the diff.",
            path.display()
        );
    }
}

/// The reference must exercise what it claims to: beam forces, a plate
/// contact and particle contacts at step 0, and motion by step 10.
#[test]
fn reference_specimen_exercises_beams_contacts_and_plate() {
    let got = compute();
    let value = |label: &str| got.iter().find(|r| r.label == label).unwrap_or_else(|| panic!("no {label}")).value;
    assert!(value("specimen.beams") >= 80.0, "beams: {}", value("specimen.beams"));
    assert!(value("step0.contacts") >= 1.0, "no particle contact at step 0");
    assert!(value("step0.plate_contacts") >= 1.0, "no plate contact at step 0");
    assert!(value("step0.energy.beam_elastic") > 0.0, "the beams carry no energy at step 0");
    assert!(value("step0.energy.contact_elastic") > 0.0);
    assert!(value("step0.energy.plate_elastic") > 0.0);
    assert!(value("step10.plate_contacts") >= 1.0, "the plate contact was lost by step 10");
    assert_eq!(value("step10.broken_beams"), 0.0, "the reference beams are unbreakable");
    let torques = got.iter().filter(|r| r.label.starts_with("step0.torque") && r.value != 0.0).count();
    assert!(torques > 0, "no torque at step 0");
}

#[test]
fn a_mismatch_names_the_field_that_differs() {
    let reference = parse(&render(&compute())).expect("rendered records parse");
    assert_eq!(compare(&reference, &reference), Ok(()));

    // The rendered text is exact: parsing it gives the same bits.
    let direct = compute();
    assert!(direct.iter().zip(&reference).all(|(a, b)| a.value.to_bits() == b.value.to_bits()));

    // The largest step-10 force component, changed by 1e-9 of itself.
    let k = (0..reference.len())
        .filter(|&k| reference[k].label.starts_with("step10.force["))
        .max_by(|&a, &b| reference[a].value.abs().total_cmp(&reference[b].value.abs()))
        .expect("force fields");
    let label = reference[k].label.clone();
    let mut got = reference.clone();
    got[k].value *= 1.0 + 1e-9;
    let err = compare(&got, &reference).expect_err("a relative change of 1e-9 must be caught");
    assert!(err.contains(&format!("  {label}: computed")), "the message must name the field {label}: {err}");
    assert!(err.starts_with("1 of "), "exactly one field differs: {err}");

    // A change far below the tolerance passes.
    let mut close = reference.clone();
    close[k].value *= 1.0 + 1e-14;
    assert_eq!(compare(&close, &reference), Ok(()));

    // A structural change (a missing field) names the field where they part.
    let mut short = reference.clone();
    let removed = short.remove(k);
    let err = compare(&short, &reference).expect_err("a missing field must be caught");
    assert!(err.contains(&removed.label), "the message must name the field: {err}");
}
