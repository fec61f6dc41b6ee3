// Tests of PolylineTracker (core/polyline.h): signs, ends, vertices, and the
// forward-window search through a figure-eight's crossing (docs/math.md §9).
#include "core/polyline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <vector>

#include "core/types.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_paths.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;
using test::P;

TEST(PolylineTrackerTest, StraightLineLeftIsPositive) {
  PolylineTracker tracker(4);
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0)}));
  // Travel along +x: left is +y. d = y exactly (rounding only).
  EXPECT_TRUE(Near(tracker.Update(0.5, 0.2), 0.2, {.abs = 1e-15}));
  EXPECT_TRUE(Near(tracker.Update(0.6, -0.3), -0.3, {.abs = 1e-15}));
  EXPECT_EQ(tracker.segment(), 0);
  EXPECT_TRUE(Near(tracker.arc_length_m(), 0.6, {.abs = 1e-15}));
  // Reversed direction of travel flips the sign.
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(1, 0), P(0, 0)}));
  EXPECT_TRUE(Near(tracker.Update(0.5, 0.2), -0.2, {.abs = 1e-15}));
}

TEST(PolylineTrackerTest, BeyondTheEndsItIsTheDistanceToTheEndPoint) {
  PolylineTracker tracker(4);
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0)}));
  // Before the start: |(−0.3, −0.4)| = 0.5, to the right.
  EXPECT_TRUE(Near(tracker.Update(-0.3, -0.4), -0.5, {.abs = 1e-15}));
  // Walk to the end, then past it: |(2.3, 0.4) − (2, 0)| = 0.5, to the left.
  tracker.Update(1.0, 0.0);
  tracker.Update(1.9, 0.0);
  EXPECT_TRUE(Near(tracker.Update(2.3, 0.4), 0.5, {.abs = 1e-15}));
  EXPECT_EQ(tracker.segment(), 1);
  EXPECT_TRUE(Near(tracker.Update(2.5, 0.0), 0.5, {.abs = 1e-15}));  // straight ahead: 0.5, sign +
}

// Along the unit square (0,0) → (1,0) → (1,1) → (0,1) → (0,0) in 5 cm steps,
// stopping 5 cm before the end.
void WalkTheSquare(PolylineTracker* tracker) {
  for (int i = 1; i < 80; ++i) {
    const double s = 0.05 * i;
    const int side = static_cast<int>(s);
    const double f = s - side;
    const double xy[4][2] = {{f, 0.0}, {1.0, f}, {1.0 - f, 1.0}, {0.0, 1.0 - f}};
    tracker->Update(xy[side][0], xy[side][1]);
  }
}

TEST(PolylineTrackerTest, AClosedPathWrapsFromItsEndToItsStart) {
  PolylineTracker tracker(8, /*window_ahead_m=*/0.5, /*window_behind_m=*/0.1);
  // A 1 m square, counter-clockwise, closed at (0, 0).
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(1, 1), P(0, 1), P(0, 0)}));
  EXPECT_TRUE(tracker.closed());
  WalkTheSquare(&tracker);
  EXPECT_EQ(tracker.segment(), 3);
  // 0.3 m past the closing point along +x, 0.01 m to the left: measured
  // against the first side, not as 0.3 m beyond the end.
  EXPECT_TRUE(Near(tracker.Update(0.3, 0.01), 0.01, {.abs = 1e-15}));
  EXPECT_EQ(tracker.segment(), 0);
  EXPECT_TRUE(Near(tracker.arc_length_m(), 0.3, {.abs = 1e-15}));
  // And back again, behind the start: on the last side (heading −y), 0.02 m
  // to its left, inside the square.
  tracker.Update(0.05, 0.0);
  EXPECT_TRUE(Near(tracker.Update(0.02, 0.05), 0.02, {.abs = 1e-15}));
  EXPECT_EQ(tracker.segment(), 3);
  // At the closing vertex the sign follows the bisector of the last and the
  // first side: outside the corner (−0.1, −0.1) is to the right.
  EXPECT_TRUE(Near(tracker.Update(-0.1, -0.1), -std::hypot(0.1, 0.1), {.abs = 1e-15}));
  // The same points open (the last one moved): no wrap, distance to the end.
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(1, 1), P(0, 1), P(0, 0.001)}));
  EXPECT_FALSE(tracker.closed());
  WalkTheSquare(&tracker);
  EXPECT_EQ(tracker.segment(), 3);
  EXPECT_GT(std::abs(tracker.Update(0.3, 0.01)), 0.29);
}

TEST(PolylineTrackerTest, VertexSignFollowsTheBisector) {
  PolylineTracker tracker(4);
  // Left turn at (1, 0).
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(1, 1)}));
  // Outside the corner (right of both segments): distance to the vertex |(0.2, −0.1)|.
  EXPECT_TRUE(Near(tracker.Update(1.2, -0.1), -std::hypot(0.2, 0.1), {.abs = 1e-15}));
  // Inside the corner: 0.1 from either segment, on the left.
  EXPECT_TRUE(Near(tracker.Update(0.9, 0.1), 0.1, {.abs = 1e-15}));
  // Further along the second segment (direction +y: left is −x).
  EXPECT_TRUE(Near(tracker.Update(1.2, 0.5), -0.2, {.abs = 1e-15}));
  EXPECT_EQ(tracker.segment(), 1);
}

TEST(PolylineTrackerTest, StaysOnItsBranchThroughAFigureEightCrossing) {
  // c(t) = (sin t, sin t cos t), t in [0, 2π]: crosses itself at the origin
  // (t = 0, π, 2π). 628 segments, ≈ 1 cm each.
  const int n = 628;
  std::vector<Waypoint> pts;
  for (int i = 0; i <= n; ++i) {
    const double t = kTwoPi * i / n;
    pts.push_back(P(std::sin(t), std::sin(t) * std::cos(t)));
  }
  PolylineTracker tracker(n + 1);
  ASSERT_TRUE(tracker.Set(pts));
  // A point 5 mm to the left of the true curve, moving along it in 1 mm steps.
  const double offset = 0.005;
  int previous_segment = 0;
  double worst = 0.0, worst_global = 0.0;
  for (int k = 0; k <= 20000; ++k) {
    const double t = kTwoPi * k / 20000;
    const double dx = std::cos(t), dy = std::cos(2.0 * t), speed = std::hypot(dx, dy);
    const double x = std::sin(t) - offset * dy / speed,
                 y = std::sin(t) * std::cos(t) + offset * dx / speed;
    const double d = tracker.Update(x, y);
    worst = std::max(worst, std::abs(d - offset));
    // The cursor moves forward only (never jumps to the other branch and
    // back); the path is closed, so from the last segment it may wrap to the
    // first, and at the start it may be on the last one.
    const int step = (tracker.segment() - previous_segment + n) % n;
    EXPECT_TRUE(step <= 1 || (k == 0 && step == n - 1)) << "k = " << k << ", step " << step;
    previous_segment = tracker.segment();
    // A global nearest search over all segments, for contrast.
    double global = std::numeric_limits<double>::infinity();
    for (int i = 0; i < n; ++i) {
      const double ax = pts[i].x_m, ay = pts[i].y_m, bx = pts[i + 1].x_m, by = pts[i + 1].y_m;
      const double len2 = (bx - ax) * (bx - ax) + (by - ay) * (by - ay);
      const double tau = std::clamp(((x - ax) * (bx - ax) + (y - ay) * (by - ay)) / len2, 0.0, 1.0);
      global = std::min(global, std::hypot(x - ax - tau * (bx - ax), y - ay - tau * (by - ay)));
    }
    worst_global = std::max(worst_global, std::abs(global - offset));
  }
  // The chords sag inside the curve by ≤ h²κ/8 ≈ (0.011)²·2/8 ≈ 3e-5 m (κ ≲ 2 on this
  // curve), and the offset curve's distance to the chords differs from 5 mm by that.
  EXPECT_LT(worst, 5e-5);
  EXPECT_TRUE(tracker.segment() == n - 1 || tracker.segment() == 0) << tracker.segment();
  // Near the crossing the other branch is closer than 5 mm: a global search is wrong there.
  EXPECT_GT(worst_global, 1e-3);
}

TEST(PolylineTrackerTest, RejectsBadInputAndResets) {
  PolylineTracker tracker(3);
  EXPECT_TRUE(std::isnan(tracker.Update(0.0, 0.0)));  // no polyline yet
  ASSERT_TRUE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0)}));
  EXPECT_FALSE(tracker.Set(std::vector<Waypoint>{P(0, 0)}));
  EXPECT_FALSE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(0, 0)}));
  EXPECT_FALSE(
      tracker.Set(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0), P(3, 0)}));  // > capacity
  EXPECT_FALSE(tracker.Set(std::vector<Waypoint>{P(0, 0), P(INFINITY, 0)}));
  EXPECT_EQ(tracker.size(), 3);
  tracker.Update(1.0, 0.0);
  tracker.Update(1.5, 0.1);
  EXPECT_EQ(tracker.segment(), 1);
  EXPECT_TRUE(std::isnan(tracker.Update(NAN, 0.0)));
  EXPECT_EQ(tracker.segment(), 1);  // unchanged
  tracker.Reset();
  EXPECT_EQ(tracker.segment(), 0);
  EXPECT_TRUE(Near(tracker.arc_length_m(), 0.0, {.abs = 0.0}));
  EXPECT_THROW(PolylineTracker(1), std::invalid_argument);
}

TEST(PolylineTrackerTest, SetAndUpdateDoNotAllocate) {
  std::vector<Waypoint> pts;
  for (int i = 0; i < 100; ++i) pts.push_back(P(0.01 * i, 0.1 * std::sin(0.1 * i)));
  PolylineTracker tracker(100);
  double sum = 0.0;
  test::AllocationGuard guard;
  const bool ok = tracker.Set(pts);
  for (int i = 0; i < 1000; ++i) sum += tracker.Update(0.001 * i, 0.01);
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(ok);
  EXPECT_TRUE(std::isfinite(sum));
}

}  // namespace
}  // namespace diffctl
