// Geometry of the view: the world <-> screen transform (zoom, pan), the
// covariance ellipse, the robot's outline, and path simplification.
//
// World: metres, REP-103 (x right on screen, y up, heading CCW from +x).
// Screen: CSS pixels of the canvas, origin top-left, y down.
// Pure functions and one small class; no DOM, so Node's test runner runs them.

/** World <-> screen transform: screen = (x·s + tx, −y·s + ty). */
export class ViewTransform {
  constructor(scale = 100, tx = 0, ty = 0) {
    this.scale = scale; // pixels per metre
    this.tx = tx;
    this.ty = ty;
    this.minScale = 5; // 5 px/m: a 200 m field fits 1000 px
    this.maxScale = 50000; // 50 px/mm
  }

  worldToScreen(x, y) {
    return { x: x * this.scale + this.tx, y: -y * this.scale + this.ty };
  }

  screenToWorld(sx, sy) {
    return { x: (sx - this.tx) / this.scale, y: -(sy - this.ty) / this.scale };
  }

  /** Fit the rectangle [x0,x1]×[y0,y1] into a w×h canvas with a margin [px]. */
  fit(x0, x1, y0, y1, w, h, margin = 24) {
    const ww = Math.max(x1 - x0, 1e-6);
    const wh = Math.max(y1 - y0, 1e-6);
    const aw = Math.max(w - 2 * margin, 1);
    const ah = Math.max(h - 2 * margin, 1);
    this.scale = clamp(Math.min(aw / ww, ah / wh), this.minScale, this.maxScale);
    const cx = (x0 + x1) / 2;
    const cy = (y0 + y1) / 2;
    this.tx = w / 2 - cx * this.scale;
    this.ty = h / 2 + cy * this.scale;
  }

  /** Multiply the scale by `factor`, keeping the world point under (sx, sy) fixed. */
  zoomAbout(sx, sy, factor) {
    if (!Number.isFinite(factor) || factor <= 0) return;
    const p = this.screenToWorld(sx, sy);
    this.scale = clamp(this.scale * factor, this.minScale, this.maxScale);
    this.tx = sx - p.x * this.scale;
    this.ty = sy + p.y * this.scale;
  }

  /** Move the view by (dx, dy) screen pixels. */
  pan(dx, dy) {
    this.tx += dx;
    this.ty += dy;
  }
}

export function clamp(v, lo, hi) {
  return v < lo ? lo : v > hi ? hi : v;
}

/**
 * The k-σ ellipse of a 2×2 position covariance [[pxx, pxy], [pxy, pyy]]:
 * { a, b, angle } with a ≥ b ≥ 0 the semi-axes [m] and angle the direction of
 * a (rad, world frame). Eigenvalues below zero (a covariance that lost its
 * definiteness to rounding) are taken as 0. Returns null for non-finite input.
 */
export function covarianceEllipse(pxx, pxy, pyy, k = 2) {
  if (![pxx, pxy, pyy, k].every(Number.isFinite)) return null;
  const m = (pxx + pyy) / 2;
  const d = (pxx - pyy) / 2;
  const r = Math.hypot(d, pxy);
  const l1 = Math.max(m + r, 0);
  const l2 = Math.max(m - r, 0);
  // Direction of the larger eigenvalue; isotropic (r = 0): any, take 0.
  const angle = r > 0 ? 0.5 * Math.atan2(2 * pxy, pxx - pyy) : 0;
  return { a: k * Math.sqrt(l1), b: k * Math.sqrt(l2), angle };
}

/** Rotate (x, y) by h and translate by (px, py). */
function place(px, py, c, s, x, y) {
  return [px + c * x - s * y, py + s * x + c * y];
}

/**
 * The robot drawn to scale at pose [x, y, h]: the body rectangle (length
 * along the heading × the track width less the wheels), the two wheels
 * (2·wheel_radius long, centred at ±track/2), and the heading arrow (from
 * the centre to a bit short of the front).
 * All polygons in world coordinates, counter-clockwise.
 */
export function robotOutline(pose, robot) {
  const [px, py, h] = pose;
  const L = robot.length > 0 ? robot.length : 1.07 * robot.track_width;
  const W = robot.track_width;
  const r = robot.wheel_radius;
  const c = Math.cos(h);
  const s = Math.sin(h);
  const rect = (cx, cy, hl, hw) =>
    [
      [cx - hl, cy - hw],
      [cx + hl, cy - hw],
      [cx + hl, cy + hw],
      [cx - hl, cy + hw],
    ].map(([x, y]) => place(px, py, c, s, x, y));
  const wheelW = Math.max(0.18 * W, 0.004);
  return {
    // The body between the wheels; the wheels centred on the track.
    body: rect(0, 0, L / 2, (W - 1.2 * wheelW) / 2),
    wheels: [rect(0, W / 2, r, wheelW / 2), rect(0, -W / 2, r, wheelW / 2)],
    arrow: [place(px, py, c, s, 0, 0), place(px, py, c, s, 0.85 * L, 0)],
    arrowHead: [
      place(px, py, c, s, 0.85 * L, 0),
      place(px, py, c, s, 0.6 * L, 0.18 * L),
      place(px, py, c, s, 0.6 * L, -0.18 * L),
    ],
  };
}

/** Distance from p to the segment a–b. */
export function pointSegmentDistance(p, a, b) {
  const dx = b[0] - a[0];
  const dy = b[1] - a[1];
  const len2 = dx * dx + dy * dy;
  let t = len2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2 : 0;
  t = clamp(t, 0, 1);
  return Math.hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

/**
 * Ramer–Douglas–Peucker: the points of `pts` (arrays [x, y]) within `eps` of
 * the polyline, always keeping the first and the last. Iterative (a 10 000
 * point scribble must not overflow the stack).
 */
export function rdp(pts, eps) {
  const n = pts.length;
  if (n <= 2) return pts.slice();
  const keep = new Uint8Array(n);
  keep[0] = 1;
  keep[n - 1] = 1;
  const stack = [[0, n - 1]];
  while (stack.length) {
    const [i0, i1] = stack.pop();
    let dmax = -1;
    let imax = -1;
    for (let i = i0 + 1; i < i1; i++) {
      const d = pointSegmentDistance(pts[i], pts[i0], pts[i1]);
      if (d > dmax) {
        dmax = d;
        imax = i;
      }
    }
    if (imax >= 0 && dmax > eps) {
      keep[imax] = 1;
      stack.push([i0, imax], [imax, i1]);
    }
  }
  const out = [];
  for (let i = 0; i < n; i++) if (keep[i]) out.push(pts[i]);
  return out;
}

/** Round to `decimals` and drop points that then coincide with the previous one. */
export function roundPath(pts, decimals = 3) {
  const f = 10 ** decimals;
  const out = [];
  for (const p of pts) {
    const q = [Math.round(p[0] * f) / f, Math.round(p[1] * f) / f];
    // Normalise -0 so that it serialises as 0.
    if (Object.is(q[0], -0)) q[0] = 0;
    if (Object.is(q[1], -0)) q[1] = 0;
    const last = out[out.length - 1];
    if (!last || last[0] !== q[0] || last[1] !== q[1]) out.push(q);
  }
  return out;
}

/**
 * Simplify a drawn path until `fits(points)` is true (e.g. "the follow_path
 * request is at most 4096 bytes"): RDP at a growing tolerance, starting at
 * `eps0` [m]. The result keeps the endpoints and is rounded to mm.
 * Returns { points, eps } or null when even the two endpoints do not fit or
 * the path collapses below two distinct points.
 */
export function simplifyToFit(pts, fits, eps0 = 0.002, decimals = 3) {
  const base = roundPath(pts, decimals);
  if (base.length < 2) return null;
  let cand = base;
  if (fits(cand)) {
    // Still drop the redundant points of a dense scribble (sub-mm jitter).
    const light = roundPath(rdp(base, eps0 / 4), decimals);
    return { points: light.length >= 2 ? light : base, eps: eps0 / 4 };
  }
  let eps = eps0;
  for (let i = 0; i < 40; i++) {
    cand = roundPath(rdp(base, eps), decimals);
    if (cand.length < 2) return null;
    if (fits(cand)) break;
    eps *= 1.5;
  }
  if (!fits(cand)) return null;
  // Tighten: binary search between eps/1.5 (too many) and eps (fits).
  let lo = eps / 1.5;
  let hi = eps;
  let best = cand;
  for (let i = 0; i < 12; i++) {
    const mid = (lo + hi) / 2;
    const c = roundPath(rdp(base, mid), decimals);
    if (c.length >= 2 && fits(c)) {
      hi = mid;
      best = c;
    } else {
      lo = mid;
    }
  }
  return { points: best, eps: hi };
}

/** Normalise an angle to (−π, π]. */
export function wrapAngle(a) {
  let r = a % (2 * Math.PI);
  if (r <= -Math.PI) r += 2 * Math.PI;
  else if (r > Math.PI) r -= 2 * Math.PI;
  return r;
}

/** A "nice" grid step (1, 2 or 5 × 10^k) for at least `minPx` pixels at `scale` px/m. */
export function niceStep(scale, minPx = 60) {
  const raw = minPx / scale;
  const p = 10 ** Math.floor(Math.log10(raw));
  for (const m of [1, 2, 5, 10]) if (m * p >= raw) return m * p;
  return 10 * p;
}
