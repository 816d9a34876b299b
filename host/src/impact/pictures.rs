//! Pictures of a finished impact, PNG and SVG (plotters):
//!
//! * `crack_pattern`: the particles at their initial positions, coloured by
//!   the fragment they end in, seen from the side (from -y) and from above:
//!   the largest fragments ([`MAX_COLOURED_FRAGMENTS`], those of at least
//!   [`MIN_COLOURED_MASS_FRACTION`] of the mass) each in its own colour, the
//!   same in both views, the rest grey, with a legend of their masses;
//! * `broken_beams`: the broken beams' initial midpoints coloured by their
//!   time of failure, side and top view;
//! * `meridional_cut`: the vertical slab |y - y_c| < one particle diameter
//!   through the axis, its particles in grey and its broken beams as
//!   segments between their ends' initial positions, coloured by time;
//! * `cut_sequence`: the same cut at four instants (as in \[W08\] Fig. 3):
//!   when a quarter, half, three quarters and all of the run's beams that
//!   break had broken (instants evenly spaced in time would show the end
//!   state thrice: most beams break early, a few chips late).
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
use crate::analysis::plots::register_font;

/// At most this many fragments get a colour of their own in the crack
/// pattern (the largest ones).
pub const MAX_COLOURED_FRAGMENTS: usize = 10;

/// A fragment gets a colour of its own only if it holds at least this
/// share of the specimen's mass \[-\]; smaller ones are grey.
pub const MIN_COLOURED_MASS_FRACTION: f64 = 0.01;

/// The colours of the largest fragments, by rank: the host's palette
/// ([`crate::analysis::plots::PALETTE`]) with its grey replaced by navy, so
/// that no fragment looks like the grey rest.
const FRAGMENT_COLOURS: [RGBColor; MAX_COLOURED_FRAGMENTS] = {
    let p = crate::analysis::plots::PALETTE;
    [p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7], p[8], RGBColor(0, 0, 128)]
};

/// The share of the breaks that the colour scale of failure times spans
/// \[-\].
pub const COLOUR_SCALE_SHARE: f64 = 0.95;

/// The grey of the small fragments in the crack pattern.
const SMALL_FRAGMENTS: RGBColor = RGBColor(200, 200, 200);
/// The grey of the particles of the cut.
const CUT_PARTICLES: RGBColor = RGBColor(220, 220, 220);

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

/// How many of the largest fragments (mass fractions by rank, largest
/// first) get a colour of their own: at most [`MAX_COLOURED_FRAGMENTS`],
/// each of at least [`MIN_COLOURED_MASS_FRACTION`] of the mass.
pub fn coloured_fragments(mass_fractions: &[f64]) -> usize {
    mass_fractions.iter().take(MAX_COLOURED_FRAGMENTS).take_while(|&&m| m >= MIN_COLOURED_MASS_FRACTION).count()
}

/// The colour of the fragment of `rank` when the first `coloured` ranks
/// have their own: the same rank always gets the same colour, every other
/// fragment the one grey.
pub(crate) fn fragment_colour(rank: usize, coloured: usize) -> RGBColor {
    if rank < coloured.min(MAX_COLOURED_FRAGMENTS) { FRAGMENT_COLOURS[rank] } else { SMALL_FRAGMENTS }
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
    /// Fragment rank of each particle.
    fragment: Vec<u32>,
    /// Mass fraction of each fragment, by rank \[-\].
    fragment_mass_fraction: Vec<f64>,
    /// The ranks below this one have a colour of their own.
    coloured: usize,
    /// Broken beams: initial positions of both ends (relative to the
    /// centre) and the time of failure \[s\].
    broken: Vec<([f64; 3], [f64; 3], f64)>,
    /// Half the extent of the plots \[m\].
    half: f64,
    /// The top of the colour scale of failure times \[s\]: the time by
    /// which [`COLOUR_SCALE_SHARE`] of the breaks had happened (the late
    /// few are drawn in its colour, so the early many are not all one).
    t_max: f64,
}

impl Scene {
    fn of(run: &ImpactRun, outcome: &ImpactOutcome) -> Self {
        let c = run.specimen.centre_m;
        let rel = |v: &shatter_kernel::Vec3| [v.x - c[0], v.y - c[1], v.z - c[2]];
        let positions: Vec<[f64; 3]> = run.initial_positions.iter().map(rel).collect();
        let radii = run.sim.state.particles.radii().to_vec();
        let f = &outcome.fragmentation;
        let fragment = f.particle_fragment.clone();
        let fragment_mass_fraction: Vec<f64> =
            f.fragments.iter().map(|g| g.mass_kg / run.specimen.mass_kg.max(f64::MIN_POSITIVE)).collect();
        let coloured = coloured_fragments(&fragment_mass_fraction);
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
        let mut times: Vec<f64> = broken.iter().map(|b| b.2).collect();
        times.sort_by(f64::total_cmp);
        let t_max = match times.len() {
            0 => 0.0,
            n => times[((COLOUR_SCALE_SHARE * n as f64).ceil() as usize).clamp(1, n) - 1],
        };
        Self { positions, radii, fragment, fragment_mass_fraction, coloured, broken, half: half.max(1e-6), t_max }
    }

    fn particle_colour(&self, i: usize) -> RGBColor {
        fragment_colour(self.fragment[i] as usize, self.coloured)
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
    c.configure_mesh()
        .x_desc(labels.0)
        .y_desc(labels.1)
        .axis_desc_style(("sans-serif", 16))
        .label_style(("sans-serif", 13))
        .light_line_style(WHITE)
        .draw()
        .map_err(err)?;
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
    let (w, _) = root.dim_in_pixel();
    let (plots, key) = root.split_horizontally(w - LEGEND_WIDTH);
    let half = s.half * 1e3;
    for (area, view) in plots.split_evenly((1, 2)).iter().zip([SIDE, TOP]) {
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
    fragment_legend(s, &key)
}

/// Width of the legend column of the crack pattern \[px\].
const LEGEND_WIDTH: u32 = 300;

/// The legend of the crack pattern: one swatch per coloured fragment with
/// its share of the mass, then the grey rest.
fn fragment_legend<DB: DrawingBackend>(s: &Scene, area: &DrawingArea<DB, Shift>) -> DrawResult {
    let font = ("sans-serif", 17).into_font();
    let text = |t: String, x: i32, y: i32| Text::new(t, (x, y), font.clone());
    let mut y = 70;
    area.draw(&Text::new("fragments by mass", (10, y - 34), ("sans-serif", 19).into_font())).map_err(err)?;
    for (rank, m) in s.fragment_mass_fraction.iter().take(s.coloured).enumerate() {
        area.draw(&Rectangle::new([(10, y), (34, y + 18)], fragment_colour(rank, s.coloured).filled())).map_err(err)?;
        area.draw(&text(format!("{}: {:.1} % of the mass", rank + 1, 100.0 * m), 44, y)).map_err(err)?;
        y += 28;
    }
    let rest = s.fragment_mass_fraction.len() - s.coloured;
    let rest_mass: f64 = s.fragment_mass_fraction.iter().skip(s.coloured).sum();
    area.draw(&Rectangle::new([(10, y), (34, y + 18)], SMALL_FRAGMENTS.filled())).map_err(err)?;
    area.draw(&text(format!("the other {rest} fragments:"), 44, y)).map_err(err)?;
    area.draw(&text(format!("{:.1} % of the mass", 100.0 * rest_mass), 44, y + 22)).map_err(err)?;
    y += 60;
    let note = [
        "particles at their initial".to_string(),
        "positions, coloured by the".to_string(),
        "fragment they end in".to_string(),
        format!("(coloured: the {MAX_COLOURED_FRAGMENTS} largest"),
        format!("of at least {:.0} % of the mass)", 100.0 * MIN_COLOURED_MASS_FRACTION),
    ];
    for line in note {
        area.draw(&Text::new(line, (10, y), ("sans-serif", 15).into_font().color(&RGBColor(90, 90, 90))))
            .map_err(err)?;
        y += 20;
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
    let (_, h) = area.dim_in_pixel();
    let note = ("sans-serif", 13).into_font().color(&RGBColor(90, 90, 90));
    let share = format!("top: {:.0} % of the", 100.0 * COLOUR_SCALE_SHARE);
    for (k, line) in [share.as_str(), "breaks done; later", "ones in yellow"].into_iter().enumerate() {
        area.draw(&Text::new(line, (4, h as i32 - 48 + 15 * k as i32), note.clone())).map_err(err)?;
    }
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

/// Height of the key strip under the cuts \[px\].
const KEY_HEIGHT: u32 = 56;

/// The key of the cuts: what the grey discs and the coloured segments are,
/// one line each.
fn cut_key<DB: DrawingBackend>(area: &DrawingArea<DB, Shift>, width_mm: f64) -> DrawResult {
    let font = ("sans-serif", 16).into_font();
    area.draw(&Circle::new((30, 14), 8, CUT_PARTICLES.filled())).map_err(err)?;
    area.draw(&Circle::new((30, 14), 8, RGBColor(170, 170, 170))).map_err(err)?;
    let particles = format!("particle with its centre in |y| < {width_mm:.2} mm, at its initial position");
    area.draw(&Text::new(particles, (52, 5), font.clone())).map_err(err)?;
    for k in 0..4 {
        let c = time_colour(k as f64 / 3.0);
        area.draw(&PathElement::new(vec![(12 + 8 * k, 46), (12 + 8 * k + 8, 32)], c.stroke_width(3))).map_err(err)?;
    }
    let beams = "broken beam with both ends in the cut, coloured by its failure time";
    area.draw(&Text::new(beams, (52, 31), font)).map_err(err)
}

/// One meridional cut: its particles in grey and the beams broken by
/// `until_s` \[s\] (both ends inside), coloured by their failure time.
fn draw_cut<DB: DrawingBackend>(s: &Scene, area: &DrawingArea<DB, Shift>, caption: &str, until_s: f64) -> DrawResult {
    let width = cut_half_width(&s.radii);
    let inside = |p: &[f64; 3]| p[1].abs() < width;
    let half = s.half * 1e3;
    let mut c = chart(area, caption, SIDE.labels, half)?;
    let px = scale(&c, half);
    c.draw_series(s.positions.iter().zip(&s.radii).filter(|(p, _)| inside(p)).map(|(p, r)| {
        let r = ((r * 1e3 * px).round() as i32).max(1);
        Circle::new((p[0] * 1e3, p[2] * 1e3), r, CUT_PARTICLES.filled())
    }))
    .map_err(err)?;
    let line = if px > 40.0 { 3 } else { 2 };
    for (a, b, t) in s.broken.iter().filter(|(a, b, t)| *t <= until_s && inside(a) && inside(b)) {
        let style = time_colour(s.time_fraction(*t)).stroke_width(line);
        c.draw_series(std::iter::once(PathElement::new(
            vec![(a[0] * 1e3, a[2] * 1e3), (b[0] * 1e3, b[2] * 1e3)],
            style,
        )))
        .map_err(err)?;
    }
    Ok(())
}

/// Broken beams of the cut (both ends inside) by `until_s` \[s\].
fn cut_breaks(s: &Scene, until_s: f64) -> usize {
    let width = cut_half_width(&s.radii);
    s.broken.iter().filter(|(a, b, t)| *t <= until_s && a[1].abs() < width && b[1].abs() < width).count()
}

fn draw_meridional_cut<DB: DrawingBackend>(s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let (top, key) = root.split_vertically(h - KEY_HEIGHT);
    let (plot, bar) = top.split_horizontally(w - 130);
    let width = cut_half_width(&s.radii);
    let caption = format!("meridional cut |y| < {:.2} mm: {} broken beams", width * 1e3, cut_breaks(s, f64::INFINITY));
    draw_cut(s, &square(&plot), &caption, f64::INFINITY)?;
    colour_bar(&bar, s.t_max)?;
    cut_key(&key, width * 1e3)
}

/// The four instants of the cut sequence \[s\]: when a quarter, half,
/// three quarters and all of the run's breaks had happened (`times` the
/// failure times, any order; none without breaks).
pub(crate) fn sequence_instants(times: &[f64]) -> Option<[f64; 4]> {
    let mut t = times.to_vec();
    t.sort_by(f64::total_cmp);
    let n = t.len();
    (n > 0).then(|| [1, 2, 3, 4].map(|q| t[(q * n).div_ceil(4) - 1]))
}

fn draw_cut_sequence<DB: DrawingBackend>(s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
    let (w, h) = root.dim_in_pixel();
    let (top, key) = root.split_vertically(h - KEY_HEIGHT);
    let (panels, bar) = top.split_horizontally(w - 130);
    let times: Vec<f64> = s.broken.iter().map(|b| b.2).collect();
    let instants = sequence_instants(&times).unwrap_or([0.0; 4]);
    for ((area, t), share) in panels.split_evenly((1, 4)).iter().zip(instants).zip(["1/4", "1/2", "3/4", "all"]) {
        let caption = format!("t = {:.1} us ({share}): {} broken", t * 1e6, cut_breaks(s, t));
        draw_cut(s, &square(area), &caption, t)?;
    }
    colour_bar(&bar, s.t_max)?;
    cut_key(&key, cut_half_width(&s.radii) * 1e3)
}

/// The pictures.
#[derive(Clone, Copy)]
enum Kind {
    CrackPattern,
    BrokenBeams,
    MeridionalCut,
    CutSequence,
}

impl Kind {
    const ALL: [Self; 4] = [Self::CrackPattern, Self::BrokenBeams, Self::MeridionalCut, Self::CutSequence];

    fn name(self) -> &'static str {
        match self {
            Self::CrackPattern => "crack_pattern",
            Self::BrokenBeams => "broken_beams",
            Self::MeridionalCut => "meridional_cut",
            Self::CutSequence => "cut_sequence",
        }
    }

    /// The canvas \[px\]: each panel about square, so the spheres look round
    /// and no blank band separates a plot from its colour bar or legend.
    fn size(self) -> (u32, u32) {
        match self {
            Self::CrackPattern => (1220 + LEGEND_WIDTH, 640),
            Self::BrokenBeams => (1400, 640),
            Self::MeridionalCut => (790, 660 + KEY_HEIGHT),
            Self::CutSequence => (4 * 430 + 130, 446 + KEY_HEIGHT),
        }
    }

    fn draw<DB: DrawingBackend>(self, s: &Scene, root: &DrawingArea<DB, Shift>) -> DrawResult {
        root.fill(&WHITE).map_err(err)?;
        match self {
            Self::CrackPattern => draw_crack_pattern(s, root),
            Self::BrokenBeams => draw_broken_beams(s, root),
            Self::MeridionalCut => draw_meridional_cut(s, root),
            Self::CutSequence => draw_cut_sequence(s, root),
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
        kind.draw(scene, &SVGBackend::with_string(&mut svg, kind.size()).into_drawing_area()).map_err(fail)?;
        write_atomic(path, svg.as_bytes())
    } else {
        // The encoder picks the format by extension: keep `.png` last.
        let tmp = crate::files::temporary_beside(path, ".png");
        let drawn = kind.draw(scene, &BitMapBackend::new(&tmp, kind.size()).into_drawing_area());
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
    for kind in Kind::ALL {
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

    /// The colours went by `rank % 12` once, so that small chips were drawn
    /// in the largest fragment's blue.
    #[test]
    fn only_the_largest_fragments_have_colours_of_their_own() {
        let masses = [0.5, 0.2, 0.1, 0.05, 0.04, 0.03, 0.02, 0.015, 0.012, 0.011, 0.011, 0.001];
        assert_eq!(coloured_fragments(&masses), MAX_COLOURED_FRAGMENTS);
        assert_eq!(coloured_fragments(&[0.9, 0.05, 0.009, 0.001]), 2);
        assert_eq!(coloured_fragments(&[]), 0);
        let n = coloured_fragments(&masses);
        let colours: std::collections::BTreeSet<_> =
            (0..n).map(|r| fragment_colour(r, n)).map(|c| (c.0, c.1, c.2)).collect();
        assert_eq!(colours.len(), n, "each coloured fragment has its own colour");
        assert!(!colours.contains(&(SMALL_FRAGMENTS.0, SMALL_FRAGMENTS.1, SMALL_FRAGMENTS.2)));
        for rank in [n, n + 2, 12, 24] {
            assert_eq!(fragment_colour(rank, n), SMALL_FRAGMENTS, "rank {rank} is grey");
        }
    }

    #[test]
    fn the_cut_sequence_falls_on_quarters_of_the_breaks() {
        let times = [8.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0];
        assert_eq!(sequence_instants(&times), Some([2.0, 4.0, 6.0, 8.0]));
        assert_eq!(sequence_instants(&[3.0]), Some([3.0; 4]));
        assert_eq!(sequence_instants(&[]), None);
    }
}
