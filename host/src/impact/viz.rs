//! The live Rerun view of an impact (feature `viz`): `shatter impact
//! --spawn`, `--connect [URL]` or `--save FILE.rrd` streams the run through
//! [`shatter_viz`]. Without those flags nothing is opened and the run is the
//! plain one.

use shatter_kernel::math::Vec3;
use shatter_viz::rerun::RecordingStream;
use shatter_viz::rerun::clap::ServeGuard;
use shatter_viz::{Colouring, Frame, Options, Palette, Recorder, RerunArgs, Scene};

use super::ImpactError;
use super::observe::Observer;
use super::pictures::{cut_half_width, time_colour};
use super::record::ImpactRun;
use crate::analysis::plots::PALETTE;
use crate::units;

/// Most beams drawn by `--viz-beams` (every k-th by id beyond that).
pub const MAX_BEAM_SEGMENTS: usize = 20_000;

/// The Rerun options of `shatter impact`.
#[derive(Clone, Debug, clap::Args)]
// RerunArgs brings a `--version` flag with rerun's version; `shatter
// --version` is the one that counts.
#[command(disable_version_flag = true)]
pub struct VizArgs {
    /// Rerun's standard options; none given: nothing is streamed.
    #[command(flatten)]
    pub rerun: Option<RerunArgs>,
    /// What the particles' colour shows in the viewer.
    #[arg(long = "viz-color", value_enum, default_value_t = Colouring::Fragment)]
    pub color: Colouring,
    /// Simulated time between two logged frames, e.g. `1us`.
    #[arg(long = "viz-every", value_name = "TIME", value_parser = units::positive_time, default_value = "1us")]
    pub every: f64,
    /// Also show the intact beam network (at most 20,000 beams, every k-th
    /// beyond that).
    #[arg(long = "viz-beams")]
    pub beams: bool,
}

impl Default for VizArgs {
    /// clap's defaults.
    fn default() -> Self {
        // Parsed like clap parses the default, to the same bits.
        Self { rerun: None, color: Colouring::Fragment, every: units::time("1us").unwrap_or(1e-6), beams: false }
    }
}

impl PartialEq for VizArgs {
    fn eq(&self, other: &Self) -> bool {
        // RerunArgs has no PartialEq; its Debug shows every field.
        format!("{:?}", self.rerun) == format!("{:?}", other.rerun)
            && (self.color, self.every, self.beams) == (other.color, other.every, other.beams)
    }
}

impl VizArgs {
    /// The recording these options ask for, or `None` when no Rerun option
    /// was given.
    pub fn open(&self) -> Result<Option<(RecordingStream, ServeGuard)>, ImpactError> {
        self.rerun.as_ref().map(shatter_viz::open).transpose().map_err(|e| ImpactError::Recording(e.to_string()))
    }
}

fn viridis(t: f64) -> [u8; 3] {
    let c = time_colour(t);
    [c.0, c.1, c.2]
}

/// Streams a run to Rerun every [`VizArgs::every`] of simulated time. A
/// failed recording stops the streaming, not the run; the error comes back
/// from [`RerunObserver::into_result`].
pub struct RerunObserver {
    recorder: Recorder,
    _guard: ServeGuard,
    every_s: f64,
    next_s: f64,
    colouring: Colouring,
    logged_events: usize,
    last_step: Option<u64>,
    velocities: Vec<Vec3>,
    accelerations: Vec<Vec3>,
    error: Option<String>,
}

impl RerunObserver {
    /// Logs the static data of `run` to `stream` (from [`VizArgs::open`]).
    pub fn new(stream: (RecordingStream, ServeGuard), args: &VizArgs, run: &ImpactRun) -> Result<Self, ImpactError> {
        let (rec, guard) = stream;
        let radii = run.sim.state.particles.radii();
        let ends = run.beam_ends_by_id();
        let scene = Scene {
            radii,
            initial_positions: &run.initial_positions,
            beam_ends: &ends,
            centre_m: run.specimen.centre_m,
            cut_half_width_m: cut_half_width(radii),
        };
        let v = run.config.velocity_m_s;
        let opts = Options {
            colouring: args.color,
            beams: args.beams,
            max_beam_segments: MAX_BEAM_SEGMENTS,
            speed_scale_m_s: v,
            // The time the specimen takes to move its own diameter.
            break_time_scale_s: run.specimen.diameter_m() / v,
            palette: Palette { categorical: PALETTE.iter().map(|c| [c.0, c.1, c.2]).collect(), sequential: viridis },
        };
        let recorder = Recorder::new(rec, &scene, opts).map_err(|e| ImpactError::Recording(e.to_string()))?;
        Ok(Self {
            recorder,
            _guard: guard,
            every_s: args.every,
            next_s: run.sim.state.clock.time,
            colouring: args.color,
            logged_events: 0,
            last_step: None,
            velocities: Vec::new(),
            accelerations: Vec::new(),
            error: None,
        })
    }

    /// Frames logged so far.
    pub fn frames(&self) -> u64 {
        self.recorder.frames()
    }

    /// `Ok` if the whole run was recorded, else what went wrong.
    pub fn into_result(self) -> Result<(), ImpactError> {
        self.error.map_or(Ok(()), |m| Err(ImpactError::Recording(m)))
    }

    fn log(&mut self, run: &ImpactRun) -> Result<(), String> {
        let ps = &run.sim.state.particles;
        let n = ps.len();
        let dt = ps.dt();
        // The Nordsieck vector holds r1 = v dt and r2 = a dt^2 / 2 (Gear-6,
        // corrected with c2 = 1, so r2 is the acceleration of the last
        // force evaluation).
        let x = &ps.arena().x;
        let (r1, r2): (&[Vec3], &[Vec3]) = (&x[1][..n], &x[2][..n]);
        self.velocities.clear();
        self.accelerations.clear();
        match self.colouring {
            Colouring::Speed => self.velocities.extend(r1.iter().map(|r| r / dt)),
            Colouring::Acceleration => self.accelerations.extend(r2.iter().map(|r| r * (2.0 / (dt * dt)))),
            Colouring::Fragment => {}
        }
        let fragmentation = run.fragmentation().map_err(|e| e.to_string())?;
        let largest = fragmentation.fragments.first().map_or(0.0, |f| f.mass_kg / run.specimen.mass_kg);
        let clock = &run.sim.state.clock;
        let frame = Frame {
            step: clock.step,
            time_s: clock.time,
            positions: ps.positions(),
            velocities: &self.velocities,
            accelerations: &self.accelerations,
            fragment_of: &fragmentation.particle_fragment,
            fragments: fragmentation.fragments.len(),
            largest_fraction: largest,
            new_breaks: &run.events[self.logged_events.min(run.events.len())..],
            broken_beams: run.termination.broken,
            energy: run.sim.last_report().map(|r| &r.energy),
        };
        self.recorder.log_frame(&frame).map_err(|e| e.to_string())?;
        self.logged_events = run.events.len();
        self.last_step = Some(clock.step);
        Ok(())
    }

    fn try_log(&mut self, run: &ImpactRun) {
        if self.error.is_none()
            && let Err(e) = self.log(run)
        {
            eprintln!("warning: the Rerun recording stopped ({e}); the run goes on");
            self.error = Some(e);
        }
    }
}

impl Observer for RerunObserver {
    fn frame(&mut self, run: &ImpactRun) {
        let clock = &run.sim.state.clock;
        // Half a step of slack: sums of dt do not hit multiples of `every`.
        if clock.time + 0.5 * run.dt_s() < self.next_s {
            return;
        }
        while self.next_s <= clock.time + 0.5 * run.dt_s() {
            self.next_s += self.every_s;
        }
        self.try_log(run);
    }

    fn finish(&mut self, run: &ImpactRun) {
        if self.last_step != Some(run.sim.state.clock.step) {
            self.try_log(run);
        }
        if self.error.is_none()
            && let Err(e) = self.recorder.finish()
        {
            self.error = Some(e.to_string());
        }
    }
}
