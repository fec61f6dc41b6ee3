// The command watchdog (supervisor.command_timeout): a watched velocity command (from a live
// client) not renewed within supervisor.command_timeout halts the robot with
// the reason kWatchdog; scripted commands, other motion commands and a
// timeout of 0 are not watched. Simulated time: one cycle every period.
#include <gtest/gtest.h>

#include <vector>

#include "core/control_cycle.h"

namespace diffctl {
namespace {

Command Velocity(bool watched, CommandType type = CommandType::kSetVelocity) {
  Command c;
  c.type = type;
  c.v_mps = 0.2;
  c.w_radps = 0.5;
  c.watchdog = watched;
  return c;
}

// Steps the cycle (robot standing still) from t to t_end, handing `at` its
// command at the first cycle at or after its time; returns the cycle's
// records.
struct Cycles {
  explicit Cycles(const Params& p) : params(p), cycle(p) { cycle.Start({}, {{0, 0}, 0.0}); }
  const CycleRecord& Tick(std::span<const Command> commands = {}) {
    CycleInput in;
    in.t_s = t;
    in.encoders = {{0, 0}, t};
    in.commands = commands;
    const CycleRecord& r = cycle.Step(in);
    t += params.controller.period_s;
    return r;
  }
  Params params;
  ControlCycle cycle;
  double t = 0.0;
};

TEST(WatchdogTest, UnrenewedWatchedVelocityHaltsAfterTheTimeout) {
  Params p;  // command_timeout 0.5 s, period 0.052 s
  Cycles run(p);
  const Command c = Velocity(true);
  run.Tick({&c, 1});  // t = 0
  double halted_at = -1.0;
  while (run.t < 2.0) {
    const double t = run.t;
    const CycleRecord& r = run.Tick();
    if (r.mode == MotionMode::kHalted) {
      halted_at = t;
      EXPECT_EQ(r.halt_reason, HaltReason::kWatchdog);
      break;
    }
    EXPECT_EQ(r.mode, MotionMode::kVelocity) << "t " << t;
  }
  // The first cycle after 0.5 s: 10 × 0.052 = 0.52 s.
  EXPECT_NEAR(halted_at, 0.52, 1e-9);
  EXPECT_EQ(run.cycle.counters().watchdog_stops, 1);
}

TEST(WatchdogTest, RenewalKeepsItGoing) {
  Params p;
  Cycles run(p);
  const Command c = Velocity(true);
  for (int k = 0; k < 60; ++k) {  // renewed every 0.416 s (8 cycles) for 3.1 s
    const CycleRecord& r = k % 8 == 0 ? run.Tick({&c, 1}) : run.Tick();
    EXPECT_EQ(r.mode, MotionMode::kVelocity) << "cycle " << k;
  }
  EXPECT_EQ(run.cycle.counters().watchdog_stops, 0);
}

TEST(WatchdogTest, AngularVelocityIsWatchedToo) {
  Params p;
  Cycles run(p);
  const Command c = Velocity(true, CommandType::kSetAngularVelocity);
  run.Tick({&c, 1});
  for (int k = 0; k < 12; ++k) run.Tick();
  EXPECT_EQ(run.cycle.record().mode, MotionMode::kHalted);
  EXPECT_EQ(run.cycle.record().halt_reason, HaltReason::kWatchdog);
}

TEST(WatchdogTest, UnwatchedCommandsAndTimeoutZeroAreNotWatched) {
  {
    Params p;
    Cycles run(p);
    const Command c = Velocity(false);  // a script's command
    run.Tick({&c, 1});
    for (int k = 0; k < 40; ++k) EXPECT_EQ(run.Tick().mode, MotionMode::kVelocity);
  }
  {
    Params p;
    p.supervisor.command_timeout_s = 0.0;  // off
    Cycles run(p);
    const Command c = Velocity(true);
    run.Tick({&c, 1});
    for (int k = 0; k < 40; ++k) EXPECT_EQ(run.Tick().mode, MotionMode::kVelocity);
  }
}

TEST(WatchdogTest, AnotherMotionCommandEndsTheLease) {
  Params p;
  Cycles run(p);
  const Command v = Velocity(true);
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {1.0, 0.0, 0.0, false, 0.0};
  run.Tick({&v, 1});
  run.Tick({&point, 1});
  for (int k = 0; k < 20; ++k) run.Tick();  // 1 s: well past the lease
  EXPECT_NE(run.cycle.record().mode, MotionMode::kHalted);
  EXPECT_EQ(run.cycle.counters().watchdog_stops, 0);
}

TEST(WatchdogTest, HaltFlagCarriesItsReason) {
  Params p;
  Cycles run(p);
  const Command v = Velocity(false);
  run.Tick({&v, 1});
  CycleInput in;
  in.t_s = run.t;
  in.encoders = {{0, 0}, run.t};
  in.halt = true;
  in.halt_reason = HaltReason::kOverruns;
  EXPECT_EQ(run.cycle.Step(in).halt_reason, HaltReason::kOverruns);
  EXPECT_STREQ(HaltReasonName(HaltReason::kOverruns),
               "control-task overruns (runtime.overrun_policy: halt)");
}

}  // namespace
}  // namespace diffctl
