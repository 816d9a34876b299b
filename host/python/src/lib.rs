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
mod live;

use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::PathBuf;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex, MutexGuard, TryLockError};
use std::time::Duration;

use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyOSError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use shatter_host::calibration::paper;

use drivers::{Column, Failure, Kind};
use live::Live;
use shatter_host::impact::ImpactRun;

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

/// A whole-number argument: a `ValueError` naming it when it is negative
/// or too large (not the `OverflowError` of pyo3's conversion).
fn whole_arg(name: &str, unit: &str, o: &Bound<'_, PyAny>) -> PyResult<u64> {
    o.extract::<u64>().map_err(|_| {
        PyValueError::new_err(format!("{name} [{unit}] must be a whole number from 0 to 2**64 - 1, got {o}"))
    })
}

/// A thread count (0: one per core), capped at the cores with a
/// `UserWarning` (more threads than cores only slow a run down).
fn threads_arg(py: Python<'_>, name: &str, o: &Bound<'_, PyAny>) -> PyResult<usize> {
    let n = whole_arg(name, "threads", o)?;
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get()) as u64;
    if n > cores {
        let message = format!("{name}={n} is more than the {cores} cores of this machine; using {cores}");
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &std::ffi::CString::new(message)?, 1)?;
        return Ok(cores as usize);
    }
    Ok(n as usize)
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
/// and, every 50 ms or when the work posts an event, checks for signals,
/// calls `tick` with the step the work has reached and `on_event` with
/// the event (its `false` or its exception stops the work). A signal's
/// exception (Ctrl-C's `KeyboardInterrupt`) sets the flag `work` watches
/// and is returned once `work` has ended, in place of its result; then a
/// callback's exception. `live` must have been started
/// ([`Live::start`]) before the driver `work` uses was locked.
fn interruptible<T: Send>(
    py: Python<'_>,
    live: &Live,
    mut tick: impl FnMut(Python<'_>, u64),
    mut on_event: impl FnMut(Python<'_>, live::Event) -> PyResult<bool>,
    work: impl FnOnce(&drivers::Watch) -> drivers::Result<T> + Send,
) -> PyResult<T> {
    let watch = drivers::Watch::default();
    let mut signal: Option<PyErr> = None;
    let mut raised: Option<PyErr> = None;
    let outcome = std::thread::scope(|s| {
        let worker = s.spawn(|| {
            let r = catch_unwind(AssertUnwindSafe(|| work(&watch)));
            live.end();
            r
        });
        loop {
            let (finished, event) = py.detach(|| live.wait(Duration::from_millis(50)));
            if let Some(event) = event {
                let go_on = match event {
                    _ if signal.is_some() || raised.is_some() => false,
                    Ok(event) => on_event(py, event).unwrap_or_else(|e| {
                        raised = Some(e);
                        false
                    }),
                    Err(message) => {
                        raised = Some(PyRuntimeError::new_err(message));
                        false
                    }
                };
                live.answer(go_on);
            }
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
    match signal.or(raised) {
        Some(e) => Err(e),
        None => result,
    }
}

/// `interruptible` of work with no events to hand to Python.
fn no_events(_: Python<'_>, _: live::Event) -> PyResult<bool> {
    Ok(true)
}

/// A progress bar in a notebook (`shatter._progress.notebook_bar`: tqdm
/// under Jupyter), for a run whose host bar does not show; `tick` moves
/// it, `close` ends it.
struct NotebookBar<'py> {
    bar: Option<Bound<'py, PyAny>>,
    at: u64,
}

impl<'py> NotebookBar<'py> {
    fn new(py: Python<'py>, progress: Option<(u64, bool)>, start: u64, unit: &str) -> Self {
        let bar = match progress {
            Some((total, false)) => py
                .import("shatter._progress")
                .and_then(|m| m.getattr("notebook_bar")?.call1((total, start, unit)))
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

    /// Ends the bar where the work really ended: its total becomes the
    /// count reached (a run that settles before its maximum time ends
    /// full, not at 36 %).
    fn close(self) {
        if let Some(bar) = self.bar {
            if let Ok(n) = bar.getattr("n") {
                let _ = bar.setattr("total", n);
                let _ = bar.call_method0("refresh");
            }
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
        seed: Option<Bound<'_, PyAny>>,
        material: Option<PyRef<'_, PyMaterial>>,
        cache: bool,
    ) -> PyResult<Self> {
        let seed = seed.map(|s| whole_arg("seed", "-", &s)).transpose()?;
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
    /// Each keyword a material file's key (`beam_modulus_pa`, ...,
    /// `weibull_shape`, the readings): the built-in material with those set.
    #[new]
    #[pyo3(signature = (**keys))]
    fn new(keys: Option<Bound<'_, PyDict>>) -> PyResult<Self> {
        let keys = json_keys(keys)?;
        Ok(Self { material: guarded(|| drivers::material_from(&keys))? })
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
    /// A fit that does not meet its targets (fit.json's `converged` false)
    /// warns (`RuntimeWarning`), or with `strict` raises `RuntimeError`.
    #[pyo3(signature = (*, youngs_modulus=paper::YOUNGS_MODULUS_PA, poisson_ratio=paper::POISSON_RATIO, compressive_strength=None, tensile_strength=None, tensile_strain=None, poisson_tolerance=None, seed=None, particle_diameter=None, specimen=None, threads=None, out=None, progress=true, strict=false))]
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
        seed: Option<Bound<'py, PyAny>>,
        particle_diameter: Option<f64>,
        specimen: Option<PathBuf>,
        threads: Option<Bound<'py, PyAny>>,
        out: Option<PathBuf>,
        progress: bool,
        strict: bool,
    ) -> PyResult<(Self, Bound<'py, PyAny>)> {
        let seed = seed.map_or(Ok(1), |s| whole_arg("seed", "-", &s))?;
        let threads = threads.map_or(Ok(0), |t| threads_arg(py, "threads", &t))?;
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
        let fit = json(py, &fit)?;
        if !fit.get_item("converged").and_then(|c| c.is_truthy()).unwrap_or(false) {
            let message = format!(
                "the fit did not meet its targets (fit[\"converged\"] is False): nu_b = {}, see fit[\"evaluations\"]",
                material.beam.poisson_ratio
            );
            if strict {
                return Err(PyRuntimeError::new_err(message));
            }
            PyErr::warn(
                py,
                &py.get_type::<pyo3::exceptions::PyRuntimeWarning>(),
                &std::ffi::CString::new(message)?,
                1,
            )?;
        }
        Ok((Self { material }, fit))
    }

    /// Every key of the material file as an attribute (`beam_modulus_pa`
    /// [Pa], `beam_poisson`, `beam_law`, `eps_0`, `theta_0_rad` [rad],
    /// `weibull_shape`, the readings: docs/calibration.md names them), read
    /// from the file's own serialisation, so a key the file gains is an
    /// attribute without a getter of its own.
    fn __getattr__<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        let keys = json(py, &drivers::material_json(&self.material))?;
        match keys.get_item(name) {
            Ok(value) => Ok(value),
            Err(_) => Err(pyo3::exceptions::PyAttributeError::new_err(format!(
                "'Material' has no attribute '{name}' (its keys: those of a material file, Material.default().to_dict())"
            ))),
        }
    }

    /// The material file's content as a dict.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &drivers::material_json(&self.material))
    }

    fn __repr__(&self) -> String {
        drivers::material_repr(&self.material)
    }
}

// ---------------------------------------------------------------- Impact

/// The native impact behind `shatter.Impact` (python/shatter/_impact.py,
/// which checks the arguments and documents them): the specimen dropped
/// onto the rigid plate at z = 0, as `shatter impact` runs it.
///
/// A run holds the driver while it steps; properties read meanwhile (from
/// any thread) are computed between two of its steps ([`Live`]).
#[pyclass(name = "Impact", module = "shatter._shatter", frozen)]
struct PyImpact {
    driver: Mutex<drivers::ImpactDriver>,
    live: Live,
}

/// What a callback asked for with `run(every, callback, arrays)`.
struct Callback<'py> {
    every: u64,
    arrays: bool,
    f: Bound<'py, PyAny>,
}

impl PyImpact {
    fn of(driver: drivers::ImpactDriver) -> Self {
        Self { driver: Mutex::new(driver), live: Live::default() }
    }

    /// Refuses `what` while a run holds the driver.
    fn idle(&self, what: &str) -> PyResult<()> {
        if self.live.running() { Err(running_error(what)) } else { Ok(()) }
    }

    fn lock(&self) -> MutexGuard<'_, drivers::ImpactDriver> {
        self.driver.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// `f` of the run's state: read directly when no run holds it, else
    /// computed by the run between two steps. Waits without the GIL.
    fn with_run<T: Send + 'static, F: FnOnce(&ImpactRun) -> T + Send + 'static>(&self, py: Python<'_>, f: F) -> T {
        let cell = Arc::new(Mutex::new(Some(f)));
        let take = |cell: &Arc<Mutex<Option<F>>>| {
            cell.lock().unwrap_or_else(|e| e.into_inner()).take().expect("a job not served keeps its closure")
        };
        py.detach(|| {
            loop {
                match self.driver.try_lock() {
                    Ok(d) => return take(&cell)(d.run()),
                    Err(TryLockError::Poisoned(p)) => return take(&cell)(p.into_inner().run()),
                    Err(TryLockError::WouldBlock) => {}
                }
                if !self.live.running() {
                    // Held for a moment (a result, a save): wait for it.
                    return take(&cell)(self.lock().run());
                }
                if let Some(v) = self.live.ask(&cell) {
                    return v;
                }
            }
        })
    }

    /// Runs `work` on the driver on a worker thread (see `interruptible`),
    /// the run's observer serving readers and `callback`.
    fn drive<T: Send>(
        &self,
        py: Python<'_>,
        callback: Option<Callback<'_>>,
        bar: bool,
        work: impl FnOnce(&mut drivers::ImpactDriver, &drivers::Watch, &mut live::Watched<'_>) -> drivers::Result<T> + Send,
    ) -> PyResult<T> {
        let (progress, start) = self.with_run(py, |run| (drivers::progress(run), drivers::clock(run).0));
        let mut bar = NotebookBar::new(py, progress.filter(|_| bar), start, "step");
        let wanted = callback.as_ref().map(|c| (c.every, c.arrays));
        if !self.live.start() {
            return Err(running_error("run() or step()"));
        }
        let on_event = |py: Python<'_>, e: live::Event| match &callback {
            Some(c) => {
                let view = event_dict(py, e)?;
                let verdict = c.f.call1((view,))?;
                Ok(!verdict.is(pyo3::types::PyBool::new(py, false)))
            }
            None => Ok(true),
        };
        let live = &self.live;
        let r = interruptible(
            py,
            live,
            |_, step| bar.tick(step),
            on_event,
            |watch| {
                let mut d = self.lock();
                let mut observer = live::Watched::new(live, watch, wanted);
                work(&mut d, watch, &mut observer)
            },
        );
        bar.close();
        r
    }
}

/// What a call that needs the idle driver raises while a run holds it
/// (from the run's own callback it would wait forever).
fn running_error(what: &str) -> PyErr {
    PyRuntimeError::new_err(format!(
        "{what}: the impact is running (in a callback or another thread); its properties can be read, \
         this only once run() or step() has returned"
    ))
}

/// A dict of file keys (a material's, the readings of `shatter.READINGS`)
/// with their values (a name, or a finite number) as the JSON values the
/// host takes; the host checks the keys and values
/// ([`MaterialFile::with_keys`], [`ReadingChoice::from_keys`]).
///
/// [`MaterialFile::with_keys`]: shatter_host::material::MaterialFile::with_keys
/// [`ReadingChoice::from_keys`]: shatter_host::material::ReadingChoice::from_keys
fn json_keys(dict: Option<Bound<'_, PyDict>>) -> PyResult<serde_json::Map<String, serde_json::Value>> {
    let mut keys = serde_json::Map::new();
    for (k, v) in dict.iter().flat_map(|d| d.iter()) {
        let key: String = k.extract()?;
        let number = || v.extract::<f64>().ok().and_then(serde_json::Number::from_f64);
        let value = if let Ok(name) = v.extract::<String>() {
            serde_json::Value::String(name)
        } else if let (false, Some(n)) = (v.is_instance_of::<pyo3::types::PyBool>(), number()) {
            serde_json::Value::Number(n)
        } else {
            return Err(PyValueError::new_err(format!("{key} must be a name (str) or a finite number, got {v}")));
        };
        keys.insert(key, value);
    }
    Ok(keys)
}

/// A callback's view of the run (`shatter.RunView` wraps it).
fn event_dict<'py>(py: Python<'py>, e: live::Event) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("step", e.step)?;
    d.set_item("time_s", e.time_s)?;
    d.set_item("broken_beams", e.broken_beams)?;
    let energy = PyDict::new(py);
    for (k, v) in e.energy {
        energy.set_item(k, v)?;
    }
    d.set_item("energy", energy)?;
    if let Some((positions, fragment)) = e.arrays {
        d.set_item("positions", rows3(py, positions, 3)?)?;
        d.set_item("fragment", array(py, fragment))?;
    }
    Ok(d)
}

#[pymethods]
impl PyImpact {
    #[new]
    #[pyo3(signature = (specimen, velocity=None, *, material=None, seed=None, threads=0, stop_rule="settled".to_string(), max_time=None, quiet_time=None, settle_tolerance=None, resolution=None, gap=None, energy_every=None, dt=None, readings=None, checkpoint_every=None, out=None, pictures=true, progress=true))]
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
        readings: Option<Bound<'_, PyDict>>,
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
            readings: json_keys(readings)?,
            checkpoint_every,
            out,
            pictures,
            progress,
        };
        let data = &specimen.data;
        let driver = released(py, || drivers::ImpactDriver::new(data, &options))?;
        Ok(Self::of(driver))
    }

    /// `shatter impact --resume DIR`: the run saved in `DIR/checkpoint/`.
    #[staticmethod]
    #[pyo3(signature = (dir, threads=0))]
    fn resume(py: Python<'_>, dir: PathBuf, threads: usize) -> PyResult<Self> {
        let driver = released(py, || drivers::ImpactDriver::resume(&dir, threads))?;
        Ok(Self::of(driver))
    }

    /// Runs to the stop rule; returns why it stopped, or None when a
    /// callback returned False. `callback(view)` is called every `every`
    /// steps (0: never) with a dict (step, time_s, broken_beams, energy;
    /// positions and fragment when `arrays`).
    #[pyo3(signature = (every=0, callback=None, arrays=false))]
    fn run(
        &self,
        py: Python<'_>,
        every: u64,
        callback: Option<Bound<'_, PyAny>>,
        arrays: bool,
    ) -> PyResult<Option<String>> {
        let callback = callback.map(|f| Callback { every, arrays, f });
        let reason = self.drive(py, callback, true, |d, watch, observer| d.run_to_end(watch, observer))?;
        Ok(reason.map(|r| r.name().to_string()))
    }

    /// Takes up to `n` steps (fewer when the stop rule fires), writing the
    /// checkpoints of `checkpoint_every`; returns the steps taken.
    #[pyo3(signature = (n=1))]
    fn step(&self, py: Python<'_>, n: u64) -> PyResult<u64> {
        self.drive(py, None, false, |d, watch, observer| d.step(n, watch, observer))
    }

    /// Whether the stop rule has fired.
    #[getter]
    fn finished(&self, py: Python<'_>) -> bool {
        self.with_run(py, |run| drivers::stop_reason(run).is_some())
    }

    /// Why the run is over ("settled", "quiet", "max_time"), or None.
    #[getter]
    fn stop_reason(&self, py: Python<'_>) -> Option<&'static str> {
        self.with_run(py, drivers::stop_reason)
    }

    /// Steps taken.
    #[getter]
    fn steps(&self, py: Python<'_>) -> u64 {
        self.with_run(py, |run| drivers::clock(run).0)
    }

    /// Simulated time [s].
    #[getter]
    fn time(&self, py: Python<'_>) -> f64 {
        self.with_run(py, |run| drivers::clock(run).1)
    }

    /// Time step [s].
    #[getter]
    fn dt(&self, py: Python<'_>) -> f64 {
        self.with_run(py, |run| drivers::run_settings(run).0)
    }

    /// Impact speed [m/s].
    #[getter]
    fn velocity(&self, py: Python<'_>) -> f64 {
        self.with_run(py, |run| drivers::run_settings(run).1)
    }

    /// Worker threads.
    #[getter]
    fn threads(&self, py: Python<'_>) -> usize {
        self.with_run(py, |run| drivers::run_settings(run).2)
    }

    /// The configuration (the CLI's, SI units) as a dict.
    #[getter]
    fn config<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        json(py, &self.with_run(py, drivers::config_json))
    }

    /// FNV-1a hash of the complete kernel state (as `shatter bench`
    /// prints it): equal hashes mean bit-identical runs.
    #[getter]
    fn state_hash(&self, py: Python<'_>) -> u64 {
        self.with_run(py, drivers::state_hash)
    }

    /// Particle centres now [m], shape (n, 3), float64.
    #[getter]
    fn positions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.with_run(py, |run| drivers::particles(run).0), 3)
    }

    /// Particle velocities now [m/s], shape (n, 3), float64.
    #[getter]
    fn velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.with_run(py, |run| drivers::particles(run).1), 3)
    }

    /// Particle radii [m], shape (n,), float64.
    #[getter]
    fn radii<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.with_run(py, |run| drivers::particles(run).2))
    }

    /// Particle masses [kg], shape (n,), float64.
    #[getter]
    fn masses<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        array(py, self.with_run(py, |run| drivers::particles(run).3))
    }

    /// Whether each beam is broken, by beam id (the specimen's order),
    /// shape (m,), bool.
    #[getter]
    fn broken<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<bool>> {
        array(py, self.with_run(py, |run| drivers::beams(run).0))
    }

    /// Beam particle pairs by beam id, shape (m, 2), uint32.
    #[getter]
    fn beam_ends<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows3(py, self.with_run(py, |run| drivers::beams(run).1), 2)
    }

    /// The energy ledger now [J]: each term as "NAME_j" and "total_j".
    #[getter]
    fn energy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in self.with_run(py, drivers::energy) {
            d.set_item(k, v)?;
        }
        Ok(d)
    }

    /// The parts of the result of the run so far (finished or not): the
    /// summary, the fragments, each particle's fragment, the broken beams,
    /// the energy series and the realization (`shatter.ImpactResult`
    /// takes them).
    fn _result_parts<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.idle("result()")?;
        let (summary, (fragments, particle_fragment), broken, energy, realization) = released(py, || {
            let mut d = self.lock();
            Ok((d.summary_json()?, d.fragments()?, d.broken_beams(), d.energy_series(), d.realization_json()?))
        })?;
        let parts = PyDict::new(py);
        parts.set_item("summary", json(py, &summary)?)?;
        parts.set_item("fragments", table(py, fragments)?)?;
        parts.set_item("particle_fragment", array(py, particle_fragment))?;
        parts.set_item("broken_beams", table(py, broken)?)?;
        parts.set_item("energy", table(py, energy)?)?;
        parts.set_item("realization", json(py, &realization)?)?;
        Ok(parts)
    }

    /// Writes the files of `shatter impact --out DIR` into `dir`; returns
    /// the paths.
    #[pyo3(signature = (dir, pictures=None))]
    fn save(&self, py: Python<'_>, dir: PathBuf, pictures: Option<bool>) -> PyResult<Vec<PathBuf>> {
        self.idle("save()")?;
        released(py, || self.lock().save(&dir, pictures))
    }

    /// Writes the state now for ParaView as a `.vtu` file.
    fn to_vtk(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        self.idle("to_vtk()")?;
        released(py, || self.lock().write_vtu(&path))
    }

    fn __repr__(&self, py: Python<'_>) -> String {
        let (step, time, v, reason) = self.with_run(py, |run| {
            let (step, time) = drivers::clock(run);
            (step, time, drivers::run_settings(run).1, drivers::stop_reason(run))
        });
        format!(
            "Impact({v} m/s, step {step}, t = {:.2} us{})",
            time * 1e6,
            reason.map(|r| format!(", {r}")).unwrap_or_default()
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
#[pyo3(signature = (velocities, realizations, seed, out, specimen, preset, diameter, material, threads, stop_rule, max_time, quiet_time, settle_tolerance, resolution, gap, energy_every, readings, pictures, progress))]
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
    readings: Option<Bound<'py, PyDict>>,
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
            readings: json_keys(readings)?,
            checkpoint_every: None,
            out: None,
            pictures,
            progress,
        },
    };
    let live = Live::default();
    live.start();
    let total = drivers::sweep_size(&options) as u64;
    let shown = options.run.progress.then(|| (total, shatter_host::progress::visible(true)));
    let mut bar = NotebookBar::new(py, shown, 0, "run");
    let r = interruptible(py, &live, |_, done| bar.tick(done), no_events, |watch| drivers::run_sweep(&options, watch));
    bar.close();
    let r = r?;
    let d = PyDict::new(py);
    d.set_item("total", r.total)?;
    d.set_item("skipped", r.skipped)?;
    d.set_item("finished", r.finished)?;
    d.set_item("failed", r.failed)?;
    d.set_item("specimens_generated", r.specimens_generated)?;
    d.set_item("specimens_from_cache", r.specimens_from_cache)?;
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

/// `shatter.analysis` of results in memory: the host's analysis of
/// realizations (`realization.json`'s content each, as JSON text) with the
/// settings `config` (JSON text); analysis.json's content as JSON text.
#[pyfunction]
#[pyo3(signature = (realizations, config=None))]
fn _analyze_results(py: Python<'_>, realizations: Vec<String>, config: Option<String>) -> PyResult<String> {
    released(py, || drivers::analyze_realizations(&realizations, config.as_deref()))
}

/// The runs under `dir` as `shatter analyze` reads them: a list of
/// (folder, realization.json text) and the warnings of the runs skipped.
#[pyfunction]
fn _read_runs(py: Python<'_>, dir: PathBuf) -> PyResult<(drivers::RunFiles, Vec<String>)> {
    released(py, || drivers::read_runs(&dir))
}

/// The host's named defaults (JSON text) that the package's signatures
/// and help show.
#[pyfunction]
fn _defaults() -> String {
    drivers::defaults_json()
}

/// The native module of `shatter`.
#[pymodule]
fn _shatter(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PySpecimen>()?;
    m.add_class::<PyMaterial>()?;
    m.add_class::<PyImpact>()?;
    m.add_function(wrap_pyfunction!(_sweep, m)?)?;
    m.add_function(wrap_pyfunction!(_analyze, m)?)?;
    m.add_function(wrap_pyfunction!(_analyze_results, m)?)?;
    m.add_function(wrap_pyfunction!(_read_runs, m)?)?;
    m.add_function(wrap_pyfunction!(_defaults, m)?)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
