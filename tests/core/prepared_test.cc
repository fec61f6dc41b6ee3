// A set_trajectory prepared where it arrives (core/prepared.h): validated and
// copied into a pool slot without allocating, driven from its slot by the
// planner exactly as a copied one, and given back when replaced or refused.
#include "core/prepared.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/control_cycle.h"
#include "core/planner.h"
#include "tests/core/alloc_guard.h"

namespace diffctl {
namespace {

Command Trajectory(const std::vector<Waypoint>& points) {
  Command c;
  c.type = CommandType::kSetTrajectory;
  c.points = points;
  return c;
}

// n points on a ring of radius 0.4 m around (0.5, 0), each with a heading.
std::vector<Waypoint> Ring(int n) {
  std::vector<Waypoint> pts;
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * (i + 1) / n;
    pts.push_back({0.5 + 0.4 * std::cos(a), 0.4 * std::sin(a), a, true, 0.02, true});
  }
  return pts;
}

TEST(TrajectoryPlanTest, PreparesWithoutAllocatingAndOwnsItsCopy) {
  const Params p;
  TrajectoryPool pool(p, 2);
  std::vector<Waypoint> pts = Ring(p.planner.max_trajectory_points);
  TrajectoryPlan* slot = pool.Acquire();
  ASSERT_NE(slot, nullptr);
  Message why;
  bool ok = false;
  std::int64_t allocations = 0;
  {
    test::AllocationGuard guard;
    ok = slot->Prepare(Trajectory(pts), &why);
    allocations = guard.count_this_thread();
  }
  ASSERT_TRUE(ok) << why.view();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(slot->valid());
  EXPECT_TRUE(slot->error().empty());
  const Command& c = slot->command();
  EXPECT_EQ(c.type, CommandType::kSetTrajectory);
  EXPECT_EQ(c.trajectory, slot);
  EXPECT_EQ(c.plan, nullptr);
  EXPECT_TRUE(IsPrepared(c));
  ASSERT_EQ(c.points.size(), pts.size());
  EXPECT_EQ(c.points.data(), slot->points().data());
  const Waypoint first = pts[0];
  pts[0] = {9.0, 9.0, 0.0, false, 0.0};  // the sender's storage may change at once
  EXPECT_EQ(slot->points()[0].x_m, first.x_m);
  EXPECT_EQ(slot->points()[0].h_rad, first.h_rad);
}

TEST(TrajectoryPlanTest, RefusesWhatValidateCommandRefusesWithItsMessage) {
  const Params p;
  TrajectoryPool pool(p, 1);
  TrajectoryPlan* slot = pool.Acquire();
  struct Case {
    const char* what;
    std::vector<Waypoint> points;
  };
  std::vector<Case> cases;
  std::vector<Waypoint> off = Ring(10);
  off[3].x_m = 99.0;
  cases.push_back({"off the field", off});
  std::vector<Waypoint> nan_h = Ring(10);
  nan_h[7].h_rad = NAN;
  cases.push_back({"heading NaN", nan_h});
  std::vector<Waypoint> zero_tol = Ring(10);
  zero_tol[2].tolerance_m = 0.0;  // given, and 0 is out of range
  cases.push_back({"tolerance 0", zero_tol});
  std::vector<Waypoint> big_tol = Ring(10);
  big_tol[9].tolerance_m = 1.5;
  cases.push_back({"tolerance 1.5", big_tol});
  std::vector<Waypoint> nan_tol = Ring(10);
  nan_tol[0].tolerance_m = NAN;
  cases.push_back({"tolerance NaN", nan_tol});
  cases.push_back({"too many", Ring(p.planner.max_trajectory_points + 1)});
  cases.push_back({"none", {}});
  for (const Case& k : cases) {
    Message expected;
    ASSERT_FALSE(ValidateCommand(Trajectory(k.points), p, &expected)) << k.what;
    Message why;
    EXPECT_FALSE(slot->Prepare(Trajectory(k.points), &why)) << k.what;
    EXPECT_FALSE(slot->valid()) << k.what;
    EXPECT_EQ(why.view(), expected.view()) << k.what;
    EXPECT_EQ(slot->error().view(), expected.view()) << k.what;
    EXPECT_FALSE(expected.empty()) << k.what;
  }
  // The messages name the point and the field.
  Message why;
  slot->Prepare(Trajectory(off), &why);
  EXPECT_NE(std::string(why.view()).find("points[3].x"), std::string::npos) << why.view();
  Command path;
  path.type = CommandType::kFollowPath;
  EXPECT_FALSE(slot->Prepare(path, &why));
  EXPECT_NE(std::string(why.view()).find("set_trajectory"), std::string::npos) << why.view();
}

// The planner drives a prepared list from its slot exactly as it drives the
// same list copied, allocation-free, and releases the slot when a new
// command replaces it or a halt ends it.
TEST(TrajectoryPlanTest, PlannerDrivesTheSlotLikeACopyAndReleasesIt) {
  const Params p;
  const std::vector<Waypoint> pts = Ring(40);
  TrajectoryPool pool(p, 2);
  TrajectoryPlan* slot = pool.Acquire();
  Message why;
  ASSERT_TRUE(slot->Prepare(Trajectory(pts), &why));
  Planner copied(p), swapped(p);
  ASSERT_TRUE(copied.Accept(Trajectory(pts), {0.5, 0.0, 0.0}, 0.0));
  bool accepted = false;
  std::int64_t allocations = 0;
  {
    test::AllocationGuard guard;
    accepted = swapped.Accept(slot->command(), {0.5, 0.0, 0.0}, 0.0);
    allocations = guard.count_this_thread();
  }
  ASSERT_TRUE(accepted);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(swapped.mode(), MotionMode::kTrajectory);
  EXPECT_EQ(pool.in_use(), 1);
  // The same reference, cycle by cycle, with the estimate on the ghost.
  const double dt = p.controller.period_s;
  for (int k = 1; k <= 400; ++k) {
    copied.Step(k * dt, copied.reference().pose);
    swapped.Step(k * dt, swapped.reference().pose);
    ASSERT_EQ(swapped.reference().pose.x, copied.reference().pose.x) << "cycle " << k;
    ASSERT_EQ(swapped.reference().pose.y, copied.reference().pose.y) << "cycle " << k;
    ASSERT_EQ(swapped.target().index, copied.target().index) << "cycle " << k;
  }
  EXPECT_GT(swapped.target().index, 0);  // it went along the list
  EXPECT_EQ(swapped.target().count, 40);
  // A set_velocity replaces it: the slot is free again.
  Command v;
  v.type = CommandType::kSetVelocity;
  ASSERT_TRUE(swapped.Accept(v, swapped.reference().pose, 30.0));
  EXPECT_EQ(pool.in_use(), 0);
  // A halt gives back the next one.
  slot = pool.Acquire();
  ASSERT_TRUE(slot->Prepare(Trajectory(pts), &why));
  ASSERT_TRUE(swapped.Accept(slot->command(), {0.5, 0.0, 0.0}, 31.0));
  EXPECT_EQ(pool.in_use(), 1);
  swapped.Halt({0.5, 0.0, 0.0});
  EXPECT_EQ(pool.in_use(), 0);
}

// A prepared list that failed carries its reason to the control cycle, which
// rejects it with that reason (without validating it again) and frees its slot.
TEST(TrajectoryPlanTest, ARefusedSlotIsRejectedWithItsReasonAndFreed) {
  const Params p;
  TrajectoryPool pool(p, 1);
  std::vector<Waypoint> pts = Ring(10);
  pts[4].y_m = -99.0;
  Command c = Trajectory(pts);
  ASSERT_TRUE(PrepareInSlot(&pool, &c));
  ASSERT_NE(c.trajectory, nullptr);
  EXPECT_FALSE(c.trajectory->valid());
  EXPECT_EQ(pool.Acquire(), nullptr);  // the slot travels with the command

  ControlCycle cycle(p);
  cycle.Start({0.5, 0.0, 0.0}, {{0, 0}, 0.0});
  CycleInput in;
  in.t_s = p.controller.period_s;
  in.encoders = {{0, 0}, in.t_s};
  in.commands = {&c, 1};
  cycle.Step(in);
  EXPECT_EQ(cycle.counters().commands_rejected, 1);
  EXPECT_EQ(cycle.counters().commands_accepted, 0);
  EXPECT_NE(std::string(cycle.last_rejection().view()).find("points[4].y"), std::string::npos)
      << cycle.last_rejection().view();
  EXPECT_NE(pool.Acquire(), nullptr);  // freed
}

TEST(TrajectoryPlanTest, PrepareInSlotSaysWhenNoSlotIsFree) {
  const Params p;
  TrajectoryPool pool(p, 1);
  const std::vector<Waypoint> pts = Ring(5);
  Command a = Trajectory(pts), b = Trajectory(pts);
  ASSERT_TRUE(PrepareInSlot(&pool, &a));
  EXPECT_TRUE(a.trajectory->valid());
  EXPECT_NE(a.points.data(), pts.data());  // now a view into the slot
  EXPECT_FALSE(PrepareInSlot(&pool, &b));
  EXPECT_EQ(b.trajectory, nullptr);  // unchanged: the planner would copy it
  EXPECT_EQ(b.points.data(), pts.data());
  ReleasePrepared(a);
  EXPECT_TRUE(PrepareInSlot(&pool, &b));
}

}  // namespace
}  // namespace diffctl
