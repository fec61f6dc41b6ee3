// Encoder processing and odometry (docs/math.md §6): the chapter's "torque
// interpreter" (wheel speeds) and "displacement reader" (wheel distances,
// Δd, Δh), with the corrected signs (errata 18–22), over the measured
// elapsed time between two readings, not the nominal period.
#pragma once

#include <cstdint>

#include "core/kinematics.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {

/// Counts per wheel turn: CPR_w = pulses_per_rev · quadrature · N (docs/math.md §6;
/// 512 · 4 · 3.71 = 7598.08 for the chapter's robot). A double, never rounded.
double CountsPerWheelRev(const EncoderParams& encoder, double gear_ratio);

/// What `Drive::Read` returns: accumulated counts of both wheels and when.
struct EncoderReading {
  WheelPair<std::int64_t> counts;
  double t_s = 0.0;
};

/// The wheels' motion between two readings.
struct WheelMotion {
  double dt_s = 0.0;             // measured elapsed time T
  WheelPair<double> angle_rad;   // Δφ_j = 2πΔn_j / CPR_w
  WheelPair<double> rate_radps;  // ω_wj = Δφ_j / T (0 when T = 0)
  WheelPair<double> rpm;         // 60 Δn_j / (CPR_w T)
  WheelPair<double> distance_m;  // d_j = R Δφ_j (nominal R)
  double dd_m = 0.0;             // Δd = (d_L + d_R)/2
  double dh_rad = 0.0;           // Δh = (d_R − d_L)/L
  Twist2 twist;                  // measured (v, ω) = (Δd/T, Δh/T)
};

class DisplacementReader {
 public:
  DisplacementReader(const DriveGeometry& geometry, double counts_per_wheel_rev);

  /// Takes `reading` as the reference for the next Update.
  void Reset(const EncoderReading& reading);
  /// The motion since the previous reading (docs/math.md §6). Counts are
  /// differenced in int64, so wrap-free for any realistic run.
  WheelMotion Update(const EncoderReading& reading);

 private:
  DriveGeometry geometry_;
  double counts_per_rev_;
  EncoderReading last_;
};

/// Midpoint odometry (docs/math.md §6, eq. 28): x += Δd cos(h + Δh/2),
/// y += Δd sin(h + Δh/2), h = wrap(h + Δh).
Pose2 IntegrateOdometry(const Pose2& pose, double dd_m, double dh_rad);

}  // namespace diffctl
