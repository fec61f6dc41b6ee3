// The lockstep host end to end on the kinematic plant: scenarios built in
// code, expectations from the geometry of the commands.
#include "runtime/lockstep.h"

#include <cmath>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace diffctl
