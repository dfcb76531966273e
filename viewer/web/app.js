// fovea live viewer: decodes the server's binary snapshots (docs/viewer.md) and draws them.
// Plain JavaScript and canvas; everything is served by fovea itself (no network access).
'use strict';

const $ = (id) => document.getElementById(id);
const viewer = (window.foveaViewer = { snapshots: 0, last: null, acks: [], connected: false });

// ---- decoding ------------------------------------------------------------------------------
function decodeSnapshot(buffer) {
  const dv = new DataView(buffer);
  const magic = String.fromCharCode(dv.getUint8(0), dv.getUint8(1), dv.getUint8(2), dv.getUint8(3));
  if (magic !== 'FOVS') throw new Error('not a fovea snapshot');
  const version = dv.getUint16(4, true);
  if (version !== 1) throw new Error('snapshot format version ' + version);
  const count = dv.getUint16(6, true);
  if (dv.getUint32(8, true) !== buffer.byteLength) throw new Error('length mismatch');
  const sections = {};
  let at = 12;
  for (let i = 0; i < count; ++i) {
    const tag = String.fromCharCode(dv.getUint8(at), dv.getUint8(at + 1), dv.getUint8(at + 2), dv.getUint8(at + 3));
    const type = dv.getUint8(at + 4);
    const width = dv.getUint32(at + 8, true);
    const height = dv.getUint32(at + 12, true);
    const bytes = dv.getUint32(at + 16, true);
    at += 20;
    let data;
    if (type === 3) data = new Float32Array(buffer, at, width);
    else data = new Uint8Array(buffer, at, bytes);
    sections[tag] = { type, width, height, data };
    at += Math.ceil(bytes / 4) * 4;
  }
  const meta = JSON.parse(new TextDecoder().decode(sections.META.data));
  return { meta, sections };
}

// ---- drawing helpers -----------------------------------------------------------------------
const scratch = document.createElement('canvas');

/// Draws an 8-bit plane through a lookup table (fn(level) -> [r, g, b]) scaled into rect.
function drawPlane(ctx, plane, colour, x, y, w, h) {
  scratch.width = plane.width;
  scratch.height = plane.height;
  const sctx = scratch.getContext('2d');
  const img = sctx.createImageData(plane.width, plane.height);
  const src = plane.data;
  const dst = img.data;
  for (let i = 0, j = 0; i < src.length; ++i, j += 4) {
    const c = colour(src[i]);
    dst[j] = c[0]; dst[j + 1] = c[1]; dst[j + 2] = c[2]; dst[j + 3] = 255;
  }
  sctx.putImageData(img, 0, 0);
  ctx.imageSmoothingEnabled = false;
  ctx.drawImage(scratch, x, y, w, h);
}

function lutTable(lut) {
  const table = [];
  for (let i = 0; i < 256; ++i) table.push([lut[3 * i], lut[3 * i + 1], lut[3 * i + 2]]);
  return table;
}
function lutColour(lut) {
  const table = lutTable(lut);
  return (v) => table[v];
}
const black = [0, 0, 0];
function rangeColour(lut) {
  // range level 0 = no return (black); 1..255 = 1 + 254 * range / scale; near = warm.
  const table = lutTable(lut);
  const levels = [black];
  for (let v = 1; v < 256; ++v) levels.push(table[Math.round(255 - (255 * (v - 1)) / 254)]);
  return (v) => levels[v];
}
const greys = [];
for (let i = 0; i < 256; ++i) greys.push([i, i, i]);
const greyColour = (v) => greys[v];

/// Outline of the moving-object region (truth == 255) in green, at the drawn scale.
function drawTruthOutline(ctx, truth, x, y, w, h) {
  const W = truth.width, H = truth.height, t = truth.data;
  const sx = w / W, sy = h / H;
  ctx.fillStyle = '#00ff00';
  const inside = (r, c) => r >= 0 && r < H && c >= 0 && c < W && t[r * W + c] === 255;
  for (let r = 0; r < H; ++r) {
    for (let c = 0; c < W; ++c) {
      if (!inside(r, c)) continue;
      if (!inside(r - 1, c)) ctx.fillRect(x + c * sx, y + r * sy, sx, 1.5);
      if (!inside(r + 1, c)) ctx.fillRect(x + c * sx, y + (r + 1) * sy - 1.5, sx, 1.5);
      if (!inside(r, c - 1)) ctx.fillRect(x + c * sx, y + r * sy, 1.5, sy);
      if (!inside(r, c + 1)) ctx.fillRect(x + (c + 1) * sx - 1.5, y + r * sy, 1.5, sy);
    }
  }
}

function clear(ctx) {
  ctx.fillStyle = '#000';
  ctx.fillRect(0, 0, ctx.canvas.width, ctx.canvas.height);
}

function label(ctx, text, x, y, colour) {
  ctx.fillStyle = colour || '#ccc';
  ctx.font = '12px sans-serif';
  ctx.fillText(text, x, y);
}

const deg = (rad) => (rad * 180) / Math.PI;

/// The vertical field, radians: el_center +- fov_v / 2 (an off-centre mount's field is not
/// centred on 0). Every elevation in a snapshot is absolute.
function fieldBand(meta) {
  return { top: meta.el_center_rad + meta.fov_v_rad / 2, bottom: meta.el_center_rad - meta.fov_v_rad / 2 };
}

/// Axes box for plots: returns mappers for data -> pixels.
function axes(ctx, box, xr, yr, opts) {
  const { x, y, w, h } = box;
  const log = opts && opts.log;
  const fy = log
    ? (v) => y + h - ((Math.log10(Math.max(v, yr[0])) - Math.log10(yr[0])) / (Math.log10(yr[1]) - Math.log10(yr[0]))) * h
    : (v) => y + h - ((v - yr[0]) / (yr[1] - yr[0])) * h;
  const fx = (v) => x + ((v - xr[0]) / (xr[1] - xr[0] || 1)) * w;
  ctx.strokeStyle = '#555';
  ctx.lineWidth = 1;
  ctx.strokeRect(x, y, w, h);
  const ticks = log ? [0.01, 0.1, 1, 10, 100].filter((v) => v >= yr[0] && v <= yr[1]) : niceTicks(yr[0], yr[1]);
  for (const t of ticks) {
    const py = fy(t);
    ctx.strokeStyle = '#333';
    ctx.beginPath(); ctx.moveTo(x, py); ctx.lineTo(x + w, py); ctx.stroke();
    label(ctx, String(t), 2, py + 4, '#999');
  }
  return { fx, fy };
}
function niceTicks(lo, hi) {
  const span = hi - lo, step = Math.pow(10, Math.floor(Math.log10(span / 4)));
  const s = span / step > 20 ? step * 5 : span / step > 8 ? step * 2 : step;
  const out = [];
  for (let v = Math.ceil(lo / s) * s; v <= hi + 1e-9; v += s) out.push(+v.toFixed(6));
  return out;
}
function polyline(ctx, xs, ys, fx, fy, colour, dash) {
  ctx.strokeStyle = colour;
  ctx.lineWidth = 1.5;
  ctx.setLineDash(dash || []);
  ctx.beginPath();
  let pen = false;
  for (let i = 0; i < xs.length; ++i) {
    if (!Number.isFinite(ys[i])) { pen = false; continue; }
    const px = fx(xs[i]), py = fy(ys[i]);
    if (pen) ctx.lineTo(px, py); else ctx.moveTo(px, py);
    pen = true;
  }
  ctx.stroke();
  ctx.setLineDash([]);
}
function dots(ctx, xs, ys, fx, fy, colour, r) {
  ctx.fillStyle = colour;
  for (let i = 0; i < xs.length; ++i) {
    if (!Number.isFinite(ys[i])) continue;
    ctx.beginPath(); ctx.arc(fx(xs[i]), fy(ys[i]), r || 2, 0, 2 * Math.PI); ctx.fill();
  }
}

// ---- panels --------------------------------------------------------------------------------
function drawFrame(prefix, frameMeta, s, rangeCanvas, intCanvas, lut) {
  const rc = rangeCanvas.getContext('2d'), ic = intCanvas.getContext('2d');
  clear(rc); clear(ic);
  const range = s[prefix + 'RNG'], inten = s[prefix + 'INT'], truth = s[prefix + 'TRU'];
  const W = rc.canvas.width, H = rc.canvas.height;
  if (range) drawPlane(rc, range, rangeColour(lut), 0, 0, W, H);
  if (truth) drawTruthOutline(rc, truth, 0, 0, W, H);
  if (inten) drawPlane(ic, inten, greyColour, 0, 0, W, H);
  if (truth) drawTruthOutline(ic, truth, 0, 0, W, H);
}

function drawSaliency(meta, s) {
  const ctx = $('c-sal').getContext('2d');
  clear(ctx);
  const sal = s.SALI;
  if (!sal) return;
  const W = 900, H = ctx.canvas.height, field = fieldBand(meta);
  drawPlane(ctx, sal, lutColour(s.LSAL.data), 0, 0, W, H);
  if (s.UTRU) drawTruthOutline(ctx, s.UTRU, 0, 0, W, H);
  // The map spans the field, its top row at the field's top.
  const elY = (el) => ((field.top - el) / meta.fov_v_rad) * H;
  for (const [top, bottom] of meta.regions) {
    ctx.fillStyle = 'rgba(0,255,255,0.12)';
    ctx.fillRect(0, elY(top), W, elY(bottom) - elY(top));
    ctx.strokeStyle = '#00ffff';
    ctx.lineWidth = 2;
    ctx.beginPath();
    ctx.moveTo(0, elY(top)); ctx.lineTo(W, elY(top));
    ctx.moveTo(0, elY(bottom)); ctx.lineTo(W, elY(bottom));
    ctx.stroke();
  }
  // Density profile beside the map, one value per map row (rows at UELV).
  const x0 = W + 6, pw = ctx.canvas.width - x0 - 4;
  ctx.fillStyle = '#111';
  ctx.fillRect(x0, 0, pw, H);
  const rows = s.UELV ? s.UELV.data : null;
  const dens = s.DENS ? s.DENS.data : null, score = s.RSCR ? s.RSCR.data : null;
  if (rows && dens && dens.length === rows.length) {
    const maxD = Math.max(1e-9, ...dens);
    const ys = Array.from(rows, elY);
    ctx.strokeStyle = '#888';
    if (score && score.length === rows.length) {
      ctx.beginPath();
      for (let i = 0; i < rows.length; ++i) {
        const px = x0 + score[i] * pw;
        if (i) ctx.lineTo(px, ys[i]); else ctx.moveTo(px, ys[i]);
      }
      ctx.stroke();
    }
    ctx.strokeStyle = '#ffff00';
    ctx.lineWidth = 2;
    ctx.beginPath();
    for (let i = 0; i < rows.length; ++i) {
      const px = x0 + (dens[i] / maxD) * pw;
      if (i) ctx.lineTo(px, ys[i]); else ctx.moveTo(px, ys[i]);
    }
    ctx.stroke();
    label(ctx, maxD.toFixed(1) + '/deg', x0 + 2, 12, '#ffff00');
  }
  // The field's elevations at the strip's top and bottom.
  label(ctx, deg(field.top).toFixed(1) + '\u00b0', x0 + 2, 26, '#999');
  label(ctx, deg(field.bottom).toFixed(1) + '\u00b0', x0 + 2, H - 4, '#999');
}

function drawPlans(meta, s) {
  const ctx = $('c-plan').getContext('2d');
  clear(ctx);
  const T = meta.frame_period_s * 1000, field = fieldBand(meta);
  const box = { x: 34, y: 8, w: ctx.canvas.width - 42, h: ctx.canvas.height - 28 };
  const { fx, fy } = axes(ctx, box, [0, T], [deg(field.bottom), deg(field.top)]);
  label(ctx, 'ms', box.x + box.w - 16, ctx.canvas.height - 6, '#999');
  label(ctx, '0', box.x, ctx.canvas.height - 6, '#999');
  label(ctx, T.toFixed(0), box.x + box.w - 40, ctx.canvas.height - 6, '#999');
  const lp = meta.line_period_s * 1000;
  const plot = (tag, colour, r) => {
    if (!s[tag]) return;
    const el = Array.from(s[tag].data, deg);
    const ts = el.map((_, i) => (i + 0.5) * lp);
    polyline(ctx, ts, el, fx, fy, colour);
    dots(ctx, ts, el, fx, fy, colour, r);
  };
  plot('UELV', '#888', 1.5);
  plot('PELV', '#00ffff', 3);
  plot('ZELV', '#ffff00', 1.5);
}

function drawIncrease(meta, s) {
  const ctx = $('c-inc').getContext('2d');
  clear(ctx);
  const f = s.HFRM ? Array.from(s.HFRM.data) : [];
  if (!f.length) return;
  const ach = Array.from(s.HACH.data), max = Array.from(s.HMAX.data);
  const top = Math.max(2, ...max.filter(Number.isFinite), ...ach.filter(Number.isFinite)) * 1.1;
  const box = { x: 30, y: 8, w: ctx.canvas.width - 38, h: ctx.canvas.height - 26 };
  const { fx, fy } = axes(ctx, box, [f[0], f[f.length - 1]], [0, top]);
  const keep = (ys) => f.map((x, i) => [x, ys[i]]).filter((p) => Number.isFinite(p[1]));
  const mx = keep(max), ac = keep(ach);
  polyline(ctx, mx.map((p) => p[0]), mx.map((p) => p[1]), fx, fy, '#ff5050');
  polyline(ctx, ac.map((p) => p[0]), ac.map((p) => p[1]), fx, fy, '#50ff80');
  dots(ctx, ac.map((p) => p[0]), ac.map((p) => p[1]), fx, fy, '#50ff80', 2);
  label(ctx, 'frame ' + f[0], box.x, ctx.canvas.height - 4, '#999');
  label(ctx, String(f[f.length - 1]), box.x + box.w - 30, ctx.canvas.height - 4, '#999');
}

const stageColours = { scan: '#888888', receiver: '#50a0ff', attention: '#ff9040', planner: '#d070ff' };
function drawTimes(meta, s) {
  const ctx = $('c-times').getContext('2d');
  clear(ctx);
  const f = s.HFRM ? Array.from(s.HFRM.data) : [];
  if (!f.length) return;
  const box = { x: 36, y: 8, w: ctx.canvas.width - 44, h: ctx.canvas.height - 26 };
  const { fx, fy } = axes(ctx, box, [f[0], f[f.length - 1]], [0.01, 100], { log: true });
  const series = { scan: s.HSCN, receiver: s.HREC, attention: s.HATT, planner: s.HPLN };
  for (const st of meta.stages) {
    const col = stageColours[st.name] || '#ccc';
    const data = series[st.name];
    if (data) {
      // Attention and planner run on uniform frames only: join their points across the gaps.
      const pts = f.map((x, i) => [x, data.data[i]]).filter((p) => Number.isFinite(p[1]));
      polyline(ctx, pts.map((p) => p[0]), pts.map((p) => p[1]), fx, fy, col);
    }
    if (st.budget_ms > 0) polyline(ctx, [f[0], f[f.length - 1]], [st.budget_ms, st.budget_ms], fx, fy, col, [5, 4]);
  }
  let lx = box.x + 6;
  for (const name of Object.keys(series)) {
    label(ctx, name, lx, box.y + 14, stageColours[name]);
    lx += 70;
  }
}

function fillTables(meta) {
  const tb = $('counters').tBodies[0];
  tb.innerHTML = '';
  for (const c of meta.counters) {
    const tr = tb.insertRow();
    tr.insertCell().textContent = c.name;
    const td = tr.insertCell(); td.textContent = c.value; td.className = 'num';
  }
  const sb = $('stages').tBodies[0];
  sb.innerHTML = '';
  for (const st of meta.stages) {
    const tr = sb.insertRow();
    if (st.budget_ms > 0 && st.ms > st.budget_ms) tr.className = 'over';
    tr.insertCell().textContent = st.name;
    const a = tr.insertCell(); a.textContent = st.ms.toFixed(3); a.className = 'num';
    const b = tr.insertCell(); b.textContent = st.budget_ms.toFixed(0); b.className = 'num';
  }
}

// ---- controls ------------------------------------------------------------------------------
let controlsFilled = false;
function fillControls(c) {
  const fillSelect = (sel, choices, value) => {
    if (sel.options.length !== choices.length) {
      sel.innerHTML = '';
      for (const name of choices) sel.add(new Option(name, name));
    }
    if (!controlsFilled) sel.value = value;
  };
  fillSelect($('attention'), c.attention_choices, c.attention);
  fillSelect($('planner'), c.planner_choices, c.planner);
  if (!controlsFilled) {
    $('heuristics').checked = c.heuristics;
    $('threshold').value = c.threshold;
    $('sigma').value = c.sigma_deg;
    $('margin').value = c.margin_deg;
    controlsFilled = true;
  }
  $('in-effect').textContent = `${c.attention}${c.heuristics ? '' : ' (no heuristics)'}, ${c.planner}, ` +
    `threshold ${c.threshold}, sigma ${c.sigma_deg} deg, margin ${c.margin_deg} deg, since frame ${c.since_frame}`;
  $('state').textContent = c.paused ? 'paused' : 'running';
  $('state').className = c.paused ? 'bad' : 'ok';
}

let socket = null;
let nextId = 1;
function send(message) {
  if (!socket || socket.readyState !== WebSocket.OPEN) return null;
  message.id = nextId++;
  socket.send(JSON.stringify(message));
  return message.id;
}
viewer.send = send;

$('controls').addEventListener('submit', (e) => {
  e.preventDefault();
  send({
    type: 'set',
    attention: $('attention').value,
    heuristics: $('heuristics').checked,
    planner: $('planner').value,
    threshold: parseFloat($('threshold').value),
    sigma_deg: parseFloat($('sigma').value),
    margin_deg: parseFloat($('margin').value),
  });
});
$('pause').addEventListener('click', () => send({ type: 'pause' }));
$('resume').addEventListener('click', () => send({ type: 'resume' }));
$('step').addEventListener('click', () => send({ type: 'step' }));

function onAck(a) {
  viewer.acks.push(a);
  const li = document.createElement('li');
  li.textContent = `#${a.ack ?? '-'} ${a.ok ? 'ok' : 'refused'}: ${a.message}`;
  li.className = a.ok ? 'ok' : 'bad';
  li.dataset.ack = a.ack ?? '';
  li.dataset.ok = a.ok;
  const log = $('acklog');
  log.insertBefore(li, log.firstChild);
  while (log.children.length > 50) log.removeChild(log.lastChild);
}

// ---- the socket ----------------------------------------------------------------------------
// Snapshots may arrive faster than is worth drawing: every one is decoded (cheap: the sections
// are views into the buffer) and counted, the newest is drawn at most every kDrawIntervalMs,
// so a browser on the same machine as the loop takes little CPU from it.
const kDrawIntervalMs = 80;
let pending = null;
let lastDraw = 0;
let drawTimer = null;
function onSnapshot(buffer) {
  pending = decodeSnapshot(buffer);
  viewer.snapshots += 1;
  viewer.last = pending.meta;
  $('received').textContent = viewer.snapshots;
  const wait = lastDraw + kDrawIntervalMs - performance.now();
  if (wait <= 0) drawPending();
  else if (!drawTimer) drawTimer = setTimeout(drawPending, wait);
}
function drawPending() {
  drawTimer = null;
  if (!pending) return;
  const snapshot = pending;
  pending = null;
  lastDraw = performance.now();
  try {
    viewer.drawn = snapshot;  // what is on screen (tests read it)
    draw(snapshot);
  } catch (err) {
    console.error('viewer:', err);
    viewer.error = String(err);
  }
}

let fpsWindow = [];
function draw({ meta, sections: s }) {
  $('frame').textContent = meta.latest_frame;
  $('source').textContent = meta.source;
  const now = performance.now();
  fpsWindow.push([now, meta.latest_frame]);
  while (fpsWindow.length > 2 && now - fpsWindow[0][0] > 2000) fpsWindow.shift();
  if (fpsWindow.length > 1) {
    const [t0, f0] = fpsWindow[0];
    $('fps').textContent = (((meta.latest_frame - f0) * 1000) / Math.max(1, now - t0)).toFixed(1);
  }
  const lut = s.LRNG.data;
  if (meta.uniform) {
    drawFrame('U', meta.uniform, s, $('c-urange'), $('c-uint'), lut);
    $('u-title').textContent = `frame ${meta.uniform.number}, range scale ${meta.uniform.range_scale_m.toFixed(1)} m` +
      (meta.uniform.complete ? '' : ' [incomplete]');
    $('s-title').textContent = meta.salient
      ? `region ${meta.regions.map(([t, b]) => deg(t).toFixed(1) + '..' + deg(b).toFixed(1) + ' deg').join(', ')} -> frame ${meta.plan_target}`
      : `nothing salient -> uniform plan for frame ${meta.plan_target}`;
    drawSaliency(meta, s);
  }
  if (meta.zoomed) {
    drawFrame('Z', meta.zoomed, s, $('c-zrange'), $('c-zint'), lut);
    $('z-title').textContent = `frame ${meta.zoomed.number}` +
      (meta.zoomed.plan_fallback ? ' (no plan in time: scanned uniform)' : '') +
      (meta.zoomed.complete ? '' : ' [incomplete]');
  }
  $('inc-title').textContent = meta.increase_achieved != null
    ? `latest ${meta.increase_achieved.toFixed(2)} of ${meta.increase_maximum.toFixed(2)} possible`
    : '';
  drawPlans(meta, s);
  drawIncrease(meta, s);
  drawTimes(meta, s);
  fillTables(meta);
  fillControls(meta.control);
}

function connect() {
  socket = new WebSocket(`ws://${location.host}/ws`);
  socket.binaryType = 'arraybuffer';
  socket.onopen = () => {
    viewer.connected = true;
    $('conn').textContent = 'connected';
    $('conn').className = 'ok';
  };
  socket.onmessage = (e) => {
    try {
      if (typeof e.data === 'string') onAck(JSON.parse(e.data));
      else onSnapshot(e.data);
    } catch (err) {
      console.error('viewer:', err);
      viewer.error = String(err);
    }
  };
  socket.onclose = () => {
    viewer.connected = false;
    $('conn').textContent = 'disconnected (retrying)';
    $('conn').className = 'bad';
    setTimeout(connect, 1000);
  };
}
connect();
