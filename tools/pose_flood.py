#!/usr/bin/env python3
"""The control task under a flood of pose datagrams: `diffctl run` on the
simulated robot R0 (profiles/r0.yaml, 10 ms control) with `pose_source.type: udp` on 127.0.0.1, while this tool
sends --rate datagrams a second for --seconds: a third valid fixes of the
robot where it stands (it is idle at the origin), a third malformed JSON, a
third random bytes. Prints the control task's execution time (mean, p99,
max) and overruns from the run's summary, and the pose source's counts: the
receiver decodes and drops on its own thread, the control task fuses at most
pose_source.max_rate fixes a second. Target: 0 overruns at 1000 datagrams/s.

    tools/pose_flood.py [--bin build/bin/diffctl] [--seconds 6] [--rate 1000] [--json FILE]

--json FILE writes {"rate", "seconds", "sent", "control": {"exec_mean_us",
"exec_p99_us", "exec_max_us", "overruns", "activations"}, "pose_source": the
summary's object} (tools/bench_results.py reads it). Loopback unicast only.
"""
import argparse, json, os, random, socket, subprocess, sys, tempfile, time


def free_udp_port():
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def datagram(k, rng):
    kind = k % 3
    if kind == 0:  # a valid fix of the idle robot at the origin, in our (any) clock
        t = time.monotonic()
        return json.dumps({"t": t, "x": rng.gauss(0, 0.002), "y": rng.gauss(0, 0.002),
                           "h": rng.gauss(0, 0.01), "t_sent": t}).encode()
    if kind == 1:
        return b'{"t": 1, "x": "one", "y": 0, "h": 0}'
    return bytes(rng.getrandbits(8) for _ in range(rng.randint(1, 600)))


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--bin", default="build/bin/diffctl")
    ap.add_argument("--seconds", type=float, default=6.0)
    ap.add_argument("--rate", type=float, default=1000.0)
    ap.add_argument("--json")
    a = ap.parse_args()
    port = free_udp_port()
    rng = random.Random(1)
    with tempfile.TemporaryDirectory() as d:
        summary = os.path.join(d, "run.json")
        root = os.path.realpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))
        proc = subprocess.Popen([a.bin, "run", "--config", os.path.join(root, "profiles", "r0.yaml"), "--no-http", "--no-listen", "--duration", str(a.seconds + 2),
                                 "-q", "--summary", summary, "--set", "pose_source.type=udp",
                                 "--set", f"pose_source.listen=127.0.0.1:{port}"],
                                stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        sent = 0
        try:
            time.sleep(1.0)  # the run's start (its tasks start 0.1-0.2 s after launch)
            s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
            start = time.monotonic()
            end = start + a.seconds
            while time.monotonic() < end and proc.poll() is None:
                # Paced in bursts of 10 ms: as many as are due.
                due = int((time.monotonic() - start) * a.rate)
                while sent < due:
                    s.sendto(datagram(sent, rng), ("127.0.0.1", port))
                    sent += 1
                time.sleep(0.01)
            s.close()
        finally:
            _, err = proc.communicate(timeout=a.seconds + 30)
        if proc.returncode != 0:
            print("diffctl run failed: " + err.decode(errors="replace"), file=sys.stderr)
            return 1
        with open(summary) as fh:
            sm = json.load(fh)
    control = sm["timing"]["control"]
    ex = control["execution"]
    c = {"exec_mean_us": ex.get("mean_us"), "exec_p99_us": ex.get("p99_us"), "exec_max_us": ex.get("max_us"),
         "overruns": control["overruns"], "activations": control["activations"]}
    ps = sm.get("pose_source", {})
    rej = ps.get("rejected", {})
    print(f"  {sent} datagrams in {a.seconds:g} s ({sent / a.seconds:.0f}/s) to 127.0.0.1:{port}")
    print(f"  control execution mean {c['exec_mean_us']:.1f} us, p99 {c['exec_p99_us']} us, max {c['exec_max_us']} us, "
          f"overruns {c['overruns']} of {c['activations']} cycles")
    print(f"  pose source: {ps.get('datagrams')} received, {ps.get('fixes')} fixes passed on, "
          f"rejected: " + ", ".join(f"{k} {v}" for k, v in rej.items() if v))
    print(f"  target: 0 overruns: {'met' if c['overruns'] == 0 else 'NOT met'}")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump({"rate": a.rate, "seconds": a.seconds, "sent": sent, "control": c, "pose_source": ps}, fh,
                      indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
