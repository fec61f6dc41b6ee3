// The lockstep host end to end on the kinematic plant: scenarios built in
// code, expectations from the geometry of the commands.
#include "runtime/lockstep.h"

#include <cmath>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/ekf.h"
#include "core/supervisor.h"
#include "runtime/run_metrics.h"

namespace diffctl {
namespace {

Scenario MakeScenario(double duration_s) {
  Scenario s;
  s.path = "test";
  s.duration_s = duration_s;
  return s;
}

void AddPoints(Scenario* s, CommandType type, std::vector<Waypoint> points, double t_s,
               double v = 0.0) {
  auto storage = std::make_shared<const std::vector<Waypoint>>(std::move(points));
  TimedCommand c;
  c.t_s = t_s;
  c.command.type = type;
  c.command.v_mps = v;
  c.command.points = *storage;
  s->point_storage.push_back(storage);
  s->commands.push_back(c);
}

TEST(LockstepTest, SetPointArrivesAndHolds) {
  Scenario s = MakeScenario(20.0);
  TimedCommand c;
  c.command.type = CommandType::kSetPoint;
  c.command.target = {1.0, 0.5, 0.0, false, 0.0};
  s.commands.push_back(c);
  const RunSummary r = RunLockstep(s, nullptr);
  EXPECT_EQ(r.final_mode, "hold");
  EXPECT_EQ(r.arrivals, 1);
  // The robot holds where the estimate says the target is: the true error is
  // the estimation error, within 4σ of the filter's own position σ.
  EXPECT_LT(r.final_position_error_m, 4.0 * r.final_position_sigma_m);
  EXPECT_GT(r.vision_accepted, 0);
  EXPECT_EQ(r.nonfinite_warnings, 0);
}

TEST(LockstepTest, SquareTrajectory) {
  Scenario s = MakeScenario(60.0);
  AddPoints(&s, CommandType::kSetTrajectory,
            {{1, 0, 0, false, 0}, {1, 1, 0, false, 0}, {0, 1, 0, false, 0}, {0, 0, 0, true, 0}},
            0.0);
  const RunSummary r = RunLockstep(s, nullptr);
  EXPECT_EQ(r.final_mode, "hold");
  EXPECT_EQ(r.arrivals, 4);
  EXPECT_LT(r.final_position_error_m, 4.0 * r.final_position_sigma_m);
  // The camera's heading σ is 0.01 rad; the filter does better, 3σ of the camera bounds it.
  EXPECT_LT(r.final_heading_error_rad, 0.03);
}

// The progress hook sees the simulated time grow to the duration, and the run
// is the same bit for bit with and without it.
TEST(LockstepTest, ProgressHookReportsTimeAndLeavesTheRunUnchanged) {
  Scenario s = MakeScenario(20.0);
  AddPoints(&s, CommandType::kSetTrajectory,
            {{1, 0, 0, false, 0}, {1, 1, 0, false, 0}, {0, 1, 0, false, 0}}, 0.0);
  const RunSummary plain = RunLockstep(s, nullptr);

  std::vector<std::pair<double, double>> calls;
  LockstepOptions options;
  options.progress_every_cycles = 10;
  options.progress = [&calls](double sim_s, double total_s) { calls.emplace_back(sim_s, total_s); };
  const RunSummary hooked = RunLockstep(s, nullptr, options);

  ASSERT_GE(calls.size(), 3u);
  EXPECT_LE(static_cast<std::int64_t>(calls.size()), hooked.cycles / 10 + 1);
  for (std::size_t i = 0; i < calls.size(); ++i) {
    EXPECT_DOUBLE_EQ(calls[i].second, s.duration_s) << "call " << i;
    if (i > 0) {
      EXPECT_GT(calls[i].first, calls[i - 1].first) << "call " << i;
    }
  }
  EXPECT_GT(calls.front().first, 0.0);
  EXPECT_DOUBLE_EQ(calls.back().first, s.duration_s);
  EXPECT_EQ(calls.back().first, calls.back().second);

  EXPECT_EQ(hooked.cycles, plain.cycles);
  EXPECT_EQ(hooked.physics_steps, plain.physics_steps);
  EXPECT_EQ(hooked.supervisor_steps, plain.supervisor_steps);
  EXPECT_EQ(hooked.arrivals, plain.arrivals);
  EXPECT_EQ(hooked.final_mode, plain.final_mode);
  EXPECT_EQ(hooked.vision_accepted, plain.vision_accepted);
  EXPECT_EQ(hooked.cross_track_samples, plain.cross_track_samples);
  // Bitwise: not "near", the same doubles.
  auto same_bits = [](double a, double b) { return std::memcmp(&a, &b, sizeof a) == 0; };
  EXPECT_TRUE(same_bits(hooked.rms_cross_track_m, plain.rms_cross_track_m));
  EXPECT_TRUE(same_bits(hooked.max_cross_track_m, plain.max_cross_track_m));
  EXPECT_TRUE(same_bits(hooked.ekf_rmse_xy_m, plain.ekf_rmse_xy_m));
  EXPECT_TRUE(same_bits(hooked.final_pose.x, plain.final_pose.x));
  EXPECT_TRUE(same_bits(hooked.final_pose.y, plain.final_pose.y));
  EXPECT_TRUE(same_bits(hooked.final_pose.h, plain.final_pose.h));
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(same_bits(hooked.final_theta[i], plain.final_theta[i]));
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same_bits(hooked.final_bias[i], plain.final_bias[i]));
}

TEST(LockstepTest, ProgressHookMayStopTheRun) {
  Scenario s = MakeScenario(20.0);
  LockstepOptions options;
  options.progress_every_cycles = 1;
  options.progress = [](double sim_s, double) {
    if (sim_s > 1.0) throw std::runtime_error("stop");
  };
  EXPECT_THROW(RunLockstep(s, nullptr, options), std::runtime_error);
}

// The run's metrics, cycle by cycle against a given truth.
TEST(RunMetricsTest, CrossTrackIsLeftOfTheReferenceAndBlackoutsCountTheirOwnWindow) {
  Scenario s = MakeScenario(10.0);
  EventSpec blackout;
  blackout.type = EventType::kVisionBlackout;
  blackout.t_s = 2.0;
  blackout.duration_s = 1.0;  // the window is [2, 3.1) s
  s.events.push_back(blackout);
  RunMetrics metrics(s);
  Ekf ekf(s.params.ekf, s.params.robot.geometry(), s.params.controller.period_s);
  ekf.Reset({0.0, 0.0, 0.0}, 0.0);  // the estimate stays at the origin

  CycleRecord r;
  r.reference.kind = ReferenceKind::kLine;
  r.reference.track = true;
  r.reference.pose = {0.0, 0.0, 0.0};
  r.error = {0.1, -0.2, 0.3};
  r.fixes_fused = 2;
  r.fixes_rejected = 1;
  // Left of a line along +x is +y; of a line along +y it is −x.
  EXPECT_DOUBLE_EQ(metrics.OnCycle(1.0, r, ekf, {0.0, 0.1, 0.0}), 0.1);
  r.reference.pose = {0.0, 0.0, kPi / 2};
  EXPECT_NEAR(metrics.OnCycle(1.5, r, ekf, {0.2, 0.0, 0.0}), -0.2, 1e-12);
  // A path reference with no fitted path measured: no sample; estimate errors still count.
  r.reference.kind = ReferenceKind::kPath;
  metrics.SetPath(nullptr);
  EXPECT_TRUE(std::isnan(metrics.OnCycle(3.05, r, ekf, {0.3, 0.4, 0.0})));  // |e| 0.5, in the window
  EXPECT_TRUE(std::isnan(metrics.OnCycle(3.1, r, ekf, {0.6, 0.8, 0.0})));   // |e| 1.0, after it
  metrics.OnDrive({-70.0, 40.0}, nullptr);
  metrics.OnRejection("refused");
  for (int i = 0; i < 3; ++i) metrics.CountPhysicsStep();

  const ControlCycle cycle(s.params);
  const Supervisor supervisor(s.params.supervisor);
  const RunSummary out = metrics.Summarize(cycle, supervisor, {}, {}, 2.0, 10.0);
  EXPECT_EQ(out.cross_track_samples, 2);
  EXPECT_NEAR(out.max_cross_track_m, 0.2, 1e-12);
  EXPECT_NEAR(out.rms_cross_track_m, std::sqrt((0.01 + 0.04) / 2), 1e-12);
  EXPECT_NEAR(out.rms_error_y_m, 0.2, 1e-12);  // every cycle tracked
  EXPECT_DOUBLE_EQ(out.ekf_max_error_blackout_m, 0.5);
  EXPECT_DOUBLE_EQ(out.ekf_max_error_xy_m, 1.0);
  EXPECT_EQ(out.vision_accepted, 8);
  EXPECT_EQ(out.vision_rejected, 4);
  EXPECT_DOUBLE_EQ(out.max_abs_duty_pct, 70.0);
  ASSERT_EQ(out.rejections.size(), 1u);
  EXPECT_EQ(out.rejections[0], "refused");
  EXPECT_EQ(out.physics_steps, 3);
  EXPECT_DOUBLE_EQ(out.realtime_factor, 5.0);
  EXPECT_FALSE(out.gain_design.empty());
}

}  // namespace
}  // namespace diffctl
