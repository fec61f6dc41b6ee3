#include "core/pose_error.h"

#include <cmath>

namespace diffctl {

PoseError ComputePoseError(const Pose2& robot, const Pose2& reference) {
  const double dx = reference.x - robot.x;
  const double dy = reference.y - robot.y;
  const double c = std::cos(robot.h);
  const double s = std::sin(robot.h);
  return {c * dx + s * dy, -s * dx + c * dy, WrapAngle(reference.h - robot.h)};
}

double TrackingLyapunov(const PoseError& e, double ky) {
  return 0.5 * (e.x * e.x + e.y * e.y) + (1.0 - std::cos(e.h)) / ky;
}

}  // namespace diffctl
