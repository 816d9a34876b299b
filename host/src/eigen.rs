//! The highest natural frequency of a specimen (docs/model.md, "Time step"): the largest
//! eigenvalue of M^-1 K over all 6 degrees of freedom per particle
//! (translations with the mass m, rotations with the inertia I_p), found
//! by Lanczos iteration on the symmetric M^-1/2 K M^-1/2.
//!
//! K is never assembled: each product K u is a central difference of the
//! kernel's own beam force law ([`shatter_kernel::beam::respond_rotated`],
//! through [`shatter_kernel::beam_lanes::loads_blocked`]),
//! K u = -(F(x + h u) - F(x - h u))/(2 h), with translations added to the
//! positions and rotations applied as small lab-frame rotation vectors to
//! the orientations (torque is the force conjugate to them). That is the
//! stiffness the time step actually sees (the co-rotational kinematics,
//! the beam law, the end-angle definitions), without a second,
//! hand-derived 12 x 12 beam matrix that could disagree with it. Contacts
//! are left out: in the stress-free reference state every bonded overlap
//! is the stored xi0 and a Hertz contact at zero overlap has zero
//! stiffness. Both beam laws derive from an energy, so K is symmetric
//! ([`mass_scaled_stiffness`] lets a test check it).
//!
//! The search is the start-up check of every impact and bench (BENCHMARKS.md,
//! "The start-up check", "The Lanczos stop", "The start-up check without
//! its basis"). It stops as soon as its largest Ritz value has settled
//! (`SETTLE_TOLERANCE`; 62 of the at most 120 steps on the paper sphere).
//!
//! # Why no reorthogonalisation
//! Only the largest eigenvalue is wanted, and the Lanczos recurrence finds
//! the extremes of the spectrum first. In floating point its vectors lose
//! orthogonality once a Ritz value has converged, and the tridiagonal
//! matrix then grows copies ("ghosts") of converged values; but every Ritz
//! value stays inside the spectrum's interval up to rounding (Paige's
//! analysis of the finite-precision recurrence), so no ghost lies above
//! lambda_max and the largest Ritz value converges to it as it would with
//! an orthogonal basis. Each step therefore orthogonalises against the last
//! two vectors only (the recurrence's alpha and beta) and keeps no basis.
//! A full reorthogonalisation would take the same 62 steps on the paper
//! sphere and give omega_max within 2e-10 (relative) of this search's
//! (BENCHMARKS.md, "The start-up check without its basis"), and it would
//! stream a basis of up to 62 vectors of 126,666 values (61 MB) twice a step.
//! A test compares the search with a dense eigensolver.
//!
//! # Products
//! The beams' axes and constants are formed once, in the step's blocks of
//! four ([`shatter_kernel::beam_lanes::BeamBlock`]), and each product's
//! responses run four beams at a time on the caller's [`Executor`]'s beam
//! path in parallel tasks over fixed ranges of beams; each particle then
//! sums its beams' loads in beam order, in parallel tasks over fixed
//! ranges of particles. The tasks do not depend on the thread count and
//! every sum runs in a fixed order, so the bits are those of a serial
//! search on any number of threads.

use nalgebra::{DMatrix, SymmetricEigen};
use rand::{RngExt, SeedableRng};
use serde::Serialize;
use shatter_kernel::Executor;
use shatter_kernel::beam::{BeamAxes, BeamConstants, BeamStiffness};
use shatter_kernel::beam_lanes::{BeamBlock, loads_blocked};
use shatter_kernel::math::{Quat, Rotation, Vec3};
use shatter_kernel::sets::{BeamInit, ParticleInit};

/// Beams per task of a product's parallel beam responses: fixed, so the
/// tasks (and the bits) do not depend on the thread count.
const BEAMS_PER_TASK: usize = 4096;

/// Why the highest frequency could not be computed (a specimen without
/// beams, a particle without mass, a degenerate spectrum): one line.
#[derive(Clone, Debug, PartialEq)]
pub struct EigenError(pub String);

impl std::fmt::Display for EigenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for EigenError {}

/// The warning level of omega_max dt (docs/model.md, "Time step") \[-\].
pub const OMEGA_DT_LIMIT: f64 = 0.25;

/// The result of the eigenvalue search.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct EigenResult {
    /// Highest natural angular frequency omega_max \[rad/s\].
    pub omega_max_rad_s: f64,
    /// omega_max dt for `dt_s` \[-\].
    pub omega_max_dt: f64,
    /// The time step it refers to \[s\].
    pub dt_s: f64,
    /// Lanczos iterations taken.
    pub iterations: usize,
    /// Change of the largest Ritz value over the last tenth of the
    /// iterations, relative \[-\] (a convergence indicator).
    pub last_change: f64,
    /// Whether omega_max dt exceeds [`OMEGA_DT_LIMIT`].
    pub warning: bool,
}

/// The beams as the products read them, formed once for the whole search:
/// their ends, their axes and law constants in the step's blocks of four,
/// and each particle's beams in beam order.
struct Beams {
    ends: Vec<[usize; 2]>,
    blocks: Vec<BeamBlock>,
    /// `entries[rows[p]..rows[p + 1]]`: particle p's beams, beam * 2 + end
    /// (0 = i, 1 = j), in beam order.
    rows: Vec<usize>,
    entries: Vec<usize>,
}

impl Beams {
    /// The beams of `beams` over `n` particles (every end below `n`).
    fn new(n: usize, beams: &[BeamInit], stiffness: &BeamStiffness) -> Self {
        let ends: Vec<[usize; 2]> = beams.iter().map(|b| [b.i as usize, b.j as usize]).collect();
        let mut blocks = vec![BeamBlock::ZERO; beams.len().div_ceil(4)];
        for (k, b) in beams.iter().enumerate() {
            let r = &b.reference;
            let axes = BeamAxes { b_i: r.b_i, b_j: r.b_j, c_i: r.c_i, c_j: r.c_j };
            blocks[k / 4].set_axes(k % 4, &axes);
            blocks[k / 4].set_constants(k % 4, &BeamConstants::new(r.l0, stiffness));
        }
        let mut rows = vec![0; n + 1];
        for e in ends.iter().flatten() {
            rows[e + 1] += 1;
        }
        for p in 0..n {
            rows[p + 1] += rows[p];
        }
        let mut next = rows.clone();
        let mut entries = vec![0; 2 * ends.len()];
        for (k, e) in ends.iter().enumerate() {
            for (end, &p) in e.iter().enumerate() {
                entries[next[p]] = 2 * k + end;
                next[p] += 1;
            }
        }
        Self { ends, blocks, rows, entries }
    }

    /// Beam `m`'s loads by the scalar law: the force on j, the torques on
    /// i and on j.
    fn scalar(&self, m: usize, x: &[Vec3], r: &[Rotation]) -> [Vec3; 3] {
        let [i, j] = self.ends[m];
        self.blocks[m / 4].scalar_loads(m % 4, &x[i], &x[j], &r[i], &r[j])
    }

    /// The generalised forces (force, torque per particle) of the beams at
    /// positions `x` \[m\] and orientations `r`: the responses in parallel
    /// tasks into `resp` (force on j, torque on i, torque on j per beam),
    /// four beams at a time on the executor's beam path (bit for bit the
    /// scalar law on every path), then each particle's sum over its beams in
    /// beam order, in parallel over particles: the bits of one serial loop
    /// over the beams that adds each response to its two ends.
    fn loads<E: Executor>(&self, x: &[Vec3], r: &[Rotation], resp: &mut [[Vec3; 3]], out: &mut [[Vec3; 2]], exec: &E) {
        let path = exec.beam_path();
        let mut tasks: Vec<(usize, &mut [[Vec3; 3]])> =
            resp.chunks_mut(BEAMS_PER_TASK).enumerate().map(|(t, c)| (t * BEAMS_PER_TASK, c)).collect();
        exec.run(&mut tasks, &|task: &mut (usize, &mut [[Vec3; 3]])| {
            let start = task.0;
            for (q, o) in task.1.chunks_mut(4).enumerate() {
                let m = start + 4 * q;
                let (i, j) = (self.ends.get(m..m + 4), self.blocks.get(m / 4));
                let four = match (i, j) {
                    (Some(e), Some(block)) => {
                        loads_blocked(path, x, r, [0, 1, 2, 3].map(|k| e[k][0]), [0, 1, 2, 3].map(|k| e[k][1]), block)
                    }
                    _ => None,
                };
                for (k, o) in o.iter_mut().enumerate() {
                    *o = match &four {
                        Some(f) => f[k],
                        None => self.scalar(m + k, x, r),
                    };
                }
            }
        });
        let resp = &*resp;
        let mut parts: Vec<(usize, &mut [[Vec3; 2]])> =
            out.chunks_mut(PARTICLES_PER_TASK).enumerate().map(|(t, c)| (t * PARTICLES_PER_TASK, c)).collect();
        exec.run(&mut parts, &|part: &mut (usize, &mut [[Vec3; 2]])| {
            for (o, sum) in part.1.iter_mut().enumerate() {
                let p = part.0 + o;
                let (mut f, mut t) = (Vec3::zeros(), Vec3::zeros());
                for &e in &self.entries[self.rows[p]..self.rows[p + 1]] {
                    let r = &resp[e / 2];
                    if e % 2 == 0 {
                        f -= r[0];
                        t += r[1];
                    } else {
                        f += r[0];
                        t += r[2];
                    }
                }
                *sum = [f, t];
            }
        });
    }
}

/// Particles per task of a product's sums: fixed, as [`BEAMS_PER_TASK`].
const PARTICLES_PER_TASK: usize = 2048;

fn rotated(q: &Quat, theta: &Vec3) -> Quat {
    let angle = theta.norm();
    if angle == 0.0 {
        return *q;
    }
    let axis = theta / angle;
    let h = 0.5 * angle;
    Quat::from_parts(h.cos(), axis * h.sin()) * q
}

/// Matrix-free products with A = M^-1/2 K M^-1/2.
struct Operator<'a> {
    particles: &'a [ParticleInit],
    beams: Beams,
    /// 1/sqrt(m), 1/sqrt(I) per particle.
    scale: Vec<[f64; 2]>,
    /// Length that sets the finite-difference step \[m\].
    length: f64,
    x: Vec<Vec3>,
    /// The orientations of one evaluation as rotation matrices.
    r: Vec<Rotation>,
    plus: Vec<[Vec3; 2]>,
    minus: Vec<[Vec3; 2]>,
    /// The beam responses of one evaluation (see [`Beams::loads`]).
    resp: Vec<[Vec3; 3]>,
}

impl Operator<'_> {
    fn apply<E: Executor>(&mut self, w: &[f64], out: &mut [f64], exec: &E) {
        let n = self.particles.len();
        // u = M^-1/2 w, scaled so that its largest translation is 1e-7 of the
        // length scale and its largest rotation 1e-7 rad.
        let u = |i: usize, s: usize| -> Vec3 {
            let o = 6 * i + 3 * s;
            Vec3::new(w[o], w[o + 1], w[o + 2]) * self.scale[i][s]
        };
        let mut big = 0.0f64;
        for i in 0..n {
            big = big.max(u(i, 0).norm() / self.length).max(u(i, 1).norm());
        }
        if big == 0.0 {
            out.iter_mut().for_each(|o| *o = 0.0);
            return;
        }
        let h = 1e-7 / big;
        for (sign, buf) in [(1.0, 0usize), (-1.0, 1)] {
            for i in 0..n {
                let p = &self.particles[i];
                self.x[i] = p.position + u(i, 0) * (sign * h);
                self.r[i] = Rotation::from_unit(&rotated(&p.orientation, &(u(i, 1) * (sign * h))));
            }
            let target = if buf == 0 { &mut self.plus } else { &mut self.minus };
            self.beams.loads(&self.x, &self.r, &mut self.resp, target, exec);
        }
        for i in 0..n {
            for s in 0..2 {
                let ku = -(self.plus[i][s] - self.minus[i][s]) / (2.0 * h);
                for c in 0..3 {
                    out[6 * i + 3 * s + c] = ku[c] * self.scale[i][s];
                }
            }
        }
    }
}

/// The dot product in four interleaved partial sums (entries k, k + 4,
/// k + 8, ... in sum k), added as (s0 + s1) + (s2 + s3), then the tail: a
/// fixed order that the compiler can keep in one vector register, where a
/// single running sum waits on each addition's latency.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len().min(b.len());
    let (a, b) = (&a[..n], &b[..n]);
    let mut s = [0.0f64; 4];
    for (x, y) in a.chunks_exact(4).zip(b.chunks_exact(4)) {
        for k in 0..4 {
            s[k] += x[k] * y[k];
        }
    }
    let tail = n / 4 * 4;
    a[tail..].iter().zip(&b[tail..]).fold((s[0] + s[1]) + (s[2] + s[3]), |t, (x, y)| t + x * y)
}

/// Entries per task of the orthogonalisation's update: fixed, so the
/// tasks (and the bits) do not depend on the thread count.
const ROWS_PER_TASK: usize = 8192;

/// `w` minus its parts along the orthonormal `basis` (the last Lanczos
/// vectors), in one classical Gram-Schmidt pass: every coefficient from
/// the same `w` (in parallel, one task per vector), then `w -= c_b b` for
/// the vectors in order, entry by entry (in parallel over fixed ranges of
/// entries).
fn orthogonalise<E: Executor>(w: &mut [f64], basis: &[Vec<f64>], exec: &E) {
    let mut coefficients: Vec<(usize, f64)> = (0..basis.len()).map(|b| (b, 0.0)).collect();
    {
        let w = &*w;
        exec.run(&mut coefficients, &|c: &mut (usize, f64)| c.1 = dot(w, &basis[c.0]));
    }
    let mut rows: Vec<(usize, &mut [f64])> =
        w.chunks_mut(ROWS_PER_TASK).enumerate().map(|(t, r)| (t * ROWS_PER_TASK, r)).collect();
    exec.run(&mut rows, &|t: &mut (usize, &mut [f64])| {
        let start = t.0;
        for (b, &(_, c)) in basis.iter().zip(&coefficients) {
            t.1.iter_mut().zip(&b[start..]).for_each(|(x, y)| *x -= c * y);
        }
    });
}

fn operator<'a>(particles: &'a [ParticleInit], beams: &'a [BeamInit], stiffness: BeamStiffness) -> Operator<'a> {
    let n = particles.len();
    let length = beams.iter().map(|b| b.reference.l0).sum::<f64>() / beams.len().max(1) as f64;
    Operator {
        particles,
        scale: particles.iter().map(|p| [1.0 / p.mass.sqrt(), 1.0 / p.inertia.sqrt()]).collect(),
        length,
        x: vec![Vec3::zeros(); n],
        r: vec![Rotation::from_unit(&Quat::identity()); n],
        plus: vec![[Vec3::zeros(); 2]; n],
        minus: vec![[Vec3::zeros(); 2]; n],
        resp: vec![[Vec3::zeros(); 3]; beams.len()],
        beams: Beams::new(n, beams, &stiffness),
    }
}

/// The dense M^-1/2 K M^-1/2 \[1/s^2\] of a small specimen (6 DOF per
/// particle: translation, then rotation), column by column through the same
/// finite differences as [`highest_frequency`]; for tests of its symmetry.
pub fn mass_scaled_stiffness(particles: &[ParticleInit], beams: &[BeamInit], stiffness: BeamStiffness) -> DMatrix<f64> {
    let exec = shatter_kernel::Serial;
    let dim = 6 * particles.len();
    let mut op = operator(particles, beams, stiffness);
    let mut k = DMatrix::zeros(dim, dim);
    let (mut e, mut col) = (vec![0.0; dim], vec![0.0; dim]);
    for c in 0..dim {
        e[c] = 1.0;
        op.apply(&e, &mut col, &exec);
        e[c] = 0.0;
        k.column_mut(c).copy_from_slice(&col);
    }
    k
}

/// omega_max of `particles` joined by `beams` with section stiffness
/// `stiffness`, by at most `iterations` Lanczos steps (fewer when the
/// largest Ritz value has settled: `SETTLE_TOLERANCE`); omega_max dt for
/// `dt` \[s\]; the products' beam responses run on `exec` (the result
/// does not depend on its thread count).
pub fn highest_frequency<E: Executor>(
    particles: &[ParticleInit],
    beams: &[BeamInit],
    stiffness: BeamStiffness,
    dt: f64,
    iterations: usize,
    exec: &E,
) -> Result<EigenResult, EigenError> {
    let n = particles.len();
    if n < 2 || beams.is_empty() {
        return Err(EigenError("eigenvalues: need at least two particles and one beam".into()));
    }
    if particles.iter().any(|p| !(p.mass > 0.0 && p.inertia > 0.0)) {
        return Err(EigenError("eigenvalues: every particle needs a positive mass and inertia".into()));
    }
    if beams.iter().any(|b| b.i as usize >= n || b.j as usize >= n) {
        return Err(EigenError(format!("eigenvalues: a beam names a particle past the {n} there are")));
    }
    let mut op = operator(particles, beams, stiffness);
    let dim = 6 * n;
    let steps = iterations.clamp(1, dim);
    let mut rng = rand_pcg::Pcg64::seed_from_u64(0x5eed_e16e);
    let mut v: Vec<f64> = (0..dim).map(|_| rng.random::<f64>() - 0.5).collect();
    let norm = dot(&v, &v).sqrt();
    v.iter_mut().for_each(|x| *x /= norm);
    // The last two Lanczos vectors: the three-term recurrence needs no more.
    let mut last: Vec<Vec<f64>> = vec![v];
    let (mut alpha, mut beta) = (Vec::new(), Vec::new());
    let mut w = vec![0.0; dim];
    let mut ritz = Vec::new();
    for k in 0..steps {
        let now = last.len() - 1;
        op.apply(&last[now], &mut w, exec);
        let a = dot(&w, &last[now]);
        alpha.push(a);
        // w minus its parts along the last two vectors (alpha and beta of
        // the recurrence, as dot products of this w).
        orthogonalise(&mut w, &last, exec);
        ritz.push(largest_ritz(&alpha, &beta));
        let b = dot(&w, &w).sqrt();
        let scale = alpha.iter().fold(0.0f64, |m, a| m.max(a.abs()));
        if k + 1 == steps || b <= 1e-9 * scale || converged(&ritz) {
            break;
        }
        beta.push(b);
        let next = w.iter().map(|x| x / b).collect();
        if last.len() == 2 {
            last.remove(0);
        }
        last.push(next);
    }
    let lambda = *ritz.last().expect("one iteration at least");
    if !(lambda.is_finite() && lambda > 0.0) {
        return Err(EigenError(format!("eigenvalues: largest eigenvalue {lambda} is not positive")));
    }
    let back = ritz.len() - 1 - ritz.len() / 10;
    let last_change = (lambda - ritz[back]).abs() / lambda;
    let omega = lambda.sqrt();
    Ok(EigenResult {
        omega_max_rad_s: omega,
        omega_max_dt: omega * dt,
        dt_s: dt,
        iterations: ritz.len(),
        last_change,
        warning: omega * dt > OMEGA_DT_LIMIT,
    })
}

/// Iterations over which the largest Ritz value must have settled for
/// the search to stop before its maximum.
const SETTLE_WINDOW: usize = 10;

/// Largest relative change of the largest Ritz value over
/// [`SETTLE_WINDOW`] iterations that counts as converged \[-\]. The value
/// rises monotonically towards lambda_max (each is a Rayleigh quotient of
/// a growing space); on the paper sphere it changes by 6e-11 between
/// iterations 45 and 50 and settles at the rounding noise (1e-15) by 60,
/// on the 8 mm sphere by 70 (BENCHMARKS.md, "The Lanczos stop"). A stop
/// at 1e-12 is three orders of magnitude above that noise and nine below
/// the three figures anything reports of omega_max dt: the search stops
/// after 62 steps on the paper sphere and 73 on the 8 mm one, within 2e-15
/// of the value after all 120.
const SETTLE_TOLERANCE: f64 = 1e-12;

/// Whether the largest Ritz values `ritz` (one per iteration so far) have
/// settled: changed by at most [`SETTLE_TOLERANCE`] of the last over the
/// last [`SETTLE_WINDOW`] iterations.
fn converged(ritz: &[f64]) -> bool {
    let k = ritz.len();
    k > SETTLE_WINDOW && {
        let (now, then) = (ritz[k - 1], ritz[k - 1 - SETTLE_WINDOW]);
        (now - then).abs() <= SETTLE_TOLERANCE * now.abs()
    }
}

/// The largest eigenvalue of the tridiagonal matrix with diagonal `alpha`
/// and off-diagonal `beta` (one shorter, or as long when the last entry is
/// not yet used).
fn largest_ritz(alpha: &[f64], beta: &[f64]) -> f64 {
    let m = alpha.len();
    let t = DMatrix::from_fn(m, m, |r, c| {
        if r == c {
            alpha[r]
        } else if r + 1 == c || c + 1 == r {
            beta[r.min(c)]
        } else {
            0.0
        }
    });
    SymmetricEigen::new(t).eigenvalues.iter().cloned().fold(f64::NEG_INFINITY, f64::max)
}
