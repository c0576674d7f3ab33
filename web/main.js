// The page: runs one built-in scene of the cosserat library (compiled to wasm32) live, draws
// it with render.js, and lets the mouse pull the cloth. `window.cosserat` is the hook that
// web/test.js drives (read positions, project vertices, hash a fresh run).

import init, { WebSim, sceneList, presetList, fieldList } from './pkg/cosserat_web.js';
import { Renderer, dot } from './render.js';

const $ = (id) => document.getElementById(id);
const lines = (s) => s.split('\n').filter((l) => l).map((l) => l.split('\t'));

// Camera per scene: orbit target (m), distance (m), yaw, pitch (rad).
const VIEWS = {
  'stretch-release': { target: [0.5, 0.5, 0.05], distance: 1.9, yaw: -1.9, pitch: 0.55 },
  curtain: { target: [0.5, 0.9, -0.45], distance: 2.6, yaw: -1.75, pitch: 0.3 },
  flag: { target: [1.0, 0.1, 0.5], distance: 3.0, yaw: -1.9, pitch: 0.35 },
  'corner-hang': { target: [0.15, 0.9, -0.6], distance: 3.0, yaw: -1.9, pitch: 0.3 },
};

// Log-scale sliders: value = 10^slider; the slider's minimum means 0 where `zeroAtMin`.
const SLIDERS = {
  zeta: { min: -2, max: 3, zeroAtMin: false, unit: 'N/m' },
  xi: { min: -8, max: -2, zeroAtMin: true, unit: 'N·m' },
  phi: { min: -10, max: -3, zeroAtMin: true, unit: 'N' },
  damping: { min: -3, max: 1, zeroAtMin: true, unit: 'kg/(m²·s)' },
};

const ui = {
  sim: null,
  scene: 'stretch-release',
  paused: false,
  field: 'displacement',
  range: [0, 1e-9],
  grab: null, // { index, plane point, plane normal }
  orbit: null, // last mouse position while orbiting
  stepAcc: 0,
  // The measurement window (about 0.5 s): steps and milliseconds spent stepping, milliseconds
  // drawing, frames, and the simulated time at its start.
  timed: { steps: 0, ms: 0, drawMs: 0, frames: 0, since: 0, simStart: 0 },
  rate: NaN,
  // The last window's figures (also read by web/test.js): steps per second of stepping time,
  // draw time per frame (ms), and simulated seconds per wall second actually achieved.
  perf: { rate: NaN, drawMs: NaN, achieved: NaN },
  error: '',
  last: 0,
};

function fmt(x, unit) {
  if (x === 0) return `0 ${unit}`;
  return `${x.toExponential(2)} ${unit}`;
}

function sliderValue(id) {
  const s = SLIDERS[id];
  const v = Number($(id).value);
  return s.zeroAtMin && v <= s.min ? 0 : 10 ** v;
}

function setSlider(id, x) {
  const s = SLIDERS[id];
  const el = $(id);
  el.value = x > 0 ? String(Math.min(s.max, Math.max(s.min, Math.log10(x)))) : String(s.min);
  $(`${id}Out`).textContent = fmt(sliderValue(id), s.unit);
}

function showError(msg) {
  ui.error = msg;
  $('error').textContent = msg;
  ui.paused = true;
  $('pause').textContent = 'Run';
}

function clearError() {
  ui.error = '';
  $('error').textContent = '';
}

function syncMaterial() {
  const [zeta, xi, phi, , damping] = ui.sim.material();
  const preset = ui.sim.presetName();
  $('preset').value = preset;
  for (const [id, x] of [['zeta', zeta], ['xi', xi], ['phi', phi], ['damping', damping]]) {
    setSlider(id, x);
  }
  for (const id of ['zeta', 'xi', 'phi']) $(id).disabled = preset !== '';
}

function loadScene() {
  clearError();
  if (ui.sim) ui.sim.free();
  ui.scene = $('scene').value;
  try {
    ui.sim = new WebSim(ui.scene, Number($('segments').value));
  } catch (e) {
    showError(String(e.message || e));
    return;
  }
  ui.faces = ui.sim.faces();
  ui.pinned = ui.sim.pinned();
  ui.n = ui.sim.nVertices();
  ui.renderer.setMesh(ui.faces, ui.n);
  Object.assign(ui.renderer.camera, structuredClone(VIEWS[ui.scene]));
  ui.range = [0, 1e-9];
  ui.grab = null;
  ui.stepAcc = 0;
  ui.timed = { steps: 0, ms: 0, drawMs: 0, frames: 0, since: performance.now(), simStart: 0 };
  syncMaterial();
}

function applyMaterial() {
  clearError();
  const preset = $('preset').value;
  try {
    if (preset) {
      ui.sim.setPreset(preset, sliderValue('damping'));
    } else {
      ui.sim.setIsotropic(sliderValue('zeta'), sliderValue('xi'), sliderValue('phi'),
        sliderValue('damping'));
    }
  } catch (e) {
    showError(String(e.message || e));
  }
  syncMaterial();
}

// Colour values in [0, 1] (NaN stays NaN) over a range that grows at once and shrinks by 10 %
// of the gap a frame, so the colours do not flicker from frame to frame.
function colours(values) {
  let lo = Infinity, hi = -Infinity;
  for (const x of values) {
    if (Number.isFinite(x)) { lo = Math.min(lo, x); hi = Math.max(hi, x); }
  }
  if (ui.field !== 'height') lo = 0;
  if (!Number.isFinite(hi)) { lo = 0; hi = 1; }
  const [plo, phi] = ui.range;
  ui.range = [Math.min(lo, plo + 0.1 * (lo - plo)), Math.max(hi, phi + 0.1 * (hi - phi))];
  const [a, b] = ui.range;
  const span = b - a > 1e-300 ? b - a : 1;
  const out = new Float32Array(values.length);
  for (let i = 0; i < values.length; i++) out[i] = (values[i] - a) / span;
  return out;
}

function stepFrame(now) {
  const wall = Math.min(now - ui.last, 50) / 1000;
  ui.last = now;
  if (ui.paused || !ui.sim) return;
  const dt = ui.sim.dt();
  ui.stepAcc += wall / dt;
  const want = Math.floor(ui.stepAcc);
  const start = performance.now();
  // At most 14 ms of stepping per frame (a longer budget, up to 3/4 of a slow frame interval,
  // was measured slower in headless Chromium: 0.08 against 0.12x real time at 40 x 40).
  let done = 0;
  while (done < want && performance.now() - start < 14) {
    const k = Math.min(want - done, 8);
    try {
      ui.sim.step(k);
    } catch (e) {
      showError(`step failed: ${e.message || e}`);
      break;
    }
    done += k;
  }
  const ms = performance.now() - start;
  // Behind real time: drop the backlog instead of chasing it.
  ui.stepAcc = done < want ? 0 : ui.stepAcc - done;
  ui.timed.steps += done;
  ui.timed.ms += ms;
  if (now - ui.timed.since > 500 && ui.timed.ms > 0) {
    const w = ui.timed;
    ui.rate = (1000 * w.steps) / w.ms;
    ui.perf = {
      rate: ui.rate,
      drawMs: w.frames > 0 ? w.drawMs / w.frames : NaN,
      achieved: (ui.sim.time() - w.simStart) / ((now - w.since) / 1000),
    };
    ui.timed = { steps: 0, ms: 0, drawMs: 0, frames: 0, since: now, simStart: ui.sim.time() };
  }
}

function render() {
  const sim = ui.sim;
  if (!sim) return;
  const t0 = performance.now();
  const pos = sim.positions();
  const p32 = new Float32Array(pos);
  let values;
  try {
    values = colours(sim.field(ui.field));
  } catch (e) {
    showError(String(e.message || e));
    values = new Float32Array(ui.n).fill(NaN);
  }
  const pins = [];
  for (let i = 0; i < ui.n; i++) {
    if (ui.pinned[i]) pins.push(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]);
  }
  const grab = ui.grab
    ? [pos[3 * ui.grab.index], pos[3 * ui.grab.index + 1], pos[3 * ui.grab.index + 2]]
    : [];
  ui.renderer.draw(p32, values, new Float32Array(pins), new Float32Array(grab));
  ui.timed.drawMs += performance.now() - t0;
  ui.timed.frames += 1;
  const dt = sim.dt();
  const rt = ui.rate * dt;
  const p = ui.perf;
  const ok = (x) => Number.isFinite(x);
  $('stats').innerHTML = [
    `t = ${sim.time().toFixed(3)} s, step ${sim.stepCount()}`,
    `dt = ${dt.toExponential(3)} s (${ui.n} vertices)`,
    `measured: <b id="rate">${ok(ui.rate) ? ui.rate.toFixed(0) : '–'}</b> steps/s`
      + (ok(rt) ? ` = ${rt.toFixed(2)}× real time (stepping only)` : ''),
    `draw ${ok(p.drawMs) ? p.drawMs.toFixed(1) : '–'} ms/frame; achieved `
      + `${ok(p.achieved) ? p.achieved.toFixed(2) : '–'}× real time`,
    `colour: ${ui.field} ${ui.range[0].toExponential(2)} … ${ui.range[1].toExponential(2)}`,
  ].join('<br>');
}

function frame(now) {
  stepFrame(now);
  render();
  requestAnimationFrame(frame);
}

// ---- mouse: drag the cloth (left button on it), orbit (elsewhere, or right button), zoom.

function canvasXY(ev) {
  const r = ui.renderer.canvas.getBoundingClientRect();
  return [ev.clientX - r.left, ev.clientY - r.top];
}

// The vertex under canvas pixel (x, y): the one projecting nearest to it, within 16 px (the
// nearer to the eye on a tie); null when none.
function pick(x, y) {
  const pos = ui.sim.positions();
  let best = null;
  for (let i = 0; i < ui.n; i++) {
    const s = ui.renderer.project([pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]]);
    if (!s) continue;
    const d = Math.hypot(s.x - x, s.y - y);
    if (d < 16 && (best === null || d < best.d || (d === best.d && s.depth < best.depth))) {
      best = { i, depth: s.depth, d };
    }
  }
  return best && best.i;
}

function dragTarget(x, y) {
  const g = ui.grab;
  const ray = ui.renderer.ray(x, y);
  const denom = dot(ray.dir, g.normal);
  if (Math.abs(denom) < 1e-9) return null;
  const t = dot([0, 1, 2].map((k) => g.point[k] - ray.origin[k]), g.normal) / denom;
  return [0, 1, 2].map((k) => ray.origin[k] + t * ray.dir[k]);
}

function onDown(ev) {
  if (!ui.sim) return;
  const [x, y] = canvasXY(ev);
  if (ev.button === 0 && !ev.shiftKey) {
    const i = pick(x, y);
    if (i !== null) {
      const pos = ui.sim.positions();
      const q = [pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]];
      try {
        if (ui.sim.grab(i, q[0], q[1], q[2])) {
          ui.grab = { index: i, point: q, normal: ui.renderer.ray(x, y).forward };
          ev.preventDefault();
          return;
        }
      } catch (e) {
        showError(String(e.message || e));
        return;
      }
    }
  }
  ui.orbit = [x, y];
  ev.preventDefault();
}

function onMove(ev) {
  const [x, y] = canvasXY(ev);
  if (ui.grab) {
    const t = dragTarget(x, y);
    if (t) {
      try {
        ui.sim.dragTo(t[0], t[1], t[2]);
      } catch (e) {
        showError(String(e.message || e));
      }
    }
  } else if (ui.orbit) {
    ui.renderer.camera.orbit(x - ui.orbit[0], y - ui.orbit[1]);
    ui.orbit = [x, y];
  }
}

function onUp() {
  if (ui.grab) {
    try {
      ui.sim.release();
    } catch (e) {
      showError(String(e.message || e));
    }
  }
  ui.grab = null;
  ui.orbit = null;
}

// ---- set-up

async function main() {
  await init();
  const canvas = $('view');
  try {
    ui.renderer = new Renderer(canvas);
  } catch (e) {
    showError(String(e.message || e));
    return;
  }
  for (const [name, about] of lines(sceneList())) {
    $('scene').add(new Option(name, name));
    $('scene').lastChild.title = about;
  }
  $('preset').add(new Option('isotropic: ζ, ξ, φ below', ''));
  for (const [name, about] of lines(presetList())) {
    $('preset').add(new Option(name, name));
    $('preset').lastChild.title = about;
  }
  for (const [name] of lines(fieldList())) $('field').add(new Option(name, name));
  $('field').value = ui.field;
  for (const id of Object.keys(SLIDERS)) {
    const s = SLIDERS[id];
    Object.assign($(id), { min: s.min, max: s.max, step: 'any' });
    $(id).addEventListener('input', () => {
      $(`${id}Out`).textContent = fmt(sliderValue(id), s.unit);
    });
    $(id).addEventListener('change', applyMaterial);
  }
  $('preset').addEventListener('change', applyMaterial);
  $('scene').addEventListener('change', loadScene);
  $('segments').addEventListener('change', loadScene);
  $('field').addEventListener('change', () => {
    ui.field = $('field').value;
    ui.range = [0, 1e-9];
  });
  $('pause').addEventListener('click', () => {
    ui.paused = !ui.paused;
    $('pause').textContent = ui.paused ? 'Run' : 'Pause';
  });
  $('reset').addEventListener('click', () => {
    clearError();
    try {
      ui.sim.reset();
    } catch (e) {
      showError(String(e.message || e));
    }
    ui.grab = null;
    ui.range = [0, 1e-9];
    ui.stepAcc = 0;
    ui.timed = { steps: 0, ms: 0, drawMs: 0, frames: 0, since: performance.now(), simStart: 0 };
  });
  canvas.addEventListener('mousedown', onDown);
  window.addEventListener('mousemove', onMove);
  window.addEventListener('mouseup', onUp);
  canvas.addEventListener('contextmenu', (ev) => ev.preventDefault());
  canvas.addEventListener('wheel', (ev) => {
    ui.renderer.camera.zoom(Math.exp(ev.deltaY * 0.001));
    ev.preventDefault();
  }, { passive: false });
  loadScene();

  // The test hook (web/test.js).
  window.cosserat = {
    ui,
    WebSim,
    positions: () => Array.from(ui.sim.positions()),
    stepCount: () => ui.sim.stepCount(),
    // Page coordinates of vertex i as drawn now.
    screenOf: (i) => {
      const p = ui.sim.positions();
      const s = ui.renderer.project([p[3 * i], p[3 * i + 1], p[3 * i + 2]]);
      const r = canvas.getBoundingClientRect();
      return { x: r.left + s.x, y: r.top + s.y };
    },
    // A fresh run of `steps` steps of `scene` (segments: 0 = its own), off the live one.
    run: (scene, segments, steps) => {
      const sim = new WebSim(scene, segments);
      const t0 = performance.now();
      sim.step(steps);
      const ms = performance.now() - t0;
      const out = {
        hash: sim.hash(), dt: sim.dt(), criticalDt: sim.criticalDt(), steps: sim.stepCount(),
        ms, positions: Array.from(sim.positions()),
      };
      sim.free();
      return out;
    },
  };
  ui.last = performance.now();
  ui.timed.since = ui.last;
  requestAnimationFrame(frame);
  document.body.dataset.ready = 'true';
}

main().catch((e) => {
  console.error(e);
  $('error').textContent = String(e.message || e);
});
