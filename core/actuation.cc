#include "core/actuation.h"

#include <algorithm>
#include <cmath>

namespace diffctl {

WheelPair<double> WheelTorquesFromForceMoment(double F_N, double M_Nm,
                                              const DriveGeometry& geometry) {
  const double R = geometry.wheel_radius_m;
  const double L = geometry.track_width_m;
  // docs/math.md §4 eq. 17 inverted.
  const double common = R * F_N / 2.0;
  const double differential = R * M_Nm / L;
  return {.left = common - differential, .right = common + differential};
}

ForceMoment ForceMomentFromWheelTorques(const WheelPair<double>& torque_Nm,
                                        const DriveGeometry& geometry) {
  const double R = geometry.wheel_radius_m;
  const double L = geometry.track_width_m;
  // docs/math.md §4 reduced form: F = (τ_L+τ_R)/R, M = L(τ_R−τ_L)/(2R).
  return {.force_N = (torque_Nm.left + torque_Nm.right) / R,
          .moment_Nm = L * (torque_Nm.right - torque_Nm.left) / (2.0 * R)};
}

double DutyPerAmp(const MotorParams& motor) { return 100.0 / motor.current_limit_A; }

double DutyPerWheelTorque(const MotorParams& motor) {
  // τ_m = τ_w/(Nη); I = k_i τ_m; DtC = k_ap I.
  return DutyPerAmp(motor) * motor.current_constant_ApNm / (motor.gear_ratio * motor.efficiency);
}

double WheelTorqueAtFullDuty(const MotorParams& motor) { return 100.0 / DutyPerWheelTorque(motor); }

DutyCommand DutiesFromWheelTorques(const WheelPair<double>& torque_Nm, const MotorParams& motor) {
  DutyCommand out;
  const double gain = DutyPerWheelTorque(motor);
  const double left = gain * torque_Nm.left;
  const double right = gain * torque_Nm.right;
  // Bad numbers are not fatal: zero the actuators and flag the fault.
  if (!std::isfinite(left) || !std::isfinite(right)) {
    out.duty_pct = {0.0, 0.0};
    out.scale = 0.0;
    out.saturated = true;
    out.fault = true;
    return out;
  }
  // Proportional clamp: one factor for both wheels keeps F:M.
  const double peak = std::max(std::abs(left), std::abs(right));
  if (peak > 100.0) {
    out.scale = 100.0 / peak;
    out.saturated = true;
  }
  out.duty_pct = {.left = left * out.scale, .right = right * out.scale};
  // The wheel that set the peak lands on ±100 exactly (no rounding past it).
  if (out.saturated) {
    if (std::abs(left) >= std::abs(right)) {
      out.duty_pct.left = std::copysign(100.0, left);
    } else {
      out.duty_pct.right = std::copysign(100.0, right);
    }
  }
  return out;
}

}  // namespace diffctl
