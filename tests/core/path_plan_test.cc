#include "core/path_plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "core/planner.h"
#include "tests/core/alloc_guard.h"

namespace diffctl {
namespace {

Params TestParams(int max_points = 20000) {
  Params p;
  p.planner.max_path_points = max_points;
  return p;
}

Command FollowPath(const std::vector<Waypoint>& points, double v) {
  Command c;
  c.type = CommandType::kFollowPath;
  c.v_mps = v;
  c.points = points;
  return c;
}

// A 4 m line along x (from −2 to 2 m, inside the default field) of points 2 cm apart, with Gaussian noise of σ on both
// coordinates (seeded), and the same without noise.
std::vector<Waypoint> Line(double sigma_m, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_m);
  std::vector<Waypoint> pts;
  for (int i = 0; i <= 200; ++i) {
    pts.push_back({-2.0 + 0.02 * i + (sigma_m > 0 ? noise(rng) : 0.0), sigma_m > 0 ? noise(rng) : 0.0, 0.0,
                   false, 0.0});
  }
  return pts;
}

// Distance from p to the fitted path, by dense sampling (every 0.5 mm), an
// estimate independent of the plan's own projection.
double DistanceToPath(const PathSpline& path, const Waypoint& p) {
  const int n = static_cast<int>(path.length_m() / 5e-4) + 2;
  int hint = 0;
  double best = INFINITY;
  for (int i = 0; i < n; ++i) {
    const Pose2 q = path.Evaluate(path.length_m() * i / (n - 1), &hint).pose;
    best = std::min(best, std::hypot(q.x - p.x_m, q.y - p.y_m));
  }
  return best;
}

TEST(PathPlanTest, NoisyLineIsFittedStraightWithinTolerance) {
  const Params p = TestParams();
  PathPlan plan(p);
  const std::vector<Waypoint> noisy = Line(0.001, 7);
  Message why;
  ASSERT_TRUE(plan.Prepare(FollowPath(noisy, 0.3), &why)) << why.view();
  // 1 mm of noise against a 5 mm tolerance: a handful of points carry the line.
  EXPECT_LE(plan.kept_points(), 6);
  EXPECT_LE(plan.max_deviation_m(), p.planner.path_tolerance_m);
  // Every input point within the tolerance (dense sampling: + 0.5 mm of grid error).
  for (const Waypoint& w : noisy) {
    EXPECT_LE(DistanceToPath(plan.spline(), w), p.planner.path_tolerance_m + 5e-4);
  }
  // And the path within 2 mm of the true line y = 0.
  int hint = 0;
  for (double s = 0.0; s <= plan.spline().length_m(); s += 0.005) {
    EXPECT_LE(std::abs(plan.spline().Evaluate(s, &hint).pose.y), 0.002) << "s " << s;
  }
  EXPECT_TRUE(plan.warning().empty()) << plan.warning().view();
}

TEST(PathPlanTest, NoisyLineKeepsTheCleanLinesSpeed) {
  const Params p = TestParams();
  PathPlan clean(p), noisy(p);
  Message why;
  ASSERT_TRUE(clean.Prepare(FollowPath(Line(0.0, 1), 0.3), &why));
  ASSERT_TRUE(noisy.Prepare(FollowPath(Line(0.001, 7), 0.3), &why));
  // Driving time L / mean speed within 10 % of the clean line's.
  const double t_clean = clean.spline().length_m() / clean.mean_speed_mps();
  const double t_noisy = noisy.spline().length_m() / noisy.mean_speed_mps();
  EXPECT_LE(t_noisy, 1.1 * t_clean);
  // Interpolated exactly (tolerance 0), the noise becomes curvature and the
  // profile crawls: the reason for the tolerance, and the warning says so.
  Params exact = p;
  exact.planner.path_tolerance_m = 0.0;
  PathPlan interpolated(exact);
  ASSERT_TRUE(interpolated.Prepare(FollowPath(Line(0.001, 7), 0.3), &why));
  EXPECT_EQ(interpolated.kept_points(), 201);
  EXPECT_EQ(interpolated.max_deviation_m(), 0.0);
  EXPECT_LT(interpolated.mean_speed_mps(), 0.5 * noisy.mean_speed_mps());
  EXPECT_FALSE(interpolated.warning().empty());
}

TEST(PathPlanTest, ClosedCurveStaysWithinToleranceOfEveryPoint) {
  // A circle of radius 0.5 m, 2 000 points with 1e-6 m rounding, closed.
  std::vector<Waypoint> pts;
  for (int i = 0; i <= 2000; ++i) {
    const double a = 2.0 * M_PI * i / 2000;
    pts.push_back({std::round(0.5 * std::cos(a) * 1e6) / 1e6, std::round(0.5 * std::sin(a) * 1e6) / 1e6,
                   0.0, false, 0.0});
  }
  pts.back() = pts.front();
  const Params p = TestParams();
  PathPlan plan(p);
  Message why;
  ASSERT_TRUE(plan.Prepare(FollowPath(pts, 0.5), &why)) << why.view();
  EXPECT_TRUE(plan.spline().closed());
  EXPECT_LT(plan.kept_points(), 100);
  for (int i = 0; i < 2000; i += 37) {
    EXPECT_LE(DistanceToPath(plan.spline(), pts[i]), p.planner.path_tolerance_m + 5e-4) << i;
  }
  // Its length is the circle's within the tolerance's effect: 2π·0.5 ± 2π·ε.
  EXPECT_NEAR(plan.spline().length_m(), M_PI, 2.0 * M_PI * p.planner.path_tolerance_m);
}

TEST(PathPlanTest, RefusesWhatCannotBeFittedAndSaysWhy) {
  PathPlan plan(TestParams(100));
  Message why;
  std::vector<Waypoint> many(101);
  for (int i = 0; i < 101; ++i) many[i] = {0.01 * i, 0.0, 0.0, false, 0.0};
  EXPECT_FALSE(plan.Prepare(FollowPath(many, 0.3), &why));
  EXPECT_NE(why.view().find("planner.max_path_points"), std::string_view::npos) << why.view();
  EXPECT_FALSE(plan.valid());
  EXPECT_EQ(plan.error().view(), why.view());
  // What ValidateCommand refuses is refused here, on the producer's side.
  const std::vector<Waypoint> off_field = {{0, 0, 0, false, 0}, {9, 0, 0, false, 0}};
  EXPECT_FALSE(plan.Prepare(FollowPath(off_field, 0.3), &why));
  EXPECT_NE(why.view().find("outside the field"), std::string_view::npos) << why.view();
  // A path that doubles back on itself has a cusp: it cannot be fitted.
  const std::vector<Waypoint> back = {{0, 0, 0, false, 0}, {0.5, 0, 0, false, 0}, {0, 0.0, 0, false, 0}};
  EXPECT_FALSE(plan.Prepare(FollowPath(back, 0.3), &why));
  EXPECT_NE(why.view().find("cannot be fitted"), std::string_view::npos) << why.view();
}

TEST(PathPlanTest, PrepareNeverAllocates) {
  PathPlan plan(TestParams());
  const std::vector<Waypoint> noisy = Line(0.001, 3);
  const Command c = FollowPath(noisy, 0.3);
  Message why;
  test::AllocationGuard guard;
  const bool ok = plan.Prepare(c, &why);
  const auto allocations = guard.count_this_thread();
  EXPECT_TRUE(ok);
  EXPECT_EQ(allocations, 0);
}

TEST(PathPlanTest, PoolHandsOutEachSlotOnceUntilReleased) {
  PathPlanPool pool(TestParams(100), 2);
  PathPlan* a = pool.Acquire();
  PathPlan* b = pool.Acquire();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  EXPECT_NE(a, b);
  EXPECT_EQ(pool.Acquire(), nullptr);  // both in use
  EXPECT_EQ(pool.in_use(), 2);
  a->Release();
  EXPECT_EQ(pool.Acquire(), a);
}

// The planner swaps a prepared plan in without allocating, drives it, and
// gives it back to the pool when the next command replaces it.
TEST(PathPlanTest, PlannerSwapsPlansInAndReleasesThem) {
  const Params p = TestParams(1000);
  Planner planner(p);
  PathPlanPool pool(p, 2);
  const std::vector<Waypoint> line = Line(0.0, 1);
  Message why;
  PathPlan* first = pool.Acquire();
  ASSERT_TRUE(first->Prepare(FollowPath(line, 0.3), &why));
  Command c = first->command();
  c.plan = first;
  bool accepted = false;
  std::int64_t allocations = 0;
  {
    test::AllocationGuard guard;
    accepted = planner.Accept(c, {-2, 0, 0}, 0.0);
    allocations = guard.count_this_thread();
  }
  EXPECT_TRUE(accepted);
  EXPECT_EQ(allocations, 0);
  EXPECT_EQ(planner.mode(), MotionMode::kPath);
  EXPECT_EQ(planner.path_plan(), first);
  for (int k = 1; k <= 20; ++k) planner.Step(0.052 * k, {-2, 0, 0});
  EXPECT_GT(planner.reference().pose.x, -2.0 + 0.01);  // the ghost drives the plan from its start
  EXPECT_EQ(pool.in_use(), 1);
  // A second path replaces the first: the first is free again.
  PathPlan* second = pool.Acquire();
  ASSERT_TRUE(second->Prepare(FollowPath(line, 0.2), &why));
  Command c2 = second->command();
  c2.plan = second;
  ASSERT_TRUE(planner.Accept(c2, {0, 0, 0}, 1.1));
  EXPECT_EQ(pool.in_use(), 1);
  EXPECT_EQ(pool.Acquire(), first);
  // A halt gives back the second.
  planner.Halt({0, 0, 0});
  EXPECT_EQ(pool.Acquire(), second);
}

}  // namespace
}  // namespace diffctl
