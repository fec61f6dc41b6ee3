// A fixed-capacity ring buffer of rows of numbers, one Float64Array a column.
// Pushing into a full ring overwrites the oldest row; nothing allocates after
// construction. Index 0 is the oldest row kept.

export class Ring {
  /**
   * @param {number} capacity rows kept
   * @param {string[]|number} columns column names, or a count
   */
  constructor(capacity, columns = 1) {
    if (!(Number.isInteger(capacity) && capacity > 0)) throw new RangeError("capacity must be a positive integer");
    this.capacity = capacity;
    this.names = Array.isArray(columns) ? columns.slice() : Array.from({ length: columns }, (_, i) => `c${i}`);
    this.cols = this.names.map(() => new Float64Array(capacity));
    this.index = Object.fromEntries(this.names.map((n, i) => [n, i]));
    this.head = 0; // next write position
    this.length = 0;
    this.total = 0; // rows ever pushed (for change detection)
    this.generation = 0; // bumped by clear()
  }

  clear() {
    this.head = 0;
    this.length = 0;
    this.total++;
    this.generation++;
  }

  /** Append one row: values in column order (missing ones become NaN). */
  push(...values) {
    const h = this.head;
    for (let c = 0; c < this.cols.length; c++) {
      const v = values[c];
      this.cols[c][h] = typeof v === "number" ? v : NaN;
    }
    this.head = h + 1 === this.capacity ? 0 : h + 1;
    if (this.length < this.capacity) this.length++;
    this.total++;
  }

  /** Physical position of logical row i (0 = oldest). */
  pos(i) {
    const p = this.head - this.length + i;
    return p < 0 ? p + this.capacity : p;
  }

  get(col, i) {
    const c = typeof col === "number" ? col : this.index[col];
    return this.cols[c][this.pos(i)];
  }

  /** The newest row's value of a column (NaN when empty). */
  last(col) {
    return this.length ? this.get(col, this.length - 1) : NaN;
  }

  /** Column `col` rows [from, to) oldest first, into a new Float64Array (or `out`). */
  slice(col, from = 0, to = this.length, out = null) {
    const c = typeof col === "number" ? col : this.index[col];
    const n = Math.max(0, to - from);
    const dst = out ?? new Float64Array(n);
    const src = this.cols[c];
    for (let i = 0; i < n; i++) dst[i] = src[this.pos(from + i)];
    return dst;
  }

  /**
   * First logical row whose column `col` is ≥ v, assuming the column
   * non-decreasing (a time column). Returns length when none.
   */
  lowerBound(col, v) {
    let lo = 0;
    let hi = this.length;
    while (lo < hi) {
      const mid = (lo + hi) >> 1;
      if (this.get(col, mid) < v) lo = mid + 1;
      else hi = mid;
    }
    return lo;
  }

  /** Call fn(x, y) for every row of two columns, oldest first, without allocating. */
  forEach2(cx, cy, fn) {
    const a = this.cols[typeof cx === "number" ? cx : this.index[cx]];
    const b = this.cols[typeof cy === "number" ? cy : this.index[cy]];
    for (let i = 0; i < this.length; i++) {
      const p = this.pos(i);
      fn(a[p], b[p]);
    }
  }
}
