//! A specimen as compact JSON for the browser page (`viz/web/`), which
//! loads it into the WASM kernel: `shatter specimen --export-json FILE`.
//!
//! Particles and beams are columns of plain arrays. Beams carry no
//! reference frames: a generated specimen is reset (docs/model.md, "Specimen", step 5), so every
//! beam's reference is `BeamReference::from_state` of the stored particles,
//! which the page's kernel recomputes bit for bit (`shatter_sim_add_bonds`);
//! [`to_json`] checks that this holds and refuses a specimen where it does
//! not. Numbers are written in shortest round-trip form, so the page reads
//! exactly the stored values.

use serde::Serialize;
use shatter_kernel::Model;
use shatter_kernel::sets::BeamReference;

use super::{Material, Specimen, shape_name};

/// Identifies the format.
pub const FORMAT: &str = "shatter-specimen-json-1";

#[derive(Serialize)]
struct Particles {
    /// x, y, z per particle \[m\].
    position: Vec<f64>,
    /// w, x, y, z per particle (unit) \[-\].
    orientation: Vec<f64>,
    /// \[m\]
    radius: Vec<f64>,
    /// \[kg\]
    mass: Vec<f64>,
    /// \[kg m^2\]
    inertia: Vec<f64>,
}

#[derive(Serialize)]
struct Beams {
    i: Vec<u32>,
    j: Vec<u32>,
    /// Weibull strain threshold \[-\].
    eps_th: Vec<f64>,
    /// Weibull bending-angle threshold \[rad\].
    theta_th: Vec<f64>,
}

#[derive(Serialize)]
struct Export<'a> {
    format: &'static str,
    units: &'static str,
    shape: String,
    /// Diameter of the sphere of the specimen's volume \[m\].
    diameter: f64,
    seed: u64,
    material: &'a Material,
    beam_reference: &'static str,
    particles: Particles,
    beams: Beams,
}

/// The specimen as JSON, or why it cannot be exported.
pub fn to_json(s: &Specimen) -> Result<String, String> {
    // The reference the page's kernel will compute: from the particles as a
    // kernel set holds them (orientations normalised on loading).
    let sim = s.simulation(Model::default()).map_err(|e| format!("specimen does not load: {e}"))?;
    let p = &sim.state.particles;
    for (k, b) in s.beams.iter().enumerate() {
        let (i, j) = (b.i as usize, b.j as usize);
        let r = BeamReference::from_state(
            p.position(i),
            p.position(j),
            p.orientation(i),
            p.orientation(j),
            p.radius(i),
            p.radius(j),
        );
        if r != b.reference {
            return Err(format!("beam {k}'s reference is not the stored state's; only reset specimens export"));
        }
    }
    let ps = &s.particles;
    let export = Export {
        format: FORMAT,
        units: "SI: m, kg, kg m^2, Pa, rad",
        shape: shape_name(&s.params.shape),
        diameter: (6.0 * s.params.shape.volume() / std::f64::consts::PI).cbrt(),
        seed: s.params.seed,
        material: &s.params.material,
        beam_reference: "from_state",
        particles: Particles {
            position: ps.iter().flat_map(|q| [q.position.x, q.position.y, q.position.z]).collect(),
            orientation: ps
                .iter()
                .flat_map(|q| [q.orientation.w, q.orientation.i, q.orientation.j, q.orientation.k])
                .collect(),
            radius: ps.iter().map(|q| q.radius).collect(),
            mass: ps.iter().map(|q| q.mass).collect(),
            inertia: ps.iter().map(|q| q.inertia).collect(),
        },
        beams: Beams {
            i: s.beams.iter().map(|b| b.i).collect(),
            j: s.beams.iter().map(|b| b.j).collect(),
            eps_th: s.beams.iter().map(|b| b.eps_th).collect(),
            theta_th: s.beams.iter().map(|b| b.theta_th).collect(),
        },
    };
    serde_json::to_string(&export).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::specimen::SpecimenParams;
    use shatter_kernel::math::{Quat, Vec3};
    use shatter_kernel::sets::{BeamInit, ParticleInit};

    /// Two bonded spheres, the beam's reference from their state.
    fn pair() -> Specimen {
        let particles: Vec<ParticleInit> = [0.0, 5e-4]
            .map(|x| ParticleInit {
                orientation: Quat::new(0.8, 0.6, 0.0, 0.0),
                ..ParticleInit::sphere(Vec3::new(x, 0.0, 0.0), 2.5e-4, 3000.0)
            })
            .to_vec();
        let (a, b) = (&particles[0], &particles[1]);
        let reference =
            BeamReference::from_state(a.position, b.position, a.orientation, b.orientation, a.radius, b.radius);
        let beams = vec![BeamInit { i: 0, j: 1, reference, eps_th: 0.01, theta_th: 0.1 }];
        Specimen { params: SpecimenParams::small(), particles, beams, report: None }
    }

    #[test]
    fn exports_columns_and_refuses_foreign_references() {
        let mut s = pair();
        let v: serde_json::Value = serde_json::from_str(&to_json(&s).expect("a reset pair exports")).unwrap();
        assert_eq!(v["format"], FORMAT);
        assert_eq!(v["particles"]["position"].as_array().unwrap().len(), 6);
        assert_eq!(v["particles"]["orientation"][1], 0.6);
        assert_eq!(v["beams"]["j"][0], 1);
        s.beams[0].reference.l0 *= 1.01;
        assert!(to_json(&s).unwrap_err().contains("beam 0"));
    }
}
