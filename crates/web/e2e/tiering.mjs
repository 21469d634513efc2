// Where the explorer's time per period goes (docs/profile.md, issue 12's browser target): the
// baseline with the adaptive solver run 12 times in a row, ms per period run by run, in Node,
// in a Chromium worker (`summary`, then `run` with the explorer's trace interval and one
// postMessage per period, as the page's worker does) and on the Chromium main thread after it,
// next to the native CLI. A diagnostic, not a test:
//   crates/web/build.sh && cargo build --release -p softswitch-cli && node crates/web/e2e/tiering.mjs
import { readFileSync, existsSync } from 'node:fs';
import { spawnSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { dirname, join } from 'node:path';
import { chromium } from 'playwright-core';
import { serve } from './serve.mjs';
import { initSync, summary } from '../dist/pkg/softswitch_web.js';

const here = dirname(fileURLToPath(import.meta.url));
const dist = join(here, '..', 'dist');
const root = join(here, '..', '..', '..');
const RUNS = 12;
const TRACE_INTERVAL_S = 1e-4; // the explorer's (www/app.js)
const overrides = JSON.stringify({ solver: 'adaptive' });

// Node (V8 too, the same tiering)
initSync({ module: readFileSync(join(dist, 'pkg', 'softswitch_web_bg.wasm')) });
const node = [];
for (let i = 0; i < RUNS; i++) {
  const t0 = performance.now();
  const r = JSON.parse(summary('baseline', overrides)).report;
  node.push((performance.now() - t0) / r.periods_simulated);
}

// native
const bin = join(process.env.CARGO_TARGET_DIR || join(root, 'target'), 'release', 'softswitch');
const native = [];
if (existsSync(bin)) {
  for (let i = 0; i < 5; i++) {
    const r = spawnSync(bin, ['simulate', join(root, 'presets', 'baseline.toml'), '--solver', 'adaptive', '--json'], { encoding: 'utf8' });
    const d = JSON.parse(r.stdout);
    native.push((1000 * d.wall_time_s) / d.periods_simulated);
  }
}

// Chromium
const { base, server } = await serve(dist);
const browser = await chromium.launch({ executablePath: '/usr/bin/chromium', args: ['--headless', '--no-sandbox', '--disable-gpu'] });
let page;
try {
  page = await (await browser.newContext()).newPage();
  await page.goto(base + 'style.css');
  const inBrowser = await page.evaluate(async ({ RUNS, TRACE_INTERVAL_S, overrides }) => {
    const pkg = new URL('/pkg/softswitch_web.js', location.href).href;
    const module = await WebAssembly.compileStreaming(fetch('/pkg/softswitch_web_bg.wasm'));
    const code = `import init, { summary, run } from '${pkg}';
      self.onmessage = async (ev) => {
        await init({ module_or_path: ev.data.module });
        const s = [], t = [];
        for (let i = 0; i < ${RUNS}; i++) {
          const t0 = performance.now();
          const r = JSON.parse(summary('baseline', '${overrides}')).report;
          s.push((performance.now() - t0) / r.periods_simulated);
        }
        for (let i = 0; i < ${RUNS}; i++) {
          const t0 = performance.now();
          let n = 0;
          const res = run('baseline', '${overrides}', ${TRACE_INTERVAL_S}, (p, rep, trace) => { n = p + 1; self.postMessage({ rep, trace }, [trace.buffer]); });
          res.free();
          t.push((performance.now() - t0) / n);
        }
        self.postMessage({ done: true, s, t });
      };`;
    const w = new Worker(URL.createObjectURL(new Blob([code], { type: 'text/javascript' })), { type: 'module' });
    const worker = await new Promise((res) => { w.onmessage = (e) => { if (e.data.done) res(e.data); }; w.postMessage({ module }); });
    const m = await import(pkg);
    await m.default({ module_or_path: module });
    const main = [];
    for (let i = 0; i < RUNS; i++) {
      const t0 = performance.now();
      const r = JSON.parse(m.summary('baseline', overrides)).report;
      main.push((performance.now() - t0) / r.periods_simulated);
    }
    return { worker_summary: worker.s, worker_run_trace: worker.t, main_after_worker: main };
  }, { RUNS, TRACE_INTERVAL_S, overrides });
  const fmt = (a) => a.map((v) => v.toFixed(1)).join(' ');
  const med = (a) => { const s = a.slice().sort((x, y) => x - y); const n = s.length; return n % 2 ? s[(n - 1) / 2] : (s[n / 2 - 1] + s[n / 2]) / 2; };
  console.log(`ms per baseline period (adaptive), run by run; median of the last ${RUNS / 2} in brackets`);
  const line = (name, a) => console.log(`${name.padEnd(38)} ${fmt(a)}  [${med(a.slice(RUNS / 2)).toFixed(2)}]`);
  if (native.length) console.log(`${'native CLI (5 runs)'.padEnd(38)} ${fmt(native)}  [${med(native).toFixed(2)}]`);
  line('Node, summary', node);
  line('Chromium worker, summary', inBrowser.worker_summary);
  line('Chromium worker, run + trace + post', inBrowser.worker_run_trace);
  line('Chromium main thread, after the worker', inBrowser.main_after_worker);
} finally {
  await browser.close();
  server.kill();
}
