//! Confined (triaxial) compression of the bar, as a rock-mechanics
//! laboratory runs it (docs/envelope.md): the bar's strength under a
//! lateral pressure sigma_3.
//!
//! * The end layers are those of the uniaxial test ([`super::uniaxial`]):
//!   the particles within one D_max of each end face (along x).
//! * The lateral surface: every other particle whose outer edge lies within
//!   half a D_max of a lateral face (y or z) of the bounding box, each
//!   assigned to the nearest such face: one motion group per face, A_f its
//!   area between the end layers (the face's length less 2 D_max, times its
//!   width, radii included as in the uniaxial test's area), N_f its
//!   particles. Two ways to apply p ([`Lateral`]): a membrane's dead loads
//!   ([`GroupMotion::loaded`]: every face particle carries p A_f / N_f
//!   along the inward normal, the face's resultant exactly p A_f), or (the
//!   default) each face a rigid frictionless platen whose normal velocity
//!   is servo-controlled every step on the face's measured stress, as the
//!   end platens of stage 1. Under the dead loads the bar's faces start a
//!   lateral oscillation that grows as soon as the axial loading begins,
//!   even with unbreakable beams (docs/envelope.md); the servo damps it.
//! * Stage 1, confinement: the pressure ramps linearly from zero to p over
//!   [`TriaxialConfig::confine_ramp_s`] and is held for
//!   [`TriaxialConfig::hold_s`]. The end layers are rigid platens (their
//!   x-velocity prescribed) under servo control, as in a servo-controlled
//!   rock press: every step each platen moves inward at
//!   v = (p(t) - sigma_1)/(2 rho c), rho c the impedance of a bar of the
//!   beams' modulus and the particles' density, so that sigma_1 follows the
//!   lateral pressure and the bar is loaded hydrostatically, as in a
//!   triaxial cell. (Loading the end layers' particles with equal forces
//!   instead lets them punch into the bar one by one, and stopping them at
//!   the start of stage 2 sends a tensile wave through it.)
//! * Stage 2, axial loading: the end layers' x-velocity is prescribed, ramped
//!   from zero to the strain rate's over [`TriaxialConfig::ramp_time_s`] (the
//!   uniaxial test's strain control), while the lateral pressure is held.
//!   sigma_1 is the mean of the x-reactions of the two layers over the
//!   cross-section (compression positive, as in rock mechanics), the axial
//!   strain the change of the layers' centroid distance from the start of
//!   stage 2 over that distance.
//! * The lateral stress measured back: the y-force (z-force) that the rest
//!   of the bar exerts on the lateral particles above (below) its mid-plane,
//!   over the face area A_f, the mean of the four; equal to p when the bar
//!   is in equilibrium under the requested pressure.
//! * Every broken beam is counted by the term that broke it (stretch, bend
//!   or both, [`BreakMode`]), at every sample; the tally at the peak says
//!   through which term the bar fails at this confinement.
//!
//! No confinement (p = 0) skips stage 1: the test is then the uniaxial
//! compression test read in the same terms.

use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::events::BreakMode;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::GroupMotion;

use super::{CalibrationError, CalibrationReadings, Tick, bounding_box, largest_diameter, strain_controlled_steps};
use crate::simulation::Simulation;
use crate::specimen::ImpactSpecimen;

/// How the confining pressure reaches the lateral faces.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Lateral {
    /// Each face a rigid platen moving along its normal (free along the
    /// face), servo-controlled every step so that the face's measured
    /// stress follows the pressure: v = (p - sigma_f)/(2 rho c).
    #[default]
    Platens,
    /// A membrane's dead loads: every face particle carries p A_f / N_f
    /// along the inward normal (`GroupMotion::loaded`).
    Membrane,
}

/// Settings of one triaxial test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TriaxialConfig {
    /// Confining pressure sigma_3 \[Pa\] (>= 0).
    pub confinement_pa: f64,
    /// How the pressure is applied to the lateral faces.
    pub lateral: Lateral,
    /// Duration of the linear ramp of the confining pressure \[s\].
    pub confine_ramp_s: f64,
    /// Hold at the full confining pressure before the axial loading \[s\].
    pub hold_s: f64,
    /// Nominal axial strain rate after the ramp \[1/s\].
    pub strain_rate: f64,
    /// Duration of the linear ramp of the end layers' velocity \[s\].
    pub ramp_time_s: f64,
    /// Stop at this axial strain \[-\].
    pub max_strain: f64,
    /// Beams break (strength) or not.
    pub breaking: bool,
    /// Time step \[s\].
    pub dt_s: f64,
    /// One curve point every this many steps.
    pub sample_every: u64,
    /// Stop once sigma_1 has fallen below this fraction of its peak after
    /// the peak \[-\] (the bar has failed and carries nothing more).
    pub stop_fraction: f64,
}

impl TriaxialConfig {
    /// The strength test at confinement `p` \[Pa\]: 250/s (four times the
    /// uniaxial strength test's 62.5/s, so that a test to 15 % strain takes
    /// 60,000 steps; 0.17 % strain per wave transit of the 16 mm bar) after
    /// the uniaxial test's 20 µs ramp, the pressure ramped over 40 µs and
    /// held for 20 µs (about six and three transits).
    pub fn strength(p: f64) -> Self {
        Self {
            confinement_pa: p,
            lateral: Lateral::default(),
            confine_ramp_s: 40e-6,
            hold_s: 20e-6,
            strain_rate: 250.0,
            ramp_time_s: 20e-6,
            max_strain: 0.15,
            breaking: true,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            sample_every: 50,
            stop_fraction: 0.3,
        }
    }

    fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |m: String| Err(CalibrationError::Config(format!("triaxial test: {m}")));
        if !(self.confinement_pa.is_finite() && self.confinement_pa >= 0.0) {
            return bad(format!("the confining pressure must not be negative, got {} Pa", self.confinement_pa));
        }
        for (name, v) in [
            ("strain rate", self.strain_rate),
            ("ramp time", self.ramp_time_s),
            ("max strain", self.max_strain),
            ("time step", self.dt_s),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be positive, got {v}"));
            }
        }
        if self.confine_ramp_s.is_nan() || self.hold_s.is_nan() || self.confine_ramp_s < 0.0 || self.hold_s < 0.0 {
            return bad("the confinement ramp and hold must not be negative".into());
        }
        if self.sample_every == 0 {
            return bad("sample interval must be at least 1 step".into());
        }
        Ok(())
    }
}

/// Broken beams by the term that broke them.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize)]
pub struct BreakTally {
    /// Through the strain term alone.
    pub stretch: u64,
    /// Through the bending term alone.
    pub bend: u64,
    /// Through the combination.
    pub both: u64,
}

impl BreakTally {
    /// Counts the breaks of the last step(s) (`events`).
    pub fn add(&mut self, events: &[shatter_kernel::events::BreakEvent]) {
        for e in events {
            match e.mode {
                BreakMode::Stretch => self.stretch += 1,
                BreakMode::Bend => self.bend += 1,
                BreakMode::Both => self.both += 1,
            }
        }
    }

    /// All broken beams.
    pub fn total(&self) -> u64 {
        self.stretch + self.bend + self.both
    }

    /// The term that broke most beams: `stretch`, `bend`, `both`, or `-` when none broke.
    pub fn dominant(&self) -> &'static str {
        if self.total() == 0 {
            "-"
        } else if self.stretch >= self.bend && self.stretch >= self.both {
            BreakMode::Stretch.name()
        } else if self.bend >= self.both {
            BreakMode::Bend.name()
        } else {
            BreakMode::Both.name()
        }
    }

    /// The breaks since `earlier`.
    pub fn since(&self, earlier: &Self) -> Self {
        Self { stretch: self.stretch - earlier.stretch, bend: self.bend - earlier.bend, both: self.both - earlier.both }
    }
}

/// One point of a triaxial curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TriaxialPoint {
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Axial strain since the start of the axial loading, positive in
    /// compression \[-\] (0 through the confinement stage).
    pub axial_strain: f64,
    /// Axial stress sigma_1, positive in compression \[Pa\].
    pub axial_stress_pa: f64,
    /// Lateral stress measured back across the mid-planes, positive in
    /// compression \[Pa\].
    pub lateral_stress_pa: f64,
    /// Beams broken so far, by term.
    pub broken: BreakTally,
}

/// The result of one triaxial test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TriaxialResult {
    /// The requested confining pressure sigma_3 \[Pa\].
    pub confinement_pa: f64,
    /// Particles in the two end layers.
    pub layer_particles: [usize; 2],
    /// Particles on the lateral faces +y, -y, +z, -z.
    pub face_particles: [usize; 4],
    /// Cross-section of the bar \[m^2\].
    pub area_m2: f64,
    /// Lateral stress measured back at the end of the confinement stage
    /// \[Pa\] (the requested one in equilibrium).
    pub lateral_stress_confined_pa: f64,
    /// Axial stress at the end of the confinement stage \[Pa\] (the
    /// requested one in equilibrium: the load is hydrostatic).
    pub axial_stress_confined_pa: f64,
    /// Peak axial stress sigma_1 \[Pa\].
    pub peak_stress_pa: f64,
    /// Axial strain at the peak \[-\].
    pub strain_at_peak: f64,
    /// Lateral stress measured back at the peak \[Pa\].
    pub lateral_stress_at_peak_pa: f64,
    /// sigma_1 at the last point \[Pa\]: the residual strength when the curve
    /// fell after its peak.
    pub final_stress_pa: f64,
    /// Axial strain at the last point \[-\].
    pub final_strain: f64,
    /// Whether sigma_1 fell after the peak by more than 5 % of it before
    /// the test ended (a peak, then a residual), rather than still rising
    /// or flat at the strain limit.
    pub softened: bool,
    /// Beams of the bar.
    pub beams: usize,
    /// Beams broken during the confinement stage, by term.
    pub broken_in_confinement: BreakTally,
    /// Beams broken from the start of the axial loading to the peak, by
    /// term.
    pub broken_to_peak: BreakTally,
    /// Beams broken over the whole test, by term.
    pub broken_at_end: BreakTally,
    /// The curve (both stages).
    pub curve: Vec<TriaxialPoint>,
}

/// The lateral faces: outward normal axis (1 = y, 2 = z) and side (+1, -1).
const FACES: [(usize, f64); 4] = [(1, 1.0), (1, -1.0), (2, 1.0), (2, -1.0)];

/// The motion group of the first lateral face (end layers are 1 and 2).
const FIRST_FACE_GROUP: u8 = 3;

/// Runs one triaxial test of `specimen` (long axis x) under `readings`.
pub fn run<E: Executor>(
    specimen: &ImpactSpecimen,
    readings: &CalibrationReadings,
    cfg: &TriaxialConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<TriaxialResult, CalibrationError> {
    cfg.validate()?;
    let (lo, hi) = bounding_box(specimen);
    let d = largest_diameter(specimen);
    let mut particles = specimen.particles.clone();
    let mut layers = [Vec::new(), Vec::new()];
    let mut faces: [Vec<usize>; 4] = Default::default();
    // Mid-plane halves for the lateral stress: (axis, side) -> particles.
    for (i, p) in particles.iter_mut().enumerate() {
        let (x, r) = (p.position, p.radius);
        p.group = 0;
        if x.x - lo.x < d {
            layers[0].push(i);
            p.group = 1;
        } else if hi.x - x.x < d {
            layers[1].push(i);
            p.group = 2;
        } else {
            // The nearest lateral face within half a D_max of the particle's edge.
            let gap = |f: usize| {
                let (axis, side) = FACES[f];
                if side > 0.0 { hi[axis] - (x[axis] + r) } else { (x[axis] - r) - lo[axis] }
            };
            if let Some(f) = (0..4).filter(|&f| gap(f) < 0.5 * d).min_by(|&a, &b| gap(a).total_cmp(&gap(b))) {
                faces[f].push(i);
                p.group = FIRST_FACE_GROUP + f as u8;
            }
        }
    }
    if layers.iter().any(|l| l.is_empty()) || faces.iter().any(|f| f.is_empty()) {
        return Err(CalibrationError::Config(format!(
            "triaxial test: the specimen ({:.2} x {:.2} x {:.2} mm) is too small for two end layers of one D_max and \
             four loaded lateral faces ({:?} layer particles, {:?} face particles)",
            (hi.x - lo.x) * 1e3,
            (hi.y - lo.y) * 1e3,
            (hi.z - lo.z) * 1e3,
            layers.iter().map(Vec::len).collect::<Vec<_>>(),
            faces.iter().map(Vec::len).collect::<Vec<_>>()
        )));
    }
    let size = hi - lo;
    let area = size.y * size.z;
    let gauge_length = size.x - 2.0 * d;
    // Face f's area between the end layers: its length times its width.
    let face_area = |f: usize| gauge_length * if FACES[f].0 == 1 { size.z } else { size.y };
    let centre = 0.5 * (lo + hi);
    // The lateral particles on each side of the mid-planes y = y_c, z = z_c.
    let halves: [Vec<usize>; 4] = FACES.map(|(axis, side)| {
        (0..particles.len())
            .filter(|&i| particles[i].group == 0 || particles[i].group >= FIRST_FACE_GROUP)
            .filter(|&i| side * (particles[i].position[axis] - centre[axis]) > 0.0)
            .collect()
    });

    let mut model = readings.model(specimen, cfg.dt_s, cfg.breaking);
    // The servo's impedance: rho c of a bar of the beams' modulus [Pa s/m].
    let impedance = (model.beam.material.youngs_modulus * specimen.material.density).sqrt();
    // The pressure p on every lateral face, inward: a membrane's dead
    // loads, or each face a rigid platen servo-controlled on the measured
    // face stresses `sigma_f` [Pa].
    let load = |model: &mut shatter_kernel::Model, p: f64, sigma_f: &[f64; 4]| {
        for (f, (axis, side)) in FACES.iter().enumerate() {
            let g = &mut model.groups[FIRST_FACE_GROUP as usize + f];
            *g = match cfg.lateral {
                Lateral::Membrane => {
                    let mut force = Vec3::zeros();
                    force[*axis] = -side * p * face_area(f) / faces[f].len() as f64;
                    GroupMotion::loaded(force, Vec3::zeros())
                }
                Lateral::Platens => {
                    let mut m = GroupMotion::FREE;
                    m.axes[*axis] = true;
                    m.velocity[*axis] = -side * 0.5 * (p - sigma_f[f]) / impedance;
                    m
                }
            };
        }
    };
    load(&mut model, 0.0, &[0.0; 4]);
    let platen = GroupMotion { axes: [true, false, false], ..GroupMotion::FREE };
    model.groups[1] = platen;
    model.groups[2] = platen;
    let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
    sim.run(0, exec)?;

    let confine_steps =
        if cfg.confinement_pa > 0.0 { ((cfg.confine_ramp_s + cfg.hold_s) / cfg.dt_s).ceil() as u64 } else { 0 };
    let axial_steps = strain_controlled_steps(cfg.max_strain, cfg.strain_rate, cfg.ramp_time_s, cfg.dt_s);
    let total = confine_steps + axial_steps;

    let centroid_x = |xs: &[Vec3], l: &[usize]| l.iter().map(|&i| xs[i].x).sum::<f64>() / l.len() as f64;
    // sigma_1 and the measured sigma_3 of the current forces (the loads of
    // the step just taken subtracted: what the rest of the bar exerts).
    let stresses = |sim: &Simulation| {
        let f = sim.stepper.forces();
        let internal = |i: usize| {
            let g = particles[i].group as usize;
            if g == 0 { f[i] } else { f[i] - sim.model.groups[g].force }
        };
        let fx = |l: &[usize]| l.iter().map(|&i| internal(i).x).sum::<f64>();
        let axial = 0.5 * (fx(&layers[1]) - fx(&layers[0])) / area;
        let on_faces: [f64; 4] = core::array::from_fn(|h| {
            let (axis, side) = FACES[h];
            side * faces[h].iter().map(|&i| internal(i)[axis]).sum::<f64>() / face_area(h)
        });
        let lateral = (0..4)
            .map(|h| {
                let (axis, side) = FACES[h];
                side * halves[h].iter().map(|&i| internal(i)[axis]).sum::<f64>() / face_area(h)
            })
            .sum::<f64>()
            / 4.0;
        (axial, lateral, on_faces)
    };

    let mut curve = Vec::new();
    let mut tally = BreakTally::default();
    let ramp = cfg.confine_ramp_s.max(cfg.dt_s);
    let (mut sigma_1, mut sigma_f) = (0.0, [0.0; 4]);
    for step in 1..=confine_steps {
        let t = sim.state.clock.time + cfg.dt_s;
        let p = cfg.confinement_pa * (t / ramp).min(1.0);
        load(&mut sim.model, p, &sigma_f);
        let v = 0.5 * (p - sigma_1) / impedance;
        sim.model.groups[1].velocity.x = v;
        sim.model.groups[2].velocity.x = -v;
        let r = sim.step(exec)?;
        (sigma_1, _, sigma_f) = stresses(&sim);
        tally.add(sim.stepper.events().as_slice());
        sim.stepper.events_mut().clear();
        if step % cfg.sample_every == 0 || step == confine_steps {
            let (axial, lateral, _) = stresses(&sim);
            curve.push(TriaxialPoint {
                time_s: r.time,
                axial_strain: 0.0,
                axial_stress_pa: axial,
                lateral_stress_pa: lateral,
                broken: tally,
            });
            tick(step, total);
        }
    }
    let (axial_confined, lateral_confined) =
        curve.last().map_or((0.0, 0.0), |p| (p.axial_stress_pa, p.lateral_stress_pa));
    let broken_in_confinement = tally;

    // Stage 2: the end layers under strain control, the faces still loaded.
    let gauge = centroid_x(sim.state.particles.positions(), &layers[1])
        - centroid_x(sim.state.particles.positions(), &layers[0]);
    let v_end = 0.5 * cfg.strain_rate * gauge;
    let t_start = sim.state.clock.time;
    let mut peak = (0.0f64, 0.0f64, 0.0f64, broken_in_confinement);
    for step in 1..=axial_steps {
        let t = sim.state.clock.time + cfg.dt_s - t_start;
        let v = v_end * (t / cfg.ramp_time_s).min(1.0);
        sim.model.groups[1].velocity.x = v;
        sim.model.groups[2].velocity.x = -v;
        load(&mut sim.model, cfg.confinement_pa, &sigma_f);
        let r = sim.step(exec)?;
        tally.add(sim.stepper.events().as_slice());
        sim.stepper.events_mut().clear();
        let (axial, lateral, on_faces) = stresses(&sim);
        sigma_f = on_faces;
        if step % cfg.sample_every != 0 && step != axial_steps {
            continue;
        }
        let xs = sim.state.particles.positions();
        let strain = 1.0 - (centroid_x(xs, &layers[1]) - centroid_x(xs, &layers[0])) / gauge;
        if !(axial.is_finite() && lateral.is_finite()) {
            return Err(CalibrationError::Config("triaxial test: the stress is not finite".into()));
        }
        curve.push(TriaxialPoint {
            time_s: r.time,
            axial_strain: strain,
            axial_stress_pa: axial,
            lateral_stress_pa: lateral,
            broken: tally,
        });
        tick(confine_steps + step, total);
        if axial > peak.0 {
            peak = (axial, strain, lateral, tally);
        }
        if cfg.breaking && strain > peak.1 && axial < cfg.stop_fraction * peak.0 {
            break;
        }
    }
    let last = curve.last().copied().ok_or_else(|| CalibrationError::Config("triaxial test: no sample".into()))?;
    Ok(TriaxialResult {
        confinement_pa: cfg.confinement_pa,
        layer_particles: [layers[0].len(), layers[1].len()],
        face_particles: faces.each_ref().map(Vec::len),
        area_m2: area,
        lateral_stress_confined_pa: lateral_confined,
        axial_stress_confined_pa: axial_confined,
        peak_stress_pa: peak.0,
        strain_at_peak: peak.1,
        lateral_stress_at_peak_pa: peak.2,
        final_stress_pa: last.axial_stress_pa,
        final_strain: last.axial_strain,
        softened: last.axial_stress_pa < 0.95 * peak.0,
        beams: specimen.beams.len(),
        broken_in_confinement,
        broken_to_peak: peak.3.since(&broken_in_confinement),
        broken_at_end: tally,
        curve,
    })
}

/// The curve as CSV (stresses in Pa, compression positive).
pub fn curve_csv(r: &TriaxialResult) -> String {
    let mut s =
        String::from("time_s,axial_strain,sigma1_pa,lateral_stress_pa,broken_stretch,broken_bend,broken_both\n");
    for p in &r.curve {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{},{},{}\n",
            p.time_s,
            p.axial_strain,
            p.axial_stress_pa,
            p.lateral_stress_pa,
            p.broken.stretch,
            p.broken.bend,
            p.broken.both
        ));
    }
    s
}
