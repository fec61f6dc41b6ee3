// Requests of docs/protocol.md and the matching of replies to them.
//
// Each builder returns the request object with `cmd` first, the command's
// fields, and no id; RequestTracker adds the id and remembers the request
// until its reply arrives.

export const MAX_LINE_BYTES = 4096;

const enc = new TextEncoder();
export const byteLength = (s) => enc.encode(s).length;

function finite(name, v) {
  if (typeof v !== "number" || !Number.isFinite(v)) throw new TypeError(`${name} must be a finite number (got ${v})`);
  return v;
}

export function setPoint(x, y, h = null, tolerance = null) {
  const r = { cmd: "set_point", x: finite("x", x), y: finite("y", y) };
  if (h !== null && h !== undefined) r.h = finite("h", h);
  if (tolerance !== null && tolerance !== undefined) r.tolerance = finite("tolerance", tolerance);
  return r;
}

export function setVelocity(v, angle, w = null, frame = null) {
  const r = { cmd: "set_velocity", v: finite("v", v), angle: finite("angle", angle) };
  if (w !== null && w !== undefined) r.w = finite("w", w);
  if (frame !== null && frame !== undefined) {
    if (frame !== "world" && frame !== "robot") throw new TypeError(`frame must be "world" or "robot"`);
    r.frame = frame;
  }
  return r;
}

export function setAngularVelocity(w) {
  return { cmd: "set_angular_velocity", w: finite("w", w) };
}

export function followPath(points, v) {
  return { cmd: "follow_path", v: finite("v", v), points: points.map((p) => [finite("x", p[0]), finite("y", p[1])]) };
}

export function setTrajectory(points) {
  return { cmd: "set_trajectory", points: points.map((p) => p.map((c, i) => finite(i < 2 ? "x" : "h", c))) };
}

export const halt = () => ({ cmd: "halt" });
export const status = () => ({ cmd: "status" });
export const auth = (token) => ({ cmd: "auth", token: String(token) });
export const replaySeek = (t) => ({ cmd: "replay_seek", t: finite("t", t) });
export function replaySpeed(speed) {
  finite("speed", speed);
  if (speed < 0 || speed > 100) throw new RangeError("replay speed must be in [0, 100]");
  return { cmd: "replay_speed", speed };
}

/** The text sent for a request with an id: compact JSON, id last. */
export function encodeRequest(req, id) {
  return JSON.stringify(id === undefined || id === null ? req : { ...req, id });
}

/** Would this follow_path (with an id of up to `idDigits` digits) fit one line? */
export function followPathFits(points, v, idDigits = 10) {
  return byteLength(encodeRequest(followPath(points, v), 10 ** (idDigits - 1))) <= MAX_LINE_BYTES;
}

/**
 * Gives each request a numeric id and matches replies to it. Replies come
 * in the order of the requests (docs/protocol.md); a reply without an id
 * (the request was not valid JSON, say) is matched to the oldest pending one.
 */
export class RequestTracker {
  constructor({ now = () => Date.now(), timeoutMs = 5000 } = {}) {
    this.nextId = 1;
    this.pending = new Map(); // id -> {id, req, text, sentAt, meta}
    this.now = now;
    this.timeoutMs = timeoutMs;
  }

  /** Assign an id; returns {id, text} to send. */
  prepare(req, meta = {}) {
    const id = this.nextId++;
    const text = encodeRequest(req, id);
    this.pending.set(id, { id, req, text, sentAt: this.now(), meta });
    return { id, text };
  }

  /** Forget a request that could not be sent. */
  cancel(id) {
    this.pending.delete(id);
  }

  /**
   * Match a decoded reply ({ok, id, error}). Returns {request, reply} or
   * {request: null, reply} when nothing was pending for it.
   */
  match(reply) {
    let entry = null;
    if (reply.id !== null && reply.id !== undefined) {
      entry = this.pending.get(reply.id) ?? null;
      if (entry) this.pending.delete(reply.id);
    } else if (this.pending.size) {
      const first = this.pending.keys().next().value;
      entry = this.pending.get(first);
      this.pending.delete(first);
    }
    return { request: entry, reply };
  }

  /** Requests older than the timeout, removed from the pending set. */
  expire() {
    const t = this.now();
    const out = [];
    for (const [id, e] of this.pending) {
      if (t - e.sentAt > this.timeoutMs) {
        out.push(e);
        this.pending.delete(id);
      }
    }
    return out;
  }

  /** Everything pending (the connection closed): removed and returned. */
  drain() {
    const out = [...this.pending.values()];
    this.pending.clear();
    return out;
  }
}
