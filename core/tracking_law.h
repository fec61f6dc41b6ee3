// The kinematic tracking law (Kanayama, Lyapunov-based) with its output
// clamps and wheel-speed saturation. MATH.md §2 (eq. 14, sign fixed) and §9.
//
// Y. Kanayama, Y. Kimura, F. Miyazaki, T. Noguchi, "A stable tracking control
// method for an autonomous mobile robot", ICRA 1990.
#pragma once

#include "core/kinematics.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {

struct TrackingGains {
  double kx = 1.0;   // K_x [1/s]
  double ky = 36.0;  // K_y [1/m²]
  double kh = 2.4;   // K_h [1/s] (chapter form) or K_θ [1/m] (kanayama form)
};

/// The law before any clamp (MATH.md §2):
///   v_c = v_r cos h_e + K_x x_e
///   chapter:  ω_c = ω_r + K_y v_r y_e + K_h sin h_e
///   kanayama: ω_c = ω_r + v_r (K_y y_e + K_θ sin h_e)
/// kPurePursuit is not a form of this law; it is treated as kChapter here.
Twist2 TrackingLaw(TrackingLawForm form, const TrackingGains& gains, const PoseError& e,
                   const Twist2& reference);

/// What the clamps did to a command.
struct LimitedTwist {
  Twist2 twist;
  bool clamped = false;          // |v| or |ω| was cut to v_max / ω_max
  bool wheel_saturated = false;  // a wheel would have exceeded wheel_speed_max
};

/// Clamps |v| ≤ v_max and |ω| ≤ ω_max, then keeps each wheel within
/// wheel_speed_max (MATH.md §9):
///   keep_turn_rate: ω ← sat(ω, ±2Rω_w,max/L), then v ← sat(v, ±(Rω_w,max − |ω|L/2));
///   keep_curvature: v and ω scaled by one factor so that ω/v is unchanged and
///                   every limit holds.
LimitedTwist LimitTwist(const LimitsParams& limits, const DriveGeometry& geometry,
                        const Twist2& command);

}  // namespace diffctl
