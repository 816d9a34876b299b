//! The wave-transit test of docs/model.md, "Calibration": the boundary layer at the x_min
//! face (particles within one D_max of it) gets a short x-velocity pulse,
//! v(t) = v_0 sin^2(pi t/t_p) for t < t_p, and is held at rest after it;
//! no plate, breaking off.
//!
//! Stations are slabs one D_max (or one mean beam length, if longer) thick
//! at fixed distances from the pulsed
//! layer's centroid; each records the mean x-velocity of its particles at
//! every step. A station's arrival time is the first time that velocity
//! reaches 10 % of its peak (linear interpolation between steps). The run
//! stops when the front reaches the far end (the last slab), so no
//! reflection reaches a station. The wave speed is the least-squares slope
//! of station distance against arrival time, which removes the common
//! delay of the pulse's rise.

use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::math::Vec3;
use shatter_kernel::params::GroupMotion;

use super::{CalibrationError, CalibrationReadings, Tick, bounding_box, largest_diameter, linear_fit};
use crate::simulation::Simulation;
use crate::specimen::ImpactSpecimen;

/// Settings of the wave test.
#[derive(Clone, Debug, PartialEq)]
pub struct WaveConfig {
    /// Peak velocity of the pulse v_0 \[m/s\].
    pub amplitude_m_s: f64,
    /// Duration of the pulse t_p \[s\].
    pub pulse_s: f64,
    /// Station positions as fractions of the distance from the pulsed
    /// layer to the far end \[-\].
    pub stations: Vec<f64>,
    /// Fraction of the peak that marks arrival \[-\].
    pub threshold: f64,
    /// Time step \[s\].
    pub dt_s: f64,
    /// Stop after this simulated time at the latest \[s\].
    pub max_time_s: f64,
}

impl Default for WaveConfig {
    /// 1 m/s over 2 µs, stations at 20, 35, 50 and 65 % of the length, 10 %
    /// of the peak.
    fn default() -> Self {
        Self {
            amplitude_m_s: 1.0,
            pulse_s: 2e-6,
            stations: vec![0.2, 0.35, 0.5, 0.65],
            threshold: 0.1,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            max_time_s: 100e-6,
        }
    }
}

/// One station's record.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Station {
    /// Distance from the pulsed layer's centroid \[m\].
    pub distance_m: f64,
    /// Particles in the slab.
    pub particles: usize,
    /// Peak mean x-velocity \[m/s\].
    pub peak_velocity_m_s: f64,
    /// Arrival time \[s\], if the front arrived.
    pub arrival_s: Option<f64>,
    /// The mean x-velocity, one value per step \[m/s\].
    pub velocity_m_s: Vec<f64>,
}

/// The result of the wave test.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct WaveResult {
    /// Wave speed from the slope \[m/s\].
    pub speed_m_s: Option<f64>,
    /// Wave speed in the bulk: the same stations restricted to particles
    /// more than [`BULK_MARGIN`] D_max inside the lateral faces \[m/s\].
    pub bulk_speed_m_s: Option<f64>,
    /// Time step of the records \[s\].
    pub dt_s: f64,
    /// The stations.
    pub stations: Vec<Station>,
}

/// Depth of the surface layer left out of the bulk, in D_max \[-\].
pub const BULK_MARGIN: f64 = 2.0;

/// Runs the wave test on `specimen` (long axis x) under `readings`.
pub fn run<E: Executor>(
    specimen: &ImpactSpecimen,
    readings: &CalibrationReadings,
    cfg: &WaveConfig,
    exec: &E,
    tick: Tick<'_>,
) -> Result<WaveResult, CalibrationError> {
    if !(cfg.amplitude_m_s.is_finite() && cfg.amplitude_m_s > 0.0 && cfg.pulse_s > 0.0 && cfg.dt_s > 0.0) {
        return Err(CalibrationError::Config("wave test: amplitude, pulse and time step must be positive".into()));
    }
    if cfg.stations.len() < 2 || cfg.stations.iter().any(|&s| !(s > 0.0 && s < 1.0)) {
        return Err(CalibrationError::Config("wave test: needs at least two stations inside (0, 1)".into()));
    }
    let (lo, hi) = bounding_box(specimen);
    let d = largest_diameter(specimen);
    let mut particles = specimen.particles.clone();
    let source: Vec<usize> = (0..particles.len()).filter(|&i| particles[i].position.x - lo.x < d).collect();
    for &i in &source {
        particles[i].group = 1;
    }
    let x_src = source.iter().map(|&i| particles[i].position.x).sum::<f64>() / source.len().max(1) as f64;
    let far = hi.x - 0.5 * d;
    let mean_l0 = specimen.beams.iter().map(|b| b.reference.l0).sum::<f64>() / specimen.beams.len().max(1) as f64;
    // Half a slab, a hair wider so that a site exactly on its edge counts.
    let half = 0.5 * d.max(mean_l0) * (1.0 + 1e-9);
    let slab = |x: f64| -> Vec<usize> {
        (0..particles.len())
            .filter(|&i| (particles[i].position.x - x).abs() <= half && particles[i].group == 0)
            .collect()
    };
    let mut stations: Vec<(f64, Vec<usize>)> =
        cfg.stations.iter().map(|&f| x_src + f * (far - x_src)).map(|x| (x - x_src, slab(x))).collect();
    let end = slab(far);
    let bulk: Vec<Vec<usize>> = stations
        .iter()
        .map(|(_, l)| {
            let inside = |i: &usize| {
                let p = particles[*i].position;
                p.y - lo.y > BULK_MARGIN * d
                    && hi.y - p.y > BULK_MARGIN * d
                    && p.z - lo.z > BULK_MARGIN * d
                    && hi.z - p.z > BULK_MARGIN * d
            };
            l.iter().copied().filter(inside).collect()
        })
        .collect();
    if source.is_empty() || end.is_empty() || stations.iter().any(|s| s.1.is_empty()) {
        return Err(CalibrationError::Config("wave test: the specimen is too short for its stations".into()));
    }
    let mut model = readings.model(specimen, cfg.dt_s, false);
    model.groups[1] = GroupMotion { velocity: Vec3::zeros(), axes: [true, false, false], ..GroupMotion::FREE };
    let mut sim = Simulation::new(model, &particles, &specimen.beams)?;
    sim.run(0, exec)?;
    let total = (cfg.max_time_s / cfg.dt_s).ceil() as u64;
    let mut records: Vec<Vec<f64>> = vec![Vec::new(); stations.len()];
    let mut bulk_records: Vec<Vec<f64>> = vec![Vec::new(); bulk.len()];
    let mut end_peak = 0.0f64;
    let mean_vx = |sim: &Simulation, l: &[usize]| {
        l.iter().map(|&i| sim.state.particles.velocity(i).x).sum::<f64>() / l.len() as f64
    };
    for step in 1..=total {
        let t = sim.state.clock.time + cfg.dt_s;
        let s = (std::f64::consts::PI * t / cfg.pulse_s).sin();
        sim.model.groups[1].velocity.x = if t < cfg.pulse_s { cfg.amplitude_m_s * s * s } else { 0.0 };
        sim.step(exec)?;
        for (rec, (_, l)) in records.iter_mut().zip(&stations) {
            rec.push(mean_vx(&sim, l));
        }
        for (rec, l) in bulk_records.iter_mut().zip(&bulk) {
            if !l.is_empty() {
                rec.push(mean_vx(&sim, l));
            }
        }
        let v_end = mean_vx(&sim, &end);
        if !v_end.is_finite() {
            return Err(CalibrationError::Config("wave test: the velocities are not finite".into()));
        }
        end_peak = end_peak.max(v_end);
        if step % 100 == 0 {
            tick(step, total);
        }
        // The front has reached the far end: stop before any reflection returns.
        if end_peak >= cfg.threshold * cfg.amplitude_m_s && v_end < end_peak {
            break;
        }
    }
    let bulk_arrivals: Vec<(f64, f64)> = bulk_records
        .iter()
        .zip(&stations)
        .filter(|(v, _)| !v.is_empty())
        .filter_map(|(v, (distance, _))| {
            let peak = v.iter().cloned().fold(0.0, f64::max);
            Some((arrival(v, cfg.threshold * peak, cfg.dt_s)?, *distance))
        })
        .collect();
    let bulk_speed = linear_fit(bulk_arrivals).map(|(c, _)| c);
    let out: Vec<Station> = stations
        .drain(..)
        .zip(records)
        .map(|((distance_m, l), v)| {
            let peak = v.iter().cloned().fold(0.0, f64::max);
            let arrival_s = arrival(&v, cfg.threshold * peak, cfg.dt_s);
            Station { distance_m, particles: l.len(), peak_velocity_m_s: peak, arrival_s, velocity_m_s: v }
        })
        .collect();
    let speed = linear_fit(out.iter().filter_map(|s| Some((s.arrival_s?, s.distance_m)))).map(|(c, _)| c);
    Ok(WaveResult { speed_m_s: speed, bulk_speed_m_s: bulk_speed, dt_s: cfg.dt_s, stations: out })
}

/// First time the record `v` (one value per step, the first at t = dt)
/// reaches `level` > 0, linearly interpolated \[s\].
pub fn arrival(v: &[f64], level: f64, dt: f64) -> Option<f64> {
    if level.is_nan() || level <= 0.0 {
        return None;
    }
    let k = v.iter().position(|&x| x >= level)?;
    let before = if k == 0 { 0.0 } else { v[k - 1] };
    let frac = (level - before) / (v[k] - before);
    Some(dt * (k as f64 + frac))
}
