import { test } from "node:test";
import assert from "node:assert/strict";
import * as P from "../../src/protocol.js";

test("request shapes are those of docs/protocol.md", () => {
  assert.equal(P.encodeRequest(P.setPoint(1, 0.5)), '{"cmd":"set_point","x":1,"y":0.5}');
  assert.equal(P.encodeRequest(P.setPoint(1, 0.5, 1.57), 7), '{"cmd":"set_point","x":1,"y":0.5,"h":1.57,"id":7}');
  assert.equal(P.encodeRequest(P.setPoint(1, 0.5, null, 0.02), 1), '{"cmd":"set_point","x":1,"y":0.5,"tolerance":0.02,"id":1}');
  assert.equal(P.encodeRequest(P.setVelocity(0.2, 1.3), 1), '{"cmd":"set_velocity","v":0.2,"angle":1.3,"id":1}');
  assert.equal(P.encodeRequest(P.setVelocity(0.1, 0, 0.5, "robot")), '{"cmd":"set_velocity","v":0.1,"angle":0,"w":0.5,"frame":"robot"}');
  assert.equal(P.encodeRequest(P.setAngularVelocity(-1.5)), '{"cmd":"set_angular_velocity","w":-1.5}');
  assert.equal(P.encodeRequest(P.followPath([[0, 0], [1, 0.5], [2, 0]], 0.3)), '{"cmd":"follow_path","v":0.3,"points":[[0,0],[1,0.5],[2,0]]}');
  assert.equal(P.encodeRequest(P.setTrajectory([[1, 0], [0, 0, 0]])), '{"cmd":"set_trajectory","points":[[1,0],[0,0,0]]}');
  assert.equal(P.encodeRequest(P.halt()), '{"cmd":"halt"}');
  assert.equal(P.encodeRequest(P.status(), 9), '{"cmd":"status","id":9}');
  assert.equal(P.encodeRequest(P.auth("s3cret"), 1), '{"cmd":"auth","token":"s3cret","id":1}');
  assert.equal(P.encodeRequest(P.replaySeek(12.5), 2), '{"cmd":"replay_seek","t":12.5,"id":2}');
  assert.equal(P.encodeRequest(P.replaySpeed(0), 3), '{"cmd":"replay_speed","speed":0,"id":3}');
});

test("builders refuse what the server would refuse as not finite", () => {
  assert.throws(() => P.setPoint(NaN, 0), TypeError);
  assert.throws(() => P.setPoint(0, Infinity), TypeError);
  assert.throws(() => P.setVelocity(0.1, "0"), TypeError);
  assert.throws(() => P.setVelocity(0.1, 0, null, "left"), TypeError);
  assert.throws(() => P.followPath([[0, NaN]], 0.3), TypeError);
  assert.throws(() => P.replaySpeed(-1), RangeError);
  assert.throws(() => P.replaySpeed(101), RangeError);
  // Non-finite values never reach JSON.stringify (it would write null).
});

test("ids: increasing numbers, one a request, id last", () => {
  const t = new P.RequestTracker();
  const a = t.prepare(P.halt());
  const b = t.prepare(P.setPoint(0.4, 0.3));
  assert.equal(a.id, 1);
  assert.equal(b.id, 2);
  assert.equal(a.text, '{"cmd":"halt","id":1}');
  assert.ok(b.text.endsWith(',"id":2}'));
  assert.equal(t.pending.size, 2);
});

test("replies are matched by id, or to the oldest when the server could not read the id", () => {
  const t = new P.RequestTracker();
  const a = t.prepare(P.halt());
  const b = t.prepare(P.status());
  const c = t.prepare(P.setPoint(9, 9));
  const mb = t.match({ ok: true, id: b.id });
  assert.equal(mb.request.req.cmd, "status");
  const mc = t.match({ ok: false, id: c.id, error: "set_point: x = 9 m is outside the field" });
  assert.equal(mc.request.req.cmd, "set_point");
  const ma = t.match({ ok: false, id: null, error: "not valid JSON" });
  assert.equal(ma.request.id, a.id);
  assert.equal(t.pending.size, 0);
  const none = t.match({ ok: true, id: 77 });
  assert.equal(none.request, null);
});

test("unanswered requests expire; a closed connection drains them", () => {
  let now = 0;
  const t = new P.RequestTracker({ now: () => now, timeoutMs: 5000 });
  t.prepare(P.halt());
  now = 4000;
  t.prepare(P.status());
  now = 5001;
  const e = t.expire();
  assert.deepEqual(e.map((x) => x.req.cmd), ["halt"]);
  assert.deepEqual(t.drain().map((x) => x.req.cmd), ["status"]);
  assert.equal(t.pending.size, 0);
});

test("byte length counts UTF-8 bytes", () => {
  assert.equal(P.byteLength("é"), 2);
  assert.equal(P.MAX_LINE_BYTES, 4096);
  const pts = Array.from({ length: 680 }, (_, i) => [i % 2, 0]);
  // docs/protocol.md: about 680 points of "[0,0]," fit.
  assert.equal(P.followPathFits(pts.slice(0, 600), 0.3), true);
  assert.equal(P.followPathFits(Array.from({ length: 1000 }, () => [0.123, 0.456]), 0.3), false);
});
