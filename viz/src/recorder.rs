//! The recorder: static data once, then one [`Frame`] at a time.

use std::time::Duration;

use rerun::{
    Boxes3D, Color, FillMode, LineStrips2D, LineStrips3D, Points2D, Points3D, RecordingStream, Scalars, ViewCoordinates,
};
use shatter_kernel::math::Vec3;
use shatter_kernel::{BreakEvent, EnergyLedger};

use crate::colour::{self, Colouring, FragmentLabels, Palette};
use crate::{Error, blueprint, paths};

/// How a run is recorded.
#[derive(Clone, Debug)]
pub struct Options {
    /// What the particles' colour shows.
    pub colouring: Colouring,
    /// Whether to log the intact beam network each frame.
    pub beams: bool,
    /// At most this many beams of the network are drawn (every k-th beam by
    /// id), so that large specimens stay light.
    pub max_beam_segments: usize,
    /// Speed shown in the brightest colour \[m/s\] (the impact speed).
    pub speed_scale_m_s: f64,
    /// Time of failure shown in the brightest colour \[s\]; later breaks
    /// saturate.
    pub break_time_scale_s: f64,
    /// The colours.
    pub palette: Palette,
}

/// What never changes during a run: logged once by [`Recorder::new`].
#[derive(Clone, Copy, Debug)]
pub struct Scene<'a> {
    /// Particle radii \[m\].
    pub radii: &'a [f64],
    /// Particle positions at the start \[m\] (the meridional cut is drawn
    /// in this configuration, as in the paper's cut views).
    pub initial_positions: &'a [Vec3],
    /// The particle pair of every beam, indexed by beam id.
    pub beam_ends: &'a [(u32, u32)],
    /// The specimen's centre at the start \[m\]; the vertical axis through
    /// it is its axis.
    pub centre_m: [f64; 3],
    /// Half the width of the meridional cut, the slab |y - y_c| < this
    /// through the axis \[m\].
    pub cut_half_width_m: f64,
}

/// One moment of a run, borrowed from the simulation's state.
#[derive(Clone, Copy, Debug)]
pub struct Frame<'a> {
    /// Step counter.
    pub step: u64,
    /// Simulated time \[s\].
    pub time_s: f64,
    /// Particle positions \[m\].
    pub positions: &'a [Vec3],
    /// Particle velocities \[m/s\] (may be empty unless colouring by speed).
    pub velocities: &'a [Vec3],
    /// Particle accelerations \[m/s^2\] (may be empty unless colouring by
    /// acceleration).
    pub accelerations: &'a [Vec3],
    /// Each particle's fragment, fragments ranked by decreasing mass.
    pub fragment_of: &'a [u32],
    /// Number of fragments.
    pub fragments: usize,
    /// Mass of the largest fragment over the specimen's mass.
    pub largest_fraction: f64,
    /// The beams broken since the last frame.
    pub new_breaks: &'a [BreakEvent],
    /// Beams broken so far.
    pub broken_beams: u64,
    /// The energy terms after the last step \[J\], if a step was made.
    pub energy: Option<&'a EnergyLedger>,
}

/// Streams a run to a [`RecordingStream`].
pub struct Recorder {
    rec: RecordingStream,
    opts: Options,
    /// Particles of the meridional cut.
    cut: Vec<u32>,
    /// Initial midpoint of every beam both of whose ends are in the cut, by
    /// beam id \[m\].
    cut_midpoint: Vec<Option<[f32; 2]>>,
    /// The beams drawn as the network: (id, ends).
    network: Vec<(u32, (u32, u32))>,
    broken: Vec<bool>,
    labels: FragmentLabels,
    colours: Vec<Color>,
    logged_colours: Vec<Color>,
    acceleration_max: f64,
    break_radius: f32,
    beam_radius: f32,
    frame: u64,
}

fn f32x3(v: &Vec3) -> [f32; 3] {
    [v.x as f32, v.y as f32, v.z as f32]
}

fn colour(rgb: [u8; 3]) -> Color {
    Color::from_rgb(rgb[0], rgb[1], rgb[2])
}

impl Recorder {
    /// Logs the static data of `scene` (radii, plate, the cut's particles,
    /// the default layout) to `rec` and returns the recorder.
    pub fn new(rec: RecordingStream, scene: &Scene<'_>, opts: Options) -> Result<Self, Error> {
        let n = scene.radii.len();
        if scene.initial_positions.len() != n {
            return Err(Error(format!("{n} radii but {} positions", scene.initial_positions.len())));
        }
        let c = scene.centre_m;
        blueprint::layout()
            .send(&rec, rerun::blueprint::BlueprintActivation { make_active: true, make_default: true })?;
        rec.log_static("world", &ViewCoordinates::RIGHT_HAND_Z_UP())?;
        rec.log_static(paths::PARTICLES, &Points3D::update_fields().with_radii(scene.radii.iter().map(|&r| r as f32)))?;

        // The cut, in the initial configuration: (x - x_c, -z), so that up is
        // up in the 2D view.
        let inside = |p: &Vec3| (p.y - c[1]).abs() < scene.cut_half_width_m;
        let in_plane = |p: &Vec3| [(p.x - c[0]) as f32, -p.z as f32];
        let cut: Vec<u32> = (0..n as u32).filter(|&i| inside(&scene.initial_positions[i as usize])).collect();
        rec.log_static(
            paths::CUT_PARTICLES,
            &Points2D::new(cut.iter().map(|&i| in_plane(&scene.initial_positions[i as usize])))
                .with_radii(cut.iter().map(|&i| scene.radii[i as usize] as f32)),
        )?;
        let cut_midpoint = scene
            .beam_ends
            .iter()
            .map(|&(a, b)| {
                let (pa, pb) = (scene.initial_positions.get(a as usize)?, scene.initial_positions.get(b as usize)?);
                (inside(pa) && inside(pb)).then(|| in_plane(&((pa + pb) * 0.5)))
            })
            .collect();

        // The plate: a thin slab under the specimen, twice its width.
        let reach = scene
            .initial_positions
            .iter()
            .zip(scene.radii)
            .map(|(p, r)| (p.x - c[0]).hypot(p.y - c[1]) + r)
            .fold(0.0f64, f64::max);
        let (half, thick) = (2.0 * reach as f32, 0.05 * reach as f32);
        let grey = Color::from_rgb(150, 150, 150);
        rec.log_static(
            paths::PLATE,
            &Boxes3D::from_centers_and_half_sizes([(c[0] as f32, c[1] as f32, -thick)], [(half, half, thick)])
                .with_colors([grey])
                .with_fill_mode(FillMode::Solid),
        )?;
        rec.log_static(paths::CUT_PLATE, &LineStrips2D::new([[[-half, 0.0], [half, 0.0]]]).with_colors([grey]))?;

        let mean_radius = scene.radii.iter().sum::<f64>() / n.max(1) as f64;
        let stride = scene.beam_ends.len().div_ceil(opts.max_beam_segments.max(1)).max(1);
        let network = if opts.beams {
            (0..scene.beam_ends.len()).step_by(stride).map(|k| (k as u32, scene.beam_ends[k])).collect()
        } else {
            Vec::new()
        };
        Ok(Self {
            rec,
            cut,
            cut_midpoint,
            network,
            broken: vec![false; scene.beam_ends.len()],
            labels: FragmentLabels::new(n),
            colours: Vec::with_capacity(n),
            logged_colours: Vec::new(),
            acceleration_max: 0.0,
            break_radius: (0.4 * mean_radius) as f32,
            beam_radius: (0.08 * mean_radius) as f32,
            frame: 0,
            opts,
        })
    }

    /// The recording.
    pub fn stream(&self) -> &RecordingStream {
        &self.rec
    }

    /// Frames logged so far.
    pub fn frames(&self) -> u64 {
        self.frame
    }

    /// Logs one frame: the particles' positions (and colours where they
    /// changed), the beams broken since the last frame, the network if
    /// asked for, and the time series.
    pub fn log_frame(&mut self, f: &Frame<'_>) -> Result<(), Error> {
        self.rec.set_time_sequence("step", i64::try_from(f.step).unwrap_or(i64::MAX));
        self.rec.set_duration_secs("sim_time", f.time_s);

        let recolour = self.colour_particles(f);
        let rec = &self.rec;
        let mut particles = Points3D::update_fields().with_positions(f.positions.iter().map(f32x3));
        if recolour {
            particles = particles.with_colors(self.colours.iter().copied());
            rec.log(paths::CUT_PARTICLES, &Points2D::update_fields().with_colors(self.cut_colours()))?;
            self.logged_colours.clone_from(&self.colours);
        }
        rec.log(paths::PARTICLES, &particles)?;

        self.log_breaks(f)?;
        if !self.network.is_empty() {
            self.log_network(f)?;
        }
        self.log_series(f)?;
        self.frame += 1;
        Ok(())
    }

    /// Flushes everything logged so far to the sink (file, viewer).
    pub fn finish(&self) -> Result<(), Error> {
        self.rec.flush_with_timeout(Duration::from_secs(120)).map_err(|e| Error::of("rerun: flushing the recording", e))
    }

    /// Computes the particles' colours; whether they differ from those
    /// logged last.
    fn colour_particles(&mut self, f: &Frame<'_>) -> bool {
        let p = &self.opts.palette;
        self.colours.clear();
        match self.opts.colouring {
            Colouring::Fragment => {
                self.labels.update(f.fragment_of, f.fragments);
                self.colours.extend(self.labels.labels().iter().map(|&l| colour(p.category(l))));
            }
            Colouring::Speed => {
                let max = self.opts.speed_scale_m_s;
                self.colours.extend(f.velocities.iter().map(|v| colour((p.sequential)(colour::linear(v.norm(), max)))));
            }
            Colouring::Acceleration => {
                let frame_max = f.accelerations.iter().map(|a| a.norm()).fold(0.0f64, f64::max);
                self.acceleration_max = self.acceleration_max.max(frame_max);
                let max = self.acceleration_max;
                self.colours.extend(
                    f.accelerations.iter().map(|a| colour((p.sequential)(colour::logarithmic(a.norm(), max, 4.0)))),
                );
            }
        }
        self.colours.len() == f.positions.len() && self.colours != self.logged_colours
    }

    fn cut_colours(&self) -> impl Iterator<Item = Color> + '_ {
        self.cut.iter().map(|&i| self.colours[i as usize])
    }

    /// The beams broken since the last frame, as one child entity of this
    /// frame (so the set grows: earlier children stay visible).
    fn log_breaks(&mut self, f: &Frame<'_>) -> Result<(), Error> {
        if f.new_breaks.is_empty() {
            return Ok(());
        }
        let p = &self.opts.palette;
        let scale = self.opts.break_time_scale_s;
        let time_colour = |e: &BreakEvent| colour((p.sequential)(colour::linear(e.time, scale)));
        let child = format!("{:06}", self.frame);
        self.rec.log(
            format!("{}/{child}", paths::BROKEN_BEAMS),
            &Points3D::new(f.new_breaks.iter().map(|e| f32x3(&e.midpoint)))
                .with_colors(f.new_breaks.iter().map(time_colour))
                .with_radii([self.break_radius]),
        )?;
        let in_cut: Vec<(&BreakEvent, [f32; 2])> =
            f.new_breaks.iter().filter_map(|e| Some((e, (*self.cut_midpoint.get(e.beam as usize)?)?))).collect();
        if !in_cut.is_empty() {
            self.rec.log(
                format!("{}/{child}", paths::CUT_BROKEN_BEAMS),
                &Points2D::new(in_cut.iter().map(|(_, m)| *m))
                    .with_colors(in_cut.iter().map(|(e, _)| time_colour(e)))
                    .with_radii([self.break_radius]),
            )?;
        }
        for e in f.new_breaks {
            if let Some(b) = self.broken.get_mut(e.beam as usize) {
                *b = true;
            }
        }
        Ok(())
    }

    /// The intact beams of the (decimated) network at the current positions.
    fn log_network(&self, f: &Frame<'_>) -> Result<(), Error> {
        let at = |i: u32| f.positions.get(i as usize).map(f32x3);
        let strips: Vec<[[f32; 3]; 2]> = self
            .network
            .iter()
            .filter(|(id, _)| !self.broken[*id as usize])
            .filter_map(|&(_, (a, b))| Some([at(a)?, at(b)?]))
            .collect();
        self.rec.log(
            paths::BEAMS,
            &LineStrips3D::new(strips).with_colors([Color::from_rgb(110, 110, 110)]).with_radii([self.beam_radius]),
        )?;
        Ok(())
    }

    fn log_series(&self, f: &Frame<'_>) -> Result<(), Error> {
        let rec = &self.rec;
        rec.log(paths::SERIES_BROKEN_BEAMS, &Scalars::single(f.broken_beams as f64))?;
        rec.log(paths::SERIES_FRAGMENTS, &Scalars::single(f.fragments as f64))?;
        rec.log(paths::SERIES_LARGEST_FRACTION, &Scalars::single(f.largest_fraction))?;
        if let Some(e) = f.energy {
            for (name, value) in energy_terms(e) {
                rec.log(format!("{}/{name}", paths::SERIES_ENERGY), &Scalars::single(value))?;
            }
        }
        Ok(())
    }
}

/// The energy terms of the ledger by name and the total \[J\] (the powers
/// left out).
fn energy_terms(e: &EnergyLedger) -> impl Iterator<Item = (&'static str, f64)> {
    EnergyLedger::TERMS
        .into_iter()
        .zip(e.values())
        .filter(|(t, _)| t.is_energy())
        .map(|(t, v)| (t.name, v))
        .chain([("total", e.total())])
}
