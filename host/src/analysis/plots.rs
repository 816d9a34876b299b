//! Plots of an [`Analysis`] (PNG and SVG, plotters): the largest masses
//! against velocity, the mass by fragment class and the large fragments'
//! count against velocity, `F(m)` on log-log axes with its fits (per velocity, and
//! all velocities overlaid), `Q3(s)` with its Weibull fits, and `g(theta)`.
//!
//! Text is set in DejaVu Sans (`host/assets/DejaVuSans.ttf`, licence beside
//! it), embedded in the binary and registered with plotters on first use,
//! so no system fonts are needed.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::coord::Shift;
use plotters::prelude::*;

use plotters::coord::ranged1d::{DefaultFormatting, KeyPointHint, Ranged};

use super::{Analysis, LargestMasses, MeanStd, VelocityAnalysis};

static FONT: &[u8] = include_bytes!("../../assets/DejaVuSans.ttf");

/// A plot could not be drawn or written.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct PlotError {
    /// The file being written.
    pub path: PathBuf,
    /// What went wrong.
    pub message: String,
}

impl std::fmt::Display for PlotError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "cannot write plot {}: {}", self.path.display(), self.message)
    }
}

impl std::error::Error for PlotError {}

/// Image format of a plot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PlotFormat {
    /// Raster, 1024 x 768 pixels.
    Png,
    /// Vector.
    Svg,
}

impl PlotFormat {
    /// The file extension.
    pub fn extension(self) -> &'static str {
        match self {
            Self::Png => "png",
            Self::Svg => "svg",
        }
    }
}

const SIZE: (u32, u32) = (1024, 768);
/// Distinct colours (the Tableau 20 order) shared by every picture of the
/// host; series and fragments cycle through them.
pub(crate) const PALETTE: [RGBColor; 12] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(23, 190, 207),
    RGBColor(188, 189, 34),
    RGBColor(127, 127, 127),
    RGBColor(174, 199, 232),
    RGBColor(255, 187, 120),
];

pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Registers the embedded DejaVu Sans as plotters' `sans-serif` (once per
/// process); every picture of the host draws its text with it.
pub(crate) fn register_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
                .map_err(|_| "the embedded font does not load".to_string())
        })
        .clone()
}

pub(crate) type DrawResult = Result<(), String>;

/// Draws the series labels of `chart` at `position` in the house style.
pub(crate) fn legend<'a, DB: DrawingBackend + 'a, CT: CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> DrawResult {
    chart
        .configure_series_labels()
        .position(position)
        .label_font(("sans-serif", 16))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(err)
}

pub(crate) fn err<E: std::fmt::Debug>(e: E) -> String {
    format!("{e:?}")
}

/// Something that draws itself on any plotters backend.
pub(crate) trait Plot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult;
}

pub(crate) fn render<P: Plot>(plot: &P, path: &Path, format: PlotFormat) -> Result<(), PlotError> {
    let fail = |message: String| PlotError { path: path.to_path_buf(), message };
    register_font().map_err(fail)?;
    match format {
        PlotFormat::Png => {
            let root = BitMapBackend::new(path, SIZE).into_drawing_area();
            root.fill(&WHITE).map_err(err).map_err(fail)?;
            plot.draw(&root).map_err(fail)?;
            root.present().map_err(err).map_err(fail)
        }
        PlotFormat::Svg => {
            let root = SVGBackend::new(path, SIZE).into_drawing_area();
            root.fill(&WHITE).map_err(err).map_err(fail)?;
            plot.draw(&root).map_err(fail)?;
            root.present().map_err(err).map_err(fail)
        }
    }
}

/// An axis label with three significant digits, trailing zeros dropped
/// (plotters' default prints log-axis ticks such as `0.30000000000000004`).
pub(crate) fn tick(v: &f64) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e5).contains(&a) {
        return format!("{v:.1e}").replace(".0e", "e");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let text = format!("{v:.decimals$}");
    if text.contains('.') { text.trim_end_matches('0').trim_end_matches('.').to_string() } else { text }
}

/// `[lo, hi]` padded for a log axis (positive values only).
fn log_bounds(values: impl IntoIterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite() && *v > 0.0)
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if lo.is_finite() { (lo / 2.0, hi * 2.0) } else { (0.1, 10.0) }
}

/// `n` points spaced evenly in `ln m` over `[lo, hi]`.
fn log_grid(lo: f64, hi: f64, n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |i| (lo.ln() + (hi / lo).ln() * i as f64 / (n - 1) as f64).exp())
}

/// A linear axis of impact velocity \[m/s\] over `lo..hi` whose ticks are
/// the velocities of the sweep (every one up to 12, else every k-th), so
/// that no velocity lacks its tick.
#[derive(Clone, Debug)]
struct VelocityAxis {
    lo: f64,
    hi: f64,
    ticks: Vec<f64>,
}

impl VelocityAxis {
    /// The axis of `velocities` \[m/s\], padded by 5 % (at least 1 m/s).
    fn of(velocities: &[f64]) -> Self {
        let (lo, hi) = velocities.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(1.0);
        let mut ticks = velocities.to_vec();
        ticks.sort_by(f64::total_cmp);
        ticks.dedup();
        let every = ticks.len().div_ceil(12).max(1);
        let ticks = ticks.into_iter().step_by(every).collect();
        Self { lo: lo - pad, hi: hi + pad, ticks }
    }
}

impl Ranged for VelocityAxis {
    type FormatOption = DefaultFormatting;
    type ValueType = f64;

    fn map(&self, value: &f64, limit: (i32, i32)) -> i32 {
        let f = (value - self.lo) / (self.hi - self.lo);
        limit.0 + (f * f64::from(limit.1 - limit.0)).round() as i32
    }

    fn key_points<Hint: KeyPointHint>(&self, _: Hint) -> Vec<f64> {
        self.ticks.clone()
    }

    fn range(&self) -> std::ops::Range<f64> {
        self.lo..self.hi
    }
}

struct LargestMassesPlot<'a> {
    points: &'a [LargestMasses],
    transition_m_s: Option<f64>,
}

impl Plot for LargestMassesPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let v: Vec<f64> = self.points.iter().map(|p| p.velocity_m_s).collect();
        let series: [(&str, Pick); 3] = [
            ("M_max / M_tot", |p| &p.largest_mass_fraction),
            ("M_2nd / M_tot", |p| &p.second_largest_mass_fraction),
            ("M_2 / M_1", |p| &p.mean_fragment_mass_m2_m1),
        ];
        // Down to the decade below the smallest mean, so that it has labels,
        // and one more for the legend below the data.
        let (smallest, _) = log_bounds(self.points.iter().flat_map(|p| series.map(|s| s.1(p).mean)));
        let y_lo = 10f64.powf((2.0 * smallest).log10().floor() - 1.0);
        let mut chart = ChartBuilder::on(root)
            .caption("Largest fragment masses against impact velocity", ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(VelocityAxis::of(&v), (y_lo.min(0.1)..1.5).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("impact velocity [m/s]")
            .y_desc("mass fraction")
            .label_style(("sans-serif", 16))
            .x_labels(v.len().max(1))
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        for (i, (name, pick)) in series.iter().enumerate() {
            let c = colour(i);
            let data: Vec<(f64, f64)> =
                self.points.iter().map(|p| (p.velocity_m_s, pick(p).mean)).filter(|p| p.1 > 0.0).collect();
            chart
                .draw_series(LineSeries::new(data.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(*name)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(data.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
            let bars: Vec<_> = self
                .points
                .iter()
                .filter_map(|p| {
                    let (lo, hi) = pick(p).bar(y_lo.min(0.1))?;
                    (hi > lo).then(|| PathElement::new(vec![(p.velocity_m_s, lo), (p.velocity_m_s, hi)], c))
                })
                .collect();
            let any = !bars.is_empty();
            let drawn = chart.draw_series(bars).map_err(err)?;
            if i == 0 && any {
                drawn.label(BAR_KEY).legend(bar_mark(BLACK));
            }
        }
        if let Some(vt) = self.transition_m_s {
            chart
                .draw_series(LineSeries::new([(vt, y_lo.min(0.1)), (vt, 1.5)], BLACK.stroke_width(1)))
                .map_err(err)?
                .label(format!("v_th = {vt:.1} m/s"))
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft)
    }
}

/// The damage regime against velocity: on the left the mass of the largest
/// fragment, of the single particles and of the power-law range (linear
/// axis, the spread of the realizations as bars), on the right the number of
/// large fragments.
struct ClassesPlot<'a> {
    points: &'a [LargestMasses],
    large_mass_fraction: f64,
}

type Pick = fn(&LargestMasses) -> &MeanStd;

/// The legend text that says what the bars are.
const BAR_KEY: &str = "bars: +-1 sd, within the runs' range";

/// A vertical bar as a legend mark.
fn bar_mark(c: RGBColor) -> impl Fn((i32, i32)) -> PathElement<(i32, i32)> {
    move |(x, y)| PathElement::new(vec![(x + 10, y - 7), (x + 10, y + 7)], c.stroke_width(2))
}

impl ClassesPlot<'_> {
    fn panel<DB: DrawingBackend>(
        &self,
        area: &DrawingArea<DB, Shift>,
        caption: &str,
        y_desc: &str,
        y_hi: f64,
        series: &[(String, Pick)],
    ) -> DrawResult {
        let velocities: Vec<f64> = self.points.iter().map(|p| p.velocity_m_s).collect();
        let mut chart = ChartBuilder::on(area)
            .caption(caption, ("sans-serif", 22))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(VelocityAxis::of(&velocities), 0.0..y_hi)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("impact velocity [m/s]")
            .y_desc(y_desc)
            .label_style(("sans-serif", 16))
            .x_labels(velocities.len().max(1))
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        for (i, (name, pick)) in series.iter().enumerate() {
            let c = colour(i);
            let data: Vec<(f64, f64)> = self.points.iter().map(|p| (p.velocity_m_s, pick(p).mean)).collect();
            chart
                .draw_series(LineSeries::new(data.clone(), c.stroke_width(2)))
                .map_err(err)?
                .label(name.as_str())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            chart.draw_series(data.iter().map(|&p| Circle::new(p, 4, c.filled()))).map_err(err)?;
            let bars: Vec<_> = self
                .points
                .iter()
                .filter_map(|p| {
                    let (lo, hi) = pick(p).bar(0.0)?;
                    (hi > lo).then(|| PathElement::new(vec![(p.velocity_m_s, lo), (p.velocity_m_s, hi)], c))
                })
                .collect();
            let any = !bars.is_empty();
            let drawn = chart.draw_series(bars).map_err(err)?;
            if i == 0 && any {
                drawn.label(BAR_KEY).legend(bar_mark(BLACK));
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

impl Plot for ClassesPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (left, right) = root.split_horizontally(root.dim_in_pixel().0 * 3 / 5);
        let mass: [(String, Pick); 3] = [
            ("largest fragment".into(), |p| &p.largest_mass_fraction),
            ("single particles".into(), |p| &p.single_particle_mass_fraction),
            ("power-law range".into(), |p| &p.intermediate_mass_fraction),
        ];
        self.panel(&left, "Where the mass goes", "mass fraction", 1.05, &mass)?;
        let most = self.points.iter().map(|p| p.large_fragments.mean + p.large_fragments.std_dev.unwrap_or(0.0));
        let y_hi = (most.fold(1.0, f64::max) * 1.15).ceil();
        let large: [(String, Pick); 1] =
            [(format!("fragments > {}% of M", self.large_mass_fraction * 100.0), |p| &p.large_fragments)];
        self.panel(&right, "Large fragments", "fragments per run", y_hi, &large)
    }
}

/// `F(m)` of one velocity with its fits, or of several overlaid (data and
/// the least-squares power law only).
struct MassDistributionPlot<'a> {
    velocities: &'a [VelocityAnalysis],
}

impl Plot for MassDistributionPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let points = |a: &VelocityAnalysis| -> Vec<(f64, f64)> { a.mass_distribution.points_in(0.0, f64::INFINITY) };
        let all: Vec<(f64, f64)> = self.velocities.iter().flat_map(points).collect();
        let (x_lo, x_hi) = log_bounds(all.iter().map(|p| p.0));
        let (y_lo, y_hi) = log_bounds(all.iter().map(|p| p.1));
        let caption = match self.velocities {
            [one] => format!("Fragment mass distribution, v = {:.1} m/s", one.velocity_m_s),
            _ => "Fragment mass distributions".to_string(),
        };
        let mut chart = ChartBuilder::on(root)
            .caption(caption, ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d((x_lo..x_hi).log_scale(), (y_lo..y_hi).log_scale())
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("m = m_f / M_tot")
            .y_desc("F(m)")
            .label_style(("sans-serif", 16))
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        let single = self.velocities.len() == 1;
        for (i, a) in self.velocities.iter().enumerate() {
            let c = colour(i);
            let label = if single { "F(m)".to_string() } else { format!("{:.1} m/s", a.velocity_m_s) };
            chart
                .draw_series(points(a).into_iter().map(|p| Circle::new(p, 4, c.filled())))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, c.filled()));
            let pl = &a.power_law;
            if let (Some(tau), Some(amp)) = (pl.tau_least_squares, pl.least_squares_amplitude) {
                let line = log_grid(pl.min_mass_fraction, pl.max_mass_fraction, 20).map(|m| (m, amp * m.powf(-tau)));
                let style = if single { BLACK.stroke_width(2) } else { c.stroke_width(1) };
                let s = chart.draw_series(LineSeries::new(line, style)).map_err(err)?;
                if single {
                    let mle = pl.tau_mle.map_or(String::new(), |t| format!(", MLE {t:.3}"));
                    s.label(format!("power law, LS tau = {tau:.3}{mle}"))
                        .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
                }
            }
            if !single {
                continue;
            }
            if let Some(f) = a.two_term_fit {
                let curve = log_grid(x_lo, a.mass_distribution.bins.edges.last().copied().unwrap_or(1.0), 200)
                    .map(|m| (m, f.density(m)))
                    .filter(|p| p.1 >= y_lo);
                let c = colour(1);
                chart
                    .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                    .map_err(err)?
                    .label(format!(
                        "Eq. 7: tau = {:.3}, m0 = {:.3e}, beta = {:.3e}, m1 = {:.3e}",
                        f.tau, f.m0, f.beta, f.m1
                    ))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
            if let Some(f) = a.bump_fit {
                let lo = a.mass_distribution.bins.centres.first().copied().unwrap_or(x_lo).max(f.scale / 100.0);
                let curve = log_grid(lo, x_hi, 200).map(|m| (m, f.density(m))).filter(|p| p.1 >= y_lo);
                let c = colour(2);
                chart
                    .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                    .map_err(err)?
                    .label(format!("Eq. 8: k = {:.3}, m_c = {:.3e}", f.shape, f.scale))
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

struct SizeDistributionPlot<'a> {
    analysis: &'a VelocityAnalysis,
}

impl Plot for SizeDistributionPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let q = &self.analysis.size_distribution;
        let (x_lo, _) = log_bounds(q.size.iter().copied());
        let x_hi = q.size.iter().copied().fold(1.0, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Mass-weighted size distribution, v = {:.1} m/s", self.analysis.velocity_m_s),
                ("sans-serif", 26),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d((x_lo..x_hi).log_scale(), 0.0..1.02)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("s = d_eq / D")
            .y_desc("Q3(s)")
            .label_style(("sans-serif", 16))
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        // The right-continuous step function.
        let mut steps = Vec::with_capacity(2 * q.size.len() + 1);
        let mut below = 0.0;
        for (&s, &y) in q.size.iter().zip(&q.q3) {
            steps.extend([(s, below), (s, y)]);
            below = y;
        }
        steps.push((x_hi, below));
        chart
            .draw_series(LineSeries::new(steps, colour(0).stroke_width(2)))
            .map_err(err)?
            .label("Q3(s)")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], colour(0).stroke_width(2)));
        let fits = [
            ("linearised", self.analysis.size_weibull_linearised),
            ("mass-weighted MLE", self.analysis.size_weibull_mle),
        ];
        for (i, (name, fit)) in fits.iter().enumerate() {
            let Some(f) = fit else { continue };
            let c = colour(i + 1);
            let curve = log_grid(x_lo, x_hi, 200).map(|s| (s, f.q3(s)));
            chart
                .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                .map_err(err)?
                .label(format!("Weibull, {name}: s_c = {:.4}, k_s = {:.3}", f.scale_s_c, f.shape_k_s))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft)
    }
}

struct AngularPlot<'a> {
    analysis: &'a VelocityAnalysis,
}

impl Plot for AngularPlot<'_> {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let g_max = self.analysis.angular.iter().flat_map(|a| a.g.iter().copied()).fold(1.5, f64::max) * 1.1;
        let mut chart = ChartBuilder::on(root)
            .caption(
                format!("Broken-beam azimuth pairs, v = {:.1} m/s", self.analysis.velocity_m_s),
                ("sans-serif", 26),
            )
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..180.0, 0.0..g_max)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("theta [deg]")
            .y_desc("g(theta)")
            .label_style(("sans-serif", 16))
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        for (i, a) in self.analysis.angular.iter().enumerate() {
            let c = colour(i);
            let label = match a.broken_before_s {
                None => format!("broken beams ({})", a.broken_beams),
                Some(t) => format!("broken by {:.1} us ({})", t * 1e6, a.broken_beams),
            };
            chart
                .draw_series(LineSeries::new(a.theta_deg.iter().copied().zip(a.g.iter().copied()), c.stroke_width(2)))
                .map_err(err)?
                .label(label)
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
        }
        chart.draw_series(LineSeries::new([(0.0, 1.0), (180.0, 1.0)], BLACK.mix(0.5))).map_err(err)?;
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

/// Largest masses against velocity, with the transition velocity if known.
pub fn plot_largest_masses(analysis: &Analysis, path: &Path, format: PlotFormat) -> Result<(), PlotError> {
    let plot = LargestMassesPlot {
        points: &analysis.largest_masses,
        transition_m_s: analysis.transition.transition_velocity_m_s,
    };
    render(&plot, path, format)
}

/// The mass by fragment class and the count of large fragments against
/// velocity.
pub fn plot_classes(analysis: &Analysis, path: &Path, format: PlotFormat) -> Result<(), PlotError> {
    let plot = ClassesPlot {
        points: &analysis.largest_masses,
        large_mass_fraction: analysis.config.large_fragment_mass_fraction,
    };
    render(&plot, path, format)
}

/// `F(m)`: one velocity with all its fits, or several overlaid.
pub fn plot_mass_distribution(
    velocities: &[VelocityAnalysis],
    path: &Path,
    format: PlotFormat,
) -> Result<(), PlotError> {
    render(&MassDistributionPlot { velocities }, path, format)
}

/// `Q3(s)` of one velocity with its Weibull fits.
pub fn plot_size_distribution(analysis: &VelocityAnalysis, path: &Path, format: PlotFormat) -> Result<(), PlotError> {
    render(&SizeDistributionPlot { analysis }, path, format)
}

/// `g(theta)` of one velocity, one curve per time.
pub fn plot_angular(analysis: &VelocityAnalysis, path: &Path, format: PlotFormat) -> Result<(), PlotError> {
    render(&AngularPlot { analysis }, path, format)
}

/// The velocity as a file-name part: `120.5` m/s gives `v120p5`.
pub fn velocity_tag(velocity_m_s: f64) -> String {
    format!("v{velocity_m_s:.1}").replace('.', "p")
}

/// All plots of `analysis` into `dir` (which must exist), in each of
/// `formats`: `largest_masses`, `fragment_classes`, `mass_distributions` (all velocities), and
/// per velocity `mass_distribution_<tag>`, `size_distribution_<tag>`,
/// `angular_<tag>` ([`velocity_tag`]). Returns the files written.
pub fn write_plots(analysis: &Analysis, dir: &Path, formats: &[PlotFormat]) -> Result<Vec<PathBuf>, PlotError> {
    let mut written = Vec::new();
    for &format in formats {
        let file = |stem: &str| dir.join(format!("{stem}.{}", format.extension()));
        let path = file("largest_masses");
        plot_largest_masses(analysis, &path, format)?;
        written.push(path);
        let path = file("fragment_classes");
        plot_classes(analysis, &path, format)?;
        written.push(path);
        let path = file("mass_distributions");
        plot_mass_distribution(&analysis.velocities, &path, format)?;
        written.push(path);
        for a in &analysis.velocities {
            let tag = velocity_tag(a.velocity_m_s);
            let path = file(&format!("mass_distribution_{tag}"));
            plot_mass_distribution(std::slice::from_ref(a), &path, format)?;
            written.push(path);
            let path = file(&format!("size_distribution_{tag}"));
            plot_size_distribution(a, &path, format)?;
            written.push(path);
            let path = file(&format!("angular_{tag}"));
            plot_angular(a, &path, format)?;
            written.push(path);
        }
    }
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_short() {
        assert_eq!(tick(&0.30000000000000004), "0.3");
        assert_eq!(tick(&120.0), "120");
        assert_eq!(tick(&2.5e-4), "2.5e-4");
        assert_eq!(tick(&1e-4), "1e-4");
        assert_eq!(tick(&0.0015), "0.0015");
        assert_eq!(tick(&1.0), "1");
        assert_eq!(tick(&0.0), "0");
    }

    /// `fragment_classes.png` had no tick at 70 m/s: plotters' round ticks
    /// skipped velocities of the sweep.
    #[test]
    fn every_velocity_has_its_tick() {
        let v = [70.0, 80.0, 90.0, 100.0, 110.0, 120.0, 130.0, 140.0, 150.0, 160.0];
        let axis = VelocityAxis::of(&v);
        assert_eq!(axis.key_points(10usize), v.to_vec());
        assert!(axis.range().start < 70.0 && axis.range().end > 160.0);
        let many: Vec<f64> = (0..30).map(|k| 100.0 + k as f64).collect();
        assert_eq!(VelocityAxis::of(&many).key_points(10usize).len(), 10);
    }

    #[test]
    fn error_bars_stay_within_the_realizations() {
        let m = MeanStd::of(&[1.0, 1.0, 2.0]);
        let (lo, hi) = m.bar(0.0).unwrap();
        assert_eq!(lo, 1.0, "no bar below the fewest a realization had");
        assert!(hi > m.mean && hi <= 2.0);
        assert_eq!(MeanStd::of(&[3.0]).bar(0.0), None);
        let old = MeanStd { mean: 0.2, std_dev: Some(0.5), range: None };
        assert_eq!(old.bar(0.0), Some((0.0, 0.7)));
    }

    #[test]
    fn velocity_tags_are_file_name_safe() {
        assert_eq!(velocity_tag(120.0), "v120p0");
        assert_eq!(velocity_tag(102.5), "v102p5");
    }
}
