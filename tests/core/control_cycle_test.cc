// The control cycle: no heap allocation, bad numbers made safe, commands
// validated, halt honoured first.
#include "core/control_cycle.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/kinematics.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

Command SetVelocity(double v, double angle) {
  Command c;
  c.type = CommandType::kSetVelocity;
  c.v_mps = v;
  c.angle_rad = angle;
  return c;
}

// Runs cycles on an ideal unicycle fed with the cycle's (v_d, ω_d).
struct Loop {
  explicit Loop(const Params& p) : params(p), cycle(p) {}
  const CycleRecord& Tick(std::span<const Command> commands = {}, bool halt = false,
                          const SupervisorDecision* decision = nullptr) {
    CycleInput in;
    in.t_s = t;
    in.pose = pose;
    in.commands = commands;
    in.halt = halt;
    in.supervisor = decision;
    const CycleRecord& r = cycle.Step(in);
    pose = IntegrateUnicycle(pose, r.desired, params.controller.period_s);
    t += params.controller.period_s;
    return r;
  }
  Params params;
  ControlCycle cycle;
  Pose2 pose;
  double t = 0.0;
};

TEST(ControlCycleTest, NoHeapAllocationInAnyCommandOrCycle) {
  Params p;
  Loop loop(p);
  const std::vector<Waypoint> square{{1, 0, 0, false, 0}, {1, 1, 0, false, 0}, {0, 1, 0, true, 0}};
  std::vector<Waypoint> path;
  for (int i = 0; i <= 400; ++i) {
    const double a = 2.0 * kPi * i / 400;
    path.push_back({0.5 * std::sin(a), 0.5 * (1.0 - std::cos(a)), 0.0, false, 0.0});
  }
  Command trajectory;
  trajectory.type = CommandType::kSetTrajectory;
  trajectory.points = square;
  Command follow;
  follow.type = CommandType::kFollowPath;
  follow.v_mps = 0.2;
  follow.points = path;
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {0.3, -0.2, 1.0, true, 0.0};
  Command spin;
  spin.type = CommandType::kSetAngularVelocity;
  spin.w_radps = 1.0;
  Command bad = SetVelocity(99.0, 0.0);
  const Command commands[] = {SetVelocity(0.2, 0.0), spin, point, trajectory, follow, bad};
  Supervisor supervisor(p.supervisor);

  test::AllocationGuard guard;
  for (const Command& c : commands) {
    const Command one[] = {c};
    loop.Tick(one);
    for (int k = 0; k < 200; ++k) {
      const SupervisorDecision d = supervisor.Step(loop.cycle.supervisor_input());
      loop.Tick({}, false, &d);
    }
  }
  loop.Tick({}, /*halt=*/true);
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(loop.cycle.counters().commands_accepted, 5);
  EXPECT_EQ(loop.cycle.counters().commands_rejected, 1);
}

TEST(ControlCycleTest, NonFinitePoseStopsAndCountsThenRecovers) {
  Params p;
  Loop loop(p);
  const Command go[] = {SetVelocity(0.2, 0.0)};
  loop.Tick(go);
  for (int k = 0; k < 20; ++k) loop.Tick();
  const Pose2 before = loop.pose;
  loop.pose.x = std::numeric_limits<double>::quiet_NaN();
  const CycleRecord& bad = loop.Tick();
  EXPECT_TRUE(bad.fault);
  EXPECT_EQ(bad.desired.v, 0.0);
  EXPECT_EQ(bad.desired.w, 0.0);
  EXPECT_EQ(loop.cycle.counters().nonfinite_warnings, 1);
  // The next cycle with a good pose is clean and moving again.
  loop.pose = before;
  const CycleRecord& good = loop.Tick();
  EXPECT_FALSE(good.fault);
  EXPECT_TRUE(std::isfinite(good.desired.v));
  EXPECT_GT(good.desired.v, 0.0);
}

TEST(ControlCycleTest, InvalidCommandIsRejectedAndTheOldOneGoesOn) {
  Params p;
  Loop loop(p);
  const Command go[] = {SetVelocity(0.2, 0.0)};
  loop.Tick(go);
  for (int k = 0; k < 30; ++k) loop.Tick();
  Command nan_velocity = SetVelocity(std::numeric_limits<double>::quiet_NaN(), 0.0);
  const Command bad[] = {nan_velocity};
  const CycleRecord& r = loop.Tick(bad);
  EXPECT_EQ(loop.cycle.counters().commands_rejected, 1);
  EXPECT_NE(loop.cycle.last_rejection().view().find("set_velocity"), std::string_view::npos);
  EXPECT_EQ(r.mode, MotionMode::kVelocity);
  EXPECT_TRUE(test::Near(r.reference.twist.v, 0.2, {.abs = 1e-12}));
}

TEST(ControlCycleTest, HaltFlagWinsAndStopsAtOnce) {
  Params p;
  Loop loop(p);
  const Command go[] = {SetVelocity(0.2, 0.0)};
  loop.Tick(go);
  for (int k = 0; k < 30; ++k) loop.Tick();
  const CycleRecord& r = loop.Tick({}, /*halt=*/true);
  EXPECT_EQ(r.mode, MotionMode::kHalted);
  EXPECT_EQ(r.desired.v, 0.0);
  EXPECT_EQ(r.desired.w, 0.0);
  EXPECT_FALSE(r.reference.track);
}

TEST(ControlCycleTest, OutputsRespectTheLimits) {
  Params p;
  Loop loop(p);
  // A reference that starts far away makes the law ask for a lot: the cycle
  // must still keep |v| ≤ v_max, |ω| ≤ ω_max and each wheel ≤ wheel_speed_max.
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {2.0, 1.5, 0.0, false, 0.0};
  const Command one[] = {point};
  loop.Tick(one);
  loop.pose = {-2.0, -1.5, 2.5};  // the robot was carried off
  const DriveGeometry g = p.robot.geometry();
  for (int k = 0; k < 300; ++k) {
    const CycleRecord& r = loop.Tick();
    EXPECT_LE(std::abs(r.desired.v), p.limits.v_max_mps + 1e-12);
    EXPECT_LE(std::abs(r.desired.w), p.limits.w_max_radps + 1e-12);
    const WheelPair<double> wheels = WheelRatesFromTwist(g, r.desired);
    EXPECT_LE(std::abs(wheels.left), p.limits.wheel_speed_max_radps * (1 + 1e-12));
    EXPECT_LE(std::abs(wheels.right), p.limits.wheel_speed_max_radps * (1 + 1e-12));
  }
}

}  // namespace
}  // namespace diffctl
