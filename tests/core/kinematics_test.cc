// Tests of core/kinematics.h and WrapAngle (core/types.h). docs/math.md §1, §2.
// Every expected value is derived in a comment from docs/math.md; tolerances say
// why they are what they are (tests/core/test_util.h).
#include "core/kinematics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/types.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::kEps;
using test::Near;

constexpr DriveGeometry kChapterGeometry{0.025, 0.07};  // R = 25 mm, L = 70 mm (docs/math.md §4)

// ------------------------------------------------------------ wheels ----

TEST(KinematicsTest, ForwardKinematicsHandComputed) {
  // docs/math.md §1: v = R(ω_R + ω_L)/2, ω = R(ω_R − ω_L)/L.
  // ω_L = 10, ω_R = 20 rad/s: v = 0.025·30/2 = 0.375 m/s, ω = 0.025·10/0.07 = 3.571428571428571
  // rad/s. Tolerance: a few roundings of O(1) values, 4 ulp.
  const Twist2 t = BodyTwistFromWheels(kChapterGeometry, {.left = 10.0, .right = 20.0});
  EXPECT_TRUE(Near(t.v, 0.375, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(t.w, 0.25 / 0.07, {.rel = 4 * kEps}));
  // Equal wheel rates: straight (ω = 0 exactly, the difference is exact).
  const Twist2 straight = BodyTwistFromWheels(kChapterGeometry, {.left = 8.0, .right = 8.0});
  EXPECT_TRUE(Near(straight.v, 0.2, {.rel = 4 * kEps}));  // 0.025·16/2
  EXPECT_EQ(straight.w, 0.0);
  // Opposite wheel rates: turn in place, v = 0 exactly, ω = 0.025·2·4/0.07 = 20/7 rad/s.
  const Twist2 spin = BodyTwistFromWheels(kChapterGeometry, {.left = -4.0, .right = 4.0});
  EXPECT_EQ(spin.v, 0.0);
  EXPECT_TRUE(Near(spin.w, 0.2 / 0.07, {.rel = 4 * kEps}));
}

TEST(KinematicsTest, InverseKinematicsHandComputed) {
  // docs/math.md §1: ω_{R,L} = (v ± ωL/2)/R. v = 0.3 m/s, ω = 2 rad/s, ωL/2 = 0.07 m/s:
  // ω_R = 0.37/0.025 = 14.8 rad/s, ω_L = 0.23/0.025 = 9.2 rad/s (4 ulp, as above).
  const WheelPair<double> w = WheelRatesFromTwist(kChapterGeometry, {.v = 0.3, .w = 2.0});
  EXPECT_TRUE(Near(w.right, 14.8, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(w.left, 9.2, {.rel = 4 * kEps}));
  // Forward rolling is positive on both wheels; a CCW turn speeds up the right one.
  EXPECT_GT(w.right, w.left);
}

TEST(KinematicsTest, ForwardInverseRoundTripsOnRandomInputs) {
  std::mt19937_64 rng(0x5eed'0001);
  std::uniform_real_distribution<double> radius(0.01, 0.1);  // [m]
  std::uniform_real_distribution<double> track(0.05, 0.5);   // [m]
  std::uniform_real_distribution<double> rate(-50.0, 50.0);  // [rad/s]
  std::uniform_real_distribution<double> speed(-1.0, 1.0);   // [m/s]
  std::uniform_real_distribution<double> turn(-10.0, 10.0);  // [rad/s]
  for (int i = 0; i < 10000; ++i) {
    const DriveGeometry g{radius(rng), track(rng)};
    // wheels → twist → wheels. Each result is ~6 roundings of values ≤ 50 rad/s
    // (the 1/R and R cancel to within an ulp): |error| ≲ 6·ulp(50) ≈ 4e-14;
    // 1e-12 rad/s leaves a margin of 25.
    const WheelPair<double> wheels{rate(rng), rate(rng)};
    const WheelPair<double> back = WheelRatesFromTwist(g, BodyTwistFromWheels(g, wheels));
    ASSERT_TRUE(Near(back.left, wheels.left, {.abs = 1e-12})) << "case " << i;
    ASSERT_TRUE(Near(back.right, wheels.right, {.abs = 1e-12})) << "case " << i;
    // twist → wheels → twist, same argument on values ≤ 1 m/s, ≤ 10 rad/s.
    const Twist2 twist{speed(rng), turn(rng)};
    const Twist2 again = BodyTwistFromWheels(g, WheelRatesFromTwist(g, twist));
    ASSERT_TRUE(Near(again.v, twist.v, {.abs = 1e-14})) << "case " << i;
    ASSERT_TRUE(Near(again.w, twist.w, {.abs = 1e-13})) << "case " << i;
  }
}

// --------------------------------------------------------------- sinc ----

TEST(KinematicsTest, SincSeriesBranchIsContinuousWithTheDirectOne) {
  // Sinc uses 1 − u²/6 + u⁴/120 below |u| = 1e-4 and sin(u)/u above. The
  // series' truncation error is u⁶/5040 ≈ 2e-28 at the switch and sin(u)/u is
  // accurate to ~1 ulp there, so both branches agree to a few ulps of 1.
  const double below = std::nextafter(1e-4, 0.0);
  const double above = 1e-4;
  EXPECT_TRUE(Near(Sinc(below), std::sin(above) / above, {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(Sinc(-below), Sinc(above), {.abs = 4 * kEps}));
  // Inside the series range, against sin(u)/u (accurate to ~1 ulp for u ≥ 1e-8).
  for (double u : {1e-8, 1e-6, 3e-5, 9.9e-5}) {
    EXPECT_TRUE(Near(Sinc(u), std::sin(u) / u, {.abs = 4 * kEps})) << "u = " << u;
  }
  EXPECT_EQ(Sinc(0.0), 1.0);  // the series at u = 0 is exactly 1
  // sinc(π/2) = 2/π, sinc(π) = sin(π)/π ≈ 1.2246e-16/π (|sin kPi| is ulp-sized).
  EXPECT_TRUE(Near(Sinc(kPi / 2), 2.0 / kPi, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(Sinc(kPi), 0.0, {.abs = 1e-16}));
}

// ------------------------------------------------------- integration ----

// The closed-form arc of ẋ = v cos h, ẏ = v sin h, ḣ = ω (docs/math.md §2) with
// constant (v, ω ≠ 0), computed in long double so that the v/ω factor does
// not lose digits for small ω:
//   x(t) = x₀ + (v/ω)(sin(h₀ + ωt) − sin h₀), y(t) = y₀ − (v/ω)(cos(h₀ + ωt) − cos h₀).
Pose2 ClosedFormArc(const Pose2& p, const Twist2& t, double dt) {
  const long double v = t.v, w = t.w, h0 = p.h, T = dt;
  const long double h1 = h0 + w * T;
  return {static_cast<double>(p.x + (v / w) * (std::sin(h1) - std::sin(h0))),
          static_cast<double>(p.y - (v / w) * (std::cos(h1) - std::cos(h0))),
          WrapAngle(static_cast<double>(h1))};
}

TEST(KinematicsTest, IntegrateUnicycleMatchesTheClosedFormArc) {
  std::mt19937_64 rng(0x5eed'0002);
  std::uniform_real_distribution<double> pos(-3.0, 3.0), head(-kPi, kPi), speed(-0.5, 0.5);
  std::uniform_real_distribution<double> turn(0.05, 6.0), period(1e-3, 2.0);
  for (int i = 0; i < 10000; ++i) {
    const Pose2 p{pos(rng), pos(rng), head(rng)};
    const Twist2 t{speed(rng), (i % 2 == 0 ? 1.0 : -1.0) * turn(rng)};
    const double dt = period(rng);
    const Pose2 got = IntegrateUnicycle(p, t, dt);
    const Pose2 want = ClosedFormArc(p, t, dt);
    // Positions ≤ 4 m, each a few roundings: ulp(4) ≈ 9e-16, so 1e-13 m is
    // a margin of ~100. Heading: one addition and a wrap of |h| ≤ 15 rad.
    ASSERT_TRUE(Near(got.x, want.x, {.abs = 1e-13})) << "case " << i;
    ASSERT_TRUE(Near(got.y, want.y, {.abs = 1e-13})) << "case " << i;
    ASSERT_TRUE(AngleNear(got.h, want.h, {.abs = 1e-14})) << "case " << i;
    ASSERT_GE(got.h, -kPi);
    ASSERT_LT(got.h, kPi);
  }
}

TEST(KinematicsTest, IntegrateUnicycleAgreesWithManyTinyEulerSteps) {
  // Forward Euler with step δ = T/N: p ← p + vδ(cos h, sin h), h ← h + ωδ.
  // The heading is exact (ḣ is constant). Each Euler increment is the exact
  // chord vδ·sinc(ωδ/2)·(cos, sin)(h + ωδ/2) rotated by −ωδ/2 and divided by
  // sinc(ωδ/2), so summing them (the rotation is the same for every step):
  //   p_Euler(T) = p₀ + R(−ωδ/2)·(p(T) − p₀)/sinc(ωδ/2),
  // i.e. Euler misses by ≈ (ωδ/2)·|p(T) − p₀|, first order in δ.
  const Pose2 p{0.4, -0.2, 0.7};
  const Twist2 t{0.3, 2.0};
  const double T = 1.5;
  const int n = 100000;
  const double step = T / n;
  double x = p.x, y = p.y, h = p.h;
  for (int k = 0; k < n; ++k) {
    x += t.v * std::cos(h) * step;
    y += t.v * std::sin(h) * step;
    h += t.w * step;
  }
  const Pose2 exact = IntegrateUnicycle(p, t, T);
  const double half = 0.5 * t.w * step;  // ωδ/2 = 1.5e-5 rad
  const double dx = exact.x - p.x, dy = exact.y - p.y;
  const double euler_x = p.x + (std::cos(half) * dx + std::sin(half) * dy) / Sinc(half);
  const double euler_y = p.y + (-std::sin(half) * dx + std::cos(half) * dy) / Sinc(half);
  // Rounding in 1e5 Euler additions of ~3e-6 m onto |x| ≤ 1 m: ≤ 1e5·ulp(1)/2 ≈ 1.1e-11.
  EXPECT_TRUE(Near(x, euler_x, {.abs = 5e-11}));
  EXPECT_TRUE(Near(y, euler_y, {.abs = 5e-11}));
  // The miss itself is (ωδ/2)·|Δp| to first order: 1.5e-5·|Δp| ≈ 5.4e-6 m,
  // with relative second-order terms O(ωδ) = 3e-5 (1e-3 is ample).
  const double miss = std::hypot(x - exact.x, y - exact.y);
  EXPECT_TRUE(Near(miss, half * std::hypot(dx, dy), {.rel = 1e-3}));
  // Heading: N roundings of |h| ≤ 4: 1e5·ulp(4)/2 ≈ 4.4e-11.
  EXPECT_TRUE(AngleNear(h, exact.h, {.abs = 1e-10}));
}

TEST(KinematicsTest, IntegrateUnicycleComposesExactly) {
  // With (v, ω) constant the flow is a one-parameter group: N steps of T/N
  // equal one step of T. Each step adds a few ulps of the position (≤ 2 m):
  // 1000 steps · ~4·ulp(2) ≈ 2e-12; 1e-11 m leaves a margin of 5.
  const Pose2 p{-1.0, 0.5, -2.9};
  for (const Twist2 t : {Twist2{0.25, 1.3}, Twist2{-0.4, -5.0}, Twist2{0.5, 1e-6}}) {
    Pose2 q = p;
    for (int k = 0; k < 1000; ++k) q = IntegrateUnicycle(q, t, 2e-3);
    const Pose2 once = IntegrateUnicycle(p, t, 2.0);
    EXPECT_TRUE(Near(q.x, once.x, {.abs = 1e-11}));
    EXPECT_TRUE(Near(q.y, once.y, {.abs = 1e-11}));
    EXPECT_TRUE(AngleNear(q.h, once.h, {.abs = 1e-11}));
  }
}

TEST(KinematicsTest, StraightLineIsExact) {
  // ω = 0: Sinc(0) = 1, so x = x₀ + v·dt·cos h₀, y = y₀ + v·dt·sin h₀, h = h₀.
  // h₀ = 0: 0.3·2 = 0.6 m along x, y untouched (sin 0 = 0 exactly).
  const Pose2 a = IntegrateUnicycle({1.0, 2.0, 0.0}, {0.3, 0.0}, 2.0);
  EXPECT_TRUE(Near(a.x, 1.6, {.abs = 4 * kEps}));
  EXPECT_EQ(a.y, 2.0);
  EXPECT_EQ(a.h, 0.0);
  // h₀ = 2.5 rad, reversing at 0.2 m/s for 3 s: displacement −0.6·(cos 2.5, sin 2.5).
  const Pose2 b = IntegrateUnicycle({0.0, 0.0, 2.5}, {-0.2, 0.0}, 3.0);
  EXPECT_TRUE(Near(b.x, -0.6 * std::cos(2.5), {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(b.y, -0.6 * std::sin(2.5), {.abs = 4 * kEps}));
  EXPECT_EQ(b.h, 2.5);  // wrap of a value inside [−π, π) is the identity
}

TEST(KinematicsTest, TinyTurnRateIsContinuousAcrossTheSmallOmegaBranch) {
  // The small-ω branch applies when |ω dt/2| < 1e-4. Step ω through the
  // switch (ω dt/2 from 0.5e-4 to 2e-4 at dt = 1 s) and compare with the
  // long-double closed-form arc: the chord is v·dt·sinc(ωdt/2) in both
  // branches, so each agrees with the arc to a few ulps of the 0.3 m move.
  const Pose2 p{0.1, 0.2, 0.9};
  const double dt = 1.0;
  for (double half_turn : {0.5e-4, 0.99e-4, std::nextafter(1e-4, 0.0), 1e-4, 1.01e-4, 2e-4}) {
    const Twist2 t{0.3, 2.0 * half_turn / dt};
    const Pose2 got = IntegrateUnicycle(p, t, dt);
    const Pose2 want = ClosedFormArc(p, t, dt);
    // 1e-15 m: ~4 ulp of a 0.3 m displacement; the long-double reference has
    // v/ω ≤ 3000 m times an error of ~1e-19: < 1e-15 m too.
    EXPECT_TRUE(Near(got.x, want.x, {.abs = 2e-15})) << "ω dt/2 = " << half_turn;
    EXPECT_TRUE(Near(got.y, want.y, {.abs = 2e-15})) << "ω dt/2 = " << half_turn;
    EXPECT_TRUE(AngleNear(got.h, want.h, {.abs = 4 * kEps})) << "ω dt/2 = " << half_turn;
  }
  // ω → 0: the arc tends to the straight line, deviating sideways by the
  // sagitta-like term v·dt·(ω dt/2) = 0.3·1e-12 m for ω = 2e-12 rad/s.
  const Pose2 nearly = IntegrateUnicycle({0, 0, 0}, {0.3, 2e-12}, 1.0);
  EXPECT_TRUE(Near(nearly.x, 0.3, {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(nearly.y, 0.3e-12, {.rel = 1e-6}));
}

TEST(KinematicsTest, PureRotationStaysInPlace) {
  // v = 0: chord = 0, so x and y are untouched; h = wrap(h₀ + ω dt).
  // h₀ = 3, ω = 1, dt = 0.5: 3.5 rad wraps to 3.5 − 2π = −2.7831853071795862.
  const Pose2 q = IntegrateUnicycle({0.5, -0.5, 3.0}, {0.0, 1.0}, 0.5);
  EXPECT_EQ(q.x, 0.5);
  EXPECT_EQ(q.y, -0.5);
  EXPECT_TRUE(Near(q.h, 3.5 - kTwoPi, {.abs = 4 * kEps}));
  // A full turn at 2π rad/s for 1 s comes back to the start heading.
  const Pose2 full = IntegrateUnicycle({0.0, 0.0, 1.0}, {0.0, kTwoPi}, 1.0);
  EXPECT_TRUE(AngleNear(full.h, 1.0, {.abs = 8 * kEps}));
}

// ---------------------------------------------------------- WrapAngle ----

TEST(WrapAngleTest, RangeIdempotenceAndPeriodicity) {
  std::mt19937_64 rng(0x5eed'0003);
  std::uniform_real_distribution<double> angle(-1000.0, 1000.0);
  std::uniform_int_distribution<int> turns(-50, 50);
  for (int i = 0; i < 100000; ++i) {
    const double a = angle(rng);
    const double w = WrapAngle(a);
    // docs/math.md §1: wrap(a) ∈ [−π, π).
    ASSERT_GE(w, -kPi) << a;
    ASSERT_LT(w, kPi) << a;
    // Idempotent: for w ∈ [−π, π), (w + π)/2π ∈ [0, 1) and floor is 0: exact.
    ASSERT_EQ(WrapAngle(w), w) << a;
    // wrap(a) ≡ a (mod 2π): a − w is 2πk up to the rounding of 2π·floor(...)
    // (≤ ~ulp(1000) ≈ 1.1e-13).
    ASSERT_TRUE(AngleNear(a, w, {.abs = 4e-13})) << a;
    // wrap(a + 2πk) = wrap(a): 2πk and a + 2πk are rounded (≤ ½ulp(1400)
    // ≈ 1.1e-13 each), then wrap rounds 2π·n (another 1.1e-13) and subtracts:
    // < 4e-13 in all; 2e-12 is a margin of 5. Compared on the circle, since a
    // value at ±π may land on either end.
    const int k = turns(rng);
    ASSERT_TRUE(AngleNear(WrapAngle(a + kTwoPi * k), w, {.abs = 2e-12})) << a << " k " << k;
  }
}

TEST(WrapAngleTest, HandValuesAndThePiBoundary) {
  EXPECT_EQ(WrapAngle(0.0), 0.0);
  EXPECT_EQ(WrapAngle(1.0), 1.0);  // inside the range: unchanged
  EXPECT_EQ(WrapAngle(-1.0), -1.0);
  // [−π, π) is half open: +π maps to −π, −π stays.
  EXPECT_EQ(WrapAngle(kPi), -kPi);   // π − 2π·floor(2π/2π) = −π, exact in doubles
  EXPECT_EQ(WrapAngle(-kPi), -kPi);  // −π − 2π·floor(0) = −π
  // Just below −π wraps to just below +π.
  const double below = WrapAngle(std::nextafter(-kPi, -4.0));
  EXPECT_LT(below, kPi);
  EXPECT_TRUE(Near(below, kPi, {.abs = 4 * kEps}));
  // Odd multiples of π land on −π (3π, −3π, 101π), up to the roundings of
  // kPi·k and 2π·n (each ≤ ½ulp(|k|π) ≈ |k|·1.4e-16 · ... ≤ 2|k| eps).
  for (int k : {3, -3, 101, -101}) {
    const double w = WrapAngle(k * kPi);
    EXPECT_GE(w, -kPi) << k;
    EXPECT_TRUE(AngleNear(w, -kPi, {.abs = std::abs(k) * 8 * kEps})) << k;
  }
  // Examples: 3.5 → 3.5 − 2π; −4 → −4 + 2π; 7 → 7 − 2π; 20 → 20 − 6π.
  EXPECT_TRUE(Near(WrapAngle(3.5), 3.5 - kTwoPi, {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(WrapAngle(-4.0), -4.0 + kTwoPi, {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(WrapAngle(7.0), 7.0 - kTwoPi, {.abs = 4 * kEps}));
  EXPECT_TRUE(Near(WrapAngle(20.0), 20.0 - 3 * kTwoPi, {.abs = 16 * kEps}));
  // Non-finite stays non-finite (types.h: callers detect it).
  EXPECT_FALSE(std::isfinite(WrapAngle(std::nan(""))));
  EXPECT_FALSE(std::isfinite(WrapAngle(INFINITY)));
}

// Known defect in core/types.h (not this test's file to fix): for the one
// double just below π, (a + π)/2π rounds up to 1, so wrap returns −π − ulp,
// outside [−π, π), and wrapping that again gives π − ulp (not idempotent).
// Fix: after the formula, add 2π if r < −π (and subtract 2π if r ≥ π).
// Enable this test when WrapAngle is fixed.
TEST(WrapAngleTest, OneUlpBelowPiStaysInRange) {
  const double a = std::nextafter(kPi, 0.0);
  const double w = WrapAngle(a);
  EXPECT_GE(w, -kPi);
  EXPECT_LT(w, kPi);
  EXPECT_EQ(WrapAngle(w), w);
}

// A huge angle (a sender's garbage orientation: 1.26e17 rad gave −16 before)
// still lands in [−π, π).
TEST(WrapAngleTest, HugeAnglesStayInRange) {
  for (const double a : {1.26e17, -3.3e16, 1e300, -1e300, 4.5e15, std::ldexp(1.0, 60)}) {
    const double w = WrapAngle(a);
    EXPECT_GE(w, -kPi) << a;
    EXPECT_LT(w, kPi) << a;
  }
}

}  // namespace
}  // namespace diffctl
