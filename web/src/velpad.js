// The velocity pad: a circle; dragging from its centre drives the robot with
// set_velocity, v proportional to the distance (up to the max speed at the
// rim) and angle = the drag's direction in the WORLD frame. The view never
// rotates, so screen up is world +y and screen right is world +x.

/**
 * Map a drag offset from the pad's centre (screen pixels, y down) to a
 * velocity command.
 * @returns {{v: number, angle: number, r: number}} r in [0, 1] (fraction of the radius)
 */
export function padToVelocity(dx, dy, radius, vmax, deadzone = 0.08) {
  const d = Math.hypot(dx, dy);
  let r = radius > 0 ? Math.min(d / radius, 1) : 0;
  const angle = d > 0 ? Math.atan2(-dy, dx) : 0; // screen y down -> world y up
  if (r < deadzone) r = 0;
  const v = r === 0 ? 0 : ((r - deadzone) / (1 - deadzone)) * vmax;
  return { v: Math.round(v * 1000) / 1000, angle: Math.round(angle * 1000) / 1000, r };
}

export const RENEW_MS = 200; // the server's watchdog halts after 0.5 s

/**
 * The pad's DOM widget: a <canvas> drawn with the knob; calls
 * onDrive({v, angle}) immediately on press, on each change (at most every
 * 50 ms) and every RENEW_MS while held, and onRelease() when let go.
 */
export class VelocityPad {
  constructor(canvas, { getMaxSpeed, onDrive, onRelease, isEnabled = () => true }) {
    this.canvas = canvas;
    this.getMaxSpeed = getMaxSpeed;
    this.onDrive = onDrive;
    this.onRelease = onRelease;
    this.isEnabled = isEnabled;
    this.active = false;
    this.knob = { dx: 0, dy: 0 };
    this.cmd = null;
    this.timer = null;
    this.lastSent = 0;
    this.pointerId = null;
    canvas.addEventListener("pointerdown", (e) => this.down(e));
    canvas.addEventListener("pointermove", (e) => this.move(e));
    canvas.addEventListener("pointerup", (e) => this.up(e));
    canvas.addEventListener("pointercancel", (e) => this.up(e));
    canvas.addEventListener("lostpointercapture", (e) => this.up(e));
    new ResizeObserver(() => this.draw()).observe(canvas);
    this.draw();
  }

  radius() {
    const r = this.canvas.getBoundingClientRect();
    return Math.min(r.width, r.height) / 2 - 8;
  }

  offset(e) {
    const r = this.canvas.getBoundingClientRect();
    return { dx: e.clientX - (r.left + r.width / 2), dy: e.clientY - (r.top + r.height / 2) };
  }

  down(e) {
    if (e.button !== 0 || !this.isEnabled()) return;
    e.preventDefault();
    this.canvas.setPointerCapture(e.pointerId);
    this.pointerId = e.pointerId;
    this.active = true;
    this.update(this.offset(e), true);
    this.timer = setInterval(() => this.send(), RENEW_MS);
  }

  move(e) {
    if (!this.active || e.pointerId !== this.pointerId) return;
    this.update(this.offset(e), false);
  }

  /** Released (e: the pointer event; null: released by the page, e.g. the window lost the focus). */
  up(e) {
    if (!this.active || (e && e.pointerId !== this.pointerId)) return;
    this.active = false;
    this.pointerId = null;
    clearInterval(this.timer);
    this.timer = null;
    this.knob = { dx: 0, dy: 0 };
    this.cmd = null;
    this.draw();
    this.onRelease();
  }

  /** Stop without sending (e.g. HALT was pressed, the connection closed). */
  cancel() {
    if (!this.active) return;
    this.active = false;
    clearInterval(this.timer);
    this.timer = null;
    this.knob = { dx: 0, dy: 0 };
    this.cmd = null;
    this.draw();
  }

  update({ dx, dy }, force) {
    const R = this.radius();
    const d = Math.hypot(dx, dy);
    const k = d > R ? R / d : 1;
    this.knob = { dx: dx * k, dy: dy * k };
    this.cmd = padToVelocity(dx, dy, R, this.getMaxSpeed());
    this.draw();
    const now = performance.now();
    if (force || now - this.lastSent >= 50) this.send();
  }

  send() {
    if (!this.active || !this.cmd) return;
    this.lastSent = performance.now();
    this.onDrive(this.cmd);
  }

  draw() {
    const c = this.canvas;
    const dpr = window.devicePixelRatio || 1;
    const rect = c.getBoundingClientRect();
    if (rect.width === 0) return;
    if (c.width !== Math.round(rect.width * dpr)) c.width = Math.round(rect.width * dpr);
    if (c.height !== Math.round(rect.height * dpr)) c.height = Math.round(rect.height * dpr);
    const g = c.getContext("2d");
    g.setTransform(dpr, 0, 0, dpr, 0, 0);
    const w = rect.width;
    const h = rect.height;
    const cx = w / 2;
    const cy = h / 2;
    const R = this.radius();
    g.clearRect(0, 0, w, h);
    const enabled = this.isEnabled();
    g.globalAlpha = enabled ? 1 : 0.35;
    g.fillStyle = "rgba(255,255,255,0.04)";
    g.strokeStyle = this.active ? "#ffb000" : "#5a6577";
    g.lineWidth = 2;
    g.beginPath();
    g.arc(cx, cy, R, 0, 2 * Math.PI);
    g.fill();
    g.stroke();
    g.strokeStyle = "#2f3846";
    g.lineWidth = 1;
    g.beginPath();
    g.arc(cx, cy, R / 2, 0, 2 * Math.PI);
    g.moveTo(cx - R, cy);
    g.lineTo(cx + R, cy);
    g.moveTo(cx, cy - R);
    g.lineTo(cx, cy + R);
    g.stroke();
    g.fillStyle = "#8a94a6";
    g.font = "10px system-ui, sans-serif";
    g.textAlign = "center";
    g.textBaseline = "middle";
    g.fillText("+y", cx, cy - R + 10);
    g.fillText("+x", cx + R - 11, cy);
    const kx = cx + this.knob.dx;
    const ky = cy + this.knob.dy;
    if (this.active) {
      g.strokeStyle = "#ffb000";
      g.lineWidth = 2;
      g.beginPath();
      g.moveTo(cx, cy);
      g.lineTo(kx, ky);
      g.stroke();
    }
    g.fillStyle = this.active ? "#ffb000" : "#9aa5b8";
    g.beginPath();
    g.arc(kx, ky, 9, 0, 2 * Math.PI);
    g.fill();
    if (this.active && this.cmd) {
      g.fillStyle = "#e8ecf2";
      g.font = "11px ui-monospace, monospace";
      g.fillText(`${this.cmd.v.toFixed(2)} m/s  ${((this.cmd.angle * 180) / Math.PI).toFixed(0)}°`, cx, h - 8);
    }
    g.globalAlpha = 1;
  }
}
