// Motion that a live client keeps alive: a velocity command renewed again and
// again (as the command watchdog asks, and as the page's pad does) must drive
// as the same command sent once, and a noisy follow_path must drive as fast
// as the clean one. Lockstep, the chapter's robot on the dynamic plant.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

// Records the duties, the true heading and the planner's mode of each cycle.
struct Trace : CycleSink {
  std::vector<double> t, duty_l, duty_r, heading, true_y;
  std::vector<MotionMode> mode;
  void OnCycle(const CycleRecord& r, const Pose2& truth, double) override {
    t.push_back(r.t_s);
    duty_l.push_back(r.duty_pct.left);
    duty_r.push_back(r.duty_pct.right);
    heading.push_back(truth.h);
    true_y.push_back(truth.y);
    mode.push_back(r.mode);
  }
  // Cycles whose duty has the opposite sign of the cycle before (|duty| > 1 %).
  int SignFlips(const std::vector<double>& duty) const {
    int flips = 0;
    double last = 0.0;
    for (double d : duty) {
      if (std::abs(d) < 1.0) continue;
      if (last * d < 0.0) ++flips;
      last = d;
    }
    return flips;
  }
  double HeadingAt(double t_s) const {
    for (std::size_t k = 0; k < t.size(); ++k) {
      if (t[k] >= t_s - 1e-9) return heading[k];
    }
    return NAN;
  }
};

Trace RunVelocity(double renew_every_s) {
  std::string text =
      "config: profiles/rac.yaml\nduration: 2.1\nplant: {model: dynamic}\ncommands:\n"
      "  - {t: 0.0, cmd: set_velocity, v: 0.2, angle: 1.8}\n";
  if (renew_every_s > 0.0) {
    for (double t = renew_every_s; t < 2.05; t += renew_every_s) {
      text += "  - {t: " + std::to_string(t) + ", cmd: set_velocity, v: 0.2, angle: 1.8}\n";
    }
  }
  Trace trace;
  RunLockstep(LoadScenarioText(text, "renewal.yaml", kRoot), &trace);
  return trace;
}

TEST(RenewalTest, RenewedSetVelocityDrivesAsTheCommandSentOnce) {
  const Trace once = RunVelocity(0.0);
  const Trace renewed = RunVelocity(0.2);
  const double h_once = once.HeadingAt(2.0), h_renewed = renewed.HeadingAt(2.0);
  // Sent once, the robot has turned to ψ = 1.8 rad by 2 s (±0.1 rad of tracking).
  EXPECT_NEAR(h_once, 1.8, 0.1);
  // Renewed every 0.2 s: the same heading within 2 %.
  EXPECT_NEAR(h_renewed, h_once, 0.02 * std::abs(h_once));
  // And no chatter: no more duty sign changes than the single command's (the
  // left wheel turns back once, when the turn in place ends and the drive starts).
  EXPECT_LE(renewed.SignFlips(renewed.duty_l), once.SignFlips(once.duty_l));
  EXPECT_LE(renewed.SignFlips(renewed.duty_r), once.SignFlips(once.duty_r));
  EXPECT_LE(once.SignFlips(once.duty_l), 2);
}

// A 4 m line of points 2 cm apart (x from −2 to 2 m), with σ = 1 mm of noise (seeded) or none.
std::string LineScenario(double sigma_m) {
  std::string pts;
  unsigned state = 12345;
  auto gauss = [&] {  // Box–Muller on a small LCG: the same points on every machine
    auto uniform = [&] {
      state = state * 1664525u + 1013904223u;
      return (static_cast<double>(state >> 8) + 0.5) / 16777216.0;
    };
    const double u1 = uniform(), u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * M_PI * u2);
  };
  for (int i = 0; i <= 200; ++i) {
    const double x = -2.0 + 0.02 * i + sigma_m * gauss(), y = sigma_m * gauss();
    pts += (i > 0 ? ", [" : "[") + std::to_string(x) + ", " + std::to_string(y) + "]";
  }
  return "config: profiles/rac.yaml\nduration: 30\nplant: {model: dynamic, perfect_state: true, initial_pose: [-2.0, 0.0, 0.0]}\n"
         "commands:\n  - {t: 0.0, cmd: follow_path, v: 0.3, points: [" +
         pts + "]}\n";
}

// When the planner has finished the path (it holds at its end), or NaN.
double PathDoneAt(const Trace& trace) {
  for (std::size_t k = 1; k < trace.t.size(); ++k) {
    if (trace.mode[k - 1] == MotionMode::kPath && trace.mode[k] != MotionMode::kPath) {
      return trace.t[k];
    }
  }
  return NAN;
}

TEST(RenewalTest, NoisyPathDrivesAsFastAsTheCleanOne) {
  Trace clean, noisy;
  const RunSummary s_clean = RunLockstep(LoadScenarioText(LineScenario(0.0), "clean.yaml", kRoot), &clean);
  const RunSummary s_noisy = RunLockstep(LoadScenarioText(LineScenario(0.001), "noisy.yaml", kRoot), &noisy);
  const double t_clean = PathDoneAt(clean), t_noisy = PathDoneAt(noisy);
  ASSERT_TRUE(std::isfinite(t_clean));
  ASSERT_TRUE(std::isfinite(t_noisy)) << "the noisy path is unfinished after 30 s";
  // 4 m at 0.3 m/s with its ramps: about 14 s.
  EXPECT_NEAR(t_clean, 4.0 / 0.3, 2.0);
  EXPECT_LE(t_noisy, 1.1 * t_clean);
  // The robot stays within 2 mm of the true line y = 0 once on it (after
  // the first 0.2 m, where the law absorbs the start's offset).
  double worst = 0.0;
  for (std::size_t k = 0; k < noisy.t.size(); ++k) {
    if (noisy.mode[k] == MotionMode::kPath && noisy.t[k] > 1.5) worst = std::max(worst, std::abs(noisy.true_y[k]));
  }
  EXPECT_LE(worst, 0.002);
  EXPECT_EQ(s_clean.commands_rejected, 0);
  EXPECT_EQ(s_noisy.commands_rejected, 0);
}

}  // namespace
}  // namespace diffctl
