// The real-time node on the simulated robot, briefly and on the wall clock:
// the control task runs once a period, every row reaches the log or is
// counted as dropped, commands are played, the robot moves. Assertions are on
// counts with tolerances, never on a single deadline (a shared VM).
#include "runtime/realtime_node.h"

#include <gtest/gtest.h>

#include <atomic>
#include <memory>
#include <optional>
#include <cmath>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "config/scenario.h"
#include "tests/core/alloc_guard.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

class CountingSink : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2&, double) override { t.push_back(r.t_s); }
  std::vector<double> t;
};

TEST(RealtimeNodeTest, ControlRunsEveryPeriodAndEveryRowIsAccountedFor) {
  const Scenario s = LoadScenarioText(
      "config: profiles/rac.yaml\nplant: {model: dynamic}\n"
      "commands:\n  - {t: 0.1, cmd: set_velocity, v: 0.2, angle: 0}\n",
      "rt.yaml", kRoot);
  CountingSink sink;
  std::atomic<bool> stop{false};
  int statuses = 0;
  const NodeSummary sum = RunRealtimeNode(s, 1.5, &sink, stop, [&](const NodeStatus&) { ++statuses; });
  const double expected = 1.5 / s.params.controller.period_s;  // 28.8 periods
  EXPECT_GT(sum.cycles, 0.8 * expected);
  EXPECT_LT(sum.cycles, 1.2 * expected + 1);
  EXPECT_EQ(sum.control.activations, sum.cycles);
  EXPECT_EQ(sum.log_rows + sum.log_dropped, sum.cycles);
  EXPECT_EQ(static_cast<std::int64_t>(sink.t.size()), sum.log_rows);
  // Each cycle is stamped with its activation's time on the grid t0 + k·T
  // (not its wake-up's): the planner and the law step by whole periods.
  const double period = s.params.controller.period_s;
  for (const double t : sink.t) EXPECT_NEAR(t / period, std::round(t / period), 1e-9) << t;
  // Rows in order, one period apart unless an overrun skipped activations.
  int gaps = 0;
  for (std::size_t k = 1; k < sink.t.size(); ++k) {
    const double dt = sink.t[k] - sink.t[k - 1];
    EXPECT_GT(dt, 0.0);
    if (dt > 1.5 * s.params.controller.period_s) ++gaps;
  }
  EXPECT_LE(gaps, sum.control.overruns);
  EXPECT_EQ(sum.commands_sent, 1);
  EXPECT_EQ(sum.commands_accepted, 1);
  EXPECT_EQ(sum.final_mode, "velocity");
  EXPECT_GT(sum.final_truth.x, 0.05);  // it drove off along +x
  EXPECT_GE(statuses, 1);
  EXPECT_GT(sum.physics.activations, 1000);  // 1 kHz for 1.5 s, give or take the VM
}

TEST(RealtimeNodeTest, StopsWhenAsked) {
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\n", "rt.yaml", kRoot);
  std::atomic<bool> stop{true};  // already asked: returns after the first wait
  const NodeSummary sum = RunRealtimeNode(s, 0.0, nullptr, stop);
  EXPECT_LT(sum.wall_s, 1.0);
  EXPECT_EQ(sum.final_mode, "idle");
}

// The overrun policy inside the node: cycles 10–15 are made to last 2.5
// periods. With `halt` after 3 in a row the robot is halted (the flag set by
// the control task's policy, honoured at the next cycle); with `warn` it goes
// on. The sleeps make the overruns (each is certain, whatever the VM does);
// nothing waits on them for ordering.
Scenario OverrunScenario(const char* policy) {
  return LoadScenarioText(
      std::string("config: profiles/rac.yaml\ncontroller: {period: 0.02}\n"
                  "runtime: {overrun_policy: ") + policy + ", overrun_halt_after: 3}\n"
                  "commands:\n  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 0}\n",
      "overrun.yaml", kRoot);
}

NodeHooks SlowCycles() {
  NodeHooks hooks;
  hooks.after_cycle = [](std::int64_t n) {
    if (n >= 10 && n < 16) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  };
  return hooks;
}

TEST(RealtimeNodeTest, OverrunPolicyHaltHaltsTheRobot) {
  const Scenario s = OverrunScenario("halt");
  const NodeHooks hooks = SlowCycles();
  std::atomic<bool> stop{false};
  const NodeSummary sum = RunRealtimeNode(s, 1.0, nullptr, stop, {}, &hooks);
  EXPECT_TRUE(sum.halted_by_overruns);
  EXPECT_GE(sum.control.overruns, 3);
  EXPECT_GE(sum.control.max_consecutive_overruns, 3);
  EXPECT_GE(sum.control.skipped, 3);  // each 50 ms cycle skipped at least 1 activation of 20 ms
  EXPECT_EQ(sum.final_mode, "halted");
}

TEST(RealtimeNodeTest, OverrunPolicyWarnOnlyCounts) {
  const Scenario s = OverrunScenario("warn");
  const NodeHooks hooks = SlowCycles();
  std::atomic<bool> stop{false};
  const NodeSummary sum = RunRealtimeNode(s, 1.0, nullptr, stop, {}, &hooks);
  EXPECT_FALSE(sum.halted_by_overruns);
  EXPECT_GE(sum.control.overruns, 6);
  EXPECT_EQ(sum.final_mode, "velocity");
}

// Events are played on the physics task at their times: the robot, standing
// still, is kidnapped at 0.3 s and is found where it was put.
TEST(RealtimeNodeTest, ScenarioEventsArePlayed) {
  const Scenario s = LoadScenarioText(
      "config: profiles/rac.yaml\n"
      "events:\n  - {t: 0.3, event: kidnap, pose: [0.5, 0.2, 1.0]}\n"
      "  - {t: 0.4, duration: 0.2, event: push, force: [0.0, 0.0]}\n",
      "events.yaml", kRoot);
  std::atomic<bool> stop{false};
  const NodeSummary sum = RunRealtimeNode(s, 1.0, nullptr, stop);
  EXPECT_EQ(sum.events_applied, 2);
  EXPECT_NEAR(sum.final_truth.x, 0.5, 1e-3);
  EXPECT_NEAR(sum.final_truth.y, 0.2, 1e-3);
  EXPECT_NEAR(sum.final_truth.h, 1.0, 1e-3);
}

TEST(RealtimeNodeTest, KinematicPlantIsNotedAsLockstepOnly) {
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\nplant: {model: kinematic}\n",
                                      "kin.yaml", kRoot);
  std::atomic<bool> stop{true};
  const NodeSummary sum = RunRealtimeNode(s, 0.0, nullptr, stop);
  bool noted = false;
  for (const std::string& m : sum.messages) noted |= m.find("plant.model: kinematic") != std::string::npos;
  EXPECT_TRUE(noted);
}

// The port's halt: whatever the interleaving with the control task, a halt
// after a command wins over it, and a command after a halt wins over the
// halt (commands queued before a halt are dropped, never applied after it).
TEST(RealtimeNodeTest, PortHaltOrdersWithCommands) {
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\n", "port.yaml", kRoot);
  Command v;
  v.type = CommandType::kSetVelocity;
  v.v_mps = 0.1;
  Command point;
  point.type = CommandType::kSetPoint;
  point.target = {0.3, 0.0, 0.0, false, 0.0};
  for (int order = 0; order < 3; ++order) {
    std::atomic<bool> stop{false};
    NodeHooks hooks;
    bool submitted = true;
    hooks.on_started = [&](NodePort& port) {
      if (order == 0) {  // velocity, then halt: halted
        submitted &= port.Submit(v, {}, 1);
        port.Halt(1);
      } else if (order == 1) {  // halt, then a point: going to the point
        port.Halt(1);
        submitted &= port.Submit(point, {}, 1);
      } else {  // velocity, halt, point: going to the point, the velocity never applied after the halt
        submitted &= port.Submit(v, {}, 1);
        port.Halt(1);
        submitted &= port.Submit(point, {}, 1);
      }
    };
    const NodeSummary sum = RunRealtimeNode(s, 0.5, nullptr, stop, {}, &hooks);
    EXPECT_TRUE(submitted);
    EXPECT_EQ(sum.final_mode, order == 0 ? "halted" : "point") << "order " << order;
    EXPECT_GE(sum.command_latency.count(), order == 2 ? 2 : 1);
  }
}

// Point lists are copied into the port's prepared slots: the caller's storage
// may go at once; more points than planner.max_trajectory_points are refused.
TEST(RealtimeNodeTest, PortCopiesPointsAndRefusesTooMany) {
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\n", "port.yaml", kRoot);
  std::atomic<bool> stop{false};
  NodeHooks hooks;
  bool accepted = false, refused = false;
  hooks.on_started = [&](NodePort& port) {
    {
      std::vector<Waypoint> points = {{0.2, 0.0, 0.0, false, 0.0}, {0.2, 0.2, 0.0, false, 0.0}};
      Command c;
      c.type = CommandType::kSetTrajectory;
      accepted = port.Submit(c, points, 1);
      points.assign(points.size(), Waypoint{9.0, 9.0, 0.0, false, 0.0});  // overwritten at once
    }
    const std::vector<Waypoint> many(
        static_cast<std::size_t>(port.params().planner.max_trajectory_points) + 1);
    Command c;
    c.type = CommandType::kSetTrajectory;
    refused = !port.Submit(c, many, 1);
  };
  const NodeSummary sum = RunRealtimeNode(s, 0.4, nullptr, stop, {}, &hooks);
  EXPECT_TRUE(accepted);
  EXPECT_TRUE(refused);
  EXPECT_EQ(sum.commands_accepted, 1);
  EXPECT_EQ(sum.commands_rejected, 0);  // (9, 9) is off the field: it would have been rejected
  EXPECT_EQ(sum.final_mode, "trajectory");
}

// The control task never allocates: counted on its own thread from cycle 5
// to cycle 40 while a client thread feeds it commands through the port
// (velocity, a follow_path with points, a set_point, halts) and the log task
// takes its rows.
TEST(RealtimeNodeTest, ControlTaskNeverAllocates) {
  const Scenario s = LoadScenarioText("config: profiles/rac.yaml\n", "alloc.yaml", kRoot);
  std::unique_ptr<test::AllocationGuard> guard;  // made and read on the control thread
  std::atomic<int> allocations{-1};
  std::atomic<bool> stop{false}, client_done{false};
  std::thread client;
  NodeHooks hooks;
  hooks.after_cycle = [&](std::int64_t n) {
    if (n == 5) guard = std::make_unique<test::AllocationGuard>();  // (this one allocation is before the guard counts)
    if (n == 40 && guard) allocations.store(guard->count_this_thread());
  };
  hooks.on_started = [&](NodePort& port) {
    client = std::thread([&port, &client_done] {
      std::vector<Waypoint> path;
      for (int i = 0; i < 50; ++i) path.push_back({0.01 * i, 0.002 * i, 0.0, false, 0.0});
      for (int k = 0; k < 30; ++k) {
        Command c;
        if (k % 3 == 0) {
          c.type = CommandType::kSetVelocity;
          c.v_mps = 0.1;
        } else if (k % 3 == 1) {
          c.type = CommandType::kFollowPath;
          c.v_mps = 0.2;
        } else {
          c.type = CommandType::kSetPoint;
          c.target = {0.3, 0.1, 0.0, false, 0.0};
        }
        port.Submit(c, c.type == CommandType::kFollowPath ? std::span<const Waypoint>(path)
                                                           : std::span<const Waypoint>(),
                    1);
        if (k % 10 == 9) port.Halt(1);
        std::this_thread::sleep_for(std::chrono::milliseconds(40));
      }
      client_done.store(true);
    });
  };
  CountingSink sink;
  const NodeSummary sum = RunRealtimeNode(s, 2.6, &sink, stop, {}, &hooks);
  client.join();
  EXPECT_TRUE(client_done.load());
  EXPECT_GE(sum.cycles, 41);
  EXPECT_GE(sum.commands_from_port + sum.commands_discarded, 20);
  EXPECT_EQ(allocations.load(), 0);
}

}  // namespace
}  // namespace diffctl
