// The chapter's experiments (scenarios/chapter/), each run in lockstep and
// checked for the result the chapter reports, qualitatively: the filter
// smooths the camera, the harder K_y holds the line closer, the robot
// resumes its path after a blocked wheel and a covered colour code, halting
// stops within the braking distance, the cable pull costs the set_point its
// 1–2 cm. docs/results.md gives the figures (tools/results.py).
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "config/scenario.h"
#include "core/gain_design.h"
#include "runtime/lockstep.h"

namespace diffctl {
namespace {

const std::string kRoot = DIFFCTL_SOURCE_DIR;

struct Row {
  double t;
  Pose2 truth, estimate;
  double cross_track;  // NaN where the metric has no path
  PoseError error;
  Twist2 measured, ref;
  MotionMode mode;
  int fused, rejected;
};

class Recorder : public CycleSink {
 public:
  void OnCycle(const CycleRecord& r, const Pose2& truth, double cross_track_m) override {
    rows.push_back({r.t_s, truth, r.estimate, cross_track_m, r.error, r.measured,
                    r.reference.twist, r.mode, r.fixes_fused, r.fixes_rejected});
  }
  std::vector<Row> rows;
};

Scenario Load(const std::string& file, const std::vector<std::string>& sets = {}) {
  return LoadScenarioFile(kRoot + "/scenarios/chapter/" + file, sets);
}

RunSummary RunChapter(const std::string& file, const std::vector<std::string>& sets = {},
               Recorder* rec = nullptr) {
  const Scenario s = Load(file, sets);
  EXPECT_TRUE(s.warnings.empty()) << file;
  const RunSummary r = RunLockstep(s, rec);
  EXPECT_EQ(r.nonfinite_warnings, 0) << file;
  EXPECT_EQ(r.commands_rejected, 0) << file;
  return r;
}

double Distance(const Pose2& a, const Pose2& b) { return std::hypot(a.x - b.x, a.y - b.y); }

// §3.1.7: the filter's estimate is better than the camera alone, in each of
// the three headings, and the robot drives the commanded way.
TEST(ChapterScenarios, KalmanFilterSmoothsTheCamera) {
  struct Case {
    const char* file;
    double heading;
  };
  for (const Case c : {Case{"kalman_1.yaml", 0.0}, Case{"kalman_2.yaml", kPi},
                       Case{"kalman_3.yaml", kPi / 2}}) {
    const Scenario s = Load(c.file);
    const RunSummary r = RunChapter(c.file);
    // The camera alone is off by σ√2 in position (RMS) and σ_h in heading.
    EXPECT_LT(r.ekf_rmse_xy_m, 0.5 * s.vision.sigma_xy_m * std::sqrt(2.0)) << c.file;
    EXPECT_LT(r.ekf_rmse_h_rad, s.vision.sigma_h_rad) << c.file;
    EXPECT_GT(r.ekf_nees_mean, 0.5) << c.file;  // consistent: about 3 for 3 states
    EXPECT_LT(r.ekf_nees_mean, 6.0) << c.file;
    EXPECT_EQ(r.vision_rejected, 0) << c.file;
    // 1.6–1.9 m along the commanded heading, nearly straight.
    const double dx = r.final_pose.x - s.plant.initial_pose.x;
    const double dy = r.final_pose.y - s.plant.initial_pose.y;
    EXPECT_GT(dx * std::cos(c.heading) + dy * std::sin(c.heading), 1.5) << c.file;
    EXPECT_LT(std::abs(-dx * std::sin(c.heading) + dy * std::cos(c.heading)), 0.01) << c.file;
    EXPECT_LT(r.max_cross_track_m, 0.01) << c.file;
  }
}

// §3.2.1: arrival within d_arr, then hold; with the chapter's law the
// cable's pull leaves its 1–2 cm, and without the cable the robot holds
// within a few mm. diffctl's hold integral draws it back onto the target
// despite the cable.
TEST(ChapterScenarios, SetPointArrivesAndTheCableCostsOneToTwoCentimetres) {
  for (const char* mode : {"chapter", "ghost"}) {
    const std::string m = std::string("planner.mode=") + mode;
    const Scenario s = Load("set_point.yaml", {m});
    const RunSummary cable = RunChapter("set_point.yaml", {m});
    EXPECT_EQ(cable.final_mode, "hold") << mode;
    EXPECT_EQ(cable.aborts, 0) << mode;
    EXPECT_GT(cable.final_position_error_m, 0.01) << mode;
    EXPECT_LT(cable.final_position_error_m, 0.025) << mode;
    // At rest in hold, v_c = K_x x_e and the inner loop's F = (K_v + θ̂₂) v_c
    // holds the pull F_p: x_e = F_p/((K_v + θ̂₂) K_x), with K_x the schedule's
    // at v_r = 0 and F_p = 0.02 N along the path (5 %: the estimate's noise).
    ASSERT_EQ(s.events.size(), 1u);
    const double pull = std::hypot(s.events[0].force_N[0], s.events[0].force_N[1]);
    const double kx = GainsAt(DesignGains(s.params, GainContextOf(s)).schedule, 0.0).kx;
    const double expected = pull / ((s.params.controller.kv + cable.final_theta[1]) * kx);
    EXPECT_NEAR(cable.final_position_error_m, expected, 0.05 * expected) << mode;
    const RunSummary free = RunChapter("set_point.yaml", {m, "events=[]"});
    EXPECT_EQ(free.arrivals, 1) << mode;
    EXPECT_EQ(free.final_mode, "hold") << mode;
    EXPECT_LT(free.final_position_error_m, 0.005) << mode;
    EXPECT_LT(free.final_position_error_m, 0.3 * cable.final_position_error_m) << mode;
    const RunSummary integral = RunChapter("set_point.yaml", {m, "controller.hold_integral=auto"});
    EXPECT_EQ(integral.final_mode, "hold") << mode;
    EXPECT_LT(integral.final_position_error_m, 0.004) << mode;
    EXPECT_LT(integral.final_position_error_m, 0.2 * cable.final_position_error_m) << mode;
  }
}

// §3.2.2: the blocked wheel turns the robot about it; once free, the robot
// returns to its line; while the code is covered the estimate runs on
// odometry and stays close, and the first fix after is accepted; halt stops
// within the braking distance.
TEST(ChapterScenarios, BlockedWheelAndCoveredCodeThenTheRobotResumesItsLine) {
  Recorder rec;
  const Scenario s = Load("set_velocity_blocked_covered.yaml");
  const RunSummary r = RunChapter("set_velocity_blocked_covered.yaml", {}, &rec);
  double turned = 0.0, blind_error = 0.0, halt_x = NAN, halt_v = NAN;
  double worst_late = 0.0;  // |cross-track| from 10 s to the halt
  int fused_blind = 0;
  bool first_after_accepted = false, seen_after = false;
  for (const Row& x : rec.rows) {
    if (x.t >= 2.0 && x.t <= 3.0) turned = std::max(turned, std::abs(x.truth.h));
    if (x.t > 5.1 && x.t < 8.0) {
      fused_blind += x.fused;
      blind_error = std::max(blind_error, Distance(x.truth, x.estimate));
    }
    if (x.t >= 8.0 && !seen_after && x.fused + x.rejected > 0) {
      seen_after = true;
      first_after_accepted = x.fused > 0;
    }
    if (x.t >= 10.0 && x.t < 13.0 && std::isfinite(x.cross_track)) {
      worst_late = std::max(worst_late, std::abs(x.cross_track));
    }
    if (x.t >= 13.0 && std::isnan(halt_x)) {
      halt_x = x.truth.x;
      halt_v = x.measured.v;
    }
  }
  // Held still, the left wheel is the pivot: ḣ = v_R/L. Over the second the
  // right wheel averages well above L·1 rad/s = 7 cm/s (it was at 0.3 m/s),
  // so the heading turns by more than 1 rad; and the robot leaves its line
  // by more than the arrival tolerances it is otherwise held within.
  EXPECT_GT(turned, 1.0);
  EXPECT_GT(r.max_cross_track_m, 0.03);
  // Back within 1.5 cm of its line from 2 s after the blackout (the ghost
  // waited on its leash, docs/math.md §3) until the halt.
  EXPECT_LT(worst_late, 0.015);
  EXPECT_EQ(fused_blind, 0);  // blind
  // Odometry alone for 3 s, at most 0.9 m at 0.3 m/s: within 5 mm, 0.5 % of
  // the distance, with the radii the bias filter learnt before the blackout
  // (off by 0.2 % in the file) and 0.2 % slip a step.
  EXPECT_LT(blind_error, 0.005);
  EXPECT_TRUE(seen_after);
  EXPECT_TRUE(first_after_accepted);
  EXPECT_EQ(r.vision_reinitialized, 0);
  // Halt: from 0.3 m/s, at most v²/(2·0.8 A) + v·T_c, A = limits.accel_max.
  ASSERT_TRUE(std::isfinite(halt_x));
  EXPECT_GT(halt_v, 0.25);
  const double a = s.params.limits.accel_max_mps2, tc = s.params.controller.period_s;
  const double stop = halt_v * halt_v / (2 * 0.8 * a) + halt_v * tc;
  EXPECT_EQ(r.final_mode, "halted");
  EXPECT_LT(std::abs(rec.rows.back().measured.v), 0.005);
  EXPECT_LT(r.final_pose.x - halt_x, stop);
  EXPECT_GT(r.final_pose.x - halt_x, 0.05);  // it brakes, it does not stop dead
}

// §3.2.3: a change of direction of 1.3 rad stops and turns in place; the
// second command at the same angle goes on without stopping; halt stops.
TEST(ChapterScenarios, VelocitySequenceTurnsInPlaceOnceThenHalts) {
  Recorder rec;
  const RunSummary r = RunChapter("set_velocity_sequence.yaml", {}, &rec);
  double slowest_turn = INFINITY, slowest_second = INFINITY;
  for (const Row& x : rec.rows) {
    if (x.t > 4.3 && x.t < 4.9) slowest_turn = std::min(slowest_turn, x.ref.v);
    if (x.t > 7.8 && x.t < 8.6) slowest_second = std::min(slowest_second, x.measured.v);
  }
  EXPECT_LT(slowest_turn, 1e-9);     // the ghost stops to turn
  EXPECT_GT(slowest_second, 0.12);   // 0.2 -> 0.15 m/s, no stop
  EXPECT_NEAR(r.final_pose.h, 1.3, 0.02);
  EXPECT_EQ(r.final_mode, "halted");
  EXPECT_LT(std::abs(rec.rows.back().measured.v), 0.005);
  EXPECT_LT(r.max_cross_track_m, 0.01);
}

// §5.1: the harder K_y, the smaller the lateral error, in the chapter's
// planner mode (with its saw-tooth x_e) and in ghost mode; the hard
// controller stays within the chapter's 2 cm.
TEST(ChapterScenarios, TuningStudyHarderKyHoldsTheLineCloser) {
  for (const char* mode : {"chapter", "ghost"}) {
    const std::vector<std::string> sets = {std::string("planner.mode=") + mode};
    std::vector<RunSummary> r;
    std::vector<int> jumps;
    for (const char* f : {"tuning_very_soft.yaml", "tuning_soft.yaml", "tuning_hard.yaml"}) {
      Recorder rec;
      r.push_back(RunChapter(f, sets, &rec));
      EXPECT_EQ(r.back().aborts, 0) << f << " " << mode;
      int n = 0;  // the reference jumping ahead: x_e up by more than 2 cm in a cycle
      for (size_t i = 1; i < rec.rows.size(); ++i) {
        if (rec.rows[i].error.x - rec.rows[i - 1].error.x > 0.02) ++n;
      }
      jumps.push_back(n);
    }
    EXPECT_GT(r[0].rms_cross_track_m, 1.5 * r[1].rms_cross_track_m) << mode;
    EXPECT_GT(r[1].rms_cross_track_m, r[2].rms_cross_track_m) << mode;
    EXPECT_GT(r[0].max_cross_track_m, r[2].max_cross_track_m) << mode;
    EXPECT_LT(r[2].max_cross_track_m, 0.02) << mode;
    for (int n : jumps) {
      if (std::string(mode) == "chapter") {
        EXPECT_GT(n, 20);  // 2 m of 5 cm virtual points
      } else {
        EXPECT_EQ(n, 0);  // the ghost moves continuously
      }
    }
  }
}

// Beyond the chapter: with the bias filter's calibration in the measured
// speeds, wheels 1 % off no longer cost a standing lateral error (docs/math.md
// §7.1 gives the calibration; docs/dynamics.md the reasoning), and the soft
// gains are nearly as good as the hard ones. Without the bias filter there is
// nothing to calibrate with: the run is the same bit for bit.
TEST(ChapterScenarios, CalibratedSpeedsRemoveTheStandingLateralError) {
  const RunSummary nominal = RunChapter("tuning_very_soft.yaml");
  const RunSummary calibrated =
      RunChapter("tuning_very_soft.yaml", {"controller.calibrated_speeds=true"});
  EXPECT_LT(calibrated.rms_cross_track_m, 0.4 * nominal.rms_cross_track_m);
  const RunSummary hard = RunChapter("tuning_hard.yaml", {"controller.calibrated_speeds=true"});
  EXPECT_LT(calibrated.rms_cross_track_m, 2.0 * hard.rms_cross_track_m);
  const RunSummary pose_a = RunChapter("tuning_very_soft.yaml", {"ekf.model=pose"});
  const RunSummary pose_b = RunChapter("tuning_very_soft.yaml",
                                       {"ekf.model=pose", "controller.calibrated_speeds=true"});
  EXPECT_EQ(pose_a.rms_cross_track_m, pose_b.rms_cross_track_m);
  EXPECT_EQ(pose_a.final_pose.x, pose_b.final_pose.x);
}

// §5.2: both field cases arrive at every point, on the legs, and end there.
TEST(ChapterScenarios, TrajectoryFieldCasesArriveAtEveryPoint) {
  struct Case {
    const char* file;
    int points;
  };
  for (const Case c : {Case{"set_trajectory_case_1.yaml", 4}, Case{"set_trajectory_case_2.yaml", 3}}) {
    const Scenario s = Load(c.file);
    const RunSummary r = RunChapter(c.file);
    EXPECT_EQ(r.arrivals, c.points) << c.file;
    EXPECT_EQ(r.aborts, 0) << c.file;
    EXPECT_EQ(r.final_mode, "hold") << c.file;
    EXPECT_LT(r.max_cross_track_m, 0.01) << c.file;
    EXPECT_LT(r.final_position_error_m, 0.005) << c.file;
    EXPECT_LT(r.final_heading_error_rad, 0.02) << c.file;
    if (c.points == 4) {  // the loop ends where it began
      EXPECT_LT(Distance(r.final_pose, s.plant.initial_pose), 0.005);
    }
  }
}

}  // namespace
}  // namespace diffctl
