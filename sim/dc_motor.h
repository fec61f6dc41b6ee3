// DC motor + gearbox + H-bridge of one wheel, docs/math.md §4 "Motor model".
// Pure functions of MotorParams (no state, no allocation); the dynamic plant
// (sim/dynamic_plant.h) calls them four times per wheel and RK4 step, so the
// hot ones are inline here.
//
//   V   = (DtC/100)·V_s, DtC clamped to [−100, 100]              (H-bridge)
//   L_a di/dt = V − R_a i − k_E N ω_w                             (armature)
//     L_a = 0: i = (V − k_E N ω_w)/R_a, algebraically
//   |i| ≤ I_max, the driver's current limit (the current is clipped)
//   τ_w = η N k_M i − b_w ω_w − τ_c tanh(ω_w/ω_ε)                (wheel torque)
//
// ω_w is the wheel's angular rate [rad/s] (forward rolling positive); the
// motor shaft turns N times faster. ω_ε = kCoulombSmoothingRadps smooths the
// Coulomb friction's sign change so that the ODE stays Lipschitz; its slope
// τ_c/ω_ε at rest is a stiffness: explicit RK4 at step dt stays stable while
// dt·τ_c/(ω_ε·J_wheel,eff) < 2.7, where J_wheel,eff ≈ m_e R²/2 is the inertia
// one wheel sees (≈ 1.9e−4 kg·m² for the rac robot: τ_c up to ≈ 5e−3 N·m at
// 1 kHz). The defaults have τ_c = 0.
#pragma once

#include <algorithm>
#include <cmath>

#include "core/params.h"

namespace diffctl {

/// ω_ε of the Coulomb term τ_c tanh(ω_w/ω_ε) [rad/s]: 0.01 rad/s is 0.6 °/s at
/// the wheel, well under an encoder edge per control period, so the friction
/// is fully developed at any speed the controller can tell from zero.
inline constexpr double kCoulombSmoothingRadps = 0.01;

/// A current after the driver's limit, and whether the limit cut it.
struct MotorCurrent {
  double current_A = 0.0;  // [A] after the clip, |i| ≤ current_limit_A
  bool limited = false;    // the unclipped value exceeded the limit
};

/// Duty clamped to [−100, 100] %; NaN becomes 0 (make safe). docs/math.md §1, §4.
inline double ClampDuty(double duty_percent) {
  if (!(duty_percent == duty_percent)) return 0.0;  // NaN
  return std::clamp(duty_percent, -100.0, 100.0);
}

/// H-bridge output V = (DtC/100)·V_s [V], DtC clamped first. docs/math.md §4.
inline double DutyToVoltage(double duty_percent, const MotorParams& motor) {
  return 0.01 * ClampDuty(duty_percent) * motor.supply_voltage_V;
}

/// Back-EMF at the wheel rate: k_E N ω_w [V].
inline double BackEmf(double wheel_rate_radps, const MotorParams& motor) {
  return motor.back_emf_constant_Vspr * motor.gear_ratio * wheel_rate_radps;
}

/// Clips a current to ±current_limit_A (the driver's limit).
inline MotorCurrent LimitCurrent(double current_A, const MotorParams& motor) {
  const double limit = motor.current_limit_A;
  if (current_A > limit) return {limit, true};
  if (current_A < -limit) return {-limit, true};
  return {current_A, false};
}

/// The L_a = 0 current: i = clip((V − k_E N ω_w)/R_a, ±I_max) [A]. docs/math.md §4.
inline MotorCurrent QuasiStaticCurrent(double voltage_V, double wheel_rate_radps,
                                       const MotorParams& motor) {
  return LimitCurrent((voltage_V - BackEmf(wheel_rate_radps, motor)) / motor.resistance_ohm, motor);
}

/// di/dt = (V − R_a i − k_E N ω_w)/L_a [A/s] for L_a > 0, with the driver's
/// limit as a saturation: at |i| ≥ I_max the derivative is zeroed when it
/// points further out (the driver then holds the current at the limit).
/// `*limited` is set when that happens. Undefined for L_a = 0.
inline double CurrentDerivative(double voltage_V, double current_A, double wheel_rate_radps,
                                const MotorParams& motor, bool* limited) {
  const double di =
      (voltage_V - motor.resistance_ohm * current_A - BackEmf(wheel_rate_radps, motor)) /
      motor.inductance_H;
  const double limit = motor.current_limit_A;
  if ((current_A >= limit && di > 0.0) || (current_A <= -limit && di < 0.0)) {
    *limited = true;
    return 0.0;
  }
  return di;
}

/// Wheel torque τ_w = η N k_M i − b_w ω_w − τ_c tanh(ω_w/ω_ε) [N·m]. docs/math.md §4.
/// The tanh is skipped when τ_c = 0 (the defaults).
inline double WheelTorque(double current_A, double wheel_rate_radps, const MotorParams& motor) {
  double tau = motor.efficiency * motor.gear_ratio * motor.torque_constant_NmpA * current_A -
               motor.viscous_friction_Nms * wheel_rate_radps;
  if (motor.coulomb_friction_Nm != 0.0) {
    tau -= motor.coulomb_friction_Nm * std::tanh(wheel_rate_radps / kCoulombSmoothingRadps);
  }
  return tau;
}

/// Back-EMF damping at the wheel b_e = η N² k_M k_E / R_a [N·m·s] (L_a = 0,
/// below the current limit: τ_w = η N k_M V/R_a − b_e ω_w). docs/math.md §4:
/// 1.93e−6 N·m·s for the defaults.
double BackEmfDamping(const MotorParams& motor);

/// Stall torque at full duty below the limit, η N k_M min(V_s/R_a, I_max) [N·m]
/// (3.047e−3 N·m for the defaults, docs/math.md §4).
double StallTorque(const MotorParams& motor);

/// Throws std::invalid_argument naming the field unless V_s, N, R_a and
/// current_limit_A are finite and > 0, k_M, k_E, L_a, b_w, τ_c are finite and
/// ≥ 0 and η is in (0, 1].
void ValidateMotorParams(const MotorParams& motor);

}  // namespace diffctl
