#include "core/kinematics.h"

#include <cmath>

namespace diffctl {

Twist2 BodyTwistFromWheels(const DriveGeometry& g, const WheelPair<double>& wheel_rate) {
  return {g.wheel_radius_m * (wheel_rate.right + wheel_rate.left) / 2.0,
          g.wheel_radius_m * (wheel_rate.right - wheel_rate.left) / g.track_width_m};
}

WheelPair<double> WheelRatesFromTwist(const DriveGeometry& g, const Twist2& t) {
  const double half_track_w = t.w * g.track_width_m / 2.0;  // [m/s] wheel speed from the turn
  return {(t.v - half_track_w) / g.wheel_radius_m, (t.v + half_track_w) / g.wheel_radius_m};
}

double Sinc(double u) {
  if (std::abs(u) < 1e-4) {
    const double u2 = u * u;
    return 1.0 - u2 / 6.0 + u2 * u2 / 120.0;
  }
  return std::sin(u) / u;
}

Pose2 IntegrateUnicycle(const Pose2& p, const Twist2& t, double dt_s) {
  const double half_turn = 0.5 * t.w * dt_s;          // [rad]
  const double chord = t.v * dt_s * Sinc(half_turn);  // [m]
  const double mid_heading = p.h + half_turn;
  return {p.x + chord * std::cos(mid_heading), p.y + chord * std::sin(mid_heading),
          WrapAngle(p.h + 2.0 * half_turn)};
}

}  // namespace diffctl
