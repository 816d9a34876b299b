//! `shatter report DIR`: one self-contained HTML page per run folder and
//! per sweep folder (`report.html`), that opens in any browser without a
//! network: the pictures are inlined as base64 data URIs, the plots are
//! inline SVG, there is no script.
//!
//! * A run (`summary.json` in the folder, as `shatter impact` writes it):
//!   the summary table, the final energy balance, the energy ledger over
//!   time (from `energy.csv`), the damage profile, every picture and links
//!   to the data files.
//! * A sweep (run folders with a `summary.json` each, as `shatter sweep`
//!   writes them, or `runs/*-summary.json` as the committed results keep
//!   them): the per-velocity table of `analysis.json` (`shatter analyze`),
//!   a table of the runs, the analysis plots, the crack patterns and cuts
//!   per velocity, and links; each run folder gets its own report too.
//!
//! Every number of a table carries its source in the page:
//! `data-key` (the field of `summary.json`) and `data-value` (its JSON
//! text), which the browser test (`scripts/test-report`) checks against the
//! file. See docs/report-and-frames.md.

pub mod svg;

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use base64::Engine as _;
use serde_json::Value;

/// The report's file name in its folder.
pub const REPORT_FILE: &str = "report.html";

/// HTML text of `s` (`&`, `<`, `>`, `"` escaped).
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

/// `v` with `digits` significant digits, trailing zeros dropped; very large
/// or small magnitudes in exponent form.
pub fn sig(v: f64, digits: usize) -> String {
    let a = v.abs();
    if a == 0.0 || !a.is_finite() {
        return format!("{v}");
    }
    if !(1e-3..1e6).contains(&a) {
        let t = format!("{v:.*e}", digits.saturating_sub(1));
        let (m, e) = t.split_once('e').unwrap_or((&t, "0"));
        let m = if m.contains('.') { m.trim_end_matches('0').trim_end_matches('.') } else { m };
        return format!("{m}e{e}");
    }
    let decimals = (digits as i32 - 1 - a.log10().floor() as i32).max(0) as usize;
    let t = format!("{v:.decimals$}");
    if t.contains('.') { t.trim_end_matches('0').trim_end_matches('.').to_string() } else { t }
}

/// One row of a summary table: the field of `summary.json`, its label, the
/// factor from SI to the unit shown, and that unit.
struct Row {
    key: &'static str,
    label: &'static str,
    scale: f64,
    unit: &'static str,
}

const fn row(key: &'static str, label: &'static str, scale: f64, unit: &'static str) -> Row {
    Row { key, label, scale, unit }
}

/// The run summary's rows, in the order shown.
const SUMMARY_ROWS: [Row; 22] = [
    row("velocity_m_s", "impact velocity", 1.0, "m/s"),
    row("specimen_diameter_m", "specimen diameter", 1e3, "mm"),
    row("total_mass_kg", "specimen mass", 1e3, "g"),
    row("particles", "particles", 1.0, ""),
    row("beams", "beams at the start", 1.0, ""),
    row("seed", "seed", 1.0, ""),
    row("dt_s", "time step", 1e9, "ns"),
    row("steps", "steps", 1.0, ""),
    row("simulated_time_s", "simulated time", 1e6, "us"),
    row("stop_rule", "stopping rule", 1.0, ""),
    row("stop_reason", "stopped because", 1.0, ""),
    row("contact_time_s", "contact time", 1e6, "us"),
    row("released_s", "released from the plate at", 1e6, "us"),
    row("peak_plate_force_n", "peak plate force", 1.0, "N"),
    row("last_break_s", "last beam break", 1e6, "us"),
    row("broken_beams", "broken beams", 1.0, ""),
    row("fragments", "fragments", 1.0, ""),
    row("largest_fragment_mass_fraction", "largest fragment M_max / M_tot", 1.0, ""),
    row("second_largest_fragment_mass_fraction", "second largest M_2nd / M_tot", 1.0, ""),
    row("mean_fragment_mass_m2_m1", "M_2 / M_1 (largest excluded)", 1.0, ""),
    row("threads", "worker threads", 1.0, ""),
    row("wall_seconds", "wall time", 1.0, "s"),
];

/// The damage profile's scalar rows (`summary.json`, `damage`).
const DAMAGE_ROWS: [Row; 5] = [
    row("first_breaks", "first breaks (earliest 5 % of all)", 1.0, ""),
    row("first_breaks_until_s", "the first breaks happened by", 1e6, "us"),
    row("first_breaks_median_height", "their median height over D", 1.0, ""),
    row("first_breaks_median_radius", "their median distance from the axis over D", 1.0, ""),
    row("first_breaks_bending_share", "their share broken by bending alone", 1.0, ""),
];

/// What a picture shows, by file stem.
fn caption(stem: &str) -> String {
    let known = [
        ("crack_pattern", "Crack pattern: each particle at its initial position, coloured by the fragment it ends in"),
        ("meridional_cut", "Meridional cut: the broken beams of the vertical slab through the axis, by failure time"),
        ("cut_sequence", "The meridional cut at four instants (as in W08 Fig. 3)"),
        ("broken_beams", "Broken beams at their initial midpoints, by failure time"),
        ("largest_masses", "M_max, M_2nd and M_2/M_1 against the impact velocity"),
        ("fragment_classes", "Where the mass goes, and the large fragments, against the impact velocity"),
        ("mass_distributions", "F(m) of every velocity with its power-law fit"),
        ("mass_distribution_", "F(m) with the fitted exponent"),
        ("size_distribution_", "Q3(s) with its Weibull fits"),
        ("angular_", "g(theta) of broken-beam azimuth pairs"),
    ];
    let base = stem.rsplit_once('-').map_or(stem, |(_, b)| b);
    known
        .iter()
        .find(|(k, _)| if k.ends_with('_') { base.starts_with(k) } else { base == *k })
        .map_or_else(|| stem.replace('_', " "), |(_, c)| (*c).to_string())
}

/// A figure with `path` inlined as a PNG data URI.
fn figure(path: &Path, title: &str) -> Result<String, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{}: {e}", path.display()))?;
    let name = path.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
    Ok(format!(
        "<figure><img alt=\"{a}\" src=\"data:image/png;base64,{}\"><figcaption><b>{n}</b>: {a}</figcaption></figure>\n",
        base64::engine::general_purpose::STANDARD.encode(bytes),
        a = escape(title),
        n = escape(&name),
    ))
}

/// The PNG files of `dir`, in the order of `first` (file stems), then by name.
fn pictures(dir: &Path, first: &[&str]) -> Vec<PathBuf> {
    let mut found: Vec<PathBuf> = list(dir).into_iter().filter(|p| p.extension().is_some_and(|e| e == "png")).collect();
    let rank = |p: &PathBuf| {
        let stem = p.file_stem().map_or(String::new(), |s| s.to_string_lossy().into_owned());
        (first.iter().position(|f| *f == stem).unwrap_or(first.len()), stem)
    };
    found.sort_by_key(rank);
    found
}

/// The files of `dir`, by name (none if it cannot be read).
fn list(dir: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|r| r.filter_map(|e| e.ok()).map(|e| e.path()).filter(|p| p.is_file()).collect())
        .unwrap_or_default();
    v.sort();
    v
}

fn read_json(path: &Path) -> Result<Value, String> {
    let text = std::fs::read_to_string(path).map_err(|e| format!("{}: {e}", path.display()))?;
    serde_json::from_str(&text).map_err(|e| format!("{}: {e}", path.display()))
}

/// A value of a table cell: its text in the unit shown, and the JSON text
/// it came from.
fn cell(v: Option<&Value>, scale: f64) -> (String, String) {
    match v {
        None => ("-".into(), "missing".into()),
        Some(Value::Null) => ("-".into(), "null".into()),
        Some(Value::Number(n)) => {
            let x = n.as_f64().unwrap_or(f64::NAN);
            let shown = if n.is_f64() || scale != 1.0 { sig(x * scale, 4) } else { n.to_string() };
            (shown, n.to_string())
        }
        Some(Value::String(s)) => (s.clone(), s.clone()),
        Some(other) => (other.to_string(), other.to_string()),
    }
}

/// A table of `rows` from `object` (`scope` names the object in `data-key`,
/// e.g. `damage.` for a nested one).
fn table(object: &Value, rows: &[Row], scope: &str) -> String {
    let mut s = String::from("<table class=\"summary\"><tr><th>quantity</th><th>value</th><th>unit</th></tr>\n");
    for r in rows {
        let (shown, raw) = cell(object.get(r.key), r.scale);
        let _ = writeln!(
            s,
            "<tr><th>{}</th><td data-key=\"{scope}{}\" data-value=\"{}\" data-scale=\"{}\">{}</td><td>{}</td></tr>",
            escape(r.label),
            r.key,
            escape(&raw),
            r.scale,
            escape(&shown),
            escape(r.unit)
        );
    }
    s.push_str("</table>\n");
    s
}

/// The energy series of `energy.csv`: the time \[us\] and each energy
/// column \[J\] that is not zero throughout.
fn energy_plot(path: &Path) -> Result<Option<String>, String> {
    let Ok(text) = std::fs::read_to_string(path) else { return Ok(None) };
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let time =
        header.iter().position(|h| *h == "time_s").ok_or_else(|| format!("{}: no time_s column", path.display()))?;
    let columns: Vec<usize> = (0..header.len()).filter(|&k| header[k].ends_with("_j")).collect();
    let rows: Vec<Vec<f64>> = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(|x| x.parse().unwrap_or(f64::NAN)).collect())
        .collect();
    // At most about 1,500 points per series.
    let every = rows.len().div_ceil(1500).max(1);
    let series: Vec<svg::Series> = columns
        .iter()
        .filter(|&&k| rows.iter().any(|r| r.get(k).is_some_and(|v| *v != 0.0)))
        .map(|&k| svg::Series {
            label: header[k].trim_end_matches("_j").replace('_', " "),
            points: rows
                .iter()
                .enumerate()
                .filter(|(i, _)| i % every == 0 || *i + 1 == rows.len())
                .filter_map(|(_, r)| Some((r.get(time)? * 1e6, *r.get(k)?)))
                .collect(),
        })
        .collect();
    if series.is_empty() {
        return Ok(None);
    }
    Ok(Some(svg::line_plot("Energy ledger over time (energy.csv)", "time [us]", "energy [J]", &series)))
}

/// The damage profile of a run's summary: its scalars and the beams kept
/// and the bending share per fifth of the height.
fn damage(summary: &Value) -> String {
    let Some(d) = summary.get("damage") else { return "<p>No damage profile in summary.json.</p>\n".into() };
    let mut s = table(d, &DAMAGE_ROWS, "damage.");
    let layer = |key: &str| -> Vec<f64> {
        d.get(key).and_then(Value::as_array).map(|a| a.iter().filter_map(Value::as_f64).collect()).unwrap_or_default()
    };
    let (kept, bending) = (layer("kept_fraction_by_layer"), layer("bending_share_by_layer"));
    let n = kept.len();
    let name = |k: usize| {
        if k + 1 == n {
            format!("top fifth ({})", k + 1)
        } else if k == 0 {
            "bottom fifth (1)".into()
        } else {
            format!("fifth {}", k + 1)
        }
    };
    // Top row first, as the specimen stands.
    let rows: Vec<(String, f64)> = (0..n).rev().map(|k| (name(k), kept[k])).collect();
    if !rows.is_empty() {
        s.push_str(&svg::bars("Beams kept per fifth of the height", "fraction of the beams intact at the end", &rows));
        s.push_str("<table class=\"summary\"><tr><th>layer (from the bottom)</th><th>beams kept</th><th>breaks by bending alone</th></tr>\n");
        for (k, kept) in kept.iter().enumerate() {
            let bend = match bending.get(k) {
                Some(b) => format!(
                    "<td data-key=\"damage.bending_share_by_layer.{k}\" data-value=\"{b}\" data-scale=\"1\">{}</td>",
                    sig(*b, 4)
                ),
                None => "<td>-</td>".into(),
            };
            let _ = writeln!(
                s,
                "<tr><th>{}</th><td data-key=\"damage.kept_fraction_by_layer.{k}\" data-value=\"{kept}\" \
                 data-scale=\"1\">{}</td>{bend}</tr>",
                k + 1,
                sig(*kept, 4),
            );
        }
        s.push_str("</table>\n");
    }
    s
}

/// The final energy balance of a run's summary (`energy`), every term.
fn energy_table(summary: &Value) -> String {
    let Some(Value::Object(e)) = summary.get("energy") else { return String::new() };
    let mut s = String::from("<table class=\"summary\"><tr><th>term</th><th>value</th><th>unit</th></tr>\n");
    for (k, v) in e {
        let (shown, raw) = cell(Some(v), 1.0);
        let _ = writeln!(
            s,
            "<tr><th>{}</th><td data-key=\"energy.{k}\" data-value=\"{}\" data-scale=\"1\">{}</td><td>J</td></tr>",
            escape(k.trim_end_matches("_j")).replace('_', " "),
            escape(&raw),
            escape(&shown)
        );
    }
    s.push_str("</table>\n");
    s
}

/// Links to the data files of `dir` (and of its `frames/` series).
fn links(dir: &Path) -> String {
    let mut s = String::from("<ul class=\"files\">\n");
    let mut any = false;
    let data = |p: &PathBuf| p.extension().is_some_and(|e| e == "csv" || e == "json" || e == "pvd" || e == "xyz");
    for (prefix, folder) in [("", dir.to_path_buf()), ("frames/", dir.join("frames"))] {
        for p in list(&folder).iter().filter(|p| data(p)) {
            let name = p.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
            let size = std::fs::metadata(p).map_or(0, |m| m.len());
            let _ = writeln!(s, "<li><a href=\"{prefix}{n}\">{prefix}{n}</a> ({size} bytes)</li>", n = escape(&name));
            any = true;
        }
    }
    s.push_str("</ul>\n");
    if any { s } else { "<p>No data files.</p>\n".into() }
}

const STYLE: &str = "body{font-family:sans-serif;max-width:1500px;margin:1.5em auto;padding:0 1em;color:#222}\
h1{font-size:1.5em}h2{margin-top:1.6em;border-bottom:1px solid #ccc}\
table.summary{border-collapse:collapse;margin:.5em 0}table.summary th,table.summary td{border:1px solid #ccc;\
padding:.2em .6em;text-align:left}table.summary td{text-align:right;font-variant-numeric:tabular-nums}\
figure{margin:1em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{font-size:.9em;color:#444}\
.grid{display:grid;grid-template-columns:repeat(auto-fill,minmax(640px,1fr));gap:1em}";

fn page(title: &str, body: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{t}</title><style>{STYLE}</style></head>\n\
         <body>\n<h1>{t}</h1>\n{body}<p><small>Written by shatter report {v}. Units as in the tables; \
         docs/report-and-frames.md says what each part shows.</small></p>\n</body></html>\n",
        t = escape(title),
        v = env!("CARGO_PKG_VERSION"),
    )
}

/// The report page of the run folder `dir`.
pub fn run_page(dir: &Path) -> Result<String, String> {
    let summary = read_json(&dir.join("summary.json"))?;
    let mut b = String::new();
    b.push_str("<h2 id=\"summary\">Summary</h2>\n");
    b.push_str(&table(&summary, &SUMMARY_ROWS, ""));
    b.push_str("<h2 id=\"energy\">Energy</h2>\n<p>The final balance (summary.json) and the ledger over time.</p>\n");
    b.push_str(&energy_table(&summary));
    if let Some(svg) = energy_plot(&dir.join("energy.csv"))? {
        b.push_str(&svg);
    }
    b.push_str("\n<h2 id=\"damage\">Damage profile</h2>\n");
    b.push_str(&damage(&summary));
    b.push_str("<h2 id=\"pictures\">Pictures</h2>\n");
    let pics = pictures(dir, &["crack_pattern", "meridional_cut", "cut_sequence", "broken_beams"]);
    if pics.is_empty() {
        b.push_str("<p>No pictures (the run had --no-pictures).</p>\n");
    }
    for p in pics {
        let stem = p.file_stem().map_or(String::new(), |s| s.to_string_lossy().into_owned());
        b.push_str(&figure(&p, &caption(&stem))?);
    }
    b.push_str("<h2 id=\"files\">Data files</h2>\n");
    b.push_str(&links(dir));
    let name = dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
    Ok(page(&format!("Impact report: {name}"), &b))
}

/// One run of a sweep: its name, its summary and its folder (`None` for a
/// summary file kept on its own).
struct SweepRun {
    name: String,
    summary: Value,
    folder: Option<PathBuf>,
}

/// The runs of the sweep folder `dir`: run folders with a summary, else
/// `*-summary.json` files in `dir` or `dir/runs`.
fn sweep_runs(dir: &Path) -> Result<Vec<SweepRun>, String> {
    let mut runs = Vec::new();
    let mut folders: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|e| format!("{}: {e}", dir.display()))?
        .filter_map(|e| e.ok())
        .map(|e| e.path())
        .filter(|p| p.join("summary.json").is_file())
        .collect();
    folders.sort();
    for f in folders {
        let name = f.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
        runs.push(SweepRun { name, summary: read_json(&f.join("summary.json"))?, folder: Some(f) });
    }
    if runs.is_empty() {
        for folder in [dir.to_path_buf(), dir.join("runs")] {
            for p in list(&folder) {
                let file = p.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned());
                if let Some(name) = file.strip_suffix("-summary.json") {
                    runs.push(SweepRun { name: name.to_string(), summary: read_json(&p)?, folder: None });
                }
            }
        }
    }
    // By velocity (names sort v90 after v160), then by name.
    let speed = |r: &SweepRun| r.summary.get("velocity_m_s").and_then(Value::as_f64).unwrap_or(f64::NAN);
    runs.sort_by(|a, b| speed(a).total_cmp(&speed(b)).then_with(|| a.name.cmp(&b.name)));
    Ok(runs)
}

/// The per-velocity table of `analysis.json`.
fn analysis_table(a: &Value) -> String {
    let empty = Vec::new();
    let largest = a.get("largest_masses").and_then(Value::as_array).unwrap_or(&empty);
    let velocities = a.get("velocities").and_then(Value::as_array).unwrap_or(&empty);
    let mut s = String::from(
        "<table class=\"summary\"><tr><th>v [m/s]</th><th>runs</th><th>fragments</th><th>M_max / M_tot</th>\
         <th>M_2nd / M_tot</th><th>M_2 / M_1</th><th>tau (LS)</th><th>tau (MLE)</th><th>Weibull s_c</th><th>k_s</th></tr>\n",
    );
    let ms = |v: Option<&Value>| -> String {
        let mean = v.and_then(|m| m.get("mean")).and_then(Value::as_f64);
        let sd = v.and_then(|m| m.get("std_dev")).and_then(Value::as_f64);
        match (mean, sd) {
            (Some(m), Some(s)) => format!("{} &plusmn; {}", sig(m, 4), sig(s, 2)),
            (Some(m), None) => sig(m, 4),
            _ => "-".into(),
        }
    };
    let num = |v: Option<&Value>| v.and_then(Value::as_f64).map_or("-".into(), |x| sig(x, 4));
    for (k, l) in largest.iter().enumerate() {
        let va = velocities.get(k);
        let pl = va.and_then(|v| v.get("power_law"));
        let wb = va.and_then(|v| v.get("size_weibull_mle"));
        let _ = writeln!(
            s,
            "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            num(l.get("velocity_m_s")),
            num(l.get("realizations")),
            ms(l.get("fragments")),
            ms(l.get("largest_mass_fraction")),
            ms(l.get("second_largest_mass_fraction")),
            ms(l.get("mean_fragment_mass_m2_m1")),
            num(pl.and_then(|p| p.get("tau_least_squares"))),
            num(pl.and_then(|p| p.get("tau_mle"))),
            num(wb.and_then(|w| w.get("scale_s_c"))),
            num(wb.and_then(|w| w.get("shape_k_s"))),
        );
    }
    s.push_str("</table>\n");
    s
}

/// The runs of a sweep, one row each.
fn runs_table(runs: &[SweepRun]) -> String {
    const COLUMNS: [Row; 9] = [
        row("velocity_m_s", "v [m/s]", 1.0, ""),
        row("seed", "seed", 1.0, ""),
        row("particles", "particles", 1.0, ""),
        row("broken_beams", "broken beams", 1.0, ""),
        row("fragments", "fragments", 1.0, ""),
        row("largest_fragment_mass_fraction", "M_max / M_tot", 1.0, ""),
        row("second_largest_fragment_mass_fraction", "M_2nd / M_tot", 1.0, ""),
        row("mean_fragment_mass_m2_m1", "M_2 / M_1", 1.0, ""),
        row("simulated_time_s", "simulated [us]", 1e6, ""),
    ];
    let mut s = String::from("<table class=\"summary\"><tr><th>run</th>");
    for c in &COLUMNS {
        let _ = write!(s, "<th>{}</th>", escape(c.label));
    }
    s.push_str("<th>stopped because</th></tr>\n");
    for r in runs {
        let name = match &r.folder {
            Some(_) => format!("<a href=\"{n}/{REPORT_FILE}\">{n}</a>", n = escape(&r.name)),
            None => escape(&r.name),
        };
        let _ = write!(s, "<tr><th>{name}</th>");
        for c in &COLUMNS {
            let (shown, raw) = cell(r.summary.get(c.key), c.scale);
            let _ = write!(
                s,
                "<td data-run=\"{}\" data-key=\"{}\" data-value=\"{}\" data-scale=\"{}\">{}</td>",
                escape(&r.name),
                c.key,
                escape(&raw),
                c.scale,
                escape(&shown)
            );
        }
        let (reason, _) = cell(r.summary.get("stop_reason"), 1.0);
        let _ = writeln!(s, "<td>{}</td></tr>", escape(&reason));
    }
    s.push_str("</table>\n");
    s
}

/// The crack patterns and cuts of a sweep, per velocity: the pictures of
/// the first run of each velocity (or, for summary files kept on their own,
/// the pictures beside them).
fn sweep_pictures(dir: &Path, runs: &[SweepRun]) -> Result<String, String> {
    let mut s = String::new();
    let mut seen = Vec::new();
    for r in runs {
        let Some(folder) = &r.folder else { continue };
        let v = r.summary.get("velocity_m_s").and_then(Value::as_f64).unwrap_or(f64::NAN);
        if seen.contains(&v.to_bits()) {
            continue;
        }
        seen.push(v.to_bits());
        let _ = writeln!(s, "<h3>{} m/s ({})</h3>\n<div class=\"grid\">", sig(v, 4), escape(&r.name));
        for stem in ["crack_pattern", "cut_sequence", "meridional_cut"] {
            let p = folder.join(format!("{stem}.png"));
            if p.is_file() {
                s.push_str(&figure(&p, &caption(stem))?);
            }
        }
        s.push_str("</div>\n");
    }
    if runs.iter().all(|r| r.folder.is_none()) {
        for folder in [dir.to_path_buf(), dir.join("runs")] {
            let pics: Vec<PathBuf> = pictures(&folder, &[])
                .into_iter()
                .filter(|p| p.file_name().is_some_and(|n| n.to_string_lossy().contains('-')))
                .collect();
            if pics.is_empty() {
                continue;
            }
            s.push_str("<div class=\"grid\">\n");
            for p in pics {
                let stem = p.file_stem().map_or(String::new(), |s| s.to_string_lossy().into_owned());
                s.push_str(&figure(&p, &caption(&stem))?);
            }
            s.push_str("</div>\n");
        }
    }
    if s.is_empty() {
        s.push_str("<p>No run pictures (the runs had no pictures).</p>\n");
    }
    Ok(s)
}

/// The report page of the sweep folder `dir` with its `runs`.
fn sweep_page(dir: &Path, runs: &[SweepRun]) -> Result<String, String> {
    let mut b = String::new();
    let _ = writeln!(b, "<p>{} runs.</p>", runs.len());
    b.push_str("<h2 id=\"velocities\">Per velocity (analysis.json)</h2>\n");
    match read_json(&dir.join("analysis.json")) {
        Ok(a) => {
            b.push_str("<p>Mean &plusmn; standard deviation over the realizations.</p>\n");
            b.push_str(&analysis_table(&a));
        }
        Err(_) => b.push_str(
            "<p>No analysis.json: run <code>shatter analyze DIR</code> first for these tables and plots.</p>\n",
        ),
    }
    b.push_str("<h2 id=\"runs\">Runs</h2>\n");
    b.push_str(&runs_table(runs));
    b.push_str("<h2 id=\"analysis\">Analysis plots</h2>\n<div class=\"grid\">\n");
    let order = ["largest_masses", "fragment_classes", "mass_distributions"];
    for p in pictures(dir, &order) {
        let stem = p.file_stem().map_or(String::new(), |s| s.to_string_lossy().into_owned());
        b.push_str(&figure(&p, &caption(&stem))?);
    }
    b.push_str("</div>\n<h2 id=\"patterns\">Crack patterns and cuts per velocity</h2>\n");
    b.push_str(&sweep_pictures(dir, runs)?);
    b.push_str("<h2 id=\"files\">Data files</h2>\n");
    b.push_str(&links(dir));
    let name = dir.file_name().map_or_else(|| dir.display().to_string(), |n| n.to_string_lossy().into_owned());
    Ok(page(&format!("Sweep report: {name}"), &b))
}

/// Writes `report.html` into `dir`, a run folder or a sweep folder (and,
/// for a sweep, into each of its run folders); returns the files written.
pub fn write(dir: &Path) -> Result<Vec<PathBuf>, String> {
    let save = |folder: &Path, html: String| -> Result<PathBuf, String> {
        let path = folder.join(REPORT_FILE);
        crate::files::write_atomic(&path, html.as_bytes()).map_err(|e| format!("{}: {e}", path.display()))?;
        Ok(path)
    };
    if !dir.is_dir() {
        return Err(format!("{}: no such folder", dir.display()));
    }
    if dir.join("summary.json").is_file() {
        return Ok(vec![save(dir, run_page(dir)?)?]);
    }
    let runs = sweep_runs(dir)?;
    if runs.is_empty() {
        return Err(format!(
            "{}: neither a run folder (summary.json) nor a sweep folder (run folders with summary.json, or runs/*-summary.json)",
            dir.display()
        ));
    }
    let mut written = Vec::new();
    for r in &runs {
        if let Some(folder) = &r.folder {
            written.push(save(folder, run_page(folder)?)?);
        }
    }
    written.push(save(dir, sweep_page(dir, &runs)?)?);
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(sig(0.123456, 4), "0.1235");
        assert_eq!(sig(120.0, 4), "120");
        assert_eq!(sig(2.5e-5, 4), "2.5e-5");
        assert_eq!(sig(12345678.0, 4), "1.235e7");
        assert_eq!(sig(0.0, 4), "0");
    }

    #[test]
    fn a_cell_keeps_the_json_text_beside_the_shown_value() {
        let v: Value = serde_json::from_str(r#"{"t": 1.25e-5, "n": 42, "r": null, "s": "settled"}"#).unwrap();
        let (shown, raw) = cell(v.get("t"), 1e6);
        assert_eq!((shown.as_str(), raw.parse::<f64>().unwrap()), ("12.5", 1.25e-5));
        assert_eq!(cell(v.get("n"), 1.0), ("42".into(), "42".into()));
        assert_eq!(cell(v.get("r"), 1.0), ("-".into(), "null".into()));
        assert_eq!(cell(v.get("s"), 1.0), ("settled".into(), "settled".into()));
        assert_eq!(cell(v.get("x"), 1.0).1, "missing");
    }

    #[test]
    fn text_is_escaped() {
        assert_eq!(escape("a<b & \"c\">"), "a&lt;b &amp; &quot;c&quot;&gt;");
    }
}
