//! The random dense cluster (docs/model.md, "Specimen", steps 1-2): a bidisperse cubic
//! lattice with random velocities, a randomisation with contacts only, and
//! a compaction by a central field with global damping, all run by the
//! kernel.
//!
//! # Time step
//! Before the beams exist the stiffest force is the Hertz contact, so the
//! step is a fraction of the Hertz collision time of the smaller spheres at
//! the fastest expected approach ([`SpecimenParams::contact_time_step`]):
//! with the defaults two D_min spheres meeting at 12 m/s (twice the initial
//! 1 m/s plus the 10 m/s terminal speed g/gamma_g of the infall) touch for
//! 3.3 us, and 20 steps per contact give dt = 1.65e-7 s, 16 times the
//! 1e-8 s that the beams need (peak omega dt of such a contact ~0.2, inside
//! Gear-6's stability limit of ~0.3). In trials with 15, 30 and 60 steps
//! per contact the kinetic-energy history of the compaction was the same.
//!
//! # Field, damping and the end of the compaction
//! The defaults are a constant attraction g = 1e5 m/s^2 with
//! gamma_g = 1e4 1/s: the corner particles fall the ~6.5 mm to the cluster
//! at the terminal speed of 10 m/s in under 1 ms, and the central pressure
//! rho g R ~ 1.6e6 Pa gives mean overlaps of ~2 % of a radius at the centre
//! (less outwards).
//!
//! The kinetic energy does not then decay as exp(-2 gamma t): a frictionless
//! (the default contact damping of docs/model.md, "Contacts", has practically no tangential force) packing
//! near jamming keeps rearranging and creeping for a long time, with the
//! field feeding the motion as the cluster consolidates. In trials with
//! 1,000-3,375 particles the ratio to the peak fell to 1e-2 within ~1 ms
//! and 1e-4 within 3-5 ms, but 1e-8 took 5-12 ms at 1,000 particles and was
//! not reached within 12 ms at 3,375, for fields of 2e4-1e5 m/s^2 and
//! damping rates of 2e3-3e4 1/s (stronger damping slowed the late decay;
//! 1e5 m/s^2 with 1e4 1/s was the fastest pair tried). So the compaction
//! ends at the kinetic-energy target or at its time limit, whichever comes
//! first, and the generation report gives the ratio reached (3-4e-4 at
//! paper size). The limit is `max_time` (default 3 ms, 2.0 infall times of
//! the paper's lattice) or 1.5 times the lattice's infall time where that is
//! longer ([`SpecimenParams::compaction_time_limit`]): the infall grows with
//! the cluster, and a fixed 3 ms would stop a 32 mm sphere's lattice
//! (infall 3.07 ms) before it had assembled. The stiffening then freezes the
//! structure: the beams stop the creep, and its damping brings the cluster
//! to rest.

use shatter_kernel::math::Vec3;
use shatter_kernel::params::{Attraction, FieldParams};
use shatter_kernel::sets::ParticleInit;
use shatter_kernel::weibull::{BeamStream, uniform};
use shatter_kernel::{Capacity, Executor, KernelError};

use super::{Error, Phase, Progress, SpecimenParams, StepCost};
use crate::simulation::Simulation;

/// Stream of the packing's random numbers under the seed: far above every
/// beam id, so it never meets a threshold stream.
const STREAM: u64 = 1 << 63;

/// Steps between progress updates and convergence checks of the energy.
const REPORT_EVERY: u64 = 64;

/// The lattice of `params`, centred on the origin: sites (i - (n - 1)/2) a,
/// half of them (chosen at random) D_max spheres and half D_min, each with
/// the initial speed in a random direction (then the mean velocity is
/// removed, so the cluster's centre stays at the origin).
pub fn lattice(params: &SpecimenParams) -> Vec<ParticleInit> {
    let [nx, ny, nz] = params.lattice.map(|n| n as usize);
    let n = nx * ny * nz;
    let mut rng = BeamStream::new(params.seed, STREAM);
    // Sizes: first half large, then a Fisher-Yates shuffle.
    let mut large: Vec<bool> = (0..n).map(|k| k < n.div_ceil(2)).collect();
    for i in (1..n).rev() {
        let j = (uniform(&mut rng) * (i + 1) as f64) as usize;
        large.swap(i, j.min(i));
    }
    let a = params.spacing;
    let offset = |n: usize| 0.5 * (n as f64 - 1.0);
    let density = params.material.density;
    let mut ps = Vec::with_capacity(n);
    for i in 0..nx {
        for j in 0..ny {
            for k in 0..nz {
                let x = Vec3::new(i as f64 - offset(nx), j as f64 - offset(ny), k as f64 - offset(nz)) * a;
                let d = if large[ps.len()] { params.d_max } else { params.d_min() };
                let mut p = ParticleInit::sphere(x, 0.5 * d, density);
                p.velocity = random_direction(&mut rng) * params.initial_speed;
                ps.push(p);
            }
        }
    }
    let total: f64 = ps.iter().map(|p| p.mass).sum();
    let mean = ps.iter().fold(Vec3::zeros(), |s, p| s + p.velocity * p.mass) / total;
    for p in &mut ps {
        p.velocity -= mean;
    }
    ps
}

/// A direction uniform on the unit sphere (Marsaglia's rejection method).
fn random_direction(rng: &mut BeamStream) -> Vec3 {
    loop {
        let (u, v) = (2.0 * uniform(rng) - 1.0, 2.0 * uniform(rng) - 1.0);
        let s = u * u + v * v;
        if s < 1.0 && s > 0.0 {
            let r = 2.0 * (1.0 - s).sqrt();
            return Vec3::new(u * r, v * r, 1.0 - 2.0 * s);
        }
    }
}

fn kernel(phase: Phase) -> impl Fn(KernelError) -> Error {
    move |error| Error::Kernel { phase, error }
}

/// The lattice gas after the randomisation: contacts only (no beams, no
/// field, no damping) for `params.randomise.time`, at time step `dt` \[s\];
/// the steps' phases are booked to `cost`.
pub fn randomise<E: Executor>(
    params: &SpecimenParams,
    dt: f64,
    exec: &E,
    progress: &mut dyn Progress,
    cost: &mut StepCost,
) -> Result<Simulation, Error> {
    let ps = lattice(params);
    let model = crate::material::model(&params.material, crate::material::Purpose::Preparation, dt);
    let cap = Capacity::for_sets(ps.len(), 0);
    let mut sim = Simulation::with_capacity(model, &ps, &[], cap).map_err(kernel(Phase::Randomise))?;
    let steps = (params.randomise.time / dt).ceil() as u64;
    progress.start(Phase::Randomise, steps);
    sim.run(0, exec).map_err(kernel(Phase::Randomise))?;
    let mut done = 0;
    while done < steps {
        let n = REPORT_EVERY.min(steps - done);
        for _ in 0..n {
            // No beams, so no break events to clear.
            cost.step(&mut sim, exec).map_err(kernel(Phase::Randomise))?;
        }
        done += n;
        progress.advance(done);
    }
    cost.neighbour_builds = sim.stepper.neighbour_builds();
    Ok(sim)
}

/// How the compaction ended.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CompactionStats {
    /// Steps taken.
    pub steps: u64,
    /// Simulated time \[s\].
    pub simulated_time: f64,
    /// Peak kinetic energy \[J\].
    pub peak_kinetic_energy: f64,
    /// Final kinetic energy over the peak \[-\].
    pub ke_ratio: f64,
    /// Whether the ratio reached the target before the time limit.
    pub converged: bool,
}

/// Runs the compaction on the randomised gas: the central field towards the
/// origin and global damping, until the kinetic energy has fallen to
/// `kinetic_energy_ratio` of its peak (checked every 64 steps) or
/// [`SpecimenParams::compaction_time_limit`] has passed; the steps' phases
/// are booked to `cost`.
pub fn compact<E: Executor>(
    params: &SpecimenParams,
    sim: &mut Simulation,
    exec: &E,
    progress: &mut dyn Progress,
    cost: &mut StepCost,
) -> Result<CompactionStats, Error> {
    let c = &params.compaction;
    sim.model.field = FieldParams { center: Vec3::zeros(), attraction: c.field.attraction(1.0), damping: c.damping };
    let (step0, time0) = (sim.state.clock.step, sim.state.clock.time);
    let builds0 = sim.stepper.neighbour_builds();
    progress.start(Phase::Compact, 1000);
    let mut peak = sim.run(0, exec).map_err(kernel(Phase::Compact))?.energy.kinetic();
    let target = c.kinetic_energy_ratio;
    let mut ke = peak;
    let mut converged = false;
    let limit = params.compaction_time_limit();
    while sim.state.clock.time - time0 < limit {
        for _ in 0..REPORT_EVERY {
            let r = cost.step(sim, exec).map_err(kernel(Phase::Compact))?;
            ke = r.energy.kinetic();
            peak = peak.max(ke);
        }
        let ratio = ke / peak;
        let done = (ratio.ln() / target.ln()).clamp(0.0, 1.0);
        let by_time = (sim.state.clock.time - time0) / limit;
        progress.advance((1000.0 * done.max(by_time)).min(1000.0) as u64);
        if ratio <= target {
            converged = true;
            break;
        }
    }
    sim.model.field = FieldParams { attraction: Attraction::None, damping: 0.0, ..sim.model.field };
    cost.neighbour_builds = sim.stepper.neighbour_builds() - builds0;
    Ok(CompactionStats {
        steps: sim.state.clock.step - step0,
        simulated_time: sim.state.clock.time - time0,
        peak_kinetic_energy: peak,
        ke_ratio: if peak > 0.0 { ke / peak } else { 0.0 },
        converged,
    })
}

/// The particles of a simulation's state, with their velocities and
/// orientations.
pub fn particles_of(sim: &Simulation) -> Vec<ParticleInit> {
    let p = &sim.state.particles;
    (0..p.len())
        .map(|i| ParticleInit {
            position: p.position(i),
            velocity: p.velocity(i),
            orientation: p.orientation(i),
            angular_velocity: p.angular_velocity(i),
            radius: p.radius(i),
            mass: p.mass(i),
            inertia: p.inertia(i),
            group: p.group(i),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::specimen::INFALL_TIMES;
    use shatter_kernel::math::Quat;

    fn is_unit(q: &Quat) -> bool {
        (q.coords.norm() - 1.0).abs() < 1e-12
    }

    #[test]
    fn lattice_is_bidisperse_centred_and_at_rest_on_average() {
        let params = SpecimenParams { lattice: [5, 4, 3], ..SpecimenParams::paper() };
        let ps = lattice(&params);
        assert_eq!(ps.len(), 60);
        let large = ps.iter().filter(|p| p.radius == 0.5 * params.d_max).count();
        let small = ps.iter().filter(|p| p.radius == 0.5 * params.d_min()).count();
        assert_eq!((large, small), (30, 30));
        let centre = ps.iter().fold(Vec3::zeros(), |s, p| s + p.position) / 60.0;
        assert!(centre.norm() < 1e-15);
        let total: f64 = ps.iter().map(|p| p.mass).sum();
        let momentum = ps.iter().fold(Vec3::zeros(), |s, p| s + p.velocity * p.mass);
        assert!(momentum.norm() / total < 1e-15);
        let mean_speed = ps.iter().map(|p| p.velocity.norm()).sum::<f64>() / 60.0;
        assert!((mean_speed - 1.0).abs() < 0.1, "mean speed {mean_speed}");
        assert!(ps.iter().all(|p| is_unit(&p.orientation)));
        // The seed decides sizes and velocities.
        assert_eq!(ps, lattice(&params));
        assert_ne!(ps, lattice(&SpecimenParams { seed: 2, ..params }));
    }

    #[test]
    fn the_time_limit_grows_with_the_infall_and_keeps_the_presets() {
        // Both presets keep their 3 ms (their specimens stay the bits they were).
        for p in [SpecimenParams::paper(), SpecimenParams::small()] {
            assert_eq!(p.compaction_time_limit(), p.compaction.max_time);
        }
        let paper = SpecimenParams::paper();
        assert!((paper.infall_time() - 1.507e-3).abs() < 1e-6, "{}", paper.infall_time());
        // A 32 mm sphere's lattice: 60 sites a side, infall 3.07 ms.
        let big = SpecimenParams { lattice: [60; 3], ..paper };
        assert!((big.infall_time() - 3.066e-3).abs() < 1e-6, "{}", big.infall_time());
        assert_eq!(big.compaction_time_limit(), INFALL_TIMES * big.infall_time());
    }

    #[test]
    fn the_compaction_runs_to_its_scaled_limit() {
        // A 4 x 4 x 4 gas whose own max_time is far shorter than its infall
        // and whose energy target is out of reach: it stops at 1.5 infall
        // times, not at max_time.
        let mut p = SpecimenParams { lattice: [4; 3], ..SpecimenParams::paper() };
        p.randomise.time = 1e-5;
        p.compaction.max_time = 1e-5;
        p.compaction.kinetic_energy_ratio = 1e-300;
        let limit = p.compaction_time_limit();
        assert!(limit > 10.0 * p.compaction.max_time);
        let dt = p.contact_time_step();
        let exec = &shatter_kernel::Serial;
        let t0 = std::time::Instant::now();
        let mut cost = StepCost::default();
        let mut sim = randomise(&p, dt, exec, &mut crate::specimen::NoProgress, &mut cost).unwrap();
        let randomised = sim.stepper.neighbour_builds();
        assert_eq!(cost.neighbour_builds, randomised);
        let stats = compact(&p, &mut sim, exec, &mut crate::specimen::NoProgress, &mut cost).unwrap();
        // The cost names the compaction's own lists and books every step's
        // phases, within the wall time of both phases.
        assert_eq!(cost.neighbour_builds, sim.stepper.neighbour_builds() - randomised);
        assert!(cost.neighbour_builds >= 1);
        let booked = cost.timer.seconds();
        assert!(booked["predict"] > 0.0 && booked["correct"] > 0.0, "{booked:?}");
        assert!(booked.values().sum::<f64>() <= t0.elapsed().as_secs_f64());
        assert!(!stats.converged);
        assert!(stats.simulated_time >= limit, "{} < {limit}", stats.simulated_time);
        assert!(stats.simulated_time < limit + 65.0 * dt, "{} s for a limit of {limit} s", stats.simulated_time);
    }

    #[test]
    fn directions_are_uniform() {
        let mut rng = BeamStream::new(7, 0);
        let n = 20_000;
        let mut m = [0.0; 3];
        for _ in 0..n {
            let d = random_direction(&mut rng);
            assert!((d.norm() - 1.0).abs() < 1e-12);
            for k in 0..3 {
                m[k] += d[k] * d[k] / n as f64;
            }
        }
        for v in m {
            assert!((v - 1.0 / 3.0).abs() < 0.01, "second moment {v}");
        }
    }
}
