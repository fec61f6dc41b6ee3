// Tests of PathSpline (core/spline.h): interpolation, C² continuity, arc-length
// parametrisation, accuracy on a circle and on a figure-eight (docs/math.md §9),
// input validation, no allocation.
#include "core/spline.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "tests/core/alloc_guard.h"
#include "tests/core/test_paths.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::Circle;
using test::Near;
using test::P;
using test::RandomPath;

// The figure-eight c(t) = (sin t, sin t cos t), t in [0, 2π): ~2 m × 1 m, crossing at 0.
struct FigureEight {
  static double X(double t) { return std::sin(t); }
  static double Y(double t) { return std::sin(t) * std::cos(t); }
  static double Dx(double t) { return std::cos(t); }
  static double Dy(double t) { return std::cos(2.0 * t); }
  static double Ddx(double t) { return -std::sin(t); }
  static double Ddy(double t) { return -2.0 * std::sin(2.0 * t); }
};

// Dense table (t_k, s_k) of the figure-eight's arc length, by Simpson's rule on
// |c'(t)| (error ~ Δt⁴ ≈ 1e-17 per step: negligible).
struct ArcTable {
  std::vector<double> t, s;
  explicit ArcTable(int steps) {
    t.resize(steps + 1);
    s.resize(steps + 1);
    const double dt = kTwoPi / steps;
    const auto speed = [](double u) { return std::hypot(FigureEight::Dx(u), FigureEight::Dy(u)); };
    for (int k = 0; k <= steps; ++k) {
      t[k] = dt * k;
      s[k] = k == 0 ? 0.0
                    : s[k - 1] +
                          dt / 6.0 * (speed(t[k - 1]) + 4.0 * speed(t[k] - dt / 2) + speed(t[k]));
    }
  }
  double TAt(double sq) const {  // t at arc length sq, linear between table entries
    const auto it = std::lower_bound(s.begin(), s.end(), sq);
    const size_t k = std::clamp<size_t>(it - s.begin(), 1, s.size() - 1);
    return t[k - 1] + (t[k] - t[k - 1]) * (sq - s[k - 1]) / (s[k] - s[k - 1]);
  }
};

// Points of the figure-eight ~`spacing` m apart in arc length, closed.
std::vector<Waypoint> FigureEightPoints(const ArcTable& table, double spacing) {
  const double length = table.s.back();
  const int n = static_cast<int>(std::lround(length / spacing));
  std::vector<Waypoint> pts;
  for (int i = 0; i < n; ++i) {
    const double t = table.TAt(length * i / n);
    pts.push_back(P(FigureEight::X(t), FigureEight::Y(t)));
  }
  pts.push_back(pts.front());
  return pts;
}

// Length of the fitted curve between s = 0 and s = s_end measured independently
// of the parametrisation: chords of Evaluate() at m equal steps, with Richardson
// extrapolation (chord sum = length − C/m² + O(1/m⁴)).
double ChordLength(const PathSpline& spline, double s_end, int m) {
  const auto chords = [&](int steps) {
    int hint = 0;
    PathSpline::Sample prev = spline.Evaluate(0.0, &hint);
    double sum = 0.0;
    for (int k = 1; k <= steps; ++k) {
      const PathSpline::Sample cur = spline.Evaluate(s_end * k / steps, &hint);
      sum += std::hypot(cur.pose.x - prev.pose.x, cur.pose.y - prev.pose.y);
      prev = cur;
    }
    return sum;
  };
  return (4.0 * chords(2 * m) - chords(m)) / 3.0;
}

TEST(PathSplineTest, StraightLineFromTwoPoints) {
  PathSpline spline(8);
  const std::vector<Waypoint> pts{P(1.0, 1.0), P(4.0, 5.0)};
  ASSERT_TRUE(spline.Fit(pts));
  EXPECT_FALSE(spline.closed());
  EXPECT_EQ(spline.size(), 2);
  // L = |(3, 4)| = 5 m; the Gauss rule integrates the constant speed to rounding.
  EXPECT_TRUE(Near(spline.length_m(), 5.0, {.abs = 1e-14}));
  int hint = 0;
  for (double s : {0.0, 1.0, 2.5, 5.0}) {
    const PathSpline::Sample p = spline.Evaluate(s, &hint);
    // r(s) = (1, 1) + s (0.6, 0.8), h = atan2(4, 3), κ = κ' = 0; rounding only.
    EXPECT_TRUE(Near(p.pose.x, 1.0 + 0.6 * s, {.abs = 1e-13}));
    EXPECT_TRUE(Near(p.pose.y, 1.0 + 0.8 * s, {.abs = 1e-13}));
    EXPECT_TRUE(AngleNear(p.pose.h, std::atan2(4.0, 3.0), {.abs = 1e-14}));
    EXPECT_TRUE(Near(p.curvature_1pm, 0.0, {.abs = 1e-14}));
    EXPECT_TRUE(Near(p.dcurvature_ds_1pm2, 0.0, {.abs = 1e-14}));
  }
  // Clamped outside [0, L] on an open path.
  EXPECT_TRUE(Near(spline.Evaluate(-1.0, &hint).pose.x, 1.0, {.abs = 1e-14}));
  EXPECT_TRUE(Near(spline.Evaluate(9.0, &hint).pose.y, 5.0, {.abs = 1e-13}));
}

TEST(PathSplineTest, InterpolatesEveryPointAtItsArcLength) {
  const std::vector<Waypoint> pts = RandomPath(200, 7);
  PathSpline spline(256);
  ASSERT_TRUE(spline.Fit(pts));
  ASSERT_EQ(spline.size(), 200);
  ASSERT_EQ(spline.segment_count(), 199);
  int hint = 0;
  for (int i = 0; i < 200; ++i) {
    const PathSpline::Sample p = spline.Evaluate(spline.knot_arc_length_m(i), &hint);
    // Spec: within 1e-9 m (the knot is the cubic's t = 0 or t = h: rounding only).
    EXPECT_TRUE(Near(p.pose.x, pts[i].x_m, {.abs = 1e-9})) << "point " << i;
    EXPECT_TRUE(Near(p.pose.y, pts[i].y_m, {.abs = 1e-9})) << "point " << i;
  }
  EXPECT_TRUE(Near(spline.knot_arc_length_m(199), spline.length_m(), {.abs = 0.0}));
}

// r(s) continuous with r' = (cos h, sin h) and r'' = κ n: C² in arc length ⇔
// position, heading and curvature agree from both sides of every knot.
void ExpectC2AtKnots(const PathSpline& spline) {
  const int m = spline.segment_count();
  for (int i = spline.closed() ? 0 : 1; i < m; ++i) {
    const int left = i == 0 ? m - 1 : i - 1;
    const double s_left = i == 0 ? spline.length_m() : spline.knot_arc_length_m(i);
    const PathSpline::Sample a = spline.EvaluateOnSegment(left, s_left);
    const PathSpline::Sample b = spline.EvaluateOnSegment(i, spline.knot_arc_length_m(i));
    // Both sides come from the same knot values and M_i: rounding of O(1) numbers.
    EXPECT_TRUE(Near(a.pose.x, b.pose.x, {.abs = 1e-12})) << "knot " << i;
    EXPECT_TRUE(Near(a.pose.y, b.pose.y, {.abs = 1e-12})) << "knot " << i;
    EXPECT_TRUE(AngleNear(a.pose.h, b.pose.h, {.abs = 1e-10})) << "knot " << i;
    EXPECT_TRUE(Near(a.curvature_1pm, b.curvature_1pm, {.abs = 1e-8, .rel = 1e-10}))
        << "knot " << i;
  }
}

TEST(PathSplineTest, C2ContinuousAtKnotsOpen) {
  PathSpline spline(64);
  ASSERT_TRUE(spline.Fit(RandomPath(50, 11)));
  ExpectC2AtKnots(spline);
  // Natural ends: r'' = 0, so κ = 0 at both ends (rounding).
  int hint = 0;
  EXPECT_TRUE(Near(spline.Evaluate(0.0, &hint).curvature_1pm, 0.0, {.abs = 1e-10}));
  EXPECT_TRUE(Near(spline.Evaluate(spline.length_m(), &hint).curvature_1pm, 0.0, {.abs = 1e-10}));
}

TEST(PathSplineTest, C2ContinuousAcrossTheClosure) {
  // An irregular closed loop: a perturbed circle of 40 points.
  std::vector<Waypoint> pts;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> radius(0.8, 1.2);
  for (int i = 0; i < 40; ++i) {
    const double a = kTwoPi * i / 40, r = radius(rng);
    pts.push_back(P(r * std::cos(a), r * std::sin(a)));
  }
  pts.push_back(pts.front());
  PathSpline spline(64);
  ASSERT_TRUE(spline.Fit(pts));
  EXPECT_TRUE(spline.closed());
  EXPECT_EQ(spline.size(), 40);
  EXPECT_EQ(spline.segment_count(), 40);
  ExpectC2AtKnots(spline);  // includes knot 0 = the closure
  // Wrapped modulo L: s and s + L and s − L are the same point.
  int hint = 0;
  const double L = spline.length_m();
  const PathSpline::Sample a = spline.Evaluate(0.3, &hint);
  const PathSpline::Sample b = spline.Evaluate(0.3 + L, &hint);
  const PathSpline::Sample c = spline.Evaluate(0.3 - L, &hint);
  // fmod of s + L loses ~ulp(L) ≈ 1e-15 m of s.
  EXPECT_TRUE(Near(a.pose.x, b.pose.x, {.abs = 1e-12}));
  EXPECT_TRUE(Near(a.pose.y, c.pose.y, {.abs = 1e-12}));
}

TEST(PathSplineTest, CurvatureDerivativeMatchesFiniteDifference) {
  PathSpline spline(64);
  ASSERT_TRUE(spline.Fit(RandomPath(30, 5)));
  int hint = 0;
  for (int i = 0; i < spline.segment_count(); ++i) {
    // Mid-segment (κ' is smooth inside a segment; it jumps at knots).
    const double s = 0.5 * (spline.knot_arc_length_m(i) + spline.knot_arc_length_m(i + 1));
    const double d = 1e-5;
    const double k_plus = spline.Evaluate(s + d, &hint).curvature_1pm;
    const double k_minus = spline.Evaluate(s - d, &hint).curvature_1pm;
    const double fd = (k_plus - k_minus) / (2.0 * d);
    // Central difference: truncation κ'''d²/6 (≲ 1e-7 here) + rounding ~1e-16/d ≈ 1e-11;
    // κ''' of these paths is ≲ 1e3 1/m⁴.
    EXPECT_TRUE(Near(spline.Evaluate(s, &hint).dcurvature_ds_1pm2, fd, {.abs = 1e-6, .rel = 1e-6}))
        << "segment " << i;
    // dr/ds heading: central difference of the position is the unit tangent.
    const PathSpline::Sample p = spline.Evaluate(s + d, &hint), q = spline.Evaluate(s - d, &hint);
    EXPECT_TRUE(AngleNear(spline.Evaluate(s, &hint).pose.h,
                          std::atan2(p.pose.y - q.pose.y, p.pose.x - q.pose.x), {.abs = 1e-8}));
  }
}

TEST(PathSplineTest, ParametrisedByArcLength) {
  // Coarse closed square (segments 1 m: Newton refinement everywhere), a random
  // path (both branches), and a figure-eight of 100 points ≈ 6 cm apart (the
  // Hermite inverse alone everywhere, with errors nearest its 1e-11 m check).
  const std::vector<Waypoint> square{P(0, 0), P(1, 0), P(1, 1), P(0, 1), P(0, 0)};
  std::vector<Waypoint> eight;
  for (int i = 0; i <= 100; ++i) {
    const double t = kTwoPi * (i % 100) / 100;
    eight.push_back(P(FigureEight::X(t), FigureEight::Y(t)));
  }
  for (const std::vector<Waypoint>& pts : {square, RandomPath(40, 9), eight}) {
    PathSpline spline(128);
    ASSERT_TRUE(spline.Fit(pts));
    const double L = spline.length_m();
    for (double fraction : {0.13, 0.5, 0.77, 1.0}) {
      const double s = fraction * L;
      // Richardson-extrapolated chord length with 4000 steps: remainder O(Δ⁴κ⁴) and
      // rounding ~1e-13 m, far below the 1e-9 m required of the parametrisation.
      EXPECT_TRUE(Near(ChordLength(spline, s, 4000), s, {.abs = 1e-9})) << "s = " << s;
    }
    // Locally |dr/ds| = 1: the chord of an arc of length 2δ around s (knots
    // included, where a per-segment length error would show as a jump) is
    // 2δ − κ²δ³/3 + O(κκ'δ⁴, κ⁴δ⁵) (≲ 1e-14 m for δ = 1e-4, κ ≲ 20 here);
    // rounding of O(1) coordinates ~1e-15 m.
    int hint = 0;
    const double delta = 1e-4;
    const auto check = [&](double s) {
      const PathSpline::Sample a = spline.Evaluate(s - delta, &hint);
      const PathSpline::Sample m = spline.Evaluate(s, &hint);
      const PathSpline::Sample b = spline.Evaluate(s + delta, &hint);
      const double expected =
          2.0 * delta - m.curvature_1pm * m.curvature_1pm * delta * delta * delta / 3.0;
      EXPECT_TRUE(
          Near(std::hypot(b.pose.x - a.pose.x, b.pose.y - a.pose.y), expected, {.abs = 1e-12}))
          << "s = " << s << ", κ = " << m.curvature_1pm;
    };
    for (int i = 0; i <= 400; ++i) check(std::clamp(L * i / 400.0, delta, L - delta));
    for (int i = 1; i < spline.segment_count(); ++i) check(spline.knot_arc_length_m(i));
  }
}

TEST(PathSplineTest, CircleThroughPointsTwoCentimetresApart) {
  // 314 points on the unit circle: spacing 2 sin(π/314) ≈ 0.0200 m.
  PathSpline spline(400);
  ASSERT_TRUE(spline.Fit(Circle(314, 1.0, true)));
  ASSERT_TRUE(spline.closed());
  // Spec: L = 2π within 1e-6 (the spline is within ~h⁴/384 ≈ 4e-10 m of the circle).
  EXPECT_TRUE(Near(spline.length_m(), kTwoPi, {.abs = 1e-6}));
  int hint = 0;
  for (int i = 0; i < 3000; ++i) {
    const PathSpline::Sample p = spline.Evaluate(spline.length_m() * i / 3000.0, &hint);
    const double a = std::atan2(p.pose.y, p.pose.x);
    // κ = 1/r = 1 within 1e-4 (spline's r'' error ~ h²/12 ≈ 3e-5); on the circle within 1e-8.
    EXPECT_TRUE(Near(p.curvature_1pm, 1.0, {.abs = 1e-4})) << i;
    EXPECT_TRUE(Near(std::hypot(p.pose.x, p.pose.y), 1.0, {.abs = 1e-8})) << i;
    // CCW: tangent = polar angle + π/2 (error ~ h³ ≈ 1e-6 rad at most).
    EXPECT_TRUE(AngleNear(p.pose.h, a + kPi / 2, {.abs = 1e-6})) << i;
    EXPECT_GE(p.pose.h, -kPi);
    EXPECT_LT(p.pose.h, kPi);
  }
}

TEST(PathSplineTest, FigureEightWithinOneMicrometreOfTheTrueCurve) {
  const ArcTable table(200000);
  const std::vector<Waypoint> pts = FigureEightPoints(table, 0.02);
  PathSpline spline(1000);
  ASSERT_TRUE(spline.Fit(pts));
  ASSERT_TRUE(spline.closed());
  // The spline's length is the curve's (table by Simpson, ~1e-12) within the
  // spline's approximation error (≲ 1e-6 relative).
  EXPECT_TRUE(Near(spline.length_m(), table.s.back(), {.abs = 1e-6}));
  int hint = 0;
  double worst_distance = 0.0, worst_heading = 0.0;
  const int samples = 20 * spline.segment_count();
  for (int i = 0; i < samples; ++i) {
    const double s = spline.length_m() * i / samples;
    const PathSpline::Sample p = spline.Evaluate(s, &hint);
    // Foot of the perpendicular on the true curve: Newton on g(t) = (c(t) − p)·c'(t),
    // started at the t of the same arc length.
    double t = table.TAt(s);
    for (int it = 0; it < 6; ++it) {
      const double ex = FigureEight::X(t) - p.pose.x, ey = FigureEight::Y(t) - p.pose.y;
      const double g = ex * FigureEight::Dx(t) + ey * FigureEight::Dy(t);
      const double dg = FigureEight::Dx(t) * FigureEight::Dx(t) +
                        FigureEight::Dy(t) * FigureEight::Dy(t) + ex * FigureEight::Ddx(t) +
                        ey * FigureEight::Ddy(t);
      t -= g / dg;
    }
    const double distance = std::hypot(FigureEight::X(t) - p.pose.x, FigureEight::Y(t) - p.pose.y);
    const double true_heading = std::atan2(FigureEight::Dy(t), FigureEight::Dx(t));
    worst_distance = std::max(worst_distance, distance);
    worst_heading = std::max(worst_heading, std::abs(WrapAngle(p.pose.h - true_heading)));
  }
  // docs/math.md §9: within 1 µm of the true curve.
  EXPECT_LT(worst_distance, 1e-6);
  // Heading error of a cubic spline is O(h³ c'''') ≈ 1e-5 rad at 2 cm spacing.
  EXPECT_LT(worst_heading, 1e-4);
  char text[64];
  std::snprintf(text, sizeof text, "%.3g m, %.3g rad", worst_distance, worst_heading);
  RecordProperty("worst_distance_heading", text);
}

TEST(PathSplineTest, TenThousandPoints) {
  // A sine wave, 10 000 points 1 cm apart in x.
  std::vector<Waypoint> pts;
  for (int i = 0; i < 10000; ++i) pts.push_back(P(0.01 * i, 0.5 * std::sin(0.01 * i)));
  PathSpline spline(10000);
  ASSERT_TRUE(spline.Fit(pts));
  EXPECT_EQ(spline.size(), 10000);
  int hint = 0;
  for (int i = 0; i < 10000; i += 37) {
    const PathSpline::Sample p = spline.Evaluate(spline.knot_arc_length_m(i), &hint);
    EXPECT_TRUE(Near(p.pose.y, pts[i].y_m, {.abs = 1e-9})) << i;  // spec tolerance
  }
  // Between the knots the spline follows y = sin(x)/2: κ = −y''/(1 + y'²)^{3/2}
  // with y' = cos(x)/2, y'' = −sin(x)/2; natural ends perturb only a few cm near the ends.
  const PathSpline::Sample mid = spline.Evaluate(0.5 * spline.length_m(), &hint);
  const double yp = 0.5 * std::cos(mid.pose.x), ypp = -0.5 * std::sin(mid.pose.x);
  EXPECT_TRUE(Near(mid.curvature_1pm, ypp / std::pow(1.0 + yp * yp, 1.5), {.abs = 1e-5}));
  // Random access far from the hint goes through the binary search.
  hint = 0;
  const PathSpline::Sample far = spline.Evaluate(spline.knot_arc_length_m(9000), &hint);
  EXPECT_EQ(hint, 9000);
  EXPECT_TRUE(Near(far.pose.x, 90.0, {.abs = 1e-9}));
}

TEST(PathSplineTest, RejectsDegenerateInputAndKeepsThePreviousFit) {
  PathSpline spline(5);
  const std::vector<Waypoint> good{P(0, 0), P(1, 0), P(2, 1)};
  ASSERT_TRUE(spline.Fit(good));
  const double length = spline.length_m();
  const std::vector<Waypoint> none{};
  const std::vector<Waypoint> one{P(0, 0)};
  const std::vector<Waypoint> duplicate{P(0, 0), P(1, 0), P(1, 0), P(2, 0)};
  const std::vector<Waypoint> near_duplicate{P(0, 0), P(1, 0), P(1 + 1e-10, 0), P(2, 1)};
  const std::vector<Waypoint> too_many{P(0, 0), P(1, 0), P(2, 0), P(3, 0), P(4, 0), P(5, 0)};
  const std::vector<Waypoint> closed_two{P(0, 0), P(1, 0), P(0, 0)};
  const std::vector<Waypoint> closed_one{P(0, 0), P(1e-10, 0)};
  const std::vector<Waypoint> not_finite{P(0, 0), P(NAN, 0)};
  const std::vector<Waypoint> reversal{P(0, 0), P(1, 0), P(0.5, 0)};  // cusp: |r'| = 0
  for (const auto* bad : {&none, &one, &duplicate, &near_duplicate, &too_many, &closed_two,
                          &closed_one, &not_finite, &reversal}) {
    EXPECT_FALSE(spline.Fit(*bad)) << "input of " << bad->size() << " points";
    EXPECT_TRUE(Near(spline.length_m(), length, {.abs = 0.0}));  // untouched
    EXPECT_EQ(spline.size(), 3);
  }
  // Exactly at capacity, and the smallest closed path (a triangle), are fine.
  EXPECT_TRUE(spline.Fit(std::vector<Waypoint>{P(0, 0), P(1, 0), P(2, 0.5), P(3, 0), P(4, 0.5)}));
  EXPECT_TRUE(spline.Fit(std::vector<Waypoint>{P(0, 0), P(1, 0), P(0, 1), P(0, 0)}));
  EXPECT_TRUE(spline.closed());
  EXPECT_EQ(spline.size(), 3);
  EXPECT_THROW(PathSpline(1), std::invalid_argument);
}

TEST(PathSplineTest, FitAndEvaluateDoNotAllocate) {
  const std::vector<Waypoint> open = RandomPath(500, 1);
  const std::vector<Waypoint> closed = Circle(300, 1.0, true);
  PathSpline spline(500);
  int hint = 0;
  double sum = 0.0;
  test::AllocationGuard guard;
  const bool ok_open = spline.Fit(open);
  for (int i = 0; i <= 1000; ++i)
    sum += spline.Evaluate(spline.length_m() * i / 1000, &hint).pose.x;
  const bool ok_closed = spline.Fit(closed);
  for (int i = 0; i <= 1000; ++i) sum += spline.Evaluate(-7.0 * i, &hint).curvature_1pm;
  const bool rejected = spline.Fit(std::span<const Waypoint>(open.data(), 1));
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(ok_open);
  EXPECT_TRUE(ok_closed);
  EXPECT_FALSE(rejected);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(LocateIntervalTest, SequentialBackwardAndJumps) {
  const double knots[] = {0.0, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0, 10.0, 11.0};
  const int n = 12;
  EXPECT_EQ(LocateInterval(knots, n, 0.5, 0), 0);
  EXPECT_EQ(LocateInterval(knots, n, 1.0, 0), 1);    // a knot starts its interval
  EXPECT_EQ(LocateInterval(knots, n, 3.5, 2), 3);    // forward step
  EXPECT_EQ(LocateInterval(knots, n, 1.5, 4), 1);    // backward steps
  EXPECT_EQ(LocateInterval(knots, n, 10.5, 0), 10);  // jump: binary search
  EXPECT_EQ(LocateInterval(knots, n, 0.5, 10), 0);   // jump back
  EXPECT_EQ(LocateInterval(knots, n, 11.0, 3), 10);  // the end belongs to the last interval
  EXPECT_EQ(LocateInterval(knots, n, -3.0, 5), 0);   // clamped
  EXPECT_EQ(LocateInterval(knots, n, 99.0, 5), 10);
  EXPECT_EQ(LocateInterval(knots, n, 4.5, -7), 4);  // bad hint clamped
}

}  // namespace
}  // namespace diffctl
