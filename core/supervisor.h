// The supervisor ("distance to target"), run every supervisor.period on a
// snapshot of the control task's state: arrival, pass-by, the next target,
// hold after the last one, abort when the robot does not arrive. docs/math.md §3,
// §10 P2. Pure: Step() reads a snapshot and returns a decision that the
// control cycle applies at its next start.
#pragma once

#include <cstdint>

#include "core/params.h"
#include "core/planner.h"
#include "core/types.h"

namespace diffctl {

struct SupervisorInput {
  double t_s = 0.0;
  Pose2 estimate;  // pose estimate of the last control cycle
  MotionMode mode = MotionMode::kIdle;
  TargetStatus target;  // what the planner is heading for
};

struct SupervisorDecision {
  bool arrived = false;     // the robot arrived at target `index` (event)
  bool passed = false;      // ... by passing it (x_eᵀ < −d_arr, d ≤ pass_by_distance)
  bool abort = false;       // halt: the robot did not arrive within arrival_timeout
  bool retry = false;       // re-plan the leg from the estimate (ghost arrived, robot did not)
  int index = -1;           // the target concerned
  double distance_m = 0.0;  // d = ‖p_T − p̂‖ at the decision
  std::uint64_t command_id = 0;
};

struct SupervisorCounters {
  std::int64_t arrivals = 0;
  std::int64_t pass_bys = 0;  // arrivals by passing the target
  std::int64_t aborts = 0;
  std::int64_t retries = 0;      // legs re-planned from the estimate
  std::int64_t unconfirmed = 0;  // targets the ghost left before the robot was seen there
};

class Supervisor {
 public:
  static constexpr double kRetrySettle_s = 1.0;
  static constexpr int kMaxRetries = 3;
  static constexpr double kMissSettle_s = 4.0;  // between re-plans after a miss (time to turn back)

  explicit Supervisor(const SupervisorParams& params) : params_(params) {}

  /// One supervisor period. Arrival (docs/math.md §3): d ≤ d_arr (the target's
  /// own tolerance, or supervisor.arrival_tolerance), or the target has been
  /// passed: x_eᵀ < −d_arr and d ≤ supervisor.pass_by_distance.
  /// In hold the law does not correct a lateral error (docs/math.md §2: y_e is
  /// not corrected with v_r ≡ 0), so a robot pushed aside or held by a
  /// wheel would stay off: when the ghost has finished a leg and the robot is
  /// not there kRetrySettle_s later, the leg is re-planned from the estimate
  /// (at most kMaxRetries times); after arrival_timeout the robot is halted.
  /// A leg that never ends (chapter mode, S = ∞) and a robot more than
  /// pass_by_distance beyond its target (it missed it) are re-planned the
  /// same way, kMissSettle_s apart, and then halted: it never drives on.
  SupervisorDecision Step(const SupervisorInput& in);

  const SupervisorCounters& counters() const { return counters_; }

 private:
  SupervisorParams params_;
  SupervisorCounters counters_;
  std::uint64_t command_id_ = 0;
  int confirmed_index_ = -1;     // highest target index confirmed for the command
  int watched_index_ = -1;       // target watched at the previous step
  int retries_ = 0;              // re-plans of the watched target
  double retry_from_t_s_ = 0.0;  // when the ghost (last) finished the watched leg
};

}  // namespace diffctl
