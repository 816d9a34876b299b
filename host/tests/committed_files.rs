//! Every material file, sweep manifest, sweep plan, fit record and
//! calibration record committed under `docs/results/` and `tests/` loads
//! with this version's types, with the values the file holds: each key of
//! the file (under its current spelling: older files spelled three readings
//! otherwise and nested the bond readings, `material::readings`, and a
//! specimen's beam modulus `beam_modulus`) equals the
//! loaded value's, and a key the file leaves out is the default.
//! The files are the contract: a renamed field or a changed default breaks
//! this test, not a user's sweep folder.

use std::path::{Path, PathBuf};

use serde_json::Value;
use shatter_host::calibration::CalibrationReadings;
use shatter_host::material::MaterialFile;
use shatter_host::material::readings::lift_nested_bond;
use shatter_host::sweep::plan::{Manifest, Plan, load_manifest};

/// The repository's root (the host crate's parent).
fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).parent().expect("the host crate lies in the workspace").to_path_buf()
}

/// Every `.json` file under `dir`, sorted.
fn json_files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
            } else if path.extension().is_some_and(|e| e == "json") {
                out.push(path);
            }
        }
    }
    out.sort();
    out
}

/// `raw` under this version's key names: the bond readings out of `bond`,
/// the older spellings of the readings renamed (recursively).
fn current_names(raw: &Value) -> Value {
    match raw {
        Value::Object(_) => {
            let mut v = raw.clone();
            lift_nested_bond(&mut v);
            let object = v.as_object_mut().unwrap();
            for (old, new) in [("strain_rule", "breaking_rule"), ("breaking", "breaking_rule"), ("angle", "angle_rule")]
                .into_iter()
                .chain([("prefactor", "hertz_prefactor")])
            {
                if let Some(x) = object.remove(old) {
                    object.insert(new.to_owned(), x);
                }
            }
            // A specimen's materials spelt the beam modulus `beam_modulus`
            // before they embedded the kernel's `BeamMaterial` (the
            // stiffening's own `beam_modulus` keeps its name).
            if object.contains_key("particle_modulus")
                && let Some(x) = object.remove("beam_modulus")
            {
                object.insert("beam_modulus_pa".to_owned(), x);
            }
            Value::Object(object.iter().map(|(k, x)| (k.clone(), current_names(x))).collect())
        }
        Value::Array(items) => Value::Array(items.iter().map(current_names).collect()),
        other => other.clone(),
    }
}

/// Whether `loaded` holds every value of `file` (numbers compared as f64:
/// a file may write `1` where the type holds 1.0); `what` names the place
/// for the message.
fn holds(file: &Value, loaded: &Value, what: &str) -> Result<(), String> {
    match (file, loaded) {
        (Value::Object(f), Value::Object(l)) => {
            for (k, x) in f {
                let y = l.get(k).ok_or_else(|| format!("{what}.{k}: not in the loaded value"))?;
                holds(x, y, &format!("{what}.{k}"))?;
            }
            Ok(())
        }
        (Value::Array(f), Value::Array(l)) if f.len() == l.len() => {
            f.iter().zip(l).enumerate().try_for_each(|(i, (x, y))| holds(x, y, &format!("{what}[{i}]")))
        }
        (Value::Number(a), Value::Number(b)) if a.as_f64() == b.as_f64() => Ok(()),
        (a, b) if a == b => Ok(()),
        (a, b) => Err(format!("{what}: the file holds {a}, loaded {b}")),
    }
}

/// The keys of `defaults` that `file` leaves out hold their default in
/// `loaded`.
fn defaults_where_absent(file: &Value, loaded: &Value, defaults: &Value, what: &str) -> Result<(), String> {
    for (k, d) in defaults.as_object().unwrap() {
        if file.get(k).is_none() {
            holds(d, &loaded[k], &format!("{what}.{k} (absent: the default)"))?;
        }
    }
    Ok(())
}

fn read(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// A material file's JSON `raw` (a file of its own or the `material` of a
/// record), loaded as the CLI loads it.
fn check_material(raw: &Value, loaded: &MaterialFile, what: &str) -> Result<(), String> {
    let value = serde_json::to_value(loaded).unwrap();
    holds(&current_names(raw), &value, what)?;
    let defaults = serde_json::to_value(MaterialFile::default()).unwrap();
    defaults_where_absent(&current_names(raw), &value, &defaults, what)
}

#[test]
fn every_committed_file_loads_with_its_values() {
    let root = root();
    let mut files: Vec<PathBuf> = json_files(&root.join("docs/results"));
    files.extend(json_files(&root.join("tests")));
    let (mut materials, mut manifests, mut plans, mut records) = (0, 0, 0, 0);
    let mut failures = Vec::new();
    for path in &files {
        let name = path.file_name().unwrap().to_str().unwrap();
        let what = path.strip_prefix(&root).unwrap().display().to_string();
        let raw = read(path);
        let result = if name == "material.json" || name.ends_with("-material.json") {
            materials += 1;
            MaterialFile::load(path).and_then(|m| check_material(&raw, &m, &what))
        } else if name == "sweep.json" {
            manifests += 1;
            load_manifest(path.parent().unwrap()).and_then(|m: Manifest| {
                let value = serde_json::to_value(&m).unwrap();
                // The readings of an older manifest: its own, else its
                // material's breaking rule (the runs' then), else the
                // defaults.
                let mut upgraded = raw.clone();
                Manifest::upgrade(&mut upgraded);
                holds(&current_names(&upgraded), &value, &what)
            })
        } else if name == "plan.json" {
            plans += 1;
            Plan::load(path.parent().unwrap()).and_then(|p| holds(&raw, &serde_json::to_value(&p).unwrap(), &what))
        } else if name == "fit.json" || name == "calibration.json" {
            records += 1;
            let material = raw.get("material").map(|m| {
                serde_json::from_value::<MaterialFile>(m.clone())
                    .map_err(|e| format!("{what}.material: {e}"))
                    .and_then(|loaded| check_material(m, &loaded, &format!("{what}.material")))
            });
            let readings = raw.get("readings").map(|r| {
                serde_json::from_value::<CalibrationReadings>(r.clone())
                    .map_err(|e| format!("{what}.readings: {e}"))
                    .and_then(|loaded| {
                        let value = serde_json::to_value(loaded).unwrap();
                        holds(&current_names(r), &value, &format!("{what}.readings"))?;
                        let defaults = serde_json::to_value(CalibrationReadings::default()).unwrap();
                        defaults_where_absent(&current_names(r), &value, &defaults, &format!("{what}.readings"))
                    })
            });
            material.into_iter().chain(readings).collect::<Result<(), String>>()
        } else {
            continue;
        };
        if let Err(e) = result {
            failures.push(e);
        }
    }
    assert!(failures.is_empty(), "committed files that do not load as they are:\n{}", failures.join("\n"));
    // The kinds this test exists for are there to be checked.
    assert!(
        materials > 0 && manifests > 0 && records > 0,
        "{materials} materials, {manifests} manifests, {records} records"
    );
    eprintln!(
        "checked {materials} material files, {manifests} manifests, {plans} plans, {records} calibration records"
    );
}

/// The checker itself: a changed value, a key the loaded value lacks and an
/// absent key off its default are each reported.
#[test]
fn the_check_fails_where_a_value_differs() {
    let file = serde_json::json!({"a": 1, "b": {"c": "x"}});
    assert!(holds(&file, &serde_json::json!({"a": 1.0, "b": {"c": "x"}, "d": 2}), "f").is_ok());
    assert!(holds(&file, &serde_json::json!({"a": 2, "b": {"c": "x"}}), "f").unwrap_err().contains("f.a"));
    assert!(holds(&file, &serde_json::json!({"a": 1}), "f").unwrap_err().contains("f.b"));
    let defaults = serde_json::json!({"a": 1, "e": 3});
    assert!(defaults_where_absent(&file, &serde_json::json!({"e": 4}), &defaults, "f").unwrap_err().contains("f.e"));
    // A material file that names a reading keeps it.
    let raw = serde_json::json!({"format": 1, "beam_modulus_pa": 7e9, "beam_poisson": 0.2, "beam_law": "timoshenko",
        "eps_0": 0.04, "theta_0_rad": 0.1, "weibull_shape": 3, "hertz_prefactor": "literal"});
    let loaded: MaterialFile = serde_json::from_value(raw.clone()).unwrap();
    assert!(check_material(&raw, &loaded, "m").is_ok());
    let other = MaterialFile { readings: MaterialFile::default().readings, ..loaded };
    assert!(check_material(&raw, &other, "m").unwrap_err().contains("hertz_prefactor"));
}
