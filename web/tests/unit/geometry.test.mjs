import { test } from "node:test";
import assert from "node:assert/strict";
import { ViewTransform, covarianceEllipse, robotOutline, wrapAngle, niceStep, pointSegmentDistance } from "../../src/geometry.js";

const close = (a, b, eps = 1e-9, msg = "") => assert.ok(Math.abs(a - b) <= eps, `${msg} ${a} != ${b} (±${eps})`);

test("world -> screen -> world round-trips, y up on screen", () => {
  const v = new ViewTransform(123.4, 57, 410);
  for (const [x, y] of [[0, 0], [1.5, -2], [-2.5, 2], [1e-3, 7]]) {
    const s = v.worldToScreen(x, y);
    const w = v.screenToWorld(s.x, s.y);
    close(w.x, x, 1e-12);
    close(w.y, y, 1e-12);
  }
  // +y in the world is up (smaller screen y), +x is right.
  assert.ok(v.worldToScreen(0, 1).y < v.worldToScreen(0, 0).y);
  assert.ok(v.worldToScreen(1, 0).x > v.worldToScreen(0, 0).x);
});

test("zoom about a point keeps that point fixed", () => {
  const v = new ViewTransform(100, 300, 200);
  const sx = 417.5;
  const sy = 93.25;
  const before = v.screenToWorld(sx, sy);
  for (const f of [1.25, 0.5, 3, 0.9]) {
    v.zoomAbout(sx, sy, f);
    const after = v.screenToWorld(sx, sy);
    close(after.x, before.x, 1e-12);
    close(after.y, before.y, 1e-12);
  }
  close(v.scale, 100 * 1.25 * 0.5 * 3 * 0.9, 1e-9);
});

test("zoom is clamped and ignores bad factors", () => {
  const v = new ViewTransform(100, 0, 0);
  v.zoomAbout(10, 10, 1e9);
  assert.equal(v.scale, v.maxScale);
  v.zoomAbout(10, 10, 1e-12);
  assert.equal(v.scale, v.minScale);
  const s = v.scale;
  v.zoomAbout(10, 10, NaN);
  v.zoomAbout(10, 10, -2);
  v.zoomAbout(10, 10, 0);
  assert.equal(v.scale, s);
});

test("pan moves the world under the cursor", () => {
  const v = new ViewTransform(100, 0, 0);
  const a = v.screenToWorld(50, 50);
  v.pan(10, -20);
  const b = v.screenToWorld(60, 30);
  close(a.x, b.x);
  close(a.y, b.y);
});

test("fit puts the field inside the canvas, centred", () => {
  const v = new ViewTransform();
  v.fit(-2.5, 2.5, -2, 2, 1000, 800, 20);
  const tl = v.worldToScreen(-2.5, 2);
  const br = v.worldToScreen(2.5, -2);
  assert.ok(tl.x >= 20 - 1e-9 && tl.y >= 20 - 1e-9, JSON.stringify(tl));
  assert.ok(br.x <= 980 + 1e-9 && br.y <= 780 + 1e-9, JSON.stringify(br));
  const c = v.worldToScreen(0, 0);
  close(c.x, 500);
  close(c.y, 400);
  // The limiting dimension touches the margin.
  close(Math.min(tl.x, tl.y), 20, 1e-9);
});

test("covariance ellipse of an axis-aligned covariance", () => {
  const e = covarianceEllipse(4e-6, 0, 1e-6, 2); // σx 2 mm, σy 1 mm
  close(e.a, 2 * 0.002, 1e-12);
  close(e.b, 2 * 0.001, 1e-12);
  close(wrapAngle(e.angle), 0, 1e-12);
  const f = covarianceEllipse(1e-6, 0, 9e-6, 1);
  close(f.a, 0.003, 1e-12);
  close(f.b, 0.001, 1e-12);
  close(Math.abs(f.angle), Math.PI / 2, 1e-12);
});

test("covariance ellipse of a rotated covariance", () => {
  // R(30°) diag(9, 1) R(30°)ᵀ
  const th = Math.PI / 6;
  const c = Math.cos(th);
  const s = Math.sin(th);
  const pxx = 9 * c * c + 1 * s * s;
  const pyy = 9 * s * s + 1 * c * c;
  const pxy = (9 - 1) * c * s;
  const e = covarianceEllipse(pxx, pxy, pyy, 1);
  close(e.a, 3, 1e-12);
  close(e.b, 1, 1e-12);
  close(e.angle, th, 1e-12);
  // The major axis direction is an eigenvector: P v = λ v.
  const vx = Math.cos(e.angle);
  const vy = Math.sin(e.angle);
  close(pxx * vx + pxy * vy, 9 * vx, 1e-9);
  close(pxy * vx + pyy * vy, 9 * vy, 1e-9);
});

test("covariance ellipse: isotropic, degenerate, negative, non-finite", () => {
  const iso = covarianceEllipse(1e-4, 0, 1e-4, 2);
  close(iso.a, 0.02, 1e-12);
  close(iso.b, 0.02, 1e-12);
  assert.equal(iso.angle, 0);
  const zero = covarianceEllipse(0, 0, 0);
  assert.deepEqual([zero.a, zero.b], [0, 0]);
  // Rank one: a line.
  const line = covarianceEllipse(1, 1, 1, 1);
  close(line.a, Math.sqrt(2), 1e-12);
  close(line.b, 0, 1e-12);
  close(line.angle, Math.PI / 4, 1e-12);
  // Lost definiteness to rounding (negative noise): clamped to 0, never NaN.
  const neg = covarianceEllipse(1e-6, 2e-6, 1e-6, 2);
  assert.ok(Number.isFinite(neg.a) && Number.isFinite(neg.b));
  assert.equal(neg.b, 0);
  const allNeg = covarianceEllipse(-1e-6, 0, -2e-6, 2);
  assert.deepEqual([allNeg.a, allNeg.b], [0, 0]);
  assert.equal(covarianceEllipse(NaN, 0, 1), null);
  assert.equal(covarianceEllipse(1, Infinity, 1), null);
  assert.equal(covarianceEllipse(1, 0, 1, NaN), null);
});

test("robot outline: body centred on the pose, along the heading, to scale", () => {
  const robot = { track_width: 0.07, wheel_radius: 0.025, length: 0.075 };
  for (const h of [0, 0.7, Math.PI / 2, -2.5, Math.PI]) {
    const pose = [0.3, -0.2, h];
    const o = robotOutline(pose, robot);
    assert.equal(o.body.length, 4);
    const cx = o.body.reduce((s, p) => s + p[0], 0) / 4;
    const cy = o.body.reduce((s, p) => s + p[1], 0) / 4;
    close(cx, 0.3, 1e-12);
    close(cy, -0.2, 1e-12);
    const side = (a, b) => Math.hypot(b[0] - a[0], b[1] - a[1]);
    // Edge 0-1 runs along the heading: the body length.
    close(side(o.body[0], o.body[1]), 0.075, 1e-12);
    const dir = Math.atan2(o.body[1][1] - o.body[0][1], o.body[1][0] - o.body[0][0]);
    close(Math.cos(dir - h), 1, 1e-12);
    // Narrower than the track: the wheels are beside it.
    assert.ok(side(o.body[1], o.body[2]) < 0.07);
    // Wheels: 2·r long, centred at ±track/2 to the left and right.
    assert.equal(o.wheels.length, 2);
    const lateral = o.wheels.map((w) => {
      const mx = w.reduce((s, p) => s + p[0], 0) / 4 - 0.3;
      const my = w.reduce((s, p) => s + p[1], 0) / 4 + 0.2;
      close(side(w[0], w[1]), 0.05, 1e-12);
      return -Math.sin(h) * mx + Math.cos(h) * my; // robot-frame y
    });
    close(lateral[0], 0.035, 1e-12);
    close(lateral[1], -0.035, 1e-12);
    // The arrow points along the heading.
    const [a, b] = o.arrow;
    close(Math.atan2(b[1] - a[1], b[0] - a[0]), Math.atan2(Math.sin(h), Math.cos(h)), 1e-12);
  }
});

test("robot outline without a length uses 1.07 × track width", () => {
  const o = robotOutline([0, 0, 0], { track_width: 0.1, wheel_radius: 0.02 });
  close(o.body[1][0] - o.body[0][0], 0.107, 1e-12);
});

test("wrapAngle to (-π, π]", () => {
  close(wrapAngle(3 * Math.PI), Math.PI, 1e-12);
  close(wrapAngle(-Math.PI), Math.PI, 1e-12);
  close(wrapAngle(7), 7 - 2 * Math.PI, 1e-12);
  close(wrapAngle(-0.5), -0.5, 1e-15);
});

test("niceStep is 1, 2 or 5 × 10^k and at least minPx", () => {
  for (const scale of [5, 17, 100, 180, 999, 4321, 50000]) {
    const s = niceStep(scale, 60);
    assert.ok(s * scale >= 60 - 1e-9, `${s} at ${scale}`);
    const m = s / 10 ** Math.floor(Math.log10(s) + 1e-12);
    assert.ok([1, 2, 5].some((k) => Math.abs(m - k) < 1e-9), `${s}`);
  }
});

test("point to segment distance", () => {
  close(pointSegmentDistance([0, 1], [-1, 0], [1, 0]), 1);
  close(pointSegmentDistance([3, 4], [0, 0], [0, 0]), 5);
  close(pointSegmentDistance([2, 1], [-1, 0], [1, 0]), Math.SQRT2);
});
