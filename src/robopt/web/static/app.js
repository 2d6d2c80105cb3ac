// ROBOPT web CAD — plain JS, no external libraries. All numerics happen on the
// server (robopt's own functions); this file draws and sends JSON.
"use strict";
const $ = (s) => document.querySelector(s);
const $$ = (s) => Array.from(document.querySelectorAll(s));
const S = window.robopt = {
  examples: null, design: null, designName: "", arm: null, path: null, pathName: "",
  sketch: { polylines: [], current: null, grid: null, rubber: null, cursor: "crosshair",
            fixes: 0, penUpAt: null, dragged: false, down: false,
            undo: [], redo: [],                       // snapshots of the drawing (undo/redo)
            view: { zoom: 1, cx: 0, cy: 0 },          // zoom factor and the model point at the centre
            pan: null, space: false, arm: null, band: null },
  job: null, run: null, anim: { t: 0, playing: true, speed: 1, last: null },
  pp: { t: 0, playing: true, speed: 1, last: null },
  // forms that cannot lie: null = valid, else why not (a form being checked counts as invalid)
  forms: { design: "being checked", path: null, run: null }, blocked: [],
};

async function api(method, url, body) {
  const opt = { method, headers: {} };
  if (body !== undefined) { opt.headers["content-type"] = "application/json"; opt.body = JSON.stringify(body); }
  const r = await fetch(url, opt);
  let data = null;
  try { data = await r.json(); } catch (e) { data = { message: r.statusText }; }
  if (!r.ok) { const err = new Error(data && data.message || r.statusText); err.status = r.status; err.data = data; throw err; }
  return data;
}
function status(el, text, cls) { el.textContent = text; el.className = "status " + (cls || ""); }
function fmt(v, d = 4) { return (v === null || v === undefined) ? "—" : (typeof v === "number" ? Number(v.toPrecision(d)).toString() : String(v)); }
function esc(t) { return String(t).replace(/[&<>"']/g, (c) => ({ "&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;" })[c]); }
function debounce(fn, ms) { let h; return (...a) => { clearTimeout(h); h = setTimeout(() => fn(...a), ms); }; }

// ---------------------------------------------------------------- tabs
$$("#tabs button").forEach((b) => b.addEventListener("click", () => showTab(b.dataset.tab)));
function showTab(name) {
  $$("#tabs button").forEach((b) => b.classList.toggle("active", b.dataset.tab === name));
  $$(".tab").forEach((t) => t.classList.toggle("active", t.id === "tab-" + name));
  if (name === "sketch") drawSketch();
  if (name === "runs") refreshLists();
  S.tab = name; remember();
}
function updateCurrent() {
  $("#cur-design").textContent = "design: " + (S.designName || (S.design && S.design.name) || "—") +
    (S.arm ? ` (reach ${fmt(S.arm.reach)} ${S.arm.units.length})` : "");
  $("#cur-path").textContent = "path: " + (S.pathName || "—") + (S.path ? (S.path.frame === "web" ? " (on the web)" : " (absolute)") : "");
  $("#cur-scenario").textContent = "scenario: " + ($("#sc-name").value.trim() || "web scenario") + (S.forms.scenario ? " (invalid)" : "");
}

// ---------------------------------------------------------------- world <-> canvas helpers
function viewport(canvas, R, cx = 0, cy = 0) {
  const W = canvas.width, H = canvas.height, m = 24, k = (Math.min(W, H) - 2 * m) / (2 * R);
  return { k, R, toPx: (x, y) => [W / 2 + (x - cx) * k, H / 2 - (y - cy) * k],
           toW: (px, py) => [(px - W / 2) / k + cx, -(py - H / 2) / k + cy] };
}
function poly(ctx, vp, pts, color, width = 1.5, dash) {
  if (!pts || pts.length < 1) return;
  ctx.strokeStyle = color; ctx.lineWidth = width; ctx.setLineDash(dash || []);
  ctx.beginPath();
  pts.forEach((p, i) => { const [x, y] = vp.toPx(p[0], p[1]); i ? ctx.lineTo(x, y) : ctx.moveTo(x, y); });
  ctx.stroke(); ctx.setLineDash([]);
}
function dots(ctx, vp, pts, color, r = 3) {
  ctx.fillStyle = color;
  for (const p of pts) { const [x, y] = vp.toPx(p[0], p[1]); ctx.beginPath(); ctx.arc(x, y, r, 0, 7); ctx.fill(); }
}
function gridLines(ctx, vp, R, n) {
  // n lines each way over [-R, R]; every fifth line from the centre brighter, the axes brightest
  const c = (n - 1) / 2, step = 2 * R / (n - 1);
  for (let i = 0; i < n; i++) {
    const v = -R + i * step, k = Math.round(i - c);
    ctx.strokeStyle = k === 0 ? "#5a6b85" : (k % 5 === 0 ? "#3b4759" : "#1c232e");
    ctx.lineWidth = k % 5 === 0 ? 1.2 : 1;
    let [x0, y0] = vp.toPx(v, -R), [x1, y1] = vp.toPx(v, R);
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
    [x0, y0] = vp.toPx(-R, v); [x1, y1] = vp.toPx(R, v);
    ctx.beginPath(); ctx.moveTo(x0, y0); ctx.lineTo(x1, y1); ctx.stroke();
  }
}
function reachCircle(ctx, vp) {
  if (!S.arm) return;
  const [x, y] = vp.toPx(0, 0);
  ctx.strokeStyle = "#2f4a3a"; ctx.setLineDash([4, 4]); ctx.beginPath(); ctx.arc(x, y, S.arm.reach * vp.k, 0, 7); ctx.stroke(); ctx.setLineDash([]);
  dots(ctx, vp, [[0, 0]], "#5fd38d", 4);
}

// ---------------------------------------------------------------- sketchpad
const sk = S.sketch, skCanvas = $("#sketch");
function skGrid() {
  const reach = S.arm ? S.arm.reach : 3.5;
  const R = Math.ceil(reach * 2) / 2;              // the grid spans the arm's reach (rounded up to 1/2 unit)
  let n = Math.round(Number($("#sk-lines").value) || 41);
  n = Math.max(5, Math.min(201, n)); if (n % 2 === 0) n += 1;   // odd: a line through the base
  const cell = 2 * R / (n - 1), unit = S.arm ? S.arm.units.length : "ft";
  sk.grid = { lines: n, R, cell, unit };
  $("#sk-scale").textContent = `grid ±${fmt(R)} ${unit} (the arm's reach ${fmt(reach)}), ${n} lines, 1 cell = ${fmt(cell)} ${unit}`;
  return sk.grid;
}
// the sketchpad's viewport: the grid's span divided by the zoom, centred on the view's point;
// every coordinate stays in the design's length unit whatever the zoom
function skVp() { const g = sk.grid || skGrid(), v = sk.view; return viewport(skCanvas, g.R / v.zoom, v.cx, v.cy); }
sk.toWorld = (px, py) => skVp().toW(px, py);   // canvas pixels -> model (for tests and the info line)
sk.toCanvas = (x, y) => skVp().toPx(x, y);
function snap(px, py) {
  const g = sk.grid, [x, y] = skVp().toW(px, py);
  const c = (v) => Math.max(-g.R, Math.min(g.R, Math.round(v / g.cell) * g.cell));
  return [Number(c(x).toFixed(10)), Number(c(y).toFixed(10))];
}
function same(a, b) { return a && b && Math.abs(a[0] - b[0]) < 1e-12 && Math.abs(a[1] - b[1]) < 1e-12; }
function fixPoint(p) {
  if (!sk.current) { sk.current = []; sk.polylines.push(sk.current); }
  if (same(sk.current[sk.current.length - 1], p)) return false;
  sk.current.push(p); sk.fixes += 1;
  sk.cursor = "copy"; skCanvas.style.cursor = "copy";              // the cursor changes shape when a point is fixed
  clearTimeout(sk._cur); sk._cur = setTimeout(() => { sk.cursor = "crosshair"; skCanvas.style.cursor = "crosshair"; }, 300);
  return true;
}
function endPolyline() {
  if (sk.current && sk.current.length < 1) sk.polylines.pop();
  sk.current = null; sk.rubber = null; drawSketch();
}
function evXY(e) { const r = skCanvas.getBoundingClientRect(); return [(e.clientX - r.left) * skCanvas.width / r.width, (e.clientY - r.top) * skCanvas.height / r.height]; }
// undo/redo: a snapshot of the drawing (polylines and the open one) before each change
function skState() { return JSON.stringify({ p: sk.polylines, c: sk.current ? sk.polylines.indexOf(sk.current) : -1 }); }
function skPush() { sk.undo.push(skState()); if (sk.undo.length > 500) sk.undo.shift(); sk.redo = []; skButtons(); }
function skRestore(txt) {
  const o = JSON.parse(txt); sk.polylines = o.p; sk.current = o.c >= 0 ? sk.polylines[o.c] : null;
  sk.rubber = null; sk.down = false; drawSketch(); skButtons();
}
function skUndo() { if (!sk.undo.length) return false; sk.redo.push(skState()); skRestore(sk.undo.pop()); return true; }
function skRedo() { if (!sk.redo.length) return false; sk.undo.push(skState()); skRestore(sk.redo.pop()); return true; }
function skButtons() { $("#sk-undo").disabled = !sk.undo.length; $("#sk-redo").disabled = !sk.redo.length; }
// zoom about a canvas point (the model point under it stays put), pan by pixels, fit the grid
function skZoom(factor, px, py) {
  const v = sk.view, before = skVp().toW(px, py);
  v.zoom = Math.max(0.25, Math.min(1000, v.zoom * factor));
  const after = skVp().toW(px, py);
  v.cx += before[0] - after[0]; v.cy += before[1] - after[1]; drawSketch();
}
function skFit() { sk.view.zoom = 1; sk.view.cx = 0; sk.view.cy = 0; drawSketch(); }
skCanvas.addEventListener("wheel", (e) => {
  e.preventDefault();
  skZoom(Math.exp(-Math.max(-500, Math.min(500, e.deltaY)) * 0.002), ...evXY(e));
}, { passive: false });
skCanvas.addEventListener("mousedown", (e) => {
  if (e.button === 1 || (e.button === 0 && sk.space)) {   // pan: middle button, or Space + drag
    e.preventDefault(); const [px, py] = evXY(e);
    sk.pan = { px, py, cx: sk.view.cx, cy: sk.view.cy }; skCanvas.style.cursor = "grabbing"; return;
  }
  if (e.button !== 0) return;
  const now = performance.now();
  if (sk.current && sk.penUpAt !== null && sk.dragged && now - sk.penUpAt > 400) sk.current = null; // pen lifted for a moment
  sk.down = true; sk.dragged = false;
  skPush();
  if (!fixPoint(snap(...evXY(e)))) { sk.undo.pop(); skButtons(); }   // nothing changed: no undo step
  drawSketch();
});
skCanvas.addEventListener("mousemove", (e) => {
  if (sk.pan) {
    const [px, py] = evXY(e), k = skVp().k;
    sk.view.cx = sk.pan.cx - (px - sk.pan.px) / k; sk.view.cy = sk.pan.cy + (py - sk.pan.py) / k;
    drawSketch(); return;
  }
  const p = snap(...evXY(e));
  if (sk.down && sk.current && !same(sk.current[sk.current.length - 1], p)) { fixPoint(p); sk.dragged = true; }
  const last = sk.current && sk.current[sk.current.length - 1];
  sk.rubber = last ? { from: last, to: p } : null;
  sk.hover = p;
  drawSketch();
});
window.addEventListener("mouseup", () => {
  if (sk.pan) { sk.pan = null; skCanvas.style.cursor = sk.space ? "grab" : sk.cursor; }
  if (sk.down) { sk.down = false; sk.penUpAt = performance.now(); }
});
skCanvas.addEventListener("auxclick", (e) => e.preventDefault());
skCanvas.addEventListener("dblclick", (e) => { e.preventDefault(); endPolyline(); });
skCanvas.addEventListener("mouseleave", () => { sk.rubber = null; sk.hover = null; drawSketch(); });
// keyboard shortcuts of the sketchpad (listed on the page): while its tab is shown and the
// focus is not in a form field
function typing(e) { const t = e.target; return t && (t.isContentEditable || ["INPUT", "TEXTAREA", "SELECT"].includes(t.tagName)); }
window.addEventListener("keydown", (e) => {
  if (!$("#tab-sketch").classList.contains("active") || typing(e)) return;
  const k = e.key.toLowerCase(), mod = e.ctrlKey || e.metaKey;
  if (mod && k === "z" && !e.shiftKey) { skUndo(); e.preventDefault(); }
  else if (mod && ((k === "z" && e.shiftKey) || k === "y")) { skRedo(); e.preventDefault(); }
  else if (mod) return;
  else if (e.key === "Escape") endPolyline();
  else if (e.key === "Backspace" || e.key === "Delete") { deleteLast(); e.preventDefault(); }
  else if (k === "f") skFit();
  else if (e.key === "+" || e.key === "=") { skZoom(1.25, skCanvas.width / 2, skCanvas.height / 2); }
  else if (e.key === "-") { skZoom(0.8, skCanvas.width / 2, skCanvas.height / 2); }
  else if (e.key === " ") { sk.space = true; if (!sk.pan) skCanvas.style.cursor = "grab"; e.preventDefault(); }
});
window.addEventListener("keyup", (e) => { if (e.key === " ") { sk.space = false; if (!sk.pan) skCanvas.style.cursor = sk.cursor; } });
function deleteLast() {
  const last = sk.polylines[sk.polylines.length - 1];
  if (!last) return;
  skPush();
  last.pop();
  if (!last.length) { sk.polylines.pop(); sk.current = null; }
  else sk.current = last;
  sk.rubber = null; drawSketch();
}
$("#sk-delete").addEventListener("click", deleteLast);
$("#sk-clear").addEventListener("click", () => {   // Clear can be undone
  if (!sk.polylines.length) return;
  skPush(); sk.polylines = []; sk.current = null; sk.rubber = null; drawSketch();
});
$("#sk-undo").addEventListener("click", skUndo);
$("#sk-redo").addEventListener("click", skRedo);
$("#sk-fit").addEventListener("click", skFit);
$("#sk-zoomin").addEventListener("click", () => skZoom(1.25, skCanvas.width / 2, skCanvas.height / 2));
$("#sk-zoomout").addEventListener("click", () => skZoom(0.8, skCanvas.width / 2, skCanvas.height / 2));
$("#sk-frame").addEventListener("change", () => { drawSketch(); });
$("#sk-curve").addEventListener("change", () => { drawSketch(); });
$("#sk-newstroke").addEventListener("click", endPolyline);
$("#sk-lines").addEventListener("input", () => { skGrid(); drawSketch(); });
// the arm at its start pose: joint positions J_i = sum_{j<=i} L_j (cos th_j, sin th_j), th absolute
// (SPEC, kinematics 4.35-4.57), from the validated design's lengths and initial angles
function startPose(d) {
  if (!d || !Array.isArray(d.link)) return null;
  const th = (d.initial && d.initial.theta_deg) || [], out = [[0, 0]];
  let x = 0, y = 0;
  for (let i = 0; i < d.link.length; i++) {
    const L = Number(d.link[i].length), a = Number(th[i] || 0) * Math.PI / 180;
    if (!Number.isFinite(L) || !Number.isFinite(a)) return null;
    x += L * Math.cos(a); y += L * Math.sin(a); out.push([x, y]);
  }
  return out;
}
// the conveyor (web) band: centred on the design's web.x (the conveyor line x = TR) when given,
// else from 0.3 reach out to the grid's edge; half-width 0.25 reach
function webBand(d, R, reach) {
  const tr = d && d.web && Number.isFinite(Number(d.web.x)) && d.web.x !== undefined && d.web.x !== "" ? Number(d.web.x) : null;
  return tr === null ? { x0: 0.3 * reach, x1: R, tr: null } : { x0: tr - 0.25 * reach, x1: tr + 0.25 * reach, tr };
}
function drawWeb(ctx, vp, band, R, speed, unit) {
  const [a] = vp.toPx(band.x0, 0), [b] = vp.toPx(band.x1, 0), [, top] = vp.toPx(0, R), [, bot] = vp.toPx(0, -R);
  ctx.fillStyle = "rgba(70, 100, 140, 0.22)"; ctx.fillRect(a, top, b - a, bot - top);
  if (band.tr !== null) { poly(ctx, vp, [[band.tr, -R], [band.tr, R]], "#33465f", 1, [2, 4]); }
  // the web direction: +y
  const xm = (band.x0 + band.x1) / 2, len = 0.15 * R, y0 = R - 0.35 * R;
  poly(ctx, vp, [[xm, y0], [xm, y0 + len]], "#8aa4c8", 2);
  const [hx, hy] = vp.toPx(xm, y0 + len);
  ctx.fillStyle = "#8aa4c8"; ctx.beginPath(); ctx.moveTo(hx, hy - 2); ctx.lineTo(hx - 6, hy + 9); ctx.lineTo(hx + 6, hy + 9); ctx.fill();
  ctx.fillText(`web +y, ${fmt(speed)} ${unit}/s`, hx + 9, hy + 12);
}
function drawSketch() {
  const g = sk.grid || skGrid(), ctx = skCanvas.getContext("2d"), vp = skVp();
  if (S.ready) remember();  // the sketch survives a reload
  ctx.clearRect(0, 0, skCanvas.width, skCanvas.height);
  const d = S.design, reach = S.arm ? S.arm.reach : g.R, unit = g.unit;
  sk.band = webBand(d, g.R, reach);
  drawWeb(ctx, vp, sk.band, g.R, d && d.web ? d.web.speed : 0, unit);
  gridLines(ctx, vp, g.R, g.lines); reachCircle(ctx, vp);
  sk.arm = startPose(d);
  if (sk.arm) {
    ctx.lineCap = "round"; poly(ctx, vp, sk.arm, "rgba(216, 222, 233, 0.55)", 6); poly(ctx, vp, sk.arm, "#5a6b85", 2.5); ctx.lineCap = "butt";
    dots(ctx, vp, sk.arm.slice(0, -1), "#5fd38d", 4); dots(ctx, vp, [sk.arm[sk.arm.length - 1]], "#ff6b6b", 4);
  }
  sk.polylines.forEach((pl, i) => { poly(ctx, vp, pl, i % 2 ? "#ffc857" : "#4fb3ff", 2); dots(ctx, vp, pl, "#e6edf3", 2.5); });
  if (sk.preview && sk.preview.sig === skSig()) poly(ctx, vp, sk.preview.points, "#5fd38d", 1.4, [3, 3]);
  else skPreviewSoon();
  if (sk.rubber) poly(ctx, vp, [sk.rubber.from, sk.rubber.to], "#ff6bd6", 1.2, [6, 4]);
  if (sk.hover) { const [x, y] = vp.toPx(...sk.hover); ctx.strokeStyle = "#ff6bd6"; ctx.strokeRect(x - 4, y - 4, 8, 8); }
  const n = sk.polylines.reduce((a, p) => a + p.length, 0), fr = $("#sk-frame").value;
  $("#sk-info").textContent = `${sk.polylines.length} polyline(s), ${n} point(s), frame ${fr === "web" ? "on the web (moves with it)" : "absolute"}` +
    `\nzoom ${fmt(sk.view.zoom, 3)}×, centre (${fmt(sk.view.cx)}, ${fmt(sk.view.cy)}) ${g.unit}, view ±${fmt(g.R / sk.view.zoom)} ${g.unit}` +
    (sk.hover ? `\ncursor (${fmt(sk.hover[0])}, ${fmt(sk.hover[1])}) ${g.unit}` : "");
  $("#sk-frame-shown").textContent = fr === "web" ? "frame: on the web" : "frame: absolute";
}
// the preview of the curve Save will create: the server samples the sketch (POST /api/paths/preview)
// whenever the drawing, the curve or the frame changes; drawn dashed green
function skSig() { return JSON.stringify([sk.polylines, $("#sk-curve").value, $("#sk-frame").value]); }
const skPreviewNow = debounce(async () => {
  const sig = skSig(), path = sketchPath();
  if (!path.polylines.length) { sk.preview = { sig, points: [], length: 0 }; $("#sk-preview").textContent = ""; drawSketch(); return; }
  try {
    const r = await api("POST", "/api/paths/preview", { path });
    if (sig !== skSig()) return;                      // changed meanwhile: another preview is coming
    sk.preview = { sig, points: r.points, length: r.length, start: r.start, end: r.end };
    $("#sk-preview").textContent = `Save will create: ${path.curve}, length ${fmt(r.length)} ${sk.grid.unit}, ${r.closed ? "closed" : "open"}`;
    $("#sk-preview").className = "hint";
  } catch (e) {
    if (sig !== skSig()) return;
    sk.preview = { sig, points: [], length: null, error: e.message };
    $("#sk-preview").textContent = `Save would fail: ${e.message}`; $("#sk-preview").className = "err";
  }
  drawSketch();
}, 150);
function skPreviewSoon() { if (!sk._pending || sk._pending !== skSig()) { sk._pending = skSig(); skPreviewNow(); } }
function sketchPath() {
  const g = sk.grid;
  return { polylines: sk.polylines.filter((p) => p.length).map((p) => p.map((q) => [q[0], q[1]])),
           curve: $("#sk-curve").value, name: $("#sk-name").value || "sketch", frame: $("#sk-frame").value,
           scale: `design units (${g.unit}); grid ±${g.R} ${g.unit}, 1 cell = ${g.cell} ${g.unit}`,
           grid: { lines: g.lines, span: g.R, cell: g.cell } };
}
$("#sk-save").addEventListener("click", async () => {
  const el = $("#sk-status");
  try {
    const path = sketchPath(), r = await api("POST", "/api/paths", { path, name: path.name });
    S.path = path; S.pathName = `${r.name} v${r.version} (sketch, length ${fmt(r.length)})`; S.pathId = r.id;
    updateStart(); remember(); refreshSaved();
    status(el, `saved as path ${r.id} “${r.name}” v${r.version}; it is the desired path now`, "ok"); updateCurrent();
  } catch (e) { status(el, e.message, "bad"); }
});

// ---------------------------------------------------------------- parametric paths
const PATH_FIELDS = {
  line: [["start", "vec", [3.5, 0]], ["end", "vec", [1.5, 0]]],
  arc: [["center", "vec", [2.6, 0]], ["radius", "num", 0.9], ["start_deg", "num", 0], ["sweep_deg", "num", 180]],
  ellipse: [["center", "vec", [2.65, 0]], ["axes", "vec", [0.85, 0.7]], ["start_deg", "num", 0], ["sweep_deg", "num", 360], ["rotation_deg", "num", 0]],
  elliptical_arc: [["center", "vec", [1, 0]], ["axes", "vec", [2.5, 1]], ["start_deg", "num", 0], ["sweep_deg", "num", 90], ["rotation_deg", "num", 0]],
  expression: [["x", "text", "2.6 + 0.6*cos(2*pi*u)"], ["y", "text", "0.4*sin(4*pi*u)"], ["u_range", "vec", [0, 1]]],
  svg: [["d", "area", "M 3.5 0 C 3.5 1 2 1 2 0 S 1.5 -0.8 1.5 -0.4"], ["scale", "num", 1], ["offset", "vec", [0, 0]]],
  csv: [["text", "area", "x,y\n3.5,0\n3.0,0.6\n2.4,0.5\n2.0,0.0"], ["scale", "num", 1], ["offset", "vec", [0, 0]]],
};
function buildPathForm(values) {
  const type = $("#pa-type").value, f = $("#pa-fields");
  f.innerHTML = "";
  for (const [name, kind, def] of PATH_FIELDS[type]) {
    const v = values && values[name] !== undefined ? values[name] : def;
    const lab = document.createElement("label"); lab.textContent = name + (kind === "vec" ? " (x, y)" : "");
    const inp = document.createElement(kind === "area" ? "textarea" : "input");
    inp.name = name; inp.dataset.kind = kind; inp.dataset.field = name;
    if (kind === "area") inp.rows = 6;
    inp.value = kind === "vec" ? v.join(", ") : v;
    const err = document.createElement("span"); err.className = "err"; err.dataset.err = name;
    lab.append(inp, err); f.append(lab);
  }
  previewPath();
}
function readPathForm() {
  const type = $("#pa-type").value, out = {};
  for (const inp of $$("#pa-fields [name]")) {
    const k = inp.dataset.kind, t = inp.value.trim();
    out[inp.name] = k === "vec" ? t.split(",").map((s) => Number(s.trim())) : (k === "num" ? (t === "" ? null : Number(t)) : inp.value);
  }
  const frame = $("#pa-frame").value;
  if (type === "svg") return { kind: "import", body: { format: "svg", text: out.d, scale: out.scale, offset: out.offset } };
  if (type === "csv") return { kind: "import", body: { format: "csv", text: out.text, scale: out.scale, offset: out.offset } };
  const path = { type, frame, ...out };
  for (const k of Object.keys(path)) if (path[k] === null) delete path[k];
  return { kind: "path", path };
}
function markErrors(scope, e) {
  $$(scope + " .invalid").forEach((x) => { if (!x.closest(".saved-ops")) x.classList.remove("invalid"); });  // not the name box of rename/duplicate
  $$(scope + " .err").forEach((x) => (x.textContent = ""));
  if (!e) return false;
  const f = e.field || "";
  const inp = document.querySelector(`${scope} [data-field="${CSS.escape(f)}"]`) ||
              document.querySelector(`${scope} [data-field="${CSS.escape(f.replace(/\[\d+\]$/, ""))}"]`);
  const err = document.querySelector(`${scope} [data-err="${CSS.escape(f)}"]`) ||
              document.querySelector(`${scope} [data-err="${CSS.escape(f.replace(/\[\d+\]$/, ""))}"]`);
  if (inp) inp.classList.add("invalid");
  if (err) err.textContent = e.allowed || e.message;
  return !!inp;
}
let lastPreview = null;
const previewNow = debounce(async () => {
  const req = readPathForm(), el = $("#pa-status");
  try {
    const r = req.kind === "import" ? await api("POST", "/api/paths/import", req.body)
                                    : await api("POST", "/api/paths/preview", { path: req.path });
    lastPreview = r; markErrors("#pa-fields", null); S.forms.path = null; updateStart(); remember();
    status(el, `length ${fmt(r.length)}, ${r.closed ? "closed" : "open"}, from (${fmt(r.start[0])}, ${fmt(r.start[1])}) to (${fmt(r.end[0])}, ${fmt(r.end[1])})`, "ok");
    drawPathPreview(r.points);
  } catch (e) { lastPreview = null; markErrors("#pa-fields", e.data); status(el, e.message, "bad"); drawPathPreview(null);
                S.forms.path = e.message; updateStart(); }
}, 150);
function previewPath() { S.forms.path = "being checked"; updateStart(); previewNow(); }
function drawPathPreview(pts) {
  const c = $("#path-preview"), ctx = c.getContext("2d"), R = Math.ceil((S.arm ? S.arm.reach : 3.5) * 2) / 2, vp = viewport(c, R);
  ctx.clearRect(0, 0, c.width, c.height); gridLines(ctx, vp, R, 41); reachCircle(ctx, vp);
  if (pts) { poly(ctx, vp, pts, "#4fb3ff", 2); dots(ctx, vp, [pts[0]], "#5fd38d", 4); dots(ctx, vp, [pts[pts.length - 1]], "#ff6b6b", 3); }
}
$("#pa-type").addEventListener("change", () => { $("#pa-preset").value = ""; buildPathForm(); });
$("#pa-frame").addEventListener("change", previewPath);
$("#pa-fields").addEventListener("input", () => { $("#pa-preset").value = ""; previewPath(); });
$("#pa-name").addEventListener("input", () => remember());
// a path's name is what the user typed, else its type — never the preset left selected
function typedPathName(p) { return $("#pa-name").value.trim() || (p.type ? `${p.type} path` : "sketch"); }
$("#pa-preset").addEventListener("change", () => {
  const d = S.examples.paths[$("#pa-preset").value]; if (!d) return;
  $("#pa-type").value = d.type; $("#pa-frame").value = d.frame || "absolute"; buildPathForm(d);
});
function pathForUse() {
  const req = readPathForm();
  if (req.kind === "path") return req.path;
  if (!lastPreview || S.forms.path) return null;   // an import still being checked is not used stale
  const frame = $("#pa-frame").value, d = { ...lastPreview.dict };   // an import keeps the frame chosen
  if (frame === "web") d.frame = "web"; else delete d.frame;
  return d;
}
$("#pa-use").addEventListener("click", () => {
  const p = pathForUse(); if (!p) { status($("#pa-status"), "fix the path first", "bad"); return; }
  S.path = p; S.pathId = null; S.pathName = typedPathName(p); updateCurrent(); updateStart(); remember();
  status($("#pa-status"), "this is the desired path now", "ok");
});
$("#pa-save").addEventListener("click", async () => {
  const p = pathForUse(); if (!p) { status($("#pa-status"), "fix the path first (or wait for its preview)", "bad"); return; }
  try { const r = await api("POST", "/api/paths", { path: p, name: typedPathName(p) });
        S.path = p; S.pathName = `${r.name} v${r.version}`; updateCurrent(); updateStart(); remember(); refreshSaved();
        status($("#pa-status"), `saved as path ${r.id} “${r.name}” (v${r.version})`, "ok"); }
  catch (e) { status($("#pa-status"), e.message, "bad"); }
});

// ---------------------------------------------------------------- design form
const LINK_COLS = ["length", "mass", "inertia", "cg", "theta_min_deg", "theta_max_deg", "torque_max", "speed_max"];
function buildDesignForm(d) {
  $("#de-name").value = d.name || ""; $("#de-units").value = d.units || "ft-slug-s"; S.units = $("#de-units").value; formUnits();
  $("#de-web").value = (d.web && d.web.speed) || 0;
  $("#de-webx").value = d.web && d.web.x !== undefined && d.web.x !== null ? d.web.x : "";
  const tb = $("#de-links tbody"); tb.innerHTML = "";
  const th0 = (d.initial && d.initial.theta_deg) || [], w0 = (d.initial && d.initial.omega) || [];
  d.link.forEach((lk, i) => addLinkRow(lk, th0[i] || 0, w0[i] || 0));
  validateDesign();
}
function cell(field, value) {
  const td = document.createElement("td"), inp = document.createElement("input"), err = document.createElement("span");
  inp.type = "number"; inp.step = "any"; inp.dataset.field = field; inp.value = value === undefined || value === null ? "" : value;
  err.className = "err"; err.dataset.err = field; td.append(inp, err); return td;
}
function addLinkRow(lk, th, w) {
  const tb = $("#de-links tbody"), i = tb.children.length, tr = document.createElement("tr");
  const td0 = document.createElement("td"); td0.textContent = i + 1; tr.append(td0);
  for (const c of LINK_COLS) tr.append(cell(`link[${i}].${c}`, lk[c]));
  tr.append(cell(`initial.theta_deg[${i}]`, th), cell(`initial.omega[${i}]`, w));
  const tdx = document.createElement("td"), x = document.createElement("button"); x.textContent = "×"; x.title = "remove link";
  x.addEventListener("click", () => { const d = readDesign(); d.link.splice(i, 1); d.initial.theta_deg.splice(i, 1); d.initial.omega.splice(i, 1); buildDesignForm(d); });
  tdx.append(x); tr.append(tdx); tb.append(tr);
}
function num(v) { const t = String(v).trim(); if (t === "") return undefined; const n = Number(t); return Number.isFinite(n) ? n : t; }
function readDesign() {
  const rows = $$("#de-links tbody tr"), d = { units: $("#de-units").value, link: [], initial: { theta_deg: [], omega: [] }, web: { speed: num($("#de-web").value) ?? 0 } };
  const wx = num($("#de-webx").value); if (wx !== undefined) d.web.x = wx;
  const name = $("#de-name").value.trim(); if (name) d.name = name;
  rows.forEach((tr, i) => {
    const lk = {};
    for (const c of LINK_COLS) { const v = num(tr.querySelector(`[data-field="link[${i}].${c}"]`).value); if (v !== undefined) lk[c] = v; }
    d.link.push(lk);
    d.initial.theta_deg.push(num(tr.querySelector(`[data-field="initial.theta_deg[${i}]"]`).value) ?? 0);
    d.initial.omega.push(num(tr.querySelector(`[data-field="initial.omega[${i}]"]`).value) ?? 0);
  });
  return d;
}
const validateNow = debounce(async () => {
  const d = readDesign(), el = $("#de-status"), seen = JSON.stringify(d);
  try {
    const r = await api("POST", "/api/designs/validate", { design: d });
    if (JSON.stringify(readDesign()) !== seen) return;  // edited meanwhile: that check is coming
    markErrors("#tab-design", null);
    const syntax = designSyntaxErrors();
    if (syntax.length) throw Object.assign(new Error(syntax[0].message), { data: syntax[0] });
    S.forms.design = null; updateStart(); remember();
    S.design = d; S.arm = { reach: r.reach, n: r.n, units: r.units, torque_bounds: r.torque_bounds };
    status(el, `valid: ${r.n} links, reach ${fmt(r.reach)} ${r.units.length}` + (r.torque_bounds ? `, torque bounds ${r.torque_bounds.join(", ")} ${r.units.torque}` : ", no torque bounds"), "ok");
    $("#de-info").textContent = ""; S.designName = d.name || "design"; updateCurrent(); skGrid(); drawSketch();
    if ($("#sc-form [data-field]")) checkScenario();
  } catch (e) {
    if (JSON.stringify(readDesign()) !== seen) return;
    S.designError = e.data;
    const placed = markErrors("#tab-design", e.data);
    // all errors at once: the package's first (physics) error, and every cell that is not a number
    const syntax = designSyntaxErrors();
    for (const x of syntax) markMore("#tab-design", x);
    const n = syntax.filter((x) => !e.data || x.field !== e.data.field).length + 1;
    status(el, placed ? (n > 1 ? `fix the ${n} fields marked in red` : "fix the field marked in red") : e.message, "bad");
    $("#de-info").textContent = [e.message, ...syntax.filter((x) => !e.data || x.field !== e.data.field).map((x) => x.message)].join("\n");
    S.forms.design = e.message; updateStart();
  }
}, 120);
function validateDesign() { S.forms.design = "being checked"; updateStart(); validateNow(); }
function designSyntaxErrors() {
  const out = [];
  for (const inp of $$("#tab-design input[type=number]")) {
    const t = inp.value.trim();
    if ((t !== "" && !Number.isFinite(Number(t))) || (t === "" && inp.validity.badInput))
      out.push({ field: inp.dataset.field, allowed: "must be a number", message: `${inp.dataset.field}: must be a number` });
  }
  return out;
}
function markMore(scope, e) {
  const inp = document.querySelector(`${scope} [data-field="${CSS.escape(e.field)}"]`);
  const err = document.querySelector(`${scope} [data-err="${CSS.escape(e.field)}"]`);
  if (inp) inp.classList.add("invalid");
  if (err && !err.textContent) err.textContent = e.allowed || e.message;
}
$("#tab-design").addEventListener("input", (e) => { if (!["de-preset", "de-units", "de-open"].includes(e.target.id) && !e.target.classList.contains("newname")) validateDesign(); });
// the design form's column units follow the unit system (ft-slug-s or m-kg-s)
const FORM_UNITS = {
  "ft-slug-s": { length: "ft", mass: "slug", inertia: "slug·ft²", torque: "lb·ft" },
  "m-kg-s": { length: "m", mass: "kg", inertia: "kg·m²", torque: "N·m" },
};
function formUnits() {
  const u = FORM_UNITS[$("#de-units").value] || FORM_UNITS["ft-slug-s"];
  $$("#de-links thead .u").forEach((el) => { el.textContent = `(${u[el.dataset.u]})`; });
  $$("#tab-scenario .u").forEach((el) => { el.textContent = u[el.dataset.u]; });
}
$("#de-units").addEventListener("change", changeUnits);   // converts the values (POST /api/designs/convert)
$("#de-add").addEventListener("click", () => { const d = readDesign(); d.link.push({ length: 0.5, mass: 0.1, inertia: 0.01, cg: 0.25 }); d.initial.theta_deg.push(0); d.initial.omega.push(0); buildDesignForm(d); });
$("#de-preset").addEventListener("change", () => { buildDesignForm(S.examples.designs[$("#de-preset").value]); });
$("#de-save").addEventListener("click", async () => {
  try { const r = await api("POST", "/api/designs", { design: readDesign() }); status($("#de-status"), `saved as design ${r.id} “${r.name}” v${r.version}`, "ok"); refreshSaved(); }
  catch (e) { markErrors("#tab-design", e.data); status($("#de-status"), e.message, "bad"); }
});

// ---------------------------------------------------------------- runs
function showParams() { const k = $("#ru-kind").value; $$(".pgroup").forEach((g) => (g.style.display = g.dataset.kinds.split(" ").includes(k) ? "" : "none")); }
$("#ru-kind").addEventListener("change", () => { showParams(); updateStart(); remember(); });
function floats(t) { return t.split(",").map((s) => s.trim()).filter((s) => s).map(Number); }
function runErrors() {
  const k = $("#ru-kind").value, out = [];
  for (const g of $$(".pgroup")) {
    const on = g.dataset.kinds.split(" ").includes(k);
    for (const inp of g.querySelectorAll("input")) {
      let msg = "";
      if (on && inp.id === "ru-tmax") {
        const v = floats(inp.value), n = S.arm ? S.arm.n : null;
        if (inp.value.trim() === "" && k !== "plan-speed" && !(S.arm && S.arm.torque_bounds)) msg = "is required: one bound, or one per motor (the design has none)";
        else if (v.some((x) => !Number.isFinite(x) || x <= 0)) msg = "must be numbers > 0, separated by commas";
        else if (v.length && n && v.length !== 1 && v.length !== n) msg = `needs 1 or ${n} numbers`;
      } else if (on && !inp.checkValidity()) msg = inp.validationMessage || "invalid";
      if (on && inp.id === "ru-workers" && !msg && !$("#ru-study").value.trim()) { $("#ru-study").classList.add("invalid"); out.push("study file: is required (docs/studies.md)"); }
      else if (inp.id === "ru-workers") $("#ru-study").classList.remove("invalid");
      inp.classList.toggle("invalid", !!msg);
      if (msg) out.push(`${inp.closest("label").firstChild.textContent.trim()}: ${msg}`);
    }
  }
  return out;
}
function updateStart() {
  const k = $("#ru-kind").value, probs = [];
  if (S.forms.design) probs.push(`design: ${S.forms.design}`);
  if (k !== "pickplace") {
    if (S.forms.path) probs.push(`desired path form: ${S.forms.path}`);
    if (!S.path) probs.push("no desired path (Sketchpad or Desired path tab)");
  } else if (S.forms.scenario) probs.push(`pick & place scenario: ${S.forms.scenario}`);
  const run = runErrors(); S.forms.run = run.length ? run.join("; ") : null; probs.push(...run);
  S.blocked = probs;
  $("#ru-start").disabled = probs.length > 0;
  $("#ru-start").title = probs.length ? "fix first: " + probs.join("; ") : "";
  const ul = $("#ru-errors"); ul.innerHTML = "";
  for (const p of probs) { const li = document.createElement("li"); li.textContent = p; ul.append(li); }
}
$("#tab-runs").addEventListener("input", () => { updateStart(); remember(); });
function jobBody() {
  // exactly what is on screen: the design form as read now (Start is enabled only once this very
  // state has been validated), the current desired path, the run form's values
  const k = $("#ru-kind").value, d = readDesign(), body = { design: d, design_name: d.name || "design" };
  if (k === "pickplace") {
    return { ...body, kind: "pickplace", scenario: S.scenario, scenario_name: $("#sc-name").value.trim() || "web scenario",
             params: { products: Number($("#ru-products").value), seed: Number($("#ru-seed").value) } };
  }
  Object.assign(body, { path: S.path, path_name: S.pathName });
  const tm = floats($("#ru-tmax").value);
  if (k === "study") return { ...body, kind: "study", study: $("#ru-study").value, params: { workers: Number($("#ru-workers").value) } };
  if (k === "synthesize") return { ...body, kind: "synthesize", params: { segments: Number($("#ru-segments").value), guess: $("#ru-guess").value, starts: Number($("#ru-starts").value) } };
  if (k === "plan-topt") return { ...body, kind: "plan", params: { mode: "time_optimal", torque_max: tm } };
  if (k === "plan-speed") return { ...body, kind: "plan", params: { mode: "speed", speed: Number($("#ru-speed").value), ramp: Number($("#ru-ramp").value), torque_max: tm.length ? tm : undefined } };
  return { ...body, kind: "maxspeed", params: { torque_max: tm } };
}
$("#ru-start").addEventListener("click", async () => {
  const el = $("#ru-status");
  updateStart();
  if (S.blocked.length) { status(el, "fix first: " + S.blocked.join("; "), "bad"); return; }
  if (JSON.stringify(readDesign()) !== JSON.stringify(S.design)) { validateDesign(); status(el, "the design changed: checking it first", "bad"); return; }
  try {
    const body = jobBody(), j = await api("POST", "/api/jobs", body);
    S.job = { id: j.id, history: [], status: j.status, request: body }; $("#ru-cancel").disabled = false;
    status(el, `job ${j.id} ${j.status}`, "busy"); follow(j.id);
  } catch (e) { status(el, (e.status === 429 ? "queue full: " : "") + e.message, "bad"); }
});
$("#ru-cancel").addEventListener("click", async () => { if (S.job) await api("POST", `/api/jobs/${S.job.id}/cancel`); });
function showProgress(j) {
  const p = j.progress;
  $("#ru-progress").textContent = p ? `iteration ${p.iteration}   error ${p.error === null ? "—" : p.error.toExponential(4)}   ${p.elapsed.toFixed(2)} s ${p.label}` : `elapsed ${fmt(j.elapsed, 3)} s`;
  if (S.job.request && S.job.request.kind === "study") {   // one point per evaluated design: its first objective
    const ok = S.job.history.filter((h) => h.error !== null);
    chart($("#ru-chart"), ok.map((h) => h.iteration), [{ y: ok.map((h) => h.error), name: "first objective", color: "#ffc857" }], "design", "objective");
    return;
  }
  chart($("#ru-chart"), S.job.history.map((h) => h.iteration), [{ y: S.job.history.map((h) => Math.log10(Math.max(h.error === null ? 1e-300 : h.error, 1e-300))), name: "log10 error", color: "#4fb3ff" }], "iteration", "log10 F");
}
async function jobEnded(id, j) {
  const el = $("#ru-status");
  $("#ru-cancel").disabled = true;
  if (j.status === "done") {
    const s = j.summary || {};
    status(el, `job ${id} done: run ${j.run_id}` + (s.structural_error !== undefined ? `, structural error ${s.structural_error.toExponential(4)}` : "") +
           (s.v_max !== undefined ? `, V* = ${fmt(s.v_max)}` : "") + (s.lap_time !== undefined ? `, lap ${fmt(s.lap_time)} s` : "") +
           (s.caught !== undefined ? `, caught ${s.caught} of ${s.rejects}` : "") +
           (s.evaluated !== undefined ? `, ${s.evaluated} designs evaluated, Pareto front ${s.pareto}` : ""), "ok");
    S.lastRunId = j.run_id; refreshLists(); await openRun(j.run_id);
  } else status(el, `job ${id} ${j.status}` + (j.error ? `: ${j.error.message}` : ""), j.status === "cancelled" ? "busy" : "bad");
}
// Live progress is pushed by the server (server-sent events, GET /api/jobs/{id}/events);
// polling GET /api/jobs/{id} is the fallback when the stream cannot be opened.
function follow(id) {
  if (!window.EventSource) return poll(id);
  const es = new EventSource(`/api/jobs/${id}/events`), el = $("#ru-status");
  S.job.transport = "sse"; S.job.events = 0;
  const mine = () => S.job && S.job.id === id;
  es.addEventListener("job", (ev) => {
    if (!mine()) return es.close();
    const j = JSON.parse(ev.data); S.job.events++;
    S.job.history = j.history || []; S.job.status = j.status; S.job.progress = j.progress;
    showProgress(j); status(el, `job ${id} ${j.status}`, "busy");
  });
  es.addEventListener("progress", (ev) => {
    if (!mine()) return es.close();
    const d = JSON.parse(ev.data); S.job.events++;
    S.job.history.push(...d.points); S.job.status = d.status;
    if (d.points.length) S.job.progress = d.points[d.points.length - 1];
    showProgress({ progress: S.job.progress, elapsed: d.elapsed }); status(el, `job ${id} ${d.status}`, "busy");
  });
  es.addEventListener("end", (ev) => {
    es.close();
    if (!mine()) return;
    const j = JSON.parse(ev.data); S.job.events++; S.job.status = j.status;
    showProgress({ progress: j.progress || S.job.progress, elapsed: j.elapsed });
    jobEnded(id, j);
  });
  es.onerror = () => {  // the stream failed (not a reconnect): fall back to polling
    if (es.readyState === EventSource.CLOSED && mine() && ["queued", "running"].includes(S.job.status)) {
      S.job.transport = "poll"; poll(id);
    }
  };
}
async function poll(id) {
  const el = $("#ru-status");
  while (S.job && S.job.id === id) {
    let j;
    try { j = await api("GET", `/api/jobs/${id}?since=${S.job.history.length}`); } catch (e) { status(el, e.message, "bad"); return; }
    S.job.history.push(...j.history); S.job.status = j.status;
    showProgress(j);
    if (!["queued", "running"].includes(j.status)) return jobEnded(id, j);
    status(el, `job ${id} ${j.status}`, "busy");
    await new Promise((r) => setTimeout(r, 250));
  }
}
async function refreshLists() {
  try {
    const jobs = await api("GET", "/api/jobs"), tb = $("#jobs tbody"); tb.innerHTML = "";
    for (const j of jobs.slice(0, 20)) {
      const tr = document.createElement("tr"), p = j.progress;
      tr.innerHTML = `<td>${j.id}</td><td>${j.kind}</td><td>${j.status}</td><td>${p ? "it " + p.iteration + ", F " + (p.error === null ? "—" : p.error.toExponential(3)) : ""}</td><td>${j.run_id || ""}</td><td></td>`;
      if (["queued", "running"].includes(j.status)) { const b = document.createElement("button"); b.textContent = "cancel"; b.onclick = () => api("POST", `/api/jobs/${j.id}/cancel`).then(refreshLists); tr.lastChild.append(b); }
      tb.append(tr);
    }
    const runs = await api("GET", "/api/runs?limit=30"), rb = $("#runs tbody"); rb.innerHTML = "";
    const ids = new Set(runs.map((r) => r.id)); for (const id of Array.from(S.selected)) if (!ids.has(id)) S.selected.delete(id); compareButton();
    for (const r of runs) {
      const tr = document.createElement("tr"), s = r.summary || {};
      const sum = Object.entries(s).filter(([k, v]) => typeof v === "number" || typeof v === "boolean").slice(0, 4).map(([k, v]) => `${k} ${fmt(v)}`).join(", ");
      tr.dataset.run = r.id;
      tr.innerHTML = `<td><input type="checkbox" class="rs-pick" title="select for Compare"></td><td>${r.id}</td><td>${r.kind}</td><td>${r.status}</td><td>${esc(refText(r.design))}</td><td>${esc(refText(r.path || r.scenario))}</td><td>${esc(sum)}</td><td></td>`;
      const cb = tr.querySelector(".rs-pick"); cb.checked = S.selected.has(r.id);
      cb.onchange = () => { if (cb.checked) S.selected.add(r.id); else S.selected.delete(r.id); compareButton(); };
      const b = document.createElement("button"); b.textContent = "slides"; b.onclick = () => openRun(r.id);
      const a = document.createElement("a"); a.href = `/api/runs/${r.id}/download`; a.textContent = " download ";
      const del = document.createElement("button"); del.textContent = "delete"; del.className = "rs-delete"; del.title = "delete this run and its result";
      del.onclick = () => { if (window.confirm(`Delete run ${r.id} (${r.kind})? Its result is lost; its design and path stay.`)) deleteRun(r.id); };
      tr.lastChild.append(b, a, del); rb.append(tr);
    }
  } catch (e) { /* the lists are informative */ }
}

// ---------------------------------------------------------------- charts (inline SVG)
// round ticks: a step of 1, 2 or 5 × 10^k giving about `want` intervals over [a, b]
function niceStep(a, b, want = 5) {
  const raw = (b - a) / want, p = Math.pow(10, Math.floor(Math.log10(raw))), f = raw / p;
  return (f <= 1 ? 1 : f <= 2 ? 2 : f <= 5 ? 5 : 10) * p;
}
function tickValues(a, b, step) {
  const out = [], i0 = Math.ceil(a / step - 1e-9), i1 = Math.floor(b / step + 1e-9);
  for (let i = i0; i <= i1; i++) out.push(Number((i * step).toPrecision(12)));
  return out;
}
// an inline SVG chart; `limits` = [{y, color, name}] horizontal limit lines (e.g. ±Tmax per motor),
// always inside the y range; the y range is widened to round ticks, x ticks are round inside it
function chart(svg, xs, series, xlabel, ylabel, limits = []) {
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height"), m = { l: 52, r: 10, t: 16, b: 28 };
  let x0 = Math.min(...xs), x1 = Math.max(...xs);
  const ys = series.flatMap((s) => s.y).filter(Number.isFinite).concat(limits.map((l) => l.y).filter(Number.isFinite));
  if (!xs.length || !ys.length) { svg.innerHTML = ""; return; }
  let y0 = Math.min(...ys), y1 = Math.max(...ys);
  if (series.some((s) => s.bars)) { y0 = Math.min(y0, 0); y1 = Math.max(y1, 0); }
  if (x1 === x0) x1 = x0 + 1; if (y1 === y0) { const d = Math.abs(y0) * 0.1 || 1; y1 += d; y0 -= d; }
  const ystep = niceStep(y0, y1); y0 = Math.floor(y0 / ystep + 1e-9) * ystep; y1 = Math.ceil(y1 / ystep - 1e-9) * ystep;
  const xstep = niceStep(x0, x1);
  const X = (v) => m.l + (v - x0) / (x1 - x0) * (W - m.l - m.r), Y = (v) => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  let h = `<rect x="${m.l}" y="${m.t}" width="${W - m.l - m.r}" height="${H - m.t - m.b}" fill="#0b0e13" stroke="#2b3340"/>`;
  for (const yv of tickValues(y0, y1, ystep))
    h += `<line x1="${m.l}" x2="${W - m.r}" y1="${Y(yv)}" y2="${Y(yv)}" stroke="#1c232e"/><text class="ytick" data-value="${yv}" x="${m.l - 4}" y="${Y(yv) + 4}" text-anchor="end">${yv}</text>`;
  for (const xv of tickValues(x0, x1, xstep))
    h += `<line x1="${X(xv)}" x2="${X(xv)}" y1="${H - m.b}" y2="${H - m.b + 3}" stroke="#3b4759"/><text class="xtick" data-value="${xv}" x="${X(xv)}" y="${H - m.b + 14}" text-anchor="middle">${xv}</text>`;
  for (const l of limits)
    h += `<line class="limit" data-value="${l.y}" data-name="${esc(l.name)}" x1="${m.l}" x2="${W - m.r}" y1="${Y(l.y).toFixed(2)}" y2="${Y(l.y).toFixed(2)}" stroke="${l.color}" stroke-width="1" stroke-dasharray="6 4" opacity="0.8"><title>${esc(l.name)}</title></line>`;
  if (y0 < 0 && y1 > 0) h += `<line x1="${m.l}" x2="${W - m.r}" y1="${Y(0)}" y2="${Y(0)}" stroke="#3b4759"/>`;
  series.forEach((s, k) => {
    const sx = s.x || xs, d = s.y.map((v, i) => `${i ? "L" : "M"}${X(sx[i]).toFixed(1)},${Y(v).toFixed(1)}`).join("");
    h += s.bars ? s.y.map((v, i) => `<line x1="${X(xs[i])}" x2="${X(xs[i])}" y1="${Y(0)}" y2="${Y(v)}" stroke="${s.color}" stroke-width="4"/>`).join("")
                : `<path class="series" data-name="${esc(s.name)}" d="${d}" fill="none" stroke="${s.color}" stroke-width="1.6"${s.dash ? ` stroke-dasharray="${s.dash}"` : ""}/>`;
    if (series.length <= 6) h += `<text x="${Math.max(m.l + 8, 4 + 7 * String(ylabel).length + 12) + 90 * k}" y="${m.t - 4}" style="fill:${s.color}">${s.name}</text>`;
  });
  h += `<text x="${W - m.r}" y="${H - 2}" text-anchor="end">${xlabel}</text><text x="4" y="${m.t - 4}">${ylabel}</text>`;
  svg.innerHTML = h;
}
const COLORS = ["#4fb3ff", "#ffc857", "#ff6bd6", "#5fd38d", "#c49bff", "#ff9f43"];

// ---------------------------------------------------------------- slides
$$("#slide-nav button").forEach((b) => b.addEventListener("click", () => showSlide(b.dataset.slide)));
$("#cmp-mag").addEventListener("change", () => { if (S.run && S.run.result) slideCompare(S.run, S.run.result); });
function showSlide(n) {
  $$("#slide-nav button").forEach((b) => b.classList.toggle("active", b.dataset.slide === String(n)));
  $$(".slide").forEach((s) => s.classList.toggle("active", s.id === "slide-" + n));
}
function refText(r) { return r ? `${r.name} v${r.version}` : ""; }
async function openRun(id) {
  const rec = await api("GET", `/api/runs/${id}`);
  S.run = rec; const res = rec.result || {};
  $("#sl-empty").style.display = "none";
  $("#sl-title").textContent = `Run ${rec.id} · ${rec.kind} · ${refText(rec.design)}${rec.path ? " · " + refText(rec.path) : ""}${rec.scenario ? " · " + refText(rec.scenario) : ""}`;
  showTab("slides");
  if (rec.kind === "pickplace") { slideStation(res); showSlide(4); return; }
  if (rec.kind === "study") { slideStudy(rec); showSlide(5); return; }
  slideDesign(rec, res); slideCompare(rec, res);
  $("#an-mp4-status").textContent = "";
  S.anim.t = 0; S.anim.playing = true; $("#an-play").textContent = "Pause";
  showSlide(2);
}
function slideDesign(rec, res) {
  const d = res.design || {}, u = res.units || {};
  let txt = `DESIGN DATA (${d.units || ""})\n\n link   length    mass  inertia      cg\n`;
  (d.link || []).forEach((l, i) => { txt += ` ${String(i + 1).padStart(4)} ${fmt(l.length).padStart(8)} ${fmt(l.mass).padStart(7)} ${fmt(l.inertia).padStart(8)} ${fmt(l.cg).padStart(7)}${l.torque_max ? "  Tmax " + l.torque_max : ""}\n`; });
  txt += `\ninitial θ (deg) ${(d.initial && d.initial.theta_deg || []).map((v) => fmt(v)).join(", ")}\nweb speed ${fmt(d.web && d.web.speed)} ${u.speed || ""}\n`;
  if (res.torque_model && Array.isArray(res.torque_model.x)) txt += `\nFourier X (${res.torque_model.x.length}):\n ${res.torque_model.x.map((v) => v.toFixed(4)).join(", ")}\n`;
  else if (res.torque_model && Array.isArray(res.torque_model.pieces)) {
    // a model in strokes between the path's corners: one Fourier model each, on its own clock;
    // a launch first (on the moving web from rest): constant torques that bring the tool to rest on the fabric
    const lift = res.torque_model.pieces[0].launch ? 1 : 0;
    txt += `\nFourier X in ${res.torque_model.pieces.length - lift} strokes (each on its own clock)${lift ? ", after a launch" : ""}:\n`;
    res.torque_model.pieces.forEach((p, i) => { txt += ` ${p.launch ? "launch" : i + 1 - lift}: t ${fmt(p.t_start)} + ${fmt(p.duration)} s, K=${p.terms}: ${p.x.map((v) => v.toFixed(4)).join(", ")}\n`; });
  }
  if (res.lap_time !== undefined) txt += `\n${res.method}\nlap time ${fmt(res.lap_time)} s, path length ${fmt(res.path_length)}\npeak |T| ${res.peak_torque.map((v) => fmt(v)).join(", ")} ${u.torque || ""}\n`;
  if (res.v_max !== undefined) txt += `V* = ${fmt(res.v_max)} ${u.speed || ""}, limited by ${res.limiting_motor.name} (${res.limiting_motor.kind})\n`;
  if (rec.cpu) txt += `\nCPU s: ${Object.entries(rec.cpu).map(([k, v]) => `${k} ${fmt(v, 3)}`).join(", ")}\n`;
  $("#sl-design").textContent = txt;
  const t = res.t || [], T = res.torque || [], th = res.theta_deg || [], names = res.torque_names || [];
  // the torque limits: ±Tmax per motor, from the run (its torque_max) or else the design's links
  const tmax = names.map((_, i) => (Array.isArray(res.torque_max) ? res.torque_max[i]
    : ((d.link || [])[i] || {}).torque_max));
  const limits = [];
  tmax.forEach((v, i) => { if (Number.isFinite(v) && v > 0) for (const sgn of [1, -1]) limits.push({ y: sgn * v, color: COLORS[i % 6], name: `${sgn > 0 ? "+" : "−"}Tmax ${names[i]} = ${fmt(sgn * v)} ${u.torque || ""}` }); });
  chart($("#ch-torque"), t, names.map((n, i) => ({ y: T.map((r) => r[i]), name: n, color: COLORS[i % 6] })), "t (s)", `torque (${u.torque || ""})`, limits);
  chart($("#ch-theta"), t, (th[0] || []).map((_, i) => ({ y: th.map((r) => r[i]), name: `θ${i + 1}`, color: COLORS[i % 6] })), "t (s)", "deg");
}
function slideCompare(rec, res) {
  const c = $("#cmp"), ctx = c.getContext("2d"), syn = res.synthesis;
  const a = res.anim || {}, R = Math.ceil((a.reach || 3.5) * 2) / 2, vp = viewport(c, R);
  ctx.clearRect(0, 0, c.width, c.height); gridLines(ctx, vp, R, 41);
  if (syn) {
    const D = syn.desired, G = syn.generated, E = syn.point_errors;
    // error magnified: each generated point drawn at D + m (G − D), so a 1 mm error shows
    const mag = Number($("#cmp-mag").value) || 1;
    const drawn = G.map((g, i) => D[i] ? [D[i][0] + mag * (g[0] - D[i][0]), D[i][1] + mag * (g[1] - D[i][1])] : g);
    S.cmp = { mag, drawn, px: drawn.map((p) => vp.toPx(p[0], p[1])) };
    poly(ctx, vp, D, "#4fb3ff", 1.5); dots(ctx, vp, D, "#4fb3ff", 3);
    poly(ctx, vp, drawn, "#ffc857", 1.5, [5, 3]); dots(ctx, vp, drawn, "#ffc857", 2.5);
    if (mag !== 1) for (let i = 0; i < drawn.length; i++) if (D[i]) poly(ctx, vp, [D[i], drawn[i]], "#ff6bd6", 1);
    ctx.fillStyle = "#7b8798"; ctx.fillText(mag === 1 ? "desired (blue) · generated (yellow)" :
      `generated drawn at desired + ${mag} × error (pink: the error ×${mag})`, 10, c.height - 10);
    $("#sl-error").innerHTML = `structural error <b id="structural-error">${syn.structural_error.toExponential(4)}</b> (initial ${syn.initial_error.toExponential(4)}), rms point error ${fmt(syn.position_rms)} ${syn.units.length}; ${syn.message}`;
    chart($("#ch-err"), E.map((_, i) => i), [{ y: E, name: `|generated − desired| (${syn.units.length})`, color: "#ff6bd6", bars: true }], "point", syn.units.length);
    $("#sl-errtable").textContent = "  k     time     XPU     XPG     YPU     YPG     err\n" + D.map((d, i) => G[i] ? `${String(i).padStart(3)} ${syn.times[i].toFixed(4).padStart(8)} ${d[0].toFixed(4).padStart(7)} ${G[i][0].toFixed(4).padStart(7)} ${d[1].toFixed(4).padStart(7)} ${G[i][1].toFixed(4).padStart(7)} ${E[i].toExponential(2)}` : "").join("\n");
  } else {
    poly(ctx, vp, a.desired, "#4fb3ff", 1.5); poly(ctx, vp, a.ee, "#ffc857", 1.5, [5, 3]);
    $("#sl-error").innerHTML = `exact plan: the end effector is on the desired path at every sample (inverse kinematics) — <span id="structural-error">no structural error</span>`;
    $("#ch-err").innerHTML = ""; $("#sl-errtable").textContent = "";
  }
}
// slide 2: the arm and the moving conveyor, with a clock
function frameAt(a, t) {
  const ts = a.t, n = ts.length; if (!n) return null;
  if (t <= ts[0]) return a.joints[0]; if (t >= ts[n - 1]) return a.joints[n - 1];
  let lo = 0, hi = n - 1; while (hi - lo > 1) { const m = (lo + hi) >> 1; if (ts[m] <= t) lo = m; else hi = m; }
  const w = (t - ts[lo]) / (ts[hi] - ts[lo]);
  return a.joints[lo].map((p, k) => [p[0] + w * (a.joints[hi][k][0] - p[0]), p[1] + w * (a.joints[hi][k][1] - p[1])]);
}
// the desired curve on the fabric? (a path with frame "web": its points are fabric coordinates at t = 0,
// as report/animation.desired_curve reads them)
function animOnWeb(rec) {
  const a = rec.result.anim || {};
  if (a.desired_on_web !== undefined) return !!a.desired_on_web;
  return rec.result.frame === "web" || !!(rec.path && rec.path.data && rec.path.data.frame === "web");
}
// times of the generated points (anim.ee): the stored ee_t, else the run's t when it matches, else even spacing
function eeTimes(rec) {
  const a = rec.result.anim, n = (a.ee || []).length;
  if (a.ee_t && a.ee_t.length === n) return a.ee_t;
  if (rec.result.t && rec.result.t.length === n) return rec.result.t;
  const T = a.t[a.t.length - 1]; return Array.from({ length: n }, (_, i) => T * i / Math.max(1, n - 1));
}
function drawAnim() {
  const rec = S.run; if (!rec || rec.kind === "pickplace" || !rec.result.anim) return;
  const a = rec.result.anim, c = $("#anim"), ctx = c.getContext("2d"), R = Math.ceil(a.reach * 2) / 2 + 0.5, vp = viewport(c, R);
  const T = a.t[a.t.length - 1], t = S.anim.t, v0 = a.web_speed || 0, tc = Math.min(t, T);
  // frame: "robot" — the robot's frame, the fabric moves by +v0 t; "fabric" — relative to the fabric:
  // the fabric stands still and the robot (its base and every joint) moves by −v0 t
  const fabric = $("#an-frame").value === "fabric", onWeb = animOnWeb(rec);
  const robotDy = fabric ? -v0 * tc : 0, fabricDy = fabric ? 0 : v0 * tc;
  const sh = (pts, dy) => pts.map((p) => [p[0], p[1] + dy]);
  S.anim.view = { frame: fabric ? "fabric" : "robot", t: tc, robotDy, fabricDy, onWeb, vp };
  ctx.clearRect(0, 0, c.width, c.height);
  // the conveyor (web): stripes displaced by the fabric's offset
  ctx.fillStyle = "#151b24"; ctx.fillRect(vp.toPx(1.0, 0)[0], 0, (R * 2 - 1.5) * vp.k, c.height);
  ctx.strokeStyle = "#243043";
  const off = ((fabricDy % 0.5) + 0.5) % 0.5;
  for (let y = -R - 0.5; y < R + 0.5; y += 0.5) { const [x1, py] = vp.toPx(1.0, y + off), [x2] = vp.toPx(R + 0.5, 0); ctx.beginPath(); ctx.moveTo(x1, py); ctx.lineTo(x2, py); ctx.stroke(); }
  ctx.fillStyle = "#7b8798";
  ctx.fillText(fabric ? `relative to the fabric (web ${fmt(v0)} ${rec.result.units ? rec.result.units.speed : ""}: the robot moves ↓)`
                      : `web ${fmt(v0)} ${rec.result.units ? rec.result.units.speed : ""} ↑`, vp.toPx(1.05, R)[0] - (fabric ? 120 : 0), 40);
  gridLines(ctx, vp, R, 2 * Math.round(R / 0.5) + 1);
  if ($("#an-overlay").checked) {
    // the desired curve: on the fabric (moves with it) for a web path, else fixed in the robot's frame
    const D = sh(a.desired, onWeb ? fabricDy : robotDy);
    poly(ctx, vp, D, "#4fb3ff", 1.2, [4, 3]); S.anim.view.desired = D;
    // the generated trace so far: ink on the fabric for a web path (ee − v0 t_k, then the fabric's
    // offset), else the tip's path in the robot's frame
    const et = eeTimes(rec), upto = et.findIndex((x) => x > tc), m = upto < 0 ? a.ee.length : Math.max(1, upto);
    const tr = a.ee.slice(0, m).map((p, k) => onWeb ? [p[0], p[1] - v0 * et[k] + fabricDy] : [p[0], p[1] + robotDy]);
    poly(ctx, vp, tr, "#ffc857", 1.8); S.anim.view.trace = tr;
  }
  const J = frameAt(a, t);
  if (J) {
    const pts = sh([[0, 0], ...J], robotDy); S.anim.view.joints = pts;
    ctx.lineCap = "round"; poly(ctx, vp, pts, "#d8dee9", 7); poly(ctx, vp, pts, "#5a6b85", 3); ctx.lineCap = "butt";
    dots(ctx, vp, pts.slice(0, -1), "#5fd38d", 5); dots(ctx, vp, [pts[pts.length - 1]], "#ff6b6b", 5);
  }
  $("#clock").textContent = `t = ${tc.toFixed(3)} s / ${T.toFixed(3)} s`;
  $("#an-scrub").value = Math.round(1000 * t / T);
}
$("#an-frame").addEventListener("change", drawAnim);
$("#an-play").addEventListener("click", () => { S.anim.playing = !S.anim.playing; $("#an-play").textContent = S.anim.playing ? "Pause" : "Play"; });
$("#an-speed").addEventListener("change", () => (S.anim.speed = Number($("#an-speed").value)));
$("#an-scrub").addEventListener("input", () => { if (!S.run || !S.run.result.anim) return; const a = S.run.result.anim; S.anim.t = a.t[a.t.length - 1] * $("#an-scrub").value / 1000; S.anim.playing = false; $("#an-play").textContent = "Play"; drawAnim(); });
$("#an-overlay").addEventListener("change", drawAnim);
// slide 4: the pick & place station, animated from its event log
function slideStation(res) {
  const s = res.summary;
  $("#pp-summary").textContent = `products ${s.products}, rejects ${s.rejects}, caught ${s.caught}, missed ${s.missed}\n` +
    Object.entries(s.missed_reasons).map(([k, v]) => `  missed (${k}): ${v}`).join("\n") +
    `\ncycle time mean ${fmt(s.cycle_time_mean)} s, max ${fmt(s.cycle_time_max)} s\narm utilisation ${(100 * s.utilisation).toFixed(1)} %\n` +
    `belt 1 slowed ${fmt(s.belt_slowdown_time)} s of ${fmt(s.duration)} s\nthroughput ${fmt(s.throughput)} products/s (nominal ${fmt(s.nominal_throughput)})\n` +
    `place: ${res.place.kind}${res.place.kind === "conveyor2" ? `, V2 = (${res.place.velocity.map((v) => fmt(v)).join(", ")})` : ""}\n\nevents (first 12):\n` +
    res.catches.slice(0, 12).map((c) => `  #${c.product}: start ${c.t_start.toFixed(2)}  grasp ${c.t_grasp.toFixed(2)} at y ${c.grasp_y.toFixed(2)}  released ${c.t_release_end.toFixed(2)}`).join("\n");
  S.pp.t = 0; S.pp.playing = true;
}
function beltS(segs, t) { let out = 0; for (const [t0, s0, v] of segs) if (t >= t0) out = s0 + v * (t - t0); return out; }
function drawStation() {
  const rec = S.run; if (!rec || rec.kind !== "pickplace") return;
  const r = rec.result, c = $("#station"), ctx = c.getContext("2d"), R = Math.ceil(r.reach * 2) / 2, vp = viewport(c, R, 0.8, 0);
  const t = S.pp.t, b = r.belt, d = b.direction, Sb = beltS(b.segments, t);
  ctx.clearRect(0, 0, c.width, c.height); gridLines(ctx, vp, R + 1, 2 * (R + 1) + 1); reachCircle(ctx, vp);
  // belt 1 with its work area and detector; conveyor 2 from the place point along V2
  const [bx] = vp.toPx(b.x, 0), w = 0.3 * vp.k;
  ctx.fillStyle = "#1d2633"; ctx.fillRect(bx - w / 2, 0, w, c.height);
  const [, ya] = vp.toPx(0, b.work_area[1]), [, yb] = vp.toPx(0, b.work_area[0]);
  ctx.fillStyle = "rgba(79,179,255,0.10)"; ctx.fillRect(bx - w / 2, ya, w, yb - ya);
  const [, yd] = vp.toPx(0, b.detect_y); ctx.strokeStyle = "#ffc857"; ctx.beginPath(); ctx.moveTo(bx - w, yd); ctx.lineTo(bx + w, yd); ctx.stroke();
  const P = r.place.position, V = r.place.velocity, sp = Math.hypot(V[0], V[1]) || 1;
  if (r.place.kind === "conveyor2") poly(ctx, vp, [[P[0] - 0.3 * V[0] / sp, P[1] - 0.3 * V[1] / sp], [P[0] + 3 * V[0] / sp, P[1] + 3 * V[1] / sp]], "#2c3a4d", 0.25 * vp.k);
  else dots(ctx, vp, [P], "#2c3a4d", 0.2 * vp.k);
  // items: on belt 1 until grasped, in the gripper until released, then on conveyor 2
  const caught = new Map(r.catches.map((e) => [e.product, e])), missed = new Set(r.missed_list.map((m) => m.product));
  const J = r.arm_path ? frameAt(r.arm_path, t) || r.home_joints : r.home_joints, ee = J[J.length - 1];
  r.products.S.forEach((Sk, k) => {
    const y = b.detect_y + d * (Sb - Sk); if (Sb < Sk) return;
    const rej = r.products.reject[k], e = caught.get(k);
    let p = [b.x, y];
    if (e && t >= e.t_grasp) {
      if (t < e.t_release_start) p = ee;
      else { const dt = t - e.t_release_start; p = [P[0] + V[0] * dt, P[1] + V[1] * dt]; if (dt > 4) return; }
    } else if (Math.abs(y) > R + 1) return;
    ctx.fillStyle = rej ? (missed.has(k) ? "#ff6b6b" : "#ff9f43") : "#5fd38d";
    const [px, py] = vp.toPx(p[0], p[1]); ctx.fillRect(px - 5, py - 5, 10, 10);
  });
  const pts = [[0, 0], ...J]; ctx.lineCap = "round"; poly(ctx, vp, pts, "#d8dee9", 6); ctx.lineCap = "butt"; dots(ctx, vp, pts, "#5fd38d", 4);
  ctx.fillStyle = "#7b8798"; ctx.fillText("belt 1", bx - 16, 14); ctx.fillText("green: good · orange: reject · red: missed", 10, c.height - 10);
  $("#pp-clock").textContent = `t = ${t.toFixed(2)} s`;
}
$("#pp-play").addEventListener("click", () => { S.pp.playing = !S.pp.playing; $("#pp-play").textContent = S.pp.playing ? "Pause" : "Play"; });
$("#pp-speed").addEventListener("change", () => (S.pp.speed = Number($("#pp-speed").value)));
function tick(now) {
  for (const A of [S.anim, S.pp]) { if (A.last !== null && A.playing) A.t += (now - A.last) / 1000 * A.speed; A.last = now; }
  if (S.run && S.run.kind !== "pickplace" && S.run.result.anim) {
    const T = S.run.result.anim.t[S.run.result.anim.t.length - 1];
    if (S.anim.t > T + 0.5) S.anim.t = 0;             // loop, with a short rest at the end
    if ($("#slide-2").classList.contains("active")) drawAnim();
  }
  if (S.run && S.run.kind === "pickplace") {
    const last = S.run.result.arm_path ? S.run.result.arm_path.t[S.run.result.arm_path.t.length - 1] : 10;
    if (S.pp.t > Math.min(last + 1, 60)) S.pp.t = 0;
    if ($("#slide-4").classList.contains("active")) drawStation();
  }
  requestAnimationFrame(tick);
}

// ---------------------------------------------------------------- the page's state survives a reload
const STATE_KEY = "robopt.page.v1";
const RUN_INPUTS = ["ru-kind", "ru-segments", "ru-guess", "ru-starts", "ru-tmax", "ru-speed", "ru-ramp", "ru-products", "ru-seed", "ru-study", "ru-workers"];
function rememberNow() {
  if (!S.ready) return;
  try {
    const raw = {}; for (const inp of $$("#pa-fields [name]")) raw[inp.name] = inp.value;
    const run = {}; for (const id of RUN_INPUTS) run[id] = $("#" + id).value;
    localStorage.setItem(STATE_KEY, JSON.stringify({
      tab: S.tab || "sketch", design: readDesign(), path: S.path, pathName: S.pathName,
      pathForm: { type: $("#pa-type").value, frame: $("#pa-frame").value, raw, name: $("#pa-name").value, preset: $("#pa-preset").value },
      sketch: { polylines: S.sketch.polylines, name: $("#sk-name").value, curve: $("#sk-curve").value, frame: $("#sk-frame").value }, run,
      scenario: { raw: Object.fromEntries($$("#sc-form [data-field]").map((i) => [i.dataset.field, i.value])), name: $("#sc-name").value } }));
  } catch (e) { /* storage full or disabled: the page still works, it just forgets */ }
}
function restored() {
  try { return JSON.parse(localStorage.getItem(STATE_KEY) || "null"); } catch (e) { return null; }
}
const remember = debounce(rememberNow, 200);
window.addEventListener("beforeunload", rememberNow);
// ---------------------------------------------------------------- open saved designs and paths
async function refreshSaved() {
  for (const [kind, sel] of [["designs", "#de-open"], ["paths", "#pa-open"], ["scenarios", "#sc-open"]]) {
    try {
      const rows = await api("GET", `/api/${kind}`), el = $(sel), keep = el.value;
      el.innerHTML = '<option value="">—</option>';
      for (const r of rows) { const o = new Option(`${r.name} (v${r.version})`, String(r.id)); o.dataset.name = r.name; el.append(o); }
      el.value = keep; if (el.value !== keep) el.value = "";
    } catch (e) { /* the list is a convenience */ }
  }
}
$("#de-open").addEventListener("change", async () => {
  const id = $("#de-open").value; if (!id) return;
  try { const r = await api("GET", `/api/designs/${id}`); buildDesignForm({ ...r.data, name: r.name }); status($("#de-status"), `opened design ${r.id} “${r.name}” v${r.version}`, "ok"); }
  catch (e) { status($("#de-status"), e.message, "bad"); }
});
$("#pa-open").addEventListener("change", async () => {
  const id = $("#pa-open").value; if (!id) return;
  try {
    const r = await api("GET", `/api/paths/${id}`), d = r.data;
    $("#pa-name").value = r.name; $("#pa-preset").value = "";
    if (d.polylines) { S.sketch.polylines = d.polylines.map((p) => p.map((q) => [q[0], q[1]])); $("#sk-name").value = r.name; $("#sk-frame").value = d.frame === "web" ? "web" : "absolute"; drawSketch(); }
    else if (PATH_FIELDS[d.type]) { $("#pa-type").value = d.type; $("#pa-frame").value = d.frame || "absolute"; buildPathForm(d); }
    S.path = d; S.pathName = `${r.name} v${r.version}`; updateCurrent(); updateStart(); remember();
    status($("#pa-status"), `opened path ${r.id} “${r.name}” v${r.version}; it is the desired path now`, "ok");
  } catch (e) { status($("#pa-status"), e.message, "bad"); }
});

// ---------------------------------------------------------------- saved names: rename, duplicate, delete
// (designs, paths, scenarios: every version of the selected name; the store keeps the versions)
for (const box of $$(".saved-ops")) {
  box.addEventListener("click", async (e) => {
    const op = e.target.dataset && e.target.dataset.op; if (!op) return;
    e.preventDefault();
    const kind = box.dataset.kind, sel = $(box.dataset.select), el = $(box.dataset.status);
    const opt = sel.selectedOptions[0], name = opt && opt.dataset.name, input = box.querySelector(".newname");
    if (!name) { status(el, `choose a saved ${kind.slice(0, -1)} under “open saved” first`, "bad"); return; }
    const body = { name };
    if (op !== "delete") {
      const nn = input.value.trim();
      if (!nn) { input.classList.add("invalid"); status(el, `new name: type the ${op === "rename" ? "new" : "copy's"} name`, "bad"); return; }
      body.new_name = nn;
    }
    input.classList.remove("invalid");
    try {
      const r = await api("POST", `/api/${kind}/${op}`, body);
      await refreshSaved();
      sel.value = op === "delete" ? "" : String(r.id);
      if (op === "rename" && kind === "designs" && $("#de-name").value.trim() === name) { $("#de-name").value = r.name; validateDesign(); }
      if (op === "rename" && kind === "scenarios" && $("#sc-name").value.trim() === name) { $("#sc-name").value = r.name; updateCurrent(); }
      // the message last: everything it reports is done
      if (op === "delete") status(el, `deleted “${name}” (${r.deleted_versions} version(s))`, "ok");
      else { input.value = ""; status(el, `${op === "rename" ? "renamed" : "duplicated"} “${name}” → “${r.name}”`, "ok"); }
    } catch (err) {
      if (err.data && err.data.field === "new_name") input.classList.add("invalid");
      status(el, err.message, "bad");
    }
  });
}

// ---------------------------------------------------------------- unit changes convert the values
S.units = "ft-slug-s";
async function changeUnits() {
  const to = $("#de-units").value, from = S.units, el = $("#de-units-status");
  if (to === from) return;
  const d = readDesign(); d.units = from;
  try {
    const r = await api("POST", "/api/designs/convert", { design: d, units: to });
    buildDesignForm(r.design);
    status(el, `converted from ${from} to ${to}: lengths ×${fmt(r.factors.length, 6)}, masses ×${fmt(r.factors.mass, 6)}, inertias ×${fmt(r.factors.inertia, 6)}, torques ×${fmt(r.factors.torque, 6)}`, "ok");
  } catch (e) {
    $("#de-units").value = from; formUnits();
    status(el, `units not changed: fix the design first (${e.message})`, "bad");
  }
}

// ---------------------------------------------------------------- pick & place scenario editor
// [field, kind, label]; kinds: num, vec (x, y), list (numbers), text, select:a|b, optnum (may be empty)
const SC_FIELDS = [
  ["Arm", [["arm.torque_max", "list", "torque_max (one or per motor)"], ["arm.elbow", "select:1|-1", "elbow"],
           ["arm.home", "vec", "home (x, y)"], ["arm.payload", "num", "payload (mass)"]]],
  ["Belt 1", [["belt.x", "num", "x (line of the belt)"], ["belt.direction", "select:+y|-y", "direction"],
              ["belt.speed", "num", "speed V1"], ["belt.work_area", "vec", "work_area (y_min, y_max)"],
              ["belt.detect", "optnum", "detect (y of the sensor)"], ["belt.policy", "select:slow|none", "policy"],
              ["belt.slow_levels", "list", "slow_levels (fractions of V1)"], ["belt.acceleration", "optnum", "acceleration (optional)"]]],
  ["Grasp and release", [["grasp.dwell", "num", "grasp dwell (s)"], ["release.dwell", "num", "release dwell (s)"]]],
  ["Place", [["place", "select:conveyor2|bin", "place on"], ["bin.position", "vec", "bin position (x, y)"],
             ["conveyor2.position", "vec", "conveyor 2 position (x, y)"], ["conveyor2.speed", "num", "conveyor 2 speed V2"],
             ["conveyor2.angle_deg", "num", "V2 angle to belt 1 (deg)"]]],
  ["Stream", [["stream.rate", "num", "rate (products/s at V1)"], ["stream.jitter", "num", "jitter (fraction)"],
              ["stream.reject_probability", "num", "reject_probability (reject rate)"], ["stream.seed", "int", "seed"],
              ["stream.products", "int", "products"]]],
  ["", [["description", "text", "description"]]],
];
function getPath(o, f) { return f.split(".").reduce((a, k) => (a && typeof a === "object" ? a[k] : undefined), o); }
function buildScenarioForm(sc) {
  const f = $("#sc-form"); f.innerHTML = "";
  const bin = sc && sc.bin !== undefined;
  for (const [title, fields] of SC_FIELDS) {
    const fs = document.createElement("fieldset"); if (title) { const lg = document.createElement("legend"); lg.textContent = title; fs.append(lg); }
    for (const [field, kind, label] of fields) {
      const lab = document.createElement("label"); lab.textContent = label; lab.dataset.for = field;
      let inp, v = field === "place" ? (bin ? "bin" : "conveyor2") : getPath(sc || {}, field);
      if (kind.startsWith("select:")) {
        inp = document.createElement("select");
        for (const o of kind.slice(7).split("|")) inp.append(new Option(o, o));
        inp.value = v === undefined ? inp.options[0].value : String(v);
      } else {
        inp = document.createElement("input");
        inp.value = v === undefined || v === null ? "" : (Array.isArray(v) ? v.join(", ") : String(v));
      }
      inp.dataset.field = field; inp.dataset.kind = kind; inp.name = field;
      const err = document.createElement("span"); err.className = "err"; err.dataset.err = field;
      lab.append(inp, err); fs.append(lab);
    }
    f.append(fs);
  }
  placeFields(); checkScenario();
}
function placeFields() {
  const k = ($("#sc-form [data-field='place']") || {}).value;
  for (const lab of $$("#sc-form label")) {
    const f = lab.dataset.for || "";
    if (f.startsWith("bin.")) lab.style.display = k === "bin" ? "" : "none";
    if (f.startsWith("conveyor2.")) lab.style.display = k === "conveyor2" ? "" : "none";
  }
}
// the form -> the scenario's tables; numbers the browser cannot read are listed (all at once)
function readScenario() {
  const sc = {}, bad = [];
  const put = (field, v) => { const ks = field.split("."); let o = sc; for (const k of ks.slice(0, -1)) o = (o[k] = o[k] || {}); o[ks[ks.length - 1]] = v; };
  const place = $("#sc-form [data-field='place']").value;
  for (const inp of $$("#sc-form [data-field]")) {
    const field = inp.dataset.field, kind = inp.dataset.kind, t = inp.value.trim();
    if (field === "place") continue;
    if ((field.startsWith("bin.") && place !== "bin") || (field.startsWith("conveyor2.") && place !== "conveyor2")) continue;
    if (kind === "text") { if (t) put(field, inp.value); continue; }
    if (kind.startsWith("select:")) { put(field, field === "arm.elbow" ? Number(t) : t); continue; }
    if (t === "") { if (kind !== "optnum") bad.push({ field, message: `${field}: is required` }); continue; }
    const parts = t.split(",").map((x) => x.trim()), nums = parts.map(Number);
    if (nums.some((x) => !Number.isFinite(x)) || parts.some((x) => x === "")) { bad.push({ field, message: `${field}: must be ${kind === "vec" || kind === "list" ? "numbers separated by commas" : "a number"}` }); continue; }
    if (kind === "vec") { if (nums.length !== 2) { bad.push({ field, message: `${field}: must be two numbers (x, y)` }); continue; } put(field, nums); }
    else if (kind === "list") put(field, field === "arm.torque_max" && nums.length === 1 ? nums[0] : nums);
    else if (nums.length !== 1) bad.push({ field, message: `${field}: must be one number` });
    else if (kind === "int" && !Number.isInteger(nums[0])) bad.push({ field, message: `${field}: must be an integer` });
    else put(field, nums[0]);
  }
  return { scenario: sc, bad };
}
S.scenario = null; S.forms.scenario = "being checked";
const checkScenarioNow = debounce(async () => {
  const { scenario, bad } = readScenario(), el = $("#sc-status"), seen = JSON.stringify(scenario);
  markErrors("#sc-form", null);
  for (const b of bad) markMore("#sc-form", { field: b.field, allowed: b.message.split(": ").slice(1).join(": ") });
  if (bad.length) {
    S.forms.scenario = bad.map((b) => b.message).join("; "); S.scenario = null;
    status(el, `fix the ${bad.length} field(s) marked in red`, "bad"); $("#sc-info").textContent = bad.map((b) => b.message).join("\n");
    updateStart(); return;
  }
  try {
    const r = await api("POST", "/api/scenarios/validate", { scenario, design: S.design || undefined });
    if (JSON.stringify(readScenario().scenario) !== seen) return;
    S.scenario = scenario; S.forms.scenario = null;
    status(el, `valid: place on ${r.place}, belt 1 at ${fmt(r.belt_speed)} ${r.units.speed}, ${r.products} products in the file`, "ok");
    $("#sc-info").textContent = ""; remember();
  } catch (e) {
    if (JSON.stringify(readScenario().scenario) !== seen) return;
    S.scenario = null; S.forms.scenario = e.message;
    if (!markErrors("#sc-form", e.data) && e.data && e.data.field === "bin/conveyor2") markMore("#sc-form", { field: "place", allowed: e.data.allowed });
    status(el, e.message, "bad"); $("#sc-info").textContent = e.message;
  }
  updateStart(); updateCurrent();
}, 150);
function checkScenario() { S.forms.scenario = "being checked"; updateStart(); checkScenarioNow(); }
$("#sc-form").addEventListener("input", (e) => { if (e.target.dataset.field === "place") placeFields(); checkScenario(); });
$("#sc-form").addEventListener("change", (e) => { if (e.target.dataset.field === "place") placeFields(); checkScenario(); });
$("#sc-preset").addEventListener("change", () => { const d = S.examples.scenarios[$("#sc-preset").value]; if (d) { buildScenarioForm(d); $("#sc-name").value = ""; } });
$("#sc-name").addEventListener("input", () => { remember(); updateCurrent(); });
$("#sc-open").addEventListener("change", async () => {
  const id = $("#sc-open").value; if (!id) return;
  try { const r = await api("GET", `/api/scenarios/${id}`); buildScenarioForm(r.data); $("#sc-name").value = r.name; $("#sc-preset").value = "";
        status($("#sc-status"), `opened scenario ${r.id} “${r.name}” v${r.version}`, "ok"); updateCurrent(); }
  catch (e) { status($("#sc-status"), e.message, "bad"); }
});
$("#sc-save").addEventListener("click", async (e) => {
  e.preventDefault();
  const { scenario, bad } = readScenario();
  if (bad.length) { status($("#sc-status"), "fix first: " + bad.map((b) => b.message).join("; "), "bad"); return; }
  try { const r = await api("POST", "/api/scenarios", { scenario, design: S.design || undefined, name: $("#sc-name").value.trim() || undefined });
        $("#sc-name").value = r.name; await refreshSaved(); $("#sc-open").value = String(r.id);
        status($("#sc-status"), `saved as scenario ${r.id} “${r.name}” v${r.version}`, "ok"); updateCurrent(); }
  catch (err) { markErrors("#sc-form", err.data); status($("#sc-status"), err.message, "bad"); }
});

// ---------------------------------------------------------------- runs: select, delete, compare
S.selected = new Set();
function compareButton() { $("#rs-compare").disabled = S.selected.size < 2; $("#rs-compare").textContent = `Compare selected (${S.selected.size})`; }
async function deleteRun(id) {
  try { await api("DELETE", `/api/runs/${id}`); S.selected.delete(id); status($("#rs-status"), `deleted run ${id}`, "ok"); }
  catch (e) { status($("#rs-status"), e.message, "bad"); }
  compareButton(); refreshLists();
}
const DASHES = ["", "6 4", "2 3", "8 3 2 3"];
$("#rs-compare").addEventListener("click", async () => {
  const ids = Array.from(S.selected).sort((a, b) => a - b);
  try { const r = await api("POST", "/api/runs/compare", { ids }); showCompare(r); }
  catch (e) { status($("#rs-status"), e.message, "bad"); }
});
function showCompare(r) {
  S.compare = r; $("#compare").style.display = "";
  const V = r.views;
  $("#cp-title").textContent = `Compare ${V.map((v) => "run " + v.id).join(", ")}`;
  // key figures side by side: one row per figure, one column per run
  const keys = []; for (const v of V) for (const f of v.figures) if (!keys.some((k) => k.key === f.key)) keys.push(f);
  $("#cp-figures thead").innerHTML = `<tr><th>figure</th>${V.map((v, i) => `<th style="color:${COLORS[i % 6]}">${esc(v.label)}</th>`).join("")}</tr>`;
  $("#cp-figures tbody").innerHTML = keys.map((k) => `<tr data-key="${esc(k.key)}"><td>${esc(k.label)}${k.unit ? " (" + esc(k.unit) + ")" : ""}</td>` +
    V.map((v) => { const f = v.figures.find((x) => x.key === k.key); return `<td>${f ? esc(typeof f.value === "number" ? fmt(f.value, 6) : f.value) : "—"}</td>`; }).join("") + "</tr>").join("");
  // the torque curves overlaid: colour = run, dash = motor
  const series = [], limits = [];
  let xs = null;
  V.forEach((v, i) => {
    if (!v.curves) return;
    const c = v.curves;
    c.torque_names.forEach((nm, m) => series.push({ x: c.t, y: c.torque.map((row) => row[m]), name: `${v.id}:${nm}`, color: COLORS[i % 6], dash: DASHES[m % 4] }));
    xs = xs ? xs.concat(c.t) : c.t.slice();
  });
  const unit = (V.find((v) => v.curves) || { units: {} }).units.torque || "";
  if (series.length) chart($("#cp-torque"), xs, series, "t (s)", `torque (${unit})`, limits); else $("#cp-torque").innerHTML = "";
  // the end-effector paths overlaid
  const c = $("#cp-paths"), ctx = c.getContext("2d"), all = V.flatMap((v) => (v.path.ee || []).concat(v.path.desired || []));
  ctx.clearRect(0, 0, c.width, c.height);
  if (all.length) {
    const xs2 = all.map((p) => p[0]), ys2 = all.map((p) => p[1]);
    const cx = (Math.min(...xs2) + Math.max(...xs2)) / 2, cy = (Math.min(...ys2) + Math.max(...ys2)) / 2;
    const R = 0.55 * Math.max(Math.max(...xs2) - Math.min(...xs2), Math.max(...ys2) - Math.min(...ys2), 1e-6);
    const vp = viewport(c, R, cx, cy);
    V.forEach((v, i) => { if (v.path.desired) poly(ctx, vp, v.path.desired, COLORS[i % 6], 1, [3, 3]); if (v.path.ee) poly(ctx, vp, v.path.ee, COLORS[i % 6], 2.2); });
  }
  $("#cp-differ tbody").innerHTML = r.differ.slice(0, 200).map((k) => `<tr><td>${esc(k)}</td>${r.fields[k].map((x) => `<td>${esc(typeof x === "number" ? fmt(x, 6) : JSON.stringify(x))}</td>`).join("")}</tr>`).join("");
}

// ---------------------------------------------------------------- slide 5: a design study's Pareto front
function slideStudy(rec) {
  const res = rec.result || {}, objs = res.objectives || [], rows = (res.table || []), sx = $("#st-x"), sy = $("#st-y");
  S.study = { rec, res };
  for (const sel of [sx, sy]) { const keep = sel.value; sel.innerHTML = ""; for (const o of objs) sel.append(new Option(`${o.name} (${o.unit}, ${o.sense})`, o.name)); if (objs.some((o) => o.name === keep)) sel.value = keep; }
  if (objs.length > 1 && sx.value === sy.value) sy.value = objs[1].name;
  drawPareto();
  const best = res.best;
  $("#st-summary").textContent = `study ${res.study}: ${res.evaluated} designs evaluated, ${res.failed} failed, ${res.infeasible} infeasible; ` +
    `Pareto front ${(res.pareto || []).length} designs (${res.method ? res.method.kind : ""})\n` +
    objs.map((o) => `  ${o.name} [${o.unit}] ${o.sense}imise: ${o.description}`).join("\n") +
    (best ? `\n\nchosen (best by ${best.select}):\n  ${Object.entries(best.design).map(([k, v]) => `${k} = ${fmt(v, 6)}`).join("\n  ")}\n  ` +
            objs.map((o) => `${o.name} = ${fmt(best.objectives[o.name], 6)} ${o.unit}`).join("\n  ") : "\n\nno feasible design: nothing chosen");
  $("#st-open").disabled = !best;
}
function drawPareto() {
  if (!S.study) return;
  const { res } = S.study, svg = $("#st-pareto"), ox = $("#st-x").value, oy = $("#st-y").value;
  const objs = res.objectives || [], ux = (objs.find((o) => o.name === ox) || {}).unit || "", uy = (objs.find((o) => o.name === oy) || {}).unit || "";
  const W = +svg.getAttribute("width"), H = +svg.getAttribute("height"), m = { l: 60, r: 14, t: 16, b: 34 };
  const ok = (res.table || []).filter((r) => Number.isFinite(r[ox]) && Number.isFinite(r[oy]));
  const front = new Set((res.pareto || []).map((p) => p.key)), bestJ = res.best ? JSON.stringify(res.best.design) : null;
  const bestKey = ((res.pareto || []).find((p) => JSON.stringify(p.design) === bestJ) || {}).key;
  S.study.points = ok.map((r) => ({ key: r.key, x: r[ox], y: r[oy], pareto: front.has(r.key), best: r.key === bestKey }));
  if (!ok.length) { svg.innerHTML = `<text x="20" y="40">no feasible design to plot</text>`; return; }
  let x0 = Math.min(...ok.map((r) => r[ox])), x1 = Math.max(...ok.map((r) => r[ox])), y0 = Math.min(...ok.map((r) => r[oy])), y1 = Math.max(...ok.map((r) => r[oy]));
  if (x1 === x0) { x0 -= Math.abs(x0) * 0.1 || 1; x1 += Math.abs(x1) * 0.1 || 1; } if (y1 === y0) { y0 -= Math.abs(y0) * 0.1 || 1; y1 += Math.abs(y1) * 0.1 || 1; }
  const xs = niceStep(x0, x1), ys = niceStep(y0, y1);
  x0 = Math.floor(x0 / xs) * xs; x1 = Math.ceil(x1 / xs) * xs; y0 = Math.floor(y0 / ys) * ys; y1 = Math.ceil(y1 / ys) * ys;
  const X = (v) => m.l + (v - x0) / (x1 - x0) * (W - m.l - m.r), Y = (v) => H - m.b - (v - y0) / (y1 - y0) * (H - m.t - m.b);
  let h = `<rect x="${m.l}" y="${m.t}" width="${W - m.l - m.r}" height="${H - m.t - m.b}" fill="#0b0e13" stroke="#2b3340"/>`;
  for (const v of tickValues(y0, y1, ys)) h += `<line x1="${m.l}" x2="${W - m.r}" y1="${Y(v)}" y2="${Y(v)}" stroke="#1c232e"/><text x="${m.l - 4}" y="${Y(v) + 4}" text-anchor="end">${v}</text>`;
  for (const v of tickValues(x0, x1, xs)) h += `<text x="${X(v)}" y="${H - m.b + 14}" text-anchor="middle">${v}</text>`;
  const fr = S.study.points.filter((p) => p.pareto).sort((a, b) => a.x - b.x);
  if (fr.length > 1) h += `<path d="${fr.map((p, i) => `${i ? "L" : "M"}${X(p.x).toFixed(1)},${Y(p.y).toFixed(1)}`).join("")}" fill="none" stroke="#ff6bd6" stroke-dasharray="4 3"/>`;
  for (const p of S.study.points)
    h += `<circle class="pt${p.pareto ? " pareto" : ""}${p.best ? " best" : ""}" data-key="${p.key}" cx="${X(p.x).toFixed(2)}" cy="${Y(p.y).toFixed(2)}" r="${p.best ? 7 : p.pareto ? 5 : 3.5}" fill="${p.best ? "#ffc857" : p.pareto ? "#ff6bd6" : "#4fb3ff"}" opacity="${p.pareto ? 1 : 0.6}"><title>${esc(p.key)}: ${fmt(p.x, 5)} ${esc(ux)}, ${fmt(p.y, 5)} ${esc(uy)}</title></circle>`;
  h += `<text x="${W - m.r}" y="${H - 4}" text-anchor="end">${esc(ox)} (${esc(ux)})</text><text x="4" y="${m.t - 4}">${esc(oy)} (${esc(uy)})</text>`;
  h += `<text x="${m.l + 8}" y="${m.t + 14}" style="fill:#ff6bd6">● Pareto front</text><text x="${m.l + 120}" y="${m.t + 14}" style="fill:#ffc857">● chosen</text><text x="${m.l + 200}" y="${m.t + 14}" style="fill:#4fb3ff">● other feasible</text>`;
  svg.innerHTML = h;
}
$("#st-x").addEventListener("change", drawPareto);
$("#st-y").addEventListener("change", drawPareto);
// the chosen design (the study's best.toml, saved in the store by the web job) -> the design form
$("#st-open").addEventListener("click", async () => {
  const { rec, res } = S.study || {}, el = $("#st-status");
  if (!rec) return;
  const name = `${res.study} best (run ${rec.id})`;
  try {
    const row = (await api("GET", "/api/designs")).find((d) => d.name === name);
    if (!row) { status(el, `the chosen design “${name}” is not in the store (a study run from the CLI writes it to best.toml)`, "bad"); return; }
    const d = await api("GET", `/api/designs/${row.id}`);
    buildDesignForm(d.data); showTab("design");
    status($("#de-status"), `opened the study's chosen design “${name}” (design ${d.id})`, "ok");
  } catch (e) { status(el, e.message, "bad"); }
});

// ---------------------------------------------------------------- MP4 of the run's animation (a job in a worker process)
$("#an-mp4").addEventListener("click", async () => {
  const rec = S.run, el = $("#an-mp4-status"); if (!rec) return;
  try {
    const j = await api("POST", "/api/jobs", { kind: "animation", params: { run_id: rec.id } });
    S.mp4 = { job: j.id, run: rec.id, status: j.status }; status(el, `making the MP4 (job ${j.id})…`, "busy");
    const es = new EventSource(`/api/jobs/${j.id}/events`);
    es.addEventListener("end", (ev) => {
      es.close(); const e = JSON.parse(ev.data); S.mp4.status = e.status;
      if (e.status === "done") {
        el.innerHTML = `<a id="an-mp4-link" href="/api/runs/${rec.id}/animation.mp4" download>download robopt-run-${rec.id}.mp4</a> (${fmt(e.summary.bytes / 1024, 3)} kB, ${e.summary.frames} frames at ${e.summary.fps} fps)`;
        el.className = "status ok";
      } else status(el, `MP4 ${e.status}` + (e.error ? `: ${e.error.message}` : ""), "bad");
    });
  } catch (e) { status(el, e.message, "bad"); }
});

// ---------------------------------------------------------------- start
(async function init() {
  S.examples = await api("GET", "/api/examples");
  for (const k of Object.keys(S.examples.designs)) $("#de-preset").append(new Option(k, k));
  for (const k of Object.keys(S.examples.paths)) $("#pa-preset").append(new Option(k, k));
  for (const k of Object.keys(S.examples.scenarios)) $("#sc-preset").append(new Option(k, k));
  buildScenarioForm(S.examples.scenarios.pickplace || {});
  if (S.examples.studies && S.examples.studies.study) $("#ru-study").value = S.examples.studies.study;
  const st = restored();
  if (st && st.design && Array.isArray(st.design.link)) {
    buildDesignForm(st.design);
    const pf = st.pathForm || {};
    if (PATH_FIELDS[pf.type]) {
      $("#pa-type").value = pf.type; $("#pa-frame").value = pf.frame || "absolute"; buildPathForm();
      for (const inp of $$("#pa-fields [name]")) if (pf.raw && pf.raw[inp.name] !== undefined) inp.value = pf.raw[inp.name];
      $("#pa-name").value = pf.name || ""; if (pf.preset && S.examples.paths[pf.preset]) $("#pa-preset").value = pf.preset;
      previewPath();
    } else buildPathForm();
    S.path = st.path || null; S.pathName = st.pathName || "";
    if (st.sketch) { S.sketch.polylines = st.sketch.polylines || []; $("#sk-name").value = st.sketch.name || "sketch"; if (st.sketch.curve) $("#sk-curve").value = st.sketch.curve; if (st.sketch.frame) $("#sk-frame").value = st.sketch.frame; }
    for (const id of RUN_INPUTS) if (st.run && st.run[id] !== undefined && st.run[id] !== "") $("#" + id).value = st.run[id];
    if (st.scenario && st.scenario.raw) {
      for (const inp of $$("#sc-form [data-field]")) if (st.scenario.raw[inp.dataset.field] !== undefined) inp.value = st.scenario.raw[inp.dataset.field];
      $("#sc-name").value = st.scenario.name || ""; placeFields(); checkScenario();
    }
  } else {
    buildDesignForm(S.examples.designs["thesis-1984"]);
    const ell = S.examples.paths.ellipse;
    if (ell) { $("#pa-preset").value = "ellipse"; $("#pa-type").value = "ellipse"; buildPathForm(ell); S.path = ell; S.pathName = "ellipse (thesis)"; }
    else buildPathForm();
  }
  showParams(); skGrid(); drawSketch(); updateCurrent(); refreshLists(); refreshSaved(); updateStart();
  S.ready = true;
  if (st && st.tab) showTab(st.tab);
  requestAnimationFrame(tick);
})();
