//! The crack patterns of a sweep in one picture, as \[W08\] shows the fragments
//! of each velocity side by side: `crack_patterns.png`, a row per velocity
//! and a column per realization (in the order of their seeds).
//!
//! The tiles are the runs' own `crack_pattern.png` files, scaled, not a new
//! drawing: the montage shows exactly the pictures each run wrote (its
//! fragments coloured by rank, the same colours in the side and top views),
//! so a reader can go from the montage to a run's folder and find the same
//! picture. Each tile is labelled with its velocity, seed and the mass of
//! its largest fragment, read from the run's `summary.json`.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use image::imageops::{self, FilterType};
use image::{Rgb, RgbImage};
use plotters::prelude::*;
use serde::Deserialize;

use super::plots::{err, register_font};

/// The montage's file name, in the analysis output folder.
pub const MONTAGE_FILE: &str = "crack_patterns.png";
/// Each run's own picture that the montage tiles.
pub const TILE_FILE: &str = "crack_pattern.png";
/// The summary each finished run writes (`crate::impact::output::SUMMARY_FILE`,
/// named here so that the analysis does not import the impact above it; a test
/// of the impact's output checks that the two agree).
pub(crate) const SUMMARY_FILE: &str = "summary.json";
/// The width of one tile \[px\] (a run's picture is about 1500 px wide).
const TILE_WIDTH: u32 = 640;
/// The strip above each tile that carries its label \[px\].
const LABEL_HEIGHT: u32 = 30;
/// At most this many realizations per velocity are shown.
const MAX_COLUMNS: usize = 4;

/// What a tile's label needs from a run's `summary.json`.
#[derive(Deserialize)]
struct Head {
    velocity_m_s: f64,
    seed: Option<u64>,
    largest_fragment_mass_fraction: f64,
    fragments: u64,
}

struct Tile {
    head: Head,
    picture: PathBuf,
}

/// The run folders of `runs` that have a crack pattern, a row per velocity
/// (increasing), each row in the order of the seeds.
fn tiles(runs: &[PathBuf]) -> Result<Vec<Vec<Tile>>, String> {
    let mut rows: BTreeMap<i64, Vec<Tile>> = BTreeMap::new();
    for folder in runs {
        let picture = folder.join(TILE_FILE);
        let summary = folder.join(SUMMARY_FILE);
        if !picture.is_file() || !summary.is_file() {
            continue;
        }
        let text = std::fs::read_to_string(&summary).map_err(|e| format!("{}: {e}", summary.display()))?;
        let head: Head = serde_json::from_str(&text).map_err(|e| format!("{}: {e}", summary.display()))?;
        let key = (head.velocity_m_s * 1e6).round() as i64;
        rows.entry(key).or_default().push(Tile { head, picture });
    }
    Ok(rows
        .into_values()
        .map(|mut row| {
            row.sort_by_key(|t| t.head.seed);
            row.truncate(MAX_COLUMNS);
            row
        })
        .collect())
}

/// Writes the montage of the crack patterns of the run folders `runs` into
/// `out` ([`MONTAGE_FILE`]) and returns its path; `None` (nothing written)
/// when fewer than two runs have a crack pattern (a sweep run without
/// `--pictures`, or a single impact).
pub fn write_montage(runs: &[PathBuf], out: &Path) -> Result<Option<PathBuf>, String> {
    let rows = tiles(runs)?;
    if rows.iter().map(Vec::len).sum::<usize>() < 2 {
        return Ok(None);
    }
    let mut scaled: Vec<Vec<(RgbImage, String)>> = Vec::with_capacity(rows.len());
    for row in &rows {
        let mut line = Vec::with_capacity(row.len());
        for t in row {
            let picture = image::open(&t.picture).map_err(|e| format!("{}: {e}", t.picture.display()))?.to_rgb8();
            let height = (f64::from(picture.height()) * f64::from(TILE_WIDTH) / f64::from(picture.width().max(1)))
                .round()
                .max(1.0) as u32;
            let h = &t.head;
            let seed = h.seed.map_or(String::new(), |s| format!(", seed {s}"));
            let label = format!(
                "{:.0} m/s{seed}: largest {:.3} of the mass, {} fragments",
                h.velocity_m_s, h.largest_fragment_mass_fraction, h.fragments
            );
            line.push((imageops::resize(&picture, TILE_WIDTH, height, FilterType::Triangle), label));
        }
        scaled.push(line);
    }
    let columns = scaled.iter().map(Vec::len).max().unwrap_or(1) as u32;
    let row_heights: Vec<u32> =
        scaled.iter().map(|r| r.iter().map(|(p, _)| p.height()).max().unwrap_or(0) + LABEL_HEIGHT).collect();
    let width = columns * TILE_WIDTH;
    let height: u32 = row_heights.iter().sum();
    let mut canvas = RgbImage::from_pixel(width, height, Rgb([255, 255, 255]));
    let mut labels = Vec::new();
    let mut y = 0;
    for (row, row_height) in scaled.iter().zip(&row_heights) {
        for (c, (picture, label)) in row.iter().enumerate() {
            let x = c as u32 * TILE_WIDTH;
            imageops::replace(&mut canvas, picture, i64::from(x), i64::from(y + LABEL_HEIGHT));
            labels.push((x, y, label.clone()));
        }
        y += row_height;
    }
    let path = out.join(MONTAGE_FILE);
    register_font()?;
    {
        let root = BitMapBackend::with_buffer(&mut canvas, (width, height)).into_drawing_area();
        for (x, y, label) in &labels {
            let at = (*x as i32 + 8, *y as i32 + 6);
            root.draw(&Text::new(label.as_str(), at, ("sans-serif", 18).into_font().color(&BLACK))).map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    canvas.save(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    Ok(Some(path))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run(dir: &Path, name: &str, velocity: f64, seed: u64, colour: [u8; 3]) -> PathBuf {
        let folder = dir.join(name);
        std::fs::create_dir_all(&folder).unwrap();
        let summary = format!(
            "{{\"velocity_m_s\": {velocity}, \"seed\": {seed}, \"largest_fragment_mass_fraction\": 0.5, \"fragments\": 3}}"
        );
        std::fs::write(folder.join(SUMMARY_FILE), summary).unwrap();
        RgbImage::from_pixel(320, 120, Rgb(colour)).save(folder.join(TILE_FILE)).unwrap();
        folder
    }

    /// Rows by velocity, columns by seed, each tile the run's own picture
    /// scaled to the tile width under its label strip.
    #[test]
    fn tiles_each_run_in_its_row_and_column() {
        let dir = std::env::temp_dir().join(format!("shatter-montage-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let runs = [
            run(&dir, "b", 120.0, 2, [0, 200, 0]),
            run(&dir, "a", 120.0, 1, [200, 0, 0]),
            run(&dir, "c", 100.0, 1, [0, 0, 200]),
        ];
        let path = write_montage(&runs, &dir).unwrap().expect("three pictures make a montage");
        let m = image::open(&path).unwrap().to_rgb8();
        // 320 x 120 scaled to 640 wide is 240 high; two rows, two columns.
        assert_eq!((m.width(), m.height()), (2 * TILE_WIDTH, 2 * (240 + LABEL_HEIGHT)));
        let at = |x: u32, y: u32| m.get_pixel(x, y).0;
        let second_row = 240 + LABEL_HEIGHT;
        assert_eq!(at(320, LABEL_HEIGHT + 120), [0, 0, 200], "100 m/s is the first row");
        assert_eq!(at(320, second_row + LABEL_HEIGHT + 120), [200, 0, 0], "seed 1 first");
        assert_eq!(at(TILE_WIDTH + 320, second_row + LABEL_HEIGHT + 120), [0, 200, 0], "seed 2 second");
        assert_eq!(at(TILE_WIDTH + 320, LABEL_HEIGHT + 120), [255, 255, 255], "no second run at 100 m/s");
        let label = (0..TILE_WIDTH).flat_map(|x| (0..LABEL_HEIGHT).map(move |y| (x, y)));
        assert!(label.into_iter().any(|(x, y)| at(x, y) != [255, 255, 255]), "the label is drawn");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn one_picture_is_no_montage() {
        let dir = std::env::temp_dir().join(format!("shatter-montage-one-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let runs = [run(&dir, "a", 120.0, 1, [200, 0, 0])];
        assert_eq!(write_montage(&runs, &dir).unwrap(), None);
        assert!(!dir.join(MONTAGE_FILE).exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
