//! `shatter report` (docs/report-and-frames.md): the page of a small run
//! and of a folder of runs, read back as text: every number of its tables
//! is the summary's, its pictures are inlined, nothing points at the
//! network. The same page in headless Chromium is `scripts/test-report`.

use std::path::{Path, PathBuf};

use serde_json::Value;
use shatter_host::impact::{ImpactConfig, ImpactStop, fcc_sphere, run};
use shatter_host::report::{self, REPORT_FILE};

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("report-page").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The value of attribute `name` in the tag text `tag`.
fn attr<'a>(tag: &'a str, name: &str) -> Option<&'a str> {
    let at = tag.find(&format!(" {name}=\""))? + name.len() + 3;
    tag[at..].split('"').next()
}

/// (data-key, data-value, data-run) of every table cell that carries them.
fn cells(html: &str) -> Vec<(String, String, Option<String>)> {
    html.split("<td ")
        .skip(1)
        .filter_map(|t| {
            let tag = format!(" {}", &t[..t.find('>')?]);
            Some((
                attr(&tag, "data-key")?.to_string(),
                attr(&tag, "data-value")?.to_string(),
                attr(&tag, "data-run").map(str::to_string),
            ))
        })
        .collect()
}

fn lookup<'a>(v: &'a Value, key: &str) -> &'a Value {
    key.split('.').fold(v, |v, part| match v {
        Value::Array(a) => &a[part.parse::<usize>().unwrap()],
        _ => &v[part],
    })
}

fn same(json: &Value, page: &str) -> bool {
    match json {
        Value::Null => page == "null",
        Value::String(s) => s == page,
        Value::Number(n) => page.parse::<f64>().ok() == n.as_f64(),
        _ => false,
    }
}

fn small_run(dir: &Path) -> Value {
    let config = ImpactConfig {
        velocity_m_s: 150.0,
        stop: ImpactStop { quiet_time_s: 5e-6, max_time_s: 10e-6, ..Default::default() },
        progress: false,
        threads: 2,
        out_dir: dir.to_path_buf(),
        ..Default::default()
    };
    run(config, &fcc_sphere(4.5e-3, 7)).unwrap();
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

#[test]
fn the_reports_numbers_are_the_summaries_and_its_pictures_are_inlined() {
    let root = tmp("sweep");
    let dir = root.join("v150-r0");
    let summary = small_run(&dir);

    let written = report::write(&dir).unwrap();
    assert_eq!(written, vec![dir.join(REPORT_FILE)]);
    let html = std::fs::read_to_string(&written[0]).unwrap();
    let found = cells(&html);
    assert!(found.len() > 30, "{} numbers on the page", found.len());
    for (key, value, _) in &found {
        assert!(same(lookup(&summary, key), value), "{key}: page {value}, summary {}", lookup(&summary, key));
    }
    for key in ["fragments", "largest_fragment_mass_fraction", "broken_beams", "energy.total_j", "damage.first_breaks"]
    {
        assert!(found.iter().any(|c| c.0 == key), "{key} missing");
    }
    let pngs = std::fs::read_dir(&dir)
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png"))
        .count();
    assert_eq!(html.matches("<img ").count(), pngs);
    assert_eq!(html.matches("src=\"data:image/png;base64,iVBORw0KGgo").count(), pngs, "every picture inlined as a PNG");
    assert!(!html.contains("http://") && !html.contains("https://"), "nothing from the network");
    assert!(html.contains("<polyline") && html.contains("Energy ledger over time"));
    for link in ["summary.json", "energy.csv", "fragments.csv", "broken_beams.csv"] {
        assert!(html.contains(&format!("href=\"{link}\"")), "no link to {link}");
    }

    // A folder of two runs: a page for each and one for the folder.
    let other = root.join("v150-r1");
    std::fs::create_dir_all(&other).unwrap();
    for f in std::fs::read_dir(&dir).unwrap() {
        let p = f.unwrap().path();
        std::fs::copy(&p, other.join(p.file_name().unwrap())).unwrap();
    }
    let written = report::write(&root).unwrap();
    assert_eq!(written.len(), 3, "{written:?}");
    let html = std::fs::read_to_string(root.join(REPORT_FILE)).unwrap();
    let found = cells(&html);
    assert_eq!(found.iter().filter(|c| c.2.as_deref() == Some("v150-r1")).count(), 9);
    for (key, value, _) in &found {
        assert!(same(lookup(&summary, key), value), "{key}: page {value}");
    }
    assert!(html.contains("href=\"v150-r1/report.html\""));
    assert!(html.contains("<h3>150 m/s (v150-r0)</h3>"), "the crack patterns of the velocity");

    let e = report::write(&root.join("nothing-here")).unwrap_err();
    assert!(e.contains("no such folder"), "{e}");
    let empty = tmp("empty");
    assert!(report::write(&empty).unwrap_err().contains("neither a run folder"));
}
