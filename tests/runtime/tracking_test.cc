// Precision of the whole loop on the dynamic plant (the tracking targets, as
// deterministic regression tests; the figures themselves are reported by
// `./dev bench`): robot R0, quantised encoders, MRAC, the controller given the
// true pose (plant.perfect_state), the scenarios of scenarios/bench/.
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

RunSummary RunBench(const std::string& file, std::vector<std::string> sets) {
  return RunLockstep(LoadScenarioFile(kRoot + "/scenarios/bench/" + file, sets), nullptr);
}

// θ̂ relative to θ* of a robot whose mass and inertia are `scale` × the model
// (the dampings are the motors', unchanged).
void ExpectThetaNear(const RunSummary& s, double scale, double rel) {
  const double star[4] = {1.5 * scale, 40.0 / 3.0, 0.006 * scale, 0.075};
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR(s.final_theta[i] / star[i], 1.0, rel) << "theta_" << i + 1;
  }
}

TEST(TrackingTest, FigureEightNominalAndHeavyRobot) {
  const RunSummary nominal = RunBench("mrac_figure_eight.yaml", {});
  const RunSummary heavy =
      RunBench("mrac_figure_eight.yaml", {"plant.mass_scale=1.5", "plant.inertia_scale=1.5"});
  const RunSummary heavy_off = RunBench("mrac_figure_eight.yaml", {"plant.mass_scale=1.5",
                                                              "plant.inertia_scale=1.5",
                                                              "controller.adaptive=false"});
  for (const RunSummary* s : {&nominal, &heavy, &heavy_off}) {
    EXPECT_EQ(s->cross_track_samples, 6001);
    EXPECT_EQ(s->duty_saturated_cycles, 0);
    EXPECT_EQ(s->nonfinite_warnings, 0);
  }
  // The targets: ≤ 0.05 mm RMS to the true curve, nominal and 1.5×; adaptation
  // at least twice as good as the nominal parameters on the heavy robot.
  // (Measured: 4.7 µm, 21.9 µm, 141 µm; the first 3 s, before θ̂₃ has seen
  // a curve, are most of the heavy robot's error.)
  EXPECT_LT(nominal.rms_cross_track_m, 0.01e-3);
  EXPECT_LT(heavy.rms_cross_track_m, 0.05e-3);
  EXPECT_LT(2.0 * heavy.rms_cross_track_m, heavy_off.rms_cross_track_m);
  // θ̂ is unbiased: the quantisation of the 1040-count encoders no longer
  // drives θ̂₃ away (it did by +92 % without the adaptation filter).
  ExpectThetaNear(nominal, 1.0, 0.02);
  // On the heavy robot θ₃ is learnt on the curves; θ₁ only while the speed
  // changes (the start), so it is still 15 % short at the end.
  EXPECT_NEAR(heavy.final_theta[2] / (0.006 * 1.5), 1.0, 0.03);
  EXPECT_GT(heavy.final_theta[0], 1.5 * 1.2);
}

TEST(TrackingTest, SquareOfSetPointsWithHeadings) {
  const RunSummary s = RunBench("mrac_square.yaml", {});
  // Done in ≤ 10 s: the fourth (last) target confirmed by then.
  ASSERT_EQ(s.arrival_events.size(), 4u);
  EXPECT_EQ(s.arrival_events.back().index, 3);
  EXPECT_LE(s.arrival_events.back().t_s, 10.0);
  EXPECT_EQ(s.aborts, 0);
  EXPECT_EQ(s.retries, 0);
  // Never more than 2 mm off the edges; final error ≤ 2 mm and 0.02 rad.
  EXPECT_LT(s.max_cross_track_m, 2e-3);
  EXPECT_LT(s.final_position_error_m, 2e-3);
  EXPECT_LT(s.final_heading_error_rad, 0.02);
  EXPECT_EQ(s.duty_saturated_cycles, 0);
}

}  // namespace
}  // namespace diffctl
