// Live plots (uPlot): pose error, velocities, θ̂, duties, timing jitter.
// Updated at 10 Hz from the store's rings, over a time window of 10 s, 30 s
// or everything kept.

import uPlot from "uplot";
import { windowData, normaliser, spanRange } from "./plotdata.js";

const AXIS = {
  stroke: "#8a94a6",
  grid: { stroke: "#1b222d", width: 1 },
  ticks: { stroke: "#2a3441", width: 1, size: 4 },
  font: "10px ui-monospace, SFMono-Regular, Menlo, monospace",
  labelFont: "10px system-ui, sans-serif",
  labelSize: 14,
  size: 44,
};

const RAD2DEG = 180 / Math.PI;

const fix = (d) => (u, v) => (v === null || v === undefined ? "—" : v.toFixed(d));

function line(label, stroke, extra = {}) {
  return { label, stroke, width: 1.5, spanGaps: false, points: { show: false }, ...extra };
}

/** Definitions: what each plot shows, from which columns. */
export function plotDefs() {
  return [
    {
      id: "err",
      title: "Pose error (robot frame)",
      ring: "series",
      cols: [(s) => (i) => s.get("e_x", i) * 1000, (s) => (i) => s.get("e_y", i) * 1000, (s) => (i) => s.get("e_h", i) * RAD2DEG],
      series: [line("e_x mm", "#ff5c5c", { value: fix(1) }), line("e_y mm", "#4fc3f7", { value: fix(1) }), line("e_h °", "#ffd54a", { scale: "deg", value: fix(2) })],
      axes: [{ scale: "y", label: "mm" }, { scale: "deg", label: "°", side: 1, grid: { show: false } }],
      minSpan: { y: 2, deg: 1 },
    },
    {
      id: "vel",
      title: "Velocity: reference vs measured",
      ring: "series",
      cols: ["v_ref", "v_meas", "v_des", "w_ref", "w_meas", "w_des"],
      series: [
        line("v ref", "#9e9e9e", { dash: [5, 3], value: fix(3) }),
        line("v meas", "#ffffff", { value: fix(3) }),
        line("v des", "#b388ff", { value: fix(3), show: false }),
        line("ω ref", "#2e9e6b", { dash: [5, 3], scale: "w", value: fix(2) }),
        line("ω meas", "#69f0ae", { scale: "w", value: fix(2) }),
        line("ω des", "#ff80ab", { scale: "w", value: fix(2), show: false }),
      ],
      axes: [{ scale: "y", label: "m/s" }, { scale: "w", label: "rad/s", side: 1, grid: { show: false } }],
      minSpan: { y: 0.1, w: 0.5 },
    },
    {
      id: "theta",
      title: "Adapted θ̂ (÷ first value; legend: raw)",
      ring: "series",
      normalise: ["th1", "th2", "th3", "th4"],
      series: [line("θ̂1", "#ff8a65"), line("θ̂2", "#4dd0e1"), line("θ̂3", "#aed581"), line("θ̂4", "#ba68c8")],
      axes: [{ scale: "y", label: "× θ̂(0)" }],
      minSpan: { y: 0.1 },
    },
    {
      id: "duty",
      title: "Duty cycles",
      ring: "series",
      cols: ["duty_l", "duty_r"],
      series: [line("left %", "#ffb74d", { value: fix(1) }), line("right %", "#64b5f6", { value: fix(1) })],
      axes: [{ scale: "y", label: "%" }],
      minSpan: {},
    },
    {
      id: "timing",
      title: "Control task timing (p99, every 30th frame)",
      ring: "timing",
      cols: ["wake_p99", "exec_p99"],
      series: [
        line("wake p99 µs", "#ff5c5c", { points: { show: true, size: 4 }, spanGaps: true, value: fix(1) }),
        line("exec p99 µs", "#4fc3f7", { points: { show: true, size: 4 }, spanGaps: true, value: fix(1) }),
      ],
      axes: [{ scale: "y", label: "µs" }],
      minSpan: { y: 20 },
    },
  ];
}

export class Plots {
  constructor(container, store) {
    this.container = container;
    this.store = store;
    this.window = 10; // s, or Infinity
    this.frozen = false;
    this.plots = [];
    this.lastKey = "";
    this.norms = new Map();
    this.normGen = -1;
    for (const def of plotDefs()) this.plots.push(this.make(def));
    new ResizeObserver(() => this.resize()).observe(container);
    this.resize();
  }

  make(def) {
    const box = document.createElement("div");
    box.className = "plot";
    box.dataset.plot = def.id;
    const h = document.createElement("div");
    h.className = "plot-title";
    h.textContent = def.title;
    box.appendChild(h);
    this.container.appendChild(box);
    const xr = { range: null };
    const scales = { x: { time: false, range: (u, min, max) => xr.range ?? [min, max] } };
    for (const [name, span] of Object.entries(def.minSpan)) scales[name] = { range: spanRange(span) };
    if (def.id === "duty") scales.y = { range: (u, min, max) => [Math.min(-10, min ?? 0), Math.max(10, max ?? 0)] };
    const series = [{ label: "t s", value: (u, v) => (v === null || v === undefined ? "—" : v.toFixed(2)) }, ...def.series];
    if (def.normalise) {
      def.series.forEach((s, k) => {
        s.value = (u, v) => {
          if (v === null || v === undefined) return "—";
          const raw = v * (this.norms.get(def.normalise[k]) ?? 1);
          return Math.abs(raw) < 0.01 && raw !== 0 ? raw.toExponential(3) : raw.toPrecision(4);
        };
      });
    }
    const axes = [{ ...AXIS, size: 26, label: null, values: (u, ticks) => ticks.map((t) => `${+t.toFixed(2)}`) }, ...def.axes.map((a) => ({ ...AXIS, ...a, grid: { ...AXIS.grid, ...(a.grid || {}) } }))];
    const opts = {
      width: 400,
      height: 118,
      scales,
      series,
      axes,
      legend: { show: true, live: true },
      cursor: { drag: { x: false, y: false }, points: { size: 5 } },
      padding: [6, 6, 0, 0],
    };
    const empty = [[], ...def.series.map(() => [])];
    const u = new uPlot(opts, empty, box);
    return { def, u, box, xr, height: opts.height };
  }

  /** Width of the panel; heights shared so that all plots fit without scrolling when they can. */
  resize() {
    const w = Math.max(200, Math.floor(this.container.clientWidth - 16));
    const avail = this.container.clientHeight - 10;
    let overhead = 0;
    for (const p of this.plots) overhead += p.box.offsetHeight - p.height + 6;
    let h = Math.max(72, Math.min(180, Math.floor((avail - overhead) / this.plots.length)));
    const apply = () => {
      for (const p of this.plots) {
        p.height = h;
        p.u.setSize({ width: w, height: h });
      }
    };
    apply();
    const over = this.container.scrollHeight - this.container.clientHeight;
    if (over > 0 && h > 72) {
      h = Math.max(72, h - Math.ceil(over / this.plots.length));
      apply();
    }
  }

  setWindow(seconds) {
    this.window = seconds;
    this.lastKey = "";
    this.update(true);
  }

  setFrozen(f) {
    this.frozen = f;
    if (!f) this.update(true);
  }

  update(force = false) {
    if (this.frozen && !force) return;
    const s = this.store;
    const key = `${s.series.total},${s.timing.total},${this.window}`;
    if (!force && key === this.lastKey) return;
    this.lastKey = key;
    const series = s.series;
    if (!this.refitted && series.length > 0) {
      this.refitted = true;
      requestAnimationFrame(() => this.resize());
    }
    if (series.generation !== this.normGen) {
      this.norms.clear();
      this.normGen = series.generation;
    }
    const tNow = series.length ? series.last("t") : 0;
    const t0 = Number.isFinite(this.window) ? tNow - this.window : series.length ? series.get("t", 0) : 0;
    // One x range for all plots, so that they line up.
    let range = null;
    if (series.length) {
      const first = series.get("t", 0);
      if (Number.isFinite(this.window)) range = first > t0 ? [first, Math.max(tNow, first + this.window)] : [t0, tNow];
      else range = tNow > first ? [first, tNow] : null;
    }
    for (const p of this.plots) {
      const ring = s[p.def.ring];
      const i0 = Number.isFinite(this.window) ? ring.lowerBound("t", t0) : 0;
      const i1 = ring.length;
      let cols;
      if (p.def.normalise) {
        cols = p.def.normalise.map((c) => {
          if (!this.norms.has(c) || this.norms.get(c) === 1) this.norms.set(c, normaliser(ring, c));
          const k = this.norms.get(c);
          return (i) => ring.get(c, i) / k;
        });
      } else {
        cols = p.def.cols.map((c) => (typeof c === "function" ? c(ring) : c));
      }
      const data = windowData(ring, "t", cols, i0, i1, 600);
      p.xr.range = range;
      p.u.setData(data);
      // Without the cursor on the plot, the legend shows the latest values.
      if (p.u.cursor.left === undefined || p.u.cursor.left < 0) {
        const n = data[0].length;
        if (n) p.u.setLegend({ idx: n - 1 });
      }
    }
  }
}
