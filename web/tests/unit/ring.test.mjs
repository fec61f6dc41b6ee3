import { test } from "node:test";
import assert from "node:assert/strict";
import { Ring } from "../../src/ring.js";

test("push and read, oldest first", () => {
  const r = new Ring(4, ["t", "v"]);
  assert.equal(r.length, 0);
  assert.ok(Number.isNaN(r.last("t")));
  r.push(1, 10);
  r.push(2, 20);
  assert.equal(r.length, 2);
  assert.deepEqual([...r.slice("t")], [1, 2]);
  assert.deepEqual([...r.slice("v")], [10, 20]);
  assert.equal(r.last("v"), 20);
  assert.ok(r.cols.every((c) => c instanceof Float64Array && c.length === 4));
});

test("wraps at capacity, dropping the oldest", () => {
  const r = new Ring(3, ["t"]);
  for (let i = 1; i <= 7; i++) r.push(i);
  assert.equal(r.length, 3);
  assert.equal(r.capacity, 3);
  assert.deepEqual([...r.slice("t")], [5, 6, 7]);
  assert.equal(r.get("t", 0), 5);
  assert.equal(r.get(0, 2), 7);
  assert.equal(r.total, 7);
  const seen = [];
  const r2 = new Ring(3, ["x", "y"]);
  for (let i = 0; i < 5; i++) r2.push(i, -i);
  r2.forEach2("x", "y", (x, y) => seen.push([x, y]));
  assert.deepEqual(seen, [[2, -2], [3, -3], [4, -4]]);
});

test("10 000-point trail keeps exactly the last 10 000", () => {
  const r = new Ring(10000, ["x", "y"]);
  for (let i = 0; i < 25001; i++) r.push(i, 2 * i);
  assert.equal(r.length, 10000);
  assert.equal(r.get("x", 0), 15001);
  assert.equal(r.get("y", 9999), 50000);
});

test("missing or non-numeric values become NaN", () => {
  const r = new Ring(2, ["a", "b", "c"]);
  r.push(1, "2");
  assert.equal(r.get("a", 0), 1);
  assert.ok(Number.isNaN(r.get("b", 0)));
  assert.ok(Number.isNaN(r.get("c", 0)));
});

test("lowerBound finds the window start in a wrapped time column", () => {
  const r = new Ring(5, ["t"]);
  for (let i = 0; i < 8; i++) r.push(i * 0.5); // keeps 1.5 .. 3.5
  assert.equal(r.lowerBound("t", 0), 0);
  assert.equal(r.lowerBound("t", 2.5), 2);
  assert.equal(r.lowerBound("t", 2.6), 3);
  assert.equal(r.lowerBound("t", 99), 5);
});

test("clear empties and bumps the generation", () => {
  const r = new Ring(3, ["t"]);
  r.push(1);
  const g = r.generation;
  r.clear();
  assert.equal(r.length, 0);
  assert.equal(r.generation, g + 1);
  r.push(9);
  assert.deepEqual([...r.slice("t")], [9]);
});

test("bad capacity is refused", () => {
  assert.throws(() => new Ring(0), RangeError);
  assert.throws(() => new Ring(2.5), RangeError);
});
