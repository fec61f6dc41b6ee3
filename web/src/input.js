// Mouse, touch and keys on the field view.
//
//  left click            set_point at the point
//  left press-drag       set_point with the heading along the drag
//  left drag, path tool  draw a path → follow_path
//  right or middle drag  pan;  wheel: zoom about the cursor;  two fingers: pan + pinch
//  space  HALT   P  path tool   Esc  cancel / point tool   F  fit   C  clear trails   T  truth

export const DRAG_THRESHOLD_PX = 6;

/** Heading of a press-drag from (x0, y0) to (x1, y1) in the world, or null for a click. */
export function dragHeading(x0, y0, x1, y1, pixels, threshold = DRAG_THRESHOLD_PX) {
  if (pixels < threshold) return null;
  return Math.atan2(y1 - y0, x1 - x0);
}

export class FieldInput {
  /**
   * @param {HTMLCanvasElement} canvas
   * @param {import("./geometry.js").ViewTransform} view
   * @param {object} ui shared UI state (tool, drag, drawing)
   * @param {{onPoint(x, y, h), onPath(points), onHalt(), onViewChange(), onCursor(p), onKey(k), canCommand(): boolean, field(): object}} h
   */
  constructor(canvas, view, ui, h) {
    this.canvas = canvas;
    this.view = view;
    this.ui = ui;
    this.h = h;
    this.pointers = new Map();
    this.mode = null; // "pan" | "point" | "path" | "pinch"
    this.start = null;
    this.pinch = null;

    canvas.addEventListener("contextmenu", (e) => e.preventDefault());
    canvas.addEventListener("wheel", (e) => this.wheel(e), { passive: false });
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerup", (e) => this.up(e));
    canvas.addEventListener("pointercancel", (e) => this.cancelPointer(e));
    canvas.addEventListener("pointerleave", () => h.onCursor(null));
    window.addEventListener("keydown", (e) => this.key(e));
  }

  local(e) {
    const r = this.canvas.getBoundingClientRect();
    return { x: e.clientX - r.left, y: e.clientY - r.top };
  }

  clampToField(p) {
    const f = this.h.field();
    return { x: Math.min(Math.max(p.x, f.x_min), f.x_max), y: Math.min(Math.max(p.y, f.y_min), f.y_max) };
  }

  wheel(e) {
    e.preventDefault();
    const p = this.local(e);
    const dy = e.deltaMode === 1 ? e.deltaY * 16 : e.deltaMode === 2 ? e.deltaY * 400 : e.deltaY;
    this.view.zoomAbout(p.x, p.y, Math.exp(-dy * 0.0015));
    this.h.onViewChange(true);
  }

  down(e) {
    const p = this.local(e);
    this.pointers.set(e.pointerId, p);
    this.canvas.setPointerCapture(e.pointerId);
    if (e.pointerType === "touch" && this.pointers.size === 2) {
      // Second finger: pinch/pan; abandon what the first one started.
      this.abort();
      const [a, b] = [...this.pointers.values()];
      this.mode = "pinch";
      this.pinch = { cx: (a.x + b.x) / 2, cy: (a.y + b.y) / 2, d: Math.hypot(a.x - b.x, a.y - b.y) };
      return;
    }
    if (this.mode) return;
    if (e.button === 1 || e.button === 2) {
      e.preventDefault();
      this.mode = "pan";
      this.start = { ...p, last: p };
      this.canvas.style.cursor = "grabbing";
      return;
    }
    if (e.button !== 0) return;
    if (!this.h.canCommand()) return;
    const w = this.view.screenToWorld(p.x, p.y);
    if (this.ui.tool === "path") {
      this.mode = "path";
      this.ui.drawing = [[w.x, w.y]];
      this.start = { ...p, last: p };
    } else {
      this.mode = "point";
      this.start = { ...p, wx: w.x, wy: w.y, far: 0 };
    }
    this.h.onViewChange();
  }

  move(e) {
    const p = this.local(e);
    if (this.pointers.has(e.pointerId)) this.pointers.set(e.pointerId, p);
    this.h.onCursor(this.view.screenToWorld(p.x, p.y));
    if (this.mode === "pinch" && this.pointers.size === 2) {
      const [a, b] = [...this.pointers.values()];
      const cx = (a.x + b.x) / 2;
      const cy = (a.y + b.y) / 2;
      const d = Math.hypot(a.x - b.x, a.y - b.y);
      this.view.pan(cx - this.pinch.cx, cy - this.pinch.cy);
      if (this.pinch.d > 0 && d > 0) this.view.zoomAbout(cx, cy, d / this.pinch.d);
      this.pinch = { cx, cy, d };
      this.h.onViewChange(true);
    } else if (this.mode === "pan") {
      this.view.pan(p.x - this.start.last.x, p.y - this.start.last.y);
      this.start.last = p;
      this.h.onViewChange(true);
    } else if (this.mode === "point") {
      const dist = Math.hypot(p.x - this.start.x, p.y - this.start.y);
      this.start.far = Math.max(this.start.far, dist);
      if (this.start.far >= DRAG_THRESHOLD_PX) {
        const w = this.view.screenToWorld(p.x, p.y);
        this.ui.drag = { x0: this.start.wx, y0: this.start.wy, x1: w.x, y1: w.y };
        this.h.onViewChange();
      }
    } else if (this.mode === "path") {
      const last = this.start.last;
      if (Math.hypot(p.x - last.x, p.y - last.y) >= 2) {
        const w = this.view.screenToWorld(p.x, p.y);
        this.ui.drawing.push([w.x, w.y]);
        this.start.last = p;
        this.h.onViewChange();
      }
    }
  }

  up(e) {
    const p = this.local(e);
    this.pointers.delete(e.pointerId);
    if (this.mode === "pinch") {
      if (this.pointers.size === 0) this.mode = null;
      return;
    }
    if (this.mode === "pan") {
      this.canvas.style.cursor = "";
    } else if (this.mode === "point") {
      const w0 = { x: this.start.wx, y: this.start.wy };
      const w1 = this.view.screenToWorld(p.x, p.y);
      const far = Math.max(this.start.far, Math.hypot(p.x - this.start.x, p.y - this.start.y));
      const h = dragHeading(this.start.wx, this.start.wy, w1.x, w1.y, far);
      this.ui.drag = null;
      this.h.onPoint(w0.x, w0.y, h);
    } else if (this.mode === "path") {
      const pts = this.ui.drawing.map(([x, y]) => {
        const c = this.clampToField({ x, y });
        return [c.x, c.y];
      });
      this.ui.drawing = null;
      if (pts.length >= 2) this.h.onPath(pts);
    }
    this.mode = null;
    this.start = null;
    this.h.onViewChange();
  }

  cancelPointer(e) {
    this.pointers.delete(e.pointerId);
    this.abort();
  }

  /** Drop what is being drawn or dragged, sending nothing. */
  abort() {
    this.mode = null;
    this.start = null;
    this.ui.drag = null;
    this.ui.drawing = null;
    this.canvas.style.cursor = "";
    this.h.onViewChange();
  }

  key(e) {
    const t = e.target;
    const typing = t && (t.tagName === "INPUT" || t.tagName === "SELECT" || t.tagName === "TEXTAREA") && t.type !== "checkbox" && t.type !== "range";
    if (e.code === "Space" || e.key === " ") {
      // HALT always wins, even with a button or an input focused.
      e.preventDefault();
      if (!e.repeat) this.h.onHalt();
      return;
    }
    if (typing || e.ctrlKey || e.metaKey || e.altKey) return;
    const k = e.key.toLowerCase();
    if (k === "escape") {
      this.abort();
      this.h.onKey("escape");
    } else if (["p", "f", "c", "t", "r"].includes(k)) {
      this.h.onKey(k);
    }
  }
}
