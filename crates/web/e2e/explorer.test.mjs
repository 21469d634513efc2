// End-to-end test of the explorer in headless Chromium (Debian's /usr/bin/chromium driven by
// playwright-core). Serves crates/web/dist on 127.0.0.1, then checks: baseline efficiency equals
// the native one to the last digit, the duty slider redraws plots and changes readouts, a stale
// run is cancelled, invalid values show the core's message next to the control, the Fig 4.13
// panel fills in, the TOML download reloads natively to the same efficiency, the CSV download
// has the trace columns, the baseline shows "valid" and a result that fails a validity check
// (a URL with a components' rating below its peak pressure) a "NOT VALID" badge with the CLI's
// warnings and greyed readouts, the circuit control offers every simulated circuit (`dual` gives
// a checked result, the relief preset its relief plot and readout). Prints the slider-to-redraw medians and the WASM/native time ratio.
import { chromium } from 'playwright-core';
import { spawnSync } from 'node:child_process';
import { createHash } from 'node:crypto';
import { mkdirSync, readFileSync, readdirSync, writeFileSync, existsSync } from 'node:fs';
import { dirname, join, resolve } from 'node:path';
import { fileURLToPath } from 'node:url';
import { serve } from './serve.mjs';

const here = dirname(fileURLToPath(import.meta.url));
const webDir = resolve(here, '..');
const root = resolve(webDir, '../..');
const dist = join(webDir, 'dist');
const out = join(here, 'out');
mkdirSync(out, { recursive: true });
const TRACE_INTERVAL_S = 1e-4; // must match www/app.js
const CHANGES = 6;
const T = 300_000; // generous per-wait timeout: the machine is shared

let failures = 0;
function check(ok, what) {
  console.log(`${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures++;
}
const median = (a) => { const s = a.slice().sort((x, y) => x - y); const n = s.length; return n ? (n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2) : NaN; };
const log = (...a) => console.log('e2e:', ...a);

function cargo(args) {
  const r = spawnSync('cargo', args, { cwd: root, encoding: 'utf8', timeout: 1_800_000, maxBuffer: 1 << 28 });
  return { ok: r.status === 0, stdout: r.stdout || '', stderr: (r.stderr || '') + (r.error ? String(r.error) : '') };
}
function efficiencyLiteral(text) {
  const m = /"efficiency"\s*:\s*(-?[0-9][0-9.eE+-]*)/.exec(text);
  return m ? m[1] : null;
}
function nativeExample(presetOrPath) {
  const r = cargo(['run', '-q', '--release', '-p', 'softswitch-web', '--example', 'native_baseline', '--', presetOrPath, String(TRACE_INTERVAL_S)]);
  if (!r.ok) throw new Error('native example failed: ' + r.stderr);
  const line = r.stdout.trim().split('\n').pop();
  return { json: JSON.parse(line), literal: efficiencyLiteral(line) };
}

// ---------- native references ----------
log('native reference: building and running (release)…');
const example = nativeExample('baseline');
let native;
// the page runs the adaptive solver by default, as the CLI's sweeps do
const cli = cargo(['run', '-q', '--release', '-p', 'softswitch-cli', '--', 'simulate', 'presets/baseline.toml', '--json', '--solver', 'adaptive']);
const cliLit = cli.ok ? efficiencyLiteral(cli.stdout) : null;
if (cliLit) {
  native = { source: 'softswitch simulate presets/baseline.toml --json --solver adaptive (CLI)', literal: cliLit };
} else {
  const why = cli.ok ? 'no "efficiency" in its output' : (cli.stderr.split('\n').find((l) => l.trim()) || 'failed').trim();
  log(`CLI simulate unavailable (${why}); falling back to the native example`);
  native = { source: 'cargo run --release -p softswitch-web --example native_baseline', literal: example.literal };
}
log(`native efficiency source: ${native.source}: ${native.literal}`);
log(`native run time: ${example.json.ms_per_period.toFixed(2)} ms per period (${example.json.periods} periods, trace every ${TRACE_INTERVAL_S} s)`);

// ---------- server ----------
if (!existsSync(join(dist, 'index.html'))) throw new Error('dist/ not built: run crates/web/build.sh');
const { base, server } = await serve(dist);

const browser = await chromium.launch({
  executablePath: '/usr/bin/chromium',
  args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
    '--disable-background-networking', '--disable-component-update', '--disable-sync'],
});
const results = {};
try {
  const context = await browser.newContext({ viewport: { width: 1280, height: 1000 }, acceptDownloads: true });
  const page = await context.newPage();
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(String(e)));
  page.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });

  const settled = (n) => page.waitForFunction((n) => window.explorer && window.explorer.steady && window.explorer.timings.length >= n, n, { timeout: T });
  const timings = () => page.evaluate(() => window.explorer.timings.slice());
  const canvases = () => page.evaluate(() => ['plot-piston', 'plot-pressure', 'plot-spool', 'plot-areas'].map((id) => document.getElementById(id).toDataURL()))
    .then((urls) => urls.map((u) => createHash('sha256').update(u).digest('hex')));
  const text = (sel) => page.locator(sel).textContent();

  // Load on another preset, then pick the baseline with the preset picker.
  await page.goto(base + '#preset=design');
  await settled(1);
  const files = readdirSync(join(root, 'presets')).filter((f) => f.endsWith('.toml')).map((f) => f.replace(/\.toml$/, '')).sort();
  const options = await page.$$eval('#preset option', (os) => os.map((o) => o.value));
  check(JSON.stringify(options) === JSON.stringify(files), `the preset picker offers every presets/*.toml (${options.length})`);
  await page.selectOption('#preset', 'baseline');
  await settled(2);
  check((await page.evaluate(() => location.hash)).includes('preset=baseline'), 'preset picker writes the URL hash');
  const effBase = (await text('#ro-eff-precise')).replace(/^η = /, '');
  results.baseline_efficiency_page = effBase;
  results.baseline_efficiency_native = native.literal;
  check(effBase === String(Number(native.literal)) && Number(effBase) === Number(native.literal),
    `baseline efficiency in the page ${effBase} equals the native ${native.literal} (${native.source})`);
  check(example.literal === null || Number(example.literal) === Number(effBase), `native example agrees (${example.literal})`);
  check((await text('#ro-valid')) === 'valid' && (await page.getAttribute('#ro-valid', 'data-valid')) === 'true',
    `the baseline result shows the "valid" badge (${await text('#ro-valid')})`);
  check((await page.locator('#ro-warnings li').count()) === 0
    && !(await page.evaluate(() => document.getElementById('readouts').classList.contains('not-valid'))),
  'the baseline has no warnings and its readouts are not greyed');
  const verdictBase = await text('#ro-verdict');
  log(`baseline verdict: ${verdictBase}; readout ${await text('#ro-eff')}`);
  const hashesBase = await canvases();
  const drawsBase = await page.evaluate(() => window.explorer.draws);

  // Move the duty slider with the keyboard, one step at a time, waiting for each steady redraw.
  const slider = page.locator('#rng-duty');
  for (let i = 0; i < CHANGES; i++) {
    const n = (await timings()).length;
    await slider.focus();
    await page.keyboard.press('ArrowRight');
    await settled(n + 1);
  }
  const all = await timings();
  const moved = all.slice(-CHANGES);
  const effMoved = (await text('#ro-eff-precise')).replace(/^η = /, '');
  const dutyNow = await page.inputValue('#num-duty');
  check(Math.abs(Number(dutyNow) - 0.66) < 1e-9, `duty slider moved to ${dutyNow} (0.60 + ${CHANGES} steps)`);
  check((await page.evaluate(() => location.hash)).includes('duty=0.66'), 'duty is in the URL hash');
  check(effMoved !== effBase, `efficiency readout changed: ${effBase} -> ${effMoved}`);
  const hashesMoved = await canvases();
  check(hashesMoved.every((h, i) => h !== hashesBase[i]), 'all four plots redrew with different pixels');
  check((await page.evaluate(() => window.explorer.draws)) > drawsBase + CHANGES, 'plots redrawn for each change');

  results.slider_to_first_redraw_ms = moved.map((t) => t.first_ms);
  results.slider_to_steady_redraw_ms = moved.map((t) => t.steady_ms);
  results.wasm_ms_per_period = moved.map((t) => t.wasm_ms_per_period);
  results.periods = moved.map((t) => t.periods);
  const firstMed = median(results.slider_to_first_redraw_ms), steadyMed = median(results.slider_to_steady_redraw_ms);
  const wasmPer = median(results.wasm_ms_per_period);
  log(`slider -> first redraw (one period, preview): median ${firstMed.toFixed(1)} ms over ${CHANGES} changes [${results.slider_to_first_redraw_ms.map((v) => v.toFixed(0)).join(', ')}]`);
  log(`slider -> steady-state redraw (${median(results.periods)} periods): median ${steadyMed.toFixed(1)} ms [${results.slider_to_steady_redraw_ms.map((v) => v.toFixed(0)).join(', ')}]`);
  // The machine is shared: time native again right after the browser runs and use both.
  const after = nativeExample('baseline').json;
  const nativeAfter = after.ms_per_period;
  const nativePer = (example.json.ms_per_period + nativeAfter) / 2;
  log(`WASM ${wasmPer.toFixed(2)} ms per period (median of ${CHANGES} runs in Chromium) vs native ${nativePer.toFixed(2)} ms `
    + `(mean of ${example.json.ms_per_period.toFixed(2)} before and ${nativeAfter.toFixed(2)} after): ratio ${(wasmPer / nativePer).toFixed(2)}`);
  // Fastest against fastest: the least disturbed by other processes.
  const wasmMin = Math.min(...results.wasm_ms_per_period);
  const nativeMin = Math.min(example.json.ms_per_period_min ?? Infinity, after.ms_per_period_min ?? Infinity);
  log(`fastest WASM period ${wasmMin.toFixed(2)} ms vs fastest native ${nativeMin.toFixed(2)} ms: ratio ${(wasmMin / nativeMin).toFixed(2)}`);
  results.wasm_over_native = wasmPer / nativePer;
  results.wasm_over_native_fastest = wasmMin / nativeMin;
  results.native_ms_per_period = [example.json.ms_per_period, nativeAfter];

  // A change during a run cancels it: two changes in one task (so the first run cannot finish in
  // between, however loaded the machine) give one finished run, at the last value.
  {
    const n = (await timings()).length;
    await page.evaluate(() => {
      const r = document.getElementById('rng-duty');
      for (const v of ['0.65', '0.64']) { r.value = v; r.dispatchEvent(new Event('input', { bubbles: true })); }
    });
    await settled(n + 1);
    await page.waitForTimeout(300);
    const t = await timings();
    check(t.length === n + 1, `a stale run is cancelled (${t.length - n} run finished for 2 changes)`);
    check((await page.inputValue('#num-duty')) === '0.64', 'the last value wins');
  }

  // The TOML download reloads natively to the efficiency the page shows.
  {
    const effPage = (await text('#ro-eff-precise')).replace(/^η = /, '');
    const [dl] = await Promise.all([page.waitForEvent('download'), page.click('#dl-toml')]);
    const path = join(out, 'explorer-params.toml');
    await dl.saveAs(path);
    const back = nativeExample(path);
    check(Number(back.literal) === Number(effPage), `downloaded TOML reloads natively: ${back.literal} == page ${effPage}`);
    const [dc] = await Promise.all([page.waitForEvent('download'), page.click('#dl-csv')]);
    const csvPath = join(out, 'explorer-trace.csv');
    await dc.saveAs(csvPath);
    const lines = readFileSync(csvPath, 'utf8').trim().split('\n');
    // the circuit's columns: the soft switch has no passive chamber or relief valve
    const cols = await page.evaluate(() => window.explorer.last.report.columns.join(','));
    check(lines[0] === cols && lines.length > 1000 && !cols.includes('x_passive_m') && !cols.includes('q_relief_m3s') && cols.includes('x_piston_m'),
      `trace CSV: ${lines.length - 1} rows, the soft switch's ${lines[0].split(',').length} columns`);
  }

  // Invalid values: the core's message next to the control, plots kept.
  {
    const drawsBefore = await page.evaluate(() => window.explorer.draws);
    await page.fill('#num-duty', '1.5');
    await page.press('#num-duty', 'Tab');
    await page.waitForFunction(() => document.getElementById('err-duty').textContent.length > 0, null, { timeout: T });
    const msg = await text('#err-duty');
    check(/out of range/.test(msg) && /duty/.test(msg), `invalid duty shows the core's message: "${msg}"`);
    check((await page.getAttribute('#status', 'data-state')) === 'invalid', 'status says invalid');
    check((await page.evaluate(() => window.explorer.draws)) > drawsBefore, 'plots redrawn with a notice, not blanked');
    await page.screenshot({ path: join(out, 'explorer-invalid.png'), fullPage: false });
    await page.fill('#num-duty', '0.6');
    await page.press('#num-duty', 'Tab');
    // An invalid combination: each value in range, together inconsistent (time step vs period).
    await page.fill('#num-period_s', '0.00005');
    await page.press('#num-period_s', 'Tab');
    await page.waitForFunction(() => document.getElementById('err-period_s').textContent.length > 0, null, { timeout: T });
    check(/inconsistent|out of range/.test(await text('#err-period_s')), `invalid combination shows next to the period: "${await text('#err-period_s')}"`);
    const n = (await timings()).length;
    await page.fill('#num-period_s', '0.15');
    await page.press('#num-period_s', 'Tab');
    await settled(n + 1);
    check((await text('#err-period_s')) === '' && (await text('#err-duty')) === '', 'errors clear once the values are valid');
    const effAgain = (await text('#ro-eff-precise')).replace(/^η = /, '');
    check(effAgain === effBase, `back at the baseline values the efficiency is the baseline's again (${effAgain})`);
  }

  // A link reproduces the view.
  {
    const hash = await page.evaluate(() => location.hash);
    const p2 = await context.newPage();
    await p2.goto(base + hash);
    await p2.waitForFunction(() => window.explorer && window.explorer.steady && window.explorer.timings.length >= 1, null, { timeout: T });
    const e2 = (await p2.locator('#ro-eff-precise').textContent()).replace(/^η = /, '');
    check(e2 === (await text('#ro-eff-precise')).replace(/^η = /, ''), `opening the URL ${hash} reproduces the efficiency`);
    await p2.close();
  }

  // Every simulated circuit is offered, from the core's table; `dual` on the baseline runs to a
  // checked result (the CLI's efficiency and validity when the CLI is there) with the passive
  // piston plotted and its readout shown; the relief preset shows its relief valve's flow plot
  // and loss readout, and reproduces the native efficiency.
  {
    const p4 = await context.newPage();
    p4.on('pageerror', (e) => pageErrors.push(String(e)));
    p4.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
    const settled4 = (n) => p4.waitForFunction((n) => window.explorer && window.explorer.steady && window.explorer.timings.length >= n, n, { timeout: T });
    await p4.goto(base + '#preset=baseline');
    await settled4(1);
    const radios = await p4.$$eval('input[name=circuit]', (rs) => rs.map((r) => r.value));
    const expected = ['soft-switch', 'locked', 'none', 'passive', 'dual', 'check-valve', 'relief', 'twin', 'accumulator'];
    check(JSON.stringify(radios) === JSON.stringify(expected), `the circuit control offers every simulated circuit: ${radios.join(', ')}`);
    const labels = await p4.$$eval('#circuit-choices label', (ls) => ls.map((l) => l.textContent.trim()));
    check(labels.length === expected.length && labels[4].startsWith('PWM with passive + locking soft switch'), `circuit labels are the core's: "${labels[4]}"`);
    check(await p4.locator('#ro-passive-box').isHidden() && await p4.locator('#plot-relief').isHidden(), 'the soft switch shows no passive or relief readout or plot');
    await p4.check('input[name=circuit][value=dual]');
    await settled4(2);
    check((await p4.evaluate(() => location.hash)).includes('circuit=dual'), 'the circuit choice is in the URL hash');
    const rep4 = await p4.evaluate(() => window.explorer.last.report);
    const badge = await p4.locator('#ro-valid').textContent();
    const dv = await p4.getAttribute('#ro-valid', 'data-valid');
    check(rep4.circuit === 'dual' && rep4.validity !== null && ((badge === 'valid' && dv === 'true' && rep4.validity.valid) || (badge === 'NOT VALID' && dv === 'false' && !rep4.validity.valid)),
      `dual: a checked result with its badge "${badge}" (${rep4.validity && rep4.validity.warnings.map((w) => w.check).join(', ')})`);
    const verdict4 = await p4.locator('#ro-verdict').textContent();
    check(verdict4.length > 0 && verdict4 === rep4.verdict_text, `dual: the verdict is shown: "${verdict4}"`);
    check(await p4.locator('#ro-passive-box').isVisible() && /mm$/.test(await p4.locator('#ro-passive').textContent()) && rep4.report.max_passive_displacement_m >= 0,
      `dual: the passive piston readout shows ${await p4.locator('#ro-passive').textContent()} (${await p4.locator('#ro-passive-stop').textContent()})`);
    check(rep4.columns.includes('x_passive_m') && await p4.locator('#plot-relief').isHidden() && await p4.locator('#ro-relief-box').isHidden(),
      'dual: the passive piston is traced, no relief valve shown');
    const effDual = (await p4.locator('#ro-eff-precise').textContent()).replace(/^η = /, '');
    const cliDual = cargo(['run', '-q', '--release', '-p', 'softswitch-cli', '--', 'simulate', 'presets/baseline.toml', '--json',
      '--solver', 'adaptive', '--set', 'circuit=dual']);
    let dualRef = null;
    try { dualRef = JSON.parse(cliDual.stdout); } catch { /* the CLI is unavailable */ }
    if (dualRef && typeof dualRef.efficiency === 'number') {
      check(Number(effDual) === dualRef.efficiency && rep4.validity.valid === dualRef.valid,
        `dual: efficiency ${effDual} and validity ${rep4.validity.valid} equal the CLI's (${dualRef.efficiency}, ${dualRef.valid})`);
    } else log('CLI simulate unavailable: dual not compared with it');
    await p4.selectOption('#preset', 'relief');
    await settled4(3);
    const rep5 = await p4.evaluate(() => window.explorer.last.report);
    check(await p4.isChecked('input[name=circuit][value=relief]'), 'the relief preset checks the relief circuit');
    check(await p4.locator('#plot-relief').isVisible() && await p4.locator('#ro-relief-box').isVisible() && await p4.locator('#ro-passive-box').isHidden(),
      `relief: the relief flow plot and loss readout are shown (${await p4.locator('#ro-relief').textContent()}, ${await p4.locator('#ro-relief-frac').textContent()})`);
    check(rep5.columns.includes('q_relief_m3s') && rep5.report.ledger.relief_valve_j > 0, `relief: its valve passes flow (${rep5.report.ledger.relief_valve_j} J per period)`);
    const effRelief = (await p4.locator('#ro-eff-precise').textContent()).replace(/^η = /, '');
    const nativeRelief = nativeExample('relief');
    check(Number(effRelief) === Number(nativeRelief.literal), `relief: efficiency ${effRelief} equals the native ${nativeRelief.literal}`);
    await p4.screenshot({ path: join(out, 'explorer-relief.png'), fullPage: true });
    await p4.close();
  }

  // A result that fails a validity check: the components' rating (a key without a slider, set
  // in the URL) below the baseline's peak pressure. The run is the baseline's; the page shows it
  // NOT VALID, with the same warnings as the CLI, and greys the readouts.
  {
    const cliBad = cargo(['run', '-q', '--release', '-p', 'softswitch-cli', '--', 'simulate', 'presets/baseline.toml', '--json',
      '--solver', 'adaptive', '--set', 'pressure_rating_mpa=5']);
    let cliWarnings = null;
    try { cliWarnings = JSON.parse(cliBad.stdout).warnings; } catch { /* the CLI is unavailable: compare with the check name only */ }
    const p3 = await context.newPage();
    p3.on('pageerror', (e) => pageErrors.push(String(e)));
    p3.on('console', (m) => { if (m.type() === 'error') pageErrors.push(m.text()); });
    await p3.goto(base + '#preset=baseline&pressure_rating_mpa=5');
    await p3.waitForFunction(() => window.explorer && window.explorer.steady && window.explorer.timings.length >= 1, null, { timeout: T });
    const badge = await p3.locator('#ro-valid').textContent();
    check(badge === 'NOT VALID' && (await p3.getAttribute('#ro-valid', 'data-valid')) === 'false', `a rating of 5 MPa shows the "NOT VALID" badge (${badge})`);
    check(await p3.locator('#ro-valid').isVisible(), 'the badge is visible');
    const items = await p3.$$eval('#ro-warnings li', (ls) => ls.map((l) => ({ check: l.dataset.check, text: l.textContent })));
    check(items.length === 1 && items[0].check === 'pressure-rating' && items[0].text.includes('(limit 5000000)') && /rating/.test(items[0].text),
      `the warning is listed with its check, value, limit and text: ${JSON.stringify(items)}`);
    const shown = await p3.evaluate(() => window.explorer.last.report.validity.warnings);
    if (cliWarnings) {
      const same = (a, b) => a.length === b.length && a.every((w, i) => ['check', 'value', 'limit', 'text'].every((k) => w[k] === b[i][k]));
      check(cliBad.ok === false && same(shown, cliWarnings), `the page's warnings ${JSON.stringify(shown)} equal the CLI's (simulate exits non-zero: ${!cliBad.ok}): ${JSON.stringify(cliWarnings)}`);
    } else log('CLI simulate unavailable: warnings not compared with it');
    const greyed = await p3.evaluate(() => ({
      cls: document.getElementById('readouts').classList.contains('not-valid'),
      opacity: Number(getComputedStyle(document.getElementById('ro-eff')).opacity),
    }));
    check(greyed.cls && greyed.opacity < 1, `the readouts are greyed (opacity ${greyed.opacity})`);
    check((await p3.locator('#status').textContent()).startsWith('NOT VALID (failed checks: pressure-rating)'), 'the status line says NOT VALID');
    const effBad = (await p3.locator('#ro-eff-precise').textContent()).replace(/^η = /, '');
    check(effBad === effBase, `the figures are kept (efficiency ${effBad}, the baseline's: the rating does not change the run)`);
    await p3.screenshot({ path: join(out, 'explorer-not-valid.png'), fullPage: false });
    // with the same rating, the Fig 4.13 points that deliver flow are not valid either (the low
    // duties, with no flow, peak below 5 MPa): counted, and drawn apart
    await p3.click('#fig-run');
    await p3.waitForFunction(() => document.getElementById('fig-status').dataset.done === '1', null, { timeout: 1_200_000 });
    const figText = await p3.locator('#fig-status').textContent();
    const nBad = await p3.evaluate(() => window.explorer.fig.points.filter((p) => !p.error && !p.valid).length);
    check(nBad > 0 && nBad < 38 && figText.includes(`38 / 38 points, ${nBad} NOT VALID`), `Fig 4.13 counts its ${nBad} points that are not valid: "${figText}"`);
    await p3.close();
  }

  // The thesis Euler solver (exact thesis mode): close to the adaptive default, and its
  // slider-to-redraw times.
  if (await page.locator('#solver').isVisible()) {
    check(await page.isChecked('input[name=solver][value=adaptive]'), 'the adaptive solver is the default');
    const effAd = Number((await text('#ro-eff-precise')).replace(/^η = /, ''));
    let n = (await timings()).length;
    await page.check('input[name=solver][value=euler]');
    await settled(n + 1);
    check((await page.evaluate(() => location.hash)).includes('solver=euler'), 'solver choice is in the URL hash');
    const effEuler = Number((await text('#ro-eff-precise')).replace(/^η = /, ''));
    check(effAd !== effEuler && Math.abs(effAd - effEuler) < 0.01, `Euler efficiency ${effEuler} is within 1 point of the adaptive solver's ${effAd}`);
    for (let i = 0; i < 4; i++) {
      n = (await timings()).length;
      await slider.focus();
      await page.keyboard.press('ArrowRight');
      await settled(n + 1);
    }
    const eu = (await timings()).slice(-4);
    results.euler_slider_to_steady_redraw_ms = eu.map((t) => t.steady_ms);
    results.euler_slider_to_first_redraw_ms = eu.map((t) => t.first_ms);
    results.euler_wasm_ms_per_period = eu.map((t) => t.wasm_ms_per_period);
    log(`thesis Euler solver: slider -> first redraw median ${median(eu.map((t) => t.first_ms)).toFixed(1)} ms, -> steady-state redraw median ${median(eu.map((t) => t.steady_ms)).toFixed(1)} ms, WASM ${median(eu.map((t) => t.wasm_ms_per_period)).toFixed(2)} ms per period (${eu.length} changes)`);
    n = (await timings()).length;
    await page.check('input[name=solver][value=adaptive]');
    await settled(n + 1);
  } else {
    log('core has no solver choice: adaptive solver not tested');
  }

  // Fig 4.13 fills in progressively.
  {
    const t0 = Date.now();
    await page.click('#fig-run');
    await page.waitForFunction(() => Number(document.getElementById('fig-status').dataset.points) >= 2, null, { timeout: T });
    const early = Number(await page.getAttribute('#fig-status', 'data-points'));
    await page.waitForFunction(() => document.getElementById('fig-status').dataset.done === '1', null, { timeout: 1_200_000 });
    const total = Number(await page.getAttribute('#fig-status', 'data-points'));
    const failed = await page.evaluate(() => window.explorer.fig.points.filter((p) => p.error).length);
    check(early < total, `Fig 4.13 filled in progressively (${early} points seen before all ${total})`);
    check(total === 38 && failed === 0, `Fig 4.13: ${total} points, ${failed} failed, in ${((Date.now() - t0) / 1000).toFixed(1)} s`);
    results.fig413_s = (Date.now() - t0) / 1000;
  }
  await page.screenshot({ path: join(out, 'explorer.png'), fullPage: true });
  const phone = await browser.newContext({ viewport: { width: 390, height: 844 }, deviceScaleFactor: 2 });
  const pp = await phone.newPage();
  await pp.goto(base + '#preset=baseline');
  await pp.waitForFunction(() => window.explorer && window.explorer.steady && window.explorer.timings.length >= 1, null, { timeout: T });
  await pp.screenshot({ path: join(out, 'explorer-phone.png'), fullPage: true });
  log(`screenshots: ${join(out, 'explorer.png')}, explorer-phone.png, explorer-invalid.png, explorer-not-valid.png`);
  check(pageErrors.length === 0, `no page errors${pageErrors.length ? ': ' + pageErrors.join(' | ') : ''}`);
} finally {
  await browser.close();
  server.kill();
}
writeFileSync(join(out, 'e2e-results.json'), JSON.stringify(results, null, 2) + '\n');
if (failures) { console.error(`e2e: ${failures} check(s) failed`); process.exit(1); }
log('all checks passed');
