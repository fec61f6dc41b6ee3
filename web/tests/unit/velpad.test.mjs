import { test } from "node:test";
import assert from "node:assert/strict";
import { padToVelocity, RENEW_MS } from "../../src/velpad.js";
import { dragHeading } from "../../src/input.js";

const close = (a, b, eps = 1e-3) => assert.ok(Math.abs(a - b) <= eps, `${a} != ${b}`);

test("screen up is world +y, right is +x, left is ±π, down is −π/2", () => {
  close(padToVelocity(0, -50, 50, 0.3).angle, Math.PI / 2);
  close(padToVelocity(50, 0, 50, 0.3).angle, 0);
  close(Math.abs(padToVelocity(-50, 0, 50, 0.3).angle), Math.PI);
  close(padToVelocity(0, 50, 50, 0.3).angle, -Math.PI / 2);
  close(padToVelocity(30, -30, 50, 0.3).angle, Math.PI / 4);
});

test("v grows with the radius up to the max speed at the rim, and stays there beyond", () => {
  assert.equal(padToVelocity(0, 0, 50, 0.3).v, 0);
  assert.equal(padToVelocity(2, 0, 50, 0.3).v, 0); // dead zone
  close(padToVelocity(50, 0, 50, 0.3).v, 0.3);
  close(padToVelocity(0, -500, 50, 0.3).v, 0.3);
  const a = padToVelocity(20, 0, 50, 0.3).v;
  const b = padToVelocity(35, 0, 50, 0.3).v;
  assert.ok(a > 0 && b > a && b < 0.3);
  // Linear beyond the dead zone.
  const dz = 0.08;
  close(padToVelocity(25, 0, 50, 0.4).v, ((0.5 - dz) / (1 - dz)) * 0.4);
});

test("renewal is well inside the server's 0.5 s watchdog", () => {
  assert.ok(RENEW_MS <= 250);
});

test("press-drag heading: world direction of the drag; a click has none", () => {
  assert.equal(dragHeading(0, 0, 1, 1, 3), null);
  close(dragHeading(0, 0, 0, 1, 40), Math.PI / 2);
  close(dragHeading(1, 1, 0, 1, 40), Math.PI);
});
