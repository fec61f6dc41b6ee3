// Decoding and validation of the server's WebSocket messages (docs/telemetry.md).
//
// Tolerant: unknown fields are ignored, optional fields that are missing or of
// the wrong type become null (and are listed in `warnings`), and a message
// that cannot be used (not JSON, not an object, a frame without t or pose)
// is reported as { kind: "bad", error } — never thrown.

const isNum = (v) => typeof v === "number" && Number.isFinite(v);
const isObj = (v) => v !== null && typeof v === "object" && !Array.isArray(v);

/** [n finite numbers] or null. */
function numArray(v, n) {
  if (!Array.isArray(v) || v.length < n) return null;
  for (let i = 0; i < n; i++) if (!isNum(v[i])) return null;
  return v.length === n ? v : v.slice(0, n);
}

/** Optional field: value if present and valid, else null (+ a warning when present but invalid). */
function opt(msg, key, check, warnings) {
  if (!(key in msg) || msg[key] === null || msg[key] === undefined) return null;
  const v = check(msg[key]);
  if (v === null) warnings.push(`${key}: unexpected value`);
  return v;
}

const MODES = new Set(["idle", "halted", "velocity", "angular_velocity", "point", "trajectory", "path", "hold"]);

export const DEFAULT_FIELD = { x_min: -2.5, x_max: 2.5, y_min: -2.0, y_max: 2.0 };
export const DEFAULT_ROBOT = { track_width: 0.07, wheel_radius: 0.025, length: 0.075 };

function decodeHello(m, warnings) {
  let field = DEFAULT_FIELD;
  const f = m.field;
  if (isObj(f) && isNum(f.x_min) && isNum(f.x_max) && isNum(f.y_min) && isNum(f.y_max) && f.x_max > f.x_min && f.y_max > f.y_min) {
    field = { x_min: f.x_min, x_max: f.x_max, y_min: f.y_min, y_max: f.y_max };
  } else warnings.push("field: missing or invalid, using the default field");
  let robot = { ...DEFAULT_ROBOT };
  if (isObj(m.robot)) {
    for (const k of ["track_width", "wheel_radius", "length"]) {
      if (isNum(m.robot[k]) && m.robot[k] > 0) robot[k] = m.robot[k];
      else if (k in m.robot) warnings.push(`robot.${k}: unexpected value`);
    }
    if (!(isNum(m.robot.length) && m.robot.length > 0)) robot.length = 1.07 * robot.track_width;
  } else warnings.push("robot: missing, using the default size");
  let replay = null;
  if (isObj(m.replay)) {
    const r = m.replay;
    replay = {
      t_start: isNum(r.t_start) ? r.t_start : 0,
      t_end: isNum(r.t_end) ? r.t_end : null,
      file: typeof r.file === "string" ? r.file : null,
    };
  }
  const source = m.source === "replay" ? "replay" : m.source === "run" ? "run" : typeof m.source === "string" ? m.source : "run";
  const limits = isObj(m.limits) ? { v_max: isNum(m.limits.v_max) ? m.limits.v_max : null, w_max: isNum(m.limits.w_max) ? m.limits.w_max : null } : null;
  return {
    type: "hello",
    version: isNum(m.version) ? m.version : null,
    source,
    field,
    robot,
    controller_period: isNum(m.controller_period) ? m.controller_period : null,
    telemetry_rate: isNum(m.telemetry_rate) ? m.telemetry_rate : null,
    simulated: m.simulated === true,
    requires_token: m.requires_token === true,
    replay: source === "replay" ? replay ?? { t_start: 0, t_end: null, file: null } : replay,
    limits,
  };
}

function pair(v) {
  return numArray(v, 2);
}

function decodeTiming(v) {
  if (!isObj(v)) return null;
  const out = {};
  for (const [task, s] of Object.entries(v)) {
    if (!isObj(s)) continue;
    const t = {};
    for (const [k, x] of Object.entries(s)) if (isNum(x)) t[k] = x;
    out[task] = t;
  }
  return out;
}

export const BOARD_STATES = new Set(["streaming", "connecting", "silent", "closed"]);

const isCount = (v) => Number.isInteger(v) && v >= 0;

/**
 * A motor board's link (docs/board.md), in the frames of a run that drives
 * one (io/web_server.cc). Every field is null when missing or of the wrong
 * type (a warning when present); an unknown state is kept, with a warning.
 */
function decodeBoard(v, warnings) {
  if (!isObj(v)) return null;
  const field = (key, check) => {
    if (!(key in v) || v[key] === null || v[key] === undefined) return null;
    if (check(v[key])) return v[key];
    warnings.push(`board.${key}: unexpected value`);
    return null;
  };
  const state = field("state", (x) => typeof x === "string");
  if (state !== null && !BOARD_STATES.has(state)) warnings.push(`board.state: unknown state '${state}'`);
  return {
    state,
    lost: field("lost", (x) => typeof x === "boolean"),
    age_ms: field("age_ms", isNum),
    bad: field("bad", isCount),
    duty_lost: field("duty_lost", isCount),
    status: field("status", (x) => isCount(x) && x <= 255),
    battery_mv: field("battery_mv", isCount),
  };
}

export const POSE_SOURCE_TYPES = new Set(["ssl_vision", "udp"]);

/**
 * A network pose source's health (docs/pose-sources.md), in the frames of a
 * run with one (io/web_server.cc). As `board`: every field null when missing
 * or of the wrong type (a warning when present); an unknown type is kept,
 * with a warning. `offset_s` and `age_s` are null until the first datagram
 * and fix.
 */
function decodePoses(v, warnings) {
  if (!isObj(v)) return null;
  const field = (key, check) => {
    if (!(key in v) || v[key] === null || v[key] === undefined) return null;
    if (check(v[key])) return v[key];
    warnings.push(`poses.${key}: unexpected value`);
    return null;
  };
  const nonNeg = (x) => isNum(x) && x >= 0;
  const type = field("type", (x) => typeof x === "string");
  if (type !== null && !POSE_SOURCE_TYPES.has(type)) warnings.push(`poses.type: unknown type '${type}'`);
  return {
    type,
    fps: field("fps", nonNeg),
    offset_s: field("offset_s", isNum),
    lat_p50_ms: field("lat_p50_ms", isNum),
    lat_p99_ms: field("lat_p99_ms", isNum),
    age_s: field("age_s", nonNeg),
    fixes: field("fixes", isCount),
    dropped: field("dropped", isCount),
    filtered: field("filtered", isCount),
  };
}

function decodeFrame(m, warnings) {
  if (!isNum(m.t)) return { invalid: "frame without a finite number t" };
  const pose = numArray(m.pose, 3);
  if (!pose) return { invalid: "frame without a pose [x, y, h]" };
  let vel = { ref: null, des: null, meas: null };
  if (isObj(m.vel)) {
    vel = { ref: opt(m.vel, "ref", pair, warnings), des: opt(m.vel, "des", pair, warnings), meas: opt(m.vel, "meas", pair, warnings) };
  } else if ("vel" in m && m.vel !== null) warnings.push("vel: unexpected value");
  let mode = null;
  if (typeof m.mode === "string") {
    mode = m.mode;
    if (!MODES.has(mode)) warnings.push(`mode: unknown mode '${mode}'`);
  } else if ("mode" in m && m.mode !== null) warnings.push("mode: unexpected value");
  return {
    type: "frame",
    seq: isNum(m.seq) ? m.seq : null,
    t: m.t,
    pose,
    cov: opt(m, "cov", (v) => numArray(v, 6), warnings),
    truth: opt(m, "truth", (v) => numArray(v, 3), warnings),
    ref: opt(m, "ref", (v) => numArray(v, 3), warnings),
    error: opt(m, "error", (v) => numArray(v, 3), warnings),
    vel,
    duty: opt(m, "duty", pair, warnings),
    theta: opt(m, "theta", (v) => numArray(v, 4), warnings),
    mode,
    reason: typeof m.reason === "string" ? m.reason : null,
    vision: m.vision === 1 || m.vision === true ? 1 : 0,
    dropped: isNum(m.dropped) ? m.dropped : null,
    timing: opt(m, "timing", decodeTiming, warnings),
    board: opt(m, "board", (v) => decodeBoard(v, warnings), warnings),
    poses: opt(m, "poses", (v) => decodePoses(v, warnings), warnings),
  };
}

/** A point [x, y] or [x, y, h|null]; null when unusable. */
function point(v) {
  if (!Array.isArray(v) || v.length < 2 || !isNum(v[0]) || !isNum(v[1])) return null;
  const h = v.length > 2 && isNum(v[2]) ? v[2] : null;
  return [v[0], v[1], h];
}

/** The list `m[key]` parsed point by point with `parse` (null: unusable,
 * skipped and counted in a warning); absent: empty. */
function listOf(m, key, warnings, parse) {
  const v = m[key];
  if (v === undefined || v === null) return [];
  if (!Array.isArray(v)) {
    warnings.push(`${key}: not a list`);
    return [];
  }
  const out = [];
  let bad = 0;
  for (const p of v) {
    const q = parse(p);
    if (q) out.push(q);
    else bad++;
  }
  if (bad) warnings.push(`${key}: ${bad} unusable point(s) skipped`);
  return out;
}

function pointList(m, key, warnings) {
  return listOf(m, key, warnings, point);
}

function decodeScene(m, warnings) {
  return {
    type: "scene",
    version: isNum(m.version) ? m.version : null,
    virtual_points: pointList(m, "virtual_points", warnings),
    targets: pointList(m, "targets", warnings),
    path: pointList(m, "path", warnings),
  };
}

/** A list of [x, y] points; unusable ones are skipped (and counted in a warning). */
function xyList(m, key, warnings) {
  return listOf(m, key, warnings, (p) =>
    Array.isArray(p) && p.length >= 2 && isNum(p[0]) && isNum(p[1]) ? [p[0], p[1]] : null);
}

/** The trails of the run so far, sent once on connect (docs/telemetry.md). */
function decodeHistory(m, warnings) {
  return {
    type: "history",
    t_first: isNum(m.t_first) ? m.t_first : null,
    t_last: isNum(m.t_last) ? m.t_last : null,
    trail: xyList(m, "trail", warnings),
    truth: xyList(m, "truth", warnings),
    ref: xyList(m, "ref", warnings),
  };
}

function decodeReply(m) {
  const reply = { ok: m.ok, id: "id" in m && (isNum(m.id) || typeof m.id === "string") ? m.id : null, raw: m };
  if (!m.ok) reply.error = typeof m.error === "string" ? m.error : "error reply without a message";
  return reply;
}

/**
 * Decode one text message.
 * @returns {{kind: "hello"|"frame"|"scene"|"history"|"reply", msg: object, warnings: string[]}
 *          | {kind: "unknown", type: string, warnings: string[]}
 *          | {kind: "bad", error: string}}
 */
export function decodeMessage(text) {
  if (typeof text !== "string") return { kind: "bad", error: "not a text message" };
  let m;
  try {
    m = JSON.parse(text);
  } catch (e) {
    return { kind: "bad", error: `not JSON (${clip(text, 40)})` };
  }
  if (!isObj(m)) return { kind: "bad", error: `not a JSON object (${clip(text, 40)})` };
  const warnings = [];
  if ("type" in m) {
    if (typeof m.type !== "string") return { kind: "bad", error: "field 'type' is not a string" };
    switch (m.type) {
      case "hello":
        return { kind: "hello", msg: decodeHello(m, warnings), warnings };
      case "frame": {
        const f = decodeFrame(m, warnings);
        if (f.invalid) return { kind: "bad", error: f.invalid };
        return { kind: "frame", msg: f, warnings };
      }
      case "scene":
        return { kind: "scene", msg: decodeScene(m, warnings), warnings };
      case "history":
        return { kind: "history", msg: decodeHistory(m, warnings), warnings };
      default:
        return { kind: "unknown", type: m.type, warnings };
    }
  }
  if (typeof m.ok === "boolean") return { kind: "reply", msg: decodeReply(m), warnings };
  return { kind: "bad", error: "neither a message with a 'type' nor a reply with 'ok'" };
}

function clip(s, n) {
  const t = s.replace(/[\u0000-\u001f]/g, " ");
  return t.length > n ? `${t.slice(0, n)}…` : t;
}
