//! The specimen file (`docs/specimen-format.md`): exact round trip,
//! byte-identical files for the same seed (any thread count), and one-line
//! refusals of truncated, corrupted, wrong-version and foreign files, each
//! with its expected message.

use std::sync::OnceLock;

use shatter_host::parallel::Rayon;
use shatter_host::specimen::file::{self, HEADER_LEN};
use shatter_host::specimen::{self, NoProgress, Shape, Specimen, SpecimenParams};

/// A tiny specimen: 6 x 6 x 6 lattice, short randomisation and compaction,
/// cut to a bar of 3 x 2 x 2 mm.
fn params(seed: u64) -> SpecimenParams {
    let mut p = SpecimenParams {
        seed,
        lattice: [6; 3],
        shape: Shape::Bar { size: [0.003, 0.002, 0.002] },
        ..SpecimenParams::paper()
    };
    p.randomise.time = 2e-4;
    p.compaction.max_time = 1.5e-3;
    p.stiffening.ramp_steps = 400;
    p.stiffening.max_settle_steps = 400;
    p
}

fn make(seed: u64, threads: usize) -> Specimen {
    let exec = Rayon::new(threads).expect("thread pool");
    specimen::generate_with(&params(seed), &exec, &mut NoProgress).expect("tiny specimen generates")
}

fn tiny() -> &'static Specimen {
    static S: OnceLock<Specimen> = OnceLock::new();
    S.get_or_init(|| make(7, 2))
}

fn bytes() -> Vec<u8> {
    file::to_bytes(tiny())
}

fn refusal(bytes: &[u8]) -> String {
    file::from_bytes(bytes).expect_err("must be refused").to_string()
}

#[test]
fn round_trip_is_exact() {
    let s = tiny();
    assert!(s.particles.len() >= 10 && !s.beams.is_empty(), "{} particles", s.particles.len());
    let back = file::from_bytes(&bytes()).expect("loads");
    assert_eq!(back.params, s.params);
    assert_eq!(back.particles, s.particles);
    assert_eq!(back.beams, s.beams);
    assert_eq!(back.report, None);
    assert_eq!(file::to_bytes(&back), bytes(), "saving the loaded specimen gives the same bytes");

    let dir = std::env::temp_dir().join(format!("shatter-specimen-file-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("tiny.shs");
    s.save(&path).unwrap();
    let loaded = Specimen::load(&path).unwrap();
    assert_eq!((loaded.particles, loaded.beams), (s.particles.clone(), s.beams.clone()));
    // A generated specimen's report goes beside it: every phase timed, the
    // thread count, the metrics; a loaded one (no report) writes none.
    let meta = std::fs::read_to_string(file::metadata_path(&path)).expect("metadata written");
    let at = |key: &str| meta.find(key).unwrap_or_else(|| panic!("no {key} in {meta}"));
    let phases =
        ["randomise", "compact", "triangulate", "stiffen", "reset", "trim"].map(|p| at(&format!("\"phase\": \"{p}\"")));
    assert!(phases.windows(2).all(|w| w[0] < w[1]), "phases in order: {meta}");
    assert_eq!(meta.matches("\"seconds\":").count(), 6, "{meta}");
    at("\"threads\": 2");
    at(&format!("\"beams\": {}", s.beams.len()));
    let again = dir.join("again.shs");
    Specimen::load(&path).unwrap().save(&again).unwrap();
    assert!(!file::metadata_path(&again).exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn same_seed_gives_identical_bytes_for_any_thread_count() {
    let one_thread = file::to_bytes(&make(7, 1));
    assert!(one_thread == bytes(), "seed 7 with 1 and 2 threads differs");
    let other_seed = file::to_bytes(&make(8, 2));
    assert!(other_seed != bytes(), "seeds 7 and 8 gave the same file");
}

#[test]
fn truncated_files_are_refused() {
    let b = bytes();
    let n = b.len();
    assert_eq!(refusal(&b[..n - 1]), format!("specimen file is truncated: {} of {n} bytes", n - 1));
    assert_eq!(refusal(&b[..HEADER_LEN + 10]), format!("specimen file is truncated: {} of {n} bytes", HEADER_LEN + 10));
    assert_eq!(refusal(&b[..12]), "specimen file is truncated: 12 bytes, the header alone needs 24");
    let mut longer = b.clone();
    longer.extend_from_slice(&[0, 0, 0]);
    assert_eq!(refusal(&longer), format!("specimen file has 3 unexpected bytes after its end at byte {n}"));
}

#[test]
fn corrupted_files_are_refused() {
    let b = bytes();
    for at in [HEADER_LEN + 2, b.len() / 2, b.len() - 20, b.len() - 1] {
        let mut c = b.clone();
        c[at] ^= 0x10;
        let msg = refusal(&c);
        assert!(
            msg.starts_with("specimen file is corrupted: checksum mismatch (stored 0x"),
            "flip at byte {at}: {msg}"
        );
        assert!(!msg.contains('\n'));
    }
}

#[test]
fn wrong_version_and_foreign_files_are_refused() {
    let mut v = bytes();
    v[8..12].copy_from_slice(&1u32.to_le_bytes());
    assert_eq!(refusal(&v), "unsupported specimen file version 1: this build reads version 2");
    let mut m = bytes();
    m[0] = b'X';
    assert_eq!(refusal(&m), "not a shatter specimen file: bad magic bytes");
    assert_eq!(refusal(b""), "not a shatter specimen file: bad magic bytes");
    assert_eq!(refusal(b"# vtk DataFile Version 4.2\n"), "not a shatter specimen file: bad magic bytes");
}

#[test]
fn inconsistent_content_with_a_valid_checksum_is_refused() {
    // Swap the particle indices of the first beam (j < i breaks the order),
    // then write a matching checksum: the content check must catch it.
    let s = tiny();
    let mut b = bytes();
    let json_len = u32::from_le_bytes(b[HEADER_LEN..HEADER_LEN + 4].try_into().unwrap()) as usize;
    let beams_at = HEADER_LEN + 4 + json_len + 16 + s.particles.len() * file::PARTICLE_LEN;
    let (i, j) = (s.beams[0].i, s.beams[0].j);
    b[beams_at..beams_at + 4].copy_from_slice(&j.to_le_bytes());
    b[beams_at + 4..beams_at + 8].copy_from_slice(&i.to_le_bytes());
    let end = b.len() - 8;
    let sum = file::fnv1a64(&b[..end]);
    b[end..].copy_from_slice(&sum.to_le_bytes());
    let n = s.particles.len();
    assert_eq!(refusal(&b), format!("specimen file is invalid: beam 0 joins particles {j} and {i} of {n}"));
}

#[test]
fn vtk_export_reads_back() {
    use shatter_host::specimen::vtk::vtkio::model::{DataSet, Piece, Vtk};
    let s = tiny();
    let dir = std::env::temp_dir().join(format!("shatter-specimen-vtk-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["tiny.vtp", "tiny.vtk"] {
        let path = dir.join(name);
        specimen::vtk::export(s, &path).unwrap();
        let vtk = Vtk::import(&path).unwrap_or_else(|e| panic!("{name}: {e}"));
        let DataSet::PolyData { pieces, .. } = vtk.data else { panic!("{name}: not poly data") };
        let Piece::Inline(p) = &pieces[0] else { panic!("{name}: not inline") };
        assert_eq!(p.num_points(), s.particles.len(), "{name}");
        assert_eq!(p.lines.as_ref().map(|l| l.num_cells()), Some(s.beams.len()), "{name}");
        assert_eq!(p.data.point.len(), 3, "{name}");
    }
    assert!(specimen::vtk::export(s, &dir.join("tiny.txt")).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn the_cache_generates_once_and_replaces_bad_files() {
    use shatter_host::specimen::cache;
    let dir = std::env::temp_dir().join(format!("shatter-specimen-cache-{}", std::process::id()));
    let p = params(7);
    let exec = Rayon::new(2).expect("pool");
    let path = cache::path_for(&p, &dir);
    assert!(path.to_str().unwrap().ends_with(".shs"));
    let first = cache::load_or_generate_with(&p, &dir, &exec).unwrap();
    assert_eq!(std::fs::read(&path).unwrap(), bytes(), "the cached file is the specimen of these parameters");
    // A second call loads the file: a loaded specimen carries no report.
    let second = cache::load_or_generate_with(&p, &dir, &exec).unwrap();
    assert!(first.report.is_some() && second.report.is_none());
    assert_eq!((&second.particles, &second.beams), (&first.particles, &first.beams));
    // A corrupted cache file is generated again.
    let mut b = std::fs::read(&path).unwrap();
    b[HEADER_LEN + 5] ^= 1;
    std::fs::write(&path, &b).unwrap();
    let third = cache::load_or_generate_with(&p, &dir, &exec).unwrap();
    assert!(third.report.is_some());
    assert_eq!(std::fs::read(&path).unwrap(), bytes());
    // Other threshold distributions: the same packing, the thresholds
    // redrawn, bit for bit those of a fresh generation.
    let mut q = p;
    q.thresholds.shape = 3.0;
    q.thresholds.eps_0 *= 1.5;
    assert_eq!(cache::path_for(&q, &dir), path);
    let redrawn = cache::load_or_generate_with(&q, &dir, &exec).unwrap();
    assert!(redrawn.report.is_none(), "not generated again");
    let fresh = specimen::generate_with(&q, &exec, &mut specimen::NoProgress).unwrap();
    assert_eq!((&redrawn.params, &redrawn.particles, &redrawn.beams), (&fresh.params, &fresh.particles, &fresh.beams));
    assert_ne!(redrawn.beams, first.beams);
    // Other parameters, another file.
    assert_ne!(cache::path_for(&params(8), &dir), path);
    std::fs::remove_dir_all(&dir).unwrap();
}
