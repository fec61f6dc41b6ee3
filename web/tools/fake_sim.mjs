// The fake server's robot: a unicycle with a first-order velocity lag,
// tracking a "ghost" reference with the Kanayama law, an estimate that is the
// truth plus a little noise, and the commands of docs/protocol.md. Plausible,
// not faithful: it is there so that the page can be tested without the C++
// server.

export const LIMITS = { v_max: 0.5, w_max: 6 };
export const FIELD = { x_min: -2.5, x_max: 2.5, y_min: -2.0, y_max: 2.0 };
export const ROBOT = { track_width: 0.07, wheel_radius: 0.025, length: 0.075 };
const SPEED = 0.3; // planner.speed [m/s]
const ACCEL = 0.5; // [m/s²]
const TURN_RATE = 3; // [rad/s]
const TURN_ACCEL = 12; // [rad/s²]
const SPACING = 0.05; // virtual points [m]
const LEASH = 0.1; // [m]
const WATCHDOG = 0.5; // [s]
const TAU = 0.09; // velocity lag of the robot [s]

export const wrap = (a) => {
  let r = a % (2 * Math.PI);
  if (r <= -Math.PI) r += 2 * Math.PI;
  else if (r > Math.PI) r -= 2 * Math.PI;
  return r;
};

/** Seeded PRNG (mulberry32) and a Gaussian from it. */
export function rng(seed = 1) {
  let a = seed >>> 0;
  const u = () => {
    a = (a + 0x6d2b79f5) >>> 0;
    let t = a;
    t = Math.imul(t ^ (t >>> 15), t | 1);
    t ^= t + Math.imul(t ^ (t >>> 7), t | 61);
    return ((t ^ (t >>> 14)) >>> 0) / 4294967296;
  };
  const g = () => Math.sqrt(-2 * Math.log(u() + 1e-12)) * Math.cos(2 * Math.PI * u());
  return { u, g };
}

/** Trapezoidal profile over distance D: {T, at(t) → {s, v}}. */
function trapezoid(D, vmax, amax) {
  D = Math.abs(D);
  if (D < 1e-12) return { T: 0, at: () => ({ s: 0, v: 0 }) };
  let ta = vmax / amax;
  let da = 0.5 * amax * ta * ta;
  let vp = vmax;
  if (2 * da > D) {
    ta = Math.sqrt(D / amax);
    da = D / 2;
    vp = amax * ta;
  }
  const tc = (D - 2 * da) / vp;
  const T = 2 * ta + tc;
  return {
    T,
    at(t) {
      if (t <= 0) return { s: 0, v: 0 };
      if (t < ta) return { s: 0.5 * amax * t * t, v: amax * t };
      if (t < ta + tc) return { s: da + vp * (t - ta), v: vp };
      if (t < T) {
        const r = T - t;
        return { s: D - 0.5 * amax * r * r, v: amax * r };
      }
      return { s: D, v: 0 };
    },
  };
}

function turnSeg(x, y, h0, h1) {
  const d = wrap(h1 - h0);
  const p = trapezoid(d, TURN_RATE, TURN_ACCEL);
  const sg = Math.sign(d);
  return { kind: "turn", T: p.T, at: (t) => { const q = p.at(t); return { x, y, h: wrap(h0 + sg * q.s), v: 0, w: sg * q.v }; }, points: () => [] };
}

/** A polyline segment (a line is a 2-point polyline), at speed vmax. */
function polySeg(kind, pts, vmax) {
  const cum = [0];
  for (let i = 1; i < pts.length; i++) cum.push(cum[i - 1] + Math.hypot(pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]));
  const L = cum[cum.length - 1];
  const p = trapezoid(L, vmax, ACCEL);
  let k = 0;
  const poseAt = (s) => {
    if (s <= 0) k = 0;
    while (k < pts.length - 2 && cum[k + 1] < s) k++;
    while (k > 0 && cum[k] > s) k--;
    const a = pts[k];
    const b = pts[k + 1];
    const l = cum[k + 1] - cum[k] || 1e-12;
    const u = Math.min(Math.max((s - cum[k]) / l, 0), 1);
    return { x: a[0] + u * (b[0] - a[0]), y: a[1] + u * (b[1] - a[1]), h: Math.atan2(b[1] - a[1], b[0] - a[0]) };
  };
  let lastH = null;
  return {
    kind,
    T: p.T,
    length: L,
    at(t) {
      const q = p.at(t);
      const pose = poseAt(Math.min(q.s, L));
      // ω_r from the heading change just ahead.
      const ahead = poseAt(Math.min(q.s + Math.max(q.v, 0.02) * 0.05, L));
      const w = q.v > 0 ? wrap(ahead.h - pose.h) / 0.05 : 0;
      lastH = pose.h;
      return { ...pose, v: q.v, w: Math.max(-LIMITS.w_max, Math.min(LIMITS.w_max, w)), s: q.s };
    },
    /** Up to 16 upcoming virtual points from arc length s. */
    points(s) {
      const out = [];
      let s1 = (Math.floor(s / SPACING) + 1) * SPACING;
      while (out.length < 16 && s1 < L) {
        const q = poseAt(s1);
        out.push([round(q.x), round(q.y), round(q.h, 3)]);
        s1 += SPACING;
      }
      if (out.length < 16) {
        const q = poseAt(L);
        out.push([round(q.x), round(q.y), round(q.h, 3)]);
      }
      poseAt(Math.min(s, L));
      return out;
    },
  };
}

function holdSeg(x, y, h) {
  return { kind: "hold", T: Infinity, at: () => ({ x, y, h, v: 0, w: 0 }), points: () => [] };
}

/** Chaikin smoothing: corner cutting, so that the ghost's heading changes gradually. */
function chaikin(pts, iterations = 2) {
  let p = pts;
  for (let it = 0; it < iterations; it++) {
    if (p.length < 3) return p;
    const q = [p[0]];
    for (let i = 0; i < p.length - 1; i++) {
      const a = p[i];
      const b = p[i + 1];
      q.push([0.75 * a[0] + 0.25 * b[0], 0.75 * a[1] + 0.25 * b[1]], [0.25 * a[0] + 0.75 * b[0], 0.25 * a[1] + 0.75 * b[1]]);
    }
    q.push(p[p.length - 1]);
    p = q;
  }
  return p;
}

export const round = (v, d = 4) => Math.round(v * 10 ** d) / 10 ** d;

export class Robot {
  constructor({ seed = 7, pose = [0, 0, 0] } = {}) {
    this.r = rng(seed);
    this.t = 0;
    this.truth = [...pose];
    this.v = 0;
    this.w = 0;
    this.est = [...pose];
    this.bias = [0, 0, 0];
    this.cov = [2e-6, 0, 0, 2e-6, 0, 1e-4];
    this.mode = "idle";
    this.reason = null;
    this.segments = []; // queue
    this.seg = null;
    this.segT = 0;
    this.ref = [...pose];
    this.refVel = [0, 0];
    this.des = [0, 0];
    this.meas = [0, 0];
    this.error = [0, 0, 0];
    this.duty = [0, 0];
    this.theta = [0.5, 0.15, 0.0005, 0.00016];
    this.thetaTrue = [0.61, 0.21, 0.00061, 0.00021];
    this.vision = 0;
    this.cycles = 0;
    this.targets = [];
    this.path = [];
    this.vel = null; // {v, angle, w, frame, lastRenew}
    this.sceneVersion = 1;
    this.sceneKey = "";
    this.commands = { accepted: 0, rejected: 0, watchdog_stops: 0, last_rejection: null };
    this.controlTimer = 0;
    this.period = 0.052;
  }

  // --------------------------------------------------------------- commands

  halt(reason = "halt command") {
    this.mode = "halted";
    this.reason = reason;
    this.segments = [];
    this.seg = null;
    this.vel = null;
    this.targets = [];
    this.path = [];
    this.refVel = [0, 0];
  }

  start(mode, segments, { targets = [], path = [] } = {}) {
    this.mode = mode;
    this.reason = null;
    this.vel = null;
    this.segments = segments;
    this.seg = null;
    this.targets = targets;
    this.path = path;
    this.nextSegment();
  }

  /** Segments from (x, y, h) to a point [x, y, h?]. */
  legTo(from, p) {
    const segs = [];
    const dx = p[0] - from[0];
    const dy = p[1] - from[1];
    const d = Math.hypot(dx, dy);
    let h = from[2];
    if (d > 1e-4) {
      const dir = Math.atan2(dy, dx);
      if (Math.abs(wrap(dir - h)) > 0.05) segs.push(turnSeg(from[0], from[1], h, dir));
      segs.push(polySeg("line", [[from[0], from[1]], [p[0], p[1]]], SPEED));
      h = dir;
    }
    if (p[2] !== null && p[2] !== undefined && Math.abs(wrap(p[2] - h)) > 1e-3) {
      segs.push(turnSeg(p[0], p[1], h, p[2]));
      h = p[2];
    }
    return { segs, end: [p[0], p[1], h] };
  }

  anchor() {
    // From rest, a new leg starts at the estimate; while moving, at the reference.
    return this.seg && this.seg.kind !== "hold" && this.mode !== "halted" && this.mode !== "idle" ? [...this.ref] : [...this.est];
  }

  setPoint(x, y, h) {
    const { segs, end } = this.legTo(this.anchor(), [x, y, h]);
    segs.push(holdSeg(...end));
    this.start("point", segs, { targets: [[x, y, h ?? null]] });
  }

  setTrajectory(points) {
    let from = this.anchor();
    const segs = [];
    for (const p of points) {
      const l = this.legTo(from, [p[0], p[1], p.length > 2 ? p[2] : null]);
      segs.push(...l.segs);
      from = l.end;
    }
    segs.push(holdSeg(...from));
    this.start("trajectory", segs, { targets: points.map((p) => [p[0], p[1], p.length > 2 ? p[2] : null]) });
  }

  followPath(points, v) {
    const segs = [];
    let from = this.anchor();
    const first = points[0];
    if (Math.hypot(first[0] - from[0], first[1] - from[1]) > LEASH) {
      const l = this.legTo(from, [first[0], first[1], null]);
      segs.push(...l.segs);
      from = l.end;
    }
    const smooth = chaikin(points.map((p) => [p[0], p[1]]), 2);
    const dir = Math.atan2(smooth[1][1] - smooth[0][1], smooth[1][0] - smooth[0][0]);
    if (Math.abs(wrap(dir - from[2])) > 0.5) segs.push(turnSeg(first[0], first[1], from[2], dir));
    const ps = polySeg("path", smooth, v);
    segs.push(ps);
    const last = smooth[smooth.length - 1];
    const prev = smooth[smooth.length - 2];
    segs.push(holdSeg(last[0], last[1], Math.atan2(last[1] - prev[1], last[0] - prev[0])));
    this.start("path", segs, { path: points.map((p) => [p[0], p[1]]) });
  }

  setVelocity(v, angle, w = 0, frame = "world") {
    const a = frame === "robot" ? wrap(this.est[2] + angle) : wrap(angle);
    const renewing = this.mode === "velocity" && this.vel;
    this.vel = { v, angle: a, w: w ?? 0, renew: this.t };
    if (!renewing) {
      this.mode = "velocity";
      this.reason = null;
      this.segments = [];
      this.seg = { kind: "velocity" };
      this.ref = [...this.est];
      this.refVel = [0, 0];
      this.targets = [];
      this.path = [];
    }
  }

  setAngularVelocity(w) {
    this.vel = { v: 0, angle: null, w, renew: this.t };
    this.mode = "angular_velocity";
    this.reason = null;
    this.segments = [];
    this.seg = { kind: "angular" };
    this.ref = [...this.est];
    this.targets = [];
    this.path = [];
  }

  nextSegment() {
    this.seg = this.segments.shift() ?? null;
    this.segT = 0;
    if (this.seg && this.seg.kind === "hold" && this.mode !== "idle") this.mode = "hold";
  }

  // --------------------------------------------------------------- stepping

  /** Advance by dt [s]: physics every call, control every period. */
  step(dt) {
    const n = Math.max(1, Math.ceil(dt / 0.005));
    const h = dt / n;
    for (let i = 0; i < n; i++) {
      this.t += h;
      this.controlTimer += h;
      if (this.controlTimer >= this.period) {
        this.controlTimer -= this.period;
        this.control(this.period);
      }
      this.physics(h);
    }
  }

  physics(h) {
    // First-order lag towards the desired velocities, with accel limits.
    const dv = Math.max(-ACCEL * 2 * h, Math.min(ACCEL * 2 * h, ((this.des[0] - this.v) * h) / TAU));
    const dw = Math.max(-30 * h, Math.min(30 * h, ((this.des[1] - this.w) * h) / TAU));
    this.v += dv;
    this.w += dw;
    const [x, y, th] = this.truth;
    const hm = th + 0.5 * this.w * h;
    this.truth = [x + this.v * h * Math.cos(hm), y + this.v * h * Math.sin(hm), wrap(th + this.w * h)];
  }

  control(T) {
    this.cycles++;
    const g = this.r.g;
    // Estimate: truth + a slowly wandering bias + noise; camera fixes shrink the covariance.
    this.vision = this.r.u() < 0.93 ? 1 : 0;
    for (let i = 0; i < 3; i++) this.bias[i] = 0.97 * this.bias[i] + (i < 2 ? 0.0002 : 0.0008) * g();
    this.est = [this.truth[0] + this.bias[0] + 0.0004 * g(), this.truth[1] + this.bias[1] + 0.0004 * g(), wrap(this.truth[2] + this.bias[2] + 0.002 * g())];
    const grow = 1 + Math.abs(this.v) * 0.8;
    if (this.vision) this.cov = [1.6e-6 * grow, 2e-7 * Math.sin(this.truth[2]), 0, 1.2e-6 * grow, 0, 6e-5];
    else this.cov = [this.cov[0] * 1.5 + 1e-7, this.cov[1] * 1.2, 0, this.cov[3] * 1.5 + 1e-7, 0, this.cov[5] * 1.3];
    this.meas = [this.v + 0.003 * g(), this.w + 0.02 * g()];

    this.plan(T);

    // Kanayama tracking law on the estimate.
    const [x, y, h] = this.est;
    const [xr, yr, hr] = this.ref;
    const c = Math.cos(h);
    const s = Math.sin(h);
    const ex = c * (xr - x) + s * (yr - y);
    const ey = -s * (xr - x) + c * (yr - y);
    const eh = wrap(hr - h);
    this.error = [ex, ey, eh];
    const [vr, wr] = this.refVel;
    if (this.mode === "halted" || this.mode === "idle") {
      this.des = [0, 0];
    } else {
      const kx = 3;
      const ky = 60;
      const kh = 6;
      let vd = vr * Math.cos(eh) + kx * ex;
      let wd = wr + vr * ky * ey + kh * Math.sin(eh);
      vd = Math.max(-LIMITS.v_max, Math.min(LIMITS.v_max, vd));
      wd = Math.max(-LIMITS.w_max, Math.min(LIMITS.w_max, wd));
      this.des = [vd, wd];
    }
    // Duties from the wheel speeds the desired twist needs, plus a push to correct the lag.
    const b = ROBOT.track_width / 2;
    const r = ROBOT.wheel_radius;
    const wl = (this.des[0] - b * this.des[1]) / r;
    const wrr = (this.des[0] + b * this.des[1]) / r;
    const kd = 100 / 20; // 20 rad/s at 100 %
    const push = (this.des[0] - this.v) * 60;
    this.duty = [clampDuty(wl * kd + push - (this.des[1] - this.w) * 2), clampDuty(wrr * kd + push + (this.des[1] - this.w) * 2)];
    // MRAC: θ̂ drifts towards the true values while the robot moves.
    const moving = Math.abs(this.v) + Math.abs(this.w) * 0.05 > 0.01;
    if (moving) for (let i = 0; i < 4; i++) this.theta[i] += (this.thetaTrue[i] - this.theta[i]) * 0.01 + this.thetaTrue[i] * 0.002 * g();
  }

  plan(T) {
    if (this.mode === "velocity" || this.mode === "angular_velocity") {
      if (this.t - this.vel.renew > WATCHDOG) {
        this.commands.watchdog_stops++;
        this.halt(`command watchdog: no velocity command within ${WATCHDOG} s`);
        return;
      }
      const { v, angle, w } = this.vel;
      let [x, y, h] = this.ref;
      let vr = this.refVel[0];
      let wr = 0;
      if (angle === null) {
        wr = w;
        vr = Math.max(0, vr - ACCEL * T);
      } else if (Math.abs(wrap(angle - h)) > 0.5 && Math.abs(vr) > 0.01) {
        vr = Math.max(0, vr - ACCEL * T); // come to rest before turning
      } else if (Math.abs(wrap(angle - h)) > 0.02 && Math.abs(vr) < 0.01 && v !== 0) {
        const d = wrap(angle - h);
        wr = Math.sign(d) * Math.min(TURN_RATE, Math.abs(d) / T);
      } else {
        const d = wrap(angle - h);
        wr = d / Math.max(T * 4, 0.2) + w;
        vr = vr < v ? Math.min(v, vr + ACCEL * T) : Math.max(v, vr - ACCEL * T);
      }
      h = wrap(h + wr * T);
      x += vr * T * Math.cos(h);
      y += vr * T * Math.sin(h);
      // Stay on the field.
      x = Math.max(FIELD.x_min + 0.05, Math.min(FIELD.x_max - 0.05, x));
      y = Math.max(FIELD.y_min + 0.05, Math.min(FIELD.y_max - 0.05, y));
      this.ref = [x, y, h];
      this.refVel = [vr, wr];
      return;
    }
    if (!this.seg) {
      this.refVel = [0, 0];
      if (this.mode === "idle" || this.mode === "halted") this.ref = [...this.est];
      return;
    }
    // Leash: slow the ghost's clock when the robot falls behind.
    const lag = Math.hypot(this.ref[0] - this.est[0], this.ref[1] - this.est[1]);
    const scale = lag <= LEASH ? 1 : Math.max(0, 1 - (lag - LEASH) / LEASH);
    this.segT += T * scale;
    while (this.seg && this.segT >= this.seg.T) {
      this.segT -= this.seg.T;
      this.nextSegment();
    }
    if (!this.seg) return;
    const q = this.seg.at(this.segT);
    this.ref = [q.x, q.y, q.h];
    this.refVel = [q.v * scale, q.w * scale];
  }

  /** The scene: upcoming virtual points, targets, path; version bumped on change. */
  scene() {
    let vps = [];
    if (this.seg && this.seg.points && (this.seg.kind === "line" || this.seg.kind === "path")) {
      vps = this.seg.points(this.seg.at(this.segT).s);
    } else if (this.seg) {
      // Later legs still queued: show the next line's points.
      const next = this.segments.find((s) => s.kind === "line" || s.kind === "path");
      if (next) vps = next.points(0);
    }
    const key = JSON.stringify([vps, this.targets, this.path.length, this.path[0], this.path[this.path.length - 1]]);
    if (key !== this.sceneKey) {
      this.sceneKey = key;
      this.sceneVersion++;
    }
    return { type: "scene", version: this.sceneVersion, virtual_points: vps, targets: this.targets, path: this.path };
  }
}

function clampDuty(d) {
  return Math.round(Math.max(-100, Math.min(100, d)) * 10) / 10;
}
