// Tests of core/actuation.h: eq. 17 inverted and the duty map of docs/math.md §4.
#include "core/actuation.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>

#include "core/params.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

// docs/math.md §4 defaults: k_ap = 100/0.4 = 250 %/A; k_i = 487 A/(N·m) at the motor
// shaft; N = 3.71, η = 1. Combined gain 250·487/3.71 = 32 816.7 %/(N·m).
constexpr double kGain = 250.0 * 487.0 / 3.71;

TEST(ActuationTest, DriverGainFromMotorParams) {
  const MotorParams motor;
  // k_ap = 100 %/0.4 A = 250 %/A. Pure arithmetic: a few ulps.
  EXPECT_TRUE(Near(DutyPerAmp(motor), 250.0, {.abs = 1e-12}));
  // 32 817 %/(N·m) as docs/math.md rounds it (to 0.5 %/(N·m)).
  EXPECT_TRUE(Near(DutyPerWheelTorque(motor), 32817.0, {.abs = 0.5}));
  EXPECT_TRUE(Near(DutyPerWheelTorque(motor), kGain, {.rel = 4 * test::kEps}));
  // Saturation at 100/32 816.7 = 3.0472e−3 N·m (docs/math.md: 3.047e−3, 4 digits).
  EXPECT_TRUE(Near(WheelTorqueAtFullDuty(motor), 3.047e-3, {.abs = 0.5e-6}));
}

TEST(ActuationTest, DutyExamplesOfMath4) {
  const MotorParams motor;
  // 1e−3 N·m → 32.8167 % (docs/math.md: 32.82 %, rounded to 0.005 %); no clamp.
  DutyCommand d = DutiesFromWheelTorques({1e-3, 1e-3}, motor);
  EXPECT_TRUE(Near(d.duty_pct.left, 32.82, {.abs = 0.005}));
  EXPECT_TRUE(Near(d.duty_pct.right, 32.82, {.abs = 0.005}));
  EXPECT_FALSE(d.saturated);
  EXPECT_FALSE(d.fault);
  // Left −5e−3 N·m → raw −164.08 %, right 1e−3 → raw 32.82 %. Clamp factor
  // 100/164.08: left = −100 %, right = 32.82·100/164.08 = 100·(1/5) = 20 % (the
  // torque ratio −1/5 is kept). Tolerance: a few ulps of 100.
  d = DutiesFromWheelTorques({-5e-3, 1e-3}, motor);
  EXPECT_TRUE(d.saturated);
  EXPECT_FALSE(d.fault);
  EXPECT_TRUE(Near(d.duty_pct.left, -100.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(d.duty_pct.right, 20.0, {.abs = 1e-12}));
  EXPECT_TRUE(Near(d.scale, 100.0 / (5e-3 * kGain), {.rel = 1e-14}));
  EXPECT_TRUE(Near(d.duty_pct.right / d.duty_pct.left, 1e-3 / -5e-3, {.abs = 1e-14}));
}

TEST(ActuationTest, SaturationThreshold) {
  const MotorParams motor;
  const double tau_sat = WheelTorqueAtFullDuty(motor);
  // Just below: no clamp; just above: clamp (relative margin 1e−9 ≫ rounding).
  EXPECT_FALSE(DutiesFromWheelTorques({tau_sat * (1 - 1e-9), 0.0}, motor).saturated);
  EXPECT_TRUE(DutiesFromWheelTorques({0.0, -tau_sat * (1 + 1e-9)}, motor).saturated);
}

TEST(ActuationTest, ForceAndMomentLimitsOfMath4) {
  const MotorParams motor;
  const DriveGeometry g = RobotParams{}.geometry();  // R = 0.025 m, L = 0.07 m
  const double tau_sat = WheelTorqueAtFullDuty(motor);
  // F_max: both wheels at τ_sat, F = 2τ_sat/R = 2·3.0472e−3/0.025 = 0.24378 N
  // (docs/math.md: 0.244 N, three digits).
  const double F_max = 2.0 * tau_sat / g.wheel_radius_m;
  EXPECT_TRUE(Near(F_max, 0.244, {.abs = 0.0005}));
  EXPECT_FALSE(
      DutiesFromWheelTorques(WheelTorquesFromForceMoment(F_max * (1 - 1e-9), 0.0, g), motor)
          .saturated);
  DutyCommand d =
      DutiesFromWheelTorques(WheelTorquesFromForceMoment(F_max * (1 + 1e-6), 0.0, g), motor);
  EXPECT_TRUE(d.saturated);
  EXPECT_TRUE(Near(d.duty_pct.left, 100.0, {.abs = 1e-9}));
  // Pure rotation: τ_R = −τ_L = τ_sat, M = Lτ_sat/R = 0.07·3.0472e−3/0.025 =
  // 8.532e−3 N·m (docs/math.md: 8.53e−3, three digits).
  const double M_max = g.track_width_m * tau_sat / g.wheel_radius_m;
  EXPECT_TRUE(Near(M_max, 8.53e-3, {.abs = 0.005e-3}));
  EXPECT_FALSE(
      DutiesFromWheelTorques(WheelTorquesFromForceMoment(0.0, M_max * (1 - 1e-9), g), motor)
          .saturated);
  d = DutiesFromWheelTorques(WheelTorquesFromForceMoment(0.0, M_max * (1 + 1e-6), g), motor);
  EXPECT_TRUE(d.saturated);
  EXPECT_TRUE(Near(d.duty_pct.right, 100.0, {.abs = 1e-9}));
  EXPECT_TRUE(Near(d.duty_pct.left, -100.0, {.abs = 1e-9}));
}

TEST(ActuationTest, ClampKeepsForceMomentRatio) {
  // Over-range commands: the clamp scales F and M by one factor, so M/F is unchanged.
  const MotorParams motor;
  const DriveGeometry g = RobotParams{}.geometry();
  std::mt19937_64 rng(0xac7'0001);
  std::uniform_real_distribution<double> f(-2.0, 2.0), m(-0.05, 0.05);
  for (int i = 0; i < 1000; ++i) {
    const double F = f(rng), M = m(rng);
    const DutyCommand d = DutiesFromWheelTorques(WheelTorquesFromForceMoment(F, M, g), motor);
    const WheelPair<double> applied{d.duty_pct.left / kGain, d.duty_pct.right / kGain};
    const ForceMoment fm = ForceMomentFromWheelTorques(applied, g);
    // Applied = scale·commanded; relative error a few ulps of the operands.
    EXPECT_TRUE(Near(fm.force_N, d.scale * F, {.abs = 1e-12, .rel = 1e-12}));
    EXPECT_TRUE(Near(fm.moment_Nm, d.scale * M, {.abs = 1e-14, .rel = 1e-12}));
    EXPECT_LE(std::abs(d.duty_pct.left), 100.0);
    EXPECT_LE(std::abs(d.duty_pct.right), 100.0);
  }
}

TEST(ActuationTest, TorqueRoundTripAndSigns) {
  const DriveGeometry g = RobotParams{}.geometry();  // R = 0.025, L = 0.07
  // Pure forward force F = 0.1 N: τ_L = τ_R = RF/2 = 1.25e−3 N·m.
  WheelPair<double> t = WheelTorquesFromForceMoment(0.1, 0.0, g);
  EXPECT_TRUE(Near(t.left, 1.25e-3, {.abs = 1e-18}));
  EXPECT_TRUE(Near(t.right, 1.25e-3, {.abs = 1e-18}));
  // CCW moment M = 1e−3 N·m: τ_R = RM/L = 0.025e−3/0.07 = 3.5714e−4 > 0, τ_L = −τ_R.
  t = WheelTorquesFromForceMoment(0.0, 1e-3, g);
  EXPECT_TRUE(Near(t.right, 0.025e-3 / 0.07, {.rel = 1e-15}));
  EXPECT_TRUE(Near(t.left, -0.025e-3 / 0.07, {.rel = 1e-15}));
  EXPECT_GT(t.right, 0.0);  // right wheel pushes forward for a left (CCW) turn
  // Round trip both ways on seeded random values: a few ulps.
  std::mt19937_64 rng(0xac7'0002);
  std::uniform_real_distribution<double> f(-1.0, 1.0), m(-0.01, 0.01);
  for (int i = 0; i < 1000; ++i) {
    const double F = f(rng), M = m(rng);
    const ForceMoment back = ForceMomentFromWheelTorques(WheelTorquesFromForceMoment(F, M, g), g);
    EXPECT_TRUE(Near(back.force_N, F, {.abs = 1e-15}));
    EXPECT_TRUE(Near(back.moment_Nm, M, {.abs = 1e-17}));
    const WheelPair<double> tau{m(rng), m(rng)};
    const ForceMoment fm = ForceMomentFromWheelTorques(tau, g);
    const WheelPair<double> again = WheelTorquesFromForceMoment(fm.force_N, fm.moment_Nm, g);
    EXPECT_TRUE(Near(again.left, tau.left, {.abs = 1e-17}));
    EXPECT_TRUE(Near(again.right, tau.right, {.abs = 1e-17}));
  }
}

TEST(ActuationTest, NonFiniteGivesZeroDutyAndFault) {
  const MotorParams motor;
  const double bad[] = {std::numeric_limits<double>::quiet_NaN(),
                        std::numeric_limits<double>::infinity(),
                        -std::numeric_limits<double>::infinity()};
  for (double b : bad) {
    for (int side = 0; side < 2; ++side) {
      const WheelPair<double> tau =
          side == 0 ? WheelPair<double>{b, 1e-3} : WheelPair<double>{1e-3, b};
      const DutyCommand d = DutiesFromWheelTorques(tau, motor);
      EXPECT_TRUE(d.fault);
      EXPECT_EQ(d.duty_pct.left, 0.0);  // exact: assigned, not computed
      EXPECT_EQ(d.duty_pct.right, 0.0);
    }
  }
}

TEST(ActuationTest, DoesNotAllocate) {
  const MotorParams motor;
  const DriveGeometry g = RobotParams{}.geometry();
  double sink = 0.0;
  int count = 0;
  {
    test::AllocationGuard guard;
    for (int i = 0; i < 100; ++i) {
      const WheelPair<double> t = WheelTorquesFromForceMoment(0.01 * i, 1e-4 * i, g);
      const DutyCommand d = DutiesFromWheelTorques(t, motor);
      const ForceMoment fm = ForceMomentFromWheelTorques(t, g);
      sink += d.duty_pct.left + fm.force_N;
    }
    count = guard.count_this_thread();
  }
  EXPECT_EQ(count, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace diffctl
