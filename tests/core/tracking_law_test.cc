// Tests of core/tracking_law.h: the Kanayama law (docs/math.md §2), its
// linearisation, stability and worked examples, and the wheel-speed
// saturation (docs/math.md §9). Expected values are derived in comments.
#include "core/tracking_law.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <complex>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "core/kinematics.h"
#include "core/pose_error.h"
#include "core/types.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::kEps;
using test::Near;
using Complex = std::complex<double>;

constexpr TrackingGains kCaseA{
    .kx = 1.0, .ky = 36.0, .kh = 2.4};  // docs/math.md §2, critical at 0.2 m/s
constexpr TrackingGains kCaseB{.kx = 0.1, .ky = 120.0, .kh = 2.4};  // docs/math.md §2, underdamped
constexpr double kVr = 0.2;                                         // [m/s] worked examples

// "%.5e" text for RecordProperty (measured values land in the XML report).
std::string Sci(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.5e", value);
  return text;
}

// ------------------------------------------------------------ the law ----

TEST(TrackingLawTest, ChapterFormHandComputed) {
  // docs/math.md §2: v_c = v_r cos h_e + K_x x_e; ω_c = ω_r + K_y v_r y_e + K_h sin h_e.
  // e = (0.01, 0.02, 0.1), (v_r, ω_r) = (0.2, 0.5), gains of case A:
  //   v_c = 0.2·cos 0.1 + 0.01 = 0.2·0.995004165278026 + 0.01 = 0.209000833055605
  //   ω_c = 0.5 + 36·0.2·0.02 + 2.4·sin 0.1 = 0.5 + 0.144 + 2.4·0.0998334166468282
  //       = 0.883600199952388
  // Tolerance: a handful of roundings of O(1) values, 1e-15.
  const Twist2 u = TrackingLaw(TrackingLawForm::kChapter, kCaseA, {0.01, 0.02, 0.1}, {0.2, 0.5});
  EXPECT_TRUE(Near(u.v, 0.209000833055605, {.abs = 1e-15}));
  EXPECT_TRUE(Near(u.w, 0.883600199952388, {.abs = 1e-15}));
  // Zero error: the feed-forward alone, (v_r cos 0, ω_r) = (v_r, ω_r) exactly.
  const Twist2 ff = TrackingLaw(TrackingLawForm::kChapter, kCaseA, {}, {-0.3, 1.7});
  EXPECT_EQ(ff.v, -0.3);
  EXPECT_EQ(ff.w, 1.7);
}

TEST(TrackingLawTest, KanayamaFormEqualsChapterFormWhenKThetaVrEqualsKh) {
  // kanayama: ω_c = ω_r + v_r(K_y y_e + K_θ sin h_e) = ω_r + K_y v_r y_e + (K_θ v_r) sin h_e,
  // which is the chapter form with K_h = K_θ v_r. v_c is the same in both.
  std::mt19937_64 rng(0x5eed'0201);
  std::uniform_real_distribution<double> pos(-0.1, 0.1), head(-kPi, kPi);
  std::uniform_real_distribution<double> speed(0.05, 0.5), turn(-3.0, 3.0), gain(0.1, 100.0);
  for (int i = 0; i < 10000; ++i) {
    const double vr = (i % 2 == 0 ? 1.0 : -1.0) * speed(rng);  // reversing too
    const TrackingGains chapter{gain(rng), gain(rng), gain(rng) / 10.0};
    const TrackingGains kanayama{chapter.kx, chapter.ky, chapter.kh / vr};  // K_θ = K_h / v_r
    const PoseError e{pos(rng), pos(rng), head(rng)};
    const Twist2 r{vr, turn(rng)};
    const Twist2 a = TrackingLaw(TrackingLawForm::kChapter, chapter, e, r);
    const Twist2 b = TrackingLaw(TrackingLawForm::kKanayama, kanayama, e, r);
    // v_c is computed identically. ω_c differs by the rounding of K_h/v_r·v_r
    // and the order of the sums: terms up to ~|K_h| + |K_y v_r y_e| ≤ 15, so
    // 1e-13 is ~20 ulp(15).
    ASSERT_EQ(a.v, b.v) << "case " << i;
    ASSERT_TRUE(Near(b.w, a.w, {.abs = 1e-13})) << "case " << i;
  }
}

// ------------------------------------------------- closed-loop simulation ----

// The nonlinear closed loop of docs/math.md §2: a ghost moves by unicycle
// kinematics with constant (v_r, ω_r) from `ghost0`; the robot starts so that
// its error in its own frame is e₀ and is integrated with IntegrateUnicycle
// at dt = 1 ms; the law (chapter form, no clamps) is evaluated every
// `control_steps` steps and held in between (zero-order hold).
struct ClosedLoop {
  TrackingGains gains = kCaseA;
  Twist2 reference{kVr, 0.0};
  PoseError e0;
  int control_steps = 1;  // control period = control_steps · dt
  static constexpr double kDt = 1e-3;

  // Starting pose: e = R(−h)(p_r − p) and h_e = wrap(h_r − h), so
  // h = h_r − h_e0 and p = p_r − R(h)·(x_e0, y_e0). For case A (ghost at the
  // origin facing +x, h_e0 = 0): h = 0 and p = (−0.01, −0.01).
  static Pose2 StartPose(const Pose2& ghost, const PoseError& e0) {
    const double h = WrapAngle(ghost.h - e0.h);
    const double c = std::cos(h), s = std::sin(h);
    return {ghost.x - (c * e0.x - s * e0.y), ghost.y - (s * e0.x + c * e0.y), h};
  }

  // Runs `steps` plant steps; calls sample(t, e, u) at every plant step
  // (before the step) and returns the error at the end.
  template <typename Sample>
  PoseError Run(int steps, Sample&& sample) const {
    Pose2 ghost{0.0, 0.0, 0.0};
    Pose2 robot = StartPose(ghost, e0);
    Twist2 u;
    for (int k = 0; k < steps; ++k) {
      const PoseError e = ComputePoseError(robot, ghost);
      if (k % control_steps == 0) u = TrackingLaw(TrackingLawForm::kChapter, gains, e, reference);
      sample(k * kDt, e, u);
      robot = IntegrateUnicycle(robot, u, kDt);
      ghost = IntegrateUnicycle(ghost, reference, kDt);
    }
    return ComputePoseError(robot, ghost);
  }
  PoseError Run(int steps) const {
    return Run(steps, [](double, const PoseError&, const Twist2&) {});
  }
};

TEST(ClosedLoopTest, StartPoseHasTheRequestedError) {
  // The derivation in StartPose, checked on case A and on a turned, reversed case.
  const Pose2 ghost{0.4, -0.3, 2.0};
  for (const PoseError e0 : {PoseError{0.01, 0.01, 0.0}, PoseError{-0.05, 0.02, 0.7}}) {
    const PoseError e = ComputePoseError(ClosedLoop::StartPose(ghost, e0), ghost);
    EXPECT_TRUE(Near(e.x, e0.x, {.abs = 1e-15}));  // a few roundings of values ≤ 0.5 m
    EXPECT_TRUE(Near(e.y, e0.y, {.abs = 1e-15}));
    EXPECT_TRUE(Near(e.h, e0.h, {.abs = 1e-15}));
  }
  const Pose2 a = ClosedLoop::StartPose({0, 0, 0}, {0.01, 0.01, 0.0});
  EXPECT_EQ(a.x, -0.01);
  EXPECT_EQ(a.y, -0.01);
  EXPECT_EQ(a.h, 0.0);
}

// ------------------------------------------ worked example A: linearised ----

// Linearisation about a straight line (docs/math.md §2), state (x_e, y_e, h_e):
//   ẋ_e = −K_x x_e, ẏ_e = v_r h_e, ḣ_e = −K_y v_r y_e − K_h h_e.
Eigen::Matrix3d StraightLineMatrix(const TrackingGains& g, double vr) {
  Eigen::Matrix3d a;
  a << -g.kx, 0.0, 0.0,  //
      0.0, 0.0, vr,      //
      0.0, -g.ky * vr, -g.kh;
  return a;
}

// The circle matrix of docs/math.md §2 (constant ω_r):
//   A = [[−K_x, ω_r, 0], [−ω_r, 0, v_r], [0, −K_y v_r, −K_h]].
Eigen::Matrix3d CircleMatrix(const TrackingGains& g, double vr, double wr) {
  Eigen::Matrix3d a;
  a << -g.kx, wr, 0.0,  //
      -wr, 0.0, vr,     //
      0.0, -g.ky * vr, -g.kh;
  return a;
}

// Classical RK4 on ė = A e from e₀ over T with n steps.
Eigen::Vector3d IntegrateLinear(const Eigen::Matrix3d& a, Eigen::Vector3d e, double T, int n) {
  const double h = T / n;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d k1 = a * e;
    const Eigen::Vector3d k2 = a * (e + 0.5 * h * k1);
    const Eigen::Vector3d k3 = a * (e + 0.5 * h * k2);
    const Eigen::Vector3d k4 = a * (e + h * k3);
    e += h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  return e;
}

// Closed forms of docs/math.md §2 (σ = K_h/2, ẏ(0) = v_r h₀):
//   x_e = x₀e^{−K_x t};
//   critical:     y_e = [y₀ + (v_r h₀ + σy₀)t]e^{−σt};
//   underdamped:  y_e = e^{−σt}[y₀ cos ω_d t + ((v_r h₀ + σy₀)/ω_d) sin ω_d t];
//   h_e = ẏ_e / v_r (differentiated by hand below).
Eigen::Vector3d ClosedFormLinear(const TrackingGains& g, double vr, const PoseError& e0, double t) {
  const double sigma = g.kh / 2.0;
  const double b = vr * e0.h + sigma * e0.y;           // ẏ(0) + σy₀
  const double disc = g.ky * vr * vr - sigma * sigma;  // ω_d²
  const double decay = std::exp(-sigma * t);
  double y = 0.0, ydot = 0.0;
  if (std::abs(disc) < 1e-12) {
    // y = (y₀ + b t)e^{−σt}, ẏ = [b − σ(y₀ + b t)]e^{−σt}.
    y = (e0.y + b * t) * decay;
    ydot = (b - sigma * (e0.y + b * t)) * decay;
  } else {
    const double wd = std::sqrt(disc);  // underdamped only (the cases used here)
    const double c = std::cos(wd * t), s = std::sin(wd * t);
    y = decay * (e0.y * c + b / wd * s);
    // ẏ = e^{−σt}[(−y₀ω_d + ... ] = e^{−σt}[(b − σy₀)c − (y₀ω_d + σb/ω_d)s].
    ydot = decay * ((b - sigma * e0.y) * c - (e0.y * wd + sigma * b / wd) * s);
  }
  return {e0.x * std::exp(-g.kx * t), y, ydot / vr};
}

TEST(WorkedExampleTest, CaseALinearClosedFormMatchesTableAndNumericIntegration) {
  // Case A: K_x = 1, K_h = 2.4, K_y = 36, v_r = 0.2, e₀ = (0.01, 0.01, 0), T = 2 s.
  // K_y v_r² = 1.44 = σ² (σ = 1.2): critically damped.
  //   x_e = 0.01e^{−2} = 1.35335e−3
  //   y_e = [0.01 + (0 + 1.2·0.01)·2]e^{−2.4} = 0.034·0.0907180 = 3.08441e−3
  //   ẏ_e = [0.012 − 1.2·0.034]e^{−2.4} = −0.0288·0.0907180 = −2.61268e−3
  //   h_e = ẏ_e / 0.2 = −1.30634e−2
  // The table prints 5 significant digits: tolerance half a unit of the last.
  const PoseError e0{0.01, 0.01, 0.0};
  const Eigen::Vector3d closed = ClosedFormLinear(kCaseA, kVr, e0, 2.0);
  EXPECT_TRUE(Near(closed[0], 1.3534e-3, {.abs = 0.5e-7}));
  EXPECT_TRUE(Near(closed[1], 3.0844e-3, {.abs = 0.5e-7}));
  EXPECT_TRUE(Near(closed[2], -1.3063e-2, {.abs = 0.5e-6}));
  // RK4 at h = 1 ms: local error ~ (|λ|h)⁵/120 ≈ 2e-17 per step relative, so
  // the closed form and the integration agree to rounding: 1e-9 relative.
  const Eigen::Vector3d numeric =
      IntegrateLinear(StraightLineMatrix(kCaseA, kVr), {e0.x, e0.y, e0.h}, 2.0, 2000);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Near(numeric[i], closed[i], {.rel = 1e-9})) << i;
}

TEST(WorkedExampleTest, CaseBLinearClosedFormMatchesTable) {
  // Case B: K_x = 0.1, K_y = 120, K_h = 2.4, e₀ = (0, 0.02, 0), v_r = 0.2, T = 2 s.
  // K_y v_r² = 4.8 > σ² = 1.44: ω_d = √3.36 = 1.833030; b = σy₀ = 0.024.
  //   y_e = e^{−2.4}[0.02 cos 3.666061 + (0.024/1.833030) sin 3.666061]
  //       = 0.0907180·[0.02·(−0.865591) + 0.0130931·(−0.500752)] = 0.0907180·(−0.0238682)
  //       = −2.1653e−3
  //   h_e = ẏ_e / v_r = 1.1896e−2 (table). x_e = 0 throughout.
  const PoseError e0{0.0, 0.02, 0.0};
  const Eigen::Vector3d closed = ClosedFormLinear(kCaseB, kVr, e0, 2.0);
  EXPECT_EQ(closed[0], 0.0);
  EXPECT_TRUE(Near(closed[1], -2.1653e-3, {.abs = 0.5e-7}));
  EXPECT_TRUE(Near(closed[2], 1.1896e-2, {.abs = 0.5e-6}));
  const Eigen::Vector3d numeric =
      IntegrateLinear(StraightLineMatrix(kCaseB, kVr), {e0.x, e0.y, e0.h}, 2.0, 2000);
  for (int i = 1; i < 3; ++i) EXPECT_TRUE(Near(numeric[i], closed[i], {.rel = 1e-9})) << i;
}

// ------------------------------------------ worked example A: nonlinear ----

TEST(WorkedExampleTest, CaseANonlinearAtOneMillisecond) {
  // docs/math.md §2 table, "Nonlinear sim, 1 ms (verified)": 1.3629e−3, 3.0349e−3,
  // −1.2832e−2. Tolerance from docs/math.md §2 "Tests": 3 % or 1e−4 absolute.
  ClosedLoop loop;
  loop.e0 = {0.01, 0.01, 0.0};
  loop.control_steps = 1;
  const PoseError e = loop.Run(2000);  // T = 2 s
  const test::Tolerance tol{.abs = 1e-4, .rel = 0.03};
  EXPECT_TRUE(Near(e.x, 1.3629e-3, tol));
  EXPECT_TRUE(Near(e.y, 3.0349e-3, tol));
  EXPECT_TRUE(Near(e.h, -1.2832e-2, tol));
  // The absolute 1e−4 alone would accept almost anything for x_e and y_e;
  // the relative bound is the one that means something: hold it to 3 %.
  EXPECT_TRUE(Near(e.x, 1.3629e-3, {.rel = 0.03}));
  EXPECT_TRUE(Near(e.y, 3.0349e-3, {.rel = 0.03}));
  EXPECT_TRUE(Near(e.h, -1.2832e-2, {.rel = 0.03}));
  // The nonlinear values differ from the linearisation by O(|e₀|²) terms,
  // here < 2 %: (1.3534, 3.0844, −13.063)e−3 vs the table's.
  const Eigen::Vector3d linear = ClosedFormLinear(kCaseA, kVr, loop.e0, 2.0);
  const double got[3] = {e.x, e.y, e.h};
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(Near(got[i], linear[i], {.rel = 0.02})) << i;
  RecordProperty("x_e_1ms", Sci(e.x));
  RecordProperty("y_e_1ms", Sci(e.y));
  RecordProperty("h_e_1ms", Sci(e.h));
}

TEST(WorkedExampleTest, CaseANonlinearAt52Milliseconds) {
  // Control period T_c = 52 ms (docs/math.md §1) with zero-order hold, plant at
  // 1 ms. docs/math.md §2 table, 52 ms column: 1.3246e−3, 3.0002e−3, −1.2781e−2;
  // tolerance 10 % (docs/math.md §2 "Tests").
  ClosedLoop loop;
  loop.e0 = {0.01, 0.01, 0.0};
  loop.control_steps = 52;
  PoseError at_last_tick;  // the error the controller saw at its last tick ≤ 2 s
  const PoseError e = loop.Run(2000, [&](double t, const PoseError& now, const Twist2&) {
    if (std::lround(t * 1000) % 52 == 0) at_last_tick = now;
  });
  const test::Tolerance ten_percent{.rel = 0.10};
  EXPECT_TRUE(Near(e.x, 1.3246e-3, ten_percent));
  EXPECT_TRUE(Near(e.y, 3.0002e-3, ten_percent));
  EXPECT_TRUE(Near(e.h, -1.2781e-2, ten_percent));
  // The table's column is the state at the last control tick before T,
  // t = 38·52 ms = 1.976 s (not at t = 2 s, which is 24 ms after it). Sampled
  // there, this simulation reproduces the printed digits (half a unit of the
  // fifth digit).
  EXPECT_TRUE(Near(at_last_tick.x, 1.3246e-3, {.abs = 0.5e-7}));
  EXPECT_TRUE(Near(at_last_tick.y, 3.0002e-3, {.abs = 0.5e-7}));
  EXPECT_TRUE(Near(at_last_tick.h, -1.2781e-2, {.abs = 0.5e-6}));
  RecordProperty("x_e_52ms", Sci(e.x));
  RecordProperty("y_e_52ms", Sci(e.y));
  RecordProperty("h_e_52ms", Sci(e.h));
}

TEST(WorkedExampleTest, LogXeDecaysWithSlopeMinusKx) {
  // Closed loop: ẋ_e = ω y_e − v + v_r cos h_e = ω y_e − K_x x_e (v = v_c), so
  // apart from the second-order ω y_e term, ln|x_e| falls with slope −K_x.
  // Least-squares fit of ln|x_e| against t over 0.5–3 s of the 1 ms
  // nonlinear simulation; docs/math.md §2 asks for −K_x within 2 %.
  for (const TrackingGains gains : {kCaseA, TrackingGains{.kx = 0.5, .ky = 36.0, .kh = 2.4},
                                    TrackingGains{.kx = 2.0, .ky = 90.0, .kh = 2.4}}) {
    ClosedLoop loop;
    loop.gains = gains;
    loop.e0 = {0.01, 0.01, 0.0};
    double st = 0, sy = 0, stt = 0, sty = 0;
    int n = 0;
    loop.Run(3001, [&](double t, const PoseError& e, const Twist2&) {
      if (t < 0.5 - 1e-9) return;
      const double ly = std::log(std::abs(e.x));
      st += t, sy += ly, stt += t * t, sty += t * ly, ++n;
    });
    const double slope = (n * sty - st * sy) / (n * stt - st * st);
    RecordProperty("slope_kx_" + Sci(gains.kx), Sci(slope));
    EXPECT_TRUE(Near(slope, -gains.kx, {.rel = 0.02})) << "K_x = " << gains.kx;
  }
  // The 1–2 % departure at |e₀| = 1 cm is the second-order ω y_e term: it
  // scales with |e₀|. At 1 mm it is ten times smaller, leaving ~0.15 % plus
  // the zero-order hold's ln(1 − K_x h)/h = −1.0005 K_x: hold it to 0.5 %.
  ClosedLoop small;
  small.e0 = {1e-3, 1e-3, 0.0};
  double st = 0, sy = 0, stt = 0, sty = 0;
  int n = 0;
  small.Run(3001, [&](double t, const PoseError& e, const Twist2&) {
    if (t < 0.5 - 1e-9) return;
    const double ly = std::log(std::abs(e.x));
    st += t, sy += ly, stt += t * t, sty += t * ly, ++n;
  });
  const double slope = (n * sty - st * sy) / (n * stt - st * st);
  RecordProperty("slope_kx_1_e0_1mm", Sci(slope));
  EXPECT_TRUE(Near(slope, -1.0, {.rel = 0.005}));
}

TEST(WorkedExampleTest, LyapunovIsNonIncreasingInsideTheRegionOfAttraction) {
  // V = ½(x_e² + y_e²) + (1 − cos h_e)/K_y has V̇ = −K_x x_e² − (K_h/K_y)sin²h_e ≤ 0
  // for any v_r, ω_r (docs/math.md §2). In the 1 ms zero-order-hold simulation the
  // law is re-evaluated every step, so per step ΔV = ∫V̇ + O(h²·|e|²·gain²):
  // allow an increase of at most 1e-6·V (h² = 1e-6, gains² ~ 1–10, |e|² ~ V).
  // Start from several errors with V(0) < 2/K_y, on a line, reversing and on
  // circles.
  struct Case {
    PoseError e0;
    Twist2 reference;
  };
  const std::vector<Case> cases = {
      {{0.01, 0.01, 0.0}, {0.2, 0.0}},    {{-0.05, 0.03, 0.8}, {0.2, 0.0}},
      {{0.0, -0.1, -1.2}, {0.2, 0.0}},    {{0.1, 0.1, 2.0}, {0.2, 0.0}},
      {{0.05, -0.05, 1.0}, {-0.2, 0.0}},  {{0.02, 0.08, -0.5}, {0.25, 0.8}},
      {{-0.08, 0.0, 1.5}, {-0.15, -0.5}},
  };
  for (const Case& c : cases) {
    ClosedLoop loop;
    loop.e0 = c.e0;
    loop.reference = c.reference;
    const double v0 = TrackingLyapunov(c.e0, loop.gains.ky);
    ASSERT_LT(v0, 2.0 / loop.gains.ky);  // inside the region-of-attraction estimate
    double previous = v0;
    double worst_rise = 0.0;  // largest V_{k+1} − V_k relative to V_k
    loop.Run(10000, [&](double, const PoseError& e, const Twist2&) {
      const double v = TrackingLyapunov(e, loop.gains.ky);
      worst_rise = std::max(worst_rise, (v - previous) / previous);
      previous = v;
    });
    RecordProperty("worst_rise_h0_" + Sci(c.e0.h), Sci(worst_rise));
    EXPECT_LE(worst_rise, 1e-6) << "e0 = (" << c.e0.x << ", " << c.e0.y << ", " << c.e0.h << ")";
    // And it converges: after 10 s V has fallen by more than 100×.
    EXPECT_LT(previous, 1e-2 * v0) << "e0 = (" << c.e0.x << ", " << c.e0.y << ", " << c.e0.h << ")";
  }
}

// ------------------------------------------------------- eigenvalues ----

// Eigenvalues sorted by real part, then imaginary part.
std::vector<Complex> Eigenvalues(const Eigen::Matrix3d& a) {
  const Eigen::EigenSolver<Eigen::Matrix3d> solver(a, /*computeEigenvectors=*/false);
  std::vector<Complex> out(solver.eigenvalues().data(), solver.eigenvalues().data() + 3);
  std::sort(out.begin(), out.end(), [](Complex p, Complex q) {
    return p.real() != q.real() ? p.real() < q.real() : p.imag() < q.imag();
  });
  return out;
}

// Every expected root has a computed eigenvalue within tol (and vice versa,
// since both sets have three elements and tol is below their separation).
::testing::AssertionResult SameRoots(std::vector<Complex> got, const std::vector<Complex>& want,
                                     double tol) {
  for (const Complex& w : want) {
    auto best = std::min_element(got.begin(), got.end(), [&](Complex p, Complex q) {
      return std::abs(p - w) < std::abs(q - w);
    });
    if (best == got.end() || std::abs(*best - w) > tol) {
      return ::testing::AssertionFailure()
             << "root " << w << " not among the eigenvalues (tol " << tol << ")";
    }
    got.erase(best);
  }
  return ::testing::AssertionSuccess();
}

TEST(EigenvalueTest, StraightLineEigenvaluesAreMinusKxAndTheQuadraticsRoots) {
  // docs/math.md §2: eigenvalues −K_x and λ = −K_h/2 ± √(K_h²/4 − K_y v_r²), the
  // roots of s² + K_h s + K_y v_r² (the lower-right 2×2 block's
  // characteristic polynomial; the x_e row is decoupled).
  struct Case {
    TrackingGains gains;
    double vr;
  };
  const std::vector<Case> cases = {
      {kCaseA, 0.2},
      {kCaseA, -0.2},  // critical, forwards and reversing
      {kCaseB, 0.2},
      {kCaseB, -0.2},            // underdamped
      {{0.1, 20.0, 2.4}, 0.2},   // chapter gains, ζ = 1.34: overdamped
      {{0.1, 90.0, 2.4}, 0.2},   // ζ = 0.63
      {{2.0, 36.0, 12.0}, 1.0},  // R0-like (docs/math.md §10 P9): ω_n = 6, ζ = 1
      {{1.0, 36.0, 2.4}, 0.05},  // slow reference: ζ = 4, overdamped
  };
  for (const Case& c : cases) {
    const TrackingGains& g = c.gains;
    const Complex disc = std::sqrt(Complex(g.kh * g.kh / 4.0 - g.ky * c.vr * c.vr, 0.0));
    const std::vector<Complex> want = {-g.kx, -g.kh / 2.0 + disc, -g.kh / 2.0 - disc};
    // Simple roots are computed to ~eps·‖A‖·cond ≲ 1e-13. A double (defective)
    // root, as at critical damping, moves by √(eps·‖A‖) ≈ 1e-7: allow 1e-6 there.
    const bool repeated = std::abs(disc) < 1e-6;
    const std::vector<Complex> got = Eigenvalues(StraightLineMatrix(g, c.vr));
    EXPECT_TRUE(SameRoots(got, want, repeated ? 1e-6 : 1e-10))
        << "K = (" << g.kx << ", " << g.ky << ", " << g.kh << "), v_r = " << c.vr;
    // Stable, also reversing: s² + K_h s + K_y v_r² has positive coefficients
    // for either sign of v_r.
    for (const Complex& l : got) EXPECT_LT(l.real(), 0.0);
  }
  // Case B, as printed in docs/math.md §2: −0.1 and −1.2 ± 1.8330j (4 decimals).
  EXPECT_TRUE(SameRoots(Eigenvalues(StraightLineMatrix(kCaseB, kVr)),
                        {Complex(-0.1, 0), Complex(-1.2, 1.8330), Complex(-1.2, -1.8330)}, 0.5e-4));
  // Critical damping: K_y = K_h²/(4v_r²) = 5.76/0.16 = 36 gives ζ = K_h/(2|v_r|√K_y) = 1.
  EXPECT_TRUE(Near(kCaseA.kh * kCaseA.kh / (4 * kVr * kVr), kCaseA.ky, {.rel = 4 * kEps}));
}

TEST(EigenvalueTest, CircleMatrixMatchesItsCharacteristicPolynomial) {
  // docs/math.md §2: det(sI − A) = (s+K_x)(s² + K_h s + K_y v_r²) + ω_r²(s + K_h)
  //   = s³ + c₂s² + c₁s + c₀ with c₂ = K_x + K_h, c₁ = K_y v_r² + K_x K_h + ω_r²,
  //     c₀ = K_x K_y v_r² + ω_r² K_h.
  // By Vieta: Σλ = −c₂, Σλᵢλⱼ = c₁, Πλ = −c₀; and p(λ) = 0 at each eigenvalue.
  for (const TrackingGains& g : {kCaseA, kCaseB, TrackingGains{0.1, 20.0, 2.4}}) {
    for (double vr : {0.2, -0.2, 0.5}) {
      for (double wr : {0.0, 0.5, -1.5, 4.0}) {
        const std::vector<Complex> l = Eigenvalues(CircleMatrix(g, vr, wr));
        const double c2 = g.kx + g.kh;
        const double c1 = g.ky * vr * vr + g.kx * g.kh + wr * wr;
        const double c0 = g.kx * g.ky * vr * vr + wr * wr * g.kh;
        // Coefficients are ≤ ~20; symmetric functions of eigenvalues computed
        // to ~1e-14·‖A‖ (or √eps for the near-double roots of case A with
        // ω_r = 0): 1e-6 relative to the coefficient's scale covers both.
        const double scale = 1.0 + c2 + c1 + c0;
        EXPECT_TRUE(Near((l[0] + l[1] + l[2]).real(), -c2, {.abs = 1e-6 * scale}));
        EXPECT_TRUE(
            Near((l[0] * l[1] + l[0] * l[2] + l[1] * l[2]).real(), c1, {.abs = 1e-6 * scale}));
        EXPECT_TRUE(Near((l[0] * l[1] * l[2]).real(), -c0, {.abs = 1e-6 * scale}));
        for (const Complex& s : l) {
          const Complex p = (s + g.kx) * (s * s + g.kh * s + g.ky * vr * vr) + wr * wr * (s + g.kh);
          EXPECT_LT(std::abs(p), 1e-6 * scale) << "λ = " << s;
          EXPECT_LT(s.real(), 0.0) << "λ = " << s;  // stable for every ω_r, either direction
        }
        // With ω_r = 0 the circle matrix is the straight-line one.
        if (wr == 0.0) {
          EXPECT_TRUE(CircleMatrix(g, vr, wr).isApprox(StraightLineMatrix(g, vr)));
        }
      }
    }
  }
}

TEST(EigenvalueTest, CircleMatrixIsTheJacobianOfTheClosedLoopErrorDynamics) {
  // The nonlinear error dynamics (docs/math.md §2) with (v, ω) from TrackingLaw:
  //   ẋ_e = ω y_e − v + v_r cos h_e, ẏ_e = −ω x_e + v_r sin h_e, ḣ_e = ω_r − ω.
  // Their Jacobian at e = 0 must be the circle matrix: this ties the matrix
  // used above to the code. Central differences with step 1e-6: truncation
  // O(δ²·|f'''|) ≈ 1e-12·gains, rounding O(eps/δ) ≈ 1e-10: tolerance 1e-7.
  const auto f = [](const TrackingGains& g, const Twist2& r, const Eigen::Vector3d& e) {
    const Twist2 u = TrackingLaw(TrackingLawForm::kChapter, g, {e[0], e[1], e[2]}, r);
    return Eigen::Vector3d(u.w * e[1] - u.v + r.v * std::cos(e[2]),
                           -u.w * e[0] + r.v * std::sin(e[2]), r.w - u.w);
  };
  const double delta = 1e-6;
  for (const TrackingGains& g : {kCaseA, kCaseB}) {
    for (const Twist2 r : {Twist2{0.2, 0.0}, Twist2{-0.3, 0.7}, Twist2{0.1, -2.0}}) {
      Eigen::Matrix3d jacobian;
      for (int j = 0; j < 3; ++j) {
        const Eigen::Vector3d step = delta * Eigen::Vector3d::Unit(j);
        jacobian.col(j) = (f(g, r, step) - f(g, r, -step)) / (2 * delta);
      }
      const Eigen::Matrix3d expected = CircleMatrix(g, r.v, r.w);
      EXPECT_LT((jacobian - expected).cwiseAbs().maxCoeff(), 1e-7) << "J =\n"
                                                                   << jacobian << "\nA =\n"
                                                                   << expected;
    }
  }
}

// ------------------------------------------------------- LimitTwist ----

// Default limits (params.h): v_max 0.5 m/s, ω_max 6 rad/s, wheel 20 rad/s;
// geometry R = 25 mm, L = 70 mm, so a wheel's rim speed limit is
// Rω_w,max = 0.5 m/s and the fastest wheel moves at |v| + |ω|L/2 = |v| + 0.035|ω|.
constexpr DriveGeometry kGeometry{0.025, 0.07};

double FastestWheel(const Twist2& t, const DriveGeometry& g) {
  const WheelPair<double> w = WheelRatesFromTwist(g, t);
  return std::max(std::abs(w.left), std::abs(w.right));
}

TEST(LimitTwistTest, NoChangeInsideTheLimits) {
  for (const WheelSaturation mode :
       {WheelSaturation::kKeepTurnRate, WheelSaturation::kKeepCurvature}) {
    LimitsParams limits;
    limits.saturation = mode;
    // 0.2 + 0.035·3 = 0.305 m/s ≤ 0.5: nothing to do. Output is the input, bit for bit.
    for (const Twist2 t : {Twist2{0.2, 3.0}, Twist2{-0.2, -3.0}, Twist2{0.0, 6.0}, Twist2{0.5, 0.0},
                           Twist2{-0.5, 0.0}, Twist2{0.0, 0.0}}) {
      const LimitedTwist out = LimitTwist(limits, kGeometry, t);
      EXPECT_EQ(out.twist.v, t.v);
      EXPECT_EQ(out.twist.w, t.w);
      EXPECT_FALSE(out.clamped);
      EXPECT_FALSE(out.wheel_saturated);
    }
  }
}

TEST(LimitTwistTest, KeepTurnRateClampsAndKeepsOmega) {
  LimitsParams limits;  // keep_turn_rate is the default
  ASSERT_EQ(limits.saturation, WheelSaturation::kKeepTurnRate);
  // |v| > v_max only: v ← ±0.5; 0.5 + 0 ≤ 0.5, no wheel saturation.
  LimitedTwist out = LimitTwist(limits, kGeometry, {0.8, 0.0});
  EXPECT_EQ(out.twist.v, 0.5);
  EXPECT_EQ(out.twist.w, 0.0);
  EXPECT_TRUE(out.clamped);
  EXPECT_FALSE(out.wheel_saturated);
  // |ω| > ω_max only: ω ← −6, then 0.1 + 0.035·6 = 0.31 ≤ 0.5.
  out = LimitTwist(limits, kGeometry, {0.1, -9.0});
  EXPECT_EQ(out.twist.v, 0.1);
  EXPECT_EQ(out.twist.w, -6.0);
  EXPECT_TRUE(out.clamped);
  EXPECT_FALSE(out.wheel_saturated);
  // Both in range but a wheel too fast: (0.4, 5): 0.4 + 0.175 = 0.575 > 0.5.
  // ω fits (|ω| ≤ 2Rω_w,max/L = 14.29 rad/s) and is kept; v ← 0.5 − 0.175 = 0.325.
  out = LimitTwist(limits, kGeometry, {0.4, 5.0});
  EXPECT_EQ(out.twist.w, 5.0);
  EXPECT_TRUE(Near(out.twist.v, 0.325, {.abs = 1e-15}));  // two roundings of O(0.5)
  EXPECT_FALSE(out.clamped);
  EXPECT_TRUE(out.wheel_saturated);
  EXPECT_TRUE(
      Near(FastestWheel(out.twist, kGeometry), 20.0, {.abs = 1e-12}));  // right wheel at the limit
  // Reversing and turning right: signs kept, (−0.4, −5) → (−0.325, −5).
  out = LimitTwist(limits, kGeometry, {-0.4, -5.0});
  EXPECT_EQ(out.twist.w, -5.0);
  EXPECT_TRUE(Near(out.twist.v, -0.325, {.abs = 1e-15}));
  EXPECT_TRUE(out.wheel_saturated);
  // Output clamp and wheel limit together: (0.9, 8) → ω 6, v 0.5 → 0.5 − 0.21 = 0.29.
  out = LimitTwist(limits, kGeometry, {0.9, 8.0});
  EXPECT_EQ(out.twist.w, 6.0);
  EXPECT_TRUE(Near(out.twist.v, 0.29, {.abs = 1e-15}));
  EXPECT_TRUE(out.clamped);
  EXPECT_TRUE(out.wheel_saturated);
}

TEST(LimitTwistTest, KeepTurnRateCapsOmegaWhenItDoesNotFit) {
  // With ω_max = 20 rad/s above the wheels' 2Rω_w,max/L = 2·0.5/0.07 = 14.2857 rad/s,
  // ω is cut to 14.2857 and v to 0.5 − 14.2857·0.035 = 0 (turn in place).
  LimitsParams limits;
  limits.w_max_radps = 20.0;
  const LimitedTwist out = LimitTwist(limits, kGeometry, {0.1, 18.0});
  EXPECT_TRUE(Near(out.twist.w, 1.0 / 0.07, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(out.twist.v, 0.0, {.abs = 1e-15}));
  EXPECT_GE(out.twist.v, 0.0);  // sign kept (or zero)
  EXPECT_FALSE(out.clamped);    // 18 < ω_max = 20: no output clamp
  EXPECT_TRUE(out.wheel_saturated);
  const LimitedTwist neg = LimitTwist(limits, kGeometry, {-0.1, -18.0});
  EXPECT_TRUE(Near(neg.twist.w, -1.0 / 0.07, {.rel = 4 * kEps}));
  EXPECT_LE(neg.twist.v, 0.0);
}

TEST(LimitTwistTest, KeepCurvatureScalesBoth) {
  LimitsParams limits;
  limits.saturation = WheelSaturation::kKeepCurvature;
  // (0.5, 6): both at their output limits, fastest wheel 0.5 + 0.21 = 0.71 m/s:
  // scale 0.5/0.71 → (0.352113, 4.225352), ω/v = 12 kept, fastest wheel = 0.5 m/s.
  LimitedTwist out = LimitTwist(limits, kGeometry, {0.5, 6.0});
  EXPECT_TRUE(Near(out.twist.v, 0.5 * 0.5 / 0.71, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(out.twist.w, 6.0 * 0.5 / 0.71, {.rel = 4 * kEps}));
  EXPECT_FALSE(out.clamped);
  EXPECT_TRUE(out.wheel_saturated);
  // (1.0, −3): v over by 2×: scale 0.5 → (0.5, −1.5), fastest 0.5 + 0.0525 =
  // 0.5525 > 0.5: scale again to 0.5/(1 + 0.105) → (0.452489, −1.357466).
  out = LimitTwist(limits, kGeometry, {1.0, -3.0});
  EXPECT_TRUE(Near(out.twist.v, 0.5 / 1.105, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(out.twist.w, -3.0 * 0.5 / 1.105, {.rel = 4 * kEps}));
  EXPECT_TRUE(out.clamped);
  EXPECT_TRUE(out.wheel_saturated);
  // ω only over (0.1, 12): scale 0.5 → (0.05, 6); fastest 0.05 + 0.21 = 0.26: fine.
  out = LimitTwist(limits, kGeometry, {0.1, 12.0});
  EXPECT_TRUE(Near(out.twist.v, 0.05, {.rel = 4 * kEps}));
  EXPECT_TRUE(Near(out.twist.w, 6.0, {.rel = 4 * kEps}));
  EXPECT_TRUE(out.clamped);
  EXPECT_FALSE(out.wheel_saturated);
}

TEST(LimitTwistTest, FlagsAreExactAtTheVelocityLimit) {
  // keep_curvature, straight at |v| > v_max with v_max = Rω_w,max (the
  // natural configuration: the defaults, 0.025·20 = 0.5 m/s): the output
  // clamp brings the wheels exactly to their limit, so only `clamped` may be
  // set, whatever the rounding of v·(v_max/v). Checked on the defaults and on
  // random geometries configured the same way.
  std::mt19937_64 rng(0x5eed'0203);
  std::uniform_real_distribution<double> radius(0.01, 0.1), wheel(5.0, 50.0), over(1.0001, 5.0);
  for (int i = 0; i < 10000; ++i) {
    LimitsParams limits;
    limits.saturation = WheelSaturation::kKeepCurvature;
    DriveGeometry g = kGeometry;
    if (i > 0) {
      g.wheel_radius_m = radius(rng);
      limits.wheel_speed_max_radps = wheel(rng);
      limits.v_max_mps = g.wheel_radius_m * limits.wheel_speed_max_radps;
    }
    const double v = (i % 2 == 0 ? 1.0 : -1.0) * over(rng) * limits.v_max_mps;
    const LimitedTwist out = LimitTwist(limits, g, {v, 0.0});
    ASSERT_TRUE(Near(std::abs(out.twist.v), limits.v_max_mps, {.rel = 2 * kEps})) << i;
    ASSERT_TRUE(out.clamped) << i;
    ASSERT_FALSE(out.wheel_saturated) << "case " << i << ": v = " << v;
  }
}

TEST(LimitTwistTest, RandomCommandsRespectEveryLimitAndKeepSigns) {
  // Over the default geometry, robot R0 of docs/math.md §10 (R = 30 mm, L = 0.15 m)
  // and random ones; ω_max below and above the wheels' 2Rω_w,max/L.
  std::mt19937_64 rng(0x5eed'0202);
  std::uniform_real_distribution<double> speed(-2.0, 2.0), turn(-60.0, 60.0);
  std::uniform_real_distribution<double> radius(0.01, 0.1), track(0.05, 0.5), wheel(5.0, 50.0);
  for (const WheelSaturation mode :
       {WheelSaturation::kKeepTurnRate, WheelSaturation::kKeepCurvature}) {
    for (int setup = 0; setup < 40; ++setup) {
      LimitsParams limits;
      limits.saturation = mode;
      DriveGeometry g = kGeometry;
      if (setup == 1) g = {0.03, 0.15};
      if (setup >= 2) {
        g = {radius(rng), track(rng)};
        limits.wheel_speed_max_radps = wheel(rng);
        limits.v_max_mps = 0.5 + 0.5 * (setup % 3);
      }
      limits.w_max_radps = setup % 2 == 0 ? 6.0 : 1e3;  // 1e3: the wheels bind first
      const double wheel_max_mps = g.wheel_radius_m * limits.wheel_speed_max_radps;
      const double w_fit = std::min(limits.w_max_radps, 2 * wheel_max_mps / g.track_width_m);
      for (int i = 0; i < 2000; ++i) {
        const Twist2 cmd{speed(rng), turn(rng)};
        const LimitedTwist out = LimitTwist(limits, g, cmd);
        const Twist2& t = out.twist;
        // Limits hold up to a few ulps (1e-12 relative covers the products).
        ASSERT_LE(std::abs(t.v), limits.v_max_mps * (1 + 1e-12));
        ASSERT_LE(std::abs(t.w), limits.w_max_radps * (1 + 1e-12));
        ASSERT_LE(FastestWheel(t, g), limits.wheel_speed_max_radps * (1 + 1e-12));
        // Signs preserved (zero allowed), exactly; magnitudes never grow.
        ASSERT_GE(t.v * cmd.v, 0.0)
            << "setup " << setup << " cmd (" << cmd.v << ", " << cmd.w << ")";
        ASSERT_GE(t.w * cmd.w, 0.0);
        ASSERT_LE(std::abs(t.v), std::abs(cmd.v));
        ASSERT_LE(std::abs(t.w), std::abs(cmd.w));
        // Flags say whether anything changed, and why.
        const bool changed = t.v != cmd.v || t.w != cmd.w;
        ASSERT_EQ(changed, out.clamped || out.wheel_saturated);
        const bool over_output =
            std::abs(cmd.v) > limits.v_max_mps || std::abs(cmd.w) > limits.w_max_radps;
        ASSERT_EQ(out.clamped, over_output);
        if (mode == WheelSaturation::kKeepCurvature) {
          // ω/v unchanged: t.w·cmd.v = t.v·cmd.w up to rounding (|products| ≤ 120).
          ASSERT_TRUE(Near(t.w * cmd.v, t.v * cmd.w, {.abs = 1e-12}));
        } else if (std::abs(cmd.w) <= w_fit) {
          // keep_turn_rate keeps ω whenever it fits both ω_max and 2Rω_w,max/L.
          ASSERT_EQ(t.w, cmd.w);
        }
      }
    }
  }
}

}  // namespace
}  // namespace diffctl
