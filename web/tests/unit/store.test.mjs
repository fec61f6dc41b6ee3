import { test } from "node:test";
import assert from "node:assert/strict";
import { Store } from "../../src/store.js";
import { decodeMessage } from "../../src/decode.js";

const frame = (t, x, extra = {}) => decodeMessage(JSON.stringify({ type: "frame", t, pose: [x, 0, 0], ...extra })).msg;

test("frames feed the trail (one dot per 2 mm moved) and the series", () => {
  const s = new Store({ trailCapacity: 100, seriesCapacity: 1000 });
  s.addFrame(frame(0, 0, { seq: 1, error: [0.01, 0, 0] }));
  s.addFrame(frame(0.033, 0.0005, { seq: 2 })); // not moved enough
  s.addFrame(frame(0.066, 0.01, { seq: 3, truth: [0.01, 0, 0] }));
  assert.equal(s.framesReceived, 3);
  assert.equal(s.trail.length, 2);
  assert.equal(s.truthTrail.length, 1);
  assert.equal(s.series.length, 3);
  assert.equal(s.series.get("e_x", 0), 0.01);
  assert.ok(Number.isNaN(s.series.get("e_x", 1)));
  assert.equal(s.lastFrame.t, 0.066);
});

test("seq gaps count as dropped unless the server says", () => {
  const s = new Store();
  s.addFrame(frame(0, 0, { seq: 1 }));
  s.addFrame(frame(0.1, 0, { seq: 4 }));
  assert.equal(s.dropped(), 2);
  s.addFrame(frame(0.2, 0, { seq: 5, dropped: 7 }));
  assert.equal(s.dropped(), 7);
  s.newConnection();
  s.addFrame(frame(0.3, 0, { seq: 1 }));
  assert.equal(s.seqGaps, 2);
});

test("time going backwards (replay seek) clears the history", () => {
  const s = new Store();
  for (let i = 0; i < 10; i++) s.addFrame(frame(i, i * 0.01));
  assert.equal(s.series.length, 10);
  s.addFrame(frame(2, 0.5));
  assert.equal(s.series.length, 1);
  assert.equal(s.trail.length, 1);
  assert.equal(s.resets, 1);
});

test("timing rows only from frames that carry timing", () => {
  const s = new Store();
  s.addFrame(frame(0, 0, { timing: { control: { wake_p99_us: 190, exec_p99_us: 31 } } }));
  s.addFrame(frame(1, 0));
  assert.equal(s.timing.length, 1);
  assert.equal(s.timing.get("wake_p99", 0), 190);
});

test("message rate over the last 2 s", () => {
  const s = new Store();
  for (let i = 0; i < 60; i++) s.noteMessage(1000 + i * (1000 / 30));
  assert.equal(Math.round(s.messageRate(3000)), 30);
  assert.equal(s.messageRate(10000), 0);
});

const history = (o) => decodeMessage(JSON.stringify({ type: "history", ...o })).msg;

test("a late viewer's history fills the trails before any frame", () => {
  const s = new Store({ trailCapacity: 100, seriesCapacity: 1000 });
  s.setHistory(history({ t_first: 0, t_last: 5, trail: [[0, 0], [0.01, 0], [0.02, 0]], truth: [[0, 0], [0.01, 0]], ref: [[0.03, 0]] }));
  assert.equal(s.trail.length, 3);
  assert.equal(s.truthTrail.length, 2);
  assert.equal(s.refTrail.length, 1);
  assert.equal(s.trail.last(0), 0.02);
  assert.equal(s.series.length, 0); // the plots start with the frames
  // The frames continue the trail; a frame at the history's end is not "time going back".
  s.addFrame(frame(5, 0.03));
  assert.equal(s.resets, 0);
  assert.equal(s.trail.length, 4);
});

test("a reconnect to the same run: the server's history replaces the trails, plots kept", () => {
  const s = new Store({ trailCapacity: 100, seriesCapacity: 1000 });
  for (let i = 0; i < 5; i++) s.addFrame(frame(i, i * 0.01));
  s.newConnection();
  s.setHistory(history({ t_first: 0, t_last: 7, trail: [[0, 0], [0.01, 0], [0.02, 0], [0.05, 0], [0.07, 0]] }));
  assert.equal(s.resets, 0);
  assert.equal(s.trail.length, 5);
  assert.equal(s.trail.last(0), 0.07);
  assert.equal(s.truthTrail.length, 0);
  assert.equal(s.series.length, 5);
});

test("a history that ends before what the page saw (a restarted server) clears everything", () => {
  const s = new Store({ trailCapacity: 100, seriesCapacity: 1000 });
  for (let i = 0; i < 5; i++) s.addFrame(frame(10 + i, i * 0.01));
  s.setHistory(history({ t_first: 0, t_last: 1, trail: [[1, 1]] }));
  assert.equal(s.resets, 1);
  assert.equal(s.series.length, 0);
  assert.equal(s.trail.length, 1);
  // Its frames follow without another reset.
  s.addFrame(frame(1.1, 1));
  assert.equal(s.resets, 1);
  // An empty history (nothing recorded yet) after frames: another run too.
  s.setHistory(history({ t_first: null, t_last: null }));
  assert.equal(s.resets, 2);
  assert.equal(s.trail.length, 0);
  s.addFrame(frame(0, 0));
  assert.equal(s.resets, 2);
});
