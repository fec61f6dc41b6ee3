// The follow_path ghost's speed limit along the path (docs/math.md §9).
//
// At speed v on a path of curvature κ(s) the ghost turns at ω = κv and
// ω̇ = κ′v² + κv̇. The profile samples the path on a grid of kSamplesPerSegment
// equal arc-length steps per spline segment and takes the pointwise limit
//   v_lim(s) = min(v, ω_max/|κ|, v_wheel,max/(1 + |κ|L/2), sqrt(α_max/|κ′|)),
// then a forward pass from v = 0 at s = 0 and a backward pass to v = 0 at
// s = length with v_{i+1}² ≤ v_i² + 2AΔs (one lap on closed paths too).
// Between samples the profile is
//   v²(s) = min(lerp of v_lim², v_i² + 2A(s − s_i), v_{i+1}² + 2A(s_{i+1} − s)),
// which is continuous, reproduces the samples, has |d(v²)/ds| ≤ 2A, and gives
// the exact trapezoid (ramps of constant acceleration A) whatever the grid.
//
// Memory for `capacity_samples` is allocated in the constructor; Build() and
// SpeedAt() never allocate.
#pragma once

#include <cmath>
#include <vector>

#include "core/spline.h"

namespace diffctl {

/// Limits of the follow_path ghost. All must be finite and > 0.
struct PathSpeedLimits {
  double v_mps = 0.0;                     // commanded cruise speed v [m/s]
  double accel_mps2 = 0.0;                // A: |v̇| ≤ A along the path [m/s²]
  double w_max_radps = 0.0;               // |ω| = |κ|v ≤ ω_max [rad/s]
  double angular_accel_max_radps2 = 0.0;  // |κ′|v² ≤ α_max [rad/s²]
  double wheel_speed_max_mps = 0.0;       // v(1 + |κ|L/2) ≤ wheel speed limit [m/s]
  double track_width_m = 0.0;             // L, full track width [m]
};

class PathSpeedProfile {
 public:
  /// Grid samples per spline segment (equal steps in arc length).
  static constexpr int kSamplesPerSegment = 8;

  /// Allocates for up to `capacity_samples` ≥ 2 grid samples (throws
  /// std::invalid_argument otherwise). A path of n segments needs
  /// kSamplesPerSegment·n + 1.
  explicit PathSpeedProfile(int capacity_samples);

  /// Builds the profile of `path` under `limits` in O(samples). Returns false
  /// (and keeps the previous profile) when the path has no fit, a limit is
  /// not finite and positive, or the grid does not fit the capacity.
  bool Build(const PathSpline& path, const PathSpeedLimits& limits);

  /// Speed v(s) [m/s] at arc length s [m] (clamped to [0, length]),
  /// interpolated as described above (linear in v² on the ramps, exact for
  /// constant acceleration). `hint` is the caller's sample cursor (start at
  /// 0): sequential access is O(1). 0 before the first Build.
  double SpeedAt(double s_m, int* hint) const;

  /// Pointwise limit v_lim(s) [m/s] before the passes, at sample i in [0, size()).
  double limit_mps(int i) const { return std::sqrt(limit2_[i]); }
  /// Profile speed [m/s] at sample i.
  double speed_mps(int i) const { return std::sqrt(v2_[i]); }
  /// Arc length [m] of sample i.
  double sample_s_m(int i) const { return s_[i]; }
  /// Number of grid samples of the current profile (0 before the first Build).
  int size() const { return num_samples_; }

  /// Path length L [m] the profile covers.
  double length_m() const { return num_samples_ > 0 ? s_[num_samples_ - 1] : 0.0; }
  /// Acceleration bound A [m/s²] of the current profile.
  double accel_mps2() const { return accel_; }
  /// The s_b [m] from which the profile is the final constant-deceleration
  /// ramp v(s) = sqrt(2A(L − s)) down to 0 at s = L (so a planner can switch to
  /// the exact closed-form stop there: it reaches L after sqrt(2(L − s_b)/A) s).
  double final_brake_start_m() const { return brake_start_; }

 private:
  int capacity_ = 0;
  int num_samples_ = 0;
  double accel_ = 0.0;
  double brake_start_ = 0.0;
  std::vector<double> s_, limit2_, v2_;              // committed profile
  std::vector<double> new_s_, new_limit2_, new_v2_;  // built here, swapped in on success
};

}  // namespace diffctl
