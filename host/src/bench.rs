//! `shatter bench`: the deterministic step-count benchmark on a real
//! impact. The run starts like `shatter impact` (the specimen a gap above
//! the plate, all particles at the impact velocity), steps untimed until the
//! first plate contact, then times exactly `--steps` steps on `--threads`
//! threads. The state hash after them is the same for every thread count
//! and every run.

use std::collections::BTreeMap;
use std::time::Instant;

use serde::Serialize;
use shatter_kernel::{BeamPath, Executor};

use crate::impact::{ImpactError, ImpactRequest, ImpactRun};
use crate::parallel::Rayon;
use crate::specimen::SpecimenChoice;
use crate::timing::{self, PhaseTimer};

/// Most untimed steps to wait for the first plate contact.
const MAX_APPROACH_STEPS: u64 = 1_000_000;

/// A benchmark as plain values (`shatter bench`'s flags:
/// `crate::cli::bench`).
#[derive(Clone, Debug, PartialEq)]
pub struct BenchPlan {
    /// The specimen, as an impact takes it.
    pub choice: SpecimenChoice,
    /// Timed steps (at least 1).
    pub steps: u64,
    /// Threads (1 runs the plain serial executor's path on one pool
    /// thread).
    pub threads: usize,
    /// Impact speed \[m/s\], positive.
    pub velocity_m_s: f64,
    /// Whether to log every neighbour-list rebuild of the timed steps.
    pub rebuilds: bool,
    /// The neighbour-list skin in units of the largest radius, instead of
    /// the model's (`None`: the model's).
    pub skin: Option<f64>,
}

/// The neighbour-list rebuilds of 1,000 timed steps (`--rebuilds`).
#[derive(Clone, Debug, Default, Serialize)]
pub struct RebuildWindow {
    /// First timed step of the window.
    pub from_step: u64,
    /// Rebuilds in the window.
    pub rebuilds: u64,
    /// Rebuilds whose most-displaced particle was in a fragment of fewer
    /// than 10 particles.
    pub by_debris: u64,
    /// Mean over the rebuilds of the largest displacement relative to
    /// particle 0's, in skins \[-\].
    pub max_displacement_skins: f64,
    /// Mean over the rebuilds of the share of particles displaced by more
    /// than half the largest displacement \[-\].
    pub share_above_half: f64,
    /// Mean over the rebuilds of the largest displacement of a particle in
    /// a fragment of at least 10 particles, in skins \[-\].
    pub max_bulk_displacement_skins: f64,
    /// Mean contacts per step.
    pub contacts: f64,
    /// Mean neighbour-list entries per step.
    pub neighbour_entries: f64,
}

/// What `--rebuilds` follows between two rebuilds.
struct RebuildLog {
    reference: Vec<shatter_kernel::math::Vec3>,
    builds: u64,
    /// The skin of the list before the step \[m\].
    skin: f64,
    windows: Vec<RebuildWindow>,
}

impl RebuildLog {
    fn new(run: &ImpactRun) -> Self {
        Self {
            reference: run.sim.state.particles.positions().to_vec(),
            builds: run.sim.stepper.neighbour_builds(),
            skin: run.sim.stepper.neighbour_skin().unwrap_or(f64::NAN),
            windows: Vec::new(),
        }
    }

    fn after_step(&mut self, run: &ImpactRun, timed: u64) {
        let w = (timed / 1000) as usize;
        while self.windows.len() <= w {
            let from_step = self.windows.len() as u64 * 1000;
            self.windows.push(RebuildWindow { from_step, ..RebuildWindow::default() });
        }
        let win = &mut self.windows[w];
        win.contacts += run.sim.stepper.contact_count() as f64;
        win.neighbour_entries += run.sim.stepper.neighbour_entries() as f64;
        let builds = run.sim.stepper.neighbour_builds();
        let skin = std::mem::replace(&mut self.skin, run.sim.stepper.neighbour_skin().unwrap_or(f64::NAN));
        if builds == self.builds {
            return;
        }
        self.builds = builds;
        let x = run.sim.state.particles.positions();
        let u = x[0] - self.reference[0];
        let d: Vec<f64> = x.iter().zip(&self.reference).map(|(x, r)| (x - r - u).norm()).collect();
        let (arg, max) = d.iter().enumerate().fold((0, 0.0f64), |a, (i, &v)| if v > a.1 { (i, v) } else { a });
        let size = fragment_sizes(run);
        let bulk = d.iter().zip(&size).filter(|(_, s)| **s >= 10).fold(0.0f64, |a, (v, _)| a.max(*v));
        win.rebuilds += 1;
        win.by_debris += (size[arg] < 10) as u64;
        win.max_displacement_skins += max / skin;
        win.max_bulk_displacement_skins += bulk / skin;
        win.share_above_half += d.iter().filter(|&&v| v > 0.5 * max).count() as f64 / d.len() as f64;
        self.reference.copy_from_slice(x);
    }

    fn finish(mut self, steps: u64) -> Vec<RebuildWindow> {
        for (k, w) in self.windows.iter_mut().enumerate() {
            let in_window = (steps - 1000 * k as u64).min(1000) as f64;
            w.contacts /= in_window;
            w.neighbour_entries /= in_window;
            let r = w.rebuilds.max(1) as f64;
            w.max_displacement_skins /= r;
            w.max_bulk_displacement_skins /= r;
            w.share_above_half /= r;
        }
        self.windows
    }
}

/// The bytes each phase of one step must move at least \[B\]: every array
/// it reads and writes, element size times count, each element once (the
/// gathers of particle data through the beams and contacts counted once per
/// particle, as if the caches held them; no write-allocate reads; a step
/// without a neighbour-list build). `particles`, `beams` (live), `contacts`
/// and `entries` (neighbour list) are the counts of the step.
pub fn phase_bytes(particles: usize, beams: usize, contacts: usize, entries: usize) -> Vec<(&'static str, f64)> {
    use shatter_kernel::beam::BeamConstants;
    use shatter_kernel::contacts::Neighbour;
    use shatter_kernel::math::{Quat, Vec3};
    use shatter_kernel::stepper::ParticleTerms;
    use std::mem::size_of;
    let (v, q) = (size_of::<Vec3>(), size_of::<Quat>());
    let (f, u32s) = (size_of::<f64>(), size_of::<u32>());
    let gear = 6 * v + 6 * q;
    let (n, b, c, l) = (particles as f64, beams as f64, contacts as f64, entries as f64);
    // Particles that a contact reads: at most two per contact.
    let touched = (2.0 * c).min(n);
    let predict = n * (2 * gear + 1 + v + q + 2 * v) as f64; // r, q in and out; group, x_ref; orientation, omega, velocity out
    let detect = l * size_of::<Neighbour>() as f64 // filter: the list, read once
        + n * (v + f) as f64 // positions and radii
        + c * (2 * u32s + f) as f64 // the contacts out: i, j, xi0
        + c * (2 * u32s + 2 * u32s) as f64 // incidence: read i, j, write the entries
        + n * (2 * u32s) as f64; // incidence rows, counted and prefixed
    let beam_in = 2 * u32s + 4 * v + size_of::<BeamConstants>() + 2 * f + 1 + f; // ends, axes, constants, thresholds, broken, last energy
    let beam_out = 4 * v + f + 1 + f; // forces and torques on both ends, energy, break flag, last energy
    let beams_b = b * (beam_in + beam_out) as f64 + n * (v + q) as f64; // positions and orientations read
    let contacts_b = c * (2 * u32s + f + 4 * v + 2 * f) as f64 + touched * (3 * v + 2 * f) as f64;
    let correct = n * (2 * u32s + gear + 3 * f + 1 + q + 2 * v) as f64 // rows, Gear vectors, radius, mass, inertia, group, orientation, omega, velocity
        + n * (gear + 2 * v + size_of::<ParticleTerms>()) as f64 // Gear vectors, force, torque, terms out
        + b * (2 * u32s + 4 * v) as f64 // beam incidence, the loads on both ends
        + c * (2 * u32s + 4 * v) as f64; // contact incidence, the loads on both sides
    let account = n * size_of::<ParticleTerms>() as f64 + b * (f + 1) as f64 + c * (2 * f) as f64;
    vec![
        ("predict", predict),
        ("detect", detect),
        ("beams", beams_b),
        ("contacts", contacts_b),
        ("correct", correct),
        ("account", account),
    ]
}

/// Subnormal components of each order of the Gear vectors.
fn subnormals(run: &ImpactRun) -> [usize; 12] {
    let a = run.sim.state.particles.arena();
    let n = run.sim.state.particles.len();
    let mut c = [0; 12];
    for d in 0..6 {
        let x: &[shatter_kernel::math::Vec3] = a.x[d].as_ref();
        c[d] = x[..n].iter().flat_map(|v| v.iter()).filter(|x| x.is_subnormal()).count();
        let q: &[shatter_kernel::math::Quat] = a.q[d].as_ref();
        c[6 + d] = q[..n].iter().flat_map(|q| q.coords.iter()).filter(|x| x.is_subnormal()).count();
    }
    c
}

/// Each particle's fragment size (particles), over the intact beams.
fn fragment_sizes(run: &ImpactRun) -> Vec<u64> {
    let n = run.sim.state.particles.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let beams = &run.sim.state.beams;
    for k in (0..beams.live()).filter(|&k| !beams.is_broken(k)) {
        let (i, j) = beams.ends(k);
        let (a, b) = (find(&mut parent, i as usize), find(&mut parent, j as usize));
        parent[a.max(b)] = a.min(b);
    }
    let roots: Vec<usize> = (0..n).map(|i| find(&mut parent, i)).collect();
    let mut count = vec![0u64; n];
    for &r in &roots {
        count[r] += 1;
    }
    roots.iter().map(|&r| count[r]).collect()
}

/// What `shatter bench` measured.
#[derive(Clone, Debug, Serialize)]
pub struct BenchResult {
    /// Timed steps per wall second \[1/s\].
    pub steps_per_second: f64,
    /// Particles times steps per wall second \[1/s\].
    pub particle_steps_per_second: f64,
    /// Intact beams at the start of the timing times steps per wall second
    /// \[1/s\].
    pub beam_steps_per_second: f64,
    /// Threads used.
    pub threads: usize,
    /// The beam phase's code path (`scalar`, `lanes`, `avx2`; the same
    /// bits on each).
    pub beam_path: &'static str,
    /// Particles.
    pub particles: usize,
    /// Intact beams when the timing started.
    pub beams: usize,
    /// Timed steps.
    pub steps: u64,
    /// Wall time of the timed steps \[s\].
    pub seconds: f64,
    /// Untimed steps before the first plate contact.
    pub approach_steps: u64,
    /// Beams broken during the timed steps.
    pub broken_beams: usize,
    /// Neighbour lists built during the timed steps.
    pub neighbour_builds: u64,
    /// Entries of the neighbour list at the end of the timing.
    pub neighbour_entries: usize,
    /// Particle-particle contacts at the end of the timing.
    pub contacts: usize,
    /// The rebuilds per 1,000 timed steps (`--rebuilds`; empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub rebuild_windows: Vec<RebuildWindow>,
    /// FNV-1a hash of the final state, hexadecimal.
    pub state_hash: String,
    /// Wall time of each phase of the step over the timed steps, and of the
    /// driver between steps (`driver`) \[s\].
    pub phase_seconds: BTreeMap<&'static str, f64>,
    /// The bytes each phase must move in a step at the end of the timing
    /// ([`phase_bytes`]) \[B\].
    pub phase_bytes: BTreeMap<&'static str, f64>,
    /// Subnormal numbers in the particles' Gear vectors at the end, by
    /// derivative order: position r_0..r_5, then quaternion q_0..q_5.
    pub subnormals: [usize; 12],
    #[serde(skip)]
    phases: Vec<(&'static str, f64)>,
}

impl BenchResult {
    /// A short human-readable table.
    pub fn table(&self) -> String {
        format!(
            "particles          {}\nbeams              {}\nthreads            {}\nbeam path          {}\nsteps              {} (after {} to first contact)\n\
             wall time          {:.3} s\nsteps/s            {:.2}\nparticle-steps/s   {:.4e}\nbeam-steps/s       {:.4e}\n\
             broken beams       {}\nneighbour lists    {}\nneighbour entries  {}\ncontacts           {}\nstate hash         {}\n",
            self.particles,
            self.beams,
            self.threads,
            self.beam_path,
            self.steps,
            self.approach_steps,
            self.seconds,
            self.steps_per_second,
            self.particle_steps_per_second,
            self.beam_steps_per_second,
            self.broken_beams,
            self.neighbour_builds,
            self.neighbour_entries,
            self.contacts,
            self.state_hash
        ) + "phases\n"
            + &timing::table(&self.phases, self.seconds)
            + &self.rebuild_table()
    }

    fn rebuild_table(&self) -> String {
        if self.rebuild_windows.is_empty() {
            return String::new();
        }
        let mut t = String::from(
            "neighbour-list rebuilds per 1000 steps (displacements relative to particle 0's, in skins)\n\
             from step  rebuilds  by debris  max disp  max bulk disp  share > max/2  contacts  list entries\n",
        );
        for w in &self.rebuild_windows {
            t += &format!(
                "{:>9}  {:>8}  {:>9}  {:>8.3}  {:>13.3}  {:>13.4}  {:>8.0}  {:>12.0}\n",
                w.from_step,
                w.rebuilds,
                w.by_debris,
                w.max_displacement_skins,
                w.max_bulk_displacement_skins,
                w.share_above_half,
                w.contacts,
                w.neighbour_entries
            );
        }
        t
    }
}

/// Runs the benchmark.
pub fn run(args: &BenchPlan) -> Result<BenchResult, ImpactError> {
    if !(args.velocity_m_s.is_finite() && args.velocity_m_s > 0.0) {
        return Err(ImpactError::Config(format!("--velocity must be positive, got {} m/s", args.velocity_m_s)));
    }
    if args.steps == 0 {
        return Err(ImpactError::Config("--steps must be at least 1".into()));
    }
    let threads = args.threads.max(1);
    let exec = Rayon::new(threads).map_err(|e| ImpactError::Threads(e.to_string()))?;
    let impact =
        ImpactRequest { velocity_m_s: Some(args.velocity_m_s), pictures: false, threads, ..ImpactRequest::default() };
    let config = impact.config(args.choice.preset());
    config.validate()?;
    let specimen = impact.specimen(&args.choice)?;
    let mut run = ImpactRun::new(config, &specimen, &exec)?;
    if let Some(skin) = args.skin {
        run.sim.model.skin = skin;
    }
    // The whole measurement on a pool thread keeps serial and parallel
    // phases on the same cores.
    exec.install(|| {
        let mut approach = 0;
        while run.sim.step(&exec)?.plate_contacts == 0 {
            run.sim.stepper.events_mut().clear();
            approach += 1;
            if approach == MAX_APPROACH_STEPS {
                return Err(ImpactError::Config("the specimen never reached the plate".into()));
            }
        }
        run.sim.stepper.events_mut().clear();
        let beams = run.sim.state.beams.intact_count();
        let broken_before = run.sim.state.beams.broken_count();
        let builds_before = run.sim.stepper.neighbour_builds();
        let mut log = args.rebuilds.then(|| RebuildLog::new(&run));
        let mut timer = PhaseTimer::default();
        let t0 = Instant::now();
        timer.restart();
        for k in 0..args.steps {
            timer.driver_lap();
            run.sim.step_timed(&exec, &mut timer)?;
            run.sim.stepper.events_mut().clear();
            if let Some(log) = &mut log {
                log.after_step(&run, k);
            }
        }
        timer.driver_lap();
        let seconds = t0.elapsed().as_secs_f64().max(f64::MIN_POSITIVE);
        let particles = run.sim.state.particles.len();
        let sps = args.steps as f64 / seconds;
        Ok(BenchResult {
            steps_per_second: sps,
            particle_steps_per_second: sps * particles as f64,
            beam_steps_per_second: sps * beams as f64,
            threads: exec.threads(),
            beam_path: match exec.beam_path() {
                BeamPath::Scalar => "scalar",
                BeamPath::Lanes => "lanes",
                BeamPath::Avx2(_) => "avx2",
            },
            particles,
            beams,
            steps: args.steps,
            seconds,
            approach_steps: approach + 1,
            broken_beams: run.sim.state.beams.broken_count() - broken_before,
            neighbour_builds: run.sim.stepper.neighbour_builds() - builds_before,
            neighbour_entries: run.sim.stepper.neighbour_entries(),
            contacts: run.sim.stepper.contact_count(),
            rebuild_windows: log.map(|l| l.finish(args.steps)).unwrap_or_default(),
            subnormals: subnormals(&run),
            phase_bytes: phase_bytes(
                particles,
                run.sim.state.beams.live(),
                run.sim.stepper.contact_count(),
                run.sim.stepper.neighbour_entries(),
            )
            .into_iter()
            .collect(),
            state_hash: format!("{:#018x}", run.sim.state_hash()),
            phase_seconds: timer.seconds(),
            phases: timer.ordered(),
        })
    })
}
