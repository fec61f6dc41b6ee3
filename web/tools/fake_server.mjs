#!/usr/bin/env node
// npm run dev-server -- [--port 18080] [--host 127.0.0.1] [--replay] [--token T]
//                       [--demo] [--rate 30] [--dist DIR]
//
// A stand-in for `diffctl run` (and, with --replay, `diffctl replay`): serves
// dist/ and speaks docs/telemetry.md on /ws — hello, 30 Hz frames of a
// simulated unicycle, scenes on change, and replies to the protocol's
// requests (docs/protocol.md) with the same checks and messages as far as
// they matter to the page. Node built-ins only.

import http from "node:http";
import { readFile, stat } from "node:fs/promises";
import path from "node:path";
import { fileURLToPath } from "node:url";
import { upgrade } from "./ws.mjs";
import { Robot, FIELD, ROBOT, LIMITS, round } from "./fake_sim.mjs";

const here = path.dirname(fileURLToPath(import.meta.url));

export function parseArgs(argv) {
  const o = { port: 18080, host: "127.0.0.1", replay: false, token: null, demo: false, rate: 30, dist: path.join(here, "..", "dist"), quiet: false };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const val = () => {
      if (i + 1 >= argv.length) throw new Error(`${a} needs a value`);
      return argv[++i];
    };
    if (a === "--port") o.port = Number(val());
    else if (a === "--host") o.host = val();
    else if (a === "--replay") o.replay = true;
    else if (a === "--token") o.token = val();
    else if (a === "--demo") o.demo = true;
    else if (a === "--rate") o.rate = Number(val());
    else if (a === "--dist") o.dist = path.resolve(val());
    else if (a === "--quiet") o.quiet = true;
    else if (a === "--help" || a === "-h") o.help = true;
    else throw new Error(`unknown option ${a}`);
  }
  if (!Number.isInteger(o.port) || o.port < 0 || o.port > 65535) throw new Error("--port must be 0..65535");
  if (!(o.rate > 0 && o.rate <= 1000)) throw new Error("--rate must be in (0, 1000]");
  if (!["127.0.0.1", "::1", "localhost"].includes(o.host)) throw new Error("--host: the fake server listens on loopback only (127.0.0.1)");
  return o;
}

// ------------------------------------------------------------------ requests

const COMMANDS = {
  set_velocity: { required: ["v", "angle"], optional: ["w", "frame"] },
  set_angular_velocity: { required: ["w"], optional: [] },
  set_point: { required: ["x", "y"], optional: ["h", "tolerance"] },
  set_trajectory: { required: ["points"], optional: ["tolerances"] },
  follow_path: { required: ["points", "v"], optional: [] },
  halt: { required: [], optional: [] },
  status: { required: [], optional: [] },
  auth: { required: ["token"], optional: [] },
  replay_seek: { required: ["t"], optional: [] },
  replay_speed: { required: ["speed"], optional: [] },
};
const NAMES = "set_velocity, set_angular_velocity, set_point, set_trajectory, follow_path, halt, status, auth";
const MOTION = new Set(["set_velocity", "set_angular_velocity", "set_point", "set_trajectory", "follow_path"]);
const UNITS = { v: "m/s", angle: "rad", w: "rad/s", x: "m", y: "m", h: "rad", tolerance: "m", t: "s", speed: "" };

class Refusal extends Error {}
const fail = (msg) => {
  throw new Refusal(msg);
};

const bytes = (s) => Buffer.byteLength(s, "utf8");
const typeName = (v) => (v === null ? "null" : Array.isArray(v) ? "an array" : typeof v === "object" ? "an object" : typeof v === "string" ? "a string" : typeof v === "number" ? "a number" : "a boolean");
const clip = (s) => (s.length > 60 ? `${s.slice(0, 60)}...` : s);
const got = (v) => `got ${typeName(v)}${typeof v === "object" && v !== null ? `: ${clip(JSON.stringify(v))}` : v === null ? "" : `: ${clip(JSON.stringify(v))}`}`;

/**
 * Check one request message. Returns {req, id, idText} or throws Refusal
 * (with .id when the id had been read).
 */
export function parseRequest(text, { replay = false } = {}) {
  if (bytes(text) > 4096) fail(`line is ${bytes(text)} bytes; at most 4096 allowed`);
  if (!text.trim()) fail('empty line: expected a JSON object such as {"cmd": "status"}');
  let m;
  try {
    m = JSON.parse(text);
  } catch (e) {
    fail(`not valid JSON (${e.message}) (a request is one JSON object a line, such as {"cmd": "status"})`);
  }
  if (m === null || typeof m !== "object" || Array.isArray(m)) fail(`expected a JSON object such as {"cmd": "status"} (${got(m).replace(/:.*/, "")})`);
  let id;
  const withId = (msg) => {
    const e = new Refusal(msg);
    e.id = id;
    throw e;
  };
  const cmdName = typeof m.cmd === "string" && COMMANDS[m.cmd] ? m.cmd : null;
  if ("id" in m) {
    const v = m.id;
    if (!((typeof v === "number" && Number.isFinite(v)) || (typeof v === "string" && bytes(v) <= 64))) {
      fail(`${cmdName ? `${cmdName}: ` : ""}field 'id' must be a number or a string of at most 64 bytes (${got(v)}${v === null ? "; leave the id out for none" : ""})`);
    }
    id = v;
  }
  if (!("cmd" in m)) withId(`missing field 'cmd' (a request is {"cmd": NAME, ...} with NAME one of: ${NAMES})`);
  if (typeof m.cmd !== "string") withId(`field 'cmd' must be a string, one of: ${NAMES} (${got(m.cmd)})`);
  const spec = COMMANDS[m.cmd];
  if (!spec || ((m.cmd === "replay_seek" || m.cmd === "replay_speed") && !replay)) withId(`unknown command '${clip(m.cmd)}' (allowed: ${NAMES}${replay ? ", replay_seek, replay_speed" : ""})`);
  const c = m.cmd;
  const allowed = ["cmd", ...spec.required, ...spec.optional, "id"];
  for (const k of Object.keys(m)) if (!allowed.includes(k)) withId(`${c}: unknown field '${clip(k)}' (allowed: ${allowed.join(", ")})`);
  for (const k of spec.required) {
    if (!(k in m)) withId(`${c}: missing required field '${k}' (required: ${spec.required.join(", ")}${spec.optional.length ? `; optional: ${spec.optional.join(", ")}` : ""})`);
  }
  const num = (k) => {
    if (!(k in m)) return null;
    if (typeof m[k] !== "number") withId(`${c}: field '${k}' must be a number [${UNITS[k]}] (${got(m[k])})`);
    return m[k];
  };
  const inField = (k, v) => {
    const [lo, hi] = k === "x" ? [FIELD.x_min, FIELD.x_max] : [FIELD.y_min, FIELD.y_max];
    if (v < lo || v > hi) withId(`${c}: ${k} = ${v} m is outside the field [${lo}, ${hi}] m (field.${k}_min..field.${k}_max)`);
  };
  const points = (withH) => {
    const p = m.points;
    const what = withH ? "a point [x, y] or [x, y, h] [m, m, rad]" : "a point [x, y] [m]";
    if (!Array.isArray(p)) withId(`${c}: field 'points' must be a list of points, each ${what} (${got(p)})`);
    p.forEach((q, i) => {
      if (!Array.isArray(q) || q.length < 2 || q.length > (withH ? 3 : 2)) withId(`${c}: field 'points[${i}]' must be ${what} (${got(q)})`);
      q.forEach((v, j) => {
        if (typeof v !== "number") withId(`${c}: field 'points[${i}][${j}]' must be a number [${j < 2 ? "m" : "rad"}] (${got(v)})`);
      });
      inField("x", q[0]);
      inField("y", q[1]);
    });
    return p;
  };
  const req = { cmd: c };
  switch (c) {
    case "set_velocity": {
      req.v = num("v");
      req.angle = num("angle");
      req.w = num("w") ?? 0;
      if ("frame" in m && m.frame !== "world" && m.frame !== "robot") withId(`${c}: field 'frame' must be "world" or "robot" (${got(m.frame)})`);
      req.frame = m.frame ?? "world";
      if (Math.abs(req.v) > LIMITS.v_max) withId(`${c}: v = ${req.v} m/s is outside [-${LIMITS.v_max}, ${LIMITS.v_max}] m/s (limits.v_max)`);
      if (Math.abs(req.w) > LIMITS.w_max) withId(`${c}: w = ${req.w} rad/s is outside [-${LIMITS.w_max}, ${LIMITS.w_max}] rad/s (limits.w_max)`);
      break;
    }
    case "set_angular_velocity":
      req.w = num("w");
      if (Math.abs(req.w) > LIMITS.w_max) withId(`${c}: w = ${req.w} rad/s is outside [-${LIMITS.w_max}, ${LIMITS.w_max}] rad/s (limits.w_max)`);
      break;
    case "set_point": {
      req.x = num("x");
      req.y = num("y");
      req.h = num("h");
      const tol = num("tolerance");
      if (tol !== null && !(tol > 0)) withId(`${c}: field 'tolerance' must be > 0 m (got ${tol}; leave it out for supervisor.arrival_tolerance)`);
      if (tol !== null && tol > 1) withId(`${c}: tolerance = ${tol} m is outside (0, 1] m`);
      inField("x", req.x);
      inField("y", req.y);
      break;
    }
    case "set_trajectory": {
      req.points = points(true);
      if (req.points.length < 1) withId(`${c}: needs at least 1 point (got 0)`);
      if (req.points.length > 1000) withId(`${c}: ${req.points.length} points exceed planner.max_trajectory_points = 1000`);
      if ("tolerances" in m && (!Array.isArray(m.tolerances) || m.tolerances.length !== req.points.length)) {
        withId(`${c}: field 'tolerances' has ${Array.isArray(m.tolerances) ? m.tolerances.length : 0} number(s) but points has ${req.points.length} points (one tolerance per point)`);
      }
      break;
    }
    case "follow_path": {
      req.points = points(false);
      req.v = num("v");
      if (req.points.length < 2) withId(`${c}: needs at least 2 points (got ${req.points.length})`);
      if (req.points.length > 20000) withId(`${c}: ${req.points.length} points exceed planner.max_path_points = 20000`);
      for (let i = 1; i < req.points.length; i++) {
        const a = req.points[i - 1];
        const b = req.points[i];
        if (Math.hypot(a[0] - b[0], a[1] - b[1]) <= 1e-9) withId(`${c}: points ${i - 1} and ${i} coincide`);
      }
      if (!(req.v > 0 && req.v <= LIMITS.v_max)) withId(`${c}: v = ${req.v} m/s is outside (0, ${LIMITS.v_max}] m/s (limits.v_max)`);
      break;
    }
    case "auth":
      if (typeof m.token !== "string" || bytes(m.token) < 1 || bytes(m.token) > 256) {
        withId(`auth: field 'token' must be a string of 1 to 256 bytes (got ${typeof m.token === "string" ? `a string of ${bytes(m.token)} bytes` : typeName(m.token)})`);
      }
      req.token = m.token;
      break;
    case "replay_seek":
      req.t = num("t");
      break;
    case "replay_speed":
      req.speed = num("speed");
      if (req.speed < 0 || req.speed > 100) withId(`replay_speed: speed = ${req.speed} is outside [0, 100] (0 pauses)`);
      break;
    default:
      break;
  }
  if (replay && MOTION.has(c)) withId(`${c}: refused: this server replays a log; it takes no motion commands`);
  return { req, id };
}

/** The reply line: "ok" first, "id" last. */
export function replyText(ok, fields, id) {
  const o = ok ? { ok: true, ...fields } : { ok: false, error: fields.error };
  if (id !== undefined) o.id = id;
  return JSON.stringify(o);
}

// ------------------------------------------------------------------ frames

function timingBlock(robot, r) {
  const task = (runs, wake, exec) => ({ runs, overruns: 0, wake_p99_us: round(wake, 1), exec_p99_us: round(exec, 1), exec_max_us: round(exec * 1.6, 1) });
  return {
    control: task(robot.cycles, 150 + 60 * r.u() + (r.u() < 0.05 ? 400 * r.u() : 0), 28 + 6 * r.u()),
    supervisor: task(Math.floor(robot.t / 0.1), 140 + 50 * r.u(), 6 + 2 * r.u()),
    physics: task(Math.floor(robot.t / 0.005), 120 + 40 * r.u(), 4 + r.u()),
    vision: task(Math.floor(robot.t * 30), 130 + 40 * r.u(), 3 + r.u()),
    command: task(Math.floor(robot.t * 100), 110 + 30 * r.u(), 2 + r.u()),
    telemetry: task(Math.floor(robot.t * 30), 160 + 60 * r.u(), 40 + 10 * r.u()),
  };
}

export function frameOf(robot, { withTiming = false } = {}) {
  const p = (a, d = 4) => a.map((v) => round(v, d));
  const f = {
    type: "frame",
    seq: 0,
    t: round(robot.t, 3),
    pose: p(robot.est),
    cov: robot.cov.map((v) => Number(v.toPrecision(3))),
    truth: p(robot.truth),
    ref: p(robot.ref),
    error: p(robot.error, 5),
    vel: { ref: p(robot.refVel), des: p(robot.des), meas: p(robot.meas) },
    duty: robot.duty,
    theta: robot.theta.map((v) => Number(v.toPrecision(4))),
    mode: robot.mode,
    reason: robot.reason,
    vision: robot.vision,
    dropped: 0,
  };
  if (withTiming) f.timing = timingBlock(robot, robot.r);
  return f;
}

function statusFields(robot, server) {
  const tgt = robot.targets.length ? robot.targets[0] : null;
  const task = (n) => ({
    activations: n, overruns: 0, skipped: 0, max_consecutive_overruns: 0,
    wake_latency: { min_us: 40, mean_us: 90, p99_us: 190, p999_us: 260, max_us: 410, count: n },
    period_error: { min_us: -30, mean_us: 0.4, p99_us: 170, p999_us: 240, max_us: 390, count: n },
    execution: { min_us: 9, mean_us: 18, p99_us: 31, p999_us: 40, max_us: 45, count: n },
  });
  return {
    t: round(robot.t, 3),
    pose: robot.est.map((v) => round(v)),
    covariance: robot.cov,
    truth: robot.truth.map((v) => round(v)),
    mode: robot.mode,
    ...(robot.mode === "halted" ? { reason: robot.reason } : {}),
    target: tgt ? { index: 0, count: robot.targets.length, x: tgt[0], y: tgt[1], ...(tgt[2] !== null ? { h: tgt[2] } : {}), final: true } : null,
    velocity: { reference: robot.refVel, desired: robot.des, measured: robot.meas },
    duty: robot.duty,
    theta: robot.theta,
    cycles: robot.cycles,
    commands: { accepted: robot.commands.accepted, rejected: robot.commands.rejected, rejected_by_server: robot.commands.rejected, rejected_by_controller: 0, rate_limited: 0, mailbox_full: 0, discarded_by_halt: 0, watchdog_stops: robot.commands.watchdog_stops, last_rejection: robot.commands.last_rejection },
    timing: Object.fromEntries(["control", "supervisor", "physics", "vision", "command", "telemetry"].map((k) => [k, task(robot.cycles)])),
    command_latency_us: { min: 300, mean: 26000, p99: 52000, p999: 53000, max: 54000 },
    connections: { open: server.clients.size, accepted: server.accepted, refused: 0 },
  };
}

// ------------------------------------------------------------------ replay recording

/** Record a figure-eight follow_path run, frame by frame, for --replay. */
function record(rate) {
  const robot = new Robot({ seed: 11 });
  const pts = [];
  for (let i = 0; i <= 80; i++) {
    const a = (i / 80) * 2 * Math.PI;
    pts.push([round(1.2 * Math.sin(a), 3), round(0.7 * Math.sin(2 * a), 3)]);
  }
  pts[pts.length - 1] = [...pts[0]];
  robot.followPath(pts, 0.3);
  const frames = [];
  const scenes = [];
  const dt = 1 / rate;
  while (robot.t < 40) {
    robot.step(dt);
    const s = robot.scene();
    if (!scenes.length || scenes[scenes.length - 1].version !== s.version) scenes.push({ t: robot.t, scene: structuredClone(s) });
    const f = frameOf(robot);
    delete f.reason;
    frames.push(f);
  }
  return { frames, scenes, t_start: frames[0].t, t_end: frames[frames.length - 1].t };
}

// ------------------------------------------------------------------ the server

const TYPES = { ".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8", ".css": "text/css; charset=utf-8", ".png": "image/png", ".svg": "image/svg+xml", ".json": "application/json", ".map": "application/json" };

export function startServer(opts) {
  const log = opts.quiet ? () => {} : (...a) => console.log(...a);
  const robot = new Robot({ seed: 7 });
  const server = { clients: new Set(), accepted: 0 };
  const rec = opts.replay ? record(opts.rate) : null;
  const play = rec ? { t: rec.t_start, speed: 1, idx: 0 } : null;
  if (opts.demo && !rec) {
    const pts = [];
    for (let i = 0; i <= 60; i++) {
      const a = (i / 60) * 2 * Math.PI;
      pts.push([round(1.0 * Math.sin(a), 3), round(0.6 * Math.sin(2 * a), 3)]);
    }
    pts[pts.length - 1] = [...pts[0]];
    robot.followPath(pts, 0.3);
  }

  const hello = () => ({
    type: "hello",
    version: 1,
    source: rec ? "replay" : "run",
    field: FIELD,
    robot: ROBOT,
    controller_period: robot.period,
    telemetry_rate: opts.rate,
    simulated: true,
    requires_token: !!opts.token,
    ...(rec ? { replay: { t_start: rec.t_start, t_end: rec.t_end, file: "fake/figure_eight.csv" } } : {}),
  });

  // What a late viewer gets after the hello (docs/telemetry.md): the trails so far, a dot per 2 mm moved.
  const hist = { t_first: null, t_last: null, trail: [], truth: [], ref: [] };
  const HISTORY_POINTS = 10000;
  function pushMoved(list, p) {
    if (!p) return;
    const l = list[list.length - 1];
    if (l && Math.abs(p[0] - l[0]) < 0.002 && Math.abs(p[1] - l[1]) < 0.002) return;
    list.push([p[0], p[1]]);
    if (list.length > HISTORY_POINTS) list.shift();
  }
  function remember(f) {
    if (hist.t_last !== null && f.t < hist.t_last - 1e-9) {
      // A replay went back: the history starts again.
      hist.t_first = null;
      for (const k of ["trail", "truth", "ref"]) hist[k] = [];
    }
    if (hist.t_first === null) hist.t_first = f.t;
    hist.t_last = f.t;
    pushMoved(hist.trail, f.pose);
    pushMoved(hist.truth, f.truth);
    pushMoved(hist.ref, f.ref);
  }
  const historyText = () => JSON.stringify({ type: "history", ...hist });

  function currentScene() {
    if (!rec) return robot.scene();
    let s = rec.scenes[0].scene;
    for (const e of rec.scenes) {
      if (e.t <= play.t + 1e-9) s = e.scene;
      else break;
    }
    return s;
  }

  function handle(client, text) {
    let parsed;
    try {
      if (text === null) fail("binary messages are not requests: send text (one JSON object a message)");
      parsed = parseRequest(text, { replay: !!rec });
    } catch (e) {
      if (!(e instanceof Refusal)) throw e;
      robot.commands.rejected++;
      robot.commands.last_rejection = e.message;
      client.ws.send(replyText(false, { error: e.message }, e.id));
      if (client.needsAuth) client.ws.close(1008, "authentication required");
      return;
    }
    const { req, id } = parsed;
    if (client.needsAuth) {
      if (req.cmd !== "auth") {
        client.ws.send(replyText(false, { error: `${req.cmd}: authentication required: the first request must be {"cmd": "auth", "token": "..."}` }, id));
        client.ws.close(1008, "authentication required");
        return;
      }
      if (req.token !== opts.token) {
        client.ws.send(replyText(false, { error: "auth: wrong token" }, id));
        client.ws.close(1008, "wrong token");
        return;
      }
      client.needsAuth = false;
      client.ws.send(replyText(true, {}, id));
      client.ws.send(historyText());
      client.ws.send(JSON.stringify(currentScene()));
      return;
    }
    if (req.cmd === "auth") {
      client.ws.send(replyText(true, {}, id));
      return;
    }
    if (req.cmd === "status") {
      client.ws.send(replyText(true, statusFields(robot, server), id));
      return;
    }
    if (rec) {
      if (req.cmd === "replay_seek") {
        play.t = Math.max(rec.t_start, Math.min(rec.t_end, req.t));
        play.idx = Math.max(0, rec.frames.findIndex((f) => f.t >= play.t));
        client.ws.send(replyText(true, {}, id));
        broadcast(JSON.stringify(currentScene()));
        return;
      }
      if (req.cmd === "replay_speed") {
        play.speed = req.speed;
        client.ws.send(replyText(true, {}, id));
        return;
      }
      if (req.cmd === "halt") {
        client.ws.send(replyText(false, { error: "halt: refused: this server replays a log; it takes no motion commands" }, id));
        return;
      }
    }
    robot.commands.accepted++;
    switch (req.cmd) {
      case "halt":
        robot.halt("halt command");
        break;
      case "set_point":
        robot.setPoint(req.x, req.y, req.h);
        break;
      case "set_trajectory":
        robot.setTrajectory(req.points);
        break;
      case "follow_path":
        robot.followPath(req.points, req.v);
        break;
      case "set_velocity":
        robot.setVelocity(req.v, req.angle, req.w, req.frame);
        break;
      case "set_angular_velocity":
        robot.setAngularVelocity(req.w);
        break;
      default:
        break;
    }
    client.ws.send(replyText(true, {}, id));
    log(`${new Date().toISOString()} ${req.cmd}${id !== undefined ? ` id=${id}` : ""}`);
  }

  function broadcast(text) {
    for (const c of server.clients) if (!c.needsAuth) c.ws.send(text);
  }

  const httpServer = http.createServer(async (req, res) => {
    try {
      const u = new URL(req.url, "http://127.0.0.1");
      if (req.method !== "GET" && req.method !== "HEAD") {
        res.writeHead(405, { Allow: "GET, HEAD" }).end();
        return;
      }
      let p = decodeURIComponent(u.pathname);
      if (p === "/") p = "/index.html";
      const file = path.normalize(path.join(opts.dist, p));
      if (!file.startsWith(path.normalize(opts.dist + path.sep))) {
        res.writeHead(403).end("forbidden");
        return;
      }
      const st = await stat(file).catch(() => null);
      if (!st || !st.isFile()) {
        res.writeHead(404, { "Content-Type": "text/plain" }).end(p === "/index.html" ? "dist/index.html not found: run npm run build first\n" : "not found\n");
        return;
      }
      const body = await readFile(file);
      res.writeHead(200, { "Content-Type": TYPES[path.extname(file)] ?? "application/octet-stream", "Content-Length": body.length, "Cache-Control": "no-store" });
      res.end(req.method === "HEAD" ? undefined : body);
    } catch (e) {
      res.writeHead(500).end(String(e));
    }
  });

  httpServer.on("upgrade", (req, socket, head) => {
    const u = new URL(req.url, "http://127.0.0.1");
    if (u.pathname !== "/ws") {
      socket.end("HTTP/1.1 404 Not Found\r\nContent-Length: 0\r\n\r\n");
      return;
    }
    const ws = upgrade(req, socket, head);
    if (!ws) return;
    const client = { ws, seq: 0, dropped: 0, needsAuth: !!opts.token };
    server.clients.add(client);
    server.accepted++;
    log(`${new Date().toISOString()} client connected (${server.clients.size} open)`);
    ws.onmessage = (text) => handle(client, text);
    ws.onclose = () => {
      server.clients.delete(client);
      log(`${new Date().toISOString()} client closed (${server.clients.size} open)`);
    };
    ws.send(JSON.stringify(hello()));
    if (!client.needsAuth) {
      ws.send(historyText());
      ws.send(JSON.stringify(currentScene()));
    }
  });

  // The loop: step the robot in wall time, send frames at the telemetry rate.
  let last = performance.now();
  let frameNo = 0;
  let lastSceneVersion = null;
  const tick = setInterval(() => {
    const now = performance.now();
    const dt = Math.min((now - last) / 1000, 0.25);
    last = now;
    let f;
    if (rec) {
      play.t = Math.min(rec.t_end, play.t + dt * play.speed);
      while (play.idx < rec.frames.length - 1 && rec.frames[play.idx + 1].t <= play.t) play.idx++;
      f = { ...rec.frames[play.idx] };
    } else {
      robot.step(dt);
      f = frameOf(robot, { withTiming: frameNo % 30 === 0 });
    }
    frameNo++;
    remember(f);
    const s = currentScene();
    if (s.version !== lastSceneVersion) {
      lastSceneVersion = s.version;
      broadcast(JSON.stringify(s));
    }
    for (const c of server.clients) {
      if (c.needsAuth) continue;
      c.seq++;
      // A client that has not taken its previous frame misses this one.
      if (c.ws.bufferedAmount() > 64 * 1024) {
        c.dropped++;
        continue;
      }
      f.seq = c.seq;
      f.dropped = c.dropped;
      c.ws.send(JSON.stringify(f));
    }
  }, 1000 / opts.rate);

  return new Promise((resolve, reject) => {
    httpServer.once("error", reject);
    httpServer.listen(opts.port, opts.host, () => {
      const addr = httpServer.address();
      log(`fake diffctl ${rec ? "replay" : "run"} server: http://${opts.host}:${addr.port}/  (WebSocket /ws${opts.token ? ", token required" : ""}; serving ${opts.dist})`);
      resolve({
        port: addr.port,
        robot,
        close: () =>
          new Promise((r) => {
            clearInterval(tick);
            for (const c of server.clients) c.ws.close(1001, "server stopping");
            httpServer.close(() => r());
          }),
      });
    });
  });
}

if (process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(import.meta.url)) {
  let opts;
  try {
    opts = parseArgs(process.argv.slice(2));
  } catch (e) {
    console.error(`fake_server: ${e.message}`);
    process.exit(2);
  }
  if (opts.help) {
    console.log("usage: npm run dev-server -- [--port 18080] [--replay] [--token T] [--demo] [--rate HZ] [--dist DIR] [--quiet]");
    process.exit(0);
  }
  const s = await startServer(opts).catch((e) => {
    console.error(`fake_server: ${e.message}`);
    process.exit(1);
  });
  const stop = async () => {
    await s.close();
    process.exit(0);
  };
  process.on("SIGINT", stop);
  process.on("SIGTERM", stop);
}
