// The kinematic tracking law (Kanayama, Lyapunov-based) with its output
// clamps and wheel-speed saturation. docs/math.md §2 (eq. 14, sign fixed) and §9.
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
  // pure_pursuit: the lookahead L = lookahead_m + lookahead_time_s·|v_r|.
  double lookahead_m = 0.05;
  double lookahead_time_s = 0.5;
};

/// The law before any clamp (docs/math.md §2):
///   v_c = v_r cos h_e + K_x x_e
///   chapter:  ω_c = ω_r + K_y v_r y_e + K_h sin h_e
///   kanayama: ω_c = ω_r + v_r (K_y y_e + K_θ sin h_e)
///   pure_pursuit (a baseline for comparison, R. C. Coulter, "Implementation
///   of the pure pursuit path tracking algorithm", CMU-RI-TR-92-01): the goal
///   is the point a lookahead L = L_0 + T_L |v_r| ahead of the reference
///   along its arc (curvature ω_r/v_r), seen from the robot (g_x, g_y); the
///   robot steers on the circle through it, ω_c = v_c · 2 g_y / (g_x² + g_y²),
///   with the same v_c. While the reference turns in place (v_r = 0) there is
///   no path to pursue: ω_c = ω_r + K_h sin h_e.
Twist2 TrackingLaw(TrackingLawForm form, const TrackingGains& gains, const PoseError& e,
                   const Twist2& reference);

/// What the clamps did to a command.
struct LimitedTwist {
  Twist2 twist;
  bool clamped = false;          // |v| or |ω| was cut to v_max / ω_max
  bool wheel_saturated = false;  // a wheel would have exceeded wheel_speed_max
};

/// Clamps |v| ≤ v_max and |ω| ≤ ω_max, then keeps each wheel within
/// wheel_speed_max (docs/math.md §9):
///   keep_turn_rate: ω ← sat(ω, ±2Rω_w,max/L), then v ← sat(v, ±(Rω_w,max − |ω|L/2));
///   keep_curvature: v and ω scaled by one factor so that ω/v is unchanged and
///                   every limit holds.
LimitedTwist LimitTwist(const LimitsParams& limits, const DriveGeometry& geometry,
                        const Twist2& command);

}  // namespace diffctl
