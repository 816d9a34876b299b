//! The instruments of `shatter impact --stress-at` (docs/stress-field.md):
//! the stress field at chosen times, the stress path of the contact cap,
//! and for every break what broke the beam and under which local stress.
//!
//! They follow a run step by step ([`Instruments::after_step`], called by
//! [`super::ImpactRun::step`]) and read the state the step ended on through
//! the virial of [`crate::analysis::stress`]. The breaks' records cost two
//! particles' stresses each; the field is formed only at the requested
//! times, the cap's path every [`PATH_EVERY`] steps up to the last of them.
//!
//! The heights are those of the initial configuration above the
//! specimen's lowest point, over its diameter D, and the fifths of the
//! height those of [`crate::analysis::damage`], so that a break, a
//! particle or a contact stays in the layer it started in.

use std::collections::HashSet;
use std::fmt::Write as _;

use serde::{Deserialize, Serialize};
use shatter_kernel::breaking;
use shatter_kernel::params::StrainRule;
use shatter_kernel::{BreakEvent, BreakMode, Vec3};

use super::specimen_info::SpecimenInfo;
use crate::analysis::stress::{self, Cell, Cylindrical, Invariants, MapGrid, VirialProbe};
use crate::simulation::Simulation;

/// The p-wave speed of the calibrated material \[m/s\] (docs/calibration.md):
/// the compressive front is taken to reach height h above the lowest point
/// at t_contact + h/c_p.
pub const P_WAVE_M_S: f64 = 2251.0;

/// The cap's stress path is sampled every this many steps.
pub const PATH_EVERY: u64 = 50;

/// Layers of the height (fifths), as [`crate::analysis::damage`].
pub const LAYERS: usize = 5;

/// The cap: particles that start within this height above the lowest
/// point \[D\] ...
pub const CAP_HEIGHT: f64 = 0.2;
/// ... and this distance from the axis \[D\] ...
pub const CAP_RADIUS: f64 = 0.1;
/// ... in this many bands of height.
pub const CAP_BANDS: usize = 4;

/// Cells per specimen diameter of the stress maps.
pub const CELLS_PER_DIAMETER: f64 = 20.0;

/// What one break was made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BreakRecord {
    /// Signed axial strain eps = (L - l0)/l0 \[-\].
    pub strain: f64,
    /// End bending angles |theta_i|, |theta_j| \[rad\].
    pub angles: [f64; 2],
    /// The beam's thresholds eps_th \[-\] and theta_th \[rad\].
    pub thresholds: [f64; 2],
    /// The rule's left-hand side (eps/eps_th)^2 + theta/theta_th' at the
    /// end of the step, theta_th' the angle threshold under the run's
    /// compression rule (`breaking::angle_threshold`) (the rule read the predicted state: this is >= 1
    /// up to the corrector's change).
    pub criterion: f64,
    /// Pressure and largest shear of the two ends' volume-weighted mean
    /// stress at the end of the step \[Pa\].
    pub local: Invariants,
    /// Initial height of the midpoint above the lowest point \[D\].
    pub height: f64,
    /// Time of the break less the compressive front's arrival at that
    /// height, t_contact + h/c_p \[s\] (`None` before the first contact).
    pub after_front_s: Option<f64>,
}

/// One row of the cap's stress path.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CapSample {
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Band of height (0: lowest).
    pub band: usize,
    /// Particles in it.
    pub count: usize,
    /// Their volume-weighted mean stress \[Pa\].
    pub mean: Cylindrical,
    /// Its pressure and shear \[Pa\].
    pub invariants: Invariants,
}

/// What holds one fifth of the height at one time.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Holding {
    /// Intact beams (by initial midpoint).
    pub intact_beams: u64,
    /// Touching pairs (by the initial midpoint of the pair).
    pub contacts: u64,
    /// Of these, pairs not joined by an intact beam.
    pub unbonded_contacts: u64,
    /// Mean normal force of the contacts \[N\].
    pub mean_contact_force_n: f64,
    /// Mean normal force of the unbonded contacts \[N\].
    pub mean_unbonded_contact_force_n: f64,
}

/// The field at one requested time.
#[derive(Clone, Debug, PartialEq)]
pub struct Snapshot {
    /// The time asked for \[s\].
    pub requested_s: f64,
    /// The end of the first step at or after it \[s\].
    pub time_s: f64,
    /// The meridional map.
    pub cells: Vec<Cell>,
    /// What holds each fifth.
    pub holding: Vec<Holding>,
    /// Plate force at that step \[N\] (the sum of the plate's normal forces).
    pub plate_force_n: f64,
    /// Radius of the plate contact \[m\]: the largest distance from the
    /// axis of a particle touching the plate, plus its contact's own
    /// radius sqrt(R_i xi_i).
    pub contact_radius_m: f64,
    /// The contact radius that the second moment of the particles' Hertz
    /// forces on the plate gives \[m\]: a Hertz pressure over radius a has
    /// <r^2>_F = (2/5) a^2, so a = sqrt(5/2 sum F_i r_i^2/sum F_i), with F_i
    /// proportional to sqrt(R_i) xi_i^(3/2) (the elastic part).
    pub contact_radius_moment_m: f64,
}

/// The geometry the instruments measure in.
#[derive(Clone, Debug)]
struct Geometry {
    initial: Vec<Vec3>,
    bottom_m: f64,
    diameter_m: f64,
    grid: MapGrid,
}

impl Geometry {
    fn height(&self, p: &Vec3) -> f64 {
        (p.z - self.bottom_m) / self.diameter_m
    }

    fn layer(&self, p: &Vec3) -> usize {
        ((self.height(p) * LAYERS as f64).floor().max(0.0) as usize).min(LAYERS - 1)
    }
}

/// The instruments of one run.
pub struct Instruments {
    probe: VirialProbe,
    geometry: Geometry,
    /// Requested times, ascending \[s\].
    times_s: Vec<f64>,
    next: usize,
    cap: Vec<Vec<usize>>,
    /// The snapshots taken so far.
    pub snapshots: Vec<Snapshot>,
    /// The cap's path so far.
    pub path: Vec<CapSample>,
    /// One record per break since the instruments started (the last
    /// `breaks.len()` events of the run).
    pub breaks: Vec<BreakRecord>,
    /// The modes and released energies of those breaks, for the summary.
    modes: Vec<(BreakMode, f64)>,
}

impl Instruments {
    /// Instruments for `sim`, placed with `initial` positions \[m\], of
    /// specimen `info`, taking the field at `times_s` \[s\].
    pub fn new(sim: &Simulation, initial: &[Vec3], info: &SpecimenInfo, times_s: &[f64]) -> Self {
        let radii = sim.state.particles.radii();
        let bottom_m = initial.iter().zip(radii).map(|(p, r)| p.z - r).fold(f64::INFINITY, f64::min);
        let diameter_m = info.diameter_m();
        let size_m = diameter_m / CELLS_PER_DIAMETER;
        let z0_m = sim.model.plate.map_or(bottom_m, |p| p.height);
        let grid = MapGrid {
            axis_m: [info.centre_m[0], info.centre_m[1]],
            z0_m,
            size_m,
            nr: (0.55 * CELLS_PER_DIAMETER).ceil() as usize,
            nz: (1.05 * CELLS_PER_DIAMETER).ceil() as usize,
        };
        let geometry = Geometry { initial: initial.to_vec(), bottom_m, diameter_m, grid };
        let mut cap = vec![Vec::new(); CAP_BANDS];
        for (i, p) in initial.iter().enumerate() {
            let (h, r) = (geometry.height(p), (p.x - grid.axis_m[0]).hypot(p.y - grid.axis_m[1]) / diameter_m);
            if h < CAP_HEIGHT && r < CAP_RADIUS {
                cap[((h / CAP_HEIGHT * CAP_BANDS as f64) as usize).min(CAP_BANDS - 1)].push(i);
            }
        }
        let mut times_s = times_s.to_vec();
        times_s.sort_by(f64::total_cmp);
        Self {
            probe: VirialProbe::new(sim, info.volume_m3),
            geometry,
            times_s,
            next: 0,
            cap,
            snapshots: Vec::new(),
            path: Vec::new(),
            breaks: Vec::new(),
            modes: Vec::new(),
        }
    }

    /// Skips the requested times already past (a resumed run).
    pub fn skip_until(&mut self, time_s: f64) {
        while self.next < self.times_s.len() && self.times_s[self.next] < time_s {
            self.next += 1;
        }
    }

    /// Reads the state after a step: the records of its breaks `events`,
    /// a snapshot when a requested time is reached, the cap's path.
    /// `contact_start_s` is the first plate contact \[s\].
    pub fn after_step(&mut self, sim: &Simulation, events: &[BreakEvent], contact_start_s: Option<f64>) {
        let (step, time) = (sim.state.clock.step, sim.state.clock.time);
        let due = self.next < self.times_s.len() && time >= self.times_s[self.next] - 0.5 * sim.model.dt;
        let path_due = step.is_multiple_of(PATH_EVERY) && self.times_s.last().is_some_and(|&t| time <= t);
        if events.is_empty() && !due && !path_due {
            return;
        }
        self.probe.update(sim);
        for e in events {
            let r = self.record(sim, e, contact_start_s);
            self.breaks.push(r);
            self.modes.push((e.mode, e.energy));
        }
        if path_due {
            self.sample_path(sim);
        }
        while self.next < self.times_s.len() && time >= self.times_s[self.next] - 0.5 * sim.model.dt {
            let snap = self.snapshot(sim, self.times_s[self.next]);
            self.snapshots.push(snap);
            self.next += 1;
        }
    }

    fn record(&self, sim: &Simulation, e: &BreakEvent, contact_start_s: Option<f64>) -> BreakRecord {
        let beams = &sim.state.beams;
        let k = self.probe.beam_position(e.beam);
        let (i, j) = beams.ends(k);
        let (i, j) = (i as usize, j as usize);
        let d = stress::beam_response(sim, k).deformation;
        let (eps_th, theta_th) = beams.thresholds(k);
        let b = &sim.model.breaking;
        let eps = match b.strain_rule {
            StrainRule::TensionOnly => d.strain.max(0.0),
            StrainRule::Squared => d.strain,
        };
        let theta = breaking::angle_threshold(d.strain, eps_th, theta_th, b.compression);
        let criterion = (eps / eps_th).powi(2) + d.angle(b.angle_rule) / theta;
        let (vi, vj) = (self.probe.volume(i), self.probe.volume(j));
        let mean = (self.probe.stress(sim, i) * vi + self.probe.stress(sim, j) * vj) / (vi + vj);
        let mid = (self.geometry.initial[i] + self.geometry.initial[j]) * 0.5;
        let height = self.geometry.height(&mid);
        BreakRecord {
            strain: d.strain,
            angles: [d.angle_i, d.angle_j],
            thresholds: [eps_th, theta_th],
            criterion,
            local: stress::invariants(&mean),
            height,
            after_front_s: contact_start_s.map(|t0| e.time - (t0 + height * self.geometry.diameter_m / P_WAVE_M_S)),
        }
    }

    fn sample_path(&mut self, sim: &Simulation) {
        let x = sim.state.particles.positions();
        for (band, members) in self.cap.iter().enumerate() {
            let stresses: Vec<_> = members.iter().map(|&i| self.probe.stress(sim, i)).collect();
            let mean = stress::mean_cylindrical(members, x, &stresses, self.probe.volumes(), self.geometry.grid.axis_m);
            self.path.push(CapSample {
                time_s: sim.state.clock.time,
                band,
                count: members.len(),
                mean,
                invariants: stress::invariants(&mean.tensor()),
            });
        }
    }

    fn snapshot(&mut self, sim: &Simulation, requested_s: f64) -> Snapshot {
        let field = self.probe.field(sim);
        let x = sim.state.particles.positions();
        let cells = stress::meridional_map(&self.geometry.grid, x, &field, self.probe.volumes());
        let plate_force_n = sim.last_report().map_or(0.0, |r| r.plate_force);
        let z_w = sim.model.plate.map_or(f64::NEG_INFINITY, |p| p.height);
        let radii = sim.state.particles.radii();
        let axis = self.geometry.grid.axis_m;
        let contact_radius_m = x
            .iter()
            .zip(radii)
            .filter_map(|(p, &r)| {
                let xi = r - (p.z - z_w);
                (xi > 0.0).then(|| (p.x - axis[0]).hypot(p.y - axis[1]) + (r * xi).sqrt())
            })
            .fold(0.0, f64::max);
        let (mut w, mut wr2) = (0.0, 0.0);
        for (p, &r) in x.iter().zip(radii) {
            let xi = r - (p.z - z_w);
            if xi > 0.0 {
                let f = r.sqrt() * xi * xi.sqrt();
                w += f;
                wr2 += f * ((p.x - axis[0]).powi(2) + (p.y - axis[1]).powi(2));
            }
        }
        let contact_radius_moment_m = if w > 0.0 { (2.5 * wr2 / w).sqrt() } else { 0.0 };
        Snapshot {
            requested_s,
            time_s: sim.state.clock.time,
            cells,
            holding: self.holding(sim),
            plate_force_n,
            contact_radius_m,
            contact_radius_moment_m,
        }
    }

    /// What holds each fifth now: intact beams, contacts and their forces.
    fn holding(&self, sim: &Simulation) -> Vec<Holding> {
        let beams = &sim.state.beams;
        let g = &self.geometry;
        let mut h = vec![Holding::default(); LAYERS];
        let mut intact = HashSet::new();
        for k in 0..beams.len() {
            if beams.is_broken(k) {
                continue;
            }
            let (i, j) = beams.ends(k);
            intact.insert((i.min(j), i.max(j)));
            h[g.layer(&((g.initial[i as usize] + g.initial[j as usize]) * 0.5))].intact_beams += 1;
        }
        let mut sum = [(0.0, 0.0); LAYERS];
        for (i, j, f) in self.probe.contacts(sim) {
            let l = g.layer(&((g.initial[i] + g.initial[j]) * 0.5));
            h[l].contacts += 1;
            sum[l].0 += f;
            if !intact.contains(&(i as u32, j as u32)) {
                h[l].unbonded_contacts += 1;
                sum[l].1 += f;
            }
        }
        for (l, x) in h.iter_mut().enumerate() {
            x.mean_contact_force_n = if x.contacts > 0 { sum[l].0 / x.contacts as f64 } else { 0.0 };
            x.mean_unbonded_contact_force_n =
                if x.unbonded_contacts > 0 { sum[l].1 / x.unbonded_contacts as f64 } else { 0.0 };
        }
        h
    }

    /// The summary's `forensics` key.
    pub fn summary(&self) -> Forensics {
        let mut layers = vec![LayerForensics::default(); LAYERS];
        let mut delays: Vec<Vec<f64>> = vec![Vec::new(); LAYERS];
        for (r, &(mode, energy)) in self.breaks.iter().zip(&self.modes) {
            let l = ((r.height * LAYERS as f64).floor().max(0.0) as usize).min(LAYERS - 1);
            let x = &mut layers[l];
            x.breaks += 1;
            x.compressed += (r.strain < 0.0) as u64;
            match mode {
                BreakMode::Stretch => x.stretch += 1,
                BreakMode::Bend => x.bend += 1,
                BreakMode::Both => x.both += 1,
            }
            x.released_j += energy;
            x.mean_pressure_pa += r.local.pressure;
            x.mean_max_shear_pa += r.local.max_shear;
            if let Some(d) = r.after_front_s {
                delays[l].push(d);
            }
        }
        for (x, d) in layers.iter_mut().zip(&mut delays) {
            let n = x.breaks.max(1) as f64;
            x.compressed_share = x.compressed as f64 / n;
            x.stretch_share = x.stretch as f64 / n;
            x.bend_share = x.bend as f64 / n;
            x.both_share = x.both as f64 / n;
            x.mean_pressure_pa /= n;
            x.mean_max_shear_pa /= n;
            d.sort_by(f64::total_cmp);
            x.median_after_front_s = (!d.is_empty()).then(|| d[d.len() / 2]);
        }
        Forensics {
            p_wave_m_s: P_WAVE_M_S,
            breaks: self.breaks.len() as u64,
            below_criterion: self.breaks.iter().filter(|r| r.criterion < 1.0).count() as u64,
            layers,
            holding: self
                .snapshots
                .iter()
                .map(|s| HoldingAt { time_s: s.time_s, plate_force_n: s.plate_force_n, layers: s.holding.clone() })
                .collect(),
        }
    }

    /// The extra columns of `broken_beams.csv`.
    pub const BREAK_COLUMNS: &str =
        "strain,angle_i_rad,angle_j_rad,eps_th,theta_th,criterion,pressure_pa,max_shear_pa,height_d,after_front_s";

    /// Event `k`'s extra columns (empty fields for an event before the
    /// instruments started), `n_events` the run's events.
    pub fn break_columns(&self, k: usize, n_events: usize) -> String {
        let first = n_events.saturating_sub(self.breaks.len());
        let Some(r) = k.checked_sub(first).and_then(|k| self.breaks.get(k)) else {
            return ",".repeat(9);
        };
        format!(
            "{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
            r.strain,
            r.angles[0],
            r.angles[1],
            r.thresholds[0],
            r.thresholds[1],
            r.criterion,
            r.local.pressure,
            r.local.max_shear,
            r.height,
            r.after_front_s.map_or(String::new(), |d| format!("{d:e}"))
        )
    }

    /// The files of the instruments: `stress/stress_t<T>us.csv` per
    /// snapshot, `stress/snapshots.csv` (time, plate force, contact
    /// radius), `stress/cap_path.csv`, `forensics.csv` and `forensics_holding.csv`, as (relative
    /// path, bytes).
    pub fn files(&self) -> Vec<(String, Vec<u8>)> {
        let mut out: Vec<(String, Vec<u8>)> = self
            .snapshots
            .iter()
            .map(|s| {
                (format!("stress/stress_t{}us.csv", time_label(s.requested_s)), stress::map_csv(&s.cells).into_bytes())
            })
            .collect();
        let mut path = String::from(
            "time_s,band,z_from_d,z_to_d,count,pressure_pa,max_shear_pa,sigma_rr_pa,sigma_tt_pa,sigma_zz_pa,sigma_rz_pa\n",
        );
        for p in &self.path {
            let w = CAP_HEIGHT / CAP_BANDS as f64;
            let _ = writeln!(
                path,
                "{:e},{},{},{},{},{:e},{:e},{:e},{:e},{:e},{:e}",
                p.time_s,
                p.band,
                p.band as f64 * w,
                (p.band + 1) as f64 * w,
                p.count,
                p.invariants.pressure,
                p.invariants.max_shear,
                p.mean.rr,
                p.mean.tt,
                p.mean.zz,
                p.mean.rz
            );
        }
        out.push(("stress/cap_path.csv".into(), path.into_bytes()));
        let mut snaps = String::from(
            "requested_s,time_s,label,plate_force_n,contact_radius_m,contact_radius_moment_m,specimen_diameter_m,cell_m\n",
        );
        for s in &self.snapshots {
            let _ = writeln!(
                snaps,
                "{:e},{:e},{},{:e},{:e},{:e},{:e},{:e}",
                s.requested_s,
                s.time_s,
                time_label(s.requested_s),
                s.plate_force_n,
                s.contact_radius_m,
                s.contact_radius_moment_m,
                self.geometry.diameter_m,
                self.geometry.grid.size_m
            );
        }
        out.push(("stress/snapshots.csv".into(), snaps.into_bytes()));
        let summary = self.summary();
        out.push(("forensics.csv".into(), summary.csv().into_bytes()));
        out.push(("forensics_holding.csv".into(), summary.holding_csv().into_bytes()));
        out
    }

    /// The map grid the snapshots use.
    pub fn grid(&self) -> &MapGrid {
        &self.geometry.grid
    }

    /// The specimen's diameter \[m\] and its lowest point \[m\].
    pub fn extent_m(&self) -> (f64, f64) {
        (self.geometry.diameter_m, self.geometry.bottom_m)
    }
}

/// `t` \[s\] in microseconds for a file name: `5`, `12.5`.
pub fn time_label(t: f64) -> String {
    let us = t * 1e6;
    let s = format!("{us:.3}");
    s.trim_end_matches('0').trim_end_matches('.').to_string()
}

/// The breaks of one fifth of the height.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct LayerForensics {
    /// Breaks.
    pub breaks: u64,
    /// Breaks with eps < 0 at the break.
    pub compressed: u64,
    /// Their share \[-\].
    pub compressed_share: f64,
    /// Breaks through the strain term alone.
    pub stretch: u64,
    /// Breaks through the angle term alone.
    pub bend: u64,
    /// Breaks through both or their sum.
    pub both: u64,
    /// Shares of the three \[-\].
    pub stretch_share: f64,
    /// See [`Self::stretch_share`].
    pub bend_share: f64,
    /// See [`Self::stretch_share`].
    pub both_share: f64,
    /// Elastic energy the broken beams held \[J\].
    pub released_j: f64,
    /// Mean local pressure at the breaks \[Pa\].
    pub mean_pressure_pa: f64,
    /// Mean local largest shear at the breaks \[Pa\].
    pub mean_max_shear_pa: f64,
    /// Median time of the break after the compressive front's arrival \[s\].
    pub median_after_front_s: Option<f64>,
}

/// What holds the fifths at one time.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct HoldingAt {
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Plate force then \[N\].
    pub plate_force_n: f64,
    /// Per fifth, from the bottom.
    pub layers: Vec<Holding>,
}

/// `summary.json`'s `forensics`: the breaks per fifth of the height and
/// what holds each fifth at the requested times.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Forensics {
    /// The p-wave speed the front's arrival is computed with \[m/s\].
    pub p_wave_m_s: f64,
    /// Breaks recorded.
    pub breaks: u64,
    /// Breaks whose criterion at the end of the step is below 1 (the
    /// corrector moved them back under the threshold).
    pub below_criterion: u64,
    /// Per fifth of the height, from the bottom.
    pub layers: Vec<LayerForensics>,
    /// At each requested time.
    pub holding: Vec<HoldingAt>,
}

impl Forensics {
    /// `forensics.csv`: one row per fifth, then the holding rows.
    pub fn csv(&self) -> String {
        let mut s = String::from(
            "layer,breaks,compressed_share,stretch_share,bend_share,both_share,released_j,mean_pressure_pa,mean_max_shear_pa,median_after_front_s\n",
        );
        for (l, x) in self.layers.iter().enumerate() {
            let _ = writeln!(
                s,
                "{l},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
                x.breaks,
                x.compressed_share,
                x.stretch_share,
                x.bend_share,
                x.both_share,
                x.released_j,
                x.mean_pressure_pa,
                x.mean_max_shear_pa,
                x.median_after_front_s.map_or(String::new(), |d| format!("{d:e}"))
            );
        }
        s
    }

    /// The holding table as CSV (one row per time and fifth).
    pub fn holding_csv(&self) -> String {
        let mut s = String::from(
            "time_s,plate_force_n,layer,intact_beams,contacts,unbonded_contacts,mean_contact_force_n,mean_unbonded_contact_force_n\n",
        );
        for h in &self.holding {
            for (l, x) in h.layers.iter().enumerate() {
                let _ = writeln!(
                    s,
                    "{:e},{:e},{l},{},{},{},{:e},{:e}",
                    h.time_s,
                    h.plate_force_n,
                    x.intact_beams,
                    x.contacts,
                    x.unbonded_contacts,
                    x.mean_contact_force_n,
                    x.mean_unbonded_contact_force_n
                );
            }
        }
        s
    }
}
