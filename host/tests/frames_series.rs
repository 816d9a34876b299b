//! The time series of `shatter impact --frames-every` (docs/report-and-frames.md):
//! a small impact's series read back in Rust (vtkio for the `.vtu` grids,
//! a plain parser for the extended XYZ) and by Python `meshio` (installed by
//! `scripts/install-meshio`; that read-back is skipped with a message where
//! pip cannot install).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::Command;

use shatter_host::impact::frames::{FrameSeries, PVD_FILE, XYZ_FILE};
use shatter_host::impact::{ImpactConfig, ImpactRun, ImpactStop, fcc_sphere, finish_observed};
use shatter_host::parallel::Rayon;
use shatter_host::specimen::vtk::vtkio::IOBuffer;
use shatter_host::specimen::vtk::vtkio::model::{Attribute, DataSet, Piece, Vtk};

fn tmp(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("frames-series").join(name);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One frame as read back.
#[derive(Debug, PartialEq)]
struct Read {
    time: f64,
    points: usize,
    lines: usize,
    fragment: Vec<i64>,
    broken_beams: i64,
}

fn ints(buf: &IOBuffer) -> Vec<i64> {
    match buf {
        IOBuffer::I32(v) => v.iter().map(|&x| i64::from(x)).collect(),
        other => panic!("expected 32-bit integers, got {other:?}"),
    }
}

/// The `.vtu` grids of the collection, through vtkio.
fn read_vtu(dir: &Path) -> Vec<Read> {
    let pvd = std::fs::read_to_string(dir.join(PVD_FILE)).unwrap();
    let attr = |line: &str, key: &str| -> String {
        let at = line.find(&format!("{key}=\"")).unwrap() + key.len() + 2;
        line[at..].split('"').next().unwrap().to_string()
    };
    pvd.lines()
        .filter(|l| l.contains("<DataSet "))
        .map(|l| {
            let time: f64 = attr(l, "timestep").parse().unwrap();
            let bytes = std::fs::read(dir.join(attr(l, "file"))).unwrap();
            let vtk = Vtk::parse_xml(std::io::BufReader::new(&bytes[..])).unwrap();
            let DataSet::UnstructuredGrid { pieces, .. } = vtk.data else { panic!("not an unstructured grid") };
            let Piece::Inline(p) = &pieces[0] else { panic!("not inline") };
            let points = p.num_points();
            let lines = p.cells.types.len() - points;
            let array = |name: &str| {
                p.data
                    .point
                    .iter()
                    .find_map(|a| match a {
                        Attribute::DataArray(d) if d.name == name => Some(ints(&d.data)),
                        _ => None,
                    })
                    .unwrap_or_else(|| panic!("no point array {name}"))
            };
            Read { time, points, lines, fragment: array("fragment"), broken_beams: array("broken_beams").iter().sum() }
        })
        .collect()
}

/// The extended XYZ trajectory: (time, fragment column) per frame.
fn read_xyz(path: &Path) -> Vec<(f64, Vec<i64>)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let mut frames = Vec::new();
    while let Some(count) = lines.next() {
        let n: usize = count.trim().parse().unwrap();
        let comment = lines.next().unwrap();
        let time = comment.split_whitespace().find_map(|w| w.strip_prefix("Time=")).unwrap().parse().unwrap();
        let fragment = (0..n).map(|_| lines.next().unwrap().split_whitespace().nth(8).unwrap().parse().unwrap());
        frames.push((time, fragment.collect()));
    }
    frames
}

/// The Python interpreter of the meshio environment, installed on first use.
fn meshio_python() -> Result<PathBuf, String> {
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scripts/install-meshio");
    let out = Command::new(&script).output().map_err(|e| format!("cannot run {}: {e}", script.display()))?;
    if !out.status.success() {
        return Err(format!(
            "scripts/install-meshio failed: {}",
            String::from_utf8_lossy(&out.stderr).lines().rfind(|l| !l.trim().is_empty()).unwrap_or("")
        ));
    }
    let stdout = String::from_utf8_lossy(&out.stdout);
    let path = PathBuf::from(stdout.lines().last().unwrap_or("").trim());
    if path.is_file() { Ok(path) } else { Err(format!("scripts/install-meshio printed no interpreter ({stdout})")) }
}

/// Whether the fragment labels of a frame are the connected components of
/// its intact beams: equal across every beam, one label per component.
fn labels_follow_the_beams(fragment: &[i64], beams: &[(u32, u32)]) -> bool {
    let mut parent: Vec<usize> = (0..fragment.len()).collect();
    fn find(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    for &(i, j) in beams {
        let (a, b) = (find(&mut parent, i as usize), find(&mut parent, j as usize));
        parent[a] = b;
    }
    let mut label_of_root = BTreeMap::new();
    let mut root_of_label = BTreeMap::new();
    (0..fragment.len()).all(|i| {
        let r = find(&mut parent, i);
        *label_of_root.entry(r).or_insert(fragment[i]) == fragment[i]
            && *root_of_label.entry(fragment[i]).or_insert(r) == r
    })
}

#[test]
fn a_frame_series_reads_back_in_rust_and_with_meshio() {
    let dir = tmp("small");
    let s = fcc_sphere(4.5e-3, 7);
    let exec = Rayon::new(2).unwrap();
    let config = ImpactConfig {
        velocity_m_s: 150.0,
        stop: ImpactStop { quiet_time_s: 5e-6, max_time_s: 10e-6, ..Default::default() },
        pictures: false,
        progress: false,
        out_dir: dir.clone(),
        ..Default::default()
    };
    let mut run = ImpactRun::new(config, &s, &exec).unwrap();
    let every = 2e-6;
    let mut frames = FrameSeries::create(&dir, every, &run).unwrap();
    let summary = finish_observed(&mut run, &exec, &mut frames).unwrap();
    let n = s.particles.len();
    let frames_dir = frames.dir().to_path_buf();

    let read = read_vtu(&frames_dir);
    // A frame at 0, 2, 4, ... us and the last step.
    let expected = (summary.simulated_time_s / every).floor() as usize + 1;
    assert!(read.len() == expected || read.len() == expected + 1, "{} frames, expected {expected}(+1)", read.len());
    for (k, f) in read.iter().enumerate().take(read.len() - 1) {
        assert!((f.time - k as f64 * every).abs() <= run.dt_s(), "frame {k} at {} s", f.time);
    }
    let last = read.last().unwrap();
    assert_eq!(last.time, summary.simulated_time_s, "the last frame is the end state");
    assert!(read.iter().all(|f| f.points == n), "{n} particles in every frame");
    // Every beam is either a line of the frame or counted at both its ends.
    assert!(read.iter().all(|f| f.lines as i64 + f.broken_beams / 2 == s.beams.len() as i64));
    assert_eq!(last.broken_beams, 2 * summary.broken_beams as i64);
    assert!(read.first().unwrap().broken_beams == 0 && last.broken_beams > 0, "the window must contain breaking");

    // The last frame's labels are the run's own fragments, ranked by mass.
    let end = run.fragmentation().unwrap();
    let ranks: Vec<i64> = end.particle_fragment.iter().map(|&r| i64::from(r)).collect();
    assert_eq!(last.fragment, ranks);
    assert_eq!(summary.fragments as i64, ranks.iter().max().unwrap() + 1);
    assert!(summary.fragments > 1, "the end state must hold several fragments");
    let beams = &run.sim.state.beams;
    let intact: Vec<(u32, u32)> = (0..beams.len()).filter(|&k| !beams.is_broken(k)).map(|k| beams.ends(k)).collect();
    assert!(labels_follow_the_beams(&last.fragment, &intact));
    // A broken label (two fragments merged) is caught.
    let mut merged = last.fragment.clone();
    let two = merged.iter().position(|&f| f == 1).unwrap();
    merged[two] = 0;
    assert!(!labels_follow_the_beams(&merged, &intact));

    // The XYZ trajectory holds the same frames.
    let xyz = read_xyz(&frames_dir.join(XYZ_FILE));
    assert_eq!(xyz.len(), read.len());
    for (x, v) in xyz.iter().zip(&read) {
        assert_eq!((x.0, &x.1), (v.time, &v.fragment));
    }

    let python = match meshio_python() {
        Ok(p) => p,
        Err(m) => {
            eprintln!("SKIP meshio read-back: {m}");
            return;
        }
    };
    let reader = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/read_frames.py");
    let out = Command::new(&python).arg(&reader).arg(&frames_dir).output().unwrap();
    assert!(out.status.success(), "read_frames.py: {}", String::from_utf8_lossy(&out.stderr));
    let py: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pvd = py["pvd"].as_array().unwrap();
    assert_eq!(pvd.len(), read.len());
    for (p, r) in pvd.iter().zip(&read) {
        assert_eq!(p["time"].as_f64().unwrap(), r.time);
        assert_eq!((p["points"].as_u64().unwrap(), p["vertices"].as_u64().unwrap()), (n as u64, n as u64));
        assert_eq!(p["lines"].as_u64().unwrap() as usize, r.lines);
        assert_eq!(p["velocity_components"].as_u64(), Some(3));
        assert_eq!(p["broken_beams"].as_i64().unwrap(), r.broken_beams);
        let fragment: Vec<i64> = p["fragment"].as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect();
        assert_eq!(fragment, r.fragment);
    }
    let pxyz = py["xyz"].as_array().unwrap();
    assert_eq!(pxyz.len(), xyz.len());
    for (p, x) in pxyz.iter().zip(&xyz) {
        assert_eq!(p["time"].as_f64().unwrap(), x.0);
        assert_eq!(p["points"].as_u64().unwrap() as usize, n);
        let fragment: Vec<i64> = p["fragment"].as_array().unwrap().iter().map(|x| x.as_i64().unwrap()).collect();
        assert_eq!(fragment, x.1);
    }
    eprintln!("meshio read {} frames of {n} particles back", pvd.len());
}
