#include "sim/dc_motor.h"

#include <stdexcept>
#include <string>

namespace diffctl {
namespace {

void Require(bool ok, const char* what, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("DC motor: motor.") + what + " must be " + rule +
                                ", got " + std::to_string(value));
  }
}

void RequirePositive(double value, const char* what) {
  Require(std::isfinite(value) && value > 0.0, what, "finite and > 0", value);
}

void RequireNonNegative(double value, const char* what) {
  Require(std::isfinite(value) && value >= 0.0, what, "finite and >= 0", value);
}

}  // namespace

double BackEmfDamping(const MotorParams& motor) {
  // b_e = η N² k_M k_E / R_a. MATH.md §4.
  return motor.efficiency * motor.gear_ratio * motor.gear_ratio * motor.torque_constant_NmpA *
         motor.back_emf_constant_Vspr / motor.resistance_ohm;
}

double StallTorque(const MotorParams& motor) {
  const double stall_current =
      std::min(motor.supply_voltage_V / motor.resistance_ohm, motor.current_limit_A);
  return motor.efficiency * motor.gear_ratio * motor.torque_constant_NmpA * stall_current;
}

void ValidateMotorParams(const MotorParams& motor) {
  RequirePositive(motor.supply_voltage_V, "supply_voltage");
  RequirePositive(motor.gear_ratio, "gear_ratio");
  RequirePositive(motor.resistance_ohm, "resistance");
  RequirePositive(motor.current_limit_A, "current_limit");
  RequireNonNegative(motor.torque_constant_NmpA, "torque_constant");
  RequireNonNegative(motor.back_emf_constant_Vspr, "back_emf_constant");
  RequireNonNegative(motor.inductance_H, "inductance");
  RequireNonNegative(motor.viscous_friction_Nms, "viscous_friction");
  RequireNonNegative(motor.coulomb_friction_Nm, "coulomb_friction");
  Require(std::isfinite(motor.efficiency) && motor.efficiency > 0.0 && motor.efficiency <= 1.0,
          "efficiency", "in (0, 1]", motor.efficiency);
}

}  // namespace diffctl
