// Simulation worker: runs the core (WASM) off the main thread. One job at a time; the page
// cancels a stale job by terminating this worker and starting a fresh one.
//
// Messages in:  {type: 'init', module}                       compiled WebAssembly.Module
//               {type: 'run', gen, preset, overrides, interval}
//               {type: 'fig', gen, preset, overrides, duties, circuits}
// Messages out: {type: 'ready'}
//               {type: 'period', gen, period, report, trace, ms}   after each simulated period
//               {type: 'done', gen, report, trace, ms}             cyclic steady state (or cap)
//               {type: 'point', gen, circuit, duty, report, ms}    one Fig 4.13 point
//               {type: 'figdone', gen}
//               {type: 'error', gen, message}
import init, { run, summary } from './pkg/softswitch_web.js';

let ready = null;

self.onmessage = async (ev) => {
  const msg = ev.data;
  if (msg.type === 'init') {
    ready = init({ module_or_path: msg.module }).then(() => self.postMessage({ type: 'ready' }));
    return;
  }
  await ready;
  const gen = msg.gen;
  if (msg.type === 'run') {
    const t0 = performance.now();
    try {
      const res = run(msg.preset, JSON.stringify(msg.overrides), msg.interval, (period, report, trace) => {
        self.postMessage({ type: 'period', gen, period, report, trace, ms: performance.now() - t0 }, [trace.buffer]);
      });
      const ms = performance.now() - t0;
      const report = res.report;
      const trace = res.trace;
      res.free();
      self.postMessage({ type: 'done', gen, report, trace, ms }, [trace.buffer]);
    } catch (e) {
      self.postMessage({ type: 'error', gen, message: String(e && e.message ? e.message : e) });
    }
  } else if (msg.type === 'fig') {
    for (const duty of msg.duties) {
      for (const circuit of msg.circuits) {
        const t0 = performance.now();
        try {
          const o = Object.assign({}, msg.overrides, { duty, circuit });
          const report = summary(msg.preset, JSON.stringify(o));
          self.postMessage({ type: 'point', gen, circuit, duty, report, ms: performance.now() - t0 });
        } catch (e) {
          self.postMessage({ type: 'point', gen, circuit, duty, error: String(e && e.message ? e.message : e) });
        }
      }
    }
    self.postMessage({ type: 'figdone', gen });
  }
};
