// Minimal canvas line plots: axes with "nice" ticks, labels with units, legend, vertical markers.

/** Nice tick values covering [lo, hi], about `n` of them. */
export function ticks(lo, hi, n = 5) {
  if (!(hi > lo)) { hi = lo + 1; }
  const raw = (hi - lo) / n;
  const mag = Math.pow(10, Math.floor(Math.log10(raw)));
  const step = [1, 2, 2.5, 5, 10].map((m) => m * mag).find((s) => s >= raw) || 10 * mag;
  const out = [];
  for (let v = Math.ceil(lo / step - 1e-9) * step; v <= hi + step * 1e-9; v += step) {
    out.push(Math.abs(v) < step * 1e-9 ? 0 : v);
  }
  return { values: out, step };
}

function fmt(v, step) {
  const d = Math.max(0, -Math.floor(Math.log10(step) + 1e-9));
  return v.toFixed(Math.min(d, 6));
}

function extent(series, key, fixed) {
  if (fixed) return fixed.slice();
  let lo = Infinity, hi = -Infinity;
  for (const s of series) {
    const a = s[key];
    for (let i = 0; i < a.length; i++) {
      const v = a[i];
      if (Number.isFinite(v)) { if (v < lo) lo = v; if (v > hi) hi = v; }
    }
  }
  if (!Number.isFinite(lo)) return [0, 1];
  if (hi - lo < 1e-12 * Math.max(1, Math.abs(hi))) { const m = Math.abs(hi) * 0.05 || 1; lo -= m; hi += m; }
  return [lo, hi];
}

/**
 * Draw a plot. spec: { title, xlabel, ylabel, series: [{x, y, color, label, dash, points}],
 * markers: [{x, label, color}], hlines: [{y, label, color}], xrange, yrange, message }.
 */
export function drawPlot(canvas, spec) {
  const dpr = window.devicePixelRatio || 1;
  const w = canvas.clientWidth || 600, h = canvas.clientHeight || 230;
  if (canvas.width !== Math.round(w * dpr) || canvas.height !== Math.round(h * dpr)) {
    canvas.width = Math.round(w * dpr); canvas.height = Math.round(h * dpr);
  }
  const g = canvas.getContext('2d');
  g.setTransform(dpr, 0, 0, dpr, 0, 0);
  g.clearRect(0, 0, w, h);
  g.font = '12px system-ui, sans-serif';
  const m = { l: 58, r: 12, t: 22, b: 38 };
  const series = spec.series || [];
  // Legend beside the title when it fits, else wrapped on rows under it.
  g.font = '12px system-ui, sans-serif';
  const items = series.filter((s) => s.label).map((s) => ({ s, w: g.measureText(s.label).width + 24 }));
  g.font = '600 13px system-ui, sans-serif';
  const titleW = g.measureText(spec.title || '').width;
  const avail = w - m.l - m.r;
  const beside = titleW + items.reduce((a, it) => a + it.w, 0) + 16 <= avail;
  const rows = [];
  if (!beside) {
    let row = [], used = 0;
    for (const it of items) {
      if (row.length && used + it.w > avail) { rows.push(row); row = []; used = 0; }
      row.push(it); used += it.w;
    }
    if (row.length) rows.push(row);
  }
  m.t += 16 * rows.length;
  g.font = '12px system-ui, sans-serif';
  const pw = w - m.l - m.r, ph = h - m.t - m.b;
  const [x0, x1] = extent(series, 'x', spec.xrange);
  let [y0, y1] = extent(series.concat((spec.hlines || []).map((l) => ({ y: [l.y] }))), 'y', spec.yrange);
  if (!spec.yrange) { const pad = (y1 - y0) * 0.06; y0 -= pad; y1 += pad; }
  const X = (v) => m.l + ((v - x0) / (x1 - x0)) * pw;
  const Y = (v) => m.t + ph - ((v - y0) / (y1 - y0)) * ph;
  // grid and ticks
  g.strokeStyle = '#e6e9ef'; g.fillStyle = '#5b6475'; g.lineWidth = 1;
  const xt = ticks(x0, x1, Math.max(3, Math.floor(pw / 70)));
  g.textAlign = 'center'; g.textBaseline = 'top';
  for (const v of xt.values) { const px = X(v); g.beginPath(); g.moveTo(px, m.t); g.lineTo(px, m.t + ph); g.stroke(); g.fillText(fmt(v, xt.step), px, m.t + ph + 4); }
  const yt = ticks(y0, y1, Math.max(3, Math.floor(ph / 40)));
  g.textAlign = 'right'; g.textBaseline = 'middle';
  for (const v of yt.values) { const py = Y(v); g.beginPath(); g.moveTo(m.l, py); g.lineTo(m.l + pw, py); g.stroke(); g.fillText(fmt(v, yt.step), m.l - 4, py); }
  g.strokeStyle = '#8a93a3'; g.strokeRect(m.l, m.t, pw, ph);
  // labels
  g.fillStyle = '#1d2330'; g.textAlign = 'center'; g.textBaseline = 'bottom';
  g.fillText(spec.xlabel || '', m.l + pw / 2, h - 2);
  g.save(); g.translate(13, m.t + ph / 2); g.rotate(-Math.PI / 2); g.textBaseline = 'middle'; g.fillText(spec.ylabel || '', 0, 0); g.restore();
  g.font = '600 13px system-ui, sans-serif'; g.textAlign = 'left'; g.textBaseline = 'top';
  g.fillText(spec.title || '', m.l, 3);
  g.font = '11px system-ui, sans-serif';
  g.save(); g.beginPath(); g.rect(m.l, m.t, pw, ph); g.clip();
  for (const l of spec.hlines || []) {
    g.strokeStyle = l.color || '#999'; g.setLineDash([5, 4]); g.beginPath(); g.moveTo(m.l, Y(l.y)); g.lineTo(m.l + pw, Y(l.y)); g.stroke();
    g.setLineDash([]); g.fillStyle = l.color || '#999'; g.textAlign = 'right'; g.textBaseline = 'bottom'; g.fillText(l.label || '', m.l + pw - 3, Y(l.y) - 1);
  }
  let lastPx = -Infinity, level = 0;
  const markers = (spec.markers || []).filter((mk) => Number.isFinite(mk.x)).sort((a, b) => a.x - b.x);
  for (const mk of markers) {
    const px = X(mk.x);
    level = px - lastPx < 34 ? level + 1 : 0; // stagger labels of close markers
    lastPx = px;
    g.strokeStyle = mk.color || '#b5651d'; g.setLineDash([2, 3]); g.beginPath(); g.moveTo(px, m.t); g.lineTo(px, m.t + ph); g.stroke(); g.setLineDash([]);
    g.fillStyle = mk.color || '#b5651d'; g.textAlign = 'left'; g.textBaseline = 'top'; g.fillText(mk.label, px + 2, m.t + 2 + 12 * (level % 4));
  }
  for (const s of series) {
    g.strokeStyle = s.color; g.fillStyle = s.color; g.lineWidth = s.width || 1.6; g.setLineDash(s.dash || []);
    if (s.line !== false) {
      g.beginPath();
      let pen = false;
      for (let i = 0; i < s.x.length; i++) {
        const yv = s.y[i];
        if (!Number.isFinite(yv)) { pen = false; continue; }
        const px = X(s.x[i]), py = Y(yv);
        if (pen) g.lineTo(px, py); else { g.moveTo(px, py); pen = true; }
      }
      g.stroke();
    }
    g.setLineDash([]);
    if (s.points) {
      for (let i = 0; i < s.x.length; i++) {
        if (!Number.isFinite(s.y[i])) continue;
        g.beginPath(); g.arc(X(s.x[i]), Y(s.y[i]), s.radius || 3, 0, 2 * Math.PI);
        if (s.hollow && s.hollow[i]) { g.fillStyle = '#fff'; g.fill(); g.lineWidth = 1.5; g.stroke(); g.fillStyle = s.color; } else g.fill();
      }
    }
  }
  g.restore();
  // legend
  g.font = '12px system-ui, sans-serif'; g.textBaseline = 'top';
  const swatch = (it, x, y) => { g.fillStyle = it.s.color; g.fillRect(x, y + 6, 12, 3); g.textAlign = 'left'; g.fillText(it.s.label, x + 16, y); };
  if (beside) {
    let x = m.l + pw - items.reduce((a, it) => a + it.w, 0) + 8;
    for (const it of items) { swatch(it, x, 4); x += it.w; }
  } else {
    rows.forEach((row, i) => { let x = m.l; for (const it of row) { swatch(it, x, 21 + 16 * i); x += it.w; } });
  }
  if (spec.message) {
    g.fillStyle = 'rgba(255,255,255,0.75)'; g.fillRect(m.l + 1, m.t + ph / 2 - 14, pw - 2, 28);
    g.fillStyle = '#b00020'; g.textAlign = 'center'; g.textBaseline = 'middle'; g.font = '600 12px system-ui, sans-serif';
    g.fillText(spec.message, m.l + pw / 2, m.t + ph / 2);
  }
}
