//! The calibration driver: [`run`] takes a [`CalibrationPlan`] (what to
//! measure, on which specimens, under which readings and material), runs
//! the fit if asked and the measurements, writes `calibration.json`, the
//! CSV curves and the plots, and returns the [`Calibration`]. It prints
//! nothing; progress bars go to stderr on a terminal only
//! ([`crate::progress::visible`]), never when `progress` is off.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::ValueEnum;
use indicatif::{ProgressBar, ProgressDrawTarget};
use serde::Serialize;
use shatter_kernel::beam::BeamStiffness;

use super::brazilian::{self, BrazilianConfig, BrazilianResult};
use super::contact_time::{self, DropConfig, DropResult};
use super::csv::{curve_csv, wave_csv};
use super::eigen::{self, EigenResult};
use super::envelope::Envelope;
use super::fit;
use super::paper;
use super::triaxial::{self, Lateral, TriaxialConfig, TriaxialResult};
use super::uniaxial::{self, Loading, UniaxialConfig, UniaxialResult};
use super::wave::{self, WaveConfig, WaveResult};
use super::{CalibrationError, CalibrationReadings, bounding_box, density};
use crate::material::{Material, MaterialFile};
use crate::parallel::Rayon;
use crate::specimen::preset::generate_cached;
use crate::specimen::{ImpactSpecimen, Shape, Specimen, SpecimenParams, shape_name, trim};

/// A measurement `--only` can select.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Measurement {
    /// Young's modulus and Poisson's ratio (breaking off).
    E,
    /// Tensile and compressive strength (breaking on).
    Strength,
    /// The tension test alone (breaking on).
    Tension,
    /// The compression test alone (breaking on).
    Compression,
    /// p-wave speed.
    Wave,
    /// Sphere-on-plate contact time, breaking off and on.
    Contact,
    /// Highest natural frequency and omega_max dt of the bar (`--specimen`, which may be a sphere).
    Eigen,
    /// Density.
    Density,
    /// Confined (triaxial) compression of the bar at every `--confinement`
    /// (run only when named).
    Triaxial,
    /// The Brazilian test of a disc cut from the bar (run only when named).
    Brazilian,
}

/// The fit of `--fit`: E_b, nu_b and one threshold scale fitted on the bar
/// until E, nu and the compressive strength meet `targets`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FitPlan {
    /// How close is close enough, and how long to try.
    pub tolerances: fit::Tolerances,
}

/// Everything one calibration does, SI units: the plain settings that
/// `shatter calibrate`'s flags (or a binding) fill in.
#[derive(Clone, Debug, PartialEq)]
pub struct CalibrationPlan {
    /// The bar to test (`.shs`, long axis x); `None`: the 16 x 8 x 8 mm
    /// bar of [`bar_params`], generated and cached.
    pub bar: Option<PathBuf>,
    /// The sphere of the contact-time test; `None`: the paper's 16 mm
    /// sphere of [`contact_sphere_params`].
    pub sphere: Option<PathBuf>,
    /// A bar of this size \[m\] cut about the centre of `bar` before the
    /// tests.
    pub cut: Option<[f64; 3]>,
    /// Seed of generated specimens and of the thresholds.
    pub seed: u64,
    /// D_max of generated specimens \[m\].
    pub particle_diameter_m: f64,
    /// The measurements to run (empty: all).
    pub measurements: Vec<Measurement>,
    /// Output folder.
    pub out_dir: PathBuf,
    /// Worker threads (0: one per core).
    pub threads: usize,
    /// Whether to show progress bars (on a terminal only).
    pub progress: bool,
    /// Time step \[s\].
    pub dt_s: f64,
    /// The readings; with a `material` or a fit, its beam law and Weibull
    /// shape take the place of the readings'.
    pub readings: CalibrationReadings,
    /// Nominal strain rate of the strength tests \[1/s\].
    pub strength_rate: f64,
    /// Nominal strain rate of the elastic test \[1/s\].
    pub elastic_rate: f64,
    /// Largest strain of the strength tests \[-\].
    pub max_strain: f64,
    /// Impact speed of the contact-time test \[m/s\].
    pub impact_speed_m_s: f64,
    /// The material of the tests (with a fit: its starting point); `None`:
    /// the specimens' own.
    pub material: Option<MaterialFile>,
    /// The targets of a fit, checked whether or not one is asked for.
    pub targets: fit::Targets,
    /// The fit, if one is asked for.
    pub fit: Option<FitPlan>,
    /// Confining pressures of the triaxial tests \[Pa\].
    pub confinements_pa: Vec<f64>,
    /// Largest axial strain of the triaxial tests \[-\].
    pub triaxial_max_strain: f64,
    /// Nominal axial strain rate of the triaxial tests \[1/s\].
    pub triaxial_rate: f64,
    /// How the triaxial tests apply the confinement.
    pub lateral: Lateral,
}

impl Default for CalibrationPlan {
    /// A plain `shatter calibrate` (its flags' defaults read from here; a
    /// test checks the two agree): every measurement of the generated
    /// bar and sphere at D_max 0.5 mm, seed 1, dt 10 ns, strength tests at
    /// 62.5 /s to 4 % strain, the elastic test at 10 /s, the contact test
    /// at 115 m/s, no fit; triaxial tests (when named) at 0, 50, 100, 200,
    /// 400 and 800 MPa at 250 /s to 15 % axial strain.
    fn default() -> Self {
        Self {
            bar: None,
            sphere: None,
            cut: None,
            seed: 1,
            particle_diameter_m: 0.5e-3,
            measurements: Vec::new(),
            out_dir: PathBuf::from("calibration"),
            threads: 0,
            progress: true,
            dt_s: shatter_kernel::params::DEFAULT_DT_S,
            readings: CalibrationReadings::default(),
            strength_rate: 62.5,
            elastic_rate: 10.0,
            max_strain: 0.04,
            impact_speed_m_s: 115.0,
            material: None,
            targets: fit::Targets::default(),
            fit: None,
            confinements_pa: [0.0, 50e6, 100e6, 200e6, 400e6, 800e6].to_vec(),
            triaxial_max_strain: TriaxialConfig::strength(0.0).max_strain,
            triaxial_rate: TriaxialConfig::strength(0.0).strain_rate,
            lateral: Lateral::default(),
        }
    }
}

impl CalibrationPlan {
    /// Whether `m` is to be measured: every measurement when none is
    /// named, but the envelope's (triaxial, Brazilian: minutes each) only
    /// when named.
    pub fn wants(&self, m: Measurement) -> bool {
        let named_only = matches!(m, Measurement::Triaxial | Measurement::Brazilian);
        (self.measurements.is_empty() && !named_only) || self.measurements.contains(&m)
    }

    /// Checks every setting; the message names the flag of `shatter
    /// calibrate` that sets it.
    pub fn validate(&self) -> Result<(), CalibrationError> {
        let bad = |m: String| Err(CalibrationError::Config(m));
        if !(self.readings.weibull_shape.is_finite() && self.readings.weibull_shape > 0.0) {
            return bad(format!("--weibull-shape must be positive, got {}", self.readings.weibull_shape));
        }
        for (name, v) in [
            ("--strength-rate", self.strength_rate),
            ("--elastic-rate", self.elastic_rate),
            ("--max-strain", self.max_strain),
            ("--triaxial-rate", self.triaxial_rate),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(format!("{name} must be positive, got {v}"));
            }
        }
        if let Some(p) = self.confinements_pa.iter().find(|p| !(p.is_finite() && **p >= 0.0)) {
            return bad(format!("--confinement must not be negative, got {p} Pa"));
        }
        if self.wants(Measurement::Triaxial) && self.confinements_pa.is_empty() {
            return bad("--confinement: the triaxial test needs at least one confining pressure".into());
        }
        if !(self.triaxial_max_strain.is_finite() && self.triaxial_max_strain > 0.0 && self.triaxial_max_strain < 1.0) {
            return bad(format!("--triaxial-max-strain must be in (0, 1), got {}", self.triaxial_max_strain));
        }
        if self.impact_speed_m_s <= 0.0 {
            return bad(format!("--impact-speed must be positive, got {} m/s", self.impact_speed_m_s));
        }
        // The targets are checked whatever is measured, so that a typo is
        // refused before minutes of measurement rather than at the fit.
        let poisson = self.targets.poisson_ratio;
        if !(poisson > -1.0 && poisson < 0.5) {
            return bad(format!("--target-poisson-ratio must be in (-1, 0.5), got {poisson}"));
        }
        if let Some(e) = self.targets.tensile_strain_at_peak
            && !(e.is_finite() && e > 0.0 && e < 1.0)
        {
            return bad(format!("--target-tensile-strain must be in (0, 1), got {e}"));
        }
        if let Err(e) = self.targets.validate() {
            return bad(e);
        }
        if let Some(f) = &self.fit
            && !(f.tolerances.strength.is_finite() && f.tolerances.strength > 0.0)
        {
            return bad(format!("--fit-strength-tolerance must be positive, got {}", f.tolerances.strength));
        }
        if self.particle_diameter_m > 4e-3 {
            return bad(format!(
                "--particle-diameter {} m is too coarse for an 8 mm wide bar",
                self.particle_diameter_m
            ));
        }
        Ok(())
    }
}

/// Generation parameters of the calibration bar at D_max `d` \[m\]: the
/// paper's recipe on a 37 x 37 x 37 lattice per 0.5 mm (the compacted
/// cluster, radius about 10.5 mm, must hold the bar's half-diagonal of
/// 9.8 mm), spacing 1.2 d, beam diameter d.
pub fn bar_params(d: f64, seed: u64) -> SpecimenParams {
    scaled(d, seed, 37.0, Shape::BAR)
}

/// Generation parameters of the 16 mm sphere at D_max `d` \[m\] (the paper's
/// specimen at d = 0.5 mm).
pub fn contact_sphere_params(d: f64, seed: u64) -> SpecimenParams {
    scaled(d, seed, 30.0, Shape::PAPER)
}

fn scaled(d: f64, seed: u64, sites_per_half_mm: f64, shape: Shape) -> SpecimenParams {
    let paper = SpecimenParams::paper();
    let n = (sites_per_half_mm * paper.d_max / d).ceil().max(4.0) as u32;
    // (d / d_max first, so that d = d_max gives the paper's bits and its cached specimen.)
    let material = Material { beam_diameter: paper.material.beam_diameter * (d / paper.d_max), ..paper.material };
    SpecimenParams { seed, lattice: [n; 3], d_max: d, spacing: 1.2 * d, material, shape, ..paper }
}

fn specimen_from(
    file: Option<&Path>,
    params: SpecimenParams,
    readings: &CalibrationReadings,
    seed: u64,
    cut: Option<[f64; 3]>,
) -> Result<ImpactSpecimen, CalibrationError> {
    let s = match file {
        Some(p) => Specimen::load(p).map_err(|e| CalibrationError::Specimen(e.to_string()))?,
        None => generate_cached(&params).map_err(|e| CalibrationError::Specimen(e.to_string()))?,
    };
    let mut imp = ImpactSpecimen::from_specimen(&s);
    if let Some(size) = cut {
        let shape = Shape::Bar { size };
        (imp.particles, imp.beams) = trim::trim(&imp.particles, &imp.beams, &shape);
        imp.volume_m3 = shape.volume();
        if imp.particles.is_empty() || imp.beams.is_empty() {
            return Err(CalibrationError::Config(format!(
                "--cut {}: the bar holds no particles or beams",
                shape_name(&shape)
            )));
        }
    }
    readings.redraw_thresholds(&mut imp, seed);
    Ok(imp)
}

/// Mass over volume of the bar's bulk: particles whose centres lie more
/// than 2 D_max inside every face of the bounding box \[kg/m^3\].
fn bulk_density(b: &ImpactSpecimen) -> Option<f64> {
    let (lo, hi) = bounding_box(b);
    let margin = 2.0 * super::largest_diameter(b);
    let (lo, hi) = (lo.add_scalar(margin), hi.add_scalar(-margin));
    let size = hi - lo;
    if size.iter().any(|&s| s <= 0.0) {
        return None;
    }
    let inside = |p: &shatter_kernel::math::Vec3| (0..3).all(|k| p[k] > lo[k] && p[k] < hi[k]);
    let mass: f64 = b.particles.iter().filter(|p| inside(&p.position)).map(|p| p.mass).sum();
    Some(mass / (size.x * size.y * size.z))
}

/// Wall time of each measurement \[s\].
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct WallTimes {
    /// Loading or generating the specimens \[s\].
    pub specimens_s: f64,
    /// Elastic test \[s\].
    pub e_s: Option<f64>,
    /// Both strength tests \[s\].
    pub strength_s: Option<f64>,
    /// Wave test \[s\].
    pub wave_s: Option<f64>,
    /// Both drops \[s\].
    pub contact_s: Option<f64>,
    /// Lanczos \[s\].
    pub eigen_s: Option<f64>,
    /// Every triaxial test \[s\].
    pub triaxial_s: Option<f64>,
    /// The Brazilian test \[s\].
    pub brazilian_s: Option<f64>,
}

/// Everything `shatter calibrate` measured (`calibration.json`; `--json`
/// prints it without the curves).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Calibration {
    /// Young's modulus \[Pa\].
    pub youngs_modulus_pa: Option<f64>,
    /// Poisson's ratio \[-\].
    pub poisson_ratio: Option<f64>,
    /// Tensile strength \[Pa\].
    pub tensile_strength_pa: Option<f64>,
    /// Compressive strength \[Pa\].
    pub compressive_strength_pa: Option<f64>,
    /// Density of the bar \[kg/m^3\].
    pub density_kg_m3: Option<f64>,
    /// Density of the bar's bulk: particles whose centres lie more than 2
    /// D_max inside every face, over that inner box \[kg/m^3\].
    pub bulk_density_kg_m3: Option<f64>,
    /// The bar's mean coordination 2 N_b/N_p \[-\], each beam counted at
    /// both ends (the key's name is older than the distinction; beams per
    /// particle are half of it).
    pub bar_beams_per_particle: Option<f64>,
    /// The contact test's sphere's mean coordination 2 N_b/N_p \[-\] (the
    /// paper's 16 mm sphere: 12.35), as [`Self::bar_beams_per_particle`].
    pub sphere_beams_per_particle: Option<f64>,
    /// p-wave speed \[m/s\].
    pub p_wave_speed_m_s: Option<f64>,
    /// p-wave speed measured in the bulk (stations without the surface
    /// layer) \[m/s\].
    pub bulk_p_wave_speed_m_s: Option<f64>,
    /// c_p = sqrt(E (1 - nu)/((1 + nu)(1 - 2 nu) rho)) of the measured E and
    /// nu with the bulk density \[m/s\].
    pub p_wave_speed_from_moduli_m_s: Option<f64>,
    /// Contact time with breaking on \[s\].
    pub contact_time_s: Option<f64>,
    /// Contact time with breaking off \[s\].
    pub contact_time_elastic_s: Option<f64>,
    /// Hertz's contact time of the sphere, from the measured E and nu (or
    /// the paper's where not measured) \[s\].
    pub hertz_contact_time_s: Option<f64>,
    /// Highest natural frequency \[rad/s\].
    pub omega_max_rad_s: Option<f64>,
    /// omega_max dt \[-\].
    pub omega_max_dt: Option<f64>,
    /// The readings.
    pub readings: CalibrationReadings,
    /// Time step \[s\].
    pub dt_s: f64,
    /// D_max of the bar tested \[m\]: its largest particle's diameter when
    /// the bar was given (`--specimen`), else the generated specimens' D_max.
    pub particle_diameter_m: f64,
    /// Seed.
    pub seed: u64,
    /// Particles and beams of the bar.
    pub bar_particles: usize,
    /// Beams of the bar.
    pub bar_beams: usize,
    /// Bounding box of the bar \[m\].
    pub bar_size_m: [f64; 3],
    /// Warnings (omega_max dt, an incomplete bar, ...).
    pub warnings: Vec<String>,
    /// Wall times.
    pub wall: WallTimes,
    /// The elastic test.
    pub elastic: Option<UniaxialResult>,
    /// The tension test with breaking.
    pub tension: Option<UniaxialResult>,
    /// The compression test with breaking.
    pub compression: Option<UniaxialResult>,
    /// The wave test.
    pub wave: Option<WaveResult>,
    /// The drops, breaking off and on.
    pub drops: Vec<DropResult>,
    /// The eigenvalue search.
    pub eigen: Option<EigenResult>,
    /// The triaxial tests, by confinement.
    pub triaxial: Vec<TriaxialResult>,
    /// The Brazilian test.
    pub brazilian: Option<BrazilianResult>,
    /// The failure envelope of the triaxial and Brazilian tests.
    pub envelope: Option<Envelope>,
}

/// One calibration in progress: its plan, readings, executor and warnings.
struct Session<'a> {
    plan: &'a CalibrationPlan,
    readings: CalibrationReadings,
    exec: Rayon,
    visible: bool,
    warnings: Vec<String>,
}

/// Runs the calibration of `plan`: the fit if asked, the measurements,
/// then `calibration.json`, the CSV curves and the plots in
/// `plan.out_dir`. Returns the results and the files written.
pub fn run(plan: &CalibrationPlan) -> Result<(Calibration, Vec<PathBuf>), CalibrationError> {
    plan.validate()?;
    let exec =
        Rayon::new(plan.threads).map_err(|e| CalibrationError::Config(format!("cannot start the thread pool: {e}")))?;
    let with_material = plan.material.is_some() || plan.fit.is_some();
    let mut material = plan.material.unwrap_or_default();
    let mut readings = plan.readings;
    if with_material {
        // The material's law and shape, not the flags' defaults.
        readings.weibull_shape = material.weibull_shape;
        readings.beam_law = material.beam.law;
    }
    let visible = crate::progress::visible(plan.progress);
    let mut session = Session { plan, readings, exec, visible, warnings: Vec::new() };
    std::fs::create_dir_all(&plan.out_dir)
        .map_err(|e| CalibrationError::Io(format!("cannot create {}: {e}", plan.out_dir.display())))?;
    let t0 = Instant::now();
    let needs_bar = [
        Measurement::E,
        Measurement::Strength,
        Measurement::Tension,
        Measurement::Compression,
        Measurement::Wave,
        Measurement::Eigen,
        Measurement::Density,
        Measurement::Triaxial,
        Measurement::Brazilian,
    ]
    .iter()
    .any(|&m| plan.wants(m));
    let mut bar_spec = if needs_bar || plan.fit.is_some() {
        Some(specimen_from(
            plan.bar.as_deref(),
            bar_params(plan.particle_diameter_m, plan.seed),
            &readings,
            plan.seed,
            plan.cut,
        )?)
    } else {
        None
    };
    let mut fit_files = Vec::new();
    if let (Some(f), Some(b)) = (&plan.fit, &bar_spec) {
        material = session.fit(f, b, material, &mut fit_files)?;
    }
    if with_material && let Some(b) = &mut bar_spec {
        material.apply_specimen(b, plan.seed);
    }
    let sphere = if plan.wants(Measurement::Contact) {
        let mut s = specimen_from(
            plan.sphere.as_deref(),
            contact_sphere_params(plan.particle_diameter_m, plan.seed),
            &readings,
            plan.seed,
            None,
        )?;
        if with_material {
            material.apply_specimen(&mut s, plan.seed);
        }
        Some(s)
    } else {
        None
    };
    let mut wall = WallTimes { specimens_s: t0.elapsed().as_secs_f64(), ..Default::default() };
    let mut cal = session.empty_result(bar_spec.as_ref());
    if let Some(b) = &bar_spec {
        session.measure_bar(b, &mut cal, &mut wall)?;
    }
    if let Some(s) = &sphere {
        session.measure_sphere(s, &mut cal, &mut wall)?;
    }
    if let (Some(e), Some(nu), Some(rho)) = (cal.youngs_modulus_pa, cal.poisson_ratio, cal.bulk_density_kg_m3) {
        cal.p_wave_speed_from_moduli_m_s = Some((e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * rho)).sqrt());
    }
    cal.wall = wall;
    cal.warnings = session.warnings;
    let mut files = write_outputs(&cal, &plan.out_dir)?;
    files.extend(fit_files);
    Ok((cal, files))
}

impl Session<'_> {
    /// Runs `f` with a progress bar named `name`; returns its result and
    /// wall time \[s\].
    fn timed<T>(
        &self,
        name: &str,
        f: impl FnOnce(&dyn Fn(u64, u64)) -> Result<T, CalibrationError>,
    ) -> Result<(T, f64), CalibrationError> {
        let b = bar(self.visible, name);
        let t0 = Instant::now();
        let tick = |done: u64, total: u64| {
            b.set_length(total);
            b.set_position(done);
        };
        let r = f(&tick)?;
        b.finish_and_clear();
        Ok((r, t0.elapsed().as_secs_f64()))
    }

    /// The fit on `bar` from `start`: writes `material.json` and
    /// `fit.json` (their paths pushed on `files`), returns the material.
    fn fit(
        &mut self,
        f: &FitPlan,
        bar: &ImpactSpecimen,
        start: MaterialFile,
        files: &mut Vec<PathBuf>,
    ) -> Result<MaterialFile, CalibrationError> {
        let plan = self.plan;
        let elastic = UniaxialConfig {
            strain_rate: plan.elastic_rate,
            dt_s: plan.dt_s,
            ..UniaxialConfig::elastic(Loading::Tension)
        };
        let strength = fit::StrengthTests::new(plan.strength_rate, plan.max_strain, plan.dt_s);
        let (mut r, _) = self.timed("fit", |t| {
            fit::fit(
                bar,
                plan.seed,
                &self.readings,
                start,
                plan.targets,
                f.tolerances,
                &elastic,
                &strength,
                &self.exec,
                t,
            )
        })?;
        // The material carries the readings it was fitted under.
        r.material = r.material.with_readings(&self.readings.readings);
        let path = plan.out_dir.join("material.json");
        r.material.save(&path).map_err(CalibrationError::Io)?;
        files.push(path);
        let text = serde_json::to_string_pretty(&r).map_err(|e| CalibrationError::Io(e.to_string()))?;
        write_file(&plan.out_dir.join("fit.json"), &(text + "\n"), files)?;
        if !r.converged {
            self.warnings.push(format!(
                "the fit did not meet every target within {} evaluations per stage (fit.json)",
                f.tolerances.max_evaluations
            ));
        }
        Ok(r.material)
    }

    /// The result before any measurement: the settings and the bar's
    /// size (with a warning when the cluster did not hold the nominal bar).
    fn empty_result(&mut self, bar: Option<&ImpactSpecimen>) -> Calibration {
        let plan = self.plan;
        let (mut bar_particles, mut bar_beams, mut bar_size) = (0, 0, [0.0; 3]);
        let mut particle_diameter_m = plan.particle_diameter_m;
        if let Some(b) = bar {
            let (lo, hi) = bounding_box(b);
            bar_size = [hi.x - lo.x, hi.y - lo.y, hi.z - lo.z];
            bar_particles = b.particles.len();
            bar_beams = b.beams.len();
            if plan.bar.is_some() {
                // A given specimen has its own D_max, not the flag's.
                particle_diameter_m = 2.0 * b.particles.iter().map(|p| p.radius).fold(0.0, f64::max);
            }
            if plan.bar.is_none() {
                let nominal = [0.016, 0.008, 0.008];
                if bar_size.iter().zip(nominal).any(|(s, n)| *s < 0.97 * n) {
                    self.warnings.push(format!(
                        "the bar is {:.2} x {:.2} x {:.2} mm, smaller than 16 x 8 x 8 mm: the cluster did not hold it",
                        bar_size[0] * 1e3,
                        bar_size[1] * 1e3,
                        bar_size[2] * 1e3
                    ));
                }
            }
        }
        Calibration {
            youngs_modulus_pa: None,
            poisson_ratio: None,
            tensile_strength_pa: None,
            compressive_strength_pa: None,
            density_kg_m3: None,
            bulk_density_kg_m3: None,
            bar_beams_per_particle: None,
            sphere_beams_per_particle: None,
            p_wave_speed_m_s: None,
            bulk_p_wave_speed_m_s: None,
            p_wave_speed_from_moduli_m_s: None,
            contact_time_s: None,
            contact_time_elastic_s: None,
            hertz_contact_time_s: None,
            omega_max_rad_s: None,
            omega_max_dt: None,
            readings: self.readings,
            dt_s: plan.dt_s,
            particle_diameter_m,
            seed: plan.seed,
            bar_particles,
            bar_beams,
            bar_size_m: bar_size,
            warnings: Vec::new(),
            wall: WallTimes::default(),
            elastic: None,
            tension: None,
            compression: None,
            wave: None,
            drops: Vec::new(),
            eigen: None,
            triaxial: Vec::new(),
            brazilian: None,
            envelope: None,
        }
    }

    /// The bar's measurements: density, E and nu, strengths, wave, eigen.
    fn measure_bar(
        &mut self,
        b: &ImpactSpecimen,
        cal: &mut Calibration,
        wall: &mut WallTimes,
    ) -> Result<(), CalibrationError> {
        let (plan, readings, exec) = (self.plan, self.readings, &self.exec);
        if plan.wants(Measurement::Density) {
            cal.density_kg_m3 = Some(density(b));
            cal.bulk_density_kg_m3 = bulk_density(b);
            cal.bar_beams_per_particle = Some(2.0 * b.beams.len() as f64 / b.particles.len().max(1) as f64);
        }
        if plan.wants(Measurement::E) {
            let cfg = UniaxialConfig {
                strain_rate: plan.elastic_rate,
                dt_s: plan.dt_s,
                ..UniaxialConfig::elastic(Loading::Tension)
            };
            let (r, s) = self.timed("elastic", |t| uniaxial::run(b, &readings, &cfg, exec, t))?;
            cal.youngs_modulus_pa = r.youngs_modulus_pa;
            cal.poisson_ratio = r.poisson_ratio;
            cal.elastic = Some(r);
            wall.e_s = Some(s);
        }
        let loadings: Vec<Loading> =
            [(Loading::Tension, Measurement::Tension), (Loading::Compression, Measurement::Compression)]
                .into_iter()
                .filter(|&(_, m)| plan.wants(Measurement::Strength) || plan.measurements.contains(&m))
                .map(|(l, _)| l)
                .collect();
        if !loadings.is_empty() {
            let t0 = Instant::now();
            for loading in loadings {
                let cfg = UniaxialConfig {
                    strain_rate: plan.strength_rate,
                    max_strain: plan.max_strain,
                    dt_s: plan.dt_s,
                    ..UniaxialConfig::strength(loading)
                };
                let name = if loading == Loading::Tension { "tension" } else { "compression" };
                let (r, _) = self.timed(name, |t| uniaxial::run(b, &readings, &cfg, exec, t))?;
                if loading == Loading::Tension {
                    cal.tensile_strength_pa = Some(r.peak_stress_pa);
                    cal.tension = Some(r);
                } else {
                    cal.compressive_strength_pa = Some(r.peak_stress_pa);
                    cal.compression = Some(r);
                }
            }
            wall.strength_s = Some(t0.elapsed().as_secs_f64());
        }
        if plan.wants(Measurement::Wave) {
            let cfg = WaveConfig { dt_s: plan.dt_s, ..WaveConfig::default() };
            let (r, s) = self.timed("wave", |t| wave::run(b, &readings, &cfg, exec, t))?;
            cal.p_wave_speed_m_s = r.speed_m_s;
            cal.bulk_p_wave_speed_m_s = r.bulk_speed_m_s;
            cal.wave = Some(r);
            wall.wave_s = Some(s);
        }
        self.measure_envelope(b, cal, wall)?;
        if plan.wants(Measurement::Eigen) {
            let model = readings.model(b, plan.dt_s, false);
            let (r, s) = self.timed("eigen", |_| {
                eigen::highest_frequency(
                    &b.particles,
                    &b.beams,
                    BeamStiffness::from_params(&model.beam),
                    plan.dt_s,
                    120,
                    &self.exec,
                )
                .map_err(CalibrationError::from)
            })?;
            if r.warning {
                self.warnings.push(format!(
                    "omega_max dt = {:.3} exceeds {} (docs/model.md, \"Time step\"): use a smaller time step",
                    r.omega_max_dt,
                    eigen::OMEGA_DT_LIMIT
                ));
            }
            cal.omega_max_rad_s = Some(r.omega_max_rad_s);
            cal.omega_max_dt = Some(r.omega_max_dt);
            cal.eigen = Some(r);
            wall.eigen_s = Some(s);
        }
        Ok(())
    }

    /// The failure envelope's tests on the bar: triaxial at every
    /// confinement, the Brazilian disc, and the envelope of both.
    fn measure_envelope(
        &mut self,
        b: &ImpactSpecimen,
        cal: &mut Calibration,
        wall: &mut WallTimes,
    ) -> Result<(), CalibrationError> {
        let (plan, readings, exec) = (self.plan, self.readings, &self.exec);
        if plan.wants(Measurement::Triaxial) {
            let t0 = Instant::now();
            for &p in &plan.confinements_pa {
                let cfg = TriaxialConfig {
                    strain_rate: plan.triaxial_rate,
                    lateral: plan.lateral,
                    max_strain: plan.triaxial_max_strain,
                    dt_s: plan.dt_s,
                    ..TriaxialConfig::strength(p)
                };
                let name = format!("triaxial {:.0} MPa", p * 1e-6);
                let (r, _) = self.timed(&name, |t| triaxial::run(b, &readings, &cfg, exec, t))?;
                cal.triaxial.push(r);
            }
            wall.triaxial_s = Some(t0.elapsed().as_secs_f64());
        }
        if plan.wants(Measurement::Brazilian) {
            let cfg =
                BrazilianConfig { strain_rate: plan.strength_rate, dt_s: plan.dt_s, ..BrazilianConfig::default() };
            let (r, s) = self.timed("brazilian", |t| brazilian::run(b, &readings, &cfg, exec, t))?;
            cal.brazilian = Some(r);
            wall.brazilian_s = Some(s);
        }
        if !cal.triaxial.is_empty() || cal.brazilian.is_some() {
            cal.envelope = Some(Envelope::of(&cal.triaxial, cal.brazilian.as_ref()));
        }
        Ok(())
    }

    /// The sphere's drops on the plate, breaking off and on, and Hertz's
    /// contact time beside them.
    fn measure_sphere(
        &mut self,
        s: &ImpactSpecimen,
        cal: &mut Calibration,
        wall: &mut WallTimes,
    ) -> Result<(), CalibrationError> {
        let plan = self.plan;
        let t0 = Instant::now();
        for breaking in [false, true] {
            let cfg = DropConfig { speed_m_s: plan.impact_speed_m_s, dt_s: plan.dt_s, ..DropConfig::paper(breaking) };
            let name = if breaking { "drop" } else { "drop (elastic)" };
            let (r, _) = self.timed(name, |t| contact_time::run(s, &self.readings, &cfg, &self.exec, t))?;
            if breaking {
                cal.contact_time_s = r.contact_time_s.or_else(|| {
                    self.warnings.push(format!(
                        "with breaking on, fragments still touched the plate after {:.0} us: the contact time given is \
                         the force duration (first contact to the plate force's first fall below 1 % of its peak)",
                        r.force_n.len() as f64 * plan.dt_s * 1e6
                    ));
                    r.force_duration_s
                });
            } else {
                cal.contact_time_elastic_s = r.contact_time_s;
            }
            cal.drops.push(r);
        }
        cal.sphere_beams_per_particle = Some(2.0 * s.beams.len() as f64 / s.particles.len().max(1) as f64);
        let e = cal.youngs_modulus_pa.unwrap_or(paper::YOUNGS_MODULUS_PA);
        let nu = cal.poisson_ratio.unwrap_or(paper::POISSON_RATIO);
        let radius = 0.5 * s.diameter_m();
        cal.hertz_contact_time_s = Some(contact_time::hertz_contact_time(
            s.mass_kg(),
            radius,
            plan.impact_speed_m_s,
            contact_time::sphere_plate_modulus(e, nu),
        ));
        wall.contact_s = Some(t0.elapsed().as_secs_f64());
        Ok(())
    }
}

fn bar(visible: bool, name: &str) -> ProgressBar {
    let b = ProgressBar::with_draw_target(
        Some(1),
        if visible { ProgressDrawTarget::stderr() } else { ProgressDrawTarget::hidden() },
    );
    crate::progress::phase_bar(b, name.to_string())
}

fn write_file(path: &Path, text: &str, files: &mut Vec<PathBuf>) -> Result<(), CalibrationError> {
    crate::files::write_atomic(path, text.as_bytes())
        .map_err(|e| CalibrationError::Io(format!("cannot write {}: {e}", path.display())))?;
    files.push(path.to_path_buf());
    Ok(())
}

fn write_outputs(cal: &Calibration, dir: &Path) -> Result<Vec<PathBuf>, CalibrationError> {
    let mut files = Vec::new();
    let json = serde_json::to_string_pretty(cal).map_err(|e| CalibrationError::Io(e.to_string()))?;
    write_file(&dir.join("calibration.json"), &json, &mut files)?;
    for (name, r) in [("elastic", &cal.elastic), ("tension", &cal.tension), ("compression", &cal.compression)] {
        if let Some(r) = r {
            write_file(&dir.join(format!("stress_strain_{name}.csv")), &curve_csv(r), &mut files)?;
        }
    }
    if let Some(w) = &cal.wave {
        write_file(&dir.join("wave.csv"), &wave_csv(w), &mut files)?;
    }
    let tests: Vec<&UniaxialResult> = [&cal.tension, &cal.compression].into_iter().flatten().collect();
    let plots =
        super::plots::write_plots(&tests, cal.wave.as_ref(), dir).map_err(|e| CalibrationError::Io(e.to_string()))?;
    files.extend(plots);
    if let Some(env) = &cal.envelope {
        write_file(&dir.join("envelope.csv"), &env.csv(), &mut files)?;
        let json = serde_json::to_string_pretty(env).map_err(|e| CalibrationError::Io(e.to_string()))?;
        write_file(&dir.join("envelope.json"), &(json + "\n"), &mut files)?;
        for r in &cal.triaxial {
            let name = format!("triaxial_{:.0}mpa.csv", r.confinement_pa * 1e-6);
            write_file(&dir.join(name), &super::triaxial::curve_csv(r), &mut files)?;
        }
        if let Some(b) = &cal.brazilian {
            write_file(&dir.join("brazilian.csv"), &super::brazilian::curve_csv(b), &mut files)?;
        }
        let plots = super::plots::write_envelope_plots(&cal.triaxial, cal.brazilian.as_ref(), env, dir)
            .map_err(|e| CalibrationError::Io(e.to_string()))?;
        files.extend(plots);
    }
    Ok(files)
}
