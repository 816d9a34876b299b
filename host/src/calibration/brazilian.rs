//! The Brazilian test (docs/envelope.md): a disc compressed across a
//! diameter between two platens splits along the loaded diameter under the
//! tension across it; its indirect tensile strength is
//! sigma_t = 2 P / (pi D t) (Hondros' elastic solution at the centre of
//! the disc), P the peak load \[N\], D the diameter and t the thickness \[m\].
//!
//! * The disc: the particles of the bar that lie wholly inside the largest
//!   cylinder about the bar's centre with its axis along z (diameter D =
//!   the smaller of the bar's x and y extents, thickness t = its z extent,
//!   radii included), and the beams between them.
//! * The platens: the particles within one D_max of the disc's rim and
//!   within [`BrazilianConfig::arc_half_angle_rad`] of the loaded diameter
//!   (the y axis), at the top and at the bottom: two motion groups whose
//!   y-velocity is prescribed (free along x and z, as the uniaxial test's
//!   layers), ramped to the diametral strain rate. The load P is the mean
//!   of the y-reactions of the two platens.
//! * The diametral strain: the change of the platens' centroid distance
//!   over its initial value, positive in compression.

use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::GroupMotion;
use shatter_kernel::sets::BeamInit;

use super::triaxial::BreakTally;
use super::{CalibrationError, CalibrationReadings, Tick, bounding_box, largest_diameter, strain_controlled_steps};
use crate::simulation::Simulation;
use crate::specimen::ImpactSpecimen;

/// The indirect tensile strength 2 P / (pi D t) \[Pa\] of a disc of
/// diameter `diameter_m` and thickness `thickness_m` \[m\] split by the load
/// `load_n` \[N\].
pub fn tensile_strength(load_n: f64, diameter_m: f64, thickness_m: f64) -> f64 {
    2.0 * load_n / (std::f64::consts::PI * diameter_m * thickness_m)
}

/// Settings of one Brazilian test.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BrazilianConfig {
    /// Half-angle of the loading arc of each platen, seen from the disc's
    /// axis \[rad\].
    pub arc_half_angle_rad: f64,
    /// Nominal diametral strain rate after the ramp \[1/s\].
    pub strain_rate: f64,
    /// Duration of the linear velocity ramp \[s\].
    pub ramp_time_s: f64,
    /// Stop at this diametral strain \[-\].
    pub max_strain: f64,
    /// Time step \[s\].
    pub dt_s: f64,
    /// One curve point every this many steps.
    pub sample_every: u64,
    /// Stop once the load has fallen below this fraction of its peak after
    /// the peak \[-\] (the disc has split).
    pub stop_fraction: f64,
}

impl Default for BrazilianConfig {
    /// A 15 degree half-arc (the flattened Brazilian test's 2 alpha of
    /// about 30 degrees, enough platen particles at a few particles per
    /// radius), the uniaxial strength test's 62.5/s after 20 µs, to 6 %
    /// strain or the split.
    fn default() -> Self {
        Self {
            arc_half_angle_rad: 15f64.to_radians(),
            strain_rate: 62.5,
            ramp_time_s: 20e-6,
            max_strain: 0.06,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            sample_every: 50,
            stop_fraction: 0.3,
        }
    }
}

/// One point of the load curve.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BrazilianPoint {
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Diametral strain, positive in compression \[-\].
    pub strain: f64,
    /// Load P \[N\].
    pub load_n: f64,
    /// 2 P / (pi D t) \[Pa\].
    pub stress_pa: f64,
    /// Beams broken so far, by term.
    pub broken: BreakTally,
}

/// The result of a Brazilian test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BrazilianResult {
    /// Disc diameter D \[m\].
    pub diameter_m: f64,
    /// Disc thickness t \[m\].
    pub thickness_m: f64,
    /// Particles of the disc.
    pub particles: usize,
    /// Beams of the disc.
    pub beams: usize,
    /// Particles of the two platens.
    pub platen_particles: [usize; 2],
    /// Peak load P \[N\].
    pub peak_load_n: f64,
    /// Indirect tensile strength 2 P / (pi D t) \[Pa\].
    pub tensile_strength_pa: f64,
    /// Diametral strain at the peak \[-\].
    pub strain_at_peak: f64,
    /// Beams broken up to the peak, by term.
    pub broken_to_peak: BreakTally,
    /// Beams broken at the end, by term.
    pub broken_at_end: BreakTally,
    /// The load curve.
    pub curve: Vec<BrazilianPoint>,
}

/// The disc cut from `bar`: its particles (the bar's order kept), the beams
/// between them (renumbered), diameter and thickness \[m\].
pub fn disc(bar: &ImpactSpecimen) -> (ImpactSpecimen, f64, f64) {
    let (lo, hi) = bounding_box(bar);
    let centre = 0.5 * (lo + hi);
    let diameter = (hi.x - lo.x).min(hi.y - lo.y);
    let thickness = hi.z - lo.z;
    let radial = |x: &Vec3| (x.x - centre.x).hypot(x.y - centre.y);
    let mut index = vec![u32::MAX; bar.particles.len()];
    let mut particles = Vec::new();
    for (i, p) in bar.particles.iter().enumerate() {
        if radial(&p.position) <= 0.5 * diameter - p.radius {
            index[i] = particles.len() as u32;
            particles.push(*p);
        }
    }
    // A monotone renumbering keeps i < j and each beam's reference.
    let beams: Vec<BeamInit> = bar
        .beams
        .iter()
        .filter(|b| index[b.i as usize] != u32::MAX && index[b.j as usize] != u32::MAX)
        .map(|b| BeamInit { i: index[b.i as usize], j: index[b.j as usize], ..*b })
        .collect();
    let volume = std::f64::consts::PI * 0.25 * diameter * diameter * thickness;
    (
        ImpactSpecimen { particles, beams, volume_m3: volume, material: bar.material, seed: bar.seed },
        diameter,
        thickness,
    )
}

/// Runs the Brazilian test of the disc cut from `bar` ([`disc`]) under
/// `readings`.
pub fn run<E: Executor>(
    bar: &ImpactSpecimen,
    readings: &CalibrationReadings,
    cfg: &BrazilianConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<BrazilianResult, CalibrationError> {
    for (name, v) in [
        ("arc half-angle", cfg.arc_half_angle_rad),
        ("strain rate", cfg.strain_rate),
        ("ramp time", cfg.ramp_time_s),
        ("max strain", cfg.max_strain),
        ("time step", cfg.dt_s),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(CalibrationError::Config(format!("Brazilian test: {name} must be positive, got {v}")));
        }
    }
    if cfg.sample_every == 0 {
        return Err(CalibrationError::Config("Brazilian test: sample interval must be at least 1 step".into()));
    }
    let (specimen, diameter, thickness) = disc(bar);
    let d = largest_diameter(bar);
    let (lo, hi) = bounding_box(bar);
    let centre = 0.5 * (lo + hi);
    let mut particles = specimen.particles.clone();
    let mut platens = [Vec::new(), Vec::new()];
    for (i, p) in particles.iter_mut().enumerate() {
        let (dx, dy) = (p.position.x - centre.x, p.position.y - centre.y);
        let near_rim = dx.hypot(dy) + p.radius > 0.5 * diameter - d;
        let in_arc = dx.abs().atan2(dy.abs()) <= cfg.arc_half_angle_rad;
        p.group = 0;
        if near_rim && in_arc {
            let k = usize::from(dy > 0.0);
            platens[k].push(i);
            p.group = 1 + k as u8;
        }
    }
    if platens.iter().any(|p| p.len() < 2) || specimen.beams.is_empty() {
        return Err(CalibrationError::Config(format!(
            "Brazilian test: the disc (D {:.2} mm, {} particles) is too coarse for two platens of a {:.0} degree \
             half-arc ({} and {} particles): use a finer --particle-diameter",
            diameter * 1e3,
            particles.len(),
            cfg.arc_half_angle_rad.to_degrees(),
            platens[0].len(),
            platens[1].len()
        )));
    }
    let centroid_y = |xs: &[Vec3], l: &[usize]| l.iter().map(|&i| xs[i].y).sum::<f64>() / l.len() as f64;
    let x0: Vec<Vec3> = particles.iter().map(|p| p.position).collect();
    let gauge = centroid_y(&x0, &platens[1]) - centroid_y(&x0, &platens[0]);
    let v_end = 0.5 * cfg.strain_rate * gauge;
    let mut model = readings.model(&specimen, cfg.dt_s, true);
    let platen = GroupMotion { axes: [false, true, false], ..GroupMotion::FREE };
    model.groups[1] = platen;
    model.groups[2] = platen;
    let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
    sim.run(0, exec)?;
    let total = strain_controlled_steps(cfg.max_strain, cfg.strain_rate, cfg.ramp_time_s, cfg.dt_s);
    let mut curve = Vec::new();
    let mut tally = BreakTally::default();
    let mut peak = (0.0f64, 0.0f64, BreakTally::default());
    for step in 1..=total {
        let t = sim.state.clock.time + cfg.dt_s;
        let v = v_end * (t / cfg.ramp_time_s).min(1.0);
        sim.model.groups[1].velocity.y = v;
        sim.model.groups[2].velocity.y = -v;
        let r = sim.step(exec)?;
        tally.add(sim.stepper.events().as_slice());
        sim.stepper.events_mut().clear();
        if step % cfg.sample_every != 0 && step != total {
            continue;
        }
        let xs = sim.state.particles.positions();
        let strain = 1.0 - (centroid_y(xs, &platens[1]) - centroid_y(xs, &platens[0])) / gauge;
        let f = sim.stepper.forces();
        let fy = |l: &[usize]| l.iter().map(|&i| f[i].y).sum::<f64>();
        let load = 0.5 * (fy(&platens[1]) - fy(&platens[0]));
        if !load.is_finite() {
            return Err(CalibrationError::Config("Brazilian test: the load is not finite".into()));
        }
        curve.push(BrazilianPoint {
            time_s: r.time,
            strain,
            load_n: load,
            stress_pa: tensile_strength(load, diameter, thickness),
            broken: tally,
        });
        tick(step, total);
        if load > peak.0 {
            peak = (load, strain, tally);
        }
        if strain > peak.1 && load < cfg.stop_fraction * peak.0 {
            break;
        }
    }
    Ok(BrazilianResult {
        diameter_m: diameter,
        thickness_m: thickness,
        particles: particles.len(),
        beams: specimen.beams.len(),
        platen_particles: [platens[0].len(), platens[1].len()],
        peak_load_n: peak.0,
        tensile_strength_pa: tensile_strength(peak.0, diameter, thickness),
        strain_at_peak: peak.1,
        broken_to_peak: peak.2,
        broken_at_end: tally,
        curve,
    })
}

/// The load curve as CSV.
pub fn curve_csv(r: &BrazilianResult) -> String {
    let mut s = String::from("time_s,diametral_strain,load_n,stress_pa,broken_stretch,broken_bend,broken_both\n");
    for p in &r.curve {
        s.push_str(&format!(
            "{:e},{:e},{:e},{:e},{},{},{}\n",
            p.time_s, p.strain, p.load_n, p.stress_pa, p.broken.stretch, p.broken.bend, p.broken.both
        ));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::tensile_strength;

    /// Hondros' formula on its own: a 50 mm disc 25 mm thick split at 10 kN
    /// has sigma_t = 2e4 / (pi 1.25e-3) = 5.093 MPa.
    #[test]
    fn the_indirect_tensile_strength_is_two_p_over_pi_d_t() {
        let s = tensile_strength(1e4, 0.05, 0.025);
        assert!((s - 5.092_958_178_9e6).abs() < 1.0, "{s}");
        // Linear in the load, inverse in D and t.
        assert!((tensile_strength(2e4, 0.05, 0.025) - 2.0 * s).abs() < 1e-6);
        assert!((tensile_strength(1e4, 0.1, 0.025) - 0.5 * s).abs() < 1e-6);
    }
}
