//! `shatter._shatter`: the native module of the Python package `shatter`
//! (python/shatter/). It turns Python arguments into the plain types of
//! [`drivers`] (the one file that calls into shatter-host) and the
//! results into numpy arrays and dicts.
//!
//! Long calls (generation, runs, sweeps, fits, analyses) release the GIL.
//! Runs and sweeps go on a worker thread while the calling thread waits
//! with the GIL released and looks for signals every 50 ms: on Ctrl-C it
//! tells the run to stop after its current step (a sweep: after its
//! current batch of runs), waits for it, and raises `KeyboardInterrupt`;
//! nothing is written. No panic crosses into Python: each call is run
//! under `catch_unwind` and a panic becomes a `RuntimeError`.

mod drivers;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Condvar, Mutex};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use shatter_host::calibration::paper;

use drivers::{Column, Failure, Kind};

fn to_py(f: Failure) -> PyErr {
    match f.kind {
        Kind::Value => PyValueError::new_err(f.message),
        Kind::NotFound => PyFileNotFoundError::new_err(f.message),
        Kind::Os => PyOSError::new_err(f.message),
        Kind::Runtime => PyRuntimeError::new_err(f.message),
    }
}

fn panic_message(p: Box<dyn std::any::Any + Send>) -> PyErr {
    let what = p
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into());
    PyRuntimeError::new_err(format!("internal error in shatter (please report): {what}"))
}

/// `f` with any panic caught, its failure as the Python exception.
fn guarded<T>(f: impl FnOnce() -> drivers::Result<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(r) => r.map_err(to_py),
        Err(p) => Err(panic_message(p)),
    }
}

/// `f` with the GIL released, panics caught.
fn released<T: Send>(py: Python<'_>, f: impl FnOnce() -> drivers::Result<T> + Send) -> PyResult<T> {
    py.detach(|| catch_unwind(AssertUnwindSafe(f))).map_err(panic_message)?.map_err(to_py)
}

/// Runs `work` on a worker thread while this thread waits without the GIL
/// and, every 50 ms, checks for signals and calls `tick` with the step
/// the work has reached. A signal's exception (Ctrl-C's
/// `KeyboardInterrupt`) sets the flag `work` watches, and is returned once
/// `work` has ended, in place of its result.
fn interruptible<T: Send>(
    py: Python<'_>,
    mut tick: impl FnMut(Python<'_>, u64),
    work: impl FnOnce(&drivers::Watch) -> drivers::Result<T> + Send,
) -> PyResult<T> {
    let watch = drivers::Watch::default();
    let done = (Mutex::new(false), Condvar::new());
    let mut signal: Option<PyErr> = None;
    let outcome = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let r = catch_unwind(AssertUnwindSafe(|| work(&watch)));
            *done.0.lock().unwrap_or_else(|e| e.into_inner()) = true;
            done.1.notify_all();
            r
        });
        loop {
            let finished = py.detach(|| {
                let guard = done.0.lock().unwrap_or_else(|e| e.into_inner());
                let (guard, _) = done
                    .1
                    .wait_timeout_while(guard, Duration::from_millis(50), |d| !*d)
                    .unwrap_or_else(|e| e.into_inner());
                *guard
            });
            tick(py, watch.step.load(Ordering::Relaxed));
            if finished {
                break;
            }
            if signal.is_none()
                && let Err(e) = py.check_signals()
            {
                signal = Some(e);
                watch.stop.store(true, Ordering::SeqCst);
            }
        }
        worker.join()
    });
    let result = match outcome {
        Ok(Ok(r)) => r.map_err(to_py),
        Ok(Err(p)) | Err(p) => Err(panic_message(p)),
    };
    match signal {
        Some(e) => Err(e),
        None => result,
    }
}

/// A progress bar in a notebook (`shatter._progress.notebook_bar`: tqdm
/// under Jupyter), for a run whose host bar does not show; `tick` moves
/// it, `close` ends it.
struct NotebookBar<'py> {
    bar: Option<Bound<'py, PyAny>>,
    at: u64,
}

impl<'py> NotebookBar<'py> {
    fn new(py: Python<'py>, progress: Option<(u64, bool)>, start: u64) -> Self {
        let bar = match progress {
            Some((total, false)) => py
                .import("shatter._progress")
                .and_then(|m| m.getattr("notebook_bar")?.call1((total, start)))
                .ok()
                .filter(|b| !b.is_none()),
            _ => None,
        };
        Self { bar, at: start }
    }

    fn tick(&mut self, step: u64) {
        if let Some(bar) = &self.bar
            && step > self.at
        {
            let _ = bar.call_method1("update", (step - self.at,));
            self.at = step;
        }
    }

    fn close(self) {
        if let Some(bar) = self.bar {
            let _ = bar.call_method0("close");
        }
    }
}

fn array<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>) -> Bound<'py, PyArray1<T>> {
    PyArray1::from_vec(py, v)
}

fn rows3<'py, T: numpy::Element>(py: Python<'py>, v: Vec<T>, width: usize) -> PyResult<Bound<'py, PyAny>> {
    let n = v.len() / width;
    Ok(PyArray1::from_vec(py, v).reshape([n, width])?.into_any())
}

fn table<'py>(py: Python<'py>, t: drivers::Table) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    for (name, col) in t {
        match col {
            Column::F64(v) => d.set_item(name, array(py, v))?,
            Column::U64(v) => d.set_item(name, array(py, v))?,
            Column::Str(v) => d.set_item(name, PyList::new(py, v)?)?,
        }
    }
    Ok(d)
}

fn json<'py>(py: Python<'py>, text: &str) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.getattr("loads")?.call1((text,))
}

// ---------------------------------------------------------------- Specimen

/// A specimen: particles in their reference state and beams with their
/// reference states and thresholds (a `.shs` file).
///
/// Make one with `Specimen.generate(...)` (the paper's recipe, cached as
/// the CLI caches it) or `Specimen.load(path)`.
#[pyclass(name = "Specimen", module = "shatter", frozen)]
struct PySpecimen {
    data: drivers::SpecimenData,
}

#[pymethods]
impl PySpecimen {
    /// Generates a specimen by the paper's recipe (`shatter impact
    /// --preset/--diameter/--seed/--material`): `preset` "default" (8 mm
    /// sphere) or "paper" (16 mm), or a sphere of `diameter` [m] (the
    /// lattice scaled from 30 sites per 16 mm); `seed` of packing and
    /// thresholds; a `material` for the beams and thresholds. With `cache`
    /// (default) the specimen comes from the CLI's specimen cache, so a
    /// second call (or the CLI) does not generate it again.
    #[staticmethod]
    #[pyo3(signature = (preset=None, diameter=None, seed=None, material=None, cache=true))]
    fn generate(
        py: Python<'_>,
        preset: Option<String>,
        diameter: Option<f64>,
        seed: Option<u64>,
        material: Option<PyRef<'_, PyMaterial>>,
        cache: bool,
    ) -> PyResult<Self> {
        let m = material.map(|m| m.material);
        let data = released(py, || drivers::generate_specimen(preset.as_deref(), diameter, seed, m.as_ref(), cache))?;
        Ok(Self { data })
    }

    /// Reads a `.shs` specimen file (from `shatter specimen` or `save`).
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let data = released(py, || drivers::load_specimen(&path))?;
        Ok(Self { data })
    }

    /// Writes the specimen as a `.shs` file.
    fn save(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        released(py, || drivers::save_specimen(&self.data.specimen, &path))
    }

    /// Writes the specimen for ParaView (particles with radius and mass,
    /// beams as lines): `.vtp` (XML poly data) or `.vtk` (legacy), by the
    /// extension of `path`.
    fn to_vtk(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        released(py, || drivers::specimen_to_vtk(&self.data.specimen, &path))
    }

    /// Particle centres [m], shape (n, 3), float64.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, drivers::specimen_particles(&self.data.specimen).0, 3)
    }

    /// Particle radii [m], shape (n,), float64.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, drivers::specimen_particles(&self.data.specimen).1)
    }

    /// Particle masses [kg], shape (n,), float64.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, drivers::specimen_particles(&self.data.specimen).2)
    }

    /// Beam particle pairs (i < j), shape (m, 2), uint32; row k is beam k.
    #[getter]
    fn beams<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, drivers::specimen_beams(&self.data.specimen).0, 2)
    }

    /// Strain threshold of each beam [-], shape (m,), float64.
    #[getter]
    fn strain_thresholds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, drivers::specimen_beams(&self.data.specimen).1)
    }

    /// Bending-angle threshold of each beam [rad], shape (m,), float64.
    #[getter]
    fn angle_thresholds<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, drivers::specimen_beams(&self.data.specimen).2)
    }

    /// Number of particles.
    #[getter]
    fn n_particles(&self) -> usize {
        self.data.specimen.particles.len()
    }

    /// Number of beams.
    #[getter]
    fn n_beams(&self) -> usize {
        self.data.specimen.beams.len()
    }

    /// Total mass [kg].
    #[getter]
    fn mass(&self) -> f64 {
        self.data.specimen.mass()
    }

    /// Seed of the packing and thresholds.
    #[getter]
    fn seed(&self) -> u64 {
        self.data.specimen.params.seed
    }

    /// The preset it was generated from ("default", "paper"), or None.
    #[getter]
    fn preset(&self) -> Option<String> {
        self.data.preset.map(|p| format!("{p:?}").to_lowercase())
    }

    /// The generation parameters (the recipe, SI units) as a dict.
    #[getter]
    fn params<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &drivers::specimen_params_json(&self.data.specimen))
    }

    fn __len__(&self) -> usize {
        self.n_particles()
    }

    fn __repr__(&self) -> String {
        format!(
            "Specimen({} particles, {} beams, {:.3} g, seed {}{})",
            self.n_particles(),
            self.n_beams(),
            self.mass() * 1e3,
            self.seed(),
            self.preset().map(|p| format!(", preset {p}")).unwrap_or_default()
        )
    }
}

// ---------------------------------------------------------------- Material

/// A material: the beams' Young's modulus [Pa] and Poisson ratio, their
/// law, and the Weibull threshold distributions (a material file, as
/// `shatter calibrate --fit` writes it). Keyword arguments not given keep
/// the built-in calibrated values (`Material.default()`).
#[pyclass(name = "Material", module = "shatter", frozen, eq)]
#[derive(PartialEq)]
struct PyMaterial {
    material: shatter_host::material::MaterialFile,
}

#[pymethods]
impl PyMaterial {
    #[new]
    #[pyo3(signature = (*, beam_modulus_pa=None, beam_poisson=None, beam_law=None, eps_0=None, theta_0_rad=None, weibull_shape=None))]
    fn new(
        beam_modulus_pa: Option<f64>,
        beam_poisson: Option<f64>,
        beam_law: Option<String>,
        eps_0: Option<f64>,
        theta_0_rad: Option<f64>,
        weibull_shape: Option<f64>,
    ) -> PyResult<Self> {
        let d = drivers::default_material();
        let law = beam_law.unwrap_or_else(|| drivers::beam_law_name(&d));
        let material = guarded(|| {
            drivers::material_from(
                beam_modulus_pa.unwrap_or(d.beam_modulus_pa),
                beam_poisson.unwrap_or(d.beam_poisson),
                &law,
                eps_0.unwrap_or(d.eps_0),
                theta_0_rad.unwrap_or(d.theta_0_rad),
                weibull_shape.unwrap_or(d.weibull_shape),
            )
        })?;
        Ok(Self { material })
    }

    /// The built-in calibrated material (docs/calibration.md).
    #[staticmethod]
    fn default() -> Self {
        Self { material: drivers::default_material() }
    }

    /// Reads and checks a material file (JSON).
    #[staticmethod]
    fn load(path: PathBuf) -> PyResult<Self> {
        Ok(Self { material: guarded(|| drivers::load_material(&path))? })
    }

    /// Writes the material file (JSON), for `--material` of every command.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        guarded(|| drivers::save_material(&self.material, &path))
    }

    /// `shatter calibrate --fit`: fits this material's E_b, nu_b and its
    /// threshold scales on the calibration bar until Young's modulus
    /// `youngs_modulus` [Pa], Poisson ratio `poisson_ratio` and the strength
    /// targets are met: one or two of `compressive_strength` [Pa],
    /// `tensile_strength` [Pa], `tensile_strain` [-] (strain at the tensile
    /// peak); none: the built-in targets (the tensile failure at 0.019). Writes
    /// `material.json`, `fit.json` and the calibration files into `out`
    /// (default: a temporary folder, removed). Returns `(material, fit)`,
    /// `fit` being fit.json's content. Takes minutes.
    #[pyo3(signature = (*, youngs_modulus=paper::YOUNGS_MODULUS_PA, poisson_ratio=paper::POISSON_RATIO, compressive_strength=None, tensile_strength=None, tensile_strain=None, poisson_tolerance=None, seed=1, particle_diameter=None, specimen=None, threads=0, out=None, progress=true))]
    #[allow(clippy::too_many_arguments)]
    fn fit<'py>(
        &self,
        py: Python<'py>,
        youngs_modulus: f64,
        poisson_ratio: f64,
        compressive_strength: Option<f64>,
        tensile_strength: Option<f64>,
        tensile_strain: Option<f64>,
        poisson_tolerance: Option<f64>,
        seed: u64,
        particle_diameter: Option<f64>,
        specimen: Option<PathBuf>,
        threads: usize,
        out: Option<PathBuf>,
        progress: bool,
    ) -> PyResult<(Self, Bound<'py, PyAny>)> {
        let temp = out.is_none();
        let out = out.unwrap_or_else(|| {
            std::env::temp_dir().join(format!("shatter-fit-{}-{:x}", std::process::id(), self as *const _ as usize))
        });
        let request = drivers::FitRequest {
            start: (self.material != drivers::default_material()).then_some(self.material),
            youngs_modulus_pa: youngs_modulus,
            poisson_ratio,
            compressive_strength_pa: compressive_strength,
            tensile_strength_pa: tensile_strength,
            tensile_strain,
            poisson_tolerance,
            seed,
            particle_diameter_m: particle_diameter,
            specimen,
            threads,
            out: out.clone(),
            progress,
        };
        let r = released(py, || drivers::fit_material(&request));
        if temp {
            let _ = std::fs::remove_dir_all(&out);
        }
        let (material, fit) = r?;
        Ok((Self { material }, json(py, &fit)?))
    }

    /// Beam Young's modulus E_b [Pa].
    #[getter]
    fn beam_modulus_pa(&self) -> f64 {
        self.material.beam_modulus_pa
    }

    /// Beam Poisson ratio nu_b [-].
    #[getter]
    fn beam_poisson(&self) -> f64 {
        self.material.beam_poisson
    }

    /// The beam law's name.
    #[getter]
    fn beam_law(&self) -> String {
        drivers::beam_law_name(&self.material)
    }

    /// Weibull scale of the strain thresholds eps_0 [-].
    #[getter]
    fn eps_0(&self) -> f64 {
        self.material.eps_0
    }

    /// Weibull scale of the angle thresholds theta_0 [rad].
    #[getter]
    fn theta_0_rad(&self) -> f64 {
        self.material.theta_0_rad
    }

    /// Weibull shape k [-].
    #[getter]
    fn weibull_shape(&self) -> f64 {
        self.material.weibull_shape
    }

    /// The material file's content as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &drivers::material_json(&self.material))
    }

    fn __repr__(&self) -> String {
        let m = &self.material;
        format!(
            "Material(beam_modulus_pa={:e}, beam_poisson={}, beam_law={:?}, eps_0={}, theta_0_rad={}, weibull_shape={})",
            m.beam_modulus_pa,
            m.beam_poisson,
            self.beam_law(),
            m.eps_0,
            m.theta_0_rad,
            m.weibull_shape
        )
    }
}

// ---------------------------------------------------------------- Impact

/// One impact: the specimen dropped onto the rigid plate at z = 0 with
/// `velocity` [m/s] (default: the CLI's, 200 m/s for the default preset,
/// else 120 m/s), as `shatter impact` runs it. Keyword arguments are the
/// CLI's flags in SI units (seconds, metres): `material` (applied to the
/// beams and thresholds as `--material`), `seed` (redraws the thresholds),
/// `threads` (0: one per core; results do not depend on it), `stop_rule`
/// ("settled", "quiet", "max-time"), `max_time` [s] (default 400e-6),
/// `quiet_time` [s] (50e-6), `settle_tolerance`, `resolution`
/// [particles], `gap` [m] (5e-6), `energy_every` [steps] (100), `dt` [s],
/// `breaking_rule`, `angle_rule`, `checkpoint_every` [steps] (into
/// `out/checkpoint/`), `pictures` (drawn by `save`), `progress` (a bar on
/// a terminal).
///
/// `run()` runs to the stop rule; `step(n)` takes up to n steps. Ctrl-C
/// stops either after the current step and raises KeyboardInterrupt: the
/// impact stays usable and consistent, nothing is written.
#[pyclass(name = "Impact", module = "shatter")]
struct PyImpact {
    driver: Mutex<drivers::ImpactDriver>,
}

impl PyImpact {
    fn driver(&mut self) -> &mut drivers::ImpactDriver {
        self.driver.get_mut().unwrap_or_else(|e| e.into_inner())
    }

    fn get(&self) -> std::sync::MutexGuard<'_, drivers::ImpactDriver> {
        self.driver.lock().unwrap_or_else(|e| e.into_inner())
    }
}

#[pymethods]
impl PyImpact {
    #[new]
    #[pyo3(signature = (specimen, velocity=None, *, material=None, seed=None, threads=0, stop_rule="settled".to_string(), max_time=None, quiet_time=None, settle_tolerance=None, resolution=None, gap=None, energy_every=None, dt=None, breaking_rule=None, angle_rule=None, damping=None, hertz_prefactor=None, friction=None, checkpoint_every=None, out=None, pictures=true, progress=true))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        py: Python<'_>,
        specimen: PyRef<'_, PySpecimen>,
        velocity: Option<f64>,
        material: Option<PyRef<'_, PyMaterial>>,
        seed: Option<u64>,
        threads: usize,
        stop_rule: String,
        max_time: Option<f64>,
        quiet_time: Option<f64>,
        settle_tolerance: Option<f64>,
        resolution: Option<u64>,
        gap: Option<f64>,
        energy_every: Option<u64>,
        dt: Option<f64>,
        breaking_rule: Option<String>,
        angle_rule: Option<String>,
        damping: Option<String>,
        hertz_prefactor: Option<String>,
        friction: Option<String>,
        checkpoint_every: Option<u64>,
        out: Option<PathBuf>,
        pictures: bool,
        progress: bool,
    ) -> PyResult<Self> {
        let options = drivers::ImpactOptions {
            velocity_m_s: velocity,
            seed,
            material: material.map(|m| m.material),
            threads,
            stop_rule,
            max_time_s: max_time,
            quiet_time_s: quiet_time,
            settle_tolerance,
            resolution,
            gap_m: gap,
            energy_every,
            dt_s: dt,
            breaking_rule,
            angle_rule,
            damping,
            hertz_prefactor,
            friction,
            checkpoint_every,
            out,
            pictures,
            progress,
        };
        let data = &specimen.data;
        let driver = released(py, || drivers::ImpactDriver::new(data, &options))?;
        Ok(Self { driver: Mutex::new(driver) })
    }

    /// `shatter impact --resume DIR`: the run saved in `DIR/checkpoint/`
    /// (by `checkpoint_every`), to continue with `run()`.
    #[staticmethod]
    #[pyo3(signature = (dir, threads=0))]
    fn resume(py: Python<'_>, dir: PathBuf, threads: usize) -> PyResult<Self> {
        let driver = released(py, || drivers::ImpactDriver::resume(&dir, threads))?;
        Ok(Self { driver: Mutex::new(driver) })
    }

    /// Runs to the stop rule (with a progress bar on a terminal); returns
    /// why it stopped ("settled", "quiet", "max_time"). Ctrl-C raises
    /// KeyboardInterrupt after the current step.
    fn run(&mut self, py: Python<'_>) -> PyResult<Option<String>> {
        let driver = self.driver();
        let mut bar = NotebookBar::new(py, driver.progress(), driver.clock().0);
        let reason = interruptible(py, |_, step| bar.tick(step), |watch| driver.run_to_end(watch));
        bar.close();
        Ok(reason?.map(|r| r.name().to_string()))
    }

    /// Takes up to `n` steps (fewer when the stop rule fires); returns the
    /// steps taken. Stepping to the end gives the state `run()` gives.
    #[pyo3(signature = (n=1))]
    fn step(&mut self, py: Python<'_>, n: u64) -> PyResult<u64> {
        let driver = self.driver();
        interruptible(py, |_, _| {}, |watch| driver.step(n, watch))
    }

    /// Whether the stop rule has fired.
    #[getter]
    fn finished(&self) -> bool {
        self.get().stop_reason().is_some()
    }

    /// Why the run is over ("settled", "quiet", "max_time"), or None.
    #[getter]
    fn stop_reason(&self) -> Option<&'static str> {
        self.get().stop_reason()
    }

    /// Steps taken.
    #[getter]
    fn steps(&self) -> u64 {
        self.get().clock().0
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self) -> f64 {
        self.get().clock().1
    }

    /// Time step [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.get().dt_s()
    }

    /// Impact speed [m/s].
    #[getter]
    fn velocity(&self) -> f64 {
        self.get().velocity_m_s()
    }

    /// Worker threads.
    #[getter]
    fn threads(&self) -> usize {
        self.get().threads()
    }

    /// The configuration (the CLI's, SI units) as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.get().config_json())
    }

    /// FNV-1a hash of the complete kernel state (as `shatter bench`
    /// prints it): equal hashes mean bit-identical runs.
    #[getter]
    fn state_hash(&self) -> u64 {
        self.get().state_hash()
    }

    /// Particle centres now [m], shape (n, 3), float64.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.get().particles().0, 3)
    }

    /// Particle velocities now [m/s], shape (n, 3), float64.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.get().particles().1, 3)
    }

    /// Particle radii [m], shape (n,), float64.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.get().particles().2)
    }

    /// Particle masses [kg], shape (n,), float64.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.get().particles().3)
    }

    /// Whether each beam is broken, by beam id (the specimen's order),
    /// shape (m,), bool.
    #[getter]
    fn broken<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        array(py, self.get().beams().0)
    }

    /// Beam particle pairs by beam id, shape (m, 2), uint32.
    #[getter]
    fn beam_ends<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.get().beams().1, 2)
    }

    /// The energy ledger now [J]: each term as "NAME_j" and "total_j".
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.get().energy() {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The result of the run so far (finished or not): the summary
    /// (summary.json's content) and the fragments, broken beams and
    /// energy series as numpy structured arrays (`shatter.ImpactResult`).
    fn result<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let driver = self.driver();
        let summary = guarded(|| driver.summary_json())?;
        let (fragments, particle_fragment) = guarded(|| driver.fragments())?;
        let parts = PyDict::new(py);
        parts.set_item("summary", json(py, &summary)?)?;
        parts.set_item("fragments", table(py, fragments)?)?;
        parts.set_item("particle_fragment", array(py, particle_fragment))?;
        parts.set_item("broken_beams", table(py, driver.broken_beams())?)?;
        parts.set_item("energy", table(py, driver.energy_series())?)?;
        py.import("shatter._result")?.getattr("ImpactResult")?.call1((parts,))
    }

    /// Writes the files of `shatter impact --out DIR` into `dir`:
    /// summary.json, fragments.csv, broken_beams.csv, energy.csv,
    /// realization.json and the pictures (unless `pictures` is False, or
    /// the impact was made with pictures=False). Returns the paths.
    #[pyo3(signature = (dir, pictures=None))]
    fn save(&mut self, py: Python<'_>, dir: PathBuf, pictures: Option<bool>) -> PyResult<Vec<PathBuf>> {
        let driver = self.driver();
        released(py, || driver.save(&dir, pictures))
    }

    fn __repr__(&self) -> String {
        let d = self.get();
        let (step, time) = d.clock();
        format!(
            "Impact({} m/s, step {step}, t = {:.2} us{})",
            d.velocity_m_s(),
            time * 1e6,
            d.stop_reason().map(|r| format!(", {r}")).unwrap_or_default()
        )
    }
}

// ---------------------------------------------------------------- sweep, analyze

/// The velocities `shatter.sweep` passes: the CLI's text, or the numbers
/// \[m/s\] as numbers (not turned into text and parsed back).
#[derive(FromPyObject)]
enum SweepVelocities {
    /// `"100:140:10"`, `"100,120"`.
    Text(String),
    /// The velocities \[m/s\].
    Numbers(Vec<f64>),
}

/// `shatter sweep`: the native part of `shatter.sweep` (see there).
#[pyfunction]
#[pyo3(signature = (velocities, realizations, seed, out, specimen, preset, diameter, material, threads, stop_rule, max_time, quiet_time, settle_tolerance, resolution, gap, energy_every, damping, hertz_prefactor, friction, pictures, progress))]
#[allow(clippy::too_many_arguments)]
fn _sweep<'py>(
    py: Python<'py>,
    velocities: SweepVelocities,
    realizations: u32,
    seed: u64,
    out: PathBuf,
    specimen: Option<PathBuf>,
    preset: Option<String>,
    diameter: Option<f64>,
    material: Option<PyRef<'_, PyMaterial>>,
    threads: usize,
    stop_rule: String,
    max_time: Option<f64>,
    quiet_time: Option<f64>,
    settle_tolerance: Option<f64>,
    resolution: Option<u64>,
    gap: Option<f64>,
    energy_every: Option<u64>,
    damping: Option<String>,
    hertz_prefactor: Option<String>,
    friction: Option<String>,
    pictures: bool,
    progress: bool,
) -> PyResult<Bound<'py, PyDict>> {
    let options = drivers::SweepOptions {
        velocities: match velocities {
            SweepVelocities::Text(text) => drivers::Velocities::Text(text),
            SweepVelocities::Numbers(numbers) => drivers::Velocities::Numbers(numbers),
        },
        realizations,
        seed,
        out,
        specimen,
        preset,
        diameter_m: diameter,
        material: material.map(|m| m.material),
        run: drivers::ImpactOptions {
            velocity_m_s: None,
            seed: None,
            material: None,
            threads,
            stop_rule,
            max_time_s: max_time,
            quiet_time_s: quiet_time,
            settle_tolerance,
            resolution,
            gap_m: gap,
            energy_every,
            dt_s: None,
            breaking_rule: None,
            angle_rule: None,
            damping,
            hertz_prefactor,
            friction,
            checkpoint_every: None,
            out: None,
            pictures,
            progress,
        },
    };
    let r = interruptible(py, |_, _| {}, |watch| drivers::run_sweep(&options, watch))?;
    let d = PyDict::new(py);
    d.set_item("total", r.total)?;
    d.set_item("skipped", r.skipped)?;
    d.set_item("finished", r.finished)?;
    d.set_item("failed", r.failed)?;
    d.set_item("specimens_generated", r.specimens_generated)?;
    d.set_item("wall_seconds", r.wall_seconds)?;
    d.set_item("interrupted", r.interrupted)?;
    Ok(d)
}

/// `shatter analyze DIR`: the native part of `shatter.analyze` (JSON text).
#[pyfunction]
#[pyo3(signature = (dir, config=None, plots=true))]
fn _analyze(py: Python<'_>, dir: PathBuf, config: Option<PathBuf>, plots: bool) -> PyResult<String> {
    released(py, || drivers::analyze(&dir, config.as_deref(), plots))
}

/// The native module of `shatter`.
#[pymodule]
fn _shatter(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySpecimen>()?;
    m.add_class::<PyMaterial>()?;
    m.add_class::<PyImpact>()?;
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_analyze, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
