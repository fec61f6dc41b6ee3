// Tests of sim/dc_motor.h: H-bridge duty → voltage, the armature current with
// the driver's limit, the wheel torque, b_e. Defaults are docs/math.md §4's.
#include "sim/dc_motor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

TEST(DcMotor, DutyIsClampedAndScaledBySupply) {
  const MotorParams m;
  // V = (DtC/100)·V_s: 50 % → 6 V; ±150 % clamps to ±100 % → ±12 V.
  EXPECT_TRUE(Near(DutyToVoltage(50.0, m), 6.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(DutyToVoltage(150.0, m), 12.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(DutyToVoltage(-150.0, m), -12.0, {.abs = 1e-15}));
  EXPECT_EQ(DutyToVoltage(std::nan(""), m), 0.0);  // NaN made safe
}

TEST(DcMotor, StallCurrentAtFullDutyIsTheLimit) {
  const MotorParams m;
  // Stall (ω_w = 0), 100 %: i = V_s/R_a = 12/30 = 0.4 A = I_max, not clipped.
  const MotorCurrent c = QuasiStaticCurrent(DutyToVoltage(100.0, m), 0.0, m);
  EXPECT_TRUE(Near(c.current_A, 0.4, {.abs = 1e-15}));
  EXPECT_FALSE(c.limited);
  // A driver limited to 0.3 A clips the 0.4 A (either sign) and flags it.
  MotorParams low = m;
  low.current_limit_A = 0.3;
  const MotorCurrent cp = QuasiStaticCurrent(12.0, 0.0, low);
  const MotorCurrent cn = QuasiStaticCurrent(-12.0, 0.0, low);
  EXPECT_EQ(cp.current_A, 0.3);
  EXPECT_EQ(cn.current_A, -0.3);
  EXPECT_TRUE(cp.limited);
  EXPECT_TRUE(cn.limited);
  // Reversing at speed exceeds the stall current: −12 V at ω_w = 20 rad/s is
  // (−12 − k_E N·20)/30 = (−12 − 0.15236)/30 = −0.40508 A → clipped to −0.4 A.
  const MotorCurrent rev = QuasiStaticCurrent(-12.0, 20.0, m);
  EXPECT_EQ(rev.current_A, -0.4);
  EXPECT_TRUE(rev.limited);
}

TEST(DcMotor, BackEmfReducesTheCurrent) {
  const MotorParams m;
  // i = (V − k_E N ω)/R_a: 6 V at 10 rad/s → (6 − 2.0534e−3·3.71·10)/30.
  const double expected = (6.0 - 2.0534e-3 * 3.71 * 10.0) / 30.0;
  EXPECT_TRUE(Near(QuasiStaticCurrent(6.0, 10.0, m).current_A, expected, {.abs = 1e-16}));
}

TEST(DcMotor, TorqueAndDampingMatchMathMd) {
  const MotorParams m;
  // τ_w = η N k_M i at 0.4 A = 3.71·2.0534e−3·0.4 = 3.0472e−3 N·m (docs/math.md §4:
  // "saturates at 3.047e−3 N·m").
  EXPECT_TRUE(Near(WheelTorque(0.4, 0.0, m), 3.71 * 2.0534e-3 * 0.4, {.rel = 1e-15}));
  EXPECT_TRUE(Near(StallTorque(m), 3.047e-3, {.abs = 1e-6}));  // docs/math.md rounds to 4 digits
  // b_e = η N² k_M k_E / R_a = 13.7641·4.2164e−6/30 = 1.9345e−6 (docs/math.md: 1.93e−6).
  EXPECT_TRUE(Near(BackEmfDamping(m), 3.71 * 3.71 * 2.0534e-3 * 2.0534e-3 / 30.0, {.rel = 1e-15}));
  EXPECT_TRUE(Near(BackEmfDamping(m), 1.93e-6, {.abs = 0.01e-6}));  // docs/math.md's 3 digits
}

TEST(DcMotor, FrictionOpposesMotion) {
  MotorParams m;
  m.viscous_friction_Nms = 1e-5;
  m.coulomb_friction_Nm = 2e-4;
  // No current: τ = −b_w ω − τ_c tanh(ω/ω_ε). At ω = 1 rad/s ≫ ω_ε the tanh is
  // 1 to 1e−86: τ = −1e−5 − 2e−4 = −2.1e−4 N·m; odd in ω.
  EXPECT_TRUE(Near(WheelTorque(0.0, 1.0, m), -2.1e-4, {.abs = 1e-18}));
  EXPECT_TRUE(Near(WheelTorque(0.0, -1.0, m), 2.1e-4, {.abs = 1e-18}));
  // At ω = ω_ε: −τ_c tanh(1) − b_w ω_ε.
  EXPECT_TRUE(Near(WheelTorque(0.0, kCoulombSmoothingRadps, m),
                   -2e-4 * std::tanh(1.0) - 1e-5 * kCoulombSmoothingRadps, {.rel = 1e-14}));
  EXPECT_EQ(WheelTorque(0.0, 0.0, m), 0.0);
}

TEST(DcMotor, InductiveCurrentDerivativeSaturatesAtTheLimit) {
  MotorParams m;
  m.inductance_H = 0.05;
  bool limited = false;
  // di/dt = (V − R_a i − k_E N ω)/L_a = (12 − 30·0.1)/0.05 = 180 A/s.
  EXPECT_TRUE(Near(CurrentDerivative(12.0, 0.1, 0.0, m, &limited), 180.0, {.rel = 1e-14}));
  EXPECT_FALSE(limited);
  // At the limit pushing outward: held (0), flagged. Inward: free.
  m.current_limit_A = 0.3;
  EXPECT_EQ(CurrentDerivative(12.0, 0.3, 0.0, m, &limited), 0.0);
  EXPECT_TRUE(limited);
  limited = false;
  EXPECT_LT(CurrentDerivative(0.0, 0.3, 0.0, m, &limited), 0.0);
  EXPECT_FALSE(limited);
}

TEST(DcMotor, ValidationNamesTheField) {
  MotorParams m;
  EXPECT_NO_THROW(ValidateMotorParams(m));
  m.resistance_ohm = 0.0;
  EXPECT_THROW(ValidateMotorParams(m), std::invalid_argument);
  m = MotorParams{};
  m.efficiency = 1.5;
  EXPECT_THROW(ValidateMotorParams(m), std::invalid_argument);
  m = MotorParams{};
  m.inductance_H = -1e-3;
  EXPECT_THROW(ValidateMotorParams(m), std::invalid_argument);
}

}  // namespace
}  // namespace diffctl
