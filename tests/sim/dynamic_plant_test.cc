// Tests of sim/dynamic_plant.h against closed forms of docs/math.md §4's reduced
// dynamics. The rac defaults (docs/math.md §4) give, with L_a = 0 below the limit:
//   per-wheel torque τ_j = a V_j − b_e ω_j, a = ηNk_M/R_a = 2.5394e−4 N·m/V,
//   b_e = ηN²k_M k_E/R_a = 1.9345e−6 N·m·s;
//   m_e = m + 2J_w/R² = 0.6 + 2·2e−6/6.25e−4 = 0.6064 kg,
//   I_e = I + J_w L²/(2R²) = 6e−4 + 2e−6·4.9e−3/1.25e−3 = 6.0784e−4 kg·m²;
//   straight line (V_L = V_R = V): m_e v̇ = 2aV/R − (d_v + 2b_e/R²) v,
//   pure rotation (V_R = −V_L = V): I_e ω̇ = aVL/R − (d_ω + b_e L²/(2R²)) ω.
#include "sim/dynamic_plant.h"

#include "core/mrac.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::AngleNear;
using test::Near;

constexpr double kDt = 0.001;  // [s] 1 kHz physics

const RobotParams kRobot{};
const MotorParams kMotor{};

// Closed-form constants of the defaults (file comment).
double A() { return kMotor.efficiency * kMotor.gear_ratio * kMotor.torque_constant_NmpA / 30.0; }
double Be() { return BackEmfDamping(kMotor); }
double Me(double mass_scale = 1.0) {
  return mass_scale * kRobot.mass_kg + 2.0 * kRobot.wheel_inertia_kgm2 / (0.025 * 0.025);
}
double Ie() {
  return kRobot.inertia_kgm2 + kRobot.wheel_inertia_kgm2 * 0.07 * 0.07 / (2.0 * 0.025 * 0.025);
}
double Dv() { return kRobot.linear_damping_Nspm + 2.0 * Be() / (0.025 * 0.025); }
double Dw() { return kRobot.angular_damping_Nms + Be() * 0.07 * 0.07 / (2.0 * 0.025 * 0.025); }

DynamicPlant Plant(const PlantSpec& spec = {}, const MotorParams& motor = kMotor, double dt = kDt,
                   const Pose2& start = {}) {
  return DynamicPlant(start, dt, kRobot, motor, spec, 7);
}

void StepN(DynamicPlant& plant, int steps) {
  for (int i = 0; i < steps; ++i) plant.Step();
}

TEST(DynamicPlant, EffectiveMassAndInertiaAreMathMdReducedForm) {
  const DynamicPlant plant = Plant();
  EXPECT_TRUE(Near(plant.effective_mass_kg(), 0.6064, {.rel = 1e-14}));
  EXPECT_TRUE(Near(plant.effective_inertia_kgm2(), 6.0784e-4, {.rel = 1e-14}));
  EXPECT_EQ(plant.mass_coupling_kgm(), 0.0);  // equal radii: diagonal
  // θ* (docs/math.md §5, g = 1): (m_e, d_v + 2b_e/R², I_e, d_ω + b_e L²/(2R²)).
  const auto theta = MracThetaFromModel(kRobot, kMotor);
  EXPECT_TRUE(Near(theta[0], Me(), {.rel = 1e-15}));
  EXPECT_TRUE(Near(theta[1], Dv(), {.rel = 1e-15}));
  EXPECT_TRUE(Near(theta[2], Ie(), {.rel = 1e-15}));
  EXPECT_TRUE(Near(theta[3], Dw(), {.rel = 1e-15}));
  // 2b_e/R² = 6.1905e−3 → θ₂ = 0.20619; b_e L²/(2R²) = 7.583e−6 → θ₄ = 2.0758e−4.
  EXPECT_TRUE(Near(theta[1], 0.20619, {.abs = 1e-5}));
  EXPECT_TRUE(Near(theta[3], 2.0758e-4, {.abs = 1e-8}));
  PlantSpec heavy;
  heavy.mass_scale = 1.5;
  heavy.inertia_scale = 2.0;
  const auto t = TrueMracTheta(kRobot, kMotor, heavy);
  EXPECT_TRUE(Near(t[0], 0.9 + 0.0064, {.rel = 1e-14}));
  EXPECT_TRUE(Near(t[2], 1.2e-3 + 7.84e-6, {.rel = 1e-14}));
}

TEST(DynamicPlant, StallCurrentAtFullDuty) {
  // At rest (ω_w = 0) and 100 %: i = V_s/R_a = 0.4 A (= I_max, not clipped).
  DynamicPlant plant = Plant();
  plant.SetDuty({100.0, 100.0});
  plant.BlockWheel(0, true);
  plant.BlockWheel(1, true);
  StepN(plant, 10);
  EXPECT_TRUE(Near(plant.currents_A().left, 0.4, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.currents_A().right, 0.4, {.abs = 1e-15}));
  EXPECT_FALSE(plant.current_limited());
  // A 0.3 A driver clips it and says so.
  MotorParams low = kMotor;
  low.current_limit_A = 0.3;
  DynamicPlant clipped = Plant({}, low);
  clipped.SetDuty({100.0, -100.0});
  clipped.Step();
  EXPECT_EQ(clipped.currents_A().left, 0.3);
  EXPECT_EQ(clipped.currents_A().right, -0.3);
  EXPECT_TRUE(clipped.current_limited());
  EXPECT_EQ(clipped.current_limited_steps(), 1);
}

TEST(DynamicPlant, StraightStepResponseIsTheLinearOde) {
  // Duty D on both wheels: m_e v̇ = F₀ − d v, F₀ = 2aV/R, d = d_v + 2b_e/R²:
  // v(t) = v_ss(1 − e^{−t/τ}), v_ss = F₀/d, τ = m_e/d.
  // 60 %: V = 7.2 V, F₀ = 2·2.5394e−4·7.2/0.025 = 0.14627 N, v_ss = 0.70938 m/s,
  // τ = 0.6064/0.20619 = 2.9410 s. The current stays below the limit
  // (it falls from 0.24 A as v grows), so the ODE is linear.
  DynamicPlant plant = Plant();
  plant.SetDuty({60.0, 60.0});
  const double f0 = 2.0 * A() * 7.2 / 0.025;
  const double v_ss = f0 / Dv();
  const double tau = Me() / Dv();
  EXPECT_TRUE(Near(v_ss, 0.70938, {.abs = 1e-5}));
  EXPECT_TRUE(Near(tau, 2.9410, {.abs = 1e-4}));
  double x_expected = 0.0;
  for (int k = 1; k <= 3000; ++k) {
    plant.Step();
    const double t = k * kDt;
    if (k % 1000 == 0) {
      // RK4 at dt/τ = 3.4e−4: global error ~ (dt/τ)⁴/120 ≈ 1e−16, so rounding rules.
      EXPECT_TRUE(Near(plant.body_twist().v, v_ss * (1.0 - std::exp(-t / tau)), {.abs = 1e-12}));
    }
  }
  // x(t) = v_ss(t − τ(1 − e^{−t/τ})); ω stays 0, y 0, h 0.
  x_expected = v_ss * (3.0 - tau * (1.0 - std::exp(-3.0 / tau)));
  EXPECT_TRUE(Near(plant.pose().x, x_expected, {.abs = 1e-12}));
  EXPECT_TRUE(Near(plant.pose().y, 0.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.body_twist().w, 0.0, {.abs = 1e-15}));
  // Wheels: φ = x/R each.
  EXPECT_TRUE(Near(plant.wheel_angle_rad().left, x_expected / 0.025, {.abs = 1e-10}));
  EXPECT_TRUE(Near(plant.wheel_angle_rad().right, x_expected / 0.025, {.abs = 1e-10}));
}

TEST(DynamicPlant, SteadyStateSpeedSolvesForceBalanceWithBackEmf) {
  // Full duty: F(v) = 2a(V_s − k_E N v/R)/R = d_v v
  // → v = (2aV_s/R)/(d_v + 2b_e/R²) = 0.24378/0.20619 = 1.1823 m/s. The stall
  // current 0.4 A is the limit and falls with v, so the limit never cuts in.
  DynamicPlant plant = Plant();
  plant.SetDuty({100.0, 100.0});
  StepN(plant, 60000);  // 60 s = 20.4 τ: e^{−20.4} = 1.4e−9 of v_ss left
  const double v_ss = (2.0 * A() * 12.0 / 0.025) / Dv();
  EXPECT_TRUE(Near(v_ss, 1.1823, {.abs = 1e-4}));
  EXPECT_TRUE(Near(plant.body_twist().v, v_ss, {.rel = 1e-8}));
  EXPECT_FALSE(plant.current_limited());
  EXPECT_EQ(plant.current_limited_steps(), 0);
  // i = (V_s − k_E N v/R)/R_a at that speed.
  const double i_ss = (12.0 - 2.0534e-3 * 3.71 * v_ss / 0.025) / 30.0;
  EXPECT_TRUE(Near(plant.currents_A().left, i_ss, {.rel = 1e-8}));
}

TEST(DynamicPlant, PureRotationIsTheLinearOdeInOmega) {
  // V_R = −V_L = 6 V (50 %): I_e ω̇ = aVL/R − d_ω,tot ω, so
  // ω(t) = ω_ss(1 − e^{−t/τ}), ω_ss = (aVL/R)/d_ω,tot = 4.2663e−3/2.0758e−4
  // = 20.552 rad/s, τ = I_e/d_ω,tot = 2.9282 s. v stays 0, the pose turns in place.
  DynamicPlant plant = Plant();
  plant.SetDuty({-50.0, 50.0});
  const double w_ss = (A() * 6.0 * 0.07 / 0.025) / Dw();
  const double tau = Ie() / Dw();
  EXPECT_TRUE(Near(w_ss, 20.552, {.abs = 1e-3}));
  EXPECT_TRUE(Near(tau, 2.9282, {.abs = 1e-4}));
  StepN(plant, 2000);
  const double t = 2.0;
  EXPECT_TRUE(Near(plant.body_twist().w, w_ss * (1.0 - std::exp(-t / tau)), {.abs = 1e-10}));
  // h(t) = ω_ss(t − τ(1 − e^{−t/τ})) wrapped.
  EXPECT_TRUE(
      AngleNear(plant.pose().h, w_ss * (t - tau * (1.0 - std::exp(-t / tau))), {.abs = 1e-9}));
  EXPECT_TRUE(Near(plant.body_twist().v, 0.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.pose().x, 0.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.pose().y, 0.0, {.abs = 1e-15}));
  // ω_R = ωL/(2R) = −ω_L.
  EXPECT_TRUE(
      Near(plant.wheel_rate_radps().right, plant.body_twist().w * 0.035 / 0.025, {.rel = 1e-14}));
  EXPECT_TRUE(Near(plant.wheel_rate_radps().left, -plant.wheel_rate_radps().right, {.abs = 1e-14}));
}

TEST(DynamicPlant, Rk4ErrorIsFourthOrderInDt) {
  // The linear case v̇ = (F₀ − d v)/m_e, v(0) = 0, to T = 4 s at dt = 0.2 and
  // 0.1 s (dt/τ = 0.068, 0.034): RK4's error is C·dt⁴, ≈ v_ss·(T/τ)(dt/τ)⁴/120
  // ≈ 1e−7 m/s, far above rounding; halving dt divides it by 2⁴ = 16.
  double err[2];
  const double dts[2] = {0.2, 0.1};
  const double f0 = 2.0 * A() * 12.0 / 0.025;
  for (int k = 0; k < 2; ++k) {
    DynamicPlant plant = Plant({}, kMotor, dts[k]);
    plant.SetDuty({100.0, 100.0});
    StepN(plant, static_cast<int>(std::lround(4.0 / dts[k])));
    const double exact = f0 / Dv() * (1.0 - std::exp(-4.0 * Dv() / Me()));
    err[k] = std::abs(plant.body_twist().v - exact);
  }
  EXPECT_GT(err[0], 1e-10);  // well above rounding, the ratio means something
  // The ratio is 16·(1 + O(dt/τ)); ±15 % covers the O(dt) correction.
  EXPECT_TRUE(Near(err[0] / err[1], 16.0, {.rel = 0.15}));
}

TEST(DynamicPlant, SignsAndEnergy) {
  // Positive duty on both: forward along the heading (h = 0.5 → +x, +y).
  DynamicPlant fwd = Plant({}, kMotor, kDt, {0.0, 0.0, 0.5});
  fwd.SetDuty({40.0, 40.0});
  StepN(fwd, 500);
  EXPECT_GT(fwd.body_twist().v, 0.0);
  EXPECT_GT(fwd.pose().x, 0.0);
  EXPECT_GT(fwd.pose().y, 0.0);
  EXPECT_GT(fwd.wheel_angle_rad().left, 0.0);
  // Right > left: turns CCW (ω > 0, heading grows).
  DynamicPlant turn = Plant();
  turn.SetDuty({20.0, 60.0});
  StepN(turn, 500);
  EXPECT_GT(turn.body_twist().w, 0.0);
  EXPECT_GT(turn.pose().h, 0.0);
  EXPECT_GT(turn.pose().y, 0.0);
  // Duty 0 afterwards: back-EMF braking and damping only; kinetic energy
  // ½(m_e v² + I_e ω²) never grows.
  turn.SetDuty({0.0, 0.0});
  double energy = turn.kinetic_energy_J();
  EXPECT_TRUE(Near(
      energy,
      0.5 * (Me() * std::pow(turn.body_twist().v, 2) + Ie() * std::pow(turn.body_twist().w, 2)),
      {.rel = 1e-14}));
  for (int i = 0; i < 3000; ++i) {
    turn.Step();
    ASSERT_LE(turn.kinetic_energy_J(), energy) << "step " << i;
    energy = turn.kinetic_energy_J();
  }
  // Currents at duty 0 brake: opposite to the wheel rates.
  EXPECT_LT(turn.currents_A().right, 0.0);
}

TEST(DynamicPlant, HeavierRobotAcceleratesByTheEffectiveMassRatio) {
  // mass_scale 1.5: m_e' = 0.9 + 0.0064 = 0.9064 kg, so the initial
  // acceleration is m_e/m_e' = 0.6064/0.9064 = 0.66902 of nominal (not 1/1.5:
  // the wheel inertia is not scaled). Over one step each v(dt) is the closed
  // form v_ss(1 − e^{−dt d/m_e}).
  const double f0 = 2.0 * A() * 12.0 / 0.025;
  PlantSpec heavy;
  heavy.mass_scale = 1.5;
  DynamicPlant nominal = Plant();
  DynamicPlant heavier = Plant(heavy);
  nominal.SetDuty({100.0, 100.0});
  heavier.SetDuty({100.0, 100.0});
  nominal.Step();
  heavier.Step();
  const double v1 = f0 / Dv() * (1.0 - std::exp(-kDt * Dv() / Me()));
  const double v2 = f0 / Dv() * (1.0 - std::exp(-kDt * Dv() / Me(1.5)));
  EXPECT_TRUE(Near(nominal.body_twist().v, v1, {.rel = 1e-12}));
  EXPECT_TRUE(Near(heavier.body_twist().v, v2, {.rel = 1e-12}));
  // The ratio differs from m_e/m_e' by dt·d/2·(1/m_e − 1/m_e') = 5.6e−5 relative.
  EXPECT_TRUE(
      Near(heavier.body_twist().v / nominal.body_twist().v, 0.6064 / 0.9064, {.rel = 1e-4}));
}

TEST(DynamicPlant, BlockedWheelStaysStillAndTheBodyPivotsAboutIt) {
  // Left held, right driven: ω_L = 0 ⇒ v = ωL/2; the left contact point
  // p_L = (x − (L/2) sin h, y + (L/2) cos h) does not move, h grows (CCW).
  DynamicPlant plant = Plant({}, kMotor, kDt, {0.2, -0.1, 0.3});
  plant.SetDuty({80.0, 80.0});
  StepN(plant, 200);  // moving before the block: the onset projects u
  const double phi_l = plant.wheel_angle_rad().left;
  ASSERT_TRUE(plant.BlockWheel(0, true));
  auto contact = [&] {
    const Pose2& p = plant.pose();
    return std::array<double, 2>{p.x - 0.035 * std::sin(p.h), p.y + 0.035 * std::cos(p.h)};
  };
  const auto p0 = contact();
  double turned = 0.0;  // Σ wrap(Δh), the heading unwrapped
  for (int i = 0; i < 2000; ++i) {
    const double h_before = plant.pose().h;
    plant.Step();
    turned += WrapAngle(plant.pose().h - h_before);
    // RK4 on the pivot circle: the contact drifts by O(dt⁴), rounding dominates.
    ASSERT_TRUE(Near(contact()[0], p0[0], {.abs = 1e-9})) << "step " << i;
    ASSERT_TRUE(Near(contact()[1], p0[1], {.abs = 1e-9})) << "step " << i;
  }
  EXPECT_EQ(plant.wheel_angle_rad().left, phi_l);
  EXPECT_EQ(plant.wheel_rate_radps().left, 0.0);
  EXPECT_GT(turned, 0.1);  // CCW about the left wheel
  EXPECT_GT(plant.body_twist().w, 0.0);
  EXPECT_TRUE(Near(plant.body_twist().v, plant.body_twist().w * 0.035, {.abs = 1e-12}));
  // The stalled left motor draws V/R_a = 9.6/30 = 0.32 A.
  EXPECT_TRUE(Near(plant.currents_A().left, 0.32, {.abs = 1e-15}));
  // Freed: both wheels roll again.
  plant.BlockWheel(0, false);
  StepN(plant, 100);
  EXPECT_GT(plant.wheel_angle_rad().left, phi_l);
  EXPECT_FALSE(plant.BlockWheel(2, true));
}

TEST(DynamicPlant, PushAlongTheHeadingAcceleratesByFOverMe) {
  // At rest, duty 0 (the bridge shorts the motors: back-EMF braking), push
  // F = 0.1 N along h = 0.7: m_e v̇ = F − d v, v(dt) = (F/d)(1 − e^{−dt d/m_e})
  // ≈ F dt/m_e = 1.649e−4 m/s.
  const double h = 0.7;
  DynamicPlant plant = Plant({}, kMotor, kDt, {0.0, 0.0, h});
  ASSERT_TRUE(plant.SetPushForce({0.1 * std::cos(h), 0.1 * std::sin(h)}));
  plant.Step();
  const double expected = 0.1 / Dv() * (1.0 - std::exp(-kDt * Dv() / Me()));
  EXPECT_TRUE(Near(plant.body_twist().v, expected, {.rel = 1e-12}));
  EXPECT_TRUE(Near(plant.body_twist().v / kDt, 0.1 / Me(), {.rel = 1e-3}));  // O(dt/τ)
  // A lateral push does nothing: the wheels' constraint takes it.
  DynamicPlant side = Plant({}, kMotor, kDt, {0.0, 0.0, h});
  side.SetPushForce({-0.2 * std::sin(h), 0.2 * std::cos(h)});
  StepN(side, 1000);
  EXPECT_TRUE(Near(side.body_twist().v, 0.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(side.pose().x, 0.0, {.abs = 1e-15}));
  EXPECT_FALSE(side.SetPushForce({std::nan(""), 0.0}));
  EXPECT_EQ(side.bad_inputs(), 1);
}

TEST(DynamicPlant, UnequalRadiiCurveAStraightDrive) {
  // Right radius 2 % larger, equal duty: the steady state solves (file comment
  // of dynamic_plant.h, Q = 0 with τ_j = aV − b_e ω_j, ω_j = c_j·u):
  //   (d_v + b_e p) v + b_e (L/2) q ω = aV (1/R_L + 1/R_R)
  //   b_e (L/2) q v + (d_ω + b_e (L/2)² p) ω = aV (L/2)(1/R_R − 1/R_L)
  // with p = 1/R_L² + 1/R_R², q = 1/R_R² − 1/R_L². The solution has ω < 0:
  // the body damping d_v = 0.2 dwarfs the back-EMF's 2b_e/R² = 6.2e−3, so the
  // wheels act as torque sources far below no-load speed, and the larger
  // right wheel pushes with τ/R_R < τ/R_L: the robot curves clockwise.
  PlantSpec spec;
  spec.wheel_radius_scale = {1.0, 1.02};
  DynamicPlant plant = Plant(spec);
  plant.SetDuty({60.0, 60.0});
  StepN(plant, 60000);  // 60 s ≫ τ ≈ 3 s
  const double rl = 0.025, rr = 0.0255, h = 0.035, av = A() * 7.2;
  const double p = 1.0 / (rl * rl) + 1.0 / (rr * rr), q = 1.0 / (rr * rr) - 1.0 / (rl * rl);
  const double a11 = kRobot.linear_damping_Nspm + Be() * p, a12 = Be() * h * q;
  const double a22 = kRobot.angular_damping_Nms + Be() * h * h * p;
  const double b1 = av * (1.0 / rl + 1.0 / rr), b2 = av * h * (1.0 / rr - 1.0 / rl);
  const double det = a11 * a22 - a12 * a12;
  const double v = (b1 * a22 - a12 * b2) / det, w = (a11 * b2 - a12 * b1) / det;
  EXPECT_LT(w, 0.0);
  EXPECT_TRUE(Near(plant.body_twist().v, v, {.rel = 1e-7}));  // e^{−60/3} residue
  EXPECT_TRUE(Near(plant.body_twist().w, w, {.rel = 1e-6}));
  EXPECT_LT(plant.pose().h, -0.1);
  EXPECT_NE(plant.mass_coupling_kgm(), 0.0);
}

TEST(DynamicPlant, KidnapMovesThePoseOnly) {
  DynamicPlant plant = Plant();
  plant.SetDuty({60.0, 60.0});
  StepN(plant, 1000);
  const Twist2 before = plant.body_twist();
  const auto phi = plant.wheel_angle_rad();
  plant.SetPose({1.0, 0.5, kPi / 2});
  EXPECT_EQ(plant.pose().x, 1.0);
  EXPECT_EQ(plant.body_twist().v, before.v);
  EXPECT_EQ(plant.wheel_angle_rad().left, phi.left);
  plant.Step();
  // Heading π/2: the step goes along +y by ≈ v·dt (v changes by < 2e−4 in 1 ms).
  EXPECT_TRUE(Near(plant.pose().x, 1.0, {.abs = 1e-15}));
  EXPECT_TRUE(Near(plant.pose().y, 0.5 + before.v * kDt, {.abs = 1e-7}));
  EXPECT_TRUE(AngleNear(plant.pose().h, kPi / 2, {.abs = 1e-15}));
}

TEST(DynamicPlant, CurrentNeverExceedsTheLimitUnderRandomDuty) {
  // Seeded random duties in [−100, 100] % held 20 ms each, with a 0.3 A driver
  // (below the 0.4 A stall current), both for L_a = 0 and L_a = 0.05 H
  // (dt R_a/L_a = 0.6): |i| ≤ 0.3 A every step, and the limit does act.
  for (double la : {0.0, 0.05}) {
    MotorParams motor = kMotor;
    motor.current_limit_A = 0.3;
    motor.inductance_H = la;
    DynamicPlant plant = Plant({}, motor);
    std::mt19937_64 rng(12345);
    std::uniform_real_distribution<double> duty(-100.0, 100.0);
    for (int k = 0; k < 20000; ++k) {
      if (k % 20 == 0) plant.SetDuty({duty(rng), duty(rng)});
      plant.Step();
      ASSERT_LE(std::abs(plant.currents_A().left), 0.3) << "L_a " << la << " step " << k;
      ASSERT_LE(std::abs(plant.currents_A().right), 0.3) << "L_a " << la << " step " << k;
    }
    EXPECT_GT(plant.current_limited_steps(), 0) << "L_a " << la;
  }
}

TEST(DynamicPlant, InductiveCurrentRisesWithTheElectricalTimeConstant) {
  // Both wheels held (ω = 0), L_a = 0.05 H, 50 %: L_a di/dt = 6 − 30 i, so
  // i(t) = 0.2(1 − e^{−600 t}). dt = 1e−4 s: z = 0.06, RK4 error per step
  // ≈ z⁵/120 ≈ 6e−9 relative, so 1e−8 A at t = 5 ms.
  MotorParams motor = kMotor;
  motor.inductance_H = 0.05;
  DynamicPlant plant = Plant({}, motor, 1e-4);
  plant.BlockWheel(0, true);
  plant.BlockWheel(1, true);
  plant.SetDuty({50.0, 50.0});
  StepN(plant, 50);
  EXPECT_TRUE(Near(plant.currents_A().left, 0.2 * (1.0 - std::exp(-600.0 * 5e-3)), {.abs = 1e-8}));
  // Unheld at 1 kHz, it settles to the L_a = 0 value (i = (V − k_E N ω)/R_a).
  DynamicPlant free_plant = Plant({}, motor);
  free_plant.SetDuty({50.0, 50.0});
  StepN(free_plant, 60000);  // 60 s = 20 τ_mech
  const double w = free_plant.wheel_rate_radps().left;
  EXPECT_TRUE(Near(free_plant.currents_A().left, (6.0 - 2.0534e-3 * 3.71 * w) / 30.0,
                   {.abs = 1e-12}));  // lag τ_e k_E N ω̇/R_a, ω̇ ~ 1e−8 rad/s² by now
}

TEST(DynamicPlant, SlipIsSeededAndDoesNotTouchTheWheelAngles) {
  PlantSpec slip;
  slip.wheel_slip_sigma = 0.05;
  DynamicPlant a = Plant(slip), b = Plant(slip), clean = Plant();
  for (DynamicPlant* p : {&a, &b, &clean}) p->SetDuty({60.0, 60.0});
  for (int i = 0; i < 2000; ++i) {
    a.Step();
    b.Step();
    clean.Step();
  }
  // Same seed, same numbers; slip moves the pose but not the wheels.
  EXPECT_EQ(a.pose().x, b.pose().x);
  EXPECT_EQ(a.pose().h, b.pose().h);
  EXPECT_NE(a.pose().h, clean.pose().h);
  EXPECT_EQ(a.wheel_angle_rad().left, clean.wheel_angle_rad().left);
  // Travel errors σ per step, independent: |Δx| ~ σ·x/√N ≈ 0.05·0.5/45 ≈ 5e−4 m.
  EXPECT_TRUE(Near(a.pose().x, clean.pose().x, {.abs = 5e-3}));
}

TEST(DynamicPlant, RejectsBadValues) {
  EXPECT_THROW(Plant({}, kMotor, 0.0), std::invalid_argument);
  PlantSpec bad;
  bad.mass_scale = -1.0;
  EXPECT_THROW(Plant(bad), std::invalid_argument);
  bad = PlantSpec{};
  bad.wheel_radius_scale = {1.0, std::nan("")};
  EXPECT_THROW(Plant(bad), std::invalid_argument);
  bad = PlantSpec{};
  bad.wheel_slip_sigma = -0.1;
  EXPECT_THROW(Plant(bad), std::invalid_argument);
  MotorParams stiff = kMotor;
  stiff.inductance_H = 1e-3;  // dt R_a/L_a = 30: explicit RK4 would blow up
  EXPECT_THROW(Plant({}, stiff), std::invalid_argument);
  RobotParams robot;
  robot.mass_kg = 0.0;
  EXPECT_THROW(DynamicPlant({}, kDt, robot, kMotor, {}, 1), std::invalid_argument);
}

TEST(DynamicPlant, StepNeverAllocates) {
  PlantSpec spec;
  spec.wheel_slip_sigma = 0.01;
  spec.wheel_radius_scale = {1.01, 0.99};
  DynamicPlant plant = Plant(spec);
  int count = 0;
  {
    test::AllocationGuard guard;
    plant.SetDuty({70.0, 30.0});
    for (int i = 0; i < 5000; ++i) plant.Step();
    plant.BlockWheel(1, true);
    plant.SetPushForce({0.1, -0.05});
    for (int i = 0; i < 1000; ++i) plant.Step();
    plant.BlockWheel(1, false);
    plant.SetPose({0.5, 0.5, 1.0});
    for (int i = 0; i < 1000; ++i) plant.Step();
    count = guard.count();
  }
  EXPECT_EQ(count, 0);
  EXPECT_TRUE(IsFinite(plant.pose()));
}

}  // namespace
}  // namespace diffctl
