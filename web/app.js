// The page of `teleop view` (docs/view.md): one Foxglove WebSocket subscription to the view's
// JSON frame (/teleop_view/frame, ~30 Hz), figure 4 and the scene on plain canvases, time plots
// with uPlot (served from tools/js/node_modules, no CDN), controls as HTTP POSTs that the view
// publishes as the CLI's FixtureCommand / SlaveCommand / Trajectory (a file of the view's
// --trajectories folder, picked by name). Dragging on the scene (mouse or touch) pulls the
// simulated master through a spring, and the clutch button holds its clutch (POST /api/pointer at
// ~60 Hz while either is held, docs/view.md).
import { connectFoxglove } from "./foxglove.js";

const viz = { frames: 0, last: null, connected: false, plots: false, plotted: [] };
window.__viz = viz;
const $ = (id) => document.getElementById(id);
const decoder = new TextDecoder();
const WINDOW_S = 20;

function badge(el, text, kind) {
  el.textContent = text;
  el.className = "badge" + (kind ? " " + kind : "");
}

// ---- figure 4: v_d and the speed along the path over s, the current lap ----
const lap = []; // [s, v_d, v_along]
function drawFig4() {
  const c = $("fig4"), g = c.getContext("2d");
  const W = c.width, H = c.height, L = 50, R = 10, T = 10, B = 30;
  g.fillStyle = "white"; g.fillRect(0, 0, W, H);
  let vmax = 0.05, vmin = 0;
  for (const p of lap) {
    vmax = Math.max(vmax, p[1] * 1.2, p[2] * 1.2);
    vmin = Math.min(vmin, p[1] * 1.2, p[2] * 1.2);
  }
  const X = (s) => L + s * (W - L - R), Y = (v) => H - B - ((v - vmin) / (vmax - vmin)) * (H - T - B);
  g.strokeStyle = "#ccc"; g.fillStyle = "#555"; g.font = "11px sans-serif";
  g.beginPath(); g.moveTo(L, T); g.lineTo(L, H - B); g.lineTo(W - R, H - B); g.stroke();
  for (let i = 0; i <= 4; i++) {
    const v = vmin + ((vmax - vmin) * i) / 4;
    g.fillText(v.toFixed(2), 4, Y(v) + 4);
    g.fillText((i / 4).toFixed(2), X(i / 4) - 10, H - B + 14);
  }
  g.fillText("s", W - R - 10, H - 4); g.fillText("m/s", 4, T + 8);
  const line = (k, color) => {
    g.strokeStyle = color; g.lineWidth = 2; g.beginPath();
    lap.forEach((p, i) => (i ? g.lineTo(X(p[0]), Y(p[k])) : g.moveTo(X(p[0]), Y(p[k]))));
    g.stroke(); g.lineWidth = 1;
  };
  g.save(); g.beginPath(); g.rect(L, T, W - L - R, H - T - B); g.clip();
  line(1, "#d62728"); line(2, "#1f77b4");
  g.restore();
  g.fillStyle = "#d62728"; g.fillText("v_d", W - 60, T + 10);
  g.fillStyle = "#1f77b4"; g.fillText("master along δ_d", W - 140, T + 24);
}

// ---- scene: oblique projection of the curve, master, proxy, slaves, closest point ----
let curve = [];
const YAW = -0.6, PITCH = 0.5;
let sceneXform = null; // {cx, cy, k, W, H}: projected -> canvas pixels of the last drawing.
function project(p) {
  const yaw = YAW, pitch = PITCH;
  const x = p[0] * Math.cos(yaw) - p[1] * Math.sin(yaw);
  const y = p[0] * Math.sin(yaw) + p[1] * Math.cos(yaw);
  return [x, -(p[2] * Math.cos(pitch) - y * Math.sin(pitch))];
}
function drawScene(f) {
  const c = $("scene"), g = c.getContext("2d");
  const W = c.width, H = c.height;
  g.fillStyle = "white"; g.fillRect(0, 0, W, H);
  const pts = curve.map(project);
  const extra = [f.master.position, f.proxy.position, ...f.slaves.map((s) => s.position)].map(project);
  const all = pts.length ? pts : extra;
  let x0 = Infinity, x1 = -Infinity, y0 = Infinity, y1 = -Infinity;
  for (const [x, y] of all) { x0 = Math.min(x0, x); x1 = Math.max(x1, x); y0 = Math.min(y0, y); y1 = Math.max(y1, y); }
  const span = Math.max(x1 - x0, y1 - y0, 0.02) * 1.3;
  const cx = (x0 + x1) / 2, cy = (y0 + y1) / 2, k = Math.min(W, H) / span;
  const S = (q) => [W / 2 + (q[0] - cx) * k, H / 2 + (q[1] - cy) * k];
  sceneXform = { cx, cy, k, W, H };
  g.strokeStyle = "#999"; g.lineWidth = 2; g.beginPath();
  pts.forEach((q, i) => { const [u, v] = S(q); i ? g.lineTo(u, v) : g.moveTo(u, v); });
  g.stroke(); g.lineWidth = 1;
  const dot = (p, color, r) => { const [u, v] = S(project(p)); g.fillStyle = color; g.beginPath(); g.arc(u, v, r, 0, 2 * Math.PI); g.fill(); };
  if (f.proxy.seen && f.proxy.closest.length === 3) {
    const a = f.proxy.closest, d = f.proxy.delta_d, len = span * 0.15;
    const [u0, v0] = S(project(a)), [u1, v1] = S(project([a[0] + d[0] * len, a[1] + d[1] * len, a[2] + d[2] * len]));
    g.strokeStyle = "#ff7f0e"; g.lineWidth = 2; g.beginPath(); g.moveTo(u0, v0); g.lineTo(u1, v1); g.stroke(); g.lineWidth = 1;
    dot(a, "#ff7f0e", 4);
  }
  if (f.master.seen && f.proxy.seen) {
    const [u0, v0] = S(project(f.master.position)), [u1, v1] = S(project(f.proxy.position));
    g.strokeStyle = "#bbb"; g.setLineDash([4, 3]); g.beginPath(); g.moveTo(u0, v0); g.lineTo(u1, v1); g.stroke(); g.setLineDash([]);
  }
  for (const s of f.slaves) dot(s.position, s.alive ? "#9467bd" : "#ccc", 4);
  if (f.proxy.seen) dot(f.proxy.position, f.proxy.alive ? "#2ca02c" : "#ccc", 5);
  if (f.master.seen) dot(f.master.position, f.master.alive ? "#1f77b4" : "#ccc", 6);
  if (pointer.down && pointer.target) {
    const [u, v] = S(project(pointer.target));
    g.strokeStyle = "#e377c2"; g.lineWidth = 2; g.beginPath(); g.arc(u, v, 7, 0, 2 * Math.PI); g.stroke();
    if (f.master.seen) {
      const [u0, v0] = S(project(f.master.position));
      g.beginPath(); g.moveTo(u0, v0); g.lineTo(u, v); g.stroke();
    }
    g.lineWidth = 1;
  }
  g.fillStyle = "#777"; g.font = "11px sans-serif";
  g.fillText(`curve: ${f.curve_source}`, 6, H - 6);
}

// ---- the pointer as the operator's hand, and the clutch (simulated master only) ----
// The pointer's canvas point (mouse, pen or touch: pointer events) is taken back onto the
// horizontal plane z = z_m at pointer down (the inverse of project() for a known height). While
// the pointer is down or the clutch is held the page POSTs /api/pointer about 60 times a second;
// the view publishes each as one OperatorInput, which the master judges fresh for 200 ms, so a
// page that stops sending lets go of both (docs/view.md).
const pointer = { down: false, z: 0, target: null, sent: 0, failed: 0, timer: null, busy: false, type: null, stiffness: 100 };
const clutch = { held: false, since: 0 };
viz.pointer = pointer;
viz.clutch = clutch;
const K_MAX = 200; // N/m: the view refuses more, the master clamps to it (sim::PointerHandParams).
/// The spring's stiffness from the page's box, clamped into [0, 200] N/m as the master clamps it.
function stiffness() {
  const el = $("stiffness");
  let k = Number(el.value);
  if (!Number.isFinite(k)) k = 100;
  const c = Math.min(K_MAX, Math.max(0, k));
  if (c !== k || el.value === "") el.value = String(c);
  pointer.stiffness = c;
  return c;
}
$("stiffness").addEventListener("change", stiffness);
function clientToCanvas(clientX, clientY) {
  const c = $("scene"), r = c.getBoundingClientRect();
  return [((clientX - r.left) * c.width) / r.width, ((clientY - r.top) * c.height) / r.height];
}
/// Canvas pixel -> the world point at height z, m (null before the first drawing).
function unproject(px, py, z) {
  if (!sceneXform) return null;
  const { cx, cy, k, W, H } = sceneXform;
  const u = (px - W / 2) / k + cx, v = (py - H / 2) / k + cy;
  // project(): u = x', v = -(z cos(pitch) - y' sin(pitch)), (x', y') = yaw rotation of (x, y).
  const xr = u, yr = (v + z * Math.cos(PITCH)) / Math.sin(PITCH);
  return [xr * Math.cos(YAW) + yr * Math.sin(YAW), -xr * Math.sin(YAW) + yr * Math.cos(YAW), z];
}
/// World point -> client (page) coordinates of the scene canvas (used by the browser test).
viz.toClient = (p) => {
  if (!sceneXform) return null;
  const { cx, cy, k, W, H } = sceneXform, c = $("scene"), r = c.getBoundingClientRect();
  const q = project(p), px = W / 2 + (q[0] - cx) * k, py = H / 2 + (q[1] - cy) * k;
  return [r.left + (px * r.width) / c.width, r.top + (py * r.height) / c.height];
};
/// One OperatorInput: the pointer (if down) and the clutch. `last`: the message that lets go,
/// sent even while another request is in flight.
async function sendInput(last) {
  if (pointer.busy && !last) return; // One request in flight at a time; the next tick sends.
  pointer.busy = true;
  try {
    const body = { active: pointer.down && pointer.target !== null, clutch: clutch.held };
    if (body.active) { body.target = pointer.target; body.stiffness = stiffness(); }
    const r = await fetch("/api/pointer", { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const j = await r.json();
    if (j.ok) pointer.sent++; else { pointer.failed++; $("pointer-note").textContent = `pointer: ${j.error}`; }
  } catch (e) {
    pointer.failed++;
  } finally {
    pointer.busy = false;
  }
}
/// ~60 Hz while the pointer is down or the clutch held, moving or not.
function updateSending() {
  const want = pointer.down || clutch.held;
  if (want && pointer.timer === null) pointer.timer = setInterval(() => sendInput(false), 16);
  if (!want && pointer.timer !== null) { clearInterval(pointer.timer); pointer.timer = null; }
}
pointer.timer = null;
function pointerAt(e) {
  const [px, py] = clientToCanvas(e.clientX, e.clientY);
  const t = unproject(px, py, pointer.z);
  if (t) pointer.target = t;
}
const sceneCanvas = $("scene");
sceneCanvas.addEventListener("pointerdown", (e) => {
  if (!e.isPrimary || pointer.down) return;
  if (!viz.last || !viz.last.master.alive) { $("pointer-note").textContent = "no master to drive"; return; }
  pointer.z = viz.last.master.position[2];
  pointerAt(e);
  if (!pointer.target) return;
  e.preventDefault();
  pointer.down = true;
  pointer.type = e.pointerType;
  sceneCanvas.setPointerCapture(e.pointerId);
  $("pointer-note").textContent = `pulling the master (${e.pointerType}; release to let go)`;
  sendInput(false);
  updateSending();
});
sceneCanvas.addEventListener("pointermove", (e) => { if (pointer.down && e.isPrimary) pointerAt(e); });
const release = (e) => {
  if (!pointer.down || (e && !e.isPrimary)) return;
  pointer.down = false;
  updateSending();
  sendInput(true);
  $("pointer-note").textContent = "drag (mouse or touch) to pull the simulated master";
};
sceneCanvas.addEventListener("pointerup", release);
sceneCanvas.addEventListener("pointercancel", release);
$("clutch-button").addEventListener("click", () => {
  clutch.held = !clutch.held;
  clutch.since = performance.now();
  $("clutch-button").classList.toggle("held", clutch.held);
  $("clutch-button").textContent = clutch.held ? "clutch held (click to release)" : "clutch";
  updateSending();
  sendInput(!clutch.held);
});
/// What the page says about the clutch: the master's own button state against the page's request.
function clutchNote(f) {
  if (!f.master.alive) return "";
  if (clutch.held && !f.master.clutch && performance.now() - clutch.since > 800)
    return "the master does not take the page's clutch (not the simulated device?)";
  if (clutch.held) return f.proxy.clutch ? "decoupled: the slaves hold" : "held";
  if (f.master.clutch) return "held by the device";
  return "";
}

// ---- time plots (uPlot) ----
const series = { t: [], force: [], fom: [], error: [], rtt: [], rm: [], rp: [], rf: [], rs: [] };
const plots = [];
async function makePlots() {
  let uPlot;
  try {
    uPlot = (await import("/vendor/uplot/uPlot.esm.js")).default;
  } catch (e) {
    for (const id of ["plot-force", "plot-error", "plot-rtt", "plot-rates"])
      $(id).textContent = "uPlot missing (tools/setup.sh runs npm ci in tools/js): no time plots";
    return;
  }
  const width = () => Math.min(620, $("plot-force").clientWidth || 620);
  const make = (id, names, colors, keys) => {
    const opts = {
      width: width(), height: 180, legend: { show: true },
      scales: { x: { time: false } },
      axes: [{ label: "s" }, {}],
      series: [{ label: "t" }, ...names.map((n, i) => ({ label: n, stroke: colors[i], width: 1.5 }))],
    };
    const p = new uPlot(opts, [[], ...names.map(() => [])], $(id));
    plots.push({ p, keys });
  };
  make("plot-force", ["|applied force|", "|proxy force on master|"], ["#1f77b4", "#ff7f0e"], ["force", "fom"]);
  make("plot-error", ["speed error"], ["#d62728"], ["error"]);
  make("plot-rtt", ["round trip"], ["#2ca02c"], ["rtt"]);
  make("plot-rates", ["master/state", "proxy/state", "force_command", "slave/state"], ["#1f77b4", "#2ca02c", "#ff7f0e", "#9467bd"], ["rm", "rp", "rf", "rs"]);
  viz.plots = true;
}

let t0 = null;
function push(f) {
  if (t0 === null) t0 = f.t;
  const t = f.t - t0;
  series.t.push(t);
  series.force.push(f.master.alive ? f.master.force : null);
  series.fom.push(f.proxy.alive ? f.proxy.force_on_master : null);
  series.error.push(f.proxy.alive && f.master.alive ? f.proxy.speed_error : null);
  series.rtt.push(f.master.alive ? f.master.round_trip_ms : null);
  series.rm.push(f.master.rate_hz); series.rp.push(f.proxy.rate_hz);
  series.rf.push(f.force_rate_hz); series.rs.push(f.slave_rate_hz);
  while (series.t.length && series.t[0] < t - WINDOW_S) for (const k in series) series[k].shift();
}

let lastDraw = 0;
function onFrame(f) {
  viz.frames++;
  viz.last = f;
  viz.lastAt = performance.now();
  if (f.curve) { curve = f.curve; viz.curve = curve; }
  // The lap of figure 4: restart when s jumps back (a new lap or trial).
  if (f.proxy.alive && f.master.alive) {
    const s = f.proxy.s;
    if (lap.length && s < lap[lap.length - 1][0] - 0.3) lap.length = 0;
    // [s, v_d, v along] plotted, and which samples they came from (the browser test compares
    // them with MasterState / ProxyState read over DDS).
    const point = [s, f.proxy.v_d, f.proxy.speed_along, f.master.seq, f.proxy.seq, f.proxy.master_seq, f.t_ns, f.master.stamp_ns];
    lap.push(point);
    if (lap.length > 4000) lap.shift();
    viz.plotted.push(point);
    if (viz.plotted.length > 20000) viz.plotted.shift();
  }
  push(f);
  badge($("master-status"), f.master.alive ? `master: ${f.master.status}` : "no master", f.master.alive ? "good" : "bad");
  badge($("proxy-status"), f.proxy.alive ? `proxy: ${f.proxy.status}` : "no proxy", f.proxy.alive ? "good" : "bad");
  badge($("clutch"), `clutch: ${f.master.alive ? (f.master.clutch ? "held" : "released") : "?"}`, f.master.clutch ? "warn" : "");
  $("clutch-note").textContent = clutchNote(f);
  badge($("trajectory-now"), f.proxy.seen ? `trajectory: ${f.proxy.trajectory_revision ? "revision " + f.proxy.trajectory_revision : "the configuration's"}` : "trajectory: ?", "");
  badge($("fixture-now"), f.proxy.seen ? `fixture: ${f.proxy.fixture}${f.proxy.speed_guidance ? " + speed guidance" : ""}` : "fixture: ?", "");
  for (const b of document.querySelectorAll("button[data-fixture]")) b.classList.toggle("selected", f.proxy.seen && b.dataset.fixture === f.proxy.fixture);
  $("dds").textContent = f.dds;
  const now = performance.now();
  if (now - lastDraw < 30) return;
  lastDraw = now;
  drawFig4();
  drawScene(f);
  for (const { p, keys } of plots) p.setData([series.t, ...keys.map((k) => series[k])]);
}

// ---- controls ----
async function post(path, body) {
  try {
    const r = await fetch(path, { method: "POST", headers: { "Content-Type": "application/json" }, body: JSON.stringify(body) });
    const j = await r.json();
    $("command-result").textContent = j.ok ? `${path}: sent` : `${path}: ${j.error}`;
    return j;
  } catch (e) {
    $("command-result").textContent = `${path}: ${e}`;
    return { ok: false, error: String(e) };
  }
}
// The trajectory files the view offers (its --trajectories folder), sent by name.
async function loadTrajectories() {
  const sel = $("trajectory");
  try {
    const r = await fetch("/api/trajectories", { method: "POST", headers: { "Content-Type": "application/json" }, body: "{}" });
    const j = await r.json();
    viz.trajectories = j;
    const keep = sel.value;
    sel.innerHTML = "";
    for (const f of j.files) {
      const o = document.createElement("option");
      o.value = f.name;
      o.textContent = f.problem ? `${f.name} (cannot be sent)` : `${f.name} (${f.curve})`;
      o.disabled = f.problem !== "";
      o.title = f.problem || `${j.folder}/${f.name}`;
      sel.appendChild(o);
      if (f.name === keep && !o.disabled) sel.value = keep;
    }
    if (j.files.length === 0) sel.innerHTML = `<option value="">(no files in ${j.folder || "no folder"})</option>`;
  } catch (e) {
    sel.innerHTML = `<option value="">(no list: ${e})</option>`;
  }
}
$("trajectory-refresh").addEventListener("click", loadTrajectories);
$("trajectory-send").addEventListener("click", async () => {
  const j = await post("/api/trajectory", { file: $("trajectory").value });
  if (j.ok) viz.trajectorySent = j;
});
for (const b of document.querySelectorAll("button[data-fixture]")) {
  b.addEventListener("click", () => post("/api/fixture", { kind: b.dataset.fixture, speed_guidance: $("speed-guidance").checked }));
}
$("speed-guidance").addEventListener("change", () => {
  const kind = viz.last && viz.last.proxy.seen ? viz.last.proxy.fixture : "passive";
  post("/api/fixture", { kind, speed_guidance: $("speed-guidance").checked });
});
$("scale-apply").addEventListener("click", () => post("/api/slave-scale", { scale: Number($("scale").value), slave_id: 0 }));

// ---- connection ----
setInterval(() => {
  if (viz.connected && viz.lastAt !== undefined && performance.now() - viz.lastAt > 2000)
    badge($("status"), "connected, no frames", "warn");
}, 500);
loadTrajectories();
makePlots().finally(() => {
  connectFoxglove(`ws://${location.host}/`, ["/teleop_view/frame"], {
    onMessage: (_channel, payload) => onFrame(JSON.parse(decoder.decode(payload))),
    onState: (state) => {
      if (state === "open") { viz.connected = true; badge($("status"), "connected", "good"); }
      if (state === "closed") {
        viz.connected = false;
        badge($("status"), "view server lost: reconnecting", "bad");
        badge($("master-status"), "no master", "bad");
      }
    },
  });
});
drawFig4();
