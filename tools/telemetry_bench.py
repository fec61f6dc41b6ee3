#!/usr/bin/env python3
"""Telemetry cost and latency against its targets: diffctl run with the page's
server on a loopback port and N WebSocket clients reading frames for S
seconds. Prints the server thread's CPU (% of one core, from
/proc/PID/task/TID/stat, the thread named diffctl-server), the frames each
client got, and the frame latency: a client's CLOCK_MONOTONIC at arrival
minus the frame's published_ns (when the control task published the
snapshot). Targets: <= 2 % of a core at 30 Hz with 3 clients; <= 50 ms.

    tools/telemetry_bench.py [--bin build/bin/diffctl] [--clients 3] [--seconds 20] [--json FILE]

--json FILE also writes the figures as JSON (tools/bench_results.py reads it):
{"clients", "seconds", "rate_hz", "frames_per_client": [...], "server_cpu_pct",
"frame_latency_ms": {"min", "median", "p99", "max"}}, null where not measured.
"""
import argparse, base64, json, os, re, socket, subprocess, sys, threading, time


def ws_connect(port):
    s = socket.create_connection(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall((f"GET /ws HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
               f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n").encode())
    data = b""
    while b"\r\n\r\n" not in data:
        data += s.recv(4096)
    head, rest = data.split(b"\r\n\r\n", 1)
    if b" 101 " not in head.split(b"\r\n")[0]:
        raise RuntimeError("no WebSocket: " + head.decode(errors="replace"))
    return s, rest


def reader(port, seconds, out):
    s, buf = ws_connect(port)
    s.settimeout(2.0)
    frames, lat = 0, []
    end = time.monotonic() + seconds

    def need(n):
        nonlocal buf
        while len(buf) < n:
            chunk = s.recv(65536)
            if not chunk:
                raise EOFError
            buf += chunk

    while time.monotonic() < end:
        need(2)
        n, off = buf[1] & 127, 2
        if n == 126:
            need(4); n, off = int.from_bytes(buf[2:4], "big"), 4
        elif n == 127:
            need(10); n, off = int.from_bytes(buf[2:10], "big"), 10
        need(off + n)
        payload, buf = buf[off:off + n], buf[off + n:]
        now = time.monotonic_ns()
        if not payload.startswith(b'{"type":"frame"'):
            continue
        frames += 1
        m = re.search(rb'"published_ns":(\d+)', payload)
        if m:
            lat.append((now - int(m.group(1))) / 1e6)
    s.close()
    out.append((frames, lat))


def thread_cpu_s(pid, name):
    for tid in os.listdir(f"/proc/{pid}/task"):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm") as f:
                if f.read().strip() != name:
                    continue
            with open(f"/proc/{pid}/task/{tid}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")
        except OSError:
            pass
    return None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", default="build/bin/diffctl")
    ap.add_argument("--clients", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0)
    ap.add_argument("--rate", type=float, default=30.0)
    ap.add_argument("--json", metavar="FILE", help="also write the figures to FILE as JSON")
    a = ap.parse_args()
    proc = subprocess.Popen([a.bin, "run", "--no-listen", "--http", "127.0.0.1:0", "--telemetry-rate",
                             str(a.rate), "--duration", str(a.seconds + 10), "-q"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    port = None
    for line in proc.stderr:
        m = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        if m:
            port = int(m.group(1))
            break
    if port is None:
        sys.exit("telemetry_bench: diffctl run did not start")
    time.sleep(1.0)
    cpu0, t0 = thread_cpu_s(proc.pid, "diffctl-server"), time.monotonic()
    results = []
    threads = [threading.Thread(target=reader, args=(port, a.seconds, results)) for _ in range(a.clients)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    cpu1, t1 = thread_cpu_s(proc.pid, "diffctl-server"), time.monotonic()
    proc.terminate()
    proc.wait()
    lat = sorted(x for _, l in results for x in l)
    frames = [f for f, _ in results]
    pct = lambda p: lat[min(len(lat) - 1, int(p * len(lat)))] if lat else float("nan")
    cpu = 100.0 * (cpu1 - cpu0) / (t1 - t0) if cpu0 is not None and cpu1 is not None else float("nan")
    if a.json:
        finite = lambda x: x if x == x else None  # NaN -> null
        with open(a.json, "w") as f:
            json.dump({"clients": a.clients, "seconds": a.seconds, "rate_hz": a.rate,
                       "frames_per_client": frames, "server_cpu_pct": finite(cpu),
                       "frame_latency_ms": {"min": lat[0] if lat else None, "median": finite(pct(0.5)),
                                            "p99": finite(pct(0.99)), "max": lat[-1] if lat else None}},
                      f, indent=2)
            f.write("\n")
    print(f"  {a.clients} clients x {a.seconds:g} s at {a.rate:g} Hz: frames per client {frames} "
          f"(one per control cycle, at most {int(a.rate * a.seconds)})")
    print(f"  server thread CPU: {cpu:.2f} % of one core (target <= 2 %; 10 ms tick resolution)")
    print(f"  frame latency, control task's publication to client [ms]: min {lat[0]:.1f} "
          f"median {pct(0.5):.1f} p99 {pct(0.99):.1f} max {lat[-1]:.1f} (target <= 50 ms)")


if __name__ == "__main__":
    main()
