#include "core/polyline.h"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace diffctl {

PolylineTracker::PolylineTracker(int capacity, double window_ahead_m, double window_behind_m)
    : capacity_(capacity), ahead_m_(window_ahead_m), behind_m_(window_behind_m) {
  if (capacity < 2)
    throw std::invalid_argument("PolylineTracker: capacity must be at least 2 points");
  if (!(window_ahead_m >= 0.0) || !(window_behind_m >= 0.0) || !std::isfinite(window_ahead_m) ||
      !std::isfinite(window_behind_m)) {
    throw std::invalid_argument("PolylineTracker: windows must be finite and non-negative");
  }
  const auto n = static_cast<size_t>(capacity);
  for (auto* v : {&x_, &y_, &ux_, &uy_, &len_, &s_}) v->assign(n, 0.0);
}

bool PolylineTracker::Set(std::span<const Waypoint> points) {
  const int n = static_cast<int>(points.size());
  if (n < 2 || n > capacity_) return false;
  // Validate everything before touching the stored polyline.
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(points[i].x_m) || !std::isfinite(points[i].y_m)) return false;
    if (i > 0 && !(std::hypot(points[i].x_m - points[i - 1].x_m,
                              points[i].y_m - points[i - 1].y_m) > 1e-9)) {
      return false;
    }
  }
  s_[0] = 0.0;
  for (int i = 0; i < n; ++i) {
    x_[i] = points[i].x_m;
    y_[i] = points[i].y_m;
    if (i == 0) continue;
    const double dx = x_[i] - x_[i - 1], dy = y_[i] - y_[i - 1];
    const double len = std::hypot(dx, dy);
    len_[i - 1] = len;
    ux_[i - 1] = dx / len;
    uy_[i - 1] = dy / len;
    s_[i] = s_[i - 1] + len;
  }
  num_points_ = n;
  closed_ = n >= 3 && std::hypot(x_[n - 1] - x_[0], y_[n - 1] - y_[0]) <= 1e-9;
  Reset();
  return true;
}

void PolylineTracker::Reset() {
  segment_ = 0;
  s_closest_ = 0.0;
}

double PolylineTracker::Update(double x_m, double y_m) {
  if (num_points_ < 2 || !std::isfinite(x_m) || !std::isfinite(y_m)) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  const int segments = num_points_ - 1;
  const int last = segments - 1;
  const double total = s_[num_points_ - 1];
  // Window: segments whose [s_i, s_{i+1}] meets [s_c − behind, s_c + ahead].
  // On a closed path the window runs on past the end into the start (and
  // back before the start into the end): virtual indices j outside
  // [0, last] stand for segment j mod segments one lap later (earlier).
  // j stays within (segment_ − segments, segment_ + segments): one lap either way.
  auto seg = [&](int j) { return j < 0 ? j + segments : (j >= segments ? j - segments : j); };
  auto start_of = [&](int j) {
    return s_[seg(j)] + (j < 0 ? -total : (j >= segments ? total : 0.0));
  };
  const int j_min = closed_ ? segment_ - segments + 1 : 0;
  const int j_max = closed_ ? segment_ + segments - 1 : last;
  int lo = segment_;
  while (lo > j_min && start_of(lo) > s_closest_ - behind_m_) --lo;
  int hi = segment_;
  while (hi < j_max && start_of(hi + 1) < s_closest_ + ahead_m_) ++hi;

  // Closest point: projection τ = clamp((p − a)·u, 0, len) on each segment.
  int best = segment_;
  double best_d2 = std::numeric_limits<double>::infinity();
  double best_tau = 0.0;
  for (int j = lo; j <= hi; ++j) {
    const int i = seg(j);
    const double px = x_m - x_[i], py = y_m - y_[i];
    const double tau = std::fmin(std::fmax(px * ux_[i] + py * uy_[i], 0.0), len_[i]);
    const double ex = px - tau * ux_[i], ey = py - tau * uy_[i];
    const double d2 = ex * ex + ey * ey;
    if (d2 < best_d2) {
      best_d2 = d2;
      best = i;
      best_tau = tau;
    }
  }
  segment_ = best;
  s_closest_ = s_[best] + best_tau;

  // Sign: cross(u, p − c) > 0 to the left; at an interior vertex (every
  // vertex of a closed path) u is the bisector u_{i−1} + u_i, continuous
  // across the vertex's wedge.
  double ux = ux_[best], uy = uy_[best];
  if (best_tau <= 0.0 && (best > 0 || closed_)) {
    ux += ux_[seg(best - 1)];
    uy += uy_[seg(best - 1)];
  } else if (best_tau >= len_[best] && (best < last || closed_)) {
    ux += ux_[seg(best + 1)];
    uy += uy_[seg(best + 1)];
  }
  const double cx = x_[best] + best_tau * ux_[best], cy = y_[best] + best_tau * uy_[best];
  const double cross = ux * (y_m - cy) - uy * (x_m - cx);
  const double d = std::sqrt(best_d2);
  return cross < 0.0 ? -d : d;
}

}  // namespace diffctl
