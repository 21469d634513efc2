// The explorer page: controls, URL state, workers, plots and readouts. The model is the core,
// compiled to WASM; this file only moves numbers around and draws them.
import init, { presets, param_specs, inspect, case_toml, trace_columns, circuits } from './pkg/softswitch_web.js';
import { drawPlot } from './plot.js';

// Sliders: preset key (core units), label, and a comfortable slider range. The number box takes
// any value; the core validates it against its own range.
const SLIDERS = [
  { key: 'duty', label: 'Command duty', min: 0.05, max: 0.95, step: 0.01 },
  { key: 'period_s', label: 'Switching period', min: 0.02, max: 0.5, step: 0.005 },
  { key: 'load_pressure_mpa', label: 'Load pressure (abs.)', min: 1, max: 15, step: 0.01 },
  { key: 'pump_flow_lpm', label: 'Pump flow', min: 0.5, max: 10, step: 0.01 },
  { key: 'preload_n', label: 'Spring preload', min: 0, max: 60, step: 0.1 },
  { key: 'spring_rate_kn_m', label: 'Spring rate', min: 0, max: 20, step: 0.01 },
  { key: 'sleeve_shim_mm', label: 'Sleeve shim x_s', min: 0, max: 6, step: 0.005, derived: 'unlock' },
  { key: 'gap_um', label: 'Piston clearance c_p', min: 2, max: 60, step: 0.1 },
  { key: 'air_switch_pct', label: 'Entrained air, switched vol.', min: 0, max: 10, step: 0.1 },
  { key: 'air_back_pct', label: 'Entrained air, back vol.', min: 0, max: 10, step: 0.1 },
  { key: 'load_delay_ms', label: 'Valve delay l_d (load cmd)', min: 0, max: 80, step: 0.5 },
  { key: 'tank_delay_ms', label: 'Valve delay t_d (tank cmd)', min: 0, max: 40, step: 0.5 },
];
const TRACE_INTERVAL_S = 1e-4; // one plotted point per 0.1 ms of simulated time
const FIG_DUTIES = Array.from({ length: 19 }, (_, i) => Math.round((0.05 + 0.05 * i) * 100) / 100);

const $ = (id) => document.getElementById(id);
const app = {
  presets: [], specs: {}, columns: [], circuits: [], module: null,
  state: { preset: 'baseline', overrides: {} },
  values: null, gen: 0, pending: null, live: null,
  last: null, // {report, trace, final}
  draws: 0, timings: [], steady: false, error: null,
  fig: { gen: 0, worker: null, points: [], done: false },
};
window.explorer = app; // for the browser test and the curious

// ---------- URL state ----------
function readHash() {
  const p = new URLSearchParams(location.hash.slice(1));
  const state = { preset: p.get('preset') || 'baseline', overrides: {} };
  for (const [k, v] of p) {
    if (k === 'preset') continue;
    if (v === 'true' || v === 'false') state.overrides[k] = v === 'true';
    else if (v.trim() !== '' && Number.isFinite(Number(v))) state.overrides[k] = Number(v);
    else state.overrides[k] = v;
  }
  return state;
}
function hashOf(state) {
  const p = new URLSearchParams();
  p.set('preset', state.preset);
  for (const [k, v] of Object.entries(state.overrides)) p.set(k, String(v));
  return '#' + p.toString();
}
function writeHash() {
  const h = hashOf(app.state);
  if (location.hash !== h) history.replaceState(null, '', h);
}

// ---------- workers ----------
// A run is cancelled by terminating its worker; a spare, already initialised worker takes over
// at once so a slider change never waits for WASM instantiation.
function spawn() {
  const w = new Worker('worker.js', { type: 'module' });
  w.ready = new Promise((resolve) => { w.addEventListener('message', (e) => { if (e.data.type === 'ready') resolve(); }, { once: true }); });
  w.postMessage({ type: 'init', module: app.module });
  w.onmessage = onWorkerMessage;
  return w;
}
let runner = null, spare = null, busy = false;
function takeWorker() {
  if (runner && !busy) return runner;
  if (runner) runner.terminate();
  runner = spare || spawn();
  spare = spawn();
  return runner;
}

function fmtNum(v) { return Number.isFinite(v) ? String(Number(v.toPrecision(10))) : String(v); }

// ---------- controls ----------
function buildControls() {
  const sel = $('preset');
  for (const p of app.presets) {
    const o = document.createElement('option');
    o.value = p.stem; o.textContent = p.stem + (p.description ? ' – ' + p.description : '');
    sel.appendChild(o);
  }
  sel.addEventListener('change', (ev) => { app.state = { preset: sel.value, overrides: {} }; changed(ev, true); });
  // one radio button per simulated circuit, names, labels and descriptions from the core's table
  const choices = $('circuit-choices');
  for (const c of app.circuits) {
    const label = document.createElement('label');
    const input = document.createElement('input');
    input.type = 'radio'; input.name = 'circuit'; input.value = c.name;
    const name = document.createElement('code');
    name.textContent = c.name;
    label.append(input, ' ' + c.label + ' ', name);
    label.title = c.description;
    choices.appendChild(label);
  }
  for (const name of ['circuit', 'solver']) {
    for (const r of document.querySelectorAll(`input[name=${name}]`)) {
      r.addEventListener('change', (ev) => { app.state.overrides[name] = r.value; changed(ev); });
    }
  }
  const box = $('sliders');
  for (const s of SLIDERS) {
    const spec = app.specs[s.key];
    const div = document.createElement('div');
    div.className = 'ctl'; div.id = 'ctl-' + s.key;
    div.innerHTML = `<div class="head"><label class="name" for="num-${s.key}">${s.label}</label><span class="derived" id="der-${s.key}"></span></div>
      <div class="body"><input type="range" id="rng-${s.key}" min="${s.min}" max="${s.max}" step="${s.step}" aria-label="${s.label} slider">
      <input type="number" id="num-${s.key}" step="any"><span class="unit">${spec.unit.replace(/^\((.*)\)$/, '$1')}</span></div>
      <div class="err" id="err-${s.key}" role="alert"></div>`;
    div.title = `${spec.doc}. Key ${s.key}; allowed ${spec.min}${spec.min_exclusive ? ' (excl.)' : ''} to ${spec.max} ${spec.unit}.`;
    box.appendChild(div);
    const rng = div.querySelector('input[type=range]'), num = div.querySelector('input[type=number]');
    rng.addEventListener('input', (ev) => { num.value = rng.value; app.state.overrides[s.key] = Number(rng.value); changed(ev); });
    num.addEventListener('change', (ev) => {
      const v = num.value.trim() === '' ? NaN : Number(num.value);
      app.state.overrides[s.key] = Number.isFinite(v) ? v : num.value;
      changed(ev);
    });
  }
  $('reset').addEventListener('click', (ev) => { app.state.overrides = {}; changed(ev); });
  $('dl-csv').addEventListener('click', downloadCsv);
  $('dl-toml').addEventListener('click', downloadToml);
  $('fig-run').addEventListener('click', startFig);
  $('fig-stop').addEventListener('click', stopFig);
  $('fig-x').addEventListener('change', drawFig);
  window.addEventListener('hashchange', () => {
    if (location.hash !== hashOf(app.state)) { app.state = readHash(); changed({ timeStamp: performance.now() }, true); }
  });
  window.addEventListener('resize', () => { redraw(); drawFig(); });
}

function showError(err) {
  for (const el of document.querySelectorAll('.err')) el.textContent = '';
  for (const el of document.querySelectorAll('.ctl.invalid')) el.classList.remove('invalid');
  if (!err) return;
  const target = err.key && $('err-' + err.key);
  if (target) { target.textContent = err.message; $('ctl-' + err.key)?.classList.add('invalid'); }
  $('err-global').textContent = (err.key ? err.key + ': ' : '') + err.message;
}

function syncControls(info) {
  $('preset').value = app.state.preset;
  const pd = app.presets.find((p) => p.stem === app.state.preset);
  $('preset-desc').textContent = pd && pd.description ? pd.description : '';
  for (const r of document.querySelectorAll('input[name=circuit]')) r.checked = r.value === info.circuit;
  const cd = app.circuits.find((c) => c.name === info.circuit);
  $('circuit-desc').textContent = cd ? cd.description : '';
  for (const r of document.querySelectorAll('input[name=solver]')) r.checked = r.value === info.solver;
  $('solver').hidden = !info.solver; // a core without the solver key
  for (const s of SLIDERS) {
    const v = info.values[s.key];
    const rng = $('rng-' + s.key), num = $('num-' + s.key);
    if (Number(rng.min) > v) rng.min = v;
    if (Number(rng.max) < v) rng.max = v;
    if (document.activeElement !== num) num.value = fmtNum(v);
    if (document.activeElement !== rng) rng.value = v;
    $('ctl-' + s.key).classList.toggle('changed', s.key in app.state.overrides);
    if (s.derived === 'unlock') $('der-' + s.key).textContent = `unlock distance ${fmtNum(info.unlock_distance_mm)} mm = shim + ${fmtNum(info.values.lock_open_travel_mm)}`;
  }
}

// A change from the user (or the URL): validate with the core, then start a run.
function changed(ev, presetChanged = false) {
  const t0 = ev && Number.isFinite(ev.timeStamp) ? ev.timeStamp : performance.now();
  pruneOverrides();
  writeHash();
  const info = JSON.parse(inspect(app.state.preset, JSON.stringify(app.state.overrides)));
  if (!info.ok) {
    app.error = info.error;
    showError(info.error);
    if (presetChanged || !app.values) $('preset').value = app.state.preset;
    if (runner && busy) { runner.terminate(); runner = null; busy = false; }
    app.gen++;
    setStatus('invalid', 'Invalid parameters: ' + info.error.message + ' (plots show the last valid result)');
    document.getElementById('readouts').classList.add('stale');
    redraw('invalid parameters: showing the last valid result');
    return;
  }
  app.error = null;
  showError(null);
  app.values = info;
  syncControls(info);
  startRun(t0);
}

// Drop overrides equal to the preset's own value, so the URL names only real changes.
const presetInfo = {};
function pruneOverrides() {
  const name = app.state.preset;
  if (!(name in presetInfo)) presetInfo[name] = JSON.parse(inspect(name, '{}'));
  const base = presetInfo[name];
  if (!base.ok) return;
  for (const [k, v] of Object.entries(app.state.overrides)) {
    if ((k === 'circuit' && v === base.circuit) || (k === 'solver' && v === base.solver) || (k in base.values && Number(fmtNum(base.values[k])) === v)) delete app.state.overrides[k];
  }
}

function setStatus(state, text) { const s = $('status'); s.dataset.state = state; s.textContent = text; }

function startRun(t0) {
  const gen = ++app.gen;
  app.steady = false;
  app.live = { gen, t0, first: null };
  const w = takeWorker();
  busy = true;
  setStatus('running', 'Simulating…');
  w.postMessage({ type: 'run', gen, preset: app.state.preset, overrides: app.state.overrides, interval: TRACE_INTERVAL_S });
}

function onWorkerMessage(ev) {
  const m = ev.data;
  if (m.type === 'ready' || m.gen !== app.gen) return;
  if (m.type === 'period') {
    const report = JSON.parse(m.report);
    app.last = { report, trace: m.trace, final: false, period: m.period };
    render();
    if (app.live.first === null) app.live.first = performance.now() - app.live.t0;
    setStatus('running', `Period ${m.period + 1} done (${m.ms.toFixed(0)} ms), converging to cyclic steady state…`);
  } else if (m.type === 'done') {
    busy = false;
    const report = JSON.parse(m.report);
    app.last = { report, trace: m.trace, final: true };
    render();
    const steadyMs = performance.now() - app.live.t0;
    const r = report.report;
    app.timings.push({ gen: m.gen, first_ms: app.live.first ?? steadyMs, steady_ms: steadyMs, wasm_ms: m.ms, periods: r.periods_simulated, wasm_ms_per_period: m.ms / r.periods_simulated });
    app.steady = true;
    drawFig(); figStatus();
    const invalid = report.validity && !report.validity.valid ? `NOT VALID (failed checks: ${report.validity.warnings.map((w) => w.check).join(', ')}). ` : '';
    setStatus('done', `${invalid}${r.steady_state_reached ? 'Cyclic steady state' : 'Period cap reached (not steady)'} after ${r.periods_simulated} periods: ${m.ms.toFixed(0)} ms in WASM (${(m.ms / r.periods_simulated).toFixed(1)} ms per period, ${report.solver || 'euler'} solver, ${Math.round(report.stats.steps / r.periods_simulated)} steps per period); redrawn ${steadyMs.toFixed(0)} ms after the change, first period shown after ${(app.live.first ?? steadyMs).toFixed(0)} ms.`);
  } else if (m.type === 'error') {
    busy = false;
    app.steady = true;
    setStatus('error', 'Run failed: ' + m.message);
    $('err-global').textContent = m.message;
    redraw('run failed: ' + m.message);
  }
}

// ---------- readouts and plots ----------
const pct = (v) => (Number.isFinite(v) ? (100 * v).toFixed(2) + ' %' : '–');
function render() {
  const { report } = app.last;
  const r = report.report;
  $('readouts').classList.toggle('stale', !app.last.final);
  const eff = $('ro-eff');
  eff.textContent = pct(r.efficiency); eff.dataset.value = String(r.efficiency);
  $('ro-eff-precise').textContent = 'η = ' + String(r.efficiency);
  $('ro-flow').textContent = pct(r.flow_duty);
  $('ro-cvd').textContent = pct(r.control_valve_duty);
  $('ro-peak').textContent = (r.peak_switch_pressure_pa / 1e6).toFixed(3) + ' MPa';
  const parts = report.components;
  if (r.unlock_time_s === null) { $('ro-unlock').textContent = 'never'; $('ro-unlock-rel').textContent = parts.lock_piston === 'free' ? '' : 'piston held'; }
  else {
    $('ro-unlock').textContent = (r.unlock_time_s * 1e3).toFixed(2) + ' ms';
    const rel = r.unlock_relative_s * 1e3;
    $('ro-unlock-rel').textContent = `${rel >= 0 ? '+' : ''}${rel.toFixed(2)} ms from t_off + t_d`;
  }
  // the passive soft switch and the relief valve, for the circuits that have them
  $('ro-passive-box').hidden = parts.passive_piston !== 'free';
  $('ro-passive').textContent = (r.max_passive_displacement_m * 1e3).toFixed(3) + ' mm';
  $('ro-passive-stop').textContent = r.passive_hits_stop ? `hits its stop (stroke ${fmtNum(report.passive_stroke_m * 1e3)} mm)` : `of ${fmtNum(report.passive_stroke_m * 1e3)} mm stroke`;
  $('ro-relief-box').hidden = !parts.relief_valve;
  const relief = r.ledger.relief_valve_j;
  $('ro-relief').textContent = relief.toPrecision(4) + ' J';
  $('ro-relief-frac').textContent = `${pct(relief / r.energy_pump_j)} of the pump's energy per period`;
  // the accumulator's inlet loss (its ledger line is left out of the JSON when zero)
  $('ro-acc-box').hidden = !parts.accumulator;
  const inlet = r.ledger.accumulator_inlet_j || 0;
  $('ro-acc').textContent = inlet.toPrecision(4) + ' J';
  $('ro-acc-frac').textContent = `${pct(inlet / r.energy_pump_j)} of the pump's energy per period`;
  const v = $('ro-verdict');
  v.textContent = report.verdict_text; v.dataset.verdict = r.verdict;
  $('ro-failing').textContent = report.failing.length > 1 ? 'also failing: ' + report.failing.slice(1).join('; ') : '';
  renderValidity(report.validity);
  const notValid = report.validity && !report.validity.valid ? ' NOT VALID: the figures above failed a validity check (greyed; see the warnings), do not use them as results.' : '';
  $('run-info').textContent = app.last.final
    ? `Last period of ${r.periods_simulated} (${r.steady_state_reached ? 'cyclic steady state' : 'period cap, not steady'}). Back-flow to load via the back check valve: efficiency with it ${pct(r.efficiency_with_back_flow)}.${notValid}`
    : `Preview: period ${app.last.period + 1} of a run still converging (readouts greyed).`;
  redraw();
}

// The core's validity checks of a finished run: a "valid" badge, or "NOT VALID" with each failed
// check (name, value, limit, text) and every readout greyed. A preview period is not checked yet
// (validity null).
function renderValidity(validity) {
  const badge = $('ro-valid'), list = $('ro-warnings');
  list.textContent = '';
  if (!validity) {
    badge.textContent = 'checked when the run ends'; badge.dataset.valid = 'pending';
  } else if (validity.valid) {
    badge.textContent = 'valid'; badge.dataset.valid = 'true';
  } else {
    badge.textContent = 'NOT VALID'; badge.dataset.valid = 'false';
    for (const w of validity.warnings) {
      const li = document.createElement('li');
      li.dataset.check = w.check;
      const name = document.createElement('code');
      name.textContent = w.check;
      li.append(name, ` ${fmtNum(w.value)} (limit ${fmtNum(w.limit)}): ${w.text}`);
      list.appendChild(li);
    }
  }
  $('readouts').classList.toggle('not-valid', !!validity && !validity.valid);
}

function column(trace, name, scale) {
  const j = app.columns.indexOf(name), w = app.columns.length, n = Math.floor(trace.length / w);
  const out = new Float64Array(n);
  for (let i = 0; i < n; i++) out[i] = trace[i * w + j] * scale;
  return out;
}

function redraw(message) {
  if (!app.last) {
    for (const id of ['plot-piston', 'plot-pressure', 'plot-spool', 'plot-areas', 'plot-relief', 'plot-accumulator']) drawPlot($(id), { title: '', series: [], message: message || 'simulating…' });
    return;
  }
  const { report, trace } = app.last;
  const r = report.report;
  const t = column(trace, 'phase_s', 1e3);
  const ev = r.valve_events;
  const ms = (s) => (s === null || s === undefined ? NaN : s * 1e3);
  const markers = [
    { x: ms(ev.tank_close_s), label: 't1' }, { x: ms(ev.load_open_s), label: 't2' },
    { x: ms(ev.load_close_s), label: 't3' }, { x: ms(ev.tank_open_s), label: 't4' },
  ];
  const unlockMk = r.unlock_time_s !== null ? [{ x: ms(r.unlock_time_s), label: 'unlock', color: '#7a3db8' }] : [];
  const msg = message || (app.error ? 'invalid parameters: showing the last valid result' : undefined);
  const xrange = [0, report.period_s * 1e3];
  const xlabel = 'time in period (ms)';
  // the columns this circuit has (the flat trace holds every column, zeros for absent components)
  const has = (name) => report.columns.includes(name);
  const passive = has('x_passive_m');
  const pistonSeries = [{ x: t, y: column(trace, 'x_piston_m', 1e3), color: '#1f5fbf', label: 'x_p' }];
  const pistonLines = [{ y: report.unlock_distance_m * 1e3, label: 'unlock distance', color: '#7a3db8' }];
  if (passive) {
    pistonSeries.push({ x: t, y: column(trace, 'x_passive_m', 1e3), color: '#e67e22', label: 'x_passive' });
    pistonLines.push({ y: report.passive_stroke_m * 1e3, label: 'passive stroke', color: '#e67e22' });
  }
  drawPlot($('plot-piston'), {
    title: passive ? 'Piston displacements' : 'Piston displacement', xlabel, ylabel: 'displacement (mm)', xrange, message: msg,
    series: pistonSeries,
    hlines: pistonLines,
    markers: markers.concat(unlockMk),
  });
  drawPlot($('plot-pressure'), {
    title: 'Pressures (absolute)', xlabel, ylabel: 'pressure (MPa)', xrange, message: msg,
    series: [
      { x: t, y: column(trace, 'p_switch_pa', 1e-6), color: '#c0392b', label: 'P_switch' },
      { x: t, y: column(trace, 'p_back_pa', 1e-6), color: '#16a085', label: 'P_back' },
    ].concat(has('p_accumulator_pa') ? [{ x: t, y: column(trace, 'p_accumulator_pa', 1e-6), color: '#3c6e3c', label: 'P_accumulator' }] : []),
    hlines: [{ y: report.load_pressure_pa / 1e6, label: 'P_load', color: '#888' }]
      .concat(has('q_relief_m3s') ? [{ y: report.relief_crack_pressure_pa / 1e6, label: 'relief cracking', color: '#8e44ad' }] : []),
    markers: markers.concat(unlockMk),
  });
  drawPlot($('plot-spool'), {
    title: 'Valve spool position', xlabel, ylabel: 's (µm, 0 = load open)', xrange, message: msg,
    series: [{ x: t, y: column(trace, 'spool_m', 1e6), color: '#34495e', label: 'spool' }],
    markers,
  });
  drawPlot($('plot-areas'), {
    title: 'Valve port areas', xlabel, ylabel: 'open area (mm²)', xrange, message: msg,
    series: [
      { x: t, y: column(trace, 'area_load_m2', 1e6), color: '#c0392b', label: 'load port' },
      { x: t, y: column(trace, 'area_tank_m2', 1e6), color: '#2980b9', label: 'tank port' },
    ],
    markers,
  });
  const relief = $('plot-relief');
  relief.hidden = !has('q_relief_m3s');
  if (!relief.hidden) {
    drawPlot(relief, {
      title: 'Relief valve flow', xlabel, ylabel: 'flow (L/min)', xrange, message: msg,
      series: [{ x: t, y: column(trace, 'q_relief_m3s', 6e4), color: '#8e44ad', label: 'Q_relief' }],
      markers,
    });
  }
  const acc = $('plot-accumulator');
  acc.hidden = !has('q_accumulator_m3s');
  if (!acc.hidden) {
    drawPlot(acc, {
      title: 'Accumulator inlet flow', xlabel, ylabel: 'flow (L/min)', xrange, message: msg,
      series: [{ x: t, y: column(trace, 'q_accumulator_m3s', 6e4), color: '#3c6e3c', label: 'Q_accumulator' }],
      markers,
    });
  }
  app.draws++;
  document.body.dataset.draws = String(app.draws);
}

// ---------- Fig 4.13 ----------
function startFig() {
  stopFig();
  const overrides = Object.assign({}, app.state.overrides);
  delete overrides.duty; delete overrides.circuit;
  const f = app.fig;
  f.gen++; f.points = []; f.done = false; f.t0 = performance.now();
  f.key = figKey();
  f.worker = spawn();
  f.worker.onmessage = (ev) => {
    const m = ev.data;
    if (m.gen !== f.gen) return;
    if (m.type === 'point') {
      const p = { circuit: m.circuit, duty: m.duty, ms: m.ms };
      if (m.error) p.error = m.error; else { const j = JSON.parse(m.report), r = j.report; p.cvd = r.control_valve_duty; p.flow = r.flow_duty; p.eff = r.efficiency; p.verdict = r.verdict; p.valid = j.validity.valid; }
      f.points.push(p);
    } else if (m.type === 'figdone') { f.done = true; f.worker.terminate(); f.worker = null; }
    figStatus(); drawFig();
  };
  f.worker.postMessage({ type: 'fig', gen: f.gen, preset: app.state.preset, overrides, duties: FIG_DUTIES, circuits: ['soft-switch', 'none'] });
  figStatus(); drawFig();
}
function figKey() {
  const o = Object.assign({}, app.state.overrides); delete o.duty; delete o.circuit;
  return app.state.preset + JSON.stringify(o);
}
function stopFig() { const f = app.fig; if (f.worker) { f.worker.terminate(); f.worker = null; f.gen++; figStatus(); } }
function figStatus() {
  const f = app.fig, total = FIG_DUTIES.length * 2, s = $('fig-status');
  const failed = f.points.filter((p) => p.error).length;
  const invalid = f.points.filter((p) => !p.error && !p.valid).length;
  s.dataset.points = String(f.points.length); s.dataset.done = f.done ? '1' : '0';
  if (f.done && f.t1 === undefined) f.t1 = performance.now();
  if (!f.done) f.t1 = undefined;
  const stale = f.points.length && f.key !== figKey() ? ' (for earlier parameters: press Compute to update)' : '';
  s.textContent = `${f.points.length} / ${total} points${failed ? `, ${failed} failed` : ''}${invalid ? `, ${invalid} NOT VALID` : ''}${f.done ? ` in ${((f.t1 - f.t0) / 1000).toFixed(1)} s` : f.worker ? ' …' : ''}${stale}`;
}
function drawFig() {
  const ax = $('fig-x').value; // 'cvd' (the thesis' axis) or 'flow'
  // lines join valid points only; points that failed a validity check are drawn apart
  const pts = (c) => app.fig.points.filter((p) => p.circuit === c && !p.error && p.valid).sort((a, b) => a[ax] - b[ax]);
  const ss = pts('soft-switch'), ns = pts('none');
  const bad = app.fig.points.filter((p) => !p.error && !p.valid);
  const series = [
    { x: [0, 100], y: [0, 100], color: '#888', label: 'throttling (η = x)', dash: [6, 4] },
    { x: ns.map((p) => 100 * p[ax]), y: ns.map((p) => 100 * p.eff), color: '#c0392b', label: 'no soft switch', points: true },
    { x: ss.map((p) => 100 * p[ax]), y: ss.map((p) => 100 * p.eff), hollow: ss.map((p) => p.verdict !== 'proper'), color: '#1f5fbf', label: 'soft switch (hollow: not proper)', points: true },
  ];
  if (bad.length) series.push({ x: bad.map((p) => 100 * p[ax]), y: bad.map((p) => 100 * p.eff), hollow: bad.map(() => true), color: '#111', label: 'NOT VALID (not joined)', points: true, line: false, radius: 4 });
  if (app.last && app.last.final) {
    const r = app.last.report.report;
    const v = app.last.report.validity;
    series.push({ x: [100 * (ax === 'cvd' ? r.control_valve_duty : r.flow_duty)], y: [100 * r.efficiency], color: '#f39c12', label: v && !v.valid ? 'current run (NOT VALID)' : 'current run', points: true, line: false, radius: 5 });
  }
  const xname = ax === 'cvd' ? 'control valve duty' : 'flow duty';
  drawPlot($('plot-fig413'), {
    title: 'Efficiency vs ' + xname, xlabel: xname + ' (%)', ylabel: 'efficiency (%)',
    xrange: [0, 100], yrange: [0, 100], series,
    message: app.fig.points.length === 0 && !app.fig.worker ? 'press "Compute" to run the duty sweep' : undefined,
  });
}

// ---------- downloads ----------
function download(name, text, type) {
  const a = document.createElement('a');
  a.href = URL.createObjectURL(new Blob([text], { type }));
  a.download = name; document.body.appendChild(a); a.click(); a.remove();
  setTimeout(() => URL.revokeObjectURL(a.href), 1000);
}
function downloadCsv() {
  if (!app.last) return;
  // the circuit's columns only, as the report names them
  const names = app.last.report.columns, idx = names.map((n) => app.columns.indexOf(n));
  const w = app.columns.length, tr = app.last.trace, lines = [names.join(',')];
  for (let i = 0; i + w <= tr.length; i += w) lines.push(idx.map((j) => String(tr[i + j])).join(','));
  download(`softswitch-${app.state.preset}-trace.csv`, lines.join('\n') + '\n', 'text/csv');
}
function downloadToml() {
  try { download(`softswitch-${app.state.preset}-explorer.toml`, case_toml(app.state.preset, JSON.stringify(app.state.overrides)), 'application/toml'); }
  catch (e) { $('err-global').textContent = String(e.message || e); }
}

// ---------- start ----------
async function main() {
  app.module = await WebAssembly.compileStreaming(fetch('pkg/softswitch_web_bg.wasm'));
  await init({ module_or_path: app.module });
  app.presets = JSON.parse(presets());
  for (const s of JSON.parse(param_specs())) app.specs[s.key] = s;
  app.columns = trace_columns();
  app.circuits = JSON.parse(circuits());
  buildControls();
  runner = spawn(); spare = spawn();
  app.state = readHash();
  drawFig();
  changed({ timeStamp: performance.now() }, true);
}
main().catch((e) => setStatus('error', 'Could not start: ' + (e && e.message ? e.message : e)));
