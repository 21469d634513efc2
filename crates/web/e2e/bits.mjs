// Every embedded preset's report figures from the wasm32 build (crates/web/dist, as build.sh
// makes it), run under Node with the thesis Euler and the adaptive solver: printed as JSON for
// crates/web/test.sh, which compares them with the native CLI's, bit for bit.
import { readFileSync } from 'node:fs';
import { initSync, presets, summary } from '../dist/pkg/softswitch_web.js';

initSync({ module: readFileSync(new URL('../dist/pkg/softswitch_web_bg.wasm', import.meta.url)) });
const FIELDS = ['efficiency', 'flow_duty', 'energy_pump_j', 'energy_load_j', 'peak_switch_pressure_pa',
  'periods_simulated'];
const out = {};
for (const { stem } of JSON.parse(presets())) {
  for (const solver of ['euler', 'adaptive']) {
    const r = JSON.parse(summary(stem, JSON.stringify({ solver }))).report;
    out[`${stem} ${solver}`] = Object.fromEntries(FIELDS.map((f) => [f, r[f]]));
  }
}
console.log(JSON.stringify(out));
