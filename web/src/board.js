// The status bar's "motor board" group: what it shows of a decoded frame's
// `board` (src/decode.js; the link of docs/board.md). Pure, for the tests;
// main.js puts the texts into the page.

/** STATE status bits 0…5 (docs/board.md); bits 6 and 7 are named by number. */
export const STATUS_BIT_NAMES = ["watchdog", "bad transition", "rx error", "reset", "clamped", "over-current"];

/** The names of the bits set in `status` (an integer 0…255), lowest first. */
export function statusBitNames(status) {
  const names = [];
  for (let i = 0; i < 8; i++) if ((status >> i) & 1) names.push(STATUS_BIT_NAMES[i] ?? `bit ${i}`);
  return names;
}

const count = (n) => (n === null || n === undefined ? "—" : String(n));

/** What each link state means (io/board_drive.h), for the tooltip. */
const STATE_TITLES = new Map([
  ["streaming", "configured, STATEs arriving"],
  ["connecting", "open; HELLO and CONFIG sent, the board's INFO not confirmed yet"],
  ["silent", "configured, but no STATE lately: HELLO is sent again"],
  ["closed", "the serial port is not open (reopened every second)"],
]);

/**
 * The texts of the group for a decoded `board` (null: no board, the group is
 * hidden). `error`: the link is lost or not streaming, or not known to be
 * either (a field missing); the `*Warn` flags mark counts and bits worth a
 * look, as the status bar's "bad" does.
 * @returns {null | {state: string, error: boolean, stateTitle: string, age: string,
 *   battery: string, bad: string, badWarn: boolean, dutyLost: string,
 *   dutyLostWarn: boolean, status: string, statusWarn: boolean}}
 */
export function formatBoard(board) {
  if (board === null || typeof board !== "object") return null;
  const state = typeof board.state === "string" ? board.state : null;
  const lost = board.lost;
  const error = lost !== false || state !== "streaming";
  let stateText = state ?? (lost === true ? "lost" : "—");
  if (lost === true && state !== null) stateText = `${state} (lost)`;
  let stateTitle = STATE_TITLES.get(state) ?? "link state unknown";
  if (lost === true) stateTitle += "; the link is lost: the robot is being halted";
  else if (lost !== false) stateTitle += "; whether the link is lost is unknown";
  const age = board.age_ms;
  const ageText = age === null || age === undefined ? "—" : age < 0 ? "none yet" : `${Math.round(age)} ms`;
  const mv = board.battery_mv;
  const battery = mv ? `${(mv / 1000).toFixed(2)} V` : "—";
  const bits = board.status;
  const names = bits === null || bits === undefined ? null : statusBitNames(bits);
  return {
    state: stateText,
    error,
    stateTitle,
    age: ageText,
    battery,
    bad: count(board.bad),
    badWarn: board.bad > 0,
    dutyLost: count(board.duty_lost),
    dutyLostWarn: board.duty_lost > 0,
    status: names === null ? "—" : names.length ? names.join(", ") : "ok",
    statusWarn: !!names?.length,
  };
}
