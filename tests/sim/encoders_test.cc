// Tests of sim/encoders.h: quantised quadrature counts. docs/math.md §6.
#include "sim/encoders.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "sim/kinematic_plant.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

TEST(Encoders, CountsPerWheelRevolution) {
  // 512 pulses · 4 edges · 3.71 motor turns per wheel turn = 7598.08 (docs/math.md §6).
  const Encoders enc(EncoderParams{512, 4}, 3.71);
  // 1e-11: one rounding of a product of ~7.6e3 (ulp ≈ 9e-13).
  EXPECT_TRUE(Near(enc.counts_per_wheel_rev(), 7598.08, {.abs = 1e-11}));
  // Single-edge decoding: 512 · 1 · 3.71 = 1899.52.
  EXPECT_TRUE(
      Near(Encoders(EncoderParams{512, 1}, 3.71).counts_per_wheel_rev(), 1899.52, {.abs = 1e-11}));
}

TEST(Encoders, QuantisesWithFloor) {
  const Encoders enc(EncoderParams{512, 4}, 3.71);
  // Quarter turn: 7598.08/4 = 1899.52 → floor 1899.
  EXPECT_EQ(enc.CountOne(kPi / 2.0), 1899);
  // Full turn: 7598.08 → 7598 (the 0.08 is kept, not rounded into the CPR).
  EXPECT_EQ(enc.CountOne(kTwoPi), 7598);
  // Two turns: 15196.16 → 15196; ten turns: 75980.8 → 75980.
  EXPECT_EQ(enc.CountOne(2.0 * kTwoPi), 15196);
  EXPECT_EQ(enc.CountOne(10.0 * kTwoPi), 75980);
  // Half a turn backwards: −3799.04 → floor −3800 (truncation would say −3799).
  EXPECT_EQ(enc.CountOne(-kPi), -3800);
  // Zero and its neighbours: 1e-9 rad is 1.2e-6 counts.
  EXPECT_EQ(enc.CountOne(0.0), 0);
  EXPECT_EQ(enc.CountOne(1e-9), 0);
  EXPECT_EQ(enc.CountOne(-1e-9), -1);  // just below zero is already count −1
  // One count is 2π/7598.08 = 8.2694e-4 rad: just past it reads 1, just short 0.
  const double one_count = kTwoPi / 7598.08;
  EXPECT_EQ(enc.CountOne(one_count * (1.0 + 1e-9)), 1);
  EXPECT_EQ(enc.CountOne(one_count * (1.0 - 1e-9)), 0);
  EXPECT_EQ(enc.CountOne(-one_count * (1.0 - 1e-9)), -1);
  EXPECT_EQ(enc.CountOne(-one_count * (1.0 + 1e-9)), -2);
  // Both wheels at once.
  const WheelPair<std::int64_t> n = enc.Count({kPi / 2.0, -kPi});
  EXPECT_EQ(n.left, 1899);
  EXPECT_EQ(n.right, -3800);
  // NaN reads 0; ±∞ saturates at ±2⁶².
  EXPECT_EQ(enc.CountOne(NAN), 0);
  EXPECT_EQ(enc.CountOne(INFINITY), std::int64_t{1} << 62);
  EXPECT_EQ(enc.CountOne(-INFINITY), -(std::int64_t{1} << 62));
}

TEST(Encoders, MonotonicWithUnitStepsThroughZero) {
  // Sweep φ from −10 to 10 rad in 1e-5 rad steps (0.012 counts each): the
  // count never decreases, grows by at most 1 a step, and the total change is
  // floor(10·1209.27199) − floor(−10·1209.27199) = 12092 − (−12093) = 24185.
  const Encoders enc(EncoderParams{512, 4}, 3.71);
  std::int64_t previous = enc.CountOne(-10.0);
  EXPECT_EQ(previous, -12093);
  std::int64_t increments = 0;
  for (int i = 1; i <= 2000000; ++i) {
    const std::int64_t n = enc.CountOne(-10.0 + 1e-5 * i);
    ASSERT_GE(n, previous) << "step " << i;
    ASSERT_LE(n - previous, 1) << "step " << i;
    increments += n - previous;
    previous = n;
  }
  EXPECT_EQ(previous, 12092);
  EXPECT_EQ(increments, 24185);
}

TEST(Encoders, CountsAPlantDrivingOneMetre) {
  // 1 m straight with R = 25 mm: each wheel turns 1/0.025 = 40 rad,
  // 40 · 7598.08/2π = 48370.8796 → 48370 counts.
  KinematicPlant plant({0.0, 0.0, 0.0}, 0.001, DriveGeometry{0.025, 0.07}, PlantSpec{}, 1);
  plant.SetCommand({0.2, 0.0});
  for (int i = 0; i < 5000; ++i) plant.Step();
  const Encoders enc(EncoderParams{512, 4}, 3.71);
  const WheelPair<std::int64_t> n = enc.Count(plant.wheel_angle_rad());
  EXPECT_EQ(n.left, 48370);
  EXPECT_EQ(n.right, 48370);
  test::AllocationGuard guard;
  const WheelPair<std::int64_t> again = enc.Count(plant.wheel_angle_rad());
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(again.left, 48370);
}

TEST(Encoders, RejectsBadParameters) {
  EXPECT_THROW(Encoders(EncoderParams{0, 4}, 3.71), std::invalid_argument);
  EXPECT_THROW(Encoders(EncoderParams{512, 3}, 3.71), std::invalid_argument);
  EXPECT_THROW(Encoders(EncoderParams{512, 4}, 0.0), std::invalid_argument);
  EXPECT_THROW(Encoders(EncoderParams{512, 4}, NAN), std::invalid_argument);
  EXPECT_NO_THROW(Encoders(EncoderParams{512, 2}, 1.0));
}

}  // namespace
}  // namespace diffctl
