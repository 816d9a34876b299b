//! Pictures of a finished impact, PNG and SVG (plotters):
//!
//! * `crack_pattern`: the particles at their initial positions, coloured by
//!   the fragment they end in, seen from the side (from -y) and from above;
//! * `broken_beams`: the broken beams' initial midpoints coloured by their
//!   time of failure, side and top view;
//! * `meridional_cut`: the vertical slab |y - y_c| < one particle diameter
//!   through the axis, its particles in grey and its broken beams as
//!   segments between their ends' initial positions, coloured by time.
//!
//! Text is set in the DejaVu Sans that `host/assets` holds (the analysis
//! plots embed the same file), so no system fonts are needed.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::ImpactError;
use super::output::ImpactOutcome;
use super::record::ImpactRun;
use super::write_atomic;
use crate::analysis::plots::{PALETTE, register_font};

const SIZE: (u32, u32) = (1400, 640);

/// A viridis-like map of `t` in \[0, 1\].
pub(crate) fn time_colour(t: f64) -> RGBColor {
    const ANCHORS: [(f64, f64, f64); 5] =
        [(68.0, 1.0, 84.0), (59.0, 82.0, 139.0), (33.0, 145.0, 140.0), (94.0, 201.0, 98.0), (253.0, 231.0, 37.0)];
    let t = if t.is_finite() { t.clamp(0.0, 1.0) } else { 0.0 };
    let x = t * (ANCHORS.len() - 1) as f64;
    let k = (x.floor() as usize).min(ANCHORS.len() - 2);
    let f = x - k as f64;
    let (a, b) = (ANCHORS[k], ANCHORS[k + 1]);
    let mix = |p: f64, q: f64| (p + (q - p) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Half the width of the meridional cut \[m\]: the slab |y - y_c| < one
/// particle diameter (the largest) through the axis.
pub(crate) fn cut_half_width(radii: &[f64]) -> f64 {
    2.0 * radii.iter().fold(0.0f64, |m, &r| m.max(r))
}

/// What the pictures show, in the initial configuration.
struct Scene {
    /// Initial positions relative to the specimen centre \[m\].
    positions: Vec<[f64; 3]>,
    radii: Vec<f64>,
    /// Fragment rank of each particle and the size of its fragment.
    fragment: Vec<(u32, u64)>,
    /// Broken beams: initial positions of both ends (relative to the
    /// centre) and the time of failure \[s\].
    broken: Vec<([f64; 3], [f64; 3], f64)>,
    /// Half the extent of the plots \[m\].
    half: f64,
    t_max: f64,
}

impl Scene {
    fn of(run: &ImpactRun, outcome: &ImpactOutcome) -> Self {
        let c = run.specimen.centre_m;
        let rel = |v: &shatter_kernel::Vec3| [v.x - c[0], v.y - c[1], v.z - c[2]];
        let positions: Vec<[f64; 3]> = run.initial_positions.iter().map(rel).collect();
        let radii = run.sim.state.particles.radii().to_vec();
        let f = &outcome.fragmentation;
        let fragment = f.particle_fragment.iter().map(|&k| (k, f.fragments[k as usize].particle_count)).collect();
        let ends = run.beam_ends_by_id();
        let broken: Vec<_> = run
            .events
            .iter()
            .map(|e| {
                let (i, j) = ends[e.beam as usize];
                (positions[i as usize], positions[j as usize], e.time)
            })
            .collect();
        let half = positions
            .iter()
            .zip(&radii)
            .map(|(p, r)| p.iter().fold(0.0f64, |m, x| m.max(x.abs())) + r)
            .fold(0.0f64, f64::max)
            * 1.05;
        let t_max = broken.iter().map(|b| b.2).fold(0.0f64, f64::max);
        Self { positions, radii, fragment, broken, half: half.max(1e-6), t_max }
    }

    fn particle_colour(&self, i: usize) -> RGBColor {
        let (rank, size) = self.fragment[i];
        // The largest fragments get distinct colours, single particles light grey.
        if size <= 1 { RGBColor(215, 215, 215) } else { PALETTE[rank as usize % PALETTE.len()] }
    }

    fn time_fraction(&self, t: f64) -> f64 {
        if self.t_max > 0.0 { t / self.t_max } else { 0.0 }
    }
}

type DrawResult = Result<(), String>;

fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// A view: which coordinates go right and up, and which one points at the
/// viewer (drawn last).
#[derive(Clone, Copy)]
struct View {
    name: &'static str,
    axes: (usize, usize),
    labels: (&'static str, &'static str),
    depth: usize,
    depth_sign: f64,
}

const SIDE: View =
    View { name: "side view (from -y)", axes: (0, 2), labels: ("x [mm]", "z [mm]"), depth: 1, depth_sign: -1.0 };
const TOP: View =
    View { name: "top view (from +z)", axes: (0, 1), labels: ("x [mm]", "y [mm]"), depth: 2, depth_sign: 1.0 };

/// The centred part of `area` whose plotting region (inside the labels of
/// [`chart`]) is about square, so that spheres look round.
fn square<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>) -> DrawingArea<DB, Shift> {
    let (w, h) = area.dim_in_pixel();
    // Caption and x labels take about 95 px of the height, y labels 79 px
    // of the width.
    let side = (h.saturating_sub(16)).min(w);
    let left = (w - side) / 2;
    area.margin(0, 0, left, w - side - left)
}

fn chart<'a, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    caption: &str,
    labels: (&str, &str),
    half_mm: f64,
) -> Result<
    ChartContext<'a, DB, Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>>,
    String,
> {
    let mut c = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(-half_mm..half_mm, -half_mm..half_mm)
        .map_err(err)?;
    c.configure_mesh().x_desc(labels.0).y_desc(labels.1).light_line_style(WHITE).draw().map_err(err)?;
    Ok(c)
}

/// Pixels per millimetre of a chart of half-width `half_mm`.
fn scale<DB: DrawingBackend>(
    c: &ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    half_mm: f64,
) -> f64 {
    let (w, _) = c.plotting_area().dim_in_pixel();
    w as f64 / (2.0 * half_mm)
}

fn draw_crack_pattern<DB: DrawingBackend>(s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
    let panels = root.split_evenly((1, 2));
    let half = s.half * 1e3;
    for (area, view) in panels.iter().zip([SIDE, TOP]) {
        let area = square(area);
        let mut c = chart(&area, &format!("fragments, {}", view.name), view.labels, half)?;
        let px = scale(&c, half);
        let mut order: Vec<usize> = (0..s.positions.len()).collect();
        // Far particles first, so the near surface shows.
        order.sort_by(|&a, &b| {
            let (da, db) = (s.positions[a][view.depth], s.positions[b][view.depth]);
            (view.depth_sign * da).total_cmp(&(view.depth_sign * db))
        });
        c.draw_series(order.iter().map(|&i| {
            let p = s.positions[i];
            let r = ((s.radii[i] * 1e3 * px).round() as i32).max(1);
            Circle::new((p[view.axes.0] * 1e3, p[view.axes.1] * 1e3), r, s.particle_colour(i).filled())
        }))
        .map_err(err)?;
    }
    Ok(())
}

fn colour_bar<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, t_max: f64) -> DrawResult {
    let t_us = (t_max * 1e6).max(1e-3);
    let mut c = ChartBuilder::on(area)
        .caption("failure time [us]", ("sans-serif", 16))
        .margin(12)
        .margin_top(60)
        .margin_bottom(60)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, 0.0..t_us)
        .map_err(err)?;
    c.configure_mesh()
        .disable_x_mesh()
        .disable_x_axis()
        .light_line_style(WHITE)
        .y_label_style(("sans-serif", 14))
        .draw()
        .map_err(err)?;
    let n = 64;
    c.draw_series((0..n).map(|k| {
        let (a, b) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
        Rectangle::new([(0.0, a * t_us), (1.0, b * t_us)], time_colour(a).filled())
    }))
    .map_err(err)?;
    Ok(())
}

fn draw_broken_beams<DB: DrawingBackend>(s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (plots, bar) = root.split_horizontally(w - 130);
    let half = s.half * 1e3;
    for (area, view) in plots.split_evenly((1, 2)).iter().zip([SIDE, TOP]) {
        let caption = format!("{} broken beams, {}", s.broken.len(), view.name);
        let area = square(area);
        let mut c = chart(&area, &caption, view.labels, half)?;
        c.draw_series(s.broken.iter().map(|(a, b, t)| {
            let m = |k: usize| 0.5 * (a[k] + b[k]) * 1e3;
            Circle::new((m(view.axes.0), m(view.axes.1)), 2, time_colour(s.time_fraction(*t)).filled())
        }))
        .map_err(err)?;
    }
    colour_bar(&bar, s.t_max)
}

fn draw_meridional_cut<DB: DrawingBackend>(s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
    let (w, _) = root.dim_in_pixel();
    let (plot, bar) = root.split_horizontally(w - 130);
    let plot = square(&plot);
    let width = cut_half_width(&s.radii);
    let inside = |p: &[f64; 3]| p[1].abs() < width;
    let half = s.half * 1e3;
    let n = s.broken.iter().filter(|(a, b, _)| inside(a) && inside(b)).count();
    let caption = format!("meridional cut |y| < {:.2} mm: {n} broken beams", width * 1e3);
    let mut c = chart(&plot, &caption, SIDE.labels, half)?;
    let px = scale(&c, half);
    c.draw_series(s.positions.iter().zip(&s.radii).filter(|(p, _)| inside(p)).map(|(p, r)| {
        let r = ((r * 1e3 * px).round() as i32).max(1);
        Circle::new((p[0] * 1e3, p[2] * 1e3), r, RGBColor(225, 225, 225).filled())
    }))
    .map_err(err)?;
    for (a, b, t) in s.broken.iter().filter(|(a, b, _)| inside(a) && inside(b)) {
        let style = time_colour(s.time_fraction(*t)).stroke_width(3);
        c.draw_series(std::iter::once(PathElement::new(
            vec![(a[0] * 1e3, a[2] * 1e3), (b[0] * 1e3, b[2] * 1e3)],
            style,
        )))
        .map_err(err)?;
    }
    colour_bar(&bar, s.t_max)
}

/// The three pictures.
#[derive(Clone, Copy)]
enum Kind {
    CrackPattern,
    BrokenBeams,
    MeridionalCut,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Self::CrackPattern => "crack_pattern",
            Self::BrokenBeams => "broken_beams",
            Self::MeridionalCut => "meridional_cut",
        }
    }

    fn draw<DB: DrawingBackend>(self, s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        match self {
            Self::CrackPattern => draw_crack_pattern(s, root),
            Self::BrokenBeams => draw_broken_beams(s, root),
            Self::MeridionalCut => draw_meridional_cut(s, root),
        }?;
        root.present().map_err(err)
    }
}

/// Draws `kind` to `path` (PNG or SVG by its extension) through a
/// temporary file and a rename.
fn render(kind: Kind, scene: &Scene, path: &Path) -> Result<(), ImpactError> {
    let fail = |m: String| ImpactError::Picture(format!("cannot draw {}: {m}", path.display()));
    register_font().map_err(fail)?;
    if path.extension().is_some_and(|e| e == "svg") {
        let mut svg = String::new();
        kind.draw(scene, &SVGBackend::with_string(&mut svg, SIZE).into_drawing_area()).map_err(fail)?;
        write_atomic(path, svg.as_bytes())
    } else {
        // The encoder picks the format by extension: keep `.png` last.
        let tmp = crate::files::temporary_beside(path, ".png");
        let drawn = kind.draw(scene, &BitMapBackend::new(&tmp, SIZE).into_drawing_area());
        if let Err(m) = drawn {
            let _ = std::fs::remove_file(&tmp);
            return Err(fail(m));
        }
        crate::files::rename_into_place(&tmp, path).map_err(|e| ImpactError::io(path, e))
    }
}

/// Draws all pictures of `outcome` into `dir`; returns the files.
pub fn write_pictures(run: &ImpactRun, outcome: &ImpactOutcome, dir: &Path) -> Result<Vec<PathBuf>, ImpactError> {
    let scene = Scene::of(run, outcome);
    let mut written = Vec::new();
    for kind in [Kind::CrackPattern, Kind::BrokenBeams, Kind::MeridionalCut] {
        for ext in ["png", "svg"] {
            let path = dir.join(format!("{}.{ext}", kind.name()));
            render(kind, &scene, &path)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn time_colours_run_from_purple_to_yellow() {
        assert_eq!(time_colour(0.0), RGBColor(68, 1, 84));
        assert_eq!(time_colour(1.0), RGBColor(253, 231, 37));
        assert_eq!(time_colour(f64::NAN), RGBColor(68, 1, 84));
    }
}
