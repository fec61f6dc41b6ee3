#include "sim/encoders.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace diffctl {

Encoders::Encoders(const EncoderParams& params, double gear_ratio) {
  if (params.pulses_per_rev <= 0) {
    throw std::invalid_argument("Encoders: encoder.pulses_per_rev must be > 0, got " +
                                std::to_string(params.pulses_per_rev));
  }
  if (params.quadrature != 1 && params.quadrature != 2 && params.quadrature != 4) {
    throw std::invalid_argument("Encoders: encoder.quadrature must be 1, 2 or 4, got " +
                                std::to_string(params.quadrature));
  }
  if (!(std::isfinite(gear_ratio) && gear_ratio > 0.0)) {
    throw std::invalid_argument("Encoders: motor.gear_ratio must be finite and > 0, got " +
                                std::to_string(gear_ratio));
  }
  // docs/math.md §6: CPR_w = pulses · quadrature · N, a double (7598.08 for the rac robot).
  counts_per_wheel_rev_ = static_cast<double>(params.pulses_per_rev) *
                          static_cast<double>(params.quadrature) * gear_ratio;
  counts_per_rad_ = counts_per_wheel_rev_ / kTwoPi;
}

std::int64_t Encoders::CountOne(double wheel_angle_rad) const {
  constexpr double kMaxCount = 4611686018427387904.0;  // 2⁶², exactly representable
  const double n = std::floor(wheel_angle_rad * counts_per_rad_);
  if (std::isnan(n)) return 0;
  if (n >= kMaxCount) return static_cast<std::int64_t>(kMaxCount);
  if (n <= -kMaxCount) return -static_cast<std::int64_t>(kMaxCount);
  return static_cast<std::int64_t>(n);
}

WheelPair<std::int64_t> Encoders::Count(const WheelPair<double>& wheel_angle_rad) const {
  return {CountOne(wheel_angle_rad.left), CountOne(wheel_angle_rad.right)};
}

}  // namespace diffctl
