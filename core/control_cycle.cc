#include "core/control_cycle.h"

#include <cmath>

#include "core/pose_error.h"

namespace diffctl {

ControlCycle::ControlCycle(const Params& params, const GainContext& context)
    : params_(params),
      design_(DesignGains(params, context)),
      gains_(GainsAt(design_.schedule, 0.0)),
      geometry_(params.robot.geometry()),
      reader_(params.robot.geometry(), CountsPerWheelRev(params.encoder, params.motor.gear_ratio)),
      ekf_(params.ekf, params.robot.geometry(), params.controller.period_s),
      mrac_params_(MakeMracParams(params.robot, params.motor, params.limits, params.controller)),
      mrac_(MakeMracState(mrac_params_)),
      planner_(params) {}

void ControlCycle::Start(const Pose2& initial_estimate, const EncoderReading& encoders) {
  reader_.Reset(encoders);
  ekf_.Reset(initial_estimate, encoders.t_s);
  ResetMrac(mrac_params_, &mrac_, 0.0, 0.0);
  prev_accel_ = {};
  last_estimate_ = initial_estimate;
  started_ = true;
}

void ControlCycle::ApplyCommand(const Command& command, const Pose2& estimate, double t_s) {
  Message why;
  // A prepared follow_path or set_trajectory was validated where it was
  // prepared (O(points), core/prepared.h); the planner refuses one that
  // failed, with its reason.
  if (!IsPrepared(command) && !ValidateCommand(command, params_, &why)) {
    ++counters_.commands_rejected;
    last_rejection_ = why;
    return;
  }
  why.Clear();
  if (!planner_.Accept(command, estimate, t_s, &why)) {
    ++counters_.commands_rejected;
    if (why.empty()) {
      why.Set("%s: does not fit the planner's buffers (planner.max_path_points, "
              "planner.max_trajectory_points)",
              CommandName(command.type).data());
    }
    last_rejection_ = why;
    return;
  }
  ++counters_.commands_accepted;
  // Only a watched velocity command (from a live client) holds a lease; any
  // other accepted command ends it.
  const bool velocity = command.type == CommandType::kSetVelocity ||
                        command.type == CommandType::kSetAngularVelocity;
  const double timeout = params_.supervisor.command_timeout_s;
  lease_active_ = velocity && command.watchdog && timeout > 0.0;
  if (lease_active_) lease_until_s_ = t_s + timeout;
}

// In hold the law resists a steady force along the heading (a cable's pull,
// a slope) only through K_x x_e, so the robot settles F/((K_v + θ₂) K_x)
// short. An integral of x_e while the reference is at rest removes that:
// v_c += K_i ∫x_e dt, with K_i = controller.hold_integral (auto: K_x²/2,
// ζ = 0.71 for the along-track loop ẋ_e = −v), integrating only while the
// robot is nearly still and not on saturated cycles, and bounded to
// |K_i ∫x_e dt| ≤ 0.1 v_max (anti-windup); cleared whenever the robot is not
// holding.
double ControlCycle::HoldIntegral(const CycleRecord& r, bool reference_stationary) {
  const bool holding = planner_.mode() == MotionMode::kHold && reference_stationary;
  const double k_i = params_.controller.hold_integral.value_or(0.5 * gains_.kx * gains_.kx);
  if (!holding || !(k_i > 0.0)) {
    hold_integral_m_s_ = 0.0;
    return 0.0;
  }
  // Only the standing error: while the robot still moves (the approach, an
  // overshoot coming back) the integral would wind up and overshoot.
  constexpr double kStill_mps = 0.02;
  if (!mrac_.saturated_prev && std::isfinite(r.error.x) && std::abs(r.measured.v) < kStill_mps) {
    hold_integral_m_s_ += r.error.x * params_.controller.period_s;
  }
  const double bound = 0.1 * params_.limits.v_max_mps / k_i;
  hold_integral_m_s_ = std::clamp(hold_integral_m_s_, -bound, bound);
  return k_i * hold_integral_m_s_;
}

const CycleRecord& ControlCycle::Step(const CycleInput& in) {
  ++counters_.cycles;
  record_ = CycleRecord{};
  record_.t_s = in.t_s;
  if (!started_) Start({}, in.encoders);
  const Estimated e = Estimate(in);
  TakeCommands(in, e.pose);  // even on a bad estimate: halt and the commands are never lost
  if (!e.ok) {
    DropCycle(in);
    return record_;
  }
  Track(in, e.pose);
  Actuate(in, e);
  record_.mode = planner_.mode();
  record_.halt_reason = planner_.halt_reason();
  return record_;
}

// Steps 2–3: encoder counts → wheel distances over the measured interval;
// EKF predict with the odometry, then correct with every fix that arrived
// (latency-compensated, gated); no fix: bypass, odometry alone.
ControlCycle::Estimated ControlCycle::Estimate(const CycleInput& in) {
  CycleRecord& r = record_;
  Estimated e;
  e.ok = std::isfinite(in.t_s) && std::isfinite(in.encoders.t_s);
  if (e.ok) {
    e.motion = reader_.Update(in.encoders);
    e.ok = e.motion.dt_s >= 0.0;
  }
  if (e.ok) {
    ekf_.Predict(in.encoders.t_s, e.motion.distance_m);
    for (const PoseFix& fix : in.fixes) {
      const FixOutcome outcome = ekf_.FuseDeferred(fix);
      if (outcome == FixOutcome::kAccepted || outcome == FixOutcome::kRejected) {
        r.nis = ekf_.last_nis();
      }
      if (outcome == FixOutcome::kAccepted || outcome == FixOutcome::kInitialized ||
          outcome == FixOutcome::kReinitialized) {
        ++r.fixes_fused;
      } else {
        ++r.fixes_rejected;
      }
    }
    ekf_.Settle();  // one replay of the later ticks for all of this cycle's fixes
  }
  const Pose2 filtered = in.pose_override != nullptr ? *in.pose_override : ekf_.pose();
  e.ok = e.ok && IsFinite(filtered);
  e.pose = e.ok ? filtered : last_estimate_;
  r.estimate = e.pose;
  if (!e.ok) return e;
  last_estimate_ = e.pose;
  const Eigen::Matrix3d p = ekf_.pose_covariance();
  r.covariance = {p(0, 0), p(0, 1), p(0, 2), p(1, 1), p(1, 2), p(2, 2)};
  r.has_covariance = true;
  r.bias = ekf_.bias();
  r.has_bias = params_.ekf.model == EkfModel::kBias;
  r.measured = e.motion.twist;
  return e;
}

// Halt first, whatever else is queued; then the commands in order, the
// watchdog, and the supervisor's decision on the current target.
void ControlCycle::TakeCommands(const CycleInput& in, const Pose2& estimate) {
  if (in.halt) {
    planner_.Halt(estimate, in.halt_reason);
    lease_active_ = false;
  }
  for (const Command& command : in.commands) ApplyCommand(command, estimate, in.t_s);
  // The watchdog: a watched velocity command not renewed in time stops the robot.
  if (lease_active_ && in.t_s > lease_until_s_) {
    lease_active_ = false;
    const MotionMode m = planner_.mode();
    if (m == MotionMode::kVelocity || m == MotionMode::kAngularVelocity) {
      planner_.Halt(estimate, HaltReason::kWatchdog);
      ++counters_.watchdog_stops;
    }
  }
  if (in.supervisor != nullptr && in.supervisor->command_id == planner_.target().command_id) {
    if (in.supervisor->abort) {
      planner_.Halt(estimate, HaltReason::kAborted);
    } else if (in.supervisor->retry) {
      planner_.Retry(in.supervisor->index, estimate, in.t_s);
    } else if (in.supervisor->arrived) {
      planner_.OnArrival(in.supervisor->index, estimate, in.t_s);
    }
  }
}

// Unusable time or estimate: stop (v_c = ω_c = 0), say so, and restart the
// filter from the last good estimate so the next cycle is clean.
void ControlCycle::DropCycle(const CycleInput& in) {
  ++counters_.nonfinite_warnings;
  record_.fault = true;
  record_.mode = planner_.mode();
  record_.halt_reason = planner_.halt_reason();
  ekf_.Reset(last_estimate_, std::isfinite(in.encoders.t_s) ? in.encoders.t_s : ekf_.last_time_s());
  if (std::isfinite(in.encoders.t_s)) reader_.Reset(in.encoders);
}

// Step 4: the planner's reference; step 5: pose error, the law and its clamps.
void ControlCycle::Track(const CycleInput& in, const Pose2& estimate) {
  CycleRecord& r = record_;
  r.reference = planner_.Step(in.t_s, estimate);
  reference_stationary_ = r.reference.twist.v == 0.0 && r.reference.twist.w == 0.0 &&
                          r.reference.accel.v == 0.0 && r.reference.accel.w == 0.0;
  if (!r.reference.track) return;
  r.error = ComputePoseError(estimate, r.reference.pose);
  gains_ = GainsAt(design_.schedule, r.reference.twist.v);  // scheduled with v_r
  gains_.lookahead_m = params_.controller.lookahead_m;
  gains_.lookahead_time_s = params_.controller.lookahead_time_s;
  Twist2 raw = TrackingLaw(params_.controller.law, gains_, r.error, r.reference.twist);
  raw.v += HoldIntegral(r, reference_stationary_);
  const LimitedTwist limited = LimitTwist(params_.limits, geometry_, raw);
  r.desired = limited.twist;
  r.clamped = limited.clamped;
  r.wheel_saturated = limited.wheel_saturated;
  if (limited.clamped || limited.wheel_saturated) ++counters_.saturated_cycles;
  planner_.Observe(r.error, estimate);
}

// The encoders' speeds with the filter's calibration (docs/math.md §7.1: true
// d_j = (1 + a_j) d_j, L_true = L/(1 + g)): with a wheel a little off, the
// nominal geometry reads a turn rate the robot does not have, and the outer
// law pays it with a standing lateral error ω_bias/(K_y v_r).
Twist2 ControlCycle::EncoderSpeeds(const CycleInput& in, const WheelMotion& motion) const {
  // Given the true pose (a test harness), the geometry stays nominal: the
  // filter's calibration is not the truth.
  if (!params_.controller.calibrated_speeds || params_.ekf.model != EkfModel::kBias ||
      in.pose_override != nullptr || !(motion.dt_s > 0.0)) {
    return motion.twist;
  }
  const std::array<double, 3>& b = record_.bias;
  const double d_l = (1.0 + b[0]) * motion.distance_m.left;
  const double d_r = (1.0 + b[1]) * motion.distance_m.right;
  return {0.5 * (d_l + d_r) / motion.dt_s,
          (1.0 + b[2]) * (d_r - d_l) / (geometry_.track_width_m * motion.dt_s)};
}

// Steps 6–7: the MRAC turns (v_d, ω_d) into F and M, wheel torques and
// clamped duties (docs/math.md §4, §5, §10 P3–P7). Adaptation freezes on
// saturated cycles, during halt and while the reference is at rest.
void ControlCycle::Actuate(const CycleInput& in, const Estimated& e) {
  CycleRecord& r = record_;
  const WheelMotion& motion = e.motion;
  const bool halted = !r.reference.track;
  MracInput mi;
  mi.v_c = r.desired.v;
  mi.w_c = r.desired.w;
  // The planner's accel is the difference of its interval averages one tick
  // ahead, (v̄_r,k+1 − v̄_r,k)/T ≈ v̇_r(t_k + T); the mean with the previous
  // one, (v̄_r,k+1 − v̄_r,k−1)/2T ≈ (v_r(t_k+1) − v_r(t_k))/T, is the
  // acceleration over the coming interval that P3's ghost needs.
  mi.a_ref = halted ? 0.0 : 0.5 * (r.reference.accel.v + prev_accel_.v);
  mi.alpha_ref = halted ? 0.0 : 0.5 * (r.reference.accel.w + prev_accel_.w);
  prev_accel_ = halted ? Twist2{} : r.reference.accel;
  const Twist2 speeds = EncoderSpeeds(in, motion);
  mi.v_enc = speeds.v;
  mi.w_enc = speeds.w;
  mi.halted = halted;
  mi.reference_stationary = reference_stationary_;
  mi.last_cycle_saturated = mrac_.saturated_prev;
  const MracOutput mo = MracStep(mrac_params_, &mrac_, mi);
  r.theta = mrac_.theta_hat;
  if (mo.status == MracStatus::kOk) {
    r.torque_Nm = mo.torque_Nm;
    r.duty_pct = mo.duty_pct;
    r.duty_saturated = mo.saturated;
    r.adapted = mo.adapted;
    if (mo.saturated) ++counters_.duty_saturated_cycles;
    if (mo.adapted) ++counters_.adapted_cycles;
  }
  // halt: the desired velocities are zero; once the robot and its reference
  // model are at rest the duty is zero too (docs/math.md §3).
  constexpr double kAtRest_mps = 1e-3, kAtRest_radps = 1e-2;
  if (halted && std::abs(motion.twist.v) < kAtRest_mps && std::abs(motion.twist.w) < kAtRest_radps &&
      std::abs(mrac_.v_m) < kAtRest_mps && std::abs(mrac_.w_m) < kAtRest_radps) {
    r.torque_Nm = {};
    r.duty_pct = {};
    ResetMrac(mrac_params_, &mrac_, 0.0, 0.0);
  }
  const bool finite = mo.status == MracStatus::kOk && IsFinite(r.desired) && IsFinite(r.reference.pose) &&
                      IsFinite(r.reference.twist) && std::isfinite(r.error.x) &&
                      std::isfinite(r.error.y) && std::isfinite(r.error.h);
  if (!finite) Fault(e.pose, motion.twist);
}

// The planner's state is not to be trusted after a non-finite value: halt
// resets it, and the MRAC restarts from the measured speeds.
void ControlCycle::Fault(const Pose2& estimate, const Twist2& measured) {
  ++counters_.nonfinite_warnings;
  record_.fault = true;
  record_.desired = {};
  record_.torque_Nm = {};
  record_.duty_pct = {};
  planner_.Halt(estimate, HaltReason::kFault);
  lease_active_ = false;
  ResetMrac(mrac_params_, &mrac_, measured.v, measured.w);
}

SupervisorInput ControlCycle::supervisor_input() const {
  return {record_.t_s, record_.estimate, planner_.mode(), planner_.target()};
}

}  // namespace diffctl
