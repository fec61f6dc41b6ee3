import { test } from "node:test";
import assert from "node:assert/strict";
import { windowData, normaliser, spanRange } from "../../src/plotdata.js";
import { Ring } from "../../src/ring.js";

test("small windows pass through, NaN becomes null", () => {
  const r = new Ring(10, ["t", "a"]);
  r.push(0, 1);
  r.push(1, NaN);
  r.push(2, 3);
  const [x, a] = windowData(r, "t", ["a"], 0, 3);
  assert.deepEqual(x, [0, 1, 2]);
  assert.deepEqual(a, [1, null, 3]);
  const [x2, f] = windowData(r, "t", [(i) => r.get("a", i) * 2], 1, 3);
  assert.deepEqual(x2, [1, 2]);
  assert.deepEqual(f, [null, 6]);
});

test("min/max decimation keeps a one-sample spike", () => {
  const n = 20000;
  const r = new Ring(n, ["t", "v"]);
  for (let i = 0; i < n; i++) r.push(i / 30, i === 12345 ? 900 : Math.sin(i / 100));
  const [x, v] = windowData(r, "t", ["v"], 0, n, 500);
  assert.ok(x.length <= 1000 && x.length >= 990, `${x.length}`);
  assert.equal(Math.max(...v), 900);
  assert.ok(Math.min(...v) <= -0.999);
  for (let i = 1; i < x.length; i++) assert.ok(x[i] >= x[i - 1]);
});

test("normaliser: the first finite non-zero value", () => {
  const r = new Ring(5, ["t", "a"]);
  r.push(0, NaN);
  r.push(1, 0);
  r.push(2, 0.61);
  assert.equal(normaliser(r, "a"), 0.61);
  assert.equal(normaliser(new Ring(2, ["t", "a"]), "a"), 1);
});

test("y ranges are at least the minimum span, padded otherwise", () => {
  const f = spanRange(2);
  assert.deepEqual(f(null, 0, 0), [-1.1, 1.1]);
  assert.deepEqual(f(null, null, null), [-1.1, 1.1]);
  const [a, b] = f(null, 5, 5.1);
  assert.ok(Math.abs(b - a - 2.2) < 1e-12 && a < 5 && b > 5.1);
  const [lo, hi] = f(null, -10, 10);
  assert.ok(lo < -10 && hi > 10);
});
