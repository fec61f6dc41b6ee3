// Tests of core/gain_design.h: the bandwidth schedule (docs/tuning.md), the
// automatic bandwidth of docs/math.md §10 P9 for the chapter's robot and for R0,
// each bound binding in its turn, and the predicted step against its closed
// form.
#include "core/gain_design.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include "core/control_cycle.h"
#include "tests/core/alloc_guard.h"
#include "tests/core/test_util.h"

namespace diffctl {
namespace {

using test::Near;

// Robot R0 of docs/math.md §10 (profiles/r0.yaml).
Params R0() {
  Params p;
  p.robot.mass_kg = 1.5;
  p.robot.inertia_kgm2 = 0.006;
  p.robot.wheel_radius_m = 0.03;
  p.robot.track_width_m = 0.15;
  p.robot.wheel_inertia_kgm2 = 0.0;
  p.robot.linear_damping_Nspm = 0.0;
  p.robot.angular_damping_Nms = 0.0;
  p.motor.gear_ratio = 20;
  p.motor.torque_constant_NmpA = 0.015;
  p.motor.back_emf_constant_Vspr = 0.015;
  p.motor.resistance_ohm = 15;
  p.motor.current_limit_A = 0.8;
  p.motor.current_constant_ApNm = 66.667;
  p.limits = {.v_max_mps = 1.0,
              .w_max_radps = 7.2,
              .wheel_speed_max_radps = 50,
              .accel_max_mps2 = 4.8,
              .angular_accel_max_radps2 = 64};
  p.controller.period_s = 0.01;
  p.controller.reference_bandwidth = 30;
  p.planner.speed_mps = 0.5;
  return p;
}

const BandwidthBound& Bound(const GainDesign& d, const std::string& name) {
  for (const BandwidthBound& b : d.bounds) {
    if (b.name == name) return b;
  }
  ADD_FAILURE() << "no bound " << name;
  return d.bounds.front();
}

TEST(GainDesignTest, ScheduleKeepsTheLateralPolesAtEverySpeed) {
  GainSchedule s;
  s.omega_n = 6.0;
  s.zeta = 0.8;
  s.kx = 2.0;
  s.v_min_mps = 0.05;
  for (double v : {0.05, 0.1, 0.3, 0.5, 2.0, -0.3}) {
    const TrackingGains g = GainsAt(s, v);
    // s² + K_h s + K_y v² = s² + 2ζω_n s + ω_n² (docs/math.md §2 linearisation).
    EXPECT_TRUE(Near(g.ky * v * v, 36.0, {.rel = 1e-15})) << v;
    EXPECT_EQ(g.kh, 2.0 * 0.8 * 6.0);
    EXPECT_EQ(g.kx, 2.0);
  }
  // Reversing: the same gains as forward.
  EXPECT_EQ(GainsAt(s, -0.3).ky, GainsAt(s, 0.3).ky);
  // Below v_min the floor: K_y = ω_n²/v_min², finite at standstill and for NaN.
  EXPECT_EQ(GainsAt(s, 0.0).ky, 36.0 / (0.05 * 0.05));
  EXPECT_EQ(GainsAt(s, 0.01).ky, 36.0 / (0.05 * 0.05));
  EXPECT_EQ(GainsAt(s, std::numeric_limits<double>::quiet_NaN()).ky, 36.0 / (0.05 * 0.05));
  // Kanayama form: ω_c = ω_r + v_r(K_y y_e + K_θ sin h_e), so K_θ|v_r| = 2ζω_n.
  s.law = TrackingLawForm::kKanayama;
  EXPECT_TRUE(Near(GainsAt(s, 0.3).kh * 0.3, 2.0 * 0.8 * 6.0, {.rel = 1e-15}));
  // Manual: as given, whatever the speed.
  s.mode = GainMode::kManual;
  s.manual = {0.1, 90.0, 2.4};
  for (double v : {0.0, 0.2, -1.0}) {
    const TrackingGains g = GainsAt(s, v);
    EXPECT_EQ(g.kx, 0.1);
    EXPECT_EQ(g.ky, 90.0);
    EXPECT_EQ(g.kh, 2.4);
  }
}

TEST(GainDesignTest, AutoForR0FollowsMath10P9) {
  // Dynamic plant: ω_n = a_m/5 = 6, ζ = 1, K_x = ω_n/3 = 2; K_y = 144 at 0.5 m/s.
  const GainDesign dyn = DesignGains(R0(), {.ideal_actuation = false, .noisy_pose = true});
  EXPECT_EQ(dyn.binding, "inner loop");
  EXPECT_DOUBLE_EQ(dyn.schedule.omega_n, 6.0);
  EXPECT_EQ(dyn.schedule.zeta, 1.0);
  EXPECT_DOUBLE_EQ(dyn.schedule.kx, 2.0);
  EXPECT_TRUE(Near(dyn.gains_at_design_speed.ky, 144.0, {.rel = 1e-14}));
  EXPECT_DOUBLE_EQ(dyn.gains_at_design_speed.kh, 12.0);
  // v_min = max(0.05, planner.speed/2) = 0.25 m/s: below it K_y stays at 576.
  EXPECT_TRUE(dyn.auto_v_min);
  EXPECT_EQ(dyn.schedule.v_min_mps, 0.25);
  EXPECT_EQ(GainsAt(dyn.schedule, 0.1).ky, GainsAt(dyn.schedule, 0.25).ky);
  // The motor model: τ_stall = N k_M I_max = 20·0.015·0.8 = 0.24 N·m (V_s/R_a =
  // 0.8 A too); F = 2τ/R = 16 N → 10.67 m/s² on 1.5 kg; M = Lτ/R = 1.2 N·m →
  // 200 rad/s² on 0.006 kg·m²; no-load 12/(0.015·20) = 40 rad/s → 16 rad/s.
  EXPECT_TRUE(Near(dyn.capability.stall_torque_Nm, 0.24, {.rel = 1e-14}));
  EXPECT_TRUE(Near(dyn.capability.accel_motor_mps2, 16.0 / 1.5, {.rel = 1e-14}));
  EXPECT_TRUE(Near(dyn.capability.angular_accel_motor_radps2, 200.0, {.rel = 1e-14}));
  EXPECT_TRUE(Near(dyn.capability.turn_rate_motor_radps, 16.0, {.rel = 1e-14}));
  EXPECT_EQ(dyn.capability.turn_rate_avail_radps, 7.2);
  EXPECT_EQ(dyn.capability.angular_accel_avail_radps2, 64.0);
  // The other bounds, by hand: 0.12/0.01 = 12; 7.2/(2·0.3) = 12; √(64/0.3);
  // pose noise: 0.01ω² + 0.04ω = 0.72 → ω = (−0.04 + √(0.0016 + 0.0288))/0.02.
  EXPECT_DOUBLE_EQ(Bound(dyn, "control period").omega_n, 12.0);
  EXPECT_DOUBLE_EQ(Bound(dyn, "turn rate").omega_n, 12.0);
  EXPECT_DOUBLE_EQ(Bound(dyn, "angular acceleration").omega_n, std::sqrt(64.0 / 0.3));
  EXPECT_TRUE(Near(Bound(dyn, "pose noise").omega_n, (-0.04 + std::sqrt(0.0304)) / 0.02,
                   {.rel = 1e-12}));

  // Ideal plant, true pose: no inner loop, no noise; the control period binds
  // (the turn rate gives the same 12): ω_n = 12, K_x = 0.6/T_c = 60.
  const GainDesign ideal = DesignGains(R0(), {.ideal_actuation = true, .noisy_pose = false});
  EXPECT_EQ(ideal.binding, "control period");
  EXPECT_DOUBLE_EQ(ideal.schedule.omega_n, 12.0);
  EXPECT_DOUBLE_EQ(ideal.schedule.kx, 60.0);
  EXPECT_EQ(ideal.bounds.size(), 2u);  // control period and turn rate only
}

TEST(GainDesignTest, AutoForTheChaptersRobotIsTheChaptersTuning) {
  // rac (the defaults): a_m = 6 → ω_n = 1.2 rad/s, i.e. K_y = 36 at 0.2 m/s and
  // K_h = 2.4, docs/math.md §2's critical default; K_x = 0.4.
  Params p;
  p.planner.speed_mps = 0.2;
  const GainDesign d = DesignGains(p, {});
  EXPECT_EQ(d.binding, "inner loop");
  EXPECT_DOUBLE_EQ(d.schedule.omega_n, 1.2);
  EXPECT_TRUE(Near(d.gains_at_design_speed.ky, 36.0, {.rel = 1e-14}));
  EXPECT_DOUBLE_EQ(d.gains_at_design_speed.kh, 2.4);
  EXPECT_DOUBLE_EQ(d.schedule.kx, 0.4);
  EXPECT_EQ(d.schedule.v_min_mps, 0.1);
  p.planner.speed_mps = 0.06;  // the 5 cm/s floor
  EXPECT_EQ(DesignGains(p, {}).schedule.v_min_mps, 0.05);
  // docs/math.md §4: the chapter's motors give 0.244 N → 0.41 m/s² on 0.6 kg (with
  // the wheels' inertia in m_e a little less); limits.accel_max = 0.3 is within.
  EXPECT_NEAR(d.capability.accel_motor_mps2, 0.244 / 0.6, 0.01);
}

TEST(GainDesignTest, EachBoundBindsInItsTurnAndConfiguredValuesWin) {
  Params p = R0();
  // A slow control period: 0.12/0.05 = 2.4 < 6.
  p.controller.period_s = 0.05;
  EXPECT_EQ(DesignGains(p, {}).binding, "control period");
  // A lazy turn rate: 1.2/(2·0.3) = 2.
  p = R0();
  p.limits.w_max_radps = 1.2;
  EXPECT_EQ(DesignGains(p, {}).binding, "turn rate");
  // Weak angular acceleration: √(3/0.3) = 3.16.
  p = R0();
  p.limits.angular_accel_max_radps2 = 3.0;
  EXPECT_EQ(DesignGains(p, {}).binding, "angular acceleration");
  // A noisy camera: σ = 5 cm.
  p = R0();
  p.ekf.vision_sigma_xy_m = 0.05;
  const GainDesign noisy = DesignGains(p, {});
  EXPECT_EQ(noisy.binding, "pose noise");
  EXPECT_LT(noisy.schedule.omega_n, 6.0);
  // The same robot given the true pose: the inner loop binds again.
  EXPECT_EQ(DesignGains(p, {.ideal_actuation = false, .noisy_pose = false}).binding, "inner loop");
  // Configured ω_n, ζ, K_x are used as given.
  p = R0();
  p.controller.bandwidth = 3.0;
  p.controller.damping = 0.7;
  p.controller.longitudinal_bandwidth = 1.5;
  const GainDesign fixed = DesignGains(p, {});
  EXPECT_FALSE(fixed.auto_bandwidth);
  EXPECT_EQ(fixed.schedule.omega_n, 3.0);
  EXPECT_EQ(fixed.schedule.zeta, 0.7);
  EXPECT_EQ(fixed.schedule.kx, 1.5);
  // Limits beyond the motors are reported.
  p = R0();
  p.limits.accel_max_mps2 = 20.0;
  const GainDesign over = DesignGains(p, {});
  ASSERT_FALSE(over.notes.empty());
  EXPECT_NE(over.notes.front().find("limits.accel_max = 20"), std::string::npos);
  EXPECT_TRUE(DesignGains(R0(), {}).notes.empty());
}

TEST(GainDesignTest, PredictedStepMatchesTheClosedForm) {
  // Critical damping (docs/math.md §2): y = [y₀ + (v h₀ + σ y₀) t] e^{−σt}, σ = ω_n,
  // peak |ω_c − ω_r| at t = 0: K_y v y₀ + K_h h₀ (here y₀ = 2 cm, h₀ = 0).
  Params p = R0();
  p.controller.bandwidth = 4.0;
  const GainDesign d = DesignGains(p, {.ideal_actuation = true, .noisy_pose = false});
  const StepPrediction s = PredictStep(p, d, 0.3, 0.02, 0.0, 5.0);
  // Settles when y = 5 mm: (1 + 4t)e^{−4t} = 0.25 → t = 0.6734 s (by Newton).
  double t = 0.5;
  for (int i = 0; i < 50; ++i) {
    const double f = (1 + 4 * t) * std::exp(-4 * t) - 0.25;
    const double df = -16 * t * std::exp(-4 * t);
    t -= f / df;
  }
  EXPECT_NEAR(s.settle_s, t, 2e-4);
  EXPECT_EQ(s.overshoot_m, 0.0);  // critically damped from rest: no crossing
  EXPECT_TRUE(Near(s.peak_turn_radps, 16.0 / 0.3 * 0.02, {.rel = 1e-3}));
  // At ω_n T = 0.04 the sampled ideal plant settles within two cycles of it.
  EXPECT_NEAR(s.sampled_settle_s, t, 0.02);
  EXPECT_EQ(s.sampled_saturated_cycles, 0);
  // Underdamped ζ = 0.5 from y₀ = 2 cm: overshoot y₀ e^{−πζ/√(1−ζ²)} = 3.26 mm.
  p.controller.damping = 0.5;
  const StepPrediction u = PredictStep(p, DesignGains(p, {true, false}), 0.3, 0.02, 0.0, 5.0);
  EXPECT_NEAR(u.overshoot_m, 0.02 * std::exp(-kPi * 0.5 / std::sqrt(0.75)), 2e-5);
}

TEST(GainDesignTest, TheCycleSchedulesWithoutAllocating) {
  Params p = R0();
  ControlCycle cycle(p, {.ideal_actuation = true, .noisy_pose = false});
  EXPECT_DOUBLE_EQ(cycle.gain_design().schedule.omega_n, 12.0);
  test::AllocationGuard guard;
  double ky = 0.0;
  for (double v : {0.1, 0.3, 0.5}) ky += GainsAt(cycle.gain_design().schedule, v).ky;
  EXPECT_EQ(guard.count_this_thread(), 0);
  EXPECT_GT(ky, 0.0);
}

}  // namespace
}  // namespace diffctl
