//! `shatter_host::delaunay` (docs/model.md, "Specimen", step 3): the same edge set as TetGen on
//! points in general position, empty circumspheres, positively oriented
//! tetrahedra that tile the convex hull exactly, and clear errors.

use robust::{Coord3D, insphere, orient3d};
use shatter_host::delaunay::{Delaunay, DelaunayError, tetrahedralize};
use std::collections::HashMap;
use std::sync::Mutex;

/// TetGen is not thread-safe; the test harness runs tests on several threads.
static TETGEN: Mutex<()> = Mutex::new(());

struct Rng(u64);

impl Rng {
    /// Uniform in [0, 1).
    fn uniform(&mut self) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// `n` points uniform in the unit ball.
fn ball(n: usize, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng(seed);
    let mut points = Vec::with_capacity(n);
    while points.len() < n {
        let p = [(); 3].map(|()| 2.0 * rng.uniform() - 1.0);
        if p.iter().map(|x| x * x).sum::<f64>() < 1.0 {
            points.push(p);
        }
    }
    points
}

/// An `m`³ cubic lattice of unit spacing, each coordinate moved by up to
/// ±`jitter`.
fn lattice(m: usize, jitter: f64, seed: u64) -> Vec<[f64; 3]> {
    let mut rng = Rng(seed);
    let mut points = Vec::with_capacity(m * m * m);
    for i in 0..m {
        for j in 0..m {
            for k in 0..m {
                let p = [i, j, k].map(|c| c as f64);
                points.push(p.map(|x| x + jitter * (2.0 * rng.uniform() - 1.0)));
            }
        }
    }
    points
}

fn c(p: [f64; 3]) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// robust's `orient3d` is positive for the opposite orientation to ours:
/// `orient3d(a, b, d, c) > 0` for a positively oriented `[a, b, c, d]`.
fn robust_order(points: &[[f64; 3]], t: [u32; 4]) -> [[f64; 3]; 4] {
    [t[0], t[1], t[3], t[2]].map(|i| points[i as usize])
}

fn signed_volume(points: &[[f64; 3]], t: [u32; 4]) -> f64 {
    let [a, b, c, d] = t.map(|i| points[i as usize]);
    let s = |p: [f64; 3]| [p[0] - a[0], p[1] - a[1], p[2] - a[2]];
    let (u, v, w) = (s(b), s(c), s(d));
    (u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0]) + u[2] * (v[0] * w[1] - v[1] * w[0])) / 6.0
}

fn tetgen_edges(points: &[[f64; 3]]) -> Vec<(u32, u32)> {
    let _guard = TETGEN.lock().unwrap_or_else(|e| e.into_inner());
    let mut tetgen = tritet::Tetgen::new(points.len(), None, None, None).unwrap();
    for (i, p) in points.iter().enumerate() {
        tetgen.set_point(i, 0, p[0], p[1], p[2]).unwrap();
    }
    tetgen.generate_delaunay(false).unwrap();
    assert_eq!(tetgen.out_npoint(), points.len(), "TetGen added or dropped points");
    let tets = (0..tetgen.out_ncell()).map(|t| [0, 1, 2, 3].map(|m| tetgen.out_cell_point(t, m) as u32)).collect();
    Delaunay { tets }.edges()
}

fn assert_same_edges(points: &[[f64; 3]], d: &Delaunay) {
    let ours = d.edges();
    let theirs = tetgen_edges(points);
    let only_ours: Vec<_> = ours.iter().filter(|e| theirs.binary_search(e).is_err()).take(5).collect();
    let only_theirs: Vec<_> = theirs.iter().filter(|e| ours.binary_search(e).is_err()).take(5).collect();
    assert!(
        ours == theirs,
        "{} edges here, {} from TetGen; only here: {only_ours:?}, only TetGen: {only_theirs:?}",
        ours.len(),
        theirs.len()
    );
}

/// Every tetrahedron positively oriented (exactly); every interior face
/// shared by exactly two tetrahedra with opposite orientations; every face
/// seen once lies on the convex hull (no point strictly outside it); every
/// point a vertex. Returns the total volume.
fn assert_valid_tiling(points: &[[f64; 3]], d: &Delaunay) -> f64 {
    let mut faces: HashMap<[u32; 3], Vec<bool>> = HashMap::new();
    let mut used = vec![false; points.len()];
    for &t in &d.tets {
        let [a, b, e, f] = robust_order(points, t);
        assert!(orient3d(c(a), c(b), c(e), c(f)) > 0.0, "tetrahedron {t:?} is flat or inverted");
        // Faces with the fourth vertex on the positive side, as an even
        // permutation of the sorted vertex triple or not.
        for (i, j, k) in [(1, 2, 3), (0, 3, 2), (0, 1, 3), (0, 2, 1)] {
            let face = [t[i], t[j], t[k]];
            let mut sorted = face;
            sorted.sort_unstable();
            let even = (0..3).any(|r| [face[r], face[(r + 1) % 3], face[(r + 2) % 3]] == sorted);
            faces.entry(sorted).or_default().push(even);
        }
        t.iter().for_each(|&v| used[v as usize] = true);
    }
    let mut hull = 0;
    for (face, sides) in &faces {
        match sides[..] {
            [a, b] => assert_ne!(a, b, "face {face:?} has both tetrahedra on one side"),
            [even] => {
                hull += 1;
                let [p, q, r] = face.map(|i| points[i as usize]);
                let (q, r) = if even { (q, r) } else { (r, q) };
                // (p, q, r) is counter-clockwise seen from outside, so
                // robust's orient3d(p, q, r, x) is negative for x outside.
                let outside = points.iter().position(|&x| orient3d(c(p), c(q), c(r), c(x)) < 0.0);
                assert_eq!(outside, None, "hull face {face:?} is not on the convex hull");
            }
            _ => panic!("face {face:?} is shared by {} tetrahedra", sides.len()),
        }
    }
    assert!(hull >= 4, "only {hull} hull faces");
    assert_eq!(used.iter().position(|u| !u), None, "a point is not a vertex");
    d.tets.iter().map(|&t| signed_volume(points, t)).sum()
}

/// No point strictly inside the circumsphere of any of `sample` tetrahedra
/// spread over the mesh; with `strict`, no point other than the vertices on
/// it either (points in general position).
fn assert_empty_spheres(points: &[[f64; 3]], d: &Delaunay, sample: usize, strict: bool) {
    let step = d.tets.len().div_ceil(sample).max(1);
    for &t in d.tets.iter().step_by(step) {
        let [a, b, e, f] = robust_order(points, t).map(c);
        for (i, &x) in points.iter().enumerate() {
            let s = insphere(a, b, e, f, c(x));
            let vertex = t.contains(&(i as u32));
            assert!(s <= 0.0, "point {i} is inside the circumsphere of {t:?}");
            assert!(!strict || vertex || s < 0.0, "point {i} is on the circumsphere of {t:?}");
        }
    }
}

#[test]
fn edges_match_tetgen_on_random_points_in_a_ball() {
    let points = ball(2000, 1);
    let d = tetrahedralize(&points).unwrap();
    assert_same_edges(&points, &d);
    let volume = assert_valid_tiling(&points, &d);
    assert!(volume > 0.8 * 4.0 / 3.0 * std::f64::consts::PI && volume < 4.0 / 3.0 * std::f64::consts::PI);
}

#[test]
fn edges_match_tetgen_on_jittered_lattices() {
    // Nearly cospherical octuples and nearly coplanar hull faces; 1e-9 of
    // the spacing is far below the predicates' floating-point filters.
    for (jitter, seed) in [(1e-2, 2), (1e-6, 3), (1e-9, 4)] {
        let points = lattice(11, jitter, seed);
        let d = tetrahedralize(&points).unwrap();
        assert_same_edges(&points, &d);
        assert_valid_tiling(&points, &d);
        assert_empty_spheres(&points, &d, 100, true);
    }
}

#[test]
fn edges_match_tetgen_in_a_thin_slab() {
    // Nearly flat tetrahedra all over the hull, where methods with a finite
    // enclosing super-tetrahedron lose or add hull edges.
    let points: Vec<[f64; 3]> = ball(1000, 5).into_iter().map(|[x, y, z]| [x, y, 1e-3 * z]).collect();
    let d = tetrahedralize(&points).unwrap();
    assert_same_edges(&points, &d);
    assert_valid_tiling(&points, &d);
}

#[test]
fn circumspheres_are_empty_on_random_points() {
    let points = ball(2000, 6);
    let d = tetrahedralize(&points).unwrap();
    assert_empty_spheres(&points, &d, 400, true);
}

#[test]
fn tetrahedra_tile_a_cube_whose_corners_are_included() {
    let mut rng = Rng(7);
    let mut points: Vec<[f64; 3]> = (0..8).map(|i| [i & 1, i >> 1 & 1, i >> 2].map(|b| b as f64)).collect();
    points.extend((0..1500).map(|_| [(); 3].map(|()| rng.uniform())));
    let d = tetrahedralize(&points).unwrap();
    let volume = assert_valid_tiling(&points, &d);
    assert!((volume - 1.0).abs() < 1e-12, "volume {volume}");
}

#[test]
fn a_perfect_lattice_gets_a_valid_delaunay_tetrahedralisation() {
    // Every lattice cube is cospherical, so the tetrahedralisation is not
    // unique: check validity instead of comparing with TetGen.
    let m = 8;
    let points = lattice(m, 0.0, 0);
    let d = tetrahedralize(&points).unwrap();
    let volume = assert_valid_tiling(&points, &d);
    let side = (m - 1) as f64;
    assert!((volume - side.powi(3)).abs() < 1e-9, "volume {volume}");
    assert_empty_spheres(&points, &d, d.tets.len(), false);
    // Each lattice cube splits into 5 or 6 tetrahedra, each unit volume 1/6
    // or 1/3.
    let cubes = (m - 1).pow(3);
    assert!(d.tets.len() >= 5 * cubes && d.tets.len() <= 6 * cubes, "{} tetrahedra", d.tets.len());
}

#[test]
fn the_result_is_deterministic_and_invariant_under_an_exact_translation() {
    let points = ball(500, 8);
    let a = tetrahedralize(&points).unwrap();
    assert_eq!(a, tetrahedralize(&points).unwrap());
    // Shifting by a power of two is exact: the same Delaunay graph.
    let shifted: Vec<[f64; 3]> = points.iter().map(|p| p.map(|x| x + 4.0)).collect();
    assert_eq!(a.edges(), tetrahedralize(&shifted).unwrap().edges());
}

#[test]
fn bad_inputs_are_errors_with_clear_messages() {
    let tet = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
    let message = |points: &[[f64; 3]]| tetrahedralize(points).unwrap_err().to_string();

    assert_eq!(tetrahedralize(&tet[..3]), Err(DelaunayError::TooFewPoints { count: 3 }));
    assert_eq!(message(&[]), "a tetrahedralisation needs at least 4 points, got 0");

    let mut nan = tet.clone();
    nan[2][1] = f64::NAN;
    assert!(matches!(tetrahedralize(&nan), Err(DelaunayError::NonFinite { index: 2, .. })));
    assert_eq!(message(&nan), "point 2 has a non-finite coordinate: [0, NaN, 0]");
    let mut inf = tet.clone();
    inf[3][0] = f64::NEG_INFINITY;
    assert_eq!(message(&inf), "point 3 has a non-finite coordinate: [-inf, 0, 1]");

    let mut duplicate = tet.clone();
    duplicate.push([1.0, 0.0, 0.0]);
    assert_eq!(message(&duplicate), "points 1 and 4 coincide at [1, 0, 0]");
    let mut signed_zero = tet.clone();
    signed_zero.push([-0.0, 0.0, -0.0]);
    assert!(matches!(tetrahedralize(&signed_zero), Err(DelaunayError::Duplicate { first: 0, second: 4, .. })));

    let line: Vec<[f64; 3]> = (0..10).map(|i| [i as f64, 2.0 * i as f64, -3.0 * i as f64]).collect();
    assert_eq!(message(&line), "all 10 points lie on one line, so they span no tetrahedron");
    let plane: Vec<[f64; 3]> = (0..25).map(|i| [i % 5, i / 5, i % 5 + i / 5].map(f64::from)).collect();
    assert_eq!(message(&plane), "all 25 points lie in one plane, so they span no tetrahedron");

    // One point off the plane by one ulp is enough (the plane is z = x + y).
    let mut almost = plane.clone();
    almost.push([0.5, 0.5, 1.0 + f64::EPSILON]);
    assert!(tetrahedralize(&almost).is_ok());
}

#[test]
fn cocircular_and_cospherical_points_never_make_flat_tetrahedra() {
    // A point on the circumcircle of a face, inserted after that face's
    // tetrahedron, must not join the face as a flat tetrahedron. The
    // insertion order follows the positions, so try every orientation of a
    // square pyramid, a cube with its centre and a 3x3x3 lattice.
    let pyramid = vec![[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.0], [0.3, 0.6, 0.8]];
    let mut cube = lattice(2, 0.0, 0);
    cube.push([0.5, 0.5, 0.5]);
    for shape in [pyramid, cube, lattice(3, 0.0, 0)] {
        for axes in [[0, 1, 2], [0, 2, 1], [1, 0, 2], [1, 2, 0], [2, 0, 1], [2, 1, 0]] {
            for signs in 0..8 {
                let points: Vec<[f64; 3]> = shape
                    .iter()
                    .map(|p| [0, 1, 2].map(|k| if signs >> k & 1 == 1 { -p[axes[k]] } else { p[axes[k]] }))
                    .collect();
                let d = tetrahedralize(&points).unwrap();
                assert_valid_tiling(&points, &d);
                assert_empty_spheres(&points, &d, d.tets.len(), false);
            }
        }
    }
}

/// Whether integer points span a plane (`Some(false)`), a volume
/// (`Some(true)`), or only a line (`None`): exact in integers.
fn spans_volume(p: &[[i64; 3]]) -> Option<bool> {
    let d = |u: [i64; 3], v: [i64; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
    let cross =
        |u: [i64; 3], v: [i64; 3]| [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]];
    let n = p.iter().map(|&x| cross(d(p[1], p[0]), d(x, p[0]))).find(|n| *n != [0; 3])?;
    Some(p.iter().any(|&x| {
        let v = d(x, p[0]);
        n[0] * v[0] + n[1] * v[1] + n[2] * v[2] != 0
    }))
}

fn check_grid_subset(cells: &[[u8; 3]]) {
    let points: Vec<[f64; 3]> = cells.iter().map(|p| p.map(f64::from)).collect();
    let spans = spans_volume(&cells.iter().map(|p| p.map(i64::from)).collect::<Vec<_>>());
    match (tetrahedralize(&points), spans) {
        (Ok(d), Some(true)) => {
            assert_valid_tiling(&points, &d);
            assert_empty_spheres(&points, &d, d.tets.len(), false);
        }
        (Err(DelaunayError::Coplanar { .. }), Some(false)) | (Err(DelaunayError::Collinear { .. }), None) => {}
        (result, spans) => panic!("{:?} for a set that spans a volume: {spans:?}", result.map(|d| d.tets.len())),
    }
}

proptest::proptest! {
    #![proptest_config(proptest::test_runner::Config { cases: 300, ..Default::default() })]

    /// Small sets on a 4x4x4 integer grid are full of collinear, coplanar
    /// and cospherical subsets: each that spans a volume must get a valid
    /// Delaunay tiling of its hull, each that does not the right error.
    #[test]
    fn degenerate_grid_subsets_get_valid_tilings(
        cells in proptest::collection::btree_set([0..4u8, 0..4u8, 0..4u8], 4..40),
    ) {
        check_grid_subset(&cells.into_iter().collect::<Vec<_>>());
    }
}

#[test]
#[ignore = "specimen-sized: 27,000 points, ~6 s in the test profile: cargo test -p shatter-suite --test suite delaunay:: -- --ignored"]
fn edges_match_tetgen_at_specimen_size() {
    for points in [ball(27_000, 9), lattice(30, 1e-9, 10)] {
        let d = tetrahedralize(&points).unwrap();
        assert_same_edges(&points, &d);
    }
}
