//! A run that can be watched while it goes: what the worker thread that
//! steps an impact and the Python threads around it share.
//!
//! A run holds its [`ImpactDriver`](crate::drivers::ImpactDriver) (in the
//! `Impact`'s mutex) for as long as it steps, so a property read from
//! another thread cannot lock it. It hands a *job* to the run instead
//! ([`Live::ask`]): a closure over the run's state that the run's observer
//! ([`Live::frame`]) calls between two steps, sending back its value. A
//! callback every N steps ([`Live::frame`] again) goes the other way: the
//! run posts an [`Event`] and waits for the thread that called `run()`
//! (the one holding the GIL's turn) to call the Python callback and hand
//! back its verdict. The worker never touches Python; every thread that
//! waits does so with the GIL released.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::Duration;

use shatter_host::impact::observe::Observer;
use shatter_host::impact::{ImpactError, ImpactRun};

use crate::drivers::{self, Watch};

/// A reader's request: runs once on the run's state between two steps.
type Job = Box<dyn FnOnce(&ImpactRun) + Send>;

/// What a callback gets: the state after a step, light (scalars), with
/// the arrays when they were asked for.
pub struct Event {
    /// Steps taken.
    pub step: u64,
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Beams broken so far.
    pub broken_beams: u64,
    /// The energy ledger \[J\]: each term as `NAME_j`, and `total_j`.
    pub energy: Vec<(String, f64)>,
    /// Particle centres \[m\] (n x 3, row-major) and each particle's
    /// fragment (the fragments of the intact beams now), if asked for.
    pub arrays: Option<(Vec<f64>, Vec<u32>)>,
}

impl Event {
    fn of(run: &ImpactRun, arrays: bool) -> Result<Self, String> {
        let arrays = if arrays {
            let fragments = run.fragmentation().map_err(|e| e.to_string())?;
            Some((drivers::particles(run).0, fragments.particle_fragment))
        } else {
            None
        };
        Ok(Self {
            step: run.sim.state.clock.step,
            time_s: run.sim.state.clock.time,
            broken_beams: drivers::broken_count(run),
            energy: drivers::energy(run),
            arrays,
        })
    }
}

#[derive(Default)]
struct Inner {
    job: Option<Job>,
    event: Option<Result<Event, String>>,
    verdict: Option<bool>,
    done: bool,
}

/// What a run and the threads watching it share (see the module docs).
#[derive(Default)]
pub struct Live {
    inner: Mutex<Inner>,
    changed: Condvar,
    /// Set while a run (or `step(n)`) holds the driver.
    running: AtomicBool,
    /// Set when a job waits (checked after every step, without the lock).
    asked: AtomicBool,
}

impl Live {
    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// Whether a run is going on.
    pub fn running(&self) -> bool {
        self.running.load(Ordering::SeqCst)
    }

    /// Marks a run as started (before it takes the driver, so that a
    /// reader who finds the driver taken also finds the run going); false
    /// when a run is going on already (a callback or another thread that
    /// asks for a second one: it would wait for the first forever).
    pub fn start(&self) -> bool {
        let mut i = self.lock();
        if self.running.swap(true, Ordering::SeqCst) {
            return false;
        }
        i.done = false;
        i.event = None;
        i.verdict = None;
        true
    }

    /// Marks the run as over and wakes whoever waits for it.
    pub fn end(&self) {
        let mut i = self.lock();
        self.running.store(false, Ordering::SeqCst);
        i.done = true;
        // A job not served goes back to its reader (it reads the driver).
        i.job = None;
        self.asked.store(false, Ordering::SeqCst);
        self.changed.notify_all();
    }

    /// `f` of the running run's state, computed between two of its steps;
    /// `None` when the run ended first (`cell` still holds `f` then).
    pub fn ask<T: Send + 'static, F: FnOnce(&ImpactRun) -> T + Send + 'static>(
        &self,
        cell: &Arc<Mutex<Option<F>>>,
    ) -> Option<T> {
        let (tx, rx) = mpsc::channel();
        {
            let mut i = self.lock();
            if !self.running() {
                return None;
            }
            let cell = Arc::clone(cell);
            i.job = Some(Box::new(move |run: &ImpactRun| {
                if let Some(f) = cell.lock().unwrap_or_else(|e| e.into_inner()).take() {
                    let _ = tx.send(f(run));
                }
            }));
            self.asked.store(true, Ordering::SeqCst);
            // A run waiting for a callback's verdict serves it too.
            self.changed.notify_all();
        }
        loop {
            match rx.recv_timeout(Duration::from_millis(20)) {
                Ok(v) => return Some(v),
                Err(mpsc::RecvTimeoutError::Disconnected) => return None,
                Err(mpsc::RecvTimeoutError::Timeout) if !self.running() => return rx.try_recv().ok(),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
            }
        }
    }

    /// Called by the run after every step: serves a waiting job, and every
    /// `every` steps posts an [`Event`] and waits for the callback's
    /// verdict (false: the watch's stop flag is set).
    pub fn frame(&self, run: &ImpactRun, callback: Option<(u64, bool)>, watch: &Watch) {
        if self.asked.swap(false, Ordering::SeqCst) {
            let job = self.lock().job.take();
            if let Some(job) = job {
                job(run);
            }
        }
        let Some((every, arrays)) = callback else { return };
        let step = run.sim.state.clock.step;
        if every == 0 || !step.is_multiple_of(every) || watch.stopped() {
            return;
        }
        let event = Event::of(run, arrays);
        let mut i = self.lock();
        i.event = Some(event);
        i.verdict = None;
        self.changed.notify_all();
        // While the callback runs, it (or another thread) may read the
        // run's properties: their jobs are served here.
        loop {
            i = self
                .changed
                .wait_while(i, |i| i.verdict.is_none() && !i.done && i.job.is_none())
                .unwrap_or_else(|e| e.into_inner());
            let Some(job) = i.job.take() else { break };
            self.asked.store(false, Ordering::SeqCst);
            drop(i);
            job(run);
            i = self.lock();
        }
        if i.verdict.take() == Some(false) {
            watch.stop.store(true, Ordering::SeqCst);
        }
    }

    /// Waits (at most `timeout`) until the run is over or posts an event;
    /// returns whether it is over and the event, if any.
    pub fn wait(&self, timeout: Duration) -> (bool, Option<Result<Event, String>>) {
        let i = self.lock();
        let (mut i, _) = self
            .changed
            .wait_timeout_while(i, timeout, |i| !i.done && i.event.is_none())
            .unwrap_or_else(|e| e.into_inner());
        (i.done, i.event.take())
    }

    /// Hands the callback's verdict (true: go on) to the waiting run.
    pub fn answer(&self, go_on: bool) {
        let mut i = self.lock();
        i.verdict = Some(go_on);
        self.changed.notify_all();
    }
}

/// The observer of a watched run: publishes the step, serves readers and
/// the callback ([`Live::frame`]) and ends the run once the watch's flag
/// is set.
pub struct Watched<'a> {
    live: &'a Live,
    watch: &'a Watch,
    callback: Option<(u64, bool)>,
    /// Whether the frame before the first step has been seen (it gets no
    /// callback: its state is the one the run started from, which a
    /// callback of an earlier run may have seen already).
    started: bool,
}

impl<'a> Watched<'a> {
    /// The observer of `live` and `watch`, with the callback's `(every,
    /// arrays)` if there is one.
    pub fn new(live: &'a Live, watch: &'a Watch, callback: Option<(u64, bool)>) -> Self {
        Self { live, watch, callback, started: false }
    }
}

impl Observer for Watched<'_> {
    fn frame(&mut self, run: &ImpactRun) {
        self.watch.step.store(run.sim.state.clock.step, Ordering::Relaxed);
        let callback = if self.started { self.callback } else { None };
        self.started = true;
        self.live.frame(run, callback, self.watch);
    }

    fn finish(&mut self, _: &ImpactRun) {}

    fn take_failure(&mut self) -> Option<ImpactError> {
        self.watch.stopped().then(drivers::interrupted)
    }
}
