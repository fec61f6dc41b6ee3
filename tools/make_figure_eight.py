#!/usr/bin/env python3
"""Writes a figure-eight (lemniscate of Gerono, x = a sin t, y = a sin t cos t)
as follow_path points about `spacing` apart in arc length, for scenario files.

usage: tools/make_figure_eight.py A SPACING LAPS [DECIMALS]  > points.txt

DECIMALS (default 6) rounds the coordinates; closely spaced points need more:
rounding by δ puts noise of about δ/spacing² into the spline's curvature
(1e-6 m at 2 mm: 0.25 1/m), which a precise tracker then follows.
"""
import math
import sys


def figure_eight(a, spacing, laps):
    # Dense samples, then resample at equal arc length.
    n = 200000
    pts = [(a * math.sin(2 * math.pi * i / n), a * math.sin(2 * math.pi * i / n) * math.cos(2 * math.pi * i / n))
           for i in range(n + 1)]
    s = [0.0]
    for (x0, y0), (x1, y1) in zip(pts, pts[1:]):
        s.append(s[-1] + math.hypot(x1 - x0, y1 - y0))
    length = s[-1]
    count = round(length / spacing)
    out, j = [], 0
    for k in range(count):
        target = k * length / count
        while s[j + 1] < target:
            j += 1
        f = (target - s[j]) / (s[j + 1] - s[j])
        out.append((pts[j][0] + f * (pts[j + 1][0] - pts[j][0]), pts[j][1] + f * (pts[j + 1][1] - pts[j][1])))
    lap = out
    result = []
    for _ in range(laps):
        result.extend(lap)
    result.append(lap[0])  # close the path
    return result, length


if __name__ == "__main__":
    a, spacing, laps = float(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
    decimals = int(sys.argv[4]) if len(sys.argv) > 4 else 6
    points, length = figure_eight(a, spacing, laps)
    print(f"# lemniscate of Gerono, a = {a} m, lap length {length:.4f} m, {laps} lap(s), {len(points)} points")
    print("    points: [" + ", ".join(f"[{x:.{decimals}f}, {y:.{decimals}f}]" for x, y in points) + "]")
