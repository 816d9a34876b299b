//! The stress field of a bonded-particle state (docs/stress-field.md).
//!
//! Each particle's stress is the virial of the forces its beams, its
//! contacts and the plate exert on it, over its share of the specimen's
//! volume:
//!
//! sigma_i = (1/V_i) sym( sum_c (x_c - x_i) (x) f_c ),
//!
//! with f_c the force on i \[N\] at the interaction point x_c \[m\] and
//! sym(A) = (A + A^T)/2. Tension is positive (the mechanics convention): a
//! compressed contact pushes i away from x_c, so (x_c - x_i).f_c < 0 and
//! the normal stress along the contact is negative; the pressure p =
//! -tr(sigma)/3 is then positive in compression. The dynamic (momentum
//! flux) term is left out: the field is the one the forces carry.
//!
//! Both ends of a pair use the same point x_c (a beam: the chord's
//! midpoint; a contact: the middle of the overlap on the line of centres;
//! the plate: the plate's surface below the particle), so the volume
//! integral of the field is the pair virial -d (x) f_j exactly.
//!
//! V_i is the particle's share of the specimen's volume: its sphere's
//! volume over the packing's solid fraction, V_i = (4/3 pi R_i^3) V/sum_k
//! (4/3 pi R_k^3), so the V_i add up to the specimen volume V.
//!
//! The forces are evaluated with the kernel's own laws ([`beam::respond`],
//! [`contacts::respond`], [`plate::respond`]) from the state the step ended
//! on, with the run's reading of the contact between bonded particles.
//! Under the Cundall-Strack tangential law the plate's springs are the
//! state's, but a particle pair's tangential force is the history-free
//! one: the springs of pairs live in the contact history, in the
//! stepper's order.

use std::collections::HashMap;

use nalgebra::{Matrix3, SymmetricEigen};
use shatter_kernel::Vec3;
use shatter_kernel::beam::{self, BeamFrame, BeamResponse, BeamStiffness};
use shatter_kernel::contacts::{self, Body};
use shatter_kernel::params::{BondedContact, Damping, Tangential};
use shatter_kernel::plate::{self, PlateSpring};

use crate::simulation::Simulation;

/// A symmetric stress tensor in the lab frame \[Pa\], tension positive.
pub type Stress = Matrix3<f64>;

/// Adds the symmetrised dyad of lever arm `arm` \[m\] and force `f` \[N\].
#[inline]
fn add_dyad(s: &mut Stress, arm: &Vec3, f: &Vec3) {
    let d = arm * f.transpose();
    *s += 0.5 * (d + d.transpose());
}

/// The kernel's response of the beam at position `k` of the set, at the
/// current state.
pub fn beam_response(sim: &Simulation, k: usize) -> BeamResponse {
    let (ps, beams) = (&sim.state.particles, &sim.state.beams);
    let a = beams.arena();
    let (i, j) = beams.ends(k);
    let (i, j) = (i as usize, j as usize);
    let frame = BeamFrame { l0: a.l0[k], b_i: a.b_i[k], b_j: a.b_j[k], c_i: a.c_i[k], c_j: a.c_j[k] };
    let x = ps.positions();
    let stiffness = BeamStiffness::from_params(&sim.model.beam);
    beam::respond(&x[i], &x[j], &ps.orientation(i), &ps.orientation(j), &frame, &stiffness)
}

/// Particle `k` as a contact sees it.
fn body(ps: &shatter_kernel::ParticleSet<crate::storage::VecStorage>, k: usize) -> Body {
    Body { x: ps.position(k), v: ps.velocity(k), omega: ps.angular_velocity(k), r: ps.radius(k), m: ps.mass(k) }
}

/// A uniform grid of the particles' positions for the contact search,
/// rebuilt when some particle has moved more than half its skin.
struct Grid {
    cell: f64,
    cells: HashMap<(i64, i64, i64), Vec<u32>>,
    built_at: Vec<Vec3>,
    skin: f64,
}

impl Grid {
    fn key(&self, x: &Vec3) -> (i64, i64, i64) {
        let k = |v: f64| (v / self.cell).floor() as i64;
        (k(x.x), k(x.y), k(x.z))
    }

    fn build(positions: &[Vec3], r_max: f64) -> Self {
        let skin = 0.2 * r_max;
        let mut g = Self { cell: 2.0 * r_max + skin, cells: HashMap::new(), built_at: positions.to_vec(), skin };
        for (i, x) in positions.iter().enumerate() {
            let key = g.key(x);
            g.cells.entry(key).or_default().push(i as u32);
        }
        g
    }

    fn stale(&self, positions: &[Vec3]) -> bool {
        let limit = 0.25 * self.skin * self.skin;
        positions.iter().zip(&self.built_at).any(|(a, b)| (a - b).norm_squared() > limit)
    }

    /// Calls `f` with every particle listed near where `i` was at the build.
    fn for_each_near(&self, i: usize, mut f: impl FnMut(usize)) {
        let (a, b, c) = self.key(&self.built_at[i]);
        for da in -1..=1 {
            for db in -1..=1 {
                for dc in -1..=1 {
                    if let Some(v) = self.cells.get(&(a + da, b + db, c + dc)) {
                        v.iter().for_each(|&j| f(j as usize));
                    }
                }
            }
        }
    }
}

/// What the virial needs besides the state: each particle's volume, its
/// beams and the bonded pairs' initial overlaps, and the contact grid.
pub struct VirialProbe {
    /// V_i \[m^3\].
    volumes: Vec<f64>,
    /// Ids of the beams at each particle.
    beams_of: Vec<Vec<u32>>,
    /// The position of each beam id in the set, and the set's generation
    /// it is for.
    position_of: Vec<usize>,
    generation: Option<u64>,
    /// xi0 of each bonded pair (i < j) with a positive initial overlap \[m\].
    xi0: HashMap<(u32, u32), f64>,
    r_max: f64,
    grid: Option<Grid>,
}

impl VirialProbe {
    /// A probe of `sim`, whose particles fill a specimen of volume
    /// `volume_m3` \[m^3\].
    pub fn new(sim: &Simulation, volume_m3: f64) -> Self {
        let ps = &sim.state.particles;
        let radii = ps.radii();
        let solid: f64 = radii.iter().map(|r| r * r * r).sum();
        let volumes = radii.iter().map(|r| r * r * r * volume_m3 / solid).collect();
        let beams = &sim.state.beams;
        let arena = beams.arena();
        let mut beams_of = vec![Vec::new(); ps.len()];
        let mut xi0 = HashMap::new();
        for k in 0..beams.len() {
            let (i, j) = beams.ends(k);
            let id = arena.id[k];
            beams_of[i as usize].push(id);
            beams_of[j as usize].push(id);
            let x = arena.xi0[k];
            if x > 0.0 {
                xi0.insert((i.min(j), i.max(j)), x);
            }
        }
        let r_max = radii.iter().fold(0.0f64, |m, &r| m.max(r));
        Self { volumes, beams_of, position_of: Vec::new(), generation: None, xi0, r_max, grid: None }
    }

    /// Particle i's volume V_i \[m^3\].
    pub fn volume(&self, i: usize) -> f64 {
        self.volumes[i]
    }

    /// Every particle's volume \[m^3\].
    pub fn volumes(&self) -> &[f64] {
        &self.volumes
    }

    /// Brings the beam positions and the contact grid up to the state.
    pub fn update(&mut self, sim: &Simulation) {
        let beams = &sim.state.beams;
        if self.generation != Some(beams.generation()) {
            let ids = &beams.arena().id;
            self.position_of = vec![usize::MAX; beams.len()];
            for (k, &id) in ids.iter().enumerate().take(beams.len()) {
                self.position_of[id as usize] = k;
            }
            self.generation = Some(beams.generation());
        }
        let x = sim.state.particles.positions();
        if self.grid.as_ref().is_none_or(|g| g.stale(x)) {
            self.grid = Some(Grid::build(x, self.r_max));
        }
    }

    /// The virial stress of particle `i` \[Pa\] (call [`Self::update`] after
    /// every step first).
    pub fn stress(&self, sim: &Simulation, i: usize) -> Stress {
        let mut s = self.force_moment(sim, i);
        s /= self.volumes[i];
        s
    }

    /// sym(sum_c (x_c - x_i) (x) f_c) of particle i \[N m\].
    fn force_moment(&self, sim: &Simulation, i: usize) -> Stress {
        let mut s = Stress::zeros();
        self.for_each_load(sim, i, |arm, f| add_dyad(&mut s, arm, f));
        s
    }

    /// The total force on particle i from its beams, contacts and the
    /// plate \[N\]: what the virial is made of (a test compares it with the
    /// kernel's).
    pub fn force(&self, sim: &Simulation, i: usize) -> Vec3 {
        let mut total = Vec3::zeros();
        self.for_each_load(sim, i, |_, f| total += f);
        total
    }

    /// Calls `load` with the lever arm x_c - x_i \[m\] and the force on i
    /// \[N\] of each of particle i's intact beams, contacts and its plate
    /// contact.
    fn for_each_load(&self, sim: &Simulation, i: usize, mut load: impl FnMut(&Vec3, &Vec3)) {
        let model = &sim.model;
        let ps = &sim.state.particles;
        let x = ps.positions();
        // Beams.
        let beams = &sim.state.beams;
        for &id in &self.beams_of[i] {
            let k = self.position_of[id as usize];
            if beams.is_broken(k) {
                continue;
            }
            let (bi, bj) = beams.ends(k);
            let (bi, bj) = (bi as usize, bj as usize);
            let f = beam_response(sim, k).f_j;
            load(&((x[bi] + x[bj]) * 0.5 - x[i]), &if i == bj { f } else { -f });
        }
        // Contacts.
        if let Some(grid) = &self.grid {
            grid.for_each_near(i, |j| {
                if j == i {
                    return;
                }
                let (lo, hi) = (i.min(j), i.max(j));
                if let Some((point, f_hi)) = self.pair(sim, lo, hi) {
                    load(&(point - x[i]), &if i == hi { f_hi } else { -f_hi });
                }
            });
        }
        // The plate.
        if let Some(p) = &model.plate {
            let (mu, damping) = (model.contact.friction, model.contact.damping);
            let e_w = model.plate_modulus(p);
            let b = body(ps, i);
            let touch = match model.contact.tangential {
                Tangential::Spring { stiffness_ratio, plate: true, .. } => {
                    let sp = PlateSpring {
                        spring: ps.arena().plate_spring[i],
                        energy: ps.arena().plate_spring_energy[i],
                        ratio: stiffness_ratio,
                        advance: 0.0,
                        dt: model.dt,
                    };
                    plate::respond_spring(&b, p.height, e_w, mu, &damping, &sp).map(|(r, _, _)| r)
                }
                _ => plate::respond(&b, p.height, e_w, mu, &damping),
            };
            if let Some(r) = touch {
                load(&Vec3::new(0.0, 0.0, p.height - x[i].z), &r.force);
            }
        }
    }

    /// The contact between particles `lo` < `hi`, if they touch: the
    /// contact point \[m\] (the middle of the overlap on the line of
    /// centres) and the force on `hi` \[N\].
    fn pair(&self, sim: &Simulation, lo: usize, hi: usize) -> Option<(Vec3, Vec3)> {
        let ps = &sim.state.particles;
        let x = ps.positions();
        let d = x[hi] - x[lo];
        let reach = ps.radius(lo) + ps.radius(hi);
        if d.norm_squared() >= reach * reach {
            return None;
        }
        let xi0 = self.xi0.get(&(lo as u32, hi as u32)).copied().unwrap_or(0.0);
        let c = &sim.model.contact;
        // What acts between a pair joined by an intact beam, as the kernel's
        // contact phase reads it.
        let undamped = Damping::Rate { gamma_n: 0.0, gamma_t: 0.0 };
        let law = match c.bonded {
            BondedContact::Hertz => &c.damping,
            BondedContact::Undamped if self.joined(sim, lo, hi) => &undamped,
            BondedContact::Excluded if self.joined(sim, lo, hi) => return None,
            _ => &c.damping,
        };
        let r = contacts::respond(&body(ps, lo), &body(ps, hi), xi0, c.pair_modulus(), c.friction, law);
        if r.f_j == Vec3::zeros() {
            return None;
        }
        let dist = d.norm();
        Some((x[lo] + d * ((ps.radius(lo) - 0.5 * (reach - dist)) / dist), r.f_j))
    }

    /// Whether `i` and `j` are joined by an intact beam.
    fn joined(&self, sim: &Simulation, i: usize, j: usize) -> bool {
        let beams = &sim.state.beams;
        self.beams_of[i].iter().any(|&id| {
            let k = self.position_of[id as usize];
            let (a, b) = beams.ends(k);
            (a as usize == j || b as usize == j) && !beams.is_broken(k)
        })
    }

    /// Every touching pair (i < j) and its normal force on j \[N\] (the
    /// force's component along the line of centres), in index order (call
    /// [`Self::update`] first).
    pub fn contacts(&self, sim: &Simulation) -> Vec<(usize, usize, f64)> {
        let x = sim.state.particles.positions();
        let mut out = Vec::new();
        let Some(grid) = &self.grid else { return out };
        for i in 0..x.len() {
            let mut near = Vec::new();
            grid.for_each_near(i, |j| {
                if j > i {
                    near.push(j);
                }
            });
            near.sort_unstable();
            for j in near {
                if let Some((_, f)) = self.pair(sim, i, j) {
                    out.push((i, j, f.dot(&(x[j] - x[i]).normalize())));
                }
            }
        }
        out
    }

    /// Where beam `id` is in the set now (after [`Self::update`]).
    pub fn beam_position(&self, id: u32) -> usize {
        self.position_of[id as usize]
    }

    /// The stress of every particle \[Pa\] (calls [`Self::update`]).
    pub fn field(&mut self, sim: &Simulation) -> Vec<Stress> {
        self.update(sim);
        (0..sim.state.particles.len()).map(|i| self.stress(sim, i)).collect()
    }
}

/// The invariants a reader of a stress state wants \[Pa\].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Invariants {
    /// Pressure p = -tr(sigma)/3, positive in compression \[Pa\].
    pub pressure: f64,
    /// Largest shear stress (s1 - s3)/2, s1 >= s2 >= s3 the principal
    /// stresses \[Pa\].
    pub max_shear: f64,
    /// Largest principal stress s1 (tension positive) \[Pa\].
    pub s1: f64,
    /// Smallest principal stress s3 \[Pa\].
    pub s3: f64,
}

/// The pressure, largest shear and extreme principal stresses of `s`.
pub fn invariants(s: &Stress) -> Invariants {
    let e = SymmetricEigen::new(*s).eigenvalues;
    let (s1, s3) = (e.max(), e.min());
    Invariants { pressure: -s.trace() / 3.0, max_shear: 0.5 * (s1 - s3), s1, s3 }
}

/// The components of a stress in the cylindrical frame about a vertical
/// axis \[Pa\].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Cylindrical {
    /// sigma_rr (radial) \[Pa\].
    pub rr: f64,
    /// sigma_tt (hoop, circumferential) \[Pa\].
    pub tt: f64,
    /// sigma_zz (vertical) \[Pa\].
    pub zz: f64,
    /// sigma_rz \[Pa\].
    pub rz: f64,
    /// sigma_rt \[Pa\].
    pub rt: f64,
    /// sigma_tz \[Pa\].
    pub tz: f64,
}

impl Cylindrical {
    /// `s` in the frame (e_r, e_t, e_z) at horizontal offset `dx`, `dy`
    /// \[m\] from the axis (on the axis, e_r = e_x).
    pub fn of(s: &Stress, dx: f64, dy: f64) -> Self {
        let r = dx.hypot(dy);
        let (c, sn) = if r > 0.0 { (dx / r, dy / r) } else { (1.0, 0.0) };
        let er = Vec3::new(c, sn, 0.0);
        let et = Vec3::new(-sn, c, 0.0);
        let ez = Vec3::new(0.0, 0.0, 1.0);
        let q = |a: &Vec3, b: &Vec3| a.dot(&(s * b));
        Self { rr: q(&er, &er), tt: q(&et, &et), zz: q(&ez, &ez), rz: q(&er, &ez), rt: q(&er, &et), tz: q(&et, &ez) }
    }

    /// The tensor these components make in the local frame (e_r, e_t, e_z).
    pub fn tensor(&self) -> Stress {
        Stress::new(self.rr, self.rt, self.rz, self.rt, self.tt, self.tz, self.rz, self.tz, self.zz)
    }

    fn add_scaled(&mut self, o: &Self, w: f64) {
        self.rr += w * o.rr;
        self.tt += w * o.tt;
        self.zz += w * o.zz;
        self.rz += w * o.rz;
        self.rt += w * o.rt;
        self.tz += w * o.tz;
    }
}

/// One cell of a meridional map.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cell {
    /// Centre of the cell's radial range \[m\].
    pub r_m: f64,
    /// Centre of its height range above the plate \[m\].
    pub z_m: f64,
    /// Particles in it.
    pub count: u64,
    /// The volume-weighted mean of the particles' stresses, cylindrical
    /// components \[Pa\].
    pub mean: Cylindrical,
    /// Pressure and shear of that mean tensor \[Pa\].
    pub invariants: Invariants,
}

/// The grid of a meridional map: cells of `size_m` \[m\] in r and z, r
/// from the axis at `axis_m` (x, y) \[m\], z from `z0_m` \[m\] (the plate),
/// `nr` by `nz` of them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapGrid {
    /// (x, y) of the axis \[m\].
    pub axis_m: [f64; 2],
    /// Height of z = 0 of the map \[m\].
    pub z0_m: f64,
    /// Cell edge \[m\].
    pub size_m: f64,
    /// Radial cells.
    pub nr: usize,
    /// Vertical cells.
    pub nz: usize,
}

/// The azimuthal average of a particle field in the meridional (r, z)
/// plane: each cell's volume-weighted mean of the stresses of the
/// particles whose centres lie in it (each turned into its own
/// cylindrical frame first, so that an axisymmetric field averages to
/// itself), and the invariants of that mean. Empty cells are left out;
/// the cells come row by row from the bottom.
pub fn meridional_map(grid: &MapGrid, positions: &[Vec3], stresses: &[Stress], volumes: &[f64]) -> Vec<Cell> {
    let n = grid.nr * grid.nz;
    let mut sum = vec![Cylindrical::default(); n];
    let mut weight = vec![0.0; n];
    let mut count = vec![0u64; n];
    for ((x, s), &v) in positions.iter().zip(stresses).zip(volumes) {
        let (dx, dy) = (x.x - grid.axis_m[0], x.y - grid.axis_m[1]);
        let (r, z) = (dx.hypot(dy), x.z - grid.z0_m);
        if z < 0.0 {
            continue;
        }
        let (ir, iz) = ((r / grid.size_m) as usize, (z / grid.size_m) as usize);
        if ir >= grid.nr || iz >= grid.nz {
            continue;
        }
        let c = iz * grid.nr + ir;
        sum[c].add_scaled(&Cylindrical::of(s, dx, dy), v);
        weight[c] += v;
        count[c] += 1;
    }
    let mut cells = Vec::new();
    for c in 0..n {
        if count[c] == 0 {
            continue;
        }
        let mut mean = Cylindrical::default();
        mean.add_scaled(&sum[c], 1.0 / weight[c]);
        let (ir, iz) = (c % grid.nr, c / grid.nr);
        cells.push(Cell {
            r_m: (ir as f64 + 0.5) * grid.size_m,
            z_m: (iz as f64 + 0.5) * grid.size_m,
            count: count[c],
            mean,
            invariants: invariants(&mean.tensor()),
        });
    }
    cells
}

/// The map's CSV: r, z \[m\], count and the components \[Pa\].
pub fn map_csv(cells: &[Cell]) -> String {
    use std::fmt::Write as _;
    let mut s = String::from(
        "r_m,z_m,count,sigma_rr_pa,sigma_tt_pa,sigma_zz_pa,sigma_rz_pa,pressure_pa,max_shear_pa,s1_pa,s3_pa\n",
    );
    for c in cells {
        let (m, i) = (&c.mean, &c.invariants);
        let _ = writeln!(
            s,
            "{:e},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e}",
            c.r_m, c.z_m, c.count, m.rr, m.tt, m.zz, m.rz, i.pressure, i.max_shear, i.s1, i.s3
        );
    }
    s
}

/// The volume-weighted mean stress of the particles `members` \[Pa\]
/// (`stresses[k]` is that of `members[k]`), in the cylindrical frame about
/// `axis_m` (see [`meridional_map`]).
pub fn mean_cylindrical(
    members: &[usize],
    positions: &[Vec3],
    stresses: &[Stress],
    volumes: &[f64],
    axis_m: [f64; 2],
) -> Cylindrical {
    let (mut sum, mut w) = (Cylindrical::default(), 0.0);
    for (&i, s) in members.iter().zip(stresses) {
        let x = positions[i];
        sum.add_scaled(&Cylindrical::of(s, x.x - axis_m[0], x.y - axis_m[1]), volumes[i]);
        w += volumes[i];
    }
    let mut mean = Cylindrical::default();
    if w > 0.0 {
        mean.add_scaled(&sum, 1.0 / w);
    }
    mean
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::Simulation;
    use shatter_kernel::params::BeamParams;
    use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};
    use shatter_kernel::{Model, Quat};

    /// A simple cubic block of n^3 particles of spacing `a` joined by
    /// beams to their six neighbours, stretched by `eps` along x.
    fn cubic_block(n: usize, a: f64, eps: f64, beams: bool) -> (Simulation, f64) {
        let mut model = Model { plate: None, ..Model::default() };
        model.beam = BeamParams { diameter: 0.5 * a, ..model.beam };
        let idx = |i: usize, j: usize, k: usize| (i * n + j) * n + k;
        let mut ps = Vec::new();
        for i in 0..n {
            for j in 0..n {
                for k in 0..n {
                    let x = Vec3::new(i as f64 * a, j as f64 * a, k as f64 * a);
                    ps.push(ParticleInit::sphere(x, 0.5 * a, 2500.0));
                }
            }
        }
        let mut bs = Vec::new();
        if beams {
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        for (di, dj, dk) in [(1, 0, 0), (0, 1, 0), (0, 0, 1)] {
                            let (p, q, r) = (i + di, j + dj, k + dk);
                            if p < n && q < n && r < n {
                                let (u, v) = (idx(i, j, k), idx(p, q, r));
                                let reference = BeamReference::from_state(
                                    ps[u].position,
                                    ps[v].position,
                                    Quat::identity(),
                                    Quat::identity(),
                                    0.5 * a,
                                    0.5 * a,
                                );
                                bs.push(BeamInit { i: u as u32, j: v as u32, reference, eps_th: 1.0, theta_th: 1.0 });
                            }
                        }
                    }
                }
            }
        }
        for p in &mut ps {
            p.position.x *= 1.0 + eps;
        }
        // The block's current volume: the cells are a (1 + eps) by a by a.
        let volume = (n as f64 * a).powi(3) * (1.0 + eps);
        (Simulation::new(model, &ps, &bs).unwrap(), volume)
    }

    /// The virial of a uniformly stretched cubic lattice equals the
    /// applied stress: each inner particle carries two beams along x of
    /// force E_b A eps through its cell's face a^2, sigma_xx = E_b A eps/a^2,
    /// and nothing else.
    #[test]
    fn a_stretched_cubic_lattice_carries_the_beam_force_over_its_face() {
        let (a, eps) = (1e-3, 1e-3);
        let (sim, volume) = cubic_block(4, a, eps, true);
        let mut probe = VirialProbe::new(&sim, volume);
        let field = probe.field(&sim);
        let centre = (4 + 1) * 4 + 1; // particle (1, 1, 1): bonded on all six sides
        let s = field[centre];
        let p = &sim.model.beam;
        let ea = p.stiffness_scale * p.material.youngs_modulus * p.area();
        // The beam's force at strain eps, E_b A eps, over the face a^2.
        let expected = ea * eps / (a * a);
        assert!((s[(0, 0)] - expected).abs() < 1e-9 * expected, "{} vs {expected}", s[(0, 0)]);
        for (r, c) in [(1, 1), (2, 2), (0, 1), (0, 2), (1, 2)] {
            assert!(s[(r, c)].abs() < 1e-9 * expected, "({r},{c}) = {}", s[(r, c)]);
        }
        // Tension positive, and the pressure negative under tension.
        assert!(invariants(&s).pressure < 0.0);
    }

    /// Compressed spheres in contact (no beams) give a compressive virial
    /// equal to the Hertz force over the cell's face, -F/a^2, and a face
    /// particle half of it (its one contact's point halfway through the
    /// overlap).
    #[test]
    fn compressed_contacts_give_the_hertz_force_over_the_face() {
        let (a, eps) = (1e-3, -2e-3);
        let (sim, volume) = cubic_block(3, a, eps, false);
        let mut probe = VirialProbe::new(&sim, volume);
        let field = probe.field(&sim);
        let s = field[(3 + 1) * 3 + 1];
        let xi = -eps * a;
        let e_star = sim.model.contact.pair_modulus();
        let f = 4.0 / 3.0 * e_star * (0.25 * a).sqrt() * xi.powf(1.5);
        let expected = -f / (a * a);
        assert!((s[(0, 0)] - expected).abs() < 1e-9 * expected.abs(), "{} vs {expected}", s[(0, 0)]);
        assert!(s[(1, 1)].abs() < 1e-9 * expected.abs() && s[(2, 2)].abs() < 1e-9 * expected.abs());
        assert!((invariants(&s).pressure - (-expected / 3.0)).abs() < 1e-9 * expected.abs());
        // A face particle (0, 1, 1) has one contact along x: half of it,
        // its lever arm reaching the middle of the overlap.
        let face = field[4][(0, 0)]; // (0, 1, 1): (0 * 3 + 1) * 3 + 1
        assert!((face - 0.5 * expected).abs() < 1e-9 * expected.abs(), "{face} vs {}", 0.5 * expected);
    }

    /// The maps' azimuthal average of a synthetic axisymmetric field
    /// (sigma_rr = r/m, sigma_tt = 2, sigma_zz = z/m, sigma_rz = 0.5 Pa,
    /// set in each point's own cylindrical frame and turned into the lab
    /// frame) returns those components.
    #[test]
    fn the_azimuthal_average_of_an_axisymmetric_field_is_that_field() {
        let grid = MapGrid { axis_m: [0.3, -0.2], z0_m: 1.0, size_m: 0.1, nr: 5, nz: 4 };
        let (mut xs, mut ss, mut vs) = (Vec::new(), Vec::new(), Vec::new());
        let r = 0.25;
        let z = 0.15;
        for k in 0..12 {
            let phi = 0.4 + k as f64 * std::f64::consts::TAU / 12.0;
            let (c, s) = (phi.cos(), phi.sin());
            // Rotation from the local (e_r, e_t, e_z) to the lab frame.
            let rot = Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0);
            let local = Cylindrical { rr: r, tt: 2.0, zz: z, rz: 0.5, rt: 0.0, tz: 0.0 }.tensor();
            xs.push(Vec3::new(0.3 + r * c, -0.2 + r * s, 1.0 + z));
            ss.push(rot * local * rot.transpose());
            vs.push(1.0 + k as f64);
        }
        let cells = meridional_map(&grid, &xs, &ss, &vs);
        assert_eq!(cells.len(), 1);
        let c = cells[0];
        assert_eq!((c.count, (c.r_m * 100.0).round(), (c.z_m * 100.0).round()), (12, 25.0, 15.0));
        let m = c.mean;
        for (got, want) in [(m.rr, r), (m.tt, 2.0), (m.zz, z), (m.rz, 0.5), (m.rt, 0.0), (m.tz, 0.0)] {
            assert!((got - want).abs() < 1e-12, "{got} vs {want}");
        }
        // A lab-frame average would mix rr and tt: (0.25 + 2)/2 each.
        let lab = ss.iter().fold(Stress::zeros(), |a, b| a + b) / 12.0;
        assert!((lab[(0, 0)] - m.rr).abs() > 0.5);
        let inv = c.invariants;
        assert!((inv.pressure + (r + 2.0 + z) / 3.0).abs() < 1e-12);
    }
}
