//! Wall time of `shatter_host::delaunay::tetrahedralize` on specimen-sized
//! inputs (docs/model.md, "Specimen": 27,000 centres; budget 2 s each).
//!
//! `cargo bench -p shatter-host --bench delaunay`

use shatter_host::delaunay::tetrahedralize;
use std::hint::black_box;
use std::time::{Duration, Instant};

/// The time a specimen's tetrahedralisation may take.
const BUDGET: Duration = Duration::from_secs(2);
const REPEATS: usize = 5;

/// A small fixed-seed generator: uniform in [0, 1).
struct Rng(u64);

impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` points uniform in a ball of radius 8.6 mm [m].
fn ball(n: usize) -> Vec<[f64; 3]> {
    let (mut rng, radius) = (Rng(1), 8.6e-3);
    let mut points = Vec::with_capacity(n);
    while points.len() < n {
        let p = [(); 3].map(|()| 2.0 * rng.uniform() - 1.0);
        if p.iter().map(|x| x * x).sum::<f64>() < 1.0 {
            points.push(p.map(|x| radius * x));
        }
    }
    points
}

/// An `m`³ cubic lattice of spacing 0.6 mm [m] (1.2 D_max), each coordinate
/// moved by up to ±`jitter` spacings.
fn lattice(m: usize, jitter: f64) -> Vec<[f64; 3]> {
    let (mut rng, spacing) = (Rng(2), 6e-4);
    let mut points = Vec::with_capacity(m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let p = [i, j, k].map(|c| c as f64 + jitter * (2.0 * rng.uniform() - 1.0));
                points.push(p.map(|x| spacing * x));
            }
        }
    }
    points
}

fn main() {
    let cases = [
        ("27,000 random points in a ball", ball(27_000)),
        ("30x30x30 lattice, jitter 0.1 spacing", lattice(30, 0.1)),
        ("30x30x30 lattice, jitter 1e-9 spacing", lattice(30, 1e-9)),
        ("30x30x30 perfect lattice (cospherical)", lattice(30, 0.0)),
    ];
    let mut over = false;
    for (name, points) in &cases {
        let mut times = Vec::with_capacity(REPEATS);
        let mut result = None;
        for _ in 0..REPEATS {
            let start = Instant::now();
            result = Some(black_box(tetrahedralize(black_box(points))));
            times.push(start.elapsed());
        }
        times.sort_unstable();
        let d = match result {
            Some(Ok(d)) => d,
            Some(Err(e)) => panic!("{name}: {e}"),
            None => unreachable!("REPEATS > 0"),
        };
        let edges = d.edges().len();
        let (best, median) = (times[0], times[REPEATS / 2]);
        over |= median > BUDGET;
        println!(
            "{name}: best {:.1} ms, median {:.1} ms of {REPEATS}; {} tetrahedra, {edges} edges, {:.3} edges per point",
            best.as_secs_f64() * 1e3,
            median.as_secs_f64() * 1e3,
            d.tets.len(),
            edges as f64 / points.len() as f64,
        );
    }
    println!("budget {} s per specimen: {}", BUDGET.as_secs(), if over { "EXCEEDED" } else { "met" });
    if over {
        std::process::exit(1);
    }
}
