// The real-time node on the simulated robot, briefly and on the wall clock:
// the control task runs once a period, every row reaches the log or is
// counted as dropped, commands are played, the robot moves. Assertions are on
// counts with tolerances, never on a single deadline (a shared VM).
#include "runtime/realtime_node.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <string>
#include <vector>

#include "config/scenario.h"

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

}  // namespace
}  // namespace diffctl
