// Tests of core/mrac.h: docs/math.md §5 with §10 P3–P7, on a reduced plant
// simulated here (θ₁*v̇ + θ₂*v = F, θ₃*ω̇ + θ₄*ω = M, docs/math.md §5).
//
// Robot R0 of docs/math.md §10 (numbers used throughout):
//   m = 1.5 kg, I = 6e−3 kg·m², R = 0.03 m, L = 0.15 m, J_w = 0, d_v = d_ω = 0;
//   motors N = 20, k_M = k_E = 0.015 N·m/A, R_a = 15 Ω, η = 1, b_w = 0, so
//   b_e = ηN²k_M k_E/R_a = 400·2.25e−4/15 = 6e−3 N·m·s and
//   θ nominal = (1.5, 2·6e−3/0.03², 6e−3, 6e−3·0.15²/(2·0.03²)) = (1.5, 13.333, 0.006, 0.075)
//   (docs/math.md §10's reference values). Driver: I_max = V_s/R_a = 0.8 A,
//   k_i = 1/k_M = 66.67 A/(N·m), so |τ_w| saturates at 0.24 N·m (F_max = 16 N).
//   P8: T_c = 10 ms, a_m = 30 s⁻¹, K_v = 60 N·s/m, K_ω = 0.24 N·m·s;
//   A_v = 5 m/s², A_ω = 64 rad/s² (P1: ≥ 1.2·A_r = 4.8, ≥ 1.2·2A_r/L = 64).
//   ε from P6's rule ε_i = (K + θ_damp)/(τ_a E[φ_i²]), τ_a = 1 s, with E[φ²]
//   over docs/math.md §5's exciting reference v_r = 0.2 + 0.08 sin 0.6t,
//   ω_r = 0.9 sin 0.35t:
//     E[a_v²] = (0.08·0.6)²/2 = 1.152e−3      → ε₁ = 73.333/1.152e−3 = 63 657
//     E[v²]   = 0.2² + 0.08²/2 = 0.0432        → ε₂ = 73.333/0.0432   = 1 697.5
//     E[a_ω²] = (0.9·0.35)²/2 = 0.0496125      → ε₃ = 0.315/0.0496125 = 6.349
//     E[ω²]   = 0.9²/2 = 0.405                 → ε₄ = 0.315/0.405     = 0.7778
#include "core/mrac.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>

#include "core/actuation.h"
#include "core/params.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

struct R0 {
  RobotParams robot;
  MotorParams motor;
  LimitsParams limits;
  ControllerParams controller;
};

R0 MakeR0() {
  R0 r;
  r.robot.mass_kg = 1.5;
  r.robot.inertia_kgm2 = 6e-3;
  r.robot.wheel_radius_m = 0.03;
  r.robot.track_width_m = 0.15;
  r.robot.wheel_inertia_kgm2 = 0.0;
  r.robot.linear_damping_Nspm = 0.0;
  r.robot.angular_damping_Nms = 0.0;
  r.motor.gear_ratio = 20.0;
  r.motor.torque_constant_NmpA = 0.015;
  r.motor.back_emf_constant_Vspr = 0.015;
  r.motor.resistance_ohm = 15.0;
  r.motor.current_limit_A = 0.8;
  r.motor.current_constant_ApNm = 1.0 / 0.015;
  r.limits.accel_max_mps2 = 5.0;
  r.limits.angular_accel_max_radps2 = 64.0;
  r.controller.period_s = 0.01;
  r.controller.reference_bandwidth = 30.0;
  r.controller.kv = 60.0;
  r.controller.kw = 0.24;
  const double kv_damp = 60.0 + 2.0 * 6e-3 / (0.03 * 0.03);
  const double kw_damp = 0.24 + 6e-3 * 0.15 * 0.15 / (2.0 * 0.03 * 0.03);
  r.controller.epsilon = {kv_damp / (0.048 * 0.048 / 2.0), kv_damp / (0.04 + 0.0032),
                          kw_damp / (0.315 * 0.315 / 2.0), kw_damp / 0.405};
  return r;
}

MracParams R0Params(bool adaptive = true) {
  R0 r = MakeR0();
  r.controller.adaptive = adaptive;
  return MakeMracParams(r.robot, r.motor, r.limits, r.controller);
}

// docs/math.md §5 reference (the ghost's own): v_r, ω_r and their values one tick ahead.
double RefV(double t) { return 0.2 + 0.08 * std::sin(0.6 * t); }
double RefW(double t) { return 0.9 * std::sin(0.35 * t); }

// Exact solution of a·ẋ + b·x = u over dt with u held: updates x, returns
// the average of x over the interval.
double AdvanceFirstOrder(double a, double b, double u, double dt, double* x) {
  const double x0 = *x;
  if (b == 0.0) {
    *x = x0 + u / a * dt;
    return x0 + 0.5 * u / a * dt;
  }
  const double tau = a / b, xss = u / b, decay = std::exp(-dt / tau);
  *x = xss + (x0 - xss) * decay;
  return xss + (x0 - xss) * tau * (1.0 - decay) / dt;
}

// The reduced plant, integrated in 1 ms substeps (the 1 kHz plant of
// docs/math.md §10) between control ticks with zero-order-hold F, M; the measured
// speeds are the averages over the tick.
struct Plant {
  MracTheta star;
  double v = 0.0, w = 0.0;
  Twist2 Advance(double F, double M, double T, int substeps) {
    const double dt = T / substeps;
    double sum_v = 0.0, sum_w = 0.0;
    for (int i = 0; i < substeps; ++i) {
      sum_v += AdvanceFirstOrder(star[0], star[1], F, dt, &v);
      sum_w += AdvanceFirstOrder(star[2], star[3], M, dt, &w);
    }
    return {sum_v / substeps, sum_w / substeps};
  }
};

// The forces the motors really give: duties back through the map.
ForceMoment Applied(const MracParams& p, const MracOutput& out) {
  const double g = DutyPerWheelTorque(p.motor);
  return ForceMomentFromWheelTorques({out.duty_pct.left / g, out.duty_pct.right / g}, p.geometry);
}

struct RunResult {
  double converge_time_s = 0.0;  // after this, every θ̂_i stayed within 10 % of θ_i*
  double rms_ev = 0.0;           // over [t_rms, t_end)
  double rms_ew = 0.0;
  MracTheta theta_end{};
  int saturated_ticks = 0;
};

// 10 ms ticks, start at the reference's speed (Reset), θ̂(0) = nominal.
RunResult RunLoop(const MracParams& p, const MracTheta& star, double t_end, double t_rms) {
  const double T = p.period_s;
  MracState s = MakeMracState(p, RefV(0.0), RefW(0.0));
  Plant plant{star, RefV(0.0), RefW(0.0)};
  Twist2 measured{plant.v, plant.w};
  RunResult r;
  double sum_ev = 0.0, sum_ew = 0.0;
  int n_rms = 0;
  const int ticks = static_cast<int>(std::lround(t_end / T));
  for (int k = 0; k < ticks; ++k) {
    const double t = k * T;
    MracInput in;
    in.v_c = RefV(t);
    in.w_c = RefW(t);
    in.a_ref = (RefV(t + T) - RefV(t)) / T;  // P3: one tick ahead
    in.alpha_ref = (RefW(t + T) - RefW(t)) / T;
    in.v_enc = measured.v;
    in.w_enc = measured.w;
    const MracOutput out = MracStep(p, &s, in);
    EXPECT_EQ(out.status, MracStatus::kOk);
    r.saturated_ticks += out.saturated ? 1 : 0;
    if (t >= t_rms) {
      sum_ev += out.e_v * out.e_v;
      sum_ew += out.e_w * out.e_w;
      ++n_rms;
    }
    bool within = true;
    for (int i = 0; i < 4; ++i) within &= std::abs(s.theta_hat[i] - star[i]) <= 0.1 * star[i];
    if (!within) r.converge_time_s = t + T;
    const ForceMoment fm = Applied(p, out);
    measured = plant.Advance(fm.force_N, fm.moment_Nm, T, 10);
  }
  r.rms_ev = std::sqrt(sum_ev / n_rms);
  r.rms_ew = std::sqrt(sum_ew / n_rms);
  r.theta_end = s.theta_hat;
  return r;
}

TEST(MracTest, NominalThetaOfR0AndDefaults) {
  R0 r = MakeR0();
  // R0: (1.5, 13.333, 0.006, 0.075), derived in the header comment. Arithmetic: 1e−12 rel.
  const MracTheta th = MracThetaFromModel(r.robot, r.motor);
  EXPECT_TRUE(Near(th[0], 1.5, {.rel = 1e-12}));
  EXPECT_TRUE(Near(th[1], 40.0 / 3.0, {.rel = 1e-12}));
  EXPECT_TRUE(Near(th[2], 6e-3, {.rel = 1e-12}));
  EXPECT_TRUE(Near(th[3], 0.075, {.rel = 1e-12}));
  // Defaults (docs/math.md §4): b_e = 3.71²·2.0534e−3²/30 = 1.9345e−6 N·m·s;
  // θ₁ = 0.6 + 2·2e−6/0.025² = 0.6064; θ₂ = 0.2 + 2·b_e/0.025² = 0.206190;
  // θ₃ = 6e−4 + 2e−6·0.07²/(2·0.025²) = 6.0784e−4; θ₄ = 2e−4 + b_e·0.07²/(2·0.025²) = 2.07583e−4.
  const double b_e = 3.71 * 3.71 * 2.0534e-3 * 2.0534e-3 / 30.0;
  const MracTheta d = MracThetaFromModel(RobotParams{}, MotorParams{});
  EXPECT_TRUE(Near(b_e, 1.93e-6, {.abs = 0.005e-6}));  // docs/math.md's 3 digits
  EXPECT_TRUE(Near(d[0], 0.6064, {.rel = 1e-12}));
  EXPECT_TRUE(Near(d[1], 0.2 + 2.0 * b_e / 6.25e-4, {.rel = 1e-12}));
  EXPECT_TRUE(Near(d[2], 6e-4 + 2e-6 * 0.0049 / 1.25e-3, {.rel = 1e-12}));
  EXPECT_TRUE(Near(d[3], 2e-4 + b_e * 0.0049 / 1.25e-3, {.rel = 1e-12}));
}

TEST(MracTest, ParamsBoundsAndValidation) {
  R0 r = MakeR0();
  MracParams p = MakeMracParams(r.robot, r.motor, r.limits, r.controller);
  // Default box: [0.25, 4]× for θ₁, θ₃; [0, 4]× for θ₂, θ₄ (docs/math.md §5).
  EXPECT_TRUE(Near(p.theta_min[0], 0.375, {.rel = 1e-15}));
  EXPECT_TRUE(Near(p.theta_max[0], 6.0, {.rel = 1e-15}));
  EXPECT_EQ(p.theta_min[1], 0.0);
  EXPECT_TRUE(Near(p.theta_max[1], 160.0 / 3.0, {.rel = 1e-15}));
  EXPECT_TRUE(Near(p.theta_min[2], 1.5e-3, {.rel = 1e-15}));
  EXPECT_EQ(p.theta_min[3], 0.0);
  EXPECT_TRUE(Near(p.theta_max[3], 0.3, {.rel = 1e-15}));
  EXPECT_TRUE(Near(p.accel_max_mps2, 5.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(p.normalisation_time_s, 0.2, {.abs = 0.0}));
  // Explicit box is taken as given.
  r.controller.theta_min = MracTheta{1.0, 10.0, 5e-3, 0.05};
  r.controller.theta_max = MracTheta{2.0, 20.0, 7e-3, 0.1};
  p = MakeMracParams(r.robot, r.motor, r.limits, r.controller);
  EXPECT_TRUE(Near(p.theta_min[1], 10.0, {.abs = 0.0}));
  EXPECT_TRUE(Near(p.theta_max[2], 7e-3, {.abs = 0.0}));
  // A box that excludes the nominal θ, or a bad period, is rejected at configuration.
  r.controller.theta_max = MracTheta{1.4, 20.0, 7e-3, 0.1};
  EXPECT_THROW(MakeMracParams(r.robot, r.motor, r.limits, r.controller), std::invalid_argument);
  r = MakeR0();
  r.controller.period_s = 0.0;
  EXPECT_THROW(MakeMracParams(r.robot, r.motor, r.limits, r.controller), std::invalid_argument);
}

// docs/math.md §5 verification, in R0 (§10) form: every θ̂ within 10 % of θ* by 15 s
// for (m, I) ∈ {0.5, 1.5}² × nominal, and adaptation off ≥ 5× the error RMS.
TEST(MracTest, ConvergesOnExcitingReferenceAndBeatsFixedGains) {
  const MracParams on = R0Params(true);
  const MracParams off = R0Params(false);
  for (double fm : {0.5, 1.5}) {
    for (double fi : {0.5, 1.5}) {
      // True plant: inertias scaled, dampings (motor back-EMF) unchanged.
      const MracTheta star{fm * 1.5, 40.0 / 3.0, fi * 6e-3, 0.075};
      // 30 s runs; RMS over [15 s, 30 s), after the 15 s convergence deadline.
      const RunResult a = RunLoop(on, star, 30.0, 15.0);
      const RunResult b = RunLoop(off, star, 30.0, 15.0);
      std::printf(
          "m×%.1f I×%.1f: converged (all θ̂ within 10%%) at %.2f s; θ̂(30 s)/θ* = (%.4f %.4f "
          "%.4f %.4f); e_v rms on %.3g off %.3g m/s (×%.0f); e_ω rms on %.3g off %.3g rad/s "
          "(×%.0f)\n",
          fm, fi, a.converge_time_s, a.theta_end[0] / star[0], a.theta_end[1] / star[1],
          a.theta_end[2] / star[2], a.theta_end[3] / star[3], a.rms_ev, b.rms_ev,
          b.rms_ev / a.rms_ev, a.rms_ew, b.rms_ew, b.rms_ew / a.rms_ew);
      EXPECT_LE(a.converge_time_s, 15.0) << "m×" << fm << " I×" << fi;
      EXPECT_EQ(a.saturated_ticks, 0);  // no tick frozen by saturation: the test is of the law
      EXPECT_GE(b.rms_ev, 5.0 * a.rms_ev) << "m×" << fm << " I×" << fi;
      EXPECT_GE(b.rms_ew, 5.0 * a.rms_ew) << "m×" << fm << " I×" << fi;
      // Without adaptation θ̂ stays at nominal exactly (assigned, never computed).
      for (int i = 0; i < 4; ++i) EXPECT_EQ(b.theta_end[i], off.theta_nominal[i]);
    }
  }
}

// Lyapunov W (docs/math.md §5) along a fine-step version of the loop. docs/math.md §5
// proves Ẇ = −(K_v+θ₂*)e_v² − (K_ω+θ₄*)e_ω² ≤ 0 when: the plant is exactly
// θ₁*v̇ + θ₂*v = F (constant θ*, no disturbance, noise or quantisation), F and M
// are applied as commanded (no duty clamp), e is measured without delay, the
// regressors are the ghost's signals, the update is the plain gradient (no
// normalisation, n = 1) and the projection is inactive (or a box containing θ*).
// Here: T = 1e−4 s (the discrete P4/P5 terms differ from the continuous law by
// O(T)), τ_n = 0, a box of [0.01, 100]× nominal that θ̂ never reaches, no clamp.
struct LyapunovRun {
  double W0 = 0.0, W_end = 0.0;
  double max_rise = -INFINITY;  // largest one-step increase of W
  double sum_rise = 0.0;        // Σ max(ΔW, 0)
  double dissipated = 0.0;      // Σ T[(K_v+θ₂*)e_v² + (K_ω+θ₄*)e_ω²]
};

LyapunovRun RunLyapunov(double T) {
  MracParams p = R0Params(true);
  p.period_s = T;
  p.normalisation_time_s = 0.0;
  // W is the Lyapunov function of docs/math.md §5's law: the plain gradient on e
  // and φ. The adaptation filter τ_f (a noise measure of the discrete loop)
  // is off here; its own test is AdaptationFilterRemovesTheQuantisationBias.
  p.adaptation_filter_s = 0.0;
  for (int i = 0; i < 4; ++i) {
    p.theta_min[i] = 0.01 * p.theta_nominal[i];
    p.theta_max[i] = 100.0 * p.theta_nominal[i];
  }
  const MracTheta star{1.5 * 1.5, 40.0 / 3.0, 0.5 * 6e-3, 0.075};
  MracState s = MakeMracState(p, RefV(0.0), RefW(0.0));
  Plant plant{star, RefV(0.0), RefW(0.0)};
  Twist2 measured{plant.v, plant.w};
  LyapunovRun r;
  // e = v − v_m at the tick (the plant's state is known exactly here).
  double W = MracLyapunov(p, star, s.theta_hat, plant.v - s.v_m, plant.w - s.w_m);
  r.W0 = W;
  const int ticks = static_cast<int>(std::lround(5.0 / T));  // 5 s
  for (int k = 0; k < ticks; ++k) {
    const double t = k * T;
    MracInput in{.v_c = RefV(t),
                 .w_c = RefW(t),
                 .a_ref = (RefV(t + T) - RefV(t)) / T,
                 .alpha_ref = (RefW(t + T) - RefW(t)) / T,
                 .v_enc = measured.v,
                 .w_enc = measured.w};
    const double ev = plant.v - s.v_m, ew = plant.w - s.w_m;
    const MracOutput out = MracStep(p, &s, in);
    EXPECT_EQ(out.status, MracStatus::kOk);
    EXPECT_FALSE(out.saturated);
    EXPECT_TRUE(out.adapted);
    for (int i = 0; i < 4; ++i) {
      EXPECT_GT(s.theta_hat[i], p.theta_min[i]);  // projection never active
      EXPECT_LT(s.theta_hat[i], p.theta_max[i]);
    }
    measured = plant.Advance(out.force_N, out.moment_Nm, T, 1);  // exact ZOH solution
    const double W_next = MracLyapunov(p, star, s.theta_hat, plant.v - s.v_m, plant.w - s.w_m);
    r.max_rise = std::max(r.max_rise, W_next - W);
    r.sum_rise += std::max(W_next - W, 0.0);
    r.dissipated += T * ((p.kv + star[1]) * ev * ev + (p.kw + star[3]) * ew * ew);
    W = W_next;
  }
  r.W_end = W;
  return r;
}

// Lyapunov W (docs/math.md §5) along fine-step versions of the loop. docs/math.md §5
// proves Ẇ = −(K_v+θ₂*)e_v² − (K_ω+θ₄*)e_ω² ≤ 0 when: the plant is exactly
// θ₁*v̇ + θ₂*v = F (constant θ*, no disturbance, noise or quantisation), F and M
// are applied as commanded (no duty clamp), e is measured without delay, the
// regressors are the ghost's signals, the update is the plain gradient (no
// normalisation, n = 1), adaptation runs every instant and the projection is
// inactive (or a box containing θ*). Here: τ_n = 0, a box of [0.01, 100]×
// nominal that θ̂ never reaches, no clamp, (m, I) = (1.5, 0.5)× nominal, 5 s.
// The sampled loop (ZOH, P4 average, P5 midpoint) differs from the continuous
// law by a local error O(T²) per tick, so a one-step rise of W of O(T²) is the
// discretisation, not the law: we check that the rises are tiny against the
// decrease, shrink like T² when T halves, and that W falls by ∫(K+θ₂*)e² dt.
TEST(MracTest, LyapunovNonIncreasingInFineStepLimit) {
  const LyapunovRun a = RunLyapunov(1e-4);
  const LyapunovRun b = RunLyapunov(5e-5);
  for (const LyapunovRun* r : {&a, &b}) {
    std::printf(
        "W: %.6g -> %.6g over 5 s; largest one-step rise %.3g, total rises %.3g; "
        "integral (K+theta2*)e^2 dt = %.6g\n",
        r->W0, r->W_end, r->max_rise, r->sum_rise, r->dissipated);
    // W falls by what Ẇ predicts, to O(T): 1 %.
    EXPECT_TRUE(Near(r->W0 - r->W_end, r->dissipated, {.rel = 0.01}));
    EXPECT_LT(r->W_end, 0.2 * r->W0);
    // All the rises together are < 1e−4 of the decrease at T = 1e−4 s.
    EXPECT_LE(r->sum_rise, 1e-4 * (r->W0 - r->W_end));
  }
  // Halving T divides the largest rise by ≈ 4 (O(T²)); 3 allows for where the
  // worst tick falls. So in the continuous limit W never rises.
  EXPECT_LE(b.max_rise, a.max_rise / 3.0);
}

MracInput MovingInput() {
  // A moving reference and an error, so that an unfrozen step changes θ̂.
  return {.v_c = 0.25, .w_c = 0.5, .a_ref = 0.3, .alpha_ref = 0.2, .v_enc = 0.19, .w_enc = 0.45};
}

TEST(MracTest, AdaptationFrozenOnHaltStationaryAndSaturation) {
  const MracParams p = R0Params(true);
  const MracState s0 = MakeMracState(p, 0.2, 0.4);
  // Control: an ordinary step adapts.
  {
    MracState s = s0;
    const MracOutput out = MracStep(p, &s, MovingInput());
    EXPECT_TRUE(out.adapted);
    EXPECT_NE(s.theta_hat[0], s0.theta_hat[0]);
    EXPECT_NE(s.theta_hat[3], s0.theta_hat[3]);
  }
  // Each freezing condition: θ̂ unchanged exactly (not recomputed), ghost still advances.
  for (int which = 0; which < 4; ++which) {
    MracState s = s0;
    MracInput in = MovingInput();
    if (which == 0) in.halted = true;
    if (which == 1) in.reference_stationary = true;
    if (which == 2) in.last_cycle_saturated = true;
    // Saturated this cycle: v_enc = 10 m/s against a ghost at 0.2 m/s gives
    // e_v = 9.8 m/s, K_v e_v = 588 N, so |F| ≈ 580 N ≫ F_max = 16 N (R0).
    if (which == 3) in.v_enc = 10.0;
    const MracOutput out = MracStep(p, &s, in);
    EXPECT_EQ(out.status, MracStatus::kOk);
    EXPECT_FALSE(out.adapted) << which;
    for (int i = 0; i < 4; ++i) EXPECT_EQ(s.theta_hat[i], s0.theta_hat[i]) << which;
    EXPECT_NE(s.v_m, s0.v_m);
    if (which == 3) {
      EXPECT_TRUE(out.saturated);
      // The cycle after a saturated one is frozen too (its error reflects the clamp).
      const MracState before = s;
      const MracOutput next = MracStep(p, &s, MovingInput());
      EXPECT_FALSE(next.saturated);
      EXPECT_FALSE(next.adapted);
      for (int i = 0; i < 4; ++i) EXPECT_EQ(s.theta_hat[i], before.theta_hat[i]);
    }
  }
  // adaptive = false: nominal, always.
  const MracParams fixed = R0Params(false);
  MracState s = MakeMracState(fixed, 0.2, 0.4);
  for (int k = 0; k < 10; ++k) MracStep(fixed, &s, MovingInput());
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.theta_hat[i], fixed.theta_nominal[i]);
}

TEST(MracTest, ProjectionKeepsThetaInBox) {
  MracParams p = R0Params(true);
  p.epsilon = {1e7, 1e7, 1e5, 1e5};  // absurd gains: every step would leave the box
  p.normalisation_time_s = 0.0;
  p.adaptation_filter_s = 0.0;  // raw i.i.d. errors, so that both bounds are reached
  MracState s = MakeMracState(p, 0.0, 0.0);
  std::mt19937_64 rng(0x3ac'0001);
  std::uniform_real_distribution<double> speed(-0.5, 0.5), turn(-3.0, 3.0), err(-0.05, 0.05);
  std::array<bool, 4> hit_lo{}, hit_hi{};
  for (int k = 0; k < 2000; ++k) {
    MracInput in{.v_c = speed(rng), .w_c = turn(rng), .a_ref = 0.0, .alpha_ref = 0.0};
    in.v_enc = s.v_m + err(rng);
    in.w_enc = s.w_m + 10 * err(rng);
    MracStep(p, &s, in);
    for (int i = 0; i < 4; ++i) {
      ASSERT_GE(s.theta_hat[i], p.theta_min[i]);
      ASSERT_LE(s.theta_hat[i], p.theta_max[i]);
      hit_lo[i] |= s.theta_hat[i] == p.theta_min[i];
      hit_hi[i] |= s.theta_hat[i] == p.theta_max[i];
    }
  }
  // The bounds were really exercised, both sides, every component.
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(hit_lo[i]) << i;
    EXPECT_TRUE(hit_hi[i]) << i;
  }
}

TEST(MracTest, NonFiniteInputGivesZeroOutputAndKeepsState) {
  const MracParams p = R0Params(true);
  MracState s = MakeMracState(p, 0.2, 0.4);
  MracStep(p, &s, MovingInput());  // some history
  const MracState before = s;
  const double bads[] = {std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity()};
  for (double bad : bads) {
    for (int field = 0; field < 6; ++field) {
      MracInput in = MovingInput();
      double* f[] = {&in.v_c, &in.w_c, &in.a_ref, &in.alpha_ref, &in.v_enc, &in.w_enc};
      *f[field] = bad;
      const MracOutput out = MracStep(p, &s, in);
      EXPECT_EQ(out.status, MracStatus::kNonFiniteInput) << field;
      EXPECT_EQ(out.force_N, 0.0);
      EXPECT_EQ(out.moment_Nm, 0.0);
      EXPECT_EQ(out.duty_pct.left, 0.0);
      EXPECT_EQ(out.duty_pct.right, 0.0);
      EXPECT_FALSE(out.adapted);
      EXPECT_EQ(s.v_m, before.v_m);
      EXPECT_EQ(s.w_m, before.w_m);
      EXPECT_EQ(s.v_m_prev, before.v_m_prev);
      EXPECT_EQ(s.w_m_prev, before.w_m_prev);
      EXPECT_EQ(s.saturated_prev, before.saturated_prev);
      for (int i = 0; i < 4; ++i) EXPECT_EQ(s.theta_hat[i], before.theta_hat[i]);
    }
  }
  // And the next good step is the same as if the bad ones never happened.
  MracState clean = before;
  const MracOutput a = MracStep(p, &s, MovingInput());
  const MracOutput b = MracStep(p, &clean, MovingInput());
  EXPECT_EQ(a.force_N, b.force_N);
  EXPECT_EQ(s.theta_hat[0], clean.theta_hat[0]);
}

TEST(MracTest, ResetStartsAtKnownSpeedAndKeepsTheta) {
  const MracParams p = R0Params(true);
  MracState s = MakeMracState(p, 0.0, 0.0);
  for (int k = 0; k < 20; ++k) MracStep(p, &s, MovingInput());
  const MracTheta learned = s.theta_hat;
  ResetMrac(p, &s, 0.3, -0.2);
  EXPECT_EQ(s.v_m, 0.3);
  EXPECT_EQ(s.v_m_prev, 0.3);
  EXPECT_EQ(s.w_m, -0.2);
  EXPECT_EQ(s.w_m_prev, -0.2);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(s.theta_hat[i], learned[i]);
  // At the commanded speed with v_enc = v_m, no error and a_v = ā_r = 0:
  // F = θ̂₂·v_m exactly, M = θ̂₄·ω_m.
  const MracOutput out = MracStep(
      p, &s,
      {.v_c = 0.3, .w_c = -0.2, .a_ref = 0.0, .alpha_ref = 0.0, .v_enc = 0.3, .w_enc = -0.2});
  EXPECT_TRUE(Near(out.force_N, learned[1] * 0.3, {.rel = 1e-15}));
  EXPECT_TRUE(Near(out.moment_Nm, learned[3] * -0.2, {.rel = 1e-15}));
}

TEST(MracTest, StepDoesNotAllocate) {
  const MracParams p = R0Params(true);
  MracState s = MakeMracState(p, 0.2, 0.0);
  double sink = 0.0;
  int count = 0;
  {
    test::AllocationGuard guard;
    for (int k = 0; k < 200; ++k) {
      MracInput in = MovingInput();
      in.halted = (k % 7) == 0;
      in.v_enc = (k % 13) == 0 ? std::numeric_limits<double>::quiet_NaN() : 0.2 + 1e-3 * k;
      sink += MracStep(p, &s, in).force_N;
    }
    count = guard.count_this_thread();
  }
  EXPECT_EQ(count, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace diffctl
