#include "core/prepared.h"

#include <algorithm>

#include "core/path_plan.h"

namespace diffctl {

TrajectoryPlan::TrajectoryPlan(const Params& params)
    : params_(params),
      capacity_(std::max(1, params.planner.max_trajectory_points)),
      points_(new Waypoint[capacity_]) {}

bool TrajectoryPlan::Prepare(const Command& command, Message* why) {
  valid_ = false;
  warning_.Clear();
  error_.Clear();
  num_points_ = 0;
  command_ = Command{};
  if (command.type != CommandType::kSetTrajectory) {
    error_.Set("not a set_trajectory command");
  } else if (!ValidateCommand(command, params_, &error_)) {
    // error_ says why
  } else if (command.points.size() > static_cast<std::size_t>(capacity_)) {
    // ValidateCommand bounds the count by the same key; the copy relies on it.
    error_.Set("set_trajectory: %zu points exceed planner.max_trajectory_points = %d",
               command.points.size(), capacity_);
  } else {
    num_points_ = static_cast<int>(command.points.size());
    std::copy(command.points.begin(), command.points.end(), points_.get());
    command_ = command;
    command_.points = points();
    command_.plan = nullptr;
    command_.trajectory = this;
    valid_ = true;
    return true;
  }
  if (why != nullptr) *why = error_;
  return false;
}

void ReleasePrepared(const Command& command) {
  if (command.plan != nullptr) command.plan->Release();
  if (command.trajectory != nullptr) command.trajectory->Release();
}

}  // namespace diffctl
