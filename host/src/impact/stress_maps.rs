//! Pictures of `--stress-at` (docs/stress-field.md), PNG and SVG:
//!
//! * `stress/stress_t<T>us`: the meridional (r, z) maps of the stress
//!   field at one requested time, one panel each for the radial, hoop and
//!   vertical stress, the largest shear (s1 - s3)/2 and the pressure, in
//!   MPa, each with its colour bar;
//! * `stress/cap_path`: the cap's pressure and largest shear over time by
//!   band of height, and its path in the (p, shear) plane.
//!
//! Signed components use a blue-white-red map (tension red), symmetric
//! about zero; the shear a sequential map. The colour limits are the 99th
//! percentile of the panel's magnitudes, so a few extreme cells saturate
//! instead of washing the rest out; the bar shows those limits.

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

use super::forensics::{CAP_BANDS, CAP_HEIGHT, Instruments, Snapshot, time_label};
use super::pictures::time_colour;
use super::{ImpactError, write_atomic};
use crate::analysis::plots::{DrawResult, colour, err, legend, register_font};
use crate::analysis::stress::{Cell, MapGrid};

const MAP_SIZE: (u32, u32) = (1900, 780);
const PATH_SIZE: (u32, u32) = (1500, 520);

/// One panel of a map: a name and how to read it from a cell.
struct Component {
    title: &'static str,
    value: fn(&Cell) -> f64,
    signed: bool,
}

const COMPONENTS: [Component; 5] = [
    Component { title: "radial sigma_rr", value: |c| c.mean.rr, signed: true },
    Component { title: "hoop sigma_tt", value: |c| c.mean.tt, signed: true },
    Component { title: "vertical sigma_zz", value: |c| c.mean.zz, signed: true },
    Component { title: "largest shear (s1-s3)/2", value: |c| c.invariants.max_shear, signed: false },
    Component { title: "pressure -tr/3", value: |c| c.invariants.pressure, signed: true },
];

/// Blue (-1) through white (0) to red (+1).
fn diverging(t: f64) -> RGBColor {
    let t = if t.is_finite() { t.clamp(-1.0, 1.0) } else { 0.0 };
    let (lo, hi) = ((33.0, 102.0, 172.0), (178.0, 24.0, 43.0));
    let (a, f) = if t < 0.0 { (lo, -t) } else { (hi, t) };
    let mix = |w: f64, c: f64| (w + (c - w) * f).round() as u8;
    RGBColor(mix(255.0, a.0), mix(255.0, a.1), mix(255.0, a.2))
}

/// The 99th percentile of |v| (at least a tiny positive number).
fn limit(values: &[f64]) -> f64 {
    let mut m: Vec<f64> = values.iter().map(|v| v.abs()).filter(|v| v.is_finite()).collect();
    if m.is_empty() {
        return 1.0;
    }
    m.sort_by(f64::total_cmp);
    m[((m.len() - 1) as f64 * 0.99).round() as usize].max(1e-9)
}

fn draw_map<DB: DrawingBackend>(s: &Snapshot, grid: &MapGrid, root: &DrawingArea<DB, Shift>) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let title = format!(
        "virial stress, azimuthal mean over cells of {:.2} mm, at t = {:.1} us (plate force {:.1} kN); tension positive",
        grid.size_m * 1e3,
        s.time_s * 1e6,
        s.plate_force_n * 1e-3
    );
    let body = root.titled(&title, ("sans-serif", 22)).map_err(err)?;
    let panels = body.split_evenly((1, COMPONENTS.len()));
    let (r_max, z_max) = (grid.nr as f64 * grid.size_m * 1e3, grid.nz as f64 * grid.size_m * 1e3);
    for (panel, comp) in panels.iter().zip(&COMPONENTS) {
        let (w, _) = panel.dim_in_pixel();
        let (map, bar) = panel.split_horizontally(w - 105);
        let values: Vec<f64> = s.cells.iter().map(|c| (comp.value)(c) * 1e-6).collect();
        let lim = limit(&values);
        let paint = |v: f64| if comp.signed { diverging(v / lim) } else { time_colour(v / lim) };
        let mut c = ChartBuilder::on(&map)
            .caption(comp.title, ("sans-serif", 20))
            .margin(8)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(0.0..r_max, 0.0..z_max)
            .map_err(err)?;
        c.configure_mesh().x_desc("r [mm]").y_desc("z [mm]").light_line_style(WHITE).draw().map_err(err)?;
        // Grey where no particle is, so that an empty cell is not read as
        // zero stress (white).
        c.plotting_area().fill(&RGBColor(215, 215, 215)).map_err(err)?;
        let h = grid.size_m * 1e3 * 0.5;
        c.draw_series(s.cells.iter().zip(&values).map(|(cell, &v)| {
            let (r, z) = (cell.r_m * 1e3, cell.z_m * 1e3);
            Rectangle::new([(r - h, z - h), (r + h, z + h)], paint(v).filled())
        }))
        .map_err(err)?;
        let lo = if comp.signed { -lim } else { 0.0 };
        let mut b = ChartBuilder::on(&bar)
            .caption("MPa", ("sans-serif", 16))
            .margin(8)
            .margin_top(50)
            .margin_bottom(50)
            .right_y_label_area_size(62)
            .build_cartesian_2d(0.0..1.0, lo..lim)
            .map_err(err)?;
        b.configure_mesh()
            .disable_x_mesh()
            .disable_x_axis()
            .light_line_style(WHITE)
            .y_label_formatter(&|v| format!("{v:.0}"))
            .y_label_style(("sans-serif", 14))
            .draw()
            .map_err(err)?;
        let n = 64;
        b.draw_series((0..n).map(|k| {
            let (a, e) = (k as f64 / n as f64, (k + 1) as f64 / n as f64);
            let (va, ve) = (lo + (lim - lo) * a, lo + (lim - lo) * e);
            let mid = 0.5 * (va + ve);
            Rectangle::new([(0.0, va), (1.0, ve)], paint(mid).filled())
        }))
        .map_err(err)?;
    }
    root.present().map_err(err)
}

fn draw_path<DB: DrawingBackend>(ins: &Instruments, root: &DrawingArea<DB, Shift>) -> DrawResult {
    root.fill(&WHITE).map_err(err)?;
    let panels = root.split_evenly((1, 3));
    let w = CAP_HEIGHT / CAP_BANDS as f64;
    let label = |b: usize| format!("z0 {:.2}-{:.2} D", b as f64 * w, (b + 1) as f64 * w);
    let t_max = ins.path.iter().map(|p| p.time_s * 1e6).fold(1e-3, f64::max);
    let p_of = |p: &super::forensics::CapSample| p.invariants.pressure * 1e-6;
    let q_of = |p: &super::forensics::CapSample| p.invariants.max_shear * 1e-6;
    let (p_lo, p_hi) = ins.path.iter().map(p_of).fold((0.0f64, 1.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let q_hi = ins.path.iter().map(q_of).fold(1.0f64, f64::max);
    let series = |band: usize| ins.path.iter().filter(move |p| p.band == band && p.count > 0);
    type Reader = fn(&super::forensics::CapSample) -> f64;
    let time_panels: [(&str, Reader, (f64, f64)); 2] = [
        ("pressure p [MPa]", |p| p.invariants.pressure * 1e-6, (p_lo, p_hi)),
        ("largest shear (s1-s3)/2 [MPa]", |p| p.invariants.max_shear * 1e-6, (0.0, q_hi)),
    ];
    for (area, (name, read, (lo, hi))) in panels.iter().zip(time_panels) {
        let mut c = ChartBuilder::on(area)
            .caption(format!("cap (r0 < 0.1 D): {name}"), ("sans-serif", 18))
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..t_max, lo..hi * 1.05)
            .map_err(err)?;
        c.configure_mesh().x_desc("t [us]").y_desc(name).draw().map_err(err)?;
        for b in 0..CAP_BANDS {
            let col = colour(b);
            c.draw_series(LineSeries::new(series(b).map(|p| (p.time_s * 1e6, read(p))), col.stroke_width(2)))
                .map_err(err)?
                .label(label(b))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        }
        legend(&mut c, SeriesLabelPosition::UpperRight)?;
    }
    let mut c = ChartBuilder::on(&panels[2])
        .caption("cap stress path (start: dot)", ("sans-serif", 18))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(60)
        .build_cartesian_2d(p_lo..p_hi * 1.05, 0.0..q_hi * 1.05)
        .map_err(err)?;
    c.configure_mesh().x_desc("pressure p [MPa]").y_desc("largest shear [MPa]").draw().map_err(err)?;
    for b in 0..CAP_BANDS {
        let col = colour(b);
        c.draw_series(LineSeries::new(series(b).map(|p| (p_of(p), q_of(p))), col.stroke_width(2)))
            .map_err(err)?
            .label(label(b))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], col.stroke_width(2)));
        c.draw_series(series(b).take(1).map(|p| Circle::new((p_of(p), q_of(p)), 4, col.filled()))).map_err(err)?;
    }
    legend(&mut c, SeriesLabelPosition::UpperLeft)?;
    root.present().map_err(err)
}

/// Draws the maps of every snapshot and the cap's path into `dir/stress`;
/// returns the files.
pub fn write_maps(ins: &Instruments, dir: &Path) -> Result<Vec<PathBuf>, ImpactError> {
    let out = dir.join("stress");
    std::fs::create_dir_all(&out).map_err(|e| ImpactError::io(&out, e))?;
    let mut written = Vec::new();
    for s in &ins.snapshots {
        for ext in ["png", "svg"] {
            let path = out.join(format!("stress_t{}us.{ext}", time_label(s.requested_s)));
            if ext == "svg" {
                render_svg(&path, MAP_SIZE, |a| draw_map(s, ins.grid(), a))?;
            } else {
                render_png(&path, MAP_SIZE, |a| draw_map(s, ins.grid(), a))?;
            }
            written.push(path);
        }
    }
    if !ins.path.is_empty() {
        for ext in ["png", "svg"] {
            let path = out.join(format!("cap_path.{ext}"));
            if ext == "svg" {
                render_svg(&path, PATH_SIZE, |a| draw_path(ins, a))?;
            } else {
                render_png(&path, PATH_SIZE, |a| draw_path(ins, a))?;
            }
            written.push(path);
        }
    }
    Ok(written)
}

fn fail(path: &Path) -> impl Fn(String) -> ImpactError + '_ {
    move |m| ImpactError::Picture(format!("cannot draw {}: {m}", path.display()))
}

fn render_svg(
    path: &Path,
    size: (u32, u32),
    draw: impl Fn(&DrawingArea<SVGBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), ImpactError> {
    register_font().map_err(fail(path))?;
    let mut svg = String::new();
    draw(&SVGBackend::with_string(&mut svg, size).into_drawing_area()).map_err(fail(path))?;
    write_atomic(path, svg.as_bytes())
}

fn render_png(
    path: &Path,
    size: (u32, u32),
    draw: impl Fn(&DrawingArea<BitMapBackend<'_>, Shift>) -> DrawResult,
) -> Result<(), ImpactError> {
    register_font().map_err(fail(path))?;
    // The encoder picks the format by extension: keep `.png` last.
    let tmp = crate::files::temporary_beside(path, ".png");
    if let Err(m) = draw(&BitMapBackend::new(&tmp, size).into_drawing_area()) {
        let _ = std::fs::remove_file(&tmp);
        return Err(fail(path)(m));
    }
    crate::files::rename_into_place(&tmp, path).map_err(|e| ImpactError::io(path, e))
}
