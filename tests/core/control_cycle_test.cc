// The control cycle: no heap allocation, bad numbers made safe, commands
// validated, halt honoured first.
#include "core/control_cycle.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/kinematics.h"
#include "core/odometry.h"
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

// Runs cycles on an ideal unicycle fed with the cycle's (v_d, ω_d); the cycle
// sees it only through quantised encoder counts (no camera here).
struct Loop {
  explicit Loop(const Params& p)
      : params(p), cycle(p), cpr(CountsPerWheelRev(p.encoder, p.motor.gear_ratio)) {
    cycle.Start(pose, Read());
  }
  EncoderReading Read() const {
    // n = floor(φ · CPR / 2π) of the true wheel angles.
    auto count = [&](double phi) {
      return static_cast<std::int64_t>(std::floor(phi * cpr / kTwoPi));
    };
    return {{count(wheel_angle.left), count(wheel_angle.right)}, t};
  }
  const CycleRecord& Tick(std::span<const Command> commands = {}, bool halt = false,
                          const SupervisorDecision* decision = nullptr) {
    CycleInput in;
    in.t_s = t;
    in.encoders = Read();
    in.commands = commands;
    in.halt = halt;
    in.supervisor = decision;
    in.fixes = fixes;
    const CycleRecord& r = cycle.Step(in);
    truth_at_cycle = pose;
    const double dt = params.controller.period_s;
    const WheelPair<double> rates = WheelRatesFromTwist(params.robot.geometry(), r.desired);
    wheel_angle.left += rates.left * dt;
    wheel_angle.right += rates.right * dt;
    pose = IntegrateUnicycle(pose, r.desired, dt);
    t += dt;
    return r;
  }
  Params params;
  ControlCycle cycle;
  double cpr;
  Pose2 pose;
  Pose2 truth_at_cycle;            // the true pose the last cycle's encoders saw
  std::span<const PoseFix> fixes;  // camera fixes handed to the next cycles
  WheelPair<double> wheel_angle;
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

  // Camera fixes on time, late (fused in the past and re-predicted), far
  // off (gated out, then re-initialising), too old and from the future.
  PoseFix fix[2];
  test::AllocationGuard guard;
  int k_total = 0;
  for (const Command& c : commands) {
    const Command one[] = {c};
    loop.Tick(one);
    for (int k = 0; k < 200; ++k, ++k_total) {
      const SupervisorDecision d = supervisor.Step(loop.cycle.supervisor_input());
      const double t = loop.t;
      const int kind = k_total % 7;
      fix[0] = {t - (kind == 1 ? 0.1 : 0.0), loop.pose};
      fix[1] = {kind == 3 ? t - 100.0 : t + 1.0, {loop.pose.x + 1.0, loop.pose.y, loop.pose.h}};
      loop.fixes = kind == 0 || kind == 1   ? std::span<const PoseFix>(fix, 1)
                   : kind == 3 || kind == 5 ? std::span<const PoseFix>(fix, 2)
                                            : std::span<const PoseFix>{};
      loop.Tick({}, false, &d);
    }
  }
  loop.fixes = {};
  loop.Tick({}, /*halt=*/true);
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(loop.cycle.counters().commands_accepted, 5);
  EXPECT_GT(loop.cycle.ekf().counters().accepted, 100);
  EXPECT_GT(loop.cycle.ekf().counters().too_old + loop.cycle.ekf().counters().from_future, 100);
  EXPECT_EQ(loop.cycle.counters().commands_rejected, 1);
}

TEST(ControlCycleTest, NonFiniteTimeStopsAndCountsThenRecovers) {
  Params p;
  Loop loop(p);
  const Command go[] = {SetVelocity(0.2, 0.0)};
  loop.Tick(go);
  for (int k = 0; k < 20; ++k) loop.Tick();
  const double t_good = loop.t;
  loop.t = std::numeric_limits<double>::quiet_NaN();  // a broken clock
  const CycleRecord& bad = loop.Tick();
  EXPECT_TRUE(bad.fault);
  EXPECT_EQ(bad.desired.v, 0.0);
  EXPECT_EQ(bad.desired.w, 0.0);
  EXPECT_EQ(loop.cycle.counters().nonfinite_warnings, 1);
  // The next cycle with a good time is clean and moving again.
  loop.t = t_good + p.controller.period_s;
  const CycleRecord& good = loop.Tick();
  EXPECT_FALSE(good.fault);
  EXPECT_TRUE(std::isfinite(good.desired.v));
  EXPECT_GT(good.desired.v, 0.0);
}

TEST(ControlCycleTest, RunsOnTheEstimateFromTheEncoders) {
  // Odometry alone on an ideal robot: the estimate differs from the truth only
  // by the count quantisation. A count is 2πR/CPR_w = 2.07e−5 m; the heading
  // error is bounded by two counts over the track, 2·2.07e−5/0.07 = 5.9e−4 rad
  // (counts are accumulated, so it does not grow), so after ~1 m the position
  // error stays within 1 m·5.9e−4 + a few counts ≈ 0.7 mm.
  Params p;
  Loop loop(p);
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {0.8, 0.5, 0.0, false, 0.0};
  const Command one[] = {point};
  loop.Tick(one);
  double worst = 0.0;
  for (int k = 0; k < 400; ++k) {
    const CycleRecord& r = loop.Tick();
    worst = std::max(worst, std::hypot(r.estimate.x - loop.truth_at_cycle.x,
                                       r.estimate.y - loop.truth_at_cycle.y));
    EXPECT_TRUE(r.has_covariance);
    EXPECT_GE(r.covariance[0], 0.0);
  }
  EXPECT_LT(worst, 7e-4);
  EXPECT_GT(worst, 0.0);  // it is an estimate, not the truth
  EXPECT_LT(std::hypot(loop.pose.x - 0.8, loop.pose.y - 0.5), 2e-3);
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
  // A ghost at v_max with wheels that cannot reach it: 0.5 m/s needs
  // 0.5/0.025 = 20 rad/s of each wheel, the limit is 12 rad/s, so the law's
  // output is cut every cycle; every output must keep |v| ≤ v_max,
  // |ω| ≤ ω_max and each wheel ≤ wheel_speed_max.
  p.planner.speed_mps = p.limits.v_max_mps;
  p.limits.wheel_speed_max_radps = 12.0;
  Loop loop(p);
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {2.0, 1.5, 0.0, false, 0.0};
  const Command one[] = {point};
  loop.Tick(one);
  const DriveGeometry g = p.robot.geometry();
  for (int k = 0; k < 300; ++k) {
    const CycleRecord& r = loop.Tick();
    EXPECT_LE(std::abs(r.desired.v), p.limits.v_max_mps + 1e-12);
    EXPECT_LE(std::abs(r.desired.w), p.limits.w_max_radps + 1e-12);
    const WheelPair<double> wheels = WheelRatesFromTwist(g, r.desired);
    EXPECT_LE(std::abs(wheels.left), p.limits.wheel_speed_max_radps * (1 + 1e-12));
    EXPECT_LE(std::abs(wheels.right), p.limits.wheel_speed_max_radps * (1 + 1e-12));
  }
  EXPECT_GT(loop.cycle.counters().saturated_cycles, 0);
}

}  // namespace
}  // namespace diffctl
