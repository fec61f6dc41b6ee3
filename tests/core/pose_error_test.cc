// Tests of core/pose_error.h: the Kanayama pose error and the Lyapunov
// function of the tracking law. docs/math.md §2. Expected values derived in comments.
#include "core/pose_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/types.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::kEps;
using test::Near;

// Inputs are O(1); each output is ~3 roundings, plus cos(π/2) ≈ 6e-17 where
// it appears: 1e-15 is ~4 ulp of 1.
constexpr test::Tolerance kUlps{.abs = 1e-15};

TEST(PoseErrorTest, HandComputedCases) {
  // docs/math.md §2: Δ = reference − robot, x_e = cΔx + sΔy, y_e = −sΔx + cΔy,
  // h_e = wrap(h_r − h), c, s of the robot's heading.

  // Robot at the origin facing +x: the error is Δ itself.
  PoseError e = ComputePoseError({0, 0, 0}, {0.3, -0.2, -0.5});
  EXPECT_TRUE(Near(e.x, 0.3, kUlps));
  EXPECT_TRUE(Near(e.y, -0.2, kUlps));
  EXPECT_TRUE(Near(e.h, -0.5, kUlps));

  // Robot at (1, 2) facing +y (h = π/2, c = 0, s = 1), reference 1 m further
  // along +y: Δ = (0, 1), x_e = 0·0 + 1·1 = 1 (ahead), y_e = −1·0 + 0·1 = 0.
  e = ComputePoseError({1, 2, kPi / 2}, {1, 3, kPi / 2 + 0.3});
  EXPECT_TRUE(Near(e.x, 1.0, kUlps));
  EXPECT_TRUE(Near(e.y, 0.0, kUlps));
  EXPECT_TRUE(Near(e.h, 0.3, kUlps));

  // Same robot, reference at (0, 2): Δ = (−1, 0), x_e = 0, y_e = −1·(−1) = +1:
  // to the robot's left (robot frame y points left, docs/math.md §1).
  e = ComputePoseError({1, 2, kPi / 2}, {0, 2, kPi / 2});
  EXPECT_TRUE(Near(e.x, 0.0, kUlps));
  EXPECT_TRUE(Near(e.y, 1.0, kUlps));
  EXPECT_TRUE(Near(e.h, 0.0, kUlps));

  // Robot at the origin facing 45°, reference (1, 1): c = s = √2/2,
  // x_e = √2/2·(1 + 1) = √2, y_e = √2/2·(−1 + 1) = 0, h_e = 0 − π/4.
  e = ComputePoseError({0, 0, kPi / 4}, {1, 1, 0});
  EXPECT_TRUE(Near(e.x, std::sqrt(2.0), kUlps));
  EXPECT_TRUE(Near(e.y, 0.0, kUlps));
  EXPECT_TRUE(Near(e.h, -kPi / 4, kUlps));

  // Reference behind a robot facing −x (h = π): Δ = (1, 0), c = −1:
  // x_e = −1 (behind), y_e = −sin π·1 ≈ −1.2e-16.
  e = ComputePoseError({-1, 0, kPi}, {0, 0, -kPi});
  EXPECT_TRUE(Near(e.x, -1.0, kUlps));
  EXPECT_TRUE(Near(e.y, 0.0, kUlps));
  EXPECT_TRUE(Near(e.h, 0.0, kUlps));  // wrap(−π − π) = wrap(−2π) = 0

  // The heading error is wrapped: h = 3, h_r = −3: wrap(−6) = −6 + 2π ≈ 0.2832
  // (the short way round, CCW), not −6.
  e = ComputePoseError({0, 0, 3.0}, {0, 0, -3.0});
  EXPECT_TRUE(Near(e.h, -6.0 + kTwoPi, kUlps));
  EXPECT_EQ(e.x, 0.0);  // Δ = 0 exactly
  EXPECT_EQ(e.y, 0.0);
}

TEST(PoseErrorTest, ZeroWhenRobotIsOnTheReference) {
  const Pose2 p{1.5, -0.7, 2.2};
  const PoseError e = ComputePoseError(p, p);
  EXPECT_EQ(e.x, 0.0);  // Δ = 0 exactly, and wrap(0) = 0
  EXPECT_EQ(e.y, 0.0);
  EXPECT_EQ(e.h, 0.0);
}

// Applies the rigid motion (rotate by φ about the origin, then translate by t).
Pose2 Transform(const Pose2& p, double tx, double ty, double phi) {
  const double c = std::cos(phi), s = std::sin(phi);
  return {c * p.x - s * p.y + tx, s * p.x + c * p.y + ty, WrapAngle(p.h + phi)};
}

TEST(PoseErrorTest, InvariantUnderACommonRigidTransform) {
  // The error is expressed in the robot frame, so moving robot and reference
  // by the same rigid motion g leaves it unchanged: Δ' = R(φ)Δ, h' = h + φ,
  // R(−h')Δ' = R(−h)R(−φ)R(φ)Δ = R(−h)Δ, and h_r' − h' = h_r − h.
  std::mt19937_64 rng(0x5eed'0101);
  std::uniform_real_distribution<double> pos(-5.0, 5.0), head(-kPi, kPi), angle(-10.0, 10.0);
  for (int i = 0; i < 10000; ++i) {
    const Pose2 robot{pos(rng), pos(rng), head(rng)};
    const Pose2 reference{pos(rng), pos(rng), head(rng)};
    const double tx = pos(rng), ty = pos(rng), phi = angle(rng);
    const PoseError e = ComputePoseError(robot, reference);
    const PoseError moved =
        ComputePoseError(Transform(robot, tx, ty, phi), Transform(reference, tx, ty, phi));
    // Positions up to ~12 m after the transform; each path is ~10 roundings
    // of such values: 10·ulp(16) ≈ 3.6e-14; 1e-12 m is a margin of ~30.
    ASSERT_TRUE(Near(moved.x, e.x, {.abs = 1e-12})) << "case " << i;
    ASSERT_TRUE(Near(moved.y, e.y, {.abs = 1e-12})) << "case " << i;
    // Heading: two wraps of |h + φ| ≤ 14 rad, a few ulp(16) each.
    ASSERT_TRUE(AngleNear(moved.h, e.h, {.abs = 1e-13})) << "case " << i;
    // A rotation keeps length: x_e² + y_e² = |Δ|² (≤ 200 m², ~4 ulp(256)).
    const double dx = reference.x - robot.x, dy = reference.y - robot.y;
    ASSERT_TRUE(Near(e.x * e.x + e.y * e.y, dx * dx + dy * dy, {.abs = 1e-12})) << "case " << i;
  }
}

TEST(TrackingLyapunovTest, ZeroAtZeroErrorAndPositiveElsewhere) {
  // V = ½(x_e² + y_e²) + (1 − cos h_e)/K_y (docs/math.md §2): V(0) = ½·0 + (1 − 1)/K_y = 0 exactly.
  EXPECT_EQ(TrackingLyapunov({0, 0, 0}, 36.0), 0.0);
  EXPECT_EQ(TrackingLyapunov({0, 0, 0}, 120.0), 0.0);
  std::mt19937_64 rng(0x5eed'0102);
  std::uniform_real_distribution<double> pos(-0.2, 0.2), head(-kPi, kPi), gain(1.0, 200.0);
  for (int i = 0; i < 1000; ++i) {
    const PoseError e{pos(rng), pos(rng), head(rng)};
    ASSERT_GT(TrackingLyapunov(e, gain(rng)), 0.0) << "case " << i;
  }
}

TEST(TrackingLyapunovTest, HandComputedValues) {
  // e = (0.03, 0.04, π/2), K_y = 36: ½(0.0009 + 0.0016) + (1 − 0)/36
  //   = 0.00125 + 0.02777… = 0.029027777…; cos(π/2) ≈ 6e-17 shifts it by ~2e-18.
  EXPECT_TRUE(
      Near(TrackingLyapunov({0.03, 0.04, kPi / 2}, 36.0), 0.00125 + 1.0 / 36.0, {.rel = 4 * kEps}));
  // The region-of-attraction bound 2/K_y (docs/math.md §2) is V at h_e = ±π with no
  // position error: (1 − cos π)/K_y = 2/K_y (cos kPi = −1 exactly in doubles).
  EXPECT_TRUE(Near(TrackingLyapunov({0, 0, -kPi}, 36.0), 2.0 / 36.0, {.rel = 2 * kEps}));
  // Position only: ½(0.01² + 0.01²) = 1e-4.
  EXPECT_TRUE(Near(TrackingLyapunov({0.01, -0.01, 0}, 36.0), 1e-4, {.rel = 4 * kEps}));
  // The heading term is even and 2π-periodic through cos: same V for ±h_e.
  EXPECT_TRUE(Near(TrackingLyapunov({0, 0, 1.2}, 20.0), TrackingLyapunov({0, 0, -1.2}, 20.0),
                   {.rel = 2 * kEps}));
}

}  // namespace
}  // namespace diffctl
