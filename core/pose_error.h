// Pose error in the robot frame (Kanayama transform) and the Lyapunov function
// of the tracking law. docs/math.md §2.
#pragma once

#include "core/types.h"

namespace diffctl {

/// x_e = cΔx + sΔy, y_e = −sΔx + cΔy, h_e = wrap(h_r − h), with Δ = reference −
/// robot and c, s = cos h, sin h of the robot. docs/math.md §2.
PoseError ComputePoseError(const Pose2& robot, const Pose2& reference);

/// V = ½(x_e² + y_e²) + (1 − cos h_e)/K_y, the Lyapunov function of the law
/// (docs/math.md §2, eq. 10 corrected by errata 5). `ky` in [1/m²], > 0.
double TrackingLyapunov(const PoseError& e, double ky);

}  // namespace diffctl
