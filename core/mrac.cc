#include "core/mrac.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace diffctl {
namespace {

double Sat(double x, double limit) { return std::clamp(x, -limit, limit); }

bool AllFinite(const MracTheta& t) {
  return std::isfinite(t[0]) && std::isfinite(t[1]) && std::isfinite(t[2]) && std::isfinite(t[3]);
}

void Require(bool ok, const char* what) {
  if (!ok) throw std::invalid_argument(std::string("MRAC parameters: ") + what);
}

}  // namespace

MracTheta MracThetaFromModel(const RobotParams& robot, const MotorParams& motor) {
  const double R = robot.wheel_radius_m;
  const double L = robot.track_width_m;
  const double N = motor.gear_ratio;
  // Back-EMF damping per wheel, b_e = ηN²k_M k_E/R_a (docs/math.md §4).
  const double b_e = motor.efficiency * N * N * motor.torque_constant_NmpA *
                     motor.back_emf_constant_Vspr / motor.resistance_ohm;
  const double b = b_e + motor.viscous_friction_Nms;
  const double J_w = robot.wheel_inertia_kgm2;
  return {robot.mass_kg + 2.0 * J_w / (R * R), robot.linear_damping_Nspm + 2.0 * b / (R * R),
          robot.inertia_kgm2 + J_w * L * L / (2.0 * R * R),
          robot.angular_damping_Nms + b * L * L / (2.0 * R * R)};
}

MracParams MakeMracParams(const RobotParams& robot, const MotorParams& motor,
                          const LimitsParams& limits, const ControllerParams& controller) {
  MracParams p;
  p.period_s = controller.period_s;
  p.reference_bandwidth = controller.reference_bandwidth;
  p.accel_max_mps2 = limits.accel_max_mps2;
  p.angular_accel_max_radps2 = limits.angular_accel_max_radps2;
  p.kv = controller.kv;
  p.kw = controller.kw;
  p.epsilon = controller.epsilon;
  p.normalisation_time_s = 0.2;  // τ_n, docs/math.md §10 P6
  p.adaptation_filter_s = controller.adaptation_filter_s;
  p.adaptive = controller.adaptive;
  p.theta_nominal = MracThetaFromModel(robot, motor);
  p.geometry = robot.geometry();
  p.motor = motor;
  // Default box: [0.25, 4]× for the inertias, [0, 4]× for the dampings (docs/math.md §5).
  const MracTheta lo_factor{0.25, 0.0, 0.25, 0.0};
  for (int i = 0; i < 4; ++i) {
    p.theta_min[i] =
        controller.theta_min ? (*controller.theta_min)[i] : lo_factor[i] * p.theta_nominal[i];
    p.theta_max[i] = controller.theta_max ? (*controller.theta_max)[i] : 4.0 * p.theta_nominal[i];
  }
  Require(std::isfinite(p.period_s) && p.period_s > 0.0, "period_s must be > 0");
  Require(std::isfinite(p.reference_bandwidth) && p.reference_bandwidth >= 0.0,
          "reference_bandwidth must be >= 0");
  Require(std::isfinite(p.accel_max_mps2) && p.accel_max_mps2 > 0.0 &&
              std::isfinite(p.angular_accel_max_radps2) && p.angular_accel_max_radps2 > 0.0,
          "accel limits must be > 0");
  Require(std::isfinite(p.adaptation_filter_s) && p.adaptation_filter_s >= 0.0,
          "adaptation_filter_s must be >= 0");
  Require(std::isfinite(p.kv) && p.kv >= 0.0 && std::isfinite(p.kw) && p.kw >= 0.0,
          "kv, kw must be >= 0");
  Require(AllFinite(p.epsilon) && AllFinite(p.theta_nominal) && AllFinite(p.theta_min) &&
              AllFinite(p.theta_max),
          "epsilon, theta must be finite");
  Require(std::isfinite(DutyPerWheelTorque(motor)) && DutyPerWheelTorque(motor) > 0.0,
          "motor duty map must be finite and > 0");
  for (int i = 0; i < 4; ++i) {
    Require(p.epsilon[i] >= 0.0, "epsilon must be >= 0");
    Require(p.theta_min[i] <= p.theta_nominal[i] && p.theta_nominal[i] <= p.theta_max[i],
            "theta box must contain the nominal theta");
  }
  return p;
}

MracState MakeMracState(const MracParams& params, double v_mps, double w_radps) {
  MracState s;
  s.theta_hat = params.theta_nominal;
  ResetMrac(params, &s, v_mps, w_radps);
  return s;
}

void ResetMrac(const MracParams& params, MracState* state, double v_mps, double w_radps) {
  state->v_m = state->v_m_prev = v_mps;
  state->w_m = state->w_m_prev = w_radps;
  state->saturated_prev = false;
  state->e_v_f = state->e_w_f = 0.0;
  state->phi_f = {};
  if (!params.adaptive) state->theta_hat = params.theta_nominal;
}

MracOutput MracStep(const MracParams& params, MracState* state, const MracInput& in) {
  MracOutput out;
  // Bad numbers: zero output, status, state untouched (docs/architecture.md §6).
  if (!std::isfinite(in.v_c) || !std::isfinite(in.w_c) || !std::isfinite(in.a_ref) ||
      !std::isfinite(in.alpha_ref) || !std::isfinite(in.v_enc) || !std::isfinite(in.w_enc)) {
    out.status = MracStatus::kNonFiniteInput;
    out.theta_hat = state->theta_hat;
    return out;
  }
  const double T = params.period_s;
  const MracTheta& th = params.adaptive ? state->theta_hat : params.theta_nominal;

  // Ghost accelerations with feed-forward (P3).
  const double a_v = Sat(
      in.a_ref + params.reference_bandwidth * (in.v_c - state->v_m - 0.5 * T * in.a_ref),
      params.accel_max_mps2);
  const double a_w = Sat(
      in.alpha_ref + params.reference_bandwidth * (in.w_c - state->w_m - 0.5 * T * in.alpha_ref),
      params.angular_accel_max_radps2);
  // Like-with-like errors (P4): the encoder average against the ghost's.
  const double e_v = in.v_enc - 0.5 * (state->v_m + state->v_m_prev);
  const double e_w = in.w_enc - 0.5 * (state->w_m + state->w_m_prev);
  // Midpoint speeds over the coming interval (P5).
  const double vbar = state->v_m + 0.5 * T * a_v;
  const double wbar = state->w_m + 0.5 * T * a_w;
  // Control law (docs/math.md §5).
  const double F = th[0] * a_v + th[1] * vbar - params.kv * e_v;
  const double M = th[2] * a_w + th[3] * wbar - params.kw * e_w;
  const WheelPair<double> tau = WheelTorquesFromForceMoment(F, M, params.geometry);
  const DutyCommand duty = DutiesFromWheelTorques(tau, params.motor);
  if (!std::isfinite(F) || !std::isfinite(M) || duty.fault) {
    out.status = MracStatus::kFault;
    out.theta_hat = state->theta_hat;
    return out;
  }

  // Normalised, projected gradient update (P6), frozen per P7.
  MracTheta next = th;
  const bool freeze = !params.adaptive || in.halted || in.reference_stationary ||
                      in.last_cycle_saturated || state->saturated_prev || duty.saturated;
  MracTheta phi_f{};
  double ev_f = 0.0, ew_f = 0.0;
  if (!freeze) {
    // e and φ through the same low-pass (τ_f): the encoder's quantisation
    // noise in e (a count is a step of the measured speed and its opposite a
    // cycle later) otherwise correlates with φ through the loop and biases θ̂.
    const double lp = T / (params.adaptation_filter_s + T);
    const MracTheta phi_now{a_v, vbar, a_w, wbar};
    for (int i = 0; i < 4; ++i) phi_f[i] = state->phi_f[i] + lp * (phi_now[i] - state->phi_f[i]);
    ev_f = state->e_v_f + lp * (e_v - state->e_v_f);
    ew_f = state->e_w_f + lp * (e_w - state->e_w_f);
    const MracTheta& eps = params.epsilon;
    const double tn = params.normalisation_time_s;
    const double n_v =
        1.0 + tn * (eps[0] * phi_f[0] * phi_f[0] + eps[1] * phi_f[1] * phi_f[1]) / (params.kv + th[1]);
    const double n_w =
        1.0 + tn * (eps[2] * phi_f[2] * phi_f[2] + eps[3] * phi_f[3] * phi_f[3]) / (params.kw + th[3]);
    const MracTheta e_over_n{ev_f / n_v, ev_f / n_v, ew_f / n_w, ew_f / n_w};
    for (int i = 0; i < 4; ++i) {
      next[i] = std::clamp(th[i] - T * eps[i] * e_over_n[i] * phi_f[i], params.theta_min[i],
                           params.theta_max[i]);
    }
    if (!AllFinite(next)) {  // only with a denominator K + θ̂ ≤ 0 (invalid params)
      out.status = MracStatus::kFault;
      out.theta_hat = state->theta_hat;
      return out;
    }
  }

  // Commit: ghost advances after use, θ̂, the adaptation filter (restarting
  // from zero after a frozen cycle), saturation memory.
  state->theta_hat = next;
  state->phi_f = phi_f;
  state->e_v_f = ev_f;
  state->e_w_f = ew_f;
  state->v_m_prev = state->v_m;
  state->w_m_prev = state->w_m;
  state->v_m += T * a_v;
  state->w_m += T * a_w;
  state->saturated_prev = duty.saturated;

  out.force_N = F;
  out.moment_Nm = M;
  out.torque_Nm = tau;
  out.duty_pct = duty.duty_pct;
  out.saturated = duty.saturated;
  out.adapted = !freeze;
  out.theta_hat = next;
  out.a_v = a_v;
  out.a_w = a_w;
  out.e_v = e_v;
  out.e_w = e_w;
  return out;
}

double MracLyapunov(const MracParams& params, const MracTheta& theta_star,
                    const MracTheta& theta_hat, double e_v, double e_w) {
  double W = 0.5 * theta_star[0] * e_v * e_v + 0.5 * theta_star[2] * e_w * e_w;
  for (int i = 0; i < 4; ++i) {
    if (params.epsilon[i] > 0.0) {
      const double d = theta_hat[i] - theta_star[i];
      W += d * d / (2.0 * params.epsilon[i]);
    }
  }
  return W;
}

}  // namespace diffctl
