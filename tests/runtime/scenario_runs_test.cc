// The shipped scenarios run in lockstep: they load, they are deterministic,
// and each reaches what its commands ask for on the ideal (kinematic) plant.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

// Keeps every record, to compare two runs.
class MemorySink : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2& truth, double cross_track_m) override {
    rows.push_back({r.t_s, truth.x, truth.y, truth.h, r.desired.v, r.desired.w, r.reference.pose.x,
                    r.reference.pose.y, cross_track_m});
  }
  std::vector<std::vector<double>> rows;
};

RunSummary RunFile(const std::string& file, CycleSink* sink = nullptr) {
  return RunLockstep(LoadScenarioFile(kRoot + "/" + file), sink);
}

// The same without the camera: odometry alone on the ideal plant, where the
// estimate differs from the truth only by the encoders' quantisation.
RunSummary RunOdometryOnly(const std::string& file, CycleSink* sink = nullptr) {
  Scenario s = LoadScenarioFile(kRoot + "/" + file);
  s.vision.enabled = false;
  return RunLockstep(s, sink);
}

// One count of the chapter's encoders, 2πR/CPR_w = 2π·0.025/7598.08 m. The
// counts are accumulated, so the heading estimate is never off by more than
// one count of each wheel over the track: c/L rad; lateral errors grow at
// most by that times the distance travelled.
const double kCount_m = kTwoPi * 0.025 / 7598.08;
const double kHeadingBound_rad = kCount_m / 0.07;

TEST(ScenarioRuns, EveryDemoRunsCleanly) {
  for (const char* file :
       {"scenarios/demo/figure_eight.yaml", "scenarios/demo/straight_offset.yaml",
        "scenarios/demo/square_trajectory.yaml", "scenarios/chapter/set_velocity_sequence.yaml",
        "scenarios/chapter/set_point.yaml"}) {
    const Scenario s = LoadScenarioFile(kRoot + "/" + file);
    EXPECT_TRUE(s.warnings.empty()) << file;
    const RunSummary r = RunLockstep(s, nullptr);
    EXPECT_EQ(r.nonfinite_warnings, 0) << file;
    EXPECT_EQ(r.commands_rejected, 0) << file;
    EXPECT_EQ(r.aborts, 0) << file;
    // One control cycle per period over the duration, plus the one at t = 0.
    const auto expected_cycles =
        static_cast<std::int64_t>(std::llround(s.duration_s / s.params.controller.period_s)) + 1;
    EXPECT_NEAR(static_cast<double>(r.cycles), static_cast<double>(expected_cycles), 1.0) << file;
  }
}

TEST(ScenarioRuns, SameScenarioSameRun) {
  MemorySink a, b;
  RunFile("scenarios/chapter/set_velocity_sequence.yaml", &a);
  RunFile("scenarios/chapter/set_velocity_sequence.yaml", &b);
  ASSERT_EQ(a.rows.size(), b.rows.size());
  for (size_t i = 0; i < a.rows.size(); ++i) {
    for (size_t j = 0; j < a.rows[i].size(); ++j) {
      // Bit-identical, NaN (no cross-track sample) included.
      const double x = a.rows[i][j], y = b.rows[i][j];
      EXPECT_TRUE(x == y || (std::isnan(x) && std::isnan(y))) << "row " << i << " column " << j;
    }
  }
}

TEST(ScenarioRuns, SquareIsDoneOnItsEdges) {
  // On the ideal plant the robot follows the ghost, whose legs lie exactly on
  // the edges; what remains is the odometry's quantisation.
  // 4 m of edges: at most 4 m · c/L off the line, plus two counts.
  const RunSummary r = RunOdometryOnly("scenarios/demo/square_trajectory.yaml");
  const double bound = 4.0 * kHeadingBound_rad + 2.0 * kCount_m;
  EXPECT_EQ(r.final_mode, "hold");
  EXPECT_EQ(r.arrivals, 4);
  EXPECT_LT(r.max_cross_track_m, bound);
  EXPECT_LT(r.final_position_error_m, bound);
  EXPECT_LT(r.final_heading_error_rad, kHeadingBound_rad + 1e-6);
}

TEST(ScenarioRuns, FigureEightEndsAtItsStartWithinThePolylineSag) {
  // The metric is the distance to the polyline through points c = 2 cm apart;
  // the true curve (which the spline follows to < 1 µm) bulges from each
  // chord by at most c²κ/8. κ_max of the lemniscate x = a sin t,
  // y = a sin t cos t (a = 1.2 m) from its derivatives; the ghost is tracked
  // exactly on the ideal plant, so the sag is all that remains.
  const double a = 1.2, c = 0.02;
  double kappa_max = 0.0;
  for (int i = 0; i < 100000; ++i) {
    const double t = 2.0 * kPi * i / 100000;
    const double xp = a * std::cos(t), yp = a * std::cos(2 * t);
    const double xpp = -a * std::sin(t), ypp = -2 * a * std::sin(2 * t);
    kappa_max =
        std::max(kappa_max, std::abs(xp * ypp - yp * xpp) / std::pow(xp * xp + yp * yp, 1.5));
  }
  // Odometry alone adds at most 7.3 m · c/L of lateral drift, and the
  // midpoint rule shortens each tick's chord by Δd·Δh²/24 along the track
  // (Δd = 0.3 m/s · 52 ms, Δh = κΔd): at most 470 ticks of it.
  const double lap_m = 7.3167, dd = 0.3 * 0.052;
  const double odometry = lap_m * kHeadingBound_rad + 470 * dd * std::pow(kappa_max * dd, 2) / 24;
  const RunSummary r = RunOdometryOnly("scenarios/demo/figure_eight.yaml");
  EXPECT_EQ(r.final_mode, "hold");
  // 5 %: the points are resampled.
  EXPECT_LT(r.max_cross_track_m, c * c * kappa_max / 8.0 * 1.05 + odometry);
  EXPECT_LT(r.final_position_error_m, odometry + 2.0 * kCount_m);
}

TEST(ScenarioRuns, OffsetStartConvergesOntoTheLine) {
  // Starting 5 cm left of the line, heading 0.1 rad away from it. docs/math.md §2
  // at v_r = 0.2 m/s: critically damped, σ = K_h/2 = 1.2 1/s, and
  // y_e(t) = [y₀ + (v_r h₀ + σ y₀) t] e^{−σt} with y₀ = −0.05, h₀ = −0.1:
  // the excursion peaks at t* = (b − σa)/(σb) = 0.208 s (a = −0.05,
  // b = −0.08 m/s) at |y_e| = 0.0519 m. The ghost only ramps up to 0.2 m/s,
  // which turns the robot back before it drifts as far; 2 % allows for the
  // nonlinearity and the 52 ms period. After 20 s it is on the line.
  const double a = -0.05, b = 0.2 * -0.1 + 1.2 * -0.05, sigma = 1.2;
  const double t_peak = (b - sigma * a) / (sigma * b);
  const double peak = std::abs((a + b * t_peak) * std::exp(-sigma * t_peak));
  MemorySink sink;
  const RunSummary r = RunOdometryOnly("scenarios/demo/straight_offset.yaml", &sink);
  EXPECT_LE(r.max_cross_track_m, 1.02 * peak);
  EXPECT_GT(r.max_cross_track_m, 0.05);  // it does drift first: the heading points away
  ASSERT_FALSE(sink.rows.empty());
  double last = NAN;
  for (const auto& row : sink.rows) {
    if (std::isfinite(row[8])) last = row[8];
  }
  EXPECT_LT(std::abs(last), 1e-4 + 3.5 * kHeadingBound_rad);  // 3.5 m travelled
}

TEST(ScenarioRuns, ChapterModeArrivesByTheSupervisor) {
  // Chapter planner mode: points jump, the supervisor decides arrival within
  // d_arr = 16 mm and the robot then holds at the target.
  const std::vector<std::string> no_cable = {"events=[]"};
  const RunSummary r = RunLockstep(
      LoadScenarioFile(kRoot + "/scenarios/chapter/set_point.yaml", no_cable), nullptr);
  EXPECT_EQ(r.arrivals, 1);
  EXPECT_EQ(r.final_mode, "hold");
  EXPECT_LT(r.final_position_error_m, 0.016);
  EXPECT_GT(r.points_achieved + r.points_missed, 0);
}

TEST(ScenarioRuns, PeriodsOffThePhysicsGridAreRefused) {
  Scenario s = LoadScenarioFile(kRoot + "/scenarios/demo/square_trajectory.yaml");
  s.params.controller.period_s = 0.0525;  // 52.5 physics steps at 1 kHz
  EXPECT_THROW(RunLockstep(s, nullptr), ConfigError);
}

}  // namespace
}  // namespace diffctl
