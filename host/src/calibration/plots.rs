//! The calibration's pictures (PNG and SVG, through the analysis module's
//! plotters helpers, font and palette): the stress-strain curves of the
//! strength tests, the wave arrivals (station velocities against time,
//! and distance against arrival time with the fitted speed) and the
//! failure envelope.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::brazilian::BrazilianResult;
use super::envelope::Envelope;
use super::triaxial::TriaxialResult;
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

/// The failure envelope's pictures (MPa, compression positive):
/// `envelope.{png,svg}`, the triaxial peaks sigma_1 against sigma_3 with
/// the Mohr-Coulomb line, Richart et al.'s concrete slope (4.1) from the
/// same intercept, and the Brazilian strength as the point (-sigma_t, 0);
/// `mohr_circles.{png,svg}`, each peak's Mohr circle with the envelope
/// tau = c + sigma tan phi; `triaxial_curves.{png,svg}`, sigma_1 against
/// the axial strain of every test; `brazilian.{png,svg}`, the disc's
/// 2P/(pi D t) against its diametral strain. Returns the files written.
pub fn write_envelope_plots(
    triaxial: &[TriaxialResult],
    brazilian: Option<&BrazilianResult>,
    envelope: &Envelope,
    dir: &Path,
) -> Result<Vec<PathBuf>, PlotError> {
    let mut files = Vec::new();
    let mpa = 1e-6;
    let peaks: Vec<(f64, f64)> =
        envelope.rows.iter().map(|r| (r.confinement_pa * mpa, r.peak_stress_pa * mpa)).collect();
    let sigma_t = envelope.brazilian_tensile_strength_pa.map(|s| s * mpa);
    if !peaks.is_empty() {
        let mut series =
            vec![Series { name: "triaxial peaks".into(), points: peaks.clone(), markers: true, line: false }];
        let hi = peaks.iter().map(|p| p.0).fold(0.0, f64::max);
        let lo = sigma_t.map_or(0.0, |s| -s);
        if let Some(m) = &envelope.mohr_coulomb {
            let line = |s3: f64| (s3, m.sigma_1(s3 / mpa) * mpa);
            series.push(Series {
                name: format!(
                    "Mohr-Coulomb fit: {:.0} MPa + {:.2} sigma_3 (phi {:.1} deg, c {:.0} MPa)",
                    m.unconfined_strength_pa * mpa,
                    m.slope,
                    m.friction_angle_deg,
                    m.cohesion_pa * mpa
                ),
                points: vec![line(lo), line(hi)],
                markers: false,
                line: true,
            });
            let richart = |s3: f64| (s3, m.unconfined_strength_pa * mpa + 4.1 * s3);
            series.push(Series {
                name: "concrete, Richart et al. 1928: same intercept + 4.1 sigma_3".into(),
                points: vec![richart(0.0), richart(hi)],
                markers: false,
                line: true,
            });
        }
        if let Some(s) = sigma_t {
            series.push(Series {
                name: format!("Brazilian: sigma_3 = -sigma_t = -{s:.0} MPa"),
                points: vec![(-s, 0.0)],
                markers: true,
                line: false,
            });
        }
        let plot = LinePlot {
            title: "Failure envelope of the bar: peak axial stress against confinement".into(),
            x_desc: "confining pressure sigma_3 [MPa]".into(),
            y_desc: "peak axial stress sigma_1 [MPa]".into(),
            series,
        };
        write(&plot, dir, "envelope", &mut files)?;

        let circle = |s3: f64, s1: f64| -> Vec<(f64, f64)> {
            let (c, r) = (0.5 * (s1 + s3), 0.5 * (s1 - s3));
            (0..=90).map(|k| std::f64::consts::PI * k as f64 / 90.0).map(|a| (c + r * a.cos(), r * a.sin())).collect()
        };
        let mut series: Vec<Series> = peaks
            .iter()
            .map(|&(s3, s1)| Series {
                name: format!("sigma_3 = {s3:.0} MPa"),
                points: circle(s3, s1),
                markers: false,
                line: true,
            })
            .collect();
        if let Some(s) = sigma_t {
            // The centre of the Brazilian disc: -sigma_t across the loaded
            // diameter, 3 sigma_t along it (Hondros).
            series.push(Series {
                name: "Brazilian disc centre".into(),
                points: circle(-s, 3.0 * s),
                markers: false,
                line: true,
            });
        }
        if let Some(m) = &envelope.mohr_coulomb {
            let s_max = peaks.iter().map(|p| p.1).fold(0.0, f64::max);
            let s_min = sigma_t.map_or(0.0, |s| -s);
            let tau = |s: f64| (s, m.shear(s / mpa) * mpa);
            series.push(Series {
                name: format!("envelope: {:.0} MPa + sigma tan {:.1} deg", m.cohesion_pa * mpa, m.friction_angle_deg),
                points: vec![
                    tau(s_min.max(-m.cohesion_pa * mpa / m.friction_angle_deg.to_radians().tan())),
                    tau(s_max),
                ],
                markers: false,
                line: true,
            });
        }
        let plot = LinePlot {
            title: "Mohr circles at the peaks and the Mohr-Coulomb envelope".into(),
            x_desc: "normal stress sigma [MPa] (compression positive)".into(),
            y_desc: "shear stress tau [MPa]".into(),
            series,
        };
        write(&plot, dir, "mohr_circles", &mut files)?;

        let series = triaxial
            .iter()
            .map(|t| Series {
                name: format!("sigma_3 = {:.0} MPa", t.confinement_pa * mpa),
                points: t
                    .curve
                    .iter()
                    .filter(|p| p.axial_strain > 0.0)
                    .map(|p| (100.0 * p.axial_strain, p.axial_stress_pa * mpa))
                    .collect(),
                markers: false,
                line: true,
            })
            .collect();
        let plot = LinePlot {
            title: "Triaxial tests: axial stress against axial strain".into(),
            x_desc: "axial strain since the axial loading began [%]".into(),
            y_desc: "axial stress sigma_1 [MPa]".into(),
            series,
        };
        write(&plot, dir, "triaxial_curves", &mut files)?;
    }
    if let Some(b) = brazilian {
        let plot = LinePlot {
            title: format!("Brazilian disc, D {:.1} mm, t {:.1} mm", b.diameter_m * 1e3, b.thickness_m * 1e3),
            x_desc: "diametral strain [%]".into(),
            y_desc: "2 P / (pi D t) [MPa]".into(),
            series: vec![Series {
                name: format!("peak {:.1} MPa", b.tensile_strength_pa * mpa),
                points: b.curve.iter().map(|p| (100.0 * p.strain, p.stress_pa * mpa)).collect(),
                markers: false,
                line: true,
            }],
        };
        write(&plot, dir, "brazilian", &mut files)?;
    }
    Ok(files)
}
