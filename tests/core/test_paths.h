// Point lists for tests of paths (spline, speed profile, polyline, planner).
#pragma once

#include <cmath>
#include <random>
#include <vector>

#include "core/commands.h"
#include "core/types.h"

namespace diffctl::test {

/// A waypoint with only a position.
inline Waypoint P(double x, double y) {
  Waypoint w;
  w.x_m = x;
  w.y_m = y;
  return w;
}

/// n points on the circle of radius r about (cx, cy), CCW from the angle
/// `start_rad`; `close` repeats the first point at the end (a closed path).
inline std::vector<Waypoint> Circle(int n, double r, bool close, double cx = 0.0, double cy = 0.0,
                                    double start_rad = 0.0) {
  std::vector<Waypoint> pts;
  for (int i = 0; i < n; ++i) {
    const double a = start_rad + kTwoPi * i / n;
    pts.push_back(P(cx + r * std::cos(a), cy + r * std::sin(a)));
  }
  if (close) pts.push_back(pts.front());
  return pts;
}

/// The closed circle through the origin, heading +x there (centre (0, r)):
/// where a robot at the identity pose can start following it at once.
inline std::vector<Waypoint> CircleFromOrigin(int n, double r) {
  std::vector<Waypoint> pts = Circle(n, r, /*close=*/true, 0.0, r, -kPi / 2);
  pts.front() = pts.back() = P(0.0, 0.0);  // exactly at the origin
  return pts;
}

/// Seeded random open path from the origin: n points, steps of 0.05–0.3 m,
/// turns of up to ±1 rad between steps.
inline std::vector<Waypoint> RandomPath(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> step(0.05, 0.3), turn(-1.0, 1.0);
  std::vector<Waypoint> pts{P(0.0, 0.0)};
  double h = 0.0;
  for (int i = 1; i < n; ++i) {
    h += turn(rng);
    const double d = step(rng);
    pts.push_back(P(pts.back().x_m + d * std::cos(h), pts.back().y_m + d * std::sin(h)));
  }
  return pts;
}

}  // namespace diffctl::test
