// The status bar's "pose source" group: what it shows of a decoded frame's
// `poses` (src/decode.js; a network pose source, docs/pose-sources.md). Pure,
// for the tests; main.js puts the texts into the page.

/** No fix for longer than this (s) is shown as an error. */
export const FIX_STALE_S = 0.5;

/** The page's names of the source types, and what each is (for the tooltip). */
const TYPES = new Map([
  ["ssl_vision", { name: "SSL-Vision", title: "SSL-Vision detection packets over UDP (pose_source.type ssl_vision)" }],
  ["udp", { name: "UDP", title: "JSON pose datagrams over UDP (pose_source.type udp)" }],
]);

const count = (n) => (n === null || n === undefined ? "—" : String(n));
const ms = (v) => (v === null || v === undefined ? "—" : v.toFixed(1));

/** Seconds with a sign and 3 decimals ("+0.800 s", "−0.012 s"); — when null. */
function signed(s) {
  if (s === null || s === undefined) return "—";
  const abs = Math.abs(s).toFixed(3);
  return `${s < 0 && abs !== "0.000" ? "−" : "+"}${abs} s`;
}

/** The age of the newest fix: ms below a second, else s with one decimal. */
function age(s) {
  if (s === null || s === undefined) return "none yet";
  return s < 1 ? `${Math.round(s * 1000)} ms` : `${s.toFixed(1)} s`;
}

/**
 * The texts of the group for a decoded `poses` (null: no network pose
 * source, the group is hidden). `error`: no fix for more than 0.5 s (or none
 * yet, or its age not known); the `*Warn` flags mark counts above 0, as the
 * status bar's "bad" does.
 * @returns {null | {type: string, error: boolean, typeTitle: string, rate: string,
 *   rateTitle: string, latency: string, offset: string, age: string, dropped: string,
 *   droppedWarn: boolean, filtered: string, filteredWarn: boolean}}
 */
export function formatPoses(poses) {
  if (poses === null || typeof poses !== "object") return null;
  const t = typeof poses.type === "string" ? TYPES.get(poses.type) ?? { name: poses.type, title: "source type unknown" } : null;
  const a = poses.age_s;
  const error = a === null || a === undefined || !(a <= FIX_STALE_S);
  let typeTitle = t ? t.title : "source type unknown";
  if (a === null || a === undefined) typeTitle += "; no fix yet";
  else if (error) typeTitle += `; no fix for ${age(a)} (more than ${FIX_STALE_S} s)`;
  const p50 = poses.lat_p50_ms;
  const p99 = poses.lat_p99_ms;
  const none = (v) => v === null || v === undefined;
  return {
    type: t ? t.name : "—",
    error,
    typeTitle,
    rate: none(poses.fps) ? "—" : `${Math.round(poses.fps)}/s`,
    rateTitle: `Fixes passed to the filter over the last second (${count(poses.fixes)} since the start)`,
    latency: none(p50) && none(p99) ? "—" : `p50 ${ms(p50)} / p99 ${ms(p99)} ms`,
    offset: signed(poses.offset_s),
    age: age(a),
    dropped: count(poses.dropped),
    droppedWarn: poses.dropped > 0,
    filtered: count(poses.filtered),
    filteredWarn: poses.filtered > 0,
  };
}
