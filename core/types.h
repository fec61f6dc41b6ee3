// Value types shared by every layer: poses, twists, wheel pairs, angle wrap.
// SI units throughout (docs/architecture.md §6); frames follow REP-103 (x forward, y left,
// heading counter-clockwise from the world x axis).
#pragma once

#include <cmath>
#include <numbers>

namespace diffctl {

inline constexpr double kPi = std::numbers::pi;
inline constexpr double kTwoPi = 2.0 * std::numbers::pi;

/// Wraps an angle to [-π, π): wrap(a) = a − 2π·floor((a + π)/2π). docs/math.md §1.
/// A non-finite input stays non-finite (callers detect it).
inline double WrapAngle(double a_rad) {
  // Beyond ~1e15 rad the product kTwoPi·floor(…) loses the fraction (an
  // angle of 1.26e17 came out as −16): the exact remainder there.
  if (std::abs(a_rad) > 1e15) a_rad = std::remainder(a_rad, kTwoPi);
  double r = a_rad - kTwoPi * std::floor((a_rad + kPi) / kTwoPi);
  // Rounding can land one ulp outside near ±π (e.g. a = π − 1 ulp gives −π − 1 ulp).
  if (r < -kPi) r += kTwoPi;
  if (r >= kPi) r -= kTwoPi;
  return r;
}

/// Pose of the axle midpoint in the world frame.
struct Pose2 {
  double x = 0.0;  // [m]
  double y = 0.0;  // [m]
  double h = 0.0;  // [rad], heading, wrapped to [-π, π)
};

/// Body velocity of a unicycle.
struct Twist2 {
  double v = 0.0;  // [m/s] forward speed
  double w = 0.0;  // [rad/s] turn rate, CCW positive
};

/// One value per driven wheel. 1 = left, 2 = right in the chapter's indices.
template <typename T>
struct WheelPair {
  T left{};
  T right{};
};

/// Pose error in the robot frame (Kanayama transform, docs/math.md §2).
struct PoseError {
  double x = 0.0;  // [m] along the robot's heading
  double y = 0.0;  // [m] to the robot's left
  double h = 0.0;  // [rad] wrap(h_ref − h)
};

inline bool IsFinite(const Pose2& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.h);
}
inline bool IsFinite(const Twist2& t) { return std::isfinite(t.v) && std::isfinite(t.w); }

}  // namespace diffctl
