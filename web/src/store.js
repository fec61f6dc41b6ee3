// What the page knows: the hello, the last frame and scene, the trails and
// the plot series (fixed-capacity rings), and the counters of the status bar.
// Fed by decoded messages; read by the renderer and the plots at their own pace.

import { Ring } from "./ring.js";

export const TRAIL_CAPACITY = 10000;
export const SERIES_CAPACITY = 36000; // 20 min at 30 Hz
export const TRAIL_MIN_STEP = 0.002; // [m] a trail dot per 2 mm moved (no pile-up at rest)

export const SERIES_COLUMNS = [
  "t",
  "e_x", "e_y", "e_h",
  "v_ref", "w_ref", "v_des", "w_des", "v_meas", "w_meas",
  "duty_l", "duty_r",
  "th1", "th2", "th3", "th4",
  "sx", "sy", // position σ
];

export class Store {
  constructor({ trailCapacity = TRAIL_CAPACITY, seriesCapacity = SERIES_CAPACITY } = {}) {
    this.hello = null;
    this.lastFrame = null;
    this.scene = { version: null, virtual_points: [], targets: [], path: [] };
    this.trail = new Ring(trailCapacity, ["x", "y"]); // the estimate: white dots
    this.truthTrail = new Ring(trailCapacity, ["x", "y"]);
    this.refTrail = new Ring(trailCapacity, ["x", "y"]); // past references: dim red
    this.series = new Ring(seriesCapacity, SERIES_COLUMNS);
    this.timing = new Ring(Math.ceil(seriesCapacity / 10), ["t", "wake_p99", "exec_p99", "exec_max", "overruns"]);
    this.framesReceived = 0;
    this.messages = 0;
    this.bad = 0;
    this.lastBad = null;
    this.ignored = 0; // messages of an unknown type
    this.warnings = 0;
    this.lastWarning = null;
    this.seqGaps = 0; // frames missed as seen from seq
    this.lastSeq = null;
    this.lastT = null; // the newest time seen [s] (a frame's, or a history's end)
    this.resets = 0; // time went backwards (replay seek, server restart)
    this.version = 0; // bumped on each change, for redraws
    this.rateWindow = []; // arrival times of recent messages [ms]
  }

  /** A new connection: sequence numbers start again. Trails and plots are kept. */
  newConnection() {
    this.lastSeq = null;
  }

  clearHistory() {
    this.trail.clear();
    this.truthTrail.clear();
    this.refTrail.clear();
    this.series.clear();
    this.timing.clear();
    this.version++;
  }

  noteMessage(nowMs) {
    this.messages++;
    this.rateWindow.push(nowMs);
    while (this.rateWindow.length && this.rateWindow[0] < nowMs - 2000) this.rateWindow.shift();
  }

  /** Messages a second over the last 2 s. */
  messageRate(nowMs) {
    while (this.rateWindow.length && this.rateWindow[0] < nowMs - 2000) this.rateWindow.shift();
    return this.rateWindow.length / 2;
  }

  noteBad(error) {
    this.bad++;
    this.lastBad = error;
  }

  noteWarnings(ws) {
    if (ws && ws.length) {
      this.warnings += ws.length;
      this.lastWarning = ws[ws.length - 1];
    }
  }

  setHello(h) {
    this.hello = h;
    this.version++;
  }

  setScene(s) {
    this.scene = s;
    this.version++;
  }

  /**
   * The server's history of the run, sent on connect: it replaces the
   * trails (a late viewer sees the trail so far; a reconnecting one loses
   * nothing the server kept). A history that ends before what the page has
   * seen is another run, or a replay sought back: everything is cleared.
   */
  setHistory(h) {
    if (this.lastT !== null && (h.t_last === null || h.t_last < this.lastT - 1e-9)) {
      this.clearHistory();
      this.resets++;
    }
    this.trail.clear();
    this.truthTrail.clear();
    this.refTrail.clear();
    for (const [x, y] of h.trail) pushIfMoved(this.trail, x, y);
    for (const [x, y] of h.truth) pushIfMoved(this.truthTrail, x, y);
    for (const [x, y] of h.ref) pushIfMoved(this.refTrail, x, y);
    this.lastT = h.t_last;
    this.version++;
  }

  addFrame(f) {
    if (this.lastT !== null && f.t < this.lastT - 1e-9) {
      // Time went backwards: a replay seek or a restarted server.
      this.clearHistory();
      this.resets++;
    }
    this.lastT = f.t;
    if (f.seq !== null) {
      if (this.lastSeq !== null && f.seq > this.lastSeq + 1) this.seqGaps += f.seq - this.lastSeq - 1;
      this.lastSeq = f.seq;
    }
    this.lastFrame = f;
    this.framesReceived++;

    const [x, y] = f.pose;
    pushIfMoved(this.trail, x, y);
    if (f.truth) pushIfMoved(this.truthTrail, f.truth[0], f.truth[1]);
    if (f.ref) pushIfMoved(this.refTrail, f.ref[0], f.ref[1]);

    const e = f.error ?? [NaN, NaN, NaN];
    const vr = f.vel.ref ?? [NaN, NaN];
    const vd = f.vel.des ?? [NaN, NaN];
    const vm = f.vel.meas ?? [NaN, NaN];
    const d = f.duty ?? [NaN, NaN];
    const th = f.theta ?? [NaN, NaN, NaN, NaN];
    const c = f.cov;
    const sx = c ? Math.sqrt(Math.max(c[0], 0)) : NaN;
    const sy = c ? Math.sqrt(Math.max(c[3], 0)) : NaN;
    this.series.push(f.t, e[0], e[1], e[2], vr[0], vr[1], vd[0], vd[1], vm[0], vm[1], d[0], d[1], th[0], th[1], th[2], th[3], sx, sy);

    const ctl = f.timing?.control;
    if (ctl) this.timing.push(f.t, num(ctl.wake_p99_us), num(ctl.exec_p99_us), num(ctl.exec_max_us), num(ctl.overruns));
    this.version++;
  }

  /** Frames missed: the server's own count when it gives one, else the seq gaps. */
  dropped() {
    const d = this.lastFrame?.dropped;
    return d !== null && d !== undefined ? d : this.seqGaps;
  }
}

function num(v) {
  return typeof v === "number" ? v : NaN;
}

function pushIfMoved(ring, x, y) {
  if (ring.length) {
    const lx = ring.last(0);
    const ly = ring.last(1);
    if (Math.abs(x - lx) < TRAIL_MIN_STEP && Math.abs(y - ly) < TRAIL_MIN_STEP) return;
  }
  ring.push(x, y);
}
