import { test } from "node:test";
import assert from "node:assert/strict";
import { formatBoard, statusBitNames, STATUS_BIT_NAMES } from "../../src/board.js";
import { decodeMessage } from "../../src/decode.js";

const OK = { state: "streaming", lost: false, age_ms: 3.6, bad: 0, duty_lost: 0, status: 0, battery_mv: 7412 };

test("no board: the group is hidden", () => {
  assert.equal(formatBoard(null), null);
  assert.equal(formatBoard(undefined), null);
  // A frame of the simulated robot, through the decoder.
  const d = decodeMessage('{"type":"frame","t":1,"pose":[0,0,0]}');
  assert.equal(formatBoard(d.msg.board), null);
});

test("a streaming link: no error; age, battery with 2 decimals, counts, status ok", () => {
  const b = formatBoard(OK);
  assert.equal(b.state, "streaming");
  assert.equal(b.error, false);
  assert.equal(b.age, "4 ms");
  assert.equal(b.battery, "7.41 V");
  assert.equal(b.bad, "0");
  assert.equal(b.dutyLost, "0");
  assert.equal(b.status, "ok");
  assert.deepEqual([b.badWarn, b.dutyLostWarn, b.statusWarn], [false, false, false]);
  assert.equal(formatBoard({ ...OK, battery_mv: 12000 }).battery, "12.00 V");
  assert.equal(formatBoard({ ...OK, battery_mv: 5 }).battery, "0.01 V");
});

test("the error colour: lost, any state but streaming, or not known", () => {
  const lost = formatBoard({ ...OK, state: "silent", lost: true });
  assert.equal(lost.error, true);
  assert.equal(lost.state, "silent (lost)");
  assert.match(lost.stateTitle, /halted/);
  for (const state of ["connecting", "silent", "closed", "rebooting"]) {
    const b = formatBoard({ ...OK, state });
    assert.equal(b.error, true, state);
    assert.equal(b.state, state);
  }
  assert.equal(formatBoard({ ...OK, lost: true }).error, true); // lost while still streaming
  assert.equal(formatBoard({ ...OK, lost: null }).error, true);
  const none = formatBoard({ state: null, lost: null, age_ms: null, bad: null, duty_lost: null, status: null, battery_mv: null });
  assert.equal(none.error, true);
  assert.equal(none.state, "—");
  assert.deepEqual([none.age, none.battery, none.bad, none.dutyLost, none.status], ["—", "—", "—", "—", "—"]);
  assert.equal(formatBoard({ state: null, lost: true }).state, "lost");
  assert.equal(formatBoard({ state: "constructor", lost: false }).stateTitle, "link state unknown");
});

test("no STATE yet, no battery measured", () => {
  const b = formatBoard({ ...OK, state: "connecting", lost: true, age_ms: -1, battery_mv: 0 });
  assert.equal(b.age, "none yet");
  assert.equal(b.battery, "—");
  assert.equal(formatBoard({ ...OK, age_ms: 0 }).age, "0 ms");
  assert.equal(formatBoard({ ...OK, age_ms: 1234.5 }).age, "1235 ms");
});

test("status bits by name (docs/board.md); counts above 0 marked", () => {
  assert.deepEqual(STATUS_BIT_NAMES, ["watchdog", "bad transition", "rx error", "reset", "clamped", "over-current"]);
  assert.deepEqual(statusBitNames(0), []);
  assert.deepEqual(statusBitNames(0b111111), STATUS_BIT_NAMES);
  assert.deepEqual(statusBitNames(1 << 3), ["reset"]);
  assert.deepEqual(statusBitNames(0b11000000), ["bit 6", "bit 7"]);
  const b = formatBoard({ ...OK, status: 0b100001, bad: 3, duty_lost: 12 });
  assert.equal(b.status, "watchdog, over-current");
  assert.deepEqual([b.badWarn, b.dutyLostWarn, b.statusWarn], [true, true, true]);
  assert.deepEqual([b.bad, b.dutyLost], ["3", "12"]);
  assert.equal(formatBoard({ ...OK, status: 0b10110 }).status, "bad transition, rx error, clamped");
});
