//! `shatter <cmd> --help` is plain text for every subcommand: clap prints
//! doc comments verbatim, so rustdoc syntax (intra-doc links, escaped
//! brackets) and citations of documents a user does not have would show.

use std::process::Command;

fn help(path: &[String]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_shatter")).args(path).arg("--help").output().expect("the binary runs");
    assert!(out.status.success(), "shatter {} --help failed: {}", path.join(" "), String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).expect("help is UTF-8")
}

/// The subcommand names listed under "Commands:" (without `help`).
fn subcommands(text: &str) -> Vec<String> {
    text.lines()
        .skip_while(|l| l.trim() != "Commands:")
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next())
        .filter(|&name| name != "help")
        .map(str::to_owned)
        .collect()
}

/// What must not appear in a help text, and why.
const FORBIDDEN: [(&str, &str); 6] = [
    ("[`", "an intra-doc link"),
    ("`]", "an intra-doc link"),
    ("\\[", "a rustdoc-escaped bracket"),
    ("\\]", "a rustdoc-escaped bracket"),
    (concat!("MODEL", ".md"), "a document outside the repository"),
    ("§", "a section number of a document outside the repository"),
];

#[test]
fn every_help_is_plain_text() {
    let mut todo = vec![Vec::<String>::new()];
    let mut seen = Vec::new();
    while let Some(path) = todo.pop() {
        let text = help(&path);
        for (bad, what) in FORBIDDEN {
            if let Some(line) = text.lines().find(|l| l.contains(bad)) {
                panic!("`shatter {} --help` shows {what} ({bad}): {line}", path.join(" "));
            }
        }
        for sub in subcommands(&text) {
            let mut p = path.clone();
            p.push(sub);
            todo.push(p);
        }
        seen.push(path.join(" "));
    }
    // The walk must have reached every subcommand, nested ones included.
    for cmd in [
        "impact",
        "sweep",
        "sweep status",
        "sweep slurm",
        "sweep run-task",
        "analyze",
        "specimen",
        "calibrate",
        "bench",
    ] {
        assert!(seen.iter().any(|s| s == cmd), "`shatter {cmd} --help` was not checked; checked: {seen:?}");
    }
}

#[test]
fn the_scan_finds_a_link() {
    // The check must be able to fail: a line as rustdoc would write it.
    let text = "  --preset <PRESET>  the small one ([`SpecimenParams::small`])";
    assert!(FORBIDDEN.iter().any(|(bad, _)| text.contains(bad)));
    assert_eq!(subcommands("Commands:\n  impact  Drop\n  help  Print\n\nOptions:\n"), ["impact"]);
}
