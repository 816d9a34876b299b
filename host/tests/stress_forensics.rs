//! `impact --stress-at` (docs/stress-field.md): the virial's forces are
//! the kernel's, and a run writes the maps, the cap's path and the break
//! forensics with the old columns of `broken_beams.csv` first.

use std::path::Path;

use shatter_host::analysis::stress::VirialProbe;
use shatter_host::impact::{self, ImpactConfig, ImpactRun, ImpactStop, StopRule, fcc_sphere};
use shatter_host::parallel::Rayon;

/// At a state the kernel has just evaluated its forces on (priming
/// evaluates them at the current state), the forces the virial is made of
/// add up, particle by particle, to the kernel's totals: the field is the
/// one the step uses, beams, contacts and plate alike.
#[test]
fn the_virials_forces_are_the_kernels() {
    let s = fcc_sphere(3.0e-3, 3);
    let config =
        ImpactConfig { velocity_m_s: 150.0, gap_m: 1e-6, pictures: false, progress: false, ..Default::default() };
    let exec = Rayon::new(1).unwrap();
    let mut run = ImpactRun::new(config, &s, &exec).unwrap();
    for _ in 0..400 {
        run.step(&exec).unwrap();
    }
    assert!(run.sim.state.beams.broken_count() > 0, "the test wants broken beams and unbonded contacts");
    let sim = &mut run.sim;
    sim.stepper.prime(&sim.model, &mut sim.state, &exec).unwrap();
    let mut probe = VirialProbe::new(sim, s.volume_m3);
    probe.update(sim);
    let kernel = sim.stepper.forces();
    let scale = kernel.iter().map(|f| f.norm()).fold(0.0, f64::max);
    assert!(scale > 0.0);
    let plate = sim.model.plate.unwrap().height;
    let on_plate = (0..sim.state.particles.len())
        .filter(|&i| sim.state.particles.position(i).z - sim.state.particles.radius(i) < plate)
        .count();
    assert!(on_plate > 0, "the test wants plate contacts");
    for (i, k) in kernel.iter().enumerate().take(sim.state.particles.len()) {
        let f = probe.force(sim, i);
        assert!((f - k).norm() < 1e-9 * scale, "particle {i}: virial's force {f:?}, kernel's {k:?}");
    }
}

#[test]
fn a_stress_at_run_writes_the_maps_the_path_and_the_forensics() {
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("stress-forensics");
    let _ = std::fs::remove_dir_all(&out);
    let config = ImpactConfig {
        velocity_m_s: 150.0,
        gap_m: 1e-6,
        stop: ImpactStop { rule: StopRule::MaxTime, max_time_s: 6e-6, ..ImpactStop::default() },
        progress: false,
        out_dir: out.clone(),
        stress_at_s: vec![2e-6, 4e-6],
        ..Default::default()
    };
    let summary = impact::run(config, &fcc_sphere(3.0e-3, 3)).unwrap();
    let csv = std::fs::read_to_string(out.join("broken_beams.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let old = "beam,step,time_s,mid_x_m,mid_y_m,mid_z_m,initial_mid_x_m,initial_mid_y_m,initial_mid_z_m,mode,energy_j";
    assert_eq!(header[..11].join(","), old, "the old columns come first, in place");
    assert_eq!(header[11], "strain");
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len() as u64, summary.broken_beams);
    assert!(!rows.is_empty());
    let criterion = header.iter().position(|&h| h == "criterion").unwrap();
    for r in &rows {
        assert_eq!(r.len(), header.len());
        // The rule read the predicted state; at the end of the step the
        // beam is still at (or within a hair of) its threshold.
        let c: f64 = r[criterion].parse().unwrap();
        assert!(c > 0.9, "criterion {c} at the break");
    }
    let f = summary.forensics.expect("the summary's forensics");
    assert_eq!(f.breaks, summary.broken_beams);
    assert_eq!(f.layers.iter().map(|l| l.breaks).sum::<u64>(), f.breaks);
    assert_eq!(f.holding.len(), 2);
    for name in ["stress/stress_t2us.csv", "stress/stress_t4us.csv", "stress/stress_t4us.png", "stress/stress_t4us.svg"]
    {
        assert!(out.join(name).exists(), "{name}");
    }
    let map = std::fs::read_to_string(out.join("stress/stress_t4us.csv")).unwrap();
    assert!(map.lines().count() > 10, "the map has cells");
    let path = std::fs::read_to_string(out.join("stress/cap_path.csv")).unwrap();
    assert!(path.lines().count() > 4, "the cap's path is sampled");
    let json = std::fs::read_to_string(out.join("summary.json")).unwrap();
    assert!(json.contains("\"forensics\""));
}
