// Quadrature encoders on the motor shafts, as the controller reads them:
// quantised counts of the true wheel angles. docs/math.md §6.
#pragma once

#include <cstdint>

#include "core/params.h"
#include "core/types.h"

namespace diffctl {

class Encoders {
 public:
  /// CPR_w = pulses_per_rev · quadrature · gear_ratio counts per wheel turn
  /// (docs/math.md §6: 512·4·3.71 = 7598.08), kept as a double, never rounded.
  /// Throws std::invalid_argument unless pulses_per_rev > 0, quadrature is
  /// 1, 2 or 4 and gear_ratio is finite and > 0.
  Encoders(const EncoderParams& params, double gear_ratio);

  /// Counts of both wheels: n_j = floor(φ_j · CPR_w / 2π), int64. floor, not
  /// truncation, so that a wheel just behind zero reads −1 and the count is
  /// monotonic in φ through zero. A NaN angle reads 0; counts (and ±∞)
  /// saturate at ±2⁶² (a wheel turning 6e14 times).
  WheelPair<std::int64_t> Count(const WheelPair<double>& wheel_angle_rad) const;

  /// Count of one wheel angle [rad], as above.
  std::int64_t CountOne(double wheel_angle_rad) const;

  /// CPR_w [counts per wheel revolution].
  double counts_per_wheel_rev() const { return counts_per_wheel_rev_; }

 private:
  double counts_per_wheel_rev_;
  double counts_per_rad_;  // CPR_w / 2π
};

}  // namespace diffctl
