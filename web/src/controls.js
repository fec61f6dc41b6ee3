// The motion controls (HALT, the Point and Path tools with their speeds, the
// velocity pad) are offered only by a server that takes motion commands. The
// hello says which: `source` "replay" plays a log back and refuses them, so
// the page hides them there (and before any hello, not knowing yet).

export const MOTION_CONTROL_IDS = ["halt", "motion-tools", "pad-wrap", "hint"];

/** Whether the server of this (decoded) hello takes motion commands; false before a hello. */
export function takesMotion(hello) {
  return !!hello && hello.source !== "replay";
}

/**
 * Show or hide the motion controls of `doc` (anything with getElementById)
 * for `hello`; the controls inside are disabled too, so that no key or
 * focus reaches a hidden one. Returns takesMotion(hello).
 */
export function applyMotionControls(doc, hello) {
  const on = takesMotion(hello);
  for (const id of MOTION_CONTROL_IDS) {
    const el = doc.getElementById(id);
    if (!el) continue;
    el.hidden = !on;
    if ("disabled" in el) el.disabled = !on;
    for (const c of el.querySelectorAll?.("button, input, select") ?? []) c.disabled = !on;
  }
  return on;
}
