#!/usr/bin/env python3
"""The motor board's figures: `diffctl run --board` on `diffctl board-emu`
through a pseudo-terminal (docs/board.md), in real time, on robot R0
(profiles/r0.yaml, 10 ms control), odometry only.

    tools/board_bench.py [--bin build/bin/diffctl] [--seconds 600] [--json FILE]

a. DUTY timing and command latency, for --seconds: the board times the DUTY
   frames as they arrive (board-emu --json: the gaps between consecutive ones,
   read at its 0.2 ms loop turns), while one TCP client sends set_point lines
   (random points within +-0.3 m) at random 10-99 ms intervals, each waiting
   for its reply. Targets: no gap longer than 2 control periods; the run's
   command latency (a command's arrival at the server to the DUTY written
   that carries it, docs/protocol.md) p99 <= one control period + 1 ms.
b. Tracking through the board: scenarios/bench/mrac_figure_eight.yaml (60 s)
   driven over the link (the controller sees odometry only), and the same
   scenario in `diffctl sim` (the controller sees the true pose). From both
   logs, the RMS and max of the lateral pose error e_y (docs/log.md) over the
   cycles in mode "path": each is the error the controller saw, to its own
   pose estimate. Target: the board run's RMS <= 2x the simulator's.
   board-emu runs at its default --rate (5 kHz), so that a DUTY acts within
   0.2 ms of its arrival, as on a real board (docs/board.md). The
   board run's final true pose (board-emu's) against its final estimate is
   the odometry's drift.

Prints each figure with its target and "met" / "NOT met"; a missed target does
not fail the run, an error does (exit 1). --json FILE writes {"duty_gap_ms",
"command_latency_us", "board", "commands", "tracking": {"board_rms_ey_m",
"board_max_ey_m", "sim_rms_ey_m", "sim_max_ey_m", "ratio", "final_truth",
"final_estimate", "drift_m"}, "seconds"} (tools/bench_results.py reads it).
"""
import argparse, csv, json, math, os, random, signal, socket, subprocess, sys, tempfile, time

ROOT = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
CONFIG = os.path.join(ROOT, "profiles", "r0.yaml")
SCENARIO = os.path.join(ROOT, "scenarios", "bench", "mrac_figure_eight.yaml")
PERIOD_MS = 10.0  # profiles/r0.yaml: controller.period
TRACKING_RUN_S = 62  # the scenario's 60 s and the hold at its end


class Processes:
    """The subprocesses started here, stopped on every way out."""

    def __init__(self):
        self.procs = []

    def start(self, args, **kw):
        p = subprocess.Popen(args, **kw)
        self.procs.append(p)
        return p

    def stop_all(self):
        for p in self.procs:
            if p.poll() is None:
                p.terminate()
        for p in self.procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                p.kill()
                p.wait()


def free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def wait_port(port, deadline, proc):
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return True
        except OSError:
            time.sleep(0.05)
    return False


def start_emu(procs, binary, tmp, name, robot_args):
    """board-emu with --link and --json; returns (process, link, json path, stderr path)."""
    link = os.path.join(tmp, name)
    out = os.path.join(tmp, name + "_emu.json")
    err = os.path.join(tmp, name + "_emu.err")
    with open(err, "w") as e:
        emu = procs.start([binary, "board-emu", *robot_args, "--link", link, "--json", out],
                          stdout=subprocess.PIPE, stderr=e, text=True)
    line = emu.stdout.readline()  # its pty, once the link exists
    if not line.startswith("diffctl board-emu: "):
        emu.wait(timeout=5)
        raise RuntimeError("board-emu did not start: " + line + read_text(err))
    return emu, link, out, err


def stop_emu(emu, out, err):
    emu.send_signal(signal.SIGTERM)
    try:
        emu.wait(timeout=10)
    except subprocess.TimeoutExpired:
        raise RuntimeError("board-emu did not stop on SIGTERM") from None
    if emu.returncode != 0 or not os.path.exists(out):
        raise RuntimeError(f"board-emu failed ({emu.returncode}): {read_text(err)}")
    with open(out) as f:
        return json.load(f)


def read_text(path):
    try:
        with open(path, errors="replace") as f:
            return f.read().strip()
    except OSError:
        return ""


def finish_run(proc, err, summary, timeout):
    try:
        proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RuntimeError("diffctl run did not end") from None
    if proc.returncode != 0:
        raise RuntimeError(f"diffctl run failed ({proc.returncode}): {read_text(err)}")
    with open(summary) as f:
        return json.load(f)


def send_set_points(port, proc, seconds, rng):
    """set_point lines at random 10-99 ms intervals, each waiting for its reply,
    for `seconds` or until the server goes away. Returns {"sent", "ok", "refused",
    "reasons": {error: count}} (the first ones are refused while the controller
    starts: the server listens before it runs)."""
    sent = ok = refused = 0
    reasons = {}
    end = time.monotonic() + seconds
    try:
        with socket.create_connection(("127.0.0.1", port), timeout=5) as s:
            f = s.makefile("rb")
            while time.monotonic() < end and proc.poll() is None:
                x, y = round(rng.uniform(-0.3, 0.3), 4), round(rng.uniform(-0.3, 0.3), 4)
                s.sendall((json.dumps({"cmd": "set_point", "x": x, "y": y}) + "\n").encode())
                reply = f.readline()
                if not reply:
                    break
                sent += 1
                r = json.loads(reply)
                if r.get("ok"):
                    ok += 1
                else:
                    refused += 1
                    why = str(r.get("error", "?"))
                    reasons[why] = reasons.get(why, 0) + 1
                time.sleep(rng.randint(10, 99) * 1e-3)
    except (ConnectionError, socket.timeout):
        pass  # the run ended (its --duration) while a line was on its way
    return {"sent": sent, "ok": ok, "refused": refused, "reasons": reasons}


def duty_and_latency(procs, binary, tmp, seconds):
    emu, link, emu_json, emu_err = start_emu(procs, binary, tmp, "a", ["--config", CONFIG, "-q"])
    port = free_port()
    summary = os.path.join(tmp, "a_run.json")
    err = os.path.join(tmp, "a_run.err")
    with open(err, "w") as e:
        run = procs.start([binary, "run", "--board", link, "--config", CONFIG, "--duration", str(seconds),
                           "--no-http", "--listen", f"127.0.0.1:{port}", "-q", "--summary", summary],
                          stdout=subprocess.DEVNULL, stderr=e)
    if not wait_port(port, time.monotonic() + 10, run):
        raise RuntimeError(f"diffctl run did not listen on port {port}: {read_text(err)}")
    commands = send_set_points(port, run, seconds, random.Random(1))
    sm = finish_run(run, err, summary, seconds + 30)
    return stop_emu(emu, emu_json, emu_err), sm, commands


def path_errors(log):
    """RMS and max |e_y| over the log's rows in mode "path", their count, and
    the time and mode of the first row after the path that is not in it."""
    n, sq, peak, left = 0, 0.0, 0.0, None
    with open(log, newline="") as f:
        for row in csv.DictReader(f):
            if row.get("mode") != "path":
                if n > 0 and left is None:
                    left = (float(row["t"]), row.get("mode"))
                continue
            if not row.get("e_y"):
                continue
            e = float(row["e_y"])
            n += 1
            sq += e * e
            peak = max(peak, abs(e))
    if n == 0:
        raise RuntimeError(f"{log}: no cycles in mode path")
    return math.sqrt(sq / n), peak, n, left


def tracking(procs, binary, tmp):
    emu, link, emu_json, emu_err = start_emu(procs, binary, tmp, "b", ["--script", SCENARIO, "-q"])
    log = os.path.join(tmp, "b_run.csv")
    summary = os.path.join(tmp, "b_run.json")
    err = os.path.join(tmp, "b_run.err")
    with open(err, "w") as e:
        run = procs.start([binary, "run", "--board", link, "--script", SCENARIO, "--duration",
                           str(TRACKING_RUN_S), "--no-http", "--no-listen", "--log", log, "-q",
                           "--summary", summary], stdout=subprocess.DEVNULL, stderr=e)
    sm = finish_run(run, err, summary, TRACKING_RUN_S + 30)
    emu_sum = stop_emu(emu, emu_json, emu_err)
    sim_log = os.path.join(tmp, "sim.csv")
    r = subprocess.run([binary, "sim", SCENARIO, "--log", sim_log, "--summary", os.path.join(tmp, "sim.json"),
                        "-q"], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, timeout=300)
    if r.returncode != 0:
        raise RuntimeError(f"diffctl sim failed ({r.returncode}): {r.stderr.strip()}")
    board_rms, board_max, board_n, board_left = path_errors(log)
    sim_rms, sim_max, sim_n, _ = path_errors(sim_log)
    truth, est = emu_sum["final_pose"], sm["final_estimate"]
    return {"board_rms_ey_m": board_rms, "board_max_ey_m": board_max, "board_path_cycles": board_n,
            "sim_rms_ey_m": sim_rms, "sim_max_ey_m": sim_max, "sim_path_cycles": sim_n,
            "ratio": board_rms / sim_rms if sim_rms > 0 else None,
            "final_truth": truth, "final_estimate": est,
            "drift_m": math.hypot(est[0] - truth[0], est[1] - truth[1]),
            "drift_h_rad": math.remainder(est[2] - truth[2], 2.0 * math.pi),
            "board_path_left": {"t": board_left[0], "mode": board_left[1]} if board_left else None,
            "board_control_overruns": sm["timing"]["control"]["overruns"],
            "board_duty_not_applied": sm.get("board", {}).get("duty_not_applied")}


def verdict(ok):
    return "met" if ok else "NOT met"


def report(a, gaps, lat, board, commands, tr):
    print(f"  a. {a.seconds:g} s on the board, set_points at random 10-99 ms intervals")
    print(f"     DUTY gaps at the board (arrival to arrival, read at its 0.2 ms loop turns) [ms]: "
          f"p50 {gaps['p50']:.3f}, p99 {gaps['p99']:.3f}, p99.9 {gaps['p999']:.3f}, max {gaps['max']:.3f}, "
          f"mean {gaps['mean']:.3f} ({gaps['count']} gaps)")
    print(f"     target: no gap over 2 periods ({2 * PERIOD_MS:g} ms): {gaps['over_2_periods']} over, "
          f"{verdict(gaps['over_2_periods'] == 0)}")
    print(f"     command latency (arrival at the server to the DUTY written that carries it) [ms]: "
          f"min {lat['min'] * 1e-3:.2f}, mean {lat['mean'] * 1e-3:.2f}, p99 {lat['p99'] * 1e-3:.2f}, "
          f"max {lat['max'] * 1e-3:.2f} ({lat.get('count', 0)} commands; {commands['sent']} sent, "
          f"{commands['ok']} accepted, {commands['refused']} refused)")
    for why, n in commands["reasons"].items():
        print(f"       refused {n}x: {why}")
    print(f"     target: p99 <= one period + 1 ms ({PERIOD_MS + 1:g} ms): {verdict(lat.get('count', 0) > 0 and lat['p99'] <= 1e3 * (PERIOD_MS + 1))}")
    print(f"     link: {board['host_bad_frames']} bad frames at the host, {board['board_rx_errors']} at the board; "
          f"{board['duty_sent']} DUTY sent, {board['duty_dropped']} dropped (device full), "
          f"{board['duty_not_applied']} not applied; {board['duty_received']} received by the board, "
          f"{board['watchdog_trips']} watchdog trips (counted to board-emu's end: one comes 0.2 s after "
          f"the host's last STOP when board-emu outlives it that long), {board['reinits']} re-inits")
    print(f"     control task: {board['control_overruns']} overruns, wake-up latency p99 "
          f"{board['control_wake_p99_us']:.0f} us, max {board['control_wake_max_us']:.0f} us")
    print(f"  b. figure-eight (scenarios/bench/mrac_figure_eight.yaml, R0, {TRACKING_RUN_S} s)")
    print(f"     RMS / max e_y over the cycles in mode path, to the controller's own pose:")
    print(f"       through the board (odometry) {tr['board_rms_ey_m'] * 1e3:.3f} / {tr['board_max_ey_m'] * 1e3:.3f} mm "
          f"({tr['board_path_cycles']} cycles)")
    print(f"       diffctl sim (true pose)      {tr['sim_rms_ey_m'] * 1e3:.3f} / {tr['sim_max_ey_m'] * 1e3:.3f} mm "
          f"({tr['sim_path_cycles']} cycles)")
    left = tr["board_path_left"]
    if tr["board_path_cycles"] < 0.99 * tr["sim_path_cycles"] and left:
        print(f"     note: the board run left the path at t = {left['t']:.2f} s (mode {left['mode']}; "
              f"{tr['board_control_overruns']} control overruns): its figures cover "
              f"{tr['board_path_cycles']} cycles, the simulator's {tr['sim_path_cycles']}")
    ratio = tr["ratio"]
    shown = f"{ratio:.2f} x" if ratio is not None else "no ratio (sim RMS 0)"
    print(f"     target: board RMS <= 2 x sim RMS: {shown}, {verdict(ratio is not None and ratio <= 2.0)}")
    t, e = tr["final_truth"], tr["final_estimate"]
    print(f"     odometry drift at the end: true pose ({t[0]:+.4f} m, {t[1]:+.4f} m, {t[2]:+.4f} rad) (board-emu), "
          f"estimate ({e[0]:+.4f} m, {e[1]:+.4f} m, {e[2]:+.4f} rad): {tr['drift_m'] * 1e3:.1f} mm, "
          f"{tr['drift_h_rad']:+.4f} rad")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin/diffctl")
    ap.add_argument("--seconds", type=float, default=600.0)
    ap.add_argument("--json")
    a = ap.parse_args()
    if not a.seconds > 0:
        ap.error("--seconds must be > 0")
    binary = os.path.realpath(a.bin)
    # SIGTERM as Ctrl-C: the way out through `finally`, which stops the subprocesses.
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))
    procs = Processes()
    try:
        with tempfile.TemporaryDirectory() as tmp:
            try:
                emu_a, run_a, commands = duty_and_latency(procs, binary, tmp, a.seconds)
                tr = tracking(procs, binary, tmp)
            finally:
                procs.stop_all()  # before the temp dir goes
    except (RuntimeError, OSError, ValueError, KeyError, subprocess.SubprocessError) as e:
        print(f"board_bench: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130
    gaps, lat = emu_a["duty_gap_ms"], run_a["command_latency_us"]
    b = run_a.get("board", {})
    board = {k: b.get(k) for k in ("host_bad_frames", "board_rx_errors", "duty_sent", "duty_dropped",
                                   "duty_not_applied", "states", "reinits", "opens")}
    board.update({"duty_received": emu_a["duty_received"], "watchdog_trips": emu_a["watchdog_trips"],
                  "bytes_lost": emu_a["bytes_lost"]})
    cmds = commands
    control = run_a["timing"]["control"]
    board.update({"control_overruns": control["overruns"],
                  "control_wake_p99_us": control["wake_latency"]["p99_us"],
                  "control_wake_max_us": control["wake_latency"]["max_us"]})
    report(a, gaps, lat, board, cmds, tr)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"duty_gap_ms": gaps, "command_latency_us": lat, "board": board, "commands": cmds,
                       "tracking": tr, "seconds": a.seconds}, fh, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
