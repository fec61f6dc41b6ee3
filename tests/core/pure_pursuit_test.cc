// The pure-pursuit comparison law (controller.law: pure_pursuit):
// its goal point and arc by hand, exactness on a circle, convergence from a
// lateral offset on a line (forwards and in reverse), and the turn in place.
#include <gtest/gtest.h>

#include <cmath>

#include "core/kinematics.h"
#include "core/pose_error.h"
#include "core/tracking_law.h"

namespace diffctl {
namespace {

constexpr auto kPP = TrackingLawForm::kPurePursuit;

TrackingGains Gains(double l0 = 0.1, double tl = 0.0) {
  TrackingGains g;
  g.kx = 1.0;
  g.kh = 2.0;
  g.lookahead_m = l0;
  g.lookahead_time_s = tl;
  return g;
}

TEST(PurePursuitTest, GoalOnAStraightReferenceByHand) {
  // Reference 0.03 m to the left, straight ahead; L = 0.1 m: goal (0.1, 0.03),
  // κ = 2·0.03 / (0.01 + 0.0009).
  const Twist2 out = TrackingLaw(kPP, Gains(), {0.0, 0.03, 0.0}, {0.2, 0.0});
  EXPECT_NEAR(out.v, 0.2, 1e-12);
  EXPECT_NEAR(out.w, 0.2 * 2.0 * 0.03 / (0.01 + 0.0009), 1e-12);
}

TEST(PurePursuitTest, LookaheadScalesWithSpeed) {
  // L = 0.05 + 0.5·0.3 = 0.2 m.
  const Twist2 out = TrackingLaw(kPP, Gains(0.05, 0.5), {0.0, 0.03, 0.0}, {0.3, 0.0});
  EXPECT_NEAR(out.w, 0.3 * 2.0 * 0.03 / (0.04 + 0.0009), 1e-12);
}

TEST(PurePursuitTest, ExactOnACircleWithoutError) {
  // On the reference's own arc the goal lies on it: ω = v κ = ω_r.
  for (double k : {-4.0, -0.5, 0.7, 3.0}) {
    const Twist2 out = TrackingLaw(kPP, Gains(0.05, 0.5), {0.0, 0.0, 0.0}, {0.25, 0.25 * k});
    EXPECT_NEAR(out.w, 0.25 * k, 1e-9) << "k " << k;
  }
}

TEST(PurePursuitTest, TurnInPlaceFallsBackToTheHeadingTerm) {
  const Twist2 out = TrackingLaw(kPP, Gains(), {0.0, 0.0, 0.3}, {0.0, 1.0});
  EXPECT_NEAR(out.v, 0.0, 1e-12);
  EXPECT_NEAR(out.w, 1.0 + 2.0 * std::sin(0.3), 1e-12);
}

// The unicycle following a reference moving along the x axis at v_r,
// starting 5 cm off to the side: the lateral error decays.
double FinalLateralError(double v_r) {
  const TrackingGains g = Gains(0.05, 0.5);
  Pose2 robot{0.0, 0.05, 0.0};
  Pose2 ref{0.0, 0.0, 0.0};
  const double dt = 0.01;
  for (int k = 0; k < 2000; ++k) {  // 20 s
    const PoseError e = ComputePoseError(robot, ref);
    const Twist2 u = TrackingLaw(kPP, g, e, {v_r, 0.0});
    robot = IntegrateUnicycle(robot, u, dt);
    ref = IntegrateUnicycle(ref, {v_r, 0.0}, dt);
  }
  return std::abs(ComputePoseError(robot, ref).y);
}

TEST(PurePursuitTest, ConvergesToALineForwardsAndInReverse) {
  EXPECT_LT(FinalLateralError(0.3), 1e-4);
  EXPECT_LT(FinalLateralError(-0.2), 1e-4);
}

}  // namespace
}  // namespace diffctl
