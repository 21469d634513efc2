// Serve a built site (crates/web/dist) on a free 127.0.0.1 port with Python's static server, for
// the scripts that drive it in headless Chromium (explorer.test.mjs, tiering.mjs).
import { spawn } from 'node:child_process';
import { createServer } from 'node:net';

/** Start serving `dist`; resolves to `{ base, server }` once it answers (`server.kill()` stops it). */
export async function serve(dist) {
  const port = await new Promise((res) => { const s = createServer(); s.listen(0, '127.0.0.1', () => { const p = s.address().port; s.close(() => res(p)); }); });
  const server = spawn('/usr/bin/python3', ['-m', 'http.server', String(port), '--bind', '127.0.0.1', '-d', dist], { stdio: 'ignore' });
  const base = `http://127.0.0.1:${port}/`;
  for (let i = 0; ; i++) {
    try { const r = await fetch(base); if (r.ok) break; } catch { /* not up yet */ }
    if (i > 100) { server.kill(); throw new Error('static server did not start'); }
    await new Promise((r) => setTimeout(r, 100));
  }
  return { base, server };
}
