// The complete cycle on the dynamic plant (encoders → EKF → planner → law →
// MRAC → duty → motors), in lockstep: safety properties that hold whatever
// the tuning, with bounds taken from the motor model (docs/math.md §4).
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

class DutySink : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2&, double) override { rows.push_back(r); }
  std::vector<CycleRecord> rows;
};

Scenario Rac(const std::string& body) {
  return LoadScenarioText(
      "config: profiles/rac.yaml\nplant: {model: dynamic}\nvision: {enabled: false}\n" + body,
      "dynamic.yaml", kRoot);
}

TEST(DynamicTest, SetPointArrivesAndHolds) {
  // Odometry alone with exact wheels: the estimate is off by the encoder
  // quantisation only (one count is 2.07e−5 m, the heading ≤ one count over
  // the track), so the robot holds within ~0.4 mm of the target plus what
  // the law leaves; 1 mm bounds both.
  const RunSummary r = RunLockstep(
      Rac("duration: 20\ncommands:\n  - {t: 0, cmd: set_point, x: 1.0, y: 0.5}\n"), nullptr);
  EXPECT_EQ(r.final_mode, "hold");
  EXPECT_EQ(r.arrivals, 1);
  EXPECT_LT(r.final_position_error_m, 1e-3);
  EXPECT_GT(r.adapted_cycles, 0);
  EXPECT_EQ(r.nonfinite_warnings, 0);
}

TEST(DynamicTest, DutyAndCurrentStayWithinTheirLimitsUnderRandomCommands) {
  // Seeded random velocity commands, up to the limits, every 0.5 s: the duty
  // never leaves [−100, 100] % and the motor current never exceeds the
  // driver's limit I_max = 0.4 A (docs/math.md §4).
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> v(-0.5, 0.5), w(-6.0, 6.0), a(-3.0, 3.0);
  std::string commands = "duration: 20\ncommands:\n";
  for (int k = 0; k < 40; ++k) {
    commands += "  - {t: " + std::to_string(0.5 * k) +
                ", cmd: set_velocity, v: " + std::to_string(v(rng)) +
                ", angle: " + std::to_string(a(rng)) + ", w: " + std::to_string(w(rng)) + "}\n";
  }
  Scenario s = Rac(commands);
  s.params.field = {-1e3, 1e3, -1e3, 1e3};
  DutySink sink;
  const RunSummary r = RunLockstep(s, &sink);
  EXPECT_LE(r.max_abs_duty_pct, 100.0);
  EXPECT_LE(r.max_current_A, s.params.motor.current_limit_A * (1 + 1e-12));
  EXPECT_GT(r.duty_saturated_cycles, 0);  // the commands do ask for more than the motors give
  EXPECT_EQ(r.nonfinite_warnings, 0);
  for (const CycleRecord& row : sink.rows) {
    ASSERT_TRUE(std::isfinite(row.duty_pct.left) && std::isfinite(row.duty_pct.right));
  }
}

TEST(DynamicTest, BlockedWheelSaturatesSafelyAndRecovers) {
  // The left wheel is held for 2 s on the way to a set_point: the duties
  // saturate within their limits, nothing goes non-finite, and once released
  // the robot still arrives.
  Scenario s =
      Rac("duration: 30\ncommands:\n  - {t: 0, cmd: set_point, x: 1.0, y: 0.0}\n"
          "events:\n  - {t: 1.0, duration: 2.0, event: block_wheel, wheel: left}\n");
  const RunSummary r = RunLockstep(s, nullptr);
  EXPECT_LE(r.max_abs_duty_pct, 100.0);
  EXPECT_LE(r.max_current_A, s.params.motor.current_limit_A * (1 + 1e-12));
  EXPECT_GT(r.current_limited_cycles + r.duty_saturated_cycles, 0);
  EXPECT_EQ(r.nonfinite_warnings, 0);
  EXPECT_EQ(r.arrivals, 1);
  EXPECT_EQ(r.final_mode, "hold");
}

TEST(DynamicTest, HaltBringsTheDutyToZeroOnceStopped) {
  Scenario s =
      Rac("duration: 8\ncommands:\n  - {t: 0, cmd: set_velocity, v: 0.3, angle: 0}\n"
          "  - {t: 4, cmd: halt}\n");
  DutySink sink;
  RunLockstep(s, &sink);
  ASSERT_FALSE(sink.rows.empty());
  // Right after the halt the motors brake (duty ≠ 0); at the end, at rest, 0.
  bool braked = false;
  for (const CycleRecord& row : sink.rows) {
    if (row.t_s > 4.0 && row.t_s < 4.2 && row.duty_pct.left != 0.0) braked = true;
  }
  EXPECT_TRUE(braked);
  EXPECT_EQ(sink.rows.back().duty_pct.left, 0.0);
  EXPECT_EQ(sink.rows.back().duty_pct.right, 0.0);
  EXPECT_LT(std::abs(sink.rows.back().measured.v), 1e-3);
}

}  // namespace
}  // namespace diffctl
