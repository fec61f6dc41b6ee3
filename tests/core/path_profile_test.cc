// Tests of PathSpeedProfile (core/path_profile.h): the pointwise limits of
// docs/math.md §9, the acceleration bound, rest at both ends, the trapezoid on a
// straight path, the turn-rate limit on a tight circle, the final brake ramp.
#include "core/path_profile.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/spline.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_paths.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;
using test::P;
using test::RandomPath;

// Limits where only v and A bind (the others far above anything reached).
PathSpeedLimits Loose(double v, double a) {
  return {.v_mps = v,
          .accel_mps2 = a,
          .w_max_radps = 1e9,
          .angular_accel_max_radps2 = 1e9,
          .wheel_speed_max_mps = 1e9,
          .track_width_m = 0.1};
}

TEST(PathSpeedProfileTest, StraightPathIsTheExactTrapezoid) {
  // 2 m straight in 5 collinear points (4 segments): v = 0.5 m/s, A = 1 m/s²:
  // ramps of v²/2A = 0.125 m, v(s) = sqrt(2As) up and sqrt(2A(L − s)) down.
  PathSpline path(8);
  ASSERT_TRUE(path.Fit(std::vector<Waypoint>{P(0, 0), P(0.3, 0), P(1.0, 0), P(1.1, 0), P(2.0, 0)}));
  PathSpeedProfile profile(64);
  ASSERT_TRUE(profile.Build(path, Loose(0.5, 1.0)));
  EXPECT_EQ(profile.size(), 4 * PathSpeedProfile::kSamplesPerSegment + 1);
  EXPECT_TRUE(Near(profile.length_m(), 2.0, {.abs = 1e-14}));
  int hint = 0;
  for (int i = 0; i <= 2000; ++i) {
    const double s = 2.0 * i / 2000;
    const double expected = std::min({0.5, std::sqrt(2.0 * s), std::sqrt(2.0 * (2.0 - s))});
    // Exact whatever the grid (the ramps are evaluated in closed form); rounding only.
    EXPECT_TRUE(Near(profile.SpeedAt(s, &hint), expected, {.abs = 1e-12})) << "s = " << s;
  }
  EXPECT_TRUE(Near(profile.SpeedAt(0.0, &hint), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(profile.SpeedAt(2.0, &hint), 0.0, {.abs = 0.0}));
  // The final ramp starts v²/2A = 0.125 m before the end.
  EXPECT_TRUE(Near(profile.final_brake_start_m(), 2.0 - 0.125, {.abs = 1e-12}));
  // Too short to reach v: a triangle with the apex (and the brake start) halfway.
  PathSpline short_path(4);
  ASSERT_TRUE(short_path.Fit(std::vector<Waypoint>{P(0, 0), P(0.2, 0)}));
  ASSERT_TRUE(profile.Build(short_path, Loose(0.5, 1.0)));
  EXPECT_TRUE(Near(profile.final_brake_start_m(), 0.1, {.abs = 1e-12}));
  EXPECT_TRUE(
      Near(profile.SpeedAt(0.1, &hint), std::sqrt(2.0 * 0.1), {.abs = 1e-12}));  // v = sqrt(2A·L/2)
}

TEST(PathSpeedProfileTest, SlowsOnATightCircleToTheTurnRateLimit) {
  // r = 0.1 m circle, 63 points ≈ 1 cm apart; ω_max = 1 rad/s ⇒ v = ω_max/κ = 0.1 m/s
  // (below the cruise 0.5 m/s). The spline's κ is 10 1/m within ~h²/12 ≈ 1e-3 relative.
  PathSpline path(100);
  ASSERT_TRUE(path.Fit(test::Circle(63, 0.1, /*close=*/true)));
  PathSpeedLimits limits = Loose(0.5, 1.0);
  limits.w_max_radps = 1.0;
  PathSpeedProfile profile(1000);
  ASSERT_TRUE(profile.Build(path, limits));
  int hint = 0;
  // Away from the ramps at the start and end (v²/2A = 0.005 m each).
  for (double s = 0.05; s < path.length_m() - 0.05; s += 0.01) {
    EXPECT_TRUE(Near(profile.SpeedAt(s, &hint), 0.1, {.rel = 2e-3})) << "s = " << s;
  }
  // Wheel-speed limit instead: v(1 + κL/2) ≤ 0.3 m/s with κL/2 = 10·0.1/2 = 0.5 ⇒ v = 0.2 m/s.
  limits = Loose(0.5, 1.0);
  limits.wheel_speed_max_mps = 0.3;
  limits.track_width_m = 0.1;
  ASSERT_TRUE(profile.Build(path, limits));
  EXPECT_TRUE(Near(profile.SpeedAt(0.3, &hint), 0.2, {.rel = 2e-3}));
  // One lap on a closed path, from rest to rest.
  EXPECT_TRUE(Near(profile.length_m(), path.length_m(), {.abs = 0.0}));
  EXPECT_TRUE(Near(profile.SpeedAt(0.0, &hint), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(profile.SpeedAt(path.length_m(), &hint), 0.0, {.abs = 0.0}));
}

TEST(PathSpeedProfileTest, RespectsEveryLimitAndTheAccelerationBound) {
  PathSpline path(100);
  ASSERT_TRUE(path.Fit(RandomPath(60, 4)));
  const PathSpeedLimits limits{.v_mps = 0.8,
                               .accel_mps2 = 2.0,
                               .w_max_radps = 3.0,
                               .angular_accel_max_radps2 = 20.0,
                               .wheel_speed_max_mps = 0.7,
                               .track_width_m = 0.15};
  PathSpeedProfile profile(1000);
  ASSERT_TRUE(profile.Build(path, limits));
  int hint = 0;
  bool some_limit_binds = false;
  for (int i = 0; i < profile.size(); ++i) {
    const double s = profile.sample_s_m(i);
    const double v = profile.speed_mps(i);
    // Limits recomputed from the path here (one side of a knot: κ is continuous,
    // κ′ jumps and the profile took the larger side). Relative 1e-12: rounding.
    const PathSpline::Sample p = path.Evaluate(s, &hint);
    const double kappa = std::abs(p.curvature_1pm), dkappa = std::abs(p.dcurvature_ds_1pm2);
    EXPECT_LE(v, limits.v_mps * (1 + 1e-12));
    EXPECT_LE(kappa * v, limits.w_max_radps * (1 + 1e-12)) << "sample " << i;
    EXPECT_LE(v * (1.0 + kappa * limits.track_width_m / 2),
              limits.wheel_speed_max_mps * (1 + 1e-12));
    EXPECT_LE(dkappa * v * v, limits.angular_accel_max_radps2 * (1 + 1e-12)) << "sample " << i;
    EXPECT_LE(v, profile.limit_mps(i) * (1 + 1e-12));
    if (v < 0.99 * limits.v_mps && i > 0 && i + 1 < profile.size()) some_limit_binds = true;
  }
  EXPECT_TRUE(some_limit_binds);  // the test path is curved enough to slow down
  // |d(v²)/ds| ≤ 2A everywhere, between samples too: v² differences over a fine grid
  // (rounding of v² ~ 1e-16 absolute).
  hint = 0;
  const int steps = 20000;
  const double ds = path.length_m() / steps;
  double prev2 = 0.0;
  for (int k = 0; k <= steps; ++k) {
    const double v = profile.SpeedAt(ds * k, &hint);
    if (k > 0) {
      EXPECT_LE(std::abs(v * v - prev2), 2.0 * limits.accel_mps2 * ds * (1 + 1e-9) + 1e-14) << k;
    }
    prev2 = v * v;
  }
  EXPECT_TRUE(Near(profile.SpeedAt(0.0, &hint), 0.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(profile.SpeedAt(path.length_m(), &hint), 0.0, {.abs = 0.0}));
  // SpeedAt reproduces the samples.
  for (int i = 0; i < profile.size(); i += 7) {
    EXPECT_TRUE(
        Near(profile.SpeedAt(profile.sample_s_m(i), &hint), profile.speed_mps(i), {.abs = 1e-15}));
  }
}

TEST(PathSpeedProfileTest, FinalBrakeStartBeginsTheClosedFormStop) {
  // A path ending in a curve, so the brake may start where a limit binds.
  for (unsigned seed : {1u, 2u, 3u, 8u}) {
    PathSpline path(100);
    ASSERT_TRUE(path.Fit(RandomPath(25, seed)));
    PathSpeedLimits limits{.v_mps = 1.0,
                           .accel_mps2 = 0.5,
                           .w_max_radps = 2.0,
                           .angular_accel_max_radps2 = 10.0,
                           .wheel_speed_max_mps = 1.0,
                           .track_width_m = 0.15};
    PathSpeedProfile profile(1000);
    ASSERT_TRUE(profile.Build(path, limits));
    const double L = profile.length_m(), a = limits.accel_mps2;
    const double s_b = profile.final_brake_start_m();
    ASSERT_GT(s_b, 0.0);
    ASSERT_LT(s_b, L);
    int hint = 0;
    // From s_b on: v = sqrt(2A(L − s)) (the backward pass sums 2AΔs, so v² agrees
    // with 2A(L − s) to rounding, 1e-13 m²/s²).
    for (int k = 0; k <= 100; ++k) {
      const double s = s_b + (L - s_b) * k / 100;
      const double v = profile.SpeedAt(s, &hint);
      EXPECT_TRUE(Near(v * v, 2.0 * a * (L - s), {.abs = 1e-12}))
          << "seed " << seed << " s = " << s;
    }
    // Just before s_b the profile is below the ramp (it is the last point where it
    // leaves it): 1 mm earlier the difference exceeds rounding.
    const double before = std::max(0.0, s_b - 1e-3);
    const double v_before = profile.SpeedAt(before, &hint);
    EXPECT_LT(v_before * v_before, 2.0 * a * (L - before) - 1e-9) << "seed " << seed;
  }
}

TEST(PathSpeedProfileTest, RejectsBadInputAndKeepsThePreviousProfile) {
  PathSpline path(100);
  PathSpeedProfile profile(2 * PathSpeedProfile::kSamplesPerSegment + 1);
  EXPECT_FALSE(profile.Build(path, Loose(0.5, 1.0)));  // no fit yet
  ASSERT_TRUE(path.Fit(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0)}));
  ASSERT_TRUE(profile.Build(path, Loose(0.5, 1.0)));
  const double length = profile.length_m();
  PathSpeedLimits bad = Loose(0.5, 1.0);
  bad.accel_mps2 = 0.0;
  EXPECT_FALSE(profile.Build(path, bad));
  bad = Loose(NAN, 1.0);
  EXPECT_FALSE(profile.Build(path, bad));
  bad = Loose(0.5, 1.0);
  bad.track_width_m = -0.1;
  EXPECT_FALSE(profile.Build(path, bad));
  // Three segments need 3·kSamplesPerSegment + 1 samples: over capacity.
  PathSpline longer(100);
  ASSERT_TRUE(longer.Fit(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0), P(3, 0)}));
  EXPECT_FALSE(profile.Build(longer, Loose(0.5, 1.0)));
  EXPECT_TRUE(Near(profile.length_m(), length, {.abs = 0.0}));
  EXPECT_THROW(PathSpeedProfile(1), std::invalid_argument);
}

TEST(PathSpeedProfileTest, BuildAndSpeedAtDoNotAllocate) {
  PathSpline path(100);
  ASSERT_TRUE(path.Fit(RandomPath(80, 6)));
  PathSpeedProfile profile(1000);
  int hint = 0;
  double sum = 0.0;
  test::AllocationGuard guard;
  const bool ok = profile.Build(path, Loose(0.5, 1.0));
  for (int i = 0; i <= 1000; ++i) sum += profile.SpeedAt(profile.length_m() * i / 1000, &hint);
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(ok);
  EXPECT_GT(sum, 0.0);
}

}  // namespace
}  // namespace diffctl
