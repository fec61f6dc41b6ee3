// Gain design for the outer (kinematic) law: gains from a bandwidth and a
// damping, scheduled with the reference speed, and the automatic choice of the
// bandwidth from what the robot can do. Derivation: docs/tuning.md; docs/math.md §2
// (linearisation), §10 P9 (the rule for `auto`).
//
// Under `controller.gains: bandwidth` the linearised lateral error obeys
//   ÿ_e + 2ζω_n ẏ_e + ω_n² y_e = 0   at every reference speed,
// which needs (chapter form, docs/math.md §2: s² + K_h s + K_y v_r² = 0)
//   K_y = ω_n² / max(|v_r|, v_min)²,   K_h = 2ζω_n,   K_x = longitudinal bandwidth,
// recomputed every cycle (GainsAt; no allocation, no throw). In the Kanayama
// form K_θ = 2ζω_n / max(|v_r|, v_min) instead of K_h.
#pragma once

#include <string>
#include <vector>

#include "core/params.h"
#include "core/tracking_law.h"

namespace diffctl {

/// What the gains drive and what they see. A real robot: an MRAC inner loop
/// and a camera. The lockstep simulator says when the plant is the ideal
/// unicycle or the controller is given the true pose.
struct GainContext {
  bool ideal_actuation = false;  // the commanded (v, ω) is applied exactly (kinematic plant)
  bool noisy_pose = true;        // the pose comes from the EKF and a camera
};

/// The schedule the control cycle evaluates every cycle.
struct GainSchedule {
  GainMode mode = GainMode::kBandwidth;
  TrackingLawForm law = TrackingLawForm::kChapter;
  TrackingGains manual;           // under kManual
  double omega_n = 1.2;           // ω_n [rad/s]
  double zeta = 1.0;              // ζ
  double kx = 1.0;                // K_x [1/s]
  double v_min_mps = 0.05;        // floor of |v_r| in K_y (and K_θ)
};

/// Gains for a reference speed v_r [m/s] (either sign): the manual ones, or
/// the bandwidth formulas above. Pure, no allocation; non-finite v_r is
/// treated as 0 (the floor).
TrackingGains GainsAt(const GainSchedule& schedule, double v_r_mps);

/// One bound on ω_n and why.
struct BandwidthBound {
  std::string name;    // e.g. "inner loop"
  double omega_n = 0;  // the bound [rad/s]
  std::string why;     // one line: the rule with its numbers
};

/// What the motors and limits allow (from the motor model, docs/math.md §4).
struct Capability {
  double stall_torque_Nm = 0;       // per wheel, η N k_M min(V_s/R_a, I_max)
  double no_load_wheel_radps = 0;   // V_s / (k_E N)
  double accel_motor_mps2 = 0;      // 2τ_stall / (R θ₁)
  double angular_accel_motor_radps2 = 0;  // L τ_stall / (R θ₃)
  double turn_rate_motor_radps = 0;       // 2R ω_w,0 / L
  double accel_avail_mps2 = 0;            // min(limits.accel_max, motor)
  double angular_accel_avail_radps2 = 0;  // min(limits.angular_accel_max, motor)
  double turn_rate_avail_radps = 0;       // min(limits.w_max, 2R min(ω_wheel,max, ω_w,0)/L)
};

/// A step of the lateral error from (y₀, h₀) at speed v, predicted.
struct StepPrediction {
  double speed_mps = 0;
  double y0_m = 0, h0_rad = 0;
  // Linear model ÿ + 2ζω_n ẏ + ω_n² y = 0 (no limits).
  double settle_s = 0;        // last time |y| > 5 mm or |h| > 0.05 rad
  double overshoot_m = 0;     // largest excursion past the line, ≥ 0
  double peak_turn_radps = 0; // largest |ω_c − ω_r| the law asks for
  double turn_margin = 0;     // turn_rate_avail / peak_turn (< 1: the step saturates)
  // The same step sampled at T_c on the ideal unicycle with the law's clamps
  // (LimitTwist): what the kinematic plant will do.
  double sampled_settle_s = 0;
  double sampled_overshoot_m = 0;
  double sampled_rms_y_m = 0;     // over `duration_s`
  double duration_s = 0;
  int sampled_saturated_cycles = 0;
};

/// The design: the schedule, how ω_n was chosen, and a predicted step.
struct GainDesign {
  GainSchedule schedule;
  bool auto_bandwidth = false, auto_damping = false, auto_kx = false, auto_v_min = false;
  Capability capability;
  std::vector<BandwidthBound> bounds;  // auto: every bound, the smallest wins
  std::string binding;                 // auto: the name of the bound that won
  double design_speed_mps = 0;         // planner.speed: where K_y is quoted
  TrackingGains gains_at_design_speed;
  std::vector<std::string> notes;      // agreement of ramps, reference model and motors
};

/// Designs the gains for `params` in `context`: under kBandwidth the
/// configured ω_n, ζ, K_x or, for each that is auto (nullopt),
///   ζ   = 1 (docs/math.md §10 P9 has 0.9 on an ideal plant; docs/tuning.md says
///         why diffctl keeps 1 there too);
///   ω_n = the smallest of: a_m/5 (inner loop, time-scale separation; not on
///         an ideal plant), 0.12/T_c (the control period), Ω_avail/(2ζ·0.3 rad)
///         (a 0.3 rad heading error fits the turn rate), √(α_avail/0.3 rad)
///         (and its angular acceleration; not on an ideal plant), and the root
///         of ω_n²σ_xy/v + 2ζω_nσ_h = 0.1 Ω_avail (the estimate's noise takes at
///         most a tenth of the turn rate; only with a noisy pose);
///   K_x = ω_n/3 with an inner loop, 0.6/T_c on an ideal plant (P9);
///   v_min = max(0.05 m/s, planner.speed/2).
/// Configuration time only: allocates; never throws for a Params that the
/// loader accepted.
GainDesign DesignGains(const Params& params, const GainContext& context);

/// Predicts the step from (y₀, h₀) at speed v with the design's gains.
StepPrediction PredictStep(const Params& params, const GainDesign& design, double v_mps,
                           double y0_m, double h0_rad, double duration_s);

/// The design as readable lines (for `diffctl tune` and the start-up log).
std::vector<std::string> DescribeDesign(const GainDesign& design);

}  // namespace diffctl
