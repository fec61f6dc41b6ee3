#include "sim/dc_motor.h"

#include <stdexcept>

#include <string>
#include "sim/require.h"

namespace diffctl {
namespace {

constexpr const char* kOwner = "DC motor: motor.";

}  // namespace

double BackEmfDamping(const MotorParams& motor) {
  // b_e = η N² k_M k_E / R_a. docs/math.md §4.
  return motor.efficiency * motor.gear_ratio * motor.gear_ratio * motor.torque_constant_NmpA *
         motor.back_emf_constant_Vspr / motor.resistance_ohm;
}

double StallTorque(const MotorParams& motor) {
  const double stall_current =
      std::min(motor.supply_voltage_V / motor.resistance_ohm, motor.current_limit_A);
  return motor.efficiency * motor.gear_ratio * motor.torque_constant_NmpA * stall_current;
}

void ValidateMotorParams(const MotorParams& motor) {
  sim_require::Positive(kOwner, motor.supply_voltage_V, "supply_voltage");
  sim_require::Positive(kOwner, motor.gear_ratio, "gear_ratio");
  sim_require::Positive(kOwner, motor.resistance_ohm, "resistance");
  sim_require::Positive(kOwner, motor.current_limit_A, "current_limit");
  sim_require::NonNegative(kOwner, motor.torque_constant_NmpA, "torque_constant");
  sim_require::NonNegative(kOwner, motor.back_emf_constant_Vspr, "back_emf_constant");
  sim_require::NonNegative(kOwner, motor.inductance_H, "inductance");
  sim_require::NonNegative(kOwner, motor.viscous_friction_Nms, "viscous_friction");
  sim_require::NonNegative(kOwner, motor.coulomb_friction_Nm, "coulomb_friction");
  sim_require::Require(
      std::isfinite(motor.efficiency) && motor.efficiency > 0.0 && motor.efficiency <= 1.0, kOwner,
      "efficiency", "in (0, 1]", motor.efficiency);
}

}  // namespace diffctl
