// The page: wires the connection, the store, the view, the input, the plots
// and the controls together, and exposes window.__diffctl (read-only).

import { ViewTransform, simplifyToFit, wrapAngle } from "./geometry.js";
import { decodeMessage } from "./decode.js";
import { Store } from "./store.js";
import { Renderer } from "./render.js";
import { FieldInput } from "./input.js";
import { VelocityPad } from "./velpad.js";
import { Plots } from "./plots.js";
import { Connection, wsUrlFor, tokenFromHash } from "./connection.js";
import { applyMotionControls, takesMotion } from "./controls.js";
import { formatBoard } from "./board.js";
import { formatPoses } from "./poses.js";
import * as P from "./protocol.js";

const $ = (id) => document.getElementById(id);
const KEEPALIVE_MS = 60000; // a status now and then, so that an idle timeout never closes a watching page

const store = new Store();
const view = new ViewTransform();
const ui = {
  tool: "point",
  drag: null,
  drawing: null,
  pendingPath: null,
  showTruth: true,
  showRefTrail: true,
  trailDot: 2,
  sigmaK: 2,
};
const tracker = new P.RequestTracker({ timeoutMs: 5000 });
const canvas = $("field");
const renderer = new Renderer(canvas, view, store, ui);

const conn_ = {
  state: "closed",
  hello: false,
  authed: false,
  needsToken: false,
  token: tokenFromHash(location.hash),
  lastSentAt: 0,
};
let lastReply = null;
const replies = []; // the last 50
let viewDirty = true;
let userMovedView = false; // zoomed or panned since the last fit: keep the view on resize
let benchRunning = false;
let lastStatus = null;

// ---------------------------------------------------------------- toasts

function toast(kind, title, text, ms = kind === "error" ? 9000 : 3500) {
  const box = $("toasts");
  // The same message again (a velocity pad renewing a refused command): count it.
  for (const el of box.children) {
    if (el.dataset.key === `${kind}|${title}|${text}`) {
      const n = Number(el.dataset.count) + 1;
      el.dataset.count = String(n);
      el.querySelector("b").textContent = `${title}  ×${n}`;
      clearTimeout(Number(el.dataset.timer));
      el.dataset.timer = String(setTimeout(() => el.remove(), ms));
      return;
    }
  }
  while (box.children.length >= 5) box.firstChild.remove();
  const el = document.createElement("div");
  el.dataset.key = `${kind}|${title}|${text}`;
  el.dataset.count = "1";
  el.className = `toast ${kind}`;
  const b = document.createElement("b");
  b.textContent = title;
  const x = document.createElement("button");
  x.className = "x";
  x.textContent = "×";
  x.onclick = () => el.remove();
  el.append(b, document.createTextNode(text), x);
  box.appendChild(el);
  el.dataset.timer = String(setTimeout(() => el.remove(), ms));
}

function statusMessage(text) {
  $("st-msg").textContent = text;
}

// ---------------------------------------------------------------- sending

function connected() {
  return conn_.state === "open" && conn_.hello && (!conn_.needsToken || conn_.authed);
}

function isReplay() {
  return store.hello?.source === "replay";
}

/** Send a request with a fresh id. quiet: no "ok" message (velocity renewals). */
function send(req, { quiet = false, kind = "user" } = {}) {
  // Nothing before the hello (it says whether auth must come first), nothing but auth before auth.
  if (conn_.state !== "open" || !conn_.hello || (kind !== "auth" && conn_.needsToken && !conn_.authed)) {
    const why = conn_.state !== "open" ? "not connected to the server" : !conn_.hello ? "waiting for the server's hello" : "not authenticated yet (the server requires a token)";
    if (!quiet || req.cmd === "halt") toast("error", `${req.cmd} not sent`, why);
    return null;
  }
  const { id, text } = tracker.prepare(req, { quiet, kind });
  if (P.byteLength(text) > P.MAX_LINE_BYTES) {
    tracker.cancel(id);
    toast("error", `${req.cmd} not sent`, `the request is ${P.byteLength(text)} bytes; at most ${P.MAX_LINE_BYTES} allowed`);
    return null;
  }
  if (!conn.send(text)) {
    tracker.cancel(id);
    toast("error", `${req.cmd} not sent`, "the connection is not open");
    return null;
  }
  conn_.lastSentAt = Date.now();
  return id;
}

function onReply(reply) {
  const { request, reply: r } = tracker.match(reply);
  const cmd = request?.req.cmd ?? null;
  const shown = request ? (cmd === "auth" ? { cmd: "auth", token: "(hidden)" } : request.req) : null;
  lastReply = { id: r.id, cmd, ok: r.ok, error: r.error ?? null, request: shown, reply: r.raw, at: performance.now() };
  replies.push(lastReply);
  if (replies.length > 50) replies.shift();
  if (!request) {
    // A reply to nothing we sent: show it, it may be the server telling us something.
    if (!r.ok) toast("error", "server", r.error);
    return;
  }
  if (request.meta.kind === "auth") {
    if (r.ok) {
      conn_.authed = true;
      statusMessage("authenticated");
      sendStatus();
    } else {
      conn_.token = null; // ask again on the next connection
      toast("error", "auth refused", r.error);
    }
    updateStatus();
    return;
  }
  if (cmd === "status" && r.ok) lastStatus = r.raw;
  if (!r.ok) {
    toast("error", `${cmd} refused`, r.error);
    statusMessage(`${cmd}: ${r.error}`);
  } else if (!request.meta.quiet) {
    statusMessage(`${cmd} ok (id ${r.id ?? "—"})`);
  }
}

function sendStatus() {
  send(P.status(), { quiet: true, kind: "background" });
}

setInterval(() => {
  for (const e of tracker.expire()) {
    if (e.meta.kind !== "background") toast("error", `${e.req.cmd}: no reply`, `no reply within ${tracker.timeoutMs / 1000} s (id ${e.id})`);
  }
  if (connected() && Date.now() - conn_.lastSentAt > KEEPALIVE_MS) sendStatus();
}, 1000);

// ---------------------------------------------------------------- connection

const conn = new Connection(wsUrlFor(location.href), {
  onState(state, info) {
    conn_.state = state;
    updateStatus();
  },
  onOpen() {
    conn_.hello = false;
    conn_.authed = false;
    conn_.needsToken = false;
    store.newConnection();
  },
  onMessage(text) {
    store.noteMessage(performance.now());
    const d = decodeMessage(text);
    store.noteWarnings(d.warnings);
    switch (d.kind) {
      case "frame":
        store.addFrame(d.msg);
        return;
      case "scene":
        store.setScene(d.msg);
        return;
      case "history":
        store.setHistory(d.msg);
        viewDirty = true;
        return;
      case "reply":
        onReply(d.msg);
        return;
      case "hello":
        onHello(d.msg);
        return;
      case "unknown":
        store.ignored++;
        return;
      default:
        store.noteBad(d.error);
        updateStatus();
    }
  },
  onClose() {
    conn_.hello = false;
    pad.cancel();
    const lost = tracker.drain().filter((e) => e.meta.kind !== "background");
    if (lost.length) toast("error", "connection closed", `no reply to ${lost.map((e) => `${e.req.cmd} (id ${e.id})`).join(", ")}`);
  },
});

function onHello(h) {
  store.setHello(h);
  conn_.hello = true;
  conn.healthy();
  if (!userMovedView) fitView(); // the field may differ from the default
  viewDirty = true;
  $("source-badge").textContent = h.source;
  $("source-badge").className = `badge ${h.source}`;
  if (h.limits?.v_max) {
    for (const id of ["path-speed", "pad-speed"]) $(id).max = String(h.limits.v_max);
  }
  setupReplay(h);
  applyEnabled();
  if (h.requires_token) {
    conn_.needsToken = true;
    let token = conn_.token;
    if (!token) {
      token = window.prompt("This diffctl server requires a token (add #token=... to the URL to skip this question):", "");
      if (token) conn_.token = token;
    }
    if (token) send(P.auth(token), { kind: "auth", quiet: true });
    else toast("warn", "token required", "the server requires a token: reload with #token=... in the URL; you can watch but not command");
  } else {
    sendStatus();
  }
  updateStatus();
}

// ---------------------------------------------------------------- commands

function fieldOf() {
  return store.hello?.field ?? { x_min: -2.5, x_max: 2.5, y_min: -2, y_max: 2 };
}

function inField(x, y) {
  const f = fieldOf();
  return x >= f.x_min && x <= f.x_max && y >= f.y_min && y <= f.y_max;
}

function numberInput(id, fallback) {
  const v = parseFloat($(id).value);
  return Number.isFinite(v) && v > 0 ? v : fallback;
}

function doHalt() {
  pad.cancel();
  if (!canCommand()) return; // a replay: there is nothing to halt (and no HALT button)
  const b = $("halt");
  b.classList.add("flash");
  setTimeout(() => b.classList.remove("flash"), 150);
  send(P.halt());
}

function canCommand() {
  return takesMotion(store.hello);
}

const input = new FieldInput(canvas, view, ui, {
  field: fieldOf,
  canCommand,
  onPoint(x, y, h) {
    if (!inField(x, y)) {
      const f = fieldOf();
      toast("warn", "outside the field", `(${x.toFixed(2)}, ${y.toFixed(2)}) m is outside [${f.x_min}, ${f.x_max}] × [${f.y_min}, ${f.y_max}] m`);
      return;
    }
    const r = (v) => Math.round(v * 1000) / 1000;
    send(P.setPoint(r(x), r(y), h === null ? null : r(wrapAngle(h))));
  },
  onPath(points) {
    const v = numberInput("path-speed", 0.3);
    const res = simplifyToFit(points, (pts) => P.followPathFits(pts, v));
    if (!res) {
      toast("warn", "path not sent", "draw a longer path (it needs at least two distinct points)");
      return;
    }
    ui.pendingPath = res.points;
    setTimeout(() => {
      ui.pendingPath = null;
      viewDirty = true;
    }, 1500);
    statusMessage(`follow_path: ${points.length} drawn → ${res.points.length} points (tolerance ${(res.eps * 1000).toFixed(1)} mm)`);
    send(P.followPath(res.points, v));
  },
  onHalt: doHalt,
  onViewChange(moved) {
    if (moved) userMovedView = true;
    viewDirty = true;
  },
  onCursor(p) {
    $("st-cursor").textContent = p ? `cursor ${p.x.toFixed(3)}, ${p.y.toFixed(3)} m` : "";
  },
  onKey(k) {
    if (k === "p") setTool(ui.tool === "path" ? "point" : "path");
    else if (k === "escape") setTool("point");
    else if (k === "f") fitView();
    else if (k === "c") clearTrails();
    else if (k === "t") {
      $("show-truth").checked = !$("show-truth").checked;
      $("show-truth").dispatchEvent(new Event("change"));
    } else if (k === "r") {
      $("show-refs").checked = !$("show-refs").checked;
      $("show-refs").dispatchEvent(new Event("change"));
    }
  },
});

const pad = new VelocityPad($("pad"), {
  getMaxSpeed: () => numberInput("pad-speed", 0.3),
  isEnabled: canCommand,
  onDrive({ v, angle }) {
    send(P.setVelocity(v, angle), { quiet: true });
  },
  onRelease() {
    send(P.halt(), { quiet: true });
  },
});

// Leaving the page while driving with the pad: stop (timers slow down in a hidden tab).
function releasePad() {
  if (pad.active) pad.up(null);
}
window.addEventListener("blur", releasePad);
document.addEventListener("visibilitychange", () => {
  if (document.hidden) releasePad();
});

function setTool(t) {
  if (!canCommand()) t = "point";
  ui.tool = t;
  $("tool-point").classList.toggle("active", t === "point");
  $("tool-path").classList.toggle("active", t === "path");
  $("view").classList.toggle("path-tool", t === "path");
  const hint = $("hint");
  hint.textContent = t === "path" ? `Draw a path with the left button — the robot follows it at the path speed.  Esc: back to points` : "";
  hint.classList.toggle("show", t === "path");
}

function fitView() {
  const f = fieldOf();
  renderer.resize();
  view.fit(f.x_min, f.x_max, f.y_min, f.y_max, renderer.w, renderer.h, 28);
  userMovedView = false;
  viewDirty = true;
}

function clearTrails() {
  store.clearHistory();
  plots.update(true);
  viewDirty = true;
}

function applyEnabled() {
  const ok = applyMotionControls(document, store.hello);
  pad.draw();
  if (!ok) setTool("point");
}

$("tool-point").onclick = () => setTool("point");
$("tool-path").onclick = () => setTool(ui.tool === "path" ? "point" : "path");
$("btn-fit").onclick = fitView;
$("btn-clear").onclick = clearTrails;
$("halt").addEventListener("click", doHalt);
$("show-truth").onchange = (e) => {
  ui.showTruth = e.target.checked;
  document.body.classList.toggle("no-truth", !ui.showTruth);
  viewDirty = true;
};
$("show-refs").onchange = (e) => {
  ui.showRefTrail = e.target.checked;
  viewDirty = true;
};
// Buttons must not keep the focus (space is HALT, not "click the focused button").
for (const b of document.querySelectorAll("button")) b.addEventListener("mouseup", () => b.blur());

// ---------------------------------------------------------------- plots

const plots = new Plots($("plots"), store);
for (const b of document.querySelectorAll("button.win")) {
  b.onclick = () => {
    for (const o of document.querySelectorAll("button.win")) o.classList.toggle("active", o === b);
    plots.setWindow(b.dataset.win === "all" ? Infinity : parseFloat(b.dataset.win));
  };
}
$("btn-freeze").onclick = () => {
  const f = !plots.frozen;
  plots.setFrozen(f);
  $("btn-freeze").classList.toggle("active", f);
  $("btn-freeze").textContent = f ? "▶ live" : "❚❚ freeze";
};
setInterval(() => plots.update(), 100);

// ---------------------------------------------------------------- replay

const replay = { speed: 1, playing: true, seeking: false };

function setupReplay(h) {
  const bar = $("replay");
  if (h.source !== "replay") {
    bar.hidden = true;
    return;
  }
  bar.hidden = false;
  const r = h.replay ?? {};
  const s = $("rp-slider");
  s.min = String(r.t_start ?? 0);
  s.max = String(r.t_end ?? (r.t_start ?? 0) + 1);
  s.step = "0.01";
  $("rp-end").textContent = r.t_end !== null && r.t_end !== undefined ? r.t_end.toFixed(2) : "—";
  $("rp-file").textContent = r.file ?? "";
}

$("rp-slider").addEventListener("input", () => {
  replay.seeking = true;
  $("rp-t").textContent = parseFloat($("rp-slider").value).toFixed(2);
});
$("rp-slider").addEventListener("change", () => {
  replay.seeking = false;
  send(P.replaySeek(parseFloat($("rp-slider").value)));
});
$("rp-play").onclick = () => {
  replay.playing = !replay.playing;
  send(P.replaySpeed(replay.playing ? replay.speed : 0));
  $("rp-play").textContent = replay.playing ? "❚❚" : "▶";
};
$("rp-speed").onchange = () => {
  replay.speed = parseFloat($("rp-speed").value);
  if (replay.playing) send(P.replaySpeed(replay.speed));
};

// ---------------------------------------------------------------- status bar

function fmtPose(p) {
  return `${p[0].toFixed(3)}, ${p[1].toFixed(3)} m  ${((p[2] * 180) / Math.PI).toFixed(1)}°`;
}

/** The "motor board" group: shown only while the frames carry a board (src/board.js). */
function updateBoard(f) {
  const b = formatBoard(f?.board);
  $("st-board").hidden = !b;
  if (!b) return;
  const link = $("st-board-link");
  link.className = b.error ? "board-error" : "board-ok";
  link.title = b.stateTitle;
  $("st-board-state").textContent = b.state;
  $("st-board-age").textContent = b.age;
  $("st-board-battery").textContent = b.battery;
  $("st-board-bad").textContent = b.bad;
  $("st-board-bad-wrap").classList.toggle("has-warn", b.badWarn);
  $("st-board-duty").textContent = b.dutyLost;
  $("st-board-duty-wrap").classList.toggle("has-warn", b.dutyLostWarn);
  $("st-board-status").textContent = b.status;
  $("st-board-status-wrap").classList.toggle("has-warn", b.statusWarn);
}

/** The "pose source" group: shown only while the frames carry poses (src/poses.js). */
function updatePoses(f) {
  const p = formatPoses(f?.poses);
  $("st-poses").hidden = !p;
  if (!p) return;
  const src = $("st-poses-src");
  src.className = p.error ? "poses-error" : "poses-ok";
  src.title = p.typeTitle;
  $("st-poses-type").textContent = p.type;
  $("st-poses-rate").textContent = p.rate;
  $("st-poses-rate-wrap").title = p.rateTitle;
  $("st-poses-latency").textContent = p.latency;
  $("st-poses-offset").textContent = p.offset;
  $("st-poses-age").textContent = p.age;
  $("st-poses-dropped").textContent = p.dropped;
  $("st-poses-dropped-wrap").classList.toggle("has-warn", p.droppedWarn);
  $("st-poses-filtered").textContent = p.filtered;
  $("st-poses-filtered-wrap").classList.toggle("has-warn", p.filteredWarn);
}

function updateStatus() {
  const c = $("st-conn");
  let label = conn_.state;
  if (conn_.state === "open" && !conn_.hello) label = "open, waiting for hello";
  else if (conn_.state === "open" && conn_.needsToken && !conn_.authed) label = "open, token required";
  const retryS = conn.nextRetryAt ? Math.max(0, (conn.nextRetryAt - Date.now()) / 1000) : null;
  if (conn_.state === "closed" && retryS !== null) label = `closed, retry in ${retryS.toFixed(1)} s`;
  c.className = `st conn-${conn_.state}`;
  c.querySelector("b").textContent = label;
  $("st-source").textContent = store.hello ? (store.hello.simulated ? `${store.hello.source} (simulated)` : store.hello.source) : "—";
  const f = store.lastFrame;
  $("st-t").textContent = f ? `${f.t.toFixed(2)} s` : "—";
  const m = $("st-mode");
  m.textContent = f?.mode ? (f.mode === "halted" && f.reason ? `halted (${f.reason})` : f.mode) : "—";
  m.className = f?.mode ? `mode-${f.mode}` : "";
  $("st-pose").textContent = f ? fmtPose(f.pose) : "—";
  if (f?.cov) {
    const s = Math.sqrt(Math.max(0, (f.cov[0] + f.cov[3]) / 2));
    $("st-sigma").textContent = s < 0.01 ? `${(s * 1000).toFixed(2)} mm` : `${(s * 100).toFixed(2)} cm`;
  } else $("st-sigma").textContent = "—";
  $("st-vision").textContent = f ? (f.vision ? "fused" : "odometry") : "—";
  updateBoard(f);
  updatePoses(f);
  $("st-dropped").textContent = String(store.dropped());
  $("st-rate").textContent = store.messageRate(performance.now()).toFixed(0);
  $("st-bad").textContent = String(store.bad);
  const bw = $("st-bad-wrap");
  bw.classList.toggle("has-bad", store.bad > 0);
  bw.title = store.lastBad ? `last bad message: ${store.lastBad}` : store.lastWarning ? `last warning: ${store.lastWarning}` : "";
  if (isReplay() && f && !replay.seeking) {
    $("rp-slider").value = String(f.t);
    $("rp-t").textContent = f.t.toFixed(2);
  }
  const banner = $("banner");
  if (!connected()) {
    banner.hidden = false;
    banner.innerHTML = "";
    banner.append(document.createTextNode(conn_.state === "open" ? (conn_.hello ? "Token required" : "Waiting for hello…") : conn_.state === "connecting" ? "Connecting…" : "Not connected"));
    const sm = document.createElement("small");
    sm.textContent = `${conn.url}${retryS !== null && conn_.state === "closed" ? ` · retry in ${retryS.toFixed(1)} s` : ""}`;
    banner.append(sm);
  } else banner.hidden = true;
}
setInterval(updateStatus, 250);

// ---------------------------------------------------------------- render loop

let lastVersion = -1;
const fpsMeter = { frames: 0, since: performance.now(), fps: 0 };
new ResizeObserver(() => {
  if (renderer.resize()) {
    if (!userMovedView) fitView();
    viewDirty = true;
  }
}).observe(canvas);

function frame(now) {
  requestAnimationFrame(frame);
  if (benchRunning) return; // the benchmark draws itself
  if (viewDirty || store.version !== lastVersion) {
    lastVersion = store.version;
    viewDirty = false;
    renderer.draw();
    fpsMeter.frames++;
  }
  if (now - fpsMeter.since >= 1000) {
    fpsMeter.fps = (fpsMeter.frames * 1000) / (now - fpsMeter.since);
    fpsMeter.frames = 0;
    fpsMeter.since = now;
  }
}
requestAnimationFrame(frame);

// ---------------------------------------------------------------- window.__diffctl

function copy(o) {
  return o === null || o === undefined ? null : Object.freeze(structuredClone(o));
}

/**
 * Render benchmark: fill the trails with `points` points each (the estimate
 * only, or all three) and render for `ms`, drawing every animation frame.
 * full: redraw the whole trail layer every frame (the worst case: what a pan
 * or a zoom costs); otherwise the steady state of a live run, the trails
 * growing by a few dots a frame.
 */
async function bench({ points = 10000, ms = 3000, allTrails = true, full = false } = {}) {
  const f = fieldOf();
  const cx = (f.x_max + f.x_min) / 2;
  const cy = (f.y_max + f.y_min) / 2;
  const at = (i, phase) => {
    const a = (i / points) * 40 * Math.PI + phase;
    const r = 0.2 + (0.8 * (i % points)) / points;
    return [cx + r * 2 * Math.cos(a), cy + r * 1.6 * Math.sin(a)];
  };
  const rings = allTrails ? [[store.trail, 0], [store.truthTrail, 0.01], [store.refTrail, -0.01]] : [[store.trail, 0]];
  for (const [ring, phase] of rings) {
    ring.clear();
    for (let i = 0; i < points; i++) ring.push(...at(i, phase));
  }
  const times = [];
  benchRunning = true;
  renderer.forceFullTrails = full;
  const fulls0 = renderer.trailFullDraws;
  const t0 = performance.now();
  let n = 0;
  await new Promise((resolve) => {
    const step = (now) => {
      // A live run adds about 5 dots a frame to each trail.
      for (const [ring, phase] of rings) for (let k = 0; k < 5; k++) ring.push(...at(ring.total, phase));
      const a = performance.now();
      renderer.draw();
      times.push(performance.now() - a);
      n++;
      if (now - t0 < ms) requestAnimationFrame(step);
      else resolve();
    };
    requestAnimationFrame(step);
  });
  const elapsed = performance.now() - t0;
  benchRunning = false;
  renderer.forceFullTrails = false;
  viewDirty = true;
  times.sort((a, b) => a - b);
  return {
    points,
    trails: rings.length,
    full,
    seconds: elapsed / 1000,
    frames: n,
    fps: (n * 1000) / elapsed,
    fullTrailRedraws: renderer.trailFullDraws - fulls0,
    drawMsMean: times.reduce((a, b) => a + b, 0) / times.length,
    drawMsP95: times[Math.floor(times.length * 0.95)],
    canvas: [renderer.w, renderer.h, renderer.dpr],
  };
}

const api = {
  get state() {
    return Object.freeze({
      connected: connected(),
      connection: conn_.state,
      hello: copy(store.hello),
      lastFrame: copy(store.lastFrame),
      framesReceived: store.framesReceived,
      mode: store.lastFrame?.mode ?? null,
      scene: copy(store.scene),
      badMessages: store.bad,
      dropped: store.dropped(),
      trailLength: store.trail.length,
    });
  },
  get lastReply() {
    return copy(lastReply);
  },
  get replies() {
    return copy(replies);
  },
  get lastStatus() {
    return copy(lastStatus);
  },
  get draws() {
    return renderer.draws;
  },
  get fps() {
    return fpsMeter.fps;
  },
  get view() {
    return Object.freeze({ scale: view.scale, tx: view.tx, ty: view.ty, width: renderer.w, height: renderer.h, dpr: renderer.dpr });
  },
  canvasToWorld(x, y) {
    return view.screenToWorld(x, y);
  },
  worldToCanvas(x, y) {
    return view.worldToScreen(x, y);
  },
  bench,
};
Object.defineProperty(window, "__diffctl", { value: Object.freeze(api), writable: false, configurable: false });

setTool("point");
applyEnabled(); // hidden until a hello says the server takes motion commands
updateStatus();
conn.connect();
