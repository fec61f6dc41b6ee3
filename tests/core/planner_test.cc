// Planner geometry and profiles (docs/math.md §3, §9, §10 P1–P2). Expected values
// are derived in the comments from the configured ramps.
#include "core/planner.h"

#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "core/pose_error.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_paths.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

Params TestParams(double period_s = 0.01) {
  Params p;
  p.controller.period_s = period_s;
  return p;
}

Command SetPoint(double x, double y) {
  Command c;
  c.type = CommandType::kSetPoint;
  c.target = {x, y, 0.0, false, 0.0};
  return c;
}

Command SetVelocity(double v, double angle) {
  Command c;
  c.type = CommandType::kSetVelocity;
  c.v_mps = v;
  c.angle_rad = angle;
  return c;
}

// Steps the planner with the robot sitting exactly on the reference (an ideal
// follower) and calls `f(t, reference)` each tick.
template <typename F>
void RunIdeal(Planner* planner, double t0, double t1, double dt, F f) {
  const int n = static_cast<int>(std::llround((t1 - t0) / dt));
  Pose2 robot = planner->reference().pose;
  for (int k = 0; k <= n; ++k) {
    const double t = t0 + k * dt;
    const Reference& r = planner->Step(t, robot);
    f(t, r);
    planner->Observe(PoseError{}, r.pose);
    robot = r.pose;
  }
}

TEST(VirtualPointTest, CorrectedEquations7And8) {
  // Anchor (1, 2, 0.3), θ_v = 0.4, X = 0.1, Y = 0: the point lies 0.1 m along
  // h₀ + θ_v = 0.7 rad from the anchor: (1 + 0.1 cos 0.7, 2 + 0.1 sin 0.7).
  const Pose2 p = VirtualPoint({1.0, 2.0, 0.3}, 0.4, 0.1, 0.0);
  EXPECT_TRUE(Near(p.x, 1.0 + 0.1 * std::cos(0.7), {.abs = 1e-15}));
  EXPECT_TRUE(Near(p.y, 2.0 + 0.1 * std::sin(0.7), {.abs = 1e-15}));
  EXPECT_TRUE(Near(p.h, 0.7, {.abs = 1e-15}));
  // With a lateral offset Y = 0.02 the point moves 0.02 m to the left of that
  // direction: + 0.02 (−sin 0.7, cos 0.7).
  const Pose2 q = VirtualPoint({1.0, 2.0, 0.3}, 0.4, 0.1, 0.02);
  EXPECT_TRUE(Near(q.x, p.x - 0.02 * std::sin(0.7), {.abs = 1e-15}));
  EXPECT_TRUE(Near(q.y, p.y + 0.02 * std::cos(0.7), {.abs = 1e-15}));
  // Errata 4: the chapter's eq. 8 rotated by θ_v twice and left out (x₀, y₀);
  // with h₀ = 0, θ_v = π/2 the correct point of X = 1 is (x₀, y₀ + 1).
  const Pose2 r = VirtualPoint({5.0, -1.0, 0.0}, kPi / 2, 1.0, 0.0);
  EXPECT_TRUE(Near(r.x, 5.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(r.y, 0.0, {.abs = 1e-15}));
}

TEST(PlannerTest, GhostVirtualPointsLieOnTheLegAtTheSpacing) {
  Params p = TestParams();
  Planner planner(p);
  // From (0.2, 0.1, 0) to (1.2, 0.1): ψ = 0, the points are (0.2 + kΔs, 0.1).
  ASSERT_TRUE(planner.Accept(SetPoint(1.2, 0.1), {0.2, 0.1, 0.0}, 0.0));
  planner.Step(0.0, {0.2, 0.1, 0.0});
  const auto points = planner.virtual_points();
  ASSERT_EQ(points.size(), static_cast<size_t>(Planner::kVirtualPointWindow));
  for (size_t k = 0; k < points.size(); ++k) {
    const double along = static_cast<double>(k + 1) * p.planner.spacing_m;
    EXPECT_TRUE(Near(points[k].x, 0.2 + along, {.abs = 1e-12})) << k;
    EXPECT_TRUE(Near(points[k].y, 0.1, {.abs = 1e-12})) << k;
  }
}

TEST(PlannerTest, TurnInPlaceThenLineEndsAtTheTargetAtRest) {
  Params p = TestParams(0.01);
  const PlannerRamps ramps = ResolvePlannerRamps(p);
  Planner planner(p);
  // Target straight to the left: θ_v = π/2 > turn_in_place_threshold, so the
  // ghost first turns on the spot. Heading trapezoid over π/2 with
  // Ω = 5 rad/s, α = 6.667 rad/s²: Ω²/α = 3.75 rad > π/2, so a triangle with
  // peak √(α·π/2) and duration 2√(π/(2α)).
  const double turn_s = 2.0 * std::sqrt(kPi / 2.0 / ramps.turn_accel_radps2);
  ASSERT_TRUE(planner.Accept(SetPoint(0.0, 1.0), {0.0, 0.0, 0.0}, 0.0));
  double max_v_in_turn = 0.0, max_accel = 0.0, max_y = -1.0, last_v = 0.0;
  RunIdeal(&planner, 0.0, 12.0, p.controller.period_s, [&](double t, const Reference& r) {
    if (t < turn_s - 0.02) {
      max_v_in_turn = std::max(max_v_in_turn, std::abs(r.twist.v));
      EXPECT_TRUE(Near(r.pose.x, 0.0, {.abs = 1e-15}));
      EXPECT_TRUE(Near(r.pose.y, 0.0, {.abs = 1e-15}));
    }
    max_accel = std::max(max_accel, std::abs(r.accel.v));
    max_y = std::max(max_y, r.pose.y);
    last_v = r.twist.v;
  });
  EXPECT_EQ(max_v_in_turn, 0.0);
  // The line trapezoid never passes the target and ends there at rest.
  EXPECT_LE(max_y, 1.0 + 1e-12);
  EXPECT_TRUE(Near(planner.reference().pose.y, 1.0, {.abs = 1e-12}));
  EXPECT_TRUE(Near(planner.reference().pose.h, kPi / 2, {.abs = 1e-12}));
  EXPECT_EQ(last_v, 0.0);
  // Tick-average speeds change by at most A_r per second (+ rounding).
  EXPECT_LE(max_accel, ramps.accel_mps2 * (1.0 + 1e-9));
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
  EXPECT_TRUE(planner.target().ghost_arrived);
}

TEST(PlannerTest, LineTrapezoidReachesCruiseSpeedAndDuration) {
  Params p = TestParams(0.01);
  const PlannerRamps ramps = ResolvePlannerRamps(p);
  Planner planner(p);
  // 2 m straight ahead at v_f = 0.3 m/s, A_r = 0.25 m/s²: ramps of
  // v²/2A = 0.18 m each, cruise 1.64 m; duration 2·v/A + 1.64/v = 2.4 + 5.4667 s.
  const double v = p.planner.speed_mps, a = ramps.accel_mps2;
  const double expected_s = 2.0 * v / a + (2.0 - v * v / a) / v;
  ASSERT_TRUE(planner.Accept(SetPoint(2.0, 0.0), {0.0, 0.0, 0.0}, 0.0));
  double peak = 0.0, t_stop = -1.0;
  RunIdeal(&planner, 0.0, 10.0, p.controller.period_s, [&](double t, const Reference& r) {
    peak = std::max(peak, r.twist.v);
    if (t_stop < 0.0 && t > 1.0 && r.twist.v == 0.0) t_stop = t;
  });
  EXPECT_TRUE(Near(peak, v, {.abs = 1e-12}));
  // The ghost stops within one tick of the trapezoid's end.
  EXPECT_TRUE(Near(t_stop, expected_s, {.abs = p.controller.period_s + 1e-9}));
}

TEST(PlannerTest, TrajectoryLegsAreAnchoredAtThePreviousTarget) {
  Params p = TestParams(0.01);
  Planner planner(p);
  const std::vector<Waypoint> square{{1, 0, 0, false, 0}, {1, 1, 0, false, 0}, {0, 1, 0, false, 0}};
  Command c;
  c.type = CommandType::kSetTrajectory;
  c.points = square;
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  // Every reference lies on the polyline (0,0)→(1,0)→(1,1)→(0,1): the
  // distance to the nearest edge is 0 (anchoring at targets, P2).
  double worst = 0.0;
  std::vector<int> indices;
  RunIdeal(&planner, 0.0, 40.0, p.controller.period_s, [&](double, const Reference& r) {
    const double d1 = std::abs(r.pose.y) + std::max(0.0, r.pose.x - 1.0);
    const double d2 = std::abs(r.pose.x - 1.0);
    const double d3 = std::abs(r.pose.y - 1.0);
    worst = std::max(worst, std::min({d1, d2, d3}));
    if (indices.empty() || indices.back() != planner.target().index)
      indices.push_back(planner.target().index);
  });
  EXPECT_LT(worst, 1e-12);
  EXPECT_EQ(indices, (std::vector<int>{0, 1, 2}));
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
  EXPECT_TRUE(Near(planner.reference().pose.x, 0.0, {.abs = 1e-12}));
  EXPECT_TRUE(Near(planner.reference().pose.y, 1.0, {.abs = 1e-12}));
}

TEST(PlannerTest, FinalHeadingIsTurnedTo) {
  Params p = TestParams(0.01);
  Planner planner(p);
  Command c = SetPoint(0.5, 0.0);
  c.target.has_heading = true;
  c.target.h_rad = -2.0;
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  RunIdeal(&planner, 0.0, 10.0, p.controller.period_s, [](double, const Reference&) {});
  EXPECT_TRUE(Near(planner.reference().pose.h, -2.0, {.abs = 1e-12}));
  EXPECT_EQ(planner.reference().twist.w, 0.0);
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
}

TEST(PlannerTest, SetVelocityRampsAndKeepsDirection) {
  Params p = TestParams(0.01);
  const PlannerRamps ramps = ResolvePlannerRamps(p);
  Planner planner(p);
  Command c = SetVelocity(0.2, 0.3);  // world frame, |θ_v| = 0.3 ≤ 0.5: no turn in place
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  // v reaches 0.2 m/s after 0.2/A_r = 0.8 s; after that the ghost moves along
  // 0.3 rad at 0.2 m/s: at t = 5 s it has travelled 0.2·5 − 0.2²/(2A_r).
  RunIdeal(&planner, 0.0, 5.0, p.controller.period_s, [](double, const Reference&) {});
  const Reference& r = planner.reference();
  const double travelled = 0.2 * 5.0 - 0.2 * 0.2 / (2.0 * ramps.accel_mps2);
  EXPECT_TRUE(Near(r.twist.v, 0.2, {.abs = 1e-12}));
  EXPECT_TRUE(Near(r.pose.h, 0.3, {.abs = 1e-15}));
  EXPECT_TRUE(Near(std::hypot(r.pose.x, r.pose.y), travelled, {.abs = 1e-9}));
  EXPECT_TRUE(Near(std::atan2(r.pose.y, r.pose.x), 0.3, {.abs = 1e-12}));
  EXPECT_EQ(planner.mode(), MotionMode::kVelocity);
}

TEST(PlannerTest, SetVelocityWithALargeTurnStopsTurnsAndGoes) {
  Params p = TestParams(0.01);
  Planner planner(p);
  Command c = SetVelocity(0.2, 0.0);
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  RunIdeal(&planner, 0.0, 3.0, p.controller.period_s, [](double, const Reference&) {});
  c.angle_rad = 1.3;  // > turn_in_place_threshold: stop, turn, go
  const Pose2 here = planner.reference().pose;
  ASSERT_TRUE(planner.Accept(c, here, 3.01));
  bool stopped = false;
  double min_v = 1.0;
  RunIdeal(&planner, 3.01, 12.0, p.controller.period_s, [&](double, const Reference& r) {
    min_v = std::min(min_v, r.twist.v);
    if (r.twist.v == 0.0 && std::abs(r.twist.w) > 0.0) stopped = true;  // turning on the spot
  });
  EXPECT_TRUE(stopped);
  EXPECT_GE(min_v, 0.0);  // it never reverses
  EXPECT_TRUE(Near(planner.reference().pose.h, 1.3, {.abs = 1e-12}));
  EXPECT_TRUE(Near(planner.reference().twist.v, 0.2, {.abs = 1e-12}));
}

TEST(PlannerTest, SetPointWhileMovingElsewhereStopsThenReachesTheTarget) {
  Params p = TestParams(0.01);
  Planner planner(p);
  Command c = SetVelocity(0.3, 0.0);
  c.has_w = true;
  c.w_radps = 0.4;  // on an arc, so the stop also turns the ghost a little
  ASSERT_TRUE(planner.Accept(c, {}, 0.0));
  RunIdeal(&planner, 0.0, 2.0, 0.01, [](double, const Reference&) {});
  // The target is behind and to the side: the ghost comes to rest on its arc
  // first, then turns to face the target from where it stopped, and drives.
  const Pose2 here = planner.reference().pose;
  ASSERT_TRUE(planner.Accept(SetPoint(here.x - 0.5, here.y + 0.8), here, 2.01));
  RunIdeal(&planner, 2.01, 20.0, 0.01, [](double, const Reference&) {});
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
  EXPECT_TRUE(Near(planner.reference().pose.x, here.x - 0.5, {.abs = 1e-9}));
  EXPECT_TRUE(Near(planner.reference().pose.y, here.y + 0.8, {.abs = 1e-9}));
}

TEST(PlannerTest, SetAngularVelocityTurnsOnTheSpot) {
  Params p = TestParams(0.01);
  Planner planner(p);
  Command c;
  c.type = CommandType::kSetAngularVelocity;
  c.w_radps = -1.0;
  ASSERT_TRUE(planner.Accept(c, {0.3, 0.4, 0.0}, 0.0));
  RunIdeal(&planner, 0.0, 2.0, p.controller.period_s, [](double, const Reference&) {});
  EXPECT_TRUE(Near(planner.reference().twist.w, -1.0, {.abs = 1e-12}));
  EXPECT_TRUE(Near(planner.reference().pose.x, 0.3, {.abs = 1e-12}));
  EXPECT_TRUE(Near(planner.reference().pose.y, 0.4, {.abs = 1e-12}));
}

TEST(PlannerTest, HaltBypassesTheLaw) {
  Params p = TestParams();
  Planner planner(p);
  ASSERT_TRUE(planner.Accept(SetPoint(1.0, 0.0), {}, 0.0));
  planner.Step(0.0, {});
  planner.Halt({0.1, 0.0, 0.0});
  const Reference& r = planner.Step(0.01, {0.1, 0.0, 0.0});
  EXPECT_FALSE(r.track);
  EXPECT_EQ(r.twist.v, 0.0);
  EXPECT_EQ(planner.mode(), MotionMode::kHalted);
}

TEST(PlannerTest, LeashStopsTheGhostWhenTheRobotDoesNotFollow) {
  Params p = TestParams(0.01);
  Planner planner(p);
  Command c = SetVelocity(0.3, 0.0);
  ASSERT_TRUE(planner.Accept(c, {}, 0.0));
  // The robot stays at the origin (a blocked robot): the ghost slows from
  // x_e = x_l and stands still by x_e = 2 x_l (docs/math.md §3), plus the slew of
  // the leash rate (0.5 s at up to 0.3 m/s) and the ramp.
  for (int k = 0; k < 2000; ++k) {
    const Reference& r = planner.Step(k * 0.01, {});
    planner.Observe(ComputePoseError({}, r.pose), {});
  }
  const double lead = planner.reference().pose.x;
  EXPECT_GT(lead, p.planner.leash_m);
  EXPECT_LT(lead, 2.0 * p.planner.leash_m + 0.3 * 0.5);
  EXPECT_TRUE(Near(planner.reference().twist.v, 0.0, {.abs = 1e-12}));
}

TEST(PlannerTest, ChapterModeJumpsFromPointToPoint) {
  Params p = TestParams(0.052);
  p.planner.mode = PlannerMode::kChapter;
  Planner planner(p);
  ASSERT_TRUE(planner.Accept(SetPoint(1.0, 0.0), {0.0, 0.0, 0.0}, 0.0));
  // q_d is virtual point k = 1 at Δs along ψ; v_r is the commanded speed.
  Reference r = planner.Step(0.0, {});
  EXPECT_TRUE(Near(r.pose.x, p.planner.spacing_m, {.abs = 1e-15}));
  EXPECT_TRUE(Near(r.twist.v, p.planner.speed_mps, {.abs = 1e-15}));
  // Inside the window (|x_e| ≤ 16 mm, |y_e| ≤ 10 mm, |h_e| ≤ 0.5): achieved, k = 2.
  planner.Observe({0.01, 0.005, 0.1}, {});
  EXPECT_EQ(planner.counters().achieved, 1);
  r = planner.Step(0.052, {});
  EXPECT_TRUE(Near(r.pose.x, 2.0 * p.planner.spacing_m, {.abs = 1e-15}));
  // Past it (x_e < −16 mm) before being inside: missed, k = 3.
  planner.Observe({-0.02, 0.02, 0.0}, {});
  EXPECT_EQ(planner.counters().missed, 1);
  r = planner.Step(0.104, {});
  EXPECT_TRUE(Near(r.pose.x, 3.0 * p.planner.spacing_m, {.abs = 1e-15}));
  // Neither: k stays.
  planner.Observe({0.03, 0.0, 0.0}, {});
  r = planner.Step(0.156, {});
  EXPECT_TRUE(Near(r.pose.x, 3.0 * p.planner.spacing_m, {.abs = 1e-15}));
  // The supervisor's arrival ends the (last) leg: hold at (x_T, y_T, ψ).
  planner.OnArrival(0, {0.99, 0.0, 0.0}, 3.0);
  r = planner.Step(3.0, {0.99, 0.0, 0.0});
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
  EXPECT_TRUE(Near(r.pose.x, 1.0, {.abs = 1e-15}));
  EXPECT_EQ(r.twist.v, 0.0);
}

TEST(PlannerTest, ChapterTurnPhaseHoldsSpeedAtZero) {
  Params p = TestParams(0.052);
  p.planner.mode = PlannerMode::kChapter;
  Planner planner(p);
  ASSERT_TRUE(planner.Accept(SetPoint(-1.0, 0.0), {0.0, 0.0, 0.0}, 0.0));
  // θ_v = π: the chapter's turn, ω_r → min(2, √(6|err|)) at ≤ 3 rad/s².
  double prev_w = 0.0, max_dw = 0.0;
  int k = 0;
  for (; k < 200; ++k) {
    const Reference& r = planner.Step(k * 0.052, {});
    if (r.kind != ReferenceKind::kTurn) break;
    EXPECT_EQ(r.twist.v, 0.0);
    EXPECT_LE(std::abs(r.twist.w), 2.0 + 1e-12);
    max_dw = std::max(max_dw, std::abs(r.twist.w - prev_w));
    prev_w = r.twist.w;
  }
  EXPECT_LE(max_dw, 3.0 * 0.052 + 1e-12);
  ASSERT_LT(k, 200);
  // After the snap the reference heads at ψ = π (wrapped to −π).
  EXPECT_TRUE(test::AngleNear(planner.reference().pose.h, kPi, {.abs = 1e-12}));
}

TEST(PlannerTest, FollowPathOfTenThousandPointsWithoutAllocating) {
  Params p = TestParams(0.01);
  p.planner.max_path_points = 12000;
  p.planner.path_tolerance_m = 0.0;  // through every point: the circle to the spline's accuracy
  Planner planner(p);
  // A circle of radius 1 m through 10 000 points, starting at the origin
  // heading +x (the robot's pose): one lap at 0.3 m/s.
  const std::vector<Waypoint> pts = test::CircleFromOrigin(10000, 1.0);
  Command c;
  c.type = CommandType::kFollowPath;
  c.v_mps = 0.3;
  c.points = pts;
  double worst_radius = 0.0;
  int steps = 0;
  {
    test::AllocationGuard guard;
    ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
    Pose2 robot{};
    for (int k = 0; k < 3000; ++k) {
      const Reference& r = planner.Step(k * 0.01, robot);
      robot = r.pose;
      worst_radius = std::max(worst_radius, std::abs(std::hypot(r.pose.x, r.pose.y - 1.0) - 1.0));
      ++steps;
    }
    const int allocations = guard.count();
    EXPECT_EQ(allocations, 0);
  }
  EXPECT_EQ(steps, 3000);
  // On the circle to the spline's accuracy; back at the start, at rest.
  EXPECT_LT(worst_radius, 1e-6);
  EXPECT_EQ(planner.mode(), MotionMode::kHold);
  EXPECT_TRUE(Near(planner.reference().pose.x, 0.0, {.abs = 1e-6}));
  EXPECT_TRUE(Near(planner.reference().pose.y, 0.0, {.abs = 1e-6}));
  EXPECT_EQ(planner.reference().twist.v, 0.0);
}

TEST(PlannerTest, FollowPathSlowsForCurvature) {
  Params p = TestParams(0.01);
  Planner planner(p);
  // A circle of radius 0.05 m: at 0.3 m/s, ω = 6 rad/s > Ω = 5 rad/s, and the
  // outer wheel would turn at v(1 + κL/2)/R = 0.3·1.7/0.025 > 20/1.2 rad/s,
  // so the ghost slows to v ≤ min(Ω r, (Rω_w,max/1.2)/(1 + L/2r)).
  const std::vector<Waypoint> pts = test::CircleFromOrigin(200, 0.05);
  Command c;
  c.type = CommandType::kFollowPath;
  c.v_mps = 0.3;
  c.points = pts;
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  const double v_limit = std::min(5.0 * 0.05, (0.025 * 20.0 / 1.2) / (1.0 + 0.07 / (2.0 * 0.05)));
  double peak = 0.0;
  RunIdeal(&planner, 0.0, 10.0, 0.01,
           [&](double, const Reference& r) { peak = std::max(peak, r.twist.v); });
  EXPECT_LE(peak, v_limit * 1.01);  // 1 %: tick averages of a sampled limit
  EXPECT_GT(peak, v_limit * 0.9);
}

// A cycle that runs late or early (a real-time task's jitter) must not make
// the path's reference speed jump: its ring of ghost poses runs two ticks
// ahead, and a step divided by another cycle's time read 0.3·10/13 m/s here,
// an acceleration feed-forward of −7 m/s² and back.
TEST(PlannerTest, FollowPathSpeedIgnoresCycleJitter) {
  Params p = TestParams(0.01);
  Planner planner(p);
  std::vector<Waypoint> line;
  for (int i = 0; i <= 200; ++i) line.push_back(test::P(0.01 * i, 0.0));  // 2 m along x
  Command c;
  c.type = CommandType::kFollowPath;
  c.v_mps = 0.3;
  c.points = line;
  ASSERT_TRUE(planner.Accept(c, {0.0, 0.0, 0.0}, 0.0));
  double v_min = 1e9, v_max = 0.0, a_peak = 0.0, t = 0.0;
  for (int k = 1; k <= 650; ++k) {
    // The built-in A_r = 0.25 m/s² reaches 0.3 m/s at 1.2 s (0.18 m) and
    // brakes from 1.82 m (6.67 s). From 1.3 s every 7th cycle wakes 3 ms late
    // and every 11th 2 ms early.
    const bool jitter = k >= 130;
    t = 0.01 * k + (jitter && k % 7 == 0 ? 0.003 : 0.0) - (jitter && k % 11 == 0 ? 0.002 : 0.0);
    const Reference& r = planner.Step(t, planner.reference().pose);
    planner.Observe(PoseError{}, r.pose);
    if (k >= 150 && k <= 600) {
      v_min = std::min(v_min, r.twist.v);
      v_max = std::max(v_max, r.twist.v);
      a_peak = std::max(a_peak, std::abs(r.accel.v));
    }
  }
  EXPECT_TRUE(Near(v_min, 0.3, {.abs = 1e-9}));
  EXPECT_TRUE(Near(v_max, 0.3, {.abs = 1e-9}));
  EXPECT_LT(a_peak, 1e-6);
}

TEST(PlannerTest, AcceptRejectsWhatDoesNotFit) {
  Params p = TestParams();
  p.planner.max_trajectory_points = 2;
  Planner planner(p);
  const std::vector<Waypoint> three{{1, 0, 0, false, 0}, {1, 1, 0, false, 0}, {0, 1, 0, false, 0}};
  Command c;
  c.type = CommandType::kSetTrajectory;
  c.points = three;
  EXPECT_FALSE(planner.Accept(c, {}, 0.0));
  EXPECT_EQ(planner.mode(), MotionMode::kIdle);
}

}  // namespace
}  // namespace diffctl
