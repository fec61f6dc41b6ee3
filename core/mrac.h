// Inner loop: model-reference adaptive control of the reduced dynamics
// θ₁*v̇ + θ₂*v = F, θ₃*ω̇ + θ₄*ω = M. docs/math.md §5 with the §10 changes P3
// (acceleration feed-forward), P4 (like-with-like errors), P5 (midpoint
// damping), P6 (normalised adaptation), P7 (freezing); P8 gains come in
// through ControllerParams. The wheel torques and duties come from
// core/actuation.h (docs/math.md §4).
//
// One control cycle is one call of MracStep(params, &state, input): it reads
// the kinematic law's command (v_c, ω_c), the reference's one-tick-ahead
// accelerations (ā_r, ᾱ_r), the encoder speeds averaged over the last
// interval and three flags; it returns F, M, the wheel torques, the duties and
// θ̂. It never allocates or throws; bad numbers give a zero output and a
// status, with the state untouched.
#pragma once

#include <array>

#include "core/actuation.h"
#include "core/kinematics.h"
#include "core/params.h"
#include "core/types.h"

namespace diffctl {

/// θ = (θ₁ [kg], θ₂ [N·s/m], θ₃ [kg·m²], θ₄ [N·m·s]).
using MracTheta = std::array<double, 4>;

/// docs/math.md §5 θ* with g = 1, from the model:
///   θ₁ = m_e = m + 2J_w/R²,            θ₂ = d_v + 2(b_e + b_w)/R²,
///   θ₃ = I_e = I + J_w L²/(2R²),       θ₄ = d_ω + (b_e + b_w)L²/(2R²),
/// with the back-EMF damping b_e = ηN²k_M k_E/R_a per wheel.
MracTheta MracThetaFromModel(const RobotParams& robot, const MotorParams& motor);

/// Everything the inner loop needs, resolved once at configuration time.
struct MracParams {
  double period_s = 0.052;                      // T_c
  double reference_bandwidth = 6.0;             // a_m [1/s]
  double accel_max_mps2 = 0.3;                  // A_v: |a_v| ≤ A_v
  double angular_accel_max_radps2 = 8;          // A_ω: |a_ω| ≤ A_ω
  double kv = 2.4;                              // K_v [N·s/m]
  double kw = 2.4e-3;                           // K_ω [N·m·s]
  MracTheta epsilon{110.0, 6.0, 0.01, 1.3e-3};  // ε₁..ε₄ (units: θ_i/(e·φ_i·s))
  double normalisation_time_s = 0.2;            // τ_n of P6; 0 turns the normalisation off (n = 1)
  double adaptation_filter_s = 0.05;            // τ_f: e and φ low-passed alike before adapting; 0 = off
  bool adaptive = true;                         // false: θ̂ stays at nominal
  MracTheta theta_nominal{};                    // θ̂(0)
  MracTheta theta_min{};                        // projection box Π_box
  MracTheta theta_max{};
  DriveGeometry geometry;  // for F, M → wheel torques
  MotorParams motor;       // for the duty map
};

/// Resolves MracParams from the configuration: T_c, a_m, K_v, K_ω, ε, τ_f and
/// `adaptive` from `controller`; A_v, A_ω from `limits` (accel_max,
/// angular_accel_max); θ nominal from MracThetaFromModel; the box from
/// theta_min/theta_max or, when nullopt, [0.25, 4]×nominal for θ₁, θ₃ and
/// [0, 4]×nominal for θ₂, θ₄ (docs/math.md §5 "Bounds"); τ_n = 0.2 s (P6).
/// Throws std::invalid_argument (configuration time only) when a value is not
/// finite, T_c ≤ 0, a gain or ε is negative, A_v or A_ω ≤ 0, or the box does
/// not contain the nominal θ.
MracParams MakeMracParams(const RobotParams& robot, const MotorParams& motor,
                          const LimitsParams& limits, const ControllerParams& controller);

/// The mutable part: the ghost robot and the estimates.
struct MracState {
  double v_m = 0.0;             // v_m,k [m/s] (the ghost's speed now)
  double w_m = 0.0;             // ω_m,k [rad/s]
  double v_m_prev = 0.0;        // v_m,k−1 (for P4)
  double w_m_prev = 0.0;        // ω_m,k−1
  MracTheta theta_hat{};        // θ̂
  bool saturated_prev = false;  // the previous Step's duties were clamped
  double e_v_f = 0.0;  // e_v, e_ω and φ low-passed with τ_f (for the θ̂ update)
  double e_w_f = 0.0;
  MracTheta phi_f{};
};

/// A fresh state: the ghost at (v, ω) [m/s, rad/s] (also as its previous
/// value) and θ̂ = nominal.
MracState MakeMracState(const MracParams& params, double v_mps = 0.0, double w_radps = 0.0);

/// Restart at a known speed (after a halt, say): the ghost jumps to (v, ω),
/// also as its previous value, and the adaptation filter restarts from zero;
/// θ̂ is kept (set to nominal if !adaptive).
void ResetMrac(const MracParams& params, MracState* state, double v_mps, double w_radps);

/// One cycle's inputs.
struct MracInput {
  double v_c = 0.0;                   // [m/s] from the kinematic law, for the coming interval
  double w_c = 0.0;                   // [rad/s]
  double a_ref = 0.0;                 // ā_r, the reference's acceleration over the coming interval [m/s²] (P3)
  double alpha_ref = 0.0;             // ᾱ_r [rad/s²]
  double v_enc = 0.0;                 // encoder speed averaged over the last interval [m/s] (P4)
  double w_enc = 0.0;                 // [rad/s]
  bool halted = false;                // supervisor halt: adaptation frozen
  bool reference_stationary = false;  // v_r = ω_r = ā_r = ᾱ_r = 0: frozen (P7)
  bool last_cycle_saturated = false;  // the caller saw saturation last cycle: frozen
};

enum class MracStatus {
  kOk,
  kNonFiniteInput,  // an input was NaN/inf: zero output, state untouched
  kFault,           // a non-finite result (corrupt state or params): zero output, state untouched
};

/// One cycle's outputs.
struct MracOutput {
  MracStatus status = MracStatus::kOk;
  double force_N = 0.0;         // F, before the duty clamp
  double moment_Nm = 0.0;       // M, before the duty clamp
  WheelPair<double> torque_Nm;  // τ_L, τ_R from (F, M), before the clamp
  WheelPair<double> duty_pct;   // after the proportional clamp
  bool saturated = false;       // the duty clamp was active this cycle
  bool adapted = false;         // θ̂ was updated this cycle
  MracTheta theta_hat{};        // θ̂ after this cycle's update
  double a_v = 0.0;             // the ghost's accelerations used [m/s², rad/s²]
  double a_w = 0.0;
  double e_v = 0.0;  // P4 errors [m/s, rad/s]
  double e_w = 0.0;
};

/// One control cycle, docs/math.md §5 + §10 P3–P7:
///   a_v = sat(ā_r + a_m(v_c − v_m − ½T ā_r), ±A_v),  a_ω likewise
///     (v_c is the law's command for the coming interval, like the planner's
///     reference twist, so it is compared with the ghost's own average over
///     that interval under the feed-forward, v_m + ½T ā_r; see docs/dynamics.md)
///   e_v = v_enc − ½(v_m,k + v_m,k−1),       e_ω likewise                (P4)
///   v̄_m = v_m + ½T a_v,                    ω̄_m likewise                (P5)
///   F = θ̂₁a_v + θ̂₂v̄_m − K_v e_v,           M = θ̂₃a_ω + θ̂₄ω̄_m − K_ω e_ω
///   τ = eq. 17 inverted, duties = DutiesFromWheelTorques (docs/math.md §4)
///   θ̂ ← Π_box[θ̂ − T ε∘e_f∘φ_f/n], φ = (a_v, v̄_m, a_ω, ω̄_m), e_f and φ_f
///     being e and φ through the same first-order low-pass x_f += T/(τ_f + T)·(x − x_f)
///     (restarting from zero after a frozen cycle, so nothing of a frozen
///     stretch leaks in), and n_v, n_ω below on φ_f,
///     n_v = 1 + τ_n(ε₁φ_f1² + ε₂φ_f2²)/(K_v + θ̂₂), n_ω = 1 + τ_n(ε₃φ_f3² + ε₄φ_f4²)/(K_ω + θ̂₄) (P6)
///   then v_m += T a_v, ω_m += T a_ω.
/// The θ̂ update is skipped (P7) when !adaptive, halted, reference_stationary,
/// last_cycle_saturated, or the duties were clamped this cycle or the last
/// (the error measured now reflects the command held over the last interval).
/// Non-finite inputs: zero output, status kNonFiniteInput, state untouched.
MracOutput MracStep(const MracParams& params, MracState* state, const MracInput& input);

/// Lyapunov function of docs/math.md §5 for tests and diagnostics:
///   W = ½θ₁*e_v² + ½θ₃*e_ω² + Σ_i (θ̂_i − θ_i*)²/(2ε_i)   (terms with ε_i = 0 left out).
double MracLyapunov(const MracParams& params, const MracTheta& theta_star,
                    const MracTheta& theta_hat, double e_v, double e_w);

}  // namespace diffctl
