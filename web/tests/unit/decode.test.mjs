import { test } from "node:test";
import assert from "node:assert/strict";
import { decodeMessage, DEFAULT_FIELD } from "../../src/decode.js";

const FRAME = {
  type: "frame", seq: 812, t: 27.04,
  pose: [0.512, 0.203, 1.571], cov: [1e-6, 0, 0, 1e-6, 0, 1e-4],
  truth: [0.513, 0.202, 1.57],
  ref: [0.515, 0.205, 1.569], error: [0.001, -0.002, 0.003],
  vel: { ref: [0.3, 0.1], des: [0.31, 0.12], meas: [0.29, 0.11] },
  duty: [12.5, 14.0], theta: [0.61, 0.21, 0.00061, 0.00021],
  mode: "path", reason: null, vision: 1, dropped: 0,
  timing: { control: { runs: 520, overruns: 0, wake_p99_us: 190.0, exec_p99_us: 31.0, exec_max_us: 45.2 }, supervisor: {} },
};

test("a valid frame, as in docs/telemetry.md", () => {
  const d = decodeMessage(JSON.stringify(FRAME));
  assert.equal(d.kind, "frame");
  assert.deepEqual(d.warnings, []);
  const f = d.msg;
  assert.equal(f.seq, 812);
  assert.equal(f.t, 27.04);
  assert.deepEqual(f.pose, [0.512, 0.203, 1.571]);
  assert.deepEqual(f.cov, FRAME.cov);
  assert.deepEqual(f.truth, FRAME.truth);
  assert.deepEqual(f.error, FRAME.error);
  assert.deepEqual(f.vel, FRAME.vel);
  assert.deepEqual(f.duty, [12.5, 14]);
  assert.deepEqual(f.theta, FRAME.theta);
  assert.equal(f.mode, "path");
  assert.equal(f.reason, null);
  assert.equal(f.vision, 1);
  assert.equal(f.timing.control.wake_p99_us, 190);
});

test("missing optional fields are null; unknown fields ignored", () => {
  const d = decodeMessage(JSON.stringify({ type: "frame", t: 1, pose: [0, 0, 0], future_field: { a: 1 }, mode: "halted", reason: "halt command" }));
  assert.equal(d.kind, "frame");
  const f = d.msg;
  assert.equal(f.truth, null); // hardware: no truth
  assert.equal(f.cov, null);
  assert.equal(f.timing, null); // 29 frames of 30
  assert.deepEqual(f.vel, { ref: null, des: null, meas: null });
  assert.equal(f.seq, null);
  assert.equal(f.reason, "halt command");
  assert.ok(!("future_field" in f));
  assert.deepEqual(d.warnings, []);
});

test("wrong types in optional fields: dropped with a warning, the frame kept", () => {
  const d = decodeMessage(JSON.stringify({ ...FRAME, cov: "x", truth: [1, "2", 3], duty: [1], vel: { ref: [0, null] }, mode: 3, theta: {} }));
  assert.equal(d.kind, "frame");
  assert.equal(d.msg.cov, null);
  assert.equal(d.msg.truth, null);
  assert.equal(d.msg.duty, null);
  assert.equal(d.msg.vel.ref, null);
  assert.equal(d.msg.mode, null);
  assert.equal(d.msg.theta, null);
  assert.ok(d.warnings.length >= 5, JSON.stringify(d.warnings));
});

test("unknown mode is kept with a warning", () => {
  const d = decodeMessage(JSON.stringify({ type: "frame", t: 0, pose: [0, 0, 0], mode: "dancing" }));
  assert.equal(d.msg.mode, "dancing");
  assert.equal(d.warnings.length, 1);
});

test("frames without t or pose are bad, never thrown", () => {
  for (const m of [
    { type: "frame", pose: [0, 0, 0] },
    { type: "frame", t: "1", pose: [0, 0, 0] },
    { type: "frame", t: 1 },
    { type: "frame", t: 1, pose: [0, 0] },
    { type: "frame", t: 1, pose: [0, null, 0] },
    { type: "frame", t: 1, pose: "0,0,0" },
  ]) {
    const d = decodeMessage(JSON.stringify(m));
    assert.equal(d.kind, "bad", JSON.stringify(m));
    assert.equal(typeof d.error, "string");
  }
});

test("garbage is bad: not JSON, not an object, type not a string, neither type nor ok", () => {
  for (const text of ["", "{", "nope", "[1,2]", "42", "null", '"frame"', '{"type": 5}', '{"hello": 1}', "\u0000\u0001"]) {
    const d = decodeMessage(text);
    assert.equal(d.kind, "bad", text);
  }
  assert.equal(decodeMessage(null).kind, "bad");
  assert.equal(decodeMessage(undefined).kind, "bad");
});

test("replies vs frames: replies have ok and no type", () => {
  const ok = decodeMessage('{"ok":true,"id":7}');
  assert.equal(ok.kind, "reply");
  assert.deepEqual([ok.msg.ok, ok.msg.id], [true, 7]);
  const err = decodeMessage('{"ok":false,"error":"set_velocity: v = 0.9 m/s is outside [-0.5, 0.5] m/s (limits.v_max)","id":"p1"}');
  assert.equal(err.kind, "reply");
  assert.equal(err.msg.ok, false);
  assert.equal(err.msg.id, "p1");
  assert.match(err.msg.error, /outside/);
  const noId = decodeMessage('{"ok":false,"error":"not valid JSON"}');
  assert.equal(noId.msg.id, null);
  const noMsg = decodeMessage('{"ok":false}');
  assert.equal(typeof noMsg.msg.error, "string");
  const status = decodeMessage('{"ok":true,"t":3.2,"pose":[0,0,0],"mode":"idle","id":9}');
  assert.equal(status.kind, "reply");
  assert.equal(status.msg.raw.mode, "idle");
  // A frame that happens to carry "ok" is still a frame.
  assert.equal(decodeMessage('{"type":"frame","ok":true,"t":1,"pose":[0,0,0]}').kind, "frame");
});

test("hello: field, robot, replay; defaults when missing", () => {
  const h = decodeMessage(JSON.stringify({
    type: "hello", version: 1, source: "run", field: { x_min: -1, x_max: 1, y_min: -0.5, y_max: 0.5 },
    robot: { track_width: 0.07, wheel_radius: 0.025, length: 0.075 }, controller_period: 0.052, telemetry_rate: 30, simulated: true, requires_token: false,
  }));
  assert.equal(h.kind, "hello");
  assert.deepEqual(h.msg.field, { x_min: -1, x_max: 1, y_min: -0.5, y_max: 0.5 });
  assert.equal(h.msg.requires_token, false);
  assert.equal(h.msg.replay, null);
  const bare = decodeMessage('{"type":"hello"}');
  assert.deepEqual(bare.msg.field, DEFAULT_FIELD);
  assert.equal(bare.msg.robot.length, 0.075);
  assert.equal(bare.msg.source, "run");
  assert.ok(bare.warnings.length >= 2);
  const inverted = decodeMessage('{"type":"hello","field":{"x_min":1,"x_max":-1,"y_min":0,"y_max":1}}');
  assert.deepEqual(inverted.msg.field, DEFAULT_FIELD);
  const noLen = decodeMessage('{"type":"hello","robot":{"track_width":0.1,"wheel_radius":0.02}}');
  assert.ok(Math.abs(noLen.msg.robot.length - 0.107) < 1e-12);
  const rep = decodeMessage('{"type":"hello","source":"replay","replay":{"t_start":0,"t_end":30,"file":"out/run.csv"},"requires_token":true}');
  assert.deepEqual(rep.msg.replay, { t_start: 0, t_end: 30, file: "out/run.csv" });
  assert.equal(rep.msg.requires_token, true);
  const repBare = decodeMessage('{"type":"hello","source":"replay"}');
  assert.deepEqual(repBare.msg.replay, { t_start: 0, t_end: null, file: null });
});

test("scene: points, targets with null heading, path; bad points skipped", () => {
  const s = decodeMessage(JSON.stringify({
    type: "scene", version: 14, virtual_points: [[0.52, 0.21, 1.57], [0.6, 0.3, 1.5]],
    targets: [[1, 0, null], [1, 1, 1.57]], path: [[0, 0], [0.1, 0.05], ["x", 1], null],
  }));
  assert.equal(s.kind, "scene");
  assert.equal(s.msg.version, 14);
  assert.equal(s.msg.virtual_points.length, 2);
  assert.deepEqual(s.msg.targets, [[1, 0, null], [1, 1, 1.57]]);
  assert.deepEqual(s.msg.path, [[0, 0, null], [0.1, 0.05, null]]);
  assert.equal(s.warnings.length, 1);
  const empty = decodeMessage('{"type":"scene","version":1}');
  assert.deepEqual([empty.msg.virtual_points, empty.msg.targets, empty.msg.path], [[], [], []]);
});

test("unknown message types are reported as such (ignored, not bad)", () => {
  const d = decodeMessage('{"type":"log","text":"hi"}');
  assert.equal(d.kind, "unknown");
  assert.equal(d.type, "log");
});

test("history: the trails as [x, y] lists; bad points skipped with a warning, never thrown", () => {
  const d = decodeMessage(JSON.stringify({ type: "history", t_first: 0.052, t_last: 12.5, trail: [[0, 0], [0.1, 0.2, 9]], truth: [[0, 0], ["x", 1], null], ref: [] }));
  assert.equal(d.kind, "history");
  assert.deepEqual(d.msg.trail, [[0, 0], [0.1, 0.2]]);
  assert.deepEqual(d.msg.truth, [[0, 0]]);
  assert.deepEqual(d.msg.ref, []);
  assert.equal(d.msg.t_first, 0.052);
  assert.equal(d.msg.t_last, 12.5);
  assert.deepEqual(d.warnings, ["truth: 2 unusable point(s) skipped"]);
  const empty = decodeMessage('{"type":"history","t_first":null,"t_last":null,"trail":[],"truth":[],"ref":[]}');
  assert.equal(empty.kind, "history");
  assert.equal(empty.msg.t_last, null);
  assert.deepEqual(empty.msg.trail, []);
  const odd = decodeMessage('{"type":"history","trail":{"x":1}}');
  assert.deepEqual(odd.msg.trail, []);
  assert.deepEqual(odd.warnings, ["trail: not a list"]);
});

const BOARD = { state: "streaming", lost: false, age_ms: 3.42, bad: 2, duty_lost: 1, status: 0b010001, battery_mv: 7412 };

test("board: a motor board's link, as io/web_server.cc sends it", () => {
  const d = decodeMessage(JSON.stringify({ ...FRAME, board: BOARD }));
  assert.equal(d.kind, "frame");
  assert.deepEqual(d.warnings, []);
  assert.deepEqual(d.msg.board, BOARD);
  const first = decodeMessage(JSON.stringify({ ...FRAME, board: { ...BOARD, state: "connecting", lost: true, age_ms: -1, battery_mv: 0 } }));
  assert.deepEqual(first.warnings, []);
  assert.equal(first.msg.board.age_ms, -1); // no STATE yet
  assert.equal(first.msg.board.lost, true);
  assert.equal(first.msg.board.battery_mv, 0);
});

test("board: absent (the simulated robot) or null is null, without a warning", () => {
  for (const m of [FRAME, { ...FRAME, board: null }]) {
    const d = decodeMessage(JSON.stringify(m));
    assert.equal(d.kind, "frame");
    assert.equal(d.msg.board, null);
    assert.deepEqual(d.warnings, []);
  }
});

test("board: not an object is null with a warning, the frame kept", () => {
  for (const board of ["streaming", 3, true, [1, 2], []]) {
    const d = decodeMessage(JSON.stringify({ ...FRAME, board }));
    assert.equal(d.kind, "frame", JSON.stringify(board));
    assert.equal(d.msg.board, null);
    assert.deepEqual(d.warnings, ["board: unexpected value"]);
    assert.deepEqual(d.msg.pose, FRAME.pose);
  }
});

test("board: wrong types are null with a warning each, missing fields null; never thrown", () => {
  const d = decodeMessage(JSON.stringify({
    ...FRAME,
    board: { state: 1, lost: "false", age_ms: "3", bad: "2", duty_lost: -1, status: 256, battery_mv: 7.5 },
  }));
  assert.equal(d.kind, "frame");
  assert.deepEqual(d.msg.board, { state: null, lost: null, age_ms: null, bad: null, duty_lost: null, status: null, battery_mv: null });
  assert.equal(d.warnings.length, 7, JSON.stringify(d.warnings));
  assert.ok(d.warnings.every((w) => w.startsWith("board.")));
  const some = decodeMessage(JSON.stringify({ ...FRAME, board: { state: "silent", lost: true, extra: { x: 1 } } }));
  assert.deepEqual(some.msg.board, { state: "silent", lost: true, age_ms: null, bad: null, duty_lost: null, status: null, battery_mv: null });
  assert.deepEqual(some.warnings, []);
  const empty = decodeMessage(JSON.stringify({ ...FRAME, board: {} }));
  assert.equal(empty.msg.board.state, null);
  assert.deepEqual(empty.warnings, []);
  const unknown = decodeMessage(JSON.stringify({ ...FRAME, board: { ...BOARD, state: "rebooting" } }));
  assert.equal(unknown.msg.board.state, "rebooting");
  assert.deepEqual(unknown.warnings, ["board.state: unknown state 'rebooting'"]);
  // Numbers JSON cannot carry as numbers arrive as null.
  const inf = decodeMessage(`{"type":"frame","t":1,"pose":[0,0,0],"board":{"age_ms":1e999}}`);
  assert.equal(inf.kind, "frame");
  assert.equal(inf.msg.board.age_ms, null);
});
