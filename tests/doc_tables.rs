//! The docs' tables of measured figures against the committed data they are printed from.
//!
//! Symptom this guards against: a table in docs/results.md (or any doc) that says what a run
//! gave once, while the run files beside it say something else. Every table between
//! `<!-- table: GENERATOR ARGS -->` and `<!-- /table -->` must equal what `scripts/run-table
//! GENERATOR ARGS` prints from the files under `docs/results/` today; `UPDATE_DOCS=1
//! scripts/run-table docs` rewrites them. The script is standard-library Python 3; where no
//! `python3` can be run the test says so and passes (`scripts/test` runs the same check).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `scripts/run-table docs [FILES]`, or None where Python cannot be run.
fn check_docs(files: &[&Path]) -> Option<Output> {
    let script = root().join("scripts/run-table");
    let mut cmd = Command::new("python3");
    cmd.arg(&script).arg("docs").args(files).env_remove("UPDATE_DOCS");
    match cmd.output() {
        Ok(out) => Some(out),
        Err(e) => {
            eprintln!("SKIP: cannot run python3 ({e}); the doc tables were not checked");
            None
        }
    }
}

fn text(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned() + &String::from_utf8_lossy(&out.stderr)
}

#[test]
fn every_generated_doc_table_matches_its_data() {
    let Some(out) = check_docs(&[]) else { return };
    assert!(
        out.status.success(),
        "a doc table differs from what its generator prints (UPDATE_DOCS=1 scripts/run-table docs \
         rewrites them):\n{}",
        text(&out)
    );
    assert!(text(&out).contains("generated tables match"), "{}", text(&out));
}

#[test]
fn a_changed_figure_in_a_doc_table_is_caught() {
    let results = std::fs::read_to_string(root().join("docs/results.md")).unwrap();
    let start = results.find("<!-- table: sweep ").expect("results.md has a generated sweep table");
    let table = &results[start..];
    // The first data row's velocity cell, e.g. "| 70 |": change the fragment count after it.
    let row = table.find("\n| ").and_then(|h| table[h + 1..].find("\n| ").map(|r| h + 1 + r + 1));
    let row = start + row.expect("the sweep table has a data row");
    let end = row + results[row..].find('\n').unwrap();
    let mut cells: Vec<String> = results[row..end].split(" | ").map(str::to_owned).collect();
    cells[2] = format!("{}0", cells[2]);
    let broken = format!("{}{}{}", &results[..row], cells.join(" | "), &results[end..]);

    let dir = std::env::temp_dir().join(format!("shatter-doc-tables-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("results.md");
    std::fs::write(&file, broken).unwrap();
    let out = check_docs(&[&file]);
    std::fs::remove_dir_all(&dir).ok();
    let Some(out) = out else { return };
    assert!(!out.status.success(), "the check passed a changed figure:\n{}", text(&out));
    assert!(text(&out).contains("differs from its generator"), "{}", text(&out));
}
