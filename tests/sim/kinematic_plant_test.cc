// Tests of sim/kinematic_plant.h: the ideal unicycle and the imperfect
// differential drive (wheel radius and track errors, wheel slip).
#include "sim/kinematic_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "core/kinematics.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::Near;

constexpr double kDt = 0.001;             // [s] 1 kHz physics
const DriveGeometry kModel{0.025, 0.07};  // R, L of the rac robot

PlantSpec Spec(double r_left = 1.0, double r_right = 1.0, double track = 1.0, double slip = 0.0) {
  PlantSpec s;
  s.wheel_radius_scale = {r_left, r_right};
  s.track_width_scale = track;
  s.wheel_slip_sigma = slip;
  return s;
}

TEST(KinematicPlant, IdealFollowsTheExactCircle) {
  // v = 0.2 m/s, ω = 0.5 rad/s for 1 s: a circle of radius ρ = v/ω = 0.4 m,
  // x = ρ sin(ωt) = 0.4 sin 0.5, y = ρ(1 − cos ωt), h = 0.5.
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt);
  plant.SetCommand({0.2, 0.5});
  for (int i = 0; i < 1000; ++i) plant.Step();
  // 1e-12: rounding of 1000 rotation products (the arc itself is exact).
  EXPECT_TRUE(Near(plant.pose().x, 0.4 * std::sin(0.5), {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.pose().y, 0.4 * (1.0 - std::cos(0.5)), {.abs = 1e-12}));
  EXPECT_TRUE(AngleNear(plant.pose().h, 0.5, {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.body_twist().v, 0.2, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.body_twist().w, 0.5, {.abs = 1e-15}));
  // No wheels in the ideal plant.
  EXPECT_EQ(plant.wheel_angle_rad().left, 0.0);
  EXPECT_EQ(plant.wheel_angle_rad().right, 0.0);
  EXPECT_TRUE(plant.fast_path());
}

TEST(KinematicPlant, UnitScalesEqualTheIdealPlantBitForBit) {
  // Unit scales, no slip: the same fast path on the same twist, so the poses
  // are identical, not merely close (EXPECT_EQ on purpose).
  const Pose2 start{0.3, -0.2, 3.0};
  KinematicPlant ideal(start, kDt);
  KinematicPlant wheeled(start, kDt, kModel, Spec(), 42);
  EXPECT_TRUE(wheeled.fast_path());
  const Twist2 commands[] = {{0.3, 0.0}, {0.2, 1.5}, {-0.1, -2.0}, {0.0, 4.0}, {0.25, 0.01}};
  int n = 0;
  for (const Twist2& c : commands) {
    ideal.SetCommand(c);
    wheeled.SetCommand(c);
    for (int i = 0; i < 1500; ++i) {
      ideal.Step();
      wheeled.Step();
      if (++n == 3000) {  // kidnap both halfway
        ideal.SetPose({1.0, 0.5, -3.1});
        wheeled.SetPose({1.0, 0.5, -3.1});
      }
      ASSERT_EQ(ideal.pose().x, wheeled.pose().x) << "step " << n;
      ASSERT_EQ(ideal.pose().y, wheeled.pose().y) << "step " << n;
      ASSERT_EQ(ideal.pose().h, wheeled.pose().h) << "step " << n;
    }
    EXPECT_EQ(ideal.body_twist().v, wheeled.body_twist().v);
    EXPECT_EQ(ideal.body_twist().w, wheeled.body_twist().w);
  }
}

TEST(KinematicPlant, WheelAnglesFollowTheModelInverseKinematics) {
  // ω_{R,L} = (v ± ωL/2)/R: v = 0.1, ω = 0.5, L/2 = 0.035, R = 0.025
  // → ω_R = 0.1175/0.025 = 4.7 rad/s, ω_L = 0.0825/0.025 = 3.3 rad/s;
  // after 1 s: φ_R = 4.7 rad, φ_L = 3.3 rad. The true radii do not matter:
  // the motor controller only knows the model.
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.01, 0.97, 1.1), 1);
  plant.SetCommand({0.1, 0.5});
  EXPECT_TRUE(Near(plant.wheel_rate_radps().right, 4.7, {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.wheel_rate_radps().left, 3.3, {.abs = 1e-12}));
  for (int i = 0; i < 1000; ++i) plant.Step();
  // 1e-12: 1000·(4.7·0.001) with two roundings, ulp(4.7) ≈ 9e-16.
  EXPECT_TRUE(Near(plant.wheel_angle_rad().right, 4.7, {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.wheel_angle_rad().left, 3.3, {.abs = 1e-12}));
  // Kidnap moves the body only.
  plant.SetPose({2.0, 1.0, 0.5});
  EXPECT_TRUE(Near(plant.wheel_angle_rad().right, 4.7, {.abs = 1e-11}));
  EXPECT_TRUE(Near(plant.pose().x, 2.0, {.abs = 0.0}));
  // Backwards: the angles decrease again; 1 s of (−0.1, −0.5) undoes them.
  plant.SetCommand({-0.1, -0.5});
  for (int i = 0; i < 1000; ++i) plant.Step();
  EXPECT_TRUE(Near(plant.wheel_angle_rad().right, 0.0, {.abs = 1e-11}));
  EXPECT_TRUE(Near(plant.wheel_angle_rad().left, 0.0, {.abs = 1e-11}));
}

TEST(KinematicPlant, UnequalRadiiCurveAsPredicted) {
  // R_true = [1.002, 0.998]·R, straight command v = 0.2 m/s: both wheels turn
  // at v/R, so per step t_L = 1.002·v·dt, t_R = 0.998·v·dt and
  // Δd = v·dt, Δh = (t_R − t_L)/L = −0.004·v·dt/0.07.
  // Per metre: Δh = −0.004/0.07 = −0.0571429 rad, on an arc of radius
  // ρ = 17.5 m: after 1 m (5000 steps) x = ρ sin(1/ρ) = 0.999455871,
  // y = −ρ(1 − cos(1/ρ)) = −0.0285636549.
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.002, 0.998), 3);
  EXPECT_TRUE(plant.fast_path());  // no slip: precomputed arc
  plant.SetCommand({0.2, 0.0});
  for (int i = 0; i < 5000; ++i) plant.Step();
  const double dh_per_m = (0.998 - 1.002) / 0.07;
  const double rho = -1.0 / dh_per_m;
  // 1e-10: rounding of 5000 steps (rotation recurrence, sums), far below
  // the effect (5.7e-2 rad, 2.9e-2 m).
  EXPECT_TRUE(AngleNear(plant.pose().h, dh_per_m, {.abs = 1e-10}));
  EXPECT_TRUE(Near(plant.pose().h, -0.0571429, {.abs = 1e-7}));
  EXPECT_TRUE(Near(plant.pose().x, rho * std::sin(1.0 / rho), {.abs = 1e-10}));
  EXPECT_TRUE(Near(plant.pose().y, -rho * (1.0 - std::cos(1.0 / rho)), {.abs = 1e-10}));
  EXPECT_TRUE(Near(plant.pose().y, -0.0285636549, {.abs = 1e-9}));
  // True twist: v = (1.002 + 0.998)/2·0.2 = 0.2, ω = 0.2·dh_per_m = −0.0114286 rad/s.
  EXPECT_TRUE(Near(plant.body_twist().v, 0.2, {.abs = 1e-14}));
  EXPECT_TRUE(Near(plant.body_twist().w, 0.2 * dh_per_m, {.abs = 1e-14}));
  // Ground travel per step: 1.002·0.2·0.001 and 0.998·0.2·0.001 m.
  EXPECT_TRUE(Near(plant.wheel_travel_m().left, 2.004e-4, {.abs = 1e-18}));
  EXPECT_TRUE(Near(plant.wheel_travel_m().right, 1.996e-4, {.abs = 1e-18}));
}

TEST(KinematicPlant, TrackScaleChangesTheTurnRate) {
  // L_true = 1.25·L: commanded ω = 1 rad/s gives wheel speeds ±ωL/2, so
  // ω_true = (t_R − t_L)/(L_true·dt) = ω·L/L_true = 1/1.25 = 0.8 rad/s.
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.0, 1.0, 1.25), 4);
  plant.SetCommand({0.0, 1.0});
  for (int i = 0; i < 1000; ++i) plant.Step();
  EXPECT_TRUE(Near(plant.body_twist().w, 0.8, {.abs = 1e-13}));
  EXPECT_TRUE(AngleNear(plant.pose().h, 0.8, {.abs = 1e-12}));  // 1 s at 0.8 rad/s
  EXPECT_TRUE(Near(plant.pose().x, 0.0, {.abs = 1e-15}));       // turned in place
  // From the origin with v = 0.1 as well (v is unchanged: equal radii): a
  // circle of radius ρ = v/ω_true = 0.125 m; after 1 s, x = ρ sin 0.8,
  // y = ρ(1 − cos 0.8).
  plant.SetPose({0.0, 0.0, 0.0});
  plant.SetCommand({0.1, 1.0});
  for (int i = 0; i < 1000; ++i) plant.Step();
  EXPECT_TRUE(Near(plant.pose().x, 0.125 * std::sin(0.8), {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.pose().y, 0.125 * (1.0 - std::cos(0.8)), {.abs = 1e-12}));
}

TEST(KinematicPlant, SlipNoiseHasTheStatedStatistics) {
  // σ = 0.01, straight at v = 0.2: t_j = v·dt·(1 + σ n_j). Observables:
  //   per-wheel ratio r_j = t_j/(v·dt) = 1 + σ n_j:  mean 1, std σ = 0.01;
  //   Δd/(v·dt) = 1 + σ(n_L + n_R)/2:               std σ/√2 = 0.0070711;
  //   Δh·L/(v·dt) = σ(n_R − n_L):                  std σ√2 = 0.0141421.
  // N = 200 000 steps: the sample std has relative standard error
  // 1/√(2N) = 0.16 %, so 1 % is > 6 standard errors; the sample mean of r_j
  // has standard error σ/√N = 2.2e-5, bound 1e-4 (4.5 standard errors); the
  // left/right correlation has standard error 1/√N = 0.0022, bound 0.01.
  constexpr double kSigma = 0.01;
  constexpr int kN = 200000;
  constexpr double kStep = 0.2 * kDt;
  KinematicPlant plant({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.0, 1.0, 1.0, kSigma), 2024);
  EXPECT_FALSE(plant.fast_path());
  plant.SetCommand({0.2, 0.0});
  double s_l = 0, s_ll = 0, s_r = 0, s_rr = 0, s_lr = 0, s_d = 0, s_dd = 0, s_h = 0, s_hh = 0;
  for (int i = 0; i < kN; ++i) {
    plant.Step();
    const double r_l = plant.wheel_travel_m().left / kStep - 1.0;
    const double r_r = plant.wheel_travel_m().right / kStep - 1.0;
    const double d = plant.body_twist().v * kDt / kStep - 1.0;
    const double h = plant.body_twist().w * kDt * kModel.track_width_m / kStep;
    s_l += r_l, s_ll += r_l * r_l, s_r += r_r, s_rr += r_r * r_r, s_lr += r_l * r_r;
    s_d += d, s_dd += d * d, s_h += h, s_hh += h * h;
  }
  const auto std_of = [](double s, double ss) { return std::sqrt(ss / kN - (s / kN) * (s / kN)); };
  EXPECT_TRUE(Near(s_l / kN, 0.0, {.abs = 1e-4}));
  EXPECT_TRUE(Near(s_r / kN, 0.0, {.abs = 1e-4}));
  EXPECT_TRUE(Near(std_of(s_l, s_ll), kSigma, {.rel = 0.01}));
  EXPECT_TRUE(Near(std_of(s_r, s_rr), kSigma, {.rel = 0.01}));
  EXPECT_TRUE(Near(std_of(s_d, s_dd), kSigma / std::sqrt(2.0), {.rel = 0.01}));
  EXPECT_TRUE(Near(std_of(s_h, s_hh), kSigma * std::sqrt(2.0), {.rel = 0.01}));
  const double corr = (s_lr / kN) / (std_of(s_l, s_ll) * std_of(s_r, s_rr));
  EXPECT_TRUE(Near(corr, 0.0, {.abs = 0.01}));
  // Wheel angles are the commanded ones (slip is on the ground): 200 s at
  // v/R = 8 rad/s = 1600 rad, kept as 2e5·(8·0.001) (no step-by-step sum);
  // 1e-11: a few ulps of 1600 (2.3e-13) plus 0.008's representation error × 2e5.
  EXPECT_TRUE(Near(plant.wheel_angle_rad().left, 1600.0, {.abs = 1e-11}));
}

TEST(KinematicPlant, SlipIsDeterministicUnderASeed) {
  const auto run = [](std::uint64_t seed) {
    KinematicPlant plant({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.0, 1.0, 1.0, 0.02), seed);
    plant.SetCommand({0.3, 0.4});
    for (int i = 0; i < 2000; ++i) plant.Step();
    return plant.pose();
  };
  const Pose2 a = run(7), b = run(7), c = run(8);
  // Same seed: the same numbers through the same operations, bit-identical.
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.y, b.y);
  EXPECT_EQ(a.h, b.h);
  // Another seed: another path (differences ~σ·v·dt·√N ≈ 3e-4 m, not 0).
  EXPECT_NE(a.x, c.x);
  EXPECT_NE(a.h, c.h);
}

TEST(KinematicPlant, StepDoesNotAllocate) {
  KinematicPlant slip({0.0, 0.0, 0.0}, kDt, kModel, Spec(1.002, 0.998, 1.01, 0.01), 5);
  KinematicPlant ideal({0.0, 0.0, 0.0}, kDt);
  test::AllocationGuard guard;
  for (int i = 0; i < 1000; ++i) {
    if (i % 100 == 0) {
      slip.SetCommand({0.2, 0.001 * i});
      ideal.SetCommand({0.2, 0.001 * i});
    }
    slip.Step();
    ideal.Step();
  }
  slip.SetPose({1.0, 1.0, 1.0});
  const int allocations = guard.count();
  EXPECT_EQ(allocations, 0);
}

TEST(KinematicPlant, RejectsBadSpecs) {
  EXPECT_THROW(KinematicPlant({}, 0.0, kModel, Spec(), 1), std::invalid_argument);
  EXPECT_THROW(KinematicPlant({}, kDt, {0.0, 0.07}, Spec(), 1), std::invalid_argument);
  EXPECT_THROW(KinematicPlant({}, kDt, kModel, Spec(0.0, 1.0), 1), std::invalid_argument);
  EXPECT_THROW(KinematicPlant({}, kDt, kModel, Spec(1.0, NAN), 1), std::invalid_argument);
  EXPECT_THROW(KinematicPlant({}, kDt, kModel, Spec(1.0, 1.0, -1.0), 1), std::invalid_argument);
  EXPECT_THROW(KinematicPlant({}, kDt, kModel, Spec(1.0, 1.0, 1.0, -0.1), 1),
               std::invalid_argument);
  EXPECT_NO_THROW(KinematicPlant({}, kDt, kModel, Spec(1.0, 1.0, 1.0, 0.0), 1));
}

}  // namespace
}  // namespace diffctl
