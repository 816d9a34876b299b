// The shatter kernel in JavaScript: a thin wrapper over the exports of
// shatter_capi.wasm (the C ABI of kernel/capi/include/shatter.h, built for
// wasm32-unknown-unknown). Used by the page (index.html) and by the Node
// test (kernel/capi/tests/wasm.test.mjs); no dependencies.
//
// Memory: the module allocates nothing. Each Simulation grows the module's
// memory once (memory.grow) for its arena, its input/output arrays and a
// small block for out-parameters; the struct layouts below are those of
// shatter.h (wasm32: size_t and pointers are 32-bit). SI units throughout.

const PAGE = 65536;

// Byte layouts of the header's structs (checked against Rust and C by
// kernel/capi/tests/c_abi.rs).
const PARTICLE_BYTES = 136;
const BOND_BYTES = 24;
const MODEL_FIELDS = [
  'dt', 'beam_youngs_modulus', 'beam_diameter', 'contact_youngs_modulus', 'contact_poisson_ratio',
  'contact_friction', 'plate_height', 'plate_youngs_modulus', 'plate_poisson_ratio',
];
const MODEL_BYTES = 80;
const REPORT_U64 = ['step', null, 'particles', 'beams', 'broken', 'broken_last_call', 'contacts', 'plate_contacts'];
const ENERGY_FIELDS = [
  'kinetic_translational', 'kinetic_rotational', 'beam_elastic', 'contact_elastic', 'plate_elastic',
  'field_potential', 'dissipated_contacts', 'dissipated_global', 'released_breaking', 'boundary_work', 'total',
];
const SCRATCH_BYTES = 1024;

/** The loaded WASM kernel. */
export class Shatter {
  /** Loads the module from bytes (ArrayBuffer or typed array) or a URL. */
  static async load(source) {
    let instance;
    if (source instanceof ArrayBuffer || ArrayBuffer.isView(source)) {
      ({ instance } = await WebAssembly.instantiate(source, {}));
    } else {
      const response = await fetch(source);
      if (!response.ok) throw new Error(`cannot load ${source}: HTTP ${response.status}`);
      ({ instance } = await WebAssembly.instantiate(await response.arrayBuffer(), {}));
    }
    return new Shatter(instance.exports);
  }

  constructor(exports) {
    this.x = exports;
  }

  /** A fresh view of the module's memory (growing it detaches old views). */
  view() {
    return new DataView(this.x.memory.buffer);
  }

  /** `bytes` of new memory, page-aligned (so aligned for every struct). */
  grow(bytes) {
    const pages = Math.ceil(bytes / PAGE);
    const first = this.x.memory.grow(pages);
    return first * PAGE;
  }

  /** The NUL-terminated string at `ptr`. */
  string(ptr) {
    const bytes = new Uint8Array(this.x.memory.buffer, ptr);
    return new TextDecoder().decode(bytes.subarray(0, bytes.indexOf(0)));
  }
}

/** Throws with the status's message (and the kernel's detail) unless ok. */
function check(kernel, name, status, sim, scratch) {
  if (status === 0) return;
  let detail = '';
  if (sim) {
    kernel.x.shatter_sim_last_error(sim, scratch + 512, 512, 0);
    detail = kernel.string(scratch + 512);
  }
  const message = kernel.string(kernel.x.shatter_status_message(status));
  throw new Error(`${name}: ${message}${detail ? `: ${detail}` : ''} (status ${status})`);
}

/** A simulation over memory this object grows once. */
export class Simulation {
  /** Room for up to `maxParticles` particles and `maxBeams` beams. */
  constructor(kernel, maxParticles, maxBeams) {
    this.k = kernel;
    this.maxParticles = maxParticles;
    this.maxBeams = maxBeams;
    this.scratch = kernel.grow(SCRATCH_BYTES);
    const x = kernel.x;
    check(kernel, 'shatter_sim_size', x.shatter_sim_size(maxParticles, maxBeams, this.scratch));
    this.simBytes = kernel.view().getUint32(this.scratch, true);
    const io = Math.max(PARTICLE_BYTES * maxParticles, BOND_BYTES * maxBeams, 24 * maxParticles, maxBeams, 8);
    this.memory = kernel.grow(this.simBytes + io);
    this.io = this.memory + this.simBytes;
    this.sim = 0;
  }

  /** The kernel's default model, as an object of the ShatterModel fields. */
  defaultModel() {
    check(this.k, 'shatter_model_default', this.k.x.shatter_model_default(this.scratch));
    const v = this.k.view();
    const m = {};
    MODEL_FIELDS.forEach((f, n) => { m[f] = v.getFloat64(this.scratch + 8 * n, true); });
    m.plate_enabled = v.getUint32(this.scratch + 72, true);
    m.breaking_enabled = v.getUint32(this.scratch + 76, true);
    return m;
  }

  /** (Re)creates the simulation, empty, with `model` (defaults where a
   * field is missing). The old handle, if any, is replaced. */
  create(model = {}) {
    const m = { ...this.defaultModel(), ...model };
    const v = this.k.view();
    MODEL_FIELDS.forEach((f, n) => v.setFloat64(this.scratch + 8 * n, m[f], true));
    v.setUint32(this.scratch + 72, m.plate_enabled ? 1 : 0, true);
    v.setUint32(this.scratch + 76, m.breaking_enabled ? 1 : 0, true);
    const out = this.scratch + MODEL_BYTES;
    const status = this.k.x.shatter_sim_create(
      this.memory, this.simBytes, this.maxParticles, this.maxBeams, this.scratch, out);
    check(this.k, 'shatter_sim_create', status);
    this.sim = this.k.view().getUint32(out, true);
    return this;
  }

  /** A solid sphere at rest (mass and inertia computed by the kernel). */
  sphere(position, radius, density) {
    const [x, y, z] = position;
    check(this.k, 'shatter_particle_sphere', this.k.x.shatter_particle_sphere(x, y, z, radius, density, this.scratch));
    const v = this.k.view();
    const f = (n) => v.getFloat64(this.scratch + 8 * n, true);
    return {
      position: [f(0), f(1), f(2)], velocity: [0, 0, 0], angular_velocity: [0, 0, 0],
      orientation: [f(9), f(10), f(11), f(12)], radius: f(13), mass: f(14), inertia: f(15),
    };
  }

  /** Appends particles: objects with position, velocity, angular_velocity
   * (optional), orientation [w, x, y, z] (optional), radius, mass, inertia. */
  addParticles(particles) {
    const v = this.k.view();
    particles.forEach((p, n) => {
      const base = this.io + PARTICLE_BYTES * n;
      const values = [
        ...p.position, ...(p.velocity ?? [0, 0, 0]), ...(p.angular_velocity ?? [0, 0, 0]),
        ...(p.orientation ?? [1, 0, 0, 0]), p.radius, p.mass, p.inertia,
      ];
      values.forEach((value, k) => v.setFloat64(base + 8 * k, value, true));
      v.setUint32(base + 128, p.group ?? 0, true);
      v.setUint32(base + 132, 0, true);
    });
    const status = this.k.x.shatter_sim_add_particles(this.sim, this.io, particles.length);
    check(this.k, 'shatter_sim_add_particles', status, this.sim, this.scratch);
  }

  /** Appends beams stress-free in the current state: [i, j, eps_th, theta_th]. */
  addBonds(bonds) {
    const v = this.k.view();
    bonds.forEach(([i, j, eps, theta], n) => {
      const base = this.io + BOND_BYTES * n;
      v.setUint32(base, i, true);
      v.setUint32(base + 4, j, true);
      v.setFloat64(base + 8, eps, true);
      v.setFloat64(base + 16, theta, true);
    });
    check(this.k, 'shatter_sim_add_bonds', this.k.x.shatter_sim_add_bonds(this.sim, this.io, bonds.length),
      this.sim, this.scratch);
  }

  /** Sets every particle's centre [m] (or, for `setVelocities`, velocity
   * [m/s]) from x, y, z triples. */
  setPositions(xyz) {
    this.setVectors('shatter_sim_set_positions', xyz);
  }

  setVelocities(xyz) {
    this.setVectors('shatter_sim_set_velocities', xyz);
  }

  setVectors(name, xyz) {
    new Float64Array(this.k.x.memory.buffer, this.io, xyz.length).set(xyz);
    check(this.k, name, this.k.x[name](this.sim, this.io, xyz.length), this.sim, this.scratch);
  }

  /** Runs `steps` steps (0: only primes); returns the report. */
  step(steps) {
    const status = this.k.x.shatter_sim_step(this.sim, BigInt(steps), this.scratch);
    check(this.k, 'shatter_sim_step', status, this.sim, this.scratch);
    const v = this.k.view();
    const r = {};
    REPORT_U64.forEach((f, n) => { if (f) r[f] = Number(v.getBigUint64(this.scratch + 8 * n, true)); });
    r.time = v.getFloat64(this.scratch + 8, true);
    r.plate_force = v.getFloat64(this.scratch + 64, true);
    return r;
  }

  /** x, y, z triples from `fn` into a new Float64Array. */
  vectors(name) {
    const n = 3 * this.maxParticles;
    check(this.k, name, this.k.x[name](this.sim, this.io, n), this.sim, this.scratch);
    return new Float64Array(this.k.x.memory.buffer.slice(this.io, this.io + 8 * n));
  }

  /** Particle centres [m], x, y, z per particle. */
  positions() {
    return this.vectors('shatter_sim_positions');
  }

  /** Particle velocities [m/s], x, y, z per particle. */
  velocities() {
    return this.vectors('shatter_sim_velocities');
  }

  /** One byte per beam id: 1 broken. */
  broken() {
    const n = this.maxBeams;
    check(this.k, 'shatter_sim_broken', this.k.x.shatter_sim_broken(this.sim, this.io, n), this.sim, this.scratch);
    return new Uint8Array(this.k.x.memory.buffer.slice(this.io, this.io + n));
  }

  /** The energy ledger [J]. */
  energy() {
    check(this.k, 'shatter_sim_energy', this.k.x.shatter_sim_energy(this.sim, this.scratch), this.sim, this.scratch);
    const v = this.k.view();
    const e = {};
    ENERGY_FIELDS.forEach((f, n) => { e[f] = v.getFloat64(this.scratch + 8 * n, true); });
    return e;
  }

  /** The state hash as 16 hex digits (equal to the native one). */
  hash() {
    const status = this.k.x.shatter_sim_state_hash(this.sim, this.scratch);
    check(this.k, 'shatter_sim_state_hash', status, this.sim, this.scratch);
    return this.k.view().getBigUint64(this.scratch, true).toString(16).padStart(16, '0');
  }
}
