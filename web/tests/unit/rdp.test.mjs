import { test } from "node:test";
import assert from "node:assert/strict";
import { rdp, simplifyToFit, roundPath, pointSegmentDistance } from "../../src/geometry.js";
import { followPath, followPathFits, encodeRequest, byteLength, MAX_LINE_BYTES } from "../../src/protocol.js";
import { rng } from "../../tools/fake_sim.mjs";

test("RDP keeps the endpoints and drops collinear points", () => {
  const line = Array.from({ length: 101 }, (_, i) => [i / 100, 2 * (i / 100)]);
  assert.deepEqual(rdp(line, 1e-9), [line[0], line[100]]);
  const corner = [[0, 0], [0.5, 0], [1, 0], [1, 0.5], [1, 1]];
  assert.deepEqual(rdp(corner, 0.01), [[0, 0], [1, 0], [1, 1]]);
  assert.deepEqual(rdp([[1, 2]], 0.1), [[1, 2]]);
  assert.deepEqual(rdp([], 0.1), []);
});

test("RDP: every dropped point is within eps of the result", () => {
  const r = rng(3);
  const pts = [];
  let x = 0;
  let y = 0;
  for (let i = 0; i < 2000; i++) {
    x += 0.003 + 0.002 * r.g();
    y += 0.004 * r.g();
    pts.push([x, y]);
  }
  const eps = 0.01;
  const out = rdp(pts, eps);
  assert.deepEqual(out[0], pts[0]);
  assert.deepEqual(out[out.length - 1], pts[pts.length - 1]);
  assert.ok(out.length < pts.length / 3, `${out.length}`);
  // Each original point is within eps of the simplified polyline.
  for (const p of pts) {
    let d = Infinity;
    for (let i = 1; i < out.length; i++) d = Math.min(d, pointSegmentDistance(p, out[i - 1], out[i]));
    assert.ok(d <= eps + 1e-12, `${d}`);
  }
});

test("RDP handles a closed loop (first point = last point)", () => {
  const loop = Array.from({ length: 200 }, (_, i) => [Math.cos((i / 199) * 2 * Math.PI), Math.sin((i / 199) * 2 * Math.PI)]);
  const out = rdp(loop, 0.01);
  assert.ok(out.length > 4);
  assert.deepEqual(out[0], loop[0]);
  assert.deepEqual(out[out.length - 1], loop[199]);
});

test("a 10 000-point scribble fits one 4096-byte follow_path line", () => {
  const r = rng(42);
  const pts = [];
  let x = 0;
  let y = 0;
  let h = 0;
  for (let i = 0; i < 10000; i++) {
    h += 0.3 * r.g();
    x = Math.max(-2.4, Math.min(2.4, x + 0.004 * Math.cos(h)));
    y = Math.max(-1.9, Math.min(1.9, y + 0.004 * Math.sin(h)));
    pts.push([x + 0.0005 * r.g(), y + 0.0005 * r.g()]);
  }
  const v = 0.3;
  const res = simplifyToFit(pts, (p) => followPathFits(p, v));
  assert.ok(res, "simplified");
  const line = encodeRequest(followPath(res.points, v), 4294967295);
  assert.ok(byteLength(line) <= MAX_LINE_BYTES, `${byteLength(line)} bytes`);
  assert.ok(res.points.length >= 100, `kept only ${res.points.length} points`);
  // Uses the budget well (no needless loss of detail): within 15 % of it.
  assert.ok(byteLength(line) > 0.85 * MAX_LINE_BYTES, `${byteLength(line)} bytes`);
  // Endpoints kept (to the mm).
  assert.deepEqual(res.points[0], roundPath([pts[0]])[0]);
  assert.deepEqual(res.points[res.points.length - 1], roundPath([pts[pts.length - 1]])[0]);
  // No two consecutive points coincide (the server refuses that).
  for (let i = 1; i < res.points.length; i++) assert.notDeepEqual(res.points[i], res.points[i - 1]);
  // Parses back as the protocol's shape.
  const o = JSON.parse(line);
  assert.equal(o.cmd, "follow_path");
  assert.ok(o.points.every((p) => p.length === 2 && p.every(Number.isFinite)));
});

test("a short path is sent nearly as drawn; a dot is refused", () => {
  const pts = [[0, 0], [0.1, 0.0001], [0.2, 0.1]];
  const res = simplifyToFit(pts, (p) => followPathFits(p, 0.3));
  assert.deepEqual(res.points, [[0, 0], [0.1, 0], [0.2, 0.1]]);
  assert.equal(simplifyToFit([[0.1, 0.1], [0.1002, 0.1001]], () => true), null);
});

test("roundPath rounds to mm, removes -0 and repeated points", () => {
  assert.deepEqual(roundPath([[-0.0001, 0.12345], [0.0002, 0.1234], [1, 1]]), [[0, 0.123], [1, 1]]);
  assert.equal(JSON.stringify(roundPath([[-0.0001, -0.0004]])), "[[0,0]]");
});
