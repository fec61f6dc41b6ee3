#!/usr/bin/env python3
"""The control task under a flood of point-list commands: `diffctl run` on the
simulated robot, first idle for S seconds, then again while one TCP client
sends follow_path (or set_trajectory) lines back to back (each waits for its
reply) for S seconds. Prints the control task's execution time (mean, p99,
max) and overruns of both runs from their summaries. A follow_path is
validated, fitted and profiled, and a set_trajectory validated and copied, on
the command server's thread, so the control task's p99 under the flood should
stay within 2x (+20 us) of the idle run's, with 0 overruns.

    tools/path_flood.py [--bin build/bin/diffctl] [--seconds 6] [--points 216]
                        [--command follow_path|set_trajectory] [--json FILE]

--points: points a line (for follow_path 216 fit the classic 4096-byte line and
20000 is the planner's capacity; for set_trajectory 1000 is the capacity, sent
as [x, y, h] with a tolerance each). --json FILE writes {"command", "points",
"seconds", "idle": {...}, "flood": {...}, "lines_sent", "lines_ok",
"lines_refused"} (tools/bench_results.py reads it); each run: {"exec_mean_us",
"exec_p99_us", "exec_max_us", "overruns", "activations"}.
"""
import argparse, json, math, os, socket, subprocess, sys, tempfile, time


def trajectory_line(points, k):
    # A ring of set_points, each with a heading and a tolerance: the most a
    # set_trajectory point asks the validation to check.
    pts = []
    for i in range(points):
        a = 2.0 * math.pi * i / points + 0.001 * k
        pts.append([round(0.5 + 0.4 * math.cos(a), 6), round(0.4 * math.sin(a), 6), round(a, 6)])
    return json.dumps({"cmd": "set_trajectory", "points": pts, "tolerances": [0.02] * points,
                       "id": k}, separators=(",", ":")) + "\n"


def path_line(points, k):
    # A wavy 2 m path, different every line so that nothing can be cached.
    # 4 decimals keep 216 points within the classic 4096-byte line; long paths
    # need 6 (their points are 0.05 mm apart), as a planner writes them.
    decimals = 4 if points <= 216 else 6
    pts = []
    for i in range(points):
        s = 2.0 * i / (points - 1)
        pts.append([round(0.2 + s * 0.5, decimals),
                    round(0.15 * math.sin(3.0 * s + 0.01 * k), decimals)])
    return json.dumps({"cmd": "follow_path", "v": 0.3, "points": pts, "id": k},
                      separators=(",", ":")) + "\n"


def wait_port(port, deadline):
    while time.monotonic() < deadline:
        try:
            socket.create_connection(("127.0.0.1", port), timeout=0.2).close()
            return True
        except OSError:
            time.sleep(0.05)
    return False


def run(binary, port, seconds, points, flood, line=path_line):
    with tempfile.TemporaryDirectory() as d:
        summary = os.path.join(d, "run.json")
        proc = subprocess.Popen([binary, "run", "--listen", f"127.0.0.1:{port}", "--no-http",
                                 "--duration", str(seconds + 2), "-q", "--summary", summary],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        sent = ok = refused = 0
        try:
            if not wait_port(port, time.monotonic() + 10):
                raise RuntimeError("diffctl run did not listen on port %d" % port)
            if flood:
                s = socket.create_connection(("127.0.0.1", port))
                f = s.makefile("rb")
                end = time.monotonic() + seconds
                k = 0
                while time.monotonic() < end:
                    s.sendall(line(points, k).encode())
                    reply = f.readline()
                    if not reply:
                        break
                    sent += 1
                    r = json.loads(reply)
                    ok += 1 if r.get("ok") else 0
                    refused += 0 if r.get("ok") else 1
                    k += 1
                s.close()
        finally:
            _, err = proc.communicate(timeout=seconds + 30)
        if proc.returncode != 0:
            raise RuntimeError("diffctl run failed: " + err.decode(errors="replace"))
        with open(summary) as fh:
            sm = json.load(fh)
    control = sm["timing"]["control"]
    ex = control["execution"]
    return {"exec_mean_us": ex.get("mean_us"), "exec_p99_us": ex.get("p99_us"), "exec_max_us": ex.get("max_us"),
            "overruns": control["overruns"], "activations": control["activations"]}, sent, ok, refused


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin/diffctl")
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--points", type=int, default=216)
    ap.add_argument("--port", type=int, default=7083)
    ap.add_argument("--command", choices=["follow_path", "set_trajectory"], default="follow_path")
    ap.add_argument("--json")
    a = ap.parse_args()
    line = path_line if a.command == "follow_path" else trajectory_line
    idle, _, _, _ = run(a.bin, a.port, a.seconds, a.points, False)
    flood, sent, ok, refused = run(a.bin, a.port, a.seconds, a.points, True, line)
    print(f"  idle : control execution mean {idle['exec_mean_us']:.1f} us, p99 {idle['exec_p99_us']} us, "
          f"max {idle['exec_max_us']} us, overruns {idle['overruns']}")
    print(f"  flood: control execution mean {flood['exec_mean_us']:.1f} us, p99 {flood['exec_p99_us']} us, "
          f"max {flood['exec_max_us']} us, overruns {flood['overruns']}  "
          f"({sent} {a.command} lines of {a.points} points in {a.seconds:g} s, {sent / a.seconds:.0f}/s; "
          f"{ok} accepted, {refused} refused)")
    target = 2.0 * idle["exec_p99_us"] + 20.0
    verdict = "met" if flood["exec_p99_us"] <= target and flood["overruns"] == 0 else "NOT met"
    print(f"  target p99 <= 2 x idle + 20 us = {target:.0f} us, 0 overruns: {verdict}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"command": a.command, "points": a.points, "seconds": a.seconds, "idle": idle, "flood": flood,
                       "lines_sent": sent, "lines_ok": ok, "lines_refused": refused}, fh, indent=1)


if __name__ == "__main__":
    sys.exit(main())
