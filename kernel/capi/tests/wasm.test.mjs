// The cube of tests/cube/mod.rs in the WASM build of the C ABI, under Node
// (`node --test`): its state hash after the steps must equal the native
// one, which tests/wasm_node.rs computes with the host and passes in
// SHATTER_EXPECTED_HASH (with SHATTER_WASM, the module's path, and
// SHATTER_STEPS); and the page's impact (viz/web/specimen.json through
// viz/web/impact.mjs, as the page runs it) must end in the hash the host
// gets for `shatter impact`'s set-up (SHATTER_IMPACT_HASH, with
// SHATTER_IMPACT = "speed gap dt steps"). Without them the tests skip.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { readFile } from 'node:fs/promises';
import { Shatter, Simulation } from '../../../viz/web/shatter.mjs';
import { loadImpact } from '../../../viz/web/impact.mjs';

const { SHATTER_WASM: wasm, SHATTER_EXPECTED_HASH: expected, SHATTER_STEPS: steps } = process.env;
const { SHATTER_IMPACT_HASH: impactHash, SHATTER_IMPACT: impact } = process.env;

// As in cube.c and tests/cube/mod.rs.
const N = 4;
const EDGE = 5.0e-4; // [m]
const RADIUS = 2.5e-4; // [m]
const DENSITY = 3000.0; // [kg/m^3]
const GAP = 1.0e-6; // [m]
const SPEED = 50.0; // [m/s]

function cube(sim) {
  const particles = [];
  for (let k = 0; k < N; k++) {
    for (let j = 0; j < N; j++) {
      for (let i = 0; i < N; i++) {
        const p = sim.sphere([i * EDGE, j * EDGE, RADIUS + GAP + k * EDGE], RADIUS, DENSITY);
        p.velocity = [0, 0, -SPEED];
        particles.push(p);
      }
    }
  }
  const bonds = [];
  for (let k = 0; k < N; k++) {
    for (let j = 0; j < N; j++) {
      for (let i = 0; i < N; i++) {
        const a = i + N * (j + N * k);
        for (const [ok, b] of [[i + 1 < N, a + 1], [j + 1 < N, a + N], [k + 1 < N, a + N * N]]) {
          if (ok) {
            const m = bonds.length;
            bonds.push([a, b, 0.002 + 0.0002 * (m % 7), 0.02 + 0.002 * (m % 5)]);
          }
        }
      }
    }
  }
  return { particles, bonds };
}

test('the cube in WASM ends in the native state hash', { skip: !wasm && 'SHATTER_WASM not set' }, async () => {
  const kernel = await Shatter.load(await readFile(wasm));
  const sim = new Simulation(kernel, N * N * N, 3 * N * N * (N - 1)).create();
  const { particles, bonds } = cube(sim);
  sim.addParticles(particles);
  sim.addBonds(bonds);
  const start = sim.step(0);
  const report = sim.step(Number(steps));
  const e = sim.energy();
  const hash = sim.hash();
  console.log(`wasm: ${report.step} steps, t = ${report.time} s, broken ${report.broken} of ${report.beams}, ` +
    `energy ${e.total} J, hash ${hash}`);
  assert.equal(start.step, 0);
  assert.ok(report.broken > 0, 'the cube breaks beams');
  assert.equal(sim.broken().reduce((a, b) => a + b, 0), report.broken);
  assert.equal(hash, expected, 'WASM and native state hashes differ');
});

test('errors come back as exceptions with the kernel message', { skip: !wasm && 'SHATTER_WASM not set' }, async () => {
  const kernel = await Shatter.load(await readFile(wasm));
  const sim = new Simulation(kernel, 1, 0).create();
  const p = sim.sphere([0, 0, 1e-3], RADIUS, DENSITY);
  sim.addParticles([p]);
  assert.throws(() => sim.addParticles([p]), /capacity exceeded: arena `particles` is full/);
  assert.throws(() => sim.create({ dt: -1 }), /parameter out of range/);
});

test('the page\'s impact in WASM ends in the host\'s hash', { skip: !impactHash && 'SHATTER_IMPACT_HASH not set' },
  async () => {
    const kernel = await Shatter.load(await readFile(wasm));
    const specimen = JSON.parse(await readFile(new URL('../../../viz/web/specimen.json', import.meta.url), 'utf8'));
    const [speed, gap, dt, n] = impact.split(' ').map(Number);
    const sim = new Simulation(kernel, specimen.particles.radius.length, specimen.beams.i.length);
    loadImpact(sim, specimen, speed, gap, dt);
    const t0 = performance.now();
    const report = sim.step(n);
    const seconds = (performance.now() - t0) / 1e3;
    const hash = sim.hash();
    console.log(`wasm impact: ${report.step} steps at ${speed} m/s, broken ${report.broken} of ${report.beams}, ` +
      `contacts ${report.contacts}, hash ${hash}, ${report.particles} particles, ` +
      `${(n / seconds).toFixed(1)} steps/s (${seconds.toFixed(2)} s)`);
    assert.ok(report.broken > 0);
    assert.equal(hash, impactHash, 'the page\'s impact and the host\'s differ');
  });
