//! Small inline SVG plots for the report page: line plots with axes,
//! ticks, units and a legend, and horizontal bars. Written by hand, so the
//! page needs no script and no network.

use std::fmt::Write as _;

use super::{escape, sig};

/// The colours of the series (Tableau 10).
const COLOURS: [&str; 10] =
    ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf", "#bcbd22", "#7f7f7f"];

const WIDTH: f64 = 960.0;
const HEIGHT: f64 = 440.0;
const LEFT: f64 = 80.0;
const RIGHT: f64 = 250.0;
const TOP: f64 = 36.0;
const BOTTOM: f64 = 56.0;

/// One series of a line plot: its label and points.
pub struct Series {
    /// The legend text.
    pub label: String,
    /// (x, y) in the plot's units.
    pub points: Vec<(f64, f64)>,
}

/// About five round tick values over `[lo, hi]`.
pub fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite()) || hi <= lo {
        return vec![lo];
    }
    let raw = (hi - lo) / 5.0;
    let exponent = raw.log10().floor() as i32;
    let decade = 10f64.powi(exponent);
    let m = [1.0, 2.0, 5.0, 10.0].into_iter().find(|m| m * decade >= raw).unwrap_or(10.0);
    let step = m * decade;
    let first = (lo / step).ceil() as i64;
    let last = (hi / step).floor() as i64;
    // k m / 10^-e rather than k (m 10^e): 3 x 0.1 is not 0.3, 3 / 10 is.
    let value = |k: i64| if exponent < 0 { k as f64 * m / 10f64.powi(-exponent) } else { k as f64 * step };
    (first..=last).map(value).collect()
}

/// `[lo, hi]` of `values`, widened when flat.
fn bounds(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) =
        values.filter(|v| v.is_finite()).fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| (a.min(v), b.max(v)));
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * lo.abs().max(1.0) {
        return (lo - 0.5 * lo.abs().max(1.0), hi + 0.5 * hi.abs().max(1.0));
    }
    (lo, hi)
}

/// A line plot of `series` with its axes and legend.
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let (x_lo, x_hi) = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.0)));
    let (y_lo, y_hi) = bounds(series.iter().flat_map(|s| s.points.iter().map(|p| p.1)));
    let pad = 0.04 * (y_hi - y_lo);
    let (y_lo, y_hi) = (y_lo - pad, y_hi + pad);
    let (pw, ph) = (WIDTH - LEFT - RIGHT, HEIGHT - TOP - BOTTOM);
    let sx = |x: f64| LEFT + (x - x_lo) / (x_hi - x_lo) * pw;
    let sy = |y: f64| TOP + ph - (y - y_lo) / (y_hi - y_lo) * ph;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg viewBox=\"0 0 {WIDTH} {HEIGHT}\" width=\"{WIDTH}\" \
         height=\"{HEIGHT}\" role=\"img\" aria-label=\"{t}\" font-family=\"sans-serif\" font-size=\"13\">\
         <text x=\"{cx}\" y=\"22\" text-anchor=\"middle\" font-size=\"16\">{t}</text>\
         <rect x=\"{LEFT}\" y=\"{TOP}\" width=\"{pw}\" height=\"{ph}\" fill=\"none\" stroke=\"#000\"/>",
        t = escape(title),
        cx = LEFT + pw / 2.0,
    );
    for x in ticks(x_lo, x_hi) {
        let px = sx(x);
        let _ = write!(
            s,
            "<line x1=\"{px:.1}\" y1=\"{TOP}\" x2=\"{px:.1}\" y2=\"{b}\" stroke=\"#e6e6e6\"/>\
             <text x=\"{px:.1}\" y=\"{ty}\" text-anchor=\"middle\">{}</text>",
            sig(x, 3),
            b = TOP + ph,
            ty = TOP + ph + 18.0
        );
    }
    for y in ticks(y_lo, y_hi) {
        let py = sy(y);
        let _ = write!(
            s,
            "<line x1=\"{LEFT}\" y1=\"{py:.1}\" x2=\"{r}\" y2=\"{py:.1}\" stroke=\"#e6e6e6\"/>\
             <text x=\"{tx}\" y=\"{ty:.1}\" text-anchor=\"end\">{}</text>",
            sig(y, 3),
            r = LEFT + pw,
            tx = LEFT - 6.0,
            ty = py + 4.0
        );
    }
    let _ = write!(
        s,
        "<text x=\"{cx}\" y=\"{by}\" text-anchor=\"middle\">{xl}</text>\
         <text transform=\"translate(18 {cy}) rotate(-90)\" text-anchor=\"middle\">{yl}</text>",
        cx = LEFT + pw / 2.0,
        by = HEIGHT - 12.0,
        cy = TOP + ph / 2.0,
        xl = escape(x_label),
        yl = escape(y_label)
    );
    for (k, series) in series.iter().enumerate() {
        let c = COLOURS[k % COLOURS.len()];
        let mut path = String::new();
        for &(x, y) in series.points.iter().filter(|p| p.0.is_finite() && p.1.is_finite()) {
            let _ = write!(path, "{:.1},{:.1} ", sx(x), sy(y));
        }
        let ly = TOP + 10.0 + 20.0 * k as f64;
        let lx = LEFT + pw + 14.0;
        let _ = write!(
            s,
            "<polyline fill=\"none\" stroke=\"{c}\" stroke-width=\"1.8\" points=\"{path}\"/>\
             <line x1=\"{lx}\" y1=\"{ly}\" x2=\"{l2}\" y2=\"{ly}\" stroke=\"{c}\" stroke-width=\"2.5\"/>\
             <text x=\"{tx}\" y=\"{ty}\">{}</text>",
            escape(&series.label),
            l2 = lx + 22.0,
            tx = lx + 28.0,
            ty = ly + 4.0
        );
    }
    s.push_str("</svg>");
    s
}

/// Horizontal bars of `values` in \[0, 1\], one per label, top to bottom.
pub fn bars(title: &str, value_label: &str, rows: &[(String, f64)]) -> String {
    let (w, row) = (640.0, 30.0);
    let (left, right) = (180.0, 70.0);
    let h = TOP + row * rows.len() as f64 + 44.0;
    let pw = w - left - right;
    let mut s = String::new();
    let _ = write!(
        s,
        "<svg viewBox=\"0 0 {w} {h}\" width=\"{w}\" height=\"{h}\" role=\"img\" \
         aria-label=\"{t}\" font-family=\"sans-serif\" font-size=\"13\">\
         <text x=\"{cx}\" y=\"22\" text-anchor=\"middle\" font-size=\"16\">{t}</text>",
        t = escape(title),
        cx = left + pw / 2.0
    );
    for (k, (label, v)) in rows.iter().enumerate() {
        let y = TOP + row * k as f64;
        let bw = pw * v.clamp(0.0, 1.0);
        let _ = write!(
            s,
            "<text x=\"{tx}\" y=\"{ty}\" text-anchor=\"end\">{}</text>\
             <rect x=\"{left}\" y=\"{y}\" width=\"{pw}\" height=\"{bh}\" fill=\"#f0f0f0\"/>\
             <rect x=\"{left}\" y=\"{y}\" width=\"{bw:.1}\" height=\"{bh}\" fill=\"{c}\"/>\
             <text x=\"{vx}\" y=\"{ty}\">{}</text>",
            escape(label),
            sig(*v, 3),
            tx = left - 8.0,
            ty = y + 17.0,
            bh = row - 8.0,
            c = COLOURS[0],
            vx = left + pw + 8.0
        );
    }
    let _ = write!(
        s,
        "<text x=\"{cx}\" y=\"{by}\" text-anchor=\"middle\">{}</text></svg>",
        escape(value_label),
        cx = left + pw / 2.0,
        by = h - 12.0
    );
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside() {
        assert_eq!(ticks(0.0, 10.0), vec![0.0, 2.0, 4.0, 6.0, 8.0, 10.0]);
        assert_eq!(ticks(0.13, 0.61), vec![0.2, 0.3, 0.4, 0.5, 0.6]);
        assert_eq!(ticks(3.0, 3.0), vec![3.0]);
    }

    #[test]
    fn a_plot_has_one_polyline_per_series_and_its_labels() {
        let s = line_plot(
            "energy",
            "t [us]",
            "E [J]",
            &[
                Series { label: "kinetic".into(), points: vec![(0.0, 1.0), (1.0, 0.5)] },
                Series { label: "a < b".into(), points: vec![(0.0, 0.0), (1.0, 0.5)] },
            ],
        );
        assert_eq!(s.matches("<polyline").count(), 2);
        assert!(s.contains("t [us]") && s.contains("E [J]") && s.contains("a &lt; b"), "{s}");
    }
}
