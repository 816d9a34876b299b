//! Issue 19: the settled stop rule searched the whole fragmentation (centres,
//! velocities, a sort) every microsecond after the release; it now takes
//! its outcome from a union-find over the intact beams
//! (`Outcome::of_beams`). These tests hold the new outcome to the old one:
//! at every check of a small fragmenting impact, and for the stop time and
//! the summary the run ends with.

use std::path::Path;

use shatter_host::analysis::find_fragments;
use shatter_host::impact::observe::Observer;
use shatter_host::impact::termination::{Outcome, Termination};
use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactStop, fcc_sphere};
use shatter_host::parallel::Rayon;

/// The outcome as the driver formed it before issue 19: from the full
/// fragment search.
fn outcome_by_search(run: &ImpactRun) -> Outcome {
    let f = run.fragmentation().expect("fragments");
    let mass = |k: usize| f.fragments.get(k).map_or(0.0, |x| x.mass_kg);
    let min = run.config.stop.resolution_particles;
    let resolved = f.fragments.iter().filter(|x| x.particle_count >= min).count() as u64;
    Outcome { largest_kg: mass(0), second_kg: mass(1), resolved }
}

/// Replays the stop rule beside the driver with the old outcome, and
/// compares the two outcomes at every check.
#[derive(Default)]
struct Shadow {
    termination: Termination,
    last_step: u64,
    checks: u64,
    mismatches: Vec<(f64, Outcome, Outcome)>,
}

impl Observer for Shadow {
    fn frame(&mut self, run: &ImpactRun) {
        let Some(r) = run.sim.last_report().copied() else { return };
        if r.step == self.last_step {
            return;
        }
        self.last_step = r.step;
        let stop = &run.config.stop;
        self.termination.observe(r.time, r.plate_contacts, r.plate_force, r.broken);
        if self.termination.wants_outcome(r.time, run.dt_s(), stop) {
            let old = outcome_by_search(run);
            let beams = &run.sim.state.beams;
            let intact = (0..beams.len()).filter(|&k| !beams.is_broken(k)).map(|k| beams.ends(k));
            let new = Outcome::of_beams(run.sim.state.particles.masses(), intact, stop.resolution_particles)
                .expect("outcome");
            if old != new {
                self.mismatches.push((r.time, old, new));
            }
            self.checks += 1;
            self.termination.observe_outcome(r.time, old, stop);
        }
    }

    fn finish(&mut self, _: &ImpactRun) {}
}

#[test]
fn settled_rule_stops_where_the_full_fragment_search_stopped() {
    // A 4.5 mm fcc sphere at 100 m/s: it breaks, rebounds and settles
    // within the 60 us cap.
    let s = fcc_sphere(4.5e-3, 7);
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("issue-19-settled");
    let _ = std::fs::remove_dir_all(&out);
    let config = ImpactConfig {
        velocity_m_s: 100.0,
        stop: ImpactStop { quiet_time_s: 10e-6, max_time_s: 60e-6, ..ImpactStop::default() },
        pictures: false,
        progress: false,
        out_dir: out,
        ..Default::default()
    };
    let exec = Rayon::new(1).unwrap();
    let mut run = ImpactRun::new(config, &s, &exec).unwrap();
    let mut shadow = Shadow::default();
    let reason = run.run_to_end_observed(&exec, &mut shadow).unwrap();
    assert!(shadow.checks >= 10, "only {} checks: the test must see the rule work", shadow.checks);
    assert!(shadow.mismatches.is_empty(), "outcomes differ (time, search, union-find): {:?}", shadow.mismatches);
    assert_eq!(shadow.termination, run.termination, "the replayed rule took other decisions");
    let time = run.sim.state.clock.time;
    assert_eq!(shadow.termination.stop(time, run.dt_s(), &run.config.stop), Some(reason));
    assert_eq!(reason, shatter_host::impact::StopReason::Settled, "the run must end by the settled rule");
    let outcome = run.finish(Some(reason)).unwrap();
    let f = &outcome.fragmentation;
    assert!(f.fragments.len() > 2, "{} fragments: the impact must fragment", f.fragments.len());
    assert_eq!(outcome.summary.fragments as usize, f.fragments.len());
}

#[test]
fn union_find_outcome_equals_the_fragment_search_on_random_graphs() {
    // A deterministic xorshift: 200 particles, beams among neighbours in
    // index order, masses of a few sizes (ties between fragment masses).
    let mut seed = 0x9e37_79b9_7f4a_7c15u64;
    let mut next = move || {
        seed ^= seed << 13;
        seed ^= seed >> 7;
        seed ^= seed << 17;
        seed
    };
    for round in 0..50 {
        let n = 200;
        let masses: Vec<f64> = (0..n).map(|_| [1e-6, 2e-6, 1.5e-6][(next() % 3) as usize]).collect();
        let beams: Vec<(u32, u32)> = (0..(next() % 400) as usize)
            .map(|_| {
                let i = (next() % n as u64) as u32;
                let j = (i + 1 + (next() % 7) as u32).min(n as u32 - 1);
                if next() % 2 == 0 { (i, j) } else { (j, i) }
            })
            .filter(|(i, j)| i != j)
            .collect();
        let zeros = vec![[0.0; 3]; n];
        let input = shatter_host::analysis::FragmentInput {
            masses: &masses,
            positions: &zeros,
            velocities: &zeros,
            intact_beams: &beams,
            effective_density_kg_m3: 1000.0,
        };
        let f = find_fragments(&input).unwrap();
        let resolution = 1 + round % 12;
        let mass = |k: usize| f.fragments.get(k).map_or(0.0, |x| x.mass_kg);
        let expected = Outcome {
            largest_kg: mass(0),
            second_kg: mass(1),
            resolved: f.fragments.iter().filter(|x| x.particle_count >= resolution).count() as u64,
        };
        let found = Outcome::of_beams(&masses, beams.iter().copied(), resolution).unwrap();
        // Bit for bit: the settled rule compares these with a tolerance.
        assert_eq!(found.largest_kg.to_bits(), expected.largest_kg.to_bits(), "round {round}");
        assert_eq!(found.second_kg.to_bits(), expected.second_kg.to_bits(), "round {round}");
        assert_eq!(found.resolved, expected.resolved, "round {round}");
    }
    let bad = Outcome::of_beams(&[1.0, 1.0], [(0, 2)], 1);
    assert!(bad.is_err(), "a beam end outside the particles must be an error");
}
