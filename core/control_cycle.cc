#include "core/control_cycle.h"

#include <cmath>

#include "core/pose_error.h"

namespace diffctl {

ControlCycle::ControlCycle(const Params& params)
    : params_(params),
      gains_{params.controller.kx, params.controller.ky, params.controller.kh},
      geometry_(params.robot.geometry()),
      planner_(params) {}

void ControlCycle::ApplyCommand(const Command& command, const Pose2& estimate, double t_s) {
  Message why;
  if (!ValidateCommand(command, params_, &why)) {
    ++counters_.commands_rejected;
    last_rejection_ = why;
    return;
  }
  if (!planner_.Accept(command, estimate, t_s)) {
    ++counters_.commands_rejected;
    last_rejection_.Set(
        "%s: does not fit the planner's buffers (planner.max_path_points, "
        "planner.max_trajectory_points) or the path is degenerate",
        CommandName(command.type).data());
    return;
  }
  ++counters_.commands_accepted;
}

const CycleRecord& ControlCycle::Step(const CycleInput& in) {
  ++counters_.cycles;
  CycleRecord& r = record_;
  r = CycleRecord{};
  r.t_s = in.t_s;

  // Steps 1–3 (encoders, EKF) arrive with issue 3: the measurement is the estimate.
  const bool pose_ok = IsFinite(in.pose) && std::isfinite(in.t_s);
  const Pose2 estimate =
      pose_ok ? Pose2{in.pose.x, in.pose.y, WrapAngle(in.pose.h)} : last_estimate_;

  // halt first, whatever else is queued; then the commands in order.
  if (in.halt) planner_.Halt(estimate);
  for (const Command& command : in.commands) ApplyCommand(command, estimate, in.t_s);
  if (in.supervisor != nullptr && in.supervisor->command_id == planner_.target().command_id) {
    if (in.supervisor->abort) {
      planner_.Halt(estimate, /*aborted=*/true);
    } else if (in.supervisor->arrived) {
      planner_.OnArrival(in.supervisor->index, estimate, in.t_s);
    }
  }

  if (!pose_ok) {
    // Unusable measurement: stop (v_c = ω_c = 0) and say so.
    ++counters_.nonfinite_warnings;
    r.fault = true;
    r.estimate = estimate;
    r.mode = planner_.mode();
    return r;
  }
  last_estimate_ = estimate;
  r.estimate = estimate;

  // Step 4: the planner's reference; step 5: pose error and the law.
  r.reference = planner_.Step(in.t_s, estimate);
  if (r.reference.track) {
    r.error = ComputePoseError(estimate, r.reference.pose);
    const Twist2 raw = TrackingLaw(params_.controller.law, gains_, r.error, r.reference.twist);
    const LimitedTwist limited = LimitTwist(params_.limits, geometry_, raw);
    r.desired = limited.twist;
    r.clamped = limited.clamped;
    r.wheel_saturated = limited.wheel_saturated;
    if (limited.clamped || limited.wheel_saturated) ++counters_.saturated_cycles;
    planner_.Observe(r.error, estimate);
  }
  const bool finite = IsFinite(r.desired) && IsFinite(r.reference.pose) &&
                      IsFinite(r.reference.twist) && std::isfinite(r.error.x) &&
                      std::isfinite(r.error.y) && std::isfinite(r.error.h);
  if (!finite) {
    // The planner's state is not to be trusted: halt resets it.
    ++counters_.nonfinite_warnings;
    r.fault = true;
    r.desired = {};
    planner_.Halt(estimate);
  }
  r.mode = planner_.mode();
  return r;
}

SupervisorInput ControlCycle::supervisor_input() const {
  return {record_.t_s, record_.estimate, planner_.mode(), planner_.target()};
}

}  // namespace diffctl
