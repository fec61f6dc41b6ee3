import { test } from "node:test";
import assert from "node:assert/strict";
import { formatPoses, FIX_STALE_S } from "../../src/poses.js";
import { decodeMessage, POSE_SOURCE_TYPES } from "../../src/decode.js";

const FRAME = { type: "frame", seq: 5, t: 1.5, pose: [0.1, 0.2, 0.3], mode: "idle", vision: 1 };
// As io/web_server.cc sends it (docs/telemetry.md).
const POSES = {
  type: "ssl_vision", fps: 58.2, offset_s: 0.8, lat_p50_ms: 21.34, lat_p99_ms: 24.0, age_s: 0.012,
  fixes: 3480, dropped: 0, filtered: 0,
};
const NONE = { type: null, fps: null, offset_s: null, lat_p50_ms: null, lat_p99_ms: null, age_s: null, fixes: null, dropped: null, filtered: null };

const frameWith = (poses) => decodeMessage(JSON.stringify({ ...FRAME, poses }));

// ------------------------------------------------------------ decodePoses

test("poses: a network pose source's health, as io/web_server.cc sends it", () => {
  const d = frameWith(POSES);
  assert.equal(d.kind, "frame");
  assert.deepEqual(d.warnings, []);
  assert.deepEqual(d.msg.poses, POSES);
  assert.deepEqual([...POSE_SOURCE_TYPES], ["ssl_vision", "udp"]);
  // Before the first datagram: no offset, no latency, no fix yet.
  const first = frameWith({ type: "udp", fps: 0, offset_s: null, lat_p50_ms: null, lat_p99_ms: null, age_s: null, fixes: 0, dropped: 0, filtered: 0 });
  assert.deepEqual(first.warnings, []);
  assert.deepEqual(first.msg.poses, { ...NONE, type: "udp", fps: 0, fixes: 0, dropped: 0, filtered: 0 });
  // A negative offset (the sender's clock ahead) and latency are numbers like any.
  const neg = frameWith({ ...POSES, offset_s: -12.5, lat_p50_ms: -0.2 });
  assert.deepEqual(neg.warnings, []);
  assert.equal(neg.msg.poses.offset_s, -12.5);
  assert.equal(neg.msg.poses.lat_p50_ms, -0.2);
});

test("poses: absent (the simulated camera, no source) or null is null, without a warning", () => {
  for (const m of [FRAME, { ...FRAME, poses: null }]) {
    const d = decodeMessage(JSON.stringify(m));
    assert.equal(d.kind, "frame");
    assert.equal(d.msg.poses, null);
    assert.deepEqual(d.warnings, []);
  }
});

test("poses: not an object is null with a warning, the frame kept", () => {
  for (const poses of ["udp", 3, true, [1, 2], []]) {
    const d = frameWith(poses);
    assert.equal(d.kind, "frame", JSON.stringify(poses));
    assert.equal(d.msg.poses, null);
    assert.deepEqual(d.warnings, ["poses: unexpected value"]);
    assert.deepEqual(d.msg.pose, FRAME.pose);
  }
});

test("poses: wrong types are null with a warning each, missing fields null; never thrown", () => {
  const d = frameWith({
    type: 1, fps: -1, offset_s: "0.8", lat_p50_ms: [21], lat_p99_ms: {}, age_s: -0.1, fixes: 1.5, dropped: -2, filtered: "0",
  });
  assert.equal(d.kind, "frame");
  assert.deepEqual(d.msg.poses, NONE);
  assert.equal(d.warnings.length, 9, JSON.stringify(d.warnings));
  assert.ok(d.warnings.every((w) => w.startsWith("poses.") && w.endsWith(": unexpected value")));
  const some = frameWith({ type: "udp", dropped: 4, extra: { x: 1 } });
  assert.deepEqual(some.msg.poses, { ...NONE, type: "udp", dropped: 4 });
  assert.deepEqual(some.warnings, []);
  const empty = frameWith({});
  assert.deepEqual(empty.msg.poses, NONE);
  assert.deepEqual(empty.warnings, []);
  const unknown = frameWith({ ...POSES, type: "ros" });
  assert.equal(unknown.msg.poses.type, "ros");
  assert.deepEqual(unknown.warnings, ["poses.type: unknown type 'ros'"]);
  // Numbers JSON cannot carry as numbers arrive as null.
  const inf = decodeMessage(`{"type":"frame","t":1,"pose":[0,0,0],"poses":{"type":"udp","lat_p99_ms":1e999}}`);
  assert.equal(inf.kind, "frame");
  assert.equal(inf.msg.poses.lat_p99_ms, null);
});

// ------------------------------------------------------------ formatPoses

test("no network pose source: the group is hidden", () => {
  assert.equal(formatPoses(null), null);
  assert.equal(formatPoses(undefined), null);
  assert.equal(formatPoses("udp"), null);
  assert.equal(formatPoses(frameWith(undefined).msg.poses), null);
});

test("fixes arriving: no error; type, rate, latency, signed offset, age, counts", () => {
  const p = formatPoses(frameWith(POSES).msg.poses);
  assert.equal(p.type, "SSL-Vision");
  assert.equal(p.error, false);
  assert.match(p.typeTitle, /SSL-Vision/);
  assert.doesNotMatch(p.typeTitle, /no fix/);
  assert.equal(p.rate, "58/s");
  assert.match(p.rateTitle, /3480 since the start/);
  assert.equal(p.latency, "p50 21.3 / p99 24.0 ms");
  assert.equal(p.offset, "+0.800 s");
  assert.equal(p.age, "12 ms");
  assert.deepEqual([p.dropped, p.filtered], ["0", "0"]);
  assert.deepEqual([p.droppedWarn, p.filteredWarn], [false, false]);
  const u = formatPoses({ ...POSES, type: "udp", fps: 29.5, offset_s: -0.0123, age_s: 0 });
  assert.equal(u.type, "UDP");
  assert.match(u.typeTitle, /JSON pose datagrams/);
  assert.equal(u.rate, "30/s");
  assert.equal(u.offset, "−0.012 s");
  assert.equal(u.age, "0 ms");
  assert.equal(u.error, false);
  // Rounding to 0.000 takes no minus sign.
  assert.equal(formatPoses({ ...POSES, offset_s: -0.0004 }).offset, "+0.000 s");
  assert.equal(formatPoses({ ...POSES, offset_s: 0 }).offset, "+0.000 s");
  assert.equal(formatPoses({ ...POSES, offset_s: 1234.5678 }).offset, "+1234.568 s");
});

test("the error colour: no fix for more than 0.5 s, or none yet", () => {
  assert.equal(FIX_STALE_S, 0.5);
  assert.equal(formatPoses({ ...POSES, age_s: 0.5 }).error, false); // not more than 0.5 s
  const late = formatPoses({ ...POSES, age_s: 0.51 });
  assert.equal(late.error, true);
  assert.equal(late.age, "510 ms");
  assert.match(late.typeTitle, /no fix for 510 ms/);
  const gone = formatPoses({ ...POSES, fps: 0, age_s: 12.34 });
  assert.equal(gone.error, true);
  assert.equal(gone.age, "12.3 s");
  assert.equal(gone.rate, "0/s");
  assert.equal(formatPoses({ ...POSES, age_s: 1 }).age, "1.0 s");
  const none = formatPoses({ ...POSES, age_s: null, fixes: 0 });
  assert.equal(none.error, true);
  assert.equal(none.age, "none yet");
  assert.match(none.typeTitle, /no fix yet/);
  assert.match(none.rateTitle, /0 since the start/);
});

test("missing fields: — (and the error, the age not being known)", () => {
  const p = formatPoses(frameWith({}).msg.poses);
  assert.equal(p.error, true);
  assert.equal(p.type, "—");
  assert.match(p.typeTitle, /^source type unknown; no fix yet$/);
  assert.deepEqual([p.rate, p.latency, p.offset, p.dropped, p.filtered], ["—", "—", "—", "—", "—"]);
  assert.equal(p.age, "none yet");
  assert.match(p.rateTitle, /— since the start/);
  assert.deepEqual([p.droppedWarn, p.filteredWarn], [false, false]);
  // Fields not there at all (not through the decoder) read the same.
  assert.deepEqual(formatPoses({}), p);
  // One latency known, the other not.
  assert.equal(formatPoses({ ...POSES, lat_p99_ms: null }).latency, "p50 21.3 / p99 — ms");
  assert.equal(formatPoses({ ...POSES, lat_p50_ms: null }).latency, "p50 — / p99 24.0 ms");
  // An unknown type is shown by its name.
  const odd = formatPoses({ ...POSES, type: "ros" });
  assert.equal(odd.type, "ros");
  assert.match(odd.typeTitle, /source type unknown/);
  assert.equal(formatPoses({ ...POSES, type: "constructor" }).type, "constructor");
});

test("dropped and filtered counts above 0 marked", () => {
  const p = formatPoses({ ...POSES, dropped: 3, filtered: 17 });
  assert.deepEqual([p.dropped, p.filtered], ["3", "17"]);
  assert.deepEqual([p.droppedWarn, p.filteredWarn], [true, true]);
  assert.equal(p.error, false); // counts warn, they are not the error
  const d = formatPoses({ ...POSES, dropped: 1 });
  assert.deepEqual([d.droppedWarn, d.filteredWarn], [true, false]);
  const f = formatPoses({ ...POSES, filtered: 1 });
  assert.deepEqual([f.droppedWarn, f.filteredWarn], [false, true]);
});
