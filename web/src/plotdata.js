// Turning ring-buffer columns into uPlot data: the time window, a min/max
// decimation that keeps spikes (a jitter peak must not vanish when "all" is
// shown), NaN → null (uPlot's gaps).

/**
 * Rows [i0, i1) of the given columns of `ring`, as plain arrays, decimated to
 * at most ~2·maxBuckets rows: each bucket gives two rows whose x are the
 * bucket's first and last x and whose y are, per series, the bucket's min and
 * max (in the order they occur). NaN becomes null.
 * @param {import("./ring.js").Ring} ring
 * @param {string} xCol
 * @param {Array<string|function(number): number>} yCols column names, or fn(row) → value
 */
export function windowData(ring, xCol, yCols, i0, i1, maxBuckets = 1000) {
  const n = Math.max(0, i1 - i0);
  const getters = yCols.map((c) => (typeof c === "function" ? c : (i) => ring.get(c, i)));
  if (n <= 2 * maxBuckets) {
    const xs = new Array(n);
    const ys = getters.map(() => new Array(n));
    for (let k = 0; k < n; k++) {
      const i = i0 + k;
      xs[k] = ring.get(xCol, i);
      for (let s = 0; s < getters.length; s++) ys[s][k] = nn(getters[s](i));
    }
    return [xs, ...ys];
  }
  const per = n / maxBuckets;
  const xs = [];
  const ys = getters.map(() => []);
  for (let b = 0; b < maxBuckets; b++) {
    const a = i0 + Math.floor(b * per);
    const z = Math.min(i0 + Math.floor((b + 1) * per), i1);
    if (z <= a) continue;
    xs.push(ring.get(xCol, a), ring.get(xCol, z - 1));
    for (let s = 0; s < getters.length; s++) {
      let lo = Infinity;
      let hi = -Infinity;
      let ilo = -1;
      let ihi = -1;
      for (let i = a; i < z; i++) {
        const v = getters[s](i);
        if (!Number.isFinite(v)) continue;
        if (v < lo) {
          lo = v;
          ilo = i;
        }
        if (v > hi) {
          hi = v;
          ihi = i;
        }
      }
      if (ilo < 0) ys[s].push(null, null);
      else if (ilo <= ihi) ys[s].push(lo, hi);
      else ys[s].push(hi, lo);
    }
  }
  return [xs, ...ys];
}

function nn(v) {
  return Number.isFinite(v) ? v : null;
}

/** The reference of a θ̂ series: its first finite value that is not ~0 (else 1). */
export function normaliser(ring, col) {
  for (let i = 0; i < ring.length; i++) {
    const v = ring.get(col, i);
    if (Number.isFinite(v) && Math.abs(v) > 1e-12) return v;
  }
  return 1;
}

/** A y range with padding and at least `span` wide, so that noise on a flat line does not fill the plot. */
export function spanRange(span) {
  return (u, min, max) => {
    // ±0.55·span rather than ±0.5: a tick exactly on the edge would be cut in half.
    if (min === null || max === null || !Number.isFinite(min) || !Number.isFinite(max)) return [-0.55 * span, 0.55 * span];
    const pad = (max - min) * 0.08;
    let lo = min - pad;
    let hi = max + pad;
    if (hi - lo < span) {
      const c = (min + max) / 2;
      lo = c - 0.55 * span;
      hi = c + 0.55 * span;
    }
    return [lo, hi];
  };
}
