//! 3D Delaunay tetrahedralisation of a point set: specimen generation turns
//! every Delaunay edge between particle centres into a beam (docs/model.md, "Specimen", step 3).
//!
//! # Why our own
//! The crates tried each fail one requirement: `tritet`'s TetGen is fast but
//! makes the binary AGPL-3.0 once enabled, `qhull` needs libclang to build
//! and returns near-flat hull tetrahedra, and the pure-Rust `delaunay` crate
//! (exact predicates, actively maintained; its 0.8 releases need rustc 1.97
//! or newer, 0.7.7 was measured) gives the same tetrahedra as this module
//! but about 500 times slower: on the 2,420 particle centres of the default
//! 8 mm sphere (seed 1) both gave the same 13,988 tetrahedra, this module in
//! 0.071 s and `delaunay` 0.7.7 in 35.2 s (2026-12-24, one run each on a
//! loaded 2-core machine; BENCHMARKS.md). The paper's 27,000 compacted
//! centres take this module 0.2 s, under 0.1 % of a generation. This module is Bowyer-Watson
//! on Shewchuk's exact predicates (the `robust` crate), so the project stays
//! permissively licensed and builds with cargo alone. The tests cross-check it
//! against TetGen, which is a dev-dependency only.
//!
//! # Algorithm
//! - Points are inserted in a biased randomised insertion order (BRIO): a
//!   fixed-seed shuffle split into rounds of doubling size, each round sorted
//!   along a Hilbert curve, so each point is found by a short walk from the
//!   tetrahedron made by the previous insertion.
//! - The hull is exact, with no enclosing super-tetrahedron: each hull face
//!   carries a *ghost* tetrahedron whose fourth vertex is the symbolic vertex
//!   at infinity. A ghost is in conflict with a new point when the point lies
//!   strictly outside its hull face, or on the face's plane and strictly
//!   inside the face's circumcircle (which is the finite neighbour's
//!   circumsphere cut by that plane). The finite tetrahedra therefore always
//!   tile the convex hull of the points inserted so far.
//! - The cavity of a point is the set of tetrahedra whose open circumsphere
//!   contains it, grown by breadth-first search over face adjacency from the
//!   located tetrahedron; it is star-shaped from the point, and is replaced by
//!   the cone from the point to its boundary faces.
//!
//! Degenerate (cospherical) inputs, such as a perfect cubic lattice, have many
//! Delaunay tetrahedralisations; the result is one of them, every tetrahedron
//! non-degenerate. Coordinates are used exactly as given; the predicates are
//! exact as long as their degree-5 products of coordinate differences neither
//! overflow nor underflow, which holds for differences between about 1e-40
//! and 1e40 (SI lengths of a specimen are far inside).

use robust::{Coord, Coord3D, insphere, orient2d, orient3d};
use std::fmt;

/// The symbolic vertex at infinity of the ghost tetrahedra.
const INF: u32 = u32::MAX;

/// The first BRIO round holds at most this many points.
const FIRST_ROUND: usize = 64;

/// For each pair of distinct face positions (i, j), the two other positions.
const OTHER: [[(usize, usize); 4]; 4] = [
    [(4, 4), (2, 3), (1, 3), (1, 2)],
    [(2, 3), (4, 4), (0, 3), (0, 2)],
    [(1, 3), (0, 3), (4, 4), (0, 1)],
    [(1, 2), (0, 2), (0, 1), (4, 4)],
];

/// A Delaunay tetrahedralisation of the convex hull of a point set.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Delaunay {
    /// Tetrahedra as indices into the input points, each positively oriented:
    /// for `[a, b, c, d]`, `(b - a) · ((c - a) × (d - a)) > 0` exactly. They
    /// tile the convex hull, and every input point is a vertex of some of them.
    pub tets: Vec<[u32; 4]>,
}

impl Delaunay {
    /// The edges of the tetrahedralisation as sorted, unique pairs `(i, j)`
    /// with `i < j`.
    pub fn edges(&self) -> Vec<(u32, u32)> {
        let mut edges = Vec::with_capacity(self.tets.len() * 6);
        for t in &self.tets {
            for (a, b) in [(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)] {
                edges.push((t[a].min(t[b]), t[a].max(t[b])));
            }
        }
        edges.sort_unstable();
        edges.dedup();
        edges
    }
}

/// Why a point set could not be tetrahedralised.
#[derive(Clone, Debug, PartialEq)]
pub enum DelaunayError {
    /// Fewer than 4 points.
    TooFewPoints { count: usize },
    /// More points than `u32` indices can name.
    TooManyPoints { count: usize },
    /// A coordinate is NaN or infinite.
    NonFinite { index: usize, point: [f64; 3] },
    /// Two points have the same coordinates.
    Duplicate { first: usize, second: usize, point: [f64; 3] },
    /// All points lie on one line.
    Collinear { count: usize },
    /// All points lie in one plane.
    Coplanar { count: usize },
    /// The mesh lost its consistency while inserting a point: a bug here.
    Internal { index: usize },
}

impl fmt::Display for DelaunayError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::TooFewPoints { count } => {
                write!(f, "a tetrahedralisation needs at least 4 points, got {count}")
            }
            Self::TooManyPoints { count } => {
                write!(f, "{count} points are more than the {} that u32 indices allow", INF - 1)
            }
            Self::NonFinite { index, point: [x, y, z] } => {
                write!(f, "point {index} has a non-finite coordinate: [{x}, {y}, {z}]")
            }
            Self::Duplicate { first, second, point: [x, y, z] } => {
                write!(f, "points {first} and {second} coincide at [{x}, {y}, {z}]")
            }
            Self::Collinear { count } => {
                write!(f, "all {count} points lie on one line, so they span no tetrahedron")
            }
            Self::Coplanar { count } => {
                write!(f, "all {count} points lie in one plane, so they span no tetrahedron")
            }
            Self::Internal { index } => write!(
                f,
                "internal error in the Delaunay code while inserting point {index}: the mesh became inconsistent"
            ),
        }
    }
}

impl std::error::Error for DelaunayError {}

/// The Delaunay tetrahedralisation of `points` (any units).
///
/// Deterministic: the same input gives the same tetrahedra in the same order.
pub fn tetrahedralize(points: &[[f64; 3]]) -> Result<Delaunay, DelaunayError> {
    validate(points)?;
    let order = insertion_order(points);
    let first = first_tetrahedron(points, &order)?;
    let mut mesh = Mesh::new(points, first);
    for &p in &order {
        if !first.contains(&p) {
            mesh.insert(p).map_err(|()| DelaunayError::Internal { index: p as usize })?;
        }
    }
    Ok(mesh.finish())
}

/// Rejects inputs that have no tetrahedralisation or no valid indices.
fn validate(points: &[[f64; 3]]) -> Result<(), DelaunayError> {
    let count = points.len();
    if count < 4 {
        return Err(DelaunayError::TooFewPoints { count });
    }
    if count >= INF as usize {
        return Err(DelaunayError::TooManyPoints { count });
    }
    if let Some(index) = points.iter().position(|p| !p.iter().all(|x| x.is_finite())) {
        return Err(DelaunayError::NonFinite { index, point: points[index] });
    }
    // Adding 0.0 maps -0.0 to 0.0, so equal points sort next to each other.
    let key = |i: u32| points[i as usize].map(|x| x + 0.0);
    let mut sorted: Vec<u32> = (0..count as u32).collect();
    sorted.sort_unstable_by(|&a, &b| key(a).partial_cmp(&key(b)).expect("finite").then(a.cmp(&b)));
    for pair in sorted.windows(2) {
        if key(pair[0]) == key(pair[1]) {
            let (first, second) = (pair[0] as usize, pair[1] as usize);
            return Err(DelaunayError::Duplicate { first, second, point: points[first] });
        }
    }
    Ok(())
}

/// BRIO: a fixed-seed shuffle cut into rounds that double in size (the last
/// holds half the points), each round sorted along a Hilbert curve.
fn insertion_order(points: &[[f64; 3]]) -> Vec<u32> {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    let extent = (0..3).map(|k| hi[k] - lo[k]).fold(0.0, f64::max);
    let scale = if extent > 0.0 { f64::from(HILBERT_MAX) / extent } else { 0.0 };
    let cell =
        |p: &[f64; 3]| -> [u32; 3] { std::array::from_fn(|k| (((p[k] - lo[k]) * scale) as u32).min(HILBERT_MAX)) };
    let keys: Vec<u64> = points.iter().map(|p| hilbert_index(cell(p))).collect();

    let mut order: Vec<u32> = (0..points.len() as u32).collect();
    let mut rng = SplitMix64(0x5eed_de1a_0a11_0c47);
    for i in (1..order.len()).rev() {
        let j = (rng.next() % (i as u64 + 1)) as usize;
        order.swap(i, j);
    }
    let mut end = order.len();
    while end > 0 {
        let start = if end > FIRST_ROUND { end / 2 } else { 0 };
        order[start..end].sort_unstable_by_key(|&i| keys[i as usize]);
        end = start;
    }
    order
}

/// Bits per axis of the Hilbert key.
const HILBERT_BITS: u32 = 16;
const HILBERT_MAX: u32 = (1 << HILBERT_BITS) - 1;

/// The position of a cell along a 3D Hilbert curve (Skilling's transpose
/// algorithm, J. Skilling, AIP Conf. Proc. 707, 381 (2004)).
fn hilbert_index(mut x: [u32; 3]) -> u64 {
    let top = 1u32 << (HILBERT_BITS - 1);
    let mut q = top;
    while q > 1 {
        let p = q - 1;
        for i in 0..3 {
            if x[i] & q != 0 {
                x[0] ^= p;
            } else {
                let t = (x[0] ^ x[i]) & p;
                x[0] ^= t;
                x[i] ^= t;
            }
        }
        q >>= 1;
    }
    x[1] ^= x[0];
    x[2] ^= x[1];
    let mut t = 0;
    q = top;
    while q > 1 {
        if x[2] & q != 0 {
            t ^= q - 1;
        }
        q >>= 1;
    }
    let mut h = 0u64;
    for bit in (0..HILBERT_BITS).rev() {
        for xi in x {
            h = (h << 1) | u64::from(((xi ^ t) >> bit) & 1);
        }
    }
    h
}

/// A small deterministic generator for the shuffle and the walk.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
}

fn coord(p: &[f64; 3]) -> Coord3D<f64> {
    Coord3D { x: p[0], y: p[1], z: p[2] }
}

/// Whether three points lie on one line: exactly, as all three projections
/// onto the coordinate planes are collinear.
fn collinear(a: &[f64; 3], b: &[f64; 3], c: &[f64; 3]) -> bool {
    [(0, 1), (1, 2), (2, 0)].iter().all(|&(i, j)| {
        let c2 = |p: &[f64; 3]| Coord { x: p[i], y: p[j] };
        orient2d(c2(a), c2(b), c2(c)) == 0.0
    })
}

/// Four points of `order` that span a tetrahedron, ordered so that robust's
/// `orient3d` is positive (the orientation its `insphere` expects).
fn first_tetrahedron(points: &[[f64; 3]], order: &[u32]) -> Result<[u32; 4], DelaunayError> {
    let count = points.len();
    let p = |i: u32| &points[i as usize];
    let (a, b) = (order[0], order[1]);
    let c = *order[2..].iter().find(|&&c| !collinear(p(a), p(b), p(c))).ok_or(DelaunayError::Collinear { count })?;
    let orient = |d: u32| orient3d(coord(p(a)), coord(p(b)), coord(p(c)), coord(p(d)));
    let d = *order[2..].iter().find(|&&d| orient(d) != 0.0).ok_or(DelaunayError::Coplanar { count })?;
    Ok(if orient(d) > 0.0 { [a, b, c, d] } else { [a, b, d, c] })
}

/// A face of the cavity's boundary, seen from inside.
struct BoundaryFace {
    /// The cavity tetrahedron's vertices with the one opposite the face
    /// replaced by the new point: the new tetrahedron.
    verts: [u32; 4],
    /// The face's position in `verts`.
    face: usize,
    /// The tetrahedron outside the face, and the face's position in it.
    outside: u32,
    back: usize,
}

/// A tetrahedralisation under construction: finite and ghost tetrahedra with
/// face adjacency, plus scratch buffers reused by every insertion.
struct Mesh<'a> {
    points: &'a [[f64; 3]],
    /// Vertices of each tetrahedron. Finite ones have robust's `orient3d > 0`;
    /// a ghost holds [`INF`] once, and putting a point strictly outside its
    /// hull face in its place gives `orient3d > 0`, as if [`INF`] were a point
    /// beyond every hull face. Free slots hold `[INF; 4]`.
    verts: Vec<[u32; 4]>,
    /// `nbrs[t][i]`: the tetrahedron across the face opposite `verts[t][i]`.
    nbrs: Vec<[u32; 4]>,
    /// The insertion that last visited each tetrahedron: `2 s` in the cavity
    /// of insertion `s`, `2 s + 1` tested and outside it.
    mark: Vec<u64>,
    free: Vec<u32>,
    /// The tetrahedron made last: the start of the next walk.
    last: u32,
    stamp: u64,
    rng: SplitMix64,
    cavity: Vec<u32>,
    boundary: Vec<BoundaryFace>,
    /// (edge key, new tetrahedron, face position) for gluing the new cone.
    faces: Vec<(u64, u32, usize)>,
}

impl<'a> Mesh<'a> {
    /// One finite tetrahedron (robust `orient3d > 0`) and its four ghosts.
    fn new(points: &'a [[f64; 3]], first: [u32; 4]) -> Self {
        let capacity = 7 * points.len() + 16;
        let mut mesh = Self {
            points,
            verts: Vec::with_capacity(capacity),
            nbrs: Vec::with_capacity(capacity),
            mark: Vec::with_capacity(capacity),
            free: Vec::new(),
            last: 0,
            stamp: 0,
            rng: SplitMix64(0x3a1c_0ffe_e15b_ad5e),
            cavity: Vec::new(),
            boundary: Vec::new(),
            faces: Vec::new(),
        };
        // Ghost i + 1 is the finite tetrahedron with vertex i replaced by INF,
        // which lies on the other side of face i: two other vertices swap.
        mesh.verts.push(first);
        for i in 0..4 {
            let mut verts = first;
            verts[i] = INF;
            let (k, l) = OTHER[i][(i + 1) % 4];
            verts.swap(k, l);
            mesh.verts.push(verts);
        }
        // Each face of the five is shared by exactly one other.
        let face = |v: [u32; 4], i: usize| {
            let mut f = v;
            f[i] = f[3];
            f[..3].sort_unstable();
            [f[0], f[1], f[2]]
        };
        for t in 0..5 {
            let nbrs = std::array::from_fn(|i| {
                let shared = face(mesh.verts[t], i);
                let other = (0..5).filter(|&u| u != t).find(|&u| (0..4).any(|j| face(mesh.verts[u], j) == shared));
                other.map_or(INF, |u| u as u32)
            });
            mesh.nbrs.push(nbrs);
        }
        mesh.mark.resize(5, 0);
        mesh
    }

    fn orient(&self, v: [u32; 4]) -> f64 {
        let p = |k: usize| coord(&self.points[v[k] as usize]);
        orient3d(p(0), p(1), p(2), p(3))
    }

    fn in_sphere(&self, v: [u32; 4], q: u32) -> bool {
        let p = |i: u32| coord(&self.points[i as usize]);
        insphere(p(v[0]), p(v[1]), p(v[2]), p(v[3]), p(q)) > 0.0
    }

    /// Whether point `q` lies strictly inside the circumsphere of `t`; for a
    /// ghost: strictly outside its hull face, or on the face's plane and
    /// strictly inside its circumcircle.
    fn conflict(&self, t: u32, q: u32) -> bool {
        let verts = self.verts[t as usize];
        match verts.iter().position(|&v| v == INF) {
            None => self.in_sphere(verts, q),
            Some(k) => {
                let mut cone = verts;
                cone[k] = q;
                let side = self.orient(cone);
                side > 0.0 || (side == 0.0 && self.in_sphere(self.verts[self.nbrs[t as usize][k] as usize], q))
            }
        }
    }

    /// A tetrahedron in conflict with point `q`: the finite one that contains
    /// it, or a ghost whose face it lies strictly outside. A visibility walk
    /// from the last tetrahedron made, starting each step at a random face so
    /// that it cannot cycle.
    fn locate(&mut self, q: u32) -> Result<u32, ()> {
        let mut t = self.last;
        if let Some(k) = self.verts[t as usize].iter().position(|&v| v == INF) {
            t = self.nbrs[t as usize][k];
        }
        let mut previous = INF;
        for _ in 0..4 * self.verts.len() + 64 {
            let verts = self.verts[t as usize];
            let start = self.rng.next() as usize;
            let exit = (0..4).map(|f| (start + f) & 3).find(|&i| {
                let mut cone = verts;
                cone[i] = q;
                self.nbrs[t as usize][i] != previous && self.orient(cone) < 0.0
            });
            let Some(i) = exit else { return Ok(t) };
            previous = t;
            t = self.nbrs[t as usize][i];
            if self.verts[t as usize].contains(&INF) {
                return Ok(t);
            }
        }
        Err(())
    }

    /// Inserts point `q`: finds its cavity and replaces it by the cone from
    /// `q` to the cavity's boundary.
    fn insert(&mut self, q: u32) -> Result<(), ()> {
        let start = self.locate(q)?;
        self.stamp += 1;
        let (inside, outside) = (2 * self.stamp, 2 * self.stamp + 1);
        self.cavity.clear();
        self.boundary.clear();
        self.cavity.push(start);
        self.mark[start as usize] = inside;
        let mut next = 0;
        while let Some(&t) = self.cavity.get(next) {
            next += 1;
            for i in 0..4 {
                let n = self.nbrs[t as usize][i];
                let mark = self.mark[n as usize];
                if mark == inside {
                    continue;
                }
                if mark != outside {
                    if self.conflict(n, q) {
                        self.mark[n as usize] = inside;
                        self.cavity.push(n);
                        continue;
                    }
                    self.mark[n as usize] = outside;
                }
                let back = self.nbrs[n as usize].iter().position(|&m| m == t).ok_or(())?;
                let mut verts = self.verts[t as usize];
                verts[i] = q;
                self.boundary.push(BoundaryFace { verts, face: i, outside: n, back });
            }
        }

        for &t in &self.cavity {
            self.verts[t as usize] = [INF; 4];
            self.free.push(t);
        }
        self.faces.clear();
        for b in &self.boundary {
            let t = match self.free.pop() {
                Some(t) => t,
                None => {
                    self.verts.push([INF; 4]);
                    self.nbrs.push([INF; 4]);
                    self.mark.push(0);
                    self.verts.len() as u32 - 1
                }
            };
            self.verts[t as usize] = b.verts;
            self.nbrs[t as usize][b.face] = b.outside;
            self.nbrs[b.outside as usize][b.back] = t;
            for j in (0..4).filter(|&j| j != b.face) {
                let (k, l) = OTHER[b.face][j];
                let (u, v) = (b.verts[k].min(b.verts[l]), b.verts[k].max(b.verts[l]));
                self.faces.push((u64::from(u) << 32 | u64::from(v), t, j));
            }
            self.last = t;
        }
        // Each face through q and a boundary edge is shared by exactly two new
        // tetrahedra, if the cavity was a topological ball.
        self.faces.sort_unstable_by_key(|f| f.0);
        for pair in self.faces.chunks(2) {
            let [(key_a, a, i), (key_b, b, j)] = pair else { return Err(()) };
            if key_a != key_b {
                return Err(());
            }
            self.nbrs[*a as usize][*i] = *b;
            self.nbrs[*b as usize][*j] = *a;
        }
        Ok(())
    }

    /// The finite tetrahedra, flipped to positive volume.
    fn finish(self) -> Delaunay {
        let tets = self.verts.iter().filter(|v| !v.contains(&INF)).map(|&[a, b, c, d]| [a, b, d, c]).collect();
        Delaunay { tets }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_single_tetrahedron_comes_back_positively_oriented() {
        let points = [[0.0, 0.0, 0.0], [0.0, 1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]];
        let d = tetrahedralize(&points).unwrap();
        assert_eq!(d.tets.len(), 1);
        let [a, b, c, e] = d.tets[0].map(|i| points[i as usize]);
        let sub = |p: [f64; 3], q: [f64; 3]| [p[0] - q[0], p[1] - q[1], p[2] - q[2]];
        let (u, v, w) = (sub(b, a), sub(c, a), sub(e, a));
        let det = u[0] * (v[1] * w[2] - v[2] * w[1]) - u[1] * (v[0] * w[2] - v[2] * w[0])
            + u[2] * (v[0] * w[1] - v[1] * w[0]);
        assert!(det > 0.0, "signed volume {det}");
        assert_eq!(d.edges(), vec![(0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3)]);
    }

    /// Adjacency is symmetric and shares three vertices, finite tetrahedra
    /// are positive, and each ghost's INF lies beyond its hull face.
    fn assert_consistent(mesh: &Mesh<'_>) {
        let live = |t: usize| mesh.verts[t] != [INF; 4];
        for t in (0..mesh.verts.len()).filter(|&t| live(t)) {
            let verts = mesh.verts[t];
            for i in 0..4 {
                let n = mesh.nbrs[t][i] as usize;
                assert!(live(n), "{t} {verts:?}: neighbour {i} is free");
                assert_eq!(mesh.nbrs[n].iter().filter(|&&m| m as usize == t).count(), 1, "{t}: neighbour {n}");
                let shared = (0..4).filter(|&j| j != i && mesh.verts[n].contains(&verts[j])).count();
                assert_eq!(shared, 3, "{t} {verts:?} and {n} {:?}", mesh.verts[n]);
            }
            match verts.iter().position(|&v| v == INF) {
                None => assert!(mesh.orient(verts) > 0.0, "{t} {verts:?} is not positive"),
                Some(k) => {
                    let inner = mesh.verts[mesh.nbrs[t][k] as usize];
                    let apex = *inner.iter().find(|v| !verts.contains(v)).unwrap();
                    let mut cone = verts;
                    cone[k] = apex;
                    assert!(mesh.orient(cone) < 0.0, "ghost {t} {verts:?} faces inwards");
                }
            }
        }
    }

    #[test]
    fn the_mesh_stays_consistent_after_every_insertion() {
        let mut rng = SplitMix64(1);
        let random: Vec<[f64; 3]> = (0..300).map(|_| [(); 3].map(|()| rng.next() as f64)).collect();
        let lattice: Vec<[f64; 3]> = (0..125).map(|i| [i % 5, i / 5 % 5, i / 25].map(f64::from)).collect();
        for points in [random, lattice] {
            let order = insertion_order(&points);
            let first = first_tetrahedron(&points, &order).unwrap();
            let mut mesh = Mesh::new(&points, first);
            assert_consistent(&mesh);
            for &p in order.iter().filter(|p| !first.contains(p)) {
                mesh.insert(p).unwrap();
                assert_consistent(&mesh);
            }
        }
    }

    #[test]
    fn hilbert_neighbours_along_the_curve_are_adjacent_cells() {
        let n = 8u32;
        let shift = HILBERT_BITS - 3;
        let mut cells: Vec<[u32; 3]> = (0..n * n * n).map(|i| [i % n, i / n % n, i / n / n]).collect();
        cells.sort_by_key(|c| hilbert_index(c.map(|x| x << shift)));
        for pair in cells.windows(2) {
            let steps: u32 = (0..3).map(|k| pair[0][k].abs_diff(pair[1][k])).sum();
            assert_eq!(steps, 1, "{:?} -> {:?}", pair[0], pair[1]);
        }
    }
}
