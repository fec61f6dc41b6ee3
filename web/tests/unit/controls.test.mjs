import { test } from "node:test";
import assert from "node:assert/strict";
import { applyMotionControls, takesMotion, MOTION_CONTROL_IDS } from "../../src/controls.js";
import { decodeMessage } from "../../src/decode.js";

// A document with the page's motion controls (and a control that is not one).
function fakeDoc() {
  const el = (id, children = []) => ({ id, hidden: false, children, querySelectorAll: () => children });
  const button = (id) => ({ id, disabled: false });
  const els = {
    halt: { ...el("halt"), disabled: false },
    "motion-tools": el("motion-tools", [button("tool-point"), button("tool-path"), button("path-speed"), button("pad-speed")]),
    "pad-wrap": el("pad-wrap"),
    hint: el("hint"),
    "btn-fit": { ...el("btn-fit"), disabled: false },
  };
  return { els, getElementById: (id) => els[id] ?? null };
}

const hello = (source) => decodeMessage(JSON.stringify({ type: "hello", source, field: { x_min: -1, x_max: 1, y_min: -1, y_max: 1 }, robot: { track_width: 0.07 } })).msg;

test("a replay's hello hides HALT, the Point and Path tools, their speeds and the velocity pad", () => {
  const doc = fakeDoc();
  assert.equal(applyMotionControls(doc, hello("replay")), false);
  for (const id of MOTION_CONTROL_IDS) assert.equal(doc.els[id].hidden, true, id);
  assert.equal(doc.els.halt.disabled, true);
  for (const c of doc.els["motion-tools"].children) assert.equal(c.disabled, true, c.id);
  // The view's own controls stay.
  assert.equal(doc.els["btn-fit"].hidden, false);
  assert.equal(doc.els["btn-fit"].disabled, false);
});

test("a live run's hello shows them again (a page that reconnects to another server)", () => {
  const doc = fakeDoc();
  applyMotionControls(doc, hello("replay"));
  assert.equal(applyMotionControls(doc, hello("run")), true);
  for (const id of MOTION_CONTROL_IDS) assert.equal(doc.els[id].hidden, false, id);
  assert.equal(doc.els.halt.disabled, false);
  for (const c of doc.els["motion-tools"].children) assert.equal(c.disabled, false, c.id);
});

test("before any hello nothing is offered: the page does not know yet whether it may command", () => {
  const doc = fakeDoc();
  assert.equal(applyMotionControls(doc, null), false);
  assert.equal(doc.els.halt.hidden, true);
  assert.equal(takesMotion(null), false);
  assert.equal(takesMotion(hello("run")), true);
  assert.equal(takesMotion(hello("replay")), false);
  // A hello without a source is a live run's (decode's default).
  assert.equal(takesMotion(decodeMessage('{"type":"hello"}').msg), true);
});

test("the page's HTML has every motion control, hidden until the hello", async () => {
  const { readFile } = await import("node:fs/promises");
  const html = await readFile(new URL("../../src/index.html", import.meta.url), "utf8");
  for (const id of ["halt", "motion-tools", "pad-wrap"]) {
    assert.match(html, new RegExp(`id="${id}"[^>]*\\bhidden\\b`), id);
  }
  for (const id of ["tool-point", "tool-path", "path-speed", "pad-speed"]) {
    const inside = html.slice(html.indexOf('id="motion-tools"'), html.indexOf('<span class="sep"></span>\n      </div>'));
    assert.ok(inside.includes(`id="${id}"`), `${id} is inside #motion-tools`);
  }
});
