// An impact of an exported specimen (specimen.json, format
// shatter-specimen-json-1) in a WASM Simulation, set up exactly as
// `shatter impact` sets it up (host/src/impact: ImpactSpecimen::placed and
// ::model): the beams' references from the specimen as stored, then the
// centre of mass moved over the origin with the lowest particle's bottom
// `gap` above the plate, every particle at -speed along z. Same inputs,
// same arithmetic: the page's run is bit-identical to the host's.

/** Time step [s] and plate gap [m] of `shatter impact`'s defaults. */
export const DT = 1e-8;
export const GAP = 5e-6;

/** (Re)creates `sim` with the impact of `specimen` at `speed` [m/s]. */
export function loadImpact(sim, specimen, speed, gap = GAP, dt = DT) {
  const m = specimen.material;
  sim.create({
    dt,
    // `beam_modulus_pa`: the key since the beams' material is the kernel's
    // `BeamMaterial`; exports of before spelt it `beam_modulus`.
    beam_youngs_modulus: m.beam_modulus_pa ?? m.beam_modulus,
    beam_diameter: m.beam_diameter,
    contact_youngs_modulus: m.particle_modulus,
    contact_poisson_ratio: m.particle_poisson,
    plate_enabled: 1,
    plate_height: 0,
    breaking_enabled: 1,
  });
  const p = specimen.particles;
  const n = p.radius.length;
  const particles = [];
  for (let i = 0; i < n; i++) {
    particles.push({
      position: p.position.slice(3 * i, 3 * i + 3),
      orientation: p.orientation.slice(4 * i, 4 * i + 4),
      radius: p.radius[i], mass: p.mass[i], inertia: p.inertia[i],
    });
  }
  sim.addParticles(particles);
  const b = specimen.beams;
  sim.addBonds(b.i.map((i, k) => [i, b.j[k], b.eps_th[k], b.theta_th[k]]));

  // ImpactSpecimen::placed, operation for operation.
  let mass = 0;
  for (let i = 0; i < n; i++) mass += p.mass[i];
  const com = [0, 0, 0];
  let bottom = Infinity;
  for (let i = 0; i < n; i++) {
    for (let a = 0; a < 3; a++) com[a] += p.position[3 * i + a] * p.mass[i];
    bottom = Math.min(bottom, p.position[3 * i + 2] - p.radius[i]);
  }
  const shift = [-(com[0] / mass), -(com[1] / mass), gap - bottom];
  const x = new Float64Array(3 * n);
  const v = new Float64Array(3 * n);
  for (let i = 0; i < n; i++) {
    for (let a = 0; a < 3; a++) x[3 * i + a] = p.position[3 * i + a] + shift[a];
    v[3 * i + 2] = -speed;
  }
  sim.setPositions(x);
  sim.setVelocities(v);
  return sim.step(0);
}
