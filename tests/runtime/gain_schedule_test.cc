// Bandwidth gains in the whole loop (docs/tuning.md): the lateral error decays the
// same way at every speed and as ω_n, ζ say; the derived gains of the
// chapter's robot and of R0 take a 10 cm / 0.3 rad step without holding the
// drive in saturation; and the targets of scenarios/bench/step_offset.yaml.
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "core/types.h"
#include "runtime/lockstep.h"
#include "runtime/tuning.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

// The robot's offset from a reference on the +x axis, one sample a cycle.
class OffsetSink : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2& truth, double) override {
    t.push_back(r.t_s);
    y.push_back(truth.y);
  }
  std::vector<double> t, y;
};

// R0 on the ideal plant with the true pose, following the x axis at v; at
// t = 1 s, the ghost at speed long since, the robot is put 5 mm to the left
// of it (a `kidnap` to where the ghost is, x_g = v(1 − v/2A_r) with R0's
// A_r = 4 m/s²): a small step, the law stays linear and nothing saturates.
// The samples start at the step.
constexpr double kStepAt_s = 1.0;
OffsetSink RunOffset(double v, const std::string& gains) {
  const double x_ghost = v * (kStepAt_s - v / (2.0 * 4.0));
  const std::string text =
      "duration: 2.5\nconfig: profiles/r0.yaml\ncontroller: " + gains +
      "\nplant: {model: kinematic, perfect_state: true}\n"
      "commands:\n  - {t: 0, cmd: follow_path, v: " + std::to_string(v) +
      ", points: [[0, 0], [2.5, 0]]}\nevents:\n  - {t: " + std::to_string(kStepAt_s) +
      ", event: kidnap, pose: [" + std::to_string(x_ghost) + ", 0.005, 0]}\n";
  OffsetSink sink;
  const RunSummary s = RunLockstep(LoadScenarioText(text, "offset.yaml", kRoot), &sink);
  EXPECT_EQ(s.saturated_cycles, 0) << v;
  OffsetSink after;
  for (std::size_t k = 0; k < sink.t.size(); ++k) {
    if (sink.t[k] < kStepAt_s - 1e-9) continue;
    after.t.push_back(sink.t[k] - kStepAt_s);
    after.y.push_back(sink.y[k]);
  }
  return after;
}

// Largest |y_a(t) − y_b(t)| relative to y₀, over the samples both have.
double LargestDifference(const OffsetSink& a, const OffsetSink& b) {
  double worst = 0.0;
  for (std::size_t k = 0; k < std::min(a.y.size(), b.y.size()); ++k) {
    worst = std::max(worst, std::abs(a.y[k] - b.y[k]) / 0.005);
  }
  return worst;
}

TEST(GainScheduleTest, LateralDecayIsTheSameAtEverySpeedAndMatchesOmegaNZeta) {
  // Bandwidth gains, ω_n = 4 rad/s, ζ = 1 (ω_n T = 0.04: close to continuous).
  const std::string bandwidth =
      "{gains: bandwidth, bandwidth: 4, damping: 1, schedule_speed_min: 0.05}";
  const OffsetSink slow = RunOffset(0.1, bandwidth);
  const OffsetSink mid = RunOffset(0.3, bandwidth);
  const OffsetSink fast = RunOffset(0.5, bandwidth);
  EXPECT_LT(LargestDifference(slow, mid), 0.05);
  EXPECT_LT(LargestDifference(fast, mid), 0.05);
  // And the critically damped closed form of docs/math.md §2, y = y₀(1 + ω_n t)e^{−ω_n t}.
  double worst = 0.0;
  for (const OffsetSink* run : {&slow, &mid, &fast}) {
    for (std::size_t k = 0; k < run->t.size(); ++k) {
      const double t = run->t[k];
      const double expected = 0.005 * (1.0 + 4.0 * t) * std::exp(-4.0 * t);
      worst = std::max(worst, std::abs(run->y[k] - expected) / 0.005);
    }
  }
  std::printf("bandwidth gains: 0.1 vs 0.3 m/s %.4f, 0.5 vs 0.3 m/s %.4f, vs closed form %.4f (of y0)\n",
              LargestDifference(slow, mid), LargestDifference(fast, mid), worst);
  EXPECT_LT(worst, 0.05);
  // Contrast: manual gains tuned for 0.3 m/s (K_y = ω_n²/v² = 177.8,
  // K_h = 8) are sluggish at 0.1 m/s and underdamped at 0.5 m/s.
  const std::string manual = "{gains: manual, kx: 1.333, ky: 177.78, kh: 8}";
  const OffsetSink manual_mid = RunOffset(0.3, manual);
  EXPECT_LT(LargestDifference(manual_mid, mid), 0.05);  // the same at its design speed
  const double manual_slow = LargestDifference(RunOffset(0.1, manual), manual_mid);
  const double manual_fast = LargestDifference(RunOffset(0.5, manual), manual_mid);
  std::printf("manual gains: 0.1 vs 0.3 m/s %.4f, 0.5 vs 0.3 m/s %.4f (of y0)\n", manual_slow,
              manual_fast);
  EXPECT_GT(manual_slow, 0.2);
  EXPECT_GT(manual_fast, 0.1);
}

// A 10 cm / 0.3 rad step (heading further away) from rest on the dynamic
// plant with the derived (auto) gains, for the chapter's robot and for R0,
// with their camera. The leash is 15 cm so that the robot, 10 cm from the
// path's start, takes the step instead of a lead-in leg to it.
MeasuredStep DynamicStep(const std::string& profile, double v) {
  const std::string text =
      "duration: 12\nconfig: " + profile +
      "\nfield: {x_min: -1, x_max: 5}\nplanner: {leash: 0.15}\n"
      "plant: {model: dynamic, initial_pose: [0, 0.1, 0.3]}\n"
      "commands:\n  - {t: 0, cmd: follow_path, v: " +
      std::to_string(v) + ", points: [[0, 0], [4.5, 0]]}\n";
  return MeasureScenario(LoadScenarioText(text, "step.yaml", kRoot));
}

TEST(GainScheduleTest, DerivedGainsTakeAStepWithoutHoldingTheDriveSaturated) {
  for (const auto& [profile, v] : {std::pair<std::string, double>{"profiles/rac.yaml", 0.3},
                                   std::pair<std::string, double>{"profiles/r0.yaml", 0.3}}) {
    SCOPED_TRACE(profile);
    const MeasuredStep m = DynamicStep(profile, v);
    ASSERT_TRUE(m.tracked);
    std::printf("%s: y0 %.4f m, h0 %.3f rad, settles in %.3f s, overshoot %.2f mm, %lld duty-saturated "
                "cycles\n", profile.c_str(), m.y0_m, m.h0_rad, m.settle_s, 1e3 * m.overshoot_m,
                static_cast<long long>(m.duty_saturated_cycles));
    EXPECT_GT(m.y0_m, 0.09);  // the step was taken (with the camera's noise on the estimate)
    EXPECT_EQ(m.aborts, 0);
    EXPECT_EQ(m.nonfinite_warnings, 0);
    // "Beyond a few cycles": at most 5 cycles of duty clamp.
    EXPECT_LE(m.duty_saturated_cycles, 5);
    // Stable: settled well inside the run, and not overshooting by more than 1 cm.
    EXPECT_LT(m.settle_s, 8.0);
    EXPECT_LT(m.overshoot_m, 0.01);
  }
}

TEST(GainScheduleTest, StepOffsetTargets) {
  // scenarios/bench/step_offset.yaml: R0, ideal plant, auto gains (ω_n = 12).
  const Scenario s = LoadScenarioFile(kRoot + "/scenarios/bench/step_offset.yaml");
  const MeasuredStep m = MeasureScenario(s);
  // The gain-design target: settles within 0.6 s, ≤ 1 mm overshoot, ≤ 9.8 mm RMS over 20 s.
  // (Measured: 0.54 s, 0 mm, 8.32 mm.)
  EXPECT_LE(m.settle_s, 0.6);
  EXPECT_LE(m.overshoot_m, 1e-3);
  EXPECT_LE(m.rms_cross_track_m, 9.8e-3);
  EXPECT_NEAR(m.y0_m, 0.1, 1e-9);
  EXPECT_NEAR(m.h0_rad, 0.3, 1e-9);
}

}  // namespace
}  // namespace diffctl
