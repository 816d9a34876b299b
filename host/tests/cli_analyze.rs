//! `shatter analyze`: a folder of runs in, `analysis.json` and plots out;
//! one-line errors for folders without runs and for corrupt run files.

use std::path::Path;
use std::process::{Command, Output};

use shatter_host::analysis::fragments::Fragment;
use shatter_host::analysis::{BrokenBeam, Realization};

fn shatter(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_shatter")).args(args).env("CI", "true").output().expect("the binary runs")
}

/// A run with `n` fragments of 1..=n particles (0.1 mg each) at `v` [m/s].
fn write_run(dir: &Path, v: f64, n: u64) {
    std::fs::create_dir_all(dir).unwrap();
    let m = 1e-7;
    let fragments: Vec<Fragment> = (1..=n)
        .rev()
        .map(|k| Fragment {
            mass_kg: k as f64 * m,
            particle_count: k,
            centre_of_mass_m: [0.0; 3],
            velocity_m_s: [0.0; 3],
            equivalent_diameter_m: 1e-3 * (k as f64).cbrt(),
        })
        .collect();
    let particles: u64 = (1..=n).sum();
    let r = Realization {
        velocity_m_s: v,
        seed: Some(1),
        particles,
        total_mass_kg: particles as f64 * m,
        specimen_diameter_m: 8e-3,
        specimen_centre_m: [0.0; 3],
        fragments,
        broken_beams: (0..64)
            .map(|b| {
                let phi = b as f64 * 0.1;
                let p = [1e-3 * phi.cos(), 1e-3 * phi.sin(), 0.0];
                BrokenBeam { beam: b, time_s: 1e-6 * b as f64, midpoint_m: p, initial_midpoint_m: p }
            })
            .collect(),
    };
    std::fs::write(dir.join("realization.json"), serde_json::to_string(&r).unwrap()).unwrap();
}

#[test]
fn a_folder_of_runs_is_analysed() {
    let root = std::env::temp_dir().join(format!("shatter-cli-analyze-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&root);
    write_run(&root.join("v100-r1"), 100.0, 30);
    write_run(&root.join("v100-r2"), 100.0, 40);
    write_run(&root.join("v140-r1"), 140.0, 80);
    let out = shatter(&["analyze", root.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let a: serde_json::Value = serde_json::from_slice(&std::fs::read(root.join("analysis.json")).unwrap()).unwrap();
    assert_eq!(a["realizations"], 3);
    assert_eq!(a["largest_masses"].as_array().unwrap().len(), 2, "two velocities");
    let png = std::fs::read(root.join("largest_masses.png")).unwrap();
    assert_eq!(&png[..4], b"\x89PNG");
    assert!(root.join("largest_masses.svg").is_file());
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(stdout.contains("runs               3"), "{stdout}");

    // Errors: an empty folder, a corrupt run file.
    let empty = root.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let out = shatter(&["analyze", empty.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("no run found") && err.trim().lines().count() == 1, "{err}");
    std::fs::write(root.join("v100-r1/realization.json"), "{ not json").unwrap();
    let out = shatter(&["analyze", root.to_str().unwrap(), "--no-plots"]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && err.contains("v100-r1") && err.trim().lines().count() == 1, "{err}");
    std::fs::remove_dir_all(&root).ok();
}
