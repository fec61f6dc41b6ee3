// Encoder processing on hand-derived counts (docs/math.md §6) and midpoint odometry.
#include "core/odometry.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

// The chapter's robot: R = 0.025 m, L = 0.07 m, 512 pulses, ×4, N = 3.71.
const DriveGeometry kGeometry{0.025, 0.07};
const double kCpr = CountsPerWheelRev(EncoderParams{}, 3.71);

TEST(OdometryTest, CountsPerWheelTurn) {
  // 4 · 512 · 3.71 = 7598.08 (errata 17: not 4 · 412), a double.
  EXPECT_TRUE(Near(kCpr, 7598.08, {.abs = 1e-9}));
}

TEST(OdometryTest, HandDerivedCounts) {
  DisplacementReader reader(kGeometry, kCpr);
  reader.Reset({{1000, -2000}, 10.0});
  // 0.052 s later: left +760 counts, right +1520 counts.
  const WheelMotion m = reader.Update({{1760, -480}, 10.052});
  EXPECT_TRUE(Near(m.dt_s, 0.052, {.abs = 1e-12}));
  // Δφ_L = 2π·760/7598.08 = 0.628477 rad; Δφ_R = 2π·1520/7598.08 = 1.256955 rad.
  const double dphi_l = kTwoPi * 760 / 7598.08, dphi_r = kTwoPi * 1520 / 7598.08;
  EXPECT_TRUE(Near(m.angle_rad.left, dphi_l, {.rel = 1e-12}));
  EXPECT_TRUE(Near(m.angle_rad.right, dphi_r, {.rel = 1e-12}));
  // d_j = R Δφ_j: 2.067e−5 m per count (docs/math.md §6): 0.0157119 m and 0.0314239 m.
  EXPECT_TRUE(Near(m.distance_m.left / 760, 2.0673e-5, {.rel = 1e-4}));
  EXPECT_TRUE(Near(m.distance_m.left, 0.025 * dphi_l, {.rel = 1e-12}));
  // Δd = (d_L + d_R)/2; Δh = (d_R − d_L)/L (errata 19: right minus left).
  EXPECT_TRUE(Near(m.dd_m, 0.5 * 0.025 * (dphi_l + dphi_r), {.rel = 1e-12}));
  EXPECT_TRUE(Near(m.dh_rad, 0.025 * (dphi_r - dphi_l) / 0.07, {.rel = 1e-12}));
  EXPECT_GT(m.dh_rad, 0.0);  // the right wheel went further: a left (CCW) turn
  // ω_w = Δφ/T; rpm = 60Δn/(CPR_w T) = 60·760/(7598.08·0.052) = 115.41 (errata 18).
  EXPECT_TRUE(Near(m.rate_radps.left, dphi_l / 0.052, {.rel = 1e-12}));
  EXPECT_TRUE(Near(m.rpm.left, 60.0 * 760 / (7598.08 * 0.052), {.rel = 1e-12}));
  EXPECT_TRUE(Near(m.rpm.left, 115.41, {.abs = 0.01}));
  // Measured (v, ω) = (Δd/T, Δh/T).
  EXPECT_TRUE(Near(m.twist.v, m.dd_m / 0.052, {.rel = 1e-12}));
  EXPECT_TRUE(Near(m.twist.w, m.dh_rad / 0.052, {.rel = 1e-12}));
}

TEST(OdometryTest, UsesTheMeasuredElapsedTime) {
  DisplacementReader reader(kGeometry, kCpr);
  reader.Reset({{0, 0}, 0.0});
  // A late reading (0.070 s instead of 0.052 s): the speed divides by 0.070.
  const WheelMotion m = reader.Update({{100, 100}, 0.070});
  EXPECT_TRUE(Near(m.twist.v, 0.025 * kTwoPi * 100 / kCpr / 0.070, {.rel = 1e-12}));
  // Zero elapsed time: distances count, speeds are 0 rather than infinite.
  const WheelMotion z = reader.Update({{150, 150}, 0.070});
  EXPECT_TRUE(Near(z.dd_m, 0.025 * kTwoPi * 50 / kCpr, {.rel = 1e-12}));
  EXPECT_EQ(z.twist.v, 0.0);
}

TEST(OdometryTest, BackwardsAndInPlace) {
  DisplacementReader reader(kGeometry, kCpr);
  reader.Reset({{0, 0}, 0.0});
  // −300 / +300 counts: turning on the spot CCW, Δd = 0, Δh = 2d/L.
  const WheelMotion m = reader.Update({{-300, 300}, 0.1});
  EXPECT_TRUE(Near(m.dd_m, 0.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(m.dh_rad, 2.0 * 0.025 * kTwoPi * 300 / kCpr / 0.07, {.rel = 1e-12}));
}

TEST(OdometryTest, MidpointIntegration) {
  // From (1, 2, 0.5) with Δd = 0.1, Δh = 0.2: along h + Δh/2 = 0.6 rad.
  const Pose2 p = IntegrateOdometry({1.0, 2.0, 0.5}, 0.1, 0.2);
  EXPECT_TRUE(Near(p.x, 1.0 + 0.1 * std::cos(0.6), {.abs = 1e-15}));
  EXPECT_TRUE(Near(p.y, 2.0 + 0.1 * std::sin(0.6), {.abs = 1e-15}));
  EXPECT_TRUE(Near(p.h, 0.7, {.abs = 1e-15}));
  // Across the ±π cut the heading wraps.
  const Pose2 q = IntegrateOdometry({0.0, 0.0, 3.1}, 0.0, 0.1);
  EXPECT_TRUE(Near(q.h, 3.2 - kTwoPi, {.abs = 1e-15}));
}

}  // namespace
}  // namespace diffctl
