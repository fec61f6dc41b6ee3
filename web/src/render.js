// Drawing the field view on a 2D canvas: a cached static layer (field, grid,
// axes) and, each animation frame, the trails (one path each), the scene,
// the reference, the ghost of the true pose, the robot and its covariance
// ellipse, and what the user is drawing.

import { covarianceEllipse, robotOutline, niceStep } from "./geometry.js";

export const DOTS_PER_PATH = 512;

export const COLORS = {
  background: "#07090d",
  field: "#0e131a",
  fieldEdge: "#3a475a",
  gridMinor: "#151c26",
  gridMajor: "#1f2935",
  axis: "#3f5068",
  label: "#6f7d92",
  trail: "rgba(255,255,255,0.9)",
  truthTrail: "rgba(90,200,120,0.55)",
  refTrail: "rgba(255,70,70,0.55)",
  virtualPoint: "#ff3b3b",
  ref: "#ff6b6b",
  target: "#ffb000",
  path: "rgba(80,190,255,0.75)",
  drawing: "#50beff",
  robotBody: "#3d6fb6",
  robotEdge: "#cfe0ff",
  wheel: "#1a1f27",
  wheelEdge: "#8893a5",
  heading: "#ffd54a",
  ellipse: "rgba(0,229,255,0.9)",
  ghost: "rgba(120,230,150,0.35)",
  ghostEdge: "rgba(140,240,170,0.8)",
};

export class Renderer {
  constructor(canvas, view, store, ui) {
    this.canvas = canvas;
    this.g = canvas.getContext("2d", { alpha: false });
    this.view = view;
    this.store = store;
    this.ui = ui;
    this.dpr = 1;
    this.w = 0;
    this.h = 0;
    this.staticLayer = document.createElement("canvas");
    this.staticKey = "";
    this.trailLayer = document.createElement("canvas");
    this.trailKey = "";
    this.trailState = null; // per trail: generation, total drawn, rows overwritten at the last full draw
    this.trailFullDraws = 0;
    this.forceFullTrails = false; // the benchmark's worst case: every frame a full redraw
    this.draws = 0;
    this.lastDrawMs = 0;
  }

  /** Match the backing store to the CSS size × devicePixelRatio. Returns true when it changed. */
  resize() {
    const dpr = window.devicePixelRatio || 1;
    const r = this.canvas.getBoundingClientRect();
    const w = Math.max(1, Math.round(r.width));
    const h = Math.max(1, Math.round(r.height));
    if (w === this.w && h === this.h && dpr === this.dpr) return false;
    this.w = w;
    this.h = h;
    this.dpr = dpr;
    this.canvas.width = Math.round(w * dpr);
    this.canvas.height = Math.round(h * dpr);
    this.staticLayer.width = this.canvas.width;
    this.staticLayer.height = this.canvas.height;
    this.staticKey = "";
    this.trailLayer.width = this.canvas.width;
    this.trailLayer.height = this.canvas.height;
    this.trailKey = "";
    return true;
  }

  field() {
    return this.store.hello?.field ?? { x_min: -2.5, x_max: 2.5, y_min: -2, y_max: 2 };
  }

  drawStatic() {
    const v = this.view;
    const f = this.field();
    const key = [v.scale, v.tx, v.ty, this.w, this.h, this.dpr, f.x_min, f.x_max, f.y_min, f.y_max].join(",");
    if (key === this.staticKey) return;
    this.staticKey = key;
    const g = this.staticLayer.getContext("2d", { alpha: false });
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    g.fillStyle = COLORS.background;
    g.fillRect(0, 0, this.w, this.h);

    const a = v.worldToScreen(f.x_min, f.y_max);
    const b = v.worldToScreen(f.x_max, f.y_min);
    g.fillStyle = COLORS.field;
    g.fillRect(a.x, a.y, b.x - a.x, b.y - a.y);

    // Grid: minor every `step`, major every 5 steps (or the next nice step).
    const step = niceStep(v.scale, 28);
    const major = niceStep(v.scale, 110);
    const tl = v.screenToWorld(0, 0);
    const br = v.screenToWorld(this.w, this.h);
    const x0 = Math.max(f.x_min, tl.x);
    const x1 = Math.min(f.x_max, br.x);
    const y0 = Math.max(f.y_min, br.y);
    const y1 = Math.min(f.y_max, tl.y);
    g.save();
    g.beginPath();
    g.rect(a.x, a.y, b.x - a.x, b.y - a.y);
    g.clip();
    for (const [s, color] of [
      [step, COLORS.gridMinor],
      [major, COLORS.gridMajor],
    ]) {
      g.strokeStyle = color;
      g.lineWidth = 1;
      g.beginPath();
      for (let x = Math.ceil(x0 / s) * s; x <= x1 + 1e-9; x += s) {
        const sx = Math.round(v.worldToScreen(x, 0).x) + 0.5;
        g.moveTo(sx, a.y);
        g.lineTo(sx, b.y);
      }
      for (let y = Math.ceil(y0 / s) * s; y <= y1 + 1e-9; y += s) {
        const sy = Math.round(v.worldToScreen(0, y).y) + 0.5;
        g.moveTo(a.x, sy);
        g.lineTo(b.x, sy);
      }
      g.stroke();
    }
    // Axes through the origin.
    const o = v.worldToScreen(0, 0);
    g.strokeStyle = COLORS.axis;
    g.lineWidth = 1.5;
    g.beginPath();
    g.moveTo(a.x, o.y);
    g.lineTo(b.x, o.y);
    g.moveTo(o.x, a.y);
    g.lineTo(o.x, b.y);
    g.stroke();
    g.restore();

    g.strokeStyle = COLORS.fieldEdge;
    g.lineWidth = 1.5;
    g.strokeRect(a.x, a.y, b.x - a.x, b.y - a.y);

    // Labels of the major lines, along the field's bottom and left edges (or the view's).
    g.fillStyle = COLORS.label;
    g.font = "11px ui-monospace, SFMono-Regular, Menlo, monospace";
    const digits = major >= 1 ? 0 : major >= 0.1 ? 1 : major >= 0.01 ? 2 : 3;
    const ly = Math.min(b.y, this.h - 4) + (b.y + 16 < this.h ? 14 : -4);
    g.textAlign = "center";
    g.textBaseline = "alphabetic";
    for (let x = Math.ceil(x0 / major) * major; x <= x1 + 1e-9; x += major) {
      const sx = v.worldToScreen(x, 0).x;
      g.fillText(fmt(x, digits), sx, ly);
    }
    g.textAlign = "right";
    g.textBaseline = "middle";
    const lx = Math.max(a.x, 40) - 6;
    for (let y = Math.ceil(y0 / major) * major; y <= y1 + 1e-9; y += major) {
      const sy = v.worldToScreen(0, y).y;
      g.fillText(fmt(y, digits), lx, sy);
    }
    // Axis arrows and names at the origin.
    g.fillStyle = "#8796ad";
    g.textAlign = "left";
    g.textBaseline = "bottom";
    g.fillText("x [m]", Math.min(b.x, this.w) - 38, o.y - 4);
    g.textBaseline = "top";
    g.fillText("y [m]", o.x + 5, Math.max(a.y, 0) + 4);
  }

  /** The trails drawn, bottom to top: past references, truth, estimate. */
  trailList() {
    const s = this.store;
    const ui = this.ui;
    const out = [];
    if (ui.showRefTrail) out.push([s.refTrail, COLORS.refTrail, 2]);
    if (ui.showTruth) out.push([s.truthTrail, COLORS.truthTrail, 2]);
    out.push([s.trail, COLORS.trail, ui.trailDot]);
    return out;
  }

  /**
   * Bring the trail layer up to date: new dots are added on top; everything is
   * redrawn when the view or the choice of trails changed, a trail was cleared,
   * or more than 2 % of a full trail was overwritten (old dots must vanish).
   */
  updateTrails() {
    const v = this.view;
    const list = this.trailList();
    const key = [v.scale, v.tx, v.ty, this.w, this.h, this.dpr, this.ui.trailDot, list.map((t) => t[1]).join("|")].join(",");
    let full = this.forceFullTrails || key !== this.trailKey || !this.trailState;
    if (!full) {
      for (const [ring] of list) {
        const st = this.trailState.get(ring);
        const overwritten = ring.total - ring.length;
        if (!st || st.generation !== ring.generation || overwritten - st.overwritten > 0.02 * ring.capacity) {
          full = true;
          break;
        }
      }
    }
    const g = this.trailLayer.getContext("2d");
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);
    if (full) {
      this.trailKey = key;
      this.trailState = new Map();
      this.trailFullDraws++;
      g.clearRect(0, 0, this.w, this.h);
      for (const [ring, color, size] of list) {
        this.dots(g, ring, color, size, 0);
        this.trailState.set(ring, { generation: ring.generation, total: ring.total, overwritten: ring.total - ring.length });
      }
      return;
    }
    for (const [ring, color, size] of list) {
      const st = this.trailState.get(ring);
      const added = ring.total - st.total;
      if (added > 0) this.dots(g, ring, color, size, Math.max(0, ring.length - added));
      st.total = ring.total;
    }
  }

  /** One frame. */
  draw() {
    const t0 = performance.now();
    this.resize();
    this.drawStatic();
    const g = this.g;
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(this.staticLayer, 0, 0);
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);

    const v = this.view;
    const s = this.store;
    const ui = this.ui;
    const scene = s.scene;

    // follow_path points: a thin line through them.
    if (scene.path.length >= 2) this.polyline(scene.path, COLORS.path, 1.25);

    // Trails: kept on a layer of their own, drawn incrementally.
    this.updateTrails();
    g.setTransform(1, 0, 0, 1, 0, 0);
    g.drawImage(this.trailLayer, 0, 0);
    g.setTransform(this.dpr, 0, 0, this.dpr, 0, 0);

    // Planned virtual points: red dots.
    if (scene.virtual_points.length) {
      g.fillStyle = COLORS.virtualPoint;
      g.beginPath();
      for (const p of scene.virtual_points) {
        const q = v.worldToScreen(p[0], p[1]);
        g.moveTo(q.x + 3, q.y);
        g.arc(q.x, q.y, 3, 0, 2 * Math.PI);
      }
      g.fill();
    }

    // Targets, numbered.
    scene.targets.forEach((p, i) => this.target(p, i + 1));

    const f = s.lastFrame;
    const robot = s.hello?.robot ?? { track_width: 0.07, wheel_radius: 0.025, length: 0.075 };
    if (f) {
      if (ui.showTruth && f.truth) this.robot(f.truth, robot, "ghost");
      this.robot(f.pose, robot, "robot");
      // On top, so that they stay visible when the robot covers them.
      if (ui.showTruth && f.truth) this.robot(f.truth, robot, "ghost-edge");
      if (f.ref) this.refMarker(f.ref, robot);
      if (f.cov) this.ellipse(f.pose, f.cov);
    }

    // What the user is doing.
    if (ui.drag) this.dragArrow(ui.drag);
    if (ui.drawing && ui.drawing.length > 1) this.polyline(ui.drawing, COLORS.drawing, 2);
    if (ui.pendingPath && ui.pendingPath.length > 1) this.polyline(ui.pendingPath, COLORS.drawing, 1.5, true);

    this.scaleBar();
    this.draws++;
    this.lastDrawMs = performance.now() - t0;
  }

  /**
   * A trail: small squares, snapped to whole pixels, filled in paths of
   * DOTS_PER_PATH (one huge path of 30 000 sub-paths rasterises several times
   * slower in Chromium than 60 paths of 512: measured, see web/README.md).
   */
  dots(g, ring, color, size, from = 0) {
    const n = ring.length;
    if (from >= n) return;
    const { scale, tx, ty } = this.view;
    const xs = ring.cols[0];
    const ys = ring.cols[1];
    const cap = ring.capacity;
    let p = ring.pos(from);
    const h = Math.floor(size / 2);
    const W = this.w + size;
    const H = this.h + size;
    g.fillStyle = color;
    g.beginPath();
    let inPath = 0;
    for (let i = from; i < n; i++) {
      const sx = xs[p] * scale + tx;
      const sy = ty - ys[p] * scale;
      if (++p === cap) p = 0;
      if (!(sx > -size && sy > -size && sx < W && sy < H)) continue;
      g.rect(Math.round(sx) - h, Math.round(sy) - h, size, size);
      if (++inPath === DOTS_PER_PATH) {
        g.fill();
        g.beginPath();
        inPath = 0;
      }
    }
    if (inPath) g.fill();
  }

  polyline(pts, color, width, dashed = false) {
    const g = this.g;
    const v = this.view;
    g.strokeStyle = color;
    g.lineWidth = width;
    g.lineJoin = "round";
    if (dashed) g.setLineDash([6, 4]);
    g.beginPath();
    pts.forEach((p, i) => {
      const q = v.worldToScreen(p[0], p[1]);
      if (i === 0) g.moveTo(q.x, q.y);
      else g.lineTo(q.x, q.y);
    });
    g.stroke();
    if (dashed) g.setLineDash([]);
    // The points themselves, small.
    if (pts.length <= 800) {
      g.fillStyle = color;
      g.beginPath();
      for (const p of pts) {
        const q = v.worldToScreen(p[0], p[1]);
        g.rect(q.x - 1.5, q.y - 1.5, 3, 3);
      }
      g.fill();
    }
  }

  target(p, n) {
    const g = this.g;
    const q = this.view.worldToScreen(p[0], p[1]);
    g.strokeStyle = COLORS.target;
    g.lineWidth = 1.5;
    g.beginPath();
    g.arc(q.x, q.y, 8, 0, 2 * Math.PI);
    g.moveTo(q.x - 12, q.y);
    g.lineTo(q.x - 4, q.y);
    g.moveTo(q.x + 4, q.y);
    g.lineTo(q.x + 12, q.y);
    g.moveTo(q.x, q.y - 12);
    g.lineTo(q.x, q.y - 4);
    g.moveTo(q.x, q.y + 4);
    g.lineTo(q.x, q.y + 12);
    if (p[2] !== null && p[2] !== undefined) {
      g.moveTo(q.x, q.y);
      g.lineTo(q.x + 20 * Math.cos(p[2]), q.y - 20 * Math.sin(p[2]));
    }
    g.stroke();
    g.fillStyle = COLORS.target;
    g.font = "bold 11px system-ui, sans-serif";
    g.textAlign = "left";
    g.textBaseline = "bottom";
    g.fillText(String(n), q.x + 9, q.y - 7);
  }

  refMarker(ref, robot) {
    const g = this.g;
    const q = this.view.worldToScreen(ref[0], ref[1]);
    const L = Math.max(robot.length * this.view.scale * 0.6, 10);
    g.strokeStyle = COLORS.ref;
    g.lineWidth = 1.5;
    g.beginPath();
    g.arc(q.x, q.y, 4.5, 0, 2 * Math.PI);
    g.moveTo(q.x, q.y);
    g.lineTo(q.x + L * Math.cos(ref[2]), q.y - L * Math.sin(ref[2]));
    g.stroke();
  }

  ellipse(pose, cov) {
    const e = covarianceEllipse(cov[0], cov[1], cov[3], this.ui.sigmaK);
    if (!e) return;
    const g = this.g;
    const q = this.view.worldToScreen(pose[0], pose[1]);
    const a = e.a * this.view.scale;
    const b = e.b * this.view.scale;
    if (a < 0.5) return;
    g.strokeStyle = COLORS.ellipse;
    g.lineWidth = 1.25;
    g.beginPath();
    g.ellipse(q.x, q.y, a, Math.max(b, 0.5), -e.angle, 0, 2 * Math.PI);
    g.stroke();
  }

  poly(points, fill, stroke, width = 1) {
    const g = this.g;
    const v = this.view;
    g.beginPath();
    points.forEach(([x, y], i) => {
      const q = v.worldToScreen(x, y);
      if (i === 0) g.moveTo(q.x, q.y);
      else g.lineTo(q.x, q.y);
    });
    g.closePath();
    if (fill) {
      g.fillStyle = fill;
      g.fill();
    }
    if (stroke) {
      g.strokeStyle = stroke;
      g.lineWidth = width;
      g.stroke();
    }
  }

  robot(pose, robot, what) {
    const o = robotOutline(pose, robot);
    const g = this.g;
    const v = this.view;
    const sizePx = robot.length * v.scale;
    if (what === "ghost") {
      this.poly(o.body, COLORS.ghost, null);
      return;
    }
    if (what === "ghost-edge") {
      g.setLineDash([3, 3]);
      this.poly(o.body, null, COLORS.ghostEdge, 1);
      g.setLineDash([]);
      return;
    }
    if (sizePx < 18) {
      // Small on screen: a halo so that the robot is easy to find.
      const q = v.worldToScreen(pose[0], pose[1]);
      g.strokeStyle = "rgba(207,224,255,0.35)";
      g.lineWidth = 1;
      g.beginPath();
      g.arc(q.x, q.y, 14, 0, 2 * Math.PI);
      g.stroke();
    }
    for (const w of o.wheels) this.poly(w, COLORS.wheel, COLORS.wheelEdge, 1);
    this.poly(o.body, COLORS.robotBody, COLORS.robotEdge, 1.25);
    // Heading arrow, at least 16 px long.
    const c = v.worldToScreen(pose[0], pose[1]);
    const len = Math.max(0.85 * robot.length * v.scale, 16);
    const hx = Math.cos(pose[2]);
    const hy = -Math.sin(pose[2]);
    const tipx = c.x + hx * len;
    const tipy = c.y + hy * len;
    const hl = Math.min(Math.max(len * 0.3, 5), 12);
    g.strokeStyle = COLORS.heading;
    g.fillStyle = COLORS.heading;
    g.lineWidth = 2;
    g.beginPath();
    g.moveTo(c.x, c.y);
    g.lineTo(tipx - hx * hl * 0.8, tipy - hy * hl * 0.8);
    g.stroke();
    g.beginPath();
    g.moveTo(tipx, tipy);
    g.lineTo(tipx - hx * hl - hy * hl * 0.5, tipy - hy * hl + hx * hl * 0.5);
    g.lineTo(tipx - hx * hl + hy * hl * 0.5, tipy - hy * hl - hx * hl * 0.5);
    g.closePath();
    g.fill();
  }

  dragArrow(d) {
    const g = this.g;
    const a = this.view.worldToScreen(d.x0, d.y0);
    const b = this.view.worldToScreen(d.x1, d.y1);
    g.strokeStyle = COLORS.target;
    g.fillStyle = COLORS.target;
    g.lineWidth = 2;
    g.setLineDash([5, 4]);
    g.beginPath();
    g.moveTo(a.x, a.y);
    g.lineTo(b.x, b.y);
    g.stroke();
    g.setLineDash([]);
    g.beginPath();
    g.arc(a.x, a.y, 5, 0, 2 * Math.PI);
    g.fill();
  }

  scaleBar() {
    const g = this.g;
    const step = niceStep(this.view.scale, 80);
    const px = step * this.view.scale;
    const x = this.w - px - 18;
    const y = this.h - 30;
    g.strokeStyle = "#9aa5b8";
    g.lineWidth = 2;
    g.beginPath();
    g.moveTo(x, y - 5);
    g.lineTo(x, y);
    g.lineTo(x + px, y);
    g.lineTo(x + px, y - 5);
    g.stroke();
    g.fillStyle = "#9aa5b8";
    g.font = "11px ui-monospace, monospace";
    g.textAlign = "center";
    g.textBaseline = "bottom";
    g.fillText(step >= 1 ? `${step} m` : step >= 0.01 ? `${Math.round(step * 100)} cm` : `${Math.round(step * 1000)} mm`, x + px / 2, y - 4);
  }
}

function fmt(v, digits) {
  const r = v.toFixed(digits);
  return r === "-0" || /^-0\.0*$/.test(r) ? r.slice(1) : r;
}
