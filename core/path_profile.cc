#include "core/path_profile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <utility>

namespace diffctl {
namespace {

bool PositiveFinite(double x) { return std::isfinite(x) && x > 0.0; }

}  // namespace

PathSpeedProfile::PathSpeedProfile(int capacity_samples) : capacity_(capacity_samples) {
  if (capacity_samples < 2) {
    throw std::invalid_argument("PathSpeedProfile: capacity must be at least 2 samples");
  }
  const auto n = static_cast<size_t>(capacity_samples);
  for (auto* v : {&s_, &limit2_, &v2_, &new_s_, &new_limit2_, &new_v2_}) v->assign(n, 0.0);
}

bool PathSpeedProfile::Build(const PathSpline& path, const PathSpeedLimits& limits) {
  const int segments = path.segment_count();
  if (segments < 1) return false;
  if (!PositiveFinite(limits.v_mps) || !PositiveFinite(limits.accel_mps2) ||
      !PositiveFinite(limits.w_max_radps) || !PositiveFinite(limits.angular_accel_max_radps2) ||
      !PositiveFinite(limits.wheel_speed_max_mps) || !PositiveFinite(limits.track_width_m)) {
    return false;
  }
  const long long needed = static_cast<long long>(kSamplesPerSegment) * segments + 1;
  if (needed > capacity_) return false;
  const int n = static_cast<int>(needed);
  const double a = limits.accel_mps2;
  const double half_track = 0.5 * limits.track_width_m;

  // Pointwise limit v_lim² = min(v, ω_max/|κ|, v_w/(1 + |κ|L/2), sqrt(α/|κ′|))² (docs/math.md §9).
  const auto limit2 = [&](double kappa, double dkappa) {
    double v2 = limits.v_mps * limits.v_mps;
    if (kappa > 0.0) v2 = std::min(v2, std::pow(limits.w_max_radps / kappa, 2));  // |κ|v ≤ ω_max
    v2 = std::min(v2, std::pow(limits.wheel_speed_max_mps / (1.0 + kappa * half_track), 2));
    if (dkappa > 0.0) v2 = std::min(v2, limits.angular_accel_max_radps2 / dkappa);  // |κ′|v² ≤ α
    return v2;
  };
  int hint = 0;
  for (int i = 0; i < segments; ++i) {
    const double s0 = path.knot_arc_length_m(i);
    const double ds = (path.knot_arc_length_m(i + 1) - s0) / kSamplesPerSegment;
    for (int k = 0; k < kSamplesPerSegment; ++k) {
      const int j = i * kSamplesPerSegment + k;
      new_s_[j] = s0 + ds * k;
      const PathSpline::Sample p = path.Evaluate(new_s_[j], &hint);
      double dkappa = std::abs(p.dcurvature_ds_1pm2);
      // κ′ of a cubic spline jumps at the knots: respect both sides there.
      // A closed path's start is also the end of its last segment.
      if (k == 0 && (i > 0 || path.closed())) {
        const int left = i > 0 ? i - 1 : segments - 1;
        const double s_left = i > 0 ? s0 : path.length_m();
        dkappa =
            std::max(dkappa, std::abs(path.EvaluateOnSegment(left, s_left).dcurvature_ds_1pm2));
      }
      new_limit2_[j] = limit2(std::abs(p.curvature_1pm), dkappa);
    }
  }
  // Last sample: the end of the path (for a closed path the start again, one lap).
  new_s_[n - 1] = path.length_m();
  const PathSpline::Sample end = path.EvaluateOnSegment(segments - 1, path.length_m());
  new_limit2_[n - 1] = path.closed()
                           ? new_limit2_[0]
                           : limit2(std::abs(end.curvature_1pm), std::abs(end.dcurvature_ds_1pm2));

  // Forward pass from rest: v_{i+1}² = min(v_lim,i+1², v_i² + 2AΔs).
  new_v2_[0] = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    new_v2_[i + 1] =
        std::min(new_limit2_[i + 1], new_v2_[i] + 2.0 * a * (new_s_[i + 1] - new_s_[i]));
  }
  // Backward pass to rest: v_i² = min(v_i², v_{i+1}² + 2AΔs). Samples from
  // `ramp_first` on are all bound by it: the final braking ramp.
  new_v2_[n - 1] = 0.0;
  int ramp_first = n - 1;
  bool on_ramp = true;
  for (int i = n - 2; i >= 0; --i) {
    const double bound = new_v2_[i + 1] + 2.0 * a * (new_s_[i + 1] - new_s_[i]);
    if (new_v2_[i] >= bound) {
      new_v2_[i] = bound;
      if (on_ramp) ramp_first = i;
    } else {
      on_ramp = false;
    }
  }
  // Brake start inside [s_j, s_{j+1}], j = ramp_first − 1 (v_0 = 0 is never on
  // the ramp since L > 0): where the ramp B(s) = v_{j+1}² + 2A(s_{j+1} − s)
  // falls below both F(s) = v_j² + 2A(s − s_j) and the v_lim² line.
  double brake_start = 0.0;
  if (ramp_first > 0) {
    const int j = ramp_first - 1;
    const double sj = new_s_[j], sj1 = new_s_[j + 1];
    const double dsj = sj1 - sj;
    const double s_f = (new_v2_[j + 1] + 2.0 * a * sj1 - new_v2_[j] + 2.0 * a * sj) / (4.0 * a);
    double s_l = -std::numeric_limits<double>::infinity();
    const double slope = dsj > 0.0 ? (new_limit2_[j + 1] - new_limit2_[j]) / dsj : 0.0;
    if (slope + 2.0 * a > 0.0) {
      s_l = sj + (new_v2_[j + 1] + 2.0 * a * dsj - new_limit2_[j]) / (slope + 2.0 * a);
    }
    brake_start = std::clamp(std::max(s_f, s_l), sj, sj1);
  }

  std::swap(s_, new_s_);
  std::swap(limit2_, new_limit2_);
  std::swap(v2_, new_v2_);
  num_samples_ = n;
  accel_ = a;
  brake_start_ = brake_start;
  return true;
}

double PathSpeedProfile::SpeedAt(double s_m, int* hint) const {
  if (num_samples_ < 2) return 0.0;
  const double s = std::isfinite(s_m) ? std::clamp(s_m, 0.0, s_[num_samples_ - 1]) : 0.0;
  const int i = LocateInterval(s_.data(), num_samples_, s, hint != nullptr ? *hint : 0);
  if (hint != nullptr) *hint = i;
  const double s0 = s_[i], s1 = s_[i + 1];
  const double ds = s1 - s0;
  // v² = min(v_lim² line, forward ramp from sample i, backward ramp from sample i+1).
  const double lim2 =
      ds > 0.0 ? limit2_[i] + (limit2_[i + 1] - limit2_[i]) * (s - s0) / ds : limit2_[i];
  const double fwd2 = v2_[i] + 2.0 * accel_ * (s - s0);
  const double bwd2 = v2_[i + 1] + 2.0 * accel_ * (s1 - s);
  return std::sqrt(std::max(0.0, std::min({lim2, fwd2, bwd2})));
}

}  // namespace diffctl
