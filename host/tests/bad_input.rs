//! The corpus of bad command lines and files in `tests/bad_input/` (its
//! README describes a case) against the `shatter` binary: each case exits
//! non-zero within the time limit, does not panic, says what is wrong in
//! one line on stderr containing the expected text, and leaves the
//! finished run folder beside it (`{tmp}/done`) byte-identical.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// A case that takes longer has started real work instead of refusing its
/// input.
const LIMIT: Duration = Duration::from_secs(20);

struct Case {
    name: String,
    setup: Vec<String>,
    files: Vec<(String, String)>,
    args: String,
    expect: String,
}

fn corpus() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/bad_input")
}

fn parse(name: &str, text: &str) -> Result<Case, String> {
    let mut case =
        Case { name: name.to_owned(), setup: vec![], files: vec![], args: String::new(), expect: String::new() };
    for line in text.lines().map(str::trim).filter(|l| !l.is_empty() && !l.starts_with('#')) {
        let (key, value) = line.split_once(':').ok_or_else(|| format!("{name}: no `key:` in `{line}`"))?;
        let value = value.trim();
        match key {
            "args" => case.args = value.to_owned(),
            "expect" => case.expect = value.to_owned(),
            "setup" => case.setup.push(value.to_owned()),
            "file" => {
                let (path, content) = value.split_once(' ').unwrap_or((value, ""));
                case.files.push((path.to_owned(), content.to_owned()));
            }
            _ => return Err(format!("{name}: unknown key `{key}`")),
        }
    }
    if case.args.is_empty() || case.expect.is_empty() {
        return Err(format!("{name}: a case needs `args:` and `expect:`"));
    }
    Ok(case)
}

fn cases() -> Vec<Case> {
    let mut paths: Vec<PathBuf> = std::fs::read_dir(corpus())
        .expect("tests/bad_input exists")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|e| e == "case"))
        .collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let name = p.file_stem().expect("a name").to_string_lossy().into_owned();
            parse(&name, &std::fs::read_to_string(p).expect("readable")).unwrap_or_else(|e| panic!("{e}"))
        })
        .collect()
}

/// The tiny specimen every case may name as `{specimen}` (a 3 mm sphere,
/// about 100 particles) and a finished run of it, both made once per test
/// binary under `root`.
struct Fixtures {
    specimen: PathBuf,
    finished: PathBuf,
}

fn fixtures(root: &Path) -> Fixtures {
    let specimen = root.join("tiny.shs");
    let finished = root.join("finished");
    let none = Fixtures { specimen: PathBuf::new(), finished: PathBuf::new() };
    std::fs::create_dir_all(root).expect("scratch folder");
    if !specimen.is_file() {
        let made = format!("specimen --diameter 3mm --out {}", specimen.display());
        let (code, err) = shatter(&made, root, &none);
        assert_eq!(code, Some(0), "the tiny specimen: {err}");
    }
    let _ = std::fs::remove_dir_all(&finished);
    let run =
        format!("impact --specimen {} --max-time 2us --no-pictures --out {}", specimen.display(), finished.display());
    let (code, err) = shatter(&run, root, &none);
    assert_eq!(code, Some(0), "the finished run: {err}");
    assert!(finished.join("summary.json").is_file(), "the finished run has its summary");
    Fixtures { specimen, finished }
}

/// Every file under `dir` with its bytes, by path relative to `dir`.
fn contents(dir: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).expect("readable folder") {
            let path = e.expect("entry").path();
            if path.is_dir() {
                stack.push(path);
            } else {
                let bytes = std::fs::read(&path).expect("readable file");
                out.push((path.strip_prefix(dir).expect("inside").to_path_buf(), bytes));
            }
        }
    }
    out.sort();
    out
}

fn copy_folder(from: &Path, to: &Path) {
    for (rel, bytes) in contents(from) {
        let p = to.join(rel);
        std::fs::create_dir_all(p.parent().expect("a folder")).expect("folder");
        std::fs::write(p, bytes).expect("copy");
    }
}

/// Runs `shatter ARGS` in `tmp` with the time limit: (exit code, stderr);
/// `None` as the code when it was killed.
fn shatter(args: &str, tmp: &Path, fx: &Fixtures) -> (Option<i32>, String) {
    let args: Vec<String> = args
        .replace("{tmp}", &tmp.display().to_string())
        .replace("{specimen}", &fx.specimen.display().to_string())
        .split_whitespace()
        .map(String::from)
        .collect();
    let mut child = Command::new(env!("CARGO_BIN_EXE_shatter"))
        .args(&args)
        .current_dir(tmp)
        .env("SHATTER_CACHE_DIR", tmp.join(".cache"))
        .env("CI", "true")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .expect("the binary runs");
    let start = Instant::now();
    let code = loop {
        if let Some(status) = child.try_wait().expect("wait") {
            break status.code();
        }
        if start.elapsed() > LIMIT {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(10));
    };
    let mut err = String::new();
    if let Some(mut s) = child.stderr.take() {
        use std::io::Read;
        let _ = s.read_to_string(&mut err);
    }
    (code, err)
}

/// What is wrong with the outcome of `case`, if anything.
fn judge(case: &Case, code: Option<i32>, stderr: &str, tmp: &Path) -> Option<String> {
    let expect = case.expect.replace("{tmp}", &tmp.display().to_string());
    let lines: Vec<&str> = stderr.lines().filter(|l| !l.trim().is_empty()).collect();
    match code {
        None => Some(format!("still running after {LIMIT:?}: the input was not refused up front")),
        Some(0) => Some("exit code 0".into()),
        _ if stderr.contains("panicked") => Some(format!("panicked: {stderr}")),
        _ if lines.len() != 1 => Some(format!("{} lines on stderr: {stderr:?}", lines.len())),
        _ if !lines[0].contains(&expect) => Some(format!("`{}` does not contain `{expect}`", lines[0])),
        _ => None,
    }
}

#[test]
fn every_bad_input_is_refused_in_one_line() {
    let cases = cases();
    assert!(cases.len() >= 90, "the corpus has {} cases", cases.len());
    let root = Path::new(env!("CARGO_TARGET_TMPDIR")).join("bad-input");
    let fx = fixtures(&root.join(".fixtures"));
    let finished = contents(&fx.finished);
    let mut failures = Vec::new();
    for case in &cases {
        let tmp = root.join(&case.name);
        let _ = std::fs::remove_dir_all(&tmp);
        std::fs::create_dir_all(&tmp).expect("scratch folder");
        // A finished run beside every case, which no case may touch.
        copy_folder(&fx.finished, &tmp.join("done"));
        for (path, content) in &case.files {
            let p = tmp.join(path);
            std::fs::create_dir_all(p.parent().expect("a folder")).expect("folder");
            std::fs::write(&p, content).expect("case file");
        }
        for setup in &case.setup {
            let (code, err) = shatter(setup, &tmp, &fx);
            assert_eq!(code, Some(0), "{}: setup `{setup}` failed: {err}", case.name);
        }
        let (code, err) = shatter(&case.args, &tmp, &fx);
        if let Some(why) = judge(case, code, &err, &tmp) {
            failures.push(format!("{}: shatter {}: {why}", case.name, case.args));
        }
        if contents(&tmp.join("done")) != finished {
            failures.push(format!("{}: shatter {}: the finished run beside it changed", case.name, case.args));
        }
    }
    assert!(failures.is_empty(), "{} of {} cases failed:\n{}", failures.len(), cases.len(), failures.join("\n"));
}

#[test]
fn the_judge_can_fail() {
    let case = parse("t", "args: impact\nexpect: must be positive\n").expect("parses");
    let tmp = Path::new("/tmp");
    assert!(judge(&case, Some(1), "error: x must be positive\n", tmp).is_none());
    assert!(judge(&case, Some(0), "error: x must be positive\n", tmp).is_some());
    assert!(judge(&case, None, "", tmp).is_some());
    assert!(judge(&case, Some(101), "thread 'main' panicked at src/main.rs\n", tmp).is_some());
    assert!(judge(&case, Some(2), "error: x must be positive\n\nUsage: shatter\n", tmp).is_some());
    assert!(judge(&case, Some(1), "error: something else\n", tmp).is_some());
    assert!(parse("t", "args: impact\n").is_err());
}
