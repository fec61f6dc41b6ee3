#include "core/supervisor.h"

#include <algorithm>
#include <cmath>

#include "core/pose_error.h"

namespace diffctl {

SupervisorDecision Supervisor::Step(const SupervisorInput& in) {
  SupervisorDecision out;
  const TargetStatus& target = in.target;
  if (target.command_id != command_id_) {  // a new command: forget the old targets
    command_id_ = target.command_id;
    confirmed_index_ = -1;
    watched_index_ = -1;
    retries_ = 0;
  }
  out.command_id = command_id_;
  if (!target.active || in.mode == MotionMode::kHalted) return out;
  if (target.index != watched_index_) {
    retries_ = 0;
    // Targets the ghost left before the robot was seen there (ghost mode).
    if (target.index - 1 > confirmed_index_) {
      counters_.unconfirmed += target.index - 1 - confirmed_index_;
      confirmed_index_ = target.index - 1;
    }
    watched_index_ = target.index;
  }
  if (target.index <= confirmed_index_) return out;

  const double tolerance =
      target.target.tolerance_m > 0.0 ? target.target.tolerance_m : params_.arrival_tolerance_m;
  const Pose2 goal{target.target.x_m, target.target.y_m, in.estimate.h};
  const double d = std::hypot(goal.x - in.estimate.x, goal.y - in.estimate.y);
  out.index = target.index;
  out.distance_m = d;
  // x_eᵀ: the target in the robot frame; negative once the robot is past it.
  const double x_e = ComputePoseError(in.estimate, goal).x;
  const bool reached = d <= tolerance;
  const bool passed = !reached && x_e < -tolerance && d <= params_.pass_by_distance_m;
  if (reached || passed) {
    out.arrived = true;
    out.passed = passed;
    confirmed_index_ = target.index;
    ++counters_.arrivals;
    if (passed) ++counters_.pass_bys;
    return out;
  }
  // Chapter mode's legs have no end (S = ∞): a robot that went by the target
  // wider than pass_by_distance would drive on for ever. Once it is that far
  // beyond the target, re-plan the leg from where it is (turn back, go
  // again; at most kMaxRetries times, kMissSettle_s apart), then halt.
  if (!target.ghost_arrived && x_e < -params_.pass_by_distance_m &&
      (retries_ == 0 || in.t_s - retry_from_t_s_ > kMissSettle_s)) {
    if (retries_ < kMaxRetries) {
      out.retry = true;
      ++retries_;
      ++counters_.retries;
      retry_from_t_s_ = in.t_s;
    } else {
      out.abort = true;
      ++counters_.aborts;
      confirmed_index_ = target.index;  // report once
    }
    return out;
  }
  // The ghost finished the leg a while ago and the robot is not there:
  // re-plan the leg from where the robot is, a few times.
  if (target.ghost_arrived && retries_ < kMaxRetries &&
      in.t_s - std::max(target.ghost_arrived_t_s, retry_from_t_s_) > kRetrySettle_s) {
    out.retry = true;
    ++retries_;
    ++counters_.retries;
    retry_from_t_s_ = in.t_s;
    return out;
  }
  // The ghost finished the leg long ago and the robot is not there: abort.
  if (target.ghost_arrived && params_.arrival_timeout_s > 0.0 &&
      in.t_s - target.ghost_arrived_t_s > params_.arrival_timeout_s) {
    out.abort = true;
    ++counters_.aborts;
    confirmed_index_ = target.index;  // report once
  }
  return out;
}

}  // namespace diffctl
