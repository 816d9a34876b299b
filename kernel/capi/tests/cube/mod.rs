//! The test cube, as the C program (`tests/cube.c`) and the Node test
//! (`tests/wasm.test.mjs`) build it: N x N x N spheres on a simple cubic
//! lattice, bonded to their axis neighbours, falling onto the plate. Every
//! number is formed by the same IEEE operations in all three languages.

use shatter_host::simulation::Simulation;
use shatter_kernel::math::{Quat, Vec3};
use shatter_kernel::sets::{BeamInit, BeamReference, ParticleInit};
use shatter_kernel::{Model, Serial};

/// Spheres per edge.
pub const N: u32 = 4;
/// Lattice spacing = beam rest length \[m\]: neighbours just touch.
pub const EDGE: f64 = 5.0e-4;
/// Radius \[m\].
pub const RADIUS: f64 = 2.5e-4;
/// Density \[kg/m^3\].
pub const DENSITY: f64 = 3000.0;
/// Gap between the lowest spheres and the plate \[m\].
pub const GAP: f64 = 1.0e-6;
/// Impact speed \[m/s\], along -z.
pub const SPEED: f64 = 50.0;
/// Steps the tests run (20 us at the default dt: the cube hits, breaks
/// beams and rebounds).
pub const STEPS: u64 = 2000;

/// Particles in lattice order (x fastest), moving at -[`SPEED`].
pub fn particles() -> Vec<ParticleInit> {
    let mut out = Vec::new();
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let x = Vec3::new(i as f64 * EDGE, j as f64 * EDGE, RADIUS + GAP + k as f64 * EDGE);
                let mut p = ParticleInit::sphere(x, RADIUS, DENSITY);
                p.velocity = Vec3::new(0.0, 0.0, -SPEED);
                out.push(p);
            }
        }
    }
    out
}

/// The bonds (i, j, eps_th, theta_th): each particle to its +x, +y, +z
/// neighbour, in particle order; thresholds cycle so that some beams break
/// first.
pub fn bonds() -> Vec<(u32, u32, f64, f64)> {
    let mut out = Vec::new();
    let index = |i: u32, j: u32, k: u32| i + N * (j + N * k);
    for k in 0..N {
        for j in 0..N {
            for i in 0..N {
                let a = index(i, j, k);
                for (ok, b) in [(i + 1 < N, a + 1), (j + 1 < N, a + N), (k + 1 < N, a + N * N)] {
                    if ok {
                        let m = out.len() as u32;
                        let eps = 0.002 + 0.0002 * (m % 7) as f64;
                        let theta = 0.02 + 0.002 * (m % 5) as f64;
                        out.push((a, b, eps, theta));
                    }
                }
            }
        }
    }
    out
}

/// The host's simulation of the cube after `steps` steps.
pub fn host_run(steps: u64) -> Simulation {
    let ps = particles();
    let q = Quat::identity();
    let beams: Vec<BeamInit> = bonds()
        .into_iter()
        .map(|(i, j, eps_th, theta_th)| {
            let (a, b) = (&ps[i as usize], &ps[j as usize]);
            let reference = BeamReference::from_state(a.position, b.position, q, q, a.radius, b.radius);
            BeamInit { i, j, reference, eps_th, theta_th }
        })
        .collect();
    let mut sim = Simulation::new(Model::default(), &ps, &beams).expect("the cube is valid");
    sim.run(steps, &Serial).expect("the cube steps");
    sim
}
