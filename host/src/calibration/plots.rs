//! The calibration's pictures (PNG and SVG, through the analysis module's
//! plotters helpers, font and palette): the stress-strain curves of the
//! strength tests and the wave arrivals (station velocities against time,
//! and distance against arrival time with the fitted speed).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::uniaxial::{Loading, UniaxialResult};
use super::wave::WaveResult;
use crate::analysis::plots::{DrawResult, Plot, PlotError, PlotFormat, colour, err, legend, render, tick};

/// One line (optionally with markers) of a [`LinePlot`].
struct Series {
    name: String,
    points: Vec<(f64, f64)>,
    markers: bool,
    line: bool,
}

/// A plain x-y chart of several series.
struct LinePlot {
    title: String,
    x_desc: String,
    y_desc: String,
    series: Vec<Series>,
}

fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = ((hi - lo) * 0.05).max(1e-12 * hi.abs().max(1.0));
    (lo - pad, hi + pad)
}

impl Plot for LinePlot {
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> DrawResult {
        let (x0, x1) = bounds(self.series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
        let (y0, y1) = bounds(self.series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
        let mut chart = ChartBuilder::on(root)
            .caption(&self.title, ("sans-serif", 26))
            .margin(15)
            .x_label_area_size(50)
            .y_label_area_size(80)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc(&self.x_desc)
            .y_desc(&self.y_desc)
            .label_style(("sans-serif", 16))
            .x_labels(10)
            .y_labels(10)
            .x_label_formatter(&tick)
            .y_label_formatter(&tick)
            .draw()
            .map_err(err)?;
        for (i, s) in self.series.iter().enumerate() {
            let c = colour(i);
            if s.line {
                chart
                    .draw_series(LineSeries::new(s.points.clone(), c.stroke_width(2)))
                    .map_err(err)?
                    .label(s.name.clone())
                    .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
            }
            if s.markers {
                let drawn = chart.draw_series(s.points.iter().map(|&p| Circle::new(p, 5, c.filled()))).map_err(err)?;
                if !s.line {
                    drawn.label(s.name.clone()).legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
                }
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight)
    }
}

fn write(plot: &LinePlot, dir: &Path, stem: &str, files: &mut Vec<PathBuf>) -> Result<(), PlotError> {
    for format in [PlotFormat::Png, PlotFormat::Svg] {
        let path = dir.join(format!("{stem}.{}", format.extension()));
        render(plot, &path, format)?;
        files.push(path);
    }
    Ok(())
}

/// `stress_strain.{png,svg}`: |stress| \[MPa\] against |strain| \[%\] of every
/// curve in `tests`, and `wave_arrivals.{png,svg}` and
/// `wave_records.{png,svg}` when a wave result is given. Returns the files
/// written.
pub fn write_plots(
    tests: &[&UniaxialResult],
    wave: Option<&WaveResult>,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    if !tests.is_empty() {
        let series = tests
            .iter()
            .map(|t| Series {
                name: format!(
                    "{}{}",
                    match t.loading {
                        Loading::Tension => "tension",
                        Loading::Compression => "compression",
                    },
                    if t.breaking { "" } else { " (no breaking)" }
                ),
                points: t.curve.iter().map(|p| (100.0 * p.strain.abs(), 1e-6 * p.stress_pa.abs())).collect(),
                markers: false,
                line: true,
            })
            .collect();
        let plot = LinePlot {
            title: "Uniaxial stress-strain curves of the bar".into(),
            x_desc: "|strain| [%]".into(),
            y_desc: "|stress| [MPa]".into(),
            series,
        };
        write(&plot, dir, "stress_strain", &mut files)?;
    }
    if let Some(w) = wave {
        let arrivals: Vec<(f64, f64)> =
            w.stations.iter().filter_map(|s| Some((s.arrival_s? * 1e6, s.distance_m * 1e3))).collect();
        let mut series = vec![Series {
            name: "arrival (10 % of peak)".into(),
            points: arrivals.clone(),
            markers: true,
            line: false,
        }];
        if let (Some(c), Some(first), Some(last)) = (w.speed_m_s, arrivals.first(), arrivals.last()) {
            let t_mean = arrivals.iter().map(|p| p.0).sum::<f64>() / arrivals.len() as f64;
            let d_mean = arrivals.iter().map(|p| p.1).sum::<f64>() / arrivals.len() as f64;
            // c in m/s is mm per µs / 1e3: slope in mm/µs = c/1000.
            let line = |t: f64| (t, d_mean + c * 1e-3 * (t - t_mean));
            series.push(Series {
                name: format!("fit: {c:.0} m/s"),
                points: vec![line(first.0), line(last.0)],
                markers: false,
                line: true,
            });
        }
        let plot = LinePlot {
            title: "Wave arrival along the bar".into(),
            x_desc: "arrival time [µs]".into(),
            y_desc: "distance from the pulsed layer [mm]".into(),
            series,
        };
        write(&plot, dir, "wave_arrivals", &mut files)?;
        let series = w
            .stations
            .iter()
            .map(|s| Series {
                name: format!("{:.1} mm", s.distance_m * 1e3),
                points: s.velocity_m_s.iter().enumerate().map(|(k, v)| ((k + 1) as f64 * w.dt_s * 1e6, *v)).collect(),
                markers: false,
                line: true,
            })
            .collect();
        let plot = LinePlot {
            title: "Mean x-velocity at the stations".into(),
            x_desc: "time [µs]".into(),
            y_desc: "velocity [m/s]".into(),
            series,
        };
        write(&plot, dir, "wave_records", &mut files)?;
    }
    Ok(files)
}
