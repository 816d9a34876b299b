// The impact in the page: loads the WASM kernel and specimen.json, sets up
// the impact as `shatter impact` does (impact.mjs), steps it in the kernel
// and draws a side view on a 2D canvas as it runs.
//
// Query parameters (for tests and links): `autorun=N` runs N steps at once
// and writes the counters into <pre id="autorun"> and body[data-done];
// `speed=V` sets the impact speed [m/s]; `colour=speed|fragment`.
import { Shatter, Simulation } from './shatter.mjs';
import { loadImpact } from './impact.mjs';

// Steps per drawn frame: as many as take about FRAME_MS of kernel time at
// the measured pace (so the page stays interactive on a slow machine), at
// most MAX_STEPS_PER_FRAME (0.5 us of simulated time).
const FRAME_MS = 25;
const MIN_STEPS_PER_FRAME = 5;
const MAX_STEPS_PER_FRAME = 50;
const MAX_TIME = 200e-6; // the run pauses here [s]

const $ = (id) => document.getElementById(id);
const params = new URLSearchParams(location.search);
const canvas = $('view');
const ctx = canvas.getContext('2d');

let kernel; let specimen; let sim; let running = false; let broken; let report;
// The kernel's speed in this browser: steps and wall time of sim.step, as
// a moving window over the last frames (drawing excluded).
const pace = { steps: 0, ms: 0 };

function fail(error) {
  $('error').textContent = String(error?.stack ?? error);
  document.body.dataset.error = '1';
  running = false;
}

function reset() {
  report = loadImpact(sim, specimen, Number($('speed').value));
  pace.steps = 0; pace.ms = 0;
  const beams = specimen.beams.i.length;
  broken = { at: new Float64Array(3 * beams), seen: new Uint8Array(beams) };
  draw();
}

/** Fragments: connected components of the intact beams (union-find);
 * returns each particle's label (the smallest index in its fragment). */
function fragments(flags) {
  const n = specimen.particles.radius.length;
  const parent = Int32Array.from({ length: n }, (_, i) => i);
  const find = (i) => { while (parent[i] !== i) { parent[i] = parent[parent[i]]; i = parent[i]; } return i; };
  const { i: bi, j: bj } = specimen.beams;
  for (let k = 0; k < bi.length; k++) {
    if (flags[k]) continue;
    const a = find(bi[k]); const b = find(bj[k]);
    if (a !== b) parent[Math.max(a, b)] = Math.min(a, b);
  }
  return Int32Array.from({ length: n }, (_, i) => find(i));
}

// The view: looking along +y with the specimen tilted 25 degrees towards
// the viewer, so the plate shows as a band and depth orders the drawing.
const TILT = 25 * Math.PI / 180;
function project(x, y, z, scale) {
  const depth = y * Math.cos(TILT) - z * Math.sin(TILT);
  const up = z * Math.cos(TILT) + y * Math.sin(TILT);
  return [canvas.width / 2 + x * scale, canvas.height * 0.72 - up * scale, depth];
}

function draw() {
  const x = sim.positions();
  const flags = sim.broken();
  const n = specimen.particles.radius.length;
  const scale = canvas.height * 0.45 / specimen.diameter;
  const colour = $('colour').value;
  const label = colour === 'fragment' ? fragments(flags) : null;
  const size = new Map();
  if (label) for (const l of label) size.set(l, (size.get(l) ?? 0) + 1);
  const v = colour === 'speed' ? sim.velocities() : null;
  const speed0 = Number($('speed').value);

  ctx.fillStyle = '#1b1d22';
  ctx.fillRect(0, 0, canvas.width, canvas.height);
  // The plate: the quadrilateral z = 0, |x|, |y| < 1.5 diameters.
  const w = 1.5 * specimen.diameter;
  const corners = [[-w, -w], [w, -w], [w, w], [-w, w]].map(([a, b]) => project(a, b, 0, scale));
  ctx.fillStyle = '#3a3f4a';
  ctx.beginPath();
  corners.forEach(([px, py], k) => (k ? ctx.lineTo(px, py) : ctx.moveTo(px, py)));
  ctx.fill();

  const order = Array.from({ length: n }, (_, i) => i);
  const screen = order.map((i) => project(x[3 * i], x[3 * i + 1], x[3 * i + 2], scale));
  order.sort((a, b) => screen[b][2] - screen[a][2]);
  const largest = label ? [...size.entries()].reduce((a, b) => (b[1] > a[1] ? b : a))[0] : -1;
  for (const i of order) {
    let fill;
    if (label) {
      const l = label[i];
      fill = l === largest ? 'hsl(210 25% 70%)' : `hsl(${(l * 137.508) % 360} 75% 60%)`;
    } else {
      const s = Math.hypot(v[3 * i], v[3 * i + 1], v[3 * i + 2]) / speed0;
      fill = `hsl(${240 - 240 * Math.min(1, s)} 80% 55%)`;
    }
    const [px, py] = screen[i];
    ctx.fillStyle = fill;
    ctx.beginPath();
    ctx.arc(px, py, Math.max(1, specimen.particles.radius[i] * scale), 0, 2 * Math.PI);
    ctx.fill();
  }

  // Broken beams: a mark where each broke (the midpoint at the first frame
  // it was seen broken), drawn over the particles.
  const { i: bi, j: bj } = specimen.beams;
  ctx.fillStyle = '#ffd23f';
  for (let k = 0; k < bi.length; k++) {
    if (!flags[k]) continue;
    if (!broken.seen[k]) {
      broken.seen[k] = 1;
      for (let a = 0; a < 3; a++) broken.at[3 * k + a] = 0.5 * (x[3 * bi[k] + a] + x[3 * bj[k] + a]);
    }
    const [px, py] = project(broken.at[3 * k], broken.at[3 * k + 1], broken.at[3 * k + 2], scale);
    ctx.fillRect(px - 1.5, py - 1.5, 3, 3);
  }

  $('time').textContent = (report.time * 1e6).toFixed(2);
  $('steps').textContent = report.step;
  $('broken').textContent = report.broken;
  $('beams').textContent = report.beams;
  $('particles').textContent = report.particles;
  $('fragments').textContent = label ? size.size : '-';
  $('energy').textContent = (sim.energy().total * 1e3).toFixed(4);
}

/** Steps `n` and books their wall time in `pace` (halved every ~2 s, so
 * the figure follows the run). */
function timedStep(n) {
  const t0 = performance.now();
  const r = sim.step(n);
  pace.ms += performance.now() - t0;
  pace.steps += n;
  if (pace.ms > 2000) { pace.ms /= 2; pace.steps /= 2; }
  if (pace.ms > 0) $('rate').textContent = (1e3 * pace.steps / pace.ms).toFixed(0);
  return r;
}

function frame() {
  if (!running) return;
  try {
    const fit = pace.ms > 0 ? Math.round(FRAME_MS * pace.steps / pace.ms) : MIN_STEPS_PER_FRAME;
    report = timedStep(Math.max(MIN_STEPS_PER_FRAME, Math.min(MAX_STEPS_PER_FRAME, fit)));
    draw();
    if (report.time >= MAX_TIME) toggle(false);
    else requestAnimationFrame(frame);
  } catch (e) {
    fail(e);
  }
}

function toggle(on = !running) {
  running = on;
  $('start').textContent = running ? 'Pause' : 'Start';
  if (running) requestAnimationFrame(frame);
}

/** `autorun=N`: N steps in chunks (timers, not animation frames, so that a
 * headless browser's virtual time drives it), the counters into the DOM. */
function autorun(total) {
  const history = [];
  const chunk = () => {
    try {
      const n = Math.min(500, total - report.step);
      report = timedStep(n);
      history.push(report.broken);
      draw();
      if (report.step < total) return setTimeout(chunk, 0);
      const image = ctx.getImageData(0, 0, canvas.width, canvas.height).data;
      const colours = new Set();
      for (let p = 0; p < image.length; p += 4 * 7) colours.add((image[p] << 16) | (image[p + 1] << 8) | image[p + 2]);
      $('autorun').textContent = JSON.stringify({
        steps: report.step, time: report.time, particles: report.particles, beams: report.beams,
        broken: report.broken, broken_history: history, fragments: Number($('fragments').textContent),
        colours: colours.size, hash: sim.hash(), steps_per_second: 1e3 * pace.steps / Math.max(pace.ms, 1e-9),
      });
      document.body.dataset.done = '1';
    } catch (e) {
      fail(e);
    }
  };
  setTimeout(chunk, 0);
}

async function main() {
  const [k, s] = await Promise.all([
    Shatter.load(new URL('shatter_capi.wasm', import.meta.url)),
    fetch(new URL('specimen.json', import.meta.url)).then((r) => {
      if (!r.ok) throw new Error(`specimen.json: HTTP ${r.status}`);
      return r.json();
    }),
  ]);
  kernel = k; specimen = s;
  sim = new Simulation(kernel, specimen.particles.radius.length, specimen.beams.i.length);
  if (params.has('speed')) $('speed').value = params.get('speed');
  if (params.has('colour')) $('colour').value = params.get('colour');
  $('speed-value').textContent = $('speed').value;
  reset();
  $('start').onclick = () => toggle();
  $('reset').onclick = () => { toggle(false); reset(); };
  $('speed').oninput = () => { $('speed-value').textContent = $('speed').value; };
  $('speed').onchange = () => { toggle(false); reset(); };
  $('colour').onchange = () => draw();
  const steps = Number(params.get('autorun'));
  if (steps > 0) autorun(steps);
}

main().catch(fail);
