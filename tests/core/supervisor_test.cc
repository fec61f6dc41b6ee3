// Supervisor arrival logic (docs/math.md §3): distance, pass-by, per-point
// tolerances, unconfirmed targets and the arrival timeout.
#include "core/supervisor.h"

#include <gtest/gtest.h>

namespace diffctl {
namespace {

SupervisorInput AtTarget(double robot_x, double robot_y, double robot_h, double tol = 0.0) {
  SupervisorInput in;
  in.t_s = 1.0;
  in.estimate = {robot_x, robot_y, robot_h};
  in.mode = MotionMode::kPoint;
  in.target.active = true;
  in.target.index = 0;
  in.target.count = 1;
  in.target.target = {1.0, 0.0, 0.0, false, tol};
  in.target.final = true;
  in.target.command_id = 1;
  return in;
}

TEST(SupervisorTest, ArrivesWithinTheDefaultTolerance) {
  SupervisorParams p;  // d_arr = 0.016 m
  Supervisor sup(p);
  // d = 0.02 m > 0.016: not yet, and in front of the robot (x_eᵀ > 0).
  EXPECT_FALSE(sup.Step(AtTarget(0.98, 0.0, 0.0)).arrived);
  // d = 0.015 m ≤ 0.016: arrived, once.
  const SupervisorDecision d = sup.Step(AtTarget(0.985, 0.0, 0.0));
  EXPECT_TRUE(d.arrived);
  EXPECT_FALSE(d.passed);
  EXPECT_EQ(d.index, 0);
  EXPECT_NEAR(d.distance_m, 0.015, 1e-12);
  EXPECT_FALSE(sup.Step(AtTarget(0.99, 0.0, 0.0)).arrived);
  EXPECT_EQ(sup.counters().arrivals, 1);
}

TEST(SupervisorTest, PerPointToleranceOverridesTheDefault) {
  Supervisor sup(SupervisorParams{});
  // d = 0.04 m: outside 0.016, inside the point's own 0.05.
  EXPECT_FALSE(sup.Step(AtTarget(0.96, 0.0, 0.0)).arrived);
  Supervisor loose(SupervisorParams{});
  EXPECT_TRUE(loose.Step(AtTarget(0.96, 0.0, 0.0, 0.05)).arrived);
}

TEST(SupervisorTest, PassingTheTargetCountsAsArrival) {
  Supervisor sup(SupervisorParams{});
  // The robot is 0.03 m past the target heading +x: x_eᵀ = −0.03 < −0.016 and
  // d = 0.03 ≤ pass_by_distance (0.05): arrived by passing it.
  const SupervisorDecision d = sup.Step(AtTarget(1.03, 0.0, 0.0));
  EXPECT_TRUE(d.arrived);
  EXPECT_TRUE(d.passed);
  EXPECT_EQ(sup.counters().pass_bys, 1);
  // 0.06 m past is beyond pass_by_distance: not an arrival.
  Supervisor far(SupervisorParams{});
  EXPECT_FALSE(far.Step(AtTarget(1.06, 0.0, 0.0)).arrived);
  // 0.03 m away but still in front (heading −x, so the target is ahead): no.
  Supervisor facing(SupervisorParams{});
  EXPECT_FALSE(facing.Step(AtTarget(1.03, 0.0, kPi)).arrived);
}

TEST(SupervisorTest, AbortsWhenTheRobotDoesNotArriveInTime) {
  SupervisorParams p;
  p.arrival_timeout_s = 2.0;
  Supervisor sup(p);
  SupervisorInput in = AtTarget(0.5, 0.0, 0.0);
  in.target.ghost_arrived = true;
  in.target.ghost_arrived_t_s = 1.0;
  in.t_s = 2.9;  // 1.9 s after the ghost: wait
  EXPECT_FALSE(sup.Step(in).abort);
  in.t_s = 3.1;  // 2.1 s: abort, once
  EXPECT_TRUE(sup.Step(in).abort);
  in.t_s = 3.2;
  EXPECT_FALSE(sup.Step(in).abort);
  EXPECT_EQ(sup.counters().aborts, 1);
}

TEST(SupervisorTest, RetriesTheLegWhenTheGhostArrivedButTheRobotDidNot) {
  SupervisorParams p;
  p.arrival_timeout_s = 100.0;
  Supervisor sup(p);
  SupervisorInput in = AtTarget(1.0, 0.04, 0.0);  // 4 cm aside: hold cannot correct it
  in.target.ghost_arrived = true;
  in.target.ghost_arrived_t_s = 1.0;
  in.t_s = 1.9;  // settling (kRetrySettle_s = 1 s)
  EXPECT_FALSE(sup.Step(in).retry);
  int retries = 0;
  for (int k = 0; k < 100; ++k) {  // 10 s at the supervisor's 0.1 s
    in.t_s = 2.05 + 0.1 * k;
    retries += sup.Step(in).retry;
  }
  // One per settle time after the ghost, at most kMaxRetries.
  EXPECT_EQ(retries, Supervisor::kMaxRetries);
  EXPECT_EQ(sup.counters().retries, Supervisor::kMaxRetries);
  EXPECT_EQ(sup.counters().aborts, 0);
}

TEST(SupervisorTest, AMissedTargetIsRetriedThenAborted) {
  // Chapter mode: the leg has no end (the ghost never arrives). The robot
  // went by the target 8 cm aside and is now 6 cm beyond it: x_eᵀ < −0.05.
  SupervisorParams p;
  p.arrival_timeout_s = 100.0;
  Supervisor sup(p);
  SupervisorInput in = AtTarget(1.06, 0.08, 0.0);
  EXPECT_FALSE(sup.Step(AtTarget(0.9, 0.08, 0.0)).retry);  // not yet beyond
  int retries = 0, aborts = 0;
  for (int k = 0; k < 200; ++k) {  // 20 s at the supervisor's 0.1 s, still missed
    in.t_s = 1.0 + 0.1 * k;
    const SupervisorDecision d = sup.Step(in);
    retries += d.retry;
    aborts += d.abort;
    EXPECT_FALSE(d.arrived);
  }
  EXPECT_EQ(retries, Supervisor::kMaxRetries);  // kMissSettle_s apart
  EXPECT_EQ(aborts, 1);                         // then halted, once
  // Within pass_by_distance it is a pass-by arrival, not a miss.
  Supervisor near(p);
  EXPECT_TRUE(near.Step(AtTarget(1.03, 0.0, 0.0)).arrived);
}

TEST(SupervisorTest, NewCommandResetsAndSkippedTargetsAreCounted) {
  Supervisor sup(SupervisorParams{});
  SupervisorInput in = AtTarget(0.0, 0.0, 0.0);
  in.target.count = 3;
  sup.Step(in);
  in.target.index = 2;  // the ghost went on to target 2: 0 and 1 were never seen
  sup.Step(in);
  EXPECT_EQ(sup.counters().unconfirmed, 2);
  // A new command: target 0 of it can be confirmed again.
  SupervisorInput next = AtTarget(0.99, 0.0, 0.0);
  next.target.command_id = 2;
  EXPECT_TRUE(sup.Step(next).arrived);
}

TEST(SupervisorTest, NothingWithoutATarget) {
  Supervisor sup(SupervisorParams{});
  SupervisorInput in;
  in.mode = MotionMode::kVelocity;
  const SupervisorDecision d = sup.Step(in);
  EXPECT_FALSE(d.arrived || d.abort);
}

}  // namespace
}  // namespace diffctl
