//! Specimens made by the paper's recipe (docs/model.md, "Specimen"), every step simulated
//! by the kernel:
//!
//! 1. [`packing`]: equal numbers of D_max and D_min spheres on a cubic
//!    lattice with random velocities; a randomisation with contacts only;
//!    compaction by a central field with global damping until the kinetic
//!    energy has fallen to a fraction of its peak.
//! 2. [`lattice`]: the Delaunay tetrahedralisation of the centres
//!    ([`crate::delaunay`]); every edge becomes a beam, sorted by particle
//!    index, its reference state the compacted geometry.
//! 3. [`relax`]: the beams' stiffness ramped in while the field is ramped
//!    out, with damping, until at rest.
//! 4. [`reset`]: rest lengths, body-frame references and initial overlaps
//!    from the relaxed state, velocities zeroed: the state is force-free.
//! 5. [`trim`]: the sphere or bar cut about the cluster centre, particles
//!    renumbered, beams re-sorted, Weibull thresholds drawn per final beam
//!    id.
//!
//! [`metrics`] measures the result (solid fraction, coordination, fabric,
//! Q6), [`file`](mod@file) saves and loads it in the `.shs` format
//! (`docs/specimen-format.md`), [`vtk`] exports it for ParaView, [`web`]
//! as JSON for the browser page, and [`cache`] keeps generated specimens on
//! disk. [`preset`] holds the built-in specimens and the specimen choice of
//! the commands (`shatter specimen` is `crate::cli::specimen`), and
//! [`impact_specimen`] a specimen as a run takes it ([`ImpactSpecimen`]).

pub mod cache;
pub mod file;
pub mod impact_specimen;
pub mod lattice;
pub mod metrics;
pub mod packing;
mod params;
pub mod preset;
pub mod relax;
pub mod reset;
pub mod trim;
pub mod vtk;
pub mod web;

pub use impact_specimen::ImpactSpecimen;
pub use metrics::Metrics;
pub use params::{
    CentralField, Compaction, DEFAULT_BEAM_CUTOFF, DEFAULT_SPACING, INFALL_TIMES, Randomise, Shape, SpecimenParams,
    Stiffening,
};
// The materials are the material wing's; a specimen's recipe holds one.
pub use crate::material::Material;
pub use preset::{Preset, SpecimenChoice};
use shatter_kernel::weibull::WeibullParams;

use std::collections::BTreeMap;
use std::fmt;
use std::time::Instant;

use serde::Serialize;
use shatter_kernel::sets::{BeamInit, ParticleInit};
use shatter_kernel::{Executor, KernelError, Model, StepReport};

use crate::parallel::Rayon;
use crate::simulation::Simulation;
use crate::timing::PhaseTimer;

/// Why a specimen could not be made, saved or loaded. Every message is one
/// line.
#[derive(Debug)]
pub enum Error {
    /// A generation parameter is out of range.
    Parameter(String),
    /// The kernel refused a step or a set.
    Kernel {
        /// The phase that failed.
        phase: Phase,
        /// The kernel's error.
        error: KernelError,
    },
    /// The tetrahedralisation failed.
    Delaunay(crate::delaunay::DelaunayError),
    /// The trimmed specimen is empty or has no beams.
    Empty(String),
    /// A specimen file is malformed (truncated, corrupted, wrong version).
    Format(String),
    /// Reading or writing a file failed.
    Io(std::io::Error),
    /// The thread pool could not be built.
    Threads(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Parameter(m) => write!(f, "bad specimen parameter: {m}"),
            Self::Kernel { phase, error } => write!(f, "{} failed: {error}", phase.name()),
            Self::Delaunay(e) => write!(f, "Delaunay tetrahedralisation failed: {e}"),
            Self::Empty(m) => f.write_str(m),
            Self::Format(m) => f.write_str(m),
            Self::Io(e) => write!(f, "{e}"),
            Self::Threads(m) => write!(f, "cannot start the thread pool: {m}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<std::io::Error> for Error {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

/// The phases of generation, in order.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Phase {
    /// Lattice gas with contacts only.
    Randomise,
    /// Central field with damping.
    Compact,
    /// Delaunay tetrahedralisation and beams.
    Triangulate,
    /// Beam stiffness ramped in, field ramped out.
    Stiffen,
    /// Reference state from the relaxed state.
    Reset,
    /// Cut to shape, thresholds.
    Trim,
}

impl Phase {
    /// All phases in order.
    pub const ALL: [Phase; 6] =
        [Phase::Randomise, Phase::Compact, Phase::Triangulate, Phase::Stiffen, Phase::Reset, Phase::Trim];

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Randomise => "randomise",
            Self::Compact => "compact",
            Self::Triangulate => "triangulate",
            Self::Stiffen => "stiffen",
            Self::Reset => "reset",
            Self::Trim => "trim",
        }
    }
}

/// Receives the progress of a generation (e.g. a progress bar). `Send`,
/// because the generation runs on one of the executor's threads
/// ([`Executor::scope`]).
pub trait Progress: Send {
    /// A phase starts; `total` units of work are expected (a step count, or
    /// 1000 for phases measured in per mille).
    fn start(&mut self, phase: Phase, total: u64);
    /// `done` of the phase's units are done.
    fn advance(&mut self, done: u64);
    /// The phase ended after `seconds` \[s\] of wall time.
    fn finish(&mut self, phase: Phase, seconds: f64);
}

/// Progress that goes nowhere.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoProgress;

impl Progress for NoProgress {
    fn start(&mut self, _: Phase, _: u64) {}
    fn advance(&mut self, _: u64) {}
    fn finish(&mut self, _: Phase, _: f64) {}
}

/// Wall time of one phase.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PhaseTime {
    /// The phase.
    pub phase: Phase,
    /// Wall time \[s\].
    pub seconds: f64,
    /// Kernel steps taken (0 for phases without steps).
    pub steps: u64,
    /// Simulated time \[s\].
    pub simulated_seconds: f64,
    /// Neighbour lists the kernel built in the phase (priming included; 0
    /// for phases without steps): with `steps`, how often the contact
    /// detection paid for its grid.
    pub neighbour_builds: u64,
    /// Wall time of each phase of the kernel's step summed over the phase's
    /// steps, by [`shatter_kernel::Phase`] name, plus `driver` (the
    /// generation's own work between steps) \[s\]; empty for phases
    /// without steps. Where a generation's time goes, without a profiler.
    pub kernel_seconds: BTreeMap<&'static str, f64>,
}

/// What a stepping phase's steps cost: the kernel's phase clock and the
/// stepper's count of neighbour-list builds.
#[derive(Clone, Debug, Default)]
pub struct StepCost {
    /// Wall time per kernel phase and of the driver.
    pub timer: PhaseTimer,
    /// Neighbour lists built in the phase (its function sets it at the end).
    pub neighbour_builds: u64,
}

impl StepCost {
    /// A step of `sim`, its phases booked to the timer (the time since the
    /// last step to the driver).
    pub(crate) fn step<E: Executor>(&mut self, sim: &mut Simulation, exec: &E) -> Result<StepReport, KernelError> {
        self.timer.driver_lap();
        sim.step_timed(exec, &mut self.timer)
    }
}

/// What happened during generation, besides the specimen itself; nothing
/// here goes into the specimen file except through the parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GenerationReport {
    /// Phases in order with their wall times.
    pub phases: Vec<PhaseTime>,
    /// Whole generation, wall time \[s\].
    pub generation_seconds: f64,
    /// Time step of randomisation and compaction \[s\].
    pub contact_dt: f64,
    /// Hertz contact duration of two D_min spheres at the reference speed
    /// \[s\].
    pub contact_time: f64,
    /// Whether the compaction reached its kinetic-energy target (else it
    /// stopped at [`SpecimenParams::compaction_time_limit`]).
    pub compaction_converged: bool,
    /// Kinetic energy at the end of compaction over its peak \[-\].
    pub compaction_ke_ratio: f64,
    /// Whether the stiffening's settle reached its kinetic-energy target.
    pub stiffening_converged: bool,
    /// Kinetic energy at the end of stiffening over its peak \[-\].
    pub stiffening_ke_ratio: f64,
    /// Radius of the compacted cluster: largest centre distance from its
    /// centre of mass plus that particle's radius \[m\].
    pub cluster_radius: f64,
    /// Particles of the cluster before trimming.
    pub cluster_particles: usize,
    /// Delaunay edges of the cluster (before any length cut-off).
    pub delaunay_edges: usize,
    /// Beams of the cluster (after the cut-off).
    pub cluster_beams: usize,
    /// Threads of the executor that generated it (the result does not
    /// depend on them; the wall times do).
    pub threads: usize,
}

/// A specimen: particles at rest in their reference state, beams with their
/// full reference state and thresholds, and how they were made.
#[derive(Clone, Debug, PartialEq)]
pub struct Specimen {
    /// The parameters that made it.
    pub params: SpecimenParams,
    /// Particles: position \[m\] (about the specimen centre at the origin),
    /// orientation, radius \[m\], mass \[kg\], inertia \[kg m^2\]; at rest.
    pub particles: Vec<ParticleInit>,
    /// Beams sorted by (i, j) with i < j; the beam at index k has id k (the
    /// id a [`shatter_kernel::BeamSet`] gives it) and the thresholds
    /// `weibull::thresholds_for(params.seed, k, &params.thresholds)`.
    pub beams: Vec<BeamInit>,
    /// Generation report, if it was generated in this process (`None` when
    /// loaded from a file).
    pub report: Option<GenerationReport>,
}

impl Specimen {
    /// A simulation of this specimen under `model` (the caller's model: the
    /// preparation's field and damping are not carried over).
    pub fn simulation(&self, model: Model) -> Result<Simulation, KernelError> {
        Simulation::new(model, &self.particles, &self.beams)
    }

    /// The specimen's metrics (solid fraction, coordination, fabric, Q6).
    pub fn metrics(&self) -> Metrics {
        Metrics::of(self)
    }

    /// Draws new thresholds for every beam from `thresholds` under `seed`
    /// (e.g. for another Weibull shape, docs/model.md, "Breaking"), with the same rule as
    /// generation: beam k gets `thresholds_for(seed, k, ..)`.
    pub fn redraw_thresholds(&mut self, seed: u64, thresholds: WeibullParams) {
        self.params.seed = seed;
        self.params.thresholds = thresholds;
        trim::draw_thresholds(&mut self.beams, seed, &thresholds);
    }

    /// Total particle mass \[kg\].
    pub fn mass(&self) -> f64 {
        self.particles.iter().map(|p| p.mass).sum()
    }
}

/// Generates a specimen on all cores, without progress output.
pub fn generate(params: &SpecimenParams) -> Result<Specimen, Error> {
    let exec = Rayon::new(0).map_err(|e| Error::Threads(e.to_string()))?;
    generate_with(params, &exec, &mut NoProgress)
}

/// Generates a specimen with the given executor, reporting progress. The
/// result does not depend on the executor's thread count.
///
/// The whole generation runs inside [`Executor::scope`], as an impact's
/// loop of steps does: on a thread pool the serial phases of each step then
/// run on a pool thread beside the parallel ones, and no phase pays a
/// hand-over to the pool (tens of thousands of steps in the compaction).
pub fn generate_with<E: Executor + Sync>(
    params: &SpecimenParams,
    exec: &E,
    progress: &mut dyn Progress,
) -> Result<Specimen, Error> {
    params.validate()?;
    exec.scope(|| generate_in_scope(params, exec, progress))
}

fn generate_in_scope<E: Executor>(
    params: &SpecimenParams,
    exec: &E,
    progress: &mut dyn Progress,
) -> Result<Specimen, Error> {
    let start = Instant::now();
    let mut phases = Vec::with_capacity(Phase::ALL.len());
    let mut timed = |phase: Phase,
                     t0: Instant,
                     steps: u64,
                     sim_t: f64,
                     cost: Option<StepCost>,
                     progress: &mut dyn Progress| {
        let seconds = t0.elapsed().as_secs_f64();
        progress.finish(phase, seconds);
        let (neighbour_builds, kernel_seconds) =
            cost.map_or((0, BTreeMap::new()), |c| (c.neighbour_builds, c.timer.seconds()));
        phases.push(PhaseTime { phase, seconds, steps, simulated_seconds: sim_t, neighbour_builds, kernel_seconds });
    };

    let dt = params.contact_time_step();
    let t0 = Instant::now();
    let mut cost = StepCost::default();
    let mut sim = packing::randomise(params, dt, exec, progress, &mut cost)?;
    let (steps, sim_t) = (sim.state.clock.step, sim.state.clock.time);
    timed(Phase::Randomise, t0, steps, sim_t, Some(cost), progress);

    let t0 = Instant::now();
    let mut cost = StepCost::default();
    let compaction = packing::compact(params, &mut sim, exec, progress, &mut cost)?;
    timed(Phase::Compact, t0, compaction.steps, compaction.simulated_time, Some(cost), progress);
    let particles = packing::particles_of(&sim);
    drop(sim);

    let t0 = Instant::now();
    progress.start(Phase::Triangulate, 1);
    let network = lattice::beams(&particles, params.beam_cutoff.map(|c| c * params.d_max))?;
    progress.advance(1);
    timed(Phase::Triangulate, t0, 0, 0.0, None, progress);

    let t0 = Instant::now();
    let mut cost = StepCost::default();
    let relaxed = relax::stiffen(params, particles, &network.beams, exec, progress, &mut cost)?;
    timed(Phase::Stiffen, t0, relaxed.steps, relaxed.simulated_time, Some(cost), progress);

    let t0 = Instant::now();
    progress.start(Phase::Reset, 1);
    let centre = reset::centre_of_mass(&relaxed.particles);
    let cluster_radius = reset::radius_about(&relaxed.particles, &centre);
    let (particles, beams) = reset::reset(relaxed.particles, &network.beams, &centre);
    progress.advance(1);
    timed(Phase::Reset, t0, 0, 0.0, None, progress);

    let t0 = Instant::now();
    progress.start(Phase::Trim, 1);
    let cluster_particles = particles.len();
    let (particles, beams) = trim::trim(&particles, &beams, &params.shape);
    if particles.is_empty() || beams.is_empty() {
        return Err(Error::Empty(format!(
            "the {} cut from a cluster of radius {:.3} mm holds {} particles and {} beams: make the lattice larger or the shape smaller",
            shape_name(&params.shape),
            cluster_radius * 1e3,
            particles.len(),
            beams.len()
        )));
    }
    let mut beams = beams;
    trim::draw_thresholds(&mut beams, params.seed, &params.thresholds);
    progress.advance(1);
    timed(Phase::Trim, t0, 0, 0.0, None, progress);

    let report = GenerationReport {
        phases,
        generation_seconds: start.elapsed().as_secs_f64(),
        contact_dt: dt,
        contact_time: params.contact_time(params.reference_speed().max(1e-3)),
        compaction_converged: compaction.converged,
        compaction_ke_ratio: compaction.ke_ratio,
        stiffening_converged: relaxed.converged,
        stiffening_ke_ratio: relaxed.ke_ratio,
        cluster_radius,
        cluster_particles,
        delaunay_edges: network.edges,
        cluster_beams: network.beams.len(),
        threads: exec.threads(),
    };
    Ok(Specimen { params: *params, particles, beams, report: Some(report) })
}

/// "sphere of 16 mm" or "bar of 16 x 8 x 8 mm".
pub fn shape_name(shape: &Shape) -> String {
    match *shape {
        Shape::Sphere { diameter } => format!("sphere of {} mm", diameter * 1e3),
        Shape::Bar { size } => format!("bar of {} x {} x {} mm", size[0] * 1e3, size[1] * 1e3, size[2] * 1e3),
    }
}
