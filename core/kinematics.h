// Differential-drive kinematics and exact unicycle integration. docs/math.md §1, §2.
#pragma once

#include "core/types.h"

namespace diffctl {

/// Wheel radius R and full track width L (the chapter's b).
struct DriveGeometry {
  double wheel_radius_m = 0.025;
  double track_width_m = 0.07;
};

/// Forward kinematics: v = R(ω_R + ω_L)/2, ω = R(ω_R − ω_L)/L. docs/math.md §1.
/// `wheel_rate` is each wheel's angular speed [rad/s], forward rolling positive.
Twist2 BodyTwistFromWheels(const DriveGeometry& geometry, const WheelPair<double>& wheel_rate);

/// Inverse kinematics: ω_{R,L} = (v ± ωL/2)/R [rad/s]. docs/math.md §1.
WheelPair<double> WheelRatesFromTwist(const DriveGeometry& geometry, const Twist2& twist);

/// Exact integration of ẋ = v cos h, ẏ = v sin h, ḣ = ω over dt with (v, ω)
/// held constant: the robot moves on an arc of chord v·dt·sinc(ω dt/2) at
/// heading h + ω dt/2. Uses a Taylor series of sinc for |ω dt| < 1e-4 (the
/// small-ω branch), so straight lines are exact too.
Pose2 IntegrateUnicycle(const Pose2& pose, const Twist2& twist, double dt_s);

/// sin(u)/u with the series 1 − u²/6 + u⁴/120 near zero.
double Sinc(double u);

}  // namespace diffctl
